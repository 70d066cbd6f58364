/* Height maps to normals and slopes, and the normal-map encodings
 * (bump.h). The derivatives of every texel are made from the float heights
 * a row at a time, rows split across threads (each row on its own, so the
 * bytes do not depend on the thread count). */
#include "bump_internal.h"
#include "simd.h"

#include <math.h>
#include <stddef.h>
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

tk_status tk__bump_opts(const tk_ctx *ctx, const char *what, const tk_bump_opts *in, tk_bump_opts *o) {
  tk__opts_take(o, sizeof *o, in, offsetof(tk_bump_opts, scale_count));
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
  if (o->scale_count < 0 || o->scale_count > TK_BUMP_MAX_SCALES)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "%s: opts.scale_count %d is not 0 to %d", what, o->scale_count,
                    TK_BUMP_MAX_SCALES);
  for (int i = 0; i < o->scale_count; i++)
    if (!(o->scales[i] >= 0 && o->scales[i] <= 4096) || !isfinite(o->weights[i]))
      return tk__fail(ctx, TK_ERR_INVALID_ARG, "%s: opts.scales[%d] %g must be 0 to 4096 texels and weights[%d] %g finite",
                      what, i, (double)o->scales[i], i, (double)o->weights[i]);
  return TK_OK;
}

double tk__bump_scale(const tk_bump_opts *o, int32_t width) {
  const double range = o->height_range > 0 ? o->height_range : 1.0;
  const double texel = o->world_width > 0 ? (double)o->world_width / width : 1.0;
  return range / texel;
}

/* ---- the height channel ---------------------------------------------- */

/* Where a texel's height is: channel ch, or the luminance (ch -1). */
static tk_status height_channel(const tk_ctx *ctx, const tk_image *src, tk_bump_channel want, int *ch) {
  const int nc = src->channels;
  switch (want) {
  case TK_BUMP_CHANNEL_AUTO: *ch = nc <= 2 ? 0 : -1; return TK_OK;
  case TK_BUMP_CHANNEL_R: *ch = 0; return TK_OK;
  case TK_BUMP_CHANNEL_LUMINANCE: *ch = nc >= 3 ? -1 : 0; return TK_OK;
  default: break;
  }
  *ch = want == TK_BUMP_CHANNEL_G && nc >= 3   ? 1
        : want == TK_BUMP_CHANNEL_B && nc >= 3 ? 2
        : want == TK_BUMP_CHANNEL_A && (nc == 2 || nc == 4) ? nc - 1 : -2;
  if (*ch == -2)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "bump: the image has %d channel%s: no channel %d to read the height from",
                    nc, nc == 1 ? "" : "s", (int)want);
  return TK_OK;
}

/* n 16-bit heights, every nc-th value from p (2-byte aligned or not), as
 * c / 65535. */
TK_INLINE void heights16_body(const uint8_t *__restrict p, int nc, float *__restrict dst, int32_t n) {
  if (nc == 1) {
    for (int32_t x = 0; x < n; x++) {
      uint16_t v;
      memcpy(&v, p + 2 * (size_t)x, 2);
      dst[x] = v / 65535.0f;
    }
    return;
  }
  for (int32_t x = 0; x < n; x++) {
    uint16_t v;
    memcpy(&v, p + (size_t)x * 2 * nc, 2);
    dst[x] = v / 65535.0f;
  }
}
TK_SIMD_VOID(heights16, (const uint8_t *p, int nc, float *dst, int32_t n), (p, nc, dst, n))

/* Row y's heights into dst[0 .. width), counting the non-finite ones. */
static void height_row(const tk_image *src, int ch, int invert, int32_t y, float *dst, int64_t *bad) {
  const uint8_t *row = tk_image_row(src, y);
  const size_t bpp = (size_t)src->channels * tk_format_size(src->format);
  int64_t nbad = 0;
  if (ch >= 0 && src->format == TK_FORMAT_U16 && !invert) { /* the common 16-bit height map */
    heights16(row + 2 * (size_t)ch, src->channels, dst, src->width);
    return;
  }
  for (int32_t x = 0; x < src->width; x++) {
    const uint8_t *px = row + (size_t)x * bpp;
    float h = ch >= 0 ? tk__value_at(src, px, ch)
                      : 0.2126f * tk__value_at(src, px, 0) + 0.7152f * tk__value_at(src, px, 1) + 0.0722f * tk__value_at(src, px, 2);
    if (invert) h = 1.0f - h;
    nbad += !isfinite(h);
    dst[x] = h;
  }
  *bad += nbad;
}

