/* u-v projections (lib/uv): the texgen planes exactly, eye space, a box
 * projection's six flat unstretched charts, the cylinder's and sphere's
 * seams unwrapped per face. Atlases by invariants, checked here by code of
 * the test's own (charts from shared corners, conservative rasterization):
 * inside [0,1], no overlap, padding kept, no flips, bounded stretch, the
 * same bytes on any thread count, degenerate input survived. */
#include "tk_test.h"

#include "texkit/texkit.h"

#include <stdlib.h>

#include <stdint.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* A mesh of nv vertices and nf faces of `per` corners, arrays through the
 * default allocator (tk_mesh_free frees them). */
static tk_mesh mesh_alloc(int32_t nv, int32_t nf, int per) {
  tk_mesh m;
  memset(&m, 0, sizeof m);
  m.num_vertices = nv, m.num_faces = nf, m.num_corners = nf * per, m.num_polygons = nf;
  m.positions = tk_calloc(NULL, 3 * (size_t)nv, sizeof(float));
  m.face_start = tk_calloc(NULL, (size_t)nf + 1, sizeof(int32_t));
  m.corner_vertex = tk_calloc(NULL, (size_t)m.num_corners, sizeof(int32_t));
  m.face_polygon = tk_calloc(NULL, (size_t)nf, sizeof(int32_t));
  for (int32_t f = 0; f <= nf; f++) m.face_start[f] = f * per;
  for (int32_t f = 0; f < nf; f++) m.face_polygon[f] = f;
  return m;
}

/* The unit cube [0,1]^3 as six outward quads. */
static tk_mesh cube(void) {
  tk_mesh m = mesh_alloc(8, 6, 4);
  for (int v = 0; v < 8; v++)
    for (int k = 0; k < 3; k++) m.positions[3 * v + k] = (float)((v >> k) & 1);
  static const int32_t q[6][4] = {{1, 3, 7, 5}, {0, 4, 6, 2}, {2, 6, 7, 3}, {0, 1, 5, 4}, {4, 5, 7, 6}, {0, 2, 3, 1}};
  memcpy(m.corner_vertex, q, sizeof q);
  return m;
}

/* A cylinder of radius 1 around y from 0 to 2, n quads around. */
static tk_mesh cylinder(int n) {
  tk_mesh m = mesh_alloc(2 * n, n, 4);
  for (int i = 0; i < n; i++)
    for (int h = 0; h < 2; h++) {
      float *p = m.positions + 3 * (2 * i + h);
      p[0] = (float)sin(2 * M_PI * i / n), p[1] = (float)(2 * h), p[2] = (float)cos(2 * M_PI * i / n);
    }
  for (int i = 0; i < n; i++) {
    const int j = (i + 1) % n;
    const int32_t c[4] = {2 * i, 2 * j, 2 * j + 1, 2 * i + 1};
    memcpy(m.corner_vertex + 4 * i, c, sizeof c);
  }
  return m;
}

TEST(object_linear_is_the_plane_equation) {
  tk_mesh m = cube();
  tk_uv_project_opts o;
  tk_uv_project_opts_init(&o);
  const double S[4] = {0.5, -2, 0.25, 3}, T[4] = {1, 1, -1, -0.5};
  memcpy(o.s_plane, S, sizeof S), memcpy(o.t_plane, T, sizeof T);
  CHECK_OK(tk_uv_project(NULL, &m, &o));
  for (int32_t c = 0; c < m.num_corners; c++) {
    const float *p = m.positions + 3 * m.corner_vertex[c];
    CHECK(m.corner_uv[2 * c] == (float)(S[0] * p[0] + S[1] * p[1] + S[2] * p[2] + S[3]));
    CHECK(m.corner_uv[2 * c + 1] == (float)(T[0] * p[0] + T[1] * p[1] + T[2] * p[2] + T[3]));
  }
  /* zero planes: GL's defaults, u = x, v = y */
  tk_uv_project_opts z = {0};
  CHECK_OK(tk_uv_project(NULL, &m, &z));
  for (int32_t c = 0; c < m.num_corners; c++) {
    const float *p = m.positions + 3 * m.corner_vertex[c];
    CHECK(m.corner_uv[2 * c] == p[0] && m.corner_uv[2 * c + 1] == p[1]);
  }
  /* eye linear: with a translation by (1, 2, 3), the same as object linear
   * with the plane moved: s . (p + t) */
  o.projection = TK_UV_EYE_LINEAR;
  const double E[16] = {1, 0, 0, 1, 0, 1, 0, 2, 0, 0, 1, 3, 0, 0, 0, 1};
  memcpy(o.eye_from_object, E, sizeof E);
  CHECK_OK(tk_uv_project(NULL, &m, &o));
  for (int32_t c = 0; c < m.num_corners; c++) {
    const float *p = m.positions + 3 * m.corner_vertex[c];
    CHECK_NEAR(m.corner_uv[2 * c], S[0] * (p[0] + 1) + S[1] * (p[1] + 2) + S[2] * (p[2] + 3) + S[3], 1e-5);
  }
  /* a matrix with a NaN (a look-at without a direction across the view)
   * is refused, naming the option, and the u-v are left as they were */
  const float before = m.corner_uv[0];
  o.eye_from_object[5] = NAN;
  CHECK_STATUS(tk_uv_project(NULL, &m, &o), TK_ERR_INVALID_ARG);
  CHECK(m.corner_uv[0] == before);
  o.eye_from_object[5] = 1, o.offset[1] = INFINITY;
  CHECK_STATUS(tk_uv_project(NULL, &m, &o), TK_ERR_INVALID_ARG);
  tk_mesh_free(NULL, &m);
}

