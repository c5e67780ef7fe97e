#pragma once
// Synthetic video frames made in code: an analytic scene (soft dark blobs for texture, a dark
// square with a one-pixel soft edge for a feature) translated by a known amount per frame, so a
// frame is exactly the first one moved by t·(dx, dy) pixels, sub-pixel shifts included.
#include <cstdint>
#include <vector>

#include "bbn/core/raster.hpp"

namespace bbn::test {

struct SyntheticFrame {
  Raster rgb;                      ///< 3 channels in [0, 1], planar (Raster's layout)
  std::vector<std::uint8_t> grey;  ///< 8-bit luma, row-major
};

/// Frame t of a w×h scene moving by (dx, dy) pixels per frame (x right, y down). `square_scale`
/// scales the dark square's side (1: a quarter of the shorter side), so that a sequence can grow
/// the dark area.
SyntheticFrame moving_frame(int w, int h, double t, double dx, double dy,
                            double square_scale = 1.0);

}  // namespace bbn::test
