/* Mip-mapped files: every level written is read back by OpenImageIO with
 * its size and values, and the texture metadata is there. */
#define _POSIX_C_SOURCE 200809L
#include "internal_io.h"
#include "texkit/texkit.h"
#include "tk_test.h"

#include <stdint.h>
#include <unistd.h>

static const char *tmp_file(const char *name) {
  static char p[1024];
  const char *t = getenv("TK_TEST_TMP");
  snprintf(p, sizeof p, "%s/mipio-%d-%s", t && *t ? t : "/tmp", (int)getpid(), name);
  return p;
}


/* Finds "SHA-1=" and 40 hex digits in a file's bytes. */
static int file_sha1(const char *path, char out[41]) {
  FILE *f = fopen(path, "rb");
  if (!f) return 0;
  fseek(f, 0, SEEK_END);
  const long size = ftell(f);
  fseek(f, 0, SEEK_SET);
  char *buf = size > 0 ? malloc((size_t)size + 1) : NULL;
  const size_t n = buf ? fread(buf, 1, (size_t)size, f) : 0;
  fclose(f);
  int found = 0;
  if (buf) buf[n] = 0;
  for (size_t i = 0; buf && i + 46 <= n && !found; i++)
    if (!memcmp(buf + i, "SHA-1=", 6) && strspn(buf + i + 6, "0123456789ABCDEF") >= 40) {
      memcpy(out, buf + i + 6, 40);
      out[40] = 0;
      found = 1;
    }
  free(buf);
  return found;
}

static void chain_of(int w, int h, int ch, tk_alpha a, tk_mip_chain *c) {
  tk_image img;
  CHECK_OK(tk_image_alloc(NULL, w, h, ch, TK_FORMAT_U8, &img));
  img.colorspace = TK_COLOR_SRGB;
  img.alpha = a;
  uint8_t *p = img.data;
  for (int i = 0; i < w * h * ch; i++) p[i] = (uint8_t)((i * 37 + i / (w * ch) * 11) & 0xff);
  if (a != TK_ALPHA_NONE)
    for (int i = 0; i < w * h; i++) p[i * ch + ch - 1] = (uint8_t)(i % 7 ? 255 : 40);
  tk_mip_opts o;
  tk_mip_opts_init(&o);
  CHECK_OK(tk_mip_build(NULL, &img, &o, c));
  tk_image_free(NULL, &img);
}

static int same_pixels(const tk_image *a, const tk_image *b) {
  if (a->width != b->width || a->height != b->height || a->channels != b->channels || a->format != b->format)
    return 0;
  for (int y = 0; y < a->height; y++)
    if (memcmp(tk_image_row(a, y), tk_image_row(b, y), tk_image_row_bytes(a))) return 0;
  return 1;
}

TEST(tx_every_level) {
  SKIP_UNLESS(tk_io_has_images(), "built without OpenImageIO");
  tk_mip_chain c, r;
  chain_of(77, 45, 4, TK_ALPHA_STRAIGHT, &c);
  const char *p = tmp_file("a.tx");
  tk_mip_write_opts wo;
  tk_mip_write_opts_init(&wo);
  wo.wrap_s = TK_WRAP_REPEAT;
  wo.wrap_t = TK_WRAP_MIRROR;
  wo.options = "opts-1";
  CHECK_OK(tk_mip_write(NULL, p, &c, &wo));
  CHECK_OK(tk_mip_read(NULL, p, &r));
  CHECK_INT(r.num_levels, c.num_levels);
  CHECK_INT(r.num_levels, 7); /* 77x45 ... 1x1 */
  for (int k = 0; k < r.num_levels && k < c.num_levels; k++) {
    if (!same_pixels(&c.levels[k], &r.levels[k])) fprintf(stderr, "  level %d differs\n", k);
    CHECK(same_pixels(&c.levels[k], &r.levels[k]));
    CHECK_INT(r.levels[k].alpha, TK_ALPHA_STRAIGHT);
  }
  char buf[256];
  CHECK_OK(tk_image_read_attribute(NULL, p, "wrapmodes", buf, sizeof buf));
  CHECK(!strcmp(buf, "periodic,mirror"));
  CHECK_OK(tk_image_read_attribute(NULL, p, "textureformat", buf, sizeof buf));
  CHECK(!strcmp(buf, "Plain Texture"));
  /* the SHA-1 of level 0's pixels in the TIFF description, as maketx writes
   * it ("oiio:SHA-1=<40 hex digits>"; OpenImageIO's reader consumes the field) */
  char h1[41], h2[41];
  CHECK(file_sha1(p, h1));
  CHECK_OK(tk_image_read_attribute(NULL, p, "oiio:AverageColor", buf, sizeof buf));
  /* the average of level 0 as stored (8-bit sRGB codes / 255, not linear
   * light), colour times alpha as texture systems hand it out */
  float avg[5];
  CHECK(sscanf(buf, "%f,%f,%f,%f,%f", &avg[0], &avg[1], &avg[2], &avg[3], &avg[4]) == 4); /* RGBA: 4 */
  double want[4] = {0};
  const uint8_t *px = c.levels[0].data;
  const int texels = c.levels[0].width * c.levels[0].height;
  for (int i = 0; i < texels; i++)
    for (int ch = 0; ch < 4; ch++) want[ch] += ch < 3 ? px[4 * i + ch] * px[4 * i + 3] / 65025.0 : px[4 * i + 3] / 255.0;
  for (int ch = 0; ch < 4; ch++) CHECK_NEAR(avg[ch], want[ch] / texels, 2e-6);
  CHECK_STATUS(tk_image_read_attribute(NULL, p, "no-such-thing", buf, sizeof buf), TK_ERR_NOT_FOUND);
  /* the hash follows the pixels */
  ((uint8_t *)c.levels[0].data)[5] ^= 1;
  CHECK_OK(tk_mip_write(NULL, p, &c, &wo));
  CHECK(file_sha1(p, h2));
  CHECK(strcmp(h1, h2) != 0);
  unlink(p);
  tk_mip_chain_free(NULL, &c);
  tk_mip_chain_free(NULL, &r);
  /* a level 0 of 4 MB or more is hashed on a thread of its own, beside its
   * tiles: the same hash as made directly */
  chain_of(1024, 1100, 4, TK_ALPHA_STRAIGHT, &c);
  char direct[41];
  CHECK_OK(tk__pixels_sha1(NULL, &c.levels[0], direct));
  for (int z = 0; z < 2; z++) {
    wo.compression = z ? "zip" : "none";
    CHECK_OK(tk_mip_write(NULL, p, &c, &wo));
    CHECK(file_sha1(p, h1));
    if (strcmp(h1, direct)) fprintf(stderr, "  file %s, direct %s\n", h1, direct);
    CHECK(!strcmp(h1, direct));
  }
  unlink(p);
  tk_mip_chain_free(NULL, &c);
}

