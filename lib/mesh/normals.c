/* Crease-aware corner normals (see mesh.h): the adjacency's fans around each
 * vertex, split at hard edges, each part averaged with angle or area
 * weights. Linear in the corners. */
#include "mesh_internal.h"

#include <math.h>
#include <string.h>

static tk_status take_opts(const tk_ctx *ctx, const tk_normals_opts *in, tk_normals_opts *o) {
  tk__opts_take(o, sizeof *o, in, sizeof *o);
  if (o->crease_angle == 0) o->crease_angle = 30;
  if (!(o->crease_angle > 0 && o->crease_angle <= 180))
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "normals: crease_angle %g is not 0..180 degrees",
                    o->crease_angle);
  if (o->weight != TK_NORMALS_BY_ANGLE && o->weight != TK_NORMALS_BY_AREA)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "normals: weight %d is not TK_NORMALS_BY_ANGLE or _AREA",
                    (int)o->weight);
  return TK_OK;
}

/* The angle at corner c between its two edges, in radians (0 when one has
 * no length). */
static double corner_angle(const tk_mesh *m, const tk_adjacency *a, int32_t c) {
  const float *p = &m->positions[3 * (size_t)m->corner_vertex[c]];
  const float *q = &m->positions[3 * (size_t)m->corner_vertex[tk_corner_next(m, a, c)]];
  const float *r = &m->positions[3 * (size_t)m->corner_vertex[tk_corner_prev(m, a, c)]];
  double u[3], v[3];
  for (int k = 0; k < 3; k++) u[k] = (double)q[k] - p[k], v[k] = (double)r[k] - p[k];
  const double x[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
  return atan2(sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]), u[0] * v[0] + u[1] * v[1] + u[2] * v[2]);
}

/* n made unit in place; 0 when it has no length. */
static int unit(double n[3]) {
  const double len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  if (!(len > 0)) return 0;
  n[0] /= len, n[1] /= len, n[2] /= len;
  return 1;
}

typedef struct normal_work {
  const tk_mesh *m;
  const tk_adjacency *a;
  const double *face;   /* unit face normals (0,0,0 without area), 3 per face */
  const double *weight; /* per corner */
  float *out;           /* 3 per corner */
} normal_work;

/* Writes the average of the corners ring[i..j] (one smooth group) to each. */
static void smooth_group(const normal_work *w, const int32_t *ring, int32_t i, int32_t j) {
  double n[3] = {0, 0, 0};
  for (int32_t k = i; k <= j; k++) {
    const double *fn = &w->face[3 * (size_t)w->a->corner_face[ring[k]]];
    for (int d = 0; d < 3; d++) n[d] += w->weight[ring[k]] * fn[d];
  }
  const int has = unit(n);
  for (int32_t k = i; k <= j; k++) {
    const double *own = &w->face[3 * (size_t)w->a->corner_face[ring[k]]];
    for (int d = 0; d < 3; d++) w->out[3 * (size_t)ring[k] + d] = (float)(has ? n[d] : own[d]);
  }
}

/* 1 when the edge between corner c and the next corner counter-clockwise
 * around its vertex (c's incoming edge) is hard. */
static int hard_after(const normal_work *w, int32_t c) {
  return w->a->edge_feature[tk_corner_prev(w->m, w->a, c)];
}

/* The corners of one fan, fan[0..n-1] counter-clockwise (closed: the last
 * is followed by the first), cut into groups at hard edges. scratch holds n
 * ints. */
static void smooth_fan(const normal_work *w, const int32_t *fan, int32_t n, int closed,
                       int32_t *scratch) {
  int32_t first = 0;
  if (closed) { /* start after a hard edge, if there is one */
    int32_t k = 0;
    while (k < n && !hard_after(w, fan[k])) k++;
    if (k == n) {
      smooth_group(w, fan, 0, n - 1);
      return;
    }
    first = (k + 1) % n;
  }
  for (int32_t k = 0; k < n; k++) scratch[k] = fan[(first + k) % n];
  for (int32_t k = 0, start = 0; k < n; k++)
    if (k == n - 1 || hard_after(w, scratch[k])) {
      smooth_group(w, scratch, start, k);
      start = k + 1;
    }
}

