/* A file's "Software" string read back without OpenImageIO (meta.c makes
 * it, with the rest of the texture metadata): the TIFF tag 305 of the
 * first IFD (classic and BigTIFF, either byte order), or the EXR header
 * attribute (OpenEXRCore). texmip -u asks it of every output it may skip;
 * loading OpenImageIO for that cost 0.27 s a process. */
#define _POSIX_C_SOURCE 200809L /* pread */
#include "internal_io.h"

#include "texkit/io.h"

#include <fcntl.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>
#if TK_HAVE_OPENEXR
#include "exr_common.h"
#endif

/* ---- the Software string, read back ---------------------------------------- */

static int read_at(int fd, uint64_t at, void *buf, size_t n) {
  return pread(fd, buf, n, (off_t)at) == (ssize_t)n;
}

static uint64_t get(const uint8_t *p, int bytes, int big) {
  uint64_t v = 0;
  for (int i = 0; i < bytes; i++) v |= (uint64_t)p[big ? bytes - 1 - i : i] << (8 * i);
  return v;
}

static int tiff_software(int fd, char *buf, size_t size) {
  uint8_t h[16];
  if (!read_at(fd, 0, h, 16)) return 0;
  const int big = h[0] == 'M';
  if (!((h[0] == 'I' && h[1] == 'I') || (h[0] == 'M' && h[1] == 'M'))) return 0;
  const uint64_t magic = get(h + 2, 2, big);
  if (magic != 42 && magic != 43) return 0;
  const int bigtiff = magic == 43, osz = bigtiff ? 8 : 4, esz = bigtiff ? 20 : 12, csz = bigtiff ? 8 : 2;
  const uint64_t ifd = bigtiff ? get(h + 8, 8, big) : get(h + 4, 4, big);
  uint8_t cnt[8];
  if (!read_at(fd, ifd, cnt, (size_t)csz)) return 0;
  const uint64_t n = get(cnt, csz, big);
  if (n > 4096) return 0;
  for (uint64_t i = 0; i < n; i++) {
    uint8_t e[20];
    if (!read_at(fd, ifd + (uint64_t)csz + i * (uint64_t)esz, e, (size_t)esz)) return 0;
    if (get(e, 2, big) != 305 || get(e + 2, 2, big) != 2) continue; /* Software, ASCII */
    const uint64_t len = get(e + 4, osz, big);
    char text[4096];
    if (!len || len > sizeof text) return 0;
    if (len <= (uint64_t)osz) memcpy(text, e + 4 + osz, (size_t)len);
    else if (!read_at(fd, get(e + 4 + osz, osz, big), text, (size_t)len)) return 0;
    text[len - 1] = 0;
    snprintf(buf, size, "%s", text);
    return 1;
  }
  return 0;
}

int tk__read_software(const char *path, char *buf, size_t size) {
  if (!size) return 0;
  buf[0] = 0;
  int fd = open(path, O_RDONLY);
  if (fd < 0) return 0;
  uint8_t head[4] = {0};
  const int got = read_at(fd, 0, head, 4);
  int found = 0;
  if (got && tk__is_exr(head, 4)) {
#if TK_HAVE_OPENEXR
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    tk__exr_log quiet = {NULL, path, 1};
    init.error_handler_fn = tk__exr_on_error;
    init.user_data = &quiet;
    init.flags |= EXR_CONTEXT_FLAG_SILENT_HEADER_PARSE;
    exr_context_t ex = NULL;
    const char *s = NULL;
    int32_t len = 0;
    if (exr_start_read(&ex, path, &init) == EXR_ERR_SUCCESS &&
        exr_attr_get_string(ex, 0, "Software", &len, &s) == EXR_ERR_SUCCESS && s) {
      snprintf(buf, size, "%.*s", (int)len, s);
      found = 1;
    }
    exr_finish(&ex);
#endif
  } else if (got) {
    found = tiff_software(fd, buf, size);
  }
  close(fd);
  return found;
}
