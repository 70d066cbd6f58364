/* Prefiltered environments (lib/env/sh.c, prefilter.c): spherical
 * harmonics against analytic ones, across layouts and under rotation; the
 * irradiance cube from them against brute force on real panoramas; glossy
 * levels (GGX, Phong): constants kept, roughness 0 the source, energy kept,
 * a sun without fireflies, the same bytes on 1 and 3 threads, continuous
 * face edges. */
#include "tk_test.h"

#include "texkit/texkit.h"

#include <stdint.h>
#include <time.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

static tk_image make_f32(int w, int h, int ch) {
  tk_image img;
  CHECK_OK(tk_image_alloc(NULL, w, h, ch, TK_FORMAT_F32, &img));
  img.colorspace = TK_COLOR_LINEAR, img.alpha = TK_ALPHA_NONE;
  return img;
}

static float *fpx(const tk_image *img, int x, int y) {
  return (float *)tk_image_row(img, y) + (size_t)x * img->channels;
}

typedef void (*radiance_fn)(const double d[3], float v[3]);

/* A lat-long of height h whose texels hold fn of their direction. */
static tk_env latlong_of(int32_t h, radiance_fn fn) {
  tk_env e = {TK_ENV_LATLONG, {{0}}};
  e.faces[0] = make_f32(2 * h, h, 3);
  for (int j = 0; j < h; j++)
    for (int i = 0; i < 2 * h; i++) {
      double d[3];
      tk_env_to_dir(TK_ENV_LATLONG, 0, (i + 0.5) / (2 * h), (j + 0.5) / h, d);
      fn(d, fpx(&e.faces[0], i, j));
    }
  return e;
}

/* Six GL faces of size n holding fn of their texels' directions. */
static tk_env faces_of(int32_t n, radiance_fn fn) {
  tk_env e = {TK_ENV_FACES, {{0}}};
  for (int f = 0; f < 6; f++) {
    e.faces[f] = make_f32(n, n, 3);
    for (int j = 0; j < n; j++)
      for (int i = 0; i < n; i++) {
        double d[3];
        tk_env_to_dir(TK_ENV_FACES, f, (i + 0.5) / n, (j + 0.5) / n, d);
        const double l = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        d[0] /= l, d[1] /= l, d[2] /= l;
        fn(d, fpx(&e.faces[f], i, j));
      }
  }
  return e;
}

static void env_free(tk_env *e) {
  for (int f = 0; f < 6; f++) tk_image_free(NULL, &e->faces[f]);
}

static void constant_fn(const double d[3], float v[3]) {
  (void)d;
  v[0] = 0.25f, v[1] = 2.0f, v[2] = 7.0f;
}
static void one_plus_y(const double d[3], float v[3]) { v[0] = v[1] = v[2] = (float)(1 + d[1]); }
/* smooth, with every band: a warm lobe toward +X, a blue sky */
static void smooth_fn(const double d[3], float v[3]) {
  v[0] = (float)(exp(2 * d[0]) + d[2] * d[2]);
  v[1] = (float)(1 + 0.5 * d[1] + d[0] * d[2]);
  v[2] = (float)(2 + d[1] + 0.3 * d[2]);
}

static uint32_t rng = 7;
static double rnd(void) {
  rng = rng * 1664525u + 1013904223u;
  return (rng >> 8) / 16777216.0;
}

/* The texels' solid angles of every layout sum to 4 pi. */
TEST(solid_angles_sum_to_4pi) {
  const int32_t n = 32;
  for (int l = 0; l < TK_ENV_LAYOUT_COUNT; l++) {
    const int nf = tk_env_faces((tk_env_layout)l);
    int32_t x, y, w, h;
    tk_env_face_rect((tk_env_layout)l, 0, n, &x, &y, &w, &h);
    if (nf == 6) w = h = n;
    double sum = 0;
    for (int f = 0; f < nf; f++)
      for (int j = 0; j < h; j++)
        for (int i = 0; i < w; i++) sum += tk_env_texel_solid_angle((tk_env_layout)l, f, n, i, j);
    fprintf(stderr, "  %s: %.9f (4 pi %.9f)\n", tk_env_layout_name((tk_env_layout)l), sum, 4 * M_PI);
    CHECK_NEAR(sum, 4 * M_PI, l == TK_ENV_SPHERE ? 0.2 : l == TK_ENV_OCTAHEDRAL ? 1e-6 : 1e-9); /* sphere: texels whose centre is in the disk */
  }
  /* a cube texel is about 4 / (n^2 (1 + a^2 + b^2)^(3/2)) */
  const double a = 2 * (20 + 0.5) / n - 1, b = 2 * (3 + 0.5) / n - 1;
  CHECK_NEAR(tk_env_texel_solid_angle(TK_ENV_FACES, 2, n, 20, 3) / (4.0 / (n * n) * pow(1 + a * a + b * b, -1.5)), 1,
             2e-3);
}

