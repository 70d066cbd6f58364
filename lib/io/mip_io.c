/* Mip-mapped files: the writer chosen by extension, and the stand-ins when
 * texkit is built without OpenImageIO. */
#include "internal_io.h"
#include "texkit/io.h"

#include <string.h>

tk_status tk__dds_write(const tk_ctx *ctx, const char *path, const tk_mip_chain *chain);
tk_status tk__exr_write(const tk_ctx *ctx, const char *path, const tk_mip_chain *chain,
                        const tk_mip_write_opts *opts);
tk_status tk__tiff_write(const tk_ctx *ctx, const char *path, const tk_mip_chain *chain,
                         const tk_mip_write_opts *opts);

void tk_mip_write_opts_init(tk_mip_write_opts *o) {
  if (o) memset(o, 0, sizeof *o);
}

int tk__compression_none(const char *c) { return c && !strcmp(c, "none"); }

int tk__compression_ours(const char *c) { return !c || !strcmp(c, "zip") || tk__compression_none(c); }

int tk__zip_level(const tk_mip_write_opts *opts) {
  const int l = opts ? opts->zip_level : 0;
  return l <= 0 ? 4 : l > 12 ? 12 : l;
}

tk_status tk_mip_write(const tk_ctx *ctx, const char *path, const tk_mip_chain *chain,
                       const tk_mip_write_opts *opts) {
  if (!path || !chain || chain->num_levels < 1 || chain->num_levels > TK_MAX_LEVELS)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "%s: empty mip chain", path ? path : "mip");
  for (int32_t k = 0; k < chain->num_levels; k++)
    if (tk_image_validate(&chain->levels[k]))
      return tk__fail(ctx, TK_ERR_INVALID_ARG, "%s: level %d is not a valid image", path, k);
  tk_mip_write_opts defaults;
  tk_mip_write_opts_init(&defaults);
  if (!opts) opts = &defaults;
  char ext[8];
  tk__extension(path, ext, sizeof ext);
  if (!strcmp(ext, "dds")) return tk__dds_write(ctx, path, chain);
#if TK_HAVE_OPENEXR
  if (!strcmp(ext, "exr")) return tk__exr_write(ctx, path, chain, opts);
#endif
  /* TIFF with deflate or nothing: our own writer (parallel compression);
   * other compressions through OpenImageIO */
  if ((!strcmp(ext, "tx") || !strcmp(ext, "tif") || !strcmp(ext, "tiff")) &&
      tk__compression_ours(opts->compression))
    return tk__tiff_write(ctx, path, chain, opts);
  return tk__mip_write_oiio(ctx, path, chain, opts); /* OpenImageIO, when it is there */
}

