/* Conversions between environment layouts (env.h): every output texel's
 * centre as a direction, sampled bilinearly from the source through the
 * sampler (lib/texture): cube layouts as one seamless GL cube texture, the
 * others as 2D textures (the lat-long wrapping around); an output texel
 * wider than a source texel integrates its footprint, weighted by solid
 * angle. */
#include "internal.h"
#include "env_internal.h"
#include "texkit/env.h"
#include "texkit/mip.h"
#include "texkit/texture.h"

#include <math.h>
#include <string.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

void tk_env_free(const tk_ctx *ctx, tk_env *env) {
  if (!env) return;
  for (int f = 0; f < 6; f++) tk_image_free(ctx, &env->faces[f]);
  memset(env, 0, sizeof *env);
}

static int is_cube(tk_env_layout l) { return tk_env_faces(l) == 6; }



/* The resolution of a layout as a cube face size, and back. */
static int32_t as_face(tk_env_layout l, int32_t n) {
  return is_cube(l) ? n : (n + 1) / 2; /* lat-long height 2n; sphere and octahedral side 2n */
}
static int32_t from_face(tk_env_layout l, int32_t n) { return is_cube(l) ? n : 2 * n; }

int32_t tk_env_default_size(tk_env_layout from, const tk_image *src_face0, tk_env_layout to) {
  const int32_t n = src_face0 ? tk__env_n(from, src_face0) : 0;
  return n ? from_face(to, as_face(from, n)) : 0;
}

/* A float data copy of a sub-rectangle of a picture (its own buffer). */
static tk_status crop_float(const tk_ctx *ctx, const tk_image *p, int32_t x, int32_t y, int32_t w, int32_t h,
                            tk_image *out) {
  tk_image view = *p;
  view.data = (uint8_t *)p->data + (size_t)y * tk_image_stride(p) + (size_t)x * p->channels * tk_format_size(p->format);
  view.width = w, view.height = h, view.stride = tk_image_stride(p);
  view.colorspace = TK_COLOR_DATA, view.alpha = TK_ALPHA_NONE; /* converted as stored */
  return tk_image_convert_new(ctx, &view, TK_FORMAT_F32, p->channels, TK_COLOR_DATA, TK_ALPHA_NONE, out);
}

/* What the conversion samples: a GL cube texture or a 2D texture. */
typedef struct source {
  tk_env_layout layout;
  tk_texture tex;
  tk_mip_chain chains[6];
  int nchains;
  tk_sampler sampler; /* bilinear (or nearest with opts.nearest) */
  /* a lat-long source's rows averaged across columns: rows[k] has
   * max(1, w >> k) columns, each the mean of its share of a row (every
   * texel of a row has one solid angle: exact in energy); rows[0] is the
   * level-0 picture, borrowed from chains[0] */
  tk_image rows[16];
  int nrows;
} source;

static void source_free(const tk_ctx *ctx, source *s) {
  for (int k = 1; k < s->nrows; k++) tk_image_free(ctx, &s->rows[k]);
  tk_texture_free(ctx, &s->tex);
  for (int f = 0; f < s->nchains; f++) tk_mip_chain_free(ctx, &s->chains[f]);
  memset(s, 0, sizeof *s);
}

/* A one-level "chain" holding img (taken: freed with the chain), so that a
 * texture can borrow it. */
static void chain_of(tk_image *img, tk_mip_chain *out) {
  memset(out, 0, sizeof *out);
  out->num_levels = 1;
  out->levels[0] = *img;
  memset(img, 0, sizeof *img);
}

/* The source as a texture of its level 0 alone (a footprint is integrated
 * by the caller, not read from a mip chain: a box mip of a lat-long counts
 * the thin texels near the poles as much as the equator's). */
