/* The bump stage (lib/bump): normals and slopes of analytic height fields
 * against their exact values and against each filter's own transfer
 * function, the conventions, borders, units, encodings, and integration
 * back to height. */
#include "tk_test.h"

#include "texkit/texkit.h"
#include "internal.h" /* tk__simd_set */

#include <stdint.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

static tk_image make_f32(int w, int h, int ch) {
  tk_image img;
  CHECK_OK(tk_image_alloc(NULL, w, h, ch, TK_FORMAT_F32, &img));
  img.colorspace = TK_COLOR_DATA;
  img.alpha = TK_ALPHA_NONE;
  return img;
}

static float *fpx(const tk_image *img, int x, int y) {
  return (float *)tk_image_row(img, y) + (size_t)x * img->channels;
}

/* h = a sin(w x) sin(w y) over texel centres x, y (rows down), period p. */
static tk_image sinsin(int n, double p, double a) {
  tk_image img = make_f32(n, n, 1);
  const double w = 2 * M_PI / p;
  for (int y = 0; y < n; y++)
    for (int x = 0; x < n; x++) *fpx(&img, x, y) = (float)(a * sin(w * x) * sin(w * y));
  return img;
}

/* The angle in degrees between two vectors (atan2 of the cross and dot
 * products: exact for small angles, where acos of the dot is not). */
static double angle_between(const double a[3], const double b[3]) {
  const double cx = a[1] * b[2] - a[2] * b[1], cy = a[2] * b[0] - a[0] * b[2], cz = a[0] * b[1] - a[1] * b[0];
  return atan2(sqrt(cx * cx + cy * cy + cz * cz), a[0] * b[0] + a[1] * b[1] + a[2] * b[2]) * 180 / M_PI;
}

static double angle_f(const float *p, const float *q) {
  const double a[3] = {p[0], p[1], p[2]}, b[3] = {q[0], q[1], q[2]};
  return angle_between(a, b);
}

/* The angle in degrees between normal q and (-gu, -gv, 1). */
static double angle_to(const float *q, double gu, double gv) {
  const double a[3] = {q[0], q[1], q[2]}, b[3] = {-gu, -gv, 1};
  return angle_between(a, b);
}

/* Mean and max angular error of each filter on sin sin of period 16 and 64
 * (float input, repeat: the field tiles), against the exact normals; and the
 * output against what the filter's transfer function predicts (so every
 * filter is checked exactly, not only to a tolerance). */
TEST(sinsin_angular_error_per_filter) {
  const double periods[2] = {16, 64};
  for (int pi = 0; pi < 2; pi++) {
    const double p = periods[pi], w = 2 * M_PI / p, a = 2.0 / w; /* slopes up to 2 */
    tk_image h = sinsin(128, p, a);
    double mean[TK_BUMP_FILTER_COUNT], worst_pred = 0;
    for (int f = 0; f < TK_BUMP_FILTER_COUNT; f++) {
      tk_bump_opts o;
      tk_bump_opts_init(&o);
      o.filter = (tk_bump_filter)f;
      o.wrap_s = o.wrap_t = TK_WRAP_REPEAT;
      tk_image n;
      CHECK_OK(tk_bump_normals(NULL, &h, &o, &n));
      /* the filter's gain along and across an axis for this frequency */
      const double along = f == TK_BUMP_FOURTH_ORDER ? (8 * sin(w) - sin(2 * w)) / (6 * w) : sin(w) / w;
      const double across = f == TK_BUMP_SOBEL ? (1 + cos(w)) / 2 : f == TK_BUMP_SCHARR ? (10 + 6 * cos(w)) / 16 : 1;
      double sum = 0, mx = 0;
      for (int y = 0; y < 128; y++)
        for (int x = 0; x < 128; x++) {
          /* v is up: dh/dv = -dh/dy */
          const double gu = a * w * cos(w * x) * sin(w * y), gv = -a * w * sin(w * x) * cos(w * y);
          const double e = angle_to(fpx(&n, x, y), gu, gv);
          sum += e, mx = e > mx ? e : mx;
          worst_pred = fmax(worst_pred, angle_to(fpx(&n, x, y), gu * along * across, gv * along * across));
        }
      mean[f] = sum / (128 * 128);
      fprintf(stderr, "  period %g, %s: mean %.4f, max %.4f degrees\n", p, tk_bump_filter_name((tk_bump_filter)f),
              mean[f], mx);
      tk_image_free(NULL, &n);
    }
    CHECK(worst_pred < 2e-3); /* degrees: float rounding only */
    if (p == 16) { /* the figures of issue 14: 0.02, 0.65, 1.60, 1.36 degrees */
      CHECK(mean[TK_BUMP_FOURTH_ORDER] < 0.05);
      CHECK(mean[TK_BUMP_CENTRAL] > 0.5 && mean[TK_BUMP_CENTRAL] < 0.8);
      CHECK(mean[TK_BUMP_SOBEL] > mean[TK_BUMP_SCHARR] && mean[TK_BUMP_SCHARR] > mean[TK_BUMP_CENTRAL]);
      CHECK(mean[TK_BUMP_FOURTH_ORDER] * 10 < mean[TK_BUMP_CENTRAL]);
    }
    tk_image_free(NULL, &h);
  }
}

/* A plane wave at 30 degrees: the gradient's direction (which sin sin's
 * symmetry hides) within 0.05 degrees with the default filter. */
