/* libFuzzer target: the TIFF header reading of attr.c (the Software tag of
 * the first IFD, classic and BigTIFF, either byte order), which texmip -u
 * runs on every output it may skip. The input is written to a file, as
 * tk__read_software reads one. */
#include "internal_io.h"

#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

/* io.c's, which this build leaves out (it pulls in every codec) */
int tk__is_exr(const void *head, size_t n) {
  static const uint8_t magic[4] = {0x76, 0x2f, 0x31, 0x01};
  return n >= 4 && !memcmp(head, magic, 4);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  static char path[64];
  if (!path[0]) snprintf(path, sizeof path, "/tmp/fuzz_attr_%d.tif", (int)getpid());
  FILE *f = fopen(path, "wb");
  if (!f) return 0;
  fwrite(data, 1, size, f);
  fclose(f);
  char buf[512];
  if (tk__read_software(path, buf, sizeof buf)) {
    /* a string was found: NUL-terminated within the buffer */
    size_t n = 0;
    while (n < sizeof buf && buf[n]) n++;
    if (n == sizeof buf) __builtin_trap();
  }
  return 0;
}