/* A constant L: c[0] = 2 sqrt(pi) L, nothing else, irradiance pi L
 * everywhere, from every layout. */
TEST(sh_of_a_constant) {
  tk_env ll = latlong_of(32, constant_fn);
  const float L[3] = {0.25f, 2.0f, 7.0f};
  for (int l = 0; l < TK_ENV_LAYOUT_COUNT; l++) {
    tk_env e;
    if (l == TK_ENV_LATLONG) e = ll;
    else CHECK_OK(tk_env_convert(NULL, &ll, (tk_env_layout)l, NULL, &e));
    tk_env_sh sh;
    CHECK_OK(tk_env_sh_project(NULL, &e, &sh));
    /* GL's sphere map crams -Z into its rim: only there is the constant off */
    const double tol = l == TK_ENV_SPHERE ? 6e-2 : 1e-5;
    double worst = 0;
    for (int c = 0; c < 3; c++) {
      CHECK_NEAR(sh.c[0][c] / (2 * sqrt(M_PI) * L[c]), 1, 1e-6);
      for (int i = 1; i < 9; i++) worst = fmax(worst, fabs(sh.c[i][c] / L[c]));
    }
    fprintf(stderr, "  %s: bands 1-2 at most %.2e L\n", tk_env_layout_name((tk_env_layout)l), worst);
    CHECK(worst < tol);
    for (int k = 0; k < 100; k++) {
      const double d[3] = {rnd() * 2 - 1, rnd() * 2 - 1, rnd() * 2 - 1};
      double e3[3];
      tk_env_sh_irradiance(&sh, d, e3);
      for (int c = 0; c < 3; c++) CHECK_NEAR(e3[c] / (M_PI * L[c]), 1, 4 * tol);
    }
    if (l != TK_ENV_LATLONG) tk_env_free(NULL, &e);
  }
  env_free(&ll);
}

/* L = 1 + cos(theta) around +Y: c[0] = 2 sqrt(pi), c[1] (y) =
 * 0.488603 * 4 pi / 3, the rest 0; E(n) = pi + 2 pi / 3 n_y. */
TEST(sh_of_one_plus_cos_theta) {
  tk_env e = latlong_of(128, one_plus_y);
  tk_env_sh sh;
  CHECK_OK(tk_env_sh_project(NULL, &e, &sh));
  const double want[9] = {2 * sqrt(M_PI), sqrt(3 / (4 * M_PI)) * 4 * M_PI / 3, 0, 0, 0, 0, 0, 0, 0};
  /* texels are point samples of L: c[1] is off by about var(y) over a
   * texel, (pi / 128)^2 / 12 relative; the other bands vanish */
  for (int i = 0; i < 9; i++) {
    const double tol = i == 1 ? 2e-4 : 1e-6;
    if (fabs(sh.c[i][0] - want[i]) > tol) fprintf(stderr, "  c[%d] %.7f, want %.7f\n", i, sh.c[i][0], want[i]);
    CHECK_NEAR(sh.c[i][0], want[i], tol);
  }
  for (int k = 0; k < 100; k++) {
    double d[3] = {rnd() * 2 - 1, rnd() * 2 - 1, rnd() * 2 - 1}, got[3];
    const double l = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    tk_env_sh_irradiance(&sh, d, got);
    CHECK_NEAR(got[1], M_PI + 2 * M_PI / 3 * d[1] / l, 4e-4);
  }
  env_free(&e);
}

/* The same coefficients from a lat-long and from its conversions. */
TEST(sh_same_from_every_layout) {
  tk_env ll = latlong_of(256, smooth_fn);
  tk_env_sh a;
  CHECK_OK(tk_env_sh_project(NULL, &ll, &a));
  for (int l = 1; l < TK_ENV_LAYOUT_COUNT; l++) {
    tk_env e;
    tk_env_sh b;
    CHECK_OK(tk_env_convert(NULL, &ll, (tk_env_layout)l, NULL, &e));
    CHECK_OK(tk_env_sh_project(NULL, &e, &b));
    double worst = 0;
    for (int i = 0; i < 9; i++)
      for (int c = 0; c < 3; c++) worst = fmax(worst, fabs(a.c[i][c] - b.c[i][c]) / fabs(a.c[0][c]));
    fprintf(stderr, "  %s: worst %.2e of c[0]\n", tk_env_layout_name((tk_env_layout)l), worst);
    CHECK(worst < (l == TK_ENV_SPHERE || l == TK_ENV_OCTAHEDRAL ? 5e-3 : 2e-4));
    tk_env_free(NULL, &e);
  }
  env_free(&ll);
}

/* A panorama turned by 90 degrees of longitude (a quarter of its columns):
 * the band-1 vector (c3, c1, c2) = (x, y, z) turns with it. */
