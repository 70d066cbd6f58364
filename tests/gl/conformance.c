/* Conformance with Mesa: scenes that fixed-function OpenGL 1.x states,
 * drawn by Mesa's software rasterizers through OSMesa (llvmpipe; softpipe
 * with GALLIUM_DRIVER=softpipe) and by lib/raster in GL mode from the same
 * arrays, compared as issue 16 says: without mip-mapping within 1 level per
 * channel on >= 99.95% of the pixels; with mip-mapping a mean difference
 * <= 0.5 and <= 2% of the pixels more than 8 levels apart.
 *
 * usage: conformance [SCENE]   (every scene without one; exit 1 on a failure)
 * The texture chains are made here (2x2 box means of the stored bytes) and
 * given to both, so the comparison is of the rasterizers, not of mip filters. */
#include "texkit/texkit.h"

#include <GL/osmesa.h>
#include <GL/gl.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

enum { W = 256, H = 256, TEX = 64 };

/* ---- a scene: arrays both renderers draw ----------------------------------- */

typedef struct scene {
  const char *name;
  int ntri;
  float *pos, *normal, *uv; /* 3, 3, 2 per corner: corner k of triangle t is 3 t + k */
  double eye[3], target[3], fovy, near_plane, far_plane;
  int ortho;
  double ortho_h;
  double model_rot_y, model_t[3]; /* degrees about +Y, then a translation (applied after) */
  int lit, flat, local_viewer;
  int nlights;
  float lpos[2][4], lamb[2][3], ldif[2][3], lspec[2][3], latt[2][3];
  float gamb[3];
  float ka[3], kd[3], ks[3], ke[3], ns, alpha;
  int textured, mipmapped;
  tk_sample_filter min_f, mag_f;
  tk_wrap wrap;
  tk_tex_env env;
  int tex_size;
  tk_texgen texgen[2];
} scene;

static float *corner_buf(int ntri, int n) { return calloc((size_t)ntri * 3 * n, sizeof(float)); }

static void put(float *dst, int corner, int n, const double *v) {
  for (int k = 0; k < n; k++) dst[corner * n + k] = (float)v[k];
}

static void sphere(scene *s, int rings, int segs) {
  s->ntri = rings * segs * 2;
  s->pos = corner_buf(s->ntri, 3), s->normal = corner_buf(s->ntri, 3), s->uv = corner_buf(s->ntri, 2);
  int c = 0;
  for (int r = 0; r < rings; r++)
    for (int g = 0; g < segs; g++) {
      const int quad[6][2] = {{r, g}, {r + 1, g}, {r + 1, g + 1}, {r, g}, {r + 1, g + 1}, {r, g + 1}};
      for (int k = 0; k < 6; k++, c++) {
        const double th = M_PI * quad[k][0] / rings, ph = 2 * M_PI * quad[k][1] / segs;
        const double p[3] = {sin(th) * sin(ph), cos(th), sin(th) * cos(ph)}, uv[2] = {(double)quad[k][1] / segs, 1 - (double)quad[k][0] / rings};
        put(s->pos, c, 3, p), put(s->normal, c, 3, p), put(s->uv, c, 2, uv);
      }
    }
}

/* a unit cube centred at the origin, a normal per face (hard edges), u-v 0..1 per face */
static void cube(scene *s) {
  s->ntri = 12;
  s->pos = corner_buf(12, 3), s->normal = corner_buf(12, 3), s->uv = corner_buf(12, 2);
  int c = 0;
  for (int axis = 0; axis < 3; axis++)
    for (int sign = -1; sign <= 1; sign += 2) {
      double n[3] = {0, 0, 0}, a[3] = {0, 0, 0}, b[3] = {0, 0, 0};
      n[axis] = sign;
      a[(axis + 1) % 3] = 1, b[(axis + 2) % 3] = 1; /* a x b = +axis */
      if (sign < 0) b[(axis + 2) % 3] = -1;
      const double q[4][2] = {{-0.5, -0.5}, {0.5, -0.5}, {0.5, 0.5}, {-0.5, 0.5}};
      const int order[6] = {0, 1, 2, 0, 2, 3};
      for (int k = 0; k < 6; k++, c++) {
        const double *e = q[order[k]];
        double p[3], uv[2] = {e[0] + 0.5, e[1] + 0.5};
        for (int j = 0; j < 3; j++) p[j] = 0.5 * n[j] + e[0] * a[j] + e[1] * b[j];
        put(s->pos, c, 3, p), put(s->normal, c, 3, n), put(s->uv, c, 2, uv);
      }
    }
}

