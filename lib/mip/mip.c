/* Mip chains: the working copy (float32, linear light, premultiplied), one
 * separable pass per axis per level, then each level back to the input's
 * storage. */
#include "filter.h"
#include "internal.h"
#include "simd.h"

#include <math.h>
#include <stddef.h>
#include <string.h>
#ifdef _OPENMP
#include <omp.h>
#endif

void tk_mip_opts_init(tk_mip_opts *o) {
  if (!o) return;
  memset(o, 0, sizeof *o);
  o->size = sizeof *o;
  o->min_size = 1; /* the same as 0 */
}

/* The layout of tk_mip_opts first published with a size field: what a
 * caller's struct of size 0 holds. */
#define MIP_OPTS_FIRST_SIZE (offsetof(tk_mip_opts, premultiplied) + sizeof(int))

/* The filter and wrap modes, checked; what names them in a message. */
static tk_status check_filter_wraps(const tk_ctx *ctx, const char *what, tk_mip_filter filter, tk_wrap wrap_s,
                                    tk_wrap wrap_t) {
  if ((unsigned)filter > TK_MIP_MAX)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "mip: %sfilter %d is not a filter", what, (int)filter);
  if ((unsigned)wrap_s > TK_WRAP_MIRROR)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "mip: %swrap_s %d is not a wrap mode", what, (int)wrap_s);
  if ((unsigned)wrap_t > TK_WRAP_MIRROR)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "mip: %swrap_t %d is not a wrap mode", what, (int)wrap_t);
  return TK_OK;
}

/* Every field of the options, checked; the message names the one refused. */
static tk_status check_opts(const tk_ctx *ctx, const tk_mip_opts *o) {
  static const struct {
    const char *name;
    size_t at;
  } flags[] = {{"data", offsetof(tk_mip_opts, data)},
               {"normal_map", offsetof(tk_mip_opts, normal_map)},
               {"from_level0", offsetof(tk_mip_opts, from_level0)},
               {"keep_nonfinite", offsetof(tk_mip_opts, keep_nonfinite)},
               {"borrow_level0", offsetof(tk_mip_opts, borrow_level0)},
               {"premultiplied", offsetof(tk_mip_opts, premultiplied)}};
  tk_status st = check_filter_wraps(ctx, "opts.", o->filter, o->wrap_s, o->wrap_t);
  if (st) return st;
  if ((unsigned)o->colorspace > TK_COLOR_ACESCG)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "mip: opts.colorspace %d is not a colour space", (int)o->colorspace);
  if (!(o->alpha_coverage >= 0 && o->alpha_coverage < 1))
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "mip: opts.alpha_coverage %g is not in [0, 1)",
                    (double)o->alpha_coverage);
  if (o->max_levels < 0)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "mip: opts.max_levels %d is negative", o->max_levels);
  if (o->min_size < 0) return tk__fail(ctx, TK_ERR_INVALID_ARG, "mip: opts.min_size %d is negative", o->min_size);
  if ((unsigned)o->format > TK_FORMAT_F32)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "mip: opts.format %d is not a storage format", (int)o->format);
  for (size_t i = 0; i < sizeof flags / sizeof flags[0]; i++) {
    int v;
    memcpy(&v, (const char *)o + flags[i].at, sizeof v);
    if (v != 0 && v != 1) return tk__fail(ctx, TK_ERR_INVALID_ARG, "mip: opts.%s %d is not 0 or 1", flags[i].name, v);
  }
  return TK_OK;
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

/* What the first pass over level 0 learns, a row at a time (summed in row
 * order at the end, so the totals do not depend on the thread count). */
typedef struct row_stats {
  double sum[4];
  int64_t bad, covered;
  uint8_t constant, opaque, mono, done;
} row_stats;

typedef struct work {
  int nc, has_alpha, premul, normal, data, clamp;
  tk_colorspace space; /* of the working values */
} work;

/* One level made from another, streaming: each output row gathers the source
 * rows of its vertical window (decoded once into a ring when the source is
 * not yet in the working form), filters them vertically into one row, then
 * horizontally into the destination row, which is post-processed and encoded
 * to the output's storage while it is still in cache. Threads take bands of
 * output rows; every row is computed by the same arithmetic whichever thread
 * makes it, so the bytes do not depend on the thread count. */
typedef struct level_job {
  const tk_image *src;    /* the level filtered */
  const tk__conv *decode; /* src storage -> working float; NULL: src is the
                             working float, its rows are read in place */
  int normal_decode;      /* xyz = v * 2 - 1 after decoding */
  int fix;                /* NaN/Inf -> 0 after decoding */
  row_stats *stats;       /* level 0's analysis (src->height rows), or NULL */
  float first_texel[4];   /* for the constant test */
  float cov_thr;          /* > 0: count alpha above it in stats */
  const tk__axis *ax, *ay;
  int minmax;
  tk_image *dst;          /* working float */
  const work *w;          /* post-processing (clamp, renormalize), or NULL */
  const tk__conv *encode; /* working float -> output storage, or NULL */
  tk_image *out;
  tk_image *dst2, *out2;  /* the fused 2:1 box only: the next level too,
                             made from pairs of dst's rows, which are then
                             never stored (dst holds only the size) */
} level_job;

static int thread_count(const tk_ctx *ctx, int64_t work) {
  int t = tk__ctx(ctx)->threads;
  if (work < 65536) return 1; /* not worth waking threads */
#ifdef _OPENMP
  if (t <= 0) t = omp_get_max_threads();
#endif
  return t < 1 ? 1 : t;
}

/* Outputs x0..x1-1 of a horizontal pass through the (wrapped) index table:
 * 0 + w[0] p[0] + w[1] p[1] + ... in tap order, nc channels (a constant
 * where it is inlined). */
TK_INLINE void hrow_indexed(const float *s, float *d, const tk__axis *ax, int nc, int32_t x0, int32_t x1) {
  const int taps = ax->taps;
  for (int32_t x = x0; x < x1; x++) {
    const int32_t *idx = &ax->index[(size_t)x * taps];
    const float *w = &ax->weight[(size_t)x * taps];
    float acc[4] = {0, 0, 0, 0};
    for (int t = 0; t < taps; t++)
      for (int c = 0; c < nc; c++) acc[c] += w[t] * s[(size_t)idx[t] * nc + c];
    for (int c = 0; c < nc; c++) d[(size_t)x * nc + c] = acc[c];
  }
}

/* The horizontal pass of one row, for a channel count known when compiled.
 * Outputs lo..hi-1 read their taps contiguously; the others through the
 * index table. Every output is 0 + w[0] p[0] + w[1] p[1] + ... in tap
 * order, whichever path makes it. */
#define TK_HROW_BODY(NC)                                                       \
  TK_INLINE void hrow_##NC##_body(const float *s, float *d, const tk__axis *ax) { \
    const int taps = ax->taps;                                                 \
    hrow_indexed(s, d, ax, NC, 0, ax->lo);                                     \
    for (int32_t x = ax->lo; x < ax->hi; x++) {                                \
      const float *p = s + (size_t)ax->first[x] * NC;                          \
      const float *w = &ax->weight[(size_t)x * taps];                          \
      float acc[NC] = {0};                                                     \
      for (int t = 0; t < taps; t++)                                           \
        for (int c = 0; c < NC; c++) acc[c] += w[t] * p[(size_t)t * NC + c];   \
      for (int c = 0; c < NC; c++) d[(size_t)x * NC + c] = acc[c];             \
    }                                                                          \
    hrow_indexed(s, d, ax, NC, ax->hi, ax->dst);                               \
  }
