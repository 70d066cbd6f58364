/* Mip-mapped, tiled TIFF (.tx, .tif) written directly: one directory per
 * level (the reduced-resolution subimages OpenImageIO's texture system reads
 * as MIP levels, as maketx writes them), 64x64 tiles compressed with deflate
 * (libdeflate) after TIFF's predictor (horizontal differencing for 8/16-bit, the
 * floating-point predictor for half and float), the tiles of a row compressed in
 * parallel and written in order (the same bytes on any thread count, and no
 * date stamp, so the same input and options give the same file). The texture
 * metadata is in the tags OpenImageIO reads: PixarTextureFormat,
 * PixarWrapModes, ImageDescription (SHA-1 and average colour), Software (the
 * options, for up-to-date checks), and EXIF ColorSpace 1 for sRGB.
 * Classic TIFF, BigTIFF when the file could pass 4 GB. The container is
 * libtiff's (TIFFWriteRawTile: the tiles arrive compressed); it was written
 * by hand before, and a trial measured the two the same speed (ARCHITECTURE).
 * Written to a temporary file renamed on success. */
#define _FILE_OFFSET_BITS 64
#define _POSIX_C_SOURCE 200809L
#include "internal_io.h"
#include "texkit/io.h"

#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <libdeflate.h>
#include <stdarg.h>
#include <tiffio.h>
#ifdef _OPENMP
#include <omp.h>
#endif

int tk__tiff_force_big;

/* The caller's attributes (tk_attr) that TIFF has tags for, in level 0's
 * directory and its EXIF directory. */
typedef struct tiff_attr {
  uint32_t tag;
  int kind; /* 0 text, 1 rational (a double), 2 short, 3 a one-short array */
  int exif;
  const char *text;
  double number;
} tiff_attr;

typedef struct tiff_attrs {
  tiff_attr a[32];
  int n, n_exif;
} tiff_attrs;

static const struct {
  const char *name;
  uint32_t tag;
  int kind, exif;
} tiff_names[] = {
    {"DocumentName", TIFFTAG_DOCUMENTNAME, 0, 0},   {"Make", TIFFTAG_MAKE, 0, 0},
    {"Model", TIFFTAG_MODEL, 0, 0},                 {"XResolution", TIFFTAG_XRESOLUTION, 1, 0},
    {"YResolution", TIFFTAG_YRESOLUTION, 1, 0},     {"ResolutionUnit", TIFFTAG_RESOLUTIONUNIT, 2, 0},
    {"DateTime", TIFFTAG_DATETIME, 0, 0},           {"Artist", TIFFTAG_ARTIST, 0, 0},
    {"HostComputer", TIFFTAG_HOSTCOMPUTER, 0, 0},   {"Copyright", TIFFTAG_COPYRIGHT, 0, 0},
    {"ExposureTime", EXIFTAG_EXPOSURETIME, 1, 1},   {"FNumber", EXIFTAG_FNUMBER, 1, 1},
    {"Exif:PhotographicSensitivity", EXIFTAG_ISOSPEEDRATINGS, 3, 1},
    {"Exif:DateTimeOriginal", EXIFTAG_DATETIMEORIGINAL, 0, 1},
    {"Exif:DateTimeDigitized", EXIFTAG_DATETIMEDIGITIZED, 0, 1},
    {"Exif:FocalLength", EXIFTAG_FOCALLENGTH, 1, 1},
};

