/* The PNG reader (lib/io/png.c). The files are made here by a small encoder
 * of the test's own (every colour type and bit depth, Adam7, tRNS, palettes,
 * all five filter types, the data split over several IDAT chunks, deflate's
 * stored blocks), then read by texkit and, when built with it, by
 * OpenImageIO (libpng): both must give the same image, byte for byte. */
#define _POSIX_C_SOURCE 200809L
#include "internal_io.h" /* tk__oiio_read, tk__simd_set */
#include "texkit/texkit.h"
#include "tk_test.h"

#include <stdint.h>
#include <sys/stat.h>
#include <unistd.h>

static const char *tmp_path(const char *name) {
  static char p[4][1024];
  static int k;
  const char *t = getenv("TK_TEST_TMP");
  char *s = p[k++ % 4];
  snprintf(s, 1024, "%s/png-%d-%s", t && *t ? t : "/tmp", (int)getpid(), name);
  return s;
}

/* ---- the test's encoder ---- */

typedef struct buf {
  uint8_t *p;
  size_t n, cap;
} buf;

static void put(buf *b, const void *d, size_t n) {
  if (b->n + n > b->cap) {
    b->cap = (b->n + n) * 2 + 64;
    b->p = realloc(b->p, b->cap);
  }
  memcpy(b->p + b->n, d, n);
  b->n += n;
}
static void put8(buf *b, unsigned v) {
  uint8_t c = (uint8_t)v;
  put(b, &c, 1);
}
static void put32(buf *b, uint32_t v) {
  uint8_t c[4] = {(uint8_t)(v >> 24), (uint8_t)(v >> 16), (uint8_t)(v >> 8), (uint8_t)v};
  put(b, c, 4);
}

static uint32_t crc32_of(const uint8_t *d, size_t n) {
  uint32_t c = 0xffffffffu;
  for (size_t i = 0; i < n; i++) {
    c ^= d[i];
    for (int k = 0; k < 8; k++) c = c & 1 ? 0xedb88320u ^ (c >> 1) : c >> 1;
  }
  return c ^ 0xffffffffu;
}

static void chunk(buf *f, const char *type, const uint8_t *d, size_t n) {
  buf c = {0};
  put(&c, type, 4);
  if (n) put(&c, d, n);
  put32(f, (uint32_t)n);
  put(f, c.p, c.n);
  put32(f, crc32_of(c.p, c.n));
  free(c.p);
}

/* zlib stream of stored blocks */
static void zlib_stored(buf *z, const uint8_t *d, size_t n) {
  put8(z, 0x78), put8(z, 0x01);
  size_t at = 0;
  do {
    size_t m = n - at > 65535 ? 65535 : n - at;
    put8(z, at + m == n);
    put8(z, m & 0xff), put8(z, m >> 8), put8(z, ~m & 0xff), put8(z, (~m >> 8) & 0xff);
    if (m) put(z, d + at, m);
    at += m;
  } while (at < n);
  uint32_t a = 1, b = 0;
  for (size_t i = 0; i < n; i++) a = (a + d[i]) % 65521, b = (b + a) % 65521;
  put32(z, b << 16 | a);
}

typedef struct kind {
  int ctype, depth, interlace, trns, colour_chunk; /* 0 none, 1 sRGB, 2 gAMA 1.0, 3 gAMA 1/2.2 */
  int bad_filter; /* > 4: written as the first row's filter type */
  int one_filter; /* 1 + the filter type of every row; 0: all five in turn;
                     6: Sub, Average and Paeth in every order of two rows */
} kind;

static int file_channels(int ctype) { return ctype == 0 || ctype == 3 ? 1 : ctype == 4 ? 2 : ctype == 2 ? 3 : 4; }

/* The sample (x, y, c) of the test image at a bit depth: a hash, with some
 * pixels equal to the transparency key. */
static int palette_size(const kind *k) { return k->depth >= 4 ? 6 : 1 << k->depth; }

static unsigned sample_at(const kind *k, int x, int y, int c) {
  unsigned max = (1u << k->depth) - 1u;
  if (k->ctype == 3) max = (unsigned)palette_size(k) - 1u;
  unsigned h = (unsigned)(x * 73856093u) ^ (unsigned)(y * 19349663u) ^ (unsigned)(c * 83492791u);
  h ^= h >> 13;
  h *= 0x5bd1e995u;
  h ^= h >> 15;
  if (k->trns && (x + y) % 3 == 0) return c == 1 ? max / 3 : max / 2; /* the key */
  return h % (max + 1);
}

