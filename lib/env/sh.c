/* Spherical harmonics of an environment (bands 0-2, env.h), the irradiance
 * they give, their JSON text, the exact solid angle of every layout's
 * texels, and the diffuse irradiance as a small cube (from the harmonics or
 * by brute force, the reference). */
#include "env_internal.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

tk_status tk__env_check(const tk_ctx *ctx, const char *what, const tk_env *env, int32_t *n) {
  if (!env || (unsigned)env->layout >= TK_ENV_LAYOUT_COUNT)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "%s: not a layout (%d)", what, env ? (int)env->layout : -1);
  const int nsrc = env->layout == TK_ENV_FACES ? 6 : 1;
  for (int f = 0; f < nsrc; f++)
    if (tk_image_validate(&env->faces[f]) || env->faces[f].channels > 4)
      return tk__fail(ctx, TK_ERR_INVALID_ARG, "%s: face %d of the source is not a valid image", what, f);
  *n = tk__env_n(env->layout, &env->faces[0]);
  if (!*n) {
    const tk_image *p = &env->faces[0];
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "%s: a %dx%d picture is not a %s map", what, (int)p->width,
                    (int)p->height, tk_env_layout_name(env->layout));
  }
  for (int f = 1; f < nsrc; f++)
    if (env->faces[f].width != *n || env->faces[f].height != *n ||
        env->faces[f].channels != env->faces[0].channels || env->faces[f].format != env->faces[0].format)
      return tk__fail(ctx, TK_ERR_INVALID_ARG, "%s: face %d is %dx%d, face 0 %dx%d: the faces differ", what, f,
                      (int)env->faces[f].width, (int)env->faces[f].height, (int)*n, (int)*n);
  return tk__env_check_finite(ctx, what, env, *n);
}

/* Whether a stored value is NaN or infinite (a half's exponent all ones). */
static int not_finite(const uint8_t *px, tk_format f) {
  if (f == TK_FORMAT_F32) {
    float v;
    memcpy(&v, px, sizeof v);
    return !isfinite(v);
  }
  if (f == TK_FORMAT_F16) {
    uint16_t h;
    memcpy(&h, px, sizeof h);
    return (h & 0x7c00) == 0x7c00;
  }
  return 0;
}

tk_status tk__env_check_finite(const tk_ctx *ctx, const char *what, const tk_env *env, int32_t n) {
  const tk_format fmt = env->faces[0].format;
  if (fmt != TK_FORMAT_F32 && fmt != TK_FORMAT_F16) return TK_OK;
  const size_t vs = tk_format_size(fmt);
  int64_t count = 0;
  int first_face = -1;
  int32_t fx = 0, fy = 0;
  for (int f = 0; f < tk_env_faces(env->layout); f++) {
    const tk_image *p = &env->faces[env->layout == TK_ENV_FACES ? f : 0];
    int32_t x0, y0, w, h;
    tk_env_face_rect(env->layout, f, n, &x0, &y0, &w, &h);
    if (env->layout == TK_ENV_FACES) x0 = y0 = 0;
    if (tk_env_faces(env->layout) == 6) w = h = n;
    for (int32_t j = 0; j < h; j++) {
      const uint8_t *row = (const uint8_t *)tk_image_row(p, y0 + j) + (size_t)x0 * p->channels * vs;
      for (int32_t i = 0; i < w; i++)
        for (int c = 0; c < p->channels; c++)
          if (not_finite(row + ((size_t)i * p->channels + c) * vs, fmt) && count++ == 0)
            first_face = f, fx = x0 + i, fy = y0 + j;
    }
  }
  if (!count) return TK_OK;
  return tk__fail(ctx, TK_ERR_INVALID_ARG,
                  "%s: %lld values are NaN or infinite (the first in face %d at x %d, y %d): an environment with "
                  "them has no mean, no coefficients and no filtered value; replace them first",
                  what, (long long)count, first_face, (int)fx, (int)fy);
}

