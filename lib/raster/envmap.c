/* Environments for the rasterizer (raster.h: ENVIRONMENTS): an envbake
 * layout read by direction through lib/env's own mapping (tk_env_from_dir;
 * cube layouts become GL faces by tk_env_convert, texel for texel, and are
 * sampled seamlessly), envbake's glossy levels and its irradiance SH. */
#include "raster_internal.h"
#include "texkit/mip.h"

#include <math.h>
#include <string.h>

struct tk_raster_env {
  tk_env_layout layout; /* of `mirror`: FACES for every cube layout */
  tk_texture mirror;    /* level 0 alone: 2D, or a cube */
  tk_env faces;         /* a cube layout's six GL faces (owned) */
  tk_texture glossy;    /* a cube of the prefiltered levels, or kind 2D with no levels */
  int has_glossy;
  tk_env_sh sh;
};

static tk_sampler bilinear(tk_env_layout l) {
  tk_sampler s = tk_sampler_gl();
  s.min_filter = TK_SAMPLE_LINEAR, s.mag_filter = TK_SAMPLE_LINEAR;
  s.wrap_s = l == TK_ENV_LATLONG ? TK_WRAP_REPEAT : TK_WRAP_CLAMP; /* the lat-long wraps in longitude */
  s.wrap_t = TK_WRAP_CLAMP;
  return s;
}

void tk_raster_env_free(const tk_ctx *ctx, tk_raster_env *e) {
  if (!e) return;
  tk_texture_free(ctx, &e->mirror);
  tk_texture_free(ctx, &e->glossy);
  tk_env_free(ctx, &e->faces);
  tk_free(ctx, e);
}

tk_status tk_raster_env_new(const tk_ctx *ctx, const tk_env *mirror, const tk_mip_chain *glossy,
                            const tk_env_sh *sh, tk_raster_env **out) {
  if (!out || !mirror) return tk__fail(ctx, TK_ERR_INVALID_ARG, "raster env: no environment");
  *out = NULL;
  tk_raster_env *e = tk_calloc(ctx, 1, sizeof *e);
  if (!e) return TK_ERR_NO_MEMORY;
  tk_texture_opts to;
  tk_texture_opts_init(&to);
  to.values = TK_VALUES_LINEAR;
  tk_status st = TK_OK;
  if (tk_env_faces(mirror->layout) == 6) {
    /* GL's faces at the source's own size, nearest: each output texel centre
     * is a source texel centre, so the faces hold the source's texels */
    tk_env_convert_opts co;
    tk_env_convert_opts_init(&co);
    co.nearest = 1;
    st = tk_env_convert(ctx, mirror, TK_ENV_FACES, &co, &e->faces);
    tk_mip_chain c[6];
    const tk_mip_chain *cp[6];
    for (int f = 0; f < 6 && !st; f++) {
      memset(&c[f], 0, sizeof c[f]);
      c[f].num_levels = 1, c[f].levels[0] = e->faces.faces[f];
      c[f].levels[0].colorspace = TK_COLOR_DATA, c[f].levels[0].alpha = TK_ALPHA_NONE;
      cp[f] = &c[f];
    }
    if (!st) st = tk_texture_cube_from_chains(ctx, cp, &to, &e->mirror);
    e->layout = TK_ENV_FACES;
  } else {
    tk_image view = mirror->faces[0];
    view.colorspace = TK_COLOR_DATA, view.alpha = TK_ALPHA_NONE; /* environments are linear light */
    st = tk_texture_from_image(ctx, &view, &to, &e->mirror);
    e->layout = mirror->layout;
  }
  if (!st && glossy) {
    const tk_mip_chain *cp[6] = {&glossy[0], &glossy[1], &glossy[2], &glossy[3], &glossy[4], &glossy[5]};
    st = tk_texture_cube_from_chains(ctx, cp, &to, &e->glossy);
    e->has_glossy = !st;
  }
  if (!st) {
    if (sh) e->sh = *sh;
    else st = tk_env_sh_project(ctx, mirror, &e->sh);
  }
  if (st) {
    tk_raster_env_free(ctx, e);
    return st;
  }
  *out = e;
  return TK_OK;
}

void tk_raster_env_sample(const tk_raster_env *e, const float dir[3], float roughness, float out[4]) {
  const float l = sqrtf(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
  const float d[3] = {l > 0 ? dir[0] / l : 0, l > 0 ? dir[1] / l : 0, l > 0 ? dir[2] / l : 1};
  const tk_sampler s = bilinear(e->layout);
  if (roughness > 0 && e->has_glossy) {
    /* envbake's default levels: level k has roughness k / (levels - 1) */
    tk_sampler g = s;
    g.min_filter = TK_SAMPLE_LINEAR_MIPMAP_LINEAR;
    const float r = roughness < 1 ? roughness : 1;
    tk_texture_sample_cube(&e->glossy, &g, d, r * (float)(e->glossy.num_levels - 1), out);
  } else if (e->mirror.kind == TK_TEXTURE_CUBE) {
    tk_texture_sample_cube(&e->mirror, &s, d, -INFINITY, out);
  } else {
    double dd[3] = {d[0], d[1], d[2]}, u, t;
    int face;
    tk_env_from_dir(e->layout, dd, &face, &u, &t);
    tk_texture_sample(&e->mirror, &s, (float)u, (float)(1 - t), -INFINITY, out); /* t down, v up */
  }
  out[3] = 1;
}

void tk_raster_env_irradiance(const tk_raster_env *e, const float dir[3], float out[3]) {
  const double d[3] = {dir[0], dir[1], dir[2]};
  double E[3];
  tk_env_sh_irradiance(&e->sh, d, E);
  for (int k = 0; k < 3; k++) out[k] = E[k] > 0 ? (float)E[k] : 0;
}

float tk__raster_roughness_of(float shininess) {
  /* env.h's PHONG lobe of GGX's width: n = 1 / (2 alpha^2) - 1/2, alpha = roughness^2 */
  if (!(shininess > 0)) return 1; /* (n + 1) / (2 pi) (R.L)^0: the widest lobe */
  const float alpha = sqrtf(1.0f / (2 * shininess + 1));
  return sqrtf(alpha);
}

void tk__raster_env_background(const tk__frame *f, int32_t x, int32_t y, uint8_t out[4]) {
  /* the ray through the pixel centre in eye space (row 0 at the top) */
  float d[3] = {0, 0, -1}, w[3], e[4];
  if (!f->orthographic) {
    d[0] = ((x + 0.5f) / f->width * 2 - 1) * f->ray_x;
    d[1] = (1 - (y + 0.5f) / f->height * 2) * f->ray_y;
  }
  tk__raster_to_world(f, d, w);
  tk_raster_env_sample(f->o.environment, w, 0, e);
  for (int k = 0; k < 3; k++) out[k] = tk__raster_encode(0, e[k]);
  out[3] = 255;
}
