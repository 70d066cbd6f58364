/* Meshes: triangulation, the OBJ and MTL readers, the OBJ writer, the
 * half-edge adjacency (against OpenMesh's), vertex normals. */
#define _XOPEN_SOURCE 700
#include "openmesh_bridge.h"
#include "texkit/texkit.h"
#include "tk_test.h"

#include <dirent.h>
#include <stdint.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

static const char *tmp_dir(void) {
  const char *t = getenv("TK_TEST_TMP");
  return t && *t ? t : "/tmp";
}

static char *tmp_path(const char *name) {
  static char buf[8][1024];
  static int k;
  char *p = buf[k++ % 8];
  snprintf(p, 1024, "%s/mesh-%d-%s", tmp_dir(), (int)getpid(), name);
  return p;
}

static tk_status read_obj_text(const char *name, const char *text, tk_mesh *m, int triangulate,
                               tk_test_log *log) {
  const char *p = tmp_path(name);
  tk_test_write(p, text, strlen(text));
  tk_ctx c = tk_test_ctx(log);
  tk_mesh_read_opts o;
  tk_mesh_read_opts_init(&o);
  o.keep_polygons = !triangulate;
  tk_status s = tk_mesh_read(&c, p, &o, m);
  unlink(p);
  return s;
}

/* Signed area of triangle f in the xy plane. */
static double tri_area_xy(const tk_mesh *m, int f) {
  const float *a = &m->positions[3 * m->corner_vertex[3 * f]];
  const float *b = &m->positions[3 * m->corner_vertex[3 * f + 1]];
  const float *c = &m->positions[3 * m->corner_vertex[3 * f + 2]];
  return 0.5 * ((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]));
}

TEST(triangulate_concave) {
  /* an arrow-shaped concave hexagon in z=0, counter-clockwise; a fan from
   * corner 0 would put a triangle outside it */
  static const char obj[] =
      "v 0 0 0\nv 4 0 0\nv 4 4 0\nv 2 1 0\nv 0 4 0\nv 1 2 0\n"
      "f 1 2 3 4 5 6\n";
  tk_test_log log = {0};
  tk_mesh m;
  CHECK_OK(read_obj_text("arrow.obj", obj, &m, 1, &log));
  CHECK_INT(m.num_faces, 4);
  CHECK_INT(m.num_polygons, 1);
  double total = 0;
  for (int f = 0; f < m.num_faces; f++) {
    double a = tri_area_xy(&m, f);
    CHECK(a > 0); /* every triangle keeps the polygon's orientation */
    total += a;
    CHECK_INT(m.face_polygon[f], 0);
  }
  /* shoelace area of the hexagon: 8 */
  CHECK_NEAR(total, 8.0, 1e-9);
  tk_mesh_free(NULL, &m);
}

TEST(triangulate_keeps_attributes) {
  static const char obj[] =
      "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
      "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\n"
      "f 1/1/1 2/2/1 3/3/1 4/4/1\n";
  tk_test_log log = {0};
  tk_mesh m;
  CHECK_OK(read_obj_text("quad.obj", obj, &m, 1, &log));
  CHECK_INT(m.num_faces, 2);
  CHECK(m.corner_uv && m.corner_normal);
  for (int c = 0; c < m.num_corners; c++) {
    const float *p = &m.positions[3 * m.corner_vertex[c]];
    CHECK(m.corner_uv[2 * c] == p[0] && m.corner_uv[2 * c + 1] == p[1]); /* uv follows its corner */
    CHECK(m.corner_normal[3 * c + 2] == 1.0f);
  }
  tk_mesh_free(NULL, &m);
}

TEST(obj_index_forms) {
  /* v, v/vt, v//vn, v/vt/vn and negative indices, CRLF, continuation */
  static const char obj[] =
      "# comment\r\nv 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\nv 1 1 0 # trailing comment\r\n"
      "vt 0.5 0.25\r\nvn 0 0 1\r\n"
      "f 1 2 3\r\n"
      "f 2/1 4/1 3/1\r\n"
      "f 1//1 2//1 \\\r\n 3//1\r\n"
      "f -4/-1/-1 -3/-1/-1 -2/-1/-1\r\n"
      "l 1 2\r\np 3\r\ng group\r\ns off\r\no object\r\n";
  tk_test_log log = {0};
  tk_mesh m;
  CHECK_OK(read_obj_text("forms.obj", obj, &m, 0, &log));
  CHECK_INT(m.num_vertices, 4);
  CHECK_INT(m.num_faces, 4);
  CHECK_INT(m.corner_vertex[3], 1);
  CHECK_INT(m.corner_vertex[4], 3);
  CHECK_INT(m.corner_vertex[8], 2); /* the joined line's third corner */
  CHECK_INT(m.corner_vertex[9], 0); /* -4 of 4 */
  CHECK(m.corner_uv && m.corner_uv[2 * 3] == 0.5f && m.corner_uv[2 * 3 + 1] == 0.25f);
  CHECK(m.corner_uv[0] == 0.0f); /* corners without vt get (0,0) */
  CHECK(m.corner_normal && m.corner_normal[3 * 6 + 2] == 1.0f);
  CHECK(m.face_material == NULL && m.num_materials == 0);
  tk_mesh_free(NULL, &m);
}

TEST(obj_bad_index) {
  tk_test_log log = {0};
  tk_mesh m;
  CHECK_STATUS(read_obj_text("bad.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n", &m, 1, &log),
               TK_ERR_BAD_FILE);
  CHECK(strstr(log.text, "bad.obj:4: vertex index 7 out of range (3 defined)") != NULL);
  CHECK(m.positions == NULL && m.num_faces == 0);
  log = (tk_test_log){0};
  CHECK_STATUS(read_obj_text("bad2.obj", "v 0 0 x\n", &m, 1, &log), TK_ERR_BAD_FILE);
  CHECK(strstr(log.text, "bad2.obj:1: 'x' is not a number") != NULL);
  log = (tk_test_log){0};
  CHECK_STATUS(read_obj_text("bad3.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/a 2 3\n", &m, 1, &log),
               TK_ERR_BAD_FILE);
  log = (tk_test_log){0};
  CHECK_STATUS(read_obj_text("empty.obj", "", &m, 1, &log), TK_ERR_BAD_FILE);
  CHECK(strstr(log.text, "empty") != NULL);
  log = (tk_test_log){0};
  CHECK_STATUS(read_obj_text("text.obj", "hello world\nthis is not a mesh\n", &m, 1, &log),
               TK_ERR_BAD_FILE);
  CHECK(strstr(log.text, "not an OBJ file") != NULL);
  log = (tk_test_log){0};
  CHECK_STATUS(read_obj_text("mesh.xyz", "v 0 0 0\n", &m, 1, &log), TK_ERR_UNSUPPORTED);
  CHECK_STATUS(tk_mesh_read(NULL, "/nonexistent/file.obj", NULL, &m), TK_ERR_NOT_FOUND);
}

TEST(obj_utf16) {
  /* UTF-16LE with a BOM, as some Windows exporters write */
  static const char ascii[] = "v 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\nf 1 2 3\r\n";
  char buf[256];
  size_t n = 0;
  buf[n++] = (char)0xff;
  buf[n++] = (char)0xfe;
  for (const char *p = ascii; *p; p++) {
    buf[n++] = *p;
    buf[n++] = 0;
  }
  const char *path = tmp_path("utf16.obj");
  tk_test_write(path, buf, n);
  tk_mesh m;
  CHECK_OK(tk_mesh_read(NULL, path, NULL, &m));
  CHECK_INT(m.num_vertices, 3);
  CHECK_INT(m.num_faces, 1);
  CHECK(m.positions[3] == 1.0f);
  tk_mesh_free(NULL, &m);
  unlink(path);
}