#define TK_HROW(NC)                                                            \
  TK_HROW_BODY(NC)                                                             \
  TK_SIMD_VOID(hrow_##NC, (const float *s, float *d, const tk__axis *ax), (s, d, ax))
TK_HROW(1)
TK_HROW(2)
TK_HROW_BODY(3)

/* RGBA: two outputs per 8-float vector in the contiguous part. */
TK_INLINE void hrow_4_pairs(const float *s, float *d, const tk__axis *ax) {
  const int taps = ax->taps;
  int32_t x = 0;
  for (int pass = 0; pass < 3; pass++) {
    int32_t end = pass == 0 ? ax->lo : pass == 1 ? ax->hi : ax->dst;
    if (pass == 1)
      for (; x + 8 <= end; x += 8) { /* four pairs: independent sums hide the latency */
        tk_v8f acc[4] = {{0}};
        for (int t = 0; t < taps; t++)
          for (int k = 0; k < 4; k++) {
            const int32_t xa = x + 2 * k;
            tk_v4f a = *(const tk_v4f *)(s + (size_t)(ax->first[xa] + t) * 4);
            tk_v4f b = *(const tk_v4f *)(s + (size_t)(ax->first[xa + 1] + t) * 4);
            const float wa = ax->weight[(size_t)xa * taps + t], wb = ax->weight[(size_t)(xa + 1) * taps + t];
            tk_v8f v = __builtin_shufflevector(a, b, 0, 1, 2, 3, 4, 5, 6, 7);
            tk_v8f wv = {wa, wa, wa, wa, wb, wb, wb, wb};
            acc[k] += wv * v;
          }
        for (int k = 0; k < 4; k++) *(tk_v8f *)(d + (size_t)(x + 2 * k) * 4) = acc[k];
      }
    if (pass == 1)
      for (; x + 2 <= end; x += 2) {
        const float *p0 = s + (size_t)ax->first[x] * 4, *p1 = s + (size_t)ax->first[x + 1] * 4;
        const float *w0 = &ax->weight[(size_t)x * taps], *w1 = w0 + taps;
        tk_v8f acc = {0, 0, 0, 0, 0, 0, 0, 0};
        for (int t = 0; t < taps; t++) {
          tk_v4f a = *(const tk_v4f *)(p0 + 4 * t), b = *(const tk_v4f *)(p1 + 4 * t);
          tk_v8f v = __builtin_shufflevector(a, b, 0, 1, 2, 3, 4, 5, 6, 7);
          tk_v8f wv = {w0[t], w0[t], w0[t], w0[t], w1[t], w1[t], w1[t], w1[t]};
          acc += wv * v;
        }
        *(tk_v8f *)(d + (size_t)x * 4) = acc;
      }
    hrow_indexed(s, d, ax, 4, x, end);
    x = end;
  }
}

/* The 2:1 horizontal pass of outputs whose weights are shared, by
 * pieces of HP outputs: the piece's texels split into the even and the odd
 * ones (4 channels each), so that tap t of four consecutive outputs is one
 * contiguous 16-float load (even taps from the even texels, odd taps from
 * the odd); output j = 0 + w[0] p[2j] + w[1] p[2j + 1] + ... per channel, as
 * hrow_4's and hrow_3's sums. Nothing past the piece's last texel is read. */
enum { HP = 128, HP_TAPS = 64 }; /* outputs a piece; taps at most (callers check) */

/* Texels 0..n-1 of 4 channels at q into ev (the even ones) and od; by
 * 16-float vectors (split_4) or 8-float ones (split_4_v8). */
TK_INLINE void split_4_tail(const float *q, int32_t n, float *ev, float *od, int32_t i) {
  for (; 2 * i < n; i++) {
    memcpy(ev + 4 * i, q + 8 * i, 4 * sizeof(float));
    if (2 * i + 1 < n) memcpy(od + 4 * i, q + 8 * i + 4, 4 * sizeof(float));
  }
}
TK_INLINE void split_4(const float *q, int32_t n, float *ev, float *od) {
  int32_t i = 0;
  for (; 2 * i + 8 <= n; i += 4) {
    const tk_v16f a = *(const tk_v16f *)(q + 8 * i), b = *(const tk_v16f *)(q + 8 * i + 16);
    *(tk_v16f *)(ev + 4 * i) = __builtin_shufflevector(a, b, 0, 1, 2, 3, 8, 9, 10, 11, 16, 17, 18, 19, 24, 25, 26, 27);
    *(tk_v16f *)(od + 4 * i) = __builtin_shufflevector(a, b, 4, 5, 6, 7, 12, 13, 14, 15, 20, 21, 22, 23, 28, 29, 30, 31);
  }
  split_4_tail(q, n, ev, od, i);
}
TK_INLINE void split_4_v8(const float *q, int32_t n, float *ev, float *od) {
  int32_t i = 0;
  for (; 2 * i + 4 <= n; i += 2) {
    const tk_v8f a = *(const tk_v8f *)(q + 8 * i), b = *(const tk_v8f *)(q + 8 * i + 8);
    *(tk_v8f *)(ev + 4 * i) = __builtin_shufflevector(a, b, 0, 1, 2, 3, 8, 9, 10, 11);
    *(tk_v8f *)(od + 4 * i) = __builtin_shufflevector(a, b, 4, 5, 6, 7, 12, 13, 14, 15);
  }
  split_4_tail(q, n, ev, od, i);
}

/* The same from texels of 3 channels, widened to 4 (the fourth 0). */
TK_INLINE void split_3(const float *q, int32_t n, float *ev, float *od) {
  const tk_v16i keep = {-1, -1, -1, 0, -1, -1, -1, 0, -1, -1, -1, 0, -1, -1, -1, 0};
  int32_t i = 0;
  for (; 2 * i + 16 <= n; i += 8) { /* 16 texels: 3 loads, 2 even and 2 odd vectors */
    const tk_v16f a = *(const tk_v16f *)(q + 6 * i), b = *(const tk_v16f *)(q + 6 * i + 16),
                  c = *(const tk_v16f *)(q + 6 * i + 32);
    const tk_v16f e0 = __builtin_shufflevector(a, b, 0, 1, 2, 0, 6, 7, 8, 0, 12, 13, 14, 0, 18, 19, 20, 0);
    const tk_v16f o0 = __builtin_shufflevector(a, b, 3, 4, 5, 0, 9, 10, 11, 0, 15, 16, 17, 0, 21, 22, 23, 0);
    const tk_v16f e1 = __builtin_shufflevector(b, c, 8, 9, 10, 0, 14, 15, 16, 0, 20, 21, 22, 0, 26, 27, 28, 0);
    const tk_v16f o1 = __builtin_shufflevector(b, c, 11, 12, 13, 0, 17, 18, 19, 0, 23, 24, 25, 0, 29, 30, 31, 0);
    *(tk_v16i *)(ev + 4 * i) = (tk_v16i)e0 & keep, *(tk_v16i *)(od + 4 * i) = (tk_v16i)o0 & keep;
    *(tk_v16i *)(ev + 4 * i + 16) = (tk_v16i)e1 & keep, *(tk_v16i *)(od + 4 * i + 16) = (tk_v16i)o1 & keep;
  }
  for (; i < n; i++) { /* texel i of the rest: even or odd */
    if (2 * i >= n) break;
    for (int c = 0; c < 3; c++) ev[4 * i + c] = q[6 * i + c];
    ev[4 * i + 3] = 0;
    if (2 * i + 1 < n) {
      for (int c = 0; c < 3; c++) od[4 * i + c] = q[6 * i + 3 + c];
      od[4 * i + 3] = 0;
    }
  }
}

/* m outputs of 4 channels into d from a piece's even and odd texels, by
 * vectors VT of VN floats (VN / 4 outputs): hrow_split (16) and
 * hrow_split_v8 (8). */
#define TK_HROW_SPLIT(NAME, VT, VN)                                            \
  TK_INLINE void NAME(const float *ev, const float *od, const float *w, int taps, float *d, int32_t m) { \
    int32_t x = 0;                                                             \
    for (; x + VN <= m; x += VN) { /* taps in pairs: an even one, an odd one */ \
      VT acc[4] = {{0}};                                                       \
      const float *e = ev + 4 * x, *o = od + 4 * x;                            \
      int t = 0;                                                               \
      for (; t + 2 <= taps; t += 2, e += 4, o += 4) {                          \
        const float w0 = w[t], w1 = w[t + 1];                                  \
        for (int k = 0; k < 4; k++) acc[k] += w0 * *(const VT *)(e + VN * k);  \
        for (int k = 0; k < 4; k++) acc[k] += w1 * *(const VT *)(o + VN * k);  \
      }                                                                        \
      if (t < taps)                                                            \
        for (int k = 0; k < 4; k++) acc[k] += w[t] * *(const VT *)(e + VN * k); \
      for (int k = 0; k < 4; k++) *(VT *)(d + 4 * x + VN * k) = acc[k];        \
    }                                                                          \
    for (; x + VN / 4 <= m; x += VN / 4) {                                     \
      VT acc = {0};                                                            \
      for (int t = 0; t < taps; t++) acc += w[t] * *(const VT *)((t & 1 ? od : ev) + 4 * (x + (t >> 1))); \
      *(VT *)(d + 4 * x) = acc;                                                \
    }                                                                          \
    for (; x < m; x++) {                                                       \
      float acc[4] = {0, 0, 0, 0};                                             \
      for (int t = 0; t < taps; t++)                                           \
        for (int c = 0; c < 4; c++) acc[c] += w[t] * (t & 1 ? od : ev)[4 * (x + (t >> 1)) + c]; \
      for (int c = 0; c < 4; c++) d[4 * x + c] = acc[c];                       \
    }                                                                          \
  }
TK_HROW_SPLIT(hrow_split, tk_v16f, 16)
TK_HROW_SPLIT(hrow_split_v8, tk_v8f, 8)

/* RGBA: inside a 2:1 axis whose outputs share their weights, by pieces split
 * into even and odd texels (8-float vectors for the baseline and AVX2, 16
 * for AVX-512); otherwise two outputs a vector (hrow_4_pairs). */
#define TK_HROW4_BODY(NAME, SPLIT, HSPLIT)                                     \
  TK_INLINE void NAME(const float *s, float *d, const tk__axis *ax) {         \
    if (!ax->uniform2 || ax->taps > HP_TAPS) {                                 \
      hrow_4_pairs(s, d, ax);                                                  \
      return;                                                                  \
    }                                                                          \
    const int taps = ax->taps;                                                 \
    const int32_t lo = ax->lo, hi = ax->hi;                                    \
    hrow_indexed(s, d, ax, 4, 0, lo);                                          \
    hrow_indexed(s, d, ax, 4, hi, ax->dst);                                    \
    float ev[(HP + HP_TAPS / 2) * 4], od[(HP + HP_TAPS / 2) * 4];              \
    const float *w = &ax->weight[(size_t)lo * taps], *p = s + (size_t)ax->first[lo] * 4; \
    for (int32_t x0 = 0; x0 < hi - lo; x0 += HP) {                             \
      const int32_t m = hi - lo - x0 < HP ? hi - lo - x0 : HP;                 \
      SPLIT(p + (size_t)x0 * 8, 2 * (m - 1) + taps, ev, od);                   \
      HSPLIT(ev, od, w, taps, d + (size_t)(lo + x0) * 4, m);                   \
    }                                                                          \
  }
TK_HROW4_BODY(hrow_4_body, split_4_v8, hrow_split_v8)
TK_HROW4_BODY(hrow_4_wide_body, split_4, hrow_split)
TK_SIMD_VOID3(hrow_4, hrow_4_wide, (const float *s, float *d, const tk__axis *ax), (s, d, ax))

/* RGB on AVX-512, the same: the pieces widened to four channels as they are
 * split, and the outputs' three channels kept; the same sums as hrow_3's. */
TK_INLINE void hrow_3_wide_body(const float *s, float *d, const tk__axis *ax) {
  const int taps = ax->taps;
  if (!ax->uniform2 || taps > HP_TAPS) {
    hrow_3_body(s, d, ax);
    return;
  }
  const int32_t lo = ax->lo, hi = ax->hi;
  hrow_indexed(s, d, ax, 3, 0, lo);
  hrow_indexed(s, d, ax, 3, hi, ax->dst);
  float ev[(HP + HP_TAPS / 2) * 4], od[(HP + HP_TAPS / 2) * 4], out[HP * 4];
  const float *w = &ax->weight[(size_t)lo * taps], *p = s + (size_t)ax->first[lo] * 3;
  for (int32_t x0 = 0; x0 < hi - lo; x0 += HP) {
    const int32_t m = hi - lo - x0 < HP ? hi - lo - x0 : HP;
    split_3(p + (size_t)x0 * 6, 2 * (m - 1) + taps, ev, od);
    hrow_split(ev, od, w, taps, out, m);
    float *dx = d + (size_t)(lo + x0) * 3;
    int32_t i = 0;
    for (; i + 16 <= m; i += 16) { /* 16 outputs: 4 vectors of RGBA to 3 of RGB */
      const tk_v16f q0 = *(const tk_v16f *)(out + 4 * i), q1 = *(const tk_v16f *)(out + 4 * i + 16),
                    q2 = *(const tk_v16f *)(out + 4 * i + 32), q3 = *(const tk_v16f *)(out + 4 * i + 48);
      *(tk_v16f *)(dx + 3 * i) = __builtin_shufflevector(q0, q1, 0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14, 16, 17, 18, 20);
      *(tk_v16f *)(dx + 3 * i + 16) =
          __builtin_shufflevector(q1, q2, 5, 6, 8, 9, 10, 12, 13, 14, 16, 17, 18, 20, 21, 22, 24, 25);
      *(tk_v16f *)(dx + 3 * i + 32) =
          __builtin_shufflevector(q2, q3, 10, 12, 13, 14, 16, 17, 18, 20, 21, 22, 24, 25, 26, 28, 29, 30);
    }
    for (; i < m; i++) dx[3 * i] = out[4 * i], dx[3 * i + 1] = out[4 * i + 1], dx[3 * i + 2] = out[4 * i + 2];
  }
}
TK_SIMD_VOID3(hrow_3, hrow_3_wide, (const float *s, float *d, const tk__axis *ax), (s, d, ax))

static void hrow_minmax(const float *s, float *d, const tk__axis *ax, int nc, int minmax) {
  const int taps = ax->taps;
  for (int32_t x = 0; x < ax->dst; x++) {
    const int32_t *idx = &ax->index[(size_t)x * taps];
    const float *w = &ax->weight[(size_t)x * taps];
    float acc[4] = {0, 0, 0, 0};
    int first = 1;
    for (int t = 0; t < taps; t++) {
      if (w[t] == 0) continue;
      const float *p = s + (size_t)idx[t] * nc;
      for (int c = 0; c < nc; c++)
        acc[c] = first ? p[c] : minmax < 0 ? fminf(acc[c], p[c]) : fmaxf(acc[c], p[c]);
      first = 0;
    }
    for (int c = 0; c < nc; c++) d[(size_t)x * nc + c] = acc[c];
  }
}

/* The vertical pass: d = 0 + w[0] rows[0] + w[1] rows[1] + ..., n values,
 * in vectors VT of W floats: eight independent sums at a time hide the adds'
 * latency (each value's own sum stays in tap order), then one vector, then
 * single values. The caller leaves out taps of weight 0. */
#define TK_VSUM_BODY(NAME, VT, W)                                              \
  TK_INLINE void NAME##_body(const float *const *rows, const float *w, int taps, size_t n, float *d) { \
    size_t i = 0;                                                              \
    for (; i + 8 * W <= n; i += 8 * W) {                                       \
      VT a[8] = {{0}};                                                         \
      for (int t = 0; t < taps; t++)                                           \
        for (int k = 0; k < 8; k++) a[k] += w[t] * *(const VT *)(rows[t] + i + W * k); \
      for (int k = 0; k < 8; k++) *(VT *)(d + i + W * k) = a[k];               \
    }                                                                          \
    for (; i + W <= n; i += W) {                                               \
      VT a = {0};                                                              \
      for (int t = 0; t < taps; t++) a += w[t] * *(const VT *)(rows[t] + i);   \
      *(VT *)(d + i) = a;                                                      \
    }                                                                          \
    for (; i < n; i++) {                                                       \
      float a = 0;                                                             \
      for (int t = 0; t < taps; t++) a += w[t] * rows[t][i];                   \
      d[i] = a;                                                                \
    }                                                                          \
  }
