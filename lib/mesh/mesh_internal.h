/* Internals of lib/mesh shared with texkit_io (tk__ names). Not installed.
 * What texkit_io uses is inline: the core's tk__ symbols are hidden. */
#ifndef TEXKIT_MESH_INTERNAL_H
#define TEXKIT_MESH_INTERNAL_H

#include "internal.h"
#include "texkit/mesh.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Marks the faces that name a vertex more than once (`f 1 2 2`, `f 1 1 1`,
 * a quad `1 2 1 3`): they have no area and no consistent edges, so the
 * adjacency leaves them out. flags (num_faces bytes, may be NULL) gets 1 for
 * each such face; *count their number. Linear in the corners (one stamp per
 * vertex). The mesh must be valid (tk_mesh_validate). */
static inline tk_status tk__mesh_degenerate_faces(const tk_ctx *ctx, const tk_mesh *m,
                                                  uint8_t *flags, int32_t *count) {
  *count = 0;
  /* stamp[v] = 1 + the last face that named v */
  int32_t *stamp = (int32_t *)tk_calloc(ctx, (size_t)m->num_vertices + 1, sizeof(int32_t));
  if (!stamp) return TK_ERR_NO_MEMORY;
  for (int32_t f = 0; f < m->num_faces; f++) {
    int bad = 0;
    for (int32_t c = m->face_start[f]; c < m->face_start[f + 1]; c++) {
      const int32_t v = m->corner_vertex[c];
      bad |= stamp[v] == f + 1;
      stamp[v] = f + 1;
    }
    if (flags) flags[f] = (uint8_t)bad;
    *count += bad;
  }
  tk_free(ctx, stamp);
  return TK_OK;
}

/* Frees a material's name and map paths (not the struct). */
static inline void tk__material_free_strings(const tk_ctx *ctx, tk_material *m) {
  tk_free(ctx, m->name);
#define TK_FREE_MAP_(field, key, alias1, alias2) tk_free(ctx, m->field);
  TK_MATERIAL_MAPS(TK_FREE_MAP_)
#undef TK_FREE_MAP_
}

/* Newell's normal of face f, not normalized: its length is twice the area of
 * a planar polygon. */
static inline void tk__face_normal(const tk_mesh *m, int32_t f, double n[3]) {
  n[0] = n[1] = n[2] = 0;
  const int32_t a = m->face_start[f], b = m->face_start[f + 1];
  for (int32_t c = a; c < b; c++) {
    const float *p = &m->positions[3 * (size_t)m->corner_vertex[c]];
    const float *q = &m->positions[3 * (size_t)m->corner_vertex[c + 1 < b ? c + 1 : a]];
    n[0] += ((double)p[1] - q[1]) * ((double)p[2] + q[2]);
    n[1] += ((double)p[2] - q[2]) * ((double)p[0] + q[0]);
    n[2] += ((double)p[0] - q[0]) * ((double)p[1] + q[1]);
  }
}

#ifdef __cplusplus
}
#endif
#endif
