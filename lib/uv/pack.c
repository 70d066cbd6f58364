/* Packing charts (uv_internal.h): each turned to its smallest bounding
 * rectangle (one of its convex hull's edges lies on a side of it), then
 * dropped, largest first, onto a skyline of texel columns as in Tetris: its
 * lowest texel per column against the highest taken, padding texels apart
 * (its bottom widened by the padding), at the x and in the quarter turn
 * where its top comes lowest; holes under overhangs stay empty. The scale
 * is the largest that fits, by bisection. */
#include "uv_internal.h"

#include <stdlib.h>
#include <string.h>

typedef struct box {
  double c, s;     /* rotation taking the chart's u-v to the rectangle's frame */
  double x0, y0;   /* the rectangle's low corner in that frame */
  double w, h;     /* its size, in units of length */
  int32_t chart;
  int32_t px, py;  /* placement: texel of the low corner */
  int turned;      /* quarter turns counter-clockwise: 0..3 */
  int32_t atlas;   /* which atlas (UDIM tile) */
} box;

typedef struct pt {
  double x, y;
} pt;

static int cmp_pt(const void *a, const void *b) {
  const pt *p = a, *q = b;
  if (p->x != q->x) return p->x < q->x ? -1 : 1;
  return (p->y > q->y) - (p->y < q->y);
}

static double cross(pt o, pt a, pt b) { return (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x); }

/* Andrew's monotone chain: the hull of p[0..n-1] (sorted in place) into h,
 * counter-clockwise; returns its size. h holds 2 n + 1. */
static int32_t hull(pt *p, int32_t n, pt *h) {
  qsort(p, (size_t)n, sizeof *p, cmp_pt);
  int32_t k = 0;
  for (int32_t i = 0; i < n; i++) {
    while (k >= 2 && cross(h[k - 2], h[k - 1], p[i]) <= 0) k--;
    h[k++] = p[i];
  }
  for (int32_t i = n - 2, lo = k + 1; i >= 0; i--) {
    while (k >= lo && cross(h[k - 2], h[k - 1], p[i]) <= 0) k--;
    h[k++] = p[i];
  }
  return n > 1 ? k - 1 : n;
}

/* The smallest rectangle around the hull, over the directions of its edges. */
static void fit_box(const pt *h, int32_t n, box *b) {
  double best = INFINITY;
  b->c = 1, b->s = 0, b->x0 = b->y0 = b->w = b->h = 0;
  for (int32_t e = -1; e < n; e++) { /* e = -1: upright, for a hull of one point or of no length */
    double c = 1, s = 0;
    if (e >= 0) {
      const double dx = h[(e + 1) % n].x - h[e].x, dy = h[(e + 1) % n].y - h[e].y, l = sqrt(dx * dx + dy * dy);
      if (!(l > 0)) continue;
      c = dx / l, s = dy / l;
    }
    double lx = INFINITY, ly = INFINITY, hx = -INFINITY, hy = -INFINITY;
    for (int32_t i = 0; i < n; i++) {
      const double x = c * h[i].x + s * h[i].y, y = -s * h[i].x + c * h[i].y;
      lx = fmin(lx, x), hx = fmax(hx, x), ly = fmin(ly, y), hy = fmax(hy, y);
    }
    const double area = (hx - lx) * (hy - ly);
    if (area < best * (1 - 1e-9)) best = area, b->c = c, b->s = s, b->x0 = lx, b->y0 = ly, b->w = hx - lx, b->h = hy - ly;
  }
}

static int cmp_box(const void *a, const void *b) {
  const box *p = a, *q = b;
  const double x = p->w * p->h, y = q->w * q->h;
  if (x != y) return x > y ? -1 : 1;
  return (p->chart > q->chart) - (p->chart < q->chart);
}

/* A chart point in the frame of orientation o (quarter turns
 * counter-clockwise) of its w x h rectangle. */
static void orient(const box *b, int o, double u, double v, double *X, double *Y) {
  const double x = b->c * u + b->s * v - b->x0, y = -b->s * u + b->c * v - b->y0;
  switch (o) {
  case 0: *X = x, *Y = y; break;
  case 1: *X = b->h - y, *Y = x; break;
  case 2: *X = b->w - x, *Y = b->h - y; break;
  default: *X = y, *Y = b->w - x; break;
  }
}

