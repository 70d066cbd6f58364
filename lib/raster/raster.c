/* The frame (raster.h): options and their checks, the camera, the vertex
 * stage (transforms, lighting at the vertices), clipping against the view
 * volume, the set-up of window triangles, and the tiles. */
#include "raster_internal.h"

#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

enum { TILE = 64 };

static const char *const shading_names[TK_SHADING_COUNT] = {"phong", "gouraud", "flat", "unlit"};
static const char *const env_names[TK_TEX_ENV_COUNT] = {"modulate", "replace", "decal"};
static const char *const texgen_names[TK_TEXGEN_COUNT] = {"none", "object-linear", "eye-linear", "sphere-map"};

/* an enum's name from its table, and back (-1: not there) */
static const char *name_of(const char *const *names, int n, int v) { return v >= 0 && v < n ? names[v] : "?"; }
static int index_of(const char *const *names, int n, const char *name) {
  for (int i = 0; name && i < n; i++)
    if (!strcmp(name, names[i])) return i;
  return -1;
}

const char *tk_shading_name(tk_shading s) { return name_of(shading_names, TK_SHADING_COUNT, (int)s); }
const char *tk_tex_env_name(tk_tex_env e) { return name_of(env_names, TK_TEX_ENV_COUNT, (int)e); }
const char *tk_texgen_name(tk_texgen_mode m) { return name_of(texgen_names, TK_TEXGEN_COUNT, (int)m); }

tk_status tk_shading_parse(const char *name, tk_shading *out) {
  const int i = name && !strcmp(name, "constant") ? TK_SHADING_FLAT : index_of(shading_names, TK_SHADING_COUNT, name);
  return i < 0 ? TK_ERR_UNSUPPORTED : (*out = (tk_shading)i, TK_OK);
}
tk_status tk_tex_env_parse(const char *name, tk_tex_env *out) {
  const int i = index_of(env_names, TK_TEX_ENV_COUNT, name);
  return i < 0 ? TK_ERR_UNSUPPORTED : (*out = (tk_tex_env)i, TK_OK);
}
tk_status tk_texgen_parse(const char *name, tk_texgen_mode *out) {
  const int i = index_of(texgen_names, TK_TEXGEN_COUNT, name);
  return i < 0 ? TK_ERR_UNSUPPORTED : (*out = (tk_texgen_mode)i, TK_OK);
}

tk_raster_material tk_raster_material_from_mtl(const tk_material *m) {
  tk_raster_material r;
  memset(&r, 0, sizeof r);
  for (int k = 0; k < 3; k++) {
    r.ambient[k] = m->ambient[k], r.diffuse[k] = m->diffuse[k];
    r.specular[k] = m->specular[k], r.emission[k] = m->emission[k];
  }
  r.alpha = m->opacity;
  r.shininess = m->shininess;
  return r;
}

/* ---- matrices: 4x4, rows first, acting on column vectors ----------------- */

void tk__raster_mat_identity(double m[16]) {
  memset(m, 0, 16 * sizeof *m);
  m[0] = m[5] = m[10] = m[15] = 1;
}

void tk__raster_mat_mul(const double a[16], const double b[16], double out[16]) {
  double r[16];
  for (int i = 0; i < 4; i++)
    for (int j = 0; j < 4; j++) {
      double s = 0;
      for (int k = 0; k < 4; k++) s += a[4 * i + k] * b[4 * k + j];
      r[4 * i + j] = s;
    }
  memcpy(out, r, sizeof r);
}

static void mat_apply(const double m[16], const double v[4], double out[4]) {
  for (int i = 0; i < 4; i++) out[i] = m[4 * i] * v[0] + m[4 * i + 1] * v[1] + m[4 * i + 2] * v[2] + m[4 * i + 3] * v[3];
}

/* The inverse transpose of the upper 3x3 (normals); 0 when singular. */
static int mat_normal(const double m[16], double n[9]) {
  const double a = m[0], b = m[1], c = m[2], d = m[4], e = m[5], f = m[6], g = m[8], h = m[9], i = m[10];
  const double co[9] = {e * i - f * h, f * g - d * i, d * h - e * g, c * h - b * i, a * i - c * g,
                        b * g - a * h, b * f - c * e, c * d - a * f, a * e - b * d};
  const double det = a * co[0] + b * co[1] + c * co[2];
  if (det == 0 || !isfinite(det)) return 0;
  for (int k = 0; k < 9; k++) n[k] = co[k] / det; /* the cofactor matrix / det = inverse transpose */
  return 1;
}

static int is_zero(const double *v, int n) {
  for (int i = 0; i < n; i++)
    if (v[i] != 0) return 0;
  return 1;
}

static const double *model_of(const tk_raster_object *o, double id[16]) {
  if (is_zero(o->model, 16)) {
    tk__raster_mat_identity(id);
    return id;
  }
  return o->model;
}

static void normalize_d(double v[3]) {
  const double l = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  if (l > 0)
    for (int k = 0; k < 3; k++) v[k] /= l;
}

static void cross_d(const double a[3], const double b[3], double out[3]) {
  out[0] = a[1] * b[2] - a[2] * b[1], out[1] = a[2] * b[0] - a[0] * b[2], out[2] = a[0] * b[1] - a[1] * b[0];
}

