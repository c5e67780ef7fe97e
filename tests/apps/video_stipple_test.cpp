// The video stylizer on synthetic sequences with a known motion: ids persist and move with the
// motion, no frame has a conflicting pair (checked by the analysis layer's k-d tree, not the
// sampler's grid), a static scene keeps its samples, the count follows the weighted lifted area,
// and the same seed gives the same bytes whatever the thread count.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "bbn/analysis/spacing.hpp"
#include "bbn/apps/video_stipple.hpp"
#include "bbn/core/error.hpp"
#include "support/video_frames.hpp"

namespace bbn {
namespace {

VideoStippleOptions small_options(std::size_t n, StippleMetric metric = StippleMetric::Bilateral) {
  VideoStippleOptions o;
  o.stipple.dots = n;
  o.stipple.metric = metric;
  o.stipple.sigma_v = metric == StippleMetric::Bilateral ? 9.0 : INFINITY;
  o.stipple.seed = 7;
  return o;
}

struct Frame {
  std::vector<double> positions;
  std::vector<std::uint64_t> ids;
  std::vector<float> radii;
  FrameStats stats;
};

std::vector<Frame> run_sequence(const VideoStippleOptions& o, int frames, double dx, double dy,
                                int w = 160, int h = 120, double grow = 0) {
  VideoStippler v(o);
  std::vector<Frame> out;
  for (int t = 0; t < frames; ++t) {
    const auto f = test::moving_frame(w, h, t, dx, dy, 1.0 + grow * t);
    v.step(f.rgb, f.grey);
    out.push_back({v.current().sampling.samples.positions, v.ids(), v.current().dot_radii,
                   v.stats()});
    // Independent check of the conflict guarantee on this frame's own distance and radii.
    const SampleSet& s = v.current().sampling.samples;
    EXPECT_EQ(count_conflicts(s, v.current().bilateral, v.radius(), ConflictRule::Mean), 0u)
        << "frame " << t;
  }
  return out;
}

TEST(VideoStipple, SurvivorsKeepTheirIdsAndMoveWithTheMotion) {
  const double dx = 2.5, dy = -1.5;
  const auto frames = run_sequence(small_options(1500), 5, dx, dy);
  const double h = 1.0 / std::sqrt(160.0 * 120.0);  // pixel size in normalised coordinates
  for (std::size_t t = 1; t < frames.size(); ++t) {
    const Frame &a = frames[t - 1], &b = frames[t];
    std::map<std::uint64_t, std::size_t> where;
    for (std::size_t i = 0; i < a.ids.size(); ++i) where[a.ids[i]] = i;
    // Ids are unique and ascending (older first), new ids above every old one.
    EXPECT_TRUE(std::is_sorted(b.ids.begin(), b.ids.end()));
    EXPECT_EQ(std::adjacent_find(b.ids.begin(), b.ids.end()), b.ids.end());
    std::vector<double> err;
    std::size_t kept = 0;
    for (std::size_t i = 0; i < b.ids.size(); ++i) {
      const auto it = where.find(b.ids[i]);
      if (it == where.end()) continue;
      ++kept;
      const double mx = (b.positions[2 * i] - a.positions[2 * it->second]) / h;
      const double my = (b.positions[2 * i + 1] - a.positions[2 * it->second + 1]) / h;
      err.push_back(std::hypot(mx - dx, my - dy));
    }
    EXPECT_EQ(kept, b.stats.advected - b.stats.left_frame - b.stats.removed);
    EXPECT_NEAR(b.stats.survival, double(kept) / double(a.ids.size()), 1e-12);
    // A translation by (2.5, −1.5) px of a 160×120 frame pushes about 3 % of the samples out.
    EXPECT_GT(b.stats.survival, 0.9) << "frame " << t;
    std::sort(err.begin(), err.end());
    ASSERT_FALSE(err.empty());
    EXPECT_LT(err[err.size() / 2], 0.25) << "median displacement error, frame " << t;
    EXPECT_LT(err[err.size() * 9 / 10], 0.75) << "90th percentile, frame " << t;
  }
}

TEST(VideoStipple, AStaticSceneKeepsItsSamples) {
  const auto frames = run_sequence(small_options(1200), 4, 0, 0);
  for (std::size_t t = 1; t < frames.size(); ++t) {
    EXPECT_GE(frames[t].stats.survival, 0.995) << "frame " << t;
    EXPECT_LE(frames[t].stats.added, frames[t].stats.count / 100 + 2) << "frame " << t;
  }
}

TEST(VideoStipple, TheGapsAreFilledAtTheDensityOfAFreshRun) {
  // The dark square grows by 12 % of its side per frame: the darkness, so W_t, goes up, the count
  // follows (the radius is fixed), and the new samples must land where the square grew, as densely
  // as a fresh run of the last frame at the same radius and count puts them there.
  const int w = 160, h = 120;
  const double grow = 0.12;
  const auto frames = run_sequence(small_options(1500), 5, 0, 0, w, h, grow);
  EXPECT_GT(frames.back().stats.weighted_area, 1.1 * frames[0].stats.weighted_area);
  EXPECT_GT(frames.back().stats.count, frames[0].stats.count * 108 / 100);
  // The fresh run: the last frame stippled from scratch with the video's radius and count.
  const auto last = test::moving_frame(w, h, 4, 0, 0, 1.0 + grow * 4);
  VideoStippleOptions o = small_options(1500);
  VideoStippler v(o);  // frame 0 alone: the radius the video ran with
  const auto first = test::moving_frame(w, h, 0, 0, 0);
  v.step(first.rgb, first.grey);
  const StipplePlan plan = plan_stipple(last.rgb, o.stipple);
  DartThrowingOptions d = stipple_darts(plan, o.stipple);
  d.importance_max = 1;
  d.radius = v.radius();
  d.target_count = frames.back().stats.count;
  d.seed = 99;
  const StippleResult fresh = stipple(plan, d, last.rgb, o.stipple);
  // The ring the square grew into (scene coordinates of moving_frame: side 0.25·min(w, h)·scale
  // about (0.55 w, 0.45 h)), one pixel inside its old and new borders.
  const double s0 = 0.25 * std::min(w, h), s1 = s0 * (1 + grow * 4);
  const double px = 1.0 / std::sqrt(double(w) * h);
  auto in_ring = [&](double x, double y) {
    const double dx = std::abs(x / px - 0.55 * w), dy = std::abs(y / px - 0.45 * h);
    const double m = std::max(dx, dy);
    return m > s0 / 2 + 1 && m < s1 / 2 - 1;
  };
  auto count_ring = [&](const std::vector<double>& p) {
    std::size_t c = 0;
    for (std::size_t i = 0; i < p.size(); i += 2) c += in_ring(p[i], p[i + 1]);
    return double(c);
  };
  const double video = count_ring(frames.back().positions);
  const double oracle = count_ring(fresh.sampling.samples.positions);
  ASSERT_GT(oracle, 30);
  EXPECT_NEAR(video, oracle, 0.15 * oracle) << "samples in the ring the square grew into";
}

TEST(VideoStipple, SameSeedSameBytesWhateverTheThreads) {
  std::vector<Frame> one, two;
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
    one = run_sequence(small_options(900), 3, 1.7, 0.6);
  }
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
    two = run_sequence(small_options(900), 3, 1.7, 0.6);
  }
  ASSERT_EQ(one.size(), two.size());
  for (std::size_t t = 0; t < one.size(); ++t) {
    EXPECT_EQ(one[t].positions, two[t].positions) << "frame " << t;
    EXPECT_EQ(one[t].ids, two[t].ids) << "frame " << t;
    EXPECT_EQ(one[t].radii, two[t].radii) << "frame " << t;
  }
}

