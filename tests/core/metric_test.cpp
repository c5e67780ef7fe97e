#include "bbn/core/metric.hpp"

#include <gtest/gtest.h>

#include <Eigen/LU>

#include <cmath>

#include "bbn/core/error.hpp"
#include "bbn/core/local_fit.hpp"
#include "bbn/core/rng.hpp"

namespace bbn {

TEST(Metric, DistanceIsEquationOne) {
  const BilateralMetric m{2.0, 4.0};
  const double dp[2] = {3, 4}, dv[1] = {8};
  // |Δp|²/σp² + |Δv|²/σv² = 25/4 + 64/16
  EXPECT_DOUBLE_EQ(m.distance2(dp, dv), 25.0 / 4 + 4.0);
  EXPECT_DOUBLE_EQ(BilateralMetric::spatial().distance(dp, dv), 5.0);
}

TEST(Metric, LiftedPointsReproduceTheDistance) {
  const BilateralMetric m{1.0, 9.0};
  const double p1[2] = {0.1, 0.2}, v1[3] = {0.3, 0.5, 0.9};
  const double p2[2] = {0.4, 0.25}, v2[3] = {0.1, 0.5, 0.2};
  double q1[5], q2[5];
  m.lift(p1, v1, q1);
  m.lift(p2, v2, q2);
  double d2 = 0;
  for (int k = 0; k < 5; ++k) d2 += (q1[k] - q2[k]) * (q1[k] - q2[k]);
  const double dp[2] = {p1[0] - p2[0], p1[1] - p2[1]}, dv[3] = {v1[0] - v2[0], 0, v1[2] - v2[2]};
  EXPECT_NEAR(d2, m.distance2(dp, dv), 1e-15);
  EXPECT_EQ(m.lifted_dim(2, 3), 5);
  EXPECT_EQ(BilateralMetric::spatial().lifted_dim(2, 3), 2);
}

TEST(Metric, JacobianAreaElementMatchesDeterminant) {
  const BilateralMetric m{1.0, 9.0};
  Eigen::MatrixXd G(1, 2);
  G << 18.0, 0.0;  // a grey ramp rising 18 per unit along x
  const Eigen::Matrix2d jtj = m.jtj(G);
  EXPECT_NEAR(jtj(0, 0), 1 + 4.0, 1e-12);  // 1/σp² + (18/9)²
  EXPECT_NEAR(jtj(1, 1), 1.0, 1e-12);
  const double g[2] = {18.0, 0.0};
  EXPECT_NEAR(m.area_element(g, 1), std::sqrt(jtj.determinant()), 1e-12);
  EXPECT_DOUBLE_EQ(BilateralMetric::spatial().area_element(g, 1), 1.0);
}

TEST(Metric, RejectsNonPositiveSigma) {
  EXPECT_THROW((BilateralMetric{1.0, -1.0}.validate()), InputError);
  EXPECT_THROW((BilateralMetric{1.0, 0.0}.validate()), InputError);
  EXPECT_THROW((BilateralMetric{0.0, 9.0}.validate()), InputError);
  EXPECT_THROW((BilateralMetric{1.0, std::nan("")}.validate()), InputError);
  EXPECT_NO_THROW(BilateralMetric::spatial().validate());
}

TEST(Metric, HexagonalSpacingOfTheHexagonalLattice) {
  // A hexagonal lattice of spacing a has one point per (√3/2)a² of area.
  const double a = 0.01, area = 1.0, n = area / (std::sqrt(3.0) / 2 * a * a);
  EXPECT_NEAR(hexagonal_spacing(area, n), a, 1e-12);
}

TEST(Rng, StreamsAreDeterministicAndDistinct) {
  Rng a = Rng::stream(7, 1, 2), b = Rng::stream(7, 1, 2), c = Rng::stream(7, 1, 3);
  EXPECT_EQ(a.next(), b.next());
  EXPECT_NE(a.next(), c.next());
  SplitMix s(3);
  double mean = 0;
  for (int i = 0; i < 100000; ++i) mean += s.uniform();
  EXPECT_NEAR(mean / 100000, 0.5, 0.01);
}

TEST(LocalFit, QuadraticFitIsExactOnQuadratics) {
  // v = 1 + 2x − 3y + 0.5x² + xy − y², sampled on a ring-3 neighbourhood.
  Eigen::MatrixX2d off(49, 2);
  Eigen::VectorXd val(49), w = Eigen::VectorXd::Ones(49);
  int i = 0;
  for (int y = -3; y <= 3; ++y)
    for (int x = -3; x <= 3; ++x, ++i) {
      off(i, 0) = x, off(i, 1) = y;
      val[i] = 1 + 2 * x - 3 * y + 0.5 * x * x + x * y - y * y;
    }
  const Eigen::VectorXd c = fit_local_polynomial(off, val, w, FitOrder::Quadratic);
  EXPECT_NEAR(c[0], 1, 1e-9);
  EXPECT_NEAR(c[1], 2, 1e-9);
  EXPECT_NEAR(c[2], -3, 1e-9);
  EXPECT_NEAR(c[3], 0.5, 1e-9);
}

TEST(LocalFit, GridKernelsRecoverGradientsOfARamp) {
  Raster r(32, 24, 1);
  for (int y = 0; y < 24; ++y)
    for (int x = 0; x < 32; ++x) r.at(x, y) = float(0.01 * x - 0.02 * y + 0.001 * x * x);
  const LocalFitResult f = fit_raster(r, 3, FitOrder::Quadratic, false);
  // Interior pixel (16, 12): ∂/∂x = 0.01 + 0.002·16, ∂/∂y = −0.02.
  EXPECT_NEAR(f.gradient.at(16, 12, 0), 0.01 + 0.002 * 16, 1e-5);
  EXPECT_NEAR(f.gradient.at(16, 12, 1), -0.02, 1e-5);
  EXPECT_NEAR(f.value.at(16, 12), r.at(16, 12), 1e-5);
}

TEST(LocalFit, SmoothsAOnePixelEdgeIntoARamp) {
  Raster r(40, 8, 1);
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 40; ++x) r.at(x, y) = x >= 20 ? 1.f : 0.f;
  const LocalFitResult f = fit_raster(r, 3, FitOrder::Quadratic, false);
  // The derivative is spread over several pixels, peaks at the edge and integrates to the jump.
  double sum = 0;
  for (int x = 0; x < 40; ++x) sum += f.gradient.at(x, 4, 0);
  EXPECT_NEAR(sum, 1.0, 0.02);
  EXPECT_GT(f.gradient.at(19, 4, 0), f.gradient.at(16, 4, 0));
  EXPECT_GT(f.gradient.at(17, 4, 0), 0.01);
  EXPECT_LT(f.gradient.at(19, 4, 0), 0.6);
}

}  // namespace bbn
