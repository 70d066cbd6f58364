/* Height maps to normals and slopes, and the normal-map encodings
 * (bump.h). The derivatives of every texel are made from the float heights
 * a row at a time, rows split across threads (each row on its own, so the
 * bytes do not depend on the thread count). */
#include "bump_internal.h"

#include <math.h>
#include <string.h>
#ifdef _OPENMP
#include <omp.h>
#endif

static const char *const filter_names[TK_BUMP_FILTER_COUNT] = {"fourth-order", "central", "sobel", "scharr"};

const char *tk_bump_filter_name(tk_bump_filter f) {
  return (unsigned)f < TK_BUMP_FILTER_COUNT ? filter_names[f] : "?";
}

tk_status tk_bump_filter_parse(const char *name, tk_bump_filter *out) {
  for (int i = 0; name && i < TK_BUMP_FILTER_COUNT; i++)
    if (!strcmp(name, filter_names[i])) return *out = (tk_bump_filter)i, TK_OK;
  if (name && (!strcmp(name, "default") || !strcmp(name, "5tap"))) return *out = TK_BUMP_FOURTH_ORDER, TK_OK;
  return TK_ERR_UNSUPPORTED;
}

void tk_bump_opts_init(tk_bump_opts *opts) {
  if (!opts) return;
  memset(opts, 0, sizeof *opts);
  opts->size = sizeof *opts;
}

tk_status tk__bump_opts(const tk_ctx *ctx, const char *what, const tk_bump_opts *in, tk_bump_opts *o) {
  tk__opts_take(o, sizeof *o, in, sizeof *o);
  if ((unsigned)o->filter >= TK_BUMP_FILTER_COUNT)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "%s: opts.filter %d is not a filter", what, (int)o->filter);
  if ((unsigned)o->wrap_s >= TK_WRAP_COUNT || (unsigned)o->wrap_t >= TK_WRAP_COUNT)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "%s: opts.wrap_s %d / wrap_t %d: not wrap modes", what, (int)o->wrap_s,
                    (int)o->wrap_t);
  if ((unsigned)o->channel > TK_BUMP_CHANNEL_LUMINANCE)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "%s: opts.channel %d is not a channel", what, (int)o->channel);
  if (!(o->height_range >= 0) || !isfinite(o->height_range) || !(o->world_width >= 0) || !isfinite(o->world_width))
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "%s: opts.height_range %g and world_width %g must be finite, >= 0", what,
                    (double)o->height_range, (double)o->world_width);
  return TK_OK;
}

double tk__bump_scale(const tk_bump_opts *o, int32_t width) {
  const double range = o->height_range > 0 ? o->height_range : 1.0;
  const double texel = o->world_width > 0 ? (double)o->world_width / width : 1.0;
  return range / texel;
}

/* ---- the height channel ---------------------------------------------- */

static inline float value_at(const tk_image *img, const uint8_t *px, int c) {
  switch (img->format) {
  case TK_FORMAT_U8: return px[c] / 255.0f;
  case TK_FORMAT_U16: {
    uint16_t v;
    memcpy(&v, px + 2 * c, 2);
    return v / 65535.0f;
  }
  case TK_FORMAT_F16: {
    uint16_t v;
    memcpy(&v, px + 2 * c, 2);
    return tk_half_to_float(v);
  }
  default: {
    float v;
    memcpy(&v, px + 4 * c, 4);
    return v;
  }
  }
}

