/* OpenEXR files read through OpenEXR's C API (OpenEXRCore): the chunks
 * (scanline blocks or level-0 tiles) decoded in parallel, each thread with
 * its own decode pipeline, ZIP decompressed by libdeflate (OpenEXRCore 3.1
 * inflates with zlib), the channels interleaved straight into the image.
 * The files OpenImageIO would read differently are handed back to it
 * (*fallback): several parts, deep data, subsampled or mixed-type or
 * integer channels, channel sets other than R G B [A], Y [A], R G, DWA
 * compression (which OpenEXRCore 3.1 does not decode), B44 of float. Read as
 * OpenImageIO reads them: alpha premultiplied, linear unless an
 * "oiio:ColorSpace" attribute says otherwise. */
#include "internal_io.h"
#include "texkit/io.h"

#include <sys/stat.h>
#include <libdeflate.h>
#include <openexr.h>

#include "exr_common.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#ifdef _OPENMP
#include <omp.h>
#endif

/* A thread's inflater and scratch for EXR's ZIP. */
typedef struct unzip_state {
  struct libdeflate_decompressor *d;
  uint8_t *tmp;
  size_t cap;
} unzip_state;

/* t[i] = t[i - 1] + t[i] - 128 over the whole buffer: a running sum of
 * bytes, 16 at a time (the sums within a vector in four doubling steps,
 * plus the last sum of the vector before). */
static void undo_predictor(uint8_t *t, size_t n) {
  if (!n) return;
  t[0] = (uint8_t)(t[0] + 128); /* so that every byte loses 128 below */
  const tk_v16b zero = {0}, bias = zero + 128;
  tk_v16b carry = zero;
  size_t i = 0;
  for (; i + 16 <= n; i += 16) {
    tk_v16b v = *(tk_v16b *)(t + i) - bias;
    v += __builtin_shufflevector(zero, v, 15, 16, 17, 18, 19, 20, 21, 22, 23, 24, 25, 26, 27, 28, 29, 30);
    v += __builtin_shufflevector(zero, v, 14, 15, 16, 17, 18, 19, 20, 21, 22, 23, 24, 25, 26, 27, 28, 29);
    v += __builtin_shufflevector(zero, v, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22, 23, 24, 25, 26, 27);
    v += __builtin_shufflevector(zero, v, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22, 23);
    v += carry;
    *(tk_v16b *)(t + i) = v;
    carry = __builtin_shufflevector(v, v, 15, 15, 15, 15, 15, 15, 15, 15, 15, 15, 15, 15, 15, 15, 15, 15);
  }
  uint8_t run = i ? t[i - 1] : 0;
  for (; i < n; i++) t[i] = run = (uint8_t)(run + t[i] - 128);
}

/* The first half of t to the even bytes of out, the second to the odd. */
static void interleave(const uint8_t *t, uint8_t *out, size_t n) {
  const uint8_t *even = t, *odd = t + (n + 1) / 2;
  size_t i = 0;
  for (; i + 32 <= n; i += 32, even += 16, odd += 16) {
    const tk_v16b e = *(const tk_v16b *)even, o = *(const tk_v16b *)odd;
    *(tk_v16b *)(out + i) = __builtin_shufflevector(e, o, 0, 16, 1, 17, 2, 18, 3, 19, 4, 20, 5, 21, 6, 22, 7, 23);
    *(tk_v16b *)(out + i + 16) =
        __builtin_shufflevector(e, o, 8, 24, 9, 25, 10, 26, 11, 27, 12, 28, 13, 29, 14, 30, 15, 31);
  }
  for (; i + 1 < n; i += 2) out[i] = *even++, out[i + 1] = *odd++;
  if (i < n) out[i] = *even;
}

/* EXR's ZIP undone: a zlib stream, then each byte the previous plus its
 * difference minus 128, then the first half of the bytes to the even
 * positions and the second half to the odd ones. */
