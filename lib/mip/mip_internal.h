/* What the files of lib/mip share: the working form's description, a job
 * (one level made from another), level 0's statistics, the row ring, and
 * the pieces each file gives the others. Internal; every name here is
 * hidden from the shared library.
 *
 *   mip.c        options, their checks, names, level sizes, tk_mip_downsample
 *   chain.c      tk_mip_build: the plan, then the levels, level 0, the info
 *   engine.c     the streaming engines: one level, or two levels at once
 *   ring.c       the per-thread ring of decoded source rows, and windows
 *   passes.c     the separable passes: vertical sums, horizontal rows
 *   box2.c       the fused 2:1 box from the input's bytes
 *   post.c       clamp, renormalization and encoding of finished rows
 *   stats.c      a decoded row of level 0: NaN/Inf, statistics, normals
 *   stats_avx2.c, stats_avx512.c   the hand-written RGBA statistics
 *   coverage.c   alpha coverage kept from level to level
 *   filter.c     the kernels' per-axis weights (filter.h)
 *   nonfinite.c  NaN and Inf counted, and fixed from their 3x3 neighbours
 *   resize.c     an image resampled to any size (opts.resize_pow2)
 *   prefilter.c  maketx's highlight compression and sharpening of a level
 *   given.c      tk_mip_build_given: levels the caller supplies */
#ifndef TEXKIT_MIP_INTERNAL_H
#define TEXKIT_MIP_INTERNAL_H

#include "filter.h"
#include "internal.h"
#include "simd.h"

#include <stdint.h>
#include <string.h>

/* What the first pass over level 0 learns, a row at a time (summed in row
 * order at the end, so the totals do not depend on the thread count). */
typedef struct tk__row_stats {
  double sum[4];
  int64_t bad, covered;
  uint8_t constant, opaque, mono, done;
} tk__row_stats;

/* The working form and what is done to finished rows. */
typedef struct tk__mip_work {
  int nc, has_alpha, premul, normal, data, clamp;
  tk_colorspace space; /* of the working values */
} tk__mip_work;

/* One level made from another, streaming: each output row gathers the source
 * rows of its vertical window (decoded once into a ring when the source is
 * not yet in the working form), filters them vertically into one row, then
 * horizontally into the destination row, which is post-processed and encoded
 * to the output's storage while it is still in cache. Threads take bands of
 * output rows; every row is computed by the same arithmetic whichever thread
 * makes it, so the bytes do not depend on the thread count. */
typedef struct tk__level_job {
  const tk_image *src;    /* the level filtered */
  const tk__conv *decode; /* src storage -> working float; NULL: src is the
                             working float, its rows are read in place */
  int normal_decode;      /* xyz = v * 2 - 1 after decoding */
  int fix;                /* NaN/Inf -> 0 after decoding */
  tk__row_stats *stats;   /* level 0's analysis (src->height rows), or NULL */
  float first_texel[4];   /* for the constant test */
  float cov_thr;          /* > 0: count alpha above it in stats */
  const tk__axis *ax, *ay;
  int minmax;             /* -1 MIN, 1 MAX, 0 a weighted sum */
  tk_image *dst;          /* working float */
  const tk__mip_work *w;  /* post-processing (clamp, renormalize), or NULL */
  const tk__conv *encode; /* working float -> output storage, or NULL */
  tk_image *out;
  tk_image *dst2, *out2;  /* the fused 2:1 box only: the next level too,
                             made from pairs of dst's rows, which are then
                             never stored (dst holds only the size) */
} tk__level_job;

/* ---- nonfinite.c ---- */
/* NaN and Inf values of a float or half image (0 for other formats). */
int64_t tk__image_nonfinite(const tk_image *img);
/* *out (allocated, the same format): src with every NaN and Inf the mean of
 * the finite values of its channel among its 3x3 neighbours (0 if none). */
tk_status tk__box3_nonfinite(const tk_ctx *ctx, const tk_image *src, tk_image *out);

/* ---- resize.c ---- */
/* src (float32) resampled into dst (float32, the same channels, any size)
 * through the filter's axis tables (a kernel in source texels when
 * enlarging). */
tk_status tk__resample(const tk_ctx *ctx, const tk_image *src, tk_mip_filter filter, tk_wrap wrap_s, tk_wrap wrap_t,
                       tk_image *dst);

/* ---- prefilter.c ---- */
/* OpenImageIO's rangecompress / rangeexpand of one value (maketx --hicomp). */
float tk__range_compress(float x);
float tk__range_expand(float y);
/* The colour channels of a working level compressed (expand 0) or expanded
 * (1, then clamped as maketx does: colour >= 0, alpha to [0, 1], not for
 * data maps), in place. */
void tk__hicomp_level(const tk_image *img, const tk__mip_work *w, int expand);
/* *out (allocated, working float): src + amount (src - G src), G the 3x3
 * Gaussian of OpenImageIO's unsharp mask at maketx's width 3, every channel,
 * neighbours through the wraps (maketx --sharpen). */
