/* The OBJ reader and writer.
 *
 * Reads v, vt, vn, f (all four index forms, negative indices), usemtl,
 * mtllib; ignores l, p, g, o, s and free-form geometry. Tolerates CRLF, '\'
 * continuations, UTF-16 and UTF-8 BOMs, lines of any length, and numbers with
 * trailing junk (read as their numeric prefix, with a warning). */
#define _XOPEN_SOURCE 700
#include "mesh_internal.h"
#include "mtl.h"
#include "texkit/io.h"

#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

typedef struct corner {
  int32_t v, vt, vn;
} corner;

typedef struct obj_state {
  const tk_ctx *ctx;
  const char *path;
  tk__vec pos, uv, nrm; /* float triples / pairs as read */
  tk__vec corners;      /* corner */
  tk__vec face_start;   /* int32 */
  tk__vec face_mat;     /* int32 */
  tk__vec mats;         /* tk_material */
  int32_t current_mat;
  int any_uv, any_nrm, junk_numbers, short_faces, unknown_mats;
  char *mtllib;
  /* material names -> index: open addressing, slot = index + 1 (0 empty);
   * mats[0 .. named) are in it (the first of equal names wins) */
  int32_t *name_slots;
  size_t name_cap, named;
} obj_state;

static size_t name_hash(const char *p) {
  size_t h = 14695981039346656037ull;
  for (; *p; p++) h = (h ^ (unsigned char)*p) * 1099511628211ull;
  return h;
}

/* The slot of name: the one holding it, or the empty one where it goes. */
static int32_t *name_slot(obj_state *s, const char *name) {
  const tk_material *m = s->mats.data;
  size_t i = name_hash(name) & (s->name_cap - 1);
  while (s->name_slots[i] && strcmp(m[s->name_slots[i] - 1].name, name)) i = (i + 1) & (s->name_cap - 1);
  return &s->name_slots[i];
}

/* Enters the materials added since the last call (an MTL file's, or a
 * placeholder) into the name table, growing it to stay under half full. */
static tk_status index_materials(obj_state *s) {
  if (s->named == s->mats.count) return TK_OK;
  if (2 * s->mats.count >= s->name_cap) {
    size_t cap = s->name_cap ? s->name_cap : 64;
    while (2 * s->mats.count >= cap) cap *= 2;
    int32_t *slots = tk_calloc(s->ctx, cap, sizeof(int32_t));
    if (!slots) return TK_ERR_NO_MEMORY;
    tk_free(s->ctx, s->name_slots);
    s->name_slots = slots;
    s->name_cap = cap;
    s->named = 0;
  }
  const tk_material *m = s->mats.data;
  for (; s->named < s->mats.count; s->named++) {
    int32_t *slot = name_slot(s, m[s->named].name);
    if (!*slot) *slot = (int32_t)s->named + 1;
  }
  return TK_OK;
}

/* The index of the first material called name, -1 when none is; -2 when
 * out of memory. */
static int find_material(obj_state *s, const char *name) {
  if (index_materials(s)) return -2;
  return s->name_cap ? *name_slot(s, name) - 1 : -1;
}

static tk_status read_floats(obj_state *s, char *p, int n, int min, tk__vec *dst, int line) {
  float *out = tk__vec_push(s->ctx, dst, (size_t)n);
  if (!out) return TK_ERR_NO_MEMORY;
  for (int i = 0; i < n; i++) {
    char *w = tk__word(&p);
    out[i] = 0.0f;
    if (!w) {
      if (i < min)
        return tk__fail(s->ctx, TK_ERR_BAD_FILE, "%s:%d: %d numbers expected, %d found", s->path,
                        line, min, i);
      break;
    }
    int r = tk__parse_float(w, &out[i]);
    if (r < 0)
      return tk__fail(s->ctx, TK_ERR_BAD_FILE, "%s:%d: '%s' is not a number", s->path, line, w);
    if (r == 0 && !s->junk_numbers++)
      tk_log(s->ctx, TK_LOG_WARNING, "%s:%d: '%s' is not a well-formed number; read as %g",
             s->path, line, w, (double)out[i]);
  }
  return TK_OK;
}

