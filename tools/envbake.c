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
    "      --out-dir DIR   write DIR/NAME_LAYOUT.EXT for every input\n"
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
    "      --irradiance FILE  the diffuse irradiance (32^2 faces, from the SH) in the\n"
    "                      output's layout\n"
    "      --specular LOBE glossy prefiltered levels, ggx or phong, one file per level:\n"
    "                      OUTPUT holds %d (sky_ggx_%d.exr), level 0 the mirror\n"
    "      --levels K      with --specular: K levels (default: down to 1 x 1)\n"
    "      --json          one JSON object a line per input\n";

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
} opts;

/* pattern with %d replaced by k (malloc'd) */
static char *with_level(const char *pattern, int k) {
  const char *at = strstr(pattern, "%d");
  const size_t n = strlen(pattern) + 16;
  char *p = malloc(n);
  if (p) snprintf(p, n, "%.*s%d%s", (int)(at - pattern), pattern, k, at + 2);
  return p;
}

/* Writes env (converted to `to` unless it is already) to path (%s: faces). */
static int write_env(cli *c, const tk_env *env, tk_env_layout to, const char *path, tk_format fmt) {
  tk_env conv = {0}, *w = (tk_env *)env;
  int rc = 0;
  if (env->layout != to) {
    if (tk_env_convert(&c->ctx, env, to, NULL, &conv)) return 1;
    w = &conv;
  }
  for (int f = 0; f < (to == TK_ENV_FACES ? 6 : 1) && !rc; f++) {
    char *p = to == TK_ENV_FACES ? with_face(path, face_names[f]) : strdup(path);
    tk_write_opts wo;
    tk_write_opts_init(&wo);
    wo.format = fmt;
    if (!p || tk_image_write(&c->ctx, p, &w->faces[f], &wo)) rc = 1;
    free(p);
  }
  tk_env_free(&c->ctx, &conv);
  return rc;
}

static int parse_layout(cli *c, const char *opt, const char *arg) {
  tk_env_layout l;
  if (tk_env_layout_parse(arg, &l))
    cli_usage_error(c, "%s wants latlong, cube, faces, strip, hcross, vcross, sphere or octahedral, not '%s'", opt,
                    arg);
  return (int)l;
}

