/* Shared code of the texkit tools. */
#define _POSIX_C_SOURCE 200809L
#include "cli.h"
#include "uptodate.h"

#include <errno.h>
#include <math.h>
#include <pthread.h>
#include <signal.h>
#include <stdarg.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

double cli_now(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec + (double)t.tv_nsec * 1e-9;
}
#define now cli_now

/* The terminal: one progress line for the process, whichever thread drew
 * it, cleared before anything else is printed (on stderr or stdout). */
static pthread_mutex_t term_lock = PTHREAD_MUTEX_INITIALIZER;
static int line_shown;

static void clear_line(void) {
  if (line_shown) {
    fputs("\r\033[K", stderr);
    line_shown = 0;
  }
}

/* Whether msg starts with a file's name: the input's or the output's (for
 * a level-file pattern, "wood_%d.png", the part before %d), or a word with
 * a '.' or a '/' before the first ": " (another file: "sheet.png: ..."),
 * not a stage's name ("mip: ...") nor a sentence. */
static int names(const char *msg, const char *name) {
  if (!name) return 0;
  const char *pct = strstr(name, "%d");
  size_t n = pct ? (size_t)(pct - name) : strlen(name);
  if (strncmp(msg, name, n)) return 0;
  return pct ? strchr(msg + n, ':') != NULL : msg[n] == ':';
}

static int names_a_file(const cli *c, const char *msg) {
  if (names(msg, c->input) || names(msg, c->output)) return 1;
  const char *end = strstr(msg, ": ");
  size_t n = end ? (size_t)(end - msg) : 0;
  return n && memchr(msg, ' ', n) == NULL && (memchr(msg, '.', n) || memchr(msg, '/', n));
}

/* The first error of the input being made (for its --json line). */
static _Thread_local char first_error[512];

static void keep_error(const char *file, const char *msg) {
  if (first_error[0]) return;
  if (file) snprintf(first_error, sizeof first_error, "%s: %s", file, msg);
  else snprintf(first_error, sizeof first_error, "%s", msg);
}

static void log_cb(void *user, tk_log_level level, const char *msg) {
  cli *c = user;
  /* every line names its file: the input's name when the library's does not */
  const char *file = c->input && !names_a_file(c, msg) ? c->input : NULL;
  if (level <= TK_LOG_ERROR) keep_error(file, msg);
  pthread_mutex_lock(&term_lock);
  clear_line();
  fprintf(stderr, "%s: %s%s%s%s\n", c->prog, level == TK_LOG_WARNING ? "warning: " : "", file ? file : "",
          file ? ": " : "", msg);
  pthread_mutex_unlock(&term_lock);
}

void cli_files(cli *c, const char *input, const char *output) {
  c->input = input;
  c->output = output;
}

void cli_out_begin(cli *c) {
  (void)c;
  pthread_mutex_lock(&term_lock);
  clear_line();
}

void cli_out_end(cli *c) {
  (void)c;
  fflush(stdout);
  pthread_mutex_unlock(&term_lock);
}

/* ---- temporary files and signals ----------------------------------------- */

/* The live temporary outputs (the library tells of them through
 * ctx.tmp_file), removed when a signal ends the tool or it exits from
 * inside a library (libjpeg calls exit). A slot is 0 free, 1 being
 * filled, 2 live; the handler reads only live slots. */
enum { TMP_SLOTS = 256 }; /* held sets of levels and faces, on several workers */
static struct {
  atomic_int state;
  char path[4096];
} tmp_slots[TMP_SLOTS];

static void tmp_told(void *user, const char *path, int live) {
  (void)user;
  if (strlen(path) >= sizeof tmp_slots[0].path) return;
  for (int i = 0; i < TMP_SLOTS; i++) {
    int want = live ? 0 : 2;
    if (!live && (atomic_load(&tmp_slots[i].state) != 2 || strcmp(tmp_slots[i].path, path))) continue;
    if (!atomic_compare_exchange_strong(&tmp_slots[i].state, &want, live ? 1 : 0)) continue;
    if (live) {
      strcpy(tmp_slots[i].path, path);
      atomic_store(&tmp_slots[i].state, 2);
    }
    return;
  }
}

