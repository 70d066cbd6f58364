/* Mip chains and the sampler: analytic cases with hand-computed results. */
#include "texkit/texkit.h"
#include "tk_test.h"
#include "internal.h"

#include <math.h>
#include <stddef.h>
#include <stdint.h>

static tk_image make(int w, int h, int ch, tk_format f, tk_colorspace cs, tk_alpha a) {
  tk_image img;
  CHECK_OK(tk_image_alloc(NULL, w, h, ch, f, &img));
  img.colorspace = cs;
  img.alpha = a;
  return img;
}

static const uint8_t *u8px(const tk_image *img, int x, int y) {
  return (const uint8_t *)tk_image_row(img, y) + (size_t)x * img->channels;
}
static float *fpx(const tk_image *img, int x, int y) {
  return (float *)tk_image_row(img, y) + (size_t)x * img->channels;
}

TEST(checkerboard_linear_light) {
  /* a 1-texel black/white checkerboard: level 1 is 188 in sRGB (0.5 linear),
   * not the 128 of filtering sRGB code values */
  tk_image img = make(16, 16, 3, TK_FORMAT_U8, TK_COLOR_SRGB, TK_ALPHA_NONE);
  for (int y = 0; y < 16; y++)
    for (int x = 0; x < 16; x++) memset((uint8_t *)tk_image_row(&img, y) + x * 3, ((x + y) & 1) ? 255 : 0, 3);
  for (int f = 0; f < TK_MIP_FILTER_COUNT; f++) {
    if (f == TK_MIP_MIN || f == TK_MIP_MAX) continue; /* kernels only */
    tk_mip_opts o;
    tk_mip_opts_init(&o);
    o.filter = (tk_mip_filter)f;
    o.wrap_s = o.wrap_t = TK_WRAP_REPEAT; /* no edge effects for the wide kernels */
    tk_mip_chain c;
    CHECK_OK(tk_mip_build(NULL, &img, &o, &c));
    CHECK_INT(c.num_levels, 5);
    const tk_image *l1 = &c.levels[1];
    CHECK_INT(l1->width, 8);
    for (int y = 0; y < 8; y++)
      for (int x = 0; x < 8; x++)
        if (u8px(l1, x, y)[0] != 188) {
          fprintf(stderr, "  %s: level 1 (%d,%d) = %d\n", tk_mip_filter_name(o.filter), x, y, u8px(l1, x, y)[0]);
          CHECK(0);
          x = y = 8;
        }
    CHECK_INT(u8px(&c.levels[4], 0, 0)[1], 188);
    CHECK_INT(c.levels[1].colorspace, TK_COLOR_SRGB);
    tk_mip_chain_free(NULL, &c);
  }
  /* as data the code values are averaged: 127.5 -> 128 */
  tk_mip_opts o;
  tk_mip_opts_init(&o);
  o.data = 1;
  tk_mip_chain c;
  CHECK_OK(tk_mip_build(NULL, &img, &o, &c));
  CHECK_INT(u8px(&c.levels[1], 3, 3)[0], 128);
  tk_mip_chain_free(NULL, &c);
  tk_image_free(NULL, &img);
}

TEST(alpha_does_not_bleed) {
  /* opaque red beside fully transparent green: (255, 0, 0, 128), no green */
  tk_image img = make(8, 8, 4, TK_FORMAT_U8, TK_COLOR_SRGB, TK_ALPHA_STRAIGHT);
  for (int y = 0; y < 8; y++)
    for (int x = 0; x < 8; x++) {
      uint8_t *p = (uint8_t *)tk_image_row(&img, y) + x * 4;
      if ((x + y) & 1) p[0] = 0, p[1] = 255, p[2] = 0, p[3] = 0;
      else p[0] = 255, p[1] = 0, p[2] = 0, p[3] = 255;
    }
  for (int f = 0; f < TK_MIP_FILTER_COUNT; f++) {
    if (f == TK_MIP_MIN || f == TK_MIP_MAX) continue;
    tk_mip_opts o;
    tk_mip_opts_init(&o);
    o.filter = (tk_mip_filter)f;
    o.wrap_s = o.wrap_t = TK_WRAP_REPEAT;
    tk_mip_chain c;
    CHECK_OK(tk_mip_build(NULL, &img, &o, &c));
    const uint8_t *p = u8px(&c.levels[1], 2, 1);
    /* alpha is 127.5, a rounding boundary: float weights that sum to 1 less
     * an ulp (the Gaussian's) round it down */
    const int a_ok = p[3] == 128 || (p[3] == 127 && f == TK_MIP_GAUSSIAN);
    if (p[0] != 255 || p[1] != 0 || p[2] != 0 || !a_ok)
      fprintf(stderr, "  %s: (%d,%d,%d,%d)\n", tk_mip_filter_name(o.filter), p[0], p[1], p[2], p[3]);
    CHECK(p[0] == 255 && p[1] == 0 && p[2] == 0 && a_ok);
    CHECK_INT(c.levels[1].alpha, TK_ALPHA_STRAIGHT);
    tk_mip_chain_free(NULL, &c);
  }
  tk_image_free(NULL, &img);
}

TEST(premultiplied_stays_premultiplied) {
  tk_image img = make(2, 2, 4, TK_FORMAT_F32, TK_COLOR_LINEAR, TK_ALPHA_PREMULTIPLIED);
  float v[16] = {0.5f, 0, 0, 0.5f, 0, 0, 0, 0, 0, 0, 0, 0, 0.25f, 0.25f, 0, 1};
  memcpy(img.data, v, sizeof v);
  tk_mip_chain c;
  CHECK_OK(tk_mip_build(NULL, &img, NULL, &c));
  const float *p = fpx(&c.levels[1], 0, 0);
  CHECK_INT(c.levels[1].alpha, TK_ALPHA_PREMULTIPLIED);
  CHECK_NEAR(p[0], 0.75 / 4, 1e-6);
  CHECK_NEAR(p[1], 0.25 / 4, 1e-6);
  CHECK_NEAR(p[3], 1.5 / 4, 1e-6);
  tk_mip_chain_free(NULL, &c);
  tk_image_free(NULL, &img);
}

TEST(odd_sizes) {
  /* 1023 x 517: every level max(1, floor(size / 2^k)), nothing dropped */
  static const int want[10][2] = {{1023, 517}, {511, 258}, {255, 129}, {127, 64}, {63, 32},
                                  {31, 16},    {15, 8},    {7, 4},     {3, 2},    {1, 1}};
  CHECK_INT(tk_mip_level_count(1023, 517, 1), 10);
  tk_image img = make(1023, 517, 1, TK_FORMAT_F32, TK_COLOR_DATA, TK_ALPHA_NONE);
  double sum0 = 0;
  for (int y = 0; y < 517; y++)
    for (int x = 0; x < 1023; x++) sum0 += *fpx(&img, x, y) = (float)((x * 31 + y * 17) % 101) / 100;
  tk_mip_chain c;
  CHECK_OK(tk_mip_build(NULL, &img, NULL, &c));
  CHECK_INT(c.num_levels, 10);
  double mean0 = sum0 / (1023.0 * 517.0);
  for (int k = 0; k < c.num_levels && k < 10; k++) {
    CHECK_INT(c.levels[k].width, want[k][0]);
    CHECK_INT(c.levels[k].height, want[k][1]);
    /* the box filter integrates exactly: every level keeps the mean */
    double s = 0;
    for (int y = 0; y < c.levels[k].height; y++)
      for (int x = 0; x < c.levels[k].width; x++) s += *fpx(&c.levels[k], x, y);
    CHECK_NEAR(s / ((double)c.levels[k].width * c.levels[k].height), mean0, 1e-5);
  }
  CHECK_NEAR(c.info.average[0], mean0, 1e-6);
  tk_mip_chain_free(NULL, &c);
  tk_image_free(NULL, &img);
  /* 5 -> 2 by hand: footprints of 2.5 texels */
  float row[5] = {0, 1, 2, 3, 4};
  tk_image r = {row, 5, 1, 1, TK_FORMAT_F32, TK_COLOR_DATA, TK_ALPHA_NONE, 0};
  CHECK_OK(tk_mip_build(NULL, &r, NULL, &c));
  CHECK_INT(c.levels[1].width, 2);
  CHECK_NEAR(*fpx(&c.levels[1], 0, 0), (0 + 1 + 0.5 * 2) / 2.5, 1e-6);
  CHECK_NEAR(*fpx(&c.levels[1], 1, 0), (0.5 * 2 + 3 + 4) / 2.5, 1e-6);
  CHECK_INT(c.levels[1].height, 1); /* an axis of 1 stays 1 */
  tk_mip_chain_free(NULL, &c);
  /* limits on the chain */
  tk_mip_opts o;
  tk_mip_opts_init(&o);
  o.min_size = 4;
  CHECK_INT(tk_mip_level_count(64, 16, 4), 3); /* 64x16, 32x8, 16x4 */
  o.max_levels = 2;
  tk_image sq = make(64, 64, 1, TK_FORMAT_U8, TK_COLOR_DATA, TK_ALPHA_NONE);
  CHECK_OK(tk_mip_build(NULL, &sq, &o, &c));
  CHECK_INT(c.num_levels, 2);
  tk_mip_chain_free(NULL, &c);
  tk_image_free(NULL, &sq);
}

