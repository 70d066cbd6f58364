/* Temporary outputs (file.c): made without touching the process's umask,
 * from several threads at once; short names whatever the output's; the
 * context told of each one; inputs that are not regular files refused. */
#define _DEFAULT_SOURCE
#include "internal_io.h"
#include "texkit/texkit.h"
#include "tk_test.h"

#include <dirent.h>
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

TEST_MAIN()