/* OBJ index (1-based, or negative from the end) to 0-based; -2 when bad. */
static int32_t resolve(long idx, size_t count) {
  if (idx > 0 && (size_t)idx <= count) return (int32_t)(idx - 1);
  if (idx < 0 && count <= (size_t)LONG_MAX && idx >= -(long)count) return (int32_t)((long)count + idx);
  return -2;
}

static tk_status read_face(obj_state *s, char *p, int line) {
  size_t first = s->corners.count;
  char *w;
  while ((w = tk__word(&p))) {
    long ids[3] = {0, 0, 0};
    char *q = w;
    for (int k = 0; k < 3; k++) {
      if (*q && *q != '/') {
        char *e;
        ids[k] = strtol(q, &e, 10);
        if (e == q || (*e && *e != '/'))
          return tk__fail(s->ctx, TK_ERR_BAD_FILE, "%s:%d: '%s' is not a face corner", s->path,
                          line, w);
        q = e;
      }
      if (*q != '/') break;
      q++;
    }
    corner *c = tk__vec_push(s->ctx, &s->corners, 1);
    if (!c) return TK_ERR_NO_MEMORY;
    size_t counts[3] = {s->pos.count / 3, s->uv.count / 2, s->nrm.count / 3};
    int32_t *dst[3] = {&c->v, &c->vt, &c->vn};
    static const char *what[3] = {"vertex", "texture coordinate", "normal"};
    for (int k = 0; k < 3; k++) {
      *dst[k] = -1;
      if (k > 0 && ids[k] == 0) continue;
      *dst[k] = resolve(ids[k], counts[k]);
      if (*dst[k] == -2)
        return tk__fail(s->ctx, TK_ERR_BAD_FILE, "%s:%d: %s index %ld out of range (%zu defined)",
                        s->path, line, what[k], ids[k], counts[k]);
    }
    s->any_uv |= c->vt >= 0;
    s->any_nrm |= c->vn >= 0;
  }
  size_t n = s->corners.count - first;
  if (n < 3) { /* a point or a line written as a face */
    s->corners.count = first;
    s->short_faces++;
    return TK_OK;
  }
  int32_t *fs = tk__vec_push(s->ctx, &s->face_start, 1);
  int32_t *fm = tk__vec_push(s->ctx, &s->face_mat, 1);
  if (!fs || !fm) return TK_ERR_NO_MEMORY;
  *fs = (int32_t)first;
  *fm = s->current_mat;
  return TK_OK;
}

static tk_status read_mtllib(obj_state *s, const char *dir, char *names, int line) {
  /* one file name, which may contain spaces; else several separated by
   * blanks */
  char *whole = tk__join_path(s->ctx, dir, names);
  if (!whole) return TK_ERR_NO_MEMORY;
  char *list[64];
  int n = 0;
  struct stat sb; /* (not an open: a FIFO would block it) */
  if (stat(whole, &sb) == 0) {
    list[n++] = whole;
  } else {
    tk_free(s->ctx, whole);
    char *w, *p = names;
    while (n < 64 && (w = tk__word(&p))) {
      if (!(list[n] = tk__join_path(s->ctx, dir, w))) return TK_ERR_NO_MEMORY;
      n++;
    }
  }
  tk_status st = TK_OK;
  for (int i = 0; i < n; i++) {
    char *text;
    size_t size;
    tk_ctx quiet = *tk__ctx(s->ctx);
    quiet.log = tk_log_discard;
    if (tk__read_file(&quiet, list[i], &text, &size) != TK_OK) {
      tk_log(s->ctx, TK_LOG_WARNING, "%s:%d: material library %s cannot be read; default materials used",
             s->path, line, list[i]);
    } else {
      st = tk__mtl_parse(s->ctx, list[i], text, size, &s->mats);
      tk_free(s->ctx, text);
    }
    if (!s->mtllib && !st) {
      s->mtllib = list[i];
      list[i] = NULL;
    }
    tk_free(s->ctx, list[i]);
  }
  return st;
}

