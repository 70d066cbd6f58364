/* Roughness from the spread of a mip level's normals, by Toksvig's factor
 * (bump.h, ROUGHNESS). */
#include "bump_internal.h"

#include <math.h>
#include <string.h>

double tk_toksvig_variance(double length) {
  if (!(length > 0)) return INFINITY; /* no mean direction at all (NaN too) */
  return length >= 1 ? 0 : (1 - length) / length;
}

/* The roughness (as opts says) of a mean normal of this length. */
static float roughness_of(double length, const tk_toksvig_opts *o) {
  const double a0 = o->base_roughness, var = tk_toksvig_variance(length);
  double alpha = sqrt(a0 * a0 + 2 * var);
  if (!(alpha < 1)) alpha = 1; /* infinite variance too */
  switch (o->output) {
  case TK_ROUGHNESS_PERCEPTUAL: return (float)sqrt(alpha);
  case TK_ROUGHNESS_GLOSS: return (float)(1 - sqrt(alpha));
  default: return (float)alpha;
  }
}

tk_status tk_bump_toksvig(const tk_ctx *ctx, const tk_image *normals, const tk_toksvig_opts *opts_in,
                          tk_image *out) {
  if (!out) return TK_ERR_INVALID_ARG;
  memset(out, 0, sizeof *out);
  tk_toksvig_opts o;
  tk__opts_take(&o, sizeof o, opts_in, sizeof o);
  if ((unsigned)o.output > TK_ROUGHNESS_GLOSS)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "toksvig: opts.output %d is not a roughness output", (int)o.output);
  if (!(o.base_roughness >= 0 && o.base_roughness <= 1))
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "toksvig: opts.base_roughness %g is not within [0, 1]",
                    (double)o.base_roughness);
  if ((unsigned)o.input > 2)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "toksvig: opts.input %d is not 0 (auto), 1 (signed) or 2 (encoded)",
                    o.input);
  if (!normals || tk_image_validate(normals) || normals->channels < 3)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "toksvig: a normal map of 3 or 4 channels expected (not XY)");
  const int is_signed = o.input ? o.input == 1 : tk__normals_signed(normals);
  tk_status s = tk__image_alloc(ctx, normals->width, normals->height, 1, TK_FORMAT_F32, 0, out);
  if (s) return s;
  out->colorspace = TK_COLOR_DATA;
  out->alpha = TK_ALPHA_NONE;
  const size_t bpp = (size_t)normals->channels * tk_format_size(normals->format);
#pragma omp parallel for schedule(static) num_threads(tk__bump_threads(ctx, normals))
  for (int32_t y = 0; y < normals->height; y++) {
    const uint8_t *row = tk_image_row(normals, y);
    float *r = tk_image_row(out, y);
    for (int32_t x = 0; x < normals->width; x++) {
      double len2 = 0;
      for (int c = 0; c < 3; c++) {
        const double e = tk__value_at(normals, row + (size_t)x * bpp, c), v = is_signed ? e : 2 * e - 1;
        len2 += v * v;
      }
      r[x] = roughness_of(sqrt(len2), &o);
    }
  }
  return TK_OK;
}