/* The texel a coordinate of `len` units from the chart's edge falls in,
 * the chart placed half a texel in; eps makes the reservation a hair larger
 * than the float u-v can reach. */
static int32_t texel(double len, double scale, double eps) { return (int32_t)floor(0.5 + len * scale + eps); }

typedef struct packer {
  const tk__uv_charts *ch;
  const double *uv;
  int32_t width, pad;
  int32_t *sky;        /* per column: the highest row taken, or very low */
  int32_t *lo, *hi;    /* a chart's lowest and highest row per column */
  int32_t *blo;        /* lo widened by the padding: pad + width + pad */
} packer;

/* The columns of chart b in orientation o at `scale`: lo/hi per column
 * (conservative: every texel a triangle's bounding box touches); with
 * `rows`, the rows instead, lo/hi their lowest and highest column. Returns
 * the number of columns (rows), or -1 when wider or taller than the atlas. */
static int32_t profile(packer *p, const box *b, int o, double scale, int rows) {
  double w = (o & 1) ? b->h : b->w, h = (o & 1) ? b->w : b->h;
  if (rows) {
    const double t = w;
    w = h, h = t;
  }
  const int32_t nc = texel(w, scale, 1e-6) + 1;
  if (nc > p->width || texel(h, scale, 1e-6) + 1 > p->width) return -1;
  for (int32_t i = 0; i < nc; i++) p->lo[i] = INT32_MAX, p->hi[i] = -1;
  for (int32_t k = p->ch->start[b->chart]; k < p->ch->start[b->chart + 1]; k++) {
    const double *t = p->uv + 6 * (size_t)p->ch->faces[k];
    double lx = INFINITY, ly = INFINITY, hx = -INFINITY, hy = -INFINITY;
    for (int j = 0; j < 3; j++) {
      double X, Y;
      if (rows) orient(b, o, t[2 * j], t[2 * j + 1], &Y, &X);
      else orient(b, o, t[2 * j], t[2 * j + 1], &X, &Y);
      lx = fmin(lx, X), hx = fmax(hx, X), ly = fmin(ly, Y), hy = fmax(hy, Y);
    }
    const int32_t c0 = texel(fmax(lx, 0), scale, -1e-6), c1 = texel(fmin(hx, w), scale, 1e-6);
    const int32_t r0 = texel(fmax(ly, 0), scale, -1e-6), r1 = texel(fmin(hy, h), scale, 1e-6);
    for (int32_t c = c0 < 0 ? 0 : c0; c <= c1 && c < nc; c++) {
      if (r0 < p->lo[c]) p->lo[c] = r0 < 0 ? 0 : r0;
      if (r1 > p->hi[c]) p->hi[c] = r1;
    }
  }
  for (int32_t i = 0; i < nc; i++)
    if (p->hi[i] < 0) p->lo[i] = 0, p->hi[i] = 0; /* no triangle reached it (rounding): reserve a texel */
  return nc;
}

/* Drops a chart of nc columns (its profile in p) at every x and keeps the
 * lowest top: *x, *y of its first column's row 0; returns the top row, or
 * INT64_MAX when it fits nowhere. */
static int64_t drop(packer *p, int32_t nc, int32_t *bx, int32_t *by, int64_t *wasted) {
  const int32_t pad = p->pad, W = p->width;
  int32_t top = 0;
  for (int32_t i = 0; i < nc; i++) top = p->hi[i] > top ? p->hi[i] : top;
  for (int32_t k = -pad; k < nc + pad; k++) { /* lo's minimum within pad columns */
    int32_t m = INT32_MAX;
    for (int32_t i = k - pad; i <= k + pad; i++)
      if (i >= 0 && i < nc && p->lo[i] < m) m = p->lo[i];
    p->blo[k + pad] = m;
  }
  int64_t best = INT64_MAX, best_waste = INT64_MAX;
  for (int32_t x = 0; x + nc <= W; x++) {
    int64_t y = 0;
    const int32_t k0 = x - pad < 0 ? -x : -pad, k1 = x + nc + pad > W ? W - x : nc + pad;
    for (int32_t k = k0; k < k1; k++) {
      const int64_t need = (int64_t)p->sky[x + k] + pad + 1 - p->blo[k + pad];
      if (need > y) y = need;
    }
    if (y + top >= W) continue;
    int64_t waste = 0; /* texels left empty under the chart */
    for (int32_t i = 0; i < nc && waste <= best_waste; i++) {
      const int64_t floor_ = p->sky[x + i] < 0 ? 0 : (int64_t)p->sky[x + i] + 1;
      waste += y + p->lo[i] - floor_;
    }
    if (waste < best_waste || (waste == best_waste && y + top < best))
      best_waste = waste, best = y + top, *bx = x, *by = (int32_t)y;
  }
  *wasted = best_waste;
  return best < W ? best : INT64_MAX;
}