TEST(sh_rotates_with_the_panorama) {
  const int32_t h = 128, w = 2 * h;
  tk_env a = latlong_of(h, smooth_fn), b = latlong_of(h, smooth_fn);
  for (int j = 0; j < h; j++)
    for (int i = 0; i < w; i++)
      for (int c = 0; c < 3; c++) fpx(&b.faces[0], i, j)[c] = fpx(&a.faces[0], (i + w / 4) % w, j)[c];
  tk_env_sh sa, sb;
  CHECK_OK(tk_env_sh_project(NULL, &a, &sa));
  CHECK_OK(tk_env_sh_project(NULL, &b, &sb));
  /* b(lon) = a(lon - pi/2): a's (x, y, z) goes to (z, y, -x) */
  for (int c = 0; c < 3; c++) {
    CHECK_NEAR(sb.c[0][c], sa.c[0][c], 1e-9);
    CHECK_NEAR(sb.c[3][c], sa.c[2][c], 1e-6);  /* x' = z */
    CHECK_NEAR(sb.c[1][c], sa.c[1][c], 1e-6);  /* y' = y */
    CHECK_NEAR(sb.c[2][c], -sa.c[3][c], 1e-6); /* z' = -x */
  }
  CHECK(fabs(sa.c[3][0]) > 0.5); /* the lobe toward +X is there to turn */
  env_free(&a);
  env_free(&b);
}

TEST(sh_json) {
  tk_env_sh sh;
  memset(&sh, 0, sizeof sh);
  sh.c[0][0] = 1.5, sh.c[8][2] = -0.25;
  char buf[2048];
  size_t len = 0;
  CHECK_OK(tk_env_sh_json(&sh, buf, sizeof buf, &len));
  CHECK_INT(len, strlen(buf));
  CHECK(strstr(buf, "\"coefficients\": [\n    [1.5, 0, 0],") != NULL);
  CHECK(strstr(buf, "[0, 0, -0.25]\n  ]") != NULL);
  CHECK(strstr(buf, "\"Y2-2\"") != NULL);
  char small[16];
  size_t need = 0;
  CHECK_STATUS(tk_env_sh_json(&sh, small, sizeof small, &need), TK_ERR_TOO_LARGE);
  CHECK_INT(need, len);
}

static void shared_path(char *buf, size_t n, const char *rel) {
  const char *d = getenv("TK_SHARED_DATA");
  snprintf(buf, n, "%s/%s", d ? d : "../shared/data", rel);
}

/* The irradiance cube from the harmonics against the brute-force sum on a
 * 32^2 cube of each shared panorama. Bands 0-2 of the clamped cosine are
 * off by at most 1/16 of a point light's power (at the light and opposite
 * it), 1/4 of the mean irradiance it gives: so for any environment SH
 * irradiance is within 25% of the mean irradiance of the exact one (27%
 * here: the mean over texels is not weighted by solid angle). Measured:
 * 10-26% at worst, RMS 3-8%. */
TEST(irradiance_cube_sh_against_brute_force) {
  SKIP_UNLESS(tk_io_has_openexr(), "built without OpenEXR");
  const char *names[4] = {"env/forest.exr", "env/city.exr", "env/interior.exr", "env/studio.exr"};
  for (int k = 0; k < 4; k++) {
    char path[1024];
    shared_path(path, sizeof path, names[k]);
    tk_image img;
    CHECK_OK(tk_image_read(NULL, path, &img));
    if (!img.data) continue;
    tk_env src = {TK_ENV_LATLONG, {img}}, a, b;
    tk_env_irradiance_opts o;
    tk_env_irradiance_opts_init(&o);
    o.face_size = 8;
    CHECK_OK(tk_env_irradiance(NULL, &src, &o, &a));
    o.method = TK_ENV_IRRADIANCE_EXACT;
    CHECK_OK(tk_env_irradiance(NULL, &src, &o, &b));
    double worst = 0, mean = 0, meana = 0, se = 0;
    for (int f = 0; f < 6; f++)
      for (int j = 0; j < 8; j++)
        for (int i = 0; i < 8; i++)
          for (int c = 0; c < 3; c++) mean += fpx(&b.faces[f], i, j)[c] / (6 * 64 * 3), meana += fpx(&a.faces[f], i, j)[c] / (6 * 64 * 3);
    for (int f = 0; f < 6; f++)
      for (int j = 0; j < 8; j++)
        for (int i = 0; i < 8; i++)
          for (int c = 0; c < 3; c++)
            worst = fmax(worst, fabs(fpx(&a.faces[f], i, j)[c] - fpx(&b.faces[f], i, j)[c])),
            se += pow(fpx(&a.faces[f], i, j)[c] - fpx(&b.faces[f], i, j)[c], 2) / (6 * 64 * 3);
    fprintf(stderr, "  %s: mean irradiance SH %.4f, ", names[k], meana);
    fprintf(stderr, "brute force %.4f, SH off by at most %.2f%% of it, RMS %.2f%%\n", mean, 100 * worst / mean,
            100 * sqrt(se) / mean);
    CHECK(worst < 0.27 * mean);
    CHECK(sqrt(se) < 0.10 * mean);
    tk_env_free(NULL, &a);
    tk_env_free(NULL, &b);
    tk_image_free(NULL, &img);
  }
}