TEST(filter_weights) {
  /* an impulse through the triangle filter, 2:1: the classic [1 3 3 1] / 8 */
  float row[8] = {0, 0, 0, 1, 0, 0, 0, 0};
  tk_image r = {row, 8, 1, 1, TK_FORMAT_F32, TK_COLOR_DATA, TK_ALPHA_NONE, 0};
  float out[4];
  tk_image d = {out, 4, 1, 1, TK_FORMAT_F32, TK_COLOR_DATA, TK_ALPHA_NONE, 0};
  CHECK_OK(tk_mip_downsample(NULL, &r, TK_MIP_TRIANGLE, TK_WRAP_CLAMP, TK_WRAP_CLAMP, &d));
  CHECK_NEAR(out[0], 0.0, 1e-7);
  CHECK_NEAR(out[1], 3.0 / 8, 1e-7);
  CHECK_NEAR(out[2], 1.0 / 8, 1e-7);
  CHECK_NEAR(out[3], 0.0, 1e-7);
  CHECK_OK(tk_mip_downsample(NULL, &r, TK_MIP_BOX, TK_WRAP_CLAMP, TK_WRAP_CLAMP, &d));
  CHECK_NEAR(out[1], 0.5, 1e-7);
  CHECK_NEAR(out[2], 0.0, 1e-7);
  /* Lanczos-3 at 2:1: the centre taps sinc(1/4) sinc(1/12), normalized */
  CHECK_OK(tk_mip_downsample(NULL, &r, TK_MIP_LANCZOS3, TK_WRAP_REPEAT, TK_WRAP_REPEAT, &d));
  double k[12], s = 0;
  for (int t = 0; t < 12; t++) {
    double x = (t - 5.5) / 2, a = 3.14159265358979323846 * x;
    k[t] = fabs(x) < 1e-9 ? 1 : (sin(a) / a) * (sin(a / 3) / (a / 3));
    s += k[t];
  }
  CHECK_NEAR(out[1], k[5] / s, 1e-6); /* texel 3 is the left centre tap of output 1 */
  CHECK(out[0] < 0 || out[2] < 0 || out[3] < 0); /* negative lobes exist in raw downsampling */
  /* 23 -> 11 (2.09 texels an output, every output its own phase), repeat
   * wrap: an impulse at texel 11 gives each output its weight of that texel,
   * L((j + 1/2 - c) / s) over the sum of its window, c = (i + 1/2) s */
  float imp[23] = {0}, o11[11];
  imp[11] = 1;
  tk_image ri = {imp, 23, 1, 1, TK_FORMAT_F32, TK_COLOR_DATA, TK_ALPHA_NONE, 0};
  tk_image ro = {o11, 11, 1, 1, TK_FORMAT_F32, TK_COLOR_DATA, TK_ALPHA_NONE, 0};
  CHECK_OK(tk_mip_downsample(NULL, &ri, TK_MIP_LANCZOS3, TK_WRAP_REPEAT, TK_WRAP_REPEAT, &ro));
  for (int i = 0; i < 11; i++) {
    const double sc = 23.0 / 11, c = (i + 0.5) * sc;
    double sum = 0, at11 = 0;
    for (int j = (int)floor(c - 3 * sc) - 1; j <= (int)ceil(c + 3 * sc) + 1; j++) {
      const double x = (j + 0.5 - c) / sc, a = 3.14159265358979323846 * x;
      const double l = fabs(x) >= 3 ? 0 : fabs(x) < 1e-12 ? 1 : (sin(a) / a) * (sin(a / 3) / (a / 3));
      sum += l;
      if (((j % 23) + 23) % 23 == 11) at11 += l;
    }
    CHECK_NEAR(o11[i], at11 / sum, 1e-6);
  }
  /* min and max over the footprint */
  CHECK_OK(tk_mip_downsample(NULL, &r, TK_MIP_MAX, TK_WRAP_CLAMP, TK_WRAP_CLAMP, &d));
  CHECK(out[0] == 0 && out[1] == 1 && out[2] == 0);
  row[2] = 0.5f;
  CHECK_OK(tk_mip_downsample(NULL, &r, TK_MIP_MIN, TK_WRAP_CLAMP, TK_WRAP_CLAMP, &d));
  CHECK(out[1] == 0.5f);
  /* every filter keeps a constant image constant (weights sum to 1) */
  float flat[7 * 5];
  for (int i = 0; i < 35; i++) flat[i] = 0.625f;
  tk_image f = {flat, 7, 5, 1, TK_FORMAT_F32, TK_COLOR_DATA, TK_ALPHA_NONE, 0};
  float small[3 * 2];
  tk_image g = {small, 3, 2, 1, TK_FORMAT_F32, TK_COLOR_DATA, TK_ALPHA_NONE, 0};
  for (int ft = 0; ft < TK_MIP_FILTER_COUNT; ft++) {
    CHECK_OK(tk_mip_downsample(NULL, &f, (tk_mip_filter)ft, TK_WRAP_MIRROR, TK_WRAP_CLAMP, &g));
    for (int i = 0; i < 6; i++) CHECK_NEAR(small[i], 0.625, 1e-6);
  }
}

/* OpenImageIO's kernels (src/libutil/filter.cpp) as its filter table
 * defines them, at their default widths w (in output texels), written out
 * here on their own: x is scaled to t = x * 2 / w as OIIO scales it. */
static double oiio_gaussian(double x) { /* w 3 */
  const double t = fabs(x * 2 / 3);
  return t < 1 ? exp(-2 * t * t) : 0;
}
static double oiio_catmull_rom(double x) { /* w 4: 3t^3 - 5t^2 + 2, -t^3 + 5t^2 - 8t + 4 */
  const double t = fabs(x * 4 / 4);
  return t >= 2 ? 0 : t < 1 ? 3 * t * t * t - 5 * t * t + 2 : -t * t * t + 5 * t * t - 8 * t + 4;
}
static double oiio_blackman_harris(double x) { /* w 3 */
  const double t = x * 2 / 3, pi = 3.14159265358979323846;
  if (t < -1 || t > 1) return 0;
  const double u = (t + 1) * 0.5;
  return 0.35875 - 0.48829 * cos(2 * pi * u) + 0.14128 * cos(4 * pi * u) - 0.01168 * cos(6 * pi * u);
}
static double oiio_bspline(double x) { /* w 4: b1(1 - t) inside 1, b0(2 - t) to 2 */
  const double t = fabs(x * 4 / 4);
  if (t <= 1) {
    const double u = 1 - t;
    return 0.5 * u * (u * (1 - u) + 1) + 1.0 / 6;
  }
  return t < 2 ? (2 - t) * (2 - t) * (2 - t) / 6 : 0;
}
static double oiio_cubic(double x) { /* w 4, a = 0: x * 2 / w, outside 1 zero, then * 2 */
  double t = fabs(x * 2 / 4);
  if (t > 1) return 0;
  t *= 2;
  return t >= 1 ? 0 * (t * (t * (t - 5) + 8) - 4) : t * t * ((0 + 2) * t - (0 + 3)) + 1;
}

/* The weight output i of an axis src -> dst (repeat) gives source texel j:
 * k((j' + 1/2 - c) / s) over the sum of the window, summed over the j'
 * that wrap to j; c = (i + 1/2) s, s = src / dst. */
static double axis_weight(double (*k)(double), int src, int dst, int i, int j) {
  const double sc = (double)src / dst, c = (i + 0.5) * sc;
  double sum = 0, at = 0;
  for (int jj = (int)floor(c - 4 * sc) - 1; jj <= (int)ceil(c + 4 * sc) + 1; jj++) {
    const double v = k((jj + 0.5 - c) / sc);
    sum += v;
    if (((jj % src) + src) % src == j) at += v;
  }
  return at / sum;
}

/* One filter against its formula: an impulse along an axis of 23 -> 11
 * (every output its own phase) and 24 -> 12 (2:1) through
 * tk_mip_downsample, then a chain of a 2D impulse: level 1 is the product
 * of the two axes' weights, and every level keeps the mean (repeat). */
static void filter_matches(tk_mip_filter f, double (*k)(double)) {
  const int sizes[2][2] = {{23, 11}, {24, 12}};
  for (int si = 0; si < 2; si++) {
    const int n = sizes[si][0], m = sizes[si][1];
    float imp[24] = {0}, out[12];
    imp[11] = 1;
    tk_image ri = {imp, n, 1, 1, TK_FORMAT_F32, TK_COLOR_DATA, TK_ALPHA_NONE, 0};
    tk_image ro = {out, m, 1, 1, TK_FORMAT_F32, TK_COLOR_DATA, TK_ALPHA_NONE, 0};
    CHECK_OK(tk_mip_downsample(NULL, &ri, f, TK_WRAP_REPEAT, TK_WRAP_REPEAT, &ro));
    for (int i = 0; i < m; i++)
      if (fabs(out[i] - axis_weight(k, n, m, i, 11)) > 1e-6) {
        fprintf(stderr, "  %s %d -> %d: output %d = %.8f, formula %.8f\n", tk_mip_filter_name(f), n, m, i, out[i],
                axis_weight(k, n, m, i, 11));
        CHECK(0);
      }
  }
  tk_image img = make(32, 32, 1, TK_FORMAT_F32, TK_COLOR_DATA, TK_ALPHA_NONE);
  memset(img.data, 0, 32 * 32 * sizeof(float));
  *fpx(&img, 13, 18) = 1024;
  tk_mip_opts o;
  tk_mip_opts_init(&o);
  o.filter = f;
  o.wrap_s = o.wrap_t = TK_WRAP_REPEAT;
  tk_mip_chain c;
  CHECK_OK(tk_mip_build(NULL, &img, &o, &c));
  for (int y = 0; y < 16; y++)
    for (int x = 0; x < 16; x++) {
      const double want = 1024 * axis_weight(k, 32, 16, x, 13) * axis_weight(k, 32, 16, y, 18);
      if (fabs(*fpx(&c.levels[1], x, y) - want) > 1e-4) {
        fprintf(stderr, "  %s chain level 1 (%d,%d) = %.6f, formula %.6f\n", tk_mip_filter_name(f), x, y,
                *fpx(&c.levels[1], x, y), want);
        CHECK(0);
        x = y = 16;
      }
    }
  for (int l = 1; l < c.num_levels; l++) {
    double s = 0;
    for (int y = 0; y < c.levels[l].height; y++)
      for (int x = 0; x < c.levels[l].width; x++) s += *fpx(&c.levels[l], x, y);
    CHECK_NEAR(s / ((double)c.levels[l].width * c.levels[l].height), 1.0, 1e-4);
  }
  /* the name goes both ways */
  tk_mip_filter back = TK_MIP_BOX;
  CHECK_OK(tk_mip_filter_parse(tk_mip_filter_name(f), &back));
  CHECK_INT(back, f);
  tk_mip_chain_free(NULL, &c);
  tk_image_free(NULL, &img);
}

TEST(filter_gaussian) { filter_matches(TK_MIP_GAUSSIAN, oiio_gaussian); }
TEST(filter_catmull_rom) { filter_matches(TK_MIP_CATMULL_ROM, oiio_catmull_rom); }
TEST(filter_blackman_harris) { filter_matches(TK_MIP_BLACKMAN_HARRIS, oiio_blackman_harris); }
TEST(filter_bspline) { filter_matches(TK_MIP_BSPLINE, oiio_bspline); }
TEST(filter_cubic) { filter_matches(TK_MIP_CUBIC, oiio_cubic); }

TEST(filter_names_as_oiio_spells_them) {
  static const char *const names[][2] = {{"gaussian", "gaussian"},      {"catmull-rom", "catmull-rom"},
                                         {"catrom", "catmull-rom"},     {"blackman-harris", "blackman-harris"},
                                         {"b-spline", "b-spline"},      {"bspline", "b-spline"},
                                         {"cubic", "cubic"},            {"lanczos", "lanczos3"}};
  for (size_t i = 0; i < sizeof names / sizeof names[0]; i++) {
    tk_mip_filter f = TK_MIP_BOX;
    CHECK_OK(tk_mip_filter_parse(names[i][0], &f));
    CHECK(!strcmp(tk_mip_filter_name(f), names[i][1]));
  }
  tk_mip_filter f;
  CHECK_INT(tk_mip_filter_parse("sharp-gaussian", &f), TK_ERR_UNSUPPORTED);
  CHECK(!strcmp(tk_mip_filter_name((tk_mip_filter)TK_MIP_FILTER_COUNT), "?"));
}

/* img rolled by (dx, dy) texels, periodically */
static tk_image rolled(const tk_image *src, int dx, int dy) {
  tk_image r = make(src->width, src->height, src->channels, TK_FORMAT_F32, src->colorspace, src->alpha);
  for (int y = 0; y < src->height; y++)
    for (int x = 0; x < src->width; x++)
      memcpy(fpx(&r, (x + dx) % src->width, (y + dy) % src->height), fpx(src, x, y), sizeof(float) * src->channels);
  return r;
}

