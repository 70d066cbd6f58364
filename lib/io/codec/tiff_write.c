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
 * Little-endian classic TIFF, BigTIFF when the file could pass 4 GB. Written
 * to a temporary file renamed on success. */
#define _FILE_OFFSET_BITS 64
#define _POSIX_C_SOURCE 200809L
#include "internal_io.h"
#include "texkit/io.h"

#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <libdeflate.h>
#include <math.h>
#ifdef _OPENMP
#include <omp.h>
#endif


enum { T_ASCII = 2, T_SHORT = 3, T_LONG = 4, T_RATIONAL = 5, T_LONG8 = 16 };

/* The file being written, and whether any write failed. */
typedef struct out_file {
  FILE *f;
  int big, bad;
} out_file;

static void put(out_file *o, const void *p, size_t n) {
  if (!o->bad && fwrite(p, 1, n, o->f) != n) o->bad = 1;
}
static void put16(out_file *o, uint32_t v) {
  uint8_t b[2] = {(uint8_t)v, (uint8_t)(v >> 8)};
  put(o, b, 2);
}
static void put32(out_file *o, uint64_t v) {
  uint8_t b[4] = {(uint8_t)v, (uint8_t)(v >> 8), (uint8_t)(v >> 16), (uint8_t)(v >> 24)};
  put(o, b, 4);
}
static void put64(out_file *o, uint64_t v) {
  put32(o, v & 0xffffffffu);
  put32(o, v >> 32);
}
/* An offset or count: 4 bytes in classic TIFF, 8 in BigTIFF. */
static void put_off(out_file *o, uint64_t v) {
  if (o->big) put64(o, v);
  else put32(o, v);
}
static uint64_t here(out_file *o) {
  off_t p = ftello(o->f);
  if (p < 0) o->bad = 1;
  return p < 0 ? 0 : (uint64_t)p;
}
static void seek(out_file *o, uint64_t at) {
  if (fseeko(o->f, (off_t)at, SEEK_SET)) o->bad = 1;
}

/* One directory entry, its values inline or in the block after the IFD. */
typedef struct entry {
  uint16_t tag, type;
  uint64_t count;
  const void *data; /* count values of the type, host order (ASCII: bytes) */
} entry;

static size_t type_size(uint16_t t) {
  return t == T_SHORT ? 2 : t == T_LONG ? 4 : t == T_LONG8 || t == T_RATIONAL ? 8 : 1;
}

static void put_value(out_file *o, uint16_t type, const void *data, uint64_t i) {
  switch (type) {
  case T_SHORT: put16(o, ((const uint16_t *)data)[i]); break;
  case T_LONG: put32(o, ((const uint32_t *)data)[i]); break;
  case T_LONG8: put64(o, ((const uint64_t *)data)[i]); break;
  case T_RATIONAL: put32(o, ((const uint32_t *)data)[2 * i]), put32(o, ((const uint32_t *)data)[2 * i + 1]); break;
  default: put(o, (const uint8_t *)data + i, 1); break;
  }
}

/* Writes an IFD at the end of the file (entries sorted by tag) with its
 * out-of-line values after it; returns its offset. *next_at: where its
 * next-IFD link is, for the next level to fill in. */
static uint64_t write_ifd(out_file *o, const entry *unsorted, int n, uint64_t *next_at) {
  entry e[48]; /* sorted by tag, as TIFF wants them */
  if (n > 48) n = 48;
  for (int i = 0; i < n; i++) {
    int j = i;
    for (; j > 0 && e[j - 1].tag > unsorted[i].tag; j--) e[j] = e[j - 1];
    e[j] = unsorted[i];
  }
  if (fseeko(o->f, 0, SEEK_END)) o->bad = 1;
  uint64_t at = here(o);
  if (at & 1) { /* IFDs start on a word boundary */
    put(o, "", 1);
    at++;
  }
  const size_t inline_max = o->big ? 8 : 4, entry_size = o->big ? 20 : 12;
  uint64_t extra = at + (o->big ? 8 : 2) + (uint64_t)n * entry_size + (o->big ? 8 : 4);
  if (o->big) put64(o, (uint64_t)n);
  else put16(o, (uint32_t)n);
  uint64_t ext = extra;
  for (int i = 0; i < n; i++) {
    size_t bytes = type_size(e[i].type) * e[i].count;
    put16(o, e[i].tag);
    put16(o, e[i].type);
    put_off(o, e[i].count);
    if (bytes <= inline_max) {
      for (uint64_t k = 0; k < e[i].count; k++) put_value(o, e[i].type, e[i].data, k);
      for (size_t k = bytes; k < inline_max; k++) put(o, "", 1);
    } else {
      put_off(o, ext);
      ext += (bytes + 1) & ~(uint64_t)1;
    }
  }
  *next_at = here(o);
  put_off(o, 0); /* no next IFD (yet) */
  for (int i = 0; i < n; i++) {
    size_t bytes = type_size(e[i].type) * e[i].count;
    if (bytes <= inline_max) continue;
    for (uint64_t k = 0; k < e[i].count; k++) put_value(o, e[i].type, e[i].data, k);
    if (bytes & 1) put(o, "", 1);
  }
  return at;
}