TEST(mtl_materials) {
  const char *mtl = tmp_path("mats.mtl");
  static const char mtl_text[] =
      "Kd 1 1 1\n" /* before any newmtl: ignored with a warning */
      "newmtl Hard Shiny Plastic\n"
      "Ka 0.1 0.2 0.3\nKd 0.5\nKs 1 1 1\nNs 96\nd 0.5\nillum 2\n"
      "map_Kd -o 0.5 0.5 -s 2 2 1 -clamp on tex\\diffuse map.png\n"
      "map_Bump -bm 0.25 bump.png\n"
      "refl -type sphere /abs/env.hdr\n"
      "newmtl \n"
      "Tr 0.25\nmap_Kd ./plain.jpg\n";
  tk_test_write(mtl, mtl_text, strlen(mtl_text));
  char obj[512];
  snprintf(obj, sizeof obj,
           "mtllib %s\nv 0 0 0\nv 1 0 0\nv 0 1 0\n"
           "f 1 2 3\nusemtl Hard Shiny Plastic\nf 1 2 3\nusemtl \nf 1 2 3\nusemtl missing\nf 3 2 1\n",
           strrchr(mtl, '/') + 1);
  tk_test_log log = {0};
  tk_mesh m;
  CHECK_OK(read_obj_text("mats.obj", obj, &m, 1, &log));
  CHECK_INT(m.num_materials, 3); /* two defined, one placeholder */
  CHECK(m.face_material != NULL);
  CHECK_INT(m.face_material[0], -1);
  CHECK_INT(m.face_material[1], 0);
  CHECK_INT(m.face_material[2], 1);
  CHECK_INT(m.face_material[3], 2);
  const tk_material *a = &m.materials[0], *b = &m.materials[1];
  CHECK(!strcmp(a->name, "Hard Shiny Plastic"));
  CHECK(a->ambient[2] == 0.3f && a->diffuse[0] == 0.5f && a->diffuse[2] == 0.5f);
  CHECK(a->shininess == 96.0f && a->opacity == 0.5f && a->illum == 2);
  CHECK(a->map_diffuse && strstr(a->map_diffuse, "/tex/diffuse map.png"));
  CHECK(a->bump_scale == 0.25f && a->map_bump && strstr(a->map_bump, "bump.png"));
  CHECK(a->map_reflection && !strcmp(a->map_reflection, "/abs/env.hdr"));
  CHECK(!strcmp(b->name, ""));
  CHECK_NEAR(b->opacity, 0.75, 1e-7);
  CHECK(b->map_diffuse && strstr(b->map_diffuse, "/plain.jpg") && !strstr(b->map_diffuse, "./"));
  CHECK(!strcmp(m.materials[2].name, "missing") && m.materials[2].diffuse[0] == 0.8f);
  CHECK(strstr(log.text, "'missing' is not defined") != NULL);
  CHECK(strstr(log.text, "before the first newmtl") != NULL);
  CHECK(m.mtllib && strstr(m.mtllib, "mats.mtl"));
  tk_mesh_free(NULL, &m);
  unlink(mtl);
}

TEST(obj_missing_mtl) {
  tk_test_log log = {0};
  tk_mesh m;
  CHECK_OK(read_obj_text("nomtl.obj", "mtllib nowhere.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl x\nf 1 2 3\n",
                         &m, 1, &log));
  CHECK(strstr(log.text, "nowhere.mtl cannot be read") != NULL);
  CHECK_INT(m.num_materials, 1);
  tk_mesh_free(NULL, &m);
}

/* Reads the OBJ at path with OpenMesh's reader (not ours) and checks it
 * holds mesh a: the same positions bit for bit, the same faces (OpenMesh
 * may start a face at another corner) with the same u-v at each corner.
 * Returns 0 when OpenMesh changed the mesh's vertices (it gives faces it
 * refuses vertices of their own), so that the faces cannot be compared. */
static int check_with_openmesh(const tk_mesh *a, const char *path) {
  tk_mesh om;
  tk_test_log log = {0};
  tk_ctx c = tk_test_ctx(&log);
  CHECK_OK(tk__openmesh_read_obj(&c, path, &om));
  if (om.num_vertices < a->num_vertices) {
    CHECK_INT(om.num_vertices, a->num_vertices);
    tk_mesh_free(NULL, &om);
    return 0;
  }
  CHECK(!memcmp(om.positions, a->positions, sizeof(float) * 3 * (size_t)a->num_vertices));
  int compared = om.num_vertices == a->num_vertices;
  if (compared) {
    CHECK_INT(om.num_faces, a->num_faces);
    CHECK_INT(om.num_corners, a->num_corners);
    CHECK((om.corner_uv != NULL) == (a->corner_uv != NULL));
  }
  int bad = 0;
  for (int f = 0; compared && f < a->num_faces && f < om.num_faces; f++) {
    const int32_t s0 = a->face_start[f], n = a->face_start[f + 1] - s0, t0 = om.face_start[f];
    if (om.face_start[f + 1] - t0 != n) {
      bad++;
      continue;
    }
    int r = 0; /* the rotation that puts a's first corner first */
    while (r < n && om.corner_vertex[t0 + r] != a->corner_vertex[s0]) r++;
    for (int k = 0; k < n; k++) {
      const int32_t ca = s0 + k, cb = t0 + (r + k) % n;
      bad += r == n || om.corner_vertex[cb] != a->corner_vertex[ca];
      if (a->corner_uv && om.corner_uv)
        bad += om.corner_uv[2 * cb] != a->corner_uv[2 * ca] || om.corner_uv[2 * cb + 1] != a->corner_uv[2 * ca + 1];
    }
  }
  CHECK_INT(bad, 0);
  tk_mesh_free(NULL, &om);
  return compared;
}

TEST(obj_write_round_trip) {
  /* per-corner u-v seams and normals survive a write and a read */
  static const char obj[] =
      "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0.5 0.5 1\n"
      "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvt 0.5 0.5\nvt 0.25 0.75\n"
      "vn 0 0 -1\nvn 0 0.7071 0.7071\n"
      "f 1/1/1 4/4/1 3/3/1 2/2/1\n"
      "f 1/1/2 2/2/2 5/5/2\nf 2/2/2 3/3/2 5/6/2\nf 3/3/2 4/4/2 5/5/2\nf 4/4/2 1/1/2 5/5/2\n";
  tk_test_log log = {0};
  tk_mesh a, b;
  CHECK_OK(read_obj_text("pyr.obj", obj, &a, 1, &log));
  const char *out = tmp_path("pyr_out.obj");
  { /* out of memory for the shared u-v tables: that status, nothing written */
    tk_ctx small = tk_test_ctx(&log);
    small.max_bytes = 40; /* the 17-entry tables need 68 bytes */
    unlink(out);
    CHECK_STATUS(tk_mesh_write_obj(&small, out, &a), TK_ERR_NO_MEMORY);
    CHECK(access(out, F_OK) != 0);
  }
  CHECK_OK(tk_mesh_write_obj(NULL, out, &a));
  tk_mesh_read_opts o;
  tk_mesh_read_opts_init(&o);
  o.keep_polygons = 1;
  CHECK_OK(tk_mesh_read(NULL, out, &o, &b));
  CHECK_INT(b.num_vertices, a.num_vertices);
  CHECK_INT(b.num_faces, a.num_faces);
  CHECK_INT(b.num_corners, a.num_corners);
  CHECK(b.corner_uv && b.corner_normal);
  if (b.num_corners == a.num_corners) {
    CHECK(!memcmp(a.corner_vertex, b.corner_vertex, sizeof(int32_t) * (size_t)a.num_corners));
    CHECK(!memcmp(a.corner_uv, b.corner_uv, sizeof(float) * 2 * (size_t)a.num_corners));
    CHECK(!memcmp(a.corner_normal, b.corner_normal, sizeof(float) * 3 * (size_t)a.num_corners));
    CHECK(!memcmp(a.positions, b.positions, sizeof(float) * 3 * (size_t)a.num_vertices));
  }
  /* shared values are written once: 6 distinct vt, 2 distinct vn */
  FILE *f = fopen(out, "r");
  char line[256];
  int vt = 0, vn = 0;
  while (f && fgets(line, sizeof line, f)) {
    vt += !strncmp(line, "vt ", 3);
    vn += !strncmp(line, "vn ", 3);
  }
  if (f) fclose(f);
  CHECK_INT(vt, 6);
  CHECK_INT(vn, 2);
  if (tk_io_has_openmesh()) CHECK(check_with_openmesh(&a, out)); /* and a reader not ours agrees */
  tk_mesh_free(NULL, &a);
  tk_mesh_free(NULL, &b);
  unlink(out);
}

