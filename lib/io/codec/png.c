/* PNG files read here: the chunks walked and checked (CRC, order, sizes),
 * the image data inflated in one call by libdeflate (several times zlib's
 * speed, and OpenImageIO reads PNG through libpng and zlib), the rows
 * unfiltered straight into the image. Every PNG is read: bit depths 1 to 16,
 * grey, RGB, palette, grey + alpha, RGBA, Adam7 interlacing. As OpenImageIO
 * reads them: bit depths below 8 scaled to 8 bits, palettes expanded to RGB,
 * tRNS made an alpha channel, 16-bit values in native order, alpha straight;
 * the colour space from the sRGB and gAMA chunks or an "oiio:ColorSpace"
 * text, sRGB when untagged. The file is only read.
 * Written here too: 8 or 16 bits, every row with the filter libpng's
 * heuristic picks (rows filtered in parallel), deflated in one call. */
#include "internal_io.h"
#include "texkit/io.h"

#include <libdeflate.h>

#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#ifdef _OPENMP
#include <omp.h>
#endif

static const uint8_t signature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};

int tk__is_png(const void *head, size_t n) { return n >= 8 && !memcmp(head, signature, 8); }

static uint32_t be32(const uint8_t *p) {
  return (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | p[3];
}

/* What the chunks before the image data say. */
typedef struct png_head {
  uint32_t width, height;
  int depth, ctype, interlace;
  int file_channels;          /* samples a pixel in the file */
  uint8_t palette[256][4];    /* RGBA; alpha from tRNS */
  int palette_size;
  int has_trns;               /* a tRNS chunk: palette alpha, or a grey / RGB key */
  uint16_t key[3];
  tk_colorspace colorspace;
  int channels;               /* of the image read */
  tk_format format;
} png_head;

static int chunk_is(const uint8_t *type, const char *name) { return !memcmp(type, name, 4); }

/* The IHDR: sizes, and the bit depths each colour type allows. */
static tk_status read_ihdr(const tk_ctx *ctx, const char *path, const uint8_t *d, uint32_t len, png_head *h) {
  if (len != 13) return tk__fail(ctx, TK_ERR_BAD_FILE, "%s: IHDR of %u bytes, not 13", path, len);
  h->width = be32(d), h->height = be32(d + 4);
  h->depth = d[8], h->ctype = d[9], h->interlace = d[12];
  if (!h->width || !h->height || h->width > 0x7fffffffu || h->height > 0x7fffffffu)
    return tk__fail(ctx, TK_ERR_BAD_FILE, "%s: image size %ux%u", path, h->width, h->height);
  static const struct { int ctype, channels, depths; } kinds[] = {
      {0, 1, 1 | 2 | 4 | 8 | 16}, {2, 3, 8 | 16}, {3, 1, 1 | 2 | 4 | 8}, {4, 2, 8 | 16}, {6, 4, 8 | 16}};
  int ok = 0;
  for (size_t i = 0; i < sizeof kinds / sizeof kinds[0]; i++)
    if (kinds[i].ctype == h->ctype) {
      ok = h->depth <= 16 && (kinds[i].depths & h->depth) && !(h->depth & (h->depth - 1));
      h->file_channels = kinds[i].channels;
    }
  if (!ok)
    return tk__fail(ctx, TK_ERR_BAD_FILE, "%s: bit depth %d with colour type %d is not PNG", path, h->depth,
                    h->ctype);
  if (d[10] != 0 || d[11] != 0 || h->interlace > 1)
    return tk__fail(ctx, TK_ERR_BAD_FILE, "%s: unknown compression, filter or interlace method (%d, %d, %d)",
                    path, d[10], d[11], h->interlace);
  return TK_OK;
}

static tk_status read_plte(const tk_ctx *ctx, const char *path, const uint8_t *d, uint32_t len, png_head *h) {
  if (len % 3 || len == 0 || len > 768) return tk__fail(ctx, TK_ERR_BAD_FILE, "%s: PLTE of %u bytes", path, len);
  h->palette_size = (int)(len / 3);
  for (int i = 0; i < h->palette_size; i++)
    h->palette[i][0] = d[3 * i], h->palette[i][1] = d[3 * i + 1], h->palette[i][2] = d[3 * i + 2],
    h->palette[i][3] = 255;
  return TK_OK;
}

static tk_status read_trns(const tk_ctx *ctx, const char *path, const uint8_t *d, uint32_t len, png_head *h) {
  if (h->ctype == 3) {
    if (len > (uint32_t)h->palette_size)
      return tk__fail(ctx, TK_ERR_BAD_FILE, "%s: tRNS of %u entries for a palette of %d", path, len,
                      h->palette_size);
    for (uint32_t i = 0; i < len; i++) h->palette[i][3] = d[i];
    h->has_trns = len > 0;
    return TK_OK;
  }
  const uint32_t want = h->ctype == 0 ? 2 : h->ctype == 2 ? 6 : 0;
  if (!want) return TK_OK; /* not allowed with an alpha channel: ignored, as libpng does */
  if (len != want) return tk__fail(ctx, TK_ERR_BAD_FILE, "%s: tRNS of %u bytes, not %u", path, len, want);
  for (uint32_t c = 0; c < want / 2; c++) h->key[c] = (uint16_t)(d[2 * c] << 8 | d[2 * c + 1]);
  h->has_trns = 1;
  return TK_OK;
}

/* A tEXt chunk: keyword, NUL, text. Only "oiio:ColorSpace" is used (what
 * OpenImageIO writes, and reads back as the colour space). */
static tk_colorspace text_colorspace(const uint8_t *d, uint32_t len) {
  static const char key[] = "oiio:ColorSpace";
  char value[64];
  tk_colorspace cs;
  if (len <= sizeof key || memcmp(d, key, sizeof key) || len - sizeof key >= sizeof value) return TK_COLOR_UNKNOWN;
  memcpy(value, d + sizeof key, len - sizeof key);
  value[len - sizeof key] = 0;
  return tk_colorspace_parse(value, &cs) == TK_OK ? cs : TK_COLOR_UNKNOWN;
}

/* Walks the chunks of buf[0..n) and fills h. Unless info_only, collects
 * the image data in *idat: where it lies when it is one IDAT chunk (*owned
 * NULL), else joined in *owned. With info_only, stops at the first IDAT.
 * complete: buf is the whole file; if not, TK_ERR_NOT_FOUND (silently)
 * when the chunks before the image data go past its end. */
static tk_status walk(const tk_ctx *ctx, const char *path, const uint8_t *buf, size_t n, int info_only,
                      int complete, png_head *h, const uint8_t **idat, size_t *idat_len, uint8_t **owned) {
  memset(h, 0, sizeof *h);
  *idat = NULL, *idat_len = 0, *owned = NULL;
  if (!tk__is_png(buf, n)) return n < 8 && !complete ? TK_ERR_NOT_FOUND : tk__fail(ctx, TK_ERR_BAD_FILE, "%s: not a PNG file", path);
  size_t at = 8, idat_chunks = 0, idat_total = 0, first_idat = 0;
  int seen_ihdr = 0, seen_iend = 0, idat_done = 0, srgb = 0, gamma_one = 0, gamma_other = 0;
  tk_colorspace text_cs = TK_COLOR_UNKNOWN;
  while (!seen_iend) {
    if (n - at < 12) {
      if (!complete) return TK_ERR_NOT_FOUND;
      return tk__fail(ctx, TK_ERR_BAD_FILE, "%s: truncated (%s)", path, idat_chunks ? "no IEND chunk" : "no image data");
    }
    const uint32_t len = be32(buf + at);
    const uint8_t *type = buf + at + 4, *data = buf + at + 8;
    const int is_idat = chunk_is(type, "IDAT");
    if (is_idat && info_only && seen_ihdr) {
      idat_chunks = 1;
      break; /* the header is known */
    }
    if (len > 0x7fffffffu || n - at - 12 < len) {
      if (!complete) return TK_ERR_NOT_FOUND;
      return tk__fail(ctx, TK_ERR_BAD_FILE, "%s: truncated (chunk %.4s of %u bytes runs past the end)", path,
                      (const char *)type, len);
    }
    for (int i = 0; i < 4; i++)
      if (!((type[i] >= 'A' && type[i] <= 'Z') || (type[i] >= 'a' && type[i] <= 'z')))
        return tk__fail(ctx, TK_ERR_BAD_FILE, "%s: corrupt chunk at byte %zu", path, at);
    if (libdeflate_crc32(0, type, (size_t)len + 4) != be32(data + len))
      return tk__fail(ctx, TK_ERR_BAD_FILE, "%s: chunk %.4s is corrupt (CRC mismatch)", path, (const char *)type);
    if (!seen_ihdr && !chunk_is(type, "IHDR"))
      return tk__fail(ctx, TK_ERR_BAD_FILE, "%s: the first chunk is %.4s, not IHDR", path, (const char *)type);
    if (idat_chunks && !is_idat) idat_done = 1;
    tk_status s = TK_OK;
    if (chunk_is(type, "IHDR")) {
      if (seen_ihdr) return tk__fail(ctx, TK_ERR_BAD_FILE, "%s: two IHDR chunks", path);
      seen_ihdr = 1;
      s = read_ihdr(ctx, path, data, len, h);
    } else if (chunk_is(type, "PLTE")) {
      if (!idat_chunks) s = read_plte(ctx, path, data, len, h);
    } else if (chunk_is(type, "tRNS")) {
      if (!idat_chunks) s = read_trns(ctx, path, data, len, h);
    } else if (chunk_is(type, "sRGB")) {
      srgb = 1;
    } else if (chunk_is(type, "gAMA")) {
      gamma_one = len == 4 && be32(data) == 100000;
      gamma_other = !gamma_one;
    } else if (chunk_is(type, "tEXt")) {
      tk_colorspace cs = text_colorspace(data, len);
      if (cs != TK_COLOR_UNKNOWN) text_cs = cs;
    } else if (is_idat) {
      if (idat_done) return tk__fail(ctx, TK_ERR_BAD_FILE, "%s: the image data is split by other chunks", path);
      if (!idat_chunks) first_idat = at;
      idat_chunks++;
      idat_total += len;
    } else if (chunk_is(type, "IEND")) {
      seen_iend = 1;
    } else if (type[0] >= 'A' && type[0] <= 'Z') {
      return tk__fail(ctx, TK_ERR_UNSUPPORTED, "%s: unknown critical chunk %.4s", path, (const char *)type);
    }
    if (s) return s;
    at += 12 + (size_t)len;
  }
  if (!idat_chunks) return tk__fail(ctx, TK_ERR_BAD_FILE, "%s: no image data (IDAT)", path);
  if (h->ctype == 3 && !h->palette_size)
    return tk__fail(ctx, TK_ERR_BAD_FILE, "%s: palette image without a PLTE chunk", path);
  /* untagged PNGs are sRGB (the PNG rule, and what OpenImageIO says); a
   * gamma other than 1 is no space texkit names */
  h->colorspace = text_cs != TK_COLOR_UNKNOWN ? text_cs
                  : srgb                      ? TK_COLOR_SRGB
                  : gamma_one                 ? TK_COLOR_LINEAR
                  : gamma_other               ? TK_COLOR_UNKNOWN
                                              : TK_COLOR_SRGB;
  const int alpha = h->ctype == 4 || h->ctype == 6 || h->has_trns;
  h->channels = (h->ctype & 2 ? 3 : 1) + alpha; /* types 2, 3, 6 are colour */
  h->format = h->depth == 16 ? TK_FORMAT_U16 : TK_FORMAT_U8;
  if (info_only) return TK_OK;
  if (idat_chunks == 1) {
    *idat = buf + first_idat + 8, *idat_len = idat_total;
    return TK_OK;
  }
  uint8_t *joined = tk_alloc(ctx, idat_total ? idat_total : 1);
  if (!joined) return TK_ERR_NO_MEMORY;
  size_t got = 0;
  for (at = first_idat; got < idat_total;) {
    const uint32_t len = be32(buf + at);
    memcpy(joined + got, buf + at + 8, len);
    got += len;
    at += 12 + (size_t)len;
  }
  *idat = *owned = joined, *idat_len = idat_total;
  return TK_OK;
}

/* The seven passes of Adam7 (first column, first row, steps), or one. */
typedef struct pass { int x0, y0, dx, dy; } pass;
static const pass adam7[7] = {{0, 0, 8, 8}, {4, 0, 8, 8}, {0, 4, 4, 8}, {2, 0, 4, 4},
                              {0, 2, 2, 4}, {1, 0, 2, 2}, {0, 1, 1, 2}};
static const pass whole = {0, 0, 1, 1};

static uint32_t pass_size(uint32_t n, int first, int step) {
  return n > (uint32_t)first ? (n - (uint32_t)first + (uint32_t)step - 1) / (uint32_t)step : 0;
}

/* Bytes of a pass's row without its filter byte. */
static size_t row_bytes(const png_head *h, uint32_t w) {
  return ((size_t)w * (size_t)h->file_channels * (size_t)h->depth + 7) / 8;
}

static int paeth(int a, int b, int c) {
  const int pa = abs(b - c), pb = abs(a - c), pc = abs(a + b - 2 * c);
  return pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
}

/* Sub, Average and Paeth make each pixel from the one before it, so a row
 * is a chain of pixels. For 3 to 8 bytes a pixel (8-bit RGB / RGBA, 16-bit
 * grey + alpha, RGB, RGBA) a pixel's bytes go through the chain together,
 * widened to 16-bit lanes; the bytes are those of the one-byte loops. */
typedef int16_t v8s __attribute__((vector_size(16)));
typedef uint8_t v8b __attribute__((vector_size(8)));

static inline __attribute__((always_inline)) v8s load_px(const uint8_t *p, size_t bytes) {
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
  /* a scalar load into a register, and the bytes interleaved with zeros
   * are the 16-bit lanes: one unpack (a small store then a vector load of
   * the same bytes would stall store forwarding) */
  typedef uint8_t v16b __attribute__((vector_size(16)));
  typedef uint64_t v2q __attribute__((vector_size(16)));
  uint64_t u = 0;
  memcpy(&u, p, bytes);
  const v2q q = {u, 0};
  const v16b b = (v16b)q, z = {0};
  return (v8s)__builtin_shufflevector(b, z, 0, 16, 1, 17, 2, 18, 3, 19, 4, 20, 5, 21, 6, 22, 7, 23);
#else
  v8b b = {0};
  memcpy(&b, p, bytes);
  return __builtin_convertvector(b, v8s);
#endif
}

static inline __attribute__((always_inline)) void store_px(uint8_t *p, v8s v, size_t bytes) {
  v8b b = __builtin_convertvector(v & 0xff, v8b);
  memcpy(p, &b, bytes);
}

static inline v8s vabs(v8s x) {
  const v8s s = x >> 15;
  return (x ^ s) - s;
}

/* One pixel of a chain of type 1, 3 or 4: x its filtered bytes, a the
 * pixel before (unfiltered), b the one above, c the one above a. */
static inline __attribute__((always_inline)) v8s chain_step(const int type, v8s x, v8s a, v8s b, v8s c) {
  if (type == 1) return (x + a) & 0xff;
  if (type == 3) return (x + ((a + b) >> 1)) & 0xff;
  const v8s pa = vabs(b - c), pb = vabs(a - c), pc = vabs(a + b - c - c);
  const v8s use_a = (pa <= pb) & (pa <= pc), use_b = pb <= pc;
  return (x + ((a & use_a) | (~use_a & ((b & use_b) | (c & ~use_b))))) & 0xff;
}

/* Pixels from byte i (>= bpp) on, while a whole load fits in the row;
 * returns where it stopped, for the byte loop to finish. Inlined for each
 * filter type and pixel size, so that loads and stores are single moves. */
static inline __attribute__((always_inline)) size_t chain_body(const int type, const uint8_t *in,
                                                               const uint8_t *prev, uint8_t *out, size_t n,
                                                               const size_t bpp, size_t i) {
  const size_t load = bpp <= 4 ? 4 : 8; /* bytes read a pixel, past bpp within the row */
  v8s a = load_px(out + i - bpp, bpp), c = load_px(prev + i - bpp, bpp);
  for (; i + load <= n; i += bpp) {
    const v8s b = type == 1 ? a : load_px(prev + i, load);
    a = chain_step(type, load_px(in + i, load), a, b, c);
    c = b;
    store_px(out + i, a, bpp);
  }
  return i;
}

/* Two consecutive rows A and B, both chains (types ta, tb), as two chains
 * interleaved: B one pixel behind A, its pixel above the one A made last
 * (kept in a register), so that neither waits for the other's latency.
 * Their first pixels are made; A's pixels from byte 2 bpp, B's from bpp;
 * returns where A stopped (B stopped bpp bytes before). */
static inline __attribute__((always_inline)) size_t pair_body(const int ta, const int tb, const uint8_t *ina,
                                                              const uint8_t *preva, uint8_t *outa,
                                                              const uint8_t *inb, uint8_t *outb, size_t n,
                                                              const size_t bpp) {
  const size_t load = 4; /* bpp 3 or 4 */
  size_t i = bpp;
  v8s aa = load_px(outa, bpp), ca = load_px(preva, bpp); /* A at pixel 0 */
  if (i + load > n) return i;
  { /* A's pixel 1 alone */
    const v8s b = ta == 1 ? aa : load_px(preva + i, load);
    aa = chain_step(ta, load_px(ina + i, load), aa, b, ca);
    ca = b;
    store_px(outa + i, aa, bpp);
  }
  v8s ab = load_px(outb, bpp), cb = load_px(outa, bpp); /* B at pixel 0; above-left of B's pixel 1 */
  for (i = 2 * bpp; i + load <= n; i += bpp) {
    const v8s bb = aa; /* A's pixel i - bpp, above B's */
    ab = chain_step(tb, load_px(inb + i - bpp, load), ab, bb, cb);
    cb = bb;
    store_px(outb + i - bpp, ab, bpp);
    const v8s b = ta == 1 ? aa : load_px(preva + i, load);
    aa = chain_step(ta, load_px(ina + i, load), aa, b, ca);
    ca = b;
    store_px(outa + i, aa, bpp);
  }
  return i;
}


/* Each kernel twice: for the baseline instruction set and for AVX2 (three-
 * operand forms, one-instruction absolute values and byte widening); the
 * same integer arithmetic, so the same bytes. */
#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
#define PNG_AVX2 __attribute__((target("avx2")))
#else
#define PNG_AVX2
#endif
#define CHAIN(T, B)                                                            \
  static size_t chain_##T##_##B(const uint8_t *in, const uint8_t *prev, uint8_t *out, size_t n, size_t i) { \
    return chain_body(T, in, prev, out, n, B, i);                             \
  }                                                                            \
  PNG_AVX2 static size_t chain_##T##_##B##_avx2(const uint8_t *in, const uint8_t *prev, uint8_t *out, size_t n, \
                                                size_t i) {                    \
    return chain_body(T, in, prev, out, n, B, i);                             \
  }
