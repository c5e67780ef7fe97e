// Anisotropic relaxation (issue #18; paper Section 4.2 "Non-uniformity"): J̇ in the discrete
// domain's distance and Jacobian, the exact anisotropic Voronoi step, Lloyd and CCVT with J̇.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>
#include <vector>

#include "bbn/core/error.hpp"
#include "bbn/core/rng.hpp"
#include "bbn/domain/anisotropy_field.hpp"
#include "bbn/synthesis/relaxation.hpp"

namespace bbn {
namespace {

const BilateralMetric kSpatial = BilateralMetric::spatial();  // σv = ∞ (the grids have no features)

SampleSet random_sites(const DiscreteDomain& d, std::size_t n, std::uint64_t seed) {
  Rng rng(seed);
  SampleSet s(2, d.feature_dim());
  for (std::size_t i = 0; i < n; ++i) {
    const double p[2] = {rng.uniform() * d.width(), rng.uniform() * d.height()};
    std::vector<double> v(d.feature_dim());
    d.feature_at(p, v.data());
    s.push_back(p, v);
  }
  return s;
}

void expect_monotone(const std::vector<double>& e) {
  ASSERT_GE(e.size(), 2u);
  for (std::size_t k = 1; k < e.size(); ++k)
    EXPECT_LE(e[k], e[k - 1] * (1 + 1e-12)) << "energy rose at iteration " << k;
  EXPECT_LT(e.back(), e.front());
}

// The anisotropic d² of the pair rule written out from the field (the oracle): Δpᵀ (M(x) +
// M(s))/2 Δp/σp² + |Δv|²/σv², M from AnisotropyField::metric, Δp wrapped by hand.
double oracle_d2(const DiscreteDomain& d, const AnisotropyField& f, std::size_t k,
                 const SampleSet& s, std::size_t i) {
  const double* x = d.position(k);
  const double* p = &s.positions[2 * i];
  double dx = x[0] - p[0], dy = x[1] - p[1];
  if (d.toroidal()) {
    dx -= d.width() * std::round(dx / d.width());
    dy -= d.height() * std::round(dy / d.height());
  }
  double Mx[3], Ms[3];
  f.metric(x[0], x[1], Mx);
  f.metric(p[0], p[1], Ms);
  const double a = 0.5 * (Mx[0] + Ms[0]), b = 0.5 * (Mx[1] + Ms[1]), c = 0.5 * (Mx[2] + Ms[2]);
  const double ip = d.metric().inv_sigma_p();
  double e = (a * dx * dx + 2 * b * dx * dy + c * dy * dy) * ip * ip;
  if (!d.metric().spatial_only())
    for (int c2 = 0; c2 < d.feature_dim(); ++c2) {
      const double dv = d.feature(k)[c2] - s.features[i * d.feature_dim() + c2];
      e += dv * dv * d.metric().inv_sigma_v() * d.metric().inv_sigma_v();
    }
  return e;
}

// Every dense point's owner is a brute-force argmin of the oracle d² (ties aside: its distance is
// the minimum to rounding), and the anisotropy changes some owners against the isotropic argmin.
void check_voronoi_brute_force(const DiscreteDomain& d, const AnisotropyField& f,
                               const SampleSet& s) {
  const auto owner = voronoi_assign(d, s);
  std::size_t differs = 0;
  for (std::size_t k = 0; k < d.size(); ++k) {
    double best = std::numeric_limits<double>::infinity(), iso_best = best;
    std::size_t iso = 0;
    for (std::size_t i = 0; i < s.size(); ++i) {
      best = std::min(best, oracle_d2(d, f, k, s, i));
      const double* p = &s.positions[2 * i];
      const double dx = d.delta_x(d.position(k)[0], p[0]), dy = d.delta_y(d.position(k)[1], p[1]);
      if (dx * dx + dy * dy < iso_best) iso_best = dx * dx + dy * dy, iso = i;
    }
    const double got = oracle_d2(d, f, k, s, owner[k]);
    ASSERT_LE(got, best * (1 + 1e-9) + 1e-300) << "dense point " << k;
    differs += owner[k] != iso;
  }
  EXPECT_GT(differs, d.size() / 20) << "the field hardly changed the tessellation";
  // The hint only speeds the search up.
  std::vector<std::uint32_t> wrong(d.size(), 0);
  EXPECT_EQ(voronoi_assign(d, s, wrong), owner);
}

TEST(AnisotropicDomain, StoresMetricAndAnisotropicJacobian) {
  const DiscreteDomain iso = DiscreteDomain::grid(32, 24, true, {.metric = kSpatial});
  const AnisotropyField f = AnisotropyField::constant(3, 0.4, iso.width(), iso.height(), true);
  const DiscreteDomain d =
      DiscreteDomain::grid(32, 24, true, {.metric = kSpatial, .anisotropy = &f});
  ASSERT_TRUE(d.anisotropic());
  EXPECT_EQ(iso.anisotropy_metric(0), nullptr);
  double M[3];
  f.metric(0.3, 0.2, M);
  // det J̇ = 1: the lifted area is the isotropic one.
  EXPECT_NEAR(M[0] * M[2] - M[1] * M[1], 1.0, 1e-5);
  EXPECT_NEAR(d.lifted_area(), iso.lifted_area(), 1e-5 * iso.lifted_area());
  for (std::size_t k : {std::size_t(0), std::size_t(100), d.size() - 1}) {
    const double* Mk = d.anisotropy_metric(k);
    for (int c = 0; c < 3; ++c) {
      EXPECT_EQ(Mk[c], M[c]);
      EXPECT_EQ(d.jtj(k)[c], M[c]);  // σp = 1, no features: JᵀJ = M
    }
  }
  // The stretch direction θ = 0.4: M's larger eigenvector (k = 3 → eigenvalue 3).
  const double c = std::cos(0.4), s = std::sin(0.4);
  EXPECT_NEAR(M[0] * c * c + 2 * M[1] * c * s + M[2] * s * s, 3.0, 1e-5);
}

TEST(AnisotropicDomain, RejectsAFieldThatDoesNotFit) {
  const DiscreteDomain g = DiscreteDomain::grid(16, 8, false, {.metric = kSpatial});
  const AnisotropyField wrong_extent = AnisotropyField::constant(2, 0, 1, 1, false);
  EXPECT_THROW(
      DiscreteDomain::grid(16, 8, false, {.metric = kSpatial, .anisotropy = &wrong_extent}),
      InputError);
  const AnisotropyField wrong_torus = AnisotropyField::constant(2, 0, g.width(), g.height(), true);
  EXPECT_THROW(DiscreteDomain::grid(16, 8, false, {.metric = kSpatial, .anisotropy = &wrong_torus}),
               InputError);
  const PlanarDomain p = PlanarDomain::analytic(AnalyticFeature::Circle, false, 32);
  const AnisotropyField coarse = AnisotropyField::rotating(2, 16, p.width(), p.height(), false);
  EXPECT_THROW(DiscreteDomain::from_planar(p, {.metric = kSpatial, .anisotropy = &coarse}),
               InputError);
}

TEST(AnisotropicVoronoi, MatchesBruteForceOnTorusAndSquare) {
  for (bool torus : {true, false}) {
    const DiscreteDomain iso = DiscreteDomain::grid(64, 48, torus, {.metric = kSpatial});
    const AnisotropyField c = AnisotropyField::constant(3, 0.5, iso.width(), iso.height(), torus);
    const AnisotropyField r = AnisotropyField::rotating(4, 32, iso.width(), iso.height(), torus);
    for (const AnisotropyField* f : {&c, &r}) {
      SCOPED_TRACE(f->description + (torus ? " torus" : " square"));
      const DiscreteDomain d =
          DiscreteDomain::grid(64, 48, torus, {.metric = kSpatial, .anisotropy = f});
      check_voronoi_brute_force(d, *f, random_sites(d, 150, 3));
    }
  }
}

TEST(AnisotropicVoronoi, MatchesBruteForceWithFeatures) {
  const BilateralMetric m{1.0, 0.3};
  for (bool torus : {true, false}) {
    const PlanarDomain p = PlanarDomain::analytic(AnalyticFeature::Circle, torus, 48);
    const AnisotropyField f = AnisotropyField::rotating(3, 48, p.width(), p.height(), torus);
    const DiscreteDomain d = DiscreteDomain::from_planar(p, {.metric = m, .anisotropy = &f});
    SCOPED_TRACE(torus ? "torus" : "square");
    check_voronoi_brute_force(d, f, random_sites(d, 120, 9));
  }
}

void expect_same_bytes(const RelaxationResult& a, const RelaxationResult& b) {
  ASSERT_EQ(a.samples.positions.size(), b.samples.positions.size());
  EXPECT_EQ(0, std::memcmp(a.samples.positions.data(), b.samples.positions.data(),
                           a.samples.positions.size() * sizeof(double)));
  EXPECT_EQ(a.samples.features, b.samples.features);
  EXPECT_EQ(a.energy_history, b.energy_history);
  EXPECT_EQ(a.owner, b.owner);
}

// J̇ = I runs the anisotropic code (per-point M, the pair rule, the lower-bounding tree with the
// true d² per candidate, the anisotropic pieces and safeguard) and must give today's bytes.
TEST(AnisotropicRelaxation, IdentityFieldGivesTheIsotropicResult) {
  const BilateralMetric m{1.0, 0.5};
  const PlanarDomain p = PlanarDomain::analytic(AnalyticFeature::Circle, true, 64);
  const AnisotropyField id = AnisotropyField::constant(1, 0, p.width(), p.height(), true);
  ASSERT_TRUE(id.identity());
  const DiscreteDomain iso = DiscreteDomain::from_planar(p, {.metric = m});
  const DiscreteDomain ani = DiscreteDomain::from_planar(p, {.metric = m, .anisotropy = &id});
  ASSERT_TRUE(ani.anisotropic());
  const SampleSet init = random_sites(iso, 120, 4);
  for (RelaxationMethod method : {RelaxationMethod::Ccvt, RelaxationMethod::Lloyd}) {
    SCOPED_TRACE(to_string(method));
    RelaxationOptions o;
    o.method = method;
    o.iterations = 6;
    expect_same_bytes(relax(iso, init, o), relax(ani, init, o));
  }
  // σv = ∞: with a field, Lloyd is the Anderson-accelerated sub-pixel map (not L-BFGS, whose
  // smooth energy is the isotropic one), i.e. the isotropic run with lbfgs_memory = 0.
  const DiscreteDomain giso = DiscreteDomain::grid(48, 48, true, {.metric = kSpatial});
  const AnisotropyField gid = AnisotropyField::constant(1, 0, giso.width(), giso.height(), true);
  const DiscreteDomain gani =
      DiscreteDomain::grid(48, 48, true, {.metric = kSpatial, .anisotropy = &gid});
  const SampleSet ginit = random_sites(giso, 90, 5);
  RelaxationOptions o;
  o.method = RelaxationMethod::Lloyd;
  o.iterations = 8;
  RelaxationOptions no_lbfgs = o;
  no_lbfgs.lbfgs_memory = 0;
  expect_same_bytes(relax(giso, ginit, no_lbfgs), relax(gani, ginit, o));
  // (Not vacuous: the isotropic σv = ∞ default, L-BFGS, ends elsewhere.)
  EXPECT_NE(relax(giso, ginit, o).samples.positions,
            relax(giso, ginit, no_lbfgs).samples.positions);
  o.method = RelaxationMethod::Ccvt;
  expect_same_bytes(relax(giso, ginit, o), relax(gani, ginit, o));
}

TEST(AnisotropicRelaxation, EnergyNeverIncreases) {
  for (bool torus : {true, false}) {
    const DiscreteDomain iso = DiscreteDomain::grid(80, 80, torus, {.metric = kSpatial});
    const AnisotropyField c = AnisotropyField::constant(3, 0.3, iso.width(), iso.height(), torus);
    const AnisotropyField r = AnisotropyField::rotating(3, 40, iso.width(), iso.height(), torus);
    for (const AnisotropyField* f : {&c, &r}) {
      const DiscreteDomain d =
          DiscreteDomain::grid(80, 80, torus, {.metric = kSpatial, .anisotropy = f});
      const SampleSet init = random_sites(d, 160, 6);
      for (RelaxationMethod method : {RelaxationMethod::Lloyd, RelaxationMethod::Ccvt}) {
        SCOPED_TRACE(f->description + (torus ? " torus " : " square ") + to_string(method));
        RelaxationOptions o;
        o.method = method;
        o.iterations = 8;
        const RelaxationResult res = relax(d, init, o);
        expect_monotone(res.energy_history);
        // energy_after is Eq. 5 of the final Voronoi cells: the brute-force oracle's sum.
        const auto owner = voronoi_assign(d, res.samples);
        EXPECT_NEAR(bilateral_energy(d, res.samples, owner), res.energy_after,
                    1e-9 * res.energy_after);
      }
    }
  }
  // With features too (σv < ∞, the Anderson map on anisotropic pieces).
  const PlanarDomain p = PlanarDomain::analytic(AnalyticFeature::Circle, false, 64);
  const AnisotropyField f = AnisotropyField::rotating(3, 64, p.width(), p.height(), false);
  const DiscreteDomain d =
      DiscreteDomain::from_planar(p, {.metric = BilateralMetric{1.0, 0.5}, .anisotropy = &f});
  const SampleSet init = random_sites(d, 120, 8);
  for (RelaxationMethod method : {RelaxationMethod::Lloyd, RelaxationMethod::Ccvt}) {
    SCOPED_TRACE(std::string("features ") + to_string(method));
    RelaxationOptions o;
    o.method = method;
    o.iterations = 6;
    expect_monotone(relax(d, init, o).energy_history);
  }
}

// The mean nearest-neighbour distance (Euclidean, brute force, wrapped on the torus) of the sites
// after the area-preserving map x' = √κ x, y' = y/√κ (J̇ of the constant field of stretch κ along
// x). The map does not change the distribution of a Poisson set, so for a random set this is flat
// in κ; a set whose spacing along x is κ times smaller than along y is evenly spaced, its mean
// nearest neighbour largest, after the map by its own κ. No metric chooses the neighbours.
double mapped_mean_nn(const DiscreteDomain& d, const SampleSet& s, double kappa) {
  const double ax = std::sqrt(kappa), ay = 1 / ax;
  double sum = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t j = 0; j < s.size(); ++j) {
      if (j == i) continue;
      const double dx = ax * d.delta_x(s.positions[2 * j], s.positions[2 * i]);
      const double dy = ay * d.delta_y(s.positions[2 * j + 1], s.positions[2 * i + 1]);
      best = std::min(best, dx * dx + dy * dy);
    }
    sum += std::sqrt(best);
  }
  return sum / double(s.size());
}