static tk_status source_make(const tk_ctx *ctx, const tk_env *env, int32_t n, int nearest, source *s) {
  memset(s, 0, sizeof *s);
  s->layout = env->layout;
  s->sampler.min_filter = s->sampler.mag_filter = nearest ? TK_SAMPLE_NEAREST : TK_SAMPLE_LINEAR;
  tk_status st = TK_OK;
  tk_texture_opts to;
  tk_texture_opts_init(&to);
  to.borrow = 1; /* the chains are ours and outlive the texture */
  if (is_cube(env->layout)) {
    /* the six GL faces, texel for texel (every layout's faces sample the
     * same n x n grid of directions, flipped or turned) */
    for (int f = 0; f < 6 && !st; f++) {
      tk_image face;
      if ((st = tk_image_alloc(ctx, n, n, env->faces[0].channels, TK_FORMAT_F32, &face))) break;
      face.colorspace = TK_COLOR_DATA, face.alpha = TK_ALPHA_NONE;
      tk_image src_faces[6];
      for (int g = 0; g < 6; g++) {
        const tk_image *pic = &env->faces[env->layout == TK_ENV_FACES ? g : 0];
        int32_t x, y, w, h;
        tk_env_face_rect(env->layout, g, n, &x, &y, &w, &h);
        src_faces[g] = *pic;
        src_faces[g].data = (uint8_t *)pic->data + (size_t)y * tk_image_stride(pic) +
                            (size_t)x * pic->channels * tk_format_size(pic->format);
        src_faces[g].width = src_faces[g].height = n;
        src_faces[g].stride = tk_image_stride(pic);
        src_faces[g].colorspace = TK_COLOR_DATA, src_faces[g].alpha = TK_ALPHA_NONE;
      }
      tk__conv *conv = NULL;
      if ((st = tk__conv_new(ctx, &src_faces[0], &face, &conv))) {
        tk_image_free(ctx, &face);
        break;
      }
      float scratch[8 * 4];
      for (int32_t j = 0; j < n; j++)
        for (int32_t i = 0; i < n; i++) {
          double d[3], fs, ft;
          int g;
          tk_env_to_dir(TK_ENV_FACES, f, (i + 0.5) / n, (j + 0.5) / n, d);
          tk_env_from_dir(env->layout, d, &g, &fs, &ft);
          int32_t si = (int32_t)floor(fs * n), sj = (int32_t)floor(ft * n);
          si = si < 0 ? 0 : si >= n ? n - 1 : si;
          sj = sj < 0 ? 0 : sj >= n ? n - 1 : sj;
          const uint8_t *px = (const uint8_t *)tk_image_row(&src_faces[g], sj) +
                              (size_t)si * src_faces[g].channels * tk_format_size(src_faces[g].format);
          tk__conv_row(conv, px, (float *)tk_image_row(&face, j) + (size_t)i * face.channels, 1, scratch);
        }
      tk__conv_free(ctx, conv);
      chain_of(&face, &s->chains[f]);
      s->nchains = f + 1;
    }
    const tk_mip_chain *faces[6] = {&s->chains[0], &s->chains[1], &s->chains[2],
                                    &s->chains[3], &s->chains[4], &s->chains[5]};
    if (!st) st = tk_texture_cube_from_chains(ctx, faces, &to, &s->tex);
  } else {
    tk_image pic;
    const tk_image *p = &env->faces[0];
    if (!(st = crop_float(ctx, p, 0, 0, p->width, p->height, &pic))) {
      s->sampler.wrap_s = env->layout == TK_ENV_LATLONG ? TK_WRAP_REPEAT : TK_WRAP_CLAMP;
      s->sampler.wrap_t = TK_WRAP_CLAMP;
      chain_of(&pic, &s->chains[0]);
      s->nchains = 1, st = tk_texture_from_chain(ctx, &s->chains[0], &to, &s->tex);
    }
  }
  if (st) source_free(ctx, s);
  return st;
}

/* dst's row j: src's row j box-filtered to dst's width (any ratio >= 1),
 * each source texel's share by its overlap. */