TK_VSUM_BODY(vsum, tk_v8f, 8)
TK_VSUM_BODY(vsum_wide, tk_v16f, 16) /* AVX-512 */
TK_SIMD_VOID3(vsum, vsum_wide, (const float *const *rows, const float *w, int taps, size_t n, float *d),
              (rows, w, taps, n, d))

/* Two vertical sums at once (two output rows whose windows overlap): each
 * chunk of the shared rows comes from the second-level cache once for both;
 * every value is the same sum, in the same order, as vsum's. Four sums per
 * row at a time, then one, then single values. */
#define TK_VSUM2_BODY(NAME, VT, W)                                             \
  TK_INLINE void NAME##_body(const float *const *ra, const float *wa, int na, const float *const *rb, \
                             const float *wb, int nb, size_t n, float *da, float *db) { \
    size_t i = 0;                                                              \
    for (; i + 4 * W <= n; i += 4 * W) {                                       \
      VT a[4] = {{0}}, b[4] = {{0}};                                           \
      for (int t = 0; t < na; t++)                                             \
        for (int k = 0; k < 4; k++) a[k] += wa[t] * *(const VT *)(ra[t] + i + W * k); \
      for (int t = 0; t < nb; t++)                                             \
        for (int k = 0; k < 4; k++) b[k] += wb[t] * *(const VT *)(rb[t] + i + W * k); \
      for (int k = 0; k < 4; k++) *(VT *)(da + i + W * k) = a[k], *(VT *)(db + i + W * k) = b[k]; \
    }                                                                          \
    for (; i + W <= n; i += W) {                                               \
      VT a = {0}, b = {0};                                                     \
      for (int t = 0; t < na; t++) a += wa[t] * *(const VT *)(ra[t] + i);      \
      for (int t = 0; t < nb; t++) b += wb[t] * *(const VT *)(rb[t] + i);      \
      *(VT *)(da + i) = a, *(VT *)(db + i) = b;                                \
    }                                                                          \
    for (; i < n; i++) {                                                       \
      float a = 0, b = 0;                                                      \
      for (int t = 0; t < na; t++) a += wa[t] * ra[t][i];                      \
      for (int t = 0; t < nb; t++) b += wb[t] * rb[t][i];                      \
      da[i] = a, db[i] = b;                                                    \
    }                                                                          \
  }
TK_VSUM2_BODY(vsum2, tk_v8f, 8)
TK_VSUM2_BODY(vsum2_wide, tk_v16f, 16) /* AVX-512 */
TK_SIMD_VOID3(vsum2, vsum2_wide,
              (const float *const *ra, const float *wa, int na, const float *const *rb, const float *wb, int nb,
               size_t n, float *da, float *db),
              (ra, wa, na, rb, wb, nb, n, da, db))

/* Four vertical sums at once, of four output rows whose windows step by two
 * rows through rows[] with the same weights (output o: rows[2o + t] for
 * t < taps, 2:1 inside the image): each chunk of a row is loaded once for
 * all the outputs whose windows hold it. Every value is the same sum, in the
 * same order, as vsum's. V vectors per output and chunk. */
#define TK_VSUM4_BODY(NAME, VT, W, V)                                          \
  TK_INLINE void NAME##_body(const float *const *rows, const float *w, int taps, size_t n, float *const *d) { \
    size_t i = 0;                                                              \
    for (; i + V * W <= n; i += V * W) {                                       \
      VT a[4][V] = {{{0}}};                                                    \
      for (int p = 0; p < taps + 6; p++) {                                     \
        VT x[V];                                                               \
        for (int v = 0; v < V; v++) x[v] = *(const VT *)(rows[p] + i + W * v); \
        _Pragma("GCC unroll 4") for (int o = 0; o < 4; o++) {                  \
          const int t = p - 2 * o;                                             \
          if (t >= 0 && t < taps)                                              \
            for (int v = 0; v < V; v++) a[o][v] += w[t] * x[v];                \
        }                                                                      \
      }                                                                        \
      for (int o = 0; o < 4; o++)                                              \
        for (int v = 0; v < V; v++) *(VT *)(d[o] + i + W * v) = a[o][v];      \
    }                                                                          \
    for (; i + W <= n; i += W)                                                 \
      for (int o = 0; o < 4; o++) {                                            \
        VT a = {0};                                                            \
        for (int t = 0; t < taps; t++) a += w[t] * *(const VT *)(rows[2 * o + t] + i); \
        *(VT *)(d[o] + i) = a;                                                 \
      }                                                                        \
    for (; i < n; i++)                                                         \
      for (int o = 0; o < 4; o++) {                                            \
        float a = 0;                                                           \
        for (int t = 0; t < taps; t++) a += w[t] * rows[2 * o + t][i];         \
        d[o][i] = a;                                                           \
      }                                                                        \
  }
TK_VSUM4_BODY(vsum4, tk_v8f, 8, 2)
TK_VSUM4_BODY(vsum4_wide, tk_v16f, 16, 4) /* AVX-512: 16 sums in registers */
TK_SIMD_VOID3(vsum4, vsum4_wide, (const float *const *rows, const float *w, int taps, size_t n, float *const *d),
              (rows, w, taps, n, d))

static void vrow(const float *const *rows, const float *w, int taps, size_t n, float *d, int minmax) {
  if (!taps) {
    memset(d, 0, n * sizeof(float));
  } else if (!minmax) {
    vsum(rows, w, taps, n, d);
  } else {
    for (size_t i = 0; i < n; i++) {
      float v = rows[0][i];
      for (int t = 1; t < taps; t++) v = minmax < 0 ? fminf(v, rows[t][i]) : fmaxf(v, rows[t][i]);
      d[i] = v;
    }
  }
}

/* Renormalizes the xyz of n texels; a zero vector becomes +Z. */
static void renormalize_row(float *p, int32_t n, int nc) {
  for (int32_t x = 0; x < n; x++, p += nc) {
    double l = sqrt((double)p[0] * p[0] + (double)p[1] * p[1] + (double)p[2] * p[2]);
    if (l > 1e-12) p[0] = (float)(p[0] / l), p[1] = (float)(p[1] / l), p[2] = (float)(p[2] / l);
    else p[0] = 0, p[1] = 0, p[2] = 1;
  }
}

/* Every value through a per-channel [lo, hi] (NaN kept), the channel
 * pattern repeating every nc values: written as a flat loop over values so
 * that it is vectorized; RGBA by vectors of VT (VN floats: a whole number of
 * texels) with the bounds in registers. 8 floats for the baseline and AVX2
 * (GCC splits 16-float comparisons into scalar code there), 16 for AVX-512. */
#define TK_CLAMP_BODY(NAME, VT, VI, VN)                                        \
  TK_INLINE void NAME##_body(float *p, size_t nv, int nc, const float *lo, const float *hi) { \
    size_t i = 0;                                                              \
    int same = 1; /* one bound for every channel (no alpha): a flat loop */    \
    for (int c = 1; c < nc; c++) same &= lo[c] == lo[0] && hi[c] == hi[0];     \
    if (same) {                                                                \
      const float l = lo[0], h = hi[0];                                        \
      for (; i < nv; i++) {                                                    \
        float v = p[i];                                                        \
        v = v < l ? l : v;                                                     \
        p[i] = v > h ? h : v;                                                  \
      }                                                                        \
      return;                                                                  \
    }                                                                          \
    if (nc == 4) { /* the common case */                                       \
      VT l, h;                                                                 \
      for (int k = 0; k < VN; k++) l[k] = lo[k % 4], h[k] = hi[k % 4];         \
      for (; i + VN <= nv; i += VN) { /* v < l ? l : v, then v > h ? h : v (NaN kept) */ \
        VT v = *(VT *)(p + i);                                                 \
        const VI below = v < l;                                                \
        v = (VT)(((VI)l & below) | ((VI)v & ~below));                          \
        const VI above = v > h;                                                \
        v = (VT)(((VI)h & above) | ((VI)v & ~above));                          \
        *(VT *)(p + i) = v;                                                    \
      }                                                                        \
    } else if (nc == 2) {                                                      \
      for (; i + 2 <= nv; i += 2)                                              \
        for (int c = 0; c < 2; c++) {                                          \
          float v = p[i + c];                                                  \
          v = v < lo[c] ? lo[c] : v;                                           \
          p[i + c] = v > hi[c] ? hi[c] : v;                                    \
        }                                                                      \
    }                                                                          \
    for (; i < nv; i++) { /* the rest (i is a whole number of texels) */       \
      float v = p[i];                                                          \
      int c = (int)(i % (size_t)nc);                                           \
      v = v < lo[c] ? lo[c] : v;                                               \
      p[i] = v > hi[c] ? hi[c] : v;                                            \
    }                                                                          \
  }
TK_CLAMP_BODY(clamp_values, tk_v8f, tk_v8i, 8)
TK_CLAMP_BODY(clamp_values_wide, tk_v16f, tk_v16i, 16) /* AVX-512 */
TK_SIMD_VOID3(clamp_values, clamp_values_wide, (float *p, size_t nv, int nc, const float *lo, const float *hi),
              (p, nv, nc, lo, hi))

/* Kernels with negative lobes overshoot: alpha back to [0, 1], colour >= 0. */
static void clamp_row(float *p, int32_t n, const work *w) {
  float lo[4] = {0, 0, 0, 0}, hi[4] = {INFINITY, INFINITY, INFINITY, INFINITY};
  if (w->has_alpha) hi[w->nc - 1] = 1;
  clamp_values(p, (size_t)n * w->nc, w->nc, lo, hi);
}

/* Post-processing and encoding of one finished working row. tmp: the row's
 * values plus width * 8 floats of conversion scratch. */
static void finish_row_at(const level_job *j, float *row, int32_t n, void *out_row, float *tmp) {
  if (j->w && j->w->clamp) clamp_row(row, n, j->w);
  if (j->w && j->w->normal) renormalize_row(row, n, j->w->nc);
  if (!j->encode) return;
  const float *from = row;
  const int nc = j->dst->channels;
  const size_t nv = (size_t)n * (size_t)nc;
  if (j->w && j->w->normal) { /* back to n * 0.5 + 0.5 */
    for (size_t i = 0; i < nv; i++) tmp[i] = row[i];
    for (int32_t x = 0; x < n; x++)
      for (int c = 0; c < 3; c++) tmp[(size_t)x * nc + c] = tmp[(size_t)x * nc + c] * 0.5f + 0.5f;
    from = tmp;
  }
  tk__conv_row(j->encode, from, out_row, (size_t)n, tmp + nv);
}

static void finish_row(const level_job *j, int32_t y, float *tmp) {
  finish_row_at(j, tk_image_row(j->dst, y), j->dst->width, j->out ? tk_image_row(j->out, y) : NULL, tmp);
}

/* A row's statistics, gathered over one or more pieces of the row (in
 * order, every piece but the last a multiple of 16 texels): the sums in four
 * sets of double accumulators; each block of 16 texels adds to set j the
 * float sum (t[j] + t[4 + j]) + (t[8 + j] + t[12 + j]) of its texels j mod 4,
 * and the texels of a piece's tail go to set 0 (a fixed order, so the result
 * depends neither on SIMD nor on the pieces);
 * the flags compare bit patterns ("constant" means bitwise equal texels). */
typedef struct stats_acc {
  double s[4][4]; /* [set][channel] */
  uint32_t differ, notmono, below;
  int64_t covered, bad;
} stats_acc;

