/* What the prefiltering files of lib/env share (not installed). */
#ifndef TK_ENV_INTERNAL_H
#define TK_ENV_INTERNAL_H

#include "internal.h"
#include "texkit/env.h"

#ifdef _OPENMP
#include <omp.h>
#endif

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* The face size (cube layouts), height (lat-long) or side (sphere,
 * octahedral) of a picture; 0 when its shape does not fit the layout. */
static inline int32_t tk__env_n(tk_env_layout l, const tk_image *p) {
  const int32_t w = p->width, h = p->height;
  switch (l) {
  case TK_ENV_LATLONG: return w == 2 * h ? h : 0;
  case TK_ENV_CUBE: return h == 6 * w ? w : 0;
  case TK_ENV_FACES: return w == h ? w : 0;
  case TK_ENV_STRIP: return w == 6 * h ? h : 0;
  case TK_ENV_HCROSS: return 3 * w == 4 * h && w % 4 == 0 ? w / 4 : 0;
  case TK_ENV_VCROSS: return 4 * w == 3 * h && w % 3 == 0 ? w / 3 : 0;
  default: return w == h ? w : 0;
  }
}

/* Threads for `work` units: 1 when small, else ctx's (0: all). */
static inline int tk__env_threads(const tk_ctx *ctx, int64_t work) { return tk__threads_for(ctx, work, 65536); }

/* Checks an environment as tk_env_convert does (layout, images, shape,
 * faces alike); its n in *n. `what` names the call in messages. */
TK_INTERNAL tk_status tk__env_check(const tk_ctx *ctx, const char *what, const tk_env *env, int32_t *n);
/* Refuses (with their count and the first's place) NaN and infinite values
 * in an environment's faces of size n (float and half pictures). */
TK_INTERNAL tk_status tk__env_check_finite(const tk_ctx *ctx, const char *what, const tk_env *env, int32_t n);

#endif
