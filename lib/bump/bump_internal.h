/* Internals of the bump stage shared by its files. Not installed. */
#ifndef TEXKIT_BUMP_INTERNAL_H
#define TEXKIT_BUMP_INTERNAL_H

#include "internal.h"
#include "texkit/bump.h"

#include <string.h>

/* Channel c of the texel at px, as a float: 8/16-bit c / 255 or / 65535,
 * half and float as they are. */
static inline float tk__value_at(const tk_image *img, const uint8_t *px, int c) {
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

/* The caller's options copied (tk__opts_take) and checked; `what` starts
 * the message. */
TK_INTERNAL tk_status tk__bump_opts(const tk_ctx *ctx, const char *what, const tk_bump_opts *in, tk_bump_opts *o);
/* World height per texel step for a height value step of 1: height_range
 * over the texel size (bump.h, HEIGHT). */
TK_INTERNAL double tk__bump_scale(const tk_bump_opts *o, int32_t width);
/* Threads for a pass over img: 1 when small, else ctx's (0: all). */
TK_INTERNAL int tk__bump_threads(const tk_ctx *ctx, const tk_image *img);

/* DETAIL MIX (scales.c): the height of src (opts' channel, inverted when
 * asked) blurred at every scale and summed with the weights, float32. */
TK_INTERNAL tk_status tk__bump_mix(const tk_ctx *ctx, const tk_image *src, const tk_bump_opts *o, tk_image *out);

/* Normal maps as tk_normals_decode reads them: the input checked; whether a
 * float map is signed; row y as unit normals (3 floats a texel). */
TK_INTERNAL tk_status tk__normals_check(const tk_ctx *ctx, const tk_image *src);
TK_INTERNAL int tk__normals_signed(const tk_image *src);
TK_INTERNAL void tk__normals_row(const tk_image *src, int is_signed, int32_t y, float *xyz);

/* MIRRORED INTEGRATION (dct.c): data (w x h floats, packed) transformed in
 * place, along x by one kind and then along y by another: the cosine
 * (DCT-II) or sine (DST-II) transform, unnormalized, or the cosine one's
 * exact inverse. Rows and column blocks split over threads. */
typedef enum tk__dct_kind { TK__DCT_COSINE, TK__DCT_SINE, TK__DCT_INVERSE } tk__dct_kind;
TK_INTERNAL tk_status tk__dct2d(const tk_ctx *ctx, float *data, int32_t w, int32_t h, tk__dct_kind along_x,
                                tk__dct_kind along_y, int threads);

#endif
