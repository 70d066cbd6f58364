/* tk_image_convert: any format, channel layout, alpha mode and colour space
 * to any other, one row at a time through float32.
 *
 * Per pixel: decode storage -> unpremultiply (if needed) -> to linear light
 * (if a colour change or a luminance needs it) -> primaries matrix -> channel
 * layout -> back to the destination encoding -> premultiply -> encode. */
#include "texkit/image.h"

#include "internal.h"
#include "simd.h"

#include <math.h>
#include <string.h>
#ifdef _OPENMP
#include <omp.h>
#endif

typedef struct plan {
  int src_nc, dst_nc;       /* colour (non-alpha) channels */
  int src_has_a, dst_has_a;
  int unpremul, premul;
  int to_linear, from_linear; /* sRGB curve on the colour channels */
  int matrix;                 /* apply m */
  int data_grey;              /* RGB -> grey takes channel 0 (data maps) */
  double m[9];
  float luma[3];
} plan;

static void decode_row(tk_format format, const void *row, float *out, size_t n) {
  switch (format) {
  case TK_FORMAT_U8: {
    const uint8_t *p = row;
    for (size_t i = 0; i < n; i++) out[i] = (float)p[i] * (1.0f / 255.0f);
    break;
  }
  case TK_FORMAT_U16: {
    const uint16_t *p = row;
    for (size_t i = 0; i < n; i++) out[i] = (float)p[i] * (1.0f / 65535.0f);
    break;
  }
  case TK_FORMAT_F16: {
    const uint16_t *p = row;
    if (tk__simd_avx2()) tk__avx2_f16_to_f32(p, out, n);
    else
      for (size_t i = 0; i < n; i++) out[i] = tk_half_to_float(p[i]);
    break;
  }
  default:
    memcpy(out, row, n * sizeof(float));
    break;
  }
}

static inline float clamp01(float v) { return v > 0.0f ? (v < 1.0f ? v : 1.0f) : 0.0f; }

static void encode_row(tk_format format, const float *in, void *row, size_t n) {
  switch (format) {
  case TK_FORMAT_U8: {
    uint8_t *p = row;
    for (size_t i = 0; i < n; i++) p[i] = (uint8_t)(clamp01(in[i]) * 255.0f + 0.5f);
    break;
  }
  case TK_FORMAT_U16: {
    uint16_t *p = row;
    for (size_t i = 0; i < n; i++) p[i] = (uint16_t)(clamp01(in[i]) * 65535.0f + 0.5f);
    break;
  }
  case TK_FORMAT_F16: {
    uint16_t *p = row;
    if (tk__simd_avx2()) tk__avx2_f32_to_f16(in, p, n);
    else
      for (size_t i = 0; i < n; i++) p[i] = tk_float_to_half(in[i]);
    break;
  }
  default:
    memcpy(row, in, n * sizeof(float));
    break;
  }
}

/* Linear light to 8-bit sRGB without pow, exact: code k covers the linear
 * values from T(k - 1/2) to T(k + 1/2), T the sRGB decode, so the code is the
 * number of the 255 thresholds t[k] = T((k + 1/2) / 255) at or below x.
 * x is clamped to [2^-13, 1) (every x below 2^-13 is code 0, every x from
 * t[254] up is 255), and the top bits of its float representation (exponent
 * and 8 bits of mantissa: 256 buckets per octave) pick a bucket; a bucket
 * never holds more than one threshold (checked when the tables are made), so
 * the code is the bucket's code plus one comparison. No branch: the loop
 * over a row is vectorized. */
static inline float bits_float(uint32_t u) {
  float f;
  memcpy(&f, &u, sizeof f);
  return f;
}

static void srgb8_encoder_init(srgb8_encoder *e) {
  for (int k = 0; k < 255; k++) {
    double c = (k + 0.5) / 255.0;
    e->t[k] = (float)(c <= 0.04045 ? c / 12.92 : pow((c + 0.055) / 1.055, 2.4));
  }
  e->t[255] = INFINITY;
  memset(e->pad, 0, sizeof e->pad);
  tk__planes_make(e->t, e->tplanes);
  /* 65536 * 255 * 1.055 * 2^(e / 2.4) at the low 4 bits of the biased
   * exponent of 2^e, e = -13..-1 (114..126: 2..14) */
  memset(e->octave, 0, sizeof e->octave);
  for (int i = 0; i < 13; i++) e->octave[(i + 114) & 15] = (float)(65536 * 255 * 1.055 * pow(2, (i - 13) / 2.4));
  e->exact = 1;
  unsigned k = 0;
  for (uint32_t i = 0; i < SRGB8_BUCKETS; i++) {
    float lo = bits_float(SRGB8_LO_BITS + (i << 15)), top = bits_float(SRGB8_LO_BITS + (i << 15) + 0x7fff);
    while (lo >= e->t[k]) k++;
    e->bucket[i] = (uint8_t)k;
    unsigned kt = k;
    while (top >= e->t[kt]) kt++;
    if (kt > k + 1) e->exact = 0;
  }
}


