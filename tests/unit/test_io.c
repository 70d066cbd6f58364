/* Files: image round trips per format, bad files, atomic writes, colour
 * through OpenColorIO, mesh formats and adjacency through OpenMesh. */
#define _POSIX_C_SOURCE 200809L
#include "internal_io.h"
#include "texkit/texkit.h"
#include "tk_test.h"

#include <dirent.h>
#include <stddef.h>
#include <stdint.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

static const char *tmp_dir(void) {
  const char *t = getenv("TK_TEST_TMP");
  return t && *t ? t : "/tmp";
}

/* A fresh folder per case, so leftover temporary files can be counted. */
static const char *case_dir(const char *name) {
  static char d[1024];
  snprintf(d, sizeof d, "%s/io-%d-%s", tmp_dir(), (int)getpid(), name);
  mkdir(d, 0777);
  return d;
}

static char *in_dir(const char *dir, const char *name) {
  static char buf[8][1024];
  static int k;
  char *p = buf[k++ % 8];
  snprintf(p, 1024, "%s/%s", dir, name);
  return p;
}

static int count_files(const char *dir, const char *needle) {
  DIR *d = opendir(dir);
  int n = 0;
  struct dirent *e;
  while (d && (e = readdir(d)))
    if (e->d_name[0] != '.' || (needle && strstr(e->d_name, needle))) n += !needle || strstr(e->d_name, needle) != NULL;
  if (d) closedir(d);
  return n;
}

/* A test pattern: smooth ramps plus a per-pixel hash, every channel distinct. */
static void fill_pattern(tk_image *img) {
  for (int y = 0; y < img->height; y++)
    for (int x = 0; x < img->width; x++)
      for (int c = 0; c < img->channels; c++) {
        double v = (double)((x * 7 + y * 13 + c * 29) % 256) / 255.0;
        size_t i = ((size_t)y * (size_t)img->width + (size_t)x) * (size_t)img->channels + (size_t)c;
        switch (img->format) {
        case TK_FORMAT_U8: ((uint8_t *)img->data)[i] = (uint8_t)(v * 255 + 0.5); break;
        case TK_FORMAT_U16: ((uint16_t *)img->data)[i] = (uint16_t)(v * 65535 + 0.5); break;
        case TK_FORMAT_F16: ((uint16_t *)img->data)[i] = tk_float_to_half((float)(v * 4 - 1)); break;
        default: ((float *)img->data)[i] = (float)(v * 4 - 1); break;
        }
      }
}

static size_t image_bytes(const tk_image *img) {
  return tk_image_row_bytes(img) * (size_t)img->height;
}

/* Writes img to dir/name, reads it back, and checks it is identical; and,
 * when the build has OpenImageIO, that OpenImageIO's reader (libpng,
 * OpenEXR's C++ library: code that is not ours) reads the same pixels, so a
 * bug symmetric in our writer and reader cannot pass. */
static void round_trip_exact(const char *dir, const char *name, int channels, tk_format fmt,
                             tk_colorspace cs, tk_alpha alpha) {
  tk_image a, b;
  CHECK_OK(tk_image_alloc(NULL, 37, 23, channels, fmt, &a));
  a.colorspace = cs;
  a.alpha = alpha;
  fill_pattern(&a);
  const char *p = in_dir(dir, name);
  CHECK_OK(tk_image_write(NULL, p, &a, NULL));
  CHECK_OK(tk_image_read(NULL, p, &b));
  if (b.data) {
    /* TIFF stores half as float: compare values when only the storage grew */
    tk_image wide = {0};
    if (b.format == TK_FORMAT_F32 && a.format == TK_FORMAT_F16 && !strstr(name, ".exr")) {
      CHECK_OK(tk_image_convert_new(NULL, &a, TK_FORMAT_F32, a.channels, a.colorspace, a.alpha, &wide));
      tk_image_free(NULL, &a);
      a = wide;
    }
    int same = b.width == a.width && b.height == a.height && b.channels == a.channels &&
               b.format == a.format && !memcmp(a.data, b.data, image_bytes(&a));
    if (!same)
      fprintf(stderr, "  %s: read back %dx%d x%d %s\n", name, b.width, b.height, b.channels,
              tk_format_name(b.format));
    CHECK(same);
    CHECK_INT(b.alpha, alpha);
    if (cs != TK_COLOR_UNKNOWN) CHECK_INT(b.colorspace, cs);
    if (tk_io_has_images()) {
      tk_image o;
      CHECK_OK(tk__oiio_read(NULL, p, &o, 1));
      const int same_o = o.data && o.width == b.width && o.height == b.height && o.channels == b.channels &&
                         o.format == b.format && !memcmp(o.data, b.data, image_bytes(&b));
      if (!same_o)
        fprintf(stderr, "  %s: OpenImageIO reads %dx%d x%d %s, other pixels\n", name, o.width, o.height,
                o.channels, tk_format_name(o.format));
      CHECK(same_o);
      tk_image_free(NULL, &o);
    }
  }
  tk_image_free(NULL, &a);
  tk_image_free(NULL, &b);
}

TEST(png_round_trip) { /* our PNG code is in every build */
  const char *d = case_dir("png");
  round_trip_exact(d, "rgba8.png", 4, TK_FORMAT_U8, TK_COLOR_SRGB, TK_ALPHA_STRAIGHT);
  round_trip_exact(d, "rgb16.png", 3, TK_FORMAT_U16, TK_COLOR_SRGB, TK_ALPHA_NONE);
  round_trip_exact(d, "grey8.png", 1, TK_FORMAT_U8, TK_COLOR_SRGB, TK_ALPHA_NONE);
  round_trip_exact(d, "greyalpha16.png", 2, TK_FORMAT_U16, TK_COLOR_SRGB, TK_ALPHA_STRAIGHT);
  CHECK_INT(count_files(d, ".tmp-"), 0);
}

TEST(tiff_round_trip) {
  SKIP_UNLESS(tk_io_has_images(), "built without OpenImageIO");
  const char *d = case_dir("tiff");
  round_trip_exact(d, "rgba8.tif", 4, TK_FORMAT_U8, TK_COLOR_UNKNOWN, TK_ALPHA_STRAIGHT);
  round_trip_exact(d, "rgb16.tif", 3, TK_FORMAT_U16, TK_COLOR_UNKNOWN, TK_ALPHA_NONE);
  round_trip_exact(d, "rgbf.tif", 3, TK_FORMAT_F32, TK_COLOR_UNKNOWN, TK_ALPHA_NONE);
  round_trip_exact(d, "greyh.tif", 1, TK_FORMAT_F16, TK_COLOR_UNKNOWN, TK_ALPHA_NONE);
}

