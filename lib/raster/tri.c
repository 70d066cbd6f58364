/* The pixels of one set-up triangle inside one tile: integer edge
 * functions at the pixel centres decide coverage (exact: the vertices are
 * on the 1/256 grid, the products fit in 64 bits for windows of up to 2^20
 * pixels a side), the top-left rule through each edge's bias; then the
 * depth test and perspective-correct attributes with their screen
 * derivatives, from the weights' planes. */
#include "raster_internal.h"

void tk__raster_tri(const tk__frame *f, const tk__rtri *t, int32_t tx0, int32_t ty0, int32_t tx1, int32_t ty1) {
  const int32_t x0 = t->x0 > tx0 ? t->x0 : tx0, x1 = t->x1 < tx1 - 1 ? t->x1 : tx1 - 1;
  const int32_t y0 = t->y0 > ty0 ? t->y0 : ty0, y1 = t->y1 < ty1 - 1 ? t->y1 : ty1 - 1;
  if (x0 > x1 || y0 > y1) return;
  const tk__draw *d = &f->draws[t->draw];
  const int textured = d->tex != NULL || d->maps != NULL;
  /* the attributes the fragment needs: position, normal and u-v to light
   * it (Phong), or u-v and the colours lit at the vertices */
  const int geometry = f->o.pass != TK_RASTER_PASS_COLOR; /* a depth or normals pass */
  const int lo = f->phong_pixels || geometry ? A_EYE : A_UV;
  const int hi = (f->phong_pixels || geometry) && !d->tangents ? A_UV + 2 : A_COUNT;
  /* the planes of 1/w and of u/w, v/w over the window, per pixel: the
   * barycentric weight of vertex i is E_i / area, E_i the edge opposite it */
  float qx = 0, qy = 0, ux = 0, uy = 0, vx = 0, vy = 0;
  for (int i = 0; i < 3; i++) {
    const float wx = (float)t->wx[i], wy = (float)t->wy[i];
    qx += wx * t->q[i], qy += wy * t->q[i];
    ux += wx * t->aq[i][A_UV], uy += wy * t->aq[i][A_UV];
    vx += wx * t->aq[i][A_UV + 1], vy += wy * t->aq[i][A_UV + 1];
  }
  int64_t row[3];
  for (int i = 0; i < 3; i++) row[i] = t->e0[i] + (x0 - t->x0) * t->ex[i] + (y0 - t->y0) * t->ey[i];
  for (int32_t y = y0; y <= y1; y++) {
    int64_t e[3] = {row[0], row[1], row[2]};
    float *depth = f->depth + (size_t)y * f->width;
    uint8_t *rgba = f->rgba + (size_t)y * f->width * 4;
    for (int32_t x = x0; x <= x1; x++) {
      if ((e[0] + t->bias[0]) >= 0 && (e[1] + t->bias[1]) >= 0 && (e[2] + t->bias[2]) >= 0) {
        const double ox = x - t->x0, oy = y - t->y0;
        const float b[3] = {(float)(t->w0[0] + t->wx[0] * ox + t->wy[0] * oy),
                            (float)(t->w0[1] + t->wx[1] * ox + t->wy[1] * oy),
                            (float)(t->w0[2] + t->wx[2] * ox + t->wy[2] * oy)};
        const float z = b[0] * t->z[0] + b[1] * t->z[1] + b[2] * t->z[2];
        if (z < depth[x]) {
          const float q = b[0] * t->q[0] + b[1] * t->q[1] + b[2] * t->q[2];
          float a[A_COUNT];
          const float iq = 1.0f / q;
          for (int k = lo; k < hi; k++) a[k] = (b[0] * t->aq[0][k] + b[1] * t->aq[1][k] + b[2] * t->aq[2][k]) * iq;
          if (geometry) { /* (maps' alpha test aside: every fragment counts) */
            depth[x] = z;
            tk__raster_geometry(f, a, (size_t)y * f->width + x);
            goto next;
          }
          float grad[4] = {0, 0, 0, 0};
          if (textured) { /* d(u/w / (1/w)) = (d(u/w) - u d(1/w)) / (1/w), at the pixel's centre or
                           * (GL mode) at the centre of its 2x2 quad, as GL implementations take them */
            float iqc = iq, u = a[A_UV], v = a[A_UV + 1];
            if (f->o.gl) {
              const float ox = (x & 1) ? -0.5f : 0.5f, oy = (y & 1) ? -0.5f : 0.5f;
              iqc = 1.0f / (q + qx * ox + qy * oy);
              u = (u * q + ux * ox + uy * oy) * iqc, v = (v * q + vx * ox + vy * oy) * iqc;
            }
            grad[0] = (ux - u * qx) * iqc, grad[1] = (vx - v * qx) * iqc;
            grad[2] = (uy - u * qy) * iqc, grad[3] = (vy - v * qy) * iqc;
          }
          if (tk__raster_shade(f, d, a, grad, rgba + 4 * (size_t)x)) depth[x] = z; /* 0: discarded */
        }
      }
    next:
      for (int i = 0; i < 3; i++) e[i] += t->ex[i];
    }
    for (int i = 0; i < 3; i++) row[i] += t->ey[i];
  }
}
