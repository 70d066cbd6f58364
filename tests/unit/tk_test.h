/* A small test harness: TEST(name) defines a case; the executable runs the
 * case named on its command line (CTest runs one process per case), or all
 * of them without arguments. CHECK macros print both sides on failure. */
#ifndef TK_TEST_H
#define TK_TEST_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "texkit/base.h"

typedef struct tk_test_case {
  const char *name;
  void (*fn)(void);
} tk_test_case;

static int tk_test_failures;
static int tk_test_skipped; /* set by SKIP_UNLESS in the running case */
static tk_test_case tk_test_cases[256];
static size_t tk_test_count;

/* Defines a case and registers it before main runs (CMake reads the same
 * TEST(name) lines to make one CTest per case). */
#define TEST(case_)                                                            \
  static void test_##case_(void);                                              \
  __attribute__((constructor)) static void register_##case_(void) {           \
    tk_test_cases[tk_test_count].name = #case_;                                \
    tk_test_cases[tk_test_count++].fn = test_##case_;                          \
  }                                                                            \
  static void test_##case_(void)

#define CHECK(cond)                                                           \
  do {                                                                        \
    if (!(cond)) {                                                            \
      fprintf(stderr, "%s:%d: CHECK(%s) failed\n", __FILE__, __LINE__, #cond); \
      tk_test_failures++;                                                     \
    }                                                                         \
  } while (0)

#define CHECK_INT(a, b)                                                          \
  do {                                                                           \
    long long a_ = (long long)(a), b_ = (long long)(b);                          \
    if (a_ != b_) {                                                              \
      fprintf(stderr, "%s:%d: %s == %s failed: %lld vs %lld\n", __FILE__, __LINE__, \
              #a, #b, a_, b_);                                                   \
      tk_test_failures++;                                                        \
    }                                                                            \
  } while (0)

#define CHECK_NEAR(a, b, tol)                                                        \
  do {                                                                               \
    double a_ = (double)(a), b_ = (double)(b);                                       \
    if (!(fabs(a_ - b_) <= (tol))) {                                                 \
      fprintf(stderr, "%s:%d: %s ~ %s failed: %.9g vs %.9g (tolerance %g)\n", __FILE__, \
              __LINE__, #a, #b, a_, b_, (double)(tol));                              \
      tk_test_failures++;                                                            \
    }                                                                                \
  } while (0)

#define CHECK_STATUS(call, want)                                                    \
  do {                                                                              \
    tk_status s_ = (call);                                                          \
    if (s_ != (want)) {                                                             \
      fprintf(stderr, "%s:%d: %s returned %s, expected %s\n", __FILE__, __LINE__, #call, \
              tk_status_name(s_), tk_status_name(want));                            \
      tk_test_failures++;                                                           \
    }                                                                               \
  } while (0)

#define CHECK_OK(call) CHECK_STATUS(call, TK_OK)

/* Skips the rest of a case that cannot apply to this build (exit code 77,
 * which CTest reports as skipped, never as passed). */
#define SKIP_UNLESS(cond, why)                                                 \
  do {                                                                         \
    if (!(cond)) {                                                             \
      fprintf(stderr, "skipped: %s\n", why);                                   \
      tk_test_skipped = 1;                                                     \
      return;                                                                  \
    }                                                                          \
  } while (0)

static int tk_test_main(int argc, char **argv, const tk_test_case *cases, size_t n) {
  int ran = 0, skipped = 0;
  for (size_t i = 0; i < n; i++) {
    if (argc > 1 && strcmp(argv[1], cases[i].name) != 0) continue;
    int before = tk_test_failures;
    tk_test_skipped = 0;
    cases[i].fn();
    ran++;
    skipped += tk_test_skipped;
    fprintf(stderr, "%s: %s\n", cases[i].name,
            tk_test_failures != before ? "FAILED" : tk_test_skipped ? "skipped" : "ok");
  }
  if (!tk_test_failures && ran && skipped == ran) return 77;
  if (!ran) {
    fprintf(stderr, "no test case named '%s'\n", argc > 1 ? argv[1] : "");
    return 2;
  }
  return tk_test_failures ? 1 : 0;
}

#define TEST_MAIN()                                                            \
  int main(int argc, char **argv) {                                            \
    return tk_test_main(argc, argv, tk_test_cases, tk_test_count);             \
  }

/* Collects log lines so tests can check what the library said. */
typedef struct tk_test_log {
  char text[8192];
  int errors, warnings;
} tk_test_log;

static void tk_test_log_cb(void *user, tk_log_level level, const char *msg) {
  tk_test_log *l = (tk_test_log *)user;
  if (level == TK_LOG_ERROR) l->errors++;
  if (level == TK_LOG_WARNING) l->warnings++;
  size_t n = strlen(l->text);
  snprintf(l->text + n, sizeof l->text - n, "%s\n", msg);
}

/* A context whose log lines go to *log. */
static inline tk_ctx tk_test_ctx(tk_test_log *log) {
  tk_ctx c;
  tk_ctx_init(&c);
  c.log = tk_test_log_cb;
  c.user = log;
  return c;
}

/* Writes n bytes to path (a test fixture); a CHECK fails when it cannot. */
static inline void tk_test_write(const char *path, const void *data, size_t n) {
  FILE *f = fopen(path, "wb");
  CHECK(f != NULL);
  if (!f) return;
  fwrite(data, 1, n, f);
  fclose(f);
}

#endif
