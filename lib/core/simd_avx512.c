/* AVX-512 loops (F, BW, VL, DQ and VBMI) for the conversions whose AVX2
 * forms are bound by gathers: 8-bit codes through 256-entry float tables and
 * the exact sRGB encoder. On the processors that have VBMI a gather costs
 * about a cycle a lane; a byte permute of two registers looks up 64 bytes of a
 * 128-entry table in one instruction, so a table of 256 floats is kept as
 * four byte planes (tk__planes_make) and looked up 64 codes at a time. The
 * encoder guesses the code from the float's octave and a polynomial, close
 * enough that a threshold, looked up the same way, is needed only for about
 * one value in 3000. Each loop does, value for value, the IEEE operations of
 * the scalar loop it stands in for (convert.c), so the bytes are the same.
 * Compiled with the AVX-512 flags on x86; elsewhere never called. */
#include "simd.h"

#if defined(__AVX512F__) && defined(__AVX512BW__) && defined(__AVX512VBMI__) && defined(__AVX512DQ__)
#include <immintrin.h>

int tk__have_avx512_kernels(void) { return 1; }

/* The four planes of a table in registers: [plane][quarter]. */
typedef struct planes_reg {
  __m512i q[4][4];
} planes_reg;

static inline void planes_load(const uint8_t planes[4][256], planes_reg *r) {
  for (int p = 0; p < 4; p++)
    for (int k = 0; k < 4; k++) r->q[p][k] = _mm512_loadu_si512((const void *)(planes[p] + 64 * k));
}

/* 64 codes -> 64 floats (four registers of 16, in the order of the codes).
 * The codes are first permuted so that the byte interleaves, which work
 * within 128-bit lanes, put the floats back in order: byte 16L + 4m + j takes
 * code 16m + 4L + j. */
static inline void lookup64(__m512i codes, const planes_reg *t, __m512i out[4]) {
  const __m512i order = _mm512_set_epi8(
      63, 62, 61, 60, 47, 46, 45, 44, 31, 30, 29, 28, 15, 14, 13, 12,
      59, 58, 57, 56, 43, 42, 41, 40, 27, 26, 25, 24, 11, 10, 9, 8,
      55, 54, 53, 52, 39, 38, 37, 36, 23, 22, 21, 20, 7, 6, 5, 4,
      51, 50, 49, 48, 35, 34, 33, 32, 19, 18, 17, 16, 3, 2, 1, 0);
  const __m512i idx = _mm512_permutexvar_epi8(order, codes);
  const __mmask64 high = _mm512_movepi8_mask(idx); /* codes 128-255 */
  __m512i b[4];
  for (int p = 0; p < 4; p++) {
    __m512i lo = _mm512_permutex2var_epi8(t->q[p][0], idx, t->q[p][1]);
    __m512i hi = _mm512_permutex2var_epi8(t->q[p][2], idx, t->q[p][3]);
    b[p] = _mm512_mask_blend_epi8(high, lo, hi);
  }
  const __m512i w01lo = _mm512_unpacklo_epi8(b[0], b[1]), w01hi = _mm512_unpackhi_epi8(b[0], b[1]);
  const __m512i w23lo = _mm512_unpacklo_epi8(b[2], b[3]), w23hi = _mm512_unpackhi_epi8(b[2], b[3]);
  out[0] = _mm512_unpacklo_epi16(w01lo, w23lo);
  out[1] = _mm512_unpackhi_epi16(w01lo, w23lo);
  out[2] = _mm512_unpacklo_epi16(w01hi, w23hi);
  out[3] = _mm512_unpackhi_epi16(w01hi, w23hi);
}

/* RGBA u8 -> premultiplied float: colour clut[c] * a, alpha a, where
 * a = alpha * (1/255) as the scalar loop's alut holds it. */