#define CHAINS(T) CHAIN(T, 3) CHAIN(T, 4) CHAIN(T, 6) CHAIN(T, 8)
CHAINS(1)
CHAINS(3)
CHAINS(4)

static size_t chain_px(int type, const uint8_t *in, const uint8_t *prev, uint8_t *out, size_t n, size_t bpp,
                       size_t i) {
  typedef size_t (*chain_fn)(const uint8_t *, const uint8_t *, uint8_t *, size_t, size_t);
  static const chain_fn fns[2][3][4] = {
      {{chain_1_3, chain_1_4, chain_1_6, chain_1_8},
       {chain_3_3, chain_3_4, chain_3_6, chain_3_8},
       {chain_4_3, chain_4_4, chain_4_6, chain_4_8}},
      {{chain_1_3_avx2, chain_1_4_avx2, chain_1_6_avx2, chain_1_8_avx2},
       {chain_3_3_avx2, chain_3_4_avx2, chain_3_6_avx2, chain_3_8_avx2},
       {chain_4_3_avx2, chain_4_4_avx2, chain_4_6_avx2, chain_4_8_avx2}}};
  const int t = type == 1 ? 0 : type == 3 ? 1 : 2, b = bpp == 3 ? 0 : bpp == 4 ? 1 : bpp == 6 ? 2 : bpp == 8 ? 3 : -1;
  return b < 0 ? i : fns[tk__simd_avx2()][t][b](in, prev, out, n, i);
}

