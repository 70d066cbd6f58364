/* texpreview's part 2 files (preview_maps.h). */
#define _POSIX_C_SOURCE 200809L
#include "preview_maps.h"

#include <stdlib.h>
#include <string.h>

int pv_env_read(cli *c, const char *in, const char *path, int layout, const char *const *faces, tk_raster_env **out) {
  tk_env env;
  memset(&env, 0, sizeof env);
  int rc = 0, n = faces ? 6 : 1;
  for (int f = 0; f < n && !rc; f++) {
    const char *p = faces ? faces[f] : path;
    tk_image img;
    if (tk_image_read(&c->ctx, p, &img)) {
      cli_error(c, in, "cannot read the environment %s", p);
      rc = 1;
      break;
    }
    /* environments are linear light: 8-bit pictures decoded from sRGB */
    const int is_float = img.format == TK_FORMAT_F32 || img.format == TK_FORMAT_F16;
    if (is_float) img.colorspace = TK_COLOR_DATA; /* HDR values as they are */
    else if (img.colorspace == TK_COLOR_UNKNOWN) img.colorspace = TK_COLOR_SRGB;
    const tk_colorspace cs = img.colorspace == TK_COLOR_DATA ? TK_COLOR_DATA : TK_COLOR_LINEAR;
    rc = tk_image_convert_new(&c->ctx, &img, TK_FORMAT_F32, 3, cs, TK_ALPHA_NONE, &env.faces[f]) != TK_OK;
    tk_image_free(&c->ctx, &img);
    if (rc) cli_error(c, in, "cannot convert the environment %s", p);
  }
  if (!rc) {
    int l = faces ? TK_ENV_FACES : layout >= 0 ? layout : cli_env_layout_by_shape(&env.faces[0]);
    if (l < 0 && env.faces[0].width == env.faces[0].height) l = TK_ENV_SPHERE; /* a square picture: a sphere map */
    if (l < 0) {
      cli_error(c, in, "the environment %s (%dx%d) is no layout known by its shape: say --env-layout", path,
                (int)env.faces[0].width, (int)env.faces[0].height);
      rc = 1;
    }
    env.layout = (tk_env_layout)(l < 0 ? 0 : l);
  }
  if (!rc && tk_raster_env_new(&c->ctx, &env, NULL, NULL, out)) rc = 1, cli_error(c, in, "environment %s not usable", path ? path : faces[0]);
  for (int f = 0; f < 6; f++) tk_image_free(&c->ctx, &env.faces[f]);
  return rc;
}

int pv_bump_texture(cli *c, const char *path, tk_texture *out) {
  tk_image h, sl;
  if (tk_image_read(&c->ctx, path, &h)) return 1;
  tk_bump_opts bo;
  tk_bump_opts_init(&bo);
  bo.wrap_s = bo.wrap_t = TK_WRAP_REPEAT;
  bo.world_width = 1; /* slopes per unit of u-v (raster.h: bump) */
  int rc = tk_bump_slopes(&c->ctx, &h, &bo, &sl) != TK_OK;
  tk_image_free(&c->ctx, &h);
  if (rc) return 1;
  tk_texture_opts to;
  tk_texture_opts_init(&to);
  to.values = TK_VALUES_STORED;
  rc = tk_texture_from_image(&c->ctx, &sl, &to, out) != TK_OK;
  tk_image_free(&c->ctx, &sl);
  return rc;
}

enum { KS, NS, D, KE, NORM, BUMP, DISP, PER };

/* one map into t (colour: linear light; else as stored); 0 when read */
static int read_map(cli *c, const char *path, int colour, tk_texture *t) {
  tk_texture_opts to;
  tk_texture_opts_init(&to);
  to.values = colour ? TK_VALUES_LINEAR : TK_VALUES_STORED;
  return tk_texture_read(&c->ctx, path, &to, t) != TK_OK;
}

int pv_maps_load(cli *c, const char *in, const tk_mesh *m, int strict, const tk_raster_env *env, int flip_y,
                 pv_maps *p) {
  memset(p, 0, sizeof *p);
  const int32_t n = m->num_materials;
  p->count = n;
  p->maps = calloc((size_t)(n ? n : 1), sizeof *p->maps);
  p->tex = calloc((size_t)(n ? n : 1) * PER, sizeof *p->tex);
  p->envs = calloc((size_t)(n ? n : 1), sizeof *p->envs);
  if (!p->maps || !p->tex || !p->envs) return cli_error(c, in, "out of memory"), 1;
  for (int32_t i = 0; i < n; i++) {
    const tk_material *mt = &m->materials[i];
    tk_raster_maps *mp = &p->maps[i];
    tk_texture *t = p->tex + (size_t)i * PER;
    const char *paths[PER] = {mt->map_specular, mt->map_shininess, mt->map_opacity, mt->map_emission, mt->map_normal,
                              mt->map_bump, mt->map_displacement};
    const tk_texture **dst[PER] = {&mp->specular, &mp->shininess, &mp->alpha, &mp->emission, &mp->normal, &mp->bump,
                                   &mp->displacement};
    for (int k = 0; k < PER; k++) {
      if (!paths[k]) continue;
      const int failed = k == BUMP ? pv_bump_texture(c, paths[k], &t[k]) : read_map(c, paths[k], k == KS || k == KE, &t[k]);
      if (failed) {
        if (strict) return cli_error(c, in, "cannot read the map %s", paths[k]), 1;
        if (!c->quiet) tk_log(&c->ctx, TK_LOG_WARNING, "%s: map %s not read: left out", in, paths[k]);
        continue;
      }
      *dst[k] = &t[k];
      p->any = 1;
    }
    mp->bump_scale = mt->bump_scale;
    mp->normal_flip_y = flip_y;
    const char *cube[6] = {mt->map_refl_cube_right, mt->map_refl_cube_left, mt->map_refl_cube_top,
                           mt->map_refl_cube_bottom, mt->map_refl_cube_back, mt->map_refl_cube_front};
    int faces = 0;
    for (int f = 0; f < 6; f++) faces += cube[f] != NULL;
    if (faces && faces < 6) {
      if (!c->quiet) tk_log(&c->ctx, TK_LOG_WARNING, "%s: material %s has %d of the six refl cube faces: left out", in, mt->name, faces);
    } else if (faces == 6 || mt->map_reflection) {
      if (pv_env_read(c, in, mt->map_reflection, TK_ENV_SPHERE, faces == 6 ? cube : NULL, &p->envs[i])) {
        if (strict) return 1;
        continue;
      }
      mp->reflection = p->envs[i];
      p->any = 1;
    }
    if (!mp->reflection && mt->illum == 3 && env) mp->reflection = env, p->any = 1;
  }
  return 0;
}

void pv_maps_free(cli *c, pv_maps *p) {
  for (int32_t i = 0; p->tex && i < p->count * PER; i++) tk_texture_free(&c->ctx, &p->tex[i]);
  for (int32_t i = 0; p->envs && i < p->count; i++) tk_raster_env_free(&c->ctx, p->envs[i]);
  free(p->maps), free(p->tex), free(p->envs);
  memset(p, 0, sizeof *p);
}
