/* Shared code of the texkit tools: options, messages, progress, exit codes.
 *
 * Messages: "tool: FILE: what went wrong" on stderr. Exit codes: 0 ok,
 * 1 failure, 2 usage. Progress: a line on stderr that rewrites itself, only
 * when stderr is a terminal and -q is not given. */
#ifndef TEXKIT_CLI_H
#define TEXKIT_CLI_H

#include "texkit/texkit.h"

#include <getopt.h>

#define CLI_EXIT_OK 0
#define CLI_EXIT_FAIL 1
#define CLI_EXIT_USAGE 2

/* getopt_long entries and short letters every tool accepts. */
#define CLI_SHORT_OPTS "hVqvj:"
enum { CLI_OPT_MAX_PIXELS = 0x1000, CLI_OPT_LENIENT }; /* above every tool's own */
#define CLI_LONG_OPTS                                                          \
  {"help", no_argument, 0, 'h'}, {"version", no_argument, 0, 'V'},             \
      {"quiet", no_argument, 0, 'q'}, {"verbose", no_argument, 0, 'v'},        \
      {"threads", required_argument, 0, 'j'},                                  \
      {"max-pixels", required_argument, 0, CLI_OPT_MAX_PIXELS},                \
      {"lenient", no_argument, 0, CLI_OPT_LENIENT}

#define CLI_COMMON_HELP                                                        \
  "  -j, --threads N  threads (default: all cores); several inputs run that many at a time\n"                   \
  "      --max-pixels N  refuse images of more than N pixels before reading them\n" \
  "                   (default 268435456 = 2^28)\n"                                \
  "      --lenient    read truncated or corrupt inputs with a warning (default: an error)\n" \
  "  -q, --quiet      no progress, no warnings\n"                              \
  "  -v, --verbose    more detail\n"                                           \
  "  -h, --help       this help\n"                                             \
  "  -V, --version    the version\n"

typedef struct cli {
  const char *prog;     /* tool name for messages */
  const char *usage;    /* the help text printed by -h */
  int quiet, verbose, threads;
  int lenient;          /* --lenient */
  unsigned long long max_pixels; /* --max-pixels, 0: the library's default */
  int tty;              /* progress shown */
  tk_ctx ctx;           /* logs "prog: message", progress through cli */
  const char *input, *output; /* the files being worked on, named in messages that do not name them */
  const char *task;     /* what the progress line names */
  const char *phase;    /* and what is happening to it ("reading"), or NULL */
  int task_index, task_count;
  double last_shown;    /* seconds, to redraw at most 10 times a second */
  struct cli_held *held; /* between cli_set_begin and cli_set_end: the outputs
                            written, held as temporaries */
  int n_held, cap_held;
} cli;

/* First thing in main: makes OpenMP's idle threads sleep instead of spin
 * (OMP_WAIT_POLICY=passive, unless set) by starting the tool over once. */
void cli_passive_threads(char **argv);
void cli_init(cli *c, const char *prog, const char *usage);
/* A copy of c for a thread working on one file among several: its own
 * context (logs as c does, no progress line), `threads` threads. */
void cli_worker_init(cli *w, const cli *c, int threads);
/* On a terminal: "prog: 3 of 10 done" (call with the count held). */
void cli_count(cli *c, int done, int total);
/* Handles the common options; returns 1 when opt was one of them, exits on
 * -h / -V / a bad value. */
int cli_common(cli *c, int opt, const char *arg);
/* After option parsing: applies -q/-v/-j to the context. */
void cli_ready(cli *c);
/* "prog: msg" and exit 2, with a hint to --help. */
void cli_usage_error(cli *c, const char *fmt, ...) TK_PRINTF(2, 3);
/* "prog: FILE: msg" (FILE may be NULL). */
void cli_error(cli *c, const char *file, const char *fmt, ...) TK_PRINTF(3, 4);
/* Names the current task for the progress line ("[2/7] wood.png"). */
void cli_task(cli *c, const char *name, int index, int count);
/* The input and output being worked on (either may be NULL): a library
 * message that names neither (a stage's "mip: ...", "a buffer of N bytes is
 * over the limit") is shown as "prog: INPUT: message". */
void cli_files(cli *c, const char *input, const char *output);
/* Names the step of the current task ("reading", "filtering", "writing"). */
void cli_phase(cli *c, const char *phase);
/* An input's outputs are put in place all together or not at all: between
 * these two every file the library writes stays a temporary beside its
 * output (ctx.commit); cli_set_end(c, 0) then renames them all into place
 * with signals held off, each replaced file keeping its mode (a read-only
 * one is refused, all kept), and undoes
 * the renames already made when one fails; cli_set_end(c, failed != 0)
 * removes them, leaving the old outputs whole. Returns 1 when the input
 * failed or its outputs could not be put in place (said). */
void cli_set_begin(cli *c);
int cli_set_end(cli *c, int failed);
/* Seconds on a monotonic clock (for the timings tools report). */
double cli_now(void);
/* Clears the progress line. */
void cli_done(cli *c);
/* Parses u8, u16, f16 or f32 for option opt, or exits with a usage error. */
tk_format cli_format(cli *c, const char *opt, const char *arg);
/* DIR/BASE + suffix, BASE the input's file name without its extension
 * ("out/wood" + ".tx"); malloc'd, NULL when out of memory. */
char *cli_out_path(const char *dir, const char *input, const char *suffix);
/* Makes the output folder when it does not exist; 1 on failure (said). */
int cli_make_dir(cli *c, const char *dir);
/* The option as the user gave it, during getopt_long: "--strength" for
 * --strength 2 or --strength=2, an alias included (for messages that must
 * name the option typed); `name` when it cannot tell. */