/* Both methods give pi L for a constant L (the brute force from six faces
 * of its own bin size, so that every bin holds one texel). */
TEST(irradiance_cube_of_a_constant) {
  tk_env ll = latlong_of(32, constant_fn), fc = faces_of(32, constant_fn), a;
  const float L[3] = {0.25f, 2.0f, 7.0f};
  for (int k = 0; k < 4; k++) { /* SH, brute force; E, then E / pi (opts.radiance: L itself) */
    const int m = k & 1, radiance = k >> 1;
    tk_env_irradiance_opts o;
    tk_env_irradiance_opts_init(&o);
    o.method = (tk_env_irradiance_method)m;
    o.radiance = radiance;
    CHECK_OK(tk_env_irradiance(NULL, m ? &fc : &ll, &o, &a));
    CHECK_INT(a.faces[0].width, 32);
    double worst = 0;
    const double scale = radiance ? 1 : M_PI;
    for (int f = 0; f < 6; f++)
      for (int j = 0; j < 32; j++)
        for (int i = 0; i < 32; i++)
          for (int c = 0; c < 3; c++) worst = fmax(worst, fabs(fpx(&a.faces[f], i, j)[c] / (scale * L[c]) - 1));
    fprintf(stderr, "  %s%s: off by %.2e relative\n", m ? "brute force" : "SH", radiance ? ", E / pi" : "", worst);
    CHECK(worst < (m ? 1e-4 : 1e-6)); /* SH: float precision; brute force: the horizon's kink */
    tk_env_free(NULL, &a);
  }
  tk_test_log log = {{0}, 0, 0};
  tk_ctx ctx = tk_test_ctx(&log);
  tk_env_irradiance_opts bad;
  tk_env_irradiance_opts_init(&bad);
  bad.radiance = 2;
  CHECK_STATUS(tk_env_irradiance(&ctx, &ll, &bad, &a), TK_ERR_INVALID_ARG);
  CHECK(strstr(log.text, "opts.radiance 2") != NULL);
  env_free(&ll);
  env_free(&fc);
}

/* ---- glossy levels ---- */

/* The solid-angle-weighted mean of channel c of level k of six chains. */
static double level_mean(const tk_mip_chain *ch, int k, int c) {
  const int32_t n = ch[0].levels[k].width;
  double sum = 0, w = 0;
  for (int f = 0; f < 6; f++)
    for (int j = 0; j < n; j++)
      for (int i = 0; i < n; i++) {
        const double om = tk_env_texel_solid_angle(TK_ENV_FACES, f, n, i, j);
        sum += om * fpx(&ch[f].levels[k], i, j)[c], w += om;
      }
  return sum / w;
}

static void chains_free(tk_mip_chain *ch) {
  for (int f = 0; f < 6; f++) tk_mip_chain_free(NULL, &ch[f]);
}

/* a sky, and a sun of 3 x 3 texels of a 64^2 face toward (0.3, 0.4, 1) */
static tk_env sky_with_sun(int32_t n, float sun) {
  tk_env e = faces_of(n, smooth_fn);
  const int32_t ci = (int32_t)(0.65 * n), cj = (int32_t)(0.3 * n);
  for (int j = cj - 1; j <= cj + 1; j++)
    for (int i = ci - 1; i <= ci + 1; i++)
      for (int c = 0; c < 3; c++) fpx(&e.faces[4], i, j)[c] += sun;
  return e;
}

/* A constant stays constant at every level, for both lobes. */
TEST(prefilter_constant_stays_constant) {
  tk_env e = faces_of(32, constant_fn);
  const float L[3] = {0.25f, 2.0f, 7.0f};
  for (int lobe = 0; lobe < TK_ENV_LOBE_COUNT; lobe++) {
    tk_env_prefilter_opts o;
    tk_env_prefilter_opts_init(&o);
    o.lobe = (tk_env_lobe)lobe;
    tk_mip_chain ch[6];
    CHECK_OK(tk_env_prefilter(NULL, &e, &o, ch));
    CHECK_INT(ch[0].num_levels, 6);
    double worst = 0;
    for (int k = 0; k < ch[0].num_levels; k++)
      for (int f = 0; f < 6; f++) {
        const tk_image *im = &ch[f].levels[k];
        CHECK_INT(im->width, 32 >> k);
        for (int j = 0; j < im->height; j++)
          for (int i = 0; i < im->width; i++)
            for (int c = 0; c < 3; c++) worst = fmax(worst, fabs(fpx(im, i, j)[c] / L[c] - 1));
      }
    fprintf(stderr, "  %s: off by %.2e\n", tk_env_lobe_name((tk_env_lobe)lobe), worst);
    CHECK(worst < 1e-5);
    chains_free(ch);
  }
  env_free(&e);
}

