// Normals of a point cloud that came without them: CGAL's jet fitting (a local quadric over the k
// nearest neighbours, Cazals & Pouget) gives the unoriented direction, CGAL's minimum spanning
// tree propagation (Hoppe et al. 1992) a consistent orientation.
//
// Orientation convention (CGAL's): the propagation starts at the highest point (largest z), whose
// normal is turned to +z; that point's outward normal points up on a closed surface and on a
// height field, so closed surfaces come out outward-facing and height fields upward-facing. We
// add no global flip: a "majority away from the centroid" rule is wrong on non-convex or open
// surfaces, and the highest-point seed is right on both.
//
// The only CGAL file of the domain layer. CGAL's parallel jet fitting needs CGAL_LINKED_WITH_TBB,
// which CGAL's CMake target sets only with its TBB_support component; bbn links TBB anyway.
#ifndef CGAL_LINKED_WITH_TBB
#define CGAL_LINKED_WITH_TBB
#endif
#include <cstddef>
#include <tuple>
#include <vector>

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/jet_estimate_normals.h>
#include <CGAL/mst_orient_normals.h>
#include <CGAL/property_map.h>
#include <fmt/format.h>

#include "bbn/core/error.hpp"
#include "bbn/domain/surface_geometry.hpp"

namespace bbn {

std::size_t estimate_normals(PointCloud& cloud, int k) {
  using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
  using Point = Kernel::Point_3;
  using Vector = Kernel::Vector_3;
  using Entry = std::tuple<Point, Vector, std::size_t>;
  const std::size_t n = cloud.size();
  if (k < 2) throw InputError(fmt::format("estimate_normals: k must be at least 2 (got {})", k));
  if (n < 4) {
    throw InputError(fmt::format(
        "estimate_normals: {} points are too few to estimate normals (need at least 4)", n));
  }
  const unsigned kk =
      static_cast<unsigned>(std::min<std::size_t>(static_cast<std::size_t>(k), n - 1));
  std::vector<Entry> pts(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double* p = &cloud.positions[3 * i];
    pts[i] = Entry(Point(p[0], p[1], p[2]), Vector(0, 0, 0), i);
  }
  const auto params = CGAL::parameters::point_map(CGAL::Nth_of_tuple_property_map<0, Entry>())
                          .normal_map(CGAL::Nth_of_tuple_property_map<1, Entry>());
  // Each point's fit is independent of the others: the parallel version gives the same normals.
  CGAL::jet_estimate_normals<CGAL::Parallel_if_available_tag>(pts, kk, params);
  // Reorders pts: the oriented ones first (hence the index in the tuple).
  const auto unoriented = CGAL::mst_orient_normals(pts, kk, params);
  const std::size_t left = static_cast<std::size_t>(pts.end() - unoriented);
  cloud.normals.assign(3 * n, 0.0);
  for (const Entry& e : pts) {
    const Vector& v = std::get<1>(e);
    const double len = std::sqrt(v.squared_length());
    double* o = &cloud.normals[3 * std::get<2>(e)];
    if (len > 0) {
      o[0] = v.x() / len, o[1] = v.y() / len, o[2] = v.z() / len;
    } else {
      o[2] = 1;  // a degenerate neighbourhood (all neighbours equal): any unit vector
    }
  }
  return left;
}

}  // namespace bbn
