/* texpreview: a mesh lit, shaded and textured into an image by the
 * reference rasterizer (lib/raster). */
#define _POSIX_C_SOURCE 200809L
#include "cli.h"
#include "preview_maps.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

static const char usage[] =
    "usage: texpreview [options] MESH... (-o OUTPUT.png | --out-dir DIR)\n"
    "       texpreview [options] --scene SCENE... (-o OUTPUT.png | --out-dir DIR)\n"
    "Renders a mesh (OBJ with its MTL materials and diffuse maps, OFF, PLY, STL) with\n"
    "the reference rasterizer: Phong lighting, flat/Gouraud/Phong shading, mip-mapped\n"
    "textures, by OpenGL's rules.\n"
    "\n"
    "  -o, --output FILE      the output image (PNG, EXR, ...), for one input\n"
    "      --out-dir DIR      write DIR/NAME.png for every input\n"
    "      --size WxH         image size (default 512x512)\n"
    "      --camera EX EY EZ TX TY TZ   eye and target (default: framed automatically)\n"
    "      --fov DEGREES      vertical field of view (default 40)\n"
    "      --shading S        phong (default), gouraud, flat (constant), unlit\n"
    "      --specular S       phong ((R.V)^n, default) or blinn ((N.H)^n, as GL)\n"
    "      --light X Y Z W    a white light (W 0: direction toward it; 1: a point);\n"
    "                         give several; default: one over the camera's shoulder\n"
    "      --attenuation C1 C2 C3  of the lights given so far (default 1 0 0)\n"
    "      --ambient R G B    global ambient light (default 0.2 0.2 0.2)\n"
    "      --infinite-viewer  V = (0, 0, 1) (GL's default); default: a local viewer\n"
    "      --color R G B      material of every face (diffuse; linear 0..1)\n"
    "      --texture FILE     diffuse map of every face (default: the MTL's map_Kd)\n"
    "      --filter F         min filter: nearest, linear, nearest_mipmap_nearest,\n"
    "                         linear_mipmap_nearest, nearest_mipmap_linear,\n"
    "                         linear_mipmap_linear (trilinear, default)\n"
    "      --mag-filter F     nearest or linear (default)\n"
    "      --wrap W           repeat (default), clamp, mirror\n"
    "      --tex-env E        modulate (default), replace, decal\n"
    "      --crease DEGREES   normals: edges sharper than this stay hard (default 30)\n"
    "      --background R G B A  (default 0 0 0 0: transparent)\n"
    "      --cull             do not draw back faces\n"
    "      --gl               fixed-function OpenGL exactly: stored texture values,\n"
    "                         Blinn specular, infinite viewer, round(255 c) output\n"
    "      --strict           a missing texture is an error (default: a warning)\n"
    "      --scene            the inputs are scene files (lib/include/texkit/raster.h\n"
    "                         documents them); the options above are their defaults\n"
    "      --texgen G         u-v from positions: object-linear (u = x, v = y), sphere-map\n"
    "      --json             one JSON object a line per input\n"
    "      --ssaa N           N x N samples a pixel, averaged in linear light (1..16)\n"
    "      --dither           ordered dithering of the 8-bit output (no banding)\n"
    "      --depth FILE       also the depth: .exr the eye-space distance along the view\n"
    "                         (0: nothing drawn); .png grey, nearest white, farthest dark\n"
    "      --normals FILE     also the eye-space normals: .exr as they are, .png as\n"
    "                         0.5 + 0.5 n (x right, y up, z toward the eye)\n"
    "      --compare WHAT     three renders side by side, labelled: shading (constant |\n"
    "                         gouraud | phong) or filter (nearest | bilinear | trilinear)\n"
    "Environments and the other maps (not with --gl; MTL: map_Ks map_Ns map_d map_Ke\n"
    "norm bump/map_bump -bm, refl -type sphere|cube_*; illum 3 reflects --env):\n"
    "      --env FILE         an environment (any envbake layout) lighting every\n"
    "                         surface with its irradiance (no default light then)\n"
    "                         and drawn as the background\n"
    "      --env-layout L     its layout when its shape does not say (sphere, octahedral)\n"
    "      --no-env-background  keep --background behind the objects\n"
    "      --reflect          every face mirrors --env (times its specular colour)\n"
    "      --normal-map FILE  tangent-space normal map of every face (+Y; --flip-y: -Y)\n"
    "      --flip-y           normal maps are -Y (DirectX), as texbump --flip-y writes\n"
    "      --bump FILE        height map of every face (Blinn's bump mapping)\n"
    "      --bump-scale S     world height of a height value of 1, in u-v units (default 1)\n"
    "      --displace FILE    height map moving every face's surface along its normals\n"
    "                         (cut to about a pixel on screen; MTL: disp)\n"
    "      --displace-scale S object units of a height value of 1 (default 1)\n";

