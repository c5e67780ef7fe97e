// Anisotropic dart throwing (issue 18): the J̇ field of domain/anisotropy_field.hpp in the conflict
// test and the dart density, checked by brute force, against closed forms and against the
// isotropic runs.
#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <vector>

#include "bbn/core/error.hpp"
#include "bbn/domain/anisotropy_field.hpp"
#include "bbn/synthesis/dart_throwing.hpp"
#include "support/helpers.hpp"

namespace bbn {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Smallest d(s, s') / threshold over all pairs, O(N²), with the pair rule written out here:
// d² = Δpᵀ (M(s) + M(s'))/2 Δp / σp² + |Δv|²/σv², M from `metric_of`.
template <class MetricOf>
double min_anisotropic_ratio(const SampleSet& s, const BilateralMetric& m, double r,
                             ConflictRule rule, bool torus, MetricOf&& metric_of) {
  const std::size_t n = s.size();
  std::vector<std::array<double, 3>> M(n);
  for (std::size_t i = 0; i < n; ++i) metric_of(s.positions[2 * i], s.positions[2 * i + 1], M[i]);
  double worst = kInf;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) {
      double dx = s.positions[2 * i] - s.positions[2 * j];
      double dy = s.positions[2 * i + 1] - s.positions[2 * j + 1];
      if (torus) dx -= std::round(dx), dy -= std::round(dy);
      const double a = (M[i][0] + M[j][0]) / 2, b = (M[i][1] + M[j][1]) / 2;
      const double c = (M[i][2] + M[j][2]) / 2;
      double d2 = (a * dx * dx + 2 * b * dx * dy + c * dy * dy) / (m.sigma_p * m.sigma_p);
      if (!m.spatial_only())
        for (int k = 0; k < s.feature_dim; ++k) {
          const double dv = s.features[i * s.feature_dim + k] - s.features[j * s.feature_dim + k];
          d2 += dv * dv / (m.sigma_v * m.sigma_v);
        }
      const double t = s.adaptive() ? conflict_threshold(rule, s.radius[i], s.radius[j]) : r;
      worst = std::min(worst, std::sqrt(d2) / t);
    }
  return worst;
}

// M = J̇² for J̇ = R(θ) diag(√k, 1/√k) R(θ)ᵀ: R diag(k, 1/k) Rᵀ.
std::array<double, 3> stretch_metric(double k, double theta) {
  const double co = std::cos(theta), si = std::sin(theta);
  return {k * co * co + si * si / k, (k - 1 / k) * co * si, k * si * si + co * co / k};
}

Raster smooth_image(int w, int h) {
  Raster img(w, h, 1);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      img.at(x, y) =
          float(0.5 + 0.4 * std::sin(x * 0.09) * std::cos(y * 0.05) + (x > w / 2 ? 0.1 : 0.0));
  return img;
}

DartThrowingOptions options(std::size_t n, double sv, std::uint64_t seed = 3) {
  DartThrowingOptions o;
  o.target_count = n;
  o.metric = BilateralMetric{1.0, sv};
  o.seed = seed;
  return o;
}

}  // namespace

TEST(AnisotropicDarts, ConstantStretchHasNoPairCloserThanItsThreshold) {
  const PlanarDomain torus = PlanarDomain::unit_square(true);
  for (const double k : {1.5, 3.0, 6.0})
    for (const double theta : {0.0, 0.6}) {
      const auto F = AnisotropyField::constant(k, theta, 1, 1, true);
      auto o = options(2500, kInf);
      o.anisotropy = &F;
      const auto r = throw_darts(torus, o);
      ASSERT_EQ(r.samples.size(), 2500u);
      const auto M = stretch_metric(k, theta);
      const double worst =
          min_anisotropic_ratio(r.samples, o.metric, r.radius, o.conflict, true,
                                [&](double, double, std::array<double, 3>& m) { m = M; });
      EXPECT_GE(worst, 1.0) << k << " " << theta;
      EXPECT_LT(worst, 1.02) << "the closest pair sits at the radius: " << k;
    }
}

