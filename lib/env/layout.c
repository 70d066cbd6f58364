/* The environment layouts (env.h): each a pair of exact functions between
 * directions and (face, s, t), t down the picture, and where each face sits
 * in the layout's one picture. */
#include "internal.h"
#include "texkit/env.h"

#include <math.h>
#include <string.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

static const char *const names[TK_ENV_LAYOUT_COUNT] = {"latlong", "cube", "faces", "strip",
                                                       "hcross", "vcross", "sphere", "octahedral"};

const char *tk_env_layout_name(tk_env_layout l) { return (unsigned)l < TK_ENV_LAYOUT_COUNT ? names[l] : "?"; }

tk_status tk_env_layout_parse(const char *name, tk_env_layout *out) {
  for (int i = 0; name && i < TK_ENV_LAYOUT_COUNT; i++)
    if (!strcmp(name, names[i])) return *out = (tk_env_layout)i, TK_OK;
  if (name && !strcmp(name, "cross")) return *out = TK_ENV_HCROSS, TK_OK;
  if (name && (!strcmp(name, "equirect") || !strcmp(name, "equirectangular"))) return *out = TK_ENV_LATLONG, TK_OK;
  return TK_ERR_UNSUPPORTED;
}

int tk_env_faces(tk_env_layout l) { return l >= TK_ENV_CUBE && l <= TK_ENV_VCROSS ? 6 : 1; }

/* ---- the crosses: each cell a face seen from inside, as F + a R + b D --- */

typedef struct cell {
  int col, row;
  double f[3], r[3], d[3]; /* the face's centre, its right and its down */
} cell;

/* faces in GL order: +X -X +Y -Y +Z -Z */
static const cell hcross[6] = {
    {0, 1, {1, 0, 0}, {0, 0, 1}, {0, -1, 0}},   {2, 1, {-1, 0, 0}, {0, 0, -1}, {0, -1, 0}},
    {1, 0, {0, 1, 0}, {-1, 0, 0}, {0, 0, 1}},   {1, 2, {0, -1, 0}, {-1, 0, 0}, {0, 0, -1}},
    {1, 1, {0, 0, 1}, {-1, 0, 0}, {0, -1, 0}},  {3, 1, {0, 0, -1}, {1, 0, 0}, {0, -1, 0}}};
static const cell vcross[6] = {
    {0, 1, {1, 0, 0}, {0, 0, 1}, {0, -1, 0}},   {2, 1, {-1, 0, 0}, {0, 0, -1}, {0, -1, 0}},
    {1, 0, {0, 1, 0}, {-1, 0, 0}, {0, 0, 1}},   {1, 2, {0, -1, 0}, {-1, 0, 0}, {0, 0, -1}},
    {1, 1, {0, 0, 1}, {-1, 0, 0}, {0, -1, 0}},  {1, 3, {0, 0, -1}, {-1, 0, 0}, {0, 1, 0}}};

