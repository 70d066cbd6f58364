/* Core: statuses, context, limits, image views, conversions, sRGB, half. */
#include "texkit/texkit.h"
#include "tk_test.h"
#include "simd.h"

#include <stdint.h>

TEST(status_text) {
  /* every status has its own text and name; values are the documented ones */
  CHECK_INT(TK_OK, 0);
  CHECK_INT(TK_ERR_TOO_LARGE, 3);
  CHECK_INT(TK_ERR_NO_BRIDGE, 10);
  CHECK(!strcmp(tk_status_str(TK_ERR_NOT_FOUND), "file not found"));
  CHECK(!strcmp(tk_status_name(TK_ERR_BAD_FILE), "TK_ERR_BAD_FILE"));
  for (int a = 0; a <= TK_ERR_INTERNAL; a++)
    for (int b = a + 1; b <= TK_ERR_INTERNAL; b++)
      CHECK(strcmp(tk_status_str((tk_status)a), tk_status_str((tk_status)b)) != 0);
  CHECK(!strcmp(tk_status_str((tk_status)999), "unknown status"));
  CHECK(!strcmp(tk_version(), "0.1.0"));
}

TEST(ctx_defaults) {
  tk_ctx c;
  memset(&c, 0x55, sizeof c);
  tk_ctx_init(&c);
  CHECK(c.alloc == NULL && c.free == NULL && c.progress == NULL && c.user == NULL);
  CHECK(c.log == NULL && c.log_level == TK_LOG_WARNING); /* NULL: stderr */
  CHECK_INT(c.threads, 0);
  CHECK_INT(c.max_dimension, 65536);
  CHECK_INT(c.max_bytes, (int64_t)4 << 30);
  CHECK_INT(c.size, sizeof c);
}

/* A context of zeros is the defaults (base.h): the size limits, errors and
 * warnings logged (to stderr when log is NULL), not info. */
TEST(zeroed_ctx_means_defaults) {
  tk_ctx z;
  memset(&z, 0, sizeof z);
  z.log = tk_log_discard;
  size_t bytes;
  CHECK_OK(tk_image_check_size(&z, 65536, 1, 1, TK_FORMAT_U8, &bytes));
  CHECK_STATUS(tk_image_check_size(&z, 65537, 1, 1, TK_FORMAT_U8, &bytes), TK_ERR_TOO_LARGE);
  CHECK_STATUS(tk_image_check_size(&z, 65536, 32768, 4, TK_FORMAT_U8, &bytes), TK_ERR_TOO_LARGE); /* 8 GiB */
  CHECK_OK(tk_image_check_size(&z, 16384, 16384, 4, TK_FORMAT_F32, &bytes));                      /* 4 GiB, 2^28 pixels */
  CHECK_STATUS(tk_image_check_size(&z, 16384, 16385, 1, TK_FORMAT_U8, &bytes), TK_ERR_TOO_LARGE); /* max_pixels */
  tk_test_log log = {{0}, 0, 0};
  z.log = tk_test_log_cb;
  z.user = &log;
  CHECK(tk_alloc(&z, ((size_t)4 << 30) + 1) == NULL); /* over the default max_bytes: refused */
  CHECK_INT(log.errors, 1);
  tk_log(&z, TK_LOG_WARNING, "a warning");
  tk_log(&z, TK_LOG_INFO, "some info");
  CHECK_INT(log.warnings, 1);
  CHECK(strstr(log.text, "a warning") && !strstr(log.text, "some info"));
  z.log = tk_log_discard; /* silent */
  CHECK(tk_alloc(&z, ((size_t)4 << 30) + 1) == NULL);
  CHECK_INT(log.errors, 1);
}

typedef struct counting {
  long allocs, frees;
  size_t bytes;
} counting;
static void *count_alloc(void *user, size_t n) {
  counting *k = user;
  k->allocs++;
  k->bytes += n;
  return malloc(n);
}
static void count_free(void *user, void *p) {
  counting *k = user;
  k->frees++;
  free(p);
}

TEST(custom_allocator) {
  counting k = {0};
  tk_ctx c;
  tk_ctx_init(&c);
  c.alloc = count_alloc;
  c.free = count_free;
  c.user = &k;
  c.log = tk_log_discard;
  tk_image img;
  CHECK_OK(tk_image_alloc(&c, 7, 5, 3, TK_FORMAT_U16, &img));
  CHECK_INT(k.allocs, 1);
  CHECK_INT(k.bytes, 7 * 5 * 3 * 2);
  tk_image out;
  CHECK_OK(tk_image_convert_new(&c, &img, TK_FORMAT_F32, 4, TK_COLOR_UNKNOWN, TK_ALPHA_STRAIGHT, &out));
  tk_image_free(&c, &out);
  tk_image_free(&c, &img);
  CHECK_INT(k.allocs, k.frees);
  tk_image_free(&c, NULL); /* NULL is fine */
  tk_image_free(&c, &img); /* so is a cleared view */
  CHECK_INT(k.allocs, k.frees);
}

TEST(alloc_limit) {
  tk_test_log log = {0};
  tk_ctx c = tk_test_ctx(&log);
  c.max_bytes = 1000;
  CHECK(tk_alloc(&c, 1001) == NULL);
  CHECK(log.errors == 1 && strstr(log.text, "over the limit"));
  void *p = tk_alloc(&c, 1000);
  CHECK(p != NULL);
  tk_free(&c, p);
  CHECK(tk_calloc(&c, SIZE_MAX / 2, 4) == NULL); /* overflowing count */
  void *a = tk_alloc(NULL, 100);
  CHECK(((uintptr_t)a & 63) == 0); /* the default allocator aligns to 64 */
  tk_free(NULL, a);
}

