// OFF, PLY and STL files through OpenMesh, and OpenMesh's half-edge
// adjacency as the tests' reference for lib/mesh/halfedge.c. C++ stays in
// this file; every entry point catches every exception.
#include "mesh_internal.h"
#include "offply.h"
#include "openmesh_bridge.h"
#include "texkit/io.h"

#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/PolyMesh_ArrayKernelT.hh>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace {

using Mesh = OpenMesh::PolyMesh_ArrayKernelT<>;

// OpenMesh reports to its own streams; texkit reports through ctx->log.
void quiet_openmesh() {
  static bool done = [] {
    omerr().disable();
    omlog().disable();
    omout().disable();
    return true;
  }();
  (void)done;
}

// Refuses a bad header (OFF and PLY: a bad file, checked whole), or one
// that claims more elements than the file can hold, before OpenMesh
// reserves memory for them.
tk_status precheck(const tk_ctx *ctx, const char *path, long long *declared_vertices,
                   long long *declared_faces, bool *ascii_off) {
  *declared_vertices = *declared_faces = -1;
  *ascii_off = false;
  std::ifstream in(path, std::ios::binary);
  in.seekg(0, std::ios::end);
  long long size = (long long)in.tellg();
  in.seekg(0);
  if (size <= 0) return tk__fail(ctx, TK_ERR_BAD_FILE, "%s: empty file", path);
  char ext[8];
  tk__extension(path, ext, sizeof ext);
  long long nv = 0, nf = 0;
  std::string line;
  if (!std::strcmp(ext, "off") || !std::strcmp(ext, "ply")) {
    // the whole file checked by our own code (offply.c) first
    char *data;
    size_t n;
    tk_status st = tk__read_file(ctx, path, &data, &n);
    if (st) return st;
    tk__mesh_counts counts;
    st = !std::strcmp(ext, "off") ? tk__off_check(ctx, path, data, n, &counts)
                                  : tk__ply_check(ctx, path, data, n, &counts);
    tk_free(ctx, data);
    if (st) return st;
    nv = counts.vertices;
    nf = counts.faces;
    *ascii_off = !std::strcmp(ext, "off") && !counts.binary;  } else if (!std::strcmp(ext, "stl")) {
    char head[84] = {0};
    in.read(head, 84);
    bool ascii = std::strncmp(head, "solid", 5) == 0;
    if (!ascii || size >= 84) {
      uint32_t n;
      std::memcpy(&n, head + 80, 4);
      if (!ascii && 84 + 50ll * n > size)
        return tk__fail(ctx, TK_ERR_BAD_FILE, "%s: binary STL claims %u triangles in %lld bytes",
                        path, n, size);
      nf = ascii ? size / 64 : n;
    }
  }
  if (std::strcmp(ext, "stl")) *declared_vertices = nv, *declared_faces = nf;
  const tk_ctx *c = tk__ctx(ctx);
  if ((unsigned long long)(nv * 24 + nf * 64) > tk__max_bytes(c) || nv > INT32_MAX || nf > INT32_MAX)
    return tk__fail(ctx, TK_ERR_TOO_LARGE, "%s: %lld vertices and %lld faces are over the limits",
                    path, nv, nf);
  return TK_OK;
}

template <class T> T *alloc_n(const tk_ctx *ctx, size_t n) {
  return static_cast<T *>(tk_alloc(ctx, sizeof(T) * (n ? n : 1)));
}

tk_status to_tk_mesh(const tk_ctx *ctx, const char *path, Mesh &mesh, OpenMesh::IO::Options opt,
                     bool halfedge_uv, tk_mesh *out);

