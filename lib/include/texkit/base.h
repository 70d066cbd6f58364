/* texkit/base.h - statuses, the context, memory and logging, and the rules
 * every header of texkit follows.
 *
 * ERRORS
 *   Every fallible function returns a tk_status; TK_OK is 0 and results go
 *   through out-parameters, which come last. The detail of a failure
 *   ("wood.png: truncated after row 12") goes to ctx->log before the call
 *   returns, starting with the file's name when there is one. Bad files and
 *   caller mistakes get a status, never an assert or an abort. Status values
 *   never change between versions.
 *
 * THE CONTEXT
 *   A tk_ctx is a plain struct the caller owns. Every call takes one; NULL,
 *   or a struct of zeros, means the defaults: malloc/free, errors and
 *   warnings printed to stderr as "texkit: message", no progress, all cores,
 *   and the default size limits. tk_ctx_init() fills in the same defaults
 *   explicitly. texkit keeps no global state (the SIMD level the processor
 *   allows is read once and cached) and starts no threads outside a call.
 *
 * OPTIONS STRUCTS
 *   Every options struct (tk_mip_opts, tk_texture_opts, ...) and tk_ctx
 *   begins with `uint32_t size`, which its _init function sets to sizeof.
 *   Every field's 0 is its default, so `tk_mip_opts o = {0};` is the same as
 *   tk_mip_opts_init(&o), and size 0 reads as the struct's first published
 *   layout. The library reads only the first `size` bytes: fields are added
 *   at the end, so a program built against an older header keeps working.
 *   The _init functions are inline in the headers (tk_opts_init): they zero
 *   and size the struct as the caller's header declares it, so the library
 *   never writes its own, possibly larger, sizeof into a caller's struct.
 *   Enums and values are checked when a call starts, and the message names
 *   the option ("mip: opts.filter 99 is not a filter").
 *
 * THREADS
 *   Calls on different outputs may run at once from any threads, with one
 *   shared tk_ctx if its callbacks allow it. Inside a call texkit may use
 *   up to ctx->threads worker threads (OpenMP): ctx->alloc, ctx->free and
 *   ctx->log may then be called from several of them at the same time, so
 *   they must be thread-safe (the defaults are); ctx->progress is called
 *   only from the thread that made the call. Reading an object another call
 *   made (sampling a tk_texture, reading a tk_mip_chain) is safe from any
 *   number of threads; nothing texkit returns changes behind the caller's
 *   back. texkit never touches process-wide state (umask, locale, signal
 *   handlers, the current directory).
 *
 * OWNERSHIP
 *   Each function's comment says in one sentence what it borrows, what it
 *   copies and what the caller frees. Every _free accepts NULL and a zeroed
 *   struct. A struct that points at memory it does not own says so in a
 *   field that its _free honours (tk_mip_chain.level0_borrowed,
 *   tk_texture.borrowed).
 *
 * LIMITS
 *   Sizes are checked against ctx->max_dimension, ctx->max_pixels and
 *   ctx->max_bytes before anything is allocated, so a file header claiming
 *   100000 x 100000 pixels is refused with TK_ERR_TOO_LARGE instead of exhausting memory.
 *
 * NAMES
 *   tk_ for the API, TK_ for its constants; tk__ names are internal to the
 *   library and are not part of the API, whatever a symbol table shows.
 */
#ifndef TEXKIT_BASE_H
#define TEXKIT_BASE_H

#include <stddef.h>
#include <stdint.h>
#include <string.h>

