/* Normals back to height (bump.h, INTEGRATION): the least-squares height
 * of a gradient field, solved in the Fourier domain (Frankot and
 * Chellappa), with the transfer function of the derivative filter the
 * normals are read with, so that a map made by tk_bump_normals comes back
 * as its height. A tiling map is solved as it is (periodic); any other is
 * solved as if mirrored to twice its size in each axis (a zero normal
 * slope across the borders: Neumann), which is the same solve written with
 * cosine and sine transforms of the map itself (dct.c). KissFFT (BSD)
 * does the transforms, a row or a column at a time, split across threads. */
#include "bump_internal.h"

#include <kiss_fft.h>
#include <math.h>
#include <string.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* The 2-D transform of data (rows of w complex values, h rows) in place:
 * every row, then the columns eight at a time (one cache line of each row
 * holds eight values: a column alone would touch a line a value), through
 * scratch lines of each thread's own. */
#define COLS 8
static tk_status fft2(const tk_ctx *ctx, kiss_fft_cpx *data, int32_t w, int32_t h, int inverse, int threads) {
  kiss_fft_cfg cw = kiss_fft_alloc(w, inverse, NULL, NULL), ch = kiss_fft_alloc(h, inverse, NULL, NULL);
  tk_status st = cw && ch ? TK_OK : tk__fail(ctx, TK_ERR_NO_MEMORY, "integrate: FFT plans of %d and %d", (int)w, (int)h);
  const int32_t longest = w > h ? w : h;
  int failed = 0;
  if (!st) {
#pragma omp parallel num_threads(threads) reduction(| : failed)
    {
      /* COLS columns of h values, and one line for the transform's output */
      kiss_fft_cpx *a = tk_alloc(ctx, ((size_t)COLS * h + (size_t)longest) * sizeof *a);
      kiss_fft_cpx *b = a ? a + (size_t)COLS * h : NULL;
      if (!a) failed = 1;
#pragma omp for schedule(static)
      for (int32_t y = 0; y < h; y++) {
        if (!a) continue;
        kiss_fft(cw, data + (size_t)y * w, b);
        memcpy(data + (size_t)y * w, b, (size_t)w * sizeof *b);
      }
#pragma omp for schedule(static)
      for (int32_t x0 = 0; x0 < w; x0 += COLS) {
        if (!a) continue;
        const int32_t nc = w - x0 < COLS ? w - x0 : COLS;
        for (int32_t y = 0; y < h; y++) {
          const kiss_fft_cpx *row = data + (size_t)y * w + x0;
          for (int32_t c = 0; c < nc; c++) a[(size_t)c * h + y] = row[c];
        }
        for (int32_t c = 0; c < nc; c++) {
          kiss_fft(ch, a + (size_t)c * h, b);
          memcpy(a + (size_t)c * h, b, (size_t)h * sizeof *b);
        }
        for (int32_t y = 0; y < h; y++) {
          kiss_fft_cpx *row = data + (size_t)y * w + x0;
          for (int32_t c = 0; c < nc; c++) row[c] = a[(size_t)c * h + y];
        }
      }
      tk_free(ctx, a);
    }
    if (failed) st = TK_ERR_NO_MEMORY;
  }
  kiss_fft_free(cw);
  kiss_fft_free(ch);
  return st;
}

/* The derivative filters as transfer functions D = i a(wx, wy) of the
 * derivative along x (swap the arguments for y), from each axis's
 * sin w, sin 2w and cos w (tables: no trigonometry per frequency). */
typedef struct axis_trig {
  double *s1, *s2, *c1;
} axis_trig;

static int trig_make(const tk_ctx *ctx, int32_t n, axis_trig *t) {
  t->s1 = tk_alloc(ctx, 3 * (size_t)n * sizeof(double));
  if (!t->s1) return 1;
  t->s2 = t->s1 + n, t->c1 = t->s2 + n;
  for (int32_t k = 0; k < n; k++) {
    const double w = 2.0 * M_PI * (k <= n / 2 ? k : k - n) / n;
    t->s1[k] = sin(w), t->s2[k] = sin(2 * w), t->c1[k] = cos(w);
  }
  return 0;
}

static double transfer(tk_bump_filter f, const axis_trig *along, int32_t ka, const axis_trig *across, int32_t kc) {
  switch (f) {
  case TK_BUMP_CENTRAL: return along->s1[ka];
  case TK_BUMP_SOBEL: return along->s1[ka] * (1.0 + across->c1[kc]) * 0.5;
  case TK_BUMP_SCHARR: return along->s1[ka] * (10.0 + 6.0 * across->c1[kc]) / 16.0;
  default: return (8.0 * along->s1[ka] - along->s2[ka]) / 6.0;
  }
}

