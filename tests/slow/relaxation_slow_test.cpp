// The issue-4 acceptance targets at full size: Lloyd on the 1024² torus, and CCVT on camera.png
// with σv = 9. The measured figures are printed (docs/EXPERIMENTS.md, "Relaxation (issue 4)").
// Both still DISABLED. Measured (build-relax, Release, fifth pass: exact sub-pixel cells, Anderson
// acceleration): Lloyd ρ 0.750 → 0.775–0.797 over dart-throwing seeds 1–3 (E 4.35e-5 → 3.96e-5,
// monotone); target 0.8 not met (300 iterations: 0.807, so it is Lloyd's slow annealing of lattice
// defects, not the pixel discretisation). CCVT camera 10,000 sites passes only because the
// separation safeguard holds the closest pairs at 0.75 d_max (ρ 0.750 → 0.750, without it 0.03);
// Voronoi energy 4.33e-5 → 4.19e-5, CCVT energy 1.8e-4 → 6.5e-5, edge share 0.341 → 0.342, ~6 s.
// Run with --gtest_also_run_disabled_tests.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "bbn/analysis/spacing.hpp"
#include "bbn/io/image.hpp"
#include "bbn/synthesis/dart_throwing.hpp"
#include "bbn/synthesis/relaxation.hpp"

namespace bbn {
namespace {

TEST(RelaxSlow, DISABLED_LloydTorus4096Sites1024GridReachesRho08) {
  const BilateralMetric m = BilateralMetric::spatial();
  const DiscreteDomain d = DiscreteDomain::grid(1024, 1024, true, {.metric = m});
  DartThrowingOptions o;
  o.target_count = 4096;
  o.metric = m;
  const SampleSet init = throw_darts(PlanarDomain::unit_square(true), o).samples;
  const RelaxationResult r = relax(d, init, {.method = RelaxationMethod::Lloyd, .iterations = 100});
  const double rho0 = spacing(init, m, 1.0, {true, 1, 1}).rho;
  const double rho = spacing(r.samples, m, 1.0, {true, 1, 1}).rho;
  std::printf("lloyd torus: rho %.3f -> %.3f, E %.6e -> %.6e, %.1f s\n", rho0, rho, r.energy_before,
              r.energy_after, r.seconds);
  for (std::size_t k = 1; k < r.energy_history.size(); ++k)
    EXPECT_LE(r.energy_history[k], r.energy_history[k - 1] * (1 + 1e-12));
  EXPECT_GE(rho, 0.8);
}

// Fraction of the samples on "edge" pixels, where the lifted area element √det(JᵀJ) is at least
// twice the flat value 1/σp².
double edge_fraction(const DiscreteDomain& d, const SampleSet& s, const std::vector<char>& edge) {
  const double h = d.width() / d.grid_width();
  std::size_t on = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const int x = std::min(int(s.position(i)[0] / h), d.grid_width() - 1);
    const int y = std::min(int(s.position(i)[1] / h), d.grid_height() - 1);
    on += edge[std::size_t(y) * d.grid_width() + x] != 0;
  }
  return double(on) / double(s.size());
}

TEST(RelaxSlow, DISABLED_CcvtCameraSigma9BeatsDartThrowing) {
  const BilateralMetric m{1.0, 9.0};
  const PlanarDomain p = PlanarDomain::from_raster(
      io::load_image(BBN_SOURCE_DIR "/data/camera.png", io::ImageChannels::Grey));
  const DiscreteDomain d = DiscreteDomain::from_planar(p, {.metric = m});
  DartThrowingOptions o;
  o.target_count = 10000;
  o.metric = m;
  const SampleSet init = throw_darts(p, o).samples;
  const RelaxationResult r = relax(d, init, {.method = RelaxationMethod::Ccvt, .iterations = 10});
  const double A = d.lifted_area();
  const double rho0 = spacing(init, m, A).rho, rho = spacing(r.samples, m, A).rho;

  std::vector<char> edge(d.size());
  double edge_area = 0, edge_lifted = 0;
  const double flat = m.inv_sigma_p() * m.inv_sigma_p();
  for (std::size_t k = 0; k < d.size(); ++k) {
    const double* J = d.jtj(k);
    edge[k] = std::sqrt(J[0] * J[2] - J[1] * J[1]) >= 2 * flat;
    edge_area += edge[k] ? d.weight(k) : 0;
    edge_lifted += edge[k] ? d.mass(k) : 0;
  }
  edge_area /= d.width() * d.height(), edge_lifted /= d.total_mass();
  const double f0 = edge_fraction(d, init, edge), f = edge_fraction(d, r.samples, edge);
  std::printf(
      "ccvt camera: rho %.3f -> %.3f, E(Voronoi) %.6e -> %.6e, E(CCVT) %.6e -> %.6e, %.1f s\n"
      "  edge pixels: %.3f of the area, %.3f of the lifted area; samples on them: %.3f -> %.3f\n",
      rho0, rho, r.energy_before, r.energy_after, r.energy_history.front(), r.energy_history.back(),
      r.seconds, edge_area, edge_lifted, f0, f);
  EXPECT_GE(rho, 0.75);
  EXPECT_GT(rho, rho0);
  EXPECT_LT(r.energy_after, r.energy_before);
  // Samples still gather along edges: far denser there than the area share, about the lifted
  // share, and not fewer than dart throwing put there.
  EXPECT_GT(f, 2 * edge_area);
  EXPECT_GT(f, 0.8 * edge_lifted);
  EXPECT_GT(f, 0.9 * f0);
}

}  // namespace
}  // namespace bbn
