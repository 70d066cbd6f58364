/* The rasterizer's part 2 (raster.h: ENVIRONMENTS, OTHER MAPS; mesh.h:
 * tk_mesh_tangents): environment lookups against envbake's own texels, a
 * mirror sphere against the reflected direction, bump mapping against the
 * analytic perturbed normal, a texbump normal map against the bump-mapped
 * height, tangent frames by hand, the alpha test and the other maps.
 * Scenes are made here; expectations come from the rules. */
#include "tk_test.h"

#include "texkit/texkit.h"

#include <unistd.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

TEST_MAIN()

/* ---- meshes ------------------------------------------------------------------ */

typedef struct mesh {
  tk_mesh m;
  int32_t cap_v, cap_f;
} mesh;

static mesh *mesh_new(int32_t max_v, int32_t max_f) {
  mesh *s = calloc(1, sizeof *s);
  s->cap_v = max_v, s->cap_f = max_f;
  s->m.positions = calloc((size_t)max_v * 3, sizeof(float));
  s->m.face_start = calloc((size_t)max_f + 1, sizeof(int32_t));
  s->m.corner_vertex = calloc((size_t)max_f * 3, sizeof(int32_t));
  s->m.corner_uv = calloc((size_t)max_f * 6, sizeof(float));
  s->m.corner_normal = calloc((size_t)max_f * 9, sizeof(float));
  return s;
}

static void mesh_free(mesh *s) {
  free(s->m.positions), free(s->m.face_start), free(s->m.corner_vertex), free(s->m.corner_uv);
  free(s->m.corner_normal), free(s);
}

static int32_t vert(mesh *s, double x, double y, double z) {
  const int32_t v = s->m.num_vertices++;
  s->m.positions[3 * v] = (float)x, s->m.positions[3 * v + 1] = (float)y, s->m.positions[3 * v + 2] = (float)z;
  return v;
}

/* a triangle with per-corner u-v (6 values) and one normal for its corners
 * (NULL: the vertices' positions, a unit sphere's) */
static void tri(mesh *s, int32_t a, int32_t b, int32_t c, const float uv[6], const float n[3]) {
  const int32_t f = s->m.num_faces++, k = 3 * f;
  const int32_t vs[3] = {a, b, c};
  for (int i = 0; i < 3; i++) {
    s->m.corner_vertex[k + i] = vs[i];
    s->m.corner_uv[2 * (k + i)] = uv[2 * i], s->m.corner_uv[2 * (k + i) + 1] = uv[2 * i + 1];
    for (int j = 0; j < 3; j++) s->m.corner_normal[3 * (k + i) + j] = n ? n[j] : s->m.positions[3 * vs[i] + j];
  }
  s->m.face_start[f + 1] = k + 3;
  s->m.num_corners = k + 3;
  s->m.num_polygons = f + 1;
}

/* A unit sphere of rings x segments quads, exact normals, latitude-longitude u-v. */
static mesh *sphere(int rings, int segments) {
  mesh *s = mesh_new((rings + 1) * (segments + 1), 2 * rings * segments);
  for (int r = 0; r <= rings; r++)
    for (int g = 0; g <= segments; g++) {
      const double th = M_PI * r / rings, ph = 2 * M_PI * g / segments;
      vert(s, sin(th) * sin(ph), cos(th), sin(th) * cos(ph));
    }
  for (int r = 0; r < rings; r++)
    for (int g = 0; g < segments; g++) {
      const int32_t a = r * (segments + 1) + g, b = a + 1, c = a + segments + 1, d = c + 1;
      const float u0 = (float)g / segments, u1 = (float)(g + 1) / segments;
      const float v0 = 1 - (float)r / rings, v1 = 1 - (float)(r + 1) / rings;
      const float t1[6] = {u0, v0, u0, v1, u1, v1}, t2[6] = {u0, v0, u1, v1, u1, v0};
      tri(s, a, c, d, t1, NULL);
      tri(s, a, d, b, t2, NULL);
    }
  return s;
}

/* The square [x0, x0 + size]^2 at z = 0 as n x n quads, normal +Z, u-v
 * (x - x0) / size * uv_span and likewise in y. */
static mesh *plane(int n, double x0, double size, double uv_span) {
  mesh *s = mesh_new((n + 1) * (n + 1), 2 * n * n);
  const float nz[3] = {0, 0, 1};
  for (int j = 0; j <= n; j++)
    for (int i = 0; i <= n; i++) vert(s, x0 + size * i / n, x0 + size * j / n, 0);
  for (int j = 0; j < n; j++)
    for (int i = 0; i < n; i++) {
      const int32_t a = j * (n + 1) + i, b = a + 1, c = a + n + 1, d = c + 1;
      const float u0 = (float)(uv_span * i / n), u1 = (float)(uv_span * (i + 1) / n);
      const float v0 = (float)(uv_span * j / n), v1 = (float)(uv_span * (j + 1) / n);
      const float t1[6] = {u0, v0, u1, v0, u1, v1}, t2[6] = {u0, v0, u1, v1, u0, v1};
      tri(s, a, b, d, t1, nz);
      tri(s, a, d, c, t2, nz);
    }
  return s;
}

/* ---- helpers -------------------------------------------------------------------- */

