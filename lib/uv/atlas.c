/* Atlases (uv.h): charts grown over the half-edge adjacency, flattened one
 * by one (param.c), split where flattening fails, then packed (pack.c). */
#include "uv_internal.h"
#include "mesh_internal.h"

#include <stdlib.h>
#include <string.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* ---- growing charts: a binary heap of (cost, face), lowest first ---- */
typedef struct entry {
  double cost;
  int32_t face;
} entry;

static int before(const entry *a, const entry *b) { return a->cost < b->cost || (a->cost == b->cost && a->face < b->face); }

static void heap_push(entry *h, int32_t *n, entry e) {
  int32_t i = (*n)++;
  while (i > 0 && before(&e, &h[(i - 1) / 2])) h[i] = h[(i - 1) / 2], i = (i - 1) / 2;
  h[i] = e;
}

static entry heap_pop(entry *h, int32_t *n) {
  const entry top = h[0], last = h[--*n];
  int32_t i = 0;
  for (;;) {
    int32_t c = 2 * i + 1;
    if (c >= *n) break;
    if (c + 1 < *n && before(&h[c + 1], &h[c])) c++;
    if (!before(&h[c], &last)) break;
    h[i] = h[c], i = c;
  }
  if (*n > 0) h[i] = last;
  return top;
}

/* Whether charts may grow across corner c's edge. */
static int crossable(const tk_adjacency *adj, const uint8_t *seam, int32_t c) {
  return adj->edge_face[c] >= 0 && !adj->edge_feature[c] && !(seam && seam[c]);
}

/* Corner seams of the mesh's own u-v (edges without an opposite are cut
 * anyway). */
static uint8_t *find_seams(const tk_ctx *ctx, const tk_mesh *m, const tk_adjacency *adj) {
  uint8_t *seam = tk_calloc(ctx, (size_t)m->num_corners + 1, 1);
  for (int32_t c = 0; seam && c < m->num_corners; c++) seam[c] = (uint8_t)tk__uv_seam(m, adj, c);
  return seam;
}

/* Grows the charts: chart[f] for each face; *count of them. fn holds unit
 * face normals (zero for faces of no area, which every chart takes). */
static tk_status grow(const tk_ctx *ctx, const tk_mesh *m, const tk_adjacency *adj, const uint8_t *seam,
                      const double *fn, const double *fa, double cos_cone, int32_t *chart, int32_t *count) {
  const int32_t nf = m->num_faces;
  entry *h = tk_alloc(ctx, (3 * (size_t)nf + 1) * sizeof *h);
  if (!h) return TK_ERR_NO_MEMORY;
  for (int32_t f = 0; f < nf; f++) chart[f] = -1;
  int32_t k = 0;
  for (int32_t seed = 0; seed < nf; seed++) {
    if (chart[seed] >= 0) continue;
    double N[3] = {0, 0, 0};
    int32_t n = 0;
    heap_push(h, &n, (entry){0, seed});
    while (n > 0) {
      const entry e = heap_pop(h, &n);
      const int32_t f = e.face;
      if (chart[f] >= 0) continue;
      const double *nf3 = fn + 3 * (size_t)f;
      const double ln = sqrt(N[0] * N[0] + N[1] * N[1] + N[2] * N[2]);
      const int flat = nf3[0] == 0 && nf3[1] == 0 && nf3[2] == 0;
      if (f != seed && !flat && ln > 0 && (N[0] * nf3[0] + N[1] * nf3[1] + N[2] * nf3[2]) < cos_cone * ln) continue;
      chart[f] = k;
      for (int j = 0; j < 3; j++) N[j] += fa[f] * nf3[j];
      const double l2 = sqrt(N[0] * N[0] + N[1] * N[1] + N[2] * N[2]);
      for (int32_t c = m->face_start[f]; c < m->face_start[f + 1]; c++) {
        if (!crossable(adj, seam, c)) continue;
        const int32_t g = adj->edge_face[c];
        if (chart[g] >= 0) continue;
        const double *ng = fn + 3 * (size_t)g;
        const double cost = l2 > 0 ? 1 - (N[0] * ng[0] + N[1] * ng[1] + N[2] * ng[2]) / l2 : 0;
        heap_push(h, &n, (entry){cost, g});
      }
    }
    k++;
  }
  tk_free(ctx, h);
  *count = k;
  return TK_OK;
}

