/* The sampler: textures in their own storage, wrap, nearest and bilinear,
 * mip level selection and blending as the OpenGL 4.6 specification (section
 * 8.14) defines them, and seamless cube maps (8.13). */
#include "texkit/texture.h"

#include "internal.h"
#include "texkit/mip.h"

#include <math.h>
#include <string.h>

/* ---- names ------------------------------------------------------------ */

static const char *const wrap_names[TK_WRAP_COUNT] = {"clamp", "repeat", "mirror"};

const char *tk_wrap_name(tk_wrap w) { return (unsigned)w < TK_WRAP_COUNT ? wrap_names[w] : "?"; }

tk_status tk_wrap_parse(const char *name, tk_wrap *out) {
  for (int i = 0; i < TK_WRAP_COUNT; i++)
    if (name && !strcmp(name, wrap_names[i])) return *out = (tk_wrap)i, TK_OK;
  if (name && (!strcmp(name, "periodic") || !strcmp(name, "wrap"))) return *out = TK_WRAP_REPEAT, TK_OK;
  return TK_ERR_UNSUPPORTED;
}

static const char *const filter_names[TK_SAMPLE_FILTER_COUNT] = {
    "nearest", "linear", "nearest_mipmap_nearest", "linear_mipmap_nearest", "nearest_mipmap_linear",
    "linear_mipmap_linear"};

const char *tk_sample_filter_name(tk_sample_filter f) {
  return (unsigned)f < TK_SAMPLE_FILTER_COUNT ? filter_names[f] : "?";
}

tk_status tk_sample_filter_parse(const char *name, tk_sample_filter *out) {
  if (!name) return TK_ERR_UNSUPPORTED;
  for (int i = 0; i < TK_SAMPLE_FILTER_COUNT; i++)
    if (!strcmp(name, filter_names[i])) return *out = (tk_sample_filter)i, TK_OK;
  if (!strcmp(name, "bilinear")) return *out = TK_SAMPLE_LINEAR, TK_OK;
  if (!strcmp(name, "trilinear")) return *out = TK_SAMPLE_LINEAR_MIPMAP_LINEAR, TK_OK;
  return TK_ERR_UNSUPPORTED;
}

tk_sampler tk_sampler_gl(void) {
  tk_sampler s = {TK_SAMPLE_NEAREST_MIPMAP_LINEAR, TK_SAMPLE_LINEAR, TK_WRAP_REPEAT, TK_WRAP_REPEAT, 0.0f};
  return s;
}

/* ---- making and freeing ---------------------------------------------- */

void tk_texture_free(const tk_ctx *ctx, tk_texture *tex) {
  if (!tex) return;
  if (tex->levels && !tex->borrowed)
    for (int32_t i = 0; i < tex->num_faces * tex->num_levels; i++) tk_image_free(ctx, &tex->levels[i]);
  tk_free(ctx, tex->levels);
  memset(tex, 0, sizeof *tex);
}

/* How stored values become samples, from the first level (every level and
 * face has its storage). */
static void decoding_init(tk_texture *t, const tk_image *l, tk_texture_values values) {
  const int integer = l->format == TK_FORMAT_U8 || l->format == TK_FORMAT_U16;
  t->values = values;
  t->decode_colour = values == TK_VALUES_LINEAR &&
                     (l->colorspace == TK_COLOR_SRGB || (l->colorspace == TK_COLOR_UNKNOWN && integer));
  t->premultiply = values == TK_VALUES_LINEAR && l->alpha == TK_ALPHA_STRAIGHT;
  for (int c = 0; c < 256; c++) {
    t->u8_alpha[c] = (float)c / 255.0f;
    t->u8_colour[c] = t->decode_colour ? tk_srgb_to_linear(t->u8_alpha[c]) : t->u8_alpha[c];
  }
}

/* Fills tex->levels[i] from src (copied, or pointed at when borrowing). */
static tk_status take_level(const tk_ctx *ctx, const tk_image *src, int borrow, tk_image *dst) {
  if (borrow) {
    *dst = *src;
    return TK_OK;
  }
  tk_status s = tk__image_alloc(ctx, src->width, src->height, src->channels, src->format, 0, dst);
  if (s) return s;
  dst->colorspace = src->colorspace;
  dst->alpha = src->alpha;
  const size_t row = tk_image_row_bytes(src);
  for (int32_t y = 0; y < src->height; y++)
    memcpy(tk_image_row(dst, y), tk_image_row(src, y), row);
  return TK_OK;
}

