/* texkit/io.h - the edges: image files, colour spaces, mesh files.
 *
 * WRITING
 *   Every writer writes to a temporary file in the destination's folder and
 *   renames it over the destination only when everything succeeded, so an
 *   existing file is never half-overwritten and a failed write leaves
 *   nothing behind. Inputs are opened read-only.
 *
 * MESSAGES
 *   Failures log one line that starts with the file's name:
 *   "big.png: image 100000x100000 x 3 u8 needs 27.9 GiB, over the limit".
 */
#ifndef TEXKIT_IO_H
#define TEXKIT_IO_H

#include "image.h"
#include "mesh.h"
#include "mip.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Which optional bridges this build has (TK_ERR_NO_BRIDGE otherwise). */
TK_API int tk_io_has_images(void);   /* OpenImageIO */
TK_API int tk_io_has_ocio(void);     /* OpenColorIO */
TK_API int tk_io_has_openmesh(void); /* OpenMesh */
TK_API int tk_io_has_openexr(void);  /* OpenEXR's C API (mip-mapped .exr, the EXR reader) */

/* ---- images (PNG and common EXRs: our readers; the rest: OpenImageIO) ---- */

/* Reads the first subimage's top mip level of any format OpenImageIO reads
 * (PNG, JPEG, TIFF, EXR, HDR, TGA, PNM, DDS, ...), keeping bit depth (u8,
 * u16, f16, f32; other types become f32), channel count (files with more
 * than 4 channels keep the first 4, with a warning), alpha (straight for
 * PNG, TGA and unassociated TIFF; premultiplied for EXR) and the
 * colour-space tag the file carries (UNKNOWN when it carries none).
 * The size is checked against the limits before any pixel is allocated.
 * *out is allocated; the caller frees it with tk_image_free(). */
TK_API tk_status tk_image_read(const tk_ctx *ctx, const char *path, tk_image *out);

/* Reads only the header: size, channels, format, colour space and alpha of
 * *info (info->data stays NULL). */
TK_API tk_status tk_image_read_info(const tk_ctx *ctx, const char *path,
                                    tk_image *info);

typedef struct tk_write_opts {
  uint32_t size;     /* sizeof(tk_write_opts), set by _init; 0: the first layout */
  tk_format format;  /* storage in the file; NONE: the image's own, or the
                        nearest the file format holds */
  int quality;       /* JPEG quality 1..100; 0: 95 */
  const char *compression; /* OpenImageIO compression name; NULL: default
                              (zip for EXR and TIFF) */
  const char *options;     /* recorded in "Software" (after "... texkit VERSION
                              : ") where the format keeps it (EXR, TIFF and the
                              other formats OpenImageIO writes with metadata;
                              not PNG yet), for up-to-date checks; NULL: none */
  int envmap;        /* EXR (zip or none): OpenEXR's envmap attribute, 1 latlong,
                        2 cube (ImfEnvmap's layouts, env.h); 0: none */
} tk_write_opts;

static inline void tk_write_opts_init(tk_write_opts *opts) { tk_opts_init(opts, sizeof *opts); }

/* Writes the image in the format of the path's extension (PNG, TIFF, EXR,
 * HDR, and the others OpenImageIO writes), through a temporary file renamed
 * on success. Straight-alpha images written to a format that stores
 * premultiplied alpha (EXR) are premultiplied on the way. The colour-space
 * tag is written as metadata. opts may be NULL. Borrows image. */
TK_API tk_status tk_image_write(const tk_ctx *ctx, const char *path,
                                const tk_image *image, const tk_write_opts *opts);

/* A string attribute of the file's header ("wrapmodes", "oiio:SHA-1", ...),
 * copied into buf (NUL-terminated, cut to size). TK_ERR_NOT_FOUND when the
 * file has no such attribute. */
TK_API tk_status tk_image_read_attribute(const tk_ctx *ctx, const char *path, const char *name,
                                         char *buf, size_t size);

/* ---- mip-mapped files --------------------------------------------------- */

/* What a mip file says it is ("textureformat", as OpenImageIO names it). */
typedef enum tk_texture_format {
  TK_TEXTURE_PLAIN = 0,  /* "Plain Texture" */
  TK_TEXTURE_LATLONG = 1 /* "LatLong Environment": a lat-long panorama (+Y up, as OpenEXR's envmap) */
} tk_texture_format;

/* The options rule (base.h): tk_mip_write_opts_init sets size, and a
 * zero-initialised struct means the defaults; tk_mip_write checks every
 * field and names the one it refuses. */