static double length_d(const double v[3]) { return sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

/* gluLookAt. An up along the view direction (or too near it to give a
 * side vector: a view straight down with the default +Y) is replaced as the
 * automatic camera does: -Z, or +Y when looking along Z. */
static int look_at(const tk_raster_camera *c, double m[16]) {
  double f[3] = {c->target[0] - c->eye[0], c->target[1] - c->eye[1], c->target[2] - c->eye[2]};
  double up[3] = {c->up[0], c->up[1], c->up[2]}, s[3], u[3];
  if (is_zero(up, 3)) up[1] = 1;
  normalize_d(f);
  normalize_d(up);
  cross_d(f, up, s);
  if (!(length_d(s) > 1e-9)) {
    const int along_z = fabs(f[2]) > 0.5;
    up[0] = 0, up[1] = along_z ? 1 : 0, up[2] = along_z ? 0 : -1;
    cross_d(f, up, s);
  }
  if (!(length_d(s) > 1e-9)) return 0; /* no direction (NaN) */
  normalize_d(s);
  cross_d(s, f, u);
  const double rows[3][3] = {{s[0], s[1], s[2]}, {u[0], u[1], u[2]}, {-f[0], -f[1], -f[2]}};
  tk__raster_mat_identity(m);
  for (int r = 0; r < 3; r++) {
    for (int k = 0; k < 3; k++) m[4 * r + k] = rows[r][k];
    m[4 * r + 3] = -(rows[r][0] * c->eye[0] + rows[r][1] * c->eye[1] + rows[r][2] * c->eye[2]);
  }
  return 1;
}

/* gluPerspective or glOrtho */
static void projection(const tk_raster_camera *c, double aspect, double m[16]) {
  const double n = c->near_plane, f = c->far_plane;
  memset(m, 0, 16 * sizeof *m);
  if (c->orthographic) {
    const double t = c->ortho_height, r = t * aspect;
    m[0] = 1 / r, m[5] = 1 / t, m[10] = -2 / (f - n), m[11] = -(f + n) / (f - n), m[15] = 1;
  } else {
    const double k = 1 / tan(c->fovy * M_PI / 360);
    m[0] = k / aspect, m[5] = k, m[10] = (f + n) / (n - f), m[11] = 2 * f * n / (n - f), m[14] = -1;
  }
}

/* ---- the camera ------------------------------------------------------------ */

tk_status tk_raster_frame(const tk_ctx *ctx, const tk_raster_object *objects, int32_t num_objects,
                          const tk_raster_camera *camera, double aspect, tk_raster_camera *out) {
  tk_raster_camera c;
  if (camera) c = *camera;
  else memset(&c, 0, sizeof c);
  if (c.fovy == 0) c.fovy = 40;
  if (!(c.fovy > 0 && c.fovy < 180)) return tk__fail(ctx, TK_ERR_INVALID_ARG, "raster: camera.fovy %g is not in (0, 180)", c.fovy);
  if (!(aspect > 0) || !isfinite(aspect)) return tk__fail(ctx, TK_ERR_INVALID_ARG, "raster: aspect %g", aspect);
  const int automatic = c.eye[0] == c.target[0] && c.eye[1] == c.target[1] && c.eye[2] == c.target[2];
  /* the bounding sphere of the objects: the automatic view, and near and far
   * when they are 0 0 */
  double r = 0, centre[3];
  {
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY}, id[16];
    for (int32_t i = 0; i < num_objects; i++) {
      const tk_mesh *m = objects[i].mesh;
      const double *model = model_of(&objects[i], id);
      for (int32_t v = 0; m && v < m->num_vertices; v++) {
        const double p[4] = {m->positions[3 * v], m->positions[3 * v + 1], m->positions[3 * v + 2], 1};
        double w[4];
        mat_apply(model, p, w);
        for (int k = 0; k < 3; k++) lo[k] = fmin(lo[k], w[k] / w[3]), hi[k] = fmax(hi[k], w[k] / w[3]);
      }
    }
    if (!(lo[0] <= hi[0])) lo[0] = lo[1] = lo[2] = hi[0] = hi[1] = hi[2] = 0;
    for (int k = 0; k < 3; k++) centre[k] = (lo[k] + hi[k]) / 2, r += (hi[k] - lo[k]) * (hi[k] - lo[k]);
    r = sqrt(r) / 2;
    if (!(r > 0) || !isfinite(r)) r = 1;
  }
  if (automatic) {
    double dir[3] = {c.direction[0], c.direction[1], c.direction[2]};
    if (is_zero(dir, 3)) dir[0] = 0.4, dir[1] = 0.3, dir[2] = 1;
    normalize_d(dir);
    double half = c.fovy * M_PI / 360;
    if (aspect < 1) half = atan(tan(half) * aspect); /* the narrower angle frames it */
    const double dist = c.orthographic ? 3 * r : r / sin(half) * 1.02;
    for (int k = 0; k < 3; k++) c.target[k] = centre[k], c.eye[k] = centre[k] + dir[k] * dist;
    if (is_zero(c.up, 3) || fabs(dir[1]) > 0.999) {
      c.up[0] = c.up[2] = 0, c.up[1] = 1;
      if (fabs(dir[1]) > 0.999) c.up[1] = 0, c.up[2] = -1;
    }
    if (c.orthographic && c.ortho_height == 0) c.ortho_height = 1.02 * r / (aspect < 1 ? aspect : 1);
  }
  if (c.near_plane == 0 && c.far_plane == 0) { /* the sphere seen from the eye, wherever it is */
    const double d = sqrt((c.eye[0] - centre[0]) * (c.eye[0] - centre[0]) + (c.eye[1] - centre[1]) * (c.eye[1] - centre[1]) +
                          (c.eye[2] - centre[2]) * (c.eye[2] - centre[2]));
    c.near_plane = fmax(d - 1.01 * r, (d + 1.01 * r) * 1e-3);
    c.far_plane = d + 1.01 * r;
  }
  if (!(c.near_plane > 0 && c.far_plane > c.near_plane) || !isfinite(c.far_plane))
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "raster: camera near %g and far %g: want 0 < near < far",
                    c.near_plane, c.far_plane);
  if (c.orthographic && !(c.ortho_height > 0))
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "raster: camera.ortho_height %g is not positive", c.ortho_height);
  double view[16];
  if (!look_at(&c, view)) return tk__fail(ctx, TK_ERR_INVALID_ARG, "raster: camera: no view direction (eye, target or up not finite)");
  *out = c;
  return TK_OK;
}

/* ---- options ----------------------------------------------------------------- */

static int finite_n(const float *v, int n) {
  for (int i = 0; i < n; i++)
    if (!isfinite(v[i])) return 0;
  return 1;
}

static tk_status check_opts(const tk_ctx *ctx, tk_raster_opts *o) {
  if (o->width == 0) o->width = 512;
  if (o->height == 0) o->height = 512;
  if (o->ssaa == 0) o->ssaa = 1;
  if (o->ssaa < 1 || o->ssaa > 16)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "raster: opts.ssaa %d is not in 1..16", (int)o->ssaa);
  if ((unsigned)o->pass >= TK_RASTER_PASS_COUNT)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "raster: opts.pass %d is not a pass", (int)o->pass);
  if (o->pass != TK_RASTER_PASS_COLOR) o->ssaa = 1;
  if (o->width < 0 || o->height < 0)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "raster: opts.width x height %d x %d", (int)o->width, (int)o->height);
  if ((unsigned)o->shading >= TK_SHADING_COUNT)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "raster: opts.shading %d is not a shading mode", (int)o->shading);
  if ((unsigned)o->specular > TK_SPECULAR_BLINN)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "raster: opts.specular %d is not a specular model", (int)o->specular);
  if (o->num_lights < 0 || o->num_lights > TK_RASTER_MAX_LIGHTS)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "raster: opts.num_lights %d is not in 0..%d", o->num_lights,
                    TK_RASTER_MAX_LIGHTS);
  for (int i = 0; i < o->num_lights; i++) {
    const tk_raster_light *l = &o->lights[i];
    if (!finite_n(l->position, 4) || !finite_n(l->ambient, 3) || !finite_n(l->diffuse, 3) ||
        !finite_n(l->specular, 3) || !finite_n(l->attenuation, 3))
      return tk__fail(ctx, TK_ERR_INVALID_ARG, "raster: opts.lights[%d] has a value that is not finite", i);
    if (l->attenuation[0] < 0 || l->attenuation[1] < 0 || l->attenuation[2] < 0)
      return tk__fail(ctx, TK_ERR_INVALID_ARG, "raster: opts.lights[%d].attenuation is negative", i);
  }
  if (!finite_n(o->background, 4) || !finite_n(o->global_ambient, 3))
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "raster: opts.background or opts.global_ambient is not finite");
  if (!(o->alpha_test >= 0 && o->alpha_test <= 1))
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "raster: opts.alpha_test %g is not in 0..1", o->alpha_test);
  return TK_OK;
}

