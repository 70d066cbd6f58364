/* The scalar lookup-table box chain of RGBA8 sRGB (bench_lut.c). */
#ifndef TK_BENCH_LUT_H
#define TK_BENCH_LUT_H
#include <stdint.h>

typedef struct bench_lut {
  float decode[256], weight[256];
  uint8_t encode[4096];
} bench_lut;

void bench_lut_init(bench_lut *t);
/* levels[k]: level k + 1 (w >> (k + 1) x h >> (k + 1) RGBA8), made from the one above. */
void bench_lut_chain(const bench_lut *t, const uint8_t *src, int w, int h, uint8_t **levels);
#endif