/* ---- solid angles ---- */

/* The solid angle of the part of a cube face's plane (at distance 1) from
 * its centre to (x, y) seen from the cube's centre. */
static double cube_area(double x, double y) { return atan2(x * y, sqrt(x * x + y * y + 1)); }

static void unit3(double v[3]) {
  const double l = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  if (l > 0) v[0] /= l, v[1] /= l, v[2] /= l;
}

/* The solid angle of the spherical triangle of unit vectors a b c (van
 * Oosterom and Strackee). */
static double triangle(const double a[3], const double b[3], const double c[3]) {
  const double det = a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
                     a[2] * (b[0] * c[1] - b[1] * c[0]);
  const double ab = a[0] * b[0] + a[1] * b[1] + a[2] * b[2], bc = b[0] * c[0] + b[1] * c[1] + b[2] * c[2],
               ca = c[0] * a[0] + c[1] * a[1] + c[2] * a[2];
  return fabs(2 * atan2(det, 1 + ab + bc + ca));
}

double tk_env_texel_solid_angle(tk_env_layout l, int face, int32_t n, int32_t i, int32_t j) {
  if (n <= 0) return 0;
  if (tk_env_faces(l) == 6) { /* every cube layout: a face's square, flipped or turned */
    const double a0 = 2.0 * i / n - 1, a1 = 2.0 * (i + 1) / n - 1, b0 = 2.0 * j / n - 1, b1 = 2.0 * (j + 1) / n - 1;
    return cube_area(a1, b1) - cube_area(a0, b1) - cube_area(a1, b0) + cube_area(a0, b0);
  }
  if (l == TK_ENV_LATLONG) {
    const double lat0 = (0.5 - (double)j / n) * M_PI, lat1 = (0.5 - (double)(j + 1) / n) * M_PI;
    return M_PI / n * (sin(lat0) - sin(lat1));
  }
  if (l == TK_ENV_SPHERE) { /* 16 / n^2 for a texel whose centre is in the disk */
    const double x = 2 * (i + 0.5) / n - 1, y = 1 - 2 * (j + 0.5) / n;
    return x * x + y * y <= 1 ? 16.0 / ((double)n * n) : 0;
  }
  enum { K = 4 }; /* octahedral: K x K spherical quads */
  double sum = 0;
  for (int q = 0; q < K; q++)
    for (int p = 0; p < K; p++) {
      const double s0 = (i + (double)p / K) / n, s1 = (i + (p + 1.0) / K) / n;
      const double t0 = (j + (double)q / K) / n, t1 = (j + (q + 1.0) / K) / n;
      double c[4][3];
      tk_env_to_dir(l, face, s0, t0, c[0]);
      tk_env_to_dir(l, face, s1, t0, c[1]);
      tk_env_to_dir(l, face, s1, t1, c[2]);
      tk_env_to_dir(l, face, s0, t1, c[3]);
      for (int k = 0; k < 4; k++) unit3(c[k]);
      sum += triangle(c[0], c[1], c[2]) + triangle(c[0], c[2], c[3]);
    }
  (void)face;
  return sum;
}

/* ---- the basis ---- */

static void sh_basis(const double d[3], double y[9]) {
  const double x = d[0], yy = d[1], z = d[2];
  const double k0 = 0.5 * sqrt(1 / M_PI), k1 = sqrt(3 / (4 * M_PI)), k2 = 0.5 * sqrt(15 / M_PI),
               k3 = 0.25 * sqrt(5 / M_PI), k4 = 0.25 * sqrt(15 / M_PI);
  y[0] = k0;
  y[1] = k1 * yy, y[2] = k1 * z, y[3] = k1 * x;
  y[4] = k2 * x * yy, y[5] = k2 * yy * z, y[6] = k3 * (3 * z * z - 1), y[7] = k2 * x * z;
  y[8] = k4 * (x * x - yy * yy);
}