/* a quad from (x0, y0, z0) spanning a and b, u-v from uv0 spanning du, dv */
static void quad(scene *s, const double o[3], const double a[3], const double b[3], const double uv0[2], double du,
                 double dv) {
  s->ntri = 2;
  s->pos = corner_buf(2, 3), s->normal = corner_buf(2, 3), s->uv = corner_buf(2, 2);
  const double q[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  const int order[6] = {0, 1, 2, 0, 2, 3};
  double n[3] = {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
  const double l = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  for (int j = 0; j < 3; j++) n[j] /= l;
  for (int k = 0; k < 6; k++) {
    const double *e = q[order[k]];
    double p[3], uv[2] = {uv0[0] + e[0] * du, uv0[1] + e[1] * dv};
    for (int j = 0; j < 3; j++) p[j] = o[j] + e[0] * a[j] + e[1] * b[j];
    put(s->pos, k, 3, p), put(s->normal, k, 3, n), put(s->uv, k, 2, uv);
  }
}

/* texel (i, j) of level 0, j from the bottom: smooth ramps and a checker */
static void texel(int i, int j, int n, uint8_t out[4]) {
  out[0] = (uint8_t)(i * 255 / (n - 1));
  out[1] = (uint8_t)(j * 255 / (n - 1));
  out[2] = ((i / 8 + j / 8) % 2) ? 230 : 20;
  out[3] = 255;
}

/* the chain, each level in GL's row order (row 0 = t = 0, the bottom) */
typedef struct chain {
  int levels;
  int size[16];
  uint8_t *data[16];
} chain;

static void make_chain(int n, int mipmapped, chain *c) {
  memset(c, 0, sizeof *c);
  c->size[0] = n;
  c->data[0] = malloc((size_t)n * n * 4);
  for (int j = 0; j < n; j++)
    for (int i = 0; i < n; i++) texel(i, j, n, c->data[0] + 4 * ((size_t)j * n + i));
  c->levels = 1;
  while (mipmapped && c->size[c->levels - 1] > 1) {
    const int m = c->size[c->levels - 1], h = m / 2;
    const uint8_t *s = c->data[c->levels - 1];
    uint8_t *d = malloc((size_t)h * h * 4);
    for (int j = 0; j < h; j++)
      for (int i = 0; i < h; i++)
        for (int k = 0; k < 4; k++) {
          const int sum = s[4 * ((2 * j) * m + 2 * i) + k] + s[4 * ((2 * j) * m + 2 * i + 1) + k] +
                          s[4 * ((2 * j + 1) * m + 2 * i) + k] + s[4 * ((2 * j + 1) * m + 2 * i + 1) + k];
          d[4 * (j * h + i) + k] = (uint8_t)((sum + 2) / 4);
        }
    c->size[c->levels] = h;
    c->data[c->levels++] = d;
  }
}

static void free_chain(chain *c) {
  for (int k = 0; k < c->levels; k++) free(c->data[k]);
}

/* ---- the camera, as both see it --------------------------------------------- */

/* rows first: view (gluLookAt) and model (rotation about Y, then translation) */
static void view_matrix(const scene *s, double m[16]) {
  double f[3], up[3] = {0, 1, 0}, sx[3], u[3];
  for (int k = 0; k < 3; k++) f[k] = s->target[k] - s->eye[k];
  double l = sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
  for (int k = 0; k < 3; k++) f[k] /= l;
  sx[0] = f[1] * up[2] - f[2] * up[1], sx[1] = f[2] * up[0] - f[0] * up[2], sx[2] = f[0] * up[1] - f[1] * up[0];
  l = sqrt(sx[0] * sx[0] + sx[1] * sx[1] + sx[2] * sx[2]);
  for (int k = 0; k < 3; k++) sx[k] /= l;
  u[0] = sx[1] * f[2] - sx[2] * f[1], u[1] = sx[2] * f[0] - sx[0] * f[2], u[2] = sx[0] * f[1] - sx[1] * f[0];
  const double *rows[3] = {sx, u, f};
  memset(m, 0, 16 * sizeof *m);
  for (int r = 0; r < 3; r++) {
    const double sg = r == 2 ? -1 : 1;
    for (int k = 0; k < 3; k++) m[4 * r + k] = sg * rows[r][k];
    m[4 * r + 3] = -sg * (rows[r][0] * s->eye[0] + rows[r][1] * s->eye[1] + rows[r][2] * s->eye[2]);
  }
  m[15] = 1;
}

static void model_matrix(const scene *s, double m[16]) {
  const double a = s->model_rot_y * M_PI / 180;
  memset(m, 0, 16 * sizeof *m);
  m[0] = cos(a), m[2] = sin(a), m[5] = 1, m[8] = -sin(a), m[10] = cos(a), m[15] = 1;
  m[3] = s->model_t[0], m[7] = s->model_t[1], m[11] = s->model_t[2];
}

static void load_gl(const double rows[16]) {
  double col[16];
  for (int r = 0; r < 4; r++)
    for (int c = 0; c < 4; c++) col[4 * c + r] = rows[4 * r + c];
  glMultMatrixd(col);
}

static GLenum gl_filter(tk_sample_filter f) {
  const GLenum t[6] = {GL_NEAREST, GL_LINEAR, GL_NEAREST_MIPMAP_NEAREST, GL_LINEAR_MIPMAP_NEAREST,
                       GL_NEAREST_MIPMAP_LINEAR, GL_LINEAR_MIPMAP_LINEAR};
  return t[f];
}

static GLenum gl_wrap(tk_wrap w) { return w == TK_WRAP_REPEAT ? GL_REPEAT : w == TK_WRAP_MIRROR ? GL_MIRRORED_REPEAT : GL_CLAMP_TO_EDGE; }

/* ---- Mesa ---------------------------------------------------------------------- */

static void draw_mesa(const scene *s, const chain *c, uint8_t *rgba) {
  glViewport(0, 0, W, H);
  glClearColor(0, 0, 0, 0);
  glClearDepth(1);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glDisable(GL_CULL_FACE);
  glDisable(GL_DITHER);
  glEnable(GL_NORMALIZE);
  glMatrixMode(GL_PROJECTION);
  glLoadIdentity();
  if (s->ortho) glOrtho(-s->ortho_h * W / H, s->ortho_h * W / H, -s->ortho_h, s->ortho_h, s->near_plane, s->far_plane);
  else {
    const double t = s->near_plane * tan(s->fovy * M_PI / 360);
    glFrustum(-t * W / H, t * W / H, -t, t, s->near_plane, s->far_plane);
  }
  glMatrixMode(GL_MODELVIEW);
  glLoadIdentity();
  double v[16], m[16];
  view_matrix(s, v);
  load_gl(v);
  glShadeModel(s->flat ? GL_FLAT : GL_SMOOTH);
  if (s->lit) {
    glEnable(GL_LIGHTING);
    glEnable(GL_NORMALIZE);
    const float g[4] = {s->gamb[0], s->gamb[1], s->gamb[2], 1};
    glLightModelfv(GL_LIGHT_MODEL_AMBIENT, g);
    glLightModeli(GL_LIGHT_MODEL_LOCAL_VIEWER, s->local_viewer);
    for (int i = 0; i < s->nlights; i++) {
      const GLenum l = GL_LIGHT0 + i;
      const float a[4] = {s->lamb[i][0], s->lamb[i][1], s->lamb[i][2], 1}, d[4] = {s->ldif[i][0], s->ldif[i][1], s->ldif[i][2], 1},
                  sp[4] = {s->lspec[i][0], s->lspec[i][1], s->lspec[i][2], 1};
      glEnable(l);
      glLightfv(l, GL_POSITION, s->lpos[i]); /* world space: the view is the modelview now */
      glLightfv(l, GL_AMBIENT, a);
      glLightfv(l, GL_DIFFUSE, d);
      glLightfv(l, GL_SPECULAR, sp);
      glLightf(l, GL_CONSTANT_ATTENUATION, s->latt[i][0]);
      glLightf(l, GL_LINEAR_ATTENUATION, s->latt[i][1]);
      glLightf(l, GL_QUADRATIC_ATTENUATION, s->latt[i][2]);
    }
    const float ka[4] = {s->ka[0], s->ka[1], s->ka[2], 1}, kd[4] = {s->kd[0], s->kd[1], s->kd[2], s->alpha},
                ks[4] = {s->ks[0], s->ks[1], s->ks[2], 1}, ke[4] = {s->ke[0], s->ke[1], s->ke[2], 1};
    glMaterialfv(GL_FRONT_AND_BACK, GL_AMBIENT, ka);
    glMaterialfv(GL_FRONT_AND_BACK, GL_DIFFUSE, kd);
    glMaterialfv(GL_FRONT_AND_BACK, GL_SPECULAR, ks);
    glMaterialfv(GL_FRONT_AND_BACK, GL_EMISSION, ke);
    glMaterialf(GL_FRONT_AND_BACK, GL_SHININESS, s->ns);
  } else {
    glDisable(GL_LIGHTING);
    glColor4f(s->kd[0], s->kd[1], s->kd[2], s->alpha);
  }
  GLuint tex = 0;
  if (s->textured) {
    glGenTextures(1, &tex);
    glBindTexture(GL_TEXTURE_2D, tex);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    for (int k = 0; k < c->levels; k++)
      glTexImage2D(GL_TEXTURE_2D, k, GL_RGBA8, c->size[k], c->size[k], 0, GL_RGBA, GL_UNSIGNED_BYTE, c->data[k]);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, c->levels - 1);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, (GLint)gl_filter(s->min_f));
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, (GLint)gl_filter(s->mag_f));
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, (GLint)gl_wrap(s->wrap));
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, (GLint)gl_wrap(s->wrap));
    const GLint env = s->env == TK_TEX_ENV_REPLACE ? GL_REPLACE : s->env == TK_TEX_ENV_DECAL ? GL_DECAL : GL_MODULATE;
    glTexEnvi(GL_TEXTURE_ENV, GL_TEXTURE_ENV_MODE, env);
    glEnable(GL_TEXTURE_2D);
  } else {
    glDisable(GL_TEXTURE_2D);
  }
  for (int c = 0; c < 2; c++) { /* eye planes are given here, under the view alone... */
    const GLenum coord = c ? GL_T : GL_S, on = c ? GL_TEXTURE_GEN_T : GL_TEXTURE_GEN_S;
    const tk_texgen *g = &s->texgen[c];
    if (!g->mode) {
      glDisable(on);
      continue;
    }
    const GLint mode = g->mode == TK_TEXGEN_OBJECT_LINEAR ? GL_OBJECT_LINEAR : g->mode == TK_TEXGEN_EYE_LINEAR ? GL_EYE_LINEAR : GL_SPHERE_MAP;
    glTexGeni(coord, GL_TEXTURE_GEN_MODE, mode);
    if (g->mode == TK_TEXGEN_OBJECT_LINEAR) glTexGenfv(coord, GL_OBJECT_PLANE, g->plane);
    if (g->mode == TK_TEXGEN_EYE_LINEAR) { /* ...so in eye space: under an identity modelview */
      glPushMatrix();
      glLoadIdentity();
      glTexGenfv(coord, GL_EYE_PLANE, g->plane);
      glPopMatrix();
    }
    glEnable(on);
  }
  model_matrix(s, m);
  load_gl(m);
  glBegin(GL_TRIANGLES);
  for (int k = 0; k < 3 * s->ntri; k++) {
    glNormal3fv(s->normal + 3 * k);
    glTexCoord2fv(s->uv + 2 * k);
    glVertex3fv(s->pos + 3 * k);
  }
  glEnd();
  glFinish();
  /* OSMesa's rows run from the bottom: turn them to the image's order */
  uint8_t *tmp = malloc((size_t)W * H * 4);
  glReadPixels(0, 0, W, H, GL_RGBA, GL_UNSIGNED_BYTE, tmp);
  for (int j = 0; j < H; j++) memcpy(rgba + (size_t)(H - 1 - j) * W * 4, tmp + (size_t)j * W * 4, (size_t)W * 4);
  free(tmp);
  if (s->textured) glDeleteTextures(1, &tex);
  for (int i = 0; i < s->nlights; i++) glDisable(GL_LIGHT0 + i);
}

