/* The rasterizer's frame against Mesa's: a 1024^2 frame of about 100k
 * small (about 10 pixels) textured triangles, trilinear, depth test, drawn
 * by lib/raster (GL mode) or by Mesa through OSMesa (client arrays,
 * glDrawArrays; the driver from GALLIUM_DRIVER, threads from
 * LP_NUM_THREADS). usage: bench_raster texkit THREADS | mesa
 * Prints one line: who, ms a frame (best of 7 after a first frame),
 * triangles and pixels a second, and the process's CPU ms a frame (best of
 * 7: on a loaded machine the fairer figure for one thread). */
#include "bench_util.h"

#include "texkit/texkit.h"

#include <math.h>
#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif
#ifdef TK_BENCH_OSMESA
#include <GL/osmesa.h>
#include <GL/gl.h>
#endif

enum { W = 1024, H = 1024, N = 224, TEX = 256 }; /* N x N quads: 100352 triangles */

/* a wavy sheet filling the view, u-v 4 repeats; corners of triangle t at 3 t .. 3 t + 2 */
static void make_sheet(float *pos, float *uv) {
  int c = 0;
  for (int j = 0; j < N; j++)
    for (int i = 0; i < N; i++) {
      const int q[6][2] = {{i, j}, {i + 1, j}, {i + 1, j + 1}, {i, j}, {i + 1, j + 1}, {i, j + 1}};
      for (int k = 0; k < 6; k++, c++) {
        const double x = (double)q[k][0] / N * 2 - 1, y = (double)q[k][1] / N * 2 - 1;
        pos[3 * c] = (float)(x * 1.2), pos[3 * c + 1] = (float)(y * 1.2);
        pos[3 * c + 2] = (float)(0.15 * sin(7 * x) * cos(5 * y) - 0.4 * y);
        uv[2 * c] = (float)(q[k][0] * 4.0 / N), uv[2 * c + 1] = (float)(q[k][1] * 4.0 / N);
      }
    }
}

static void texel(int i, int j, uint8_t *p) {
  p[0] = (uint8_t)i, p[1] = (uint8_t)j, p[2] = ((i / 16 + j / 16) % 2) ? 220 : 30, p[3] = 255;
}

/* the process's CPU seconds (every thread's) */
static double cpu_now(void) {
  struct timespec t;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}
#define CPU_BEST(reps, out, stmt)                                                                                    \
  do {                                                                                                               \
    (out) = 1e30;                                                                                                    \
    for (int r_ = 0; r_ < (reps); r_++) {                                                                            \
      const double c0_ = cpu_now();                                                                                  \
      stmt;                                                                                                          \
      const double c_ = cpu_now() - c0_;                                                                             \
      if (c_ < (out)) (out) = c_;                                                                                    \
    }                                                                                                                \
  } while (0)

static const double eye[3] = {0, -1.2, 2.6};

