#pragma once
// Reading and writing surfaces: triangle meshes (OFF, PLY ascii and binary, OBJ) and oriented point
// clouds (PLY, XYZ, PWN: `x y z [nx ny nz]` per line). Small hand-written readers (one tokenizer,
// one PLY header parser shared by meshes and point sets) rather than CGAL's: their messages name
// the file, the line or element and the fix, every count is checked against the bytes actually
// present before anything is allocated, and they can be fuzzed on their own (tests/fuzz/).
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "bbn/core/surface.hpp"

namespace bbn::io {

enum class GeometryKind { Mesh, PointCloud };

/// What a geometry file held: a mesh (faces present) or a point cloud (vertices only, with or
/// without normals). A PLY or OFF file with vertices and no faces is a point cloud.
struct Geometry {
  GeometryKind kind = GeometryKind::Mesh;
  TriangleMesh mesh;  ///< kind == Mesh: polygons fan-triangulated
  PointCloud cloud;   ///< kind == PointCloud
  /// Degenerate triangles removed (a repeated index, or exactly zero area), counted after fan
  /// triangulation: a documented repair, not an error.
  std::size_t dropped = 0;
  std::size_t polygons = 0;  ///< faces with more than 3 corners, fan-triangulated
};

struct GeometryLimits {
  std::size_t max_vertices = std::size_t(1) << 28;
  std::size_t max_faces = std::size_t(1) << 28;
};

/// Parses a geometry file's bytes; the format comes from `name`'s extension (.off .ply .obj .xyz
/// .pwn; case-insensitive), PLY and OFF are also recognised by their magic (which wins). Throws
/// InputError naming `name` (and the line, vertex or face) on anything malformed: a count the
/// bytes cannot hold ("declares 1000 vertices but the data ends after 12"), an index out of
/// range, a NaN or infinite coordinate or normal, a zero normal, an empty file, no vertices, a
/// face with fewer than 3 corners, a mesh whose every face is degenerate, a count over `limits`,
/// an unknown extension. Given normals are normalised (one already unit length to 1e-14 is kept
/// as it is, so that what the writers below write reads back bit for bit); a mesh's vertex
/// normals are not kept. Non-manifold faces are kept: sampling needs no manifold.
Geometry parse_geometry(std::string_view bytes, const std::string& name,
                        const GeometryLimits& limits = {});

/// A geometry held in memory (n vertices, row-major x y z; `normals` n × 3 or null; `triangles`
/// faces × 3 vertex indices, or null for a point cloud) through the checks and the repair a
/// file's reader applies: finite coordinates, normals normalised (a zero one refused), indices in
/// range, degenerate triangles dropped and counted, a mesh whose every face is degenerate refused.
/// `name` names the geometry in messages. A mesh's normals are not kept (as for files).
Geometry make_geometry(const double* positions, std::size_t n, const double* normals,
                       const std::uint32_t* triangles, std::size_t faces, const std::string& name,
                       const GeometryLimits& limits = {});

/// Reads and parses a file (io::read_input + parse_geometry).
Geometry read_geometry(const std::string& path, const GeometryLimits& limits = {});

/// Extensions read_geometry accepts, for messages: ".off, .ply, .obj, .xyz, .pwn".
const char* geometry_extensions();

/// Oriented points as PLY (`x y z nx ny nz` as doubles; binary little-endian unless ascii) or CSV
/// (header `x,y,z,nx,ny,nz`). Text holds the shortest digits that read back to the same double
/// (at most 17 significant). normals may be null (positions only: `x y z`, header `x,y,z`).
std::string points_ply(const double* positions, const double* normals, std::size_t n,
                       bool ascii = false);
std::string points_csv(const double* positions, const double* normals, std::size_t n);

/// A triangle mesh as OFF or PLY (binary little-endian unless ascii; doubles, faces as
/// `list uchar int vertex_indices`).
std::string mesh_off(const TriangleMesh& mesh);
std::string mesh_ply(const TriangleMesh& mesh, bool ascii = false);

}  // namespace bbn::io