static int same_storage(const tk_image *a, const tk_image *b) {
  return a->format == b->format && a->channels == b->channels && a->alpha == b->alpha &&
         a->colorspace == b->colorspace;
}

/* The common maker: nf chains (1 or 6) of equal shape. */
static tk_status make(const tk_ctx *ctx, const tk_mip_chain *const *chains, int32_t nf, tk_texture_kind kind,
                      const tk_texture_opts *opts_in, tk_texture *out) {
  const char *what = kind == TK_TEXTURE_CUBE ? "cube texture" : "texture";
  if (!out) return TK_ERR_INVALID_ARG;
  memset(out, 0, sizeof *out);
  tk_texture_opts opts;
  tk__opts_take(&opts, sizeof opts, opts_in, sizeof opts);
  if ((unsigned)opts.values > TK_VALUES_STORED)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "%s: opts.values %d is not a kind of values", what, (int)opts.values);
  for (int32_t f = 0; f < nf; f++) {
    const tk_mip_chain *c = chains[f];
    if (!c || c->num_levels < 1 || c->num_levels > TK_MAX_LEVELS)
      return tk__fail(ctx, TK_ERR_INVALID_ARG, "%s: face %d: empty mip chain", what, (int)f);
    if (c->num_levels != chains[0]->num_levels)
      return tk__fail(ctx, TK_ERR_INVALID_ARG, "%s: face %d has %d levels, face 0 has %d", what, (int)f,
                      (int)c->num_levels, (int)chains[0]->num_levels);
    for (int32_t k = 0; k < c->num_levels; k++) {
      const tk_image *l = &c->levels[k], *l0 = &chains[0]->levels[k];
      if (tk_image_validate(l))
        return tk__fail(ctx, TK_ERR_INVALID_ARG, "%s: face %d level %d is not a valid image", what, (int)f, (int)k);
      if (!same_storage(l, &chains[0]->levels[0]) || l->width != l0->width || l->height != l0->height)
        return tk__fail(ctx, TK_ERR_INVALID_ARG, "%s: face %d level %d differs from face 0's in size or storage",
                        what, (int)f, (int)k);
      if (kind == TK_TEXTURE_CUBE && l->width != l->height)
        return tk__fail(ctx, TK_ERR_INVALID_ARG, "%s: face %d level %d is %dx%d, not square", what, (int)f, (int)k,
                        (int)l->width, (int)l->height);
    }
  }
  const int32_t nl = chains[0]->num_levels;
  out->levels = tk_calloc(ctx, (size_t)(nf * nl), sizeof *out->levels);
  if (!out->levels) return TK_ERR_NO_MEMORY;
  out->kind = kind;
  out->num_faces = nf;
  out->num_levels = nl;
  out->borrowed = opts.borrow != 0;
  decoding_init(out, &chains[0]->levels[0], opts.values);
  for (int32_t f = 0; f < nf; f++)
    for (int32_t k = 0; k < nl; k++) {
      tk_status s = take_level(ctx, &chains[f]->levels[k], out->borrowed, &out->levels[f * nl + k]);
      if (s) {
        tk_texture_free(ctx, out);
        return s;
      }
    }
  return TK_OK;
}

tk_status tk_texture_from_chain(const tk_ctx *ctx, const tk_mip_chain *chain, const tk_texture_opts *opts,
                                tk_texture *out) {
  const tk_mip_chain *const chains[1] = {chain};
  return make(ctx, chains, 1, TK_TEXTURE_2D, opts, out);
}

tk_status tk_texture_from_image(const tk_ctx *ctx, const tk_image *image, const tk_texture_opts *opts,
                                tk_texture *out) {
  if (!image) {
    if (out) memset(out, 0, sizeof *out);
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "texture: no image");
  }
  tk_mip_chain one;
  memset(&one, 0, sizeof one);
  one.num_levels = 1;
  one.levels[0] = *image;
  const tk_mip_chain *const chains[1] = {&one};
  return make(ctx, chains, 1, TK_TEXTURE_2D, opts, out);
}

