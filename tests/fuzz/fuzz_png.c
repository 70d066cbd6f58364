/* libFuzzer target: the PNG reader on arbitrary bytes. Chunk CRCs are
 * repaired first, so that mutations reach the chunk parser, the inflater
 * and the row decoder instead of stopping at the checksum. */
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
  ctx.log = NULL;
  ctx.max_bytes = 64u << 20;
  uint8_t *d = malloc(size ? size : 1);
  if (!d) return 0;
  memcpy(d, data, size);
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
