/* What the OpenEXRCore files share (exr_core.c, exr_read.c, attr.c): the
 * context's error handler, which logs through texkit with the file's name
 * (nothing while quiet), and a 16-byte vector for the ZIP byte loops.
 * Internal; include after openexr.h. */
#ifndef TEXKIT_EXR_COMMON_H
#define TEXKIT_EXR_COMMON_H

#include "internal.h"

#include <openexr.h>
#include <stdint.h>

typedef struct tk__exr_log {
  const tk_ctx *ctx;
  const char *path;
  int quiet; /* e.g. while deciding whether a file is one texkit reads itself */
} tk__exr_log;

/* For exr_context_initializer_t.error_handler_fn, with a tk__exr_log as the
 * context's user data. */
static inline void tk__exr_on_error(exr_const_context_t c, exr_result_t code, const char *msg) {
  tk__exr_log *l = NULL;
  exr_get_user_data(c, (void **)&l);
  if (l && !l->quiet)
    tk_log(l->ctx, TK_LOG_ERROR, "%s: OpenEXR: %s (%s)", l->path, msg, exr_get_default_error_message(code));
}

/* A write context calls its handler with the context's lock held, and
 * exr_get_user_data takes that lock: the handler above would deadlock (it
 * did, on a full disk at the header). Writers keep their log here instead,
 * for the thread that starts and finishes the file; errors met by the
 * workers that write chunks come back as return codes. */
static _Thread_local tk__exr_log *tk__exr_writing;

static inline void tk__exr_on_write_error(exr_const_context_t c, exr_result_t code, const char *msg) {
  (void)c;
  const tk__exr_log *l = tk__exr_writing;
  if (l && !l->quiet)
    tk_log(l->ctx, TK_LOG_ERROR, "%s: OpenEXR: %s (%s)", l->path, msg, exr_get_default_error_message(code));
}

/* exr_start_write on the file tmp, OpenEXR's messages logged through *log
 * until tk__exr_end_write (log must outlive the context); zip_level > 0
 * sets zlib's level. */
static inline exr_result_t tk__exr_start_write(exr_context_t *ex, const char *tmp, tk__exr_log *log, int zip_level) {
  exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
  init.error_handler_fn = tk__exr_on_write_error;
  tk__exr_writing = log;
  if (zip_level > 0) init.zip_level = zip_level;
  return exr_start_write(ex, tmp, EXR_WRITE_FILE_DIRECTLY, &init);
}

/* exr_finish of a file tk__exr_start_write began; its messages too. */
static inline exr_result_t tk__exr_end_write(exr_context_t *ex) {
  const exr_result_t r = *ex ? exr_finish(ex) : EXR_ERR_SUCCESS;
  tk__exr_writing = NULL;
  return r;
}

typedef uint8_t tk_v16b __attribute__((vector_size(16), aligned(1)));

#endif
