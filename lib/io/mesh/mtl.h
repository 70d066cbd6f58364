/* The MTL reader, for the OBJ reader and the fuzz target. Not installed. */
#ifndef TEXKIT_MTL_H
#define TEXKIT_MTL_H

#include "text.h"
#include "texkit/mesh.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Appends a material with MTL defaults (Kd 0.8, d 1, illum 2) named `name`
 * to mats (a tk__vec of tk_material); NULL when out of memory. */
TK_INTERNAL tk_material *tk__material_new(const tk_ctx *ctx, tk__vec *mats, const char *name);

/* Parses MTL text (modified in place), appending its materials to mats.
 * Texture paths are resolved against path's folder. */
TK_INTERNAL tk_status tk__mtl_parse(const tk_ctx *ctx, const char *path, char *text, size_t size,
                                    tk__vec *mats);

/* Parses OBJ text (modified in place) into *out; materials are read from the
 * MTL files it names when read_materials is set. The mesh keeps polygons. */
TK_INTERNAL tk_status tk__obj_parse(const tk_ctx *ctx, const char *path, char *text, size_t size,
                                    int read_materials, tk_mesh *out);

#ifdef __cplusplus
}
#endif
#endif