tk_status tk_texture_cube_from_chains(const tk_ctx *ctx, const tk_mip_chain *const faces[6],
                                      const tk_texture_opts *opts, tk_texture *out) {
  if (!faces) {
    if (out) memset(out, 0, sizeof *out);
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "cube texture: no faces");
  }
  return make(ctx, faces, 6, TK_TEXTURE_CUBE, opts, out);
}

/* ---- texels ------------------------------------------------------------ */

/* Stored value c of a texel's channel as a float, before the curve. */
static inline float stored(const tk_texture *t, const tk_image *l, const uint8_t *p, int c, int colour) {
  switch (l->format) {
  case TK_FORMAT_U8: return colour ? t->u8_colour[p[c]] : t->u8_alpha[p[c]];
  case TK_FORMAT_U16: {
    uint16_t v;
    memcpy(&v, p + 2 * c, 2);
    const float f = (float)v / 65535.0f;
    return colour && t->decode_colour ? tk_srgb_to_linear(f) : f;
  }
  case TK_FORMAT_F16: {
    uint16_t v;
    memcpy(&v, p + 2 * c, 2);
    const float f = tk_half_to_float(v);
    return colour && t->decode_colour ? tk_srgb_to_linear(f) : f;
  }
  default: {
    float f;
    memcpy(&f, p + 4 * c, 4);
    return colour && t->decode_colour ? tk_srgb_to_linear(f) : f;
  }
  }
}

/* Texel (x, row) of an image, both inside, as a sample's four values. */
static void texel(const tk_texture *t, const tk_image *l, int32_t x, int32_t row, float out[4]) {
  const size_t bytes = tk_format_size(l->format);
  const uint8_t *p = (const uint8_t *)tk_image_row(l, row) + (size_t)x * (size_t)l->channels * bytes;
  const int nc = l->channels, has_a = l->alpha != TK_ALPHA_NONE;
  const int ncol = nc == 4 ? 3 : nc == 2 && has_a ? 1 : nc; /* colour channels */
  /* premultiplied sRGB-encoded values: the curve applies to colour / alpha */
  const int curve_after = t->decode_colour && l->alpha == TK_ALPHA_PREMULTIPLIED;
  const float a = ncol < nc ? stored(t, l, p, nc - 1, 0) : 1.0f;
  for (int c = 0; c < ncol; c++) {
    float v = stored(t, l, p, c, !curve_after);
    if (curve_after) v = a > 0 ? tk_srgb_to_linear(v / a) * a : 0.0f;
    else if (t->premultiply) v *= a;
    out[c] = v;
  }
  for (int c = ncol; c < 3; c++) out[c] = ncol == 1 ? out[0] : 0.0f; /* grey replicated; RG: B = 0 */
  out[3] = a;
}

static inline const tk_image *level_of(const tk_texture *t, int32_t face, int32_t level) {
  return &t->levels[face * t->num_levels + level];
}

/* Texel (i, j) of a cube face's level, i or j possibly one outside the face:
 * such a texel comes from the face the direction through its centre meets. */
static void cube_texel(const tk_texture *t, int32_t face, int32_t level, int64_t i, int64_t j, float out[4]) {
  const tk_image *l = level_of(t, face, level);
  const int32_t n = l->width;
  if (i < 0 || i >= n || j < 0 || j >= n) {
    float d[3], s, tt;
    tk_cube_face_dir(face, (float)(((double)i + 0.5) / n), (float)(((double)j + 0.5) / n), d);
    tk_cube_face_st(d, &face, &s, &tt);
    l = level_of(t, face, level);
    i = (int64_t)floorf(s * (float)n);
    j = (int64_t)floorf(tt * (float)n);
    i = i < 0 ? 0 : i >= n ? n - 1 : i;
    j = j < 0 ? 0 : j >= n ? n - 1 : j;
  }
  texel(t, l, (int32_t)i, (int32_t)j, out);
}

void tk_texture_fetch(const tk_texture *tex, const tk_sampler *sampler, int32_t face, int32_t level, int64_t i,
                      int64_t j, float out[4]) {
  if (tex->kind == TK_TEXTURE_CUBE) {
    cube_texel(tex, face, level, i, j, out);
    return;
  }
  const tk_image *l = level_of(tex, 0, level);
  const int32_t x = tk_wrap_index(sampler->wrap_s, i, l->width);
  const int32_t y = tk_wrap_index(sampler->wrap_t, j, l->height);
  texel(tex, l, x, l->height - 1 - y, out);
}

