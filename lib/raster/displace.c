/* Displacement mapping (raster.h: OTHER MAPS, displacement): a face's grid
 * of points, each moved along its normal by the height map, with the moved
 * surface's normal. raster.c cuts and draws; this makes the points. */
#include "raster_internal.h"

#include <math.h>

static double dot3(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

static void unit3(double v[3]) {
  const double l = sqrt(dot3(v, v));
  if (l > 0)
    for (int k = 0; k < 3; k++) v[k] /= l;
}

static double height(const tk_texture *t, const tk_sampler *s, double u, double v) {
  float h[4];
  tk_texture_sample(t, s, (float)u, (float)v, -INFINITY, h);
  return h[0];
}

void tk__raster_displace(const tk_raster_maps *maps, const tk__dvert c[3], int level, tk__dvert *grid) {
  const tk_texture *tex = maps->displacement;
  const double scale = maps->displacement_scale != 0 ? maps->displacement_scale : 1;
  tk_sampler s = tk_sampler_gl();
  s.min_filter = s.mag_filter = TK_SAMPLE_LINEAR;
  s.wrap_s = s.wrap_t = TK_WRAP_REPEAT;
  const double du = 1.0 / tex->levels[0].width, dv = 1.0 / tex->levels[0].height;
  /* the face's lengths per unit of u and of v (dp/du, dp/dv from its corners) */
  const double a1 = (double)c[1].uv[0] - c[0].uv[0], b1 = (double)c[1].uv[1] - c[0].uv[1];
  const double a2 = (double)c[2].uv[0] - c[0].uv[0], b2 = (double)c[2].uv[1] - c[0].uv[1];
  const double det = a1 * b2 - a2 * b1;
  double pu[3], pv[3];
  for (int k = 0; k < 3; k++) {
    const double e1 = c[1].p[k] - c[0].p[k], e2 = c[2].p[k] - c[0].p[k];
    pu[k] = det != 0 ? (e1 * b2 - e2 * b1) / det : 0, pv[k] = det != 0 ? (e2 * a1 - e1 * a2) / det : 0;
  }
  const double lu = sqrt(dot3(pu, pu)), lv = sqrt(dot3(pv, pv));
  for (int j = 0; j <= level; j++)
    for (int i = 0; i + j <= level; i++) {
      /* exact weights, summed corner by corner: an edge's points are the
       * same bits from both of its faces (the third weight is 0) */
      const double w[3] = {(double)(level - i - j) / level, (double)i / level, (double)j / level};
      tk__dvert *g = &grid[tk__displace_index(level, i, j)];
      double p[3], n[3], t[3], uv[2];
      for (int k = 0; k < 3; k++) {
        p[k] = c[0].p[k] * w[0] + c[1].p[k] * w[1] + c[2].p[k] * w[2];
        n[k] = c[0].n[k] * w[0] + c[1].n[k] * w[1] + c[2].n[k] * w[2];
        t[k] = c[0].t[k] * w[0] + c[1].t[k] * w[1] + c[2].t[k] * w[2];
      }
      for (int k = 0; k < 2; k++) uv[k] = c[0].uv[k] * w[0] + c[1].uv[k] * w[1] + c[2].uv[k] * w[2];
      unit3(n);
      const double h = scale * height(tex, &s, uv[0], uv[1]);
      /* texbump's derivative: (h[-2] - 8 h[-1] + 8 h[1] - h[2]) / 12 a texel apart */
      const double hu = scale *
                        (height(tex, &s, uv[0] - 2 * du, uv[1]) - 8 * height(tex, &s, uv[0] - du, uv[1]) +
                         8 * height(tex, &s, uv[0] + du, uv[1]) - height(tex, &s, uv[0] + 2 * du, uv[1])) / (12 * du);
      const double hv = scale *
                        (height(tex, &s, uv[0], uv[1] - 2 * dv) - 8 * height(tex, &s, uv[0], uv[1] - dv) +
                         8 * height(tex, &s, uv[0], uv[1] + dv) - height(tex, &s, uv[0], uv[1] + 2 * dv)) / (12 * dv);
      /* the tangent frame at the point: T perpendicular to n, B = w (n x T) */
      const double tn = dot3(t, n);
      for (int k = 0; k < 3; k++) t[k] -= tn * n[k];
      unit3(t);
      const double sg = c[0].t[3] < 0 ? -1 : 1;
      const double b[3] = {sg * (n[1] * t[2] - n[2] * t[1]), sg * (n[2] * t[0] - n[0] * t[2]),
                           sg * (n[0] * t[1] - n[1] * t[0])};
      double nn[3];
      for (int k = 0; k < 3; k++) {
        nn[k] = n[k] - (lu > 0 ? hu / lu : 0) * t[k] - (lv > 0 ? hv / lv : 0) * b[k];
        g->p[k] = p[k] + h * n[k];
      }
      unit3(nn);
      for (int k = 0; k < 3; k++) g->n[k] = (float)nn[k], g->t[k] = (float)t[k];
      g->t[3] = (float)sg;
      g->uv[0] = (float)uv[0], g->uv[1] = (float)uv[1];
    }
}