static tk_status check_object(const tk_ctx *ctx, const tk_raster_object *ob, int32_t i, int lit) {
  const tk_mesh *m = ob->mesh;
  if (!m) return tk__fail(ctx, TK_ERR_INVALID_ARG, "raster: objects[%d].mesh is NULL", (int)i);
  tk_status st = tk_mesh_validate(ctx, m);
  if (st) return st;
  for (int32_t f = 0; f < m->num_faces; f++)
    if (m->face_start[f + 1] - m->face_start[f] != 3)
      return tk__fail(ctx, TK_ERR_INVALID_ARG, "raster: objects[%d]: face %d is not a triangle (tk_mesh_triangulate)",
                      (int)i, (int)f);
  for (int32_t k = 0; k < 3 * m->num_vertices; k++)
    if (!isfinite(m->positions[k]))
      return tk__fail(ctx, TK_ERR_INVALID_ARG, "raster: objects[%d]: vertex %d is not finite", (int)i, (int)(k / 3));
  if (lit && !m->corner_normal)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "raster: objects[%d]: lit shading needs corner normals (tk_mesh_normals)",
                    (int)i);
  const int textured = ob->texture || ob->diffuse_maps;
  if (textured) {
    const tk_sampler *s = &ob->sampler;
    if ((unsigned)s->min_filter >= TK_SAMPLE_FILTER_COUNT || (unsigned)s->mag_filter > TK_SAMPLE_LINEAR)
      return tk__fail(ctx, TK_ERR_INVALID_ARG, "raster: objects[%d].sampler: filter %d / %d is not a min / mag filter",
                      (int)i, (int)s->min_filter, (int)s->mag_filter);
    if ((unsigned)s->wrap_s >= TK_WRAP_COUNT || (unsigned)s->wrap_t >= TK_WRAP_COUNT)
      return tk__fail(ctx, TK_ERR_INVALID_ARG, "raster: objects[%d].sampler: wrap %d / %d is not a wrap mode", (int)i,
                      (int)s->wrap_s, (int)s->wrap_t);
    for (int c = 0; c < 2; c++)
      if ((unsigned)ob->texgen[c].mode >= TK_TEXGEN_COUNT || !finite_n(ob->texgen[c].plane, 4))
        return tk__fail(ctx, TK_ERR_INVALID_ARG, "raster: objects[%d].texgen[%d]: mode %d is not a texgen mode, or its "
                        "plane is not finite", (int)i, c, (int)ob->texgen[c].mode);
    if ((unsigned)ob->tex_env >= TK_TEX_ENV_COUNT)
      return tk__fail(ctx, TK_ERR_INVALID_ARG, "raster: objects[%d].tex_env %d is not a texture environment", (int)i,
                      (int)ob->tex_env);
  }
  return TK_OK;
}

/* ---- the vertex stage and set-up ------------------------------------------------- */

static tk_status push_tri(const tk_ctx *ctx, tk__frame *f, const tk__rtri *t) {
  if (f->num_tris == f->cap_tris) {
    const int64_t cap = f->cap_tris ? 2 * f->cap_tris : 4096;
    tk__rtri *n = tk_alloc(ctx, (size_t)cap * sizeof *n);
    if (!n) return TK_ERR_NO_MEMORY;
    if (f->num_tris) memcpy(n, f->tris, (size_t)f->num_tris * sizeof *n);
    tk_free(ctx, f->tris);
    f->tris = n, f->cap_tris = cap;
  }
  f->tris[f->num_tris++] = *t;
  return TK_OK;
}

/* A window triangle from three clipped vertices: snapped to the grid,
 * ordered for positive edge functions; culled when asked, dropped when it
 * has no area. */