static void state_free(obj_state *s) {
  tk__vec_free(s->ctx, &s->pos);
  tk__vec_free(s->ctx, &s->uv);
  tk__vec_free(s->ctx, &s->nrm);
  tk__vec_free(s->ctx, &s->corners);
  tk__vec_free(s->ctx, &s->face_start);
  tk__vec_free(s->ctx, &s->face_mat);
  tk_material *m = s->mats.data;
  for (size_t i = 0; i < s->mats.count; i++) tk__material_free_strings(s->ctx, &m[i]); /* the array is the vector's */
  tk__vec_free(s->ctx, &s->mats);
  tk_free(s->ctx, s->name_slots);
  tk_free(s->ctx, s->mtllib);
}

/* Moves the parsed lists into the mesh. */
static tk_status build_mesh(obj_state *s, tk_mesh *m) {
  const tk_ctx *ctx = s->ctx;
  size_t nc = s->corners.count, nf = s->face_start.count, nv = s->pos.count / 3;
  if (nc > INT32_MAX || nf > INT32_MAX || nv > INT32_MAX)
    return tk__fail(ctx, TK_ERR_TOO_LARGE, "%s: too many faces or vertices", s->path);
  memset(m, 0, sizeof *m);
  m->num_vertices = (int32_t)nv;
  m->num_faces = (int32_t)nf;
  m->num_corners = (int32_t)nc;
  m->num_polygons = (int32_t)nf;
  m->positions = s->pos.data;
  s->pos.data = NULL;
  s->pos.count = 0;
  m->face_start = tk_alloc(ctx, sizeof(int32_t) * (nf + 1));
  m->corner_vertex = tk_alloc(ctx, sizeof(int32_t) * (nc + 1));
  m->face_polygon = tk_alloc(ctx, sizeof(int32_t) * (nf + 1));
  if (s->any_uv) m->corner_uv = tk_calloc(ctx, nc + 1, 2 * sizeof(float));
  if (s->any_nrm) m->corner_normal = tk_calloc(ctx, nc + 1, 3 * sizeof(float));
  if (!m->face_start || !m->corner_vertex || !m->face_polygon || (s->any_uv && !m->corner_uv) ||
      (s->any_nrm && !m->corner_normal))
    return TK_ERR_NO_MEMORY;
  if (nf) memcpy(m->face_start, s->face_start.data, sizeof(int32_t) * nf);
  m->face_start[nf] = (int32_t)nc;
  for (size_t f = 0; f < nf; f++) m->face_polygon[f] = (int32_t)f;
  const corner *c = s->corners.data;
  const float *uv = s->uv.data, *vn = s->nrm.data;
  for (size_t i = 0; i < nc; i++) {
    m->corner_vertex[i] = c[i].v;
    if (m->corner_uv && c[i].vt >= 0) memcpy(&m->corner_uv[2 * i], &uv[2 * (size_t)c[i].vt], 8);
    if (m->corner_normal && c[i].vn >= 0) memcpy(&m->corner_normal[3 * i], &vn[3 * (size_t)c[i].vn], 12);
  }
  if (s->mats.count) {
    m->face_material = s->face_mat.data;
    s->face_mat.data = NULL;
    m->materials = s->mats.data;
    m->num_materials = (int32_t)s->mats.count;
    s->mats.data = NULL;
    s->mats.count = 0;
  }
  m->mtllib = s->mtllib;
  s->mtllib = NULL;
  return TK_OK;
}