static int is_colour(tk_colorspace cs) {
  return cs == TK_COLOR_SRGB || cs == TK_COLOR_LINEAR || cs == TK_COLOR_ACESCG;
}

static tk_status make_plan(const tk_ctx *ctx, const tk_image *src,
                           const tk_image *dst, plan *p) {
  memset(p, 0, sizeof *p);
  p->src_has_a = src->alpha != TK_ALPHA_NONE;
  p->dst_has_a = dst->alpha != TK_ALPHA_NONE;
  p->src_nc = src->channels - p->src_has_a;
  p->dst_nc = dst->channels - p->dst_has_a;
  tk_colorspace s = src->colorspace, d = dst->colorspace;
  int change = s != TK_COLOR_UNKNOWN && d != TK_COLOR_UNKNOWN && s != d;
  if (change && (!is_colour(s) || !is_colour(d)))
    return tk__fail(ctx, TK_ERR_COLOR,
                    "cannot convert %s values to %s: data maps are not colour",
                    tk_colorspace_name(s), tk_colorspace_name(d));
  tk_colorspace work = s == TK_COLOR_UNKNOWN ? d : s; /* space of the values */
  int grey = p->src_nc >= 3 && p->dst_nc == 1;
  p->data_grey = grey && !is_colour(work);
  int linear_needed = change || (grey && !p->data_grey);
  if (linear_needed && s == TK_COLOR_SRGB) p->to_linear = 1;
  tk_colorspace lin_s = s == TK_COLOR_ACESCG ? TK_COLOR_ACESCG : TK_COLOR_LINEAR;
  tk_colorspace lin_d = d == TK_COLOR_ACESCG ? TK_COLOR_ACESCG : TK_COLOR_LINEAR;
  if (change && lin_s != lin_d) {
    p->matrix = 1;
    tk_color_matrix(lin_s, lin_d, p->m);
  }
  tk_colorspace out_space = change ? d : work;
  if (linear_needed && out_space == TK_COLOR_SRGB) p->from_linear = 1;
  /* luminance weights (the Y row of RGB->XYZ) of the space grey is made in */
  static const float y709[3] = {0.2126f, 0.7152f, 0.0722f};
  static const float yap1[3] = {0.2722287f, 0.6740818f, 0.0536895f};
  memcpy(p->luma, (change ? lin_d : lin_s) == TK_COLOR_ACESCG ? yap1 : y709,
         sizeof p->luma);
  int colour_op = p->to_linear || p->matrix || p->from_linear || grey;
  p->unpremul = src->alpha == TK_ALPHA_PREMULTIPLIED &&
                (dst->alpha != TK_ALPHA_PREMULTIPLIED || colour_op);
  p->premul = dst->alpha == TK_ALPHA_PREMULTIPLIED &&
              (src->alpha != TK_ALPHA_PREMULTIPLIED || colour_op);
  return TK_OK;
}

static void convert_pixel(const plan *p, const float *in, float *out) {
  float c[4] = {0, 0, 0, 0};
  float a = p->src_has_a ? in[p->src_nc] : 1.0f;
  for (int i = 0; i < p->src_nc; i++) c[i] = in[i];
  if (p->unpremul) {
    float inv = a != 0.0f ? 1.0f / a : 0.0f;
    for (int i = 0; i < p->src_nc; i++) c[i] *= inv;
  }
  int rgb = p->src_nc >= 3;
  int ncol = rgb ? 3 : p->src_nc; /* channels the colour operations touch */
  if (p->src_nc == 1) ncol = 1;
  if (p->to_linear)
    for (int i = 0; i < ncol; i++) c[i] = tk_srgb_to_linear(c[i]);
  if (p->matrix && rgb) {
    double r = c[0], g = c[1], b = c[2];
    for (int i = 0; i < 3; i++)
      c[i] = (float)(p->m[i * 3] * r + p->m[i * 3 + 1] * g + p->m[i * 3 + 2] * b);
  }
  /* channel layout */
  if (p->dst_nc == 1 && rgb) {
    c[0] = p->data_grey ? c[0] : p->luma[0] * c[0] + p->luma[1] * c[1] + p->luma[2] * c[2];
    ncol = 1;
  } else if (p->dst_nc >= 3 && p->src_nc == 1) {
    c[1] = c[2] = c[0];
    ncol = 3;
  }
  if (p->from_linear)
    for (int i = 0; i < ncol; i++) c[i] = tk_linear_to_srgb(c[i]);
  if (p->premul)
    for (int i = 0; i < p->dst_nc; i++) c[i] *= a;
  for (int i = 0; i < p->dst_nc; i++) out[i] = c[i];
  if (p->dst_has_a) out[p->dst_nc] = a;
}