static int paeth_ref(int a, int b, int c) {
  int p = a + b - c, pa = abs(p - a), pb = abs(p - b), pc = abs(p - c);
  return pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
}

/* A whole PNG file of kind k, w x h; the image data split into `split`
 * IDAT chunks. */
static buf encode(const kind *k, int w, int h, int split) {
  static const int a7[7][4] = {{0, 0, 8, 8}, {4, 0, 8, 8}, {0, 4, 4, 8}, {2, 0, 4, 4},
                               {0, 2, 2, 4}, {1, 0, 2, 2}, {0, 1, 1, 2}};
  const int fc = file_channels(k->ctype), bits = fc * k->depth, bpp = bits < 8 ? 1 : bits / 8;
  buf raw = {0};
  for (int p = 0; p < (k->interlace ? 7 : 1); p++) {
    const int x0 = k->interlace ? a7[p][0] : 0, y0 = k->interlace ? a7[p][1] : 0;
    const int dx = k->interlace ? a7[p][2] : 1, dy = k->interlace ? a7[p][3] : 1;
    const int pw = w > x0 ? (w - x0 + dx - 1) / dx : 0, ph = h > y0 ? (h - y0 + dy - 1) / dy : 0;
    if (!pw || !ph) continue;
    const size_t n = ((size_t)pw * (size_t)bits + 7) / 8;
    uint8_t *prev = calloc(n, 1), *cur = calloc(n, 1);
    for (int y = 0; y < ph; y++) {
      memset(cur, 0, n);
      for (int x = 0; x < pw; x++)
        for (int c = 0; c < fc; c++) {
          unsigned v = sample_at(k, x0 + x * dx, y0 + y * dy, c);
          size_t i = (size_t)x * (size_t)fc + (size_t)c;
          if (k->depth == 16) cur[2 * i] = (uint8_t)(v >> 8), cur[2 * i + 1] = (uint8_t)v;
          else if (k->depth == 8) cur[i] = (uint8_t)v;
          else cur[i * (size_t)k->depth / 8] |= (uint8_t)(v << (8 - k->depth - (int)(i * (size_t)k->depth % 8)));
        }
      static const int chains[3] = {1, 3, 4}; /* rows 2m, 2m + 1: the nine pairs in turn */
      const int f = p == 0 && y == 0 && k->bad_filter ? 0
                    : k->one_filter == 6 ? chains[y % 2 ? (y / 2) % 3 : (y / 6) % 3]
                    : k->one_filter      ? k->one_filter - 1
                                         : (y + p) % 5;
      put8(&raw, (unsigned)(p == 0 && y == 0 && k->bad_filter ? k->bad_filter : f));
      for (size_t i = 0; i < n; i++) {
        int a = i >= (size_t)bpp ? cur[i - bpp] : 0, b = prev[i], c = i >= (size_t)bpp ? prev[i - bpp] : 0;
        int pred = f == 0 ? 0 : f == 1 ? a : f == 2 ? b : f == 3 ? (a + b) / 2 : paeth_ref(a, b, c);
        put8(&raw, (unsigned)(cur[i] - pred) & 0xff);
      }
      uint8_t *t = prev;
      prev = cur, cur = t;
    }
    free(prev);
    free(cur);
  }
  buf z = {0}, f = {0};
  zlib_stored(&z, raw.p, raw.n);
  static const uint8_t sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  put(&f, sig, 8);
  uint8_t ihdr[13] = {(uint8_t)(w >> 24), (uint8_t)(w >> 16), (uint8_t)(w >> 8), (uint8_t)w,
                      (uint8_t)(h >> 24), (uint8_t)(h >> 16), (uint8_t)(h >> 8), (uint8_t)h,
                      (uint8_t)k->depth,  (uint8_t)k->ctype,  0, 0, (uint8_t)k->interlace};
  chunk(&f, "IHDR", ihdr, 13);
  if (k->colour_chunk == 1) chunk(&f, "sRGB", (const uint8_t *)"\0", 1);
  if (k->colour_chunk == 2) chunk(&f, "gAMA", (const uint8_t[]){0, 1, 0x86, 0xa0}, 4);
  if (k->colour_chunk == 3) chunk(&f, "gAMA", (const uint8_t[]){0, 0, 0xb1, 0x8f}, 4); /* 1/2.2 */
  chunk(&f, "tEXt", (const uint8_t *)"Comment\0made by test_png", 24); /* skipped */
  if (k->ctype == 3) {
    uint8_t plte[18];
    const int np = palette_size(k);
    for (int i = 0; i < 3 * np; i++) plte[i] = (uint8_t)(i * 37 + 11);
    chunk(&f, "PLTE", plte, (size_t)(3 * np));
    /* alpha for the first entries (up to 4); the others opaque */
    if (k->trns) chunk(&f, "tRNS", (const uint8_t[]){0, 128, 255, 7}, np < 4 ? (size_t)np - 1 : 4);
  } else if (k->trns) {
    const unsigned max = (1u << k->depth) - 1u, kv[3] = {max / 2, max / 3, max / 2};
    uint8_t t[6];
    for (int c = 0; c < 3; c++) t[2 * c] = (uint8_t)(kv[c] >> 8), t[2 * c + 1] = (uint8_t)kv[c];
    chunk(&f, "tRNS", t, k->ctype == 0 ? 2 : 6);
  }
  size_t at = 0, part = z.n / (size_t)split + 1;
  for (int i = 0; i < split; i++) {
    size_t m = z.n - at < part ? z.n - at : part;
    chunk(&f, "IDAT", z.p + at, m);
    at += m;
  }
  chunk(&f, "IEND", NULL, 0);
  free(raw.p);
  free(z.p);
  return f;
}