/* Roughness 0 (GGX) is the source itself at matching size; a Phong
 * exponent of 1e5 (a lobe of ~0.005 rad, a tenth of a texel, spread over
 * the texel) gives each texel within the range of its neighbours'
 * differences from it (the bilinear error). */
TEST(prefilter_mirror_is_the_source) {
  tk_env e = faces_of(32, smooth_fn);
  for (int lobe = 0; lobe < TK_ENV_LOBE_COUNT; lobe++) {
    tk_env_prefilter_opts o;
    tk_env_prefilter_opts_init(&o);
    o.lobe = (tk_env_lobe)lobe;
    o.levels = 1;
    const float ex[1] = {1e5f};
    if (lobe == TK_ENV_LOBE_PHONG) o.exponent = ex;
    tk_mip_chain ch[6];
    CHECK_OK(tk_env_prefilter(NULL, &e, &o, ch));
    double worst = 0;
    int bad = 0;
    for (int f = 0; f < 6; f++)
      for (int j = 1; j < 31; j++)
        for (int i = 1; i < 31; i++)
          for (int c = 0; c < 3; c++) {
            const double v = fpx(&ch[f].levels[0], i, j)[c], sv = fpx(&e.faces[f], i, j)[c];
            const double nb = fmax(fmax(fabs(fpx(&e.faces[f], i - 1, j)[c] - sv), fabs(fpx(&e.faces[f], i + 1, j)[c] - sv)),
                                   fmax(fabs(fpx(&e.faces[f], i, j - 1)[c] - sv), fabs(fpx(&e.faces[f], i, j + 1)[c] - sv)));
            worst = fmax(worst, fabs(v - sv));
            if (lobe == TK_ENV_LOBE_PHONG && fabs(v - sv) > 0.5 * nb + 1e-5) bad++;
          }
    fprintf(stderr, "  %s: off by %.2e at most, %d texels beyond half their neighbours' differences\n",
            tk_env_lobe_name((tk_env_lobe)lobe), worst, bad);
    if (lobe == TK_ENV_LOBE_GGX) CHECK(worst < 1e-5); /* values 0.3 .. 8 */
    CHECK_INT(bad, 0);
    chains_free(ch);
  }
  env_free(&e);
}

/* The solid-angle mean is kept within 1% at every level, a sun of 10% of
 * the energy in 9 texels included; 2.5% at the level of 4^2 faces (2.1%
 * measured; below 0.4% at every other level). */
TEST(prefilter_keeps_energy) {
  tk_env e = sky_with_sun(64, 500);
  tk_mip_chain src[6];
  for (int f = 0; f < 6; f++) {
    src[f].num_levels = 1;
    src[f].levels[0] = e.faces[f];
  }
  for (int lobe = 0; lobe < TK_ENV_LOBE_COUNT; lobe++) {
    tk_env_prefilter_opts o;
    tk_env_prefilter_opts_init(&o);
    o.lobe = (tk_env_lobe)lobe;
    tk_mip_chain ch[6];
    CHECK_OK(tk_env_prefilter(NULL, &e, &o, ch));
    for (int c = 0; c < 3; c++) {
      const double m0 = level_mean(src, 0, c);
      for (int k = 0; k < ch[0].num_levels; k++) {
        const double m = level_mean(ch, k, c);
        /* faces of 4^2 read the source's 4^2 level, where the seamless
         * filter's stand-ins across the edges move ~2% of the sun */
        const double tol = ch[0].levels[k].width == 4 ? 0.025 : 0.01;
        if (fabs(m / m0 - 1) > tol || c == 0)
          fprintf(stderr, "  %s level %d channel %d: mean %.5f, source %.5f (%+.3f%%)\n",
                  tk_env_lobe_name((tk_env_lobe)lobe), k, c, m, m0, 100 * (m / m0 - 1));
        CHECK_NEAR(m / m0, 1, tol);
      }
    }
    chains_free(ch);
  }
  env_free(&e);
}

/* A single bright texel (1000 on a black 64^2 cube): at every level of
 * 8^2 or more whose lobe spans a few texels, a smooth lobe. No texel stands
 * above all four of its neighbours by more than 25% except the peak (a
 * firefly would), and the mean over rings around the sun (1.5 texels wide)
 * falls monotonically (within 5%) until it is 1e-3 of the peak. */
