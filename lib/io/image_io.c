/* Image-file entry points shared by every build, and their stand-ins when
 * texkit is built without OpenImageIO. */
#include "internal_io.h"
#include "texkit/io.h"

#include <string.h>

void tk_write_opts_init(tk_write_opts *opts) {
  if (opts) memset(opts, 0, sizeof *opts);
}

#if !TK_HAVE_OIIO
static tk_status no_oiio(const tk_ctx *ctx, const char *path) {
  return tk__fail(ctx, TK_ERR_NO_BRIDGE, "%s: texkit was built without OpenImageIO",
                  path ? path : "image");
}
int tk_io_has_images(void) { return 0; }
tk_status tk_image_read(const tk_ctx *ctx, const char *path, tk_image *out) {
  if (out) memset(out, 0, sizeof *out);
  return no_oiio(ctx, path);
}
tk_status tk_image_read_info(const tk_ctx *ctx, const char *path, tk_image *info) {
  if (info) memset(info, 0, sizeof *info);
  return no_oiio(ctx, path);
}
tk_status tk_image_write(const tk_ctx *ctx, const char *path, const tk_image *image,
                         const tk_write_opts *opts) {
  (void)image, (void)opts;
  return no_oiio(ctx, path);
}
#endif
