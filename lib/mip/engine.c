/* The streaming engines: one level made from another (tk__run_level), or
 * two at once, the first never stored in float (tk__run_two_levels).
 * Threads take bands of output rows; each fetches its windows' source rows
 * through its own ring (ring.c), filters them (passes.c) and finishes the
 * rows while they are in cache (post.c). */
#include "mip_internal.h"

#ifdef _OPENMP
#include <omp.h>
#endif

int tk__thread_count(const tk_ctx *ctx, int64_t work) {
  int t = tk__ctx(ctx)->threads;
  if (work < 65536) return 1; /* not worth waking threads */
#ifdef _OPENMP
  if (t <= 0) t = omp_get_max_threads();
#endif
  return t < 1 ? 1 : t;
}


/* Whether output rows y..y+3 of job j (of rows up to y1) go through vsum4:
 * inside a 2:1 axis whose shared weights are none 0 (gather leaves 0s out). */
static int group4(const tk__level_job *j, int32_t y, int32_t y1) {
  const tk__axis *ay = j->ay;
  if (j->minmax || !ay->uniform2 || y < ay->lo || y + 4 > ay->hi || y + 4 > y1) return 0;
  for (int t = 0; t < ay->taps; t++)
    if (ay->weight[(size_t)ay->lo * ay->taps + t] == 0) return 0;
  return 1;
}

/* One output row from its gathered window: the vertical pass (unless
 * have_v: vout already holds it, or drow when the rows keep their width),
 * then the horizontal pass into drow. */
static void filter_gathered(const tk__level_job *j, const float *const *rows, const float *w, int used, float *vout,
                            float *drow, int have_v) {
  const tk__axis *ax = j->ax, *ay = j->ay;
  const int nc = j->src->channels;
  const int hfilter = ax->src != ax->dst, vfilter = ay->src != ay->dst;
  if (!hfilter) {
    if (!have_v) tk__vrow(rows, w, used, (size_t)ax->dst * nc, drow, j->minmax);
    return;
  }
  const float *hs = rows[0];
  if (vfilter) {
    if (!have_v) tk__vrow(rows, w, used, (size_t)ax->src * nc, vout, j->minmax);
    hs = vout;
  }
  tk__hrow(hs, drow, ax, nc, j->minmax);
}

/* Output rows y..y+3 of job j (group4) into drow[0..3], unfinished: the
 * taps + 6 rows of their windows (none wrapped) through the ring, vsum4
 * (into vt[], or straight into drow when the rows keep their width), then
 * each row's horizontal pass. */
static void filter_group4(const tk__level_job *j, tk__row_ring *rg, int32_t y, int32_t own0, int32_t own1,
                          const float **rows, float *const *vt, float *const *drow, float *scratch) {
  const tk__axis *ax = j->ax, *ay = j->ay;
  const int hfilter = ax->src != ax->dst;
  for (int p = 0; p < ay->taps + 6; p++) {
    const int32_t r = ay->first[y] + p;
    rows[p] = tk__ring_fetch(j, rg, r, r, own0, own1, scratch);
  }
  const float *w = &ay->weight[(size_t)ay->lo * ay->taps]; /* shared by the four */
  float *vout[4];
  for (int k = 0; k < 4; k++) vout[k] = hfilter ? vt[k] : drow[k];
  tk__vsum4(rows, w, ay->taps, (size_t)(hfilter ? ax->src : ax->dst) * j->src->channels, vout);
  for (int k = 0; k < 4; k++) filter_gathered(j, rows, w, ay->taps, vout[k], drow[k], 1);
}

/* The source rows whose statistics a thread that makes output rows y0..y1-1
 * records. */
static void owned_source_rows(const tk__level_job *j, int32_t y0, int32_t y1, int32_t *own0, int32_t *own1) {
  const int32_t sh = j->src->height, dh = j->dst->height;
  *own0 = (int32_t)((int64_t)y0 * sh / dh), *own1 = (int32_t)((int64_t)y1 * sh / dh);
}

/* A thread's working memory in an engine: one block of floats carved into
 * named rows, and the window arrays. */
typedef struct thread_scratch {
  float *block;       /* the allocation the rows below are carved from */
  float *vt[4];       /* vertical results of up to four rows (source width) */
  float *vb[2];       /* tk__run_two_levels: level B's two vertical results */
  float *conv;        /* finishing and conversion scratch (tk__finish_row) */
  const float **rows; /* the rows of windows */
  float *w;           /* their weights */
} thread_scratch;

/* nvt rows of vt_n floats, nvb of vb_n, then conv_n floats (the block at
 * least at_least floats), and window arrays of nrows rows and nw weights.
 * 1 when allocated; scratch_free either way. */
