/* One chart flattened (uv_internal.h): least-squares conformal maps (Levy,
 * Petitjean, Ray and Maillot 2002) with two pinned vertices. The energy
 * sum over triangles of area * |grad v - perp(grad u)|^2 (Cauchy-Riemann:
 * zero for a map that keeps angles and orientation) is minimised by
 * conjugate gradients on its normal equations, applied triangle by triangle
 * without a matrix, Jacobi-preconditioned, started from the projection onto
 * the chart's mean plane (already the answer for a flat chart). */
#include "uv_internal.h"
#include "mesh_internal.h"

#include <stdlib.h>
#include <string.h>

static int cmp_i32(const void *a, const void *b) {
  const int32_t x = *(const int32_t *)a, y = *(const int32_t *)b;
  return (x > y) - (x < y);
}

/* Index of v in the sorted list (present by construction). */
static int32_t local_of(const int32_t *sorted, int32_t n, int32_t v) {
  int32_t lo = 0, hi = n - 1;
  while (lo < hi) {
    const int32_t mid = lo + (hi - lo) / 2;
    if (sorted[mid] < v) lo = mid + 1;
    else hi = mid;
  }
  return lo;
}

typedef struct tri {
  int32_t v[3];   /* local vertices */
  double area;    /* 0: no weight (a face of no area) */
  double g[3][2]; /* gradients of the barycentric coordinates in the triangle's own plane */
} tri;

/* out = H x: the energy's gradient over 2 (per vertex: u then v). */
static void apply(const tri *t, int32_t nt, const double *x, double *out, int32_t nv) {
  memset(out, 0, 2 * (size_t)nv * sizeof *out);
  for (int32_t i = 0; i < nt; i++) {
    if (t[i].area == 0) continue;
    double r[2] = {0, 0}; /* grad v - perp(grad u), perp(a, b) = (-b, a) */
    for (int j = 0; j < 3; j++) {
      const double u = x[2 * t[i].v[j]], v = x[2 * t[i].v[j] + 1];
      r[0] += v * t[i].g[j][0] + u * t[i].g[j][1];
      r[1] += v * t[i].g[j][1] - u * t[i].g[j][0];
    }
    for (int j = 0; j < 3; j++) {
      const double *g = t[i].g[j];
      out[2 * t[i].v[j]] += t[i].area * (g[1] * r[0] - g[0] * r[1]);
      out[2 * t[i].v[j] + 1] += t[i].area * (g[0] * r[0] + g[1] * r[1]);
    }
  }
}

static double dot(const double *a, const double *b, int32_t n) {
  double s = 0;
  for (int32_t i = 0; i < n; i++) s += a[i] * b[i];
  return s;
}

/* Conjugate gradients on the free unknowns (fixed[i] = 0), x holding the
 * start and the pinned values. */
static void solve(const tri *t, int32_t nt, int32_t nv, const double *diag, const uint8_t *fixed, double *x,
                  double *r, double *z, double *p, double *q) {
  const int32_t n = 2 * nv;
  apply(t, nt, x, r, nv);
  for (int32_t i = 0; i < n; i++) r[i] = fixed[i] ? 0 : -r[i], z[i] = fixed[i] ? 0 : r[i] / diag[i], p[i] = z[i];
  double rz = dot(r, z, n);
  const double stop = rz * 1e-12;
  const int max_iter = (int)fmin(100 + 5 * sqrt((double)nv), 300);
  for (int it = 0; it < max_iter && rz > stop && rz > 0; it++) {
    apply(t, nt, p, q, nv);
    for (int32_t i = 0; i < n; i++)
      if (fixed[i]) q[i] = 0;
    const double pq = dot(p, q, n);
    if (!(pq > 0)) break;
    const double alpha = rz / pq;
    for (int32_t i = 0; i < n; i++) x[i] += alpha * p[i], r[i] -= alpha * q[i];
    for (int32_t i = 0; i < n; i++) z[i] = fixed[i] ? 0 : r[i] / diag[i];
    const double rz2 = dot(r, z, n), beta = rz2 / rz;
    rz = rz2;
    for (int32_t i = 0; i < n; i++) p[i] = z[i] + beta * p[i];
  }
}