static void packer_free(const tk_ctx *ctx, packer *p) {
  tk_free(ctx, p->sky), tk_free(ctx, p->lo), tk_free(ctx, p->hi), tk_free(ctx, p->blo);
  p->sky = p->lo = p->hi = p->blo = NULL;
}

static tk_status packer_alloc(const tk_ctx *ctx, packer *p, int32_t width) {
  packer_free(ctx, p);
  p->width = width;
  p->sky = tk_alloc(ctx, (size_t)width * sizeof *p->sky);
  p->lo = tk_alloc(ctx, ((size_t)width + 1) * sizeof *p->lo);
  p->hi = tk_alloc(ctx, ((size_t)width + 1) * sizeof *p->hi);
  p->blo = tk_alloc(ctx, ((size_t)width + 2 * (size_t)p->pad + 1) * sizeof *p->blo);
  return p->sky && p->lo && p->hi && p->blo ? TK_OK : TK_ERR_NO_MEMORY;
}

/* Drops box b at `scale` onto the skyline in the orientation that leaves
 * the fewest texels empty under it (then whose top comes lowest) and raises
 * the skyline; returns its top row, or INT64_MAX (nothing changed) when it
 * fits in no orientation. */
static int64_t place_one(packer *p, box *b, double scale) {
  int64_t best = INT64_MAX, best_waste = INT64_MAX;
  int bo = 0;
  int32_t bx = 0, by = 0;
  for (int o = 0; o < 4; o++) {
    const int32_t nc = profile(p, b, o, scale, 0);
    int32_t x, y;
    int64_t waste = INT64_MAX;
    const int64_t t = nc < 0 ? INT64_MAX : drop(p, nc, &x, &y, &waste);
    if (t < INT64_MAX && (waste < best_waste || (waste == best_waste && t < best)))
      best = t, best_waste = waste, bo = o, bx = x, by = y;
  }
  if (best == INT64_MAX) return INT64_MAX;
  const int32_t nc = profile(p, b, bo, scale, 0);
  for (int32_t c = 0; c < nc; c++)
    if (by + p->hi[c] > p->sky[bx + c]) p->sky[bx + c] = by + p->hi[c];
  b->px = bx, b->py = by, b->turned = bo;
  return best;
}

static void sky_clear(packer *p) {
  for (int32_t x = 0; x < p->width; x++) p->sky[x] = INT32_MIN / 2;
}

/* Places every box at `scale` (place_one, in order); returns the highest
 * row used + 1, or INT64_MAX when one does not fit. */
static int64_t place(packer *p, box *b, int32_t n, double scale) {
  sky_clear(p);
  int64_t top = 0;
  for (int32_t i = 0; i < n; i++) {
    const int64_t t = place_one(p, &b[i], scale);
    if (t == INT64_MAX) return INT64_MAX;
    top = t + 1 > top ? t + 1 : top;
  }
  return top;
}

/* Several atlases of the packer's width: atlas 0 takes every box (in order)
 * that still fits it, atlas 1 every one left that fits it, and so on.
 * Returns the atlases used, or -1 when a box fits no empty atlas, or
 * max + 1 when max are not enough. */
static int32_t place_atlases(packer *p, box *b, int32_t n, double scale, int32_t max) {
  for (int32_t i = 0; i < n; i++) b[i].atlas = -1;
  int32_t left = n, used = 0;
  while (left > 0) {
    if (used == max) return max + 1;
    sky_clear(p);
    int32_t here = 0;
    for (int32_t i = 0; i < n; i++)
      if (b[i].atlas < 0 && place_one(p, &b[i], scale) != INT64_MAX) b[i].atlas = used, here++;
    if (!here) return -1;
    left -= here, used++;
  }
  return used;
}