/* Points the link at `link_at` (the header's first-IFD field or an IFD's
 * next field) to `ifd`. */
static void set_link(out_file *o, uint64_t link_at, uint64_t ifd) {
  seek(o, link_at);
  put_off(o, ifd);
  if (fseeko(o->f, 0, SEEK_END)) o->bad = 1; /* the next tiles go at the end */
}

/* One level's tile, made contiguous (the edge padded with zeros), through
 * the predictor, and deflated. */
/* The caller's attributes (tk_attr) that TIFF has tags for: level 0's IFD
 * and its EXIF directory. Values converted here live in the struct. */
typedef struct tiff_attrs {
  entry main[12], exif[8];
  int n_main, n_exif;
  uint32_t rational[20][2];
  uint16_t shorts[20];
} tiff_attrs;

static const struct {
  const char *name;
  uint16_t tag, type;
  int exif;
} tiff_names[] = {
    {"DocumentName", 269, T_ASCII, 0},   {"Make", 271, T_ASCII, 0},
    {"Model", 272, T_ASCII, 0},          {"XResolution", 282, T_RATIONAL, 0},
    {"YResolution", 283, T_RATIONAL, 0}, {"ResolutionUnit", 296, T_SHORT, 0},
    {"DateTime", 306, T_ASCII, 0},       {"Artist", 315, T_ASCII, 0},
    {"HostComputer", 316, T_ASCII, 0},   {"Copyright", 33432, T_ASCII, 0},
    {"ExposureTime", 33434, T_RATIONAL, 1}, {"FNumber", 33437, T_RATIONAL, 1},
    {"Exif:PhotographicSensitivity", 34855, T_SHORT, 1}, {"Exif:DateTimeOriginal", 36867, T_ASCII, 1},
    {"Exif:DateTimeDigitized", 36868, T_ASCII, 1},     {"Exif:FocalLength", 37386, T_RATIONAL, 1},
};

/* A non-negative value as a TIFF rational: the smallest power of ten below
 * a million as denominator that holds it exactly. */
static void to_rational(double v, uint32_t r[2]) {
  uint32_t den = 1;
  if (!(v >= 0)) v = 0;
  while (den < 1000000 && fabs(v * den - floor(v * den + 0.5)) > 1e-9) den *= 10;
  const double num = floor(v * den + 0.5);
  r[0] = num > 4294967295.0 ? 4294967295u : (uint32_t)num, r[1] = den;
}

static void tiff_attrs_make(const tk_ctx *ctx, const char *path, const tk_mip_write_opts *opts, tiff_attrs *t) {
  memset(t, 0, sizeof *t);
  int nr = 0, ns = 0;
  for (int i = 0; i < opts->num_attrs; i++) {
    const tk_attr *a = &opts->attrs[i];
    if (!strcmp(a->name, "ImageDescription")) continue; /* in the description (meta.c) */
    size_t k = 0;
    while (k < sizeof tiff_names / sizeof tiff_names[0] && strcmp(a->name, tiff_names[k].name)) k++;
    if (k == sizeof tiff_names / sizeof tiff_names[0]) {
      if (!a->optional)
        tk_log(ctx, TK_LOG_WARNING, "%s: TIFF has no place for the attribute %s (EXR keeps any)", path, a->name);
      continue;
    }
    const int exif = tiff_names[k].exif;
    if (exif ? t->n_exif == 8 : t->n_main == 12) continue; /* a name given twice, many times */
    entry *e = exif ? &t->exif[t->n_exif++] : &t->main[t->n_main++];
    *e = (entry){tiff_names[k].tag, tiff_names[k].type, strlen(a->value) + 1, a->value};
    if (tiff_names[k].type == T_RATIONAL) {
      to_rational(strtod(a->value, NULL), t->rational[nr]);
      e->count = 1, e->data = t->rational[nr++];
    } else if (tiff_names[k].type == T_SHORT) {
      const char *v = a->value; /* ResolutionUnit: OpenImageIO's words, or the number */
      long n = !strcmp(v, "none")                     ? 1
               : !strcmp(v, "in") || !strcmp(v, "inch") ? 2
               : !strcmp(v, "cm")                       ? 3
                                                        : strtol(v, NULL, 10);
      t->shorts[ns] = (uint16_t)(n < 0 ? 0 : n > 65535 ? 65535 : n);
      e->count = 1, e->data = &t->shorts[ns++];
    }
  }
}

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