/* The slopes of a normal map per texel, x along the rows and y down them,
 * one row at a time into gx and gy (stride 1 or 2 floats: separate arrays
 * or the real and imaginary parts of complex values). */
typedef struct slopes {
  const tk_image *normals;
  int is_signed;
  double k, ysign;
} slopes;

static void slopes_row(const slopes *sl, int32_t y, float *xyz, float *gx, float *gy, int stride) {
  tk__normals_row(sl->normals, sl->is_signed, y, xyz);
  for (int32_t x = 0; x < sl->normals->width; x++) {
    const float *p = xyz + 3 * (size_t)x;
    const double nz = p[2] > 0.01f ? p[2] : 0.01; /* at most slope 100 */
    gx[(size_t)x * stride] = (float)(-p[0] / nz / sl->k);
    gy[(size_t)x * stride] = (float)(sl->ysign * (-p[1] / nz) / sl->k);
  }
}

/* Rows [0, h) of the slopes into gx and gy (stride as slopes_row, rows
 * row_stride floats apart). */
static tk_status slopes_fill(const tk_ctx *ctx, const slopes *sl, float *gx, float *gy, int stride, size_t row_stride,
                             int threads) {
  int failed = 0;
  const int32_t w = sl->normals->width, h = sl->normals->height;
#pragma omp parallel num_threads(threads) reduction(| : failed)
  {
    float *xyz = tk_alloc(ctx, 3 * (size_t)w * sizeof(float));
    if (!xyz) failed = 1;
#pragma omp for schedule(static)
    for (int32_t y = 0; y < h; y++)
      if (xyz) slopes_row(sl, y, xyz, gx + (size_t)y * row_stride, gy + (size_t)y * row_stride, stride);
    tk_free(ctx, xyz);
  }
  return failed ? TK_ERR_NO_MEMORY : TK_OK;
}

/* Periodic: c = gx + i gy transformed at once; each frequency with its
 * mirror -k gives the spectra of gx and gy apart, then
 * H = conj(Dx) Gx + conj(Dy) Gy over |Dx|^2 + |Dy|^2; the height is the
 * real part of the inverse, into d's real parts. */
static tk_status solve_periodic(const tk_ctx *ctx, const slopes *sl, tk_bump_filter f, int threads, kiss_fft_cpx *d) {
  const int32_t w = sl->normals->width, h = sl->normals->height;
  tk_status s;
  if ((s = slopes_fill(ctx, sl, &d[0].r, &d[0].i, 2, 2 * (size_t)w, threads))) return s;
  if ((s = fft2(ctx, d, w, h, 0, threads))) return s;
  axis_trig tx, ty;
  if (trig_make(ctx, w, &tx)) return TK_ERR_NO_MEMORY;
  if (trig_make(ctx, h, &ty)) return tk_free(ctx, tx.s1), TK_ERR_NO_MEMORY;
#pragma omp parallel for schedule(dynamic, 16) num_threads(threads)
  for (int32_t ky = 0; ky < h; ky++) {
    const int32_t my = (h - ky) % h;
    for (int32_t kx = 0; kx < w; kx++) {
      const int32_t mx = (w - kx) % w;
      const size_t i = (size_t)ky * w + kx, m = (size_t)my * w + mx;
      if (m < i) continue; /* done with its mirror */
      const double cr = d[i].r, ci = d[i].i, mr = d[m].r, mi = d[m].i;
      /* Gx(k) = (C(k) + conj C(-k)) / 2, Gy(k) = (C(k) - conj C(-k)) / 2i */
      const double gxr = 0.5 * (cr + mr), gxi = 0.5 * (ci - mi);
      const double gyr = 0.5 * (ci + mi), gyi = -0.5 * (cr - mr);
      const double ax = transfer(f, &tx, kx, &ty, ky), ay = transfer(f, &ty, ky, &tx, kx), den = ax * ax + ay * ay;
      /* H = -i (ax Gx + ay Gy) / den */
      double hr = 0, hi = 0;
      if (den > 1e-12) {
        const double sr = ax * gxr + ay * gyr, si = ax * gxi + ay * gyi;
        hr = si / den, hi = -sr / den;
      }
      d[i].r = (float)hr, d[i].i = (float)hi;
      d[m].r = (float)hr, d[m].i = (float)-hi; /* H(-k) = conj H(k): a real height */
    }
  }
  tk_free(ctx, tx.s1);
  tk_free(ctx, ty.s1);
  return fft2(ctx, d, w, h, 1, threads);
}