TEST(obj_write_keeps_old_file_on_failure) {
  /* an invalid mesh is refused before anything is written; the old file stays */
  const char *out = tmp_path("keep.obj");
  tk_test_write(out, "old\n", 4);
  tk_mesh bad = {0};
  int32_t fs[2] = {0, 3}, cv[3] = {0, 1, 9};
  float pos[9] = {0};
  bad.num_vertices = 3;
  bad.positions = pos;
  bad.num_faces = 1;
  bad.face_start = fs;
  bad.num_corners = 3;
  bad.corner_vertex = cv;
  tk_test_log log = {0};
  tk_ctx c = tk_test_ctx(&log);
  CHECK_STATUS(tk_mesh_write_obj(&c, out, &bad), TK_ERR_INVALID_ARG);
  FILE *f = fopen(out, "r");
  char buf[8] = {0};
  if (f) {
    CHECK(fgets(buf, sizeof buf, f) != NULL);
    fclose(f);
  }
  CHECK(!strcmp(buf, "old\n"));
  /* a folder that does not exist: a clear status, nothing created */
  CHECK_STATUS(tk_mesh_write_obj(&c, "/nonexistent-dir/x.obj", &bad), TK_ERR_INVALID_ARG);
  cv[2] = 2;
  CHECK_STATUS(tk_mesh_write_obj(&c, "/nonexistent-dir/x.obj", &bad), TK_ERR_NOT_FOUND);
  CHECK(strstr(log.text, "/nonexistent-dir/x.obj") != NULL);
  unlink(out);
}

TEST(obj_write_materials_follow) {
  /* a copy written to another folder gets its MTL, and its texture paths
   * still reach the same files */
  char dir_a[1024], dir_b[1024], p[1200];
  snprintf(dir_a, sizeof dir_a, "%s/mat-a-%d", tmp_dir(), (int)getpid());
  snprintf(dir_b, sizeof dir_b, "%s/mat-b-%d/deeper", tmp_dir(), (int)getpid());
  char parent[1100];
  snprintf(parent, sizeof parent, "%s/mat-b-%d", tmp_dir(), (int)getpid());
  mkdir(dir_a, 0777);
  mkdir(parent, 0777);
  mkdir(dir_b, 0777);
  snprintf(p, sizeof p, "%s/tex.png", dir_a);
  tk_test_write(p, "png", 3);
  snprintf(p, sizeof p, "%s/m.mtl", dir_a);
  static const char mtl[] = "newmtl wood\nKd 0.5 0.25 1\nNs 20\nmap_Kd tex.png\nmap_Bump -bm 2 tex.png\n";
  tk_test_write(p, mtl, sizeof mtl - 1);
  snprintf(p, sizeof p, "%s/m.obj", dir_a);
  static const char obj[] = "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl wood\nf 1 2 3\n";
  tk_test_write(p, obj, sizeof obj - 1);
  tk_mesh a, b;
  CHECK_OK(tk_mesh_read(NULL, p, NULL, &a));
  snprintf(p, sizeof p, "%s/copy.obj", dir_b);
  CHECK_OK(tk_mesh_write_obj(NULL, p, &a));
  CHECK_OK(tk_mesh_read(NULL, p, NULL, &b));
  CHECK_INT(b.num_materials, 1);
  if (b.num_materials == 1 && a.num_materials == 1) {
    const tk_material *x = &a.materials[0], *y = &b.materials[0];
    CHECK(!strcmp(y->name, "wood") && y->diffuse[1] == 0.25f && y->shininess == 20.0f);
    CHECK(y->bump_scale == 2.0f);
    char *rx = realpath(x->map_diffuse, NULL), *ry = y->map_diffuse ? realpath(y->map_diffuse, NULL) : NULL;
    CHECK(rx && ry && !strcmp(rx, ry));
    CHECK(y->map_diffuse && strstr(y->map_diffuse, "../../mat-a-") != NULL); /* relative */
    free(rx);
    free(ry);
  }
  CHECK(b.mtllib && strstr(b.mtllib, "copy.mtl"));
  tk_mesh_free(NULL, &a);
  tk_mesh_free(NULL, &b);
}

TEST(degenerate_faces_skipped_by_adjacency) {
  /* two triangles sharing an edge, then `f 1 2 2` and `f 1 1 1`: real assets
   * have such faces; OpenMesh's add_face asserts on them */
  static const char obj[] = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\n"
                            "f 1 2 3\nf 2 4 3\nf 1 2 2\nf 1 1 1\n";
  tk_test_log log = {0};
  tk_mesh m;
  CHECK_OK(read_obj_text("degenerate.obj", obj, &m, 1, &log));
  CHECK_INT(m.num_faces, 4); /* kept in the mesh */
  CHECK(strstr(log.text, "degenerate.obj: 2 of 4 faces name a vertex twice") != NULL);
  CHECK_INT(log.warnings, 1);
  tk_ctx c = tk_test_ctx(&log);
  tk_adjacency adj;
  CHECK_OK(tk_mesh_adjacency(&c, &m, 30.0, &adj));
  CHECK_INT(adj.num_degenerate_faces, 2);
  CHECK_INT(adj.num_edges, 5);
  CHECK_INT(adj.num_boundary_edges, 4);
  CHECK_INT(adj.num_nonmanifold_edges, 0);
  CHECK_INT(adj.num_feature_edges, 4);
  CHECK_INT(adj.edge_face[1], 1); /* 2-3 of the first triangle borders the second */
  CHECK_INT(adj.edge_face[5], 0); /* and 3-2 of the second the first */
  for (int k = 6; k < 12; k++) CHECK_INT(adj.edge_face[k], -1);
  tk_adjacency_free(NULL, &adj);
  tk_mesh_free(NULL, &m);
}

/* ---- half-edge adjacency ------------------------------------------------ */

/* A mesh over caller arrays. */
static tk_mesh make_mesh(float *pos, int nv, int32_t *fs, int nf, int32_t *cv) {
  tk_mesh m = {0};
  m.num_vertices = nv;
  m.positions = pos;
  m.num_faces = nf;
  m.face_start = fs;
  m.num_corners = fs[nf];
  m.corner_vertex = cv;
  return m;
}

/* Number of neighbour vertices of v: a closed fan of k corners has k, an
 * open one k + 1. */
