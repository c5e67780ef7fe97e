#pragma once
// Stippling with one pen: every dot the same, fixed size (a plotter pen's width), so the tone can
// only be matched by the number of dots. stipple_pen chooses N so that the render's mean ink is the
// image's mean darkness: N₀ from the area the dots would cover were they disjoint, then secant
// steps on log ink against log N, each a full stipple run.
#include <cstddef>
#include <vector>

#include "bbn/apps/stipple.hpp"

namespace bbn {

/// The dot count whose disjoint dots of radius `pen_radius_px` cover the mean darkness of a
/// width_px × height_px image: mean_darkness × W·H / (π r²), rounded, at least 1. InputError for a
/// radius or darkness that is not positive and finite, or an empty image.
std::size_t pen_dot_count(double mean_darkness, int width_px, int height_px, double pen_radius_px);

struct PenSearchOptions {
  int max_runs = 4;          ///< stipple runs at most (the first at pen_dot_count)
  double tolerance = 0.01;   ///< stop once |mean ink / mean darkness − 1| is below this
  std::size_t max_dots = 0;  ///< N never exceeds this (0: no bound beyond size_t)
  double measure_scale = 1;  ///< the ink is stipple_mean_ink(r, measure_scale)
};

struct PenStipple {
  StippleResult result;             ///< the run whose mean ink came closest to the mean darkness
  std::vector<std::size_t> counts;  ///< N of every run, in order
  std::vector<double> mean_inks;    ///< the render's mean ink of every run
  int runs() const { return int(counts.size()); }
};

/// Stipples `image` with uniform dots of radius options.pen_radius_px (> 0, dot_mode Uniform;
/// InputError otherwise, or as stipple()), choosing N (options.dots is ignored): run at N₀ =
/// pen_dot_count, then N_{k+1} = N_k · (target / ink_k)^(1/e), e the elasticity d log ink / d log N
/// of the last two runs (1 at the start, kept in [0.2, 2]; each step at most ×4), until the ink is
/// within `tolerance` or max_runs runs are spent. Deterministic (each run is stipple()).
PenStipple stipple_pen(const Raster& image, StippleOptions options,
                       const PenSearchOptions& search = {});

/// The mean darkness of the render of r: at scale 1 render_stipple_luma's, what the tone match
/// looks at and the report's mean_ink; at scale k > 1 render_stipple(r, k)'s luma, which tends to
/// the ink of the union of the disks (what a plotter or a fine print draws) as k grows. The
/// 1-pixel render composites overlapping anti-aliased dots as if their coverages were independent,
/// and blue-noise dots avoid each other within a pixel, so dense overlapping sub-pixel dots hold
/// ~5 % more ink on paper than at scale 1 (docs/ARCHITECTURE.md, "Physical sizes").
double stipple_mean_ink(const StippleResult& r, double scale = 1);

}  // namespace bbn
