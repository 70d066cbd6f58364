/* Shared code of the texkit tools. */
#define _POSIX_C_SOURCE 200809L
#include "cli.h"

#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

double cli_now(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec + (double)t.tv_nsec * 1e-9;
}
#define now cli_now

static void clear_line(cli *c) {
  if (c->line_shown) {
    fputs("\r\033[K", stderr);
    c->line_shown = 0;
  }
}

static void log_cb(void *user, tk_log_level level, const char *msg) {
  cli *c = user;
  clear_line(c);
  fprintf(stderr, "%s: %s%s\n", c->prog, level == TK_LOG_WARNING ? "warning: " : "", msg);
}

static int progress_cb(void *user, double fraction) {
  cli *c = user;
  if (!c->tty) return 0;
  double t = now();
  if (t - c->last_shown < 0.1 && fraction < 1.0) return 0;
  c->last_shown = t;
  const char *ph = c->phase ? c->phase : "";
  if (c->task_count > 1)
    fprintf(stderr, "\r\033[K%s: [%d/%d] %s %s%s%3d%%", c->prog, c->task_index, c->task_count,
            c->task ? c->task : "", ph, *ph ? " " : "", (int)(fraction * 100.0));
  else
    fprintf(stderr, "\r\033[K%s: %s %s%s%3d%%", c->prog, c->task ? c->task : "", ph, *ph ? " " : "",
            (int)(fraction * 100.0));
  c->line_shown = 1;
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
  clear_line(c);
  va_list ap;
  va_start(ap, fmt);
  if (file)
    fprintf(stderr, "%s: %s: ", c->prog, file);
  else
    fprintf(stderr, "%s: ", c->prog);
  vfprintf(stderr, fmt, ap);
  fputc('\n', stderr);
  va_end(ap);
}

long cli_int(cli *c, const char *opt, const char *arg, long lo, long hi) {
  char *end;
  errno = 0;
  long v = strtol(arg, &end, 10);
  if (errno || end == arg || *end || v < lo || v > hi)
    cli_usage_error(c, "%s wants a whole number from %ld to %ld, not '%s'", opt, lo, hi, arg);
  return v;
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
  case '?': /* getopt_long has said what was wrong */
    fprintf(stderr, "Try '%s --help'.\n", c->prog);
    exit(CLI_EXIT_USAGE);
  default: return 0;
  }
}

void cli_ready(cli *c) {
  c->ctx.threads = c->threads;
  c->ctx.log_level = c->quiet ? TK_LOG_ERROR : c->verbose ? TK_LOG_DEBUG : TK_LOG_WARNING;
  c->tty = !c->quiet && isatty(STDERR_FILENO);
  if (c->tty) c->ctx.progress = progress_cb;
}

void cli_worker_init(cli *w, const cli *c, int threads) {
  *w = *c;
  w->tty = 0; /* workers show no progress line; the main one counts */
  w->line_shown = 0;
  w->ctx.progress = NULL;
  w->ctx.user = w;
  w->ctx.threads = threads;
}

void cli_count(cli *c, int done, int total) {
  if (!c->tty) return;
  fprintf(stderr, "\r\033[K%s: %d of %d done", c->prog, done, total);
  c->line_shown = 1;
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
  clear_line(c);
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
