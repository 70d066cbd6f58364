/* Files: whole-file reads, temporary outputs renamed into place. */
#define _XOPEN_SOURCE 700
#include "internal_io.h"
#include "texkit/io.h"

#include <ctype.h>
#include <errno.h>
#include <fcntl.h>
#include <stdarg.h>
#include <stdatomic.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/random.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

tk_status tk__check_readable(const tk_ctx *ctx, const char *path) {
  struct stat st;
  if (stat(path, &st) != 0)
    return tk__fail(ctx, errno == ENOENT ? TK_ERR_NOT_FOUND : TK_ERR_IO, "%s: %s", path,
                    strerror(errno));
  if (S_ISDIR(st.st_mode)) return tk__fail(ctx, TK_ERR_IO, "%s: is a folder, not a file", path);
  /* a FIFO or a device would block or never end */
  if (!S_ISREG(st.st_mode)) return tk__fail(ctx, TK_ERR_IO, "%s: not a regular file", path);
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

/* A random name part: 8 letters or digits from the kernel's generator, or,
 * when it cannot answer, from the clock, the process and a counter. */
static void random_letters(char out[9]) {
  static const char digits[] = "abcdefghijklmnopqrstuvwxyz0123456789";
  static atomic_uint counter;
  uint8_t r[8];
  if (getrandom(r, sizeof r, GRND_NONBLOCK) != (ssize_t)sizeof r) {
    struct timespec t;
    clock_gettime(CLOCK_REALTIME, &t);
    uint64_t x = (uint64_t)t.tv_nsec ^ ((uint64_t)t.tv_sec << 30) ^ ((uint64_t)getpid() << 40) ^
                 ((uint64_t)atomic_fetch_add(&counter, 1) * 0x9e3779b97f4a7c15u);
    for (int i = 0; i < 8; i++, x = x * 6364136223846793005u + 1442695040888963407u)
      r[i] = (uint8_t)(x >> 56);
  }
  for (int i = 0; i < 8; i++) out[i] = digits[r[i] % 36];
  out[8] = 0;
}

tk_status tk__tmp_create(const tk_ctx *ctx, const char *dest, char **tmp) {
  *tmp = NULL;
  ctx = tk__ctx(ctx);
  const char *slash = strrchr(dest, '/');
  size_t dir = slash ? (size_t)(slash - dest + 1) : 0;
  if (!dest[dir]) return tk__fail(ctx, TK_ERR_INVALID_ARG, "%s: not a file name", dest);
  /* "<dir>/.texkit.tmp-XXXXXXXX": hidden, in the same folder (so the rename
   * is atomic), and short whatever the output's name is (a legal name of 255
   * bytes stays writable). O_EXCL with mode 0666 makes a file as any new
   * file is made, through the umask, without touching the process's umask. */
  const char stem[] = ".texkit.tmp-";
  size_t n = dir + sizeof stem + 8;
  char *t = tk_alloc(ctx, n);
  if (!t) return TK_ERR_NO_MEMORY;
  int fd = -1;
  for (int attempt = 0; attempt < 100 && fd < 0; attempt++) {
    char r[9];
    random_letters(r);
    snprintf(t, n, "%.*s%s%s", (int)dir, dest, stem, r);
    if (ctx->tmp_file) ctx->tmp_file(ctx->user, t, 1);
    fd = open(t, O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd < 0 && ctx->tmp_file) ctx->tmp_file(ctx->user, t, 0);
    if (fd < 0 && errno != EEXIST) break;
  }
  if (fd < 0) {
    tk_status s = tk__fail(ctx, errno == ENOENT ? TK_ERR_NOT_FOUND : TK_ERR_IO,
                           "%s: cannot write in its folder: %s", dest, strerror(errno));
    tk_free(ctx, t);
    return s;
  }
  close(fd);
  *tmp = t;
  return TK_OK;
}

tk_status tk__tmp_commit(const tk_ctx *ctx, char *tmp, const char *dest) {
  ctx = tk__ctx(ctx);
  /* a caller's older, shorter tk_ctx has no commit field */
  const int has_commit = !ctx->size || ctx->size >= offsetof(tk_ctx, commit) + sizeof ctx->commit;
  if (has_commit && ctx->commit) {
    if (ctx->commit(ctx->user, tmp, dest) != 0) {
      tk__tmp_discard(ctx, tmp);
      return tk__fail(ctx, TK_ERR_IO, "%s: not put in place", dest);
    }
    tk_free(ctx, tmp); /* the file is the caller's now */
    return TK_OK;
  }
  if (rename(tmp, dest) != 0) {
    tk_status s = tk__fail(ctx, TK_ERR_IO, "%s: %s", dest, strerror(errno));
    tk__tmp_discard(ctx, tmp);
    return s;
  }
  if (ctx->tmp_file) ctx->tmp_file(ctx->user, tmp, 0);
  tk_free(ctx, tmp);
  return TK_OK;
}

void tk__tmp_discard(const tk_ctx *ctx, char *tmp) {
  if (!tmp) return;
  ctx = tk__ctx(ctx);
  unlink(tmp);
  if (ctx->tmp_file) ctx->tmp_file(ctx->user, tmp, 0);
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

tk_status tk__corrupt(const tk_ctx *ctx, const char *fmt, ...) {
  ctx = tk__ctx(ctx);
  char msg[1024];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(msg, sizeof msg, fmt, ap);
  va_end(ap);
  if (ctx->lenient) {
    tk_log(ctx, TK_LOG_WARNING, "%s (read anyway: lenient)", msg);
    return TK_OK;
  }
  return tk__fail(ctx, TK_ERR_BAD_FILE, "%s", msg);
}

tk_status tk__write_whole(const tk_ctx *ctx, const char *dest, const char *tmp, const void *data, size_t size) {
  int fd = open(tmp, O_WRONLY | O_TRUNC | O_CLOEXEC);
  if (fd < 0) return tk__fail(ctx, TK_ERR_IO, "%s: %s", dest, strerror(errno));
  const char *p = data;
  size_t done = 0;
  while (done < size) {
    ssize_t w = write(fd, p + done, size - done);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) break;
    done += (size_t)w;
  }
  int err = done < size ? errno : 0;
  if (close(fd) != 0 && !err) err = errno;
  if (done < size || err) return tk__fail(ctx, TK_ERR_IO, "%s: write failed: %s", dest, strerror(err ? err : EIO));
  return TK_OK;
}

tk_status tk_file_write(const tk_ctx *ctx, const char *path, const void *data, size_t size) {
  if (!path || (!data && size)) return TK_ERR_INVALID_ARG;
  char *tmp = NULL;
  tk_status st = tk__tmp_create(ctx, path, &tmp);
  if (!st) st = tk__write_whole(ctx, path, tmp, data, size);
  if (st) {
    tk__tmp_discard(ctx, tmp);
    return st;
  }
  return tk__tmp_commit(ctx, tmp, path);
}
