#pragma once
// Image stippling (paper, Section 6.3): bilateral dart throwing on a grey image, with the dot
// density following darkness through a tone curve and the grey value as the feature, so that dots
// stay blue noise in smooth regions and gather along edges.
#include <string>

#include "bbn/core/raster.hpp"
#include "bbn/synthesis/dart_throwing.hpp"

namespace bbn {

struct StippleOptions {
  std::size_t dots = 20000;   ///< N
  double sigma_v = 9;         ///< σv (∞: plain adaptive stippling)
  double gamma = 1.0;         ///< tone curve: importance = darkness^gamma
  double max_radius_ratio = 8;
  ConflictRule conflict = ConflictRule::Mean;
  std::uint64_t seed = 1;
  ProgressCallback progress;
};

/// One dot: position in the domain's normalised coordinates, radius in pixels.
struct StippleResult {
  DartThrowingResult sampling;
  PlanarDomain domain;
  int width_px = 0, height_px = 0;
  double dot_radius_px = 0;  ///< uniform dot radius, chosen to reproduce the mean tone
  double mean_darkness = 0;
};

/// Stipples a grey image (values in [0, 1], 1 = white).
StippleResult stipple(const Raster& grey, const StippleOptions& options);

/// The stippling as SVG: viewBox in pixels at the image's aspect, black dots on white, one
/// <circle> per dot.
std::string stipple_svg(const StippleResult& r);

/// Anti-aliased render of the dots on white, at the image's resolution × scale (grey raster).
Raster render_stipple(const StippleResult& r, double scale = 1.0);

}  // namespace bbn
