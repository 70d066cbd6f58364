/* u-v coordinates from positions (uv.h): GL's texgen planes, and the box,
 * cylinder and sphere projections with their seams unwrapped per face. */
#include "uv_internal.h"

#include <math.h>
#include <string.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

static const char *const names[TK_UV_PROJECTION_COUNT] = {"object-linear", "eye-linear", "box", "cylinder", "sphere"};

const char *tk_uv_projection_name(tk_uv_projection p) {
  return (unsigned)p < TK_UV_PROJECTION_COUNT ? names[p] : "?";
}

tk_status tk_uv_projection_parse(const char *name, tk_uv_projection *out) {
  for (int i = 0; name && i < TK_UV_PROJECTION_COUNT; i++)
    if (!strcmp(name, names[i])) return *out = (tk_uv_projection)i, TK_OK;
  if (name && !strcmp(name, "planar")) return *out = TK_UV_OBJECT_LINEAR, TK_OK;
  return TK_ERR_UNSUPPORTED;
}

static int all_zero(const double *v, int n) {
  for (int i = 0; i < n; i++)
    if (v[i] != 0) return 0;
  return 1;
}

static double dot4(const double p[4], const double x[3]) { return p[0] * x[0] + p[1] * x[1] + p[2] * x[2] + p[3]; }

/* A face's unnormalised normal (Newell's method: any polygon). */
static void face_normal(const tk_mesh *m, int32_t f, double n[3]) {
  n[0] = n[1] = n[2] = 0;
  const int32_t a = m->face_start[f], b = m->face_start[f + 1];
  for (int32_t c = a; c < b; c++) {
    const float *p = m->positions + 3 * (size_t)m->corner_vertex[c];
    const float *q = m->positions + 3 * (size_t)m->corner_vertex[c + 1 < b ? c + 1 : a];
    n[0] += ((double)p[1] - q[1]) * ((double)p[2] + q[2]);
    n[1] += ((double)p[2] - q[2]) * ((double)p[0] + q[0]);
    n[2] += ((double)p[0] - q[0]) * ((double)p[1] + q[1]);
  }
}

