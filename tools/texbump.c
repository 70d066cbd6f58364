/* texbump: height maps to normal maps and slope maps, and normal maps back
 * to height (lib/bump). */
#define _POSIX_C_SOURCE 200809L
#include "cli.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

static const char usage[] =
    "usage: texbump [options] INPUT... (-o OUTPUT | --out-dir DIR)\n"
    "Makes tangent-space normal maps (default) or slope maps from height maps, or\n"
    "height maps from normal maps (--to height), as 8/16-bit PNG or float EXR.\n"
    "\n"
    "  -o, --output FILE     the output, for one input; its extension picks the format\n"
    "      --out-dir DIR     write DIR/NAME_normal.png (NAME_slopes.exr, NAME_height.exr)\n"
    "  -t, --type EXT        output type with --out-dir: png, exr, tif (default: png for\n"
    "                        normals, exr for slopes and heights)\n"
    "      --to WHAT         normal (default), slopes (dh/du, dh/dv: signed, EXR),\n"
    "                        height (from a normal map: least-squares integration)\n"
    "      --filter F        derivative: fourth-order (default, 5 taps), central, sobel, scharr\n"
    "      --wrap W          borders: clamp (default), repeat (tiling maps), mirror;\n"
    "                        --wrap-s / --wrap-t per axis\n"
    "      --height-range H  world units from height value 0 to 1 (default 1)\n"
    "      --world-width W   world units across the map (default: its width in texels,\n"
    "                        so a height of 1 is one texel tall)\n"
    "      --strength S      the same as --height-range S\n"
    "      --channel C       where the height is: r, g, b, a, luminance (default: the grey\n"
    "                        channel, or the luminance of RGB)\n"
    "      --invert          height = 1 - value\n"
    "      --flip-y          -Y (DirectX) normals instead of +Y (OpenGL)\n"
    "      --encoding E      normals: rgb (n * 0.5 + 0.5; default for PNG), xy (two\n"
    "                        channels, z rebuilt), signed (float; default for EXR)\n"
    "      --format F        storage: u8, u16, f16, f32 (default: u16 for 16-bit or float\n"
    "                        input, else u8; f32 for EXR)\n"
    "      --preview FILE    a PNG of the result lit from a grazing light\n"
    "      --json            one JSON object a line per input\n";

typedef enum { TO_NORMAL, TO_SLOPES, TO_HEIGHT } target;

typedef struct opts {
  const char *output, *out_dir, *type, *preview;
  target to;
  tk_bump_opts bump;
  int encoding; /* -1: by the output's type */
  tk_format format;
  int json;
} opts;

static const char *const to_names[] = {"normal", "slopes", "height"};

static int ext_is(const char *path, const char *ext) {
  const char *dot = strrchr(path, '.');
  return dot && !strcasecmp(dot + 1, ext);
}

static int float_file(const char *path) { return ext_is(path, "exr") || ext_is(path, "hdr"); }

/* Grey shading of unit normals (float RGB) under a light from the upper
 * left, 25 degrees above the surface: what a person checks a map by. */
static int write_preview(cli *c, const tk_image *n, const char *path) {
  tk_image img;
  if (tk_image_alloc(&c->ctx, n->width, n->height, 1, TK_FORMAT_U8, &img)) return 1;
  img.colorspace = TK_COLOR_SRGB;
  const double el = 25 * 3.14159265358979 / 180, az = 135 * 3.14159265358979 / 180;
  const float l[3] = {(float)(cos(el) * cos(az)), (float)(cos(el) * sin(az)), (float)sin(el)};
  for (int32_t y = 0; y < n->height; y++) {
    const float *p = tk_image_row(n, y);
    uint8_t *q = tk_image_row(&img, y);
    for (int32_t x = 0; x < n->width; x++) {
      float d = p[3 * x] * l[0] + p[3 * x + 1] * l[1] + p[3 * x + 2] * l[2];
      d = 0.04f + 0.96f * (d > 0 ? d : 0); /* a little ambient */
      q[x] = (uint8_t)lrintf(255.0f * tk_linear_to_srgb(d));
    }
  }
  int rc = tk_image_write(&c->ctx, path, &img, NULL) != TK_OK;
  tk_image_free(&c->ctx, &img);
  return rc;
}