TEST(size_limits) {
  tk_test_log log = {0};
  tk_ctx c = tk_test_ctx(&log);
  size_t bytes = 0;
  CHECK_OK(tk_image_check_size(&c, 640, 480, 4, TK_FORMAT_F16, &bytes));
  CHECK_INT(bytes, 640 * 480 * 4 * 2);
  CHECK_STATUS(tk_image_check_size(&c, 0, 10, 3, TK_FORMAT_U8, NULL), TK_ERR_INVALID_ARG);
  CHECK_STATUS(tk_image_check_size(&c, -5, 10, 3, TK_FORMAT_U8, NULL), TK_ERR_INVALID_ARG);
  CHECK_STATUS(tk_image_check_size(&c, 10, 10, 5, TK_FORMAT_U8, NULL), TK_ERR_INVALID_ARG);
  CHECK_STATUS(tk_image_check_size(&c, 10, 10, 3, (tk_format)9, NULL), TK_ERR_INVALID_ARG);
  CHECK_STATUS(tk_image_check_size(&c, 100000, 100000, 3, TK_FORMAT_U8, NULL), TK_ERR_TOO_LARGE);
  CHECK(strstr(log.text, "100000x100000") != NULL);
  /* within the side limit but over the pixel limit (2^28 by default) */
  CHECK_OK(tk_image_check_size(&c, 16384, 16384, 1, TK_FORMAT_U8, NULL));
  CHECK_STATUS(tk_image_check_size(&c, 16384, 16385, 1, TK_FORMAT_U8, NULL), TK_ERR_TOO_LARGE);
  CHECK(strstr(log.text, "over the limit of 268435456 pixels") != NULL);
  /* without it, over the byte limit: 60000^2 x 4 x 4 = 53.6 GiB */
  c.max_pixels = UINT64_MAX;
  CHECK_STATUS(tk_image_check_size(&c, 60000, 60000, 4, TK_FORMAT_F32, NULL), TK_ERR_TOO_LARGE);
  CHECK(strstr(log.text, "GiB") != NULL);
  /* products that overflow 64 bits are refused too */
  c.max_dimension = INT32_MAX;
  c.max_bytes = UINT64_MAX;
  CHECK_STATUS(tk_image_check_size(&c, INT64_MAX / 2, INT64_MAX / 2, 4, TK_FORMAT_F32, NULL),
               TK_ERR_TOO_LARGE);
  /* tk_image_alloc refuses before allocating: a counting allocator sees nothing */
  counting k = {0};
  tk_ctx_init(&c);
  c.alloc = count_alloc;
  c.free = count_free;
  c.user = &k;
  c.log = tk_log_discard;
  tk_image img;
  CHECK_STATUS(tk_image_alloc(&c, 70000, 10, 1, TK_FORMAT_U8, &img), TK_ERR_TOO_LARGE);
  CHECK_INT(k.allocs, 0);
  CHECK(img.data == NULL);
}

TEST(views_and_strides) {
  /* a view into a larger buffer: stride skips padding, rows are addressed by it */
  uint8_t buf[4 * 16];
  for (int i = 0; i < 64; i++) buf[i] = (uint8_t)i;
  tk_image v = {buf + 1, 3, 4, 1, TK_FORMAT_U8, TK_COLOR_DATA, TK_ALPHA_NONE, 16};
  CHECK_OK(tk_image_validate(&v));
  CHECK_INT(tk_image_row_bytes(&v), 3);
  CHECK_INT(tk_image_stride(&v), 16);
  CHECK_INT(((uint8_t *)tk_image_row(&v, 2))[0], 33);
  tk_image out;
  CHECK_OK(tk_image_convert_new(NULL, &v, TK_FORMAT_U8, 1, TK_COLOR_DATA, TK_ALPHA_NONE, &out));
  const uint8_t *o = out.data;
  for (int y = 0; y < 4; y++)
    for (int x = 0; x < 3; x++) CHECK_INT(o[y * 3 + x], 1 + y * 16 + x);
  tk_image_free(NULL, &out);
  /* bad views */
  tk_image bad = v;
  bad.stride = 2;
  CHECK_STATUS(tk_image_validate(&bad), TK_ERR_INVALID_ARG);
  bad = v;
  bad.alpha = TK_ALPHA_STRAIGHT; /* alpha needs 2 or 4 channels */
  CHECK_STATUS(tk_image_validate(&bad), TK_ERR_INVALID_ARG);
  bad = v;
  bad.data = NULL;
  CHECK_STATUS(tk_image_validate(&bad), TK_ERR_INVALID_ARG);
  CHECK_STATUS(tk_image_validate(NULL), TK_ERR_INVALID_ARG);
}

static double srgb_ref(double c) { return c <= 0.04045 ? c / 12.92 : pow((c + 0.055) / 1.055, 2.4); }
static double srgb_inv_ref(double l) {
  return l <= 0.0031308 ? l * 12.92 : 1.055 * pow(l, 1 / 2.4) - 0.055;
}

TEST(srgb_curve) {
  CHECK_NEAR(tk_srgb_to_linear(0.5f), 0.214041, 1e-6);
  CHECK_NEAR(tk_linear_to_srgb(0.214041f), 0.5, 1e-6);
  /* not a 2.2 power law: they differ by 0.004 at 0.5 and by 3x near black */
  CHECK(fabs(tk_srgb_to_linear(0.5f) - pow(0.5, 2.2)) > 0.003);
  CHECK_NEAR(tk_srgb_to_linear(0.02f), 0.02 / 12.92, 1e-9);
  for (int i = 0; i <= 1000; i++) {
    double c = i / 1000.0;
    CHECK_NEAR(tk_srgb_to_linear((float)c), srgb_ref((float)c), 2e-7);
    CHECK_NEAR(tk_linear_to_srgb((float)c), srgb_inv_ref((float)c), 2e-7);
  }
  /* continuity at the break points */
  CHECK_NEAR(tk_srgb_to_linear(0.04045f), tk_srgb_to_linear(0.0404501f), 1e-7);
  /* odd symmetry and HDR values above 1 */
  CHECK_NEAR(tk_srgb_to_linear(-0.5f), -0.214041, 1e-6);
  CHECK_NEAR(tk_linear_to_srgb(4.0f), 1.055 * pow(4.0, 1 / 2.4) - 0.055, 1e-6);
}

