/* The separable passes over rows, in the working form (float, 1-4
 * channels): the vertical pass sums the rows of an output row's window
 * (vsum; vsum2 two output rows at once, vsum4 four), the horizontal pass
 * filters a row along an axis (hrow_N; the 2:1 inside by pieces split into
 * even and odd texels). Every copy, at every SIMD level, makes each value
 * as 0 + w[0] p[0] + w[1] p[1] + ... in tap order, so the bytes are the same. */
#include "mip_internal.h"

#include <math.h>

/* Outputs x0..x1-1 of a horizontal pass through the (wrapped) index table:
 * 0 + w[0] p[0] + w[1] p[1] + ... in tap order, nc channels (a constant
 * where it is inlined). */
TK_INLINE void hrow_indexed(const float *s, float *d, const tk__axis *ax, int nc, int32_t x0, int32_t x1) {
  const int taps = ax->taps;
  for (int32_t x = x0; x < x1; x++) {
    const int32_t *idx = &ax->index[(size_t)x * taps];
    const float *w = &ax->weight[(size_t)x * taps];
    float acc[4] = {0, 0, 0, 0};
    for (int t = 0; t < taps; t++)
      for (int c = 0; c < nc; c++) acc[c] += w[t] * s[(size_t)idx[t] * nc + c];
    for (int c = 0; c < nc; c++) d[(size_t)x * nc + c] = acc[c];
  }
}

/* The horizontal pass of one row, for a channel count known when compiled.
 * Outputs lo..hi-1 read their taps contiguously; the others through the
 * index table. Every output is 0 + w[0] p[0] + w[1] p[1] + ... in tap
 * order, whichever path makes it. */
#define TK_HROW_BODY(NC)                                                       \
  TK_INLINE void hrow_##NC##_body(const float *s, float *d, const tk__axis *ax) { \
    const int taps = ax->taps;                                                 \
    hrow_indexed(s, d, ax, NC, 0, ax->lo);                                     \
    for (int32_t x = ax->lo; x < ax->hi; x++) {                                \
      const float *p = s + (size_t)ax->first[x] * NC;                          \
      const float *w = &ax->weight[(size_t)x * taps];                          \
      float acc[NC] = {0};                                                     \
      for (int t = 0; t < taps; t++)                                           \
        for (int c = 0; c < NC; c++) acc[c] += w[t] * p[(size_t)t * NC + c];   \
      for (int c = 0; c < NC; c++) d[(size_t)x * NC + c] = acc[c];             \
    }                                                                          \
    hrow_indexed(s, d, ax, NC, ax->hi, ax->dst);                               \
  }
