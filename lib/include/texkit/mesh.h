/* texkit/mesh.h - polygon meshes, materials, triangulation, adjacency.
 *
 * A tk_mesh is plain arrays. Faces are polygons of 3 or more corners; the
 * corners of face f are face_start[f] .. face_start[f+1]-1, in the file's
 * (counter-clockwise = front) order. Each corner names its vertex and may
 * carry its own u-v and normal, so seams and hard edges are kept exactly as
 * an OBJ file writes them. After triangulation every face is a triangle and
 * face_polygon[f] says which polygon of the source it came from.
 *
 * Texture space: u to the right, v up, (0,0) at the lower-left of the image
 * as displayed (OpenGL and OBJ).
 *
 * Every array is allocated through the context given to the reader and freed
 * by tk_mesh_free() with the same context. */
#ifndef TEXKIT_MESH_H
#define TEXKIT_MESH_H

#include "base.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The texture maps of a material, listed once: X(field, MTL keyword
 * written, another keyword read, a third keyword read), "" for none. Paths
 * are resolved against the MTL file's folder ('\' read as '/'), NULL when
 * absent. */
#define TK_MATERIAL_MAPS(X)                                                     \
  X(map_diffuse, "map_Kd", "", "")                                              \
  X(map_specular, "map_Ks", "", "")                                             \
  X(map_ambient, "map_Ka", "", "")                                              \
  X(map_shininess, "map_Ns", "", "")                                            \
  X(map_opacity, "map_d", "", "")                                               \
  X(map_emission, "map_Ke", "", "")                                             \
  X(map_bump, "map_Bump", "map_bump", "bump")                                   \
  X(map_normal, "norm", "map_Kn", "")          /* a tangent-space normal map */ \
  X(map_displacement, "disp", "map_disp", "")                                   \
  X(map_reflection, "refl", "map_refl", "")    /* -type sphere (the default) */ \
  /* refl -type cube_*: a cube's six faces, GL's +X -X +Y -Y; front is -Z \
   * (what a viewer looking down -Z has in front), back +Z */                  \
  X(map_refl_cube_right, "refl -type cube_right", "", "")                      \
  X(map_refl_cube_left, "refl -type cube_left", "", "")                        \
  X(map_refl_cube_top, "refl -type cube_top", "", "")                          \
  X(map_refl_cube_bottom, "refl -type cube_bottom", "", "")                    \
  X(map_refl_cube_back, "refl -type cube_back", "", "")                        \
  X(map_refl_cube_front, "refl -type cube_front", "", "")

typedef struct tk_material {
  char *name;            /* as after `newmtl` (may be empty, may hold spaces) */
  float ambient[3];      /* Ka, linear 0..1 */
  float diffuse[3];      /* Kd */
  float specular[3];     /* Ks */
  float emission[3];     /* Ke */
  float shininess;       /* Ns, Phong exponent */
  float opacity;         /* d, or 1 - Tr; 1 = opaque */
  float ior;             /* Ni */
  int illum;             /* illumination model number */
  float bump_scale;      /* -bm of the bump map; 1 when not given */
#define TK_MATERIAL_MAP_FIELD_(field, key, alias1, alias2) char *field;
  TK_MATERIAL_MAPS(TK_MATERIAL_MAP_FIELD_)
#undef TK_MATERIAL_MAP_FIELD_
} tk_material;

typedef struct tk_mesh {
  int32_t num_vertices;
  float *positions;      /* 3 per vertex */
  int32_t num_faces;
  int32_t *face_start;   /* num_faces + 1 offsets into the corner arrays */
  int32_t num_corners;
  int32_t *corner_vertex;/* vertex of each corner */
  float *corner_uv;      /* 2 per corner, or NULL */
  float *corner_normal;  /* 3 per corner (not necessarily unit), or NULL */
  int32_t *face_material;/* material of each face, -1 for none; NULL if none */
  int32_t *face_polygon; /* source polygon of each face */
  int32_t num_polygons;  /* polygons in the source file */
  int32_t num_materials;
  tk_material *materials;
  char *mtllib;          /* path of the MTL file read, or NULL */
} tk_mesh;