static double max_diff_rolled(const tk_image *a, const tk_image *b, int dx, int dy) {
  double m = 0;
  for (int y = 0; y < a->height; y++)
    for (int x = 0; x < a->width; x++)
      for (int c = 0; c < a->channels; c++) {
        double d = fabs(fpx(a, x, y)[c] - fpx(b, (x + dx) % b->width, (y + dy) % b->height)[c]);
        if (d > m) m = d;
      }
  return m;
}

TEST(tileable_stays_tileable) {
  /* with repeat, filtering commutes with a circular shift: the chain of the
   * image shifted by 8 texels is the chain shifted by 8 / 2^k. An edge seam
   * (clamp) breaks that. */
  tk_image img = make(64, 32, 3, TK_FORMAT_F32, TK_COLOR_LINEAR, TK_ALPHA_NONE);
  for (int y = 0; y < 32; y++)
    for (int x = 0; x < 64; x++)
      for (int c = 0; c < 3; c++) fpx(&img, x, y)[c] = (float)((x * 7 + y * 13 + c * 5) % 23) / 23;
  tk_image sh = rolled(&img, 8, 8);
  for (int filter = 0; filter < TK_MIP_FILTER_COUNT; filter++) {
    if (filter == TK_MIP_MIN || filter == TK_MIP_MAX) continue;
    tk_mip_opts o;
    tk_mip_opts_init(&o);
    o.filter = (tk_mip_filter)filter;
    o.wrap_s = o.wrap_t = TK_WRAP_REPEAT;
    tk_mip_chain a, b;
    CHECK_OK(tk_mip_build(NULL, &img, &o, &a));
    CHECK_OK(tk_mip_build(NULL, &sh, &o, &b));
    for (int k = 1; k <= 3; k++) {
      double d = max_diff_rolled(&a.levels[k], &b.levels[k], 8 >> k, 8 >> k);
      if (d > 1e-5) fprintf(stderr, "  %s level %d differs by %g\n", tk_mip_filter_name(o.filter), k, d);
      CHECK(d <= 1e-5);
    }
    tk_mip_chain_free(NULL, &a);
    tk_mip_chain_free(NULL, &b);
    if (filter == TK_MIP_LANCZOS3) { /* the same with clamp does not commute */
      o.wrap_s = o.wrap_t = TK_WRAP_CLAMP;
      CHECK_OK(tk_mip_build(NULL, &img, &o, &a));
      CHECK_OK(tk_mip_build(NULL, &sh, &o, &b));
      CHECK(max_diff_rolled(&a.levels[2], &b.levels[2], 2, 2) > 1e-3);
      tk_mip_chain_free(NULL, &a);
      tk_mip_chain_free(NULL, &b);
    }
  }
  tk_image_free(NULL, &sh);
  tk_image_free(NULL, &img);
}

TEST(normal_map_unit_length) {
  /* normals of a bumpy surface, 8-bit encoded: every level decodes to unit
   * length within the 8-bit quantization; filtering without normal-map mode
   * shortens them */
  tk_image img = make(64, 64, 3, TK_FORMAT_U8, TK_COLOR_DATA, TK_ALPHA_NONE);
  for (int y = 0; y < 64; y++)
    for (int x = 0; x < 64; x++) {
      double gx = 1.5 * sin(x * 0.9), gy = 1.5 * cos(y * 1.3);
      double l = sqrt(gx * gx + gy * gy + 1);
      uint8_t *p = (uint8_t *)tk_image_row(&img, y) + x * 3;
      p[0] = (uint8_t)((-gx / l * 0.5 + 0.5) * 255 + 0.5);
      p[1] = (uint8_t)((-gy / l * 0.5 + 0.5) * 255 + 0.5);
      p[2] = (uint8_t)((1 / l * 0.5 + 0.5) * 255 + 0.5);
    }
  for (int mode = 0; mode < 2; mode++) {
    tk_mip_opts o;
    tk_mip_opts_init(&o);
    o.normal_map = mode;
    o.data = 1;
    o.filter = TK_MIP_KAISER;
    tk_mip_chain c;
    CHECK_OK(tk_mip_build(NULL, &img, &o, &c));
    double worst = 0;
    for (int k = 1; k < c.num_levels; k++)
      for (int y = 0; y < c.levels[k].height; y++)
        for (int x = 0; x < c.levels[k].width; x++) {
          const uint8_t *p = u8px(&c.levels[k], x, y);
          double n[3], l = 0;
          for (int i = 0; i < 3; i++) n[i] = p[i] / 127.5 - 1, l += n[i] * n[i];
          if (fabs(sqrt(l) - 1) > worst) worst = fabs(sqrt(l) - 1);
        }
    if (mode) {
      if (worst > 0.012) fprintf(stderr, "  normal map: length off by %g\n", worst);
      CHECK(worst <= 0.012);
    } else {
      CHECK(worst > 0.1); /* plain filtering shortens the normals */
    }
    tk_mip_chain_free(NULL, &c);
  }
  tk_image_free(NULL, &img);
  /* a normal map needs three channels */
  tk_image grey = make(4, 4, 1, TK_FORMAT_U8, TK_COLOR_DATA, TK_ALPHA_NONE);
  tk_mip_opts o;
  tk_mip_opts_init(&o);
  o.normal_map = 1;
  tk_mip_chain c;
  tk_ctx q;
  tk_ctx_init(&q);
  q.log = tk_log_discard;
  CHECK_STATUS(tk_mip_build(&q, &grey, &o, &c), TK_ERR_INVALID_ARG);
  tk_image_free(NULL, &grey);
}

static double coverage_u8(const tk_image *l, int thr) {
  int64_t n = 0;
  for (int y = 0; y < l->height; y++)
    for (int x = 0; x < l->width; x++) n += u8px(l, x, y)[3] > thr;
  return (double)n / ((double)l->width * l->height);
}

TEST(alpha_coverage) {
  /* foliage-like cut-out: thin blades whose coverage shrinks as they blur;
   * with alpha_coverage every level down to 16x16 keeps level 0's coverage
   * within 1% */
  tk_image img = make(256, 256, 4, TK_FORMAT_U8, TK_COLOR_SRGB, TK_ALPHA_STRAIGHT);
  for (int y = 0; y < 256; y++)
    for (int x = 0; x < 256; x++) {
      uint8_t *p = (uint8_t *)tk_image_row(&img, y) + x * 4;
      double blade = fabs(sin(x * 0.31 + 3 * sin(y * 0.05)));
      p[0] = 40, p[1] = 160, p[2] = 30;
      p[3] = blade > 0.8 ? 255 : (uint8_t)(blade * 120);
    }
  int thr = 127;
  double c0 = coverage_u8(&img, thr);
  for (int keep = 0; keep < 2; keep++) {
    tk_mip_opts o;
    tk_mip_opts_init(&o);
    o.alpha_coverage = keep ? (thr + 0.5f) / 255.0f : 0;
    tk_mip_chain c;
    CHECK_OK(tk_mip_build(NULL, &img, &o, &c));
    double worst = 0;
    for (int k = 1; k < c.num_levels && c.levels[k].width >= 16; k++) {
      double d = fabs(coverage_u8(&c.levels[k], thr) - c0);
      if (d > worst) worst = d;
    }
    if (keep) {
      if (worst > 0.01) fprintf(stderr, "  coverage off by %.3f (level 0 %.3f)\n", worst, c0);
      CHECK(worst <= 0.01);
      CHECK_NEAR(c.info.coverage, c0, 0.002);
    } else {
      CHECK(worst > 0.05); /* without it, the blades fade */
    }
    tk_mip_chain_free(NULL, &c);
  }
  tk_image_free(NULL, &img);
}

TEST(nonfinite_and_info) {
  tk_image img = make(4, 4, 4, TK_FORMAT_F32, TK_COLOR_LINEAR, TK_ALPHA_NONE);
  for (int i = 0; i < 64; i++) ((float *)img.data)[i] = 0.5f;
  ((float *)img.data)[5] = NAN;
  ((float *)img.data)[9] = INFINITY;
  tk_test_log log = {0};
  tk_ctx c = tk_test_ctx(&log);
  tk_mip_chain ch;
  CHECK_OK(tk_mip_build(&c, &img, NULL, &ch));
  CHECK_INT(ch.info.nonfinite, 2);
  CHECK(strstr(log.text, "2 NaN or infinite") != NULL);
  for (int k = 1; k < ch.num_levels; k++)
    for (int i = 0; i < ch.levels[k].width * ch.levels[k].height * 4; i++)
      CHECK(isfinite(((float *)ch.levels[k].data)[i]));
  CHECK(!ch.info.constant);
  tk_mip_chain_free(NULL, &ch);
  /* constant, opaque, monochrome; the average */
  for (int i = 0; i < 16; i++) {
    float *p = (float *)img.data + i * 4;
    p[0] = p[1] = p[2] = 0.25f, p[3] = 1.0f;
  }
  CHECK_OK(tk_mip_build(&c, &img, NULL, &ch));
  CHECK(ch.info.constant && ch.info.monochrome);
  CHECK_NEAR(ch.info.average[0], 0.25, 1e-7);
  tk_mip_chain_free(NULL, &ch);
  tk_image_free(NULL, &img);
  tk_image ga = make(2, 1, 2, TK_FORMAT_U8, TK_COLOR_SRGB, TK_ALPHA_STRAIGHT);
  uint8_t *g = ga.data;
  g[0] = 255, g[1] = 255, g[2] = 0, g[3] = 0;
  CHECK_OK(tk_mip_build(&c, &ga, NULL, &ch));
  CHECK(!ch.info.opaque);
  CHECK_NEAR(ch.info.average[3], 0.5, 1e-6);
  CHECK_NEAR(ch.info.average[0], 1.0, 1e-6); /* alpha-weighted: the transparent texel counts nothing */
  CHECK_NEAR(ch.info.average[2], 1.0, 1e-6);
  tk_mip_chain_free(NULL, &ch);
  tk_image_free(NULL, &ga);
}


/* 1 when two chains hold the same levels, byte for byte, and the same info. */
static int same_chain_bytes(const tk_mip_chain *a, const tk_mip_chain *b) {
  int same = a->num_levels == b->num_levels && !memcmp(&a->info, &b->info, sizeof a->info);
  for (int k = 0; same && k < a->num_levels; k++)
    same = a->levels[k].width == b->levels[k].width && a->levels[k].height == b->levels[k].height &&
           a->levels[k].format == b->levels[k].format &&
           !memcmp(a->levels[k].data, b->levels[k].data, tk_image_row_bytes(&a->levels[k]) * a->levels[k].height);
  return same;
}

/* The lowest colour value and the highest alpha of levels 1..3 (float,
 * 4 channels). */