/* ---- texkit ---------------------------------------------------------------------- */

static int draw_texkit(const scene *s, const chain *c, tk_image *out) {
  tk_mesh m;
  memset(&m, 0, sizeof m);
  const int nc = 3 * s->ntri;
  m.num_vertices = nc, m.positions = s->pos;
  m.num_faces = s->ntri, m.num_corners = nc, m.num_polygons = s->ntri;
  m.face_start = malloc(sizeof(int32_t) * (size_t)(s->ntri + 1));
  m.corner_vertex = malloc(sizeof(int32_t) * (size_t)nc);
  for (int f = 0; f <= s->ntri; f++) m.face_start[f] = 3 * f;
  for (int k = 0; k < nc; k++) m.corner_vertex[k] = k;
  m.corner_normal = s->normal, m.corner_uv = s->uv;
  tk_raster_opts o;
  tk_raster_opts_init(&o);
  o.width = W, o.height = H, o.gl = 1, o.specular = TK_SPECULAR_BLINN;
  o.shading = !s->lit ? TK_SHADING_UNLIT : s->flat ? TK_SHADING_FLAT : TK_SHADING_GOURAUD;
  o.infinite_viewer = !s->local_viewer;
  memcpy(o.camera.eye, s->eye, sizeof s->eye);
  memcpy(o.camera.target, s->target, sizeof s->target);
  o.camera.fovy = s->fovy, o.camera.near_plane = s->near_plane, o.camera.far_plane = s->far_plane;
  o.camera.orthographic = s->ortho, o.camera.ortho_height = s->ortho_h;
  o.num_lights = s->nlights, o.no_default_light = 1;
  for (int i = 0; i < s->nlights; i++) {
    memcpy(o.lights[i].position, s->lpos[i], sizeof s->lpos[i]);
    memcpy(o.lights[i].ambient, s->lamb[i], sizeof s->lamb[i]);
    memcpy(o.lights[i].diffuse, s->ldif[i], sizeof s->ldif[i]);
    memcpy(o.lights[i].specular, s->lspec[i], sizeof s->lspec[i]);
    memcpy(o.lights[i].attenuation, s->latt[i], sizeof s->latt[i]);
  }
  memcpy(o.global_ambient, s->gamb, sizeof s->gamb);
  o.no_global_ambient = !s->gamb[0] && !s->gamb[1] && !s->gamb[2];
  tk_raster_object ob;
  memset(&ob, 0, sizeof ob);
  ob.mesh = &m;
  model_matrix(s, ob.model);
  memcpy(ob.material.ambient, s->ka, sizeof s->ka), memcpy(ob.material.diffuse, s->kd, sizeof s->kd);
  memcpy(ob.material.specular, s->ks, sizeof s->ks), memcpy(ob.material.emission, s->ke, sizeof s->ke);
  ob.material.shininess = s->ns, ob.material.alpha = s->alpha;
  tk_mip_chain mc;
  tk_texture tx;
  memset(&mc, 0, sizeof mc);
  memset(&tx, 0, sizeof tx);
  int rc = 0;
  if (s->textured) {
    mc.num_levels = c->levels;
    for (int k = 0; k < c->levels; k++) { /* the image's rows from the top */
      const int n = c->size[k];
      rc |= tk_image_alloc(NULL, n, n, 4, TK_FORMAT_U8, &mc.levels[k]) != TK_OK;
      if (rc) break;
      for (int j = 0; j < n; j++) memcpy((uint8_t *)mc.levels[k].data + (size_t)(n - 1 - j) * n * 4, c->data[k] + (size_t)j * n * 4, (size_t)n * 4);
    }
    tk_texture_opts to;
    tk_texture_opts_init(&to);
    to.values = TK_VALUES_STORED;
    if (!rc) rc = tk_texture_from_chain(NULL, &mc, &to, &tx) != TK_OK;
    ob.texture = &tx;
    ob.sampler.min_filter = s->min_f, ob.sampler.mag_filter = s->mag_f;
    ob.sampler.wrap_s = ob.sampler.wrap_t = s->wrap;
    ob.tex_env = s->env;
    memcpy(ob.texgen, s->texgen, sizeof s->texgen);
  }
  if (!rc) rc = tk_raster_render(NULL, &ob, 1, &o, out) != TK_OK;
  tk_texture_free(NULL, &tx);
  for (int k = 0; k < mc.num_levels; k++) tk_image_free(NULL, &mc.levels[k]);
  free(m.face_start);
  free(m.corner_vertex);
  return rc;
}