typedef struct opts {
  const char *output, *out_dir, *texture;
  const char *depth, *normals; /* the extra passes' files, or NULL */
  int compare;              /* --compare: 1 shading, 2 filter; 0 none */
  int scene;                /* the inputs are scene files */
  tk_raster_opts r;
  tk_raster_material material;
  int use_material;
  tk_sampler sampler;
  tk_tex_env env;
  double crease;
  int strict, json, specular_set, viewer_set;
  tk_texgen_mode texgen;    /* --texgen, both coordinates */
  /* part 2 */
  const char *env_path, *normal_map, *bump_map, *displace_map;
  float displace_scale;
  int env_layout, env_no_background, reflect, flip_y;
  float bump_scale;
} opts;

typedef struct loaded {
  tk_mesh mesh;
  tk_texture *maps;        /* one per material, or the object's one */
  const tk_texture **ptrs;
  int32_t num_maps;
  pv_maps pm;              /* the MTL's other maps */
  tk_texture every_tex[3]; /* --normal-map, --bump, --displace */
  tk_raster_maps every;
  int has_every;
} loaded;

static void loaded_free(cli *c, loaded *l) {
  for (int32_t i = 0; l->maps && i < l->num_maps; i++) tk_texture_free(&c->ctx, &l->maps[i]);
  free(l->maps);
  free(l->ptrs);
  pv_maps_free(c, &l->pm);
  for (int k = 0; k < 3; k++) tk_texture_free(&c->ctx, &l->every_tex[k]);
  tk_mesh_free(&c->ctx, &l->mesh);
}

/* The library's first error, kept instead of printed (a missing map becomes
 * one warning that says what happens next). */
typedef struct first_error {
  char msg[1024];
} first_error;

static void keep_first_error(void *user, tk_log_level level, const char *msg) {
  first_error *e = user;
  if (level <= TK_LOG_ERROR && !e->msg[0]) snprintf(e->msg, sizeof e->msg, "%s", msg);
}

/* A map whose texels are values, not colours (normals, heights), read as
 * stored; `what` names it in the message. 1 on failure. */
static int read_stored(cli *c, const char *in, const char *path, const char *what, tk_texture *tex) {
  tk_texture_opts to;
  tk_texture_opts_init(&to);
  to.values = TK_VALUES_STORED;
  if (!tk_texture_read(&c->ctx, path, &to, tex)) return 0;
  cli_error(c, in, "cannot read the %s %s", what, path);
  return 1;
}

/* Part 2: the MTL's other maps, and the maps of every face the scene's
 * object or the command line names. */
static int load_maps(cli *c, const opts *o, const char *in, const tk_raster_scene_object *so,
                     const tk_raster_env *env, loaded *l) {
  const char *normal_map = so->normal_path ? so->normal_path : o->normal_map;
  const char *bump_map = so->bump_path ? so->bump_path : o->bump_map;
  const char *displace_map = so->displace_path ? so->displace_path : o->displace_map;
  if (pv_maps_load(c, in, &l->mesh, o->strict, env, o->flip_y, &l->pm)) return 1;
  tk_raster_maps *e = &l->every;
  memset(e, 0, sizeof *e);
  if (normal_map) {
    if (read_stored(c, in, normal_map, "normal map", &l->every_tex[0])) return 1;
    e->normal = &l->every_tex[0];
  }
  if (bump_map) {
    if (pv_bump_texture(c, bump_map, &l->every_tex[1])) return cli_error(c, in, "cannot read the bump map %s", bump_map), 1;
    e->bump = &l->every_tex[1];
  }
  if (displace_map) {
    if (read_stored(c, in, displace_map, "displacement map", &l->every_tex[2])) return 1;
    e->displacement = &l->every_tex[2];
  }
  e->bump_scale = so->bump_path ? so->bump_scale : o->bump_scale;
  e->displacement_scale = so->displace_path ? so->displace_scale : o->displace_scale;
  e->normal_flip_y = so->normal_path ? so->normal_flip_y : o->flip_y;
  if (o->reflect || so->reflect) e->reflection = env;
  l->has_every = e->normal || e->bump || e->reflection || e->displacement;
  return 0;
}

/* An object's mesh, its normals and its diffuse maps (the object's texture,
 * or the MTL's); `in` is the input named in messages. */
static int load(cli *c, const opts *o, const char *in, const tk_raster_scene_object *so, int gl,
                const tk_raster_env *env, loaded *l) {
  memset(l, 0, sizeof *l);
  if (tk_mesh_read(&c->ctx, so->mesh_path, NULL, &l->mesh)) return 1;
  tk_normals_opts no;
  tk_normals_opts_init(&no);
  no.crease_angle = o->crease;
  if (tk_mesh_normals(&c->ctx, &l->mesh, &no)) return 1;
  tk_texture_opts to;
  tk_texture_opts_init(&to);
  to.values = gl ? TK_VALUES_STORED : TK_VALUES_LINEAR;
  l->num_maps = so->texture_path ? 1 : l->mesh.num_materials;
  l->maps = calloc((size_t)(l->num_maps ? l->num_maps : 1), sizeof *l->maps);
  l->ptrs = calloc((size_t)(l->num_maps ? l->num_maps : 1), sizeof *l->ptrs);
  if (!l->maps || !l->ptrs) return cli_error(c, in, "out of memory"), 1;
  for (int32_t i = 0; i < l->num_maps; i++) {
    const char *path = so->texture_path ? so->texture_path : l->mesh.materials[i].map_diffuse;
    if (!path) continue;
    first_error e = {""};
    tk_ctx quiet = c->ctx;
    quiet.log = keep_first_error, quiet.user = &e, quiet.log_level = TK_LOG_ERROR;
    if (tk_texture_read(&quiet, path, &to, &l->maps[i])) {
      char why[1200]; /* the library's message names the file; else name it here */
      snprintf(why, sizeof why, "%s", e.msg[0] ? e.msg : path);
      if (!e.msg[0]) snprintf(why, sizeof why, "%s: not read", path);
      if (o->strict || so->texture_path) return cli_error(c, in, "cannot read the texture: %s", why), 1;
      /* one warning (none under -q): the MTL, its map, what is rendered instead */
      tk_log(&c->ctx, TK_LOG_WARNING, "%s: map_Kd %s: material %s rendered with its Kd colour",
             l->mesh.mtllib ? l->mesh.mtllib : in, why, l->mesh.materials[i].name ? l->mesh.materials[i].name : "?");
      continue;
    }
    l->ptrs[i] = &l->maps[i];
  }
  return gl ? 0 : load_maps(c, o, in, so, env, l);
}

