// The video stylizer: advect, remove, add, dots (see include/bbn/apps/video_stipple.hpp).
#include "bbn/apps/video_stipple.hpp"

#include <fmt/format.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "bbn/core/error.hpp"

namespace bbn {

struct VideoStippler::Impl {
  VideoStippleOptions o;
  TemporalStippler ts;
  FrameMeasurer measurer;
  FrameStats stats;
  long long frames = 0;
  int width = 0, height = 0;
  std::vector<std::uint8_t> prev_grey;
  Raster flow, blended;
  OpticalFlow of;

  explicit Impl(const VideoStippleOptions& opt)
      : o(opt), ts(opt.stipple, opt.fill_failures), measurer(opt.measure_options), of(opt.flow) {}

  // Moves every sample of `cur` with the flow; returns the positions that stay in the frame and
  // the ids that go with them.
  std::vector<double> advect(std::vector<std::uint64_t>& kept_ids) {
    const StippleResult& cur = ts.current();
    const std::vector<std::uint64_t>& ids = ts.ids();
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
    st.plan_seconds = lap();
    if (frames == 0) {
      ts.first(plan, image, st);
    } else {
      st.advected = ts.current().size();
      std::vector<std::uint64_t> moved_ids;
      std::vector<double> moved = advect(moved_ids);
      st.remove_seconds = lap();  // the advection; next() adds the removal's time
      ts.next(plan, image, std::move(moved), std::move(moved_ids), st);
    }
    lap();
    st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (o.measure) {
      // Against the frame as it came (not the blended one the stippling saw).
      // Both tone-adjusted as the stippling's (plan.grey is).
      Raster toned;
      measurer.measure(st, plan, ts.current(), o.stipple, ts.radius(),
                       o.temporal_blend > 0 && frames > 0
                           ? luma(toned_image(rgb, o.stipple.tone, toned))
                           : plan.grey);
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
    st.advected = ts.current().size();
    st.removed = st.advected;
    st.survival = st.advected ? 0.0 : 1.0;
    ts.clear();
    prev_grey = grey;
    measurer.reset();
    stats = st;
    ++frames;
  }
};

VideoStippler::VideoStippler(const VideoStippleOptions& options)
    : impl_(std::make_unique<Impl>(options)) {}
VideoStippler::~VideoStippler() = default;
void VideoStippler::step(const Raster& rgb, const std::vector<std::uint8_t>& grey) {
  impl_->step(rgb, grey);
}
const StippleResult& VideoStippler::current() const {
  return impl_->ts.current();
}
const std::vector<std::uint64_t>& VideoStippler::ids() const {
  return impl_->ts.ids();
}
const FrameStats& VideoStippler::stats() const {
  return impl_->stats;
}
double VideoStippler::radius() const {
  return impl_->ts.radius();
}
long long VideoStippler::frames() const {
  return impl_->frames;
}

}  // namespace bbn
