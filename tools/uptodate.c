/* The up-to-date check of every tool's -u (the rule is in uptodate.h). */
#define _POSIX_C_SOURCE 200809L
#include "uptodate.h"

#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>

void uptodate_stamp(const char *options, char *buf, size_t size) {
  uint64_t h = 0xcbf29ce484222325ull; /* FNV-1a, 64 bits: a fingerprint, not security */
  for (const unsigned char *p = (const unsigned char *)(options ? options : ""); *p; p++)
    h = (h ^ *p) * 0x100000001b3ull;
  snprintf(buf, size, " [options %016llx]", (unsigned long long)h);
}

static int newer_or_same(const struct stat *a, const struct stat *b) {
  return a->st_mtim.tv_sec > b->st_mtim.tv_sec ||
         (a->st_mtim.tv_sec == b->st_mtim.tv_sec && a->st_mtim.tv_nsec >= b->st_mtim.tv_nsec);
}

int uptodate_check(const tk_ctx *ctx, const char *const *inputs, int num_inputs, const char *output,
                   const char *options) {
  struct stat so, si;
  if (stat(output, &so)) return 0;
  for (int i = 0; i < num_inputs; i++)
    if (stat(inputs[i], &si) || !newer_or_same(&so, &si)) return 0;
  tk_ctx quiet;
  if (ctx) quiet = *ctx;
  else tk_ctx_init(&quiet);
  quiet.log = tk_log_discard;
  char sw[4096], stamp[40];
  if (tk_image_read_attribute(&quiet, output, "Software", sw, sizeof sw)) return 0;
  uptodate_stamp(options, stamp, sizeof stamp);
  const size_t n = strlen(sw), m = strlen(stamp);
  return n >= m && !strcmp(sw + n - m, stamp);
}