TEST(VideoStipple, TheAdaptiveBaselineRunsTheSamePipeline) {
  const auto frames = run_sequence(small_options(1200, StippleMetric::Adaptive), 3, 1.0, 1.0);
  for (std::size_t t = 1; t < frames.size(); ++t) EXPECT_GT(frames[t].stats.survival, 0.9);
}

TEST(VideoStipple, AFrameOfAnotherSizeIsRefused) {
  VideoStippler v(small_options(500));
  const auto a = test::moving_frame(80, 60, 0, 0, 0);
  const auto b = test::moving_frame(64, 60, 1, 0, 0);
  v.step(a.rgb, a.grey);
  try {
    v.step(b.rgb, b.grey);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("frame 1 is 64×60 but the video started at 80×60"),
              std::string::npos)
        << e.what();
  }
}

TEST(VideoStipple, NormalisedRhoOfAUniformGridIsItsRho) {
  // A square lattice of spacing a in the unit square: d_min = a, N = 1/a², so the usual ρ is
  // a / hexagonal_spacing(1, N) = √(√3/2) ≈ 0.9306 — and video_rho without radii must say the same.
  SampleSet s(2, 0);
  const int k = 20;
  for (int j = 0; j < k; ++j)
    for (int i = 0; i < k; ++i) s.push_back(std::vector<double>{(i + 0.5) / k, (j + 0.5) / k}, {});
  double mean = 0;
  const double rho = video_rho(s, BilateralMetric::spatial(), ConflictRule::Mean, 0.05, 1.0, &mean);
  EXPECT_NEAR(rho, std::sqrt(std::sqrt(3.0) / 2), 1e-9);
  EXPECT_NEAR(mean, rho, 1e-9);
  // With every radius equal to r0 the ratio changes nothing either.
  s.radius.assign(s.size(), 0.05);
  EXPECT_NEAR(video_rho(s, BilateralMetric::spatial(), ConflictRule::Mean, 0.05, 1.0), rho, 1e-9);
  // Radii twice r0 halve the normalised spacing.
  s.radius.assign(s.size(), 0.1);
  EXPECT_NEAR(video_rho(s, BilateralMetric::spatial(), ConflictRule::Mean, 0.05, 1.0), rho / 2,
              1e-9);
}

TEST(VideoStipple, BlurredDifferenceIsZeroForEqualFramesAndTheOffsetOfAShiftedTone) {
  // Identical rasters: 0. A raster against itself plus a constant c: c (a blur keeps constants).
  Raster a(40, 30, 1, 0.25f), b(40, 30, 1, 0.25f);
  EXPECT_EQ(blurred_difference(a, b, 3.0), 0.0);
  for (float& v : b.data) v += 0.5f;
  EXPECT_NEAR(blurred_difference(a, b, 3.0), 0.5, 1e-6);
  EXPECT_THROW(blurred_difference(a, Raster(39, 30, 1), 1.0), InputError);
}

}  // namespace
}  // namespace bbn