tk_status tk__obj_parse(const tk_ctx *ctx, const char *path, char *text, size_t size,
                        int read_materials, tk_mesh *out) {
  memset(out, 0, sizeof *out);
  obj_state s = {.ctx = ctx, .path = path, .current_mat = -1};
  s.pos.elem = s.uv.elem = s.nrm.elem = sizeof(float);
  s.corners.elem = sizeof(corner);
  s.face_start.elem = s.face_mat.elem = sizeof(int32_t);
  s.mats.elem = sizeof(tk_material);
  int owned = 0;
  char *t = tk__text_utf8(ctx, text, &size, &owned);
  if (!t) return TK_ERR_NO_MEMORY;
  char *dir = tk__dirname(ctx, path);
  tk_status st = dir ? TK_OK : TK_ERR_NO_MEMORY;
  char *p = t, *end = t + size, *line;
  int line_no = 0;
  while (!st && (line = tk__next_line(&p, end, &line_no))) {
    char *rest = line;
    char *key = tk__word(&rest);
    if (!key) continue;
    if (!strcmp(key, "v")) st = read_floats(&s, rest, 3, 3, &s.pos, line_no);
    else if (!strcmp(key, "vt")) st = read_floats(&s, rest, 2, 1, &s.uv, line_no);
    else if (!strcmp(key, "vn")) st = read_floats(&s, rest, 3, 3, &s.nrm, line_no);
    else if (!strcmp(key, "f") || !strcmp(key, "fo")) st = read_face(&s, rest, line_no);
    else if (!strcmp(key, "usemtl")) {
      const char *name = tk__rest(rest);
      int idx = find_material(&s, name);
      if (idx == -2) st = TK_ERR_NO_MEMORY;
      else if (idx < 0) {
        if (read_materials && !s.unknown_mats++)
          tk_log(ctx, TK_LOG_WARNING, "%s:%d: material '%s' is not defined; defaults used", path,
                 line_no, name);
        if (!tk__material_new(ctx, &s.mats, name)) st = TK_ERR_NO_MEMORY;
        idx = (int)s.mats.count - 1;
      }
      s.current_mat = idx;
    } else if (!strcmp(key, "mtllib") && read_materials) {
      st = read_mtllib(&s, dir, tk__rest(rest), line_no);
    }
  }
  if (!st && s.short_faces)
    tk_log(ctx, TK_LOG_INFO, "%s: %d faces with fewer than 3 corners skipped", path, s.short_faces);
  if (!st && s.face_start.count == 0 && s.pos.count == 0)
    st = tk__fail(ctx, TK_ERR_BAD_FILE, "%s: no vertices or faces: not an OBJ file", path);
  if (!st) st = build_mesh(&s, out);
  if (st) tk_mesh_free(ctx, out);
  state_free(&s);
  tk_free(ctx, dir);
  if (owned) tk_free(ctx, t);
  return st;
}

/* ---- writer ----------------------------------------------------------- */

/* Index of equal float tuples (exact bits), for sharing vt/vn lines. */
typedef struct tuple_set {
  uint32_t *slots; /* index + 1, 0 = empty */
  size_t mask;
  const float *vals;
  int dim;
} tuple_set;

static uint32_t hash_tuple(const float *v, int dim) {
  uint32_t h = 2166136261u;
  for (int i = 0; i < dim; i++) {
    uint32_t b;
    memcpy(&b, &v[i], 4);
    if (b == 0x80000000u) b = 0; /* -0 == 0 */
    h = (h ^ b) * 16777619u;
    h ^= h >> 15;
  }
  return h;
}

/* Assigns each of n tuples the index of its first equal tuple's new number;
 * out[i] is 1-based, *unique the count, first[k] the tuple index of number
 * k+1. */
static tk_status share_tuples(const tk_ctx *ctx, const float *vals, size_t n, int dim,
                              int32_t *out, int32_t *first, int32_t *unique) {
  size_t cap = 16;
  while (cap < n * 2) cap *= 2;
  uint32_t *slots = tk_calloc(ctx, cap, sizeof(uint32_t));
  if (!slots) return TK_ERR_NO_MEMORY;
  int32_t u = 0;
  for (size_t i = 0; i < n; i++) {
    const float *v = &vals[i * (size_t)dim];
    size_t h = hash_tuple(v, dim) & (cap - 1);
    for (;;) {
      if (!slots[h]) {
        first[u] = (int32_t)i;
        slots[h] = (uint32_t)++u;
        out[i] = u;
        break;
      }
      const float *w = &vals[(size_t)first[slots[h] - 1] * (size_t)dim];
      int eq = 1;
      for (int k = 0; k < dim; k++) eq &= v[k] == w[k];
      if (eq) {
        out[i] = (int32_t)slots[h];
        break;
      }
      h = (h + 1) & (cap - 1);
    }
  }
  tk_free(ctx, slots);
  *unique = u;
  return TK_OK;
}

/* The path of `target` as seen from folder `from_dir`: relative when both
 * resolve (realpath), else target as given. Caller frees. */