TEST(rotated_plane_wave_direction) {
  const int n = 96;
  const double th = 30 * M_PI / 180, w = 2 * M_PI / 24, a = 1.0 / w;
  tk_image h = make_f32(n, n, 1);
  for (int y = 0; y < n; y++)
    for (int x = 0; x < n; x++) *fpx(&h, x, y) = (float)(a * sin(w * (x * cos(th) + y * sin(th))));
  tk_image nm;
  CHECK_OK(tk_bump_normals(NULL, &h, NULL, &nm));
  double worst = 0;
  for (int y = 4; y < n - 4; y++) /* inside: the wave does not tile */
    for (int x = 4; x < n - 4; x++) {
      const double g = a * w * cos(w * (x * cos(th) + y * sin(th)));
      if (fabs(g) < 0.3) continue;
      const float *q = fpx(&nm, x, y);
      /* the slope points along (cos th, -sin th) in (u, v): v is up */
      double az = atan2(-q[1], -q[0]) * 180 / M_PI, want = atan2(-g * sin(th), g * cos(th)) * 180 / M_PI;
      double d = fabs(az - want);
      worst = fmax(worst, d > 180 ? 360 - d : d);
    }
  CHECK(worst < 0.05);
  tk_image_free(NULL, &h);
  tk_image_free(NULL, &nm);
}

/* A ramp rising toward +x: red < 0.5, green 0.5 (+Y). Rising toward the top
 * of the image: green > 0.5, and < 0.5 with flip_y (DirectX). */
TEST(conventions_plus_y_and_flip) {
  tk_image h = make_f32(16, 16, 1);
  for (int y = 0; y < 16; y++)
    for (int x = 0; x < 16; x++) *fpx(&h, x, y) = (float)x / 16;
  tk_image n, e;
  CHECK_OK(tk_bump_normals(NULL, &h, NULL, &n));
  CHECK_OK(tk_normals_encode(NULL, &n, TK_NORMAL_RGB, TK_FORMAT_U8, &e));
  const uint8_t *p = (const uint8_t *)tk_image_row(&e, 8) + 3 * 8;
  CHECK(p[0] < 128 && p[1] == 128 && p[2] > 128);
  CHECK_NEAR(fpx(&n, 8, 8)[0], -1 / sqrt(1 + 1.0 / 256) / 16, 1e-6); /* slope 1/16 */
  tk_image_free(NULL, &n);
  tk_image_free(NULL, &e);
  for (int y = 0; y < 16; y++) /* rising toward row 0, the top */
    for (int x = 0; x < 16; x++) *fpx(&h, x, y) = (float)(15 - y) / 16;
  tk_bump_opts o;
  tk_bump_opts_init(&o);
  for (int flip = 0; flip < 2; flip++) {
    o.flip_y = flip;
    CHECK_OK(tk_bump_normals(NULL, &h, &o, &n));
    CHECK(flip ? fpx(&n, 8, 8)[1] > 0.05f : fpx(&n, 8, 8)[1] < -0.05f);
    tk_image_free(NULL, &n);
  }
  tk_image_free(NULL, &h);
}

/* Borders: repeat makes a tiling map's seam invisible (the edge texels'
 * normals as exact as the inside's); clamp and mirror read the edge texel
 * again beyond it, which a ramp shows exactly. */
TEST(borders_wrap_clamp_mirror) {
  const double p = 32, w = 2 * M_PI / p, a = 1 / w;
  tk_image h = sinsin(64, p, a); /* tiles: 64 is two periods */
  tk_bump_opts o;
  tk_bump_opts_init(&o);
  o.wrap_s = o.wrap_t = TK_WRAP_REPEAT;
  tk_image n;
  CHECK_OK(tk_bump_normals(NULL, &h, &o, &n));
  double edge = 0, inside = 0;
  for (int y = 0; y < 64; y++)
    for (int x = 0; x < 64; x++) {
      const double gu = a * w * cos(w * x) * sin(w * y), gv = -a * w * sin(w * x) * cos(w * y);
      const double e = angle_to(fpx(&n, x, y), gu, gv);
      if (x < 2 || y < 2 || x > 61 || y > 61) edge = fmax(edge, e);
      else inside = fmax(inside, e);
    }
  CHECK(edge <= inside * 1.01 + 1e-4);
  tk_image_free(NULL, &n);
  o.wrap_s = o.wrap_t = TK_WRAP_CLAMP; /* the same map clamped: the seam shows */
  CHECK_OK(tk_bump_normals(NULL, &h, &o, &n));
  CHECK(angle_to(fpx(&n, 0, 8), a * w * sin(w * 8), 0) > 10 * inside);
  tk_image_free(NULL, &n);
  tk_image_free(NULL, &h);
  /* a ramp h = x along a row of 8, central difference: clamp gives
   * (h1 - h0) / 2 at x = 0, as mirror does (its texel -1 is texel 0);
   * repeat wraps to h7 */
  h = make_f32(8, 1, 1);
  for (int x = 0; x < 8; x++) *fpx(&h, x, 0) = (float)x;
  tk_bump_opts_init(&o);
  o.filter = TK_BUMP_CENTRAL;
  const tk_wrap wraps[3] = {TK_WRAP_CLAMP, TK_WRAP_MIRROR, TK_WRAP_REPEAT};
  const float want0[3] = {0.5f, 0.5f, (1 - 7) / 2.0f};
  for (int k = 0; k < 3; k++) {
    o.wrap_s = wraps[k];
    tk_image s;
    CHECK_OK(tk_bump_slopes(NULL, &h, &o, &s));
    CHECK_NEAR(fpx(&s, 0, 0)[0], want0[k], 1e-6);
    CHECK_NEAR(fpx(&s, 3, 0)[0], 1, 1e-6);
    CHECK_NEAR(fpx(&s, 3, 0)[1], 0, 1e-6);
    tk_image_free(NULL, &s);
  }
  tk_image_free(NULL, &h);
}