/* Frees every array and string of the mesh and clears it; accepts NULL. */
TK_API void tk_mesh_free(const tk_ctx *ctx, tk_mesh *mesh);

/* TK_OK when every index is in range and the offsets increase; a message
 * names the first bad face. */
TK_API tk_status tk_mesh_validate(const tk_ctx *ctx, const tk_mesh *mesh);

/* Replaces every polygon by triangles (ear clipping in the polygon's own
 * plane, so concave polygons are cut correctly; a fan for what is left of a
 * polygon too degenerate to clip, and for polygons of over 4096 corners). Corner attributes follow their corners; face_material
 * and face_polygon are kept. Borrows in, allocates *out (freed by the caller
 * with tk_mesh_free); in and out may be the same mesh. */
TK_API tk_status tk_mesh_triangulate(const tk_ctx *ctx, const tk_mesh *in,
                                     tk_mesh *out);

/* Smallest and largest position in each axis (zeros for no vertices). */
TK_API void tk_mesh_bounds(const tk_mesh *mesh, float lo[3], float hi[3]);

/* ---- adjacency: half-edges ---------------------------------------------
 *
 * Each corner c of face f stands for the half-edge from c's vertex to the
 * vertex of the next corner of f (tk_corner_next). Two half-edges are
 * opposite (twins) when they join the same two vertices in opposite
 * directions and no other half-edge joins them: the edge is then interior
 * (manifold). An edge with one half-edge is a boundary. An edge with more
 * than two half-edges (three faces on an edge, a duplicated face), or with
 * two in the same direction (neighbours of opposite orientation), is
 * non-manifold: the surface is cut along it, so none of its half-edges has
 * an opposite and each face keeps it as an edge of its own.
 *
 * Faces that name a vertex twice (`f 1 2 2`) are left out (degenerate).
 *
 * One-rings: the corners at vertex v are ring[ring_start[v] ..
 * ring_start[v+1]-1], grouped in fans; inside a fan each corner is followed
 * by the next face counter-clockwise around v seen from the front
 * (tk_corner_ring_next: the opposite of the corner's incoming half-edge). A
 * manifold vertex has one fan (closed inside the surface, open on a
 * boundary); where the cut non-manifold edges or a pinch meet (two cones
 * touching at their tips), a vertex has several fans, counted in
 * num_nonmanifold_vertices. Isolated vertices have no corners.
 *
 * Built in time linear in the corners (a hash of the edges' vertex pairs,
 * then counting sorts), by tk_mesh_adjacency in texkit_core: no OpenMesh. */
typedef struct tk_adjacency {
  int32_t num_corners;
  int32_t *edge_face;        /* per corner: the face across its edge, -1 when the
                              * edge has no opposite half-edge */
  uint8_t *edge_feature;     /* per corner: 1 when its edge is a boundary,
                              * non-manifold, or the angle between the two faces'
                              * normals is larger than the feature angle */
  int32_t num_edges;         /* distinct edges (vertex pairs) */
  int32_t num_boundary_edges;
  int32_t num_feature_edges; /* includes boundary and non-manifold edges */
  int32_t num_nonmanifold_edges;
  int32_t num_degenerate_faces; /* faces naming a vertex twice: left out, their
                                 * corners' edge_face -1, edge_feature 1, edge -1 */
  int32_t num_vertices;
  int32_t *opposite;         /* per corner: the opposite half-edge (a corner of
                              * edge_face), -1 when none */
  int32_t *edge;             /* per corner: its edge, 0..num_edges-1 (-1: degenerate) */
  int32_t *corner_face;      /* per corner: its face */
  int32_t *ring_start;       /* num_vertices + 1 offsets into ring */
  int32_t *ring;             /* the corners at each vertex, fan by fan */
  int32_t num_nonmanifold_vertices; /* vertices whose corners form several fans */
  int32_t num_isolated_vertices;    /* vertices no face uses */
} tk_adjacency;

/* Builds the adjacency of a valid mesh (polygons or triangles, as it holds
 * them). feature_angle in degrees, 0..180. Refuses (TK_ERR_INVALID_ARG, with
 * a message) an invalid mesh, a feature angle out of range or NaN, and
 * non-finite positions. Borrows mesh; *out is allocated through ctx, freed
 * with tk_adjacency_free(). */
