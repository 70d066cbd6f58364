/* The reference rasterizer (lib/raster): coverage, depth, clipping,
 * lighting against the formula, shading modes, texturing. Scenes are made
 * here, analytic, and every expectation is computed from its rule. */
#include "tk_test.h"

#include "texkit/texkit.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

TEST_MAIN()

/* ---- scenes ------------------------------------------------------------------ */

/* A triangle mesh over caller arrays (never freed: the renderer borrows). */
enum { MAXV = 20000, MAXF = 20000 };
typedef struct scene_mesh {
  tk_mesh m;
  float pos[3 * MAXV];
  int32_t start[MAXF + 1], corner[3 * MAXF];
  float uv[2 * 3 * MAXF], normal[3 * 3 * MAXF];
} scene_mesh;

static scene_mesh *mesh_new(void) {
  scene_mesh *s = calloc(1, sizeof *s);
  s->m.positions = s->pos, s->m.face_start = s->start, s->m.corner_vertex = s->corner;
  return s;
}

static int32_t add_vertex(scene_mesh *s, double x, double y, double z) {
  const int32_t v = s->m.num_vertices++;
  s->pos[3 * v] = (float)x, s->pos[3 * v + 1] = (float)y, s->pos[3 * v + 2] = (float)z;
  return v;
}

static void add_tri(scene_mesh *s, int32_t a, int32_t b, int32_t c) {
  const int32_t f = s->m.num_faces++, k = 3 * f;
  s->corner[k] = a, s->corner[k + 1] = b, s->corner[k + 2] = c;
  s->start[f + 1] = k + 3;
  s->m.num_corners = k + 3;
  s->m.num_polygons = f + 1;
}

/* An orthographic camera looking down -Z at a w x h window in which world
 * (x, y) is GL window position (x, y): pixel (i, j) from the bottom has its
 * centre at (i + 0.5, j + 0.5). */
static void window_camera(tk_raster_opts *o, int32_t w, int32_t h) {
  tk_raster_opts_init(o);
  o->width = w, o->height = h;
  o->shading = TK_SHADING_UNLIT;
  o->gl = 1;
  tk_raster_camera *c = &o->camera;
  c->eye[0] = c->target[0] = w / 2.0, c->eye[1] = c->target[1] = h / 2.0;
  c->eye[2] = 1, c->target[2] = 0;
  c->orthographic = 1, c->ortho_height = h / 2.0;
  c->near_plane = 0.5, c->far_plane = 10;
}

static tk_raster_object unlit(const tk_mesh *m, float r, float g, float b) {
  tk_raster_object ob;
  memset(&ob, 0, sizeof ob);
  ob.mesh = m;
  ob.material.diffuse[0] = r, ob.material.diffuse[1] = g, ob.material.diffuse[2] = b;
  ob.material.alpha = 1;
  return ob;
}

/* A pixel of an RGBA8 render, (i, j) with j from the bottom (GL's window). */
static const uint8_t *px(const tk_image *im, int32_t i, int32_t j) {
  return (const uint8_t *)im->data + 4 * ((size_t)(im->height - 1 - j) * im->width + i);
}

/* Adds 1 to count[] for every pixel the render covers (alpha 255). */
static void add_coverage(const tk_image *im, int *count) {
  for (int32_t j = 0; j < im->height; j++)
    for (int32_t i = 0; i < im->width; i++) count[j * im->width + i] += px(im, i, j)[3] == 255;
}

/* Renders each face of s alone and counts, per pixel, the faces covering it. */
static void count_faces(const scene_mesh *s, int32_t w, int32_t h, int *count) {
  tk_raster_opts o;
  window_camera(&o, w, h);
  memset(count, 0, (size_t)w * h * sizeof *count);
  scene_mesh *one = mesh_new();
  memcpy(one->pos, s->pos, sizeof s->pos);
  one->m.num_vertices = s->m.num_vertices;
  for (int32_t f = 0; f < s->m.num_faces; f++) {
    one->m.num_faces = 0;
    add_tri(one, s->corner[3 * f], s->corner[3 * f + 1], s->corner[3 * f + 2]);
    tk_raster_object ob = unlit(&one->m, 1, 1, 1);
    tk_image im;
    CHECK_OK(tk_raster_render(NULL, &ob, 1, &o, &im));
    if (im.data) add_coverage(&im, count);
    tk_image_free(NULL, &im);
  }
  free(one);
}

/* ---- coverage ------------------------------------------------------------------ */

/* A fan around a centre, its rim on pixel centres, pixel corners and odd
 * places, and a grid of triangles sharing edges (some through pixel
 * centres, a few vertices moved off the grid) over the whole window: every
 * pixel centre of the fan's inside, and every pixel of the window, is
 * covered exactly once. */
TEST(watertight_fan_and_grid) {
  enum { W = 64, H = 48 };
  int *count = malloc(sizeof(int) * W * H);
  scene_mesh *s = mesh_new();
  const int32_t centre = add_vertex(s, 31.5, 23.5, 0); /* on a pixel centre */
  const int n = 37;
  int32_t rim[37];
  for (int k = 0; k < n; k++) {
    const double a = 2 * M_PI * k / n, r = k % 3 == 0 ? 20 : k % 3 == 1 ? 17.25 : 19.5;
    double x = 31.5 + r * cos(a), y = 23.5 + r * sin(a) * 0.9;
    if (k % 4 == 0) x = floor(x) + 0.5, y = floor(y) + 0.5; /* pixel centres: edges through centres */
    rim[k] = add_vertex(s, x, y, 0);
  }
  for (int k = 0; k < n; k++) add_tri(s, centre, rim[k], rim[(k + 1) % n]);
  count_faces(s, W, H, count);
  int inside = 0, bad = 0;
  for (int32_t j = 0; j < H; j++)
    for (int32_t i = 0; i < W; i++) {
      const double dx = i + 0.5 - 31.5, dy = (j + 0.5 - 23.5) / 0.9;
      if (dx * dx + dy * dy < 16 * 16) inside++, bad += count[j * W + i] != 1; /* well inside the rim */
      bad += count[j * W + i] > 1;
    }
  CHECK(inside > 600);
  CHECK_INT(bad, 0);

  /* the grid: 8 x 6 cells of 8 x 8 pixels, corners on pixel centres, moved */
  free(s);
  s = mesh_new();
  int32_t g[9][7];
  for (int a = 0; a <= 8; a++)
    for (int b = 0; b <= 6; b++) {
      double x = a * 8.0, y = b * 8.0;
      if (a > 0 && a < 8 && b > 0 && b < 6) {
        x += 0.5, y += 0.5; /* centres */
        if ((a + b) % 3 == 0) x += 0.3, y -= 1.0 / 7;
      }
      g[a][b] = add_vertex(s, a == 8 ? W + 0.5 : a == 0 ? -0.5 : x, b == 6 ? H + 0.5 : b == 0 ? -0.5 : y, 0);
    }
  for (int a = 0; a < 8; a++)
    for (int b = 0; b < 6; b++) {
      if ((a + b) % 2) {
        add_tri(s, g[a][b], g[a + 1][b], g[a + 1][b + 1]);
        add_tri(s, g[a][b], g[a + 1][b + 1], g[a][b + 1]);
      } else { /* the other diagonal, and clockwise: back faces count too */
        add_tri(s, g[a][b], g[a][b + 1], g[a + 1][b]);
        add_tri(s, g[a + 1][b], g[a][b + 1], g[a + 1][b + 1]);
      }
    }
  count_faces(s, W, H, count);
  bad = 0;
  for (int k = 0; k < W * H; k++) bad += count[k] != 1;
  CHECK_INT(bad, 0);
  free(s);
  free(count);
}

/* Two right triangles make the square of pixel centres (i + 0.5, j + 0.5),
 * i = 0..8, j = 0..8, their edges through the centres. The top-left rule
 * (image rows down): the lower-left one keeps its left edge and loses its
 * bottom and its hypotenuse (a right edge); the upper-right one keeps its
 * top edge and the hypotenuse (a left edge), loses its right edge. */