static int scratch_alloc(const tk_ctx *ctx, thread_scratch *s, int nvt, size_t vt_n, int nvb, size_t vb_n,
                         size_t conv_n, size_t at_least, int nrows, int nw) {
  memset(s, 0, sizeof *s);
  size_t total = (size_t)nvt * vt_n + (size_t)nvb * vb_n + conv_n;
  if (total < at_least) total = at_least;
  s->block = tk_alloc(ctx, total * sizeof(float));
  s->rows = tk_alloc(ctx, sizeof(float *) * (size_t)nrows);
  s->w = tk_alloc(ctx, sizeof(float) * (size_t)nw);
  if (!s->block || !s->rows || !s->w) return 0;
  float *p = s->block;
  for (int k = 0; k < nvt; k++, p += vt_n) s->vt[k] = p;
  for (int k = 0; k < nvb; k++, p += vb_n) s->vb[k] = p;
  s->conv = p;
  return 1;
}

static void scratch_free(const tk_ctx *ctx, thread_scratch *s) {
  tk_free(ctx, s->block);
  tk_free(ctx, s->rows);
  tk_free(ctx, s->w);
}

/* This thread's share [*y0, *y1) of n rows. */
static void thread_band(int32_t n, int32_t *y0, int32_t *y1) {
  int tid = 0, nt = 1;
#ifdef _OPENMP
  tid = omp_get_thread_num(), nt = omp_get_num_threads();
#endif
  *y0 = (int32_t)((int64_t)n * tid / nt), *y1 = (int32_t)((int64_t)n * (tid + 1) / nt);
}

tk_status tk__run_level(const tk_ctx *ctx, const tk__level_job *j, int threads) {
  const int nc = j->src->channels;
  const tk__axis *ax = j->ax, *ay = j->ay;
  const int32_t sw = j->src->width, dh = j->dst->height;
  const size_t srow_n = (size_t)sw * nc, drow_n = (size_t)j->dst->width * nc;
  const int taps = ay->taps;
  const int spread = tk__window_spread(ay); /* windows further apart than a window: one row at a time */
  const int hfilter = ax->src != ax->dst, vfilter = ay->src != ay->dst;
  const int box2 = j->decode && !j->minmax && tk__is_box2(ax) && tk__is_box2(ay);
  int failed = 0;
  if (j->dst2 && !box2) return TK_ERR_INTERNAL; /* the caller checks the conditions */
  const int fused = box2 && j->dst2; /* bands of the second level's rows */
  const int32_t bands_of = fused ? j->dst2->height : dh;
  if (threads > bands_of) threads = bands_of;
#ifdef _OPENMP
#pragma omp parallel num_threads(threads) if (threads > 1)
#endif
  {
    int32_t y0, y1;
    thread_band(bands_of, &y0, &y1);
    if (fused) y0 *= 2, y1 *= 2;
    int32_t own0, own1;
    owned_source_rows(j, y0, y1, &own0, &own1);
    /* per thread: the ring of decoded rows, the vertical results, scratch */
    thread_scratch s;
    tk__row_ring rg = {0};
    const size_t conv_n = drow_n + (size_t)(sw > j->dst->width ? sw : j->dst->width) * 8;
    if (!scratch_alloc(ctx, &s, hfilter ? 4 : 0, srow_n + 24, 0, 0, conv_n,
                       box2 ? tk__box2_floats(sw, j->dst->width) : 0, taps * 2 + 6, taps * 2) ||
        (j->decode && !box2 && !tk__ring_init(ctx, &rg, tk__ring_slots(ay, 4), srow_n))) {
#ifdef _OPENMP
#pragma omp atomic write
#endif
      failed = 1;
    } else {
      if (box2) tk__box2_rows(j, y0, y1, own0, own1, s.block);
      for (int32_t y = box2 ? y1 : y0; y < y1;) {
        if (group4(j, y, y1)) { /* four rows, each window row read once */
          float *drow[4];
          for (int k = 0; k < 4; k++) drow[k] = tk_image_row(j->dst, y + k);
          filter_group4(j, &rg, y, own0, own1, s.rows, s.vt, drow, s.conv);
          for (int k = 0; k < 4; k++) tk__finish_row(j, y + k, s.conv);
          y += 4;
          continue;
        }
        /* two output rows at a time: each vertical window read once from
         * the ring for both (their rows overlap), the same sums per row */
        const int pair = !j->minmax && spread <= taps && y + 1 < y1;
        const int nrow = pair ? 2 : 1;
        int used[2];
        const float **rw[2] = {s.rows, s.rows + taps};
        float *wu[2] = {s.w, s.w + taps};
        for (int k = 0; k < nrow; k++) used[k] = tk__gather(j, &rg, y + k, own0, own1, rw[k], wu[k], s.conv);
        float *drow[2] = {tk_image_row(j->dst, y), pair ? tk_image_row(j->dst, y + 1) : NULL};
        float *vout[2] = {hfilter ? s.vt[0] : drow[0], hfilter ? s.vt[1] : drow[1]};
        const int have_v = pair && vfilter;
        if (have_v)
          tk__vsum2(rw[0], wu[0], used[0], rw[1], wu[1], used[1], hfilter ? srow_n : drow_n, vout[0], vout[1]);
        for (int k = 0; k < nrow; k++) {
          filter_gathered(j, rw[k], wu[k], used[k], vout[k], drow[k], have_v);
          tk__finish_row(j, y + k, s.conv);
        }
        y += nrow;
      }
    }
    scratch_free(ctx, &s);
    tk__ring_free(ctx, &rg);
  }
  return failed ? TK_ERR_NO_MEMORY : TK_OK;
}

