/* The one dispatch file of texkit_io: each public entry point picks its
 * codec (images by their first bytes, mip files and meshes by extension),
 * and the stand-ins answer when a bridge is not built. */
#include "internal_io.h"
#include "mesh_internal.h"
#include "mtl.h"
#include "openmesh_bridge.h"
#include "texkit/io.h"

#include <fcntl.h>
#include <math.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

/* ---- images ------------------------------------------------------------ */

int tk__is_exr(const void *head, size_t n) {
  static const uint8_t magic[4] = {0x76, 0x2f, 0x31, 0x01};
  return n >= 4 && !memcmp(head, magic, 4);
}

#if TK_HAVE_OPENEXR
int tk_io_has_openexr(void) { return 1; }
#else
int tk_io_has_openexr(void) { return 0; }
tk_status tk__exr_read(const tk_ctx *ctx, const char *path, tk_image *out, int pixels, int *fallback) {
  (void)ctx, (void)path, (void)pixels;
  memset(out, 0, sizeof *out);
  *fallback = 1; /* OpenImageIO's, when it is there */
  return TK_ERR_UNSUPPORTED;
}
#endif

/* The kind of file by its first bytes: 'p' PNG, 'e' OpenEXR, 0 other (or
 * unreadable: the reader that follows says why). */
static int file_kind(const char *path) {
  uint8_t head[8];
  int fd = open(path, O_RDONLY);
  if (fd < 0) return 0;
  ssize_t n = read(fd, head, sizeof head);
  close(fd);
  if (n < 0) return 0;
  return tk__is_png(head, (size_t)n) ? 'p' : tk__is_exr(head, (size_t)n) ? 'e' : 0;
}

/* PNG files by our own reader (png.c), in every build; OpenEXR files
 * through OpenEXRCore (exr_read.c) when they are of the common kinds; the
 * others through OpenImageIO. */
static tk_status read_any(const tk_ctx *ctx, const char *path, tk_image *out, int pixels) {
  if (!path || !out) return TK_ERR_INVALID_ARG;
  memset(out, 0, sizeof *out);
  /* before its first bytes are read: a FIFO or a device would block */
  tk_status st = tk__check_readable(ctx, path);
  if (st) return st;
  const int kind = file_kind(path);
  if (kind == 'p') return tk__png_read(ctx, path, out, pixels);
  if (kind == 'e') {
    int fallback;
    tk_status s = tk__exr_read(ctx, path, out, pixels, &fallback);
    if (!fallback) return s;
  }
  return tk__oiio_read(ctx, path, out, pixels);
}

tk_status tk_image_read(const tk_ctx *ctx, const char *path, tk_image *out) {
  return read_any(ctx, path, out, 1);
}

tk_status tk_image_read_info(const tk_ctx *ctx, const char *path, tk_image *info) {
  return read_any(ctx, path, info, 0);
}

/* ---- mip-mapped files ---------------------------------------------------- */

/* The first published layout of tk_mip_write_opts (with its size field),
 * which a zero-initialised struct (size 0) is read as. */
#define MIP_WRITE_OPTS_FIRST (offsetof(tk_mip_write_opts, options) + sizeof(const char *))

int tk__compression_none(const char *c) { return c && !strcmp(c, "none"); }

int tk__compression_ours(const char *c) { return !c || !strcmp(c, "zip") || tk__compression_none(c); }

int tk__zip_level(const tk_mip_write_opts *opts) {
  return opts && opts->zip_level > 0 ? opts->zip_level : 4; /* checked by tk_mip_write */
}

