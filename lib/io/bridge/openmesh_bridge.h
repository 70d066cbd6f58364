/* The OpenMesh bridge's internal entry points. Not installed. */
#ifndef TEXKIT_OPENMESH_BRIDGE_H
#define TEXKIT_OPENMESH_BRIDGE_H
#include "internal_io.h"
#include "texkit/mesh.h"
#ifdef __cplusplus
extern "C" {
#endif
/* OFF, PLY or STL into a polygon mesh (not triangulated). */
TK_INTERNAL tk_status tk__openmesh_read(const tk_ctx *ctx, const char *path, tk_mesh *out);

/* For the tests: the adjacency as OpenMesh's half-edge mesh sees it
 * (edge_face, edge_feature and the counts of *out; freed with
 * tk_adjacency_free). Faces that OpenMesh refuses (complex edges or
 * vertices) are attached with vertices of their own and counted in
 * *detached_faces; valence (num_vertices, may be NULL) gets each vertex's
 * number of neighbours. TK_ERR_NO_BRIDGE without OpenMesh. */
TK_INTERNAL tk_status tk__openmesh_adjacency(const tk_ctx *ctx, const tk_mesh *mesh,
                                             double feature_angle, tk_adjacency *out,
                                             int32_t *valence, int32_t *detached_faces);
/* For the tests: an OBJ read by OpenMesh's own reader (positions, faces,
 * u-v per corner from its halfedge texture coordinates), to check our
 * writer with a reader that is not ours. TK_ERR_NO_BRIDGE without OpenMesh. */
TK_INTERNAL tk_status tk__openmesh_read_obj(const tk_ctx *ctx, const char *path, tk_mesh *out);

/* For the tests: OpenMesh's area (sector) weighted unit normal of each
 * vertex (3 floats per vertex into out) of a mesh whose every face it
 * accepts (else TK_ERR_UNSUPPORTED). TK_ERR_NO_BRIDGE without OpenMesh. */
TK_INTERNAL tk_status tk__openmesh_vertex_normals(const tk_ctx *ctx, const tk_mesh *mesh, float *out);

#ifdef __cplusplus
}
#endif
#endif
