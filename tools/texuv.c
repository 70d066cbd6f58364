/* texuv: u-v coordinates for meshes (lib/uv): atlases (charts cut,
 * flattened and packed; the default), OpenGL's texgen planes and the box,
 * cylinder and sphere projections; the metrics of any mesh's u-v. */
#define _POSIX_C_SOURCE 200809L
#include "cli.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char usage[] =
    "usage: texuv [options] MESH... (-o OUTPUT.obj | --out-dir DIR)\n"
    "       texuv --measure MESH...\n"
    "Gives every corner of a mesh (OBJ, OFF, PLY, STL) u-v coordinates and writes an\n"
    "OBJ (materials and normals kept): an atlas by default (charts cut at sharp edges,\n"
    "flattened by least-squares conformal maps, packed), or a projection. Prints the\n"
    "atlas's metrics: charts, utilization (texels covered at 2048x2048), Sander's L2 and\n"
    "max stretch, flipped triangles, overlapping texels, seconds.\n"
    "\n"
    "  -o, --output FILE      the output OBJ, for one input\n"
    "      --out-dir DIR      write DIR/NAME_uv.obj for every input\n"
    "      --resolution N     atlas texels a side (default 1024)\n"
    "      --padding N        texels between charts (default 2)\n"
    "      --texel-density D  texels per unit of length (the atlas as large as needed)\n"
    "      --max-atlases N    with --texel-density: atlases of --resolution a side, as\n"
    "                         many as the charts need up to N, as UDIM tiles (atlas k\n"
    "                         at u + k for k < 10: tiles 1001, 1002, ...)\n"
    "      --feature-angle A  edges sharper than A degrees cut charts (default 60)\n"
    "      --cone-angle A     a chart's normals at most A degrees from its mean (default 60)\n"
    "      --keep-seams       the mesh's own u-v seams cut charts too\n"
    "      --layout FILE      a picture of the layout (PNG; the first atlas), for one input\n"
    "      --layout-stretch   the picture's triangles coloured by stretch\n"
    "      --measure          print the metrics of the meshes' own u-v; write nothing\n"
    "      --project P        instead of an atlas: object-linear (planar), eye-linear,\n"
    "                         box, cylinder, sphere\n"
    "      --s-plane A B C D  u = A x + B y + C z + D (object- and eye-linear; GL's\n"
    "      --t-plane A B C D  texgen planes; defaults: u = x, v = y)\n"
    "      --view EX EY EZ TX TY TZ   eye-linear: eye space of a camera at E looking at\n"
    "                         T with +Y up (default: eye space is object space)\n"
    "      --axis A           cylinder and sphere axis: x, y (default), z\n"
    "      --scale SU SV      u = u * SU + OU, v = v * SV + OV (default 1 1)\n"
    "      --offset OU OV\n"
    "      --json             one JSON object a line per input\n";

typedef struct opts {
  const char *output, *out_dir, *layout;
  int projected, measure, layout_stretch;
  tk_uv_project_opts uv;
  tk_uv_atlas_opts atlas;
  int json;
} opts;

/* A number for option `opt` in [lo, hi]. */
static double number(cli *c, const char *opt, const char *arg, double lo, double hi) {
  char *end;
  const double v = strtod(arg, &end);
  if (end == arg || *end || !(v >= lo && v <= hi)) cli_usage_error(c, "%s wants a number from %g to %g, not '%s'", opt, lo, hi, arg);
  return v;
}

/* GL's gluLookAt: eye space of a camera at e looking at t, +Y up; looking
 * straight down (or up) the Y axis, where +Y gives no direction across the
 * view (gluLookAt's NaN), up is -Z (or +Z): a plan view with x to the right. */