#define TK_HROW(NC)                                                            \
  TK_HROW_BODY(NC)                                                             \
  TK_SIMD_VOID(hrow_##NC, (const float *s, float *d, const tk__axis *ax), (s, d, ax))
TK_HROW(1)
TK_HROW(2)
TK_HROW_BODY(3)

/* RGBA: two outputs per 8-float vector in the contiguous part. */
TK_INLINE void hrow_4_pairs(const float *s, float *d, const tk__axis *ax) {
  const int taps = ax->taps;
  int32_t x = 0;
  for (int pass = 0; pass < 3; pass++) {
    int32_t end = pass == 0 ? ax->lo : pass == 1 ? ax->hi : ax->dst;
    if (pass == 1)
      for (; x + 8 <= end; x += 8) { /* four pairs: independent sums hide the latency */
        tk_v8f acc[4] = {{0}};
        for (int t = 0; t < taps; t++)
          for (int k = 0; k < 4; k++) {
            const int32_t xa = x + 2 * k;
            tk_v4f a = *(const tk_v4f *)(s + (size_t)(ax->first[xa] + t) * 4);
            tk_v4f b = *(const tk_v4f *)(s + (size_t)(ax->first[xa + 1] + t) * 4);
            const float wa = ax->weight[(size_t)xa * taps + t], wb = ax->weight[(size_t)(xa + 1) * taps + t];
            tk_v8f v = __builtin_shufflevector(a, b, 0, 1, 2, 3, 4, 5, 6, 7);
            tk_v8f wv = {wa, wa, wa, wa, wb, wb, wb, wb};
            acc[k] += wv * v;
          }
        for (int k = 0; k < 4; k++) *(tk_v8f *)(d + (size_t)(x + 2 * k) * 4) = acc[k];
      }
    if (pass == 1)
      for (; x + 2 <= end; x += 2) {
        const float *p0 = s + (size_t)ax->first[x] * 4, *p1 = s + (size_t)ax->first[x + 1] * 4;
        const float *w0 = &ax->weight[(size_t)x * taps], *w1 = w0 + taps;
        tk_v8f acc = {0, 0, 0, 0, 0, 0, 0, 0};
        for (int t = 0; t < taps; t++) {
          tk_v4f a = *(const tk_v4f *)(p0 + 4 * t), b = *(const tk_v4f *)(p1 + 4 * t);
          tk_v8f v = __builtin_shufflevector(a, b, 0, 1, 2, 3, 4, 5, 6, 7);
          tk_v8f wv = {w0[t], w0[t], w0[t], w0[t], w1[t], w1[t], w1[t], w1[t]};
          acc += wv * v;
        }
        *(tk_v8f *)(d + (size_t)x * 4) = acc;
      }
    hrow_indexed(s, d, ax, 4, x, end);
    x = end;
  }
}

/* The 2:1 horizontal pass of outputs whose weights are shared, by
 * pieces of HP outputs: the piece's texels split into the even and the odd
 * ones (4 channels each), so that tap t of four consecutive outputs is one
 * contiguous 16-float load (even taps from the even texels, odd taps from
 * the odd); output j = 0 + w[0] p[2j] + w[1] p[2j + 1] + ... per channel, as
 * hrow_4's and hrow_3's sums. Nothing past the piece's last texel is read. */
enum { HP = 128, HP_TAPS = 64 }; /* outputs a piece; taps at most (callers check) */

/* Texels 0..n-1 of 4 channels at q into ev (the even ones) and od; by
 * 16-float vectors (split_4) or 8-float ones (split_4_v8). */
TK_INLINE void split_4_tail(const float *q, int32_t n, float *ev, float *od, int32_t i) {
  for (; 2 * i < n; i++) {
    memcpy(ev + 4 * i, q + 8 * i, 4 * sizeof(float));
    if (2 * i + 1 < n) memcpy(od + 4 * i, q + 8 * i + 4, 4 * sizeof(float));
  }
}
TK_INLINE void split_4(const float *q, int32_t n, float *ev, float *od) {
  int32_t i = 0;
  for (; 2 * i + 8 <= n; i += 4) {
    const tk_v16f a = *(const tk_v16f *)(q + 8 * i), b = *(const tk_v16f *)(q + 8 * i + 16);
    *(tk_v16f *)(ev + 4 * i) = __builtin_shufflevector(a, b, 0, 1, 2, 3, 8, 9, 10, 11, 16, 17, 18, 19, 24, 25, 26, 27);
    *(tk_v16f *)(od + 4 * i) = __builtin_shufflevector(a, b, 4, 5, 6, 7, 12, 13, 14, 15, 20, 21, 22, 23, 28, 29, 30, 31);
  }
  split_4_tail(q, n, ev, od, i);
}
TK_INLINE void split_4_v8(const float *q, int32_t n, float *ev, float *od) {
  int32_t i = 0;
  for (; 2 * i + 4 <= n; i += 2) {
    const tk_v8f a = *(const tk_v8f *)(q + 8 * i), b = *(const tk_v8f *)(q + 8 * i + 8);
    *(tk_v8f *)(ev + 4 * i) = __builtin_shufflevector(a, b, 0, 1, 2, 3, 8, 9, 10, 11);
    *(tk_v8f *)(od + 4 * i) = __builtin_shufflevector(a, b, 4, 5, 6, 7, 12, 13, 14, 15);
  }
  split_4_tail(q, n, ev, od, i);
}

/* The same from texels of 3 channels, widened to 4 (the fourth 0). */
TK_INLINE void split_3(const float *q, int32_t n, float *ev, float *od) {
  const tk_v16i keep = {-1, -1, -1, 0, -1, -1, -1, 0, -1, -1, -1, 0, -1, -1, -1, 0};
  int32_t i = 0;
  for (; 2 * i + 16 <= n; i += 8) { /* 16 texels: 3 loads, 2 even and 2 odd vectors */
    const tk_v16f a = *(const tk_v16f *)(q + 6 * i), b = *(const tk_v16f *)(q + 6 * i + 16),
                  c = *(const tk_v16f *)(q + 6 * i + 32);
    const tk_v16f e0 = __builtin_shufflevector(a, b, 0, 1, 2, 0, 6, 7, 8, 0, 12, 13, 14, 0, 18, 19, 20, 0);
    const tk_v16f o0 = __builtin_shufflevector(a, b, 3, 4, 5, 0, 9, 10, 11, 0, 15, 16, 17, 0, 21, 22, 23, 0);
    const tk_v16f e1 = __builtin_shufflevector(b, c, 8, 9, 10, 0, 14, 15, 16, 0, 20, 21, 22, 0, 26, 27, 28, 0);
    const tk_v16f o1 = __builtin_shufflevector(b, c, 11, 12, 13, 0, 17, 18, 19, 0, 23, 24, 25, 0, 29, 30, 31, 0);
    *(tk_v16i *)(ev + 4 * i) = (tk_v16i)e0 & keep, *(tk_v16i *)(od + 4 * i) = (tk_v16i)o0 & keep;
    *(tk_v16i *)(ev + 4 * i + 16) = (tk_v16i)e1 & keep, *(tk_v16i *)(od + 4 * i + 16) = (tk_v16i)o1 & keep;
  }
  for (; i < n; i++) { /* texel i of the rest: even or odd */
    if (2 * i >= n) break;
    for (int c = 0; c < 3; c++) ev[4 * i + c] = q[6 * i + c];
    ev[4 * i + 3] = 0;
    if (2 * i + 1 < n) {
      for (int c = 0; c < 3; c++) od[4 * i + c] = q[6 * i + 3 + c];
      od[4 * i + 3] = 0;
    }
  }
}

/* m outputs of 4 channels into d from a piece's even and odd texels, by
 * vectors VT of VN floats (VN / 4 outputs): hrow_split (16) and
 * hrow_split_v8 (8). */
#define TK_HROW_SPLIT(NAME, VT, VN)                                            \
  TK_INLINE void NAME(const float *ev, const float *od, const float *w, int taps, float *d, int32_t m) { \
    int32_t x = 0;                                                             \
    for (; x + VN <= m; x += VN) { /* taps in pairs: an even one, an odd one */ \
      VT acc[4] = {{0}};                                                       \
      const float *e = ev + 4 * x, *o = od + 4 * x;                            \
      int t = 0;                                                               \
      for (; t + 2 <= taps; t += 2, e += 4, o += 4) {                          \
        const float w0 = w[t], w1 = w[t + 1];                                  \
        for (int k = 0; k < 4; k++) acc[k] += w0 * *(const VT *)(e + VN * k);  \
        for (int k = 0; k < 4; k++) acc[k] += w1 * *(const VT *)(o + VN * k);  \
      }                                                                        \
      if (t < taps)                                                            \
        for (int k = 0; k < 4; k++) acc[k] += w[t] * *(const VT *)(e + VN * k); \
      for (int k = 0; k < 4; k++) *(VT *)(d + 4 * x + VN * k) = acc[k];        \
    }                                                                          \
    for (; x + VN / 4 <= m; x += VN / 4) {                                     \
      VT acc = {0};                                                            \
      for (int t = 0; t < taps; t++) acc += w[t] * *(const VT *)((t & 1 ? od : ev) + 4 * (x + (t >> 1))); \
      *(VT *)(d + 4 * x) = acc;                                                \
    }                                                                          \
    for (; x < m; x++) {                                                       \
      float acc[4] = {0, 0, 0, 0};                                             \
      for (int t = 0; t < taps; t++)                                           \
        for (int c = 0; c < 4; c++) acc[c] += w[t] * (t & 1 ? od : ev)[4 * (x + (t >> 1)) + c]; \
      for (int c = 0; c < 4; c++) d[4 * x + c] = acc[c];                       \
    }                                                                          \
  }
TK_HROW_SPLIT(hrow_split, tk_v16f, 16)
TK_HROW_SPLIT(hrow_split_v8, tk_v8f, 8)

/* RGBA: inside a 2:1 axis whose outputs share their weights, by pieces split
 * into even and odd texels (8-float vectors for the baseline and AVX2, 16
 * for AVX-512); otherwise two outputs a vector (hrow_4_pairs). */
#define TK_HROW4_BODY(NAME, SPLIT, HSPLIT)                                     \
  TK_INLINE void NAME(const float *s, float *d, const tk__axis *ax) {         \
    if (!ax->uniform2 || ax->taps > HP_TAPS) {                                 \
      hrow_4_pairs(s, d, ax);                                                  \
      return;                                                                  \
    }                                                                          \
    const int taps = ax->taps;                                                 \
    const int32_t lo = ax->lo, hi = ax->hi;                                    \
    hrow_indexed(s, d, ax, 4, 0, lo);                                          \
    hrow_indexed(s, d, ax, 4, hi, ax->dst);                                    \
    float ev[(HP + HP_TAPS / 2) * 4], od[(HP + HP_TAPS / 2) * 4];              \
    const float *w = &ax->weight[(size_t)lo * taps], *p = s + (size_t)ax->first[lo] * 4; \
    for (int32_t x0 = 0; x0 < hi - lo; x0 += HP) {                             \
      const int32_t m = hi - lo - x0 < HP ? hi - lo - x0 : HP;                 \
      SPLIT(p + (size_t)x0 * 8, 2 * (m - 1) + taps, ev, od);                   \
      HSPLIT(ev, od, w, taps, d + (size_t)(lo + x0) * 4, m);                   \
    }                                                                          \
  }
TK_HROW4_BODY(hrow_4_body, split_4_v8, hrow_split_v8)
TK_HROW4_BODY(hrow_4_wide_body, split_4, hrow_split)
TK_SIMD_VOID3(hrow_4, hrow_4_wide, (const float *s, float *d, const tk__axis *ax), (s, d, ax))

/* RGB on AVX-512, the same: the pieces widened to four channels as they are
 * split, and the outputs' three channels kept; the same sums as hrow_3's. */
TK_INLINE void hrow_3_wide_body(const float *s, float *d, const tk__axis *ax) {
  const int taps = ax->taps;
  if (!ax->uniform2 || taps > HP_TAPS) {
    hrow_3_body(s, d, ax);
    return;
  }
  const int32_t lo = ax->lo, hi = ax->hi;
  hrow_indexed(s, d, ax, 3, 0, lo);
  hrow_indexed(s, d, ax, 3, hi, ax->dst);
  float ev[(HP + HP_TAPS / 2) * 4], od[(HP + HP_TAPS / 2) * 4], out[HP * 4];
  const float *w = &ax->weight[(size_t)lo * taps], *p = s + (size_t)ax->first[lo] * 3;
  for (int32_t x0 = 0; x0 < hi - lo; x0 += HP) {
    const int32_t m = hi - lo - x0 < HP ? hi - lo - x0 : HP;
    split_3(p + (size_t)x0 * 6, 2 * (m - 1) + taps, ev, od);
    hrow_split(ev, od, w, taps, out, m);
    float *dx = d + (size_t)(lo + x0) * 3;
    int32_t i = 0;
    for (; i + 16 <= m; i += 16) { /* 16 outputs: 4 vectors of RGBA to 3 of RGB */
      const tk_v16f q0 = *(const tk_v16f *)(out + 4 * i), q1 = *(const tk_v16f *)(out + 4 * i + 16),
                    q2 = *(const tk_v16f *)(out + 4 * i + 32), q3 = *(const tk_v16f *)(out + 4 * i + 48);
      *(tk_v16f *)(dx + 3 * i) = __builtin_shufflevector(q0, q1, 0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14, 16, 17, 18, 20);
      *(tk_v16f *)(dx + 3 * i + 16) =
          __builtin_shufflevector(q1, q2, 5, 6, 8, 9, 10, 12, 13, 14, 16, 17, 18, 20, 21, 22, 24, 25);
      *(tk_v16f *)(dx + 3 * i + 32) =
          __builtin_shufflevector(q2, q3, 10, 12, 13, 14, 16, 17, 18, 20, 21, 22, 24, 25, 26, 28, 29, 30);
    }
    for (; i < m; i++) dx[3 * i] = out[4 * i], dx[3 * i + 1] = out[4 * i + 1], dx[3 * i + 2] = out[4 * i + 2];
  }
}
TK_SIMD_VOID3(hrow_3, hrow_3_wide, (const float *s, float *d, const tk__axis *ax), (s, d, ax))

static void hrow_minmax(const float *s, float *d, const tk__axis *ax, int nc, int minmax) {
  const int taps = ax->taps;
  for (int32_t x = 0; x < ax->dst; x++) {
    const int32_t *idx = &ax->index[(size_t)x * taps];
    const float *w = &ax->weight[(size_t)x * taps];
    float acc[4] = {0, 0, 0, 0};
    int first = 1;
    for (int t = 0; t < taps; t++) {
      if (w[t] == 0) continue;
      const float *p = s + (size_t)idx[t] * nc;
      for (int c = 0; c < nc; c++)
        acc[c] = first ? p[c] : minmax < 0 ? fminf(acc[c], p[c]) : fmaxf(acc[c], p[c]);
      first = 0;
    }
    for (int c = 0; c < nc; c++) d[(size_t)x * nc + c] = acc[c];
  }
}

/* The vertical pass: d = 0 + w[0] rows[0] + w[1] rows[1] + ..., n values,
 * in vectors VT of W floats: eight independent sums at a time hide the adds'
 * latency (each value's own sum stays in tap order), then one vector, then
 * single values. The caller leaves out taps of weight 0. */
#define TK_VSUM_BODY(NAME, VT, W)                                              \
  TK_INLINE void NAME##_body(const float *const *rows, const float *w, int taps, size_t n, float *d) { \
    size_t i = 0;                                                              \
    for (; i + 8 * W <= n; i += 8 * W) {                                       \
      VT a[8] = {{0}};                                                         \
      for (int t = 0; t < taps; t++)                                           \
        for (int k = 0; k < 8; k++) a[k] += w[t] * *(const VT *)(rows[t] + i + W * k); \
      for (int k = 0; k < 8; k++) *(VT *)(d + i + W * k) = a[k];               \
    }                                                                          \
    for (; i + W <= n; i += W) {                                               \
      VT a = {0};                                                              \
      for (int t = 0; t < taps; t++) a += w[t] * *(const VT *)(rows[t] + i);   \
      *(VT *)(d + i) = a;                                                      \
    }                                                                          \
    for (; i < n; i++) {                                                       \
      float a = 0;                                                             \
      for (int t = 0; t < taps; t++) a += w[t] * rows[t][i];                   \
      d[i] = a;                                                                \
    }                                                                          \
  }