tk_status read_impl(const tk_ctx *ctx, const char *path, tk_mesh *out) {
  quiet_openmesh();
  long long declared, declared_faces;
  bool ascii_off;
  tk_status st = precheck(ctx, path, &declared, &declared_faces, &ascii_off);
  if (st) return st;
  Mesh mesh;
  mesh.request_vertex_normals();
  mesh.request_vertex_texcoords2D();
  OpenMesh::IO::Options opt = OpenMesh::IO::Options::VertexNormal | OpenMesh::IO::Options::VertexTexCoord;
  bool ok;
  if (ascii_off) {
    // OpenMesh's OFF reader stops at '#' comments (legal in OFF); give it
    // the text without them
    std::ifstream in(path, std::ios::binary);
    std::string text, line;
    while (std::getline(in, line)) {
      size_t hash = line.find('#');
      if (hash != std::string::npos) line.erase(hash);
      if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
      text += line;
      text += '\n';
    }
    std::istringstream ss(text);
    ok = OpenMesh::IO::read_mesh(mesh, ss, "OFF", opt);
  } else {
    ok = OpenMesh::IO::read_mesh(mesh, path, opt);
  }
  if (!ok)
    return tk__fail(ctx, TK_ERR_BAD_FILE, "%s: OpenMesh cannot read it (corrupt or truncated?)", path);
  if (declared >= 0 && (long long)mesh.n_vertices() != declared)
    return tk__fail(ctx, TK_ERR_BAD_FILE, "%s: the header declares %lld vertices but %zu were read",
                    path, declared, mesh.n_vertices());
  // the indices were checked: what OpenMesh leaves out is degenerate
  if (declared_faces >= 0 && (long long)mesh.n_faces() < declared_faces)
    tk_log(ctx, TK_LOG_WARNING, "%s: %lld of %lld faces left out by OpenMesh (a vertex named twice)",
           path, declared_faces - (long long)mesh.n_faces(), declared_faces);
  return to_tk_mesh(ctx, path, mesh, opt, false, out);
}

// OpenMesh's mesh as a tk_mesh: normals per vertex when read; u-v per
// vertex, or per corner (the halfedges') when halfedge_uv.
tk_status to_tk_mesh(const tk_ctx *ctx, const char *path, Mesh &mesh, OpenMesh::IO::Options opt,
                     bool halfedge_uv, tk_mesh *out) {
  size_t nv = mesh.n_vertices(), nf = mesh.n_faces(), nc = 0;
  for (auto f : mesh.faces()) nc += mesh.valence(f);
  if (nv > INT32_MAX || nf > INT32_MAX || nc > INT32_MAX)
    return tk__fail(ctx, TK_ERR_TOO_LARGE, "%s: too many elements", path);
  std::memset(out, 0, sizeof *out);
  out->num_vertices = (int32_t)nv;
  out->num_faces = (int32_t)nf;
  out->num_corners = (int32_t)nc;
  out->num_polygons = (int32_t)nf;
  out->positions = alloc_n<float>(ctx, 3 * nv);
  out->face_start = alloc_n<int32_t>(ctx, nf + 1);
  out->face_polygon = alloc_n<int32_t>(ctx, nf);
  out->corner_vertex = alloc_n<int32_t>(ctx, nc);
  bool normals = opt.check(OpenMesh::IO::Options::VertexNormal);
  bool uvs = opt.check(halfedge_uv ? OpenMesh::IO::Options::FaceTexCoord : OpenMesh::IO::Options::VertexTexCoord);
  if (normals) out->corner_normal = alloc_n<float>(ctx, 3 * nc);
  if (uvs) out->corner_uv = alloc_n<float>(ctx, 2 * nc);
  if (!out->positions || !out->face_start || !out->face_polygon || !out->corner_vertex ||
      (normals && !out->corner_normal) || (uvs && !out->corner_uv)) {
    tk_mesh_free(ctx, out);
    return TK_ERR_NO_MEMORY;
  }
  for (auto v : mesh.vertices()) {
    const auto &p = mesh.point(v);
    for (int k = 0; k < 3; k++) out->positions[3 * v.idx() + k] = p[k];
  }
  int32_t c = 0;
  for (auto f : mesh.faces()) {
    out->face_start[f.idx()] = c;
    out->face_polygon[f.idx()] = f.idx();
    for (auto h : mesh.fh_range(f)) { // the corner at each halfedge's end
      const auto v = mesh.to_vertex_handle(h);
      out->corner_vertex[c] = v.idx();
      if (normals) {
        const auto &n = mesh.normal(v);
        for (int k = 0; k < 3; k++) out->corner_normal[3 * c + k] = n[k];
      }
      if (uvs) {
        const auto &t = halfedge_uv ? mesh.texcoord2D(h) : mesh.texcoord2D(v);
        out->corner_uv[2 * c] = t[0];
        out->corner_uv[2 * c + 1] = t[1];
      }
      c++;
    }
  }
  out->face_start[nf] = c;
  return TK_OK;
}

