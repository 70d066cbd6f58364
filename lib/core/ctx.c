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

