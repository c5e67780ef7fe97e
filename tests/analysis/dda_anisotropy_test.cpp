// Oracle tests of the anisotropic DDA (Wei and Wang 2011, Eq. 15; issue 18): an isotropic Poisson
// disk set mapped by a known linear or smooth map is anisotropic under the uniform DDA, and the
// anisotropic DDA with the map's field J̇ undoes it. The oracles are closed forms (χ = J̇d/E(λ) for a
// constant field) and the original set's own uniform DDA, not the sampler.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <vector>

#include "analysis/point_sets.hpp"
#include "bbn/analysis/dda.hpp"
#include "bbn/core/error.hpp"
#include "bbn/domain/anisotropy_field.hpp"

namespace bbn {
namespace {

using testing::from_xy;
using testing::poisson_disk;
using testing::white_noise;

constexpr double kPi = std::numbers::pi;

double anisotropy(const DdaResult& r) {
  return mean_anisotropy_db(radial_profile(r), 0.5);
}

// Mean anisotropy over the ring band [0.7, 1.6] spacings, where a stretch shows most.
double ring_anisotropy(const DdaResult& r) {
  const RadialProfile p = radial_profile(r);
  double s = 0;
  int n = 0;
  for (std::size_t k = 0; k < p.radius.size(); ++k)
    if (p.radius[k] >= 0.7 && p.radius[k] <= 1.6 && std::isfinite(p.anisotropy_db[k]))
      s += p.anisotropy_db[k], ++n;
  return s / n;
}

DdaOptions uniform_options() {
  DdaOptions o;
  o.variant = DdaVariant::Uniform;
  o.resolution = 81;
  return o;
}

DdaOptions anisotropic_options(const AnisotropyField& f) {
  DdaOptions o = uniform_options();
  o.variant = DdaVariant::Anisotropic;
  o.metric = BilateralMetric::spatial();
  o.anisotropy = &f;
  return o;
}

// x → (x/√k, √k·y): the unit torus onto the torus [0, 1/√k) × [0, √k) (k ≥ 1), or with `swap`
// (√k·x, y/√k) onto [0, √k) × [0, 1/√k).
SampleSet squeeze(const SampleSet& s, double k, bool swap) {
  std::vector<double> xy(s.positions);
  const double r = std::sqrt(k);
  for (std::size_t i = 0; i < xy.size(); i += 2) {
    xy[i] *= swap ? r : 1 / r;
    xy[i + 1] *= swap ? 1 / r : r;
  }
  return from_xy(xy);
}

TEST(DdaAnisotropy, ParsesAndNamesTheVariant) {
  EXPECT_EQ(parse_dda_variant("anisotropic"), DdaVariant::Anisotropic);
  EXPECT_EQ(to_string(DdaVariant::Anisotropic), "anisotropic");
  EXPECT_THROW(parse_dda_variant("anisotropy"), InputError);
}

TEST(DdaAnisotropy, RejectsAMissingOrMisfittingField) {
  const SampleSet s = white_noise(200, 3);
  const PlanarDomain dom = PlanarDomain::unit_square(false);
  DdaOptions o = uniform_options();
  o.variant = DdaVariant::Anisotropic;
  EXPECT_THROW(dda({s}, dom, o), InputError);  // no field
  const AnisotropyField torus = AnisotropyField::constant(2, 0, 1, 1, true);
  o.anisotropy = &torus;
  EXPECT_THROW(dda({s}, dom, o), InputError);  // periodicity differs
  const AnisotropyField wide = AnisotropyField::constant(2, 0, 2, 0.5, false);
  o.anisotropy = &wide;
  EXPECT_THROW(dda({s}, dom, o), InputError);  // extent differs
}

// Closed form: for a constant field and σv = ∞, J' = √M/σp = J̇/σp, so χ = J̇d/(σp·E(λ)) with
// E(λ) = (√k + 1/√k)/(2σp), and s0 = √(A/(σp²N))/E(λ). Brute force over all pairs, with √M taken
// by an eigendecomposition of the field's stored (float) M, to 1e-9.
TEST(DdaAnisotropy, ConstantFieldTransformsDifferencesByTheJacobian) {
  const double k = 3, theta = 0.4, sp = 0.5;
  const SampleSet s = white_noise(300, 11);
  const PlanarDomain dom = PlanarDomain::unit_square(false);
  const AnisotropyField f = AnisotropyField::constant(k, theta, 1, 1, false);
  DdaOptions o = anisotropic_options(f);
  o.metric = BilateralMetric{sp, std::numeric_limits<double>::infinity()};
  const Differences d = gather_differences(s, dom, o);

  const double c = std::cos(theta), sn = std::sin(theta), rk = std::sqrt(k);
  Eigen::Matrix2d R;
  R << c, -sn, sn, c;
  const Eigen::Matrix2d Jexact = R * Eigen::Vector2d(rk, 1 / rk).asDiagonal() * R.transpose();
  const Raster& mr = f.metric_raster();
  Eigen::Matrix2d M;
  M << mr.at(0, 0, 0), mr.at(0, 0, 1), mr.at(0, 0, 1), mr.at(0, 0, 2);
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(M);
  const Eigen::Vector2d root = es.eigenvalues().cwiseSqrt();
  const Eigen::Matrix2d Jd = es.eigenvectors() * root.asDiagonal() * es.eigenvectors().transpose();
  ASSERT_LT((Jd - Jexact).cwiseAbs().maxCoeff(), 1e-6);  // the field's J̇ is the stretch's
  const double E = 0.5 * (root[0] + root[1]) / sp;
  EXPECT_NEAR(E, 0.5 * (rk + 1 / rk) / sp, 1e-6);
  EXPECT_NEAR(d.spacing, std::sqrt(1.0 / (sp * sp * 300.0)) / E, 1e-9);
  const double bin = 2.0 * o.range / o.resolution;
  const double window = (o.range + 3.0 * o.kernel_sigma * bin) * d.spacing;

  std::vector<std::array<double, 3>> want, got;
  for (std::size_t i = 0; i < s.size(); ++i)
    for (std::size_t j = 0; j < s.size(); ++j) {
      if (i == j) continue;
      const Eigen::Vector2d dp(s.positions[2 * j] - s.positions[2 * i],
                               s.positions[2 * j + 1] - s.positions[2 * i + 1]);
      const Eigen::Vector2d chi = Jd * dp / (sp * E);
      if (std::abs(chi.x()) > window || std::abs(chi.y()) > window) continue;
      const double w = 1.0 / ((1 - std::abs(dp.x())) * (1 - std::abs(dp.y())));
      want.push_back({chi.x(), chi.y(), w});
    }
  for (std::size_t m = 0; m < d.weight.size(); ++m)
    got.push_back({d.chi[2 * m], d.chi[2 * m + 1], d.weight[m]});
  std::sort(want.begin(), want.end());
  std::sort(got.begin(), got.end());
  ASSERT_EQ(got.size(), want.size());
  ASSERT_GT(got.size(), 1000u);
  for (std::size_t m = 0; m < got.size(); ++m)
    for (int t = 0; t < 3; ++t) ASSERT_NEAR(got[m][t], want[m][t], 1e-9) << m;
}

// The identity field is the bilateral variant (up to the lifted area's float sum).
TEST(DdaAnisotropy, IdentityFieldIsTheBilateralVariant) {
  const PlanarDomain dom = PlanarDomain::analytic(AnalyticFeature::Circle, false, 64);
  const SampleSet s = white_noise(1500, 5);
  const AnisotropyField id = AnisotropyField::constant(1, 0, dom.width(), dom.height(), false);
  DdaOptions b = uniform_options();
  b.variant = DdaVariant::Bilateral;
  b.metric = BilateralMetric{1.0, 0.2};
  DdaOptions a = b;
  a.variant = DdaVariant::Anisotropic;
  a.anisotropy = &id;
  const DdaResult rb = dda({s}, dom, b), ra = dda({s}, dom, a);
  EXPECT_NEAR(ra.mean_eigenvalue, rb.mean_eigenvalue, 1e-12);
  EXPECT_NEAR(ra.spacing, rb.spacing, 1e-6 * rb.spacing);
  EXPECT_EQ(ra.pairs, rb.pairs);
  ASSERT_EQ(ra.histogram.values.size(), rb.histogram.values.size());
  for (std::size_t m = 0; m < ra.histogram.values.size(); ++m)
    ASSERT_NEAR(ra.histogram.values[m], rb.histogram.values[m], 1e-4) << m;
}

// An isotropic Poisson disk set squeezed by J̇⁻¹ (k = 4, along x and along y): its uniform DDA is
// strongly anisotropic; its anisotropic DDA with the constant field J̇ is the original set's
// uniform DDA (χ/s0 = J̇d/√(A/N) = the original difference over its spacing).
TEST(DdaAnisotropy, ConstantFieldUndoesAStretch) {
  const double k = 4;
  const SampleSet x = poisson_disk(0.02, 7);
  const DdaResult orig = dda({x}, PlanarDomain::unit_square(true), uniform_options());
  for (bool swap : {false, true}) {
    const SampleSet y = squeeze(x, k, swap);
    const PlanarDomain dom =
        swap ? PlanarDomain::pixel_grid(4, 1, true) : PlanarDomain::pixel_grid(1, 4, true);
    const AnisotropyField f =
        AnisotropyField::constant(k, swap ? kPi / 2 : 0.0, dom.width(), dom.height(), true);
    const DdaResult u = dda({y}, dom, uniform_options());
    const DdaResult a = dda({y}, dom, anisotropic_options(f));
    EXPECT_GT(ring_anisotropy(u), ring_anisotropy(orig) + 6.0) << swap;
    EXPECT_NEAR(ring_anisotropy(a), ring_anisotropy(orig), 0.5) << swap;
    EXPECT_NEAR(anisotropy(a), anisotropy(orig), 0.5) << swap;
    EXPECT_EQ(a.pairs, orig.pairs);
    for (std::size_t m = 0; m < a.histogram.values.size(); ++m)
      ASSERT_NEAR(a.histogram.values[m], orig.histogram.values[m], 1e-4) << m;
  }
}

// A smooth torus map φ(x) = x + (a/2π)(sin 2πy, sin 2πx), whose stretch direction varies over the
// domain. The field at y = φ(x) is J̇ = ((Dφ Dφᵀ)⁻¹)^½ (so |J̇ dy| = |dx| to first order), given per
// pixel of a 64² grid (x = φ⁻¹(y) by Newton). Over 4 sets (a lower noise floor) the mapped sets'
// uniform DDA is anisotropic; their anisotropic DDA is as isotropic as the originals'.
TEST(DdaAnisotropy, VaryingFieldUndoesASmoothWarp) {
  const double a = 0.45;
  auto phi = [&](const Eigen::Vector2d& x) {
    return Eigen::Vector2d(x.x() + a / (2 * kPi) * std::sin(2 * kPi * x.y()),
                           x.y() + a / (2 * kPi) * std::sin(2 * kPi * x.x()));
  };
  auto dphi = [&](const Eigen::Vector2d& x) {
    Eigen::Matrix2d D;
    D << 1, a * std::cos(2 * kPi * x.y()), a * std::cos(2 * kPi * x.x()), 1;
    return D;
  };
  const int G = 64;
  Raster abc(G, G, 3);
  for (int j = 0; j < G; ++j)
    for (int i = 0; i < G; ++i) {
      const Eigen::Vector2d y((i + 0.5) / G, (j + 0.5) / G);
      Eigen::Vector2d x = y;
      for (int it = 0; it < 50; ++it) x -= dphi(x).inverse() * (phi(x) - y);
      ASSERT_LT((phi(x) - y).norm(), 1e-12);
      const Eigen::Matrix2d D = dphi(x);
      const Eigen::Matrix2d M = (D * D.transpose()).inverse();
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(M);
      const Eigen::Matrix2d J = es.eigenvectors() * es.eigenvalues().cwiseSqrt().asDiagonal() *
                                es.eigenvectors().transpose();
      abc.at(i, j, 0) = float(J(0, 0)), abc.at(i, j, 1) = float(J(0, 1));
      abc.at(i, j, 2) = float(J(1, 1));
    }
  const AnisotropyField f = AnisotropyField::from_jacobians(abc, 1, 1, true);
  const PlanarDomain dom = PlanarDomain::unit_square(true);

  std::vector<SampleSet> xs, ys;
  for (std::uint64_t seed : {9, 10, 11, 12}) {
    const SampleSet x = poisson_disk(0.02, seed);
    std::vector<double> yx(x.positions.size());
    for (std::size_t i = 0; i < yx.size(); i += 2) {
      const Eigen::Vector2d y = phi({x.positions[i], x.positions[i + 1]});
      yx[i] = y.x() - std::floor(y.x()), yx[i + 1] = y.y() - std::floor(y.y());
    }
    xs.push_back(x), ys.push_back(from_xy(yx));
  }
  const double orig = ring_anisotropy(dda(xs, dom, uniform_options()));
  const double u = ring_anisotropy(dda(ys, dom, uniform_options()));
  const double an = ring_anisotropy(dda(ys, dom, anisotropic_options(f)));
  // Measured: orig −26.4, u −23.4, an −26.3 dB (independent seeds differ from orig by ~0.3 dB).
  EXPECT_GT(u, orig + 2.0);
  EXPECT_NEAR(an, orig, 0.5);
}

}  // namespace
}  // namespace bbn