TEST(exr_every_level) {
  SKIP_UNLESS(tk_io_has_images(), "built without OpenImageIO");
  /* a linear float chain: EXR keeps every level, premultiplied, in float */
  tk_image img;
  CHECK_OK(tk_image_alloc(NULL, 33, 20, 4, TK_FORMAT_F32, &img));
  img.colorspace = TK_COLOR_LINEAR;
  img.alpha = TK_ALPHA_STRAIGHT;
  float *f = img.data;
  for (int i = 0; i < 33 * 20; i++) f[4 * i] = (float)(i % 9) / 4, f[4 * i + 1] = 0.5f, f[4 * i + 2] = 2, f[4 * i + 3] = (i % 3) ? 1.0f : 0.5f;
  tk_mip_chain c, r;
  CHECK_OK(tk_mip_build(NULL, &img, NULL, &c));
  const char *p = tmp_file("b.exr");
  CHECK_OK(tk_mip_write(NULL, p, &c, NULL));
  CHECK_OK(tk_mip_read(NULL, p, &r));
  CHECK_INT(r.num_levels, c.num_levels);
  for (int k = 0; k < r.num_levels && k < c.num_levels; k++) {
    const tk_image *a = &c.levels[k], *b = &r.levels[k];
    CHECK_INT(b->width, a->width);
    CHECK_INT(b->format, TK_FORMAT_F32);
    CHECK_INT(b->alpha, TK_ALPHA_PREMULTIPLIED);
    if (b->width != a->width || b->height != a->height) continue;
    /* value = straight colour x alpha, to half precision */
    double worst = 0;
    for (int i = 0; i < a->width * a->height; i++) {
      const float *s = (const float *)a->data + 4 * i;
      const float *h = (const float *)b->data + 4 * i;
      for (int ch = 0; ch < 3; ch++) {
        double e = fabs(h[ch] - s[ch] * s[3]);
        if (e > worst) worst = e;
      }
    }
    CHECK(worst < 1e-6);
  }
  unlink(p);
  tk_mip_chain_free(NULL, &c);
  tk_mip_chain_free(NULL, &r);
  tk_image_free(NULL, &img);
}

static long file_bytes(const char *path, unsigned char **data) {
  FILE *f = fopen(path, "rb");
  if (!f) return -1;
  fseek(f, 0, SEEK_END);
  long n = ftell(f);
  fseek(f, 0, SEEK_SET);
  *data = malloc((size_t)n + 1);
  if (fread(*data, 1, (size_t)n, f) != (size_t)n) n = -1;
  fclose(f);
  return n;
}

TEST(exr_edge_tiles_of_every_level) {
  SKIP_UNLESS(tk_io_has_images(), "built without OpenImageIO");
  /* 300x200: levels 1 and 2 have several 64x64 tiles and partial edge
   * tiles (OpenEXRCore 3.1 sizes those wrongly; we clip them) */
  tk_image img;
  CHECK_OK(tk_image_alloc(NULL, 300, 200, 4, TK_FORMAT_F32, &img));
  img.colorspace = TK_COLOR_LINEAR;
  img.alpha = TK_ALPHA_PREMULTIPLIED;
  float *f = img.data;
  for (int i = 0; i < 300 * 200; i++) {
    for (int c = 0; c < 3; c++) f[4 * i + c] = (float)((i * 7 + c) % 97) / 97;
    f[4 * i + 3] = 1;
  }
  tk_mip_chain c, r;
  CHECK_OK(tk_mip_build(NULL, &img, NULL, &c));
  const char *p = tmp_file("edges.exr");
  CHECK_OK(tk_mip_write(NULL, p, &c, NULL));
  CHECK_OK(tk_mip_read(NULL, p, &r));
  CHECK_INT(r.num_levels, c.num_levels);
  for (int k = 0; k < c.num_levels && k < r.num_levels; k++) {
    const tk_image *a = &c.levels[k], *b = &r.levels[k];
    CHECK(b->format == TK_FORMAT_F32 && b->width == a->width && b->height == a->height);
    if (b->format != TK_FORMAT_F32 || b->width != a->width || b->height != a->height) continue;
    int same = !memcmp(a->data, b->data, (size_t)a->width * a->height * 16);
    if (!same) fprintf(stderr, "  level %d (%dx%d) differs after the EXR round trip\n", k, a->width, a->height);
    CHECK(same);
  }
  unlink(p);
  tk_mip_chain_free(NULL, &c);
  tk_mip_chain_free(NULL, &r);
  tk_image_free(NULL, &img);
}