TEST(half_float) {
  /* every half survives half -> float -> half; NaNs stay NaN */
  for (uint32_t h = 0; h < 65536; h++) {
    float f = tk_half_to_float((uint16_t)h);
    if (isnan(f)) {
      CHECK(((h >> 10) & 0x1f) == 0x1f && (h & 0x3ff));
      CHECK(isnan(tk_half_to_float(tk_float_to_half(f))));
      continue;
    }
    if (tk_float_to_half(f) != h) {
      CHECK_INT(tk_float_to_half(f), h);
      break;
    }
  }
  CHECK_INT(tk_float_to_half(1.0f), 0x3c00);
  CHECK_INT(tk_float_to_half(-2.0f), 0xc000);
  CHECK_INT(tk_float_to_half(65504.0f), 0x7bff);
  CHECK_INT(tk_float_to_half(65519.0f), 0x7bff); /* below the halfway point */
  CHECK_INT(tk_float_to_half(65520.0f), 0x7c00); /* halfway rounds to even: Inf */
  CHECK_INT(tk_float_to_half(1e10f), 0x7c00);
  CHECK_INT(tk_float_to_half(-INFINITY), 0xfc00);
  /* ties to even: 1 + 2^-11 is halfway between 1 and 1 + 2^-10 */
  CHECK_INT(tk_float_to_half(1.0f + 0x1p-11f), 0x3c00);
  CHECK_INT(tk_float_to_half(1.0f + 3 * 0x1p-11f), 0x3c02);
  CHECK_INT(tk_float_to_half(1.0f + 0x1p-11f + 0x1p-20f), 0x3c01);
  /* subnormals: the smallest is 2^-24; half of it ties to zero */
  CHECK_INT(tk_float_to_half(0x1p-24f), 0x0001);
  CHECK_INT(tk_float_to_half(0x1p-25f), 0x0000);
  CHECK_INT(tk_float_to_half(0x1.8p-24f), 0x0002);
  CHECK_INT(tk_float_to_half(0x1p-14f - 0x1p-26f), 0x0400); /* rounds up to the smallest normal */
  CHECK_INT(tk_float_to_half(-0.0f), 0x8000);
  CHECK(isnan(tk_half_to_float(tk_float_to_half(NAN))));
}

/* One pixel through tk_image_convert. */
static void convert1(const void *src, int sch, tk_format sf, tk_colorspace scs, tk_alpha sa,
                     void *dst, int dch, tk_format df, tk_colorspace dcs, tk_alpha da) {
  tk_image s = {(void *)src, 1, 1, sch, sf, scs, sa, 0};
  tk_image d = {dst, 1, 1, dch, df, dcs, da, 0};
  CHECK_OK(tk_image_convert(NULL, &s, &d));
}

TEST(convert_formats) {
  uint8_t u8[4] = {0, 1, 128, 255};
  uint16_t u16[4];
  tk_image s = {u8, 4, 1, 1, TK_FORMAT_U8, TK_COLOR_DATA, TK_ALPHA_NONE, 0};
  tk_image d = {u16, 4, 1, 1, TK_FORMAT_U16, TK_COLOR_DATA, TK_ALPHA_NONE, 0};
  CHECK_OK(tk_image_convert(NULL, &s, &d));
  CHECK_INT(u16[1], 257);
  CHECK_INT(u16[2], 128 * 257);
  CHECK_INT(u16[3], 65535);
  /* u16 -> u8 rounds to nearest: 32896 = 128*257 -> 128, 32767 -> 127.498 -> 127 */
  uint16_t w[4] = {32896, 32767, 65535, 0};
  uint8_t b[4];
  s = (tk_image){w, 4, 1, 1, TK_FORMAT_U16, TK_COLOR_DATA, TK_ALPHA_NONE, 0};
  d = (tk_image){b, 4, 1, 1, TK_FORMAT_U8, TK_COLOR_DATA, TK_ALPHA_NONE, 0};
  CHECK_OK(tk_image_convert(NULL, &s, &d));
  CHECK_INT(b[0], 128);
  CHECK_INT(b[1], 127);
  CHECK_INT(b[2], 255);
  /* f32 -> u8 clamps, rounds half up, NaN -> 0 */
  float f[4] = {-1.0f, 2.0f, 0.5f / 255.0f, NAN};
  s = (tk_image){f, 4, 1, 1, TK_FORMAT_F32, TK_COLOR_DATA, TK_ALPHA_NONE, 0};
  CHECK_OK(tk_image_convert(NULL, &s, &d));
  CHECK_INT(b[0], 0);
  CHECK_INT(b[1], 255);
  CHECK_INT(b[2], 1);
  CHECK_INT(b[3], 0);
  /* f32 -> f16 -> f32 */
  float g[1] = {0.333333f}, back[1];
  uint16_t h[1];
  convert1(g, 1, TK_FORMAT_F32, TK_COLOR_DATA, 0, h, 1, TK_FORMAT_F16, TK_COLOR_DATA, 0);
  convert1(h, 1, TK_FORMAT_F16, TK_COLOR_DATA, 0, back, 1, TK_FORMAT_F32, TK_COLOR_DATA, 0);
  CHECK_NEAR(back[0], 0.333333, 1e-4);
  CHECK_INT(h[0], tk_float_to_half(0.333333f));
}

