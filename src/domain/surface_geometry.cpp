// Analytic test surfaces (Table 2, Figure 4), mesh and cloud validation, the unit-area frame,
// refinement and face normals. The normal field is in normal_field.cpp, CGAL's normal estimation
// in normal_estimation_cgal.cpp.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <string>
#include <unordered_map>
#include <vector>

#include <fmt/format.h>

#include "bbn/core/error.hpp"
#include "bbn/domain/surface_geometry.hpp"

namespace bbn {
namespace {

constexpr double kAmplitude = 0.15;  // Table 2's height fields
constexpr double kFrequency = 2;
constexpr int kMaxResolution = 8192;

void cross(const double* u, const double* v, double* c) {
  c[0] = u[1] * v[2] - u[2] * v[1];
  c[1] = u[2] * v[0] - u[0] * v[2];
  c[2] = u[0] * v[1] - u[1] * v[0];
}

// Twice the area vector of triangle t (its cross product).
void area_vector(const TriangleMesh& m, std::size_t t, double* c) {
  const double* p = m.vertex(m.triangles[3 * t]);
  const double* q = m.vertex(m.triangles[3 * t + 1]);
  const double* r = m.vertex(m.triangles[3 * t + 2]);
  const double u[3] = {q[0] - p[0], q[1] - p[1], q[2] - p[2]};
  const double v[3] = {r[0] - p[0], r[1] - p[1], r[2] - p[2]};
  cross(u, v, c);
}

double height(AnalyticSurface s, double x, double y) {
  const double w = 2 * std::numbers::pi * kFrequency;
  switch (s) {
    case AnalyticSurface::Sine1:
      return kAmplitude * std::sin(w * x);
    case AnalyticSurface::Sine2:
      return kAmplitude * std::sin(w * x) * std::sin(w * y);
    default:
      return 0;
  }
}

// The two triangles of grid cell (i, j) with corners a = (i, j), b = (i+1, j), c = (i+1, j+1),
// d = (i, j+1), counter-clockwise in the (u, v) plane. The diagonal alternates with the parity
// of i + j ("criss-cross"): for an even resolution the triangulation is then symmetric under
// every symmetry of the square, so two faces of the cube mirror each other across their common
// edge, and so does any kernel sum over them (the normal field is exactly (n1+n2)/|n1+n2| on the
// edge). A uniform diagonal would bias the mesh in one direction.
void push_cell(std::vector<std::uint32_t>& tris, std::uint32_t a, std::uint32_t b, std::uint32_t c,
               std::uint32_t d, bool parity) {
  if (parity) {
    tris.insert(tris.end(), {a, b, c, a, c, d});
  } else {
    tris.insert(tris.end(), {a, b, d, b, c, d});
  }
}

TriangleMesh height_field(AnalyticSurface s, int res) {
  TriangleMesh m;
  const std::size_t side = static_cast<std::size_t>(res) + 1;
  m.positions.reserve(3 * side * side);
  for (int j = 0; j <= res; ++j) {
    for (int i = 0; i <= res; ++i) {
      const double x = static_cast<double>(i) / res, y = static_cast<double>(j) / res;
      m.positions.insert(m.positions.end(), {x, y, height(s, x, y)});
    }
  }
  m.triangles.reserve(6 * static_cast<std::size_t>(res) * res);
  auto id = [&](int i, int j) { return static_cast<std::uint32_t>(j * side + i); };
  for (int j = 0; j < res; ++j) {
    for (int i = 0; i < res; ++i) {
      push_cell(m.triangles, id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1), (i + j) % 2);
    }
  }
  return m;
}

// The surface of [0,1]³, vertices on the integer lattice {0..res}³ shared between faces (the
// mesh is closed and watertight). Each face: an axis `a` fixed at 0 or res, and tangent axes
// (u, v) with e_u × e_v = outward normal, so that counter-clockwise in (u, v) is outward.
TriangleMesh cube(int res) {
  TriangleMesh m;
  std::unordered_map<std::uint64_t, std::uint32_t> ids;
  const std::uint64_t side = static_cast<std::uint64_t>(res) + 1;
  auto vertex = [&](int x, int y, int z) {
    const std::uint64_t key = (static_cast<std::uint64_t>(z) * side + y) * side + x;
    auto [it, fresh] = ids.try_emplace(key, static_cast<std::uint32_t>(m.vertex_count()));
    if (fresh) {
      m.positions.insert(m.positions.end(),
                         {static_cast<double>(x) / res, static_cast<double>(y) / res,
                          static_cast<double>(z) / res});
    }
    return it->second;
  };
  for (int axis = 0; axis < 3; ++axis) {
    for (int high = 0; high < 2; ++high) {
      // Outward normal ±e_axis. (e_{axis+1}, e_{axis+2}) is right-handed with e_axis; swap the
      // tangents on the low face to turn the normal outward.
      int u = (axis + 1) % 3, v = (axis + 2) % 3;
      if (!high) std::swap(u, v);
      auto at = [&](int i, int j) {
        int c[3];
        c[axis] = high ? res : 0, c[u] = i, c[v] = j;
        return vertex(c[0], c[1], c[2]);
      };
      for (int j = 0; j < res; ++j) {
        for (int i = 0; i < res; ++i) {
          push_cell(m.triangles, at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1),
                    (i + j) % 2);
        }
      }
    }
  }
  return m;
}

}  // namespace