tk_status tk_bump_height(const tk_ctx *ctx, const tk_image *src, const tk_bump_opts *opts_in, tk_image *out) {
  if (!out) return TK_ERR_INVALID_ARG;
  memset(out, 0, sizeof *out);
  tk_bump_opts o;
  tk_status s = tk__bump_opts(ctx, "bump", opts_in, &o);
  if (s) return s;
  if (!src || tk_image_validate(src)) return tk__fail(ctx, TK_ERR_INVALID_ARG, "bump: not a valid image");
  const int nc = src->channels;
  int ch = -1; /* -1: luminance */
  switch (o.channel) {
  case TK_BUMP_CHANNEL_AUTO: ch = nc <= 2 ? 0 : -1; break;
  case TK_BUMP_CHANNEL_R: ch = 0; break;
  case TK_BUMP_CHANNEL_G: ch = nc >= 3 ? 1 : -2; break;
  case TK_BUMP_CHANNEL_B: ch = nc >= 3 ? 2 : -2; break;
  case TK_BUMP_CHANNEL_A: ch = nc == 2 || nc == 4 ? nc - 1 : -2; break;
  case TK_BUMP_CHANNEL_LUMINANCE: ch = nc >= 3 ? -1 : 0; break;
  }
  if (ch == -2)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "bump: the image has %d channel%s: no channel %d to read the height from",
                    nc, nc == 1 ? "" : "s", (int)o.channel);
  if ((s = tk__image_alloc(ctx, out, src->width, src->height, 1, TK_FORMAT_F32, 0))) return s;
  out->colorspace = TK_COLOR_DATA;
  out->alpha = TK_ALPHA_NONE;
  const size_t bpp = (size_t)nc * tk_format_size(src->format);
  int64_t bad = 0;
#pragma omp parallel for schedule(static) reduction(+ : bad) num_threads(tk__bump_threads(ctx, src))
  for (int32_t y = 0; y < src->height; y++) {
    const uint8_t *row = tk_image_row(src, y);
    float *dst = tk_image_row(out, y);
    for (int32_t x = 0; x < src->width; x++) {
      const uint8_t *px = row + (size_t)x * bpp;
      float h = ch >= 0 ? value_at(src, px, ch)
                        : 0.2126f * value_at(src, px, 0) + 0.7152f * value_at(src, px, 1) +
                              0.0722f * value_at(src, px, 2);
      if (o.invert) h = 1.0f - h;
      bad += !isfinite(h);
      dst[x] = h;
    }
  }
  if (bad) {
    tk_image_free(ctx, out);
    return tk__fail(ctx, TK_ERR_BAD_FILE, "bump: %lld NaN or infinite heights", (long long)bad);
  }
  return TK_OK;
}

/* ---- derivatives ---------------------------------------------------------- */

int tk__bump_threads(const tk_ctx *ctx, const tk_image *img) {
  const int t = tk__ctx(ctx)->threads;
  if ((int64_t)img->width * img->height < 65536) return 1; /* not worth waking threads */
#ifdef _OPENMP
  return t > 0 ? t : omp_get_max_threads();
#else
  return 1;
#endif
}

static inline float at(const tk_image *h, int32_t x, int64_t y, tk_wrap w) {
  return ((const float *)tk_image_row(h, tk_wrap_index(w, y, h->height)))[x];
}

/* The 1-D derivative (per texel) of the values v(-2) .. v(2) around a texel:
 * the 5-tap fourth-order difference or the 3-tap central one. */
static inline float d1(tk_bump_filter f, float m2, float m1, float p1, float p2) {
  return f == TK_BUMP_FOURTH_ORDER ? ((m2 - p2) + 8.0f * (p1 - m1)) / 12.0f : (p1 - m1) * 0.5f;
}