#define PAIR(TA, TB, B)                                                        \
  static size_t pair_##TA##TB##_##B(const uint8_t *ina, const uint8_t *preva, uint8_t *outa, const uint8_t *inb, \
                                    uint8_t *outb, size_t n) {                 \
    return pair_body(TA, TB, ina, preva, outa, inb, outb, n, B);              \
  }                                                                            \
  PNG_AVX2 static size_t pair_##TA##TB##_##B##_avx2(const uint8_t *ina, const uint8_t *preva, uint8_t *outa, \
                                                    const uint8_t *inb, uint8_t *outb, size_t n) { \
    return pair_body(TA, TB, ina, preva, outa, inb, outb, n, B);              \
  }
#define PAIRS(TA, TB) PAIR(TA, TB, 3) PAIR(TA, TB, 4)
PAIRS(1, 1)
PAIRS(1, 3)
PAIRS(1, 4)
PAIRS(3, 1)
PAIRS(3, 3)
PAIRS(3, 4)
PAIRS(4, 1)
PAIRS(4, 3)
PAIRS(4, 4)

/* The first pixel of a chain row: no left neighbour (a = c = 0). */
static size_t chain_first(int type, const uint8_t *in, const uint8_t *prev, uint8_t *out, size_t n, size_t bpp) {
  size_t i = 0;
  for (; i < bpp && i < n; i++) out[i] = (uint8_t)(in[i] + (type == 1 ? 0 : type == 3 ? prev[i] >> 1 : prev[i]));
  return i;
}

