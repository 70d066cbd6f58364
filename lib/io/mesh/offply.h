/* OFF and PLY files checked before OpenMesh reads them (offply.c). Not
 * installed. */
#ifndef TEXKIT_OFFPLY_H
#define TEXKIT_OFFPLY_H

#include "internal_io.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct tk__mesh_counts {
  long long vertices, faces; /* as the header declares them */
  int binary;
} tk__mesh_counts;

/* Check the whole of an OFF / PLY file's bytes: a complete header, counts
 * the file's size can hold, and (ASCII OFF, every PLY) each face's vertex
 * indices in range. TK_ERR_BAD_FILE with a message starting with path. */
TK_INTERNAL tk_status tk__off_check(const tk_ctx *ctx, const char *path, const char *data, size_t size,
                                    tk__mesh_counts *out);
TK_INTERNAL tk_status tk__ply_check(const tk_ctx *ctx, const char *path, const char *data, size_t size,
                                    tk__mesh_counts *out);

#ifdef __cplusplus
}
#endif
#endif