static const int band[9] = {0, 1, 1, 1, 2, 2, 2, 2, 2};

void tk_env_sh_irradiance(const tk_env_sh *sh, const double dir[3], double out[3]) {
  const double a[3] = {M_PI, 2 * M_PI / 3, M_PI / 4};
  double d[3] = {dir[0], dir[1], dir[2]}, y[9];
  unit3(d);
  sh_basis(d, y);
  for (int c = 0; c < 3; c++) {
    double e = 0;
    for (int i = 0; i < 9; i++) e += a[band[i]] * sh->c[i][c] * y[i];
    out[c] = e;
  }
}

/* The density of solid angle over (s, t) of a face at (s, t), direction p
 * (as tk_env_to_dir gives it, not normalised): cube faces and the
 * octahedron are planes at distance 1 / |p| along their normals, 4 (s, t)
 * units of area a unit: 4 / |p|^3; a lat-long 2 pi^2 cos(latitude); GL's
 * sphere map 16 (4 sr a unit of the disk's area). */
static double density(tk_env_layout l, double t, const double p[3]) {
  if (l == TK_ENV_LATLONG) return 2 * M_PI * M_PI * cos((0.5 - t) * M_PI);
  if (l == TK_ENV_SPHERE) return p[0] == 0 && p[1] == 0 && p[2] == 0 ? 0 : 16;
  const double r = sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
  return 4 / (r * r * r);
}

/* The basis averaged over texel (i, j) of a w x h face (solid-angle
 * weighted, 2 x 2 Gauss points): a constant then has no band 1 or 2 to
 * quadrature precision, where the texel's centre alone leaves ~1 / n^2. */
static void texel_basis(tk_env_layout l, int f, int32_t i, int32_t j, int32_t w, int32_t h, double yb[9]) {
  const double g = 0.5 / sqrt(3.0);
  double wsum = 0;
  for (int k = 0; k < 9; k++) yb[k] = 0;
  for (int q = 0; q < 4; q++) {
    const double s = (i + 0.5 + (q & 1 ? g : -g)) / w, t = (j + 0.5 + (q & 2 ? g : -g)) / h;
    double p[3], y[9];
    tk_env_to_dir(l, f, s, t, p);
    const double wt = density(l, t, p);
    if (wt == 0) continue;
    unit3(p);
    sh_basis(p, y);
    for (int k = 0; k < 9; k++) yb[k] += wt * y[k];
    wsum += wt;
  }
  for (int k = 0; k < 9; k++) yb[k] = wsum > 0 ? yb[k] / wsum : 0;
}

/* A float copy of each picture of env (its own channels, values as stored). */
static tk_status float_pictures(const tk_ctx *ctx, const tk_env *env, tk_image pics[6]) {
  memset(pics, 0, 6 * sizeof pics[0]);
  const int np = env->layout == TK_ENV_FACES ? 6 : 1;
  for (int k = 0; k < np; k++) {
    tk_image view = env->faces[k];
    view.colorspace = TK_COLOR_DATA, view.alpha = TK_ALPHA_NONE;
    tk_status st = tk_image_convert_new(ctx, &view, TK_FORMAT_F32, view.channels, TK_COLOR_DATA, TK_ALPHA_NONE,
                                        &pics[k]);
    if (st) {
      for (int m = 0; m < k; m++) tk_image_free(ctx, &pics[m]);
      return st;
    }
  }
  return TK_OK;
}

/* RGB of a float texel (grey replicated). */
static void rgb_of(const float *p, int nc, double v[3]) {
  if (nc < 3) v[0] = v[1] = v[2] = p[0];
  else v[0] = p[0], v[1] = p[1], v[2] = p[2];
}

/* Where face f of a layout of size n sits in its picture, and its size. */
static void face_area(tk_env_layout l, int f, int32_t n, int32_t *x, int32_t *y, int32_t *w, int32_t *h) {
  tk_env_face_rect(l, f, n, x, y, w, h);
  if (tk_env_faces(l) == 6) *w = *h = n;
  if (l == TK_ENV_FACES) *x = *y = 0;
}

