/* texconv: read images and meshes, write converted copies, report what was
 * read. The foundation's end-to-end path: file -> tk_image / tk_mesh -> file. */
#define _POSIX_C_SOURCE 200809L
#include "cli.h"
#include "uptodate.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static const char usage[] =
    "usage: texconv [options] INPUT... (-o OUTPUT | --out-dir DIR)\n"
    "Reads images (PNG, JPEG, TIFF, EXR, HDR, TGA, PNM, DDS, ...) and meshes\n"
    "(OBJ, OFF, PLY, STL), writes converted copies, and prints what it read.\n"
    "\n"
    "  -o, --output FILE     the output, for one input; its extension picks the format\n"
    "      --out-dir DIR     write DIR/NAME.TYPE for every input\n"
    "  -t, --type EXT        output type with --out-dir: png, tif, exr, hdr, jpg\n"
    "                        (images; default: png for 8/16-bit, exr for float);\n"
    "                        meshes are always written as obj\n"
    "      --format F        storage: u8, u16, f16, f32 (default: the input's)\n"
    "      --colorspace CS   convert colour to CS (sRGB, linear, ACEScg, or a name\n"
    "                        in $OCIO's config); default: keep the input's\n"
    "      --from CS         the inputs' colour space, overriding their tags\n"
    "      --feature-angle A dihedral angle (degrees) above which a mesh edge\n"
    "                        counts as a feature edge in the report (default 30)\n"
    "      --json            the report as one JSON object a line\n"
    "  -u, --update          skip images whose output is newer than the input and made\n"
    "                        with the same options (recorded in its Software: EXR,\n"
    "                        TIFF, ...; a PNG or mesh output is always remade)\n";

typedef struct opts {
  const char *output, *out_dir, *type, *colorspace, *from;
  tk_format format;
  double feature_angle;
  int json, update;
  char stamp[40]; /* the options stamp (uptodate.h), recorded in each output */
} opts;

static int is_mesh(const char *path) {
  const char *dot = strrchr(path, '.');
  if (!dot) return 0;
  const char *exts[] = {".obj", ".off", ".ply", ".stl", ".OBJ", ".OFF", ".PLY", ".STL"};
  for (size_t i = 0; i < sizeof exts / sizeof exts[0]; i++)
    if (!strcmp(dot, exts[i])) return 1;
  return 0;
}

