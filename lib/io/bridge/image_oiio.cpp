// Image files through OpenImageIO. C++ stays in this file; every entry point
// catches every exception and returns a status.
#include "internal_io.h"
#include "texkit/io.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>

#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <new>
#include <string>
#include <vector>

using namespace OIIO;

namespace {

bool to_tk_format(TypeDesc t, tk_format *f) {
  switch (t.basetype) {
  case TypeDesc::UINT8: *f = TK_FORMAT_U8; return true;
  case TypeDesc::UINT16: *f = TK_FORMAT_U16; return true;
  case TypeDesc::HALF: *f = TK_FORMAT_F16; return true;
  default: *f = TK_FORMAT_F32; return t.basetype == TypeDesc::FLOAT;
  }
}

TypeDesc to_typedesc(tk_format f) {
  switch (f) {
  case TK_FORMAT_U8: return TypeDesc::UINT8;
  case TK_FORMAT_U16: return TypeDesc::UINT16;
  case TK_FORMAT_F16: return TypeDesc::HALF;
  default: return TypeDesc::FLOAT;
  }
}

// OpenImageIO's messages often start with the file name or end in a newline;
// keep one clean line.
std::string clean(std::string msg, const char *path) {
  while (!msg.empty() && (msg.back() == '\n' || msg.back() == ' ')) msg.pop_back();
  size_t nl = msg.find('\n');
  if (nl != std::string::npos) msg = msg.substr(0, nl);
  std::string p = path;
  for (const std::string &prefix : {p + ": ", "\"" + p + "\": "})
    if (msg.compare(0, prefix.size(), prefix) == 0) msg = msg.substr(prefix.size());
  const std::string suffix = " (\"" + p + "\")"; // libjpeg's messages through OpenImageIO
  if (msg.size() > suffix.size() && msg.compare(msg.size() - suffix.size(), suffix.size(), suffix) == 0)
    msg.erase(msg.size() - suffix.size());
  if (msg.empty()) msg = "unreadable";
  return msg;
}

// Fills the header part of a view from the file's spec. Logs and returns a
// status for what texkit cannot hold.
tk_status spec_to_view(const tk_ctx *ctx, const char *path, const ImageSpec &spec,
                       tk_image *v) {
  std::memset(v, 0, sizeof *v);
  if (spec.depth > 1)
    return tk__fail(ctx, TK_ERR_UNSUPPORTED, "%s: volume images (depth %d) are not supported",
                    path, spec.depth);
  int nch = spec.nchannels;
  if (nch < 1) return tk__fail(ctx, TK_ERR_BAD_FILE, "%s: no channels", path);
  if (nch > 4) {
    tk_log(ctx, TK_LOG_WARNING, "%s: %d channels; reading the first 4", path, nch);
    nch = 4;
  }
  if (!to_tk_format(spec.format, &v->format))
    tk_log(ctx, TK_LOG_INFO, "%s: %s values read as f32", path, spec.format.c_str());
  size_t bytes;
  tk_status s = tk__image_check_size_of(ctx, path, spec.width, spec.height, nch, v->format, &bytes);
  if (s) return s;
  v->width = spec.width;
  v->height = spec.height;
  v->channels = nch;
  if (spec.alpha_channel >= 0 && spec.alpha_channel < nch) {
    if (spec.alpha_channel == nch - 1)
      v->alpha = spec.get_int_attribute("oiio:UnassociatedAlpha", 0) ? TK_ALPHA_STRAIGHT
                                                                     : TK_ALPHA_PREMULTIPLIED;
    else
      tk_log(ctx, TK_LOG_WARNING, "%s: alpha is channel %d, not the last; read as colour", path,
             spec.alpha_channel);
  }
  std::string cs = spec.get_string_attribute("oiio:ColorSpace");
  // TIFF has no tag for linear or ACEScg: mip files keep the name in their
  // description, beside maketx's keys ("oiio:ColorSpace=ACEScg")
  const std::string desc = spec.get_string_attribute("ImageDescription");
  const size_t at = desc.find("oiio:ColorSpace=");
  if (at != std::string::npos && (cs.empty() || cs == "sRGB")) {
    const size_t from = at + 16, end = desc.find(' ', from);
    cs = desc.substr(from, end == std::string::npos ? std::string::npos : end - from);
  }
  tk_colorspace tag = TK_COLOR_UNKNOWN;
  if (!cs.empty() && tk_colorspace_parse(cs.c_str(), &tag) != TK_OK) tag = TK_COLOR_UNKNOWN;
  v->colorspace = tag;
  return TK_OK;
}

// Opens for reading, asking readers to keep unassociated alpha as stored.
std::unique_ptr<ImageInput> open_input(const tk_ctx *ctx, const char *path, tk_status *s) {
  *s = tk__check_readable(ctx, path);
  if (!*s) *s = tk__dds_check(ctx, path); // claimed sizes against the file's
  if (*s) return nullptr;
  ImageSpec config;
  config.attribute("oiio:UnassociatedAlpha", 1);
  auto in = ImageInput::open(path, &config);
  if (!in) {
    std::string err = clean(OIIO::geterror(), path);
    *s = tk__fail(ctx, TK_ERR_BAD_FILE, "%s: %s", path, err.c_str());
  }
  return in;
}

// Reads MIP level `level` of the first subimage of an open file.
tk_status read_level(const tk_ctx *ctx, const char *path, ImageInput *in, int level, tk_image *out,
                     bool pixels) {
  tk_status s;
  if (level > 0 && !in->seek_subimage(0, level)) {
    (void)in->geterror();
    return TK_ERR_NOT_FOUND;
  }
  tk_image v;
  s = spec_to_view(ctx, path, in->spec(), &v);
  if (s || !pixels) {
    *out = v;
    out->data = nullptr;
    return s;
  }
  struct stat fs; // the claimed size against the file's, before allocating it
  if (stat(path, &fs) != 0) return tk__fail(ctx, TK_ERR_IO, "%s: %s", path, strerror(errno));
  s = tk__check_claim(ctx, path, (uint64_t)v.width * (uint64_t)v.height * (uint64_t)v.channels * tk_format_size(v.format),
                      (uint64_t)fs.st_size);
  if (s) return s;
  tk_image img;
  s = tk_image_alloc(ctx, v.width, v.height, v.channels, v.format, &img);
  if (s) return s;
  img.alpha = v.alpha;
  img.colorspace = v.colorspace;
  const tk_ctx *c = tk__ctx(ctx);
  in->threads(c->threads);
  // In bands of rows, so that progress shows and a cancel is honoured
  // between bands; a band is large enough (>= 64 rows, ~1/16 of the image)
  // for the decoders' own threading to pay.
  const ImageSpec &spec = in->spec();
  int band = std::max(64, (v.height + 15) / 16);
  if (spec.tile_height > 0) band = (band + spec.tile_height - 1) / spec.tile_height * spec.tile_height;
  const size_t stride = tk_image_stride(&img);
  (void)in->geterror(); // what opening said; from here a message means a damaged file
  for (int y0 = 0; y0 < v.height; y0 += band) {
    int y1 = std::min(v.height, y0 + band);
    char *dst = static_cast<char *>(img.data) + (size_t)y0 * stride;
    // tiled files are read by tiles (OpenImageIO 2.4's scanline emulation
    // divides by zero on some of them); bands are whole rows of tiles
    bool ok = spec.tile_width > 0
                  ? in->read_tiles(0, level, spec.x, spec.x + v.width, spec.y + y0, spec.y + y1, spec.z,
                                   spec.z + std::max(1, spec.depth), 0, v.channels, to_typedesc(v.format),
                                   dst, AutoStride, (stride_t)stride, AutoStride)
                  : in->read_scanlines(0, level, spec.y + y0, spec.y + y1, 0, 0, v.channels,
                                       to_typedesc(v.format), dst, AutoStride, (stride_t)stride);
    std::string err = in->geterror();
    if (!ok) {
      tk_image_free(ctx, &img);
      return tk__fail(ctx, TK_ERR_BAD_FILE, "%s: %s", path, clean(err, path).c_str());
    }
    // a reader that went on past damage (libjpeg's "Premature end of JPEG
    // file", "Corrupt JPEG data") returns true and leaves the message
    if (!err.empty() && tk__corrupt(ctx, "%s: %s", path, clean(err, path).c_str())) {
      tk_image_free(ctx, &img);
      return TK_ERR_BAD_FILE;
    }
    if (tk__progress(ctx, (double)y1 / v.height)) {
      tk_image_free(ctx, &img);
      return TK_ERR_CANCELLED;
    }
  }
  *out = img;
  return TK_OK;
}

tk_status read_impl(const tk_ctx *ctx, const char *path, tk_image *out, bool pixels) {
  tk_status s;
  auto in = open_input(ctx, path, &s);
  if (!in) return s;
  s = read_level(ctx, path, in.get(), 0, out, pixels);
  in->close();
  return s;
}

tk_status read_mip_impl(const tk_ctx *ctx, const char *path, tk_mip_chain *out) {
  tk_status s;
  auto in = open_input(ctx, path, &s);
  if (!in) return s;
  for (int k = 0; k < TK_MAX_LEVELS; k++) {
    s = read_level(ctx, path, in.get(), k, &out->levels[k], true);
    if (s == TK_ERR_NOT_FOUND && k > 0) break;
    if (s) {
      in->close();
      tk_mip_chain_free(ctx, out);
      return s;
    }
    out->num_levels = k + 1;
  }
  in->close();
  return TK_OK;
}

bool is_ext(const char *ext, std::initializer_list<const char *> list) {
  for (const char *e : list)
    if (std::strcmp(ext, e) == 0) return true;
  return false;
}

// What a format can hold: EXR stores premultiplied alpha and no 8/16-bit
// integers; HDR and JPEG hold no alpha; HDR holds RGB float only. `prep`
// points at the image or at a converted copy it owns.
struct prepared {
  tk_image conv = {};
  const tk_image *img = nullptr;
  tk_format file_format = TK_FORMAT_NONE;
};

tk_status prepare(const tk_ctx *ctx, const char *path, const char *ext, const tk_image *image,
                  tk_format want, bool has_alpha_support, prepared *p) {
  int channels = image->channels;
  tk_alpha alpha = image->alpha;
  tk_format format = image->format;
  bool exr = is_ext(ext, {"exr", "sxr", "mxr"});
  bool hdr = is_ext(ext, {"hdr", "rgbe"});
  if (hdr || (alpha != TK_ALPHA_NONE && !has_alpha_support)) {
    if (alpha != TK_ALPHA_NONE)
      tk_log(ctx, TK_LOG_WARNING, "%s: this format holds no alpha; alpha dropped", path);
    channels -= alpha != TK_ALPHA_NONE;
    alpha = TK_ALPHA_NONE;
  }
  if (hdr) {
    channels = 3;
    format = TK_FORMAT_F32;
  }
  // libjpeg ends the process (exit) on larger images: refuse them here
  if (is_ext(ext, {"jpg", "jpeg", "jpe"}) && (image->width > 65500 || image->height > 65500))
    return tk__fail(ctx, TK_ERR_UNSUPPORTED, "%s: JPEG holds at most 65500 pixels a side, not %dx%d",
                    path, image->width, image->height);
  if (exr && alpha == TK_ALPHA_STRAIGHT) alpha = TK_ALPHA_PREMULTIPLIED;
  if (exr && (format == TK_FORMAT_U8 || format == TK_FORMAT_U16)) format = TK_FORMAT_F16;
  if (exr && alpha == TK_ALPHA_PREMULTIPLIED && image->alpha == TK_ALPHA_STRAIGHT &&
      format == TK_FORMAT_F16)
    format = TK_FORMAT_F32; // premultiply at full precision; stored as half below
  p->img = image;
  if (channels != image->channels || alpha != image->alpha || format != image->format) {
    tk_status s = tk_image_convert_new(ctx, image, format, channels, image->colorspace, alpha, &p->conv);
    if (s) return s;
    p->img = &p->conv;
  }
  p->file_format = want ? want : p->img->format;
  if (exr && image->format != TK_FORMAT_F32 && !want) p->file_format = TK_FORMAT_F16;
  if (exr && (p->file_format == TK_FORMAT_U8 || p->file_format == TK_FORMAT_U16))
    p->file_format = TK_FORMAT_F16;
  return TK_OK;
}

ImageSpec make_spec(const tk_image *img, tk_format file_format, const char *ext,
                    const char *compression, int quality) {
  ImageSpec spec(img->width, img->height, img->channels, to_typedesc(file_format));
  if (img->alpha != TK_ALPHA_NONE) spec.alpha_channel = img->channels - 1;
  if (img->alpha == TK_ALPHA_STRAIGHT) spec.attribute("oiio:UnassociatedAlpha", 1);
  static const char *cs_names[] = {nullptr, "Raw", "sRGB", "Linear", "ACEScg"};
  if (img->colorspace != TK_COLOR_UNKNOWN) spec.attribute("oiio:ColorSpace", cs_names[img->colorspace]);
  if (compression)
    spec.attribute("compression", compression);
  else if (is_ext(ext, {"exr", "sxr", "mxr", "tif", "tiff", "tx"}))
    spec.attribute("compression", "zip");
  if (is_ext(ext, {"jpg", "jpeg"})) spec.attribute("Compression", "jpeg:" + std::to_string(quality ? quality : 95));
  return spec;
}

// Writes rows in bands with progress between them (whole images for tiled
// outputs). Returns false on failure; *cancelled says whether it was asked.
bool write_rows(const tk_ctx *ctx, ImageOutput *out, const ImageSpec &spec, const tk_image *img,
                double done0, double share, bool *cancelled) {
  const size_t stride = tk_image_stride(img);
  const bool bands = spec.tile_width == 0;
  const int band = bands ? std::max(64, (img->height + 15) / 16) : img->height;
  bool ok = true;
  for (int y0 = 0; ok && y0 < img->height; y0 += band) {
    int y1 = std::min(img->height, y0 + band);
    const char *rows = static_cast<const char *>(img->data) + (size_t)y0 * stride;
    ok = bands ? out->write_scanlines(y0, y1, 0, to_typedesc(img->format), rows, AutoStride, (stride_t)stride)
               : out->write_image(to_typedesc(img->format), rows, AutoStride, (stride_t)stride);
    if (ok && tk__progress(ctx, done0 + share * y1 / img->height)) *cancelled = true, ok = false;
  }
  return ok;
}

tk_status finish(const tk_ctx *ctx, const char *path, ImageOutput *out, bool ok, bool cancelled, char *tmp) {
  ok = out->close() && ok;
  if (!ok) {
    std::string err = cancelled ? "" : clean(out->geterror(), tmp);
    tk__tmp_discard(ctx, tmp);
    if (cancelled) return TK_ERR_CANCELLED;
    return tk__fail(ctx, TK_ERR_IO, "%s: %s", path, err.c_str());
  }
  return tk__tmp_commit(ctx, tmp, path);
}

tk_status write_impl(const tk_ctx *ctx, const char *path, const tk_image *image,
                     const tk_write_opts *opts) {
  if (tk_image_validate(image))
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "%s: invalid image view", path);
  tk_write_opts defaults;
  tk_write_opts_init(&defaults);
  if (!opts) opts = &defaults;
  char ext[16];
  tk__extension(path, ext, sizeof ext);
  auto out = ImageOutput::create(path);
  if (!out) {
    OIIO::geterror();
    return tk__fail(ctx, TK_ERR_UNSUPPORTED, "%s: no image format writes '.%s' files", path, ext);
  }
  prepared p;
  tk_status s = prepare(ctx, path, ext, image, opts->format, out->supports("alpha"), &p);
  if (s) return s;
  ImageSpec spec = make_spec(p.img, p.file_format, ext, opts->compression, opts->quality);
  if (opts->options) { // the same Software as the mip writers record (meta.c)
    tk_mip_write_opts mo;
    tk_mip_write_opts_init(&mo);
    mo.options = opts->options;
    tk__tex_meta meta;
    tk__tex_meta_make(p.img, &mo, 0, &meta);
    spec.attribute("Software", meta.software);
  }
  char *tmp = nullptr;
  if ((s = tk__tmp_create(ctx, path, &tmp))) {
    tk_image_free(ctx, &p.conv);
    return s;
  }
  bool cancelled = false;
  // JPEG is made in memory and written by us: on a write error (a full
  // disk) libjpeg would end the process with exit() and a raw message
  const bool in_memory = is_ext(ext, {"jpg", "jpeg", "jpe"});
  std::vector<unsigned char> bytes;
  std::unique_ptr<Filesystem::IOVecOutput> mem;
  if (in_memory) {
    mem.reset(new Filesystem::IOVecOutput(bytes));
    out->set_ioproxy(mem.get());
  }
  bool ok = out->open(tmp, spec) && write_rows(ctx, out.get(), spec, p.img, 0, 1, &cancelled);
  tk_image_free(ctx, &p.conv);
  if (!in_memory) return finish(ctx, path, out.get(), ok, cancelled, tmp);
  ok = out->close() && ok;
  if (!ok) return finish(ctx, path, out.get(), ok, cancelled, tmp);
  if ((s = tk__write_whole(ctx, path, tmp, bytes.data(), bytes.size()))) {
    tk__tmp_discard(ctx, tmp);
    return s;
  }
  return tk__tmp_commit(ctx, tmp, path);
}

