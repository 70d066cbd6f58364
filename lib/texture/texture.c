/* The texture sampler: wrap, nearest, bilinear, mip level selection and
 * blending, as the OpenGL 4.6 specification (section 8.14) defines them. */
#include "texkit/texture.h"

#include "internal.h"
#include "texkit/mip.h"

#include <math.h>
#include <string.h>

static const char *wrap_names[] = {"clamp", "repeat", "mirror"};

const char *tk_wrap_name(tk_wrap w) { return (unsigned)w < 3 ? wrap_names[w] : "?"; }

tk_status tk_wrap_parse(const char *name, tk_wrap *out) {
  for (int i = 0; i < 3; i++)
    if (name && !strcmp(name, wrap_names[i])) return *out = (tk_wrap)i, TK_OK;
  if (name && (!strcmp(name, "periodic") || !strcmp(name, "wrap"))) return *out = TK_WRAP_REPEAT, TK_OK;
  return TK_ERR_UNSUPPORTED;
}

void tk_texture_free(const tk_ctx *ctx, tk_texture *tex) {
  if (!tex) return;
  for (int32_t i = 0; i < tex->num_levels; i++) tk_image_free(ctx, &tex->levels[i]);
  memset(tex, 0, sizeof *tex);
}

tk_status tk_texture_from_chain(const tk_ctx *ctx, const tk_mip_chain *chain, tk_wrap wrap_s,
                                tk_wrap wrap_t, tk_texture *out) {
  if (!out) return TK_ERR_INVALID_ARG;
  memset(out, 0, sizeof *out);
  if (!chain || chain->num_levels < 1 || chain->num_levels > 32)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "texture: empty mip chain");
  out->wrap_s = wrap_s;
  out->wrap_t = wrap_t;
  for (int32_t k = 0; k < chain->num_levels; k++) {
    const tk_image *l = &chain->levels[k];
    tk_colorspace cs = l->colorspace == TK_COLOR_SRGB ? TK_COLOR_LINEAR : l->colorspace;
    tk_alpha a = l->alpha == TK_ALPHA_NONE ? TK_ALPHA_NONE : TK_ALPHA_PREMULTIPLIED;
    tk_status s = tk_image_convert_new(ctx, l, TK_FORMAT_F32, l->channels, cs, a, &out->levels[k]);
    if (s) {
      tk_texture_free(ctx, out);
      return s;
    }
    out->num_levels = k + 1;
  }
  return TK_OK;
}

float tk_texture_lod(const tk_texture *tex, float dudx, float dvdx, float dudy, float dvdy) {
  float w = (float)tex->levels[0].width, h = (float)tex->levels[0].height;
  double x = hypot((double)dudx * w, (double)dvdx * h);
  double y = hypot((double)dudy * w, (double)dvdy * h);
  double rho = x > y ? x : y;
  return rho > 0 ? (float)log2(rho) : -INFINITY;
}

void tk_texture_fetch(const tk_texture *tex, int32_t level, int64_t i, int64_t j, float out[4]) {
  const tk_image *l = &tex->levels[level];
  int32_t x = tk_wrap_index(tex->wrap_s, i, l->width);
  int32_t y = tk_wrap_index(tex->wrap_t, j, l->height);
  const float *p = (const float *)tk_image_row(l, l->height - 1 - y) + (size_t)x * l->channels;
  int has_a = l->alpha != TK_ALPHA_NONE, ncol = l->channels - has_a;
  if (ncol == 1) out[0] = out[1] = out[2] = p[0];
  else for (int c = 0; c < 3; c++) out[c] = c < ncol ? p[c] : 0.0f;
  out[3] = has_a ? p[ncol] : 1.0f;
}

static void sample_level(const tk_texture *tex, int32_t level, int linear, float u, float v, float out[4]) {
  const tk_image *l = &tex->levels[level];
  double su = (double)u * l->width, sv = (double)v * l->height;
  if (!linear) {
    tk_texture_fetch(tex, level, (int64_t)floor(su), (int64_t)floor(sv), out);
    return;
  }
  double x = su - 0.5, y = sv - 0.5;
  int64_t i0 = (int64_t)floor(x), j0 = (int64_t)floor(y);
  float a = (float)(x - (double)i0), b = (float)(y - (double)j0);
  float t00[4], t10[4], t01[4], t11[4];
  tk_texture_fetch(tex, level, i0, j0, t00);
  tk_texture_fetch(tex, level, i0 + 1, j0, t10);
  tk_texture_fetch(tex, level, i0, j0 + 1, t01);
  tk_texture_fetch(tex, level, i0 + 1, j0 + 1, t11);
  for (int c = 0; c < 4; c++)
    out[c] = (1 - a) * (1 - b) * t00[c] + a * (1 - b) * t10[c] + (1 - a) * b * t01[c] + a * b * t11[c];
}

void tk_texture_sample(const tk_texture *tex, tk_sample_filter min_filter, tk_sample_filter mag_filter,
                       float u, float v, float lambda, float out[4]) {
  int mag_linear = mag_filter == TK_SAMPLE_LINEAR;
  float c = mag_linear && (min_filter == TK_SAMPLE_NEAREST_MIPMAP_NEAREST ||
                           min_filter == TK_SAMPLE_NEAREST_MIPMAP_LINEAR) ? 0.5f : 0.0f;
  if (!(lambda > c) || tex->num_levels < 1) { /* magnification (and NaN lambda) */
    sample_level(tex, 0, mag_linear, u, v, out);
    return;
  }
  int32_t q = tex->num_levels - 1;
  switch (min_filter) {
  case TK_SAMPLE_NEAREST:
  case TK_SAMPLE_LINEAR:
    sample_level(tex, 0, min_filter == TK_SAMPLE_LINEAR, u, v, out);
    return;
  case TK_SAMPLE_NEAREST_MIPMAP_NEAREST:
  case TK_SAMPLE_LINEAR_MIPMAP_NEAREST: {
    int32_t d = lambda <= 0.5f ? 0 : (int32_t)ceilf(lambda + 0.5f) - 1;
    if (d > q) d = q;
    sample_level(tex, d, min_filter == TK_SAMPLE_LINEAR_MIPMAP_NEAREST, u, v, out);
    return;
  }
  default: {
    int linear = min_filter == TK_SAMPLE_LINEAR_MIPMAP_LINEAR;
    if (lambda >= (float)q) {
      sample_level(tex, q, linear, u, v, out);
      return;
    }
    int32_t d1 = (int32_t)floorf(lambda), d2 = d1 + 1 > q ? q : d1 + 1;
    float f = lambda - (float)d1, t1[4], t2[4];
    sample_level(tex, d1, linear, u, v, t1);
    sample_level(tex, d2, linear, u, v, t2);
    for (int k = 0; k < 4; k++) out[k] = (1 - f) * t1[k] + f * t2[k];
  }
  }
}
