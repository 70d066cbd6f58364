/* texkit/env.h - environment maps: layouts and the conversions between them.
 *
 * DIRECTIONS
 *   World space is right-handed with +Y up. Every layout is a pair of exact
 *   functions, direction -> (face, s, t) and back (tk_env_to_dir,
 *   tk_env_from_dir), with (s, t) in [0, 1] over the face (or the whole
 *   image for single-picture layouts), s to the right and t DOWN the image
 *   as displayed (t = (row + 0.5) / height at texel centres, as every layout
 *   here samples at texel centres: no texel lies on a seam, none twice).
 *
 * LAYOUTS
 *   LATLONG     OpenEXR's envmap: longitude 0 toward +Z at the centre
 *               column, +pi/2 (toward +X) a quarter to the LEFT (the map is
 *               seen from inside), latitude +pi/2 (+Y) at the top row;
 *               width = 2 height. OpenEXR's ImfEnvmap puts the first and
 *               last texel centres on the map's edges; here they sit half a
 *               texel inside, the same function of (s, t) otherwise.
 *   CUBE        OpenEXR's cube: six square faces stacked top to bottom in
 *               the order +X -X +Y -Y +Z -Z, each oriented as ImfEnvmap's
 *               CubeMap namespace says (the envmap attribute ENVMAP_CUBE).
 *   FACES       six images in OpenGL's order and orientation (texture.h:
 *               tk_cube_face_st): what the rasterizer and face files use.
 *   STRIP       those six GL faces side by side, 6n x n.
 *   HCROSS      4n x 3n, the cube unfolded as seen from inside: the middle
 *               row +X +Z -X -Z (so +Z, the lat-long's centre, is the second
 *               cell), +Y above +Z and -Y below it, every shared edge of the
 *               picture continuous.
 *   VCROSS      3n x 4n: the middle column +Y +Z -Y -Z top to bottom (-Z
 *               upside down), +X and -X left and right of +Z.
 *   SPHERE      OpenGL's GL_SPHERE_MAP seen by a viewer at +Z looking down
 *               -Z: the texel at (s, t) (t up, as GL) holds the direction
 *               r reflected by the unit sphere, m = 2 sqrt(rx^2 + ry^2 +
 *               (rz + 1)^2), s = rx / m + 0.5, t = ry / m + 0.5. The disk's
 *               centre is +Z, its rim -Z; texels outside the disk are 0.
 *   OCTAHEDRAL  the sphere onto the octahedron |x| + |y| + |z| = 1, +Y at
 *               the centre, +X to the right, -Z toward the top, the lower
 *               half folded out to the corners; square.
 *
 * VALUES
 *   Conversions sample the source bilinearly at each output texel centre,
 *   in float, across seams (the lat-long wraps around, the cube's faces
 *   join: the sampler's seamless cube). An output texel that spans more
 *   than a source texel along an axis (its middle line measured in source
 *   texels: a lat-long's columns close up toward the poles) holds instead
 *   the solid-angle-weighted mean of the source over its footprint: a grid
 *   of points two per source texel along each axis (at most 1024), each
 *   bilinear and weighted by the output layout's solid angle there; near a
 *   lat-long's poles, where a texel spans many of its columns, the points
 *   read copies of its rows averaged across 2^k columns (each row's texels
 *   share one solid angle: exact in energy), the coarsest in which the
 *   footprint still spans 32 texels. So a small output neither aliases nor
 *   moves energy (measured: the
 *   solid-angle mean kept within 0.1% shrinking a 512 x 256 panorama with a
 *   sun of 1000 and a lamp at the zenith, 0.7% into a sphere map, whose rim
 *   is its weak spot). Colour is converted as stored (environment maps are
 *   linear light).
 *   NaN and infinite values (float and half sources) have no mean: every
 *   call that filters or integrates (tk_env_convert unless opts.nearest,
 *   tk_env_sh_project, tk_env_irradiance, tk_env_prefilter) refuses them,
 *   TK_ERR_INVALID_ARG, its message giving their count and the first's
 *   face and texel.
 */