/* Every option of a mip write checked, the refused one named. */
static tk_status check_mip_write_opts(const tk_ctx *ctx, const char *path, const char *ext, int nc,
                                      const tk_mip_write_opts *o) {
  const tk_wrap wraps[2] = {o->wrap_s, o->wrap_t};
  for (int i = 0; i < 2; i++)
    if ((unsigned)wraps[i] > TK_WRAP_MIRROR)
      return tk__fail(ctx, TK_ERR_INVALID_ARG, "%s: opts.wrap_%c %d is not a wrap mode (clamp, repeat, mirror)",
                      path, i ? 't' : 's', (int)wraps[i]);
  if ((unsigned)o->format > TK_FORMAT_F32)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "%s: opts.format %d is not a storage format (u8, u16, f16, f32)",
                    path, (int)o->format);
  if ((unsigned)o->texture_format > TK_TEXTURE_LATLONG)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "%s: opts.texture_format %d is not a texture format (plain, latlong)",
                    path, (int)o->texture_format);
  if (o->zip_level < 0 || o->zip_level > 12)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "%s: opts.zip_level %d is not 1 to 12 (0: the default, 4)", path,
                    o->zip_level);
  if (o->tile_size < 0 || o->tile_size > 4096)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "%s: opts.tile_size %d is not 1 to 4096 (0: the default, 64)",
                    path, o->tile_size);
  if (o->compression && !tk__compression_ours(o->compression) && strcmp(ext, "tx") && strcmp(ext, "tif") &&
      strcmp(ext, "tiff"))
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "%s: opts.compression '%s': .%s files are written with zip or none",
                    path, o->compression, ext);
  if (o->dds_dx10 != 0 && o->dds_dx10 != 1)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "%s: opts.dds_dx10 %d is not 0 or 1", path, o->dds_dx10);
  if (o->num_attrs < 0 || (o->num_attrs > 0 && !o->attrs))
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "%s: opts.num_attrs %d without opts.attrs", path, o->num_attrs);
  for (int i = 0; i < o->num_attrs; i++) {
    const tk_attr *a = &o->attrs[i];
    if (!a->name || !*a->name || !a->value)
      return tk__fail(ctx, TK_ERR_INVALID_ARG, "%s: opts.attrs[%d] has no name or no value", path, i);
    if ((unsigned)a->type > TK_ATTR_FLOAT)
      return tk__fail(ctx, TK_ERR_INVALID_ARG, "%s: opts.attrs[%d].type %d is not a type (string, int, float)", path,
                      i, (int)a->type);
  }
  if (o->channel_names) /* checked for the chain's channels in tk_mip_write */
    for (int i = 0; i < nc; i++) {
      const char *n = o->channel_names[i];
      int twice = 0;
      for (int k = 0; n && k < i; k++) twice |= o->channel_names[k] && !strcmp(n, o->channel_names[k]);
      if (!n || !*n || twice)
        return tk__fail(ctx, TK_ERR_INVALID_ARG, "%s: opts.channel_names[%d] is %s", path, i,
                        !n || !*n ? "empty" : "given twice");
    }
  if (!strcmp(ext, "dds") && (o->compression || o->zip_level))
    tk_log(ctx, TK_LOG_WARNING, "%s: DDS files are written uncompressed; opts.compression ignored", path);
  return TK_OK;
}

tk_status tk_mip_write(const tk_ctx *ctx, const char *path, const tk_mip_chain *chain,
                       const tk_mip_write_opts *opts) {
  if (!path || !chain || chain->num_levels < 1 || chain->num_levels > TK_MAX_LEVELS)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "%s: empty mip chain", path ? path : "mip");
  for (int32_t k = 0; k < chain->num_levels; k++)
    if (tk_image_validate(&chain->levels[k]))
      return tk__fail(ctx, TK_ERR_INVALID_ARG, "%s: level %d is not a valid image", path, k);
  tk_mip_write_opts o; /* the caller's options, in this library's layout */
  tk__opts_take(&o, sizeof o, opts, MIP_WRITE_OPTS_FIRST);
  char ext[8];
  tk__extension(path, ext, sizeof ext);
  tk_status st = check_mip_write_opts(ctx, path, ext, chain->levels[0].channels, &o);
  if (st) return st;
  if (!strcmp(ext, "dds")) return tk__dds_write(ctx, path, chain, o.dds_dx10);
#if TK_HAVE_OPENEXR
  if (!strcmp(ext, "exr")) return tk__exr_write(ctx, path, chain, &o);
#endif
  /* TIFF with deflate or nothing: our own writer (parallel compression);
   * other compressions through OpenImageIO */
  if ((!strcmp(ext, "tx") || !strcmp(ext, "tif") || !strcmp(ext, "tiff")) && tk__compression_ours(o.compression))
    return tk__tiff_write(ctx, path, chain, &o);
  return tk__mip_write_oiio(ctx, path, chain, &o); /* OpenImageIO, when it is there */
}