static void colour_min_alpha_max(const tk_mip_chain *c, float *cmin, float *amax) {
  *cmin = INFINITY, *amax = -INFINITY;
  for (int k = 1; k <= 3 && k < c->num_levels; k++)
    for (int y = 0; y < c->levels[k].height; y++)
      for (int x = 0; x < c->levels[k].width; x++) {
        const float *p = fpx(&c->levels[k], x, y);
        for (int ch = 0; ch < 3; ch++) *cmin = fminf(*cmin, p[ch]);
        *amax = fmaxf(*amax, p[3]);
      }
}

TEST(negative_lobes_clamped) {
  /* sharp edges: red 1 | 0 across x (a kernel with negative lobes
   * undershoots below 0 beside the edge), alpha 0.25 | 1 across y (and
   * overshoots above 1). Colour maps are clamped at every level, colour to
   * >= 0 and alpha to <= 1; data maps keep the lobes of the kernels that
   * have them (Kaiser, Lanczos-3, Mitchell, Catmull-Rom), which shows the
   * pattern makes them; the non-negative kernels make none. */
  tk_image img = make(64, 64, 4, TK_FORMAT_F32, TK_COLOR_LINEAR, TK_ALPHA_STRAIGHT);
  for (int y = 0; y < 64; y++)
    for (int x = 0; x < 64; x++) {
      float *p = fpx(&img, x, y);
      p[0] = x < 29 ? 1.0f : 0.0f, p[1] = p[2] = 0.5f, p[3] = y < 35 ? 0.25f : 1.0f;
    }
  for (int f = 0; f < TK_MIP_FILTER_COUNT; f++) {
    const int lobes = f == TK_MIP_KAISER || f == TK_MIP_LANCZOS3 || f == TK_MIP_MITCHELL || f == TK_MIP_CATMULL_ROM;
    for (int data = 0; data < 2; data++) {
      tk_mip_opts o;
      tk_mip_opts_init(&o);
      o.filter = (tk_mip_filter)f, o.premultiplied = 1, o.data = data;
      tk_mip_chain c;
      CHECK_OK(tk_mip_build(NULL, &img, &o, &c));
      float cmin, amax;
      colour_min_alpha_max(&c, &cmin, &amax);
      const int in_range = cmin >= 0.0f && amax <= 1.0f;
      if (data && lobes ? !(cmin < -1e-4f && amax > 1 + 1e-4f) : !in_range) {
        fprintf(stderr, "  %s, data %d: colour min %g, alpha max %g\n", tk_mip_filter_name(o.filter), data,
                (double)cmin, (double)amax);
        CHECK(0);
      }
      tk_mip_chain_free(NULL, &c);
    }
  }
  tk_image_free(NULL, &img);
}

TEST(from_level0_filters_level0) {
  /* opts.from_level0: level k is level 0 filtered to its size in one step
   * (tk_mip_downsample), which for a kernel wider than the box differs from
   * filtering the level above */
  tk_image img = make(128, 96, 1, TK_FORMAT_F32, TK_COLOR_DATA, TK_ALPHA_NONE);
  for (int y = 0; y < 96; y++)
    for (int x = 0; x < 128; x++) *fpx(&img, x, y) = (float)(((x * 37 + y * 91) * 2654435761u) >> 24) / 255;
  tk_mip_opts o;
  tk_mip_opts_init(&o);
  o.filter = TK_MIP_TRIANGLE;
  tk_mip_chain above, from0;
  CHECK_OK(tk_mip_build(NULL, &img, &o, &above));
  o.from_level0 = 1;
  CHECK_OK(tk_mip_build(NULL, &img, &o, &from0));
  for (int k = 1; k <= 3; k++) {
    const tk_image *l = &from0.levels[k];
    tk_image want;
    CHECK_OK(tk_image_alloc(NULL, l->width, l->height, 1, TK_FORMAT_F32, &want));
    want.colorspace = TK_COLOR_DATA;
    CHECK_OK(tk_mip_downsample(NULL, &img, o.filter, o.wrap_s, o.wrap_t, &want));
    const size_t bytes = (size_t)l->width * l->height * sizeof(float);
    if (memcmp(want.data, l->data, bytes)) fprintf(stderr, "  level %d is not level 0 filtered\n", k);
    CHECK(!memcmp(want.data, l->data, bytes));
    if (k >= 2) CHECK(memcmp(above.levels[k].data, l->data, bytes) != 0);
    tk_image_free(NULL, &want);
  }
  tk_mip_chain_free(NULL, &above);
  tk_mip_chain_free(NULL, &from0);
  tk_image_free(NULL, &img);
}

TEST(untagged_inputs_take_the_documented_space) {
  /* colorspace UNKNOWN: 8 and 16 bits are sRGB (level 1 of a black / white
   * checkerboard is the sRGB code of linear 0.5, and tagged sRGB), float is
   * linear (0.5) */
  const tk_format formats[] = {TK_FORMAT_U8, TK_FORMAT_U16, TK_FORMAT_F32};
  for (int fi = 0; fi < 3; fi++) {
    const tk_format f = formats[fi];
    tk_image img = make(16, 16, 3, f, TK_COLOR_UNKNOWN, TK_ALPHA_NONE);
    for (int y = 0; y < 16; y++)
      for (int x = 0; x < 16 * 3; x++) {
        const int on = ((x / 3 + y) & 1);
        void *row = tk_image_row(&img, y);
        if (f == TK_FORMAT_U8) ((uint8_t *)row)[x] = on ? 255 : 0;
        else if (f == TK_FORMAT_U16) ((uint16_t *)row)[x] = on ? 65535 : 0;
        else ((float *)row)[x] = on ? 1.0f : 0.0f;
      }
    tk_mip_chain c;
    CHECK_OK(tk_mip_build(NULL, &img, NULL, &c));
    const void *l1 = c.levels[1].data;
    const double half_srgb = tk_linear_to_srgb(0.5f);
    if (f == TK_FORMAT_U8) CHECK_INT(((const uint8_t *)l1)[4], (int)(half_srgb * 255 + 0.5));
    else if (f == TK_FORMAT_U16) CHECK_INT(((const uint16_t *)l1)[4], (int)(half_srgb * 65535 + 0.5));
    else CHECK_NEAR(((const float *)l1)[4], 0.5, 1e-7);
    CHECK_INT(c.levels[1].colorspace, f == TK_FORMAT_F32 ? TK_COLOR_LINEAR : TK_COLOR_SRGB);
    tk_mip_chain_free(NULL, &c);
    tk_image_free(NULL, &img);
  }
}

TEST(average_is_level0s_mean) {
  /* info.average is the mean of level 0 (colour weighted by alpha, in
   * linear light), not the 1x1 level: under MAX the 1x1 level is the
   * largest value */
  tk_image img = make(8, 4, 4, TK_FORMAT_F32, TK_COLOR_LINEAR, TK_ALPHA_STRAIGHT);
  double sum_ca = 0, sum_a = 0;
  for (int y = 0; y < 4; y++)
    for (int x = 0; x < 8; x++) {
      float *p = fpx(&img, x, y);
      p[0] = p[1] = p[2] = (float)(x + y) / 10, p[3] = (float)(1 + x) / 8;
      sum_ca += (double)p[0] * p[3], sum_a += p[3];
    }
  tk_mip_opts o;
  tk_mip_opts_init(&o);
  o.filter = TK_MIP_MAX;
  tk_mip_chain c;
  CHECK_OK(tk_mip_build(NULL, &img, &o, &c));
  CHECK_NEAR(c.info.average[0], sum_ca / sum_a, 1e-6);
  CHECK_NEAR(c.info.average[3], sum_a / 32, 1e-6);
  CHECK(fabsf(fpx(&c.levels[c.num_levels - 1], 0, 0)[3] - c.info.average[3]) > 0.1f);
  tk_mip_chain_free(NULL, &c);
  tk_image_free(NULL, &img);
}

/* How many NaN values a level holds (float or half). */
static size_t nans_in(const tk_image *l) {
  size_t n = 0, nv = (size_t)l->width * l->channels;
  for (int y = 0; y < l->height; y++)
    for (size_t i = 0; i < nv; i++)
      n += l->format == TK_FORMAT_F32 ? isnan(((const float *)tk_image_row(l, y))[i])
                                      : isnan(tk_half_to_float(((const uint16_t *)tk_image_row(l, y))[i]));
  return n;
}

TEST(nan_fixed_in_every_level) {
  /* R all NaN (as an EXR users sent), G B A constant: fixed (the default),
   * no level holds a NaN, level 0 included, borrowed or not, float or half;
   * the input is left as it was, and the image is not called constant. With
   * keep_nonfinite every level keeps them. */
  tk_image img = make(64, 32, 4, TK_FORMAT_F32, TK_COLOR_LINEAR, TK_ALPHA_STRAIGHT);
  for (int y = 0; y < 32; y++)
    for (int x = 0; x < 64; x++) {
      float *p = fpx(&img, x, y);
      p[0] = NAN, p[1] = 0.25f, p[2] = 0.5f, p[3] = 1;
    }
  for (int keep = 0; keep < 2; keep++)
    for (int borrow = 0; borrow < 2; borrow++)
      for (int half = 0; half < 2; half++) {
        tk_mip_opts o;
        tk_mip_opts_init(&o);
        o.keep_nonfinite = keep, o.borrow_level0 = borrow, o.format = half ? TK_FORMAT_F16 : TK_FORMAT_NONE;
        tk_test_log log = {0};
        tk_ctx ctx = tk_test_ctx(&log);
        tk_mip_chain c;
        CHECK_OK(tk_mip_build(&ctx, &img, &o, &c));
        CHECK_INT(c.info.nonfinite, 64 * 32);
        CHECK(!c.info.constant);
        CHECK_INT(c.level0_borrowed, borrow && keep && !half);
        for (int k = 0; k < c.num_levels; k++) {
          const size_t n = nans_in(&c.levels[k]), want = keep ? (size_t)c.levels[k].width * c.levels[k].height : 0;
          if (n != want)
            fprintf(stderr, "  keep %d borrow %d half %d: level %d holds %zu NaNs\n", keep, borrow, half, k, n);
          CHECK(n == want);
        }
        CHECK(keep || strstr(log.text, "2048 NaN or infinite values set to 0"));
        tk_mip_chain_free(NULL, &c);
        CHECK_INT(nans_in(&img), 64 * 32); /* the input untouched */
      }
  tk_image_free(NULL, &img);
}

