/* envbake: environment maps from one layout to another (lib/env). */
#define _POSIX_C_SOURCE 200809L
#include "cli.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

static const char usage[] =
    "usage: envbake [options] INPUT... (-o OUTPUT | --out-dir DIR)\n"
    "Converts environment maps between layouts, seam-correct, filtered when smaller.\n"
    "Lat-long and cube follow OpenEXR's envmap conventions (+Y up, longitude 0\n"
    "toward +Z at the centre); face files follow OpenGL's (+X -X +Y -Y +Z -Z).\n"
    "\n"
    "  -o, --output FILE   the output, for one input; for --to faces a name with %s,\n"
    "                      which becomes px nx py ny pz nz (sky_%s.exr)\n"
    "      --out-dir DIR   write DIR/NAME_LAYOUT.EXT for every input (the layout\n"
    "                      --to gives or its default: NAME_cube.exr from a lat-long)\n"
    "  -t, --type EXT      output type with --out-dir: exr (default), hdr, png\n"
    "      --to LAYOUT     latlong, cube (OpenEXR's: six faces stacked), faces, strip,\n"
    "                      hcross (cross), vcross, sphere (GL sphere map), octahedral;\n"
    "                      default: cube for a lat-long input, else latlong\n"
    "      --from LAYOUT   the input's layout (default: by its shape; a square picture\n"
    "                      needs it: sphere or octahedral); an input with %s is\n"
    "                      six face files\n"
    "      --size N        the output's face size (cube layouts), height (lat-long) or\n"
    "                      side (sphere, octahedral); default: the input's resolution\n"
    "                      (a W x H lat-long gives W/4 faces, and back)\n"
    "      --sh FILE       the irradiance's 9 spherical-harmonic coefficients as JSON\n"
    "      --irradiance FILE  the diffuse irradiance over pi (32^2 faces, from the\n"
    "                      SH) in the output's layout: E / pi, what a white diffuse\n"
    "                      surface sends back (a constant sky L gives L), as\n"
    "                      engines' irradiance maps hold it (cmgen, Unreal)\n"
    "      --specular LOBE glossy prefiltered levels, ggx or phong, one file per level:\n"
    "                      OUTPUT holds %d (sky_ggx_%d.exr), level 0 the mirror\n"
    "      --levels K      with --specular: K levels (default: down to 1 x 1)\n"
    "      --preset NAME   the lat-long's orientation, input and output: openexr\n"
    "                      (default: +Z at the centre, +X a quarter to the left),\n"
    "                      opengl and filament (cmgen's faces) the same, cmft (+X a\n"
    "                      quarter to the right), threejs (+X at the centre; also +x)\n"
    "      --yaw DEG       turn the output about +Y (+Z toward +X)\n"
    "      --face-xform A,B,C,D,E,F  per output face (+X -X +Y -Y +Z -Z): quarter\n"
    "                      turns clockwise 0-3, plus 4 to mirror left to right\n"
    "      --preview FILE  a PNG to look at: the cross and the sphere map (and the\n"
    "                      prefiltered levels), tone-mapped x / (1 + x), sRGB\n"
    "      --json          one JSON object a line per input\n"
    "Outputs: .exr (float or half as the input; the envmap attribute for latlong\n"
    "and cube), .hdr (Radiance), .png (8-bit sRGB, clamped to [0, 1]: LDR maps).\n";

static const char *const face_names[6] = {"px", "nx", "py", "ny", "pz", "nz"};

/* path with %s replaced by s (malloc'd). */
static char *with_face(const char *pattern, const char *s) {
  const char *at = strstr(pattern, "%s");
  const size_t n = strlen(pattern) + strlen(s) + 1;
  char *p = malloc(n);
  if (p) snprintf(p, n, "%.*s%s%s", (int)(at - pattern), pattern, s, at + 2);
  return p;
}