/* Bytes i..n-1 of a chain row, one at a time. */
static void chain_bytes(int type, const uint8_t *in, const uint8_t *prev, uint8_t *out, size_t n, size_t bpp,
                        size_t i) {
  if (type == 1)
    for (; i < n; i++) out[i] = (uint8_t)(in[i] + out[i - bpp]);
  else if (type == 3)
    for (; i < n; i++) out[i] = (uint8_t)(in[i] + ((out[i - bpp] + prev[i]) >> 1));
  else
    for (; i < n; i++) out[i] = (uint8_t)(in[i] + paeth(out[i - bpp], prev[i], prev[i - bpp]));
}

/* One row unfiltered from `in` into `out` (n bytes, bpp bytes a pixel;
 * prev: the row above, unfiltered, or zeros). 0: unknown filter type. */
static int unfilter(int type, const uint8_t *in, const uint8_t *prev, uint8_t *out, size_t n, size_t bpp) {
  if (type < 0 || type > 4) return 0;
  if (type == 0) {
    memmove(out, in, n); /* in place when direct */
    return 1;
  }
  if (type == 2) {
    for (size_t i = 0; i < n; i++) out[i] = (uint8_t)(in[i] + prev[i]);
    return 1;
  }
  size_t i = chain_first(type, in, prev, out, n, bpp);
  if (i < n) i = chain_px(type, in, prev, out, n, bpp, i);
  chain_bytes(type, in, prev, out, n, bpp, i);
  return 1;
}