TEST(nan_fixed_from_3x3_neighbours) {
  /* maketx --fixnan box3: v = x + 10 y + 100 c (5x4, 2 channels), then in
   * channel 0 a NaN at the corner (0,0): the mean of (1,0), (0,1), (1,1) =
   * 22/3; a NaN at (2,1) beside an Inf at (3,1): the 9 texels around (2,1)
   * sum to 108, less the two = 83/7; the Inf: 3x3 around (3,1) with (2,1)
   * left out: (9 * 13 - 13 - 12) / 7 = 92/7 (neighbours read from the
   * input). Channel 1 keeps its values. A texel with no finite neighbour
   * becomes 0. The chain is the chain of the fixed image, every level. */
  for (int half = 0; half < 2; half++) {
    const tk_format fmt = half ? TK_FORMAT_F16 : TK_FORMAT_F32;
    tk_image img = make(5, 4, 2, TK_FORMAT_F32, TK_COLOR_DATA, TK_ALPHA_NONE), want;
    for (int y = 0; y < 4; y++)
      for (int x = 0; x < 5; x++)
        for (int c = 0; c < 2; c++) fpx(&img, x, y)[c] = (float)(x + 10 * y + 100 * c);
    CHECK_OK(tk_image_convert_new(NULL, &img, TK_FORMAT_F32, 2, TK_COLOR_DATA, TK_ALPHA_NONE, &want));
    fpx(&img, 0, 0)[0] = NAN, fpx(&img, 2, 1)[0] = NAN, fpx(&img, 3, 1)[0] = INFINITY;
    fpx(&want, 0, 0)[0] = 22.0f / 3, fpx(&want, 2, 1)[0] = 83.0f / 7, fpx(&want, 3, 1)[0] = 92.0f / 7;
    tk_image in, want_s;
    CHECK_OK(tk_image_convert_new(NULL, &img, fmt, 2, TK_COLOR_DATA, TK_ALPHA_NONE, &in));
    CHECK_OK(tk_image_convert_new(NULL, &want, fmt, 2, TK_COLOR_DATA, TK_ALPHA_NONE, &want_s));
    for (int borrow = 0; borrow < 2; borrow++) {
      tk_mip_opts o;
      tk_mip_opts_init(&o);
      o.nonfinite_box3 = 1, o.borrow_level0 = borrow;
      tk_test_log log = {0};
      tk_ctx ctx = tk_test_ctx(&log);
      tk_mip_chain c, ref;
      CHECK_OK(tk_mip_build(&ctx, &in, &o, &c));
      CHECK_INT(c.info.nonfinite, 3);
      CHECK_INT(c.level0_borrowed, 0);
      CHECK(strstr(log.text, "3 NaN or infinite values set to the mean of their finite 3x3 neighbours") != NULL);
      o.nonfinite_box3 = 0;
      CHECK_OK(tk_mip_build(NULL, &want_s, &o, &ref));
      ref.info.nonfinite = 3; /* the info but for the count is the fixed image's */
      if (!same_chain_bytes(&c, &ref)) {
        fprintf(stderr, "  half %d borrow %d: not the chain of the hand-fixed image\n", half, borrow);
        CHECK(0);
      }
      tk_mip_chain_free(NULL, &c);
      tk_mip_chain_free(NULL, &ref);
    }
    tk_image_free(NULL, &img);
    tk_image_free(NULL, &want);
    tk_image_free(NULL, &in);
    tk_image_free(NULL, &want_s);
  }
  /* no finite neighbour: 0 */
  float all[9];
  for (int i = 0; i < 9; i++) all[i] = NAN;
  tk_image nan3 = {all, 3, 3, 1, TK_FORMAT_F32, TK_COLOR_DATA, TK_ALPHA_NONE, 0};
  tk_mip_opts o;
  tk_mip_opts_init(&o);
  o.nonfinite_box3 = 1;
  tk_ctx quiet;
  tk_ctx_init(&quiet);
  quiet.log = tk_log_discard;
  tk_mip_chain c;
  CHECK_OK(tk_mip_build(&quiet, &nan3, &o, &c));
  CHECK(*fpx(&c.levels[0], 1, 1) == 0 && *fpx(&c.levels[0], 0, 2) == 0);
  CHECK(isnan(all[4])); /* the input untouched */
  tk_mip_chain_free(NULL, &c);
  /* not with keep_nonfinite */
  o.keep_nonfinite = 1;
  CHECK_STATUS(tk_mip_build(&quiet, &nan3, &o, &c), TK_ERR_INVALID_ARG);
}

TEST(resize_up_to_powers_of_two) {
  /* maketx --resize: 3x5 becomes 4x8. Through the triangle (bilinear in
   * input texels, clamp) a ramp v = x + 10 y stays a ramp: output i of an
   * axis of n -> m sits at u = (i + 1/2) n / m - 1/2 input texels, and its
   * value is u clamped to [0, n - 1]. A side already a power of two stays
   * (4x4: the chain without resizing, byte for byte); 8-bit sRGB colour is
   * resized in linear light like the levels (a 1 | 0 | 1 row: level 0's
   * texel 1 at u = 0.625 is 0.375 linear = 165, not the 96 of code values). */
  tk_image img = make(3, 5, 1, TK_FORMAT_F32, TK_COLOR_DATA, TK_ALPHA_NONE);
  for (int y = 0; y < 5; y++)
    for (int x = 0; x < 3; x++) *fpx(&img, x, y) = (float)(x + 10 * y);
  tk_mip_opts o;
  tk_mip_opts_init(&o);
  o.resize_pow2 = 1, o.filter = TK_MIP_TRIANGLE;
  tk_mip_chain c;
  CHECK_OK(tk_mip_build(NULL, &img, &o, &c));
  CHECK_INT(c.levels[0].width, 4);
  CHECK_INT(c.levels[0].height, 8);
  CHECK_INT(c.num_levels, 4);
  for (int y = 0; y < 8; y++)
    for (int x = 0; x < 4; x++) {
      const double ux = fmin(fmax((x + 0.5) * 3 / 4 - 0.5, 0), 2), uy = fmin(fmax((y + 0.5) * 5 / 8 - 0.5, 0), 4);
      CHECK_NEAR(*fpx(&c.levels[0], x, y), ux + 10 * uy, 1e-5);
    }
  tk_mip_chain_free(NULL, &c);
  tk_image_free(NULL, &img);
  tk_image sq = make(4, 4, 3, TK_FORMAT_U8, TK_COLOR_SRGB, TK_ALPHA_NONE);
  for (int i = 0; i < 48; i++) ((uint8_t *)sq.data)[i] = (uint8_t)(i * 37);
  tk_mip_chain a, b;
  CHECK_OK(tk_mip_build(NULL, &sq, &o, &a));
  o.resize_pow2 = 0;
  CHECK_OK(tk_mip_build(NULL, &sq, &o, &b));
  CHECK(same_chain_bytes(&a, &b));
  tk_mip_chain_free(NULL, &a);
  tk_mip_chain_free(NULL, &b);
  tk_image_free(NULL, &sq);
  uint8_t row[3] = {255, 0, 255};
  tk_image r = {row, 3, 1, 1, TK_FORMAT_U8, TK_COLOR_SRGB, TK_ALPHA_NONE, 0};
  o.resize_pow2 = 1;
  CHECK_OK(tk_mip_build(NULL, &r, &o, &c));
  CHECK_INT(c.levels[0].width, 4);
  CHECK_INT(u8px(&c.levels[0], 1, 0)[0], 165);
  CHECK_INT(u8px(&c.levels[0], 2, 0)[0], 165); /* u = 1.375: the mirror image */
  CHECK_INT(u8px(&c.levels[0], 0, 0)[0], 255);
  tk_mip_chain_free(NULL, &c);
}

TEST(zero_options_are_the_defaults) {
  /* a zero-initialised struct, NULL and tk_mip_opts_init give the same
   * chain; size says which fields the caller knows: a struct whose size ends
   * before `format` is read without it */
  tk_image img = make(40, 24, 4, TK_FORMAT_F32, TK_COLOR_LINEAR, TK_ALPHA_STRAIGHT);
  for (size_t i = 0; i < (size_t)40 * 24 * 4; i++) ((float *)img.data)[i] = (float)((i * 2654435761u) >> 24) / 255;
  ((float *)img.data)[9] = NAN;
  tk_mip_opts zero, init;
  memset(&zero, 0, sizeof zero);
  tk_mip_opts_init(&init);
  CHECK_INT(init.size, sizeof(tk_mip_opts));
  tk_ctx quiet;
  tk_ctx_init(&quiet);
  quiet.log = tk_log_discard;
  tk_mip_chain a, b, c;
  CHECK_OK(tk_mip_build(&quiet, &img, &zero, &a));
  CHECK_OK(tk_mip_build(&quiet, &img, &init, &b));
  CHECK_OK(tk_mip_build(&quiet, &img, NULL, &c));
  CHECK(same_chain_bytes(&a, &b));
  CHECK(same_chain_bytes(&a, &c));
  CHECK_INT(nans_in(&a.levels[0]) + nans_in(&a.levels[1]), 0); /* zero means fixed */
  tk_mip_chain_free(NULL, &a);
  tk_mip_chain_free(NULL, &b);
  tk_mip_chain_free(NULL, &c);
  init.format = TK_FORMAT_F16;
  init.size = (uint32_t)offsetof(tk_mip_opts, format);
  CHECK_OK(tk_mip_build(&quiet, &img, &init, &a));
  CHECK_INT(a.levels[1].format, TK_FORMAT_F32);
  tk_mip_chain_free(NULL, &a);
  tk_image_free(NULL, &img);
}

TEST(bad_options_named) {
  /* every option out of its range is refused, and the message names it */
  tk_image img = make(8, 8, 4, TK_FORMAT_U8, TK_COLOR_SRGB, TK_ALPHA_STRAIGHT);
  memset(img.data, 200, 8 * 8 * 4);
  const char *names[] = {"filter", "wrap_s",    "wrap_t",    "colorspace",  "alpha_coverage", "alpha_coverage",
                         "max_levels", "min_size", "format", "data",        "normal_map",     "from_level0",
                         "keep_nonfinite", "borrow_level0", "premultiplied", "nonfinite_box3"};
  for (int i = 0; i < 16; i++) {
    tk_mip_opts o;
    tk_mip_opts_init(&o);
    switch (i) {
    case 0: o.filter = (tk_mip_filter)TK_MIP_FILTER_COUNT; break;
    case 1: o.wrap_s = (tk_wrap)3; break;
    case 2: o.wrap_t = (tk_wrap)-1; break;
    case 3: o.colorspace = (tk_colorspace)5; break;
    case 4: o.alpha_coverage = 1; break;
    case 5: o.alpha_coverage = NAN; break;
    case 6: o.max_levels = -1; break;
    case 7: o.min_size = -2; break;
    case 8: o.format = (tk_format)5; break;
    case 9: o.data = 2; break;
    case 10: o.normal_map = -1; break;
    case 11: o.from_level0 = 7; break;
    case 12: o.keep_nonfinite = 2; break;
    case 13: o.borrow_level0 = 3; break;
    case 14: o.premultiplied = 4; break;
    default: o.nonfinite_box3 = 2; break;
    }
    tk_test_log log = {0};
    tk_ctx ctx = tk_test_ctx(&log);
    tk_mip_chain c;
    CHECK_STATUS(tk_mip_build(&ctx, &img, &o, &c), TK_ERR_INVALID_ARG);
    char want[64];
    snprintf(want, sizeof want, "mip: opts.%s ", names[i]);
    if (!strstr(log.text, want)) fprintf(stderr, "  %s: the message was \"%s\"\n", names[i], log.text);
    CHECK(strstr(log.text, want) != NULL);
  }
  /* tk_mip_downsample checks its enums too */
  float a[16] = {0}, b[4];
  tk_image s = {a, 4, 4, 1, TK_FORMAT_F32, TK_COLOR_DATA, TK_ALPHA_NONE, 0};
  tk_image d = {b, 2, 2, 1, TK_FORMAT_F32, TK_COLOR_DATA, TK_ALPHA_NONE, 0};
  tk_test_log log = {0};
  tk_ctx ctx = tk_test_ctx(&log);
  CHECK_STATUS(tk_mip_downsample(&ctx, &s, TK_MIP_BOX, (tk_wrap)4, TK_WRAP_CLAMP, &d), TK_ERR_INVALID_ARG);
  CHECK(strstr(log.text, "wrap_s 4 is not a wrap mode") != NULL);
  tk_image_free(NULL, &img);
}

