/* The rasterizer's part 2 maps, their cost: a 1024^2 Phong frame of a mesh
 * (u-v by a spherical projection, made here) plain, with a diffuse map,
 * and with each map of part 2 added to the diffuse one (normal map, bump
 * map, a cube environment's reflection and SH light, normal map and cube
 * environment together: the frame), at 1 and 2 threads, best of 3
 * frames, with each frame's ratio to the plain textured one.
 * usage: bench_raster2 MESH ENV.exr [SIZE] */
#include "bench_util.h"

#include "texkit/texkit.h"

#include <math.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

static double cpu_now(void) {
  struct timespec t;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return (double)t.tv_sec + (double)t.tv_nsec * 1e-9;
}

static void die(const char *what) {
  fprintf(stderr, "bench_raster2: %s\n", what);
  exit(1);
}

/* a texture of a float image as stored (data) or linear */
static tk_texture texture_of(const tk_image *im, int data, int mips) {
  tk_texture t;
  tk_texture_opts to;
  tk_texture_opts_init(&to);
  to.values = data ? TK_VALUES_STORED : TK_VALUES_LINEAR;
  if (mips) {
    tk_mip_chain ch;
    if (tk_mip_build(NULL, im, NULL, &ch) || tk_texture_from_chain(NULL, &ch, &to, &t)) die("texture");
    tk_mip_chain_free(NULL, &ch);
  } else if (tk_texture_from_image(NULL, im, &to, &t)) {
    die("texture");
  }
  return t;
}