/* Units: slopes are world height per world length. A height range of 2
 * doubles them, a world width twice the texel count halves them. */
TEST(strength_in_world_units) {
  tk_image h = make_f32(32, 32, 1);
  for (int y = 0; y < 32; y++)
    for (int x = 0; x < 32; x++) *fpx(&h, x, y) = (float)(x + 3 * y) / 64; /* per texel: 1/64 along x, 3/64 down */
  tk_bump_opts o;
  tk_bump_opts_init(&o);
  const float ranges[3] = {0, 2, 2}, widths[3] = {0, 0, 64};
  const double want_u[3] = {1.0 / 64, 2.0 / 64, 1.0 / 64};
  for (int k = 0; k < 3; k++) {
    o.height_range = ranges[k], o.world_width = widths[k];
    tk_image s;
    CHECK_OK(tk_bump_slopes(NULL, &h, &o, &s));
    CHECK_NEAR(fpx(&s, 10, 10)[0], want_u[k], 1e-6);
    CHECK_NEAR(fpx(&s, 10, 10)[1], -3 * want_u[k], 1e-6); /* rows go down, v up */
    tk_image_free(NULL, &s);
  }
  tk_image_free(NULL, &h);
}

/* maketx's six bump-slope channels on a quadratic field, where every filter
 * is exact: the height in world units, the slopes along s (right) and t
 * (down the rows, as maketx), and their products; with a height range of
 * 2 over a world width of 16 (texels of 0.5: slopes x4). */
TEST(bumpslopes_channels_and_units) {
  const int n = 32;
  tk_image h = make_f32(n, n, 1);
  for (int y = 0; y < n; y++)
    for (int x = 0; x < n; x++) *fpx(&h, x, y) = (float)(x * x + 3 * x * y - 2 * y * y) / 1024;
  for (int f = 0; f < TK_BUMP_FILTER_COUNT; f++)
    for (int units = 0; units < 2; units++) {
      tk_bump_opts o;
      tk_bump_opts_init(&o);
      o.filter = (tk_bump_filter)f;
      o.flip_y = units; /* not used: t runs down whatever it says */
      if (units) o.height_range = 2, o.world_width = 16;
      const double k = units ? 4 : 1, range = units ? 2 : 1;
      tk_image b[2];
      CHECK_OK(tk_bump_bumpslopes(NULL, &h, &o, b));
      CHECK(b[0].channels == 3 && b[1].channels == 3 && b[0].format == TK_FORMAT_F32);
      for (int y = 2; y < n - 2; y++)
        for (int x = 2; x < n - 2; x++) {
          const double ds = k * (2 * x + 3 * y) / 1024.0, dt = k * (3 * x - 4 * y) / 1024.0;
          const float *p = fpx(&b[0], x, y), *q = fpx(&b[1], x, y);
          CHECK_NEAR(p[0], range * *fpx(&h, x, y), 1e-6);
          CHECK_NEAR(p[1], ds, 2e-6);
          CHECK_NEAR(p[2], dt, 2e-6);
          CHECK_NEAR(q[0], ds * ds, 1e-5);
          CHECK_NEAR(q[1], dt * dt, 1e-5);
          CHECK_NEAR(q[2], ds * dt, 1e-5);
        }
      tk_image_free(NULL, &b[0]), tk_image_free(NULL, &b[1]);
    }
  tk_image_free(NULL, &h);
}

/* 16-bit heights keep their precision: the normals' error from quantizing
 * to 16 bits is far under the 8-bit one. */
TEST(sixteen_bit_keeps_precision) {
  const int n = 128;
  const double w = 2 * M_PI / 64;
  tk_image f = make_f32(n, n, 1), h8, h16;
  CHECK_OK(tk_image_alloc(NULL, n, n, 1, TK_FORMAT_U8, &h8));
  CHECK_OK(tk_image_alloc(NULL, n, n, 1, TK_FORMAT_U16, &h16));
  for (int y = 0; y < n; y++)
    for (int x = 0; x < n; x++) {
      const double v = 0.5 + 0.4 * sin(w * x) * sin(w * y);
      *fpx(&f, x, y) = (float)v;
      ((uint8_t *)tk_image_row(&h8, y))[x] = (uint8_t)lrint(v * 255);
      ((uint16_t *)tk_image_row(&h16, y))[x] = (uint16_t)lrint(v * 65535);
    }
  tk_bump_opts o;
  tk_bump_opts_init(&o);
  o.wrap_s = o.wrap_t = TK_WRAP_REPEAT;
  o.height_range = 20; /* a strong map: 8-bit steps show */
  tk_image nf, n8, n16;
  CHECK_OK(tk_bump_normals(NULL, &f, &o, &nf));
  CHECK_OK(tk_bump_normals(NULL, &h8, &o, &n8));
  CHECK_OK(tk_bump_normals(NULL, &h16, &o, &n16));
  double e8 = 0, e16 = 0;
  for (int y = 0; y < n; y++)
    for (int x = 0; x < n; x++) {
      const float *a = fpx(&nf, x, y), *b = fpx(&n8, x, y), *c = fpx(&n16, x, y);
      e8 += angle_f(a, b);
      e16 += angle_f(a, c);
    }
  fprintf(stderr, "  mean error from quantizing: 8-bit %.4f, 16-bit %.6f degrees\n", e8 / (n * n), e16 / (n * n));
  CHECK(e16 * 50 < e8);
  tk_image_free(NULL, &f), tk_image_free(NULL, &h8), tk_image_free(NULL, &h16);
  tk_image_free(NULL, &nf), tk_image_free(NULL, &n8), tk_image_free(NULL, &n16);
}