/* Box: six charts, each flat and unstretched (u-v lengths equal 3-D lengths
 * over the largest side), none mirrored (counter-clockwise faces stay
 * counter-clockwise in u-v). */
TEST(box_gives_six_flat_charts) {
  tk_mesh m = cube();
  for (int v = 0; v < 8; v++) m.positions[3 * v] *= 2; /* 2 x 1 x 1: the largest side is 2 */
  tk_uv_project_opts o;
  tk_uv_project_opts_init(&o);
  o.projection = TK_UV_BOX;
  CHECK_OK(tk_uv_project(NULL, &m, &o));
  for (int32_t f = 0; f < 6; f++) {
    double area = 0;
    for (int k = 0; k < 4; k++) {
      const int32_t c0 = 4 * f + k, c1 = 4 * f + (k + 1) % 4;
      const float *p = m.positions + 3 * m.corner_vertex[c0], *q = m.positions + 3 * m.corner_vertex[c1];
      const double l3 = sqrt(pow(p[0] - q[0], 2) + pow(p[1] - q[1], 2) + pow(p[2] - q[2], 2));
      const double du = m.corner_uv[2 * c1] - m.corner_uv[2 * c0], dv = m.corner_uv[2 * c1 + 1] - m.corner_uv[2 * c0 + 1];
      CHECK_NEAR(sqrt(du * du + dv * dv), l3 / 2, 1e-6); /* no stretch */
      area += m.corner_uv[2 * c0] * m.corner_uv[2 * c1 + 1] - m.corner_uv[2 * c1] * m.corner_uv[2 * c0 + 1];
    }
    CHECK(area > 0); /* counter-clockwise: not mirrored */
    for (int k = 0; k < 8; k++) CHECK(m.corner_uv[8 * f + k] >= 0 && m.corner_uv[8 * f + k] <= 1);
  }
  tk_mesh_free(NULL, &m);
}

/* Cylinder: u around, v up; the face across the seam gets continuous u
 * (its span is its share of the turn, not nearly all of it); u = 0.5 toward
 * +Z and 0.75 toward +X. */
TEST(cylinder_and_sphere_seams) {
  const int n = 12;
  tk_mesh m = cylinder(n);
  tk_uv_project_opts o;
  tk_uv_project_opts_init(&o);
  o.projection = TK_UV_CYLINDER;
  CHECK_OK(tk_uv_project(NULL, &m, &o));
  for (int32_t f = 0; f < n; f++) {
    double lo = 1e9, hi = -1e9;
    for (int k = 0; k < 4; k++) lo = fmin(lo, m.corner_uv[8 * f + 2 * k]), hi = fmax(hi, m.corner_uv[8 * f + 2 * k]);
    CHECK_NEAR(hi - lo, 1.0 / n, 1e-5);
    for (int k = 0; k < 4; k++) {
      const float *p = m.positions + 3 * m.corner_vertex[4 * f + k];
      CHECK_NEAR(m.corner_uv[8 * f + 2 * k + 1], p[1] / 2, 1e-6);
    }
  }
  CHECK_NEAR(m.corner_uv[0], 0.5, 1e-6); /* vertex 0 is at +Z */
  CHECK_NEAR(m.corner_uv[2], 0.5 + 1.0 / n, 1e-6);
  /* the sphere: latitude in v */
  o.projection = TK_UV_SPHERE;
  CHECK_OK(tk_uv_project(NULL, &m, &o));
  const float *p = m.positions + 3 * m.corner_vertex[3]; /* a top vertex: (.., 2, ..) */
  const double r = sqrt(p[0] * p[0] + 1.0 + p[2] * p[2]);
  CHECK_NEAR(m.corner_uv[7], asin(1.0 / r) / M_PI + 0.5, 1e-6);
  tk_mesh_free(NULL, &m);
}

