/* The bump stage in memory: a height map to encoded normals (what texbump
 * writes), each filter, 1 and 2 threads, beside a memcpy of the input's and
 * the output's bytes (the bandwidth floor); integration back to height; and
 * texkit's own I/O of the same files (read the height map, write its RGB8
 * normal map as PNG), the floor of texbump end to end.
 * usage: bench_bump HEIGHT_MAP */
#include "bench_util.h"
#include "texkit/texkit.h"


/* Process CPU seconds: beside the wall time, the figure a loaded machine
 * disturbs least (one thread's work is counted whether or not it waited). */
static double cpu_now(void) {
  struct timespec t;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return (double)t.tv_sec + (double)t.tv_nsec * 1e-9;
}

static tk_status normals_encoded(const tk_ctx *ctx, const tk_image *h, const tk_bump_opts *o, tk_format f,
                                 tk_image *out) {
  return tk_bump_normal_map(ctx, h, o, TK_NORMAL_RGB, f, out);
}

int main(int argc, char **argv) {
  if (argc < 2) return 2;
  tk_ctx ctx;
  tk_ctx_init(&ctx);
  tk_image h;
  if (tk_image_read(&ctx, argv[1], &h)) return 1;
  const double mp = (double)h.width * h.height / 1e6;
  const tk_format of = h.format == TK_FORMAT_U8 ? TK_FORMAT_U8 : TK_FORMAT_U16;
  const size_t in_bytes = tk_image_row_bytes(&h) * h.height, out_bytes = (size_t)h.width * h.height * 3 * tk_format_size(of);
  const double floor = bench_memcpy_floor(in_bytes + out_bytes);
  double cpu_floor = 1e30; /* the memcpy's CPU time, best of 5 */
  {
    char *a = malloc(in_bytes + out_bytes), *b = malloc(in_bytes + out_bytes);
    if (!a || !b) return 1;
    memset(a, 1, in_bytes + out_bytes), memset(b, 2, in_bytes + out_bytes);
    for (int r = 0; r < 5; r++) {
      const double t0 = cpu_now();
      memcpy(b, a, in_bytes + out_bytes);
      const double t = cpu_now() - t0;
      cpu_floor = t < cpu_floor ? t : cpu_floor;
    }
    free(a), free(b);
  }
  printf("%s: %dx%d x%d %s -> RGB %s normals; memcpy of %.1f MB in + out: %.1f ms\n", argv[1], h.width, h.height,
         h.channels, tk_format_name(h.format), tk_format_name(of), (in_bytes + out_bytes) / 1e6, floor * 1e3);
  printf("(memcpy CPU time %.1f ms; cpu ms: process CPU time, best of 3, against it in x cpu floor)\n",
         cpu_floor * 1e3);
  printf("%-14s %8s %10s %10s %10s %10s %12s\n", "filter", "threads", "ms", "MP/s", "x floor", "cpu ms",
         "x cpu floor");
  for (int f = 0; f < TK_BUMP_FILTER_COUNT; f++)
    for (int threads = 1; threads <= 2; threads++) {
      if (f && threads == 1) continue;
      tk_bump_opts o;
      tk_bump_opts_init(&o);
      o.filter = (tk_bump_filter)f;
      ctx.threads = threads;
      tk_image out = {0};
      double t, c = 1e30;
      BENCH_BEST(3, t, {
        tk_image_free(&ctx, &out);
        const double c0 = cpu_now();
        normals_encoded(&ctx, &h, &o, of, &out);
        const double dc = cpu_now() - c0;
        c = dc < c ? dc : c;
      });
      printf("%-14s %8d %10.1f %10.1f %10.1f %10.1f %12.1f\n", tk_bump_filter_name(o.filter), threads, t * 1e3,
             mp / t, t / floor, c * 1e3, c / cpu_floor);
      tk_image_free(&ctx, &out);
    }
  ctx.threads = 2;
  tk_bump_opts o;
  tk_bump_opts_init(&o);
  tk_image n = {0}, back = {0};
  normals_encoded(&ctx, &h, &o, of, &n);
  for (int tiling = 1; tiling >= 0; tiling--) {
    o.wrap_s = o.wrap_t = tiling ? TK_WRAP_REPEAT : TK_WRAP_CLAMP;
    double t, c = 1e30;
    BENCH_BEST(2, t, {
      tk_image_free(&ctx, &back);
      const double c0 = cpu_now();
      tk_bump_integrate(&ctx, &n, &o, &back);
      const double dc = cpu_now() - c0;
      c = dc < c ? dc : c;
    });
    printf("integrate (%s), 2 threads: %.2f s (CPU %.2f s)\n", tiling ? "tiling: periodic" : "not tiling: mirrored", t, c);
  }
  tk_image_free(&ctx, &back);
  /* the I/O floor: the height map read, and the RGB8 PNG texbump writes
   * (the normal map itself: a blank image of the size compresses 5x faster
   * and made the floor too low) */
  tk_image rgb8, again = {0};
  normals_encoded(&ctx, &h, &o, TK_FORMAT_U8, &rgb8);
  double tr, tw;
  BENCH_BEST(3, tr, { tk_image_free(&ctx, &again); tk_image_read(&ctx, argv[1], &again); });
  tk_image_free(&ctx, &again);
  BENCH_BEST(3, tw, tk_image_write(&ctx, "/tmp/bench_bump_io.png", &rgb8, NULL));
  printf("I/O floor: read %.2f s + write the RGB8 PNG %.2f s = %.2f s\n", tr, tw, tr + tw);
  remove("/tmp/bench_bump_io.png");
  tk_image_free(&ctx, &rgb8);
  tk_image_free(&ctx, &n);
  tk_image_free(&ctx, &h);
  return 0;
}
