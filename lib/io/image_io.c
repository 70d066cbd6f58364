/* Image-file entry points shared by every build, and their stand-ins when
 * texkit is built without OpenImageIO. */
#include "internal_io.h"
#include "texkit/io.h"

#include <fcntl.h>
#include <string.h>
#include <unistd.h>

void tk_write_opts_init(tk_write_opts *opts) {
  if (opts) memset(opts, 0, sizeof *opts);
}

/* Whether the file starts with PNG's signature (0 when it cannot be read:
 * the reader that follows says why). */
static int starts_as_png(const char *path) {
  uint8_t head[8];
  int fd = open(path, O_RDONLY);
  if (fd < 0) return 0;
  ssize_t n = read(fd, head, sizeof head);
  close(fd);
  return n == (ssize_t)sizeof head && tk__is_png(head, sizeof head);
}

#if !TK_HAVE_OIIO
static tk_status no_oiio(const tk_ctx *ctx, const char *path) {
  return tk__fail(ctx, TK_ERR_NO_BRIDGE, "%s: texkit was built without OpenImageIO",
                  path ? path : "image");
}
int tk_io_has_images(void) { return 0; }
tk_status tk__oiio_read(const tk_ctx *ctx, const char *path, tk_image *out, int pixels) {
  (void)pixels;
  memset(out, 0, sizeof *out);
  return no_oiio(ctx, path);
}
#endif

/* PNG files by our own reader (png.c), in every build; the others through
 * OpenImageIO. */
static tk_status read_any(const tk_ctx *ctx, const char *path, tk_image *out, int pixels) {
  if (!path || !out) return TK_ERR_INVALID_ARG;
  memset(out, 0, sizeof *out);
  if (starts_as_png(path)) return tk__png_read(ctx, path, out, pixels);
  return tk__oiio_read(ctx, path, out, pixels);
}

tk_status tk_image_read(const tk_ctx *ctx, const char *path, tk_image *out) {
  return read_any(ctx, path, out, 1);
}

tk_status tk_image_read_info(const tk_ctx *ctx, const char *path, tk_image *info) {
  return read_any(ctx, path, info, 0);
}

#if !TK_HAVE_OIIO
tk_status tk_image_write(const tk_ctx *ctx, const char *path, const tk_image *image,
                         const tk_write_opts *opts) {
  (void)image, (void)opts;
  return no_oiio(ctx, path);
}
#endif