static exr_result_t unzip_chunk(exr_decode_pipeline_t *dec) {
  unzip_state *z = dec->decoding_user_data;
  const size_t packed = dec->chunk.packed_size, n = dec->chunk.unpacked_size;
  if (packed == n) { /* stored as it is */
    if (!dec->unpacked_buffer) dec->unpacked_buffer = dec->packed_buffer;
    else if (dec->unpacked_buffer != dec->packed_buffer) memcpy(dec->unpacked_buffer, dec->packed_buffer, n);
    return EXR_ERR_SUCCESS;
  }
  if (!dec->unpacked_buffer || dec->unpacked_alloc_size < n) {
    void *p = malloc(n ? n : 1); /* OpenEXRCore's default allocator: freed by it */
    if (!p) return EXR_ERR_OUT_OF_MEMORY;
    if (dec->unpacked_buffer && dec->unpacked_buffer != dec->packed_buffer) free(dec->unpacked_buffer);
    dec->unpacked_buffer = p, dec->unpacked_alloc_size = n;
  }
  if (z->cap < n) {
    uint8_t *t = realloc(z->tmp, n);
    if (!t) return EXR_ERR_OUT_OF_MEMORY;
    z->tmp = t, z->cap = n;
  }
  size_t got = 0;
  if (libdeflate_zlib_decompress(z->d, dec->packed_buffer, packed, z->tmp, n, &got) != LIBDEFLATE_SUCCESS ||
      got != n)
    return EXR_ERR_CORRUPT_CHUNK;
  undo_predictor(z->tmp, n);
  interleave(z->tmp, dec->unpacked_buffer, n);
  return EXR_ERR_SUCCESS;
}

/* Where each channel of the file goes among ours, or -1 when the set of
 * channels is not one texkit reads as OpenImageIO does. */
static int channel_map(const exr_attr_chlist_t *cl, int map[], int *channels, int *alpha) {
  int has[5] = {0}; /* R G B A Y */
  static const char *names[5] = {"R", "G", "B", "A", "Y"};
  if (cl->num_channels < 1 || cl->num_channels > 4) return -1;
  for (int i = 0; i < cl->num_channels; i++) {
    int k = -1;
    for (int j = 0; j < 5; j++)
      if (!strcmp(cl->entries[i].name.str, names[j])) k = j;
    if (k < 0 || has[k]) return -1;
    has[k] = 1;
  }
  const int rgb = has[0] && has[1] && has[2] && !has[4], grey = has[4] && !has[0] && !has[1] && !has[2];
  const int rg = has[0] && has[1] && !has[2] && !has[3] && !has[4]; /* two data channels */
  if (!rgb && !grey && !rg) return -1;
  *alpha = has[3];
  *channels = (rgb ? 3 : rg ? 2 : 1) + has[3];
  for (int i = 0; i < cl->num_channels; i++) {
    const char *s = cl->entries[i].name.str;
    map[i] = !strcmp(s, "A") ? *channels - 1 : !strcmp(s, "Y") || !strcmp(s, "R") ? 0 : !strcmp(s, "G") ? 1 : 2;
  }
  return 0;
}

/* The file's layout, as far as texkit reads it. */
typedef struct exr_layout {
  int tiled, channels, alpha, map[4];
  exr_pixel_type_t type;
  exr_compression_t comp;
  int32_t x0, y0, width, height;
  int32_t chunk_w, chunk_h, chunks_x, chunks_y; /* tiles of level 0, or blocks of rows */
  tk_colorspace colorspace;
} exr_layout;

