/* SIMD without intrinsics: a pixel loop is written once, in plain C or GCC
 * vector extensions, as an always-inline body; TK_SIMD_VOID makes two copies
 * of it, one for the baseline instruction set and one compiled for AVX2, and
 * a function that calls the one the processor runs (TK_SIMD=0 in the
 * environment forces the baseline). Both copies do the same IEEE operations
 * on every value in the same order (no FMA: -ffp-contract=off, and
 * reductions are never reassociated), so they give the same bytes. Internal. */
#ifndef TEXKIT_SIMD_H
#define TEXKIT_SIMD_H

#include "internal.h"


#define TK_INLINE static inline __attribute__((always_inline))

/* 8 floats, loaded and stored at any alignment (GCC splits them in two on
 * processors without 256-bit vectors). */
typedef float tk_v8f __attribute__((vector_size(32), aligned(4)));
typedef float tk_v4f __attribute__((vector_size(16), aligned(4)));

#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
#define TK_SIMD_VOID(name, params, args)                                       \
  static void name##_plain params { name##_body args; }                        \
  __attribute__((target("avx2"))) static void name##_avx2 params { name##_body args; } \
  static void name params {                                                    \
    if (tk__simd_avx2()) name##_avx2 args;                                     \
    else name##_plain args;                                                    \
  }
#else
#define TK_SIMD_VOID(name, params, args)                                       \
  static void name params { name##_body args; }
#endif

#endif