/* A normalized copy of heights for an 8/16-bit file: [lo, hi] to [0, 1]. */
static void normalize(tk_image *h, float *lo_out, float *hi_out) {
  float lo = INFINITY, hi = -INFINITY;
  for (int32_t y = 0; y < h->height; y++) {
    const float *r = tk_image_row(h, y);
    for (int32_t x = 0; x < h->width; x++) lo = fminf(lo, r[x]), hi = fmaxf(hi, r[x]);
  }
  const float s = hi > lo ? 1.0f / (hi - lo) : 0.0f;
  for (int32_t y = 0; y < h->height; y++) {
    float *r = tk_image_row(h, y);
    for (int32_t x = 0; x < h->width; x++) r[x] = (r[x] - lo) * s;
  }
  *lo_out = lo, *hi_out = hi;
}


/* The library's messages about one input, each starting with its name. */
typedef struct file_log {
  cli *c;
  const char *file;
} file_log;

static void log_with_file(void *user, tk_log_level level, const char *msg) {
  const file_log *f = user;
  const size_t n = strlen(f->file);
  if (!strncmp(msg, f->file, n) && msg[n] == ':') {
    f->c->ctx.log(f->c, level, msg);
    return;
  }
  char buf[1536];
  snprintf(buf, sizeof buf, "%s: %s", f->file, msg);
  f->c->ctx.log(f->c, level, buf);
}

/* The plan of one input: its output (and the preview) checked with the others'. */
static int plan(cli *c, cli_batch *b, const char *in, char **out, void *user) {
  const opts *o = user;
  if (cli_batch_input(c, b, in)) return CLI_PLAN_SKIP;
  char suffix[32];
  snprintf(suffix, sizeof suffix, "_%s.%s", to_names[o->to], o->type);
  *out = o->output ? strdup(o->output) : cli_out_path(o->out_dir, in, suffix);
  return !*out || cli_batch_output(b, *out, in) || cli_batch_output(b, o->preview, in) ? CLI_PLAN_REFUSE : CLI_PLAN_OK;
}