static char *relative_path(const tk_ctx *ctx, const char *target, const char *from_dir) {
  char *t = realpath(target, NULL), *d = realpath(*from_dir ? from_dir : ".", NULL);
  char *out = NULL;
  if (t && d) {
    size_t common = 0, i = 0;
    for (; t[i] && d[i] && t[i] == d[i]; i++)
      if (t[i] == '/') common = i + 1;
    if (!d[i] && t[i] == '/') common = i + 1; /* d is a prefix folder of t */
    int ups = 0;
    for (const char *p = d + (common ? common - 1 : 0); *p; p++) ups += *p == '/' && p[1];
    if (d[common ? common - 1 : 0] == 0) ups = 0;
    size_t n = (size_t)ups * 3 + strlen(t + common) + 1;
    out = tk_alloc(ctx, n);
    if (out) {
      out[0] = 0;
      for (int k = 0; k < ups; k++) strcat(out, "../");
      strcat(out, t + common);
    }
  }
  free(t);
  free(d);
  return out ? out : tk__strdup(ctx, target);
}

static void write_map(const tk_ctx *ctx, FILE *f, const char *key, const char *path, const char *dir,
                      float bm) {
  if (!path) return;
  char *rel = relative_path(ctx, path, dir);
  if (bm != 1.0f) fprintf(f, "%s -bm %.9g %s\n", key, bm, rel ? rel : path);
  else fprintf(f, "%s %s\n", key, rel ? rel : path);
  tk_free(ctx, rel);
}

/* Writes the mesh's materials as MTL to `tmp`, texture paths relative to dir. */
static tk_status write_mtl(const tk_ctx *ctx, const char *tmp, const char *dir, const tk_mesh *m) {
  FILE *f = fopen(tmp, "w");
  if (!f) return TK_ERR_IO;
  fprintf(f, "# written by texkit %s\n", tk_version());
  for (int32_t i = 0; i < m->num_materials; i++) {
    const tk_material *t = &m->materials[i];
    fprintf(f, "\nnewmtl %s\n", t->name);
    fprintf(f, "Ka %.9g %.9g %.9g\nKd %.9g %.9g %.9g\nKs %.9g %.9g %.9g\n", t->ambient[0], t->ambient[1],
            t->ambient[2], t->diffuse[0], t->diffuse[1], t->diffuse[2], t->specular[0], t->specular[1],
            t->specular[2]);
    if (t->emission[0] || t->emission[1] || t->emission[2])
      fprintf(f, "Ke %.9g %.9g %.9g\n", t->emission[0], t->emission[1], t->emission[2]);
    fprintf(f, "Ns %.9g\nNi %.9g\nd %.9g\nillum %d\n", t->shininess, t->ior, t->opacity, t->illum);
    /* every map as `key path`; the bump map with its -bm scale when not 1 */
#define WRITE_MAP_(field, key, alias1, alias2) \
    write_map(ctx, f, key, t->field, dir, &t->field == &t->map_bump ? t->bump_scale : 1.0f);
    TK_MATERIAL_MAPS(WRITE_MAP_)
#undef WRITE_MAP_
  }
  int bad = ferror(f);
  bad |= fclose(f) != 0;
  return bad ? TK_ERR_IO : TK_OK;
}

tk_status tk_mesh_mtl_path(const char *obj_path, char *out, size_t n) {
  if (!obj_path || !out) return TK_ERR_INVALID_ARG;
  const char *slash = strrchr(obj_path, '/'), *dot = strrchr(obj_path, '.');
  const size_t stem = dot && (!slash || dot > slash) ? (size_t)(dot - obj_path) : strlen(obj_path);
  if (stem + 5 > n) return TK_ERR_INVALID_ARG;
  memcpy(out, obj_path, stem);
  memcpy(out + stem, ".mtl", 5);
  return TK_OK;
}