static int valence(const tk_mesh *m, const tk_adjacency *a, int32_t v) {
  int n = 0;
  for (int32_t i = a->ring_start[v]; i < a->ring_start[v + 1];) {
    int32_t j = i;
    while (j + 1 < a->ring_start[v + 1] && tk_corner_ring_next(m, a, a->ring[j]) == a->ring[j + 1]) j++;
    int closed = tk_corner_ring_next(m, a, a->ring[j]) == a->ring[i];
    n += j - i + 1 + !closed;
    i = j + 1;
  }
  return n;
}

/* What every adjacency must hold: opposites are mutual and reversed, each
 * corner of a kept face is in its vertex's ring once, fans follow
 * tk_corner_ring_next, and the counts add up. */
static void check_invariants(const tk_mesh *m, const tk_adjacency *a) {
  int bad = 0, in_ring = 0, boundary = 0;
  for (int32_t c = 0; c < m->num_corners; c++) {
    int32_t o = a->opposite[c];
    if (o >= 0) {
      bad += a->opposite[o] != c;
      bad += m->corner_vertex[o] != m->corner_vertex[tk_corner_next(m, a, c)];
      bad += m->corner_vertex[c] != m->corner_vertex[tk_corner_next(m, a, o)];
      bad += a->edge[o] != a->edge[c] || a->edge_face[c] != a->corner_face[o];
    } else {
      bad += a->edge_face[c] != -1 || a->edge_feature[c] != 1;
    }
    in_ring += a->edge[c] >= 0;
  }
  for (int32_t v = 0; v < m->num_vertices; v++)
    for (int32_t i = a->ring_start[v]; i < a->ring_start[v + 1]; i++) {
      bad += m->corner_vertex[a->ring[i]] != v;
      boundary += tk_corner_ring_next(m, a, a->ring[i]) < 0;
    }
  CHECK_INT(bad, 0);
  CHECK_INT(a->ring_start[m->num_vertices], in_ring);
  (void)boundary;
}

static void check_counts(const tk_adjacency *a, int edges, int boundary, int nonmanifold,
                         int feature, int nonmanifold_vertices, int isolated) {
  CHECK_INT(a->num_edges, edges);
  CHECK_INT(a->num_boundary_edges, boundary);
  CHECK_INT(a->num_nonmanifold_edges, nonmanifold);
  CHECK_INT(a->num_feature_edges, feature);
  CHECK_INT(a->num_nonmanifold_vertices, nonmanifold_vertices);
  CHECK_INT(a->num_isolated_vertices, isolated);
}

TEST(adjacency_cube) {
  /* a unit cube of six quads, counter-clockwise seen from outside */
  float pos[] = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0, 0, 1, 1, 0, 1, 1, 1, 1, 0, 1, 1, 5, 5, 5};
  int32_t cv[] = {0, 3, 2, 1, 4, 5, 6, 7, 0, 1, 5, 4, 2, 3, 7, 6, 1, 2, 6, 5, 0, 4, 7, 3,
                  0, 3, 2, 1}; /* the last a copy of the first */
  int32_t fs[] = {0, 4, 8, 12, 16, 20, 24, 28};
  tk_mesh m = make_mesh(pos, 8, fs, 6, cv);
  tk_adjacency a;
  CHECK_OK(tk_mesh_adjacency(NULL, &m, 30.0, &a));
  check_counts(&a, 12, 0, 0, 12, 0, 0);
  for (int32_t c = 0; c < m.num_corners; c++) CHECK(a.opposite[c] >= 0);
  for (int v = 0; v < 8; v++) {
    CHECK_INT(a.ring_start[v + 1] - a.ring_start[v], 3);
    CHECK_INT(valence(&m, &a, v), 3);
  }
  /* around vertex 0, counter-clockwise seen from outside (from -x -y -z),
   * from its first corner: bottom (0), front (2), left (5) */
  CHECK_INT(a.corner_face[a.ring[0]], 0);
  CHECK_INT(a.corner_face[a.ring[1]], 2);
  CHECK_INT(a.corner_face[a.ring[2]], 5);
  check_invariants(&m, &a);
  tk_adjacency_free(NULL, &a);
  CHECK_OK(tk_mesh_adjacency(NULL, &m, 91.0, &a)); /* right angles are not sharper than 91 */
  CHECK_INT(a.num_feature_edges, 0);
  tk_adjacency_free(NULL, &a);

  /* with a duplicate of the bottom face and an isolated vertex: the bottom's
   * four edges have three half-edges each, non-manifold, cut; its corners
   * split their vertices' rings into three fans */
  m = make_mesh(pos, 9, fs, 7, cv);
  CHECK_OK(tk_mesh_adjacency(NULL, &m, 30.0, &a));
  check_counts(&a, 12, 0, 4, 12, 4, 1);
  CHECK_INT(a.ring_start[9] - a.ring_start[8], 0);
  for (int32_t c = 0; c < 4; c++) CHECK(a.opposite[c] == -1 && a.opposite[24 + c] == -1);
  CHECK(a.opposite[4] >= 0); /* the top is untouched */
  check_invariants(&m, &a);
  tk_adjacency_free(NULL, &a);
}

TEST(adjacency_nonmanifold_fans) {
  /* a "book": three triangles on edge 0-1; and a bow tie, two triangles
   * touching at vertex 5 only */
  float pos[] = {0, 0, 0, 1, 0, 0, 0.5f, 1, 0, 0.5f, -1, 0, 0.5f, 0, 1,
                 3, 0, 0, 2, 1, 0, 2, -1, 0, 4, 1, 0, 4, -1, 0};
  int32_t cv[] = {0, 1, 2, 1, 0, 3, 0, 1, 4, 5, 6, 7, 5, 9, 8};
  int32_t fs[] = {0, 3, 6, 9, 12, 15};
  tk_mesh m = make_mesh(pos, 10, fs, 5, cv);
  tk_adjacency a;
  CHECK_OK(tk_mesh_adjacency(NULL, &m, 30.0, &a));
  CHECK_INT(a.num_nonmanifold_edges, 1);
  CHECK_INT(a.num_edges, 7 + 6);
  CHECK_INT(a.num_boundary_edges, 6 + 6);
  for (int c = 0; c < 9; c++) CHECK_INT(a.edge_face[c], -1); /* the book's shared edge is cut */
  CHECK_INT(a.num_nonmanifold_vertices, 3); /* 0 and 1 (three pages), 5 (the tie's knot) */
  CHECK_INT(valence(&m, &a, 5), 4);
  check_invariants(&m, &a);
  tk_adjacency_free(NULL, &a);
}

TEST(nonfinite_positions_warned_by_the_reader) {
  tk_test_log log = {0};
  tk_mesh m;
  CHECK_OK(read_obj_text("nan.obj", "v 0 0 0\nv 1 nan 0\nv 0 1 inf\nf 1 2 3\n", &m, 1, &log));
  CHECK(strstr(log.text, "nan.obj: 2 vertices are not finite points (the first: vertex 2)") != NULL);
  tk_mesh_free(NULL, &m);
}