/* The image of each mesh or scene; --texture is an input of every run. */
static int plan(cli *c, cli_batch *b, const char *in, char **out, void *user) {
  const opts *o = user;
  if (cli_batch_input(c, b, in) || (o->texture && cli_batch_input(c, b, o->texture))) return CLI_PLAN_SKIP;
  const char *more[4] = {o->env_path, o->normal_map, o->bump_map, o->displace_map};
  for (int k = 0; k < 4; k++)
    if (more[k] && cli_batch_input(c, b, more[k])) return CLI_PLAN_SKIP;
  *out = o->output ? strdup(o->output) : cli_out_path(o->out_dir, in, ".png");
  return !*out || cli_batch_output(b, *out, in) || cli_batch_output(b, o->depth, in) ||
                 cli_batch_output(b, o->normals, in)
             ? CLI_PLAN_REFUSE
             : CLI_PLAN_OK;
}

/* The scene of a scene file (over the command line's options), or of one
 * mesh with the command line's material, texture and sampler. */
static int scene_of(cli *c, const opts *o, const char *in, tk_raster_scene *s) {
  memset(s, 0, sizeof *s);
  if (o->scene) {
    FILE *f = fopen(in, "rb");
    if (!f) return cli_error(c, in, "cannot open"), 1;
    char *text = NULL;
    size_t n = 0, cap = 0;
    for (;;) {
      if (n == cap) {
        char *t = cap < (1u << 24) ? realloc(text, cap = cap ? 2 * cap : 4096) : NULL;
        if (!t) {
          free(text), fclose(f);
          return cli_error(c, in, "a scene file of more than 16 MB"), 1;
        }
        text = t;
      }
      const size_t got = fread(text + n, 1, cap - n, f);
      n += got;
      if (!got) break;
    }
    const int err = ferror(f);
    fclose(f);
    if (err) return free(text), cli_error(c, in, "read failed"), 1;
    const int rc = tk_raster_scene_parse(&c->ctx, in, text, n, &o->r, s) != TK_OK;
    free(text);
    return rc;
  }
  s->opts = o->r;
  s->objects = calloc(1, sizeof *s->objects);
  if (!s->objects) return cli_error(c, in, "out of memory"), 1;
  s->num_objects = 1;
  tk_raster_scene_object *so = &s->objects[0];
  so->mesh_path = strdup(in);
  so->texture_path = o->texture ? strdup(o->texture) : NULL;
  if (!so->mesh_path || (o->texture && !so->texture_path)) return cli_error(c, in, "out of memory"), 1;
  so->object.material = o->material;
  so->object.use_override = o->use_material;
  so->object.sampler = o->sampler;
  so->object.tex_env = o->env;
  for (int k = 0; k < 2; k++) {
    so->object.texgen[k].mode = o->texgen;
    so->object.texgen[k].plane[k] = 1; /* object-linear: GL's default planes, u = x, v = y */
  }
  return 0;
}

static void scene_free(cli *c, const opts *o, tk_raster_scene *s) {
  if (o->scene) {
    tk_raster_scene_free(&c->ctx, s);
    return;
  }
  for (int32_t i = 0; i < s->num_objects; i++) free(s->objects[i].mesh_path), free(s->objects[i].texture_path);
  free(s->objects);
}

/* Every object loaded; the files read are inputs too: the image may not
 * overwrite one (an MTL's map, a scene's mesh). */