/* Smooths the charts' borders: a face with two or three of its edges on
 * one other chart (edges it may cross) joins that chart when its normal is
 * within the cone of that chart's mean; `passes` rounds. Then every chart
 * is cut into its connected parts (a face that moved may have been a
 * bridge), numbered in face order: *count. */
static tk_status smooth(const tk_ctx *ctx, const tk_mesh *m, const tk_adjacency *adj, const uint8_t *seam,
                        const double *fn, const double *fa, double cos_cone, int passes, int32_t *chart,
                        int32_t *count) {
  const int32_t nf = m->num_faces;
  double *N = tk_calloc(ctx, 3 * ((size_t)*count + 1), sizeof *N);
  int32_t *label = tk_alloc(ctx, ((size_t)nf + 1) * sizeof *label), *queue = tk_alloc(ctx, ((size_t)nf + 1) * sizeof *queue);
  if (!N || !label || !queue) return tk_free(ctx, N), tk_free(ctx, label), tk_free(ctx, queue), TK_ERR_NO_MEMORY;
  for (int32_t f = 0; f < nf; f++)
    for (int j = 0; j < 3; j++) N[3 * (size_t)chart[f] + j] += fa[f] * fn[3 * (size_t)f + j];
  for (int pass = 0; pass < passes; pass++)
    for (int32_t f = 0; f < nf; f++) {
      int32_t other[3], n = 0;
      for (int32_t c = m->face_start[f]; c < m->face_start[f + 1]; c++)
        if (crossable(adj, seam, c) && chart[adj->edge_face[c]] != chart[f]) other[n++] = chart[adj->edge_face[c]];
      int32_t to = -1;
      for (int i = 0; i < n && to < 0; i++)
        for (int j = i + 1; j < n; j++)
          if (other[i] == other[j]) to = other[i];
      if (to < 0) continue;
      const double *nx = N + 3 * (size_t)to, *nf3 = fn + 3 * (size_t)f;
      const double l = sqrt(nx[0] * nx[0] + nx[1] * nx[1] + nx[2] * nx[2]);
      if (l > 0 && nx[0] * nf3[0] + nx[1] * nf3[1] + nx[2] * nf3[2] < cos_cone * l) continue;
      for (int j = 0; j < 3; j++) N[3 * (size_t)chart[f] + j] -= fa[f] * nf3[j], N[3 * (size_t)to + j] += fa[f] * nf3[j];
      chart[f] = to;
    }
  /* connected parts */
  for (int32_t f = 0; f < nf; f++) label[f] = -1;
  int32_t k = 0;
  for (int32_t s = 0; s < nf; s++) {
    if (label[s] >= 0) continue;
    int32_t head = 0, tail = 0;
    label[s] = k, queue[tail++] = s;
    while (head < tail) {
      const int32_t f = queue[head++];
      for (int32_t c = m->face_start[f]; c < m->face_start[f + 1]; c++) {
        if (!crossable(adj, seam, c)) continue;
        const int32_t g = adj->edge_face[c];
        if (label[g] < 0 && chart[g] == chart[f]) label[g] = k, queue[tail++] = g;
      }
    }
    k++;
  }
  memcpy(chart, label, (size_t)nf * sizeof *chart);
  *count = k;
  tk_free(ctx, N), tk_free(ctx, label), tk_free(ctx, queue);
  return TK_OK;
}

/* ---- splitting a chart that did not flatten well ---- */
typedef struct keyed {
  double key;
  int32_t face;
} keyed;

static int cmp_keyed(const void *a, const void *b) {
  const keyed *x = a, *y = b;
  if (x->key != y->key) return x->key < y->key ? -1 : 1;
  return (x->face > y->face) - (x->face < y->face);
}

static void centroid(const tk_mesh *m, int32_t f, double c[3]) {
  c[0] = c[1] = c[2] = 0;
  for (int32_t k = m->face_start[f]; k < m->face_start[f + 1]; k++)
    for (int j = 0; j < 3; j++) c[j] += m->positions[3 * (size_t)m->corner_vertex[k] + j] / 3;
}

/* Cuts faces[0..n-1] in two halves across the centroids' principal axis
 * (by rank, so neither half is empty), then into connected parts; labels
 * (per mesh face, -1 outside) get each part's number from *next on. The
 * faces are reordered part by part; ends[] (n entries) get each part's end. */
