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
    "Makes tangent-space normal maps (default), slope maps or maketx's bump slopes\n"
    "from height maps, or height maps from normal maps (--to height), as 8/16-bit\n"
    "PNG or float EXR.\n"
    "\n"
    "  -o, --output FILE     the output, for one input; its extension picks the format\n"
    "      --out-dir DIR     write DIR/NAME_normal.png (NAME_slopes.exr, NAME_height.exr,\n"
    "                        NAME_bumpslopes.exr)\n"
    "  -t, --type EXT        output type with --out-dir: png, exr, tif (default: png for\n"
    "                        normals, exr for slopes and heights)\n"
    "      --to WHAT         normal (default), slopes (dh/du, dh/dv: signed, EXR),\n"
    "                        bumpslopes (the 6 channels of maketx --bumpslopes: b0_h,\n"
    "                        b1_dhds, b2_dhdt (t down), b3_dhds2, b4_dhdt2, b5_dh2dsdt;\n"
    "                        mip-mapped EXR, half for 8/16-bit heights as maketx, else\n"
    "                        float; --format f32 keeps gentle slopes' squares; maketx's\n"
    "                        values with --filter sobel), height (from a normal map:\n"
    "                        least-squares integration)\n"
    "      --filter F        derivative: fourth-order (default, 5 taps), central, sobel, scharr\n"
    "      --wrap W          borders: clamp (default), repeat (tiling maps), mirror;\n"
    "                        --wrap-s / --wrap-t per axis\n"
    "      --height-range H  world units from height value 0 to 1 (default: 16 for\n"
    "                        normal maps and heights, about as steep as nvcompress\n"
    "                        -tonormal on photos; 1 for slopes and bumpslopes, maketx's)\n"
    "      --world-width W   world units across the map (default: its width in texels,\n"
    "                        so a height of 1 is one texel tall)\n"
    "      --strength S      the same as --height-range S\n"
    "      --channel C       where the height is: r, g, b, a, luminance (default: the grey\n"
    "                        channel, or the luminance of RGB)\n"
    "      --invert          height = 1 - value\n"
    "      --detail S:W,...  mix the slopes of the height blurred at Gaussian scales S\n"
    "                        (texels; 0: unblurred) with weights W (up to 4 pairs),\n"
    "                        e.g. 0:0.5,4:0.3,16:0.2\n"
    "      --flip-y          -Y (DirectX) normals instead of +Y (OpenGL)\n"
    "      --encoding E      normals: rgb (n * 0.5 + 0.5; default for PNG), xy (two\n"
    "                        channels, z rebuilt), signed (float; default for EXR)\n"
    "      --format F        storage: u8, u16, f16, f32 (default: u16 for 16-bit or float\n"
    "                        input, else u8; f32 for EXR)\n"
    "      --preview FILE    a PNG of the result lit from a grazing light (side files\n"
    "                        are written before the main output, which a failure\n"
    "                        then leaves as it was)\n"
    "      --roughness FILE  also a mip-mapped roughness map (.exr, .tx, .tif) of the\n"
    "                        normals' spread at every level (Toksvig): alpha' =\n"
    "                        sqrt(base^2 + 2 (1 - |Na|) / |Na|), |Na| the mean normal's length\n"
    "      --roughness-base A  the surface's own alpha (default 0)\n"
    "      --roughness-as R  alpha (default), perceptual (sqrt alpha), gloss (1 - sqrt alpha)\n"
    "      --json            one JSON object a line per input\n";

typedef enum { TO_NORMAL, TO_SLOPES, TO_HEIGHT, TO_BUMPSLOPES } target;

/* The default --height-range of normal maps and heights (texels of height
 * for the whole value range). */
#define DEFAULT_STRENGTH 16.0f

typedef struct opts {
  const char *output, *out_dir, *type, *preview, *roughness;
  target to;
  tk_bump_opts bump;
  tk_toksvig_opts toksvig;
  int encoding; /* -1: by the output's type */
  tk_format format;
  int json;
} opts;

static const char *const to_names[] = {"normal", "slopes", "height", "bumpslopes"};
#define TO_COUNT 4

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


/* The two 3-channel images of tk_bump_bumpslopes as maketx's 6-channel
 * mip-mapped EXR: each mip-mapped (box, as data, the map's wraps), then
 * written as named channels. */
