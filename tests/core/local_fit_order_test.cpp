// The order of the local fit (paper, Appendix B; Figure 12) and the gradient lookup. On a regular
// grid with symmetric Gaussian weights the odd moments (x, y) and the even ones (1, x², xy, y²)
// decouple in the normal equations, so the linear and the quadratic fit give the same gradient at
// the centre; only the fitted value differs. Oracles: exact polynomials and the decoupling itself.
#include <gtest/gtest.h>

#include <cmath>

#include "bbn/core/error.hpp"
#include "bbn/core/local_fit.hpp"
#include "bbn/domain/planar_domain.hpp"

namespace bbn {
namespace {

// Σ kernel(dy, dx)·f(dx, dy): the kernel's output on a polynomial sampled around the centre.
double apply(const Eigen::MatrixXd& k, double (*f)(double, double)) {
  const int r = int(k.rows()) / 2;
  double s = 0;
  for (int dy = -r; dy <= r; ++dy)
    for (int dx = -r; dx <= r; ++dx) s += k(dy + r, dx + r) * f(dx, dy);
  return s;
}

double quadratic(double x, double y) {
  return 1 + 2 * x + 3 * y + 4 * x * x + 5 * x * y + 6 * y * y;
}

TEST(LocalFitOrder, LinearAndQuadraticGradientsAgreeOnAGrid) {
  for (int r = 1; r <= 5; ++r) {
    const LocalFitKernels L = grid_fit_kernels(r, FitOrder::Linear);
    const LocalFitKernels Q = grid_fit_kernels(r, FitOrder::Quadratic);
    EXPECT_LT((L.dx - Q.dx).cwiseAbs().maxCoeff(), 1e-12) << r;
    EXPECT_LT((L.dy - Q.dy).cwiseAbs().maxCoeff(), 1e-12) << r;
    EXPECT_GT((L.value - Q.value).cwiseAbs().maxCoeff(), 1e-3) << r;
    // Both differentiate a quadratic exactly at the centre; only the quadratic fit has its value.
    EXPECT_NEAR(apply(Q.dx, quadratic), 2, 1e-10) << r;
    EXPECT_NEAR(apply(L.dx, quadratic), 2, 1e-10) << r;
    EXPECT_NEAR(apply(Q.dy, quadratic), 3, 1e-10) << r;
    EXPECT_NEAR(apply(L.dy, quadratic), 3, 1e-10) << r;
    EXPECT_NEAR(apply(Q.value, quadratic), 1, 1e-10) << r;
    EXPECT_GT(std::abs(apply(L.value, quadratic) - 1), 0.1) << r;  // biased by the curvature
  }
}

TEST(LocalFitOrder, DomainGradientsEqualValuesDiffer) {
  Raster img(40, 30, 1);
  for (int j = 0; j < 30; ++j)
    for (int i = 0; i < 40; ++i)
      img.at(i, j) = float(0.5 + 0.4 * std::sin(0.3 * i) * std::cos(0.2 * j) + (i > 20 ? 0.1 : 0));
  FeatureFieldOptions lin, quad;
  lin.fit_order = FitOrder::Linear;
  const PlanarDomain a = PlanarDomain::from_raster(img, false, lin);
  const PlanarDomain b = PlanarDomain::from_raster(img, false, quad);
  double dg = 0, dv = 0;
  for (double y = 0.01; y < a.height(); y += 0.037)
    for (double x = 0.01; x < a.width(); x += 0.041) {
      double ga[2], gb[2], va, vb;
      a.gradient(x, y, ga), b.gradient(x, y, gb);
      a.feature(x, y, &va), b.feature(x, y, &vb);
      dg = std::max({dg, std::abs(ga[0] - gb[0]), std::abs(ga[1] - gb[1])});
      dv = std::max(dv, std::abs(va - vb));
    }
  EXPECT_LT(dg, 1e-6 * 40);  // float rasters, gradients per unit of position (≈ 35 per pixel)
  EXPECT_GT(dv, 1e-3);
}

TEST(LocalFitOrder, NearestGradientIsConstantOverAPixel) {
  const PlanarDomain bil = PlanarDomain::analytic(AnalyticFeature::Circle, false, 32);
  FeatureFieldOptions o;
  o.gradient = GradientLookup::Nearest;
  const PlanarDomain near = PlanarDomain::analytic(AnalyticFeature::Circle, false, 32, o);
  const double h = bil.pixel_size();
  double jump = 0, off_centre = 0;
  for (int j = 0; j < 32; ++j)
    for (int i = 0; i < 32; ++i) {
      const double cx = (i + 0.5) * h, cy = (j + 0.5) * h;
      double gb[2], gc[2], gq[2];
      bil.gradient(cx, cy, gb), near.gradient(cx, cy, gc);
      EXPECT_NEAR(gb[0], gc[0], 1e-4 * (1 + std::abs(gb[0])));  // the same at pixel centres
      EXPECT_NEAR(gb[1], gc[1], 1e-4 * (1 + std::abs(gb[1])));
      near.gradient(cx + 0.45 * h, cy - 0.45 * h, gq);  // anywhere in the pixel: the centre's
      EXPECT_EQ(gq[0], gc[0]);
      EXPECT_EQ(gq[1], gc[1]);
      bil.gradient(cx + 0.45 * h, cy, gq);
      off_centre = std::max(off_centre, std::abs(gq[0] - gb[0]));
      if (i + 1 < 32) {
        double gn[2];
        near.gradient((i + 1.5) * h, cy, gn);
        jump = std::max(jump, std::abs(gn[0] - gc[0]));
      }
    }
  EXPECT_GT(off_centre, 1.0);  // bilinear moves between centres
  EXPECT_GT(jump, 1.0);        // nearest jumps at pixel edges
}

TEST(LocalFitOrder, RejectsBadNamesAndRadii) {
  EXPECT_EQ(parse_fit_order("linear"), FitOrder::Linear);
  EXPECT_EQ(parse_fit_order("quadratic"), FitOrder::Quadratic);
  EXPECT_EQ(to_string(FitOrder::Linear), "linear");
  EXPECT_THROW(parse_fit_order("cubic"), InputError);
  EXPECT_EQ(parse_gradient_lookup("nearest"), GradientLookup::Nearest);
  EXPECT_EQ(to_string(GradientLookup::Bilinear), "bilinear");
  EXPECT_THROW(parse_gradient_lookup("piecewise"), InputError);
  FeatureFieldOptions o;
  o.fit_radius = 0;
  EXPECT_THROW(PlanarDomain::analytic(AnalyticFeature::Step, false, 16, o), InputError);
  o.fit_radius = 33;
  EXPECT_THROW(PlanarDomain::analytic(AnalyticFeature::Step, false, 16, o), InputError);
}

}  // namespace
}  // namespace bbn