// The tests' independent OBJ reader (tk__openmesh_read_obj).
tk_status read_obj_impl(const tk_ctx *ctx, const char *path, tk_mesh *out) {
  quiet_openmesh();
  Mesh mesh;
  mesh.request_halfedge_texcoords2D();
  OpenMesh::IO::Options opt = OpenMesh::IO::Options::FaceTexCoord;
  if (!OpenMesh::IO::read_mesh(mesh, path, opt))
    return tk__fail(ctx, TK_ERR_BAD_FILE, "%s: OpenMesh cannot read it", path);
  return to_tk_mesh(ctx, path, mesh, opt, true, out);
}

// The reference adjacency of the tests (tk__openmesh_adjacency).
tk_status adjacency_impl(const tk_ctx *ctx, const tk_mesh *m, double feature_angle,
                         tk_adjacency *out, int32_t *valence, int32_t *detached_faces) {
  quiet_openmesh();
  tk_status st = tk_mesh_validate(ctx, m);
  if (st) return st;
  Mesh mesh;
  std::vector<Mesh::VertexHandle> vh(m->num_vertices);
  for (int32_t v = 0; v < m->num_vertices; v++)
    vh[v] = mesh.add_vertex(Mesh::Point(m->positions[3 * v], m->positions[3 * v + 1], m->positions[3 * v + 2]));
  std::vector<Mesh::FaceHandle> fh(m->num_faces);
  std::vector<int32_t> om_to_face;
  std::vector<char> detached(m->num_faces, 0);
  std::vector<Mesh::VertexHandle> corners;
  int32_t degenerate = 0;
  for (int32_t f = 0; f < m->num_faces; f++) {
    corners.clear();
    for (int32_t c = m->face_start[f]; c < m->face_start[f + 1]; c++) corners.push_back(vh[m->corner_vertex[c]]);
    std::vector<Mesh::VertexHandle> sorted(corners);
    std::sort(sorted.begin(), sorted.end());
    if (std::adjacent_find(sorted.begin(), sorted.end()) != sorted.end()) { // a vertex repeated:
      degenerate++; // OpenMesh's add_face asserts on it; the face is left out
      continue;
    }
    fh[f] = mesh.add_face(corners);
    if (!fh[f].is_valid()) { // complex edge or vertex: attach on its own
      for (auto &v : corners) {
        const Mesh::Point p = mesh.point(v); // a copy: add_vertex may reallocate the points
        v = mesh.add_vertex(p);
      }
      fh[f] = mesh.add_face(corners);
      detached[f] = 1;
    }
    if (fh[f].is_valid()) {
      if ((size_t)fh[f].idx() >= om_to_face.size()) om_to_face.resize(fh[f].idx() + 1, -1);
      om_to_face[fh[f].idx()] = f;
    }
  }
  std::memset(out, 0, sizeof *out);
  out->num_corners = m->num_corners;
  out->edge_face = alloc_n<int32_t>(ctx, m->num_corners);
  out->edge_feature = alloc_n<uint8_t>(ctx, m->num_corners);
  if (!out->edge_face || !out->edge_feature) {
    tk_adjacency_free(ctx, out);
    return TK_ERR_NO_MEMORY;
  }
  const double cos_limit = std::cos(feature_angle * M_PI / 180.0);
  std::vector<double> normals(3 * (size_t)m->num_faces);
  for (int32_t f = 0; f < m->num_faces; f++) {
    double *n = &normals[3 * f];
    tk__face_normal(m, f, n);
    double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    if (len > 0)
      for (int k = 0; k < 3; k++) n[k] /= len;
  }
  for (int32_t f = 0; f < m->num_faces; f++) {
    int32_t a = m->face_start[f], b = m->face_start[f + 1];
    // the face's halfedges in corner order: start at the one leaving corner a
    Mesh::HalfedgeHandle h;
    if (fh[f].is_valid()) {
      h = mesh.halfedge_handle(fh[f]);
      Mesh::VertexHandle first = detached[f] ? Mesh::VertexHandle() : vh[m->corner_vertex[a]];
      if (first.is_valid())
        for (int32_t k = 0; k < b - a && mesh.from_vertex_handle(h) != first; k++) h = mesh.next_halfedge_handle(h);
    }
    for (int32_t c = a; c < b; c++) {
      int32_t g = -1;
      if (!fh[f].is_valid()) { // degenerate: no edges of its own
        out->edge_face[c] = -1;
        out->edge_feature[c] = 1;
        continue;
      }
      bool nonmanifold = detached[f];
      if (!nonmanifold) {
        Mesh::FaceHandle o = mesh.opposite_face_handle(h);
        if (o.is_valid() && (size_t)o.idx() < om_to_face.size()) g = om_to_face[o.idx()];
        h = mesh.next_halfedge_handle(h);
      }
      out->edge_face[c] = g;
      bool feature = g < 0;
      if (g >= 0) {
        const double *n1 = &normals[3 * f], *n2 = &normals[3 * g];
        feature = n1[0] * n2[0] + n1[1] * n2[1] + n1[2] * n2[2] < cos_limit;
      }
      out->edge_feature[c] = feature;
      if (g < 0 || f < g) { // count each shared edge once
        out->num_edges++;
        if (feature) out->num_feature_edges++;
        if (nonmanifold) out->num_nonmanifold_edges++;
        else if (g < 0) out->num_boundary_edges++;
      }
    }
  }
  out->num_degenerate_faces = degenerate;
  *detached_faces = 0;
  for (char d : detached) *detached_faces += d;
  if (valence)
    for (int32_t v = 0; v < m->num_vertices; v++) valence[v] = (int32_t)mesh.valence(vh[v]);
  return TK_OK;
}