AnalyticSurface parse_analytic_surface(const std::string& name) {
  if (name == "plane") return AnalyticSurface::Plane;
  if (name == "sine1") return AnalyticSurface::Sine1;
  if (name == "sine2") return AnalyticSurface::Sine2;
  if (name == "cube") return AnalyticSurface::Cube;
  throw InputError(
      fmt::format("unknown analytic surface '{}': use plane, sine1, sine2 or cube", name));
}

const char* to_string(AnalyticSurface s) {
  switch (s) {
    case AnalyticSurface::Plane:
      return "plane";
    case AnalyticSurface::Sine1:
      return "sine1";
    case AnalyticSurface::Sine2:
      return "sine2";
    case AnalyticSurface::Cube:
      return "cube";
  }
  return "?";
}

TriangleMesh analytic_surface(AnalyticSurface s, int resolution) {
  if (resolution < 1 || resolution > kMaxResolution) {
    throw InputError(fmt::format("analytic surface resolution {} is out of range: use 1 to {}",
                                 resolution, kMaxResolution));
  }
  return s == AnalyticSurface::Cube ? cube(resolution) : height_field(s, resolution);
}

void validate_mesh(const TriangleMesh& mesh, const std::string& name) {
  if (mesh.positions.size() % 3 != 0 || mesh.triangles.size() % 3 != 0) {
    throw InputError(
        fmt::format("{}: malformed mesh (coordinate or index count not a multiple of 3)", name));
  }
  if (mesh.empty() || mesh.vertex_count() == 0) {
    throw InputError(fmt::format("{}: the mesh has no triangles; give a surface mesh", name));
  }
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    if (!std::isfinite(mesh.positions[i])) {
      throw InputError(fmt::format("{}: vertex {} has a non-finite coordinate ({}); fix the file",
                                   name, i / 3, mesh.positions[i]));
    }
  }
  const std::size_t nv = mesh.vertex_count();
  for (std::size_t i = 0; i < mesh.triangles.size(); ++i) {
    if (mesh.triangles[i] >= nv) {
      throw InputError(fmt::format("{}: triangle {} refers to vertex {} but there are only {}",
                                   name, i / 3, mesh.triangles[i], nv));
    }
  }
  // Zero area, or an area negligible against the bounding box (every face degenerate up to
  // rounding): no frame could scale it to area 1 meaningfully.
  double lo[3], hi[3];
  for (int k = 0; k < 3; ++k) lo[k] = hi[k] = mesh.positions[k];
  for (std::size_t i = 0; i < nv; ++i) {
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], mesh.positions[3 * i + k]);
      hi[k] = std::max(hi[k], mesh.positions[3 * i + k]);
    }
  }
  double diag2 = 0;
  for (int k = 0; k < 3; ++k) diag2 += (hi[k] - lo[k]) * (hi[k] - lo[k]);
  const double a = mesh.area();
  if (!(a > 1e-12 * diag2) || !std::isfinite(a) || !std::isfinite(1 / std::sqrt(a))) {
    throw InputError(fmt::format(
        "{}: the mesh has zero area (total {:g}; every triangle is degenerate); give a surface "
        "mesh",
        name, a));
  }
}