/* Mirrored: the map mirrored to 2w x 2h has gx odd in x and even in y, gy
 * the other way round, and an even height. Its FFT at (kx, ky) is then
 * 4 E (-i) A for gx, 4 E (-i) B for gy and 4 E C for the height, with E a
 * phase, A = sine in x and cosine in y of gx, B = cosine in x and sine in y
 * of gy, C = cosine in both of the height (dct.c), so that the periodic
 * solve above at the mirrored size becomes C = -(ax A + ay B) / den, for
 * kx < w and ky < h at the mirrored size's frequencies pi k / w, pi k / h.
 * gx and gy are w x h floats each; the height ends in gx. */
static tk_status solve_mirrored(const tk_ctx *ctx, const slopes *sl, tk_bump_filter f, int threads, float *gx,
                                float *gy) {
  const int32_t w = sl->normals->width, h = sl->normals->height;
  tk_status s;
  if ((s = slopes_fill(ctx, sl, gx, gy, 1, (size_t)w, threads)) ||
      (s = tk__dct2d(ctx, gx, w, h, TK__DCT_SINE, TK__DCT_COSINE, threads)) ||
      (s = tk__dct2d(ctx, gy, w, h, TK__DCT_COSINE, TK__DCT_SINE, threads)))
    return s;
  axis_trig tx, ty;
  if (trig_make(ctx, 2 * w, &tx)) return TK_ERR_NO_MEMORY;
  if (trig_make(ctx, 2 * h, &ty)) return tk_free(ctx, tx.s1), TK_ERR_NO_MEMORY;
#pragma omp parallel for schedule(static) num_threads(threads)
  for (int32_t ky = 0; ky < h; ky++)
    for (int32_t kx = 0; kx < w; kx++) {
      const size_t i = (size_t)ky * w + kx;
      const double ax = transfer(f, &tx, kx, &ty, ky), ay = transfer(f, &ty, ky, &tx, kx), den = ax * ax + ay * ay;
      gx[i] = den > 1e-12 ? (float)(-(ax * gx[i] + ay * gy[i]) / den) : 0.0f;
    }
  tk_free(ctx, tx.s1);
  tk_free(ctx, ty.s1);
  return tk__dct2d(ctx, gx, w, h, TK__DCT_INVERSE, TK__DCT_INVERSE, threads);
}

tk_status tk_bump_integrate(const tk_ctx *ctx, const tk_image *normals, const tk_bump_opts *opts_in, tk_image *out) {
  if (!out) return TK_ERR_INVALID_ARG;
  memset(out, 0, sizeof *out);
  tk_bump_opts o;
  tk_status s = tk__bump_opts(ctx, "integrate", opts_in, &o);
  if (s) return s;
  if ((s = tk__normals_check(ctx, normals))) return s;
  const int32_t w = normals->width, h = normals->height;
  const int periodic = o.wrap_s == TK_WRAP_REPEAT && o.wrap_t == TK_WRAP_REPEAT;
  /* periodic: w x h complex values; mirrored: two planes of w x h floats */
  int overflow = 0;
  const uint64_t bytes = tk__mul_u64((uint64_t)w * (uint64_t)h, 2 * sizeof(float), &overflow);
  float *d = overflow ? NULL : tk_alloc(ctx, (size_t)bytes);
  if (!d)
    return overflow ? tk__fail(ctx, TK_ERR_TOO_LARGE, "integrate: %dx%d is too large", (int)w, (int)h)
                    : TK_ERR_NO_MEMORY;
  const int threads = tk__bump_threads(ctx, normals);
  const slopes sl = {normals, tk__normals_signed(normals), tk__bump_scale(&o, w), o.flip_y ? 1.0 : -1.0};
  s = periodic ? solve_periodic(ctx, &sl, o.filter, threads, (kiss_fft_cpx *)d)
               : solve_mirrored(ctx, &sl, o.filter, threads, d, d + (size_t)w * h);
  if (s || (s = tk__image_alloc(ctx, w, h, 1, TK_FORMAT_F32, 0, out))) {
    tk_free(ctx, d);
    return s;
  }
  out->colorspace = TK_COLOR_DATA;
  out->alpha = TK_ALPHA_NONE;
  /* the height: the real parts of the periodic inverse (unnormalized), or
   * the mirrored one's plane as it is; lowest at 0 */
  const int step = periodic ? 2 : 1;
  const float scale = periodic ? 1.0f / ((float)w * (float)h) : 1.0f;
  float lo = INFINITY;
  for (int32_t y = 0; y < h; y++) {
    float *row = tk_image_row(out, y);
    for (int32_t x = 0; x < w; x++) {
      row[x] = d[((size_t)y * w + x) * step] * scale;
      lo = row[x] < lo ? row[x] : lo;
    }
  }
  for (int32_t y = 0; y < h; y++) {
    float *row = tk_image_row(out, y);
    for (int32_t x = 0; x < w; x++) row[x] -= lo;
  }
  tk_free(ctx, d);
  return TK_OK;
}