typedef struct opts {
  const char *output, *out_dir, *type, *sh, *irradiance;
  int to, from; /* -1: by default / by shape */
  int32_t size, levels;
  int specular; /* -1: none, else a tk_env_lobe */
  int json;
  const char *preview;
  tk_env_convert_opts orient; /* from_preset, to_preset, yaw, face_xform */
} opts;

/* pattern with %d replaced by k (malloc'd) */
static char *with_level(const char *pattern, int k) {
  const char *at = strstr(pattern, "%d");
  const size_t n = strlen(pattern) + 16;
  char *p = malloc(n);
  if (p) snprintf(p, n, "%.*s%d%s", (int)(at - pattern), pattern, k, at + 2);
  return p;
}

static int has_ext(const char *path, const char *ext) {
  const char *dot = strrchr(path, '.');
  return dot && !strcasecmp(dot + 1, ext);
}

/* One picture to path: a PNG as 8-bit sRGB (clamped to [0, 1]), an EXR
 * with the envmap attribute of its layout (latlong, cube), else as is. */
static int write_picture(cli *c, const tk_image *img, tk_env_layout layout, const char *path, tk_format fmt) {
  tk_write_opts wo;
  tk_write_opts_init(&wo);
  wo.format = fmt;
  wo.envmap = layout == TK_ENV_LATLONG ? 1 : layout == TK_ENV_CUBE ? 2 : 0;
  if (!has_ext(path, "png")) return tk_image_write(&c->ctx, path, img, &wo) != TK_OK;
  tk_image u8;
  tk_image lin = *img;
  if (lin.colorspace == TK_COLOR_UNKNOWN || lin.colorspace == TK_COLOR_DATA) lin.colorspace = TK_COLOR_LINEAR;
  if (tk_image_convert_new(&c->ctx, &lin, TK_FORMAT_U8, lin.channels, TK_COLOR_SRGB, lin.alpha, &u8)) return 1;
  const int rc = tk_image_write(&c->ctx, path, &u8, NULL) != TK_OK;
  tk_image_free(&c->ctx, &u8);
  return rc;
}

/* Writes env to path (%s: faces): converted to `to` and oriented as *co
 * (its presets, yaw and face turns), or as it is when co is NULL and it is
 * in `to` already. */
static int write_env(cli *c, const tk_env *env, tk_env_layout to, const tk_env_convert_opts *co, const char *path,
                     tk_format fmt) {
  tk_env conv = {0}, *w = (tk_env *)env;
  int rc = 0;
  if (co || env->layout != to) {
    if (tk_env_convert(&c->ctx, env, to, co, &conv)) return 1;
    w = &conv;
  }
  for (int f = 0; f < (to == TK_ENV_FACES ? 6 : 1) && !rc; f++) {
    char *p = to == TK_ENV_FACES ? with_face(path, face_names[f]) : strdup(path);
    if (!p || write_picture(c, &w->faces[f], to, p, fmt)) rc = 1;
    free(p);
  }
  tk_env_free(&c->ctx, &conv);
  return rc;
}

/* The cross (faces of 64^2) and the sphere map (192^2) of env side by side
 * and, below them, the crosses of up to four prefiltered levels (32^2
 * faces), tone-mapped x / (1 + x), as an sRGB PNG. */