static void remove_live_tmp(void) {
  for (int i = 0; i < TMP_SLOTS; i++)
    if (atomic_load(&tmp_slots[i].state) == 2) unlink(tmp_slots[i].path); /* async-signal-safe */
}

static void on_signal(int sig) {
  remove_live_tmp();
  signal(sig, SIG_DFL);
  raise(sig); /* ends the process as the signal would have */
}

static void catch_signals(void) {
  static int done;
  if (done++) return;
  /* past `ulimit -f` a write fails (EFBIG) and the writer says so, instead
   * of the process dying of SIGXFSZ with its temporary file left */
  signal(SIGXFSZ, SIG_IGN);
  struct sigaction sa;
  memset(&sa, 0, sizeof sa);
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  const int sigs[] = {SIGINT, SIGTERM, SIGHUP};
  for (int i = 0; i < 3; i++) sigaddset(&sa.sa_mask, sigs[i]);
  for (int i = 0; i < 3; i++) {
    struct sigaction old;
    /* a signal ignored by the caller (nohup) stays ignored */
    if (sigaction(sigs[i], NULL, &old) == 0 && old.sa_handler != SIG_IGN) sigaction(sigs[i], &sa, NULL);
  }
  atexit(remove_live_tmp);
}

/* ---- output sets ------------------------------------------------------------ */

struct cli_held {
  char *tmp, *dest;
};

/* The tests' fault hook: TK_TEST_FAULT=WHAT:K makes the K-th output the
 * process holds fail ("hold"), raise SIGTERM as it is held ("signal": a
 * signal at a known point), stop the process as it is held ("stop": its
 * temporary file written, for a test to signal it there), or the K-th rename
 * into place fail ("rename"). */
static int fault(const char *what) {
  static atomic_int counts[4];
  const char *e = getenv("TK_TEST_FAULT");
  const size_t n = strlen(what);
  if (!e || strncmp(e, what, n) || e[n] != ':') return 0;
  atomic_int *count = &counts[what[0] == 'h' ? 0 : what[0] == 's' ? 1 : what[0] == 'r' ? 2 : 3];
  return atomic_fetch_add(count, 1) + 1 == atoi(e + n + 1);
}

/* The set being held on this thread: a tool may call the library with a
 * copy of its context whose user is its own (texbump's log wrapper). */
static _Thread_local cli *holder;

static int hold_cb(void *user, const char *tmp, const char *dest) {
  (void)user;
  cli *c = holder;
  if (!c) return 1;
  if (fault("signal")) raise(SIGTERM);
  if (fault("stop")) raise(SIGSTOP);
  if (fault("hold")) return 1;
  if (c->n_held == c->cap_held) {
    const int cap = c->cap_held ? 2 * c->cap_held : 8;
    struct cli_held *h = realloc(c->held, (size_t)cap * sizeof *h);
    if (!h) return 1;
    c->held = h, c->cap_held = cap;
  }
  struct cli_held *h = &c->held[c->n_held];
  h->tmp = strdup(tmp), h->dest = strdup(dest);
  if (!h->tmp || !h->dest) {
    free(h->tmp), free(h->dest);
    return 1;
  }
  c->n_held++;
  return 0;
}

int cli_has_ext(const char *path, const char *ext) {
  const char *dot = strrchr(path, '.'), *slash = strrchr(path, '/');
  return dot && (!slash || dot > slash) && !strcasecmp(dot + 1, ext);
}

int cli_other_ext(const char *path, const char *ext) {
  const char *dot = strrchr(path, '.'), *slash = strrchr(path, '/');
  return dot && (!slash || dot > slash) && !cli_has_ext(path, ext);
}

void cli_error_clear(void) { first_error[0] = 0; }

void cli_set_begin(cli *c) {
  first_error[0] = 0;
  holder = c;
  c->ctx.commit = hold_cb;
}

