/* Temporary outputs (file.c): made without touching the process's umask,
 * from several threads at once; short names whatever the output's; the
 * context told of each one; inputs that are not regular files refused. */
#define _DEFAULT_SOURCE
#include "internal_io.h"
#include "texkit/texkit.h"
#include "tk_test.h"

#include <dirent.h>
#include <stddef.h>
#include <stdint.h>
#include <pthread.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

static const char *case_dir(const char *name) {
  static char d[1024];
  const char *t = getenv("TK_TEST_TMP");
  snprintf(d, sizeof d, "%s/files-%d-%s", t && *t ? t : "/tmp", (int)getpid(), name);
  mkdir(d, 0777);
  return d;
}

static int count_entries(const char *dir) {
  DIR *d = opendir(dir);
  int n = 0;
  struct dirent *e;
  while (d && (e = readdir(d))) n += strcmp(e->d_name, ".") && strcmp(e->d_name, "..");
  if (d) closedir(d);
  return n;
}

enum { THREADS = 8, FILES = 400 };
typedef struct {
  const char *dir;
  int index, bad_modes, failures;
} worker;

static void *make_files(void *arg) {
  worker *w = arg;
  for (int i = 0; i < FILES; i++) {
    char dest[1024];
    snprintf(dest, sizeof dest, "%s/out-%d-%d.png", w->dir, w->index, i);
    char *tmp;
    if (tk__tmp_create(NULL, dest, &tmp)) {
      w->failures++;
      continue;
    }
    struct stat st;
    if (stat(tmp, &st) || (st.st_mode & 0777) != 0640) w->bad_modes++;
    if (tk__tmp_commit(NULL, tmp, dest)) w->failures++;
  }
  return NULL;
}

TEST(tmp_files_from_threads_keep_the_umask) {
  const char *d = case_dir("umask");
  mode_t old = umask(027);
  pthread_t t[THREADS];
  worker w[THREADS];
  for (int i = 0; i < THREADS; i++) {
    w[i] = (worker){d, i, 0, 0};
    pthread_create(&t[i], NULL, make_files, &w[i]);
  }
  for (int i = 0; i < THREADS; i++) pthread_join(t[i], NULL);
  mode_t now = umask(old);
  CHECK_INT(now, 027);
  for (int i = 0; i < THREADS; i++) {
    CHECK_INT(w[i].bad_modes, 0);
    CHECK_INT(w[i].failures, 0);
  }
  CHECK_INT(count_entries(d), THREADS * FILES); /* every output, no temporary file */
}

TEST(tmp_name_leaves_the_longest_names_writable) {
  const char *d = case_dir("long");
  char dest[1024], name[256];
  memset(name, 'n', 255);
  name[255] = 0;
  memcpy(name + 251, ".png", 4);
  snprintf(dest, sizeof dest, "%s/%s", d, name);
  char *tmp;
  CHECK_OK(tk__tmp_create(NULL, dest, &tmp));
  if (tmp) CHECK_OK(tk__tmp_commit(NULL, tmp, dest));
  struct stat st;
  CHECK(stat(dest, &st) == 0);
  CHECK_INT(count_entries(d), 1);
}

typedef struct {
  int live, told;
  char last[1024];
} hook_log;

static void on_tmp(void *user, const char *path, int live) {
  hook_log *h = user;
  h->live += live ? 1 : -1;
  h->told++;
  snprintf(h->last, sizeof h->last, "%s", path);
}

TEST(tmp_files_are_told_to_the_context) {
  const char *d = case_dir("hook");
  hook_log h = {0};
  tk_ctx ctx;
  tk_ctx_init(&ctx);
  ctx.user = &h;
  ctx.tmp_file = on_tmp;
  char dest[1024], *tmp;
  snprintf(dest, sizeof dest, "%s/a.png", d);
  CHECK_OK(tk__tmp_create(&ctx, dest, &tmp));
  CHECK_INT(h.live, 1);
  CHECK(tmp && !strcmp(h.last, tmp));
  struct stat st;
  CHECK(stat(h.last, &st) == 0); /* the path told is the file made */
  CHECK_OK(tk__tmp_commit(&ctx, tmp, dest));
  CHECK_INT(h.live, 0);
  CHECK_OK(tk__tmp_create(&ctx, dest, &tmp));
  tk__tmp_discard(&ctx, tmp);
  CHECK_INT(h.live, 0);
  CHECK_INT(h.told, 4);
}

