/* OFF and PLY files checked completely before OpenMesh reads them: the
 * header (OpenMesh loops forever on a PLY without end_header and reads an
 * uninitialised count from an OFF without one), the element counts against
 * the file's size, and every face's vertex indices (OpenMesh drops faces
 * whose indices are out of range, silently). */
#include "offply.h"

#include <stdlib.h>
#include <string.h>

/* ---- a cursor over bytes ------------------------------------------------ */

typedef struct cursor {
  const char *p, *end;
} cursor;

static int blank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

/* The next word of the current line ([*w, *w + *n)), 0 at the end of the
 * line (the cursor stays there) or at a '#' comment when comments is set. */
static int next_word(cursor *c, int comments, const char **w, size_t *n) {
  while (c->p < c->end && blank(*c->p)) c->p++;
  if (c->p == c->end || *c->p == '\n' || (comments && *c->p == '#')) return 0;
  *w = c->p;
  while (c->p < c->end && !blank(*c->p) && *c->p != '\n' && !(comments && *c->p == '#')) c->p++;
  *n = (size_t)(c->p - *w);
  return 1;
}

/* Past the end of the current line. */
static void skip_line(cursor *c) {
  while (c->p < c->end && *c->p != '\n') c->p++;
  if (c->p < c->end) c->p++;
}

/* To the start of the next line holding a word (OFF: comments skipped);
 * 0 at the end of the data. */
static int next_content_line(cursor *c, int comments) {
  for (;;) {
    const char *line = c->p, *w;
    size_t n;
    if (c->p == c->end) return 0;
    if (next_word(c, comments, &w, &n)) {
      c->p = line;
      return 1;
    }
    skip_line(c);
  }
}

static int word_is(const char *w, size_t n, const char *s) { return n == strlen(s) && !memcmp(w, s, n); }

/* A whole word as an integer. */
static int word_int(const char *w, size_t n, long long *v) {
  char buf[32];
  if (n == 0 || n >= sizeof buf) return 0;
  memcpy(buf, w, n);
  buf[n] = 0;
  char *e;
  *v = strtoll(buf, &e, 10);
  return *e == 0;
}

static tk_status limits(const tk_ctx *ctx, const char *path, long long nv, long long nf, long long size,
                        long long min_vertex, long long min_face) {
  if (nv > (size - 1) / min_vertex + 1 || nf > (size - 1) / min_face + 1 ||
      nv * min_vertex + nf * min_face > size)
    return tk__fail(ctx, TK_ERR_BAD_FILE,
                    "%s: header claims %lld vertices and %lld faces, more than its %lld bytes hold", path,
                    nv, nf, size);
  return TK_OK;
}

/* ---- OFF ----------------------------------------------------------------- */

/* [ST][C][N][4][n]OFF: the prefixes OpenMesh's reader knows; 4 and n
 * (other dimensions) are refused. */
static int off_keyword(const char *w, size_t n, int *dims) {
  if (n < 3 || memcmp(w + n - 3, "OFF", 3)) return 0;
  *dims = 0;
  size_t i = 0;
  if (i + 1 < n - 3 && w[i] == 'S' && w[i + 1] == 'T') i += 2;
  if (i < n - 3 && w[i] == 'C') i++;
  if (i < n - 3 && w[i] == 'N') i++;
  if (i < n - 3 && (w[i] == '4' || w[i] == 'n')) *dims = 1, i++;
  return i == n - 3;
}