TEST(exr_same_bytes_any_thread_count) {
  /* tiles are compressed in parallel and written in order */
  tk_image img;
  CHECK_OK(tk_image_alloc(NULL, 300, 200, 4, TK_FORMAT_F32, &img));
  img.colorspace = TK_COLOR_LINEAR;
  float *f = img.data;
  for (int i = 0; i < 300 * 200 * 4; i++) f[i] = (float)((i * 2654435761u) >> 20) / 4096.0f;
  tk_mip_chain c;
  CHECK_OK(tk_mip_build(NULL, &img, NULL, &c));
  tk_ctx one, two;
  tk_ctx_init(&one);
  tk_ctx_init(&two);
  one.threads = 1;
  two.threads = 2;
  char a[1024], b[1024];
  snprintf(a, sizeof a, "%s", tmp_file("t1.exr"));
  snprintf(b, sizeof b, "%s", tmp_file("t2.exr"));
  one.log = tk_log_discard;
  tk_status s1 = tk_mip_write(&one, a, &c, NULL);
  if (s1 == TK_ERR_NO_BRIDGE) { /* built without OpenEXR and OpenImageIO */
    tk_mip_chain_free(NULL, &c);
    tk_image_free(NULL, &img);
    SKIP_UNLESS(0, "built without an EXR writer");
  }
  CHECK_INT(s1, TK_OK);
  CHECK_OK(tk_mip_write(&two, b, &c, NULL));
  unsigned char *da = NULL, *db = NULL;
  long na = file_bytes(a, &da), nb = file_bytes(b, &db);
  CHECK(na > 1000 && na == nb);
  CHECK(na == nb && da && db && !memcmp(da, db, (size_t)na));
  free(da);
  free(db);
  unlink(a);
  unlink(b);
  tk_mip_chain_free(NULL, &c);
  tk_image_free(NULL, &img);
}

TEST(tx_formats_channels_and_threads) {
  /* our TIFF writer: 8/16-bit, half and float (through the two
   * predictors), 1 to 4 channels, odd sizes (edge tiles), every level read
   * back by OpenImageIO with the same values and storage (half as half: 16
   * bits, SampleFormat 3); the same bytes on 1 and 2 threads */
  SKIP_UNLESS(tk_io_has_images(), "built without OpenImageIO");
  const tk_format formats[] = {TK_FORMAT_U8, TK_FORMAT_U16, TK_FORMAT_F32, TK_FORMAT_F16};
  for (int fi = 0; fi < 4; fi++)
    for (int nc = 1; nc <= 4; nc++) {
      const int half = formats[fi] == TK_FORMAT_F16;
      tk_image img;
      CHECK_OK(tk_image_alloc(NULL, 131, 70, nc, half ? TK_FORMAT_F32 : formats[fi], &img));
      img.colorspace = formats[fi] >= TK_FORMAT_F16 ? TK_COLOR_LINEAR : TK_COLOR_SRGB;
      img.alpha = nc == 2 || nc == 4 ? TK_ALPHA_STRAIGHT : TK_ALPHA_NONE;
      size_t n = (size_t)131 * 70 * nc;
      for (size_t i = 0; i < n; i++) {
        uint32_t h = (uint32_t)(i * 2654435761u) ^ (uint32_t)(i / 131);
        if (formats[fi] == TK_FORMAT_U8) ((uint8_t *)img.data)[i] = (uint8_t)(i % 131 + (h >> 28));
        else if (formats[fi] == TK_FORMAT_U16) ((uint16_t *)img.data)[i] = (uint16_t)(i * 97 + (h >> 24));
        else ((float *)img.data)[i] = (float)(h >> 8) / 16777216.0f * 3.0f - 0.5f;
      }
      if (half) {
        tk_image h;
        CHECK_OK(tk_image_convert_new(NULL, &img, TK_FORMAT_F16, nc, img.colorspace, img.alpha, &h));
        tk_image_free(NULL, &img);
        img = h;
      }
      tk_mip_chain c, r;
      CHECK_OK(tk_mip_build(NULL, &img, NULL, &c));
      tk_ctx one, two;
      tk_ctx_init(&one);
      tk_ctx_init(&two);
      one.threads = 1, two.threads = 2;
      char a[1024], b[1024];
      snprintf(a, sizeof a, "%s", tmp_file("f1.tx"));
      snprintf(b, sizeof b, "%s", tmp_file("f2.tif"));
      CHECK_OK(tk_mip_write(&one, a, &c, NULL));
      CHECK_OK(tk_mip_write(&two, b, &c, NULL));
      unsigned char *da = NULL, *db = NULL;
      long na = file_bytes(a, &da), nb = file_bytes(b, &db);
      CHECK(na > 100 && na == nb && !memcmp(da, db, (size_t)na));
      free(da);
      free(db);
      CHECK_OK(tk_mip_read(NULL, a, &r));
      CHECK_INT(r.num_levels, c.num_levels);
      for (int k = 0; k < r.num_levels && k < c.num_levels; k++)
        if (!same_pixels(&c.levels[k], &r.levels[k])) {
          fprintf(stderr, "  %s x%d level %d differs\n", tk_format_name(formats[fi]), nc, k);
          CHECK(0);
        }
      unlink(a);
      unlink(b);
      tk_mip_chain_free(NULL, &c);
      tk_mip_chain_free(NULL, &r);
      tk_image_free(NULL, &img);
    }
}

