/* The sampler (lib/texture): filters, wraps and levels as OpenGL defines
 * them, storage kept as it is, seamless cube maps, texture from a file. */
#include "tk_test.h"

#include "texkit/texkit.h"

#include <stdint.h>

static tk_image make(int w, int h, int ch, tk_format f, tk_colorspace cs, tk_alpha a) {
  tk_image img;
  CHECK_OK(tk_image_alloc(NULL, w, h, ch, f, &img));
  img.colorspace = cs;
  img.alpha = a;
  return img;
}

static float *fpx(const tk_image *img, int x, int y) {
  return (float *)tk_image_row(img, y) + (size_t)x * img->channels;
}

static tk_sampler sampler(tk_sample_filter min, tk_sample_filter mag, tk_wrap ws, tk_wrap wt) {
  tk_sampler s = {min, mag, ws, wt, 0.0f};
  return s;
}

/* A chain of `levels` levels from 4x4 down; level k holds value k*100 + i +
 * 10*j at texel (i, j from the bottom) in its one channel. */
static tk_mip_chain test_chain(int levels) {
  tk_mip_chain c;
  memset(&c, 0, sizeof c);
  for (int k = 0; k < levels; k++) {
    int n = 4 >> k;
    c.levels[k] = make(n, n, 1, TK_FORMAT_F32, TK_COLOR_DATA, TK_ALPHA_NONE);
    for (int j = 0; j < n; j++)
      for (int i = 0; i < n; i++) *fpx(&c.levels[k], i, n - 1 - j) = (float)(k * 100 + i + 10 * j);
    c.num_levels = k + 1;
  }
  return c;
}

static tk_texture test_texture(tk_mip_chain *c, int levels) {
  *c = test_chain(levels);
  tk_texture t;
  CHECK_OK(tk_texture_from_chain(NULL, c, NULL, &t));
  return t;
}

TEST(nearest_bilinear_wrap) {
  tk_mip_chain c;
  tk_texture t = test_texture(&c, 1);
  tk_sampler n = sampler(TK_SAMPLE_NEAREST, TK_SAMPLE_NEAREST, TK_WRAP_CLAMP, TK_WRAP_CLAMP);
  tk_sampler l = sampler(TK_SAMPLE_LINEAR, TK_SAMPLE_LINEAR, TK_WRAP_CLAMP, TK_WRAP_CLAMP);
  float out[4];
  /* texel centres are at (i + 0.5) / size; v counts from the bottom */
  for (int j = 0; j < 4; j++)
    for (int i = 0; i < 4; i++) {
      tk_texture_sample(&t, &n, (i + 0.5f) / 4, (j + 0.5f) / 4, 0, out);
      CHECK(out[0] == i + 10 * j);
      tk_texture_sample(&t, &l, (i + 0.5f) / 4, (j + 0.5f) / 4, 0, out);
      CHECK_NEAR(out[0], i + 10 * j, 1e-5);
    }
  CHECK(out[1] == out[0] && out[2] == out[0] && out[3] == 1.0f); /* grey replicated, opaque */
  /* bilinear halfway between texels 1 and 2, a quarter up from row 0 to 1 */
  tk_texture_sample(&t, &l, 0.5f, (0.5f + 0.25f) / 4, 0, out);
  CHECK_NEAR(out[0], 1.5 + 10 * 0.25, 1e-5);
  /* clamp: outside the edge is the edge */
  tk_texture_sample(&t, &n, -0.3f, 1.7f, 0, out);
  CHECK(out[0] == 0 + 30);
  tk_texture_sample(&t, &l, 0.0f, 0.125f, 0, out);
  CHECK_NEAR(out[0], 0, 1e-6);
  /* repeat: u = -1/8 is texel 3; bilinear at u = 0 blends texels 3 and 0 */
  n.wrap_s = l.wrap_s = TK_WRAP_REPEAT;
  tk_texture_sample(&t, &n, -0.125f, 0.125f, 0, out);
  CHECK(out[0] == 3);
  tk_texture_sample(&t, &l, 0.0f, 0.125f, 0, out);
  CHECK_NEAR(out[0], 1.5, 1e-6);
  tk_texture_sample(&t, &n, 1.375f, 0.125f, 0, out);
  CHECK(out[0] == 1);
  /* the wraps are per axis: t still clamps */
  tk_texture_sample(&t, &n, 0.125f, 1.375f, 0, out);
  CHECK(out[0] == 30);
  /* mirror: u = -1/8 is texel 0, u = 1 + 1/8 is texel 3, u = -5/8 is texel 2 */
  n.wrap_s = TK_WRAP_MIRROR;
  tk_texture_sample(&t, &n, -0.125f, 0.125f, 0, out);
  CHECK(out[0] == 0);
  tk_texture_sample(&t, &n, 1.125f, 0.125f, 0, out);
  CHECK(out[0] == 3);
  tk_texture_sample(&t, &n, -0.625f, 0.125f, 0, out);
  CHECK(out[0] == 2);
  CHECK_INT(tk_wrap_index(TK_WRAP_MIRROR, -1, 4), 0);
  CHECK_INT(tk_wrap_index(TK_WRAP_MIRROR, 4, 4), 3);
  CHECK_INT(tk_wrap_index(TK_WRAP_MIRROR, 9, 4), 1);
  CHECK_INT(tk_wrap_index(TK_WRAP_REPEAT, -5, 4), 3);
  tk_texture_free(NULL, &t);
  tk_mip_chain_free(NULL, &c);
}

