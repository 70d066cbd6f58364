/* Per-corner tangent frames from the u-v (mesh.h: tk_mesh_tangents), by
 * MikkTSpace's construction: each face's dp/du from its positions and u-v,
 * made perpendicular to each corner's normal and weighted by the corner's
 * angle, summed over the corners that share a vertex, a normal, a u-v and
 * the face's u-v orientation; the sign of the orientation in w. */
#include "mesh_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static double dot3(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

static int unit(double v[3]) {
  const double l = sqrt(dot3(v, v));
  if (!(l > 0) || !isfinite(l)) return 0;
  for (int k = 0; k < 3; k++) v[k] /= l;
  return 1;
}

/* v minus its part along unit n */
static void perp(double v[3], const double n[3]) {
  const double d = dot3(v, n);
  for (int k = 0; k < 3; k++) v[k] -= d * n[k];
}

/* A unit vector perpendicular to unit n (for frames the u-v gives none). */
static void any_perp(const double n[3], double t[3]) {
  const double a[3] = {fabs(n[0]) < 0.9 ? 1 : 0, fabs(n[0]) < 0.9 ? 0 : 1, 0};
  memcpy(t, a, sizeof a);
  perp(t, n);
  unit(t);
}

/* a corner and what groups it (its vertex, orientation, u-v and normal) */
typedef struct key {
  int32_t vertex, sign, corner;
  float uv[2], normal[3];
} key;

static int key_cmp(const void *pa, const void *pb) {
  const key *a = pa, *b = pb;
  if (a->vertex != b->vertex) return a->vertex < b->vertex ? -1 : 1;
  if (a->sign != b->sign) return a->sign < b->sign ? -1 : 1;
  int c = memcmp(a->uv, b->uv, sizeof a->uv);
  if (!c) c = memcmp(a->normal, b->normal, sizeof a->normal);
  if (!c) c = a->corner < b->corner ? -1 : a->corner > b->corner;
  return c;
}

static int same_group(const key *a, const key *b) {
  return a->vertex == b->vertex && a->sign == b->sign && !memcmp(a->uv, b->uv, sizeof a->uv) &&
         !memcmp(a->normal, b->normal, sizeof a->normal);
}

static void corner_normal(const tk_mesh *m, int32_t c, double n[3]) {
  for (int k = 0; k < 3; k++) n[k] = m->corner_normal[3 * (size_t)c + k];
  if (!unit(n)) n[0] = n[1] = 0, n[2] = 1;
}

tk_status tk_mesh_tangents(const tk_ctx *ctx, const tk_mesh *m, float *out) {
  if (!m || !out) return tk__fail(ctx, TK_ERR_INVALID_ARG, "tangents: no mesh or no output");
  if (!m->corner_uv || !m->corner_normal)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "tangents: the mesh needs u-v and corner normals");
  tk_status st = tk_mesh_validate(ctx, m);
  if (st) return st;
  const int32_t nc = m->num_corners;
  double *t = tk_alloc(ctx, (size_t)(nc ? nc : 1) * 3 * sizeof *t);
  key *order = tk_alloc(ctx, (size_t)(nc ? nc : 1) * sizeof *order);
  if (!t || !order) {
    tk_free(ctx, t), tk_free(ctx, order);
    return TK_ERR_NO_MEMORY;
  }
  /* each face's dp/du (the same at its corners), per corner perpendicular
   * to its normal, times the corner's angle */
  for (int32_t f = 0; f < m->num_faces; f++) {
    const int32_t s = m->face_start[f], n = m->face_start[f + 1] - s;
    double fu[3] = {0, 0, 0}, area = 0;
    for (int32_t i = 1; i + 1 < n; i++) { /* the polygon's fan, summed */
      const int32_t c0 = s, c1 = s + i, c2 = s + i + 1;
      const float *p0 = m->positions + 3 * (size_t)m->corner_vertex[c0];
      const float *p1 = m->positions + 3 * (size_t)m->corner_vertex[c1];
      const float *p2 = m->positions + 3 * (size_t)m->corner_vertex[c2];
      const float *q0 = m->corner_uv + 2 * (size_t)c0, *q1 = m->corner_uv + 2 * (size_t)c1, *q2 = m->corner_uv + 2 * (size_t)c2;
      const double du1 = (double)q1[0] - q0[0], dv1 = (double)q1[1] - q0[1];
      const double du2 = (double)q2[0] - q0[0], dv2 = (double)q2[1] - q0[1];
      const double det = du1 * dv2 - du2 * dv1; /* twice the signed u-v area */
      for (int k = 0; k < 3; k++) {
        const double e1 = (double)p1[k] - p0[k], e2 = (double)p2[k] - p0[k];
        fu[k] += e1 * dv2 - e2 * dv1; /* dp/du times det */
      }
      area += det;
    }
    const int32_t sg = area < 0 ? -1 : 1;
    for (int k = 0; k < 3; k++) fu[k] *= sg; /* dp/du times |det|: its direction */
    for (int32_t i = 0; i < n; i++) {
      const int32_t c = s + i, cn = s + (i + 1) % n, cp = s + (i + n - 1) % n;
      double nn[3], v[3] = {fu[0], fu[1], fu[2]};
      corner_normal(m, c, nn);
      perp(v, nn);
      unit(v);
      const float *p = m->positions + 3 * (size_t)m->corner_vertex[c];
      const float *a = m->positions + 3 * (size_t)m->corner_vertex[cn];
      const float *b = m->positions + 3 * (size_t)m->corner_vertex[cp];
      double ea[3], eb[3];
      for (int k = 0; k < 3; k++) ea[k] = (double)a[k] - p[k], eb[k] = (double)b[k] - p[k];
      perp(ea, nn), perp(eb, nn);
      double w = 0;
      if (unit(ea) && unit(eb)) {
        const double d = dot3(ea, eb);
        w = acos(d < -1 ? -1 : d > 1 ? 1 : d);
      }
      for (int k = 0; k < 3; k++) t[3 * (size_t)c + k] = v[k] * w;
      key *kc = &order[c];
      kc->vertex = m->corner_vertex[c], kc->sign = sg, kc->corner = c;
      memcpy(kc->uv, m->corner_uv + 2 * (size_t)c, sizeof kc->uv);
      memcpy(kc->normal, m->corner_normal + 3 * (size_t)c, sizeof kc->normal);
    }
  }
  /* sum over the groups of shared corners */
  qsort(order, (size_t)nc, sizeof *order, key_cmp);
  for (int32_t i = 0; i < nc;) {
    int32_t j = i + 1;
    while (j < nc && same_group(&order[i], &order[j])) j++;
    double sum[3] = {0, 0, 0}, nn[3];
    for (int32_t g = i; g < j; g++) /* in corner order: the same sum whatever qsort did */
      for (int q = 0; q < 3; q++) sum[q] += t[3 * (size_t)order[g].corner + q];
    corner_normal(m, order[i].corner, nn); /* the group's one normal: the sum is perpendicular to it */
    if (!unit(sum)) any_perp(nn, sum);
    for (int32_t g = i; g < j; g++) {
      float *o = out + 4 * (size_t)order[g].corner;
      for (int q = 0; q < 3; q++) o[q] = (float)sum[q];
      o[3] = (float)order[g].sign;
    }
    i = j;
  }
  tk_free(ctx, t), tk_free(ctx, order);
  return TK_OK;
}