/* ---- the raster packer: charts by their rows' spans into the free texels
 * of the atlas, holes included, the lowest row first ---- */

/* The runs of row y: free texels from x rightwards, or taken ones (negative) */
static int32_t row_runs(const uint8_t *occ, int32_t *run, int32_t W) {
  int32_t n = 0, t = 0, most = 0; /* run[x]: the free texels from x on, or minus the taken ones */
  for (int32_t x = W - 1; x >= 0; x--) {
    if (occ[x]) n = 0, t++, run[x] = -t;
    else t = 0, n++, run[x] = n, most = n > most ? n : most;
  }
  return most;
}

/* A chart's texels in one orientation as spans of rows: span k is row
 * row[k], columns a[k]..b[k]; the chart's own (not widened) in the first
 * `own` spans, those widened by the padding after them. */
typedef struct spans {
  int32_t n, own, ncol, nrow;
  int32_t *row, *a, *b;
  uint8_t *bits, *wide; /* scratch bitmaps */
} spans;

/* Fills s with chart b in orientation o at `scale`; -1 when it does not fit
 * the atlas at all. */
static int chart_spans(packer *p, const box *b, int o, double scale, spans *s) {
  const int32_t W = p->width, pad = p->pad;
  const double w = (o & 1) ? b->h : b->w, h = (o & 1) ? b->w : b->h;
  const int32_t nc = texel(w, scale, 1e-6) + 1, nr = texel(h, scale, 1e-6) + 1;
  if (nc > W || nr > W) return -1;
  const int32_t wc = nc + 2 * pad, wr = nr + 2 * pad; /* the widened bitmap, pad all round */
  memset(s->bits, 0, (size_t)wc * wr);
  for (int32_t k = p->ch->start[b->chart]; k < p->ch->start[b->chart + 1]; k++) {
    const double *t = p->uv + 6 * (size_t)p->ch->faces[k];
    double lx = INFINITY, ly = INFINITY, hx = -INFINITY, hy = -INFINITY;
    for (int j = 0; j < 3; j++) {
      double X, Y;
      orient(b, o, t[2 * j], t[2 * j + 1], &X, &Y);
      lx = fmin(lx, X), hx = fmax(hx, X), ly = fmin(ly, Y), hy = fmax(hy, Y);
    }
    int32_t c0 = texel(fmax(lx, 0), scale, -1e-6), c1 = texel(fmin(hx, w), scale, 1e-6);
    int32_t r0 = texel(fmax(ly, 0), scale, -1e-6), r1 = texel(fmin(hy, h), scale, 1e-6);
    c0 = c0 < 0 ? 0 : c0, r0 = r0 < 0 ? 0 : r0, c1 = c1 >= nc ? nc - 1 : c1, r1 = r1 >= nr ? nr - 1 : r1;
    for (int32_t r = r0; r <= r1; r++) memset(s->bits + (size_t)(r + pad) * wc + pad + c0, 1, (size_t)(c1 - c0 + 1));
  }
  /* widen: pad columns each way, then pad rows */
  for (int32_t r = 0; r < wr; r++)
    for (int32_t c = 0; c < wc; c++) {
      uint8_t v = 0;
      for (int32_t d = -pad; d <= pad && !v; d++) v = c + d >= 0 && c + d < wc && s->bits[(size_t)r * wc + c + d];
      s->wide[(size_t)r * wc + c] = v;
    }
  s->n = 0;
  for (int pass = 0; pass < 2; pass++) {
    if (pass == 1) s->own = s->n;
    for (int32_t r = 0; r < wr; r++) {
      for (int32_t c = 0; c < wc;) {
        int on;
        if (pass == 0) on = s->bits[(size_t)r * wc + c];
        else {
          on = 0;
          for (int32_t d = -pad; d <= pad && !on; d++) on = r + d >= 0 && r + d < wr && s->wide[(size_t)(r + d) * wc + c];
        }
        if (!on) {
          c++;
          continue;
        }
        const int32_t c0 = c;
        for (;;) {
          c++;
          if (c >= wc) break;
          int more;
          if (pass == 0) more = s->bits[(size_t)r * wc + c];
          else {
            more = 0;
            for (int32_t d = -pad; d <= pad && !more; d++) more = r + d >= 0 && r + d < wr && s->wide[(size_t)(r + d) * wc + c];
          }
          if (!more) break;
        }
        s->row[s->n] = r - pad, s->a[s->n] = c0 - pad, s->b[s->n] = c - 1 - pad, s->n++;
      }
    }
  }
  s->ncol = nc, s->nrow = nr;
  return 0;
}