/* ---- filtering ---------------------------------------------------------- */

/* The common case's texel: 8-bit RGB or RGBA through the tables, the same
 * arithmetic as texel() (whose sRGB-premultiplied case is left to it). */
static inline int u8_fast(const tk_texture *t, const tk_image *l) {
  return t->kind == TK_TEXTURE_2D && l->format == TK_FORMAT_U8 && (l->channels == 3 || l->channels == 4) &&
         !(t->decode_colour && l->alpha == TK_ALPHA_PREMULTIPLIED);
}

/* floor(x) as an integer, without a call into libm (x well inside int64) */
static inline int64_t floor_i64(double x) {
  const int64_t i = (int64_t)x;
  return i - ((double)i > x);
}

static inline void texel_u8(const tk_texture *t, const tk_image *l, int32_t x, int32_t j, float out[4]) {
  const int nc = l->channels;
  const uint8_t *p = (const uint8_t *)tk_image_row(l, l->height - 1 - j) + (size_t)x * (size_t)nc;
  const float a = nc == 4 ? t->u8_alpha[p[3]] : 1.0f;
  for (int c = 0; c < 3; c++) out[c] = t->premultiply ? t->u8_colour[p[c]] * a : t->u8_colour[p[c]];
  out[3] = a;
}

/* One level sampled at (x, y) in texels of that level (x = u w, y = v h for
 * 2D; s n, t n for a cube face), nearest or bilinear. */
static void sample_level(const tk_texture *t, const tk_sampler *sm, int32_t face, int32_t level, int linear,
                         float cu, float cv, float out[4]) {
  const tk_image *l = level_of(t, face, level);
  const double x = (double)cu * l->width, y = (double)cv * l->height;
  const int cube = t->kind == TK_TEXTURE_CUBE;
  if (u8_fast(t, l)) { /* the wrapped indices once, the texels straight from the rows */
    const int32_t w = l->width, h = l->height;
    if (!linear) {
      texel_u8(t, l, tk_wrap_index(sm->wrap_s, floor_i64(x), w), tk_wrap_index(sm->wrap_t, floor_i64(y), h), out);
      return;
    }
    const double xs = x - 0.5, ys = y - 0.5;
    const int64_t i0 = floor_i64(xs), j0 = floor_i64(ys);
    const float a = (float)(xs - (double)i0), b = (float)(ys - (double)j0);
    const int32_t xa = tk_wrap_index(sm->wrap_s, i0, w), xb = tk_wrap_index(sm->wrap_s, i0 + 1, w);
    const int32_t ya = tk_wrap_index(sm->wrap_t, j0, h), yb = tk_wrap_index(sm->wrap_t, j0 + 1, h);
    float t00[4], t10[4], t01[4], t11[4];
    texel_u8(t, l, xa, ya, t00);
    texel_u8(t, l, xb, ya, t10);
    texel_u8(t, l, xa, yb, t01);
    texel_u8(t, l, xb, yb, t11);
    for (int c = 0; c < 4; c++)
      out[c] = (1 - a) * (1 - b) * t00[c] + a * (1 - b) * t10[c] + (1 - a) * b * t01[c] + a * b * t11[c];
    return;
  }
  if (!linear) {
    int64_t i = (int64_t)floor(x), j = (int64_t)floor(y);
    if (cube) { /* s = 1 is the face's last texel */
      i = i < 0 ? 0 : i >= l->width ? l->width - 1 : i;
      j = j < 0 ? 0 : j >= l->height ? l->height - 1 : j;
    }
    tk_texture_fetch(t, sm, face, level, i, j, out);
    return;
  }
  const double xs = x - 0.5, ys = y - 0.5;
  const int64_t i0 = (int64_t)floor(xs), j0 = (int64_t)floor(ys);
  const float a = (float)(xs - (double)i0), b = (float)(ys - (double)j0);
  float t00[4], t10[4], t01[4], t11[4];
  tk_texture_fetch(t, sm, face, level, i0, j0, t00);
  tk_texture_fetch(t, sm, face, level, i0 + 1, j0, t10);
  tk_texture_fetch(t, sm, face, level, i0, j0 + 1, t01);
  tk_texture_fetch(t, sm, face, level, i0 + 1, j0 + 1, t11);
  for (int c = 0; c < 4; c++)
    out[c] = (1 - a) * (1 - b) * t00[c] + a * (1 - b) * t10[c] + (1 - a) * b * t01[c] + a * b * t11[c];
}

