/* libFuzzer target: the OBJ reader, then triangulation and the OBJ writer's
 * validation, on arbitrary bytes. */
#include "mtl.h"
#include "texkit/texkit.h"

#include <stdlib.h>
#include <string.h>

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
    if (tk_mesh_triangulate(&ctx, &m, &m) == TK_OK && tk_mesh_validate(&ctx, &m) != TK_OK) abort();
    tk_mesh_free(&ctx, &m);
  }
  free(text);
  return 0;
}