TEST(convert_srgb_linear) {
  /* every u8 sRGB code decodes by the exact curve and comes back unchanged */
  uint8_t codes[256], again[256];
  float lin[256];
  for (int i = 0; i < 256; i++) codes[i] = (uint8_t)i;
  tk_image s = {codes, 256, 1, 1, TK_FORMAT_U8, TK_COLOR_SRGB, TK_ALPHA_NONE, 0};
  tk_image l = {lin, 256, 1, 1, TK_FORMAT_F32, TK_COLOR_LINEAR, TK_ALPHA_NONE, 0};
  tk_image a = {again, 256, 1, 1, TK_FORMAT_U8, TK_COLOR_SRGB, TK_ALPHA_NONE, 0};
  CHECK_OK(tk_image_convert(NULL, &s, &l));
  CHECK_OK(tk_image_convert(NULL, &l, &a));
  for (int i = 0; i < 256; i++) {
    CHECK_NEAR(lin[i], srgb_ref(i / 255.0), 1e-6);
    CHECK_INT(again[i], i);
  }
  /* linear 0.5 is sRGB code 188 (the value a linear-light mip filter gives a
   * black/white checkerboard), not 128 */
  float half = 0.5f;
  uint8_t code;
  convert1(&half, 1, TK_FORMAT_F32, TK_COLOR_LINEAR, 0, &code, 1, TK_FORMAT_U8, TK_COLOR_SRGB, 0);
  CHECK_INT(code, 188);
  /* alpha is never curved */
  uint8_t rgba[4] = {128, 128, 128, 128};
  float out[4];
  convert1(rgba, 4, TK_FORMAT_U8, TK_COLOR_SRGB, TK_ALPHA_STRAIGHT, out, 4, TK_FORMAT_F32,
           TK_COLOR_LINEAR, TK_ALPHA_STRAIGHT);
  CHECK_NEAR(out[0], srgb_ref(128 / 255.0), 1e-6);
  CHECK_NEAR(out[3], 128 / 255.0, 1e-7);
  /* same tag on both sides: values pass untouched */
  convert1(rgba, 4, TK_FORMAT_U8, TK_COLOR_SRGB, TK_ALPHA_STRAIGHT, out, 4, TK_FORMAT_F32,
           TK_COLOR_SRGB, TK_ALPHA_STRAIGHT);
  CHECK_NEAR(out[0], 128 / 255.0, 1e-7);
}

TEST(srgb8_encoder_exact) {
  /* float linear -> 8-bit sRGB goes through a table, not pow: it must give
   * the correctly rounded code everywhere, except within float noise of a
   * rounding boundary */
  enum { N = 200001 };
  static float lin[N];
  static uint8_t code[N];
  for (int i = 0; i < N; i++) lin[i] = (float)i / (N - 1) * 1.02f - 0.01f; /* a little outside [0,1] too */
  tk_image s = {lin, N, 1, 1, TK_FORMAT_F32, TK_COLOR_LINEAR, TK_ALPHA_NONE, 0};
  tk_image d = {code, N, 1, 1, TK_FORMAT_U8, TK_COLOR_SRGB, TK_ALPHA_NONE, 0};
  CHECK_OK(tk_image_convert(NULL, &s, &d));
  int wrong = 0;
  for (int i = 0; i < N; i++) {
    double x = lin[i] < 0 ? 0 : lin[i] > 1 ? 1 : lin[i];
    double e = srgb_inv_ref(x) * 255;
    int want = (int)floor(e + 0.5);
    if (code[i] != want && fabs(e - floor(e) - 0.5) > 1e-4) {
      if (!wrong++) fprintf(stderr, "  x=%.9g: code %d, exact %.6f\n", x, code[i], e);
    }
  }
  CHECK_INT(wrong, 0);
  /* on both sides of every rounding threshold T((k + 1/2) / 255), as floats:
   * the encoder is monotone and steps exactly there */
  static float edge[510];
  static uint8_t ecode[510];
  for (int k = 0; k < 255; k++) {
    float t = (float)srgb_ref((k + 0.5) / 255.0);
    edge[2 * k] = nextafterf(t, 0), edge[2 * k + 1] = t;
  }
  tk_image es = {edge, 510, 1, 1, TK_FORMAT_F32, TK_COLOR_LINEAR, TK_ALPHA_NONE, 0};
  tk_image ed = {ecode, 510, 1, 1, TK_FORMAT_U8, TK_COLOR_SRGB, TK_ALPHA_NONE, 0};
  CHECK_OK(tk_image_convert(NULL, &es, &ed));
  for (int k = 0; k < 255; k++) {
    CHECK_INT(ecode[2 * k], k);
    CHECK_INT(ecode[2 * k + 1], k + 1);
  }
}

TEST(convert_alpha) {
  float px[4] = {0.8f, 0.4f, 0.2f, 0.5f}, out[4], back[4];
  convert1(px, 4, TK_FORMAT_F32, TK_COLOR_LINEAR, TK_ALPHA_STRAIGHT, out, 4, TK_FORMAT_F32,
           TK_COLOR_LINEAR, TK_ALPHA_PREMULTIPLIED);
  CHECK_NEAR(out[0], 0.4, 1e-7);
  CHECK_NEAR(out[1], 0.2, 1e-7);
  CHECK_NEAR(out[3], 0.5, 1e-7);
  convert1(out, 4, TK_FORMAT_F32, TK_COLOR_LINEAR, TK_ALPHA_PREMULTIPLIED, back, 4, TK_FORMAT_F32,
           TK_COLOR_LINEAR, TK_ALPHA_STRAIGHT);
  CHECK_NEAR(back[0], 0.8, 1e-6);
  /* fully transparent premultiplied pixels unpremultiply to 0, not NaN */
  float clear[4] = {0, 0, 0, 0};
  convert1(clear, 4, TK_FORMAT_F32, TK_COLOR_LINEAR, TK_ALPHA_PREMULTIPLIED, back, 4, TK_FORMAT_F32,
           TK_COLOR_LINEAR, TK_ALPHA_STRAIGHT);
  CHECK(back[0] == 0 && !isnan(back[0]));
  /* premultiplied sRGB codes are unpremultiplied before the curve */
  uint8_t pm[4] = {94, 94, 94, 128}; /* straight 0.737 sRGB at alpha 0.5 */
  convert1(pm, 4, TK_FORMAT_U8, TK_COLOR_SRGB, TK_ALPHA_PREMULTIPLIED, out, 4, TK_FORMAT_F32,
           TK_COLOR_LINEAR, TK_ALPHA_STRAIGHT);
  CHECK_NEAR(out[0], srgb_ref((94 / 255.0) / (128 / 255.0)), 1e-6);
  /* adding alpha makes it opaque; dropping keeps colour */
  float rgb[3] = {0.1f, 0.2f, 0.3f};
  convert1(rgb, 3, TK_FORMAT_F32, TK_COLOR_LINEAR, TK_ALPHA_NONE, out, 4, TK_FORMAT_F32,
           TK_COLOR_LINEAR, TK_ALPHA_STRAIGHT);
  CHECK(out[3] == 1.0f && out[2] == 0.3f);
  convert1(px, 4, TK_FORMAT_F32, TK_COLOR_LINEAR, TK_ALPHA_STRAIGHT, out, 3, TK_FORMAT_F32,
           TK_COLOR_LINEAR, TK_ALPHA_NONE);
  CHECK(out[0] == 0.8f && out[2] == 0.2f);
}

