#pragma once
// Video stylization (paper, Section 6.4 and Figure 11, after Vanderhaeghe et al. 2007): bilateral
// blue-noise stippling that moves with the video.
//
// Frame 0 is stippled as `bbn stipple` does (bilateral dart throwing, the importance from the
// tone curve), filled until no cell has room (see fill_failures), at the radius whose filled set
// has about N samples. Every later frame t (steps 2–4 are TemporalStippler's, shared with
// bbn animate):
//   1. advect: each sample moves with the optical flow from frame t−1 to t at its position
//      (bilinear in the flow field); samples that leave the frame are dropped;
//   2. remove: the survivors are evaluated on frame t (its feature and tone, so its r(s)) and the
//      conflicting pairs under frame t's bilateral distance are resolved greedily, the older sample
//      (the lower id) surviving (keep_conflict_free);
//   3. add: dart throwing with the survivors fixed fills the gaps under the same conflict rule
//      until no cell has room, the new samples taking fresh ids;
//   4. dots: sizes and colours as `bbn stipple` assigns them (the density rule and the tone match
//      on frame t).
//
// What stays fixed is the radius r (frame 0's), not the count: a sample's conflict radius r(s) at
// a pixel then depends only on that pixel's tone and features, so a static region keeps exactly
// its samples from frame to frame, and the count follows the importance-weighted lifted area W_t
// of the frame (N·W_t/W_0, reported as `target`), not the noise of the sampler. A fixed count
// would instead change every r(s) whenever a dark object enters the frame, moving every sample.
// The fill runs until saturation rather than to a count: stopping at a count spreads the new
// samples over every sliver of free space, and the holes that motion opens (behind a walking
// person) stay half empty — a visible wake (docs/EXPERIMENTS.md, "Video"). The importance is
// normalised by black (importance_max = 1), not by the frame's darkest pixel, for the same reason
// as the radius.
#include <cstdint>
#include <memory>
#include <vector>

#include "bbn/apps/optical_flow.hpp"
#include "bbn/apps/stipple.hpp"
#include "bbn/apps/temporal_stipple.hpp"
#include "bbn/core/raster.hpp"

namespace bbn {

struct VideoStippleOptions {
  StippleOptions stipple;  ///< N (dots), metric, σv, feature, tone curve, dot sizes, colour, seed
  FlowMethod flow = FlowMethod::Dis;
  /// Compute the per-frame measures (ρ, tone, edges, flicker): they cost about as much as the
  /// stippling itself. Off: FrameStats carries only the counts.
  bool measure = true;
  StippleMeasureOptions measure_options{};  ///< the tone blur, Canny thresholds, edge distance
  /// Dart throwing's failure limit per cell (DartThrowingOptions::max_failures) in the fill. Every
  /// frame is filled until no cell has room by this test: 1 fills the holes that motion opens
  /// (a hole's cells take darts at once) and gives up at once on the slivers between samples
  /// (where a dart rarely fits), so the fill costs what the holes need. At 48 (stippling's
  /// default) the same fill took 8× as long for 13 % more dots (docs/BENCHMARKS.md).
  int fill_failures = 1;
  /// Temporal smoothing of what is stippled: each frame blended with the previous blended frame
  /// warped along the flow, this weight on the previous one (0: off). It damps the frame-to-frame
  /// noise of tone and features that makes samples at the conflict threshold come and go.
  double temporal_blend = 0;
};

/// The stylizer: feed it frames in order.
class VideoStippler {
 public:
  explicit VideoStippler(const VideoStippleOptions& options);
  ~VideoStippler();
  VideoStippler(const VideoStippler&) = delete;
  VideoStippler& operator=(const VideoStippler&) = delete;

  /// Stylizes the next frame: `rgb` in [0, 1] (3 channels, or 1 for a grey video) and its 8-bit
  /// grey (width × height) for the flow. Every frame must have the first frame's size
  /// (InputError otherwise). Throws InputError if frame 0 is white (nothing to stipple).
  void step(const Raster& rgb, const std::vector<std::uint8_t>& grey);

  /// The current frame's stippling (positions in normalised coordinates, dot radii, colours).
  const StippleResult& current() const;
  /// Stable identities of current()'s samples (same order): ids are given in the order samples
  /// are created and never reused.
  const std::vector<std::uint64_t>& ids() const;
  const FrameStats& stats() const;
  /// The radius every frame uses (frame 0's, derived from N), in lifted units.
  double radius() const;
  long long frames() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// ---- Measures (video_measures.cpp) -------------------------------------------------------

/// ρ of an adaptive set with per-sample radii, normalised so that it reads as ρ of a uniform set:
/// min over samples of (d(s, s′) / threshold(r(s), r(s′))) to its nearest neighbours, times
/// r0 / d_max(N, W), W the importance-weighted area in the metric's lifted units and r0 the radius
/// at full importance. A conflict-free set of a run that reached its target reads at least its ρ
/// target; a uniform set (no radii) reduces to the usual ρ. `mean` gets the same with the mean
/// nearest-neighbour ratio instead of the minimum. Distances are the metric's (σv = ∞: spatial).
/// The nearest neighbour under the ratio is taken among the 8 nearest by distance.
double video_rho(const SampleSet& s, const BilateralMetric& metric, ConflictRule rule, double r0,
                 double weighted_area, double* mean = nullptr);

/// Mean absolute difference of two equal-size 1-channel rasters after a Gaussian blur of σ pixels
/// (approx_gaussian_blur): the flicker between consecutive renders (or inputs).
double blurred_difference(const Raster& a, const Raster& b, double sigma_px);

}  // namespace bbn
