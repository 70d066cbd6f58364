/* libFuzzer target: the MTL reader on arbitrary bytes. */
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
  tk__vec mats = {0};
  mats.elem = sizeof(tk_material);
  tk__mtl_parse(&ctx, "dir/fuzz.mtl", text, size, &mats);
  /* hand the materials to a mesh so tk_mesh_free frees them all */
  tk_mesh m = {0};
  m.materials = mats.data;
  m.num_materials = (int32_t)mats.count;
  tk_mesh_free(&ctx, &m);
  free(text);
  return 0;
}
