#pragma once
// Surfaces as plain data: a triangle mesh and an oriented point cloud, positions in R³ (and unit
// normals), structure of arrays. No file formats and no geometry library here: io/geometry reads
// and writes them, domain/surface_domain samples them, apps/surface_eval reconstructs and
// compares them.
#include <cstddef>
#include <cstdint>
#include <vector>

namespace bbn {

struct TriangleMesh {
  std::vector<double> positions;         ///< vertex_count() × 3, row-major
  std::vector<std::uint32_t> triangles;  ///< triangle_count() × 3 vertex indices, counter-clockwise

  std::size_t vertex_count() const { return positions.size() / 3; }
  std::size_t triangle_count() const { return triangles.size() / 3; }
  bool empty() const { return triangles.empty(); }
  const double* vertex(std::size_t i) const { return &positions[3 * i]; }
  /// Σ of the triangles' areas.
  double area() const;
};

struct PointCloud {
  std::vector<double> positions;  ///< size() × 3
  std::vector<double> normals;    ///< size() × 3 unit normals, or empty when the input had none

  std::size_t size() const { return positions.size() / 3; }
  bool empty() const { return positions.empty(); }
  bool has_normals() const { return !normals.empty(); }
};

/// A similarity that maps a surface to total area 1 and back: q = (p − origin)·scale.
struct SurfaceFrame {
  double origin[3] = {0, 0, 0};
  double scale = 1;
  void to_unit(double* p) const {
    for (int k = 0; k < 3; ++k) p[k] = (p[k] - origin[k]) * scale;
  }
  void from_unit(double* p) const {
    for (int k = 0; k < 3; ++k) p[k] = p[k] / scale + origin[k];
  }
};

}  // namespace bbn