TEST(lod_and_levels) {
  tk_mip_chain c;
  tk_texture t = test_texture(&c, 3);
  /* lambda = log2 of the larger texel-per-pixel scale */
  CHECK_NEAR(tk_texture_lod(&t, 1.0f, 0, 0, 1.0f), 2.0, 1e-6);       /* 4 texels a pixel */
  CHECK_NEAR(tk_texture_lod(&t, 0.25f, 0, 0, 0.25f), 0.0, 1e-6);     /* 1:1 */
  CHECK_NEAR(tk_texture_lod(&t, 0.5f, 0, 0, 0.125f), 1.0, 1e-6);     /* anisotropic: the larger */
  CHECK_NEAR(tk_texture_lod(&t, 0.3f, 0.4f, 0, 0), log2(2.0), 1e-6); /* |(1.2, 1.6)| = 2 */
  CHECK(tk_texture_lod(&t, 0, 0, 0, 0) == -INFINITY);
  float out[4];
  const float u = 0.6f, v = 0.6f; /* inside texel (0,0) of level 2, (1,1) of level 1, (2,2) of 0 */
  tk_sampler s = sampler(TK_SAMPLE_NEAREST_MIPMAP_NEAREST, TK_SAMPLE_NEAREST, TK_WRAP_CLAMP, TK_WRAP_CLAMP);
  /* NEAREST_MIPMAP_NEAREST: level ceil(lambda + 0.5) - 1 */
  tk_texture_sample(&t, &s, u, v, 1.4f, out);
  CHECK(out[0] == 111);
  tk_texture_sample(&t, &s, u, v, 1.6f, out);
  CHECK(out[0] == 200);
  tk_texture_sample(&t, &s, u, v, 9.0f, out);
  CHECK(out[0] == 200); /* clamped to the last level */
  /* the bias is added to lambda */
  s.lod_bias = 0.2f;
  tk_texture_sample(&t, &s, u, v, 1.4f, out);
  CHECK(out[0] == 200);
  s.lod_bias = 0;
  /* NEAREST_MIPMAP_LINEAR: levels 1 and 2 blended 3:1 at lambda 1.25 */
  s.min_filter = TK_SAMPLE_NEAREST_MIPMAP_LINEAR;
  tk_texture_sample(&t, &s, u, v, 1.25f, out);
  CHECK_NEAR(out[0], 0.75 * 111 + 0.25 * 200, 1e-4);
  /* trilinear: bilinear in each level, then blended */
  tk_sampler tri = sampler(TK_SAMPLE_LINEAR_MIPMAP_LINEAR, TK_SAMPLE_LINEAR, TK_WRAP_CLAMP, TK_WRAP_CLAMP);
  tk_sampler bil = sampler(TK_SAMPLE_LINEAR, TK_SAMPLE_LINEAR, TK_WRAP_CLAMP, TK_WRAP_CLAMP);
  tk_sampler lmn = sampler(TK_SAMPLE_LINEAR_MIPMAP_NEAREST, TK_SAMPLE_LINEAR, TK_WRAP_CLAMP, TK_WRAP_CLAMP);
  tk_texture_sample(&t, &tri, 0.5f, 0.5f, 0.5f, out);
  float l0[4], l1[4];
  tk_texture_sample(&t, &bil, 0.5f, 0.5f, 0, l0);
  CHECK_NEAR(l0[0], 1.5 + 15, 1e-5);
  tk_texture_sample(&t, &lmn, 0.5f, 0.5f, 1.0f, l1);
  CHECK_NEAR(l1[0], 100 + 0.5 + 5, 1e-5);
  CHECK_NEAR(out[0], 0.5 * l0[0] + 0.5 * l1[0], 1e-4);
  /* magnification: lambda <= 0 uses level 0 with the mag filter; with a
   * LINEAR mag and NEAREST_MIPMAP_* min the switch point is 0.5 */
  tk_sampler mag = sampler(TK_SAMPLE_LINEAR_MIPMAP_LINEAR, TK_SAMPLE_NEAREST, TK_WRAP_CLAMP, TK_WRAP_CLAMP);
  tk_texture_sample(&t, &mag, u, v, -1.0f, out);
  CHECK(out[0] == 22);
  tk_sampler sw = sampler(TK_SAMPLE_NEAREST_MIPMAP_NEAREST, TK_SAMPLE_LINEAR, TK_WRAP_CLAMP, TK_WRAP_CLAMP);
  tk_texture_sample(&t, &sw, (2 + 0.5f) / 4, (2 + 0.5f) / 4, 0.4f, out);
  CHECK_NEAR(out[0], 22, 1e-5);
  /* from derivatives: a pixel covering 2x2 texels of level 0 is lambda 1 */
  float g[4];
  tk_texture_sample_grad(&t, &tri, 0.5f, 0.5f, 0.5f, 0, 0, 0.5f, g);
  tk_texture_sample(&t, &tri, 0.5f, 0.5f, 1.0f, out);
  for (int k = 0; k < 4; k++) CHECK(g[k] == out[k]);
  CHECK_NEAR(g[0], l1[0], 1e-4);
  tk_texture_free(NULL, &t);
  tk_mip_chain_free(NULL, &c);
}