/* Tileable fBm: octaves of waves whose periods divide the size. */
static tk_image fbm(int n, int tiling, uint32_t seed) {
  tk_image img = make_f32(n, n, 1);
  for (int y = 0; y < n; y++)
    for (int x = 0; x < n; x++) *fpx(&img, x, y) = 0;
  uint32_t r = seed;
  for (int oct = 1; oct <= 5; oct++) {
    const int k = 1 << (oct - 1); /* cycles across the map */
    for (int t = 0; t < 3; t++) {
      r = r * 1664525u + 1013904223u;
      const double ph = (r >> 8) / 16777216.0 * 2 * M_PI, ang = t * 2.1 + oct;
      const double kx = tiling ? k * (t == 1 ? 1 : t == 2 ? -1 : 1) : k * cos(ang) * 1.3;
      const double ky = tiling ? k * (t == 0 ? 0 : 1) : k * sin(ang) * 1.3;
      for (int y = 0; y < n; y++)
        for (int x = 0; x < n; x++)
          *fpx(&img, x, y) += (float)(0.5 / k * sin(2 * M_PI * (kx * x + ky * y) / n + ph));
    }
  }
  return img;
}

static double rms_after_mean(const tk_image *a, const tk_image *b) {
  double ma = 0, mb = 0, s = 0, lo = INFINITY, hi = -INFINITY;
  const double n = (double)a->width * a->height;
  for (int y = 0; y < a->height; y++)
    for (int x = 0; x < a->width; x++) {
      ma += *fpx(a, x, y) / n, mb += *fpx(b, x, y) / n;
      lo = fmin(lo, *fpx(a, x, y)), hi = fmax(hi, *fpx(a, x, y));
    }
  for (int y = 0; y < a->height; y++)
    for (int x = 0; x < a->width; x++) {
      const double d = (*fpx(a, x, y) - ma) - (*fpx(b, x, y) - mb);
      s += d * d / n;
    }
  return sqrt(s) / (hi - lo); /* as a share of the height range */
}

/* Height -> normals -> height: tileable fBm through the periodic solve,
 * a non-tiling field through the mirrored (Neumann) one, with every
 * filter; within 1% RMS of the height range (far better in fact). */
TEST(height_normals_height_round_trip) {
  for (int tiling = 1; tiling >= 0; tiling--) {
    tk_image h = fbm(96, tiling, 7u + (uint32_t)tiling);
    for (int f = 0; f < TK_BUMP_FILTER_COUNT; f++) {
      tk_bump_opts o;
      tk_bump_opts_init(&o);
      o.filter = (tk_bump_filter)f;
      o.wrap_s = o.wrap_t = tiling ? TK_WRAP_REPEAT : TK_WRAP_MIRROR;
      o.height_range = 8, o.world_width = 50;
      tk_image n, back;
      CHECK_OK(tk_bump_normals(NULL, &h, &o, &n));
      CHECK_OK(tk_bump_integrate(NULL, &n, &o, &back));
      const double e = rms_after_mean(&h, &back);
      fprintf(stderr, "  %s, %s: RMS %.2e of the range\n", tiling ? "tiling" : "not tiling",
              tk_bump_filter_name((tk_bump_filter)f), e);
      CHECK(e < 1e-4); /* the filter's own transfer function: exact to float rounding */
      float lo = INFINITY;
      for (int y = 0; y < 96; y++)
        for (int x = 0; x < 96; x++) lo = fminf(lo, *fpx(&back, x, y));
      CHECK(lo == 0.0f);
      tk_image_free(NULL, &n);
      tk_image_free(NULL, &back);
    }
    tk_image_free(NULL, &h);
  }
}

/* The mirrored (Neumann) solve works on the map itself by cosine and sine
 * transforms; it must give what the periodic solve gives on the map
 * mirrored by hand to twice its size (its x slopes negated in the copies
 * mirrored in x, its y slopes in those mirrored in y): the solver it
 * replaced. Random normals (not a gradient field: the least-squares part
 * counts), odd and even, non-square sizes, every filter and flip_y; within
 * 2e-5 of the height range at any texel. */
