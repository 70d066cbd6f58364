/* The MTL reader: Wavefront material libraries. */
#include "mtl.h"

#include <stddef.h>
#include <stdio.h>
#include <string.h>

static void material_defaults(tk_material *m) {
  memset(m, 0, sizeof *m);
  for (int i = 0; i < 3; i++) {
    m->ambient[i] = 0.0f;
    m->diffuse[i] = 0.8f;
    m->specular[i] = 0.0f;
  }
  m->opacity = 1.0f;
  m->ior = 1.0f;
  m->shininess = 0.0f;
  m->illum = 2;
  m->bump_scale = 1.0f;
}

tk_material *tk__material_new(const tk_ctx *ctx, tk__vec *mats, const char *name) {
  tk_material *m = tk__vec_push(ctx, mats, 1);
  if (!m) return NULL;
  material_defaults(m);
  if (!(m->name = tk__strdup(ctx, name))) {
    mats->count--;
    return NULL;
  }
  return m;
}

static void read_rgb(char *p, float out[3]) {
  char *w = tk__word(&p);
  if (!w || !strcmp(w, "spectral") || !strcmp(w, "xyz")) return;
  float v[3];
  if (tk__parse_float(w, &v[0]) < 0) return;
  v[1] = v[2] = v[0]; /* one value means grey */
  for (int i = 1; i < 3; i++) {
    w = tk__word(&p);
    if (!w || tk__parse_float(w, &v[i]) < 0) {
      if (i == 1) v[1] = v[2] = v[0];
      break;
    }
  }
  memcpy(out, v, sizeof v);
}

/* Undoes tk__word's NUL after w when it wrote one (`after` is where it left
 * the cursor). */
static void unword(char *w, const char *after) {
  size_t n = strlen(w);
  if (after > w + n) w[n] = ' ';
}

/* A map line: options, then the file name (the rest; may hold spaces). */
/* cube: for refl, where each face of `-type cube_X` goes (mesh.h's order), else NULL */
static tk_status read_map(const tk_ctx *ctx, const char *dir, char *p, char **dst, float *bm, char **const cube[6]) {
  char type[16] = "";
  static const struct {
    const char *opt;
    int max_args;
  } opts[] = {{"-blendu", 1}, {"-blendv", 1}, {"-bm", 1},      {"-boost", 1}, {"-cc", 1},
              {"-clamp", 1},  {"-imfchan", 1}, {"-mm", 2},     {"-o", 3},     {"-s", 3},
              {"-t", 3},      {"-texres", 1},  {"-type", 1}};
  for (;;) {
    char *save = p;
    while (*p == ' ' || *p == '\t') p++;
    if (*p != '-') break;
    char *w = tk__word(&p);
    int args = -1;
    for (size_t i = 0; i < sizeof opts / sizeof opts[0]; i++)
      if (!strcmp(w, opts[i].opt)) args = opts[i].max_args;
    if (args < 0) { /* not an option: a file name starting with '-' */
      unword(w, p);
      p = save;
      break;
    }
    int is_bm = !strcmp(w, "-bm"), is_type = !strcmp(w, "-type");
    for (int a = 0; a < args; a++) {
      char *q = p;
      char *arg = tk__word(&q);
      if (!arg) break;
      float f;
      int numeric = tk__parse_float(arg, &f) == 1;
      /* on/off and names are single arguments; numbers may be several */
      if (!numeric && a > 0) {
        unword(arg, q);
        break;
      }
      if (is_bm && numeric && bm) *bm = f;
      if (is_type && !numeric) snprintf(type, sizeof type, "%s", arg);
      p = q;
      if (!numeric) break;
    }
  }
  char *name = tk__rest(p);
  if (!*name) return TK_OK;
  if (cube && !strncmp(type, "cube_", 5)) { /* refl -type cube_X: that face's field */
    static const char *const faces[6] = {"right", "left", "top", "bottom", "back", "front"};
    int k = 0;
    while (k < 6 && strcmp(type + 5, faces[k])) k++;
    if (k == 6) return TK_OK; /* an unknown face: ignored as unknown statements are */
    dst = cube[k];
  }
  tk_free(ctx, *dst);
  *dst = tk__join_path(ctx, dir, name);
  return *dst ? TK_OK : TK_ERR_NO_MEMORY;
}

