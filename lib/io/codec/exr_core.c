/* Mip-mapped, tiled OpenEXR through OpenEXR's C API (OpenEXRCore): one tiled
 * part with MIPMAP_LEVELS / ROUND_DOWN (the level sizes of mip.h), every
 * tile encoded by the core's pipeline, the texture metadata OpenImageIO's
 * texture system reads. Written to a temporary file renamed on success. */
#include "internal_io.h"
#include "texkit/io.h"

#include <libdeflate.h>
#include <openexr.h>

#include "exr_common.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#ifdef _OPENMP
#include <omp.h>
#endif


/* One compressed tile, kept until it is written in order. */
typedef struct tile_job {
  const tk_ctx *ctx;
  void *data;
  uint64_t size;
  exr_result_t r;
  struct zip_state *zip; /* the thread's, for our ZIP compressor */
} tile_job;

/* EXR's ZIP compression done here, with libdeflate (about twice zlib's
 * speed at the same level; OpenEXRCore 3.1 uses zlib): the bytes split into
 * even and odd positions, each byte replaced by its difference from the one
 * before plus 128, then a zlib stream. A thread's compressor and buffers. */
typedef struct zip_state {
  struct libdeflate_compressor *c;
  uint8_t *tmp, *out;
  size_t cap;
} zip_state;

/* EXR's ZIP predictor: the even bytes of src, then the odd ones (into
 * split), then each byte of that minus the one before plus 128 (into out;
 * the first kept). 16 bytes at a time. */
static void split_and_delta(const uint8_t *src, uint8_t *split, uint8_t *out, size_t n) {
  uint8_t *even = split, *odd = split + (n + 1) / 2;
  size_t i = 0;
  for (; i + 32 <= n; i += 32, even += 16, odd += 16) {
    const tk_v16b a = *(const tk_v16b *)(src + i), b = *(const tk_v16b *)(src + i + 16);
    *(tk_v16b *)even = __builtin_shufflevector(a, b, 0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 20, 22, 24, 26, 28, 30);
    *(tk_v16b *)odd = __builtin_shufflevector(a, b, 1, 3, 5, 7, 9, 11, 13, 15, 17, 19, 21, 23, 25, 27, 29, 31);
  }
  for (; i + 1 < n; i += 2) *even++ = src[i], *odd++ = src[i + 1];
  if (i < n) *even = src[i];
  if (!n) return;
  out[0] = split[0];
  i = 1;
  for (; i + 16 <= n; i += 16)
    *(tk_v16b *)(out + i) = *(const tk_v16b *)(split + i) - *(const tk_v16b *)(split + i - 1) + 128;
  for (; i < n; i++) out[i] = (uint8_t)(split[i] - split[i - 1] + 128);
}

static exr_result_t zip_compress(exr_encode_pipeline_t *enc) {
  tile_job *j = enc->encoding_user_data;
  zip_state *z = j->zip;
  const size_t n = enc->packed_bytes;
  const size_t bound = libdeflate_zlib_compress_bound(z->c, n);
  if (z->cap < n || z->cap < bound) {
    size_t cap = n > bound ? n : bound;
    uint8_t *t = tk_alloc(j->ctx, cap), *o = tk_alloc(j->ctx, cap);
    if (!t || !o) {
      tk_free(j->ctx, t);
      tk_free(j->ctx, o);
      return EXR_ERR_OUT_OF_MEMORY;
    }
    tk_free(j->ctx, z->tmp);
    tk_free(j->ctx, z->out);
    z->tmp = t, z->out = o, z->cap = cap;
  }
  split_and_delta(enc->packed_buffer, z->out, z->tmp, n);
  size_t m = n ? libdeflate_zlib_compress(z->c, z->tmp, n, z->out, z->cap) : 0;
  if (!m || m >= n) { /* stored raw, as EXR does when compression does not pay */
    enc->compressed_bytes = n;
    return EXR_ERR_SUCCESS;
  }
  enc->compressed_buffer = z->out; /* ours: taken back before the pipeline is destroyed */
  enc->compressed_bytes = m;
  enc->compressed_alloc_size = z->cap;
  return EXR_ERR_SUCCESS;
}