TEST(zip_level_trades_size_for_time) {
  /* the deflate level changes the bytes, never the pixels: levels 1 and 12
   * read back the same, 12 is smaller, the default is level 4 */
  SKIP_UNLESS(tk_io_has_images(), "built without OpenImageIO");
  tk_mip_chain c;
  chain_of(300, 200, 4, TK_ALPHA_STRAIGHT, &c);
  const char *exts[2] = {"tx", "exr"};
  for (int e = 0; e < 2; e++) {
    long size[3];
    unsigned char *bytes[3];
    const int levels[3] = {1, 12, 4};
    for (int i = 0; i < 4; i++) {
      char name[32];
      snprintf(name, sizeof name, "z%d.%s", i, exts[e]);
      tk_mip_write_opts wo;
      tk_mip_write_opts_init(&wo);
      wo.zip_level = i < 3 ? levels[i] : 0;
      const char *path = tmp_file(name);
      CHECK_OK(tk_mip_write(NULL, path, &c, &wo));
      unsigned char *d = NULL;
      long n = file_bytes(path, &d);
      if (i < 3) {
        size[i] = n, bytes[i] = d;
      } else { /* the default: level 4's file */
        CHECK(n == size[2] && d && !memcmp(d, bytes[2], (size_t)n));
        free(d);
      }
      tk_mip_chain r;
      CHECK_OK(tk_mip_read(NULL, path, &r));
      if (e == 0) /* the .tx stores the chain as it is (the .exr holds half) */
        for (int k = 0; k < r.num_levels; k++) CHECK(same_pixels(&c.levels[k], &r.levels[k]));
      tk_mip_chain_free(NULL, &r);
      unlink(path);
    }
    fprintf(stderr, "  .%s: level 1 %ld bytes, 4 %ld, 12 %ld\n", exts[e], size[0], size[2], size[1]);
    CHECK(size[1] < size[0]);
    for (int i = 0; i < 3; i++) free(bytes[i]);
  }
  tk_mip_chain_free(NULL, &c);
}


TEST(software_read_without_openimageio) {
  /* texmip -u reads the Software string of .tx / .tif (classic and BigTIFF)
   * and .exr outputs itself; it must be what OpenImageIO reads */
  tk_mip_chain c;
  chain_of(70, 40, 3, TK_ALPHA_NONE, &c);
  const char *names[3] = {"sw.tx", "sw_big.tif", "sw.exr"};
  for (int i = 0; i < 3; i++) {
    if (i == 2 && !tk_io_has_openexr()) continue;
    tk_mip_write_opts wo;
    tk_mip_write_opts_init(&wo);
    wo.options = "texmip filter=box a test";
    char path[1024];
    snprintf(path, sizeof path, "%s", tmp_file(names[i]));
    tk__tiff_force_big = i == 1;
    CHECK_OK(tk_mip_write(NULL, path, &c, &wo));
    tk__tiff_force_big = 0;
    char ours[700], want[700];
    snprintf(want, sizeof want, "maketx-compatible texkit %s : texmip filter=box a test", tk_version());
    CHECK(tk__read_software(path, ours, sizeof ours) == 1);
    CHECK(!strcmp(ours, want));
    char ref[700];
    CHECK_OK(tk_image_read_attribute(NULL, path, "Software", ref, sizeof ref));
    CHECK(!strcmp(ref, want));
    unlink(path);
  }
  /* not a TIFF or EXR, and a missing file: not found (the caller asks OIIO) */
  char buf[64];
  CHECK(tk__read_software("/nonexistent/x.tx", buf, sizeof buf) == 0);
  tk_mip_chain_free(NULL, &c);
}

TEST(tx_bigtiff_layout) {
  /* files past 4 GB are BigTIFF (64-bit offsets); forced here on a small
   * chain, every level must read back the same */
  SKIP_UNLESS(tk_io_has_images(), "built without OpenImageIO");
  tk_mip_chain c, r;
  chain_of(150, 70, 3, TK_ALPHA_NONE, &c);
  const char *p = tmp_file("big.tx");
  tk__tiff_force_big = 1;
  tk_status s = tk_mip_write(NULL, p, &c, NULL);
  tk__tiff_force_big = 0;
  CHECK_OK(s);
  unsigned char *d = NULL;
  long n = file_bytes(p, &d);
  CHECK(n > 16 && d[0] == 'I' && d[1] == 'I' && d[2] == 43); /* BigTIFF magic */
  free(d);
  CHECK_OK(tk_mip_read(NULL, p, &r));
  CHECK_INT(r.num_levels, c.num_levels);
  for (int k = 0; k < r.num_levels && k < c.num_levels; k++) CHECK(same_pixels(&c.levels[k], &r.levels[k]));
  char buf[64];
  CHECK_OK(tk_image_read_attribute(NULL, p, "textureformat", buf, sizeof buf));
  CHECK(!strcmp(buf, "Plain Texture"));
  unlink(p);
  tk_mip_chain_free(NULL, &c);
  tk_mip_chain_free(NULL, &r);
}

