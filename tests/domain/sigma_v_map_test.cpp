// σv maps (domain/sigma_v_map.hpp): the named fields against their definitions, the grey rule,
// the checks, and the lifted area with a map against a closed form integrated here.
#include "bbn/domain/sigma_v_map.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "bbn/core/error.hpp"
#include "bbn/domain/planar_domain.hpp"
#include "bbn/synthesis/dart_throwing.hpp"
#include "support/helpers.hpp"

namespace bbn {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

TEST(SigmaVMap, NamedFieldsHoldOneOverMSquaredPerPixel) {
  const SigmaVMap c = SigmaVMap::constant(2);
  EXPECT_TRUE(c.is_constant());
  EXPECT_EQ(c.k_min(), 0.25f);
  EXPECT_EQ(c.k_max(), 0.25f);

  const SigmaVMap h = SigmaVMap::halves(0.5, kInf, 5, 3);
  ASSERT_EQ(h.grid_width(), 5);
  for (int y = 0; y < 3; ++y)
    for (int x = 0; x < 5; ++x)  // pixel centres (x + ½)/5 < ½: columns 0, 1 (column 2 is right)
      EXPECT_EQ(h.weights().at(x, y), x < 2 ? 4.f : 0.f) << x;
  EXPECT_EQ(h.k_min(), 0.f);
  EXPECT_EQ(h.k_max(), 4.f);

  const SigmaVMap r = SigmaVMap::ramp(0.25, 4, 8, 2);
  for (int x = 0; x < 8; ++x) {
    const double t = (x + 0.5) / 8, m = 0.25 * std::pow(16.0, t);  // 0.25^(1−t)·4^t
    EXPECT_NEAR(r.weights().at(x, 1), 1 / (m * m), 1e-6 / (m * m)) << x;
  }
}

TEST(SigmaVMap, GreyLevelsMapToPowersOfTwo) {
  EXPECT_DOUBLE_EQ(SigmaVMap::grey_multiplier(0), 1.0 / 16);
  EXPECT_DOUBLE_EQ(SigmaVMap::grey_multiplier(0.5), 1.0);
  EXPECT_DOUBLE_EQ(SigmaVMap::grey_multiplier(1), 16.0);
  Raster g(2, 1, 1);
  g.at(0, 0) = 0, g.at(1, 0) = 0.75f;
  const SigmaVMap m = SigmaVMap::from_grey(g);
  EXPECT_FLOAT_EQ(m.weights().at(0, 0), 256.f);       // m = 1/16
  EXPECT_FLOAT_EQ(m.weights().at(1, 0), 1.f / 16.f);  // m = 2^2
}

TEST(SigmaVMap, BadMultipliersAreRefusedWithTheirOwnMessage) {
  auto err = [](double v) {
    Raster m(3, 2, 1, 1.f);
    m.at(2, 1) = float(v);
    return test::error_of([&] { SigmaVMap::from_multipliers(m); });
  };
  EXPECT_NE(err(std::nan("")).find("pixel (2, 1) is NaN"), std::string::npos) << err(NAN);
  EXPECT_NE(err(0).find("pixel (2, 1) is 0"), std::string::npos) << err(0);
  EXPECT_NE(err(-3).find("is -3"), std::string::npos);
  EXPECT_NE(err(-kInf).find("is -inf"), std::string::npos) << err(-kInf);
  EXPECT_NE(err(1e9).find("outside"), std::string::npos) << err(1e9);
  EXPECT_EQ(err(kInf), "no error");
  EXPECT_NE(
      test::error_of([] { SigmaVMap::from_multipliers(Raster(2, 2, 3, 1.f)); }).find("1 channel"),
      std::string::npos);
  EXPECT_NE(test::error_of([] { SigmaVMap::ramp(1, kInf, 4, 4); }).find("finite"),
            std::string::npos);

  // The grid: the domain's, or 1 pixel; and a domain with features.
  const PlanarDomain d = PlanarDomain::from_raster(Raster(6, 4, 1, 0.5f));
  EXPECT_EQ(test::error_of([&] { SigmaVMap::halves(1, 2, 6, 4).check_fits(d); }), "no error");
  EXPECT_EQ(test::error_of([&] { SigmaVMap::constant(3).check_fits(d); }), "no error");
  EXPECT_NE(test::error_of([&] {
              SigmaVMap::halves(1, 2, 4, 6).check_fits(d);
            }).find("its grid is 4×6, the domain's 6×4"),
            std::string::npos);
  EXPECT_NE(test::error_of([] {
              SigmaVMap::constant(1).check_fits(PlanarDomain::unit_square(1));
            }).find("needs a domain with features"),
            std::string::npos);
}

// k between pixel centres: the bilinear reading of PlanarDomain::feature (here along x only,
// written out: linear between column centres, clamped outside the first and last).
TEST(SigmaVMap, KIsReadBilinearlyBetweenPixelCentres) {
  const PlanarDomain d = PlanarDomain::from_raster(Raster(4, 4, 1, 0.5f));
  const SigmaVMap m = SigmaVMap::halves(1, 0.5, 4, 4);  // k = 1 | 4
  const double h = d.pixel_size();
  EXPECT_FLOAT_EQ(m.k(0.2 * h, 2 * h, d), 1.f);
  EXPECT_FLOAT_EQ(m.k(1.5 * h, 2 * h, d), 1.f);
  EXPECT_FLOAT_EQ(m.k(2.0 * h, 2 * h, d), 2.5f);    // halfway between centres 1.5h and 2.5h
  EXPECT_FLOAT_EQ(m.k(2.25 * h, 2 * h, d), 3.25f);  // three quarters
  EXPECT_FLOAT_EQ(m.k(3.9 * h, 2 * h, d), 4.f);
}

// The lifted area with a map against the closed form on a ramp image v = a·x:
// √det(JᵀJ) = √(1/σp⁴ + k(x)·g²/(σp²σv²)) with g = ∂v/∂x, integrated here by the midpoint rule
// with k per pixel column from the map's definition. g is a away from the borders; the local fit
// bends it within its radius of the left and right edges, so the integral reads the domain's
// fitted g per pixel (the fit is not what is tested here) and the interior is checked against a
// itself. The map changes the area by a third, far more than the tolerance.
TEST(SigmaVMap, LiftedAreaMatchesTheClosedFormOnARamp) {
  const int W = 128, H = 64;
  Raster img(W, H, 1);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) img.at(x, y) = float((x + 0.5) / W);
  const PlanarDomain d = PlanarDomain::from_raster(img);
  const double h = d.pixel_size(), a = 1.0 / d.width();  // dv/dx per unit of position
  const Raster& g = d.gradient_raster();                 // channels ∂v/∂x, ∂v/∂y
  for (int x = 8; x < W - 8; ++x) EXPECT_NEAR(g.at(x, 30, 0), a, 1e-4 * a) << x;
  DartThrowingOptions o;
  o.metric = {1.0, 0.05};
  auto closed = [&](auto k_of_column) {
    const double sp = o.metric.sigma_p, sv = o.metric.sigma_v;
    double s = 0;
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        const double gx = g.at(x, y, 0), gy = g.at(x, y, 1);
        s += std::sqrt(1 / std::pow(sp, 4) +
                       k_of_column(x) * (gx * gx + gy * gy) / (sp * sp * sv * sv));
      }
    return s * h * h;
  };
  const double plain = closed([](int) { return 1.0; });
  EXPECT_NEAR(dart_weighted_area(d, o), plain, 1e-5 * plain);
  const SigmaVMap ramp = SigmaVMap::ramp(0.25, 4, W, H);
  o.sigma_v_map = &ramp;
  const double with_map = closed([&](int x) {
    const double m = 0.25 * std::pow(16.0, (x + 0.5) / W);
    return 1 / (m * m);
  });
  EXPECT_GT(std::abs(with_map / plain - 1), 0.3);
  EXPECT_NEAR(dart_weighted_area(d, o), with_map, 1e-5 * with_map);
  const SigmaVMap blind = SigmaVMap::constant(kInf);  // k = 0: the flat rectangle's area
  o.sigma_v_map = &blind;
  EXPECT_NEAR(dart_weighted_area(d, o), d.area(), 1e-6);
}

}  // namespace

}  // namespace bbn
