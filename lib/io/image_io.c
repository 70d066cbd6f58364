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
