#include "bbn/synthesis/dart_throwing.hpp"

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <cmath>

#include "bbn/analysis/spacing.hpp"
#include "bbn/core/error.hpp"
#include "support/helpers.hpp"

namespace bbn {

namespace {
DartThrowingResult throw_on(const PlanarDomain& d, std::size_t n, double sigma_v,
                            std::uint64_t seed = 1) {
  DartThrowingOptions o;
  o.target_count = n;
  o.metric = BilateralMetric{1.0, sigma_v};
  o.seed = seed;
  return throw_darts(d, o);
}
constexpr double kInf = std::numeric_limits<double>::infinity();
}  // namespace

TEST(DartThrowing, ExactCountAndNoConflictOnTheTorus) {
  const PlanarDomain torus = PlanarDomain::unit_square(true);
  for (std::size_t n : {1u, 2u, 7u, 500u, 3000u}) {
    const auto r = throw_on(torus, n, kInf, n);
    ASSERT_EQ(r.samples.size(), n);
    EXPECT_FALSE(r.saturated);
    if (n > 1) {
      EXPECT_GE(test::min_conflict_ratio(r.samples, BilateralMetric::spatial(), r.radius,
                                         ConflictRule::Mean, true),
                1.0)
          << n;
    }
    for (double p : r.samples.positions) {
      EXPECT_GE(p, 0.0);
      EXPECT_LT(p, 1.0);
    }
  }
}

TEST(DartThrowing, NoBilateralConflictOnFeatureFields) {
  for (auto f : {AnalyticFeature::Step, AnalyticFeature::Ramp, AnalyticFeature::Circle}) {
    const PlanarDomain d = PlanarDomain::analytic(f, false, 256);
    const BilateralMetric m{1.0, 9.0};
    const auto r = throw_on(d, 3000, 9.0);
    ASSERT_EQ(r.samples.size(), 3000u);
    ASSERT_EQ(r.samples.feature_dim, 1);
    EXPECT_GE(test::min_conflict_ratio(r.samples, m, r.radius, ConflictRule::Mean, false), 1.0);
    // Features are the domain's at each position.
    double v;
    d.feature(r.samples.positions[0], r.samples.positions[1], &v);
    EXPECT_DOUBLE_EQ(v, r.samples.features[0]);
  }
}

TEST(DartThrowing, RgbImageDomain) {
  Raster img(64, 48, 3);
  for (int y = 0; y < 48; ++y)
    for (int x = 0; x < 64; ++x) {
      img.at(x, y, 0) = x < 32 ? 0.f : 1.f;
      img.at(x, y, 1) = y < 20 ? 0.2f : 0.8f;
      img.at(x, y, 2) = 0.5f;
    }
  const PlanarDomain d = PlanarDomain::from_raster(img);
  const auto r = throw_on(d, 2000, 9.0);
  ASSERT_EQ(r.samples.size(), 2000u);
  EXPECT_EQ(r.samples.feature_dim, 3);
  EXPECT_GE(test::min_conflict_ratio(r.samples, BilateralMetric{1, 9}, r.radius, ConflictRule::Mean,
                                     false),
            1.0);
  for (std::size_t i = 0; i < r.samples.size(); ++i) {
    EXPECT_LT(r.samples.positions[2 * i], d.width());
    EXPECT_LT(r.samples.positions[2 * i + 1], d.height());
  }
}

TEST(DartThrowing, AdaptiveRadiusRespectsEveryConflictRule) {
  Raster img(128, 128, 1);
  for (int y = 0; y < 128; ++y)
    for (int x = 0; x < 128; ++x) img.at(x, y) = float(x) / 127.f;
  const PlanarDomain d = PlanarDomain::from_raster(img);
  Raster importance(128, 128, 1);
  for (std::size_t i = 0; i < importance.pixels(); ++i) importance.data[i] = 1.f - img.data[i];
  for (auto rule : {ConflictRule::Mean, ConflictRule::Min, ConflictRule::Max}) {
    for (double sv : {kInf, 9.0}) {
      DartThrowingOptions o;
      o.target_count = 2500;
      o.metric = BilateralMetric{1.0, sv};
      o.importance = &importance;
      o.conflict = rule;
      const auto r = throw_darts(d, o);
      ASSERT_EQ(r.samples.size(), 2500u);
      ASSERT_TRUE(r.samples.adaptive());
      EXPECT_GE(test::min_conflict_ratio(r.samples, o.metric, r.radius, rule, false), 1.0)
          << to_string(rule) << " " << sv;
      // Density follows importance: the dark (left) half holds most samples.
      std::size_t left = 0;
      for (std::size_t i = 0; i < r.samples.size(); ++i) left += r.samples.positions[2 * i] < 0.5;
      EXPECT_GT(double(left) / 2500, 0.6) << to_string(rule);
    }
  }
}

TEST(DartThrowing, SameSeedSameOutputAnyThreadCount) {
  const PlanarDomain d = PlanarDomain::analytic(AnalyticFeature::Circle, true, 256);
  const auto a = throw_on(d, 5000, 9.0, 42);
  const auto b = throw_on(d, 5000, 9.0, 42);
  EXPECT_EQ(a.samples.positions, b.samples.positions);
  DartThrowingResult c;
  tbb::task_arena one(1);
  one.execute([&] { c = throw_on(d, 5000, 9.0, 42); });
  EXPECT_EQ(c.threads, 1);
  EXPECT_EQ(a.samples.positions, c.samples.positions);
  const auto other = throw_on(d, 5000, 9.0, 43);
  EXPECT_NE(a.samples.positions, other.samples.positions);
}

// Large enough that the phases run as a wavefront over many bands (one thread: bands of one tile
// row; threads: of four), on the torus (rotating start across the seam) and on the square; σv = ∞
// keeps only the 16-bit cell offsets, which are the output: they must stay inside the domain and
// keep every pair r apart.
TEST(DartThrowing, WavefrontGivesTheSameSamplesOnAnyThreadCount) {
  for (bool torus : {true, false}) {
    const PlanarDomain d = PlanarDomain::unit_square(torus);
    const auto a = throw_on(d, 50000, kInf, 7);
    DartThrowingResult c;
    tbb::task_arena one(1);
    one.execute([&] { c = throw_on(d, 50000, kInf, 7); });
    EXPECT_EQ(a.samples.positions, c.samples.positions) << torus;
    ASSERT_EQ(a.samples.size(), 50000u);
    for (double x : a.samples.positions) {
      EXPECT_GE(x, 0.0);
      EXPECT_LT(x, 1.0);
    }
    EXPECT_EQ(count_conflicts(a.samples, BilateralMetric::spatial(), a.radius, ConflictRule::Mean,
                              {torus, 1, 1}),
              0u);
  }
}

TEST(DartThrowing, RejectsBadParameters) {
  const PlanarDomain d = PlanarDomain::unit_square(false);
  EXPECT_THROW(throw_on(d, 0, 9.0), InputError);
  EXPECT_THROW(throw_on(d, 10, -1.0), InputError);
  EXPECT_THROW(throw_on(d, 10, 0.0), InputError);
  DartThrowingOptions o;
  o.target_count = 10;
  o.radius = std::nan("");
  EXPECT_THROW(throw_darts(d, o), InputError);
}

TEST(DartThrowing, GivenRadiusSaturatesAndSaysSo) {
  DartThrowingOptions o;
  o.target_count = 100000;
  o.radius = 0.05;  // at most a few hundred disks fit
  o.metric = BilateralMetric::spatial();
  const auto r = throw_darts(PlanarDomain::unit_square(true), o);
  EXPECT_TRUE(r.saturated);
  EXPECT_LT(r.samples.size(), 500u);
  EXPECT_GT(r.samples.size(), 250u);  // near maximal: ρ ≈ 0.75 → ~ 0.9 / (√3/2 · 0.05²/0.75²) disks
  EXPECT_GE(test::min_conflict_ratio(r.samples, o.metric, 0.05, ConflictRule::Mean, true), 1.0);
}

TEST(DartThrowing, ClassicPoissonDiskOnTheTorusReachesRho074) {
  const auto r = throw_on(PlanarDomain::unit_square(true), 100000, kInf, 3);
  ASSERT_EQ(r.samples.size(), 100000u);
  const Periodicity torus{true, 1, 1};
  const SpacingReport s = spacing(r.samples, BilateralMetric::spatial(), 1.0, torus);
  EXPECT_GE(s.rho, 0.74);
  EXPECT_LT(s.rho, 0.80);
  EXPECT_GT(s.rho_mean_nn, 0.78);  // white noise: ≈ 0.47
  EXPECT_EQ(
      count_conflicts(r.samples, BilateralMetric::spatial(), r.radius, ConflictRule::Mean, torus),
      0u);
}

TEST(DartThrowing, StepEdgeGathersSamplesAndStaysBlueNoiseAwayFromIt) {
  const PlanarDomain d = PlanarDomain::analytic(AnalyticFeature::Step, false, 1024);
  const std::size_t n = 20000;
  const auto plain = throw_on(d, n, kInf, 5), bil = throw_on(d, n, 9.0, 5);
  const double r = plain.radius;  // spatial conflict radius at σv = ∞
  auto near_edge = [&](const SampleSet& s) {
    std::size_t k = 0;
    for (std::size_t i = 0; i < s.size(); ++i) k += std::abs(s.positions[2 * i] - 0.5) < 2 * r;
    return double(k) / double(s.size());
  };
  const double fp = near_edge(plain.samples), fb = near_edge(bil.samples);
  EXPECT_NEAR(fp, 4 * r, 0.01);  // uniform: the band's area
  EXPECT_GT(fb, 3 * fp) << "plain " << fp << " bilateral " << fb;
  // Away from the edge (> 3r): ordinary blue noise in both, with the same spatial ρ.
  auto away_rho = [&](const SampleSet& s, double rr) {
    SampleSet a(2, 0);
    for (std::size_t i = 0; i < s.size(); ++i)
      if (std::abs(s.positions[2 * i] - 0.5) > 3 * rr) a.push_back(s.position(i), {});
    const double area = 1.0 - 6 * rr;
    return spacing(a, BilateralMetric::spatial(), area);
  };
  const SpacingReport ap = away_rho(plain.samples, r), ab = away_rho(bil.samples, r);
  EXPECT_NEAR(ab.rho, ap.rho, 0.03);
  EXPECT_NEAR(ab.rho_mean_nn, ap.rho_mean_nn, 0.03);
  EXPECT_GE(ab.rho, 0.72);
  // And the bilateral ρ over A_M is what was asked for.
  const SpacingReport sb =
      spacing(bil.samples, BilateralMetric{1, 9}, d.lifted_area(BilateralMetric{1, 9}));
  EXPECT_GE(sb.rho, 0.74);
}

}  // namespace bbn
