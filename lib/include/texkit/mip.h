/* texkit/mip.h - mip chains.
 *
 * SIZES
 *   Level k is max(1, floor(w / 2^k)) x max(1, floor(h / 2^k)), down to 1x1,
 *   as OpenGL defines it. Odd sizes are filtered exactly: the footprint of an
 *   output texel covers w/w' source texels (2.5 for 5 -> 2), no row or column
 *   is dropped, and an axis that is already 1 is not filtered.
 *
 * FILTERS
 *   Separable and polyphase: every output texel has its own weights, so odd
 *   ratios are exact. BOX integrates the source over the output texel's
 *   footprint (the 2x2 average for even sizes); TRIANGLE (radius 1),
 *   MITCHELL (B = C = 1/3, radius 2), LANCZOS3 (radius 3) and KAISER (a sinc
 *   windowed by Kaiser, alpha 4, radius 3) are sampled at the source texel
 *   centres, in units of output texels; MIN and MAX take the extreme value
 *   of the box footprint. Taps outside the image follow the wrap mode, so a
 *   tileable texture stays tileable at every level.
 *
 * COLOUR AND ALPHA
 *   sRGB colour is filtered in linear light (the exact curve) and encoded
 *   back; data maps (TK_COLOR_DATA, or opts.data) are filtered as stored
 *   values. With alpha, colour is weighted by alpha (filtered premultiplied,
 *   then un-premultiplied for straight-alpha outputs), so the colour of fully
 *   transparent texels never bleeds. Premultiplied inputs stay premultiplied.
 *   Kernels with negative lobes are clamped: alpha to [0, 1], colour to >= 0
 *   (not for data maps).
 *
 * NORMAL MAPS
 *   opts.normal_map: xyz = value * 2 - 1 is filtered, renormalized at every
 *   level and encoded back (* 0.5 + 0.5); a fourth channel is filtered as
 *   data.
 *
 * NON-FINITE VALUES
 *   NaN and Inf values (float and half inputs) are counted in
 *   info.nonfinite and set to 0 in every level, level 0 included: a level 0
 *   that would be borrowed is then a copy of the input with them set to 0
 *   (the input itself is never written). With opts.keep_nonfinite they are
 *   filtered like any value (a NaN spreads over the footprints that hold
 *   it) and stored as one quiet NaN. With opts.nonfinite_box3 each becomes
 *   the mean of the finite values of its channel among the 3x3 texels
 *   around it (0 if none is finite), as maketx --fixnan box3 does. An
 *   image that holds one is never called constant.
 *
 * DETERMINISM
 *   The same input and options give the same bytes on any thread count.
 */
#ifndef TEXKIT_MIP_H
#define TEXKIT_MIP_H

#include "image.h"
#include "texture.h"

