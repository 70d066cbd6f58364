/* A decoded row of level 0: its NaN/Inf counted and fixed, its statistics
 * (the sums for the average, the constant / opaque / monochrome flags,
 * alpha coverage) gathered by the thread that owns the row, and normal-map
 * values mapped to vectors. RGBA rows at AVX2 and AVX-512 go to the
 * hand-written kernels of stats_avx2.c / stats_avx512.c; every path gives
 * the same sums and flags. */
#include "mip_internal.h"

#include <math.h>

#define TK_ROW_STATS_BODY(NC)                                                  \
  TK_INLINE void stats_add_##NC##_body(const float *q, int32_t n, int has_a, const float *first, tk__stats_acc *acc) { \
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
  TK_SIMD_VOID(stats_add_##NC, (const float *q, int32_t n, int has_a, const float *first, tk__stats_acc *acc), \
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
TK_INLINE void stats_add_3_wide_body(const float *q, int32_t n, int has_a, const float *first, tk__stats_acc *acc) {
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
TK_SIMD_VOID3(stats_add_3, stats_add_3_wide,
              (const float *q, int32_t n, int has_a, const float *first, tk__stats_acc *acc), (q, n, has_a, first, acc))

void tk__stats_add(const tk__level_job *j, const float *p, int32_t n, tk__stats_acc *acc) {
  const int nc = j->src->channels;
  if (nc == 4 && tk__simd_avx2()) {
    (tk__simd_avx512() ? tk__avx512_stats_rgba : tk__avx2_stats_rgba)(
        p, (size_t)n, j->w->has_alpha, j->first_texel, acc->s, &acc->differ, &acc->notmono, &acc->below);
  } else {
    void (*f)(const float *, int32_t, int, const float *, tk__stats_acc *) =
        nc == 1 ? stats_add_1 : nc == 2 ? stats_add_2 : nc == 3 ? stats_add_3 : stats_add_4;
    f(p, n, j->w->has_alpha, j->first_texel, acc);
  }
  if (j->w->has_alpha && j->cov_thr < 1) /* alpha above the coverage threshold */
    for (int32_t x = 0; x < n; x++) acc->covered += p[(size_t)x * nc + nc - 1] > j->cov_thr;
}

void tk__stats_finish(const tk__level_job *j, const tk__stats_acc *acc, tk__row_stats *st) {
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

int64_t tk__count_nonfinite(const float *p, size_t nv) {
  int64_t bad = 0;
  count_nonfinite(p, nv, &bad);
  return bad;
}

const float *tk__in_place(const tk__level_job *j, const void *from, size_t nv) {
  if (!tk__conv_is_copy(j->decode) || j->normal_decode || j->src->format != TK_FORMAT_F32) return NULL;
  return tk__count_nonfinite(from, nv) ? NULL : from;
}

/* After decoding n texels: non-finite values counted (float storage only)
 * and fixed when asked. */
int64_t tk__fix_values(const tk__level_job *j, float *p, size_t nv, int count) {
  const int can_be_bad = j->src->format == TK_FORMAT_F32 || j->src->format == TK_FORMAT_F16;
  int64_t bad = 0;
  if (!can_be_bad || !(j->fix || count)) return 0;
  count_nonfinite(p, nv, &bad);
  if (bad && j->fix)
    for (size_t i = 0; i < nv; i++)
      if (!isfinite(p[i])) p[i] = 0;
  return bad;
}

void tk__map_normals(const tk__level_job *j, float *p, int32_t n) {
  const int nc = j->src->channels;
  if (j->normal_decode)
    for (int32_t x = 0; x < n; x++)
      for (int c = 0; c < 3; c++) p[(size_t)x * nc + c] = p[(size_t)x * nc + c] * 2 - 1;
}

/* After decoding a whole row: the fix, the row's statistics when this
 * thread owns it (of the values as stored), then the normal-map mapping
 * when asked. */
void tk__after_decode(const tk__level_job *j, float *p, int32_t r, int own, int mapping) {
  const int32_t n = j->src->width;
  const int stats = j->stats && own;
  int64_t bad = tk__fix_values(j, p, (size_t)n * j->src->channels, stats);
  if (stats) {
    tk__stats_acc acc;
    memset(&acc, 0, sizeof acc);
    tk__stats_add(j, p, n, &acc);
    acc.bad = bad;
    tk__stats_finish(j, &acc, &j->stats[r]);
  }
  if (mapping) tk__map_normals(j, p, n);
}