TEST(mirrored_solve_equals_periodic_on_mirrored_map) {
  const int sizes[3][2] = {{37, 52}, {64, 33}, {1, 9}};
  uint32_t r = 12345u;
  for (int z = 0; z < 3; z++) {
    const int w = sizes[z][0], h = sizes[z][1];
    tk_image n = make_f32(w, h, 3), big = make_f32(2 * w, 2 * h, 3);
    for (int y = 0; y < h; y++)
      for (int x = 0; x < w; x++) {
        float *p = fpx(&n, x, y);
        r = r * 1664525u + 1013904223u;
        const double gx = ((r >> 8) / 16777216.0 - 0.5) * 2;
        r = r * 1664525u + 1013904223u;
        const double gy = ((r >> 8) / 16777216.0 - 0.5) * 2, l = sqrt(gx * gx + gy * gy + 1);
        p[0] = (float)(gx / l), p[1] = (float)(gy / l), p[2] = (float)(1 / l);
        for (int m = 0; m < 4; m++) {
          float *q = fpx(&big, m & 1 ? 2 * w - 1 - x : x, m & 2 ? 2 * h - 1 - y : y);
          q[0] = m & 1 ? -p[0] : p[0], q[1] = m & 2 ? -p[1] : p[1], q[2] = p[2];
        }
      }
    for (int f = 0; f < TK_BUMP_FILTER_COUNT; f++)
      for (int flip = 0; flip < 2; flip++) {
        tk_bump_opts o;
        tk_bump_opts_init(&o);
        o.filter = (tk_bump_filter)f, o.flip_y = flip, o.height_range = 3, o.world_width = 20.0 * w / 37;
        o.wrap_s = o.wrap_t = TK_WRAP_MIRROR;
        tk_image a, b;
        CHECK_OK(tk_bump_integrate(NULL, &n, &o, &a));
        o.wrap_s = o.wrap_t = TK_WRAP_REPEAT;
        o.world_width *= 2; /* the same texel size */
        CHECK_OK(tk_bump_integrate(NULL, &big, &o, &b));
        double ma = 0, mb = 0, lo = INFINITY, hi = -INFINITY, worst = 0;
        for (int y = 0; y < h; y++)
          for (int x = 0; x < w; x++) {
            ma += *fpx(&a, x, y) / ((double)w * h), mb += *fpx(&b, x, y) / ((double)w * h);
            lo = fmin(lo, *fpx(&b, x, y)), hi = fmax(hi, *fpx(&b, x, y));
          }
        for (int y = 0; y < h; y++)
          for (int x = 0; x < w; x++) worst = fmax(worst, fabs((*fpx(&a, x, y) - ma) - (*fpx(&b, x, y) - mb)));
        if (!(worst <= 2e-5 * (hi - lo)))
          fprintf(stderr, "  %dx%d %s flip %d: worst %.3e of range %.3e\n", w, h,
                  tk_bump_filter_name((tk_bump_filter)f), flip, worst, hi - lo);
        CHECK(hi - lo > 0.1 || w == 1);
        CHECK(worst <= 2e-5 * (hi - lo) + 1e-6);
        tk_image_free(NULL, &a), tk_image_free(NULL, &b);
      }
    tk_image_free(NULL, &n), tk_image_free(NULL, &big);
  }
}

/* Through 8-bit RGB files' encoding, the round trip still holds to 1%;
 * and a flipped (DirectX) map comes back with flip_y. */
TEST(integrate_encoded_and_flipped) {
  tk_image h = fbm(64, 1, 3);
  tk_bump_opts o;
  tk_bump_opts_init(&o);
  o.wrap_s = o.wrap_t = TK_WRAP_REPEAT;
  o.flip_y = 1;
  o.height_range = 4;
  tk_image n, e16, back, wrong;
  CHECK_OK(tk_bump_normals(NULL, &h, &o, &n));
  CHECK_OK(tk_normals_encode(NULL, &n, TK_NORMAL_RGB, TK_FORMAT_U16, &e16));
  CHECK_OK(tk_bump_integrate(NULL, &e16, &o, &back));
  CHECK(rms_after_mean(&h, &back) < 0.01);
  o.flip_y = 0; /* read with the wrong convention: not the same height */
  CHECK_OK(tk_bump_integrate(NULL, &e16, &o, &wrong));
  CHECK(rms_after_mean(&h, &wrong) > 0.1);
  tk_image_free(NULL, &h), tk_image_free(NULL, &n), tk_image_free(NULL, &e16);
  tk_image_free(NULL, &back), tk_image_free(NULL, &wrong);
}

TEST(encodings_round_trip) {
  tk_image n = make_f32(5, 3, 3);
  uint32_t r = 99;
  for (int y = 0; y < 3; y++)
    for (int x = 0; x < 5; x++) {
      float v[3];
      for (int c = 0; c < 3; c++) {
        r = r * 1664525u + 1013904223u;
        v[c] = (float)((r >> 8) / 8388608.0 - 1.0);
      }
      v[2] = fabsf(v[2]) + 0.2f;
      const float l = sqrtf(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
      for (int c = 0; c < 3; c++) fpx(&n, x, y)[c] = v[c] / l;
    }
  const struct {
    tk_normal_encoding e;
    tk_format f;
    double tol; /* degrees */
  } cases[] = {{TK_NORMAL_RGB, TK_FORMAT_U8, 0.5}, {TK_NORMAL_RGB, TK_FORMAT_U16, 0.005},
               {TK_NORMAL_XY, TK_FORMAT_U16, 0.01}, {TK_NORMAL_SIGNED, TK_FORMAT_F32, 1e-5},
               {TK_NORMAL_SIGNED, TK_FORMAT_F16, 0.1}, {TK_NORMAL_RGB, TK_FORMAT_F32, 1e-5}};
  for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
    tk_image e, d;
    CHECK_OK(tk_normals_encode(NULL, &n, cases[k].e, cases[k].f, &e));
    CHECK_INT(e.channels, cases[k].e == TK_NORMAL_XY ? 2 : 3);
    CHECK_INT(e.colorspace, TK_COLOR_DATA);
    CHECK_OK(tk_normals_decode(NULL, &e, &d));
    double worst = 0;
    for (int y = 0; y < 3; y++)
      for (int x = 0; x < 5; x++) {
        const float *a = fpx(&n, x, y), *b = fpx(&d, x, y);
        worst = fmax(worst, angle_f(a, b));
      }
    if (worst > cases[k].tol) fprintf(stderr, "  case %zu: %.6f degrees\n", k, worst);
    CHECK(worst <= cases[k].tol);
    tk_image_free(NULL, &e), tk_image_free(NULL, &d);
  }
  /* a flat signed float map (every value >= 0) is read as signed */
  for (int y = 0; y < 3; y++)
    for (int x = 0; x < 5; x++) fpx(&n, x, y)[0] = fpx(&n, x, y)[1] = 0, fpx(&n, x, y)[2] = 1;
  tk_image d;
  CHECK_OK(tk_normals_decode(NULL, &n, &d));
  CHECK(fpx(&d, 2, 1)[2] == 1.0f && fpx(&d, 2, 1)[0] == 0.0f);
  tk_image_free(NULL, &d);
  tk_image bad;
  tk_ctx quiet;
  tk_ctx_init(&quiet);
  quiet.log = tk_log_discard;
  CHECK_STATUS(tk_normals_encode(&quiet, &n, TK_NORMAL_SIGNED, TK_FORMAT_U8, &bad), TK_ERR_INVALID_ARG);
  tk_image_free(NULL, &n);
}