/* Renames every held temporary into place, or none: each existing output is
 * first hard-linked to a backup name beside it (which also proves its folder
 * still writable), so renames already made can be undone. */
static int put_in_place(cli *c) {
  const int n = c->n_held;
  char **backup = calloc((size_t)n + 1, sizeof *backup);
  const char *file = NULL;
  int err = backup ? 0 : ENOMEM, done = 0;
  for (int i = 0; i < n && !err; i++) {
    struct cli_held *h = &c->held[i];
    struct stat st;
    if (lstat(h->dest, &st) != 0) continue; /* a new output */
    /* no write bit (root may write anyway): the user meant it kept, as cp
     * without -f would; checked here, after every check of the run (an
     * input made read-only is said to be the input) */
    if (S_ISREG(st.st_mode) && (!(st.st_mode & (S_IWUSR | S_IWGRP | S_IWOTH)) || access(h->dest, W_OK) != 0)) {
      cli_error(c, h->dest, "is read-only: not replaced (make it writable or remove it)");
      err = EACCES, file = NULL;
      break;
    }
    /* a replaced file keeps its mode (a symlink is replaced, its target untouched) */
    if (S_ISREG(st.st_mode) && chmod(h->tmp, st.st_mode & 07777) != 0) err = errno, file = h->dest;
    size_t len = strlen(h->tmp) + 5;
    if (!err && !(backup[i] = malloc(len))) err = ENOMEM;
    if (err) break;
    snprintf(backup[i], len, "%s.old", h->tmp);
    if (link(h->dest, backup[i]) != 0) {
      err = errno, file = h->dest;
      free(backup[i]), backup[i] = NULL;
    }
  }
  for (; done < n && !err; done++)
    if (fault("rename") ? (errno = EIO) : rename(c->held[done].tmp, c->held[done].dest) != 0) {
      err = errno, file = c->held[done].dest;
      break; /* held[done] not renamed */
    }
  if (err) /* undo: the old files back, the new ones gone */
    for (int i = 0; i < n; i++) {
      if (i >= done) unlink(c->held[i].tmp);
      else if (!backup[i]) unlink(c->held[i].dest);
      else if (rename(backup[i], c->held[i].dest) == 0 || (cli_error(c, backup[i], "the old %s", c->held[i].dest), 1))
        free(backup[i]), backup[i] = NULL; /* renamed back, or left for the user */
    }
  for (int i = 0; backup && i < n; i++)
    if (backup[i]) unlink(backup[i]), free(backup[i]);
  free(backup);
  if (err && (file || err != EACCES)) cli_error(c, file, "outputs not put in place, the old ones kept: %s", strerror(err));
  return err != 0;
}

int cli_set_end(cli *c, int failed) {
  c->ctx.commit = NULL;
  holder = NULL;
  /* no signal between the first rename and the last */
  sigset_t block, old;
  sigemptyset(&block);
  sigaddset(&block, SIGINT), sigaddset(&block, SIGTERM), sigaddset(&block, SIGHUP);
  pthread_sigmask(SIG_BLOCK, &block, &old);
  if (!failed) failed = put_in_place(c);
  else
    for (int i = 0; i < c->n_held; i++) unlink(c->held[i].tmp);
  for (int i = 0; i < c->n_held; i++) {
    tmp_told(NULL, c->held[i].tmp, 0);
    free(c->held[i].tmp), free(c->held[i].dest);
  }
  free(c->held);
  c->held = NULL, c->n_held = c->cap_held = 0;
  pthread_sigmask(SIG_SETMASK, &old, NULL);
  return failed != 0;
}

static int progress_cb(void *user, double fraction) {
  cli *c = user;
  if (!c->tty) return 0;
  double t = now();
  if (t - c->last_shown < 0.1 && fraction < 1.0) return 0;
  c->last_shown = t;
  const char *ph = c->phase ? c->phase : "";
  pthread_mutex_lock(&term_lock);
  if (c->task_count > 1)
    fprintf(stderr, "\r\033[K%s: [%d/%d] %s %s%s%3d%%", c->prog, c->task_index, c->task_count,
            c->task ? c->task : "", ph, *ph ? " " : "", (int)(fraction * 100.0));
  else
    fprintf(stderr, "\r\033[K%s: %s %s%s%3d%%", c->prog, c->task ? c->task : "", ph, *ph ? " " : "",
            (int)(fraction * 100.0));
  line_shown = 1;
  pthread_mutex_unlock(&term_lock);
  return 0;
}

