/* The texture metadata of mip files, in one place: made here for every
 * writer (tiff_write.c, exr_core.c and the OpenImageIO bridge, which
 * carries its own copy of this file, record the same values under the names
 * OpenImageIO and maketx use). attr.c reads the Software string back. */
#include "internal_io.h"
#include "texkit/io.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

const char *tk__wrap_oiio_name(tk_wrap w) {
  static const char *names[] = {"clamp", "periodic", "mirror"}; /* OpenImageIO's words for GL's modes */
  return (unsigned)w < 3 ? names[w] : "clamp";
}

const char *tk__colorspace_oiio_name(tk_colorspace cs) {
  static const char *names[] = {NULL, "Raw", "sRGB", "Linear", "ACEScg"};
  return (unsigned)cs < 5 ? names[cs] : NULL;
}

/* The sums of a row of 8- or 16-bit codes per channel, straight colour
 * times its alpha (exact in 64 bits: 65536 texels of 65535^2). */
#define INT_ROW_SUMS(T)                                                                          \
  static void row_sums_##T(const T *p, int32_t w, int nc, int straight, uint64_t s[4]) {         \
    if (straight)                                                                                \
      for (int32_t x = 0; x < w; x++, p += nc) {                                                 \
        for (int c = 0; c < nc - 1; c++) s[c] += (uint64_t)p[c] * p[nc - 1];                     \
        s[nc - 1] += p[nc - 1];                                                                  \
      }                                                                                          \
    else                                                                                         \
      for (int32_t x = 0; x < w; x++, p += nc)                                                   \
        for (int c = 0; c < nc; c++) s[c] += p[c];                                               \
  }
INT_ROW_SUMS(uint8_t)
INT_ROW_SUMS(uint16_t)

/* The mean of each channel of an image as stored, in the file's encoding
 * (codes / 255 or / 65535, half and float as they are; no colour
 * conversion), over the finite values: what a renderer's lookups of the
 * level return, and what maketx records. Straight colour counts times its
 * alpha, since texture systems hand colour out premultiplied (OpenImageIO's
 * associates straight alpha as it reads). Integers summed exactly; floats a
 * row at a time in double, the rows added in order. */
static void stored_mean(const tk_image *img, double mean[4]) {
  const int nc = img->channels, straight = img->alpha == TK_ALPHA_STRAIGHT;
  double sum[4] = {0}, count[4] = {0};
  const int integer = img->format == TK_FORMAT_U8 || img->format == TK_FORMAT_U16;
  const double top = img->format == TK_FORMAT_U8 ? 255.0 : 65535.0;
  for (int32_t y = 0; y < img->height; y++) {
    const void *row = tk_image_row(img, y);
    if (integer) {
      uint64_t rs[4] = {0};
      if (img->format == TK_FORMAT_U8) row_sums_uint8_t(row, img->width, nc, straight, rs);
      else row_sums_uint16_t(row, img->width, nc, straight, rs);
      for (int c = 0; c < nc; c++)
        sum[c] += (double)rs[c] / (straight && c < nc - 1 ? top * top : top), count[c] += img->width;
      continue;
    }
    double rs[4] = {0}, rn[4] = {0};
    for (int32_t x = 0; x < img->width; x++) {
      float v[4];
      for (int c = 0; c < nc; c++)
        v[c] = img->format == TK_FORMAT_F16 ? tk_half_to_float(((const uint16_t *)row)[(size_t)x * nc + c])
                                            : ((const float *)row)[(size_t)x * nc + c];
      for (int c = 0; c < nc; c++) {
        const double d = (double)v[c] * (straight && c < nc - 1 ? v[nc - 1] : 1.0f);
        if (isfinite(d)) rs[c] += d, rn[c] += 1;
      }
    }
    for (int c = 0; c < nc; c++) sum[c] += rs[c], count[c] += rn[c];
  }
  for (int c = 0; c < 4; c++) mean[c] = c < nc && count[c] > 0 ? sum[c] / count[c] : 0;
}

void tk__tex_meta_make(const tk_image *level0, const tk_mip_write_opts *opts, int pixels, tk__tex_meta *m) {
  memset(m, 0, sizeof *m);
  m->textureformat = opts->texture_format == TK_TEXTURE_LATLONG ? "LatLong Environment" : "Plain Texture";
  snprintf(m->wrapmodes, sizeof m->wrapmodes, "%s,%s", tk__wrap_oiio_name(opts->wrap_s),
           tk__wrap_oiio_name(opts->wrap_t));
  if (pixels && !opts->no_average) {
    double mean[4];
    stored_mean(level0, mean);
    for (int c = 0; c < level0->channels; c++) {
      const size_t n = strlen(m->average);
      snprintf(m->average + n, sizeof m->average - n, "%s%.6g", c ? "," : "", mean[c]);
    }
  }
  if (pixels) tk__pixels_sha1(NULL, level0, m->sha1);
  m->colorspace = tk__colorspace_oiio_name(level0->colorspace);
  /* maketx's keys in the TIFF description, which OpenImageIO's TIFF reader
   * takes back as attributes; the colour space too, since TIFF has no tag
   * for linear or ACEScg */
  const char *user = NULL; /* the caller's ImageDescription comes first (OpenImageIO takes the hints out) */
  for (int i = 0; i < opts->num_attrs; i++)
    if (!strcmp(opts->attrs[i].name, "ImageDescription")) user = opts->attrs[i].value;
  const int un = user ? snprintf(m->description, sizeof m->description, "%s", user) : 0;
  const size_t at = un < 0 ? 0 : (size_t)un < sizeof m->description ? (size_t)un : sizeof m->description - 1;
  snprintf(m->description + at, sizeof m->description - at, "%s%s%s%s%s%s%s%s",
           at && (*m->sha1 || *m->average) ? " " : "", *m->sha1 ? "oiio:SHA-1=" : "", m->sha1,
           *m->sha1 && *m->average ? " " : "", *m->average ? "oiio:AverageColor=" : "", m->average,
           m->colorspace ? " oiio:ColorSpace=" : "", m->colorspace ? m->colorspace : "");
  /* OpenImageIO's texture system trusts the oiio:* hints (average colour,
   * SHA-1) only of files whose Software starts with "maketx" or
   * "OpenImageIO": ours follow maketx's conventions and say so first */
  snprintf(m->software, sizeof m->software, "maketx-compatible texkit %s%s%s", tk_version(),
           opts->options ? " : " : "", opts->options ? opts->options : "");
}