/* Two consecutive chain rows A and B of 3 or 4 bytes a pixel at once
 * (pair_body). B is made into outb, not in place: written where it belongs
 * it would overwrite the end of A's input before A reads it. */
static int is_chain(int type) { return type == 1 || type == 3 || type == 4; }
static void unfilter_pair(int ta, int tb, const uint8_t *ina, const uint8_t *preva, uint8_t *outa,
                          const uint8_t *inb, uint8_t *outb, size_t n, size_t bpp) {
  typedef size_t (*pair_fn)(const uint8_t *, const uint8_t *, uint8_t *, const uint8_t *, uint8_t *, size_t);
#define PAIR_ROW(A, S) {{pair_##A##1_3##S, pair_##A##1_4##S}, {pair_##A##3_3##S, pair_##A##3_4##S}, {pair_##A##4_3##S, pair_##A##4_4##S}}
  static const pair_fn fns[2][3][3][2] = {{PAIR_ROW(1, ), PAIR_ROW(3, ), PAIR_ROW(4, )},
                                          {PAIR_ROW(1, _avx2), PAIR_ROW(3, _avx2), PAIR_ROW(4, _avx2)}};
#undef PAIR_ROW
  const int ka = ta == 1 ? 0 : ta == 3 ? 1 : 2, kb = tb == 1 ? 0 : tb == 3 ? 1 : 2;
  chain_first(ta, ina, preva, outa, n, bpp);
  chain_first(tb, inb, outa, outb, n, bpp);
  const size_t i = fns[tk__simd_avx2()][ka][kb][bpp == 4](ina, preva, outa, inb, outb, n);
  chain_bytes(ta, ina, preva, outa, n, bpp, i);
  const size_t j = chain_px(tb, inb, outa, outb, n, bpp, i > bpp ? i - bpp : bpp); /* B: from where it stopped */
  chain_bytes(tb, inb, outa, outb, n, bpp, j);
}

/* Sample c of pixel x of an unfiltered row, at the file's bit depth. */
static unsigned sample(const png_head *h, const uint8_t *row, uint32_t x, int c) {
  const size_t i = (size_t)x * (size_t)h->file_channels + (size_t)c;
  switch (h->depth) {
  case 16: return (unsigned)row[2 * i] << 8 | row[2 * i + 1];
  case 8: return row[i];
  default: {
    const size_t bit = i * (size_t)h->depth;
    const unsigned shift = 8u - (unsigned)h->depth - (unsigned)(bit & 7);
    return (unsigned)(row[bit >> 3] >> shift) & ((1u << h->depth) - 1u);
  }
  }
}

/* An unfiltered row of a pass written into the image: expanded (palette,
 * small depths, transparency key) and placed at its pixels. Returns the
 * count of palette indices past the palette's end (read as black). */
static size_t place_row(const png_head *h, const uint8_t *row, uint32_t pw, const pass *p, uint32_t py,
                        tk_image *img) {
  uint8_t *out = (uint8_t *)tk_image_row(img, (int32_t)((uint32_t)p->y0 + py * (uint32_t)p->dy));
  const int nc = img->channels, wide = h->depth == 16, fc = h->file_channels;
  const unsigned max = (1u << h->depth) - 1u;
  size_t bad = 0;
  for (uint32_t x = 0; x < pw; x++) {
    const size_t ox = (size_t)p->x0 + (size_t)x * (size_t)p->dx;
    unsigned v[4] = {0, 0, 0, 0};
    if (h->ctype == 3) {
      const unsigned k = sample(h, row, x, 0);
      if (k >= (unsigned)h->palette_size) bad++;
      for (int c = 0; c < nc; c++) v[c] = k < (unsigned)h->palette_size ? h->palette[k][c] : c == 3 ? 255 : 0;
    } else {
      int keyed = h->has_trns;
      for (int c = 0; c < fc; c++) {
        v[c] = sample(h, row, x, c);
        keyed = keyed && v[c] == h->key[c];
      }
      if (h->depth < 8)
        for (int c = 0; c < fc; c++) v[c] = v[c] * 255u / max;
      if (h->has_trns) v[fc] = keyed ? 0 : wide ? 65535 : 255;
    }
    if (wide)
      for (int c = 0; c < nc; c++) ((uint16_t *)(void *)out)[ox * (size_t)nc + (size_t)c] = (uint16_t)v[c];
    else
      for (int c = 0; c < nc; c++) out[ox * (size_t)nc + (size_t)c] = (uint8_t)v[c];
  }
  return bad;
}

/* 8-bit grey, grey + alpha, RGB, RGBA without a key, not interlaced: the
 * file's rows are the image's rows, unfiltered in place where they were
 * inflated (row y moves y + 1 bytes down, over its filter bytes and those
 * above; every byte is read before it is overwritten). */