tk_status tk_uv_project(const tk_ctx *ctx, tk_mesh *m, const tk_uv_project_opts *opts_in) {
  tk_uv_project_opts o;
  tk__opts_take(&o, sizeof o, opts_in, sizeof o);
  if (!m) return tk__fail(ctx, TK_ERR_INVALID_ARG, "uv: no mesh");
  if ((unsigned)o.projection >= TK_UV_PROJECTION_COUNT)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "uv: opts.projection %d is not a projection", (int)o.projection);
  if ((unsigned)o.axis > TK_UV_AXIS_Z)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "uv: opts.axis %d is not an axis", (int)o.axis);
  for (int i = 0; i < 4; i++)
    if (!isfinite(o.s_plane[i]) || !isfinite(o.t_plane[i]))
      return tk__fail(ctx, TK_ERR_INVALID_ARG, "uv: opts.s_plane / t_plane must be finite");
  for (int i = 0; i < 16; i++)
    if (!isfinite(o.eye_from_object[i]))
      return tk__fail(ctx, TK_ERR_INVALID_ARG, "uv: opts.eye_from_object must be finite");
  for (int i = 0; i < 2; i++)
    if (!isfinite(o.scale[i]) || !isfinite(o.offset[i]))
      return tk__fail(ctx, TK_ERR_INVALID_ARG, "uv: opts.scale / offset must be finite");
  tk_status s = tk_mesh_validate(ctx, m);
  if (s) return s;
  if ((s = tk__uv_check_positions(ctx, m))) return s;
  if (!m->corner_uv) {
    m->corner_uv = tk_calloc(ctx, (size_t)m->num_corners * 2, sizeof(float));
    if (!m->corner_uv && m->num_corners) return TK_ERR_NO_MEMORY;
  }
  double S[4] = {1, 0, 0, 0}, T[4] = {0, 1, 0, 0};
  if (!all_zero(o.s_plane, 4) || !all_zero(o.t_plane, 4)) memcpy(S, o.s_plane, sizeof S), memcpy(T, o.t_plane, sizeof T);
  double E[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  if (!all_zero(o.eye_from_object, 16)) memcpy(E, o.eye_from_object, sizeof E);
  const double su = o.scale[0] != 0 ? o.scale[0] : 1, sv = o.scale[1] != 0 ? o.scale[1] : 1;
  float lo[3], hi[3];
  tk_mesh_bounds(m, lo, hi);
  double c[3], ext = 0;
  for (int k = 0; k < 3; k++) c[k] = 0.5 * ((double)lo[k] + hi[k]), ext = fmax(ext, (double)hi[k] - lo[k]);
  if (!(ext > 0)) ext = 1;
  /* the cylinder's and sphere's axis a, and the two across it (b, then
   * the one the angle 0.5 points to) */
  const int a = o.axis == TK_UV_AXIS_X ? 0 : o.axis == TK_UV_AXIS_Z ? 2 : 1;
  const int b0 = (a + 1) % 3, b1 = (a + 2) % 3; /* y: z and x; x: y and z; z: x and y */
  const double len_a = (double)hi[a] - lo[a] > 0 ? (double)hi[a] - lo[a] : 1;
  for (int32_t f = 0; f < m->num_faces; f++) {
    const int32_t first = m->face_start[f], end = m->face_start[f + 1];
    double n[3] = {0, 0, 0}, centroid[3] = {0, 0, 0};
    int dom = 0;
    if (o.projection == TK_UV_BOX) {
      face_normal(m, f, n);
      for (int k = 1; k < 3; k++)
        if (fabs(n[k]) > fabs(n[dom])) dom = k;
    }
    for (int32_t k = first; k < end; k++)
      for (int j = 0; j < 3; j++) centroid[j] += m->positions[3 * (size_t)m->corner_vertex[k] + j] / (end - first);
    double u_prev = 0; /* the face's first corner's u, to unwrap the others */
    for (int32_t k = first; k < end; k++) {
      const float *pf = m->positions + 3 * (size_t)m->corner_vertex[k];
      const double p[3] = {pf[0], pf[1], pf[2]};
      double u = 0, v = 0;
      switch (o.projection) {
      case TK_UV_OBJECT_LINEAR: u = dot4(S, p), v = dot4(T, p); break;
      case TK_UV_EYE_LINEAR: {
        double e[3];
        for (int r = 0; r < 3; r++) e[r] = E[4 * r] * p[0] + E[4 * r + 1] * p[1] + E[4 * r + 2] * p[2] + E[4 * r + 3];
        const double w = E[12] * p[0] + E[13] * p[1] + E[14] * p[2] + E[15];
        u = S[0] * e[0] + S[1] * e[1] + S[2] * e[2] + S[3] * w, v = T[0] * e[0] + T[1] * e[1] + T[2] * e[2] + T[3] * w;
        break;
      }
      case TK_UV_BOX: {
        const double x = (p[0] - lo[0]) / ext, y = (p[1] - lo[1]) / ext, z = (p[2] - lo[2]) / ext;
        const double zz = ((double)hi[2] - lo[2]) / ext, xx = ((double)hi[0] - lo[0]) / ext;
        switch (dom) {
        case 0: u = n[0] > 0 ? zz - z : z, v = y; break;
        case 1: u = x, v = n[1] > 0 ? zz - z : z; break;
        default: u = n[2] > 0 ? x : xx - x, v = y; break;
        }
        break;
      }
      default: { /* cylinder, sphere */
        double q0 = p[b0] - c[b0], q1 = p[b1] - c[b1];
        if (q0 * q0 + q1 * q1 < 1e-24 * ext * ext) /* on the axis: the face's angle */
          q0 = centroid[b0] - c[b0], q1 = centroid[b1] - c[b1];
        u = atan2(q1, q0) / (2 * M_PI) + 0.5;
        if (k > first) u -= floor(u - u_prev + 0.5); /* within half a turn of the first corner */
        else u_prev = u;
        if (o.projection == TK_UV_CYLINDER) {
          v = (p[a] - lo[a]) / len_a;
        } else {
          const double r = sqrt((p[0] - c[0]) * (p[0] - c[0]) + (p[1] - c[1]) * (p[1] - c[1]) + (p[2] - c[2]) * (p[2] - c[2]));
          v = r > 0 ? asin((p[a] - c[a]) / r) / M_PI + 0.5 : 0.5;
        }
        break;
      }
      }
      m->corner_uv[2 * (size_t)k] = (float)u;
      m->corner_uv[2 * (size_t)k + 1] = (float)v;
    }
    if (o.projection >= TK_UV_CYLINDER) { /* the face's lowest u into [0, 1) */
      double low = INFINITY;
      for (int32_t k = first; k < end; k++) low = fmin(low, m->corner_uv[2 * (size_t)k]);
      const float turns = (float)floor(low);
      for (int32_t k = first; k < end; k++) m->corner_uv[2 * (size_t)k] -= turns;
    }
    for (int32_t k = first; k < end; k++) {
      m->corner_uv[2 * (size_t)k] = (float)(m->corner_uv[2 * (size_t)k] * su + o.offset[0]);
      m->corner_uv[2 * (size_t)k + 1] = (float)(m->corner_uv[2 * (size_t)k + 1] * sv + o.offset[1]);
    }
  }
  return TK_OK;
}
