/* The context: defaults, allocation through it, logging, progress. */
#define _DEFAULT_SOURCE /* madvise */
#include "internal.h"

#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#ifdef __linux__
#include <sys/mman.h>
#endif

/* Buffers this large are aligned to 2 MiB and asked to use huge pages:
 * a fresh 256 MiB image otherwise costs 65536 page faults on first touch. */
#define TK_HUGE_ALLOC (UINT64_C(4) << 20)
#define TK_HUGE_ALIGN ((size_t)2 << 20)

static void default_log(void *user, tk_log_level level, const char *message) {
  (void)user;
  fprintf(stderr, "texkit: %s%s\n", level == TK_LOG_WARNING ? "warning: " : "",
          message);
}

static const tk_ctx default_ctx = {
    .size = sizeof(tk_ctx),
    .log = default_log,
    .log_level = TK_LOG_WARNING,
    .max_dimension = TK_DEFAULT_MAX_DIMENSION,
    .max_bytes = TK_DEFAULT_MAX_BYTES,
};

void tk_ctx_init(tk_ctx *ctx) {
  if (ctx) *ctx = default_ctx;
}

const tk_ctx *tk__ctx(const tk_ctx *ctx) { return ctx ? ctx : &default_ctx; }

void tk_log_discard(void *user, tk_log_level level, const char *message) { (void)user, (void)level, (void)message; }

void tk__vlog(const tk_ctx *ctx, tk_log_level level, const char *fmt,
              va_list ap) {
  ctx = tk__ctx(ctx);
  if (level > tk__log_level(ctx)) return;
  char buf[1024];
  vsnprintf(buf, sizeof buf, fmt, ap);
  (ctx->log ? ctx->log : default_log)(ctx->user, level, buf);
}

void tk_log(const tk_ctx *ctx, tk_log_level level, const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  tk__vlog(ctx, level, fmt, ap);
  va_end(ap);
}

tk_status tk__fail(const tk_ctx *ctx, tk_status status, const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  tk__vlog(ctx, TK_LOG_ERROR, fmt, ap);
  va_end(ap);
  return status;
}

tk_status tk__progress(const tk_ctx *ctx, double fraction) {
  ctx = tk__ctx(ctx);
  if (ctx->progress && ctx->progress(ctx->user, fraction))
    return tk__fail(ctx, TK_ERR_CANCELLED, "cancelled");
  return TK_OK;
}

void *tk_alloc(const tk_ctx *ctx, size_t size) {
  ctx = tk__ctx(ctx);
  if (size == 0) size = 1;
  if ((uint64_t)size > tk__max_bytes(ctx)) {
    tk_log(ctx, TK_LOG_ERROR, "a buffer of %zu bytes is over the limit of %llu",
           size, (unsigned long long)tk__max_bytes(ctx));
    return NULL;
  }
  void *p;
  if (ctx->alloc) {
    p = ctx->alloc(ctx->user, size);
  } else if (size >= TK_HUGE_ALLOC) {
    size_t rounded = (size + TK_HUGE_ALIGN - 1) & ~(TK_HUGE_ALIGN - 1);
    p = rounded >= size ? aligned_alloc(TK_HUGE_ALIGN, rounded) : NULL;
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    if (p) madvise(p, rounded, MADV_HUGEPAGE); /* advice only: failure is harmless */
#endif
  } else {
    size_t rounded = (size + 63) & ~(size_t)63;
    p = rounded >= size ? aligned_alloc(64, rounded) : NULL;
  }
  if (!p) tk_log(ctx, TK_LOG_ERROR, "out of memory allocating %zu bytes", size);
  return p;
}

void *tk_calloc(const tk_ctx *ctx, size_t count, size_t size) {
  int overflow = 0;
  uint64_t total = tk__mul_u64(count, size, &overflow);
  if (overflow || total > SIZE_MAX) {
    tk_log(ctx, TK_LOG_ERROR, "allocation of %zu x %zu bytes overflows", count,
           size);
    return NULL;
  }
  void *p = tk_alloc(ctx, (size_t)total);
  if (p) memset(p, 0, (size_t)total);
  return p;
}

void tk_free(const tk_ctx *ctx, void *ptr) {
  if (!ptr) return;
  ctx = tk__ctx(ctx);
  if (ctx->free)
    ctx->free(ctx->user, ptr);
  else
    free(ptr);
}

char *tk__strdup(const tk_ctx *ctx, const char *s) {
  size_t n = strlen(s) + 1;
  char *d = tk_alloc(ctx, n);
  if (d) memcpy(d, s, n);
  return d;
}

#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
#include <cpuid.h>
static _Atomic int simd_state = -1; /* -1: not asked yet */

/* The highest level this processor and build run: AVX2 needs F16C (CPUID
 * leaf 1, ECX bit 29; clang's __builtin_cpu_supports does not know "f16c"),
 * AVX-512 needs F, BW, VL, DQ and VBMI; each needs its loops compiled in. */
static int simd_possible(void) {
  unsigned a, b, c, d;
  int f16c = __get_cpuid(1, &a, &b, &c, &d) && (c & (1u << 29));
  if (!(f16c && __builtin_cpu_supports("avx2") && tk__have_avx2_kernels())) return 0;
  int v512 = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
             __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512dq") &&
             __builtin_cpu_supports("avx512vbmi") && tk__have_avx512_kernels();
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
