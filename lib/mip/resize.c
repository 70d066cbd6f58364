/* maketx's --resize: an image resampled to another size with a mip filter
 * (opts.resize_pow2: up to powers of two), separably: each row through the
 * x axis's table into a float image of the new width, then each column of
 * it through the y axis's. Float32 images of the same channels, in the form
 * they are filtered in; rows are independent, so the bytes do not depend on
 * the thread count. */
#include "mip_internal.h"

#include <math.h>

/* Output i of an axis: its taps of base[index * stride], weighted (or their
 * min / max over the footprint). */
static float tap_sum(const float *base, size_t stride, const tk__axis *ax, int32_t i, int minmax) {
  const int32_t *idx = &ax->index[(size_t)i * ax->taps];
  const float *wt = &ax->weight[(size_t)i * ax->taps];
  float acc = minmax < 0 ? INFINITY : minmax > 0 ? -INFINITY : 0.0f;
  for (int t = 0; t < ax->taps; t++) {
    const float v = base[(size_t)idx[t] * stride];
    if (!minmax) acc += wt[t] * v;
    else if (wt[t] > 0) acc = minmax < 0 ? fminf(acc, v) : fmaxf(acc, v);
  }
  return acc;
}

tk_status tk__resample(const tk_ctx *ctx, const tk_image *src, tk_mip_filter filter, tk_wrap wrap_s, tk_wrap wrap_t,
                       tk_image *dst) {
  tk__axes a;
  tk_image mid = {0};
  tk_status st = tk__axes_make(ctx, &a, src, dst, filter, wrap_s, wrap_t);
  if (!st) st = tk_image_alloc(ctx, dst->width, src->height, src->channels, TK_FORMAT_F32, &mid);
  if (!st) {
    const int nc = src->channels, mm = tk__minmax(filter);
    const size_t row_n = (size_t)dst->width * nc; /* mid is packed: a column's stride */
    const int threads = tk__thread_count(ctx, (int64_t)dst->width * dst->height);
    (void)threads;
#pragma omp parallel for schedule(static) num_threads(threads)
    for (int32_t y = 0; y < src->height; y++) {
      const float *s = tk_image_row(src, y);
      float *m = tk_image_row(&mid, y);
      for (int32_t x = 0; x < dst->width; x++)
        for (int c = 0; c < nc; c++) m[(size_t)x * nc + c] = tap_sum(s + c, (size_t)nc, &a.x, x, mm);
    }
#pragma omp parallel for schedule(static) num_threads(threads)
    for (int32_t y = 0; y < dst->height; y++) {
      float *d = tk_image_row(dst, y);
      for (size_t i = 0; i < row_n; i++) d[i] = tap_sum((const float *)mid.data + i, row_n, &a.y, y, mm);
    }
  }
  tk_image_free(ctx, &mid);
  tk__axes_free(ctx, &a);
  return st;
}