tk_status tk__off_check(const tk_ctx *ctx, const char *path, const char *data, size_t size,
                        tk__mesh_counts *out) {
  memset(out, 0, sizeof *out);
  cursor c = {data, data + size};
  const char *w;
  size_t n;
  int dims;
  if (!next_content_line(&c, 1) || !next_word(&c, 1, &w, &n) || !off_keyword(w, n, &dims))
    return tk__fail(ctx, TK_ERR_BAD_FILE, "%s: no OFF header", path);
  if (dims) return tk__fail(ctx, TK_ERR_UNSUPPORTED, "%s: 4D and nD OFF files are not read", path);
  if (next_word(&c, 1, &w, &n)) {
    if (!word_is(w, n, "BINARY"))
      return tk__fail(ctx, TK_ERR_BAD_FILE, "%s: '%.*s' after the OFF keyword", path, (int)n, w);
    out->binary = 1;
  }
  skip_line(&c);
  long long counts[2];
  if (!next_content_line(&c, 1))
    return tk__fail(ctx, TK_ERR_BAD_FILE, "%s: no vertex and face counts after the OFF header", path);
  for (int k = 0; k < 2; k++)
    if (!next_word(&c, 1, &w, &n) || !word_int(w, n, &counts[k]) || counts[k] < 0)
      return tk__fail(ctx, TK_ERR_BAD_FILE, "%s: the counts line wants vertices and faces, two whole "
                      "numbers of 0 or more", path);
  out->vertices = counts[0];
  out->faces = counts[1];
  tk_status st = limits(ctx, path, out->vertices, out->faces, (long long)size, out->binary ? 12 : 6,
                        out->binary ? 16 : 8);
  if (st || out->binary) return st; /* binary OFF: OpenMesh's count checks only */
  skip_line(&c);
  for (long long v = 0; v < out->vertices; v++) {
    int k = 0;
    if (next_content_line(&c, 1))
      while (k < 3 && next_word(&c, 1, &w, &n)) k++;
    if (k < 3)
      return tk__fail(ctx, TK_ERR_BAD_FILE, "%s: vertex %lld of %lld has no x y z (truncated?)", path,
                      v, out->vertices);
    skip_line(&c);
  }
  for (long long f = 0; f < out->faces; f++) {
    long long corners;
    if (!next_content_line(&c, 1) || !next_word(&c, 1, &w, &n) || !word_int(w, n, &corners) ||
        corners < 1)
      return tk__fail(ctx, TK_ERR_BAD_FILE, "%s: face %lld of %lld has no corner count (truncated?)",
                      path, f, out->faces);
    for (long long k = 0; k < corners; k++) {
      long long v;
      if (!next_word(&c, 1, &w, &n) || !word_int(w, n, &v))
        return tk__fail(ctx, TK_ERR_BAD_FILE, "%s: face %lld: %lld vertex indices expected", path, f,
                        corners);
      if (v < 0 || v >= out->vertices)
        return tk__fail(ctx, TK_ERR_BAD_FILE, "%s: face %lld: vertex index %lld out of range (%lld defined)",
                        path, f, v, out->vertices);
    }
    skip_line(&c);
  }
  return TK_OK;
}

/* ---- PLY ----------------------------------------------------------------- */

/* Size in bytes of a PLY scalar type, 0 when the name is not one. */
static int ply_type(const char *w, size_t n) {
  static const struct {
    const char *name;
    int size;
  } types[] = {{"char", 1},  {"uchar", 1},  {"int8", 1},    {"uint8", 1},   {"short", 2},
               {"ushort", 2}, {"int16", 2},  {"uint16", 2},  {"int", 4},     {"uint", 4},
               {"int32", 4},  {"uint32", 4}, {"float", 4},   {"float32", 4}, {"double", 8},
               {"float64", 8}};
  for (size_t i = 0; i < sizeof types / sizeof types[0]; i++)
    if (word_is(w, n, types[i].name)) return types[i].size;
  return 0;
}

/* A property: a scalar (count_size 0) or a list (count_size the size of its
 * count, size of each item). */
typedef struct ply_prop {
  int count_size, size;
  int is_float, is_signed, indices; /* indices: the face's vertex list */
} ply_prop;

#define PLY_MAX_ELEMENTS 16
#define PLY_MAX_PROPS 64

typedef struct ply_element {
  long long count;
  int props, is_vertex, is_face;
  ply_prop prop[PLY_MAX_PROPS];
} ply_element;

typedef struct ply_header {
  int format; /* 0 ascii, 1 little-endian, 2 big-endian */
  int elements;
  ply_element element[PLY_MAX_ELEMENTS];
} ply_header;