/* An 8-bit sRGB chain is sampled as stored (no float copy) and gives what
 * the float conversion of the same chain gives. */
TEST(eight_bit_storage_as_float) {
  tk_image img = make(64, 32, 4, TK_FORMAT_U8, TK_COLOR_SRGB, TK_ALPHA_STRAIGHT);
  for (int y = 0; y < 32; y++)
    for (int x = 0; x < 64; x++) {
      uint8_t *p = (uint8_t *)tk_image_row(&img, y) + 4 * x;
      p[0] = (uint8_t)(x * 4), p[1] = (uint8_t)(y * 8), p[2] = (uint8_t)((x * y) & 255), p[3] = (uint8_t)(x * 3 + y);
    }
  tk_mip_chain c, cf;
  CHECK_OK(tk_mip_build(NULL, &img, NULL, &c));
  memset(&cf, 0, sizeof cf);
  cf.num_levels = c.num_levels;
  for (int k = 0; k < c.num_levels; k++)
    CHECK_OK(tk_image_convert_new(NULL, &c.levels[k], TK_FORMAT_F32, 4, TK_COLOR_LINEAR, TK_ALPHA_PREMULTIPLIED,
                                  &cf.levels[k]));
  tk_texture t8, tf;
  CHECK_OK(tk_texture_from_chain(NULL, &c, NULL, &t8));
  CHECK_OK(tk_texture_from_chain(NULL, &cf, NULL, &tf));
  CHECK_INT(t8.levels[0].format, TK_FORMAT_U8); /* kept as stored */
  CHECK(t8.levels[0].data != c.levels[0].data);  /* a copy */
  tk_sampler tri = sampler(TK_SAMPLE_LINEAR_MIPMAP_LINEAR, TK_SAMPLE_LINEAR, TK_WRAP_REPEAT, TK_WRAP_MIRROR);
  double worst = 0;
  for (int k = 0; k < 500; k++) {
    const float u = (float)(k * 0.0137 - 1.3), v = (float)(k * 0.0291 - 2.1), lambda = (float)(k % 70) / 10 - 1;
    float a[4], b[4];
    tk_texture_sample(&t8, &tri, u, v, lambda, a);
    tk_texture_sample(&tf, &tri, u, v, lambda, b);
    for (int ch = 0; ch < 4; ch++) worst = fmax(worst, fabs(a[ch] - b[ch]));
  }
  CHECK(worst < 2e-6);
  /* one texel against the formula: linear light, premultiplied */
  float out[4];
  tk_texture_fetch(&t8, &tri, 0, 0, 10, 31 - 5, out);
  const uint8_t *p = (const uint8_t *)tk_image_row(&img, 5) + 4 * 10;
  CHECK_NEAR(out[3], p[3] / 255.0, 1e-7);
  CHECK_NEAR(out[0], tk_srgb_to_linear(p[0] / 255.0f) * (p[3] / 255.0f), 1e-6);
  tk_texture_free(NULL, &t8);
  tk_texture_free(NULL, &tf);
  tk_mip_chain_free(NULL, &c);
  tk_mip_chain_free(NULL, &cf);
  tk_image_free(NULL, &img);
}

/* tk_wrap_index by its definitions, powers of two (a mask) and other sizes */
TEST(wrap_index_by_definition) {
  for (int32_t n = 1; n <= 9; n++)
    for (int64_t i = -40; i <= 40; i++) {
      const int64_t r = ((i % n) + n) % n, m = ((i % (2 * n)) + 2 * n) % (2 * n);
      CHECK_INT(tk_wrap_index(TK_WRAP_REPEAT, i, n), (int32_t)r);
      CHECK_INT(tk_wrap_index(TK_WRAP_MIRROR, i, n), (int32_t)(m < n ? m : 2 * n - 1 - m));
      CHECK_INT(tk_wrap_index(TK_WRAP_CLAMP, i, n), (int32_t)(i < 0 ? 0 : i >= n ? n - 1 : i));
    }
}

