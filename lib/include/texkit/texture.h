/* texkit/texture.h - the texture sampler.
 *
 * COORDINATES
 *   u to the right, v up, (0,0) at the lower-left corner of the image as
 *   displayed, (1,1) at the upper right (OpenGL and OBJ). Texel (i, j), with
 *   j counted from the bottom, has its centre at ((i + 0.5)/w, (j + 0.5)/h).
 *   Image row 0 is the top row, so j = h - 1 - row.
 *
 * FILTERS AND LEVELS (as the OpenGL 4.6 specification, section 8.14)
 *   lambda = log2(rho), rho the larger of the two texel-per-pixel scale
 *   factors |d(u w, v h)/dx| and |d(u w, v h)/dy| (tk_texture_lod). When
 *   lambda <= c the magnification filter applies (c = 0.5 for a LINEAR
 *   magnification with a NEAREST_MIPMAP_* minification, else 0). Otherwise
 *   *_MIPMAP_NEAREST uses level ceil(lambda + 0.5) - 1 and *_MIPMAP_LINEAR
 *   blends levels floor(lambda) and floor(lambda) + 1 by frac(lambda), all
 *   clamped to the last level. NEAREST picks texel floor(u w); LINEAR blends
 *   the four texels around (u w - 0.5, v h - 0.5).
 *
 * VALUES
 *   A texture holds float32 levels in linear light (colour) or as stored
 *   (data), with alpha premultiplied; samples come back the same way, as
 *   four values (grey is replicated, a missing alpha is 1).
 */
#ifndef TEXKIT_TEXTURE_H
#define TEXKIT_TEXTURE_H

#include "image.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum tk_wrap {
  TK_WRAP_CLAMP = 0,  /* clamp to edge */
  TK_WRAP_REPEAT = 1, /* periodic */
  TK_WRAP_MIRROR = 2  /* mirrored repeat: ... 1 0 | 0 1 ... n-1 | n-1 ... */
} tk_wrap;

/* The texel index i (any integer) maps to, in [0, n). */
static inline int32_t tk_wrap_index(tk_wrap wrap, int64_t i, int32_t n) {
  if (i >= 0 && i < n) return (int32_t)i;
  if (wrap == TK_WRAP_REPEAT) {
    int64_t m = i % n;
    return (int32_t)(m < 0 ? m + n : m);
  }
  if (wrap == TK_WRAP_MIRROR) {
    int64_t p = 2 * (int64_t)n, m = i % p;
    if (m < 0) m += p;
    return (int32_t)(m < n ? m : p - 1 - m);
  }
  return i < 0 ? 0 : n - 1;
}

TK_API const char *tk_wrap_name(tk_wrap w); /* "clamp", "repeat", "mirror" */
TK_API tk_status tk_wrap_parse(const char *name, tk_wrap *out);

typedef enum tk_sample_filter {
  TK_SAMPLE_NEAREST = 0,
  TK_SAMPLE_LINEAR = 1,
  TK_SAMPLE_NEAREST_MIPMAP_NEAREST = 2,
  TK_SAMPLE_LINEAR_MIPMAP_NEAREST = 3,
  TK_SAMPLE_NEAREST_MIPMAP_LINEAR = 4,
  TK_SAMPLE_LINEAR_MIPMAP_LINEAR = 5 /* trilinear */
} tk_sample_filter;

typedef struct tk_texture {
  int32_t num_levels;
  tk_image levels[32]; /* float32, owned by the texture */
  tk_wrap wrap_s, wrap_t;
} tk_texture;

/* Makes a texture from the levels of a mip chain (borrowed; converted to
 * float32, linear light for colour, premultiplied alpha). Free with
 * tk_texture_free. */
struct tk_mip_chain;
TK_API tk_status tk_texture_from_chain(const tk_ctx *ctx, const struct tk_mip_chain *chain,
                                       tk_wrap wrap_s, tk_wrap wrap_t, tk_texture *out);
TK_API void tk_texture_free(const tk_ctx *ctx, tk_texture *tex);

/* lambda for the derivatives of (u, v) along the screen's x and y. */
TK_API float tk_texture_lod(const tk_texture *tex, float dudx, float dvdx, float dudy, float dvdy);

/* Texel (i, j) of a level, j counted from the bottom, after wrapping. */
TK_API void tk_texture_fetch(const tk_texture *tex, int32_t level, int64_t i, int64_t j, float out[4]);

/* A filtered sample at (u, v) for a given lambda. */
TK_API void tk_texture_sample(const tk_texture *tex, tk_sample_filter min_filter,
                              tk_sample_filter mag_filter, float u, float v, float lambda,
                              float out[4]);

#ifdef __cplusplus
}
#endif
#endif