static void tiff_attrs_make(const tk_ctx *ctx, const char *path, const tk_mip_write_opts *opts, tiff_attrs *t) {
  memset(t, 0, sizeof *t);
  const size_t names = sizeof tiff_names / sizeof tiff_names[0];
  for (int i = 0; i < opts->num_attrs && t->n < 32; i++) {
    const tk_attr *a = &opts->attrs[i];
    if (!strcmp(a->name, "ImageDescription")) continue; /* in the description (meta.c) */
    size_t k = 0;
    while (k < names && strcmp(a->name, tiff_names[k].name)) k++;
    if (k == names) {
      if (!a->optional)
        tk_log(ctx, TK_LOG_WARNING, "%s: TIFF has no place for the attribute %s (EXR keeps any)", path, a->name);
      continue;
    }
    tiff_attr *e = &t->a[t->n++];
    *e = (tiff_attr){tiff_names[k].tag, tiff_names[k].kind, tiff_names[k].exif, a->value, strtod(a->value, NULL)};
    if (e->kind == 2) { /* ResolutionUnit: OpenImageIO's words, or the number */
      const char *v = a->value;
      e->number = !strcmp(v, "none") ? 1 : !strcmp(v, "in") || !strcmp(v, "inch") ? 2 : !strcmp(v, "cm") ? 3 : e->number;
    }
    if (!(e->number >= 0)) e->number = 0;
    if (e->kind >= 2 && e->number > 65535) e->number = 65535;
    t->n_exif += e->exif;
  }
}

/* The attributes of one directory (exif: its EXIF directory's). */
static void tiff_attrs_set(TIFF *t, const tiff_attrs *at, int exif) {
  for (int i = 0; i < at->n; i++) {
    const tiff_attr *e = &at->a[i];
    if (e->exif != exif) continue;
    uint16_t v = (uint16_t)e->number;
    switch (e->kind) {
    case 0: TIFFSetField(t, e->tag, e->text); break;
    case 1: TIFFSetField(t, e->tag, e->number); break;
    case 2: TIFFSetField(t, e->tag, (int)v); break;
    default: TIFFSetField(t, e->tag, (uint16_t)1, &v); break;
    }
  }
}

/* One level's tile, made contiguous (the edge padded with zeros), through
 * the predictor, and deflated. */
typedef struct tile_out {
  uint8_t *data;
  uint64_t size;
  int failed;
} tile_out;

static void predict(uint8_t *t, int tw, int th, int nc, int bps, int is_float, uint8_t *scratch) {
  const size_t row = (size_t)tw * nc * bps;
  for (int y = 0; y < th; y++) {
    uint8_t *r = t + (size_t)y * row;
    if (is_float) { /* byte planes, most significant first, then byte differences */
      const size_t wc = (size_t)tw * nc;
      memcpy(scratch, r, row);
      for (size_t i = 0; i < wc; i++)
        for (int b = 0; b < bps; b++) r[(size_t)(bps - 1 - b) * wc + i] = scratch[i * bps + (size_t)b];
      for (size_t i = row - 1; i >= (size_t)nc; i--) r[i] = (uint8_t)(r[i] - r[i - (size_t)nc]);
    } else if (bps == 1) {
      for (size_t i = row - 1; i >= (size_t)nc; i--) r[i] = (uint8_t)(r[i] - r[i - (size_t)nc]);
    } else { /* 16-bit samples, little-endian */
      uint16_t *s = (uint16_t *)(void *)r;
      for (size_t i = (size_t)tw * nc - 1; i >= (size_t)nc; i--) s[i] = (uint16_t)(s[i] - s[i - (size_t)nc]);
    }
  }
}

static void make_tile(const tk_ctx *ctx, const tk_image *img, int tx, int ty, int tile, int bps, int is_float,
                      int compress, struct libdeflate_compressor *z, uint8_t *buf, uint8_t *scratch, tile_out *out) {
  const int nc = img->channels;
  const size_t texel = (size_t)nc * bps, row = (size_t)tile * texel, bytes = row * tile;
  memset(buf, 0, bytes);
  const int x0 = tx * tile, y0 = ty * tile;
  const int w = img->width - x0 < tile ? img->width - x0 : tile;
  const int h = img->height - y0 < tile ? img->height - y0 : tile;
  for (int y = 0; y < h; y++)
    memcpy(buf + (size_t)y * row, (const uint8_t *)tk_image_row(img, y0 + y) + (size_t)x0 * texel, (size_t)w * texel);
  if (!compress) {
    out->data = tk_alloc(ctx, bytes);
    if (!out->data) {
      out->failed = 1;
      return;
    }
    memcpy(out->data, buf, bytes);
    out->size = bytes;
    return;
  }
  predict(buf, tile, tile, nc, bps, is_float, scratch);
  size_t n = libdeflate_zlib_compress_bound(z, bytes);
  out->data = tk_alloc(ctx, n);
  if (!out->data || !(out->size = libdeflate_zlib_compress(z, buf, bytes, out->data, n))) out->failed = 1;
}

