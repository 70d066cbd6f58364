/* AVX2 loops for the conversions the compiler leaves scalar: 8-bit codes
 * through tables (gathers), the exact sRGB encoder and F16C half
 * conversions (a stage's own kernels live beside it, e.g.
 * lib/mip/stats_avx2.c). Each does, value for
 * value, the IEEE operations of the scalar loop it stands in for (convert.c),
 * so the bytes are the same. Compiled with -mavx2 (no FMA) on x86; elsewhere
 * the stand-ins below are never called. */
#include "simd.h"
#include "texkit/image.h"

#if defined(__AVX2__)
#include <immintrin.h>

int tk__have_avx2_kernels(void) { return 1; }

/* RGBA u8 -> premultiplied float: colour clut[c] * alut[a], alpha alut[a]. */
void tk__avx2_u8_premul_rgba(const uint8_t *in, float *out, size_t n, const float *clut,
                             const float *alut) {
  const __m256 one = _mm256_set1_ps(1.0f);
  size_t x = 0;
  for (; x + 2 <= n; x += 2) { /* two texels a vector, by scalar table loads: on this AMD EPYC they made the
                                  AVX2 box chain 1.4-1.8x as fast as one 8-lane gather (bench_mip, A/B) */
    const uint8_t *b = in + x * 4;
    __m256 v = _mm256_setr_ps(clut[b[0]], clut[b[1]], clut[b[2]], alut[b[3]], clut[b[4]], clut[b[5]], clut[b[6]],
                              alut[b[7]]);
    __m256 a = _mm256_permute_ps(v, 0xff);  /* each texel's alpha in its four lanes */
    a = _mm256_blend_ps(a, one, 0x88);      /* alpha itself times 1 */
    _mm256_storeu_ps(out + x * 4, _mm256_mul_ps(v, a));
  }
  for (; x < n; x++) {
    const uint8_t *b = in + x * 4;
    float *f = out + x * 4;
    const float a = alut[b[3]];
    f[0] = clut[b[0]] * a, f[1] = clut[b[1]] * a, f[2] = clut[b[2]] * a, f[3] = a;
  }
}

/* u8 -> float through one table, every value. */
void tk__avx2_u8_lut(const uint8_t *in, float *out, size_t n, const float *lut) {
  size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    __m256i codes = _mm256_cvtepu8_epi32(_mm_loadl_epi64((const __m128i *)(in + i)));
    _mm256_storeu_ps(out + i, _mm256_i32gather_ps(lut, codes, 4));
  }
  for (; i < n; i++) out[i] = lut[in[i]];
}

/* The encoder on 8 values: clamp to [2^-13, 1), bucket of the top bits, one
 * comparison. */
static inline __m256i encode8(__m256 x, const srgb8_encoder *e) {
  const __m256 lo = _mm256_castsi256_ps(_mm256_set1_epi32((int)SRGB8_LO_BITS));
  const __m256 hi = _mm256_castsi256_ps(_mm256_set1_epi32(0x3f7fffff));
  x = _mm256_max_ps(x, lo); /* NaN -> lo, as x > lo ? x : lo */
  x = _mm256_min_ps(x, hi);
  __m256i idx = _mm256_srli_epi32(_mm256_sub_epi32(_mm256_castps_si256(x), _mm256_set1_epi32((int)SRGB8_LO_BITS)), 15);
  __m256i k = _mm256_and_si256(_mm256_i32gather_epi32((const int *)(const void *)e->bucket, idx, 1),
                               _mm256_set1_epi32(0xff));
  __m256 t = _mm256_i32gather_ps(e->t, k, 4);
  __m256i step = _mm256_castps_si256(_mm256_cmp_ps(x, t, _CMP_GE_OQ)); /* -1 where x >= t */
  return _mm256_sub_epi32(k, step);
}

/* 8 dwords (each < 256) to 8 bytes. */
static inline void store8(uint8_t *out, __m256i v) {
  __m128i lo = _mm256_castsi256_si128(v), hi = _mm256_extracti128_si256(v, 1);
  __m128i w = _mm_packus_epi32(lo, hi);
  _mm_storel_epi64((__m128i *)out, _mm_packus_epi16(w, w));
}