TEST(bad_input) {
  tk_test_log log = {{0}, 0, 0};
  tk_ctx ctx = tk_test_ctx(&log);
  tk_mesh m = cube();
  tk_uv_project_opts o;
  tk_uv_project_opts_init(&o);
  o.projection = (tk_uv_projection)9;
  CHECK_STATUS(tk_uv_project(&ctx, &m, &o), TK_ERR_INVALID_ARG);
  CHECK(strstr(log.text, "opts.projection 9") != NULL);
  o.projection = TK_UV_BOX;
  m.positions[4] = NAN;
  CHECK_STATUS(tk_uv_project(&ctx, &m, &o), TK_ERR_INVALID_ARG);
  CHECK(strstr(log.text, "vertex 1") != NULL);
  tk_mesh_free(NULL, &m);
  tk_uv_projection p;
  CHECK_OK(tk_uv_projection_parse("planar", &p));
  CHECK_INT(p, TK_UV_OBJECT_LINEAR);
}

/* ---- atlases ---- */

/* A torus (radii 2 and 0.7, a bump on it) of n x k quads cut in triangles:
 * genus one, curved everywhere, big enough to be split among threads. */
static tk_mesh torus(int n, int k) {
  tk_mesh m = mesh_alloc(n * k, 2 * n * k, 3);
  for (int i = 0; i < n; i++)
    for (int j = 0; j < k; j++) {
      const double a = 2 * M_PI * i / n, b = 2 * M_PI * j / k, r = 0.7 + 0.1 * sin(3 * a) * cos(2 * b);
      float *p = m.positions + 3 * (i * k + j);
      p[0] = (float)((2 + r * cos(b)) * cos(a)), p[1] = (float)(r * sin(b)), p[2] = (float)((2 + r * cos(b)) * sin(a));
    }
  for (int i = 0; i < n; i++)
    for (int j = 0; j < k; j++) {
      const int32_t v00 = i * k + j, v10 = ((i + 1) % n) * k + j, v01 = i * k + (j + 1) % k, v11 = ((i + 1) % n) * k + (j + 1) % k;
      const int32_t t[6] = {v00, v01, v11, v00, v11, v10};
      memcpy(m.corner_vertex + 6 * (i * k + j), t, sizeof t);
    }
  return m;
}

static int32_t uf_find(int32_t *p, int32_t x) {
  while (p[x] != x) p[x] = p[p[x]], x = p[x];
  return x;
}

static const tk_mesh *sort_mesh; /* qsort's comparison has no user pointer */
static int cmp_corner(const void *a, const void *b) {
  const int32_t x = *(const int32_t *)a, y = *(const int32_t *)b;
  const int32_t vx = sort_mesh->corner_vertex[x], vy = sort_mesh->corner_vertex[y];
  if (vx != vy) return vx < vy ? -1 : 1;
  for (int j = 0; j < 2; j++) {
    const float ux = sort_mesh->corner_uv[2 * x + j], uy = sort_mesh->corner_uv[2 * y + j];
    if (ux != uy) return ux < uy ? -1 : 1;
  }
  return 0;
}

/* Charts as the test sees them: faces joined by a corner of the same vertex
 * and the same u-v. chart[f] in 0..returned-1. */
static int32_t charts_of(const tk_mesh *m, int32_t *chart) {
  int32_t *order = malloc(sizeof(int32_t) * (size_t)m->num_corners), *face = malloc(sizeof(int32_t) * (size_t)m->num_corners);
  int32_t *parent = malloc(sizeof(int32_t) * (size_t)m->num_faces);
  for (int32_t f = 0; f < m->num_faces; f++) {
    parent[f] = f;
    for (int32_t c = m->face_start[f]; c < m->face_start[f + 1]; c++) face[c] = f;
  }
  for (int32_t c = 0; c < m->num_corners; c++) order[c] = c;
  sort_mesh = m;
  qsort(order, (size_t)m->num_corners, sizeof *order, cmp_corner);
  for (int32_t i = 1; i < m->num_corners; i++)
    if (!cmp_corner(&order[i - 1], &order[i])) {
      const int32_t a = uf_find(parent, face[order[i - 1]]), b = uf_find(parent, face[order[i]]);
      if (a != b) parent[a] = b;
    }
  int32_t n = 0;
  for (int32_t f = 0; f < m->num_faces; f++) chart[f] = -1;
  for (int32_t f = 0; f < m->num_faces; f++) {
    const int32_t r = uf_find(parent, f);
    if (chart[r] < 0) chart[r] = n++;
    chart[f] = chart[r];
  }
  free(order), free(face), free(parent);
  return n;
}

