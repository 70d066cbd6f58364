/* Packing charts (uv_internal.h): each turned to its smallest bounding
 * rectangle (one of its convex hull's edges lies on a side of it), the
 * rectangles placed largest first on a skyline of texel columns, each where
 * its top comes lowest (upright or turned a quarter), padding texels from
 * the others; the scale is found by bisection. */
#include "uv_internal.h"

#include <stdlib.h>
#include <string.h>

typedef struct box {
  double c, s;     /* rotation taking the chart's u-v to the rectangle's frame */
  double x0, y0;   /* the rectangle's low corner in that frame */
  double w, h;     /* its size, in units of length */
  int32_t chart;
  int32_t px, py;  /* placement: texel of the low corner */
  int turned;      /* 1: a quarter turn counter-clockwise */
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
  for (int32_t e = 0; e < (n > 1 ? n : 1); e++) {
    double c = 1, s = 0;
    if (n > 1) {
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

/* Texels a chart of `len` units covers at `scale` texels a unit, placed half
 * a texel in. */
static int64_t texels(double len, double scale) { return (int64_t)floor(0.5 + len * scale) + 1; }

/* Lowest place for a w-wide rectangle on the skyline sky[0..width-1]:
 * returns the x (or -1) and its base in *y. A sliding maximum (a deque of
 * columns with falling heights). */
static int32_t lowest(const int32_t *sky, int32_t width, int64_t w, int32_t *dq, int64_t *y) {
  if (w > width) return -1;
  int32_t head = 0, tail = 0, best = -1;
  int64_t base = INT64_MAX;
  for (int32_t x = 0; x < width; x++) {
    while (tail > head && sky[dq[tail - 1]] <= sky[x]) tail--;
    dq[tail++] = x;
    if (dq[head] <= x - w) head++;
    if (x + 1 >= w && sky[dq[head]] < base) base = sky[dq[head]], best = (int32_t)(x + 1 - w);
  }
  *y = base;
  return best;
}

/* Places every box at `scale` on a width-wide skyline; returns the height
 * used, or INT64_MAX when a box is wider than the atlas. */
static int64_t place(box *b, int32_t n, double scale, int32_t pad, int32_t width, int32_t *sky, int32_t *dq) {
  memset(sky, 0, (size_t)width * sizeof *sky);
  int64_t top = 0;
  for (int32_t i = 0; i < n; i++) {
    const int64_t w = texels(b[i].w, scale) + pad, h = texels(b[i].h, scale) + pad;
    int64_t y0, y1;
    const int32_t x0 = lowest(sky, width, w, dq, &y0), x1 = lowest(sky, width, h, dq, &y1);
    if (x0 < 0 && x1 < 0) return INT64_MAX;
    const int turn = x0 < 0 || (x1 >= 0 && y1 + w < y0 + h);
    const int32_t x = turn ? x1 : x0;
    const int64_t y = turn ? y1 : y0, bw = turn ? h : w, bh = turn ? w : h;
    if (y + bh > INT32_MAX) return INT64_MAX;
    for (int64_t k = x; k < x + bw; k++) sky[k] = (int32_t)(y + bh);
    b[i].px = x, b[i].py = (int32_t)y, b[i].turned = turn;
    top = y + bh - pad > top ? y + bh - pad : top;
  }
  return top;
}

tk_status tk__uv_pack(const tk_ctx *ctx, tk_mesh *m, const tk__uv_charts *ch, const double *uv,
                      const tk_uv_atlas_opts *o, tk_uv_atlas_info *info) {
  const int32_t n = ch->count;
  int32_t most = 1;
  for (int32_t k = 0; k < n; k++)
    if (ch->start[k + 1] - ch->start[k] > most) most = ch->start[k + 1] - ch->start[k];
  box *b = tk_calloc(ctx, (size_t)n + 1, sizeof *b);
  pt *p = tk_alloc(ctx, 3 * (size_t)most * sizeof *p), *h = tk_alloc(ctx, (6 * (size_t)most + 1) * sizeof *h);
  int32_t width = o->resolution, *sky = NULL, *dq = NULL;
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
  if (!st && scale > 0) { /* the atlas as large as it needs: grow a square until it fits */
    double need = 0;
    for (int32_t i = 0; i < n; i++) need += (double)(texels(b[i].w, scale) + o->padding) * (texels(b[i].h, scale) + o->padding);
    width = (int32_t)fmin(ceil(sqrt(need)), (double)tk__max_dimension(ctx));
    for (;;) {
      tk_free(ctx, sky), tk_free(ctx, dq);
      sky = tk_alloc(ctx, (size_t)width * sizeof *sky), dq = tk_alloc(ctx, (size_t)width * sizeof *dq);
      if (!sky || !dq) {
        st = TK_ERR_NO_MEMORY;
        break;
      }
      if (place(b, n, scale, o->padding, width, sky, dq) <= width) break;
      if (width >= tk__max_dimension(ctx)) {
        st = tk__fail(ctx, TK_ERR_TOO_LARGE, "uv: at opts.texel_density %g the atlas is over %d texels a side", scale,
                      (int)tk__max_dimension(ctx));
        break;
      }
      width = (int32_t)fmin(fmax(width + 1.0, ceil(width * 1.02)), (double)tk__max_dimension(ctx));
    }
  } else if (!st) { /* the largest scale that fits: bisection */
    sky = tk_alloc(ctx, (size_t)width * sizeof *sky), dq = tk_alloc(ctx, (size_t)width * sizeof *dq);
    if (!sky || !dq) st = TK_ERR_NO_MEMORY;
    else if (place(b, n, 0, o->padding, width, sky, dq) > width)
      st = tk__fail(ctx, TK_ERR_TOO_LARGE, "uv: %d charts do not fit in %dx%d texels with padding %d; raise opts.resolution",
                    (int)n, (int)width, (int)width, (int)o->padding);
    else {
      double lo = 0, hi = area > 0 ? sqrt((double)width * width / area) : 1;
      for (int it = 0; it < 60 && place(b, n, hi, o->padding, width, sky, dq) <= width; it++) lo = hi, hi *= 2;
      for (int it = 0; it < 20; it++) {
        const double mid = 0.5 * (lo + hi);
        if (place(b, n, mid, o->padding, width, sky, dq) <= width) lo = mid;
        else hi = mid;
      }
      scale = lo;
      place(b, n, scale, o->padding, width, sky, dq);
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
        double X = x->c * u0 + x->s * v0 - x->x0, Y = -x->s * u0 + x->c * v0 - x->y0;
        if (x->turned) {
          const double t = X;
          X = x->h - Y, Y = t;
        }
        float *out = m->corner_uv + 2 * (size_t)(m->face_start[face] + j);
        out[0] = (float)((x->px + 0.5 + X * scale) / width);
        out[1] = (float)((x->py + 0.5 + Y * scale) / width);
      }
    }
  }
  info->width = info->height = width;
  info->texel_density = scale;
  tk_free(ctx, b), tk_free(ctx, p), tk_free(ctx, h), tk_free(ctx, sky), tk_free(ctx, dq);
  return st;
}
