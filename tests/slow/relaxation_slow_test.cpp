// The issue-4 acceptance targets at full size: Lloyd on the 1024² torus, and CCVT on camera.png
// with σv = 9. The measured figures are printed (docs/EXPERIMENTS.md, "Relaxation (issue 4)").
// The Lloyd and CCVT targets run in `make test`; the diagnosis without the safeguard is DISABLED:
//   bbn_slow_tests --gtest_also_run_disabled_tests --gtest_filter='RelaxSlow*:*RelaxSlowLloyd*'
// (Release, 2 shared cores). Measured, session 4:
// * Lloyd, σv = ∞ (L-BFGS on the sub-pixel CVT energy, 100 Voronoi evaluations, relocation rounds
//   at 30–90 %), dart-throwing seeds 1 / 2 / 3: ρ 0.750 → 0.823 / 0.825 / 0.823, ~10 s each.
//   Without the relocation rounds (relocate_below = 0) ρ 0.779 / 0.796 / 0.806: the lattice
//   defects of the local minimum set ρ, not the optimiser (seed 1 run to 300 evaluations: 0.782).
//   Over seeds 1–48: ρ ≥ 0.8 for 45 with relocation, 12 without, at about the same energy. The
//   test runs held-out seeds 17 / 18 / 19: ρ 0.825 / 0.806 / 0.790 (seed 19 is one of the three
//   misses among 17–48; docs/EXPERIMENTS.md), and asserts the measured claim (see the test).
// * CCVT camera, 10,000 sites: ρ 0.750012 → 0.750032 (held at the separation threshold: without
//   the safeguard ρ 0.020, 78 % of the sites closer than d_max/2 on edge pixels), Voronoi energy
//   4.331e-5 → 4.149e-5, mean NN 0.809 → 0.828 d_max, CCVT energy 1.231e-4 → 5.111e-5, edge
//   share 0.341 → 0.339, ~5 s. Deterministic; it runs in `make test` so that a change which loses
//   those margins (e.g. to the dart-throwing start) shows.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <utility>
#include <vector>

#include "bbn/analysis/spacing.hpp"
#include "bbn/io/image.hpp"
#include "bbn/synthesis/dart_throwing.hpp"
#include "bbn/synthesis/relaxation.hpp"