tk_status tk_bump_height(const tk_ctx *ctx, const tk_image *src, const tk_bump_opts *opts_in, tk_image *out) {
  if (!out) return TK_ERR_INVALID_ARG;
  memset(out, 0, sizeof *out);
  tk_bump_opts o;
  int ch;
  tk_status s = tk__bump_opts(ctx, "bump", opts_in, &o);
  if (s) return s;
  if (!src || tk_image_validate(src)) return tk__fail(ctx, TK_ERR_INVALID_ARG, "bump: not a valid image");
  if ((s = height_channel(ctx, src, o.channel, &ch))) return s;
  if ((s = tk__image_alloc(ctx, src->width, src->height, 1, TK_FORMAT_F32, 0, out))) return s;
  out->colorspace = TK_COLOR_DATA;
  out->alpha = TK_ALPHA_NONE;
  int64_t bad = 0;
#pragma omp parallel for schedule(static) reduction(+ : bad) num_threads(tk__bump_threads(ctx, src))
  for (int32_t y = 0; y < src->height; y++) height_row(src, ch, o.invert, y, tk_image_row(out, y), &bad);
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

/* A value into storage f: integers clamped to [0, 1] and rounded (half up:
 * no libm call), half and float as they are. */
static inline void store(tk_format f, void *p, size_t i, float v) {
  switch (f) {
  case TK_FORMAT_U8: {
    const float c = v > 0 ? (v < 1 ? v : 1) : 0; /* NaN to 0 */
    ((uint8_t *)p)[i] = (uint8_t)(c * 255.0f + 0.5f);
    break;
  }
  case TK_FORMAT_U16: {
    const float c = v > 0 ? (v < 1 ? v : 1) : 0;
    ((uint16_t *)p)[i] = (uint16_t)(c * 65535.0f + 0.5f);
    break;
  }
  case TK_FORMAT_F16: ((uint16_t *)p)[i] = tk_float_to_half(v); break;
  default: ((float *)p)[i] = v; break;
  }
}

/* n float values, each finite and within [-1, 2] (encoded normals), into
 * storage f as store() does each: rounded, then clamped as integers (a
 * float comparison would keep the compiler from vectorizing the loop). */
TK_INLINE void store_row_body(tk_format f, void *dst, const float *__restrict v, size_t n) {
  switch (f) {
  case TK_FORMAT_U8: {
    uint8_t *q = dst;
    for (size_t i = 0; i < n; i++) {
      const int32_t k = (int32_t)(v[i] * 255.0f + 0.5f);
      q[i] = (uint8_t)(k < 0 ? 0 : k > 255 ? 255 : k);
    }
    break;
  }
  case TK_FORMAT_U16: {
    uint16_t *q = dst;
    for (size_t i = 0; i < n; i++) {
      const int32_t k = (int32_t)(v[i] * 65535.0f + 0.5f);
      q[i] = (uint16_t)(k < 0 ? 0 : k > 65535 ? 65535 : k);
    }
    break;
  }
  case TK_FORMAT_F16:
    for (size_t i = 0; i < n; i++) ((uint16_t *)dst)[i] = tk_float_to_half(v[i]);
    break;
  default: memcpy(dst, v, n * sizeof *v); break;
  }
}
TK_SIMD_VOID(store_row, (tk_format f, void *dst, const float *v, size_t n), (f, dst, v, n))

/* What derive() makes of each texel. */
enum { MAKE_NORMALS, MAKE_SLOPES, MAKE_BUMPSLOPES };

/* A thread's window of five height rows (y - 2 .. y + 2), each with two
 * texels of border on either side (the wrap applied once, when the row is
 * read), so that the filters' inner loops need no index arithmetic. */
typedef struct window {
  float *rows[5];
  int64_t tag[5]; /* the row index (before wrapping) each slot holds */
  float *gx, *gy; /* the row's derivatives */
  float *e;       /* the row's output values in float (6 a texel at most) */
} window;

#define PAD 2

static const float *window_row(window *wd, const tk_image *src, const tk_bump_opts *o, int ch, int64_t yy) {
  const int slot = (int)(((yy % 5) + 5) % 5);
  float *r = wd->rows[slot];
  if (wd->tag[slot] != yy) {
    const int32_t w = src->width;
    int64_t ignored = 0; /* counted once, as the centre row (row_gradient) */
    height_row(src, ch, o->invert, tk_wrap_index(o->wrap_t, yy, src->height), r + PAD, &ignored);
    for (int k = 1; k <= PAD; k++) {
      r[PAD - k] = r[PAD + tk_wrap_index(o->wrap_s, -k, w)];
      r[PAD + w - 1 + k] = r[PAD + tk_wrap_index(o->wrap_s, (int64_t)w - 1 + k, w)];
    }
    wd->tag[slot] = yy;
  }
  return r + PAD;
}

/* The derivatives of a row from its window: gx along the row, gy down
 * the rows. Compiled for each instruction set (simd.h). */
TK_INLINE void gradient_body(const float *__restrict r0, const float *__restrict r1, const float *__restrict r2,
                             const float *__restrict r3, const float *__restrict r4, float *__restrict gx,
                             float *__restrict gy, int32_t w, int filter) {
  switch (filter) {
  case TK_BUMP_CENTRAL:
    for (int32_t x = 0; x < w; x++) gx[x] = (r2[x + 1] - r2[x - 1]) * 0.5f, gy[x] = (r3[x] - r1[x]) * 0.5f;
    break;
  case TK_BUMP_SOBEL:
  case TK_BUMP_SCHARR: { /* the central difference, smoothed across */
    const float side = filter == TK_BUMP_SOBEL ? 0.25f : 3.0f / 16.0f, mid = 1.0f - 2.0f * side;
    for (int32_t x = 0; x < w; x++) {
      gx[x] = 0.5f * (side * (r1[x + 1] - r1[x - 1]) + mid * (r2[x + 1] - r2[x - 1]) + side * (r3[x + 1] - r3[x - 1]));
      gy[x] = 0.5f * (side * (r3[x - 1] - r1[x - 1]) + mid * (r3[x] - r1[x]) + side * (r3[x + 1] - r1[x + 1]));
    }
    break;
  }
  default: /* fourth order: (h[-2] - 8 h[-1] + 8 h[1] - h[2]) / 12 */
    for (int32_t x = 0; x < w; x++) {
      gx[x] = ((r2[x - 2] - r2[x + 2]) + 8.0f * (r2[x + 1] - r2[x - 1])) / 12.0f;
      gy[x] = ((r0[x] - r4[x]) + 8.0f * (r3[x] - r1[x])) / 12.0f;
    }
  }
}
TK_SIMD_VOID(gradient,
             (const float *r0, const float *r1, const float *r2, const float *r3, const float *r4, float *gx,
              float *gy, int32_t w, int filter),
             (r0, r1, r2, r3, r4, gx, gy, w, filter))

/* The derivatives of row y per texel, its window's rows read as needed;
 * the non-finite heights of row y counted. */
static void row_gradient(window *wd, const tk_image *src, const tk_bump_opts *o, int ch, int32_t y, int64_t *bad) {
  const float *r0 = window_row(wd, src, o, ch, (int64_t)y - 2), *r1 = window_row(wd, src, o, ch, (int64_t)y - 1);
  const float *r2 = window_row(wd, src, o, ch, y), *r3 = window_row(wd, src, o, ch, (int64_t)y + 1);
  const float *r4 = window_row(wd, src, o, ch, (int64_t)y + 2);
  const int32_t w = src->width;
  if (src->format == TK_FORMAT_F16 || src->format == TK_FORMAT_F32) { /* integers are always finite */
    int64_t nbad = 0;
    for (int32_t x = 0; x < w; x++) nbad += !isfinite(r2[x]);
    *bad += nbad;
  }
  gradient(r0, r1, r2, r3, r4, wd->gx, wd->gy, w, (int)o->filter);
}

/* A row of normals, as float values of the encoding (n * a + b): three
 * channels, or two (XY). */
TK_INLINE void normals_row_body(const float *__restrict gx, const float *__restrict gy, float *__restrict e, int32_t w,
                            float k, float kv, float a, float b, int nc) {
  if (nc == 3) {
    for (int32_t x = 0; x < w; x++) {
      const float du = k * gx[x], dv = kv * gy[x], inv = 1.0f / sqrtf(du * du + dv * dv + 1.0f);
      e[3 * x] = -du * inv * a + b, e[3 * x + 1] = -dv * inv * a + b, e[3 * x + 2] = inv * a + b;
    }
  } else {
    for (int32_t x = 0; x < w; x++) {
      const float du = k * gx[x], dv = kv * gy[x], inv = 1.0f / sqrtf(du * du + dv * dv + 1.0f);
      e[2 * x] = -du * inv * a + b, e[2 * x + 1] = -dv * inv * a + b;
    }
  }
}
/* The same stored as 8- or 16-bit codes (n * 0.5 + 0.5, then rounded and
 * clamped as store_row does): one pass, no float row in between. Blocks of
 * 16 texels: the codes made a channel at a time (loops the compiler
 * vectorizes), then interleaved by shuffles (a stride-3 store loop it
 * would write a value at a time). */
typedef uint16_t v16u16 __attribute__((vector_size(32), aligned(2)));
typedef uint16_t v32u16 __attribute__((vector_size(64), aligned(2)));
typedef uint8_t v16u8 __attribute__((vector_size(16), aligned(1)));
typedef uint8_t v32u8 __attribute__((vector_size(32), aligned(1)));

/* The codes of one texel's channel value v (already n * 0.5 + 0.5). */
static inline int32_t code_of(float v, float top) {
  const int32_t c = (int32_t)(v * top + 0.5f);
  return c < 0 ? 0 : c > (int32_t)top ? (int32_t)top : c;
}

/* ab holds channels 0 and 1 of 16 texels, c2 channel 2: the 48 values in
 * texel order. */
#define INTERLEAVE3(ab, c2, out, V)                                                                              \
  do {                                                                                                           \
    const V o0 = __builtin_shufflevector(ab, c2, 0, 16, 32, 1, 17, 33, 2, 18, 34, 3, 19, 35, 4, 20, 36, 5);      \
    const V o1 = __builtin_shufflevector(ab, c2, 21, 37, 6, 22, 38, 7, 23, 39, 8, 24, 40, 9, 25, 41, 10, 26);    \
    const V o2 = __builtin_shufflevector(ab, c2, 42, 11, 27, 43, 12, 28, 44, 13, 29, 45, 14, 30, 46, 15, 31, 47); \
    memcpy((out), &o0, sizeof o0), memcpy((out) + 16, &o1, sizeof o1), memcpy((out) + 32, &o2, sizeof o2);      \
  } while (0)

#define NORMALS_INT(T, V, V2, top)                                                                               \
  int32_t x = 0;                                                                                                 \
  if (nc == 3)                                                                                                   \
    for (; x + 16 <= w; x += 16) {                                                                               \
      T ch[3][16], pad[16] = {0};                                                                                \
      for (int i = 0; i < 16; i++) {                                                                             \
        const float du = k * gx[x + i], dv = kv * gy[x + i], inv = 1.0f / sqrtf(du * du + dv * dv + 1.0f);       \
        ch[0][i] = (T)code_of(-du * inv * 0.5f + 0.5f, top);                                                     \
        ch[1][i] = (T)code_of(-dv * inv * 0.5f + 0.5f, top);                                                     \
        ch[2][i] = (T)code_of(inv * 0.5f + 0.5f, top);                                                           \
      }                                                                                                          \
      V2 ab, c2;                                                                                                 \
      memcpy(&ab, ch[0], 32 * sizeof(T));                                                                        \
      memcpy(&c2, ch[2], 16 * sizeof(T));                                                                        \
      memcpy((T *)&c2 + 16, pad, 16 * sizeof(T));                                                                \
      INTERLEAVE3(ab, c2, (T *)q + 3 * (size_t)x, V);                                                            \
    }                                                                                                            \
  for (; x < w; x++) {                                                                                           \
    const float du = k * gx[x], dv = kv * gy[x], inv = 1.0f / sqrtf(du * du + dv * dv + 1.0f);                   \
    ((T *)q)[nc * x] = (T)code_of(-du * inv * 0.5f + 0.5f, top);                                                 \
    ((T *)q)[nc * x + 1] = (T)code_of(-dv * inv * 0.5f + 0.5f, top);                                             \
    if (nc == 3) ((T *)q)[3 * x + 2] = (T)code_of(inv * 0.5f + 0.5f, top);                                        \
  }

TK_INLINE void normals_int_body(const float *__restrict gx, const float *__restrict gy, void *__restrict q,
                                int32_t w, float k, float kv, int nc, int sixteen) {
  if (sixteen) {
    NORMALS_INT(uint16_t, v16u16, v32u16, 65535.0f)
  } else {
    NORMALS_INT(uint8_t, v16u8, v32u8, 255.0f)
  }
}
TK_SIMD_VOID(normals_int,
             (const float *gx, const float *gy, void *q, int32_t w, float k, float kv, int nc, int sixteen),
             (gx, gy, q, w, k, kv, nc, sixteen))

TK_SIMD_VOID(normals_row,
             (const float *gx, const float *gy, float *e, int32_t w, float k, float kv, float a, float b, int nc),
             (gx, gy, e, w, k, kv, a, b, nc))

/* Normals (encoded as asked), slopes or bump slopes of a height map, a band
 * of rows per thread, each row from the thread's own window. out[0] (and
 * out[1] for bump slopes: 6 values a texel in two images of 3). */
static tk_status derive(const tk_ctx *ctx, const tk_image *src, const tk_bump_opts *opts_in, int make,
                        tk_normal_encoding enc, tk_format format, tk_image *out) {
  if (!out) return TK_ERR_INVALID_ARG;
  const int nout = make == MAKE_BUMPSLOPES ? 2 : 1;
  memset(out, 0, nout * sizeof *out);
  tk_bump_opts o;
  int ch;
  tk_status s = tk__bump_opts(ctx, "bump", opts_in, &o);
  if (s) return s;
  if (!src || tk_image_validate(src)) return tk__fail(ctx, TK_ERR_INVALID_ARG, "bump: not a valid image");
  if ((unsigned)enc > TK_NORMAL_SIGNED)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "bump: encoding %d is not an encoding", (int)enc);
  if (format < TK_FORMAT_U8 || format > TK_FORMAT_F32 || (enc == TK_NORMAL_SIGNED && format < TK_FORMAT_F16))
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "bump: format %s cannot hold this encoding", tk_format_name(format));
  if ((s = height_channel(ctx, src, o.channel, &ch))) return s;
  if (o.scale_count > 0) { /* DETAIL MIX: the plain path on the mixed height */
    tk_image mixed;
    if ((s = tk__bump_mix(ctx, src, &o, &mixed))) return s;
    tk_bump_opts plain = o;
    plain.channel = TK_BUMP_CHANNEL_AUTO, plain.invert = 0, plain.scale_count = 0;
    s = derive(ctx, &mixed, &plain, make, enc, format, out);
    tk_image_free(ctx, &mixed);
    return s;
  }
  const int nc = make == MAKE_SLOPES ? 2 : make == MAKE_BUMPSLOPES ? 3 : enc == TK_NORMAL_XY ? 2 : 3;
  for (int i = 0; i < nout; i++) {
    if ((s = tk__image_alloc(ctx, src->width, src->height, nc, format, 0, &out[i]))) {
      if (i) tk_image_free(ctx, &out[0]);
      return s;
    }
    out[i].colorspace = TK_COLOR_DATA;
    out[i].alpha = TK_ALPHA_NONE;
  }
  const int32_t w = src->width, h = src->height;
  const float range = o.height_range > 0 ? o.height_range : 1.0f;
  const float k = (float)tk__bump_scale(&o, w);
  const float kv = o.flip_y ? k : -k; /* v is up: dh/dv = -k dh/dy; flip_y: v down */
  const float a = enc == TK_NORMAL_SIGNED ? 1.0f : 0.5f, b = enc == TK_NORMAL_SIGNED ? 0.0f : 0.5f;
  int64_t bad = 0;
  int failed = 0;
