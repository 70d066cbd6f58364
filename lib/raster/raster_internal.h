/* What the rasterizer's files share: the frame's state, the vertex and the
 * set-up triangle. raster.c makes the frame (options, camera, vertices,
 * clipping, set-up), shade.c lights, tri.c fills the pixels of a tile. */
#ifndef TK_RASTER_INTERNAL_H
#define TK_RASTER_INTERNAL_H

#include "internal.h"
#include "texkit/raster.h"

/* The attributes a vertex carries and clipping interpolates: eye-space
 * position and normal (Phong), u-v, and the lit colours (Gouraud, flat). */
enum {
  A_EYE = 0,   /* 3 */
  A_NORMAL = 3, /* 3 */
  A_UV = 6,    /* 2 */
  A_COLOR = 8, /* 4: primary colour, alpha */
  A_SPEC = 12, /* 3: the specular colour kept apart (default mode) */
  A_TAN = 15,  /* 4: eye-space tangent and its w (normal and bump maps) */
  A_SCALE = 19, /* 2: 1 / |dp/du|, 1 / |dp/dv| of the face, eye space (bump maps) */
  A_COUNT = 21
};

typedef struct tk__rvert {
  double clip[4];
  float a[A_COUNT];
} tk__rvert;

/* A light in eye space, ready for the formula. */
typedef struct tk__elight {
  float pos[4]; /* eye space; w 0: a unit direction toward the light */
  float ambient[3], diffuse[3], specular[3], att[3];
} tk__elight;

/* What a face is drawn with: its material and diffuse map. */
typedef struct tk__draw {
  tk_raster_material mat;
  const tk_texture *tex;
  const tk_sampler *sampler;
  tk_tex_env env;
  const tk_raster_maps *maps; /* part 2's maps, or NULL */
  int tangents;               /* 1: the maps need tangent frames (A_TAN, A_SCALE) */
} tk__draw;

/* A triangle set up for the pixels: fixed-point window vertices (image
 * rows, y down) for coverage, ordered so that the edge functions are
 * positive inside, the weights' planes, depth and 1/w at the vertices,
 * attributes divided by w, its bounds. */
typedef struct tk__rtri {
  int64_t x[3], y[3];
  int64_t e0[3];          /* each edge function at the bounds' first pixel centre */
  int64_t ex[3], ey[3];   /* its steps per pixel in x and in y */
  int32_t bias[3];        /* 0 for top-left edges, -1 for the others */
  /* the barycentric weights over the window, from the unsnapped vertices
   * (as GL implementations set up their attribute planes): weight i is
   * w0[i] at the bounds' first pixel centre, plus wx[i] a pixel in x and
   * wy[i] a pixel in y */
  double w0[3], wx[3], wy[3];
  float z[3], q[3];       /* z_win, 1/w */
  float aq[3][A_COUNT];   /* attributes times 1/w */
  int32_t x0, y0, x1, y1; /* pixel bounds, inclusive */
  int32_t draw;           /* index into the frame's draws */
} tk__rtri;

typedef struct tk__frame {
  tk_raster_opts o;
  int32_t width, height;
  tk__elight lights[TK_RASTER_MAX_LIGHTS];
  int num_lights;
  float global_ambient[3];
  int phong_pixels;   /* lighting per pixel */
  tk__draw *draws;
  int32_t num_draws;
  tk__rtri *tris;
  int64_t num_tris, cap_tris;
  float *depth;
  uint8_t *rgba;      /* the colour pass's pixels (supersampled: the samples) */
  float *pass;        /* the other passes' pixels (raster.h: OUTPUT) */
  uint8_t *samples;   /* rgba when it is not the output's (allocated) */
  uint8_t background[4];
  /* part 2: world from eye for directions (the view's rotation transposed),
   * and the camera's rays for an environment background */
  float eye_to_world[9];
  float ray_x, ray_y;   /* perspective: tan(fovy / 2) times the aspect ratio, and alone */
  int orthographic;
} tk__frame;

/* 4x4 matrices, rows first, acting on column vectors: out = a b (out may
 * be a or b), and the identity. */
TK_INTERNAL void tk__raster_mat_mul(const double a[16], const double b[16], double out[16]);
TK_INTERNAL void tk__raster_mat_identity(double m[16]);

/* Lights a point (eye space, unit normal): the primary colour and alpha in
 * prim, the specular colour in spec; in GL mode both summed, clamped, in
 * prim (spec 0). */
TK_INTERNAL void tk__raster_light(const tk__frame *f, const tk_raster_material *m, const float pos[3],
                                  const float normal[3], float prim[4], float spec[3]);
