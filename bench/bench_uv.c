/* Atlas time against face count: a mesh and its midpoint-subdivided copies
 * (each triangle cut in four at its edges' midpoints, so the shape and the
 * charts stay the same and only the face count grows), tk_uv_atlas timed
 * on each, measured by tk_uv_measure.
 * usage: bench_uv MESH [LEVELS] */
#include "bench_util.h"
#include "texkit/texkit.h"

#include <stdint.h>

/* Index of the midpoint of edge a-b, made on first use (open addressing
 * on the vertex pair). */
typedef struct edges {
  int64_t *key;
  int32_t *val;
  size_t cap;
} edges;

static int32_t midpoint(edges *e, tk_mesh *out, int32_t a, int32_t b) {
  const int64_t k = a < b ? ((int64_t)a << 32) | (uint32_t)b : ((int64_t)b << 32) | (uint32_t)a;
  size_t h = (size_t)((uint64_t)k * 0x9E3779B97F4A7C15ull >> 20) & (e->cap - 1);
  while (e->key[h] != -1 && e->key[h] != k) h = (h + 1) & (e->cap - 1);
  if (e->key[h] == k) return e->val[h];
  const int32_t v = out->num_vertices++;
  for (int j = 0; j < 3; j++)
    out->positions[3 * (size_t)v + j] = 0.5f * (out->positions[3 * (size_t)a + j] + out->positions[3 * (size_t)b + j]);
  e->key[h] = k, e->val[h] = v;
  return v;
}

/* A triangle mesh's positions and faces,, each face cut
 * in four when `split` (split 0: a copy). */
static tk_mesh subdivide(const tk_mesh *m, int split) {
  tk_mesh o;
  memset(&o, 0, sizeof o);
  const int32_t nf = m->num_faces * (split ? 4 : 1);
  const size_t maxv = (size_t)m->num_vertices + (split ? 3 * (size_t)m->num_faces : 0);
  o.positions = tk_calloc(NULL, 3 * maxv, sizeof(float));
  o.face_start = tk_calloc(NULL, (size_t)nf + 1, sizeof(int32_t));
  o.corner_vertex = tk_calloc(NULL, 3 * (size_t)nf, sizeof(int32_t));
  o.face_polygon = tk_calloc(NULL, (size_t)nf, sizeof(int32_t));
  memcpy(o.positions, m->positions, 3 * sizeof(float) * (size_t)m->num_vertices);
  o.num_vertices = m->num_vertices, o.num_faces = nf, o.num_corners = 3 * nf, o.num_polygons = nf;
  if (!split) {
    memcpy(o.corner_vertex, m->corner_vertex, sizeof(int32_t) * 3 * (size_t)nf);
    for (int32_t f = 0; f <= nf; f++) o.face_start[f] = 3 * f;
    for (int32_t f = 0; f < nf; f++) o.face_polygon[f] = f;
    return o;
  }
  edges e = {0, 0, 1};
  while (e.cap < 4 * (size_t)m->num_faces) e.cap *= 2;
  e.key = malloc(e.cap * sizeof *e.key), e.val = malloc(e.cap * sizeof *e.val);
  for (size_t i = 0; i < e.cap; i++) e.key[i] = -1;
  for (int32_t f = 0; f < m->num_faces; f++) {
    const int32_t *c = m->corner_vertex + m->face_start[f];
    const int32_t ab = midpoint(&e, &o, c[0], c[1]), bc = midpoint(&e, &o, c[1], c[2]), ca = midpoint(&e, &o, c[2], c[0]);
    const int32_t t[12] = {c[0], ab, ca, ab, c[1], bc, ca, bc, c[2], ab, bc, ca};
    memcpy(o.corner_vertex + 12 * (size_t)f, t, sizeof t);
  }
  for (int32_t f = 0; f <= nf; f++) o.face_start[f] = 3 * f;
  for (int32_t f = 0; f < nf; f++) o.face_polygon[f] = f;
  free(e.key), free(e.val);
  return o;
}

int main(int argc, char **argv) {
  if (argc < 2) {
    fprintf(stderr, "usage: bench_uv MESH [LEVELS]\n");
    return 2;
  }
  const int levels = argc > 2 ? atoi(argv[2]) : 3;
  tk_mesh m;
  if (tk_mesh_read(NULL, argv[1], NULL, &m) || tk_mesh_triangulate(NULL, &m, &m)) return 1;
  printf("%10s %7s %7s %7s %8s %8s\n", "faces", "charts", "util%", "L2", "atlas_s", "s/Mface");
  for (int level = 0; level <= levels; level++) {
    tk_mesh work = subdivide(&m, 0); /* the atlas replaces its u-v: a copy */
    tk_uv_atlas_info info;
    const double t0 = bench_now();
    if (tk_uv_atlas(NULL, &work, NULL, &info)) return 1;
    const double t = bench_now() - t0;
    tk_uv_metrics me;
    if (tk_uv_measure(NULL, &work, 2048, &me)) return 1;
    printf("%10d %7d %7.1f %7.4f %8.2f %8.2f\n", work.num_faces, me.charts, 100 * me.utilization, me.l2_stretch, t,
           t / (work.num_faces / 1e6));
    fflush(stdout);
    tk_mesh_free(NULL, &work);
    if (level < levels) {
      tk_mesh next = subdivide(&m, 1);
      tk_mesh_free(NULL, &m);
      m = next;
    }
  }
  tk_mesh_free(NULL, &m);
  return 0;
}