TEST(adjacency_refuses_bad_input) {
  float pos[] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  int32_t cv[] = {0, 1, 2}, fs[] = {0, 3};
  tk_mesh m = make_mesh(pos, 3, fs, 1, cv);
  tk_test_log log = {0};
  tk_ctx c = tk_test_ctx(&log);
  tk_adjacency a;
  CHECK_STATUS(tk_mesh_adjacency(&c, &m, NAN, &a), TK_ERR_INVALID_ARG);
  CHECK(strstr(log.text, "feature angle nan") != NULL);
  CHECK_STATUS(tk_mesh_adjacency(&c, &m, 181, &a), TK_ERR_INVALID_ARG);
  pos[4] = NAN;
  CHECK_STATUS(tk_mesh_adjacency(&c, &m, 30, &a), TK_ERR_INVALID_ARG);
  CHECK(strstr(log.text, "vertex 1 is at (1 nan 0)") != NULL);
  CHECK(a.edge_face == NULL && a.ring == NULL);
  pos[4] = 0;
  CHECK_OK(tk_mesh_adjacency(&c, &m, 30, &a));
  CHECK_INT(a.num_boundary_edges, 3);
  tk_adjacency_free(NULL, &a);
  tk_adjacency_free(NULL, NULL);
}

static const char *data_dir(void) {
  const char *d = getenv("TK_SHARED_DATA");
  return d && *d ? d : "../shared/data";
}

/* Calls fn on every file of data_dir()/sub ending in ext; returns how many. */
static int each_file(const char *sub, const char *ext, void (*fn)(const char *path)) {
  char dir[1024];
  snprintf(dir, sizeof dir, "%s/%s", data_dir(), sub);
  DIR *d = opendir(dir);
  CHECK(d != NULL);
  if (!d) return 0;
  struct dirent *e;
  int n = 0;
  while ((e = readdir(d))) {
    size_t len = strlen(e->d_name), el = strlen(ext);
    if (len <= el || strcmp(e->d_name + len - el, ext)) continue;
    char path[2048];
    snprintf(path, sizeof path, "%s/%s", dir, e->d_name);
    fn(path);
    n++;
  }
  closedir(d);
  return n;
}

static void adjacency_against_openmesh(const char *path) {
  tk_mesh m;
  tk_test_log log = {0};
  tk_ctx c = tk_test_ctx(&log);
  CHECK_OK(tk_mesh_read(&c, path, NULL, &m));
  int32_t *om_valence = calloc((size_t)m.num_vertices + 1, sizeof(int32_t));
  for (int k = 0; k < 2; k++) {
    const double angle = k ? 60.0 : 30.0;
    tk_adjacency ours, om;
    int32_t detached = -1;
    CHECK_OK(tk_mesh_adjacency(NULL, &m, angle, &ours));
    CHECK_OK(tk__openmesh_adjacency(NULL, &m, angle, &om, om_valence, &detached));
    check_invariants(&m, &ours);
    fprintf(stderr, "  %s at %g deg: %d edges, %d boundary, %d feature, %d non-manifold; OpenMesh "
            "%d, %d, %d, %d (%d faces detached)\n", strrchr(path, '/') + 1, angle, ours.num_edges,
            ours.num_boundary_edges, ours.num_feature_edges, ours.num_nonmanifold_edges, om.num_edges,
            om.num_boundary_edges, om.num_feature_edges, om.num_nonmanifold_edges, detached);
    if (detached == 0) { /* OpenMesh accepts every face: the same mesh, edge for edge */
      CHECK_INT(ours.num_edges, om.num_edges);
      CHECK_INT(ours.num_boundary_edges, om.num_boundary_edges);
      CHECK_INT(ours.num_feature_edges, om.num_feature_edges);
      CHECK_INT(ours.num_nonmanifold_edges, 0);
      int diff = 0;
      for (int32_t i = 0; i < m.num_corners; i++)
        diff += ours.edge_face[i] != om.edge_face[i] || ours.edge_feature[i] != om.edge_feature[i];
      for (int32_t v = 0; v < m.num_vertices; v++) diff += valence(&m, &ours, v) != om_valence[v];
      CHECK_INT(diff, 0);
    } else { /* OpenMesh cut the faces it refused off: as many edges or more */
      CHECK(om.num_edges >= ours.num_edges);
      CHECK(ours.num_nonmanifold_edges > 0 || ours.num_nonmanifold_vertices > 0);
    }
    tk_adjacency_free(NULL, &ours);
    tk_adjacency_free(NULL, &om);
  }
  free(om_valence);
  tk_mesh_free(NULL, &m);
}

TEST(adjacency_matches_openmesh_on_shared_meshes) {
  SKIP_UNLESS(tk_io_has_openmesh(), "built without OpenMesh (the reference)");
  CHECK(each_file("mesh", ".off", adjacency_against_openmesh) >= 5);
  CHECK(each_file("obj", ".obj", adjacency_against_openmesh) >= 7);
}

/* ---- vertex normals ----------------------------------------------------- */

static const char cube_obj[] =
    "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n"
    "f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 3 4 8 7\nf 2 3 7 6\nf 1 5 8 4\n";

/* The unit normal of triangle f, in double. */
static void tri_normal(const tk_mesh *m, int f, double n[3]) {
  const float *a = &m->positions[3 * m->corner_vertex[3 * f]];
  const float *b = &m->positions[3 * m->corner_vertex[3 * f + 1]];
  const float *c = &m->positions[3 * m->corner_vertex[3 * f + 2]];
  double u[3], v[3];
  for (int k = 0; k < 3; k++) u[k] = (double)b[k] - a[k], v[k] = (double)c[k] - a[k];
  n[0] = u[1] * v[2] - u[2] * v[1], n[1] = u[2] * v[0] - u[0] * v[2], n[2] = u[0] * v[1] - u[1] * v[0];
  double len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  for (int k = 0; k < 3; k++) n[k] /= len;
}

/* The angle in degrees between float normal a and double direction b. */
static double angle_deg(const float *a, const double *b) {
  double la = sqrt((double)a[0] * a[0] + (double)a[1] * a[1] + (double)a[2] * a[2]);
  double lb = sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2]);
  double d = (a[0] * b[0] + a[1] * b[1] + a[2] * b[2]) / (la * lb);
  return acos(d > 1 ? 1 : d < -1 ? -1 : d) * 180.0 / M_PI;
}

TEST(normals_cube_keeps_its_edges_hard) {
  tk_test_log log = {0};
  tk_mesh m;
  CHECK_OK(read_obj_text("ncube.obj", cube_obj, &m, 1, &log)); /* 12 triangles */
  for (int w = 0; w < 2; w++) {
    tk_normals_opts o = {0}; /* zero means the defaults: 30 degrees, by angle */
    o.weight = w ? TK_NORMALS_BY_AREA : TK_NORMALS_BY_ANGLE;
    CHECK_OK(tk_mesh_normals(NULL, &m, &o));
    int exact = 0;
    for (int f = 0; f < m.num_faces; f++) {
      double n[3];
      tri_normal(&m, f, n);
      for (int k = 0; k < 3; k++) {
        const float *c = &m.corner_normal[3 * (3 * f + k)];
        exact += c[0] == (float)n[0] && c[1] == (float)n[1] && c[2] == (float)n[2];
      }
    }
    CHECK_INT(exact, 36);
  }
  /* at 180 degrees every edge is smooth: a corner's normal leans off its face */
  tk_normals_opts o;
  tk_normals_opts_init(&o);
  o.crease_angle = 180;
  CHECK_OK(tk_mesh_normals(NULL, &m, &o));
  double n[3];
  tri_normal(&m, 0, n);
  CHECK_NEAR(angle_deg(&m.corner_normal[0], n), 54.7356, 1e-3); /* the diagonal (1,1,1) */
  tk_mesh_free(NULL, &m);
}

/* A UV sphere of radius 1: `slices` around, `stacks` from pole to pole;
 * triangles at the poles, quads between. */