void cli_passive_threads(char **argv) {
#if defined(_OPENMP) && defined(__linux__)
  /* GNU OpenMP's threads spin after every parallel region unless
   * OMP_WAIT_POLICY says otherwise, and read it only as the process starts.
   * Pipelines run several tools at once (xargs -P, make -j); there the
   * spinning took as much CPU as the work. So: passive, unless the user
   * chose, set by starting over once with the variable. */
  if (!getenv("OMP_WAIT_POLICY") && setenv("OMP_WAIT_POLICY", "passive", 1) == 0) {
    execv("/proc/self/exe", argv);
    /* not possible here: go on as we are */
  }
#else
  (void)argv;
#endif
}

void cli_init(cli *c, const char *prog, const char *usage) {
  memset(c, 0, sizeof *c);
  c->prog = prog;
  c->usage = usage;
  tk_ctx_init(&c->ctx);
  c->ctx.user = c;
  c->ctx.log = log_cb;
  c->ctx.tmp_file = tmp_told;
  catch_signals();
}

void cli_usage_error(cli *c, const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  fprintf(stderr, "%s: ", c->prog);
  vfprintf(stderr, fmt, ap);
  fprintf(stderr, "\nTry '%s --help'.\n", c->prog);
  va_end(ap);
  exit(CLI_EXIT_USAGE);
}

void cli_error(cli *c, const char *file, const char *fmt, ...) {
  pthread_mutex_lock(&term_lock);
  clear_line();
  va_list ap;
  va_start(ap, fmt);
  char msg[400];
  vsnprintf(msg, sizeof msg, fmt, ap);
  va_end(ap);
  keep_error(file, msg);
  if (file)
    fprintf(stderr, "%s: %s: %s\n", c->prog, file, msg);
  else
    fprintf(stderr, "%s: %s\n", c->prog, msg);
  pthread_mutex_unlock(&term_lock);
}

const char *cli_given(char **argv, const char *name) {
  static _Thread_local char buf[64];
  /* "--opt value": the value is argv[optind - 1]; "--opt=value": the option is */
  const char *a = optind >= 2 && optarg == argv[optind - 1] ? argv[optind - 2] : optind >= 1 ? argv[optind - 1] : NULL;
  if (!a || strncmp(a, "--", 2)) return name;
  const size_t n = strcspn(a, "=");
  if (n >= sizeof buf) return name;
  memcpy(buf, a, n);
  buf[n] = 0;
  return buf;
}

const char *cli_path(cli *c, const char *opt, const char *arg) {
  if (!arg || !*arg) cli_usage_error(c, "%s wants a name, not ''", opt);
  return arg;
}

long cli_int(cli *c, const char *opt, const char *arg, long lo, long hi) {
  char *end;
  errno = 0;
  long v = strtol(arg, &end, 10);
  if (errno || end == arg || *end || v < lo || v > hi)
    cli_usage_error(c, "%s wants a whole number from %ld to %ld, not '%s'", opt, lo, hi, arg);
  return v;
}

void cli_numbers(cli *c, const char *opt, int argc, char **argv, double *out, int n) {
  for (int i = 0; i < n; i++) {
    const char *a = i == 0 ? optarg : optind < argc ? argv[optind++] : NULL;
    char *end;
    out[i] = a ? strtod(a, &end) : 0;
    if (!a || *end || end == a || !isfinite(out[i])) cli_usage_error(c, "%s wants %d numbers", opt, n);
  }
}