/* The layout a picture's shape says, or -1. */
static int layout_by_shape(const tk_image *p) {
  const int64_t w = p->width, h = p->height;
  if (w == 2 * h) return TK_ENV_LATLONG;
  if (h == 6 * w) return TK_ENV_CUBE;
  if (w == 6 * h) return TK_ENV_STRIP;
  if (3 * w == 4 * h) return TK_ENV_HCROSS;
  if (4 * w == 3 * h) return TK_ENV_VCROSS;
  return -1;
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
    snprintf(suffix, sizeof suffix, "_%s%s.%s", o->to >= 0 ? tk_env_layout_name((tk_env_layout)o->to) : "env",
             o->to == TK_ENV_FACES ? "_%s" : "", o->type ? o->type : "exr");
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
  return cli_batch_output(b, o->sh, in) || cli_batch_output(b, o->irradiance, in) ? CLI_PLAN_REFUSE : CLI_PLAN_OK;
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
    int from = six ? TK_ENV_FACES : o->from >= 0 ? o->from : layout_by_shape(&src.faces[0]);
    if (from < 0) {
      cli_error(c, in, "a %dx%d picture is no layout envbake knows by its shape: say --from (a square one is "
                       "sphere or octahedral)", (int)src.faces[0].width, (int)src.faces[0].height);
      rc = 1;
    }
    src.layout = (tk_env_layout)(from < 0 ? 0 : from);
  }
  const tk_env_layout to = (tk_env_layout)(o->to >= 0 ? o->to : src.layout == TK_ENV_LATLONG ? TK_ENV_CUBE : TK_ENV_LATLONG);
  if (!rc && to == TK_ENV_FACES && !strstr(out, "%s")) {
    cli_error(c, out, "six face files need a name with %%s (sky_%%s.exr)");
    rc = 1;
  }
  tk_env_convert_opts co;
  tk_env_convert_opts_init(&co);
  co.face_size = o->size;
  cli_phase(c, "converting");
  if (!rc && tk_env_convert(&c->ctx, &src, to, &co, &dst)) rc = 1;
  cli_phase(c, "writing");
  const tk_format in_fmt = src.faces[0].format;
  const tk_format fmt = in_fmt == TK_FORMAT_F32 || in_fmt == TK_FORMAT_F16 ? in_fmt : TK_FORMAT_NONE;
  if (!rc && o->specular < 0 && write_env(c, &dst, to, out, fmt)) rc = 1;
  if (!rc && o->specular >= 0) { /* the prefiltered levels, a file each */
    tk_env_prefilter_opts po;
    tk_env_prefilter_opts_init(&po);
    po.lobe = (tk_env_lobe)o->specular;
    po.levels = o->levels;
    po.face_size = o->size;
    tk_mip_chain ch[6];
    memset(ch, 0, sizeof ch);
    cli_phase(c, "prefiltering");
    if (tk_env_prefilter(&c->ctx, &src, &po, ch)) rc = 1;
    for (int k = 0; !rc && k < ch[0].num_levels; k++) {
      tk_env level = {TK_ENV_FACES, {ch[0].levels[k], ch[1].levels[k], ch[2].levels[k], ch[3].levels[k],
                                     ch[4].levels[k], ch[5].levels[k]}};
      char *p = with_level(out, k);
      if (!p || write_env(c, &level, to, p, TK_FORMAT_NONE)) rc = 1;
      free(p);
    }
    for (int f = 0; f < 6; f++) tk_mip_chain_free(&c->ctx, &ch[f]);
  }
  if (!rc && (o->sh || o->irradiance)) {
    tk_env_sh sh;
    if (tk_env_sh_project(&c->ctx, &src, &sh)) rc = 1;
    if (!rc && o->sh) {
      char text[4096];
      size_t len;
      FILE *fj = NULL;
      if (tk_env_sh_json(&sh, text, sizeof text, &len) || !(fj = fopen(o->sh, "w")) || fwrite(text, 1, len, fj) != len) {
        cli_error(c, o->sh, "cannot write the coefficients");
        rc = 1;
      }
      if (fj && fclose(fj)) rc = 1;
    }
    if (!rc && o->irradiance) {
      tk_env irr;
      if (tk_env_irradiance(&c->ctx, &src, NULL, &irr) || write_env(c, &irr, to, o->irradiance, TK_FORMAT_NONE)) rc = 1;
      tk_env_free(&c->ctx, &irr);
    }
  }
  if (!rc && !c->quiet) {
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
  enum { O_OUT_DIR = 256, O_TO, O_FROM, O_SIZE, O_JSON, O_SH, O_IRR, O_SPEC, O_LEVELS };
  static const struct option longopts[] = {
      CLI_LONG_OPTS,
      {"output", required_argument, 0, 'o'}, {"out-dir", required_argument, 0, O_OUT_DIR},
      {"type", required_argument, 0, 't'},   {"to", required_argument, 0, O_TO},
      {"from", required_argument, 0, O_FROM}, {"size", required_argument, 0, O_SIZE},
      {"json", no_argument, 0, O_JSON},      {"sh", required_argument, 0, O_SH},
      {"irradiance", required_argument, 0, O_IRR}, {"specular", required_argument, 0, O_SPEC},
      {"levels", required_argument, 0, O_LEVELS}, {0, 0, 0, 0}};
  int opt;
  while ((opt = getopt_long(argc, argv, CLI_SHORT_OPTS "o:t:", longopts, NULL)) != -1) {
    if (cli_common(&c, opt, optarg)) continue;
    switch (opt) {
    case 'o': o.output = optarg; break;
    case O_OUT_DIR: o.out_dir = optarg; break;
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
  if ((o.sh || o.irradiance) && n > 1) cli_usage_error(&c, "--sh and --irradiance take one input");
  if (o.out_dir && cli_make_dir(&c, o.out_dir)) return CLI_EXIT_FAIL;
  const cli_job job = {.plan = plan, .run = run, .user = &o};
  return cli_run_batch(&c, argv + optind, n, &job);
}
