/* Real cosine and sine transforms of an image, for the mirrored (Neumann)
 * integration (integrate.c): the FFT of a map mirrored to twice its size
 * in each axis, computed on the map itself (a quarter of the data).
 *
 * DCT-II of a line of n values, unnormalized:
 *   C[k] = sum_x f[x] cos(pi k (x + 1/2) / n),   k = 0 .. n-1
 * its exact inverse (tk__dct2d with TK__DCT_INVERSE), and DST-II as
 *   S[k] = sum_x f[x] sin(pi k (x + 1/2) / n),   k = 0 .. n-1 (S[0] = 0),
 * which is the DCT-II of (-1)^x f read backwards: S[k] = C'[n - k].
 * Each line by one complex FFT of length n (Makhoul 1980: the even samples
 * forward, the odd ones backward, then a twiddle), two real lines at a time
 * as the real and imaginary parts of one complex line. KissFFT (BSD). */
#include "bump_internal.h"

#include <kiss_fft.h>
#include <math.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

typedef struct dct_plan {
  int32_t n;
  kiss_fft_cfg fft;     /* forward or inverse, as the plan's kind */
  double *c, *s;        /* cos, sin of pi k / 2n */
} dct_plan;

static void plan_free(const tk_ctx *ctx, dct_plan *p) {
  kiss_fft_free(p->fft);
  tk_free(ctx, p->c);
}

static int plan_make(const tk_ctx *ctx, dct_plan *p, int32_t n, int inverse) {
  p->n = n;
  p->fft = kiss_fft_alloc(n, inverse, NULL, NULL);
  p->c = tk_alloc(ctx, 2 * (size_t)n * sizeof(double));
  if (!p->fft || !p->c) return plan_free(ctx, p), 1;
  p->s = p->c + n;
  for (int32_t k = 0; k < n; k++) p->c[k] = cos(M_PI * k / (2.0 * n)), p->s[k] = sin(M_PI * k / (2.0 * n));
  return 0;
}

/* Where sample x of a line goes in Makhoul's order. */
static inline int32_t slot(int32_t x, int32_t n) { return x & 1 ? n - 1 - x / 2 : x / 2; }

/* Lines a and b (n values each, b may equal a's partner or be NULL: zeros)
 * transformed in place by kind; z holds 2n complex values of scratch. */
static void lines(const dct_plan *p, tk__dct_kind kind, float *a, float *b, kiss_fft_cpx *z) {
  const int32_t n = p->n;
  kiss_fft_cpx *zz = z + n;
  if (kind == TK__DCT_INVERSE) {
    /* V[k] = e^{i pi k / 2n} (C[k] - i C[n-k]), C[n] = 0; z = Va + i Vb */
    for (int32_t k = 0; k < n; k++) {
      const double ar = a[k], am = k ? a[n - k] : 0, br = b ? b[k] : 0, bm = b && k ? b[n - k] : 0;
      const double c = p->c[k], s = p->s[k];
      const double var = c * ar + s * am, vai = s * ar - c * am, vbr = c * br + s * bm, vbi = s * br - c * bm;
      z[k].r = (float)(var - vbi), z[k].i = (float)(vai + vbr);
    }
    kiss_fft(p->fft, z, zz);
    const float inv = 1.0f / (float)n;
    for (int32_t x = 0; x < n; x++) {
      const kiss_fft_cpx v = zz[slot(x, n)];
      a[x] = v.r * inv;
      if (b) b[x] = v.i * inv;
    }
    return;
  }
  const int sine = kind == TK__DCT_SINE;
  for (int32_t x = 0; x < n; x++) {
    const float sg = sine && (x & 1) ? -1.0f : 1.0f;
    z[slot(x, n)].r = sg * a[x], z[slot(x, n)].i = b ? sg * b[x] : 0.0f;
  }
  kiss_fft(p->fft, z, zz);
  /* the two real lines' spectra apart, then C[k] = Re(e^{-i pi k / 2n} V[k]) */
  for (int32_t k = 0; k < n; k++) {
    const kiss_fft_cpx zk = zz[k], zm = zz[k ? n - k : 0];
    const double c = p->c[k], s = p->s[k];
    const double ca = 0.5 * (c * (zk.r + zm.r) + s * (zk.i - zm.i));
    const double cb = 0.5 * (c * (zk.i + zm.i) - s * (zk.r - zm.r));
    /* a sine transform reads the cosine one backwards: S[k] = C[n - k] */
    const int32_t to = sine ? (k ? n - k : -1) : k;
    if (to < 0) continue;
    z[to].r = (float)ca, z[to].i = (float)cb;
  }
  if (sine) z[0].r = z[0].i = 0.0f;
  for (int32_t k = 0; k < n; k++) {
    a[k] = z[k].r;
    if (b) b[k] = z[k].i;
  }
}

#define COLS 8 /* columns gathered at a time: one cache line of each row */

tk_status tk__dct2d(const tk_ctx *ctx, float *data, int32_t w, int32_t h, tk__dct_kind along_x, tk__dct_kind along_y,
                    int threads) {
  dct_plan px = {0}, py = {0};
  if (plan_make(ctx, &px, w, along_x == TK__DCT_INVERSE)) return TK_ERR_NO_MEMORY;
  if (plan_make(ctx, &py, h, along_y == TK__DCT_INVERSE)) return plan_free(ctx, &px), TK_ERR_NO_MEMORY;
  const int32_t longest = w > h ? w : h;
  int failed = 0;
#pragma omp parallel num_threads(threads) reduction(| : failed)
  {
    kiss_fft_cpx *z = tk_alloc(ctx, 2 * (size_t)longest * sizeof *z);
    float *col = tk_alloc(ctx, (size_t)COLS * h * sizeof *col);
    if (!z || !col) failed = 1;
#pragma omp for schedule(static)
    for (int32_t y = 0; y < h; y += 2)
      if (z && col)
        lines(&px, along_x, data + (size_t)y * w, y + 1 < h ? data + (size_t)(y + 1) * w : NULL, z);
#pragma omp for schedule(static)
    for (int32_t x0 = 0; x0 < w; x0 += COLS) {
      if (!z || !col) continue;
      const int32_t nc = w - x0 < COLS ? w - x0 : COLS;
      for (int32_t y = 0; y < h; y++)
        for (int32_t c = 0; c < nc; c++) col[(size_t)c * h + y] = data[(size_t)y * w + x0 + c];
      for (int32_t c = 0; c < nc; c += 2)
        lines(&py, along_y, col + (size_t)c * h, c + 1 < nc ? col + (size_t)(c + 1) * h : NULL, z);
      for (int32_t y = 0; y < h; y++)
        for (int32_t c = 0; c < nc; c++) data[(size_t)y * w + x0 + c] = col[(size_t)c * h + y];
    }
    tk_free(ctx, z);
    tk_free(ctx, col);
  }
  plan_free(ctx, &px);
  plan_free(ctx, &py);
  return failed ? tk__fail(ctx, TK_ERR_NO_MEMORY, "integrate: transform scratch of %dx%d", (int)w, (int)h) : TK_OK;
}