TEST(prefilter_sun_without_fireflies) {
  const int32_t n = 64;
  tk_env e = faces_of(n, constant_fn);
  for (int f = 0; f < 6; f++)
    for (int j = 0; j < n; j++)
      for (int i = 0; i < n; i++)
        for (int c = 0; c < 3; c++) fpx(&e.faces[f], i, j)[c] = 0;
  const int32_t si = 41, sj = 20;
  for (int c = 0; c < 3; c++) fpx(&e.faces[4], si, sj)[c] = 1000;
  float sd[3];
  tk_cube_face_dir(4, (si + 0.5f) / n, (sj + 0.5f) / n, sd);
  const double sl = sqrt(sd[0] * sd[0] + sd[1] * sd[1] + sd[2] * sd[2]);
  for (int lobe = 0; lobe < TK_ENV_LOBE_COUNT; lobe++) {
    tk_env_prefilter_opts o;
    tk_env_prefilter_opts_init(&o);
    o.lobe = (tk_env_lobe)lobe;
    tk_mip_chain ch[6];
    CHECK_OK(tk_env_prefilter(NULL, &e, &o, ch));
    for (int k = 1; k < ch[0].num_levels && ch[0].levels[k].width >= 8; k++) {
      const int32_t m = ch[0].levels[k].width;
      const double bw = 1.5 * 2.0 / m; /* radians */
      enum { NB = 256 };
      double bsum[NB] = {0}, peak = 0;
      int bcount[NB] = {0}, spikes = 0;
      for (int f = 0; f < 6; f++)
        for (int j = 0; j < m; j++)
          for (int i = 0; i < m; i++) peak = fmax(peak, fpx(&ch[f].levels[k], i, j)[0]);
      for (int f = 0; f < 6; f++)
        for (int j = 0; j < m; j++)
          for (int i = 0; i < m; i++) {
            const tk_image *im = &ch[f].levels[k];
            const double v = fpx(im, i, j)[0];
            float d[3];
            tk_cube_face_dir(f, (i + 0.5f) / m, (j + 0.5f) / m, d);
            const double dl = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
            const double ang = acos(fmin(1, (d[0] * sd[0] + d[1] * sd[1] + d[2] * sd[2]) / (dl * sl)));
            const int b = (int)(ang / bw);
            if (b < NB) bsum[b] += v, bcount[b]++;
            if (i > 0 && j > 0 && i < m - 1 && j < m - 1 && v > 1e-3 * peak && v < peak) {
              const double nb = fmax(fmax(fpx(im, i - 1, j)[0], fpx(im, i + 1, j)[0]),
                                     fmax(fpx(im, i, j - 1)[0], fpx(im, i, j + 1)[0]));
              if (v > 1.25 * nb) spikes++;
            }
          }
      int rises = 0;
      double last = INFINITY;
      for (int b = 0; b < NB; b++) {
        if (!bcount[b]) continue;
        const double mean = bsum[b] / bcount[b];
        if (mean < 1e-3 * peak) break; /* the far tail */
        if (mean > last * 1.05) rises++;
        last = mean;
      }
      fprintf(stderr, "  %s level %d (%d^2): peak %.3g, %d spikes, %d rises\n", tk_env_lobe_name((tk_env_lobe)lobe),
              k, m, peak, spikes, rises);
      CHECK_INT(spikes, 0);
      CHECK_INT(rises, 0);
    }
    chains_free(ch);
  }
  env_free(&e);
}

/* 1 and 3 threads: the same bytes. */
TEST(prefilter_same_bytes_on_1_and_3_threads) {
  tk_env e = sky_with_sun(64, 200); /* level 1: 6 x 32^2 texels x 29 samples, split */
  for (int lobe = 0; lobe < TK_ENV_LOBE_COUNT; lobe++) {
    tk_mip_chain a[6], b[6];
    tk_env_prefilter_opts o;
    tk_env_prefilter_opts_init(&o);
    o.lobe = (tk_env_lobe)lobe;
    tk_ctx c1, c3;
    tk_ctx_init(&c1);
    tk_ctx_init(&c3);
    c1.threads = 1, c3.threads = 3;
    CHECK_OK(tk_env_prefilter(&c1, &e, &o, a));
    CHECK_OK(tk_env_prefilter(&c3, &e, &o, b));
    for (int f = 0; f < 6; f++)
      for (int k = 0; k < a[f].num_levels; k++)
        CHECK(!memcmp(a[f].levels[k].data, b[f].levels[k].data, tk_image_row_bytes(&a[f].levels[k]) *
                                                                    (size_t)a[f].levels[k].height));
    chains_free(a);
    chains_free(b);
  }
  env_free(&e);
}

static double ang(const float a[3], const float b[3]) {
  const double cx = a[1] * b[2] - a[2] * b[1], cy = a[2] * b[0] - a[0] * b[2], cz = a[0] * b[1] - a[1] * b[0];
  return atan2(sqrt(cx * cx + cy * cy + cz * cz), a[0] * b[0] + a[1] * b[1] + a[2] * b[2]);
}

/* Across each of the 12 edges, the texels on either side differ no more
 * than neighbours inside a face do: the slope (per radian) across is
 * within 1.5 times the larger slope beside it on either face. */
