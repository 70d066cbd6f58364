/* texkit/image.h - image views, formats, conversions, the sRGB curve.
 *
 * VIEWS
 *   A tk_image is a view the library does not own: width x height pixels of
 *   `channels` interleaved values of one `format`, rows `stride` bytes apart
 *   (0 = packed). Row 0 is the top row of the image as displayed. Buffers the
 *   library allocates come from tk_image_alloc() and go back through
 *   tk_image_free(); a view of the caller's memory is never freed by texkit.
 *
 * CHANNELS AND ALPHA
 *   1 = grey, 2 = grey + alpha or two data channels, 3 = RGB, 4 = RGBA or
 *   four data channels. When `alpha` is not TK_ALPHA_NONE the alpha is the
 *   last channel. Premultiplied means the stored colour values (in their own
 *   encoding) have been multiplied by alpha, as OpenEXR and OpenImageIO
 *   define it.
 *
 * COLOUR
 *   The colour-space tag says how the colour channels are encoded. 8- and
 *   16-bit colour maps are normally TK_COLOR_SRGB; data maps (normals,
 *   heights, masks) are TK_COLOR_DATA and are never colour-converted. The
 *   sRGB curve is the exact piecewise IEC 61966-2-1 function, not a 2.2 power
 *   law: decode c <= 0.04045 ? c/12.92 : ((c+0.055)/1.055)^2.4.
 *
 * STORAGE
 *   u8 and u16 hold 0..1 as 0..255 and 0..65535; encoding rounds to nearest
 *   and clamps (NaN becomes 0). f16 is IEEE binary16, rounded to nearest
 *   even; f32 is IEEE binary32.
 */
#ifndef TEXKIT_IMAGE_H
#define TEXKIT_IMAGE_H

#include "base.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum tk_format {
  TK_FORMAT_NONE = 0,
  TK_FORMAT_U8 = 1,
  TK_FORMAT_U16 = 2,
  TK_FORMAT_F16 = 3,
  TK_FORMAT_F32 = 4
} tk_format;

typedef enum tk_colorspace {
  TK_COLOR_UNKNOWN = 0, /* not said; tools decide (8-bit colour: sRGB) */
  TK_COLOR_DATA = 1,    /* not colour: normals, heights, masks, roughness */
  TK_COLOR_SRGB = 2,    /* sRGB primaries, sRGB transfer curve */
  TK_COLOR_LINEAR = 3,  /* sRGB / Rec.709 primaries, linear light */
  TK_COLOR_ACESCG = 4   /* ACES AP1 primaries, linear light */
} tk_colorspace;

typedef enum tk_alpha {
  TK_ALPHA_NONE = 0,
  TK_ALPHA_STRAIGHT = 1,     /* colour independent of alpha */
  TK_ALPHA_PREMULTIPLIED = 2 /* colour already multiplied by alpha */
} tk_alpha;

typedef struct tk_image {
  void *data;               /* first byte of the top row */
  int32_t width, height;    /* pixels, >= 1 */
  int32_t channels;         /* 1..4 */
  tk_format format;         /* storage type of every value */
  tk_colorspace colorspace; /* encoding of the colour channels */
  tk_alpha alpha;           /* whether and how the last channel is alpha */
  size_t stride;            /* bytes from one row to the next; 0 = packed */
} tk_image;

/* Bytes of one value of `format` (1, 2, 2, 4); 0 for an unknown format. */
TK_API size_t tk_format_size(tk_format format);
/* "u8", "u16", "f16", "f32", or "?" */
TK_API const char *tk_format_name(tk_format format);
/* "unknown", "data", "sRGB", "linear", "ACEScg" */
TK_API const char *tk_colorspace_name(tk_colorspace cs);
/* Parses the names above and common aliases used by OpenImageIO, OCIO
 * configs and DCC tools ("srgb_texture", "lin_srgb", "Raw", ...),
 * ignoring case. Returns TK_ERR_UNSUPPORTED for a name it does not know. */
