/* texkit/bump.h - height maps to normal and slope maps, and normal maps back
 * to height.
 *
 * HEIGHT
 *   A height map's values are read as data, never colour-converted: 8-bit
 *   c / 255, 16-bit c / 65535, half and float as they are, from one channel
 *   (opts.channel: the grey channel, R, G, B, A, or the Rec.709 luminance of
 *   the stored RGB). opts.invert reads 1 - value. Height value 1 stands
 *   opts.height_range world units above height value 0, and the texture spans
 *   opts.world_width world units across its width (texels are square, so it
 *   spans world_width * height / width vertically). The defaults (0) are a
 *   height range of 1 and a world width equal to the width in texels: a
 *   height value of 1 is one texel tall. Only the ratio of the two matters.
 *
 * NORMALS
 *   Tangent space, u to the right and v up (texture.h): the normal of the
 *   surface z = h(u, v) is n = normalize(-dh/du, -dh/dv, 1), so a ramp rising
 *   toward +u has n.x < 0 (red below 0.5 once encoded), and the upper side
 *   of a bump, where the height falls toward the top of the image, has
 *   n.y > 0 (green above 0.5): +Y, OpenGL's convention.
 *   opts.flip_y gives -Y (DirectX): n.y negated. The frame is right-handed
 *   (x cross y = z).
 *
 * DERIVATIVES
 *   dh/du and dh/dv at each texel centre from a filter over the neighbouring
 *   texels (opts.filter): the default, a 5-tap central difference of fourth
 *   order ((h[-2] - 8 h[-1] + 8 h[1] - h[2]) / 12, exact on cubics); the
 *   3-tap central difference ((h[1] - h[-1]) / 2); Sobel (the central
 *   difference smoothed across by 1 2 1 / 4) and Scharr (by 3 10 3 / 16).
 *   Each gives slope 1 on a ramp of one height unit a texel. Texels beyond
 *   the edges follow opts.wrap_s / wrap_t (clamp, repeat for tiling maps,
 *   mirror).
 *
 * INTEGRATION (normals to height)
 *   The height whose gradient, taken with opts.filter, is nearest in the
 *   least-squares sense to the normals' slopes (Frankot and Chellappa's
 *   projection, through a Fourier transform: KissFFT). With both wraps
 *   REPEAT the map is taken as periodic; otherwise it is mirrored into a
 *   periodic one of twice the size, which is the Neumann boundary condition
 *   (no slope across the edge). The slopes are read in the units above, so
 *   normals made with some options come back as the height made them, up to
 *   a constant: the result's lowest value is 0.
 */
#ifndef TEXKIT_BUMP_H
#define TEXKIT_BUMP_H

#include "image.h"
#include "texture.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum tk_bump_filter {
  TK_BUMP_FOURTH_ORDER = 0, /* default: 5-tap, fourth order */
  TK_BUMP_CENTRAL = 1,      /* 3-tap */
  TK_BUMP_SOBEL = 2,
  TK_BUMP_SCHARR = 3
} tk_bump_filter;
#define TK_BUMP_FILTER_COUNT 4

typedef enum tk_bump_channel {
  TK_BUMP_CHANNEL_AUTO = 0, /* grey: that channel; RGB(A): luminance */
  TK_BUMP_CHANNEL_R = 1,
  TK_BUMP_CHANNEL_G = 2,
  TK_BUMP_CHANNEL_B = 3,
  TK_BUMP_CHANNEL_A = 4,
  TK_BUMP_CHANNEL_LUMINANCE = 5
} tk_bump_channel;

typedef struct tk_bump_opts {
  uint32_t size;            /* sizeof, set by tk_bump_opts_init; 0 is fine */
  tk_bump_filter filter;    /* derivative filter */
  tk_wrap wrap_s, wrap_t;   /* borders: clamp (default), repeat, mirror */
  tk_bump_channel channel;  /* where the height is */
  int invert;               /* 1: height = 1 - value */
  int flip_y;               /* 1: -Y normals (DirectX) */
  float height_range;       /* world units of a height value of 1; 0: 1 */
  float world_width;        /* world units across the width; 0: width in texels */
} tk_bump_opts;

TK_API void tk_bump_opts_init(tk_bump_opts *opts);

/* "fourth-order", "central", "sobel", "scharr"; and the inverse. */
TK_API const char *tk_bump_filter_name(tk_bump_filter f);
TK_API tk_status tk_bump_filter_parse(const char *name, tk_bump_filter *out);

/* The height channel of src as a float32 one-channel data image (values as
 * HEIGHT says, inverted when asked). src borrowed; *out allocated. NaN or
 * infinite heights are refused (TK_ERR_BAD_FILE, with their count). */
TK_API tk_status tk_bump_height(const tk_ctx *ctx, const tk_image *src, const tk_bump_opts *opts,
                                tk_image *out);

/* How normals are stored in a file. */
typedef enum tk_normal_encoding {
  TK_NORMAL_RGB = 0,    /* three channels, n * 0.5 + 0.5 (8/16-bit or float) */
  TK_NORMAL_XY = 1,     /* two channels x, y as above; z = sqrt(1 - x^2 - y^2) */
  TK_NORMAL_SIGNED = 2  /* three channels of n itself (half or float) */
} tk_normal_encoding;

/* Tangent-space normals of a height map: float32 RGB, unit length, z > 0.
 * src borrowed (any storage; the channel as opts says); *out allocated. */
TK_API tk_status tk_bump_normals(const tk_ctx *ctx, const tk_image *src, const tk_bump_opts *opts,
                                 tk_image *out);

/* The same, stored: as tk_bump_normals then tk_normals_encode, in one pass
 * (no float normals in between). */
TK_API tk_status tk_bump_normal_map(const tk_ctx *ctx, const tk_image *src, const tk_bump_opts *opts,
                                    tk_normal_encoding encoding, tk_format format, tk_image *out);

/* Slopes of a height map: float32 two channels, dh/du and dh/dv in world
 * units of height per world unit along u and v (v up; with flip_y, v down). */
TK_API tk_status tk_bump_slopes(const tk_ctx *ctx, const tk_image *src, const tk_bump_opts *opts,
                                tk_image *out);

/* float32 unit normals to a stored map in `format` (U8, U16, F16, F32),
 * tagged TK_COLOR_DATA. SIGNED needs F16 or F32. */
TK_API tk_status tk_normals_encode(const tk_ctx *ctx, const tk_image *normals, tk_normal_encoding encoding,
                                   tk_format format, tk_image *out);
/* A stored normal map back to float32 unit normals (RGB or XY in 8/16-bit
 * or float: n = 2 c - 1; float maps with negative values are taken as
 * SIGNED). A zero vector decodes as (0, 0, 1). */
TK_API tk_status tk_normals_decode(const tk_ctx *ctx, const tk_image *src, tk_image *out);

/* Heights from normals (INTEGRATION): normals as tk_normals_decode reads
 * them, slopes in the units of opts (and its flip_y, filter and wraps);
 * *out is float32, one channel, lowest value 0. */
TK_API tk_status tk_bump_integrate(const tk_ctx *ctx, const tk_image *normals, const tk_bump_opts *opts,
                                   tk_image *out);

#ifdef __cplusplus
}
#endif
#endif
