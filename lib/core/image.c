/* Image views: sizes, limits, allocation, validation, colour-space names. */
#include "texkit/image.h"

#include "internal.h"

#include <ctype.h>
#include <string.h>

size_t tk_format_size(tk_format format) {
  switch (format) {
  case TK_FORMAT_U8: return 1;
  case TK_FORMAT_U16: return 2;
  case TK_FORMAT_F16: return 2;
  case TK_FORMAT_F32: return 4;
  default: return 0;
  }
}

const char *tk_format_name(tk_format format) {
  switch (format) {
  case TK_FORMAT_U8: return "u8";
  case TK_FORMAT_U16: return "u16";
  case TK_FORMAT_F16: return "f16";
  case TK_FORMAT_F32: return "f32";
  default: return "?";
  }
}

const char *tk_colorspace_name(tk_colorspace cs) {
  switch (cs) {
  case TK_COLOR_DATA: return "data";
  case TK_COLOR_SRGB: return "sRGB";
  case TK_COLOR_LINEAR: return "linear";
  case TK_COLOR_ACESCG: return "ACEScg";
  default: return "unknown";
  }
}

/* Compares ignoring case and the separators ' ', '-', '_', '.', '(' and ')',
 * so "Utility - sRGB - Texture" matches "utilitysrgbtexture". */
static int name_is(const char *name, const char *key) {
  for (;;) {
    while (*name && strchr(" -_.()", *name)) name++;
    if (!*name) return !*key;
    if (tolower((unsigned char)*name) != *key) return 0;
    name++;
    key++;
  }
}

tk_status tk_colorspace_parse(const char *name, tk_colorspace *out) {
  static const struct {
    const char *key;
    tk_colorspace cs;
  } names[] = {
      {"data", TK_COLOR_DATA},           {"raw", TK_COLOR_DATA},
      {"noncolor", TK_COLOR_DATA},       {"utilityraw", TK_COLOR_DATA},
      {"srgb", TK_COLOR_SRGB},           {"srgbtexture", TK_COLOR_SRGB},
      {"utilitysrgbtexture", TK_COLOR_SRGB},
      {"srgbrec709", TK_COLOR_SRGB},     {"linear", TK_COLOR_LINEAR},
      {"linearrec709srgb", TK_COLOR_LINEAR},
      {"linsrgb", TK_COLOR_LINEAR},      {"linrec709", TK_COLOR_LINEAR},
      {"srgblinear", TK_COLOR_LINEAR},   {"scenelinear", TK_COLOR_LINEAR},
      {"utilitylinearsrgb", TK_COLOR_LINEAR},
      {"utilitylinearrec709", TK_COLOR_LINEAR},
      {"acescg", TK_COLOR_ACESCG},       {"acesacescg", TK_COLOR_ACESCG},
      {"linap1", TK_COLOR_ACESCG},       {"unknown", TK_COLOR_UNKNOWN},
  };
  if (!name || !out) return TK_ERR_INVALID_ARG;
  for (size_t i = 0; i < sizeof names / sizeof names[0]; i++) {
    if (name_is(name, names[i].key)) {
      *out = names[i].cs;
      return TK_OK;
    }
  }
  return TK_ERR_UNSUPPORTED;
}

tk_status tk_image_check_size(const tk_ctx *ctx, int64_t width, int64_t height,
                              int channels, tk_format format, size_t *bytes) {
  return tk__image_check_size_of(ctx, NULL, width, height, channels, format, bytes);
}

tk_status tk_image_alloc(const tk_ctx *ctx, int32_t width, int32_t height,
                         int32_t channels, tk_format format, tk_image *out) {
  return tk__image_alloc(ctx, width, height, channels, format, 1, out);
}

void tk_image_free(const tk_ctx *ctx, tk_image *image) {
  if (!image) return;
  tk_free(ctx, image->data);
  memset(image, 0, sizeof *image);
}

size_t tk_image_row_bytes(const tk_image *image) {
  return (size_t)image->width * (size_t)image->channels *
         tk_format_size(image->format);
}

size_t tk_image_stride(const tk_image *image) {
  return image->stride ? image->stride : tk_image_row_bytes(image);
}

tk_status tk_image_validate(const tk_image *image) {
  if (!image || !image->data || image->width <= 0 || image->height <= 0 ||
      image->channels < 1 || image->channels > 4 ||
      !tk_format_size(image->format))
    return TK_ERR_INVALID_ARG;
  if (image->stride && image->stride < tk_image_row_bytes(image))
    return TK_ERR_INVALID_ARG;
  if (image->alpha != TK_ALPHA_NONE && image->channels != 2 &&
      image->channels != 4)
    return TK_ERR_INVALID_ARG;
  if ((unsigned)image->alpha > TK_ALPHA_PREMULTIPLIED ||
      (unsigned)image->colorspace > TK_COLOR_ACESCG)
    return TK_ERR_INVALID_ARG;
  return TK_OK;
}