static int type_signed(const char *w, size_t n) {
  return word_is(w, n, "char") || word_is(w, n, "short") || word_is(w, n, "int") ||
         (n >= 3 && !memcmp(w, "int", 3));
}
static int type_float(const char *w, size_t n) { return n >= 5 && (!memcmp(w, "float", 5) || !memcmp(w, "doubl", 5)); }

static tk_status ply_property(const tk_ctx *ctx, const char *path, cursor *c, ply_element *e) {
  const char *w;
  size_t n;
  if (e->props == PLY_MAX_PROPS)
    return tk__fail(ctx, TK_ERR_UNSUPPORTED, "%s: more than %d properties in an element", path,
                    PLY_MAX_PROPS);
  ply_prop *p = &e->prop[e->props++];
  memset(p, 0, sizeof *p);
  if (!next_word(c, 0, &w, &n)) return tk__fail(ctx, TK_ERR_BAD_FILE, "%s: property without a type", path);
  if (word_is(w, n, "list")) {
    if (!next_word(c, 0, &w, &n) || !(p->count_size = ply_type(w, n)) || type_float(w, n))
      return tk__fail(ctx, TK_ERR_BAD_FILE, "%s: a list property wants an integer count type", path);
    if (!next_word(c, 0, &w, &n) || !(p->size = ply_type(w, n)))
      return tk__fail(ctx, TK_ERR_BAD_FILE, "%s: a list property wants an item type", path);
  } else if (!(p->size = ply_type(w, n))) {
    return tk__fail(ctx, TK_ERR_BAD_FILE, "%s: unknown property type '%.*s'", path, (int)n, w);
  }
  p->is_float = type_float(w, n);
  p->is_signed = type_signed(w, n);
  if (!next_word(c, 0, &w, &n)) return tk__fail(ctx, TK_ERR_BAD_FILE, "%s: property without a name", path);
  p->indices = e->is_face && p->count_size && (word_is(w, n, "vertex_indices") || word_is(w, n, "vertex_index"));
  return TK_OK;
}

static tk_status ply_read_header(const tk_ctx *ctx, const char *path, cursor *c, ply_header *h) {
  const char *w;
  size_t n;
  memset(h, 0, sizeof *h);
  if (!next_word(c, 0, &w, &n) || !word_is(w, n, "ply") || next_word(c, 0, &w, &n))
    return tk__fail(ctx, TK_ERR_BAD_FILE, "%s: no PLY header", path);
  skip_line(c);
  int have_format = 0;
  for (;;) {
    if (c->p == c->end) return tk__fail(ctx, TK_ERR_BAD_FILE, "%s: the PLY header has no end_header", path);
    if (!next_word(c, 0, &w, &n)) {
      skip_line(c);
      continue;
    }
    if (word_is(w, n, "end_header")) {
      skip_line(c);
      break;
    }
    if (word_is(w, n, "comment") || word_is(w, n, "obj_info")) {
    } else if (word_is(w, n, "format")) {
      static const char *formats[] = {"ascii", "binary_little_endian", "binary_big_endian"};
      h->format = -1;
      if (next_word(c, 0, &w, &n))
        for (int k = 0; k < 3; k++)
          if (word_is(w, n, formats[k])) h->format = k;
      if (h->format < 0 || !next_word(c, 0, &w, &n) || !word_is(w, n, "1.0"))
        return tk__fail(ctx, TK_ERR_BAD_FILE, "%s: unknown PLY format line", path);
      have_format = 1;
    } else if (word_is(w, n, "element")) {
      if (h->elements == PLY_MAX_ELEMENTS)
        return tk__fail(ctx, TK_ERR_UNSUPPORTED, "%s: more than %d elements", path, PLY_MAX_ELEMENTS);
      ply_element *e = &h->element[h->elements++];
      const char *name;
      size_t len;
      if (!next_word(c, 0, &name, &len) || !next_word(c, 0, &w, &n) || !word_int(w, n, &e->count) ||
          e->count < 0)
        return tk__fail(ctx, TK_ERR_BAD_FILE, "%s: an element line wants a name and a count of 0 or more", path);
      e->is_vertex = word_is(name, len, "vertex");
      e->is_face = word_is(name, len, "face");
    } else if (word_is(w, n, "property")) {
      if (!h->elements) return tk__fail(ctx, TK_ERR_BAD_FILE, "%s: a property before any element", path);
      tk_status st = ply_property(ctx, path, c, &h->element[h->elements - 1]);
      if (st) return st;
    } else {
      return tk__fail(ctx, TK_ERR_BAD_FILE, "%s: unknown PLY header line '%.*s'", path, (int)n, w);
    }
    skip_line(c);
  }
  if (!have_format) return tk__fail(ctx, TK_ERR_BAD_FILE, "%s: the PLY header has no format line", path);
  return TK_OK;
}