/* 8-bit sources whose conversion is per value (curves and storage only: no
 * matrix, no alpha arithmetic, same channel layout) run as one table lookup
 * per value: 256 entries per channel, already in the destination's storage. */
typedef struct u8_table {
  int channels;
  size_t vsize;
  union {
    uint8_t b[4][256];
    uint16_t h[4][256];
    float f[4][256];
  } t;
} u8_table;

static int u8_table_applies(const tk_image *src, const tk_image *dst, const plan *p) {
  return src->format == TK_FORMAT_U8 && src->channels == dst->channels &&
         p->src_has_a == p->dst_has_a && !p->unpremul && !p->premul && !p->matrix;
}

static void u8_table_build(const tk_image *dst, const plan *p, u8_table *t) {
  t->channels = dst->channels;
  t->vsize = tk_format_size(dst->format);
  int ncurve = p->src_nc >= 3 ? 3 : p->src_nc; /* colour channels the curves touch */
  for (int c = 0; c < dst->channels; c++)
    for (int v = 0; v < 256; v++) {
      float x = (float)v * (1.0f / 255.0f);
      if (c < ncurve && p->to_linear) x = tk_srgb_to_linear(x);
      if (c < ncurve && p->from_linear) x = tk_linear_to_srgb(x);
      switch (dst->format) {
      case TK_FORMAT_U8: t->t.b[c][v] = (uint8_t)(clamp01(x) * 255.0f + 0.5f); break;
      case TK_FORMAT_U16: t->t.h[c][v] = (uint16_t)(clamp01(x) * 65535.0f + 0.5f); break;
      case TK_FORMAT_F16: t->t.h[c][v] = tk_float_to_half(x); break;
      default: t->t.f[c][v] = x; break;
      }
    }
}

static void u8_table_row(const u8_table *t, const uint8_t *in, void *out, size_t width) {
  const int nc = t->channels;
  const size_t n = width * (size_t)nc;
  if (t->vsize == 4) {
    float *o = out;
    for (size_t i = 0; i < n; i += (size_t)nc)
      for (int c = 0; c < nc; c++) o[i + c] = t->t.f[c][in[i + c]];
  } else if (t->vsize == 2) {
    uint16_t *o = out;
    for (size_t i = 0; i < n; i += (size_t)nc)
      for (int c = 0; c < nc; c++) o[i + c] = t->t.h[c][in[i + c]];
  } else {
    uint8_t *o = out;
    for (size_t i = 0; i < n; i += (size_t)nc)
      for (int c = 0; c < nc; c++) o[i + c] = t->t.b[c][in[i + c]];
  }
}

/* A conversion prepared once (plan, tables, encoder) and run a row at a
 * time. */
enum { ROW_COPY, ROW_TABLE, ROW_U8_PREMUL, ROW_TO_SRGB8, ROW_GENERIC };

struct tk__conv {
  plan p;
  int kind;
  tk_format sfmt, dfmt;
  int sc, dc; /* channels */
  size_t row_bytes_per_texel;
  int use_lut, has_enc;
  int table_uniform; /* every channel's table is the same */
  u8_table table;
  float clut[256], alut[256], lut[256];
  uint8_t planes[4][256]; /* the byte planes of clut (ROW_U8_PREMUL) or of the
                             uniform table (ROW_TABLE to float) */
  srgb8_encoder enc;
};

void tk__planes_make(const float table[256], uint8_t planes[4][256]) {
  for (int i = 0; i < 256; i++) {
    uint8_t b[4];
    memcpy(b, &table[i], 4);
    for (int p = 0; p < 4; p++) planes[p][i] = b[p]; /* little-endian lanes */
  }
}

