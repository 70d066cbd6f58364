/* Files: whole-file reads, temporary outputs renamed into place. */
#define _XOPEN_SOURCE 700
#include "internal_io.h"

#include <ctype.h>
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

tk_status tk__check_readable(const tk_ctx *ctx, const char *path) {
  struct stat st;
  if (stat(path, &st) != 0)
    return tk__fail(ctx, errno == ENOENT ? TK_ERR_NOT_FOUND : TK_ERR_IO, "%s: %s", path,
                    strerror(errno));
  if (S_ISDIR(st.st_mode)) return tk__fail(ctx, TK_ERR_IO, "%s: is a folder, not a file", path);
  if (access(path, R_OK) != 0) return tk__fail(ctx, TK_ERR_IO, "%s: %s", path, strerror(errno));
  return TK_OK;
}

tk_status tk__read_file(const tk_ctx *ctx, const char *path, char **data, size_t *size) {
  *data = NULL;
  *size = 0;
  tk_status s = tk__check_readable(ctx, path);
  if (s) return s;
  int fd = open(path, O_RDONLY);
  if (fd < 0) return tk__fail(ctx, TK_ERR_IO, "%s: %s", path, strerror(errno));
  struct stat st;
  if (fstat(fd, &st) != 0 || (uint64_t)st.st_size >= tk__max_bytes(ctx)) {
    close(fd);
    return tk__fail(ctx, TK_ERR_TOO_LARGE, "%s: %lld bytes, over the limit", path,
                    (long long)st.st_size);
  }
  size_t n = (size_t)st.st_size;
  char *buf = tk_alloc(ctx, n + 1);
  if (!buf) {
    close(fd);
    return TK_ERR_NO_MEMORY;
  }
  size_t got = 0;
  while (got < n) {
    ssize_t r = read(fd, buf + got, n - got);
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) break;
    got += (size_t)r;
  }
  close(fd);
  if (got != n) {
    tk_free(ctx, buf);
    return tk__fail(ctx, TK_ERR_IO, "%s: read %zu of %zu bytes", path, got, n);
  }
  buf[n] = 0;
  *data = buf;
  *size = n;
  return TK_OK;
}

tk_status tk__tmp_create(const tk_ctx *ctx, const char *dest, char **tmp) {
  *tmp = NULL;
  const char *slash = strrchr(dest, '/');
  size_t dir = slash ? (size_t)(slash - dest + 1) : 0;
  const char *base = dest + dir;
  if (!*base) return tk__fail(ctx, TK_ERR_INVALID_ARG, "%s: not a file name", dest);
  /* "<dir>/.<base>.tmp-XXXXXX": hidden, same folder, same file system */
  size_t n = strlen(dest) + 16;
  char *t = tk_alloc(ctx, n);
  if (!t) return TK_ERR_NO_MEMORY;
  snprintf(t, n, "%.*s.%s.tmp-XXXXXX", (int)dir, dest, base);
  int fd = mkstemp(t);
  if (fd < 0) {
    tk_status s = tk__fail(ctx, errno == ENOENT ? TK_ERR_NOT_FOUND : TK_ERR_IO,
                           "%s: cannot write in its folder: %s", dest, strerror(errno));
    tk_free(ctx, t);
    return s;
  }
  /* mkstemp makes it 0600; give it the permissions a new file would get */
  mode_t mask = umask(0);
  umask(mask);
  fchmod(fd, 0666 & ~mask);
  close(fd);
  *tmp = t;
  return TK_OK;
}

tk_status tk__tmp_commit(const tk_ctx *ctx, char *tmp, const char *dest) {
  if (rename(tmp, dest) != 0) {
    tk_status s = tk__fail(ctx, TK_ERR_IO, "%s: %s", dest, strerror(errno));
    tk__tmp_discard(ctx, tmp);
    return s;
  }
  tk_free(ctx, tmp);
  return TK_OK;
}

void tk__tmp_discard(const tk_ctx *ctx, char *tmp) {
  if (!tmp) return;
  unlink(tmp);
  tk_free(ctx, tmp);
}

void tk__extension(const char *path, char *ext, size_t n) {
  const char *slash = strrchr(path, '/');
  const char *dot = strrchr(slash ? slash : path, '.');
  size_t i = 0;
  if (dot && n)
    for (dot++; *dot && i + 1 < n; dot++) ext[i++] = (char)tolower((unsigned char)*dot);
  if (n) ext[i] = 0;
}