static int write_preview(cli *c, const tk_env *env, const tk_env_convert_opts *orient, const tk_mip_chain *levels,
                         const char *path) {
  const int32_t n = 64, ln = 32, nl = levels && levels[0].num_levels ? (levels[0].num_levels < 4 ? levels[0].num_levels : 4) : 0;
  const int32_t w = 4 * n + 3 * n, h = 3 * n + (nl ? 3 * ln : 0);
  tk_image sheet;
  if (tk_image_alloc(&c->ctx, w > nl * 4 * ln ? w : nl * 4 * ln, h, 3, TK_FORMAT_F32, &sheet)) return 1;
  sheet.colorspace = TK_COLOR_LINEAR, sheet.alpha = TK_ALPHA_NONE;
  int rc = 0;
  for (int k = -2; k < nl && !rc; k++) { /* -2 the cross, -1 the sphere, then the levels */
    tk_env_convert_opts co = *orient; /* turned as the output, faces not */
    memset(co.face_xform, 0, sizeof co.face_xform);
    co.face_size = k == -2 ? n : k == -1 ? 3 * n : ln;
    tk_env lv = {TK_ENV_FACES, {{0}}}, pic;
    const tk_env *from = env;
    if (k >= 0) {
      for (int f = 0; f < 6; f++) lv.faces[f] = levels[f].levels[k];
      from = &lv;
    }
    if (tk_env_convert(&c->ctx, from, k == -1 ? TK_ENV_SPHERE : TK_ENV_HCROSS, &co, &pic)) {
      rc = 1;
      break;
    }
    const int32_t x0 = k == -2 ? 0 : k == -1 ? 4 * n : k * 4 * ln, y0 = k < 0 ? 0 : 3 * n;
    const tk_image *p = &pic.faces[0];
    for (int32_t j = 0; j < p->height; j++)
      for (int32_t i = 0; i < p->width; i++) {
        const float *s = (const float *)tk_image_row(p, j) + (size_t)i * p->channels;
        float *d = (float *)tk_image_row(&sheet, y0 + j) + (size_t)(x0 + i) * 3;
        for (int ch = 0; ch < 3; ch++) {
          const float v = s[p->channels < 3 ? 0 : ch];
          d[ch] = v > 0 ? v / (1 + v) : 0; /* NaN and negatives: black */
        }
      }
    tk_env_free(&c->ctx, &pic);
  }
  if (!rc) rc = write_picture(c, &sheet, TK_ENV_LATLONG, path, TK_FORMAT_NONE);
  tk_image_free(&c->ctx, &sheet);
  return rc;
}

static int parse_layout(cli *c, const char *opt, const char *arg) {
  tk_env_layout l;
  if (tk_env_layout_parse(arg, &l))
    cli_usage_error(c, "%s wants latlong, cube, faces, strip, hcross, vcross, sphere or octahedral, not '%s'", opt,
                    arg);
  return (int)l;
}




/* The output's layout: --to's, or by default a cube from a lat-long and a
 * lat-long from the others (from: the input's layout, -1 unknown). */
static tk_env_layout output_layout(const opts *o, int from) {
  return (tk_env_layout)(o->to >= 0 ? o->to : from == TK_ENV_LATLONG ? TK_ENV_CUBE : TK_ENV_LATLONG);
}

/* The input's layout: faces with %s, --from's, else by its shape (read
 * from img, or from the file's header when img is NULL); -1 when unknown. */
static int input_layout(cli *c, const opts *o, const char *in, const tk_image *img) {
  if (strstr(in, "%s")) return TK_ENV_FACES;
  if (o->from >= 0) return o->from;
  if (img) return cli_env_layout_by_shape(img);
  tk_image info;
  tk_ctx quiet = c->ctx;
  quiet.log = tk_log_discard; /* a bad header is reported when the input is read */
  return tk_image_read_info(&quiet, in, &info) ? -1 : cli_env_layout_by_shape(&info);
}

/* The plan of one input (six with %s): its outputs (six faces, the levels,
 * --sh, --irradiance) checked with the others'. */