#pragma omp parallel num_threads(tk__bump_threads(ctx, src)) reduction(+ : bad) reduction(| : failed)
  {
    window wd;
    const size_t row = (size_t)w + 2 * PAD;
    float *mem = tk_alloc(ctx, (5 * row + 8 * (size_t)w) * sizeof(float));
    if (!mem) failed = 1;
    for (int i = 0; i < 5; i++) wd.rows[i] = mem ? mem + i * row : NULL, wd.tag[i] = INT64_MIN;
    wd.gx = mem ? mem + 5 * row : NULL;
    wd.gy = mem ? wd.gx + w : NULL;
    wd.e = mem ? wd.gy + w : NULL;
#pragma omp for schedule(static)
    for (int32_t y = 0; y < h; y++) {
      if (!mem) continue;
      row_gradient(&wd, src, &o, ch, y, &bad);
      /* the row's values in float, then stored: two plain loops the
       * compiler vectorizes */
      float *__restrict e = wd.e;
      const float *__restrict gx = wd.gx, *__restrict gy = wd.gy;
      if (make == MAKE_SLOPES) {
        for (int32_t x = 0; x < w; x++) e[2 * x] = k * gx[x], e[2 * x + 1] = kv * gy[x];
      } else if (make == MAKE_BUMPSLOPES) { /* maketx's t runs down the rows */
        const float *hr = wd.rows[((y % 5) + 5) % 5] + PAD;
        float *e2 = e + 3 * (size_t)w;
        for (int32_t x = 0; x < w; x++) {
          const float ds = k * gx[x], dt = k * gy[x];
          e[3 * x] = range * hr[x], e[3 * x + 1] = ds, e[3 * x + 2] = dt;
          e2[3 * x] = ds * ds, e2[3 * x + 1] = dt * dt, e2[3 * x + 2] = ds * dt;
        }
        store_row(format, tk_image_row(&out[1], y), e2, (size_t)w * nc);
      } else if (enc != TK_NORMAL_SIGNED && (format == TK_FORMAT_U8 || format == TK_FORMAT_U16)) {
        normals_int(gx, gy, tk_image_row(out, y), w, k, kv, nc, format == TK_FORMAT_U16);
        continue;
      } else {
        normals_row(gx, gy, e, w, k, kv, a, b, nc);
      }
      store_row(format, tk_image_row(out, y), e, (size_t)w * nc);
    }
    tk_free(ctx, mem);
  }
  if (failed || bad) {
    for (int i = 0; i < nout; i++) tk_image_free(ctx, &out[i]);
    return failed ? TK_ERR_NO_MEMORY : tk__fail(ctx, TK_ERR_BAD_FILE, "bump: %lld NaN or infinite heights", (long long)bad);
  }
  return TK_OK;
}

