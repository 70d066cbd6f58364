#define _POSIX_C_SOURCE 200809L
/* The peer in memory: stb_image_resize (v1, as Debian 12's libstb-dev ships
 * it) building the same chain: sRGB, alpha-weighted, box, cascaded.
 * usage: bench_stb IMAGE (8-bit RGBA) */
#define STB_IMAGE_RESIZE_IMPLEMENTATION
#include <stb/stb_image_resize.h>

#include "bench_util.h"
#include "texkit/texkit.h"

static void chain(const tk_image *img, unsigned char **levels, int n) {
  const unsigned char *src = img->data;
  int w = img->width, h = img->height;
  for (int k = 1; k < n; k++) {
    int nw = w > 1 ? w / 2 : 1, nh = h > 1 ? h / 2 : 1;
    stbir_resize_uint8_generic(src, w, h, 0, levels[k], nw, nh, 0, 4, 3, 0, STBIR_EDGE_CLAMP,
                               STBIR_FILTER_BOX, STBIR_COLORSPACE_SRGB, NULL);
    src = levels[k], w = nw, h = nh;
  }
}

int main(int argc, char **argv) {
  if (argc < 2) return 2;
  tk_image img;
  if (tk_image_read(NULL, argv[1], &img) || img.channels != 4 || img.format != TK_FORMAT_U8) return 1;
  int n = tk_mip_level_count(img.width, img.height, 1);
  unsigned char *levels[TK_MAX_LEVELS] = {0};
  for (int k = 1; k < n; k++) {
    int32_t w, h;
    tk_mip_level_size(img.width, img.height, k, &w, &h);
    levels[k] = malloc((size_t)w * h * 4);
    memset(levels[k], 0, (size_t)w * h * 4);
  }
  double t, mp = (double)img.width * img.height / 1e6;
  BENCH_BEST(3, t, chain(&img, levels, n));
  printf("%-10s %8d %10.1f %10.1f %10.1f   (stb_image_resize v1, sRGB alpha-weighted box)\n", "stb-box", 1,
         t * 1e3, mp / t, mp / t);
  for (int k = 1; k < n; k++) free(levels[k]);
  tk_image_free(NULL, &img);
  return 0;
}