TEST(thin_images_filter_along_their_long_side) {
  /* a 1 x n column and its n x 1 transpose (same filter, same wrap both
   * ways) give the same values at every level: an axis of 1 is copied, the
   * other filtered alone, whichever it is; 3 threads, n above the one-thread
   * size */
  const int32_t n = 65536; /* the largest side allowed, and the one-thread size */
  tk_image col = make(1, n, 2, TK_FORMAT_F32, TK_COLOR_LINEAR, TK_ALPHA_STRAIGHT);
  tk_image row = make(n, 1, 2, TK_FORMAT_F32, TK_COLOR_LINEAR, TK_ALPHA_STRAIGHT);
  for (int32_t i = 0; i < n; i++) {
    const float v = (float)((i * 2654435761u) >> 24) / 255, a = (float)(i % 5) / 4;
    fpx(&col, 0, i)[0] = fpx(&row, i, 0)[0] = v;
    fpx(&col, 0, i)[1] = fpx(&row, i, 0)[1] = a;
  }
  tk_ctx three;
  tk_ctx_init(&three);
  three.threads = 3;
  for (int f = 0; f <= TK_MIP_MAX; f += 3) { /* box, lanczos3, max */
    tk_mip_opts o;
    tk_mip_opts_init(&o);
    o.filter = (tk_mip_filter)f, o.wrap_s = o.wrap_t = TK_WRAP_MIRROR;
    tk_mip_chain a, b;
    CHECK_OK(tk_mip_build(&three, &col, &o, &a));
    CHECK_OK(tk_mip_build(&three, &row, &o, &b));
    CHECK_INT(a.num_levels, b.num_levels);
    for (int k = 1; k < a.num_levels && k < b.num_levels; k++) {
      const size_t bytes = (size_t)a.levels[k].height * 2 * sizeof(float);
      CHECK_INT(a.levels[k].width, 1);
      CHECK_INT(a.levels[k].height, b.levels[k].width);
      if (memcmp(a.levels[k].data, b.levels[k].data, bytes)) {
        fprintf(stderr, "  %s level %d: the column and the row differ\n", tk_mip_filter_name(o.filter), k);
        CHECK(0);
        break;
      }
    }
    tk_mip_chain_free(NULL, &a);
    tk_mip_chain_free(NULL, &b);
  }
  tk_image_free(NULL, &col);
  tk_image_free(NULL, &row);
}

TEST(same_bytes_on_1_and_3_threads) {
  /* Images above the 65,536 texels below which a level is made on one
   * thread, and 3 threads asked for explicitly, so that every engine splits
   * its rows: the fused box (sides divisible by 4), the two streamed levels
   * (any other filter), the one-level engine (from_level0, alpha coverage),
   * in float (a one-ulp difference shows) and in 8 bits. */
  const struct {
    int32_t w, h;
    tk_format f;
    tk_mip_filter filter;
    int from_level0;
    float coverage;
  } cases[] = {
      {388, 260, TK_FORMAT_F32, TK_MIP_BOX, 0, 0},      {389, 261, TK_FORMAT_F32, TK_MIP_LANCZOS3, 0, 0},
      {389, 261, TK_FORMAT_F32, TK_MIP_BOX, 0, 0},      {388, 260, TK_FORMAT_F32, TK_MIP_TRIANGLE, 1, 0},
      {301, 260, TK_FORMAT_U8, TK_MIP_KAISER, 0, 0.5f}, {388, 260, TK_FORMAT_U8, TK_MIP_BOX, 0, 0},
  };
  for (size_t ci = 0; ci < sizeof cases / sizeof cases[0]; ci++) {
    const int32_t w = cases[ci].w, h = cases[ci].h;
    CHECK(w * h > 65536);
    tk_image img = make(w, h, 4, cases[ci].f, cases[ci].f == TK_FORMAT_U8 ? TK_COLOR_SRGB : TK_COLOR_LINEAR,
                        TK_ALPHA_STRAIGHT);
    for (size_t i = 0; i < (size_t)w * h * 4; i++) {
      const uint32_t r = (uint32_t)(i * 2654435761u);
      if (cases[ci].f == TK_FORMAT_U8) ((uint8_t *)img.data)[i] = (uint8_t)(r >> 24);
      else ((float *)img.data)[i] = (float)(r >> 8) / 16777216.0f * 1.2f - 0.1f;
    }
    tk_mip_opts o;
    tk_mip_opts_init(&o);
    o.filter = cases[ci].filter, o.from_level0 = cases[ci].from_level0, o.alpha_coverage = cases[ci].coverage;
    tk_ctx one, three;
    tk_ctx_init(&one);
    tk_ctx_init(&three);
    one.threads = 1;
    three.threads = 3;
    tk_mip_chain a, b;
    CHECK_OK(tk_mip_build(&one, &img, &o, &a));
    CHECK_OK(tk_mip_build(&three, &img, &o, &b));
    if (!same_chain_bytes(&a, &b)) {
      fprintf(stderr, "  %dx%d %s %s%s: 1 and 3 threads differ\n", w, h, tk_format_name(cases[ci].f),
              tk_mip_filter_name(o.filter), o.from_level0 ? ", from level 0" : "");
      CHECK(0);
    }
    tk_mip_chain_free(NULL, &a);
    tk_mip_chain_free(NULL, &b);
    tk_image_free(NULL, &img);
  }
  /* conversions split rows across threads: the same bytes too */
  tk_ctx one, two;
  tk_ctx_init(&one);
  tk_ctx_init(&two);
  one.threads = 1;
  two.threads = 3;
  uint8_t *p;
  tk_image big = make(1024, 1100, 4, TK_FORMAT_U8, TK_COLOR_SRGB, TK_ALPHA_STRAIGHT), f1, f2;
  p = big.data;
  for (int i = 0; i < 1024 * 1100 * 4; i++) p[i] = (uint8_t)((i * 2654435761u) >> 24);
  CHECK_OK(tk_image_convert_new(&one, &big, TK_FORMAT_F32, 4, TK_COLOR_ACESCG, TK_ALPHA_PREMULTIPLIED, &f1));
  CHECK_OK(tk_image_convert_new(&two, &big, TK_FORMAT_F32, 4, TK_COLOR_ACESCG, TK_ALPHA_PREMULTIPLIED, &f2));
  CHECK(!memcmp(f1.data, f2.data, 1024 * 1100 * 16));
  tk_image_free(NULL, &f2);
  CHECK_OK(tk_image_convert_new(&two, &f1, TK_FORMAT_U8, 4, TK_COLOR_SRGB, TK_ALPHA_STRAIGHT, &f2));
  tk_image back;
  CHECK_OK(tk_image_convert_new(&one, &f1, TK_FORMAT_U8, 4, TK_COLOR_SRGB, TK_ALPHA_STRAIGHT, &back));
  CHECK(!memcmp(back.data, f2.data, 1024 * 1100 * 4));
  tk_image_free(NULL, &back);
  tk_image_free(NULL, &f1);
  tk_image_free(NULL, &f2);
  tk_image_free(NULL, &big);
}

/* Every chain and conversion gives the same bytes with the AVX2 loops and
 * without: formats, channel counts, alpha, odd sizes, every filter and wrap,
 * and float inputs with NaN, infinities, negatives and values above 1. */
static int same_chains_at(const tk_image *img, const tk_mip_opts *o, int level) {
  tk_mip_chain a, b;
  int was = tk__simd_set(level);
  tk_status s1 = tk_mip_build(NULL, img, o, &a);
  tk__simd_set(0);
  tk_status s2 = tk_mip_build(NULL, img, o, &b);
  tk__simd_set(was);
  if (s1 || s2) return 0;
  const int same = same_chain_bytes(&a, &b);
  tk_mip_chain_free(NULL, &a);
  tk_mip_chain_free(NULL, &b);
  if (!same) fprintf(stderr, "  SIMD level %d differs from the baseline\n", level);
  return same;
}

/* AVX2, and AVX-512 where the processor has it, each against the baseline. */
static int same_chains(const tk_image *img, const tk_mip_opts *o) {
  int was = tk__simd_set(2), top = tk__simd_level(), same = 1;
  tk__simd_set(was);
  for (int level = 1; level <= top; level++) same &= same_chains_at(img, o, level);
  return same;
}

