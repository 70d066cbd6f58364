/* Measuring any mesh's u-v (uv.h): charts, utilization and overlaps by
 * rasterizing at texel centres, flips, Sander's stretch. */
#include "uv_internal.h"

#include <string.h>

/* Union-find with path halving. */
static int32_t find(int32_t *parent, int32_t x) {
  while (parent[x] != x) parent[x] = parent[parent[x]], x = parent[x];
  return x;
}

tk_status tk__uv_chart_labels(const tk_ctx *ctx, const tk_mesh *m, const tk_adjacency *adj, int32_t *chart,
                              int32_t *count) {
  const int32_t nf = m->num_faces;
  int32_t *parent = tk_alloc(ctx, ((size_t)nf + 1) * sizeof *parent);
  if (!parent) return TK_ERR_NO_MEMORY;
  for (int32_t f = 0; f < nf; f++) parent[f] = f;
  for (int32_t c = 0; c < m->num_corners; c++)
    if (!tk__uv_seam(m, adj, c)) {
      const int32_t a = find(parent, adj->corner_face[c]), b = find(parent, adj->corner_face[adj->opposite[c]]);
      if (a != b) parent[a > b ? a : b] = a < b ? a : b;
    }
  *count = 0;
  for (int32_t f = 0; f < nf; f++) chart[f] = find(parent, f) == f ? (*count)++ : chart[find(parent, f)];
  tk_free(ctx, parent);
  return TK_OK;
}

/* The texels of the triangle t (u-v) whose centres it covers, edges
 * included, at res a side (texel rows from v = 0 up). */
static void raster(const double t[3][2], int32_t res, int32_t face, const int32_t *chart, int32_t *face_at,
                   uint8_t *clash, int64_t *overlaps) {
  double x[3], y[3];
  for (int j = 0; j < 3; j++) x[j] = t[j][0] * res, y[j] = t[j][1] * res;
  const double area = (x[1] - x[0]) * (y[2] - y[0]) - (x[2] - x[0]) * (y[1] - y[0]);
  if (area == 0 || !isfinite(area)) return;
  const double s = area > 0 ? 1 : -1;
  const double lx = fmin(x[0], fmin(x[1], x[2])), hx = fmax(x[0], fmax(x[1], x[2]));
  const double ly = fmin(y[0], fmin(y[1], y[2])), hy = fmax(y[0], fmax(y[1], y[2]));
  const int32_t i0 = (int32_t)fmax(0, ceil(lx - 0.5)), i1 = (int32_t)fmin(res - 1, floor(hx - 0.5));
  const int32_t j0 = (int32_t)fmax(0, ceil(ly - 0.5)), j1 = (int32_t)fmin(res - 1, floor(hy - 0.5));
  for (int32_t j = j0; j <= j1; j++)
    for (int32_t i = i0; i <= i1; i++) {
      const double px = i + 0.5, py = j + 0.5;
      int in = 1;
      for (int e = 0; e < 3 && in; e++) {
        const int a = e, b = (e + 1) % 3;
        in = s * ((x[b] - x[a]) * (py - y[a]) - (y[b] - y[a]) * (px - x[a])) >= 0;
      }
      if (!in) continue;
      const size_t k = (size_t)j * res + i;
      if (face_at[k] >= 0 && chart[face_at[k]] != chart[face] && !clash[k]) clash[k] = 1, (*overlaps)++;
      face_at[k] = face;
    }
}

tk_status tk__uv_cover(const tk_mesh *m, int32_t res, const int32_t *chart, int32_t *face_at, uint8_t *clash,
                       int64_t *overlaps) {
  *overlaps = 0;
  for (size_t i = 0; i < (size_t)res * res; i++) face_at[i] = -1, clash[i] = 0;
  for (int32_t f = 0; f < m->num_faces; f++) {
    const int32_t first = m->face_start[f];
    for (int32_t c = first + 1; c + 1 < m->face_start[f + 1]; c++) { /* a fan */
      const int32_t cs[3] = {first, c, c + 1};
      double T[3][2];
      for (int j = 0; j < 3; j++) T[j][0] = m->corner_uv[2 * (size_t)cs[j]], T[j][1] = m->corner_uv[2 * (size_t)cs[j] + 1];
      raster(T, res, f, chart, face_at, clash, overlaps);
    }
  }
  return TK_OK;
}