/* dh/dx (along a row) and dh/dy (down the rows) at texel (x, y), per texel. */
static void gradient(const tk_image *h, const tk_bump_opts *o, int32_t x, int32_t y, float *gx, float *gy) {
  const int32_t w = h->width;
  const tk_bump_filter f = o->filter;
  const float *row = tk_image_row(h, y);
  const int32_t xl = tk_wrap_index(o->wrap_s, (int64_t)x - 1, w), xr = tk_wrap_index(o->wrap_s, (int64_t)x + 1, w);
  if (f == TK_BUMP_SOBEL || f == TK_BUMP_SCHARR) { /* the central difference, smoothed across */
    const float side = f == TK_BUMP_SOBEL ? 0.25f : 3.0f / 16.0f, mid = 1.0f - 2.0f * side;
    const tk_wrap wt = o->wrap_t;
    const float ul = at(h, xl, y - 1, wt), u = at(h, x, y - 1, wt), ur = at(h, xr, y - 1, wt);
    const float dl = at(h, xl, y + 1, wt), d = at(h, x, y + 1, wt), dr = at(h, xr, y + 1, wt);
    *gx = 0.5f * (side * (ur - ul) + mid * (row[xr] - row[xl]) + side * (dr - dl));
    *gy = 0.5f * (side * (dl - ul) + mid * (d - u) + side * (dr - ur));
    return;
  }
  const int32_t xl2 = tk_wrap_index(o->wrap_s, (int64_t)x - 2, w), xr2 = tk_wrap_index(o->wrap_s, (int64_t)x + 2, w);
  *gx = d1(f, row[xl2], row[xl], row[xr], row[xr2]);
  *gy = d1(f, at(h, x, (int64_t)y - 2, o->wrap_t), at(h, x, (int64_t)y - 1, o->wrap_t), at(h, x, (int64_t)y + 1, o->wrap_t),
           at(h, x, (int64_t)y + 2, o->wrap_t));
}

/* The normals (kind 0) or slopes (kind 1) of a height map. */
static tk_status derive(const tk_ctx *ctx, const tk_image *src, const tk_bump_opts *opts_in, int kind,
                        tk_image *out) {
  if (!out) return TK_ERR_INVALID_ARG;
  memset(out, 0, sizeof *out);
  tk_bump_opts o;
  tk_image h;
  tk_status s = tk__bump_opts(ctx, "bump", opts_in, &o);
  if (s || (s = tk_bump_height(ctx, src, &o, &h))) return s;
  const int nc = kind == 0 ? 3 : 2;
  if ((s = tk__image_alloc(ctx, out, h.width, h.height, nc, TK_FORMAT_F32, 0))) {
    tk_image_free(ctx, &h);
    return s;
  }
  out->colorspace = TK_COLOR_DATA;
  out->alpha = TK_ALPHA_NONE;
  const float k = (float)tk__bump_scale(&o, h.width);
  /* v is up: dh/dv = -k dh/dy; flip_y: v down */
  const float kv = o.flip_y ? k : -k;
#pragma omp parallel for schedule(static) num_threads(tk__bump_threads(ctx, &h))
  for (int32_t y = 0; y < h.height; y++) {
    float *dst = tk_image_row(out, y);
    for (int32_t x = 0; x < h.width; x++) {
      float gx, gy;
      gradient(&h, &o, x, y, &gx, &gy);
      const float du = k * gx, dv = kv * gy;
      if (kind == 1) {
        dst[2 * x] = du, dst[2 * x + 1] = dv;
      } else {
        const float inv = 1.0f / sqrtf(du * du + dv * dv + 1.0f);
        dst[3 * x] = -du * inv, dst[3 * x + 1] = -dv * inv, dst[3 * x + 2] = inv;
      }
    }
  }
  tk_image_free(ctx, &h);
  return TK_OK;
}

tk_status tk_bump_normals(const tk_ctx *ctx, const tk_image *src, const tk_bump_opts *opts, tk_image *out) {
  return derive(ctx, src, opts, 0, out);
}

tk_status tk_bump_slopes(const tk_ctx *ctx, const tk_image *src, const tk_bump_opts *opts, tk_image *out) {
  return derive(ctx, src, opts, 1, out);
}

/* ---- encodings ------------------------------------------------------------ */

static inline void store(tk_format f, void *p, size_t i, float v) {
  switch (f) {
  case TK_FORMAT_U8: {
    const float c = v < 0 ? 0 : v > 1 ? 1 : v;
    ((uint8_t *)p)[i] = (uint8_t)lrintf(c * 255.0f);
    break;
  }
  case TK_FORMAT_U16: {
    const float c = v < 0 ? 0 : v > 1 ? 1 : v;
    ((uint16_t *)p)[i] = (uint16_t)lrintf(c * 65535.0f);
    break;
  }
  case TK_FORMAT_F16: ((uint16_t *)p)[i] = tk_float_to_half(v); break;
  default: ((float *)p)[i] = v; break;
  }
}