static void look_at(const double e[3], const double t[3], double m[16]) {
  double f[3] = {t[0] - e[0], t[1] - e[1], t[2] - e[2]}, up[3] = {0, 1, 0}, s[3], u[3];
  const double lf = sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
  for (int k = 0; k < 3; k++) f[k] /= lf;
  if (sqrt(f[0] * f[0] + f[2] * f[2]) < 1e-9) up[1] = 0, up[2] = f[1] < 0 ? -1 : 1;
  s[0] = f[1] * up[2] - f[2] * up[1], s[1] = f[2] * up[0] - f[0] * up[2], s[2] = f[0] * up[1] - f[1] * up[0];
  const double ls = sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]);
  for (int k = 0; k < 3; k++) s[k] /= ls;
  u[0] = s[1] * f[2] - s[2] * f[1], u[1] = s[2] * f[0] - s[0] * f[2], u[2] = s[0] * f[1] - s[1] * f[0];
  const double rows[3][3] = {{s[0], s[1], s[2]}, {u[0], u[1], u[2]}, {-f[0], -f[1], -f[2]}};
  memset(m, 0, 16 * sizeof *m);
  for (int r = 0; r < 3; r++) {
    for (int k = 0; k < 3; k++) m[4 * r + k] = rows[r][k];
    m[4 * r + 3] = -(rows[r][0] * e[0] + rows[r][1] * e[1] + rows[r][2] * e[2]);
  }
  m[15] = 1;
}


static int plan(cli *c, cli_batch *b, const char *in, char **out, void *user) {
  const opts *o = user;
  if (cli_batch_input(c, b, in)) return CLI_PLAN_SKIP;
  *out = o->output ? strdup(o->output) : cli_out_path(o->out_dir, in, "_uv.obj");
  return !*out || cli_batch_output(b, *out, in) ? CLI_PLAN_REFUSE : CLI_PLAN_OK;
}

/* The MTL written beside each OBJ, checked after every OBJ, and the layout
 * picture. */
static int plan_mtl(cli *c, cli_batch *b, const char *in, const char *out, void *user) {
  (void)c;
  char mtl[4096]; /* where tk_mesh_write_obj puts it ("dir.v2/mesh" -> "dir.v2/mesh.mtl") */
  const opts *o = user;
  return tk_mesh_mtl_path(out, mtl, sizeof mtl) || cli_batch_output(b, mtl, in) || cli_batch_output(b, o->layout, in)
             ? CLI_PLAN_REFUSE
             : CLI_PLAN_OK;
}

/* The metrics line (or JSON object) of a mesh's u-v. */
static void report(cli *c, const opts *o, const char *in, const char *out, const tk_mesh *m, const tk_uv_metrics *me,
                   int32_t atlases, double seconds) {
  cli_out_begin(c);
  if (o->json) {
    printf("{\"input\":");
    cli_json_str(in);
    if (out) printf(",\"output\":"), cli_json_str(out);
    printf(",\"method\":\"%s\",\"faces\":%d,\"charts\":%d,\"utilization\":%.4f,\"l2_stretch\":%.4f,"
           "\"max_stretch\":%.4f,\"flips\":%d,\"overlaps\":%lld,\"outside\":%d,\"atlases\":%d,\"seconds\":%.3f}\n",
           o->measure ? "measure" : "atlas", m->num_faces, me->charts, me->utilization, me->l2_stretch, me->max_stretch,
           me->flips, (long long)me->overlaps, me->outside, (int)atlases, seconds);
  } else {
    printf("%s: %d faces, %d charts, utilization %.1f%%, L2 stretch %.4f, max %.3f, %d flips, %lld overlaps",
           in, m->num_faces, me->charts, 100 * me->utilization, me->l2_stretch, me->max_stretch, me->flips,
           (long long)me->overlaps);
    if (me->outside) printf(", %d corners outside [0,1]", me->outside);
    if (atlases > 1) printf(", %d atlases (UDIM 1001..%d; utilization their mean)", (int)atlases, 1000 + (int)atlases);
    if (out) printf(", %.2f s -> %s", seconds, out);
    printf("\n");
  }
  cli_out_end(c);
}

