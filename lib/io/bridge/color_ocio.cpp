// Colour-space conversions through OpenColorIO. With $OCIO set, names are
// looked up in that config; without it, in texkit's built-in spaces, built as
// OCIO transforms on a raw config (Debian's OCIO 2.1 has no built-in configs).
#include "internal_io.h"
#include "texkit/io.h"

#include <OpenColorIO/OpenColorIO.h>

#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

namespace OCIO = OCIO_NAMESPACE;

namespace {

const char *ocio_env() {
  const char *e = std::getenv("OCIO");
  return e && *e ? e : nullptr;
}

// Built-in: decode `cs` to linear Rec.709 (forward) or encode (inverse).
void append_to_linear(OCIO::GroupTransformRcPtr &g, tk_colorspace cs, bool inverse) {
  if (cs == TK_COLOR_SRGB) {
    auto t = OCIO::ExponentWithLinearTransform::Create();
    const double gamma[4] = {2.4, 2.4, 2.4, 1.0};
    const double offset[4] = {0.055, 0.055, 0.055, 0.0};
    t->setGamma(gamma);
    t->setOffset(offset);
    t->setNegativeStyle(OCIO::NEGATIVE_MIRROR);
    t->setDirection(inverse ? OCIO::TRANSFORM_DIR_INVERSE : OCIO::TRANSFORM_DIR_FORWARD);
    g->appendTransform(t);
  } else if (cs == TK_COLOR_ACESCG) {
    double m3[9], m44[16] = {0};
    tk_color_matrix(inverse ? TK_COLOR_LINEAR : TK_COLOR_ACESCG,
                    inverse ? TK_COLOR_ACESCG : TK_COLOR_LINEAR, m3);
    for (int r = 0; r < 3; r++)
      for (int c = 0; c < 3; c++) m44[r * 4 + c] = m3[r * 3 + c];
    m44[15] = 1.0;
    auto t = OCIO::MatrixTransform::Create();
    t->setMatrix(m44);
    g->appendTransform(t);
  }
}

tk_status builtin_processor(const tk_ctx *ctx, const char *from, const char *to,
                            OCIO::ConstProcessorRcPtr *proc) {
  tk_colorspace a, b;
  if (tk_colorspace_parse(from, &a) || a == TK_COLOR_UNKNOWN)
    return tk__fail(ctx, TK_ERR_COLOR,
                    "colour space '%s' is not built in (sRGB, linear, ACEScg, raw); set $OCIO "
                    "to a config that has it", from);
  if (tk_colorspace_parse(to, &b) || b == TK_COLOR_UNKNOWN)
    return tk__fail(ctx, TK_ERR_COLOR,
                    "colour space '%s' is not built in (sRGB, linear, ACEScg, raw); set $OCIO "
                    "to a config that has it", to);
  if ((a == TK_COLOR_DATA) != (b == TK_COLOR_DATA))
    return tk__fail(ctx, TK_ERR_COLOR, "cannot convert between '%s' and '%s': raw data is not colour",
                    from, to);
  auto g = OCIO::GroupTransform::Create();
  if (a != b) {
    append_to_linear(g, a, false);
    append_to_linear(g, b, true);
  }
  *proc = OCIO::Config::CreateRaw()->getProcessor(g);
  return TK_OK;
}

tk_status convert_impl(const tk_ctx *ctx, tk_image *img, const char *from, const char *to) {
  if (tk_image_validate(img) || img->format != TK_FORMAT_F32)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "colour: a float32 image is expected");
  OCIO::ConstProcessorRcPtr proc;
  if (const char *env = ocio_env()) {
    OCIO::ConstConfigRcPtr config;
    try {
      config = OCIO::Config::CreateFromEnv();
    } catch (const OCIO::Exception &e) {
      return tk__fail(ctx, TK_ERR_COLOR, "%s ($OCIO): %s", env, e.what());
    }
    for (const char *name : {from, to})
      if (!config->getColorSpace(name))
        return tk__fail(ctx, TK_ERR_COLOR, "%s ($OCIO): no colour space or role '%s'", env, name);
    try {
      proc = config->getProcessor(from, to);
    } catch (const OCIO::Exception &e) {
      return tk__fail(ctx, TK_ERR_COLOR, "%s ($OCIO): %s to %s: %s", env, from, to, e.what());
    }
  } else {
    tk_status s = builtin_processor(ctx, from, to, &proc);
    if (s) return s;
  }
  if (proc->isNoOp()) return TK_OK;
  auto cpu = proc->getOptimizedCPUProcessor(OCIO::BIT_DEPTH_F32, OCIO::BIT_DEPTH_F32,
                                            OCIO::OPTIMIZATION_DEFAULT);
  const size_t stride = tk_image_stride(img);
  if (img->channels >= 3) {
    OCIO::PackedImageDesc desc(img->data, img->width, img->height, img->channels,
                               OCIO::BIT_DEPTH_F32, sizeof(float),
                               (ptrdiff_t)(sizeof(float) * img->channels), (ptrdiff_t)stride);
    if (img->channels == 4 && img->alpha == TK_ALPHA_NONE) {
      // four data-free colour channels: only the first three are colour
      OCIO::PackedImageDesc rgb(img->data, img->width, img->height, 3, OCIO::BIT_DEPTH_F32,
                                sizeof(float), (ptrdiff_t)(sizeof(float) * 4), (ptrdiff_t)stride);
      cpu->apply(rgb);
    } else {
      cpu->apply(desc);
    }
    return TK_OK;
  }
  // grey (and grey + alpha): through RGB, keeping the mean of the result
  std::vector<float> row((size_t)img->width * 3);
  for (int32_t y = 0; y < img->height; y++) {
    float *p = static_cast<float *>(tk_image_row(img, y));
    for (int32_t x = 0; x < img->width; x++)
      row[3 * x] = row[3 * x + 1] = row[3 * x + 2] = p[x * img->channels];
    OCIO::PackedImageDesc desc(row.data(), img->width, 1, 3);
    cpu->apply(desc);
    for (int32_t x = 0; x < img->width; x++)
      p[x * img->channels] = (row[3 * x] + row[3 * x + 1] + row[3 * x + 2]) / 3.0f;
  }
  return TK_OK;
}

} // namespace

extern "C" {

int tk_io_has_ocio(void) { return 1; }

const char *tk_color_config_name(void) {
  const char *e = ocio_env();
  return e ? e : "built-in";
}

tk_status tk_color_convert(const tk_ctx *ctx, tk_image *image, const char *from, const char *to) {
  if (!image || !from || !to) return TK_ERR_INVALID_ARG;
  try {
    return convert_impl(ctx, image, from, to);
  } catch (const std::bad_alloc &) {
    return tk__fail(ctx, TK_ERR_NO_MEMORY, "colour: out of memory");
  } catch (const std::exception &e) {
    return tk__fail(ctx, TK_ERR_COLOR, "colour %s to %s: %s", from, to, e.what());
  } catch (...) {
    return tk__fail(ctx, TK_ERR_INTERNAL, "colour %s to %s: unexpected error", from, to);
  }
}

} // extern "C"
