/* tk_image_convert: any format, channel layout, alpha mode and colour space
 * to any other, one row at a time through float32.
 *
 * Per pixel: decode storage -> unpremultiply (if needed) -> to linear light
 * (if a colour change or a luminance needs it) -> primaries matrix -> channel
 * layout -> back to the destination encoding -> premultiply -> encode. */
#include "texkit/image.h"

#include "internal.h"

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

static void decode_row(const tk_image *img, const void *row, float *out) {
  size_t n = (size_t)img->width * (size_t)img->channels;
  switch (img->format) {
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
    for (size_t i = 0; i < n; i++) out[i] = tk_half_to_float(p[i]);
    break;
  }
  default:
    memcpy(out, row, n * sizeof(float));
    break;
  }
}

static inline float clamp01(float v) { return v > 0.0f ? (v < 1.0f ? v : 1.0f) : 0.0f; }

static void encode_row(const tk_image *img, const float *in, void *row) {
  size_t n = (size_t)img->width * (size_t)img->channels;
  switch (img->format) {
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
    for (size_t i = 0; i < n; i++) p[i] = tk_float_to_half(in[i]);
    break;
  }
  default:
    memcpy(row, in, n * sizeof(float));
    break;
  }
}

/* Linear light to 8-bit sRGB without pow: code k covers the linear values
 * from T(k - 1/2) to T(k + 1/2), T the sRGB decode, so the code is the number
 * of the 255 thresholds T(k + 1/2) at or below x (a binary search). */
typedef struct srgb8_encoder {
  float t[256];        /* t[k] = T((k + 0.5) / 255) for k < 255; t[255] = +inf */
  uint8_t bucket[4097]; /* the code of x = i / 4096 */
} srgb8_encoder;

static void srgb8_encoder_init(srgb8_encoder *e) {
  for (int k = 0; k < 255; k++) {
    double c = (k + 0.5) / 255.0;
    e->t[k] = (float)(c <= 0.04045 ? c / 12.92 : pow((c + 0.055) / 1.055, 2.4));
  }
  e->t[255] = INFINITY;
  unsigned k = 0;
  for (int i = 0; i <= 4096; i++) {
    float x = (float)i / 4096.0f;
    while (x >= e->t[k]) k++;
    e->bucket[i] = (uint8_t)k;
  }
}

/* The bucket gives the code at its lower edge; codes only grow with x, so
 * stepping over the thresholds below x (one or two near black, mostly none)
 * gives the exact code. */
