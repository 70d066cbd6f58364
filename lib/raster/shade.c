/* Lighting and fragment colour (raster.h: LIGHTING, TEXTURES AND COLOUR):
 * the Phong model over the lights, the texture environment, the encoding. */
#include "raster_internal.h"

#include <math.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

static float dot3(const float a[3], const float b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

static void normalize3(float v[3]) {
  const float l = sqrtf(dot3(v, v));
  if (l > 0)
    for (int k = 0; k < 3; k++) v[k] /= l;
}

static float clamp01(float c) { return c > 0 ? (c < 1 ? c : 1) : 0; }

void tk__raster_light(const tk__frame *f, const tk_raster_material *m, const float pos[3], const float normal[3],
                      float prim[4], float spec[3]) {
  float n[3] = {normal[0], normal[1], normal[2]};
  normalize3(n);
  float v[3] = {0, 0, 1}; /* toward the eye */
  if (!f->o.infinite_viewer) {
    v[0] = -pos[0], v[1] = -pos[1], v[2] = -pos[2];
    normalize3(v);
  }
  for (int k = 0; k < 3; k++) {
    prim[k] = m->emission[k] + m->ambient[k] * f->global_ambient[k];
    spec[k] = 0;
  }
  prim[3] = m->alpha;
  for (int i = 0; i < f->num_lights; i++) {
    const tk__elight *l = &f->lights[i];
    float dir[3], att = 1;
    if (l->pos[3] == 0) {
      for (int k = 0; k < 3; k++) dir[k] = l->pos[k];
    } else {
      for (int k = 0; k < 3; k++) dir[k] = l->pos[k] / l->pos[3] - pos[k];
      const float d = sqrtf(dot3(dir, dir));
      if (d > 0)
        for (int k = 0; k < 3; k++) dir[k] /= d;
      att = 1.0f / (l->att[0] + l->att[1] * d + l->att[2] * d * d);
      if (!f->o.gl && att > 1) att = 1; /* the classic model's clamp */
    }
    const float nl = dot3(n, dir);
    float s = 0;
    if (nl > 0 && m->shininess >= 0) {
      float c;
      if (f->o.specular == TK_SPECULAR_BLINN) {
        float h[3] = {dir[0] + v[0], dir[1] + v[1], dir[2] + v[2]};
        normalize3(h);
        c = dot3(n, h);
      } else {
        float r[3];
        for (int k = 0; k < 3; k++) r[k] = 2 * nl * n[k] - dir[k];
        c = dot3(r, v);
      }
      /* GL: 0^0 = 1 */
      s = c > 0 ? powf(c, m->shininess) : (m->shininess == 0 ? 1.0f : 0.0f);
    }
    const float d = nl > 0 ? nl : 0;
    for (int k = 0; k < 3; k++) {
      prim[k] += att * (m->ambient[k] * l->ambient[k] + m->diffuse[k] * l->diffuse[k] * d);
      spec[k] += att * m->specular[k] * l->specular[k] * s;
    }
  }
  if (f->o.gl) { /* one colour, clamped per vertex (SINGLE_COLOR) */
    for (int k = 0; k < 3; k++) prim[k] = clamp01(prim[k] + spec[k]), spec[k] = 0;
    prim[3] = clamp01(prim[3]);
  }
}

/* Per pixel: the maps, the lights, then the environment (raster.h:
 * ENVIRONMENTS): kd E(n) / pi into the primary colour, ks env(r) into the
 * specular one. 0: discarded. */
static int light_pixel(const tk__frame *f, const tk__draw *d, const float a[A_COUNT], const float grad[4],
                       float c[4], float spec[3]) {
  if (!d->maps && !f->o.environment) {
    tk__raster_light(f, &d->mat, a + A_EYE, a + A_NORMAL, c, spec);
    return 1;
  }
  tk_raster_material m = d->mat;
  float n[3] = {a[A_NORMAL], a[A_NORMAL + 1], a[A_NORMAL + 2]};
  normalize3(n);
  if (d->maps && !tk__raster_apply_maps(f, d, a, grad, &m, n)) return 0;
  tk__raster_light(f, &m, a + A_EYE, n, c, spec);
  if (f->o.gl) return 1;
  float nw[3];
  tk__raster_to_world(f, n, nw);
  if (f->o.environment && f->o.env_diffuse) {
    float e[3];
    tk_raster_env_irradiance(f->o.environment, nw, e);
    for (int k = 0; k < 3; k++) c[k] += m.diffuse[k] * e[k] / (float)M_PI;
  }
  const tk_raster_env *refl = d->maps ? d->maps->reflection : NULL;
  if (refl) {
    float u[3] = {a[A_EYE], a[A_EYE + 1], a[A_EYE + 2]}, r[3], rw[3], e[4];
    normalize3(u);
    const float nu = dot3(n, u);
    for (int k = 0; k < 3; k++) r[k] = u[k] - 2 * n[k] * nu;
    tk__raster_to_world(f, r, rw);
    tk_raster_env_sample(refl, rw, tk__raster_roughness_of(m.shininess), e);
    for (int k = 0; k < 3; k++) spec[k] += m.specular[k] * e[k];
  }
  return 1;
}

int tk__raster_shade(const tk__frame *f, const tk__draw *d, const float a[A_COUNT], const float grad[4],
                     uint8_t out[4]) {
  float c[4], spec[3];
  if (f->phong_pixels) { /* (tri.c interpolates only what each mode reads) */
    if (!light_pixel(f, d, a, grad, c, spec)) return 0;
  } else {
    for (int k = 0; k < 4; k++) c[k] = a[A_COLOR + k];
    for (int k = 0; k < 3; k++) spec[k] = a[A_SPEC + k];
  }
  if (f->o.gl)
    for (int k = 0; k < 4; k++) c[k] = clamp01(c[k]);
  if (d->tex) {
    float t[4];
    tk_texture_sample_grad(d->tex, d->sampler, a[A_UV], a[A_UV + 1], grad[0], grad[1], grad[2], grad[3], t);
    if (d->tex->values == TK_VALUES_LINEAR && t[3] > 0 && t[3] != 1)
      for (int k = 0; k < 3; k++) t[k] /= t[3]; /* premultiplied samples to straight */
    switch (d->env) {
    case TK_TEX_ENV_REPLACE:
      for (int k = 0; k < 4; k++) c[k] = t[k];
      break;
    case TK_TEX_ENV_DECAL:
      for (int k = 0; k < 3; k++) c[k] = c[k] * (1 - t[3]) + t[k] * t[3];
      break;
    default:
      for (int k = 0; k < 4; k++) c[k] *= t[k];
      break;
    }
  }
  const float t = tk__raster_dither_at(f, out);
  for (int k = 0; k < 3; k++) out[k] = tk__raster_encode_at(f->o.gl, c[k] + spec[k], t);
  out[3] = (uint8_t)(clamp01(c[3]) * 255.0f + 0.5f);
  return 1;
}
