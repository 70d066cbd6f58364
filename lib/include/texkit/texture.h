/* texkit/texture.h - the sampler every stage uses: 2D and cube textures.
 *
 * COORDINATES
 *   2D: u to the right, v up, (0,0) at the lower-left corner of the image as
 *   displayed, (1,1) at the upper right (OpenGL and OBJ). Texel (i, j), with
 *   j counted from the bottom, has its centre at ((i + 0.5)/w, (j + 0.5)/h).
 *   Image row 0 is the top row, so j = h - 1 - row.
 *   Cube: a direction (x, y, z), any length, picks a face and (s, t) on it by
 *   OpenGL's table (tk_cube_face_st; faces in GL order +X -X +Y -Y +Z -Z).
 *   Face images are stored as displayed, as GL receives them: row 0 at t = 0,
 *   column 0 at s = 0, so texel (i, j) of a face is column i, row j.
 *
 * FILTERS AND LEVELS (as the OpenGL 4.6 specification, section 8.14)
 *   lambda = log2(rho) + lod_bias, rho the larger of the two texel-per-pixel
 *   scale factors |d(u w, v h)/dx| and |d(u w, v h)/dy| (tk_texture_lod; on
 *   a cube face, of (s n, t n) with the face chosen by the direction). When
 *   lambda <= c the magnification filter applies (c = 0.5 for a LINEAR
 *   magnification with a NEAREST_MIPMAP_* minification, else 0). Otherwise
 *   *_MIPMAP_NEAREST uses level ceil(lambda + 0.5) - 1 and *_MIPMAP_LINEAR
 *   blends levels floor(lambda) and floor(lambda) + 1 by frac(lambda), all
 *   clamped to the last level. NEAREST picks texel floor(u w); LINEAR blends
 *   the four texels around (u w - 0.5, v h - 0.5).
 *   Cube maps are seamless (GL_TEXTURE_CUBE_MAP_SEAMLESS): a texel that a
 *   filter needs beyond a face's edge is taken from the neighbouring face
 *   (the texel whose centre is nearest to the direction through the missing
 *   texel's centre on the face's plane); the wrap modes do not apply.
 *
 * STORAGE AND VALUES
 *   A texture keeps each level in its own storage (8-bit, 16-bit, half or
 *   float: an 8-bit chain is sampled as 8-bit, through a 256-entry table, not
 *   copied to float). With TK_VALUES_LINEAR (the default) a sample is in
 *   linear light (sRGB-encoded colour decoded by the exact curve; untagged
 *   8/16-bit is sRGB, untagged float linear; data maps as stored) with alpha
 *   premultiplied, which is what filtering needs. To show a sample on a
 *   screen: divide the colour by alpha when alpha > 0, then encode each
 *   colour channel with tk_linear_to_srgb. With TK_VALUES_STORED a sample is
 *   the stored values as fixed-function OpenGL sees them: integers
 *   normalised to [0, 1] (c / 255, c / 65535), no curve, no premultiplying.
 *   Every sample has four values: grey is replicated to RGB, two channels are
 *   grey and alpha when the image has alpha (else R and G, B = 0), a missing
 *   alpha is 1.
 *
 * THREADS AND OWNERSHIP
 *   A texture is read-only once made: any number of threads may sample it at
 *   once. It owns copies of its levels unless made with opts.borrow, in which
 *   case it points at the chain's pixels, which must outlive it
 *   (tk_texture_free then frees only what the texture allocated itself).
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
#define TK_WRAP_COUNT 3

/* The texel index i (any integer) maps to, in [0, n). */
static inline int32_t tk_wrap_index(tk_wrap wrap, int64_t i, int32_t n) {
  if (i >= 0 && i < n) return (int32_t)i;
  if (wrap == TK_WRAP_REPEAT) {
    if ((n & (n - 1)) == 0) return (int32_t)(i & (n - 1)); /* a power of two: no division */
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
#define TK_SAMPLE_FILTER_COUNT 6

/* "nearest", "linear", "nearest_mipmap_nearest", ... (GL's names in lower
 * case, without GL_); also "bilinear" (LINEAR) and "trilinear". */
TK_API const char *tk_sample_filter_name(tk_sample_filter f);
TK_API tk_status tk_sample_filter_parse(const char *name, tk_sample_filter *out);

/* How a texture is sampled: GL's sampler state. A zero-initialised sampler
 * is NEAREST / NEAREST, CLAMP, no bias (GL's defaults differ: tk_sampler_gl). */
typedef struct tk_sampler {
  tk_sample_filter min_filter; /* minification */
  tk_sample_filter mag_filter; /* magnification: NEAREST or LINEAR */
  tk_wrap wrap_s, wrap_t;      /* 2D only; cube maps are seamless */
  float lod_bias;              /* added to lambda */
} tk_sampler;

/* GL's initial state: NEAREST_MIPMAP_LINEAR, LINEAR, REPEAT, no bias. */
TK_API tk_sampler tk_sampler_gl(void);

typedef enum tk_texture_values {
  TK_VALUES_LINEAR = 0, /* linear light, premultiplied alpha (default) */
  TK_VALUES_STORED = 1  /* as stored, normalised; as fixed-function GL */
} tk_texture_values;

typedef struct tk_texture_opts {
  uint32_t size;            /* sizeof, set by tk_texture_opts_init; 0 ok */
  tk_texture_values values; /* what a sample returns (above) */
  int borrow;               /* 1: point at the chains' pixels, no copy */
} tk_texture_opts;

static inline void tk_texture_opts_init(tk_texture_opts *opts) { tk_opts_init(opts, sizeof *opts); }

typedef enum tk_texture_kind { TK_TEXTURE_2D = 0, TK_TEXTURE_CUBE = 1 } tk_texture_kind;

/* A texture. Read its fields; make and free it with the functions below. */
typedef struct tk_texture {
  tk_texture_kind kind;
  int32_t num_faces;        /* 1, or 6 for a cube */
  int32_t num_levels;       /* levels of each face */
  tk_image *levels;         /* face f, level k at levels[f * num_levels + k] */
  tk_texture_values values;
  int borrowed;             /* the levels' pixels are the caller's */
  /* the decoding of stored values, made once (internal) */
  float u8_colour[256], u8_alpha[256];
  int decode_colour;        /* colour channels go through the sRGB curve */
  int premultiply;          /* multiply colour by alpha after decoding */
} tk_texture;

struct tk_mip_chain;

/* A 2D texture from the levels of a mip chain (borrowed: copied unless
 * opts->borrow). opts may be NULL. Free *out with tk_texture_free. */
TK_API tk_status tk_texture_from_chain(const tk_ctx *ctx, const struct tk_mip_chain *chain,
                                       const tk_texture_opts *opts, tk_texture *out);
/* A 2D texture of one level (no mip-mapping): image borrowed as above. */
TK_API tk_status tk_texture_from_image(const tk_ctx *ctx, const tk_image *image,
                                       const tk_texture_opts *opts, tk_texture *out);
/* A cube texture from six chains in GL order (+X -X +Y -Y +Z -Z): square
 * faces, all of one size, format, channel count and level count. */
TK_API tk_status tk_texture_cube_from_chains(const tk_ctx *ctx, const struct tk_mip_chain *const faces[6],
                                             const tk_texture_opts *opts, tk_texture *out);
/* Frees what the texture allocated; accepts NULL and a zeroed texture. */
TK_API void tk_texture_free(const tk_ctx *ctx, tk_texture *tex);

/* lambda (without bias) for the derivatives of (u, v) along the screen's x
 * and y, from level 0's size; -INFINITY when both are 0. */
TK_API float tk_texture_lod(const tk_texture *tex, float dudx, float dvdx, float dudy, float dvdy);

/* Texel (i, j) of a level of a 2D texture, j counted from the bottom, after
 * the sampler's wraps; of face `face` (row j) for a cube, i and j inside. */
TK_API void tk_texture_fetch(const tk_texture *tex, const tk_sampler *sampler, int32_t face, int32_t level,
                             int64_t i, int64_t j, float out[4]);

/* A filtered sample of a 2D texture at (u, v) for a given lambda (the bias
 * is added to it). */
TK_API void tk_texture_sample(const tk_texture *tex, const tk_sampler *sampler, float u, float v,
                              float lambda, float out[4]);
/* The same, lambda computed from the derivatives of (u, v) along x and y. */
TK_API void tk_texture_sample_grad(const tk_texture *tex, const tk_sampler *sampler, float u, float v,
                                   float dudx, float dvdx, float dudy, float dvdy, float out[4]);

/* OpenGL's cube face selection (4.6, table 8.19): the face (0..5, +X -X +Y
 * -Y +Z -Z) of a direction and (s, t) in [0, 1] on it; ma = |major axis|.
 * A zero direction gives face 0 at its centre. */
TK_API void tk_cube_face_st(const float dir[3], int32_t *face, float *s, float *t);
/* The inverse: the direction (not normalised, major axis of length 1)
 * through (s, t) of a face; s and t may be outside [0, 1]. */
TK_API void tk_cube_face_dir(int32_t face, float s, float t, float dir[3]);

/* A filtered sample of a cube texture in a direction for a given lambda. */
TK_API void tk_texture_sample_cube(const tk_texture *tex, const tk_sampler *sampler, const float dir[3],
                                   float lambda, float out[4]);
/* The same, lambda from the direction's derivatives along x and y. */
TK_API void tk_texture_sample_cube_grad(const tk_texture *tex, const tk_sampler *sampler, const float dir[3],
                                        const float ddx[3], const float ddy[3], float out[4]);

#ifdef __cplusplus
}
#endif
#endif