/* The first place (lowest row, then column) where the chart's own spans
 * meet only free texels (the others' texels are marked widened by the
 * padding, which keeps them padding apart); returns 0 and *bx, *by, or -1. */
static int first_fit(const packer *p, const int32_t *run, const int32_t *maxrun, const spans *s, int32_t *bx,
                     int32_t *by) {
  const int32_t W = p->width;
  int32_t widest = 0; /* the chart's widest span: a row without that much room is skipped at once */
  for (int32_t k = 1; k < s->own; k++)
    if (s->b[k] - s->a[k] > s->b[widest] - s->a[widest]) widest = k;
  int32_t first = 0; /* the span that blocked last is tried first */
  for (int32_t y = 0; y + s->nrow <= W; y++) {
    if (maxrun[y + s->row[widest]] < s->b[widest] - s->a[widest] + 1) continue;
    for (int32_t x = 0; x + s->ncol <= W;) {
      int32_t next = -1;
      for (int32_t i = -1; i < s->own; i++) {
        const int32_t k = i < 0 ? first : i; /* first, then the others in order */
        if (i == first) continue;
        const int32_t *row = run + (size_t)(y + s->row[k]) * W, lo = x + s->a[k];
        const int32_t free_ = row[lo] > 0 ? row[lo] : 0;
        if (free_ < s->b[k] - s->a[k] + 1) { /* blocked at lo + free_: move past what is taken there */
          const int32_t past = lo + free_ - row[lo + free_] - s->a[k];
          next = past > x + 1 ? past : x + 1;
          first = k;
          break;
        }
      }
      if (next < 0) return *bx = x, *by = y, 0;
      x = next;
    }
  }
  return -1;
}

/* Places every box at `scale` by first_fit, each in the quarter turn that
 * fits lowest; 0 when all fit, -1 otherwise. */
static int place_raster(packer *p, box *b, int32_t n, double scale, uint8_t *occ, int32_t *run, int32_t *maxrun,
                        spans *s, spans *kept) {
  const int32_t W = p->width;
  memset(occ, 0, (size_t)W * W);
  for (int32_t y = 0; y < W; y++) maxrun[y] = row_runs(occ + (size_t)y * W, run + (size_t)y * W, W);
  for (int32_t i = 0; i < n; i++) {
    int32_t best_y = INT32_MAX, best_x = 0, bo = -1;
    for (int o = 0; o < 4; o++) {
      int32_t x, y;
      if (chart_spans(p, &b[i], o, scale, s) || first_fit(p, run, maxrun, s, &x, &y)) continue;
      if (y < best_y || (y == best_y && x < best_x)) {
        best_y = y, best_x = x, bo = o;
        const spans t = *kept; /* keep this orientation's spans */
        *kept = *s, *s = t;
      }
    }
    if (bo < 0) return -1;
    const spans *c = kept;
    for (int32_t k = c->own; k < c->n; k++) { /* the widened spans, clipped to the atlas */
      const int32_t yy = best_y + c->row[k];
      if (yy < 0 || yy >= W) continue;
      const int32_t lo = best_x + c->a[k] < 0 ? 0 : best_x + c->a[k], hi = best_x + c->b[k] >= W ? W - 1 : best_x + c->b[k];
      memset(occ + (size_t)yy * W + lo, 1, (size_t)(hi - lo + 1));
      if (k + 1 == c->n || c->row[k + 1] != c->row[k]) maxrun[yy] = row_runs(occ + (size_t)yy * W, run + (size_t)yy * W, W);
    }
    b[i].px = best_x, b[i].py = best_y, b[i].turned = bo;
  }
  return 0;
}

/* Tries the raster packer at the skyline's scale and a little above, keeping
 * the largest scale it fits (the boxes' places with it); leaves the boxes
 * as they were when it fits none. */