/* The map keywords (mesh.h's list) and where each map goes. */
static const struct {
  const char *key, *alias1, *alias2;
  size_t offset;
} maps[] = {
#define MAP_ENTRY_(field, key, alias1, alias2) {key, alias1, alias2, offsetof(tk_material, field)},
    TK_MATERIAL_MAPS(MAP_ENTRY_)
#undef MAP_ENTRY_
};

tk_status tk__mtl_parse(const tk_ctx *ctx, const char *path, char *text, size_t size,
                        tk__vec *mats) {
  int owned = 0;
  char *t = tk__text_utf8(ctx, text, &size, &owned);
  if (!t) return TK_ERR_NO_MEMORY;
  char *dir = tk__dirname(ctx, path);
  if (!dir) {
    if (owned) tk_free(ctx, t);
    return TK_ERR_NO_MEMORY;
  }
  tk_status st = TK_OK;
  tk_material *m = NULL;
  char *p = t, *end = t + size;
  int line_no = 0, orphans = 0;
  char *line;
  while (!st && (line = tk__next_line(&p, end, &line_no))) {
    char *rest = line;
    char *key = tk__word(&rest);
    if (!key) continue;
    if (!strcmp(key, "newmtl")) {
      if (!(m = tk__material_new(ctx, mats, tk__rest(rest)))) st = TK_ERR_NO_MEMORY;
      continue;
    }
    if (!m) { /* statements before any newmtl have nothing to apply to */
      orphans++;
      continue;
    }
    float f;
    char *w;
    if (!strcmp(key, "Ka")) read_rgb(rest, m->ambient);
    else if (!strcmp(key, "Kd")) read_rgb(rest, m->diffuse);
    else if (!strcmp(key, "Ks")) read_rgb(rest, m->specular);
    else if (!strcmp(key, "Ke")) read_rgb(rest, m->emission);
    else if (!strcmp(key, "Ns") && (w = tk__word(&rest)) && tk__parse_float(w, &f) >= 0) m->shininess = f;
    else if (!strcmp(key, "Ni") && (w = tk__word(&rest)) && tk__parse_float(w, &f) >= 0) m->ior = f;
    else if (!strcmp(key, "d") && (w = tk__word(&rest))) {
      if (!strcmp(w, "-halo")) w = tk__word(&rest);
      if (w && tk__parse_float(w, &f) >= 0) m->opacity = f;
    } else if (!strcmp(key, "Tr") && (w = tk__word(&rest)) && tk__parse_float(w, &f) >= 0) m->opacity = 1.0f - f;
    else if (!strcmp(key, "illum") && (w = tk__word(&rest)) && tk__parse_float(w, &f) >= 0)
      m->illum = f >= 0 && f <= 100 ? (int)f : 0; /* models are 0..10 */
    else {
      for (size_t k = 0; k < sizeof maps / sizeof maps[0]; k++)
        if (!strcmp(key, maps[k].key) || !strcmp(key, maps[k].alias1) || !strcmp(key, maps[k].alias2)) {
          char **dst = (char **)((char *)m + maps[k].offset);
          char **const cube[6] = {&m->map_refl_cube_right, &m->map_refl_cube_left, &m->map_refl_cube_top,
                                  &m->map_refl_cube_bottom, &m->map_refl_cube_back, &m->map_refl_cube_front};
          st = read_map(ctx, dir, rest, dst, dst == &m->map_bump ? &m->bump_scale : NULL,
                        dst == &m->map_reflection ? cube : NULL);
          break;
        }
    }
  }
  if (orphans)
    tk_log(ctx, TK_LOG_WARNING, "%s: %d statements before the first newmtl ignored", path, orphans);
  tk_free(ctx, dir);
  if (owned) tk_free(ctx, t);
  return st;
}