tk_status tk__sharpen(const tk_ctx *ctx, const tk_image *src, float amount, tk_wrap wrap_s, tk_wrap wrap_t,
                      tk_image *out);

/* ---- mip.c ---- */
/* The caller's options (NULL: the defaults) copied into *o by the options
 * rule (tk__opts_take), then every field checked, the message naming it. */
tk_status tk__mip_take_opts(const tk_ctx *ctx, const tk_mip_opts *user, tk_mip_opts *o);
/* The two axes of a level made from `from` into `to` (their sizes). Free
 * them with tk__axes_free whatever the status. */
typedef struct tk__axes {
  tk__axis x, y;
} tk__axes;
tk_status tk__axes_make(const tk_ctx *ctx, tk__axes *a, const tk_image *from, const tk_image *to, tk_mip_filter filter,
                        tk_wrap wrap_s, tk_wrap wrap_t);
void tk__axes_free(const tk_ctx *ctx, tk__axes *a);
/* -1 for MIN, 1 for MAX, 0 for the filters that sum (tk__level_job.minmax). */
static inline int tk__minmax(tk_mip_filter f) { return f == TK_MIP_MIN ? -1 : f == TK_MIP_MAX ? 1 : 0; }

/* ---- engine.c ---- */
/* Threads for a level of `work` source texels (1 below 65,536). */
int tk__thread_count(const tk_ctx *ctx, int64_t work);
/* Makes j->dst (and j->out) from j->src, on up to `threads` threads. */
tk_status tk__run_level(const tk_ctx *ctx, const tk__level_job *j, int threads);
/* Makes level A (ja; its dst holds only the size) and from it level B (jb)
 * together, A never stored in float. */
tk_status tk__run_two_levels(const tk_ctx *ctx, const tk__level_job *ja, const tk__level_job *jb, int threads);

/* ---- ring.c ---- */
/* The rows a thread holds of a level's source: decoded rows in slots
 * (96 bytes more than a row apart: rows a power of two apart would fall in
 * the same first-level cache sets and evict each other), which row each
 * slot holds, and where that row's values are (the slot, or the source
 * itself when it is already in the working form). */
typedef struct tk__row_ring {
  float *buf;
  size_t stride;
  int n;
  int32_t *tag;
  const float **ptr;
} tk__row_ring;

/* The largest step between the first rows of consecutive windows of ay. */
int tk__window_spread(const tk__axis *ay);
/* Slots for the windows of n consecutive output rows of axis ay (one
 * window when they lie further apart than a window). */
int tk__ring_slots(const tk__axis *ay, int n);
/* 1 when allocated (n slots of row_n floats); free it either way. */
int tk__ring_init(const tk_ctx *ctx, tk__row_ring *rg, int n, size_t row_n);
void tk__ring_free(const tk_ctx *ctx, tk__row_ring *rg);
/* Slot of the window position u (unwrapped row index). */
static inline int tk__ring_slot(const tk__row_ring *rg, int64_t u) { return (int)(((u % rg->n) + rg->n) % rg->n); }
/* Source row r of job j at window position u, in the working form; its
 * statistics recorded when the thread owns it (own0 <= r < own1). scratch:
 * the conversion's (width * 8 floats). */
const float *tk__ring_fetch(const tk__level_job *j, tk__row_ring *rg, int64_t u, int32_t r, int32_t own0,
                            int32_t own1, float *scratch);
/* The window of output row y: its rows (through the ring) and weights, the
 * taps of weight 0 left out. Returns how many. */
int tk__gather(const tk__level_job *j, tk__row_ring *rg, int32_t y, int32_t own0, int32_t own1, const float **rows,
               float *w, float *scratch);

/* ---- passes.c ---- */
/* The vertical pass of one row: d = 0 + w[0] rows[0] + ..., n values (or
 * the min / max of the rows); taps 0: zeros. */
void tk__vrow(const float *const *rows, const float *w, int taps, size_t n, float *d, int minmax);
/* Two vertical sums at once, each the same sum as tk__vrow's. */
void tk__vsum2(const float *const *ra, const float *wa, int na, const float *const *rb, const float *wb, int nb,
               size_t n, float *da, float *db);
/* Four vertical sums of rows whose windows step by two rows through rows[]
 * with the same weights (2:1 inside the image), each tk__vrow's sum. */
void tk__vsum4(const float *const *rows, const float *w, int taps, size_t n, float *const *d);
/* The horizontal pass of one row of nc channels along ax (or min / max). */
void tk__hrow(const float *s, float *d, const tk__axis *ax, int nc, int minmax);

/* ---- box2.c ---- */
/* Whether an axis is the 2:1 box of an even size. */
int tk__is_box2(const tk__axis *a);
/* What tk__box2_rows needs of a thread's memory, in floats. */
size_t tk__box2_floats(int32_t src_width, int32_t dst_width);
/* Output rows y0..y1-1 of the 2:1 box in both axes from a decoded source,
 * fused (and the next level's from pairs of them when j->dst2); mem holds
 * tk__box2_floats. */
