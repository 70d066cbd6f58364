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
  /* texture paths, resolved against the MTL file's folder ('\' read as '/'),
   * NULL when absent */
  char *map_diffuse;     /* map_Kd */
  char *map_specular;    /* map_Ks */
  char *map_ambient;     /* map_Ka */
  char *map_shininess;   /* map_Ns */
  char *map_opacity;     /* map_d */
  char *map_bump;        /* map_Bump, bump */
  char *map_normal;      /* norm (a tangent-space normal map) */
  char *map_displacement;/* disp */
  char *map_reflection;  /* refl (sphere or cube environment map) */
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

/* Face adjacency: for each corner c of face f, the edge from corner c to the
 * next corner of f. edge_face[c] is the face across that edge, or -1 on a
 * boundary or an edge shared by more than two faces; edge_feature[c] is 1 when
 * the edge is a boundary, non-manifold, or its dihedral angle (between the
 * two faces' normals) is larger than the feature angle. */
typedef struct tk_adjacency {
  int32_t num_corners;
  int32_t *edge_face;
  uint8_t *edge_feature;
  int32_t num_edges;         /* distinct edges */
  int32_t num_boundary_edges;
  int32_t num_feature_edges; /* includes boundary and non-manifold edges */
  int32_t num_nonmanifold_edges;
  int32_t num_degenerate_faces; /* faces naming a vertex twice: left out, their
                                 * corners' edge_face -1 and edge_feature 1 */
} tk_adjacency;

TK_API void tk_adjacency_free(const tk_ctx *ctx, tk_adjacency *adj);

#ifdef __cplusplus
}
#endif
#endif
