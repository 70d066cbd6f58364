/* libFuzzer target: the scene-file parser (lib/raster/scene.c) on arbitrary bytes. */
#include "texkit/texkit.h"

#include <stdint.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  tk_ctx ctx;
  tk_ctx_init(&ctx);
  ctx.log = tk_log_discard;
  ctx.max_bytes = 64u << 20;
  tk_raster_scene s;
  if (tk_raster_scene_parse(&ctx, "dir/fuzz.scene", (const char *)data, size, NULL, &s) == TK_OK)
    tk_raster_scene_free(&ctx, &s);
  return 0;
}