const char *cli_given(char **argv, const char *name);
/* A file or folder name given to option opt (-o, --out-dir...), or a usage
 * error (exit 2) when it is empty. */
const char *cli_path(cli *c, const char *opt, const char *arg);
/* Parses an integer option value in [lo, hi] or exits with a usage error. */
long cli_int(cli *c, const char *opt, const char *arg, long lo, long hi);
/* Reads n finite numbers for option `opt` (during getopt_long): its argument
 * and the n - 1 words after it, or exits with a usage error. */
void cli_numbers(cli *c, const char *opt, int argc, char **argv, double *out, int n);

/* Prints to stdout between these two (the summary, the JSON lines) with the
 * progress line cleared first and no other thread printing meanwhile. */
void cli_out_begin(cli *c);
void cli_out_end(cli *c);
/* A JSON string on stdout: '"', '\\' and control characters escaped, bytes
 * that are not UTF-8 as \udcXX (as Python's surrogateescape reads them). */
void cli_json_str(const char *s);
/* `before` (a "{" or ","), then "key": and value as a JSON string. */
void cli_json_field(const char *before, const char *key, const char *value);

/* Refuses an input that does not exist or is not a regular file (a folder,
 * a FIFO, a device: "not a regular file"); 1 on failure (said). */
int cli_check_input(cli *c, const char *path);
/* Refuses, before anything is written: an output that is the same file as
 * an input (by device and inode: symlinks, hard links, ./ and case variants
 * included), an existing output that is not a regular file (a FIFO would
 * block), an output whose folder does not exist, and two outputs that are
 * the same file; owners[j] (or NULL) is
 * the input outputs[j] is made from, for the message. NULL entries are
 * skipped. 1 when refused (said, naming the output). */
int cli_check_outputs(cli *c, const char *const *inputs, int n_in, const char *const *outputs,
                      const char *const *owners, int n_out);

/* cli_check_outputs with the files a mesh was read from as the inputs: the
 * mesh `in`, its MTL (m->mtllib) and every map its materials name. */
int cli_check_mesh_outputs(cli *c, const char *in, const tk_mesh *m, const char *const *outputs, int n_out);

/* A batch's plan, checked before anything is written: every input
 * (cli_check_input) and every output each will make (the main one, side
 * files, one per face or level), then cli_check_outputs over them all. */
typedef struct cli_batch {
  const char **in;
  int n_in, cap_in;
  char **out;
  const char **owner;
  int n_out, cap_out;
} cli_batch;
/* Adds an input (copied); 1 (said) when it is refused: skip it. */
int cli_batch_input(cli *c, cli_batch *b, const char *path);
/* Adds an output of `owner` (copied; NULL path: nothing); 1 when out of memory. */
int cli_batch_output(cli_batch *b, const char *path, const char *owner);
/* The outputs against the inputs and each other; 1 when refused (said). */
int cli_batch_check(cli *c, const cli_batch *b);
void cli_batch_free(cli_batch *b);

/* --json: the line of an input that failed ({"input", "output" when known,
 * "error": the first error since its cli_set_begin}). */
void cli_say_failed(cli *c, const char *in, const char *out);
/* Whether a file name's extension is ext (no dot, any case). */
int cli_has_ext(const char *path, const char *ext);
/* Whether a file name has an extension, and another than ext. */
int cli_other_ext(const char *path, const char *ext);
/* Forgets the first error (cli_set_begin does it too). */
void cli_error_clear(void);

/* One output (and side files) an input: the batch is planned and checked
 * before anything is written, then each input runs in turn between
 * cli_task and cli_done, its names in the messages.
 *  plan  adds the input(s) of `in` (cli_batch_input) and returns its main
 *        output in *out (malloc'd) with the outputs it makes (cli_batch_output):
 *        CLI_PLAN_OK, CLI_PLAN_SKIP (an input refused, said: a failure, the
 *        others go on) or CLI_PLAN_REFUSE (nothing is written: out of memory);
 *  sides optional, a second pass over the planned inputs (outputs written
 *        beside the main one, checked after every main output);
 *  run   makes `out` from `in`: 0, or 1 when it failed (said).
 * Returns the exit status ("N of M inputs failed" when some did). */
enum { CLI_PLAN_OK = 0, CLI_PLAN_SKIP = 1, CLI_PLAN_REFUSE = 2 };
typedef struct cli_job {
  int (*plan)(cli *c, cli_batch *b, const char *in, char **out, void *user);
  int (*sides)(cli *c, cli_batch *b, const char *in, const char *out, void *user);
  int (*run)(cli *c, const char *in, const char *out, void *user);
  void *user;
  /* -u: an output up to date for its input and these options (uptodate.h;
   * the tool records them in what it writes) is skipped and said so */
  int update, json;
  const char *signature;
} cli_job;
/* "IN: up to date (OUT)", or its JSON line: what -u says of a skipped output. */
void cli_say_up_to_date(cli *c, const char *in, const char *out, int json);
int cli_run_batch(cli *c, char *const *inputs, int n, const cli_job *job);

/* The environment layout (env.h) a picture's shape says (2:1 lat-long,
 * 1:6 cube, 6:1 strip, 4:3 and 3:4 crosses), or -1 (a square one may be
 * a sphere or an octahedral map). envbake and texpreview. */
int cli_env_layout_by_shape(const tk_image *p);

#endif
