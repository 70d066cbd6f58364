/* SIMD without intrinsics: a pixel loop is written once, in plain C or GCC
 * vector extensions, as an always-inline body; TK_SIMD_VOID makes three
 * copies of it, for the baseline instruction set, for AVX2 and for AVX-512,
 * and a function that calls the one the processor runs (TK_SIMD=0 in the
 * environment forces the baseline, TK_SIMD=avx2 stops at AVX2). Every copy
 * does the same IEEE operations on every value in the same order (no FMA:
 * -ffp-contract=off, and reductions are never reassociated), so they give
 * the same bytes. Internal.
 *
 * Hand-written kernels, for what the compiler does not vectorize well, are
 * functions compiled with an instruction set's flags (lib/CMakeLists.txt
 * gives a file `-mavx2 -mf16c`, or the AVX-512 set with VBMI), each in a
 * stage of its own: the conversions' (table lookups, the sRGB encoder, half
 * floats) are core's, in simd_avx2.c and simd_avx512.c, declared at the end
 * of this file; a stage keeps its own beside it (lib/mip/stats_avx2.c and
 * stats_avx512.c, declared in lib/mip/mip_internal.h), so that adding one
 * edits only that stage and the flags list. Each file builds a stand-in
 * when its instructions are missing; callers call a kernel only when
 * tk__simd_avx2() / tk__simd_avx512() says the level runs. */
#ifndef TEXKIT_SIMD_H
#define TEXKIT_SIMD_H

#include "internal.h"

#include <stdint.h>
#include <string.h>


#define TK_INLINE static inline __attribute__((always_inline))

/* 8 floats, loaded and stored at any alignment (GCC splits them in two on
 * processors without 256-bit vectors). */
typedef float tk_v8f __attribute__((vector_size(32), aligned(4)));
typedef float tk_v4f __attribute__((vector_size(16), aligned(4)));
typedef uint32_t tk_v8u __attribute__((vector_size(32), aligned(4)));
typedef int32_t tk_v8i __attribute__((vector_size(32), aligned(4)));
typedef float tk_v16f __attribute__((vector_size(64), aligned(4)));
typedef int32_t tk_v16i __attribute__((vector_size(64), aligned(4)));

#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
#if defined(__clang__) /* clang's target attribute has no vector-width preference */
#define TK_SIMD_TARGET_AVX512 "avx512f,avx512bw,avx512vl,avx512dq"
#else
#define TK_SIMD_TARGET_AVX512 "avx512f,avx512bw,avx512vl,avx512dq,prefer-vector-width=512"
#endif
/* Three copies of name##_body: baseline, AVX2, and AVX-512 (level 2; the
 * compiler's own vectorization at 16 floats, the explicit 8-float vectors
 * as they are), and the function that calls the one the processor runs. */
#define TK_SIMD_VOID(name, params, args) TK_SIMD_VOID3(name, name, params, args)
/* The same with the AVX-512 copy made from a body of its own,
 * `wide##_body`, written for 16-float vectors; it must do the same
 * operations on every value as name##_body. */
#define TK_SIMD_VOID3(name, wide, params, args)                                \
  static void name##_plain params { name##_body args; }                        \
  __attribute__((target("avx2"))) static void name##_avx2 params { name##_body args; } \
  __attribute__((target(TK_SIMD_TARGET_AVX512))) static void name##_avx512 params { wide##_body args; } \
  static void name params {                                                    \
    const int level = tk__simd_level();                                        \
    if (level >= 2) name##_avx512 args;                                        \
    else if (level) name##_avx2 args;                                          \
    else name##_plain args;                                                    \
  }