int main(int argc, char **argv) {
  if (argc < 3) die("usage: bench_raster2 MESH ENV.exr [SIZE]");
  const int32_t size = argc > 3 ? atoi(argv[3]) : 1024;
  tk_mesh m;
  if (tk_mesh_read(NULL, argv[1], NULL, &m) || tk_mesh_normals(NULL, &m, NULL)) die("mesh");
  /* u-v: longitude and latitude around the bounds' centre, 4 x 2 turns */
  float lo[3], hi[3];
  tk_mesh_bounds(&m, lo, hi);
  free(m.corner_uv);
  m.corner_uv = malloc((size_t)m.num_corners * 2 * sizeof(float));
  for (int32_t c = 0; c < m.num_corners; c++) {
    const float *p = m.positions + 3 * (size_t)m.corner_vertex[c];
    const double x = p[0] - (lo[0] + hi[0]) / 2, y = p[1] - (lo[1] + hi[1]) / 2, z = p[2] - (lo[2] + hi[2]) / 2;
    m.corner_uv[2 * c] = (float)(4 * (atan2(x, z) / (2 * M_PI) + 0.5));
    m.corner_uv[2 * c + 1] = (float)(2 * (atan2(y, sqrt(x * x + z * z)) / M_PI + 0.5));
  }
  /* maps: a checker, a height of bumps and its texbump normal map and slopes */
  enum { N = 512 };
  tk_image checker, height, normals, slopes;
  if (tk_image_alloc(NULL, N, N, 3, TK_FORMAT_F32, &checker) || tk_image_alloc(NULL, N, N, 1, TK_FORMAT_F32, &height))
    die("memory");
  checker.colorspace = TK_COLOR_LINEAR, height.colorspace = TK_COLOR_DATA;
  for (int32_t j = 0; j < N; j++)
    for (int32_t i = 0; i < N; i++) {
      float *c = (float *)tk_image_row(&checker, j) + 3 * i;
      const float v = ((i / 32 + j / 32) & 1) ? 0.8f : 0.2f;
      c[0] = v, c[1] = v * 0.9f, c[2] = v * 0.7f;
      ((float *)tk_image_row(&height, j))[i] = (float)(0.5 + 0.5 * sin(2 * M_PI * i / 64) * sin(2 * M_PI * j / 64));
    }
  tk_bump_opts bo;
  tk_bump_opts_init(&bo);
  bo.wrap_s = bo.wrap_t = TK_WRAP_REPEAT, bo.world_width = 1, bo.height_range = 0.02f;
  if (tk_bump_normal_map(NULL, &height, &bo, TK_NORMAL_RGB, TK_FORMAT_U8, &normals) ||
      tk_bump_slopes(NULL, &height, &bo, &slopes))
    die("bump");
  tk_texture tdiff = texture_of(&checker, 0, 1), tnorm = texture_of(&normals, 1, 1), tbump = texture_of(&slopes, 1, 1);
  /* the environment: the lat-long as an OpenEXR cube (envbake --to cube) */
  tk_image ll;
  if (tk_image_read(NULL, argv[2], &ll)) die("environment");
  ll.colorspace = TK_COLOR_DATA;
  tk_env src = {TK_ENV_LATLONG, {ll}}, cube;
  tk_raster_env *env = NULL;
  if (tk_env_convert(NULL, &src, TK_ENV_CUBE, NULL, &cube) || tk_raster_env_new(NULL, &cube, NULL, NULL, &env))
    die("environment");
  tk_raster_object ob;
  memset(&ob, 0, sizeof ob);
  ob.mesh = &m, ob.use_override = 1;
  for (int k = 0; k < 3; k++) ob.material.ambient[k] = 0.2f, ob.material.diffuse[k] = 0.8f, ob.material.specular[k] = 0.5f;
  ob.material.alpha = 1, ob.material.shininess = 32;
  ob.sampler = tk_sampler_gl();
  ob.sampler.min_filter = TK_SAMPLE_LINEAR_MIPMAP_LINEAR;
  tk_raster_maps maps[5];
  memset(maps, 0, sizeof maps);
  maps[1].normal = &tnorm;
  maps[2].bump = &tbump;
  maps[3].reflection = env;
  maps[4].normal = &tnorm, maps[4].reflection = env;
  static const char *const names[7] = {"plain (no texture)", "diffuse map",      "+ normal map", "+ bump map",
                                       "+ cube env (refl, SH)", "+ normal map + cube env", ""};
  printf("%s, %d triangles, %dx%d Phong frames, best of 3 (wall; CPU per frame beside it)\n", argv[1], (int)m.num_faces,
         (int)size, (int)size);
  for (int threads = 1; threads <= 2; threads++) {
    tk_ctx ctx;
    tk_ctx_init(&ctx);
    ctx.threads = threads;
    double textured = 0;
    for (int v = 0; v < 6; v++) {
      tk_raster_opts o;
      tk_raster_opts_init(&o);
      o.width = o.height = size;
      ob.texture = v ? &tdiff : NULL;
      ob.every_face_maps = v >= 2 ? &maps[v - 1] : NULL;
      if (v >= 4) o.environment = env, o.env_diffuse = 1, o.env_background = 1;
      double best = 1e30, cpu = 1e30;
      for (int r = 0; r < 3; r++) {
        tk_image im;
        const double t0 = bench_now(), c0 = cpu_now();
        if (tk_raster_render(&ctx, &ob, 1, &o, &im)) die("render");
        const double t = bench_now() - t0, c = cpu_now() - c0;
        best = t < best ? t : best, cpu = c < cpu ? c : cpu;
        tk_image_free(NULL, &im);
      }
      if (v == 1) textured = best;
      printf("  %d thread%s  %-26s %8.1f ms  (CPU %7.1f ms)", threads, threads > 1 ? "s" : " ", names[v], best * 1e3,
             cpu * 1e3);
      if (v >= 1) printf("  x%.2f of the textured frame", best / textured);
      printf("\n");
    }
  }
  tk_raster_env_free(NULL, env);
  tk_env_free(NULL, &cube);
  tk_image_free(NULL, &ll);
  tk_texture_free(NULL, &tdiff), tk_texture_free(NULL, &tnorm), tk_texture_free(NULL, &tbump);
  tk_image_free(NULL, &checker), tk_image_free(NULL, &height), tk_image_free(NULL, &normals), tk_image_free(NULL, &slopes);
  tk_mesh_free(NULL, &m);
  return 0;
}
