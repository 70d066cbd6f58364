/* Meshes: freeing, validation, triangulation by ear clipping, bounds. */
#include "texkit/mesh.h"

#include "mesh_internal.h"

#include <float.h>
#include <math.h>
#include <string.h>

void tk_mesh_free(const tk_ctx *ctx, tk_mesh *mesh) {
  if (!mesh) return;
  tk_free(ctx, mesh->positions);
  tk_free(ctx, mesh->face_start);
  tk_free(ctx, mesh->corner_vertex);
  tk_free(ctx, mesh->corner_uv);
  tk_free(ctx, mesh->corner_normal);
  tk_free(ctx, mesh->face_material);
  tk_free(ctx, mesh->face_polygon);
  for (int32_t i = 0; i < mesh->num_materials; i++)
    tk__material_free_strings(ctx, &mesh->materials[i]);
  tk_free(ctx, mesh->materials);
  tk_free(ctx, mesh->mtllib);
  memset(mesh, 0, sizeof *mesh);
}

tk_status tk_mesh_validate(const tk_ctx *ctx, const tk_mesh *m) {
  if (!m || m->num_vertices < 0 || m->num_faces < 0 || m->num_corners < 0 ||
      (m->num_faces && (!m->face_start || !m->corner_vertex)) ||
      (m->num_vertices && !m->positions))
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "mesh: arrays missing");
  if (m->num_faces && (m->face_start[0] != 0 || m->face_start[m->num_faces] != m->num_corners))
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "mesh: face offsets do not span the corners");
  for (int32_t f = 0; f < m->num_faces; f++) {
    if (m->face_start[f + 1] - m->face_start[f] < 3)
      return tk__fail(ctx, TK_ERR_INVALID_ARG, "mesh: face %d has fewer than 3 corners", f);
    if (m->face_material && (m->face_material[f] < -1 || m->face_material[f] >= m->num_materials))
      return tk__fail(ctx, TK_ERR_INVALID_ARG, "mesh: face %d names material %d of %d", f,
                      m->face_material[f], m->num_materials);
  }
  for (int32_t c = 0; c < m->num_corners; c++)
    if (m->corner_vertex[c] < 0 || m->corner_vertex[c] >= m->num_vertices)
      return tk__fail(ctx, TK_ERR_INVALID_ARG, "mesh: corner %d names vertex %d of %d", c,
                      m->corner_vertex[c], m->num_vertices);
  return TK_OK;
}

void tk_mesh_bounds(const tk_mesh *m, float lo[3], float hi[3]) {
  for (int k = 0; k < 3; k++) {
    lo[k] = m->num_vertices ? FLT_MAX : 0.0f;
    hi[k] = m->num_vertices ? -FLT_MAX : 0.0f;
  }
  for (int32_t v = 0; v < m->num_vertices; v++)
    for (int k = 0; k < 3; k++) {
      float p = m->positions[3 * v + k];
      if (p < lo[k]) lo[k] = p;
      if (p > hi[k]) hi[k] = p;
    }
}

/* Deep copy of the materials and mtllib of `from` into `to`. */
static tk_status copy_materials(const tk_ctx *ctx, const tk_mesh *from, tk_mesh *to) {
  if (from->mtllib && !(to->mtllib = tk__strdup(ctx, from->mtllib))) return TK_ERR_NO_MEMORY;
  if (!from->num_materials) return TK_OK;
  to->materials = tk_calloc(ctx, (size_t)from->num_materials, sizeof(tk_material));
  if (!to->materials) return TK_ERR_NO_MEMORY;
  to->num_materials = from->num_materials;
  for (int32_t i = 0; i < from->num_materials; i++) {
    const tk_material *a = &from->materials[i];
    tk_material *b = &to->materials[i];
    *b = *a;
    b->name = NULL;
#define CLEAR_MAP_(field, key, alias1, alias2) b->field = NULL;
    TK_MATERIAL_MAPS(CLEAR_MAP_)
#undef CLEAR_MAP_
    /* b owns its copies from here: tk_mesh_free frees them on failure */
    if (a->name && !(b->name = tk__strdup(ctx, a->name))) return TK_ERR_NO_MEMORY;
#define COPY_MAP_(field, key, alias1, alias2) \
    if (a->field && !(b->field = tk__strdup(ctx, a->field))) return TK_ERR_NO_MEMORY;
    TK_MATERIAL_MAPS(COPY_MAP_)
#undef COPY_MAP_
  }
  return TK_OK;
}

