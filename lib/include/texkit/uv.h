/* texkit/uv.h - u-v coordinates computed from positions: OpenGL's texgen
 * planes and the box, cylinder and sphere projections.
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

TK_API void tk_uv_project_opts_init(tk_uv_project_opts *opts);

/* Replaces the mesh's corner_uv (allocated if there was none) with the
 * projection's; everything else is kept. Refuses NaN or infinite
 * positions. */
TK_API tk_status tk_uv_project(const tk_ctx *ctx, tk_mesh *mesh, const tk_uv_project_opts *opts);

#ifdef __cplusplus
}
#endif
#endif