tk_status tk_normals_encode(const tk_ctx *ctx, const tk_image *n, tk_normal_encoding enc, tk_format format,
                            tk_image *out) {
  if (!out) return TK_ERR_INVALID_ARG;
  memset(out, 0, sizeof *out);
  if (!n || tk_image_validate(n) || n->format != TK_FORMAT_F32 || n->channels != 3)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "normals: float32 RGB normals expected");
  if ((unsigned)enc > TK_NORMAL_SIGNED)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "normals: encoding %d is not an encoding", (int)enc);
  if (format < TK_FORMAT_U8 || format > TK_FORMAT_F32 || (enc == TK_NORMAL_SIGNED && format < TK_FORMAT_F16))
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "normals: format %s cannot hold this encoding", tk_format_name(format));
  const int nc = enc == TK_NORMAL_XY ? 2 : 3;
  tk_status s = tk__image_alloc(ctx, out, n->width, n->height, nc, format, 0);
  if (s) return s;
  out->colorspace = TK_COLOR_DATA;
  out->alpha = TK_ALPHA_NONE;
  const float a = enc == TK_NORMAL_SIGNED ? 1.0f : 0.5f, b = enc == TK_NORMAL_SIGNED ? 0.0f : 0.5f;
  for (int32_t y = 0; y < n->height; y++) {
    const float *src = tk_image_row(n, y);
    void *dst = tk_image_row(out, y);
    for (int32_t x = 0; x < n->width; x++)
      for (int c = 0; c < nc; c++) store(format, dst, (size_t)x * nc + c, src[3 * x + c] * a + b);
  }
  return TK_OK;
}

tk_status tk_normals_decode(const tk_ctx *ctx, const tk_image *src, tk_image *out) {
  if (!out) return TK_ERR_INVALID_ARG;
  memset(out, 0, sizeof *out);
  if (!src || tk_image_validate(src) || src->channels < 2)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "normals: an image of 2 to 4 channels expected");
  const int nc = src->channels, xy = nc == 2;
  const size_t bpp = (size_t)nc * tk_format_size(src->format);
  /* float maps: signed when a value is negative or x and y centre on 0 */
  int is_signed = 0;
  if (src->format == TK_FORMAT_F16 || src->format == TK_FORMAT_F32) {
    double sum = 0;
    int64_t count = 0;
    for (int32_t y = 0; y < src->height && !is_signed; y++) {
      const uint8_t *row = tk_image_row(src, y);
      for (int32_t x = 0; x < src->width; x++)
        for (int c = 0; c < (xy ? 2 : 3); c++) {
          const float v = value_at(src, row + (size_t)x * bpp, c);
          if (v < 0) is_signed = 1;
          if (c < 2) sum += v, count++;
        }
    }
    if (!is_signed && count && sum / (double)count < 0.25) is_signed = 1;
  }
  tk_status s = tk__image_alloc(ctx, out, src->width, src->height, 3, TK_FORMAT_F32, 0);
  if (s) return s;
  out->colorspace = TK_COLOR_DATA;
  out->alpha = TK_ALPHA_NONE;
  for (int32_t y = 0; y < src->height; y++) {
    const uint8_t *row = tk_image_row(src, y);
    float *dst = tk_image_row(out, y);
    for (int32_t x = 0; x < src->width; x++) {
      float v[3];
      for (int c = 0; c < (xy ? 2 : 3); c++) {
        const float e = value_at(src, row + (size_t)x * bpp, c);
        v[c] = is_signed ? e : 2.0f * e - 1.0f;
      }
      if (xy) {
        const float z2 = 1.0f - v[0] * v[0] - v[1] * v[1];
        v[2] = z2 > 0 ? sqrtf(z2) : 0.0f;
      }
      const float l = sqrtf(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
      if (!(l > 1e-12f) || !isfinite(l)) {
        v[0] = v[1] = 0, v[2] = 1;
      } else {
        for (int c = 0; c < 3; c++) v[c] /= l;
      }
      memcpy(dst + 3 * x, v, sizeof v);
    }
  }
  return TK_OK;
}
