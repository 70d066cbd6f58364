/* texmip: mip chains for textures, written as mip-mapped TIFF/.tx, EXR or
 * DDS files, or as one file per level. */
#define _POSIX_C_SOURCE 200809L
#include "cli.h"
#include "uptodate.h"
#ifdef _OPENMP
#include <omp.h>
#endif

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>

static const char usage[] =
    "usage: texmip [options] INPUT... (-o OUTPUT | --out-dir DIR)\n"
    "Builds the mip chain of each input, filtered in linear light for sRGB colour,\n"
    "weighted by alpha, exact for odd sizes, and writes it as one mip-mapped file\n"
    "(.tx, .tif, .exr: tiled, as OpenImageIO's texture system reads them; .dds:\n"
    "uncompressed 8-bit), or one file per level when OUTPUT holds %d (wood_%d.png).\n"
    "\n"
    "  -o, --output FILE        the output, for one input\n"
    "      --out-dir DIR        write DIR/NAME.EXT for every input (EXT from -t)\n"
    "  -t, --type EXT           output type with --out-dir: tx (default), tif, exr, dds;\n"
    "                           with --separate also png (or any image type)\n"
    "      --separate           with --out-dir: DIR/NAME_LEVEL.EXT, one file per level\n"
    "      --filter F           box (default), triangle, kaiser, lanczos3, mitchell, min, max,\n"
    "                           gaussian, catmull-rom, blackman-harris, b-spline, cubic\n"
    "                           (maketx's kernels and widths)\n"
    "      --wrap W             clamp (default), repeat, mirror: used by the filter and\n"
    "                           recorded in the file; --swrap / --twrap per axis\n"
    "      --colorspace CS      the input's colour space (default: its tag, else sRGB for\n"
    "                           8/16-bit, linear for float)\n"
    "      --data               values are data (heights, masks): no colour conversion\n"
    "      --normal-map         tangent-space normals: renormalized at every level\n"
    "      --alpha-coverage T   keep the fraction of texels with alpha above T (0..1)\n"
    "      --levels N           at most N levels; --min-size S: no side below S\n"
    "      --from-level0        filter every level from level 0 (no accumulated blur)\n"
    "      --format F           storage: u8, u16, f16, f32 (default: the input's)\n"
    "      --compression C      .tx, .tif, .exr: zip (default), zip:LEVEL (1 fastest .. 12\n"
    "                           smallest; default 4, as small as maketx's files) or none\n"
    "      --contact-sheet FILE a picture of every level side by side\n"
    "  -u, --update             skip outputs newer than their input, made with the same options\n"
    "      --json               one JSON object a line per input\n"
    "  -v, --verbose            also the options used, each level's size and the\n"
    "                           seconds of reading, filtering and writing\n"
    "maketx's names (README has the table):\n"
    "  -d uint8|uint16|half|float  as --format; --nomipmap: --levels 1; --runstats, --stats: -v;\n"
    "                           --oiio: the defaults; --wrap periodic|clamp|mirror;\n"
    "                           --unpremult: always so (colour converted straight);\n"
    "                           --noresize, --fullpixels, --sansattrib: always so\n"
    "      --tile W H           tile size (W = H, a multiple of 16; default 64)\n"
    "      --nchannels N        write N channels (drop the last ones, or add opaque alpha)\n"
    "      --checknan           a NaN or Inf in the input is a failure\n"
    "      --fixnan M           NaN and Inf: black (default: 0), box3 (the mean of the\n"
    "                           finite ones of the 3x3 around), none (kept)\n"
    "      --resize             resize up to powers of two (with --filter)\n"
    "      --hicomp             highlight compression: colour range-compressed (OpenImageIO's\n"
    "                           curve, the identity up to 0.18) before each level is\n"
    "                           filtered and expanded after, so that a few very bright\n"
    "                           texels do not flood the smaller levels\n"
    "      --sharpen S          unsharp-mask each level by S (a 3x3 Gaussian, as maketx's)\n"
    "                           before the next one is filtered from it\n"
    "      --mipimage FILE      level 1 (then 2, ... when repeated) is FILE, of that level's\n"
    "                           size; the levels below are made from the last one\n"
    "      --constant-color-detect  a constant image becomes one tile (at most 64x64)\n"
    "      --monochrome-detect  R = G = B everywhere: written as one channel (+ alpha)\n"
    "      --opaque-detect      alpha 1 everywhere: written without alpha\n"
    "      --envlatl            a lat-long environment (textureformat \"LatLong Environment\",\n"
    "                           wrap periodic in s, clamp in t)\n"
    "      --no-compute-average no oiio:AverageColor in the file\n"
    "      --dds-dx10           .dds: the DX10 header, R8G8B8A8_UNORM_SRGB for sRGB (few\n"
    "                           readers read it: README; default A8R8G8B8, read by all)\n"
    "      --chnames A,B,...    .exr: the channels' names (one a channel; TIFF has none)\n"
    "      --attrib NAME VALUE  a header attribute (an int or float when VALUE reads as\n"
    "                           one, else a string); --sattrib NAME VALUE: a string.\n"
    "                           EXR keeps any; TIFF those it has tags for (README)\n"
    "The input's DateTime, Artist, Copyright, ImageDescription, resolution, Make,\n"
    "Model and camera EXIF (exposure, f-number, ISO, focal length, dates) are copied\n"
    "into .tx/.tif/.exr outputs, as maketx does (JPEG, TIFF, PNG, EXR...).\n";