/* The 8-bit RGB(A) fast path gives the bits of the general path: the same
 * bytes as floats (c / 255, what the table holds) sampled through every
 * filter, wrap pair and level, power-of-two and other sizes, linear
 * (sRGB-decoded, premultiplied) and stored values, coordinates far outside. */
TEST(eight_bit_fast_path_bit_exact) {
  const int sizes[2][2] = {{32, 16}, {24, 10}};
  uint32_t seed = 12345;
  for (int sz = 0; sz < 2; sz++)
    for (int nc = 3; nc <= 4; nc++)
      for (int values = 0; values < 2; values++) {
        const int w = sizes[sz][0], h = sizes[sz][1];
        tk_image img = make(w, h, nc, TK_FORMAT_U8, values ? TK_COLOR_DATA : TK_COLOR_SRGB,
                            nc == 4 ? TK_ALPHA_STRAIGHT : TK_ALPHA_NONE);
        for (int y = 0; y < h; y++)
          for (int x = 0; x < w * nc; x++) ((uint8_t *)tk_image_row(&img, y))[x] = (uint8_t)((seed = seed * 1103515245u + 12345u) >> 24);
        tk_mip_chain c, cf;
        tk_mip_opts mo;
        tk_mip_opts_init(&mo);
        CHECK_OK(tk_mip_build(NULL, &img, &mo, &c));
        memset(&cf, 0, sizeof cf);
        cf.num_levels = c.num_levels;
        for (int k = 0; k < c.num_levels; k++) { /* each level's bytes as floats, same tags */
          const tk_image *l = &c.levels[k];
          cf.levels[k] = make(l->width, l->height, nc, TK_FORMAT_F32, l->colorspace, l->alpha);
          for (int y = 0; y < l->height; y++)
            for (int x = 0; x < l->width * nc; x++)
              ((float *)tk_image_row(&cf.levels[k], y))[x] = (float)((const uint8_t *)tk_image_row(l, y))[x] / 255.0f;
        }
        tk_texture_opts to;
        tk_texture_opts_init(&to);
        to.values = values ? TK_VALUES_STORED : TK_VALUES_LINEAR;
        tk_texture t8, tf;
        CHECK_OK(tk_texture_from_chain(NULL, &c, &to, &t8));
        CHECK_OK(tk_texture_from_chain(NULL, &cf, &to, &tf));
        int differ = 0;
        for (int mf = 0; mf < TK_SAMPLE_FILTER_COUNT; mf++)
          for (int ws = 0; ws < TK_WRAP_COUNT; ws++)
            for (int wt = 0; wt < TK_WRAP_COUNT; wt++) {
              const tk_sampler s = sampler((tk_sample_filter)mf, (tk_sample_filter)(mf & 1), (tk_wrap)ws, (tk_wrap)wt);
              for (int k = 0; k < 300; k++) {
                const float u = (float)(k * 0.0437 - 5.3), v = (float)(k * 0.0191 - 2.9);
                const float lambda = (float)(k % 60) / 10 - 1;
                float a[4], b[4];
                tk_texture_sample(&t8, &s, u, v, lambda, a);
                tk_texture_sample(&tf, &s, u, v, lambda, b);
                differ += memcmp(a, b, sizeof a) != 0;
              }
            }
        CHECK_INT(differ, 0);
        tk_texture_free(NULL, &t8);
        tk_texture_free(NULL, &tf);
        tk_mip_chain_free(NULL, &c);
        tk_mip_chain_free(NULL, &cf);
        tk_image_free(NULL, &img);
      }
}

/* TK_VALUES_STORED: what fixed-function GL samples: c / 255, no curve, no
 * premultiplying; 16-bit and half likewise. Two channels with alpha are grey
 * and alpha; without alpha R and G. */