TK_API tk_status tk_mesh_adjacency(const tk_ctx *ctx, const tk_mesh *mesh,
                                   double feature_angle, tk_adjacency *out);

/* The corner after / before c in its face. */
static inline int32_t tk_corner_next(const tk_mesh *m, const tk_adjacency *a, int32_t c) {
  const int32_t f = a->corner_face[c];
  return c + 1 < m->face_start[f + 1] ? c + 1 : m->face_start[f];
}
static inline int32_t tk_corner_prev(const tk_mesh *m, const tk_adjacency *a, int32_t c) {
  const int32_t f = a->corner_face[c];
  return c > m->face_start[f] ? c - 1 : m->face_start[f + 1] - 1;
}
/* The corner at the same vertex in the next face counter-clockwise (seen
 * from the front), or -1 at the end of an open fan. */
static inline int32_t tk_corner_ring_next(const tk_mesh *m, const tk_adjacency *a, int32_t c) {
  return a->opposite[tk_corner_prev(m, a, c)];
}

TK_API void tk_adjacency_free(const tk_ctx *ctx, tk_adjacency *adj);

/* ---- vertex normals -----------------------------------------------------
 *
 * A normal per corner, averaged from the faces around the corner's vertex
 * that are joined to it by smooth edges: an edge whose two faces' normals
 * differ by more than the crease angle is kept hard, and so are boundary and
 * non-manifold edges (the fans of the adjacency, split at hard edges). Each
 * face counts by the angle of its corner at the vertex (Thürmer and Wüthrich's
 * angle weighting: a vertex's normal does not change when a face next to it
 * is cut into more triangles), or by its area when asked. Face normals are
 * Newell's (exact for planar polygons). A corner whose faces have no area
 * gets its own face's normal, or (0,0,0) when that has none either; corners
 * of degenerate faces (a vertex named twice) get their face's normal. */
typedef enum tk_normal_weight {
  TK_NORMALS_BY_ANGLE = 0, /* the corner's angle (default) */
  TK_NORMALS_BY_AREA = 1   /* the face's area (OpenMesh's calc_vertex_normal_correct) */
} tk_normal_weight;

typedef struct tk_normals_opts {
  uint32_t size;          /* sizeof(tk_normals_opts), set by tk_normals_opts_init */
  double crease_angle;    /* degrees, 0..180: faces meeting at more keep a hard
                           * edge; 0 means the default, 30 (to keep every edge
                           * between non-coplanar faces hard, use a tiny value) */
  tk_normal_weight weight;
  int keep_file_normals;  /* 1: the mesh's own corner normals stay; only corners
                           * without one (0,0,0) get computed ones */
} tk_normals_opts;

static inline void tk_normals_opts_init(tk_normals_opts *opts) { tk_opts_init(opts, sizeof *opts); }

/* Computes unit corner normals into mesh->corner_normal (allocated through
 * ctx when the mesh has none; replaced otherwise). opts may be NULL (the
 * defaults). Refuses an invalid mesh, non-finite positions and bad options
 * (TK_ERR_INVALID_ARG, with a message naming the option). Deterministic. */
TK_API tk_status tk_mesh_normals(const tk_ctx *ctx, tk_mesh *mesh, const tk_normals_opts *opts);

/* Tangent frames for tangent-space normal maps, 4 floats per corner into
 * out (the caller's, 4 * num_corners): a unit tangent t perpendicular to
 * the corner's normal n, along increasing u, and w = +1 or -1, the sign of
 * the face's u-v orientation; the bitangent is w (n x t). Built as
 * MikkTSpace builds them (so maps baked by other tools look right): each
 * face's dp/du, made perpendicular to each corner normal and weighted by
 * the corner's angle, summed over the corners that share a vertex, a
 * normal, a u-v and an orientation (a mirrored u-v seam keeps two frames).
 * MikkTSpace also splits a group whose tangents differ by more than a
 * threshold; this does not. Needs u-v and corner normals. Deterministic. */
TK_API tk_status tk_mesh_tangents(const tk_ctx *ctx, const tk_mesh *mesh, float *out);

#ifdef __cplusplus
}
#endif
#endif