#define TK_ROW_STATS_BODY(NC)                                                  \
  TK_INLINE void stats_add_##NC##_body(const float *q, int32_t n, int has_a, const float *first, stats_acc *acc) { \
    const int ncol = NC - has_a;                                               \
    double s[4][NC];                                                           \
    for (int k = 0; k < 4; k++)                                                \
      for (int c = 0; c < NC; c++) s[k][c] = acc->s[k][c];                     \
    int32_t x = 0;                                                             \
    for (; x + 16 <= n; x += 16) {                                             \
      const float *p = q + (size_t)x * NC;                                     \
      for (int k = 0; k < 4; k++)                                              \
        for (int c = 0; c < NC; c++)                                           \
          s[k][c] += (p[k * NC + c] + p[(4 + k) * NC + c]) + (p[(8 + k) * NC + c] + p[(12 + k) * NC + c]); \
    }                                                                          \
    for (; x < n; x++)                                                         \
      for (int c = 0; c < NC; c++) s[0][c] += q[(size_t)x * NC + c];           \
    for (int k = 0; k < 4; k++)                                                \
      for (int c = 0; c < NC; c++) acc->s[k][c] = s[k][c];                     \
    uint32_t f[NC], differ = 0, notmono = 0, below = 0;                        \
    memcpy(f, first, sizeof f);                                                \
    const uint32_t *u = (const uint32_t *)(const void *)q;                     \
    x = 0;                                                                     \
    if (NC == 4) { /* two texels per 8-lane vector */                          \
      const tk_v8u fv = {f[0], f[1], f[2], f[3 % NC], f[0], f[1], f[2], f[3 % NC]}; \
      const tk_v8u am = {0, 0, 0, has_a ? ~0u : 0, 0, 0, 0, has_a ? ~0u : 0};  \
      const tk_v8u mm = {~0u, ~0u, 0, 0, ~0u, ~0u, 0, 0};                      \
      const tk_v8i one = {0x3f800000, 0x3f800000, 0x3f800000, 0x3f800000,      \
                          0x3f800000, 0x3f800000, 0x3f800000, 0x3f800000};     \
      tk_v8u d = {0}, b = {0}, m = {0};                                        \
      for (; x + 2 <= n; x += 2, u += 8) {                                     \
        tk_v8u v = *(const tk_v8u *)u;                                         \
        d |= v ^ fv;                                                           \
        b |= (tk_v8u)((tk_v8i)v < one) & am;                                   \
        m |= (v ^ __builtin_shufflevector(v, v, 1, 2, 3, 3, 5, 6, 7, 7)) & mm; \
      }                                                                        \
      for (int k = 0; k < 8; k++) differ |= d[k], below |= b[k], notmono |= m[k]; \
    }                                                                          \
    for (; x < n; x++, u += NC) {                                              \
      for (int c = 0; c < NC; c++) differ |= u[c] ^ f[c];                      \
      if (has_a) below |= (uint32_t)((int32_t)u[ncol] < 0x3f800000); /* alpha < 1 */ \
      if (NC >= 3) notmono |= (u[0] ^ u[1]) | (u[1] ^ u[2]);                   \
    }                                                                          \
    acc->differ |= differ, acc->notmono |= notmono, acc->below |= below;       \
  }
#define TK_ROW_STATS(NC)                                                       \
  TK_ROW_STATS_BODY(NC)                                                        \
  TK_SIMD_VOID(stats_add_##NC, (const float *q, int32_t n, int has_a, const float *first, stats_acc *acc), \
               (q, n, has_a, first, acc))
TK_ROW_STATS(1)
TK_ROW_STATS(2)
TK_ROW_STATS_BODY(3)
TK_ROW_STATS(4)

/* RGB on AVX-512: a block of 16 texels is four groups of 12 floats (4
 * texels), and set k's channel c is float 3k + c of every group, so the
 * block's sums are the first 12 lanes of (g0 + g1) + (g2 + g3), added as
 * doubles; the flags from the same groups. Same values as stats_add_3's. */
typedef double tk_v8d __attribute__((vector_size(64), aligned(8)));
TK_INLINE void stats_add_3_wide_body(const float *q, int32_t n, int has_a, const float *first, stats_acc *acc) {
  if (has_a) { /* RGB is colour only; grey + alpha has 2 channels */
    stats_add_3_body(q, n, has_a, first, acc);
    return;
  }
  tk_v8d lo, hi = {0}; /* the 12 running sums, set k's channel c in lane 3k + c */
  for (int i = 0; i < 12; i++) {
    if (i < 8) lo[i] = acc->s[i / 3][i % 3];
    else hi[i - 8] = acc->s[i / 3][i % 3];
  }
  uint32_t f[3];
  memcpy(f, first, sizeof f);
  const tk_v16i fv = {(int32_t)f[0], (int32_t)f[1], (int32_t)f[2], (int32_t)f[0], (int32_t)f[1], (int32_t)f[2],
                      (int32_t)f[0], (int32_t)f[1], (int32_t)f[2], (int32_t)f[0], (int32_t)f[1], (int32_t)f[2],
                      0, 0, 0, 0};
  const tk_v16i lanes12 = {-1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, 0, 0, 0, 0};
  tk_v16i d = {0}, m = {0};
  const int flags_known = acc->differ && acc->notmono; /* both set: nothing to learn (later pieces of a row) */
  int32_t x = 0;
  for (; x + 16 <= n; x += 16) {
    const float *p = q + (size_t)x * 3;
    const tk_v16f g0 = *(const tk_v16f *)p, g1 = *(const tk_v16f *)(p + 12), g2 = *(const tk_v16f *)(p + 24),
                  last = *(const tk_v16f *)(p + 32); /* floats 32..47: g3 is its lanes 4..15 */
    const tk_v16f g3 = __builtin_shufflevector(last, last, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 0, 0, 0, 0);
    const tk_v16f t = (g0 + g1) + (g2 + g3);
    lo += __builtin_convertvector(__builtin_shufflevector(t, t, 0, 1, 2, 3, 4, 5, 6, 7), tk_v8d);
    hi += __builtin_convertvector(__builtin_shufflevector(t, t, 8, 9, 10, 11, 11, 11, 11, 11), tk_v8d);
    if (flags_known) continue;
    const tk_v16f g[4] = {g0, g1, g2, g3};
    for (int k = 0; k < 4; k++) {
      const tk_v16i u = (tk_v16i)g[k];
      d |= (u ^ fv) & lanes12;
      m |= (u ^ __builtin_shufflevector(u, u, 1, 2, 2, 4, 5, 5, 7, 8, 8, 10, 11, 11, 12, 12, 12, 12)) & lanes12;
    }
  }
  for (int k = 0; k < 4; k++)
    for (int c = 0; c < 3; c++) acc->s[k][c] = 3 * k + c < 8 ? lo[3 * k + c] : hi[3 * k + c - 8];
  uint32_t differ = 0, notmono = 0;
  for (int k = 0; k < 12; k++) differ |= (uint32_t)d[k], notmono |= (uint32_t)m[k];
  acc->differ |= differ, acc->notmono |= notmono;
  if (x < n) stats_add_3_body(q + (size_t)x * 3, n - x, has_a, first, acc);
}
TK_SIMD_VOID3(stats_add_3, stats_add_3_wide, (const float *q, int32_t n, int has_a, const float *first, stats_acc *acc),
              (q, n, has_a, first, acc))

static void stats_add(const level_job *j, const float *p, int32_t n, stats_acc *acc) {
  const int nc = j->src->channels;
  if (nc == 4 && tk__simd_avx2()) {
    (tk__simd_avx512() ? tk__avx512_stats_rgba : tk__avx2_stats_rgba)(
        p, (size_t)n, j->w->has_alpha, j->first_texel, acc->s, &acc->differ, &acc->notmono, &acc->below);
  } else {
    void (*f)(const float *, int32_t, int, const float *, stats_acc *) =
        nc == 1 ? stats_add_1 : nc == 2 ? stats_add_2 : nc == 3 ? stats_add_3 : stats_add_4;
    f(p, n, j->w->has_alpha, j->first_texel, acc);
  }
  if (j->w->has_alpha && j->cov_thr < 1) /* alpha above the coverage threshold */
    for (int32_t x = 0; x < n; x++) acc->covered += p[(size_t)x * nc + nc - 1] > j->cov_thr;
}

static void stats_finish(const level_job *j, const stats_acc *acc, row_stats *st) {
  const int nc = j->src->channels, ncol = nc - j->w->has_alpha;
  for (int c = 0; c < nc; c++) st->sum[c] = (acc->s[0][c] + acc->s[1][c]) + (acc->s[2][c] + acc->s[3][c]);
  st->covered = acc->covered, st->bad = acc->bad;
  st->constant = !acc->differ, st->opaque = !acc->below, st->mono = ncol >= 3 && !acc->notmono;
  st->done = 1;
}

/* Non-finite values among nv floats (bit patterns, so it is vectorized). */
TK_INLINE void count_nonfinite_body(const float *p, size_t nv, int64_t *out) {
  const uint32_t *u = (const uint32_t *)(const void *)p;
  int64_t bad = 0;
  for (size_t i = 0; i < nv; i++) bad += (u[i] & 0x7f800000u) == 0x7f800000u;
  *out = bad;
}
TK_SIMD_VOID(count_nonfinite, (const float *p, size_t nv, int64_t *out), (p, nv, out))

/* After decoding n texels: non-finite values counted (float storage only)
 * and fixed when asked. */
static int64_t fix_values(const level_job *j, float *p, size_t nv, int count) {
  const int can_be_bad = j->src->format == TK_FORMAT_F32 || j->src->format == TK_FORMAT_F16;
  int64_t bad = 0;
  if (!can_be_bad || !(j->fix || count)) return 0;
  count_nonfinite(p, nv, &bad);
  if (bad && j->fix)
    for (size_t i = 0; i < nv; i++)
      if (!isfinite(p[i])) p[i] = 0;
  return bad;
}

static void map_normals(const level_job *j, float *p, int32_t n) {
  const int nc = j->src->channels;
  if (j->normal_decode)
    for (int32_t x = 0; x < n; x++)
      for (int c = 0; c < 3; c++) p[(size_t)x * nc + c] = p[(size_t)x * nc + c] * 2 - 1;
}

/* After decoding a whole row: the fix, the row's statistics when this
 * thread owns it (of the values as stored), then the normal-map mapping
 * when asked. */
static void after_decode(const level_job *j, float *p, int32_t r, int own, int mapping) {
  const int32_t n = j->src->width;
  const int stats = j->stats && own;
  int64_t bad = fix_values(j, p, (size_t)n * j->src->channels, stats);
  if (stats) {
    stats_acc acc;
    memset(&acc, 0, sizeof acc);
    stats_add(j, p, n, &acc);
    acc.bad = bad;
    stats_finish(j, &acc, &j->stats[r]);
  }
  if (mapping) map_normals(j, p, n);
}

/* The horizontal 2:1 box of n output texels of 4 channels: 0 + w p[2x] +
 * w p[2x+1], as hrow_4 computes it. */
