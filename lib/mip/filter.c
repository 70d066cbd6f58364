/* Filter kernels and the per-axis polyphase weight tables. */
#include "filter.h"

#include "internal.h"

#include <math.h>
#include <string.h>

static const double PI = 3.14159265358979323846;

static double sinc(double x) {
  if (fabs(x) < 1e-9) return 1.0;
  return sin(PI * x) / (PI * x);
}

/* Modified Bessel function of the first kind, order 0 (series). */
static double bessel_i0(double x) {
  double sum = 1.0, term = 1.0, q = x * x / 4.0;
  for (int k = 1; k < 50 && term > 1e-16 * sum; k++) {
    term *= q / ((double)k * k);
    sum += term;
  }
  return sum;
}

/* The filter table: each filter's name, its radius in output texels (half
 * the width OpenImageIO gives it, so the shapes are maketx's) and whether it
 * has negative lobes (its results are clamped to the stored range). Box,
 * min and max use the footprint instead of a kernel. */
const tk__filter_desc tk__filters[TK_MIP_FILTER_COUNT] = {
    [TK_MIP_BOX] = {"box", 0.5, 0},
    [TK_MIP_TRIANGLE] = {"triangle", 1.0, 0},
    [TK_MIP_KAISER] = {"kaiser", 3.0, 1},
    [TK_MIP_LANCZOS3] = {"lanczos3", 3.0, 1},
    [TK_MIP_MITCHELL] = {"mitchell", 2.0, 1},
    [TK_MIP_MIN] = {"min", 0.5, 0},
    [TK_MIP_MAX] = {"max", 0.5, 0},
    [TK_MIP_GAUSSIAN] = {"gaussian", 1.5, 0},
    [TK_MIP_CATMULL_ROM] = {"catmull-rom", 2.0, 1},
    [TK_MIP_BLACKMAN_HARRIS] = {"blackman-harris", 1.5, 0},
    [TK_MIP_BSPLINE] = {"b-spline", 2.0, 0},
    [TK_MIP_CUBIC] = {"cubic", 1.0, 0},
};

/* Mitchell-Netravali's cubic with parameters B and C, |x| < 2 (Keys' cubic
 * with a = -C when B = 0, the B-spline when B = 1, C = 0). */
static double bc_cubic(double a, double B, double C) {
  if (a < 1) return ((12 - 9 * B - 6 * C) * a * a * a + (-18 + 12 * B + 6 * C) * a * a + (6 - 2 * B)) / 6;
  if (a < 2)
    return ((-B - 6 * C) * a * a * a + (6 * B + 30 * C) * a * a + (-12 * B - 48 * C) * a + (8 * B + 24 * C)) / 6;
  return 0;
}

/* The kernel at x (in output texels); its scale does not matter, the
 * weights are normalized. */
static double kernel(tk_mip_filter f, double x) {
  double a = fabs(x);
  switch (f) {
  case TK_MIP_TRIANGLE: return a < 1 ? 1 - a : 0;
  case TK_MIP_MITCHELL: return bc_cubic(a, 1.0 / 3.0, 1.0 / 3.0);
  case TK_MIP_CATMULL_ROM: return bc_cubic(a, 0, 0.5);
  case TK_MIP_BSPLINE: return bc_cubic(a, 1, 0);
  case TK_MIP_CUBIC: return a < 1 ? (2 * a - 3) * a * a + 1 : 0;
  case TK_MIP_GAUSSIAN: { /* OIIO: exp(-2 t^2) with t = x / radius */
    const double t = a / 1.5;
    return t < 1 ? exp(-2 * t * t) : 0;
  }
  case TK_MIP_BLACKMAN_HARRIS: { /* the window over [-1.5, 1.5] */
    if (a >= 1.5) return 0;
    const double u = 2 * PI * (x / 1.5 + 1) / 2;
    return 0.35875 - 0.48829 * cos(u) + 0.14128 * cos(2 * u) - 0.01168 * cos(3 * u);
  }
  case TK_MIP_LANCZOS3: return a < 3 ? sinc(a) * sinc(a / 3) : 0;
  case TK_MIP_KAISER: {
    const double alpha = 4.0, r = 3.0;
    if (a >= r) return 0;
    double t = a / r;
    return sinc(a) * bessel_i0(alpha * sqrt(1 - t * t)) / bessel_i0(alpha);
  }
  default: return a <= 0.5 ? 1 : 0;
  }
}

void tk__axis_free(const tk_ctx *ctx, tk__axis *a) {
  tk_free(ctx, a->index);
  tk_free(ctx, a->weight);
  tk_free(ctx, a->first);
  memset(a, 0, sizeof *a);
}