tk_status tk_bump_normals(const tk_ctx *ctx, const tk_image *src, const tk_bump_opts *opts, tk_image *out) {
  return derive(ctx, src, opts, MAKE_NORMALS, TK_NORMAL_SIGNED, TK_FORMAT_F32, out);
}

tk_status tk_bump_normal_map(const tk_ctx *ctx, const tk_image *src, const tk_bump_opts *opts,
                             tk_normal_encoding encoding, tk_format format, tk_image *out) {
  return derive(ctx, src, opts, MAKE_NORMALS, encoding, format, out);
}

tk_status tk_bump_slopes(const tk_ctx *ctx, const tk_image *src, const tk_bump_opts *opts, tk_image *out) {
  return derive(ctx, src, opts, MAKE_SLOPES, TK_NORMAL_SIGNED, TK_FORMAT_F32, out);
}

tk_status tk_bump_bumpslopes(const tk_ctx *ctx, const tk_image *src, const tk_bump_opts *opts, tk_image out[2]) {
  return derive(ctx, src, opts, MAKE_BUMPSLOPES, TK_NORMAL_SIGNED, TK_FORMAT_F32, out);
}

/* ---- encodings ------------------------------------------------------------ */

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
  tk_status s = tk__image_alloc(ctx, n->width, n->height, nc, format, 0, out);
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