static void write_file(const char *path, const buf *b) { tk_test_write(path, b->p, b->n); }

static int same_image(const tk_image *a, const tk_image *b) {
  if (a->width != b->width || a->height != b->height || a->channels != b->channels || a->format != b->format ||
      a->alpha != b->alpha)
    return 0;
  const size_t n = tk_image_row_bytes(a);
  for (int y = 0; y < a->height; y++)
    if (memcmp(tk_image_row(a, y), tk_image_row(b, y), n)) return 0;
  return 1;
}

/* ---- the cases ---- */

TEST(every_kind_as_libpng_reads_it) {
  static const int depths[5][6] = {{1, 2, 4, 8, 16, 0}, {0}, {8, 16, 0}, {1, 2, 4, 8, 0}, {8, 16, 0}};
  static const int sizes[][2] = {{1, 1}, {3, 2}, {37, 23}, {9, 17}, {130, 5}, {2, 19}};
  int files = 0, compared = 0;
  for (int ct = 0; ct <= 6; ct++) {
    if (ct == 1 || ct == 5) continue;
    const int *ds = ct == 6 ? depths[4] : depths[ct == 4 ? 4 : ct];
    for (int di = 0; ds[di]; di++)
      for (int il = 0; il < 2; il++)
        for (int trns = 0; trns < (ct == 4 || ct == 6 ? 1 : 2); trns++)
          for (size_t si = 0; si < 3 * sizeof sizes / sizeof sizes[0]; si++) {
            /* every size with the five filters in turn, then with Paeth
             * only, then with the chain filters in every order of two rows
             * (two consecutive chain rows are unfiltered together) */
            const size_t ns = sizeof sizes / sizeof sizes[0];
            const kind k = {ct, ds[di], il, trns, 0, 0, si >= 2 * ns ? 6 : si >= ns ? 5 : 0};
            const int w = sizes[si % ns][0], h = sizes[si % ns][1];
            buf f = encode(&k, w, h, 1 + (int)(si % 3));
            char name[64];
            snprintf(name, sizeof name, "t%d_d%d_i%d_k%d_f%d_%dx%d.png", ct, k.depth, il, trns, k.one_filter, w, h);
            const char *path = tmp_path(name);
            write_file(path, &f);
            free(f.p);
            tk_image ours = {0}, ref = {0}, info = {0};
            CHECK_OK(tk_image_read(NULL, path, &ours));
            CHECK_OK(tk_image_read_info(NULL, path, &info));
            CHECK(info.width == ours.width && info.height == ours.height && info.channels == ours.channels &&
                  info.format == ours.format && info.alpha == ours.alpha && !info.data);
            const int want_ch = (ct == 2 || ct == 3 || ct == 6 ? 3 : 1) + (ct == 4 || ct == 6 || trns);
            CHECK_INT(ours.channels, want_ch);
            CHECK_INT(ours.format, k.depth == 16 ? TK_FORMAT_U16 : TK_FORMAT_U8);
            /* without expansion the values are the samples themselves */
            if (ours.data && k.depth >= 8 && ct != 3 && !trns) {
              int ok = 1;
              for (int y = 0; y < h; y++)
                for (int x = 0; x < w; x++)
                  for (int c = 0; c < ours.channels; c++) {
                    size_t i = ((size_t)y * (size_t)w + (size_t)x) * (size_t)ours.channels + (size_t)c;
                    unsigned v = k.depth == 16 ? ((uint16_t *)ours.data)[i] : ((uint8_t *)ours.data)[i];
                    ok &= v == sample_at(&k, x, y, c);
                  }
              if (!ok) fprintf(stderr, "  %s: values differ from the samples\n", name);
              CHECK(ok);
            }
            if (ours.data && k.one_filter >= 5) { /* the unfilter kernels' baseline copies give the same */
              tk_image base = {0};
              const int was = tk__simd_set(0);
              CHECK_OK(tk_image_read(NULL, path, &base));
              tk__simd_set(was);
              const int same = base.data && same_image(&ours, &base);
              if (!same) fprintf(stderr, "  %s: the baseline loops read it differently\n", name);
              CHECK(same);
              tk_image_free(NULL, &base);
            }
            if (tk_io_has_images() && ours.data) {
              CHECK_OK(tk__oiio_read(NULL, path, &ref, 1));
              const int same = same_image(&ours, &ref);
              if (!same) fprintf(stderr, "  %s: differs from OpenImageIO's read\n", name);
              CHECK(same);
              compared++;
            }
            tk_image_free(NULL, &ours);
            tk_image_free(NULL, &ref);
            unlink(path);
            files++;
          }
  }
  fprintf(stderr, "  %d files, %d compared with OpenImageIO\n", files, compared);
  CHECK(files >= 300);
}