tk_status tk_env_sh_project(const tk_ctx *ctx, const tk_env *env, tk_env_sh *out) {
  if (!out) return TK_ERR_INVALID_ARG;
  memset(out, 0, sizeof *out);
  int32_t n;
  tk_status st = tk__env_check(ctx, "env sh", env, &n);
  if (st) return st;
  tk_image pics[6];
  if ((st = float_pictures(ctx, env, pics))) return st;
  const tk_env_layout l = env->layout;
  const int nf = tk_env_faces(l), nc = env->faces[0].channels;
  int32_t x, y, w, h;
  face_area(l, 0, n, &x, &y, &w, &h);
  const int64_t rows = (int64_t)nf * h;
  /* one sum per row (27 values and the weight), summed in row order after */
  double *sums = (double *)tk_calloc(ctx, (size_t)rows, 28 * sizeof(double));
  if (!sums) {
    for (int k = 0; k < 6; k++) tk_image_free(ctx, &pics[k]);
    return TK_ERR_NO_MEMORY;
  }
#pragma omp parallel for schedule(dynamic, 4) num_threads(tk__env_threads(ctx, rows * w))
  for (int64_t r = 0; r < rows; r++) {
    const int f = (int)(r / h);
    const int32_t j = (int32_t)(r % h);
    int32_t fx, fy, fw, fh;
    face_area(l, f, n, &fx, &fy, &fw, &fh);
    const tk_image *pic = &pics[l == TK_ENV_FACES ? f : 0];
    const float *row = (const float *)tk_image_row(pic, fy + j) + (size_t)fx * nc;
    double *s = sums + r * 28;
    for (int32_t i = 0; i < fw; i++) {
      const double om = tk_env_texel_solid_angle(l, f, n, i, j);
      if (om == 0) continue;
      double d[3], yb[9], v[3];
      tk_env_to_dir(l, f, (i + 0.5) / fw, (j + 0.5) / fh, d);
      if (d[0] == 0 && d[1] == 0 && d[2] == 0) continue;
      texel_basis(l, f, i, j, fw, fh, yb);
      rgb_of(row + (size_t)i * nc, nc, v);
      for (int k = 0; k < 9; k++)
        for (int c = 0; c < 3; c++) s[k * 3 + c] += om * yb[k] * v[c];
      s[27] += om;
    }
  }
  double total[28] = {0};
  for (int64_t r = 0; r < rows; r++)
    for (int k = 0; k < 28; k++) total[k] += sums[r * 28 + k];
  const double scale = total[27] > 0 ? 4 * M_PI / total[27] : 0; /* the weights sum to 4 pi exactly */
  for (int k = 0; k < 9; k++)
    for (int c = 0; c < 3; c++) out->c[k][c] = total[k * 3 + c] * scale;
  tk_free(ctx, sums);
  for (int k = 0; k < 6; k++) tk_image_free(ctx, &pics[k]);
  return TK_OK;
}

tk_status tk_env_sh_json(const tk_env_sh *sh, char *buf, size_t size, size_t *length) {
  if (!sh || (!buf && size)) return TK_ERR_INVALID_ARG;
  static const char *const names[9] = {"Y00", "Y1-1", "Y10", "Y11", "Y2-2", "Y2-1", "Y20", "Y21", "Y22"};
  char tmp[2048];
  int k = snprintf(tmp, sizeof tmp,
                   "{\n  \"basis\": \"real orthonormal spherical harmonics, bands 0-2, world x y z (+Y up): "
                   "1, y, z, x, xy, yz, 3z^2-1, xz, x^2-y^2 (texkit/env.h)\",\n  \"order\": [");
  for (int i = 0; i < 9; i++) k += snprintf(tmp + k, sizeof tmp - k, "%s\"%s\"", i ? ", " : "", names[i]);
  k += snprintf(tmp + k, sizeof tmp - k,
                "],\n  \"irradiance_scale\": [%.9g, %.9g, %.9g],\n  \"coefficients\": [\n", M_PI, 2 * M_PI / 3,
                M_PI / 4);
  for (int i = 0; i < 9; i++)
    k += snprintf(tmp + k, sizeof tmp - k, "    [%.9g, %.9g, %.9g]%s\n", sh->c[i][0], sh->c[i][1], sh->c[i][2],
                  i < 8 ? "," : "");
  k += snprintf(tmp + k, sizeof tmp - k, "  ]\n}\n");
  if (length) *length = (size_t)k;
  if ((size_t)k + 1 > size) return TK_ERR_TOO_LARGE;
  memcpy(buf, tmp, (size_t)k + 1);
  return TK_OK;
}