TEST(prefilter_face_edges_continuous) {
  tk_env e = faces_of(32, smooth_fn);
  for (int lobe = 0; lobe < TK_ENV_LOBE_COUNT; lobe++) {
    tk_env_prefilter_opts o;
    tk_env_prefilter_opts_init(&o);
    o.lobe = (tk_env_lobe)lobe;
    tk_mip_chain ch[6];
    CHECK_OK(tk_env_prefilter(NULL, &e, &o, ch));
    int bad = 0, pairs = 0;
    for (int k = 1; k < ch[0].num_levels && ch[0].levels[k].width >= 4; k++) {
      const int32_t m = ch[0].levels[k].width;
      for (int f = 0; f < 6; f++)
        for (int side = 0; side < 4; side++)
          for (int q = 0; q < m; q++) {
            const int32_t i = side == 0 ? 0 : side == 1 ? m - 1 : q, j = side == 2 ? 0 : side == 3 ? m - 1 : q;
            const int32_t ii = side == 0 ? 1 : side == 1 ? m - 2 : i, ji = side == 2 ? 1 : side == 3 ? m - 2 : j;
            /* the texel across: through the centre one texel beyond the edge */
            const float s = (i + 0.5f + (side == 0 ? -1 : side == 1 ? 1 : 0)) / m;
            const float t = (j + 0.5f + (side == 2 ? -1 : side == 3 ? 1 : 0)) / m;
            float d[3], gs, gt, d2[3], d0[3], di[3];
            int32_t g;
            tk_cube_face_dir(f, (i + 0.5f) / m, (j + 0.5f) / m, d0);
            tk_cube_face_dir(f, (ii + 0.5f) / m, (ji + 0.5f) / m, di);
            tk_cube_face_dir(f, s, t, d);
            tk_cube_face_st(d, &g, &gs, &gt);
            CHECK(g != f);
            int32_t gi = (int32_t)(gs * m), gj = (int32_t)(gt * m);
            gi = gi < 0 ? 0 : gi >= m ? m - 1 : gi, gj = gj < 0 ? 0 : gj >= m ? m - 1 : gj;
            /* and the one after it on g, away from the edge it lies on */
            const float e4[4] = {gs, 1 - gs, gt, 1 - gt};
            int near = 0;
            for (int q2 = 1; q2 < 4; q2++)
              if (e4[q2] < e4[near]) near = q2;
            const int32_t hi = near == 0 ? gi + 1 : near == 1 ? gi - 1 : gi, hj = near == 2 ? gj + 1 : near == 3 ? gj - 1 : gj;
            const int32_t g2 = g;
            tk_cube_face_dir(g, (gi + 0.5f) / m, (gj + 0.5f) / m, d);
            tk_cube_face_dir(g, (hi + 0.5f) / m, (hj + 0.5f) / m, d2);
            for (int c = 0; c < 3; c++) {
              const double a = fpx(&ch[f].levels[k], i, j)[c], ai = fpx(&ch[f].levels[k], ii, ji)[c];
              const double b = fpx(&ch[g].levels[k], gi, gj)[c], bi = fpx(&ch[g2].levels[k], hi, hj)[c];
              /* the slope across the edge (per radian between the texel
               * centres) is no more than 1.5 times the slopes beside it, on
               * either face */
              if (fabs(a - b) > ang(d0, d) * 1.5 * fmax(fabs(a - ai) / ang(d0, di), fabs(b - bi) / ang(d, d2)) +
                                    2e-3 * fabs(a)) {
                if (bad < 8)
                  fprintf(stderr, "  level %d c%d face %d (%d,%d) %.5f inward %.5f | face %d (%d,%d) %.5f, then face %d (%d,%d) %.5f\n",
                          k, c, f, i, j, a, ai, g, gi, gj, b, g2, hi, hj, bi);
                bad++;
              }
              pairs++;
            }
          }
    }
    if (bad) fprintf(stderr, "  %s: %d of %d edge pairs jump\n", tk_env_lobe_name((tk_env_lobe)lobe), bad, pairs);
    CHECK_INT(bad, 0);
    chains_free(ch);
  }
  env_free(&e);
}

/* NaN and infinite values are refused, counted, by every call that
 * integrates or filters (a NaN in the SH made invalid JSON): in a float
 * lat-long and in half faces; finite values pass. */
