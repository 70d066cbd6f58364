/* The fused 2:1 box: when both axes halve an even size, the two source rows
 * of an output row are decoded, analysed and filtered 256 texels at a time
 * in the first-level cache, and (sides divisible by 4) the next level's
 * rows are made from pairs of them, so the level between is never stored
 * in float. The arithmetic is the general path's (vsum, then hrow_4's). */
#include "mip_internal.h"

/* The horizontal 2:1 box of n output texels of 4 channels: 0 + w p[2x] +
 * w p[2x+1], as hrow_4 computes it. */
TK_INLINE void hbox2_4_body(const float *s, float *d, int32_t n, float w0, float w1) {
  int32_t x = 0;
  for (; x + 2 <= n; x += 2) {
    tk_v8f a = *(const tk_v8f *)(s + (size_t)x * 8), b = *(const tk_v8f *)(s + (size_t)x * 8 + 8);
    tk_v8f lo = __builtin_shufflevector(a, b, 0, 1, 2, 3, 8, 9, 10, 11);
    tk_v8f hi = __builtin_shufflevector(a, b, 4, 5, 6, 7, 12, 13, 14, 15);
    tk_v8f acc = {0, 0, 0, 0, 0, 0, 0, 0};
    acc += w0 * lo;
    acc += w1 * hi;
    *(tk_v8f *)(d + (size_t)x * 4) = acc;
  }
  for (; x < n; x++)
    for (int c = 0; c < 4; c++) {
      float acc = 0;
      acc += w0 * s[(size_t)x * 8 + c];
      acc += w1 * s[(size_t)x * 8 + 4 + c];
      d[(size_t)x * 4 + c] = acc;
    }
}
/* AVX-512: four outputs a vector, the same sums. */
TK_INLINE void hbox2_4_wide_body(const float *s, float *d, int32_t n, float w0, float w1) {
  int32_t x = 0;
  for (; x + 4 <= n; x += 4) {
    const tk_v16f a = *(const tk_v16f *)(s + (size_t)x * 8), b = *(const tk_v16f *)(s + (size_t)x * 8 + 16);
    const tk_v16f lo = __builtin_shufflevector(a, b, 0, 1, 2, 3, 8, 9, 10, 11, 16, 17, 18, 19, 24, 25, 26, 27);
    const tk_v16f hi = __builtin_shufflevector(a, b, 4, 5, 6, 7, 12, 13, 14, 15, 20, 21, 22, 23, 28, 29, 30, 31);
    tk_v16f acc = {0};
    acc += w0 * lo;
    acc += w1 * hi;
    *(tk_v16f *)(d + (size_t)x * 4) = acc;
  }
  if (x < n) hbox2_4_body(s + (size_t)x * 8, d + (size_t)x * 4, n - x, w0, w1);
}
TK_SIMD_VOID3(hbox2_4, hbox2_4_wide, (const float *s, float *d, int32_t n, float w0, float w1), (s, d, n, w0, w1))

/* RGB: the same sums as hbox2_n's, a loop the compiler vectorizes. */
TK_INLINE void hbox2_3_body(const float *restrict s, float *restrict d, int32_t n, float w0, float w1) {
  for (int32_t x = 0; x < n; x++) {
    float a = 0, b = 0, c = 0;
    a += w0 * s[6 * x], b += w0 * s[6 * x + 1], c += w0 * s[6 * x + 2];
    a += w1 * s[6 * x + 3], b += w1 * s[6 * x + 4], c += w1 * s[6 * x + 5];
    d[3 * x] = a, d[3 * x + 1] = b, d[3 * x + 2] = c;
  }
}
TK_SIMD_VOID(hbox2_3, (const float *restrict s, float *restrict d, int32_t n, float w0, float w1), (s, d, n, w0, w1))

/* The same for 1 to 3 channels: hrow_NC's arithmetic on contiguous taps. */
static void hbox2_n(const float *s, float *d, int32_t n, int nc, float w0, float w1) {
  for (int32_t x = 0; x < n; x++)
    for (int c = 0; c < nc; c++) {
      float acc = 0;
      acc += w0 * s[(size_t)(2 * x) * nc + c];
      acc += w1 * s[(size_t)(2 * x + 1) * nc + c];
      d[(size_t)x * nc + c] = acc;
    }
}

static void hbox2(const float *s, float *d, int32_t n, int nc) {
  if (nc == 4) hbox2_4(s, d, n, 0.5f, 0.5f);
  else if (nc == 3) hbox2_3(s, d, n, 0.5f, 0.5f);
  else hbox2_n(s, d, n, nc, 0.5f, 0.5f);
}

/* Whether an axis is the 2:1 box of an even size: output i reads 2i and
 * 2i + 1 with weights 1/2. */
