/* The half-edge adjacency of a tk_mesh (see mesh.h): opposite half-edges
 * found through a hash of the edges' vertex pairs, boundary and non-manifold
 * edges, feature edges by the angle between face normals, and vertex
 * one-rings ordered fan by fan. Every step is linear in the corners. */
#include "mesh_internal.h"

#include <math.h>
#include <string.h>

void tk_adjacency_free(const tk_ctx *ctx, tk_adjacency *adj) {
  if (!adj) return;
  tk_free(ctx, adj->edge_face);
  tk_free(ctx, adj->edge_feature);
  tk_free(ctx, adj->opposite);
  tk_free(ctx, adj->edge);
  tk_free(ctx, adj->corner_face);
  tk_free(ctx, adj->ring_start);
  tk_free(ctx, adj->ring);
  memset(adj, 0, sizeof *adj);
}

/* ---- edges by vertex pair --------------------------------------------- */

/* Open addressing: slot_key[i] the pair (lo << 32 | hi), slot_edge[i] its
 * edge number, -1 when empty. */
typedef struct edge_table {
  uint64_t *key;
  int32_t *edge;
  uint64_t mask;
  int shift;
} edge_table;

static tk_status table_init(const tk_ctx *ctx, edge_table *t, size_t half_edges) {
  size_t cap = 16;
  int bits = 4;
  while (cap < 2 * half_edges) cap *= 2, bits++;
  t->key = tk_alloc(ctx, cap * sizeof(uint64_t));
  t->edge = tk_alloc(ctx, cap * sizeof(int32_t));
  if (!t->key || !t->edge) return TK_ERR_NO_MEMORY;
  memset(t->edge, 0xff, cap * sizeof(int32_t));
  t->mask = cap - 1;
  t->shift = 64 - bits;
  return TK_OK;
}

/* The edge of pair key, numbered *count (then incremented) when new. */
static int32_t table_edge(edge_table *t, uint64_t key, int32_t *count) {
  uint64_t i = (key * 0x9e3779b97f4a7c15ull) >> t->shift;
  for (;; i = (i + 1) & t->mask) {
    if (t->edge[i] < 0) {
      t->key[i] = key;
      return t->edge[i] = (*count)++;
    }
    if (t->key[i] == key) return t->edge[i];
  }
}

/* ---- the steps ---------------------------------------------------------- */

static tk_status check_input(const tk_ctx *ctx, const tk_mesh *m, double feature_angle) {
  tk_status st = tk_mesh_validate(ctx, m);
  if (st) return st;
  if (!(feature_angle >= 0 && feature_angle <= 180))
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "adjacency: feature angle %g is not 0..180 degrees",
                    feature_angle);
  for (int32_t v = 0; v < m->num_vertices; v++) {
    const float *p = &m->positions[3 * (size_t)v];
    if (!isfinite(p[0]) || !isfinite(p[1]) || !isfinite(p[2]))
      return tk__fail(ctx, TK_ERR_INVALID_ARG, "adjacency: vertex %d is at (%g %g %g), not a finite point",
                      v, (double)p[0], (double)p[1], (double)p[2]);
  }
  return TK_OK;
}

/* Numbers the edges (adj->edge) of the faces not marked degenerate. */
static tk_status number_edges(const tk_ctx *ctx, const tk_mesh *m, const uint8_t *degenerate,
                              tk_adjacency *adj) {
  edge_table t = {0};
  tk_status st = table_init(ctx, &t, (size_t)m->num_corners);
  if (!st)
    for (int32_t f = 0; f < m->num_faces; f++)
      for (int32_t c = m->face_start[f]; c < m->face_start[f + 1]; c++) {
        if (degenerate[f]) {
          adj->edge[c] = -1;
          continue;
        }
        uint32_t a = (uint32_t)m->corner_vertex[c];
        uint32_t b = (uint32_t)m->corner_vertex[tk_corner_next(m, adj, c)];
        uint64_t key = a < b ? (uint64_t)a << 32 | b : (uint64_t)b << 32 | a;
        adj->edge[c] = table_edge(&t, key, &adj->num_edges);
      }
  tk_free(ctx, t.key);
  tk_free(ctx, t.edge);
  return st;
}