/* The vertex farthest from local vertex `from` in the start x. */
static int32_t farthest(const double *x, int32_t nv, int32_t from) {
  int32_t best = from;
  double d = -1;
  for (int32_t i = 0; i < nv; i++) {
    const double du = x[2 * i] - x[2 * from], dv = x[2 * i + 1] - x[2 * from + 1], e = du * du + dv * dv;
    if (e > d) d = e, best = i;
  }
  return best;
}

tk_status tk__uv_flatten(const tk_ctx *ctx, const tk_mesh *m, const int32_t *faces, int32_t nf, double *uv,
                         int32_t *flips, double *l2) {
  *flips = 0, *l2 = 1;
  int32_t *verts = tk_alloc(ctx, 3 * (size_t)nf * sizeof *verts);
  tri *t = tk_alloc(ctx, (size_t)nf * sizeof *t);
  if (!verts || !t) return tk_free(ctx, verts), tk_free(ctx, t), TK_ERR_NO_MEMORY;
  for (int32_t i = 0; i < nf; i++)
    for (int j = 0; j < 3; j++) verts[3 * i + j] = m->corner_vertex[m->face_start[faces[i]] + j];
  qsort(verts, 3 * (size_t)nf, sizeof *verts, cmp_i32);
  int32_t nv = 0;
  for (int32_t i = 0; i < 3 * nf; i++)
    if (i == 0 || verts[i] != verts[i - 1]) verts[nv++] = verts[i];
  double *x = tk_calloc(ctx, 12 * (size_t)nv, sizeof *x); /* x, diag, r, z, p, q */
  uint8_t *fixed = tk_calloc(ctx, 2 * (size_t)nv, 1);
  if (!x || !fixed) return tk_free(ctx, verts), tk_free(ctx, t), tk_free(ctx, x), tk_free(ctx, fixed), TK_ERR_NO_MEMORY;
  double *diag = x + 2 * nv, *r = x + 4 * nv, *z = x + 6 * nv, *p = x + 8 * nv, *q = x + 10 * nv;
  /* the chart's mean plane, and each triangle's own frame */
  double N[3] = {0, 0, 0};
  for (int32_t i = 0; i < nf; i++) {
    double n[3];
    tk__face_normal(m, faces[i], n);
    for (int k = 0; k < 3; k++) N[k] += n[k];
  }
  double len = sqrt(N[0] * N[0] + N[1] * N[1] + N[2] * N[2]);
  if (!(len > 0)) N[0] = N[1] = 0, N[2] = 1, len = 1;
  for (int k = 0; k < 3; k++) N[k] /= len;
  const int a = fabs(N[0]) < fabs(N[1]) ? (fabs(N[0]) < fabs(N[2]) ? 0 : 2) : (fabs(N[1]) < fabs(N[2]) ? 1 : 2);
  double T1[3] = {0, 0, 0}, T2[3];
  T1[a] = 1; /* the axis least along N, made perpendicular to it */
  for (int k = 0; k < 3; k++) T1[k] -= N[a] * N[k];
  const double l1 = sqrt(T1[0] * T1[0] + T1[1] * T1[1] + T1[2] * T1[2]);
  for (int k = 0; k < 3; k++) T1[k] /= l1;
  T2[0] = N[1] * T1[2] - N[2] * T1[1], T2[1] = N[2] * T1[0] - N[0] * T1[2], T2[2] = N[0] * T1[1] - N[1] * T1[0];
  for (int32_t i = 0; i < nv; i++) {
    const float *P = m->positions + 3 * (size_t)verts[i];
    x[2 * i] = T1[0] * P[0] + T1[1] * P[1] + T1[2] * P[2];
    x[2 * i + 1] = T2[0] * P[0] + T2[1] * P[1] + T2[2] * P[2];
  }
  for (int32_t i = 0; i < nf; i++) {
    const int32_t c0 = m->face_start[faces[i]];
    double Q[3][3];
    tk__uv_tri_positions(m, m->corner_vertex[c0], m->corner_vertex[c0 + 1], m->corner_vertex[c0 + 2], Q);
    for (int j = 0; j < 3; j++) t[i].v[j] = local_of(verts, nv, m->corner_vertex[c0 + j]);
    double e1[3], e2[3], n[3];
    for (int k = 0; k < 3; k++) e1[k] = Q[1][k] - Q[0][k], e2[k] = Q[2][k] - Q[0][k];
    n[0] = e1[1] * e2[2] - e1[2] * e2[1], n[1] = e1[2] * e2[0] - e1[0] * e2[2], n[2] = e1[0] * e2[1] - e1[1] * e2[0];
    const double twice = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    const double le1 = sqrt(e1[0] * e1[0] + e1[1] * e1[1] + e1[2] * e1[2]);
    const double le2 = sqrt(e2[0] * e2[0] + e2[1] * e2[1] + e2[2] * e2[2]);
    t[i].area = 0;
    if (!(twice > 1e-12 * le1 * le2) || !(le1 > 0)) continue; /* no area: no weight */
    /* local coordinates: q0 = (0, 0), q1 = (|e1|, 0), q2 = (e2.x, e2.y) */
    const double x2 = (e1[0] * e2[0] + e1[1] * e2[1] + e1[2] * e2[2]) / le1, y2 = twice / le1;
    const double L[3][2] = {{0, 0}, {le1, 0}, {x2, y2}};
    for (int j = 0; j < 3; j++) { /* grad of barycentric j = perp(q[j+2] - q[j+1]) / (2A) */
      const double *A = L[(j + 1) % 3], *B = L[(j + 2) % 3];
      t[i].g[j][0] = -(B[1] - A[1]) / twice, t[i].g[j][1] = (B[0] - A[0]) / twice;
    }
    t[i].area = 0.5 * twice;
  }
  for (int32_t i = 0; i < nf; i++)
    for (int j = 0; t[i].area > 0 && j < 3; j++) {
      const double g2 = t[i].g[j][0] * t[i].g[j][0] + t[i].g[j][1] * t[i].g[j][1];
      diag[2 * t[i].v[j]] += t[i].area * g2, diag[2 * t[i].v[j] + 1] += t[i].area * g2;
    }
  const int32_t pin0 = farthest(x, nv, 0), pin1 = farthest(x, nv, pin0);
  for (int32_t i = 0; i < 2 * nv; i++) fixed[i] = !(diag[i] > 0);
  fixed[2 * pin0] = fixed[2 * pin0 + 1] = fixed[2 * pin1] = fixed[2 * pin1 + 1] = 1;
  if (pin0 != pin1) solve(t, nf, nv, diag, fixed, x, r, z, p, q);
  /* write, count flips, measure, scale to the surface area */
  double a3 = 0, a2 = 0, s2 = 0;
  for (int32_t i = 0; i < nf; i++) {
    const int32_t c0 = m->face_start[faces[i]];
    double Q[3][3], U[3][2], ar3, ar2, l2sq, maxsq;
    tk__uv_tri_positions(m, m->corner_vertex[c0], m->corner_vertex[c0 + 1], m->corner_vertex[c0 + 2], Q);
    for (int j = 0; j < 3; j++) {
      U[j][0] = uv[6 * (size_t)faces[i] + 2 * j] = x[2 * t[i].v[j]];
      U[j][1] = uv[6 * (size_t)faces[i] + 2 * j + 1] = x[2 * t[i].v[j] + 1];
    }
    tk__uv_tri_stretch(Q, U, &ar3, &ar2, &l2sq, &maxsq);
    if (t[i].area == 0) continue;
    if (!(ar2 > 0)) (*flips)++;
    a3 += ar3, a2 += ar2, s2 += ar3 * l2sq;
  }
  if (a3 > 0 && a2 > 0) {
    *l2 = sqrt(s2 / a3) * sqrt(a2 / a3);
    const double k = sqrt(a3 / a2);
    for (int32_t i = 0; i < nf; i++)
      for (int j = 0; j < 6; j++) uv[6 * (size_t)faces[i] + j] *= k;
  }
  tk_free(ctx, verts), tk_free(ctx, t), tk_free(ctx, x), tk_free(ctx, fixed);
  return TK_OK;
}