static int layout_of(exr_context_t ex, exr_layout *L) {
  int parts = 0;
  exr_storage_t storage;
  const exr_attr_chlist_t *cl = NULL;
  exr_attr_box2i_t dw;
  memset(L, 0, sizeof *L);
  if (exr_get_count(ex, &parts) || parts != 1 || exr_get_storage(ex, 0, &storage) ||
      (storage != EXR_STORAGE_SCANLINE && storage != EXR_STORAGE_TILED) || exr_get_channels(ex, 0, &cl) || !cl ||
      exr_get_data_window(ex, 0, &dw) || exr_get_compression(ex, 0, &L->comp))
    return -1;
  if (channel_map(cl, L->map, &L->channels, &L->alpha)) return -1;
  if (L->comp == EXR_COMPRESSION_DWAA || L->comp == EXR_COMPRESSION_DWAB) return -1; /* not in OpenEXRCore 3.1 */
  L->type = cl->entries[0].pixel_type;
  for (int i = 0; i < cl->num_channels; i++)
    if (cl->entries[i].pixel_type != L->type || cl->entries[i].x_sampling != 1 || cl->entries[i].y_sampling != 1)
      return -1;
  if (L->type != EXR_PIXEL_HALF && L->type != EXR_PIXEL_FLOAT) return -1;
  /* B44 keeps float channels as they are; OpenEXRCore 3.1 reads those
   * otherwise than the C++ library does */
  if ((L->comp == EXR_COMPRESSION_B44 || L->comp == EXR_COMPRESSION_B44A) && L->type == EXR_PIXEL_FLOAT) return -1;
  L->x0 = dw.min.x, L->y0 = dw.min.y;
  const int64_t w = (int64_t)dw.max.x - dw.min.x + 1, h = (int64_t)dw.max.y - dw.min.y + 1;
  if (w < 1 || h < 1 || w > INT32_MAX || h > INT32_MAX) return -1; /* OpenImageIO says what is wrong */
  L->width = (int32_t)w, L->height = (int32_t)h;
  L->tiled = storage == EXR_STORAGE_TILED;
  if (L->tiled) {
    uint32_t tw, th;
    exr_tile_level_mode_t lm;
    exr_tile_round_mode_t rm;
    if (exr_get_tile_descriptor(ex, 0, &tw, &th, &lm, &rm) || !tw || !th || tw > INT32_MAX || th > INT32_MAX)
      return -1;
    L->chunk_w = (int32_t)tw, L->chunk_h = (int32_t)th;
    L->chunks_x = (int32_t)((w + tw - 1) / tw), L->chunks_y = (int32_t)((h + th - 1) / th);
  } else {
    int32_t lines = 0;
    if (exr_get_scanlines_per_chunk(ex, 0, &lines) || lines < 1) return -1;
    L->chunk_w = L->width, L->chunk_h = lines;
    L->chunks_x = 1, L->chunks_y = (int32_t)((h + lines - 1) / lines);
  }
  L->colorspace = TK_COLOR_LINEAR;
  const char *cs = NULL;
  int32_t len = 0;
  if (exr_attr_get_string(ex, 0, "oiio:ColorSpace", &len, &cs) == EXR_ERR_SUCCESS && cs) {
    char name[64];
    snprintf(name, sizeof name, "%.*s", (int)len, cs);
    tk_colorspace t;
    L->colorspace = tk_colorspace_parse(name, &t) == TK_OK ? t : TK_COLOR_UNKNOWN;
  }
  return 0;
}

/* One chunk decoded into the image. *ready: 0 before the thread's first
 * chunk, 1 once its pipeline exists, 2 once its routines are chosen. */
static exr_result_t decode_chunk(exr_context_t ex, const exr_layout *L, int32_t cx, int32_t cy, tk_image *img,
                                 exr_decode_pipeline_t *dec, int *ready, unzip_state *z) {
  exr_chunk_info_t ci;
  exr_result_t r = L->tiled ? exr_read_tile_chunk_info(ex, 0, cx, cy, 0, 0, &ci)
                            : exr_read_scanline_chunk_info(ex, 0, L->y0 + cy * L->chunk_h, &ci);
  if (r) return r;
  if (*ready) {
    r = exr_decoding_update(ex, 0, &ci, dec);
  } else {
    r = exr_decoding_initialize(ex, 0, &ci, dec);
    if (!r) *ready = 1; /* to be destroyed */
  }
  if (r) return r;
  const int32_t x = cx * L->chunk_w, y = cy * L->chunk_h;
  if (x + ci.width > img->width || y + ci.height > img->height || ci.width < 1 || ci.height < 1)
    return EXR_ERR_CORRUPT_CHUNK;
  const size_t elem = L->type == EXR_PIXEL_HALF ? 2 : 4;
  uint8_t *origin = (uint8_t *)tk_image_row(img, y) + (size_t)x * (size_t)L->channels * elem;
  for (int c = 0; c < dec->channel_count; c++) {
    exr_coding_channel_info_t *ch = &dec->channels[c];
    ch->decode_to_ptr = origin + (size_t)L->map[c] * elem;
    ch->user_pixel_stride = (int32_t)((size_t)L->channels * elem);
    ch->user_line_stride = (int32_t)tk_image_stride(img);
    ch->user_data_type = (uint16_t)L->type;
    ch->user_bytes_per_element = (int16_t)elem;
  }
  if (*ready == 1) { /* the first chunk: the routines for every chunk */
    if ((r = exr_decoding_choose_default_routines(ex, 0, dec))) return r;
    if (L->comp == EXR_COMPRESSION_ZIP || L->comp == EXR_COMPRESSION_ZIPS) {
      dec->decompress_fn = unzip_chunk;
      dec->decoding_user_data = z;
    }
    *ready = 2;
  }
  return exr_decoding_run(ex, 0, dec);
}

