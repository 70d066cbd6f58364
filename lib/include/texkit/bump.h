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
 * DETAIL MIX (several scales)
 *   opts.scale_count > 0 mixes the slopes of the height seen at several
 *   scales: slopes = sum of opts.weights[i] * the slopes of the height
 *   blurred by a Gaussian of standard deviation opts.scales[i] texels
 *   (0: the height itself), each taken with opts.filter, then the normal
 *   made from the sum. Slopes and blurs are linear, so this is the slopes
 *   of the mixed height sum w_i G_i * h, which is how it is computed; the
 *   blur follows the wraps (a kernel of radius ceil(4 sigma), normalized).
 *   Weights summing to 1 keep a ramp's slope; fine detail is damped by
 *   exp(-(sigma w)^2 / 2) at frequency w (radians a texel) in each term.
 *   scale_count 0 (the default) is the plain path.
 *
 * ROUGHNESS (Toksvig)
 *   The mean of unit normals over a footprint (a box-filtered mip level
 *   that is not renormalized) is shorter than 1 where they spread.
 *   Toksvig (2005) models the spread as a Gaussian of the angle, per axis
 *   variance s2, for which the mean normal's length is |Na| = 1 / (1 + s2),
 *   so s2 = (1 - |Na|) / |Na| (tk_toksvig_variance). A Beckmann or GGX
 *   lobe of roughness alpha has slopes of per-axis variance alpha^2 / 2,
 *   so the level's roughness is alpha' = sqrt(alpha0^2 + 2 s2), alpha0 the
 *   surface's own (opts.base_roughness), clamped to 1. Written as alpha,
 *   as perceptual roughness sqrt(alpha') (glTF, Disney: alpha = r^2), or
 *   as gloss 1 - sqrt(alpha'). For Blinn-Phong of exponent s this is
 *   Toksvig's factor: s' = s / (1 + s s2) with s = 2 / alpha^2.
 *
 * INTEGRATION (normals to height)
 *   The height whose gradient, taken with opts.filter, is nearest in the
 *   least-squares sense to the normals' slopes (Frankot and Chellappa's
 *   projection, through a Fourier transform: KissFFT). With both wraps
 *   REPEAT the map is taken as periodic; otherwise it is mirrored into a
 *   periodic one of twice the size, which is the Neumann boundary condition
 *   (no slope across the edge), solved by cosine and sine transforms of
 *   the map itself (the same answer at a quarter of the work). The slopes are read in the units above, so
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

#define TK_BUMP_MAX_SCALES 4

typedef struct tk_bump_opts {
  uint32_t size;            /* sizeof, set by tk_bump_opts_init; 0 is fine */
  tk_bump_filter filter;    /* derivative filter */
  tk_wrap wrap_s, wrap_t;   /* borders: clamp (default), repeat, mirror */
  tk_bump_channel channel;  /* where the height is */
  int invert;               /* 1: height = 1 - value */
  int flip_y;               /* 1: -Y normals (DirectX) */
  float height_range;       /* world units of a height value of 1; 0: 1 */
  float world_width;        /* world units across the width; 0: width in texels */
  /* added after the first layout (zero for callers that predate them) */
  int scale_count;                     /* DETAIL MIX: 0 (plain) to TK_BUMP_MAX_SCALES */
  float scales[TK_BUMP_MAX_SCALES];    /* Gaussian sigma of each, in texels; 0: the height itself */
  float weights[TK_BUMP_MAX_SCALES];   /* the weight of each one's slopes */
} tk_bump_opts;

static inline void tk_bump_opts_init(tk_bump_opts *opts) { tk_opts_init(opts, sizeof *opts); }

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

/* The six channels maketx --bumpslopes writes (OpenImageIO's maketx, and
 * the renderers that read its maps), from a height map: out[0] holds
 * b0_h, b1_dhds, b2_dhdt and out[1] b3_dhds2, b4_dhdt2, b5_dh2dsdt, each
 * float32, three channels:
 *   h     the height in world units (value * height_range)
 *   dh/ds the slope along s (u, to the right), world units per world unit
 *   dh/dt the slope along t, which runs DOWN the rows (OpenImageIO's and
 *         RenderMan's t: 0 at the top row), as maketx makes it; flip_y is
 *         not used
 *   (dh/ds)^2, (dh/dt)^2, dh/ds * dh/dt: the second moments, which a
 *         mip-mapped file averages, so that a lookup gives the variance of
 *         the slopes over its footprint (E[s^2] - E[s]^2)
 * With the default units (HEIGHT) the slopes are per texel, as maketx's
 * are; world_width 1 gives them per unit of u-v (maketx's
 * --uvslopes_scale 1). maketx always takes Sobel's filter and clamps the
 * borders: opts.filter SOBEL and the default wraps give its values.
 * src borrowed; out[0] and out[1] allocated (both freed on failure). */
TK_API tk_status tk_bump_bumpslopes(const tk_ctx *ctx, const tk_image *src, const tk_bump_opts *opts,
                                    tk_image out[2]);

/* float32 unit normals to a stored map in `format` (U8, U16, F16, F32),
 * tagged TK_COLOR_DATA. SIGNED needs F16 or F32. */
TK_API tk_status tk_normals_encode(const tk_ctx *ctx, const tk_image *normals, tk_normal_encoding encoding,
                                   tk_format format, tk_image *out);
/* A stored normal map back to float32 unit normals (RGB or XY in 8/16-bit
 * or float: n = 2 c - 1; float maps with negative values are taken as
 * SIGNED). A zero vector decodes as (0, 0, 1). */
TK_API tk_status tk_normals_decode(const tk_ctx *ctx, const tk_image *src, tk_image *out);

/* ROUGHNESS: what tk_bump_toksvig writes. */
typedef enum tk_roughness_output {
  TK_ROUGHNESS_ALPHA = 0,      /* alpha' (Beckmann / GGX) */
  TK_ROUGHNESS_PERCEPTUAL = 1, /* sqrt(alpha'): glTF's and Disney's roughness */
  TK_ROUGHNESS_GLOSS = 2       /* 1 - sqrt(alpha') */
} tk_roughness_output;

typedef struct tk_toksvig_opts {
  uint32_t size;              /* sizeof, set by tk_toksvig_opts_init; 0 is fine */
  tk_roughness_output output; /* default ALPHA */
  float base_roughness;       /* alpha0, the surface's own alpha in [0, 1]; default 0 */
  int input;                  /* 0: signed or n * 0.5 + 0.5 as tk_normals_decode tells them
                                 apart; 1: signed n; 2: n * 0.5 + 0.5 */
} tk_toksvig_opts;

static inline void tk_toksvig_opts_init(tk_toksvig_opts *opts) { tk_opts_init(opts, sizeof *opts); }

/* Toksvig's per-axis angle variance for a mean normal of this length:
 * (1 - length) / length; 0 at length >= 1, infinite at 0. */
TK_API double tk_toksvig_variance(double length);

/* A roughness map (ROUGHNESS) of mean normals: a mip level of a normal map
 * filtered without renormalizing (RGB or signed, read as opts.input says;
 * not XY, whose z is rebuilt at length 1). float32, one channel, data.
 * normals borrowed; *out allocated. Call it on every level of a chain. */
TK_API tk_status tk_bump_toksvig(const tk_ctx *ctx, const tk_image *normals, const tk_toksvig_opts *opts,
                                 tk_image *out);

/* Heights from normals (INTEGRATION): normals as tk_normals_decode reads
 * them, slopes in the units of opts (and its flip_y, filter and wraps);
 * *out is float32, one channel, lowest value 0. */
TK_API tk_status tk_bump_integrate(const tk_ctx *ctx, const tk_image *normals, const tk_bump_opts *opts,
                                   tk_image *out);

#ifdef __cplusplus
}
#endif
#endif