// The reference vertex normals of the tests: OpenMesh's sector-weighted
// calc_vertex_normal_correct (cross products of the edges at each corner).
tk_status vertex_normals_impl(const tk_ctx *ctx, const tk_mesh *m, float *out) {
  tk_status st = tk_mesh_validate(ctx, m);
  if (st) return st;
  Mesh mesh;
  std::vector<Mesh::VertexHandle> vh(m->num_vertices), corners;
  for (int32_t v = 0; v < m->num_vertices; v++)
    vh[v] = mesh.add_vertex(Mesh::Point(m->positions[3 * v], m->positions[3 * v + 1], m->positions[3 * v + 2]));
  for (int32_t f = 0; f < m->num_faces; f++) {
    corners.clear();
    for (int32_t c = m->face_start[f]; c < m->face_start[f + 1]; c++) corners.push_back(vh[m->corner_vertex[c]]);
    if (!mesh.add_face(corners).is_valid())
      return tk__fail(ctx, TK_ERR_UNSUPPORTED, "normals: OpenMesh refuses face %d", f);
  }
  for (int32_t v = 0; v < m->num_vertices; v++) {
    Mesh::Normal n;
    mesh.calc_vertex_normal_correct(vh[v], n);
    for (int k = 0; k < 3; k++) out[3 * v + k] = n[k];
  }
  return TK_OK;
}

template <class F> tk_status guarded(const tk_ctx *ctx, const char *what, F &&f) {
  try {
    return f();
  } catch (const std::bad_alloc &) {
    return tk__fail(ctx, TK_ERR_NO_MEMORY, "%s: out of memory", what);
  } catch (const std::exception &e) {
    return tk__fail(ctx, TK_ERR_INTERNAL, "%s: %s", what, e.what());
  } catch (...) {
    return tk__fail(ctx, TK_ERR_INTERNAL, "%s: unexpected error in OpenMesh", what);
  }
}

} // namespace

extern "C" {

int tk_io_has_openmesh(void) { return 1; }

tk_status tk__openmesh_read(const tk_ctx *ctx, const char *path, tk_mesh *out) {
  return guarded(ctx, path, [&] { return read_impl(ctx, path, out); });
}

tk_status tk__openmesh_adjacency(const tk_ctx *ctx, const tk_mesh *mesh, double feature_angle,
                                 tk_adjacency *out, int32_t *valence, int32_t *detached_faces) {
  if (!mesh || !out) return TK_ERR_INVALID_ARG;
  std::memset(out, 0, sizeof *out);
  return guarded(ctx, "adjacency",
                 [&] { return adjacency_impl(ctx, mesh, feature_angle, out, valence, detached_faces); });
}

tk_status tk__openmesh_read_obj(const tk_ctx *ctx, const char *path, tk_mesh *out) {
  if (!path || !out) return TK_ERR_INVALID_ARG;
  std::memset(out, 0, sizeof *out);
  return guarded(ctx, path, [&] { return read_obj_impl(ctx, path, out); });
}

tk_status tk__openmesh_vertex_normals(const tk_ctx *ctx, const tk_mesh *mesh, float *out) {
  if (!mesh || !out) return TK_ERR_INVALID_ARG;
  return guarded(ctx, "normals", [&] { return vertex_normals_impl(ctx, mesh, out); });
}

} // extern "C"
