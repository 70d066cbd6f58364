/* SHA-1 (FIPS 180-4) of an image's pixels, for the "oiio:SHA-1" fingerprint
 * that OpenImageIO's texture system uses to find duplicate textures: the
 * bytes of every row as stored, top to bottom, as OpenImageIO's
 * computePixelHashSHA1 hashes a whole image (the tests compare the two).
 * With the processor's SHA instructions when it has them (about 2 GB/s
 * here against 0.4 GB/s in plain C). */
#include "internal_io.h"

#include <stdio.h>
#include <string.h>

typedef struct sha1 {
  uint32_t h[5];
  uint64_t bytes;
  uint8_t block[64];
  size_t used;
} sha1;

static uint32_t rol(uint32_t x, int n) { return x << n | x >> (32 - n); }

/* The compression function on n blocks, in plain C: 80 rounds over a
 * 16-word rolling message schedule. */
static void blocks_plain(uint32_t h[5], const uint8_t *p, size_t n) {
  for (; n; n--, p += 64) {
    uint32_t w[16];
    for (int i = 0; i < 16; i++)
      w[i] = (uint32_t)p[4 * i] << 24 | (uint32_t)p[4 * i + 1] << 16 | (uint32_t)p[4 * i + 2] << 8 | p[4 * i + 3];
    uint32_t a = h[0], b = h[1], c = h[2], d = h[3], e = h[4];
    for (int i = 0; i < 80; i++) {
      if (i >= 16) w[i & 15] = rol(w[(i + 13) & 15] ^ w[(i + 8) & 15] ^ w[(i + 2) & 15] ^ w[i & 15], 1);
      uint32_t f, k;
      if (i < 20) f = d ^ (b & (c ^ d)), k = 0x5a827999u;
      else if (i < 40) f = b ^ c ^ d, k = 0x6ed9eba1u;
      else if (i < 60) f = (b & c) | (d & (b | c)), k = 0x8f1bbcdcu;
      else f = b ^ c ^ d, k = 0xca62c1d6u;
      const uint32_t t = rol(a, 5) + f + e + k + w[i & 15];
      e = d, d = c, c = rol(b, 30), b = a, a = t;
    }
    h[0] += a, h[1] += b, h[2] += c, h[3] += d, h[4] += e;
  }
}

#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
#include <cpuid.h>
#include <immintrin.h>
#define HAVE_SHA_NI_CODE 1

/* The same with the processor's SHA instructions (four rounds each), as
 * Intel describes their use: rounds in groups of four, message words made
 * four at a time by msg1 / xor / msg2, the fifth state word in e0 / e1. */
#define SHA_GROUP(i, F, ecur, enext, ma, mb, mc, md)                            \
  ecur = _mm_sha1nexte_epu32(ecur, ma);                                          \
  enext = abcd;                                                                  \
  if ((i) >= 3 && (i) <= 18) mb = _mm_sha1msg2_epu32(mb, ma);                    \
  abcd = _mm_sha1rnds4_epu32(abcd, ecur, F);                                      \
  if ((i) >= 1 && (i) <= 16) md = _mm_sha1msg1_epu32(md, ma);                    \
  if ((i) >= 2 && (i) <= 17) mc = _mm_xor_si128(mc, ma);

__attribute__((target("sha,sse4.1"))) static void blocks_ni(uint32_t h[5], const uint8_t *p, size_t n) {
  const __m128i swap = _mm_set_epi64x(0x0001020304050607LL, 0x08090a0b0c0d0e0fLL);
  __m128i abcd = _mm_shuffle_epi32(_mm_loadu_si128((const __m128i *)(const void *)h), 0x1b);
  __m128i e0 = _mm_set_epi32((int)h[4], 0, 0, 0), e1;
  for (; n; n--, p += 64) {
    const __m128i abcd0 = abcd, e00 = e0;
    __m128i m0 = _mm_shuffle_epi8(_mm_loadu_si128((const __m128i *)(const void *)p), swap);
    __m128i m1 = _mm_shuffle_epi8(_mm_loadu_si128((const __m128i *)(const void *)(p + 16)), swap);
    __m128i m2 = _mm_shuffle_epi8(_mm_loadu_si128((const __m128i *)(const void *)(p + 32)), swap);
    __m128i m3 = _mm_shuffle_epi8(_mm_loadu_si128((const __m128i *)(const void *)(p + 48)), swap);
    e0 = _mm_add_epi32(e0, m0); /* group 0: the first words need no "next e" */
    e1 = abcd;
    abcd = _mm_sha1rnds4_epu32(abcd, e0, 0);
    SHA_GROUP(1, 0, e1, e0, m1, m2, m3, m0)
    SHA_GROUP(2, 0, e0, e1, m2, m3, m0, m1)
    SHA_GROUP(3, 0, e1, e0, m3, m0, m1, m2)
    SHA_GROUP(4, 0, e0, e1, m0, m1, m2, m3)
    SHA_GROUP(5, 1, e1, e0, m1, m2, m3, m0)
    SHA_GROUP(6, 1, e0, e1, m2, m3, m0, m1)
    SHA_GROUP(7, 1, e1, e0, m3, m0, m1, m2)
    SHA_GROUP(8, 1, e0, e1, m0, m1, m2, m3)
    SHA_GROUP(9, 1, e1, e0, m1, m2, m3, m0)
    SHA_GROUP(10, 2, e0, e1, m2, m3, m0, m1)
    SHA_GROUP(11, 2, e1, e0, m3, m0, m1, m2)
    SHA_GROUP(12, 2, e0, e1, m0, m1, m2, m3)
    SHA_GROUP(13, 2, e1, e0, m1, m2, m3, m0)
    SHA_GROUP(14, 2, e0, e1, m2, m3, m0, m1)
    SHA_GROUP(15, 3, e1, e0, m3, m0, m1, m2)
    SHA_GROUP(16, 3, e0, e1, m0, m1, m2, m3)
    SHA_GROUP(17, 3, e1, e0, m1, m2, m3, m0)
    SHA_GROUP(18, 3, e0, e1, m2, m3, m0, m1)
    SHA_GROUP(19, 3, e1, e0, m3, m0, m1, m2)
    e0 = _mm_sha1nexte_epu32(e0, e00);
    abcd = _mm_add_epi32(abcd, abcd0);
  }
  _mm_storeu_si128((__m128i *)(void *)h, _mm_shuffle_epi32(abcd, 0x1b));
  h[4] = (uint32_t)_mm_extract_epi32(e0, 3);
}