static int is_direct(const png_head *h) { return h->depth == 8 && h->ctype != 3 && !h->has_trns && !h->interlace; }

/* The inflated rows unfiltered into img, pass by pass (raw == img->data
 * when direct). */
static tk_status decode_rows(const tk_ctx *ctx, const char *path, const png_head *h, const uint8_t *raw,
                             tk_image *img) {
  const size_t bpp = (size_t)(h->file_channels * h->depth + 7) / 8;
  const int direct = is_direct(h);
  const size_t full = row_bytes(h, h->width);
  uint8_t *rows = tk_alloc(ctx, 2 * full); /* direct: the zero row and a pair's second row */
  if (!rows) return TK_ERR_NO_MEMORY;
  memset(rows, 0, full); /* the zero row above the first */
  size_t at = 0, bad = 0;
  tk_status s = TK_OK;
  const int passes = h->interlace ? 7 : 1;
  for (int k = 0; k < passes && !s; k++) {
    const pass *p = h->interlace ? &adam7[k] : &whole;
    const uint32_t pw = pass_size(h->width, p->x0, p->dx), ph = pass_size(h->height, p->y0, p->dy);
    if (!pw || !ph) continue;
    const size_t n = row_bytes(h, pw);
    uint8_t *prev = rows, *cur = direct ? NULL : rows + full;
    if (!direct) memset(prev, 0, n);
    for (uint32_t y = 0; y < ph; y++, at += n + 1) {
      uint8_t *out = direct ? (uint8_t *)tk_image_row(img, (int32_t)y) : cur;
      if (direct && (bpp == 3 || bpp == 4) && n >= 2 * bpp && y + 1 < ph && is_chain(raw[at]) &&
          is_chain(raw[at + n + 1])) { /* rows y and y + 1 together */
        uint8_t *second = rows + full;
        unfilter_pair(raw[at], raw[at + n + 1], raw + at + 1, prev, out, raw + at + n + 2, second, n, bpp);
        prev = (uint8_t *)tk_image_row(img, (int32_t)y + 1);
        memcpy(prev, second, n);
        y++, at += n + 1;
        if ((y & 255) == 255 && (s = tk__progress(ctx, 0.5 + 0.5 * ((double)k + (double)y / ph) / passes))) break;
        continue;
      }
      if (!unfilter(raw[at], raw + at + 1, prev, out, n, bpp)) {
        s = tk__fail(ctx, TK_ERR_BAD_FILE, "%s: unknown filter type %d in row %u", path, raw[at], y);
        break;
      }
      if (!direct) {
        bad += place_row(h, out, pw, p, y, img);
        cur = prev, prev = out;
      } else {
        prev = out;
      }
      if ((y & 255) == 255 && (s = tk__progress(ctx, 0.5 + 0.5 * ((double)k + (double)y / ph) / passes))) break;
    }
  }
  tk_free(ctx, rows);
  if (!s && bad)
    tk_log(ctx, TK_LOG_WARNING, "%s: %zu palette indices past the palette's %d colours, read as black", path, bad,
           h->palette_size);
  return s;
}

/* The inflated size: every non-empty pass's rows with their filter bytes. */
static size_t raw_size(const png_head *h) {
  size_t total = 0;
  const int passes = h->interlace ? 7 : 1;
  for (int k = 0; k < passes; k++) {
    const pass *p = h->interlace ? &adam7[k] : &whole;
    const uint32_t pw = pass_size(h->width, p->x0, p->dx), ph = pass_size(h->height, p->y0, p->dy);
    if (pw && ph) total += (row_bytes(h, pw) + 1) * ph;
  }
  return total;
}

/* The image data inflated: exactly the rows the header promises. */
static tk_status inflate_rows(const tk_ctx *ctx, const char *path, const png_head *h, const uint8_t *idat,
                              size_t idat_len, uint8_t **raw) {
  const size_t want = raw_size(h);
  *raw = tk_alloc(ctx, want);
  struct libdeflate_decompressor *d = *raw ? libdeflate_alloc_decompressor() : NULL;
  if (!d) {
    tk_free(ctx, *raw);
    *raw = NULL;
    return TK_ERR_NO_MEMORY;
  }
  size_t got = 0;
  enum libdeflate_result r = libdeflate_zlib_decompress(d, idat, idat_len, *raw, want, &got);
  libdeflate_free_decompressor(d);
  tk_status s = TK_OK;
  if (r == LIBDEFLATE_SUCCESS && got < want)
    s = tk__fail(ctx, TK_ERR_BAD_FILE, "%s: the image data ends early (%zu of %zu bytes)", path, got, want);
  else if (r == LIBDEFLATE_INSUFFICIENT_SPACE)
    s = tk__fail(ctx, TK_ERR_BAD_FILE, "%s: more image data than %ux%u holds", path, h->width, h->height);
  else if (r != LIBDEFLATE_SUCCESS)
    s = tk__fail(ctx, TK_ERR_BAD_FILE, "%s: the image data is corrupt (deflate stream)", path);
  if (!s) s = tk__progress(ctx, 0.5);
  if (s) {
    tk_free(ctx, *raw);
    *raw = NULL;
  }
  return s;
}

static void header_view(const png_head *h, tk_image *v) {
  memset(v, 0, sizeof *v);
  v->width = (int32_t)h->width, v->height = (int32_t)h->height, v->channels = h->channels;
  v->format = h->format, v->colorspace = h->colorspace;
  v->alpha = h->channels == 2 || h->channels == 4 ? TK_ALPHA_STRAIGHT : TK_ALPHA_NONE;
}

/* The header alone: the chunks before the image data, from the file's
 * first 64 KB (or the whole file when they are longer). */