static int plan(cli *c, cli_batch *b, const char *in, char **out, void *user) {
  const opts *o = user;
  for (int f = 0; f < (strstr(in, "%s") ? 6 : 1); f++) {
    char *p = strstr(in, "%s") ? with_face(in, face_names[f]) : NULL;
    const int bad = cli_batch_input(c, b, p ? p : in);
    free(p);
    if (bad) return CLI_PLAN_SKIP;
  }
  if (o->output) {
    *out = strdup(o->output);
  } else {
    char suffix[64];
    const tk_env_layout to = output_layout(o, input_layout(c, o, in, NULL));
    snprintf(suffix, sizeof suffix, "_%s%s.%s", tk_env_layout_name(to), to == TK_ENV_FACES ? "_%s" : "",
             o->type ? o->type : "exr");
    char *base = strstr(in, "%s") ? with_face(in, "") : strdup(in); /* NAME without its face pattern */
    *out = base ? cli_out_path(o->out_dir, base, suffix) : NULL;
    free(base);
  }
  if (!*out) return CLI_PLAN_REFUSE;
  for (int k = 0; k < (o->specular >= 0 ? 16 : 1); k++) {
    char *lv = o->specular >= 0 ? with_level(*out, k) : strdup(*out);
    int refused = !lv;
    for (int f = 0; lv && f < (strstr(lv, "%s") ? 6 : 1) && !refused; f++) {
      char *p = strstr(lv, "%s") ? with_face(lv, face_names[f]) : NULL;
      refused = cli_batch_output(b, p ? p : lv, in);
      free(p);
    }
    free(lv);
    if (refused) return CLI_PLAN_REFUSE;
  }
  for (int f = 0; o->irradiance && f < (strstr(o->irradiance, "%s") ? 6 : 1); f++) { /* six faces with %s */
    char *p = strstr(o->irradiance, "%s") ? with_face(o->irradiance, face_names[f]) : NULL;
    const int refused = cli_batch_output(b, p ? p : o->irradiance, in);
    free(p);
    if (refused) return CLI_PLAN_REFUSE;
  }
  return cli_batch_output(b, o->sh, in) || cli_batch_output(b, o->preview, in)
             ? CLI_PLAN_REFUSE
             : CLI_PLAN_OK;
}