static int cpu_has_sha_ni(void) {
  unsigned a, b, c, d;
  if (!__get_cpuid(1, &a, &b, &c, &d) || !(c & bit_SSE4_1) || !(c & bit_SSSE3)) return 0;
  if (!__get_cpuid_count(7, 0, &a, &b, &c, &d)) return 0;
  return (b >> 29) & 1;
}
#endif

/* -1: not yet known; then 1 when the SHA instructions are used */
static int use_ni = -1;

int tk__sha1_accel(int on) {
  int was = use_ni < 0 ? 0 : use_ni;
#ifdef HAVE_SHA_NI_CODE
  if (use_ni < 0) was = cpu_has_sha_ni();
  use_ni = on && cpu_has_sha_ni();
#else
  (void)on;
  use_ni = 0;
#endif
  return was;
}

static void sha1_blocks(uint32_t h[5], const uint8_t *p, size_t n) {
#ifdef HAVE_SHA_NI_CODE
  if (use_ni < 0) use_ni = cpu_has_sha_ni(); /* the same answer from any thread */
  if (use_ni) {
    blocks_ni(h, p, n);
    return;
  }
#endif
  blocks_plain(h, p, n);
}

static void sha1_init(sha1 *s) {
  static const uint32_t h0[5] = {0x67452301u, 0xefcdab89u, 0x98badcfeu, 0x10325476u, 0xc3d2e1f0u};
  memcpy(s->h, h0, sizeof h0);
  s->bytes = 0, s->used = 0;
}

static void sha1_add(sha1 *s, const void *data, size_t n) {
  const uint8_t *p = data;
  s->bytes += n;
  if (s->used) {
    size_t take = 64 - s->used < n ? 64 - s->used : n;
    memcpy(s->block + s->used, p, take);
    s->used += take, p += take, n -= take;
    if (s->used < 64) return;
    sha1_blocks(s->h, s->block, 1);
    s->used = 0;
  }
  sha1_blocks(s->h, p, n / 64);
  p += n / 64 * 64, n %= 64;
  memcpy(s->block, p, n);
  s->used = n;
}

static void sha1_hex(sha1 *s, char out[41]) {
  const uint64_t bits = s->bytes * 8;
  const uint8_t one = 0x80, zero = 0;
  sha1_add(s, &one, 1);
  while (s->used != 56) sha1_add(s, &zero, 1);
  uint8_t len[8];
  for (int i = 0; i < 8; i++) len[i] = (uint8_t)(bits >> (56 - 8 * i));
  sha1_add(s, len, 8);
  for (int i = 0; i < 5; i++) snprintf(out + 8 * i, 9, "%08X", s->h[i]);
}

void tk__sha1_hex(const void *data, size_t n, char out[41]) {
  sha1 s;
  sha1_init(&s);
  sha1_add(&s, data, n);
  sha1_hex(&s, out);
}

tk_status tk__pixels_sha1(const tk_ctx *ctx, const tk_image *img, char out[41]) {
  (void)ctx;
  sha1 s;
  sha1_init(&s);
  const size_t row = tk_image_row_bytes(img);
  for (int32_t y = 0; y < img->height; y++) sha1_add(&s, tk_image_row(img, y), row);
  sha1_hex(&s, out);
  return TK_OK;
}