TEST(exr_round_trip) {
  SKIP_UNLESS(tk_io_has_openexr(), "built without OpenEXR (our EXR writer and reader)");
  const char *d = case_dir("exr");
  round_trip_exact(d, "rgbf.exr", 3, TK_FORMAT_F32, TK_COLOR_LINEAR, TK_ALPHA_NONE);
  round_trip_exact(d, "rgbah.exr", 4, TK_FORMAT_F16, TK_COLOR_LINEAR, TK_ALPHA_PREMULTIPLIED);
  round_trip_exact(d, "greyf.exr", 1, TK_FORMAT_F32, TK_COLOR_LINEAR, TK_ALPHA_NONE);
  /* straight alpha is premultiplied on the way into EXR */
  float px[8] = {0.8f, 0.4f, 0.2f, 0.5f, 1.0f, 1.0f, 1.0f, 0.0f};
  tk_image s = {px, 2, 1, 4, TK_FORMAT_F32, TK_COLOR_LINEAR, TK_ALPHA_STRAIGHT, 0}, r;
  const char *p = in_dir(d, "straight.exr");
  CHECK_OK(tk_image_write(NULL, p, &s, NULL));
  CHECK_OK(tk_image_read(NULL, p, &r));
  if (r.data) {
    CHECK_INT(r.alpha, TK_ALPHA_PREMULTIPLIED);
    CHECK_INT(r.format, TK_FORMAT_F32);
    const float *q = r.data;
    CHECK_NEAR(q[0], 0.4, 1e-7);
    CHECK_NEAR(q[3], 0.5, 1e-7);
    CHECK(q[4] == 0.0f && q[7] == 0.0f);
  }
  tk_image_free(NULL, &r);
  /* a plain EXR (ours, through OpenEXRCore): one level, as OpenImageIO sees it */
  {
    tk_image img;
    CHECK_OK(tk_image_alloc(NULL, 150, 70, 3, TK_FORMAT_F32, &img));
    img.colorspace = TK_COLOR_LINEAR;
    fill_pattern(&img);
    const char *pp = in_dir(d, "plain.exr");
    CHECK_OK(tk_image_write(NULL, pp, &img, NULL));
    if (tk_io_has_images()) {
      tk_mip_chain ch;
      CHECK_OK(tk_mip_read(NULL, pp, &ch));
      CHECK_INT(ch.num_levels, 1);
      CHECK(ch.num_levels == 1 && !memcmp(ch.levels[0].data, img.data, image_bytes(&img)));
      tk_mip_chain_free(NULL, &ch);
    }
    tk_image_free(NULL, &img);
  }
  /* 8-bit sRGB data in EXR: stored as half, values kept */
  uint8_t b8[3] = {0, 128, 255};
  tk_image g = {b8, 3, 1, 1, TK_FORMAT_U8, TK_COLOR_DATA, TK_ALPHA_NONE, 0};
  p = in_dir(d, "u8.exr");
  CHECK_OK(tk_image_write(NULL, p, &g, NULL));
  CHECK_OK(tk_image_read(NULL, p, &r));
  if (r.data) {
    CHECK_INT(r.format, TK_FORMAT_F16);
    CHECK_NEAR(tk_half_to_float(((uint16_t *)r.data)[1]), 128 / 255.0, 1e-3);
  }
  tk_image_free(NULL, &r);
}

/* The two EXR readers side by side (internal_io.h) */

static int same_image(const tk_image *a, const tk_image *b) {
  if (a->width != b->width || a->height != b->height || a->channels != b->channels || a->format != b->format ||
      a->alpha != b->alpha || a->colorspace != b->colorspace)
    return 0;
  for (int y = 0; y < a->height; y++)
    if (memcmp(tk_image_row(a, y), tk_image_row(b, y), tk_image_row_bytes(a))) return 0;
  return 1;
}

/* Reads path with our EXR reader (which must take it: no fallback), on 1
 * and 2 threads, and with OpenImageIO: the same image every time. */
static void exr_like_oiio(const char *path, const char *what) {
  tk_ctx one, two;
  tk_ctx_init(&one);
  tk_ctx_init(&two);
  one.threads = 1, two.threads = 2;
  tk_image a = {0}, b = {0}, ref = {0}, info = {0};
  int fb1 = 1, fb2 = 1, fb3 = 1;
  CHECK_OK(tk__exr_read(&one, path, &a, 1, &fb1));
  CHECK_OK(tk__exr_read(&two, path, &b, 1, &fb2));
  CHECK_OK(tk__exr_read(&two, path, &info, 0, &fb3));
  CHECK_OK(tk__oiio_read(NULL, path, &ref, 1));
  const int ok = !fb1 && !fb2 && !fb3 && same_image(&a, &ref) && same_image(&b, &ref) && !info.data &&
                 info.width == ref.width && info.channels == ref.channels && info.format == ref.format;
  if (!ok) fprintf(stderr, "  %s: our EXR reader differs from OpenImageIO's (fallback %d)\n", what, fb1);
  CHECK(ok);
  tk_image_free(NULL, &a);
  tk_image_free(NULL, &b);
  tk_image_free(NULL, &ref);
}