void tk__avx512_u8_premul_rgba(const uint8_t *in, float *out, size_t n, const uint8_t cplanes[4][256],
                               const float *clut, const float *alut) {
  planes_reg t;
  planes_load(cplanes, &t);
  const __m512 inv255 = _mm512_set1_ps(1.0f / 255.0f);
  /* alpha 255 decodes to 255 * (1/255), which is 1 in float: then an opaque
   * texel's colour times it is the colour itself */
  const float a255 = 255.0f * (1.0f / 255.0f);
  const int opaque_is_one = a255 == 1.0f;
  const __m512 one = _mm512_set1_ps(a255);
  size_t x = 0;
  for (; x + 16 <= n; x += 16) {
    const __m512i raw = _mm512_loadu_si512((const void *)(in + x * 4));
    __m512i c[4];
    lookup64(raw, &t, c);
    if (opaque_is_one && !_mm512_mask_cmpneq_epi8_mask(0x8888888888888888ull, raw, _mm512_set1_epi8(-1))) {
      /* 16 opaque texels: colour * 1 is the colour, alpha is 1 */
      for (int k = 0; k < 4; k++)
        _mm512_storeu_ps(out + x * 4 + 16 * k, _mm512_mask_mov_ps(_mm512_castsi512_ps(c[k]), 0x8888, one));
      continue;
    }
    const __m512 a = _mm512_mul_ps(_mm512_cvtepi32_ps(_mm512_srli_epi32(raw, 24)), inv255);
    for (int k = 0; k < 4; k++) { /* texels 4k .. 4k + 3 */
      const __m512i spread = _mm512_set_epi32(4 * k + 3, 4 * k + 3, 4 * k + 3, 4 * k + 3, 4 * k + 2, 4 * k + 2,
                                              4 * k + 2, 4 * k + 2, 4 * k + 1, 4 * k + 1, 4 * k + 1, 4 * k + 1,
                                              4 * k, 4 * k, 4 * k, 4 * k);
      const __m512 ak = _mm512_permutexvar_ps(spread, a);
      const __m512 v = _mm512_mul_ps(_mm512_castsi512_ps(c[k]), ak);
      _mm512_storeu_ps(out + x * 4 + 16 * k, _mm512_mask_mov_ps(v, 0x8888, ak));
    }
  }
  for (; x < n; x++) {
    const uint8_t *b = in + x * 4;
    float *f = out + x * 4;
    const float a = alut[b[3]];
    f[0] = clut[b[0]] * a, f[1] = clut[b[1]] * a, f[2] = clut[b[2]] * a, f[3] = a;
  }
}

/* u8 -> float through one table, every value. */
void tk__avx512_u8_lut(const uint8_t *in, float *out, size_t n, const uint8_t planes[4][256], const float *lut) {
  planes_reg t;
  planes_load(planes, &t);
  size_t i = 0;
  for (; i + 64 <= n; i += 64) {
    __m512i v[4];
    lookup64(_mm512_loadu_si512((const void *)(in + i)), &t, v);
    for (int k = 0; k < 4; k++) _mm512_storeu_si512((void *)(out + i + 16 * k), v[k]);
  }
  for (; i < n; i++) out[i] = lut[in[i]];
}

/* The encoder: a close guess, and a comparison only where the guess is too
 * close to a rounding boundary to tell. Below 0.0031308 the code is the
 * rounding of 255 * 12.92 x; above, of 255 (1.055 x^(1/2.4) - 0.055), where
 * x^(1/2.4) is 2^(e/2.4) (a table of the 13 octaves) times a polynomial of
 * degree 6 in the mantissa. The guess is made in 65536ths of a code, plus
 * one half: G = 65536 (g + 1/2), and R its integer part, so R >> 16 is the
 * code unless the fraction R mod 65536 is within GUESS_MARGIN of 0. The
 * guess is within 5 / 65536 codes of the exact value for every float in
 * [2^-13, 1) (the unit test runs every one; the margin is 8), so outside
 * the margin the code is R >> 16, and inside it (about one value in 4000)
 * it is c = (R - GUESS_MARGIN) >> 16 or c + 1: c + (x >= t[c]), t looked up
 * by byte planes, 64 values at a time, for the vectors that hold one. */