int cli_common(cli *c, int opt, const char *arg) {
  switch (opt) {
  case 'h':
    fputs(c->usage, stdout);
    fputs(CLI_COMMON_HELP, stdout);
    exit(CLI_EXIT_OK);
  case 'V':
    printf("%s (texkit) %s\n", c->prog, tk_version());
    exit(CLI_EXIT_OK);
  case 'q': c->quiet = 1; return 1;
  case 'v': c->verbose++; return 1;
  case 'j': c->threads = (int)cli_int(c, "-j", arg, 0, 1024); return 1;
  case CLI_OPT_LENIENT: c->lenient = 1; return 1;
  case CLI_OPT_MAX_PIXELS: {
    char *end;
    errno = 0;
    unsigned long long v = strtoull(arg, &end, 10);
    if (errno || end == arg || *end || v < 1 || *arg == '-')
      cli_usage_error(c, "--max-pixels wants a whole number of pixels from 1, not '%s'", arg);
    c->max_pixels = v;
    return 1;
  }
  case '?': /* getopt_long has said what was wrong */
    fprintf(stderr, "Try '%s --help'.\n", c->prog);
    exit(CLI_EXIT_USAGE);
  default: return 0;
  }
}

void cli_ready(cli *c) {
  c->ctx.threads = c->threads;
  c->ctx.lenient = c->lenient;
  if (c->max_pixels) c->ctx.max_pixels = c->max_pixels;
  c->ctx.log_level = c->quiet ? TK_LOG_ERROR : c->verbose ? TK_LOG_DEBUG : TK_LOG_WARNING;
  c->tty = !c->quiet && isatty(STDERR_FILENO);
  if (c->tty) c->ctx.progress = progress_cb;
}

void cli_worker_init(cli *w, const cli *c, int threads) {
  *w = *c;
  w->tty = 0; /* workers show no progress line; the main one counts */
  w->ctx.progress = NULL;
  w->ctx.user = w;
  w->ctx.threads = threads;
  w->held = NULL, w->n_held = w->cap_held = 0; /* its own set */
}

void cli_count(cli *c, int done, int total) {
  if (!c->tty) return;
  pthread_mutex_lock(&term_lock);
  fprintf(stderr, "\r\033[K%s: %d of %d done", c->prog, done, total);
  line_shown = 1;
  pthread_mutex_unlock(&term_lock);
}

void cli_task(cli *c, const char *name, int index, int count) {
  c->task = name;
  c->task_index = index;
  c->task_count = count;
  c->last_shown = 0;
  if (c->tty) progress_cb(c, 0.0);
}

void cli_phase(cli *c, const char *phase) {
  c->phase = phase;
  c->last_shown = 0;
}

void cli_done(cli *c) {
  pthread_mutex_lock(&term_lock);
  clear_line();
  pthread_mutex_unlock(&term_lock);
  c->phase = NULL;
}

tk_format cli_format(cli *c, const char *opt, const char *arg) {
  static const char *names[] = {"u8", "u16", "f16", "f32"};
  for (int i = 0; i < 4; i++)
    if (!strcmp(arg, names[i])) return (tk_format)(TK_FORMAT_U8 + i);
  cli_usage_error(c, "%s wants u8, u16, f16 or f32, not '%s'", opt, arg);
  return TK_FORMAT_NONE;
}

char *cli_out_path(const char *dir, const char *input, const char *suffix) {
  const char *base = strrchr(input, '/');
  base = base ? base + 1 : input;
  const char *dot = strrchr(base, '.');
  size_t n = dot ? (size_t)(dot - base) : strlen(base);
  size_t len = strlen(dir) + n + strlen(suffix) + 3;
  char *p = malloc(len);
  if (p) snprintf(p, len, "%s/%.*s%s", dir, (int)n, base, suffix);
  return p;
}

int cli_make_dir(cli *c, const char *dir) {
  struct stat st;
  if (stat(dir, &st) == 0 || mkdir(dir, 0777) == 0) return 0;
  cli_error(c, dir, "cannot create the folder: %s", strerror(errno));
  return 1;
}

/* ---- inputs and outputs -------------------------------------------------- */