TEST(stored_values_and_channels) {
  tk_texture_opts o;
  tk_texture_opts_init(&o);
  o.values = TK_VALUES_STORED;
  tk_image img = make(1, 1, 4, TK_FORMAT_U8, TK_COLOR_SRGB, TK_ALPHA_STRAIGHT);
  uint8_t *p = img.data;
  p[0] = 188, p[1] = 1, p[2] = 255, p[3] = 128;
  tk_texture t;
  CHECK_OK(tk_texture_from_image(NULL, &img, &o, &t));
  tk_sampler s = sampler(TK_SAMPLE_NEAREST, TK_SAMPLE_NEAREST, TK_WRAP_CLAMP, TK_WRAP_CLAMP);
  float out[4];
  tk_texture_sample(&t, &s, 0.5f, 0.5f, 0, out);
  CHECK(out[0] == 188 / 255.0f && out[1] == 1 / 255.0f && out[2] == 1.0f && out[3] == 128 / 255.0f);
  tk_texture_free(NULL, &t);
  /* linear: decoded and premultiplied */
  CHECK_OK(tk_texture_from_image(NULL, &img, NULL, &t));
  tk_texture_sample(&t, &s, 0.5f, 0.5f, 0, out);
  CHECK_NEAR(out[0], tk_srgb_to_linear(188 / 255.0f) * (128 / 255.0f), 1e-6);
  CHECK_NEAR(out[2], 128 / 255.0, 1e-6);
  tk_texture_free(NULL, &t);
  tk_image_free(NULL, &img);
  /* 16-bit grey + alpha, untagged: sRGB (as mip.h), alpha as is */
  img = make(1, 1, 2, TK_FORMAT_U16, TK_COLOR_UNKNOWN, TK_ALPHA_STRAIGHT);
  uint16_t *q = img.data;
  q[0] = 40000, q[1] = 65535;
  CHECK_OK(tk_texture_from_image(NULL, &img, NULL, &t));
  tk_texture_sample(&t, &s, 0.5f, 0.5f, 0, out);
  CHECK_NEAR(out[0], tk_srgb_to_linear(40000 / 65535.0f), 1e-6);
  CHECK(out[1] == out[0] && out[2] == out[0] && out[3] == 1.0f);
  tk_texture_free(NULL, &t);
  img.alpha = TK_ALPHA_NONE, img.colorspace = TK_COLOR_DATA; /* RG data */
  CHECK_OK(tk_texture_from_image(NULL, &img, NULL, &t));
  tk_texture_sample(&t, &s, 0.5f, 0.5f, 0, out);
  CHECK(out[0] == 40000 / 65535.0f && out[1] == 1.0f && out[2] == 0.0f && out[3] == 1.0f);
  tk_texture_free(NULL, &t);
  tk_image_free(NULL, &img);
  /* half, linear, premultiplied storage: as stored */
  img = make(1, 1, 4, TK_FORMAT_F16, TK_COLOR_LINEAR, TK_ALPHA_PREMULTIPLIED);
  uint16_t *h = img.data;
  h[0] = tk_float_to_half(0.25f), h[1] = tk_float_to_half(2.0f), h[2] = 0, h[3] = tk_float_to_half(0.5f);
  CHECK_OK(tk_texture_from_image(NULL, &img, NULL, &t));
  tk_texture_sample(&t, &s, 0.5f, 0.5f, 0, out);
  CHECK(out[0] == 0.25f && out[1] == 2.0f && out[2] == 0.0f && out[3] == 0.5f);
  tk_texture_free(NULL, &t);
  tk_image_free(NULL, &img);
}

TEST(borrowed_levels_are_not_freed) {
  tk_mip_chain c = test_chain(3);
  tk_texture_opts o;
  tk_texture_opts_init(&o);
  o.borrow = 1;
  tk_texture t;
  CHECK_OK(tk_texture_from_chain(NULL, &c, &o, &t));
  CHECK(t.borrowed);
  for (int k = 0; k < 3; k++) CHECK(t.levels[k].data == c.levels[k].data);
  tk_texture_free(NULL, &t);
  /* the chain is still whole (ASan reports a use after free otherwise) */
  CHECK(*fpx(&c.levels[1], 1, 0) == 111);
  tk_texture_free(NULL, &t); /* a freed texture is zeroed: freeing again is fine */
  tk_mip_chain_free(NULL, &c);
}

TEST(validation) {
  tk_mip_chain c = test_chain(2);
  tk_texture t;
  tk_texture_opts o;
  tk_texture_opts_init(&o);
  o.values = 7;
  CHECK_STATUS(tk_texture_from_chain(NULL, &c, &o, &t), TK_ERR_INVALID_ARG);
  CHECK(t.levels == NULL);
  /* a zero-initialised options struct means the defaults */
  tk_texture_opts z = {0};
  CHECK_OK(tk_texture_from_chain(NULL, &c, &z, &t));
  CHECK_INT(t.values, TK_VALUES_LINEAR);
  tk_texture_free(NULL, &t);
  /* cube faces: six of one square size */
  const tk_mip_chain *faces[6] = {&c, &c, &c, &c, &c, &c};
  tk_mip_chain d = test_chain(2);
  tk_image_free(NULL, &d.levels[0]);
  d.levels[0] = make(4, 2, 1, TK_FORMAT_F32, TK_COLOR_DATA, TK_ALPHA_NONE);
  faces[3] = &d;
  CHECK_STATUS(tk_texture_cube_from_chains(NULL, faces, NULL, &t), TK_ERR_INVALID_ARG);
  faces[3] = &c;
  CHECK_OK(tk_texture_cube_from_chains(NULL, faces, NULL, &t));
  CHECK_INT(t.num_faces, 6);
  tk_texture_free(NULL, &t);
  tk_mip_chain_free(NULL, &c);
  tk_mip_chain_free(NULL, &d);
}