tk_status tk__conv_new(const tk_ctx *ctx, const tk_image *src, const tk_image *dst, tk__conv **out) {
  *out = NULL;
  plan p;
  tk_status st = make_plan(ctx, src, dst, &p);
  if (st) return st;
  tk__conv *c = tk_alloc(ctx, sizeof *c);
  if (!c) return TK_ERR_NO_MEMORY;
  memset(c, 0, sizeof *c);
  c->p = p;
  c->sfmt = src->format, c->dfmt = dst->format;
  c->sc = src->channels, c->dc = dst->channels;
  c->row_bytes_per_texel = (size_t)src->channels * tk_format_size(src->format);
  int same_layout = src->channels == dst->channels && !p.unpremul && !p.premul && !p.to_linear &&
                    !p.from_linear && !p.matrix && p.src_has_a == p.dst_has_a;
  /* the common input of filtering: 8-bit with alpha to float premultiplied,
   * through the curve or not (and to half, as EXR stores it: the same float
   * values, rounded) */
  const int u8_premul = src->format == TK_FORMAT_U8 &&
                        (dst->format == TK_FORMAT_F32 || dst->format == TK_FORMAT_F16) &&
                        src->channels == dst->channels && p.src_has_a && p.dst_has_a && p.premul &&
                        !p.unpremul && !p.matrix && !p.from_linear;
  /* the common output of filtering: same layout, float, at most an
   * unpremultiply before the curve */
  const int fast_to_srgb8 = src->format == TK_FORMAT_F32 && src->channels == dst->channels &&
                            p.src_has_a == p.dst_has_a && !p.to_linear && !p.matrix && !p.premul &&
                            p.dst_nc != 2 && p.src_nc == p.dst_nc;
  if (same_layout && src->format == dst->format) c->kind = ROW_COPY;
  else if (u8_table_applies(src, dst, &p) && !(same_layout && dst->format == TK_FORMAT_U8)) {
    c->kind = ROW_TABLE;
    u8_table_build(dst, &p, &c->table);
    c->table_uniform = 1;
    for (int k = 1; k < dst->channels; k++)
      if (memcmp(c->table.t.f[k], c->table.t.f[0], sizeof c->table.t.f[0])) c->table_uniform = 0;
    if (c->table_uniform && c->table.vsize == 4) tk__planes_make(c->table.t.f[0], c->planes);
  } else if (u8_premul) {
    c->kind = ROW_U8_PREMUL;
    for (int i = 0; i < 256; i++) {
      c->alut[i] = (float)i * (1.0f / 255.0f);
      c->clut[i] = p.to_linear ? tk_srgb_to_linear(c->alut[i]) : c->alut[i];
    }
    tk__planes_make(c->clut, c->planes);
  } else {
    c->kind = ROW_GENERIC;
    if (p.from_linear && dst->format == TK_FORMAT_U8) {
      srgb8_encoder_init(&c->enc);
      c->has_enc = c->enc.exact; /* else tk_linear_to_srgb and rounding */
      if (fast_to_srgb8 && c->has_enc) c->kind = ROW_TO_SRGB8;
    }
    /* u8 sRGB codes decode through a table (not for premultiplied codes, which
     * must be unpremultiplied before the curve) */
    c->use_lut = p.to_linear && !p.unpremul && src->format == TK_FORMAT_U8;
    if (c->use_lut)
      for (int i = 0; i < 256; i++) c->lut[i] = tk_srgb_to_linear((float)i * (1.0f / 255.0f)); /* as clut */
  }
  *out = c;
  return TK_OK;
}

void tk__conv_free(const tk_ctx *ctx, tk__conv *c) { tk_free(ctx, c); }

int tk__conv_is_copy(const tk__conv *c) { return c->kind == ROW_COPY; }