static tk_status setup(const tk_ctx *ctx, tk__frame *f, const tk__rvert *v[3], int32_t draw) {
  const double sub = (double)(1 << TK_RASTER_SUBPIXEL_BITS);
  double wx[3], wy[3], fx[3], fy[3];
  tk__rtri t;
  for (int i = 0; i < 3; i++)
    if (!(v[i]->clip[3] > 0)) return TK_OK; /* only a point at the eye: nothing to draw */
  for (int i = 0; i < 3; i++) {
    const double iw = 1 / v[i]->clip[3];
    wx[i] = (v[i]->clip[0] * iw + 1) * 0.5 * f->width;
    wy[i] = (v[i]->clip[1] * iw + 1) * 0.5 * f->height; /* GL's y, up */
    fx[i] = wx[i], fy[i] = f->height - wy[i]; /* image rows, down */
    t.x[i] = llround(fx[i] * sub);
    t.y[i] = llround(fy[i] * sub);
    t.z[i] = (float)((v[i]->clip[2] * iw + 1) * 0.5);
    t.q[i] = (float)iw;
    for (int k = 0; k < A_COUNT; k++) t.aq[i][k] = (float)(v[i]->a[k] * iw);
  }
  /* the area in image coordinates (y down): negative for GL's front faces */
  const int64_t area = (t.x[1] - t.x[0]) * (t.y[2] - t.y[0]) - (t.y[1] - t.y[0]) * (t.x[2] - t.x[0]);
  if (area == 0) return TK_OK;
  const int front = area < 0;
  if (f->o.cull_back && !front) return TK_OK;
  if (area < 0) { /* swap vertices 1 and 2 */
    int64_t s;
    s = t.x[1], t.x[1] = t.x[2], t.x[2] = s;
    s = t.y[1], t.y[1] = t.y[2], t.y[2] = s;
    double d = fx[1];
    fx[1] = fx[2], fx[2] = d, d = fy[1], fy[1] = fy[2], fy[2] = d;
    float g = t.z[1];
    t.z[1] = t.z[2], t.z[2] = g;
    g = t.q[1], t.q[1] = t.q[2], t.q[2] = g;
    for (int k = 0; k < A_COUNT; k++) g = t.aq[1][k], t.aq[1][k] = t.aq[2][k], t.aq[2][k] = g;
  }
  int64_t lo_x = t.x[0], hi_x = t.x[0], lo_y = t.y[0], hi_y = t.y[0];
  for (int i = 1; i < 3; i++) {
    lo_x = t.x[i] < lo_x ? t.x[i] : lo_x, hi_x = t.x[i] > hi_x ? t.x[i] : hi_x;
    lo_y = t.y[i] < lo_y ? t.y[i] : lo_y, hi_y = t.y[i] > hi_y ? t.y[i] : hi_y;
  }
  const int64_t half = 1 << (TK_RASTER_SUBPIXEL_BITS - 1), one = 1 << TK_RASTER_SUBPIXEL_BITS;
  /* pixels whose centres (i + 0.5) can be inside */
  int64_t px0 = (lo_x - half + one - 1) >> TK_RASTER_SUBPIXEL_BITS, px1 = (hi_x - half) >> TK_RASTER_SUBPIXEL_BITS;
  int64_t py0 = (lo_y - half + one - 1) >> TK_RASTER_SUBPIXEL_BITS, py1 = (hi_y - half) >> TK_RASTER_SUBPIXEL_BITS;
  if (px0 < 0) px0 = 0;
  if (py0 < 0) py0 = 0;
  if (px1 > f->width - 1) px1 = f->width - 1;
  if (py1 > f->height - 1) py1 = f->height - 1;
  if (px0 > px1 || py0 > py1) return TK_OK;
  t.x0 = (int32_t)px0, t.x1 = (int32_t)px1, t.y0 = (int32_t)py0, t.y1 = (int32_t)py1;
  const int64_t cx = px0 * one + half, cy = py0 * one + half;
  for (int i = 0; i < 3; i++) { /* edge i: from vertex i+1 to vertex i+2, opposite vertex i */
    const int a = (i + 1) % 3, b = (i + 2) % 3;
    const int64_t dx = t.x[b] - t.x[a], dy = t.y[b] - t.y[a];
    t.e0[i] = dx * (cy - t.y[a]) - dy * (cx - t.x[a]);
    t.ex[i] = -dy * one, t.ey[i] = dx * one;
    t.bias[i] = (dy < 0 || (dy == 0 && dx > 0)) ? 0 : -1; /* top-left edges keep their centres */
  }
  /* the weights: edge functions of the unsnapped vertices over their area
   * (the snapped ones when a sliver's unsnapped area has no sign) */
  double fa = (fx[1] - fx[0]) * (fy[2] - fy[0]) - (fy[1] - fy[0]) * (fx[2] - fx[0]);
  const int snapped = !(fa > 1e-9);
  if (snapped) fa = (double)(area < 0 ? -area : area) / (sub * sub);
  const double px = (double)px0 + 0.5, py = (double)py0 + 0.5;
  for (int i = 0; i < 3; i++) {
    const int a = (i + 1) % 3, b = (i + 2) % 3;
    const double ax = snapped ? t.x[a] / sub : fx[a], ay = snapped ? t.y[a] / sub : fy[a];
    const double dx = (snapped ? t.x[b] / sub : fx[b]) - ax, dy = (snapped ? t.y[b] / sub : fy[b]) - ay;
    t.w0[i] = (dx * (py - ay) - dy * (px - ax)) / fa;
    t.wx[i] = -dy / fa, t.wy[i] = dx / fa;
  }
  t.draw = draw;
  return push_tri(ctx, f, &t);
}

/* Sutherland-Hodgman against one plane of the view volume in clip space:
 * s * x_axis + w >= 0. */
static int clip_plane(const tk__rvert *in, int n, tk__rvert *out, int axis, double s) {
  int m = 0;
  for (int i = 0; i < n; i++) {
    const tk__rvert *a = &in[i], *b = &in[(i + 1) % n];
    const double da = s * a->clip[axis] + a->clip[3], db = s * b->clip[axis] + b->clip[3];
    if (da >= 0) out[m++] = *a;
    if ((da >= 0) != (db >= 0)) { /* from the inside vertex, so that both faces of an edge get the same point */
      const tk__rvert *p = da >= 0 ? a : b, *q = da >= 0 ? b : a;
      const double dp = da >= 0 ? da : db, dq = da >= 0 ? db : da, t = dp / (dp - dq);
      tk__rvert *o = &out[m++];
      for (int k = 0; k < 4; k++) o->clip[k] = p->clip[k] + t * (q->clip[k] - p->clip[k]);
      for (int k = 0; k < A_COUNT; k++) o->a[k] = (float)(p->a[k] + t * (q->a[k] - p->a[k]));
    }
  }
  return m;
}

static tk_status draw_triangle(const tk_ctx *ctx, tk__frame *f, const tk__rvert v[3], int32_t draw) {
  int inside = 1;
  for (int i = 0; i < 3 && inside; i++)
    for (int k = 0; k < 3; k++)
      if (fabs(v[i].clip[k]) > v[i].clip[3]) inside = 0;
  if (inside) {
    const tk__rvert *p[3] = {&v[0], &v[1], &v[2]};
    return setup(ctx, f, p, draw);
  }
  tk__rvert a[9], b[9];
  int n = 3;
  memcpy(a, v, 3 * sizeof *v);
  for (int axis = 0; axis < 3 && n; axis++) {
    n = clip_plane(a, n, b, axis, 1);
    n = clip_plane(b, n, a, axis, -1);
  }
  for (int i = 1; i + 1 < n; i++) {
    const tk__rvert *p[3] = {&a[0], &a[i], &a[i + 1]};
    tk_status st = setup(ctx, f, p, draw);
    if (st) return st;
  }
  return TK_OK;
}

static void light_vertex(const tk__frame *f, const tk_raster_material *m, tk__rvert *v) {
  if (f->o.shading == TK_SHADING_UNLIT) {
    for (int k = 0; k < 3; k++) v->a[A_COLOR + k] = m->diffuse[k], v->a[A_SPEC + k] = 0;
    v->a[A_COLOR + 3] = m->alpha;
    return;
  }
  tk__raster_light(f, m, v->a + A_EYE, v->a + A_NORMAL, v->a + A_COLOR, v->a + A_SPEC);
}