static tk_status raster_improve(const tk_ctx *ctx, packer *p, box *b, int32_t n, double *scale) {
  const int32_t W = p->width;
  tk_status st = tk__image_check_size_of(ctx, "uv: the atlas", W, W, 2, TK_FORMAT_F32, NULL); /* occ + run */
  if (st) return st;
  const size_t wide = ((size_t)W + 2 * (size_t)p->pad) * ((size_t)W + 2 * (size_t)p->pad);
  uint8_t *occ = tk_alloc(ctx, (size_t)W * W);
  int32_t *run = tk_alloc(ctx, (size_t)W * W * sizeof *run), *maxrun = tk_alloc(ctx, (size_t)W * sizeof *maxrun);
  spans sp[2];
  for (int i = 0; i < 2; i++)
    sp[i] = (spans){0, 0, 0, 0, tk_alloc(ctx, 2 * wide * sizeof(int32_t)), tk_alloc(ctx, 2 * wide * sizeof(int32_t)),
                    tk_alloc(ctx, 2 * wide * sizeof(int32_t)), tk_alloc(ctx, wide), tk_alloc(ctx, wide)};
  box *keep = tk_alloc(ctx, ((size_t)n + 1) * sizeof *keep);
  st = occ && run && maxrun && keep ? TK_OK : TK_ERR_NO_MEMORY;
  for (int i = 0; i < 2; i++)
    if (!sp[i].row || !sp[i].a || !sp[i].b || !sp[i].bits || !sp[i].wide) st = TK_ERR_NO_MEMORY;
  if (!st) {
    double best = -1, step = 0.04;
    for (double f = 1; f < 2 && step > 0.002;) { /* up by 4% while it fits, then by 2%, 1%, 0.5%, 0.25% */
      const double sc = *scale * f;
      if (place_raster(p, b, n, sc, occ, run, maxrun, &sp[0], &sp[1])) {
        if (best < 0) break;
        f -= step, step /= 2, f += step;
        continue;
      }
      best = sc, f += step;
      memcpy(keep, b, (size_t)n * sizeof *b);
    }
    if (best > 0) memcpy(b, keep, (size_t)n * sizeof *b), *scale = best;
    else place(p, b, n, *scale); /* the skyline's places back */
  }
  tk_free(ctx, occ), tk_free(ctx, run), tk_free(ctx, maxrun), tk_free(ctx, keep);
  for (int i = 0; i < 2; i++)
    tk_free(ctx, sp[i].row), tk_free(ctx, sp[i].a), tk_free(ctx, sp[i].b), tk_free(ctx, sp[i].bits), tk_free(ctx, sp[i].wide);
  return st;
}