/* The final colour of a fragment: texture environment, specular, encoding;
 * 0 when the fragment is discarded (alpha test: no colour, no depth). */
TK_INTERNAL int tk__raster_shade(const tk__frame *f, const tk__draw *d, const float a[A_COUNT],
                                  const float grad_uv[4], uint8_t out[4]);
/* envmap.c: the roughness a Phong exponent stands for (env.h's lobes);
 * the background pixel (x, y) (image rows from the top) sees. */
TK_INTERNAL float tk__raster_roughness_of(float shininess);
TK_INTERNAL void tk__raster_env_background(const tk__frame *f, int32_t x, int32_t y, uint8_t out[4]);
/* maps.c: the material and normal of a fragment after its maps; 0 when
 * the alpha test discards it. n in and out, unit, eye space. */
TK_INTERNAL int tk__raster_apply_maps(const tk__frame *f, const tk__draw *d, const float a[A_COUNT],
                                      const float grad[4], tk_raster_material *m, float n[3]);
/* displace.c: a face's corners and the points of its tessellation. */
typedef struct tk__dvert {
  double p[3];      /* object space */
  float n[3], uv[2], t[4];
} tk__dvert;
enum { TK__DISPLACE_MAX_LEVEL = 64, TK__DISPLACE_MAX_GRID = (TK__DISPLACE_MAX_LEVEL + 1) * (TK__DISPLACE_MAX_LEVEL + 2) / 2 };
/* Grid point (i, j) of a face cut `level` times (i + j <= level): weight
 * i / level on corner 1, j / level on corner 2. */
static inline int tk__displace_index(int level, int i, int j) { return j * (level + 1) - j * (j - 1) / 2 + i; }
/* The grid points of corners c[3] cut `level` times, moved along their
 * normals by the height the displacement map holds at their u-v, their
 * normals those of the moved surface. */
TK_INTERNAL void tk__raster_displace(const tk_raster_maps *maps, const tk__dvert c[3], int level, tk__dvert *grid);
/* A depth or normals pass's pixel p from a fragment's eye position and
 * normal (raster.h: OUTPUT). */
TK_INTERNAL void tk__raster_geometry(const tk__frame *f, const float a[A_COUNT], size_t p);
/* Fills the pixels of triangle t inside the tile [tx0, tx1) x [ty0, ty1). */
TK_INTERNAL void tk__raster_tri(const tk__frame *f, const tk__rtri *t, int32_t tx0, int32_t ty0, int32_t tx1,
                                int32_t ty1);
/* An eye-space direction to world space. */
static inline void tk__raster_to_world(const tk__frame *f, const float v[3], float w[3]) {
  for (int k = 0; k < 3; k++)
    w[k] = f->eye_to_world[3 * k] * v[0] + f->eye_to_world[3 * k + 1] * v[1] + f->eye_to_world[3 * k + 2] * v[2];
}
/* A linear colour value to 8 bits: sRGB-encoded, or round(255 c) in GL
 * mode; t in (-0.5, 0.5) moves the rounding threshold (dithering; 0: none). */
static inline uint8_t tk__raster_encode_at(int gl, float c, float t) {
  c = c > 0 ? (c < 1 ? c : 1) : 0;
  if (!gl) c = tk_linear_to_srgb(c);
  return (uint8_t)(c * 255.0f + 0.5f + t);
}
static inline uint8_t tk__raster_encode(int gl, float c) { return tk__raster_encode_at(gl, c, 0.0f); }

/* Ordered dithering's threshold at pixel (x, y): the 4 x 4 Bayer matrix,
 * (k + 0.5) / 16 - 0.5, so that a value between two steps comes out as the
 * right mix of both over each 4 x 4 block. */
static inline float tk__raster_dither(int32_t x, int32_t y) {
  static const uint8_t bayer[4][4] = {{0, 8, 2, 10}, {12, 4, 14, 6}, {3, 11, 1, 9}, {15, 7, 13, 5}};
  return ((float)bayer[y & 3][x & 3] + 0.5f) / 16.0f - 0.5f;
}
/* The threshold for a fragment written at out, a pixel of the frame's
 * colour (none when not asked, or when supersampling: the resolve dithers). */
static inline float tk__raster_dither_at(const tk__frame *f, const uint8_t *out) {
  if (!f->o.dither || f->samples) return 0.0f;
  const size_t p = (size_t)(out - f->rgba) / 4;
  return tk__raster_dither((int32_t)(p % (size_t)f->width), (int32_t)(p / (size_t)f->width));
}

#endif