#ifndef TEXKIT_ENV_H
#define TEXKIT_ENV_H

#include "image.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum tk_env_layout {
  TK_ENV_LATLONG = 0,
  TK_ENV_CUBE = 1,
  TK_ENV_FACES = 2,
  TK_ENV_STRIP = 3,
  TK_ENV_HCROSS = 4,
  TK_ENV_VCROSS = 5,
  TK_ENV_SPHERE = 6,
  TK_ENV_OCTAHEDRAL = 7
} tk_env_layout;
#define TK_ENV_LAYOUT_COUNT 8

/* "latlong", "cube", "faces", "strip", "hcross", "vcross", "sphere",
 * "octahedral"; and the inverse ("cross" is hcross). */
TK_API const char *tk_env_layout_name(tk_env_layout l);
TK_API tk_status tk_env_layout_parse(const char *name, tk_env_layout *out);

/* The number of faces a layout's picture is cut into (6 for the cube
 * layouts, 1 otherwise). */
TK_API int tk_env_faces(tk_env_layout l);

/* The direction (not normalised) through (s, t) of face `face` of a layout
 * (t down; faces in the layout's own order: GL's +X -X +Y -Y +Z -Z for
 * every cube layout, each in its layout's orientation). Points of the
 * sphere map outside its disk give the zero vector. */
TK_API void tk_env_to_dir(tk_env_layout l, int face, double s, double t, double dir[3]);
/* The face and (s, t) a direction falls on. */
TK_API void tk_env_from_dir(tk_env_layout l, const double dir[3], int *face, double *s, double *t);

/* Where a face sits in a layout's one picture of face size n: its top-left
 * texel (x, y) in the picture; the picture's size in *w, *h. */
TK_API void tk_env_face_rect(tk_env_layout l, int face, int32_t n, int32_t *x, int32_t *y, int32_t *w, int32_t *h);

/* An environment: one picture, or for FACES six images (face k at faces[k];
 * every other layout uses faces[0] alone). Views: the caller owns them. */
typedef struct tk_env {
  tk_env_layout layout;
  tk_image faces[6];
} tk_env;

/* ORIENTATION PRESETS
 *   How engines lay out a lat-long (every one of them uses GL's cube faces,
 *   as FACES does; a preset changes lat-long pictures alone):
 *   OPENEXR   the default: +Z at the centre column, +X a quarter to the left
 *             (ImfEnvmap; USD, OpenImageIO).
 *   OPENGL    the same: GL has cube faces and sphere maps, no lat-long.
 *   FILAMENT  ("cmgen") the same: what cmgen writes by default from a
 *             lat-long read this way (cmgen reads lat-longs as CMFT does and
 *             mirrors its cube back; cmgen --no-mirror writes CMFT's).
 *   CMFT      +Z at the centre, +X a quarter to the RIGHT: cmft's
 *             latLongFromVec, u = (pi + atan2(x, z)) / (2 pi), v = acos(y) / pi.
 *   THREEJS   ("+x", "gltf") +X at the centre, +Z a quarter to the right:
 *             three.js's equirectUv, u = atan2(z, x) / (2 pi) + 0.5, v =
 *             asin(y) / pi + 0.5 (v up); a turn of OpenEXR's by 90 degrees. */
typedef enum tk_env_preset {
  TK_ENV_PRESET_OPENEXR = 0,
  TK_ENV_PRESET_OPENGL = 1,
  TK_ENV_PRESET_FILAMENT = 2,
  TK_ENV_PRESET_CMFT = 3,
  TK_ENV_PRESET_THREEJS = 4
} tk_env_preset;
#define TK_ENV_PRESET_COUNT 5

/* "openexr", "opengl", "filament", "cmft", "threejs"; parse also takes
 * "cmgen" (filament), "+x" and "gltf" (threejs). */
TK_API const char *tk_env_preset_name(tk_env_preset p);
TK_API tk_status tk_env_preset_parse(const char *name, tk_env_preset *out);
/* The 3 x 3 matrix (rows) taking the direction a preset's lat-long shows
 * at a texel to the one OpenEXR's shows there: mirror or turn. */