TK_INLINE void hbox2_4_body(const float *s, float *d, int32_t n, float w0, float w1) {
  int32_t x = 0;
  for (; x + 2 <= n; x += 2) {
    tk_v8f a = *(const tk_v8f *)(s + (size_t)x * 8), b = *(const tk_v8f *)(s + (size_t)x * 8 + 8);
    tk_v8f lo = __builtin_shufflevector(a, b, 0, 1, 2, 3, 8, 9, 10, 11);
    tk_v8f hi = __builtin_shufflevector(a, b, 4, 5, 6, 7, 12, 13, 14, 15);
    tk_v8f acc = {0, 0, 0, 0, 0, 0, 0, 0};
    acc += w0 * lo;
    acc += w1 * hi;
    *(tk_v8f *)(d + (size_t)x * 4) = acc;
  }
  for (; x < n; x++)
    for (int c = 0; c < 4; c++) {
      float acc = 0;
      acc += w0 * s[(size_t)x * 8 + c];
      acc += w1 * s[(size_t)x * 8 + 4 + c];
      d[(size_t)x * 4 + c] = acc;
    }
}
/* AVX-512: four outputs a vector, the same sums. */
TK_INLINE void hbox2_4_wide_body(const float *s, float *d, int32_t n, float w0, float w1) {
  int32_t x = 0;
  for (; x + 4 <= n; x += 4) {
    const tk_v16f a = *(const tk_v16f *)(s + (size_t)x * 8), b = *(const tk_v16f *)(s + (size_t)x * 8 + 16);
    const tk_v16f lo = __builtin_shufflevector(a, b, 0, 1, 2, 3, 8, 9, 10, 11, 16, 17, 18, 19, 24, 25, 26, 27);
    const tk_v16f hi = __builtin_shufflevector(a, b, 4, 5, 6, 7, 12, 13, 14, 15, 20, 21, 22, 23, 28, 29, 30, 31);
    tk_v16f acc = {0};
    acc += w0 * lo;
    acc += w1 * hi;
    *(tk_v16f *)(d + (size_t)x * 4) = acc;
  }
  if (x < n) hbox2_4_body(s + (size_t)x * 8, d + (size_t)x * 4, n - x, w0, w1);
}
TK_SIMD_VOID3(hbox2_4, hbox2_4_wide, (const float *s, float *d, int32_t n, float w0, float w1), (s, d, n, w0, w1))

/* RGB: the same sums as hbox2_n's, a loop the compiler vectorizes. */
TK_INLINE void hbox2_3_body(const float *restrict s, float *restrict d, int32_t n, float w0, float w1) {
  for (int32_t x = 0; x < n; x++) {
    float a = 0, b = 0, c = 0;
    a += w0 * s[6 * x], b += w0 * s[6 * x + 1], c += w0 * s[6 * x + 2];
    a += w1 * s[6 * x + 3], b += w1 * s[6 * x + 4], c += w1 * s[6 * x + 5];
    d[3 * x] = a, d[3 * x + 1] = b, d[3 * x + 2] = c;
  }
}
TK_SIMD_VOID(hbox2_3, (const float *restrict s, float *restrict d, int32_t n, float w0, float w1), (s, d, n, w0, w1))

/* The same for 1 to 3 channels: hrow_NC's arithmetic on contiguous taps. */
static void hbox2_n(const float *s, float *d, int32_t n, int nc, float w0, float w1) {
  for (int32_t x = 0; x < n; x++)
    for (int c = 0; c < nc; c++) {
      float acc = 0;
      acc += w0 * s[(size_t)(2 * x) * nc + c];
      acc += w1 * s[(size_t)(2 * x + 1) * nc + c];
      d[(size_t)x * nc + c] = acc;
    }
}

static void hbox2(const float *s, float *d, int32_t n, int nc) {
  if (nc == 4) hbox2_4(s, d, n, 0.5f, 0.5f);
  else if (nc == 3) hbox2_3(s, d, n, 0.5f, 0.5f);
  else hbox2_n(s, d, n, nc, 0.5f, 0.5f);
}

/* Whether an axis is the 2:1 box of an even size: output i reads 2i and
 * 2i + 1 with weights 1/2. */
static int is_box2(const tk__axis *a) {
  if (a->taps != 2 || a->src != 2 * a->dst) return 0;
  for (int32_t i = 0; i < a->dst; i++)
    if (a->first[i] != 2 * i || a->weight[2 * i] != 0.5f || a->weight[2 * i + 1] != 0.5f) return 0;
  return 1;
}

enum { PIECE = 256 }; /* source texels the fused box takes at a time */

/* What box2_rows needs of a thread's memory, in floats. */
static size_t box2_floats(int32_t src_width, int32_t dst_width) {
  const size_t wide = (size_t)(src_width > PIECE ? src_width : PIECE);
  return (size_t)PIECE * 4 * 3 + (size_t)dst_width * 4 * 3 + wide * 8;
}

/* The 2:1 box in both axes from a decoded source, fused: the two source
 * rows of an output row are decoded, analysed and filtered a piece at a
 * time, so everything stays in the first-level cache. The same arithmetic
 * as the general path (decode, vsum, hrow_4), so the same bytes. */
static void box2_rows(const level_job *j, int32_t y0, int32_t y1, int32_t own0, int32_t own1, float *mem) {
  const int nc = j->src->channels;
  const int32_t sw = j->src->width, w1 = j->dst->width;
  float *d0 = mem, *d1 = d0 + PIECE * nc, *v = d1 + PIECE * nc;
  float *l1[2] = {v + PIECE * nc, v + PIECE * nc + (size_t)w1 * nc}; /* fused: the pair of level rows */
  float *v1 = l1[1] + (size_t)w1 * nc, *scratch = j->dst2 ? v1 + (size_t)w1 * nc : l1[0];
  const size_t texel_bytes = (size_t)nc * tk_format_size(j->src->format);
  const float w[2] = {0.5f, 0.5f};
  const int copy = tk__conv_is_copy(j->decode) && !j->normal_decode && j->src->format == TK_FORMAT_F32;
  for (int32_t y = y0; y < y1; y++) {
    const int32_t r[2] = {2 * y, 2 * y + 1};
    int own[2];
    stats_acc acc[2];
    for (int i = 0; i < 2; i++) {
      own[i] = j->stats && r[i] >= own0 && r[i] < own1;
      memset(&acc[i], 0, sizeof acc[i]);
    }
    float *drow = j->dst2 ? l1[y & 1] : tk_image_row(j->dst, y);
    for (int32_t x0 = 0; x0 < sw; x0 += PIECE) {
      const int32_t m = sw - x0 < PIECE ? sw - x0 : PIECE;
      float *d[2] = {d0, d1};
      const float *rows[2];
      for (int i = 0; i < 2; i++) {
        const void *from = (const uint8_t *)tk_image_row(j->src, r[i]) + (size_t)x0 * texel_bytes;
        rows[i] = d[i];
        if (copy) { /* float already in the working form: read in place unless it needs fixing */
          int64_t bad = 0;
          count_nonfinite(from, (size_t)m * nc, &bad);
          if (!bad) {
            if (own[i]) stats_add(j, from, m, &acc[i]);
            rows[i] = from;
            continue;
          }
        }
        tk__conv_row(j->decode, from, d[i], (size_t)m, scratch);
        acc[i].bad += fix_values(j, d[i], (size_t)m * nc, own[i]);
        if (own[i]) stats_add(j, d[i], m, &acc[i]);
        map_normals(j, d[i], m);
      }
      vsum(rows, w, 2, (size_t)m * nc, v);
      hbox2(v, drow + (size_t)(x0 / 2) * nc, m / 2, nc);
    }
    for (int i = 0; i < 2; i++)
      if (own[i]) stats_finish(j, &acc[i], &j->stats[r[i]]);
    if (!j->dst2) {
      finish_row(j, y, scratch);
      continue;
    }
    /* fused: the level's row finished from the buffer, and every second
     * row the next level's row from the pair (as the general path makes it
     * from the stored level: vsum, then hrow_4's arithmetic) */
    finish_row_at(j, drow, w1, tk_image_row(j->out, y), scratch);
    if (y & 1) {
      const float *pair[2] = {l1[0], l1[1]};
      const int32_t z = y / 2;
      vsum(pair, w, 2, (size_t)w1 * nc, v1);
      float *row2 = tk_image_row(j->dst2, z);
      hbox2(v1, row2, j->dst2->width, nc);
      finish_row_at(j, row2, j->dst2->width, tk_image_row(j->out2, z), scratch);
    }
  }
}

/* The rows a thread holds of a level's source: decoded rows in slots
 * (96 bytes more than a row apart: rows a power of two apart would fall in
 * the same first-level cache sets and evict each other), which row each
 * slot holds, and where that row's values are (the slot, or the source
 * itself when it is already in the working form). */
typedef struct row_ring {
  float *buf;
  size_t stride;
  int n;
  int32_t *tag;
  const float **ptr;
} row_ring;

/* Slots for the windows of n consecutive output rows of axis ay (one
 * window when they lie further apart than a window). */
static int ring_slots(const tk__axis *ay, int n) {
  int spread = 0;
  for (int32_t y = 0; y + 1 < ay->dst; y++)
    if (ay->first[y + 1] - ay->first[y] > spread) spread = ay->first[y + 1] - ay->first[y];
  if (spread > ay->taps) spread = 0;
  return ay->taps + (n - 1) * spread;
}

static int ring_init(const tk_ctx *ctx, row_ring *rg, int n, size_t row_n) {
  rg->n = n, rg->stride = row_n + 24;
  rg->buf = tk_alloc(ctx, sizeof(float) * rg->stride * (size_t)n);
  rg->tag = tk_alloc(ctx, sizeof(int32_t) * (size_t)n);
  rg->ptr = tk_alloc(ctx, sizeof(float *) * (size_t)n);
  if (!rg->buf || !rg->tag || !rg->ptr) return 0;
  for (int i = 0; i < n; i++) rg->tag[i] = -1;
  return 1;
}

static void ring_free(const tk_ctx *ctx, row_ring *rg) {
  tk_free(ctx, rg->buf);
  tk_free(ctx, rg->tag);
  tk_free(ctx, rg->ptr);
}

/* Slot of the window position u (unwrapped row index). */
static int ring_slot(const row_ring *rg, int64_t u) { return (int)(((u % rg->n) + rg->n) % rg->n); }

/* Source row r of job j at window position u, in the working form: read in
 * place (working float sources, and float inputs already in that form
 * unless a row needs fixing) or decoded into its slot once; its statistics
 * recorded when the thread owns it. */
static const float *ring_fetch(const level_job *j, row_ring *rg, int64_t u, int32_t r, int32_t own0, int32_t own1,
                               float *scratch) {
  if (!j->decode) return tk_image_row(j->src, r);
  const int slot = ring_slot(rg, u);
  if (rg->tag[slot] == r) return rg->ptr[slot];
  const int32_t sw = j->src->width;
  const size_t srow_n = (size_t)sw * j->src->channels;
  const float *in_place = NULL;
  if (tk__conv_is_copy(j->decode) && !j->normal_decode && j->src->format == TK_FORMAT_F32) {
    int64_t bad = 0;
    count_nonfinite(tk_image_row(j->src, r), srow_n, &bad);
    if (!bad) in_place = tk_image_row(j->src, r);
  }
  float *buf = rg->buf + (size_t)slot * rg->stride;
  if (in_place) {
    if (j->stats && r >= own0 && r < own1 && !j->stats[r].done) {
      stats_acc acc;
      memset(&acc, 0, sizeof acc);
      stats_add(j, in_place, sw, &acc);
      stats_finish(j, &acc, &j->stats[r]);
    }
  } else {
    tk__conv_row(j->decode, tk_image_row(j->src, r), buf, (size_t)sw, scratch);
    after_decode(j, buf, r, r >= own0 && r < own1, 1);
  }
  rg->tag[slot] = r;
  rg->ptr[slot] = in_place ? in_place : buf;
  return rg->ptr[slot];
}

/* The window of output row y: its rows (through the ring) and weights, the
 * taps of weight 0 left out. Returns how many. */
static int gather(const level_job *j, row_ring *rg, int32_t y, int32_t own0, int32_t own1, const float **rows,
                  float *w, float *scratch) {
  const tk__axis *ay = j->ay;
  const int32_t *idx = &ay->index[(size_t)y * ay->taps];
  const float *wt = &ay->weight[(size_t)y * ay->taps];
  int used = 0;
  for (int t = 0; t < ay->taps; t++) {
    if (wt[t] == 0) continue;
    rows[used] = ring_fetch(j, rg, (int64_t)ay->first[y] + t, idx[t], own0, own1, scratch);
    w[used++] = wt[t];
  }
  return used;
}