typedef struct opts {
  const char *output, *out_dir, *type, *sheet;
  int separate, update, json;
  tk_mip_opts mip;
  tk_format format;
  const char *compression; /* none or zip */
  int zip_level;
  int tile;                 /* --tile W H (W == H); 0: the writer's 64 */
  int nchannels;            /* --nchannels N; 0: the input's */
  int checknan;             /* --checknan: NaN or Inf in the input is a failure */
  int detect_constant, detect_mono, detect_opaque; /* maketx's --*-detect: act on them */
  int envlatl, no_average;  /* --envlatl: a lat-long environment; --no-compute-average */
  tk_attr attrs[64];        /* --attrib / --sattrib NAME VALUE, in order */
  int num_attrs;
  char chbuf[256];          /* --chnames A,B,...: the names, split in place */
  const char *chnames[4];   /* EXR's channel names, into chbuf */
  int num_chnames;
  int dds_dx10;             /* --dds-dx10: .dds with the DX10 header (sRGB recorded) */
  const char *mipimages[TK_MAX_LEVELS]; /* --mipimage FILE: levels 1, 2, ... */
  int num_mipimages;
  char signature[2560]; /* the options that change the output, for -u */
} opts;

static int has_pattern(const char *s) { return strstr(s, "%d") != NULL; }

static char *level_path(const char *pattern, int k) {
  size_t len = strlen(pattern) + 16;
  char *p = malloc(len);
  const char *at = strstr(pattern, "%d");
  if (p) snprintf(p, len, "%.*s%d%s", (int)(at - pattern), pattern, k, at + 2);
  return p;
}

/* Levels side by side, over a grey checker where alpha is below 1. */
static int contact_sheet(cli *c, const tk_mip_chain *ch, const char *path) {
  int gap = 4, w = gap, h = ch->levels[0].height + 2 * gap;
  for (int k = 0; k < ch->num_levels; k++) w += ch->levels[k].width + gap;
  tk_image sheet;
  if (tk_image_alloc(&c->ctx, w, h, 3, TK_FORMAT_U8, &sheet)) return 1;
  sheet.colorspace = TK_COLOR_SRGB;
  memset(sheet.data, 48, tk_image_row_bytes(&sheet) * (size_t)h);
  int x0 = gap, rc = 0;
  for (int k = 0; k < ch->num_levels && !rc; k++) {
    tk_image view = ch->levels[k], rgba;
    if (view.colorspace == TK_COLOR_DATA) view.colorspace = TK_COLOR_UNKNOWN; /* shown as stored */
    if (tk_image_convert_new(&c->ctx, &view, TK_FORMAT_F32, 4, TK_COLOR_SRGB, TK_ALPHA_STRAIGHT, &rgba)) {
      rc = 1;
      break;
    }
    for (int y = 0; y < rgba.height; y++)
      for (int x = 0; x < rgba.width; x++) {
        const float *p = (const float *)tk_image_row(&rgba, y) + 4 * x;
        float bg = (((x / 8) + (y / 8)) & 1) ? 0.6f : 0.4f;
        uint8_t *q = (uint8_t *)tk_image_row(&sheet, gap + y) + 3 * (x0 + x);
        for (int i = 0; i < 3; i++) {
          float v = p[i] * p[3] + bg * (1 - p[3]);
          q[i] = (uint8_t)(v <= 0 ? 0 : v >= 1 ? 255 : v * 255 + 0.5f);
        }
      }
    x0 += rgba.width + gap;
    tk_image_free(&c->ctx, &rgba);
  }
  if (!rc && tk_image_write(&c->ctx, path, &sheet, NULL)) rc = 1;
  tk_image_free(&c->ctx, &sheet);
  return rc;
}

/* What was done, as recorded in the output's Software (as maketx records its
 * command line): the options with the values they took for this input, and
 * the options stamp that -u compares (uptodate.h). */
static void describe(const opts *o, const tk_mip_chain *ch, const char *out, char *buf, size_t size) {
  const tk_image *l0 = &ch->levels[0];
  const char *ext = strrchr(out, '.');
  const int dds = ext && !strcmp(ext, ".dds"), none = o->compression && !strcmp(o->compression, "none");
  char comp[16], stamp[40];
  if (dds || none || has_pattern(out)) snprintf(comp, sizeof comp, "%s", has_pattern(out) ? "default" : "none");
  else snprintf(comp, sizeof comp, "zip:%d", o->zip_level ? o->zip_level : 4);
  uptodate_stamp(o->signature, stamp, sizeof stamp);
  snprintf(buf, size,
           "texmip filter=%s wrap=%s,%s cs=%s data=%d normal=%d coverage=%g levels=%d min=%d l0=%d format=%s "
           "compression=%s fixnan=%s hicomp=%d sharpen=%g mipimages=%d size=%dx%d%s",
           tk_mip_filter_name(o->mip.filter), tk_wrap_name(o->mip.wrap_s), tk_wrap_name(o->mip.wrap_t),
           tk_colorspace_name(l0->colorspace), o->mip.data, o->mip.normal_map, (double)o->mip.alpha_coverage,
           ch->num_levels, o->mip.min_size ? o->mip.min_size : 1, o->mip.from_level0,
           tk_format_name(dds ? TK_FORMAT_U8 : l0->format), comp,
           o->mip.keep_nonfinite ? "none" : o->mip.nonfinite_box3 ? "box3" : "black", o->mip.hicomp,
           (double)o->mip.sharpen, o->num_mipimages, l0->width, l0->height, stamp);
}