/* A header attribute a mip file records beside its own (maketx's --attrib
 * and --sattrib, and the input's metadata): the name as OpenImageIO names
 * it ("Copyright", "XResolution", "Exif:FNumber", "ExposureTime") and the
 * value as text, stored as `type` says. EXR keeps every one (the standard
 * EXR names for ImageDescription, Copyright, DateTime, ExposureTime and
 * FNumber: comments, owner, capDate, expTime, aperture); TIFF the names it
 * has tags for (ImageDescription, DateTime, Artist, Copyright, Make, Model,
 * DocumentName, HostComputer, XResolution, YResolution, ResolutionUnit
 * ("none", "in", "cm") and, in its EXIF directory, ExposureTime, FNumber,
 * Exif:PhotographicSensitivity, Exif:DateTimeOriginal,
 * Exif:DateTimeDigitized, Exif:FocalLength); a name it cannot hold is a
 * warning unless `optional`. DDS keeps none. */
typedef enum tk_attr_type { TK_ATTR_STRING = 0, TK_ATTR_INT = 1, TK_ATTR_FLOAT = 2 } tk_attr_type;
typedef struct tk_attr {
  const char *name, *value;
  tk_attr_type type;
  int optional; /* 1: dropped without a word where the file has no place for it */
} tk_attr;

typedef struct tk_mip_write_opts {
  uint32_t size;           /* sizeof(tk_mip_write_opts), set by _init; 0: the first layout */
  tk_wrap wrap_s, wrap_t;  /* recorded as the file's wrap modes; default CLAMP */
  tk_format format;        /* storage; NONE: the chain's (EXR: half for 8/16-bit) */
  const char *compression; /* NULL: zip (EXR, TIFF); "zip" or "none"; TIFF also takes
                              OpenImageIO's other names ("lzw") */
  int zip_level;           /* deflate effort, 1 (fastest) to 12 (smallest); 0: 4,
                              whose files are as small as maketx's (zlib's level
                              6) and made 1.3x as fast as at level 6 */
  int tile_size;           /* 0: 64; TIFF: a multiple of 16 */
  const char *options;     /* recorded in "Software" as "maketx-compatible texkit VERSION : options"
                              (as maketx records its command line), for
                              up-to-date checks */
  /* added after the first layout (zero for callers that predate them) */
  tk_texture_format texture_format; /* recorded as "textureformat"; default PLAIN */
  int no_average;          /* 1: no "oiio:AverageColor" (maketx --no-compute-average) */
  const tk_attr *attrs;    /* num_attrs more header attributes (borrowed; see tk_attr) */
  int num_attrs;
  const char *const *channel_names; /* EXR: a name a channel, distinct (maketx --chnames);
                              NULL: R G B A, Y A, R G. TIFF has no channel names */
  int dds_dx10;            /* 1: .dds with the DX10 header, R8G8B8A8_UNORM_SRGB for sRGB
                              (else _UNORM): it records sRGB, but of the Debian
                              readers only Pillow 9.4 (and tk_mip_read) read it */
} tk_mip_write_opts;

static inline void tk_mip_write_opts_init(tk_mip_write_opts *opts) { tk_opts_init(opts, sizeof *opts); }

/* Writes every level of the chain as one mip-mapped file, chosen by the
 * extension: .tx, .tif, .tiff (our tiled TIFF writer, deflate through
 * libdeflate; half as 16-bit floats; other compressions through
 * OpenImageIO) and .exr (through OpenEXR's C API; half for 8/16-bit and half
 * chains, float for float, premultiplied; an 8/16-bit opts.format is
 * written as half, with a warning) are tiled and mip-mapped as
 * OpenImageIO's texture system reads them, with "textureformat",
 * "wrapmodes", the SHA-1 of level 0's pixels, the colour-space tag (EXR:
 * also "chromaticities") and "oiio:AverageColor": the mean of level 0 as
 * the file stores it (8-bit sRGB: codes / 255, not linear light; straight
 * colour times alpha), which is what a renderer's lookups return; .dds is
 * uncompressed 8-bit A8R8G8B8 with a mip count, the layout every reader
 * reads (grey as R = G = B; other formats are converted; no sRGB flag:
 * opts.dds_dx10 writes the DX10 header that has one, which few read). Through a temporary
 * file renamed on success. Borrows chain. */
TK_API tk_status tk_mip_write(const tk_ctx *ctx, const char *path, const tk_mip_chain *chain,
                              const tk_mip_write_opts *opts);

/* Chains of the same level sizes written as the channels of one tiled,
 * mip-mapped .exr, for maps of more than four channels (tk_bump_bumpslopes,
 * as maketx --bumpslopes writes them): the channels of chains[0], then of
 * chains[1] and so on, named names[0], names[1], ... in that order (EXR
 * stores them sorted by name). Every level half or float, all of one
 * format, stored as it is. opts as tk_mip_write takes them (wraps, zip or
 * none, tile_size, options in Software), but ZIP is OpenEXRCore's zlib at
 * opts.zip_level (at most 9) or, by default, 1: float derivatives hardly
 * compress (the bumpslopes of a 2048^2 height: 132.5 MB at 1, 132.6 MB at
 * 4, for 5.0 s of CPU at 4 and 3.9 s at 1). No average colour or SHA-1 is
 * recorded. Borrows chains and names. Through a temporary file. */
