// The video stylizer: advect, remove, add, dots (see include/bbn/apps/video_stipple.hpp).
#include "bbn/apps/video_stipple.hpp"

#include <fmt/format.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "bbn/analysis/spacing.hpp"
#include "bbn/core/error.hpp"
#include "bbn/core/rng.hpp"
#include "bbn/synthesis/dart_throwing.hpp"

namespace bbn {

namespace {
// A target no frame reaches: every frame is filled until dart throwing finds no more room.
constexpr std::size_t kSaturate = std::size_t(1) << 31;
// A fill with max_failures 8 places about this fraction of the samples a fill with 48 does
// (a pan over camera.png and vtest.avi at 20,000 samples, bilateral and adaptive: 0.93–0.95).
constexpr double kTrialFullness = 0.94;
}  // namespace

struct VideoStippler::Impl {
  VideoStippleOptions o;
  StippleResult cur;
  std::vector<std::uint64_t> ids;
  std::uint64_t next_id = 0;
  FrameStats stats;
  double r0 = 0, w0 = 0;
  long long frames = 0;
  int width = 0, height = 0;
  std::vector<std::uint8_t> prev_grey;
  Raster flow, prev_render, prev_input, render, blended;
  OpticalFlow of;

  explicit Impl(const VideoStippleOptions& opt) : o(opt), of(opt.flow) {}

  // The seed of frame t's darts: one stream per frame, the same for every thread count.
  std::uint64_t frame_seed() const {
    return frames == 0 ? o.stipple.seed : mix64(o.stipple.seed ^ mix64(std::uint64_t(frames)));
  }

  // Moves every sample of `cur` with the flow; returns the positions that stay in the frame and
  // the ids that go with them.
  std::vector<double> advect(std::vector<std::uint64_t>& kept_ids) {
    const SampleSet& s = cur.sampling.samples;
    const std::size_t n = s.size();
    const double h = cur.domain.pixel_size(), W = cur.domain.width(), H = cur.domain.height();
    std::vector<double> moved(2 * n);
    tbb::parallel_for(std::size_t(0), n, [&](std::size_t i) {
      const double px = s.positions[2 * i] / h, py = s.positions[2 * i + 1] / h;
      moved[2 * i] = (px + flow.bilinear(px, py, 0)) * h;
      moved[2 * i + 1] = (py + flow.bilinear(px, py, 1)) * h;
    });
    std::vector<double> out;
    out.reserve(2 * n);
    kept_ids.clear();
    for (std::size_t i = 0; i < n; ++i) {
      const double x = moved[2 * i], y = moved[2 * i + 1];
      if (!(x >= 0 && y >= 0 && x < W && y < H)) continue;
      out.push_back(x), out.push_back(y);
      kept_ids.push_back(ids[i]);
    }
    return out;
  }

