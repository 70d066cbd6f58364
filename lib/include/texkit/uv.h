/* texkit/uv.h - u-v coordinates: OpenGL's texgen planes, the box, cylinder
 * and sphere projections, and atlases (charts cut, flattened and packed).
 *
 * COORDINATES
 *   u to the right, v up (mesh.h). Every projection writes the mesh's
 *   corner_uv (one u-v per corner), so a seam costs nothing: the corners of
 *   the faces on either side of it get their own coordinates.
 *
 * PROJECTIONS
 *   OBJECT_LINEAR  GL's texgen OBJECT_LINEAR: u = s_plane . (x, y, z, 1),
 *                  v = t_plane . (x, y, z, 1); zero planes mean GL's
 *                  defaults, s = (1, 0, 0, 0) and t = (0, 1, 0, 0).
 *   EYE_LINEAR     GL's EYE_LINEAR: the planes are given in eye space and the
 *                  positions taken there, p_eye = eye_from_object * p (a 4x4
 *                  matrix, rows first; zero: the identity); GL's rule, u =
 *                  (s_plane * M^-1) . p_eye for the M current when the plane
 *                  was given, is the same with M = identity, as here.
 *   BOX            each face by the dominant axis of its normal, onto the
 *                  plane of the other two, unmirrored as seen from outside
 *                  (+X: u = -z, v = y; -X: u = z; +Y: u = x, v = -z; -Y:
 *                  u = x, v = z; +Z: u = x, v = y; -Z: u = -x), in units of
 *                  the bounding box's largest side from its low corner.
 *   CYLINDER       around the axis (opts.axis: Y, X or Z) through the bounds'
 *                  centre: u = atan2(x, z) / 2 pi + 0.5 for the Y axis (the
 *                  lat-long's longitude: 0.5 toward +Z, 0.75 toward +X; for X
 *                  atan2(z, y), for Z atan2(y, x)), v the height along the
 *                  axis over the bounds.
 *   SPHERE         u as the cylinder, v = latitude / pi + 0.5 around the
 *                  bounds' centre.
 *   Then u = u * scale[0] + offset[0] and v likewise (scale 0: 1).
 *   Cylinder and sphere wrap: a face across the seam gets coordinates
 *   continuous across it (each face's lowest u in [0, 1), the others
 *   up to half a turn above it, or more for a face around a pole), so no face is
 *   smeared across the texture; corners on the axis take their face's angle.
 */
#ifndef TEXKIT_UV_H
#define TEXKIT_UV_H

#include "image.h"
#include "mesh.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum tk_uv_projection {
  TK_UV_OBJECT_LINEAR = 0,
  TK_UV_EYE_LINEAR = 1,
  TK_UV_BOX = 2,
  TK_UV_CYLINDER = 3,
  TK_UV_SPHERE = 4
} tk_uv_projection;
#define TK_UV_PROJECTION_COUNT 5

/* "object-linear" (also "planar"), "eye-linear", "box", "cylinder",
 * "sphere"; and the inverse. */
TK_API const char *tk_uv_projection_name(tk_uv_projection p);
TK_API tk_status tk_uv_projection_parse(const char *name, tk_uv_projection *out);

typedef enum tk_uv_axis { TK_UV_AXIS_Y = 0, TK_UV_AXIS_X = 1, TK_UV_AXIS_Z = 2 } tk_uv_axis;

typedef struct tk_uv_project_opts {
  uint32_t size;                 /* sizeof, set by _init; 0 is fine */
  tk_uv_projection projection;
  double s_plane[4], t_plane[4]; /* the linear projections' planes */
  double eye_from_object[16];    /* EYE_LINEAR: rows first; zero: identity */
  tk_uv_axis axis;               /* CYLINDER, SPHERE: Y (default), X, Z */
  double scale[2], offset[2];    /* applied last; scale 0: 1 */
} tk_uv_project_opts;

static inline void tk_uv_project_opts_init(tk_uv_project_opts *opts) { tk_opts_init(opts, sizeof *opts); }

/* Replaces the mesh's corner_uv (allocated if there was none) with the
 * projection's; everything else is kept. Refuses NaN or infinite
 * positions. */
TK_API tk_status tk_uv_project(const tk_ctx *ctx, tk_mesh *mesh, const tk_uv_project_opts *opts);