TK_API void tk_env_preset_matrix(tk_env_preset p, double m[9]);

typedef struct tk_env_convert_opts {
  uint32_t size;        /* sizeof, set by tk_env_convert_opts_init; 0 fine */
  int32_t face_size;    /* the output's face size (cube layouts) or height;
                           0: as much resolution as the source has (a W x H
                           lat-long gives W / 4 faces, and back) */
  int nearest;          /* 1: nearest texel, no filtering (for tests) */
  tk_env_preset from_preset; /* a lat-long source's orientation; 0 OpenEXR's */
  tk_env_preset to_preset;   /* a lat-long output's */
  double yaw;           /* degrees: the output shows the source turned about
                           +Y, +Z toward +X for yaw > 0 (what the source
                           shows at +Z, the output shows at (sin, 0, cos)) */
  uint8_t face_xform[6]; /* cube outputs, per face (the layout's order):
                           (x & 3) quarter turns clockwise of the face's
                           image, then x & 4: mirrored left to right; 0 */
} tk_env_convert_opts;

static inline void tk_env_convert_opts_init(tk_env_convert_opts *opts) { tk_opts_init(opts, sizeof *opts); }

/* The size a layout's picture gets for face size (or height) n: sphere and
 * octahedral maps are 2n x 2n... see tk_env_face_rect; n as face_size says.
 * The default n of an output from a source. */
TK_API int32_t tk_env_default_size(tk_env_layout from, const tk_image *src_face0, tk_env_layout to);

/* Converts src into layout `to`: float32 images (channels as the source's,
 * up to 4), allocated in out->faces (six for FACES, else one). Free with
 * tk_env_free. src's images are borrowed. */
TK_API tk_status tk_env_convert(const tk_ctx *ctx, const tk_env *src, tk_env_layout to,
                                const tk_env_convert_opts *opts, tk_env *out);

/* Frees the images of an environment tk_env_convert made; accepts NULL. */
TK_API void tk_env_free(const tk_ctx *ctx, tk_env *env);

/* ---- prefiltering: spherical harmonics, irradiance, glossy mip levels ----
 *
 * SOLID ANGLES
 *   Sums over an environment weight each texel by its exact solid angle
 *   (tk_env_texel_solid_angle): a lat-long row spans 2 pi / w in longitude
 *   between its two latitudes, sin(lat0) - sin(lat1) in height (the
 *   cos(latitude) weight, integrated); a cube texel the exact area of its
 *   square on the unit cube seen from the centre (about
 *   4 / (n^2 (1 + a^2 + b^2)^(3/2))); a sphere-map texel 16 / n^2 when its
 *   centre is inside the disk, else 0 (GL's sphere map has a constant 4 sr
 *   per unit area of the disk; its rim, all of it near -Z, is the layout's
 *   weak spot); an octahedral texel the spherical area of its corners, 4 x 4
 *   pieces. The weights are then scaled to sum to 4 pi exactly, and each
 *   texel's value multiplies the basis averaged over the texel (2 x 2 Gauss
 *   points), so that a constant has no band 1 or 2 to 1e-6.
 *
 * SPHERICAL HARMONICS
 *   tk_env_sh holds the 9 real, orthonormal spherical harmonics of bands 0-2
 *   (the integral over the sphere of Y_i Y_j is 1 when i == j, else 0) per
 *   colour channel (R, G, B; grey images are replicated, a fourth channel is
 *   ignored), in world space (x, y, z as DIRECTIONS above, +Y up), in the
 *   order of Sloan's "Stupid SH tricks":
 *     c[0] Y00  = 0.282095                    (1 / (2 sqrt(pi)))
 *     c[1] Y1-1 = 0.488603 y   c[2] Y10 = 0.488603 z   c[3] Y11 = 0.488603 x
 *     c[4] Y2-2 = 1.092548 x y   c[5] Y2-1 = 1.092548 y z
 *     c[6] Y20  = 0.315392 (3 z^2 - 1)
 *     c[7] Y21  = 1.092548 x z   c[8] Y22  = 0.546274 (x^2 - y^2)
 *   c[i] = the integral of L(d) Y_i(d) over the sphere, so a constant
 *   radiance L gives c[0] = 2 sqrt(pi) L. The irradiance of a direction n
 *   (cosine-weighted over its hemisphere) is Ramamoorthi and Hanrahan's
 *   E(n) = sum_i A_l(i) c[i] Y_i(n), A0 = pi, A1 = 2 pi / 3, A2 = pi / 4.
 */