static int load_all(cli *c, const opts *o, const char *in, const char *out, tk_raster_scene *s, loaded *l,
                    tk_raster_object *obs, int64_t *triangles) {
  const tk_raster_env *env = s->opts.environment;
  int rc = 0;
  for (int32_t i = 0; i < s->num_objects && !rc; i++) {
    tk_raster_scene_object *so = &s->objects[i];
    rc = load(c, o, in, so, s->opts.gl, env, &l[i]);
    if (rc) break;
    /* the mesh, its MTL and maps, the scene's texture and maps, the environment */
    const char *scene_files[5] = {so->texture_path, so->normal_path, so->bump_path, so->displace_path,
                                  i ? NULL : s->environment_path};
    int k = 0;
    for (int q = 0; q < 5; q++)
      if (scene_files[q]) scene_files[k++] = scene_files[q];
    rc = cli_check_mesh_outputs(c, so->mesh_path, &l[i].mesh, &out, 1) ||
         (k && cli_check_outputs(c, scene_files, k, &out, &in, 1));
    obs[i] = so->object;
    obs[i].mesh = &l[i].mesh;
    if (so->texture_path) obs[i].texture = l[i].ptrs[0];
    else obs[i].diffuse_maps = l[i].ptrs;
    if (l[i].pm.any) obs[i].maps = l[i].pm.maps;
    if (l[i].has_every) obs[i].every_face_maps = &l[i].every;
    *triangles += l[i].mesh.num_faces;
  }
  return rc;
}


/* Writes a frame: 8-bit as rendered, or into a float format (.exr, .hdr)
 * as linear light (the frame's sRGB decoded), which is what those hold. */
static int write_frame(cli *c, const char *path, const tk_image *img) {
  const int half = cli_has_ext(path, "exr"), flt = cli_has_ext(path, "hdr");
  if ((!half && !flt) || img->format != TK_FORMAT_U8) return tk_image_write(&c->ctx, path, img, NULL) != TK_OK;
  tk_image lin;
  if (tk_image_convert_new(&c->ctx, img, half ? TK_FORMAT_F16 : TK_FORMAT_F32, img->channels,
                           img->colorspace == TK_COLOR_SRGB ? TK_COLOR_LINEAR : img->colorspace, img->alpha, &lin))
    return 1;
  const int rc = tk_image_write(&c->ctx, path, &lin, NULL) != TK_OK;
  tk_image_free(&c->ctx, &lin);
  return rc;
}

/* ---- --compare: three renders side by side, each labelled ---------------- */

/* A 5x7 font of the letters the labels use ('#' set), drawn twice its size. */
static const char *const glyphs[][8] = {
    {"a", ".....", ".....", ".###.", "....#", ".####", "#...#", ".####"},
    {"b", "#....", "#....", "####.", "#...#", "#...#", "#...#", "####."},
    {"c", ".....", ".....", ".###.", "#....", "#....", "#....", ".###."},
    {"d", "....#", "....#", ".####", "#...#", "#...#", "#...#", ".####"},
    {"e", ".....", ".....", ".###.", "#...#", "#####", "#....", ".###."},
    {"g", ".....", ".####", "#...#", "#...#", ".####", "....#", ".###."},
    {"h", "#....", "#....", "####.", "#...#", "#...#", "#...#", "#...#"},
    {"i", "..#..", ".....", ".##..", "..#..", "..#..", "..#..", ".###."},
    {"l", ".##..", "..#..", "..#..", "..#..", "..#..", "..#..", ".###."},
    {"n", ".....", ".....", "####.", "#...#", "#...#", "#...#", "#...#"},
    {"o", ".....", ".....", ".###.", "#...#", "#...#", "#...#", ".###."},
    {"p", ".....", "####.", "#...#", "#...#", "####.", "#....", "#...."},
    {"r", ".....", ".....", "#.##.", "##...", "#....", "#....", "#...."},
    {"s", ".....", ".....", ".####", "#....", ".###.", "....#", "####."},
    {"t", ".#...", ".#...", "####.", ".#...", ".#...", ".#..#", "..##."},
    {"u", ".....", ".....", "#...#", "#...#", "#...#", "#...#", ".####"},
};
enum { LABEL_H = 22, GLYPH_W = 12 }; /* the strip under each panel; a letter's advance */

/* Writes text in white at (x, y) of an RGBA8 image (cut at its edges). */
static void draw_text(tk_image *im, int32_t x, int32_t y, const char *text) {
  for (; *text; text++, x += GLYPH_W)
    for (size_t g = 0; g < sizeof glyphs / sizeof glyphs[0]; g++) {
      if (glyphs[g][0][0] != *text) continue;
      for (int r = 0; r < 14; r++)
        for (int q = 0; q < 10; q++) {
          const int32_t px = x + q, py = y + r;
          if (glyphs[g][1 + r / 2][q / 2] != '#' || px < 0 || py < 0 || px >= im->width || py >= im->height) continue;
          memset((uint8_t *)tk_image_row(im, py) + 4 * (size_t)px, 255, 4);
        }
    }
}

/* The three renders --compare asks for, side by side over their labels:
 * shading constant | gouraud | phong, or filter nearest | bilinear |
 * trilinear (the minification and magnification filters both). */