/* ---- atlases ------------------------------------------------------------
 *
 * tk_uv_atlas cuts the mesh into charts, flattens each and packs them into
 * one square texture (or several, max_atlases):
 *   CHARTS   grown face by face from seeds (the lowest free face first),
 *            the face closest in normal to the chart's mean taken next;
 *            growth stops at feature edges (boundaries, non-manifold edges,
 *            dihedral angle over feature_angle), at existing u-v seams when
 *            keep_seams is set, and at faces whose normal is over
 *            cone_angle from the chart's mean normal. Then three rounds
 *            smooth the borders: a face with two edges on one other chart
 *            joins it (when within its cone); charts are cut into their
 *            connected parts.
 *   FLATTEN  least-squares conformal maps (Levy et al. 2002) with two
 *            pinned vertices, solved per chart by Jacobi-preconditioned
 *            conjugate gradients started from the projection onto the
 *            chart's mean plane; a chart that comes out with a flipped
 *            triangle or an L2 stretch over max_stretch is cut in two across
 *            its longest axis and each part flattened again.
 *   PACK     every chart scaled to its surface area, turned to its smallest
 *            bounding rectangle, then dropped (largest first, in the quarter
 *            turn and at the x where its top comes lowest) onto a skyline of
 *            texel columns, its lowest texel in each column padding texels
 *            above what is there; the scale is the largest that fits
 *            resolution x resolution (or texel_density, the atlas then as
 *            large as it needs). Then, at that scale and up by 4%, 2%,
 *            1%, 0.5%, 0.25% steps while it fits, a raster packer: each chart's texels
 *            (widened by the padding) at the lowest row, then column, where
 *            they meet only free texels, holes inside other charts
 *            included; the largest scale it fits wins.
 * Faces of zero area ride along in their chart without weight; faces naming
 * a vertex twice are charts of their own. Corners of one vertex in one chart
 * share their u-v: the mesh is split only at seams. Deterministic: the same
 * bytes on every run and thread count. */
typedef struct tk_uv_atlas_opts {
  uint32_t size;          /* sizeof, set by _init; 0 is fine */
  double feature_angle;   /* degrees, 0..180: edges sharper cut charts; 0: 60 */
  double cone_angle;      /* degrees, 0..90: a face's normal from its chart's
                           * mean at most this; 0: 60 */
  int keep_seams;         /* 1: the mesh's own u-v seams also cut charts */
  int32_t resolution;     /* texels a side; 0: 1024 */
  int32_t padding;        /* texels between charts; 0: 2; negative: none */
  double texel_density;   /* texels per unit of length; 0: the largest that
                           * fits resolution (the atlas grows to fit otherwise) */
  double max_stretch;     /* a chart's L2 stretch over this is split; 0: 1.02 */
  int32_t max_atlases;    /* with texel_density: 0, one atlas that grows to fit;
                           * N (1..100), atlases of resolution a side, up to N,
                           * filled in turn: atlas k is UDIM tile 1001 + k
                           * (u-v in [k % 10, + 1] x [k / 10, + 1]) */
} tk_uv_atlas_opts;

static inline void tk_uv_atlas_opts_init(tk_uv_atlas_opts *opts) { tk_opts_init(opts, sizeof *opts); }

typedef struct tk_uv_atlas_info {
  int32_t charts;         /* after splitting */
  int32_t width, height;  /* the atlas in texels (equal: square) */
  double texel_density;   /* texels per unit of length used */
  int32_t splits;         /* charts cut again after flattening */
  int32_t atlases;        /* atlases (UDIM tiles) used: 1 unless max_atlases */
} tk_uv_atlas_info;

/* Triangulates the mesh (tk_mesh_triangulate) when it has polygons, then
 * replaces its corner_uv (allocated if there was none) with an atlas in
 * [0, 1] (several: each in its UDIM tile, max_atlases); positions, normals and materials are kept. info may be NULL.
 * Refuses NaN or infinite positions and bad options, naming them. */
TK_API tk_status tk_uv_atlas(const tk_ctx *ctx, tk_mesh *mesh, const tk_uv_atlas_opts *opts,
                             tk_uv_atlas_info *info);

/* ---- metrics ------------------------------------------------------------
 *
 * Of any mesh with u-v (an atlas or not), measured the same way for every
 * generator: charts are the groups of faces joined by edges whose two
 * corners' u-v agree on both sides; utilization is the share of
 * resolution^2 texels (centres in [0,1]^2) whose centre some triangle
 * covers; overlaps the texels covered by two charts or more; flips the
 * triangles of non-zero area whose u-v turns clockwise; stretch as Sander
 * et al. (2001), scaled so that u-v area equals surface area: L2 the
 * root-mean-square over the surface, max the largest singular value's
 * worst. Polygons are measured as fans. */
typedef struct tk_uv_metrics {
  int32_t charts;
  double utilization;     /* 0..1 */
  int64_t overlaps;       /* texels */
  int32_t flips;          /* triangles */
  double l2_stretch, max_stretch; /* 1 = none */
  int32_t outside;        /* corners with u or v outside [0, 1] */
} tk_uv_metrics;

/* Measures the mesh's corner_uv at resolution x resolution texels (0:
 * 2048). Borrows mesh. */
TK_API tk_status tk_uv_measure(const tk_ctx *ctx, const tk_mesh *mesh, int32_t resolution,
                               tk_uv_metrics *out);

/* ---- layout picture ------------------------------------------------------
 *
 * The u-v square drawn as a size x size RGB 8-bit image (sRGB; v up, so the
 * image's top row is v = 1): the background dark, each triangle's texels
 * (centres inside it) grey, or with fill_stretch coloured by its Sander L2
 * stretch relative to the mesh's (green 1, yellow 1.5, red 2 or more), the
 * chart outlines (u-v seams and boundaries) white, and texels covered by two
 * charts magenta. Borrows mesh; *out is allocated (tk_image_free). */
TK_API tk_status tk_uv_layout(const tk_ctx *ctx, const tk_mesh *mesh, int32_t size, int fill_stretch,
                              tk_image *out);

#ifdef __cplusplus
}
#endif
#endif
