/* AVX-512 loops (F, BW, VL, DQ and VBMI) for the conversions whose AVX2
 * forms are bound by gathers: 8-bit codes through 256-entry float tables and
 * the exact sRGB encoder. On the processors that have VBMI a gather costs
 * about a cycle a lane; a byte permute of two registers looks up 64 bytes of a
 * 128-entry table in one instruction, so a table of 256 floats is kept as
 * four byte planes (tk__planes_make) and looked up 64 codes at a time. The
 * encoder's thresholds are found by a branch-free binary search whose tables
 * fit in registers. Each loop does, value for value, the IEEE operations of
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
  size_t x = 0;
  for (; x + 16 <= n; x += 16) {
    const __m512i raw = _mm512_loadu_si512((const void *)(in + x * 4));
    __m512i c[4];
    lookup64(raw, &t, c);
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

/* The encoder's search tables in registers. */
typedef struct search_reg {
  __m512 top, l64, l32, l16, l8, l4[2], l2[4], l1[8];
} search_reg;

static inline void search_load(const srgb8_encoder *e, search_reg *r) {
  const float *s = e->search;
  r->top = _mm512_set1_ps(e->t[127]);
  r->l64 = _mm512_loadu_ps(s), r->l32 = _mm512_loadu_ps(s + 16);
  r->l16 = _mm512_loadu_ps(s + 32), r->l8 = _mm512_loadu_ps(s + 48);
  for (int k = 0; k < 2; k++) r->l4[k] = _mm512_loadu_ps(s + 64 + 16 * k);
  for (int k = 0; k < 4; k++) r->l2[k] = _mm512_loadu_ps(s + 96 + 16 * k);
  for (int k = 0; k < 8; k++) r->l1[k] = _mm512_loadu_ps(s + 160 + 16 * k);
}

/* One step: pos += s where x >= the step's threshold for pos. */
static inline __m512i step(__m512i pos, __m512 x, __m512 t, int s) {
  const __mmask16 ge = _mm512_cmp_ps_mask(x, t, _CMP_GE_OQ);
  return _mm512_mask_add_epi32(pos, ge, pos, _mm512_set1_epi32(s));
}

/* The code of 16 values: x clamped to [2^-13, 1) as the scalar encoder does
 * (NaN to the bottom), then the number of thresholds t[0..254] at or below
 * x by binary search, which is the scalar encoder's bucket-and-comparison
 * result (exact tables). */
static inline __m512i encode16(__m512 x, const search_reg *r) {
  const __m512 lo = _mm512_castsi512_ps(_mm512_set1_epi32((int)SRGB8_LO_BITS));
  const __m512 hi = _mm512_castsi512_ps(_mm512_set1_epi32(0x3f7fffff));
  x = _mm512_max_ps(x, lo); /* NaN -> lo, as x > lo ? x : lo */
  x = _mm512_min_ps(x, hi);
  __m512i pos = step(_mm512_setzero_si512(), x, r->top, 128);
  pos = step(pos, x, _mm512_permutexvar_ps(_mm512_srli_epi32(pos, 7), r->l64), 64);
  pos = step(pos, x, _mm512_permutexvar_ps(_mm512_srli_epi32(pos, 6), r->l32), 32);
  pos = step(pos, x, _mm512_permutexvar_ps(_mm512_srli_epi32(pos, 5), r->l16), 16);
  pos = step(pos, x, _mm512_permutexvar_ps(_mm512_srli_epi32(pos, 4), r->l8), 8);
  __m512i i = _mm512_srli_epi32(pos, 3); /* 0..31 */
  pos = step(pos, x, _mm512_permutex2var_ps(r->l4[0], i, r->l4[1]), 4);
  i = _mm512_srli_epi32(pos, 2); /* 0..63 */
  const __mmask16 b5 = _mm512_test_epi32_mask(i, _mm512_set1_epi32(32));
  __m512 t = _mm512_mask_blend_ps(b5, _mm512_permutex2var_ps(r->l2[0], i, r->l2[1]),
                                  _mm512_permutex2var_ps(r->l2[2], i, r->l2[3]));
  pos = step(pos, x, t, 2);
  i = _mm512_srli_epi32(pos, 1); /* 0..127 */
  const __mmask16 c5 = _mm512_test_epi32_mask(i, _mm512_set1_epi32(32));
  const __mmask16 c6 = _mm512_test_epi32_mask(i, _mm512_set1_epi32(64));
  __m512 t0 = _mm512_mask_blend_ps(c5, _mm512_permutex2var_ps(r->l1[0], i, r->l1[1]),
                                   _mm512_permutex2var_ps(r->l1[2], i, r->l1[3]));
  __m512 t1 = _mm512_mask_blend_ps(c5, _mm512_permutex2var_ps(r->l1[4], i, r->l1[5]),
                                   _mm512_permutex2var_ps(r->l1[6], i, r->l1[7]));
  return step(pos, x, _mm512_mask_blend_ps(c6, t0, t1), 1);
}