#define GUESS_MARGIN 8 /* 2 GUESS_MARGIN must be a power of two (the testn in guess16) */

typedef struct encoder_reg {
  __m512 octave;
  planes_reg t;
} encoder_reg;

static inline void encoder_load(const srgb8_encoder *e, encoder_reg *r) {
  r->octave = _mm512_loadu_ps(e->octave);
  planes_load(e->tplanes, &r->t);
}

/* R of 16 values already clamped to [2^-13, 1), and in *unsure the lanes
 * whose fraction is within the margin. */
static inline __m512i guess16(__m512 x, const encoder_reg *r, __mmask16 *unsure) {
  const __m512i u = _mm512_castps_si512(x);
  /* the octave's scale (the permute reads the low 4 bits of the exponent) */
  const __m512 scale = _mm512_permutexvar_ps(_mm512_srli_epi32(u, 23), r->octave);
  const __m512 m = _mm512_castsi512_ps(
      _mm512_ternarylogic_epi32(u, _mm512_set1_epi32(0x007fffff), _mm512_set1_epi32(0x3f800000), 0xea)); /* u & a | b */
  /* m^(1/2.4) on [1, 2): Chebyshev interpolation in t = m - 1.5, evaluated
   * as (c0 + c1 t) + t^2 (c2 + c3 t) + t^4 (c4 + c5 t + c6 t^2), three FMAs
   * deep instead of six */
  const __m512 t = _mm512_sub_ps(m, _mm512_set1_ps(1.5f));
  const __m512 t2 = _mm512_mul_ps(t, t), t4 = _mm512_mul_ps(t2, t2);
  __m512 a = _mm512_fmadd_ps(_mm512_set1_ps(0x1.50ccccp-2f), t, _mm512_set1_ps(0x1.2f1e22p+0f));
  const __m512 b = _mm512_fmadd_ps(_mm512_set1_ps(0x1.6f6564p-6f), t, _mm512_set1_ps(-0x1.05f58cp-4f));
  __m512 c = _mm512_fmadd_ps(_mm512_set1_ps(0x1.571c1cp-8f), t, _mm512_set1_ps(-0x1.3c0f1p-7f));
  c = _mm512_fmadd_ps(_mm512_set1_ps(-0x1.60c89ep-9f), t2, c);
  a = _mm512_fmadd_ps(b, t2, a);
  const __m512 p = _mm512_fmadd_ps(c, t4, a);
  const __m512 g = _mm512_fmsub_ps(scale, p, _mm512_set1_ps(65536.0f * (255.0f * 0.055f - 0.5f)));
  const __mmask16 low = _mm512_cmp_ps_mask(x, _mm512_set1_ps(0.0031308f), _CMP_LT_OQ);
  const __m512 gl = _mm512_fmadd_ps(x, _mm512_set1_ps(65536.0f * (255.0f * 12.92f)), _mm512_set1_ps(32768.0f));
  const __m512i q = _mm512_cvttps_epi32(_mm512_mask_mov_ps(g, low, gl));
  /* (R + GUESS_MARGIN) mod 65536 < 2 GUESS_MARGIN */
  *unsure = _mm512_testn_epi32_mask(_mm512_add_epi32(q, _mm512_set1_epi32(GUESS_MARGIN)),
                                    _mm512_set1_epi32(0xffff & -(2 * GUESS_MARGIN)));
  return q;
}

static inline __m512 clamp_code_range(__m512 x) {
  const __m512 lo = _mm512_castsi512_ps(_mm512_set1_epi32((int)SRGB8_LO_BITS));
  const __m512 hi = _mm512_castsi512_ps(_mm512_set1_epi32(0x3f7fffff));
  return _mm512_min_ps(_mm512_max_ps(x, lo), hi); /* NaN -> lo, as x > lo ? x : lo */
}