void tk__box2_rows(const tk__level_job *j, int32_t y0, int32_t y1, int32_t own0, int32_t own1, float *mem);

/* ---- post.c ---- */
/* Kernels with negative lobes overshoot: n texels' alpha back to [0, 1],
 * colour >= 0. */
void tk__clamp_row(float *p, int32_t n, const tk__mip_work *w);
/* Post-processing (clamp, renormalization) and encoding to out_row (when
 * j->encode) of one finished working row of n texels. tmp: n * channels
 * floats plus n * 8 of conversion scratch. */
void tk__finish_row_at(const tk__level_job *j, float *row, int32_t n, void *out_row, float *tmp);
/* The same for row y of j->dst into row y of j->out. */
void tk__finish_row(const tk__level_job *j, int32_t y, float *tmp);
/* Encodes a whole working level (when it could not be done row by row). */
tk_status tk__encode_level(const tk_ctx *ctx, const tk__level_job *j);
/* Kept NaNs rewritten to the one quiet NaN (float and half levels). */
void tk__canonical_nans(const tk_image *img);

/* ---- stats.c ---- */
/* A row's statistics, gathered over one or more pieces of the row (in
 * order, every piece but the last a multiple of 16 texels): the sums in four
 * sets of double accumulators; each block of 16 texels adds to set j the
 * float sum (t[j] + t[4 + j]) + (t[8 + j] + t[12 + j]) of its texels j mod 4,
 * and the texels of a piece's tail go to set 0 (a fixed order, so the result
 * depends neither on SIMD nor on the pieces);
 * the flags compare bit patterns ("constant" means bitwise equal texels). */
typedef struct tk__stats_acc {
  double s[4][4]; /* [set][channel] */
  uint32_t differ, notmono, below;
  int64_t covered, bad;
} tk__stats_acc;

/* n texels of a row of j's source, in the working form, added to acc. */
void tk__stats_add(const tk__level_job *j, const float *p, int32_t n, tk__stats_acc *acc);
/* A row's accumulated statistics into *st (done). */
void tk__stats_finish(const tk__level_job *j, const tk__stats_acc *acc, tk__row_stats *st);
/* Non-finite values among nv floats. */
int64_t tk__count_nonfinite(const float *p, size_t nv);
/* `from` (nv values of j's source) itself when it is already in the
 * working form (a float copy, no normal mapping) and holds no NaN or Inf,
 * else NULL: then it must be decoded. */
const float *tk__in_place(const tk__level_job *j, const void *from, size_t nv);
/* After decoding nv values: the non-finite ones counted (float storage only,
 * when j->fix or count) and set to 0 when j->fix. */
int64_t tk__fix_values(const tk__level_job *j, float *p, size_t nv, int count);
/* xyz = v * 2 - 1 of n texels when j->normal_decode. */
void tk__map_normals(const tk__level_job *j, float *p, int32_t n);
/* After decoding source row r: the fix, the row's statistics when own, then
 * the normal-map mapping when mapping. */
void tk__after_decode(const tk__level_job *j, float *p, int32_t r, int own, int mapping);

/* The end of the RGBA statistics kernels: texels x..n-1 one at a time (their
 * sums to set 0), and the flags the vector loop gathered (dd: bits that
 * differ from the first texel, mo: R ^ G and G ^ B bits, b: an alpha below
 * 1) added to the row's. */
static inline void tk__stats_rgba_tail(const float *q, size_t x, size_t n, int has_a, const float first[4],
                                       double s[4][4], uint32_t dd, uint32_t mo, uint32_t b, uint32_t *differ,
                                       uint32_t *notmono, uint32_t *below) {
  uint32_t f[4];
  memcpy(f, first, sizeof f);
  for (; x < n; x++) {
    const float *p = q + x * 4;
    uint32_t u[4];
    memcpy(u, p, sizeof u);
    for (int c = 0; c < 4; c++) s[0][c] += p[c], dd |= u[c] ^ f[c];
    if (has_a) b |= (uint32_t)((int32_t)u[3] < 0x3f800000);
    mo |= (u[0] ^ u[1]) | (u[1] ^ u[2]);
  }
  *differ |= dd, *notmono |= mo, *below |= b;
}

/* The statistics of a row of RGBA floats, as stats.c's stats_add_4 makes
 * them, hand-written (stats_avx2.c: call only when tk__simd_avx2();
 * stats_avx512.c: only when tk__simd_avx512()). */
void tk__avx2_stats_rgba(const float *q, size_t n, int has_a, const float first[4], double s[4][4],
                         uint32_t *differ, uint32_t *notmono, uint32_t *below);
void tk__avx512_stats_rgba(const float *q, size_t n, int has_a, const float first[4], double s[4][4],
                           uint32_t *differ, uint32_t *notmono, uint32_t *below);

/* ---- coverage.c ---- */
/* Scales a working level's alpha so that the fraction of texels with alpha
 * above thr is `want`. */
void tk__keep_coverage(const tk_image *img, const tk__mip_work *w, float thr, double want);

#endif
