/* The SIMD level the pixel loops run at: what the processor has, lowered by
 * $TK_SIMD, read once and cached. Compiled into each shared library that has
 * SIMD loops (texkit_core and texkit_io), whose copies agree: the same
 * processor, the same environment. */
#include "internal.h"

#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>

/* the loops are compiled with their instructions (lib/CMakeLists.txt sets
 * the flags under the same condition) */
#ifndef TK_SIMD_KERNELS
#define TK_SIMD_KERNELS 0
#endif

#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
#include <cpuid.h>
static _Atomic int simd_state = -1; /* -1: not asked yet */

/* The highest level this processor and build run: AVX2 needs F16C (CPUID
 * leaf 1, ECX bit 29; clang's __builtin_cpu_supports does not know "f16c"),
 * AVX-512 needs F, BW, VL, DQ and VBMI; each needs its loops compiled in. */
static int simd_possible(void) {
  unsigned a, b, c, d;
  int f16c = __get_cpuid(1, &a, &b, &c, &d) && (c & (1u << 29));
  if (!(f16c && __builtin_cpu_supports("avx2") && TK_SIMD_KERNELS)) return 0;
  int v512 = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
             __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512dq") &&
             __builtin_cpu_supports("avx512vbmi") && TK_SIMD_KERNELS;
  return v512 ? 2 : 1;
}
#endif

/* TK_SIMD=0: baseline; TK_SIMD=avx2: no AVX-512; else the highest. */
int tk__simd_level(void) {
#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
  int s = atomic_load_explicit(&simd_state, memory_order_relaxed);
  if (s < 0) {
    const char *e = getenv("TK_SIMD");
    s = simd_possible();
    if (e && !strcmp(e, "0")) s = 0;
    else if (e && !strcmp(e, "avx2") && s > 1) s = 1;
    atomic_store_explicit(&simd_state, s, memory_order_relaxed);
  }
  return s;
#else
  return 0;
#endif
}

int tk__simd_avx2(void) { return tk__simd_level() >= 1; }
int tk__simd_avx512(void) { return tk__simd_level() >= 2; }

int tk__simd_set(int level) {
#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
  int was = tk__simd_level(), can = simd_possible();
  atomic_store_explicit(&simd_state, level < 0 ? 0 : level < can ? level : can, memory_order_relaxed);
  return was;
#else
  (void)level;
  return 0;
#endif
}