/* The texture metadata (the SHA-1 and mean of level 0 as stored), made
 * beside level 0's tiles: the IFD that records it is written after them. */
typedef struct meta_job {
  const tk_image *img;
  const tk_mip_write_opts *opts;
  tk__tex_meta *out;
  pthread_t thread;
  int running;
} meta_job;

static void *meta_main(void *p) {
  meta_job *j = p;
  tk__tex_meta_make(j->img, j->opts, 1, j->out);
  return NULL;
}

static void meta_start(meta_job *j, const tk_image *img, const tk_mip_write_opts *opts, tk__tex_meta *out) {
  j->img = img, j->opts = opts, j->out = out;
  const int big = tk_image_row_bytes(img) * (size_t)img->height >= ((size_t)1 << 22); /* else not worth a thread */
  j->running = big && pthread_create(&j->thread, NULL, meta_main, j) == 0;
  if (!j->running) meta_main(j);
}

static void meta_wait(meta_job *j) {
  if (j->running) pthread_join(j->thread, NULL);
  j->running = 0;
}

/* libtiff's messages, per file: the first error kept for ours. */
typedef struct tiff_said {
  char first[256];
} tiff_said;

static int tiff_error(TIFF *t, void *user, const char *module, const char *fmt, va_list ap) {
  (void)t, (void)module;
  tiff_said *s = user;
  if (s && !s->first[0]) vsnprintf(s->first, sizeof s->first, fmt, ap);
  return 1;
}

static int tiff_warning(TIFF *t, void *user, const char *module, const char *fmt, va_list ap) {
  (void)t, (void)user, (void)module, (void)fmt, (void)ap;
  return 1;
}

/* The tags of one level's directory (its tiles are written after these). */
static void set_level_tags(TIFF *t, const tk_image *l, int k, int bps, int is_float, int compress, int tile) {
  const int nc = l->channels;
  const uint16_t base = nc >= 3 ? 3 : 1, extra_n = (uint16_t)(nc - base);
  uint16_t extra[4] = {0};
  if (l->alpha != TK_ALPHA_NONE && extra_n) /* the last channel */
    extra[extra_n - 1] = l->alpha == TK_ALPHA_PREMULTIPLIED ? EXTRASAMPLE_ASSOCALPHA : EXTRASAMPLE_UNASSALPHA;
  TIFFSetField(t, TIFFTAG_SUBFILETYPE, k > 0 ? FILETYPE_REDUCEDIMAGE : 0);
  TIFFSetField(t, TIFFTAG_IMAGEWIDTH, (uint32_t)l->width);
  TIFFSetField(t, TIFFTAG_IMAGELENGTH, (uint32_t)l->height);
  TIFFSetField(t, TIFFTAG_BITSPERSAMPLE, bps * 8);
  TIFFSetField(t, TIFFTAG_SAMPLESPERPIXEL, nc);
  TIFFSetField(t, TIFFTAG_SAMPLEFORMAT, is_float ? SAMPLEFORMAT_IEEEFP : SAMPLEFORMAT_UINT);
  if (extra_n) TIFFSetField(t, TIFFTAG_EXTRASAMPLES, extra_n, extra);
  TIFFSetField(t, TIFFTAG_PHOTOMETRIC, nc >= 3 ? PHOTOMETRIC_RGB : PHOTOMETRIC_MINISBLACK);
  TIFFSetField(t, TIFFTAG_ORIENTATION, ORIENTATION_TOPLEFT);
  TIFFSetField(t, TIFFTAG_PLANARCONFIG, PLANARCONFIG_CONTIG);
  TIFFSetField(t, TIFFTAG_COMPRESSION, compress ? COMPRESSION_ADOBE_DEFLATE : COMPRESSION_NONE);
  if (compress) TIFFSetField(t, TIFFTAG_PREDICTOR, is_float ? PREDICTOR_FLOATINGPOINT : PREDICTOR_HORIZONTAL);
  TIFFSetField(t, TIFFTAG_TILEWIDTH, tile);
  TIFFSetField(t, TIFFTAG_TILELENGTH, tile);
}

