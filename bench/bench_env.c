/* Environment conversions in memory: a lat-long panorama to six GL faces
 * of a quarter of its width (bilinear), 1 and 2 threads, beside a memcpy of
 * the output's bytes (the floor); and texkit's own I/O of the same job (the
 * panorama read, one EXR of the output's total size written), the floor of
 * envbake end to end.  usage: bench_env PANORAMA.exr */
#include "bench_util.h"
#include "texkit/texkit.h"

int main(int argc, char **argv) {
  if (argc < 2) return 2;
  tk_ctx ctx;
  tk_ctx_init(&ctx);
  tk_image img;
  if (tk_image_read(&ctx, argv[1], &img)) return 1;
  tk_env src = {TK_ENV_LATLONG, {img}};
  const int32_t n = img.width / 4;
  const size_t out_bytes = (size_t)6 * n * n * img.channels * sizeof(float);
  const double floor = bench_memcpy_floor(out_bytes);
  printf("%s: %dx%d x%d %s -> 6 faces of %d^2 float; memcpy of the %.1f MB out: %.1f ms\n", argv[1], img.width,
         img.height, img.channels, tk_format_name(img.format), n, out_bytes / 1e6, floor * 1e3);
  for (int threads = 1; threads <= 2; threads++) {
    ctx.threads = threads;
    tk_env out = {0};
    double t;
    BENCH_BEST(3, t, { tk_env_free(&ctx, &out); tk_env_convert(&ctx, &src, TK_ENV_FACES, NULL, &out); });
    printf("lat-long -> faces, %d thread%s: %.1f ms, %.1f MP/s out, x%.1f the floor\n", threads, threads > 1 ? "s" : "",
           t * 1e3, 6.0 * n * n / t / 1e6, t / floor);
    tk_env_free(&ctx, &out);
  }
  ctx.threads = 2;
  tk_image all, again = {0};
  tk_image_alloc(&ctx, n, 6 * n, img.channels, TK_FORMAT_F32, &all);
  all.colorspace = TK_COLOR_LINEAR;
  double tr, tw;
  BENCH_BEST(3, tr, { tk_image_free(&ctx, &again); tk_image_read(&ctx, argv[1], &again); });
  tk_image_free(&ctx, &again);
  tk_write_opts wo;
  tk_write_opts_init(&wo);
  wo.format = img.format;
  BENCH_BEST(3, tw, tk_image_write(&ctx, "/tmp/bench_env_io.exr", &all, &wo));
  printf("I/O floor: read %.2f s + write %.1f MB of EXR %.2f s = %.2f s\n", tr, out_bytes / 1e6, tw, tr + tw);
  remove("/tmp/bench_env_io.exr");
  tk_image_free(&ctx, &all);
  tk_image_free(&ctx, &img);
  return 0;
}
