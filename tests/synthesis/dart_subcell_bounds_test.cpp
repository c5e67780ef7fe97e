// Per-sub-cell feature ranges of the planar dart thrower's culling (plan_subcell_feature_bounds,
// an internal planner): checked against the feature the darts actually get, PlanarDomain::feature
// at random points and at the corners of every quarter-cell (the oracle: the interpolation itself).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "../../src/synthesis/dart/planar_plan.hpp"
#include "bbn/core/rng.hpp"

namespace bbn {

namespace {
// A plan with cells of `side` pixels (not a divisor of the raster: cells straddle pixels).
dart::Plan plan_for(const PlanarDomain& d, double side_px, double sigma_v) {
  dart::Plan P;
  P.domain = &d;
  P.metric = BilateralMetric{1.0, sigma_v};
  P.torus = d.toroidal();
  P.nv = P.nv_lift = d.feature_dim();
  P.W = d.width(), P.H = d.height();
  P.to_pixel = 1.0 / d.pixel_size();
  P.cx = P.cy = side_px * d.pixel_size();
  P.nx = int(std::ceil(P.W / P.cx)), P.ny = int(std::ceil(P.H / P.cy));
  return P;
}

// Every feature value of a quarter-cell (sampled) lies in its range.
void check_bounds(const PlanarDomain& d, double side_px, double sigma_v) {
  const dart::Plan P = plan_for(d, side_px, sigma_v);
  const int nv = P.nv_lift;
  std::vector<float> b(std::size_t(16) * nv * 2);
  SplitMix rng = SplitMix::stream(7, 0, 0);
  for (int iy = 0; iy < P.ny; ++iy)
    for (int ix = 0; ix < P.nx; ++ix) {
      const auto c = std::uint32_t(iy * P.nx + ix);
      dart::plan_subcell_feature_bounds(P, c, b.data());
      for (int s = 0; s < 16; ++s) {
        const double x0 = (ix + (s & 3) * 0.25) * P.cx, y0 = (iy + (s >> 2) * 0.25) * P.cy;
        for (int t = 0; t < 24; ++t) {
          // 4 corners (as the draw can reach them, up to rounding), then random points.
          const double ux = t < 4 ? (t & 1) : rng.uniform(), uy = t < 4 ? (t >> 1) : rng.uniform();
          const double X = x0 + ux * 0.25 * P.cx, Y = y0 + uy * 0.25 * P.cy;
          if (X >= P.W || Y >= P.H) continue;
          double v[4];
          d.feature(X, Y, v);
          for (int k = 0; k < nv; ++k) {
            const double q = v[k];  // raw feature values (not divided by σv)
            ASSERT_GE(q, b[(s * nv + k) * 2]) << ix << ' ' << iy << ' ' << s << ' ' << k;
            ASSERT_LE(q, b[(s * nv + k) * 2 + 1]) << ix << ' ' << iy << ' ' << s << ' ' << k;
          }
        }
      }
    }
}
}  // namespace

TEST(DartSubcellBounds, ContainEveryFeatureOfTheQuarterCell) {
  for (bool torus : {false, true})
    for (auto f : {AnalyticFeature::Step, AnalyticFeature::Circle}) {
      const PlanarDomain d = PlanarDomain::analytic(f, torus, 64);
      check_bounds(d, 3.5, 9.0);
      check_bounds(d, 1.3, 0.5);
    }
}

// Tighter than the cell's own range where it matters: across the step's edge a cell of 3.5 pixels
// spans the whole jump, while most of its quarter-cells read one side only. Against
// plan_feature_bounds over the same cells. (Not a subset of the cell's range: a quarter-cell's
// footprint is padded by 10⁻⁶ pixel for the rounding of the dart's position, and may reach one
// pixel further where a cell's edge falls on a pixel centre.)
TEST(DartSubcellBounds, NarrowerThanTheCellsRangeAtAnEdge) {
  const PlanarDomain d = PlanarDomain::analytic(AnalyticFeature::Step, false, 64);
  dart::Plan P = plan_for(d, 3.5, 1.0);
  dart::plan_feature_bounds(P);
  std::vector<float> b(32);
  int straddling = 0, narrower = 0;
  for (std::uint32_t c = 0; c < std::uint32_t(P.nx * P.ny); ++c) {
    const float lo = P.fbound[c * 2], hi = P.fbound[c * 2 + 1];
    if (hi - lo < 0.5f) continue;  // not across the edge
    ++straddling;
    dart::plan_subcell_feature_bounds(P, c, b.data());
    for (int s = 0; s < 16; ++s) {
      narrower += b[s * 2 + 1] - b[s * 2] < 0.5f * (hi - lo);
    }
  }
  ASSERT_GT(straddling, 0);
  EXPECT_GT(narrower, 4 * straddling);  // over a quarter of the edge cells' quarters
}

}  // namespace bbn
