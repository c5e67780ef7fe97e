#pragma once
// Stipples that stay coherent from frame to frame (paper, Section 6.4, after Vanderhaeghe et al.
// 2007): the step that video stylization (samples moved by optical flow, video_stipple.hpp) and
// cross-dimensional stylization of a moving object (samples moved by projection tracking,
// animate.hpp) share. Whatever moved the samples, each frame then
//   1. removes: the moved samples are evaluated on the frame (its feature and tone, so its r(s))
//      and the conflicting pairs under the frame's bilateral distance are resolved greedily, the
//      older sample (the lower id) surviving (keep_conflict_free);
//   2. adds: dart throwing with the survivors fixed fills the gaps under the same conflict rule
//      until no cell has room, the new samples taking fresh ids;
//   3. dots: sizes and colours as `bbn stipple` assigns them (the density rule and the tone match
//      on the frame).
// Frame 0 is a full fill at the radius whose saturated set has about N samples (a trial fill
// calibrates it); that radius then stays fixed (see video_stipple.hpp for why not the count).
#include <cstdint>
#include <vector>

#include "bbn/apps/stipple.hpp"
#include "bbn/core/raster.hpp"

namespace bbn {

/// What happened in one frame, and its measures.
struct FrameStats {
  long long frame = 0;  ///< index from the first processed frame (0)
  std::size_t count = 0, target = 0;
  std::size_t advected = 0;    ///< samples of the previous frame (before this frame's steps)
  std::size_t left_frame = 0;  ///< dropped by the motion: moved out of the frame (or hidden)
  std::size_t removed = 0;     ///< dropped: in conflict with an older sample
  std::size_t added = 0;       ///< new samples from dart throwing
  double survival = 1;         ///< (advected − left − removed) / advected (1 on frame 0)
  bool saturated = false;      ///< the gaps filled before the target was reached
  int rounds = 0;              ///< dart throwing's rounds over the live cells
  double weighted_area = 0;    ///< W_t, the importance-weighted lifted area
  // Measures (computed by FrameMeasurer):
  double rho = 0;            ///< normalised ρ under the frame's metric (see video_rho)
  double rho_spatial = 0;    ///< the same with σv = ∞
  double rho_bilateral = 0;  ///< the same under the bilateral metric (= rho when bilateral)
  double tone_psnr = 0;      ///< dB, as bbn stipple's tone_psnr
  double edge_fraction = 0;  ///< dots within one spacing of a Canny edge
  double edge_area_fraction = 0;
  double flicker = 0;        ///< mean |blur(render_t) − blur(render_{t−1})| (0 on frame 0)
  double flicker_input = 0;  ///< the same for the input frames' luma
  double seconds = 0;        ///< this frame's stylization (motion to dots; not decode or encode)
  /// Where the time went (seconds): the frame's plan (luma, importance, feature fit, W_t), the
  /// motion (optical flow, or rendering and projection tracking), advect + remove, dart
  /// throwing, dot sizes, and the measures (not in `seconds`).
  double plan_seconds = 0, flow_seconds = 0, remove_seconds = 0, add_seconds = 0, dots_seconds = 0,
         measure_seconds = 0;
};

/// The remove / add / dots step, with the samples' identities.
class TemporalStippler {
 public:
  /// `stipple`: N, metric, tone curve, dot sizes, seed (see StippleOptions). `fill_failures`:
  /// dart throwing's failure limit per cell in the fills after frame 0 (see VideoStippleOptions).
  TemporalStippler(const StippleOptions& stipple, int fill_failures);

  /// Frame 0 (or a restart after a blank frame when nothing survived): calibrates the radius on
  /// the first call and fills the frame. `image` is what stipple() takes for the dots (grey or
  /// RGB in [0, 1], the plan's size).
  void first(const StipplePlan& plan, const Raster& image, FrameStats& st);
  /// A later frame: `moved` holds the previous frame's samples where the motion put them
  /// (normalised coordinates of the plan's domain, 2 per sample; those that left the frame
  /// already dropped) and `moved_ids` their ids, in the order of ids(). Removes, adds, sizes;
  /// fills st's counts (advected must be set by the caller: left_frame = advected − moved) and
  /// timings (remove_seconds is added to: the caller may have put the motion's time there).
  void next(const StipplePlan& plan, const Raster& image, std::vector<double> moved,
            std::vector<std::uint64_t> moved_ids, FrameStats& st);
  /// A frame with nothing to stipple: every sample goes.
  void clear();

  const StippleResult& current() const { return cur_; }
  /// Stable identities of current()'s samples (same order): given in the order samples are
  /// created and never reused.
  const std::vector<std::uint64_t>& ids() const { return ids_; }
  /// The radius every frame uses (frame 0's, derived from N), in lifted units; 0 before first().
  double radius() const { return r0_; }
  /// Frame 0's importance-weighted lifted area W_0.
  double weighted_area0() const { return w0_; }
  long long frames() const { return frames_; }

 private:
  DartThrowingOptions darts(const StipplePlan& plan) const;
  void finish(const StipplePlan& plan, const Raster& image, const DartThrowingOptions& d,
              std::size_t fixed, std::vector<std::uint64_t> ids, FrameStats& st);
  StippleOptions o_;
  int fill_failures_ = 1;
  StippleResult cur_;
  std::vector<std::uint64_t> ids_;
  std::uint64_t next_id_ = 0;
  double r0_ = 0, w0_ = 0;
  long long frames_ = 0;
};

/// The per-frame measures of a stippling of a sequence: ρ (video_rho, spatial and bilateral),
/// tone PSNR and edge fraction (measure_stipple) and the flicker between consecutive renders.
class FrameMeasurer {
 public:
  explicit FrameMeasurer(const StippleMeasureOptions& o = {}) : o_(o) {}
  /// Measures `r` (thrown at radius r0 on `plan`) against `grey_in` (the frame's luma) into st;
  /// st.frame > 0 and a previous call give the flicker. `stipple`: the run's options.
  void measure(FrameStats& st, const StipplePlan& plan, const StippleResult& r,
               const StippleOptions& stipple, double r0, const Raster& grey_in);
  /// Forget the previous frame (after a blank frame).
  void reset() { prev_render_ = Raster(), prev_input_ = Raster(); }
  /// The last measured frame's render (luma at the image's size).
  const Raster& last_render() const { return prev_render_; }

 private:
  StippleMeasureOptions o_;
  Raster render_, prev_render_, prev_input_;
};

}  // namespace bbn