/* The levels a lambda asks for (GL 4.6, 8.14.3): d1 and d2 blended by f. */
typedef struct level_pick {
  int32_t d1, d2;
  float f;
  int linear;
} level_pick;

static level_pick pick_levels(const tk_sampler *s, int32_t num_levels, float lambda) {
  level_pick p = {0, 0, 0.0f, s->mag_filter == TK_SAMPLE_LINEAR};
  const tk_sample_filter min = s->min_filter;
  const float c = p.linear && (min == TK_SAMPLE_NEAREST_MIPMAP_NEAREST || min == TK_SAMPLE_NEAREST_MIPMAP_LINEAR)
                      ? 0.5f : 0.0f;
  if (!(lambda > c)) return p; /* magnification (and a NaN lambda) */
  const int32_t q = num_levels - 1;
  switch (min) {
  case TK_SAMPLE_NEAREST_MIPMAP_NEAREST:
  case TK_SAMPLE_LINEAR_MIPMAP_NEAREST: {
    int32_t d = lambda <= 0.5f ? 0 : lambda >= (float)q + 0.5f ? q : (int32_t)ceilf(lambda + 0.5f) - 1;
    p.d1 = p.d2 = d > q ? q : d;
    p.linear = min == TK_SAMPLE_LINEAR_MIPMAP_NEAREST;
    return p;
  }
  case TK_SAMPLE_NEAREST_MIPMAP_LINEAR:
  case TK_SAMPLE_LINEAR_MIPMAP_LINEAR:
    p.linear = min == TK_SAMPLE_LINEAR_MIPMAP_LINEAR;
    if (lambda >= (float)q) {
      p.d1 = p.d2 = q;
    } else {
      p.d1 = (int32_t)floorf(lambda);
      p.d2 = p.d1 + 1;
      p.f = lambda - (float)p.d1;
    }
    return p;
  default: /* NEAREST, LINEAR: level 0 */
    p.linear = min == TK_SAMPLE_LINEAR;
    return p;
  }
}

static void sample_picked(const tk_texture *t, const tk_sampler *s, int32_t face, float cu, float cv, float lambda,
                          float out[4]) {
  if (t->num_levels < 1) {
    out[0] = out[1] = out[2] = 0.0f, out[3] = 1.0f;
    return;
  }
  const level_pick p = pick_levels(s, t->num_levels, lambda + s->lod_bias);
  sample_level(t, s, face, p.d1, p.linear, cu, cv, out);
  if (p.f > 0) {
    float o2[4];
    sample_level(t, s, face, p.d2, p.linear, cu, cv, o2);
    for (int k = 0; k < 4; k++) out[k] = (1 - p.f) * out[k] + p.f * o2[k];
  }
}

static float lod_of(double w, double h, double dudx, double dvdx, double dudy, double dvdy) {
  /* log2 of the larger length, from the squares: one log, no roots */
  const double x = dudx * w * dudx * w + dvdx * h * dvdx * h, y = dudy * w * dudy * w + dvdy * h * dvdy * h;
  const double rho2 = x > y ? x : y;
  return rho2 > 0 ? 0.5f * log2f((float)rho2) : -INFINITY;
}

float tk_texture_lod(const tk_texture *tex, float dudx, float dvdx, float dudy, float dvdy) {
  if (!tex || tex->num_levels < 1) return -INFINITY;
  return lod_of(tex->levels[0].width, tex->levels[0].height, dudx, dvdx, dudy, dvdy);
}

void tk_texture_sample(const tk_texture *tex, const tk_sampler *sampler, float u, float v, float lambda,
                       float out[4]) {
  sample_picked(tex, sampler, 0, u, v, lambda, out);
}

void tk_texture_sample_grad(const tk_texture *tex, const tk_sampler *sampler, float u, float v, float dudx,
                            float dvdx, float dudy, float dvdy, float out[4]) {
  sample_picked(tex, sampler, 0, u, v, tk_texture_lod(tex, dudx, dvdx, dudy, dvdy), out);
}

