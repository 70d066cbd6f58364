/* Text helpers for the OBJ and MTL parsers. */
#include "text.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

void *tk__vec_push(const tk_ctx *ctx, tk__vec *v, size_t more) {
  if (v->count + more > v->cap) {
    size_t cap = v->cap ? v->cap : 64;
    while (cap < v->count + more) {
      if (cap > SIZE_MAX / 2 / v->elem) return NULL;
      cap *= 2;
    }
    void *d = tk_alloc(ctx, cap * v->elem);
    if (!d) return NULL;
    if (v->count) memcpy(d, v->data, v->count * v->elem);
    tk_free(ctx, v->data);
    v->data = d;
    v->cap = cap;
  }
  void *p = (char *)v->data + v->count * v->elem;
  v->count += more;
  return p;
}

void tk__vec_free(const tk_ctx *ctx, tk__vec *v) {
  tk_free(ctx, v->data);
  v->data = NULL;
  v->count = v->cap = 0;
}

static size_t put_utf8(char *o, uint32_t c) {
  if (c < 0x80) { o[0] = (char)c; return 1; }
  if (c < 0x800) { o[0] = (char)(0xc0 | (c >> 6)); o[1] = (char)(0x80 | (c & 0x3f)); return 2; }
  if (c < 0x10000) {
    o[0] = (char)(0xe0 | (c >> 12)); o[1] = (char)(0x80 | ((c >> 6) & 0x3f));
    o[2] = (char)(0x80 | (c & 0x3f));
    return 3;
  }
  o[0] = (char)(0xf0 | (c >> 18)); o[1] = (char)(0x80 | ((c >> 12) & 0x3f));
  o[2] = (char)(0x80 | ((c >> 6) & 0x3f)); o[3] = (char)(0x80 | (c & 0x3f));
  return 4;
}

char *tk__text_utf8(const tk_ctx *ctx, char *data, size_t *size, int *owned) {
  const unsigned char *u = (const unsigned char *)data;
  size_t n = *size;
  *owned = 0;
  if (n >= 3 && u[0] == 0xef && u[1] == 0xbb && u[2] == 0xbf) {
    *size = n - 3;
    return data + 3;
  }
  int be = -1;
  size_t start = 0;
  if (n >= 2 && u[0] == 0xfe && u[1] == 0xff) be = 1, start = 2;
  else if (n >= 2 && u[0] == 0xff && u[1] == 0xfe) be = 0, start = 2;
  else if (n >= 4 && u[0] == 0 && u[1] != 0 && u[2] == 0) be = 1;
  else if (n >= 4 && u[0] != 0 && u[1] == 0 && u[3] == 0) be = 0;
  if (be < 0) return data;
  /* every UTF-16 unit becomes at most 3 bytes (a pair at most 4 for 4) */
  char *out = tk_alloc(ctx, (n / 2) * 3 + 1);
  if (!out) return NULL;
  size_t o = 0;
  for (size_t i = start; i + 1 < n; i += 2) {
    uint32_t c = be ? (uint32_t)(u[i] << 8 | u[i + 1]) : (uint32_t)(u[i + 1] << 8 | u[i]);
    if (c >= 0xd800 && c < 0xdc00 && i + 3 < n) {
      uint32_t d = be ? (uint32_t)(u[i + 2] << 8 | u[i + 3]) : (uint32_t)(u[i + 3] << 8 | u[i + 2]);
      if (d >= 0xdc00 && d < 0xe000) {
        c = 0x10000 + ((c - 0xd800) << 10) + (d - 0xdc00);
        i += 2;
      }
    }
    if (c == 0) c = ' ';
    o += put_utf8(out + o, c);
  }
  out[o] = 0;
  *size = o;
  *owned = 1;
  return out;
}

static int blank(char c) { return c == ' ' || c == '\t' || c == '\v' || c == '\f'; }

char *tk__next_line(char **p, char *end, int *line_no) {
  char *s = *p;
  if (s >= end) return NULL;
  char *w = s; /* continuation lines are joined by moving text down */
  char *r = s;
  (*line_no)++;
  int comment = 0;
  while (r < end) {
    char c = *r;
    if (c == '\n' || c == '\r' || c == 0) {
      /* a '\' right before the end of line joins the next line */
      char *q = w;
      while (q > s && blank(q[-1])) q--;
      if (!comment && q > s && q[-1] == '\\') {
        w = q - 1;
        *w++ = ' ';
        if (c == '\r' && r + 1 < end && r[1] == '\n') r++;
        r++;
        (*line_no)++;
        continue;
      }
      if (c == '\r' && r + 1 < end && r[1] == '\n') r++;
      r++;
      break;
    }
    if (c == '#') comment = 1;
    if (!comment) *w++ = c;
    r++;
  }
  while (w > s && blank(w[-1])) w--;
  *w = 0;
  *p = r;
  return s;
}

char *tk__word(char **p) {
  char *s = *p;
  while (blank(*s)) s++;
  if (!*s) {
    *p = s;
    return NULL;
  }
  char *e = s;
  while (*e && !blank(*e)) e++;
  if (*e) *e++ = 0;
  *p = e;
  return s;
}

char *tk__rest(char *p) {
  while (blank(*p)) p++;
  size_t n = strlen(p);
  while (n && blank(p[n - 1])) p[--n] = 0;
  return p;
}

int tk__parse_float(const char *word, float *out) {
  char *end;
  double d = strtod(word, &end);
  if (end == word) {
    *out = 0;
    return -1;
  }
  *out = isfinite(d) && fabs(d) > 3.4e38 ? (d < 0 ? -INFINITY : INFINITY) : (float)d;
  return *end == 0 ? 1 : 0;
}

char *tk__dirname(const tk_ctx *ctx, const char *path) {
  const char *slash = strrchr(path, '/');
  size_t n = slash ? (size_t)(slash - path + 1) : 0;
  char *d = tk_alloc(ctx, n + 1);
  if (!d) return NULL;
  memcpy(d, path, n);
  d[n] = 0;
  return d;
}

char *tk__join_path(const tk_ctx *ctx, const char *dir, const char *rel) {
  size_t nd = strlen(dir), nr = strlen(rel);
  char *out = tk_alloc(ctx, nd + nr + 1);
  if (!out) return NULL;
  char *r = out;
  const char *src = rel;
  int absolute = rel[0] == '/' || rel[0] == '\\' || (rel[0] && rel[1] == ':');
  if (!absolute) {
    while ((src[0] == '.') && (src[1] == '/' || src[1] == '\\')) src += 2;
    memcpy(r, dir, nd);
    r += nd;
  }
  for (; *src; src++) *r++ = *src == '\\' ? '/' : *src;
  *r = 0;
  return out;
}