TEST(dds_layout) {
  /* our own writer: the header fields by hand, then OpenImageIO's reader */
  tk_mip_chain c;
  chain_of(16, 8, 4, TK_ALPHA_STRAIGHT, &c);
  const char *p = tmp_file("c.dds");
  CHECK_OK(tk_mip_write(NULL, p, &c, NULL));
  FILE *f = fopen(p, "rb");
  uint8_t h[128];
  CHECK(f && fread(h, 1, 128, f) == 128);
  long size = 0;
  if (f) {
    fseek(f, 0, SEEK_END);
    size = ftell(f);
    fclose(f);
  }
  CHECK(!memcmp(h, "DDS ", 4));
  uint32_t v;
  memcpy(&v, h + 12, 4);
  CHECK_INT(v, 8);   /* height */
  memcpy(&v, h + 16, 4);
  CHECK_INT(v, 16);  /* width */
  memcpy(&v, h + 28, 4);
  CHECK_INT(v, 5);   /* 16x8 8x4 4x2 2x1 1x1 */
  memcpy(&v, h + 88, 4);
  CHECK_INT(v, 32);  /* bits per pixel */
  /* A8R8G8B8: B, G, R, A in memory */
  const uint32_t masks[4] = {0x00ff0000u, 0x0000ff00u, 0x000000ffu, 0xff000000u};
  for (int m = 0; m < 4; m++) {
    memcpy(&v, h + 92 + 4 * m, 4);
    CHECK_INT(v, masks[m]);
  }
  CHECK_INT(size, 128 + 4 * (16 * 8 + 8 * 4 + 4 * 2 + 2 * 1 + 1));
  if (tk_io_has_images()) {
    tk_mip_chain r;
    CHECK_OK(tk_mip_read(NULL, p, &r));
    CHECK_INT(r.num_levels, 5);
    for (int k = 0; k < r.num_levels && k < 5; k++) {
      CHECK_INT(r.levels[k].width, c.levels[k].width);
      /* straight RGBA8 as stored */
      const uint8_t *a = c.levels[k].data, *b = r.levels[k].data;
      int n = c.levels[k].width * c.levels[k].height * 4, same = r.levels[k].channels == 4;
      for (int i = 0; same && i < n; i++) same = a[i] == b[i];
      if (!same) fprintf(stderr, "  dds level %d differs\n", k);
      CHECK(same);
    }
    tk_mip_chain_free(NULL, &r);
  }
  unlink(p);
  tk_mip_chain_free(NULL, &c);
  /* RGBA, RGB (opaque), grey and grey + alpha: every level as B, G, R, A
   * (grey as R = G = B), the bytes as stored, by bands of rows */
  const int channels[4] = {4, 3, 1, 2};
  for (int t = 0; t < 4; t++) {
    const int nc = channels[t], alpha = nc == 2 || nc == 4;
    chain_of(600, 500, nc, alpha ? TK_ALPHA_STRAIGHT : TK_ALPHA_NONE, &c); /* level 0: 1.2 MB, two bands */
    CHECK_OK(tk_mip_write(NULL, p, &c, NULL));
    f = fopen(p, "rb");
    size_t levels_bytes = 0;
    for (int k = 0; k < c.num_levels; k++) levels_bytes += (size_t)c.levels[k].width * c.levels[k].height * 4;
    uint8_t *all = malloc(128 + levels_bytes + 1);
    CHECK(f && all && fread(all, 1, 128 + levels_bytes + 1, f) == 128 + levels_bytes); /* nothing more */
    if (f) fclose(f);
    int same = all != NULL;
    size_t at = 128;
    for (int k = 0; same && k < c.num_levels; k++)
      for (int32_t y = 0; y < c.levels[k].height; y++)
        for (int32_t x = 0; x < c.levels[k].width; x++, at += 4) {
          const uint8_t *s = (const uint8_t *)tk_image_row(&c.levels[k], y) + nc * x;
          const uint8_t r = s[0], g = nc >= 3 ? s[1] : r, b = nc >= 3 ? s[2] : r, a = alpha ? s[nc - 1] : 255;
          same &= all[at] == b && all[at + 1] == g && all[at + 2] == r && all[at + 3] == a;
        }
    if (!same) fprintf(stderr, "  %d channels: bytes differ\n", nc);
    CHECK(same);
    free(all);
    unlink(p);
    tk_mip_chain_free(NULL, &c);
  }
}

