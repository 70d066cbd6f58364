/* Seeds for fuzz_png: small 8-bit RGB and RGBA PNGs whose image data is
 * stored, not compressed (deflate's stored blocks), with every filter type
 * in a pseudo-random order, so that the fuzzer's mutations of filter bytes
 * and pixels reach the row decoder (fuzz_png repairs the checksums).
 * usage: png_seeds DIR */
#include <libdeflate.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void put32(uint8_t *p, uint32_t v) {
  p[0] = (uint8_t)(v >> 24), p[1] = (uint8_t)(v >> 16), p[2] = (uint8_t)(v >> 8), p[3] = (uint8_t)v;
}

static void chunk(FILE *f, const char *type, const uint8_t *d, uint32_t n) {
  uint8_t head[8], crc[4];
  put32(head, n);
  memcpy(head + 4, type, 4);
  fwrite(head, 1, 8, f);
  fwrite(d, 1, n, f);
  const uint32_t c = libdeflate_crc32(0, type, 4);
  put32(crc, n ? libdeflate_crc32(c, d, n) : c); /* (a NULL buffer would restart the CRC) */
  fwrite(crc, 1, 4, f);
}

int main(int argc, char **argv) {
  if (argc != 2) return 2;
  static const int sizes[][2] = {{2, 5}, {3, 4}, {9, 7}, {31, 12}, {64, 9}};
  uint32_t state = 12345;
  int made = 0;
  for (int ct = 2; ct <= 6; ct += 4)
    for (size_t si = 0; si < sizeof sizes / sizeof sizes[0]; si++) {
      const int w = sizes[si][0], h = sizes[si][1], bpp = ct == 2 ? 3 : 4;
      const size_t raw_n = (size_t)h * (size_t)(1 + w * bpp);
      uint8_t *raw = malloc(raw_n), *z = malloc(raw_n + 64);
      if (!raw || !z) return 1;
      for (size_t i = 0; i < raw_n; i++) {
        state = state * 1103515245u + 12345u;
        raw[i] = (uint8_t)(state >> 16);
      }
      for (int y = 0; y < h; y++) raw[(size_t)y * (size_t)(1 + w * bpp)] = (uint8_t)((y * 7 + (int)si) % 5);
      /* zlib: header, one final stored block, Adler-32 (raw_n < 65536) */
      size_t zn = 0;
      z[zn++] = 0x78, z[zn++] = 0x01, z[zn++] = 0x01;
      z[zn++] = (uint8_t)raw_n, z[zn++] = (uint8_t)(raw_n >> 8);
      z[zn++] = (uint8_t)~raw_n, z[zn++] = (uint8_t)(~raw_n >> 8);
      memcpy(z + zn, raw, raw_n);
      zn += raw_n;
      put32(z + zn, libdeflate_adler32(1, raw, raw_n));
      zn += 4;
      char path[1024];
      snprintf(path, sizeof path, "%s/stored_%s_%dx%d.png", argv[1], ct == 2 ? "rgb" : "rgba", w, h);
      FILE *f = fopen(path, "wb");
      if (!f) return 1;
      uint8_t ihdr[13] = {0};
      put32(ihdr, (uint32_t)w), put32(ihdr + 4, (uint32_t)h);
      ihdr[8] = 8, ihdr[9] = (uint8_t)ct;
      fwrite("\x89PNG\r\n\x1a\n", 1, 8, f);
      chunk(f, "IHDR", ihdr, 13);
      chunk(f, "IDAT", z, (uint32_t)zn);
      chunk(f, "IEND", NULL, 0);
      made += fclose(f) == 0;
      free(raw);
      free(z);
    }
  printf("png_seeds: %d files in %s\n", made, argv[1]);
  return made == 10 ? 0 : 1;
}
