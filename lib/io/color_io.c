/* Colour conversions when texkit is built without OpenColorIO: the built-in
 * spaces through the core's exact formulas; named config spaces unavailable. */
#include "internal_io.h"
#include "texkit/io.h"

#if !TK_HAVE_OCIO
#include <stdlib.h>
#include <string.h>

int tk_io_has_ocio(void) { return 0; }

const char *tk_color_config_name(void) { return "built-in"; }

tk_status tk_color_convert(const tk_ctx *ctx, tk_image *image, const char *from, const char *to) {
  if (!image || !from || !to) return TK_ERR_INVALID_ARG;
  const char *env = getenv("OCIO");
  if (env && *env)
    return tk__fail(ctx, TK_ERR_NO_BRIDGE, "%s ($OCIO): texkit was built without OpenColorIO", env);
  tk_colorspace a, b;
  const char *names[2] = {from, to};
  tk_colorspace *cs[2] = {&a, &b};
  for (int i = 0; i < 2; i++)
    if (tk_colorspace_parse(names[i], cs[i]) || *cs[i] == TK_COLOR_UNKNOWN)
      return tk__fail(ctx, TK_ERR_COLOR,
                      "colour space '%s' is not built in (sRGB, linear, ACEScg, raw), and this "
                      "texkit has no OpenColorIO to read a $OCIO config", names[i]);
  if (image->format != TK_FORMAT_F32)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "colour: a float32 image is expected");
  tk_image src = *image, dst = *image;
  src.colorspace = a;
  dst.colorspace = b;
  /* tk_image_convert reads and writes a row at a time, so in place is safe */
  return tk_image_convert(ctx, &src, &dst);
}
#endif
