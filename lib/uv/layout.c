/* A picture of the u-v layout (uv.h): triangles filled (grey, or by
 * stretch), chart outlines drawn over them, overlaps marked. */
#include "uv_internal.h"

#include <string.h>

static void put(uint8_t *px, int32_t size, int32_t i, int32_t j, const uint8_t rgb[3]) {
  if (i < 0 || j < 0 || i >= size || j >= size) return;
  memcpy(px + 3 * ((size_t)(size - 1 - j) * size + i), rgb, 3); /* v up: row 0 of the image is v = 1 */
}

/* A line from a to b (u-v) through the texels it crosses (a simple DDA). */
static void line(uint8_t *px, int32_t size, const float *a, const float *b, const uint8_t rgb[3]) {
  const double x0 = a[0] * size - 0.5, y0 = a[1] * size - 0.5, x1 = b[0] * size - 0.5, y1 = b[1] * size - 0.5;
  const double n = fmin(4.0 * size, ceil(fmax(fabs(x1 - x0), fabs(y1 - y0))) + 1);
  if (!isfinite(n)) return;
  for (int k = 0; k <= (int)n; k++) {
    const double t = k / n;
    put(px, size, (int32_t)floor(x0 + t * (x1 - x0) + 0.5), (int32_t)floor(y0 + t * (y1 - y0) + 0.5), rgb);
  }
}

/* Green at 1, yellow at 1.5, red at 2 and over. */
static void stretch_colour(double s, uint8_t rgb[3]) {
  const double t = fmin(fmax((s - 1) / 1.0, 0), 1);
  rgb[0] = (uint8_t)(t < 0.5 ? 60 + 390 * t : 255);
  rgb[1] = (uint8_t)(t < 0.5 ? 200 : 200 - 340 * (t - 0.5));
  rgb[2] = 60;
}

tk_status tk_uv_layout(const tk_ctx *ctx, const tk_mesh *m, int32_t size, int fill_stretch, tk_image *out) {
  if (!out) return tk__fail(ctx, TK_ERR_INVALID_ARG, "uv: no image to fill");
  memset(out, 0, sizeof *out);
  tk_status st = tk__uv_check_measurable(ctx, m, size);
  if (st) return st;
  tk_adjacency adj;
  memset(&adj, 0, sizeof adj);
  if ((st = tk_mesh_adjacency(ctx, m, 180, &adj))) return st;
  const int32_t nf = m->num_faces;
  int32_t *chart = tk_alloc(ctx, ((size_t)nf + 1) * sizeof *chart), charts;
  int32_t *face_at = tk_alloc(ctx, (size_t)size * size * sizeof *face_at);
  uint8_t *clash = tk_alloc(ctx, (size_t)size * size), *colour = tk_alloc(ctx, 3 * (size_t)nf + 1);
  if (!chart || !face_at || !clash || !colour) st = TK_ERR_NO_MEMORY;
  if (!st) st = tk_image_alloc(ctx, size, size, 3, TK_FORMAT_U8, out);
  if (!st) st = tk__uv_chart_labels(ctx, m, &adj, chart, &charts);
  int64_t overlaps = 0;
  if (!st) st = tk__uv_cover(m, size, chart, face_at, clash, &overlaps);
  if (!st) {
    out->colorspace = TK_COLOR_SRGB;
    double A3 = 0, A2 = 0;
    int32_t flips = 0;
    for (int32_t f = 0; f < nf; f++) { /* the scale between u-v and surface areas */
      double a3, a2, l2, mx;
      tk__uv_face_stretch(m, f, &a3, &a2, &l2, &mx, &flips);
      A3 += a3, A2 += a2;
    }
    const double norm = A3 > 0 && A2 > 0 ? sqrt(A2 / A3) : 1;
    for (int32_t f = 0; f < nf; f++) {
      uint8_t *c = colour + 3 * (size_t)f;
      c[0] = c[1] = c[2] = 150;
      if (!fill_stretch) continue;
      double a3, a2, l2, mx;
      int32_t fl = 0;
      tk__uv_face_stretch(m, f, &a3, &a2, &l2, &mx, &fl);
      if (fl || !(a2 > 0)) c[0] = 40, c[1] = 80, c[2] = 255; /* flipped or flat: blue */
      else stretch_colour(sqrt(l2 / a3) * norm, c);
    }
    uint8_t *px = out->data;
    for (int32_t j = 0; j < size; j++)
      for (int32_t i = 0; i < size; i++) {
        const size_t k = (size_t)j * size + i;
        static const uint8_t bg[3] = {32, 32, 36}, both[3] = {255, 0, 255};
        put(px, size, i, j, clash[k] ? both : face_at[k] >= 0 ? colour + 3 * (size_t)face_at[k] : bg);
      }
    static const uint8_t white[3] = {255, 255, 255};
    for (int32_t c = 0; c < m->num_corners; c++)
      if (tk__uv_seam(m, &adj, c))
        line(px, size, m->corner_uv + 2 * (size_t)c, m->corner_uv + 2 * (size_t)tk_corner_next(m, &adj, c), white);
  }
  if (st) tk_image_free(ctx, out);
  tk_adjacency_free(ctx, &adj), tk_free(ctx, chart), tk_free(ctx, face_at), tk_free(ctx, clash), tk_free(ctx, colour);
  return st;
}