  void step(const Raster& rgb, const std::vector<std::uint8_t>& grey) {
    const auto t0 = std::chrono::steady_clock::now();
    if (frames == 0) {
      width = rgb.width, height = rgb.height;
    } else if (rgb.width != width || rgb.height != height) {
      throw InputError(fmt::format("frame {} is {}×{} but the video started at {}×{}", frames,
                                   rgb.width, rgb.height, width, height));
    }
    if (grey.size() != std::size_t(rgb.width) * rgb.height)
      throw InputError("video_stipple: the grey frame does not match the colour frame's size");
    FrameStats st;
    st.frame = frames;
    auto lap = [last = t0]() mutable {
      const auto now = std::chrono::steady_clock::now();
      const double s = std::chrono::duration<double>(now - last).count();
      last = now;
      return s;
    };

    if (frames > 0 && !prev_grey.empty()) {
      of.compute(prev_grey.data(), grey.data(), width, height, flow);
      st.flow_seconds = lap();
    }
    const Raster& image = blend_previous(rgb);
    StipplePlan plan;
    try {
      plan = plan_stipple(image, o.stipple);
    } catch (const InputError&) {
      if (frames == 0) throw;  // nothing to stipple in the first frame: the user should know
      blank_frame(st, grey);   // a white frame later (a fade): no dots, and the video goes on
      return;
    }
    DartThrowingOptions d = stipple_darts(plan, o.stipple);
    d.importance_max = 1;
    d.seed = frame_seed();
    d.progress = {};
    // Frame 0 is filled to dart throwing's usual saturation, later frames with fill_failures: the
    // first set is then as full as a maximal one, and a later fill has only the holes to find.
    d.max_failures = frames == 0 ? DartThrowingOptions{}.max_failures : o.fill_failures;
    d.target_count = kSaturate;
    st.plan_seconds = lap();
    SampleSet fixed(2, 0);
    std::vector<std::uint64_t> fixed_ids;
    if (frames == 0) {
      // The radius whose saturated set has about N samples: a first saturated run at the radius
      // dart throwing derives for N, then that radius scaled by √(count / N) (a saturated set's
      // count goes as 1/r²), which the frame is thrown with.
      w0 = dart_weighted_area(plan.domain, d);
      const double r_try = o.stipple.rho_target * hexagonal_spacing(w0, double(o.stipple.dots));
      DartThrowingOptions trial = d;
      trial.radius = r_try;
      trial.max_failures = 8;  // a quick fill for the count (kTrialFullness of a full one)
      const std::size_t n_try = throw_darts(plan.domain, trial).samples.size();
      r0 = r_try * std::sqrt(double(n_try) / (double(o.stipple.dots) * kTrialFullness));
      d.radius = r0;
    } else {
      st.advected = cur.size();
      fixed.positions = advect(fixed_ids);
      st.left_frame = st.advected - fixed.size();
      d.radius = r0;
      // Remove: conflicts under this frame's metric and radii, the older sample surviving.
      const SampleSet evaluated = evaluate_samples(plan.domain, d, fixed.positions);
      const std::vector<std::size_t> keep = keep_conflict_free(evaluated, d.metric, r0, d.conflict);
      st.removed = fixed.size() - keep.size();
      fixed.keep(keep);
      std::vector<std::uint64_t> kept_ids(keep.size());
      for (std::size_t k = 0; k < keep.size(); ++k) kept_ids[k] = fixed_ids[keep[k]];
      fixed_ids = std::move(kept_ids);
      st.survival = st.advected ? double(fixed.size()) / double(st.advected) : 1.0;
      d.fixed = &fixed;
      st.remove_seconds = lap();
    }
    cur = stipple(plan, d, image, o.stipple);
    st.add_seconds = cur.sampling.seconds;  // throw_darts' own clock; the rest is the dots
    st.dots_seconds = lap() - st.add_seconds;
    st.weighted_area = cur.sampling.weighted_area;
    st.target = std::size_t(std::llround(double(o.stipple.dots) * st.weighted_area / w0));
    st.count = cur.size();
    st.added = st.count - fixed.size();
    st.saturated = cur.sampling.saturated;
    st.rounds = cur.sampling.rounds;
    ids = std::move(fixed_ids);
    for (std::size_t i = ids.size(); i < st.count; ++i) ids.push_back(next_id++);
    st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (o.measure) {
      // Against the frame as it came (not the blended one the stippling saw).
      measure(st, plan, o.temporal_blend > 0 && frames > 0 ? luma(rgb) : plan.grey);
      st.measure_seconds = lap();
    }
    prev_grey = grey;
    stats = st;
    ++frames;
  }

