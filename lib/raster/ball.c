/* The material ball (raster.h: tk_raster_material_ball): a sphere on a
 * ground plane under a key light and an environment, the scene the other
 * tools' previews show their maps in. */
#include "raster_internal.h"

#include <math.h>
#include <string.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

enum { RINGS = 48, SEGS = 96 };

/* a mesh of nv vertices and nf triangles, its arrays from ctx */
static tk_status mesh_alloc(const tk_ctx *ctx, int32_t nv, int32_t nf, tk_mesh *m) {
  memset(m, 0, sizeof *m);
  m->positions = tk_alloc(ctx, (size_t)nv * 3 * sizeof(float));
  m->face_start = tk_alloc(ctx, ((size_t)nf + 1) * sizeof(int32_t));
  m->corner_vertex = tk_alloc(ctx, (size_t)nf * 3 * sizeof(int32_t));
  m->corner_uv = tk_alloc(ctx, (size_t)nf * 6 * sizeof(float));
  m->corner_normal = tk_alloc(ctx, (size_t)nf * 9 * sizeof(float));
  if (!m->positions || !m->face_start || !m->corner_vertex || !m->corner_uv || !m->corner_normal) return TK_ERR_NO_MEMORY;
  m->num_vertices = nv, m->num_faces = nf, m->num_corners = 3 * nf, m->num_polygons = nf;
  for (int32_t f = 0; f <= nf; f++) m->face_start[f] = 3 * f;
  return TK_OK;
}

static void mesh_release(const tk_ctx *ctx, tk_mesh *m) {
  tk_free(ctx, m->positions), tk_free(ctx, m->face_start), tk_free(ctx, m->corner_vertex);
  tk_free(ctx, m->corner_uv), tk_free(ctx, m->corner_normal);
}

/* corner k of the mesh: vertex v, u-v, normal */
static void corner(tk_mesh *m, int32_t k, int32_t v, float u, float t, const float n[3]) {
  m->corner_vertex[k] = v, m->corner_uv[2 * k] = u, m->corner_uv[2 * k + 1] = t;
  for (int j = 0; j < 3; j++) m->corner_normal[3 * k + j] = n[j];
}

/* the unit sphere, u-v by longitude (one turn) and latitude */
static void sphere(tk_mesh *m) {
  for (int r = 0; r <= RINGS; r++)
    for (int g = 0; g <= SEGS; g++) {
      const double th = M_PI * r / RINGS, ph = 2 * M_PI * g / SEGS;
      float *p = m->positions + 3 * (size_t)(r * (SEGS + 1) + g);
      p[0] = (float)(sin(th) * sin(ph)), p[1] = (float)cos(th), p[2] = (float)(sin(th) * cos(ph));
    }
  int32_t k = 0;
  for (int r = 0; r < RINGS; r++)
    for (int g = 0; g < SEGS; g++) {
      const int32_t a = r * (SEGS + 1) + g, b = a + 1, c = a + SEGS + 1, d = c + 1;
      const int32_t q[6] = {a, c, d, a, d, b};
      for (int i = 0; i < 6; i++) {
        const int32_t v = q[i], vr = v / (SEGS + 1), vg = v % (SEGS + 1);
        corner(m, k++, v, (float)vg / SEGS, 1 - (float)vr / RINGS, m->positions + 3 * (size_t)v);
      }
    }
}

/* the ground: a square of side 8 at y = -1, u-v a unit a world unit */
static void ground(tk_mesh *m) {
  static const float up[3] = {0, 1, 0};
  const float s = 4;
  const float xz[4][2] = {{-s, s}, {s, s}, {s, -s}, {-s, -s}};
  for (int i = 0; i < 4; i++) {
    float *p = m->positions + 3 * i;
    p[0] = xz[i][0], p[1] = -1, p[2] = xz[i][1];
  }
  const int32_t q[6] = {0, 1, 2, 0, 2, 3};
  for (int i = 0; i < 6; i++) corner(m, i, q[i], xz[q[i]][0] + s, xz[q[i]][1] + s, up);
}

tk_status tk_raster_material_ball(const tk_ctx *ctx, const tk_raster_maps *maps, const tk_texture *diffuse,
                                  const tk_raster_env *env, int32_t size, tk_image *out) {
  if (!out) return TK_ERR_INVALID_ARG;
  memset(out, 0, sizeof *out);
  if (size < 1 || size > 16384) return tk__fail(ctx, TK_ERR_INVALID_ARG, "raster: material ball size %d", (int)size);
  tk_mesh ball, floor_;
  tk_status st = mesh_alloc(ctx, (RINGS + 1) * (SEGS + 1), 2 * RINGS * SEGS, &ball);
  if (!st) st = mesh_alloc(ctx, 4, 2, &floor_);
  else memset(&floor_, 0, sizeof floor_);
  if (!st) {
    sphere(&ball), ground(&floor_);
    tk_raster_object ob[2];
    memset(ob, 0, sizeof ob);
    ob[0].mesh = &ball, ob[1].mesh = &floor_;
    ob[0].every_face_maps = maps, ob[0].texture = diffuse;
    ob[0].sampler = tk_sampler_gl();
    ob[0].sampler.min_filter = TK_SAMPLE_LINEAR_MIPMAP_LINEAR;
    for (int k = 0; k < 3; k++) {
      ob[0].material.ambient[k] = 0.1f, ob[0].material.diffuse[k] = 0.7f, ob[0].material.specular[k] = 0.4f;
      ob[1].material.ambient[k] = 0.1f, ob[1].material.diffuse[k] = 0.45f;
    }
    ob[0].material.shininess = 40, ob[0].material.alpha = ob[1].material.alpha = 1;
    tk_raster_opts o;
    tk_raster_opts_init(&o);
    o.width = o.height = size;
    o.camera.eye[1] = 0.8, o.camera.eye[2] = 4.4, o.camera.target[1] = -0.25, o.camera.fovy = 38;
    o.num_lights = 1; /* the key light: upper left, in front, far away */
    tk_raster_light *l = &o.lights[0];
    l->position[0] = -0.6f, l->position[1] = 0.9f, l->position[2] = 0.7f;
    for (int k = 0; k < 3; k++) l->diffuse[k] = env ? 0.6f : 0.9f, l->specular[k] = 1;
    o.background[0] = o.background[1] = o.background[2] = 0.18f, o.background[3] = 1;
    if (env) o.environment = env, o.env_diffuse = 1, o.env_background = 1;
    st = tk_raster_render(ctx, ob, 2, &o, out);
  }
  mesh_release(ctx, &ball), mesh_release(ctx, &floor_);
  return st;
}