/* The invariants of an atlas at res texels a side with pad texels of
 * padding: u-v in [0,1], no triangle turned clockwise, and every texel a
 * chart's triangle's bounding box touches at least pad + 1 texels (in x or
 * y) from any texel of another chart. Returns the charts. With tile, only
 * the faces f with tile[f] == k, their u moved back by k (UDIM tile k). */
static int32_t check_atlas_part(const tk_mesh *m, const int32_t *tile, int32_t k_tile, int32_t res, int pad) {
  int32_t *chart = malloc(sizeof(int32_t) * (size_t)m->num_faces), *own = malloc(sizeof(int32_t) * (size_t)res * res);
  const int32_t n = charts_of(m, chart);
  for (size_t i = 0; i < (size_t)res * res; i++) own[i] = -1;
  int outside = 0, flips = 0, clash = 0;
  for (int32_t f = 0; f < m->num_faces; f++) {
    const int32_t c0 = m->face_start[f];
    if (tile && tile[f] != k_tile) continue;
    double t[6];
    for (int j = 0; j < 6; j++) t[j] = m->corner_uv[2 * c0 + j] - (j % 2 ? 0 : (double)k_tile);
    double lo[2] = {1e9, 1e9}, hi[2] = {-1e9, -1e9};
    for (int k = 0; k < 3; k++)
      for (int j = 0; j < 2; j++) {
        const double x = t[2 * k + j];
        outside += !(x >= 0 && x <= 1);
        lo[j] = fmin(lo[j], x), hi[j] = fmax(hi[j], x);
      }
    const float *p0 = m->positions + 3 * m->corner_vertex[c0], *p1 = m->positions + 3 * m->corner_vertex[c0 + 1],
                *p2 = m->positions + 3 * m->corner_vertex[c0 + 2];
    double e[3];
    e[0] = (p1[1] - p0[1]) * (p2[2] - p0[2]) - (p1[2] - p0[2]) * (p2[1] - p0[1]);
    e[1] = (p1[2] - p0[2]) * (p2[0] - p0[0]) - (p1[0] - p0[0]) * (p2[2] - p0[2]);
    e[2] = (p1[0] - p0[0]) * (p2[1] - p0[1]) - (p1[1] - p0[1]) * (p2[0] - p0[0]);
    const double a2 = (t[2] - t[0]) * (t[5] - t[1]) - (t[4] - t[0]) * (t[3] - t[1]);
    if (e[0] * e[0] + e[1] * e[1] + e[2] * e[2] > 1e-12 && !(a2 > 0)) flips++;
    const int32_t x0 = (int32_t)fmax(0, floor(lo[0] * res)), x1 = (int32_t)fmin(res - 1, floor(hi[0] * res));
    const int32_t y0 = (int32_t)fmax(0, floor(lo[1] * res)), y1 = (int32_t)fmin(res - 1, floor(hi[1] * res));
    for (int32_t y = y0; y <= y1; y++)
      for (int32_t x = x0; x <= x1; x++) own[(size_t)y * res + x] = own[(size_t)y * res + x] == -1 || own[(size_t)y * res + x] == chart[f] ? chart[f] : -2;
  }
  for (int32_t y = 0; y < res; y++)
    for (int32_t x = 0; x < res; x++) {
      const int32_t a = own[(size_t)y * res + x];
      if (a == -1) continue;
      for (int32_t dy = -pad; dy <= pad; dy++)
        for (int32_t dx = -pad; dx <= pad; dx++) {
          const int32_t xx = x + dx, yy = y + dy;
          if (xx < 0 || yy < 0 || xx >= res || yy >= res) continue;
          const int32_t b = own[(size_t)yy * res + xx];
          clash += a == -2 || (b != -1 && b != a);
        }
    }
  CHECK_INT(outside, 0);
  CHECK_INT(flips, 0);
  CHECK_INT(clash, 0);
  free(chart), free(own);
  return n;
}

static int32_t check_atlas(const tk_mesh *m, int32_t res, int pad) { return check_atlas_part(m, NULL, 0, res, pad); }

/* The cube: six flat charts, none stretched (Sander's L2 and max both 1),
 * each a square of the same size (one texel density). */
