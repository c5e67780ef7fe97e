// ρ on surfaces (issue #12): samples with 3-D positions and unit normals as features, measured by
// spacing(), nearest_neighbours() and count_conflicts() against O(N²) brute force in R³ / the
// lifted R⁶, and a hexagonal lattice of known spacing on a tilted plane (ρ = 1 in closed form).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "bbn/analysis/spacing.hpp"
#include "bbn/core/error.hpp"

namespace bbn {
namespace {

using Eigen::Vector3d;

// N points on a wavy height field z = 0.1·sin(2πx)·cos(2πy) over [0,1]², with its unit normals:
// a genuinely 3-D set whose normals vary.
SampleSet wavy_samples(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  const double pi2 = 2 * std::acos(-1.0);
  SampleSet s(3, 3);
  for (std::size_t i = 0; i < n; ++i) {
    const double x = u(rng), y = u(rng);
    const double z = 0.1 * std::sin(pi2 * x) * std::cos(pi2 * y);
    const double zx = 0.1 * pi2 * std::cos(pi2 * x) * std::cos(pi2 * y);
    const double zy = -0.1 * pi2 * std::sin(pi2 * x) * std::sin(pi2 * y);
    const Vector3d nrm = Vector3d(-zx, -zy, 1).normalized();
    const double p[3] = {x, y, z}, v[3] = {nrm[0], nrm[1], nrm[2]};
    s.push_back(p, v);
  }
  return s;
}

// Brute force: d² = |Δp|²/σp² + |Δn|²/σv² (Eq. 1), σv = ∞ dropping the normals.
double d2(const SampleSet& s, std::size_t i, std::size_t j, double sp, double sv) {
  double a = 0, b = 0;
  for (int k = 0; k < 3; ++k) {
    a += (s.positions[3 * i + k] - s.positions[3 * j + k]) *
         (s.positions[3 * i + k] - s.positions[3 * j + k]);
    b += (s.features[3 * i + k] - s.features[3 * j + k]) *
         (s.features[3 * i + k] - s.features[3 * j + k]);
  }
  return a / (sp * sp) + (std::isinf(sv) ? 0.0 : b / (sv * sv));
}

std::vector<double> brute_nearest(const SampleSet& s, double sp, double sv) {
  std::vector<double> out(s.size(), std::numeric_limits<double>::infinity());
  for (std::size_t i = 0; i < s.size(); ++i)
    for (std::size_t j = 0; j < s.size(); ++j)
      if (i != j) out[i] = std::min(out[i], std::sqrt(d2(s, i, j, sp, sv)));
  return out;
}

TEST(SurfaceSpacing, NearestDistancesAndRhoMatchBruteForce) {
  const SampleSet s = wavy_samples(700, 5);
  const double inf = std::numeric_limits<double>::infinity();
  for (const auto& [sp, sv] : {std::pair{1.0, inf}, std::pair{1.0, 0.3}, std::pair{0.5, 0.1}}) {
    const BilateralMetric m{sp, sv};
    const std::vector<double> brute = brute_nearest(s, sp, sv);
    const std::vector<double> q = lift_samples(s, m);
    ASSERT_EQ(q.size(), s.size() * (std::isinf(sv) ? 3 : 6));
    const NearestNeighbours nn = nearest_neighbours(q, std::isinf(sv) ? 3 : 6);
    double dmin = inf, mean = 0;
    for (std::size_t i = 0; i < s.size(); ++i) {
      EXPECT_NEAR(nn.distance[i], brute[i], 1e-12) << i << " σv " << sv;
      dmin = std::min(dmin, brute[i]), mean += brute[i] / double(s.size());
    }
    // ρ of a 2-manifold: d_max = √(2A/(√3 N)) whatever the embedding dimension (3 or 6).
    const double area = 1.7;
    const SpacingReport r = spacing(s, m, area);
    const double dmax = std::sqrt(2 * area / (std::sqrt(3.0) * double(s.size())));
    EXPECT_NEAR(r.d_max, dmax, 1e-15);
    EXPECT_NEAR(r.d_min, dmin, 1e-12);
    EXPECT_NEAR(r.rho, dmin / dmax, 1e-10);
    EXPECT_NEAR(r.rho_mean_nn, mean / dmax, 1e-10);
  }
  // The normals matter: a small σv spreads the lifted points, so the bilateral d_min is larger.
  EXPECT_GT(spacing(s, {1.0, 0.1}, 1.0).d_min, spacing(s, BilateralMetric::spatial(), 1.0).d_min);
}

TEST(SurfaceSpacing, ConflictCountsMatchBruteForce) {
  const SampleSet s = wavy_samples(600, 9);
  const double inf = std::numeric_limits<double>::infinity();
  for (const auto& [sp, sv] : {std::pair{1.0, inf}, std::pair{1.0, 0.4}}) {
    const BilateralMetric m{sp, sv};
    const std::vector<double> nn = brute_nearest(s, sp, sv);
    std::vector<double> sorted = nn;
    std::sort(sorted.begin(), sorted.end());
    // Radii around the nearest-distance distribution (few to many conflicting pairs), between
    // two realised distances so that no pair sits on the boundary (asserted).
    for (const std::size_t k : {30, 300, 560}) {
      const double r = 0.5 * (sorted[k] + sorted[k + 3]);
      std::size_t brute = 0;
      for (std::size_t i = 0; i < s.size(); ++i)
        for (std::size_t j = i + 1; j < s.size(); ++j) {
          const double e = d2(s, i, j, sp, sv);
          ASSERT_GT(std::abs(e - r * r), 1e-9 * r * r);
          brute += e < r * r;
        }
      ASSERT_GT(brute, 0u);
      EXPECT_EQ(count_conflicts(s, m, r, ConflictRule::Mean), brute) << "r " << r << " σv " << sv;
    }
  }
  // Per-sample radii with the min / max / mean rules.
  SampleSet a = s;
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> u(0.01, 0.05);
  for (std::size_t i = 0; i < a.size(); ++i) a.radius.push_back(u(rng));
  for (const ConflictRule rule : {ConflictRule::Min, ConflictRule::Max, ConflictRule::Mean}) {
    std::size_t brute = 0;
    for (std::size_t i = 0; i < a.size(); ++i)
      for (std::size_t j = i + 1; j < a.size(); ++j) {
        const double t = conflict_threshold(rule, a.radius[i], a.radius[j]);
        brute += d2(a, i, j, 1.0, 0.4) < t * t;
      }
    ASSERT_GT(brute, 0u);
    EXPECT_EQ(count_conflicts(a, {1.0, 0.4}, 0, rule), brute) << to_string(rule);
  }
}

TEST(SurfaceSpacing, HexagonalLatticeOnATiltedPlaneHasRhoOne) {
  // A hexagonal lattice of spacing a, N points, each owning a cell of area (√3/2)a²: over
  // A = N(√3/2)a², d_max = √(2A/(√3 N)) = a = d_min, so ρ = 1 (and ρ_mean_nn = 1). Placed on a
  // plane through R³ in general position, with its constant normal as the feature.
  const double a = 0.037;
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(1.1, Vector3d(0.3, -0.5, 0.8).normalized()).toRotationMatrix();
  const Vector3d origin(0.2, -0.4, 0.9), n = R * Vector3d(0, 0, 1);
  SampleSet s(3, 3);
  for (int j = 0; j < 30; ++j)
    for (int i = 0; i < 28; ++i) {
      const Vector3d p =
          origin + R * Vector3d((i + 0.5 * (j % 2)) * a, j * a * std::sqrt(3.0) / 2, 0);
      s.push_back({p.data(), 3}, {n.data(), 3});
    }
  const double A = double(s.size()) * std::sqrt(3.0) / 2 * a * a;
  const SpacingReport spatial = spacing(s, BilateralMetric::spatial(), A);
  EXPECT_NEAR(spatial.d_min, a, 1e-12);
  EXPECT_NEAR(spatial.rho, 1.0, 1e-9);
  EXPECT_NEAR(spatial.rho_mean_nn, 1.0, 1e-9);
  // Bilateral with a constant normal: the lifted lattice has spacing a/σp and the lifted area is
  // A/σp² (the normal contributes nothing), so ρ is 1 again.
  const double sp = 0.6;
  const SpacingReport bil = spacing(s, {sp, 0.2}, A / (sp * sp));
  EXPECT_NEAR(bil.d_min, a / sp, 1e-12);
  EXPECT_NEAR(bil.rho, 1.0, 1e-9);
  // Squeezed by 10 % along one in-plane axis: d_min = 0.9a (along the rows; the diagonals are
  // 0.976a) over the area 0.9A, so ρ = 0.9/√0.9 = √0.9.
  SampleSet q(3, 3);
  for (int j = 0; j < 30; ++j)
    for (int i = 0; i < 28; ++i) {
      const Vector3d p =
          origin + R * Vector3d((i + 0.5 * (j % 2)) * a * 0.9, j * a * std::sqrt(3.0) / 2, 0);
      q.push_back({p.data(), 3}, {n.data(), 3});
    }
  EXPECT_NEAR(spacing(q, BilateralMetric::spatial(), 0.9 * A).rho, std::sqrt(0.9), 1e-9);
}

TEST(SurfaceSpacing, RefusesATorusFor3DSamples) {
  const SampleSet s = wavy_samples(50, 1);
  const Periodicity torus{true, 1, 1};
  EXPECT_THROW(spacing(s, BilateralMetric::spatial(), 1.0, torus), InputError);
  EXPECT_THROW(count_conflicts(s, BilateralMetric::spatial(), 0.01, ConflictRule::Mean, torus),
               InputError);
}

}  // namespace
}  // namespace bbn
