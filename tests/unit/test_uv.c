/* u-v projections (lib/uv): the texgen planes exactly, eye space, a box
 * projection's six flat unstretched charts, the cylinder's and sphere's
 * seams unwrapped per face. */
#include "tk_test.h"

#include "texkit/texkit.h"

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

TEST_MAIN()