static tk_mesh uv_sphere(int slices, int stacks) {
  tk_mesh m = {0};
  m.num_vertices = 2 + slices * (stacks - 1);
  m.num_faces = slices * stacks;
  m.num_corners = 2 * 3 * slices + 4 * slices * (stacks - 2);
  m.positions = tk_alloc(NULL, sizeof(float) * 3 * (size_t)m.num_vertices);
  m.face_start = tk_alloc(NULL, sizeof(int32_t) * ((size_t)m.num_faces + 1));
  m.corner_vertex = tk_alloc(NULL, sizeof(int32_t) * (size_t)m.num_corners);
  float *p = m.positions;
  p[0] = 0, p[1] = 0, p[2] = 1; /* north pole: vertex 0 */
  for (int i = 1; i < stacks; i++)
    for (int j = 0; j < slices; j++) {
      double th = M_PI * i / stacks, ph = 2 * M_PI * j / slices;
      float *q = &p[3 * (1 + (i - 1) * slices + j)];
      q[0] = (float)(sin(th) * cos(ph)), q[1] = (float)(sin(th) * sin(ph)), q[2] = (float)cos(th);
    }
  const int south = m.num_vertices - 1;
  p[3 * south] = 0, p[3 * south + 1] = 0, p[3 * south + 2] = -1;
  int f = 0, c = 0;
#define RING(i, j) (1 + ((i)-1) * slices + ((j) % slices))
  for (int i = 0; i < stacks; i++)
    for (int j = 0; j < slices; j++) {
      m.face_start[f++] = c;
      if (i == 0) {
        m.corner_vertex[c++] = 0, m.corner_vertex[c++] = RING(1, j), m.corner_vertex[c++] = RING(1, j + 1);
      } else if (i == stacks - 1) {
        m.corner_vertex[c++] = RING(i, j), m.corner_vertex[c++] = south, m.corner_vertex[c++] = RING(i, j + 1);
      } else {
        m.corner_vertex[c++] = RING(i, j), m.corner_vertex[c++] = RING(i + 1, j);
        m.corner_vertex[c++] = RING(i + 1, j + 1), m.corner_vertex[c++] = RING(i, j + 1);
      }
    }
#undef RING
  m.face_start[f] = c;
  return m;
}

TEST(normals_uv_sphere_radial) {
  tk_mesh m = uv_sphere(48, 24);
  CHECK_OK(tk_mesh_validate(NULL, &m));
  for (int w = 0; w < 2; w++) {
    tk_normals_opts o = {0};
    o.weight = w ? TK_NORMALS_BY_AREA : TK_NORMALS_BY_ANGLE;
    CHECK_OK(tk_mesh_normals(NULL, &m, &o));
    /* area weights lean toward the larger faces, and a UV sphere's faces
     * grow from the poles to the equator (1.9 degrees on the rings next to
     * the poles, 0.9 elsewhere): angle weights, the default, have no such
     * bias and are held to 0.5 degrees */
    double worst = 0;
    for (int c = 0; c < m.num_corners; c++) {
      const float *p = &m.positions[3 * m.corner_vertex[c]];
      const double radial[3] = {p[0], p[1], p[2]};
      double a = angle_deg(&m.corner_normal[3 * c], radial);
      if (a > worst) worst = a;
    }
    fprintf(stderr, "  %s weights: worst %.4f degrees from radial\n", w ? "area" : "angle", worst);
    CHECK(worst < (w ? 2.0 : 0.5));
  }
  tk_mesh_free(NULL, &m);
}

static void normals_against_openmesh(const char *path) {
  tk_mesh m;
  tk_test_log log = {0};
  tk_ctx c = tk_test_ctx(&log);
  CHECK_OK(tk_mesh_read(&c, path, NULL, &m));
  float *om = malloc(sizeof(float) * 3 * ((size_t)m.num_vertices + 1));
  tk_normals_opts o = {0};
  o.crease_angle = 180; /* all smooth: one normal per vertex, as OpenMesh's */
  o.weight = TK_NORMALS_BY_AREA; /* on triangles, OpenMesh's sector weights */
  CHECK_OK(tk_mesh_normals(&c, &m, &o));
  CHECK_OK(tk__openmesh_vertex_normals(&c, &m, om));
  double worst = 0;
  for (int32_t k = 0; k < m.num_corners; k++) {
    const float *p = &om[3 * m.corner_vertex[k]];
    const double ref[3] = {p[0], p[1], p[2]};
    double a = angle_deg(&m.corner_normal[3 * k], ref);
    if (a > worst) worst = a;
  }
  fprintf(stderr, "  %s: worst %.2g degrees from OpenMesh's\n", strrchr(path, '/') + 1, worst);
  CHECK(worst < 1e-3);
  free(om);
  tk_mesh_free(NULL, &m);
}

TEST(normals_by_angle_ignore_how_a_face_is_cut) {
  /* a leaning pyramid; then the same with one side cut into three
   * triangles through the apex (the base a hexagon): angle weights give the
   * apex the same normal, uniform weights would not */
  float pos[] = {0.2f, 0.1f, 1, -1, -1, 0, 1, -1, 0, 1, 1, 0, -1, 1, 0,
                 -1.0f / 3, -1, 0, 1.0f / 3, -1, 0};
  int32_t whole[] = {0, 1, 2, 0, 2, 3, 0, 3, 4, 0, 4, 1, 1, 4, 3, 2};
  int32_t whole_fs[] = {0, 3, 6, 9, 12, 16};
  int32_t cut[] = {0, 1, 5, 0, 5, 6, 0, 6, 2, 0, 2, 3, 0, 3, 4, 0, 4, 1, 1, 4, 3, 2, 6, 5};
  int32_t cut_fs[] = {0, 3, 6, 9, 12, 15, 18, 24};
  tk_mesh a = make_mesh(pos, 5, whole_fs, 5, whole), b = make_mesh(pos, 7, cut_fs, 7, cut);
  tk_normals_opts o = {0};
  o.crease_angle = 180;
  CHECK_OK(tk_mesh_normals(NULL, &a, &o));
  CHECK_OK(tk_mesh_normals(NULL, &b, &o));
  const double apex[3] = {a.corner_normal[0], a.corner_normal[1], a.corner_normal[2]};
  for (int c = 0; c < 18; c += 3) CHECK(angle_deg(&b.corner_normal[3 * c], apex) < 1e-4);
  CHECK(apex[2] > 0.5 && fabs(apex[0]) > 1e-3); /* up, and leaning */
  tk_free(NULL, a.corner_normal);
  tk_free(NULL, b.corner_normal);
}

TEST(normals_match_openmesh_on_shared_meshes) {
  SKIP_UNLESS(tk_io_has_openmesh(), "built without OpenMesh (the reference)");
  CHECK(each_file("mesh", ".off", normals_against_openmesh) >= 5);
}

