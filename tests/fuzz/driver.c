/* Runs a libFuzzer target over files, for builds without libFuzzer: CTest
 * replays the corpus (real OBJ/MTL files and mutations made here) this way. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static void run(const uint8_t *d, size_t n) { LLVMFuzzerTestOneInput(d, n); }

int main(int argc, char **argv) {
  int files = 0;
  for (int i = 1; i < argc; i++) {
    FILE *f = fopen(argv[i], "rb");
    if (!f) {
      fprintf(stderr, "%s: cannot open\n", argv[i]);
      return 1;
    }
    static uint8_t buf[1 << 20];
    size_t n = fread(buf, 1, sizeof buf, f);
    fclose(f);
    run(buf, n);
    /* deterministic mutations: every prefix length step, byte flips */
    for (size_t cut = 0; cut < n; cut += 1 + n / 64) run(buf, cut);
    uint32_t seed = 12345;
    for (int k = 0; k < 200 && n; k++) {
      static uint8_t mut[1 << 20];
      memcpy(mut, buf, n);
      for (int j = 0; j < 8; j++) {
        seed = seed * 1664525u + 1013904223u;
        size_t at = (seed >> 8) % n;
        static const uint8_t picks[] = {'/', '-', ' ', '\n', '\\', '#', '0', '9', 0, 0xff, '.', 'e'};
        mut[at] = picks[(seed >> 3) % sizeof picks];
      }
      run(mut, n);
    }
    files++;
  }
  printf("fuzz replay: %d files, each with prefixes and 200 mutations\n", files);
  return 0;
}