static tk_status read_header(const tk_ctx *ctx, const char *path, png_head *h) {
  const uint8_t *idat;
  size_t idat_len;
  uint8_t *owned;
  tk_status s = tk__check_readable(ctx, path);
  if (s) return s;
  enum { PREFIX = 1 << 16 };
  uint8_t *head = tk_alloc(ctx, PREFIX);
  if (!head) return TK_ERR_NO_MEMORY;
  int fd = open(path, O_RDONLY);
  ssize_t n = fd < 0 ? -1 : read(fd, head, PREFIX);
  if (fd >= 0) close(fd);
  s = n < 0 ? tk__fail(ctx, TK_ERR_IO, "%s: cannot read", path)
            : walk(ctx, path, head, (size_t)n, 1, n < PREFIX, h, &idat, &idat_len, &owned);
  tk_free(ctx, head);
  if (s != TK_ERR_NOT_FOUND) return s;
  char *file;
  size_t size;
  if ((s = tk__read_file(ctx, path, &file, &size))) return s;
  s = walk(ctx, path, (const uint8_t *)file, size, 1, 1, h, &idat, &idat_len, &owned);
  tk_free(ctx, file);
  return s;
}

tk_status tk__png_decode(const tk_ctx *ctx, const char *name, const void *data, size_t size, tk_image *out) {
  memset(out, 0, sizeof *out);
  png_head h;
  const uint8_t *idat;
  size_t idat_len, bytes;
  uint8_t *owned, *raw = NULL;
  tk_status s = walk(ctx, name, data, size, 0, 1, &h, &idat, &idat_len, &owned);
  if (!s) s = tk__image_check_size_of(ctx, name, h.width, h.height, h.channels, h.format, &bytes);
  if (!s) s = tk__check_claim(ctx, name, bytes, size);
  if (!s) s = inflate_rows(ctx, name, &h, idat, idat_len, &raw);
  tk_free(ctx, owned);
  tk_image img = {0};
  if (!s && is_direct(&h)) { /* unfiltered where it lies */
    header_view(&h, &img);
    img.data = raw, raw = NULL;
  } else if (!s && !(s = tk__image_alloc(ctx, (int32_t)h.width, (int32_t)h.height, h.channels, h.format, 0, &img))) {
    header_view(&h, out);
    img.colorspace = out->colorspace, img.alpha = out->alpha;
  }
  if (!s) s = decode_rows(ctx, name, &h, raw ? raw : (const uint8_t *)img.data, &img);
  tk_free(ctx, raw);
  if (s) {
    tk_image_free(ctx, &img);
    memset(out, 0, sizeof *out);
    return s;
  }
  *out = img;
  return TK_OK;
}

tk_status tk__png_read(const tk_ctx *ctx, const char *path, tk_image *out, int pixels) {
  memset(out, 0, sizeof *out);
  tk_status s;
  if (!pixels) {
    png_head h;
    size_t bytes;
    if ((s = read_header(ctx, path, &h))) return s;
    header_view(&h, out);
    return tk__image_check_size_of(ctx, path, h.width, h.height, h.channels, h.format, &bytes);
  }
  char *file;
  size_t size;
  if ((s = tk__read_file(ctx, path, &file, &size))) return s;
  s = tk__png_decode(ctx, path, file, size, out);
  tk_free(ctx, file);
  return s;
}

/* ---- writing ------------------------------------------------------------ */

/* Each row filtered with the type that makes the smallest sum of absolute
 * (signed) residuals, as libpng chooses; the filters read only the
 * original bytes, so rows are filtered in parallel. */
static void choose_and_filter(const uint8_t *cur, const uint8_t *prev, size_t n, size_t bpp, uint8_t *out,
                             uint8_t *trial) {
  uint64_t best_sum = UINT64_MAX;
  int best = 0;
  for (int type = 0; type < 5; type++) {
    uint64_t sum = 0;
    for (size_t i = 0; i < n; i++) {
      const int a = i >= bpp ? cur[i - bpp] : 0, b = prev[i], c = i >= bpp ? prev[i - bpp] : 0;
      const int pred = type == 0 ? 0 : type == 1 ? a : type == 2 ? b : type == 3 ? (a + b) >> 1 : paeth(a, b, c);
      const uint8_t r = (uint8_t)(cur[i] - pred);
      trial[i] = r;
      sum += (uint64_t)abs((int)(int8_t)r);
    }
    if (sum < best_sum) {
      best_sum = sum, best = type;
      memcpy(out + 1, trial, n);
    }
  }
  out[0] = (uint8_t)best;
}

/* Row y of img as PNG bytes (16-bit values big-endian). */
static const uint8_t *png_row(const tk_image *img, int32_t y, uint8_t *scratch) {
  const uint8_t *row = tk_image_row(img, y);
  if (img->format == TK_FORMAT_U8) return row;
  const size_t nv = (size_t)img->width * (size_t)img->channels;
  const uint16_t *v = (const uint16_t *)(const void *)row;
  for (size_t i = 0; i < nv; i++) scratch[2 * i] = (uint8_t)(v[i] >> 8), scratch[2 * i + 1] = (uint8_t)v[i];
  return scratch;
}

static int put_chunk(FILE *f, const char *type, const void *data, size_t n) {
  uint8_t head[8] = {(uint8_t)(n >> 24), (uint8_t)(n >> 16), (uint8_t)(n >> 8), (uint8_t)n};
  memcpy(head + 4, type, 4);
  uint32_t crc = libdeflate_crc32(0, type, 4);
  if (n) crc = libdeflate_crc32(crc, data, n);
  const uint8_t tail[4] = {(uint8_t)(crc >> 24), (uint8_t)(crc >> 16), (uint8_t)(crc >> 8), (uint8_t)crc};
  return fwrite(head, 1, 8, f) == 8 && (!n || fwrite(data, 1, n, f) == n) && fwrite(tail, 1, 4, f) == 4;
}