/* The projection's line: the u and v ranges. */
static void report_projection(cli *c, const opts *o, const char *in, const char *out, const tk_mesh *m,
                              double seconds) {
  cli_out_begin(c);
  float lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
  for (int32_t k = 0; k < m->num_corners; k++)
    for (int j = 0; j < 2; j++) lo[j] = fminf(lo[j], m->corner_uv[2 * k + j]), hi[j] = fmaxf(hi[j], m->corner_uv[2 * k + j]);
  if (o->json) {
    printf("{\"input\":");
    cli_json_str(in);
    printf(",\"output\":");
    cli_json_str(out);
    printf(",\"projection\":\"%s\",\"faces\":%d,\"u\":[%g,%g],\"v\":[%g,%g],\"seconds\":%.3f}\n",
           tk_uv_projection_name(o->uv.projection), m->num_faces, lo[0], hi[0], lo[1], hi[1], seconds);
  } else {
    printf("%s: %d faces, %s projection, u %g..%g, v %g..%g -> %s\n", in, m->num_faces,
           tk_uv_projection_name(o->uv.projection), lo[0], hi[0], lo[1], hi[1], out);
  }
  cli_out_end(c);
}

/* The metrics of an atlas in several UDIM tiles: charts, flips and stretch
 * of the whole mesh (a tile's offset moves whole charts), utilization (the
 * mean) and overlaps (the sum) of each tile alone, the other tiles' faces
 * collapsed to a point outside it. */
static tk_status measure_tiles(const tk_ctx *ctx, const tk_mesh *m, int32_t tiles, tk_uv_metrics *me) {
  tk_status st = tk_uv_measure(ctx, m, 2048, me);
  tk_mesh one = *m;
  one.corner_uv = st ? NULL : malloc(2 * sizeof(float) * (size_t)m->num_corners + 1);
  if (!st && !one.corner_uv) st = TK_ERR_NO_MEMORY;
  double used = 0;
  me->overlaps = 0, me->outside = 0;
  for (int32_t k = 0; !st && k < tiles; k++) {
    for (int32_t f = 0; f < m->num_faces; f++) {
      const int32_t a = m->face_start[f], b = m->face_start[f + 1];
      double cu = 0, cv = 0;
      for (int32_t i = a; i < b; i++) cu += m->corner_uv[2 * (size_t)i] / (b - a), cv += m->corner_uv[2 * (size_t)i + 1] / (b - a);
      const int in = (int32_t)floor(cu) == k % 10 && (int32_t)floor(cv) == k / 10;
      for (int32_t i = a; i < b; i++) {
        one.corner_uv[2 * (size_t)i] = in ? m->corner_uv[2 * (size_t)i] - (float)(k % 10) : -1.0f;
        one.corner_uv[2 * (size_t)i + 1] = in ? m->corner_uv[2 * (size_t)i + 1] - (float)(k / 10) : -1.0f;
      }
    }
    tk_uv_metrics t;
    if (!(st = tk_uv_measure(ctx, &one, 2048, &t))) used += t.utilization, me->overlaps += t.overlaps;
  }
  me->utilization = used / tiles;
  free(one.corner_uv);
  return st;
}

static int run(cli *c, const char *in, const char *out, void *user) {
  const opts *o = user;
  tk_mesh m;
  if (tk_mesh_read(&c->ctx, in, NULL, &m)) return 1;
  char mtl[4096];
  const char *outs[3] = {out, tk_mesh_mtl_path(out, mtl, sizeof mtl) ? NULL : mtl, o->layout};
  if (cli_check_mesh_outputs(c, in, &m, outs, 3)) return tk_mesh_free(&c->ctx, &m), 1;
  const double t0 = cli_now();
  tk_uv_atlas_info info = {0};
  int rc = (o->projected ? tk_uv_project(&c->ctx, &m, &o->uv) : tk_uv_atlas(&c->ctx, &m, &o->atlas, &info)) != TK_OK;
  const double seconds = cli_now() - t0;
  if (rc) cli_error(c, in, "no u-v coordinates made");
  tk_uv_metrics me;
  if (!rc && !o->projected &&
      (info.atlases > 1 ? measure_tiles(&c->ctx, &m, info.atlases, &me) : tk_uv_measure(&c->ctx, &m, 2048, &me)))
    rc = 1, cli_error(c, in, "not measured");
  if (!rc && tk_mesh_write_obj(&c->ctx, out, &m)) rc = 1;
  if (!rc && o->layout) {
    tk_image im;
    rc = tk_uv_layout(&c->ctx, &m, o->atlas.resolution ? o->atlas.resolution : 1024, o->layout_stretch, &im) ||
         tk_image_write(&c->ctx, o->layout, &im, NULL);
    tk_image_free(&c->ctx, &im);
    if (rc) cli_error(c, o->layout, "the layout picture was not written");
  }
  if (!rc && (o->json || !c->quiet)) {
    if (o->projected) report_projection(c, o, in, out, &m, seconds);
    else report(c, o, in, out, &m, &me, info.atlases > 1 ? info.atlases : 1, seconds);
  }
  tk_mesh_free(&c->ctx, &m);
  return rc;
}