TEST(exact_coverage_top_left) {
  enum { W = 16, H = 12 };
  int count[W * H];
  scene_mesh *s = mesh_new();
  add_tri(s, add_vertex(s, 0.5, 0.5, 0), add_vertex(s, 8.5, 0.5, 0), add_vertex(s, 0.5, 8.5, 0));
  count_faces(s, W, H, count);
  int bad = 0, n = 0;
  for (int32_t j = 0; j < H; j++)
    for (int32_t i = 0; i < W; i++) {
      const int want = i >= 0 && j >= 1 && i + j < 8;
      n += want;
      bad += count[j * W + i] != want;
    }
  CHECK_INT(n, 28);
  CHECK_INT(bad, 0);
  free(s);
  s = mesh_new();
  add_tri(s, add_vertex(s, 8.5, 8.5, 0), add_vertex(s, 0.5, 8.5, 0), add_vertex(s, 8.5, 0.5, 0));
  count_faces(s, W, H, count);
  bad = n = 0;
  for (int32_t j = 0; j < H; j++)
    for (int32_t i = 0; i < W; i++) {
      const int want = i <= 7 && j <= 8 && i + j >= 8;
      n += want;
      bad += count[j * W + i] != want;
    }
  CHECK_INT(n, 36);
  CHECK_INT(bad, 0);
  free(s);
}

/* ---- depth and clipping ---------------------------------------------------------- */

/* Two planes crossing at x = 32: z = (x - 32) / 64 (red) and z = -(x - 32)
 * / 64 (green). Looking down -Z, the nearer (larger z) shows: green left of
 * the line, red right of it, whichever is drawn first. */
TEST(depth_test_crossing_planes) {
  enum { W = 64, H = 32 };
  for (int order = 0; order < 2; order++) {
    scene_mesh *a = mesh_new(), *b = mesh_new();
    scene_mesh *p[2] = {a, b};
    for (int k = 0; k < 2; k++) {
      const double s = k == 0 ? 1 : -1;
      const int32_t v0 = add_vertex(p[k], -1, -1, s * (-1 - 32) / 64), v1 = add_vertex(p[k], W + 1, -1, s * (W + 1 - 32) / 64);
      const int32_t v2 = add_vertex(p[k], W + 1, H + 1, s * (W + 1 - 32) / 64), v3 = add_vertex(p[k], -1, H + 1, s * (-1 - 32) / 64);
      add_tri(p[k], v0, v1, v2);
      add_tri(p[k], v0, v2, v3);
    }
    tk_raster_opts o;
    window_camera(&o, W, H);
    o.camera.eye[2] = 2; /* the planes between near (0.5 from the eye) and far */
    tk_raster_object obs[2] = {unlit(&a->m, 1, 0, 0), unlit(&b->m, 0, 1, 0)};
    if (order) {
      tk_raster_object t = obs[0];
      obs[0] = obs[1], obs[1] = t;
    }
    tk_image im;
    CHECK_OK(tk_raster_render(NULL, obs, 2, &o, &im));
    int bad = 0;
    for (int32_t j = 0; j < H; j++)
      for (int32_t i = 0; i < W; i++) {
        const uint8_t *c = px(&im, i, j);
        if (i + 0.5 < 31.9) bad += !(c[1] == 255 && c[0] == 0);
        if (i + 0.5 > 32.1) bad += !(c[0] == 255 && c[1] == 0);
      }
    CHECK_INT(bad, 0);
    tk_image_free(NULL, &im);
    free(a), free(b);
  }
}

/* A ground plane y = 0 from far behind the eye to far ahead, seen from
 * height 1 looking along -Z (perspective, fovy 90): clipped at the near
 * plane (a square nearer than it is not drawn), it covers every row below the horizon down to the bottom and
 * nothing above; the far plane (100) cuts it where the ground is 100 away,
 * 1/100 of the half-height below the horizon. */
TEST(near_and_far_clipping_ground_plane) {
  enum { W = 40, H = 200 };
  scene_mesh *s = mesh_new();
  const int32_t v0 = add_vertex(s, -1e4, 0, 1e4), v1 = add_vertex(s, 1e4, 0, 1e4);
  const int32_t v2 = add_vertex(s, 1e4, 0, -1e4), v3 = add_vertex(s, -1e4, 0, -1e4);
  add_tri(s, v0, v1, v2);
  add_tri(s, v0, v2, v3);
  tk_raster_opts o;
  tk_raster_opts_init(&o);
  o.width = W, o.height = H, o.shading = TK_SHADING_UNLIT;
  o.camera.eye[1] = 1, o.camera.target[1] = 1, o.camera.target[2] = -1;
  o.camera.fovy = 90, o.camera.near_plane = 0.1, o.camera.far_plane = 100;
  /* and a red square across the view closer than the near plane: clipped away whole */
  scene_mesh *q = mesh_new();
  const int32_t q0 = add_vertex(q, -1, 0, -0.05), q1 = add_vertex(q, 1, 0, -0.05);
  const int32_t q2 = add_vertex(q, 1, 2, -0.05), q3 = add_vertex(q, -1, 2, -0.05);
  add_tri(q, q0, q1, q2);
  add_tri(q, q0, q2, q3);
  tk_raster_object ob[2] = {unlit(&s->m, 1, 1, 1), unlit(&q->m, 1, 0, 0)};
  tk_image im;
  CHECK_OK(tk_raster_render(NULL, ob, 2, &o, &im));
  int bad = 0;
  for (int32_t j = 0; j < H; j++)
    for (int32_t i = 0; i < W; i++) bad += px(&im, i, j)[1] != px(&im, i, j)[0];
  CHECK_INT(bad, 0);
  free(q);
  for (int32_t j = 0; j < H; j++) {
    /* the centre of row j is (j + 0.5 - H/2) / (H/2) of the half-height
     * below (negative) or above the horizon; the ground at depth d is at
     * -1/d, so it shows where that is below -1/100 (the far plane's
     * distance along the view axis) */
    const double t = (j + 0.5 - H / 2.0) / (H / 2.0);
    const int want = t < -1.0 / 100;
    if (fabs(t + 1.0 / 100) < 0.011) continue; /* the row at the far line */
    for (int32_t i = 0; i < W; i++) bad += (px(&im, i, j)[3] == 255) != want;
  }
  CHECK_INT(bad, 0);
  tk_image_free(NULL, &im);
  free(s);
}

TEST(options_checked_by_name) {
  tk_test_log log = {{0}, 0, 0};
  tk_ctx ctx = tk_test_ctx(&log);
  scene_mesh *s = mesh_new();
  add_tri(s, add_vertex(s, 0, 0, 0), add_vertex(s, 1, 0, 0), add_vertex(s, 0, 1, 0));
  tk_raster_object ob = unlit(&s->m, 1, 1, 1);
  tk_raster_opts o;
  tk_image im;
  tk_raster_opts_init(&o);
  o.shading = (tk_shading)9;
  CHECK_STATUS(tk_raster_render(&ctx, &ob, 1, &o, &im), TK_ERR_INVALID_ARG);
  CHECK(strstr(log.text, "opts.shading 9") != NULL);
  tk_raster_opts_init(&o);
  o.num_lights = 99;
  CHECK_STATUS(tk_raster_render(&ctx, &ob, 1, &o, &im), TK_ERR_INVALID_ARG);
  CHECK(strstr(log.text, "opts.num_lights 99") != NULL);
  tk_raster_opts_init(&o);
  CHECK_STATUS(tk_raster_render(&ctx, &ob, 1, &o, &im), TK_ERR_INVALID_ARG); /* lit, no normals */
  CHECK(strstr(log.text, "corner normals") != NULL);
  s->pos[0] = NAN;
  o.shading = TK_SHADING_UNLIT;
  CHECK_STATUS(tk_raster_render(&ctx, &ob, 1, &o, &im), TK_ERR_INVALID_ARG);
  CHECK(strstr(log.text, "vertex 0 is not finite") != NULL);
  CHECK(im.data == NULL);
  /* a zero-initialised struct is the defaults */
  s->pos[0] = 0;
  tk_raster_opts z;
  memset(&z, 0, sizeof z);
  z.shading = TK_SHADING_UNLIT;
  CHECK_OK(tk_raster_render(&ctx, &ob, 1, &z, &im));
  CHECK_INT(im.width, 512);
  tk_image_free(NULL, &im);
  free(s);
}