/* ---- the irradiance cube ---- */

/* The brute-force irradiance of six faces: every source texel's L omega
 * summed into the texel of a cube of face size s its direction falls in
 * (so that no energy is lost or moved more than a bin), then every output
 * texel's sum of max(0, n.d) L omega over those bins' centres d. */
static tk_status irradiance_exact(const tk_ctx *ctx, const tk_env *src, int32_t n, int32_t s, tk_env *out) {
  tk_image pics[6];
  tk_status st = float_pictures(ctx, src, pics);
  if (st) return st;
  const int64_t m = 6 * (int64_t)s * s;
  double *t = (double *)tk_calloc(ctx, (size_t)m * 6, sizeof(double)); /* direction, L omega */
  if (!t) {
    for (int k = 0; k < 6; k++) tk_image_free(ctx, &pics[k]);
    return TK_ERR_NO_MEMORY;
  }
  const tk_env_layout l = src->layout;
  const int nc = src->faces[0].channels;
  double wsum = 0;
  for (int f = 0; f < tk_env_faces(l); f++) {
    int32_t fx, fy, fw, fh;
    face_area(l, f, n, &fx, &fy, &fw, &fh);
    const tk_image *pic = &pics[l == TK_ENV_FACES ? f : 0];
    for (int32_t j = 0; j < fh; j++) {
      const float *row = (const float *)tk_image_row(pic, fy + j) + (size_t)fx * nc;
      for (int32_t i = 0; i < fw; i++) {
        const double om = tk_env_texel_solid_angle(l, f, n, i, j);
        double d[3], v[3], bs, bt;
        tk_env_to_dir(l, f, (i + 0.5) / fw, (j + 0.5) / fh, d);
        if (om == 0 || (d[0] == 0 && d[1] == 0 && d[2] == 0)) continue;
        int g;
        tk_env_from_dir(TK_ENV_FACES, d, &g, &bs, &bt);
        int32_t bi = (int32_t)(bs * s), bj = (int32_t)(bt * s);
        bi = bi < 0 ? 0 : bi >= s ? s - 1 : bi, bj = bj < 0 ? 0 : bj >= s ? s - 1 : bj;
        rgb_of(row + (size_t)i * nc, nc, v);
        double *e = t + (((int64_t)g * s + bj) * s + bi) * 6;
        for (int c = 0; c < 3; c++) e[3 + c] += v[c] * om;
        wsum += om;
      }
    }
  }
  for (int f = 0; f < 6; f++)
    for (int32_t j = 0; j < s; j++)
      for (int32_t i = 0; i < s; i++) {
        double *e = t + (((int64_t)f * s + j) * s + i) * 6;
        tk_env_to_dir(TK_ENV_FACES, f, (i + 0.5) / s, (j + 0.5) / s, e);
        unit3(e);
      }
  for (int k = 0; k < 6; k++) tk_image_free(ctx, &pics[k]);
  const double scale = wsum > 0 ? 4 * M_PI / wsum : 0;
  const int32_t nout = out->faces[0].width;
#pragma omp parallel for schedule(dynamic, 1) num_threads(tk__env_threads(ctx, 6 * (int64_t)nout * nout * m / 64))
  for (int64_t r = 0; r < 6 * (int64_t)nout; r++) {
    const int f = (int)(r / nout);
    const int32_t j = (int32_t)(r % nout);
    float *row = (float *)tk_image_row(&out->faces[f], j);
    for (int32_t i = 0; i < nout; i++) {
      double d[3], e[3] = {0, 0, 0};
      tk_env_to_dir(TK_ENV_FACES, f, (i + 0.5) / nout, (j + 0.5) / nout, d);
      unit3(d);
      for (int64_t k = 0; k < m; k++) {
        const double *q = t + k * 6, c = d[0] * q[0] + d[1] * q[1] + d[2] * q[2];
        if (c > 0) e[0] += c * q[3], e[1] += c * q[4], e[2] += c * q[5];
      }
      for (int c = 0; c < 3; c++) row[(size_t)i * 3 + c] = (float)(e[c] * scale);
    }
  }
  tk_free(ctx, t);
  return TK_OK;
}

