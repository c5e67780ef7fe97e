// ρ in any dimension: d_max from the densest packing (unit-ball volume, not π) and lattices whose
// ρ is exactly 1.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "bbn/analysis/spacing.hpp"
#include "bbn/core/error.hpp"

namespace bbn {
namespace {

TEST(AnalysisSpacing, UnitBallAndPackingConstants) {
  const double pi = std::numbers::pi;
  EXPECT_NEAR(unit_ball_volume(1), 2.0, 1e-14);
  EXPECT_NEAR(unit_ball_volume(2), pi, 1e-14);
  EXPECT_NEAR(unit_ball_volume(3), 4 * pi / 3, 1e-14);
  EXPECT_NEAR(unit_ball_volume(4), pi * pi / 2, 1e-14);
  EXPECT_NEAR(densest_packing_density(2), pi * std::sqrt(3.0) / 6, 1e-15);
  EXPECT_NEAR(densest_packing_density(3), 0.7404804897, 1e-9);
  EXPECT_NEAR(densest_packing_density(4), 0.6168502751, 1e-9);
  EXPECT_NEAR(densest_packing_density(8), 0.2536695079, 1e-9);
  EXPECT_NEAR(densest_packing_density(24 - 8), 0.0147081643, 1e-9);  // Λ16 (Barnes–Wall)
  for (int d = 1; d < 30; ++d) EXPECT_GT(densest_packing_density(d), 0) << d;
  EXPECT_THROW(unit_ball_volume(0), InputError);
  EXPECT_THROW(densest_packing_spacing(-1, 10, 2), InputError);
}

TEST(AnalysisSpacing, DmaxClosedForms) {
  // 2-D: √(2A/(√3 N)); 3-D fcc (4 points per cube of side a, neighbours a/√2 apart); 4-D D4
  // (½ point per unit volume at scale 1, neighbours √2 apart).
  for (double V : {1.0, 2.5}) {
    for (double N : {100.0, 12345.0}) {
      EXPECT_NEAR(densest_packing_spacing(V, N, 2), hexagonal_spacing(V, N), 1e-14);
      EXPECT_NEAR(densest_packing_spacing(V, N, 3), std::cbrt(4 * V / N) / std::sqrt(2.0), 1e-12);
      EXPECT_NEAR(densest_packing_spacing(V, N, 4), std::sqrt(2.0) * std::pow(V / (2 * N), 0.25),
                  1e-12);
      EXPECT_NEAR(densest_packing_spacing(V, N, 1), V / N, 1e-14);
    }
  }
}

TEST(AnalysisSpacing, HexagonalLatticeHasRhoOne) {
  // nx × ny hexagonal lattice on a torus of W = nx·a, H = ny·a·√3/2 (ny even).
  const int nx = 40, ny = 46;
  const double a = 1.0 / nx, W = 1.0, H = ny * a * std::sqrt(3.0) / 2;
  SampleSet s(2, 0);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      s.positions.push_back((i + 0.5 * (j % 2)) * a);
      s.positions.push_back(j * a * std::sqrt(3.0) / 2);
    }
  const Periodicity torus{true, W, H};
  const SpacingReport r = spacing(s, BilateralMetric::spatial(), W * H, torus);
  EXPECT_NEAR(r.rho, 1.0, 1e-3);
  EXPECT_NEAR(r.rho_mean_nn, 1.0, 1e-3);
  const SpacingReport g = spacing(s.positions, 2, 2, W * H, torus);
  EXPECT_NEAR(g.rho, 1.0, 1e-3);
}

TEST(AnalysisSpacing, FccAndD4LatticesHaveRhoOne) {
  // Finite chunks: d_min is the lattice's neighbour distance, V = N · (volume per point).
  std::vector<double> fcc;
  const int n = 8;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k)
        if ((i + j + k) % 2 == 0) fcc.insert(fcc.end(), {double(i), double(j), double(k)});
  // fcc as the even sub-lattice of Z³: neighbours √2 apart, 2 units of volume per point.
  const double N3 = double(fcc.size() / 3);
  const SpacingReport r3 = spacing(fcc, 3, 3, 2.0 * N3);
  EXPECT_NEAR(r3.d_min, std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(r3.rho, 1.0, 1e-9);

  std::vector<double> d4;  // Z⁴ points with even coordinate sum
  for (int a = 0; a < 6; ++a)
    for (int b = 0; b < 6; ++b)
      for (int c = 0; c < 6; ++c)
        for (int d = 0; d < 6; ++d)
          if ((a + b + c + d) % 2 == 0)
            d4.insert(d4.end(), {double(a), double(b), double(c), double(d)});
  const double N4 = double(d4.size() / 4);
  const SpacingReport r4 = spacing(d4, 4, 4, 2.0 * N4);
  EXPECT_NEAR(r4.rho, 1.0, 1e-9);
  // A 3-D cubic lattice is looser than fcc: ρ = (1/√2)^{…} < 1, exactly 2^{-1/6}.
  std::vector<double> cubic;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) cubic.insert(cubic.end(), {double(i), double(j), double(k)});
  EXPECT_NEAR(spacing(cubic, 3, 3, double(n * n * n)).rho, std::pow(2.0, -1.0 / 6), 1e-9);
}

TEST(AnalysisSpacing, BilateralLiftRaisesDimensionButNotManifold) {
  // Points on the plane z = x/σv embedded in 3-D: ρ over the 2-manifold's area, not a volume.
  const int nx = 30, ny = 34;
  const double a = 1.0 / nx;
  std::vector<double> q;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i)
      q.insert(q.end(), {(i + 0.5 * (j % 2)) * a, j * a * std::sqrt(3.0) / 2, 0.0});
  const double A = nx * a * ny * a * std::sqrt(3.0) / 2;
  EXPECT_NEAR(spacing(q, 3, 2, A).rho, 1.0, 1e-9);
  EXPECT_THROW(spacing(std::vector<double>(7, 0.0), 3, 2, 1.0), InputError);
}

}  // namespace
}  // namespace bbn