tk_status tk__tiff_write(const tk_ctx *ctx, const char *path, const tk_mip_chain *chain,
                         const tk_mip_write_opts *opts) {
  const tk_image *l0 = &chain->levels[0];
  const int nc = l0->channels;
  /* storage: as asked, else the chain's; half as 16-bit IEEE floats
   * (SampleFormat 3, as OpenImageIO reads and writes them) */
  const tk_format fmt = opts->format ? opts->format : l0->format;
  const int bps = (int)tk_format_size(fmt), is_float = fmt == TK_FORMAT_F32 || fmt == TK_FORMAT_F16;
  const int compress = !tk__compression_none(opts->compression);
  const int tile = opts->tile_size > 0 ? opts->tile_size : 64;
  if (tile % 16)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "%s: TIFF tiles are a multiple of 16 texels, not %d", path, tile);
  /* BigTIFF when the worst case (every tile incompressible) passes 4 GB */
  uint64_t worst = 0;
  for (int32_t k = 0; k < chain->num_levels; k++) {
    const tk_image *l = &chain->levels[k];
    uint64_t tiles = (uint64_t)((l->width + tile - 1) / tile) * (uint64_t)((l->height + tile - 1) / tile);
    worst += tiles * ((uint64_t)tile * tile * nc * bps * 11 / 10 + 64); /* deflate's worst case is a little over the input */
  }
  char *tmp = NULL;
  tk_status st = tk__tmp_create(ctx, path, &tmp);
  if (st) return st;
  tiff_said said = {{0}};
  TIFFOpenOptions *oo = TIFFOpenOptionsAlloc();
  TIFF *t = NULL;
  if (oo) {
    TIFFOpenOptionsSetErrorHandlerExtR(oo, tiff_error, &said);
    TIFFOpenOptionsSetWarningHandlerExtR(oo, tiff_warning, NULL);
    t = TIFFOpenExt(tmp, worst > 4000000000ull || tk__tiff_force_big ? "w8" : "w", oo);
    TIFFOpenOptionsFree(oo);
  }
  if (!t) {
    tk__tmp_discard(ctx, tmp);
    return tk__fail(ctx, TK_ERR_IO, "%s: cannot write%s%s", path, said.first[0] ? ": " : "", said.first);
  }
  int bad = 0;
  tk__tex_meta meta; /* made from level 0 as stored, below */
  tiff_attrs attrs; /* the caller's, in level 0's directories */
  tiff_attrs_make(ctx, path, opts, &attrs);
  int nthreads = 1;
#ifdef _OPENMP
  nthreads = tk__ctx(ctx)->threads > 0 ? tk__ctx(ctx)->threads : omp_get_max_threads();