TEST(fused_box_matches_general_path) {
  /* even-sized chains take a fused 2:1 box path from the bytes;
   * it must give the bytes of the general one: the image in the working
   * form (float, linear, premultiplied), tk_mip_downsample, encoded back */
  tk_image img = make(64, 38, 4, TK_FORMAT_U8, TK_COLOR_SRGB, TK_ALPHA_STRAIGHT);
  uint8_t *p = img.data;
  for (int i = 0; i < 64 * 38 * 4; i++) p[i] = (uint8_t)((i * 2654435761u) >> 24);
  tk_mip_chain ch;
  CHECK_OK(tk_mip_build(NULL, &img, NULL, &ch));
  tk_image work, half, enc;
  CHECK_OK(tk_image_convert_new(NULL, &img, TK_FORMAT_F32, 4, TK_COLOR_LINEAR, TK_ALPHA_PREMULTIPLIED, &work));
  CHECK_OK(tk_image_alloc(NULL, 32, 19, 4, TK_FORMAT_F32, &half));
  half.colorspace = TK_COLOR_LINEAR, half.alpha = TK_ALPHA_PREMULTIPLIED;
  CHECK_OK(tk_mip_downsample(NULL, &work, TK_MIP_BOX, TK_WRAP_CLAMP, TK_WRAP_CLAMP, &half));
  CHECK_OK(tk_image_convert_new(NULL, &half, TK_FORMAT_U8, 4, TK_COLOR_SRGB, TK_ALPHA_STRAIGHT, &enc));
  CHECK(!memcmp(enc.data, ch.levels[1].data, 32 * 19 * 4));
  tk_image_free(NULL, &enc);
  /* levels 1 and 2 are made together when the sides divide by 4, for
   * every channel count */
  for (int nc = 1; nc <= 4; nc++) {
    tk_image img2 = make(64, 40, nc, TK_FORMAT_U8, TK_COLOR_SRGB, nc % 2 ? TK_ALPHA_NONE : TK_ALPHA_STRAIGHT);
    uint8_t *q = img2.data;
    for (int i = 0; i < 64 * 40 * nc; i++) q[i] = (uint8_t)((i * 2654435761u) >> 24);
    tk_mip_chain ch2;
    CHECK_OK(tk_mip_build(NULL, &img2, NULL, &ch2));
    tk_alpha wa = img2.alpha ? TK_ALPHA_PREMULTIPLIED : TK_ALPHA_NONE;
    tk_image w0, w1, w2, e1, e2;
    CHECK_OK(tk_image_convert_new(NULL, &img2, TK_FORMAT_F32, nc, TK_COLOR_LINEAR, wa, &w0));
    CHECK_OK(tk_image_alloc(NULL, 32, 20, nc, TK_FORMAT_F32, &w1));
    CHECK_OK(tk_image_alloc(NULL, 16, 10, nc, TK_FORMAT_F32, &w2));
    w1.colorspace = w2.colorspace = TK_COLOR_LINEAR, w1.alpha = w2.alpha = wa;
    CHECK_OK(tk_mip_downsample(NULL, &w0, TK_MIP_BOX, TK_WRAP_CLAMP, TK_WRAP_CLAMP, &w1));
    CHECK_OK(tk_mip_downsample(NULL, &w1, TK_MIP_BOX, TK_WRAP_CLAMP, TK_WRAP_CLAMP, &w2));
    CHECK_OK(tk_image_convert_new(NULL, &w1, TK_FORMAT_U8, nc, TK_COLOR_SRGB, img2.alpha, &e1));
    CHECK_OK(tk_image_convert_new(NULL, &w2, TK_FORMAT_U8, nc, TK_COLOR_SRGB, img2.alpha, &e2));
    if (memcmp(e1.data, ch2.levels[1].data, (size_t)32 * 20 * nc) ||
        memcmp(e2.data, ch2.levels[2].data, (size_t)16 * 10 * nc)) {
      fprintf(stderr, "  %d channels: the fused levels differ\n", nc);
      CHECK(0);
    }
    CHECK_INT(ch2.num_levels, 7);
    tk_image_free(NULL, &e1);
    tk_image_free(NULL, &e2);
    tk_image_free(NULL, &w0);
    tk_image_free(NULL, &w1);
    tk_image_free(NULL, &w2);
    tk_image_free(NULL, &img2);
    tk_mip_chain_free(NULL, &ch2);
  }
  tk_image_free(NULL, &half);
  tk_image_free(NULL, &work);
  tk_mip_chain_free(NULL, &ch);
  tk_image_free(NULL, &img);
}

TEST(storage_format_and_premultiplied_levels) {
  /* opts.format / premultiplied: the levels stored as asked, made from the
   * input itself - half levels are the float levels rounded, level 0
   * converted (never borrowed), colour in linear light */
  tk_image img = make(66, 40, 4, TK_FORMAT_U8, TK_COLOR_SRGB, TK_ALPHA_STRAIGHT);
  uint8_t *p = img.data;
  for (int i = 0; i < 66 * 40 * 4; i++) p[i] = (uint8_t)((i * 2654435761u) >> 24);
  for (int fi = 0; fi < 2; fi++) {
    tk_mip_opts o;
    tk_mip_opts_init(&o);
    o.filter = fi ? TK_MIP_LANCZOS3 : TK_MIP_BOX;
    o.borrow_level0 = 1, o.premultiplied = 1;
    tk_mip_chain f, h;
    o.format = TK_FORMAT_F32;
    CHECK_OK(tk_mip_build(NULL, &img, &o, &f));
    o.format = TK_FORMAT_F16;
    CHECK_OK(tk_mip_build(NULL, &img, &o, &h));
    CHECK(!f.level0_borrowed && !h.level0_borrowed);
    CHECK_INT(f.num_levels, h.num_levels);
    for (int k = 0; k < h.num_levels; k++) {
      const tk_image *a = &f.levels[k], *b = &h.levels[k];
      CHECK(b->format == TK_FORMAT_F16 && b->alpha == TK_ALPHA_PREMULTIPLIED && b->colorspace == TK_COLOR_LINEAR);
      size_t bad = 0, n = (size_t)a->width * a->height * 4;
      for (size_t i = 0; i < n; i++)
        bad += tk_float_to_half(((const float *)a->data)[i]) != ((const uint16_t *)b->data)[i];
      if (bad) fprintf(stderr, "  %s level %d: %zu values differ\n", tk_mip_filter_name(o.filter), k, bad);
      CHECK_INT(bad, 0);
    }
    /* level 1 of the box: the premultiplied linear mean of each 2x2 block */
    if (!fi) {
      const float *l1 = f.levels[1].data;
      float want[4] = {0, 0, 0, 0};
      for (int dy = 0; dy < 2; dy++)
        for (int dx = 0; dx < 2; dx++) {
          const uint8_t *q = p + ((size_t)dy * 66 + dx) * 4;
          const float a = q[3] / 255.0f;
          for (int c = 0; c < 3; c++) want[c] += tk_srgb_to_linear(q[c] / 255.0f) * a / 4;
          want[3] += a / 4;
        }
      for (int c = 0; c < 4; c++) CHECK(fabsf(l1[c] - want[c]) < 1e-6f);
    }
    tk_mip_chain_free(NULL, &f);
    tk_mip_chain_free(NULL, &h);
  }
  tk_image_free(NULL, &img);
}

TEST(streamed_levels_match_general_path) {
  /* levels 1 and 2 of every filter but the fused box are made together,
   * level 1 never stored in float; level 2 must be the bytes of the general
   * path: the working form, tk_mip_downsample twice (level 1 clamped as the
   * chain clamps kernels with negative lobes), encoded. Odd and even sizes,
   * every wrap, 1 and 2 threads. */
  const tk_mip_filter filters[] = {TK_MIP_TRIANGLE, TK_MIP_KAISER,   TK_MIP_LANCZOS3,    TK_MIP_MITCHELL,
                                   TK_MIP_MIN,      TK_MIP_MAX,      TK_MIP_BOX,         TK_MIP_GAUSSIAN,
                                   TK_MIP_CATMULL_ROM, TK_MIP_BLACKMAN_HARRIS, TK_MIP_BSPLINE, TK_MIP_CUBIC};
  const int32_t sizes[][2] = {{64, 38}, {75, 41}, {130, 66}};
  for (int si = 0; si < 3; si++)
    for (int fi = 0; fi < (int)(sizeof filters / sizeof filters[0]); fi++) {
      const int32_t w = sizes[si][0], h = sizes[si][1];
      tk_image img = make(w, h, 4, TK_FORMAT_U8, TK_COLOR_SRGB, TK_ALPHA_STRAIGHT);
      uint8_t *p = img.data;
      for (int i = 0; i < w * h * 4; i++) p[i] = (uint8_t)((i * 2654435761u) >> 24);
      tk_mip_opts o;
      tk_mip_opts_init(&o);
      o.filter = filters[fi];
      o.wrap_s = (tk_wrap)(fi % 3), o.wrap_t = (tk_wrap)((fi + si) % 3);
      tk_image w0, w1, w2, e2;
      CHECK_OK(tk_image_convert_new(NULL, &img, TK_FORMAT_F32, 4, TK_COLOR_LINEAR, TK_ALPHA_PREMULTIPLIED, &w0));
      int32_t lw, lh, lw2, lh2;
      tk_mip_level_size(w, h, 1, &lw, &lh);
      tk_mip_level_size(w, h, 2, &lw2, &lh2);
      CHECK_OK(tk_image_alloc(NULL, lw, lh, 4, TK_FORMAT_F32, &w1));
      CHECK_OK(tk_image_alloc(NULL, lw2, lh2, 4, TK_FORMAT_F32, &w2));
      w1.colorspace = w2.colorspace = TK_COLOR_LINEAR, w1.alpha = w2.alpha = TK_ALPHA_PREMULTIPLIED;
      CHECK_OK(tk_mip_downsample(NULL, &w0, o.filter, o.wrap_s, o.wrap_t, &w1));
      if (o.filter == TK_MIP_KAISER || o.filter == TK_MIP_LANCZOS3 || o.filter == TK_MIP_MITCHELL ||
          o.filter == TK_MIP_CATMULL_ROM)
        for (int32_t y = 0; y < lh; y++)
          for (int32_t x = 0; x < lw; x++) {
            float *q = fpx(&w1, x, y);
            for (int c = 0; c < 4; c++) q[c] = q[c] < 0 ? 0 : c == 3 && q[c] > 1 ? 1 : q[c];
          }
      CHECK_OK(tk_mip_downsample(NULL, &w1, o.filter, o.wrap_s, o.wrap_t, &w2));
      CHECK_OK(tk_image_convert_new(NULL, &w2, TK_FORMAT_U8, 4, TK_COLOR_SRGB, TK_ALPHA_STRAIGHT, &e2));
      for (int threads = 1; threads <= 2; threads++) {
        tk_ctx ctx;
        tk_ctx_init(&ctx);
        ctx.threads = threads;
        tk_mip_chain ch;
        CHECK_OK(tk_mip_build(&ctx, &img, &o, &ch));
        if (memcmp(e2.data, ch.levels[2].data, (size_t)lw2 * lh2 * 4)) {
          fprintf(stderr, "  %dx%d %s, %d threads: level 2 differs\n", w, h, tk_mip_filter_name(o.filter), threads);
          CHECK(0);
        }
        tk_mip_chain_free(NULL, &ch);
      }
      tk_image_free(NULL, &e2);
      tk_image_free(NULL, &w0);
      tk_image_free(NULL, &w1);
      tk_image_free(NULL, &w2);
      tk_image_free(NULL, &img);
    }
}

