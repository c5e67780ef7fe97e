#pragma once
// The k-d tree over row-major points (nanoflann) and the torus ghosts that make its distances
// wrap: shared by the analyses that search lifted points (spacing.cpp, coverage.cpp). Internal:
// nanoflann stays out of the public headers.
#include <nanoflann.hpp>

#include <cstddef>
#include <vector>

#include "bbn/analysis/spacing.hpp"
#include "bbn/core/row_major_cloud.hpp"

namespace bbn::detail {

using KdTree =
    nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, RowMajorCloud>,
                                        RowMajorCloud, -1, std::size_t>;

/// Points plus their torus ghosts, and for each the index of its original.
struct WithGhosts {
  std::vector<double> pts;
  std::vector<std::size_t> origin;
};

/// The points (row-major, `dim` coordinates) plus copies shifted by ±width/±height for those
/// within `margin` of a border (the first two coordinates wrap; margin capped at the larger side,
/// where every one of the eight neighbouring images is added). No ghosts without periodicity.
/// A query point inside the box then finds every image closer than `margin`.
WithGhosts add_ghosts(const std::vector<double>& p, int dim, const Periodicity& per, double margin);

}  // namespace bbn::detail