TEST(exr_reader_matches_openimageio) {
  SKIP_UNLESS(tk_io_has_images() && tk_io_has_openexr(), "built without OpenImageIO or OpenEXR");
  const char *d = case_dir("exrread");
  static const char *comps[] = {"none", "rle", "zips", "zip", "piz", "pxr24", "b44", "b44a"};
  const tk_format fmts[2] = {TK_FORMAT_F16, TK_FORMAT_F32};
  int files = 0;
  for (size_t ci = 0; ci < sizeof comps / sizeof comps[0]; ci++)
    for (int fi = 0; fi < 2; fi++)
      for (int nc = 1; nc <= 4; nc++) {
        /* small (one chunk) and large (many chunks, shared by the threads) */
        const int w = nc == 3 ? 613 : 37, h = nc == 3 ? 301 : 23;
        if (ci >= 6 && fi == 1) continue; /* B44 of float: OpenImageIO's (below) */
        tk_image img;
        CHECK_OK(tk_image_alloc(NULL, w, h, nc, fmts[fi], &img));
        img.colorspace = TK_COLOR_LINEAR;
        img.alpha = nc == 2 || nc == 4 ? TK_ALPHA_PREMULTIPLIED : TK_ALPHA_NONE;
        fill_pattern(&img);
        tk_write_opts wo;
        tk_write_opts_init(&wo);
        wo.compression = comps[ci];
        char name[64];
        snprintf(name, sizeof name, "%s_%s_%d.exr", comps[ci], tk_format_name(fmts[fi]), nc);
        const char *p = in_dir(d, name);
        CHECK_OK(tk_image_write(NULL, p, &img, &wo));
        exr_like_oiio(p, name);
        tk_image_free(NULL, &img);
        unlink(p);
        files++;
      }
  /* a kind handed to OpenImageIO (B44 of float): read as it reads it */
  {
    tk_image f32;
    CHECK_OK(tk_image_alloc(NULL, 40, 20, 3, TK_FORMAT_F32, &f32));
    f32.colorspace = TK_COLOR_LINEAR;
    fill_pattern(&f32);
    tk_write_opts wo;
    tk_write_opts_init(&wo);
    wo.compression = "b44";
    const char *p = in_dir(d, "b44f.exr");
    CHECK_OK(tk_image_write(NULL, p, &f32, &wo));
    tk_image ours = {0}, ref = {0};
    int fb = 0;
    CHECK_STATUS(tk__exr_read(NULL, p, &ours, 1, &fb), TK_ERR_UNSUPPORTED);
    CHECK(fb == 1 && !ours.data);
    CHECK_OK(tk_image_read(NULL, p, &ours));
    CHECK_OK(tk__oiio_read(NULL, p, &ref, 1));
    CHECK(same_image(&ours, &ref));
    tk_image_free(NULL, &ours);
    tk_image_free(NULL, &ref);
    tk_image_free(NULL, &f32);
  }
  /* tiled and mip-mapped (our .exr): level 0 */
  tk_image img;
  CHECK_OK(tk_image_alloc(NULL, 200, 130, 4, TK_FORMAT_U8, &img));
  img.colorspace = TK_COLOR_SRGB;
  img.alpha = TK_ALPHA_STRAIGHT;
  fill_pattern(&img);
  tk_mip_chain c;
  CHECK_OK(tk_mip_build(NULL, &img, NULL, &c));
  const char *p = in_dir(d, "mip.exr");
  CHECK_OK(tk_mip_write(NULL, p, &c, NULL));
  exr_like_oiio(p, "tiled mip.exr");
  tk_image r;
  CHECK_OK(tk_image_read(NULL, p, &r));
  CHECK_INT(r.width, 200);
  tk_image_free(NULL, &r);
  tk_mip_chain_free(NULL, &c);
  /* truncated: refused with a message naming the file, never a crash */
  FILE *f = fopen(p, "rb");
  static uint8_t bytes[1 << 20];
  size_t n = f ? fread(bytes, 1, sizeof bytes, f) : 0;
  if (f) fclose(f);
  const char *cut = in_dir(d, "cut.exr");
  for (size_t k = 1; k < 4; k++) { /* within level 0 (the smaller levels follow it) */
    tk_test_write(cut, bytes, n * k / 5);
    tk_test_log log = {0};
    tk_ctx ctx = tk_test_ctx(&log);
    tk_image t = {0};
    tk_status st = tk_image_read(&ctx, cut, &t);
    if (st != TK_ERR_BAD_FILE || t.data || !strstr(log.text, cut))
      fprintf(stderr, "  cut at %zu of %zu: %s, %s", n * k / 5, n, tk_status_name(st), log.text);
    CHECK(st == TK_ERR_BAD_FILE && !t.data && strstr(log.text, cut));
  }
  tk_image_free(NULL, &img);
  fprintf(stderr, "  %d scanline files and a tiled one read alike\n", files);
}


/* tk_image_write takes its options by the rule of base.h: checked, with the
 * option named, and read only as far as the caller's size says. */
TEST(write_opts_checked_and_copied) {
  const char *d = case_dir("wopts");
  tk_image a;
  CHECK_OK(tk_image_alloc(NULL, 8, 8, 3, TK_FORMAT_U8, &a));
  fill_pattern(&a);
  tk_test_log log = {0};
  tk_ctx ctx = tk_test_ctx(&log);
  tk_write_opts o;
  tk_write_opts_init(&o);
  o.format = (tk_format)9;
  CHECK_STATUS(tk_image_write(&ctx, in_dir(d, "a.png"), &a, &o), TK_ERR_INVALID_ARG);
  CHECK(strstr(log.text, "a.png: write opts.format 9") != NULL);
  tk_write_opts_init(&o);
  o.quality = 101;
  CHECK_STATUS(tk_image_write(&ctx, in_dir(d, "a.png"), &a, &o), TK_ERR_INVALID_ARG);
  CHECK(strstr(log.text, "opts.quality 101") != NULL);
  CHECK_INT(count_files(d, NULL), 0);
  /* a caller of an older layout, whose struct ends before `options`: what
   * lies after its size is not read (here a pointer that would crash) */
  SKIP_UNLESS(tk_io_has_openexr(), "built without OpenEXR");
  tk_write_opts_init(&o);
  o.size = (uint32_t)offsetof(tk_write_opts, options);
  memcpy(&o.options, &(uintptr_t){1}, sizeof o.options);
  CHECK_OK(tk_image_write(&ctx, in_dir(d, "a.exr"), &a, &o));
  char sw[512];
  CHECK_OK(tk_image_read_attribute(NULL, in_dir(d, "a.exr"), "Software", sw, sizeof sw));
  CHECK(strstr(sw, "texkit") != NULL);
  tk_image_free(NULL, &a);
}

/* tk_image_read_attribute keeps the last header read (texmip asks for about
 * twenty names of one input): a file replaced, or rewritten in place, is read
 * again, never answered from the old header. */
TEST(read_attribute_sees_a_changed_file) {
  SKIP_UNLESS(tk_io_has_images() && tk_io_has_openexr(), "built without OpenImageIO or OpenEXR");
  const char *d = case_dir("attrcache");
  tk_image a;
  CHECK_OK(tk_image_alloc(NULL, 16, 8, 3, TK_FORMAT_F32, &a));
  tk_write_opts o;
  tk_write_opts_init(&o);
  char *p = in_dir(d, "a.exr"), *q = in_dir(d, "b.exr"), tf[256];
  /* OpenImageIO names OpenEXR's envmap attribute "textureformat" */
  o.envmap = 1;
  CHECK_OK(tk_image_write(NULL, p, &a, &o));
  CHECK_OK(tk_image_read_attribute(NULL, p, "textureformat", tf, sizeof tf));
  CHECK(strstr(tf, "LatLong") != NULL);
  o.envmap = 2;
  CHECK_OK(tk_image_write(NULL, p, &a, &o)); /* a new file renamed over it */
  CHECK_OK(tk_image_read_attribute(NULL, p, "textureformat", tf, sizeof tf));
  CHECK(strstr(tf, "CubeFace") != NULL);
  o.envmap = 1;
  CHECK_OK(tk_image_write(NULL, q, &a, &o));
  FILE *from = fopen(q, "rb"), *to = fopen(p, "wb"); /* the same inode, new bytes */
  CHECK(from && to);
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, from)) > 0) CHECK(fwrite(buf, 1, n, to) == n);
  fclose(from), fclose(to);
  CHECK_OK(tk_image_read_attribute(NULL, p, "textureformat", tf, sizeof tf));
  CHECK(strstr(tf, "LatLong") != NULL);
  tk_image_free(NULL, &a);
}

/* A full disk while OpenEXR writes the header: an error, not a deadlock
 * (its error handler once took the lock the writer held). Run in a child
 * with a file-size limit of 0 bytes and an alarm. */