namespace bbn {
namespace {

// Sites (of N) whose nearest neighbour is closer than f·d_max, and the mean NN distance / d_max.
struct NnStats {
  std::size_t below = 0;
  double mean = 0;
};
NnStats nn_stats(const SampleSet& s, const BilateralMetric& m, double area, const Periodicity& per,
                 double f) {
  const auto nn = nearest_neighbours(lift_samples(s, m), 2 + s.feature_dim, per);
  const double dm = spacing(s, m, area, per).d_max;
  NnStats r;
  for (double x : nn.distance) r.below += x < f * dm;
  r.mean = nn.d_mean / dm;
  return r;
}

// One Lloyd run from a dart-throwing start: the per-start guarantees (evaluations, E never rises
// but at a relocation round, E lowered) are asserted here; ρ is returned.
double lloyd_rho(std::uint64_t seed) {
  const BilateralMetric m = BilateralMetric::spatial();
  const DiscreteDomain d = DiscreteDomain::grid(1024, 1024, true, {.metric = m});
  DartThrowingOptions o;
  o.target_count = 4096;
  o.metric = m;
  o.seed = seed;
  const SampleSet init = throw_darts(PlanarDomain::unit_square(true), o).samples;
  const RelaxationResult r = relax(d, init, {.method = RelaxationMethod::Lloyd, .iterations = 100});
  const Periodicity torus{true, 1, 1};
  const double rho0 = spacing(init, m, 1.0, torus).rho;
  const double rho = spacing(r.samples, m, 1.0, torus).rho;
  const NnStats nn = nn_stats(r.samples, m, 1.0, torus, 0.8);
  std::printf(
      "lloyd torus seed %d: rho %.4f -> %.4f, E(Eq. 5) %.6e -> %.6e, E(smooth) %.6e -> %.6e, "
      "sites with NN < 0.8 d_max %zu, mean NN %.3f d_max, %zu relocations in %zu rounds, %.1f s\n",
      int(seed), rho0, rho, r.energy_before, r.energy_after, r.energy_history.front(),
      r.energy_history.back(), nn.below, nn.mean, r.relocations, r.relocation_iterations.size(),
      r.seconds);
  EXPECT_EQ(r.iterations, 100) << seed;      // Voronoi evaluations, line-search trials included
  const auto& up = r.relocation_iterations;  // the only evaluations that may raise E
  for (std::size_t k = 1; k < r.energy_history.size(); ++k)
    if (std::find(up.begin(), up.end(), int(k)) == up.end()) {
      EXPECT_LE(r.energy_history[k], r.energy_history[k - 1] * (1 + 1e-12)) << seed << " " << k;
    }
  EXPECT_LT(r.energy_history.back(), r.energy_history.front()) << seed;
  return rho;
}

// The dart-throwing seeds are 17, 18, 19: the first three of the starts held out when the
// relocation schedule was chosen on seeds 1–16 (docs/EXPERIMENTS.md, "Lloyd's ρ ≥ 0.8: relocation
// rounds"), fixed before they were run here. The claim under test is the measured one: ρ ≥ 0.8 for
// about 90 % of starts (29 of the 32 held out), and no start far below (the lowest of all 48 is
// 0.790). So: every seed ≥ 0.78, and at least two of the three ≥ 0.8 (a start that met the claim's
// 90 % would pass this 97 % of the time). Measured: 0.825 / 0.806 / 0.790 — seed 19 is one of the
// three held-out misses (19, 36, 48), and the test shows it rather than run other seeds.
TEST(RelaxSlowLloyd, LloydTorus4096Sites1024GridReachesRho08OnHeldOutSeeds) {
  int reached = 0;
  for (std::uint64_t seed : {17, 18, 19}) {
    const double rho = lloyd_rho(seed);
    EXPECT_GE(rho, 0.78) << seed;
    reached += rho >= 0.8;
  }
  EXPECT_GE(reached, 2);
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

// Cells of the final assignment that are not one 4-connected piece, and their dense points outside
// the largest piece.
std::pair<std::size_t, std::size_t> fragmented_cells(const DiscreteDomain& d,
                                                     const std::vector<std::uint32_t>& owner,
                                                     std::size_t n) {
  std::vector<char> seen(d.size(), 0);
  std::vector<std::size_t> stack, largest(n, 0), count(n, 0);
  for (std::size_t k0 = 0; k0 < d.size(); ++k0) {
    ++count[owner[k0]];
    if (seen[k0]) continue;
    std::size_t size = 0;
    stack.assign(1, k0), seen[k0] = 1;
    while (!stack.empty()) {
      const std::size_t k = stack.back();
      stack.pop_back(), ++size;
      for (auto q : d.neighbours(k))
        if (!seen[q] && owner[q] == owner[k]) seen[q] = 1, stack.push_back(q);
    }
    largest[owner[k0]] = std::max(largest[owner[k0]], size);
  }
  std::size_t cells = 0, stray = 0;
  for (std::size_t i = 0; i < n; ++i)
    cells += count[i] != largest[i], stray += count[i] - largest[i];
  return {cells, stray};
}

struct CameraRun {
  DiscreteDomain d;
  SampleSet init;
  RelaxationResult r;
  std::vector<char> edge;
  double rho0 = 0, rho = 0, edge_area = 0, edge_lifted = 0, f0 = 0, f = 0;
  NnStats nn0{}, nn{};  // mean NN distance / d_max, and sites with NN < 0.5 d_max
};

CameraRun camera_ccvt(double min_separation) {
  const BilateralMetric m{1.0, 9.0};
  const PlanarDomain p = PlanarDomain::from_raster(
      io::load_image(BBN_SOURCE_DIR "/data/camera.png", io::ImageChannels::Grey));
  CameraRun c{DiscreteDomain::from_planar(p, {.metric = m}), {}, {}, {}};
  const DiscreteDomain& d = c.d;
  DartThrowingOptions o;
  o.target_count = 10000;
  o.metric = m;
  c.init = throw_darts(p, o).samples;
  c.r =
      relax(d, c.init,
            {.method = RelaxationMethod::Ccvt, .iterations = 10, .min_separation = min_separation});
  const double A = d.lifted_area();
  c.rho0 = spacing(c.init, m, A).rho, c.rho = spacing(c.r.samples, m, A).rho;
  c.edge.resize(d.size());
  const double flat = m.inv_sigma_p() * m.inv_sigma_p();
  for (std::size_t k = 0; k < d.size(); ++k) {
    const double* J = d.jtj(k);
    c.edge[k] = std::sqrt(J[0] * J[2] - J[1] * J[1]) >= 2 * flat;
    c.edge_area += c.edge[k] ? d.weight(k) : 0;
    c.edge_lifted += c.edge[k] ? d.mass(k) : 0;
  }
  c.edge_area /= d.width() * d.height(), c.edge_lifted /= d.total_mass();
  c.f0 = edge_fraction(d, c.init, c.edge), c.f = edge_fraction(d, c.r.samples, c.edge);
  const auto [frag, stray] = fragmented_cells(d, c.r.owner, c.r.samples.size());
  c.nn0 = nn_stats(c.init, m, A, {}, 0.5), c.nn = nn_stats(c.r.samples, m, A, {}, 0.5);
  const NnStats& close = c.nn;
  std::printf(
      "ccvt camera (min_separation %.2f): rho %.6f -> %.6f, E(Voronoi) %.6e -> %.6e, E(CCVT) "
      "%.6e -> %.6e, %.1f s\n"
      "  edge pixels: %.3f of the area, %.3f of the lifted area; samples on them: %.3f -> %.3f\n"
      "  sites with NN < 0.5 d_max: %zu (mean NN %.4f -> %.4f d_max); fragmented cells %zu (%zu "
      "points outside their cell's largest piece)\n",
      min_separation, c.rho0, c.rho, c.r.energy_before, c.r.energy_after,
      c.r.energy_history.front(), c.r.energy_history.back(), c.r.seconds, c.edge_area,
      c.edge_lifted, c.f0, c.f, close.below, c.nn0.mean, close.mean, frag, stray);
  return c;
}

// What CCVT improves over its dart-throwing start on camera.png (σv = 9), by margins well clear of
// noise (measured: Voronoi energy −4.2 %, mean NN distance 0.809 → 0.828 d_max): a lower energy
// (Eq. 5, which CCVT does not minimise directly) and more even spacing, with the samples still
// gathered on the edges. Not ρ: it is held at the separation safeguard (0.750012 → 0.750032), and
// ρ ≥ 0.75 below only checks that safeguard.
TEST(RelaxSlow, CcvtCameraSigma9LowersEnergyEvensSpacingKeepsEdges) {
  const CameraRun c = camera_ccvt(RelaxationOptions{}.min_separation);
  for (std::size_t k = 1; k < c.r.energy_history.size(); ++k)
    EXPECT_LE(c.r.energy_history[k], c.r.energy_history[k - 1] * (1 + 1e-12));
  EXPECT_LT(c.r.energy_after, 0.98 * c.r.energy_before);
  EXPECT_GT(c.nn.mean, 1.01 * c.nn0.mean);
  EXPECT_GE(c.rho, 0.75);
  // Samples still gather along edges: far denser there than the area share, about the lifted
  // share, and not fewer than dart throwing put there.
  EXPECT_GT(c.f, 2 * c.edge_area);
  EXPECT_GT(c.f, 0.8 * c.edge_lifted);
  EXPECT_GT(c.f, 0.9 * c.f0);
}

// Diagnosis only (no target): the same run without the separation safeguard, where ρ collapses.
// Prints which sites come close: their count, and (below) whether they sit on edge pixels and how
// many dense points their cells have.
TEST(RelaxSlow, DISABLED_CcvtCameraWithoutSafeguardDiagnosis) {
  const CameraRun c = camera_ccvt(0.0);
  const BilateralMetric m{1.0, 9.0};
  const auto nn = nearest_neighbours(lift_samples(c.r.samples, m), 3);
  const double dm = spacing(c.r.samples, m, c.d.lifted_area()).d_max;
  std::vector<std::size_t> points(c.r.samples.size(), 0);
  for (auto o : c.r.owner) ++points[o];
  std::size_t close = 0, close_on_edge = 0, close_points = 0, all_points = 0;
  const double h = c.d.width() / c.d.grid_width();
  for (std::size_t i = 0; i < c.r.samples.size(); ++i) {
    all_points += points[i];
    if (!(nn.distance[i] < 0.5 * dm)) continue;
    ++close, close_points += points[i];
    const int x = std::min(int(c.r.samples.position(i)[0] / h), c.d.grid_width() - 1);
    const int y = std::min(int(c.r.samples.position(i)[1] / h), c.d.grid_height() - 1);
    close_on_edge += c.edge[std::size_t(y) * c.d.grid_width() + x] != 0;
  }
  std::printf(
      "  close sites (NN < 0.5 d_max): %zu, on edge pixels %zu; dense points per cell: %.1f "
      "(close sites) vs %.1f (all)\n",
      close, close_on_edge, close ? double(close_points) / double(close) : 0.0,
      double(all_points) / double(c.r.samples.size()));
  for (std::size_t k = 1; k < c.r.energy_history.size(); ++k)
    EXPECT_LE(c.r.energy_history[k], c.r.energy_history[k - 1] * (1 + 1e-12));
}

}  // namespace
}  // namespace bbn