TEST(reads_refuse_what_is_not_a_regular_file) {
  const char *d = case_dir("fifo");
  char fifo[1024];
  snprintf(fifo, sizeof fifo, "%s/in.png", d);
  CHECK(mkfifo(fifo, 0600) == 0);
  tk_ctx ctx;
  tk_ctx_init(&ctx);
  ctx.log = NULL;
  char *data;
  size_t size;
  CHECK_STATUS(tk__read_file(&ctx, fifo, &data, &size), TK_ERR_IO); /* would block on open */
  CHECK_STATUS(tk__read_file(&ctx, "/dev/zero", &data, &size), TK_ERR_IO);
  CHECK_STATUS(tk__check_readable(&ctx, "/dev/urandom"), TK_ERR_IO);
}

static void hung(int sig) {
  (void)sig;
  static const char msg[] = "tk_image_read blocked on a FIFO\n";
  write(2, msg, sizeof msg - 1);
  _exit(1);
}

TEST(image_reads_refuse_a_fifo_without_blocking) {
  const char *d = case_dir("fifo_read");
  char fifo[1024];
  snprintf(fifo, sizeof fifo, "%s/in.png", d);
  CHECK(mkfifo(fifo, 0600) == 0);
  tk_test_log log = {0};
  tk_ctx ctx = tk_test_ctx(&log);
  tk_image img;
  signal(SIGALRM, hung);
  alarm(10);
  CHECK_STATUS(tk_image_read(&ctx, fifo, &img), TK_ERR_IO);
  CHECK_STATUS(tk_image_read_info(&ctx, "/dev/zero", &img), TK_ERR_IO);
  alarm(0);
  CHECK(strstr(log.text, "in.png: not a regular file") != NULL);
}

/* A DDS header: w x h, `levels` levels, DXT1 (8 bytes a 4x4 block) when
 * dxt1, else 32-bit RGBA. */
static void dds_header(uint8_t h[128], uint32_t w, uint32_t hh, uint32_t levels, int dxt1) {
  memset(h, 0, 128);
  memcpy(h, "DDS ", 4);
  uint32_t v[] = {124, 0x1007 | (levels > 1 ? 0x20000u : 0), hh, w, 0, 0, levels};
  memcpy(h + 4, v, sizeof v);
  uint32_t pf[] = {32, dxt1 ? 0x4u : 0x41u};
  memcpy(h + 76, pf, sizeof pf);
  if (dxt1) memcpy(h + 84, "DXT1", 4);
  else h[88] = 32;
}

TEST(dds_claimed_sizes_against_the_file) {
  tk_test_log log = {0};
  tk_ctx ctx = tk_test_ctx(&log);
  uint8_t h[128];
  dds_header(h, 8, 8, 1, 1); /* 4 blocks of 8 bytes */
  CHECK_OK(tk__dds_check_header(&ctx, "a.dds", h, 128, 128 + 32));
  CHECK_STATUS(tk__dds_check_header(&ctx, "a.dds", h, 128, 128 + 31), TK_ERR_BAD_FILE);
  CHECK(strstr(log.text, "a.dds: truncated: 159 bytes, where its header (8x8, 1 levels) needs 160") != NULL);
  dds_header(h, 4, 4, 3, 0); /* 64 + 16 + 4 bytes */
  CHECK_OK(tk__dds_check_header(&ctx, "b.dds", h, 128, 128 + 84));
  CHECK_STATUS(tk__dds_check_header(&ctx, "b.dds", h, 128, 128 + 83), TK_ERR_BAD_FILE);
  CHECK_STATUS(tk__dds_check_header(&ctx, "b.dds", h, 100, 100), TK_ERR_BAD_FILE); /* a cut header */
  /* sizes whose products pass 64 bits: refused, no wrap-around */
  dds_header(h, 0xffffffffu, 0xffffffffu, 32, 0);
  CHECK_STATUS(tk__dds_check_header(&ctx, "c.dds", h, 128, UINT64_MAX), TK_ERR_BAD_FILE);
  /* lenient: a warning naming the file, and on */
  ctx.lenient = 1;
  dds_header(h, 8, 8, 1, 1);
  int warnings = log.warnings;
  CHECK_OK(tk__dds_check_header(&ctx, "d.dds", h, 128, 130));
  CHECK_INT(log.warnings, warnings + 1);
  CHECK(strstr(log.text, "d.dds: truncated") != NULL);
  /* not a DDS: not judged */
  CHECK_OK(tk__dds_check_header(&ctx, "e.png", (const uint8_t *)"\x89PNG", 4, 4));
}