static int run(cli *c, const char *in, const char *out, void *user) {
  const opts *o = user;
  const double t0 = cli_now();
  tk_env src = {TK_ENV_LATLONG, {{0}}}, dst = {TK_ENV_LATLONG, {{0}}};
  const int six = strstr(in, "%s") != NULL;
  int rc = 0;
  cli_phase(c, "reading");
  for (int f = 0; f < (six ? 6 : 1) && !rc; f++) {
    char *path = six ? with_face(in, face_names[f]) : strdup(in);
    if (!path || tk_image_read(&c->ctx, path, &src.faces[f])) rc = 1;
    free(path);
  }
  if (!rc) {
    const int from = input_layout(c, o, in, &src.faces[0]);
    if (from < 0) {
      cli_error(c, in, "a %dx%d picture is no layout envbake knows by its shape: say --from (a square one is "
                       "sphere or octahedral)", (int)src.faces[0].width, (int)src.faces[0].height);
      rc = 1;
    }
    src.layout = (tk_env_layout)(from < 0 ? 0 : from);
  }
  const tk_env_layout to = output_layout(o, src.layout);
  if (!rc && to == TK_ENV_FACES && !strstr(out, "%s")) {
    cli_error(c, out, "six face files need a name with %%s (sky_%%s.exr)");
    rc = 1;
  }
  tk_env_convert_opts co = o->orient;
  co.face_size = o->size;
  cli_phase(c, "converting");
  if (!rc && tk_env_convert(&c->ctx, &src, to, &co, &dst)) rc = 1;
  cli_phase(c, "writing");
  const tk_format in_fmt = src.faces[0].format;
  const tk_format fmt = in_fmt == TK_FORMAT_F32 || in_fmt == TK_FORMAT_F16 ? in_fmt : TK_FORMAT_NONE;
  tk_mip_chain ch[6]; /* --specular's levels */
  memset(ch, 0, sizeof ch);
  if (!rc && o->specular < 0 && write_env(c, &dst, to, NULL, out, fmt)) rc = 1; /* oriented already */
  if (!rc && o->specular >= 0) { /* the prefiltered levels, a file each */
    tk_env_prefilter_opts po;
    tk_env_prefilter_opts_init(&po);
    po.lobe = (tk_env_lobe)o->specular;
    po.levels = o->levels;
    po.face_size = o->size;
    cli_phase(c, "prefiltering");
    if (tk_env_prefilter(&c->ctx, &src, &po, ch)) rc = 1;
    for (int k = 0; !rc && k < ch[0].num_levels; k++) {
      tk_env level = {TK_ENV_FACES, {ch[0].levels[k], ch[1].levels[k], ch[2].levels[k], ch[3].levels[k],
                                     ch[4].levels[k], ch[5].levels[k]}};
      char *p = with_level(out, k);
      if (!p || write_env(c, &level, to, &o->orient, p, TK_FORMAT_NONE)) rc = 1;
      free(p);
    }
  }
  if (!rc && o->preview) {
    cli_phase(c, "preview");
    rc = write_preview(c, &src, &o->orient, o->specular >= 0 ? ch : NULL, o->preview);
  }
  for (int f = 0; f < 6; f++) tk_mip_chain_free(&c->ctx, &ch[f]);
  if (!rc && (o->sh || o->irradiance)) {
    tk_env_sh sh;
    if (tk_env_sh_project(&c->ctx, &src, &sh)) rc = 1;
    if (!rc && o->sh) {
      char text[4096];
      size_t len;
      if (tk_env_sh_json(&sh, text, sizeof text, &len)) {
        cli_error(c, o->sh, "the coefficients do not fit in %zu bytes", sizeof text);
        rc = 1;
      } else if (tk_file_write(&c->ctx, o->sh, text, len)) {
        rc = 1;
      }
    }
    if (!rc && o->irradiance) {
      tk_env irr;
      tk_env_irradiance_opts io;
      tk_env_irradiance_opts_init(&io);
      io.radiance = 1; /* E / pi, as engines' irradiance maps (usage) */
      if (tk_env_irradiance(&c->ctx, &src, &io, &irr) ||
          write_env(c, &irr, to, &o->orient, o->irradiance, TK_FORMAT_NONE))
        rc = 1;
      tk_env_free(&c->ctx, &irr);
    }
  }
  if (!rc && (o->json || !c->quiet)) {
    cli_out_begin(c);
    const tk_image *p = &dst.faces[0];
    if (o->json) {
      printf("{\"input\":");
      cli_json_str(in);
      printf(",\"output\":");
      cli_json_str(out);
      printf(",\"from\":\"%s\",\"to\":\"%s\",\"width\":%d,\"height\":%d,\"seconds\":%.3f}\n",
             tk_env_layout_name(src.layout), tk_env_layout_name(to), p->width, p->height, cli_now() - t0);
    } else {
      printf("%s: %s -> %s %s (%dx%d%s)\n", in, tk_env_layout_name(src.layout), tk_env_layout_name(to), out,
             p->width, p->height, to == TK_ENV_FACES ? " each" : "");
    }
    cli_out_end(c);
  }
  for (int f = 0; f < 6; f++) tk_image_free(&c->ctx, &src.faces[f]);
  tk_env_free(&c->ctx, &dst);
  return rc;
}

