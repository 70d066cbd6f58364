// OpenImageIO's texture system reads texmip's files as one mip-mapped
// texture: every level's texels as we made them, the texture format and our
// wrap modes. C++ because that API is C++.
#include "texkit/texkit.h"

#include <OpenImageIO/texture.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <unistd.h>
#include <vector>

using namespace OIIO;

static int failures = 0;
#define EXPECT(cond)                                                           \
  do {                                                                         \
    if (!(cond)) {                                                             \
      std::fprintf(stderr, "%s:%d: EXPECT(%s) failed\n", __FILE__, __LINE__, #cond); \
      failures++;                                                              \
    }                                                                          \
  } while (0)

// A renderer's "averagecolor" query agrees with its own lookups: the
// texture system's averagecolor and averagealpha equal the mean of the
// texels it returns for level 0 (as floats, alpha associated as it hands
// them out).
static void check_average(TextureSystem *ts, const char *path, const tk_image &l0) {
  ustring name(path);
  const int nc = l0.channels;
  std::vector<float> texels((size_t)l0.width * l0.height * nc);
  TextureOpt opt;
  EXPECT(ts->get_texels(name, opt, 0, 0, l0.width, 0, l0.height, 0, 1, 0, nc, TypeDesc::FLOAT, texels.data()));
  double mean[4] = {0};
  for (size_t i = 0; i < texels.size(); i++) mean[i % nc] += texels[i];
  for (int ch = 0; ch < nc; ch++) mean[ch] /= (double)l0.width * l0.height;
  float avg[4] = {-1, -1, -1, -1};
  const int ncol = nc - (l0.alpha != TK_ALPHA_NONE);
  EXPECT(ts->get_texture_info(name, 0, ustring("averagecolor"), TypeDesc(TypeDesc::FLOAT, ncol), avg));
  if (ncol < nc) EXPECT(ts->get_texture_info(name, 0, ustring("averagealpha"), TypeDesc::FLOAT, &avg[ncol]));
  for (int ch = 0; ch < nc; ch++) {
    if (std::abs(avg[ch] - mean[ch]) > 1e-4)
      std::fprintf(stderr, "  %s: averagecolor[%d] %g, mean of the lookups %g\n", path, ch, avg[ch], mean[ch]);
    EXPECT(std::abs(avg[ch] - mean[ch]) <= 1e-4);
  }
}

static int check_file(const char *path, const tk_mip_chain &c, const char *wraps) {
  TextureSystem *ts = TextureSystem::create(false);
  ustring name(path);
  check_average(ts, path, c.levels[0]);
  int nlevels = 0;
  // the levels the texture system sees, and their texels
  for (int k = 0; k < c.num_levels; k++) {
    const tk_image &l = c.levels[k];
    std::vector<unsigned char> texels((size_t)l.width * l.height * l.channels);
    TextureOpt opt;
    bool ok = ts->get_texels(name, opt, k, 0, l.width, 0, l.height, 0, 1, 0, l.channels, TypeDesc::UINT8,
                             texels.data());
    EXPECT(ok);
    if (!ok) {
      std::fprintf(stderr, "  %s level %d: %s\n", path, k, ts->geterror().c_str());
      break;
    }
    nlevels++;
    bool same = true;
    for (int y = 0; y < l.height && same; y++)
      same = !std::memcmp(texels.data() + (size_t)y * l.width * l.channels, tk_image_row(&l, y),
                          (size_t)l.width * l.channels);
    if (!same) std::fprintf(stderr, "  %s level %d: texels differ\n", path, k);
    EXPECT(same);
  }
  EXPECT(nlevels == c.num_levels);
  ustring fmt;
  EXPECT(ts->get_texture_info(name, 0, ustring("textureformat"), TypeDesc::STRING, &fmt) &&
         fmt == "Plain Texture");
  ustring w;
  EXPECT(ts->get_texture_info(name, 0, ustring("wrapmodes"), TypeDesc::STRING, &w) && w == wraps);
  TextureSystem::destroy(ts);
  return 0;
}

int main() {
  // a 90x60 RGBA image with straight alpha: 7 levels down to 1x1
  tk_image img;
  if (tk_image_alloc(nullptr, 90, 60, 4, TK_FORMAT_U8, &img)) return 1;
  img.colorspace = TK_COLOR_SRGB;
  img.alpha = TK_ALPHA_STRAIGHT;
  auto *p = static_cast<unsigned char *>(img.data);
  for (int i = 0; i < 90 * 60; i++)
    for (int c = 0; c < 4; c++) p[4 * i + c] = (unsigned char)(c == 3 ? 255 : (i * (7 + c * 5)) & 0xff);
  tk_mip_opts o;
  tk_mip_opts_init(&o);
  o.filter = TK_MIP_LANCZOS3;
  o.wrap_s = TK_WRAP_REPEAT;
  tk_mip_chain c;
  if (tk_mip_build(nullptr, &img, &o, &c)) return 1;
  const char *t = std::getenv("TK_TEST_TMP");
  std::string path = std::string(t && *t ? t : "/tmp") + "/oiio-texture-" + std::to_string(getpid()) + ".tx";
  tk_mip_write_opts wo;
  tk_mip_write_opts_init(&wo);
  wo.wrap_s = TK_WRAP_REPEAT;
  wo.wrap_t = TK_WRAP_CLAMP;
  EXPECT(tk_mip_write(nullptr, path.c_str(), &c, &wo) == TK_OK);
  check_file(path.c_str(), c, "periodic,clamp");
  unlink(path.c_str());
  tk_mip_chain_free(nullptr, &c);
  tk_image_free(nullptr, &img);

  // a float, premultiplied chain as EXR (OpenEXR's C API): the texture
  // system's texels of every level match ours to half precision
  if (tk_image_alloc(nullptr, 70, 50, 4, TK_FORMAT_F32, &img)) return 1;
  img.colorspace = TK_COLOR_LINEAR;
  img.alpha = TK_ALPHA_PREMULTIPLIED;
  auto *f = static_cast<float *>(img.data);
  for (int i = 0; i < 70 * 50; i++) {
    float a = (i % 5) / 4.0f;
    for (int ch = 0; ch < 3; ch++) f[4 * i + ch] = a * (float)((i * (3 + ch)) % 17) / 4;
    f[4 * i + 3] = a;
  }
  if (tk_mip_build(nullptr, &img, &o, &c)) return 1;
  std::string exr = std::string(t && *t ? t : "/tmp") + "/oiio-texture-" + std::to_string(getpid()) + ".exr";
  wo.wrap_t = TK_WRAP_MIRROR;
  EXPECT(tk_mip_write(nullptr, exr.c_str(), &c, &wo) == TK_OK);
  TextureSystem *ts = TextureSystem::create(false);
  ustring name(exr);
  for (int k = 0; k < c.num_levels; k++) {
    const tk_image &l = c.levels[k];
    std::vector<float> texels((size_t)l.width * l.height * 4);
    TextureOpt opt;
    bool ok = ts->get_texels(name, opt, k, 0, l.width, 0, l.height, 0, 1, 0, 4, TypeDesc::FLOAT, texels.data());
    EXPECT(ok);
    if (!ok) break;
    double worst = 0;
    for (int y = 0; y < l.height; y++) {
      const float *row = static_cast<const float *>(tk_image_row(&l, y));
      for (int i = 0; i < l.width * 4; i++) {
        double e = std::abs(texels[(size_t)y * l.width * 4 + i] - row[i]) / (1.0 + std::abs(row[i]));
        if (e > worst) worst = e;
      }
    }
    if (worst > 1e-3) std::fprintf(stderr, "  exr level %d off by %g\n", k, worst);
    EXPECT(worst <= 1e-3);
  }
  ustring w;
  EXPECT(ts->get_texture_info(name, 0, ustring("wrapmodes"), TypeDesc::STRING, &w) && w == "periodic,mirror");
  check_average(ts, exr.c_str(), c.levels[0]);
  TextureSystem::destroy(ts);
  unlink(exr.c_str());
  tk_mip_chain_free(nullptr, &c);
  tk_image_free(nullptr, &img);
  // 8-bit sRGB with straight alpha, partly transparent: the average is of
  // the stored codes (not linear light), colour associated with alpha as the
  // texture system hands it out
  if (tk_image_alloc(nullptr, 80, 40, 4, TK_FORMAT_U8, &img)) return 1;
  img.colorspace = TK_COLOR_SRGB;
  img.alpha = TK_ALPHA_STRAIGHT;
  p = static_cast<unsigned char *>(img.data);
  for (int i = 0; i < 80 * 40; i++)
    for (int ch = 0; ch < 4; ch++) p[4 * i + ch] = (unsigned char)(ch == 3 ? 60 + (i % 3) * 90 : 40 + (i * (3 + ch)) % 200);
  if (tk_mip_build(nullptr, &img, nullptr, &c)) return 1;
  EXPECT(tk_mip_write(nullptr, path.c_str(), &c, nullptr) == TK_OK);
  ts = TextureSystem::create(false);
  check_average(ts, path.c_str(), c.levels[0]);
  TextureSystem::destroy(ts);
  unlink(path.c_str());
  tk_mip_chain_free(nullptr, &c);
  tk_image_free(nullptr, &img);
  std::fprintf(stderr, "oiio texture system: %s\n", failures ? "FAILED" : "ok");
  return failures ? 1 : 0;
}