TEST(exr_write_full_disk_fails) {
  SKIP_UNLESS(tk_io_has_openexr(), "built without OpenEXR");
  const char *d = case_dir("fulldisk");
  const char *names[2] = {"full.exr", "full_mip.exr"};
  for (int mip = 0; mip < 2; mip++) {
    fflush(NULL);
    pid_t pid = fork();
    if (pid == 0) {
      signal(SIGXFSZ, SIG_IGN);
      alarm(20);
      struct rlimit lim = {0, 0};
      setrlimit(RLIMIT_FSIZE, &lim);
      tk_image a;
      if (tk_image_alloc(NULL, 64, 64, 3, TK_FORMAT_F32, &a)) _exit(3);
      tk_ctx ctx;
      tk_ctx_init(&ctx);
      ctx.log = tk_log_discard;
      tk_status s;
      if (mip) {
        tk_mip_chain c;
        if (tk_mip_build(&ctx, &a, NULL, &c)) _exit(3);
        s = tk_mip_write(&ctx, in_dir(d, names[mip]), &c, NULL);
      } else {
        s = tk_image_write(&ctx, in_dir(d, names[mip]), &a, NULL);
      }
      _exit(s == TK_ERR_IO ? 0 : 4);
    }
    int status = 0;
    CHECK(pid > 0 && waitpid(pid, &status, 0) == pid);
    if (!WIFEXITED(status)) fprintf(stderr, "  %s: the writer %s\n", names[mip], WIFSIGNALED(status) && WTERMSIG(status) == SIGALRM ? "hung" : "died");
    CHECK(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  }
  CHECK_INT(count_files(d, NULL), 0); /* no output, no temporary file */
}

/* tk_file_write: temp file and rename, so a symlinked output is replaced,
 * not written through, and a failure names the path. */
TEST(file_write_through_temp_and_rename) {
  const char *d = case_dir("fwrite");
  const char *p = in_dir(d, "a.json"), *victim = in_dir(d, "victim.txt"), *link = in_dir(d, "link.json");
  CHECK_OK(tk_file_write(NULL, p, "{\"a\":1}\n", 8));
  char *data = NULL;
  size_t n = 0;
  CHECK_OK(tk__read_file(NULL, p, &data, &n));
  CHECK(n == 8 && data && !memcmp(data, "{\"a\":1}\n", 8));
  tk_free(NULL, data);
  tk_test_write(victim, "keep", 4);
  CHECK(symlink("victim.txt", link) == 0);
  CHECK_OK(tk_file_write(NULL, link, "new", 3));
  struct stat st;
  CHECK(lstat(link, &st) == 0 && S_ISREG(st.st_mode));
  CHECK(stat(victim, &st) == 0 && st.st_size == 4);
  tk_test_log log = {0};
  tk_ctx ctx = tk_test_ctx(&log);
  CHECK(tk_file_write(&ctx, in_dir(d, "no/such/x.json"), "x", 1) != TK_OK);
  CHECK(strstr(log.text, "no/such/x.json") != NULL);
  CHECK_INT(count_files(d, ".texkit.tmp"), 0);
}

TEST(sha1_of_pixels) {
  /* FIPS 180's examples in plain C and with the SHA instructions (when the
   * processor has them), the two on a long buffer, then images against
   * OpenImageIO's own hash */
  const int had = tk__sha1_accel(1);
  static uint8_t big[1 << 20];
  for (size_t i = 0; i < sizeof big; i++) big[i] = (uint8_t)(i * 2654435761u >> 13);
  char longs[2][41];
  for (int accel = 0; accel < 2; accel++) {
    tk__sha1_accel(accel);
    char h[41];
    tk__sha1_hex("abc", 3, h);
    CHECK(!strcmp(h, "A9993E364706816ABA3E25717850C26C9CD0D89D"));
    tk__sha1_hex("", 0, h);
    CHECK(!strcmp(h, "DA39A3EE5E6B4B0D3255BFEF95601890AFD80709"));
    const char *two = "abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"; /* 56 bytes: two blocks */
    tk__sha1_hex(two, strlen(two), h);
    CHECK(!strcmp(h, "84983E441C3BD26EBAAE4AA1F95129E5E54670F1"));
    tk__sha1_hex(big, sizeof big - 3, longs[accel]);
  }
  CHECK(!strcmp(longs[0], longs[1]));
  fprintf(stderr, "  SHA instructions %s\n", had ? "used" : "not there");
  tk__sha1_accel(had);
  SKIP_UNLESS(tk_io_has_images(), "built without OpenImageIO");
  const tk_format fmts[3] = {TK_FORMAT_U8, TK_FORMAT_U16, TK_FORMAT_F32};
  for (int f = 0; f < 3; f++)
    for (int nc = 1; nc <= 4; nc += 3) {
      tk_image img;
      CHECK_OK(tk_image_alloc(NULL, 67, 29, nc, fmts[f], &img));
      fill_pattern(&img);
      char ours[41], theirs[41];
      CHECK_OK(tk__pixels_sha1(NULL, &img, ours));
      CHECK_OK(tk__oiio_pixels_sha1(NULL, &img, theirs));
      if (strcmp(ours, theirs)) fprintf(stderr, "  %s x%d: %s vs OpenImageIO %s\n", tk_format_name(fmts[f]), nc, ours, theirs);
      CHECK(!strcmp(ours, theirs));
      /* a view with a stride (a window of a wider image) hashes its own pixels */
      tk_image view = img;
      view.width = 30;
      view.stride = tk_image_stride(&img);
      tk_image copy;
      CHECK_OK(tk_image_alloc(NULL, 30, 29, nc, fmts[f], &copy));
      for (int y = 0; y < 29; y++) memcpy(tk_image_row(&copy, y), tk_image_row(&view, y), tk_image_row_bytes(&copy));
      char a[41], b[41];
      CHECK_OK(tk__pixels_sha1(NULL, &view, a));
      CHECK_OK(tk__oiio_pixels_sha1(NULL, &copy, b));
      CHECK(!strcmp(a, b));
      tk_image_free(NULL, &copy);
      tk_image_free(NULL, &img);
    }
}

TEST(hdr_and_jpeg) {
  SKIP_UNLESS(tk_io_has_images(), "built without OpenImageIO");
  const char *d = case_dir("lossy");
  tk_image a, b;
  CHECK_OK(tk_image_alloc(NULL, 64, 32, 3, TK_FORMAT_F32, &a));
  a.colorspace = TK_COLOR_LINEAR;
  float *f = a.data;
  for (int i = 0; i < 64 * 32 * 3; i++) f[i] = (float)(0.01 + (i % 97) * 0.37);
  const char *p = in_dir(d, "ramp.hdr");
  CHECK_OK(tk_image_write(NULL, p, &a, NULL));
  CHECK_OK(tk_image_read(NULL, p, &b));
  if (b.data) {
    CHECK_INT(b.channels, 3);
    const float *g = b.data;
    double worst = 0;
    for (int i = 0; i < 64 * 32 * 3; i++) {
      /* RGBE shares one exponent per pixel: the error is relative to the
       * pixel's largest channel, about 2^-8 of it */
      const float *px = &f[i / 3 * 3];
      double big = fmax(px[0], fmax(px[1], px[2]));
      double e = fabs(g[i] - f[i]) / big;
      if (e > worst) worst = e;
    }
    if (worst >= 1.0 / 128) fprintf(stderr, "  HDR worst error %g of the pixel's largest channel\n", worst);
    CHECK(worst < 1.0 / 128);
  }
  tk_image_free(NULL, &b);
  tk_image_free(NULL, &a);
  /* JPEG: lossy but close on a smooth image; PSNR > 35 dB */
  CHECK_OK(tk_image_alloc(NULL, 64, 64, 3, TK_FORMAT_U8, &a));
  uint8_t *u = a.data;
  for (int y = 0; y < 64; y++)
    for (int x = 0; x < 64; x++)
      for (int c = 0; c < 3; c++) u[(y * 64 + x) * 3 + c] = (uint8_t)(x * 2 + y + c * 20);
  p = in_dir(d, "smooth.jpg");
  CHECK_OK(tk_image_write(NULL, p, &a, NULL));
  CHECK_OK(tk_image_read(NULL, p, &b));
  if (b.data) {
    double se = 0;
    for (int i = 0; i < 64 * 64 * 3; i++) {
      double e = (double)((uint8_t *)b.data)[i] - u[i];
      se += e * e;
    }
    double psnr = 10 * log10(255.0 * 255.0 / (se / (64 * 64 * 3) + 1e-12));
    if (psnr <= 35) fprintf(stderr, "  JPEG PSNR %.1f dB\n", psnr);
    CHECK(psnr > 35);
  }
  tk_image_free(NULL, &b);
  tk_image_free(NULL, &a);
}

/* ---- bad files ---------------------------------------------------------- */

static uint32_t crc32_bytes(const uint8_t *p, size_t n) {
  uint32_t c = 0xffffffffu;
  for (size_t i = 0; i < n; i++) {
    c ^= p[i];
    for (int k = 0; k < 8; k++) c = (c >> 1) ^ (0xedb88320u & (0u - (c & 1u)));
  }
  return ~c;
}

static void put_be32(uint8_t *p, uint32_t v) {
  p[0] = (uint8_t)(v >> 24), p[1] = (uint8_t)(v >> 16), p[2] = (uint8_t)(v >> 8), p[3] = (uint8_t)v;
}

/* A PNG signature, a valid IHDR claiming w x h, a tiny IDAT and IEND: all a
 * decoder sees before it allocates the pixels. */
static size_t png_header(uint8_t *buf, uint32_t w, uint32_t h, uint8_t depth, uint8_t type) {
  static const uint8_t sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  memcpy(buf, sig, 8);
  put_be32(buf + 8, 13);
  memcpy(buf + 12, "IHDR", 4);
  put_be32(buf + 16, w);
  put_be32(buf + 20, h);
  buf[24] = depth, buf[25] = type, buf[26] = 0, buf[27] = 0, buf[28] = 0;
  put_be32(buf + 29, crc32_bytes(buf + 12, 17));
  size_t n = 33;
  static const uint8_t zlib_stub[8] = {0x78, 0x9c, 0x63, 0, 0, 0, 1, 0};
  put_be32(buf + n, sizeof zlib_stub);
  memcpy(buf + n + 4, "IDAT", 4);
  memcpy(buf + n + 8, zlib_stub, sizeof zlib_stub);
  put_be32(buf + n + 8 + sizeof zlib_stub, crc32_bytes(buf + n + 4, 4 + sizeof zlib_stub));
  n += 12 + sizeof zlib_stub;
  put_be32(buf + n, 0);
  memcpy(buf + n + 4, "IEND", 4);
  put_be32(buf + n + 8, crc32_bytes(buf + n + 4, 4));
  return n + 12;
}

static void expect_bad(const char *path, tk_status want, const char *words) {
  tk_test_log log = {0};
  tk_ctx c = tk_test_ctx(&log);
  tk_image img;
  memset(&img, 0x5a, sizeof img);
  tk_status s = tk_image_read(&c, path, &img);
  if (s != want) fprintf(stderr, "  %s: %s (%s)\n", path, tk_status_name(s), log.text);
  CHECK_INT(s, want);
  CHECK(img.data == NULL);
  CHECK(log.errors >= 1);
  CHECK(strstr(log.text, path) != NULL); /* the message names the file */
  if (words && !strstr(log.text, words)) {
    fprintf(stderr, "  %s: message lacks '%s': %s", path, words, log.text);
    CHECK(0);
  }
}

TEST(bad_image_files) {
  SKIP_UNLESS(tk_io_has_images(), "built without OpenImageIO");
  const char *d = case_dir("bad");
  uint8_t buf[4096];
  /* empty */
  const char *empty = in_dir(d, "empty.png");
  tk_test_write(empty, "", 0);
  expect_bad(empty, TK_ERR_BAD_FILE, NULL);
  /* not an image at all */
  const char *text = in_dir(d, "text.png");
  tk_test_write(text, "this is not a picture\n", 22);
  expect_bad(text, TK_ERR_BAD_FILE, NULL);
  /* a header claiming 100000 x 100000 RGB: refused before allocating */
  const char *huge = in_dir(d, "huge.png");
  tk_test_write(huge, buf, png_header(buf, 100000, 100000, 8, 2));
  expect_bad(huge, TK_ERR_TOO_LARGE, "100000x100000");
  /* within the side limit, but 32 GiB of 16-bit RGBA */
  const char *big = in_dir(d, "big.png");
  tk_test_write(big, buf, png_header(buf, 65536, 65536, 16, 6));
  expect_bad(big, TK_ERR_TOO_LARGE, "over the limit of 268435456 pixels"); /* ctx.max_pixels, 2^28 */
  /* truncated: the first half of a real PNG */
  tk_image a;
  CHECK_OK(tk_image_alloc(NULL, 200, 100, 3, TK_FORMAT_U8, &a));
  fill_pattern(&a);
  const char *good = in_dir(d, "good.png");
  CHECK_OK(tk_image_write(NULL, good, &a, NULL));
  tk_image_free(NULL, &a);
  FILE *f = fopen(good, "rb");
  size_t n = f ? fread(buf, 1, sizeof buf, f) : 0;
  if (f) fclose(f);
  CHECK(n > 200);
  const char *trunc = in_dir(d, "truncated.png");
  tk_test_write(trunc, buf, n / 2);
  expect_bad(trunc, TK_ERR_BAD_FILE, NULL);
  /* missing, and a folder */
  expect_bad(in_dir(d, "missing.png"), TK_ERR_NOT_FOUND, "No such file");
  expect_bad(d, TK_ERR_IO, "folder");
  /* a PNG named .jpg is read by its content */
  const char *wrong = in_dir(d, "really_png.jpg");
  rename(good, wrong);
  tk_image r;
  CHECK_OK(tk_image_read(NULL, wrong, &r));
  CHECK_INT(r.width, 200);
  tk_image_free(NULL, &r);
  /* the readers never touch their input */
  struct stat st;
  CHECK(stat(trunc, &st) == 0 && (size_t)st.st_size == n / 2);
}

static int cancel_at_once(void *user, double f) {
  (void)user, (void)f;
  return 1;
}

TEST(write_is_atomic) {
  SKIP_UNLESS(tk_io_has_images(), "built without OpenImageIO");
  const char *d = case_dir("atomic");
  const char *p = in_dir(d, "keep.png");
  tk_test_write(p, "old content", 11);
  tk_test_log log = {0};
  tk_ctx c = tk_test_ctx(&log);
  /* an extension nothing writes: refused, the old file untouched */
  tk_image a;
  CHECK_OK(tk_image_alloc(NULL, 4, 4, 3, TK_FORMAT_U8, &a));
  CHECK_STATUS(tk_image_write(&c, in_dir(d, "x.nosuchformat"), &a, NULL), TK_ERR_UNSUPPORTED);
  CHECK(strstr(log.text, "x.nosuchformat") != NULL);
  tk_image_free(NULL, &a);
  /* a write stopped inside the writer (cancelled after its first band):
   * the temporary file is removed and the old destination kept */
  CHECK_OK(tk_image_alloc(NULL, 300, 400, 3, TK_FORMAT_U8, &a));
  const char *jp = in_dir(d, "stopped.png");
  tk_test_write(jp, "old png!", 8);
  c.progress = cancel_at_once;
  CHECK_STATUS(tk_image_write(&c, jp, &a, NULL), TK_ERR_CANCELLED);
  c.progress = NULL;
  tk_image_free(NULL, &a);
  /* libjpeg would end the process on JPEGs over 65500 pixels: refused first */
  CHECK_OK(tk_image_alloc(NULL, 65536, 1, 1, TK_FORMAT_U8, &a));
  CHECK_STATUS(tk_image_write(&c, in_dir(d, "wide.jpg"), &a, NULL), TK_ERR_UNSUPPORTED);
  CHECK(strstr(log.text, "65500") != NULL);
  tk_image_free(NULL, &a);
  struct stat st;
  CHECK(stat(jp, &st) == 0 && st.st_size == 8);
  CHECK(stat(p, &st) == 0 && st.st_size == 11);
  CHECK_INT(count_files(d, ".tmp-"), 0);
  /* a folder that does not exist */
  CHECK_OK(tk_image_alloc(NULL, 4, 4, 3, TK_FORMAT_U8, &a));
  CHECK_STATUS(tk_image_write(&c, "/nonexistent-dir/a.png", &a, NULL), TK_ERR_NOT_FOUND);
  /* a successful overwrite replaces the file whole */
  CHECK_OK(tk_image_write(&c, p, &a, NULL));
  tk_image r;
  CHECK_OK(tk_image_read(&c, p, &r));
  CHECK_INT(r.width, 4);
  tk_image_free(NULL, &r);
  tk_image_free(NULL, &a);
  CHECK_INT(count_files(d, ".tmp-"), 0);
}

TEST(read_info) {
  SKIP_UNLESS(tk_io_has_images(), "built without OpenImageIO");
  const char *d = case_dir("info");
  tk_image a, i;
  CHECK_OK(tk_image_alloc(NULL, 9, 7, 2, TK_FORMAT_U16, &a));
  a.colorspace = TK_COLOR_SRGB;
  const char *p = in_dir(d, "ga.png");
  CHECK_OK(tk_image_write(NULL, p, &a, NULL));
  CHECK_OK(tk_image_read_info(NULL, p, &i));
  CHECK(i.data == NULL && i.width == 9 && i.height == 7 && i.channels == 2);
  CHECK(i.format == TK_FORMAT_U16 && i.alpha == TK_ALPHA_STRAIGHT && i.colorspace == TK_COLOR_SRGB);
  tk_image_free(NULL, &a);
}

TEST(read_cancel) {
  SKIP_UNLESS(tk_io_has_images(), "built without OpenImageIO");
  const char *d = case_dir("cancel");
  tk_image a, r;
  CHECK_OK(tk_image_alloc(NULL, 256, 256, 3, TK_FORMAT_F32, &a));
  const char *p = in_dir(d, "c.exr");
  CHECK_OK(tk_image_write(NULL, p, &a, NULL));
  tk_image_free(NULL, &a);
  tk_test_log log = {0};
  tk_ctx c = tk_test_ctx(&log);
  c.progress = cancel_at_once;
  CHECK_STATUS(tk_image_read(&c, p, &r), TK_ERR_CANCELLED);
  CHECK(r.data == NULL);
}

/* ---- colour ------------------------------------------------------------- */

TEST(ocio_builtin) {
  /* the built-in spaces work with or without OpenColorIO */
  unsetenv("OCIO");
  CHECK(!strcmp(tk_color_config_name(), "built-in"));
  float px[4 * 11];
  for (int i = 0; i <= 10; i++) px[4 * i] = px[4 * i + 1] = px[4 * i + 2] = (float)i / 10, px[4 * i + 3] = 0.5f;
  tk_image img = {px, 11, 1, 4, TK_FORMAT_F32, TK_COLOR_UNKNOWN, TK_ALPHA_STRAIGHT, 0};
  CHECK_OK(tk_color_convert(NULL, &img, "sRGB", "linear"));
  CHECK_NEAR(px[4 * 5], 0.214041, 1e-5);
  for (int i = 0; i <= 10; i++) {
    CHECK_NEAR(px[4 * i], tk_srgb_to_linear((float)i / 10), 2e-6);
    CHECK(px[4 * i + 3] == 0.5f); /* alpha untouched */
  }
  CHECK_OK(tk_color_convert(NULL, &img, "lin_srgb", "srgb_texture"));
  for (int i = 0; i <= 10; i++) CHECK_NEAR(px[4 * i], (float)i / 10, 2e-6);
  /* linear -> ACEScg agrees with the core's matrix */
  float rgb[3] = {1.0f, 0.5f, 0.25f};
  tk_image one = {rgb, 1, 1, 3, TK_FORMAT_F32, TK_COLOR_UNKNOWN, TK_ALPHA_NONE, 0};
  double m[9];
  tk_color_matrix(TK_COLOR_LINEAR, TK_COLOR_ACESCG, m);
  CHECK_OK(tk_color_convert(NULL, &one, "Linear Rec.709 (sRGB)", "ACEScg"));
  CHECK_NEAR(rgb[0], m[0] + 0.5 * m[1] + 0.25 * m[2], 1e-5);
  CHECK_NEAR(rgb[2], m[6] + 0.5 * m[7] + 0.25 * m[8], 1e-5);
  /* grey images go through RGB */
  float g[2] = {0.5f, 1.0f};
  tk_image grey = {g, 2, 1, 1, TK_FORMAT_F32, TK_COLOR_UNKNOWN, TK_ALPHA_NONE, 0};
  CHECK_OK(tk_color_convert(NULL, &grey, "sRGB", "linear"));
  CHECK_NEAR(g[0], 0.214041, 1e-5);
  /* unknown names and raw data are refused with a message */
  tk_test_log log = {0};
  tk_ctx c = tk_test_ctx(&log);
  CHECK_STATUS(tk_color_convert(&c, &one, "ARRI LogC", "linear"), TK_ERR_COLOR);
  CHECK(strstr(log.text, "ARRI LogC") && strstr(log.text, "$OCIO"));
  CHECK(strstr(log.text, "not built in") != NULL);
  CHECK_STATUS(tk_color_convert(&c, &one, "raw", "sRGB"), TK_ERR_COLOR);
}

TEST(ocio_env_config) {
  SKIP_UNLESS(tk_io_has_ocio(), "built without OpenColorIO");
  const char *d = case_dir("ocio");
  const char *cfg = in_dir(d, "config.ocio");
  static const char text[] =
      "ocio_profile_version: 2\n"
      "roles:\n  default: lin\n  scene_linear: lin\n  texture_paint: g22\n"
      "displays:\n  sRGB:\n    - !<View> {name: Raw, colorspace: lin}\n"
      "colorspaces:\n"
      "  - !<ColorSpace>\n    name: lin\n    family: ''\n    bitdepth: 32f\n    isdata: false\n"
      "  - !<ColorSpace>\n    name: g22\n    bitdepth: 32f\n"
      "    to_reference: !<ExponentTransform> {value: [2.2, 2.2, 2.2, 1]}\n";
  tk_test_write(cfg, text, sizeof text - 1);
  setenv("OCIO", cfg, 1);
  CHECK(!strcmp(tk_color_config_name(), cfg));
  float px[3] = {0.5f, 0.25f, 1.0f};
  tk_image img = {px, 1, 1, 3, TK_FORMAT_F32, TK_COLOR_UNKNOWN, TK_ALPHA_NONE, 0};
  tk_test_log log = {0};
  tk_ctx c = tk_test_ctx(&log);
  CHECK_OK(tk_color_convert(&c, &img, "g22", "lin"));
  CHECK_NEAR(px[0], pow(0.5, 2.2), 1e-5);
  CHECK_NEAR(px[1], pow(0.25, 2.2), 1e-5);
  /* roles resolve */
  CHECK_OK(tk_color_convert(&c, &img, "scene_linear", "texture_paint"));
  CHECK_NEAR(px[0], 0.5, 1e-5);
  /* a name the config lacks: the config's path and the name in the message */
  CHECK_STATUS(tk_color_convert(&c, &img, "ACEScg", "lin"), TK_ERR_COLOR);
  CHECK(strstr(log.text, "config.ocio") && strstr(log.text, "ACEScg"));
  /* a config that cannot be read */
  setenv("OCIO", in_dir(d, "missing.ocio"), 1);
  log = (tk_test_log){0};
  CHECK_STATUS(tk_color_convert(&c, &img, "g22", "lin"), TK_ERR_COLOR);
  CHECK(strstr(log.text, "missing.ocio") != NULL);
  unsetenv("OCIO");
}

/* ---- meshes through OpenMesh ------------------------------------------- */

static const char cube_off[] =
    "OFF\n# a unit cube of quads; comments are legal in OFF\n8 6 12  # counts\n"
    "0 0 0\n1 0 0\n1 1 0\n0 1 0\n0 0 1\n1 0 1\n1 1 1\n0 1 1\n"
    "4 0 3 2 1\n4 4 5 6 7\n4 0 1 5 4\n4 2 3 7 6\n4 1 2 6 5\n4 0 4 7 3\n";

TEST(openmesh_formats) {
  SKIP_UNLESS(tk_io_has_openmesh(), "built without OpenMesh");
  const char *d = case_dir("om");
  const char *off = in_dir(d, "cube.off");
  tk_test_write(off, cube_off, sizeof cube_off - 1);
  tk_mesh m;
  CHECK_OK(tk_mesh_read(NULL, off, NULL, &m));
  CHECK_INT(m.num_vertices, 8);
  CHECK_INT(m.num_faces, 12);
  CHECK_INT(m.num_polygons, 6);
  tk_adjacency adj;
  CHECK_OK(tk_mesh_adjacency(NULL, &m, 30.0, &adj));
  CHECK_INT(adj.num_edges, 18);
  CHECK_INT(adj.num_boundary_edges, 0);
  CHECK_INT(adj.num_feature_edges, 12); /* the cube's edges, not the 6 diagonals */
  CHECK_INT(adj.num_nonmanifold_edges, 0);
  /* adjacency is symmetric: g across c's edge has f across one of its own */
  for (int f = 0; f < m.num_faces; f++)
    for (int c = m.face_start[f]; c < m.face_start[f + 1]; c++) {
      int g = adj.edge_face[c], back = 0;
      CHECK(g >= 0 && g != f);
      if (g < 0) continue;
      for (int k = m.face_start[g]; k < m.face_start[g + 1]; k++) back |= adj.edge_face[k] == f;
      CHECK(back);
    }
  tk_adjacency_free(NULL, &adj);
  /* every feature angle above 90 degrees: no features on a closed cube */
  CHECK_OK(tk_mesh_adjacency(NULL, &m, 91.0, &adj));
  CHECK_INT(adj.num_feature_edges, 0);
  tk_adjacency_free(NULL, &adj);
  tk_mesh_free(NULL, &m);

  /* PLY (ASCII) tetrahedron */
  static const char ply[] =
      "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 4\nproperty list uchar int vertex_indices\nend_header\n"
      "0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 1 2 3\n3 0 3 2\n";
  const char *pp = in_dir(d, "tet.ply");
  tk_test_write(pp, ply, sizeof ply - 1);
  CHECK_OK(tk_mesh_read(NULL, pp, NULL, &m));
  CHECK_INT(m.num_vertices, 4);
  CHECK_INT(m.num_faces, 4);
  tk_mesh_free(NULL, &m);

  /* binary STL of the same tetrahedron: shared corners are merged */
  uint8_t stl[84 + 4 * 50] = {0};
  uint32_t n = 4;
  memcpy(stl + 80, &n, 4);
  static const float tri[4][9] = {{0, 0, 0, 0, 1, 0, 1, 0, 0}, {0, 0, 0, 1, 0, 0, 0, 0, 1},
                                  {1, 0, 0, 0, 1, 0, 0, 0, 1}, {0, 0, 0, 0, 0, 1, 0, 1, 0}};
  for (int t = 0; t < 4; t++) memcpy(stl + 84 + t * 50 + 12, tri[t], 36);
  const char *sp = in_dir(d, "tet.stl");
  tk_test_write(sp, stl, sizeof stl);
  CHECK_OK(tk_mesh_read(NULL, sp, NULL, &m));
  CHECK_INT(m.num_faces, 4);
  CHECK_INT(m.num_vertices, 4);
  CHECK_OK(tk_mesh_adjacency(NULL, &m, 30.0, &adj));
  CHECK_INT(adj.num_edges, 6);
  CHECK_INT(adj.num_boundary_edges, 0);
  tk_adjacency_free(NULL, &adj);
  tk_mesh_free(NULL, &m);
}

TEST(adjacency_boundary_and_nonmanifold) {
  SKIP_UNLESS(tk_io_has_openmesh(), "built without OpenMesh");
  /* three triangles on one edge (a "book" of three pages) and an open quad */
  float pos[] = {0, 0, 0, 1, 0, 0, 0.5f, 1, 0, 0.5f, -1, 0, 0.5f, 0, 1};
  int32_t fs[] = {0, 3, 6, 9}, cv[] = {0, 1, 2, 1, 0, 3, 0, 1, 4};
  tk_mesh m = {0};
  m.num_vertices = 5;
  m.positions = pos;
  m.num_faces = 3;
  m.face_start = fs;
  m.num_corners = 9;
  m.corner_vertex = cv;
  tk_adjacency adj;
  CHECK_OK(tk_mesh_adjacency(NULL, &m, 30.0, &adj));
  CHECK(adj.num_nonmanifold_edges >= 1);
  CHECK_INT(adj.edge_feature[6], 1); /* the third page's shared edge */
  tk_adjacency_free(NULL, &adj);
  m.num_faces = 1; /* one triangle: three boundary edges */
  m.num_corners = 3;
  fs[1] = 3;
  CHECK_OK(tk_mesh_adjacency(NULL, &m, 30.0, &adj));
  CHECK_INT(adj.num_boundary_edges, 3);
  CHECK_INT(adj.num_feature_edges, 3);
  tk_adjacency_free(NULL, &adj);
}

TEST(bad_mesh_files) {
  const char *d = case_dir("badmesh");
  tk_test_log log = {0};
  tk_ctx c = tk_test_ctx(&log);
  tk_mesh m;
  if (tk_io_has_openmesh()) {
    const char *claims = in_dir(d, "claims.off");
    tk_test_write(claims, "OFF\n1000000000 1000000000 0\n0 0 0\n", 34);
    CHECK_STATUS(tk_mesh_read(&c, claims, NULL, &m), TK_ERR_BAD_FILE);
    CHECK(strstr(log.text, "claims.off") && strstr(log.text, "1000000000"));
    const char *trunc = in_dir(d, "truncated.off");
    tk_test_write(trunc, cube_off, 60);
    CHECK(tk_mesh_read(&c, trunc, NULL, &m) != TK_OK);
    CHECK(m.positions == NULL);
    const char *empty = in_dir(d, "empty.stl");
    tk_test_write(empty, "", 0);
    CHECK_STATUS(tk_mesh_read(&c, empty, NULL, &m), TK_ERR_BAD_FILE);
    const char *stl = in_dir(d, "short.stl");
    uint8_t head[84] = {0};
    head[80] = 0xff, head[81] = 0xff, head[82] = 0xff, head[83] = 0x0f;
    tk_test_write(stl, head, sizeof head);
    CHECK_STATUS(tk_mesh_read(&c, stl, NULL, &m), TK_ERR_BAD_FILE);
  }
}

TEST(bridges_built_are_there) {
  /* every bridge this build was configured with answers (the OpenImageIO
   * one is a module loaded on first use: a missing module must fail here,
   * not skip the tests that need it) */
  CHECK_INT(tk_io_has_images(), TK_BUILT_OIIO);
  CHECK_INT(tk_io_has_ocio(), TK_BUILT_OCIO);
  CHECK_INT(tk_io_has_openmesh(), TK_BUILT_OPENMESH);
  CHECK_INT(tk_io_has_openexr(), TK_BUILT_OPENEXR);
}

TEST(bridges_off_say_so) {
  /* a build without a bridge answers TK_ERR_NO_BRIDGE with a message, and
   * says which bridges it has */
  SKIP_UNLESS(!tk_io_has_images() || !tk_io_has_openmesh(), "every bridge is built");
  const char *d = case_dir("nobridge");
  tk_test_log log = {0};
  tk_ctx c = tk_test_ctx(&log);
  if (!tk_io_has_images()) {
    tk_image img;
    /* a file of a kind only OpenImageIO reads (not PNG, not EXR) */
    const char *tga = in_dir(d, "any.tga");
    tk_test_write(tga, "\0\0\2\0\0\0\0\0\0\0\0\0\2\0\2\0\x18\0", 18);
    CHECK_STATUS(tk_image_read(&c, tga, &img), TK_ERR_NO_BRIDGE);
    CHECK(img.data == NULL);
    CHECK_OK(tk_image_alloc(NULL, 2, 2, 3, TK_FORMAT_U8, &img));
    CHECK_STATUS(tk_image_write(&c, in_dir(d, "x.jpg"), &img, NULL), TK_ERR_NO_BRIDGE);
    CHECK_INT(count_files(d, NULL), 1); /* any.tga alone */
    CHECK(strstr(log.text, "without OpenImageIO") != NULL);
    /* PNG is ours: written and read without OpenImageIO */
    fill_pattern(&img);
    tk_image back;
    CHECK_OK(tk_image_write(&c, in_dir(d, "x.png"), &img, NULL));
    CHECK_OK(tk_image_read(&c, in_dir(d, "x.png"), &back));
    CHECK(back.data && !memcmp(back.data, img.data, image_bytes(&img)));
    tk_image_free(NULL, &back);
    tk_image_free(NULL, &img);
  }
  if (!tk_io_has_openmesh()) {
    const char *off = in_dir(d, "cube.off");
    tk_test_write(off, cube_off, sizeof cube_off - 1);
    tk_mesh m;
    CHECK_STATUS(tk_mesh_read(&c, off, NULL, &m), TK_ERR_NO_BRIDGE);
    CHECK(strstr(log.text, "without OpenMesh") != NULL);
    tk_adjacency adj;
    float pos[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    int32_t fs[2] = {0, 3}, cv[3] = {0, 1, 2};
    tk_mesh tri = {0};
    tri.num_vertices = 3, tri.positions = pos, tri.num_faces = 1, tri.face_start = fs;
    tri.num_corners = 3, tri.corner_vertex = cv;
    CHECK_OK(tk_mesh_adjacency(&c, &tri, 30, &adj)); /* C, in texkit_core: no bridge needed */
    tk_adjacency_free(NULL, &adj);
  }
}

TEST_MAIN()
