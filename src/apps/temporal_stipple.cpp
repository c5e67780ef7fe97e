// The remove / add / dots step shared by video and animation (see
// include/bbn/apps/temporal_stipple.hpp), and the per-frame measures.
#include "bbn/apps/temporal_stipple.hpp"

#include <chrono>
#include <cmath>

#include "bbn/analysis/spacing.hpp"
#include "bbn/apps/video_stipple.hpp"  // video_rho, blurred_difference
#include "bbn/core/error.hpp"
#include "bbn/core/rng.hpp"
#include "bbn/synthesis/dart_throwing.hpp"

namespace bbn {

namespace {
double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
// A target no frame reaches: every frame is filled until dart throwing finds no more room.
constexpr std::size_t kSaturate = std::size_t(1) << 31;
// A fill with max_failures 8 places about this fraction of the samples a fill with 48 does
// (a pan over camera.png and vtest.avi at 20,000 samples, bilateral and adaptive: 0.93–0.95).
constexpr double kTrialFullness = 0.94;
}  // namespace

TemporalStippler::TemporalStippler(const StippleOptions& stipple, int fill_failures)
    : o_(stipple), fill_failures_(fill_failures) {}

DartThrowingOptions TemporalStippler::darts(const StipplePlan& plan) const {
  DartThrowingOptions d = stipple_darts(plan, o_);
  d.importance_max = 1;
  // The seed of frame t's darts: one stream per frame, the same for every thread count.
  d.seed = frames_ == 0 ? o_.seed : mix64(o_.seed ^ mix64(std::uint64_t(frames_)));
  d.progress = {};
  // Frame 0 is filled to dart throwing's usual saturation, later frames with fill_failures: the
  // first set is then as full as a maximal one, and a later fill has only the holes to find.
  d.max_failures = frames_ == 0 ? DartThrowingOptions{}.max_failures : fill_failures_;
  d.target_count = kSaturate;
  return d;
}

void TemporalStippler::first(const StipplePlan& plan, const Raster& image, FrameStats& st) {
  DartThrowingOptions d = darts(plan);
  if (r0_ == 0) {
    // The radius whose saturated set has about N samples: a first saturated run at the radius
    // dart throwing derives for N, then that radius scaled by √(count / N) (a saturated set's
    // count goes as 1/r²), which the frame is thrown with.
    w0_ = dart_weighted_area(plan.domain, d);
    const double r_try = o_.rho_target * hexagonal_spacing(w0_, double(o_.dots));
    DartThrowingOptions trial = d;
    trial.radius = r_try;
    trial.max_failures = 8;  // a quick fill for the count (kTrialFullness of a full one)
    const std::size_t n_try = throw_darts(plan.domain, trial).samples.size();
    r0_ = r_try * std::sqrt(double(n_try) / (double(o_.dots) * kTrialFullness));
  }
  d.radius = r0_;
  finish(plan, image, d, 0, {}, st);
}

void TemporalStippler::next(const StipplePlan& plan, const Raster& image, std::vector<double> moved,
                            std::vector<std::uint64_t> moved_ids, FrameStats& st) {
  if (r0_ == 0) throw Error("TemporalStippler::next before first");
  const auto t0 = std::chrono::steady_clock::now();
  DartThrowingOptions d = darts(plan);
  d.radius = r0_;
  SampleSet fixed(2, 0);
  fixed.positions = std::move(moved);
  st.left_frame = st.advected - fixed.size();
  // Remove: conflicts under this frame's metric and radii, the older sample surviving.
  const SampleSet evaluated = evaluate_samples(plan.domain, d, fixed.positions);
  const std::vector<std::size_t> keep = keep_conflict_free(evaluated, d.metric, r0_, d.conflict);
  st.removed = fixed.size() - keep.size();
  fixed.keep(keep);
  std::vector<std::uint64_t> kept_ids(keep.size());
  for (std::size_t k = 0; k < keep.size(); ++k) kept_ids[k] = moved_ids[keep[k]];
  st.survival = st.advected ? double(fixed.size()) / double(st.advected) : 1.0;
  d.fixed = &fixed;
  st.remove_seconds += seconds_since(t0);
  finish(plan, image, d, fixed.size(), std::move(kept_ids), st);
}

void TemporalStippler::finish(const StipplePlan& plan, const Raster& image,
                              const DartThrowingOptions& d, std::size_t fixed,
                              std::vector<std::uint64_t> ids, FrameStats& st) {
  const auto t0 = std::chrono::steady_clock::now();
  cur_ = stipple(plan, d, image, o_);
  st.add_seconds = cur_.sampling.seconds;  // throw_darts' own clock; the rest is the dots
  st.dots_seconds = seconds_since(t0) - st.add_seconds;
  st.weighted_area = cur_.sampling.weighted_area;
  st.target = std::size_t(std::llround(double(o_.dots) * st.weighted_area / w0_));
  st.count = cur_.size();
  st.added = st.count - fixed;
  st.saturated = cur_.sampling.saturated;
  st.rounds = cur_.sampling.rounds;
  ids_ = std::move(ids);
  for (std::size_t i = ids_.size(); i < st.count; ++i) ids_.push_back(next_id_++);
  ++frames_;
}

void TemporalStippler::clear() {
  cur_.sampling.samples = SampleSet(2, cur_.sampling.samples.feature_dim);
  cur_.dot_radii.clear();
  cur_.dot_colors.clear();
  ids_.clear();
  ++frames_;
}

void FrameMeasurer::measure(FrameStats& st, const StipplePlan& plan, const StippleResult& r,
                            const StippleOptions& stipple, double r0, const Raster& grey_in) {
  const SampleSet& s = r.sampling.samples;
  const ConflictRule rule = stipple_conflict(stipple);
  const double w_spatial = dart_weighted_area(plan.domain, [&] {
    DartThrowingOptions d = stipple_darts(plan, stipple);
    d.metric = BilateralMetric::spatial();
    d.importance_max = 1;
    return d;
  }());
  // The spatial ρ takes the radii as spatial radii: for a bilateral set it shows how much
  // tighter the dots pack in the plane along features.
  st.rho_spatial = video_rho(s, BilateralMetric::spatial(), rule, r0, w_spatial);
  st.rho_bilateral = r.bilateral.spatial_only()
                         ? st.rho_spatial
                         : video_rho(s, r.bilateral, rule, r0, st.weighted_area);
  st.rho = r.bilateral.spatial_only() ? st.rho_spatial : st.rho_bilateral;
  const StippleMeasures m = measure_stipple(r, grey_in, o_);
  st.tone_psnr = m.tone_psnr;
  st.edge_fraction = m.edge_fraction;
  st.edge_area_fraction = m.edge_area_fraction;
  render_stipple_luma(r, render_);
  const double sigma = std::sqrt(double(grey_in.width) * grey_in.height /
                                 double(std::max<std::size_t>(1, st.count)));
  if (st.frame > 0 && !prev_render_.empty()) {
    st.flicker = blurred_difference(render_, prev_render_, sigma);
    st.flicker_input = blurred_difference(grey_in, prev_input_, sigma);
  }
  std::swap(prev_render_, render_);
  prev_input_ = grey_in;
}

}  // namespace bbn