/* ctx->commit: a writer hands its complete temporary over instead of
 * renaming it; refused, the write fails and the temporary is gone. */
typedef struct {
  char tmp[1024], dest[1024];
  int refuse;
} handed;

static int take(void *user, const char *tmp, const char *dest) {
  handed *h = user;
  snprintf(h->tmp, sizeof h->tmp, "%s", tmp);
  snprintf(h->dest, sizeof h->dest, "%s", dest);
  return h->refuse;
}

TEST(writers_hand_their_output_to_ctx_commit) {
  const char *d = case_dir("commit");
  handed h;
  memset(&h, 0, sizeof h);
  tk_ctx ctx;
  tk_ctx_init(&ctx);
  ctx.log = tk_log_discard;
  ctx.user = &h;
  ctx.commit = take;
  char dest[1024];
  snprintf(dest, sizeof dest, "%s/a.txt", d);
  CHECK_OK(tk_file_write(&ctx, dest, "new", 3));
  struct stat st;
  CHECK(stat(dest, &st) != 0); /* not renamed */
  CHECK(!strcmp(h.dest, dest) && stat(h.tmp, &st) == 0 && st.st_size == 3);
  CHECK(rename(h.tmp, dest) == 0);
  h.refuse = 1;
  CHECK_STATUS(tk_file_write(&ctx, dest, "newer", 5), TK_ERR_IO);
  CHECK(stat(h.tmp, &st) != 0); /* removed */
  CHECK(stat(dest, &st) == 0 && st.st_size == 3);
  CHECK_INT(count_entries(d), 1);
  /* a caller's older tk_ctx, without the field: renamed as before */
  ctx.size = (uint32_t)offsetof(tk_ctx, commit);
  CHECK_OK(tk_file_write(&ctx, dest, "newer", 5));
  CHECK(stat(dest, &st) == 0 && st.st_size == 5);
}

/* ---- sizes before allocation: forged headers ------------------------------ */

/* The log first (tk_test_log_cb reads user as one), then the largest buffer
 * asked of the context's allocator; over 256 MiB is refused, so that a
 * reader that trusts a forged header fails here instead of taking it. */
typedef struct {
  tk_test_log log;
  size_t biggest;
} sized;

static void *sized_alloc(void *user, size_t n) {
  sized *z = user;
  if (n > z->biggest) z->biggest = n;
  return n > ((size_t)256 << 20) ? NULL : malloc(n);
}
static void sized_free(void *user, void *p) { (void)user, free(p); }

static tk_ctx sized_ctx(sized *z) {
  memset(z, 0, sizeof *z);
  tk_ctx c = tk_test_ctx(&z->log);
  c.user = z;
  c.alloc = sized_alloc;
  c.free = sized_free;
  return c;
}

static void put_u32be(uint8_t *p, uint32_t v) { p[0] = v >> 24, p[1] = v >> 16, p[2] = v >> 8, p[3] = v; }

/* Reads a forged file: refused as bad, its name first, nothing large asked. */
static void forged_is_refused(const char *path, const char *name) {
  sized z;
  tk_ctx ctx = sized_ctx(&z);
  tk_image img;
  CHECK_STATUS(tk_image_read(&ctx, path, &img), TK_ERR_BAD_FILE);
  CHECK(strstr(z.log.text, name) != NULL); /* the message names the file */
  if (z.biggest > ((size_t)16 << 20)) fprintf(stderr, "  %s: a buffer of %zu bytes asked for\n", name, z.biggest);
  CHECK(z.biggest <= ((size_t)16 << 20));
}