static int run(cli *c, const char *in, const char *out, void *user) {
  const opts *o = user;
  const double t0 = cli_now();
  file_log fl = {c, in};
  tk_ctx ctx = c->ctx; /* the stage's messages name the input */
  ctx.log = log_with_file;
  ctx.user = &fl;
  tk_image src, result = {0}, stored = {0}, shown = {0};
  cli_phase(c, "reading");
  if (tk_image_read(&c->ctx, in, &src)) return 1;
  const tk_format in_format = src.format;
  int rc = 0;
  float lo = 0, hi = 0;
  cli_phase(c, o->to == TO_HEIGHT ? "integrating" : "filtering");
  const int flt = float_file(out);
  const tk_normal_encoding e = o->encoding >= 0 ? (tk_normal_encoding)o->encoding : flt ? TK_NORMAL_SIGNED : TK_NORMAL_RGB;
  const tk_format f = o->format ? o->format : flt ? TK_FORMAT_F32 : in_format == TK_FORMAT_U8 ? TK_FORMAT_U8 : TK_FORMAT_U16;
  tk_status s = TK_OK;
  if (o->to == TO_NORMAL && e == TK_NORMAL_SIGNED && f < TK_FORMAT_F16) {
    cli_error(c, out, "signed normals need a float format (f16, f32): use --encoding rgb for 8/16-bit files");
    rc = 1;
  } else if (o->to == TO_NORMAL) {
    s = tk_bump_normal_map(&ctx, &src, &o->bump, e, f, &stored);
  } else {
    s = o->to == TO_SLOPES ? tk_bump_slopes(&ctx, &src, &o->bump, &result)
                           : tk_bump_integrate(&ctx, &src, &o->bump, &result);
  }
  if (s) rc = 1;
  if (!rc && o->to == TO_HEIGHT && !flt) {
    normalize(&result, &lo, &hi); /* an integer file holds [0, 1] */
    if (tk_image_convert_new(&c->ctx, &result, o->format ? o->format : TK_FORMAT_U16, 1, TK_COLOR_DATA,
                             TK_ALPHA_NONE, &stored))
      rc = 1;
  } else if (!rc && o->format && o->format != TK_FORMAT_F32) {
    if (tk_image_convert_new(&c->ctx, &result, o->format, result.channels, TK_COLOR_DATA, TK_ALPHA_NONE, &stored))
      rc = 1;
  }
  const tk_image *w = stored.data ? &stored : &result;
  cli_phase(c, "writing");
  if (!rc && tk_image_write(&c->ctx, out, w, NULL)) rc = 1;
  if (!rc && o->preview) {
    /* normals to look at: the result's, or made from the slopes / height */
    tk_bump_opts po = o->bump;
    if (o->to == TO_NORMAL) {
      rc = tk_bump_normals(&c->ctx, &src, &po, &shown) != TK_OK;
    } else if (o->to == TO_HEIGHT) {
      if (!flt) po.height_range = o->bump.height_range > 0 ? o->bump.height_range * (hi - lo) : hi - lo;
      po.channel = TK_BUMP_CHANNEL_AUTO, po.invert = 0;
      rc = tk_bump_normals(&c->ctx, &result, &po, &shown) != TK_OK;
    } else {
      rc = tk_bump_normals(&c->ctx, &src, &po, &shown) != TK_OK;
    }
    if (!rc) rc = write_preview(c, &shown, o->preview);
  }
  if (!rc && !c->quiet) {
    cli_out_begin(c);
    const double secs = cli_now() - t0;
    if (o->json) {
      printf("{\"input\":");
      cli_json_str(in);
      printf(",\"output\":");
      cli_json_str(out);
      printf(",\"to\":\"%s\",\"width\":%d,\"height\":%d,\"filter\":\"%s\",\"seconds\":%.3f", to_names[o->to],
             src.width, src.height, tk_bump_filter_name(o->bump.filter), secs);
      if (o->to == TO_HEIGHT && !flt) printf(",\"height_min\":%g,\"height_max\":%g", lo, hi);
      printf("}\n");
    } else {
      printf("%s: %dx%d -> %s %s (%s%s)", in, src.width, src.height, to_names[o->to], out,
             tk_bump_filter_name(o->bump.filter), o->bump.flip_y ? ", -Y" : "");
      if (o->to == TO_HEIGHT && !flt) printf(", heights %g..%g stored as 0..1", lo, hi);
      printf("\n");
    }
    cli_out_end(c);
  }
  tk_image_free(&c->ctx, &src);
  tk_image_free(&c->ctx, &result);
  tk_image_free(&c->ctx, &stored);
  tk_image_free(&c->ctx, &shown);
  return rc;
}

static tk_wrap parse_wrap(cli *c, const char *opt, const char *arg) {
  tk_wrap w;
  if (tk_wrap_parse(arg, &w)) cli_usage_error(c, "%s wants clamp, repeat or mirror, not '%s'", opt, arg);
  return w;
}

static float parse_length(cli *c, const char *opt, const char *arg) {
  char *end;
  const double v = strtod(arg, &end);
  if (*end || end == arg || !(v > 0) || !isfinite(v))
    cli_usage_error(c, "%s wants a positive number, not '%s'", opt, arg);
  return (float)v;
}