TK_API tk_status tk_mip_write_channels(const tk_ctx *ctx, const char *path, int nchains, const tk_mip_chain *chains,
                                       const char *const *names, const tk_mip_write_opts *opts);

/* Reads every MIP level of a file (a .tx, a mip-mapped EXR, a DDS with
 * mips; a plain image gives one level). *out is allocated; free it with
 * tk_mip_chain_free. */
TK_API tk_status tk_mip_read(const tk_ctx *ctx, const char *path, tk_mip_chain *out);

/* ---- textures straight from files ---------------------------------------- */

/* A texture (texture.h) from a file: every level of a mip-mapped .tx, .tif,
 * .tiff, .exr or .dds as stored; any other image, or such a file with a
 * single level, gets its chain made by tk_mip_build with the defaults (box,
 * linear light for colour, alpha-weighted: for data maps build the chain
 * with opts.data and use tk_texture_from_chain). opts as for
 * tk_texture_from_chain, but borrow is ignored: the texture owns its levels.
 * Free *out with tk_texture_free. */
TK_API tk_status tk_texture_read(const tk_ctx *ctx, const char *path, const tk_texture_opts *opts,
                                 tk_texture *out);

/* ---- colour (OpenColorIO) ---------------------------------------------- */

/* Converts the colour channels of a float32 image in place from colour space
 * `from` to `to` (alpha untouched). Names are looked up in the OpenColorIO
 * config named by $OCIO when it is set; otherwise in texkit's built-in spaces
 * (sRGB texture, linear Rec.709/sRGB, ACEScg, raw), which need no config
 * file and accept the aliases of tk_colorspace_parse(). TK_ERR_COLOR names an
 * unknown space. */
TK_API tk_status tk_color_convert(const tk_ctx *ctx, tk_image *image,
                                  const char *from, const char *to);

/* Where tk_color_convert() looks names up: the $OCIO path, or "built-in". */
TK_API const char *tk_color_config_name(void);

/* ---- meshes ------------------------------------------------------------ */

/* Options of tk_mesh_read; zero (or NULL) means the defaults. */
typedef struct tk_mesh_read_opts {
  uint32_t size;       /* sizeof(tk_mesh_read_opts), set by tk_mesh_read_opts_init */
  int keep_polygons;   /* 1: faces as the file has them; 0 (default): triangles */
  int skip_materials;  /* 1: do not read the OBJ's MTL files; 0 (default): read them */
} tk_mesh_read_opts;

static inline void tk_mesh_read_opts_init(tk_mesh_read_opts *opts) { tk_opts_init(opts, sizeof *opts); }

/* Reads OBJ (texkit's own reader: polygons, per-corner u-v and normals,
 * materials from MTL, negative indices, UTF-8/UTF-16 text) or OFF, PLY and
 * STL (through OpenMesh; OFF and PLY checked whole by texkit first: header,
 * counts, face indices), chosen by the extension. Faces naming a vertex
 * twice are kept, with a warning naming the file and their count (the
 * adjacency leaves them out). opts may be NULL (copied; zero = defaults).
 * *out is allocated; the caller frees it with tk_mesh_free(). */
TK_API tk_status tk_mesh_read(const tk_ctx *ctx, const char *path,
                              const tk_mesh_read_opts *opts, tk_mesh *out);

/* Writes size bytes to path through a temporary file renamed on success,
 * as every texkit writer does (a side file: JSON, a report): a failure
 * leaves what was at path untouched and is said naming it. */
TK_API tk_status tk_file_write(const tk_ctx *ctx, const char *path, const void *data, size_t size);

/* Writes OBJ with `vt` and `vn` per corner (equal values shared) and
 * `usemtl` for material changes. A mesh with materials also gets NAME.mtl
 * beside NAME.obj (named by `mtllib`), its texture paths made relative to
 * that folder, so the copy still finds its textures. Both go through
 * temporary files renamed only when both are complete. Borrows mesh. */
TK_API tk_status tk_mesh_write_obj(const tk_ctx *ctx, const char *path,
                                   const tk_mesh *mesh);

/* The MTL tk_mesh_write_obj writes beside obj_path: its extension (after
 * the last '.' of the file's name, not of a folder's) replaced by ".mtl"
 * ("a.v2/mesh" -> "a.v2/mesh.mtl"), into out of n bytes; TK_ERR_INVALID_ARG
 * when it does not fit. */
TK_API tk_status tk_mesh_mtl_path(const char *obj_path, char *out, size_t n);

#ifdef __cplusplus
}
#endif
#endif