tk_status tk_mip_write_channels(const tk_ctx *ctx, const char *path, int nchains, const tk_mip_chain *chains,
                                const char *const *names, const tk_mip_write_opts *opts) {
  if (!path || nchains < 1 || !chains || !names)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "%s: no chains or no channel names", path ? path : "mip");
  tk_mip_write_opts o;
  tk__opts_take(&o, sizeof o, opts, MIP_WRITE_OPTS_FIRST);
  char ext[8];
  tk__extension(path, ext, sizeof ext);
  tk_status st = check_mip_write_opts(ctx, path, ext, 0, &o); /* names: the argument */
  if (st) return st;
  if (strcmp(ext, "exr")) return tk__fail(ctx, TK_ERR_UNSUPPORTED, "%s: named channels are written as .exr only", path);
  const tk_image *first = &chains[0].levels[0];
  int n = 0;
  for (int i = 0; i < nchains; i++) {
    if (chains[i].num_levels < 1 || chains[i].num_levels != chains[0].num_levels)
      return tk__fail(ctx, TK_ERR_INVALID_ARG, "%s: chain %d has %d levels, chain 0 %d", path, i,
                      (int)chains[i].num_levels, (int)chains[0].num_levels);
    for (int32_t k = 0; k < chains[i].num_levels; k++) {
      const tk_image *l = &chains[i].levels[k], *l0 = &chains[0].levels[k];
      if (tk_image_validate(l) || l->width != l0->width || l->height != l0->height || l->format != first->format ||
          l->channels != chains[i].levels[0].channels || (l->format != TK_FORMAT_F32 && l->format != TK_FORMAT_F16))
        return tk__fail(ctx, TK_ERR_INVALID_ARG,
                        "%s: level %d of chain %d is not a half or float image of chain 0's size and format", path,
                        (int)k, i);
    }
    n += chains[i].levels[0].channels;
  }
  for (int i = 0; i < n; i++) {
    if (!names[i] || !*names[i]) return tk__fail(ctx, TK_ERR_INVALID_ARG, "%s: channel %d has no name", path, i);
    for (int j = 0; j < i; j++)
      if (!strcmp(names[i], names[j]))
        return tk__fail(ctx, TK_ERR_INVALID_ARG, "%s: channel name '%s' given twice", path, names[i]);
  }
#if TK_HAVE_OPENEXR
  return tk__exr_write_channels(ctx, path, nchains, chains, names, &o);
#else
  return tk__fail(ctx, TK_ERR_NO_BRIDGE, "%s: built without OpenEXR, which named channels need", path);
#endif
}

/* ---- textures straight from files ----------------------------------------- */

static int is_mip_file(const char *path) {
  char ext[8];
  tk__extension(path, ext, sizeof ext);
  return !strcmp(ext, "tx") || !strcmp(ext, "tif") || !strcmp(ext, "tiff") || !strcmp(ext, "exr") ||
         !strcmp(ext, "dds");
}

tk_status tk_texture_read(const tk_ctx *ctx, const char *path, const tk_texture_opts *opts, tk_texture *out) {
  if (!out) return TK_ERR_INVALID_ARG;
  memset(out, 0, sizeof *out);
  if (!path) return tk__fail(ctx, TK_ERR_INVALID_ARG, "texture: no file name");
  tk_mip_chain chain;
  memset(&chain, 0, sizeof chain);
  tk_status s = TK_OK;
  const int mip_file = is_mip_file(path);
  if (mip_file && (s = tk_mip_read(ctx, path, &chain))) return s;
  if (!mip_file || chain.num_levels == 1) { /* a plain image: its chain made here */
    tk_image img;
    if (mip_file) {
      img = chain.levels[0];
      memset(&chain, 0, sizeof chain);
    } else if ((s = tk_image_read(ctx, path, &img))) {
      return s;
    }
    s = tk_mip_build(ctx, &img, NULL, &chain);
    tk_image_free(ctx, &img);
    if (s) return s;
  }
  tk_texture_opts o;
  tk__opts_take(&o, sizeof o, opts, sizeof o);
  o.borrow = 1; /* the chain's levels become the texture's: no copy */
  if ((s = tk_texture_from_chain(ctx, &chain, &o, out))) {
    tk_mip_chain_free(ctx, &chain);
    return s;
  }
  out->borrowed = 0; /* owned now; the chain struct is dropped without freeing them */
  return TK_OK;
}

/* ---- meshes ---------------------------------------------------------------- */