tk_status write_mip_impl(const tk_ctx *ctx, const char *path, const tk_mip_chain *chain,
                         const tk_mip_write_opts *opts) {
  char ext[16];
  tk__extension(path, ext, sizeof ext);
  // .tx is TIFF (OpenImageIO reads it so, but registers no writer for it)
  auto out = ImageOutput::create(is_ext(ext, {"tx"}) ? "tiff" : path);
  // TIFF takes the levels as reduced-resolution subimages, which its reader
  // presents as MIP levels of a texture (as maketx writes them)
  const bool as_subimages = out && !out->supports("mipmap") && out->supports("multiimage");
  if (!out || (!out->supports("mipmap") && !as_subimages) || !out->supports("tiles")) {
    OIIO::geterror();
    return tk__fail(ctx, TK_ERR_UNSUPPORTED,
                    "%s: mip-mapped files are .tx, .tif, .tiff, .exr or .dds, not '.%s'", path, ext);
  }
  std::vector<prepared> preps(chain->num_levels);
  tk_status s = TK_OK;
  for (int k = 0; k < chain->num_levels && !s; k++)
    s = prepare(ctx, path, ext, &chain->levels[k], opts->format, true, &preps[k]);
  tk__tex_meta meta; // the texture metadata every mip writer records (meta.c)
  if (!s) tk__tex_meta_make(preps[0].img, opts, 1, &meta);
  char *tmp = nullptr;
  if (!s) s = tk__tmp_create(ctx, path, &tmp);
  bool ok = !s, cancelled = false;
  int tile = opts->tile_size > 0 ? opts->tile_size : 64;
  for (int k = 0; ok && k < chain->num_levels; k++) {
    ImageSpec spec = make_spec(preps[k].img, preps[k].file_format, ext, opts->compression, 0);
    spec.tile_width = spec.tile_height = tile;
    spec.attribute("textureformat", meta.textureformat);
    spec.attribute("wrapmodes", meta.wrapmodes);
    if (*meta.average) spec.attribute("oiio:AverageColor", meta.average);
    spec.attribute("oiio:SHA-1", meta.sha1);
    spec.attribute("ImageDescription", meta.description);
    // the options go where maketx keeps its command line, which TIFF and EXR both hold
    spec.attribute("Software", meta.software);
    ok = out->open(tmp, spec, k == 0 ? ImageOutput::Create
                              : as_subimages ? ImageOutput::AppendSubimage : ImageOutput::AppendMIPLevel) &&
         write_rows(ctx, out.get(), spec, preps[k].img, (double)k / chain->num_levels,
                    1.0 / chain->num_levels, &cancelled);
  }
  for (auto &p : preps) tk_image_free(ctx, &p.conv);
  if (s) return s;
  return finish(ctx, path, out.get(), ok, cancelled, tmp);
}

