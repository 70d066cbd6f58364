/* The OpenMesh bridge's internal entry points. Not installed. */
#ifndef TEXKIT_OPENMESH_BRIDGE_H
#define TEXKIT_OPENMESH_BRIDGE_H
#include "internal_io.h"
#include "texkit/mesh.h"
#ifdef __cplusplus
extern "C" {
#endif
/* OFF, PLY or STL into a polygon mesh (not triangulated). */
tk_status tk__openmesh_read(const tk_ctx *ctx, const char *path, tk_mesh *out);
#ifdef __cplusplus
}
#endif
#endif
