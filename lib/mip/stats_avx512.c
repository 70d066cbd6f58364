/* The statistics of level 0's RGBA rows with AVX-512 (compiled with the
 * flags of lib/core/simd_avx512.c): the same sums and flags as stats.c's
 * stats_add_4. Called only when tk__simd_avx512(); elsewhere a stand-in. */
#include "mip_internal.h"

#if defined(__AVX512F__) && defined(__AVX512BW__) && defined(__AVX512VBMI__) && defined(__AVX512DQ__)
#include <immintrin.h>

/* A row's statistics over n RGBA float texels, as stats.c's stats_add_4 body
 * gathers them: each block of 16 texels adds to set j the float sum
 * (t[j] + t[4 + j]) + (t[8 + j] + t[12 + j]) of its texels j mod 4, a tail to
 * set 0; the bits that differ from the first texel, those of R ^ G and G ^ B
 * (only until both are known to be nonzero: what is kept is whether they
 * are), and whether an alpha is below 1. */
void tk__avx512_stats_rgba(const float *q, size_t n, int has_a, const float first[4], double s[4][4],
                           uint32_t *differ, uint32_t *notmono, uint32_t *below) {
  __m512d s01 = _mm512_loadu_pd(s[0]), s23 = _mm512_loadu_pd(s[2]);
  const __m512i fv = _mm512_castps_si512(_mm512_broadcast_f32x4(_mm_loadu_ps(first)));
  const __m512i mm = _mm512_set4_epi32(0, 0, -1, -1); /* lanes R ^ G, G ^ B */
  const __m512i one = _mm512_set1_epi32(0x3f800000);
  const __mmask16 am = has_a ? 0x8888 : 0;
  __m512i d = _mm512_setzero_si512(), m = d, amin = one;
  int known = *differ && *notmono;
  size_t x = 0;
  for (; x + 16 <= n; x += 16) {
    __m512 v[4];
    for (int k = 0; k < 4; k++) v[k] = _mm512_loadu_ps(q + x * 4 + 16 * k);
    const __m512 t = _mm512_add_ps(_mm512_add_ps(v[0], v[1]), _mm512_add_ps(v[2], v[3]));
    s01 = _mm512_add_pd(s01, _mm512_cvtps_pd(_mm512_castps512_ps256(t)));
    s23 = _mm512_add_pd(s23, _mm512_cvtps_pd(_mm512_extractf32x8_ps(t, 1)));
    for (int k = 0; k < 4; k++) amin = _mm512_mask_min_epi32(amin, am, amin, _mm512_castps_si512(v[k]));
    if (known) continue;
    for (int k = 0; k < 4; k++) {
      const __m512i u = _mm512_castps_si512(v[k]);
      d = _mm512_ternarylogic_epi32(d, u, fv, 0xf6); /* d | (u ^ fv) */
      const __m512i r = _mm512_xor_si512(u, _mm512_shuffle_epi32(u, (_MM_PERM_ENUM)0xf9)); /* lanes 1, 2, 3, 3 */
      m = _mm512_ternarylogic_epi32(m, r, mm, 0xf8); /* m | (r & mm) */
    }
    if (x % 256 == 240) known = _mm512_test_epi32_mask(d, d) && _mm512_test_epi32_mask(m, m);
  }
  _mm512_storeu_pd(s[0], s01);
  _mm512_storeu_pd(s[2], s23);
  tk__stats_rgba_tail(q, x, n, has_a, first, s, (uint32_t)_mm512_reduce_or_epi32(d),
                      (uint32_t)_mm512_reduce_or_epi32(m), _mm512_reduce_min_epi32(amin) < 0x3f800000, differ,
                      notmono, below);
}

#else /* not built for AVX-512: never called (tk__simd_avx512() is 0) */

void tk__avx512_stats_rgba(const float *q, size_t n, int has_a, const float first[4], double s[4][4],
                           uint32_t *differ, uint32_t *notmono, uint32_t *below) {
  (void)q, (void)n, (void)has_a, (void)first, (void)s, (void)differ, (void)notmono, (void)below;
}
#endif