/* ---- cube maps ----------------------------------------------------------- */

/* The face of a direction: the major axis, x before y before z on ties. */
static int32_t major_face(const float d[3]) {
  const float ax = fabsf(d[0]), ay = fabsf(d[1]), az = fabsf(d[2]);
  if (ax >= ay && ax >= az) return d[0] >= 0 ? 0 : 1;
  if (ay >= az) return d[1] >= 0 ? 2 : 3;
  return d[2] >= 0 ? 4 : 5;
}

/* GL's table 8.19: sc, tc and ma of a vector for a face (linear in it, so
 * derivatives go through it as well). ma > 0 for directions on the face. */
static void face_sc_tc_ma(int32_t face, const float d[3], float *sc, float *tc, float *ma) {
  switch (face) {
  case 0: *sc = -d[2], *tc = -d[1], *ma = d[0]; break;
  case 1: *sc = d[2], *tc = -d[1], *ma = -d[0]; break;
  case 2: *sc = d[0], *tc = d[2], *ma = d[1]; break;
  case 3: *sc = d[0], *tc = -d[2], *ma = -d[1]; break;
  case 4: *sc = d[0], *tc = -d[1], *ma = d[2]; break;
  default: *sc = -d[0], *tc = -d[1], *ma = -d[2]; break;
  }
}

void tk_cube_face_st(const float dir[3], int32_t *face, float *s, float *t) {
  const int32_t f = major_face(dir);
  float sc, tc, ma;
  face_sc_tc_ma(f, dir, &sc, &tc, &ma);
  *face = f;
  if (!(ma > 0)) { /* the zero vector (or NaN) */
    *s = *t = 0.5f;
    return;
  }
  *s = 0.5f * (sc / ma + 1.0f);
  *t = 0.5f * (tc / ma + 1.0f);
}

void tk_cube_face_dir(int32_t face, float s, float t, float dir[3]) {
  const float sc = 2.0f * s - 1.0f, tc = 2.0f * t - 1.0f;
  switch (face) {
  case 0: dir[0] = 1, dir[1] = -tc, dir[2] = -sc; break;
  case 1: dir[0] = -1, dir[1] = -tc, dir[2] = sc; break;
  case 2: dir[0] = sc, dir[1] = 1, dir[2] = tc; break;
  case 3: dir[0] = sc, dir[1] = -1, dir[2] = -tc; break;
  case 4: dir[0] = sc, dir[1] = -tc, dir[2] = 1; break;
  default: dir[0] = -sc, dir[1] = -tc, dir[2] = -1; break;
  }
}

void tk_texture_sample_cube(const tk_texture *tex, const tk_sampler *sampler, const float dir[3], float lambda,
                            float out[4]) {
  int32_t face;
  float s, t;
  tk_cube_face_st(dir, &face, &s, &t);
  sample_picked(tex, sampler, face, s, t, lambda, out);
}

void tk_texture_sample_cube_grad(const tk_texture *tex, const tk_sampler *sampler, const float dir[3],
                                 const float ddx[3], const float ddy[3], float out[4]) {
  int32_t face;
  float s, t;
  tk_cube_face_st(dir, &face, &s, &t);
  float sc, tc, ma, xs, xt, xm, ys, yt, ym;
  face_sc_tc_ma(face, dir, &sc, &tc, &ma);
  face_sc_tc_ma(face, ddx, &xs, &xt, &xm);
  face_sc_tc_ma(face, ddy, &ys, &yt, &ym);
  float lambda = -INFINITY;
  if (ma > 0 && tex->num_levels > 0) {
    /* s = (sc / ma + 1) / 2: ds = (dsc ma - sc dma) / (2 ma^2) */
    const double k = 0.5 / ((double)ma * ma);
    lambda = lod_of(tex->levels[0].width, tex->levels[0].width, k * ((double)xs * ma - (double)sc * xm),
                    k * ((double)xt * ma - (double)tc * xm), k * ((double)ys * ma - (double)sc * ym),
                    k * ((double)yt * ma - (double)tc * ym));
  }
  sample_picked(tex, sampler, face, s, t, lambda, out);
}
