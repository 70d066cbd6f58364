/* Internals of the bump stage shared by its files. Not installed. */
#ifndef TEXKIT_BUMP_INTERNAL_H
#define TEXKIT_BUMP_INTERNAL_H

#include "internal.h"
#include "texkit/bump.h"

/* The caller's options copied (tk__opts_take) and checked; `what` starts
 * the message. */
TK_INTERNAL tk_status tk__bump_opts(const tk_ctx *ctx, const char *what, const tk_bump_opts *in, tk_bump_opts *o);
/* World height per texel step for a height value step of 1: height_range
 * over the texel size (bump.h, HEIGHT). */
TK_INTERNAL double tk__bump_scale(const tk_bump_opts *o, int32_t width);
/* Threads for a pass over img: 1 when small, else ctx's (0: all). */
TK_INTERNAL int tk__bump_threads(const tk_ctx *ctx, const tk_image *img);

/* Normal maps as tk_normals_decode reads them: the input checked; whether a
 * float map is signed; row y as unit normals (3 floats a texel). */
TK_INTERNAL tk_status tk__normals_check(const tk_ctx *ctx, const tk_image *src);
TK_INTERNAL int tk__normals_signed(const tk_image *src);
TK_INTERNAL void tk__normals_row(const tk_image *src, int is_signed, int32_t y, float *xyz);

#endif
