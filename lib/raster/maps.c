/* The maps of raster.h's OTHER MAPS at a fragment: specular, shininess,
 * emission and alpha scale the material; a tangent-space normal map or a
 * bump map's slopes (Blinn's perturbed normal) turn the normal. */
#include "raster_internal.h"

#include <math.h>

static float dot3(const float a[3], const float b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

static int unit3(float v[3]) {
  const float l = sqrtf(dot3(v, v));
  if (!(l > 0)) return 0;
  for (int k = 0; k < 3; k++) v[k] /= l;
  return 1;
}

static void sample(const tk_texture *t, const tk__draw *d, const float a[A_COUNT], const float g[4], float out[4]) {
  tk_texture_sample_grad(t, d->sampler, a[A_UV], a[A_UV + 1], g[0], g[1], g[2], g[3], out);
}

/* The unit tangent T (made perpendicular to n) and bitangent B = w (n x T)
 * of the fragment. */
static void frame(const float a[A_COUNT], const float n[3], float t[3], float b[3]) {
  for (int k = 0; k < 3; k++) t[k] = a[A_TAN + k];
  const float d = dot3(t, n);
  for (int k = 0; k < 3; k++) t[k] -= d * n[k];
  if (!unit3(t)) { /* no frame: any perpendicular */
    t[0] = fabsf(n[0]) < 0.9f ? 1.0f : 0.0f, t[1] = fabsf(n[0]) < 0.9f ? 0.0f : 1.0f, t[2] = 0;
    const float e = dot3(t, n);
    for (int k = 0; k < 3; k++) t[k] -= e * n[k];
    unit3(t);
  }
  const float w = a[A_TAN + 3] < 0 ? -1.0f : 1.0f;
  b[0] = w * (n[1] * t[2] - n[2] * t[1]);
  b[1] = w * (n[2] * t[0] - n[0] * t[2]);
  b[2] = w * (n[0] * t[1] - n[1] * t[0]);
}

int tk__raster_apply_maps(const tk__frame *f, const tk__draw *d, const float a[A_COUNT], const float g[4],
                          tk_raster_material *m, float n[3]) {
  const tk_raster_maps *mp = d->maps;
  float s[4];
  if (mp->alpha) {
    sample(mp->alpha, d, a, g, s);
    m->alpha *= mp->alpha->levels[0].channels == 4 || mp->alpha->levels[0].channels == 2 ? s[3] : s[0];
    const float cut = f->o.alpha_test > 0 ? f->o.alpha_test : 0.5f;
    if (m->alpha < cut) return 0;
  }
  if (mp->specular) {
    sample(mp->specular, d, a, g, s);
    for (int k = 0; k < 3; k++) m->specular[k] *= s[k];
  }
  if (mp->shininess) {
    sample(mp->shininess, d, a, g, s);
    m->shininess *= s[0];
  }
  if (mp->emission) {
    sample(mp->emission, d, a, g, s);
    for (int k = 0; k < 3; k++) m->emission[k] *= s[k];
  }
  if (mp->normal || mp->bump) {
    float t[3], b[3], p[3];
    frame(a, n, t, b);
    if (mp->normal) { /* tangent space, stored n 0.5 + 0.5 */
      sample(mp->normal, d, a, g, s);
      const float x = 2 * s[0] - 1, y = (2 * s[1] - 1) * (mp->normal_flip_y ? -1 : 1), z = 2 * s[2] - 1;
      for (int k = 0; k < 3; k++) p[k] = x * t[k] + y * b[k] + z * n[k];
    } else { /* Blinn: the height's gradient along the surface, (dh/du) / |dp/du| along T */
      sample(mp->bump, d, a, g, s);
      const float k_ = mp->bump_scale != 0 ? mp->bump_scale : 1;
      const float su = k_ * s[0] * a[A_SCALE], sv = k_ * s[1] * a[A_SCALE + 1];
      for (int k = 0; k < 3; k++) p[k] = n[k] - su * t[k] - sv * b[k];
    }
    if (unit3(p))
      for (int k = 0; k < 3; k++) n[k] = p[k];
  }
  return 1;
}