TEST(dds_dx10_layout) {
  /* opts.dds_dx10: the DX10 header after the legacy one (fourCC "DX10"),
   * DXGI 29 = R8G8B8A8_UNORM_SRGB for an sRGB chain and 28 = _UNORM for one
   * tagged otherwise, a 2D texture, straight alpha (1) or opaque (3); every
   * level as R, G, B, A; tk_mip_read (our reader: OpenImageIO 2.4 refuses the
   * header) gives every level back, tagged sRGB for 29 */
  for (int t = 0; t < 2; t++) {
    tk_mip_chain c;
    chain_of(20, 12, t ? 3 : 4, t ? TK_ALPHA_NONE : TK_ALPHA_STRAIGHT, &c);
    if (t)
      for (int k = 0; k < c.num_levels; k++) c.levels[k].colorspace = TK_COLOR_LINEAR;
    const char *p = tmp_file("x.dds");
    tk_mip_write_opts wo;
    tk_mip_write_opts_init(&wo);
    wo.dds_dx10 = 1;
    CHECK_OK(tk_mip_write(NULL, p, &c, &wo));
    FILE *f = fopen(p, "rb");
    uint8_t h[148];
    CHECK(f && fread(h, 1, 148, f) == 148);
    if (f) fclose(f);
    uint32_t v[5];
    memcpy(v, h + 128, sizeof v);
    CHECK(!memcmp(h + 84, "DX10", 4));
    CHECK_INT(v[0], t ? 28 : 29);
    CHECK_INT(v[1], 3);
    CHECK_INT(v[3], 1);
    CHECK_INT(v[4], t ? 3 : 1);
    tk_mip_chain r;
    CHECK_OK(tk_mip_read(NULL, p, &r));
    CHECK_INT(r.num_levels, c.num_levels);
    CHECK_INT(r.levels[0].colorspace, t ? TK_COLOR_UNKNOWN : TK_COLOR_SRGB);
    for (int k = 0; k < r.num_levels && k < c.num_levels; k++) {
      int same = r.levels[k].channels == 4 && r.levels[k].width == c.levels[k].width &&
                 r.levels[k].height == c.levels[k].height;
      for (int32_t y = 0; same && y < c.levels[k].height; y++)
        for (int32_t x = 0; same && x < c.levels[k].width; x++) {
          const uint8_t *a = (const uint8_t *)tk_image_row(&c.levels[k], y) + c.levels[k].channels * x;
          const uint8_t *b = (const uint8_t *)tk_image_row(&r.levels[k], y) + 4 * x;
          same = a[0] == b[0] && a[1] == b[1] && a[2] == b[2] && b[3] == (t ? 255 : a[3]);
        }
      if (!same) fprintf(stderr, "  dx10 %d: level %d differs\n", t, k);
      CHECK(same);
    }
    tk_mip_chain_free(NULL, &r);
    /* a truncated file is an error, as for every DDS */
    FILE *g = fopen(p, "r+b");
    CHECK(g && ftruncate(fileno(g), 148 + 20 * 12 * 4 - 1) == 0);
    if (g) fclose(g);
    tk_test_log log = {0};
    tk_ctx ctx = tk_test_ctx(&log);
    CHECK(tk_mip_read(&ctx, p, &r) != TK_OK);
    CHECK(strstr(log.text, "truncated") != NULL);
    unlink(p);
    tk_mip_chain_free(NULL, &c);
  }
}

TEST(bad_mip_outputs) {
  tk_mip_chain c;
  chain_of(8, 8, 3, TK_ALPHA_NONE, &c);
  tk_test_log log = {0};
  tk_ctx ctx = tk_test_ctx(&log);
  if (tk_io_has_images()) {
    CHECK_STATUS(tk_mip_write(&ctx, tmp_file("x.png"), &c, NULL), TK_ERR_UNSUPPORTED);
    CHECK(strstr(log.text, "x.png") && strstr(log.text, ".tx"));
  }
  tk_mip_chain empty = {0};
  CHECK_STATUS(tk_mip_write(&ctx, tmp_file("y.tx"), &empty, NULL), TK_ERR_INVALID_ARG);
  CHECK(access(tmp_file("y.tx"), F_OK) != 0);
  /* a folder that is not there: the path named, nothing written */
  log.text[0] = 0;
  CHECK(tk_mip_write(&ctx, "/nonexistent-texkit-dir/z.tx", &c, NULL) != TK_OK);
  CHECK(strstr(log.text, "/nonexistent-texkit-dir/z.tx") != NULL);
  tk_mip_write_opts wo;
  tk_mip_write_opts_init(&wo);
  wo.tile_size = 40; /* TIFF tiles are multiples of 16 */
  CHECK_STATUS(tk_mip_write(&ctx, tmp_file("t40.tx"), &c, &wo), TK_ERR_INVALID_ARG);
  CHECK(access(tmp_file("t40.tx"), F_OK) != 0);
  tk_mip_chain_free(NULL, &c);
}

