/* Alpha coverage kept from level to level: the fraction of texels whose
 * alpha is above a threshold, held at level 0's by scaling each level's
 * alpha (a binary search on the scale, as in Castano's method). */
#include "mip_internal.h"

#include <math.h>

static float *px(const tk_image *img, int32_t x, int32_t y) {
  return (float *)tk_image_row(img, y) + (size_t)x * img->channels;
}

/* Fraction of texels whose (straight) alpha times scale is above thr. */
static double coverage(const tk_image *img, int ac, float scale, float thr) {
  int64_t n = 0;
  for (int32_t y = 0; y < img->height; y++)
    for (int32_t x = 0; x < img->width; x++) n += px(img, x, y)[ac] * scale > thr;
  return (double)n / ((double)img->width * img->height);
}

/* Scales alpha so that the coverage matches `want` (binary search on the
 * scale, as in Castano's method); colour keeps its straight value. */
void tk__keep_coverage(const tk_image *img, const tk__mip_work *w, float thr, double want) {
  int ac = w->nc - 1;
  float lo = 0, hi = 8, best = 1;
  double best_err = fabs(coverage(img, ac, 1, thr) - want);
  for (int it = 0; it < 24; it++) {
    float mid = (lo + hi) / 2;
    double c = coverage(img, ac, mid, thr);
    if (fabs(c - want) < best_err) best_err = fabs(c - want), best = mid;
    if (c < want) lo = mid;
    else hi = mid;
  }
  if (best == 1) return;
  for (int32_t y = 0; y < img->height; y++)
    for (int32_t x = 0; x < img->width; x++) {
      float *p = px(img, x, y);
      float a = p[ac], na = fminf(1.0f, a * best);
      if (w->premul && a > 0)
        for (int c = 0; c < ac; c++) p[c] *= na / a;
      p[ac] = na;
    }
}