/* Byte 2 (R >> 16) of each of the four registers' 16 values, in order. */
static inline __m512i code_bytes(const __m512i q[4]) {
  const __m512i byte2 = _mm512_set_epi8(
      126, 122, 118, 114, 110, 106, 102, 98, 94, 90, 86, 82, 78, 74, 70, 66,
      62, 58, 54, 50, 46, 42, 38, 34, 30, 26, 22, 18, 14, 10, 6, 2,
      126, 122, 118, 114, 110, 106, 102, 98, 94, 90, 86, 82, 78, 74, 70, 66,
      62, 58, 54, 50, 46, 42, 38, 34, 30, 26, 22, 18, 14, 10, 6, 2);
  const __m512i c01 = _mm512_permutex2var_epi8(q[0], byte2, q[1]);
  const __m512i c23 = _mm512_permutex2var_epi8(q[2], byte2, q[3]);
  return _mm512_shuffle_i64x2(c01, c23, 0x44);
}

/* The codes of 64 values (four registers in order) as 64 bytes in order;
 * only the lanes of `wanted` (the same in each register) need be right. */
static inline __m512i encode64(const __m512 in[4], const encoder_reg *r, __mmask16 wanted) {
  __m512 x[4];
  __m512i q[4];
  __mmask16 unsure[4];
  for (int k = 0; k < 4; k++) x[k] = clamp_code_range(in[k]), q[k] = guess16(x[k], r, &unsure[k]);
  for (int k = 0; k < 4; k++) unsure[k] &= wanted;
  if (!(unsure[0] | unsure[1] | unsure[2] | unsure[3])) return code_bytes(q);
  /* the lower of the two codes where unsure, and the threshold above it */
  for (int k = 0; k < 4; k++) q[k] = _mm512_mask_sub_epi32(q[k], unsure[k], q[k], _mm512_set1_epi32(GUESS_MARGIN));
  const __m512i codes = code_bytes(q);
  __m512i t[4];
  lookup64(codes, &r->t, t);
  const __mmask16 ge0 = _mm512_mask_cmp_ps_mask(unsure[0], x[0], _mm512_castsi512_ps(t[0]), _CMP_GE_OQ);
  const __mmask16 ge1 = _mm512_mask_cmp_ps_mask(unsure[1], x[1], _mm512_castsi512_ps(t[1]), _CMP_GE_OQ);
  const __mmask16 ge2 = _mm512_mask_cmp_ps_mask(unsure[2], x[2], _mm512_castsi512_ps(t[2]), _CMP_GE_OQ);
  const __mmask16 ge3 = _mm512_mask_cmp_ps_mask(unsure[3], x[3], _mm512_castsi512_ps(t[3]), _CMP_GE_OQ);
  const __mmask64 ge = _kunpackd_mask64(_kunpackw_mask32(ge3, ge2), _kunpackw_mask32(ge1, ge0));
  return _mm512_mask_add_epi8(codes, ge, codes, _mm512_set1_epi8(1));
}

/* Premultiplied linear RGBA float -> straight sRGB RGBA u8, 16 texels a step:
 * one division for the 16 alphas. */