TEST(plain_exr_is_scanline) {
  /* tk_image_write's EXR (texconv x.jpg -o x.exr) is a scanline image, as
   * EXR writers make one; the mip writer's is tiled. OpenImageIO reads the
   * pixels back. */
  SKIP_UNLESS(tk_io_has_openexr() && tk_io_has_images(), "built without OpenEXR or OpenImageIO");
  tk_image img;
  CHECK_OK(tk_image_alloc(NULL, 70, 37, 3, TK_FORMAT_F32, &img)); /* 37 rows: a short last chunk */
  img.colorspace = TK_COLOR_LINEAR;
  for (int i = 0; i < 70 * 37 * 3; i++) ((float *)img.data)[i] = (float)(i % 29) / 7;
  const char *p = tmp_file("plain.exr");
  CHECK_OK(tk_image_write(NULL, p, &img, NULL));
  unsigned char *d = NULL;
  long n = file_bytes(p, &d);
  CHECK(n > 8 && d[0] == 0x76 && d[4] == 2 && (d[5] & 0x02) == 0); /* version 2, not single-tile */
  free(d);
  tk_mip_chain r;
  CHECK_OK(tk_mip_read(NULL, p, &r)); /* OpenImageIO */
  CHECK_INT(r.num_levels, 1);
  CHECK(same_pixels(&img, &r.levels[0]));
  tk_mip_chain_free(NULL, &r);
  tk_mip_chain c;
  CHECK_OK(tk_mip_build(NULL, &img, NULL, &c));
  CHECK_OK(tk_mip_write(NULL, p, &c, NULL));
  n = file_bytes(p, &d);
  CHECK(n > 8 && (d[5] & 0x02) != 0); /* tiled */
  free(d);
  unlink(p);
  tk_mip_chain_free(NULL, &c);
  tk_image_free(NULL, &img);
}

TEST(mip_write_opts_checked) {
  /* every option checked at the boundary, the refused one named with the
   * file, nothing written; a zero-initialised struct means the defaults */
  tk_mip_chain c;
  chain_of(20, 12, 3, TK_ALPHA_NONE, &c);
  tk_test_log log = {0};
  tk_ctx ctx = tk_test_ctx(&log);
  const char *exts[3] = {"tx", "exr", "dds"};
  for (int e = 0; e < 3; e++) {
    if (e == 1 && !tk_io_has_openexr()) continue;
    char path[1024], name[16];
    snprintf(name, sizeof name, "o.%s", exts[e]);
    snprintf(path, sizeof path, "%s", tmp_file(name));
    struct {
      int field, value;
      const char *says;
    } bad[] = {{0, 7, "opts.wrap_s 7 is not a wrap mode"}, {1, -1, "opts.wrap_t -1 is not a wrap mode"},
               {2, 9, "opts.format 9 is not"}, {3, 13, "opts.zip_level 13"}, {4, -64, "opts.tile_size -64"},
               {5, 2, "opts.texture_format 2 is not"}, {6, 1, "opts.num_attrs 1 without opts.attrs"},
               {7, 0, "opts.attrs[0] has no name or no value"}, {8, 3, "opts.attrs[0].type 3 is not a type"},
               {9, 2, "opts.dds_dx10 2 is not 0 or 1"}};
    for (int i = 0; i < 10; i++) {
      tk_mip_write_opts wo;
      tk_mip_write_opts_init(&wo);
      if (bad[i].field == 0) wo.wrap_s = (tk_wrap)bad[i].value;
      if (bad[i].field == 1) wo.wrap_t = (tk_wrap)bad[i].value;
      if (bad[i].field == 2) wo.format = (tk_format)bad[i].value;
      if (bad[i].field == 3) wo.zip_level = bad[i].value;
      if (bad[i].field == 4) wo.tile_size = bad[i].value;
      if (bad[i].field == 5) wo.texture_format = (tk_texture_format)bad[i].value;
      tk_attr attr = {"Artist", bad[i].field == 7 ? NULL : "A", TK_ATTR_STRING, 0};
      if (bad[i].field == 8) attr.type = (tk_attr_type)bad[i].value;
      if (bad[i].field == 9) wo.dds_dx10 = bad[i].value;
      if (bad[i].field >= 6 && bad[i].field <= 8) wo.num_attrs = 1, wo.attrs = bad[i].field == 6 ? NULL : &attr;
      log.text[0] = 0;
      CHECK_STATUS(tk_mip_write(&ctx, path, &c, &wo), TK_ERR_INVALID_ARG);
      if (!strstr(log.text, bad[i].says) || strncmp(log.text, path, strlen(path)))
        fprintf(stderr, "  .%s: '%s' not in: %s", exts[e], bad[i].says, log.text);
      CHECK(strstr(log.text, bad[i].says) && !strncmp(log.text, path, strlen(path)));
      CHECK(access(path, F_OK) != 0);
    }
    /* zero-initialised: the defaults, the bytes of NULL options */
    tk_mip_write_opts zero;
    memset(&zero, 0, sizeof zero);
    unsigned char *a = NULL, *b = NULL;
    CHECK_OK(tk_mip_write(&ctx, path, &c, NULL));
    long na = file_bytes(path, &a);
    CHECK_OK(tk_mip_write(&ctx, path, &c, &zero));
    long nb = file_bytes(path, &b);
    CHECK(na > 0 && na == nb && !memcmp(a, b, (size_t)na));
    free(a);
    free(b);
    unlink(path);
  }
  /* EXR takes zip or none only; DDS is uncompressed and says so */
  tk_mip_write_opts wo;
  tk_mip_write_opts_init(&wo);
  wo.compression = "piz";
  if (tk_io_has_openexr()) {
    log.text[0] = 0;
    CHECK_STATUS(tk_mip_write(&ctx, tmp_file("p.exr"), &c, &wo), TK_ERR_INVALID_ARG);
    CHECK(strstr(log.text, "opts.compression 'piz'") != NULL);
  }
  wo.compression = "zip";
  log.text[0] = 0, log.warnings = 0;
  CHECK_OK(tk_mip_write(&ctx, tmp_file("w.dds"), &c, &wo));
  CHECK(log.warnings == 1 && strstr(log.text, "uncompressed"));
  unlink(tmp_file("w.dds"));
  tk_mip_chain_free(NULL, &c);
}