/* A copy of img with channels `map` (n of them, element bytes copied; the
 * last one alpha when alpha is not NONE), w x h texels from the top-left
 * (w, h no larger than img's; a constant image loses nothing). */
static int pick(cli *c, const tk_image *img, const int *map, int n, tk_alpha alpha, int w, int h, tk_image *out) {
  if (tk_image_alloc(&c->ctx, w, h, n, img->format, out)) return 1;
  out->colorspace = img->colorspace;
  out->alpha = alpha;
  const size_t e = tk_format_size(img->format);
  for (int y = 0; y < h; y++) {
    const uint8_t *s = tk_image_row(img, y);
    uint8_t *d = tk_image_row(out, y);
    for (int x = 0; x < w; x++)
      for (int k = 0; k < n; k++) memcpy(d + ((size_t)x * n + k) * e, s + ((size_t)x * img->channels + map[k]) * e, e);
  }
  return 0;
}

/* maketx's --nchannels, --checknan and --*-detect, acted on: *img (owned)
 * is replaced by the reshaped image and *ch made again from it when they
 * call for it. Returns 1 on failure (said). */
static int reshape(cli *c, const opts *o, const char *in, tk_image *img, const tk_mip_opts *mo, tk_mip_chain *ch) {
  if (o->checknan && ch->info.nonfinite > 0) {
    cli_error(c, in, "%lld NaN or infinite values (--checknan)", (long long)ch->info.nonfinite);
    return 1;
  }
  const int alpha = img->alpha != TK_ALPHA_NONE, ncol = img->channels - alpha;
  int map[4] = {0, 1, 2, 3}, n = img->channels, w = img->width, h = img->height, a = alpha;
  if (o->detect_opaque && alpha && ch->info.opaque) n--, a = 0;                  /* alpha dropped */
  if (o->detect_mono && ncol == 3 && ch->info.monochrome) map[1] = map[3], n -= 2; /* R (+ alpha) */
  if (o->detect_constant && ch->info.constant) w = w < 64 ? w : 64, h = h < 64 ? h : 64;
  if (n == img->channels && w == img->width && h == img->height) return 0;
  if (n == 2 && a) map[1] = img->channels - 1;
  tk_image next;
  if (pick(c, img, map, n, a ? img->alpha : TK_ALPHA_NONE, w, h, &next)) return 1;
  tk_mip_chain_free(&c->ctx, ch);
  tk_image_free(&c->ctx, img);
  *img = next;
  return tk_mip_build(&c->ctx, img, mo, ch) != TK_OK;
}

/* A value's type as maketx's --attrib guesses it: an int, a float, else a
 * string. */
static tk_attr_type attr_type_of(const char *v) {
  char *end;
  (void)strtol(v, &end, 10);
  if (*v && !*end) return TK_ATTR_INT;
  (void)strtod(v, &end);
  return *v && !*end ? TK_ATTR_FLOAT : TK_ATTR_STRING;
}

/* The input's metadata maketx copies, as OpenImageIO names it. */
static const char *const copied_names[] = {
    "DateTime",     "Artist",       "Copyright",      "ImageDescription", "XResolution",
    "YResolution",  "ResolutionUnit", "Make",         "Model",            "ExposureTime",
    "FNumber",      "Exif:PhotographicSensitivity",   "Exif:DateTimeOriginal", "Exif:DateTimeDigitized",
    "Exif:FocalLength"};
#define NCOPIED (sizeof copied_names / sizeof copied_names[0])

/* The header attributes of out: the input's metadata (its header read
 * again through OpenImageIO, which names PNG's tEXt/iTXt, tIME and pHYs and
 * EXR's attributes as it names JPEG's and TIFF's) unless --attrib gives the
 * name, then the user's. values: NCOPIED buffers of 256 bytes. Returns the
 * count. */
static int gather_attrs(cli *c, const opts *o, const char *in, tk_attr *all, char (*values)[256]) {
  int n = 0;
  for (size_t i = 0; i < NCOPIED; i++) {
    int given = 0;
    for (int k = 0; k < o->num_attrs; k++) given |= !strcmp(o->attrs[k].name, copied_names[i]);
    if (given || tk_image_read_attribute(&c->ctx, in, copied_names[i], values[n], 256) || !*values[n]) continue;
    all[n] = (tk_attr){copied_names[i], values[n], attr_type_of(values[n]), 1};
    n++;
  }
  for (int k = 0; k < o->num_attrs; k++) all[n++] = o->attrs[k];
  return n;
}

/* maketx's --nchannels on *img (owned, replaced; kept on failure). 1 on
 * failure. */
static int set_channels(cli *c, const opts *o, tk_image *img) {
  if (!o->nchannels || o->nchannels == img->channels) return 0;
  tk_image n;
  const tk_alpha a = o->nchannels == 2 || o->nchannels == 4 ? (img->alpha ? img->alpha : TK_ALPHA_STRAIGHT)
                                                            : TK_ALPHA_NONE;
  if (tk_image_convert_new(&c->ctx, img, img->format, o->nchannels, img->colorspace, a, &n)) return 1;
  tk_image_free(&c->ctx, img);
  *img = n;
  return 0;
}