/* Polygons with more corners than this are cut as a fan: ear clipping costs
 * O(n^2) and more, and such polygons come from scanners or broken files. */
#define TK_EAR_CLIP_MAX 4096

/* ---- ear clipping ----------------------------------------------------- */

static double cross2(const double *a, const double *b, const double *c) {
  return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
}

/* p strictly inside, or on an edge of, triangle abc (counter-clockwise), and
 * not one of its corners. */
static int in_triangle(const double *p, const double *a, const double *b, const double *c) {
  if ((p[0] == a[0] && p[1] == a[1]) || (p[0] == b[0] && p[1] == b[1]) ||
      (p[0] == c[0] && p[1] == c[1]))
    return 0;
  return cross2(a, b, p) >= 0 && cross2(b, c, p) >= 0 && cross2(c, a, p) >= 0;
}

/* Writes n-2 triangles (corner indices local to the polygon) to tri. pts are
 * the polygon's corners projected to its plane, counter-clockwise. idx is
 * scratch for n ints. */
static void ear_clip(int n, const double *pts, int *idx, int32_t *tri) {
  for (int i = 0; i < n; i++) idx[i] = i;
  int m = n, out = 0, misses = 0, i = 0;
  while (m > 3) {
    int a = idx[(i + m - 1) % m], b = idx[i % m], c = idx[(i + 1) % m];
    int ear = cross2(&pts[2 * a], &pts[2 * b], &pts[2 * c]) > 0;
    for (int j = 0; ear && j < m; j++) {
      int q = idx[j];
      if (q != a && q != b && q != c && in_triangle(&pts[2 * q], &pts[2 * a], &pts[2 * b], &pts[2 * c]))
        ear = 0;
    }
    if (misses > m) { /* a full turn without an ear: the rest is degenerate */
      for (int k = 1; k + 1 < m; k++) {
        tri[out++] = idx[0];
        tri[out++] = idx[k];
        tri[out++] = idx[k + 1];
      }
      return;
    }
    if (ear) {
      tri[out++] = a;
      tri[out++] = b;
      tri[out++] = c;
      memmove(&idx[i % m], &idx[i % m + 1], (size_t)(m - i % m - 1) * sizeof(int));
      m--;
      misses = 0;
      i = i % m;
    } else {
      misses++;
      i = (i + 1) % m;
    }
  }
  tri[out++] = idx[0];
  tri[out++] = idx[1];
  tri[out++] = idx[2];
}

/* Projects a polygon onto the plane of its Newell normal, as seen from the
 * front, so that a counter-clockwise polygon stays counter-clockwise. */
static void project_polygon(const tk_mesh *m, int32_t first, int n, double *pts) {
  double nx = 0, ny = 0, nz = 0;
  for (int i = 0; i < n; i++) {
    const float *p = &m->positions[3 * m->corner_vertex[first + i]];
    const float *q = &m->positions[3 * m->corner_vertex[first + (i + 1) % n]];
    nx += ((double)p[1] - q[1]) * ((double)p[2] + q[2]);
    ny += ((double)p[2] - q[2]) * ((double)p[0] + q[0]);
    nz += ((double)p[0] - q[0]) * ((double)p[1] + q[1]);
  }
  int axis = fabs(nx) > fabs(ny) ? (fabs(nx) > fabs(nz) ? 0 : 2) : (fabs(ny) > fabs(nz) ? 1 : 2);
  double sign = (axis == 0 ? nx : axis == 1 ? ny : nz) < 0 ? -1.0 : 1.0;
  int u = (axis + 1) % 3, v = (axis + 2) % 3;
  for (int i = 0; i < n; i++) {
    const float *p = &m->positions[3 * m->corner_vertex[first + i]];
    pts[2 * i] = p[u];
    pts[2 * i + 1] = sign * p[v];
  }
}

