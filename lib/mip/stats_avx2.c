/* The statistics of level 0's RGBA rows with AVX2 (compiled with -mavx2,
 * as lib/core/simd_avx2.c): the same sums and flags as stats.c's
 * stats_add_4. Called only when tk__simd_avx2(); elsewhere a stand-in. */
#include "mip_internal.h"

#if defined(__AVX2__)
#include <immintrin.h>

/* A row's statistics over n RGBA float texels, as simd_avx512.c's
 * tk__avx512_stats_rgba gathers them (stats.c's stats_add_4 body): two texels
 * a vector, so vector i of a block of 16 texels holds texels 2i and 2i + 1,
 * and (v0 + v2) + (v4 + v6) is the block's sum (t[k] + t[4 + k]) +
 * (t[8 + k] + t[12 + k]) of sets 0 and 1, (v1 + v3) + (v5 + v7) that of sets
 * 2 and 3; the flags' work skipped once both are known for the row. */
void tk__avx2_stats_rgba(const float *q, size_t n, int has_a, const float first[4], double s[4][4],
                         uint32_t *differ, uint32_t *notmono, uint32_t *below) {
  __m256d acc[4];
  for (int k = 0; k < 4; k++) acc[k] = _mm256_loadu_pd(s[k]);
  const __m128 f4 = _mm_loadu_ps(first);
  const __m256i fv = _mm256_castps_si256(_mm256_set_m128(f4, f4));
  const __m256i mm = _mm256_setr_epi32(-1, -1, 0, 0, -1, -1, 0, 0); /* lanes R ^ G, G ^ B */
  const __m256i one = _mm256_set1_epi32(0x3f800000);
  const int am = has_a ? 0x88 : 0;
  __m256i d = _mm256_setzero_si256(), m = d, amin = one;
  int known = *differ && *notmono;
  size_t x = 0;
  for (; x + 16 <= n; x += 16) {
    __m256 v[8];
    for (int k = 0; k < 8; k++) v[k] = _mm256_loadu_ps(q + x * 4 + 8 * k);
    const __m256 ta = _mm256_add_ps(_mm256_add_ps(v[0], v[2]), _mm256_add_ps(v[4], v[6]));
    const __m256 tb = _mm256_add_ps(_mm256_add_ps(v[1], v[3]), _mm256_add_ps(v[5], v[7]));
    acc[0] = _mm256_add_pd(acc[0], _mm256_cvtps_pd(_mm256_castps256_ps128(ta)));
    acc[1] = _mm256_add_pd(acc[1], _mm256_cvtps_pd(_mm256_extractf128_ps(ta, 1)));
    acc[2] = _mm256_add_pd(acc[2], _mm256_cvtps_pd(_mm256_castps256_ps128(tb)));
    acc[3] = _mm256_add_pd(acc[3], _mm256_cvtps_pd(_mm256_extractf128_ps(tb, 1)));
    if (am)
      for (int k = 0; k < 8; k++) /* alpha lanes only; the others stay 1 */
        amin = _mm256_min_epi32(amin, _mm256_blend_epi32(one, _mm256_castps_si256(v[k]), 0x88));
    if (known) continue;
    for (int k = 0; k < 8; k++) {
      const __m256i u = _mm256_castps_si256(v[k]);
      d = _mm256_or_si256(d, _mm256_xor_si256(u, fv));
      const __m256i r = _mm256_xor_si256(u, _mm256_shuffle_epi32(u, 0xf9)); /* lanes 1, 2, 3, 3 */
      m = _mm256_or_si256(m, _mm256_and_si256(r, mm));
    }
    if (x % 256 == 240) known = !_mm256_testz_si256(d, d) && !_mm256_testz_si256(m, m);
  }
  for (int k = 0; k < 4; k++) _mm256_storeu_pd(s[k], acc[k]);
  uint32_t dl[8], ml[8], al[8];
  _mm256_storeu_si256((__m256i *)dl, d);
  _mm256_storeu_si256((__m256i *)ml, m);
  _mm256_storeu_si256((__m256i *)al, amin);
  uint32_t dd = 0, mo = 0, b = 0;
  for (int k = 0; k < 8; k++) dd |= dl[k], mo |= ml[k], b |= (int32_t)al[k] < 0x3f800000;
  tk__stats_rgba_tail(q, x, n, has_a, first, s, dd, mo, b, differ, notmono, below);
}

#else /* not x86: never called (tk__simd_avx2() is 0) */

void tk__avx2_stats_rgba(const float *q, size_t n, int has_a, const float first[4], double s[4][4],
                         uint32_t *differ, uint32_t *notmono, uint32_t *below) {
  (void)q, (void)n, (void)has_a, (void)first, (void)s, (void)differ, (void)notmono, (void)below;
}
#endif