TEST(atlas_cube_six_flat_charts) {
  tk_mesh m = cube();
  tk_uv_atlas_opts o;
  tk_uv_atlas_opts_init(&o);
  o.resolution = 256, o.padding = 4;
  tk_uv_atlas_info info;
  CHECK_OK(tk_uv_atlas(NULL, &m, &o, &info));
  CHECK_INT(info.charts, 6);
  CHECK_INT(check_atlas(&m, 256, 4), 6);
  tk_uv_metrics me;
  CHECK_OK(tk_uv_measure(NULL, &m, 256, &me));
  CHECK_INT(me.charts, 6);
  CHECK_NEAR(me.l2_stretch, 1, 1e-5);
  CHECK_NEAR(me.max_stretch, 1, 1e-5);
  CHECK_INT(me.flips, 0);
  CHECK_INT((int)me.overlaps, 0);
  for (int32_t f = 0; f < m.num_faces; f++) { /* each triangle: a right isosceles one, legs = the cube's side */
    const float *t = m.corner_uv + 6 * f;
    const double a = fabs((t[2] - t[0]) * (t[5] - t[1]) - (t[4] - t[0]) * (t[3] - t[1])) / 2;
    CHECK_NEAR(a, 0.5 * info.texel_density * info.texel_density / (256.0 * 256.0), 1e-6);
  }
  tk_mesh_free(NULL, &m);
}

/* A curved genus-one surface: the invariants at two paddings, stretch
 * bounded, metrics that agree with the test's own count of charts. */
TEST(atlas_torus_invariants) {
  tk_mesh m = torus(48, 24);
  tk_uv_atlas_opts o;
  tk_uv_atlas_opts_init(&o);
  o.resolution = 512;
  for (int pad = 1; pad <= 3; pad += 2) {
    o.padding = pad;
    tk_uv_atlas_info info;
    CHECK_OK(tk_uv_atlas(NULL, &m, &o, &info));
    const int32_t n = check_atlas(&m, 512, pad);
    CHECK_INT(n, info.charts);
    tk_uv_metrics me;
    CHECK_OK(tk_uv_measure(NULL, &m, 512, &me));
    CHECK_INT(me.charts, n);
    CHECK_INT((int)me.overlaps, 0);
    CHECK_INT(me.flips, 0);
    CHECK(me.l2_stretch >= 1 && me.l2_stretch <= 1.02);
    CHECK(me.utilization > 0.3);
  }
  /* a narrower normal cone: more charts */
  tk_uv_atlas_info wide, narrow;
  CHECK_OK(tk_uv_atlas(NULL, &m, &o, &wide));
  o.cone_angle = 20;
  CHECK_OK(tk_uv_atlas(NULL, &m, &o, &narrow));
  CHECK(narrow.charts > wide.charts);
  check_atlas(&m, 512, o.padding);
  tk_mesh_free(NULL, &m);
}

/* The same bytes on 1, 2 and 3 threads and on a second run. */
TEST(atlas_same_bytes_on_any_thread_count) {
  float *first = NULL;
  for (int threads = 1; threads <= 4; threads++) {
    tk_ctx ctx = {0};
    ctx.size = sizeof ctx, ctx.threads = threads == 4 ? 1 : threads;
    tk_mesh m = torus(96, 48);
    CHECK_OK(tk_uv_atlas(&ctx, &m, NULL, NULL));
    if (!first) {
      first = malloc(sizeof(float) * 2 * (size_t)m.num_corners);
      memcpy(first, m.corner_uv, sizeof(float) * 2 * (size_t)m.num_corners);
    } else {
      CHECK(memcmp(first, m.corner_uv, sizeof(float) * 2 * (size_t)m.num_corners) == 0);
    }
    tk_mesh_free(NULL, &m);
  }
  free(first);
}

/* Degenerate input: a face of no area (collinear), a face naming a vertex
 * twice, a duplicated face, three faces on one edge, an isolated vertex:
 * an atlas all the same, every corner inside, nothing flipped or
 * overlapping. NaN is refused naming the vertex; bad options name the
 * option. */
