/* Mip chains: the working copy (float32, linear light, premultiplied), one
 * separable pass per axis per level, then each level back to the input's
 * storage. */
#include "filter.h"
#include "internal.h"

#include <math.h>
#include <string.h>

void tk_mip_opts_init(tk_mip_opts *o) {
  if (!o) return;
  memset(o, 0, sizeof *o);
  o->filter = TK_MIP_BOX;
  o->min_size = 1;
  o->fix_nonfinite = 1;
}

static const char *filter_names[] = {"box", "triangle", "kaiser", "lanczos3", "mitchell", "min", "max"};

const char *tk_mip_filter_name(tk_mip_filter f) {
  return (unsigned)f < 7 ? filter_names[f] : "?";
}

tk_status tk_mip_filter_parse(const char *name, tk_mip_filter *out) {
  for (int i = 0; i < 7; i++)
    if (name && !strcmp(name, filter_names[i])) {
      *out = (tk_mip_filter)i;
      return TK_OK;
    }
  if (name && !strcmp(name, "lanczos")) return *out = TK_MIP_LANCZOS3, TK_OK;
  return TK_ERR_UNSUPPORTED;
}

int32_t tk_mip_level_count(int32_t w, int32_t h, int32_t min_size) {
  if (w < 1 || h < 1) return 0;
  if (min_size < 1) min_size = 1;
  int32_t n = 1;
  while ((w > 1 || h > 1) && n < TK_MAX_LEVELS) {
    int32_t nw = w > 1 ? w / 2 : 1, nh = h > 1 ? h / 2 : 1;
    if ((nw < min_size && nw < w) || (nh < min_size && nh < h)) break;
    w = nw, h = nh, n++;
  }
  return n;
}

void tk_mip_level_size(int32_t w, int32_t h, int32_t level, int32_t *ow, int32_t *oh) {
  for (int32_t k = 0; k < level; k++) w = w > 1 ? w / 2 : 1, h = h > 1 ? h / 2 : 1;
  *ow = w, *oh = h;
}

/* ---- one level -------------------------------------------------------- */

static int use_threads(const tk_ctx *ctx, int64_t work) {
  int t = tk__ctx(ctx)->threads;
  if (work < 65536) return 1; /* not worth waking threads */
  return t;                   /* 0: the OpenMP default (all cores) */
}

/* The weighted sum of one output row, for a channel count known when
 * compiled (the channels of a texel then sit in one vector register). */
#define TK_PASS_H_ROW(NC)                                                      \
  static void pass_h_row_##NC(const float *s, float *d, const tk__axis *ax) {  \
    const int taps = ax->taps;                                                 \
    for (int32_t x = 0; x < ax->dst; x++) {                                    \
      const int32_t *idx = &ax->index[(size_t)x * taps];                       \
      const float *w = &ax->weight[(size_t)x * taps];                          \
      float acc[NC] = {0};                                                     \
      for (int t = 0; t < taps; t++) {                                         \
        const float *p = s + (size_t)idx[t] * NC;                              \
        const float wt = w[t];                                                 \
        for (int c = 0; c < NC; c++) acc[c] += wt * p[c];                      \
      }                                                                        \
      for (int c = 0; c < NC; c++) d[(size_t)x * NC + c] = acc[c];             \
    }                                                                          \
  }
TK_PASS_H_ROW(1)
TK_PASS_H_ROW(2)
TK_PASS_H_ROW(3)
TK_PASS_H_ROW(4)