/* ---- cube maps -------------------------------------------------------- */

TEST(cube_face_selection_as_gl) {
  /* GL 4.6 table 8.19, by hand for one direction per face */
  static const struct {
    float d[3];
    int face;
    float s, t;
  } cases[] = {
      {{1, 0.5f, -0.25f}, 0, 0.625f, 0.25f},   /* +X: sc = -rz, tc = -ry */
      {{-1, 0.5f, -0.25f}, 1, 0.375f, 0.25f},  /* -X: sc = rz, tc = -ry */
      {{0.5f, 2, -1}, 2, 0.625f, 0.25f},       /* +Y: sc = rx, tc = rz */
      {{0.5f, -2, -1}, 3, 0.625f, 0.75f},      /* -Y: sc = rx, tc = -rz */
      {{-0.5f, 0.25f, 4}, 4, 0.4375f, 0.46875f}, /* +Z: sc = rx, tc = -ry */
      {{-0.5f, 0.25f, -4}, 5, 0.5625f, 0.46875f}, /* -Z: sc = -rx, tc = -ry */
  };
  for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
    int32_t f;
    float s, t;
    tk_cube_face_st(cases[k].d, &f, &s, &t);
    CHECK_INT(f, cases[k].face);
    CHECK_NEAR(s, cases[k].s, 1e-7);
    CHECK_NEAR(t, cases[k].t, 1e-7);
  }
  /* the inverse, over a grid of every face (and a little beyond the edges) */
  for (int32_t f = 0; f < 6; f++)
    for (int i = 0; i <= 20; i++)
      for (int j = 0; j <= 20; j++) {
        const float s = 0.025f + 0.0475f * i, t = 0.025f + 0.0475f * j;
        float d[3], s2, t2;
        int32_t f2;
        tk_cube_face_dir(f, s, t, d);
        tk_cube_face_st(d, &f2, &s2, &t2);
        CHECK_INT(f2, f);
        CHECK_NEAR(s2, s, 1e-6);
        CHECK_NEAR(t2, t, 1e-6);
      }
}

/* Six faces of one constant each (face k holds k + 1), n x n, 3 levels. */
static void constant_cube(int n, tk_mip_chain chains[6]) {
  for (int f = 0; f < 6; f++) {
    memset(&chains[f], 0, sizeof chains[f]);
    for (int k = 0; k < 3; k++) {
      const int m = n >> k;
      chains[f].levels[k] = make(m, m, 1, TK_FORMAT_F32, TK_COLOR_DATA, TK_ALPHA_NONE);
      for (int y = 0; y < m; y++)
        for (int x = 0; x < m; x++) *fpx(&chains[f].levels[k], x, y) = (float)(f + 1);
      chains[f].num_levels = k + 1;
    }
  }
}

/* Seamless: bilinear on a face edge blends the two faces' texels half and
 * half; the texel beyond the edge comes from the right neighbour (each of
 * the 12 edges checked from both sides). */
TEST(cube_seamless_edges) {
  tk_mip_chain ch[6];
  constant_cube(8, ch);
  const tk_mip_chain *faces[6] = {&ch[0], &ch[1], &ch[2], &ch[3], &ch[4], &ch[5]};
  tk_texture t;
  CHECK_OK(tk_texture_cube_from_chains(NULL, faces, NULL, &t));
  tk_sampler s = sampler(TK_SAMPLE_LINEAR, TK_SAMPLE_LINEAR, TK_WRAP_CLAMP, TK_WRAP_CLAMP);
  int edges = 0;
  for (int a = 0; a < 6; a++)
    for (int b = a + 1; b < 6; b++) {
      if (a / 2 == b / 2) continue; /* opposite faces share no edge */
      edges++;
      /* a direction on the edge between faces a and b: both major axes 1 */
      float d[3] = {0.3f, 0.3f, 0.3f};
      d[a / 2] = a % 2 ? -1.0f : 1.0f;
      d[b / 2] = b % 2 ? -1.0f : 1.0f;
      for (int side = 0; side < 2; side++) {
        float e[3] = {d[0], d[1], d[2]};
        const int axis = side ? b / 2 : a / 2;
        e[axis] *= 1.0f + 1e-5f; /* just inside face a (side 0) or b (side 1) */
        int32_t f;
        float ss, tt;
        tk_cube_face_st(e, &f, &ss, &tt);
        CHECK_INT(f, side ? b : a);
        float out[4];
        tk_texture_sample_cube(&t, &s, e, 0, out);
        /* half a texel from the edge: the footprint is half each face */
        CHECK_NEAR(out[0], 0.5 * (a + 1) + 0.5 * (b + 1), 1e-3);
      }
    }
  CHECK_INT(edges, 12);
  /* nearest, inside a face: that face */
  tk_sampler n = sampler(TK_SAMPLE_NEAREST, TK_SAMPLE_NEAREST, TK_WRAP_CLAMP, TK_WRAP_CLAMP);
  for (int f = 0; f < 6; f++) {
    float d[3], out[4];
    tk_cube_face_dir(f, 0.99f, 0.01f, d);
    tk_texture_sample_cube(&t, &n, d, 0, out);
    CHECK(out[0] == f + 1);
  }
  tk_texture_free(NULL, &t);
  for (int f = 0; f < 6; f++) tk_mip_chain_free(NULL, &ch[f]);
}

