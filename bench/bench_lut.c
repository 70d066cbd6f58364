/* The reference of issue 13's speed goal: a plain scalar box chain of an
 * RGBA8 sRGB image with lookup tables, as one would write it without SIMD
 * (built -O3 -march=native): a 256-entry decode table (sRGB code -> linear
 * float), alpha weights (code / 255), 2x2 sums of premultiplied colour and
 * of alpha, colour divided by the alpha sum, and a 4096-entry encode table
 * (linear in [0, 1] -> sRGB code, nearest of 4096 steps: not exact, which
 * is the reference's licence). Each level from the 8-bit level above, even
 * sides only (a power-of-two input). Not the library's code: the yardstick
 * the chain is measured against (bench_mip). */
#include "bench_lut.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static float srgb_decode(float c) { return c <= 0.04045f ? c / 12.92f : powf((c + 0.055f) / 1.055f, 2.4f); }
static float srgb_encode(float l) { return l <= 0.0031308f ? l * 12.92f : 1.055f * powf(l, 1 / 2.4f) - 0.055f; }

void bench_lut_init(bench_lut *t) {
  for (int i = 0; i < 256; i++) t->decode[i] = srgb_decode(i / 255.0f), t->weight[i] = i / 255.0f;
  for (int i = 0; i < 4096; i++) {
    const float v = srgb_encode(i / 4095.0f) * 255 + 0.5f;
    t->encode[i] = (uint8_t)(v > 255 ? 255 : v);
  }
}

/* dst (w/2 x h/2 RGBA8) from src (w x h RGBA8). */
static void level(const bench_lut *t, const uint8_t *src, int w, int h, uint8_t *dst) {
  const int dw = w / 2, dh = h / 2;
  for (int y = 0; y < dh; y++) {
    const uint8_t *r0 = src + (size_t)(2 * y) * w * 4, *r1 = r0 + (size_t)w * 4;
    uint8_t *d = dst + (size_t)y * dw * 4;
    for (int x = 0; x < dw; x++, r0 += 8, r1 += 8, d += 4) {
      const float a0 = t->weight[r0[3]], a1 = t->weight[r0[7]], a2 = t->weight[r1[3]], a3 = t->weight[r1[7]];
      const float as = a0 + a1 + a2 + a3, inv = as > 0 ? 1.0f / as : 0.0f;
      for (int c = 0; c < 3; c++) {
        const float v = (t->decode[r0[c]] * a0 + t->decode[r0[4 + c]] * a1 + t->decode[r1[c]] * a2 +
                         t->decode[r1[4 + c]] * a3) * inv;
        d[c] = t->encode[(int)(v * 4095 + 0.5f)];
      }
      d[3] = (uint8_t)(as * (255.0f / 4) + 0.5f);
    }
  }
}

void bench_lut_chain(const bench_lut *t, const uint8_t *src, int w, int h, uint8_t **levels) {
  for (int k = 0; w > 1 && h > 1; k++, w /= 2, h /= 2) {
    level(t, src, w, h, levels[k]);
    src = levels[k];
  }
}