tk_status tk_env_irradiance(const tk_ctx *ctx, const tk_env *src, const tk_env_irradiance_opts *opts_in,
                            tk_env *out) {
  if (!out) return TK_ERR_INVALID_ARG;
  memset(out, 0, sizeof *out);
  tk_env_irradiance_opts o;
  tk__opts_take(&o, sizeof o, opts_in, sizeof o);
  if (o.face_size < 0 || o.face_size > 4096)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "env irradiance: opts.face_size %d is not in 0..4096", (int)o.face_size);
  if ((unsigned)o.method > TK_ENV_IRRADIANCE_EXACT)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "env irradiance: opts.method %d is not a method", (int)o.method);
  if (o.source_size < 0 || o.source_size > 256)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "env irradiance: opts.source_size %d is not in 0..256",
                    (int)o.source_size);
  if (o.radiance != 0 && o.radiance != 1)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "env irradiance: opts.radiance %d is not 0 or 1", o.radiance);
  int32_t n;
  tk_status st = tk__env_check(ctx, "env irradiance", src, &n);
  if (st) return st;
  const int32_t m = o.face_size ? o.face_size : 32;
  out->layout = TK_ENV_FACES;
  for (int f = 0; f < 6 && !st; f++) {
    st = tk_image_alloc(ctx, m, m, 3, TK_FORMAT_F32, &out->faces[f]);
    out->faces[f].colorspace = src->faces[0].colorspace == TK_COLOR_UNKNOWN ? TK_COLOR_LINEAR
                                                                            : src->faces[0].colorspace;
    out->faces[f].alpha = TK_ALPHA_NONE;
  }
  if (!st && o.method == TK_ENV_IRRADIANCE_EXACT) {
    st = irradiance_exact(ctx, src, n, o.source_size ? o.source_size : 32, out);
  } else if (!st) {
    tk_env_sh sh;
    if (!(st = tk_env_sh_project(ctx, src, &sh)))
      for (int f = 0; f < 6; f++)
        for (int32_t j = 0; j < m; j++) {
          float *row = (float *)tk_image_row(&out->faces[f], j);
          for (int32_t i = 0; i < m; i++) {
            double d[3], e[3];
            tk_env_to_dir(TK_ENV_FACES, f, (i + 0.5) / m, (j + 0.5) / m, d);
            tk_env_sh_irradiance(&sh, d, e);
            for (int c = 0; c < 3; c++) row[(size_t)i * 3 + c] = (float)e[c];
          }
        }
  }
  if (!st && o.radiance)
    for (int f = 0; f < 6; f++)
      for (int32_t j = 0; j < m; j++) {
        float *row = (float *)tk_image_row(&out->faces[f], j);
        for (int32_t i = 0; i < 3 * m; i++) row[i] = (float)(row[i] / M_PI);
      }
  if (st) tk_env_free(ctx, out);
  return st;
}