TEST(normals_options) {
  tk_test_log log = {0};
  tk_ctx c = tk_test_ctx(&log);
  tk_mesh m;
  static const char obj[] = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 1\nvn 0 0 2\n"
                            "f 1//1 2//1 3//1\nf 2 4 3\n";
  CHECK_OK(read_obj_text("nopts.obj", obj, &m, 1, &log));
  tk_normals_opts o;
  tk_normals_opts_init(&o);
  o.crease_angle = NAN;
  CHECK_STATUS(tk_mesh_normals(&c, &m, &o), TK_ERR_INVALID_ARG);
  CHECK(strstr(log.text, "crease_angle nan") != NULL);
  o.crease_angle = 0;
  o.weight = (tk_normal_weight)7;
  CHECK_STATUS(tk_mesh_normals(&c, &m, &o), TK_ERR_INVALID_ARG);
  CHECK(strstr(log.text, "weight 7") != NULL);
  /* the file's normals kept when asked; the corners without one filled */
  o.weight = TK_NORMALS_BY_ANGLE;
  o.keep_file_normals = 1;
  CHECK_OK(tk_mesh_normals(&c, &m, &o));
  CHECK(m.corner_normal[2] == 2.0f && m.corner_normal[8] == 2.0f);
  double n[3];
  tri_normal(&m, 1, n);
  CHECK(angle_deg(&m.corner_normal[9], n) < 1e-4); /* 35 degrees off the first: hard */
  /* and replaced when not */
  CHECK_OK(tk_mesh_normals(&c, &m, NULL));
  CHECK(m.corner_normal[2] == 1.0f);
  tk_mesh_free(NULL, &m);
}

static double seconds(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec + t.tv_nsec * 1e-9;
}

TEST(obj_many_materials_linear) {
  /* 100,000 usemtl lines naming materials no MTL defines (each a new
   * placeholder), then the first again: the lookup is a hash, not a scan
   * (it was quadratic: 37 s in a release build). The bound is loose for
   * sanitizer builds on a loaded machine (0.4-1.4 s under ASan, once over 5 s
   * beside other tests at a load of 10); a release build takes about 0.15 s. */
  enum { N = 100000 };
  size_t cap = (size_t)N * 32 + 64, n = 0;
  char *text = malloc(cap);
  n += (size_t)snprintf(text + n, cap - n, "v 0 0 0\nv 1 0 0\nv 0 1 0\n");
  for (int i = 0; i < N; i++) n += (size_t)snprintf(text + n, cap - n, "usemtl m%d\nf 1 2 3\n", i);
  n += (size_t)snprintf(text + n, cap - n, "usemtl m0\nf 1 2 3\n");
  tk_test_log log = {0};
  tk_mesh m;
  double t0 = seconds();
  CHECK_OK(read_obj_text("materials.obj", text, &m, 0, &log));
  double t = seconds() - t0;
  fprintf(stderr, "  %d materials read in %.3f s\n", N, t);
  CHECK(t < 10.0);
  CHECK_INT(m.num_materials, N);
  CHECK_INT(m.face_material[N], 0);
  CHECK_INT(m.face_material[N - 1], N - 1);
  CHECK(!strcmp(m.materials[12345].name, "m12345"));
  tk_mesh_free(NULL, &m);
  free(text);
}

/* ---- OFF and PLY checked before OpenMesh ---------------------------------- */

/* Writes a mesh file and reads it; *log gets the messages. */
static tk_status read_file_bytes(const char *name, const void *bytes, size_t n, tk_mesh *m,
                                 tk_test_log *log) {
  const char *p = tmp_path(name);
  tk_test_write(p, bytes, n);
  tk_ctx c = tk_test_ctx(log);
  tk_status s = tk_mesh_read(&c, p, NULL, m);
  unlink(p);
  return s;
}

#define READ_TEXT(name, text, m, log) read_file_bytes(name, text, sizeof text - 1, m, log)

TEST(off_ply_headers_checked_whole) {
  SKIP_UNLESS(tk_io_has_openmesh(), "built without OpenMesh (OFF and PLY go to it)");
  tk_test_log log = {0};
  tk_mesh m;
  /* a PLY header without end_header: OpenMesh's reader loops forever on it */
  static const char no_end[] = "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n";
  CHECK_STATUS(READ_TEXT("noend.ply", no_end, &m, &log), TK_ERR_BAD_FILE);
  CHECK(strstr(log.text, "noend.ply: the PLY header has no end_header") != NULL);
  static const char data_in_header[] = "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n0\n";
  CHECK_STATUS(READ_TEXT("nodata.ply", data_in_header, &m, &log), TK_ERR_BAD_FILE);
  CHECK(strstr(log.text, "nodata.ply: unknown PLY header line '0'") != NULL);
  /* an OFF that is just the keyword: OpenMesh reads an uninitialised count */
  CHECK_STATUS(READ_TEXT("bare.off", "OFF\n", &m, &log), TK_ERR_BAD_FILE);
  CHECK(strstr(log.text, "bare.off: no vertex and face counts") != NULL);
  static const char bad_format[] = "ply\nformat ascii 2.0\nend_header\n";
  CHECK_STATUS(READ_TEXT("format.ply", bad_format, &m, &log), TK_ERR_BAD_FILE);
  CHECK(strstr(log.text, "format.ply: unknown PLY format line") != NULL);
  static const char huge[] = "ply\nformat ascii 1.0\nelement junk 99999999999\nproperty uchar a\nend_header\n1\n";
  CHECK_STATUS(READ_TEXT("huge.ply", huge, &m, &log), TK_ERR_BAD_FILE);
  CHECK(strstr(log.text, "huge.ply: element 0 claims 99999999999 items") != NULL);
  CHECK(m.positions == NULL);
}