TEST(nan_and_inf_refused_with_their_count) {
  tk_test_log log = {{0}, 0, 0};
  tk_ctx ctx = tk_test_ctx(&log);
  tk_env ll = latlong_of(16, constant_fn), faces = faces_of(8, constant_fn), out;
  fpx(&ll.faces[0], 3, 5)[1] = NAN;
  fpx(&ll.faces[0], 30, 9)[0] = INFINITY;
  fpx(&ll.faces[0], 31, 9)[2] = -INFINITY;
  for (int f = 0; f < 6; f++) { /* as half */
    tk_image half;
    CHECK_OK(tk_image_convert_new(NULL, &faces.faces[f], TK_FORMAT_F16, 3, TK_COLOR_LINEAR, TK_ALPHA_NONE, &half));
    tk_image_free(NULL, &faces.faces[f]);
    faces.faces[f] = half;
  }
  ((uint16_t *)tk_image_row(&faces.faces[3], 6))[3 * 2] = 0x7e00; /* a half NaN */
  tk_env_sh sh;
  tk_mip_chain ch[6];
  for (int k = 0; k < 2; k++) {
    const tk_env *e = k ? &faces : &ll;
    const char *want = k ? "1 values are NaN or infinite (the first in face 3 at x 2, y 6)"
                         : "3 values are NaN or infinite (the first in face 0 at x 3, y 5)";
    log.text[0] = 0;
    CHECK_STATUS(tk_env_convert(&ctx, e, TK_ENV_CUBE, NULL, &out), TK_ERR_INVALID_ARG);
    CHECK(strstr(log.text, want) != NULL);
    log.text[0] = 0;
    CHECK_STATUS(tk_env_sh_project(&ctx, e, &sh), TK_ERR_INVALID_ARG);
    CHECK(strstr(log.text, want) != NULL);
    log.text[0] = 0;
    CHECK_STATUS(tk_env_irradiance(&ctx, e, NULL, &out), TK_ERR_INVALID_ARG);
    CHECK(strstr(log.text, want) != NULL);
    log.text[0] = 0;
    CHECK_STATUS(tk_env_prefilter(&ctx, e, NULL, ch), TK_ERR_INVALID_ARG);
    CHECK(strstr(log.text, want) != NULL);
  }
  fpx(&ll.faces[0], 3, 5)[1] = fpx(&ll.faces[0], 30, 9)[0] = fpx(&ll.faces[0], 31, 9)[2] = 1e30f;
  CHECK_OK(tk_env_sh_project(&ctx, &ll, &sh));
  CHECK_OK(tk_env_convert(&ctx, &ll, TK_ENV_CUBE, NULL, &out));
  tk_env_free(NULL, &out);
  env_free(&ll);
  env_free(&faces);
}

TEST(prefilter_options_checked) {
  tk_test_log log = {{0}, 0, 0};
  tk_ctx ctx = tk_test_ctx(&log);
  tk_env e = faces_of(8, constant_fn);
  tk_mip_chain ch[6];
  tk_env_prefilter_opts o;
  tk_env_prefilter_opts_init(&o);
  o.lobe = (tk_env_lobe)7;
  CHECK_STATUS(tk_env_prefilter(&ctx, &e, &o, ch), TK_ERR_INVALID_ARG);
  CHECK(strstr(log.text, "opts.lobe 7") != NULL);
  tk_env_prefilter_opts_init(&o);
  const float r[4] = {0, 0.5f, 2, 1};
  o.roughness = r;
  CHECK_STATUS(tk_env_prefilter(&ctx, &e, &o, ch), TK_ERR_INVALID_ARG);
  CHECK(strstr(log.text, "opts.roughness[2]") != NULL);
  tk_env_prefilter_opts_init(&o);
  o.levels = 5;
  CHECK_STATUS(tk_env_prefilter(&ctx, &e, &o, ch), TK_ERR_INVALID_ARG);
  CHECK(strstr(log.text, "opts.levels 5") != NULL);
  tk_env_prefilter_opts_init(&o);
  o.samples = -1;
  CHECK_STATUS(tk_env_prefilter(&ctx, &e, &o, ch), TK_ERR_INVALID_ARG);
  CHECK(strstr(log.text, "opts.samples") != NULL);
  tk_env_lobe l;
  CHECK_OK(tk_env_lobe_parse("phong", &l));
  CHECK_INT(l, TK_ENV_LOBE_PHONG);
  CHECK_STATUS(tk_env_lobe_parse("blinn", &l), TK_ERR_UNSUPPORTED);
  env_free(&e);
}

/* The speed goal: a GGX prefilter of a 256^2 cube with all its
 * mips in under 1 s of CPU (printed, not checked: machines differ). */
TEST(prefilter_256_cpu_seconds) {
  tk_env e = sky_with_sun(256, 500);
  tk_env_prefilter_opts o;
  tk_env_prefilter_opts_init(&o);
  tk_mip_chain ch[6];
  tk_ctx c1;
  tk_ctx_init(&c1);
  c1.threads = 1;
  for (int m = 256; m >= 64; m /= 2) {
    o.samples = m;
    const clock_t t0 = clock();
    CHECK_OK(tk_env_prefilter(&c1, &e, &o, ch));
    const double sec = (double)(clock() - t0) / CLOCKS_PER_SEC;
    fprintf(stderr, "  GGX, 256^2 faces, %d levels, %d samples (the default 256), 1 thread: %.3f s of CPU\n",
            ch[0].num_levels, m, sec);
    chains_free(ch);
  }
  env_free(&e);
}

TEST_MAIN()