static void pass_h(const float *src, size_t sstride, float *dst, size_t dstride, int32_t rows,
                   int nc, const tk__axis *ax, int minmax, int threads) {
  const int taps = ax->taps;
  if (!minmax) {
    void (*row)(const float *, float *, const tk__axis *) =
        nc == 1 ? pass_h_row_1 : nc == 2 ? pass_h_row_2 : nc == 3 ? pass_h_row_3 : pass_h_row_4;
#ifdef _OPENMP
#pragma omp parallel for schedule(static) num_threads(threads) if (threads != 1)
#endif
    for (int32_t y = 0; y < rows; y++) row(src + (size_t)y * sstride, dst + (size_t)y * dstride, ax);
    return;
  }
#ifdef _OPENMP
#pragma omp parallel for schedule(static) num_threads(threads) if (threads != 1)
#endif
  for (int32_t y = 0; y < rows; y++) {
    const float *s = src + (size_t)y * sstride;
    float *d = dst + (size_t)y * dstride;
    for (int32_t x = 0; x < ax->dst; x++) {
      const int32_t *idx = &ax->index[(size_t)x * taps];
      const float *w = &ax->weight[(size_t)x * taps];
      float acc[4] = {0, 0, 0, 0};
      if (minmax) {
        int first = 1;
        for (int t = 0; t < taps; t++) {
          if (w[t] == 0) continue;
          const float *p = s + (size_t)idx[t] * nc;
          for (int c = 0; c < nc; c++)
            acc[c] = first ? p[c] : minmax < 0 ? fminf(acc[c], p[c]) : fmaxf(acc[c], p[c]);
          first = 0;
        }
      } else {
        for (int t = 0; t < taps; t++) {
          const float *p = s + (size_t)idx[t] * nc;
          for (int c = 0; c < nc; c++) acc[c] += w[t] * p[c];
        }
      }
      for (int c = 0; c < nc; c++) d[(size_t)x * nc + c] = acc[c];
    }
  }
  (void)threads;
}

static void pass_v(const float *src, size_t sstride, float *dst, size_t dstride, size_t row_values,
                   const tk__axis *ax, int minmax, int threads) {
  const int taps = ax->taps;
#ifdef _OPENMP
#pragma omp parallel for schedule(static) num_threads(threads) if (threads != 1)
#endif
  for (int32_t y = 0; y < ax->dst; y++) {
    const int32_t *idx = &ax->index[(size_t)y * taps];
    const float *w = &ax->weight[(size_t)y * taps];
    float *d = dst + (size_t)y * dstride;
    int first = 1;
    for (int t = 0; t < taps; t++) {
      if (w[t] == 0) continue;
      const float *s = src + (size_t)idx[t] * sstride;
      const float wt = w[t];
      if (minmax) {
        for (size_t i = 0; i < row_values; i++)
          d[i] = first ? s[i] : minmax < 0 ? fminf(d[i], s[i]) : fmaxf(d[i], s[i]);
      } else if (first) {
        for (size_t i = 0; i < row_values; i++) d[i] = wt * s[i];
      } else {
        for (size_t i = 0; i < row_values; i++) d[i] += wt * s[i];
      }
      first = 0;
    }
    if (first) memset(d, 0, row_values * sizeof(float));
  }
  (void)threads;
}

tk_status tk_mip_downsample(const tk_ctx *ctx, const tk_image *src, tk_image *dst,
                            tk_mip_filter filter, tk_wrap wrap_s, tk_wrap wrap_t) {
  if (tk_image_validate(src) || tk_image_validate(dst) || src->format != TK_FORMAT_F32 ||
      dst->format != TK_FORMAT_F32 || src->channels != dst->channels ||
      dst->width > src->width || dst->height > src->height || (unsigned)filter > TK_MIP_MAX)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "mip: downsample needs float32 images of the same channels, dst no larger");
  const int nc = src->channels;
  const int minmax = filter == TK_MIP_MIN ? -1 : filter == TK_MIP_MAX ? 1 : 0;
  const size_t sstride = tk_image_stride(src) / sizeof(float);
  const size_t dstride = tk_image_stride(dst) / sizeof(float);
  tk__axis ax = {0}, ay = {0};
  tk_status st = TK_OK;
  float *tmp = NULL;
  size_t tstride = (size_t)dst->width * nc;
  int threads = use_threads(ctx, (int64_t)src->width * src->height);
  const float *hsrc = src->data;
  size_t hstride = sstride;
  if (dst->width != src->width) { /* horizontal pass into tmp (dst->width x src->height) */
    if ((st = tk__axis_make(ctx, &ax, src->width, dst->width, filter, wrap_s))) goto done;
    tmp = tk_alloc(ctx, sizeof(float) * tstride * (size_t)src->height);
    if (!tmp) {
      st = TK_ERR_NO_MEMORY;
      goto done;
    }
    pass_h(src->data, sstride, tmp, tstride, src->height, nc, &ax, minmax, threads);
    hsrc = tmp;
    hstride = tstride;
  }
  if (dst->height != src->height) {
    if ((st = tk__axis_make(ctx, &ay, src->height, dst->height, filter, wrap_t))) goto done;
    pass_v(hsrc, hstride, dst->data, dstride, tstride, &ay, minmax, threads);
  } else {
    for (int32_t y = 0; y < dst->height; y++)
      memcpy((float *)dst->data + (size_t)y * dstride, hsrc + (size_t)y * hstride, tstride * sizeof(float));
  }