tk_status tk_mesh_triangulate(const tk_ctx *ctx, const tk_mesh *in, tk_mesh *out) {
  tk_status st = tk_mesh_validate(ctx, in);
  if (st) return st;
  int64_t tris = 0;
  int maxn = 3;
  for (int32_t f = 0; f < in->num_faces; f++) {
    int n = in->face_start[f + 1] - in->face_start[f];
    tris += n - 2;
    if (n > maxn) maxn = n;
  }
  if (tris * 3 > INT32_MAX)
    return tk__fail(ctx, TK_ERR_TOO_LARGE, "mesh: %lld triangles are too many", (long long)tris);
  tk_mesh t = *in; /* vertices and materials are moved over below */
  int32_t nt = (int32_t)tris, nc = nt * 3;
  t.num_faces = nt;
  t.num_corners = nc;
  t.face_start = tk_alloc(ctx, sizeof(int32_t) * ((size_t)nt + 1));
  t.corner_vertex = tk_alloc(ctx, sizeof(int32_t) * (size_t)nc + 1);
  t.face_polygon = tk_alloc(ctx, sizeof(int32_t) * (size_t)nt + 1);
  t.corner_uv = in->corner_uv ? tk_alloc(ctx, sizeof(float) * 2 * (size_t)nc + 1) : NULL;
  t.corner_normal = in->corner_normal ? tk_alloc(ctx, sizeof(float) * 3 * (size_t)nc + 1) : NULL;
  t.face_material = in->face_material ? tk_alloc(ctx, sizeof(int32_t) * (size_t)nt + 1) : NULL;
  double *pts = tk_alloc(ctx, sizeof(double) * 2 * (size_t)maxn);
  int *idx = tk_alloc(ctx, sizeof(int) * (size_t)maxn);
  int32_t *local = tk_alloc(ctx, sizeof(int32_t) * 3 * (size_t)maxn);
  if (!t.face_start || !t.corner_vertex || !t.face_polygon || (in->corner_uv && !t.corner_uv) ||
      (in->corner_normal && !t.corner_normal) || (in->face_material && !t.face_material) ||
      !pts || !idx || !local) {
    st = TK_ERR_NO_MEMORY;
    goto done;
  }
  int32_t tf = 0;
  for (int32_t f = 0; f < in->num_faces; f++) {
    int32_t first = in->face_start[f];
    int n = in->face_start[f + 1] - first;
    if (n == 3) {
      local[0] = 0, local[1] = 1, local[2] = 2;
    } else if (n > TK_EAR_CLIP_MAX) { /* clipping is quadratic: fan huge polygons */
      for (int k = 0; k < n - 2; k++) local[3 * k] = 0, local[3 * k + 1] = k + 1, local[3 * k + 2] = k + 2;
    } else {
      project_polygon(in, first, n, pts);
      ear_clip(n, pts, idx, local);
    }
    for (int k = 0; k < n - 2; k++, tf++) {
      t.face_start[tf] = tf * 3;
      t.face_polygon[tf] = in->face_polygon ? in->face_polygon[f] : f;
      if (t.face_material) t.face_material[tf] = in->face_material[f];
      for (int j = 0; j < 3; j++) {
        int32_t src = first + local[3 * k + j], dst = tf * 3 + j;
        t.corner_vertex[dst] = in->corner_vertex[src];
        if (t.corner_uv) memcpy(&t.corner_uv[2 * dst], &in->corner_uv[2 * src], 2 * sizeof(float));
        if (t.corner_normal)
          memcpy(&t.corner_normal[3 * dst], &in->corner_normal[3 * src], 3 * sizeof(float));
      }
    }
  }
  t.face_start[nt] = nc;
  t.num_polygons = in->num_polygons ? in->num_polygons : in->num_faces;
done:
  tk_free(ctx, pts);
  tk_free(ctx, idx);
  tk_free(ctx, local);
  if (st) {
    tk_free(ctx, t.face_start);
    tk_free(ctx, t.corner_vertex);
    tk_free(ctx, t.face_polygon);
    tk_free(ctx, t.corner_uv);
    tk_free(ctx, t.corner_normal);
    tk_free(ctx, t.face_material);
    return st;
  }
  /* t shares positions, materials and mtllib with in. Hand them over: copy
   * them when in stays alive, move them when in is out. */
  if (in == out) {
    tk_free(ctx, out->face_start);
    tk_free(ctx, out->corner_vertex);
    tk_free(ctx, out->face_polygon);
    tk_free(ctx, out->corner_uv);
    tk_free(ctx, out->corner_normal);
    tk_free(ctx, out->face_material);
    *out = t;
    return TK_OK;
  }
  t.positions = NULL;
  t.materials = NULL;
  t.num_materials = 0;
  t.mtllib = NULL;
  size_t pbytes = sizeof(float) * 3 * (size_t)in->num_vertices;
  t.positions = tk_alloc(ctx, pbytes);
  if (!t.positions) {
    tk_mesh_free(ctx, &t);
    return TK_ERR_NO_MEMORY;
  }
  memcpy(t.positions, in->positions, pbytes);
  if (copy_materials(ctx, in, &t)) {
    tk_mesh_free(ctx, &t);
    return TK_ERR_NO_MEMORY;
  }
  *out = t;
  return TK_OK;
}

