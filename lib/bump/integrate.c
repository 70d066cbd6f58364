/* Normals back to height (bump.h, INTEGRATION): the least-squares height
 * of a gradient field, solved in the Fourier domain (Frankot and
 * Chellappa), with the transfer function of the derivative filter the
 * normals are read with, so that a map made by tk_bump_normals comes back
 * as its height. KissFFT (BSD) does the transforms, a row or a column at a
 * time, rows and columns split across threads. */
#include "bump_internal.h"

#include <kiss_fft.h>
#include <math.h>
#include <string.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* The 2-D transform of data (rows of w complex values, h rows) in place:
 * every row, then every column, through a scratch line per thread. */
static tk_status fft2(const tk_ctx *ctx, kiss_fft_cpx *data, int32_t w, int32_t h, int inverse, int threads) {
  kiss_fft_cfg cw = kiss_fft_alloc(w, inverse, NULL, NULL), ch = kiss_fft_alloc(h, inverse, NULL, NULL);
  tk_status st = cw && ch ? TK_OK : tk__fail(ctx, TK_ERR_NO_MEMORY, "integrate: FFT plans of %d and %d", (int)w, (int)h);
  const int32_t longest = w > h ? w : h;
  int failed = 0;
  if (!st) {
#pragma omp parallel num_threads(threads) reduction(| : failed)
    {
      kiss_fft_cpx *a = tk_alloc(ctx, 2 * (size_t)longest * sizeof *a), *b = a ? a + longest : NULL;
      if (!a) failed = 1;
#pragma omp for schedule(static)
      for (int32_t y = 0; y < h; y++) {
        if (!a) continue;
        kiss_fft(cw, data + (size_t)y * w, a);
        memcpy(data + (size_t)y * w, a, (size_t)w * sizeof *a);
      }
#pragma omp for schedule(static)
      for (int32_t x = 0; x < w; x++) {
        if (!a) continue;
        for (int32_t y = 0; y < h; y++) a[y] = data[(size_t)y * w + x];
        kiss_fft(ch, a, b);
        for (int32_t y = 0; y < h; y++) data[(size_t)y * w + x] = b[y];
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
 * derivative along x (swap the arguments for y). */
static double transfer(tk_bump_filter f, double along, double across) {
  switch (f) {
  case TK_BUMP_CENTRAL: return sin(along);
  case TK_BUMP_SOBEL: return sin(along) * (1.0 + cos(across)) * 0.5;
  case TK_BUMP_SCHARR: return sin(along) * (10.0 + 6.0 * cos(across)) / 16.0;
  default: return (8.0 * sin(along) - sin(2.0 * along)) / 6.0;
  }
}

tk_status tk_bump_integrate(const tk_ctx *ctx, const tk_image *normals, const tk_bump_opts *opts_in, tk_image *out) {
  if (!out) return TK_ERR_INVALID_ARG;
  memset(out, 0, sizeof *out);
  tk_bump_opts o;
  tk_status s = tk__bump_opts(ctx, "integrate", opts_in, &o);
  if (s) return s;
  tk_image n;
  if ((s = tk_normals_decode(ctx, normals, &n))) return s;
  const int32_t w = n.width, h = n.height;
  const int periodic = o.wrap_s == TK_WRAP_REPEAT && o.wrap_t == TK_WRAP_REPEAT;
  const int32_t ew = periodic ? w : 2 * w, eh = periodic ? h : 2 * h; /* mirrored: Neumann */
  int overflow = 0;
  const uint64_t bytes = tk__mul_u64((uint64_t)ew * (uint64_t)eh, sizeof(kiss_fft_cpx), &overflow);
  kiss_fft_cpx *d = overflow ? NULL : tk_alloc(ctx, (size_t)bytes);
  if (!d) {
    tk_image_free(ctx, &n);
    return overflow ? tk__fail(ctx, TK_ERR_TOO_LARGE, "integrate: %dx%d is too large", (int)w, (int)h)
                    : TK_ERR_NO_MEMORY;
  }
  const int threads = tk__bump_threads(ctx, &n);
  /* slopes per texel, x along the rows and y down them: c = gx + i gy */
  const double k = tk__bump_scale(&o, w), ysign = o.flip_y ? 1.0 : -1.0;
#pragma omp parallel for schedule(static) num_threads(threads)
  for (int32_t y = 0; y < eh; y++) {
    const int32_t sy = y < h ? y : 2 * h - 1 - y;
    const float *row = tk_image_row(&n, sy);
    for (int32_t x = 0; x < ew; x++) {
      const int32_t sx = x < w ? x : 2 * w - 1 - x;
      const float *p = row + 3 * (size_t)sx;
      const double nz = p[2] > 0.01f ? p[2] : 0.01; /* at most slope 100 */
      const double gx = -p[0] / nz / k, gy = ysign * (-p[1] / nz) / k;
      d[(size_t)y * ew + x].r = (float)(x < w ? gx : -gx);
      d[(size_t)y * ew + x].i = (float)(y < h ? gy : -gy);
    }
  }
  tk_image_free(ctx, &n);
  if ((s = fft2(ctx, d, ew, eh, 0, threads))) {
    tk_free(ctx, d);
    return s;
  }
  /* each frequency with its mirror -k: the spectra of gx and gy apart, then
   * H = conj(Dx) Gx + conj(Dy) Gy over |Dx|^2 + |Dy|^2 */
  const tk_bump_filter f = o.filter;
#pragma omp parallel for schedule(dynamic, 16) num_threads(threads)
  for (int32_t ky = 0; ky < eh; ky++) {
    const int32_t my = (eh - ky) % eh;
    for (int32_t kx = 0; kx < ew; kx++) {
      const int32_t mx = (ew - kx) % ew;
      const size_t i = (size_t)ky * ew + kx, m = (size_t)my * ew + mx;
      if (m < i) continue; /* done with its mirror */
      const double cr = d[i].r, ci = d[i].i, mr = d[m].r, mi = d[m].i;
      /* Gx(k) = (C(k) + conj C(-k)) / 2, Gy(k) = (C(k) - conj C(-k)) / 2i */
      const double gxr = 0.5 * (cr + mr), gxi = 0.5 * (ci - mi);
      const double gyr = 0.5 * (ci + mi), gyi = -0.5 * (cr - mr);
      const double wx = 2.0 * M_PI * (kx <= ew / 2 ? kx : kx - ew) / ew;
      const double wy = 2.0 * M_PI * (ky <= eh / 2 ? ky : ky - eh) / eh;
      const double ax = transfer(f, wx, wy), ay = transfer(f, wy, wx), den = ax * ax + ay * ay;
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
  if ((s = fft2(ctx, d, ew, eh, 1, threads)) || (s = tk__image_alloc(ctx, out, w, h, 1, TK_FORMAT_F32, 0))) {
    tk_free(ctx, d);
    return s;
  }
  out->colorspace = TK_COLOR_DATA;
  out->alpha = TK_ALPHA_NONE;
  const float scale = 1.0f / ((float)ew * (float)eh);
  float lo = INFINITY;
  for (int32_t y = 0; y < h; y++) {
    float *row = tk_image_row(out, y);
    for (int32_t x = 0; x < w; x++) {
      row[x] = d[(size_t)y * ew + x].r * scale;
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
