// Maximal dart throwing (DartThrowingOptions::maximal, maximal_target; issue 19) on every path of
// the planar run: σv = ∞ with one radius (the fast path) on the torus and the square, bilateral on
// a synthetic image (a step edge and a ramp), adaptive radii (an importance ramp). Oracles, none
// of them the sampler's: dense jittered probes at spacing h/2 with their covering samples found by
// brute force over a grid of the positions; brute-force pair tests; today's default run.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "bbn/analysis/spacing.hpp"
#include "bbn/core/error.hpp"
#include "bbn/domain/anisotropy_field.hpp"
#include "bbn/synthesis/dart_throwing.hpp"
#include "support/helpers.hpp"

namespace bbn {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// 64×64: a vertical step edge at x = 0.5 (0.2 | 0.8) plus a ramp in y (0 … 0.3).
PlanarDomain step_ramp_image() {
  Raster f(64, 64, 1);
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) f.at(x, y, 0) = float((x < 32 ? 0.2 : 0.8) + 0.3 * y / 63.0);
  return PlanarDomain::from_raster(f, false);
}

// An importance ramp in x from 0.25 to 1 on the domain's pixel grid.
Raster ramp_importance(const PlanarDomain& d) {
  Raster I(d.raster_width(), d.raster_height(), 1);
  for (int y = 0; y < I.height; ++y)
    for (int x = 0; x < I.width; ++x) I.at(x, y, 0) = float(0.25 + 0.75 * x / (I.width - 1));
  return I;
}

// The largest probe uncovered by the claim, as a ratio: for every probe x (a jittered lattice of
// spacing `spacing`, domain units, σp = 1) the least over samples s of d(x, s) / (t(x, s) + slack),
// where slack bounds the lifted distance from x to any point y of the square of side h centred at
// x (the square holds a lattice point of any lattice of spacing ≤ h) and t uses the largest r(y)
// there. Maximal at resolution h ⇒ every ratio < 1. Returns the worst ratio.
double worst_uncovered(const PlanarDomain& d, const SampleSet& s, const DartThrowingOptions& o,
                       double r, double h, double spacing) {
  const bool torus = d.toroidal();
  const double W = d.width(), H = d.height(), iv = o.metric.inv_sigma_v();
  const int nv = o.metric.spatial_only() ? 0 : d.feature_dim();
  // Probes, jittered (seeded), and the square's evaluation points: its corners and the crossings
  // of the pixel-centre lines (a bilinear feature is extreme on a rectangle at its corners).
  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> u(0, 1);
  const int nx = int(std::ceil(W / spacing)), ny = int(std::ceil(H / spacing));
  std::vector<double> probes;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const double x = std::min((i + u(rng)) * spacing, std::nextafter(W, 0.0));
      const double y = std::min((j + u(rng)) * spacing, std::nextafter(H, 0.0));
      probes.push_back(x), probes.push_back(y);
    }
  const double ps = d.has_raster() ? d.pixel_size() : 0;
  auto points_of = [&](double c, double lim) {
    std::vector<double> v = {std::max(0.0, c - h / 2),
                             std::min(std::nextafter(lim, 0.0), c + h / 2)};
    if (ps > 0) {
      const double k = std::floor((v[0] / ps) - 0.5) + 1.5;  // the first pixel centre line > v[0]
      if (k * ps < v[1]) v.push_back(k * ps);
    }
    return v;
  };
  // r(y) at the square's points (adaptive), and the features there.
  const std::size_t np = probes.size() / 2;
  std::vector<std::vector<double>> pts(np);
  for (std::size_t p = 0; p < np; ++p)
    for (double y : points_of(probes[2 * p + 1], H))
      for (double x : points_of(probes[2 * p], W)) pts[p].push_back(x), pts[p].push_back(y);
  std::vector<double> flat;
  for (const auto& v : pts) flat.insert(flat.end(), v.begin(), v.end());
  DartThrowingOptions eo = o;
  eo.radius = r;
  const SampleSet at_pts = evaluate_samples(d, eo, flat);
  const SampleSet at_probe = evaluate_samples(d, eo, probes);
  // A grid of the samples, cells wider than any threshold + slack can reach.
  double rmax = r;
  for (double v : s.radius) rmax = std::max(rmax, v);
  const double reach = rmax * 1.5 + h;
  const int gx = std::max(1, int(W / reach)), gy = std::max(1, int(H / reach));
  std::vector<std::vector<std::size_t>> grid(std::size_t(gx) * gy);
  for (std::size_t i = 0; i < s.size(); ++i)
    grid[std::size_t(std::min(gy - 1, int(s.positions[2 * i + 1] / (H / gy)))) * gx +
         std::size_t(std::min(gx - 1, int(s.positions[2 * i] / (W / gx))))]
        .push_back(i);
  double worst = 0;
  std::size_t k = 0;
  for (std::size_t p = 0; p < np; ++p) {
    const double x = probes[2 * p], y = probes[2 * p + 1];
    double slack = 0, ry = 0;
    for (std::size_t q = 0; q < pts[p].size() / 2; ++q, ++k) {
      double d2 = std::pow(pts[p][2 * q] - x, 2) + std::pow(pts[p][2 * q + 1] - y, 2);
      for (int c = 0; c < nv; ++c)
        d2 += std::pow(
            (at_pts.feature(k)[std::size_t(c)] - at_probe.feature(p)[std::size_t(c)]) * iv, 2);
      slack = std::max(slack, std::sqrt(d2));
      if (at_pts.adaptive()) ry = std::max(ry, at_pts.radius[k]);
    }
    if (!at_pts.adaptive()) ry = r;
    double best = kInf;
    const int cx = std::min(gx - 1, int(x / (W / gx))), cy = std::min(gy - 1, int(y / (H / gy)));
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        int jx = cx + dx, jy = cy + dy;
        if (torus) {
          jx = (jx + gx) % gx, jy = (jy + gy) % gy;
        } else if (jx < 0 || jy < 0 || jx >= gx || jy >= gy) {
          continue;
        }
        for (std::size_t e : grid[std::size_t(jy) * gx + jx]) {
          double ddx = s.positions[2 * e] - x, ddy = s.positions[2 * e + 1] - y;
          if (torus) ddx -= W * std::round(ddx / W), ddy -= H * std::round(ddy / H);
          double d2 = ddx * ddx + ddy * ddy;
          for (int c = 0; c < nv; ++c)
            d2 += std::pow(
                (s.feature(e)[std::size_t(c)] - at_probe.feature(p)[std::size_t(c)]) * iv, 2);
          const double t = s.adaptive() ? conflict_threshold(o.conflict, ry, s.radius[e]) : r;
          best = std::min(best, std::sqrt(d2) / (t + slack));
        }
      }
    worst = std::max(worst, best);
  }
  return worst;
}