typedef struct tk_env_sh {
  double c[9][3]; /* c[i][channel] */
} tk_env_sh;

/* The solid angle (steradians, unscaled) of texel (i, j) (column, row from
 * the top) of face `face` of a layout whose face size (cube layouts),
 * height (lat-long) or side (sphere, octahedral) is n. */
TK_API double tk_env_texel_solid_angle(tk_env_layout l, int face, int32_t n, int32_t i, int32_t j);

/* The 9 coefficients of an environment (any layout, any format; borrowed).
 * Rows are summed in a fixed order: the same bytes on any thread count. */
TK_API tk_status tk_env_sh_project(const tk_ctx *ctx, const tk_env *env, tk_env_sh *out);

/* The irradiance the coefficients give in direction dir (any length). */
TK_API void tk_env_sh_irradiance(const tk_env_sh *sh, const double dir[3], double out[3]);

/* The coefficients as a JSON text, NUL-terminated, into buf (size bytes):
 *   {"basis": "...", "order": [...], "irradiance_scale": [pi, 2pi/3, pi/4],
 *    "coefficients": [[r, g, b], ... 9 rows]}
 * *length (may be NULL) gets the text's length without the NUL; when size
 * is too small, TK_ERR_TOO_LARGE and *length says what was needed. */
TK_API tk_status tk_env_sh_json(const tk_env_sh *sh, char *buf, size_t size, size_t *length);

typedef enum tk_env_irradiance_method {
  TK_ENV_IRRADIANCE_SH = 0,   /* from the 9 coefficients (fast; default) */
  TK_ENV_IRRADIANCE_EXACT = 1 /* brute force, the reference: every source
                                 texel's L omega summed into the texel of a
                                 cube of opts.source_size it falls in, then
                                 each output texel's cosine-weighted sum
                                 over those (slow: 36 n^2 s^2 products) */
} tk_env_irradiance_method;

typedef struct tk_env_irradiance_opts {
  uint32_t size;                   /* sizeof, set by _init; 0 fine */
  int32_t face_size;               /* the output's face size; 0: 32 */
  tk_env_irradiance_method method; /* above */
  int32_t source_size;             /* EXACT: the source's face size; 0: 32 */
  int radiance;                    /* 1: E / pi, the radiance a white
                                      Lambertian surface sends back (a
                                      constant L gives L): what engines'
                                      irradiance maps hold (cmgen's
                                      --ibl-irradiance, Unreal's, the
                                      LearnOpenGL shaders multiply it by the
                                      albedo alone); 0: E (pi L) */
} tk_env_irradiance_opts;

static inline void tk_env_irradiance_opts_init(tk_env_irradiance_opts *opts) { tk_opts_init(opts, sizeof *opts); }

/* The diffuse irradiance E of src (any layout; borrowed), the cosine-
 * weighted integral of its radiance over each direction's hemisphere (a
 * constant L gives pi L), or E / pi with opts.radiance, as six GL faces
 * (out->layout FACES), float32 RGB, allocated: free with tk_env_free. */
TK_API tk_status tk_env_irradiance(const tk_ctx *ctx, const tk_env *src, const tk_env_irradiance_opts *opts,
                                   tk_env *out);