#endif
  const size_t tile_bytes = (size_t)tile * tile * nc * bps;
  uint8_t *work = tk_alloc(ctx, tile_bytes * 2 * (size_t)nthreads);
  /* a compressor per thread (libdeflate, level 6: zlib's default, files a
   * little smaller than zlib's, about twice as fast) */
  struct libdeflate_compressor **zs = tk_calloc(ctx, (size_t)nthreads, sizeof *zs);
  if (!work || !zs) st = TK_ERR_NO_MEMORY;
  for (int i = 0; !st && i < nthreads; i++)
    if (!(zs[i] = libdeflate_alloc_compressor(tk__zip_level(opts)))) st = TK_ERR_NO_MEMORY;
  for (int32_t k = 0; k < chain->num_levels && !st && !bad; k++) {
    const tk_image *l = &chain->levels[k];
    tk_image conv = {0};
    if (l->format != fmt) {
      if ((st = tk_image_convert_new(ctx, l, fmt, nc, l->colorspace, l->alpha, &conv))) break;
      l = &conv;
    }
    meta_job mj = {0};
    if (k == 0) meta_start(&mj, l, opts, &meta); /* of level 0 as stored, as maketx records it */
    uint64_t exif_at = 0;
    const int srgb = l->colorspace == TK_COLOR_SRGB, n_exif = k == 0 ? attrs.n_exif : 0;
    if (srgb || n_exif) { /* an EXIF directory before the level's: ColorSpace = sRGB, the caller's EXIF */
      bad |= TIFFCreateEXIFDirectory(t) != 0;
      if (!bad && srgb) TIFFSetField(t, EXIFTAG_COLORSPACE, 1);
      if (!bad && n_exif) tiff_attrs_set(t, &attrs, 1);
      bad = bad || !TIFFWriteCustomDirectory(t, &exif_at);
      TIFFFreeDirectory(t); /* the EXIF fields' values (TIFFCreateDirectory would leak them) */
      bad = bad || TIFFCreateDirectory(t) != 0;
    }
    set_level_tags(t, l, k, bps, is_float, compress, tile);
    if (k == 0) tiff_attrs_set(t, &attrs, 0);
    if (exif_at) TIFFSetField(t, TIFFTAG_EXIFIFD, exif_at);
    const int tx_count = (l->width + tile - 1) / tile, ty_count = (l->height + tile - 1) / tile;
    tile_out *row = tk_calloc(ctx, (size_t)tx_count, sizeof(tile_out));
    if (!row) st = TK_ERR_NO_MEMORY;
    int nt = nthreads < tx_count ? nthreads : tx_count;
    for (int ty = 0; ty < ty_count && !st && !bad; ty++) {
#ifdef _OPENMP
#pragma omp parallel for schedule(dynamic) num_threads(nt) if (nt > 1)
#endif
      for (int tx = 0; tx < tx_count; tx++) {
        int me = 0;
#ifdef _OPENMP
        me = omp_get_thread_num();
#endif
        uint8_t *buf = work + (size_t)me * 2 * tile_bytes;
        make_tile(ctx, l, tx, ty, tile, bps, is_float, compress, zs[me], buf, buf + tile_bytes, &row[tx]);
      }
      for (int tx = 0; tx < tx_count; tx++) { /* in order: the same file on any thread count */
        if (row[tx].failed) st = TK_ERR_NO_MEMORY;
        if (!st && !bad)
          bad = TIFFWriteRawTile(t, (uint32_t)(ty * tx_count + tx), row[tx].data, (tmsize_t)row[tx].size) < 0;
        tk_free(ctx, row[tx].data);
        memset(&row[tx], 0, sizeof row[tx]);
      }
    }
    meta_wait(&mj);
    if (!st && !bad) { /* the metadata tags, then the directory */
      TIFFSetField(t, TIFFTAG_IMAGEDESCRIPTION, meta.description);
      TIFFSetField(t, TIFFTAG_SOFTWARE, meta.software);
      TIFFSetField(t, TIFFTAG_PIXAR_TEXTUREFORMAT, meta.textureformat);
      TIFFSetField(t, TIFFTAG_PIXAR_WRAPMODES, meta.wrapmodes);
      bad = !TIFFWriteDirectory(t);
    }
    tk_free(ctx, row);
    tk_image_free(ctx, &conv);
    if (!st && !bad && (st = tk__progress(ctx, (double)(k + 1) / chain->num_levels))) break;
  }
  for (int i = 0; zs && i < nthreads; i++)
    if (zs[i]) libdeflate_free_compressor(zs[i]);
  tk_free(ctx, zs);
  tk_free(ctx, work);
  bad |= !st && !bad && !TIFFFlush(t);
  TIFFClose(t);
  if (st || bad) {
    tk__tmp_discard(ctx, tmp);
    return st ? st
              : tk__fail(ctx, TK_ERR_IO, "%s: write failed (%s)", path, said.first[0] ? said.first : "disk full?");
  }
  return tk__tmp_commit(ctx, tmp, path);
}
