/* Per-axis resampling weights for the mip filters. Internal. */
#ifndef TEXKIT_MIP_FILTER_H
#define TEXKIT_MIP_FILTER_H

#include "texkit/mip.h"

/* For each of `dst` outputs along an axis of `src` texels: `taps` source
 * indices (already wrapped) and weights that sum to 1 (min/max: 1 for each
 * texel of the footprint, 0 for unused slots). Taps whose weight is 0 for
 * every output are left out; an axis that keeps its size has one tap. */
typedef struct tk__axis {
  int32_t src, dst, taps;
  int32_t *index; /* dst * taps */
  float *weight;  /* dst * taps */
  int32_t *first; /* dst: the unwrapped index of the first tap; the taps of
                     output i are first[i] + t before wrapping */
  int32_t lo, hi; /* outputs lo..hi-1 read first[i] .. first[i] + taps - 1
                     inside the source, so need no index table */
  int uniform2;    /* outputs lo..hi-1 read first[lo] + 2 (i - lo) onwards with
                      the weights of output lo, bit for bit (2:1, any kernel) */
} tk__axis;

/* The filter table (filter.c): name, radius in output texels, whether
 * the kernel has negative lobes (so the chain clamps what it makes). */
typedef struct tk__filter_desc {
  const char *name;
  double radius;
  int negative_lobes;
} tk__filter_desc;
extern const tk__filter_desc tk__filters[TK_MIP_FILTER_COUNT];

tk_status tk__axis_make(const tk_ctx *ctx, tk__axis *a, int32_t src, int32_t dst,
                        tk_mip_filter filter, tk_wrap wrap);
void tk__axis_free(const tk_ctx *ctx, tk__axis *a);

#endif
