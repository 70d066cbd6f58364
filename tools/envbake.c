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
    "      --json          one JSON object a line per input\n";

static const char *const face_names[6] = {"px", "nx", "py", "ny", "pz", "nz"};

typedef struct opts {
  const char *output, *out_dir, *type;
  int to, from; /* -1: by default / by shape */
  int32_t size;
  int json;
} opts;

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

/* path with %s replaced by s (malloc'd). */
static char *with_face(const char *pattern, const char *s) {
  const char *at = strstr(pattern, "%s");
  const size_t n = strlen(pattern) + strlen(s) + 1;
  char *p = malloc(n);
  if (p) snprintf(p, n, "%.*s%s%s", (int)(at - pattern), pattern, s, at + 2);
  return p;
}

static void json_str(const char *s) {
  putchar('"');
  for (; *s; s++) {
    const unsigned char ch = (unsigned char)*s;
    if (ch == '"' || ch == '\\') printf("\\%c", ch);
    else if (ch < 0x20) printf("\\u%04x", ch);
    else putchar(ch);
  }
  putchar('"');
}

static int run(cli *c, const opts *o, const char *in, const char *out) {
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
  for (int f = 0; f < (to == TK_ENV_FACES ? 6 : 1) && !rc; f++) {
    char *path = to == TK_ENV_FACES ? with_face(out, face_names[f]) : strdup(out);
    tk_write_opts wo;
    tk_write_opts_init(&wo);
    const tk_format in_fmt = src.faces[0].format;
    wo.format = in_fmt == TK_FORMAT_F32 || in_fmt == TK_FORMAT_F16 ? in_fmt : TK_FORMAT_NONE;
    if (!path || tk_image_write(&c->ctx, path, &dst.faces[f], &wo)) rc = 1;
    free(path);
  }
  if (!rc && !c->quiet) {
    const tk_image *p = &dst.faces[0];
    if (o->json) {
      printf("{\"input\":");
      json_str(in);
      printf(",\"output\":");
      json_str(out);
      printf(",\"from\":\"%s\",\"to\":\"%s\",\"width\":%d,\"height\":%d,\"seconds\":%.3f}\n",
             tk_env_layout_name(src.layout), tk_env_layout_name(to), p->width, p->height, cli_now() - t0);
    } else {
      printf("%s: %s -> %s %s (%dx%d%s)\n", in, tk_env_layout_name(src.layout), tk_env_layout_name(to), out,
             p->width, p->height, to == TK_ENV_FACES ? " each" : "");
    }
  }
  for (int f = 0; f < 6; f++) tk_image_free(&c->ctx, &src.faces[f]);
  tk_env_free(&c->ctx, &dst);
  return rc;
}

int main(int argc, char **argv) {
  cli c;
  cli_passive_threads(argv);
  cli_init(&c, "envbake", usage);
  opts o = {.to = -1, .from = -1};
  enum { O_OUT_DIR = 256, O_TO, O_FROM, O_SIZE, O_JSON };
  static const struct option longopts[] = {
      CLI_LONG_OPTS,
      {"output", required_argument, 0, 'o'}, {"out-dir", required_argument, 0, O_OUT_DIR},
      {"type", required_argument, 0, 't'},   {"to", required_argument, 0, O_TO},
      {"from", required_argument, 0, O_FROM}, {"size", required_argument, 0, O_SIZE},
      {"json", no_argument, 0, O_JSON},      {0, 0, 0, 0}};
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
    }
  }
  cli_ready(&c);
  const int n = argc - optind;
  if (n < 1) cli_usage_error(&c, "no input");
  if (!o.output == !o.out_dir) cli_usage_error(&c, "give either -o OUTPUT or --out-dir DIR");
  if (o.output && n > 1) cli_usage_error(&c, "-o takes one input; use --out-dir for %d", n);
  if (o.from == TK_ENV_FACES) cli_usage_error(&c, "six face files are one input with %%s in its name (sky_%%s.exr)");
  if (o.out_dir && cli_make_dir(&c, o.out_dir)) return CLI_EXIT_FAIL;
  int failed = 0;
  for (int i = 0; i < n; i++) {
    const char *in = argv[optind + i];
    char *out;
    if (o.output) {
      out = strdup(o.output);
    } else {
      char suffix[64];
      const int to = o.to >= 0 ? o.to : -1;
      snprintf(suffix, sizeof suffix, "_%s%s.%s", to >= 0 ? tk_env_layout_name((tk_env_layout)to) : "env",
               to == TK_ENV_FACES ? "_%s" : "", o.type ? o.type : "exr");
      /* NAME from the input without its face pattern */
      char *base = strstr(in, "%s") ? with_face(in, "") : strdup(in);
      out = base ? cli_out_path(o.out_dir, base, suffix) : NULL;
      free(base);
    }
    if (!out) return CLI_EXIT_FAIL;
    cli_task(&c, in, i + 1, n);
    failed += run(&c, &o, in, out);
    cli_done(&c);
    free(out);
  }
  if (failed && n > 1) cli_error(&c, NULL, "%d of %d inputs failed", failed, n);
  return failed ? CLI_EXIT_FAIL : CLI_EXIT_OK;
}
