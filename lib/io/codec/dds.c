/* DDS output: uncompressed 8-bit mip chains. By default every level is
 * A8R8G8B8 (B, G, R, A in memory) under the legacy header, the one layout
 * every reader tried reads right: ImageMagick 6 (which swaps red and blue
 * of A8B8G8R8), nvdecompress (which shows L8 and L8A8 black), OpenImageIO
 * and Direct3D; it cannot say sRGB. opts.dds_dx10 writes the DX10 header
 * instead, R8G8B8A8_UNORM_SRGB for sRGB chains (else R8G8B8A8_UNORM), R, G,
 * B, A in memory: Pillow 9.4 and our reader read it, OpenImageIO 2.4 and
 * ImageMagick 6 refuse it and nvdecompress decodes it black (README). Grey
 * is stored as R = G = B; no alpha as A = 255. */
#include "internal_io.h"
#include "texkit/io.h"

#include <stdio.h>
#include <string.h>

static void put32(uint8_t *p, uint32_t v) {
  p[0] = (uint8_t)v, p[1] = (uint8_t)(v >> 8), p[2] = (uint8_t)(v >> 16), p[3] = (uint8_t)(v >> 24);
}

/* A row of 8-bit texels (1 to 4 channels; alpha, when there is one, last)
 * as B, G, R, A (rgba: R, G, B, A). Two channels without alpha are R, G
 * (B = 0). */
static void row_to_4(const uint8_t *s, int32_t w, int nc, int has_alpha, int rgba, uint8_t *d) {
  for (int32_t x = 0; x < w; x++, s += nc, d += 4) {
    const int ncol = nc - has_alpha;
    const uint8_t r = s[0], g = ncol >= 2 ? s[1] : r, b = ncol >= 3 ? s[2] : ncol == 2 ? 0 : r;
    d[rgba ? 2 : 0] = b, d[1] = g, d[rgba ? 0 : 2] = r, d[3] = has_alpha ? s[nc - 1] : 255;
  }
}

/* An 8-bit level written as BGRA (or RGBA), a band of rows at a time
 * through buf (cap bytes, at least one row). */
static int write_level(const tk_image *l, int has_alpha, int rgba, uint8_t *buf, size_t cap, FILE *f) {
  const size_t row = (size_t)l->width * 4;
  const int32_t band = (int32_t)(cap / row);
  for (int32_t y0 = 0; y0 < l->height; y0 += band) {
    const int32_t n = l->height - y0 < band ? l->height - y0 : band;
    for (int32_t y = 0; y < n; y++)
      row_to_4(tk_image_row(l, y0 + y), l->width, l->channels, has_alpha, rgba, buf + (size_t)y * row);
    if (fwrite(buf, 1, row * (size_t)n, f) != row * (size_t)n) return 0;
  }
  return 1;
}

tk_status tk__dds_write(const tk_ctx *ctx, const char *path, const tk_mip_chain *chain, int dx10) {
  const tk_image *l0 = &chain->levels[0];
  const int has_alpha = l0->alpha != TK_ALPHA_NONE;
  if (l0->format != TK_FORMAT_U8)
    tk_log(ctx, TK_LOG_WARNING, "%s: DDS output is 8-bit; %s values are converted", path,
           tk_format_name(l0->format));
  uint8_t h[148] = {0};
  memcpy(h, "DDS ", 4);
  put32(h + 4, 124);                                     /* dwSize */
  put32(h + 8, 0x1 | 0x2 | 0x4 | 0x8 | 0x1000 | 0x20000); /* CAPS HEIGHT WIDTH PITCH PIXELFORMAT MIPMAPCOUNT */
  put32(h + 12, (uint32_t)l0->height);
  put32(h + 16, (uint32_t)l0->width);
  put32(h + 20, (uint32_t)l0->width * 4);                /* pitch of level 0 */
  put32(h + 28, (uint32_t)chain->num_levels);
  uint8_t *pf = h + 76;                                  /* DDS_PIXELFORMAT: A8R8G8B8 */
  put32(pf, 32);
  if (dx10) { /* the format in the DX10 header after it */
    put32(pf + 4, 0x4);                                  /* FOURCC */
    memcpy(pf + 8, "DX10", 4);
    put32(h + 128, l0->colorspace == TK_COLOR_SRGB ? 29 : 28); /* R8G8B8A8_UNORM_SRGB, _UNORM */
    put32(h + 132, 3);                                   /* a 2D texture */
    put32(h + 140, 1);                                   /* one in the array */
    put32(h + 144, has_alpha ? 1 : 3);                   /* alpha straight, or opaque */
  } else {
    put32(pf + 4, 0x40 | 0x1);                           /* RGB | ALPHAPIXELS */
    put32(pf + 12, 32);
    put32(pf + 16, 0x00ff0000);                          /* R */
    put32(pf + 20, 0x0000ff00);                          /* G */
    put32(pf + 24, 0x000000ff);                          /* B */
    put32(pf + 28, 0xff000000);                          /* A */
  }
  put32(h + 108, 0x1000 | 0x8 | (chain->num_levels > 1 ? 0x400000 : 0)); /* TEXTURE COMPLEX MIPMAP */
  char *tmp = NULL;
  tk_status st = tk__tmp_create(ctx, path, &tmp);
  if (st) return st;
  FILE *f = fopen(tmp, "wb");
  if (!f) {
    tk__tmp_discard(ctx, tmp);
    return tk__fail(ctx, TK_ERR_IO, "%s: cannot write", path);
  }
  const size_t cap = (size_t)l0->width * 4 > (1u << 20) ? (size_t)l0->width * 4 : 1u << 20;
  uint8_t *buf = tk_alloc(ctx, cap);
  const size_t hn = dx10 ? 148 : 128;
  int bad = !buf || fwrite(h, 1, hn, f) != hn;
  if (!buf) st = TK_ERR_NO_MEMORY;
  /* straight alpha, values as stored (sRGB stays sRGB-encoded): levels of
   * another kind converted to that first */
  const tk_alpha alpha = has_alpha ? TK_ALPHA_STRAIGHT : TK_ALPHA_NONE;
  for (int32_t k = 0; k < chain->num_levels && !bad && !st; k++) {
    const tk_image *l = &chain->levels[k];
    tk_image c = {0};
    if (l->format != TK_FORMAT_U8 || l->alpha != alpha) {
      if ((st = tk_image_convert_new(ctx, l, TK_FORMAT_U8, l->channels, l->colorspace, alpha, &c))) break;
      l = &c;
    }
    bad = !write_level(l, has_alpha, dx10, buf, cap, f);
    tk_image_free(ctx, &c);
    if (!bad) st = tk__progress(ctx, (double)(k + 1) / chain->num_levels);
  }
  tk_free(ctx, buf);
  bad |= fclose(f) != 0;
  if (st || bad) {
    tk__tmp_discard(ctx, tmp);
    return st ? st : tk__fail(ctx, TK_ERR_IO, "%s: write failed (disk full?)", path);
  }
  return tk__tmp_commit(ctx, tmp, path);
}
