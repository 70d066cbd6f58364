/* What is done to a finished working row before it is stored: kernels with
 * negative lobes clamped, normals renormalized, then the row encoded to
 * the output's storage; and the same for a whole level, and kept NaNs made
 * one bit pattern. */
#include "mip_internal.h"

#include <math.h>

/* Renormalizes the xyz of n texels; a zero vector becomes +Z. */
static void renormalize_row(float *p, int32_t n, int nc) {
  for (int32_t x = 0; x < n; x++, p += nc) {
    double l = sqrt((double)p[0] * p[0] + (double)p[1] * p[1] + (double)p[2] * p[2]);
    if (l > 1e-12) p[0] = (float)(p[0] / l), p[1] = (float)(p[1] / l), p[2] = (float)(p[2] / l);
    else p[0] = 0, p[1] = 0, p[2] = 1;
  }
}

/* Every value through a per-channel [lo, hi] (NaN kept), the channel
 * pattern repeating every nc values: written as a flat loop over values so
 * that it is vectorized; RGBA by vectors of VT (VN floats: a whole number of
 * texels) with the bounds in registers. 8 floats for the baseline and AVX2
 * (GCC splits 16-float comparisons into scalar code there), 16 for AVX-512. */
#define TK_CLAMP_BODY(NAME, VT, VI, VN)                                        \
  TK_INLINE void NAME##_body(float *p, size_t nv, int nc, const float *lo, const float *hi) { \
    size_t i = 0;                                                              \
    int same = 1; /* one bound for every channel (no alpha): a flat loop */    \
    for (int c = 1; c < nc; c++) same &= lo[c] == lo[0] && hi[c] == hi[0];     \
    if (same) {                                                                \
      const float l = lo[0], h = hi[0];                                        \
      for (; i < nv; i++) {                                                    \
        float v = p[i];                                                        \
        v = v < l ? l : v;                                                     \
        p[i] = v > h ? h : v;                                                  \
      }                                                                        \
      return;                                                                  \
    }                                                                          \
    if (nc == 4) { /* the common case */                                       \
      VT l, h;                                                                 \
      for (int k = 0; k < VN; k++) l[k] = lo[k % 4], h[k] = hi[k % 4];         \
      for (; i + VN <= nv; i += VN) { /* v < l ? l : v, then v > h ? h : v (NaN kept) */ \
        VT v = *(VT *)(p + i);                                                 \
        const VI below = v < l;                                                \
        v = (VT)(((VI)l & below) | ((VI)v & ~below));                          \
        const VI above = v > h;                                                \
        v = (VT)(((VI)h & above) | ((VI)v & ~above));                          \
        *(VT *)(p + i) = v;                                                    \
      }                                                                        \
    } else if (nc == 2) {                                                      \
      for (; i + 2 <= nv; i += 2)                                              \
        for (int c = 0; c < 2; c++) {                                          \
          float v = p[i + c];                                                  \
          v = v < lo[c] ? lo[c] : v;                                           \
          p[i + c] = v > hi[c] ? hi[c] : v;                                    \
        }                                                                      \
    }                                                                          \
    for (; i < nv; i++) { /* the rest (i is a whole number of texels) */       \
      float v = p[i];                                                          \
      int c = (int)(i % (size_t)nc);                                           \
      v = v < lo[c] ? lo[c] : v;                                               \
      p[i] = v > hi[c] ? hi[c] : v;                                            \
    }                                                                          \
  }
TK_CLAMP_BODY(clamp_values, tk_v8f, tk_v8i, 8)
TK_CLAMP_BODY(clamp_values_wide, tk_v16f, tk_v16i, 16) /* AVX-512 */
TK_SIMD_VOID3(clamp_values, clamp_values_wide, (float *p, size_t nv, int nc, const float *lo, const float *hi),
              (p, nv, nc, lo, hi))

/* Kernels with negative lobes overshoot: alpha back to [0, 1], colour >= 0. */
void tk__clamp_row(float *p, int32_t n, const tk__mip_work *w) {
  float lo[4] = {0, 0, 0, 0}, hi[4] = {INFINITY, INFINITY, INFINITY, INFINITY};
  if (w->has_alpha) hi[w->nc - 1] = 1;
  clamp_values(p, (size_t)n * w->nc, w->nc, lo, hi);
}

/* Post-processing and encoding of one finished working row. tmp: the row's
 * values plus width * 8 floats of conversion scratch. */
void tk__finish_row_at(const tk__level_job *j, float *row, int32_t n, void *out_row, float *tmp) {
  if (j->w && j->w->clamp) tk__clamp_row(row, n, j->w);
  if (j->w && j->w->normal) renormalize_row(row, n, j->w->nc);
  if (!j->encode) return;
  const float *from = row;
  const int nc = j->dst->channels;
  const size_t nv = (size_t)n * (size_t)nc;
  if (j->w && j->w->normal) { /* back to n * 0.5 + 0.5 */
    for (size_t i = 0; i < nv; i++) tmp[i] = row[i];
    for (int32_t x = 0; x < n; x++)
      for (int c = 0; c < 3; c++) tmp[(size_t)x * nc + c] = tmp[(size_t)x * nc + c] * 0.5f + 0.5f;
    from = tmp;
  }
  tk__conv_row(j->encode, from, out_row, (size_t)n, tmp + nv);
}

void tk__finish_row(const tk__level_job *j, int32_t y, float *tmp) {
  tk__finish_row_at(j, tk_image_row(j->dst, y), j->dst->width, j->out ? tk_image_row(j->out, y) : NULL, tmp);
}


/* Encodes a whole working level (when it could not be done row by row). */
tk_status tk__encode_level(const tk_ctx *ctx, const tk__level_job *j) {
  const size_t n = (size_t)j->dst->width * ((size_t)j->dst->channels + 8);
  float *tmp = tk_alloc(ctx, n * sizeof(float));
  if (!tmp) return TK_ERR_NO_MEMORY;
  tk__level_job e = *j;
  e.w = NULL; /* clamped and renormalized already */
  tk__mip_work plain = *j->w;
  plain.clamp = 0;
  if (j->w->normal) e.w = &plain; /* keeps the * 0.5 + 0.5 mapping */
  for (int32_t y = 0; y < j->dst->height; y++) tk__finish_row(&e, y, tmp);
  tk_free(ctx, tmp);
  return TK_OK;
}


/* Which operand's NaN a vector instruction passes on may differ from the
 * scalar one: kept NaNs are rewritten to the one quiet NaN, so the bytes do
 * not depend on SIMD. */
void tk__canonical_nans(const tk_image *img) {
  size_t n = (size_t)img->width * (size_t)img->channels;
  for (int32_t y = 0; y < img->height; y++) {
    if (img->format == TK_FORMAT_F32) {
      float *p = tk_image_row(img, y);
      for (size_t i = 0; i < n; i++)
        if (isnan(p[i])) p[i] = NAN;
    } else if (img->format == TK_FORMAT_F16) {
      uint16_t *p = tk_image_row(img, y);
      for (size_t i = 0; i < n; i++)
        if ((p[i] & 0x7c00) == 0x7c00 && (p[i] & 0x3ff)) p[i] = 0x7e00;
    }
  }
}
