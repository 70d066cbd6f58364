/* DDS output: uncompressed 8-bit mip chains (L8, L8A8, R8G8B8A8), the
 * layout Direct3D and every DDS reader understand without extensions. */
#include "internal_io.h"
#include "texkit/io.h"

#include <stdio.h>
#include <string.h>

static void put32(uint8_t *p, uint32_t v) {
  p[0] = (uint8_t)v, p[1] = (uint8_t)(v >> 8), p[2] = (uint8_t)(v >> 16), p[3] = (uint8_t)(v >> 24);
}

/* An 8-bit RGB level written as opaque RGBA, a band of rows at a time
 * through buf (cap bytes, at least one RGBA row). */
static int write_rgb_as_rgba(const tk_image *l, uint8_t *buf, size_t cap, FILE *f) {
  const size_t row = (size_t)l->width * 4;
  const int32_t band = (int32_t)(cap / row);
  for (int32_t y0 = 0; y0 < l->height; y0 += band) {
    const int32_t n = l->height - y0 < band ? l->height - y0 : band;
    for (int32_t y = 0; y < n; y++) {
      const uint8_t *s = tk_image_row(l, y0 + y);
      uint8_t *d = buf + (size_t)y * row;
      for (int32_t x = 0; x < l->width; x++)
        d[4 * x] = s[3 * x], d[4 * x + 1] = s[3 * x + 1], d[4 * x + 2] = s[3 * x + 2], d[4 * x + 3] = 255;
    }
    if (fwrite(buf, 1, row * (size_t)n, f) != row * (size_t)n) return 0;
  }
  return 1;
}

tk_status tk__dds_write(const tk_ctx *ctx, const char *path, const tk_mip_chain *chain) {
  const tk_image *l0 = &chain->levels[0];
  int has_alpha = l0->alpha != TK_ALPHA_NONE;
  int grey = l0->channels - has_alpha == 1;
  int out_ch = grey ? 1 + has_alpha : 4; /* RGB without alpha is stored as opaque RGBA */
  if (l0->format != TK_FORMAT_U8)
    tk_log(ctx, TK_LOG_WARNING, "%s: DDS output is 8-bit; %s values are converted", path,
           tk_format_name(l0->format));
  uint8_t h[128] = {0};
  memcpy(h, "DDS ", 4);
  put32(h + 4, 124);                                     /* dwSize */
  put32(h + 8, 0x1 | 0x2 | 0x4 | 0x8 | 0x1000 | 0x20000); /* CAPS HEIGHT WIDTH PITCH PIXELFORMAT MIPMAPCOUNT */
  put32(h + 12, (uint32_t)l0->height);
  put32(h + 16, (uint32_t)l0->width);
  put32(h + 20, (uint32_t)(l0->width * out_ch));         /* pitch of level 0 */
  put32(h + 28, (uint32_t)chain->num_levels);
  uint8_t *pf = h + 76;                                  /* DDS_PIXELFORMAT */
  put32(pf, 32);
  if (grey) {
    put32(pf + 4, 0x20000 | (has_alpha ? 0x1 : 0));     /* LUMINANCE (| ALPHAPIXELS) */
    put32(pf + 12, (uint32_t)(8 * out_ch));
    put32(pf + 16, 0xff);
    if (has_alpha) put32(pf + 28, 0xff00);
  } else {
    put32(pf + 4, 0x40 | 0x1);                           /* RGB | ALPHAPIXELS */
    put32(pf + 12, 32);
    put32(pf + 16, 0x000000ff);
    put32(pf + 20, 0x0000ff00);
    put32(pf + 24, 0x00ff0000);
    put32(pf + 28, 0xff000000);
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
  int bad = fwrite(h, 1, 128, f) != 128;
  for (int32_t k = 0; k < chain->num_levels && !bad && !st; k++) {
    const tk_image *l = &chain->levels[k];
    tk_image c = {0};
    /* straight alpha, values as stored (sRGB stays sRGB-encoded): converted
     * unless the level is so already */
    const tk_alpha alpha = has_alpha || out_ch == 4 ? TK_ALPHA_STRAIGHT : TK_ALPHA_NONE;
    const tk_image *from = l;
    if (l->format == TK_FORMAT_U8 && l->channels == 3 && out_ch == 4) { /* the common RGB: expanded by bands */
      const size_t cap = (size_t)l->width * 4 > (1u << 20) ? (size_t)l->width * 4 : 1u << 20;
      uint8_t *buf = tk_alloc(ctx, cap);
      if (!buf) {
        st = TK_ERR_NO_MEMORY;
        break;
      }
      bad = !write_rgb_as_rgba(l, buf, cap, f);
      tk_free(ctx, buf);
      if (!bad && (st = tk__progress(ctx, (double)(k + 1) / chain->num_levels))) break;
      continue;
    }
    if (l->format != TK_FORMAT_U8 || l->channels != out_ch || l->alpha != alpha) {
      if ((st = tk_image_convert_new(ctx, l, TK_FORMAT_U8, out_ch, l->colorspace, alpha, &c))) break;
      from = &c;
    }
    size_t row = (size_t)from->width * (size_t)out_ch;
    if (tk_image_stride(from) == row) /* packed: the level in one write */
      bad = fwrite(from->data, 1, row * (size_t)from->height, f) != row * (size_t)from->height;
    else
      for (int32_t y = 0; y < from->height && !bad; y++) bad = fwrite(tk_image_row(from, y), 1, row, f) != row;
    tk_image_free(ctx, &c);
    if (!st && (st = tk__progress(ctx, (double)(k + 1) / chain->num_levels))) break;
  }
  bad |= fclose(f) != 0;
  if (st || bad) {
    tk__tmp_discard(ctx, tmp);
    return st ? st : tk__fail(ctx, TK_ERR_IO, "%s: write failed (disk full?)", path);
  }
  return tk__tmp_commit(ctx, tmp, path);
}