TEST(colour_space_from_the_chunks) {
  static const struct { int chunk; tk_colorspace want; } cases[] = {
      {0, TK_COLOR_SRGB}, {1, TK_COLOR_SRGB}, {2, TK_COLOR_LINEAR}, {3, TK_COLOR_UNKNOWN}};
  for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
    const kind k = {6, 8, 0, 0, cases[i].chunk, 0, 0};
    buf f = encode(&k, 4, 4, 1);
    const char *path = tmp_path("cs.png");
    write_file(path, &f);
    free(f.p);
    tk_image img = {0};
    CHECK_OK(tk_image_read(NULL, path, &img));
    CHECK_INT(img.colorspace, cases[i].want);
    CHECK_INT(img.alpha, TK_ALPHA_STRAIGHT);
    tk_image ref = {0};
    if (tk_io_has_images() && tk__oiio_read(NULL, path, &ref, 0) == TK_OK) CHECK_INT(ref.colorspace, cases[i].want);
    tk_image_free(NULL, &img);
    unlink(path);
  }
}

TEST(colour_space_text_of_openimageio) {
  /* what OpenImageIO writes: its colour-space text, read back */
  SKIP_UNLESS(tk_io_has_images(), "built without OpenImageIO");
  tk_image a, b = {0};
  CHECK_OK(tk_image_alloc(NULL, 5, 3, 3, TK_FORMAT_U16, &a));
  a.colorspace = TK_COLOR_LINEAR;
  const char *path = tmp_path("linear16.png");
  CHECK_OK(tk_image_write(NULL, path, &a, NULL));
  CHECK_OK(tk_image_read(NULL, path, &b));
  CHECK_INT(b.colorspace, TK_COLOR_LINEAR);
  tk_image_free(NULL, &a);
  tk_image_free(NULL, &b);
  unlink(path);
}

/* Reads path, expecting status `want` and a message naming the file and
 * holding `words`. */