int cli_check_input(cli *c, const char *path) {
  struct stat st;
  if (stat(path, &st) != 0) {
    cli_error(c, path, "%s", strerror(errno));
    return 1;
  }
  if (S_ISDIR(st.st_mode)) {
    cli_error(c, path, "is a folder, not a file");
    return 1;
  }
  if (!S_ISREG(st.st_mode)) { /* a FIFO or a device would block or never end */
    cli_error(c, path, "not a regular file");
    return 1;
  }
  return 0;
}

/* What makes two names the same file, as a key that sorts: an existing
 * file, its device and inode (whatever the name: symlinks, hard links, ./,
 * case variants where the file system folds case); a file still to be made,
 * its folder's device and inode and its name in it; else the name itself. */
typedef struct file_key {
  int kind; /* 0 exists, 1 to be made in a known folder, 2 neither */
  dev_t dev;
  ino_t ino;
  const char *name; /* kind 1: the name in its folder; kind 2: the path */
  const char *path, *owner; /* owner: the input an output is made from, or NULL */
  int output, regular;
} file_key;

static file_key key_of(const char *path, int output) {
  file_key k = {.kind = 2, .name = path, .path = path, .output = output};
  struct stat st;
  if (stat(path, &st) == 0) {
    k.kind = 0, k.dev = st.st_dev, k.ino = st.st_ino, k.name = "";
    k.regular = S_ISREG(st.st_mode);
    return k;
  }
  const char *slash = strrchr(path, '/');
  char dir[4096];
  size_t n = slash ? (size_t)(slash - path) : 0;
  if (n >= sizeof dir) return k;
  if (!slash) strcpy(dir, ".");
  else if (n == 0) strcpy(dir, "/");
  else memcpy(dir, path, n), dir[n] = 0;
  if (stat(dir, &st) == 0) k.kind = 1, k.dev = st.st_dev, k.ino = st.st_ino, k.name = slash ? slash + 1 : path;
  return k;
}

static int key_cmp(const void *pa, const void *pb) {
  const file_key *a = pa, *b = pb;
  if (a->kind != b->kind) return a->kind < b->kind ? -1 : 1;
  if (a->dev != b->dev) return a->dev < b->dev ? -1 : 1;
  if (a->ino != b->ino) return a->ino < b->ino ? -1 : 1;
  int c = strcmp(a->name, b->name);
  if (c) return c;
  return a->output - b->output; /* inputs first in a group */
}

static int same_key(const file_key *a, const file_key *b) {
  return a->kind == b->kind && a->dev == b->dev && a->ino == b->ino && !strcmp(a->name, b->name);
}

int cli_check_outputs(cli *c, const char *const *inputs, int n_in, const char *const *outputs,
                      const char *const *owners, int n_out) {
  file_key *k = malloc(((size_t)n_in + (size_t)n_out + 1) * sizeof *k);
  if (!k) {
    cli_error(c, NULL, "out of memory");
    return 1;
  }
  size_t n = 0;
  for (int i = 0; i < n_in; i++)
    if (inputs[i]) k[n++] = key_of(inputs[i], 0);
  int bad = 0;
  for (int j = 0; j < n_out && !bad; j++) {
    if (!outputs[j]) continue;
    k[n] = key_of(outputs[j], 1);
    k[n].owner = owners ? owners[j] : NULL;
    if (k[n].kind == 0 && !k[n].regular) {
      cli_error(c, outputs[j], "not a regular file"); /* a FIFO would block, a device never end */
      bad = 1;
    } else if (k[n].kind == 2) { /* refused now, not after the outputs before it were written */
      cli_error(c, outputs[j], "its folder does not exist");
      bad = 1;
    }
    n++;
  }
  /* sorted, the names of one file are neighbours, inputs first */
  qsort(k, n, sizeof *k, key_cmp);
  for (size_t i = 1; i < n && !bad; i++) {
    if (!k[i].output || !same_key(&k[i - 1], &k[i])) continue;
    if (!k[i - 1].output) cli_error(c, k[i].path, "would overwrite the input %s", k[i - 1].path);
    else if (k[i - 1].owner && k[i].owner && strcmp(k[i - 1].owner, k[i].owner))
      cli_error(c, k[i].path, "both %s and %s would write it", k[i - 1].owner, k[i].owner);
    else cli_error(c, k[i].path, "written twice in one run (also as %s)", k[i - 1].path);
    bad = 1;
  }
  free(k);
  return bad;
}