/* The pipeline's last step, in place of writing: keep the chunk's bytes.
 * A chunk that does not compress is stored raw (EXR's rule: a chunk as large
 * as its unpacked data is uncompressed), and then the codecs only set
 * compressed_bytes = packed_bytes, leaving compressed_buffer unfilled: the
 * bytes to keep are the packed ones. */
static exr_result_t keep_chunk(exr_encode_pipeline_t *enc) {
  tile_job *j = enc->encoding_user_data;
  const int raw = enc->compressed_bytes >= enc->packed_bytes || !enc->compressed_buffer;
  const void *from = raw ? enc->packed_buffer : enc->compressed_buffer;
  const uint64_t n = raw ? enc->packed_bytes : enc->compressed_bytes;
  j->data = tk_alloc(j->ctx, n ? n : 1);
  if (!j->data) return EXR_ERR_OUT_OF_MEMORY;
  memcpy(j->data, from, n);
  j->size = n;
  return EXR_ERR_SUCCESS;
}

/* The index of channel `name` among the nc names the part was given. */
static int channel_offset(const char *name, const char *const *names, int nc) {
  for (int c = 0; c < nc; c++)
    if (!strcmp(name, names[c])) return c;
  return -1;
}

/* The caller's attributes (tk_attr), under EXR's standard names where it
 * has them (as OpenImageIO maps them); ImageDescription is in "comments"
 * already, before the texture hints. */
static exr_result_t exr_set_attrs(exr_context_t ex, int part, const tk_mip_write_opts *opts) {
  static const struct {
    const char *ours, *exr;
    tk_attr_type type; /* the type EXR gives it */
  } std_names[] = {{"Copyright", "owner", TK_ATTR_STRING},
                   {"DateTime", "capDate", TK_ATTR_STRING},
                   {"ExposureTime", "expTime", TK_ATTR_FLOAT},
                   {"FNumber", "aperture", TK_ATTR_FLOAT}};
  exr_result_t r = 0;
  for (int i = 0; i < opts->num_attrs && !r; i++) {
    const tk_attr *a = &opts->attrs[i];
    const char *name = a->name;
    tk_attr_type type = a->type;
    if (!strcmp(name, "ImageDescription")) continue;
    for (size_t k = 0; k < sizeof std_names / sizeof std_names[0]; k++)
      if (!strcmp(name, std_names[k].ours)) name = std_names[k].exr, type = std_names[k].type;
    if (type == TK_ATTR_INT) r = exr_attr_set_int(ex, part, name, (int32_t)strtol(a->value, NULL, 10));
    else if (type == TK_ATTR_FLOAT) r = exr_attr_set_float(ex, part, name, strtof(a->value, NULL));
    else r = exr_attr_set_string(ex, part, name, a->value);
  }
  return r;
}

/* The chain's levels as one tiled part; plain: one image as a scanline
 * part (no texture metadata), as tk_image_write writes an EXR. */