/* Premultiplied linear RGBA float -> straight sRGB RGBA u8, two texels a
 * vector; two opaque ones need no division (x * (1 / 1) is x, NaN aside,
 * which the encoder sends to 0 either way). AVX-512's polynomial guess was
 * tried here too: on 8-float vectors it cost as much as the two gathers. */
void tk__avx2_srgb8_rgba_unpremul(const float *in, uint8_t *out, size_t n, const srgb8_encoder *e) {
  const __m256 zero = _mm256_setzero_ps(), one = _mm256_set1_ps(1.0f);
  const __m256 c255 = _mm256_set1_ps(255.0f), half = _mm256_set1_ps(0.5f);
  size_t x = 0;
  for (; x + 2 <= n; x += 2) {
    __m256 v = _mm256_loadu_ps(in + x * 4);
    __m256 a = _mm256_permute_ps(v, 0xff);
    __m256 c = v;
    if (_mm256_movemask_ps(_mm256_cmp_ps(a, one, _CMP_NEQ_UQ))) {
      __m256 inv = _mm256_div_ps(one, a);
      inv = _mm256_and_ps(inv, _mm256_cmp_ps(a, zero, _CMP_NEQ_UQ)); /* a == 0: 0 */
      c = _mm256_mul_ps(v, inv);
    }
    __m256i code = encode8(c, e);
    /* alpha: clamp to [0, 1] (NaN -> 0), * 255 + 0.5, truncated */
    __m256 ac = _mm256_min_ps(_mm256_max_ps(v, zero), one);
    ac = _mm256_and_ps(ac, _mm256_cmp_ps(v, v, _CMP_ORD_Q));
    __m256i aq = _mm256_cvttps_epi32(_mm256_add_ps(_mm256_mul_ps(ac, c255), half));
    code = _mm256_blend_epi32(code, aq, 0x88);
    store8(out + x * 4, code);
  }
  for (; x < n; x++) tk__srgb8_unpremul_texel(e, in + x * 4, out + x * 4);
}

/* Linear float -> sRGB u8, every value a colour. */
void tk__avx2_srgb8(const float *in, uint8_t *out, size_t n, const srgb8_encoder *e) {
  size_t i = 0;
  for (; i + 8 <= n; i += 8) store8(out + i, encode8(_mm256_loadu_ps(in + i), e));
  for (; i < n; i++) out[i] = tk__srgb8_encode(e, in[i]);
}

/* float <-> half with F16C: round to nearest even, NaNs kept quiet with
 * their top payload bits, as tk_float_to_half does. */
void tk__avx2_f32_to_f16(const float *in, uint16_t *out, size_t n) {
  size_t i = 0;
  for (; i + 8 <= n; i += 8)
    _mm_storeu_si128((__m128i *)(out + i), _mm256_cvtps_ph(_mm256_loadu_ps(in + i), _MM_FROUND_TO_NEAREST_INT));
  for (; i < n; i++) out[i] = tk_float_to_half(in[i]);
}

void tk__avx2_f16_to_f32(const uint16_t *in, float *out, size_t n) {
  size_t i = 0;
  for (; i + 8 <= n; i += 8) _mm256_storeu_ps(out + i, _mm256_cvtph_ps(_mm_loadu_si128((const __m128i *)(in + i))));
  for (; i < n; i++) out[i] = tk_half_to_float(in[i]);
}

#else /* not x86: never called (tk__simd_avx2() is 0) */

int tk__have_avx2_kernels(void) { return 0; }
void tk__avx2_u8_premul_rgba(const uint8_t *in, float *out, size_t n, const float *clut,
                             const float *alut) {
  (void)in, (void)out, (void)n, (void)clut, (void)alut;
}
void tk__avx2_u8_lut(const uint8_t *in, float *out, size_t n, const float *lut) {
  (void)in, (void)out, (void)n, (void)lut;
}
void tk__avx2_srgb8_rgba_unpremul(const float *in, uint8_t *out, size_t n, const srgb8_encoder *e) {
  (void)in, (void)out, (void)n, (void)e;
}
void tk__avx2_srgb8(const float *in, uint8_t *out, size_t n, const srgb8_encoder *e) {
  (void)in, (void)out, (void)n, (void)e;
}
void tk__avx2_f32_to_f16(const float *in, uint16_t *out, size_t n) { (void)in, (void)out, (void)n; }
void tk__avx2_f16_to_f32(const uint16_t *in, float *out, size_t n) { (void)in, (void)out, (void)n; }
#endif