int main(int argc, char **argv) {
  if (argc < 2) {
    fprintf(stderr, "usage: bench_raster texkit THREADS | mesa\n");
    return 2;
  }
  const int ntri = 2 * N * N, nc = 3 * ntri;
  float *pos = malloc(sizeof(float) * 3 * (size_t)nc), *uv = malloc(sizeof(float) * 2 * (size_t)nc);
  make_sheet(pos, uv);
  tk_image tex;
  if (tk_image_alloc(NULL, TEX, TEX, 4, TK_FORMAT_U8, &tex)) return 1;
  for (int r = 0; r < TEX; r++)
    for (int i = 0; i < TEX; i++) texel(i, TEX - 1 - r, (uint8_t *)tex.data + 4 * ((size_t)r * TEX + i));
  double best = 0, cpu = 0;
  long covered = 0;
  if (!strcmp(argv[1], "texkit")) {
    tk_ctx ctx;
    tk_ctx_init(&ctx);
    ctx.threads = argc > 2 ? atoi(argv[2]) : 1;
    tk_mip_opts mo;
    tk_mip_opts_init(&mo);
    tk_mip_chain chain;
    tk_texture_opts to;
    tk_texture_opts_init(&to);
    to.values = TK_VALUES_STORED;
    tk_texture tx;
    tex.colorspace = TK_COLOR_DATA;
    if (tk_mip_build(&ctx, &tex, &mo, &chain) || tk_texture_from_chain(&ctx, &chain, &to, &tx)) return 1;
    tk_mesh m;
    memset(&m, 0, sizeof m);
    m.num_vertices = nc, m.positions = pos, m.num_faces = ntri, m.num_corners = nc, m.num_polygons = ntri;
    m.face_start = malloc(sizeof(int32_t) * (size_t)(ntri + 1));
    m.corner_vertex = malloc(sizeof(int32_t) * (size_t)nc);
    for (int f = 0; f <= ntri; f++) m.face_start[f] = 3 * f;
    for (int k = 0; k < nc; k++) m.corner_vertex[k] = k;
    m.corner_uv = uv;
    tk_raster_opts o;
    tk_raster_opts_init(&o);
    o.width = W, o.height = H, o.gl = 1, o.shading = TK_SHADING_UNLIT;
    memcpy(o.camera.eye, eye, sizeof eye);
    o.camera.fovy = 50, o.camera.near_plane = 0.5, o.camera.far_plane = 10;
    tk_raster_object ob;
    memset(&ob, 0, sizeof ob);
    ob.mesh = &m, ob.texture = &tx, ob.tex_env = TK_TEX_ENV_REPLACE;
    ob.material.diffuse[0] = ob.material.diffuse[1] = ob.material.diffuse[2] = ob.material.alpha = 1;
    ob.sampler.min_filter = TK_SAMPLE_LINEAR_MIPMAP_LINEAR, ob.sampler.mag_filter = TK_SAMPLE_LINEAR;
    ob.sampler.wrap_s = ob.sampler.wrap_t = TK_WRAP_REPEAT;
    tk_image im;
    if (tk_raster_render(&ctx, &ob, 1, &o, &im)) return 1;
    for (long p = 0; p < (long)W * H; p++) covered += ((uint8_t *)im.data)[4 * p + 3] != 0;
    tk_image_free(&ctx, &im);
    BENCH_BEST(7, best, (tk_raster_render(&ctx, &ob, 1, &o, &im), tk_image_free(&ctx, &im)));
    CPU_BEST(7, cpu, (tk_raster_render(&ctx, &ob, 1, &o, &im), tk_image_free(&ctx, &im)));
    printf("texkit %d thread%s", ctx.threads, ctx.threads > 1 ? "s" : " ");
  } else {
#ifdef TK_BENCH_OSMESA
    OSMesaContext c = OSMesaCreateContextExt(OSMESA_RGBA, 24, 0, 0, NULL);
    uint8_t *buf = malloc((size_t)W * H * 4);
    if (!c || !OSMesaMakeCurrent(c, buf, GL_UNSIGNED_BYTE, W, H)) return 1;
    glViewport(0, 0, W, H);
    glEnable(GL_DEPTH_TEST);
    glMatrixMode(GL_PROJECTION);
    const double t = 0.5 * tan(50 * M_PI / 360);
    glFrustum(-t, t, -t, t, 0.5, 10);
    glMatrixMode(GL_MODELVIEW);
    glLoadIdentity();
    /* gluLookAt(eye, origin, +Y) */
    double f[3] = {-eye[0], -eye[1], -eye[2]}, l = sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
    for (int k = 0; k < 3; k++) f[k] /= l;
    double s[3] = {-f[2], 0, f[0]}, ls = sqrt(s[0] * s[0] + s[2] * s[2]);
    s[0] /= ls, s[2] /= ls;
    const double u[3] = {s[1] * f[2] - s[2] * f[1], s[2] * f[0] - s[0] * f[2], s[0] * f[1] - s[1] * f[0]};
    const double mv[16] = {s[0], u[0], -f[0], 0, s[1], u[1], -f[1], 0, s[2], u[2], -f[2], 0, 0, 0, 0, 1};
    glMultMatrixd(mv);
    glTranslated(-eye[0], -eye[1], -eye[2]);
    GLuint id;
    glGenTextures(1, &id);
    glBindTexture(GL_TEXTURE_2D, id);
    uint8_t *lv = malloc((size_t)TEX * TEX * 4);
    for (int k = 0, n = TEX; n >= 1; k++, n /= 2) { /* box levels of the stored bytes, GL's rows */
      for (int j = 0; j < n; j++)
        for (int i = 0; i < n; i++) {
          int acc[4] = {0, 0, 0, 0};
          const int b = TEX / n;
          for (int y = 0; y < b; y++)
            for (int x = 0; x < b; x++) {
              uint8_t p[4];
              texel(i * b + x, j * b + y, p);
              for (int q = 0; q < 4; q++) acc[q] += p[q];
            }
          for (int q = 0; q < 4; q++) lv[4 * (j * n + i) + q] = (uint8_t)((acc[q] + b * b / 2) / (b * b));
        }
      glTexImage2D(GL_TEXTURE_2D, k, GL_RGBA8, n, n, 0, GL_RGBA, GL_UNSIGNED_BYTE, lv);
    }
    free(lv);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexEnvi(GL_TEXTURE_ENV, GL_TEXTURE_ENV_MODE, GL_REPLACE);
    glEnable(GL_TEXTURE_2D);
    glEnableClientState(GL_VERTEX_ARRAY);
    glEnableClientState(GL_TEXTURE_COORD_ARRAY);
    glVertexPointer(3, GL_FLOAT, 0, pos);
    glTexCoordPointer(2, GL_FLOAT, 0, uv);
#define FRAME() (glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT), glDrawArrays(GL_TRIANGLES, 0, nc), glFinish())
    FRAME();
    for (long p = 0; p < (long)W * H; p++) covered += buf[4 * p + 3] != 0;
    BENCH_BEST(7, best, FRAME());
    CPU_BEST(7, cpu, FRAME());
    const char *d = getenv("GALLIUM_DRIVER"), *lt = getenv("LP_NUM_THREADS");
    printf("mesa %s%s%s", d ? d : "llvmpipe", lt && (!d || strcmp(d, "softpipe")) ? " LP_NUM_THREADS=" : "",
           lt && (!d || strcmp(d, "softpipe")) ? lt : "");
    OSMesaDestroyContext(c);
#else
    fprintf(stderr, "bench_raster: built without OSMesa\n");
    return 1;
#endif
  }
  printf(": %.1f ms a frame, %.2f M triangles/s, %.1f M pixels/s (%ld covered), CPU %.1f ms a frame\n", best * 1e3,
         ntri / best * 1e-6, covered / best * 1e-6, covered, cpu * 1e3);
  return 0;
}