TEST(atlas_degenerate_input) {
  tk_mesh m = mesh_alloc(8, 7, 3);
  const float P[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {2, 0, 0}, {0.5f, 0.5f, 1}, {9, 9, 9}, {0.5f, 0, 0}};
  memcpy(m.positions, P, sizeof P);
  const int32_t F[7][3] = {{0, 1, 2}, {0, 2, 3}, {0, 7, 1}, {1, 4, 4}, {0, 2, 3}, {0, 2, 5}, {1, 2, 5}};
  memcpy(m.corner_vertex, F, sizeof F); /* 0 7 1 collinear; 1 4 4; 0 2 3 twice; edge 0-2 in three faces; 6 unused */
  tk_uv_atlas_opts o;
  tk_uv_atlas_opts_init(&o);
  o.resolution = 128;
  CHECK_OK(tk_uv_atlas(NULL, &m, &o, NULL));
  check_atlas(&m, 128, 2);
  tk_uv_metrics me;
  CHECK_OK(tk_uv_measure(NULL, &m, 128, &me));
  CHECK_INT((int)me.overlaps, 0);
  CHECK_INT(me.flips, 0);
  CHECK_INT(me.outside, 0);
  tk_test_log log = {{0}, 0, 0};
  tk_ctx ctx = tk_test_ctx(&log);
  o.cone_angle = 95;
  CHECK_STATUS(tk_uv_atlas(&ctx, &m, &o, NULL), TK_ERR_INVALID_ARG);
  CHECK(strstr(log.text, "opts.cone_angle 95") != NULL);
  o.cone_angle = 0, o.max_stretch = 0.5;
  CHECK_STATUS(tk_uv_atlas(&ctx, &m, &o, NULL), TK_ERR_INVALID_ARG);
  CHECK(strstr(log.text, "opts.max_stretch") != NULL);
  o.max_stretch = 0;
  m.positions[3 * 5 + 2] = NAN;
  CHECK_STATUS(tk_uv_atlas(&ctx, &m, &o, NULL), TK_ERR_INVALID_ARG);
  CHECK(strstr(log.text, "vertex 5") != NULL);
  tk_mesh_free(NULL, &m);
}

/* keep_seams: a flat square whose two triangles have u-v apart is one
 * chart by default, two when its seams are kept. */