/* ---- the scenes -------------------------------------------------------------------- */

static void base_lit(scene *s) {
  s->eye[1] = 0.5, s->eye[2] = 4, s->fovy = 35, s->near_plane = 1, s->far_plane = 10;
  s->model_rot_y = 20, s->model_t[0] = 0.1;
  s->lit = 1, s->local_viewer = 1, s->nlights = 2;
  const float p0[4] = {2, 3, 4, 1}, p1[4] = {-1, -0.3f, 0.8f, 0};
  memcpy(s->lpos[0], p0, sizeof p0), memcpy(s->lpos[1], p1, sizeof p1);
  for (int k = 0; k < 3; k++) {
    s->lamb[0][k] = 0.05f, s->ldif[0][k] = 0.8f, s->lspec[0][k] = 0.6f;
    s->gamb[k] = 0.1f, s->ks[k] = 0.5f, s->ke[k] = 0.02f;
  }
  s->latt[0][0] = 0.3f, s->latt[0][1] = 0.05f, s->latt[0][2] = 0.01f, s->latt[1][0] = 1;
  s->ldif[1][0] = 0.2f, s->ldif[1][1] = 0.3f, s->ldif[1][2] = 0.5f, s->lspec[1][2] = 0.4f;
  s->ka[0] = 0.3f, s->ka[1] = 0.2f, s->ka[2] = 0.2f;
  s->kd[0] = 0.6f, s->kd[1] = 0.45f, s->kd[2] = 0.3f;
  s->ns = 20, s->alpha = 1;
}