/* Premultiplied linear RGBA float -> straight sRGB RGBA u8. */
void tk__avx512_srgb8_rgba_unpremul(const float *in, uint8_t *out, size_t n, const srgb8_encoder *e) {
  search_reg r;
  search_load(e, &r);
  const __m512 zero = _mm512_setzero_ps(), one = _mm512_set1_ps(1.0f);
  const __m512 c255 = _mm512_set1_ps(255.0f), half = _mm512_set1_ps(0.5f);
  size_t x = 0;
  for (; x + 4 <= n; x += 4) {
    const __m512 v = _mm512_loadu_ps(in + x * 4);
    const __m512 a = _mm512_permute_ps(v, 0xff);
    /* 1 / a, and 0 where a == 0 (a NaN stays NaN, as a != 0 ? 1 / a : 0) */
    const __m512 inv = _mm512_maskz_div_ps(_mm512_cmp_ps_mask(a, zero, _CMP_NEQ_UQ), one, a);
    __m512i code = encode16(_mm512_mul_ps(v, inv), &r);
    /* alpha: clamped to [0, 1] (NaN -> 0), * 255 + 0.5, truncated */
    __m512 ac = _mm512_min_ps(_mm512_max_ps(v, zero), one);
    ac = _mm512_maskz_mov_ps(_mm512_cmp_ps_mask(v, v, _CMP_ORD_Q), ac);
    const __m512i aq = _mm512_cvttps_epi32(_mm512_add_ps(_mm512_mul_ps(ac, c255), half));
    code = _mm512_mask_mov_epi32(code, 0x8888, aq);
    _mm_storeu_si128((__m128i *)(void *)(out + x * 4), _mm512_cvtepi32_epi8(code));
  }
  for (; x < n; x++) tk__srgb8_unpremul_texel(e, in + x * 4, out + x * 4);
}

/* Linear float -> sRGB u8, every value a colour. */
void tk__avx512_srgb8(const float *in, uint8_t *out, size_t n, const srgb8_encoder *e) {
  search_reg r;
  search_load(e, &r);
  size_t i = 0;
  for (; i + 16 <= n; i += 16)
    _mm_storeu_si128((__m128i *)(void *)(out + i), _mm512_cvtepi32_epi8(encode16(_mm512_loadu_ps(in + i), &r)));
  for (; i < n; i++) out[i] = tk__srgb8_encode(e, in[i]);
}

/* A row's statistics over n RGBA float texels, as mip.c's stats_add_4 body
 * gathers them: texel x's values added to the double sums of set x mod 4 (a
 * tail of n mod 4 texels to set 0), in order; the bits that differ from the
 * first texel, those of R ^ G and G ^ B, and whether an alpha is below 1. */
void tk__avx512_stats_rgba(const float *q, size_t n, int has_a, const float first[4], double s[4][4],
                           uint32_t *differ, uint32_t *notmono, uint32_t *below) {
  __m512d s01 = _mm512_loadu_pd(s[0]), s23 = _mm512_loadu_pd(s[2]);
  const __m512i fv = _mm512_castps_si512(_mm512_broadcast_f32x4(_mm_loadu_ps(first)));
  const __m512i mm = _mm512_set4_epi32(0, 0, -1, -1); /* lanes R ^ G, G ^ B */
  const __m512i one = _mm512_set1_epi32(0x3f800000);
  const __mmask16 am = has_a ? 0x8888 : 0;
  __m512i d = _mm512_setzero_si512(), m = d, amin = one;
  size_t x = 0;
  for (; x + 4 <= n; x += 4) {
    const __m512 v = _mm512_loadu_ps(q + x * 4);
    s01 = _mm512_add_pd(s01, _mm512_cvtps_pd(_mm512_castps512_ps256(v)));
    s23 = _mm512_add_pd(s23, _mm512_cvtps_pd(_mm512_extractf32x8_ps(v, 1)));
    const __m512i u = _mm512_castps_si512(v);
    d = _mm512_ternarylogic_epi32(d, u, fv, 0xf6); /* d | (u ^ fv) */
    const __m512i r = _mm512_xor_si512(u, _mm512_shuffle_epi32(u, (_MM_PERM_ENUM)0xf9)); /* lanes 1, 2, 3, 3 */
    m = _mm512_ternarylogic_epi32(m, r, mm, 0xf8); /* m | (r & mm) */
    amin = _mm512_mask_min_epi32(amin, am, amin, u);
  }
  _mm512_storeu_pd(s[0], s01);
  _mm512_storeu_pd(s[2], s23);
  const uint32_t *f = (const uint32_t *)(const void *)first;
  uint32_t dd = (uint32_t)_mm512_reduce_or_epi32(d), mo = (uint32_t)_mm512_reduce_or_epi32(m);
  uint32_t b = _mm512_reduce_min_epi32(amin) < 0x3f800000;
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
void tk__avx512_stats_rgba(const float *q, size_t n, int has_a, const float first[4], double s[4][4],
                           uint32_t *differ, uint32_t *notmono, uint32_t *below) {
  (void)q, (void)n, (void)has_a, (void)first, (void)s, (void)differ, (void)notmono, (void)below;
}
#endif