/* 1 / |dp/du| and 1 / |dp/dv| of a face in eye space, at its vertices
 * (bump maps: slopes per unit of u-v to slopes along the surface) */
static void face_scales(tk__rvert v[3]) {
  const float *q0 = v[0].a + A_UV, *q1 = v[1].a + A_UV, *q2 = v[2].a + A_UV;
  const double du1 = (double)q1[0] - q0[0], dv1 = (double)q1[1] - q0[1];
  const double du2 = (double)q2[0] - q0[0], dv2 = (double)q2[1] - q0[1];
  const double det = du1 * dv2 - du2 * dv1;
  double pu = 0, pv = 0;
  for (int k = 0; k < 3; k++) {
    const double e1 = (double)v[1].a[A_EYE + k] - v[0].a[A_EYE + k], e2 = (double)v[2].a[A_EYE + k] - v[0].a[A_EYE + k];
    const double a = (e1 * dv2 - e2 * dv1), b = (e2 * du1 - e1 * du2);
    pu += a * a, pv += b * b;
  }
  const double su = det != 0 && pu > 0 ? fabs(det) / sqrt(pu) : 0, sv = det != 0 && pv > 0 ? fabs(det) / sqrt(pv) : 0;
  for (int i = 0; i < 3; i++) v[i].a[A_SCALE] = (float)su, v[i].a[A_SCALE + 1] = (float)sv;
}

/* glTexGen at a vertex whose eye position and normal are set */
static void texgen(const tk_texgen g[2], const double p[4], tk__rvert *v) {
  const float *e = v->a + A_EYE, *n = v->a + A_NORMAL;
  float r[3] = {0, 0, 0}, m = 1;
  if (g[0].mode == TK_TEXGEN_SPHERE_MAP || g[1].mode == TK_TEXGEN_SPHERE_MAP) {
    const float l = sqrtf(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]);
    const float u[3] = {l > 0 ? e[0] / l : 0, l > 0 ? e[1] / l : 0, l > 0 ? e[2] / l : 0};
    const float nu = n[0] * u[0] + n[1] * u[1] + n[2] * u[2];
    for (int k = 0; k < 3; k++) r[k] = u[k] - 2 * n[k] * nu;
    m = 2 * sqrtf(r[0] * r[0] + r[1] * r[1] + (r[2] + 1) * (r[2] + 1));
  }
  for (int c = 0; c < 2; c++) {
    const float *q = g[c].plane;
    switch (g[c].mode) {
    case TK_TEXGEN_OBJECT_LINEAR: v->a[A_UV + c] = (float)(q[0] * p[0] + q[1] * p[1] + q[2] * p[2] + q[3]); break;
    case TK_TEXGEN_EYE_LINEAR: v->a[A_UV + c] = q[0] * e[0] + q[1] * e[1] + q[2] * e[2] + q[3]; break;
    case TK_TEXGEN_SPHERE_MAP: v->a[A_UV + c] = m > 0 ? r[c] / m + 0.5f : 0.5f; break;
    default: break;
    }
  }
}

/* A vertex of object position p (w 1), corner normal n, u-v and tangent
 * (each may be NULL): eye and clip positions, eye normal, u-v or texgen,
 * the lit colours (Gouraud, unlit), the eye-space tangent. */
static void make_vertex(const tk__frame *f, const tk_raster_object *ob, const double mv[16], const double mvp[16],
                        const double nm[9], const tk__draw *d, const double p[4], const float *n, const float *uv,
                        const float *t, tk__rvert *v) {
  double e[4];
  mat_apply(mv, p, e);
  mat_apply(mvp, p, v->clip);
  memset(v->a, 0, sizeof v->a);
  for (int k = 0; k < 3; k++) v->a[A_EYE + k] = (float)(e[k] / e[3]);
  if (n) {
    double en[3];
    for (int k = 0; k < 3; k++) en[k] = nm[3 * k] * n[0] + nm[3 * k + 1] * n[1] + nm[3 * k + 2] * n[2];
    normalize_d(en);
    for (int k = 0; k < 3; k++) v->a[A_NORMAL + k] = (float)en[k];
  }
  if (uv) v->a[A_UV] = uv[0], v->a[A_UV + 1] = uv[1];
  if (ob->texgen[0].mode || ob->texgen[1].mode) texgen(ob->texgen, p, v);
  if (f->o.shading == TK_SHADING_GOURAUD || f->o.shading == TK_SHADING_UNLIT) light_vertex(f, &d->mat, v);
  if (t) {
    double et[3];
    for (int k = 0; k < 3; k++) et[k] = mv[4 * k] * t[0] + mv[4 * k + 1] * t[1] + mv[4 * k + 2] * t[2];
    normalize_d(et);
    for (int k = 0; k < 3; k++) v->a[A_TAN + k] = (float)et[k];
    v->a[A_TAN + 3] = t[3];
  }
}

/* A face cut into level^2 triangles whose vertices are displaced along
 * their normals (displace.c), each drawn as a face of its own. */
static tk_status draw_displaced(const tk_ctx *ctx, tk__frame *f, const tk_raster_object *ob, const double mv[16],
                                const double mvp[16], const double nm[9], const tk__draw *d, int32_t draw, int32_t face,
                                const float *tangents, int level) {
  const tk_mesh *m = ob->mesh;
  tk__dvert corners[3], grid[TK__DISPLACE_MAX_GRID];
  for (int i = 0; i < 3; i++) {
    const int32_t c = m->face_start[face] + i, vi = m->corner_vertex[c];
    for (int k = 0; k < 3; k++) corners[i].p[k] = m->positions[3 * vi + k], corners[i].n[k] = m->corner_normal[3 * c + k];
    for (int k = 0; k < 2; k++) corners[i].uv[k] = m->corner_uv[2 * c + k];
    for (int k = 0; k < 4; k++) corners[i].t[k] = tangents[4 * (size_t)c + k];
  }
  tk__raster_displace(d->maps, corners, level, grid);
  for (int j = 0; j < level; j++)
    for (int i = 0; i + j < level; i++)
      for (int up = 0; up < 2; up++) { /* the triangle (i, j) (i+1, j) (i, j+1), and the one above it */
        if (up && i + j + 1 >= level) continue;
        const int idx[2][3] = {{tk__displace_index(level, i, j), tk__displace_index(level, i + 1, j), tk__displace_index(level, i, j + 1)},
                               {tk__displace_index(level, i + 1, j), tk__displace_index(level, i + 1, j + 1), tk__displace_index(level, i, j + 1)}};
        tk__rvert v[3];
        for (int q = 0; q < 3; q++) {
          const tk__dvert *g = &grid[idx[up][q]];
          const double p[4] = {g->p[0], g->p[1], g->p[2], 1};
          make_vertex(f, ob, mv, mvp, nm, d, p, g->n, g->uv, g->t, &v[q]);
        }
        face_scales(v);
        if (f->o.shading == TK_SHADING_FLAT) { /* lit at the last vertex, with its normal */
          light_vertex(f, &d->mat, &v[2]);
          for (int q = 0; q < 2; q++) memcpy(v[q].a + A_COLOR, v[2].a + A_COLOR, 7 * sizeof(float));
        }
        tk_status st = draw_triangle(ctx, f, v, draw);
        if (st) return st;
      }
  return TK_OK;
}