/* A binary integer of `size` bytes at p in the file's byte order. */
static long long binary_int(const unsigned char *p, int size, int big, int is_signed) {
  unsigned long long u = 0;
  for (int i = 0; i < size; i++) u |= (unsigned long long)p[big ? i : size - 1 - i] << (8 * (size - 1 - i));
  if (is_signed && size < 8 && (u >> (8 * size - 1))) u |= ~0ull << (8 * size);
  return (long long)u;
}

/* One value of property p: an integer into *v (for counts and indices). */
static int ply_value(cursor *c, const ply_header *h, int size, int is_signed, int is_float, long long *v) {
  if (h->format == 0) {
    const char *w;
    size_t n;
    while (c->p < c->end && (blank(*c->p) || *c->p == '\n')) c->p++;
    if (!next_word(c, 0, &w, &n)) return 0;
    if (is_float) return 1;
    return word_int(w, n, v);
  }
  if ((size_t)(c->end - c->p) < (size_t)size) return 0;
  if (!is_float) *v = binary_int((const unsigned char *)c->p, size, h->format == 2, is_signed);
  c->p += size;
  return 1;
}

tk_status tk__ply_check(const tk_ctx *ctx, const char *path, const char *data, size_t size,
                        tk__mesh_counts *out) {
  memset(out, 0, sizeof *out);
  cursor c = {data, data + size};
  ply_header *h = tk_alloc(ctx, sizeof *h);
  if (!h) return TK_ERR_NO_MEMORY;
  tk_status st = ply_read_header(ctx, path, &c, h);
  for (int i = 0; !st && i < h->elements; i++) {
    if (h->element[i].is_vertex) out->vertices = h->element[i].count;
    if (h->element[i].is_face) out->faces = h->element[i].count;
  }
  out->binary = h->format != 0;
  if (!st) st = limits(ctx, path, out->vertices, out->faces, (long long)size, 3, 4);
  for (int i = 0; !st && i < h->elements; i++) {
    const ply_element *e = &h->element[i];
    if (!e->props) continue; /* nothing stored */
    if (e->count > (long long)size) /* each item takes a byte at least */
      st = tk__fail(ctx, TK_ERR_BAD_FILE, "%s: element %d claims %lld items in %zu bytes", path, i,
                    e->count, size);
    for (long long k = 0; !st && k < e->count; k++)
      for (int j = 0; !st && j < e->props; j++) {
        const ply_prop *p = &e->prop[j];
        long long items = 1, v = 0;
        if (p->count_size && (!ply_value(&c, h, p->count_size, 0, 0, &items) || items < 0)) {
          st = tk__fail(ctx, TK_ERR_BAD_FILE, "%s: element %d, item %lld: bad list count (truncated?)",
                        path, i, k);
          break;
        }
        for (long long q = 0; !st && q < items; q++) {
          if (!ply_value(&c, h, p->size, p->is_signed, p->is_float, &v))
            st = tk__fail(ctx, TK_ERR_BAD_FILE, "%s: element %d, item %lld of %lld: data missing "
                          "(truncated?)", path, i, k, e->count);
          else if (p->indices && (v < 0 || v >= out->vertices))
            st = tk__fail(ctx, TK_ERR_BAD_FILE, "%s: face %lld: vertex index %lld out of range (%lld "
                          "defined)", path, k, v, out->vertices);
        }
      }
  }
  tk_free(ctx, h);
  return st;
}