SurfaceFrame unit_area_frame(const TriangleMesh& mesh) {
  double total = 0, c[3] = {0, 0, 0};
  for (std::size_t t = 0; t < mesh.triangle_count(); ++t) {
    double n[3];
    area_vector(mesh, t, n);
    const double a = 0.5 * std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    total += a;
    for (int k = 0; k < 3; ++k) {
      c[k] += a *
              (mesh.vertex(mesh.triangles[3 * t])[k] + mesh.vertex(mesh.triangles[3 * t + 1])[k] +
               mesh.vertex(mesh.triangles[3 * t + 2])[k]) /
              3;
    }
  }
  if (!(total > 0) || !std::isfinite(total)) {
    throw InputError(
        fmt::format("the mesh has zero area ({:g}): cannot scale it to area 1", total));
  }
  SurfaceFrame f;
  for (int k = 0; k < 3; ++k) f.origin[k] = c[k] / total;
  f.scale = 1 / std::sqrt(total);
  return f;
}

void apply_frame(const SurfaceFrame& f, TriangleMesh& mesh) {
  for (std::size_t i = 0; i < mesh.vertex_count(); ++i) f.to_unit(&mesh.positions[3 * i]);
}

void apply_frame(const SurfaceFrame& f, PointCloud& cloud) {
  // A similarity with a positive scale: normals are unchanged.
  for (std::size_t i = 0; i < cloud.size(); ++i) f.to_unit(&cloud.positions[3 * i]);
}

TriangleMesh refine(const TriangleMesh& mesh, double max_edge) {
  if (!(max_edge > 0) || !std::isfinite(max_edge)) {
    throw InputError(
        fmt::format("refine: the maximum edge length must be positive (got {})", max_edge));
  }
  const std::size_t nt = mesh.triangle_count();
  // k per triangle, and the output size first (so that an absurd max_edge fails cleanly).
  std::vector<std::uint32_t> split(nt);
  std::uint64_t out_vertices = mesh.vertex_count(), out_triangles = 0;
  for (std::size_t t = 0; t < nt; ++t) {
    double longest2 = 0;
    for (int e = 0; e < 3; ++e) {
      const double* p = mesh.vertex(mesh.triangles[3 * t + e]);
      const double* q = mesh.vertex(mesh.triangles[3 * t + (e + 1) % 3]);
      const double d2 = (p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) +
                        (p[2] - q[2]) * (p[2] - q[2]);
      longest2 = std::max(longest2, d2);
    }
    const double k = std::max(1.0, std::ceil(std::sqrt(longest2) / max_edge));
    if (!(k < 1e5)) {
      throw InputError(
          fmt::format("refine: edge length {:g} is far too small for this mesh", max_edge));
    }
    split[t] = static_cast<std::uint32_t>(k);
    const std::uint64_t ku = split[t];
    out_triangles += ku * ku;
    if (ku > 1) out_vertices += (ku + 1) * (ku + 2) / 2 - 3;
  }
  if (out_vertices > std::numeric_limits<std::uint32_t>::max() ||
      out_triangles > std::numeric_limits<std::uint32_t>::max() / 3) {
    throw InputError(
        fmt::format("refine: edge length {:g} would make {} triangles, more than a mesh can index",
                    max_edge, out_triangles));
  }
  TriangleMesh out;
  out.positions = mesh.positions;  // unsplit triangles keep their (shared) vertices
  out.positions.reserve(3 * out_vertices);
  out.triangles.reserve(3 * out_triangles);
  std::vector<std::uint32_t> grid;
  for (std::size_t t = 0; t < nt; ++t) {
    const std::uint32_t* tri = &mesh.triangles[3 * t];
    const std::uint32_t k = split[t];
    if (k == 1) {
      out.triangles.insert(out.triangles.end(), tri, tri + 3);
      continue;
    }
    // Barycentric grid P(i, j) = a + (i/k)(b − a) + (j/k)(c − a), i + j ≤ k; row j holds k−j+1
    // points. The corners reuse the input vertices.
    const double* a = mesh.vertex(tri[0]);
    const double* b = mesh.vertex(tri[1]);
    const double* c = mesh.vertex(tri[2]);
    grid.clear();
    for (std::uint32_t j = 0; j <= k; ++j) {
      for (std::uint32_t i = 0; i + j <= k; ++i) {
        if (i == 0 && j == 0) {
          grid.push_back(tri[0]);
        } else if (i == k) {
          grid.push_back(tri[1]);
        } else if (j == k) {
          grid.push_back(tri[2]);
        } else {
          // Weights as barycentric coordinates, so that points on an edge depend on the edge's
          // two vertices only.
          const double wb = static_cast<double>(i) / k, wc = static_cast<double>(j) / k;
          const double wa = static_cast<double>(k - i - j) / k;
          grid.push_back(static_cast<std::uint32_t>(out.vertex_count()));
          for (int d = 0; d < 3; ++d) out.positions.push_back(wa * a[d] + wb * b[d] + wc * c[d]);
        }
      }
    }
    auto id = [&](std::uint32_t i, std::uint32_t j) {
      // Start of row j: Σ_{r<j} (k − r + 1).
      const std::uint32_t row = j * (k + 1) - j * (j - 1) / 2;
      return grid[row + i];
    };
    for (std::uint32_t j = 0; j < k; ++j) {
      for (std::uint32_t i = 0; i + j < k; ++i) {
        out.triangles.insert(out.triangles.end(), {id(i, j), id(i + 1, j), id(i, j + 1)});
        if (i + j + 1 < k) {
          out.triangles.insert(out.triangles.end(), {id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)});
        }
      }
    }
  }
  return out;
}