static double dot3(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
static void unit3(double v[3]) {
  const double l = sqrt(dot3(v, v));
  for (int k = 0; k < 3; k++) v[k] /= l;
}

/* pixel (i, j) of an RGBA8 render, j from the top (image rows) */
static const uint8_t *pix(const tk_image *im, int32_t i, int32_t j) {
  return (const uint8_t *)im->data + 4 * ((size_t)j * im->width + i);
}

static int enc(double c) { return (int)(tk_linear_to_srgb((float)(c < 0 ? 0 : c > 1 ? 1 : c)) * 255 + 0.5); }

/* A float RGB lat-long (2h x h) whose texels hold f(direction of the texel). */
static tk_image latlong_of(int32_t h, void (*fn)(const double d[3], float out[3])) {
  tk_image im;
  CHECK_OK(tk_image_alloc(NULL, 2 * h, h, 3, TK_FORMAT_F32, &im));
  im.colorspace = TK_COLOR_DATA;
  for (int32_t j = 0; j < h; j++)
    for (int32_t i = 0; i < 2 * h; i++) {
      double d[3];
      tk_env_to_dir(TK_ENV_LATLONG, 0, (i + 0.5) / (2 * h), (j + 0.5) / h, d);
      unit3(d);
      fn(d, (float *)tk_image_row(&im, j) + 3 * (size_t)i);
    }
  return im;
}

static void raw_dir(const double d[3], float out[3]) {
  for (int k = 0; k < 3; k++) out[k] = (float)d[k];
}
static void coded_dir(const double d[3], float out[3]) { /* 0.5 d + 0.5: a colour */
  for (int k = 0; k < 3; k++) out[k] = (float)(0.5 * d[k] + 0.5);
}

/* The camera's ray through pixel centre (i, j) (row j from the top): gluLookAt's basis. */
static void camera_ray(const tk_raster_opts *o, int32_t i, int32_t j, double d[3]) {
  const tk_raster_camera *c = &o->camera;
  double f[3] = {c->target[0] - c->eye[0], c->target[1] - c->eye[1], c->target[2] - c->eye[2]}, up[3] = {0, 1, 0};
  unit3(f);
  double s[3] = {f[1] * up[2] - f[2] * up[1], f[2] * up[0] - f[0] * up[2], f[0] * up[1] - f[1] * up[0]};
  unit3(s);
  const double u[3] = {s[1] * f[2] - s[2] * f[1], s[2] * f[0] - s[0] * f[2], s[0] * f[1] - s[1] * f[0]};
  const double t = tan(c->fovy * M_PI / 360), a = (double)o->width / o->height;
  const double x = ((i + 0.5) / o->width * 2 - 1) * t * a, y = (1 - (j + 0.5) / o->height * 2) * t;
  for (int k = 0; k < 3; k++) d[k] = f[k] + x * s[k] + y * u[k];
  unit3(d);
}

/* ---- environments ---------------------------------------------------------------- */

/* Every layout envbake writes, looked up at its own texel centres' directions,
 * gives back the texel envbake wrote there. */
TEST(env_lookup_of_each_layout_returns_envbakes_texel) {
  tk_image ll = latlong_of(32, raw_dir);
  tk_env src = {TK_ENV_LATLONG, {ll}};
  for (int l = 0; l < TK_ENV_LAYOUT_COUNT; l++) {
    tk_env conv;
    CHECK_OK(tk_env_convert(NULL, &src, (tk_env_layout)l, NULL, &conv));
    tk_raster_env *re = NULL;
    CHECK_OK(tk_raster_env_new(NULL, &conv, NULL, NULL, &re));
    const int faces = tk_env_faces((tk_env_layout)l);
    const tk_image *p0 = &conv.faces[0];
    /* a cube layout's face size, from its picture's shape (env.h) */
    const int32_t n = l == TK_ENV_CUBE ? p0->width : l == TK_ENV_STRIP ? p0->height
                      : l == TK_ENV_HCROSS ? p0->width / 4 : l == TK_ENV_VCROSS ? p0->width / 3 : p0->width;
    int checked = 0, bad = 0;
    double worst = 0;
    for (int f = 0; f < faces; f++) {
      int32_t x = 0, y = 0, w, h;
      if (faces == 6 && l != TK_ENV_FACES) tk_env_face_rect((tk_env_layout)l, f, n, &x, &y, &w, &h);
      const tk_image *pic = &conv.faces[l == TK_ENV_FACES ? f : 0];
      const int32_t fw = faces == 6 ? n : pic->width, fh = faces == 6 ? n : pic->height;
      for (int32_t j = 0; j < fh; j += 3)
        for (int32_t i = 0; i < fw; i += 3) {
          double d[3];
          tk_env_to_dir((tk_env_layout)l, f, (i + 0.5) / fw, (j + 0.5) / fh, d);
          if (dot3(d, d) == 0) continue; /* outside the sphere map's disk */
          if (l == TK_ENV_SPHERE) { /* the rim, where a texel spans half the sphere, left out */
            const double cx = (i + 0.5) / fw - 0.5, cy = (j + 0.5) / fh - 0.5;
            if (sqrt(cx * cx + cy * cy) > 0.4) continue;
          }
          const float df[3] = {(float)d[0], (float)d[1], (float)d[2]};
          float got[4];
          tk_raster_env_sample(re, df, 0, got);
          const float *want = (const float *)tk_image_row(pic, y + j) + 3 * (size_t)(x + i);
          for (int k = 0; k < 3; k++) {
            const double e = fabs(got[k] - want[k]);
            worst = e > worst ? e : worst;
            bad += e > 1e-4;
          }
          checked++;
        }
    }
    if (bad || checked < 20)
      fprintf(stderr, "layout %s: %d of %d texels differ (worst %g)\n", tk_env_layout_name((tk_env_layout)l), bad,
              checked, worst);
    CHECK(checked >= 20);
    CHECK_INT(bad, 0);
    tk_raster_env_free(NULL, re);
    tk_env_free(NULL, &conv);
  }
  tk_image_free(NULL, &ll);
}

/* A mirror sphere (ks 1, nothing else) in a direction-coded environment
 * shows, at each pixel, the code of r = u - 2 n (n . u) in world space; a
 * camera off the axes, so eye and world space differ; the background shows
 * the code of the ray itself. */
TEST(mirror_sphere_returns_the_reflected_direction) {
  tk_image ll = latlong_of(256, coded_dir);
  tk_env src = {TK_ENV_LATLONG, {ll}};
  tk_raster_env *re = NULL;
  CHECK_OK(tk_raster_env_new(NULL, &src, NULL, NULL, &re));
  mesh *s = sphere(96, 192);
  tk_raster_maps maps;
  memset(&maps, 0, sizeof maps);
  maps.reflection = re;
  tk_raster_object ob;
  memset(&ob, 0, sizeof ob);
  ob.mesh = &s->m, ob.every_face_maps = &maps;
  ob.material.specular[0] = ob.material.specular[1] = ob.material.specular[2] = 1;
  ob.material.alpha = 1;
  tk_raster_opts o;
  tk_raster_opts_init(&o);
  o.width = o.height = 96;
  o.camera.eye[0] = 2.5, o.camera.eye[1] = 1.5, o.camera.eye[2] = 2.0;
  o.camera.fovy = 40, o.camera.near_plane = 0.5, o.camera.far_plane = 10;
  o.no_default_light = 1, o.no_global_ambient = 1;
  o.environment = re, o.env_background = 1;
  tk_image im;
  CHECK_OK(tk_raster_render(NULL, &ob, 1, &o, &im));
  int hits = 0, misses = 0, bad = 0;
  for (int32_t j = 0; j < o.height; j += 2)
    for (int32_t i = 0; i < o.width; i += 2) {
      double d[3], want[3];
      camera_ray(&o, i, j, d);
      const double *e = o.camera.eye;
      const double b = dot3(e, d), c = dot3(e, e) - 1, disc = b * b - c;
      int is_hit = 0;
      if (disc > 0) {
        const double t = -b - sqrt(disc);
        double p[3];
        for (int k = 0; k < 3; k++) p[k] = e[k] + t * d[k];
        if (-dot3(p, d) < 0.35) continue; /* grazing: the facets show */
        const double pn = dot3(p, d);
        for (int k = 0; k < 3; k++) want[k] = d[k] - 2 * p[k] * pn;
        is_hit = 1;
      } else if (disc < -0.05) {
        memcpy(want, d, sizeof want);
      } else {
        continue; /* the silhouette */
      }
      const uint8_t *q = pix(&im, i, j);
      for (int k = 0; k < 3; k++) {
        const int w = enc(0.5 * want[k] + 0.5);
        if (abs(q[k] - w) > 3) {
          if (bad < 5) fprintf(stderr, "pixel %d %d (%s) channel %d: %d vs %d\n", i, j, is_hit ? "sphere" : "background", k, q[k], w);
          bad++;
        }
      }
      hits += is_hit, misses += !is_hit;
    }
  CHECK(hits > 200 && misses > 200);
  CHECK_INT(bad, 0);
  tk_image_free(NULL, &im);
  tk_raster_env_free(NULL, re);
  tk_image_free(NULL, &ll);
  mesh_free(s);
}

static void constant_half(const double d[3], float out[3]) {
  (void)d;
  out[0] = 0.5f, out[1] = 0.25f, out[2] = 0.125f;
}

/* A constant environment L lights a Lambertian surface with E = pi L: the
 * pixel is kd L whatever the normal. */
TEST(env_diffuse_of_a_constant_environment_is_kd_times_l) {
  tk_image ll = latlong_of(32, constant_half);
  tk_env src = {TK_ENV_LATLONG, {ll}};
  tk_raster_env *re = NULL;
  CHECK_OK(tk_raster_env_new(NULL, &src, NULL, NULL, &re));
  mesh *s = sphere(24, 48);
  tk_raster_object ob;
  memset(&ob, 0, sizeof ob);
  ob.mesh = &s->m;
  ob.material.diffuse[0] = 0.8f, ob.material.diffuse[1] = 0.6f, ob.material.diffuse[2] = 1.0f;
  ob.material.alpha = 1;
  tk_raster_opts o;
  tk_raster_opts_init(&o);
  o.width = o.height = 48;
  o.no_default_light = 1, o.no_global_ambient = 1;
  o.environment = re, o.env_diffuse = 1;
  tk_image im;
  CHECK_OK(tk_raster_render(NULL, &ob, 1, &o, &im));
  const uint8_t *c = pix(&im, 24, 24);
  CHECK_INT(c[0], enc(0.8 * 0.5));
  CHECK_INT(c[1], enc(0.6 * 0.25));
  CHECK_INT(c[2], enc(1.0 * 0.125));
  tk_image_free(NULL, &im);
  tk_raster_env_free(NULL, re);
  tk_image_free(NULL, &ll);
  mesh_free(s);
}

/* ---- tangent frames ------------------------------------------------------------- */

/* By hand: a triangle whose dp/du is (2, 0, 0) has t = +X, w = +1; mirrored
 * in u, t = -X and w = -1, so the bitangent w (n x t) is +Y both ways (v
 * runs up +Y in both); a tilted normal gets t made perpendicular to it. */
TEST(tangents_by_hand_and_mirrored) {
  mesh *s = mesh_new(8, 4);
  const int32_t a = vert(s, 0, 0, 0), b = vert(s, 2, 0, 0), c = vert(s, 0, 3, 0);
  const float nz[3] = {0, 0, 1}, tilt[3] = {0.6f, 0, 0.8f};
  const float uv[6] = {0, 0, 1, 0, 0, 1}, mirrored[6] = {1, 0, 0, 0, 1, 1};
  tri(s, a, b, c, uv, nz);
  tri(s, a, b, c, mirrored, nz);
  tri(s, a, b, c, uv, tilt);
  float t[4 * 9];
  CHECK_OK(tk_mesh_tangents(NULL, &s->m, t));
  for (int i = 0; i < 3; i++) {
    CHECK_NEAR(t[4 * i], 1, 1e-6);
    CHECK_NEAR(t[4 * i + 1], 0, 1e-6);
    CHECK_NEAR(t[4 * i + 2], 0, 1e-6);
    CHECK_NEAR(t[4 * i + 3], 1, 0);
    const float *m = t + 4 * (3 + i);
    CHECK_NEAR(m[0], -1, 1e-6);
    CHECK_NEAR(m[1], 0, 1e-6);
    CHECK_NEAR(m[3], -1, 0);
    const float bt[3] = {m[3] * (nz[1] * m[2] - nz[2] * m[1]), m[3] * (nz[2] * m[0] - nz[0] * m[2]), 0};
    CHECK_NEAR(bt[0], 0, 1e-6);
    CHECK_NEAR(bt[1], 1, 1e-6);
    const float *p = t + 4 * (6 + i); /* perpendicular to (0.6, 0, 0.8): (0.8, 0, -0.6) */
    CHECK_NEAR(p[0], 0.8, 1e-6);
    CHECK_NEAR(p[2], -0.6, 1e-6);
    CHECK_NEAR(p[3], 1, 0);
  }
  mesh_free(s);
}

/* A cylinder (x, y) = (sin phi, cos phi) whose u mirrors at phi = 0 (u =
 * |phi| / pi) and whose seam vertices are shared: every corner's bitangent
 * is +Z on both sides (continuous), the tangents at the seam mirror each
 * other (t_left = -t_right, both perpendicular to the shared normal), and
 * away from the seam corners of one vertex share one frame (angle-weighted
 * mean: exactly the circle's tangent). */
TEST(tangents_continuous_across_a_mirrored_seam) {
  enum { SEG = 16 };
  mesh *s = mesh_new(2 * (SEG + 1), 2 * SEG);
  for (int g = 0; g <= SEG; g++) { /* phi from -pi to pi */
    const double ph = -M_PI + 2 * M_PI * g / SEG;
    vert(s, sin(ph), cos(ph), 0), vert(s, sin(ph), cos(ph), 1);
  }
  for (int g = 0; g < SEG; g++) {
    const int32_t a = 2 * g, b = a + 1, c = a + 2, d = a + 3;
    const double p0 = -M_PI + 2 * M_PI * g / SEG, p1 = -M_PI + 2 * M_PI * (g + 1) / SEG;
    const float u0 = (float)(fabs(p0) / M_PI), u1 = (float)(fabs(p1) / M_PI);
    const float n0[3] = {(float)sin(p0), (float)cos(p0), 0}, n1[3] = {(float)sin(p1), (float)cos(p1), 0};
    const float t1[6] = {u0, 0, u1, 1, u1, 0}, t2[6] = {u0, 0, u0, 1, u1, 1};
    tri(s, a, d, c, t1, NULL), tri(s, a, b, d, t2, NULL); /* counter-clockwise seen from outside */
    /* normals per corner: the vertices' own */
    for (int k = 0; k < 6; k++) {
      const int32_t cn = 3 * (2 * g) + k, v = s->m.corner_vertex[cn];
      const float *n = v / 2 == g ? n0 : n1;
      for (int j = 0; j < 3; j++) s->m.corner_normal[3 * cn + j] = n[j];
    }
  }
  float *t = calloc((size_t)s->m.num_corners * 4, sizeof *t);
  CHECK_OK(tk_mesh_tangents(NULL, &s->m, t));
  int bad = 0;
  for (int32_t c = 0; c < s->m.num_corners; c++) {
    const float *n = s->m.corner_normal + 3 * c, *q = t + 4 * c;
    const double bt[3] = {q[3] * (n[1] * q[2] - n[2] * q[1]), q[3] * (n[2] * q[0] - n[0] * q[2]),
                          q[3] * (n[0] * q[1] - n[1] * q[0])};
    bad += fabs(bt[2] - 1) > 1e-5; /* +Z everywhere */
    /* u grows away from phi = 0: t = +-(cos phi, -sin phi, 0), the sign of phi's side */
    const int32_t v = s->m.corner_vertex[c];
    const double ph = -M_PI + 2 * M_PI * (v / 2) / SEG;
    const int f = c / 3;
    const double side = f < SEG ? -1 : 1; /* faces 0..SEG-1 have phi < 0 */
    bad += fabs(q[0] - side * cos(ph)) > 1e-5 || fabs(q[1] + side * sin(ph)) > 1e-5;
  }
  CHECK_INT(bad, 0);
  free(t);
  mesh_free(s);
}

/* ---- bump and normal maps ------------------------------------------------------------ */

enum { HN = 128 };
static const double AMP = 0.16; /* world units: h = AMP (1 + sin 2 pi u sin 2 pi v) */

/* the height map: value 0.5 + 0.5 sin sin, height_range 2 AMP */
static tk_image height_map(void) {
  tk_image h;
  CHECK_OK(tk_image_alloc(NULL, HN, HN, 1, TK_FORMAT_F32, &h));
  h.colorspace = TK_COLOR_DATA;
  for (int32_t j = 0; j < HN; j++) /* row 0 at the top: v = 1 - (j + 0.5) / HN */
    for (int32_t i = 0; i < HN; i++)
      ((float *)tk_image_row(&h, j))[i] =
          (float)(0.5 + 0.5 * sin(2 * M_PI * (i + 0.5) / HN) * sin(2 * M_PI * (1 - (j + 0.5) / HN)));
  return h;
}

static void bump_opts(tk_bump_opts *b, float world_width) {
  tk_bump_opts_init(b);
  b->wrap_s = b->wrap_t = TK_WRAP_REPEAT;
  b->height_range = (float)(2 * AMP), b->world_width = world_width;
}

/* a data texture of an image (values as stored), bilinear, repeating */
static void data_texture(const tk_image *im, tk_texture *t) {
  tk_texture_opts to;
  tk_texture_opts_init(&to);
  to.values = TK_VALUES_STORED;
  CHECK_OK(tk_texture_from_image(NULL, im, &to, t));
}

static tk_sampler bilinear_repeat(void) {
  tk_sampler s = tk_sampler_gl();
  s.min_filter = s.mag_filter = TK_SAMPLE_LINEAR;
  s.wrap_s = s.wrap_t = TK_WRAP_REPEAT;
  return s;
}

/* A plane of side 2 (u-v 0..1 across it: |dp/du| = 2) seen from above,
 * orthographic, lit by one white directional light, diffuse 1 alone. */
static void plane_view(tk_raster_opts *o, int32_t size) {
  tk_raster_opts_init(o);
  o->width = o->height = size;
  o->camera.eye[0] = o->camera.target[0] = 1, o->camera.eye[1] = o->camera.target[1] = 1;
  o->camera.eye[2] = 2, o->camera.orthographic = 1, o->camera.ortho_height = 1;
  o->camera.near_plane = 0.5, o->camera.far_plane = 4;
  o->num_lights = 1, o->no_global_ambient = 1;
  tk_raster_light *l = &o->lights[0];
  l->position[0] = 0.3f, l->position[1] = 0.4f, l->position[2] = 1;
  l->diffuse[0] = l->diffuse[1] = l->diffuse[2] = 1;
}

static tk_raster_object plane_object(const mesh *s, const tk_raster_maps *maps) {
  tk_raster_object ob;
  memset(&ob, 0, sizeof ob);
  ob.mesh = &s->m, ob.every_face_maps = maps;
  ob.material.diffuse[0] = ob.material.diffuse[1] = ob.material.diffuse[2] = 1;
  ob.material.alpha = 1;
  ob.sampler = bilinear_repeat();
  return ob;
}

/* The plane turned 40 degrees about Z, then 30 about X (model = Rx Rz,
 * rows first), seen in perspective from off its normal, centred. */
static void turned_view(tk_raster_opts *o, tk_raster_object *ob, double R[9]) {
  const double c = cos(M_PI / 6), sn = sin(M_PI / 6), cz = cos(M_PI * 40 / 180), sz = sin(M_PI * 40 / 180);
  const double r[9] = {cz, -sz, 0, c * sz, c * cz, -sn, sn * sz, sn * cz, c};
  memcpy(R, r, sizeof r);
  memset(ob->model, 0, sizeof ob->model);
  for (int i = 0; i < 3; i++)
    for (int k = 0; k < 3; k++) ob->model[4 * i + k] = r[3 * i + k];
  ob->model[15] = 1;
  o->camera.orthographic = 0, o->camera.fovy = 40;
  for (int i = 0; i < 3; i++) { /* target R (1, 1, 0); eye 3 along R (0.2, -0.3, 1) from it */
    o->camera.target[i] = r[3 * i] + r[3 * i + 1];
    o->camera.eye[i] = o->camera.target[i] + 3 * (0.2 * r[3 * i] - 0.3 * r[3 * i + 1] + r[3 * i + 2]);
  }
  o->camera.near_plane = 0.5, o->camera.far_plane = 10;
}

/* Blinn's bump mapping of h on the turned plane against the analytic
 * perturbed normal R normalize(-dh/dx, -dh/dy, 1) (x = 2u: the slopes per u
 * halved), lit as L.n at every pixel where the camera's ray meets the
 * plane: within 2 of 255 (sRGB). */
TEST(bump_plane_against_the_analytic_normal) {
  tk_image h = height_map(), sl;
  tk_bump_opts b;
  bump_opts(&b, 1); /* slopes per unit of u-v */
  CHECK_OK(tk_bump_slopes(NULL, &h, &b, &sl));
  tk_texture tx;
  data_texture(&sl, &tx);
  mesh *s = plane(8, 0, 2, 1);
  tk_raster_maps maps;
  memset(&maps, 0, sizeof maps);
  maps.bump = &tx;
  tk_raster_object ob = plane_object(s, &maps);
  tk_raster_opts o;
  plane_view(&o, 64);
  double R[9];
  turned_view(&o, &ob, R);
  tk_image im;
  CHECK_OK(tk_raster_render(NULL, &ob, 1, &o, &im));
  double L[3] = {0.3, 0.4, 1}; /* world space */
  unit3(L);
  const double nw[3] = {R[2], R[5], R[8]}, *e = o.camera.eye;
  int bad = 0, n = 0;
  for (int32_t j = 0; j < 64; j++)
    for (int32_t i = 0; i < 64; i++) {
      double d[3], p[3], q[3];
      camera_ray(&o, i, j, d); /* meets the plane through the origin of normal nw at p */
      const double t = -dot3(e, nw) / dot3(d, nw);
      for (int k = 0; k < 3; k++) p[k] = e[k] + t * d[k];
      for (int k = 0; k < 3; k++) q[k] = R[k] * p[0] + R[3 + k] * p[1] + R[6 + k] * p[2]; /* R^T p: the plane's own */
      const double u = q[0] / 2, v = q[1] / 2;
      if (u < 0.02 || u > 0.98 || v < 0.02 || v > 0.98) continue;
      const double hu = AMP * 2 * M_PI * cos(2 * M_PI * u) * sin(2 * M_PI * v);
      const double hv = AMP * 2 * M_PI * sin(2 * M_PI * u) * cos(2 * M_PI * v);
      double nl[3] = {-hu / 2, -hv / 2, 1}, nn[3]; /* x = 2u: slopes per u halved */
      unit3(nl);
      for (int k = 0; k < 3; k++) nn[k] = R[3 * k] * nl[0] + R[3 * k + 1] * nl[1] + R[3 * k + 2] * nl[2];
      const double dl = dot3(nn, L);
      const int want = enc(dl > 0 ? dl : 0), got = pix(&im, i, j)[0];
      if (abs(got - want) > 2) {
        if (bad < 5) fprintf(stderr, "pixel %d %d: %d vs %d\n", i, j, got, want);
        bad++;
      }
      n++;
    }
  CHECK_INT(bad, 0);
  CHECK(n > 1500);
  tk_image_free(NULL, &im);
  tk_texture_free(NULL, &tx);
  tk_image_free(NULL, &sl);
  tk_image_free(NULL, &h);
  mesh_free(s);
}

/* texbump's normal map of h (8-bit, the plane's world width 2; +Y, and -Y
 * read with flip_y) renders like the bump-mapped h on a plane turned 30
 * degrees about Z and 30 about X under a perspective camera: mean difference <= 0.5 of 255, none
 * over 4 (the 8-bit map's quantization of the normal, 1/255 a component). */
TEST(texbump_normal_map_renders_like_the_bump_map) {
  tk_image h = height_map(), sl, nm[2];
  tk_bump_opts b;
  bump_opts(&b, 1);
  CHECK_OK(tk_bump_slopes(NULL, &h, &b, &sl));
  for (int flip = 0; flip < 2; flip++) {
    bump_opts(&b, 2);
    b.flip_y = flip;
    CHECK_OK(tk_bump_normal_map(NULL, &h, &b, TK_NORMAL_RGB, TK_FORMAT_U8, &nm[flip]));
  }
  tk_texture ts, tn[2];
  data_texture(&sl, &ts);
  data_texture(&nm[0], &tn[0]), data_texture(&nm[1], &tn[1]);
  mesh *s = plane(8, 0, 2, 1);
  tk_raster_maps mb, mn[2];
  memset(&mb, 0, sizeof mb);
  mb.bump = &ts;
  for (int k = 0; k < 2; k++) memset(&mn[k], 0, sizeof mn[k]), mn[k].normal = &tn[k], mn[k].normal_flip_y = k;
  tk_raster_opts o;
  plane_view(&o, 96);
  tk_image ib, in[2];
  tk_raster_object ob = plane_object(s, &mb);
  double R[9];
  turned_view(&o, &ob, R);
  CHECK_OK(tk_raster_render(NULL, &ob, 1, &o, &ib));
  for (int k = 0; k < 2; k++) {
    ob.every_face_maps = &mn[k];
    CHECK_OK(tk_raster_render(NULL, &ob, 1, &o, &in[k]));
    double sum = 0;
    int worst = 0, covered = 0;
    for (int32_t j = 0; j < 96; j++)
      for (int32_t i = 0; i < 96; i++) {
        const uint8_t *p = pix(&ib, i, j), *q = pix(&in[k], i, j);
        if (p[3] != 255) continue;
        covered++;
        const int d = abs(p[0] - q[0]);
        sum += d, worst = d > worst ? d : worst;
      }
    fprintf(stderr, "normal map (flip_y %d) vs bump: mean %.3f, max %d over %d pixels\n", k, sum / covered, worst, covered);
    CHECK(covered > 3000);
    CHECK(sum / covered <= 0.5);
    CHECK(worst <= 4);
    tk_image_free(NULL, &in[k]);
  }
  tk_image_free(NULL, &ib);
  for (int k = 0; k < 2; k++) tk_texture_free(NULL, &tn[k]), tk_image_free(NULL, &nm[k]);
  tk_texture_free(NULL, &ts);
  tk_image_free(NULL, &sl);
  tk_image_free(NULL, &h);
  mesh_free(s);
}

/* ---- the other maps -------------------------------------------------------------- */

/* A float texture of w x 1 texels, channels c, values v (w * c). */
static void small_texture(int32_t w, int c, const float *v, tk_image *im, tk_texture *t) {
  CHECK_OK(tk_image_alloc(NULL, w, 1, c, TK_FORMAT_F32, im));
  im->colorspace = TK_COLOR_DATA;
  memcpy(im->data, v, (size_t)w * c * sizeof *v);
  data_texture(im, t);
}

static tk_sampler nearest_clamp(void) {
  tk_sampler s = tk_sampler_gl();
  s.min_filter = s.mag_filter = TK_SAMPLE_NEAREST;
  s.wrap_s = s.wrap_t = TK_WRAP_CLAMP;
  return s;
}

/* map_d: the front plane's left half has alpha 0 (discarded: neither colour
 * nor depth, so the red plane behind it, drawn after it, shows), its right
 * half alpha 1 (drawn: its map_Ke green, the emission times the map). */
TEST(alpha_test_discards_colour_and_depth) {
  tk_image ia, ie;
  tk_texture ta, te;
  const float alpha[2] = {0, 1}, green[6] = {0, 0.5f, 0, 0, 0.5f, 0};
  small_texture(2, 1, alpha, &ia, &ta);
  small_texture(2, 3, green, &ie, &te);
  mesh *front = plane(2, 0, 2, 1), *back = plane(2, 0, 2, 1);
  for (int32_t v = 0; v < back->m.num_vertices; v++) back->m.positions[3 * v + 2] = -0.5f;
  tk_raster_maps maps;
  memset(&maps, 0, sizeof maps);
  maps.alpha = &ta, maps.emission = &te;
  tk_raster_object ob[2];
  memset(ob, 0, sizeof ob);
  ob[0].mesh = &front->m, ob[0].every_face_maps = &maps, ob[0].sampler = nearest_clamp();
  ob[0].material.emission[0] = ob[0].material.emission[1] = ob[0].material.emission[2] = 1;
  ob[0].material.alpha = 1;
  ob[1].mesh = &back->m, ob[1].material.emission[0] = 1, ob[1].material.alpha = 1;
  tk_raster_opts o;
  plane_view(&o, 32);
  o.num_lights = 0, o.no_default_light = 1;
  tk_image im;
  CHECK_OK(tk_raster_render(NULL, ob, 2, &o, &im));
  int bad = 0;
  for (int32_t j = 2; j < 30; j++)
    for (int32_t i = 2; i < 30; i++) {
      if (i == 15 || i == 16) continue; /* the texel edge */
      const uint8_t *p = pix(&im, i, j);
      const int want_r = i < 16 ? 255 : 0, want_g = i < 16 ? 0 : enc(0.5);
      bad += p[0] != want_r || p[1] != want_g || p[3] != 255;
    }
  CHECK_INT(bad, 0);
  tk_image_free(NULL, &im);
  tk_texture_free(NULL, &ta), tk_texture_free(NULL, &te);
  tk_image_free(NULL, &ia), tk_image_free(NULL, &ie);
  mesh_free(front), mesh_free(back);
}

/* map_Ks and map_Ns scale ks and Ns in the Phong formula: infinite viewer
 * V = +Z, a light 30 degrees off the normal, so R.V = cos 30 and the pixel
 * is ks m_Ks (cos 30)^(Ns m_Ns); the left half's maps 1, the right half's
 * 0.5 (ks) and 0.5 (Ns). */
TEST(specular_and_shininess_maps_scale_the_material) {
  tk_image is, in;
  tk_texture ts, tn;
  const float ks[6] = {1, 1, 1, 0.5f, 0.5f, 0.5f}, ns[2] = {1, 0.5f};
  small_texture(2, 3, ks, &is, &ts);
  small_texture(2, 1, ns, &in, &tn);
  mesh *s = plane(2, 0, 2, 1);
  tk_raster_maps maps;
  memset(&maps, 0, sizeof maps);
  maps.specular = &ts, maps.shininess = &tn;
  tk_raster_object ob;
  memset(&ob, 0, sizeof ob);
  ob.mesh = &s->m, ob.every_face_maps = &maps, ob.sampler = nearest_clamp();
  ob.material.specular[0] = ob.material.specular[1] = ob.material.specular[2] = 0.8f;
  ob.material.shininess = 10, ob.material.alpha = 1;
  tk_raster_opts o;
  plane_view(&o, 32);
  o.infinite_viewer = 1;
  tk_raster_light *l = &o.lights[0];
  l->position[0] = 0.5f, l->position[1] = 0, l->position[2] = (float)cos(M_PI / 6);
  l->specular[0] = l->specular[1] = l->specular[2] = 1;
  l->diffuse[0] = l->diffuse[1] = l->diffuse[2] = 0;
  tk_image im;
  CHECK_OK(tk_raster_render(NULL, &ob, 1, &o, &im));
  const double c = cos(M_PI / 6);
  CHECK_INT(pix(&im, 8, 16)[1], enc(0.8 * pow(c, 10)));
  CHECK_INT(pix(&im, 24, 16)[1], enc(0.8 * 0.5 * pow(c, 5)));
  tk_image_free(NULL, &im);
  tk_texture_free(NULL, &ts), tk_texture_free(NULL, &tn);
  tk_image_free(NULL, &is), tk_image_free(NULL, &in);
  mesh_free(s);
}

/* ---- MTL ------------------------------------------------------------------------ */

/* The maps this part renders, as an MTL names them: refl -type cube_X goes
 * to that face (a sphere map stays map_reflection), the others by key. */
TEST(mtl_reflection_cube_faces_and_maps) {
  const char *t = getenv("TK_TEST_TMP");
  char mtl[1024], obj[1024], text[2048];
  snprintf(mtl, sizeof mtl, "%s/raster2-%d.mtl", t && *t ? t : "/tmp", (int)getpid());
  snprintf(obj, sizeof obj, "%s/raster2-%d.obj", t && *t ? t : "/tmp", (int)getpid());
  static const char m_text[] = "newmtl chrome\n"
                               "refl -type cube_top top.png\nrefl -type cube_bottom bottom.png\n"
                               "refl -type cube_front front.png\nrefl -type cube_back back.png\n"
                               "refl -type cube_left left.png\nrefl -type cube_right right.png\n"
                               "newmtl ball\nrefl -type sphere ball.hdr\nnorm n.png\nmap_Ks ks.png\nmap_Ns ns.png\n"
                               "map_d -clamp on d.png\nmap_Ke ke.png\ndisp h.png\nbump -bm 0.5 b.png\n";
  tk_test_write(mtl, m_text, strlen(m_text));
  snprintf(text, sizeof text, "mtllib %s\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl chrome\nf 1 2 3\nusemtl ball\nf 1 2 3\n",
           strrchr(mtl, '/') + 1);
  tk_test_write(obj, text, strlen(text));
  tk_mesh m;
  CHECK_OK(tk_mesh_read(NULL, obj, NULL, &m));
  CHECK_INT(m.num_materials, 2);
  const tk_material *a = &m.materials[0], *b = &m.materials[1];
  const char *faces[6] = {a->map_refl_cube_right, a->map_refl_cube_left, a->map_refl_cube_top,
                          a->map_refl_cube_bottom, a->map_refl_cube_back, a->map_refl_cube_front};
  const char *want[6] = {"/right.png", "/left.png", "/top.png", "/bottom.png", "/back.png", "/front.png"};
  for (int k = 0; k < 6; k++) CHECK(faces[k] && strstr(faces[k], want[k]));
  CHECK(a->map_reflection == NULL);
  CHECK(b->map_reflection && strstr(b->map_reflection, "/ball.hdr") && b->map_refl_cube_top == NULL);
  CHECK(b->map_normal && strstr(b->map_normal, "/n.png"));
  CHECK(b->map_specular && strstr(b->map_specular, "/ks.png"));
  CHECK(b->map_shininess && strstr(b->map_shininess, "/ns.png"));
  CHECK(b->map_opacity && strstr(b->map_opacity, "/d.png"));
  CHECK(b->map_emission && strstr(b->map_emission, "/ke.png"));
  CHECK(b->map_displacement && strstr(b->map_displacement, "/h.png"));
  CHECK(b->map_bump && b->bump_scale == 0.5f);
  tk_mesh_free(NULL, &m);
  unlink(mtl), unlink(obj);
}

/* ---- displacement ---------------------------------------------------------------- */

/* A unit sphere displaced by a constant height h = 0.25 (a 1 x 1 map of 1,
 * scale 0.25), unlit, orthographic: its silhouette is the circle of radius
 * 1 + h to a pixel, and every pixel inside it is covered (no cracks
 * between the cut faces: a watertightness count); the map's u-v seam and
 * poles share corners' normals, so they close too. */
TEST(displaced_sphere_has_the_silhouette_of_r_plus_h_and_no_cracks) {
  tk_image one;
  tk_texture t1;
  const float v1 = 1;
  small_texture(1, 1, &v1, &one, &t1);
  mesh *s = sphere(12, 24);
  tk_raster_maps maps;
  memset(&maps, 0, sizeof maps);
  maps.displacement = &t1, maps.displacement_scale = 0.25f;
  tk_raster_object ob;
  memset(&ob, 0, sizeof ob);
  ob.mesh = &s->m, ob.every_face_maps = &maps;
  ob.material.diffuse[0] = ob.material.diffuse[1] = ob.material.diffuse[2] = 1, ob.material.alpha = 1;
  tk_raster_opts o;
  tk_raster_opts_init(&o);
  o.width = o.height = 129;
  o.shading = TK_SHADING_UNLIT;
  o.cull_back = 1; /* a crack shows the background, not the back faces */
  o.camera.eye[2] = 3, o.camera.orthographic = 1, o.camera.ortho_height = 1.6;
  o.camera.near_plane = 0.5, o.camera.far_plane = 6;
  o.camera.eye[0] = 0.3, o.camera.eye[1] = 0.4; /* off the poles' axis */
  o.camera.target[0] = 0.3, o.camera.target[1] = 0.4;
  tk_image im;
  CHECK_OK(tk_raster_render(NULL, &ob, 1, &o, &im));
  const double px = 1.6 / 64.5; /* world units a pixel */
  int holes = 0, outside = 0, inside = 0;
  for (int32_t j = 0; j < 129; j++)
    for (int32_t i = 0; i < 129; i++) {
      const double x = 0.3 + (i + 0.5 - 64.5) * px, y = 0.4 + (64.5 - j - 0.5) * px, r = sqrt(x * x + y * y);
      const int covered = pix(&im, i, j)[3] == 255;
      if (r < 1.25 - px) holes += !covered, inside++;
      if (r > 1.25 + px) outside += covered;
    }
  fprintf(stderr, "displaced sphere: %d pixels inside r + h, %d not covered, %d covered outside\n", inside, holes, outside);
  CHECK(inside > 5000);
  CHECK_INT(holes, 0);
  CHECK_INT(outside, 0);
  tk_image_free(NULL, &im);
  tk_texture_free(NULL, &t1), tk_image_free(NULL, &one);
  mesh_free(s);
}

/* ---- scene files ------------------------------------------------------------------ */

/* Part 2's scene lines: the environment (its layout and background), and
 * per object reflect, normalmap [flip-y], bumpmap and displace with their
 * scales, paths relative to the scene's folder; bad ones named by line. */
TEST(scene_lines_of_part_2) {
  static const char text[] = "environment sky.exr layout sphere background off\n"
                             "object a.obj\nreflect\nnormalmap n.png flip-y\nbumpmap h.png 0.5\ndisplace d.png 0.25\n"
                             "object b.obj\n";
  tk_raster_scene s;
  CHECK_OK(tk_raster_scene_parse(NULL, "dir/x.scene", text, strlen(text), NULL, &s));
  CHECK(s.environment_path && !strcmp(s.environment_path, "dir/sky.exr"));
  CHECK_INT(s.environment_layout, TK_ENV_SPHERE);
  CHECK_INT(s.environment_background, 0);
  CHECK_INT(s.num_objects, 2);
  const tk_raster_scene_object *a = &s.objects[0], *b = &s.objects[1];
  CHECK(a->reflect && a->normal_flip_y && a->bump_scale == 0.5f && a->displace_scale == 0.25f);
  CHECK(a->normal_path && !strcmp(a->normal_path, "dir/n.png"));
  CHECK(a->bump_path && !strcmp(a->bump_path, "dir/h.png") && a->displace_path && !strcmp(a->displace_path, "dir/d.png"));
  CHECK(!b->reflect && !b->normal_path && !b->bump_path && !b->displace_path);
  tk_raster_scene_free(NULL, &s);
  static const char plain[] = "environment sky.exr\n";
  CHECK_OK(tk_raster_scene_parse(NULL, "x.scene", plain, strlen(plain), NULL, &s));
  CHECK_INT(s.environment_layout, -1);
  CHECK_INT(s.environment_background, 1);
  tk_raster_scene_free(NULL, &s);
  static const char *const bad[] = {"environment\n", "environment e.exr layout faces\n", "environment e.exr shiny\n",
                                    "object a.obj\nbumpmap h.png 0\n", "object a.obj\nnormalmap\n",
                                    "object a.obj\nnormalmap n.png upside\n"};
  for (size_t k = 0; k < sizeof bad / sizeof bad[0]; k++) {
    tk_test_log log = {0};
    tk_ctx c = tk_test_ctx(&log);
    CHECK_STATUS(tk_raster_scene_parse(&c, "b.scene", bad[k], strlen(bad[k]), NULL, &s), TK_ERR_BAD_FILE);
    CHECK(strstr(log.text, "b.scene:") != NULL);
  }
}

/* ---- the material ball ------------------------------------------------------------ */

/* The ball is in the middle, lit (brighter toward the key light at the
 * upper left), the ground below it, the grey background above; a texbump
 * normal map on it changes the ball's pixels and not the ground's; in an
 * environment the background is the environment. */
TEST(material_ball_with_and_without_maps) {
  tk_image plain, bumped, in_env;
  CHECK_OK(tk_raster_material_ball(NULL, NULL, NULL, NULL, 96, &plain));
  const uint8_t *mid = pix(&plain, 48, 44), *ul = pix(&plain, 38, 34), *lr = pix(&plain, 58, 54);
  CHECK(mid[3] == 255 && ul[0] > lr[0]);
  CHECK(pix(&plain, 48, 94)[3] == 255 && pix(&plain, 48, 94)[0] > 0); /* the ground */
  CHECK_INT(pix(&plain, 1, 1)[0], enc(0.18));
  tk_image h = height_map(), nm;
  tk_bump_opts b;
  bump_opts(&b, 1);
  CHECK_OK(tk_bump_normal_map(NULL, &h, &b, TK_NORMAL_RGB, TK_FORMAT_U8, &nm));
  tk_texture tn;
  data_texture(&nm, &tn);
  tk_raster_maps maps;
  memset(&maps, 0, sizeof maps);
  maps.normal = &tn;
  CHECK_OK(tk_raster_material_ball(NULL, &maps, NULL, NULL, 96, &bumped));
  int ball_differs = 0, ground_differs = 0;
  for (int32_t i = 0; i < 96; i++) {
    ball_differs += memcmp(pix(&plain, i, 44), pix(&bumped, i, 44), 4) != 0;
    ground_differs += memcmp(pix(&plain, i, 94), pix(&bumped, i, 94), 4) != 0;
  }
  CHECK(ball_differs > 10);
  CHECK_INT(ground_differs, 0);
  tk_image ll = latlong_of(32, coded_dir);
  tk_env src = {TK_ENV_LATLONG, {ll}};
  tk_raster_env *re = NULL;
  CHECK_OK(tk_raster_env_new(NULL, &src, NULL, NULL, &re));
  CHECK_OK(tk_raster_material_ball(NULL, NULL, NULL, re, 96, &in_env));
  CHECK(memcmp(pix(&in_env, 1, 1), pix(&plain, 1, 1), 3) != 0);
  tk_raster_env_free(NULL, re);
  tk_image_free(NULL, &ll);
  tk_image_free(NULL, &plain), tk_image_free(NULL, &bumped), tk_image_free(NULL, &in_env);
  tk_texture_free(NULL, &tn), tk_image_free(NULL, &nm), tk_image_free(NULL, &h);
}

/* envbake's glossy levels: a roughness picks level roughness (levels - 1)
 * (level k of these chains holds the constant k: between two levels, their
 * blend); roughness 0 is the map itself. */
TEST(glossy_levels_picked_by_roughness) {
  enum { LEVELS = 5 };
  tk_mip_chain ch[6];
  for (int f = 0; f < 6; f++) {
    memset(&ch[f], 0, sizeof ch[f]);
    ch[f].num_levels = LEVELS;
    for (int k = 0; k < LEVELS; k++) {
      const int32_t n = 16 >> k;
      CHECK_OK(tk_image_alloc(NULL, n, n, 3, TK_FORMAT_F32, &ch[f].levels[k]));
      ch[f].levels[k].colorspace = TK_COLOR_DATA;
      for (int32_t i = 0; i < n * n * 3; i++) ((float *)ch[f].levels[k].data)[i] = (float)k;
    }
  }
  tk_image ll = latlong_of(16, constant_half);
  tk_env src = {TK_ENV_LATLONG, {ll}};
  tk_raster_env *re = NULL;
  CHECK_OK(tk_raster_env_new(NULL, &src, ch, NULL, &re));
  const float d[3] = {0.3f, 0.5f, -0.8f};
  float out[4];
  tk_raster_env_sample(re, d, 0.5f, out);
  CHECK_NEAR(out[0], 2, 1e-5);
  tk_raster_env_sample(re, d, 0.625f, out);
  CHECK_NEAR(out[1], 2.5, 1e-5);
  tk_raster_env_sample(re, d, 0, out); /* a mirror: level 0 of the map itself */
  CHECK_NEAR(out[0], 0.5, 1e-6);
  tk_raster_env_free(NULL, re);
  for (int f = 0; f < 6; f++) tk_mip_chain_free(NULL, &ch[f]);
  tk_image_free(NULL, &ll);
}