// The header last read for an attribute, per thread: a caller asking for
// several attributes of one file (texmip copies about twenty) opens it once,
// not once per name (a progressive JPEG is decoded at each open). Kept while
// the file's identity, size and modification time stay the same.
struct header_cache {
  std::string path;
  struct stat st = {};
  ImageSpec spec;
  bool valid = false;
};

static bool same_file(const struct stat &a, const struct stat &b) {
  return a.st_dev == b.st_dev && a.st_ino == b.st_ino && a.st_size == b.st_size &&
         a.st_mtim.tv_sec == b.st_mtim.tv_sec && a.st_mtim.tv_nsec == b.st_mtim.tv_nsec;
}

tk_status attribute_impl(const tk_ctx *ctx, const char *path, const char *name, char *buf, size_t size) {
  static thread_local header_cache cache;
  struct stat st;
  const bool known = stat(path, &st) == 0;
  const bool cached = known && cache.valid && cache.path == path && same_file(cache.st, st);
  if (!cached) {
    cache.valid = false;
    tk_status s;
    auto in = open_input(ctx, path, &s);
    if (!in) return s;
    cache.spec = in->spec();
    in->close();
    cache.path = path, cache.st = st, cache.valid = known;
  }
  const ImageSpec &spec = cache.spec;
  const ParamValue *p = spec.find_attribute(name);
  // strings as they are, other types as OpenImageIO prints them ("0.64, 0.33, ...")
  std::string v = !p ? std::string()
                     : p->type() == TypeDesc::STRING ? std::string(spec.get_string_attribute(name)) : p->get_string();
  if (!p) return TK_ERR_NOT_FOUND;
  if (size) {
    std::strncpy(buf, v.c_str(), size - 1);
    buf[size - 1] = 0;
  }
  return TK_OK;
}