std::vector<double> face_normals(const TriangleMesh& mesh) {
  std::vector<double> n(3 * mesh.triangle_count(), 0.0);
  for (std::size_t t = 0; t < mesh.triangle_count(); ++t) {
    double c[3];
    area_vector(mesh, t, c);
    const double len = std::sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
    if (len > 0) {
      for (int k = 0; k < 3; ++k) n[3 * t + k] = c[k] / len;
    }
  }
  return n;
}

void validate_cloud(const PointCloud& cloud, const std::string& name) {
  if (cloud.positions.size() % 3 != 0) {
    throw InputError(
        fmt::format("{}: malformed point cloud (coordinate count not a multiple of 3)", name));
  }
  if (cloud.empty()) throw InputError(fmt::format("{}: the point cloud has no points", name));
  if (cloud.has_normals() && cloud.normals.size() != cloud.positions.size()) {
    throw InputError(
        fmt::format("{}: {} normals for {} points", name, cloud.normals.size() / 3, cloud.size()));
  }
  for (std::size_t i = 0; i < cloud.positions.size(); ++i) {
    if (!std::isfinite(cloud.positions[i])) {
      throw InputError(fmt::format("{}: point {} has a non-finite coordinate ({}); fix the file",
                                   name, i / 3, cloud.positions[i]));
    }
  }
  for (std::size_t i = 0; i < cloud.normals.size(); ++i) {
    if (!std::isfinite(cloud.normals[i])) {
      throw InputError(fmt::format(
          "{}: point {} has a non-finite normal ({}); fix the file or drop the normals to have "
          "them estimated",
          name, i / 3, cloud.normals[i]));
    }
  }
  bool all_equal = true;
  for (std::size_t i = 3; i < cloud.positions.size() && all_equal; ++i) {
    all_equal = cloud.positions[i] == cloud.positions[i % 3];
  }
  if (all_equal) {
    throw InputError(
        fmt::format("{}: all {} points are at the same position; a surface needs "
                    "points spread over it",
                    name, cloud.size()));
  }
}

SurfaceFrame unit_area_frame(const PointCloud& cloud, const std::vector<double>& areas) {
  if (areas.size() != cloud.size()) {
    throw InputError(
        fmt::format("unit_area_frame: {} areas for {} points", areas.size(), cloud.size()));
  }
  double total = 0, c[3] = {0, 0, 0};
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    total += areas[i];
    for (int k = 0; k < 3; ++k) c[k] += areas[i] * cloud.positions[3 * i + k];
  }
  if (!(total > 0) || !std::isfinite(total)) {
    throw InputError(fmt::format(
        "the point cloud's estimated area is zero ({:g}): too few distinct points", total));
  }
  SurfaceFrame f;
  for (int k = 0; k < 3; ++k) f.origin[k] = c[k] / total;
  f.scale = 1 / std::sqrt(total);
  return f;
}

}  // namespace bbn