static double dot3(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

/* The face of a direction by its major axis, x before y before z on ties
 * (as OpenGL's and OpenEXR's tables). */
static int major_face(const double d[3]) {
  const double ax = fabs(d[0]), ay = fabs(d[1]), az = fabs(d[2]);
  if (ax >= ay && ax >= az) return d[0] >= 0 ? 0 : 1;
  if (ay >= az) return d[1] >= 0 ? 2 : 3;
  return d[2] >= 0 ? 4 : 5;
}

/* ---- OpenEXR's cube (ImfEnvmap's CubeMap): each face's (px, py) in [0, 1]
 * from (s, t) by its flips, then the direction of that position ---------- */

static void exr_face_pos(int face, double s, double t, double *px, double *py) {
  switch (face) {
  case 0: *px = 1 - t, *py = s; break;
  case 1: *px = 1 - t, *py = 1 - s; break;
  case 2: *px = s, *py = 1 - t; break;
  case 3: *px = s, *py = t; break;
  case 4: *px = 1 - s, *py = 1 - t; break;
  default: *px = s, *py = 1 - t; break;
  }
}

static void exr_face_st(int face, double px, double py, double *s, double *t) {
  switch (face) {
  case 0: *t = 1 - px, *s = py; break;
  case 1: *t = 1 - px, *s = 1 - py; break;
  case 2: *s = px, *t = 1 - py; break;
  case 3: *s = px, *t = py; break;
  case 4: *s = 1 - px, *t = 1 - py; break;
  default: *s = px, *t = 1 - py; break;
  }
}

void tk_env_to_dir(tk_env_layout l, int face, double s, double t, double dir[3]) {
  switch (l) {
  case TK_ENV_LATLONG: {
    const double lon = (0.5 - s) * 2 * M_PI, lat = (0.5 - t) * M_PI;
    dir[0] = sin(lon) * cos(lat), dir[1] = sin(lat), dir[2] = cos(lon) * cos(lat);
    return;
  }
  case TK_ENV_CUBE: {
    double px, py;
    exr_face_pos(face, s, t, &px, &py);
    const double a = 2 * px - 1, b = 2 * py - 1, m = face % 2 ? -1 : 1;
    if (face < 2) dir[0] = m, dir[1] = a, dir[2] = b;
    else if (face < 4) dir[0] = a, dir[1] = m, dir[2] = b;
    else dir[0] = a, dir[1] = b, dir[2] = m;
    return;
  }
  case TK_ENV_FACES:
  case TK_ENV_STRIP: { /* GL's table (texture.h), in double */
    const double sc = 2 * s - 1, tc = 2 * t - 1;
    switch (face) {
    case 0: dir[0] = 1, dir[1] = -tc, dir[2] = -sc; break;
    case 1: dir[0] = -1, dir[1] = -tc, dir[2] = sc; break;
    case 2: dir[0] = sc, dir[1] = 1, dir[2] = tc; break;
    case 3: dir[0] = sc, dir[1] = -1, dir[2] = -tc; break;
    case 4: dir[0] = sc, dir[1] = -tc, dir[2] = 1; break;
    default: dir[0] = -sc, dir[1] = -tc, dir[2] = -1; break;
    }
    return;
  }
  case TK_ENV_HCROSS:
  case TK_ENV_VCROSS: {
    const cell *c = &(l == TK_ENV_HCROSS ? hcross : vcross)[face];
    const double a = 2 * s - 1, b = 2 * t - 1;
    for (int k = 0; k < 3; k++) dir[k] = c->f[k] + a * c->r[k] + b * c->d[k];
    return;
  }
  case TK_ENV_SPHERE: {
    const double x = 2 * s - 1, y = 1 - 2 * t, r2 = x * x + y * y; /* GL's t is up */
    if (r2 > 1) {
      dir[0] = dir[1] = dir[2] = 0;
      return;
    }
    const double z = sqrt(1 - r2); /* the sphere's normal (x, y, z) reflects (0, 0, -1) */
    dir[0] = 2 * z * x, dir[1] = 2 * z * y, dir[2] = 2 * z * z - 1;
    return;
  }
  default: { /* octahedral */
    double a = 2 * s - 1, c = 1 - 2 * t;
    const double y = 1 - fabs(a) - fabs(c);
    if (y < 0) {
      const double fa = (1 - fabs(c)) * (a >= 0 ? 1 : -1), fc = (1 - fabs(a)) * (c >= 0 ? 1 : -1);
      a = fa, c = fc;
    }
    dir[0] = a, dir[1] = y, dir[2] = -c;
    return;
  }
  }
}

void tk_env_from_dir(tk_env_layout l, const double d[3], int *face, double *s, double *t) {
  *face = 0;
  const double len = sqrt(dot3(d, d));
  if (!(len > 0)) {
    *s = *t = 0.5;
    return;
  }
  switch (l) {
  case TK_ENV_LATLONG: { /* ImfEnvmap's latLong, in double */
    const double r = sqrt(d[0] * d[0] + d[2] * d[2]);
    const double lat = r < fabs(d[1]) ? acos(r / len) * (d[1] >= 0 ? 1 : -1) : asin(d[1] / len);
    const double lon = d[0] == 0 && d[2] == 0 ? 0 : atan2(d[0], d[2]);
    *s = 0.5 - lon / (2 * M_PI), *t = 0.5 - lat / M_PI;
    return;
  }
  case TK_ENV_CUBE: {
    const int f = major_face(d), axis = f / 2;
    const double m = fabs(d[axis]);
    const double a = d[axis == 0 ? 1 : 0] / m, b = d[axis == 2 ? 1 : 2] / m;
    *face = f;
    exr_face_st(f, (a + 1) / 2, (b + 1) / 2, s, t);
    return;
  }
  case TK_ENV_FACES:
  case TK_ENV_STRIP: {
    const int f = major_face(d);
    double sc, tc, ma;
    switch (f) { /* GL 4.6 table 8.19 */
    case 0: sc = -d[2], tc = -d[1], ma = d[0]; break;
    case 1: sc = d[2], tc = -d[1], ma = -d[0]; break;
    case 2: sc = d[0], tc = d[2], ma = d[1]; break;
    case 3: sc = d[0], tc = -d[2], ma = -d[1]; break;
    case 4: sc = d[0], tc = -d[1], ma = d[2]; break;
    default: sc = -d[0], tc = -d[1], ma = -d[2]; break;
    }
    *face = f, *s = 0.5 * (sc / ma + 1), *t = 0.5 * (tc / ma + 1);
    return;
  }
  case TK_ENV_HCROSS:
  case TK_ENV_VCROSS: {
    const int f = major_face(d);
    const cell *c = &(l == TK_ENV_HCROSS ? hcross : vcross)[f];
    const double m = dot3(d, c->f);
    *face = f, *s = 0.5 * (dot3(d, c->r) / m + 1), *t = 0.5 * (dot3(d, c->d) / m + 1);
    return;
  }
  case TK_ENV_SPHERE: {
    const double rx = d[0] / len, ry = d[1] / len, rz = d[2] / len;
    const double m = 2 * sqrt(rx * rx + ry * ry + (rz + 1) * (rz + 1));
    if (!(m > 1e-12)) { /* -Z: the whole rim; its right-hand point */
      *s = 1, *t = 0.5;
      return;
    }
    *s = rx / m + 0.5, *t = 1 - (ry / m + 0.5);
    return;
  }
  default: { /* octahedral */
    const double n1 = fabs(d[0]) + fabs(d[1]) + fabs(d[2]);
    double a = d[0] / n1, c = -d[2] / n1;
    if (d[1] < 0) {
      const double fa = (1 - fabs(c)) * (a >= 0 ? 1 : -1), fc = (1 - fabs(a)) * (c >= 0 ? 1 : -1);
      a = fa, c = fc;
    }
    *s = (a + 1) / 2, *t = (1 - c) / 2;
    return;
  }
  }
}

void tk_env_face_rect(tk_env_layout l, int face, int32_t n, int32_t *x, int32_t *y, int32_t *w, int32_t *h) {
  *x = *y = 0;
  switch (l) {
  case TK_ENV_LATLONG: *w = 2 * n, *h = n; return;
  case TK_ENV_CUBE: *w = n, *h = 6 * n, *y = face * n; return;
  case TK_ENV_FACES: *w = *h = n; return;
  case TK_ENV_STRIP: *w = 6 * n, *h = n, *x = face * n; return;
  case TK_ENV_HCROSS: *w = 4 * n, *h = 3 * n, *x = hcross[face].col * n, *y = hcross[face].row * n; return;
  case TK_ENV_VCROSS: *w = 3 * n, *h = 4 * n, *x = vcross[face].col * n, *y = vcross[face].row * n; return;
  default: *w = *h = n; return; /* sphere, octahedral: n is the side */
  }
}
