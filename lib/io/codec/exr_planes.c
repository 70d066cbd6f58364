/* Several mip chains written as the named channels of one tiled,
 * mip-mapped EXR (io.h, tk_mip_write_channels): maps of more than the four
 * channels a tk_image holds, such as the six of maketx --bumpslopes. Small
 * on purpose: OpenEXRCore's own encode routines (ZIP through its zlib),
 * the tiles of a row encoded in parallel and written in order. exr_core.c
 * is the fast writer of ordinary chains. */
#include "internal_io.h"
#include "texkit/io.h"

#include <openexr.h>

#include "exr_common.h"

#include <string.h>
#ifdef _OPENMP
#include <omp.h>
#endif

/* One tile's encoded bytes, kept until its turn to be written. */
typedef struct chunk {
  const tk_ctx *ctx;
  void *data;
  uint64_t size;
  exr_result_t r;
} chunk;

static exr_result_t keep(exr_encode_pipeline_t *enc) {
  chunk *c = enc->encoding_user_data;
  /* a chunk that did not compress is stored as packed (exr_core.c) */
  const int raw = enc->compressed_bytes >= enc->packed_bytes || !enc->compressed_buffer;
  const uint64_t n = raw ? enc->packed_bytes : enc->compressed_bytes;
  if (!(c->data = tk_alloc(c->ctx, n ? n : 1))) return EXR_ERR_OUT_OF_MEMORY;
  memcpy(c->data, raw ? enc->packed_buffer : enc->compressed_buffer, n);
  c->size = n;
  return EXR_ERR_SUCCESS;
}

/* Where channel `name` comes from: its chain, and its channel there. */
static void find_channel(const char *name, int nchains, const tk_mip_chain *chains, const char *const *names,
                         int *chain_out, int *channel_out) {
  int i = 0;
  for (int k = 0; k < nchains; k++)
    for (int c = 0; c < chains[k].levels[0].channels; c++, i++)
      if (!strcmp(names[i], name)) {
        *chain_out = k, *channel_out = c;
        return;
      }
  *chain_out = 0, *channel_out = 0; /* not reached: every channel was added from names */
}

/* Tile (tx, ty) of level k, encoded into *c. */
static void encode_tile(exr_context_t ex, int part, int32_t k, int tx, int ty, int tile, int nchains,
                        const tk_mip_chain *chains, const char *const *names, exr_pixel_type_t ptype, chunk *c) {
  const tk_image *l0 = &chains[0].levels[k];
  exr_chunk_info_t ci;
  if ((c->r = exr_write_tile_chunk_info(ex, part, tx, ty, k, k, &ci))) return;
  /* OpenEXRCore 3.1 reports full tiles at the edges of levels >= 1 */
  ci.width = tile < l0->width - tx * tile ? tile : l0->width - tx * tile;
  ci.height = tile < l0->height - ty * tile ? tile : l0->height - ty * tile;
  const int elem = ptype == EXR_PIXEL_FLOAT ? 4 : 2;
  int total = 0;
  for (int i = 0; i < nchains; i++) total += chains[i].levels[0].channels;
  ci.unpacked_size = (uint64_t)ci.width * (uint64_t)ci.height * (uint64_t)total * (uint64_t)elem;
  exr_encode_pipeline_t enc = EXR_ENCODE_PIPELINE_INITIALIZER;
  if ((c->r = exr_encoding_initialize(ex, part, &ci, &enc))) return;
  for (int i = 0; i < enc.channel_count; i++) {
    int from, ch;
    find_channel(enc.channels[i].channel_name, nchains, chains, names, &from, &ch);
    const tk_image *img = &chains[from].levels[k];
    const size_t bpp = (size_t)img->channels * elem;
    enc.channels[i].encode_from_ptr =
        (const uint8_t *)tk_image_row(img, ty * tile) + (size_t)(tx * tile) * bpp + (size_t)ch * elem;
    enc.channels[i].user_pixel_stride = (int32_t)bpp;
    enc.channels[i].user_line_stride = (int32_t)tk_image_stride(img);
    enc.channels[i].user_bytes_per_element = (int16_t)elem;
    enc.channels[i].user_data_type = (uint16_t)ptype;
  }
  c->r = exr_encoding_choose_default_routines(ex, part, &enc);
  if (!c->r) {
    enc.encoding_user_data = c;
    enc.yield_until_ready_fn = NULL; /* the order is kept (and checked) when the chunks are written */
    enc.write_fn = keep;
    c->r = exr_encoding_run(ex, part, &enc);
  }
  exr_encoding_destroy(ex, &enc);
}