static tk_status compute(const tk_ctx *ctx, const tk_mesh *m, const tk_adjacency *a,
                         tk_normal_weight weighting, float *out) {
  const size_t nf = (size_t)m->num_faces, nc = (size_t)m->num_corners;
  double *face = tk_alloc(ctx, sizeof(double) * 3 * (nf + 1));
  double *weight = tk_alloc(ctx, sizeof(double) * (nc + 1));
  int32_t *scratch = tk_alloc(ctx, sizeof(int32_t) * (nc + 1));
  if (!face || !weight || !scratch) {
    tk_free(ctx, face);
    tk_free(ctx, weight);
    tk_free(ctx, scratch);
    return TK_ERR_NO_MEMORY;
  }
  for (size_t f = 0; f < nf; f++) {
    double *n = &face[3 * f];
    tk__face_normal(m, (int32_t)f, n);
    const double area = 0.5 * sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    if (!unit(n)) n[0] = n[1] = n[2] = 0;
    for (int32_t c = m->face_start[f]; c < m->face_start[f + 1]; c++) {
      weight[c] = weighting == TK_NORMALS_BY_AREA ? area : corner_angle(m, a, c);
      if (a->edge[c] < 0) /* a degenerate face: its own normal */
        for (int d = 0; d < 3; d++) out[3 * (size_t)c + d] = (float)n[d];
    }
  }
  const normal_work w = {m, a, face, weight, out};
  for (int32_t v = 0; v < m->num_vertices; v++) {
    const int32_t end = a->ring_start[v + 1];
    for (int32_t i = a->ring_start[v]; i < end;) { /* fan by fan */
      int32_t j = i;
      while (j + 1 < end && tk_corner_ring_next(m, a, a->ring[j]) == a->ring[j + 1]) j++;
      const int closed = tk_corner_ring_next(m, a, a->ring[j]) == a->ring[i];
      smooth_fan(&w, &a->ring[i], j - i + 1, closed, scratch);
      i = j + 1;
    }
  }
  tk_free(ctx, face);
  tk_free(ctx, weight);
  tk_free(ctx, scratch);
  return TK_OK;
}

tk_status tk_mesh_normals(const tk_ctx *ctx, tk_mesh *m, const tk_normals_opts *opts) {
  tk_normals_opts o;
  tk_status st = take_opts(ctx, opts, &o);
  if (st) return st;
  if (!m) return tk__fail(ctx, TK_ERR_INVALID_ARG, "normals: no mesh");
  tk_adjacency a;
  if ((st = tk_mesh_adjacency(ctx, m, o.crease_angle, &a))) return st;
  const size_t nc = (size_t)m->num_corners;
  float *out = tk_alloc(ctx, sizeof(float) * 3 * (nc + 1));
  if (!out) st = tk__fail(ctx, TK_ERR_NO_MEMORY, "normals: out of memory");
  if (!st) st = compute(ctx, m, &a, o.weight, out);
  tk_adjacency_free(ctx, &a);
  if (st) {
    tk_free(ctx, out);
    return st;
  }
  if (o.keep_file_normals && m->corner_normal) {
    for (size_t c = 0; c < nc; c++) {
      float *keep = &m->corner_normal[3 * c];
      if (keep[0] == 0 && keep[1] == 0 && keep[2] == 0) memcpy(keep, &out[3 * c], 3 * sizeof(float));
    }
    tk_free(ctx, out);
    return TK_OK;
  }
  tk_free(ctx, m->corner_normal);
  m->corner_normal = out;
  return TK_OK;
}