static int run_one(cli *c, const opts *o, const char *in, const char *out) {
  const char *ins[TK_MAX_LEVELS]; /* the input and its --mipimage levels */
  ins[0] = in;
  for (int k = 0; k < o->num_mipimages; k++) ins[k + 1] = o->mipimages[k];
  if (o->update && !has_pattern(out) && uptodate_check(&c->ctx, ins, 1 + o->num_mipimages, out, o->signature)) {
    cli_say_up_to_date(c, in, out, o->json);
    return 0;
  }
  tk_image img;
  cli_phase(c, "reading");
  double t[4]; /* started, read, filtered, written */
  t[0] = cli_now();
  if (tk_image_read(&c->ctx, in, &img)) return 1;
  t[1] = cli_now();
  tk_mip_opts mo = o->mip;
  tk_format want = o->format;
  const char *ext = strrchr(out, '.');
  /* EXR holds linear light in half or float: 8/16-bit colour goes to half */
  if (!want && ext && !strcmp(ext, ".exr") && img.format <= TK_FORMAT_U16) want = TK_FORMAT_F16;
  mo.format = want; /* the chain stored as asked (from the input itself) */
  mo.premultiplied = ext && !strcmp(ext, ".exr"); /* as OpenEXR keeps alpha */
  tk_mip_chain ch;
  cli_phase(c, "filtering");
  mo.borrow_level0 = 1; /* level 0 is img itself, freed after writing */
  int rc = 0;
  if (set_channels(c, o, &img)) {
    tk_image_free(&c->ctx, &img);
    return 1;
  }
  tk_image given[TK_MAX_LEVELS];
  int num_given = 0;
  for (int k = 0; k < o->num_mipimages && !rc; k++) { /* read as the input is, --nchannels too */
    rc = cli_check_input(c, o->mipimages[k]) || tk_image_read(&c->ctx, o->mipimages[k], &given[num_given]);
    if (!rc) rc = set_channels(c, o, &given[num_given++]);
  }
  if (!rc) rc = tk_mip_build_given(&c->ctx, &img, given, num_given, &mo, &ch) != TK_OK;
  for (int k = 0; k < num_given; k++) tk_image_free(&c->ctx, &given[k]);
  if (!rc && reshape(c, o, in, &img, &mo, &ch)) {
    tk_mip_chain_free(&c->ctx, &ch);
    rc = 1;
  }
  if (rc) {
    tk_image_free(&c->ctx, &img);
    return 1;
  }
  t[2] = cli_now();
  char record[700];
  describe(o, &ch, out, record, sizeof record);
  if (mo.alpha_coverage > 0 && ch.info.opaque)
    tk_log(&c->ctx, TK_LOG_WARNING, "%s: --alpha-coverage has no effect: the image is opaque", in);
  cli_phase(c, "writing");
  /* the contact sheet first: a bad path for it fails before the texture is written */
  if (o->sheet) rc = contact_sheet(c, &ch, o->sheet);
  if (!rc && has_pattern(out)) {
    for (int k = 0; k < ch.num_levels && !rc; k++) {
      char *p = level_path(out, k);
      rc = !p || tk_image_write(&c->ctx, p, &ch.levels[k], NULL) != TK_OK;
      free(p);
    }
  } else if (!rc) {
    tk_mip_write_opts wo;
    tk_mip_write_opts_init(&wo);
    wo.wrap_s = mo.wrap_s;
    wo.wrap_t = mo.wrap_t;
    wo.options = record;
    wo.compression = o->compression;
    wo.zip_level = o->zip_level;
    wo.tile_size = o->tile;
    wo.texture_format = o->envlatl ? TK_TEXTURE_LATLONG : TK_TEXTURE_PLAIN;
    wo.no_average = o->no_average;
    tk_attr attrs[NCOPIED + 64];
    char values[NCOPIED][256];
    wo.num_attrs = gather_attrs(c, o, in, attrs, values);
    wo.attrs = attrs;
    wo.dds_dx10 = o->dds_dx10;
    const char *ext_out = strrchr(out, '.');
    if (o->num_chnames && ch.levels[0].channels != o->num_chnames) {
      cli_error(c, in, "--chnames gives %d names for %d channels", o->num_chnames, ch.levels[0].channels);
      rc = 1;
    } else if (o->num_chnames && ext_out && !strcmp(ext_out, ".exr")) {
      wo.channel_names = o->chnames;
    } else if (o->num_chnames) {
      tk_log(&c->ctx, TK_LOG_WARNING, "%s: --chnames: only EXR files name their channels", out);
    }
    if (!rc) rc = tk_mip_write(&c->ctx, out, &ch, &wo) != TK_OK;
  }
  t[3] = cli_now();
  if (!rc && c->verbose && !o->json) {
    printf("%s: options: %s\n", in, record);
    for (int k = 0; k < ch.num_levels; k++)
      printf("%s: level %d: %dx%d\n", in, k, ch.levels[k].width, ch.levels[k].height);
    printf("%s: read %.3f s, filter %.3f s, write %.3f s\n", in, t[1] - t[0], t[2] - t[1], t[3] - t[2]);
  }
  if (!rc && (o->json || !c->quiet)) {
    const tk_image *l0 = &ch.levels[0];
    const tk_mip_info *i = &ch.info;
    cli_out_begin(c);
    if (o->json) {
      cli_json_field("{", "input", in);
      cli_json_field(",", "output", out);
      printf(",\"width\":%d,\"height\":%d,\"channels\":%d,"
             "\"format\":\"%s\",\"colorspace\":\"%s\",\"levels\":%d,\"filter\":\"%s\",\"constant\":%s,"
             "\"opaque\":%s,\"monochrome\":%s,\"nonfinite\":%lld,\"average\":[%g,%g,%g,%g],"
             "\"seconds\":{\"read\":%.3f,\"filter\":%.3f,\"write\":%.3f}}\n",
             l0->width, l0->height, l0->channels, tk_format_name(l0->format),
             tk_colorspace_name(l0->colorspace), ch.num_levels, tk_mip_filter_name(mo.filter),
             i->constant ? "true" : "false", i->opaque ? "true" : "false", i->monochrome ? "true" : "false",
             (long long)i->nonfinite, i->average[0], i->average[1], i->average[2], i->average[3], t[1] - t[0],
             t[2] - t[1], t[3] - t[2]);
    } else {
      printf("%s: %dx%d %s %s, %d levels (%s%s%s) -> %s\n", in, l0->width, l0->height,
             tk_format_name(l0->format), tk_colorspace_name(l0->colorspace), ch.num_levels,
             tk_mip_filter_name(mo.filter), i->constant ? ", constant" : "", i->opaque ? ", opaque" : "", out);
    }
    cli_out_end(c);
  }
  tk_mip_chain_free(&c->ctx, &ch);
  tk_image_free(&c->ctx, &img);
  return rc;
}