/* Whether output rows y..y+3 of job j (of rows up to y1) go through vsum4:
 * inside a 2:1 axis whose shared weights are none 0 (gather leaves 0s out). */
static int group4(const level_job *j, int32_t y, int32_t y1) {
  const tk__axis *ay = j->ay;
  if (j->minmax || !ay->uniform2 || y < ay->lo || y + 4 > ay->hi || y + 4 > y1) return 0;
  for (int t = 0; t < ay->taps; t++)
    if (ay->weight[(size_t)ay->lo * ay->taps + t] == 0) return 0;
  return 1;
}

/* One output row from its gathered window: the vertical pass (unless
 * have_v: vout already holds it, or drow when the rows keep their width),
 * then the horizontal pass into drow. */
static void filter_gathered(const level_job *j, const float *const *rows, const float *w, int used, float *vout,
                            float *drow, int have_v) {
  const tk__axis *ax = j->ax, *ay = j->ay;
  const int nc = j->src->channels;
  const int hfilter = ax->src != ax->dst, vfilter = ay->src != ay->dst;
  if (!hfilter) {
    if (!have_v) vrow(rows, w, used, (size_t)ax->dst * nc, drow, j->minmax);
    return;
  }
  const float *hs = rows[0];
  if (vfilter) {
    if (!have_v) vrow(rows, w, used, (size_t)ax->src * nc, vout, j->minmax);
    hs = vout;
  }
  if (j->minmax) hrow_minmax(hs, drow, ax, nc, j->minmax);
  else if (nc == 1) hrow_1(hs, drow, ax);
  else if (nc == 2) hrow_2(hs, drow, ax);
  else if (nc == 3) hrow_3(hs, drow, ax);
  else hrow_4(hs, drow, ax);
}

/* Output rows y..y+3 of job j (group4) into drow[0..3], unfinished: the
 * taps + 6 rows of their windows (none wrapped) through the ring, vsum4
 * (into vt[], or straight into drow when the rows keep their width), then
 * each row's horizontal pass. */
static void filter_group4(const level_job *j, row_ring *rg, int32_t y, int32_t own0, int32_t own1,
                          const float **rows, float *const *vt, float *const *drow, float *scratch) {
  const tk__axis *ax = j->ax, *ay = j->ay;
  const int hfilter = ax->src != ax->dst;
  for (int p = 0; p < ay->taps + 6; p++) {
    const int32_t r = ay->first[y] + p;
    rows[p] = ring_fetch(j, rg, r, r, own0, own1, scratch);
  }
  const float *w = &ay->weight[(size_t)ay->lo * ay->taps]; /* shared by the four */
  float *vout[4];
  for (int k = 0; k < 4; k++) vout[k] = hfilter ? vt[k] : drow[k];
  vsum4(rows, w, ay->taps, (size_t)(hfilter ? ax->src : ax->dst) * j->src->channels, vout);
  for (int k = 0; k < 4; k++) filter_gathered(j, rows, w, ay->taps, vout[k], drow[k], 1);
}

/* The source rows whose statistics a thread that makes output rows y0..y1-1
 * records. */
static void owned_source_rows(const level_job *j, int32_t y0, int32_t y1, int32_t *own0, int32_t *own1) {
  const int32_t sh = j->src->height, dh = j->dst->height;
  *own0 = (int32_t)((int64_t)y0 * sh / dh), *own1 = (int32_t)((int64_t)y1 * sh / dh);
}

static tk_status run_level(const tk_ctx *ctx, const level_job *j, int threads) {
  const int nc = j->src->channels;
  const tk__axis *ax = j->ax, *ay = j->ay;
  const int32_t sw = j->src->width, dh = j->dst->height;
  const size_t srow_n = (size_t)sw * nc, drow_n = (size_t)j->dst->width * nc;
  const int taps = ay->taps;
  int spread = 0; /* windows further apart than a window: one row at a time */
  for (int32_t y = 0; y + 1 < dh; y++)
    if (ay->first[y + 1] - ay->first[y] > spread) spread = ay->first[y + 1] - ay->first[y];
  const int hfilter = ax->src != ax->dst, vfilter = ay->src != ay->dst;
  const int box2 = j->decode && !j->minmax && is_box2(ax) && is_box2(ay);
  int failed = 0;
  if (j->dst2 && !box2) return TK_ERR_INTERNAL; /* the caller checks the conditions */
  const int fused = box2 && j->dst2; /* bands of the second level's rows */
  const int32_t bands_of = fused ? j->dst2->height : dh;
  if (threads > bands_of) threads = bands_of;
#ifdef _OPENMP
#pragma omp parallel num_threads(threads) if (threads > 1)
#endif
  {
    int tid = 0, nt = 1;
#ifdef _OPENMP
    tid = omp_get_thread_num(), nt = omp_get_num_threads();
#endif
    int32_t y0 = (int32_t)((int64_t)bands_of * tid / nt), y1 = (int32_t)((int64_t)bands_of * (tid + 1) / nt);
    if (fused) y0 *= 2, y1 *= 2;
    int32_t own0, own1;
    owned_source_rows(j, y0, y1, &own0, &own1);
    /* per thread: the ring of decoded rows, the vertical results, scratch */
    size_t need = (hfilter ? 4 * (srow_n + 24) : 0) + drow_n + (size_t)(sw > j->dst->width ? sw : j->dst->width) * 8;
    if (box2 && need < box2_floats(sw, j->dst->width)) need = box2_floats(sw, j->dst->width);
    float *mem = tk_alloc(ctx, need * sizeof(float));
    const float **rows = tk_alloc(ctx, sizeof(float *) * (size_t)(taps * 2 + 6));
    float *wused = tk_alloc(ctx, sizeof(float) * (size_t)taps * 2);
    row_ring rg = {0};
    if (!mem || !rows || !wused || (j->decode && !box2 && !ring_init(ctx, &rg, ring_slots(ay, 4), srow_n))) {
#ifdef _OPENMP
#pragma omp atomic write
#endif
      failed = 1;
    } else {
      float *vtmp[4];
      for (int k = 0; k < 4; k++) vtmp[k] = mem + (hfilter ? (size_t)k * (srow_n + 24) : 0);
      float *scratch = mem + (hfilter ? 4 * (srow_n + 24) : 0);
      if (box2) box2_rows(j, y0, y1, own0, own1, mem);
      for (int32_t y = box2 ? y1 : y0; y < y1;) {
        if (group4(j, y, y1)) { /* four rows, each window row read once */
          float *drow[4];
          for (int k = 0; k < 4; k++) drow[k] = tk_image_row(j->dst, y + k);
          filter_group4(j, &rg, y, own0, own1, rows, vtmp, drow, scratch);
          for (int k = 0; k < 4; k++) finish_row(j, y + k, scratch);
          y += 4;
          continue;
        }
        /* two output rows at a time: each vertical window read once from
         * the ring for both (their rows overlap), the same sums per row */
        const int pair = !j->minmax && spread <= taps && y + 1 < y1;
        const int nrow = pair ? 2 : 1;
        int used[2];
        const float **rw[2] = {rows, rows + taps};
        float *wu[2] = {wused, wused + taps};
        for (int k = 0; k < nrow; k++) used[k] = gather(j, &rg, y + k, own0, own1, rw[k], wu[k], scratch);
        float *drow[2] = {tk_image_row(j->dst, y), pair ? tk_image_row(j->dst, y + 1) : NULL};
        float *vout[2] = {hfilter ? vtmp[0] : drow[0], hfilter ? vtmp[1] : drow[1]};
        const int have_v = pair && vfilter;
        if (have_v)
          vsum2(rw[0], wu[0], used[0], rw[1], wu[1], used[1], hfilter ? srow_n : drow_n, vout[0], vout[1]);
        for (int k = 0; k < nrow; k++) {
          filter_gathered(j, rw[k], wu[k], used[k], vout[k], drow[k], have_v);
          finish_row(j, y + k, scratch);
        }
        y += nrow;
      }
    }
    tk_free(ctx, mem);
    tk_free(ctx, rows);
    tk_free(ctx, wused);
    ring_free(ctx, &rg);
  }
  return failed ? TK_ERR_NO_MEMORY : TK_OK;
}

/* What a thread needs to make rows of level A in run_two_levels. */
typedef struct a_rows {
  const level_job *ja;
  level_job plain; /* ja without the encoding: rows another thread encodes */
  row_ring *r0;    /* A's source rows */
  int32_t own0, own1, a0, a1; /* the source rows and A rows that are ours */
  uint8_t *done;   /* A rows encoded */
  const float **rows;
  float *w, *vt[4], *scratch;
} a_rows;

/* A row y made into dest: post-processed, and encoded when it is ours. */
static void finish_a_row(a_rows *m, int32_t y, float *dest) {
  const level_job *ja = m->ja;
  const int mine = y >= m->a0 && y < m->a1 && !m->done[y];
  finish_row_at(mine ? ja : &m->plain, dest, ja->dst->width, tk_image_row(ja->out, y), m->scratch);
  if (mine) m->done[y] = 1;
}

/* Rows r[0..n) of A into dest[0..n): filtered (four at a time through
 * vsum4 when consecutive inside the image, else two at a time when
 * consecutive, as the one-level engine groups them), post-processed, and
 * encoded when ours. */
static void make_a_rows(a_rows *m, const int32_t *r, float *const *dest, int n) {
  const level_job *ja = m->ja;
  const int ta = ja->ay->taps, nc = ja->src->channels;
  const int hfilter = ja->ax->src != ja->ax->dst, vfilter = ja->ay->src != ja->ay->dst;
  const size_t vn = (size_t)(hfilter ? ja->ax->src : ja->ax->dst) * nc;
  for (int i = 0; i < n;) {
    if (i + 4 <= n && r[i + 3] == r[i] + 3 && r[i + 1] == r[i] + 1 && r[i + 2] == r[i] + 2 &&
        group4(ja, r[i], ja->dst->height)) {
      filter_group4(ja, m->r0, r[i], m->own0, m->own1, m->rows, m->vt, dest + i, m->scratch);
      for (int k = 0; k < 4; k++) finish_a_row(m, r[i + k], dest[i + k]);
      i += 4;
      continue;
    }
    const int two = !ja->minmax && i + 1 < n && r[i + 1] == r[i] + 1; /* vsum2 has no min/max */
    const float **rows[2] = {m->rows, m->rows + ta};
    float *w[2] = {m->w, m->w + ta};
    int used[2];
    for (int k = 0; k <= two; k++) used[k] = gather(ja, m->r0, r[i + k], m->own0, m->own1, rows[k], w[k], m->scratch);
    const int have_v = two && vfilter;
    if (have_v)
      vsum2(rows[0], w[0], used[0], rows[1], w[1], used[1], vn, hfilter ? m->vt[0] : dest[i],
            hfilter ? m->vt[1] : dest[i + 1]);
    for (int k = 0; k <= two; k++) {
      filter_gathered(ja, rows[k], w[k], used[k], m->vt[k], dest[i + k], have_v);
      finish_a_row(m, r[i + k], dest[i + k]);
    }
    i += 1 + two;
  }
}

/* Two levels from one source, streaming: level A (ja: its dst holds only
 * the size) and from it level B (jb: src is A's size, dst B's working
 * float). A thread takes a band of B's rows; the rows of A their windows
 * need are made into a second ring as they are asked for (the rows at a
 * band's edges by both neighbours), so A is never stored in float. Each row
 * of A is encoded to ja->out once, by the thread whose share of A's rows
 * holds it (rows of its share no window of its band asked for are made at
 * the end). The arithmetic of every row is the one-level engine's. */