TEST(convert_channels) {
  /* grey -> RGB replicates */
  float g = 0.25f, rgb[3];
  convert1(&g, 1, TK_FORMAT_F32, TK_COLOR_LINEAR, 0, rgb, 3, TK_FORMAT_F32, TK_COLOR_LINEAR, 0);
  CHECK(rgb[0] == 0.25f && rgb[1] == 0.25f && rgb[2] == 0.25f);
  /* RGB -> grey is Rec.709 luminance in linear light, even for sRGB data */
  uint8_t red[3] = {255, 0, 0}, grey;
  convert1(red, 3, TK_FORMAT_U8, TK_COLOR_SRGB, 0, &grey, 1, TK_FORMAT_U8, TK_COLOR_SRGB, 0);
  CHECK_INT(grey, (int)(srgb_inv_ref(0.2126) * 255 + 0.5)); /* 127, not 54 */
  /* data maps take the first channel */
  float n[3] = {0.9f, 0.1f, 0.1f}, first;
  convert1(n, 3, TK_FORMAT_F32, TK_COLOR_DATA, 0, &first, 1, TK_FORMAT_F32, TK_COLOR_DATA, 0);
  CHECK(first == 0.9f);
  /* grey + alpha -> RGBA */
  uint8_t ga[2] = {200, 100}, rgba[4];
  convert1(ga, 2, TK_FORMAT_U8, TK_COLOR_SRGB, TK_ALPHA_STRAIGHT, rgba, 4, TK_FORMAT_U8, TK_COLOR_SRGB,
           TK_ALPHA_STRAIGHT);
  CHECK(rgba[0] == 200 && rgba[1] == 200 && rgba[2] == 200 && rgba[3] == 100);
}

TEST(color_matrix) {
  double m[9], inv[9];
  CHECK_OK(tk_color_matrix(TK_COLOR_LINEAR, TK_COLOR_ACESCG, m));
  /* the published linear Rec.709 -> ACEScg (Bradford) matrix */
  static const double ref[9] = {0.613097, 0.339523, 0.047379, 0.070194, 0.916354,
                                0.013452, 0.020616, 0.109570, 0.869815};
  for (int i = 0; i < 9; i++) CHECK_NEAR(m[i], ref[i], 2e-4);
  /* white stays white: rows sum to 1 */
  for (int r = 0; r < 3; r++) CHECK_NEAR(m[3 * r] + m[3 * r + 1] + m[3 * r + 2], 1.0, 1e-9);
  CHECK_OK(tk_color_matrix(TK_COLOR_ACESCG, TK_COLOR_LINEAR, inv));
  for (int r = 0; r < 3; r++)
    for (int c = 0; c < 3; c++) {
      double s = 0;
      for (int k = 0; k < 3; k++) s += inv[3 * r + k] * m[3 * k + c];
      CHECK_NEAR(s, r == c, 1e-9);
    }
  CHECK_STATUS(tk_color_matrix(TK_COLOR_SRGB, TK_COLOR_ACESCG, m), TK_ERR_UNSUPPORTED);
  /* through tk_image_convert: sRGB u8 -> ACEScg f32 */
  uint8_t px[3] = {255, 128, 0};
  float out[3];
  convert1(px, 3, TK_FORMAT_U8, TK_COLOR_SRGB, 0, out, 3, TK_FORMAT_F32, TK_COLOR_ACESCG, 0);
  double l[3] = {1.0, srgb_ref(128 / 255.0), 0.0};
  CHECK_NEAR(out[0], m[0] * l[0] + m[1] * l[1] + m[2] * l[2], 1e-6);
  CHECK_NEAR(out[1], m[3] * l[0] + m[4] * l[1] + m[5] * l[2], 1e-6);
}

TEST(convert_refuses_data_to_colour) {
  tk_test_log log = {0};
  tk_ctx c = tk_test_ctx(&log);
  float a[3] = {0.5f, 0.5f, 1.0f}, b[3];
  tk_image s = {a, 1, 1, 3, TK_FORMAT_F32, TK_COLOR_DATA, TK_ALPHA_NONE, 0};
  tk_image d = {b, 1, 1, 3, TK_FORMAT_F32, TK_COLOR_SRGB, TK_ALPHA_NONE, 0};
  CHECK_STATUS(tk_image_convert(&c, &s, &d), TK_ERR_COLOR);
  CHECK(strstr(log.text, "data") != NULL);
  d.width = 2;
  CHECK_STATUS(tk_image_convert(&c, &s, &d), TK_ERR_INVALID_ARG);
}