TK_API tk_status tk_colorspace_parse(const char *name, tk_colorspace *out);

/* Checks a would-be image against the limits in ctx and computes its packed
 * size in bytes, without allocating. TK_ERR_INVALID_ARG for a zero or
 * negative size, bad channel count or format; TK_ERR_TOO_LARGE over
 * ctx->max_dimension, ctx->max_pixels or ctx->max_bytes. A message names
 * the limit. */
TK_API tk_status tk_image_check_size(const tk_ctx *ctx, int64_t width,
                                     int64_t height, int channels,
                                     tk_format format, size_t *bytes);

/* Allocates a packed, zeroed image. Sets colorspace to UNKNOWN and alpha to
 * STRAIGHT for 2 and 4 channels, NONE otherwise; the caller may change
 * both. The caller frees it with tk_image_free(). */
TK_API tk_status tk_image_alloc(const tk_ctx *ctx, int32_t width,
                                int32_t height, int32_t channels,
                                tk_format format, tk_image *out);

/* Frees what tk_image_alloc() (or a texkit reader) allocated and clears the
 * view. Accepts NULL and an already cleared view. Never call it on a view
 * of your own memory. */
TK_API void tk_image_free(const tk_ctx *ctx, tk_image *image);

/* TK_OK if the view is usable: data set, sizes and format valid, stride not
 * smaller than a packed row. */
TK_API tk_status tk_image_validate(const tk_image *image);

/* Bytes of one packed row; the row stride actually used by a view. */
TK_API size_t tk_image_row_bytes(const tk_image *image);
TK_API size_t tk_image_stride(const tk_image *image);

/* Pointer to the first byte of row y (0 = top). No bounds check. */
static inline void *tk_image_row(const tk_image *image, int32_t y) {
  size_t stride = image->stride
                      ? image->stride
                      : (size_t)image->width * (size_t)image->channels *
                            (image->format == TK_FORMAT_U8    ? 1u
                             : image->format == TK_FORMAT_F32 ? 4u
                                                              : 2u);
  return (unsigned char *)image->data + (size_t)y * stride;
}

/* Converts src into dst, which the caller has set up (its data, size equal
 * to src's, format, channels, colorspace, alpha, stride). Handles every pair
 * of formats; grey <-> RGB (RGB -> grey by Rec.709 luminance in linear
 * light); adding alpha (opaque) or dropping it; straight <-> premultiplied;
 * and colour between sRGB, linear and ACEScg. UNKNOWN on either side, or
 * DATA on both, means no colour change; DATA against a colour space is
 * TK_ERR_COLOR. src and dst must not overlap. Borrows both. */
TK_API tk_status tk_image_convert(const tk_ctx *ctx, const tk_image *src,
                                  tk_image *dst);

/* Allocates *out (freed by the caller with tk_image_free) and converts src
 * into it. */
TK_API tk_status tk_image_convert_new(const tk_ctx *ctx, const tk_image *src,
                                      tk_format format, int32_t channels,
                                      tk_colorspace colorspace, tk_alpha alpha,
                                      tk_image *out);

/* The exact sRGB transfer functions (odd-symmetric for negative values). */
TK_API float tk_srgb_to_linear(float encoded);
TK_API float tk_linear_to_srgb(float linear);

/* IEEE binary16 <-> binary32, round to nearest even, NaN and Inf kept. */
TK_API float tk_half_to_float(uint16_t h);
TK_API uint16_t tk_float_to_half(float f);

/* The 3x3 matrix (row-major, column vectors: out = m * in) taking linear RGB
 * in `from` to linear RGB in `to`, both TK_COLOR_LINEAR or TK_COLOR_ACESCG,
 * derived from the primaries with a Bradford white-point adaptation. */
TK_API tk_status tk_color_matrix(tk_colorspace from, tk_colorspace to,
                                 double m[9]);

#ifdef __cplusplus
}
#endif
#endif