tk_status tk__uv_check_measurable(const tk_ctx *ctx, const tk_mesh *m, int32_t res) {
  if (!m) return tk__fail(ctx, TK_ERR_INVALID_ARG, "uv: no mesh");
  tk_status st = tk__image_check_size_of(ctx, "uv: measuring", res, res, 2, TK_FORMAT_F32, NULL); /* face_at + clash */
  if (!st) st = tk_mesh_validate(ctx, m);
  if (!st) st = tk__uv_check_positions(ctx, m);
  if (!st && !m->corner_uv) st = tk__fail(ctx, TK_ERR_INVALID_ARG, "uv: the mesh has no u-v coordinates");
  return st;
}

tk_status tk__uv_face_stretch(const tk_mesh *m, int32_t f, double *a3, double *a2, double *l2sq, double *maxsq,
                              int32_t *flips) {
  *a3 = *a2 = *l2sq = *maxsq = 0;
  const int32_t first = m->face_start[f];
  for (int32_t c = first + 1; c + 1 < m->face_start[f + 1]; c++) { /* a fan */
    const int32_t cs[3] = {first, c, c + 1};
    double Q[3][3], T[3][2], ar3, ar2, l2, mx;
    tk__uv_tri_positions(m, m->corner_vertex[cs[0]], m->corner_vertex[cs[1]], m->corner_vertex[cs[2]], Q);
    for (int j = 0; j < 3; j++) T[j][0] = m->corner_uv[2 * (size_t)cs[j]], T[j][1] = m->corner_uv[2 * (size_t)cs[j] + 1];
    tk__uv_tri_stretch(Q, T, &ar3, &ar2, &l2, &mx);
    if (!(ar3 > 0)) continue;
    if (ar2 < 0) (*flips)++;
    if (!(ar2 > 0)) continue;
    *a3 += ar3, *a2 += ar2, *l2sq += ar3 * l2, *maxsq = fmax(*maxsq, mx);
  }
  return TK_OK;
}

tk_status tk_uv_measure(const tk_ctx *ctx, const tk_mesh *m, int32_t res, tk_uv_metrics *out) {
  if (!out) return tk__fail(ctx, TK_ERR_INVALID_ARG, "uv: no metrics to fill");
  memset(out, 0, sizeof *out);
  if (res == 0) res = 2048;
  tk_status st = tk__uv_check_measurable(ctx, m, res);
  if (st) return st;
  tk_adjacency adj;
  memset(&adj, 0, sizeof adj);
  if ((st = tk_mesh_adjacency(ctx, m, 180, &adj))) return st;
  const int32_t nf = m->num_faces;
  int32_t *chart = tk_alloc(ctx, ((size_t)nf + 1) * sizeof *chart);
  int32_t *face_at = tk_alloc(ctx, (size_t)res * res * sizeof *face_at);
  uint8_t *clash = tk_alloc(ctx, (size_t)res * res);
  if (!chart || !face_at || !clash) st = TK_ERR_NO_MEMORY;
  if (!st) st = tk__uv_chart_labels(ctx, m, &adj, chart, &out->charts);
  if (!st) st = tk__uv_cover(m, res, chart, face_at, clash, &out->overlaps);
  if (!st) {
    for (int32_t c = 0; c < m->num_corners; c++) {
      const float *t = m->corner_uv + 2 * (size_t)c;
      out->outside += !(t[0] >= 0 && t[0] <= 1 && t[1] >= 0 && t[1] <= 1);
    }
    double a3 = 0, a2 = 0, s2 = 0, mx = 0;
    for (int32_t f = 0; f < nf; f++) {
      double fa3, fa2, fl2, fmx;
      tk__uv_face_stretch(m, f, &fa3, &fa2, &fl2, &fmx, &out->flips);
      a3 += fa3, a2 += fa2, s2 += fl2, mx = fmax(mx, fmx);
    }
    int64_t covered = 0;
    for (size_t i = 0; i < (size_t)res * res; i++) covered += face_at[i] >= 0;
    out->utilization = (double)covered / ((double)res * res);
    out->l2_stretch = a3 > 0 && a2 > 0 ? sqrt(s2 / a3) * sqrt(a2 / a3) : 1;
    out->max_stretch = a3 > 0 && a2 > 0 ? sqrt(mx) * sqrt(a2 / a3) : 1;
  }
  tk_adjacency_free(ctx, &adj), tk_free(ctx, chart), tk_free(ctx, face_at), tk_free(ctx, clash);
  return st;
}