TK_VSUM_BODY(vsum, tk_v8f, 8)
TK_VSUM_BODY(vsum_wide, tk_v16f, 16) /* AVX-512 */
TK_SIMD_VOID3(vsum, vsum_wide, (const float *const *rows, const float *w, int taps, size_t n, float *d),
              (rows, w, taps, n, d))

/* Two vertical sums at once (two output rows whose windows overlap): each
 * chunk of the shared rows comes from the second-level cache once for both;
 * every value is the same sum, in the same order, as vsum's. Four sums per
 * row at a time, then one, then single values. */
#define TK_VSUM2_BODY(NAME, VT, W)                                             \
  TK_INLINE void NAME##_body(const float *const *ra, const float *wa, int na, const float *const *rb, \
                             const float *wb, int nb, size_t n, float *da, float *db) { \
    size_t i = 0;                                                              \
    for (; i + 4 * W <= n; i += 4 * W) {                                       \
      VT a[4] = {{0}}, b[4] = {{0}};                                           \
      for (int t = 0; t < na; t++)                                             \
        for (int k = 0; k < 4; k++) a[k] += wa[t] * *(const VT *)(ra[t] + i + W * k); \
      for (int t = 0; t < nb; t++)                                             \
        for (int k = 0; k < 4; k++) b[k] += wb[t] * *(const VT *)(rb[t] + i + W * k); \
      for (int k = 0; k < 4; k++) *(VT *)(da + i + W * k) = a[k], *(VT *)(db + i + W * k) = b[k]; \
    }                                                                          \
    for (; i + W <= n; i += W) {                                               \
      VT a = {0}, b = {0};                                                     \
      for (int t = 0; t < na; t++) a += wa[t] * *(const VT *)(ra[t] + i);      \
      for (int t = 0; t < nb; t++) b += wb[t] * *(const VT *)(rb[t] + i);      \
      *(VT *)(da + i) = a, *(VT *)(db + i) = b;                                \
    }                                                                          \
    for (; i < n; i++) {                                                       \
      float a = 0, b = 0;                                                      \
      for (int t = 0; t < na; t++) a += wa[t] * ra[t][i];                      \
      for (int t = 0; t < nb; t++) b += wb[t] * rb[t][i];                      \
      da[i] = a, db[i] = b;                                                    \
    }                                                                          \
  }