tk_status tk__tiff_write(const tk_ctx *ctx, const char *path, const tk_mip_chain *chain,
                         const tk_mip_write_opts *opts) {
  const tk_image *l0 = &chain->levels[0];
  const int nc = l0->channels, has_alpha = l0->alpha != TK_ALPHA_NONE;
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
  /* TK_TIFF_BIGTIFF=1 forces BigTIFF (for the tests of that layout) */
  const char *force_big = getenv("TK_TIFF_BIGTIFF");
  out_file o = {fopen(tmp, "wb"), worst > 4000000000ull || (force_big && !strcmp(force_big, "1")), 0};
  if (!o.f) {
    tk__tmp_discard(ctx, tmp);
    return tk__fail(ctx, TK_ERR_IO, "%s: cannot write", path);
  }
  tk__tex_meta meta; /* made from level 0 as stored, below */
  tiff_attrs attrs; /* the caller's, in level 0's IFD */
  tiff_attrs_make(ctx, path, opts, &attrs);
  /* the header */
  uint64_t link_at;
  if (o.big) {
    put(&o, "II", 2), put16(&o, 43), put16(&o, 8), put16(&o, 0);
    link_at = 8;
    put64(&o, 0);
  } else {
    put(&o, "II", 2), put16(&o, 42);
    link_at = 4;
    put32(&o, 0);
  }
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
  for (int32_t k = 0; k < chain->num_levels && !st && !o.bad; k++) {
    const tk_image *l = &chain->levels[k];
    tk_image conv = {0};
    if (l->format != fmt) {
      if ((st = tk_image_convert_new(ctx, l, fmt, nc, l->colorspace, l->alpha, &conv))) break;
      l = &conv;
    }
    meta_job mj = {0};
    if (k == 0) meta_start(&mj, l, opts, &meta); /* of level 0 as stored, as maketx records it */
    const int tx_count = (l->width + tile - 1) / tile, ty_count = (l->height + tile - 1) / tile;
    const size_t ntiles = (size_t)tx_count * ty_count;
    uint64_t *offsets = tk_calloc(ctx, ntiles, sizeof(uint64_t));
    uint64_t *counts = tk_calloc(ctx, ntiles, sizeof(uint64_t));
    tile_out *row = tk_calloc(ctx, (size_t)tx_count, sizeof(tile_out));
    if (!offsets || !counts || !row) st = TK_ERR_NO_MEMORY;
    int nt = nthreads < tx_count ? nthreads : tx_count;
    for (int ty = 0; ty < ty_count && !st && !o.bad; ty++) {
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
      for (int tx = 0; tx < tx_count; tx++) {
        if (row[tx].failed) st = TK_ERR_NO_MEMORY;
        if (!st) {
          size_t i = (size_t)ty * tx_count + tx;
          offsets[i] = here(&o);
          counts[i] = row[tx].size;
          put(&o, row[tx].data, row[tx].size);
        }
        tk_free(ctx, row[tx].data);
        memset(&row[tx], 0, sizeof row[tx]);
      }
    }
    meta_wait(&mj);
    uint32_t *off32 = NULL, *cnt32 = NULL; /* classic TIFF: 32-bit offsets */
    if (!st && !o.bad && !o.big) {
      off32 = tk_calloc(ctx, ntiles, sizeof(uint32_t));
      cnt32 = tk_calloc(ctx, ntiles, sizeof(uint32_t));
      if (!off32 || !cnt32) st = TK_ERR_NO_MEMORY;
      for (size_t i = 0; !st && i < ntiles; i++) off32[i] = (uint32_t)offsets[i], cnt32[i] = (uint32_t)counts[i];
    }
    if (!st && !o.bad) {
      const uint16_t base = nc >= 3 ? 3 : 1, extra_n = (uint16_t)(nc - base);
      uint16_t bits[4], sfmt[4], extra[4];
      for (int c = 0; c < nc; c++) bits[c] = (uint16_t)(bps * 8), sfmt[c] = is_float ? 3 : 1;
      for (int c = 0; c < extra_n; c++)
        extra[c] = has_alpha && base + c == nc - 1 ? (l->alpha == TK_ALPHA_PREMULTIPLIED ? 1 : 2) : 0;
      uint32_t subfile = k > 0, width = (uint32_t)l->width, height = (uint32_t)l->height;
      uint16_t comp = compress ? 8 : 1, photo = nc >= 3 ? 2 : 1, orient = 1, spp = (uint16_t)nc, planar = 1;
      uint16_t pred = is_float ? 3 : 2, tw = (uint16_t)tile, th = (uint16_t)tile, exif_cs = 1;
      const int srgb = l->colorspace == TK_COLOR_SRGB, n_exif = k == 0 ? attrs.n_exif : 0;
      uint64_t exif_at = 0, exif_next;
      if (srgb || n_exif) { /* an EXIF directory: ColorSpace = sRGB, the caller's EXIF attributes */
        entry ex[9];
        int m = 0;
        if (srgb) ex[m++] = (entry){40961, T_SHORT, 1, &exif_cs};
        for (int i = 0; i < n_exif; i++) ex[m++] = attrs.exif[i];
        exif_at = write_ifd(&o, ex, m, &exif_next);
      }
      uint32_t exif32 = (uint32_t)exif_at;
      entry e[40];
      int n = 0;
      for (int i = 0; k == 0 && i < attrs.n_main; i++) e[n++] = attrs.main[i];
      e[n++] = (entry){254, T_LONG, 1, &subfile};
      e[n++] = (entry){256, T_LONG, 1, &width};
      e[n++] = (entry){257, T_LONG, 1, &height};
      e[n++] = (entry){258, T_SHORT, (uint64_t)nc, bits};
      e[n++] = (entry){259, T_SHORT, 1, &comp};
      e[n++] = (entry){262, T_SHORT, 1, &photo};
      e[n++] = (entry){270, T_ASCII, strlen(meta.description) + 1, meta.description};
      e[n++] = (entry){274, T_SHORT, 1, &orient};
      e[n++] = (entry){277, T_SHORT, 1, &spp};
      e[n++] = (entry){284, T_SHORT, 1, &planar};
      e[n++] = (entry){305, T_ASCII, strlen(meta.software) + 1, meta.software};
      if (compress) e[n++] = (entry){317, T_SHORT, 1, &pred};
      e[n++] = (entry){322, T_SHORT, 1, &tw};
      e[n++] = (entry){323, T_SHORT, 1, &th};
      e[n++] = (entry){324, (uint16_t)(o.big ? T_LONG8 : T_LONG), ntiles, o.big ? (void *)offsets : (void *)off32};
      e[n++] = (entry){325, (uint16_t)(o.big ? T_LONG8 : T_LONG), ntiles, o.big ? (void *)counts : (void *)cnt32};
      if (extra_n) e[n++] = (entry){338, T_SHORT, extra_n, extra};
      e[n++] = (entry){339, T_SHORT, (uint64_t)nc, sfmt};
      e[n++] = (entry){33302, T_ASCII, strlen(meta.textureformat) + 1, meta.textureformat};
      e[n++] = (entry){33303, T_ASCII, strlen(meta.wrapmodes) + 1, meta.wrapmodes};
      if (exif_at) e[n++] = o.big ? (entry){34665, T_LONG8, 1, &exif_at} : (entry){34665, T_LONG, 1, &exif32};
      uint64_t next_at, ifd = write_ifd(&o, e, n, &next_at);
      set_link(&o, link_at, ifd);
      link_at = next_at;
    }
    tk_free(ctx, offsets);
    tk_free(ctx, counts);
    tk_free(ctx, off32);
    tk_free(ctx, cnt32);
    tk_free(ctx, row);
    tk_image_free(ctx, &conv);
    if (!st && !o.bad && (st = tk__progress(ctx, (double)(k + 1) / chain->num_levels))) break;
  }
  for (int i = 0; zs && i < nthreads; i++)
    if (zs[i]) libdeflate_free_compressor(zs[i]);
  tk_free(ctx, zs);
  tk_free(ctx, work);
  o.bad |= fclose(o.f) != 0;
  if (st || o.bad) {
    tk__tmp_discard(ctx, tmp);
    return st ? st : tk__fail(ctx, TK_ERR_IO, "%s: write failed (disk full?)", path);
  }
  return tk__tmp_commit(ctx, tmp, path);
}