static tk_status write_bumpslopes(const tk_ctx *ctx, const opts *o, tk_format src_format, const tk_image b[2],
                                  const char *path) {
  static const char *const names[6] = {"b0_h", "b1_dhds", "b2_dhdt", "b3_dhds2", "b4_dhdt2", "b5_dh2dsdt"};
  tk_mip_opts mo;
  tk_mip_opts_init(&mo);
  mo.data = 1, mo.wrap_s = o->bump.wrap_s, mo.wrap_t = o->bump.wrap_t;
  /* as maketx (and tk_mip_write's EXR): half for 8/16-bit heights, float for float */
  const int float_in = src_format == TK_FORMAT_F16 || src_format == TK_FORMAT_F32;
  mo.format = o->format ? o->format : float_in ? TK_FORMAT_F32 : TK_FORMAT_F16;
  tk_mip_chain ch[2];
  memset(ch, 0, sizeof ch);
  tk_status s = tk_mip_build(ctx, &b[0], &mo, &ch[0]);
  if (!s) s = tk_mip_build(ctx, &b[1], &mo, &ch[1]);
  tk_mip_write_opts wo;
  tk_mip_write_opts_init(&wo);
  wo.wrap_s = o->bump.wrap_s, wo.wrap_t = o->bump.wrap_t;
  if (!s) s = tk_mip_write_channels(ctx, path, 2, ch, names, &wo);
  tk_mip_chain_free(ctx, &ch[0]);
  tk_mip_chain_free(ctx, &ch[1]);
  return s;
}

/* A roughness chain from unit normals (float, signed): their mip chain
 * (box, as data, not renormalized), each level's mean normals through
 * Toksvig's factor, written as a mip-mapped file. */
static tk_status write_roughness(const tk_ctx *ctx, const opts *o, const tk_image *normals, const char *path) {
  tk_mip_opts mo;
  tk_mip_opts_init(&mo);
  mo.data = 1, mo.wrap_s = o->bump.wrap_s, mo.wrap_t = o->bump.wrap_t;
  tk_mip_chain n, r;
  memset(&r, 0, sizeof r);
  tk_status s = tk_mip_build(ctx, normals, &mo, &n);
  tk_toksvig_opts to = o->toksvig;
  to.input = 1; /* signed: tk_bump_normals' */
  for (int32_t k = 0; !s && k < n.num_levels; k++, r.num_levels = k)
    s = tk_bump_toksvig(ctx, &n.levels[k], &to, &r.levels[k]);
  tk_mip_write_opts wo;
  tk_mip_write_opts_init(&wo);
  wo.wrap_s = o->bump.wrap_s, wo.wrap_t = o->bump.wrap_t;
  if (!s) s = tk_mip_write(ctx, path, &r, &wo);
  if (!s || n.num_levels) tk_mip_chain_free(ctx, &n);
  tk_mip_chain_free(ctx, &r);
  return s;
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
  return !*out || cli_batch_output(b, *out, in) || cli_batch_output(b, o->preview, in) ||
                 cli_batch_output(b, o->roughness, in)
             ? CLI_PLAN_REFUSE
             : CLI_PLAN_OK;
}