tk_status tk_mesh_read(const tk_ctx *ctx, const char *path, const tk_mesh_read_opts *opts,
                       tk_mesh *out) {
  if (!path || !out) return TK_ERR_INVALID_ARG;
  memset(out, 0, sizeof *out);
  tk_mesh_read_opts o;
  tk__opts_take(&o, sizeof o, opts, sizeof o);
  char ext[8];
  tk__extension(path, ext, sizeof ext);
  tk_status st;
  if (!strcmp(ext, "obj")) {
    char *text;
    size_t size;
    if ((st = tk__read_file(ctx, path, &text, &size))) return st;
    if (size == 0) {
      tk_free(ctx, text);
      return tk__fail(ctx, TK_ERR_BAD_FILE, "%s: empty file", path);
    }
    st = tk__obj_parse(ctx, path, text, size, !o.skip_materials, out);
    tk_free(ctx, text);
  } else if (!strcmp(ext, "off") || !strcmp(ext, "ply") || !strcmp(ext, "stl")) {
    if ((st = tk__check_readable(ctx, path))) return st;
#if TK_HAVE_OPENMESH
    st = tk__openmesh_read(ctx, path, out);
#else
    return tk__fail(ctx, TK_ERR_NO_BRIDGE, "%s: texkit was built without OpenMesh", path);
#endif
  } else {
    return tk__fail(ctx, TK_ERR_UNSUPPORTED, "%s: unknown mesh format '.%s' (obj, off, ply, stl)",
                    path, ext);
  }
  if (!st && out->num_faces == 0)
    tk_log(ctx, TK_LOG_WARNING, "%s: no faces", path);
  if (!st && !o.keep_polygons) st = tk_mesh_triangulate(ctx, out, out);
  int32_t degenerate = 0;
  if (!st) st = tk__mesh_degenerate_faces(ctx, out, NULL, &degenerate);
  if (!st && degenerate)
    tk_log(ctx, TK_LOG_WARNING,
           "%s: %d of %d faces name a vertex twice (degenerate): kept, but left out of the adjacency",
           path, degenerate, out->num_faces);
  int32_t nonfinite = 0, first = -1;
  for (int32_t v = 0; !st && v < out->num_vertices; v++) {
    const float *p = &out->positions[3 * (size_t)v];
    if (!isfinite(p[0]) || !isfinite(p[1]) || !isfinite(p[2])) nonfinite++, first = first < 0 ? v : first;
  }
  if (nonfinite)
    tk_log(ctx, TK_LOG_WARNING,
           "%s: %d vertices are not finite points (the first: vertex %d); adjacency and normals refuse them",
           path, nonfinite, first + 1);
  if (st) tk_mesh_free(ctx, out);
  return st;
}

#if !TK_HAVE_OPENMESH
int tk_io_has_openmesh(void) { return 0; }
tk_status tk__openmesh_adjacency(const tk_ctx *ctx, const tk_mesh *mesh, double feature_angle,
                                 tk_adjacency *out, int32_t *valence, int32_t *detached_faces) {
  (void)mesh, (void)feature_angle, (void)valence, (void)detached_faces;
  if (out) memset(out, 0, sizeof *out);
  return tk__fail(ctx, TK_ERR_NO_BRIDGE, "adjacency: texkit was built without OpenMesh");
}
tk_status tk__openmesh_read_obj(const tk_ctx *ctx, const char *path, tk_mesh *out) {
  (void)path;
  if (out) memset(out, 0, sizeof *out);
  return tk__fail(ctx, TK_ERR_NO_BRIDGE, "OBJ through OpenMesh: texkit was built without OpenMesh");
}
tk_status tk__openmesh_vertex_normals(const tk_ctx *ctx, const tk_mesh *mesh, float *out) {
  (void)mesh, (void)out;
  return tk__fail(ctx, TK_ERR_NO_BRIDGE, "normals: texkit was built without OpenMesh");
}
#endif

/* ---- colour spaces without OpenColorIO ----------------------------------- */

#if !TK_HAVE_OCIO
int tk_io_has_ocio(void) { return 0; }

const char *tk_color_config_name(void) { return "built-in"; }

tk_status tk_color_convert(const tk_ctx *ctx, tk_image *image, const char *from, const char *to) {
  if (!image || !from || !to) return TK_ERR_INVALID_ARG;
  const char *env = getenv("OCIO");
  if (env && *env)
    return tk__fail(ctx, TK_ERR_NO_BRIDGE, "%s ($OCIO): texkit was built without OpenColorIO", env);
  tk_colorspace a, b;
  const char *names[2] = {from, to};
  tk_colorspace *cs[2] = {&a, &b};
  for (int i = 0; i < 2; i++)
    if (tk_colorspace_parse(names[i], cs[i]) || *cs[i] == TK_COLOR_UNKNOWN)
      return tk__fail(ctx, TK_ERR_COLOR,
                      "colour space '%s' is not built in (sRGB, linear, ACEScg, raw), and this "
                      "texkit has no OpenColorIO to read a $OCIO config", names[i]);
  if (image->format != TK_FORMAT_F32)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "colour: a float32 image is expected");
  tk_image src = *image, dst = *image;
  src.colorspace = a;
  dst.colorspace = b;
  /* tk_image_convert reads and writes a row at a time, so in place is safe */
  return tk_image_convert(ctx, &src, &dst);
}
#endif
