// Coverage (analysis/coverage.hpp) against independent oracles: brute force over every probe and
// sample pair (wrapped differences, Eq. 1 from the metric), the gaps of a square lattice and of a
// single sample on the torus in closed form, and the refusals.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <numbers>

#include "analysis/point_sets.hpp"
#include "bbn/analysis/coverage.hpp"
#include "bbn/core/error.hpp"
#include "bbn/core/rng.hpp"
#include "support/helpers.hpp"

namespace bbn {
namespace {

struct Brute {
  std::size_t probes = 0;
  double max_gap = 0, max_ratio = 0, coverage = 0;
};

// The documented probes (a lattice of ⌈W/s⌉ × ⌈H/s⌉ cells, one probe uniform in each, row j drawn
// from SplitMix::stream(seed, j), x then y), each compared with every sample.
Brute brute_force(const PlanarDomain& dom, const SampleSet& s, const BilateralMetric& m,
                  const CoverageOptions& o) {
  const double W = dom.width(), H = dom.height();
  const double sp = o.probe_spacing > 0 ? o.probe_spacing : o.radius * m.sigma_p / 8;
  const auto nx = std::size_t(std::ceil(W / sp)), ny = std::size_t(std::ceil(H / sp));
  const bool features = !m.spatial_only() && dom.feature_dim() > 0;
  const bool adaptive = s.adaptive() || bool(o.probe_radius);
  Brute b;
  std::size_t covered = 0;
  std::vector<double> v(std::size_t(dom.feature_dim()) + 1), dv(v.size());
  for (std::size_t j = 0; j < ny; ++j) {
    SplitMix rng = SplitMix::stream(o.seed, j);
    for (std::size_t i = 0; i < nx; ++i) {
      const double x = (double(i) + rng.uniform()) * (W / double(nx));
      const double y = (double(j) + rng.uniform()) * (H / double(ny));
      if (features) dom.feature(x, y, v.data());
      const double rx = o.probe_radius ? o.probe_radius(x, y) : o.radius;
      double nearest = HUGE_VAL, ratio = HUGE_VAL;
      for (std::size_t k = 0; k < s.size(); ++k) {
        const double dp[2] = {dom.delta_x(x, s.positions[2 * k]),
                              dom.delta_y(y, s.positions[2 * k + 1])};
        for (int c = 0; c < s.feature_dim && features; ++c) dv[c] = v[c] - s.feature(k)[c];
        const double d = m.distance(dp, {dv.data(), features ? std::size_t(s.feature_dim) : 0});
        const double rs = s.adaptive() ? s.radius[k] : o.radius;
        const double t = adaptive ? conflict_threshold(o.conflict, rx, rs) : o.radius;
        nearest = std::min(nearest, d);
        ratio = std::min(ratio, d / t);
      }
      b.max_gap = std::max(b.max_gap, nearest);
      b.max_ratio = std::max(b.max_ratio, ratio);
      covered += ratio < 1;
      ++b.probes;
    }
  }
  b.coverage = double(covered) / double(b.probes);
  return b;
}

void expect_matches_brute_force(const PlanarDomain& dom, const SampleSet& s,
                                const BilateralMetric& m, const CoverageOptions& o) {
  const CoverageReport r = coverage(dom, s, m, o);
  const Brute b = brute_force(dom, s, m, o);
  EXPECT_EQ(r.probes, b.probes);
  EXPECT_NEAR(r.max_gap, b.max_gap, 1e-12 * b.max_gap);
  EXPECT_NEAR(r.max_gap_ratio, b.max_ratio, 1e-12 * b.max_ratio);
  EXPECT_EQ(r.coverage, b.coverage);
  EXPECT_GT(b.coverage, 0.05);  // the sets are neither empty of gaps nor all gap
  EXPECT_LT(b.coverage, 0.999);
}

// A 12×12 raster: a step between two tones with a vertical ramp, grey or RGB.
PlanarDomain small_image(bool toroidal, int channels) {
  Raster r(12, 12, channels);
  for (int c = 0; c < channels; ++c)
    for (int y = 0; y < 12; ++y)
      for (int x = 0; x < 12; ++x) r.at(x, y, c) = float((x < 6 ? 0.1 : 0.8) + 0.015 * y * (c + 1));
  return PlanarDomain::from_raster(r, toroidal);
}

// Random samples of the domain carrying the domain's features at their positions (as samplers
// store them).
SampleSet samples_on(const PlanarDomain& dom, std::size_t n, std::uint64_t seed,
                     double x_extent = 1) {
  Rng rng(seed);
  SampleSet s(2, dom.feature_dim());
  std::vector<double> v(std::size_t(dom.feature_dim()) + 1);
  for (std::size_t i = 0; i < n; ++i) {
    const double p[2] = {rng.uniform() * dom.width() * x_extent, rng.uniform() * dom.height()};
    dom.feature(p[0], p[1], v.data());
    s.push_back(p, {v.data(), std::size_t(dom.feature_dim())});
  }
  return s;
}

TEST(Coverage, MatchesBruteForceSpatialTorusAndSquare) {
  const SampleSet s = testing::white_noise(200, 7);
  CoverageOptions o;
  o.radius = 0.06;
  o.probe_spacing = 0.0125;
  for (bool torus : {true, false})
    expect_matches_brute_force(PlanarDomain::unit_square(torus), s, BilateralMetric::spatial(), o);
}

TEST(Coverage, MatchesBruteForceAcrossAHalfEmptyTorus) {
  // Samples only in x < 0.25: the gaps (up to ~0.38) exceed the first ghost margin, which must
  // widen for the distances across the wrap to stay right.
  const PlanarDomain dom = PlanarDomain::unit_square(true);
  const SampleSet s = samples_on(dom, 150, 3, 0.25);
  CoverageOptions o;
  o.radius = 0.08;
  o.probe_spacing = 0.0125;
  expect_matches_brute_force(dom, s, BilateralMetric::spatial(), o);
}

TEST(Coverage, MatchesBruteForceBilateralOnASmallImage) {
  for (bool torus : {true, false})
    for (int channels : {1, 3}) {
      const PlanarDomain dom = small_image(torus, channels);
      const SampleSet s = samples_on(dom, 150, 11 + channels);
      CoverageOptions o;
      o.radius = 0.2;
      o.seed = 5;
      const BilateralMetric m{0.5, 0.3};  // default spacing r·σp/8: 0.0125
      SCOPED_TRACE(::testing::Message() << "torus " << torus << " channels " << channels);
      expect_matches_brute_force(dom, s, m, o);
    }
}

TEST(Coverage, MatchesBruteForceWithAdaptiveRadii) {
  const auto r_of = [](double x, double y) { return 0.03 + 0.06 * x + 0.02 * y; };
  for (ConflictRule rule : {ConflictRule::Mean, ConflictRule::Min, ConflictRule::Max})
    for (bool torus : {true, false}) {
      const PlanarDomain dom = small_image(torus, 1);
      SampleSet s = samples_on(dom, 150, 21);
      for (std::size_t i = 0; i < s.size(); ++i)
        s.radius.push_back(r_of(s.positions[2 * i], s.positions[2 * i + 1]));
      CoverageOptions o;
      o.radius = 0.11;
      o.probe_radius = r_of;
      o.conflict = rule;
      o.probe_spacing = 0.0125;
      SCOPED_TRACE(::testing::Message() << "rule " << to_string(rule) << " torus " << torus);
      expect_matches_brute_force(dom, s, BilateralMetric{1, 0.4}, o);
    }
}

TEST(Coverage, SameNumbersOnAnyNumberOfThreads) {
  const PlanarDomain dom = small_image(true, 1);
  const SampleSet s = samples_on(dom, 300, 4);
  CoverageOptions o;
  o.radius = 0.07;
  o.probe_spacing = 0.004;
  const CoverageReport all = coverage(dom, s, BilateralMetric{1, 0.3}, o);
  CoverageReport one;
  {
    tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 1);
    one = coverage(dom, s, BilateralMetric{1, 0.3}, o);
  }
  EXPECT_EQ(all.max_gap, one.max_gap);
  EXPECT_EQ(all.max_gap_ratio, one.max_gap_ratio);
  EXPECT_EQ(all.coverage, one.coverage);
  EXPECT_EQ(all.worst_x, one.worst_x);
  EXPECT_EQ(all.worst_y, one.worst_y);
}

// The area of the disc of radius r inside the square of side a centred on it (a/2 ≤ r ≤ a/√2):
// the disc less its four segments beyond the sides.
double disc_in_square(double r, double a) {
  const double h = a / 2;
  if (r <= h) return std::numbers::pi * r * r;
  return std::numbers::pi * r * r - 4 * (r * r * std::acos(h / r) - h * std::sqrt(r * r - h * h));
}

TEST(Coverage, SquareLatticeOnTheTorusClosedForms) {
  // Samples at the centres of k × k cells of side a: every Voronoi cell is a square, the farthest
  // points its corners at a/√2, and the covered fraction for radius r that of the disc inside the
  // square.
  const int k = 8;
  const double a = 1.0 / k, gap = a / std::sqrt(2.0), s = a / 40;
  const SampleSet lattice = testing::grid(k, false);
  const PlanarDomain torus = PlanarDomain::unit_square(true);
  CoverageOptions o;
  o.probe_spacing = s;
  o.radius = gap * 1.001;
  const CoverageReport above = coverage(torus, lattice, BilateralMetric::spatial(), o);
  EXPECT_LE(above.max_gap, gap * (1 + 1e-12));
  EXPECT_GE(above.max_gap, gap - std::sqrt(2.0) * s);  // a probe lies within a cell of a corner
  EXPECT_EQ(above.coverage, 1.0);
  EXPECT_LT(above.max_gap_ratio, 1.0);
  EXPECT_NEAR(above.max_gap_ratio, above.max_gap / o.radius, 1e-15);
  EXPECT_EQ(above.probes, std::size_t(40 * k) * std::size_t(40 * k));
  for (double f : {0.4, 0.65, 0.69}) {  // r ≤ a/2 (1 − πr²/a²) and between a/2 and a/√2
    o.radius = f * a;
    const CoverageReport below = coverage(torus, lattice, BilateralMetric::spatial(), o);
    const double uncovered = 1 - disc_in_square(o.radius, a) / (a * a);
    EXPECT_NEAR(1 - below.coverage, uncovered, 0.003) << f;
    EXPECT_GT(below.max_gap_ratio, 1.0);
    EXPECT_EQ(below.max_gap, above.max_gap);  // the probes do not depend on the radius here
  }
  EXPECT_NEAR(disc_in_square(0.4 * a, a), std::numbers::pi * 0.16 * a * a, 1e-18);
}

TEST(Coverage, OneSampleOnATorusFarthestPointIsHalfTheDiagonal) {
  // A 2:1 torus (W = √2, H = 1/√2): the nearest image of the sample is never farther than
  // (W/2, H/2) in each axis, reached at the opposite point.
  const PlanarDomain dom = PlanarDomain::pixel_grid(2, 1, true);
  SampleSet one(2, 0);
  one.positions = {0.3, 0.2};
  CoverageOptions o;
  o.radius = 0.3;
  o.probe_spacing = 0.004;
  const CoverageReport r = coverage(dom, one, BilateralMetric::spatial(), o);
  const double half_diagonal = std::hypot(dom.width(), dom.height()) / 2;
  EXPECT_LE(r.max_gap, half_diagonal * (1 + 1e-12));
  EXPECT_GE(r.max_gap, half_diagonal - std::sqrt(2.0) * o.probe_spacing);
  EXPECT_NEAR(dom.delta_x(r.worst_x, 0.3 + dom.width() / 2), 0, 2 * o.probe_spacing);
  EXPECT_NEAR(dom.delta_y(r.worst_y, 0.2 + dom.height() / 2), 0, 2 * o.probe_spacing);
  // The covered fraction is that of the disc of radius 0.3 in the 2:1 torus (it fits inside).
  EXPECT_NEAR(r.coverage, std::numbers::pi * 0.09 / dom.area(), 0.003);
}

TEST(Coverage, BadInputRefusedWithAMessage) {
  const PlanarDomain dom = PlanarDomain::unit_square(true);
  const SampleSet s = testing::white_noise(20, 1);
  const BilateralMetric m = BilateralMetric::spatial();
  auto run = [&](CoverageOptions o, const SampleSet& set) {
    return test::error_of([&] { coverage(dom, set, m, o); });
  };
  CoverageOptions o;
  o.radius = 0.1;
  EXPECT_NE(run(o, SampleSet(2, 0)).find("the sample set is empty"), std::string::npos);
  for (double r : {0.0, -1.0, std::nan(""), HUGE_VAL}) {
    o.radius = r;
    EXPECT_NE(run(o, s).find("the radius must be positive"), std::string::npos) << r;
  }
  o.radius = 0.1;
  o.probe_spacing = -0.01;
  EXPECT_NE(run(o, s).find("the probe spacing must be 0"), std::string::npos);
  o.probe_spacing = 0;
  o.radius = 1e-5;  // spacing 1.25e-6: 6.4e11 probes
  EXPECT_NE(run(o, s).find("more than 2e+08"), std::string::npos);
  o.radius = 0.1;
  SampleSet bad_radii = s;
  bad_radii.radius = {0.1, 0.2};
  EXPECT_NE(run(o, bad_radii).find("2 radii for 20 samples"), std::string::npos);
  o.probe_radius = [](double x, double) { return x - 0.5; };
  EXPECT_NE(run(o, s).find("the probe radius r(x) must be positive"), std::string::npos);
  o.probe_radius = {};
  const PlanarDomain grey = small_image(false, 1);
  EXPECT_NE(test::error_of([&] {
              coverage(grey, s, BilateralMetric{1, 0.3}, o);
            }).find("the samples have 0 feature values but the domain has 1"),
            std::string::npos);
  SampleSet surface(3, 0);
  surface.positions = {0, 0, 0};
  EXPECT_NE(run(o, surface).find("3-D positions"), std::string::npos);
}

}  // namespace
}  // namespace bbn