// The κ of the map (2 % steps from 1/8 to 8) after which the sites are most evenly spaced.
double best_stretch(const DiscreteDomain& d, const SampleSet& s) {
  double best = 0, arg = 0;
  for (double kappa = 0.125; kappa <= 8; kappa *= 1.02)
    if (const double m = mapped_mean_nn(d, s, kappa); m > best) best = m, arg = kappa;
  return arg;
}

TEST(AnisotropicRelaxation, ConstantStretchSetsTheSpacingRatio) {
  const double k = 3;
  const DiscreteDomain iso = DiscreteDomain::grid(128, 128, true, {.metric = kSpatial});
  const AnisotropyField f = AnisotropyField::constant(k, 0, iso.width(), iso.height(), true);
  const DiscreteDomain d =
      DiscreteDomain::grid(128, 128, true, {.metric = kSpatial, .anisotropy = &f});
  const SampleSet init = random_sites(d, 256, 11);
  for (RelaxationMethod method : {RelaxationMethod::Ccvt, RelaxationMethod::Lloyd}) {
    SCOPED_TRACE(to_string(method));
    RelaxationOptions o;
    o.method = method;
    o.iterations = method == RelaxationMethod::Ccvt ? 10 : 40;
    const double stretched = best_stretch(d, relax(d, init, o).samples);
    EXPECT_NEAR(stretched, k, 0.1 * k);
    // Control: the same relaxation without the field is evenly spaced unmapped (κ ≈ 1).
    const double plain = best_stretch(iso, relax(iso, init, o).samples);
    EXPECT_NEAR(plain, 1.0, 0.1);
  }
}

}  // namespace
}  // namespace bbn
