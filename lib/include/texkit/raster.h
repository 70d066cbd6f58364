/* texkit/raster.h - the reference rasterizer: meshes lit, shaded and
 * textured into an image, by the rules of fixed-function OpenGL.
 *
 * COORDINATES AND RULES
 *   Object positions go through the object's model matrix (world from
 *   object), the camera's view (gluLookAt) and projection (gluPerspective or
 *   glOrtho) into clip space; every triangle is clipped against the six
 *   planes of the view volume (near and far included), divided by w and
 *   mapped to the viewport: x_win = (x/w + 1) W/2, y_win = (y/w + 1) H/2
 *   (y up, as GL), z_win = (z/w + 1)/2. Image row 0 is the top row (y_win
 *   = H). Pixel centres are at (i + 0.5, j + 0.5). Vertices are snapped to
 *   1/256 of a pixel (TK_RASTER_SUBPIXEL_BITS) and coverage is decided
 *   there exactly, by integer edge functions, with the top-left rule in the
 *   image (row 0 at the top): a centre on an edge belongs to the triangle
 *   whose edge is a top edge (horizontal, the triangle below it) or a left
 *   edge. So triangles that share edges cover every pixel once. The depth
 *   test is GL_LESS on z_win interpolated linearly in the window; every
 *   other attribute is interpolated perspective-correctly (through 1/w).
 *   Attributes come from planes through the unsnapped window vertices (as
 *   GL implementations set them up), coverage from the snapped ones.
 *   Front faces are counter-clockwise in the window (GL's default).
 *
 * LIGHTING (in eye space)
 *   The Phong model summed over the lights, per RGB channel:
 *     c = ke + ka Ia(global) + sum_i att_i [ka Ia_i + kd Id_i max(N.L, 0)
 *         + ks Is_i s_i]
 *   s_i = max(R.V, 0)^n (classic Phong, R the reflection of L about N) or
 *   max(N.H, 0)^n (TK_SPECULAR_BLINN, H = normalize(L + V): what GL
 *   computes), and 0 where N.L <= 0. att = 1/(c1 + c2 d + c3 d^2) for
 *   positional lights, clamped to at most 1 unless opts.gl (GL does not
 *   clamp); directional lights (w = 0) have att = 1. V points to the eye
 *   (local viewer) or is (0, 0, 1) (infinite viewer, GL's default).
 *   Two-sided lighting is off, as in GL: back faces are lit with their own
 *   normal.
 *   Shading: FLAT lights once per face (default: the face normal at the
 *   face's centroid; opts.gl: the last vertex of the triangle, GL's
 *   provoking vertex, with its normal); GOURAUD lights the vertices and
 *   interpolates colour; PHONG interpolates the normal and eye position and
 *   lights every pixel.
 *
 * TEXTURES AND COLOUR
 *   A material's diffuse map is sampled through the sampler (texture.h) at
 *   the interpolated u-v, lambda from the analytic derivatives of the
 *   perspective mapping at the pixel centre (GL mode: at the centre of the
 *   pixel's 2x2 quad, where GL implementations' quad differences take
 *   them; quads aligned to even image rows and columns), then combined with the lit
 *   colour by the texture environment: REPLACE c = ct; MODULATE c = cf ct;
 *   DECAL c = cf (1 - at) + ct at (alpha cf's). By default everything is in
 *   linear light: material colours are linear, textures must be made with
 *   TK_VALUES_LINEAR (their premultiplied samples are divided by alpha), the
 *   specular term is added after texturing (GL's SEPARATE_SPECULAR_COLOR)
 *   and the frame is encoded to sRGB. With opts.gl the pipeline is
 *   fixed-function GL 1.x: textures made with TK_VALUES_STORED, colours
 *   clamped to [0, 1] per vertex (and after lighting per pixel), specular
 *   included before texturing (SINGLE_COLOR), and 8-bit output round(255 c)
 *   with no curve.
 *
 * OUTPUT
 *   An RGBA 8-bit image (sRGB-tagged), straight alpha: covered pixels have
 *   the fragment's alpha, others the background's. With opts.ssaa N > 1 the
 *   frame is rendered at N W x N H and each pixel is the mean of its N x N
 *   samples: colour in linear light weighted by alpha (GL mode: the stored
 *   values), then encoded again. opts.dither moves each pixel's rounding
 *   threshold by the 4 x 4 Bayer matrix's (k + 0.5) / 16 - 1/2 of a step
 *   (after the sRGB curve): smooth gradients without banding, each 4 x 4
 *   block's mean the undithered value's. With ssaa the samples are not
 *   dithered; their resolved mean is. Other passes (opts.pass), float images
 *   with no supersampling: TK_RASTER_PASS_DEPTH one channel, the distance
 *   in front of the eye along the view axis (-z in eye space) of the
 *   nearest fragment, 0 where nothing is drawn; TK_RASTER_PASS_NORMALS RGBA,
 *   the unit eye-space normal interpolated to the pixel (x right, y up, z
 *   toward the eye) and alpha 1, all 0 where nothing is drawn.
 *
 * THREADS AND OWNERSHIP
 *   tk_raster_render borrows the scene (meshes, textures) for the call and
 *   allocates the output, which the caller frees with tk_image_free. The
 *   frame is cut into tiles rendered on up to ctx->threads threads; every
 *   pixel sees its triangles in the scene's order whatever the thread
 *   count, so the bytes do not depend on it.
 */