/* The tessellation level of an object's displaced faces: its longest edge
 * on screen cut to about a pixel, the same for every face (so shared edges
 * get the same points: no cracks), at most TK__DISPLACE_MAX_LEVEL, and at
 * most about 2^22 triangles in all. */
static int displace_level(const tk__frame *f, const tk_mesh *m, const double mvp[16]) {
  double longest = 0;
  for (int32_t face = 0; face < m->num_faces; face++) {
    double w[3][2];
    int ok = 1;
    for (int i = 0; i < 3 && ok; i++) {
      const int32_t vi = m->corner_vertex[m->face_start[face] + i];
      const double p[4] = {m->positions[3 * vi], m->positions[3 * vi + 1], m->positions[3 * vi + 2], 1};
      double c[4];
      mat_apply(mvp, p, c);
      if (!(c[3] > 0)) ok = 0;
      else w[i][0] = c[0] / c[3] * f->width / 2, w[i][1] = c[1] / c[3] * f->height / 2;
    }
    for (int i = 0; ok && i < 3; i++) {
      const double dx = w[i][0] - w[(i + 1) % 3][0], dy = w[i][1] - w[(i + 1) % 3][1], l = sqrt(dx * dx + dy * dy);
      if (l > longest && l < 1e6) longest = l;
    }
  }
  int level = (int)ceil(longest);
  if (level < 1) level = 1;
  if (level > TK__DISPLACE_MAX_LEVEL) level = TK__DISPLACE_MAX_LEVEL;
  while (level > 1 && (double)m->num_faces * level * level > 4194304.0) level--;
  return level;
}

static tk_status draw_object(const tk_ctx *ctx, tk__frame *f, const tk_raster_object *ob, const double view[16],
                             const double proj[16], int32_t first_draw) {
  const tk_mesh *m = ob->mesh;
  double id[16], mv[16], nm[9], mvp[16];
  tk__raster_mat_mul(view, model_of(ob, id), mv);
  tk__raster_mat_mul(proj, mv, mvp);
  if (!mat_normal(mv, nm)) memset(nm, 0, sizeof nm); /* a flattening model: no normals */
  /* tangent frames when a draw of the object has a normal or bump map */
  float *tangents = NULL;
  for (int32_t k = 0; k <= m->num_materials && !tangents; k++)
    if (f->draws[first_draw + k].tangents) {
      if (!(tangents = tk_alloc(ctx, (size_t)m->num_corners * 4 * sizeof *tangents))) return TK_ERR_NO_MEMORY;
      tk_status st = tk_mesh_tangents(ctx, m, tangents);
      if (st) return tk_free(ctx, tangents), st;
    }
  int level = 1;
  for (int32_t k = 0; k <= m->num_materials && level == 1; k++)
    if (f->draws[first_draw + k].maps && f->draws[first_draw + k].maps->displacement) level = displace_level(f, m, mvp);
  for (int32_t face = 0; face < m->num_faces; face++) {
    const int32_t mat = m->face_material && !ob->use_override ? m->face_material[face] : -1;
    const int32_t draw = first_draw + (mat >= 0 && mat < m->num_materials ? mat + 1 : 0);
    const tk__draw *d = &f->draws[draw];
    if (d->maps && d->maps->displacement && tangents) { /* tessellated and displaced (displace.c) */
      tk_status st = draw_displaced(ctx, f, ob, mv, mvp, nm, d, draw, face, tangents, level);
      if (st) return tk_free(ctx, tangents), st;
      continue;
    }
    tk__rvert v[3];
    for (int i = 0; i < 3; i++) {
      const int32_t c = m->face_start[face] + i, vi = m->corner_vertex[c];
      const double p[4] = {m->positions[3 * vi], m->positions[3 * vi + 1], m->positions[3 * vi + 2], 1};
      make_vertex(f, ob, mv, mvp, nm, d, p, m->corner_normal ? m->corner_normal + 3 * c : NULL,
                  m->corner_uv ? m->corner_uv + 2 * c : NULL, tangents && d->tangents ? tangents + 4 * (size_t)c : NULL,
                  &v[i]);
    }
    if (tangents && d->tangents) face_scales(v);
    if (f->o.shading == TK_SHADING_FLAT) { /* once per face, the result on every vertex */
      tk__rvert at = v[2];                 /* GL: the provoking (last) vertex */
      if (!f->o.gl) {                      /* the centroid, with the face's normal */
        const float *p0 = v[0].a + A_EYE, *p1 = v[1].a + A_EYE, *p2 = v[2].a + A_EYE;
        const float e1[3] = {p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]};
        const float e2[3] = {p2[0] - p0[0], p2[1] - p0[1], p2[2] - p0[2]};
        for (int k = 0; k < 3; k++) at.a[A_EYE + k] = (p0[k] + p1[k] + p2[k]) / 3;
        at.a[A_NORMAL] = e1[1] * e2[2] - e1[2] * e2[1];
        at.a[A_NORMAL + 1] = e1[2] * e2[0] - e1[0] * e2[2];
        at.a[A_NORMAL + 2] = e1[0] * e2[1] - e1[1] * e2[0];
      }
      light_vertex(f, &d->mat, &at);
      for (int i = 0; i < 3; i++) memcpy(v[i].a + A_COLOR, at.a + A_COLOR, 7 * sizeof(float));
    }
    tk_status st = draw_triangle(ctx, f, v, draw);
    if (st) return tk_free(ctx, tangents), st;
  }
  tk_free(ctx, tangents);
  return TK_OK;
}

/* ---- the frame --------------------------------------------------------------------- */

static int frame_threads(const tk_ctx *ctx, int64_t pixels) {
#ifdef _OPENMP
  const int t = tk__ctx(ctx)->threads;
  if (pixels < 16384) return 1;
  return t > 0 ? t : omp_get_max_threads();
#else
  (void)ctx, (void)pixels;
  return 1;
#endif
}

