/* maketx's --fixnan box3: every NaN or Inf value of a float or half image
 * replaced by the mean of the finite values of its channel among the 3x3
 * texels around it (inside the image), 0 when none is finite. Neighbours
 * are read from the input, so the result does not depend on the order. */
#include "mip_internal.h"

#include <math.h>

static float value_at(const tk_image *img, int32_t x, int32_t y, int c) {
  const size_t i = (size_t)x * (size_t)img->channels + (size_t)c;
  if (img->format == TK_FORMAT_F32) return ((const float *)tk_image_row(img, y))[i];
  return tk_half_to_float(((const uint16_t *)tk_image_row(img, y))[i]);
}

int64_t tk__image_nonfinite(const tk_image *img) {
  const size_t nv = (size_t)img->width * (size_t)img->channels;
  int64_t n = 0;
  for (int32_t y = 0; y < img->height; y++) {
    if (img->format == TK_FORMAT_F32) {
      n += tk__count_nonfinite(tk_image_row(img, y), nv);
    } else if (img->format == TK_FORMAT_F16) {
      const uint16_t *q = tk_image_row(img, y);
      for (size_t i = 0; i < nv; i++) n += (q[i] & 0x7c00) == 0x7c00;
    }
  }
  return n;
}

tk_status tk__box3_nonfinite(const tk_ctx *ctx, const tk_image *src, tk_image *out) {
  tk_status st = tk__image_alloc(ctx, src->width, src->height, src->channels, src->format, 0, out);
  if (st) return st;
  out->colorspace = src->colorspace, out->alpha = src->alpha;
  for (int32_t y = 0; y < src->height; y++) {
    memcpy(tk_image_row(out, y), tk_image_row(src, y), tk_image_row_bytes(src));
    for (int32_t x = 0; x < src->width; x++)
      for (int c = 0; c < src->channels; c++) {
        if (isfinite(value_at(src, x, y, c))) continue;
        double sum = 0;
        int n = 0;
        for (int32_t yy = y - 1; yy <= y + 1; yy++)
          for (int32_t xx = x - 1; xx <= x + 1; xx++) {
            if (xx < 0 || yy < 0 || xx >= src->width || yy >= src->height) continue;
            const float v = value_at(src, xx, yy, c);
            if (isfinite(v)) sum += v, n++;
          }
        const float m = n ? (float)(sum / n) : 0.0f;
        const size_t i = (size_t)x * (size_t)src->channels + (size_t)c;
        if (src->format == TK_FORMAT_F32) ((float *)tk_image_row(out, y))[i] = m;
        else ((uint16_t *)tk_image_row(out, y))[i] = tk_float_to_half(m);
      }
  }
  return TK_OK;
}