TEST(atlas_keep_seams) {
  tk_mesh m = mesh_alloc(4, 2, 3);
  const float P[4][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  memcpy(m.positions, P, sizeof P);
  const int32_t F[2][3] = {{0, 1, 2}, {0, 2, 3}};
  memcpy(m.corner_vertex, F, sizeof F);
  m.corner_uv = tk_calloc(NULL, 12, sizeof(float));
  for (int k = 0; k < 6; k++) m.corner_uv[6 + k] = 0.5f; /* the second triangle elsewhere */
  tk_uv_atlas_opts o;
  tk_uv_atlas_opts_init(&o);
  o.resolution = 64, o.keep_seams = 1;
  tk_uv_atlas_info info;
  CHECK_OK(tk_uv_atlas(NULL, &m, &o, &info));
  CHECK_INT(info.charts, 2);
  CHECK_INT(check_atlas(&m, 64, 2), 2);
  o.keep_seams = 0;
  CHECK_OK(tk_uv_atlas(NULL, &m, &o, &info));
  CHECK_INT(info.charts, 1);
  tk_mesh_free(NULL, &m);
}

/* The layout picture: v up (the image's bottom row is v = 0), chart
 * interiors grey (green for no stretch with fill_stretch), outlines white,
 * the rest dark, texels two charts cover magenta. */
TEST(layout_picture) {
  tk_mesh m = mesh_alloc(6, 2, 3);
  const float P[6][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {0, 1, 1}};
  memcpy(m.positions, P, sizeof P);
  const int32_t F[2][3] = {{0, 1, 2}, {3, 4, 5}};
  memcpy(m.corner_vertex, F, sizeof F);
  m.corner_uv = tk_calloc(NULL, 12, sizeof(float));
  const float T[6][2] = {{0.1f, 0.1f}, {0.6f, 0.1f}, {0.1f, 0.6f}, {0.3f, 0.3f}, {0.8f, 0.3f}, {0.3f, 0.8f}};
  memcpy(m.corner_uv, T, sizeof T); /* two charts, the second over the first's hypotenuse */
  tk_image im;
  for (int fill = 0; fill <= 1; fill++) {
    CHECK_OK(tk_uv_layout(NULL, &m, 100, fill, &im));
    CHECK_INT(im.width, 100);
    CHECK_INT(im.channels, 3);
    const uint8_t *px = im.data;
#define PX(i, j) (px + 3 * ((size_t)(99 - (j)) * 100 + (i))) /* texel i, j counted from v = 0 */
    CHECK(PX(95, 95)[0] == 32);                                   /* background */
    CHECK(PX(15, 15)[1] == (fill ? 200 : 150) && PX(15, 15)[0] == (fill ? 60 : 150)); /* inside chart 1 only */
    CHECK(PX(15, 80)[0] == 32);                                   /* above chart 1: v up */
    CHECK(PX(34, 32)[0] == 255 && PX(34, 32)[1] == 0);            /* both charts: magenta */
    CHECK(PX(30, 10)[0] == 255 && PX(30, 10)[1] == 255 && PX(30, 10)[2] == 255); /* chart 1's lower edge */
#undef PX
    tk_image_free(NULL, &im);
  }
  tk_mesh_free(NULL, &m);
}

/* The meshes of ../shared/data/mesh (OFF: OpenMesh) and the odd OBJ files of
 * ../shared/data/obj: every one the reader takes gets an atlas that keeps
 * the invariants, with L2 stretch at most 1.02. */
static void check_file_atlas(const char *path, int must_read) {
  tk_mesh m;
  if (tk_mesh_read(NULL, path, NULL, &m) != TK_OK) {
    CHECK(!must_read);
    return;
  }
  if (m.num_faces == 0) return tk_mesh_free(NULL, &m);
  tk_uv_atlas_opts o;
  tk_uv_atlas_opts_init(&o);
  tk_uv_atlas_info info;
  CHECK_OK(tk_uv_atlas(NULL, &m, &o, &info));
  CHECK_INT(check_atlas(&m, 1024, 2), info.charts);
  tk_uv_metrics me;
  CHECK_OK(tk_uv_measure(NULL, &m, 1024, &me));
  CHECK_INT((int)me.overlaps, 0);
  CHECK_INT(me.flips, 0);
  CHECK(me.l2_stretch <= 1.02);
  fprintf(stderr, "  %s: %d faces, %d charts, %.1f%% at 1024^2, L2 %.4f\n", path, m.num_faces, me.charts,
          100 * me.utilization, me.l2_stretch);
  tk_mesh_free(NULL, &m);
}

static const char *shared_dir(void) {
  const char *d = getenv("TK_SHARED_DATA");
  return d && *d ? d : "../shared/data";
}

TEST(atlas_shared_meshes) {
  SKIP_UNLESS(tk_io_has_openmesh(), "OFF files are read through OpenMesh");
  static const char *const names[] = {"fandisk", "turbine", "bunny00", "knot", "rotor"};
  for (size_t i = 0; i < sizeof names / sizeof *names; i++) {
    char path[1024];
    snprintf(path, sizeof path, "%s/mesh/%s.off", shared_dir(), names[i]);
    check_file_atlas(path, 1);
  }
}

TEST(atlas_odd_obj_files) {
  static const char *const names[] = {"box_UTF16BE", "box_longline", "concave_polygon", "empty_mat",
                                      "number_formats", "space_in_material_name", "spider"};
  for (size_t i = 0; i < sizeof names / sizeof *names; i++) {
    char path[1024];
    snprintf(path, sizeof path, "%s/obj/%s.obj", shared_dir(), names[i]);
    check_file_atlas(path, 0);
  }
}

/* texel_density: the scale is the one asked for (a cube side of 1 is 20
 * texels) and the atlas as large as it needs, square, the invariants kept. */
TEST(atlas_texel_density) {
  tk_mesh m = cube();
  tk_uv_atlas_opts o;
  tk_uv_atlas_opts_init(&o);
  o.texel_density = 20, o.padding = 3;
  tk_uv_atlas_info info;
  CHECK_OK(tk_uv_atlas(NULL, &m, &o, &info));
  CHECK_NEAR(info.texel_density, 20, 0);
  CHECK_INT(info.width, info.height);
  CHECK(info.width >= 6 * 20 * 20 / info.width); /* six 20 x 20 squares fit */
  CHECK_INT(check_atlas(&m, info.width, 3), 6);
  for (int32_t f = 0; f < m.num_faces; f++) { /* a leg of every triangle: 20 texels */
    const float *t = m.corner_uv + 6 * f;
    const double a = fabs((t[2] - t[0]) * (t[5] - t[1]) - (t[4] - t[0]) * (t[3] - t[1])) / 2;
    CHECK_NEAR(a * info.width * info.width, 0.5 * 20 * 20, 1e-3);
  }
  tk_mesh_free(NULL, &m);
}

/* Several atlases: at a texel density whose charts do not fit one
 * resolution^2 atlas, with max_atlases they go to further ones as UDIM
 * tiles (atlas k at u + k): every face inside one tile, each tile an atlas
 * with the invariants (no clash within the padding, no flips), the density
 * the one asked for; too few atlases, or a chart larger than an atlas, is
 * refused naming the option. */
TEST(atlas_several_atlases) {
  tk_mesh m = torus(48, 24);
  tk_uv_atlas_opts o;
  tk_uv_atlas_opts_init(&o);
  o.resolution = 128, o.padding = 2, o.texel_density = 25, o.max_atlases = 12;
  o.cone_angle = 20; /* small charts */
  tk_uv_atlas_info info;
  CHECK_OK(tk_uv_atlas(NULL, &m, &o, &info));
  fprintf(stderr, "  %d charts in %d atlases\n", (int)info.charts, (int)info.atlases);
  CHECK(info.atlases >= 3 && info.atlases <= 12);
  CHECK_INT(info.width, 128);
  int32_t *tile = malloc(sizeof(int32_t) * (size_t)m.num_faces), per[12] = {0};
  for (int32_t f = 0; f < m.num_faces; f++) {
    const float *t = m.corner_uv + 6 * f;
    const double cu = (t[0] + t[2] + t[4]) / 3;
    tile[f] = (int32_t)floor(cu);
    CHECK(tile[f] >= 0 && tile[f] < info.atlases);
    for (int k = 0; k < 3; k++) CHECK(t[2 * k] >= tile[f] && t[2 * k] <= tile[f] + 1 && t[2 * k + 1] >= 0 && t[2 * k + 1] <= 1);
    if (tile[f] >= 0 && tile[f] < 12) per[tile[f]]++;
  }
  for (int32_t k = 0; k < info.atlases; k++) {
    CHECK(per[k] > 0);
    check_atlas_part(&m, tile, k, 128, 2);
  }
  free(tile);
  o.max_atlases = info.atlases - 1; /* one too few */
  CHECK_STATUS(tk_uv_atlas(NULL, &m, &o, &info), TK_ERR_TOO_LARGE);
  o.max_atlases = 12, o.texel_density = 2000; /* a chart larger than an atlas */
  CHECK_STATUS(tk_uv_atlas(NULL, &m, &o, &info), TK_ERR_TOO_LARGE);
  o.max_atlases = 101;
  CHECK_STATUS(tk_uv_atlas(NULL, &m, &o, &info), TK_ERR_INVALID_ARG);
  tk_mesh_free(NULL, &m);
}

/* Chart borders smoothed: after the atlas, hardly a face of a curved surface
 * has two of its edges on one other chart (a notch of the border). */
TEST(atlas_borders_smoothed) {
  tk_mesh m = torus(96, 48);
  CHECK_OK(tk_uv_atlas(NULL, &m, NULL, NULL));
  int32_t *chart = malloc(sizeof(int32_t) * (size_t)m.num_faces);
  charts_of(&m, chart);
  tk_adjacency adj;
  CHECK_OK(tk_mesh_adjacency(NULL, &m, 180, &adj));
  int notches = 0;
  for (int32_t f = 0; f < m.num_faces; f++) {
    int32_t other[3], n = 0, notch = 0;
    for (int32_t c = 3 * f; c < 3 * f + 3; c++)
      if (adj.edge_face[c] >= 0 && chart[adj.edge_face[c]] != chart[f]) other[n++] = chart[adj.edge_face[c]];
    for (int i = 0; i < n; i++)
      for (int j = i + 1; j < n; j++) notch |= other[i] == other[j];
    notches += notch;
  }
  fprintf(stderr, "  %d notches in %d faces\n", notches, m.num_faces);
  CHECK(notches * 200 < m.num_faces);
  tk_adjacency_free(NULL, &adj);
  free(chart);
  tk_mesh_free(NULL, &m);
}

/* Sizes are checked before allocating: an atlas or a measuring grid over
 * the ctx's pixel limit is refused with a message. */
TEST(atlas_size_limits) {
  tk_test_log log = {{0}, 0, 0};
  tk_ctx ctx = tk_test_ctx(&log);
  ctx.max_pixels = 1000;
  tk_mesh m = cube();
  tk_uv_atlas_opts o;
  tk_uv_atlas_opts_init(&o);
  o.resolution = 64; /* 4096 texels */
  CHECK_STATUS(tk_uv_atlas(&ctx, &m, &o, NULL), TK_ERR_TOO_LARGE);
  CHECK(strstr(log.text, "uv: the atlas") != NULL);
  o.resolution = 16;
  CHECK_OK(tk_uv_atlas(&ctx, &m, &o, NULL));
  tk_uv_metrics me;
  CHECK_STATUS(tk_uv_measure(&ctx, &m, 64, &me), TK_ERR_TOO_LARGE);
  CHECK(strstr(log.text, "uv: measuring") != NULL);
  CHECK_OK(tk_uv_measure(&ctx, &m, 16, &me));
  tk_mesh_free(NULL, &m);
}

TEST_MAIN()
