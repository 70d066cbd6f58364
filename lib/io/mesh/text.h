/* Small text helpers for the line-based parsers (OBJ, MTL). Not installed. */
#ifndef TEXKIT_TEXT_H
#define TEXKIT_TEXT_H

#include "internal_io.h"

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* A growable array through the context's allocator. */
typedef struct tk__vec {
  void *data;
  size_t count, cap, elem;
} tk__vec;

/* Room for `more` elements; returns a pointer to the first new one (the
 * count grows by `more`), or NULL when out of memory or over the limits. */
TK_INTERNAL void *tk__vec_push(const tk_ctx *ctx, tk__vec *v, size_t more);
TK_INTERNAL void tk__vec_free(const tk_ctx *ctx, tk__vec *v);

/* Turns UTF-16 text (with a BOM, or with NULs in every other byte) into
 * UTF-8 and drops a UTF-8 BOM, in a new buffer when needed. Returns the text
 * to parse; *owned is set when it must be freed. NULL on out of memory. */
TK_INTERNAL char *tk__text_utf8(const tk_ctx *ctx, char *data, size_t *size, int *owned);

/* Cuts the next line out of [*p, end): NUL-terminates it in place, joins
 * lines ending in '\', strips comments (#) and trailing blanks. Returns the
 * line or NULL at the end; *line_no counts physical lines. */
TK_INTERNAL char *tk__next_line(char **p, char *end, int *line_no);

/* Skips blanks; returns the start of the next word and ends it with a NUL,
 * advancing *p past it. NULL when the line is done. */
TK_INTERNAL char *tk__word(char **p);
/* The rest of the line with surrounding blanks removed. */
TK_INTERNAL char *tk__rest(char *p);

/* Parses a whole word as a float. Returns 1 when it is a number, 0 when only
 * a prefix is (the value of the prefix, e.g. "3.1+e2" -> 3.1), -1 when no
 * number starts it. */
TK_INTERNAL int tk__parse_float(const char *word, float *out);

/* The folder part of path including the final '/', as a new string ("" when
 * there is none). */
TK_INTERNAL char *tk__dirname(const tk_ctx *ctx, const char *path);
/* dir + rel unless rel is absolute; '\' becomes '/', a leading "./" goes. */
TK_INTERNAL char *tk__join_path(const tk_ctx *ctx, const char *dir, const char *rel);

#ifdef __cplusplus
}
#endif
#endif