TEST(AnisotropicDarts, VaryingFieldsBilateralAndAdaptiveHaveNoConflict) {
  const Raster img = smooth_image(160, 120);
  const PlanarDomain d = PlanarDomain::from_raster(img);
  const auto F = AnisotropyField::rotating(4.0, 160, d.width(), d.height(), false);
  Raster importance(160, 120, 1);
  for (std::size_t i = 0; i < importance.pixels(); ++i) importance.data[i] = 1.1f - img.data[i];
  for (const double sv : {kInf, 0.2})
    for (const bool adaptive : {false, true})
      for (const auto rule : {ConflictRule::Mean, ConflictRule::Max}) {
        if (!adaptive && rule != ConflictRule::Mean) continue;
        auto o = options(2000, sv);
        o.anisotropy = &F;
        o.conflict = rule;
        if (adaptive) o.importance = &importance;
        const auto r = throw_darts(d, o);
        ASSERT_EQ(r.samples.size(), 2000u);
        const double worst = min_anisotropic_ratio(
            r.samples, o.metric, r.radius, rule, false,
            [&](double x, double y, std::array<double, 3>& m) { F.metric(x, y, m.data()); });
        EXPECT_GE(worst, 1.0) << sv << " " << adaptive << " " << to_string(rule);
      }
}

TEST(AnisotropicDarts, IdentityFieldGivesTheIsotropicSamplesBitForBit) {
  const Raster img = smooth_image(200, 150);
  const PlanarDomain d = PlanarDomain::from_raster(img);
  const auto I = AnisotropyField::constant(1.0, 0.0, d.width(), d.height(), false);
  const auto Ipix = AnisotropyField::from_jacobians(
      [] {
        Raster j(200, 150, 3);
        for (std::size_t i = 0; i < j.pixels(); ++i) j.plane(0)[i] = j.plane(2)[i] = 1.f;
        return j;
      }(),
      d.width(), d.height(), false);
  ASSERT_TRUE(I.identity());
  Raster importance(200, 150, 1);
  for (std::size_t i = 0; i < importance.pixels(); ++i) importance.data[i] = 1.f - img.data[i];
  struct Case {
    double sv;
    bool adaptive;
  };
  for (const Case c : {Case{9.0, false}, Case{0.2, false}, Case{0.2, true}, Case{kInf, true}})
    for (const AnisotropyField* F : {&I, &Ipix}) {
      auto o = options(3000, c.sv, 11);
      if (c.adaptive) o.importance = &importance;
      const auto iso = throw_darts(d, o);
      o.anisotropy = F;
      const auto an = throw_darts(d, o);
      EXPECT_EQ(iso.samples.positions, an.samples.positions) << c.sv << " " << c.adaptive;
      EXPECT_EQ(iso.attempts, an.attempts) << c.sv << " " << c.adaptive;
      EXPECT_EQ(iso.radius, an.radius);
    }
}

// Spacing along the two axes of a constant stretch k along x: for each sample, its nearest
// neighbour within a narrow cone around each axis, and that neighbour's offset along the axis
// (brute force on the torus; nearest under the field's own distance |J̇Δp|). The cones are the ±20°
// cones of the transformed space p' = J̇p = (√k x, y/√k), where the set should be isotropic blue
// noise: |dy| ≤ t·k·|dx| around x and |dx| ≤ (t/k)·|dy| around y (t = tan 20°). Then the mean |dy|
// across is k times the mean |dx| along, and in p' both cones measure the same spacing.
TEST(AnisotropicDarts, ConstantStretchSpacingRatioIsTheStretch) {
  const PlanarDomain torus = PlanarDomain::unit_square(true);
  for (const double k : {2.0, 4.0}) {
    const auto F = AnisotropyField::constant(k, 0.0, 1, 1, true);
    auto o = options(4000, kInf, 5);
    o.anisotropy = &F;
    const auto r = throw_darts(torus, o);
    const auto& p = r.samples.positions;
    const std::size_t n = r.samples.size();
    const double cone = std::tan(20 * std::numbers::pi / 180);
    double sx = 0, sy = 0;
    for (std::size_t i = 0; i < n; ++i) {
      double bx = kInf, by = kInf, ax = 0, ay = 0;
      for (std::size_t j = 0; j < n; ++j) {
        if (i == j) continue;
        double dx = p[2 * j] - p[2 * i], dy = p[2 * j + 1] - p[2 * i + 1];
        dx -= std::round(dx), dy -= std::round(dy);
        const double d = std::hypot(dx * std::sqrt(k), dy / std::sqrt(k));  // nearest under J̇
        if (std::abs(dy) <= cone * k * std::abs(dx) && d < bx) bx = d, ax = std::abs(dx);
        if (std::abs(dx) * k <= cone * std::abs(dy) && d < by) by = d, ay = std::abs(dy);
      }
      sx += ax, sy += ay;
    }
    const double ratio = sy / sx;
    EXPECT_NEAR(ratio / k, 1.0, 0.05) << "k " << k << " measured " << ratio;
    std::printf("stretch %g: spacing ratio across/along %.4f\n", k, ratio);
  }
}