/* --measure: every input's own u-v, nothing written. */
static int measure(cli *c, const opts *o, char *const *inputs, int n) {
  int failed = 0;
  for (int i = 0; i < n; i++) {
    tk_mesh m;
    tk_uv_metrics me;
    if (cli_check_input(c, inputs[i]) || tk_mesh_read(&c->ctx, inputs[i], NULL, &m)) {
      failed++;
      continue;
    }
    if (tk_uv_measure(&c->ctx, &m, 2048, &me)) failed++, cli_error(c, inputs[i], "not measured");
    else if (o->json || !c->quiet) report(c, o, inputs[i], NULL, &m, &me, 1, 0);
    tk_mesh_free(&c->ctx, &m);
  }
  if (failed && n > 1) cli_error(c, NULL, "%d of %d inputs failed", failed, n);
  return failed ? CLI_EXIT_FAIL : CLI_EXIT_OK;
}

int main(int argc, char **argv) {
  cli c;
  cli_passive_threads(argv);
  cli_init(&c, "texuv", usage);
  argv[0] = (char *)c.prog; /* getopt's messages name the tool, not its path */
  opts o = {0};
  tk_uv_project_opts_init(&o.uv);
  tk_uv_atlas_opts_init(&o.atlas);
  enum { O_OUT_DIR = 256, O_PROJECT, O_S, O_T, O_VIEW, O_AXIS, O_SCALE, O_OFFSET, O_JSON, O_RES, O_PAD, O_DENSITY,
         O_FEATURE, O_CONE, O_SEAMS, O_LAYOUT, O_LAYOUT_STRETCH, O_MEASURE, O_MAX_ATLASES };
  static const struct option longopts[] = {
      CLI_LONG_OPTS,
      {"output", required_argument, 0, 'o'},   {"out-dir", required_argument, 0, O_OUT_DIR},
      {"project", required_argument, 0, O_PROJECT}, {"s-plane", required_argument, 0, O_S},
      {"t-plane", required_argument, 0, O_T}, {"view", required_argument, 0, O_VIEW},
      {"axis", required_argument, 0, O_AXIS}, {"scale", required_argument, 0, O_SCALE},
      {"offset", required_argument, 0, O_OFFSET}, {"json", no_argument, 0, O_JSON},
      {"resolution", required_argument, 0, O_RES}, {"padding", required_argument, 0, O_PAD},
      {"texel-density", required_argument, 0, O_DENSITY}, {"feature-angle", required_argument, 0, O_FEATURE},
      {"cone-angle", required_argument, 0, O_CONE}, {"keep-seams", no_argument, 0, O_SEAMS},
      {"layout", required_argument, 0, O_LAYOUT}, {"layout-stretch", no_argument, 0, O_LAYOUT_STRETCH},
      {"measure", no_argument, 0, O_MEASURE}, {"max-atlases", required_argument, 0, O_MAX_ATLASES},
      {0, 0, 0, 0}};
  int opt;
  while ((opt = getopt_long(argc, argv, CLI_SHORT_OPTS "o:", longopts, NULL)) != -1) {
    if (cli_common(&c, opt, optarg)) continue;
    switch (opt) {
    case 'o': o.output = cli_path(&c, "-o", optarg); break;
    case O_OUT_DIR: o.out_dir = cli_path(&c, "--out-dir", optarg); break;
    case O_PROJECT:
      if (tk_uv_projection_parse(optarg, &o.uv.projection))
        cli_usage_error(&c, "--project wants object-linear, eye-linear, box, cylinder or sphere, not '%s'", optarg);
      o.projected = 1;
      break;
    case O_S: cli_numbers(&c, "--s-plane", argc, argv, o.uv.s_plane, 4); break;
    case O_T: cli_numbers(&c, "--t-plane", argc, argv, o.uv.t_plane, 4); break;
    case O_VIEW: {
      double v[6];
      cli_numbers(&c, "--view", argc, argv, v, 6);
      if (v[0] == v[3] && v[1] == v[4] && v[2] == v[5]) cli_usage_error(&c, "--view: the eye is its own target");
      look_at(v, v + 3, o.uv.eye_from_object);
      break;
    }
    case O_AXIS:
      if (!strcmp(optarg, "x")) o.uv.axis = TK_UV_AXIS_X;
      else if (!strcmp(optarg, "y")) o.uv.axis = TK_UV_AXIS_Y;
      else if (!strcmp(optarg, "z")) o.uv.axis = TK_UV_AXIS_Z;
      else cli_usage_error(&c, "--axis wants x, y or z, not '%s'", optarg);
      break;
    case O_SCALE: cli_numbers(&c, "--scale", argc, argv, o.uv.scale, 2); break;
    case O_OFFSET: cli_numbers(&c, "--offset", argc, argv, o.uv.offset, 2); break;
    case O_JSON: o.json = 1; break;
    case O_RES: o.atlas.resolution = (int32_t)number(&c, "--resolution", optarg, 1, 65536); break;
    case O_PAD: { /* the library's 0 is its default: none is negative */
      const int p = (int)number(&c, "--padding", optarg, 0, 1024);
      o.atlas.padding = p ? p : -1;
      break;
    }
    case O_DENSITY: o.atlas.texel_density = number(&c, "--texel-density", optarg, 1e-9, 1e12); break;
    case O_MAX_ATLASES: o.atlas.max_atlases = (int32_t)number(&c, "--max-atlases", optarg, 1, 100); break;
    case O_FEATURE: o.atlas.feature_angle = number(&c, "--feature-angle", optarg, 1e-9, 180); break;
    case O_CONE: o.atlas.cone_angle = number(&c, "--cone-angle", optarg, 1e-9, 90); break;
    case O_SEAMS: o.atlas.keep_seams = 1; break;
    case O_LAYOUT: o.layout = optarg; break;
    case O_LAYOUT_STRETCH: o.layout_stretch = 1; break;
    case O_MEASURE: o.measure = 1; break;
    }
  }
  cli_ready(&c);
  const int n = argc - optind;
  if (n < 1) cli_usage_error(&c, "no input");
  if (o.measure) {
    if (o.output || o.out_dir || o.layout || o.projected) cli_usage_error(&c, "--measure writes nothing: no -o, --out-dir, --layout or --project");
    return measure(&c, &o, argv + optind, n);
  }
  if (!o.output == !o.out_dir) cli_usage_error(&c, "give either -o OUTPUT.obj or --out-dir DIR");
  if (o.output && cli_other_ext(o.output, "obj")) cli_usage_error(&c, "-o %s: texuv writes OBJ files (NAME.obj)", o.output);
  if (o.layout && n > 1) cli_usage_error(&c, "--layout takes one input; %d given", n);
  if (o.layout_stretch && !o.layout) cli_usage_error(&c, "--layout-stretch colours the --layout picture: give --layout FILE");
  if (o.output && n > 1) cli_usage_error(&c, "-o takes one input; use --out-dir for %d", n);
  if (o.atlas.max_atlases && !o.atlas.texel_density)
    cli_usage_error(&c, "--max-atlases goes with --texel-density (without it the charts are scaled to fit one atlas)");
  if (o.out_dir && cli_make_dir(&c, o.out_dir)) return CLI_EXIT_FAIL;
  /* every input and output checked before anything is written */
  const cli_job job = {.plan = plan, .sides = plan_mtl, .run = run, .user = &o, .json = o.json};
  return cli_run_batch(&c, argv + optind, n, &job);
}
