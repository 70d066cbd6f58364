/* libFuzzer target: the PNG reader on arbitrary bytes. The zlib checksum
 * of a single IDAT chunk and the chunk CRCs are repaired first, so that
 * mutations reach the chunk parser, the inflater and the row decoder
 * (filter bytes and pixels of stored deflate blocks) instead of stopping at
 * a checksum. */
#include "internal_io.h"
#include "texkit/texkit.h"

#include <libdeflate.h>
#include <stdlib.h>
#include <string.h>

static uint32_t be32(const uint8_t *p) {
  return (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | p[3];
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  tk_ctx ctx;
  tk_ctx_init(&ctx);
  ctx.log = tk_log_discard;
  ctx.max_bytes = 64u << 20;
  uint8_t *d = malloc(size ? size : 1);
  if (!d) return 0;
  memcpy(d, data, size);
  size_t idat = 0, idats = 0; /* the IDAT chunk's offset, and how many */
  for (size_t at = 8; size >= 8 && size - at >= 12;) {
    const uint32_t len = be32(d + at);
    if (len > size - at - 12) break;
    if (!memcmp(d + at + 4, "IDAT", 4)) idat = at, idats++;
    at += 12 + (size_t)len;
  }
  if (idats == 1 && be32(d + idat) > 6) { /* the Adler-32 of what the stream inflates to */
    static uint8_t out[16u << 20];
    const uint32_t len = be32(d + idat);
    uint8_t *z = d + idat + 8;
    size_t in_used = 0, got = 0;
    struct libdeflate_decompressor *dec = libdeflate_alloc_decompressor();
    if (dec && libdeflate_deflate_decompress_ex(dec, z + 2, len - 6, out, sizeof out, &in_used, &got) ==
                   LIBDEFLATE_SUCCESS &&
        in_used == len - 6) {
      const uint32_t a = libdeflate_adler32(1, out, got);
      uint8_t *q = z + len - 4;
      q[0] = (uint8_t)(a >> 24), q[1] = (uint8_t)(a >> 16), q[2] = (uint8_t)(a >> 8), q[3] = (uint8_t)a;
    }
    if (dec) libdeflate_free_decompressor(dec);
  }
  for (size_t at = 8; size >= 8 && size - at >= 12;) {
    const uint32_t len = be32(d + at);
    if (len > size - at - 12) break;
    const uint32_t crc = libdeflate_crc32(0, d + at + 4, (size_t)len + 4);
    uint8_t *q = d + at + 8 + len;
    q[0] = (uint8_t)(crc >> 24), q[1] = (uint8_t)(crc >> 16), q[2] = (uint8_t)(crc >> 8), q[3] = (uint8_t)crc;
    at += 12 + (size_t)len;
  }
  tk_image img;
  if (tk__png_decode(&ctx, "fuzz.png", d, size, &img) == TK_OK) tk_image_free(&ctx, &img);
  free(d);
  return 0;
}
