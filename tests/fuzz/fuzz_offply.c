/* libFuzzer target: the OFF and PLY checks that run before OpenMesh sees a
 * file (offply.c), on arbitrary bytes: each must answer, in time linear in
 * the input, without reading outside it. */
#include "offply.h"
#include "texkit/texkit.h"

#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  tk_ctx ctx;
  tk_ctx_init(&ctx);
  ctx.log = NULL;
  /* an exact-size copy, so that ASan sees any read past the end */
  char *bytes = malloc(size ? size : 1);
  if (!bytes) return 0;
  memcpy(bytes, data, size);
  tk__mesh_counts counts;
  if (tk__off_check(&ctx, "fuzz.off", bytes, size, &counts) == TK_OK &&
      (counts.vertices < 0 || counts.faces < 0))
    abort();
  if (tk__ply_check(&ctx, "fuzz.ply", bytes, size, &counts) == TK_OK &&
      (counts.vertices < 0 || counts.faces < 0))
    abort();
  free(bytes);
  return 0;
}