static void box_row(const tk_image *src, const tk_image *dst, int32_t j) {
  const int nc = src->channels;
  const int32_t ws = src->width, wd = dst->width;
  const float *a = (const float *)tk_image_row(src, j);
  float *b = (float *)tk_image_row(dst, j);
  const double r = (double)ws / wd;
  for (int32_t i = 0; i < wd; i++) {
    const double x0 = i * r, x1 = (i + 1) * r;
    double acc[4] = {0, 0, 0, 0};
    for (int32_t k = (int32_t)x0; k < ws && k < x1; k++) {
      const double cover = fmin(x1, k + 1.0) - fmax(x0, (double)k);
      for (int c = 0; c < nc; c++) acc[c] += cover * a[(size_t)k * nc + c];
    }
    for (int c = 0; c < nc; c++) b[(size_t)i * nc + c] = (float)(acc[c] / r);
  }
}

/* A lat-long source's row levels (source.rows), each from the one before. */
static tk_status rows_make(const tk_ctx *ctx, source *s) {
  s->rows[0] = s->tex.levels[0];
  s->nrows = 1;
  const int nc = s->rows[0].channels;
  while (s->nrows < 16 && s->rows[s->nrows - 1].width > 1) {
    const tk_image *prev = &s->rows[s->nrows - 1];
    tk_image *lv = &s->rows[s->nrows];
    tk_status st = tk_image_alloc(ctx, prev->width / 2, prev->height, nc, TK_FORMAT_F32, lv);
    if (st) return st;
    s->nrows++;
#pragma omp parallel for schedule(static) num_threads(tk__env_threads(ctx, (int64_t)prev->width * prev->height))
    for (int32_t j = 0; j < prev->height; j++) box_row(prev, lv, j);
  }
  return TK_OK;
}

/* Bilinear at (u, t) (t down) of a lat-long picture: texel centres at
 * (i + 0.5) / w, wrapping around in u, clamped in t (the sampler's REPEAT
 * and CLAMP). */
static void latlong_bilinear(const tk_image *p, double u, double t, int nc, float out[4]) {
  const int32_t w = p->width, h = p->height;
  const double x = u * w - 0.5, y = t * h - 0.5, fx = floor(x), fy = floor(y);
  const double ax = x - fx, ay = y - fy;
  int32_t x0 = (int32_t)fmod(fx, (double)w), y0 = (int32_t)fy;
  if (x0 < 0) x0 += w;
  const int32_t x1 = x0 + 1 == w ? 0 : x0 + 1;
  const int32_t y1 = y0 + 1 >= h ? h - 1 : y0 + 1;
  y0 = y0 < 0 ? 0 : y0 >= h ? h - 1 : y0;
  const float *r0 = (const float *)tk_image_row(p, y0), *r1 = (const float *)tk_image_row(p, y1);
  for (int c = 0; c < nc; c++) {
    const double top = r0[(size_t)x0 * nc + c] + ax * (r0[(size_t)x1 * nc + c] - r0[(size_t)x0 * nc + c]);
    const double bot = r1[(size_t)x0 * nc + c] + ax * (r1[(size_t)x1 * nc + c] - r1[(size_t)x0 * nc + c]);
    out[c] = (float)(top + ay * (bot - top));
  }
}