TEST(colorspace_names) {
  tk_colorspace cs;
  struct {
    const char *name;
    tk_colorspace want;
  } names[] = {{"sRGB", TK_COLOR_SRGB},        {"srgb_texture", TK_COLOR_SRGB},
               {"Utility - sRGB - Texture", TK_COLOR_SRGB},
               {"Linear", TK_COLOR_LINEAR},    {"lin_srgb", TK_COLOR_LINEAR},
               {"lin_rec709", TK_COLOR_LINEAR},{"scene_linear", TK_COLOR_LINEAR},
               {"Linear Rec.709 (sRGB)", TK_COLOR_LINEAR},
               {"ACEScg", TK_COLOR_ACESCG},    {"ACES - ACEScg", TK_COLOR_ACESCG},
               {"raw", TK_COLOR_DATA},         {"Non-Color", TK_COLOR_DATA}};
  for (size_t i = 0; i < sizeof names / sizeof names[0]; i++) {
    cs = TK_COLOR_UNKNOWN;
    CHECK_OK(tk_colorspace_parse(names[i].name, &cs));
    if (cs != names[i].want) fprintf(stderr, "  name '%s'\n", names[i].name);
    CHECK_INT(cs, names[i].want);
  }
  CHECK_STATUS(tk_colorspace_parse("ARRI LogC", &cs), TK_ERR_UNSUPPORTED);
  CHECK(!strcmp(tk_colorspace_name(TK_COLOR_ACESCG), "ACEScg"));
}

TEST(u8_to_half_premultiplied_as_through_float) {
  /* 8-bit sRGB RGBA and grey + alpha to premultiplied linear half (what EXR
   * stores): the float conversion's values rounded to half, with and without
   * SIMD */
  for (int nc = 2; nc <= 4; nc += 2) {
    tk_image src, f32, f16;
    CHECK_OK(tk_image_alloc(NULL, 256, 256, nc, TK_FORMAT_U8, &src));
    src.colorspace = TK_COLOR_SRGB;
    src.alpha = TK_ALPHA_STRAIGHT;
    uint8_t *p = src.data;
    for (size_t i = 0; i < (size_t)256 * 256 * (size_t)nc; i++) p[i] = (uint8_t)(i % (size_t)nc == 0 ? i / 256 : i);
    CHECK_OK(tk_image_convert_new(NULL, &src, TK_FORMAT_F32, nc, TK_COLOR_LINEAR, TK_ALPHA_PREMULTIPLIED, &f32));
    for (int simd = 0; simd <= 2; simd++) {
      const int was = tk__simd_set(simd);
      CHECK_OK(tk_image_convert_new(NULL, &src, TK_FORMAT_F16, nc, TK_COLOR_LINEAR, TK_ALPHA_PREMULTIPLIED, &f16));
      size_t bad = 0;
      for (size_t i = 0; i < (size_t)256 * 256 * (size_t)nc; i++)
        bad += ((uint16_t *)f16.data)[i] != tk_float_to_half(((float *)f32.data)[i]);
      CHECK_INT(bad, 0);
      tk_image_free(NULL, &f16);
      tk__simd_set(was);
    }
    tk_image_free(NULL, &f32);
    tk_image_free(NULL, &src);
  }
}

TEST(half_simd_matches_scalar) {
  /* the F16C loops against tk_float_to_half / tk_half_to_float: every half,
   * and every 61st float bit pattern (all exponents, NaNs, infinities,
   * subnormals, ties) */
  SKIP_UNLESS(tk__simd_avx2(), "no AVX2/F16C loops on this processor or build");
  static uint16_t h[65536];
  static float f[65536];
  for (int i = 0; i < 65536; i++) h[i] = (uint16_t)i;
  tk__avx2_f16_to_f32(h, f, 65536);
  int wrong = 0;
  for (int i = 0; i < 65536; i++) {
    float r = tk_half_to_float(h[i]);
    if (memcmp(&r, &f[i], 4) && !wrong++) fprintf(stderr, "  half %04x: %a, not %a\n", i, f[i], r);
  }
  CHECK_INT(wrong, 0);
  enum { N = 4096 };
  static float in[N];
  static uint16_t out[N];
  for (uint64_t base = 0; base < (1ull << 32); base += (uint64_t)N * 61) {
    for (int i = 0; i < N; i++) {
      uint32_t b = (uint32_t)(base + (uint64_t)i * 61);
      memcpy(&in[i], &b, 4);
    }
    tk__avx2_f32_to_f16(in, out, N);
    for (int i = 0; i < N; i++)
      if (out[i] != tk_float_to_half(in[i]) && !wrong++)
        fprintf(stderr, "  float %a: %04x, not %04x\n", in[i], out[i], tk_float_to_half(in[i]));
  }
  CHECK_INT(wrong, 0);
}