static tk_status write_exr(const tk_ctx *ctx, const char *path, const tk_mip_chain *chain,
                           const tk_mip_write_opts *opts, int plain, int envmap) {
  const tk_image *l0 = &chain->levels[0];
  const int nc = l0->channels, has_alpha = l0->alpha != TK_ALPHA_NONE;
  tk_format fmt = opts->format ? opts->format : l0->format == TK_FORMAT_F32 ? TK_FORMAT_F32 : TK_FORMAT_F16;
  if (fmt != TK_FORMAT_F32 && fmt != TK_FORMAT_F16) { /* EXR holds half and float */
    if (opts->format) tk_log(ctx, TK_LOG_WARNING, "%s: EXR holds half or float, not %s: written as half", path,
                             tk_format_name(opts->format));
    fmt = TK_FORMAT_F16;
  }
  const exr_pixel_type_t ptype = fmt == TK_FORMAT_F32 ? EXR_PIXEL_FLOAT : EXR_PIXEL_HALF;
  const int elem = fmt == TK_FORMAT_F32 ? 4 : 2;
  const int tile = opts->tile_size > 0 ? opts->tile_size : 64;
  const int zip = !tk__compression_none(opts->compression);
  char *tmp = NULL;
  tk_status st = tk__tmp_create(ctx, path, &tmp);
  if (st) return st;
  tk__exr_log log = {ctx, path, 0};
  exr_context_t ex = NULL;
  exr_result_t r = tk__exr_start_write(&ex, tmp, &log, 0);
  int part = 0;
  if (!r) r = exr_add_part(ex, "", plain ? EXR_STORAGE_SCANLINE : EXR_STORAGE_TILED, &part);
  if (!r) r = exr_initialize_required_attr_simple(ex, part, l0->width, l0->height,
                                                   zip ? EXR_COMPRESSION_ZIP : EXR_COMPRESSION_NONE);
  if (!r && !plain)
    r = exr_set_tile_descriptor(ex, part, (uint32_t)tile, (uint32_t)tile, EXR_TILE_MIPMAP_LEVELS, EXR_TILE_ROUND_DOWN);
  static const char *names[4][4] = {{"Y"}, {"Y", "A"}, {"R", "G", "B"}, {"R", "G", "B", "A"}};
  static const char *data2[2] = {"R", "G"}; /* two data channels without alpha */
  const char *chn[4]; /* the channels' names: the caller's (opts.channel_names), else ours */
  for (int c = 0; c < nc && !r; c++) {
    chn[c] = opts->channel_names ? opts->channel_names[c] : nc == 2 && !has_alpha ? data2[c] : names[nc - 1][c];
    r = exr_add_channel(ex, part, chn[c], ptype, EXR_PERCEPTUALLY_LINEAR, 1, 1) < 0;
  }
  /* each level as stored: premultiplied half or float (converted unless the
   * chain holds it so already) */
  const tk_alpha want_alpha = has_alpha ? TK_ALPHA_PREMULTIPLIED : TK_ALPHA_NONE;
  tk_image first = {0};
  const tk_image *level0 = &first;
  tk__tex_meta meta; /* the metadata, as OpenImageIO and maketx name it */
  if (!r) {
    if (l0->format == fmt && l0->alpha == want_alpha) level0 = l0;
    else st = tk_image_convert_new(ctx, l0, fmt, nc, l0->colorspace, want_alpha, &first);
    if (!st) tk__tex_meta_make(level0, opts, !plain, &meta);
  }
  if (!r && !st && !plain) {
    r = exr_attr_set_string(ex, part, "textureformat", meta.textureformat);
    if (!r) r = exr_attr_set_string(ex, part, "wrapmodes", meta.wrapmodes);
    if (!r && *meta.average) r = exr_attr_set_string(ex, part, "oiio:AverageColor", meta.average);
    if (!r) r = exr_attr_set_string(ex, part, "oiio:SHA-1", meta.sha1);
    if (!r) r = exr_attr_set_string(ex, part, "comments", meta.description);
  }
  if (!r && !st) r = exr_attr_set_string(ex, part, "Software", meta.software);
  if (!r && !st && envmap) r = exr_attr_set_envmap(ex, part, "envmap", envmap == 1 ? EXR_ENVMAP_LATLONG : EXR_ENVMAP_CUBE);
  if (!r && !st && meta.colorspace) r = exr_attr_set_string(ex, part, "oiio:ColorSpace", meta.colorspace);
  if (!r && !st && (l0->colorspace == TK_COLOR_LINEAR || l0->colorspace == TK_COLOR_SRGB ||
                    l0->colorspace == TK_COLOR_ACESCG)) {
    /* the primaries and white point: Rec.709 / sRGB, or ACES AP1 (as color.c) */
    static const exr_attr_chromaticities_t rec709 = {0.64f, 0.33f, 0.30f, 0.60f, 0.15f, 0.06f, 0.3127f, 0.3290f};
    static const exr_attr_chromaticities_t ap1 = {0.713f, 0.293f, 0.165f, 0.830f, 0.128f, 0.044f, 0.32168f, 0.33767f};
    r = exr_attr_set_chromaticities(ex, part, "chromaticities", l0->colorspace == TK_COLOR_ACESCG ? &ap1 : &rec709);
  }
  if (!r && !st) r = exr_set_attrs(ex, part, opts);
  if (!r && !st) r = exr_write_header(ex);
  /* a ZIP compressor per thread */
  int max_threads = 1;
#ifdef _OPENMP
  max_threads = tk__ctx(ctx)->threads > 0 ? tk__ctx(ctx)->threads : omp_get_max_threads();
#endif
  zip_state *zips = tk_calloc(ctx, (size_t)max_threads, sizeof(zip_state));
  if (!zips) st = TK_ERR_NO_MEMORY;
  for (int i = 0; zip && !st && i < max_threads; i++)
    if (!(zips[i].c = libdeflate_alloc_compressor(tk__zip_level(opts)))) st = TK_ERR_NO_MEMORY;
  /* a chunk: a tile, or (plain) the rows of a scanline chunk (16 for ZIP) */
  int32_t lines = 1;
  if (!r && !st && plain) r = exr_get_scanlines_per_chunk(ex, part, &lines);
  /* every chunk of every level */
  for (int32_t k = 0; k < chain->num_levels && !r && !st; k++) {
    tk_image lvl = {0};
    const tk_image *src = level0;
    if (k > 0) {
      const tk_image *l = &chain->levels[k];
      src = l;
      if (l->format != fmt || l->alpha != want_alpha) {
        st = tk_image_convert_new(ctx, l, fmt, nc, l->colorspace, want_alpha, &lvl);
        src = &lvl;
      }
    }
    const size_t stride = tk_image_stride(src);
    const int cw = plain ? src->width : tile, chh = plain ? lines : tile;
    const int tx_count = (src->width + cw - 1) / cw, ty_count = (src->height + chh - 1) / chh;
    const int total = tx_count * ty_count;
    int nthreads = 1;
#ifdef _OPENMP
    nthreads = max_threads < total ? max_threads : total;
#endif
    /* the level's tiles compressed in parallel (a pipeline per thread, as
     * OpenEXRCore allows) and written in tile order as each one's turn
     * comes, while the other threads compress the next ones: the bytes do
     * not depend on the thread count */
    exr_result_t lr = r;
#ifdef _OPENMP
#pragma omp parallel for ordered schedule(dynamic) num_threads(nthreads) if (nthreads > 1 && !r && !st)
#endif
    for (int i = 0; i < total; i++) {
      const int tx = i % tx_count, ty = i / tx_count;
      tile_job job = {ctx, NULL, 0, 0, NULL}, *j = &job;
      if (r || st) goto write; /* failed before this level */
      exr_chunk_info_t ci;
      j->r = plain ? exr_write_scanline_chunk_info(ex, part, ty * chh, &ci)
                   : exr_write_tile_chunk_info(ex, part, tx, ty, k, k, &ci);
      if (j->r) goto write;
      /* OpenEXRCore 3.1 gives edge tiles of MIP levels >= 1 the full tile
       * size (a 150-wide level's third tile comes back 64 wide, not 22),
       * and would encode pixels from beyond the level: clip them here */
      ci.width = cw < src->width - tx * cw ? cw : src->width - tx * cw;
      ci.height = chh < src->height - ty * chh ? chh : src->height - ty * chh;
      ci.unpacked_size = (uint64_t)ci.width * (uint64_t)ci.height * (uint64_t)nc * (uint64_t)elem;
      exr_encode_pipeline_t enc = EXR_ENCODE_PIPELINE_INITIALIZER;
      j->r = exr_encoding_initialize(ex, part, &ci, &enc);
      if (j->r) goto write;
      const uint8_t *base = (const uint8_t *)src->data + (size_t)(ty * chh) * stride + (size_t)(tx * cw) * nc * elem;
      for (int c = 0; c < enc.channel_count; c++) {
        const int off = channel_offset(enc.channels[c].channel_name, chn, nc);
        enc.channels[c].encode_from_ptr = base + (size_t)(off < 0 ? 0 : off) * elem;
        enc.channels[c].user_pixel_stride = nc * elem;
        enc.channels[c].user_line_stride = (int32_t)stride;
        enc.channels[c].user_bytes_per_element = (int16_t)elem;
        enc.channels[c].user_data_type = (uint16_t)ptype;
      }
      j->r = exr_encoding_choose_default_routines(ex, part, &enc);
      if (!j->r && zip && enc.compress_fn) { /* ZIP through libdeflate */
        int me = 0;
#ifdef _OPENMP
        me = omp_get_thread_num();
#endif
        j->zip = &zips[me];
        enc.compress_fn = zip_compress;
      }
      if (!j->r) {
        /* no waiting for the chunk order here: the bytes are kept, and
         * written in order below, where the order is checked */
        enc.encoding_user_data = j;
        enc.yield_until_ready_fn = NULL;
        enc.write_fn = keep_chunk;
        j->r = exr_encoding_run(ex, part, &enc);
      }
      if (j->zip && enc.compressed_buffer == j->zip->out) enc.compressed_buffer = NULL, enc.compressed_alloc_size = 0;
      exr_encoding_destroy(ex, &enc);
    write:
#ifdef _OPENMP
#pragma omp ordered
#endif
      {
        if (!lr) lr = j->r;
        if (!lr && !r && !st)
          lr = plain ? exr_write_scanline_chunk(ex, part, ty * chh, j->data, j->size)
                     : exr_write_tile_chunk(ex, part, tx, ty, k, k, j->data, j->size);
      }
      tk_free(ctx, j->data);
    }
    r = lr;
    tk_image_free(ctx, &lvl);
    if (!r && !st && (st = tk__progress(ctx, (double)(k + 1) / chain->num_levels))) break;
  }
  for (int i = 0; zips && i < max_threads; i++) {
    if (zips[i].c) libdeflate_free_compressor(zips[i].c);
    tk_free(ctx, zips[i].tmp);
    tk_free(ctx, zips[i].out);
  }
  tk_free(ctx, zips);
  tk_image_free(ctx, &first);
  exr_result_t fr = tk__exr_end_write(&ex);
  if (r || fr || st) {
    tk__tmp_discard(ctx, tmp);
    if (st) return st;
    return tk__fail(ctx, TK_ERR_IO, "%s: OpenEXR could not write it (%s)", path,
                    exr_get_default_error_message(r ? r : fr));
  }
  return tk__tmp_commit(ctx, tmp, path);
}

tk_status tk__exr_write(const tk_ctx *ctx, const char *path, const tk_mip_chain *chain,
                        const tk_mip_write_opts *opts) {
  return write_exr(ctx, path, chain, opts, 0, 0);
}

tk_status tk__exr_write_image(const tk_ctx *ctx, const char *path, const tk_image *image,
                              const tk_write_opts *wopts) {
  tk_mip_chain one;
  memset(&one, 0, sizeof one);
  one.levels[0] = *image;
  one.num_levels = 1;
  tk_mip_write_opts o;
  tk_mip_write_opts_init(&o);
  o.format = wopts ? wopts->format : TK_FORMAT_NONE;
  o.compression = wopts ? wopts->compression : NULL;
  o.options = wopts ? wopts->options : NULL;
  return write_exr(ctx, path, &one, &o, 1, wopts ? wopts->envmap : 0);
}