TK_INLINE void conv_row_body(const tk__conv *c, const void *srow, void *drow, size_t w, float *scratch) {
  const plan *pl = &c->p;
  switch (c->kind) {
  case ROW_COPY: memcpy(drow, srow, w * c->row_bytes_per_texel); return;
  case ROW_TABLE: u8_table_row(&c->table, srow, drow, w); return;
  case ROW_U8_PREMUL: { /* 8-bit -> float (linear) premultiplied: tables, one multiply */
    const uint8_t *b = srow;
    float *f = c->dfmt == TK_FORMAT_F32 ? drow : scratch; /* half: through floats */
    float *const f0 = f;
    const int sc = c->sc, ncol = pl->src_nc;
    if (sc == 4) { /* RGBA, unrolled */
      for (size_t x = 0; x < w; x++, b += 4, f += 4) {
        const float a = c->alut[b[3]];
        f[0] = c->clut[b[0]] * a, f[1] = c->clut[b[1]] * a, f[2] = c->clut[b[2]] * a, f[3] = a;
      }
    } else {
      for (size_t x = 0; x < w; x++, b += sc, f += sc) {
        float a = c->alut[b[ncol]];
        for (int k = 0; k < ncol; k++) f[k] = c->clut[b[k]] * a;
        f[ncol] = a;
      }
    }
    if (c->dfmt == TK_FORMAT_F16) encode_row(TK_FORMAT_F16, f0, drow, w * (size_t)sc);
    return;
  }
  case ROW_TO_SRGB8: { /* float linear (premultiplied) -> 8-bit sRGB straight */
    const float *f = srow;
    uint8_t *b = drow;
    const int dc = c->dc, ncol = pl->dst_nc, ha = pl->dst_has_a;
    if (dc == 4 && ha && pl->unpremul) { /* premultiplied RGBA, unrolled */
      for (size_t x = 0; x < w; x++, f += 4, b += 4) {
        const float a = f[3], inv = a != 0.0f ? 1.0f / a : 0.0f;
        b[0] = tk__srgb8_encode(&c->enc, f[0] * inv);
        b[1] = tk__srgb8_encode(&c->enc, f[1] * inv);
        b[2] = tk__srgb8_encode(&c->enc, f[2] * inv);
        b[3] = (uint8_t)(clamp01(a) * 255.0f + 0.5f);
      }
      return;
    }
    for (size_t x = 0; x < w; x++, f += dc, b += dc) {
      float a = ha ? f[ncol] : 1.0f, inv = pl->unpremul ? (a != 0.0f ? 1.0f / a : 0.0f) : 1.0f;
      for (int k = 0; k < ncol; k++) b[k] = tk__srgb8_encode(&c->enc, f[k] * inv);
      if (ha) b[ncol] = (uint8_t)(clamp01(a) * 255.0f + 0.5f);
    }
    return;
  }
  default: break;
  }
  float *in = scratch, *out = scratch + w * 4;
  decode_row(c->sfmt, srow, in, w * (size_t)c->sc);
  int same_layout = c->sc == c->dc && !pl->unpremul && !pl->premul && !pl->to_linear &&
                    !pl->from_linear && !pl->matrix && pl->src_has_a == pl->dst_has_a;
  if (same_layout) {
    encode_row(c->dfmt, in, drow, w * (size_t)c->dc);
    return;
  }
  plan pp = *pl;
  if (c->use_lut) { /* decode the colour channels through the table instead */
    const uint8_t *b = srow;
    int nc = pl->src_nc >= 3 ? 3 : pl->src_nc;
    for (size_t x = 0; x < w; x++)
      for (int i = 0; i < nc; i++) {
        size_t k = x * (size_t)c->sc + (size_t)i;
        in[k] = c->lut[b[k]];
      }
    pp.to_linear = 0;
  }
  if (c->has_enc) pp.from_linear = 0; /* the encoder applies the curve exactly */
  for (size_t x = 0; x < w; x++) convert_pixel(&pp, in + x * (size_t)c->sc, out + x * (size_t)c->dc);
  if (c->has_enc) { /* colour channels through the sRGB encoder, the rest quantized */
    uint8_t *b = drow;
    const int dc = c->dc, ncurve = pl->dst_nc >= 3 ? 3 : pl->dst_nc;
    for (size_t x = 0; x < w; x++)
      for (int k = 0; k < dc; k++) {
        float v = out[x * (size_t)dc + (size_t)k];
        b[x * (size_t)dc + (size_t)k] =
            k < ncurve ? tk__srgb8_encode(&c->enc, v) : (uint8_t)(clamp01(v) * 255.0f + 0.5f);
      }
  } else {
    encode_row(c->dfmt, out, drow, w * (size_t)c->dc);
  }
}

TK_SIMD_VOID(conv_row, (const tk__conv *c, const void *srow, void *drow, size_t w, float *scratch),
             (c, srow, drow, w, scratch))