int cli_check_mesh_outputs(cli *c, const char *in, const tk_mesh *m, const char *const *outputs, int n_out) {
  enum { MAPS = 0
#define TK_COUNT_MAP_(field, key, alias1, alias2) +1
                TK_MATERIAL_MAPS(TK_COUNT_MAP_)
#undef TK_COUNT_MAP_
  };
  const char **files = calloc(2 + (size_t)m->num_materials * MAPS, sizeof *files);
  if (!files) return cli_error(c, in, "out of memory"), 1;
  int n = 0;
  files[n++] = in;
  files[n++] = m->mtllib;
  for (int32_t i = 0; i < m->num_materials; i++) {
#define TK_LIST_MAP_(field, key, alias1, alias2) files[n++] = m->materials[i].field;
    TK_MATERIAL_MAPS(TK_LIST_MAP_)
#undef TK_LIST_MAP_
  }
  const char **owners = calloc((size_t)n_out + 1, sizeof *owners);
  for (int j = 0; owners && j < n_out; j++) owners[j] = in;
  const int bad = cli_check_outputs(c, files, n, outputs, owners, n_out);
  free(files), free(owners);
  return bad;
}

/* ---- JSON ------------------------------------------------------------------- */

/* The length of the valid UTF-8 sequence at s (1-4), or 0. */
static int utf8_length(const unsigned char *s) {
  if (s[0] < 0x80) return 1;
  int n = s[0] >= 0xc2 && s[0] <= 0xdf ? 2 : (s[0] & 0xf0) == 0xe0 ? 3 : s[0] >= 0xf0 && s[0] <= 0xf4 ? 4 : 0;
  for (int i = 1; i < n; i++)
    if ((s[i] & 0xc0) != 0x80) return 0;
  if (n == 3 && ((s[0] == 0xe0 && s[1] < 0xa0) || (s[0] == 0xed && s[1] >= 0xa0))) return 0; /* overlong, surrogate */
  if (n == 4 && ((s[0] == 0xf0 && s[1] < 0x90) || (s[0] == 0xf4 && s[1] >= 0x90))) return 0; /* overlong, > U+10FFFF */
  return n;
}

void cli_json_str(const char *str) {
  const unsigned char *s = (const unsigned char *)str;
  putchar('"');
  while (*s) {
    int n = utf8_length(s);
    if (*s == '"' || *s == '\\') printf("\\%c", *s);
    else if (*s < 0x20 || *s == 0x7f) printf("\\u%04x", *s);
    else if (n) fwrite(s, 1, (size_t)n, stdout);
    else printf("\\udc%02x", *s); /* a byte that is not UTF-8, as Python's surrogateescape keeps it */
    s += n ? n : 1;
  }
  putchar('"');
}

void cli_json_field(const char *before, const char *key, const char *value) {
  printf("%s\"%s\":", before, key);
  cli_json_str(value);
}

int cli_batch_input(cli *c, cli_batch *b, const char *path) {
  if (cli_check_input(c, path)) return 1;
  if (b->n_in == b->cap_in) {
    const int cap = b->cap_in ? 2 * b->cap_in : 16;
    const char **in = realloc(b->in, (size_t)cap * sizeof *in);
    if (!in) return 1;
    b->in = in, b->cap_in = cap;
  }
  if (!(b->in[b->n_in] = strdup(path))) return 1;
  b->n_in++;
  return 0;
}