/* Finds `what` (n bytes) in a file's bytes; NULL when it is not there. */
static uint8_t *find_bytes(uint8_t *data, size_t size, const void *what, size_t n) {
  for (size_t i = 0; i + n <= size; i++)
    if (!memcmp(data + i, what, n)) return data + i;
  return NULL;
}

TEST(forged_sizes_refused_before_allocation) {
  const char *d = case_dir("forged");
  char path[1024];
  /* a 7 KB Radiance file claiming 16000 x 16000 (3 GB of float RGB) */
  static uint8_t buf[1 << 16];
  const char hdr[] = "#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 16000 +X 16000\n";
  memset(buf, 0, sizeof buf);
  memcpy(buf, hdr, sizeof hdr - 1);
  snprintf(path, sizeof path, "%s/big.hdr", d);
  tk_test_write(path, buf, 7000);
  if (tk_io_has_images()) forged_is_refused(path, "big.hdr");
  /* PNG, EXR, TIFF and JPEG: a real 8 x 8 file, its header's size patched */
  tk_image small;
  CHECK_OK(tk_image_alloc(NULL, 8, 8, 3, TK_FORMAT_U8, &small));
  memset(small.data, 100, 8 * 8 * 3);
  const char *types[] = {"png", "exr", "tif", "jpg"};
  for (int t = 0; t < 4; t++) {
    if (t > 1 && !tk_io_has_images()) break;
    if (t == 1 && !tk_io_has_openexr()) continue;
    char name[32];
    snprintf(name, sizeof name, "big.%s", types[t]);
    snprintf(path, sizeof path, "%s/%s", d, name);
    CHECK_OK(tk_image_write(NULL, path, &small, NULL));
    FILE *f = fopen(path, "rb");
    size_t n = f ? fread(buf, 1, sizeof buf, f) : 0;
    if (f) fclose(f);
    CHECK(n > 0 && n < sizeof buf);
    uint8_t *p = NULL;
    if (t == 0 && (p = find_bytes(buf, n, "IHDR", 4))) { /* the CRC is not checked before the size */
      put_u32be(p + 4, 30000), put_u32be(p + 8, 8000);
    } else if (t == 1 && (p = find_bytes(buf, n, "dataWindow\0box2i\0", 17))) {
      int32_t box[4] = {0, 0, 15999, 15999};
      memcpy(p + 17 + 4, box, sizeof box);
    } else if (t == 2 && buf[0] == 'I') { /* little-endian IFD: ImageWidth 256, ImageLength 257 */
      uint32_t ifd;
      memcpy(&ifd, buf + 4, 4);
      uint16_t entries;
      memcpy(&entries, buf + ifd, 2);
      for (uint16_t e = 0; e < entries; e++) {
        uint8_t *en = buf + ifd + 2 + 12 * e;
        uint16_t tag, type;
        memcpy(&tag, en, 2), memcpy(&type, en + 2, 2);
        if (tag != 256 && tag != 257) continue;
        if (type == 3) { uint16_t v = 16000; memcpy(en + 8, &v, 2); }
        else { uint32_t v = 16000; memcpy(en + 8, &v, 4); }
        p = en;
      }
    } else if (t == 3 && (p = find_bytes(buf, n, "\xff\xc0", 2))) { /* SOF0: length, precision, height, width */
      p[5] = 16000 >> 8, p[6] = 16000 & 255, p[7] = 16000 >> 8, p[8] = 16000 & 255;
    }
    CHECK(p != NULL);
    tk_test_write(path, buf, n);
    forged_is_refused(path, name);
  }
  tk_image_free(NULL, &small);
  /* and a file that packs a lot, honestly, is read: a constant 2048 x 2048 PNG (~1000:1) */
  tk_image flat;
  CHECK_OK(tk_image_alloc(NULL, 2048, 2048, 3, TK_FORMAT_U8, &flat));
  memset(flat.data, 7, (size_t)2048 * 2048 * 3);
  snprintf(path, sizeof path, "%s/flat.png", d);
  CHECK_OK(tk_image_write(NULL, path, &flat, NULL));
  tk_image_free(NULL, &flat);
  sized z;
  tk_ctx ctx = sized_ctx(&z);
  CHECK_OK(tk_image_read(&ctx, path, &flat));
  CHECK_INT(flat.width, 2048);
  tk_image_free(&ctx, &flat);
}

TEST_MAIN()