static int render_compare(cli *c, const opts *o, tk_raster_object *obs, const tk_raster_scene *s,
                          tk_image *out) {
  static const char *const names[2][3] = {{"constant", "gouraud", "phong"}, {"nearest", "bilinear", "trilinear"}};
  static const tk_shading shadings[3] = {TK_SHADING_FLAT, TK_SHADING_GOURAUD, TK_SHADING_PHONG};
  static const tk_sample_filter mins[3] = {TK_SAMPLE_NEAREST, TK_SAMPLE_LINEAR, TK_SAMPLE_LINEAR_MIPMAP_LINEAR};
  const int filter = o->compare == 2;
  tk_image panel = {0};
  int rc = 0;
  for (int k = 0; k < 3 && !rc; k++) {
    tk_raster_opts ro = s->opts;
    if (!filter) ro.shading = shadings[k];
    for (int32_t i = 0; filter && i < s->num_objects; i++)
      obs[i].sampler.min_filter = mins[k], obs[i].sampler.mag_filter = k ? TK_SAMPLE_LINEAR : TK_SAMPLE_NEAREST;
    rc = tk_raster_render(&c->ctx, obs, s->num_objects, &ro, &panel) != TK_OK;
    if (!rc && k == 0) {
      rc = tk_image_alloc(&c->ctx, 3 * panel.width, panel.height + LABEL_H, 4, TK_FORMAT_U8, out) != TK_OK;
      if (!rc) out->colorspace = panel.colorspace;
      for (int32_t y = 0; !rc && y < out->height; y++) /* the panels' own background; the strip dark grey */
        for (int32_t x = 0; y >= panel.height && x < out->width; x++)
          memcpy((uint8_t *)tk_image_row(out, y) + 4 * (size_t)x, (const uint8_t[4]){40, 40, 40, 255}, 4);
    }
    for (int32_t y = 0; !rc && y < panel.height; y++)
      memcpy((uint8_t *)tk_image_row(out, y) + 4 * (size_t)(k * panel.width), tk_image_row(&panel, y),
             4 * (size_t)panel.width);
    if (!rc)
      draw_text(out, k * panel.width + (panel.width - GLYPH_W * (int32_t)strlen(names[filter][k])) / 2,
                panel.height + 4, names[filter][k]);
    tk_image_free(&c->ctx, &panel);
  }
  if (rc) tk_image_free(&c->ctx, out);
  return rc;
}

/* A depth or normals pass as a picture for a person: depth grey, the
 * nearest drawn pixel white, the farthest 1, nothing drawn 0; normals
 * 0.5 + 0.5 n, alpha where drawn. */
static int pass_picture(cli *c, const tk_image *p, tk_image *out) {
  const int depth = p->channels == 1;
  if (tk_image_alloc(&c->ctx, p->width, p->height, depth ? 1 : 4, TK_FORMAT_U8, out)) return 1;
  out->colorspace = TK_COLOR_DATA;
  const float *v = p->data;
  const size_t n = (size_t)p->width * p->height;
  float lo = INFINITY, hi = -INFINITY;
  for (size_t i = 0; depth && i < n; i++)
    if (v[i] > 0) lo = fminf(lo, v[i]), hi = fmaxf(hi, v[i]);
  uint8_t *o = out->data;
  for (size_t i = 0; i < n; i++) {
    if (depth) {
      o[i] = v[i] > 0 ? (uint8_t)lrintf(255.0f - 254.0f * (hi > lo ? (v[i] - lo) / (hi - lo) : 0)) : 0;
      continue;
    }
    for (int k = 0; k < 3; k++) o[4 * i + k] = (uint8_t)lrintf(fminf(fmaxf(0.5f + 0.5f * v[4 * i + k], 0), 1) * 255.0f);
    o[4 * i + 3] = v[4 * i + 3] > 0 ? 255 : 0;
  }
  return 0;
}

/* Renders pass `pass` of the scene into path (.exr/.hdr: the values; else
 * the picture). */
static int write_pass(cli *c, const char *in, const char *path, const tk_raster_object *obs, const tk_raster_scene *s,
                      tk_raster_pass pass) {
  tk_raster_opts ro = s->opts;
  ro.pass = pass;
  tk_image p = {0}, pic = {0};
  int rc = tk_raster_render(&c->ctx, obs, s->num_objects, &ro, &p) != TK_OK;
  if (rc) cli_error(c, in, "the %s pass not rendered", pass == TK_RASTER_PASS_DEPTH ? "depth" : "normals");
  if (!rc) {
    if (cli_has_ext(path, "exr") || cli_has_ext(path, "hdr")) rc = tk_image_write(&c->ctx, path, &p, NULL) != TK_OK;
    else rc = pass_picture(c, &p, &pic) || tk_image_write(&c->ctx, path, &pic, NULL) != TK_OK;
  }
  tk_image_free(&c->ctx, &p);
  tk_image_free(&c->ctx, &pic);
  return rc;
}