static tk_status split(const tk_ctx *ctx, const tk_mesh *m, const tk_adjacency *adj, const uint8_t *seam,
                       int32_t *faces, int32_t n, int32_t *label, int32_t *parts, int32_t *ends) {
  keyed *kf = tk_alloc(ctx, (size_t)n * sizeof *kf);
  int32_t *queue = tk_alloc(ctx, (size_t)n * sizeof *queue);
  if (!kf || !queue) return tk_free(ctx, kf), tk_free(ctx, queue), TK_ERR_NO_MEMORY;
  double mean[3] = {0, 0, 0}, C[3][3] = {{0}};
  for (int32_t i = 0; i < n; i++) {
    double c[3];
    centroid(m, faces[i], c);
    for (int j = 0; j < 3; j++) mean[j] += c[j] / n;
  }
  for (int32_t i = 0; i < n; i++) {
    double c[3];
    centroid(m, faces[i], c);
    for (int j = 0; j < 3; j++)
      for (int k = 0; k < 3; k++) C[j][k] += (c[j] - mean[j]) * (c[k] - mean[k]);
  }
  int big = 0;
  for (int j = 1; j < 3; j++)
    if (C[j][j] > C[big][big]) big = j;
  double axis[3] = {0, 0, 0};
  axis[big] = 1;
  for (int it = 0; it < 16; it++) { /* power iteration from the widest axis */
    double y[3];
    for (int j = 0; j < 3; j++) y[j] = C[j][0] * axis[0] + C[j][1] * axis[1] + C[j][2] * axis[2];
    const double l = sqrt(y[0] * y[0] + y[1] * y[1] + y[2] * y[2]);
    if (!(l > 0)) break;
    for (int j = 0; j < 3; j++) axis[j] = y[j] / l;
  }
  for (int32_t i = 0; i < n; i++) {
    double c[3];
    centroid(m, faces[i], c);
    kf[i].key = c[0] * axis[0] + c[1] * axis[1] + c[2] * axis[2], kf[i].face = faces[i];
  }
  qsort(kf, (size_t)n, sizeof *kf, cmp_keyed);
  for (int32_t i = 0; i < n; i++) label[kf[i].face] = i < n / 2 ? -2 : -3; /* the two halves */
  /* connected parts of each half, in the order of their lowest-ranked face */
  int32_t out = 0;
  *parts = 0;
  for (int32_t i = 0; i < n; i++) {
    const int32_t s = kf[i].face;
    if (label[s] >= 0) continue;
    const int32_t half = label[s];
    int32_t head = 0, tail = 0;
    label[s] = *parts, queue[tail++] = s;
    while (head < tail) {
      const int32_t f = queue[head++];
      faces[out++] = f;
      for (int32_t c = m->face_start[f]; c < m->face_start[f + 1]; c++) {
        if (!crossable(adj, seam, c)) continue;
        const int32_t g = adj->edge_face[c];
        if (label[g] == half) label[g] = *parts, queue[tail++] = g;
      }
    }
    ends[(*parts)++] = out;
  }
  for (int32_t i = 0; i < n; i++) label[faces[i]] = -1;
  tk_free(ctx, kf), tk_free(ctx, queue);
  return TK_OK;
}

/* Flattens every chart, splitting those that fail, round after round; the
 * accepted charts go to *out in the order they are accepted. */