/* GLOSSY PREFILTERING
 *   Level k of the output (face size max(1, n >> k)) holds, for each texel's
 *   direction R, the source seen through a lobe around R:
 *   GGX   the split-sum prefilter (normal = view = reflection = R): half
 *         vectors drawn from GGX's distribution of alpha = roughness^2, the
 *         light directions L weighted by N.L, those below the horizon left
 *         out; roughness per level opts.roughness[k], by default
 *         k / (levels - 1).
 *   PHONG the normalised lobe (n + 1) / (2 pi) (R.L)^n of the classic Phong
 *         model, exponent per level opts.exponent[k]; by default the
 *         exponent whose lobe has GGX's width at the level's roughness,
 *         n = 1 / (2 alpha^2) - 1/2 (infinite at roughness 0).
 *   Roughness 0 or an infinite exponent is the source itself, filtered to
 *   the level's texel size. The lobes are importance-sampled with a fixed
 *   Hammersley set rotated around R (opts.samples a texel for roughness
 *   0.5 and more, 4 r^2 opts.samples for narrower lobes, at least 8; with the
 *   directions R spread over the texel by the set's bases 3 and 5 and
 *   weighted by solid angle, so that a texel holds the mean over its area
 *   and coarse levels keep the energy), each sample
 *   read from the source's mip chain at the level whose texels cover the
 *   sample's share of the lobe (Krivanek and Colbert's filtered importance
 *   sampling: lod = log2(sqrt(omega_sample / omega_texel)) + 1, at least the
 *   output texel's own), so a small bright sun gives a smooth lobe, not
 *   fireflies. The source is sampled through the seamless cube: face edges
 *   stay continuous at every level. Every texel is computed alone: the same
 *   bytes on any thread count. */
typedef enum tk_env_lobe {
  TK_ENV_LOBE_GGX = 0,
  TK_ENV_LOBE_PHONG = 1
} tk_env_lobe;
#define TK_ENV_LOBE_COUNT 2

typedef struct tk_env_prefilter_opts {
  uint32_t size;          /* sizeof, set by _init; 0 fine */
  int32_t face_size;      /* level 0's face size; 0: the source's
                             (tk_env_default_size to FACES) */
  int32_t levels;         /* levels; 0: down to 1 x 1 */
  tk_env_lobe lobe;       /* GGX (default) or PHONG */
  const float *roughness; /* levels values in [0, 1]; NULL: k / (levels - 1) */
  const float *exponent;  /* PHONG: levels values >= 0 (INFINITY: a mirror);
                             NULL: from the roughness, above */
  int32_t samples;        /* samples a texel (roughness >= 0.5); 0: 256 */
  int32_t source_size;    /* the face size the source is resampled to
                             before its mip chain; 0: the source's */
} tk_env_prefilter_opts;

static inline void tk_env_prefilter_opts_init(tk_env_prefilter_opts *opts) { tk_opts_init(opts, sizeof *opts); }
/* "ggx", "phong", and back. */
TK_API const char *tk_env_lobe_name(tk_env_lobe l);
TK_API tk_status tk_env_lobe_parse(const char *name, tk_env_lobe *out);

/* The prefiltered levels of src (any layout; borrowed) as six chains
 * out[0..5], one per GL face (+X -X +Y -Y +Z -Z, FACES orientation), each
 * level float32 RGB (grey replicated, a fourth channel dropped):
 * out[f].levels[k]. The source's mip chain is solid-angle weighted (each
 * texel's colour times its solid angle, and the solid angle, box-filtered;
 * a sample is their ratio), so coarse levels are the solid-angle means of
 * their texels. Measured (test_env_prefilter): the solid-angle mean kept
 * within 0.4% at every level but the one of 4^2 faces (2%, the seamless
 * filter's stand-in texels there); 256^2 faces, every level, GGX, 256
 * samples: 0.8-1.2 s of one core (a loaded machine). Allocated: free each chain with tk_mip_chain_free (mip.h).
 * Progress is reported between levels. */
struct tk_mip_chain;
TK_API tk_status tk_env_prefilter(const tk_ctx *ctx, const tk_env *src, const tk_env_prefilter_opts *opts,
                                  struct tk_mip_chain *out);

#ifdef __cplusplus
}
#endif
#endif