static const char *const filter_names[6] = {"nearest", "linear", "nearest_mipmap_nearest", "linear_mipmap_nearest",
                                            "nearest_mipmap_linear", "linear_mipmap_linear"};

/* scene number i (0..count-1) into s; 0 past the end */
static int make_scene(int i, scene *s, char *name, size_t nsize) {
  memset(s, 0, sizeof *s);
  s->tex_size = TEX;
  if (i == 0) {
    base_lit(s);
    sphere(s, 24, 48);
    snprintf(name, nsize, "gouraud_two_lights_attenuation");
  } else if (i == 1) {
    base_lit(s);
    s->flat = 1, s->local_viewer = 0;
    sphere(s, 12, 24);
    snprintf(name, nsize, "flat_provoking_vertex");
  } else if (i >= 2 && i < 2 + 18) { /* a receding textured floor, each filter and wrap */
    const int f = (i - 2) / 3, w = (i - 2) % 3;
    s->eye[1] = 1, s->eye[2] = 2, s->target[2] = -4, s->fovy = 60, s->near_plane = 0.1, s->far_plane = 100;
    if (f >= 2) { /* mip-mapped: far into the distance */
      const double o[3] = {-6, 0, 1.5}, a[3] = {12, 0, 0}, b[3] = {0, 0, -30}, uv0[2] = {-1.3, -0.6};
      quad(s, o, a, b, uv0, 4, 10);
    } else { /* not: near enough that a texel stays about a pixel or more */
      const double o[3] = {-1.6, -0.5, 0}, a[3] = {3.2, 0.27, 0}, b[3] = {0.23, 1.6, -2.2}, uv0[2] = {-1.37, -0.61};
      quad(s, o, a, b, uv0, 3, 3);
      s->eye[1] = 0.5, s->target[1] = 0, s->target[2] = -1;
    }
    s->kd[0] = s->kd[1] = s->kd[2] = 1, s->alpha = 1;
    s->textured = 1, s->min_f = (tk_sample_filter)f, s->mag_f = TK_SAMPLE_LINEAR, s->wrap = (tk_wrap)w;
    s->mipmapped = f >= 2, s->env = TK_TEX_ENV_REPLACE;
    snprintf(name, nsize, "floor_%s_%s", filter_names[f], tk_wrap_name((tk_wrap)w));
  } else if (i == 20) {
    base_lit(s);
    cube(s);
    s->eye[0] = 1.6, s->eye[1] = 1.3, s->eye[2] = 2.2, s->fovy = 40;
    s->model_rot_y = 10, s->model_t[0] = 0;
    s->kd[0] = s->kd[1] = s->kd[2] = 0.9f;
    s->textured = 1, s->min_f = TK_SAMPLE_LINEAR, s->mag_f = TK_SAMPLE_LINEAR, s->wrap = TK_WRAP_CLAMP;
    s->env = TK_TEX_ENV_MODULATE;
    snprintf(name, nsize, "cube_lit_textured_hard_edges");
  } else if (i == 21) {
    s->ortho = 1, s->ortho_h = 1, s->eye[2] = 2, s->near_plane = 1, s->far_plane = 3;
    const double o[3] = {-0.93, -0.87, 0}, a[3] = {1.9, 0.05, 0}, b[3] = {-0.04, 1.8, 0}, uv0[2] = {0, 0};
    quad(s, o, a, b, uv0, 1, 1);
    s->kd[0] = s->kd[1] = s->kd[2] = 1, s->alpha = 1;
    s->textured = 1, s->min_f = TK_SAMPLE_LINEAR, s->mag_f = TK_SAMPLE_LINEAR, s->wrap = TK_WRAP_CLAMP;
    s->env = TK_TEX_ENV_REPLACE, s->tex_size = 8;
    snprintf(name, nsize, "bilinear_magnification");
  } else if (i >= 22 && i < 25) { /* texgen on a sphere */
    base_lit(s);
    s->lit = 0, s->kd[0] = s->kd[1] = s->kd[2] = 1;
    sphere(s, 24, 48);
    s->textured = 1, s->min_f = TK_SAMPLE_LINEAR, s->mag_f = TK_SAMPLE_LINEAR, s->wrap = TK_WRAP_REPEAT;
    s->env = TK_TEX_ENV_REPLACE;
    const tk_texgen_mode mode = i == 22 ? TK_TEXGEN_OBJECT_LINEAR : i == 23 ? TK_TEXGEN_EYE_LINEAR : TK_TEXGEN_SPHERE_MAP;
    const float ps[4] = {0.6f, 0, 0.25f, 0.5f}, pt[4] = {0.1f, 0.7f, 0, 0.45f};
    s->texgen[0].mode = s->texgen[1].mode = mode;
    memcpy(s->texgen[0].plane, ps, sizeof ps), memcpy(s->texgen[1].plane, pt, sizeof pt);
    snprintf(name, nsize, "texgen_%s", tk_texgen_name(mode));
  } else {
    return 0;
  }
  return 1;
}