TEST(same_bytes_with_and_without_simd) {
  int was = tk__simd_set(1);
  int have = tk__simd_avx2();
  tk__simd_set(was);
  SKIP_UNLESS(have, "this processor or build has no AVX2 loops");
  const int nc_list[] = {1, 3, 4};
  const tk_format formats[] = {TK_FORMAT_U8, TK_FORMAT_U16, TK_FORMAT_F16, TK_FORMAT_F32};
  /* an odd width (polyphase rows) and an even one (2:1 rows, the wide
   * horizontal pass) */
  const int32_t widths[2] = {157, 264};
  for (int si = 0; si < 2; si++)
  for (int fi = 0; fi < 4; fi++)
    for (int ci = 0; ci < 3; ci++) {
      int nc = nc_list[ci];
      tk_alpha al = nc == 4 ? TK_ALPHA_STRAIGHT : TK_ALPHA_NONE;
      tk_image img = make(widths[si], 66, nc, formats[fi], formats[fi] <= TK_FORMAT_U16 ? TK_COLOR_SRGB : TK_COLOR_LINEAR, al);
      size_t n = (size_t)widths[si] * 66 * nc;
      for (size_t i = 0; i < n; i++) {
        uint32_t h = (uint32_t)(i * 2654435761u);
        float v = (float)(h >> 8) / 16777216.0f * 1.4f - 0.2f; /* a little outside [0, 1] */
        if (h % 97 == 0) v = NAN;
        if (h % 89 == 0) v = INFINITY;
        if (h % 83 == 0) v = 0.0f; /* transparent texels */
        switch (formats[fi]) {
        case TK_FORMAT_U8: ((uint8_t *)img.data)[i] = (uint8_t)(h >> 24); break;
        case TK_FORMAT_U16: ((uint16_t *)img.data)[i] = (uint16_t)(h >> 16); break;
        case TK_FORMAT_F16: ((uint16_t *)img.data)[i] = tk_float_to_half(v); break;
        default: ((float *)img.data)[i] = v; break;
        }
      }
      for (int f = 0; f < TK_MIP_FILTER_COUNT; f++) {
        tk_mip_opts o;
        tk_mip_opts_init(&o);
        o.filter = (tk_mip_filter)f;
        o.wrap_s = (tk_wrap)(f % 3), o.wrap_t = (tk_wrap)((f + 1) % 3);
        o.keep_nonfinite = f % 2;
        if (!same_chains(&img, &o)) {
          fprintf(stderr, "  %s, %d channels, %s: SIMD and scalar differ\n", tk_format_name(formats[fi]), nc,
                  tk_mip_filter_name(o.filter));
          CHECK(0);
        }
      }
      if (nc >= 3) { /* normal maps and alpha coverage */
        tk_mip_opts o;
        tk_mip_opts_init(&o);
        o.normal_map = 1;
        CHECK(same_chains(&img, &o));
        o.normal_map = 0, o.alpha_coverage = 0.5f, o.filter = TK_MIP_KAISER;
        CHECK(same_chains(&img, &o));
      }
      tk_image_free(NULL, &img);
    }
}

/* The statistics of level 0 at every SIMD level: rows a whole number of
 * 16-texel blocks (no scalar tail to hide the block loops), a grey or
 * constant image but for one texel somewhere inside a block, and the average
 * against a sum in double. */
TEST(statistics_at_every_simd_level) {
  const int top = tk__simd_set(2);
  tk__simd_set(top);
  for (int nc = 3; nc <= 4; nc++)
    for (int kind = 0; kind < 3; kind++) { /* 0: grey but one, 1: constant but one, 2: varied */
      tk_image img = make(64, 4, nc, TK_FORMAT_F32, TK_COLOR_LINEAR, TK_ALPHA_NONE);
      for (int y = 0; y < 4; y++)
        for (int x = 0; x < 64; x++) {
          float *p = fpx(&img, x, y);
          const float g = kind == 1 ? 0.375f : (float)((x * 7 + y * 13) % 17) / 16;
          for (int c = 0; c < nc; c++) p[c] = kind == 2 ? (float)((x * 5 + c * 11 + y * 3) % 23) / 22 : g;
        }
      fpx(&img, 37, 2)[1] += 0.125f; /* texel 5 of block 2 of row 2 */
      double want[3] = {0, 0, 0};
      for (int y = 0; y < 4; y++)
        for (int x = 0; x < 64; x++)
          for (int c = 0; c < 3; c++) want[c] += fpx(&img, x, y)[c] / 256.0;
      for (int level = 0; level <= top; level++) {
        tk__simd_set(level);
        tk_mip_chain ch;
        CHECK_OK(tk_mip_build(NULL, &img, NULL, &ch));
        CHECK(!ch.info.monochrome);
        CHECK(!ch.info.constant);
        for (int c = 0; c < 3; c++) CHECK_NEAR(ch.info.average[c], want[c], 1e-6);
        tk_mip_chain_free(NULL, &ch);
      }
      tk__simd_set(top);
      tk_mip_opts o;
      tk_mip_opts_init(&o);
      CHECK(same_chains(&img, &o));
      fpx(&img, 37, 2)[1] -= 0.125f; /* and now grey / constant */
      if (kind < 2)
        for (int level = 0; level <= top; level++) {
          tk__simd_set(level);
          tk_mip_chain ch;
          CHECK_OK(tk_mip_build(NULL, &img, NULL, &ch));
          CHECK(ch.info.monochrome);
          CHECK(ch.info.constant == (kind == 1));
          tk_mip_chain_free(NULL, &ch);
        }
      tk__simd_set(top);
      tk_image_free(NULL, &img);
    }
}

/* OpenImageIO's rangecompress, written out here in double (the identity up
 * to 0.18, a + b ln(c x + 1) above), and its inverse. */
static double hc_compress(double x) {
  return x <= 0.18 ? x : -0.54576885700225830078 + 0.18351669609546661377 * log(284.3577880859375 * x + 1);
}
static double hc_expand(double y) {
  return y <= 0.18 ? y : (exp((y - -0.54576885700225830078) / 0.18351669609546661377) - 1) / 284.3577880859375;
}

TEST(hicomp_compresses_colour_not_alpha) {
  /* 2x2 straight RGBA float: level 1 is expand(mean(compress(premultiplied
   * colour))) / mean alpha, alpha the plain mean (0.875) */
  tk_image img = make(2, 2, 4, TK_FORMAT_F32, TK_COLOR_LINEAR, TK_ALPHA_STRAIGHT);
  const float r[4] = {0.1f, 100, 0.1f, 0.1f}, a[4] = {1, 1, 1, 0.5f};
  for (int i = 0; i < 4; i++) {
    float *p = fpx(&img, i % 2, i / 2);
    p[0] = r[i], p[1] = 0.5f, p[2] = 0.05f, p[3] = a[i];
  }
  tk_mip_opts o;
  tk_mip_opts_init(&o);
  o.hicomp = 1;
  tk_mip_chain c;
  CHECK_OK(tk_mip_build(NULL, &img, &o, &c));
  double m[3] = {0, 0, 0};
  for (int i = 0; i < 4; i++) {
    m[0] += hc_compress((double)r[i] * a[i]) / 4, m[1] += hc_compress(0.5 * a[i]) / 4;
    m[2] += hc_compress(0.05 * a[i]) / 4;
  }
  const float *l1 = fpx(&c.levels[1], 0, 0);
  CHECK_NEAR(l1[3], 0.875, 1e-6);
  for (int k = 0; k < 3; k++) CHECK_NEAR(l1[k], hc_expand(m[k]) / 0.875, 1e-4 * hc_expand(m[k]));
  CHECK(l1[0] < 5); /* the plain mean is 28.6 */
  tk_mip_chain_free(NULL, &c);
  o.normal_map = 1; /* refused, the option named */
  CHECK_STATUS(tk_mip_build(NULL, &img, &o, &c), TK_ERR_INVALID_ARG);
  o.normal_map = 0, o.hicomp = 0, o.sharpen = -1;
  CHECK_STATUS(tk_mip_build(NULL, &img, &o, &c), TK_ERR_INVALID_ARG);
  tk_image_free(NULL, &img);
}

TEST(sharpen_is_the_unsharp_mask_of_the_level_above) {
  /* a 4x2 data row 0 0 1 0 (both rows): the 3x3 Gaussian's 1D taps are
   * g = e^(-8/9) / (1 + 2 e^(-8/9)), 1 - 2 g; vertically a constant, so
   * sharpened v' = v + s (v - blur_x(v)) with clamped edges; level 1 (box)
   * averages pairs: (v'0 + v'1) / 2 and (v'2 + v'3) / 2 */
  tk_image img = make(4, 2, 1, TK_FORMAT_F32, TK_COLOR_DATA, TK_ALPHA_NONE);
  const float v[4] = {0, 0, 1, 0};
  for (int y = 0; y < 2; y++)
    for (int x = 0; x < 4; x++) fpx(&img, x, y)[0] = v[x];
  tk_mip_opts o;
  tk_mip_opts_init(&o);
  o.sharpen = 0.5f;
  tk_mip_chain c;
  CHECK_OK(tk_mip_build(NULL, &img, &o, &c));
  const double e = exp(-8.0 / 9.0), g = e / (1 + 2 * e), m = 1 - 2 * g;
  double sh[4];
  for (int x = 0; x < 4; x++) {
    const double l = v[x > 0 ? x - 1 : 0], r = v[x < 3 ? x + 1 : 3];
    sh[x] = v[x] + 0.5 * (v[x] - (g * l + m * v[x] + g * r));
  }
  CHECK_NEAR(fpx(&c.levels[1], 0, 0)[0], (sh[0] + sh[1]) / 2, 1e-6);
  CHECK_NEAR(fpx(&c.levels[1], 1, 0)[0], (sh[2] + sh[3]) / 2, 1e-6);
  tk_mip_chain_free(NULL, &c);
  tk_image_free(NULL, &img);
}

TEST(given_levels_replace_and_seed_the_chain) {
  tk_image img = make(8, 8, 1, TK_FORMAT_F32, TK_COLOR_DATA, TK_ALPHA_NONE);
  tk_image g = make(4, 4, 1, TK_FORMAT_F32, TK_COLOR_DATA, TK_ALPHA_NONE), bad;
  for (int y = 0; y < 8; y++)
    for (int x = 0; x < 8; x++) fpx(&img, x, y)[0] = 0.25f;
  for (int y = 0; y < 4; y++)
    for (int x = 0; x < 4; x++) fpx(&g, x, y)[0] = (float)x; /* columns 0 1 2 3 */
  tk_mip_chain c;
  CHECK_OK(tk_mip_build_given(NULL, &img, &g, 1, NULL, &c));
  CHECK_INT(c.num_levels, 4);
  CHECK_NEAR(fpx(&c.levels[0], 5, 5)[0], 0.25, 0);
  CHECK_NEAR(fpx(&c.levels[1], 3, 0)[0], 3, 0);
  CHECK_NEAR(fpx(&c.levels[2], 1, 1)[0], 2.5, 1e-6); /* from the given level */
  CHECK_NEAR(fpx(&c.levels[3], 0, 0)[0], 1.5, 1e-6);
  CHECK_NEAR(c.info.average[0], 0.25, 1e-6); /* level 0's */
  tk_mip_chain_free(NULL, &c);
  bad = make(3, 4, 1, TK_FORMAT_F32, TK_COLOR_DATA, TK_ALPHA_NONE);
  CHECK_STATUS(tk_mip_build_given(NULL, &img, &bad, 1, NULL, &c), TK_ERR_INVALID_ARG);
  tk_image_free(NULL, &bad);
  tk_image_free(NULL, &g);
  tk_image_free(NULL, &img);
}

TEST(names) {
  tk_mip_filter f;
  CHECK_OK(tk_mip_filter_parse("lanczos3", &f));
  CHECK_INT(f, TK_MIP_LANCZOS3);
  CHECK_STATUS(tk_mip_filter_parse("gauss", &f), TK_ERR_UNSUPPORTED);
  tk_wrap w;
  CHECK_OK(tk_wrap_parse("periodic", &w));
  CHECK_INT(w, TK_WRAP_REPEAT);
  CHECK(!strcmp(tk_wrap_name(TK_WRAP_MIRROR), "mirror"));
}

TEST_MAIN()
