/* Timing helpers for the benchmarks: best-of-N wall time, a memcpy floor. */
#ifndef TK_BENCH_UTIL_H
#define TK_BENCH_UTIL_H
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static double bench_now(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec + (double)t.tv_nsec * 1e-9;
}

/* Best of `reps` runs of the statement, in seconds. */
#define BENCH_BEST(reps, out, stmt)                                            \
  do {                                                                         \
    double best_ = 1e30;                                                       \
    for (int r_ = 0; r_ < (reps); r_++) {                                      \
      double t0_ = bench_now();                                                \
      stmt;                                                                    \
      double t_ = bench_now() - t0_;                                           \
      if (t_ < best_) best_ = t_;                                              \
    }                                                                          \
    (out) = best_;                                                             \
  } while (0)

/* The memory-bandwidth floor: copying `bytes` once (read + write), best of 5. */
static double bench_memcpy_floor(size_t bytes) {
  char *a = malloc(bytes), *b = malloc(bytes);
  if (!a || !b) return 0;
  memset(a, 1, bytes);
  memset(b, 2, bytes);
  double t;
  BENCH_BEST(5, t, memcpy(b, a, bytes));
  volatile char sink = b[bytes / 2];
  (void)sink;
  free(a);
  free(b);
  return t;
}
#endif
