/* libFuzzer target: the OBJ reader, then triangulation, the half-edge
 * adjacency and vertex normals, on arbitrary bytes. */
#include "mtl.h"
#include "texkit/texkit.h"

#include <stdlib.h>
#include <string.h>

/* What any adjacency must hold (mesh.h): opposites mutual and reversed,
 * every corner of a kept face once in its vertex's ring. */
static void check_adjacency(const tk_mesh *m, const tk_adjacency *a) {
  int32_t kept = 0;
  for (int32_t c = 0; c < m->num_corners; c++) {
    const int32_t o = a->opposite[c];
    if (o >= 0 && (a->opposite[o] != c ||
                   m->corner_vertex[o] != m->corner_vertex[tk_corner_next(m, a, c)]))
      abort();
    kept += a->edge[c] >= 0;
  }
  if (a->ring_start[m->num_vertices] != kept) abort();
  for (int32_t v = 0; v < m->num_vertices; v++)
    for (int32_t i = a->ring_start[v]; i < a->ring_start[v + 1]; i++)
      if (m->corner_vertex[a->ring[i]] != v) abort();
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  tk_ctx ctx;
  tk_ctx_init(&ctx);
  ctx.log = tk_log_discard;
  ctx.max_bytes = 64u << 20;
  char *text = malloc(size + 1);
  if (!text) return 0;
  memcpy(text, data, size);
  text[size] = 0;
  tk_mesh m;
  if (tk__obj_parse(&ctx, "fuzz.obj", text, size, 0, &m) == TK_OK) {
    if (tk_mesh_validate(&ctx, &m) != TK_OK) abort(); /* the reader made a bad mesh */
    tk_adjacency a;
    if (tk_mesh_adjacency(&ctx, &m, 30.0, &a) == TK_OK) check_adjacency(&m, &a); /* polygons */
    tk_adjacency_free(&ctx, &a);
    if (tk_mesh_triangulate(&ctx, &m, &m) == TK_OK) {
      if (tk_mesh_validate(&ctx, &m) != TK_OK) abort();
      if (tk_mesh_adjacency(&ctx, &m, 60.0, &a) == TK_OK) check_adjacency(&m, &a);
      tk_adjacency_free(&ctx, &a);
      tk_mesh_normals(&ctx, &m, NULL);
    }
    tk_mesh_free(&ctx, &m);
  }
  free(text);
  return 0;
}