static int convert_image(cli *c, const opts *o, const char *in, const char *out) {
  tk_image img;
  if (tk_image_read(&c->ctx, in, &img)) return 1;
  tk_colorspace cs_in = img.colorspace;
  if (o->from && tk_colorspace_parse(o->from, &cs_in) == TK_OK) img.colorspace = cs_in;
  if (img.colorspace == TK_COLOR_UNKNOWN && img.format != TK_FORMAT_F32 && img.format != TK_FORMAT_F16)
    img.colorspace = TK_COLOR_SRGB; /* 8/16-bit colour is sRGB unless told */
  tk_image work = img, tmp = {0};
  int rc = 0;
  const char *ext = strrchr(out, '.');
  int float_out = ext && (!strcmp(ext, ".exr") || !strcmp(ext, ".hdr"));
  tk_format fmt = o->format ? o->format : float_out && img.format <= TK_FORMAT_U16 ? TK_FORMAT_F16 : img.format;
  const char *target = o->colorspace;
  /* float files hold linear light: linearize sRGB on the way unless told */
  if (!target && float_out && img.colorspace == TK_COLOR_SRGB) target = "linear";
  if (target) {
    tk_colorspace cs_out;
    if (tk_colorspace_parse(target, &cs_out) == TK_OK && cs_out != TK_COLOR_UNKNOWN &&
        (cs_out == TK_COLOR_DATA) == (img.colorspace == TK_COLOR_DATA)) {
      /* one of the built-in spaces: the core converts exactly */
      if (tk_image_convert_new(&c->ctx, &img, fmt, img.channels, cs_out, img.alpha, &tmp)) rc = 1;
    } else {
      /* a config's space: through OpenColorIO in float */
      if (tk_image_convert_new(&c->ctx, &img, TK_FORMAT_F32, img.channels, TK_COLOR_UNKNOWN,
                               img.alpha, &tmp) ||
          tk_color_convert(&c->ctx, &tmp, o->from ? o->from : tk_colorspace_name(img.colorspace),
                           target))
        rc = 1;
      tmp.colorspace = TK_COLOR_UNKNOWN;
    }
    work = tmp;
  }
  tk_write_opts wo;
  tk_write_opts_init(&wo);
  wo.format = fmt;
  char record[600];
  snprintf(record, sizeof record, "texconv format=%s cs=%s%s", tk_format_name(fmt), tk_colorspace_name(work.colorspace),
           o->stamp);
  wo.options = record;
  if (!rc && tk_image_write(&c->ctx, out, &work, &wo)) rc = 1;
  if (!rc && (o->json || !c->quiet)) {
    static const char *layout[] = {"", "grey", "grey+alpha", "RGB", "RGBA"};
    const char *ch = img.alpha == TK_ALPHA_NONE && img.channels == 2 ? "2-channel"
                     : img.alpha == TK_ALPHA_NONE && img.channels == 4 ? "4-channel"
                                                                      : layout[img.channels];
    cli_out_begin(c);
    if (o->json) {
      cli_json_field("{", "input", in);
      printf(",\"kind\":\"image\",\"width\":%d,\"height\":%d,\"channels\":%d,\"format\":\"%s\","
             "\"colorspace\":\"%s\",\"alpha\":\"%s\",\"output\":",
             img.width, img.height, img.channels, tk_format_name(img.format),
             tk_colorspace_name(img.colorspace),
             img.alpha == TK_ALPHA_NONE ? "none" : img.alpha == TK_ALPHA_STRAIGHT ? "straight" : "premultiplied");
      cli_json_str(out);
      printf("}\n");
    } else {
      printf("%s: image %dx%d %s %s %s%s -> %s\n", in, img.width, img.height, ch,
             tk_format_name(img.format), tk_colorspace_name(img.colorspace),
             img.alpha == TK_ALPHA_PREMULTIPLIED ? " premultiplied" : "", out);
    }
    cli_out_end(c);
  }
  tk_image_free(&c->ctx, &tmp);
  tk_image_free(&c->ctx, &img);
  return rc;
}

static int convert_mesh(cli *c, const opts *o, const char *in, const char *out, const char *mtl) {
  tk_mesh m;
  tk_mesh_read_opts ro;
  tk_mesh_read_opts_init(&ro);
  if (tk_mesh_read(&c->ctx, in, &ro, &m)) return 1;
  /* the MTL the input named, and its maps, are inputs too */
  const char *outs[2] = {out, m.num_materials ? mtl : NULL};
  if (cli_check_mesh_outputs(c, in, &m, outs, 2)) {
    tk_mesh_free(&c->ctx, &m);
    return 1;
  }
  int rc = 0;
  tk_adjacency adj = {0};
  int have_adj = tk_mesh_adjacency(&c->ctx, &m, o->feature_angle, &adj) == TK_OK;
  if (tk_mesh_write_obj(&c->ctx, out, &m)) rc = 1;
  if (!rc && (o->json || !c->quiet)) {
    float lo[3], hi[3];
    tk_mesh_bounds(&m, lo, hi);
    cli_out_begin(c);
    if (o->json) {
      cli_json_field("{", "input", in);
      printf(",\"kind\":\"mesh\",\"vertices\":%d,\"triangles\":%d,\"polygons\":%d,\"materials\":%d,"
             "\"uv\":%s,\"normals\":%s",
             m.num_vertices, m.num_faces, m.num_polygons, m.num_materials,
             m.corner_uv ? "true" : "false", m.corner_normal ? "true" : "false");
      if (have_adj)
        printf(",\"edges\":%d,\"boundary_edges\":%d,\"feature_edges\":%d,\"nonmanifold_edges\":%d",
               adj.num_edges, adj.num_boundary_edges, adj.num_feature_edges, adj.num_nonmanifold_edges);
      printf(",\"output\":");
      cli_json_str(out);
      printf("}\n");
    } else {
      printf("%s: mesh %d vertices, %d triangles from %d polygons, %d materials, u-v %s, normals %s",
             in, m.num_vertices, m.num_faces, m.num_polygons, m.num_materials,
             m.corner_uv ? "yes" : "no", m.corner_normal ? "yes" : "no");
      if (have_adj)
        printf(", %d edges (%d boundary, %d feature at %g deg, %d non-manifold)", adj.num_edges,
               adj.num_boundary_edges, adj.num_feature_edges, o->feature_angle,
               adj.num_nonmanifold_edges);
      printf(", bounds [%g %g %g]..[%g %g %g] -> %s\n", lo[0], lo[1], lo[2], hi[0], hi[1], hi[2], out);
    }
    cli_out_end(c);
  }
  tk_adjacency_free(&c->ctx, &adj);
  tk_mesh_free(&c->ctx, &m);
  return rc;
}