static tk_status flatten_all(const tk_ctx *ctx, const tk_mesh *m, const tk_adjacency *adj, const uint8_t *seam,
                             tk__uv_charts *cur, double max_stretch, double *uv, tk__uv_charts *out,
                             int32_t *splits) {
  const int32_t nf = m->num_faces;
  tk__uv_charts next = {0, NULL, NULL};
  int32_t *label = tk_alloc(ctx, (size_t)nf * sizeof *label);
  int32_t *ends = tk_alloc(ctx, ((size_t)nf + 1) * sizeof *ends);
  uint8_t *ok = tk_alloc(ctx, (size_t)nf + 1);
  next.start = tk_alloc(ctx, ((size_t)nf + 1) * sizeof *next.start);
  next.faces = tk_alloc(ctx, ((size_t)nf + 1) * sizeof *next.faces);
  out->start = tk_alloc(ctx, ((size_t)nf + 1) * sizeof *out->start);
  out->faces = tk_alloc(ctx, ((size_t)nf + 1) * sizeof *out->faces);
  out->count = 0;
  tk_status st = TK_OK;
  if (!label || !ends || !ok || !next.start || !next.faces || !out->start || !out->faces) st = TK_ERR_NO_MEMORY;
  for (int32_t f = 0; !st && f < nf; f++) label[f] = -1;
  if (!st) out->start[0] = 0;
  *splits = 0;
  while (!st && cur->count > 0) {
    int failed = 0;
#pragma omp parallel for schedule(dynamic, 1) num_threads(tk__threads_for(ctx, cur->start[cur->count], 4096)) reduction(| : failed)
    for (int32_t k = 0; k < cur->count; k++) {
      int32_t flips;
      double l2;
      const int32_t n = cur->start[k + 1] - cur->start[k];
      if (tk__uv_flatten(ctx, m, cur->faces + cur->start[k], n, uv, &flips, &l2)) failed = 1, ok[k] = 0;
      else ok[k] = n == 1 || (flips == 0 && l2 <= max_stretch);
    }
    if (failed) {
      st = TK_ERR_NO_MEMORY;
      break;
    }
    next.count = 0, next.start[0] = 0;
    int32_t nn = 0;
    for (int32_t k = 0; !st && k < cur->count; k++) {
      int32_t *fs = cur->faces + cur->start[k];
      const int32_t n = cur->start[k + 1] - cur->start[k];
      if (ok[k]) {
        memcpy(out->faces + out->start[out->count], fs, (size_t)n * sizeof *fs);
        out->start[out->count + 1] = out->start[out->count] + n;
        out->count++;
        continue;
      }
      (*splits)++;
      int32_t parts;
      st = split(ctx, m, adj, seam, fs, n, label, &parts, ends);
      for (int32_t p = 0; !st && p < parts; p++) {
        const int32_t from = p ? ends[p - 1] : 0;
        memcpy(next.faces + nn, fs + from, (size_t)(ends[p] - from) * sizeof *fs);
        nn += ends[p] - from;
        next.start[++next.count] = nn;
      }
    }
    tk__uv_charts t = *cur;
    *cur = next, next = t;
  }
  tk_free(ctx, label), tk_free(ctx, ends), tk_free(ctx, ok), tk_free(ctx, next.start), tk_free(ctx, next.faces);
  return st;
}