int cli_batch_output(cli_batch *b, const char *path, const char *owner) {
  if (!path) return 0;
  if (b->n_out == b->cap_out) {
    const int cap = b->cap_out ? 2 * b->cap_out : 16;
    char **out = realloc(b->out, (size_t)cap * sizeof *out);
    if (out) b->out = out;
    const char **own = out ? realloc(b->owner, (size_t)cap * sizeof *own) : NULL;
    if (!own) return 1;
    b->owner = own, b->cap_out = cap;
  }
  if (!(b->out[b->n_out] = strdup(path))) return 1;
  b->owner[b->n_out++] = owner;
  return 0;
}

int cli_batch_check(cli *c, const cli_batch *b) {
  return cli_check_outputs(c, b->in, b->n_in, (const char *const *)b->out, b->owner, b->n_out);
}

void cli_batch_free(cli_batch *b) {
  for (int i = 0; i < b->n_out; i++) free(b->out[i]);
  for (int i = 0; i < b->n_in; i++) free((char *)b->in[i]);
  free(b->out), free(b->owner), free(b->in);
  memset(b, 0, sizeof *b);
}

void cli_say_failed(cli *c, const char *in, const char *out) {
  cli_out_begin(c);
  cli_json_field("{", "input", in);
  if (out) cli_json_field(",", "output", out);
  cli_json_field(",", "error", first_error[0] ? first_error : "failed");
  printf("}\n");
  cli_out_end(c);
}

void cli_say_up_to_date(cli *c, const char *in, const char *out, int json) {
  cli_out_begin(c);
  if (json) {
    cli_json_field("{", "input", in);
    cli_json_field(",", "output", out);
    printf(",\"skipped\":\"up to date\"}\n");
  } else if (!c->quiet) {
    printf("%s: up to date (%s)\n", in, out);
  }
  cli_out_end(c);
}

int cli_run_batch(cli *c, char *const *inputs, int n, const cli_job *job) {
  cli_batch b = {0};
  char **out = calloc((size_t)n, sizeof *out);
  int failed = 0, refused = !out;
  for (int i = 0; i < n && !refused; i++) {
    cli_error_clear();
    const int r = job->plan(c, &b, inputs[i], &out[i], job->user);
    failed += r == CLI_PLAN_SKIP;
    if (r == CLI_PLAN_SKIP && job->json) cli_say_failed(c, inputs[i], NULL);
    refused = r == CLI_PLAN_REFUSE || (r == CLI_PLAN_OK && !out[i]);
  }
  for (int i = 0; i < n && !refused && job->sides; i++)
    if (out[i]) refused = job->sides(c, &b, inputs[i], out[i], job->user) != CLI_PLAN_OK;
  if (!refused) refused = cli_batch_check(c, &b);
  for (int i = 0; i < n && !refused; i++) {
    if (!out[i]) continue;
    const char *in = inputs[i];
    if (job->update && job->signature && uptodate_check(&c->ctx, &in, 1, out[i], job->signature)) {
      cli_say_up_to_date(c, in, out[i], job->json);
      continue;
    }
    cli_task(c, inputs[i], i + 1, n);
    cli_files(c, inputs[i], out[i]);
    cli_set_begin(c);
    const int bad = cli_set_end(c, job->run(c, inputs[i], out[i], job->user) != 0);
    if (bad && job->json) cli_say_failed(c, inputs[i], out[i]);
    failed += bad;
    cli_files(c, NULL, NULL);
    cli_done(c);
  }
  for (int i = 0; out && i < n; i++) free(out[i]);
  free(out);
  cli_batch_free(&b);
  if (refused) return CLI_EXIT_FAIL;
  if (failed && n > 1) cli_error(c, NULL, "%d of %d inputs failed", failed, n);
  return failed ? CLI_EXIT_FAIL : CLI_EXIT_OK;
}

int cli_env_layout_by_shape(const tk_image *p) {
  const int64_t w = p->width, h = p->height;
  if (w == 2 * h) return TK_ENV_LATLONG;
  if (h == 6 * w) return TK_ENV_CUBE;
  if (w == 6 * h) return TK_ENV_STRIP;
  if (3 * w == 4 * h) return TK_ENV_HCROSS;
  if (4 * w == 3 * h) return TK_ENV_VCROSS;
  return -1;
}