tk_status tk__axis_make(const tk_ctx *ctx, tk__axis *a, int32_t src, int32_t dst,
                        tk_mip_filter filter, tk_wrap wrap) {
  memset(a, 0, sizeof *a);
  double scale = (double)src / dst; /* source texels per output texel */
  /* the kernel's unit: an output texel when shrinking, a source texel when
   * enlarging (tk__resample), so that it interpolates */
  const double unit = scale > 1 ? scale : 1;
  double support = tk__filters[filter].radius * unit;
  int taps = src == dst ? 1 : (int)ceil(2 * support) + 2;
  a->src = src, a->dst = dst, a->taps = taps;
  a->index = tk_alloc(ctx, sizeof(int32_t) * (size_t)dst * (size_t)taps);
  a->weight = tk_alloc(ctx, sizeof(float) * (size_t)dst * (size_t)taps);
  a->first = tk_alloc(ctx, sizeof(int32_t) * (size_t)dst);
  if (!a->index || !a->weight || !a->first) {
    tk__axis_free(ctx, a);
    return TK_ERR_NO_MEMORY;
  }
  int footprint = filter == TK_MIP_BOX || filter == TK_MIP_MIN || filter == TK_MIP_MAX;
  /* the kernel's arguments of the output before: when an output's are the
   * same doubles (every inside output of a 2:1 axis), so are its weights */
  double *args = footprint || src == dst ? NULL : tk_alloc(ctx, sizeof(double) * 2 * (size_t)taps);
  if (!footprint && src != dst && !args) {
    tk__axis_free(ctx, a);
    return TK_ERR_NO_MEMORY;
  }
  int have_prev = 0;
  int lead = taps, trail = taps; /* zero taps at the ends, fewest over all outputs */
  for (int32_t i = 0; i < dst; i++) {
    int32_t *idx = &a->index[(size_t)i * (size_t)taps];
    float *wt = &a->weight[(size_t)i * (size_t)taps];
    if (src == dst) { /* the identity */
      a->first[i] = i, idx[0] = i, wt[0] = 1;
      continue;
    }
    double lo = i * scale, hi = (i + 1) * scale; /* footprint in source coordinates */
    double centre = (lo + hi) / 2;
    int64_t first = (int64_t)floor(centre - support);
    a->first[i] = (int32_t)first;
    for (int t = 0; t < taps; t++) idx[t] = tk_wrap_index(wrap, first + t, src);
    int same = 0;
    if (args) {
      double *arg = args + (size_t)(i & 1) * taps, *prev = args + (size_t)(~i & 1) * taps;
      for (int t = 0; t < taps; t++) arg[t] = ((double)(first + t) + 0.5 - centre) / unit;
      same = have_prev && !memcmp(arg, prev, sizeof(double) * (size_t)taps);
      have_prev = 1;
    }
    if (same) {
      memcpy(wt, wt - taps, sizeof(float) * (size_t)taps);
    } else {
      double sum = 0;
      for (int t = 0; t < taps; t++) {
        double v;
        if (footprint) { /* the overlap of texel [j, j+1] with [lo, hi] */
          const double j = (double)(first + t), o = fmin(hi, j + 1) - fmax(lo, j);
          v = o > 1e-12 ? o : 0;
        } else {
          v = kernel(filter, args[(size_t)(i & 1) * taps + t]);
        }
        wt[t] = (float)v;
        sum += v;
      }
      for (int t = 0; t < taps; t++) {
        if (filter == TK_MIP_MIN || filter == TK_MIP_MAX) wt[t] = wt[t] > 0 ? 1.0f : 0.0f;
        else wt[t] = (float)(wt[t] / sum);
      }
    }
    int l = 0, r = 0;
    while (l < taps && wt[l] == 0) l++;
    while (r < taps - l && wt[taps - 1 - r] == 0) r++;
    if (l < lead) lead = l;
    if (r < trail) trail = r;
  }
  tk_free(ctx, args);
  if (lead + trail >= taps) lead = 0, trail = 0; /* all zero: keep the table */
  if (lead + trail > 0) { /* pack the taps every output uses */
    int nt = taps - lead - trail;
    for (int32_t i = 0; i < dst; i++) {
      memmove(&a->index[(size_t)i * nt], &a->index[(size_t)i * taps + lead], sizeof(int32_t) * nt);
      memmove(&a->weight[(size_t)i * nt], &a->weight[(size_t)i * taps + lead], sizeof(float) * nt);
      a->first[i] += lead;
    }
    a->taps = taps = nt;
  }
  a->lo = dst, a->hi = dst;
  for (int32_t i = 0; i < dst; i++)
    if (a->first[i] >= 0 && a->first[i] + taps <= src) {
      if (a->lo == dst) a->lo = i;
      a->hi = i + 1;
    }
  if (a->lo == dst) a->lo = a->hi = 0;
  a->uniform2 = a->hi > a->lo;
  for (int32_t i = a->lo; i < a->hi && a->uniform2; i++)
    a->uniform2 = a->first[i] == a->first[a->lo] + 2 * (i - a->lo) &&
                  !memcmp(&a->weight[(size_t)i * taps], &a->weight[(size_t)a->lo * taps], sizeof(float) * taps);
  return TK_OK;
}