#else
#define TK_SIMD_VOID(name, params, args)                                       \
  static void name params { name##_body args; }
#define TK_SIMD_VOID3(name, wide, params, args)                                \
  static void name params { name##_body args; }

#endif

/* The exact linear -> 8-bit sRGB encoder's tables (convert.c). */
#define SRGB8_LO_BITS 0x39000000u /* 2^-13 */
#define SRGB8_BUCKETS (13 * 256)
typedef struct srgb8_encoder {
  float t[256]; /* t[k] = T((k + 1/2) / 255); t[255] = +inf */
  uint8_t bucket[SRGB8_BUCKETS];
  uint8_t pad[4]; /* a 4-byte gather of the last bucket stays inside */
  int exact;      /* the one-comparison property holds (always, in practice) */
  /* the AVX-512 encoder's: the byte planes of t, and 65536 * 255 * 1.055 *
   * 2^(e / 2.4) for the octaves e = -13..-1, each at the low 4 bits of the
   * biased exponent of 2^e */
  uint8_t tplanes[4][256];
  float octave[16];
} srgb8_encoder;

/* The scalar encoder: x clamped to [2^-13, 1) (NaN to the bottom), the
 * bucket of its top bits, one comparison with the rounding threshold. */
static inline uint8_t tk__srgb8_encode(const srgb8_encoder *e, float x) {
  const float lo = 0x1p-13f, hi = 0x1.fffffep-1f; /* SRGB8_LO_BITS; just below 1 */
  x = x > lo ? x : lo;
  x = x < hi ? x : hi;
  uint32_t u;
  memcpy(&u, &x, sizeof u);
  unsigned k = e->bucket[(u - SRGB8_LO_BITS) >> 15];
  k += x >= e->t[k];
  return (uint8_t)k;
}

/* Alpha to 8 bits: clamped to [0, 1] (NaN to 0), * 255 + 0.5, truncated. */
static inline uint8_t tk__quantize8(float a) {
  a = a > 0.0f ? (a < 1.0f ? a : 1.0f) : 0.0f;
  return (uint8_t)(a * 255.0f + 0.5f);
}

/* One premultiplied linear RGBA float texel -> straight sRGB RGBA u8. */
static inline void tk__srgb8_unpremul_texel(const srgb8_encoder *e, const float *f, uint8_t *b) {
  const float a = f[3], inv = a != 0.0f ? 1.0f / a : 0.0f;
  b[0] = tk__srgb8_encode(e, f[0] * inv), b[1] = tk__srgb8_encode(e, f[1] * inv);
  b[2] = tk__srgb8_encode(e, f[2] * inv), b[3] = tk__quantize8(a);
}

/* Hand-written AVX2 loops (simd_avx2.c), for conversions the compiler does
 * not vectorize (table lookups are gathers). Same results as the scalar
 * loops they replace; call only when tk__simd_avx2(). n: texels for the RGBA
 * kernels, values for the flat ones. */
TK_INTERNAL void tk__avx2_u8_premul_rgba(const uint8_t *in, float *out, size_t n, const float *clut,
                                         const float *alut);
TK_INTERNAL void tk__avx2_u8_lut(const uint8_t *in, float *out, size_t n, const float *lut);
TK_INTERNAL void tk__avx2_srgb8_rgba_unpremul(const float *in, uint8_t *out, size_t n,
                                              const srgb8_encoder *e);
TK_INTERNAL void tk__avx2_srgb8(const float *in, uint8_t *out, size_t n, const srgb8_encoder *e);
TK_INTERNAL void tk__avx2_f32_to_f16(const float *in, uint16_t *out, size_t n);
TK_INTERNAL void tk__avx2_f16_to_f32(const uint16_t *in, float *out, size_t n);

/* Hand-written AVX-512 loops (simd_avx512.c): the same results again, table
 * lookups by byte permutes of a table's four byte planes (planes[p][i] is
 * byte p of table[i]; tk__planes_make), the encoder by a guess and the
 * threshold of the guess; call
 * only when tk__simd_avx512(). The tables are passed too, for the tails. */
TK_INTERNAL void tk__planes_make(const float table[256], uint8_t planes[4][256]);
TK_INTERNAL void tk__avx512_u8_premul_rgba(const uint8_t *in, float *out, size_t n,
                                           const uint8_t cplanes[4][256], const float *clut,
                                           const float *alut);
TK_INTERNAL void tk__avx512_u8_lut(const uint8_t *in, float *out, size_t n, const uint8_t planes[4][256],
                                   const float *lut);
TK_INTERNAL void tk__avx512_srgb8_rgba_unpremul(const float *in, uint8_t *out, size_t n,
                                                const srgb8_encoder *e);
TK_INTERNAL void tk__avx512_srgb8(const float *in, uint8_t *out, size_t n, const srgb8_encoder *e);

#endif