TEST(off_ply_face_indices_checked) {
  SKIP_UNLESS(tk_io_has_openmesh(), "built without OpenMesh (OFF and PLY go to it)");
  tk_test_log log = {0};
  tk_mesh m;
  static const char off_far[] = "OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 2 9\n";
  CHECK_STATUS(READ_TEXT("far.off", off_far, &m, &log), TK_ERR_BAD_FILE);
  CHECK(strstr(log.text, "far.off: face 1: vertex index 9 out of range (3 defined)") != NULL);
  static const char off_neg[] = "OFF\n# comment\n3 1 0\n0 0 0\n1 0 0 # x\n0 1 0\n3 0 -1 2\n";
  CHECK_STATUS(READ_TEXT("neg.off", off_neg, &m, &log), TK_ERR_BAD_FILE);
  CHECK(strstr(log.text, "neg.off: face 0: vertex index -1 out of range") != NULL);
  static const char ply_far[] =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n";
  CHECK_STATUS(READ_TEXT("far.ply", ply_far, &m, &log), TK_ERR_BAD_FILE);
  CHECK(strstr(log.text, "far.ply: face 0: vertex index 3 out of range (3 defined)") != NULL);
  /* binary, both byte orders: a good triangle is read, index -1 refused */
  for (int big = 0; big < 2; big++) {
    char bin[512];
    int n = snprintf(bin, sizeof bin,
                     "ply\nformat binary_%s_endian 1.0\ncomment made by hand\nelement vertex 3\n"
                     "property float x\nproperty float y\nproperty float z\nelement face 1\n"
                     "property list uchar int vertex_indices\nend_header\n", big ? "big" : "little");
    const float xyz[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    for (int k = 0; k < 9; k++) {
      uint32_t u;
      memcpy(&u, &xyz[k], 4);
      for (int b = 0; b < 4; b++) bin[n++] = (char)(u >> (big ? 24 - 8 * b : 8 * b));
    }
    bin[n++] = 3;
    const int32_t idx[3] = {0, 1, 2};
    for (int k = 0; k < 3; k++)
      for (int b = 0; b < 4; b++) bin[n++] = (char)((uint32_t)idx[k] >> (big ? 24 - 8 * b : 8 * b));
    CHECK_OK(read_file_bytes("good.ply", bin, (size_t)n, &m, &log));
    CHECK_INT(m.num_faces, 1);
    CHECK(m.num_vertices == 3 && m.positions[3] == 1.0f);
    tk_mesh_free(NULL, &m);
    for (int b = 0; b < 4; b++) bin[n - 4 + b] = (char)0xff; /* the last index: -1 */
    CHECK_STATUS(read_file_bytes("neg.ply", bin, (size_t)n, &m, &log), TK_ERR_BAD_FILE);
    CHECK(strstr(log.text, "neg.ply: face 0: vertex index -1 out of range") != NULL);
    CHECK_STATUS(read_file_bytes("cut.ply", bin, (size_t)n - 2, &m, &log), TK_ERR_BAD_FILE);
    CHECK(strstr(log.text, "cut.ply: element 1, item 0 of 1: data missing") != NULL);
  }
}

TEST(mesh_read_opts_zero_means_defaults) {
  char obj[256];
  int n = snprintf(obj, sizeof obj, "mtllib %s\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nusemtl red\nf 1 2 3 4\n",
                   strrchr(tmp_path("zero.mtl"), '/') + 1);
  tk_test_write(tmp_path("zero.mtl"), "newmtl red\nKd 1 0 0\n", 20);
  const char *p = tmp_path("zero.obj");
  tk_test_write(p, obj, (size_t)n);
  tk_mesh_read_opts z = {0}; /* no init: triangles, materials read */
  tk_mesh m;
  CHECK_OK(tk_mesh_read(NULL, p, &z, &m));
  CHECK_INT(m.num_faces, 2);
  CHECK(m.num_materials == 1 && m.materials[0].diffuse[1] == 0.0f);
  tk_mesh_free(NULL, &m);
  tk_mesh_read_opts o;
  tk_mesh_read_opts_init(&o);
  CHECK_INT(o.size, sizeof o);
  o.keep_polygons = 1;
  o.skip_materials = 1;
  CHECK_OK(tk_mesh_read(NULL, p, &o, &m));
  CHECK_INT(m.num_faces, 1);
  CHECK(m.num_materials == 1 && m.materials[0].diffuse[1] == 0.8f); /* a placeholder */
  tk_mesh_free(NULL, &m);
  unlink(p);
  unlink(tmp_path("zero.mtl"));
}

TEST(mtl_every_map_read_written_read) {
  /* each map keyword MTL files use, aliases included; written back under
   * the main keyword, the bump map with its scale */
  static const char *keys[] = {"map_Kd", "map_Ks", "map_Ka", "map_Ns", "map_d", "bump",
                               "map_Kn", "map_disp", "map_refl"};
  char mtl[1024];
  size_t n = (size_t)snprintf(mtl, sizeof mtl, "newmtl all\n");
  for (int k = 0; k < 9; k++)
    n += (size_t)snprintf(mtl + n, sizeof mtl - n, "%s %s%s.png\n", keys[k], k == 5 ? "-bm 0.5 " : "",
                          keys[k]);
  tk_test_write(tmp_path("all.mtl"), mtl, n);
  char obj[256];
  snprintf(obj, sizeof obj, "mtllib %s\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl all\nf 1 2 3\n",
           strrchr(tmp_path("all.mtl"), '/') + 1);
  tk_test_log log = {0};
  tk_mesh a, b;
  CHECK_OK(read_obj_text("all.obj", obj, &a, 1, &log));
  const char *out = tmp_path("all_copy.obj");
  CHECK_OK(tk_mesh_write_obj(NULL, out, &a));
  CHECK_OK(tk_mesh_read(NULL, out, NULL, &b));
  for (int pass = 0; pass < 2; pass++) {
    const tk_material *t = pass ? &b.materials[0] : &a.materials[0];
    const char *got[9] = {t->map_diffuse, t->map_specular, t->map_ambient, t->map_shininess,
                          t->map_opacity, t->map_bump, t->map_normal, t->map_displacement,
                          t->map_reflection};
    for (int k = 0; k < 9; k++) {
      char want[64];
      snprintf(want, sizeof want, "/%s.png", keys[k]);
      const size_t lg = got[k] ? strlen(got[k]) : 0, lw = strlen(want);
      if (!(lg >= lw && !strcmp(got[k] + lg - lw, want))) {
        fprintf(stderr, "  pass %d: %s gave %s\n", pass, keys[k], got[k] ? got[k] : "(none)");
        CHECK(0);
      }
    }
    CHECK(t->bump_scale == 0.5f);
  }
  /* the copy's MTL uses the keywords other readers know */
  char text[2048] = {0};
  FILE *f = fopen(tmp_path("all_copy.mtl"), "r");
  if (f) {
    CHECK(fread(text, 1, sizeof text - 1, f) > 0);
    fclose(f);
  }
  static const char *written[] = {"\nmap_Kd ", "\nmap_Ks ", "\nmap_Ka ", "\nmap_Ns ", "\nmap_d ",
                                  "\nmap_Bump -bm 0.5 ", "\nnorm ", "\ndisp ", "\nrefl "};
  for (int k = 0; k < 9; k++) CHECK(strstr(text, written[k]) != NULL);
  tk_mesh_free(NULL, &a);
  tk_mesh_free(NULL, &b);
  unlink(out);
  unlink(tmp_path("all_copy.mtl"));
  unlink(tmp_path("all.mtl"));
}

static void round_trip_through_openmesh(const char *path) {
  tk_mesh a;
  tk_test_log log = {0};
  tk_ctx c = tk_test_ctx(&log);
  CHECK_OK(tk_mesh_read(&c, path, NULL, &a));
  const char *out = tmp_path("om_round.obj");
  CHECK_OK(tk_mesh_write_obj(&c, out, &a));
  int whole = check_with_openmesh(&a, out);
  fprintf(stderr, "  %s: %s\n", strrchr(path, '/') + 1,
          whole ? "OpenMesh reads the same mesh" : "OpenMesh split vertices (non-manifold): positions only");
  tk_mesh_free(NULL, &a);
  unlink(out);
  char mtl[1100];
  snprintf(mtl, sizeof mtl, "%s", out);
  strcpy(strrchr(mtl, '.'), ".mtl");
  unlink(mtl);
}

TEST(obj_round_trips_read_by_openmesh) {
  SKIP_UNLESS(tk_io_has_openmesh(), "built without OpenMesh (the independent reader)");
  CHECK(each_file("mesh", ".off", round_trip_through_openmesh) >= 5);
  CHECK(each_file("obj", ".obj", round_trip_through_openmesh) >= 7);
}

TEST(off_degenerate_faces_warned) {
  SKIP_UNLESS(tk_io_has_openmesh(), "built without OpenMesh (OFF goes to it)");
  tk_test_log log = {0};
  tk_mesh m;
  static const char off[] = "OFF\n4 3 0\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n3 0 1 2\n3 1 3 2\n3 0 1 1\n";
  CHECK_OK(READ_TEXT("degenerate.off", off, &m, &log));
  CHECK_INT(m.num_faces, 2);
  CHECK(strstr(log.text, "degenerate.off: 1 of 3 faces left out by OpenMesh") != NULL);
  tk_mesh_free(NULL, &m);
}

TEST(mesh_validate) {
  int32_t fs[2] = {0, 2}, cv[2] = {0, 1};
  float pos[6] = {0};
  tk_mesh m = {0};
  m.num_vertices = 2;
  m.positions = pos;
  m.num_faces = 1;
  m.face_start = fs;
  m.num_corners = 2;
  m.corner_vertex = cv;
  tk_ctx c;
  tk_ctx_init(&c);
  c.log = tk_log_discard;
  CHECK_STATUS(tk_mesh_validate(&c, &m), TK_ERR_INVALID_ARG); /* a 2-corner face */
  CHECK_STATUS(tk_mesh_validate(&c, NULL), TK_ERR_INVALID_ARG);
  tk_mesh_free(NULL, NULL);
}

TEST_MAIN()
