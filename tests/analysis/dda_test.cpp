// Oracle tests of the differential domain analysis: the DDA identity with the cosine kernel, flat
// white noise (with and without borders), the Poisson disk dip/ring, and the bilateral variant with
// the square Jacobian J' = (JᵀJ)^½ (Eqs. 10–13).
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>

#include "analysis/point_sets.hpp"
#include "bbn/analysis/dda.hpp"
#include "bbn/analysis/spectrum.hpp"
#include "bbn/core/error.hpp"

namespace bbn {
namespace {

using testing::poisson_disk;
using testing::white_noise;

// Mean of the radial mean over radii in [a, b] (spacings).
double band(const RadialProfile& r, double a, double b) {
  double s = 0;
  int n = 0;
  for (std::size_t k = 0; k < r.mean.size(); ++k)
    if (r.radius[k] >= a && r.radius[k] <= b && std::isfinite(r.mean[k])) s += r.mean[k], ++n;
  return s / n;
}
double band_anisotropy(const RadialProfile& r, double a, double b) {
  double s = 0;
  int n = 0;
  for (std::size_t k = 0; k < r.mean.size(); ++k)
    if (r.radius[k] >= a && r.radius[k] <= b && std::isfinite(r.anisotropy_db[k]))
      s += r.anisotropy_db[k], ++n;
  return s / n;
}

TEST(Dda, CosineKernelReproducesFourierSpectrum) {
  // The DDA identity: P(f) = 1 + (1/N) Σ_{i≠j} cos(2π f·(s_i − s_j)), over all differences.
  const PlanarDomain torus = PlanarDomain::unit_square(true);
  for (const SampleSet& s : {white_noise(300, 5), poisson_disk(0.05, 6)}) {
    DdaOptions o;
    o.range = 1e6;  // every pair
    const Differences d = gather_differences(s, torus, o);
    ASSERT_EQ(d.weight.size(), s.size() * (s.size() - 1));
    const CentredGrid viaDda = cosine_kernel_spectrum(d, s.size(), 16);
    SpectrumOptions so;
    so.frequencies = 16;
    so.method = SpectrumMethod::Exact;
    const PowerSpectrum p = periodogram(s.positions.data(), s.size(), so);
    for (std::size_t i = 0; i < p.power.values.size(); ++i)
      EXPECT_NEAR(viaDda.values[i], p.power.values[i], 1e-8 * (1 + p.power.values[i]));
  }
}

TEST(Dda, WhiteNoiseIsFlat) {
  DdaOptions o;
  std::vector<SampleSet> sets{white_noise(6000, 1), white_noise(6000, 2)};
  const RadialProfile torus = radial_profile(dda(sets, PlanarDomain::unit_square(true), o));
  EXPECT_NEAR(band(torus, 0.2, 1.5), 1.0, 0.06);
  EXPECT_NEAR(band(torus, 1.5, 3.8), 1.0, 0.04);
  // On the bounded square the edge correction keeps it flat; without it, fewer long differences.
  const PlanarDomain square = PlanarDomain::unit_square(false);
  const RadialProfile flat = radial_profile(dda(sets, square, o));
  EXPECT_NEAR(band(flat, 0.2, 1.5), 1.0, 0.06);
  EXPECT_NEAR(band(flat, 1.5, 3.8), 1.0, 0.04);
  o.edge_correction = false;
  const RadialProfile raw = radial_profile(dda(sets, square, o));
  EXPECT_GT(band(raw, 0.1, 1.0) - band(raw, 3.0, 3.9), 0.03);
}

TEST(Dda, PoissonDiskShowsDipRingAndFlatOutside) {
  const double N0 = 3000, dmax = std::sqrt(2.0 / (std::sqrt(3.0) * N0));
  std::vector<SampleSet> sets{poisson_disk(0.75 * dmax, 31), poisson_disk(0.75 * dmax, 32)};
  const DdaResult res = dda(sets, PlanarDomain::unit_square(true), {});
  EXPECT_EQ(res.sets, 2);
  EXPECT_NEAR(res.spacing, 1.0 / std::sqrt(double(sets[0].size())), 0.02 * res.spacing);
  const RadialProfile r = radial_profile(res);
  const double rs = 0.75 * dmax / res.spacing;  // the disk radius, in spacings
  EXPECT_LT(band(r, 0, 0.8 * rs), 0.05);        // nothing closer than r (up to the kernel)
  const double peak = radial_peak(r, 0.1);
  EXPECT_GT(peak, 0.9 * rs);
  EXPECT_LT(peak, 1.5 * rs);
  EXPECT_GT(r.mean[std::size_t(std::lround(peak / res.bin))], 1.3);
  EXPECT_NEAR(band(r, 2.5, 3.8), 1.0, 0.06);
}

TEST(Dda, SquareJacobianIsTheSymmetricRoot) {
  // Eqs. 10–12: J'ᵀJ' = JᵀJ with J' symmetric positive definite.
  for (const Eigen::Matrix2d& m :
       {Eigen::Matrix2d{{5, 0}, {0, 1}}, Eigen::Matrix2d{{2, 0.7}, {0.7, 1.3}},
        Eigen::Matrix2d{{1, 0}, {0, 1}}}) {
    const Eigen::Matrix2d j = square_jacobian(m);
    EXPECT_NEAR((j.transpose() * j - m).norm(), 0.0, 1e-12);
    EXPECT_NEAR(j(0, 1), j(1, 0), 1e-15);
    EXPECT_GT(j.determinant(), 0);
  }
  EXPECT_NEAR(mean_square_jacobian_eigenvalue(PlanarDomain::unit_square(false), {1, 9}), 1.0,
              1e-12);
}

TEST(Dda, BilateralVariantUndoesTheLiftedMetric) {
  // v = x with σv = ½: JᵀJ = diag(1 + 4, 1), so a set uniform on M is Poisson disk in (√5 x, y).
  // Its bilateral DDA is isotropic blue noise; its plain DDA is a squashed, anisotropic ring.
  const double sv = 0.5, k = std::sqrt(1 + 1 / (sv * sv));
  const PlanarDomain ramp = PlanarDomain::analytic(AnalyticFeature::Ramp, false, 256);
  const double N0 = 3000, A = k, dmax = std::sqrt(2.0 * A / (std::sqrt(3.0) * N0));
  std::vector<SampleSet> sets;
  for (int i = 0; i < 2; ++i) {
    SampleSet s = poisson_disk(0.75 * dmax, 40 + i, k, 1.0, false);
    for (std::size_t j = 0; j < s.size(); ++j) s.positions[2 * j] /= k;
    sets.push_back(std::move(s));
  }
  DdaOptions o;
  o.variant = DdaVariant::Bilateral;
  o.metric = {1.0, sv};
  const DdaResult b = dda(sets, ramp, o);
  EXPECT_NEAR(b.mean_eigenvalue, (k + 1) / 2, 0.02);
  o.variant = DdaVariant::Uniform;
  const DdaResult u = dda(sets, ramp, o);
  const RadialProfile rb = radial_profile(b), ru = radial_profile(u);
  const double rs = 0.75 * dmax / std::sqrt(A / double(sets[0].size()));  // disk radius in spacings
  EXPECT_LT(band(rb, 0, 0.7 * rs), 0.08);                                 // a clean hole...
  EXPECT_GT(*std::max_element(rb.mean.begin(), rb.mean.end()), 1.3);      // ...a ring...
  EXPECT_NEAR(band(rb, 2.5, 3.8), 1.0, 0.08);                             // ...and flat outside
  const double ab = band_anisotropy(rb, 0.5, 2.0), au = band_anisotropy(ru, 0.5, 2.0);
  EXPECT_LT(ab + 4.0, au) << "bilateral " << ab << " dB, uniform " << au << " dB";
}

TEST(Dda, AdaptiveWithConstantRadiusIsUniform) {
  SampleSet s = poisson_disk(0.02, 9);
  s.radius.assign(s.size(), 0.02);
  DdaOptions o;
  const DdaResult u = dda({s}, PlanarDomain::unit_square(true), o);
  o.variant = DdaVariant::Adaptive;
  const DdaResult a = dda({s}, PlanarDomain::unit_square(true), o);
  ASSERT_EQ(a.histogram.values.size(), u.histogram.values.size());
  for (std::size_t i = 0; i < a.histogram.values.size(); ++i)
    EXPECT_NEAR(a.histogram.values[i], u.histogram.values[i], 1e-9);
}

TEST(Dda, AdaptiveNormalisesTwoDensities) {
  // Left half Poisson disk at radius r, right half at r/2, each with its radius column: the
  // adaptive DDA has one clean hole; the uniform one mixes two rings.
  const double r = 0.03;
  SampleSet s(2, 0);
  for (auto [rad, x0, seed] : {std::tuple{r, 0.0, 1}, std::tuple{r / 2, 0.5, 2}}) {
    const SampleSet h = poisson_disk(rad, seed, 0.5, 1.0, false);
    for (std::size_t i = 0; i < h.size(); ++i) {
      s.positions.push_back(h.positions[2 * i] + x0), s.positions.push_back(h.positions[2 * i + 1]);
      s.radius.push_back(rad);
    }
  }
  DdaOptions o;
  o.variant = DdaVariant::Adaptive;
  const DdaResult a = dda({s}, PlanarDomain::unit_square(false), o);
  const RadialProfile ra = radial_profile(a);
  // Same-half pairs are ≥ r apart, so their χ = d·2r̄/(2r) ≥ r̄: the hole has radius r̄ for both
  // densities (only pairs across the seam fall inside).
  o.variant = DdaVariant::Uniform;
  const RadialProfile ru = radial_profile(dda({s}, PlanarDomain::unit_square(false), o));
  // The adaptive hole is deeper than the uniform one over the same inner band.
  EXPECT_LT(band(ra, 0, 0.4), 0.05);
  EXPECT_GT(*std::max_element(ra.mean.begin(), ra.mean.end()),
            *std::max_element(ru.mean.begin(), ru.mean.end()));
}

TEST(Dda, RejectsBadOptions) {
  const auto s = white_noise(100, 1);
  DdaOptions o;
  o.resolution = 100;
  EXPECT_THROW(dda({s}, PlanarDomain::unit_square(true), o), InputError);
  o = {};
  o.range = -1;
  EXPECT_THROW(dda({s}, PlanarDomain::unit_square(true), o), InputError);
  EXPECT_THROW(dda({}, PlanarDomain::unit_square(true), {}), InputError);
  EXPECT_THROW(parse_dda_variant("warped"), InputError);
  EXPECT_EQ(parse_dda_variant("bilateral"), DdaVariant::Bilateral);
}

}  // namespace
}  // namespace bbn