static inline uint8_t srgb8_encode(const srgb8_encoder *e, float x) {
  if (!(x > 0.0f)) return 0; /* and NaN */
  if (x >= 1.0f) return 255;
  unsigned k = e->bucket[(int)(x * 4096.0f)];
  while (x >= e->t[k]) k++;
  return (uint8_t)k;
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

tk_status tk_image_convert(const tk_ctx *ctx, const tk_image *src, tk_image *dst) {
  ctx = tk__ctx(ctx);
  if (tk_image_validate(src) || tk_image_validate(dst))
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "convert: invalid image view");
  if (src->width != dst->width || src->height != dst->height)
    return tk__fail(ctx, TK_ERR_INVALID_ARG,
                    "convert: sizes differ (%dx%d to %dx%d)", src->width,
                    src->height, dst->width, dst->height);
  plan p;
  tk_status st = make_plan(ctx, src, dst, &p);
  if (st) return st;
  int same_layout = src->channels == dst->channels && !p.unpremul && !p.premul &&
                    !p.to_linear && !p.from_linear && !p.matrix &&
                    p.src_has_a == p.dst_has_a;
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
  if (u8_table_applies(src, dst, &p) && !(same_layout && dst->format == TK_FORMAT_U8)) {
    u8_table t;
    u8_table_build(dst, &p, &t);
#ifdef _OPENMP
#pragma omp parallel for schedule(static) num_threads(nthreads) if (nthreads > 1)
#endif
    for (int32_t y = 0; y < src->height; y++)
      u8_table_row(&t, tk_image_row(src, y), tk_image_row(dst, y), w);
    return TK_OK;
  }
  float *scratch = tk_alloc(ctx, w * 8 * sizeof(float) * (size_t)nthreads);
  if (!scratch) return TK_ERR_NO_MEMORY;
  srgb8_encoder *encoder = NULL;
  const srgb8_encoder *enc = NULL;
  /* the common input of filtering: 8-bit with alpha to float premultiplied,
   * through the curve or not */
  const int u8_premul = src->format == TK_FORMAT_U8 && dst->format == TK_FORMAT_F32 &&
                        src->channels == dst->channels && p.src_has_a && p.dst_has_a && p.premul &&
                        !p.unpremul && !p.matrix && !p.from_linear;
  float clut[256], alut[256];
  if (u8_premul)
    for (int i = 0; i < 256; i++) {
      alut[i] = (float)i * (1.0f / 255.0f);
      clut[i] = p.to_linear ? tk_srgb_to_linear(alut[i]) : alut[i];
    }
  /* the common output of filtering: same layout, float, at most an
   * unpremultiply before the curve */
  const int fast_to_srgb8 = src->format == TK_FORMAT_F32 && src->channels == dst->channels &&
                            p.src_has_a == p.dst_has_a && !p.to_linear && !p.matrix && !p.premul &&
                            p.dst_nc != 2 && p.src_nc == p.dst_nc;
  if (p.from_linear && dst->format == TK_FORMAT_U8) {
    encoder = tk_alloc(ctx, sizeof *encoder);
    if (!encoder) {
      tk_free(ctx, scratch);
      return TK_ERR_NO_MEMORY;
    }
    srgb8_encoder_init(encoder);
    enc = encoder;
  }
  float lut[256];
  /* u8 sRGB codes decode through a table (not for premultiplied codes, which
   * must be unpremultiplied before the curve) */
  int use_lut = p.to_linear && !p.unpremul && src->format == TK_FORMAT_U8;
  if (use_lut)
    for (int i = 0; i < 256; i++) lut[i] = tk_srgb_to_linear((float)i / 255.0f);
#ifdef _OPENMP
#pragma omp parallel for schedule(static) num_threads(nthreads) if (nthreads > 1)
#endif
  for (int32_t y = 0; y < src->height; y++) {
#ifdef _OPENMP
    float *in = scratch + (size_t)omp_get_thread_num() * w * 8;
#else
    float *in = scratch;
#endif
    float *out = in + w * 4;
    const void *srow = tk_image_row(src, y);
    void *drow = tk_image_row(dst, y);
    if (same_layout && src->format == dst->format) {
      memcpy(drow, srow, tk_image_row_bytes(src));
      continue;
    }
    if (enc && fast_to_srgb8) { /* float linear (premultiplied) -> 8-bit sRGB straight */
      const float *f = srow;
      uint8_t *b = drow;
      const int dc = dst->channels, ncol = p.dst_nc, ha = p.dst_has_a;
      for (size_t x = 0; x < w; x++, f += dc, b += dc) {
        float a = ha ? f[ncol] : 1.0f, inv = p.unpremul ? (a != 0.0f ? 1.0f / a : 0.0f) : 1.0f;
        for (int c = 0; c < ncol; c++) b[c] = srgb8_encode(enc, f[c] * inv);
        if (ha) b[ncol] = (uint8_t)(clamp01(a) * 255.0f + 0.5f);
      }
      continue;
    }
    if (u8_premul) { /* 8-bit -> float (linear) premultiplied: tables, one multiply */
      const uint8_t *b = srow;
      float *f = drow;
      const int sc = src->channels, ncol = p.src_nc;
      for (size_t x = 0; x < w; x++, b += sc, f += sc) {
        float a = alut[b[ncol]];
        for (int c = 0; c < ncol; c++) f[c] = clut[b[c]] * a;
        f[ncol] = a;
      }
      continue;
    }
    decode_row(src, srow, in);
    if (same_layout) {
      encode_row(dst, in, drow);
      continue;
    }
    plan pp = p;
    if (use_lut) { /* decode the colour channels through the table instead */
      const uint8_t *b = srow;
      int nc = p.src_nc >= 3 ? 3 : p.src_nc;
      for (size_t x = 0; x < w; x++)
        for (int i = 0; i < nc; i++) {
          size_t k = x * (size_t)src->channels + (size_t)i;
          in[k] = lut[b[k]];
        }
      pp.to_linear = 0;
    }
    if (enc) pp.from_linear = 0; /* the encoder applies the curve exactly */
    for (size_t x = 0; x < w; x++)
      convert_pixel(&pp, in + x * (size_t)src->channels,
                    out + x * (size_t)dst->channels);
    if (enc) { /* colour channels through the sRGB encoder, the rest quantized */
      uint8_t *b = drow;
      const int dc = dst->channels, ncurve = p.dst_nc >= 3 ? 3 : p.dst_nc;
      for (size_t x = 0; x < w; x++)
        for (int c = 0; c < dc; c++) {
          float v = out[x * (size_t)dc + (size_t)c];
          b[x * (size_t)dc + (size_t)c] =
              c < ncurve ? srgb8_encode(enc, v) : (uint8_t)(clamp01(v) * 255.0f + 0.5f);
        }
    } else {
      encode_row(dst, out, drow);
    }
  }
  tk_free(ctx, scratch);
  tk_free(ctx, encoder);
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
  tk_status st = tk__image_alloc(ctx, out, src->width, src->height, channels, format, 0);
  if (st) return st;
  out->colorspace = colorspace;
  out->alpha = alpha;
  st = tk_image_convert(ctx, src, out);
  if (st) tk_image_free(ctx, out);
  return st;
}
