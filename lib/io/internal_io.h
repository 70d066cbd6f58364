/* Internal helpers of texkit_io: files, temporary outputs. Not installed. */
#ifndef TEXKIT_INTERNAL_IO_H
#define TEXKIT_INTERNAL_IO_H

#include "internal.h"
#include "texkit/texture.h"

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
/* Writes size bytes into the temporary file tmp, replacing what it holds;
 * a failed write or close (a full disk, a file-size limit) is said naming
 * dest. */
TK_INTERNAL tk_status tk__write_whole(const tk_ctx *ctx, const char *dest, const char *tmp, const void *data,
                                      size_t size);

/* Lower-case extension of path without the dot ("png"), or "". Writes at most
 * n-1 characters. */
TK_INTERNAL void tk__extension(const char *path, char *ext, size_t n);

/* TK_ERR_NOT_FOUND, TK_ERR_IO (a folder, not a regular file, unreadable) or
 * TK_OK (a message names the file) */
TK_INTERNAL tk_status tk__check_readable(const tk_ctx *ctx, const char *path);
/* A truncated or corrupt input (the message starts with its name): an
 * error (TK_ERR_BAD_FILE), or with ctx->lenient a warning and TK_OK. */
TK_INTERNAL tk_status tk__corrupt(const tk_ctx *ctx, const char *fmt, ...) TK_PRINTF(2, 3);
/* A DDS file's claimed sizes against its size (dds_read.c): TK_OK for
 * other files, and for DDS layouts it does not know. */
TK_INTERNAL tk_status tk__dds_check(const tk_ctx *ctx, const char *path);
/* The same from the file's first `got` bytes (148 are enough) and its size. */
TK_INTERNAL tk_status tk__dds_check_header(const tk_ctx *ctx, const char *path, const uint8_t *head, size_t got,
                                           uint64_t file_size);

struct tk_write_opts;
struct tk_mip_write_opts;
struct tk_mip_chain;

/* Compressions (io.c): "none"; and the ones our TIFF and EXR writers
 * do themselves (NULL = zip, "zip", "none"). The deflate level of a mip
 * write: opts->zip_level clamped to 1..12, 4 when not set. */
TK_INTERNAL int tk__compression_none(const char *compression);
TK_INTERNAL int tk__compression_ours(const char *compression);
TK_INTERNAL int tk__zip_level(const struct tk_mip_write_opts *opts);

/* SHA-1 (sha1.c): of n bytes, and of an image's rows as stored (the
 * "oiio:SHA-1" of mip files), as 40 upper-case hex digits. */
TK_INTERNAL void tk__sha1_hex(const void *data, size_t n, char out[41]);
TK_INTERNAL tk_status tk__pixels_sha1(const tk_ctx *ctx, const tk_image *img, char out[41]);
/* The SHA instructions on (when the processor has them) or off; returns the
 * previous state. For the tests, which compare both. */
TK_INTERNAL int tk__sha1_accel(int on);
/* OpenImageIO's computePixelHashSHA1 of the image (image_oiio.cpp; tests). */
TK_INTERNAL tk_status tk__oiio_pixels_sha1(const tk_ctx *ctx, const tk_image *img, char out[41]);

/* The mip-file writers (codec/), which tk_mip_write picks by extension:
 * DDS (dds.c), OpenEXR (exr_core.c), tiled TIFF with deflate or nothing
 * (tiff_write.c). */
TK_INTERNAL tk_status tk__dds_write(const tk_ctx *ctx, const char *path, const struct tk_mip_chain *chain, int dx10);
/* A DDS of dds.c's DX10 layout (R8G8B8A8_UNORM[_SRGB], one 2D texture):
 * 1, with *st the status of reading its levels into *out (dds_read.c); 0
 * for any other file, which OpenImageIO reads. */
TK_INTERNAL int tk__dds_read_dx10(const tk_ctx *ctx, const char *path, struct tk_mip_chain *out, tk_status *st);
TK_INTERNAL tk_status tk__exr_write(const tk_ctx *ctx, const char *path, const struct tk_mip_chain *chain,
                                    const struct tk_mip_write_opts *opts);
TK_INTERNAL tk_status tk__tiff_write(const tk_ctx *ctx, const char *path, const struct tk_mip_chain *chain,
                                     const struct tk_mip_write_opts *opts);
/* Nonzero: tk__tiff_write writes BigTIFF whatever the size (the tests of
 * that layout set it; files past 4 GB are BigTIFF anyway). */
TK_INTERNAL extern int tk__tiff_force_big;

/* Chains as the named channels of one tiled, mip-mapped EXR
 * (exr_planes.c), checked by tk_mip_write_channels. */
TK_INTERNAL tk_status tk__exr_write_channels(const tk_ctx *ctx, const char *path, int nchains,
                                             const struct tk_mip_chain *chains, const char *const *names,
                                             const struct tk_mip_write_opts *opts);

/* An image as a plain (scanline) EXR through OpenEXRCore, ZIP or no
 * compression (exr_core.c): premultiplied half, or float for float. */
TK_INTERNAL tk_status tk__exr_write_image(const tk_ctx *ctx, const char *path, const tk_image *image,
                                          const struct tk_write_opts *opts);

/* The texture metadata of a mip file (meta.c), made by this one piece for
 * every writer (TIFF, EXR, OpenImageIO) under the names OpenImageIO and
 * maketx use. */
