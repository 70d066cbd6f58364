/* Internal helpers shared between the files of the library (tk__ names).
 * Not installed. */
#ifndef TEXKIT_INTERNAL_H
#define TEXKIT_INTERNAL_H

#include "texkit/base.h"
#include "texkit/image.h"

#include <stdarg.h>
#include <string.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#ifdef __cplusplus
extern "C" {
#endif

/* Internals are hidden: no shared library exports a tk__ name. What both
 * libraries need is either inline here (built on the public API) or a
 * source compiled into each (cpu.c); the tests link the static archives,
 * which hold every internal. */
#if defined(__GNUC__)
#define TK_INTERNAL __attribute__((visibility("hidden")))
#else
#define TK_INTERNAL
#endif

/* The context to use: ctx itself, or the defaults (a context of zeros, as
 * base.h defines it) when ctx is NULL. */
static inline const tk_ctx *tk__ctx(const tk_ctx *ctx) {
#ifdef __cplusplus
  static const tk_ctx zero{};
#else
  static const tk_ctx zero = {0};
#endif
  return ctx ? ctx : &zero;
}

/* A context's fields with 0 read as their defaults (base.h): call these
 * rather than reading the fields. */
static inline int32_t tk__max_dimension(const tk_ctx *ctx) {
  ctx = tk__ctx(ctx);
  return ctx->max_dimension > 0 ? ctx->max_dimension : TK_DEFAULT_MAX_DIMENSION;
}
static inline uint64_t tk__max_bytes(const tk_ctx *ctx) {
  ctx = tk__ctx(ctx);
  return ctx->max_bytes ? ctx->max_bytes : TK_DEFAULT_MAX_BYTES;
}
static inline uint64_t tk__max_pixels(const tk_ctx *ctx) {
  ctx = tk__ctx(ctx);
  return ctx->max_pixels ? ctx->max_pixels : TK_DEFAULT_MAX_PIXELS;
}
static inline tk_log_level tk__log_level(const tk_ctx *ctx) {
  ctx = tk__ctx(ctx);
  return ctx->log_level == TK_LOG_DEFAULT ? TK_LOG_WARNING : ctx->log_level;
}

/* The SIMD level the pixel loops run at (see simd.h): 0 baseline, 1 AVX2
 * (with F16C), 2 AVX2 and the AVX-512 loops (F, BW, VL, DQ, VBMI). */
TK_INTERNAL int tk__simd_level(void);
/* 1 when the AVX2 copies of the pixel loops run (level >= 1). */
TK_INTERNAL int tk__simd_avx2(void);
/* 1 when the AVX-512 loops run too (level 2). */
TK_INTERNAL int tk__simd_avx512(void);
/* Sets the level (lowered to what the processor and build allow); returns
 * the previous one. For tests that compare them. */
TK_INTERNAL int tk__simd_set(int level);
/* 1 when simd_avx2.c / simd_avx512.c were compiled with their instructions. */
TK_INTERNAL int tk__have_avx2_kernels(void);
TK_INTERNAL int tk__have_avx512_kernels(void);

/* Logs and returns status, so that error paths read
 * `return tk__fail(ctx, TK_ERR_BAD_FILE, "%s: truncated", path);` */
#define tk__fail(ctx, status, ...) (tk_log((ctx), TK_LOG_ERROR, __VA_ARGS__), (status))
TK_INTERNAL void tk__vlog(const tk_ctx *ctx, tk_log_level level, const char *fmt, va_list ap);

/* Worker threads for `work` units: 1 under `least`, else ctx's (0: all). */
static inline int tk__threads_for(const tk_ctx *ctx, int64_t work, int64_t least) {
  const int t = tk__ctx(ctx)->threads;
  if (work < least) return 1;
#ifdef _OPENMP
  return t > 0 ? t : omp_get_max_threads();
#else
  (void)t;
  return 1;
#endif
}

/* TK_ERR_CANCELLED (logged) when the progress callback asks to stop. */
static inline tk_status tk__progress(const tk_ctx *ctx, double fraction) {
  ctx = tk__ctx(ctx);
  if (ctx->progress && ctx->progress(ctx->user, fraction)) return tk__fail(ctx, TK_ERR_CANCELLED, "cancelled");
  return TK_OK;
}

/* A copy of s through the context's allocator, or NULL. */
static inline char *tk__strdup(const tk_ctx *ctx, const char *s) {
  const size_t n = strlen(s) + 1;
  char *d = (char *)tk_alloc(ctx, n);
  if (d) memcpy(d, s, n);
  return d;
}

/* tk_image_alloc, leaving the pixels uninitialized unless zeroed: for
 * callers that overwrite every byte. */
static inline tk_status tk__image_alloc(const tk_ctx *ctx, int32_t width, int32_t height,
                                        int32_t channels, tk_format format, int zeroed, tk_image *out) {
  if (!out) return TK_ERR_INVALID_ARG;
  memset(out, 0, sizeof *out);
  size_t bytes;
  tk_status st = tk_image_check_size(ctx, width, height, channels, format, &bytes);
  if (st) return st;
  void *data = zeroed ? tk_calloc(ctx, 1, bytes) : tk_alloc(ctx, bytes);
  if (!data) return TK_ERR_NO_MEMORY;
  out->data = data;
  out->width = width;
  out->height = height;
  out->channels = channels;
  out->format = format;
  out->colorspace = TK_COLOR_UNKNOWN;
  out->alpha = (channels == 2 || channels == 4) ? TK_ALPHA_STRAIGHT : TK_ALPHA_NONE;
  return TK_OK;
}

/* A conversion from src's storage, layout, alpha mode and colour space to
 * dst's (sizes are ignored), prepared once and run a row of `width` texels
 * at a time: what tk_image_convert does to every row. scratch holds
 * width * 8 floats (any thread's own). */
typedef struct tk__conv tk__conv;
TK_INTERNAL tk_status tk__conv_new(const tk_ctx *ctx, const tk_image *src, const tk_image *dst,
                                   tk__conv **out);
TK_INTERNAL void tk__conv_row(const tk__conv *c, const void *src_row, void *dst_row, size_t width,
                              float *scratch);
TK_INTERNAL void tk__conv_free(const tk_ctx *ctx, tk__conv *c);
/* 1 when the conversion copies the bytes unchanged. */
TK_INTERNAL int tk__conv_is_copy(const tk__conv *c);

/* The options rule of base.h (OPTIONS): copies a caller's options struct,
 * whose first field is `uint32_t size`, into *dst (the library's own layout,
 * dst_size bytes): the first min(size, dst_size) bytes, the rest zero (the
 * defaults). size 0 (a zero-initialised struct) reads first_size bytes, the
 * struct's first published layout. src NULL: all defaults. dst->size is set
 * to dst_size. */
static inline void tk__opts_take(void *dst, size_t dst_size, const void *src, size_t first_size) {
  memset(dst, 0, dst_size);
  if (src) {
    uint32_t size;
    memcpy(&size, src, sizeof size);
    size_t n = size ? size : first_size;
    memcpy(dst, src, n < dst_size ? n : dst_size);
  }
  const uint32_t own = (uint32_t)dst_size;
  memcpy(dst, &own, sizeof own);
}

/* a * b, or 0 with *overflow set when the product does not fit. */
static inline uint64_t tk__mul_u64(uint64_t a, uint64_t b, int *overflow) {
  uint64_t r;
  if (__builtin_mul_overflow(a, b, &r)) {
    *overflow = 1;
    return 0;
  }
  return r;
}

/* No codec texkit reads packs its pixels more than about 1032:1 (deflate's
 * limit; RLE, LZW, PIZ and baseline JPEG pack less), so a header claiming
 * more than this many times its file's size, plus a MiB, is forged or cut. */
#define TK_MAX_PACKING 4096
/* Refuses an image whose header claims `bytes` of pixels that a file of
 * `file_size` bytes cannot hold: before anything is allocated for them (a
 * 7 KB .hdr claiming 16000 x 16000 would take 3 GB). name may be NULL. */
static inline tk_status tk__check_claim(const tk_ctx *ctx, const char *name, uint64_t bytes, uint64_t file_size) {
  if (bytes / TK_MAX_PACKING <= file_size + ((uint64_t)1 << 20) / TK_MAX_PACKING) return TK_OK;
  return tk__fail(tk__ctx(ctx), TK_ERR_BAD_FILE,
                  "%s%sits header claims %llu bytes of pixels, more than a file of %llu bytes can hold "
                  "(cut or forged)",
                  name ? name : "", name ? ": " : "", (unsigned long long)bytes, (unsigned long long)file_size);
}

/* tk_image_check_size, its one-line message starting with "name: " (the
 * file a reader refuses before reading it); name may be NULL. Inline, so
 * that every library has it. */
static inline tk_status tk__image_check_size_of(const tk_ctx *ctx, const char *name, int64_t width,
                                                int64_t height, int channels, tk_format format, size_t *bytes) {
  ctx = tk__ctx(ctx);
  const char *n = name ? name : "", *sep = name ? ": " : "";
  if (width <= 0 || height <= 0)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "%s%simage size %lldx%lld is empty", n, sep, (long long)width,
                    (long long)height);
  if (channels < 1 || channels > 4)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "%s%s%d channels; texkit images have 1 to 4", n, sep, channels);
  size_t vsize = tk_format_size(format);
  if (!vsize) return tk__fail(ctx, TK_ERR_INVALID_ARG, "%s%sunknown pixel format %d", n, sep, (int)format);
  if (width > tk__max_dimension(ctx) || height > tk__max_dimension(ctx))
    return tk__fail(ctx, TK_ERR_TOO_LARGE, "%s%simage size %lldx%lld is over the limit of %d pixels a side", n,
                    sep, (long long)width, (long long)height, (int)tk__max_dimension(ctx));
  int overflow = 0;
  uint64_t pixels = tk__mul_u64((uint64_t)width, (uint64_t)height, &overflow);
  if (pixels > tk__max_pixels(ctx))
    return tk__fail(ctx, TK_ERR_TOO_LARGE, "%s%simage size %lldx%lld is over the limit of %llu pixels", n, sep,
                    (long long)width, (long long)height, (unsigned long long)tk__max_pixels(ctx));
  uint64_t total = tk__mul_u64(pixels, (uint64_t)channels * vsize, &overflow);
  if (overflow || total > tk__max_bytes(ctx) || total > SIZE_MAX)
    return tk__fail(ctx, TK_ERR_TOO_LARGE, "%s%simage %lldx%lld x %d %s needs %.1f GiB, over the limit of %.1f GiB",
                    n, sep, (long long)width, (long long)height, channels, tk_format_name(format),
                    (double)width * (double)height * channels * vsize / 1073741824.0,
                    (double)tk__max_bytes(ctx) / 1073741824.0);
  if (bytes) *bytes = (size_t)total;
  return TK_OK;
}

#ifdef __cplusplus
}
#endif
#endif