int main(int argc, char **argv) {
  cli c;
  cli_passive_threads(argv);
  cli_init(&c, "texbump", usage);
  argv[0] = (char *)c.prog; /* getopt's messages name the tool, not its path */
  opts o = {.encoding = -1};
  tk_bump_opts_init(&o.bump);
  enum { O_OUT_DIR = 256, O_TO, O_FILTER, O_WRAP, O_WRAP_S, O_WRAP_T, O_RANGE, O_WIDTH, O_CHANNEL, O_INVERT,
         O_FLIP, O_ENC, O_FORMAT, O_PREVIEW, O_JSON };
  static const struct option longopts[] = {
      CLI_LONG_OPTS,
      {"output", required_argument, 0, 'o'},       {"out-dir", required_argument, 0, O_OUT_DIR},
      {"type", required_argument, 0, 't'},         {"to", required_argument, 0, O_TO},
      {"filter", required_argument, 0, O_FILTER},  {"wrap", required_argument, 0, O_WRAP},
      {"wrap-s", required_argument, 0, O_WRAP_S},  {"wrap-t", required_argument, 0, O_WRAP_T},
      {"height-range", required_argument, 0, O_RANGE}, {"strength", required_argument, 0, O_RANGE},
      {"world-width", required_argument, 0, O_WIDTH}, {"channel", required_argument, 0, O_CHANNEL},
      {"invert", no_argument, 0, O_INVERT},        {"flip-y", no_argument, 0, O_FLIP},
      {"encoding", required_argument, 0, O_ENC},   {"format", required_argument, 0, O_FORMAT},
      {"preview", required_argument, 0, O_PREVIEW}, {"json", no_argument, 0, O_JSON},
      {0, 0, 0, 0}};
  int opt;
  while ((opt = getopt_long(argc, argv, CLI_SHORT_OPTS "o:t:", longopts, NULL)) != -1) {
    if (cli_common(&c, opt, optarg)) continue;
    switch (opt) {
    case 'o': o.output = optarg; break;
    case O_OUT_DIR: o.out_dir = optarg; break;
    case 't': o.type = optarg[0] == '.' ? optarg + 1 : optarg; break;
    case O_TO: {
      int k = 0;
      while (k < 3 && strcmp(optarg, to_names[k])) k++;
      if (k == 3 && !strcmp(optarg, "normals")) k = 0;
      if (k == 3) cli_usage_error(&c, "--to wants normal, slopes or height, not '%s'", optarg);
      o.to = (target)k;
      break;
    }
    case O_FILTER:
      if (tk_bump_filter_parse(optarg, &o.bump.filter))
        cli_usage_error(&c, "--filter wants fourth-order, central, sobel or scharr, not '%s'", optarg);
      break;
    case O_WRAP: o.bump.wrap_s = o.bump.wrap_t = parse_wrap(&c, "--wrap", optarg); break;
    case O_WRAP_S: o.bump.wrap_s = parse_wrap(&c, "--wrap-s", optarg); break;
    case O_WRAP_T: o.bump.wrap_t = parse_wrap(&c, "--wrap-t", optarg); break;
    case O_RANGE: o.bump.height_range = parse_length(&c, "--height-range", optarg); break;
    case O_WIDTH: o.bump.world_width = parse_length(&c, "--world-width", optarg); break;
    case O_CHANNEL: {
      static const char *names[] = {"auto", "r", "g", "b", "a", "luminance"};
      int k = 0;
      while (k < 6 && strcasecmp(optarg, names[k])) k++;
      if (k == 6) cli_usage_error(&c, "--channel wants r, g, b, a or luminance, not '%s'", optarg);
      o.bump.channel = (tk_bump_channel)k;
      break;
    }
    case O_INVERT: o.bump.invert = 1; break;
    case O_FLIP: o.bump.flip_y = 1; break;
    case O_ENC:
      o.encoding = !strcmp(optarg, "rgb") ? TK_NORMAL_RGB : !strcmp(optarg, "xy") ? TK_NORMAL_XY
                   : !strcmp(optarg, "signed") ? TK_NORMAL_SIGNED : -2;
      if (o.encoding == -2) cli_usage_error(&c, "--encoding wants rgb, xy or signed, not '%s'", optarg);
      break;
    case O_FORMAT: o.format = cli_format(&c, "--format", optarg); break;
    case O_PREVIEW: o.preview = optarg; break;
    case O_JSON: o.json = 1; break;
    }
  }
  cli_ready(&c);
  const int n = argc - optind;
  if (n < 1) cli_usage_error(&c, "no input");
  if (!o.output == !o.out_dir) cli_usage_error(&c, "give either -o OUTPUT or --out-dir DIR");
  if (o.output && n > 1) cli_usage_error(&c, "-o takes one input; use --out-dir for %d", n);
  if (o.preview && n > 1) cli_usage_error(&c, "--preview takes one input");
  if (!o.type) o.type = o.to == TO_NORMAL ? "png" : "exr";
  const char *dot = o.output ? strrchr(o.output, '.') : NULL;
  const char *out_ext = o.output ? (dot ? dot + 1 : "") : o.type;
  if (o.to == TO_SLOPES && strcasecmp(out_ext, "exr") && strcasecmp(out_ext, "tif") && strcasecmp(out_ext, "tiff"))
    cli_usage_error(&c, "slopes are signed: write them as .exr or .tif, not .%s", out_ext);
  if (o.out_dir && cli_make_dir(&c, o.out_dir)) return CLI_EXIT_FAIL;
  /* every input and output checked before anything is written */
  const cli_job job = {.plan = plan, .run = run, .user = &o};
  return cli_run_batch(&c, argv + optind, n, &job);
}
