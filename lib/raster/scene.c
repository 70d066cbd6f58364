/* Scene files (raster.h: a frame a line at a time): parsed from memory into
 * options and objects whose meshes and textures the caller loads. */
#include "raster_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

enum { MAX_WORDS = 48 };
#define NOT_FRAME ((tk_status)-1) /* frame_line: a keyword of objects */

typedef struct parser {
  const tk_ctx *ctx;
  const char *name;
  int line;
  char *words[MAX_WORDS];
  int n, at; /* words on the line, the next one */
  tk_raster_scene *scene;
  const char *dir; /* the scene's folder, with its '/', or "" */
  size_t dir_len;
} parser;

static tk_status bad(parser *p, const char *what, const char *word) {
  return tk__fail(p->ctx, TK_ERR_BAD_FILE, "%s:%d: %s%s%s%s", p->name, p->line, what, word ? " '" : "",
                  word ? word : "", word ? "'" : "");
}

static const char *next(parser *p) { return p->at < p->n ? p->words[p->at++] : NULL; }

static int is(parser *p, const char *word) {
  if (p->at < p->n && !strcmp(p->words[p->at], word)) return p->at++, 1;
  return 0;
}

/* n finite numbers into out */
static tk_status numbers(parser *p, const char *what, float *out, int n) {
  for (int i = 0; i < n; i++) {
    const char *w = next(p);
    char *end;
    const double v = w ? strtod(w, &end) : 0;
    if (!w || *end || end == w || !isfinite(v)) return bad(p, what, w ? w : "(missing numbers)");
    out[i] = (float)v;
  }
  return TK_OK;
}

static tk_status dnumbers(parser *p, const char *what, double *out, int n) {
  float f[4];
  tk_status st = numbers(p, what, f, n);
  for (int i = 0; !st && i < n; i++) out[i] = f[i];
  return st;
}

static tk_status on_off(parser *p, const char *what, int *out) {
  const char *w = next(p);
  if (w && !strcmp(w, "on")) return *out = 1, TK_OK;
  if (w && !strcmp(w, "off")) return *out = 0, TK_OK;
  return bad(p, what, w ? w : "(missing on|off)");
}

static char *path_of(parser *p, const char *w) {
  const size_t n = strlen(w), d = w[0] == '/' ? 0 : p->dir_len;
  char *s = tk_alloc(p->ctx, d + n + 1);
  if (!s) return NULL;
  memcpy(s, p->dir, d);
  memcpy(s + d, w, n + 1);
  return s;
}

static tk_status light_line(parser *p) {
  tk_raster_opts *o = &p->scene->opts;
  if (o->num_lights == TK_RASTER_MAX_LIGHTS) return bad(p, "more lights than 8", NULL);
  tk_raster_light *l = &o->lights[o->num_lights++];
  memset(l, 0, sizeof *l);
  for (int k = 0; k < 3; k++) l->diffuse[k] = l->specular[k] = 1;
  tk_status st = TK_OK;
  if (!is(p, "position")) return bad(p, "light wants 'position X Y Z W' first", NULL);
  st = numbers(p, "light position", l->position, 4);
  while (!st && p->at < p->n) {
    if (is(p, "ambient")) st = numbers(p, "light ambient", l->ambient, 3);
    else if (is(p, "diffuse")) st = numbers(p, "light diffuse", l->diffuse, 3);
    else if (is(p, "specular")) st = numbers(p, "light specular", l->specular, 3);
    else if (is(p, "attenuation")) st = numbers(p, "light attenuation", l->attenuation, 3);
    else if (is(p, "eye")) l->eye_space = 1;
    else st = bad(p, "unknown light word", next(p));
  }
  return st;
}

static tk_status material_line(parser *p, tk_raster_object *ob) {
  tk_raster_material *m = &ob->material;
  ob->use_override = 1;
  tk_status st = TK_OK;
  while (!st && p->at < p->n) {
    if (is(p, "ambient")) st = numbers(p, "material ambient", m->ambient, 3);
    else if (is(p, "diffuse")) st = numbers(p, "material diffuse", m->diffuse, 3);
    else if (is(p, "specular")) st = numbers(p, "material specular", m->specular, 3);
    else if (is(p, "emission")) st = numbers(p, "material emission", m->emission, 3);
    else if (is(p, "shininess")) st = numbers(p, "material shininess", &m->shininess, 1);
    else if (is(p, "alpha")) st = numbers(p, "material alpha", &m->alpha, 1);
    else st = bad(p, "unknown material word", next(p));
  }
  return st;
}

