#include "bbn/domain/planar_domain.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "bbn/core/error.hpp"

namespace bbn {

TEST(PlanarDomain, ImageHasUnitAreaWithItsAspect) {
  Raster r(200, 50, 1, 0.5f);
  const PlanarDomain d = PlanarDomain::from_raster(r);
  EXPECT_NEAR(d.area(), 1.0, 1e-12);
  EXPECT_NEAR(d.width() / d.height(), 4.0, 1e-12);
  EXPECT_NEAR(d.width(), 200 / std::sqrt(200.0 * 50), 1e-12);
  EXPECT_NEAR(d.pixel_size(), 1 / std::sqrt(200.0 * 50), 1e-12);
}

// bbn render draws positions read back from a file on pixel_grid: its coordinates must be the
// ones from_raster gave the image, bit for bit.
TEST(PlanarDomain, PixelGridHasTheCoordinatesOfARaster) {
  for (auto [w, h] : {std::pair{512, 512}, {640, 427}, {3, 1000}, {101, 99}}) {
    const PlanarDomain r = PlanarDomain::from_raster(Raster(w, h, 1, 0.5f));
    const PlanarDomain g = PlanarDomain::pixel_grid(w, h);
    EXPECT_EQ(g.pixel_size(), r.pixel_size()) << w << "x" << h;
    EXPECT_EQ(g.width(), r.width());
    EXPECT_EQ(g.height(), r.height());
    EXPECT_NEAR(g.area(), 1.0, 1e-12);
    EXPECT_FALSE(g.has_raster());
  }
  EXPECT_THROW(PlanarDomain::pixel_grid(0, 5), InputError);
}

TEST(PlanarDomain, FlatFieldHasTheSpatialLiftedArea) {
  Raster r(64, 64, 3, 0.3f);
  const PlanarDomain d = PlanarDomain::from_raster(r);
  EXPECT_NEAR(d.lifted_area(BilateralMetric{1, 9}), 1.0, 1e-6);
  EXPECT_NEAR(d.area_element(0.3, 0.4, BilateralMetric{1, 9}), 1.0, 1e-6);
  double v[3];
  d.feature(0.5, 0.5, v);
  EXPECT_NEAR(v[1], 0.3, 1e-6);
}

TEST(PlanarDomain, StepEdgeAddsItsWallToTheLiftedArea) {
  // A full step of height 1 along a unit-long edge adds a wall of area ≈ 1/σv.
  const PlanarDomain d = PlanarDomain::analytic(AnalyticFeature::Step, false, 512);
  for (double sv : {9.0, 4.0}) {
    const double am = d.lifted_area(BilateralMetric{1, sv});
    EXPECT_GT(am, 1.0 + 0.9 / sv) << sv;
    EXPECT_LT(am, 1.0 + 1.05 / sv + 0.002) << sv;
  }
  EXPECT_NEAR(d.lifted_area(BilateralMetric::spatial()), 1.0, 1e-12);
  // The Jacobian is steep at the edge, flat away from it.
  EXPECT_GT(d.area_element(0.5, 0.3, BilateralMetric{1, 9}), 5.0);
  EXPECT_NEAR(d.area_element(0.2, 0.3, BilateralMetric{1, 9}), 1.0, 1e-6);
}

TEST(PlanarDomain, RejectsDegenerateRasters) {
  EXPECT_THROW(PlanarDomain::from_raster(Raster(1, 1, 1)), InputError);
  Raster nan(4, 4, 1, 0.f);
  nan.at(2, 2) = std::nanf("");
  EXPECT_THROW(PlanarDomain::from_raster(nan), InputError);
  EXPECT_THROW(parse_analytic_feature("wave"), InputError);
}

TEST(PlanarDomain, TorusWrapsDifferences) {
  const PlanarDomain d = PlanarDomain::unit_square(true);
  EXPECT_NEAR(d.delta_x(0.95, 0.05), -0.1, 1e-12);
  EXPECT_NEAR(PlanarDomain::unit_square(false).delta_x(0.95, 0.05), 0.9, 1e-12);
}

}  // namespace bbn