  // The frame the stippling sees: with temporal_blend b > 0, (1 − b)·frame + b·(the previous such
  // frame warped along the flow), the warp pulling each pixel q from q − flow(q) (the flow from
  // t−1 to t, taken as locally constant). Frame 0 and b = 0: the frame itself.
  const Raster& blend_previous(const Raster& rgb) {
    const double b = o.temporal_blend;
    if (!(b > 0) || frames == 0 || blended.width != rgb.width || blended.height != rgb.height ||
        blended.channels != rgb.channels || flow.empty()) {
      blended = rgb;
      return blended;
    }
    Raster next(rgb.width, rgb.height, rgb.channels);
    tbb::parallel_for(0, rgb.height, [&](int y) {
      for (int x = 0; x < rgb.width; ++x) {
        const double px = x + 0.5, py = y + 0.5;
        const double sx = px - flow.at(x, y, 0), sy = py - flow.at(x, y, 1);
        for (int c = 0; c < rgb.channels; ++c)
          next.at(x, y, c) = float((1 - b) * rgb.at(x, y, c) + b * blended.bilinear(sx, sy, c));
      }
    });
    blended = std::move(next);
    return blended;
  }

  // A white frame after the first: every sample goes (nothing to draw), the render is white, and
  // the next frame starts again from dart throwing alone.
  void blank_frame(FrameStats& st, const std::vector<std::uint8_t>& grey) {
    st.advected = cur.size();
    st.removed = cur.size();
    st.survival = st.advected ? 0.0 : 1.0;
    cur.sampling.samples = SampleSet(2, cur.sampling.samples.feature_dim);
    cur.dot_radii.clear();
    cur.dot_colors.clear();
    ids.clear();
    prev_grey = grey;
    prev_render = Raster();
    stats = st;
    ++frames;
  }

  void measure(FrameStats& st, const StipplePlan& plan, const Raster& grey_in) {
    const SampleSet& s = cur.sampling.samples;
    const ConflictRule rule = stipple_conflict(o.stipple);
    const double w_spatial = dart_weighted_area(plan.domain, [&] {
      DartThrowingOptions d = stipple_darts(plan, o.stipple);
      d.metric = BilateralMetric::spatial();
      d.importance_max = 1;
      return d;
    }());
    // The spatial ρ takes the radii as spatial radii: for a bilateral set it shows how much
    // tighter the dots pack in the plane along features.
    st.rho_spatial = video_rho(s, BilateralMetric::spatial(), rule, r0, w_spatial);
    st.rho_bilateral = cur.bilateral.spatial_only()
                           ? st.rho_spatial
                           : video_rho(s, cur.bilateral, rule, r0, st.weighted_area);
    st.rho = cur.bilateral.spatial_only() ? st.rho_spatial : st.rho_bilateral;
    const StippleMeasures m = measure_stipple(cur, grey_in, o.measure_options);
    st.tone_psnr = m.tone_psnr;
    st.edge_fraction = m.edge_fraction;
    st.edge_area_fraction = m.edge_area_fraction;
    render_stipple_luma(cur, render);
    const double sigma =
        std::sqrt(double(width) * height / double(std::max<std::size_t>(1, st.count)));
    if (frames > 0 && !prev_render.empty()) {
      st.flicker = blurred_difference(render, prev_render, sigma);
      st.flicker_input = blurred_difference(grey_in, prev_input, sigma);
    }
    std::swap(prev_render, render);
    prev_input = grey_in;
  }
};

VideoStippler::VideoStippler(const VideoStippleOptions& options)
    : impl_(std::make_unique<Impl>(options)) {}
VideoStippler::~VideoStippler() = default;
void VideoStippler::step(const Raster& rgb, const std::vector<std::uint8_t>& grey) {
  impl_->step(rgb, grey);
}
const StippleResult& VideoStippler::current() const {
  return impl_->cur;
}
const std::vector<std::uint64_t>& VideoStippler::ids() const {
  return impl_->ids;
}
const FrameStats& VideoStippler::stats() const {
  return impl_->stats;
}
double VideoStippler::radius() const {
  return impl_->r0;
}
long long VideoStippler::frames() const {
  return impl_->frames;
}

}  // namespace bbn