tk_status tk__exr_write_channels(const tk_ctx *ctx, const char *path, int nchains, const tk_mip_chain *chains,
                                 const char *const *names, const tk_mip_write_opts *opts) {
  const tk_image *l0 = &chains[0].levels[0];
  const exr_pixel_type_t ptype = l0->format == TK_FORMAT_F32 ? EXR_PIXEL_FLOAT : EXR_PIXEL_HALF;
  const int tile = opts->tile_size > 0 ? opts->tile_size : 64;
  char *tmp = NULL;
  tk_status st = tk__tmp_create(ctx, path, &tmp);
  if (st) return st;
  tk__exr_log log = {ctx, path, 0};
  exr_context_t ex = NULL;
  int part = 0;
  exr_result_t r = tk__exr_start_write(&ex, tmp, &log, opts->zip_level > 0 ? (opts->zip_level < 9 ? opts->zip_level : 9) : 1);
  if (!r) r = exr_add_part(ex, "", EXR_STORAGE_TILED, &part);
  if (!r)
    r = exr_initialize_required_attr_simple(ex, part, l0->width, l0->height,
                                            tk__compression_none(opts->compression) ? EXR_COMPRESSION_NONE
                                                                                    : EXR_COMPRESSION_ZIP);
  if (!r)
    r = exr_set_tile_descriptor(ex, part, (uint32_t)tile, (uint32_t)tile, EXR_TILE_MIPMAP_LEVELS, EXR_TILE_ROUND_DOWN);
  int total = 0;
  for (int i = 0; i < nchains; i++) total += chains[i].levels[0].channels;
  for (int i = 0; i < total && !r; i++) r = exr_add_channel(ex, part, names[i], ptype, EXR_PERCEPTUALLY_LINEAR, 1, 1) < 0;
  tk__tex_meta meta; /* wrap modes, Software, textureformat: no pixel statistics */
  tk__tex_meta_make(l0, opts, 0, &meta);
  if (!r) r = exr_attr_set_string(ex, part, "textureformat", meta.textureformat);
  if (!r) r = exr_attr_set_string(ex, part, "wrapmodes", meta.wrapmodes);
  if (!r) r = exr_attr_set_string(ex, part, "Software", meta.software);
  if (!r) r = exr_write_header(ex);
  int threads = 1;
#ifdef _OPENMP
  threads = tk__ctx(ctx)->threads > 0 ? tk__ctx(ctx)->threads : omp_get_max_threads();
#endif
  for (int32_t k = 0; k < chains[0].num_levels && !r && !st; k++) {
    const tk_image *lk = &chains[0].levels[k];
    const int tx_count = (lk->width + tile - 1) / tile, ty_count = (lk->height + tile - 1) / tile;
    chunk *row = tk_calloc(ctx, (size_t)tx_count, sizeof *row);
    if (!row) st = TK_ERR_NO_MEMORY;
    for (int ty = 0; ty < ty_count && !r && !st; ty++) {
      /* a row of tiles encoded in parallel, then written in order */
#pragma omp parallel for schedule(dynamic) num_threads(threads) if (tx_count > 1 && threads > 1)
      for (int tx = 0; tx < tx_count; tx++) {
        row[tx] = (chunk){ctx, NULL, 0, 0};
        encode_tile(ex, part, k, tx, ty, tile, nchains, chains, names, ptype, &row[tx]);
      }
      for (int tx = 0; tx < tx_count; tx++) {
        if (!r) r = row[tx].r;
        if (!r) r = exr_write_tile_chunk(ex, part, tx, ty, k, k, row[tx].data, row[tx].size);
        tk_free(ctx, row[tx].data);
      }
    }
    tk_free(ctx, row);
    if (!r && !st) st = tk__progress(ctx, (double)(k + 1) / chains[0].num_levels);
  }
  const exr_result_t fr = tk__exr_end_write(&ex);
  if (r || fr || st) {
    tk__tmp_discard(ctx, tmp);
    return st ? st
              : tk__fail(ctx, TK_ERR_IO, "%s: OpenEXR could not write it (%s)", path,
                         exr_get_default_error_message(r ? r : fr));
  }
  return tk__tmp_commit(ctx, tmp, path);
}
