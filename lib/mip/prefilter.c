/* What maketx does around each downsizing when asked: highlight compression
 * (opts.hicomp: the colour of the level filtered goes through OpenImageIO's
 * rangecompress, the new level through rangeexpand) and sharpening
 * (opts.sharpen: the level filtered is first unsharp-masked by a 3x3
 * Gaussian). Both work on whole working levels (float, linear,
 * premultiplied), so a chain that asks for them is made level by level. */
#include "mip_internal.h"

#include <math.h>

/* OpenImageIO's coefficients (Sony Pictures Imageworks' curve): the identity
 * up to 0.18, a logarithm above, the same sign kept. */
#define HC_X1 0.18f
#define HC_A (-0.54576885700225830078f)
#define HC_B 0.18351669609546661377f
#define HC_C 284.3577880859375f

float tk__range_compress(float x) {
  const float ax = fabsf(x);
  if (!(ax > HC_X1)) return x; /* NaN kept */
  return copysignf(HC_A + HC_B * logf(HC_C * ax + 1.0f), x);
}

float tk__range_expand(float y) {
  const float ay = fabsf(y);
  if (!(ay > HC_X1)) return y;
  /* the inverse above 0.18 (the curve is 0.18 there and increasing) */
  return copysignf((expf((ay - HC_A) / HC_B) - 1.0f) / HC_C, y);
}

void tk__hicomp_level(const tk_image *img, const tk__mip_work *w, int expand) {
  const int ncol = w->nc - w->has_alpha; /* alpha is never compressed */
  for (int32_t y = 0; y < img->height; y++) {
    float *p = tk_image_row(img, y);
    for (int32_t x = 0; x < img->width; x++, p += w->nc)
      for (int c = 0; c < ncol; c++) p[c] = expand ? tk__range_expand(p[c]) : tk__range_compress(p[c]);
    /* maketx clamps the expanded level to >= 0 (alpha to [0, 1]) */
    if (expand && !w->data) tk__clamp_row(tk_image_row(img, y), img->width, w);
  }
}

/* The taps of OpenImageIO's make_kernel("gaussian", 3, 3), one axis: its
 * Gaussian of width 3 (exp(-2 (2x/3)^2)) at -1, 0, 1, normalized (the 2D
 * kernel is their product). */
static void gauss3(float t[3]) {
  const double e = exp(-8.0 / 9.0), s = 1 + 2 * e;
  t[0] = t[2] = (float)(e / s), t[1] = (float)(1 / s);
}

tk_status tk__sharpen(const tk_ctx *ctx, const tk_image *src, float amount, tk_wrap wrap_s, tk_wrap wrap_t,
                      tk_image *out) {
  const int32_t w = src->width, h = src->height;
  const int nc = src->channels;
  tk_image blur = {0};
  tk_status st = tk__image_alloc(ctx, w, h, nc, TK_FORMAT_F32, 0, out);
  if (!st) st = tk__image_alloc(ctx, w, h, nc, TK_FORMAT_F32, 0, &blur);
  if (st) {
    tk_image_free(ctx, &blur);
    tk_image_free(ctx, out);
    return st;
  }
  out->colorspace = src->colorspace, out->alpha = src->alpha;
  float t[3];
  gauss3(t);
  for (int32_t y = 0; y < h; y++) { /* horizontal pass into blur */
    const float *s = tk_image_row(src, y);
    float *d = tk_image_row(&blur, y);
    for (int32_t x = 0; x < w; x++) {
      const float *l = s + (size_t)tk_wrap_index(wrap_s, x - 1, w) * nc, *m = s + (size_t)x * nc,
                  *r = s + (size_t)tk_wrap_index(wrap_s, x + 1, w) * nc;
      for (int c = 0; c < nc; c++) d[(size_t)x * nc + c] = t[0] * l[c] + t[1] * m[c] + t[2] * r[c];
    }
  }
  for (int32_t y = 0; y < h; y++) { /* vertical pass, then src + amount (src - blur) */
    const float *a = tk_image_row(&blur, tk_wrap_index(wrap_t, y - 1, h)), *b = tk_image_row(&blur, y),
                *c = tk_image_row(&blur, tk_wrap_index(wrap_t, y + 1, h));
    const float *s = tk_image_row(src, y);
    float *d = tk_image_row(out, y);
    for (size_t i = 0; i < (size_t)w * nc; i++) {
      const float g = t[0] * a[i] + t[1] * b[i] + t[2] * c[i];
      d[i] = s[i] + amount * (s[i] - g);
    }
  }
  tk_image_free(ctx, &blur);
  return TK_OK;
}