tk_status tk__png_write(const tk_ctx *ctx, const char *path, const tk_image *image) {
  /* what PNG holds: 8 or 16 bits (anything else as 16), straight alpha */
  const tk_format fmt = image->format == TK_FORMAT_U8 ? TK_FORMAT_U8 : TK_FORMAT_U16;
  const tk_alpha alpha = image->alpha == TK_ALPHA_NONE ? TK_ALPHA_NONE : TK_ALPHA_STRAIGHT;
  tk_image conv = {0};
  const tk_image *img = image;
  tk_status st = TK_OK;
  if (fmt != image->format || alpha != image->alpha) {
    if ((st = tk_image_convert_new(ctx, image, fmt, image->channels, image->colorspace, alpha, &conv))) return st;
    img = &conv;
  }
  static const uint8_t ctypes[4] = {0, 4, 2, 6};
  const int nc = img->channels, depth = fmt == TK_FORMAT_U8 ? 8 : 16;
  const size_t bpp = (size_t)nc * (size_t)depth / 8, n = (size_t)img->width * bpp, h = (size_t)img->height;
  const size_t raw_n = (n + 1) * h;
  uint8_t *raw = tk_alloc(ctx, raw_n);
  struct libdeflate_compressor *z = libdeflate_alloc_compressor(5); /* files a little smaller than libpng's (zlib 6) */
  const size_t bound = z ? libdeflate_zlib_compress_bound(z, raw_n) : 0;
  uint8_t *packed = raw && z ? tk_alloc(ctx, bound) : NULL;
  if (!packed) st = TK_ERR_NO_MEMORY;
  int failed = 0;
  if (!st) {
#ifdef _OPENMP
    const int threads = tk__ctx(ctx)->threads > 0 ? tk__ctx(ctx)->threads : omp_get_max_threads();
#pragma omp parallel num_threads(threads) if (raw_n > (1u << 20))
#endif
    {
      uint8_t *mem = malloc(4 * n + 1), *zero = mem ? mem + 3 * n : NULL;
      if (mem) memset(zero, 0, n + 1);
#ifdef _OPENMP
#pragma omp for schedule(static)
#endif
      for (size_t y = 0; y < h; y++) {
        if (!mem) {
          failed = 1;
          continue;
        }
        const uint8_t *cur = png_row(img, (int32_t)y, mem);
        const uint8_t *prev = y ? png_row(img, (int32_t)y - 1, mem + n) : zero;
        choose_and_filter(cur, prev, n, bpp, raw + y * (n + 1), mem + 2 * n);
      }
      free(mem);
    }
    if (failed) st = TK_ERR_NO_MEMORY;
  }
  if (!st) st = tk__progress(ctx, 0.3);
  size_t packed_n = 0;
  if (!st && !(packed_n = libdeflate_zlib_compress(z, raw, raw_n, packed, bound))) st = TK_ERR_INTERNAL;
  tk_free(ctx, raw);
  libdeflate_free_compressor(z);
  if (!st) st = tk__progress(ctx, 0.9);
  char *tmp = NULL;
  if (!st) st = tk__tmp_create(ctx, path, &tmp);
  FILE *f = !st ? fopen(tmp, "wb") : NULL;
  if (!st && !f) st = tk__fail(ctx, TK_ERR_IO, "%s: cannot write", path);
  if (f) {
    uint8_t ihdr[13] = {0};
    const uint32_t w = (uint32_t)img->width, hh = (uint32_t)img->height;
    for (int i = 0; i < 4; i++) ihdr[i] = (uint8_t)(w >> (24 - 8 * i)), ihdr[4 + i] = (uint8_t)(hh >> (24 - 8 * i));
    ihdr[8] = (uint8_t)depth, ihdr[9] = ctypes[nc - 1];
    int ok = fwrite(signature, 1, 8, f) == 8 && put_chunk(f, "IHDR", ihdr, 13);
    /* the colour space: the chunk PNG has for it, and the text OpenImageIO
     * writes and reads back */
    static const char *names[] = {NULL, "Raw", "sRGB", "Linear", "ACEScg"};
    if (img->colorspace == TK_COLOR_SRGB) ok = ok && put_chunk(f, "sRGB", "\0", 1);
    if (img->colorspace == TK_COLOR_LINEAR) ok = ok && put_chunk(f, "gAMA", "\0\x01\x86\xa0", 4);
    if (img->colorspace > TK_COLOR_UNKNOWN && img->colorspace <= TK_COLOR_ACESCG) {
      char text[64];
      const int len = snprintf(text, sizeof text, "oiio:ColorSpace%c%s", 0, names[img->colorspace]);
      ok = ok && put_chunk(f, "tEXt", text, (size_t)len);
    }
    for (size_t at = 0; ok && at < packed_n; at += 1u << 24) { /* IDAT chunks of 16 MB */
      const size_t m = packed_n - at < (1u << 24) ? packed_n - at : (1u << 24);
      ok = put_chunk(f, "IDAT", packed + at, m);
    }
    ok = ok && put_chunk(f, "IEND", NULL, 0);
    ok = (fclose(f) == 0) && ok;
    if (!ok) st = tk__fail(ctx, TK_ERR_IO, "%s: write failed (disk full?)", path);
  }
  tk_free(ctx, packed);
  tk_image_free(ctx, &conv);
  if (st) {
    tk__tmp_discard(ctx, tmp);
    return st;
  }
  st = tk__tmp_commit(ctx, tmp, path);
  if (!st) st = tk__progress(ctx, 1.0);
  return st;
}