int main(int argc, char **argv) {
  cli c;
  cli_passive_threads(argv);
  cli_init(&c, "envbake", usage);
  argv[0] = (char *)c.prog; /* getopt's messages name the tool, not its path */
  opts o = {.to = -1, .from = -1, .specular = -1};
  tk_env_convert_opts_init(&o.orient);
  enum { O_OUT_DIR = 256, O_TO, O_FROM, O_SIZE, O_JSON, O_SH, O_IRR, O_SPEC, O_LEVELS, O_PRESET, O_YAW, O_XFORM,
         O_PREVIEW };
  static const struct option longopts[] = {
      CLI_LONG_OPTS,
      {"output", required_argument, 0, 'o'}, {"out-dir", required_argument, 0, O_OUT_DIR},
      {"type", required_argument, 0, 't'},   {"to", required_argument, 0, O_TO},
      {"from", required_argument, 0, O_FROM}, {"size", required_argument, 0, O_SIZE},
      {"json", no_argument, 0, O_JSON},      {"sh", required_argument, 0, O_SH},
      {"irradiance", required_argument, 0, O_IRR}, {"specular", required_argument, 0, O_SPEC},
      {"levels", required_argument, 0, O_LEVELS}, {"preset", required_argument, 0, O_PRESET},
      {"yaw", required_argument, 0, O_YAW},       {"face-xform", required_argument, 0, O_XFORM},
      {"preview", required_argument, 0, O_PREVIEW}, {0, 0, 0, 0}};
  int opt;
  while ((opt = getopt_long(argc, argv, CLI_SHORT_OPTS "o:t:", longopts, NULL)) != -1) {
    if (cli_common(&c, opt, optarg)) continue;
    switch (opt) {
    case 'o': o.output = cli_path(&c, "-o", optarg); break;
    case O_OUT_DIR: o.out_dir = cli_path(&c, "--out-dir", optarg); break;
    case 't': o.type = optarg[0] == '.' ? optarg + 1 : optarg; break;
    case O_TO: o.to = parse_layout(&c, "--to", optarg); break;
    case O_FROM: o.from = parse_layout(&c, "--from", optarg); break;
    case O_SIZE: o.size = (int32_t)cli_int(&c, "--size", optarg, 1, 32768); break;
    case O_JSON: o.json = 1; break;
    case O_SH: o.sh = optarg; break;
    case O_IRR: o.irradiance = optarg; break;
    case O_SPEC: {
      tk_env_lobe l;
      if (tk_env_lobe_parse(optarg, &l)) cli_usage_error(&c, "--specular wants ggx or phong, not '%s'", optarg);
      o.specular = (int)l;
      break;
    }
    case O_LEVELS: o.levels = (int32_t)cli_int(&c, "--levels", optarg, 1, 16); break;
    case O_PRESET: {
      tk_env_preset p;
      if (tk_env_preset_parse(optarg, &p))
        cli_usage_error(&c, "--preset wants openexr, opengl, filament, cmft or threejs, not '%s'", optarg);
      o.orient.from_preset = o.orient.to_preset = p;
      break;
    }
    case O_YAW: {
      char *end;
      o.orient.yaw = strtod(optarg, &end);
      if (end == optarg || *end || !isfinite(o.orient.yaw)) cli_usage_error(&c, "--yaw wants degrees, not '%s'", optarg);
      break;
    }
    case O_XFORM: {
      for (int f = 0; f < 6; f++) {
        const char *q = optarg + 2 * f;
        if (q[0] < '0' || q[0] > '7' || q[1] != (f < 5 ? ',' : 0))
          cli_usage_error(&c, "--face-xform wants six numbers 0-7 separated by commas, not '%s'", optarg);
        o.orient.face_xform[f] = (uint8_t)(q[0] - '0');
      }
      break;
    }
    case O_PREVIEW: o.preview = optarg; break;
    }
  }
  cli_ready(&c);
  const int n = argc - optind;
  if (n < 1) cli_usage_error(&c, "no input");
  if (!o.output == !o.out_dir) cli_usage_error(&c, "give either -o OUTPUT or --out-dir DIR");
  if (o.output && n > 1) cli_usage_error(&c, "-o takes one input; use --out-dir for %d", n);
  if (o.from == TK_ENV_FACES) cli_usage_error(&c, "six face files are one input with %%s in its name (sky_%%s.exr)");
  if (o.specular >= 0 && !(o.output && strstr(o.output, "%d")))
    cli_usage_error(&c, "--specular writes a file a level: give -o with %%d in its name (sky_ggx_%%d.exr)");
  if (o.irradiance && !strstr(o.irradiance, "%s") != (o.to != TK_ENV_FACES))
    cli_usage_error(&c, o.to == TK_ENV_FACES ? "--irradiance with --to faces writes six files: give %%s in its name"
                                             : "--irradiance: %%s in its name is for --to faces");
  if ((o.sh || o.irradiance || o.preview) && n > 1) cli_usage_error(&c, "--sh, --irradiance and --preview take one input");
  if (o.out_dir && cli_make_dir(&c, o.out_dir)) return CLI_EXIT_FAIL;
  const cli_job job = {.plan = plan, .run = run, .user = &o, .json = o.json};
  return cli_run_batch(&c, argv + optind, n, &job);
}