/* The height channel: luminance of RGB by default, a named channel, inverted. */
TEST(height_channels) {
  tk_image img;
  CHECK_OK(tk_image_alloc(NULL, 2, 1, 4, TK_FORMAT_U8, &img));
  uint8_t *p = img.data;
  p[0] = 255, p[1] = 0, p[2] = 0, p[3] = 51, p[4] = 0, p[5] = 255, p[6] = 0, p[7] = 102;
  tk_bump_opts o;
  tk_bump_opts_init(&o);
  tk_image h;
  CHECK_OK(tk_bump_height(NULL, &img, &o, &h));
  CHECK_NEAR(fpx(&h, 0, 0)[0], 0.2126, 1e-6);
  CHECK_NEAR(fpx(&h, 1, 0)[0], 0.7152, 1e-6);
  tk_image_free(NULL, &h);
  o.channel = TK_BUMP_CHANNEL_A, o.invert = 1;
  CHECK_OK(tk_bump_height(NULL, &img, &o, &h));
  CHECK_NEAR(fpx(&h, 0, 0)[0], 0.8, 1e-6);
  CHECK_NEAR(fpx(&h, 1, 0)[0], 0.6, 1e-6);
  tk_image_free(NULL, &h);
  img.channels = 3, img.alpha = TK_ALPHA_NONE; /* RGB: no alpha to read */
  tk_test_log log = {{0}, 0, 0};
  tk_ctx ctx = tk_test_ctx(&log);
  CHECK_STATUS(tk_bump_height(&ctx, &img, &o, &h), TK_ERR_INVALID_ARG);
  CHECK(strstr(log.text, "channel") != NULL);
  tk_image_free(NULL, &img);
}

/* DETAIL MIX: one scale of 0 with weight 1 is the plain path, byte for
 * byte; a Gaussian scale of sigma damps a sine of frequency w by
 * exp(-(sigma w)^2 / 2), on top of the filter's own gain; weights add. */
TEST(detail_mix_scales) {
  tk_image h = fbm(64, 1, 5);
  tk_bump_opts o;
  tk_bump_opts_init(&o);
  o.wrap_s = o.wrap_t = TK_WRAP_REPEAT;
  tk_image plain, one;
  CHECK_OK(tk_bump_normal_map(NULL, &h, &o, TK_NORMAL_RGB, TK_FORMAT_U16, &plain));
  o.scale_count = 1, o.scales[0] = 0, o.weights[0] = 1;
  CHECK_OK(tk_bump_normal_map(NULL, &h, &o, TK_NORMAL_RGB, TK_FORMAT_U16, &one));
  CHECK(!memcmp(plain.data, one.data, tk_image_row_bytes(&plain) * plain.height));
  tk_image_free(NULL, &plain), tk_image_free(NULL, &one), tk_image_free(NULL, &h);
  /* h = a sin(w x) across 128 texels (it tiles), blurred at 2 and 3.5
   * texels, mixed 0.25 / 0.75 with the height itself in the second case */
  const int n = 128;
  const double w = 2 * M_PI / 32, a = 1 / w;
  h = make_f32(n, 8, 1);
  for (int y = 0; y < 8; y++)
    for (int x = 0; x < n; x++) *fpx(&h, x, y) = (float)(a * sin(w * x));
  const double gain = (8 * sin(w) - sin(2 * w)) / (6 * w); /* the fourth-order filter's */
  const float sig[2] = {2, 3.5f};
  for (int c = 0; c < 2; c++) {
    tk_bump_opts_init(&o);
    o.wrap_s = o.wrap_t = TK_WRAP_REPEAT;
    o.scale_count = c + 1;
    o.scales[0] = sig[c], o.weights[0] = c ? 0.25f : 1;
    o.scales[1] = 0, o.weights[1] = 0.75f;
    const double damp = exp(-0.5 * sig[c] * sig[c] * w * w), mix = c ? 0.25 * damp + 0.75 : damp;
    tk_image sl;
    CHECK_OK(tk_bump_slopes(NULL, &h, &o, &sl));
    double worst = 0;
    for (int y = 0; y < 8; y++)
      for (int x = 0; x < n; x++) {
        worst = fmax(worst, fabs(fpx(&sl, x, y)[0] - a * w * gain * mix * cos(w * x)));
        worst = fmax(worst, fabs(fpx(&sl, x, y)[1]));
      }
    fprintf(stderr, "  sigma %.1f: damped by %.4f, worst slope error %.2e\n", sig[c], damp, worst);
    CHECK(worst < 5e-5); /* the kernel ends at 4 sigma: a tail of 6e-5 left out */
    tk_image_free(NULL, &sl);
  }
  tk_bump_opts_init(&o);
  o.scale_count = 5;
  tk_test_log log = {{0}, 0, 0};
  tk_ctx ctx = tk_test_ctx(&log);
  tk_image sl;
  CHECK_STATUS(tk_bump_slopes(&ctx, &h, &o, &sl), TK_ERR_INVALID_ARG);
  CHECK(strstr(log.text, "opts.scale_count 5") != NULL);
  o.scale_count = 1, o.scales[0] = -1;
  CHECK_STATUS(tk_bump_slopes(&ctx, &h, &o, &sl), TK_ERR_INVALID_ARG);
  CHECK(strstr(log.text, "opts.scales[0] -1") != NULL);
  tk_image_free(NULL, &h);
}