TK_VSUM2_BODY(vsum2, tk_v8f, 8)
TK_VSUM2_BODY(vsum2_wide, tk_v16f, 16) /* AVX-512 */
TK_SIMD_VOID3(vsum2, vsum2_wide,
              (const float *const *ra, const float *wa, int na, const float *const *rb, const float *wb, int nb,
               size_t n, float *da, float *db),
              (ra, wa, na, rb, wb, nb, n, da, db))

/* Four vertical sums at once, of four output rows whose windows step by two
 * rows through rows[] with the same weights (output o: rows[2o + t] for
 * t < taps, 2:1 inside the image): each chunk of a row is loaded once for
 * all the outputs whose windows hold it. Every value is the same sum, in the
 * same order, as vsum's. V vectors per output and chunk. */
#define TK_VSUM4_BODY(NAME, VT, W, V)                                          \
  TK_INLINE void NAME##_body(const float *const *rows, const float *w, int taps, size_t n, float *const *d) { \
    size_t i = 0;                                                              \
    for (; i + V * W <= n; i += V * W) {                                       \
      VT a[4][V] = {{{0}}};                                                    \
      for (int p = 0; p < taps + 6; p++) {                                     \
        VT x[V];                                                               \
        for (int v = 0; v < V; v++) x[v] = *(const VT *)(rows[p] + i + W * v); \
        _Pragma("GCC unroll 4") for (int o = 0; o < 4; o++) {                  \
          const int t = p - 2 * o;                                             \
          if (t >= 0 && t < taps)                                              \
            for (int v = 0; v < V; v++) a[o][v] += w[t] * x[v];                \
        }                                                                      \
      }                                                                        \
      for (int o = 0; o < 4; o++)                                              \
        for (int v = 0; v < V; v++) *(VT *)(d[o] + i + W * v) = a[o][v];      \
    }                                                                          \
    for (; i + W <= n; i += W)                                                 \
      for (int o = 0; o < 4; o++) {                                            \
        VT a = {0};                                                            \
        for (int t = 0; t < taps; t++) a += w[t] * *(const VT *)(rows[2 * o + t] + i); \
        *(VT *)(d[o] + i) = a;                                                 \
      }                                                                        \
    for (; i < n; i++)                                                         \
      for (int o = 0; o < 4; o++) {                                            \
        float a = 0;                                                           \
        for (int t = 0; t < taps; t++) a += w[t] * rows[2 * o + t][i];         \
        d[o][i] = a;                                                           \
      }                                                                        \
  }