/* ---- lighting ------------------------------------------------------------------ */

/* A unit sphere of `rings` x `segments` quads (two triangles each) around
 * the origin, corner normals the exact sphere normals, u-v its latitude
 * and longitude; counter-clockwise seen from outside. */
static scene_mesh *sphere(int rings, int segments) {
  scene_mesh *s = mesh_new();
  s->m.corner_normal = s->normal;
  s->m.corner_uv = s->uv;
  for (int r = 0; r <= rings; r++)
    for (int g = 0; g <= segments; g++) {
      const double th = M_PI * r / rings, ph = 2 * M_PI * g / segments;
      add_vertex(s, sin(th) * sin(ph), cos(th), sin(th) * cos(ph));
    }
  for (int r = 0; r < rings; r++)
    for (int g = 0; g < segments; g++) {
      const int32_t a = r * (segments + 1) + g, b = a + 1, c = a + segments + 1, d = c + 1;
      add_tri(s, a, c, d);
      add_tri(s, a, d, b);
    }
  for (int32_t k = 0; k < s->m.num_corners; k++) {
    const int32_t v = s->corner[k];
    const int32_t r = v / (segments + 1), g = v % (segments + 1);
    for (int j = 0; j < 3; j++) s->normal[3 * k + j] = s->pos[3 * v + j];
    s->uv[2 * k] = (float)g / segments, s->uv[2 * k + 1] = 1 - (float)r / rings;
  }
  return s;
}