struct Case {
  const char* name;
  double sigma_v;
  bool adaptive, torus, image;
  double radius, resolution;
};
const Case kCases[] = {
    {"uniform torus", kInf, false, true, false, 0.035, 1.0 / 4},
    {"uniform square", kInf, false, false, false, 0.035, 1.0 / 8},
    {"bilateral image", 0.2, false, false, true, 0.05, 1.0 / 4},
    {"adaptive torus", kInf, true, true, false, 0.03, 1.0 / 4},
};

PlanarDomain domain_of(const Case& c) {
  if (c.image) return step_ramp_image();
  if (c.adaptive) return PlanarDomain::analytic(AnalyticFeature::Ramp, c.torus, 64);  // σv = ∞
  return PlanarDomain::unit_square(c.torus);
}

DartThrowingOptions maximal_options(const Case& c, const Raster* importance) {
  DartThrowingOptions o;
  o.metric = BilateralMetric{1.0, c.sigma_v};
  o.maximal = true;
  o.radius = c.radius;
  o.maximal_resolution = c.resolution;
  o.seed = 5;
  if (c.adaptive) o.importance = importance;
  return o;
}

}  // namespace

// One test per path (each well under 0.5 s).
class MaximalPath : public ::testing::TestWithParam<int> {};

TEST_P(MaximalPath, EveryProbeIsCoveredAndNoPairConflicts) {
  const Case& c = kCases[GetParam()];
  SCOPED_TRACE(c.name);
  const PlanarDomain d = domain_of(c);
  const Raster I = c.adaptive ? ramp_importance(d) : Raster();
  const DartThrowingOptions o = maximal_options(c, &I);
  const DartThrowingResult r = throw_darts(d, o);
  const double h = c.resolution * c.radius;
  EXPECT_DOUBLE_EQ(r.maximal_resolution, h);
  EXPECT_LE(r.gap_samples, r.samples.size());
  EXPECT_GE(test::min_conflict_ratio(r.samples, o.metric, c.radius, o.conflict, c.torus), 1.0);
  EXPECT_LT(worst_uncovered(d, r.samples, o, c.radius, h, h / 2), 1.0);
}
INSTANTIATE_TEST_SUITE_P(MaximalDartThrowing, MaximalPath, ::testing::Range(0, 4));

// The check has teeth: without the gap pass (today's run at the same radius, stopped by its
// failure limit) some probe is uncovered.
TEST(MaximalDartThrowing, TodaysSetAtTheSameRadiusHasGaps) {
  const Case& c = kCases[0];
  const PlanarDomain d = domain_of(c);
  DartThrowingOptions o = maximal_options(c, nullptr);
  o.maximal = false;
  o.target_count = 100000;  // more than fit: the run saturates
  o.max_failures = 2;
  const DartThrowingResult r = throw_darts(d, o);
  ASSERT_TRUE(r.saturated);
  EXPECT_GT(worst_uncovered(d, r.samples, o, c.radius, c.radius / 32, c.radius / 16), 1.0);
}

