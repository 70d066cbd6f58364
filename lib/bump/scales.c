/* The detail mix (bump.h, DETAIL MIX): the height blurred at several scales
 * and summed with weights, from which the slopes are then taken. */
#include "bump_internal.h"

#include <math.h>
#include <string.h>

/* Gaussian taps of standard deviation sigma, radius ceil(4 sigma), summing
 * to 1: k[0 .. 2 r]. */
static float *gaussian(const tk_ctx *ctx, double sigma, int *radius) {
  const int r = (int)ceil(4 * sigma);
  float *k = tk_alloc(ctx, (2 * (size_t)r + 1) * sizeof *k);
  if (!k) return NULL;
  double sum = 0;
  for (int i = -r; i <= r; i++) sum += exp(-0.5 * i * i / (sigma * sigma));
  for (int i = -r; i <= r; i++) k[i + r] = (float)(exp(-0.5 * i * i / (sigma * sigma)) / sum);
  *radius = r;
  return k;
}

/* mix += weight * (h blurred by k): along the rows into tmp, then down the
 * columns, taps beyond the edges wrapped as the options say. */
static void add_blurred(const tk_ctx *ctx, const tk_image *h, const float *k, int r, float weight,
                        const tk_bump_opts *o, tk_image *tmp, tk_image *mix) {
  const int32_t w = h->width, n = h->height;
  const int threads = tk__bump_threads(ctx, h);
#pragma omp parallel for schedule(static) num_threads(threads)
  for (int32_t y = 0; y < n; y++) {
    const float *src = tk_image_row(h, y);
    float *dst = tk_image_row(tmp, y);
    for (int32_t x = 0; x < w; x++) {
      float s = 0;
      if (x >= r && x + r < w) {
        for (int i = -r; i <= r; i++) s += k[i + r] * src[x + i];
      } else {
        for (int i = -r; i <= r; i++) s += k[i + r] * src[tk_wrap_index(o->wrap_s, (int64_t)x + i, w)];
      }
      dst[x] = s;
    }
  }
#pragma omp parallel for schedule(static) num_threads(threads)
  for (int32_t y = 0; y < n; y++) {
    float *dst = tk_image_row(mix, y);
    for (int32_t x = 0; x < w; x++) {
      float s = 0;
      for (int i = -r; i <= r; i++) s += k[i + r] * ((const float *)tk_image_row(tmp, tk_wrap_index(o->wrap_t, (int64_t)y + i, n)))[x];
      dst[x] += weight * s;
    }
  }
}

tk_status tk__bump_mix(const tk_ctx *ctx, const tk_image *src, const tk_bump_opts *o, tk_image *out) {
  memset(out, 0, sizeof *out);
  tk_image h = {0}, tmp = {0};
  tk_status s = tk_bump_height(ctx, src, o, &h);
  if (!s) s = tk__image_alloc(ctx, h.width, h.height, 1, TK_FORMAT_F32, 1, out);
  if (!s) s = tk__image_alloc(ctx, h.width, h.height, 1, TK_FORMAT_F32, 0, &tmp);
  for (int i = 0; i < o->scale_count && !s; i++) {
    if (o->scales[i] == 0) { /* the height itself */
      for (int32_t y = 0; y < h.height; y++) {
        const float *a = tk_image_row(&h, y);
        float *m = tk_image_row(out, y);
        for (int32_t x = 0; x < h.width; x++) m[x] += o->weights[i] * a[x];
      }
      continue;
    }
    int r;
    float *k = gaussian(ctx, o->scales[i], &r);
    if (!k) {
      s = TK_ERR_NO_MEMORY;
      break;
    }
    add_blurred(ctx, &h, k, r, o->weights[i], o, &tmp, out);
    tk_free(ctx, k);
  }
  out->colorspace = TK_COLOR_DATA;
  out->alpha = TK_ALPHA_NONE;
  tk_image_free(ctx, &h);
  tk_image_free(ctx, &tmp);
  if (s) tk_image_free(ctx, out);
  return s;
}