static int run(cli *c, const char *in, const char *out, void *user) {
  const opts *o = user;
  const double t0 = cli_now();
  tk_raster_scene s;
  int rc = scene_of(c, o, in, &s);
  loaded *l = rc ? NULL : calloc((size_t)s.num_objects + 1, sizeof *l);
  tk_raster_object *obs = rc ? NULL : calloc((size_t)s.num_objects + 1, sizeof *obs);
  if (!rc && (!l || !obs)) rc = 1, cli_error(c, in, "out of memory");
  int64_t triangles = 0;
  tk_raster_env *env = NULL;
  const char *env_path = o->env_path ? o->env_path : rc ? NULL : s.environment_path; /* --env, or the scene's */
  if (!rc && env_path && !s.opts.gl) {
    rc = pv_env_read(c, in, env_path, o->env_path ? o->env_layout : s.environment_layout, NULL, &env);
    s.opts.environment = env, s.opts.env_diffuse = 1;
    s.opts.env_background = o->env_path ? !o->env_no_background : s.environment_background;
    if (!o->env_path && s.opts.num_lights == 0) s.opts.no_default_light = 1, s.opts.no_global_ambient = 1;
  }
  if (!rc) rc = load_all(c, o, in, out, &s, l, obs, &triangles);
  tk_image img = {0};
  double t1 = t0;
  if (!rc) {
    t1 = cli_now();
    if (o->compare) rc = render_compare(c, o, obs, &s, &img);
    else rc = tk_raster_render(&c->ctx, obs, s.num_objects, &s.opts, &img) != TK_OK;
    if (rc) cli_error(c, in, "not rendered");
  }
  const double t2 = cli_now();
  if (!rc && write_frame(c, out, &img)) rc = 1;
  if (!rc && o->depth) rc = write_pass(c, in, o->depth, obs, &s, TK_RASTER_PASS_DEPTH);
  if (!rc && o->normals) rc = write_pass(c, in, o->normals, obs, &s, TK_RASTER_PASS_NORMALS);
  if (!rc && (o->json || !c->quiet)) {
    cli_out_begin(c);
    if (o->json) {
      printf("{\"input\":");
      cli_json_str(in);
      printf(",\"output\":");
      cli_json_str(out);
      printf(",\"width\":%d,\"height\":%d,\"objects\":%d,\"triangles\":%lld,\"shading\":\"%s\",\"render_seconds\":%.3f,"
             "\"seconds\":%.3f}\n",
             (int)img.width, (int)img.height, (int)s.num_objects, (long long)triangles, tk_shading_name(s.opts.shading),
             t2 - t1, cli_now() - t0);
    } else {
      printf("%s: %lld triangles, %s shading, %dx%d in %.3f s -> %s\n", in, (long long)triangles,
             tk_shading_name(s.opts.shading), (int)img.width, (int)img.height, t2 - t1, out);
    }
    cli_out_end(c);
  }
  tk_image_free(&c->ctx, &img);
  for (int32_t i = 0; l && i < s.num_objects; i++) loaded_free(c, &l[i]);
  free(l), free(obs);
  tk_raster_env_free(&c->ctx, env);
  scene_free(c, o, &s);
  return rc;
}

static void filter_opt(cli *c, const char *opt, const char *arg, tk_sample_filter *f, int mag) {
  if (tk_sample_filter_parse(arg, f) || (mag && *f > TK_SAMPLE_LINEAR))
    cli_usage_error(c, "%s: '%s' is not a%s filter", opt, arg, mag ? " magnification" : "");
}