static tk_status run_two_levels(const tk_ctx *ctx, const level_job *ja, const level_job *jb, int threads) {
  const int nc = ja->src->channels;
  const int32_t sw = ja->src->width, ha = ja->dst->height, hb = jb->dst->height;
  const size_t srow_n = (size_t)sw * nc, arow_n = (size_t)ja->dst->width * nc;
  const int ta = ja->ay->taps, tb = jb->ay->taps;
  uint8_t *done = tk_alloc(ctx, (size_t)ha);
  if (!done) return TK_ERR_NO_MEMORY;
  memset(done, 0, (size_t)ha);
  int failed = 0;
  if (threads > hb) threads = hb;
#ifdef _OPENMP
#pragma omp parallel num_threads(threads) if (threads > 1)
#endif
  {
    int tid = 0, nt = 1;
#ifdef _OPENMP
    tid = omp_get_thread_num(), nt = omp_get_num_threads();
#endif
    const int32_t z0 = (int32_t)((int64_t)hb * tid / nt), z1 = (int32_t)((int64_t)hb * (tid + 1) / nt);
    a_rows m = {0};
    m.ja = ja, m.plain = *ja, m.plain.encode = NULL, m.done = done;
    m.a0 = (int32_t)((int64_t)ha * tid / nt), m.a1 = (int32_t)((int64_t)ha * (tid + 1) / nt);
    owned_source_rows(ja, m.a0, m.a1, &m.own0, &m.own1);
    const int na = 2 * ta > ta + 6 ? 2 * ta : ta + 6; /* A's window rows: two rows', or four in a group */
    float *mem = tk_alloc(ctx, (4 * (srow_n + 24) + 2 * (arow_n + 24) + (size_t)sw * 8) * sizeof(float));
    m.rows = tk_alloc(ctx, sizeof(float *) * (size_t)(na + 2 * tb));
    m.w = tk_alloc(ctx, sizeof(float) * (size_t)(2 * ta + 2 * tb));
    int32_t *miss = tk_alloc(ctx, sizeof(int32_t) * (size_t)(2 * tb));
    float **dest = tk_alloc(ctx, sizeof(float *) * (size_t)(2 * tb));
    row_ring r0 = {0}, ra = {0};
    m.r0 = &r0;
    if (!mem || !m.rows || !m.w || !miss || !dest ||
        (ja->decode && !ring_init(ctx, &r0, ring_slots(ja->ay, 4), srow_n)) ||
        !ring_init(ctx, &ra, ring_slots(jb->ay, 2), arow_n)) {
#ifdef _OPENMP
#pragma omp atomic write
#endif
      failed = 1;
    } else {
      for (int k = 0; k < 4; k++) m.vt[k] = mem + (size_t)k * (srow_n + 24);
      float *vb[2] = {mem + 4 * (srow_n + 24), mem + 4 * (srow_n + 24) + arow_n + 24};
      m.scratch = vb[1] + arow_n + 24;
      const float **rb[2] = {m.rows + na, m.rows + na + tb};
      float *wb[2] = {m.w + 2 * ta, m.w + 2 * ta + tb};
      const int vfilter_b = jb->ay->src != jb->ay->dst, hfilter_b = jb->ax->src != jb->ax->dst;
      const int pairs = ring_slots(jb->ay, 2) > tb; /* the ring holds two windows */
      for (int32_t z = z0; z < z1;) {
        /* two rows of B at a time, so that the rows of A they miss come
         * four at a time (vsum4) */
        const int nz = pairs && z + 1 < z1 ? 2 : 1;
        int nm = 0, nb[2];
        for (int k = 0; k < nz; k++) {
          const int32_t *idx = &jb->ay->index[(size_t)(z + k) * tb];
          const float *wt = &jb->ay->weight[(size_t)(z + k) * tb];
          nb[k] = 0;
          for (int t = 0; t < tb; t++) {
            if (wt[t] == 0) continue;
            const int slot = ring_slot(&ra, (int64_t)jb->ay->first[z + k] + t);
            float *buf = ra.buf + (size_t)slot * ra.stride;
            if (ra.tag[slot] != idx[t]) ra.tag[slot] = miss[nm] = idx[t], dest[nm++] = buf;
            rb[k][nb[k]] = buf, wb[k][nb[k]++] = wt[t];
          }
        }
        make_a_rows(&m, miss, dest, nm);
        const int have_v = nz == 2 && vfilter_b && !jb->minmax;
        float *drow[2] = {tk_image_row(jb->dst, z), nz == 2 ? tk_image_row(jb->dst, z + 1) : NULL};
        if (have_v)
          vsum2(rb[0], wb[0], nb[0], rb[1], wb[1], nb[1], (size_t)(hfilter_b ? jb->ax->src : jb->ax->dst) * nc,
                hfilter_b ? vb[0] : drow[0], hfilter_b ? vb[1] : drow[1]);
        for (int k = 0; k < nz; k++) {
          filter_gathered(jb, rb[k], wb[k], nb[k], vb[k], drow[k], have_v);
          finish_row(jb, z + k, m.scratch);
        }
        z += nz;
      }
      for (int32_t r = m.a0; r < m.a1; r++) /* our rows of A no window asked for */
        if (!done[r]) make_a_rows(&m, &r, &ra.buf, 1);
    }
    tk_free(ctx, mem);
    tk_free(ctx, m.rows);
    tk_free(ctx, m.w);
    tk_free(ctx, miss);
    tk_free(ctx, dest);
    ring_free(ctx, &r0);
    ring_free(ctx, &ra);
  }
  tk_free(ctx, done);
  return failed ? TK_ERR_NO_MEMORY : TK_OK;
}

tk_status tk_mip_downsample(const tk_ctx *ctx, const tk_image *src, tk_image *dst,
                            tk_mip_filter filter, tk_wrap wrap_s, tk_wrap wrap_t) {
  if (tk_image_validate(src) || tk_image_validate(dst) || src->format != TK_FORMAT_F32 ||
      dst->format != TK_FORMAT_F32 || src->channels != dst->channels ||
      dst->width > src->width || dst->height > src->height)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "mip: downsample needs float32 images of the same channels, dst no larger");
  tk_status st = check_filter_wraps(ctx, "downsample: ", filter, wrap_s, wrap_t);
  if (st) return st;
  tk__axis ax = {0}, ay = {0};
  if (!(st = tk__axis_make(ctx, &ax, src->width, dst->width, filter, wrap_s)) &&
      !(st = tk__axis_make(ctx, &ay, src->height, dst->height, filter, wrap_t))) {
    level_job j = {0};
    j.src = src, j.dst = dst, j.ax = &ax, j.ay = &ay;
    j.minmax = filter == TK_MIP_MIN ? -1 : filter == TK_MIP_MAX ? 1 : 0;
    st = run_level(ctx, &j, thread_count(ctx, (int64_t)src->width * src->height));
  }
  tk__axis_free(ctx, &ax);
  tk__axis_free(ctx, &ay);
  return st;
}

/* ---- the chain -------------------------------------------------------- */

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

/* Encodes a whole working level (when it could not be done row by row). */
static tk_status encode_level(const tk_ctx *ctx, const level_job *j) {
  const size_t n = (size_t)j->dst->width * ((size_t)j->dst->channels + 8);
  float *tmp = tk_alloc(ctx, n * sizeof(float));
  if (!tmp) return TK_ERR_NO_MEMORY;
  level_job e = *j;
  e.w = NULL; /* clamped and renormalized already */
  work plain = *j->w;
  plain.clamp = 0;
  if (j->w->normal) e.w = &plain; /* keeps the * 0.5 + 0.5 mapping */
  for (int32_t y = 0; y < j->dst->height; y++) finish_row(&e, y, tmp);
  tk_free(ctx, tmp);
  return TK_OK;
}

/* Which operand's NaN a vector instruction passes on may differ from the
 * scalar one: kept NaNs are rewritten to the one quiet NaN, so the bytes do
 * not depend on SIMD. */
static void canonical_nans(const tk_image *img) {
  size_t n = (size_t)img->width * (size_t)img->channels;
  for (int32_t y = 0; y < img->height; y++) {
    if (img->format == TK_FORMAT_F32) {
      float *p = tk_image_row(img, y);
      for (size_t i = 0; i < n; i++)
        if (isnan(p[i])) p[i] = NAN;
    } else if (img->format == TK_FORMAT_F16) {
      uint16_t *p = tk_image_row(img, y);
      for (size_t i = 0; i < n; i++)
        if ((p[i] & 0x7c00) == 0x7c00 && (p[i] & 0x3ff)) p[i] = 0x7e00;
    }
  }
}

/* Non-finite values of a float or half image set to 0, in place. */
static void zero_nonfinite(const tk_image *img) {
  const size_t n = (size_t)img->width * (size_t)img->channels;
  for (int32_t y = 0; y < img->height; y++) {
    if (img->format == TK_FORMAT_F32) {
      float *p = tk_image_row(img, y);
      for (size_t i = 0; i < n; i++)
        if (!isfinite(p[i])) p[i] = 0;
    } else if (img->format == TK_FORMAT_F16) {
      uint16_t *p = tk_image_row(img, y);
      for (size_t i = 0; i < n; i++)
        if ((p[i] & 0x7c00) == 0x7c00) p[i] = 0;
    }
  }
}

/* Level 0 into out->levels[0]: src itself when borrowed, else src (as `in`,
 * the space it is read in, unless it is stored as it is) converted to the
 * levels' storage `like`; with fix, made from a copy of src whose NaN and
 * Inf values are 0 (then never src itself). */
static tk_status level0_make(const tk_ctx *ctx, const tk_image *src, const tk_image *in, const tk_image *like,
                             int borrow, int fix, tk_mip_chain *out) {
  const int as_input = like->format == src->format && like->colorspace == in->colorspace && like->alpha == src->alpha;
  if (borrow && !fix) {
    out->levels[0] = *src;
    out->levels[0].colorspace = like->colorspace;
    out->level0_borrowed = 1;
    return TK_OK;
  }
  tk_image from = as_input ? *src : *in, fixed = {0};
  tk_status st;
  if (fix) {
    if ((st = tk__image_alloc(ctx, &fixed, src->width, src->height, src->channels, src->format, 0))) return st;
    for (int32_t y = 0; y < src->height; y++)
      memcpy(tk_image_row(&fixed, y), tk_image_row(src, y), tk_image_row_bytes(src));
    zero_nonfinite(&fixed);
    from.data = fixed.data, from.stride = fixed.stride;
  }
  if (fix && as_input) {
    fixed.colorspace = src->colorspace, fixed.alpha = src->alpha;
    out->levels[0] = fixed; /* the fixed copy is level 0 */
    st = TK_OK;
  } else {
    st = tk_image_convert_new(ctx, &from, like->format, like->channels,
                              as_input ? src->colorspace : like->colorspace, like->alpha, &out->levels[0]);
    tk_image_free(ctx, &fixed);
  }
  out->levels[0].colorspace = like->colorspace;
  return st;
}

void tk_mip_chain_free(const tk_ctx *ctx, tk_mip_chain *chain) {
  if (!chain) return;
  for (int32_t i = chain->level0_borrowed ? 1 : 0; i < chain->num_levels; i++)
    tk_image_free(ctx, &chain->levels[i]);
  memset(chain, 0, sizeof *chain);
}