static double dot3d(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
static void unit3d(double v[3]) {
  const double l = sqrt(dot3d(v, v));
  for (int k = 0; k < 3; k++) v[k] /= l;
}

/* The Phong model (raster.h's formula, written out again here) at point p
 * with unit normal n seen from eye e (world space: the camera's view is a
 * rotation and translation, which changes no angle or distance). */
static void phong_formula(const tk_raster_opts *o, const tk_raster_material *m, const double p[3],
                          const double n[3], const double e[3], double out[3]) {
  double v[3] = {e[0] - p[0], e[1] - p[1], e[2] - p[2]};
  unit3d(v);
  for (int k = 0; k < 3; k++) out[k] = m->emission[k] + m->ambient[k] * o->global_ambient[k];
  for (int i = 0; i < o->num_lights; i++) {
    const tk_raster_light *l = &o->lights[i];
    double L[3], att = 1;
    if (l->position[3] == 0) {
      for (int k = 0; k < 3; k++) L[k] = l->position[k];
    } else {
      for (int k = 0; k < 3; k++) L[k] = l->position[k] - p[k];
      const double d = sqrt(dot3d(L, L));
      att = 1 / (l->attenuation[0] + l->attenuation[1] * d + l->attenuation[2] * d * d);
      if (!o->gl && att > 1) att = 1;
    }
    unit3d(L);
    const double nl = dot3d(n, L);
    double s = 0;
    if (nl > 0) {
      double c;
      if (o->specular == TK_SPECULAR_BLINN) {
        double h[3] = {L[0] + v[0], L[1] + v[1], L[2] + v[2]};
        unit3d(h);
        c = dot3d(n, h);
      } else {
        double r[3] = {2 * nl * n[0] - L[0], 2 * nl * n[1] - L[1], 2 * nl * n[2] - L[2]};
        c = dot3d(r, v);
      }
      s = c > 0 ? pow(c, m->shininess) : 0;
    }
    for (int k = 0; k < 3; k++)
      out[k] += att * (m->ambient[k] * l->ambient[k] + m->diffuse[k] * l->diffuse[k] * (nl > 0 ? nl : 0) +
                       m->specular[k] * l->specular[k] * s);
  }
}

/* Where the ray from the eye through pixel centre (i, j) (j from the
 * bottom) meets the unit sphere; 0 when it misses or grazes (|n.v| < 0.3). */
static int sphere_hit(const tk_raster_opts *o, int32_t i, int32_t j, double p[3]) {
  const double t = tan(o->camera.fovy * M_PI / 360);
  double d[3] = {((i + 0.5) / o->width * 2 - 1) * t * o->width / o->height, ((j + 0.5) / o->height * 2 - 1) * t, -1};
  unit3d(d);
  const double *e = o->camera.eye; /* on +Z looking at the origin */
  const double b = dot3d(e, d), c = dot3d(e, e) - 1, disc = b * b - c;
  if (disc <= 0) return 0;
  const double s = -b - sqrt(disc);
  for (int k = 0; k < 3; k++) p[k] = e[k] + s * d[k];
  return -dot3d(p, d) > 0.3;
}

static void sphere_scene(tk_raster_opts *o, tk_raster_material *m) {
  tk_raster_opts_init(o);
  o->width = o->height = 96;
  o->camera.eye[2] = 4, o->camera.fovy = 35, o->camera.near_plane = 1, o->camera.far_plane = 10;
  o->num_lights = 2;
  tk_raster_light *a = &o->lights[0], *b = &o->lights[1];
  a->position[0] = 2, a->position[1] = 3, a->position[2] = 4, a->position[3] = 1; /* a point */
  a->attenuation[0] = 0.3f, a->attenuation[1] = 0.05f, a->attenuation[2] = 0.005f; /* > 1 near: clamped or not */
  for (int k = 0; k < 3; k++) a->diffuse[k] = 0.7f, a->specular[k] = 0.6f, a->ambient[k] = 0.05f;
  b->position[0] = -1, b->position[1] = -0.3f, b->position[2] = 0.8f; /* a direction */
  b->diffuse[0] = 0.2f, b->diffuse[1] = 0.3f, b->diffuse[2] = 0.5f, b->specular[2] = 0.4f;
  o->global_ambient[0] = o->global_ambient[1] = o->global_ambient[2] = 0.1f;
  memset(m, 0, sizeof *m);
  m->ambient[0] = 0.3f, m->ambient[1] = 0.2f, m->ambient[2] = 0.2f;
  m->diffuse[0] = 0.6f, m->diffuse[1] = 0.45f, m->diffuse[2] = 0.3f;
  m->specular[0] = m->specular[1] = m->specular[2] = 0.5f;
  m->shininess = 20, m->alpha = 1;
}

/* Renders s alone with material m. */
static void render_lit(const scene_mesh *s, const tk_raster_opts *o, const tk_raster_material *m, tk_image *im) {
  tk_raster_object ob;
  memset(&ob, 0, sizeof ob);
  ob.mesh = &s->m, ob.material = *m;
  CHECK_OK(tk_raster_render(NULL, &ob, 1, o, im));
}

/* Phong shading of a finely cut sphere: every pixel whose ray meets the
 * sphere squarely against the formula at the true sphere point, in both
 * modes (sRGB output, clamped attenuation; --gl: round(255 c), unclamped,
 * Blinn), both specular models, local viewer. */
TEST(phong_sphere_pixels_against_formula) {
  scene_mesh *s = sphere(64, 128);
  for (int mode = 0; mode < 4; mode++) {
    tk_raster_opts o;
    tk_raster_material m;
    sphere_scene(&o, &m);
    o.gl = mode & 1;
    o.specular = mode & 2 ? TK_SPECULAR_BLINN : TK_SPECULAR_PHONG;
    tk_image im;
    render_lit(s, &o, &m, &im);
    double worst = 0;
    int n = 0, clamped_matters = 0;
    for (int32_t j = 0; j < o.height; j++)
      for (int32_t i = 0; i < o.width; i++) {
        double p[3], want[3], other[3];
        if (!sphere_hit(&o, i, j, p)) continue;
        phong_formula(&o, &m, p, p, o.camera.eye, want);
        o.gl = !o.gl;
        phong_formula(&o, &m, p, p, o.camera.eye, other);
        o.gl = !o.gl;
        clamped_matters += fabs(other[0] - want[0]) > 0.05;
        for (int k = 0; k < 3; k++) {
          double w = want[k] < 0 ? 0 : want[k] > 1 ? 1 : want[k];
          if (!o.gl) w = tk_linear_to_srgb((float)w);
          const double d = fabs(px(&im, i, j)[k] / 255.0 - w);
          worst = d > worst ? d : worst;
        }
        n++;
      }
    CHECK(n > 2500);
    CHECK(clamped_matters > 100); /* the attenuation's clamp shows */
    if (worst > 2.5 / 255) fprintf(stderr, "mode %d: worst %g of 255\n", mode, worst * 255);
    CHECK(worst <= 2.5 / 255);
    tk_image_free(NULL, &im);
  }
  free(s);
}

/* The window pixel (i, j from the bottom) a world point projects to under
 * sphere_scene's camera (eye on +Z looking at the origin). */
static void project_point(const tk_raster_opts *o, const double p[3], int32_t *i, int32_t *j) {
  const double t = tan(o->camera.fovy * M_PI / 360), d = o->camera.eye[2] - p[2];
  *i = (int32_t)floor((p[0] / d / (t * o->width / o->height) + 1) / 2 * o->width);
  *j = (int32_t)floor((p[1] / d / t + 1) / 2 * o->height);
}

/* The classic highlight problem: a coarse sphere, specular only, n = 50,
 * the highlight (N = H) at the middle of a face, away from every vertex.
 * Phong shading finds it (peak ks); Gouraud interpolates the vertices'
 * (N.H)^50 and never exceeds the largest of them (about 0.2 here). */
TEST(gouraud_misses_the_highlight_phong_finds) {
  scene_mesh *s = sphere(6, 12);
  const double th = 75 * M_PI / 180, ph = 15 * M_PI / 180; /* the middle of a quad */
  double h[3] = {sin(th) * sin(ph), cos(th), sin(th) * cos(ph)}, v[3] = {0, 0, 1}, l[3];
  for (int k = 0; k < 3; k++) l[k] = 2 * dot3d(h, v) * h[k] - v[k]; /* L with normalize(L + V) = H */
  double best_vertex = 0;
  for (int32_t k = 0; k < s->m.num_vertices; k++) {
    const double n[3] = {s->pos[3 * k], s->pos[3 * k + 1], s->pos[3 * k + 2]};
    if (dot3d(n, l) > 0 && n[2] > 0) best_vertex = fmax(best_vertex, pow(fmax(dot3d(n, h), 0), 50));
  }
  CHECK(best_vertex < 0.3);
  int peak[2];
  for (int mode = 0; mode < 2; mode++) {
    tk_raster_opts o;
    tk_raster_material m;
    sphere_scene(&o, &m);
    o.gl = 1, o.specular = TK_SPECULAR_BLINN, o.infinite_viewer = 1, o.no_global_ambient = 1;
    o.shading = mode ? TK_SHADING_GOURAUD : TK_SHADING_PHONG;
    o.num_lights = 1;
    memset(&o.lights[0], 0, sizeof o.lights[0]);
    for (int k = 0; k < 3; k++) o.lights[0].position[k] = (float)l[k], o.lights[0].specular[k] = 1;
    memset(&m, 0, sizeof m);
    m.specular[0] = m.specular[1] = m.specular[2] = 1, m.shininess = 50, m.alpha = 1;
    tk_image im;
    render_lit(s, &o, &m, &im);
    peak[mode] = 0;
    for (int32_t j = 0; j < o.height; j++)
      for (int32_t i = 0; i < o.width; i++) peak[mode] = px(&im, i, j)[0] > peak[mode] ? px(&im, i, j)[0] : peak[mode];
    tk_image_free(NULL, &im);
  }
  CHECK(peak[0] >= 250);                           /* Phong: the highlight, (N.H)^50 near 1 */
  CHECK(peak[1] <= (int)(best_vertex * 255 + 1.5)); /* Gouraud: no brighter than a vertex */
  CHECK(peak[1] >= (int)(best_vertex * 255 * 0.8));
  free(s);
}

/* Flat shading lights once per face: by default with the face's normal at
 * its centroid; in GL mode at the triangle's last (provoking) vertex with
 * that vertex's normal. Diffuse only, a directional light, so the formula
 * needs no position. */
TEST(flat_shading_lights_the_face_or_the_provoking_vertex) {
  scene_mesh *s = sphere(8, 16);
  for (int gl = 0; gl < 2; gl++) {
    tk_raster_opts o;
    tk_raster_material m;
    sphere_scene(&o, &m);
    o.gl = gl, o.shading = TK_SHADING_FLAT, o.no_global_ambient = 1, o.num_lights = 1;
    memset(&o.lights[0], 0, sizeof o.lights[0]);
    o.lights[0].position[0] = 0.3f, o.lights[0].position[1] = 0.5f, o.lights[0].position[2] = 1;
    for (int k = 0; k < 3; k++) o.lights[0].diffuse[k] = 1;
    memset(&m, 0, sizeof m);
    m.diffuse[0] = m.diffuse[1] = m.diffuse[2] = 0.9f, m.alpha = 1;
    tk_image im;
    render_lit(s, &o, &m, &im);
    double L[3] = {0.3, 0.5, 1};
    unit3d(L);
    int checked = 0, bad = 0;
    for (int32_t f = 0; f < s->m.num_faces; f++) {
      const float *p0 = s->pos + 3 * s->corner[3 * f], *p1 = s->pos + 3 * s->corner[3 * f + 1],
                  *p2 = s->pos + 3 * s->corner[3 * f + 2];
      double c[3], e1[3], e2[3], n[3];
      for (int k = 0; k < 3; k++) c[k] = (p0[k] + p1[k] + p2[k]) / 3.0, e1[k] = p1[k] - p0[k], e2[k] = p2[k] - p0[k];
      n[0] = e1[1] * e2[2] - e1[2] * e2[1], n[1] = e1[2] * e2[0] - e1[0] * e2[2], n[2] = e1[0] * e2[1] - e1[1] * e2[0];
      if (dot3d(n, n) < 1e-6) continue;
      unit3d(n);
      if (n[2] < 0.5) continue; /* faces turned to the camera, big on screen */
      if (gl) n[0] = p2[0], n[1] = p2[1], n[2] = p2[2];
      const double want = 0.9 * fmax(dot3d(n, L), 0);
      int32_t i, j;
      project_point(&o, c, &i, &j);
      const double w = gl ? want : tk_linear_to_srgb((float)want);
      bad += fabs(px(&im, i, j)[0] / 255.0 - w) > 0.6 / 255;
      checked++;
    }
    CHECK(checked > 20);
    CHECK_INT(bad, 0);
    tk_image_free(NULL, &im);
  }
  free(s);
}

/* ---- texturing ------------------------------------------------------------------- */

/* A floor y = 0 seen from (0, 1, 2) looking at (0, 0, -4), u = x / 2,
 * v = -z / 2 on it (so that perspective-correct interpolation gives the
 * exact mapping), textured, unlit, replace, GL mode (stored values). */
static void floor_scene(scene_mesh **s, tk_raster_opts *o) {
  *s = mesh_new();
  scene_mesh *m = *s;
  m->m.corner_uv = m->uv;
  const double x0 = -30, x1 = 30, z0 = 1.5, z1 = -60;
  const int32_t a = add_vertex(m, x0, 0, z0), b = add_vertex(m, x1, 0, z0), c = add_vertex(m, x1, 0, z1),
                d = add_vertex(m, x0, 0, z1);
  add_tri(m, a, b, c);
  add_tri(m, a, c, d);
  for (int32_t k = 0; k < m->m.num_corners; k++) {
    const float *p = m->pos + 3 * m->corner[k];
    m->uv[2 * k] = p[0] / 2, m->uv[2 * k + 1] = -p[2] / 2;
  }
  tk_raster_opts_init(o);
  o->width = 160, o->height = 120, o->gl = 1, o->shading = TK_SHADING_UNLIT;
  o->camera.eye[1] = 1, o->camera.eye[2] = 2, o->camera.target[2] = -4;
  o->camera.fovy = 60, o->camera.near_plane = 0.1, o->camera.far_plane = 200;
}

/* The floor's (u, v) at window position (x, y) (continuous, y up): the ray
 * through it met with y = 0; 0 when it misses the floor. */
static int floor_uv(const tk_raster_opts *o, double x, double y, double uv[2]) {
  const double *e = o->camera.eye, *t = o->camera.target;
  double f[3] = {t[0] - e[0], t[1] - e[1], t[2] - e[2]}, s[3], u[3];
  double up[3] = {o->camera.up[0], o->camera.up[1], o->camera.up[2]};
  if (up[0] == 0 && up[1] == 0 && up[2] == 0) up[1] = 1;
  unit3d(f);
  s[0] = f[1] * up[2] - f[2] * up[1], s[1] = f[2] * up[0] - f[0] * up[2], s[2] = f[0] * up[1] - f[1] * up[0];
  unit3d(s);
  u[0] = s[1] * f[2] - s[2] * f[1], u[1] = s[2] * f[0] - s[0] * f[2], u[2] = s[0] * f[1] - s[1] * f[0];
  const double k = tan(o->camera.fovy * M_PI / 360), a = (double)o->width / o->height;
  const double nx = (x / o->width * 2 - 1) * k * a, ny = (y / o->height * 2 - 1) * k;
  double d[3];
  for (int c = 0; c < 3; c++) d[c] = f[c] + nx * s[c] + ny * u[c];
  if (d[1] >= -1e-9) return 0;
  const double r = -e[1] / d[1];
  const double px_ = e[0] + r * d[0], pz = e[2] + r * d[2];
  if (pz < -60 || pz > 1.5 || fabs(px_) > 30) return 0;
  uv[0] = px_ / 2, uv[1] = -pz / 2;
  return r * sqrt(dot3d(d, d)) * 1.0 < 150; /* inside the far plane, with room */
}

/* A 2 x 2 checker, NEAREST, repeat: every pixel's texel is the one the
 * analytic perspective mapping puts under its centre (pixels within 2% of
 * a texel's width from a texel edge left out). An affine interpolation
 * fails this by whole texels across the floor. */
TEST(perspective_checker_floor_against_the_mapping) {
  scene_mesh *s;
  tk_raster_opts o;
  floor_scene(&s, &o);
  tk_image tex;
  CHECK_OK(tk_image_alloc(NULL, 2, 2, 4, TK_FORMAT_U8, &tex));
  uint8_t *t = tex.data;
  for (int k = 0; k < 4; k++) { /* row 0 on top: texel (i, j) from the bottom is row 1 - j */
    const int i = k % 2, row = k / 2, j = 1 - row, white = (i + j) % 2;
    t[4 * k] = t[4 * k + 1] = t[4 * k + 2] = white ? 255 : 0, t[4 * k + 3] = 255;
  }
  tk_texture_opts to;
  tk_texture_opts_init(&to);
  to.values = TK_VALUES_STORED;
  tk_texture tx;
  CHECK_OK(tk_texture_from_image(NULL, &tex, &to, &tx));
  tk_raster_object ob = unlit(&s->m, 1, 1, 1);
  ob.texture = &tx, ob.tex_env = TK_TEX_ENV_REPLACE;
  ob.sampler.min_filter = ob.sampler.mag_filter = TK_SAMPLE_NEAREST;
  ob.sampler.wrap_s = ob.sampler.wrap_t = TK_WRAP_REPEAT;
  tk_image im;
  CHECK_OK(tk_raster_render(NULL, &ob, 1, &o, &im));
  int n = 0, bad = 0;
  for (int32_t j = 0; j < o.height; j++)
    for (int32_t i = 0; i < o.width; i++) {
      double uv[2];
      if (!floor_uv(&o, i + 0.5, j + 0.5, uv)) continue;
      const double a = uv[0] * 2, b = uv[1] * 2; /* in texels */
      if (fabs(a - floor(a + 0.5)) < 0.02 || fabs(b - floor(b + 0.5)) < 0.02) continue;
      const int white = (((long)floor(a) + (long)floor(b)) % 2 + 2) % 2;
      bad += px(&im, i, j)[0] != (white ? 255 : 0);
      n++;
    }
  CHECK(n > 5000);
  CHECK_INT(bad, 0);
  tk_image_free(NULL, &im);
  tk_texture_free(NULL, &tx);
  tk_image_free(NULL, &tex);
  free(s);
}

/* lambda = log2 rho, rho the longer of d(u w, v h)/dx and /dy, from the
 * analytic mapping by central differences: at the pixel's centre, or in GL
 * mode at the centre of its 2x2 quad (quads aligned in the image's rows;
 * the window's height is even, so in GL's too). */
static double floor_lambda(const tk_raster_opts *o, int32_t i, int32_t j, int32_t size) {
  const double h = 1e-3;
  double x = i + 0.5, y = j + 0.5, a[2], b[2], c[2], d[2];
  if (o->gl) {
    const int32_t row = o->height - 1 - j;
    x = (i & ~1) + 1, y = o->height - ((row & ~1) + 1);
  }
  if (!floor_uv(o, x - h, y, a) || !floor_uv(o, x + h, y, b) || !floor_uv(o, x, y - h, c) || !floor_uv(o, x, y + h, d))
    return NAN;
  const double ux = (b[0] - a[0]) / (2 * h) * size, vx = (b[1] - a[1]) / (2 * h) * size;
  const double uy = (d[0] - c[0]) / (2 * h) * size, vy = (d[1] - c[1]) / (2 * h) * size;
  return log2(fmax(sqrt(ux * ux + vx * vx), sqrt(uy * uy + vy * vy)));
}

/* A 64 x 64 chain whose level k is the constant red 20 k: the colour tells
 * which levels a pixel used. NEAREST_MIPMAP_NEAREST must pick level
 * ceil(lambda + 0.5) - 1 (0 when magnified), LINEAR_MIPMAP_LINEAR must give
 * red 20 lambda (clamped to 0 and the last level), with lambda from the
 * analytic mapping's derivatives at the pixel. */
TEST(lambda_and_filter_choice_on_a_receding_floor) {
  scene_mesh *s;
  tk_raster_opts o;
  floor_scene(&s, &o);
  tk_mip_chain chain;
  memset(&chain, 0, sizeof chain);
  chain.num_levels = tk_mip_level_count(64, 64, 1);
  for (int32_t k = 0; k < chain.num_levels; k++) {
    int32_t w, h;
    tk_mip_level_size(64, 64, k, &w, &h);
    CHECK_OK(tk_image_alloc(NULL, w, h, 4, TK_FORMAT_U8, &chain.levels[k]));
    uint8_t *p = chain.levels[k].data;
    for (int32_t q = 0; q < w * h; q++) p[4 * q] = (uint8_t)(20 * k), p[4 * q + 3] = 255;
  }
  tk_texture_opts to;
  tk_texture_opts_init(&to);
  to.values = TK_VALUES_STORED;
  tk_texture tx;
  CHECK_OK(tk_texture_from_chain(NULL, &chain, &to, &tx));
  const int last = chain.num_levels - 1;
  for (int mode = 0; mode < 8; mode++) {
    /* modes 2, 3: the camera rolled (up +X), the floor receding along the
     * window's x; modes 4-7 the same with lambda per pixel (not GL mode: the
     * texel values as stored all the same, the output encoded to sRGB,
     * which the check decodes) */
    o.gl = mode < 4;
    o.camera.up[0] = mode % 4 >= 2, o.camera.up[1] = mode % 4 < 2;
    o.camera.eye[0] = mode % 4 >= 2 ? 0.8 : 0;
    tk_raster_object ob = unlit(&s->m, 1, 1, 1);
    ob.texture = &tx, ob.tex_env = TK_TEX_ENV_REPLACE;
    ob.sampler.min_filter = mode % 2 ? TK_SAMPLE_LINEAR_MIPMAP_LINEAR : TK_SAMPLE_NEAREST_MIPMAP_NEAREST;
    ob.sampler.mag_filter = TK_SAMPLE_NEAREST;
    ob.sampler.wrap_s = ob.sampler.wrap_t = TK_WRAP_REPEAT;
    tk_image im;
    CHECK_OK(tk_raster_render(NULL, &ob, 1, &o, &im));
    int n = 0, bad = 0, levels_seen = 0;
    for (int32_t j = 0; j < o.height; j++)
      for (int32_t i = 0; i < o.width; i++) {
        double on_floor[2];
        const double l = floor_lambda(&o, i, j, 64);
        if (!isfinite(l) || !floor_uv(&o, i + 0.5, j + 0.5, on_floor)) continue;
        const int code = px(&im, i, j)[0];
        const double got = o.gl ? code : tk_srgb_to_linear(code / 255.0f) * 255; /* the stored value */
        if (mode % 2 == 0) {
          if (fabs(l + 0.5 - floor(l + 0.5 + 0.5)) < 0.02 || fabs(l) < 0.02) continue; /* at a switch */
          int want = l <= 0 ? 0 : (int)ceil(l + 0.5) - 1;
          want = want > last ? last : want;
          const int want_code = o.gl ? 20 * want : (int)(tk_linear_to_srgb(20.0f * want / 255) * 255 + 0.5f);
          bad += code != want_code;
          levels_seen |= 1 << want;
        } else {
          const double want = 20 * (l < 0 ? 0 : l > last ? last : l);
          bad += fabs(got - want) > (o.gl ? 1.5 : 2.3); /* rounding (of sRGB codes too), lambda in float */
        }
        n++;
      }
    CHECK(n > 3000);
    if (mode % 2 == 0) CHECK_INT(levels_seen & 0x3f, 0x3f); /* levels 0..5 all chosen somewhere */
    if (bad) fprintf(stderr, "mode %d: %d of %d pixels off\n", mode, bad, n);
    CHECK_INT(bad, 0);
    tk_image_free(NULL, &im);
  }
  tk_texture_free(NULL, &tx);
  for (int32_t k = 0; k < chain.num_levels; k++) tk_image_free(NULL, &chain.levels[k]);
  free(s);
}

/* The texture environments on a window-filling square, one texel of
 * (200, 100, 50, 128) under material colour (0.5, 0.25, 1, 0.8): GL mode
 * computes on stored values /255, the default mode decodes the texel from
 * sRGB to linear, combines in linear light and encodes the result. */
TEST(texture_environments_in_both_colour_modes) {
  enum { W = 8, H = 8 };
  scene_mesh *s = mesh_new();
  s->m.corner_uv = s->uv;
  const int32_t a = add_vertex(s, -1, -1, 0), b = add_vertex(s, W + 1, -1, 0), c = add_vertex(s, W + 1, H + 1, 0),
                d = add_vertex(s, -1, H + 1, 0);
  add_tri(s, a, b, c);
  add_tri(s, a, c, d);
  for (int k = 0; k < s->m.num_corners; k++) s->uv[2 * k] = s->uv[2 * k + 1] = 0.5f;
  tk_image tex;
  CHECK_OK(tk_image_alloc(NULL, 1, 1, 4, TK_FORMAT_U8, &tex));
  const uint8_t texel[4] = {200, 100, 50, 128};
  memcpy(tex.data, texel, 4);
  tex.colorspace = TK_COLOR_SRGB;
  const float mat[4] = {0.5f, 0.25f, 1, 0.8f};
  for (int gl = 0; gl < 2; gl++) {
    tk_texture_opts to;
    tk_texture_opts_init(&to);
    to.values = gl ? TK_VALUES_STORED : TK_VALUES_LINEAR;
    tk_texture tx;
    CHECK_OK(tk_texture_from_image(NULL, &tex, &to, &tx));
    for (int env = 0; env < TK_TEX_ENV_COUNT; env++) {
      tk_raster_opts o;
      window_camera(&o, W, H);
      o.gl = gl;
      tk_raster_object ob = unlit(&s->m, mat[0], mat[1], mat[2]);
      ob.material.alpha = mat[3];
      ob.texture = &tx, ob.tex_env = (tk_tex_env)env;
      tk_image im;
      CHECK_OK(tk_raster_render(NULL, &ob, 1, &o, &im));
      const double at = texel[3] / 255.0;
      for (int k = 0; k < 4; k++) {
        double t = texel[k] / 255.0;
        if (!gl && k < 3) t = tk_srgb_to_linear((float)t);
        double want = env == TK_TEX_ENV_REPLACE ? t
                      : env == TK_TEX_ENV_MODULATE ? mat[k] * t
                      : k < 3 ? mat[k] * (1 - at) + t * at : mat[3];
        if (!gl && k < 3) want = tk_linear_to_srgb((float)want);
        CHECK_NEAR(px(&im, 3, 4)[k], want * 255, 0.51);
      }
      tk_image_free(NULL, &im);
    }
    tk_texture_free(NULL, &tx);
  }
  tk_image_free(NULL, &tex);
  free(s);
}

/* ---- threads ----------------------------------------------------------------------- */

/* Tiles rendered in parallel: the same bytes on 1, 2 and 3 threads, for a
 * frame of many tiles (a lit, textured sphere in front of a floor). */
TEST(same_bytes_on_any_thread_count) {
  scene_mesh *s = sphere(24, 48), *fl;
  tk_raster_opts o, of;
  tk_raster_material m;
  sphere_scene(&o, &m);
  floor_scene(&fl, &of);
  o.width = 300, o.height = 260; /* tiles of 64: 5 x 5, the last ones cut */
  tk_image tex;
  CHECK_OK(tk_image_alloc(NULL, 16, 16, 4, TK_FORMAT_U8, &tex));
  for (int k = 0; k < 16 * 16 * 4; k++) ((uint8_t *)tex.data)[k] = (uint8_t)(k * 37);
  tk_texture tx;
  CHECK_OK(tk_texture_from_image(NULL, &tex, NULL, &tx));
  tk_raster_object ob[2];
  memset(ob, 0, sizeof ob);
  ob[0].mesh = &s->m, ob[0].material = m, ob[0].texture = &tx;
  ob[0].sampler.min_filter = TK_SAMPLE_LINEAR, ob[0].sampler.mag_filter = TK_SAMPLE_LINEAR;
  ob[1] = ob[0], ob[1].mesh = &fl->m;
  for (int k = 0; k < 4; k++) fl->pos[3 * k + 1] = -1.2f; /* under the sphere */
  fl->m.corner_normal = fl->normal;
  for (int k = 0; k < fl->m.num_corners; k++) fl->normal[3 * k + 1] = 1;
  tk_image im[3];
  for (int t = 0; t < 3; t++) {
    tk_ctx ctx;
    tk_ctx_init(&ctx);
    ctx.threads = t + 1;
    CHECK_OK(tk_raster_render(&ctx, ob, 2, &o, &im[t]));
  }
  const size_t n = (size_t)o.width * o.height * 4;
  CHECK(im[0].data && im[1].data && im[2].data);
  if (im[0].data && im[1].data && im[2].data) {
    CHECK(memcmp(im[0].data, im[1].data, n) == 0);
    CHECK(memcmp(im[0].data, im[2].data, n) == 0);
  }
  for (int t = 0; t < 3; t++) tk_image_free(NULL, &im[t]);
  tk_texture_free(NULL, &tx);
  tk_image_free(NULL, &tex);
  free(s), free(fl);
}

/* GL's texgen planes on a window-filling square: object-linear u = x / W,
 * v = y / H, and eye-linear with the same planes moved to eye space (the
 * eye at the window's centre), through a 16 x 16 texture whose texel (i,
 * j) holds (16 i, 16 j) and NEAREST: each pixel shows the texel under
 * (x / W, y / H). */
TEST(texgen_object_and_eye_linear_planes) {
  enum { W = 64, H = 48, T = 16 };
  scene_mesh *s = mesh_new();
  const int32_t a = add_vertex(s, -1, -1, 0), b = add_vertex(s, W + 1, -1, 0), c = add_vertex(s, W + 1, H + 1, 0),
                d = add_vertex(s, -1, H + 1, 0);
  add_tri(s, a, b, c);
  add_tri(s, a, c, d);
  tk_image tex;
  CHECK_OK(tk_image_alloc(NULL, T, T, 4, TK_FORMAT_U8, &tex));
  for (int r = 0; r < T; r++)
    for (int i = 0; i < T; i++) {
      uint8_t *p = (uint8_t *)tex.data + 4 * (r * T + i);
      p[0] = (uint8_t)(16 * i), p[1] = (uint8_t)(16 * (T - 1 - r)), p[2] = 0, p[3] = 255;
    }
  tk_texture_opts to;
  tk_texture_opts_init(&to);
  to.values = TK_VALUES_STORED;
  tk_texture tx;
  CHECK_OK(tk_texture_from_image(NULL, &tex, &to, &tx));
  for (int eye = 0; eye < 2; eye++) {
    tk_raster_opts o;
    window_camera(&o, W, H);
    tk_raster_object ob = unlit(&s->m, 1, 1, 1);
    ob.texture = &tx, ob.tex_env = TK_TEX_ENV_REPLACE;
    for (int k = 0; k < 2; k++) {
      ob.texgen[k].mode = eye ? TK_TEXGEN_EYE_LINEAR : TK_TEXGEN_OBJECT_LINEAR;
      ob.texgen[k].plane[k] = 1.0f / (k ? H : W);
      if (eye) ob.texgen[k].plane[3] = 0.5f; /* eye x = x - W/2: u = (x - W/2) / W + 1/2 */
    }
    tk_image im;
    CHECK_OK(tk_raster_render(NULL, &ob, 1, &o, &im));
    int bad = 0;
    for (int32_t j = 0; j < H; j++)
      for (int32_t i = 0; i < W; i++) {
        const double u = (i + 0.5) / W * T, v = (j + 0.5) / H * T;
        if (fabs(u - floor(u + 0.5)) < 0.01 || fabs(v - floor(v + 0.5)) < 0.01) continue;
        bad += px(&im, i, j)[0] != 16 * (int)floor(u) || px(&im, i, j)[1] != 16 * (int)floor(v);
      }
    CHECK_INT(bad, 0);
    tk_image_free(NULL, &im);
  }
  tk_texture_free(NULL, &tx);
  tk_image_free(NULL, &tex);
  free(s);
}

/* ---- scene files ------------------------------------------------------------------- */

TEST(scene_file_parsed_and_bad_lines_named) {
  const char text[] =
      "# a scene\n"
      "size 320 200\n"
      "background 0.1 0.2 0.3 1\n"
      "camera eye 0 1 5 target 0 0 0 fovy 30 near 0.5 far 50\n"
      "shading gouraud   # comment after\n"
      "specular blinn\n"
      "viewer infinite\n"
      "ambient 0.05 0.05 0.05\n"
      "light position 1 2 3 1 diffuse 0.5 0.6 0.7 attenuation 1 0.1 0.01\n"
      "light position 0 0 1 0 eye\n"
      "object meshes/a.obj\n"
      "  translate 1 0 0\n"
      "  rotate 90 0 1 0\n"
      "  scale 2 2 2\n"
      "  color 1 0 0\n"
      "  texture /abs/t.png\n"
      "  filter nearest_mipmap_linear nearest\n"
      "  wrap mirror clamp\n"
      "  env decal\n"
      "  texgen s object-linear 1 0 0 0.5\n"
      "  texgen t sphere-map\n"
      "object b.off\n";
  tk_raster_scene s;
  CHECK_OK(tk_raster_scene_parse(NULL, "dir/x.scene", text, sizeof text - 1, NULL, &s));
  CHECK_INT(s.opts.width, 320);
  CHECK_INT(s.opts.height, 200);
  CHECK_NEAR(s.opts.background[2], 0.3, 1e-6);
  CHECK_NEAR(s.opts.camera.eye[2], 5, 0);
  CHECK_NEAR(s.opts.camera.fovy, 30, 0);
  CHECK_NEAR(s.opts.camera.far_plane, 50, 0);
  CHECK_INT(s.opts.shading, TK_SHADING_GOURAUD);
  CHECK_INT(s.opts.specular, TK_SPECULAR_BLINN);
  CHECK_INT(s.opts.infinite_viewer, 1);
  CHECK_INT(s.opts.num_lights, 2);
  CHECK_NEAR(s.opts.lights[0].diffuse[2], 0.7, 1e-6);
  CHECK_NEAR(s.opts.lights[0].specular[0], 1, 0);
  CHECK_NEAR(s.opts.lights[0].attenuation[2], 0.01, 1e-6);
  CHECK_INT(s.opts.lights[1].eye_space, 1);
  CHECK_INT(s.num_objects, 2);
  if (s.num_objects == 2) {
    const tk_raster_object *a = &s.objects[0].object;
    CHECK(!strcmp(s.objects[0].mesh_path, "dir/meshes/a.obj"));
    CHECK(!strcmp(s.objects[0].texture_path, "/abs/t.png"));
    CHECK(!strcmp(s.objects[1].mesh_path, "dir/b.off"));
    /* T R S: (1, 0, 0) -> scaled (2, 0, 0) -> rotated 90 about Y (0, 0, -2) -> translated (1, 0, -2) */
    const double p[4] = {1, 0, 0, 1};
    double q[3];
    for (int r = 0; r < 3; r++) q[r] = a->model[4 * r] * p[0] + a->model[4 * r + 1] * p[1] + a->model[4 * r + 2] * p[2] + a->model[4 * r + 3];
    CHECK_NEAR(q[0], 1, 1e-6);
    CHECK_NEAR(q[1], 0, 1e-6);
    CHECK_NEAR(q[2], -2, 1e-6);
    CHECK_INT(a->use_override, 1);
    CHECK_NEAR(a->material.diffuse[0], 1, 0);
    CHECK_INT(a->sampler.min_filter, TK_SAMPLE_NEAREST_MIPMAP_LINEAR);
    CHECK_INT(a->sampler.mag_filter, TK_SAMPLE_NEAREST);
    CHECK_INT(a->sampler.wrap_s, TK_WRAP_MIRROR);
    CHECK_INT(a->sampler.wrap_t, TK_WRAP_CLAMP);
    CHECK_INT(a->tex_env, TK_TEX_ENV_DECAL);
    CHECK_INT(a->texgen[0].mode, TK_TEXGEN_OBJECT_LINEAR);
    CHECK_NEAR(a->texgen[0].plane[3], 0.5, 0);
    CHECK_INT(a->texgen[1].mode, TK_TEXGEN_SPHERE_MAP);
    CHECK_INT(s.objects[1].object.use_override, 0);
  }
  tk_raster_scene_free(NULL, &s);
  /* bad lines: refused, named by file and line */
  const char *const bad[] = {"size 10\n", "shading glossy\n", "translate 1 2 3\n", "object a.obj\nwrap sideways\n",
                             "light diffuse 1 1 1\n", "camera eye 1 2\n", "size 4 4 4\n", "object\n",
                             "object a.obj\nrotate 10 0 0 0\n", "gl maybe\n", "background 0 0 nan 1\n"};
  const int line[] = {1, 1, 1, 2, 1, 1, 1, 1, 2, 1, 1};
  for (size_t i = 0; i < sizeof bad / sizeof *bad; i++) {
    tk_test_log log = {{0}, 0, 0};
    tk_ctx ctx = tk_test_ctx(&log);
    CHECK_STATUS(tk_raster_scene_parse(&ctx, "bad.scene", bad[i], strlen(bad[i]), NULL, &s), TK_ERR_BAD_FILE);
    char want[32];
    snprintf(want, sizeof want, "bad.scene:%d: ", line[i]);
    if (strncmp(log.text, want, strlen(want))) fprintf(stderr, "case %zu: %s", i, log.text);
    CHECK(strncmp(log.text, want, strlen(want)) == 0);
    CHECK_INT(s.num_objects, 0);
  }
}

/* A view straight down with the default up (+Y, along the view), or an up
 * too small to give a side vector, renders as with up -Z (what the automatic
 * camera takes there): a triangle at +X, -Z lands upper right, every byte the
 * same (such a camera was refused, or gave NaN through an underflowing up). */
TEST(view_along_the_up_vector_takes_minus_z) {
  scene_mesh *s = mesh_new();
  add_tri(s, add_vertex(s, 0.1, 0, -0.1), add_vertex(s, 1, 0, -0.1), add_vertex(s, 0.1, 0, -1));
  tk_raster_object ob = unlit(&s->m, 1, 1, 1);
  tk_raster_opts o;
  tk_raster_opts_init(&o);
  o.width = o.height = 32, o.shading = TK_SHADING_UNLIT, o.gl = 1;
  o.camera.eye[1] = 5, o.camera.near_plane = 1, o.camera.far_plane = 10;
  const double ups[3][3] = {{0, 0, -1}, {0, 1, 0}, {1e-200, 1, 0}};
  tk_image ref = {0};
  for (int k = 0; k < 3; k++) {
    memcpy(o.camera.up, ups[k], sizeof ups[k]);
    tk_image im;
    CHECK_OK(tk_raster_render(NULL, &ob, 1, &o, &im));
    if (k == 0) {
      CHECK_INT(px(&im, 20, 20)[3], 255); /* upper right: +X right, -Z up */
      CHECK_INT(px(&im, 11, 11)[3], 0);
      CHECK_INT(px(&im, 20, 11)[3], 0);
      ref = im;
    } else {
      CHECK(!memcmp(im.data, ref.data, 32 * 32 * 4));
      tk_image_free(NULL, &im);
    }
  }
  tk_image_free(NULL, &ref);
  free(s);
}

/* opts.ssaa: each pixel the mean of its n x n samples, in linear light. A
 * grey (0.4) rectangle whose right edge is at x = 10.5 on opaque black: with
 * 4 x 4 samples pixel 10 is half covered, so half the sample's linear value
 * encoded again (not half its byte); GL mode averages the stored values
 * (102 -> 51); a transparent background gives alpha 128 and the sample's
 * own colour. Left and right of it, full and none. */
TEST(supersampling_means_in_linear_light) {
  scene_mesh *s = mesh_new();
  const int32_t a = add_vertex(s, 0, 0, 0), b = add_vertex(s, 10.5, 0, 0), c = add_vertex(s, 10.5, 8, 0),
                d = add_vertex(s, 0, 8, 0);
  add_tri(s, a, b, c), add_tri(s, a, c, d);
  tk_raster_object ob = unlit(&s->m, 0.4f, 0.4f, 0.4f);
  const int lin = (int)(tk_linear_to_srgb(0.4f) * 255.0f + 0.5f);
  const int half = (int)(tk_linear_to_srgb(0.5f * tk_srgb_to_linear((float)lin / 255.0f)) * 255.0f + 0.5f);
  CHECK(half > lin / 2 + 20); /* the two averages differ */
  for (int mode = 0; mode < 3; mode++) {
    tk_raster_opts o;
    window_camera(&o, 16, 8);
    o.ssaa = 4;
    o.gl = mode == 1;
    if (mode < 2) o.background[3] = 1;
    tk_image im;
    CHECK_OK(tk_raster_render(NULL, &ob, 1, &o, &im));
    CHECK_INT(im.width, 16); CHECK_INT(im.height, 8);
    CHECK_INT(px(&im, 9, 4)[0], mode == 1 ? 102 : lin); CHECK_INT(px(&im, 9, 4)[3], 255);
    CHECK_INT(px(&im, 11, 4)[0], 0);
    CHECK_INT(px(&im, 10, 4)[0], mode == 0 ? half : mode == 1 ? 51 : lin);
    CHECK_INT(px(&im, 10, 4)[3], mode == 2 ? 128 : 255);
    tk_image_free(NULL, &im);
  }
  tk_raster_opts o;
  window_camera(&o, 16, 8);
  o.ssaa = 17;
  tk_image im;
  CHECK(tk_raster_render(NULL, &ob, 1, &o, &im) == TK_ERR_INVALID_ARG);
  free(s);
}

/* The depth and normals passes: a square at z = -2 before an eye at z = 1
 * (orthographic) is at depth 3, 0 elsewhere; its corner normals (0.6, 0,
 * 0.8) come out as they are, with alpha 1, and 0 where nothing is drawn; a
 * nearer triangle in front wins in both. */
TEST(depth_and_normal_passes) {
  scene_mesh *s = mesh_new();
  const int32_t a = add_vertex(s, 2, 2, -2), b = add_vertex(s, 12, 2, -2), c = add_vertex(s, 12, 12, -2),
                d = add_vertex(s, 2, 12, -2), e = add_vertex(s, 2, 2, -0.5), g = add_vertex(s, 6, 2, -0.5),
                h = add_vertex(s, 2, 6, -0.5);
  add_tri(s, a, b, c), add_tri(s, a, c, d), add_tri(s, e, g, h);
  s->m.corner_normal = s->normal;
  for (int k = 0; k < 9; k++) s->normal[3 * k] = k < 6 ? 0.6f : 0, s->normal[3 * k + 2] = k < 6 ? 0.8f : 1;
  tk_raster_object ob = unlit(&s->m, 1, 1, 1);
  tk_raster_opts o;
  window_camera(&o, 16, 16);
  o.pass = TK_RASTER_PASS_DEPTH;
  o.ssaa = 4; /* ignored by these passes */
  tk_image im;
  CHECK_OK(tk_raster_render(NULL, &ob, 1, &o, &im));
  CHECK_INT(im.format, TK_FORMAT_F32); CHECK_INT(im.channels, 1); CHECK_INT(im.width, 16);
  const float *z = im.data;
  CHECK_NEAR(z[(16 - 1 - 8) * 16 + 8], 3.0, 1e-5);  /* (8, 8) from the bottom */
  CHECK_NEAR(z[(16 - 1 - 3) * 16 + 3], 1.5, 1e-5);  /* the nearer triangle */
  CHECK(z[(16 - 1 - 14) * 16 + 14] == 0.0f);       /* nothing drawn */
  tk_image_free(NULL, &im);
  o.pass = TK_RASTER_PASS_NORMALS;
  CHECK_OK(tk_raster_render(NULL, &ob, 1, &o, &im));
  CHECK_INT(im.channels, 4);
  const float *n = (const float *)im.data + 4 * ((16 - 1 - 8) * 16 + 8);
  CHECK_NEAR(n[0], 0.6, 1e-5); CHECK_NEAR(n[1], 0, 1e-6); CHECK_NEAR(n[2], 0.8, 1e-5); CHECK_NEAR(n[3], 1, 0);
  n = (const float *)im.data + 4 * ((16 - 1 - 3) * 16 + 3);
  CHECK_NEAR(n[0], 0, 1e-6); CHECK_NEAR(n[2], 1, 1e-6);
  n = (const float *)im.data + 4 * ((16 - 1 - 14) * 16 + 14);
  CHECK(n[0] == 0 && n[1] == 0 && n[2] == 0 && n[3] == 0);
  tk_image_free(NULL, &im);
  o.pass = (tk_raster_pass)3;
  CHECK(tk_raster_render(NULL, &ob, 1, &o, &im) == TK_ERR_INVALID_ARG);
  free(s);
}

/* opts.dither: a colour a quarter of a step above byte 100 fills the frame;
 * dithered, every 4 x 4 block has four 101s and twelve 100s (the mean
 * 100.25), in GL mode and after the sRGB curve; undithered, every pixel is
 * 100. */
TEST(dithering_keeps_the_mean_of_each_block) {
  scene_mesh *s = mesh_new();
  const int32_t a = add_vertex(s, 0, 0, 0), b = add_vertex(s, 16, 0, 0), c = add_vertex(s, 16, 16, 0),
                d = add_vertex(s, 0, 16, 0);
  add_tri(s, a, b, c);
  add_tri(s, a, c, d);
  for (int mode = 0; mode < 3; mode++) {
    const float v = 100.25f / 255.0f, lin = tk_srgb_to_linear(v);
    tk_raster_object ob = mode == 0 ? unlit(&s->m, v, v, v) : unlit(&s->m, lin, lin, lin);
    tk_raster_opts o;
    window_camera(&o, 16, 16);
    o.gl = mode == 0;
    o.dither = mode < 2;
    tk_image im;
    CHECK_OK(tk_raster_render(NULL, &ob, 1, &o, &im));
    for (int32_t by = 0; by < 16; by += 4)
      for (int32_t bx = 0; bx < 16; bx += 4) {
        int high = 0, other = 0;
        for (int32_t j = by; j < by + 4; j++)
          for (int32_t i = bx; i < bx + 4; i++) {
            const uint8_t *p = px(&im, i, j);
            high += p[0] == 101;
            other += p[0] != 100 && p[0] != 101;
            other += p[1] != p[0] || p[2] != p[0];
          }
        CHECK_INT(other, 0);
        CHECK_INT(high, mode < 2 ? 4 : 0);
      }
    tk_image_free(NULL, &im);
  }
  free(s);
}