/* What a thread needs to make rows of level A in run_two_levels. */
typedef struct a_rows {
  const tk__level_job *ja;
  tk__level_job plain; /* ja without the encoding: rows another thread encodes */
  tk__row_ring *r0;    /* A's source rows */
  int32_t own0, own1, a0, a1; /* the source rows and A rows that are ours */
  uint8_t *done;   /* A rows encoded */
  const thread_scratch *s;
} a_rows;

/* A row y made into dest: post-processed, and encoded when it is ours. */
static void finish_a_row(a_rows *m, int32_t y, float *dest) {
  const tk__level_job *ja = m->ja;
  const int mine = y >= m->a0 && y < m->a1 && !m->done[y];
  tk__finish_row_at(mine ? ja : &m->plain, dest, ja->dst->width, tk_image_row(ja->out, y), m->s->conv);
  if (mine) m->done[y] = 1;
}

/* Rows r[0..n) of A into dest[0..n): filtered (four at a time through
 * vsum4 when consecutive inside the image, else two at a time when
 * consecutive, as the one-level engine groups them), post-processed, and
 * encoded when ours. */
static void make_a_rows(a_rows *m, const int32_t *r, float *const *dest, int n) {
  const tk__level_job *ja = m->ja;
  const int ta = ja->ay->taps, nc = ja->src->channels;
  const int hfilter = ja->ax->src != ja->ax->dst, vfilter = ja->ay->src != ja->ay->dst;
  const size_t vn = (size_t)(hfilter ? ja->ax->src : ja->ax->dst) * nc;
  for (int i = 0; i < n;) {
    if (i + 4 <= n && r[i + 3] == r[i] + 3 && r[i + 1] == r[i] + 1 && r[i + 2] == r[i] + 2 &&
        group4(ja, r[i], ja->dst->height)) {
      filter_group4(ja, m->r0, r[i], m->own0, m->own1, m->s->rows, m->s->vt, dest + i, m->s->conv);
      for (int k = 0; k < 4; k++) finish_a_row(m, r[i + k], dest[i + k]);
      i += 4;
      continue;
    }
    const int two = !ja->minmax && i + 1 < n && r[i + 1] == r[i] + 1; /* vsum2 has no min/max */
    const float **rows[2] = {m->s->rows, m->s->rows + ta};
    float *w[2] = {m->s->w, m->s->w + ta};
    int used[2];
    for (int k = 0; k <= two; k++) used[k] = tk__gather(ja, m->r0, r[i + k], m->own0, m->own1, rows[k], w[k], m->s->conv);
    const int have_v = two && vfilter;
    if (have_v)
      tk__vsum2(rows[0], w[0], used[0], rows[1], w[1], used[1], vn, hfilter ? m->s->vt[0] : dest[i],
                hfilter ? m->s->vt[1] : dest[i + 1]);
    for (int k = 0; k <= two; k++) {
      filter_gathered(ja, rows[k], w[k], used[k], m->s->vt[k], dest[i + k], have_v);
      finish_a_row(m, r[i + k], dest[i + k]);
    }
    i += 1 + two;
  }
}

/* Two levels from one source, streaming: level A (ja: its dst holds only
 * the size) and from it level B (jb: src is A's size, dst B's working
 * float). A thread takes a band of B's rows; the rows of A their windows
 * need are made into a second ring as they are asked for (the rows at a
 * band's edges by both neighbours), so A is never stored in float. Each row
 * of A is encoded to ja->out once, by the thread whose share of A's rows
 * holds it (rows of its share no window of its band asked for are made at
 * the end). The arithmetic of every row is the one-level engine's. */