static void expect_bad(const char *path, tk_status want, const char *words) {
  tk_test_log log = {0};
  tk_ctx ctx = tk_test_ctx(&log);
  tk_image img = {0};
  CHECK_STATUS(tk_image_read(&ctx, path, &img), want);
  CHECK(img.data == NULL);
  if (!strstr(log.text, path) || (words && !strstr(log.text, words))) {
    fprintf(stderr, "  message lacks the file or '%s': %s", words ? words : "", log.text);
    CHECK(0);
  }
}

/* A good file with its bytes changed: at, the offset; len bytes of v. */
static void write_changed(const char *path, const buf *good, size_t at, const void *v, size_t len) {
  buf b = {0};
  put(&b, good->p, good->n);
  memcpy(b.p + at, v, len);
  write_file(path, &b);
  free(b.p);
}

/* Rewrites the CRC of the chunk at byte `at` (after changing it on purpose). */
static void fix_crc(buf *b, size_t at) {
  uint32_t n = (uint32_t)b->p[at] << 24 | (uint32_t)b->p[at + 1] << 16 | (uint32_t)b->p[at + 2] << 8 | b->p[at + 3];
  uint32_t c = crc32_of(b->p + at + 4, n + 4);
  uint8_t *q = b->p + at + 8 + n;
  q[0] = (uint8_t)(c >> 24), q[1] = (uint8_t)(c >> 16), q[2] = (uint8_t)(c >> 8), q[3] = (uint8_t)c;
}

TEST(bad_files_say_what_is_wrong) {
  const kind k = {2, 8, 0, 0, 0, 0, 0};
  buf good = encode(&k, 16, 8, 2);
  const char *path = tmp_path("bad.png");
  /* cut at every length: never a crash, always a clear refusal */
  for (size_t n = 0; n < good.n; n += n < 64 ? 1 : 7) {
    buf cut = {good.p, n, n};
    write_file(path, &cut);
    tk_image img = {0};
    tk_ctx ctx;
    tk_ctx_init(&ctx);
    ctx.log = tk_log_discard;
    tk_status s = tk_image_read(&ctx, path, &img);
    CHECK(s == TK_ERR_BAD_FILE || (n < 8 && s != TK_OK));
    CHECK(img.data == NULL);
  }
  buf cut = {good.p, good.n - 20, good.n};
  write_file(path, &cut);
  expect_bad(path, TK_ERR_BAD_FILE, "truncated");
  /* a flipped byte in the image data: the chunk's CRC */
  write_changed(path, &good, good.n - 30, "\x55", 1);
  expect_bad(path, TK_ERR_BAD_FILE, "CRC");
  /* bit depth 7 */
  buf b = {0};
  put(&b, good.p, good.n);
  b.p[8 + 8 + 8] = 7;
  fix_crc(&b, 8);
  write_file(path, &b);
  expect_bad(path, TK_ERR_BAD_FILE, "bit depth 7");
  /* an unknown filter type in the first row */
  const kind bad_filter = {2, 8, 0, 0, 0, 9, 0};
  buf bf = encode(&bad_filter, 16, 8, 1);
  write_file(path, &bf);
  free(bf.p);
  expect_bad(path, TK_ERR_BAD_FILE, "filter type 9");
  /* an unknown critical chunk */
  memcpy(b.p, good.p, good.n);
  memcpy(b.p + 8 + 25 + 4, "QUUX", 4);
  fix_crc(&b, 8 + 25);
  write_file(path, &b);
  expect_bad(path, TK_ERR_UNSUPPORTED, "QUUX");
  /* fewer rows than the header says */
  buf small = encode(&k, 16, 4, 1);
  memcpy(small.p + 8 + 8 + 4, "\0\0\0\x08", 4); /* height 8 */
  fix_crc(&small, 8);
  write_file(path, &small);
  expect_bad(path, TK_ERR_BAD_FILE, "ends early");
  free(small.p);
  /* absurd sizes: refused from the header, before any allocation */
  memcpy(b.p, good.p, good.n);
  memcpy(b.p + 16, "\0\x01\0\0\0\x01\0\0", 8); /* 65536 x 65536 RGB8: 12 GiB */
  fix_crc(&b, 8);
  write_file(path, &b);
  expect_bad(path, TK_ERR_TOO_LARGE, "65536x65536");
  /* a palette image without its palette */
  const kind pk = {3, 8, 0, 0, 0, 0, 0};
  buf pal = encode(&pk, 4, 4, 1);
  for (size_t i = 8; i + 8 < pal.n; i++)
    if (!memcmp(pal.p + i, "PLTE", 4)) memcpy(pal.p + i, "pLTE", 4), fix_crc(&pal, i - 4);
  write_file(path, &pal);
  expect_bad(path, TK_ERR_BAD_FILE, "PLTE");
  free(pal.p);
  free(b.p);
  /* the reader never changes its input */
  write_file(path, &good);
  struct stat st;
  tk_image img;
  CHECK_OK(tk_image_read(NULL, path, &img));
  tk_image_free(NULL, &img);
  CHECK(stat(path, &st) == 0 && (size_t)st.st_size == good.n);
  free(good.p);
  unlink(path);
}