/* A direction-coded cube (each texel stores the direction through its
 * centre): bilinear samples return the direction within a fraction of a
 * texel everywhere, across edges and corners included. */
TEST(cube_direction_coded) {
  const int n = 16;
  tk_mip_chain ch[6];
  for (int f = 0; f < 6; f++) {
    memset(&ch[f], 0, sizeof ch[f]);
    ch[f].num_levels = 1;
    ch[f].levels[0] = make(n, n, 3, TK_FORMAT_F32, TK_COLOR_DATA, TK_ALPHA_NONE);
    for (int y = 0; y < n; y++)
      for (int x = 0; x < n; x++) {
        float d[3];
        tk_cube_face_dir(f, (x + 0.5f) / n, (y + 0.5f) / n, d);
        const float l = sqrtf(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        for (int c = 0; c < 3; c++) fpx(&ch[f].levels[0], x, y)[c] = d[c] / l;
      }
  }
  const tk_mip_chain *faces[6] = {&ch[0], &ch[1], &ch[2], &ch[3], &ch[4], &ch[5]};
  tk_texture t;
  CHECK_OK(tk_texture_cube_from_chains(NULL, faces, NULL, &t));
  tk_sampler s = sampler(TK_SAMPLE_LINEAR, TK_SAMPLE_LINEAR, TK_WRAP_CLAMP, TK_WRAP_CLAMP);
  double worst = 0;
  uint32_t r = 12345;
  for (int k = 0; k < 20000; k++) {
    float d[3];
    for (int c = 0; c < 3; c++) {
      r = r * 1664525u + 1013904223u;
      d[c] = (float)((r >> 8) / 8388608.0 - 1.0);
    }
    if (k % 4 == 0) d[k / 4 % 3] = d[(k / 4 + 1) % 3] * (k % 8 ? 1 : -1); /* many on edges */
    const float l = sqrtf(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    if (l < 1e-3f) continue;
    float out[4];
    tk_texture_sample_cube(&t, &s, d, 0, out);
    const float ol = sqrtf(out[0] * out[0] + out[1] * out[1] + out[2] * out[2]);
    double dot = (out[0] * d[0] + out[1] * d[1] + out[2] * d[2]) / (ol * l);
    worst = fmax(worst, acos(fmin(1.0, dot)));
  }
  /* a texel spans up to 2 / n radians; bilinear on the sphere errs far less */
  CHECK(worst < 0.25 * 2.0 / n);
  tk_texture_free(NULL, &t);
  for (int f = 0; f < 6; f++) tk_mip_chain_free(NULL, &ch[f]);
}

TEST(cube_lod_from_derivatives) {
  tk_mip_chain ch[6];
  constant_cube(64, ch);
  for (int f = 0; f < 6; f++) /* level k holds 10 k + face: the level shows */
    for (int k = 0; k < 3; k++) {
      const tk_image *l = &ch[f].levels[k];
      for (int y = 0; y < l->height; y++)
        for (int x = 0; x < l->width; x++) *fpx(l, x, y) = (float)(10 * k + f);
    }
  const tk_mip_chain *faces[6] = {&ch[0], &ch[1], &ch[2], &ch[3], &ch[4], &ch[5]};
  tk_texture t;
  CHECK_OK(tk_texture_cube_from_chains(NULL, faces, NULL, &t));
  tk_sampler s = sampler(TK_SAMPLE_NEAREST_MIPMAP_LINEAR, TK_SAMPLE_NEAREST, TK_WRAP_CLAMP, TK_WRAP_CLAMP);
  /* at the centre of +Z, a step of 2/64 in x (one texel: s moves by 1/64)
   * is lambda 0; of 4 texels, lambda 2 */
  const float d[3] = {0, 0, 1}, one[3] = {2.0f / 64, 0, 0}, up[3] = {0, 2.0f / 64, 0};
  const float four[3] = {8.0f / 64, 0, 0}, two[3] = {0, 4.0f / 64, 0};
  float out[4];
  tk_texture_sample_cube_grad(&t, &s, d, one, up, out);
  CHECK_NEAR(out[0], 4, 1e-5);
  tk_texture_sample_cube_grad(&t, &s, d, four, up, out);
  CHECK_NEAR(out[0], 20 + 4, 1e-5);
  tk_texture_sample_cube_grad(&t, &s, d, one, two, out); /* lambda 1 */
  CHECK_NEAR(out[0], 10 + 4, 1e-5);
  /* the same through the direction's length: d * 3, derivatives * 3 */
  const float d3[3] = {0, 0, 3}, one3[3] = {6.0f / 64, 0, 0}, two3[3] = {0, 12.0f / 64, 0};
  tk_texture_sample_cube_grad(&t, &s, d3, one3, two3, out);
  CHECK_NEAR(out[0], 10 + 4, 1e-4);
  tk_texture_free(NULL, &t);
  for (int f = 0; f < 6; f++) tk_mip_chain_free(NULL, &ch[f]);
}

static void tmp_path(char *buf, size_t n, const char *name) {
  const char *t = getenv("TK_TEST_TMP");
  snprintf(buf, n, "%s/texture_%s", t && *t ? t : "/tmp", name);
}

/* A texture straight from a file: a PNG gets its chain made (the levels
 * tk_mip_build makes from the same image), a .tx is read with every level
 * it stores. */
TEST(texture_read_from_files) {
  SKIP_UNLESS(tk_io_has_images(), "OpenImageIO bridge (.tx reading)");
  tk_image img = make(40, 24, 4, TK_FORMAT_U8, TK_COLOR_SRGB, TK_ALPHA_STRAIGHT);
  for (int y = 0; y < 24; y++)
    for (int x = 0; x < 40; x++) {
      uint8_t *p = (uint8_t *)tk_image_row(&img, y) + 4 * x;
      p[0] = (uint8_t)(x * 6), p[1] = (uint8_t)(y * 10), p[2] = (uint8_t)(x ^ y), p[3] = (uint8_t)(255 - x);
    }
  char png[512], tx[512];
  tmp_path(png, sizeof png, "in.png");
  tmp_path(tx, sizeof tx, "in.tx");
  CHECK_OK(tk_image_write(NULL, png, &img, NULL));
  tk_mip_chain c;
  CHECK_OK(tk_mip_build(NULL, &img, NULL, &c));
  CHECK_OK(tk_mip_write(NULL, tx, &c, NULL));
  tk_texture want, got;
  CHECK_OK(tk_texture_from_chain(NULL, &c, NULL, &want));
  const char *files[2] = {png, tx};
  tk_sampler tri = sampler(TK_SAMPLE_LINEAR_MIPMAP_LINEAR, TK_SAMPLE_LINEAR, TK_WRAP_REPEAT, TK_WRAP_REPEAT);
  for (int f = 0; f < 2; f++) {
    CHECK_OK(tk_texture_read(NULL, files[f], NULL, &got));
    CHECK_INT(got.num_levels, c.num_levels);
    CHECK(!got.borrowed);
    CHECK_INT(got.levels[0].format, TK_FORMAT_U8);
    for (int k = 0; k < 300; k++) {
      const float u = (float)(k * 0.031), v = (float)(k * 0.017), lambda = (float)(k % 60) / 10;
      float a[4], b[4];
      tk_texture_sample(&want, &tri, u, v, lambda, a);
      tk_texture_sample(&got, &tri, u, v, lambda, b);
      for (int ch = 0; ch < 4; ch++) CHECK_NEAR(b[ch], a[ch], 1e-6);
    }
    tk_texture_free(NULL, &got);
  }
  CHECK_STATUS(tk_texture_read(NULL, "/nonexistent/x.png", NULL, &got), TK_ERR_NOT_FOUND);
  CHECK(got.levels == NULL);
  tk_texture_free(NULL, &want);
  tk_mip_chain_free(NULL, &c);
  tk_image_free(NULL, &img);
}

TEST(names) {
  tk_sample_filter f;
  CHECK_OK(tk_sample_filter_parse("trilinear", &f));
  CHECK_INT(f, TK_SAMPLE_LINEAR_MIPMAP_LINEAR);
  for (int k = 0; k < TK_SAMPLE_FILTER_COUNT; k++) {
    CHECK_OK(tk_sample_filter_parse(tk_sample_filter_name((tk_sample_filter)k), &f));
    CHECK_INT(f, k);
  }
  CHECK_STATUS(tk_sample_filter_parse("anisotropic", &f), TK_ERR_UNSUPPORTED);
  tk_sampler g = tk_sampler_gl();
  CHECK_INT(g.min_filter, TK_SAMPLE_NEAREST_MIPMAP_LINEAR);
  CHECK_INT(g.mag_filter, TK_SAMPLE_LINEAR);
  CHECK_INT(g.wrap_s, TK_WRAP_REPEAT);
}

TEST_MAIN()