tk_status tk__run_two_levels(const tk_ctx *ctx, const tk__level_job *ja, const tk__level_job *jb, int threads) {
  const int nc = ja->src->channels;
  const int32_t sw = ja->src->width, ha = ja->dst->height, hb = jb->dst->height;
  const size_t srow_n = (size_t)sw * nc, arow_n = (size_t)ja->dst->width * nc;
  const int ta = ja->ay->taps, tb = jb->ay->taps;
  uint8_t *done = tk_alloc(ctx, (size_t)ha);
  if (!done) return TK_ERR_NO_MEMORY;
  memset(done, 0, (size_t)ha);
  int failed = 0;
  if (threads > hb) threads = hb;
#ifdef _OPENMP
#pragma omp parallel num_threads(threads) if (threads > 1)
#endif
  {
    int32_t z0, z1;
    thread_band(hb, &z0, &z1);
    a_rows m = {0};
    m.ja = ja, m.plain = *ja, m.plain.encode = NULL, m.done = done;
    thread_band(ha, &m.a0, &m.a1);
    owned_source_rows(ja, m.a0, m.a1, &m.own0, &m.own1);
    const int na = 2 * ta > ta + 6 ? 2 * ta : ta + 6; /* A's window rows: two rows', or four in a group */
    thread_scratch s;
    m.s = &s;
    int32_t *miss = tk_alloc(ctx, sizeof(int32_t) * (size_t)(2 * tb));
    float **dest = tk_alloc(ctx, sizeof(float *) * (size_t)(2 * tb));
    tk__row_ring r0 = {0}, ra = {0};
    m.r0 = &r0;
    if (!scratch_alloc(ctx, &s, 4, srow_n + 24, 2, arow_n + 24, (size_t)sw * 8, 0, na + 2 * tb, 2 * ta + 2 * tb) ||
        !miss || !dest || (ja->decode && !tk__ring_init(ctx, &r0, tk__ring_slots(ja->ay, 4), srow_n)) ||
        !tk__ring_init(ctx, &ra, tk__ring_slots(jb->ay, 2), arow_n)) {
#ifdef _OPENMP
#pragma omp atomic write
#endif
      failed = 1;
    } else {
      const float **rb[2] = {s.rows + na, s.rows + na + tb};
      float *wb[2] = {s.w + 2 * ta, s.w + 2 * ta + tb};
      const int vfilter_b = jb->ay->src != jb->ay->dst, hfilter_b = jb->ax->src != jb->ax->dst;
      const int pairs = tk__ring_slots(jb->ay, 2) > tb; /* the ring holds two windows */
      for (int32_t z = z0; z < z1;) {
        /* two rows of B at a time, so that the rows of A they miss come
         * four at a time (vsum4) */
        const int nz = pairs && z + 1 < z1 ? 2 : 1;
        int nm = 0, nb[2];
        for (int k = 0; k < nz; k++) {
          const int32_t *idx = &jb->ay->index[(size_t)(z + k) * tb];
          const float *wt = &jb->ay->weight[(size_t)(z + k) * tb];
          nb[k] = 0;
          for (int t = 0; t < tb; t++) {
            if (wt[t] == 0) continue;
            const int slot = tk__ring_slot(&ra, (int64_t)jb->ay->first[z + k] + t);
            float *buf = ra.buf + (size_t)slot * ra.stride;
            if (ra.tag[slot] != idx[t]) ra.tag[slot] = miss[nm] = idx[t], dest[nm++] = buf;
            rb[k][nb[k]] = buf, wb[k][nb[k]++] = wt[t];
          }
        }
        make_a_rows(&m, miss, dest, nm);
        const int have_v = nz == 2 && vfilter_b && !jb->minmax;
        float *drow[2] = {tk_image_row(jb->dst, z), nz == 2 ? tk_image_row(jb->dst, z + 1) : NULL};
        if (have_v)
          tk__vsum2(rb[0], wb[0], nb[0], rb[1], wb[1], nb[1], (size_t)(hfilter_b ? jb->ax->src : jb->ax->dst) * nc,
                    hfilter_b ? s.vb[0] : drow[0], hfilter_b ? s.vb[1] : drow[1]);
        for (int k = 0; k < nz; k++) {
          filter_gathered(jb, rb[k], wb[k], nb[k], s.vb[k], drow[k], have_v);
          tk__finish_row(jb, z + k, s.conv);
        }
        z += nz;
      }
      for (int32_t r = m.a0; r < m.a1; r++) /* our rows of A no window asked for */
        if (!done[r]) make_a_rows(&m, &r, &ra.buf, 1);
    }
    scratch_free(ctx, &s);
    tk_free(ctx, miss);
    tk_free(ctx, dest);
    tk__ring_free(ctx, &r0);
    tk__ring_free(ctx, &ra);
  }
  tk_free(ctx, done);
  return failed ? TK_ERR_NO_MEMORY : TK_OK;
}