static tk_status camera_line(parser *p) {
  tk_raster_camera *c = &p->scene->opts.camera;
  if (is(p, "auto")) {
    memset(c->eye, 0, sizeof c->eye), memset(c->target, 0, sizeof c->target);
    return TK_OK;
  }
  tk_status st = TK_OK;
  while (!st && p->at < p->n) {
    if (is(p, "eye")) st = dnumbers(p, "camera eye", c->eye, 3);
    else if (is(p, "target")) st = dnumbers(p, "camera target", c->target, 3);
    else if (is(p, "up")) st = dnumbers(p, "camera up", c->up, 3);
    else if (is(p, "fovy")) st = dnumbers(p, "camera fovy", &c->fovy, 1);
    else if (is(p, "near")) st = dnumbers(p, "camera near", &c->near_plane, 1);
    else if (is(p, "far")) st = dnumbers(p, "camera far", &c->far_plane, 1);
    else st = bad(p, "unknown camera word", next(p));
  }
  return st;
}

/* a transform line of the current object: m = m T */
static tk_status transform_line(parser *p, const char *kw, tk_raster_object *ob) {
  double t[16], v[4];
  tk__raster_mat_identity(t);
  tk_status st = dnumbers(p, kw, v, !strcmp(kw, "rotate") ? 4 : 3);
  if (st) return st;
  if (!strcmp(kw, "translate")) t[3] = v[0], t[7] = v[1], t[11] = v[2];
  else if (!strcmp(kw, "scale")) t[0] = v[0], t[5] = v[1], t[10] = v[2];
  else { /* glRotate: v[0] degrees about (v[1], v[2], v[3]) */
    const double l = sqrt(v[1] * v[1] + v[2] * v[2] + v[3] * v[3]);
    if (!(l > 0)) return bad(p, "rotate about a zero axis", NULL);
    const double x = v[1] / l, y = v[2] / l, z = v[3] / l, a = v[0] * M_PI / 180, c = cos(a), s = sin(a), d = 1 - c;
    const double r[9] = {x * x * d + c, x * y * d - z * s, x * z * d + y * s, y * x * d + z * s, y * y * d + c,
                         y * z * d - x * s, z * x * d - y * s, z * y * d + x * s, z * z * d + c};
    for (int i = 0; i < 3; i++)
      for (int j = 0; j < 3; j++) t[4 * i + j] = r[3 * i + j];
  }
  tk__raster_mat_mul(ob->model, t, ob->model);
  return TK_OK;
}

static tk_status object_start(parser *p) {
  const char *w = next(p);
  if (!w) return bad(p, "object wants a mesh file", NULL);
  tk_raster_scene *s = p->scene;
  tk_raster_scene_object *n = tk_alloc(p->ctx, (size_t)(s->num_objects + 1) * sizeof *n);
  if (!n) return TK_ERR_NO_MEMORY;
  if (s->num_objects) memcpy(n, s->objects, (size_t)s->num_objects * sizeof *n);
  tk_free(p->ctx, s->objects);
  s->objects = n;
  tk_raster_scene_object *so = &s->objects[s->num_objects++];
  memset(so, 0, sizeof *so);
  so->mesh_path = path_of(p, w);
  if (!so->mesh_path) return TK_ERR_NO_MEMORY;
  tk_raster_object *ob = &so->object;
  tk__raster_mat_identity(ob->model);
  tk_raster_material *m = &ob->material; /* GL's material defaults, a lighter diffuse */
  for (int k = 0; k < 3; k++) m->ambient[k] = 0.2f, m->diffuse[k] = 0.8f, m->specular[k] = 0.5f;
  m->alpha = 1, m->shininess = 32;
  ob->sampler = tk_sampler_gl();
  ob->sampler.min_filter = TK_SAMPLE_LINEAR_MIPMAP_LINEAR;
  return TK_OK;
}