/* ROUGHNESS: the formula on mean normals of known lengths, each output,
 * the options checked by name. */
TEST(toksvig_formula_and_outputs) {
  const double len[4] = {1, 0.99, 0.9, 0};
  tk_image m = make_f32(4, 1, 3);
  for (int i = 0; i < 4; i++) {
    float *p = fpx(&m, i, 0); /* tilted, signed: only the length counts */
    p[0] = (float)(0.6 * len[i]), p[1] = (float)(-0.3 * len[i]), p[2] = (float)(sqrt(0.55) * len[i]);
  }
  tk_toksvig_opts o;
  tk_toksvig_opts_init(&o);
  o.base_roughness = 0.2f;
  for (int out = 0; out < 3; out++) {
    o.output = (tk_roughness_output)out;
    tk_image r;
    CHECK_OK(tk_bump_toksvig(NULL, &m, &o, &r));
    for (int i = 0; i < 4; i++) {
      const double s2 = i == 3 ? INFINITY : (1 - len[i]) / len[i];
      const double alpha = fmin(1, sqrt(0.04 + 2 * s2));
      const double want = out == 0 ? alpha : out == 1 ? sqrt(alpha) : 1 - sqrt(alpha);
      CHECK_NEAR(*fpx(&r, i, 0), want, 2e-6);
    }
    tk_image_free(NULL, &r);
  }
  CHECK(tk_toksvig_variance(0.5) == 1 && tk_toksvig_variance(1) == 0);
  tk_test_log log = {{0}, 0, 0};
  tk_ctx ctx = tk_test_ctx(&log);
  tk_image r;
  o.output = (tk_roughness_output)7;
  CHECK_STATUS(tk_bump_toksvig(&ctx, &m, &o, &r), TK_ERR_INVALID_ARG);
  CHECK(strstr(log.text, "opts.output 7") != NULL);
  o.output = 0, o.base_roughness = 2;
  CHECK_STATUS(tk_bump_toksvig(&ctx, &m, &o, &r), TK_ERR_INVALID_ARG);
  CHECK(strstr(log.text, "opts.base_roughness 2") != NULL);
  /* a map of only positive x and y, centred above 0.25, reads as encoded
   * unless it is said to be signed */
  for (int i = 0; i < 4; i++) {
    float *p = fpx(&m, i, 0);
    p[0] = p[1] = 0.3f, p[2] = (float)sqrt(1 - 0.18);
  }
  o.base_roughness = 0;
  for (int input = 0; input < 3; input++) {
    o.input = input;
    CHECK_OK(tk_bump_toksvig(&ctx, &m, &o, &r));
    const double z = 2 * sqrt(1 - 0.18) - 1, len = input == 1 ? 1 : sqrt(0.32 + z * z); /* 2 c - 1 */
    CHECK_NEAR(*fpx(&r, 0, 0), fmin(1, sqrt(2 * (1 - len) / len)), 2e-4);
    tk_image_free(NULL, &r);
  }
  o.input = 3;
  CHECK_STATUS(tk_bump_toksvig(&ctx, &m, &o, &r), TK_ERR_INVALID_ARG);
  CHECK(strstr(log.text, "opts.input 3") != NULL);
  tk_image_free(NULL, &m);
}

/* The inverse of the normal distribution's CDF, by bisection on erfc. */
static double inv_normal(double p) {
  double lo = -10, hi = 10;
  for (int i = 0; i < 200; i++) {
    const double mid = 0.5 * (lo + hi);
    if (0.5 * erfc(-mid / sqrt(2)) < p) lo = mid;
    else hi = mid;
  }
  return 0.5 * (lo + hi);
}

/* ROUGHNESS on a known distribution: normals whose slopes are Gaussian,
 * per-axis standard deviation sd (a Beckmann surface of alpha = sqrt(2) sd),
 * laid out as a stratified grid, box-filtered down a mip chain as a
 * renderer's mips would be: the 1x1 level's Toksvig alpha is sqrt(2) times
 * the grid's slope deviation (within 2 sd^2 of it, the model's small-angle
 * error), level 0's is the base. */
TEST(toksvig_of_gaussian_slopes_down_a_chain) {
  const int n = 64;
  const double sds[2] = {0.05, 0.1};
  for (int k = 0; k < 2; k++) {
    tk_image nm = make_f32(n, n, 3);
    double q[64], var = 0; /* the grid's own variance: its tails are cut */
    for (int i = 0; i < n; i++) q[i] = sds[k] * inv_normal((i + 0.5) / n), var += q[i] * q[i] / n;
    for (int y = 0; y < n; y++)
      for (int x = 0; x < n; x++) {
        /* the rows shuffled so that every 2x2 block is not sorted */
        const double p = q[x], t = q[(y * 37) % n], l = sqrt(1 + p * p + t * t);
        float *v = fpx(&nm, x, y);
        v[0] = (float)(-p / l), v[1] = (float)(-t / l), v[2] = (float)(1 / l);
      }
    tk_mip_opts mo;
    tk_mip_opts_init(&mo);
    mo.data = 1;
    tk_mip_chain chain;
    CHECK_OK(tk_mip_build(NULL, &nm, &mo, &chain));
    tk_toksvig_opts o;
    tk_toksvig_opts_init(&o);
    tk_image top, base;
    CHECK_OK(tk_bump_toksvig(NULL, &chain.levels[chain.num_levels - 1], &o, &top));
    o.base_roughness = 0.3f;
    CHECK_OK(tk_bump_toksvig(NULL, &chain.levels[0], &o, &base));
    const double want = sqrt(2 * var), got = *fpx(&top, 0, 0);
    fprintf(stderr, "  slopes sd %.2f: alpha %.5f, Toksvig's %.5f\n", sds[k], want, got);
    CHECK(fabs(got - want) < want * 2 * sds[k] * sds[k] + 1e-4);
    CHECK_NEAR(*fpx(&base, 17, 9), 0.3, 1e-3);
    tk_image_free(NULL, &top), tk_image_free(NULL, &base), tk_image_free(NULL, &nm);
    tk_mip_chain_free(NULL, &chain);
  }
}