template <class F> tk_status guarded(const tk_ctx *ctx, const char *path, F &&f) {
  try {
    return f();
  } catch (const std::bad_alloc &) {
    return tk__fail(ctx, TK_ERR_NO_MEMORY, "%s: out of memory", path);
  } catch (const std::exception &e) {
    return tk__fail(ctx, TK_ERR_INTERNAL, "%s: %s", path, e.what());
  } catch (...) {
    return tk__fail(ctx, TK_ERR_INTERNAL, "%s: unexpected error in OpenImageIO", path);
  }
}

// The entry points, each guarded (every exception becomes a status).
tk_status api_read(const tk_ctx *ctx, const char *path, tk_image *out, int pixels) {
  std::memset(out, 0, sizeof *out);
  return guarded(ctx, path, [&] { return read_impl(ctx, path, out, pixels != 0); });
}

tk_status api_write(const tk_ctx *ctx, const char *path, const tk_image *image, const tk_write_opts *opts) {
  return guarded(ctx, path, [&] { return write_impl(ctx, path, image, opts); });
}

// The SHA-1 of an image's pixels as OpenImageIO computes it (the tests hold
// ours, sha1.c, to it).
tk_status api_pixels_sha1(const tk_ctx *ctx, const tk_image *img, char out[41]) {
  out[0] = 0;
  return guarded(ctx, "sha-1", [&] {
    ImageSpec hs(img->width, img->height, img->channels, to_typedesc(img->format));
    ImageBuf buf(hs, img->data);
    std::string h = ImageBufAlgo::computePixelHashSHA1(buf);
    std::snprintf(out, 41, "%s", h.c_str());
    return TK_OK;
  });
}

tk_status api_mip_write(const tk_ctx *ctx, const char *path, const tk_mip_chain *chain,
                        const tk_mip_write_opts *opts) {
  return guarded(ctx, path, [&] { return write_mip_impl(ctx, path, chain, opts); });
}

tk_status api_mip_read(const tk_ctx *ctx, const char *path, tk_mip_chain *out) {
  return guarded(ctx, path, [&] { return read_mip_impl(ctx, path, out); });
}

tk_status api_read_attribute(const tk_ctx *ctx, const char *path, const char *name, char *buf, size_t size) {
  return guarded(ctx, path, [&] { return attribute_impl(ctx, path, name, buf, size); });
}

const tk__oiio_api table = {TK_OIIO_API_VERSION, api_read,     api_write,         api_mip_write,
                            api_mip_read,        api_read_attribute, api_pixels_sha1};

} // namespace

// The one symbol of the bridge (oiio_load.c finds it, in the module or
// linked in).
extern "C" TK_OIIO_ENTRY const tk__oiio_api *tk__oiio_api_get(void) { return &table; }
