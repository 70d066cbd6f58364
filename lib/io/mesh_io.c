/* Mesh files: the reader chosen by extension, and the OpenMesh stand-ins. */
#include "mtl.h"
#include "openmesh_bridge.h"
#include "texkit/io.h"

#include <string.h>

void tk_mesh_read_opts_init(tk_mesh_read_opts *opts) {
  if (!opts) return;
  opts->triangulate = 1;
  opts->read_materials = 1;
}

tk_status tk_mesh_read(const tk_ctx *ctx, const char *path, const tk_mesh_read_opts *opts,
                       tk_mesh *out) {
  if (!path || !out) return TK_ERR_INVALID_ARG;
  memset(out, 0, sizeof *out);
  tk_mesh_read_opts defaults;
  tk_mesh_read_opts_init(&defaults);
  if (!opts) opts = &defaults;
  char ext[8];
  tk__extension(path, ext, sizeof ext);
  tk_status st;
  if (!strcmp(ext, "obj")) {
    char *text;
    size_t size;
    if ((st = tk__read_file(ctx, path, &text, &size))) return st;
    if (size == 0) {
      tk_free(ctx, text);
      return tk__fail(ctx, TK_ERR_BAD_FILE, "%s: empty file", path);
    }
    st = tk__obj_parse(ctx, path, text, size, opts->read_materials, out);
    tk_free(ctx, text);
  } else if (!strcmp(ext, "off") || !strcmp(ext, "ply") || !strcmp(ext, "stl")) {
    if ((st = tk__check_readable(ctx, path))) return st;
#if TK_HAVE_OPENMESH
    st = tk__openmesh_read(ctx, path, out);
#else
    return tk__fail(ctx, TK_ERR_NO_BRIDGE, "%s: texkit was built without OpenMesh", path);
#endif
  } else {
    return tk__fail(ctx, TK_ERR_UNSUPPORTED, "%s: unknown mesh format '.%s' (obj, off, ply, stl)",
                    path, ext);
  }
  if (!st && out->num_faces == 0)
    tk_log(ctx, TK_LOG_WARNING, "%s: no faces", path);
  if (!st && opts->triangulate) st = tk_mesh_triangulate(ctx, out, out);
  if (st) tk_mesh_free(ctx, out);
  return st;
}

#if !TK_HAVE_OPENMESH
int tk_io_has_openmesh(void) { return 0; }
tk_status tk_mesh_adjacency(const tk_ctx *ctx, const tk_mesh *mesh, double feature_angle,
                            tk_adjacency *out) {
  (void)mesh, (void)feature_angle;
  if (out) memset(out, 0, sizeof *out);
  return tk__fail(ctx, TK_ERR_NO_BRIDGE, "adjacency: texkit was built without OpenMesh");
}
#endif