static double norm3(const double v[3]) { return sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

static double angle3(const double a[3], const double b[3]) {
  const double cx = a[1] * b[2] - a[2] * b[1], cy = a[2] * b[0] - a[0] * b[2], cz = a[0] * b[1] - a[1] * b[0];
  return atan2(sqrt(cx * cx + cy * cy + cz * cz), a[0] * b[0] + a[1] * b[1] + a[2] * b[2]);
}

/* The angle a source texel spans around direction d, along its finer axis
 * where that matters (a lat-long's texels are thin near the poles, but so
 * is what they hold: its rows, pi / height apart, are its resolution; a
 * cube texel at (a, b) on its face spans 2 / n times the smaller of
 * sqrt(1 + b^2) / (1 + a^2 + b^2) and sqrt(1 + a^2) / (1 + a^2 + b^2)). */
static double source_texel_angle(const source *s, const double d[3]) {
  const tk_image *l0 = &s->tex.levels[0];
  if (s->layout == TK_ENV_LATLONG) return M_PI / l0->height;
  if (is_cube(s->layout)) {
    const double ax = fabs(d[0]), ay = fabs(d[1]), az = fabs(d[2]);
    const double ma = ax > ay ? (ax > az ? ax : az) : (ay > az ? ay : az);
    double a = ax / ma, b = ay / ma;
    if (ma == ax) a = az / ma;
    else if (ma == ay) b = az / ma;
    const double r = 1 + a * a + b * b;
    return 2.0 / l0->width * sqrt(1 + (a > b ? b * b : a * a)) / r;
  }
  int f;
  double u, t, e[3], g[3];
  tk_env_from_dir(s->layout, d, &f, &u, &t);
  tk_env_to_dir(s->layout, f, u, t, e);
  tk_env_to_dir(s->layout, f, u + 1.0 / l0->width, t, g);
  const double a = angle3(e, g);
  tk_env_to_dir(s->layout, f, u, t + 1.0 / l0->height, g);
  const double b = angle3(e, g);
  return a < b ? a : b;
}

/* The source's value in direction d: bilinear (or as smp says) at level 0,
 * a lat-long's from its row level k (source.rows) when it has them. */
static void sample_dir(const source *s, const tk_sampler *smp, int k, const double d[3], float out[4]) {
  if (is_cube(s->layout)) {
    const double l = norm3(d);
    const float df[3] = {(float)(d[0] / l), (float)(d[1] / l), (float)(d[2] / l)};
    tk_texture_sample_cube(&s->tex, smp, df, -INFINITY, out);
    return;
  }
  int f;
  double u, t;
  tk_env_from_dir(s->layout, d, &f, &u, &t);
  if (s->nrows) {
    latlong_bilinear(&s->rows[k], u, t, s->rows[0].channels, out);
    return;
  }
  tk_texture_sample(&s->tex, smp, (float)u, (float)(1 - t), -INFINITY, out); /* the texture's v is up */
}

/* The solid angle per unit area of (s, t) of a layout around the direction
 * p it gives, up to a constant factor per layout: a cube face at distance 1
 * (p scaled so that its major axis is 1) 1 / |p|^3; the octahedral map,
 * linear onto |x| + |y| + |z| = 1, likewise with p scaled to that; a
 * lat-long cos(latitude); the sphere map 4 everywhere in its disk. */
static double density(tk_env_layout l, const double p[3]) {
  const double ax = fabs(p[0]), ay = fabs(p[1]), az = fabs(p[2]);
  if (l == TK_ENV_LATLONG) return sqrt(p[0] * p[0] + p[2] * p[2]) / norm3(p);
  if (l == TK_ENV_SPHERE) return 1;
  const double k = l == TK_ENV_OCTAHEDRAL ? ax + ay + az : ax > ay ? (ax > az ? ax : az) : (ay > az ? ay : az);
  const double r = norm3(p) / k;
  return 1 / (r * r * r);
}

/* The length, in source texels, of the step from direction d to a nearby
 * e of a source other than a lat-long: along the larger of its axes when
 * both lie on one face of it, else its angle over a source texel's. */
static double src_step(const source *s, const double d[3], const double e[3]) {
  const tk_image *l0 = &s->tex.levels[0];
  int f, g;
  double u0, v0, u1, v1;
  tk_env_from_dir(s->layout, d, &f, &u0, &v0);
  tk_env_from_dir(s->layout, e, &g, &u1, &v1);
  if (f != g) return angle3(d, e) / source_texel_angle(s, d);
  const double du = fabs(u1 - u0) * l0->width, dv = fabs(v1 - v0) * l0->height;
  return du > dv ? du : dv;
}

/* The extent e (a small vector of directions, at the unit direction c)
 * measured in a lat-long source's texels: across its columns (longitude,
 * closing up toward the poles: at most the whole row) and along its rows
 * (latitude). */
static void src_extent(const source *s, const double c[3], const double e[3], double *cols, double *rows) {
  const tk_image *l0 = &s->tex.levels[0];
  const double rho = sqrt(c[0] * c[0] + c[2] * c[2]);
  if (rho < 1e-12) {
    *cols = l0->width, *rows = norm3(e) * l0->height / M_PI;
    return;
  }
  const double along = fabs(e[0] * c[2] - e[2] * c[0]) / rho;               /* toward longitude */
  const double up = fabs(-e[0] * c[0] * c[1] / rho + e[1] * rho - e[2] * c[2] * c[1] / rho); /* latitude */
  const double k = along / rho * l0->width / (2 * M_PI);
  *cols = k < l0->width ? k : l0->width;
  *rows = up * l0->height / M_PI;
}

static int is_zero(const double d[3]) { return d[0] == 0 && d[1] == 0 && d[2] == 0; }

/* The output's side of a conversion: its layout, the size of the face
 * being made, the turn or flip of each face (opts.face_xform) and the
 * orthogonal map m from the output's directions to the source's (the
 * presets' lat-long orientations and the yaw). */
typedef struct target {
  tk_env_layout layout;
  int32_t cw, chh;
  uint8_t xform[6];
  double m[9];
} target;

/* Point (s, t) of output face f: its direction in the output layout's own
 * terms (p, for its solid angle) and in the source's (w). The face's image
 * is turned (xform & 3) quarter turns clockwise, then mirrored left to
 * right (xform & 4): the point shows what (s, t) moved back does. */
static void out_point(const target *tg, int f, double s, double t, double p[3], double w[3]) {
  const int x = tk_env_faces(tg->layout) == 6 ? tg->xform[f] : 0;
  if (x & 4) s = 1 - s;
  for (int k = 0; k < (x & 3); k++) {
    const double s1 = t;
    t = 1 - s, s = s1;
  }
  tk_env_to_dir(tg->layout, f, s, t, p);
  for (int r = 0; r < 3; r++) w[r] = tg->m[3 * r] * p[0] + tg->m[3 * r + 1] * p[1] + tg->m[3 * r + 2] * p[2];
}

static void unit3(double v[3]) {
  const double l = norm3(v);
  v[0] /= l, v[1] /= l, v[2] /= l;
}

/* The footprint of output texel (i, j) of face f, whose centre is the
 * unit source direction c: the source row level k it is read from (a
 * lat-long's: the coarsest whose columns it spans at least
 * ROW_LEVEL_TEXELS of, near the poles; else 0) and kx x ky points. Its
 * extent along each of its axes is its middle line (from the middle of one
 * side to the other's; beyond the sphere map's rim, twice the half
 * inside), measured in texels of that level (for a lat-long also the
 * latitude's bend near a pole): n texels give one bilinear tap while
 * n <= 1, else two points per texel (at most 1024), whose tents cover the
 * footprint evenly (n within rounding of 1: one tap, so that a cube
 * resampled to its own size is itself). Measured on the hard panorama of test_env: one tap up
 * to n = 1.5 moves 0.3% of the energy of a sharp sun shrinking a cube, and
 * row levels of 2 to 16 texels a footprint 0.1-1% of a lamp at the pole
 * (their taps are too few across its edge); 32 keeps both within 0.1%. */
#define ROW_LEVEL_TEXELS 32.0
static int points(double n) { return n <= 1 + 1e-9 ? 1 : (int)ceil(n > 512 ? 1024 : 2 * n); }
static void footprint(const source *s, const target *tg, int f, int32_t i, int32_t j, const double c[3], int *k,
                      int *kx, int *ky) {
  double cols[2], rows[2];
  for (int axis = 0; axis < 2; axis++) {
    double p[2][3], q[2][3];
    for (int side = 0; side < 2; side++) {
      out_point(tg, f, (i + (axis ? 0.5 : side)) / tg->cw, (j + (axis ? side : 0.5)) / tg->chh, p[side], q[side]);
      if (!is_zero(p[side])) unit3(q[side]);
    }
    const int in0 = !is_zero(p[0]), in1 = !is_zero(p[1]);
    const double *a = in0 ? q[0] : c, *b = in1 ? q[1] : c, g = in0 && in1 ? 1 : 2;
    if (!in0 && !in1) {
      cols[axis] = rows[axis] = 1; /* a rim texel with just its centre inside */
      continue;
    }
    const double e[3] = {g * (b[0] - a[0]), g * (b[1] - a[1]), g * (b[2] - a[2])};
    if (s->layout == TK_ENV_LATLONG) src_extent(s, c, e, &cols[axis], &rows[axis]);
    else cols[axis] = rows[axis] = g * src_step(s, a, b);
    if (s->layout == TK_ENV_LATLONG && c[0] * c[0] + c[2] * c[2] < 16 * (e[0] * e[0] + e[1] * e[1] + e[2] * e[2])) {
      /* near a pole, the latitude's bend: a line tangent to a row crosses rows */
      const double bend = g * (fabs(asin(a[1]) - asin(c[1])) + fabs(asin(b[1]) - asin(c[1])));
      rows[axis] = fmax(rows[axis], bend * s->rows[0].height / M_PI);
    }
  }
  const double widest = fmax(cols[0], cols[1]);
  *k = 0;
  while (s->nrows && *k + 1 < s->nrows && widest > ROW_LEVEL_TEXELS * ((int64_t)1 << *k)) ++*k;
  const double scale = s->nrows ? (double)s->rows[*k].width / s->rows[0].width : 1;
  const double nx = fmax(cols[0] * scale, rows[0]), ny = fmax(cols[1] * scale, rows[1]);
  *kx = points(nx), *ky = points(ny);
}

/* Output texel (i, j) of face f: the solid-angle-weighted mean of the
 * source over the texel's footprint, from kx x ky points at the centres of
 * as many equal parts of the texel (each weighted by its density, each
 * bilinear, half a texel apart), with k, kx, ky from footprint (1 x 1:
 * the bilinear value at its centre). */
static void texel_value(const source *s, const target *tg, int f, int32_t i, int32_t j, int integrate, int nc,
                        float *out) {
  double p[3], w[3];
  out_point(tg, f, (i + 0.5) / tg->cw, (j + 0.5) / tg->chh, p, w);
  if (is_zero(p)) return; /* outside the sphere map's disk */
  int k = 0, kx = 1, ky = 1;
  if (integrate) {
    unit3(w);
    footprint(s, tg, f, i, j, w, &k, &kx, &ky);
  }
  if (kx == 1 && ky == 1) {
    float v[4];
    sample_dir(s, &s->sampler, k, w, v);
    for (int c = 0; c < nc; c++) out[c] = v[c];
    return;
  }
  double acc[4] = {0, 0, 0, 0}, wsum = 0;
  for (int b = 0; b < ky; b++)
    for (int a = 0; a < kx; a++) {
      out_point(tg, f, (i + (a + 0.5) / kx) / tg->cw, (j + (b + 0.5) / ky) / tg->chh, p, w);
      if (is_zero(p)) continue; /* a part outside the sphere map's disk */
      const double wt = density(tg->layout, p);
      float v[4];
      sample_dir(s, &s->sampler, k, w, v);
      for (int c = 0; c < nc; c++) acc[c] += wt * v[c];
      wsum += wt;
    }
  for (int c = 0; c < nc; c++) out[c] = (float)(acc[c] / wsum);
}

/* ---- orientation presets ---- */

static const char *const preset_names[TK_ENV_PRESET_COUNT] = {"openexr", "opengl", "filament", "cmft", "threejs"};

const char *tk_env_preset_name(tk_env_preset p) { return (unsigned)p < TK_ENV_PRESET_COUNT ? preset_names[p] : "?"; }

tk_status tk_env_preset_parse(const char *name, tk_env_preset *out) {
  if (!name) return TK_ERR_UNSUPPORTED;
  if (!strcmp(name, "cmgen")) return *out = TK_ENV_PRESET_FILAMENT, TK_OK;
  if (!strcmp(name, "+x") || !strcmp(name, "gltf")) return *out = TK_ENV_PRESET_THREEJS, TK_OK;
  for (int i = 0; i < TK_ENV_PRESET_COUNT; i++)
    if (!strcmp(name, preset_names[i])) return *out = (tk_env_preset)i, TK_OK;
  return TK_ERR_UNSUPPORTED;
}

/* The map from a preset's lat-long directions to OpenEXR's (env.h). */
void tk_env_preset_matrix(tk_env_preset p, double m[9]) {
  static const double id[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  static const double mirror_x[9] = {-1, 0, 0, 0, 1, 0, 0, 0, 1};
  static const double x_centre[9] = {0, 0, -1, 0, 1, 0, 1, 0, 0}; /* its +X (centre) is OpenEXR's +Z */
  memcpy(m, p == TK_ENV_PRESET_CMFT ? mirror_x : p == TK_ENV_PRESET_THREEJS ? x_centre : id, 9 * sizeof *m);
}

static void mat_mul(const double a[9], const double b[9], double out[9]) {
  double r[9];
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) r[3 * i + j] = a[3 * i] * b[j] + a[3 * i + 1] * b[3 + j] + a[3 * i + 2] * b[6 + j];
  memcpy(out, r, sizeof r);
}

tk_status tk_env_convert(const tk_ctx *ctx, const tk_env *src, tk_env_layout to, const tk_env_convert_opts *opts_in,
                         tk_env *out) {
  if (!out) return TK_ERR_INVALID_ARG;
  memset(out, 0, sizeof *out);
  tk_env_convert_opts o;
  tk__opts_take(&o, sizeof o, opts_in, sizeof o);
  if (!src || (unsigned)src->layout >= TK_ENV_LAYOUT_COUNT || (unsigned)to >= TK_ENV_LAYOUT_COUNT)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "env: not a layout (from %d, to %d)", src ? (int)src->layout : -1, (int)to);
  if (o.face_size < 0) return tk__fail(ctx, TK_ERR_INVALID_ARG, "env: opts.face_size %d is negative", (int)o.face_size);
  if ((unsigned)o.from_preset >= TK_ENV_PRESET_COUNT || (unsigned)o.to_preset >= TK_ENV_PRESET_COUNT)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "env: opts.%s %d is not a preset",
                    (unsigned)o.from_preset >= TK_ENV_PRESET_COUNT ? "from_preset" : "to_preset",
                    (unsigned)o.from_preset >= TK_ENV_PRESET_COUNT ? (int)o.from_preset : (int)o.to_preset);
  if (!isfinite(o.yaw)) return tk__fail(ctx, TK_ERR_INVALID_ARG, "env: opts.yaw %g is not a number of degrees", o.yaw);
  for (int f = 0; f < 6; f++)
    if (o.face_xform[f] > 7)
      return tk__fail(ctx, TK_ERR_INVALID_ARG, "env: opts.face_xform[%d] %d is not in 0..7", f, (int)o.face_xform[f]);
  const int nsrc = src->layout == TK_ENV_FACES ? 6 : 1;
  for (int f = 0; f < nsrc; f++)
    if (tk_image_validate(&src->faces[f]) || src->faces[f].channels > 4)
      return tk__fail(ctx, TK_ERR_INVALID_ARG, "env: face %d of the source is not a valid image", f);
  const int32_t n = tk__env_n(src->layout, &src->faces[0]);
  if (!n) {
    const tk_image *p = &src->faces[0];
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "env: a %dx%d picture is not a %s map (%s)", (int)p->width,
                    (int)p->height, tk_env_layout_name(src->layout),
                    src->layout == TK_ENV_LATLONG ? "width twice the height" : "see env.h for its shape");
  }
  for (int f = 1; f < nsrc; f++)
    if (src->faces[f].width != n || src->faces[f].height != n || src->faces[f].channels != src->faces[0].channels ||
        src->faces[f].format != src->faces[0].format)
      return tk__fail(ctx, TK_ERR_INVALID_ARG, "env: face %d is %dx%d, face 0 %dx%d: the faces differ", f,
                      (int)src->faces[f].width, (int)src->faces[f].height, (int)n, (int)n);
  if (!o.nearest) {
    const tk_status bad = tk__env_check_finite(ctx, "env", src, n);
    if (bad) return bad;
  }
  const int32_t m = o.face_size ? o.face_size : from_face(to, as_face(src->layout, n));
  source s;
  tk_status st = source_make(ctx, src, n, o.nearest, &s);
  if (st) return st;
  out->layout = to;
  const int nout = to == TK_ENV_FACES ? 6 : 1, nc = src->faces[0].channels;
  int32_t pw, ph, x0, y0;
  tk_env_face_rect(to, 0, m, &x0, &y0, &pw, &ph);
  for (int k = 0; k < nout && !st; k++) {
    st = tk_image_alloc(ctx, pw, ph, nc, TK_FORMAT_F32, &out->faces[k]); /* zeroed: the sphere's corners */
    out->faces[k].colorspace = src->faces[0].colorspace;
    out->faces[k].alpha = src->faces[0].alpha;
  }
  const int nfaces = tk_env_faces(to);
  /* the footprint needs integrating only when an output texel can span more
   * than a source texel: bounds of both (a cube face's texels span at most
   * 2 / m, at its centre; a lat-long's pi / height; a sphere or octahedral
   * map's, at most about 2 pi / side; the source's at least a third of
   * that at a cube face's corner, pi / (2 side) for the others); a
   * lat-long source is then read through its row levels */
  const double out_max = is_cube(to) ? 2.0 / m : to == TK_ENV_LATLONG ? M_PI / m : 2 * M_PI / m;
  const double src_min = is_cube(src->layout) ? 2.0 / n / 3
                         : src->layout == TK_ENV_LATLONG ? M_PI / n : M_PI / (2.0 * n);
  const int integrate = !o.nearest && out_max > src_min;
  if (!st && integrate && src->layout == TK_ENV_LATLONG) st = rows_make(ctx, &s);
  /* an output texel's direction as OpenEXR's layout functions give it ->
   * the one its preset means (the transpose of the preset's matrix) ->
   * turned back by the yaw -> the source's layout functions' (its preset's
   * matrix), each preset only where its picture is a lat-long */
  target tg;
  memset(&tg, 0, sizeof tg);
  tg.layout = to;
  memcpy(tg.xform, o.face_xform, sizeof tg.xform);
  double a[9], b[9], y[9];
  tk_env_preset_matrix(to == TK_ENV_LATLONG ? o.to_preset : TK_ENV_PRESET_OPENEXR, a);
  tk_env_preset_matrix(src->layout == TK_ENV_LATLONG ? o.from_preset : TK_ENV_PRESET_OPENEXR, b);
  const double cy = cos(o.yaw * M_PI / 180), sy = sin(o.yaw * M_PI / 180);
  const double back[9] = {cy, 0, -sy, 0, 1, 0, sy, 0, cy}; /* the inverse of +Z toward +X by the yaw */
  const double at[9] = {a[0], a[3], a[6], a[1], a[4], a[7], a[2], a[5], a[8]};
  mat_mul(back, at, y);
  mat_mul(b, y, tg.m);
  for (int f = 0; f < nfaces && !st; f++) {
    tk_image *pic = &out->faces[to == TK_ENV_FACES ? f : 0];
    int32_t fx, fy, fw, fh;
    tk_env_face_rect(to, f, m, &fx, &fy, &fw, &fh);
    const int32_t side = nfaces == 6 ? m : 0;
    tg.cw = side ? side : fw, tg.chh = side ? side : fh;
    if (to == TK_ENV_FACES) fx = fy = 0;
#pragma omp parallel for schedule(dynamic, 8) num_threads(tk__env_threads(ctx, (int64_t)tg.cw * tg.chh))
    for (int32_t j = 0; j < tg.chh; j++) {
      float *row = (float *)tk_image_row(pic, fy + j) + (size_t)fx * nc;
      for (int32_t i = 0; i < tg.cw; i++) texel_value(&s, &tg, f, i, j, integrate, nc, row + (size_t)i * nc);
    }
  }
  source_free(ctx, &s);
  if (st) tk_env_free(ctx, out);
  return st;
}