/* The output of one input: -o's, or DIR/NAME.TYPE (TYPE: -t's, obj for
 * meshes, exr for float images, else png); malloc'd. */
static char *plan_output(cli *c, const opts *o, const char *in) {
  if (o->output) return strdup(o->output);
  const char *ext = is_mesh(in) ? "obj" : o->type;
  if (!ext) {
    tk_image info;
    tk_ctx quiet = c->ctx;
    quiet.log = tk_log_discard;
    ext = "png";
    if (tk_image_read_info(&quiet, in, &info) == TK_OK &&
        (info.format == TK_FORMAT_F16 || info.format == TK_FORMAT_F32))
      ext = "exr";
  }
  char suffix[16];
  snprintf(suffix, sizeof suffix, ".%s", ext);
  return cli_out_path(o->out_dir, in, suffix);
}

/* NAME.mtl beside NAME.obj, where tk_mesh_write_obj puts the materials. */
static char *side_mtl(const char *obj) {
  const size_t n = strlen(obj) + 5;
  char *p = malloc(n);
  if (p) (void)tk_mesh_mtl_path(obj, p, n);
  return p;
}

int main(int argc, char **argv) {
  cli c;
  cli_passive_threads(argv);
  cli_init(&c, "texconv", usage);
  argv[0] = (char *)c.prog; /* getopt's messages name the tool, not its path */
  opts o = {.feature_angle = 30.0};
  enum { OPT_OUT_DIR = 256, OPT_FORMAT, OPT_CS, OPT_FROM, OPT_JSON, OPT_ANGLE, OPT_UPDATE };
  static const struct option longopts[] = {
      CLI_LONG_OPTS,
      {"output", required_argument, 0, 'o'},
      {"out-dir", required_argument, 0, OPT_OUT_DIR},
      {"type", required_argument, 0, 't'},
      {"format", required_argument, 0, OPT_FORMAT},
      {"colorspace", required_argument, 0, OPT_CS},
      {"from", required_argument, 0, OPT_FROM},
      {"feature-angle", required_argument, 0, OPT_ANGLE},
      {"json", no_argument, 0, OPT_JSON},
      {"update", no_argument, 0, 'u'},
      {0, 0, 0, 0}};
  int opt;
  while ((opt = getopt_long(argc, argv, CLI_SHORT_OPTS "o:t:u", longopts, NULL)) != -1) {
    if (cli_common(&c, opt, optarg)) continue;
    switch (opt) {
    case 'o': o.output = cli_path(&c, "-o", optarg); break;
    case OPT_OUT_DIR: o.out_dir = cli_path(&c, "--out-dir", optarg); break;
    case 't': o.type = optarg[0] == '.' ? optarg + 1 : optarg; break;
    case OPT_FORMAT: o.format = cli_format(&c, "--format", optarg); break;
    case OPT_CS: o.colorspace = optarg; break;
    case OPT_FROM: {
      tk_colorspace cs;
      const char *env = getenv("OCIO");
      /* a name only a config knows is checked by OpenColorIO when used */
      if (tk_colorspace_parse(optarg, &cs) != TK_OK && !(env && *env))
        cli_usage_error(&c, "--from: '%s' is not sRGB, linear, ACEScg or data, and no $OCIO config is set",
                        optarg);
      o.from = optarg;
      break;
    }
    case OPT_JSON: o.json = 1; break;
    case 'u': o.update = 1; break;
    case OPT_ANGLE: {
      char *end;
      o.feature_angle = strtod(optarg, &end);
      if (*end || end == optarg || !(o.feature_angle >= 0 && o.feature_angle <= 180)) /* NaN too */
        cli_usage_error(&c, "--feature-angle wants degrees from 0 to 180, not '%s'", optarg);
      break;
    }
    }
  }
  cli_ready(&c);
  int n = argc - optind;
  if (n < 1) cli_usage_error(&c, "no input");
  if (!o.output == !o.out_dir) cli_usage_error(&c, "give either -o OUTPUT or --out-dir DIR");
  if (o.output && n > 1) cli_usage_error(&c, "-o takes one input; use --out-dir for %d", n);
  if (o.out_dir && cli_make_dir(&c, o.out_dir)) return CLI_EXIT_FAIL;
  /* the options that change an image's output, whose stamp -u compares */
  char given[600];
  snprintf(given, sizeof given, "texconv format=%s colorspace=%s from=%s", tk_format_name(o.format),
           o.colorspace ? o.colorspace : "-", o.from ? o.from : "-");
  uptodate_stamp(given, o.stamp, sizeof o.stamp);
  /* every output planned (a mesh's MTL beside its OBJ included) and checked
   * against every input before anything is written */
  const char **in = calloc((size_t)n, sizeof *in);
  char **out = calloc((size_t)n, sizeof *out), **mtl = calloc((size_t)n, sizeof *mtl);
  const char **planned = calloc(2 * (size_t)n, sizeof *planned), **owner = calloc(2 * (size_t)n, sizeof *owner);
  int failed = 0, refused = !in || !out || !mtl || !planned || !owner;
  if (refused) cli_error(&c, NULL, "out of memory");
  for (int i = 0; i < n && !refused; i++) {
    in[i] = argv[optind + i];
    cli_error_clear();
    if (cli_check_input(&c, in[i])) {
      if (o.json) cli_say_failed(&c, in[i], NULL);
      failed++;
      in[i] = NULL;
      continue;
    }
    refused = !(out[i] = plan_output(&c, &o, in[i])) || (is_mesh(in[i]) && !(mtl[i] = side_mtl(out[i])));
    if (refused) {
      cli_error(&c, NULL, "out of memory");
    } else if (is_mesh(in[i]) && cli_other_ext(out[i], "obj")) { /* not an OBJ under another name */
      cli_error(&c, out[i], "texconv writes meshes as OBJ only (NAME.obj), for the mesh %s", in[i]);
      refused = 1;
    }
    planned[2 * i] = out[i];
    planned[2 * i + 1] = mtl[i];
    owner[2 * i] = owner[2 * i + 1] = in[i];
  }
  if (!refused) refused = cli_check_outputs(&c, in, n, planned, owner, 2 * n);
  for (int i = 0; i < n && !refused; i++) {
    if (!in[i]) continue;
    cli_task(&c, in[i], i + 1, n);
    cli_files(&c, in[i], out[i]);
    if (o.update && !is_mesh(in[i]) && uptodate_check(&c.ctx, &in[i], 1, out[i], given)) {
      cli_say_up_to_date(&c, in[i], out[i], o.json);
    } else {
      cli_set_begin(&c); /* an OBJ and its MTL together or not at all */
      const int bad = cli_set_end(&c, is_mesh(in[i]) ? convert_mesh(&c, &o, in[i], out[i], mtl[i])
                                                     : convert_image(&c, &o, in[i], out[i]));
      if (bad && o.json) cli_say_failed(&c, in[i], out[i]);
      failed += bad;
    }
    cli_files(&c, NULL, NULL);
    cli_done(&c);
  }
  for (int i = 0; out && mtl && i < n; i++) free(out[i]), free(mtl[i]);
  free(in), free(out), free(mtl), free(planned), free(owner);
  if (refused) return CLI_EXIT_FAIL;
  if (failed && n > 1) cli_error(&c, NULL, "%d of %d inputs failed", failed, n);
  return failed ? CLI_EXIT_FAIL : CLI_EXIT_OK;
}