int tk__is_box2(const tk__axis *a) {
  if (a->taps != 2 || a->src != 2 * a->dst) return 0;
  for (int32_t i = 0; i < a->dst; i++)
    if (a->first[i] != 2 * i || a->weight[2 * i] != 0.5f || a->weight[2 * i + 1] != 0.5f) return 0;
  return 1;
}

enum { PIECE = 256 }; /* source texels the fused box takes at a time */

size_t tk__box2_floats(int32_t src_width, int32_t dst_width) {
  const size_t wide = (size_t)(src_width > PIECE ? src_width : PIECE);
  return (size_t)PIECE * 4 * 3 + (size_t)dst_width * 4 * 3 + wide * 8;
}

/* tk__box2_rows's memory, carved from a thread's block of tk__box2_floats. */
typedef struct box2_mem {
  float *d[2];  /* a piece of each of the two source rows, decoded */
  float *v;     /* their vertical sum */
  float *l1[2]; /* fused: the pair of level rows the next level's row is made of */
  float *v1;    /* fused: the pair's vertical sum */
  float *conv;  /* finishing and conversion scratch */
} box2_mem;

static void box2_carve(float *mem, int nc, int32_t w1, int fused, box2_mem *b) {
  b->d[0] = mem, b->d[1] = mem + PIECE * nc, b->v = mem + 2 * PIECE * nc;
  b->l1[0] = b->v + PIECE * nc, b->l1[1] = b->l1[0] + (size_t)w1 * nc;
  b->v1 = b->l1[1] + (size_t)w1 * nc;
  b->conv = fused ? b->v1 + (size_t)w1 * nc : b->l1[0];
}

/* The 2:1 box in both axes from a decoded source, fused: the two source
 * rows of an output row are decoded, analysed and filtered a piece at a
 * time, so everything stays in the first-level cache. The same arithmetic
 * as the general path (decode, vsum, hrow_4), so the same bytes. */
void tk__box2_rows(const tk__level_job *j, int32_t y0, int32_t y1, int32_t own0, int32_t own1, float *mem) {
  const int nc = j->src->channels;
  const int32_t sw = j->src->width, w1 = j->dst->width;
  box2_mem b;
  box2_carve(mem, nc, w1, j->dst2 != NULL, &b);
  const size_t texel_bytes = (size_t)nc * tk_format_size(j->src->format);
  const float w[2] = {0.5f, 0.5f};
  for (int32_t y = y0; y < y1; y++) {
    const int32_t r[2] = {2 * y, 2 * y + 1};
    int own[2];
    tk__stats_acc acc[2];
    for (int i = 0; i < 2; i++) {
      own[i] = j->stats && r[i] >= own0 && r[i] < own1;
      memset(&acc[i], 0, sizeof acc[i]);
    }
    float *drow = j->dst2 ? b.l1[y & 1] : tk_image_row(j->dst, y);
    for (int32_t x0 = 0; x0 < sw; x0 += PIECE) {
      const int32_t m = sw - x0 < PIECE ? sw - x0 : PIECE;
      const float *rows[2];
      for (int i = 0; i < 2; i++) {
        const void *from = (const uint8_t *)tk_image_row(j->src, r[i]) + (size_t)x0 * texel_bytes;
        if ((rows[i] = tk__in_place(j, from, (size_t)m * nc))) {
          if (own[i]) tk__stats_add(j, rows[i], m, &acc[i]);
          continue;
        }
        float *d = b.d[i];
        tk__conv_row(j->decode, from, d, (size_t)m, b.conv);
        acc[i].bad += tk__fix_values(j, d, (size_t)m * nc, own[i]);
        if (own[i]) tk__stats_add(j, d, m, &acc[i]);
        tk__map_normals(j, d, m);
        rows[i] = d;
      }
      tk__vrow(rows, w, 2, (size_t)m * nc, b.v, 0);
      hbox2(b.v, drow + (size_t)(x0 / 2) * nc, m / 2, nc);
    }
    for (int i = 0; i < 2; i++)
      if (own[i]) tk__stats_finish(j, &acc[i], &j->stats[r[i]]);
    if (!j->dst2) {
      tk__finish_row(j, y, b.conv);
      continue;
    }
    /* fused: the level's row finished from the buffer, and every second
     * row the next level's row from the pair (as the general path makes it
     * from the stored level: vsum, then hrow_4's arithmetic) */
    tk__finish_row_at(j, drow, w1, tk_image_row(j->out, y), b.conv);
    if (y & 1) {
      const float *pair[2] = {b.l1[0], b.l1[1]};
      const int32_t z = y / 2;
      tk__vrow(pair, w, 2, (size_t)w1 * nc, b.v1, 0);
      float *row2 = tk_image_row(j->dst2, z);
      hbox2(b.v1, row2, j->dst2->width, nc);
      tk__finish_row_at(j, row2, j->dst2->width, tk_image_row(j->out2, z), b.conv);
    }
  }
}