void tk__conv_row(const tk__conv *c, const void *srow, void *drow, size_t w, float *scratch) {
  const int level = tk__simd_level();
  if (level >= 1) { /* the hand-written loops, where one applies */
    const plan *pl = &c->p;
    const int v512 = level >= 2; /* lookups by byte permutes, not gathers */
    if (c->kind == ROW_U8_PREMUL && c->sc == 4) {
      float *to = c->dfmt == TK_FORMAT_F32 ? drow : scratch;
      if (v512) tk__avx512_u8_premul_rgba(srow, to, w, c->planes, c->clut, c->alut);
      else tk__avx2_u8_premul_rgba(srow, to, w, c->clut, c->alut);
      if (c->dfmt != TK_FORMAT_F32) tk__avx2_f32_to_f16(scratch, drow, w * 4);
      return;
    }
    if (c->kind == ROW_TABLE && c->table_uniform && c->table.vsize == 4) {
      if (v512) tk__avx512_u8_lut(srow, drow, w * (size_t)c->sc, c->planes, c->table.t.f[0]);
      else tk__avx2_u8_lut(srow, drow, w * (size_t)c->sc, c->table.t.f[0]);
      return;
    }
    if (c->kind == ROW_TO_SRGB8) {
      if (c->dc == 4 && pl->dst_has_a && pl->unpremul) {
        if (v512) tk__avx512_srgb8_rgba_unpremul(srow, drow, w, &c->enc);
        else tk__avx2_srgb8_rgba_unpremul(srow, drow, w, &c->enc);
        return;
      }
      if (!pl->dst_has_a && !pl->unpremul) {
        if (v512) tk__avx512_srgb8(srow, drow, w * (size_t)c->dc, &c->enc);
        else tk__avx2_srgb8(srow, drow, w * (size_t)c->dc, &c->enc);
        return;
      }
    }
  }
  conv_row(c, srow, drow, w, scratch);
}

tk_status tk_image_convert(const tk_ctx *ctx, const tk_image *src, tk_image *dst) {
  ctx = tk__ctx(ctx);
  if (tk_image_validate(src) || tk_image_validate(dst))
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "convert: invalid image view");
  if (src->width != dst->width || src->height != dst->height)
    return tk__fail(ctx, TK_ERR_INVALID_ARG,
                    "convert: sizes differ (%dx%d to %dx%d)", src->width,
                    src->height, dst->width, dst->height);
  tk__conv *c;
  tk_status st = tk__conv_new(ctx, src, dst, &c);
  if (st) return st;
  size_t w = (size_t)src->width;
  /* rows are independent: large images are split across threads, each row
   * computed alone, so the bytes do not depend on the thread count */
  int nthreads = 1;
#ifdef _OPENMP
  if ((uint64_t)src->height * w * (size_t)src->channels >= ((uint64_t)1 << 20)) {
    nthreads = ctx->threads > 0 ? ctx->threads : omp_get_max_threads();
    if (nthreads > src->height) nthreads = src->height;
  }
#endif
  float *scratch = NULL;
  const int needs_scratch = c->kind == ROW_GENERIC || (c->kind == ROW_U8_PREMUL && c->dfmt != TK_FORMAT_F32);
  if (needs_scratch && !(scratch = tk_alloc(ctx, w * 8 * sizeof(float) * (size_t)nthreads))) {
    tk__conv_free(ctx, c);
    return TK_ERR_NO_MEMORY;
  }
#ifdef _OPENMP
#pragma omp parallel for schedule(static) num_threads(nthreads) if (nthreads > 1)
#endif
  for (int32_t y = 0; y < src->height; y++) {
#ifdef _OPENMP
    float *sc = scratch ? scratch + (size_t)omp_get_thread_num() * w * 8 : NULL;
#else
    float *sc = scratch;
#endif
    tk__conv_row(c, tk_image_row(src, y), tk_image_row(dst, y), w, sc);
  }
  tk_free(ctx, scratch);
  tk__conv_free(ctx, c);
  return TK_OK;
}

tk_status tk_image_convert_new(const tk_ctx *ctx, const tk_image *src,
                               tk_format format, int32_t channels,
                               tk_colorspace colorspace, tk_alpha alpha,
                               tk_image *out) {
  if (!out) return TK_ERR_INVALID_ARG;
  memset(out, 0, sizeof *out);
  if (tk_image_validate(src))
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "convert: invalid image view");
  /* every byte is written by the conversion: no need to zero it first */
  tk_status st = tk__image_alloc(ctx, src->width, src->height, channels, format, 0, out);
  if (st) return st;
  out->colorspace = colorspace;
  out->alpha = alpha;
  st = tk_image_convert(ctx, src, out);
  if (st) tk_image_free(ctx, out);
  return st;
}