static tk_status object_line(parser *p, const char *kw, tk_raster_scene_object *so) {
  tk_raster_object *ob = &so->object;
  if (!strcmp(kw, "translate") || !strcmp(kw, "rotate") || !strcmp(kw, "scale")) return transform_line(p, kw, ob);
  if (!strcmp(kw, "material")) return material_line(p, ob);
  if (!strcmp(kw, "color")) {
    ob->use_override = 1;
    return numbers(p, "color", ob->material.diffuse, 3);
  }
  if (!strcmp(kw, "texture")) {
    const char *w = next(p);
    if (!w) return bad(p, "texture wants a file", NULL);
    tk_free(p->ctx, so->texture_path);
    so->texture_path = path_of(p, w);
    return so->texture_path ? TK_OK : TK_ERR_NO_MEMORY;
  }
  if (!strcmp(kw, "filter")) {
    const char *mi = next(p), *ma = next(p);
    if (!mi || tk_sample_filter_parse(mi, &ob->sampler.min_filter)) return bad(p, "not a filter:", mi);
    if (ma && (tk_sample_filter_parse(ma, &ob->sampler.mag_filter) || ob->sampler.mag_filter > TK_SAMPLE_LINEAR))
      return bad(p, "not a magnification filter:", ma);
    return TK_OK;
  }
  if (!strcmp(kw, "wrap")) {
    const char *s = next(p), *t = next(p);
    if (!s || tk_wrap_parse(s, &ob->sampler.wrap_s)) return bad(p, "not a wrap mode:", s);
    if (!t) ob->sampler.wrap_t = ob->sampler.wrap_s;
    else if (tk_wrap_parse(t, &ob->sampler.wrap_t)) return bad(p, "not a wrap mode:", t);
    return TK_OK;
  }
  if (!strcmp(kw, "env")) {
    const char *w = next(p);
    return w && !tk_tex_env_parse(w, &ob->tex_env) ? TK_OK : bad(p, "not a texture environment:", w);
  }
  if (!strcmp(kw, "reflect")) return so->reflect = 1, TK_OK;
  if (!strcmp(kw, "normalmap") || !strcmp(kw, "bumpmap") || !strcmp(kw, "displace")) { /* part 2's maps */
    const char *w = next(p);
    if (!w) return bad(p, kw, "wants a file");
    const int n = !strcmp(kw, "normalmap"), b = !strcmp(kw, "bumpmap");
    char **dst = n ? &so->normal_path : b ? &so->bump_path : &so->displace_path;
    tk_free(p->ctx, *dst);
    if (!(*dst = path_of(p, w))) return TK_ERR_NO_MEMORY;
    if (n) return p->at < p->n && is(p, "flip-y") ? (so->normal_flip_y = 1, TK_OK) : TK_OK;
    if (p->at < p->n) {
      float v;
      tk_status st = numbers(p, kw, &v, 1);
      if (st) return st;
      if (!(v != 0)) return bad(p, kw, "wants a non-zero scale");
      *(b ? &so->bump_scale : &so->displace_scale) = v;
    }
    return TK_OK;
  }
  if (!strcmp(kw, "texgen")) {
    const char *c = next(p), *m = next(p);
    const int k = c && !strcmp(c, "s") ? 0 : c && !strcmp(c, "t") ? 1 : -1;
    if (k < 0) return bad(p, "texgen wants s or t, not", c);
    if (!m || tk_texgen_parse(m, &ob->texgen[k].mode)) return bad(p, "not a texgen mode:", m);
    return p->at < p->n ? numbers(p, "texgen plane", ob->texgen[k].plane, 4) : TK_OK;
  }
  return bad(p, "unknown keyword", kw);
}

static tk_status frame_line(parser *p, const char *kw) {
  tk_raster_opts *o = &p->scene->opts;
  float v[4];
  tk_status st;
  int flag;
  if (!strcmp(kw, "size")) {
    if ((st = numbers(p, "size", v, 2))) return st;
    if (!(v[0] >= 1 && v[0] <= 65536 && v[1] >= 1 && v[1] <= 65536) || v[0] != floorf(v[0]) || v[1] != floorf(v[1]))
      return bad(p, "size wants two whole numbers in 1..65536", NULL);
    o->width = (int32_t)v[0], o->height = (int32_t)v[1];
    return TK_OK;
  }
  if (!strcmp(kw, "background")) return numbers(p, "background", o->background, 4);
  if (!strcmp(kw, "camera")) return camera_line(p);
  if (!strcmp(kw, "ortho")) {
    o->camera.orthographic = 1;
    return dnumbers(p, "ortho", &o->camera.ortho_height, 1);
  }
  if (!strcmp(kw, "shading")) {
    const char *w = next(p);
    return w && !tk_shading_parse(w, &o->shading) ? TK_OK : bad(p, "not a shading mode:", w);
  }
  if (!strcmp(kw, "lighting")) {
    if ((st = on_off(p, "lighting wants on or off, not", &flag))) return st;
    if (!flag) o->shading = TK_SHADING_UNLIT;
    return TK_OK;
  }
  if (!strcmp(kw, "specular")) {
    const char *w = next(p);
    if (w && !strcmp(w, "phong")) return o->specular = TK_SPECULAR_PHONG, TK_OK;
    if (w && !strcmp(w, "blinn")) return o->specular = TK_SPECULAR_BLINN, TK_OK;
    return bad(p, "specular wants phong or blinn, not", w);
  }
  if (!strcmp(kw, "viewer")) {
    const char *w = next(p);
    if (w && !strcmp(w, "local")) return o->infinite_viewer = 0, TK_OK;
    if (w && !strcmp(w, "infinite")) return o->infinite_viewer = 1, TK_OK;
    return bad(p, "viewer wants local or infinite, not", w);
  }
  if (!strcmp(kw, "ambient")) {
    if ((st = numbers(p, "ambient", o->global_ambient, 3))) return st;
    o->no_global_ambient = !o->global_ambient[0] && !o->global_ambient[1] && !o->global_ambient[2];
    return TK_OK;
  }
  if (!strcmp(kw, "cull")) return on_off(p, "cull wants on or off, not", &o->cull_back);
  if (!strcmp(kw, "gl")) return on_off(p, "gl wants on or off, not", &o->gl);
  if (!strcmp(kw, "light")) return light_line(p);
  if (!strcmp(kw, "environment")) {
    const char *w = next(p);
    if (!w) return bad(p, "environment wants a file", NULL);
    tk_raster_scene *sc = p->scene;
    tk_free(p->ctx, sc->environment_path);
    if (!(sc->environment_path = path_of(p, w))) return TK_ERR_NO_MEMORY;
    while (p->at < p->n) {
      if (is(p, "layout")) {
        const char *l = next(p);
        tk_env_layout lay;
        if (!l || tk_env_layout_parse(l, &lay) || lay == TK_ENV_FACES) return bad(p, "not an environment layout:", l);
        sc->environment_layout = (int)lay;
      } else if (is(p, "background")) {
        if ((st = on_off(p, "background wants on or off, not", &sc->environment_background))) return st;
      } else {
        return bad(p, "environment: unknown word", next(p));
      }
    }
    return TK_OK;
  }
  return NOT_FRAME;
}