static void eye_lights(tk__frame *f, const double view[16]) {
  const tk_raster_opts *o = &f->o;
  f->num_lights = o->num_lights;
  tk_raster_light def;
  const tk_raster_light *src = o->lights;
  if (o->num_lights == 0 && !o->no_default_light && o->shading != TK_SHADING_UNLIT) {
    memset(&def, 0, sizeof def); /* a white light over the camera's right shoulder, far away */
    def.position[0] = 0.5f, def.position[1] = 0.6f, def.position[2] = 1.0f;
    for (int k = 0; k < 3; k++) def.diffuse[k] = def.specular[k] = 1;
    def.eye_space = 1;
    src = &def;
    f->num_lights = 1;
  }
  for (int i = 0; i < f->num_lights; i++) {
    const tk_raster_light *l = &src[i];
    tk__elight *e = &f->lights[i];
    double p[4] = {l->position[0], l->position[1], l->position[2], l->position[3]}, q[4];
    if (l->eye_space) memcpy(q, p, sizeof q);
    else mat_apply(view, p, q);
    if (q[3] == 0) normalize_d(q);
    for (int k = 0; k < 4; k++) e->pos[k] = (float)q[k];
    for (int k = 0; k < 3; k++) {
      e->ambient[k] = l->ambient[k], e->diffuse[k] = l->diffuse[k], e->specular[k] = l->specular[k];
      e->att[k] = l->attenuation[k];
    }
    if (l->attenuation[0] == 0 && l->attenuation[1] == 0 && l->attenuation[2] == 0) e->att[0] = 1;
  }
  const int zero = o->global_ambient[0] == 0 && o->global_ambient[1] == 0 && o->global_ambient[2] == 0;
  for (int k = 0; k < 3; k++)
    f->global_ambient[k] = o->no_global_ambient ? 0 : zero ? 0.2f : o->global_ambient[k];
}