static int run(cli *c, const char *in, const char *out, void *user) {
  const opts *o = user;
  const double t0 = cli_now();
  file_log fl = {c, in};
  tk_ctx ctx = c->ctx; /* the stage's messages name the input */
  ctx.log = log_with_file;
  ctx.user = &fl;
  tk_image src, result = {0}, stored = {0}, shown = {0}, bs[2] = {{0}, {0}};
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
  } else if (o->to == TO_BUMPSLOPES) {
    cli_phase(c, "filtering");
    s = tk_bump_bumpslopes(&ctx, &src, &o->bump, bs);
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
  } else if (!rc && (o->to == TO_SLOPES || o->to == TO_HEIGHT) && o->format && o->format != TK_FORMAT_F32) {
    if (tk_image_convert_new(&c->ctx, &result, o->format, result.channels, TK_COLOR_DATA, TK_ALPHA_NONE, &stored))
      rc = 1;
  }
  const tk_image *w = stored.data ? &stored : &result;
  /* the side outputs first, so that one that fails (a full disk) leaves the
   * old main output in place rather than a new one without its side files */
  if (!rc && (o->preview || o->roughness)) {
    /* normals to look at: the result's, or made from the slopes / height */
    tk_bump_opts po = o->bump;
    po.flip_y = 0; /* the relief as it is: -Y is how a map stores it, not how it looks */
    if (o->to == TO_NORMAL) {
      rc = tk_bump_normals(&c->ctx, &src, &po, &shown) != TK_OK;
    } else if (o->to == TO_HEIGHT) {
      if (!flt) po.height_range = o->bump.height_range > 0 ? o->bump.height_range * (hi - lo) : hi - lo;
      po.channel = TK_BUMP_CHANNEL_AUTO, po.invert = 0;
      rc = tk_bump_normals(&c->ctx, &result, &po, &shown) != TK_OK;
    } else {
      rc = tk_bump_normals(&c->ctx, &src, &po, &shown) != TK_OK;
    }
    cli_phase(c, "writing");
    if (!rc && o->preview) rc = write_preview(c, &shown, o->preview);
    cli_phase(c, "roughness");
    if (!rc && o->roughness) rc = write_roughness(&ctx, o, &shown, o->roughness) != TK_OK;
  }
  cli_phase(c, "writing");
  if (!rc && (o->to == TO_BUMPSLOPES ? write_bumpslopes(&ctx, o, in_format, bs, out) : tk_image_write(&c->ctx, out, w, NULL)))
    rc = 1;
  if (!rc && (o->json || !c->quiet)) {
    cli_out_begin(c);
    const double secs = cli_now() - t0;
    if (o->json) {
      printf("{\"input\":");
      cli_json_str(in);
      printf(",\"output\":");
      cli_json_str(out);
      printf(",\"to\":\"%s\",\"width\":%d,\"height\":%d,\"filter\":\"%s\",\"height_range\":%g,\"seconds\":%.3f",
             to_names[o->to], src.width, src.height, tk_bump_filter_name(o->bump.filter),
             o->bump.height_range > 0 ? o->bump.height_range : 1.0, secs);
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
  tk_image_free(&c->ctx, &bs[0]), tk_image_free(&c->ctx, &bs[1]);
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

/* --detail S:W,S:W...: the scales (texels) and weights of the detail mix. */
static void parse_detail(cli *c, const char *arg, tk_bump_opts *b) {
  const char *p = arg;
  b->scale_count = 0;
  while (*p) {
    char *end;
    const double sc = strtod(p, &end);
    double wt = 0;
    int good = end != p && *end == ':' && sc >= 0 && sc <= 4096;
    if (good) {
      p = end + 1;
      wt = strtod(p, &end);
      good = end != p && (*end == ',' || !*end) && isfinite(wt);
    }
    if (!good || b->scale_count == TK_BUMP_MAX_SCALES)
      cli_usage_error(c, "--detail wants up to %d SCALE:WEIGHT pairs (scales 0 to 4096 texels), not '%s'",
                      TK_BUMP_MAX_SCALES, arg);
    b->scales[b->scale_count] = (float)sc, b->weights[b->scale_count] = (float)wt;
    b->scale_count++;
    p = *end ? end + 1 : end;
  }
  if (!b->scale_count) cli_usage_error(c, "--detail wants SCALE:WEIGHT pairs, not '%s'", arg);
}

int main(int argc, char **argv) {
  cli c;
  cli_passive_threads(argv);
  cli_init(&c, "texbump", usage);
  argv[0] = (char *)c.prog; /* getopt's messages name the tool, not its path */
  opts o = {.encoding = -1};
  tk_bump_opts_init(&o.bump);
  tk_toksvig_opts_init(&o.toksvig);
  enum { O_OUT_DIR = 256, O_TO, O_FILTER, O_WRAP, O_WRAP_S, O_WRAP_T, O_RANGE, O_WIDTH, O_CHANNEL, O_INVERT,
         O_FLIP, O_ENC, O_FORMAT, O_PREVIEW, O_JSON, O_DETAIL, O_ROUGH, O_ROUGH_BASE, O_ROUGH_AS, O_STRENGTH };
  static const struct option longopts[] = {
      CLI_LONG_OPTS,
      {"output", required_argument, 0, 'o'},       {"out-dir", required_argument, 0, O_OUT_DIR},
      {"type", required_argument, 0, 't'},         {"to", required_argument, 0, O_TO},
      {"filter", required_argument, 0, O_FILTER},  {"wrap", required_argument, 0, O_WRAP},
      {"wrap-s", required_argument, 0, O_WRAP_S},  {"wrap-t", required_argument, 0, O_WRAP_T},
      {"height-range", required_argument, 0, O_RANGE}, {"strength", required_argument, 0, O_STRENGTH},
      {"world-width", required_argument, 0, O_WIDTH}, {"channel", required_argument, 0, O_CHANNEL},
      {"invert", no_argument, 0, O_INVERT},        {"flip-y", no_argument, 0, O_FLIP},
      {"encoding", required_argument, 0, O_ENC},   {"format", required_argument, 0, O_FORMAT},
      {"preview", required_argument, 0, O_PREVIEW}, {"json", no_argument, 0, O_JSON},
      {"detail", required_argument, 0, O_DETAIL},  {"roughness", required_argument, 0, O_ROUGH},
      {"roughness-base", required_argument, 0, O_ROUGH_BASE}, {"roughness-as", required_argument, 0, O_ROUGH_AS},
      {0, 0, 0, 0}};
  int opt;
  while ((opt = getopt_long(argc, argv, CLI_SHORT_OPTS "o:t:", longopts, NULL)) != -1) {
    if (cli_common(&c, opt, optarg)) continue;
    switch (opt) {
    case 'o': o.output = cli_path(&c, "-o", optarg); break;
    case O_OUT_DIR: o.out_dir = cli_path(&c, "--out-dir", optarg); break;
    case 't': o.type = optarg[0] == '.' ? optarg + 1 : optarg; break;
    case O_TO: {
      int k = 0;
      while (k < TO_COUNT && strcmp(optarg, to_names[k])) k++;
      if (k == TO_COUNT && !strcmp(optarg, "normals")) k = 0;
      if (k == TO_COUNT) cli_usage_error(&c, "--to wants normal, slopes, bumpslopes or height, not '%s'", optarg);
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
    case O_RANGE: o.bump.height_range = parse_length(&c, cli_given(argv, "--height-range"), optarg); break;
    case O_STRENGTH: o.bump.height_range = parse_length(&c, cli_given(argv, "--strength"), optarg); break;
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
    case O_DETAIL: parse_detail(&c, optarg, &o.bump); break;
    case O_ROUGH: o.roughness = optarg; break;
    case O_ROUGH_BASE: {
      char *end;
      const double a = strtod(optarg, &end);
      if (*end || end == optarg || !(a >= 0 && a <= 1))
        cli_usage_error(&c, "--roughness-base wants an alpha from 0 to 1, not '%s'", optarg);
      o.toksvig.base_roughness = (float)a;
      break;
    }
    case O_ROUGH_AS:
      o.toksvig.output = !strcmp(optarg, "alpha") ? TK_ROUGHNESS_ALPHA : !strcmp(optarg, "perceptual") ? TK_ROUGHNESS_PERCEPTUAL
                         : !strcmp(optarg, "gloss") ? TK_ROUGHNESS_GLOSS : (tk_roughness_output)-1;
      if ((int)o.toksvig.output < 0) cli_usage_error(&c, "--roughness-as wants alpha, perceptual or gloss, not '%s'", optarg);
      break;
    case O_JSON: o.json = 1; break;
    }
  }
  cli_ready(&c);
  const int n = argc - optind;
  if (n < 1) cli_usage_error(&c, "no input");
  if (!o.output == !o.out_dir) cli_usage_error(&c, "give either -o OUTPUT or --out-dir DIR");
  if (o.output && n > 1) cli_usage_error(&c, "-o takes one input; use --out-dir for %d", n);
  if (o.preview && n > 1) cli_usage_error(&c, "--preview takes one input");
  if (o.roughness && n > 1) cli_usage_error(&c, "--roughness takes one input");
  if (o.roughness && o.to != TO_NORMAL) cli_usage_error(&c, "--roughness goes with --to normal");
  /* a photo's values change by a few hundredths a texel: one texel of height
   * for the whole range gives a flat-looking map (0.5 degrees mean tilt on
   * Wood.jpg, where nvcompress -tonormal gives 5.6 and 16 gives 5.1) */
  if (!o.bump.height_range && !o.bump.world_width && (o.to == TO_NORMAL || o.to == TO_HEIGHT))
    o.bump.height_range = DEFAULT_STRENGTH;
  if (!o.type) o.type = o.to == TO_NORMAL ? "png" : "exr";
  const char *dot = o.output ? strrchr(o.output, '.') : NULL;
  const char *out_ext = o.output ? (dot ? dot + 1 : "") : o.type;
  if (o.to == TO_SLOPES && strcasecmp(out_ext, "exr") && strcasecmp(out_ext, "tif") && strcasecmp(out_ext, "tiff"))
    cli_usage_error(&c, "slopes are signed: write them as .exr or .tif, not .%s", out_ext);
  if (o.to == TO_BUMPSLOPES && strcasecmp(out_ext, "exr"))
    cli_usage_error(&c, "bump slopes have 6 channels: write them as .exr, not .%s", out_ext);
  if (o.to == TO_BUMPSLOPES && o.format && o.format != TK_FORMAT_F16 && o.format != TK_FORMAT_F32)
    cli_usage_error(&c, "bump slopes are stored as f32 (default) or f16");
  if (o.out_dir && cli_make_dir(&c, o.out_dir)) return CLI_EXIT_FAIL;
  /* every input and output checked before anything is written */
  const cli_job job = {.plan = plan, .run = run, .user = &o, .json = o.json};
  return cli_run_batch(&c, argv + optind, n, &job);
}