TEST(tx_exif_colorspace_of_srgb) {
  /* an sRGB .tx carries EXIF ColorSpace 1 in every level (a sub-directory
   * of its own, as maketx writes it); a linear one has none */
  SKIP_UNLESS(tk_io_has_images(), "built without OpenImageIO");
  for (int srgb = 0; srgb < 2; srgb++) {
    tk_image img;
    CHECK_OK(tk_image_alloc(NULL, 40, 24, 3, TK_FORMAT_U8, &img));
    img.colorspace = srgb ? TK_COLOR_SRGB : TK_COLOR_LINEAR;
    for (int k = 0; k < 40 * 24 * 3; k++) ((uint8_t *)img.data)[k] = (uint8_t)(k * 7);
    tk_mip_chain c;
    CHECK_OK(tk_mip_build(NULL, &img, NULL, &c));
    const char *p = tmp_file("exif.tx");
    CHECK_OK(tk_mip_write(NULL, p, &c, NULL));
    char buf[64] = "";
    tk_status s = tk_image_read_attribute(NULL, p, "Exif:ColorSpace", buf, sizeof buf);
    if (srgb) {
      CHECK_OK(s);
      CHECK(!strcmp(buf, "1"));
    } else {
      CHECK(s != TK_OK || !buf[0]);
    }
    unlink(p);
    tk_mip_chain_free(NULL, &c);
    tk_image_free(NULL, &img);
  }
}

TEST(colorspace_tags_of_every_space) {
  /* linear and ACEScg .tx files name their space (TIFF has no tag: the
   * description holds oiio:ColorSpace=, which our reader takes back); EXRs
   * name it and carry the primaries (chromaticities: Rec.709 or AP1) */
  SKIP_UNLESS(tk_io_has_images() && tk_io_has_openexr(), "built without OpenImageIO or OpenEXR");
  const tk_colorspace spaces[2] = {TK_COLOR_LINEAR, TK_COLOR_ACESCG};
  const float red_x[2] = {0.64f, 0.713f};
  for (int i = 0; i < 2; i++) {
    tk_image img;
    CHECK_OK(tk_image_alloc(NULL, 24, 16, 3, TK_FORMAT_F32, &img));
    img.colorspace = spaces[i];
    for (int k = 0; k < 24 * 16 * 3; k++) ((float *)img.data)[k] = (float)(k % 13) / 8;
    tk_mip_chain c;
    CHECK_OK(tk_mip_build(NULL, &img, NULL, &c));
    const char *names[2] = {"cs.tx", "cs.exr"};
    for (int e = 0; e < 2; e++) {
      char path[1024];
      snprintf(path, sizeof path, "%s", tmp_file(names[e]));
      CHECK_OK(tk_mip_write(NULL, path, &c, NULL));
      tk_image back;
      CHECK_OK(tk_image_read_info(NULL, path, &back));
      if (back.colorspace != spaces[i])
        fprintf(stderr, "  %s: read back as %s\n", path, tk_colorspace_name(back.colorspace));
      CHECK_INT(back.colorspace, spaces[i]);
      if (e == 1) {
        char buf[256];
        float x = 0;
        CHECK_OK(tk_image_read_attribute(NULL, path, "chromaticities", buf, sizeof buf));
        CHECK(sscanf(buf, "%f", &x) == 1);
        CHECK_NEAR(x, red_x[i], 1e-6);
      }
      unlink(path);
    }
    tk_mip_chain_free(NULL, &c);
    tk_image_free(NULL, &img);
  }
}

TEST(formats_as_asked_or_said) {
  /* a storage the file format cannot hold is said, never silently swapped:
   * EXR asked for 8 bits warns that it writes half; half asked of EXR and of
   * a .tx is written without a word */
  SKIP_UNLESS(tk_io_has_openexr(), "built without OpenEXR");
  tk_mip_chain c;
  chain_of(20, 12, 3, TK_ALPHA_NONE, &c);
  tk_test_log log = {0};
  tk_ctx ctx = tk_test_ctx(&log);
  tk_mip_write_opts wo;
  tk_mip_write_opts_init(&wo);
  wo.format = TK_FORMAT_U8;
  const char *p = tmp_file("u8.exr");
  CHECK_OK(tk_mip_write(&ctx, p, &c, &wo));
  CHECK_INT(log.warnings, 1);
  CHECK(strstr(log.text, p) && strstr(log.text, "written as half"));
  log.text[0] = 0, log.warnings = 0;
  wo.format = TK_FORMAT_F16;
  CHECK_OK(tk_mip_write(&ctx, p, &c, &wo));
  CHECK_OK(tk_mip_write(&ctx, tmp_file("h.tx"), &c, &wo));
  CHECK_INT(log.warnings, 0);
  unlink(p);
  unlink(tmp_file("h.tx"));
  tk_mip_chain_free(NULL, &c);
}

TEST_MAIN()