tk_status tk__uv_pack(const tk_ctx *ctx, tk_mesh *m, const tk__uv_charts *ch, const double *uv,
                      const tk_uv_atlas_opts *o, tk_uv_atlas_info *info) {
  const int32_t n = ch->count;
  int32_t most = 1;
  for (int32_t k = 0; k < n; k++)
    if (ch->start[k + 1] - ch->start[k] > most) most = ch->start[k + 1] - ch->start[k];
  box *b = tk_calloc(ctx, (size_t)n + 1, sizeof *b);
  pt *p = tk_alloc(ctx, 3 * (size_t)most * sizeof *p), *h = tk_alloc(ctx, (6 * (size_t)most + 1) * sizeof *h);
  int32_t width = o->resolution;
  packer pk = {ch, uv, 0, o->padding, NULL, NULL, NULL, NULL};
  tk_status st = b && p && h ? TK_OK : TK_ERR_NO_MEMORY;
  double area = 0;
  for (int32_t k = 0; !st && k < n; k++) {
    int32_t np = 0;
    for (int32_t i = ch->start[k]; i < ch->start[k + 1]; i++)
      for (int j = 0; j < 3; j++) p[np].x = uv[6 * (size_t)ch->faces[i] + 2 * j], p[np++].y = uv[6 * (size_t)ch->faces[i] + 2 * j + 1];
    fit_box(h, hull(p, np, h), &b[k]);
    b[k].chart = k;
    area += b[k].w * b[k].h;
  }
  if (!st) qsort(b, (size_t)n, sizeof *b, cmp_box);
  double scale = o->texel_density;
  int32_t atlases = 1;
  if (!st && scale > 0 && o->max_atlases > 0) { /* fixed atlases, as many as it needs */
    if (!(st = packer_alloc(ctx, &pk, width))) {
      atlases = place_atlases(&pk, b, n, scale, o->max_atlases);
      if (atlases < 0)
        st = tk__fail(ctx, TK_ERR_TOO_LARGE, "uv: at opts.texel_density %g a chart is larger than a %dx%d atlas "
                      "(opts.resolution)", scale, (int)width, (int)width);
      else if (atlases > o->max_atlases)
        st = tk__fail(ctx, TK_ERR_TOO_LARGE, "uv: at opts.texel_density %g the charts need more than "
                      "opts.max_atlases %d atlases of %dx%d", scale, (int)o->max_atlases, (int)width, (int)width);
    }
  } else if (!st && scale > 0) { /* the atlas as large as it needs: grow a square until it fits */
    double need = 0;
    for (int32_t i = 0; i < n; i++)
      need += (double)(texel(b[i].w, scale, 0) + 1 + o->padding) * (texel(b[i].h, scale, 0) + 1 + o->padding);
    width = (int32_t)fmin(ceil(sqrt(need)), (double)tk__max_dimension(ctx));
    for (;;) {
      if ((st = packer_alloc(ctx, &pk, width))) break;
      if (place(&pk, b, n, scale) <= width) break;
      if (width >= tk__max_dimension(ctx)) {
        st = tk__fail(ctx, TK_ERR_TOO_LARGE, "uv: at opts.texel_density %g the atlas is over %d texels a side", scale,
                      (int)tk__max_dimension(ctx));
        break;
      }
      width = (int32_t)fmin(fmax(width + 1.0, ceil(width * 1.02)), (double)tk__max_dimension(ctx));
    }
  } else if (!st) { /* the largest scale that fits: bisection */
    if ((st = packer_alloc(ctx, &pk, width))) {
    } else if (place(&pk, b, n, 0) > width) {
      st = tk__fail(ctx, TK_ERR_TOO_LARGE, "uv: %d charts do not fit in %dx%d texels with padding %d; raise opts.resolution",
                    (int)n, (int)width, (int)width, (int)o->padding);
    } else {
      double lo = 0, hi = area > 0 ? sqrt((double)width * width / area) : 1;
      for (int it = 0; it < 60 && place(&pk, b, n, hi) <= width; it++) lo = hi, hi *= 2;
      for (int it = 0; it < 8; it++) { /* to 0.4%: the raster packer refines it */
        const double mid = 0.5 * (lo + hi);
        if (place(&pk, b, n, mid) <= width) lo = mid;
        else hi = mid;
      }
      scale = lo;
      place(&pk, b, n, scale);
      st = raster_improve(ctx, &pk, b, n, &scale);
    }
  }
  if (!st && !m->corner_uv) {
    m->corner_uv = tk_calloc(ctx, 2 * (size_t)m->num_corners + 1, sizeof(float));
    if (!m->corner_uv) st = TK_ERR_NO_MEMORY;
  }
  for (int32_t i = 0; !st && i < n; i++) {
    const box *x = &b[i];
    for (int32_t f = ch->start[x->chart]; f < ch->start[x->chart + 1]; f++) {
      const int32_t face = ch->faces[f];
      for (int j = 0; j < 3; j++) {
        const double u0 = uv[6 * (size_t)face + 2 * j], v0 = uv[6 * (size_t)face + 2 * j + 1];
        double X, Y;
        orient(x, x->turned, u0, v0, &X, &Y);
        float *out = m->corner_uv + 2 * (size_t)(m->face_start[face] + j);
        /* atlas k is UDIM tile 1001 + k: u + k % 10, v + k / 10 (0 with one atlas) */
        const int32_t tu = atlases > 1 ? x->atlas % 10 : 0, tv = atlases > 1 ? x->atlas / 10 : 0;
        out[0] = (float)(tu + (x->px + 0.5 + X * scale) / width);
        out[1] = (float)(tv + (x->py + 0.5 + Y * scale) / width);
      }
    }
  }
  info->width = info->height = width;
  info->texel_density = scale;
  info->atlases = atlases;
  tk_free(ctx, b), tk_free(ctx, p), tk_free(ctx, h), packer_free(ctx, &pk);
  return st;
}
