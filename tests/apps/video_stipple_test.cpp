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
    out.push_back(
        {v.current().sampling.samples.positions, v.ids(), v.current().dot_radii, v.stats()});
    // Independent check of the conflict guarantee on this frame's own distance and radii.
    const SampleSet& s = v.current().sampling.samples;
    EXPECT_EQ(count_conflicts(s, v.current().bilateral, v.radius(), ConflictRule::Mean), 0u)
        << "frame " << t;
  }
  return out;
}

// With and without the temporal blend (the frame mixed with the previous one warped along the
// flow): the motion must come through either way.
class VideoStippleBlend : public ::testing::TestWithParam<double> {};
INSTANTIATE_TEST_SUITE_P(Blend, VideoStippleBlend, ::testing::Values(0.0, 0.5));

TEST_P(VideoStippleBlend, SurvivorsKeepTheirIdsAndMoveWithTheMotion) {
  const double dx = 2.5, dy = -1.5;
  VideoStippleOptions o = small_options(1500);
  o.temporal_blend = GetParam();
  const auto frames = run_sequence(o, 5, dx, dy);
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
    // A translation by (2.5, −1.5) px of a 160×120 frame pushes about 3.5 % of the samples out,
    // and the first frame after frame 0's full fill loses about 7 % more to conflicts (pairs at
    // the threshold, moved by a flow estimated within ~0.1 px); later frames about 2–3 %.
    EXPECT_GT(b.stats.survival, 0.88) << "frame " << t;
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

TEST(VideoStipple, TheGapsAreFilledAtTheDensityOfTheRest) {
  // The dark square grows by 12 % of its side per frame: its darkness, so W_t, goes up, and the
  // new samples must land where it grew. Samples per unit of weighted lifted area (importance ·
  // √det(JᵀJ), summed here over pixels from the domain's own area element and the tone curve, not
  // the sampler's tables) in the ring the square grew into must match the frame's elsewhere.
  const int w = 160, h = 120;
  const double grow = 0.12;
  VideoStippler v(small_options(1500));
  for (int t = 0; t < 5; ++t) {
    const auto f = test::moving_frame(w, h, t, 0, 0, 1.0 + grow * t);
    v.step(f.rgb, f.grey);
  }
  const StippleResult& r = v.current();
  const auto last = test::moving_frame(w, h, 4, 0, 0, 1.0 + grow * 4);
  const Raster importance = stipple_importance(luma(last.rgb), 1.0);
  const double s0 = 0.25 * std::min(w, h), s1 = s0 * (1 + grow * 4);
  auto ring_of = [&](double px, double py) {  // 1: grown into, 0: elsewhere, −1: near a border
    const double m = std::max(std::abs(px - 0.55 * w), std::abs(py - 0.45 * h));
    if (m > s0 / 2 + 2 && m < s1 / 2 - 2) return 1;
    if (m < s0 / 2 - 2 || (m > s1 / 2 + 2 && px > 6 && py > 6 && px < w - 6 && py < h - 6))
      return 0;
    return -1;
  };
  double area[2] = {0, 0}, count[2] = {0, 0};
  const double hpx = r.domain.pixel_size();
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < w; ++i) {
      const int k = ring_of(i + 0.5, j + 0.5);
      if (k < 0) continue;
      const double imp = importance.at(i, j);
      if (!(imp > 0)) continue;
      area[k] += std::max(imp, 1.0 / 64) *
                 r.domain.area_element((i + 0.5) * hpx, (j + 0.5) * hpx, r.bilateral);
    }
  const auto& p = r.sampling.samples.positions;
  for (std::size_t i = 0; i < p.size(); i += 2) {
    const int k = ring_of(p[i] / hpx, p[i + 1] / hpx);
    if (k >= 0) count[k] += 1;
  }
  ASSERT_GT(count[1], 30);
  const double ring = count[1] / area[1], rest = count[0] / area[0];
  EXPECT_NEAR(ring / rest, 1.0, 0.2)
      << "ring " << count[1] << " / " << area[1] << ", rest " << count[0] << " / " << area[0];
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
