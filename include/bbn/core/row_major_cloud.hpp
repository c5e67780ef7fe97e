#pragma once
// The nanoflann dataset adaptor every k-d tree in bbn uses: N points of `dim` coordinates stored
// row-major in a contiguous array (lifted points, sites, points with torus ghosts). nanoflann's
// tiny adaptor interface, so no container type is forced on the callers.
#include <cstddef>

namespace bbn {

struct RowMajorCloud {
  const double* data = nullptr;
  std::size_t n = 0;
  int dim = 0;
  std::size_t kdtree_get_point_count() const { return n; }
  double kdtree_get_pt(std::size_t i, std::size_t d) const { return data[i * dim + d]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;  // let nanoflann compute it
  }
};

}  // namespace bbn
