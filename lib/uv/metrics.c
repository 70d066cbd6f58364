/* Measuring any mesh's u-v (uv.h): charts, utilization and overlaps by
 * rasterizing at texel centres, flips, Sander's stretch. */
#include "uv_internal.h"

#include <string.h>

/* Union-find with path halving. */
static int32_t find(int32_t *parent, int32_t x) {
  while (parent[x] != x) parent[x] = parent[parent[x]], x = parent[x];
  return x;
}

static int same_uv(const float *a, const float *b) { return a[0] == b[0] && a[1] == b[1]; }

/* Texels of the triangle t (u-v in [0,1] units times res) whose centres it
 * covers (edges included): owner[] takes chart k, a texel already another
 * chart's counts once in *overlaps (owner -2 after). */
static void raster(const double t[3][2], int32_t res, int32_t k, int32_t *owner, int64_t *overlaps) {
  double x[3], y[3];
  for (int j = 0; j < 3; j++) x[j] = t[j][0] * res, y[j] = t[j][1] * res;
  double area = (x[1] - x[0]) * (y[2] - y[0]) - (x[2] - x[0]) * (y[1] - y[0]);
  if (area == 0) return;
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
      int32_t *o = &owner[(size_t)j * res + i];
      if (*o == -1) *o = k;
      else if (*o != k && *o != -2) (*overlaps)++, *o = -2;
    }
}

tk_status tk_uv_measure(const tk_ctx *ctx, const tk_mesh *m, int32_t res, tk_uv_metrics *out) {
  if (!m || !out) return tk__fail(ctx, TK_ERR_INVALID_ARG, "uv: no mesh");
  memset(out, 0, sizeof *out);
  if (res == 0) res = 2048;
  if (res < 0 || res > tk__max_dimension(ctx) || (uint64_t)res * res > tk__max_pixels(ctx))
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "uv: measuring resolution %d is out of range", (int)res);
  tk_status st = tk_mesh_validate(ctx, m);
  if (!st) st = tk__uv_check_positions(ctx, m);
  if (st) return st;
  if (!m->corner_uv) return tk__fail(ctx, TK_ERR_INVALID_ARG, "uv: the mesh has no u-v coordinates to measure");
  tk_adjacency adj;
  memset(&adj, 0, sizeof adj);
  if ((st = tk_mesh_adjacency(ctx, m, 180, &adj))) return st;
  const int32_t nf = m->num_faces;
  int32_t *parent = tk_alloc(ctx, ((size_t)nf + 1) * sizeof *parent);
  int32_t *owner = tk_alloc(ctx, (size_t)res * res * sizeof *owner);
  if (!parent || !owner) {
    tk_adjacency_free(ctx, &adj), tk_free(ctx, parent), tk_free(ctx, owner);
    return TK_ERR_NO_MEMORY;
  }
  for (int32_t f = 0; f < nf; f++) parent[f] = f;
  for (int32_t c = 0; c < m->num_corners; c++) {
    const int32_t o = adj.opposite[c];
    if (o < 0) continue;
    const float *uv = m->corner_uv;
    if (same_uv(uv + 2 * (size_t)c, uv + 2 * (size_t)tk_corner_next(m, &adj, o)) &&
        same_uv(uv + 2 * (size_t)tk_corner_next(m, &adj, c), uv + 2 * (size_t)o)) {
      const int32_t a = find(parent, adj.corner_face[c]), b = find(parent, adj.corner_face[o]);
      if (a != b) parent[a > b ? a : b] = a < b ? a : b;
    }
  }
  for (int32_t f = 0; f < nf; f++) out->charts += find(parent, f) == f;
  for (size_t i = 0; i < (size_t)res * res; i++) owner[i] = -1;
  double a3 = 0, a2 = 0, s2 = 0, mx = 0;
  for (int32_t c = 0; c < m->num_corners; c++) {
    const float *t = m->corner_uv + 2 * (size_t)c;
    out->outside += !(t[0] >= 0 && t[0] <= 1 && t[1] >= 0 && t[1] <= 1);
  }
  for (int32_t f = 0; f < nf; f++) {
    const int32_t first = m->face_start[f], k = find(parent, f);
    for (int32_t c = first + 1; c + 1 < m->face_start[f + 1]; c++) { /* a fan */
      const int32_t cs[3] = {first, c, c + 1};
      double Q[3][3], T[3][2], ar3, ar2, l2sq, maxsq;
      tk__uv_tri_positions(m, m->corner_vertex[cs[0]], m->corner_vertex[cs[1]], m->corner_vertex[cs[2]], Q);
      for (int j = 0; j < 3; j++) T[j][0] = m->corner_uv[2 * (size_t)cs[j]], T[j][1] = m->corner_uv[2 * (size_t)cs[j] + 1];
      tk__uv_tri_stretch(Q, T, &ar3, &ar2, &l2sq, &maxsq);
      raster(T, res, k, owner, &out->overlaps);
      if (!(ar3 > 0)) continue;
      if (ar2 < 0) out->flips++;
      if (!(ar2 > 0)) continue;
      a3 += ar3, a2 += ar2, s2 += ar3 * l2sq, mx = fmax(mx, maxsq);
    }
  }
  int64_t covered = 0;
  for (size_t i = 0; i < (size_t)res * res; i++) covered += owner[i] != -1;
  out->utilization = (double)covered / ((double)res * res);
  out->l2_stretch = a3 > 0 && a2 > 0 ? sqrt(s2 / a3) * sqrt(a2 / a3) : 1;
  out->max_stretch = a3 > 0 && a2 > 0 ? sqrt(mx) * sqrt(a2 / a3) : 1;
  tk_adjacency_free(ctx, &adj), tk_free(ctx, parent), tk_free(ctx, owner);
  return TK_OK;
}