#ifdef __cplusplus
extern "C" {
#endif

#define TK_MAX_LEVELS 32

typedef enum tk_mip_filter {
  TK_MIP_BOX = 0,
  TK_MIP_TRIANGLE = 1,
  TK_MIP_KAISER = 2,
  TK_MIP_LANCZOS3 = 3,
  TK_MIP_MITCHELL = 4,
  TK_MIP_MIN = 5,
  TK_MIP_MAX = 6,
  /* the kernels of OpenImageIO's filter table (maketx --filter), at its
   * default widths in output texels: */
  TK_MIP_GAUSSIAN = 7,        /* exp(-2 (x / 1.5)^2), |x| < 1.5 */
  TK_MIP_CATMULL_ROM = 8,     /* Catmull-Rom cubic (Keys a = -0.5), |x| < 2 */
  TK_MIP_BLACKMAN_HARRIS = 9, /* the 4-term Blackman-Harris window, |x| < 1.5 */
  TK_MIP_BSPLINE = 10,        /* the cubic B-spline, |x| < 2 */
  TK_MIP_CUBIC = 11           /* 2|x|^3 - 3x^2 + 1, |x| < 1 (OIIO's cubic, a = 0) */
} tk_mip_filter;
#define TK_MIP_FILTER_COUNT 12

/* Zero-initialised (or NULL) means the defaults; tk_mip_opts_init gives the
 * same and sets size. tk_mip_build checks every field and names the one it
 * refuses ("mip: opts.filter 12 is not a filter"). */
typedef struct tk_mip_opts {
  uint32_t size;            /* sizeof(tk_mip_opts) as the caller knows it
                               (tk_mip_opts_init sets it); 0: this layout */
  tk_mip_filter filter;     /* default BOX */
  tk_wrap wrap_s, wrap_t;   /* horizontal, vertical; default CLAMP */
  tk_colorspace colorspace; /* the input's space; UNKNOWN: its tag, else sRGB
                               for 8/16-bit and linear for float */
  int data;                 /* 1: values are data, never colour-converted */
  int normal_map;           /* 1: tangent-space normal map (implies data) */
  float alpha_coverage;     /* > 0: keep the fraction of texels with alpha
                               above this threshold at every level */
  int max_levels;           /* 0: the whole chain */
  int min_size;             /* smallest side a level may have; 0 or 1:
                               down to 1x1 */
  int from_level0;          /* 1: each level filtered from level 0 (slower,
                               no accumulated blur); 0: from the level above */
  int keep_nonfinite;       /* 1: NaN and Inf values are kept; 0: they
                               become 0 in every level, level 0 included
                               (NON-FINITE VALUES) */
  int borrow_level0;        /* 1: levels[0] is src itself (not copied, not
                               freed), which must outlive the chain; only
                               when the storage below is the input's and no
                               NaN or Inf is to be fixed (else a copy:
                               chain.level0_borrowed says which) */
  tk_format format;         /* the levels' storage; 0: the input's. Another
                               format converts level 0 too, from the input;
                               half and float hold colour in linear light,
                               8 and 16 bits in sRGB */
  int premultiplied;        /* 1: levels with alpha stored premultiplied
                               (as OpenEXR keeps them); 0: the input's mode */
  int nonfinite_box3;       /* 1: NaN and Inf become the mean of their
                               finite 3x3 neighbours, not 0 (NON-FINITE
                               VALUES); not with keep_nonfinite */
  int resize_pow2;          /* 1: level 0 is the input resampled up to the
                               next power of two in each axis that is not
                               one (maketx --resize), with the filter and
                               wraps, in the space it is filtered in (a
                               kernel in input texels: triangle is bilinear) */
  int hicomp;               /* 1: highlight compression (maketx --hicomp):
                               before each level is filtered, its colour
                               (not alpha) goes through OpenImageIO's
                               rangecompress (the identity up to 0.18, a
                               logarithm above), the new level through its
                               inverse, then colour clamped to >= 0; so a
                               few very bright texels do not flood a level.
                               Not with normal_map */
  float sharpen;            /* > 0: before each level is filtered, the
                               level above is unsharp-masked (maketx
                               --sharpen): v + sharpen (v - G v), G the 3x3
                               Gaussian (taps e^(-8/9), 1, e^(-8/9),
                               normalized, as OpenImageIO's at width 3),
                               neighbours through the wraps; negative lobes
                               clamped as for the filters. 0: none */
} tk_mip_opts;

static inline void tk_mip_opts_init(tk_mip_opts *opts) { tk_opts_init(opts, sizeof *opts); }

/* What tk_mip_build learnt about the image. */
typedef struct tk_mip_info {
  int64_t nonfinite;   /* NaN or Inf values of level 0 found (and fixed
                          unless opts.keep_nonfinite) */
  int constant;        /* every texel equal, and none NaN or Inf */
  int opaque;          /* no alpha, or every alpha 1 */
  int monochrome;      /* R == G == B everywhere (3+ channels) */
  float average[4];    /* mean of level 0's texels: colour weighted by alpha
                          (straight), in linear light for colour maps and as
                          stored for data maps, and the mean alpha; summed
                          from level 0 itself, whatever the filter */
  float coverage;      /* level 0's alpha coverage at opts.alpha_coverage */
} tk_mip_info;

typedef struct tk_mip_chain {
  int32_t num_levels;
  tk_image levels[TK_MAX_LEVELS]; /* each in the input's channels, and its
                                     format, colour-space tag and alpha mode
                                     unless opts.format / premultiplied say
                                     otherwise */
  tk_mip_info info;
  int level0_borrowed; /* levels[0] is the caller's (opts.borrow_level0) */
} tk_mip_chain;

/* Number of levels of a w x h chain down to 1x1 (or min_size). */
TK_API int32_t tk_mip_level_count(int32_t width, int32_t height, int32_t min_size);
/* Size of level k. */
TK_API void tk_mip_level_size(int32_t width, int32_t height, int32_t level, int32_t *w,
                              int32_t *h);

/* Builds the chain of src (borrowed; level 0 is a copy of it unless
 * opts.borrow_level0). opts may be NULL (the defaults); it is read, not
 * kept. *out is allocated; free it with tk_mip_chain_free. Reports progress
 * and honours cancel through ctx. */
TK_API tk_status tk_mip_build(const tk_ctx *ctx, const tk_image *src, const tk_mip_opts *opts,
                              tk_mip_chain *out);

/* tk_mip_build with levels 1 .. num_given supplied by the caller (maketx
 * --mipimage): given[i] (borrowed; its channels and alpha the input's, its
 * size level i + 1's, its colour space its tag or opts.colorspace) becomes
 * level i + 1, stored as level 0 is, and the levels below the last one are
 * made from it. The info is level 0's (opts.alpha_coverage keeps each given
 * level's own coverage below it). Not with opts.resize_pow2.
 * num_given 0: tk_mip_build. */
TK_API tk_status tk_mip_build_given(const tk_ctx *ctx, const tk_image *src, const tk_image *given,
                                    int32_t num_given, const tk_mip_opts *opts, tk_mip_chain *out);

TK_API void tk_mip_chain_free(const tk_ctx *ctx, tk_mip_chain *chain);

/* The piece that makes one level: filters src (float32, premultiplied if it
 * has alpha, in the space it is to be filtered in) into dst (float32, same
 * channels, the size of the next level), with the given filter and wraps. */
TK_API tk_status tk_mip_downsample(const tk_ctx *ctx, const tk_image *src,
                                   tk_mip_filter filter, tk_wrap wrap_s, tk_wrap wrap_t, tk_image *dst);

/* "box", "triangle", ...; tk_mip_filter_parse is its inverse. */
TK_API const char *tk_mip_filter_name(tk_mip_filter f);
TK_API tk_status tk_mip_filter_parse(const char *name, tk_mip_filter *out);

#ifdef __cplusplus
}
#endif
#endif