typedef struct tk__tex_meta {
  const char *textureformat; /* "textureformat": "Plain Texture", "LatLong Environment" */
  char wrapmodes[32];     /* "wrapmodes": "periodic,clamp" */
  char average[160];      /* "oiio:AverageColor": level 0's mean as stored, a value a channel;
                             "" with opts.no_average */
  char sha1[41];          /* "oiio:SHA-1" of level 0 as stored; "" when not asked */
  char description[1400]; /* TIFF's ImageDescription: the caller's (opts.attrs), then "oiio:SHA-1=...
                             oiio:AverageColor=... oiio:ColorSpace=..." */
  char software[640];     /* "Software": "maketx-compatible texkit VERSION : opts.options" */
  const char *colorspace; /* "oiio:ColorSpace" (sRGB, Linear, ACEScg, Raw); NULL when not known */
} tk__tex_meta;
/* The metadata of a chain whose level 0, as the file stores it, is level0
 * (borrowed); pixels: also the average and SHA-1 of its pixels (0: only
 * wrap modes, Software and colour space, for plain images). No ctx: it may
 * run on a thread of its own. */
TK_INTERNAL void tk__tex_meta_make(const tk_image *level0, const struct tk_mip_write_opts *opts, int pixels,
                                   tk__tex_meta *m);
/* OpenImageIO's names: of a wrap mode ("periodic"), of a colour space
 * ("Linear"; NULL for UNKNOWN). */
TK_INTERNAL const char *tk__wrap_oiio_name(tk_wrap w);
TK_INTERNAL const char *tk__colorspace_oiio_name(tk_colorspace cs);

/* A TIFF's or EXR's "Software" string without OpenImageIO (attr.c): 1 when
 * found. */
TK_INTERNAL int tk__read_software(const char *path, char *buf, size_t size);

/* PNG (png.c): whether the first n bytes are PNG's signature; a PNG file
 * read (pixels 0: the header alone, as tk_image_read_info). */
TK_INTERNAL int tk__is_png(const void *head, size_t n);
TK_INTERNAL tk_status tk__png_read(const tk_ctx *ctx, const char *path, tk_image *out, int pixels);
/* An image written as PNG: 8-bit stays 8-bit, other formats as 16-bit,
 * alpha straight; the colour space as an sRGB / gAMA chunk and the text
 * OpenImageIO reads. Through a temporary file renamed on success. */
TK_INTERNAL tk_status tk__png_write(const tk_ctx *ctx, const char *path, const tk_image *image);
/* A PNG file's bytes decoded (name: for messages). */
TK_INTERNAL tk_status tk__png_decode(const tk_ctx *ctx, const char *name, const void *data, size_t size,
                                     tk_image *out);
/* OpenEXR: whether the first n bytes are EXR's magic number (io.c);
 * a file read (exr_read.c) through OpenEXRCore, or *fallback set (and nothing logged)
 * when it is of a kind OpenImageIO should read. */
TK_INTERNAL int tk__is_exr(const void *head, size_t n);
TK_INTERNAL tk_status tk__exr_read(const tk_ctx *ctx, const char *path, tk_image *out, int pixels, int *fallback);
/* The OpenImageIO bridge (image_oiio.cpp): its functions in one table,
 * which oiio_load.c gets from the bridge's module or from the bridge linked
 * in. The version changes whenever the table does. */
#define TK_OIIO_API_VERSION 1
typedef struct tk__oiio_api {
  int version;
  tk_status (*read)(const tk_ctx *ctx, const char *path, tk_image *out, int pixels);
  tk_status (*write)(const tk_ctx *ctx, const char *path, const tk_image *image, const struct tk_write_opts *opts);
  tk_status (*mip_write)(const tk_ctx *ctx, const char *path, const struct tk_mip_chain *chain,
                         const struct tk_mip_write_opts *opts);
  tk_status (*mip_read)(const tk_ctx *ctx, const char *path, struct tk_mip_chain *out);
  tk_status (*read_attribute)(const tk_ctx *ctx, const char *path, const char *name, char *buf, size_t size);
  tk_status (*pixels_sha1)(const tk_ctx *ctx, const tk_image *img, char out[41]);
} tk__oiio_api;
/* The module's one exported symbol (oiio_load.c finds it with dlsym);
 * hidden like every internal when the bridge is linked in. */
#if defined(TK_OIIO_MODULE) && TK_OIIO_MODULE
#define TK_OIIO_ENTRY TK_API
#else
#define TK_OIIO_ENTRY TK_INTERNAL
#endif
TK_OIIO_ENTRY const tk__oiio_api *tk__oiio_api_get(void);

/* Any image file through OpenImageIO (TK_ERR_NO_BRIDGE when it is not
 * there), and the other entry points of the bridge (oiio_load.c). */
TK_INTERNAL tk_status tk__oiio_read(const tk_ctx *ctx, const char *path, tk_image *out, int pixels);
TK_INTERNAL tk_status tk__oiio_write(const tk_ctx *ctx, const char *path, const tk_image *image,
                                     const struct tk_write_opts *opts);
TK_INTERNAL tk_status tk__mip_write_oiio(const tk_ctx *ctx, const char *path, const struct tk_mip_chain *chain,
                                         const struct tk_mip_write_opts *opts);

#ifdef __cplusplus
}
#endif
#endif