/* Groups the half-edges by edge (a counting sort) and pairs the opposite
 * ones; counts boundary and non-manifold edges. */
static tk_status pair_half_edges(const tk_ctx *ctx, const tk_mesh *m, tk_adjacency *adj) {
  const int32_t ne = adj->num_edges, nc = m->num_corners;
  int32_t *start = tk_calloc(ctx, (size_t)ne + 2, sizeof(int32_t));
  int32_t *list = tk_alloc(ctx, sizeof(int32_t) * ((size_t)nc + 1));
  if (!start || !list) {
    tk_free(ctx, start);
    tk_free(ctx, list);
    return TK_ERR_NO_MEMORY;
  }
  for (int32_t c = 0; c < nc; c++)
    if (adj->edge[c] >= 0) start[adj->edge[c] + 2]++;
  for (int32_t e = 0; e < ne; e++) start[e + 2] += start[e + 1];
  for (int32_t c = 0; c < nc; c++)
    if (adj->edge[c] >= 0) list[start[adj->edge[c] + 1]++] = c;
  /* now edge e's half-edges are list[start[e] .. start[e+1]-1] */
  for (int32_t c = 0; c < nc; c++) adj->opposite[c] = -1;
  for (int32_t e = 0; e < ne; e++) {
    const int32_t n = start[e + 1] - start[e], *h = &list[start[e]];
    if (n == 1) {
      adj->num_boundary_edges++;
    } else if (n == 2 && m->corner_vertex[h[0]] != m->corner_vertex[h[1]]) {
      adj->opposite[h[0]] = h[1];
      adj->opposite[h[1]] = h[0];
    } else {
      adj->num_nonmanifold_edges++;
    }
  }
  tk_free(ctx, start);
  tk_free(ctx, list);
  return TK_OK;
}

/* edge_face and edge_feature of every corner, and the feature count. */
static tk_status mark_features(const tk_ctx *ctx, const tk_mesh *m, double feature_angle,
                               tk_adjacency *adj) {
  double *normal = tk_alloc(ctx, sizeof(double) * 3 * ((size_t)m->num_faces + 1));
  if (!normal) return TK_ERR_NO_MEMORY;
  for (int32_t f = 0; f < m->num_faces; f++) {
    double *n = &normal[3 * (size_t)f];
    tk__face_normal(m, f, n);
    const double len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    if (len > 0) n[0] /= len, n[1] /= len, n[2] /= len;
  }
  const double cos_limit = cos(feature_angle * (3.14159265358979323846 / 180.0));
  for (int32_t c = 0; c < m->num_corners; c++) {
    const int32_t o = adj->opposite[c], f = adj->corner_face[c];
    const int32_t g = o >= 0 ? adj->corner_face[o] : -1;
    adj->edge_face[c] = g;
    int feature = 1;
    if (g >= 0) {
      const double *a = &normal[3 * (size_t)f], *b = &normal[3 * (size_t)g];
      feature = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] < cos_limit;
    }
    adj->edge_feature[c] = (uint8_t)feature;
    /* each edge once: a paired one from its lower corner, the others are
     * counted below from their edge numbers */
    if (g >= 0 && c < o) adj->num_feature_edges += feature;
  }
  adj->num_feature_edges += adj->num_boundary_edges + adj->num_nonmanifold_edges;
  tk_free(ctx, normal);
  return TK_OK;
}

/* The corners at each vertex (a counting sort), then each vertex's corners
 * reordered fan by fan: from a corner with no face clockwise of it (an open
 * fan's first), or any corner of a closed fan, counter-clockwise. */