static void free_scene(scene *s) {
  free(s->pos), free(s->normal), free(s->uv);
}

/* compares RGB; 1 when within the bounds (mipmapped: the looser one) */
static int compare(const char *name, int mipmapped, const uint8_t *a, const uint8_t *b) {
  long within1 = 0, over8 = 0, n = (long)W * H;
  double sum = 0;
  int worst = 0;
  for (long p = 0; p < n; p++) {
    int d = 0;
    for (int k = 0; k < 3; k++) {
      const int e = abs(a[4 * p + k] - b[4 * p + k]);
      d = e > d ? e : d;
      sum += e;
    }
    within1 += d <= 1, over8 += d > 8, worst = d > worst ? d : worst;
  }
  const double share1 = (double)within1 / n, mean = sum / (3.0 * n), share8 = (double)over8 / n;
  const int ok = mipmapped ? mean <= 0.5 && share8 <= 0.02 : share1 >= 0.9995;
  printf("%-44s %s  within 1: %8.4f%%  mean %.3f  over 8: %.4f%%  worst %3d  %s\n", name, mipmapped ? "mip" : "   ",
         100 * share1, mean, 100 * share8, worst, ok ? "ok" : "FAILED");
  return ok;
}

int main(int argc, char **argv) {
  const char *want = argc > 1 ? argv[1] : NULL;
  OSMesaContext ctx = OSMesaCreateContextExt(OSMESA_RGBA, 24, 0, 0, NULL);
  uint8_t *buf = malloc((size_t)W * H * 4), *mesa = malloc((size_t)W * H * 4);
  if (!ctx || !OSMesaMakeCurrent(ctx, buf, GL_UNSIGNED_BYTE, W, H)) {
    fprintf(stderr, "conformance: no OSMesa context\n");
    return 1;
  }
  const char *renderer = (const char *)glGetString(GL_RENDERER);
  const int softpipe = renderer && strstr(renderer, "softpipe") != NULL;
  printf("Mesa: %s, %s\n", renderer, (const char *)glGetString(GL_VERSION));
  const char *dump = getenv("TK_GL_DUMP"); /* a folder: both renders of each scene as PNGs */
  int failed = 0, ran = 0;
  scene s;
  char name[128];
  for (int i = 0; make_scene(i, &s, name, sizeof name); i++) {
    if (want && strcmp(want, name)) {
      free_scene(&s);
      continue;
    }
    chain c;
    memset(&c, 0, sizeof c);
    if (s.textured) make_chain(s.tex_size, s.mipmapped, &c);
    draw_mesa(&s, &c, mesa);
    tk_image ours;
    if (draw_texkit(&s, &c, &ours)) {
      printf("%s: texkit did not render\n", name);
      failed++;
    } else {
      /* softpipe's NEAREST picks the other texel along texel edges more often
       * than llvmpipe and texkit do (its attribute planes are less exact:
       * llvmpipe and softpipe differ on 1.9% of floor_nearest_repeat's
       * pixels, texkit and llvmpipe on 0.02%): there the mip-mapped bound */
      const int loose = softpipe && s.textured && s.min_f == TK_SAMPLE_NEAREST;
      failed += !compare(name, s.mipmapped || loose, mesa, ours.data);
      if (dump) {
        char path[512];
        tk_image m = ours;
        m.data = mesa;
        snprintf(path, sizeof path, "%s/%s_mesa.png", dump, name);
        tk_image_write(NULL, path, &m, NULL);
        snprintf(path, sizeof path, "%s/%s_texkit.png", dump, name);
        tk_image_write(NULL, path, &ours, NULL);
      }
      tk_image_free(NULL, &ours);
    }
    ran++;
    free_chain(&c);
    free_scene(&s);
  }
  OSMesaDestroyContext(ctx);
  free(buf), free(mesa);
  if (!ran) {
    fprintf(stderr, "conformance: no scene named '%s'\n", want ? want : "");
    return 2;
  }
  return failed ? 1 : 0;
}