#ifdef __cplusplus
extern "C" {
#endif

#if defined(__GNUC__)
#define TK_API __attribute__((visibility("default")))
#define TK_PRINTF(f, a) __attribute__((format(printf, f, a)))
#else
#define TK_API
#define TK_PRINTF(f, a)
#endif

#define TK_VERSION_MAJOR 0
#define TK_VERSION_MINOR 1
#define TK_VERSION_PATCH 0

/* "0.1.0": the version of the library actually linked. */
TK_API const char *tk_version(void);

/* The statuses: name, value (never changes), text. */
#define TK_STATUS_LIST(X)                                                      \
  X(TK_OK, 0, "ok")                                                            \
  X(TK_ERR_INVALID_ARG, 1, "invalid argument")                                 \
  X(TK_ERR_NO_MEMORY, 2, "out of memory")                                      \
  X(TK_ERR_TOO_LARGE, 3, "size over the limits")                               \
  X(TK_ERR_UNSUPPORTED, 4, "unsupported format or feature")                    \
  X(TK_ERR_NOT_FOUND, 5, "file not found")                                     \
  X(TK_ERR_IO, 6, "read or write failed")                                      \
  X(TK_ERR_BAD_FILE, 7, "file is corrupt, truncated or not of its type")       \
  X(TK_ERR_COLOR, 8, "colour conversion failed")                               \
  X(TK_ERR_CANCELLED, 9, "cancelled")                                          \
  X(TK_ERR_NO_BRIDGE, 10, "texkit was built without the library this needs")   \
  X(TK_ERR_INTERNAL, 11, "internal error")

typedef enum tk_status {
#define TK_STATUS_ENUM_(name, value, text) name = value,
  TK_STATUS_LIST(TK_STATUS_ENUM_)
#undef TK_STATUS_ENUM_
} tk_status;

/* A short English sentence for a status ("file not found"); never NULL. */
TK_API const char *tk_status_str(tk_status status);
/* The status's identifier ("TK_ERR_NOT_FOUND"); never NULL. */
TK_API const char *tk_status_name(tk_status status);

/* Message levels; a context's log_level of TK_LOG_DEFAULT (0) means
 * TK_LOG_WARNING: errors and warnings. */
typedef enum tk_log_level {
  TK_LOG_DEFAULT = 0,
  TK_LOG_ERROR = 1,
  TK_LOG_WARNING = 2,
  TK_LOG_INFO = 3,
  TK_LOG_DEBUG = 4
} tk_log_level;

/* Returns memory aligned to at least 16 bytes, or NULL. May be called from
 * several worker threads at once. */
typedef void *(*tk_alloc_fn)(void *user, size_t size);
/* Frees memory from tk_alloc_fn; ptr may be NULL. May be called from several
 * worker threads at once. */
typedef void (*tk_free_fn)(void *user, void *ptr);
/* One message, without a trailing newline. May be called from several
 * worker threads at once (a failing worker logs its own message). */
typedef void (*tk_log_fn)(void *user, tk_log_level level, const char *message);
/* Work done so far, 0..1, called only from the thread that made the call.
 * Return non-zero to cancel: the call then stops soon, frees what it made
 * and returns TK_ERR_CANCELLED. */
typedef int (*tk_progress_fn)(void *user, double fraction);
/* A temporary output file: `live` 1 just before a writer creates `path` (in
 * the output's folder), 0 once it is renamed into place or removed. A tool
 * keeps the live ones to remove them when a signal ends it. May be called
 * concurrently from workers. */
typedef void (*tk_tmp_fn)(void *user, const char *path, int live);
/* A complete temporary output `tmp` (in dest's folder) ready to become
 * `dest`: instead of renaming it, a writer hands it over. Return 0 to take
 * it: the caller then renames or removes tmp (still live for tk_tmp_fn),
 * so that several outputs can be put in place together or not at all;
 * non-zero: the write fails and tmp is removed. May be called concurrently
 * from workers. */
typedef int (*tk_commit_fn)(void *user, const char *tmp, const char *dest);

typedef struct tk_ctx {
  uint32_t size;            /* sizeof (tk_ctx_init sets it); 0 is fine */
  tk_alloc_fn alloc;        /* NULL: malloc (64-byte aligned) */
  tk_free_fn free;          /* NULL: free; set both or neither */
  tk_log_fn log;            /* NULL: to stderr; tk_log_discard: nowhere */
  tk_log_level log_level;   /* messages above this level are not formatted;
                               0: TK_LOG_WARNING */
  tk_progress_fn progress;  /* NULL: none */
  void *user;               /* passed to every callback above */
  int threads;              /* worker threads inside a call; 0: all cores */
  int32_t max_dimension;    /* widest image axis, pixels; 0: 65536 */
  uint64_t max_bytes;       /* largest single buffer, bytes; 0: 4 GiB */
  uint64_t max_pixels;      /* largest image, width x height; 0: 2^28 */
  int lenient;              /* non-zero: a truncated or corrupt input is read with a
                               warning instead of refused; 0: refused */
  tk_tmp_fn tmp_file;       /* NULL: none; told of temporary outputs (tk_tmp_fn) */
  tk_commit_fn commit;      /* NULL: a writer renames its output into place
                               itself; else it hands it over (tk_commit_fn) */
} tk_ctx;

/* A log function that drops every message, for a silent context. */
TK_API void tk_log_discard(void *user, tk_log_level level, const char *message);

/* The size limits a context's 0 stands for. */
#define TK_DEFAULT_MAX_DIMENSION 65536
#define TK_DEFAULT_MAX_BYTES (UINT64_C(4) << 30)
#define TK_DEFAULT_MAX_PIXELS (UINT64_C(1) << 28)

/* Zeroes the `size` bytes of an options struct (or tk_ctx) and sets its
 * size field to `size`: every tk_*_opts_init is this with the caller's
 * sizeof. Inline, so that it is compiled with the caller's header and never
 * writes past a struct an older header declared. opts may be NULL. */
static inline void tk_opts_init(void *opts, size_t size) {
  if (!opts || size < sizeof(uint32_t)) return;
  memset(opts, 0, size);
  const uint32_t s = (uint32_t)size;
  memcpy(opts, &s, sizeof s);
}

/* Fills ctx with the defaults described above, the limits written out
 * (size set; log NULL means stderr). Inline, as the _init functions are. */
static inline void tk_ctx_init(tk_ctx *ctx) {
  if (!ctx) return;
  tk_opts_init(ctx, sizeof *ctx);
  ctx->log_level = TK_LOG_WARNING;
  ctx->max_dimension = TK_DEFAULT_MAX_DIMENSION;
  ctx->max_bytes = TK_DEFAULT_MAX_BYTES;
  ctx->max_pixels = TK_DEFAULT_MAX_PIXELS;
}

/* Memory through the context's allocator, refused (NULL, with a log line)
 * above ctx->max_bytes. tk_free accepts NULL. */
TK_API void *tk_alloc(const tk_ctx *ctx, size_t size);
TK_API void *tk_calloc(const tk_ctx *ctx, size_t count, size_t size);
TK_API void tk_free(const tk_ctx *ctx, void *ptr);

/* Formats a message and passes it to ctx->log when level <= ctx->log_level. */
TK_API void tk_log(const tk_ctx *ctx, tk_log_level level, const char *fmt, ...)
    TK_PRINTF(3, 4);

#ifdef __cplusplus
}
#endif
#endif
