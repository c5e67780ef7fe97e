// The checks every geometry format shares (see geometry_parse.hpp): limits, finite coordinates,
// unit normals, fan triangulation and the degenerate-face repair.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "bbn/core/error.hpp"
#include "geometry_parse.hpp"

namespace bbn::io::detail {

namespace {
// Triangles store 32-bit indices: whatever the limits say, no more vertices than that.
constexpr std::uint64_t kIndexCeiling = 0xffffffffu;
}  // namespace

GeometryBuilder::GeometryBuilder(const std::string& name, const GeometryLimits& limits,
                                 int first_number)
    : name_(name), limits_(limits), first_(first_number) {
  limits_.max_vertices = std::size_t(std::min<std::uint64_t>(limits_.max_vertices, kIndexCeiling));
}

std::string GeometryBuilder::where(std::size_t line) const {
  return line ? fmt::format("'{}' line {}", name_, line) : fmt::format("'{}'", name_);
}

void GeometryBuilder::check_declared(std::uint64_t vertices, std::uint64_t faces) const {
  if (vertices > limits_.max_vertices)
    throw InputError(fmt::format("'{}' declares {} vertices, over the limit of {}", name_, vertices,
                                 limits_.max_vertices));
  if (faces > limits_.max_faces)
    throw InputError(fmt::format("'{}' declares {} faces, over the limit of {}", name_, faces,
                                 limits_.max_faces));
}

void GeometryBuilder::reserve(std::size_t vertices, bool normals, std::size_t faces) {
  positions_.reserve(3 * vertices);
  if (normals) normals_.reserve(3 * vertices);
  triangles_.reserve(3 * faces);
}

void GeometryBuilder::add_vertex(const double* p, const double* normal, std::size_t line) {
  const std::size_t i = vertex_count();
  if (i >= limits_.max_vertices)
    throw InputError(fmt::format("{} has more than {} vertices, over the limit", where(line),
                                 limits_.max_vertices));
  if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]))
    throw InputError(fmt::format("{}: vertex {} has a non-finite coordinate ({}, {}, {})",
                                 where(line), i + first_, p[0], p[1], p[2]));
  positions_.insert(positions_.end(), p, p + 3);
  if (!normal) return;
  if (!std::isfinite(normal[0]) || !std::isfinite(normal[1]) || !std::isfinite(normal[2]))
    throw InputError(fmt::format("{}: vertex {} has a non-finite normal ({}, {}, {})", where(line),
                                 i + first_, normal[0], normal[1], normal[2]));
  // hypot: no overflow or underflow for huge or tiny components. A normal already unit length
  // to rounding is kept as it is, so that what bbn writes reads back bit for bit.
  const double len = std::hypot(normal[0], normal[1], normal[2]);
  if (len == 0)
    throw InputError(fmt::format(
        "{}: vertex {} has a zero-length normal: give a unit normal, or no normals at all",
        where(line), i + first_));
  if (std::abs(len - 1) <= 1e-14) {
    normals_.insert(normals_.end(), normal, normal + 3);
    return;
  }
  // A normal whose components are all tiny (subnormal: too few significant bits for n / |n| to be
  // unit length to rounding; fuzz_geometry found (1.6e-318, 0, 5.3e-315) normalised to length
  // 1 - 3e-4) is first scaled by a power of two, which is exact, so that its largest is about 1.
  double n[3] = {normal[0], normal[1], normal[2]};
  const double largest = std::max({std::abs(n[0]), std::abs(n[1]), std::abs(n[2])});
  double l = len;
  if (largest < 0x1p-900) {
    const int e = std::ilogb(largest);
    for (double& c : n) c = std::ldexp(c, -e);
    l = std::hypot(n[0], n[1], n[2]);
  }
  for (double c : n) normals_.push_back(c / l);
}

void GeometryBuilder::add_polygon(const std::uint32_t* c, std::size_t k, std::uint64_t face,
                                  std::size_t line) {
  if (k < 3)
    throw InputError(fmt::format("{}: face {} has {} corner{}: a face needs at least 3",
                                 where(line), face + std::uint64_t(first_), k, k == 1 ? "" : "s"));
  if (k > 3) ++polygons_;
  for (std::size_t i = 1; i + 1 < k; ++i) {
    const std::uint32_t a = c[0], b = c[i], d = c[i + 1];
    if (a == b || b == d || a == d) {
      ++dropped_;  // a repeated corner: no area (the repair Geometry::dropped counts)
      continue;
    }
    if (triangles_.size() / 3 >= limits_.max_faces)
      throw InputError(
          fmt::format("{} has more than {} triangles after fan triangulation, over "
                      "the limit",
                      where(line), limits_.max_faces));
    triangles_.insert(triangles_.end(), {a, b, d});
  }
}

Geometry GeometryBuilder::finish(bool has_faces) {
  if (positions_.empty()) throw InputError(fmt::format("'{}' has no vertices", name_));
  Geometry g;
  if (!has_faces) {
    g.kind = GeometryKind::PointCloud;
    g.cloud.positions = std::move(positions_);
    g.cloud.normals = std::move(normals_);
    return g;
  }
  // Zero-area triangles (collinear corners) have no surface to sample and no normal: dropped and
  // counted. Non-manifold edges and vertices are kept: sampling draws darts on each
  // triangle by its (lifted) area and never walks the mesh's connectivity, so it does not need
  // a manifold.
  std::size_t kept = 0;
  double total = 0;
  const std::size_t n = triangles_.size() / 3;
  for (std::size_t t = 0; t < n; ++t) {
    const std::uint32_t* v = &triangles_[3 * t];
    const double* p = &positions_[3 * std::size_t(v[0])];
    const double* q = &positions_[3 * std::size_t(v[1])];
    const double* r = &positions_[3 * std::size_t(v[2])];
    const double u[3] = {q[0] - p[0], q[1] - p[1], q[2] - p[2]};
    const double w[3] = {r[0] - p[0], r[1] - p[1], r[2] - p[2]};
    const double cx = u[1] * w[2] - u[2] * w[1], cy = u[2] * w[0] - u[0] * w[2],
                 cz = u[0] * w[1] - u[1] * w[0];
    // The area as TriangleMesh::area computes it, so that "zero area" means what it will see:
    // tiny triangles whose squared cross product underflows are zero, huge ones are refused.
    const double a = 0.5 * std::sqrt(cx * cx + cy * cy + cz * cz);
    total += a;
    if (!std::isfinite(a) || !std::isfinite(total))
      throw InputError(fmt::format(
          "'{}': the triangle on vertices {}, {}, {} takes the area beyond a double's range "
          "(coordinates near 1e77 or more): rescale the model",
          name_, v[0] + std::uint64_t(first_), v[1] + std::uint64_t(first_),
          v[2] + std::uint64_t(first_)));
    if (a == 0) {
      ++dropped_;
      continue;
    }
    std::copy(v, v + 3, &triangles_[3 * kept++]);
  }
  triangles_.resize(3 * kept);
  if (triangles_.empty())
    throw InputError(
        fmt::format("'{}': all {} faces are degenerate (a repeated corner or zero "
                    "area): there is no surface to sample",
                    name_, dropped_));
  g.kind = GeometryKind::Mesh;
  g.mesh.positions = std::move(positions_);
  g.mesh.triangles = std::move(triangles_);
  g.dropped = dropped_;
  g.polygons = polygons_;
  return g;
}

}  // namespace bbn::io::detail
