/* Image I/O and conversion throughput, in process, beside a memcpy of the
 * same bytes. usage: bench_io [--read-only] IMAGE... */
#include "bench_util.h"
#include "texkit/texkit.h"

#if __has_include(<stb/stb_image.h>)
#define STB_IMAGE_IMPLEMENTATION
#define STBI_ONLY_PNG
#include <stb/stb_image.h>
#define HAVE_STB_IMAGE 1
#endif

/* texkit_io internals: the OpenImageIO reader, for PNG and EXR files side
 * by side with ours */
tk_status tk__oiio_read(const tk_ctx *ctx, const char *path, tk_image *out, int pixels);
tk_status tk__oiio_write(const tk_ctx *ctx, const char *path, const tk_image *image, const tk_write_opts *opts);

static long file_size(const char *path) {
  FILE *f = fopen(path, "rb");
  long n = -1;
  if (f && !fseek(f, 0, SEEK_END)) n = ftell(f);
  if (f) fclose(f);
  return n;
}

static int has_ext(const char *path, const char *ext) {
  const char *dot = strrchr(path, '.');
  return dot && !strcmp(dot, ext);
}

int main(int argc, char **argv) {
  tk_ctx ctx;
  tk_ctx_init(&ctx);
  printf("%-28s %-22s %9s %9s %9s\n", "input", "step", "ms", "MP/s", "x memcpy");
  int read_only = argc > 1 && !strcmp(argv[1], "--read-only");
  for (int i = 1 + read_only; i < argc; i++) {
    const char *name = strrchr(argv[i], '/') ? strrchr(argv[i], '/') + 1 : argv[i];
    tk_image img = {0}, lin = {0};
    double t;
    BENCH_BEST(3, t, { tk_image_free(&ctx, &img); if (tk_image_read(&ctx, argv[i], &img)) return 1; });
    double mp = (double)img.width * img.height / 1e6;
    size_t bytes = tk_image_row_bytes(&img) * (size_t)img.height;
    double floor = bench_memcpy_floor(bytes);
    printf("%-28s %-22s %9.1f %9.1f %9.1f\n", name, "read (decode)", t * 1e3, mp / t, t / floor);
    const int png = has_ext(argv[i], ".png");
    if ((png || has_ext(argv[i], ".exr")) && tk_io_has_images()) { /* the peers on the same file */
      tk_image o = {0};
      double to;
      BENCH_BEST(3, to, { tk_image_free(&ctx, &o); tk__oiio_read(&ctx, argv[i], &o, 1); });
      tk_image_free(&ctx, &o);
      printf("%-28s %-22s %9.1f %9.1f %9.1f   ours %.2fx faster\n", name, "read by OpenImageIO", to * 1e3, mp / to,
             to / floor, to / t);
#ifdef HAVE_STB_IMAGE
      if (png) {
        double ts;
        int sw, sh, sn;
        BENCH_BEST(3, ts, stbi_image_free(stbi_load(argv[i], &sw, &sh, &sn, 0)));
        printf("%-28s %-22s %9.1f %9.1f %9.1f   ours %.2fx faster\n", name, "read by stb_image", ts * 1e3, mp / ts,
               ts / floor, ts / t);
      }
#endif
    }
    if (read_only) {
      tk_image_free(&ctx, &img);
      continue;
    }
    if (img.colorspace == TK_COLOR_UNKNOWN) img.colorspace = TK_COLOR_SRGB;
    BENCH_BEST(3, t, { tk_image_free(&ctx, &lin);
      tk_image_convert_new(&ctx, &img, TK_FORMAT_F32, img.channels, TK_COLOR_LINEAR, img.alpha, &lin); });
    double floor_f = bench_memcpy_floor(tk_image_row_bytes(&lin) * (size_t)lin.height);
    printf("%-28s %-22s %9.1f %9.1f %9.1f\n", name, "convert (new buffer)", t * 1e3, mp / t, t / floor_f);
    BENCH_BEST(3, t, tk_image_convert(&ctx, &img, &lin));
    printf("%-28s %-22s %9.1f %9.1f %9.1f\n", name, "convert (into buffer)", t * 1e3, mp / t, t / floor_f);
    BENCH_BEST(1, t, tk_image_write(&ctx, "/tmp/bench_io_out.exr", &lin, NULL));
    printf("%-28s %-22s %9.1f %9.1f %9.1f\n", name, "write EXR (half, zip)", t * 1e3, mp / t, t / floor_f);
    BENCH_BEST(1, t, tk_image_write(&ctx, "/tmp/bench_io_out.png", &img, NULL));
    const long ours = file_size("/tmp/bench_io_out.png");
    printf("%-28s %-22s %9.1f %9.1f %9.1f   %.1f MB\n", name, "write PNG", t * 1e3, mp / t, t / floor, ours / 1e6);
    if (tk_io_has_images()) {
      double to;
      BENCH_BEST(1, to, tk__oiio_write(&ctx, "/tmp/bench_io_out.png", &img, NULL));
      printf("%-28s %-22s %9.1f %9.1f %9.1f   %.1f MB; ours %.2fx faster\n", name, "write PNG by OpenImageIO",
             to * 1e3, mp / to, to / floor, file_size("/tmp/bench_io_out.png") / 1e6, to / t);
    }
    tk_image_free(&ctx, &lin);
    tk_image_free(&ctx, &img);
  }
  remove("/tmp/bench_io_out.exr");
  remove("/tmp/bench_io_out.png");
  return 0;
}