done:
  tk_free(ctx, tmp);
  tk__axis_free(ctx, &ax);
  tk__axis_free(ctx, &ay);
  return st;
}

/* ---- the chain -------------------------------------------------------- */

typedef struct work {
  int nc, has_alpha, premul, normal, data, clamp;
  tk_colorspace space; /* of the working values */
} work;

static float *px(const tk_image *img, int32_t x, int32_t y) {
  return (float *)tk_image_row(img, y) + (size_t)x * img->channels;
}

/* Renormalizes xyz; a zero vector becomes +Z. */
static void renormalize(const tk_image *img) {
  for (int32_t y = 0; y < img->height; y++)
    for (int32_t x = 0; x < img->width; x++) {
      float *p = px(img, x, y);
      double l = sqrt((double)p[0] * p[0] + (double)p[1] * p[1] + (double)p[2] * p[2]);
      if (l > 1e-12) p[0] = (float)(p[0] / l), p[1] = (float)(p[1] / l), p[2] = (float)(p[2] / l);
      else p[0] = 0, p[1] = 0, p[2] = 1;
    }
}

static void clamp_level(const tk_image *img, const work *w) {
  if (!w->clamp) return;
  int nc = w->nc - w->has_alpha;
  for (int32_t y = 0; y < img->height; y++)
    for (int32_t x = 0; x < img->width; x++) {
      float *p = px(img, x, y);
      if (w->has_alpha) p[nc] = p[nc] < 0 ? 0 : p[nc] > 1 ? 1 : p[nc];
      for (int c = 0; c < nc; c++)
        if (p[c] < 0) p[c] = 0;
    }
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
static void keep_coverage(const tk_image *img, const work *w, float thr, double want) {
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

/* The straight-alpha coverage of a working level (premultiplied alpha is
 * still the alpha). */
static double level_coverage(const tk_image *img, const work *w, float thr) {
  return coverage(img, w->nc - 1, 1, thr);
}

/* Converts a working level to the output's storage. */
static tk_status to_output(const tk_ctx *ctx, const tk_image *lvl, const work *w, const tk_image *like,
                           tk_image *out) {
  tk_image view = *lvl, enc = {0};
  view.colorspace = w->space;
  view.alpha = !w->has_alpha ? TK_ALPHA_NONE : w->premul ? TK_ALPHA_PREMULTIPLIED : like->alpha;
  if (w->normal) { /* back to n * 0.5 + 0.5 */
    tk_status s = tk_image_convert_new(ctx, &view, TK_FORMAT_F32, view.channels, view.colorspace,
                                       view.alpha, &enc);
    if (s) return s;
    for (int32_t y = 0; y < enc.height; y++)
      for (int32_t x = 0; x < enc.width; x++) {
        float *p = px(&enc, x, y);
        for (int c = 0; c < 3; c++) p[c] = p[c] * 0.5f + 0.5f;
      }
    view = enc;
  }
  tk_status s = tk_image_convert_new(ctx, &view, like->format, like->channels, like->colorspace,
                                     like->alpha, out);
  tk_image_free(ctx, &enc);
  return s;
}

/* One pass over the working copy: non-finite values (fixed when asked),
 * constant / opaque / monochrome, and the sums for the average. */
static void analyse(const tk_image *w0, const work *w, int fix, tk_mip_info *info, double sum[4]) {
  const int nc = w->nc;
  float first[4];
  memcpy(first, px(w0, 0, 0), sizeof(float) * (size_t)nc);
  int constant = 1, opaque = 1, mono = nc - w->has_alpha >= 3;
  int64_t bad = 0;
  double s[4] = {0, 0, 0, 0};
  for (int32_t y = 0; y < w0->height; y++) {
    float *p = tk_image_row(w0, y);
    double rs[4] = {0, 0, 0, 0}; /* per row, then added: keeps the sum accurate */
    for (int32_t x = 0; x < w0->width; x++, p += nc) {
      for (int c = 0; c < nc; c++) {
        if (!isfinite(p[c])) {
          bad++;
          if (fix) p[c] = 0;
        }
        rs[c] += p[c];
      }
      if (constant)
        for (int c = 0; c < nc; c++) constant &= p[c] == first[c];
      if (opaque && w->has_alpha && p[nc - 1] < 1) opaque = 0;
      if (mono && (p[0] != p[1] || p[1] != p[2])) mono = 0;
    }
    for (int c = 0; c < nc; c++) s[c] += rs[c];
  }
  info->nonfinite = bad;
  info->constant = constant;
  info->opaque = opaque;
  info->monochrome = mono;
  memcpy(sum, s, sizeof s);
}

/* Level 1 of an 8-bit image by the 2x2 box, straight from the bytes (both
 * sides even, so no tap leaves the image and the wrap does not matter):
 * decode through a table, premultiply, average. Also does level 0's analysis
 * on the bytes. Returns 0 when it does not apply. */
static int box_level1_u8(const tk_image *src, const work *w, tk_image *l1, tk_mip_info *info,
                         double sum[4], int threads) {
  const int nc = w->nc, ncol = nc - w->has_alpha;
  float lut[256], alut[256];
  for (int i = 0; i < 256; i++) {
    alut[i] = (float)i * (1.0f / 255.0f);
    lut[i] = w->space == TK_COLOR_LINEAR && !w->data ? tk_srgb_to_linear(alut[i]) : alut[i];
  }
  int32_t ow = l1->width, oh = l1->height;
  /* can_mono is read inside the parallel loop; mono is its reduction, whose
   * private copies start at 1 whatever it held before */
  const int can_mono = ncol >= 3;
  int constant = 1, opaque = 1, mono = can_mono;
  const uint8_t *first = tk_image_row(src, 0);
  double s[4] = {0, 0, 0, 0};
#ifdef _OPENMP
#pragma omp parallel for schedule(static) num_threads(threads) if (threads != 1) \
    reduction(&& : constant, opaque, mono) reduction(+ : s[:4])
#endif
  for (int32_t y = 0; y < oh; y++) {
    const uint8_t *r0 = tk_image_row(src, 2 * y), *r1 = tk_image_row(src, 2 * y + 1);
    float *d = tk_image_row(l1, y);
    double rs[4] = {0, 0, 0, 0};
    int row_const = 1, row_opaque = 1, row_mono = can_mono;
    for (int32_t x = 0; x < ow; x++) {
      const uint8_t *q[4] = {r0 + (size_t)(2 * x) * nc, r0 + (size_t)(2 * x + 1) * nc,
                             r1 + (size_t)(2 * x) * nc, r1 + (size_t)(2 * x + 1) * nc};
      float acc[4] = {0, 0, 0, 0};
      for (int t = 0; t < 4; t++) {
        const uint8_t *p = q[t];
        float a = w->has_alpha ? alut[p[ncol]] : 1.0f;
        for (int c = 0; c < ncol; c++) acc[c] += w->premul ? lut[p[c]] * a : lut[p[c]];
        if (w->has_alpha) {
          acc[ncol] += a;
          row_opaque &= p[ncol] == 255;
        }
        if (row_const) row_const = !memcmp(p, first, (size_t)nc);
        if (row_mono) row_mono = p[0] == p[1] && p[1] == p[2];
      }
      for (int c = 0; c < nc; c++) {
        d[(size_t)x * nc + c] = acc[c] * 0.25f;
        rs[c] += acc[c];
      }
    }
    for (int c = 0; c < nc; c++) s[c] += rs[c];
    constant = constant && row_const;
    opaque = opaque && row_opaque;
    mono = mono && row_mono;
  }
  info->nonfinite = 0;
  info->constant = constant;
  info->opaque = opaque;
  info->monochrome = mono;
  memcpy(sum, s, sizeof s);
  return 1;
}

/* Fraction of texels of an 8-bit image whose alpha is above thr. */
static double coverage_u8(const tk_image *img, float thr) {
  int64_t n = 0;
  for (int32_t y = 0; y < img->height; y++) {
    const uint8_t *r = tk_image_row(img, y);
    for (int32_t x = 0; x < img->width; x++) n += r[(size_t)x * img->channels + img->channels - 1] * (1.0f / 255.0f) > thr;
  }
  return (double)n / ((double)img->width * img->height);
}

void tk_mip_chain_free(const tk_ctx *ctx, tk_mip_chain *chain) {
  if (!chain) return;
  for (int32_t i = 0; i < chain->num_levels; i++) tk_image_free(ctx, &chain->levels[i]);
  memset(chain, 0, sizeof *chain);
}

tk_status tk_mip_build(const tk_ctx *ctx, const tk_image *src, const tk_mip_opts *opts,
                       tk_mip_chain *out) {
  if (!out) return TK_ERR_INVALID_ARG;
  memset(out, 0, sizeof *out);
  if (tk_image_validate(src)) return tk__fail(ctx, TK_ERR_INVALID_ARG, "mip: invalid image view");
  tk_mip_opts defaults;
  tk_mip_opts_init(&defaults);
  if (!opts) opts = &defaults;
  if ((unsigned)opts->filter > TK_MIP_MAX || (unsigned)opts->wrap_s > TK_WRAP_MIRROR ||
      (unsigned)opts->wrap_t > TK_WRAP_MIRROR || opts->alpha_coverage < 0 || opts->alpha_coverage >= 1)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "mip: bad options");
  if (opts->normal_map && src->channels - (src->alpha != TK_ALPHA_NONE) < 3)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "mip: a normal map needs 3 colour channels, this image has %d",
                    src->channels - (src->alpha != TK_ALPHA_NONE));
  /* the input's space */
  tk_colorspace cs = opts->colorspace ? opts->colorspace : src->colorspace;
  if (cs == TK_COLOR_UNKNOWN)
    cs = src->format == TK_FORMAT_U8 || src->format == TK_FORMAT_U16 ? TK_COLOR_SRGB : TK_COLOR_LINEAR;
  if (opts->data || opts->normal_map) cs = TK_COLOR_DATA;
  work w = {0};
  w.nc = src->channels;
  w.has_alpha = src->alpha != TK_ALPHA_NONE;
  w.normal = opts->normal_map;
  w.data = cs == TK_COLOR_DATA;
  w.premul = w.has_alpha && !w.normal; /* colour weighted by alpha */
  /* kernels with negative lobes can overshoot; box, triangle, min, max cannot */
  w.clamp = !w.data && (opts->filter == TK_MIP_KAISER || opts->filter == TK_MIP_LANCZOS3 ||
                        opts->filter == TK_MIP_MITCHELL);
  w.space = cs == TK_COLOR_SRGB ? TK_COLOR_LINEAR : cs;
  tk_image like = *src; /* the output storage: the input's, tagged */
  like.colorspace = cs;
  if (w.normal) like.colorspace = TK_COLOR_DATA;

  int32_t levels = tk_mip_level_count(src->width, src->height, opts->min_size);
  if (opts->max_levels > 0 && opts->max_levels < levels) levels = opts->max_levels;
  tk_status st;
  tk_image w0 = {0}, prev = {0};
  /* level 0: the input itself */
  if ((st = tk_image_convert_new(ctx, src, src->format, src->channels, src->colorspace, src->alpha,
                                 &out->levels[0])))
    return st;
  out->levels[0].colorspace = like.colorspace;
  out->num_levels = 1;
  double sum[4];
  double cov0 = 0;
  int keep_cov = opts->alpha_coverage > 0 && w.has_alpha;
  int32_t k0 = 1; /* the first level the loop below makes */
  /* 8-bit box chains with even sides: level 1 straight from the bytes */
  if (opts->filter == TK_MIP_BOX && src->format == TK_FORMAT_U8 && levels > 1 && !w.normal &&
      src->width % 2 == 0 && src->height % 2 == 0 && !opts->from_level0) {
    tk_image l1;
    if ((st = tk__image_alloc(ctx, &l1, src->width / 2, src->height / 2, w.nc, TK_FORMAT_F32, 0))) goto fail;
    box_level1_u8(src, &w, &l1, &out->info, sum, use_threads(ctx, (int64_t)src->width * src->height));
    if (keep_cov) out->info.coverage = (float)(cov0 = coverage_u8(src, opts->alpha_coverage));
    clamp_level(&l1, &w);
    if (keep_cov) keep_coverage(&l1, &w, opts->alpha_coverage, cov0);
    if ((st = to_output(ctx, &l1, &w, &like, &out->levels[1]))) {
      tk_image_free(ctx, &l1);
      goto fail;
    }
    out->num_levels = 2;
    w0 = l1; /* the level the rest is made from */
    k0 = 2;
  } else {
    /* the working copy */
    tk_image in = *src;
    in.colorspace = cs;
    st = tk_image_convert_new(ctx, &in, TK_FORMAT_F32, src->channels, w.space,
                              w.premul ? TK_ALPHA_PREMULTIPLIED : src->alpha, &w0);
    if (st) goto fail;
    analyse(&w0, &w, opts->fix_nonfinite, &out->info, sum);
  }
  if (out->info.nonfinite && opts->fix_nonfinite)
    tk_log(ctx, TK_LOG_WARNING, "mip: %lld NaN or infinite values set to 0", (long long)out->info.nonfinite);
  if (w.normal)
    for (int32_t y = 0; y < w0.height; y++)
      for (int32_t x = 0; x < w0.width; x++) {
        float *p = px(&w0, x, y);
        for (int c = 0; c < 3; c++) p[c] = p[c] * 2 - 1;
      }
  if (keep_cov && k0 == 1) out->info.coverage = (float)(cov0 = level_coverage(&w0, &w, opts->alpha_coverage));
  prev = w0;
  for (int32_t k = k0; k < levels; k++) {
    tk_image next;
    int32_t lw, lh;
    tk_mip_level_size(src->width, src->height, k, &lw, &lh);
    if ((st = tk__image_alloc(ctx, &next, lw, lh, w.nc, TK_FORMAT_F32, 0))) goto fail;
    const tk_image *from = opts->from_level0 ? &w0 : &prev;
    st = tk_mip_downsample(ctx, from, &next, opts->filter, opts->wrap_s, opts->wrap_t);
    if (!st) {
      clamp_level(&next, &w);
      if (w.normal) renormalize(&next);
      if (keep_cov) keep_coverage(&next, &w, opts->alpha_coverage, cov0);
      st = to_output(ctx, &next, &w, &like, &out->levels[k]);
    }
    if (prev.data != w0.data) tk_image_free(ctx, &prev);
    prev = next;
    if (st) goto fail;
    out->num_levels = k + 1;
    if ((st = tk__progress(ctx, (double)k / (levels - 1)))) goto fail;
  }
  { /* the average of level 0 (alpha-weighted colour, straight) */
    double n = (double)src->width * src->height;
    int ncol = w.nc - w.has_alpha;
    double alpha_sum = w.has_alpha ? sum[w.nc - 1] : n;
    double denom = w.premul ? alpha_sum : n; /* premultiplied colour: the alpha-weighted mean */
    for (int c = 0; c < 3; c++) {
      int from = ncol == 1 ? 0 : c; /* grey is replicated; a missing blue is 0 */
      out->info.average[c] = from < ncol && denom > 0 ? (float)(sum[from] / denom) : 0.0f;
    }
    out->info.average[3] = (float)(alpha_sum / n);
  }
  if (prev.data != w0.data) tk_image_free(ctx, &prev);
  tk_image_free(ctx, &w0);
  return TK_OK;
fail:
  if (prev.data != w0.data) tk_image_free(ctx, &prev);
  tk_image_free(ctx, &w0);
  tk_mip_chain_free(ctx, out);
  return st;
}