void tk__avx512_srgb8_rgba_unpremul(const float *in, uint8_t *out, size_t n, const srgb8_encoder *e) {
  encoder_reg r;
  encoder_load(e, &r);
  const __m512 zero = _mm512_setzero_ps(), one = _mm512_set1_ps(1.0f);
  const __m512 c255 = _mm512_set1_ps(255.0f), half = _mm512_set1_ps(0.5f);
  const __m512i alphas = _mm512_set_epi32(31, 27, 23, 19, 15, 11, 7, 3, 31, 27, 23, 19, 15, 11, 7, 3);
  size_t x = 0;
  for (; x + 16 <= n; x += 16) {
    __m512 v[4];
    for (int k = 0; k < 4; k++) v[k] = _mm512_loadu_ps(in + x * 4 + 16 * k);
    const __m512 a = _mm512_shuffle_f32x4(_mm512_permutex2var_ps(v[0], alphas, v[1]),
                                          _mm512_permutex2var_ps(v[2], alphas, v[3]), 0x44);
    /* 1 / a, and 0 where a == 0 (a NaN stays NaN, as a != 0 ? 1 / a : 0);
     * 16 opaque texels need neither (x * (1 / 1) is x, NaN aside, which the
     * encoder sends to 0 either way) */
    const int opaque = !_mm512_cmp_ps_mask(a, one, _CMP_NEQ_UQ);
    const __m512 inv = opaque ? one : _mm512_maskz_div_ps(_mm512_cmp_ps_mask(a, zero, _CMP_NEQ_UQ), one, a);
    for (int k = 0; k < 4 && !opaque; k++) {
      const __m512i spread = _mm512_set_epi32(4 * k + 3, 4 * k + 3, 4 * k + 3, 4 * k + 3, 4 * k + 2, 4 * k + 2,
                                              4 * k + 2, 4 * k + 2, 4 * k + 1, 4 * k + 1, 4 * k + 1, 4 * k + 1,
                                              4 * k, 4 * k, 4 * k, 4 * k);
      v[k] = _mm512_mul_ps(v[k], _mm512_permutexvar_ps(spread, inv));
    }
    __m512i codes = encode64(v, &r, 0x7777); /* alpha is quantized apart */
    /* alpha: clamped to [0, 1] (NaN -> 0), * 255 + 0.5, truncated, into byte 3 of each texel */
    const __m512 ac = _mm512_min_ps(_mm512_max_ps(a, zero), one);
    const __m512i aq = _mm512_cvttps_epi32(_mm512_add_ps(_mm512_mul_ps(ac, c255), half));
    codes = _mm512_mask_blend_epi8(0x8888888888888888ull, codes, _mm512_slli_epi32(aq, 24));
    _mm512_storeu_si512((void *)(out + x * 4), codes);
  }
  for (; x < n; x++) tk__srgb8_unpremul_texel(e, in + x * 4, out + x * 4);
}

/* Linear float -> sRGB u8, every value a colour. */
void tk__avx512_srgb8(const float *in, uint8_t *out, size_t n, const srgb8_encoder *e) {
  encoder_reg r;
  encoder_load(e, &r);
  size_t i = 0;
  for (; i + 64 <= n; i += 64) {
    __m512 v[4];
    for (int k = 0; k < 4; k++) v[k] = _mm512_loadu_ps(in + i + 16 * k);
    _mm512_storeu_si512((void *)(out + i), encode64(v, &r, 0xffff));
  }
  for (; i < n; i++) out[i] = tk__srgb8_encode(e, in[i]);
}

#else /* not built for AVX-512: never called (tk__simd_avx512() is 0) */

int tk__have_avx512_kernels(void) { return 0; }
void tk__avx512_u8_premul_rgba(const uint8_t *in, float *out, size_t n, const uint8_t cplanes[4][256],
                               const float *clut, const float *alut) {
  (void)in, (void)out, (void)n, (void)cplanes, (void)clut, (void)alut;
}
void tk__avx512_u8_lut(const uint8_t *in, float *out, size_t n, const uint8_t planes[4][256], const float *lut) {
  (void)in, (void)out, (void)n, (void)planes, (void)lut;
}
void tk__avx512_srgb8_rgba_unpremul(const float *in, uint8_t *out, size_t n, const srgb8_encoder *e) {
  (void)in, (void)out, (void)n, (void)e;
}
void tk__avx512_srgb8(const float *in, uint8_t *out, size_t n, const srgb8_encoder *e) {
  (void)in, (void)out, (void)n, (void)e;
}
#endif
