/* The OpenImageIO bridge (image_oiio.cpp), reached through one table of
 * functions. In a shared build it is a module of its own, loaded the first
 * time a file needs it: OpenImageIO brings some 260 shared libraries, whose
 * loading took 0.25-0.3 s of every tool's start, and PNG, the common EXRs,
 * .tx/.tif and .dds need none of them. In a static build, or with
 * TEXKIT_OIIO_MODULE=OFF, the bridge is linked in. Without OpenImageIO the
 * entry points answer TK_ERR_NO_BRIDGE. */
#define _GNU_SOURCE /* dladdr */
#include "internal_io.h"
#include "texkit/io.h"

#include <stdio.h>
#include <string.h>

#if TK_HAVE_OIIO && TK_OIIO_MODULE
#include <dlfcn.h>
#include <pthread.h>

static const tk__oiio_api *api;
static char why[1024];
static pthread_once_t once = PTHREAD_ONCE_INIT;

/* The module beside this library (its folder, from where libtexkit_io was
 * loaded), or in ../lib from there (texkit_io linked statically into a
 * program in bin/, or a test in the build tree's tests/), else wherever the
 * loader's search path finds it (under AddressSanitizer, whose dlopen is
 * called from its own library, that path no longer holds the program's
 * RUNPATH: hence the two tries before). */
static void load(void) {
  char path[4096] = TK_OIIO_MODULE_NAME, up[4096] = TK_OIIO_MODULE_NAME;
  Dl_info self;
  if (dladdr((void *)&tk_io_has_images, &self) && self.dli_fname) {
    const char *slash = strrchr(self.dli_fname, '/');
    if (slash) {
      const int n = (int)(slash - self.dli_fname);
      snprintf(path, sizeof path, "%.*s/%s", n, self.dli_fname, TK_OIIO_MODULE_NAME);
      snprintf(up, sizeof up, "%.*s/../lib/%s", n, self.dli_fname, TK_OIIO_MODULE_NAME);
    }
  }
  void *h = dlopen(path, RTLD_NOW | RTLD_LOCAL);
  if (!h) h = dlopen(up, RTLD_NOW | RTLD_LOCAL);
  if (!h) h = dlopen(TK_OIIO_MODULE_NAME, RTLD_NOW | RTLD_LOCAL);
  if (!h) {
    snprintf(why, sizeof why, "the OpenImageIO bridge %s cannot be loaded: %s", TK_OIIO_MODULE_NAME, dlerror());
    return;
  }
  const tk__oiio_api *(*get)(void) = (const tk__oiio_api *(*)(void))dlsym(h, "tk__oiio_api_get");
  const tk__oiio_api *a = get ? get() : NULL;
  if (!a || a->version != TK_OIIO_API_VERSION) {
    snprintf(why, sizeof why, "%.900s is not this texkit's OpenImageIO bridge", path);
    return;
  }
  api = a;
}

static const tk__oiio_api *bridge(void) {
  pthread_once(&once, load);
  return api;
}
#elif TK_HAVE_OIIO
static const char why[] = "";
static const tk__oiio_api *bridge(void) { return tk__oiio_api_get(); }
#else
static const char why[] = "texkit was built without OpenImageIO";
static const tk__oiio_api *bridge(void) { return NULL; }
#endif

static tk_status no_bridge(const tk_ctx *ctx, const char *path) {
  return tk__fail(ctx, TK_ERR_NO_BRIDGE, "%s: %s", path ? path : "image", why);
}

int tk_io_has_images(void) { return bridge() != NULL; }

tk_status tk__oiio_read(const tk_ctx *ctx, const char *path, tk_image *out, int pixels) {
  memset(out, 0, sizeof *out);
  const tk__oiio_api *a = bridge();
  return a ? a->read(ctx, path, out, pixels) : no_bridge(ctx, path);
}

tk_status tk__oiio_write(const tk_ctx *ctx, const char *path, const tk_image *image, const tk_write_opts *opts) {
  const tk__oiio_api *a = bridge();
  return a ? a->write(ctx, path, image, opts) : no_bridge(ctx, path);
}

/* PNG by our own writer (png.c) in every build, EXR (ZIP or none) through
 * OpenEXRCore, the others by OpenImageIO */
tk_status tk_image_write(const tk_ctx *ctx, const char *path, const tk_image *image, const tk_write_opts *caller) {
  if (!path || !image) return TK_ERR_INVALID_ARG;
  if (tk_image_validate(image)) return tk__fail(ctx, TK_ERR_INVALID_ARG, "%s: invalid image view", path);
  tk_write_opts o; /* the caller's options in this library's layout, checked */
  tk__opts_take(&o, sizeof o, caller, sizeof o);
  const tk_write_opts *opts = &o;
  if ((unsigned)o.format > TK_FORMAT_F32)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "%s: write opts.format %d is not a format", path, (int)o.format);
  if (o.quality < 0 || o.quality > 100)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "%s: write opts.quality %d is not within 1..100 (0: 95)", path, o.quality);
  if (o.envmap < 0 || o.envmap > 2)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "%s: write opts.envmap %d is not 0, 1 (latlong) or 2 (cube)", path, o.envmap);
  char ext[8];
  tk__extension(path, ext, sizeof ext);
  if (!strcmp(ext, "png")) return tk__png_write(ctx, path, image);
#if TK_HAVE_OPENEXR
  /* EXR with ZIP (the default) or nothing: through OpenEXRCore, tiles
   * compressed in parallel; other compressions through OpenImageIO */
  if (!strcmp(ext, "exr") && tk__compression_ours(opts ? opts->compression : NULL))
    return tk__exr_write_image(ctx, path, image, opts);
#endif
  return tk__oiio_write(ctx, path, image, opts);
}

tk_status tk__mip_write_oiio(const tk_ctx *ctx, const char *path, const tk_mip_chain *chain,
                             const tk_mip_write_opts *opts) {
  const tk__oiio_api *a = bridge();
  return a ? a->mip_write(ctx, path, chain, opts) : no_bridge(ctx, path);
}

tk_status tk_mip_read(const tk_ctx *ctx, const char *path, tk_mip_chain *out) {
  if (!path || !out) return TK_ERR_INVALID_ARG;
  memset(out, 0, sizeof *out);
  tk_status st = TK_OK;
  const int dx10 = tk__dds_read_dx10(ctx, path, out, &st); /* which OpenImageIO 2.4 refuses */
  if (dx10) return st;
  const tk__oiio_api *a = bridge();
  return a ? a->mip_read(ctx, path, out) : no_bridge(ctx, path);
}

tk_status tk_image_read_attribute(const tk_ctx *ctx, const char *path, const char *name, char *buf, size_t size) {
  if (!path || !name || (!buf && size)) return TK_ERR_INVALID_ARG;
  if (buf && size) buf[0] = 0;
  char sw[4096];
  if (!strcmp(name, "Software") && tk__read_software(path, sw, sizeof sw)) { /* TIFF and EXR: without OIIO */
    if (size) snprintf(buf, size, "%s", sw);
    return TK_OK;
  }
  const tk__oiio_api *a = bridge();
  return a ? a->read_attribute(ctx, path, name, buf, size) : no_bridge(ctx, path);
}

tk_status tk__oiio_pixels_sha1(const tk_ctx *ctx, const tk_image *img, char out[41]) {
  out[0] = 0;
  const tk__oiio_api *a = bridge();
  return a ? a->pixels_sha1(ctx, img, out) : no_bridge(ctx, "sha-1");
}