TEST(bad_input) {
  tk_test_log log = {{0}, 0, 0};
  tk_ctx ctx = tk_test_ctx(&log);
  tk_image h = make_f32(4, 4, 1), n;
  for (int y = 0; y < 4; y++)
    for (int x = 0; x < 4; x++) *fpx(&h, x, y) = 0.5f;
  *fpx(&h, 1, 2) = NAN;
  *fpx(&h, 3, 3) = INFINITY;
  CHECK_STATUS(tk_bump_normals(&ctx, &h, NULL, &n), TK_ERR_BAD_FILE);
  CHECK(strstr(log.text, "2 NaN or infinite") != NULL && n.data == NULL);
  *fpx(&h, 1, 2) = *fpx(&h, 3, 3) = 0.5f;
  tk_bump_opts o;
  tk_bump_opts_init(&o);
  o.filter = (tk_bump_filter)9;
  CHECK_STATUS(tk_bump_normals(&ctx, &h, &o, &n), TK_ERR_INVALID_ARG);
  CHECK(strstr(log.text, "opts.filter 9") != NULL);
  o.filter = 0, o.height_range = -1;
  CHECK_STATUS(tk_bump_normals(&ctx, &h, &o, &n), TK_ERR_INVALID_ARG);
  CHECK(strstr(log.text, "height_range") != NULL);
  tk_bump_opts z = {0}; /* zeros: the defaults */
  CHECK_OK(tk_bump_normals(&ctx, &h, &z, &n));
  CHECK(fpx(&n, 2, 2)[2] == 1.0f);
  tk_image_free(NULL, &n);
  tk_image empty = {0};
  CHECK_STATUS(tk_bump_normals(&ctx, &empty, NULL, &n), TK_ERR_INVALID_ARG);
  tk_image_free(NULL, &h);
}

/* The same bytes on 1 and 3 threads, on a map large enough to be split. */
TEST(same_bytes_any_thread_count) {
  tk_image h = fbm(320, 0, 11);
  tk_ctx one, three;
  tk_ctx_init(&one);
  tk_ctx_init(&three);
  one.threads = 1, three.threads = 3;
  tk_bump_opts o;
  tk_bump_opts_init(&o);
  o.filter = TK_BUMP_SOBEL;
  tk_image a, b, ia, ib;
  CHECK_OK(tk_bump_normals(&one, &h, &o, &a));
  CHECK_OK(tk_bump_normals(&three, &h, &o, &b));
  CHECK(!memcmp(a.data, b.data, tk_image_row_bytes(&a) * a.height));
  CHECK_OK(tk_bump_integrate(&one, &a, &o, &ia));
  CHECK_OK(tk_bump_integrate(&three, &a, &o, &ib));
  CHECK(!memcmp(ia.data, ib.data, tk_image_row_bytes(&ia) * ia.height));
  tk_image_free(NULL, &h), tk_image_free(NULL, &a), tk_image_free(NULL, &b);
  tk_image_free(NULL, &ia), tk_image_free(NULL, &ib);
}

/* The derivative, normal and storage loops are compiled for each
 * instruction set (simd.h): every level gives the baseline's bytes, for
 * every filter, encoding and format, on an odd width (the loops' tails). */
TEST(same_bytes_at_every_simd_level) {
  tk_image h = fbm(203, 0, 3);
  const int was = tk__simd_set(2), top = tk__simd_level();
  const tk_format formats[4] = {TK_FORMAT_U8, TK_FORMAT_U16, TK_FORMAT_F16, TK_FORMAT_F32};
  int compared = 0;
  for (int f = 0; f < TK_BUMP_FILTER_COUNT; f++)
    for (int e = 0; e < 3; e++)
      for (int fi = e == TK_NORMAL_SIGNED ? 2 : 0; fi < 4; fi++) {
        tk_bump_opts o;
        tk_bump_opts_init(&o);
        o.filter = (tk_bump_filter)f;
        o.height_range = 30;
        tk_image base, other;
        tk__simd_set(0);
        CHECK_OK(tk_bump_normal_map(NULL, &h, &o, (tk_normal_encoding)e, formats[fi], &base));
        for (int level = 1; level <= top; level++) {
          tk__simd_set(level);
          CHECK_OK(tk_bump_normal_map(NULL, &h, &o, (tk_normal_encoding)e, formats[fi], &other));
          const int same = !memcmp(base.data, other.data, tk_image_row_bytes(&base) * base.height);
          if (!same) fprintf(stderr, "  %s, encoding %d, %s: level %d differs\n", tk_bump_filter_name(o.filter), e,
                             tk_format_name(formats[fi]), level);
          CHECK(same);
          compared++;
          tk_image_free(NULL, &other);
        }
        tk_image_free(NULL, &base);
      }
  tk__simd_set(was);
  fprintf(stderr, "  %d maps compared against the baseline (top level %d)\n", compared, top);
  tk_image_free(NULL, &h);
}

TEST_MAIN()