void tk_raster_scene_free(const tk_ctx *ctx, tk_raster_scene *s) {
  if (!s) return;
  for (int32_t i = 0; i < s->num_objects; i++) {
    tk_free(ctx, s->objects[i].mesh_path);
    tk_free(ctx, s->objects[i].texture_path);
    tk_free(ctx, s->objects[i].normal_path), tk_free(ctx, s->objects[i].bump_path);
    tk_free(ctx, s->objects[i].displace_path);
  }
  tk_free(ctx, s->environment_path);
  tk_free(ctx, s->objects);
  memset(s, 0, sizeof *s);
}

tk_status tk_raster_scene_parse(const tk_ctx *ctx, const char *name, const char *text, size_t size,
                                const tk_raster_opts *defaults, tk_raster_scene *out) {
  if (!out || (!text && size)) return TK_ERR_INVALID_ARG;
  memset(out, 0, sizeof *out);
  tk__opts_take(&out->opts, sizeof out->opts, defaults, sizeof out->opts);
  parser p;
  memset(&p, 0, sizeof p);
  p.ctx = ctx, p.name = name ? name : "scene", p.scene = out;
  out->environment_layout = -1, out->environment_background = 1;
  const char *slash = name ? strrchr(name, '/') : NULL;
  p.dir = name ? name : "", p.dir_len = slash ? (size_t)(slash - name) + 1 : 0;
  char *buf = tk_alloc(ctx, size + 1);
  if (!buf) return TK_ERR_NO_MEMORY;
  memcpy(buf, text, size);
  buf[size] = 0;
  tk_status st = TK_OK;
  char *line = buf;
  while (!st && line <= buf + size) {
    char *end = memchr(line, '\n', (size_t)(buf + size - line));
    if (!end) end = buf + size;
    *end = 0;
    p.line++;
    if (strlen(line) != (size_t)(end - line)) st = bad(&p, "a NUL byte in the line", NULL);
    char *hash = strchr(line, '#');
    if (hash) *hash = 0;
    p.n = p.at = 0;
    for (char *w = strtok(line, " \t\r\f\v"); w && !st; w = strtok(NULL, " \t\r\f\v")) {
      if (p.n == MAX_WORDS) st = bad(&p, "more than 48 words on a line", NULL);
      else p.words[p.n++] = w;
    }
    if (!st && p.n) {
      const char *kw = next(&p);
      if (!strcmp(kw, "object")) st = object_start(&p);
      else if ((st = frame_line(&p, kw)) == NOT_FRAME)
        st = out->num_objects ? object_line(&p, kw, &out->objects[out->num_objects - 1]) : bad(&p, "unknown keyword", kw);
      if (!st && p.at < p.n) st = bad(&p, "words left over:", p.words[p.at]);
    }
    line = end + 1;
  }
  tk_free(ctx, buf);
  if (st) tk_raster_scene_free(ctx, out);
  return st;
}