tk_status tk_uv_atlas(const tk_ctx *ctx, tk_mesh *m, const tk_uv_atlas_opts *opts_in, tk_uv_atlas_info *info) {
  tk_uv_atlas_opts o;
  tk__opts_take(&o, sizeof o, opts_in, sizeof o);
  if (!m) return tk__fail(ctx, TK_ERR_INVALID_ARG, "uv: no mesh");
  if (!(o.feature_angle >= 0 && o.feature_angle <= 180))
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "uv: opts.feature_angle %g is not 0..180 degrees", o.feature_angle);
  if (!(o.cone_angle >= 0 && o.cone_angle <= 90))
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "uv: opts.cone_angle %g is not 0..90 degrees", o.cone_angle);
  if (o.resolution < 0 || o.resolution > tk__max_dimension(ctx))
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "uv: opts.resolution %d is not 0..%d", (int)o.resolution,
                    (int)tk__max_dimension(ctx));
  if (o.padding > 1024) return tk__fail(ctx, TK_ERR_INVALID_ARG, "uv: opts.padding %d is over 1024", (int)o.padding);
  if (!(o.texel_density >= 0) || !isfinite(o.texel_density))
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "uv: opts.texel_density %g is not a positive number", o.texel_density);
  if (!(o.max_stretch == 0 || o.max_stretch >= 1) || !isfinite(o.max_stretch))
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "uv: opts.max_stretch %g is under 1", o.max_stretch);
  if (o.max_atlases < 0 || o.max_atlases > 100)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "uv: opts.max_atlases %d is not 0..100", (int)o.max_atlases);
  if (o.feature_angle == 0) o.feature_angle = 60;
  if (o.cone_angle == 0) o.cone_angle = 60;
  if (o.resolution == 0) o.resolution = 1024;
  o.padding = o.padding == 0 ? 2 : o.padding < 0 ? 0 : o.padding;
  if (o.max_stretch == 0) o.max_stretch = 1.02;
  tk_status st = tk_mesh_validate(ctx, m);
  if (!st) st = tk__uv_check_positions(ctx, m);
  for (int32_t f = 0; !st && f < m->num_faces; f++)
    if (m->face_start[f + 1] - m->face_start[f] != 3) {
      st = tk_mesh_triangulate(ctx, m, m);
      break;
    }
  if (st) return st;
  const int32_t nf = m->num_faces;
  tk_adjacency adj;
  memset(&adj, 0, sizeof adj);
  if ((st = tk_mesh_adjacency(ctx, m, o.feature_angle, &adj))) return st;
  uint8_t *seam = o.keep_seams && m->corner_uv ? find_seams(ctx, m, &adj) : NULL;
  double *fn = tk_alloc(ctx, (3 * (size_t)nf + 1) * sizeof *fn), *fa = tk_alloc(ctx, ((size_t)nf + 1) * sizeof *fa);
  double *uv = tk_calloc(ctx, 6 * (size_t)nf + 1, sizeof *uv);
  int32_t *chart = tk_alloc(ctx, ((size_t)nf + 1) * sizeof *chart);
  tk__uv_charts cur = {0, tk_alloc(ctx, ((size_t)nf + 2) * sizeof(int32_t)), tk_alloc(ctx, ((size_t)nf + 1) * sizeof(int32_t))};
  tk__uv_charts done = {0, NULL, NULL};
  if (!fn || !fa || !uv || !chart || !cur.start || !cur.faces || (o.keep_seams && m->corner_uv && !seam))
    st = TK_ERR_NO_MEMORY;
  for (int32_t f = 0; !st && f < nf; f++) {
    double n[3];
    tk__face_normal(m, f, n);
    const double l = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    double emax = 0; /* no area next to its edges: no normal */
    for (int32_t c = m->face_start[f]; c < m->face_start[f + 1]; c++) {
      const float *p = m->positions + 3 * (size_t)m->corner_vertex[c];
      const float *q = m->positions + 3 * (size_t)m->corner_vertex[c + 1 < m->face_start[f + 1] ? c + 1 : m->face_start[f]];
      emax = fmax(emax, (double)(p[0] - q[0]) * (p[0] - q[0]) + (double)(p[1] - q[1]) * (p[1] - q[1]) +
                            (double)(p[2] - q[2]) * (p[2] - q[2]));
    }
    const int none = !(l > 1e-12 * emax);
    for (int j = 0; j < 3; j++) fn[3 * (size_t)f + j] = none ? 0 : n[j] / l;
    fa[f] = none ? 0 : 0.5 * l;
  }
  if (!st) st = grow(ctx, m, &adj, seam, fn, fa, cos(o.cone_angle * M_PI / 180), chart, &cur.count);
  if (!st) st = smooth(ctx, m, &adj, seam, fn, fa, cos(o.cone_angle * M_PI / 180), 3, chart, &cur.count);
  if (!st) { /* faces by chart: a counting sort */
    memset(cur.start, 0, ((size_t)cur.count + 2) * sizeof *cur.start);
    for (int32_t f = 0; f < nf; f++) cur.start[chart[f] + 2]++;
    for (int32_t k = 0; k < cur.count; k++) cur.start[k + 2] += cur.start[k + 1];
    for (int32_t f = 0; f < nf; f++) cur.faces[cur.start[chart[f] + 1]++] = f;
  }
  int32_t splits = 0;
  if (!st) st = flatten_all(ctx, m, &adj, seam, &cur, o.max_stretch, uv, &done, &splits);
  tk_uv_atlas_info inf;
  memset(&inf, 0, sizeof inf);
  if (!st) st = tk__uv_pack(ctx, m, &done, uv, &o, &inf);
  inf.charts = done.count, inf.splits = splits;
  if (!st && info) *info = inf;
  tk_adjacency_free(ctx, &adj);
  tk_free(ctx, seam), tk_free(ctx, fn), tk_free(ctx, fa), tk_free(ctx, uv), tk_free(ctx, chart);
  tk_free(ctx, cur.start), tk_free(ctx, cur.faces), tk_free(ctx, done.start), tk_free(ctx, done.faces);
  return st;
}