TEST(long_header_chunks) {
  /* 100 KB of text before the image data: the header read goes past its
   * first look at the file */
  const kind k = {0, 8, 0, 0, 1, 0, 0};
  buf f = encode(&k, 8, 8, 1), g = {0};
  put(&g, f.p, 8 + 25);
  uint8_t *text = calloc(100000, 1);
  memcpy(text, "Comment", 7);
  memset(text + 8, 'x', 100000 - 8);
  chunk(&g, "tEXt", text, 100000);
  put(&g, f.p + 8 + 25, f.n - 8 - 25);
  const char *path = tmp_path("long.png");
  write_file(path, &g);
  tk_image info = {0}, img = {0};
  CHECK_OK(tk_image_read_info(NULL, path, &info));
  CHECK_INT(info.width, 8);
  CHECK_INT(info.colorspace, TK_COLOR_SRGB);
  CHECK_OK(tk_image_read(NULL, path, &img));
  CHECK_INT(img.height, 8);
  tk_image_free(NULL, &img);
  free(text);
  free(f.p);
  free(g.p);
  unlink(path);
}

/* A test image: noise with smooth parts (so that every filter type wins
 * some rows), in any format. */
static void fill_mixed(tk_image *img, unsigned seed) {
  for (int y = 0; y < img->height; y++)
    for (int x = 0; x < img->width; x++)
      for (int c = 0; c < img->channels; c++) {
        unsigned h = (unsigned)(x * 2654435761u) ^ (unsigned)(y * 40503u) ^ (unsigned)(c * 977u) ^ seed;
        h ^= h >> 15;
        const double smooth = (double)(x + 2 * y + 40 * c) / (img->width + 2 * img->height + 160.0);
        const double v = (y / 4) % 3 == 0 ? (h & 0xffff) / 65535.0 : (y / 4) % 3 == 1 ? smooth : (x % 7) / 6.0;
        const size_t i = ((size_t)y * (size_t)img->width + (size_t)x) * (size_t)img->channels + (size_t)c;
        switch (img->format) {
        case TK_FORMAT_U8: ((uint8_t *)img->data)[i] = (uint8_t)(v * 255 + 0.5); break;
        case TK_FORMAT_U16: ((uint16_t *)img->data)[i] = (uint16_t)(v * 65535 + 0.5); break;
        case TK_FORMAT_F16: ((uint16_t *)img->data)[i] = tk_float_to_half((float)v); break;
        default: ((float *)img->data)[i] = (float)v; break;
        }
      }
}