TEST(AnisotropicDarts, DensityFollowsTheDeterminant) {
  // A field with det J̇ = 2 on the right half and 1 on the left: twice the lifted area per unit
  // of domain there, so 2/3 of the samples.
  Raster J(64, 64, 3);
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) {
      const float s = x < 32 ? 1.f : float(std::sqrt(2.0));
      J.at(x, y, 0) = s, J.at(x, y, 1) = 0, J.at(x, y, 2) = s;
    }
  const PlanarDomain torus = PlanarDomain::unit_square(true);
  const auto F = AnisotropyField::from_jacobians(J, 1, 1, true);
  auto o = options(6000, kInf);
  o.anisotropy = &F;
  const auto r = throw_darts(torus, o);
  EXPECT_NEAR(r.weighted_area, 1.5, 0.02);
  std::size_t right = 0;
  for (std::size_t i = 0; i < r.samples.size(); ++i) right += r.samples.positions[2 * i] >= 0.5;
  EXPECT_NEAR(double(right) / double(r.samples.size()), 2.0 / 3.0, 0.02);
}

TEST(AnisotropicDarts, SameSeedSameSamplesAnyThreadCount) {
  const Raster img = smooth_image(256, 256);
  const PlanarDomain d = PlanarDomain::from_raster(img, true);
  const auto F = AnisotropyField::rotating(3.0, 256, d.width(), d.height(), true);
  auto o = options(20000, 0.3, 9);
  o.anisotropy = &F;
  const auto a = throw_darts(d, o);
  tbb::task_arena one(1);
  DartThrowingResult b;
  one.execute([&] { b = throw_darts(d, o); });
  EXPECT_EQ(a.samples.positions, b.samples.positions);
}

TEST(AnisotropicDarts, RejectsAFieldThatDoesNotFit) {
  const PlanarDomain d = PlanarDomain::from_raster(smooth_image(64, 48));
  const auto wrong = AnisotropyField::rotating(2.0, 32, d.width(), d.height(), false);
  auto o = options(100, 9.0);
  o.anisotropy = &wrong;
  EXPECT_NE(test::error_of([&] { throw_darts(d, o); }).find("grid is 32x24"), std::string::npos)
      << test::error_of([&] { throw_darts(d, o); });
  const auto torus = AnisotropyField::constant(2.0, 0, d.width(), d.height(), true);
  o.anisotropy = &torus;
  EXPECT_NE(test::error_of([&] { throw_darts(d, o); }).find("toroidal"), std::string::npos);
  EXPECT_NE(test::error_of([] { AnisotropyField::constant(0.5, 0, 1, 1, true); }).find(">= 1"),
            std::string::npos);
  Raster bad(2, 2, 3, 1.f);  // a = b = c = 1: singular
  EXPECT_NE(test::error_of([&] {
              AnisotropyField::from_jacobians(bad, 1, 1, true);
            }).find("pixel (0, 0) is not symmetric positive definite"),
            std::string::npos);
  bad.at(1, 1, 1) = std::numeric_limits<float>::quiet_NaN();
  for (int c = 0; c < 3; ++c) bad.at(0, 0, c) = c == 1 ? 0.f : 1.f;
  bad.at(1, 0, 1) = bad.at(0, 1, 1) = 0.f;
  EXPECT_NE(test::error_of([&] {
              AnisotropyField::from_jacobians(bad, 1, 1, true);
            }).find("pixel (1, 1) is not finite"),
            std::string::npos);
}

}  // namespace bbn