/* Float maps are signed when a value is negative or x and y centre on 0
 * (bump.h, tk_normals_decode); integer maps never are. */
int tk__normals_signed(const tk_image *src) {
  if (src->format != TK_FORMAT_F16 && src->format != TK_FORMAT_F32) return 0;
  const int nc = src->channels, used = nc == 2 ? 2 : 3;
  const size_t bpp = (size_t)nc * tk_format_size(src->format);
  double sum = 0;
  int64_t count = 0;
  for (int32_t y = 0; y < src->height; y++) {
    const uint8_t *row = tk_image_row(src, y);
    for (int32_t x = 0; x < src->width; x++)
      for (int c = 0; c < used; c++) {
        const float v = tk__value_at(src, row + (size_t)x * bpp, c);
        if (v < 0) return 1;
        if (c < 2) sum += v, count++;
      }
  }
  return count && sum / (double)count < 0.25;
}

/* Unit normal from its stored values v[0..2] (z unused for XY maps). */
static inline void unit_normal(float v[3], int xy) {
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
}

void tk__normals_row(const tk_image *src, int is_signed, int32_t y, float *xyz) {
  const int nc = src->channels, xy = nc == 2;
  const uint8_t *row = tk_image_row(src, y);
  if (src->format == TK_FORMAT_U16 && nc >= 3) { /* the common 16-bit map */
    for (int32_t x = 0; x < src->width; x++) {
      uint16_t q[3];
      memcpy(q, row + (size_t)x * nc * 2, sizeof q);
      float v[3] = {q[0] * (2.0f / 65535) - 1, q[1] * (2.0f / 65535) - 1, q[2] * (2.0f / 65535) - 1};
      unit_normal(v, 0);
      memcpy(xyz + 3 * (size_t)x, v, sizeof v);
    }
    return;
  }
  const size_t bpp = (size_t)nc * tk_format_size(src->format);
  for (int32_t x = 0; x < src->width; x++) {
    float v[3] = {0, 0, 0};
    for (int c = 0; c < (xy ? 2 : 3); c++) {
      const float e = tk__value_at(src, row + (size_t)x * bpp, c);
      v[c] = is_signed ? e : 2.0f * e - 1.0f;
    }
    unit_normal(v, xy);
    memcpy(xyz + 3 * (size_t)x, v, sizeof v);
  }
}

tk_status tk__normals_check(const tk_ctx *ctx, const tk_image *src) {
  if (!src || tk_image_validate(src) || src->channels < 2)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "normals: an image of 2 to 4 channels expected");
  return TK_OK;
}

tk_status tk_normals_decode(const tk_ctx *ctx, const tk_image *src, tk_image *out) {
  if (!out) return TK_ERR_INVALID_ARG;
  memset(out, 0, sizeof *out);
  tk_status s = tk__normals_check(ctx, src);
  if (s) return s;
  const int is_signed = tk__normals_signed(src);
  if ((s = tk__image_alloc(ctx, src->width, src->height, 3, TK_FORMAT_F32, 0, out))) return s;
  out->colorspace = TK_COLOR_DATA;
  out->alpha = TK_ALPHA_NONE;
#pragma omp parallel for schedule(static) num_threads(tk__bump_threads(ctx, src))
  for (int32_t y = 0; y < src->height; y++) tk__normals_row(src, is_signed, y, tk_image_row(out, y));
  return TK_OK;
}
