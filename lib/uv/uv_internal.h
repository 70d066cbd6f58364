/* Internals of lib/uv shared between its files (tk__uv names). */
#ifndef TEXKIT_UV_INTERNAL_H
#define TEXKIT_UV_INTERNAL_H

#include "internal.h"
#include "texkit/uv.h"

#include <math.h>

/* Charts as lists of faces: chart k is faces[start[k] .. start[k+1]-1]. */
typedef struct tk__uv_charts {
  int32_t count;
  int32_t *start; /* count + 1 */
  int32_t *faces;
} tk__uv_charts;

/* Sander et al.'s stretch of one triangle: q its corners' positions, t their
 * u-v. *area3 the surface area, *area2 the signed u-v area (clockwise
 * negative), *l2sq the mean squared singular value (a + c) / 2 of the map
 * from u-v to the surface, *maxsq the larger squared singular value; the
 * last two are 0 when area2 is not positive. */
static inline void tk__uv_tri_stretch(const double q[3][3], const double t[3][2], double *area3, double *area2,
                                      double *l2sq, double *maxsq) {
  double e1[3], e2[3], n[3];
  for (int k = 0; k < 3; k++) e1[k] = q[1][k] - q[0][k], e2[k] = q[2][k] - q[0][k];
  n[0] = e1[1] * e2[2] - e1[2] * e2[1], n[1] = e1[2] * e2[0] - e1[0] * e2[2], n[2] = e1[0] * e2[1] - e1[1] * e2[0];
  *area3 = 0.5 * sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  const double A = 0.5 * ((t[1][0] - t[0][0]) * (t[2][1] - t[0][1]) - (t[2][0] - t[0][0]) * (t[1][1] - t[0][1]));
  *area2 = A;
  *l2sq = *maxsq = 0;
  if (!(A > 0)) return;
  double Ss[3], St[3];
  for (int k = 0; k < 3; k++) {
    Ss[k] = (q[0][k] * (t[1][1] - t[2][1]) + q[1][k] * (t[2][1] - t[0][1]) + q[2][k] * (t[0][1] - t[1][1])) / (2 * A);
    St[k] = (q[0][k] * (t[2][0] - t[1][0]) + q[1][k] * (t[0][0] - t[2][0]) + q[2][k] * (t[1][0] - t[0][0])) / (2 * A);
  }
  const double a = Ss[0] * Ss[0] + Ss[1] * Ss[1] + Ss[2] * Ss[2];
  const double b = Ss[0] * St[0] + Ss[1] * St[1] + Ss[2] * St[2];
  const double c = St[0] * St[0] + St[1] * St[1] + St[2] * St[2];
  *l2sq = 0.5 * (a + c);
  *maxsq = 0.5 * ((a + c) + sqrt((a - c) * (a - c) + 4 * b * b));
}

/* A triangle's positions as doubles. */
static inline void tk__uv_tri_positions(const tk_mesh *m, int32_t v0, int32_t v1, int32_t v2, double q[3][3]) {
  const int32_t v[3] = {v0, v1, v2};
  for (int j = 0; j < 3; j++)
    for (int k = 0; k < 3; k++) q[j][k] = m->positions[3 * (size_t)v[j] + k];
}

/* Flattens one chart of a triangle mesh (LSCM, param.c): writes the u-v of
 * face f's corners to uv[6 f .. 6 f + 5], scaled so the chart's u-v area is
 * its surface area. *flips gets its triangles of non-zero area turned
 * clockwise or flat, *l2 its L2 stretch. Thread-safe; allocates through
 * ctx. */
TK_INTERNAL tk_status tk__uv_flatten(const tk_ctx *ctx, const tk_mesh *m, const int32_t *faces, int32_t nf,
                                     double *uv, int32_t *flips, double *l2);

/* Packs the charts (pack.c): uv as tk__uv_flatten left it (6 per face),
 * every chart turned to its smallest bounding rectangle and placed; writes
 * mesh->corner_uv (allocated) in [0, 1]. */
TK_INTERNAL tk_status tk__uv_pack(const tk_ctx *ctx, tk_mesh *m, const tk__uv_charts *charts, const double *uv,
                                  const tk_uv_atlas_opts *o, tk_uv_atlas_info *info);

/* 1 when corner c's edge is a u-v seam: no opposite half-edge, or the two
 * sides' corners disagree in u-v. The mesh has corner_uv. */
static inline int tk__uv_seam(const tk_mesh *m, const tk_adjacency *adj, int32_t c) {
  const int32_t o = adj->opposite[c];
  if (o < 0) return 1;
  const float *uc = m->corner_uv + 2 * (size_t)c, *un = m->corner_uv + 2 * (size_t)tk_corner_next(m, adj, c);
  const float *uo = m->corner_uv + 2 * (size_t)o, *uon = m->corner_uv + 2 * (size_t)tk_corner_next(m, adj, o);
  return uc[0] != uon[0] || uc[1] != uon[1] || un[0] != uo[0] || un[1] != uo[1];
}

/* The metrics' pieces (metrics.c), shared with the layout picture:
 * chart[f] for every face, the u-v charts (faces joined across edges that
 * are no seam) numbered in face order, *count of them; */
TK_INTERNAL tk_status tk__uv_chart_labels(const tk_ctx *ctx, const tk_mesh *m, const tk_adjacency *adj, int32_t *chart,
                                          int32_t *count);
/* face_at (res x res, rows from v = 0 up) the last face whose triangles
 * cover each texel's centre, -1 for none; clash 1 where two charts do,
 * counted in *overlaps; */
TK_INTERNAL tk_status tk__uv_cover(const tk_mesh *m, int32_t res, const int32_t *chart, int32_t *face_at,
                                   uint8_t *clash, int64_t *overlaps);
/* a face's surface and u-v areas, area-weighted squared L2 stretch and
 * largest squared singular value over its fan (faces of no surface area
 * left out), *flips counting its clockwise triangles; */
TK_INTERNAL tk_status tk__uv_face_stretch(const tk_mesh *m, int32_t f, double *a3, double *a2, double *l2sq,
                                          double *maxsq, int32_t *flips);
/* and the checks both make (a valid mesh with u-v, finite positions, res
 * within the ctx's limits). */
TK_INTERNAL tk_status tk__uv_check_measurable(const tk_ctx *ctx, const tk_mesh *m, int32_t res);

/* Finite positions, else a message naming the vertex ("uv: vertex 3 has a
 * NaN or infinite position"). */
static inline tk_status tk__uv_check_positions(const tk_ctx *ctx, const tk_mesh *m) {
  for (int32_t v = 0; v < 3 * m->num_vertices; v++)
    if (!isfinite(m->positions[v]))
      return tk__fail(ctx, TK_ERR_INVALID_ARG, "uv: vertex %d has a NaN or infinite position", (int)(v / 3));
  return TK_OK;
}

#endif