tk_status tk_mip_build(const tk_ctx *ctx, const tk_image *src, const tk_mip_opts *user_opts,
                       tk_mip_chain *out) {
  if (!out) return TK_ERR_INVALID_ARG;
  memset(out, 0, sizeof *out);
  if (tk_image_validate(src)) return tk__fail(ctx, TK_ERR_INVALID_ARG, "mip: invalid image view");
  tk_mip_opts taken;
  tk__opts_take(&taken, sizeof taken, user_opts, MIP_OPTS_FIRST_SIZE);
  const tk_mip_opts *opts = &taken;
  tk_status st = check_opts(ctx, opts);
  if (st) return st;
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
  tk_image like = *src; /* the output storage: the input's (or as asked), tagged */
  like.colorspace = cs;
  if (w.normal) like.colorspace = TK_COLOR_DATA;
  if (opts->format && opts->format != src->format) {
    like.format = opts->format; /* float storage holds linear light, 8/16-bit sRGB */
    const int fl = like.format == TK_FORMAT_F16 || like.format == TK_FORMAT_F32;
    if (fl && like.colorspace == TK_COLOR_SRGB) like.colorspace = TK_COLOR_LINEAR;
    if (!fl && like.colorspace == TK_COLOR_LINEAR) like.colorspace = TK_COLOR_SRGB;
  }
  if (opts->premultiplied && w.premul) like.alpha = TK_ALPHA_PREMULTIPLIED;
  const int as_input = like.format == src->format && like.colorspace == cs && like.alpha == src->alpha;
  tk_image in = *src; /* the input, as the space it is read in */
  in.colorspace = cs;
  tk_image working = *src; /* the form filtered: float, linear, premultiplied */
  working.format = TK_FORMAT_F32;
  working.colorspace = w.space;
  working.alpha = !w.has_alpha ? TK_ALPHA_NONE : w.premul ? TK_ALPHA_PREMULTIPLIED : src->alpha;
  tk_image stored = working; /* what the encoder reads */
  stored.alpha = !w.has_alpha ? TK_ALPHA_NONE : w.premul ? TK_ALPHA_PREMULTIPLIED : like.alpha;

  int32_t levels = tk_mip_level_count(src->width, src->height, opts->min_size);
  if (opts->max_levels > 0 && opts->max_levels < levels) levels = opts->max_levels;
  const int keep_cov = opts->alpha_coverage > 0 && w.has_alpha;
  const int minmax = opts->filter == TK_MIP_MIN ? -1 : opts->filter == TK_MIP_MAX ? 1 : 0;
  tk__conv *decode = NULL, *encode = NULL;
  row_stats *stats = NULL;
  tk_image prev = {0};
  float *row0 = NULL;
  out->num_levels = 1; /* level 0 is made last, when it is known whether it needs fixing */
  if ((st = tk__conv_new(ctx, &in, &working, &decode)) || (st = tk__conv_new(ctx, &stored, &like, &encode)))
    goto fail;
  stats = tk_alloc(ctx, sizeof *stats * (size_t)src->height);
  row0 = tk_alloc(ctx, sizeof(float) * (size_t)src->width * (src->channels + 8));
  if (!stats || !row0) {
    st = TK_ERR_NO_MEMORY;
    goto fail;
  }
  memset(stats, 0, sizeof *stats * (size_t)src->height);
  level_job j0 = {0}; /* what every level made from the input shares */
  j0.src = src, j0.decode = decode, j0.normal_decode = w.normal, j0.fix = !opts->keep_nonfinite;
  j0.cov_thr = keep_cov ? opts->alpha_coverage : 2.0f;
  j0.minmax = minmax, j0.w = &w;
  /* the first texel, for the constant test */
  tk__conv_row(decode, tk_image_row(src, 0), row0, (size_t)src->width, row0 + (size_t)src->width * src->channels);
  after_decode(&j0, row0, 0, 0, 0);
  memcpy(j0.first_texel, row0, sizeof(float) * (size_t)src->channels);
  j0.stats = stats;
  for (int32_t k = 1; k < levels; k++) {
    tk_image next, next2 = {0};
    int32_t lw, lh;
    tk_mip_level_size(src->width, src->height, k, &lw, &lh);
    /* the 2:1 box from the bytes, levels 1 and 2 fused: level 1 is never
     * stored in float (a quarter of level 0's texels, four times its bytes) */
    const int fuse = k == 1 && levels > 2 && opts->filter == TK_MIP_BOX && !keep_cov && !opts->from_level0 &&
                     src->width % 4 == 0 && src->height % 4 == 0;
    /* any other filter: levels 1 and 2 streamed together, level 1 never
     * stored in float either */
    const int stream2 = k == 1 && levels > 2 && !fuse && !keep_cov && !opts->from_level0;
    if (fuse || stream2) {
      int32_t lw2, lh2;
      tk_mip_level_size(src->width, src->height, 2, &lw2, &lh2);
      memset(&next, 0, sizeof next);
      next.width = lw, next.height = lh, next.channels = w.nc, next.format = TK_FORMAT_F32;
      if ((st = tk__image_alloc(ctx, &next2, lw2, lh2, w.nc, TK_FORMAT_F32, 0))) goto fail;
      next2.colorspace = working.colorspace, next2.alpha = working.alpha;
      if ((st = tk__image_alloc(ctx, &out->levels[2], lw2, lh2, like.channels, like.format, 0))) {
        tk_image_free(ctx, &next2);
        goto fail;
      }
      out->levels[2].colorspace = like.colorspace, out->levels[2].alpha = like.alpha;
    } else if ((st = tk__image_alloc(ctx, &next, lw, lh, w.nc, TK_FORMAT_F32, 0))) {
      goto fail;
    }
    next.colorspace = working.colorspace, next.alpha = working.alpha;
    if ((st = tk__image_alloc(ctx, &out->levels[k], lw, lh, like.channels, like.format, 0))) {
      tk_image_free(ctx, &next);
      tk_image_free(ctx, &next2);
      if (fuse || stream2) tk_image_free(ctx, &out->levels[2]);
      goto fail;
    }
    out->levels[k].colorspace = like.colorspace, out->levels[k].alpha = like.alpha;
    out->num_levels = fuse || stream2 ? k + 2 : k + 1;
    level_job j = j0;
    if (k > 1 && !opts->from_level0) { /* from the working level above, in place */
      j.src = &prev, j.decode = NULL, j.normal_decode = 0, j.fix = 0, j.stats = NULL;
    } else if (k > 1) {
      j.stats = NULL;
    }
    j.dst = &next, j.out = &out->levels[k];
    if (fuse) j.dst2 = &next2, j.out2 = &out->levels[2];
    j.encode = keep_cov ? NULL : encode;
    tk__axis ax, ay;
    if ((st = tk__axis_make(ctx, &ax, j.src->width, lw, opts->filter, opts->wrap_s))) goto fail_next;
    if ((st = tk__axis_make(ctx, &ay, j.src->height, lh, opts->filter, opts->wrap_t))) {
      tk__axis_free(ctx, &ax);
      goto fail_next;
    }
    j.ax = &ax, j.ay = &ay;
    if (stream2) { /* level 2's axes, from level 1 */
      tk__axis bx = {0}, by = {0};
      if (!(st = tk__axis_make(ctx, &bx, lw, next2.width, opts->filter, opts->wrap_s)) &&
          !(st = tk__axis_make(ctx, &by, lh, next2.height, opts->filter, opts->wrap_t))) {
        level_job jb = j;
        jb.src = &next, jb.decode = NULL, jb.normal_decode = 0, jb.fix = 0, jb.stats = NULL;
        jb.dst = &next2, jb.out = &out->levels[2], jb.ax = &bx, jb.ay = &by;
        st = run_two_levels(ctx, &j, &jb, thread_count(ctx, (int64_t)j.src->width * j.src->height));
      }
      tk__axis_free(ctx, &bx);
      tk__axis_free(ctx, &by);
    } else {
      st = run_level(ctx, &j, thread_count(ctx, (int64_t)j.src->width * j.src->height));
    }
    tk__axis_free(ctx, &ax);
    tk__axis_free(ctx, &ay);
    if (st) goto fail_next;
    if (k == 1) { /* rows no thread owned (none expected): analysed here */
      for (int32_t r = 0; r < src->height; r++)
        if (!stats[r].done) {
          tk__conv_row(decode, tk_image_row(src, r), row0, (size_t)src->width,
                       row0 + (size_t)src->width * src->channels);
          after_decode(&j0, row0, r, 1, 0);
        }
      if (keep_cov) {
        int64_t n = 0;
        for (int32_t r = 0; r < src->height; r++) n += stats[r].covered;
        out->info.coverage = (float)((double)n / ((double)src->width * src->height));
      }
    }
    if (keep_cov) {
      keep_coverage(&next, &w, opts->alpha_coverage, out->info.coverage);
      j.encode = encode;
      if ((st = encode_level(ctx, &j))) goto fail_next;
    }
    tk_image_free(ctx, &prev);
    prev = next;
    if (fuse || stream2) prev = next2, k++; /* level 2 made too */
    if ((st = tk__progress(ctx, (double)k / (levels - 1)))) goto fail;
    continue;
  fail_next:
    tk_image_free(ctx, &next);
    tk_image_free(ctx, &next2);
    goto fail;
  }
  if (levels == 1) /* no level made: analyse level 0 alone */
    for (int32_t r = 0; r < src->height; r++) {
      tk__conv_row(decode, tk_image_row(src, r), row0, (size_t)src->width,
                   row0 + (size_t)src->width * src->channels);
      after_decode(&j0, row0, r, 1, 0);
    }
  { /* what level 0 holds, in row order */
    double sum[4] = {0, 0, 0, 0};
    int constant = 1, opaque = 1, mono = w.nc - w.has_alpha >= 3;
    int64_t bad = 0;
    for (int32_t r = 0; r < src->height; r++) {
      for (int c = 0; c < 4; c++) sum[c] += stats[r].sum[c];
      bad += stats[r].bad;
      constant &= stats[r].constant, opaque &= stats[r].opaque, mono &= stats[r].mono;
    }
    if (keep_cov && levels == 1) {
      int64_t n = 0;
      for (int32_t r = 0; r < src->height; r++) n += stats[r].covered;
      out->info.coverage = (float)((double)n / ((double)src->width * src->height));
    }
    out->info.nonfinite = bad;
    out->info.constant = constant && !bad;
    out->info.opaque = opaque;
    out->info.monochrome = mono;
    if (bad && !opts->keep_nonfinite) tk_log(ctx, TK_LOG_WARNING, "mip: %lld NaN or infinite values set to 0", (long long)bad);
    if (bad && opts->keep_nonfinite) /* NaNs kept: one bit pattern for all */
      for (int32_t k = 1; k < out->num_levels; k++) canonical_nans(&out->levels[k]);
    /* the average of level 0 (alpha-weighted colour, straight) */
    double n = (double)src->width * src->height;
    int ncol = w.nc - w.has_alpha;
    double alpha_sum = w.has_alpha ? sum[w.nc - 1] : n;
    double denom = w.premul ? alpha_sum : n; /* premultiplied colour: the alpha-weighted mean */
    for (int c = 0; c < 3; c++) {
      int from = ncol == 1 ? 0 : c; /* grey is replicated; a missing blue is 0 */
      out->info.average[c] = from < ncol && denom > 0 ? (float)(sum[from] / denom) : 0.0f;
    }
    out->info.average[3] = (float)(alpha_sum / n);
    for (int c = 0; c < 4; c++)
      if (isnan(out->info.average[c])) out->info.average[c] = NAN;
  }
  if ((st = level0_make(ctx, src, &in, &like, as_input && opts->borrow_level0,
                        out->info.nonfinite && !opts->keep_nonfinite, out)))
    goto fail;
  tk_image_free(ctx, &prev);
  tk_free(ctx, stats);
  tk_free(ctx, row0);
  tk__conv_free(ctx, decode);
  tk__conv_free(ctx, encode);
  return TK_OK;
fail:
  tk_image_free(ctx, &prev);
  tk_free(ctx, stats);
  tk_free(ctx, row0);
  tk__conv_free(ctx, decode);
  tk__conv_free(ctx, encode);
  tk_mip_chain_free(ctx, out);
  return st;
}