static tk_status build_rings(const tk_ctx *ctx, const tk_mesh *m, tk_adjacency *adj) {
  const int32_t nv = m->num_vertices, nc = m->num_corners;
  int32_t *start = adj->ring_start;
  int32_t *bucket = tk_alloc(ctx, sizeof(int32_t) * ((size_t)nc + 1));
  uint8_t *done = tk_calloc(ctx, (size_t)nc + 1, 1);
  if (!bucket || !done) {
    tk_free(ctx, bucket);
    tk_free(ctx, done);
    return TK_ERR_NO_MEMORY;
  }
  memset(start, 0, sizeof(int32_t) * ((size_t)nv + 1));
  for (int32_t c = 0; c < nc; c++)
    if (adj->edge[c] >= 0) start[m->corner_vertex[c] + 1]++;
  for (int32_t v = 0; v < nv; v++) start[v + 1] += start[v];
  int32_t *fill = adj->ring; /* borrowed as cursors, then overwritten */
  memcpy(fill, start, sizeof(int32_t) * (size_t)nv);
  for (int32_t c = 0; c < nc; c++)
    if (adj->edge[c] >= 0) bucket[fill[m->corner_vertex[c]]++] = c;
  for (int32_t v = 0; v < nv; v++) {
    int32_t out = start[v], fans = 0;
    for (int32_t i = start[v]; i < start[v + 1]; i++) {
      const int32_t c = bucket[i];
      if (done[c]) continue;
      /* back (clockwise) to the fan's first corner, or round to c */
      int32_t first = c;
      for (int32_t o; (o = adj->opposite[first]) >= 0;) {
        const int32_t before = tk_corner_next(m, adj, o);
        first = before;
        if (first == c) break; /* round a closed fan: start at c */
      }
      for (int32_t k = first; k >= 0 && !done[k]; k = tk_corner_ring_next(m, adj, k)) {
        done[k] = 1;
        adj->ring[out++] = k;
      }
      fans++;
    }
    adj->num_nonmanifold_vertices += fans > 1;
    adj->num_isolated_vertices += fans == 0;
  }
  tk_free(ctx, bucket);
  tk_free(ctx, done);
  return TK_OK;
}

tk_status tk_mesh_adjacency(const tk_ctx *ctx, const tk_mesh *m, double feature_angle,
                            tk_adjacency *out) {
  if (!out) return tk__fail(ctx, TK_ERR_INVALID_ARG, "adjacency: no output");
  memset(out, 0, sizeof *out);
  tk_status st = check_input(ctx, m, feature_angle);
  if (st) return st;
  const size_t nc = (size_t)m->num_corners + 1, nv = (size_t)m->num_vertices + 1;
  tk_adjacency a = {.num_corners = m->num_corners, .num_vertices = m->num_vertices};
  uint8_t *degenerate = tk_alloc(ctx, (size_t)m->num_faces + 1);
  a.edge_face = tk_alloc(ctx, sizeof(int32_t) * nc);
  a.edge_feature = tk_alloc(ctx, nc);
  a.opposite = tk_alloc(ctx, sizeof(int32_t) * nc);
  a.edge = tk_alloc(ctx, sizeof(int32_t) * nc);
  a.corner_face = tk_alloc(ctx, sizeof(int32_t) * nc);
  a.ring_start = tk_alloc(ctx, sizeof(int32_t) * nv);
  a.ring = tk_alloc(ctx, sizeof(int32_t) * (nc > nv ? nc : nv));
  if (!degenerate || !a.edge_face || !a.edge_feature || !a.opposite || !a.edge || !a.corner_face ||
      !a.ring_start || !a.ring)
    st = TK_ERR_NO_MEMORY;
  if (!st) st = tk__mesh_degenerate_faces(ctx, m, degenerate, &a.num_degenerate_faces);
  if (!st) {
    for (int32_t f = 0; f < m->num_faces; f++)
      for (int32_t c = m->face_start[f]; c < m->face_start[f + 1]; c++) a.corner_face[c] = f;
    st = number_edges(ctx, m, degenerate, &a);
  }
  if (!st) st = pair_half_edges(ctx, m, &a);
  if (!st) st = mark_features(ctx, m, feature_angle, &a);
  if (!st) st = build_rings(ctx, m, &a);
  tk_free(ctx, degenerate);
  if (st) {
    tk_adjacency_free(ctx, &a);
    return st == TK_ERR_NO_MEMORY ? tk__fail(ctx, st, "adjacency: out of memory") : st;
  }
  *out = a;
  return TK_OK;
}
