/* Internal helpers of texkit_io: files, temporary outputs. Not installed. */
#ifndef TEXKIT_INTERNAL_IO_H
#define TEXKIT_INTERNAL_IO_H

#include "internal.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Reads a whole file into a NUL-terminated buffer (freed with tk_free).
 * Not found, a folder, unreadable, or over max_bytes: a status and a message
 * naming the file. */
TK_INTERNAL tk_status tk__read_file(const tk_ctx *ctx, const char *path, char **data, size_t *size);

/* A temporary output beside `dest` (same folder, so the rename is atomic):
 * creates the empty file and returns its path in *tmp (free with tk_free). */
TK_INTERNAL tk_status tk__tmp_create(const tk_ctx *ctx, const char *dest, char **tmp);
/* Renames tmp over dest and frees tmp; on failure removes tmp. */
TK_INTERNAL tk_status tk__tmp_commit(const tk_ctx *ctx, char *tmp, const char *dest);
/* Removes tmp and frees the string; accepts NULL. */
TK_INTERNAL void tk__tmp_discard(const tk_ctx *ctx, char *tmp);

/* Lower-case extension of path without the dot ("png"), or "". Writes at most
 * n-1 characters. */
TK_INTERNAL void tk__extension(const char *path, char *ext, size_t n);

/* TK_ERR_NOT_FOUND or TK_OK (a message names the file) */
TK_INTERNAL tk_status tk__check_readable(const tk_ctx *ctx, const char *path);

/* The deflate level of a mip write: opts->zip_level clamped to 1..12, 4
 * when not set (mip_io.c). */
struct tk_mip_write_opts;
TK_INTERNAL int tk__zip_level(const struct tk_mip_write_opts *opts);

/* PNG (png.c): whether the first n bytes are PNG's signature; a PNG file
 * read (pixels 0: the header alone, as tk_image_read_info). */
TK_INTERNAL int tk__is_png(const void *head, size_t n);
TK_INTERNAL tk_status tk__png_read(const tk_ctx *ctx, const char *path, tk_image *out, int pixels);
/* A PNG file's bytes decoded (name: for messages). */
TK_INTERNAL tk_status tk__png_decode(const tk_ctx *ctx, const char *name, const void *data, size_t size,
                                     tk_image *out);
/* OpenEXR: whether the first n bytes are EXR's magic number (image_io.c);
 * a file read (exr_read.c) through OpenEXRCore, or *fallback set (and nothing logged)
 * when it is of a kind OpenImageIO should read. */
TK_INTERNAL int tk__is_exr(const void *head, size_t n);
TK_INTERNAL tk_status tk__exr_read(const tk_ctx *ctx, const char *path, tk_image *out, int pixels, int *fallback);
/* Any image file through OpenImageIO (image_oiio.cpp, when built with it). */
TK_INTERNAL tk_status tk__oiio_read(const tk_ctx *ctx, const char *path, tk_image *out, int pixels);

#ifdef __cplusplus
}
#endif
#endif