/* The output (or level-file pattern) of one input; malloc'd. */
static char *output_of(const opts *o, const char *in, const char *type) {
  char suffix[32];
  snprintf(suffix, sizeof suffix, o->separate ? "_%%d.%s" : ".%s", type);
  return o->output ? strdup(o->output) : cli_out_path(o->out_dir, in, suffix);
}

/* One input: checked, its output's path, the work. Returns 1 on failure
 * (reported). */
static int run_input(cli *c, const opts *o, const char *in, const char *type) {
  if (cli_check_input(c, in)) return 1;
  char *out = output_of(o, in, type);
  int failed = 1;
  cli_files(c, in, out);
  if (!out) cli_error(c, in, "out of memory");
  else failed = run_one(c, o, in, out);
  cli_files(c, NULL, NULL);
  free(out);
  return failed;
}

/* Every file the run would write (each level a pattern could name, the
 * contact sheet) checked against the inputs and each other, before any
 * work. 1 when refused (said). */
static int check_outputs(cli *c, const opts *o, const char *const *in, int n, const char *type) {
  const int per = TK_MAX_LEVELS;
  char **out = calloc((size_t)n * per + 1, sizeof *out);
  const char **owner = calloc((size_t)n * per + 1, sizeof *owner);
  int bad = !out || !owner, m = 0;
  for (int i = 0; i < n && !bad; i++) {
    char *p = output_of(o, in[i], type);
    bad = !p;
    const int levels = p && has_pattern(p) ? per : 1;
    for (int k = 0; p && k < levels && !bad; k++, m++) {
      owner[m] = in[i];
      bad = !(out[m] = levels > 1 ? level_path(p, k) : strdup(p));
    }
    free(p);
  }
  if (!bad && o->sheet) bad = !(out[m++] = strdup(o->sheet));
  if (bad) cli_error(c, NULL, "out of memory");
  else if (o->num_mipimages) { /* the levels given are inputs too */
    const char *ins[TK_MAX_LEVELS];
    ins[0] = in[0];
    for (int k = 0; k < o->num_mipimages; k++) ins[k + 1] = o->mipimages[k];
    bad = cli_check_outputs(c, ins, 1 + o->num_mipimages, (const char *const *)out, owner, m);
  } else bad = cli_check_outputs(c, in, n, (const char *const *)out, owner, m);
  for (int j = 0; out && j < m; j++) free(out[j]);
  free(out);
  free(owner);
  return bad;
}

static tk_wrap parse_wrap(cli *c, const char *opt, const char *v) {
  tk_wrap w;
  if (!strcmp(v, "periodic")) return TK_WRAP_REPEAT; /* maketx's and OpenImageIO's word */
  if (tk_wrap_parse(v, &w)) cli_usage_error(c, "%s wants clamp, repeat or mirror, not '%s'", opt, v);
  return w;
}

