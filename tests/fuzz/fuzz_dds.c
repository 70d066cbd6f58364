/* libFuzzer target: the DDS header check (dds_read.c) on arbitrary bytes;
 * the file's size is the input's size, or, from the last 8 bytes of inputs
 * longer than a header, any size (a header claiming more or less). */
#include "internal_io.h"

#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  tk_ctx ctx;
  tk_ctx_init(&ctx);
  ctx.log = NULL;
  uint64_t file_size = size;
  if (size >= 156) memcpy(&file_size, data + size - 8, 8);
  (void)tk__dds_check_header(&ctx, "fuzz.dds", data, size < 148 ? size : 148, file_size);
  ctx.lenient = 1;
  (void)tk__dds_check_header(&ctx, "fuzz.dds", data, size < 148 ? size : 148, (uint64_t)size);
  return 0;
}