/* The sRGB encoder at one SIMD level against the exact count of thresholds. */
static int srgb8_wrong_at(int level) {
  enum { N = 8192 };
  static float in[N];
  static uint8_t simd[N];
  int wrong = 0;
  const int was = tk__simd_set(level);
  /* the reference: the exact count of thresholds at or below x */
  static float thr[255];
  for (int k = 0; k < 255; k++) thr[k] = (float)srgb_ref((k + 0.5) / 255.0);
  uint32_t top;
  float onefive = 1.5f;
  memcpy(&top, &onefive, 4);
  for (uint64_t b0 = 0; b0 < top && wrong < 5; b0 += (uint64_t)N * 11) {
    int n = 0;
    for (; n < N && b0 + (uint64_t)n * 11 < top; n++) {
      uint32_t b = (uint32_t)(b0 + (uint64_t)n * 11);
      memcpy(&in[n], &b, 4);
    }
    tk_image s = {in, n, 1, 1, TK_FORMAT_F32, TK_COLOR_LINEAR, TK_ALPHA_NONE, 0};
    tk_image d = {simd, n, 1, 1, TK_FORMAT_U8, TK_COLOR_SRGB, TK_ALPHA_NONE, 0};
    if (tk_image_convert(NULL, &s, &d)) wrong++;
    for (int i = 0; i < n; i++) {
      int want = 0, top = 255; /* the count of thresholds <= x, by bisection */
      while (want < top) {
        const int mid = (want + top) / 2;
        if (in[i] >= thr[mid]) want = mid + 1;
        else top = mid;
      }
      if (simd[i] != want && wrong++ < 5) fprintf(stderr, "  level %d, x=%a: %d, not %d\n", level, in[i], simd[i], want);
    }
  }
  for (int k = 0; k < 255; k++) {
    uint32_t b;
    memcpy(&b, &thr[k], 4);
    for (int i = 0; i < N; i++) {
      uint32_t v = b - 4096 + (uint32_t)i;
      memcpy(&in[i], &v, 4);
    }
    in[7] = NAN, in[8] = -INFINITY, in[9] = INFINITY, in[10] = -0.0f, in[11] = 0x1p-149f; /* the odd ones */
    tk_image s = {in, N, 1, 1, TK_FORMAT_F32, TK_COLOR_LINEAR, TK_ALPHA_NONE, 0};
    tk_image d = {simd, N, 1, 1, TK_FORMAT_U8, TK_COLOR_SRGB, TK_ALPHA_NONE, 0};
    if (tk_image_convert(NULL, &s, &d)) wrong++;
    for (int i = 0; i < N; i++) {
      int want = in[i] >= thr[k] ? k + 1 : k;
      if (i >= 7 && i <= 11) want = i == 9 ? 255 : 0;
      if (simd[i] != want && wrong++ < 5) fprintf(stderr, "  level %d, x=%a: %d, not %d\n", level, in[i], simd[i], want);
    }
  }
  tk__simd_set(was);
  return wrong;
}

TEST(srgb8_simd_matches_scalar) {
  /* the encoders (the scalar table, AVX2's gathers, AVX-512's guess and
   * threshold) against the exact threshold count: every 11th float from 0 to 1.5, every
   * float within 4096 ulps of each rounding threshold, and the odd ones */
  int was = tk__simd_set(2), top = tk__simd_level();
  tk__simd_set(was);
  for (int level = 0; level <= top; level++) CHECK_INT(srgb8_wrong_at(level), 0);
}

/* s converted to d at the baseline (into want) and at every SIMD level up to
 * top (into got): the number of the nbytes output bytes that differ, plus
 * one for every conversion that failed. */
static long differs_from_baseline(const tk_image *s, tk_image *d, uint8_t *want, uint8_t *got, size_t nbytes,
                                  int top) {
  long bad = 0;
  d->data = want;
  tk__simd_set(0);
  if (tk_image_convert(NULL, s, d)) bad++;
  d->data = got;
  for (int level = 1; level <= top; level++) {
    tk__simd_set(level);
    if (tk_image_convert(NULL, s, d)) bad++;
    for (size_t i = 0; i < nbytes; i++) bad += got[i] != want[i];
  }
  return bad;
}

/* Every float of [2^-13, 1) (where the encoders clamp everything else to)
 * as 1-channel linear, and all but one in 2^18 (the chunks' last ones) as
 * the colour of opaque RGBA premultiplied texels and, every 8th chunk, of
 * texels of alpha 1/2 (the colour halved), encoded at every SIMD level above
 * the baseline, against the baseline's codes: the number that differ. */
static long srgb8_every_float_differs(int top) {
  enum { N = 1 << 18, NT = N / 3 };
  static float in[N], rgba[NT * 4];
  static uint8_t want[NT * 4], got[NT * 4]; /* NT * 4 > N: room for both outputs */
  long bad = 0;
  const int was = tk__simd_level();
  for (uint32_t b0 = SRGB8_LO_BITS, chunk = 0; b0 < 0x3f800000u; b0 += N, chunk++) {
    for (int i = 0; i < N; i++) {
      const uint32_t b = b0 + (uint32_t)i;
      memcpy(&in[i], &b, 4);
    }
    tk_image s = {in, N, 1, 1, TK_FORMAT_F32, TK_COLOR_LINEAR, TK_ALPHA_NONE, 0};
    tk_image d = {want, N, 1, 1, TK_FORMAT_U8, TK_COLOR_SRGB, TK_ALPHA_NONE, 0};
    bad += differs_from_baseline(&s, &d, want, got, N, top);
    for (int half = 0; half < 1 + (chunk % 8 == 0); half++) { /* NT texels of three values each */
      const float a = half ? 0.5f : 1.0f;
      for (int t = 0; t < NT; t++) {
        for (int c = 0; c < 3; c++) rgba[4 * t + c] = in[3 * t + c] * a;
        rgba[4 * t + 3] = a;
      }
      tk_image s4 = {rgba, NT, 1, 4, TK_FORMAT_F32, TK_COLOR_LINEAR, TK_ALPHA_PREMULTIPLIED, 0};
      tk_image d4 = {want, NT, 1, 4, TK_FORMAT_U8, TK_COLOR_SRGB, TK_ALPHA_STRAIGHT, 0};
      bad += differs_from_baseline(&s4, &d4, want, got, (size_t)NT * 4, top);
    }
  }
  tk__simd_set(was);
  return bad;
}

TEST(srgb8_every_float_same_at_every_simd_level) {
  /* the AVX-512 encoder takes most codes from its guess alone, trusting a
   * bound on the guess's error that only every float can prove */
  int was = tk__simd_set(2), top = tk__simd_level();
  tk__simd_set(was);
  const long bad = srgb8_every_float_differs(top);
  if (bad) fprintf(stderr, "  %ld codes differ from the baseline's\n", bad);
  CHECK_INT(bad, 0);
}