// Denser and more even than today's default set of the same N: ρ ≥ 0.75 (min distance over the
// hexagonal spacing of N on the area) and a larger mean nearest-neighbour distance.
TEST(MaximalDartThrowing, DenserThanTodaysDefault) {
  const PlanarDomain d = PlanarDomain::unit_square(true);
  DartThrowingOptions o;
  o.metric = BilateralMetric{1.0, kInf};
  o.maximal = true;
  o.radius = 0.03;
  const DartThrowingResult m = throw_darts(d, o);
  const std::size_t n = m.samples.size();
  DartThrowingOptions t;
  t.metric = o.metric;
  t.target_count = n;
  const DartThrowingResult today = throw_darts(d, t);
  ASSERT_EQ(today.samples.size(), n);
  const SpacingReport sm = spacing(m.samples, o.metric, 1.0, Periodicity{true, 1, 1});
  const SpacingReport st = spacing(today.samples, t.metric, 1.0, Periodicity{true, 1, 1});
  EXPECT_GE(sm.rho, 0.75);
  EXPECT_GT(sm.rho_mean_nn, st.rho_mean_nn);
}

TEST(MaximalDartThrowing, TargetCountWithinTolerance) {
  const PlanarDomain d = PlanarDomain::unit_square(true);
  DartThrowingOptions o;
  o.metric = BilateralMetric{1.0, kInf};
  o.maximal_target = 3000;
  o.maximal_tolerance = 0.01;
  const DartThrowingResult r = throw_darts(d, o);
  EXPECT_LE(std::abs(double(r.samples.size()) - 3000.0), 0.01 * 3000);
  EXPECT_GE(r.maximal_runs, 1);
  EXPECT_LE(r.maximal_runs, 6);
  EXPECT_DOUBLE_EQ(r.maximal_resolution, r.radius * o.maximal_resolution);
}

TEST(MaximalDartThrowing, SameBytesOnOneAndTwoThreads) {
  for (const Case& c : kCases) {
    SCOPED_TRACE(c.name);
    const PlanarDomain d = domain_of(c);
    const Raster I = c.adaptive ? ramp_importance(d) : Raster();
    const DartThrowingOptions o = maximal_options(c, &I);
    DartThrowingResult one, two;
    {
      tbb::global_control g(tbb::global_control::max_allowed_parallelism, 1);
      one = throw_darts(d, o);
    }
    {
      tbb::global_control g(tbb::global_control::max_allowed_parallelism, 2);
      two = throw_darts(d, o);
    }
    EXPECT_EQ(one.samples.positions, two.samples.positions);
    EXPECT_EQ(one.gap_samples, two.gap_samples);
  }
}

// Fixed samples stay first and unchanged; the maximal fill around them covers every probe.
TEST(MaximalDartThrowing, FillsAroundFixedSamples) {
  const Case& c = kCases[1];  // σv = ∞ on the square (the fast path)
  const PlanarDomain d = domain_of(c);
  DartThrowingOptions t;
  t.metric = BilateralMetric{1.0, kInf};
  t.radius = c.radius;
  t.target_count = 150;
  const DartThrowingResult start = throw_darts(d, t);
  DartThrowingOptions o = maximal_options(c, nullptr);
  o.fixed = &start.samples;
  const DartThrowingResult r = throw_darts(d, o);
  ASSERT_GT(r.samples.size(), start.samples.size());
  EXPECT_TRUE(std::equal(start.samples.positions.begin(), start.samples.positions.end(),
                         r.samples.positions.begin()));
  EXPECT_GE(test::min_conflict_ratio(r.samples, o.metric, c.radius, o.conflict, false), 1.0);
  const double h = c.resolution * c.radius;
  EXPECT_LT(worst_uncovered(d, r.samples, o, c.radius, h, h / 2), 1.0);
}

// Anisotropic runs go through the same accept test: the identity field J̇ = I gives the isotropic
// maximal set bit for bit (bilateral, where the isotropic run has no path of its own).
TEST(MaximalDartThrowing, IdentityFieldGivesTheIsotropicSet) {
  const Case& c = kCases[2];
  const PlanarDomain d = domain_of(c);
  const DartThrowingOptions o = maximal_options(c, nullptr);
  const AnisotropyField id = AnisotropyField::constant(1, 0, d.width(), d.height(), false);
  DartThrowingOptions a = o;
  a.anisotropy = &id;
  const DartThrowingResult iso = throw_darts(d, o), an = throw_darts(d, a);
  EXPECT_EQ(iso.samples.positions, an.samples.positions);
  EXPECT_GT(an.gap_samples, 0u);
}

TEST(MaximalDartThrowing, RefusesWhatItCannotDo) {
  const PlanarDomain d = PlanarDomain::unit_square(true);
  DartThrowingOptions o;
  o.maximal = true;
  EXPECT_THROW(throw_darts(d, o), InputError);  // no radius, no target
  o.radius = 0.05;
  o.maximal_target = 100;
  EXPECT_THROW(throw_darts(d, o), InputError);  // both
  o.maximal_target = 0;
  o.maximal_resolution = 0;
  EXPECT_THROW(throw_darts(d, o), InputError);
}

}  // namespace bbn