#ifndef TEXKIT_RASTER_H
#define TEXKIT_RASTER_H

#include "env.h"
#include "mesh.h"
#include "texture.h"

#ifdef __cplusplus
extern "C" {
#endif

#define TK_RASTER_SUBPIXEL_BITS 8
#define TK_RASTER_MAX_LIGHTS 8

typedef enum tk_shading {
  TK_SHADING_PHONG = 0,   /* normal interpolated, lit per pixel (default) */
  TK_SHADING_GOURAUD = 1, /* lit per vertex, colour interpolated */
  TK_SHADING_FLAT = 2,    /* lit once per face */
  TK_SHADING_UNLIT = 3    /* the material's diffuse colour (times texture), no lights */
} tk_shading;
#define TK_SHADING_COUNT 4

/* "phong", "gouraud", "flat" (also "constant"), "unlit"; and the inverse. */
TK_API const char *tk_shading_name(tk_shading s);
TK_API tk_status tk_shading_parse(const char *name, tk_shading *out);

typedef enum tk_specular {
  TK_SPECULAR_PHONG = 0, /* (R.V)^n, the classic model (default) */
  TK_SPECULAR_BLINN = 1  /* (N.H)^n, as fixed-function GL */
} tk_specular;

typedef enum tk_tex_env {
  TK_TEX_ENV_MODULATE = 0, /* GL's default */
  TK_TEX_ENV_REPLACE = 1,
  TK_TEX_ENV_DECAL = 2
} tk_tex_env;
#define TK_TEX_ENV_COUNT 3

/* "modulate", "replace", "decal"; and the inverse. */
TK_API const char *tk_tex_env_name(tk_tex_env e);
TK_API tk_status tk_tex_env_parse(const char *name, tk_tex_env *out);

/* A light, as GL's glLight state. position is in world space, or in eye
 * space when eye_space is 1 (a light that moves with the camera). */
typedef struct tk_raster_light {
  float position[4];     /* w = 0: a direction toward the light; w != 0: a point */
  float ambient[3], diffuse[3], specular[3];
  float attenuation[3];  /* c1, c2, c3; all zero means 1, 0, 0 */
  int eye_space;
} tk_raster_light;

/* A material, as GL's glMaterial (front and back alike). */
typedef struct tk_raster_material {
  float ambient[3], diffuse[3], specular[3], emission[3];
  float alpha;           /* 0..1 */
  float shininess;       /* Phong exponent, 0..128 in GL */
} tk_raster_material;

/* A material from an MTL one: Ka Kd Ks Ke, Ns, d. */
TK_API tk_raster_material tk_raster_material_from_mtl(const tk_material *m);

typedef struct tk_raster_camera {
  /* eye equal to target (all zero: the default) frames the scene's bounding
   * sphere: eye, target, up, near and far computed, fovy kept (0: 40),
   * looking along `direction` */
  double eye[3], target[3], up[3]; /* up zero: +Y */
  double direction[3];   /* automatic: from the target toward the eye; zero:
                            (0.4, 0.3, 1) */
  double fovy;           /* degrees, perspective; 0: 40 */
  double near_plane, far_plane;    /* > 0; 0 0: around the bounding sphere as seen from the eye */
  int orthographic;      /* 1: glOrtho with half-height ortho_height */
  double ortho_height;
} tk_raster_camera;

/* Texture coordinates generated from positions, per coordinate (s: u,
 * t: v), as GL's glTexGen at each vertex: OBJECT_LINEAR plane . (x, y, z,
 * 1) of the object position; EYE_LINEAR plane . (x, y, z, 1) of the eye
 * position, the plane given in eye space (as GL's EYE_PLANE given under an
 * identity modelview); SPHERE_MAP GL's sphere map: r = u - 2 n (n . u)
 * with u the unit vector from the eye to the vertex and n the eye-space
 * normal, m = 2 sqrt(rx^2 + ry^2 + (rz + 1)^2), s = rx / m + 1/2, t = ry /
 * m + 1/2. */
typedef enum tk_texgen_mode {
  TK_TEXGEN_NONE = 0, /* the mesh's u-v */
  TK_TEXGEN_OBJECT_LINEAR = 1,
  TK_TEXGEN_EYE_LINEAR = 2,
  TK_TEXGEN_SPHERE_MAP = 3
} tk_texgen_mode;
#define TK_TEXGEN_COUNT 4

/* "none", "object-linear", "eye-linear", "sphere-map"; and the inverse. */
TK_API const char *tk_texgen_name(tk_texgen_mode m);
TK_API tk_status tk_texgen_parse(const char *name, tk_texgen_mode *out);

typedef struct tk_texgen {
  tk_texgen_mode mode;
  float plane[4];
} tk_texgen;

/* ---- part 2: environments and the other maps ---------------------------------
 *
 * ENVIRONMENTS
 *   A tk_raster_env is an environment map in any of envbake's layouts
 *   (env.h: one definition of each layout's directions, tk_env_from_dir;
 *   cube layouts are read as GL faces texel for texel), optionally with
 *   envbake's glossy levels (tk_env_prefilter: six GL face chains whose level
 *   k has roughness k / (levels - 1)) and its irradiance (spherical
 *   harmonics; projected from the map when not given). Directions are in
 *   world space (+Y up, as env.h). A reflective material (tk_raster_maps.
 *   reflection) adds ks times the environment in r = u - 2 n (n . u), u the
 *   unit vector from the eye to the point and n the shading normal: a
 *   mirror, or with glossy levels the level of the roughness the material's
 *   Phong exponent Ns stands for (env.h: n = 1 / (2 alpha^2) - 1/2, alpha =
 *   roughness^2). opts.environment with opts.env_diffuse adds kd E(n) / pi
 *   (E the SH irradiance: a Lambertian surface in the environment's light);
 *   with opts.env_background the pixels no triangle covers show the
 *   environment seen through them. Lit per pixel (Phong shading); not in GL
 *   mode.
 *
 * OTHER MAPS (per material, tk_raster_maps; sampled with the object's sampler at the u-v)
 *   specular (map_Ks) multiplies ks, shininess (map_Ns) multiplies Ns by its
 *   first channel, emission (map_Ke) multiplies ke; alpha (map_d) multiplies d
 *   by its first channel (its alpha when it has one), and fragments whose alpha is below
 *   opts.alpha_test (0: 0.5) are discarded (no colour, no depth).
 *   normal (norm): a tangent-space normal map, encoded n 0.5 + 0.5, +Y (flip_y:
 *   -Y, texbump's --flip-y), in the frame of per-corner tangents made from the
 *   u-v (tk_mesh_tangents: MikkTSpace's construction). bump (map_bump / bump,
 *   -bm bump_scale): Blinn's perturbed normal n' = n - bump_scale (s_u T /
 *   |dp/du| + s_v B / |dp/dv|), T and B the tangent frame, |dp/du| |dp/dv|
 *   the face's lengths per unit of u and v, (s_u, s_v) the map's two
 *   channels: texbump's slopes of the height (tk_bump_slopes with world_width
 *   1: per unit of u-v, its derivative filters), so a height value of 1 is
 *   bump_scale units of u-v tall.
 *   displacement (disp): the surface moves. Each face of the object is cut
 *   into L^2 triangles, L the object's longest edge on screen in pixels (so
 *   about a pixel each; at most 64, and at most about 2^22 triangles), every
 *   face alike, so that faces sharing an edge (and its corners' normals and
 *   u-v) get the same points there: no cracks. Each point moves along its
 *   interpolated unit normal by the map's first channel (bilinear at level 0,
 *   repeating) times displacement_scale, and gets the normal of the moved
 *   surface (Blinn's, the height's derivatives by texbump's 5-tap fourth-order
 *   difference a texel apart).
 *   The maps but displacement apply in Phong shading alone. */
typedef struct tk_raster_env tk_raster_env;

/* An environment from envbake's outputs: mirror (any layout; borrowed for
 * the call, copied), glossy NULL or six GL face chains (copied), sh NULL
 * (then projected from mirror) or the coefficients. Free with
 * tk_raster_env_free (NULL fine). */
TK_API tk_status tk_raster_env_new(const tk_ctx *ctx, const tk_env *mirror, const struct tk_mip_chain *glossy,
                                   const tk_env_sh *sh, tk_raster_env **out);
TK_API void tk_raster_env_free(const tk_ctx *ctx, tk_raster_env *env);
/* The environment in direction dir (world space, any length): bilinear at
 * level 0 (roughness 0 or no glossy levels), else the glossy level of that
 * roughness; alpha 1. */
TK_API void tk_raster_env_sample(const tk_raster_env *env, const float dir[3], float roughness, float out[4]);
/* The SH irradiance E(dir), clamped at 0. */
TK_API void tk_raster_env_irradiance(const tk_raster_env *env, const float dir[3], float out[3]);

typedef struct tk_raster_maps {
  const tk_texture *specular, *shininess, *alpha, *emission; /* NULL: none */
  const tk_texture *normal;    /* tangent-space normal map (data values) */
  int normal_flip_y;           /* 1: -Y (DirectX) */
  const tk_texture *bump;      /* height map (data values) */
  float bump_scale;            /* 0: 1 */
  const tk_raster_env *reflection; /* reflected environment, or NULL */
  const tk_texture *displacement;  /* height map (data values), or NULL */
  float displacement_scale;        /* object units of a height value of 1; 0: 1 */
} tk_raster_maps;

/* The material ball, for the other tools' previews: a unit sphere (u-v by
 * longitude, one turn, and latitude) wearing `maps` and `diffuse` (each may
 * be NULL) on a grey ground plane, under a key light from the upper left
 * and, when env is not NULL, in that environment (its irradiance, its
 * background; maps->reflection is what the ball mirrors). size x size
 * RGBA8, allocated: free with tk_image_free. Borrows everything. */
TK_API tk_status tk_raster_material_ball(const tk_ctx *ctx, const tk_raster_maps *maps, const tk_texture *diffuse,
                                         const tk_raster_env *env, int32_t size, tk_image *out);

/* One object of a scene. A triangle mesh with corner normals (the lit
 * shading modes need them: tk_mesh_normals); u-v when textured. */
typedef struct tk_raster_object {
  const tk_mesh *mesh;
  double model[16];      /* world from object, rows first; all zero: identity */
  /* the material of faces with none (face_material -1), and of every face
   * when use_override is 1 */
  tk_raster_material material;
  int use_override;
  /* per material of the mesh (mesh->num_materials entries, each may be
   * NULL), or NULL: the diffuse maps */
  const tk_texture *const *diffuse_maps;
  const tk_texture *texture; /* when not NULL: every face's diffuse map */
  tk_sampler sampler;
  tk_tex_env tex_env;
  tk_texgen texgen[2];   /* s (u) and t (v); mode NONE: the mesh's u-v */
  /* part 2: per material of the mesh (num_materials entries) or NULL; and
   * when every_face_maps is not NULL, the maps of every face */
  const tk_raster_maps *maps;
  const tk_raster_maps *every_face_maps;
} tk_raster_object;

typedef enum tk_raster_pass {
  TK_RASTER_PASS_COLOR = 0,   /* the lit frame (default) */
  TK_RASTER_PASS_DEPTH = 1,   /* eye-space depth, F32, 1 channel */
  TK_RASTER_PASS_NORMALS = 2  /* eye-space normals, F32 RGBA */
} tk_raster_pass;
#define TK_RASTER_PASS_COUNT 3

typedef struct tk_raster_opts {
  uint32_t size;               /* sizeof, set by tk_raster_opts_init; 0 ok */
  int32_t width, height;       /* pixels; 0: 512 */
  int32_t ssaa;                /* supersampling, samples per axis 1..16; 0: 1 */
  tk_raster_pass pass;         /* what the image holds (OUTPUT) */
  int dither;                  /* 1: ordered dithering (4 x 4 Bayer) of the 8-bit colour */
  tk_raster_camera camera;     /* all zero: automatic */
  float background[4];         /* straight RGBA, linear (gl: as stored); zero: transparent */
  tk_shading shading;
  tk_specular specular;
  int infinite_viewer;         /* 1: V = (0, 0, 1) (GL's default); 0: local viewer */
  int num_lights;              /* 0..TK_RASTER_MAX_LIGHTS; 0 with no_default_light 0:
                                  one white light over the camera's right shoulder */
  int no_default_light;
  tk_raster_light lights[TK_RASTER_MAX_LIGHTS];
  float global_ambient[3];     /* GL's LIGHT_MODEL_AMBIENT; zero: 0.2 0.2 0.2 */
  int no_global_ambient;       /* 1: zero global ambient */
  int cull_back;               /* 1: back faces are not drawn */
  int gl;                      /* 1: fixed-function GL (above) */
  /* part 2 (ENVIRONMENTS); fields from here on are read only from callers
   * whose size covers them */
  const tk_raster_env *environment; /* NULL: none */
  int env_diffuse;             /* 1: kd E(n) / pi added */
  int env_background;          /* 1: the background is the environment */
  float alpha_test;            /* map_d's threshold; 0: 0.5 */
} tk_raster_opts;

static inline void tk_raster_opts_init(tk_raster_opts *opts) { tk_opts_init(opts, sizeof *opts); }

/* Renders the objects into *out (allocated: RGBA u8, width x height; freed
 * by the caller with tk_image_free). Borrows objects and everything they
 * point at. Refuses bad options (naming them), invalid meshes, non-finite
 * positions and a camera with no view (eye at the target, near >= far). */
TK_API tk_status tk_raster_render(const tk_ctx *ctx, const tk_raster_object *objects, int32_t num_objects,
                                  const tk_raster_opts *opts, tk_image *out);

/* The camera tk_raster_render uses: an automatic one (eye == target) made
 * to frame the scene's bounds for the aspect ratio width / height; any
 * other copied, with its zero fields given their defaults. */
TK_API tk_status tk_raster_frame(const tk_ctx *ctx, const tk_raster_object *objects, int32_t num_objects,
                                 const tk_raster_camera *camera, double aspect, tk_raster_camera *out);

/* ---- scene files ------------------------------------------------------------
 *
 * A text file stating a frame, a line each ('#' starts a comment; words
 * separated by blanks; a path may not hold blanks). Frame lines:
 *   size W H                      background R G B A
 *   camera [eye X Y Z] [target X Y Z] [up X Y Z] [fovy DEG] [near N] [far F]
 *   ortho HALF_HEIGHT             (orthographic; camera auto frames the scene)
 *   camera auto                   (the default)
 *   shading phong|gouraud|flat|unlit    lighting on|off (off: unlit)
 *   specular phong|blinn          viewer local|infinite
 *   ambient R G B                 (the global ambient)
 *   cull on|off                   gl on|off
 *   light position X Y Z W [ambient R G B] [diffuse R G B] [specular R G B]
 *         [attenuation C1 C2 C3] [eye]   (diffuse and specular default to 1)
 * Object lines, after `object MESHFILE` (which starts one):
 *   translate X Y Z | rotate DEG X Y Z | scale X Y Z   (GL's order: each
 *                                 multiplies the model matrix on the right)
 *   material [ambient R G B] [diffuse R G B] [specular R G B] [emission R G B]
 *            [shininess N] [alpha A]   (every face; default: the MTL's)
 *   color R G B                   (a material of that diffuse colour)
 *   texture FILE                  (every face's diffuse map; default: map_Kd)
 *   filter MIN [MAG]              (texture.h's names) wrap S [T]
 *   env modulate|replace|decal    texgen s|t MODE [A B C D]
 * Part 2 (ENVIRONMENTS, OTHER MAPS): a frame line
 *   environment FILE [layout L] [background on|off]   (any envbake layout,
 *                                 by its shape unless L; it lights every
 *                                 surface by its irradiance and, by default,
 *                                 is the background)
 * and object lines
 *   reflect                       (mirrors the environment, times ks)
 *   normalmap FILE [flip-y]       bumpmap FILE [SCALE]     displace FILE [SCALE]
 * Paths are relative to the scene file's folder. */
typedef struct tk_raster_scene_object {
  char *mesh_path;          /* resolved; allocated */
  char *texture_path;       /* NULL: the MTL's maps */
  char *normal_path, *bump_path, *displace_path; /* part 2; NULL: none */
  float bump_scale, displace_scale;              /* 0: 1 */
  int normal_flip_y, reflect;
  tk_raster_object object;  /* mesh and textures NULL: the caller loads them */
} tk_raster_scene_object;

typedef struct tk_raster_scene {
  tk_raster_opts opts;
  char *environment_path;   /* part 2; NULL: none */
  int environment_layout;   /* -1: by the picture's shape */
  int environment_background; /* 1 unless "background off" */
  int32_t num_objects;
  tk_raster_scene_object *objects;
} tk_raster_scene;

/* Parses a scene file's text (name: its path, for messages and folders)
 * over `defaults` (NULL: tk_raster_opts_init's). A bad line is refused with
 * "NAME:LINE: what is wrong" (TK_ERR_BAD_FILE). Borrows text; *out is
 * allocated, freed with tk_raster_scene_free. */
TK_API tk_status tk_raster_scene_parse(const tk_ctx *ctx, const char *name, const char *text, size_t size,
                                       const tk_raster_opts *defaults, tk_raster_scene *out);
TK_API void tk_raster_scene_free(const tk_ctx *ctx, tk_raster_scene *scene);

#ifdef __cplusplus
}
#endif
#endif
