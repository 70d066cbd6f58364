/* Makes the small inputs bundled in data/ (run from the repository root:
 * build/data/make_data data). Every file here is made by this program and
 * is CC0, like the rest of data/. */
#define _POSIX_C_SOURCE 200809L
#include "texkit/texkit.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const double PI = 3.14159265358979323846;

static int save(const char *dir, const char *name, const tk_image *img) {
  char path[1024];
  snprintf(path, sizeof path, "%s/%s", dir, name);
  tk_status s = tk_image_write(NULL, path, img, NULL);
  if (s) fprintf(stderr, "make_data: %s: %s\n", path, tk_status_str(s));
  else printf("%s\n", path);
  return s != TK_OK;
}

/* 128x128 sRGB checker, 16-pixel squares of two colours with a 1-pixel grid:
 * shows filtering, seams and orientation (a red corner marks u=0,v=0 at the
 * lower left). */
static int checker(const char *dir) {
  tk_image img;
  if (tk_image_alloc(NULL, 128, 128, 3, TK_FORMAT_U8, &img)) return 1;
  img.colorspace = TK_COLOR_SRGB;
  uint8_t *p = img.data;
  for (int y = 0; y < 128; y++)
    for (int x = 0; x < 128; x++) {
      int odd = ((x / 16) + (y / 16)) & 1;
      uint8_t c[3] = {odd ? 230 : 40, odd ? 220 : 60, odd ? 200 : 110};
      if (x % 16 == 0 || y % 16 == 0) c[0] = c[1] = c[2] = 128;
      if (x < 16 && y >= 112) c[0] = 220, c[1] = 30, c[2] = 30; /* lower-left: u=0, v=0 */
      memcpy(&p[(y * 128 + x) * 3], c, 3);
    }
  int r = save(dir, "checker.png", &img);
  tk_image_free(NULL, &img);
  return r;
}

/* 96x96 straight-alpha cut-out: an orange five-pointed shape on fully transparent
 * texels whose colour is bright green, so colour bleeding shows at once. */
static int cutout(const char *dir) {
  tk_image img;
  if (tk_image_alloc(NULL, 96, 96, 4, TK_FORMAT_U8, &img)) return 1;
  img.colorspace = TK_COLOR_SRGB;
  img.alpha = TK_ALPHA_STRAIGHT;
  uint8_t *p = img.data;
  for (int y = 0; y < 96; y++)
    for (int x = 0; x < 96; x++) {
      double u = (x + 0.5) / 48.0 - 1, v = (y + 0.5) / 48.0 - 1;
      double r = sqrt(u * u + v * v), a = atan2(v, u);
      double edge = 0.75 + 0.15 * cos(5 * a);
      double alpha = fmin(1, fmax(0, (edge - r) * 24));
      uint8_t *q = &p[(y * 96 + x) * 4];
      if (alpha > 0) q[0] = 235, q[1] = (uint8_t)(120 + 80 * r), q[2] = 20;
      else q[0] = 0, q[1] = 255, q[2] = 0;
      q[3] = (uint8_t)(alpha * 255 + 0.5);
    }
  int rc = save(dir, "cutout.png", &img);
  tk_image_free(NULL, &img);
  return rc;
}

/* 128x128 16-bit height field: a sum of smooth bumps, tileable (periodic
 * in both axes), for the bump and normal-map stages. */
static int height(const char *dir) {
  tk_image img;
  if (tk_image_alloc(NULL, 128, 128, 1, TK_FORMAT_U16, &img)) return 1;
  img.colorspace = TK_COLOR_DATA;
  uint16_t *p = img.data;
  for (int y = 0; y < 128; y++)
    for (int x = 0; x < 128; x++) {
      double u = 2 * PI * x / 128, v = 2 * PI * y / 128;
      double h = 0.5 + 0.25 * sin(u) * cos(v) + 0.15 * sin(3 * u + 1) + 0.1 * cos(4 * v);
      p[y * 128 + x] = (uint16_t)(fmin(1, fmax(0, h)) * 65535 + 0.5);
    }
  int rc = save(dir, "height.png", &img);
  tk_image_free(NULL, &img);
  return rc;
}

/* 256x128 linear float lat-long sky: a bright sun over a blue gradient and a
 * brown ground, for environment-map stages. */
static int sky(const char *dir) {
  tk_image img;
  if (tk_image_alloc(NULL, 256, 128, 3, TK_FORMAT_F32, &img)) return 1;
  img.colorspace = TK_COLOR_LINEAR;
  float *p = img.data;
  for (int y = 0; y < 128; y++)
    for (int x = 0; x < 256; x++) {
      double lat = PI / 2 - PI * (y + 0.5) / 128, lon = 2 * PI * (x + 0.5) / 256 - PI;
      double sx = cos(lat) * sin(lon), sy = sin(lat), sz = cos(lat) * cos(lon);
      double sun = sx * 0.3 + sy * 0.7 + sz * 0.648;
      float *q = &p[(y * 256 + x) * 3];
      if (sy >= 0) q[0] = (float)(0.3 + 0.2 * (1 - sy)), q[1] = (float)(0.5 + 0.2 * (1 - sy)), q[2] = 1.0f;
      else q[0] = 0.25f, q[1] = 0.18f, q[2] = 0.1f;
      if (sun > 0.9995) q[0] = q[1] = q[2] = 200.0f;
    }
  int rc = save(dir, "sky.exr", &img);
  tk_image_free(NULL, &img);
  return rc;
}

/* A unit cube with one u-v island per face (seams at every edge), a
 * material using checker.png, and per-face normals. */
static int cube(const char *dir) {
  char path[1024];
  snprintf(path, sizeof path, "%s/cube.mtl", dir);
  FILE *f = fopen(path, "w");
  if (!f) return 1;
  fprintf(f, "# made by data/make_data.c (CC0)\nnewmtl checker\nKa 0.1 0.1 0.1\nKd 0.8 0.8 0.8\n"
             "Ks 0.5 0.5 0.5\nNs 32\nillum 2\nmap_Kd checker.png\n");
  fclose(f);
  printf("%s\n", path);
  snprintf(path, sizeof path, "%s/cube.obj", dir);
  f = fopen(path, "w");
  if (!f) return 1;
  fprintf(f, "# made by data/make_data.c (CC0): a unit cube, one u-v island per face\n"
             "mtllib cube.mtl\n");
  for (int i = 0; i < 8; i++) fprintf(f, "v %d %d %d\n", i & 1, (i >> 1) & 1, (i >> 2) & 1);
  fprintf(f, "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n");
  fprintf(f, "vn -1 0 0\nvn 1 0 0\nvn 0 -1 0\nvn 0 1 0\nvn 0 0 -1\nvn 0 0 1\n");
  fprintf(f, "usemtl checker\n");
  static const int faces[6][4] = {{0, 4, 6, 2}, {5, 1, 3, 7}, {0, 1, 5, 4},
                                  {6, 7, 3, 2}, {1, 0, 2, 3}, {4, 5, 7, 6}};
  for (int q = 0; q < 6; q++)
    fprintf(f, "f %d/1/%d %d/2/%d %d/3/%d %d/4/%d\n", faces[q][0] + 1, q + 1, faces[q][1] + 1, q + 1,
            faces[q][2] + 1, q + 1, faces[q][3] + 1, q + 1);
  fclose(f);
  printf("%s\n", path);
  return 0;
}

int main(int argc, char **argv) {
  const char *dir = argc > 1 ? argv[1] : "data";
  int bad = checker(dir) + cutout(dir) + height(dir) + sky(dir) + cube(dir);
  return bad ? 1 : 0;
}