TEST(written_and_read_back) {
  /* our writer: 8 and 16 bits, 1 to 4 channels, odd sizes; read back the
   * same by our reader and by OpenImageIO's (libpng) */
  const tk_format fmts[2] = {TK_FORMAT_U8, TK_FORMAT_U16};
  static const int sizes[][2] = {{1, 1}, {37, 23}, {300, 7}};
  int files = 0;
  for (int fi = 0; fi < 2; fi++)
    for (int nc = 1; nc <= 4; nc++)
      for (size_t si = 0; si < sizeof sizes / sizeof sizes[0]; si++) {
        tk_image img, back = {0}, ref = {0};
        CHECK_OK(tk_image_alloc(NULL, sizes[si][0], sizes[si][1], nc, fmts[fi], &img));
        img.alpha = nc == 2 || nc == 4 ? TK_ALPHA_STRAIGHT : TK_ALPHA_NONE;
        img.colorspace = TK_COLOR_SRGB;
        fill_mixed(&img, (unsigned)(files * 7919));
        const char *path = tmp_path("w.png");
        CHECK_OK(tk_image_write(NULL, path, &img, NULL));
        CHECK_OK(tk_image_read(NULL, path, &back));
        if (!same_image(&img, &back) || back.colorspace != TK_COLOR_SRGB) {
          fprintf(stderr, "  %s x%d %dx%d: read back differs\n", tk_format_name(fmts[fi]), nc, sizes[si][0],
                  sizes[si][1]);
          CHECK(0);
        }
        if (tk_io_has_images()) {
          CHECK_OK(tk__oiio_read(NULL, path, &ref, 1));
          CHECK(same_image(&img, &ref));
        }
        tk_image_free(NULL, &img);
        tk_image_free(NULL, &back);
        tk_image_free(NULL, &ref);
        unlink(path);
        files++;
      }
  /* float and premultiplied: stored as 16-bit straight alpha, as
   * tk_image_convert makes them */
  tk_image f, want, back = {0};
  CHECK_OK(tk_image_alloc(NULL, 50, 20, 4, TK_FORMAT_F32, &f));
  f.alpha = TK_ALPHA_PREMULTIPLIED;
  f.colorspace = TK_COLOR_DATA;
  fill_mixed(&f, 5);
  CHECK_OK(tk_image_convert_new(NULL, &f, TK_FORMAT_U16, 4, TK_COLOR_DATA, TK_ALPHA_STRAIGHT, &want));
  const char *path = tmp_path("f.png");
  CHECK_OK(tk_image_write(NULL, path, &f, NULL));
  CHECK_OK(tk_image_read(NULL, path, &back));
  CHECK(same_image(&want, &back));
  CHECK_INT(back.colorspace, TK_COLOR_DATA);
  tk_image_free(NULL, &f);
  tk_image_free(NULL, &want);
  tk_image_free(NULL, &back);
  unlink(path);
}

TEST(written_colour_space_read_by_both) {
  const tk_colorspace spaces[5] = {TK_COLOR_UNKNOWN, TK_COLOR_DATA, TK_COLOR_SRGB, TK_COLOR_LINEAR, TK_COLOR_ACESCG};
  for (int i = 0; i < 5; i++) {
    tk_image img, back = {0}, ref = {0};
    CHECK_OK(tk_image_alloc(NULL, 3, 3, 3, TK_FORMAT_U16, &img));
    img.colorspace = spaces[i];
    const char *path = tmp_path("cs.png");
    CHECK_OK(tk_image_write(NULL, path, &img, NULL));
    CHECK_OK(tk_image_read(NULL, path, &back));
    const tk_colorspace want = spaces[i] == TK_COLOR_UNKNOWN ? TK_COLOR_SRGB : spaces[i]; /* untagged: sRGB */
    CHECK_INT(back.colorspace, want);
    if (tk_io_has_images()) {
      CHECK_OK(tk__oiio_read(NULL, path, &ref, 1));
      CHECK_INT(ref.colorspace, want);
    }
    tk_image_free(NULL, &img);
    tk_image_free(NULL, &back);
    tk_image_free(NULL, &ref);
    unlink(path);
  }
}

TEST(write_refusals_leave_nothing) {
  tk_image img;
  CHECK_OK(tk_image_alloc(NULL, 4, 4, 3, TK_FORMAT_U8, &img));
  tk_test_log log = {0};
  tk_ctx ctx = tk_test_ctx(&log);
  CHECK_STATUS(tk_image_write(&ctx, "/nonexistent-folder/x.png", &img, NULL), TK_ERR_NOT_FOUND);
  CHECK(strstr(log.text, "/nonexistent-folder/x.png") != NULL);
  /* an existing file is replaced only when the new one is complete */
  const char *path = tmp_path("keep.png");
  tk_test_write(path, "old", 3);
  tk_image bad = img;
  bad.channels = 9;
  CHECK_STATUS(tk_image_write(&ctx, path, &bad, NULL), TK_ERR_INVALID_ARG);
  struct stat st;
  CHECK(stat(path, &st) == 0 && st.st_size == 3);
  unlink(path);
  tk_image_free(NULL, &img);
}

TEST_MAIN()
