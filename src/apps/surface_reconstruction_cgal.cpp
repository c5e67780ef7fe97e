// A surface through the samples (paper, Section 6.2): CGAL's advancing-front reconstruction
// (Cohen-Steiner and Da, 2004). Like the paper's Tight-Cocone it interpolates: every triangle's
// corners are samples, so the Hausdorff distance of the result measures how well the samples
// alone pin the surface down (Figure 4, Table 2).
#include <CGAL/Advancing_front_surface_reconstruction.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <fmt/format.h>
#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <utility>
#include <vector>

#include "bbn/apps/surface_eval.hpp"
#include "bbn/core/error.hpp"

namespace bbn {
namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = K::Point_3;

/// True when every point lies on the line through the first point and the one farthest from it
/// (exact orientation predicates would call nearly collinear inputs fine; CGAL then returns no
/// surface, which is reported below as well).
bool all_collinear(const std::vector<Point>& p) {
  std::size_t far = 0;
  for (std::size_t i = 1; i < p.size(); ++i)
    if (CGAL::squared_distance(p[0], p[i]) > CGAL::squared_distance(p[0], p[far])) far = i;
  if (far == 0) return true;  // all points coincide
  for (std::size_t i = 1; i < p.size(); ++i)
    if (!CGAL::collinear(p[0], p[far], p[i])) return false;
  return true;
}

/// Signed volume enclosed by a closed triangle mesh (divergence theorem): positive when the
/// triangles are counter-clockwise seen from outside.
double signed_volume(const TriangleMesh& m) {
  double v = 0;
  for (std::size_t t = 0; t < m.triangle_count(); ++t) {
    const double* a = m.vertex(m.triangles[3 * t]);
    const double* b = m.vertex(m.triangles[3 * t + 1]);
    const double* c = m.vertex(m.triangles[3 * t + 2]);
    v += a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
         a[2] * (b[0] * c[1] - b[1] * c[0]);
  }
  return v / 6;
}

/// Closed: every directed edge (i, j) has its twin (j, i) exactly once.
bool is_closed(const TriangleMesh& m) {
  std::map<std::pair<std::uint32_t, std::uint32_t>, int> edges;
  for (std::size_t t = 0; t < m.triangle_count(); ++t)
    for (int k = 0; k < 3; ++k) ++edges[{m.triangles[3 * t + k], m.triangles[3 * t + (k + 1) % 3]}];
  for (const auto& [e, count] : edges) {
    const auto twin = edges.find({e.second, e.first});
    if (count != 1 || twin == edges.end() || twin->second != 1) return false;
  }
  return true;
}

// CGAL's priority (its reconstruction_surface_mesh example): the smallest Delaunay sphere radius
// as usual, but a face whose perimeter exceeds the bound is never added. Without it the front
// closes an open sheet (a height field) with long faces under it, far from any surface.
struct PerimeterBound {
  double bound = 0;
  template <typename AdvancingFront, typename Cell_handle>
  double operator()(const AdvancingFront& adv, Cell_handle& c, const int& index) const {
    if (bound > 0) {
      double d = 0;
      for (int k = 1; k <= 3; ++k) {
        d += std::sqrt(CGAL::squared_distance(c->vertex((index + k) % 4)->point(),
                                              c->vertex((index + k % 3 + 1) % 4)->point()));
        if (d > bound) return adv.infinity();
      }
    }
    return adv.smallest_radius_delaunay_sphere(c, index);
  }
};

}  // namespace

TriangleMesh reconstruct_surface(const double* points, std::size_t n, double max_perimeter) {
  if (n < 4 || points == nullptr)
    throw InputError(fmt::format(
        "surface reconstruction needs at least 4 samples, got {}: ask for more samples (-n)", n));
  if (n > std::size_t(UINT32_MAX))
    throw InputError(
        fmt::format("surface reconstruction: {} samples exceed the mesh's 32-bit "
                    "vertex indices",
                    n));
  std::vector<Point> p;
  p.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double* q = points + 3 * i;
    if (!std::isfinite(q[0]) || !std::isfinite(q[1]) || !std::isfinite(q[2]))
      throw InputError(
          fmt::format("surface reconstruction: sample {} has a non-finite coordinate", i));
    p.emplace_back(q[0], q[1], q[2]);
  }
  if (all_collinear(p))
    throw InputError(fmt::format(
        "surface reconstruction: the {} samples lie on one line, which bounds no surface", n));

  std::vector<std::array<std::size_t, 3>> faces;
  CGAL::advancing_front_surface_reconstruction(p.begin(), p.end(), std::back_inserter(faces),
                                               PerimeterBound{max_perimeter});
  if (faces.empty())
    throw InputError(fmt::format(
        "surface reconstruction: CGAL's advancing front found no surface through the {} samples",
        n));

  TriangleMesh m;
  m.positions.assign(points, points + 3 * n);
  m.triangles.reserve(3 * faces.size());
  for (const auto& f : faces)
    for (std::size_t v : f) m.triangles.push_back(std::uint32_t(v));
  // The advancing front orients each component consistently but not necessarily outwards: turn
  // a closed result outwards, so that renders and normals computed from it face the viewer.
  if (is_closed(m) && signed_volume(m) < 0)
    for (std::size_t t = 0; t < m.triangle_count(); ++t)
      std::swap(m.triangles[3 * t + 1], m.triangles[3 * t + 2]);
  return m;
}

}  // namespace bbn
