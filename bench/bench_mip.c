/* The in-memory mip chain: megapixels of level 0 per second, one core and
 * all cores, beside a memcpy of the chain's bytes (the bandwidth floor).
 * usage: bench_mip IMAGE [filter...] */
#include "bench_util.h" /* first: it sets _POSIX_C_SOURCE */
#include "bench_lut.h"
#include "texkit/texkit.h"

int tk__simd_level(void); /* internal: 0 baseline, 1 AVX2, 2 AVX-512 */

/* An allocator that keeps freed blocks and hands them out again (the
 * smallest cached block that fits, up to twice the size asked): the chain's
 * memory already paged in from the repetition before, as the LUT
 * reference's preallocated levels are. In this VM the first write to fresh
 * pages (the kernel zeroing huge pages) cost as much as the sRGB encoding
 * of levels 1-2 itself (perf). */
#include <pthread.h>
#define REUSE_MAX 128
typedef struct reuse_pool {
  pthread_mutex_t lock;
  void *block[REUSE_MAX];
  size_t size[REUSE_MAX];
  int n;
} reuse_pool;
static void *reuse_alloc(void *user, size_t size) {
  reuse_pool *p = user;
  void *got = NULL;
  pthread_mutex_lock(&p->lock);
  int best = -1;
  for (int i = 0; i < p->n; i++)
    if (p->size[i] >= size && p->size[i] <= 2 * size + 4096 && (best < 0 || p->size[i] < p->size[best])) best = i;
  if (best >= 0) got = p->block[best], p->block[best] = p->block[--p->n], p->size[best] = p->size[p->n];
  pthread_mutex_unlock(&p->lock);
  if (got) return got;
  char *b = aligned_alloc(64, 64 + ((size + 63) / 64) * 64);
  if (!b) return NULL;
  memcpy(b, &size, sizeof size);
  return b + 64;
}
static void reuse_free(void *user, void *ptr) {
  reuse_pool *p = user;
  if (!ptr) return;
  char *b = (char *)ptr - 64;
  size_t size;
  memcpy(&size, b, sizeof size);
  pthread_mutex_lock(&p->lock);
  if (p->n < REUSE_MAX) p->block[p->n] = ptr, p->size[p->n++] = size, b = NULL;
  pthread_mutex_unlock(&p->lock);
  free(b);
}

int main(int argc, char **argv) {
  if (argc < 2) return 2;
  tk_ctx ctx;
  tk_ctx_init(&ctx);
  tk_image img;
  if (tk_image_read(&ctx, argv[1], &img)) return 1;
  if (img.colorspace == TK_COLOR_UNKNOWN) img.colorspace = TK_COLOR_SRGB;
  double mp = (double)img.width * img.height / 1e6;
  /* the floor: every level's bytes read once and written once */
  size_t bytes = 0;
  for (int k = 0, n = tk_mip_level_count(img.width, img.height, 1); k < n; k++) {
    int32_t w, h;
    tk_mip_level_size(img.width, img.height, k, &w, &h);
    bytes += (size_t)w * h * img.channels * tk_format_size(img.format);
  }
  double floor = bench_memcpy_floor(bytes);
  static const char *levels[] = {"baseline", "AVX2", "AVX-512"};
  printf("%s: %dx%d x%d %s; chain %.1f MB, memcpy floor %.1f ms; SIMD %s\n", argv[1], img.width, img.height,
         img.channels, tk_format_name(img.format), bytes / 1e6, floor * 1e3, levels[tk__simd_level()]);
  printf("%-10s %8s %10s %10s %10s %10s\n", "filter", "threads", "ms", "MP/s", "MP/s/core", "x floor");
  const char *filters[] = {"box", "lanczos3", "kaiser"};
  int nf = argc > 2 ? argc - 2 : 3;
  for (int i = 0; i < nf; i++) {
    tk_mip_opts o;
    tk_mip_opts_init(&o);
    tk_mip_filter_parse(argc > 2 ? argv[2 + i] : filters[i], &o.filter);
    o.borrow_level0 = 1; /* as texmip: level 0 is the decoded input */
    const char *only = getenv("TK_BENCH_THREADS"); /* one thread count only */
    const int reps = getenv("TK_BENCH_REPS") ? atoi(getenv("TK_BENCH_REPS")) : 5; /* best of 5: this VM moves by 30-40% */
    for (int threads = only ? atoi(only) : 1; threads <= (only ? atoi(only) : 2); threads++) {
      ctx.threads = threads;
      tk_mip_chain c = {0};
      double t;
      BENCH_BEST(reps, t, { tk_mip_chain_free(&ctx, &c); tk_mip_build(&ctx, &img, &o, &c); });
      printf("%-10s %8d %10.1f %10.1f %10.1f %10.1f\n", tk_mip_filter_name(o.filter), threads, t * 1e3, mp / t,
             mp / t / threads, t / floor);
      tk_mip_chain_free(&ctx, &c);
      if (i == 0) { /* the first filter again, its memory reused between repetitions */
        static reuse_pool pool = {PTHREAD_MUTEX_INITIALIZER, {0}, {0}, 0};
        tk_ctx rc = ctx;
        rc.alloc = reuse_alloc, rc.free = reuse_free, rc.user = &pool;
        BENCH_BEST(reps, t, { tk_mip_chain_free(&rc, &c); tk_mip_build(&rc, &img, &o, &c); });
        printf("%-10s %8d %10.1f %10.1f %10.1f %10.1f   (memory reused, as lut-box's)\n", tk_mip_filter_name(o.filter),
               threads, t * 1e3, mp / t, mp / t / threads, t / floor);
        tk_mip_chain_free(&rc, &c);
      }
    }
  }
  /* the reference (issue 13): the scalar lookup-table loop, one thread,
   * for 8-bit RGBA sRGB inputs of even sides */
  if (img.format == TK_FORMAT_U8 && img.channels == 4 && !(img.width & 1) && !(img.height & 1)) {
    bench_lut t;
    bench_lut_init(&t);
    uint8_t *lv[32] = {0};
    int n = 0, ok = 1;
    for (int32_t w = img.width / 2, h = img.height / 2; w >= 1 && h >= 1 && n < 32; w /= 2, h /= 2, n++)
      ok &= (lv[n] = malloc((size_t)w * h * 4)) != NULL;
    const int reps = getenv("TK_BENCH_REPS") ? atoi(getenv("TK_BENCH_REPS")) : 5;
    double t_lut = 0;
    if (ok) {
      BENCH_BEST(reps, t_lut, bench_lut_chain(&t, img.data, img.width, img.height, lv));
      printf("%-10s %8d %10.1f %10.1f %10.1f %10.1f   (scalar LUT reference, -O3 -march=native)\n", "lut-box", 1,
             t_lut * 1e3, mp / t_lut, mp / t_lut, t_lut / floor);
    }
    for (int k = 0; k < n; k++) free(lv[k]);
  }
  tk_image_free(&ctx, &img);
  return 0;
}