tk_status tk__exr_read(const tk_ctx *ctx, const char *path, tk_image *out, int pixels, int *fallback) {
  memset(out, 0, sizeof *out);
  *fallback = 0;
  tk_status st = tk__check_readable(ctx, path);
  if (st) return st;
  tk__exr_log log = {ctx, path, 1}; /* quiet until the file is known to be ours */
  exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
  init.error_handler_fn = tk__exr_on_error;
  init.user_data = &log;
  exr_context_t ex = NULL;
  exr_layout L;
  if (exr_start_read(&ex, path, &init) || layout_of(ex, &L)) { /* OpenImageIO reads it, or says why not */
    exr_finish(&ex);
    *fallback = 1;
    return TK_ERR_UNSUPPORTED;
  }
  log.quiet = 0;
  const tk_format fmt = L.type == EXR_PIXEL_HALF ? TK_FORMAT_F16 : TK_FORMAT_F32;
  size_t bytes;
  st = tk__image_check_size_of(ctx, path, L.width, L.height, L.channels, fmt, &bytes);
  struct stat fs;
  if (!st && pixels) st = stat(path, &fs) ? TK_ERR_IO : tk__check_claim(ctx, path, bytes, (uint64_t)fs.st_size);
  if (st) {
    exr_finish(&ex);
    return st;
  }
  tk_image img = {0};
  img.width = L.width, img.height = L.height, img.channels = L.channels, img.format = fmt;
  img.colorspace = L.colorspace;
  img.alpha = L.alpha ? TK_ALPHA_PREMULTIPLIED : TK_ALPHA_NONE;
  if (!pixels) {
    exr_finish(&ex);
    *out = img;
    return TK_OK;
  }
  if ((st = tk__image_alloc(ctx, L.width, L.height, L.channels, fmt, 0, &img))) { /* the chunks cover it */
    exr_finish(&ex);
    return st;
  }
  img.colorspace = L.colorspace;
  img.alpha = L.alpha ? TK_ALPHA_PREMULTIPLIED : TK_ALPHA_NONE;
  if ((st = tk__progress(ctx, 0))) { /* a cancel asked before any work; later ones reach thread 0 */
    tk_image_free(ctx, &img);
    exr_finish(&ex);
    return st;
  }
  const int64_t chunks = (int64_t)L.chunks_x * L.chunks_y;
  int threads = tk__ctx(ctx)->threads;
#ifdef _OPENMP
  if (threads <= 0) threads = omp_get_max_threads();
#endif
  if (threads < 1 || chunks < 4) threads = 1;
  int state = 0; /* 1: a chunk failed, 2: cancelled */
  int64_t done = 0;
#ifdef _OPENMP
#pragma omp parallel num_threads(threads)
#endif
  {
    exr_decode_pipeline_t dec = EXR_DECODE_PIPELINE_INITIALIZER;
    unzip_state z = {libdeflate_alloc_decompressor(), NULL, 0};
    int ready = 0;
#ifdef _OPENMP
#pragma omp for schedule(dynamic, 4)
#endif
    for (int64_t i = 0; i < chunks; i++) {
      int now;
#ifdef _OPENMP
#pragma omp atomic read
#endif
      now = state;
      if (now) continue;
      if (!z.d || decode_chunk(ex, &L, (int32_t)(i % L.chunks_x), (int32_t)(i / L.chunks_x), &img, &dec, &ready,
                               &z)) {
#ifdef _OPENMP
#pragma omp atomic write
#endif
        state = 1;
        continue;
      }
      int64_t d;
#ifdef _OPENMP
#pragma omp atomic capture
#endif
      d = ++done;
#ifdef _OPENMP
      if (omp_get_thread_num() == 0)
#endif
        if (tk__progress(ctx, (double)d / (double)chunks)) {
#ifdef _OPENMP
#pragma omp atomic write
#endif
          state = 2;
        }
    }
    if (ready) exr_decoding_destroy(ex, &dec);
    libdeflate_free_decompressor(z.d);
    free(z.tmp);
  }
  exr_finish(&ex);
  if (state) {
    tk_image_free(ctx, &img);
    return state == 2 ? TK_ERR_CANCELLED : tk__fail(ctx, TK_ERR_BAD_FILE, "%s: unreadable image data", path);
  }
  *out = img;
  return TK_OK;
}