TEST(table_lookups_same_at_every_simd_level) {
  /* 8-bit codes through tables (RGBA to premultiplied float, and one table
   * for every value), with every code in every channel and row lengths that
   * leave every tail: the bytes of the baseline loops at every level */
  int was = tk__simd_set(2), top = tk__simd_level();
  tk__simd_set(was);
  enum { W = 300 };
  tk_image src;
  CHECK_OK(tk_image_alloc(NULL, W, 64, 4, TK_FORMAT_U8, &src));
  uint8_t *p = src.data;
  for (size_t i = 0; i < (size_t)W * 64 * 4; i++) p[i] = (uint8_t)((i * 2654435761u) >> 24 ^ i);
  for (int kind = 0; kind < 3; kind++) {
    const int nc = kind == 0 ? 4 : kind == 1 ? 3 : 1;
    for (int w = 1; w <= W; w += w < 70 ? 1 : 77) {
      tk_image s = src;
      s.width = w, s.channels = nc;
      s.stride = (size_t)W * 4;
      s.colorspace = kind == 2 ? TK_COLOR_LINEAR : TK_COLOR_SRGB;
      s.alpha = nc == 4 ? TK_ALPHA_STRAIGHT : TK_ALPHA_NONE;
      tk_image ref, got;
      const tk_alpha da = nc == 4 ? TK_ALPHA_PREMULTIPLIED : TK_ALPHA_NONE;
      tk__simd_set(0);
      CHECK_OK(tk_image_convert_new(NULL, &s, TK_FORMAT_F32, nc, TK_COLOR_LINEAR, da, &ref));
      for (int level = 1; level <= top; level++) {
        tk__simd_set(level);
        CHECK_OK(tk_image_convert_new(NULL, &s, TK_FORMAT_F32, nc, TK_COLOR_LINEAR, da, &got));
        size_t bad = 0;
        for (int32_t y = 0; y < s.height; y++)
          bad += memcmp(tk_image_row(&ref, y), tk_image_row(&got, y), (size_t)w * nc * 4) != 0;
        if (bad) fprintf(stderr, "  level %d, %d channels, width %d: %zu rows differ\n", level, nc, w, bad);
        CHECK_INT(bad, 0);
        tk_image_free(NULL, &got);
      }
      tk_image_free(NULL, &ref);
    }
  }
  tk__simd_set(was);
  tk_image_free(NULL, &src);
}

TEST(opaque_blocks_same_at_every_simd_level) {
  /* the AVX-512 loops skip the alpha arithmetic for 16 opaque texels at a
   * time: 8-bit RGBA to premultiplied float, and premultiplied float RGBA
   * (with NaN, infinities, -0 and out-of-range colour) to 8-bit sRGB; runs
   * of opaque texels broken by one that is not, at every offset */
  int was = tk__simd_set(2), top = tk__simd_level();
  tk__simd_set(was);
  enum { W = 320, H = 16 };
  tk_image u8, f32;
  CHECK_OK(tk_image_alloc(NULL, W, H, 4, TK_FORMAT_U8, &u8));
  CHECK_OK(tk_image_alloc(NULL, W, H, 4, TK_FORMAT_F32, &f32));
  u8.colorspace = TK_COLOR_SRGB, u8.alpha = TK_ALPHA_STRAIGHT;
  f32.colorspace = TK_COLOR_LINEAR, f32.alpha = TK_ALPHA_PREMULTIPLIED;
  const float odd[] = {NAN, INFINITY, -INFINITY, -0.0f, 1.5f, -0.25f, 0x1p-140f};
  for (int32_t y = 0; y < H; y++)
    for (int32_t x = 0; x < W; x++) {
      uint8_t *b = (uint8_t *)tk_image_row(&u8, y) + x * 4;
      float *f = (float *)tk_image_row(&f32, y) + x * 4;
      const uint32_t h = (uint32_t)(x * 2654435761u ^ (uint32_t)y * 40503u);
      const int opaque = x != 37 + 17 * y; /* one texel not opaque a row, at every place in a block */
      for (int c = 0; c < 3; c++) {
        b[c] = (uint8_t)(h >> (8 * c));
        f[c] = h % 13 == 0 ? odd[(h >> 4) % 7] : (float)((h >> (8 * c)) & 255) / 255.0f;
      }
      b[3] = opaque ? 255 : (uint8_t)(h >> 24 | 1) & 254;
      f[3] = opaque ? 1.0f : 0.5f;
    }
  tk_image ref_f, ref_b;
  tk__simd_set(0);
  CHECK_OK(tk_image_convert_new(NULL, &u8, TK_FORMAT_F32, 4, TK_COLOR_LINEAR, TK_ALPHA_PREMULTIPLIED, &ref_f));
  CHECK_OK(tk_image_convert_new(NULL, &f32, TK_FORMAT_U8, 4, TK_COLOR_SRGB, TK_ALPHA_STRAIGHT, &ref_b));
  for (int level = 1; level <= top; level++) {
    tk__simd_set(level);
    tk_image got_f, got_b;
    CHECK_OK(tk_image_convert_new(NULL, &u8, TK_FORMAT_F32, 4, TK_COLOR_LINEAR, TK_ALPHA_PREMULTIPLIED, &got_f));
    CHECK_OK(tk_image_convert_new(NULL, &f32, TK_FORMAT_U8, 4, TK_COLOR_SRGB, TK_ALPHA_STRAIGHT, &got_b));
    CHECK(!memcmp(ref_f.data, got_f.data, (size_t)W * H * 16));
    CHECK(!memcmp(ref_b.data, got_b.data, (size_t)W * H * 4));
    tk_image_free(NULL, &got_f);
    tk_image_free(NULL, &got_b);
  }
  tk__simd_set(was);
  tk_image_free(NULL, &ref_f);
  tk_image_free(NULL, &ref_b);
  tk_image_free(NULL, &u8);
  tk_image_free(NULL, &f32);
}

TEST_MAIN()