int main(int argc, char **argv) {
  cli c;
  cli_passive_threads(argv);
  cli_init(&c, "texpreview", usage);
  argv[0] = (char *)c.prog;
  opts o;
  memset(&o, 0, sizeof o);
  tk_raster_opts_init(&o.r);
  o.sampler = tk_sampler_gl();
  o.sampler.min_filter = TK_SAMPLE_LINEAR_MIPMAP_LINEAR;
  o.crease = 30;
  o.env_layout = -1;
  enum {
    O_OUT_DIR = 256, O_SIZE, O_CAMERA, O_FOV, O_SHADING, O_SPECULAR, O_LIGHT, O_ATT, O_AMBIENT, O_INF, O_COLOR,
    O_TEXTURE, O_FILTER, O_MAG, O_WRAP, O_ENV, O_CREASE, O_BG, O_CULL, O_GL, O_STRICT, O_JSON, O_SCENE, O_TEXGEN,
    O_ENVMAP, O_ENV_LAYOUT, O_NO_ENV_BG, O_REFLECT, O_NORMAL_MAP, O_FLIP_Y, O_BUMP, O_BUMP_SCALE, O_DISP, O_DISP_SCALE,
    O_SSAA, O_DEPTH, O_NORMALS, O_COMPARE, O_DITHER
  };
  static const struct option longopts[] = {
      CLI_LONG_OPTS,
      {"output", required_argument, 0, 'o'}, {"out-dir", required_argument, 0, O_OUT_DIR},
      {"size", required_argument, 0, O_SIZE}, {"camera", required_argument, 0, O_CAMERA},
      {"fov", required_argument, 0, O_FOV}, {"shading", required_argument, 0, O_SHADING},
      {"specular", required_argument, 0, O_SPECULAR}, {"light", required_argument, 0, O_LIGHT},
      {"attenuation", required_argument, 0, O_ATT}, {"ambient", required_argument, 0, O_AMBIENT},
      {"infinite-viewer", no_argument, 0, O_INF}, {"color", required_argument, 0, O_COLOR},
      {"texture", required_argument, 0, O_TEXTURE}, {"filter", required_argument, 0, O_FILTER},
      {"mag-filter", required_argument, 0, O_MAG}, {"wrap", required_argument, 0, O_WRAP},
      {"tex-env", required_argument, 0, O_ENV}, {"crease", required_argument, 0, O_CREASE},
      {"background", required_argument, 0, O_BG}, {"cull", no_argument, 0, O_CULL},
      {"gl", no_argument, 0, O_GL}, {"strict", no_argument, 0, O_STRICT}, {"json", no_argument, 0, O_JSON},
      {"scene", no_argument, 0, O_SCENE}, {"texgen", required_argument, 0, O_TEXGEN},
      {"env", required_argument, 0, O_ENVMAP}, {"env-layout", required_argument, 0, O_ENV_LAYOUT},
      {"no-env-background", no_argument, 0, O_NO_ENV_BG}, {"reflect", no_argument, 0, O_REFLECT},
      {"normal-map", required_argument, 0, O_NORMAL_MAP}, {"flip-y", no_argument, 0, O_FLIP_Y},
      {"bump", required_argument, 0, O_BUMP}, {"bump-scale", required_argument, 0, O_BUMP_SCALE},
      {"displace", required_argument, 0, O_DISP}, {"displace-scale", required_argument, 0, O_DISP_SCALE},
      {"ssaa", required_argument, 0, O_SSAA}, {"depth", required_argument, 0, O_DEPTH},
      {"normals", required_argument, 0, O_NORMALS}, {"compare", required_argument, 0, O_COMPARE},
      {"dither", no_argument, 0, O_DITHER},
      {0, 0, 0, 0}};
  int opt;
  double v[6];
  while ((opt = getopt_long(argc, argv, CLI_SHORT_OPTS "o:", longopts, NULL)) != -1) {
    if (cli_common(&c, opt, optarg)) continue;
    switch (opt) {
    case 'o': o.output = cli_path(&c, "-o", optarg); break;
    case O_OUT_DIR: o.out_dir = cli_path(&c, "--out-dir", optarg); break;
    case O_SIZE: {
      long w, h;
      char tail;
      if (sscanf(optarg, "%ldx%ld%c", &w, &h, &tail) != 2 || w < 1 || h < 1 || w > 65536 || h > 65536)
        cli_usage_error(&c, "--size wants WxH (1..65536 each), not '%s'", optarg);
      o.r.width = (int32_t)w, o.r.height = (int32_t)h;
      break;
    }
    case O_CAMERA:
      cli_numbers(&c, "--camera", argc, argv, v, 6);
      if (v[0] == v[3] && v[1] == v[4] && v[2] == v[5]) cli_usage_error(&c, "--camera: the eye is its own target");
      memcpy(o.r.camera.eye, v, 3 * sizeof *v);
      memcpy(o.r.camera.target, v + 3, 3 * sizeof *v);
      break;
    case O_FOV:
      cli_numbers(&c, "--fov", argc, argv, v, 1);
      if (!(v[0] > 0 && v[0] < 180)) cli_usage_error(&c, "--fov wants degrees in (0, 180)");
      o.r.camera.fovy = v[0];
      break;
    case O_SHADING:
      if (tk_shading_parse(optarg, &o.r.shading))
        cli_usage_error(&c, "--shading wants phong, gouraud, flat or unlit, not '%s'", optarg);
      break;
    case O_SPECULAR:
      if (!strcmp(optarg, "phong")) o.r.specular = TK_SPECULAR_PHONG;
      else if (!strcmp(optarg, "blinn")) o.r.specular = TK_SPECULAR_BLINN;
      else cli_usage_error(&c, "--specular wants phong or blinn, not '%s'", optarg);
      o.specular_set = 1;
      break;
    case O_LIGHT: {
      if (o.r.num_lights == TK_RASTER_MAX_LIGHTS) cli_usage_error(&c, "at most %d --light", TK_RASTER_MAX_LIGHTS);
      cli_numbers(&c, "--light", argc, argv, v, 4);
      tk_raster_light *l = &o.r.lights[o.r.num_lights++];
      for (int k = 0; k < 4; k++) l->position[k] = (float)v[k];
      for (int k = 0; k < 3; k++) l->diffuse[k] = l->specular[k] = 1;
      break;
    }
    case O_ATT:
      cli_numbers(&c, "--attenuation", argc, argv, v, 3);
      if (v[0] < 0 || v[1] < 0 || v[2] < 0 || v[0] + v[1] + v[2] == 0)
        cli_usage_error(&c, "--attenuation wants three numbers >= 0, not all 0");
      for (int i = 0; i < o.r.num_lights; i++)
        for (int k = 0; k < 3; k++) o.r.lights[i].attenuation[k] = (float)v[k];
      break;
    case O_AMBIENT:
      cli_numbers(&c, "--ambient", argc, argv, v, 3);
      for (int k = 0; k < 3; k++) o.r.global_ambient[k] = (float)v[k];
      o.r.no_global_ambient = v[0] == 0 && v[1] == 0 && v[2] == 0;
      break;
    case O_INF: o.r.infinite_viewer = 1, o.viewer_set = 1; break;
    case O_COLOR:
      cli_numbers(&c, "--color", argc, argv, v, 3);
      for (int k = 0; k < 3; k++) o.material.diffuse[k] = (float)v[k];
      o.use_material = 1;
      break;
    case O_TEXTURE: o.texture = optarg; break;
    case O_FILTER: filter_opt(&c, "--filter", optarg, &o.sampler.min_filter, 0); break;
    case O_MAG: filter_opt(&c, "--mag-filter", optarg, &o.sampler.mag_filter, 1); break;
    case O_WRAP:
      if (tk_wrap_parse(optarg, &o.sampler.wrap_s)) cli_usage_error(&c, "--wrap wants repeat, clamp or mirror, not '%s'", optarg);
      o.sampler.wrap_t = o.sampler.wrap_s;
      break;
    case O_ENV:
      if (tk_tex_env_parse(optarg, &o.env)) cli_usage_error(&c, "--tex-env wants modulate, replace or decal, not '%s'", optarg);
      break;
    case O_CREASE:
      cli_numbers(&c, "--crease", argc, argv, v, 1);
      if (!(v[0] > 0 && v[0] <= 180)) cli_usage_error(&c, "--crease wants degrees in (0, 180]");
      o.crease = v[0];
      break;
    case O_BG: {
      cli_numbers(&c, "--background", argc, argv, v, 4);
      for (int k = 0; k < 4; k++) o.r.background[k] = (float)v[k];
      break;
    }
    case O_CULL: o.r.cull_back = 1; break;
    case O_GL: o.r.gl = 1; break;
    case O_STRICT: o.strict = 1; break;
    case O_JSON: o.json = 1; break;
    case O_SCENE: o.scene = 1; break;
    case O_ENVMAP: o.env_path = optarg; break;
    case O_ENV_LAYOUT: {
      tk_env_layout l;
      if (tk_env_layout_parse(optarg, &l))
        cli_usage_error(&c, "--env-layout wants latlong, cube, strip, hcross, vcross, sphere or octahedral, not '%s'", optarg);
      if (l == TK_ENV_FACES) cli_usage_error(&c, "--env-layout faces: six files are an MTL's refl -type cube_*");
      o.env_layout = (int)l;
      break;
    }
    case O_NO_ENV_BG: o.env_no_background = 1; break;
    case O_REFLECT: o.reflect = 1; break;
    case O_NORMAL_MAP: o.normal_map = optarg; break;
    case O_FLIP_Y: o.flip_y = 1; break;
    case O_BUMP: o.bump_map = optarg; break;
    case O_BUMP_SCALE:
      cli_numbers(&c, "--bump-scale", argc, argv, v, 1);
      if (!(v[0] > 0) || v[0] > 1e6) cli_usage_error(&c, "--bump-scale wants a height > 0");
      o.bump_scale = (float)v[0];
      break;
    case O_DISP: o.displace_map = optarg; break;
    case O_DISP_SCALE:
      cli_numbers(&c, "--displace-scale", argc, argv, v, 1);
      if (!(fabs(v[0]) > 0) || fabs(v[0]) > 1e6) cli_usage_error(&c, "--displace-scale wants a non-zero height");
      o.displace_scale = (float)v[0];
      break;
    case O_SSAA: o.r.ssaa = (int32_t)cli_int(&c, "--ssaa", optarg, 1, 16); break;
    case O_DEPTH: o.depth = optarg; break;
    case O_DITHER: o.r.dither = 1; break;
    case O_NORMALS: o.normals = optarg; break;
    case O_COMPARE:
      o.compare = !strcmp(optarg, "shading") ? 1 : !strcmp(optarg, "filter") ? 2 : 0;
      if (!o.compare) cli_usage_error(&c, "--compare wants shading or filter, not '%s'", optarg);
      break;
    case O_TEXGEN: {
      tk_texgen_mode m;
      if (tk_texgen_parse(optarg, &m) || m == TK_TEXGEN_EYE_LINEAR)
        cli_usage_error(&c, "--texgen wants object-linear (u = x, v = y) or sphere-map, not '%s'", optarg);
      o.texgen = m;
      break;
    }
    }
  }
  cli_ready(&c);
  /* a material given on the command line: GL's defaults besides its diffuse colour */
  for (int k = 0; k < 3; k++) o.material.ambient[k] = 0.2f, o.material.specular[k] = 0.5f;
  if (!o.use_material) o.material.diffuse[0] = o.material.diffuse[1] = o.material.diffuse[2] = 0.8f;
  o.material.alpha = 1, o.material.shininess = 32;
  if (o.r.gl) {
    if (!o.specular_set) o.r.specular = TK_SPECULAR_BLINN;
    if (!o.viewer_set) o.r.infinite_viewer = 1;
  }
  const int n = argc - optind;
  if (n < 1) cli_usage_error(&c, "no input");
  if (o.reflect && !o.env_path) cli_usage_error(&c, "--reflect needs --env FILE");
  if (o.env_path && o.r.num_lights == 0) /* the environment is the light (and the ambient) unless --light says more */
    o.r.no_default_light = 1, o.r.no_global_ambient = 1;
  if (!o.output == !o.out_dir) cli_usage_error(&c, "give either -o OUTPUT.png or --out-dir DIR");
  if (o.output && n > 1) cli_usage_error(&c, "-o takes one input; use --out-dir for %d", n);
  if ((o.depth || o.normals) && !o.output) cli_usage_error(&c, "--depth and --normals go with -o and one input");
  if (o.out_dir && cli_make_dir(&c, o.out_dir)) return CLI_EXIT_FAIL;
  const cli_job job = {.plan = plan, .run = run, .user = &o, .json = o.json};
  return cli_run_batch(&c, argv + optind, n, &job);
}