tk_status tk_mesh_write_obj(const tk_ctx *ctx, const char *path, const tk_mesh *m) {
  if (!path || !m) return TK_ERR_INVALID_ARG;
  tk_status st = tk_mesh_validate(ctx, m);
  if (st) return st;
  size_t nc = (size_t)m->num_corners;
  char *mtl_path = NULL, *tmp = NULL, *mtl_tmp = NULL, *dir = NULL; /* freed at done */
  int32_t *uv_id = NULL, *uv_first = NULL, *n_id = NULL, *n_first = NULL, nuv = 0, nn = 0;
  if (m->corner_uv) {
    uv_id = tk_alloc(ctx, sizeof(int32_t) * (nc + 1));
    uv_first = tk_alloc(ctx, sizeof(int32_t) * (nc + 1));
    if (!uv_id || !uv_first) st = TK_ERR_NO_MEMORY;
    if (st || (st = share_tuples(ctx, m->corner_uv, nc, 2, uv_id, uv_first, &nuv))) goto done;
  }
  if (m->corner_normal) {
    n_id = tk_alloc(ctx, sizeof(int32_t) * (nc + 1));
    n_first = tk_alloc(ctx, sizeof(int32_t) * (nc + 1));
    if (!n_id || !n_first) st = TK_ERR_NO_MEMORY;
    if (st || (st = share_tuples(ctx, m->corner_normal, nc, 3, n_id, n_first, &nn))) goto done;
  }
  if (!(dir = tk__dirname(ctx, path)) || !(mtl_path = tk_alloc(ctx, strlen(path) + 5))) {
    st = TK_ERR_NO_MEMORY;
    goto done;
  }
  /* the materials go to NAME.mtl beside NAME.obj */
  (void)tk_mesh_mtl_path(path, mtl_path, strlen(path) + 5); /* always fits */
  if (m->num_materials) {
    if ((st = tk__tmp_create(ctx, mtl_path, &mtl_tmp))) goto done;
    if (write_mtl(ctx, mtl_tmp, dir, m)) {
      st = tk__fail(ctx, TK_ERR_IO, "%s: write failed (disk full?)", mtl_path);
      goto done;
    }
  }
  if ((st = tk__tmp_create(ctx, path, &tmp))) goto done;
  FILE *f = fopen(tmp, "w");
  if (!f) {
    st = tk__fail(ctx, TK_ERR_IO, "%s: cannot write", path);
    goto done;
  }
  fprintf(f, "# written by texkit %s\n", tk_version());
  if (m->num_materials) {
    const char *base = strrchr(mtl_path, '/');
    fprintf(f, "mtllib %s\n", base ? base + 1 : mtl_path);
  }
  for (int32_t v = 0; v < m->num_vertices; v++)
    fprintf(f, "v %.9g %.9g %.9g\n", m->positions[3 * v], m->positions[3 * v + 1],
            m->positions[3 * v + 2]);
  for (int32_t k = 0; k < nuv; k++)
    fprintf(f, "vt %.9g %.9g\n", m->corner_uv[2 * (size_t)uv_first[k]],
            m->corner_uv[2 * (size_t)uv_first[k] + 1]);
  for (int32_t k = 0; k < nn; k++) {
    const float *n = &m->corner_normal[3 * (size_t)n_first[k]];
    fprintf(f, "vn %.9g %.9g %.9g\n", n[0], n[1], n[2]);
  }
  int32_t mat = -1;
  for (int32_t fi = 0; fi < m->num_faces; fi++) {
    if (m->face_material && m->face_material[fi] != mat) {
      mat = m->face_material[fi];
      if (mat >= 0) fprintf(f, "usemtl %s\n", m->materials[mat].name);
    }
    fputc('f', f);
    for (int32_t c = m->face_start[fi]; c < m->face_start[fi + 1]; c++) {
      fprintf(f, " %d", m->corner_vertex[c] + 1);
      if (uv_id && n_id) fprintf(f, "/%d/%d", uv_id[c], n_id[c]);
      else if (uv_id) fprintf(f, "/%d", uv_id[c]);
      else if (n_id) fprintf(f, "//%d", n_id[c]);
    }
    fputc('\n', f);
  }
  int bad = ferror(f);
  bad |= fclose(f) != 0;
  if (bad) {
    st = tk__fail(ctx, TK_ERR_IO, "%s: write failed (disk full?)", path);
    goto done;
  }
  if (mtl_tmp) {
    st = tk__tmp_commit(ctx, mtl_tmp, mtl_path);
    mtl_tmp = NULL;
    if (st) goto done;
  }
  st = tk__tmp_commit(ctx, tmp, path);
  tmp = NULL;
done:
  tk__tmp_discard(ctx, tmp);
  tk__tmp_discard(ctx, mtl_tmp);
  tk_free(ctx, dir);
  tk_free(ctx, mtl_path);
  tk_free(ctx, uv_id);
  tk_free(ctx, uv_first);
  tk_free(ctx, n_id);
  tk_free(ctx, n_first);
  return st;
}