int main(int argc, char **argv) {
  cli c;
  cli_passive_threads(argv);
  cli_init(&c, "texmip", usage);
  argv[0] = (char *)c.prog; /* getopt's messages name the tool, not its path */
  opts o;
  memset(&o, 0, sizeof o);
  tk_mip_opts_init(&o.mip);
  enum { O_OUT_DIR = 256, O_SEP, O_FILTER, O_WRAP, O_SWRAP, O_TWRAP, O_CS, O_DATA, O_NORMAL, O_COV,
         O_LEVELS, O_MIN, O_L0, O_FORMAT, O_SHEET, O_JSON, O_COMP, O_NOMIP, O_STATS, O_OIIO, O_TILE, O_NCH,
         O_CHECKNAN, O_CONST, O_MONO, O_OPAQUE, O_ENVLATL, O_NOAVG, O_FIXNAN, O_RESIZE, O_ATTRIB, O_SATTRIB, O_CHNAMES, O_UNPREMULT, O_DX10,
         O_HICOMP, O_SHARPEN, O_MIPIMAGE, O_ASIS };
  static const struct option longopts[] = {
      CLI_LONG_OPTS,
      {"output", required_argument, 0, 'o'}, {"out-dir", required_argument, 0, O_OUT_DIR},
      {"type", required_argument, 0, 't'}, {"separate", no_argument, 0, O_SEP},
      {"filter", required_argument, 0, O_FILTER}, {"wrap", required_argument, 0, O_WRAP},
      {"swrap", required_argument, 0, O_SWRAP}, {"twrap", required_argument, 0, O_TWRAP},
      {"colorspace", required_argument, 0, O_CS}, {"data", no_argument, 0, O_DATA},
      {"normal-map", no_argument, 0, O_NORMAL}, {"alpha-coverage", required_argument, 0, O_COV},
      {"levels", required_argument, 0, O_LEVELS}, {"min-size", required_argument, 0, O_MIN},
      {"from-level0", no_argument, 0, O_L0}, {"format", required_argument, 0, O_FORMAT},
      {"contact-sheet", required_argument, 0, O_SHEET}, {"update", no_argument, 0, 'u'},
      {"json", no_argument, 0, O_JSON}, {"compression", required_argument, 0, O_COMP},
      {"nomipmap", no_argument, 0, O_NOMIP}, {"runstats", no_argument, 0, O_STATS},
      {"stats", no_argument, 0, O_STATS}, {"oiio", no_argument, 0, O_OIIO}, {"tile", required_argument, 0, O_TILE},
      {"nchannels", required_argument, 0, O_NCH}, {"checknan", no_argument, 0, O_CHECKNAN},
      {"constant-color-detect", no_argument, 0, O_CONST}, {"monochrome-detect", no_argument, 0, O_MONO},
      {"opaque-detect", no_argument, 0, O_OPAQUE}, {"envlatl", no_argument, 0, O_ENVLATL},
      {"no-compute-average", no_argument, 0, O_NOAVG}, {"fixnan", required_argument, 0, O_FIXNAN},
      {"resize", no_argument, 0, O_RESIZE}, {"attrib", required_argument, 0, O_ATTRIB},
      {"sattrib", required_argument, 0, O_SATTRIB}, {"chnames", required_argument, 0, O_CHNAMES},
      {"unpremult", no_argument, 0, O_UNPREMULT}, {"dds-dx10", no_argument, 0, O_DX10},
      {"hicomp", no_argument, 0, O_HICOMP}, {"sharpen", required_argument, 0, O_SHARPEN},
      {"mipimage", required_argument, 0, O_MIPIMAGE}, {"noresize", no_argument, 0, O_ASIS},
      {"fullpixels", no_argument, 0, O_ASIS}, {"sansattrib", no_argument, 0, O_ASIS}, {0, 0, 0, 0}};
  int opt;
  while ((opt = getopt_long(argc, argv, CLI_SHORT_OPTS "o:t:ud:", longopts, NULL)) != -1) {
    if (cli_common(&c, opt, optarg)) continue;
    switch (opt) {
    case 'o': o.output = cli_path(&c, "-o", optarg); break;
    case O_OUT_DIR: { /* "tex/" names tex/x.tx, not tex//x.tx */
      size_t len = strlen(optarg);
      while (len > 1 && optarg[len - 1] == '/') optarg[--len] = 0;
      o.out_dir = cli_path(&c, "--out-dir", optarg);
      break;
    }
    case 't': o.type = optarg[0] == '.' ? optarg + 1 : optarg; break;
    case O_SEP: o.separate = 1; break;
    case O_FILTER:
      if (tk_mip_filter_parse(optarg, &o.mip.filter))
        cli_usage_error(&c, "--filter wants box, triangle, kaiser, lanczos3, mitchell, min, max, gaussian, "
                            "catmull-rom, blackman-harris, b-spline or cubic, not '%s'", optarg);
      break;
    case O_WRAP: o.mip.wrap_s = o.mip.wrap_t = parse_wrap(&c, "--wrap", optarg); break;
    case O_SWRAP: o.mip.wrap_s = parse_wrap(&c, "--swrap", optarg); break;
    case O_TWRAP: o.mip.wrap_t = parse_wrap(&c, "--twrap", optarg); break;
    case O_CS:
      if (tk_colorspace_parse(optarg, &o.mip.colorspace))
        cli_usage_error(&c, "--colorspace: '%s' is not sRGB, linear, ACEScg or data", optarg);
      break;
    case O_DATA: o.mip.data = 1; break;
    case O_NORMAL: o.mip.normal_map = 1; break;
    case O_COV: {
      char *end;
      double t = strtod(optarg, &end);
      if (*end || end == optarg || !(t > 0 && t < 1))
        cli_usage_error(&c, "--alpha-coverage wants a threshold between 0 and 1, not '%s'", optarg);
      o.mip.alpha_coverage = (float)t;
      break;
    }
    case O_LEVELS: o.mip.max_levels = (int)cli_int(&c, "--levels", optarg, 1, TK_MAX_LEVELS); break;
    case O_MIN: o.mip.min_size = (int)cli_int(&c, "--min-size", optarg, 1, 65536); break;
    case O_L0: o.mip.from_level0 = 1; break;
    case O_FORMAT: o.format = cli_format(&c, "--format", optarg); break;
    case 'd': { /* maketx -d */
      static const char *names[] = {"uint8", "uint16", "half", "float"};
      int i = 0;
      while (i < 4 && strcmp(optarg, names[i])) i++;
      if (i == 4) cli_usage_error(&c, "-d wants uint8, uint16, half or float, not '%s'", optarg);
      o.format = (tk_format)(TK_FORMAT_U8 + i);
      break;
    }
    case O_NOMIP: o.mip.max_levels = 1; break;
    case O_STATS: c.verbose = 1; break;
    case O_OIIO: break; /* maketx's OpenImageIO preset is texmip's defaults */
    case O_UNPREMULT: break; /* colour is converted straight and filtered weighted by alpha always */
    case O_ASIS: break; /* maketx's --noresize, --fullpixels, --sansattrib: what texmip always does */
    case O_DX10: o.dds_dx10 = 1; break;
    case O_TILE: {
      const long w = cli_int(&c, "--tile", optarg, 16, 4096);
      if (optind >= argc) cli_usage_error(&c, "--tile wants a width and a height");
      const long h = cli_int(&c, "--tile", argv[optind++], 16, 4096);
      if (w != h || w % 16) cli_usage_error(&c, "--tile: tiles are square, a multiple of 16 (not %ldx%ld)", w, h);
      o.tile = (int)w;
      break;
    }
    case O_NCH: o.nchannels = (int)cli_int(&c, "--nchannels", optarg, 1, 4); break;
    case O_CHECKNAN: o.checknan = 1; break;
    case O_FIXNAN: /* maketx's modes; texmip's default stays black */
      if (strcmp(optarg, "none") && strcmp(optarg, "black") && strcmp(optarg, "box3"))
        cli_usage_error(&c, "--fixnan wants none, black or box3, not '%s'", optarg);
      o.mip.keep_nonfinite = !strcmp(optarg, "none");
      o.mip.nonfinite_box3 = !strcmp(optarg, "box3");
      break;
    case O_RESIZE: o.mip.resize_pow2 = 1; break;
    case O_HICOMP: o.mip.hicomp = 1; break;
    case O_SHARPEN: {
      char *end;
      const double v = strtod(optarg, &end);
      if (*end || end == optarg || !(v >= 0 && v <= 1000))
        cli_usage_error(&c, "--sharpen wants an amount from 0 to 1000, not '%s'", optarg);
      o.mip.sharpen = (float)v;
      break;
    }
    case O_MIPIMAGE:
      if (o.num_mipimages == TK_MAX_LEVELS - 1) cli_usage_error(&c, "--mipimage: at most %d levels", TK_MAX_LEVELS - 1);
      o.mipimages[o.num_mipimages++] = optarg;
      break;
    case O_CHNAMES: { /* maketx's comma-separated names */
      snprintf(o.chbuf, sizeof o.chbuf, "%s", optarg);
      o.num_chnames = 0;
      for (char *p = o.chbuf;;) {
        char *comma = strchr(p, ',');
        if (comma) *comma = 0;
        if (o.num_chnames == 4 || !*p) cli_usage_error(&c, "--chnames wants 1 to 4 names, not '%s'", optarg);
        o.chnames[o.num_chnames++] = p;
        if (!comma) break;
        p = comma + 1;
      }
      break;
    }
    case O_ATTRIB:
    case O_SATTRIB: { /* NAME VALUE */
      const char *opt_name = opt == O_ATTRIB ? "--attrib" : "--sattrib";
      if (optind >= argc) cli_usage_error(&c, "%s wants a name and a value", opt_name);
      if (o.num_attrs == 64) cli_usage_error(&c, "%s: at most 64 attributes", opt_name);
      if (!*optarg) cli_usage_error(&c, "%s: an empty name", opt_name);
      const char *v = argv[optind++];
      o.attrs[o.num_attrs++] = (tk_attr){optarg, v, opt == O_ATTRIB ? attr_type_of(v) : TK_ATTR_STRING, 0};
      break;
    }
    case O_CONST: o.detect_constant = 1; break;
    case O_MONO: o.detect_mono = 1; break;
    case O_OPAQUE: o.detect_opaque = 1; break;
    case O_ENVLATL: o.envlatl = 1, o.mip.wrap_s = TK_WRAP_REPEAT, o.mip.wrap_t = TK_WRAP_CLAMP; break;
    case O_NOAVG: o.no_average = 1; break;
    case O_SHEET: o.sheet = optarg; break;
    case 'u': o.update = 1; break;
    case O_JSON: o.json = 1; break;
    case O_COMP:
      if (!strcmp(optarg, "none") || !strcmp(optarg, "zip")) {
        o.compression = optarg;
      } else if (!strncmp(optarg, "zip:", 4)) {
        o.compression = "zip";
        o.zip_level = (int)cli_int(&c, "--compression zip:", optarg + 4, 1, 12);
      } else {
        cli_usage_error(&c, "--compression wants none, zip or zip:LEVEL (1-12), not '%s'", optarg);
      }
      break;
    }
  }
  cli_ready(&c);
  int n = argc - optind;
  if (n < 1) cli_usage_error(&c, "no input");
  if (!o.output == !o.out_dir) cli_usage_error(&c, "give either -o OUTPUT or --out-dir DIR");
  if (o.output && n > 1) cli_usage_error(&c, "-o takes one input; use --out-dir for %d", n);
  if (o.sheet && n > 1) cli_usage_error(&c, "--contact-sheet takes one input");
  if (o.num_mipimages && (o.detect_constant || o.detect_mono || o.detect_opaque || o.mip.resize_pow2))
    cli_usage_error(&c, "--mipimage: not with --resize or the --*-detect options (they change the levels' shape)");
  if (o.num_mipimages && n > 1) cli_usage_error(&c, "--mipimage goes with one input");
  if (o.separate && !o.out_dir) cli_usage_error(&c, "--separate goes with --out-dir; with -o, put %%d in the name");
  const char *type = o.type ? o.type : "tx";
  /* the options as given, whose stamp -u compares (the output records the
   * values they took: describe) */
  snprintf(o.signature, sizeof o.signature,
           "texmip filter=%s wrap=%s,%s cs=%s data=%d normal=%d coverage=%g levels=%d min=%d l0=%d format=%s "
           "compression=%s:%d tile=%d nchannels=%d detect=%d%d%d envlatl=%d average=%d fixnan=%d%d resize=%d dx10=%d hicomp=%d sharpen=%g",
           tk_mip_filter_name(o.mip.filter), tk_wrap_name(o.mip.wrap_s), tk_wrap_name(o.mip.wrap_t),
           tk_colorspace_name(o.mip.colorspace), o.mip.data, o.mip.normal_map, (double)o.mip.alpha_coverage,
           o.mip.max_levels, o.mip.min_size, o.mip.from_level0, tk_format_name(o.format),
           o.compression ? o.compression : "zip", o.zip_level, o.tile, o.nchannels, o.detect_constant,
           o.detect_mono, o.detect_opaque, o.envlatl, !o.no_average, o.mip.keep_nonfinite, o.mip.nonfinite_box3,
           o.mip.resize_pow2, o.dds_dx10, o.mip.hicomp, (double)o.mip.sharpen);
  for (int k = 0; k < o.num_chnames; k++) { /* the channel names */
    const size_t len = strlen(o.signature);
    snprintf(o.signature + len, sizeof o.signature - len, "%s%s", k ? "," : " chnames=", o.chnames[k]);
  }
  for (int k = 0; k < o.num_mipimages; k++) { /* the levels given, by their names' stamp */
    char stamp[40];
    uptodate_stamp(o.mipimages[k], stamp, sizeof stamp);
    const size_t len = strlen(o.signature);
    snprintf(o.signature + len, sizeof o.signature - len, " mip%d=%s", k + 1, stamp);
  }
  for (int k = 0; k < o.num_attrs; k++) { /* the attributes, by their stamp */
    char both[8192], stamp[40];
    snprintf(both, sizeof both, "%d %s=%s", (int)o.attrs[k].type, o.attrs[k].name, o.attrs[k].value);
    uptodate_stamp(both, stamp, sizeof stamp);
    const size_t len = strlen(o.signature);
    snprintf(o.signature + len, sizeof o.signature - len, "%s", stamp);
  }
  if (o.out_dir && cli_make_dir(&c, o.out_dir)) return CLI_EXIT_FAIL;
  if (check_outputs(&c, &o, (const char *const *)argv + optind, n, type)) return CLI_EXIT_FAIL;
  int failed = 0;
  /* several inputs: as many at a time as there are threads (reading and
   * writing a file is mostly one thread's work), the threads shared out */
  int total = c.threads;
#ifdef _OPENMP
  if (total <= 0) total = omp_get_max_threads();
#endif
  const int jobs = n > 1 && total > 1 ? (n < total ? n : total) : 1;
  const int per = jobs > 1 && total / jobs > 1 ? total / jobs : 1;
  if (jobs == 1) { /* one file at a time, outside any parallel region (in one, even an
                      inactive one, every parallel region of the library would
                      start threads of its own instead of reusing its pool) */
    for (int i = 0; i < n; i++) {
      cli_task(&c, argv[optind + i], i + 1, n);
      cli_set_begin(&c); /* the file, or its level files, all or nothing */
      const int bad = cli_set_end(&c, run_input(&c, &o, argv[optind + i], type));
      if (bad && o.json) cli_say_failed(&c, argv[optind + i], NULL);
      failed += bad;
      cli_done(&c);
    }
  } else {
    int done = 0;
#ifdef _OPENMP
    if (per > 1) omp_set_max_active_levels(2);
#pragma omp parallel for schedule(dynamic, 1) num_threads(jobs) reduction(+ : failed)
#endif
    for (int i = 0; i < n; i++) {
      cli w; /* one file's state */
      cli_worker_init(&w, &c, per);
      cli_set_begin(&w);
      const int bad = cli_set_end(&w, run_input(&w, &o, argv[optind + i], type));
      if (bad && o.json) cli_say_failed(&w, argv[optind + i], NULL);
      failed += bad;
#ifdef _OPENMP
#pragma omp critical(texmip_count)
#endif
      cli_count(&c, ++done, n);
    }
  }
  if (jobs > 1) cli_done(&c);
  if (failed && n > 1) cli_error(&c, NULL, "%d of %d inputs failed", failed, n);
  return failed ? CLI_EXIT_FAIL : CLI_EXIT_OK;
}