TK_VSUM4_BODY(vsum4, tk_v8f, 8, 2)
TK_VSUM4_BODY(vsum4_wide, tk_v16f, 16, 4) /* AVX-512: 16 sums in registers */
TK_SIMD_VOID3(vsum4, vsum4_wide, (const float *const *rows, const float *w, int taps, size_t n, float *const *d),
              (rows, w, taps, n, d))

void tk__vrow(const float *const *rows, const float *w, int taps, size_t n, float *d, int minmax) {
  if (!taps) {
    memset(d, 0, n * sizeof(float));
  } else if (!minmax) {
    vsum(rows, w, taps, n, d);
  } else {
    for (size_t i = 0; i < n; i++) {
      float v = rows[0][i];
      for (int t = 1; t < taps; t++) v = minmax < 0 ? fminf(v, rows[t][i]) : fmaxf(v, rows[t][i]);
      d[i] = v;
    }
  }
}


void tk__vsum2(const float *const *ra, const float *wa, int na, const float *const *rb, const float *wb, int nb,
               size_t n, float *da, float *db) {
  vsum2(ra, wa, na, rb, wb, nb, n, da, db);
}

void tk__vsum4(const float *const *rows, const float *w, int taps, size_t n, float *const *d) {
  vsum4(rows, w, taps, n, d);
}

void tk__hrow(const float *s, float *d, const tk__axis *ax, int nc, int minmax) {
  if (minmax) hrow_minmax(s, d, ax, nc, minmax);
  else if (nc == 1) hrow_1(s, d, ax);
  else if (nc == 2) hrow_2(s, d, ax);
  else if (nc == 3) hrow_3(s, d, ax);
  else hrow_4(s, d, ax);
}