void tk__raster_geometry(const tk__frame *f, const float a[A_COUNT], size_t p) {
  if (f->o.pass == TK_RASTER_PASS_DEPTH) {
    f->pass[p] = -a[A_EYE + 2];
    return;
  }
  float n[3] = {a[A_NORMAL], a[A_NORMAL + 1], a[A_NORMAL + 2]};
  const float l = sqrtf(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  for (int k = 0; k < 3; k++) f->pass[4 * p + k] = l > 0 ? n[k] / l : 0;
  f->pass[4 * p + 3] = 1;
}

/* The mean of each pixel's n x n samples into out (raster.h: OUTPUT):
 * colour weighted by alpha, in linear light unless gl. */
static void resolve(const tk__frame *f, int32_t n, tk_image *out) {
  float decode[256];
  for (int c = 0; c < 256; c++) decode[c] = f->o.gl ? (float)c / 255.0f : tk_srgb_to_linear((float)c / 255.0f);
  const float inv = 1.0f / (float)(n * n);
  for (int32_t y = 0; y < out->height; y++)
    for (int32_t x = 0; x < out->width; x++) {
      float sum[4] = {0, 0, 0, 0};
      for (int32_t j = 0; j < n; j++) {
        const uint8_t *s = f->rgba + 4 * ((size_t)(y * n + j) * f->width + (size_t)x * n);
        for (int32_t i = 0; i < n; i++, s += 4) {
          const float a = (float)s[3] / 255.0f;
          for (int k = 0; k < 3; k++) sum[k] += decode[s[k]] * a;
          sum[3] += a;
        }
      }
      uint8_t *o = (uint8_t *)tk_image_row(out, y) + 4 * (size_t)x;
      const float a = sum[3] * inv;
      const float t = f->o.dither ? tk__raster_dither(x, y) : 0.0f;
      for (int k = 0; k < 3; k++) o[k] = tk__raster_encode_at(f->o.gl, sum[3] > 0 ? sum[k] / sum[3] : 0, t);
      o[3] = (uint8_t)((a < 1 ? a : 1) * 255.0f + 0.5f);
    }
}

static void frame_free(const tk_ctx *ctx, tk__frame *f) {
  tk_free(ctx, f->samples);
  tk_free(ctx, f->draws);
  tk_free(ctx, f->tris);
  tk_free(ctx, f->depth);
}

tk_status tk_raster_render(const tk_ctx *ctx, const tk_raster_object *objects, int32_t num_objects,
                           const tk_raster_opts *opts_in, tk_image *out) {
  if (!out) return TK_ERR_INVALID_ARG;
  memset(out, 0, sizeof *out);
  tk__frame f;
  memset(&f, 0, sizeof f);
  tk__opts_take(&f.o, sizeof f.o, opts_in, offsetof(tk_raster_opts, environment)); /* part 1's layout first */
  tk_status st = check_opts(ctx, &f.o);
  if (st) return st;
  if (num_objects < 0 || (num_objects > 0 && !objects))
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "raster: %d objects at %p", (int)num_objects, (const void *)objects);
  const int lit = f.o.shading != TK_SHADING_UNLIT;
  int64_t draws = 0;
  for (int32_t i = 0; i < num_objects; i++) {
    if ((st = check_object(ctx, &objects[i], i, lit))) return st;
    draws += 1 + objects[i].mesh->num_materials;
  }
  f.width = f.o.width, f.height = f.o.height;
  tk_raster_camera cam;
  if ((st = tk_raster_frame(ctx, objects, num_objects, &f.o.camera, (double)f.width / f.height, &cam))) return st;
  double view[16], proj[16];
  look_at(&cam, view);
  projection(&cam, (double)f.width / f.height, proj);
  eye_lights(&f, view);
  for (int r = 0; r < 3; r++) /* world from eye: the view's rotation transposed */
    for (int k = 0; k < 3; k++) f.eye_to_world[3 * r + k] = (float)view[4 * k + r];
  f.orthographic = cam.orthographic;
  f.ray_y = (float)tan(cam.fovy * M_PI / 360), f.ray_x = f.ray_y * (float)f.width / (float)f.height;
  f.phong_pixels = f.o.shading == TK_SHADING_PHONG;
  const int color = f.o.pass == TK_RASTER_PASS_COLOR, n = f.o.ssaa;
  if (color) st = tk__image_alloc(ctx, f.width, f.height, 4, TK_FORMAT_U8, 0, out);
  else st = tk__image_alloc(ctx, f.width, f.height, f.o.pass == TK_RASTER_PASS_DEPTH ? 1 : 4, TK_FORMAT_F32, 1, out);
  if (st) return st;
  out->colorspace = color ? TK_COLOR_SRGB : TK_COLOR_DATA;
  f.pass = color ? NULL : out->data;
  /* the samples: the output itself, or n x n a pixel (and the colour the
   * tiles clear for the other passes) */
  size_t sample_bytes = 0;
  if (n > 1 || !color) {
    f.width *= n, f.height *= n;
    if ((st = tk__image_check_size_of(ctx, "raster: the supersampled frame", f.width, f.height, 4, TK_FORMAT_U8,
                                      &sample_bytes))) {
      tk_image_free(ctx, out);
      return st;
    }
    f.samples = f.rgba = tk_alloc(ctx, sample_bytes);
  } else {
    f.rgba = out->data;
  }
  f.depth = tk_alloc(ctx, (size_t)f.width * f.height * sizeof *f.depth);
  f.draws = tk_alloc(ctx, (size_t)(draws ? draws : 1) * sizeof *f.draws);
  if (!f.depth || !f.draws || !f.rgba) {
    frame_free(ctx, &f);
    tk_image_free(ctx, out);
    return TK_ERR_NO_MEMORY;
  }
  /* the draws: per object, its override material then each of its materials */
  int32_t nd = 0;
  for (int32_t i = 0; i < num_objects; i++) {
    const tk_raster_object *ob = &objects[i];
    for (int32_t k = -1; k < ob->mesh->num_materials; k++) {
      tk__draw *d = &f.draws[nd++];
      d->mat = k < 0 ? ob->material : tk_raster_material_from_mtl(&ob->mesh->materials[k]);
      d->tex = ob->texture ? ob->texture : (k >= 0 && ob->diffuse_maps) ? ob->diffuse_maps[k] : NULL;
      if (d->tex && !ob->mesh->corner_uv && !ob->texgen[0].mode && !ob->texgen[1].mode) d->tex = NULL;
      d->sampler = &ob->sampler;
      d->env = ob->tex_env;
      d->maps = ob->every_face_maps ? ob->every_face_maps : (k >= 0 && ob->maps) ? &ob->maps[k] : NULL;
      d->tangents = d->maps && (d->maps->normal || d->maps->bump || d->maps->displacement) && ob->mesh->corner_uv &&
                    ob->mesh->corner_normal;
    }
  }
  /* room for a triangle a face (clipping may add some: push_tri grows it) */
  int64_t faces = 0;
  for (int32_t i = 0; i < num_objects; i++) faces += objects[i].mesh->num_faces;
  if (faces > 0 && (size_t)faces <= SIZE_MAX / sizeof *f.tris && (f.tris = tk_alloc(ctx, (size_t)faces * sizeof *f.tris)))
    f.cap_tris = faces;
  nd = 0;
  for (int32_t i = 0; i < num_objects && !st; i++) {
    st = draw_object(ctx, &f, &objects[i], view, proj, nd);
    nd += 1 + objects[i].mesh->num_materials;
  }
  if (st) {
    frame_free(ctx, &f);
    tk_image_free(ctx, out);
    return st;
  }
  const float *bg = f.o.background;
  for (int k = 0; k < 3; k++) f.background[k] = tk__raster_encode(f.o.gl, bg[k]);
  f.background[3] = (uint8_t)((bg[3] > 0 ? (bg[3] < 1 ? bg[3] : 1) : 0) * 255.0f + 0.5f);
  /* the tiles, each with the list of triangles whose bounds meet it, in
   * submission order: so each pixel sees its triangles in that order */
  const int32_t tiles_x = (f.width + TILE - 1) / TILE, tiles_y = (f.height + TILE - 1) / TILE;
  const int64_t tiles = (int64_t)tiles_x * tiles_y;
  int64_t *start = tk_calloc(ctx, (size_t)tiles + 1, sizeof *start), entries = 0;
  for (int64_t k = 0; start && k < f.num_tris; k++) {
    const tk__rtri *t = &f.tris[k];
    for (int32_t ty = t->y0 / TILE; ty <= t->y1 / TILE; ty++)
      for (int32_t tx = t->x0 / TILE; tx <= t->x1 / TILE; tx++) start[(int64_t)ty * tiles_x + tx + 1]++;
  }
  for (int64_t ti = 0; start && ti < tiles; ti++) start[ti + 1] += start[ti];
  if (start) entries = start[tiles];
  int32_t *list = start ? tk_alloc(ctx, (size_t)(entries ? entries : 1) * sizeof *list) : NULL;
  int64_t *fill = list ? tk_alloc(ctx, (size_t)tiles * sizeof *fill) : NULL;
  if (!fill || f.num_tris > INT32_MAX) {
    tk_free(ctx, start), tk_free(ctx, list), tk_free(ctx, fill);
    frame_free(ctx, &f);
    tk_image_free(ctx, out);
    return f.num_tris > INT32_MAX ? tk__fail(ctx, TK_ERR_TOO_LARGE, "raster: more than 2^31 triangles") : TK_ERR_NO_MEMORY;
  }
  memcpy(fill, start, (size_t)tiles * sizeof *fill);
  for (int64_t k = 0; k < f.num_tris; k++) {
    const tk__rtri *t = &f.tris[k];
    for (int32_t ty = t->y0 / TILE; ty <= t->y1 / TILE; ty++)
      for (int32_t tx = t->x0 / TILE; tx <= t->x1 / TILE; tx++) list[fill[(int64_t)ty * tiles_x + tx]++] = (int32_t)k;
  }
  const int threads = frame_threads(ctx, (int64_t)f.width * f.height);
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
  for (int64_t ti = 0; ti < tiles; ti++) {
    const int32_t tx0 = (int32_t)(ti % tiles_x) * TILE, ty0 = (int32_t)(ti / tiles_x) * TILE;
    const int32_t tx1 = tx0 + TILE < f.width ? tx0 + TILE : f.width, ty1 = ty0 + TILE < f.height ? ty0 + TILE : f.height;
    for (int32_t y = ty0; y < ty1; y++)
      for (int32_t x = tx0; x < tx1; x++) {
        f.depth[(size_t)y * f.width + x] = 1.0f;
        if (f.o.environment && f.o.env_background && !f.o.gl) tk__raster_env_background(&f, x, y, f.rgba + 4 * ((size_t)y * f.width + x));
        else memcpy(f.rgba + 4 * ((size_t)y * f.width + x), f.background, 4);
      }
    for (int64_t k = start[ti]; k < start[ti + 1]; k++) tk__raster_tri(&f, &f.tris[list[k]], tx0, ty0, tx1, ty1);
  }
  tk_free(ctx, start), tk_free(ctx, list), tk_free(ctx, fill);
  if (color && n > 1) resolve(&f, n, out);
  frame_free(ctx, &f);
  return TK_OK;
}
