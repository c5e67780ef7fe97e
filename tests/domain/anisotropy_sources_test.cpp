// The structure-tensor field: on analytic images whose edge direction and coherence are known in
// closed form, J̇'s eigen-decomposition (by Eigen's solver, not the closed form under test) must
// give the stripes' direction, the capped stretch and det 1; flat images give J̇ = I exactly.
#include "bbn/domain/anisotropy_sources.hpp"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <numbers>

#include "bbn/core/error.hpp"
#include "bbn/domain/planar_domain.hpp"
#include "support/helpers.hpp"

namespace bbn {

namespace {

constexpr double kPi = std::numbers::pi;

// v = ½ + ½ sin(2π (x cos θ + y sin θ) / λ), x, y in pixels: straight stripes whose gradient is
// along (cos θ, sin θ) and whose edges run along (−sin θ, cos θ).
Raster stripes(int w, int h, double theta, double lambda) {
  Raster r(w, h, 1);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      r.at(x, y) =
          float(0.5 + 0.5 * std::sin(2 * kPi *
                                     ((x + 0.5) * std::cos(theta) + (y + 0.5) * std::sin(theta)) /
                                     lambda));
  return r;
}

struct Eigen2 {
  double major, minor;      // J̇'s eigenvalues
  Eigen::Vector2d e_major;  // unit eigenvector of the major one
};
Eigen2 eigen_of(const AnisotropyField& f, int i, int j) {
  const Raster& J = f.jacobian_raster();
  Eigen::Matrix2d m;
  m << J.at(i, j, 0), J.at(i, j, 1), J.at(i, j, 1), J.at(i, j, 2);
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(m);
  return {es.eigenvalues()[1], es.eigenvalues()[0], es.eigenvectors().col(1)};
}

double det_of(const AnisotropyField& f, int i, int j) {
  const Raster& J = f.jacobian_raster();
  return double(J.at(i, j, 0)) * J.at(i, j, 2) - double(J.at(i, j, 1)) * J.at(i, j, 1);
}

}  // namespace

TEST(StructureTensorField, StripesGiveTheirDirectionAndTheCappedStretch) {
  const int W = 96;
  for (double degrees : {0.0, 30.0, 75.0, 135.0}) {
    const double theta = degrees * kPi / 180;
    const PlanarDomain d = PlanarDomain::from_raster(stripes(W, W, theta, 16), false);
    const AnisotropyField f =
        structure_tensor_field(d, {.sigma = 2, .max_ratio = 4, .coherence_floor = 0});
    ASSERT_EQ(f.grid_width(), W);
    ASSERT_EQ(f.grid_height(), W);
    EXPECT_NEAR(f.width(), d.width(), 1e-12);
    const Eigen::Vector2d along(-std::sin(theta), std::cos(theta));
    double worst_angle = 0, worst_ratio = 0, worst_det = 0;
    // Away from the border (fit radius 3 + 3σ): the clamped border bends the stripes there.
    for (int j = 12; j < W - 12; ++j)
      for (int i = 12; i < W - 12; ++i) {
        const Eigen2 e = eigen_of(f, i, j);
        const double c = std::min(1.0, std::abs(e.e_major.dot(along)));
        worst_angle = std::max(worst_angle, std::acos(c) * 180 / kPi);
        worst_ratio = std::max(worst_ratio, std::abs(e.major / e.minor / 4 - 1));
        worst_det = std::max(worst_det, std::abs(det_of(f, i, j) - 1));
      }
    EXPECT_LT(worst_angle, 1.0) << degrees << "°";
    EXPECT_LT(worst_ratio, 1e-3) << degrees << "°";
    EXPECT_LT(worst_det, 1e-6) << degrees << "°";
    // The field's own bounds: M = J̇² has eigenvalues ratio and 1/ratio.
    EXPECT_NEAR(f.max_ratio(), 16, 16 * 1e-3) << degrees << "°";
  }
}

TEST(StructureTensorField, PeriodicStripesOnTheTorusAreCoherentUpToTheBorder) {
  // λ = 12 divides 96: the stripes wrap seamlessly, so even the border pixels see straight edges.
  const PlanarDomain d = PlanarDomain::from_raster(stripes(96, 48, 0, 12), true);
  const AnisotropyField f =
      structure_tensor_field(d, {.sigma = 3, .max_ratio = 2.5, .coherence_floor = 0});
  EXPECT_TRUE(f.toroidal());
  for (int j = 0; j < 48; ++j)
    for (int i = 0; i < 96; ++i) {
      const Eigen2 e = eigen_of(f, i, j);
      ASSERT_GT(std::abs(e.e_major.y()), std::cos(1 * kPi / 180)) << i << "," << j;
      ASSERT_NEAR(e.major / e.minor, 2.5, 2.5 * 1e-3) << i << "," << j;
      ASSERT_NEAR(det_of(f, i, j), 1, 1e-6);
    }
}

TEST(StructureTensorField, IsotropicTextureStaysNearlyIsotropic) {
  // v = ½ + ¼ (sin 2πx/λ + sin 2πy/λ): smoothed over σ ≥ λ the tensor is ≈ (π/λ)²/8 · I, so the
  // coherence and the stretch are ≈ 0 and 1; a single stripe pattern would give the cap, 4.
  const int W = 96;
  const double lambda = 8;
  Raster r(W, W, 1);
  for (int y = 0; y < W; ++y)
    for (int x = 0; x < W; ++x)
      r.at(x, y) = float(0.5 + 0.25 * (std::sin(2 * kPi * (x + 0.5) / lambda) +
                                       std::sin(2 * kPi * (y + 0.5) / lambda)));
  const AnisotropyField f =
      structure_tensor_field(PlanarDomain::from_raster(r, true), {.sigma = 8, .max_ratio = 4});
  for (int j = 0; j < W; j += 5)
    for (int i = 0; i < W; i += 5) {
      const Eigen2 e = eigen_of(f, i, j);
      EXPECT_LT(e.major / e.minor, 1.1) << i << "," << j;
    }
}

// The coherence floor: faint noise of ±1 grey level (8 bits) is coherent by chance at the
// smoothing scale and the plain formula stretches it; the default floor keeps it nearly isotropic
// while a real edge of the same image keeps most of the cap.
TEST(StructureTensorField, TheCoherenceFloorKeepsFaintNoiseIsotropic) {
  const int W = 96;
  Raster r(W, W, 1);
  std::uint64_t z = 12345;
  for (int y = 0; y < W; ++y)
    for (int x = 0; x < W; ++x) {
      z = z * 6364136223846793005ULL + 1442695040888963407ULL;
      const float noise = float(int(z >> 62) - 1) / 255.f;  // -1, 0, +1 or +2 levels
      r.at(x, y) = (x < W / 2 ? 0.3f : 0.7f) + noise;
    }
  const PlanarDomain d = PlanarDomain::from_raster(r, false);
  const AnisotropyField plain = structure_tensor_field(d, {.sigma = 2, .coherence_floor = 0});
  const AnisotropyField floored = structure_tensor_field(d, {.sigma = 2});
  double plain_max = 0, floored_max = 0;
  for (int j = 8; j < W - 8; ++j)
    for (int i = 8; i < W / 2 - 10; ++i) {  // the noisy flat half, away from the edge
      plain_max = std::max(plain_max, eigen_of(plain, i, j).major / eigen_of(plain, i, j).minor);
      floored_max =
          std::max(floored_max, eigen_of(floored, i, j).major / eigen_of(floored, i, j).minor);
    }
  EXPECT_GT(plain_max, 2.0);
  EXPECT_LT(floored_max, 1.3);
  const Eigen2 edge = eigen_of(floored, W / 2, W / 2);
  EXPECT_GT(edge.major / edge.minor, 3.5);
}

TEST(StructureTensorField, FlatImagesGiveTheIdentityExactly) {
  for (float v : {0.f, 0.37f, 1.f}) {
    const AnisotropyField f =
        structure_tensor_field(PlanarDomain::from_raster(Raster(40, 30, 1, v), false));
    EXPECT_TRUE(f.identity()) << v;
    EXPECT_EQ(f.max_ratio(), 1.0);
    for (int j = 0; j < 30; ++j)
      for (int i = 0; i < 40; ++i) {
        ASSERT_EQ(f.jacobian_raster().at(i, j, 0), 1.f);
        ASSERT_EQ(f.jacobian_raster().at(i, j, 1), 0.f);
        ASSERT_EQ(f.jacobian_raster().at(i, j, 2), 1.f);
      }
  }
  // RGB: three flat channels as well.
  EXPECT_TRUE(
      structure_tensor_field(PlanarDomain::from_raster(Raster(20, 20, 3, 0.5f), true)).identity());
}

TEST(StructureTensorField, BadInputIsRefused) {
  const PlanarDomain d = PlanarDomain::from_raster(stripes(16, 16, 0, 8), false);
  EXPECT_NE(test::error_of([] {
              structure_tensor_field(PlanarDomain::unit_square(false));
            }).find("no feature raster"),
            std::string::npos);
  EXPECT_NE(test::error_of([&] { structure_tensor_field(d, {.sigma = 0}); }).find("sigma"),
            std::string::npos);
  EXPECT_NE(test::error_of([&] { structure_tensor_field(d, {.sigma = NAN}); }).find("sigma"),
            std::string::npos);
  EXPECT_NE(test::error_of([&] {
              structure_tensor_field(d, {.sigma = 2, .max_ratio = 0.5});
            }).find("ratio"),
            std::string::npos);
}

}  // namespace bbn
