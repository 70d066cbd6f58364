/* The ring of a thread's decoded source rows: each row of a level's source
 * is decoded to the working form once (or read in place), analysed when
 * the thread owns it, and kept while the windows of the next output rows
 * hold it; and the window of an output row gathered through it. */
#include "mip_internal.h"

/* Slots for the windows of n consecutive output rows of axis ay (one
 * window when they lie further apart than a window). */
int tk__window_spread(const tk__axis *ay) {
  int spread = 0;
  for (int32_t y = 0; y + 1 < ay->dst; y++)
    if (ay->first[y + 1] - ay->first[y] > spread) spread = ay->first[y + 1] - ay->first[y];
  return spread;
}

int tk__ring_slots(const tk__axis *ay, int n) {
  int spread = tk__window_spread(ay);
  if (spread > ay->taps) spread = 0;
  return ay->taps + (n - 1) * spread;
}

int tk__ring_init(const tk_ctx *ctx, tk__row_ring *rg, int n, size_t row_n) {
  rg->n = n, rg->stride = row_n + 24;
  rg->buf = tk_alloc(ctx, sizeof(float) * rg->stride * (size_t)n);
  rg->tag = tk_alloc(ctx, sizeof(int32_t) * (size_t)n);
  rg->ptr = tk_alloc(ctx, sizeof(float *) * (size_t)n);
  if (!rg->buf || !rg->tag || !rg->ptr) return 0;
  for (int i = 0; i < n; i++) rg->tag[i] = -1;
  return 1;
}

void tk__ring_free(const tk_ctx *ctx, tk__row_ring *rg) {
  tk_free(ctx, rg->buf);
  tk_free(ctx, rg->tag);
  tk_free(ctx, rg->ptr);
}

/* Source row r of job j at window position u, in the working form: read in
 * place (working float sources, and float inputs already in that form
 * unless a row needs fixing) or decoded into its slot once; its statistics
 * recorded when the thread owns it. */
const float *tk__ring_fetch(const tk__level_job *j, tk__row_ring *rg, int64_t u, int32_t r, int32_t own0,
                            int32_t own1, float *scratch) {
  if (!j->decode) return tk_image_row(j->src, r);
  const int slot = tk__ring_slot(rg, u);
  if (rg->tag[slot] == r) return rg->ptr[slot];
  const int32_t sw = j->src->width;
  const float *in_place = tk__in_place(j, tk_image_row(j->src, r), (size_t)sw * j->src->channels);
  float *buf = rg->buf + (size_t)slot * rg->stride;
  if (in_place) {
    if (j->stats && r >= own0 && r < own1 && !j->stats[r].done) {
      tk__stats_acc acc;
      memset(&acc, 0, sizeof acc);
      tk__stats_add(j, in_place, sw, &acc);
      tk__stats_finish(j, &acc, &j->stats[r]);
    }
  } else {
    tk__conv_row(j->decode, tk_image_row(j->src, r), buf, (size_t)sw, scratch);
    tk__after_decode(j, buf, r, r >= own0 && r < own1, 1);
  }
  rg->tag[slot] = r;
  rg->ptr[slot] = in_place ? in_place : buf;
  return rg->ptr[slot];
}

/* The window of output row y: its rows (through the ring) and weights, the
 * taps of weight 0 left out. Returns how many. */
int tk__gather(const tk__level_job *j, tk__row_ring *rg, int32_t y, int32_t own0, int32_t own1, const float **rows,
               float *w, float *scratch) {
  const tk__axis *ay = j->ay;
  const int32_t *idx = &ay->index[(size_t)y * ay->taps];
  const float *wt = &ay->weight[(size_t)y * ay->taps];
  int used = 0;
  for (int t = 0; t < ay->taps; t++) {
    if (wt[t] == 0) continue;
    rows[used] = tk__ring_fetch(j, rg, (int64_t)ay->first[y] + t, idx[t], own0, own1, scratch);
    w[used++] = wt[t];
  }
  return used;
}

