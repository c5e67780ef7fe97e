#pragma once
// Spatial uniformity: the minimum spacing ρ = d_min / d_max (Lagae and Dutré 2008) and the mean
// nearest-neighbour distance, under the spatial or the bilateral metric, by k-d tree (nanoflann):
// O(N log N).
//
// Surfaces (Section 6.2): a SampleSet with position_dim 3 and the unit normal as its feature
// (feature_dim 3) is measured the same way: the spatial ρ with Euclidean distances in R³ (the
// chord, within a relative O((κd)²) of the geodesic at the nearest-neighbour scale d), the
// bilateral ρ in the lifted R⁶ (Eq. 2). Both are ρ of a 2-manifold, so d_max is hexagonal_spacing()
// of its area: 1 for a surface normalised to unit area, A_M for the bilateral ρ. Only planar sets
// wrap.
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "bbn/core/conflict.hpp"
#include "bbn/core/metric.hpp"
#include "bbn/core/sample_set.hpp"

namespace bbn {

/// The periodic box of a toroidal domain, or none. Only the spatial coordinates wrap, and only for
/// 2-D positions (a toroidal box with 3-D samples is refused).
struct Periodicity {
  bool toroidal = false;
  double width = 1, height = 1;  ///< in the units of the points' spatial coordinates
};

/// Lifted points (Eq. 2), N × lifted_dim row-major, with the metric's scaling.
std::vector<double> lift_samples(const SampleSet& s, const BilateralMetric& m);

struct NearestNeighbours {
  std::vector<double> distance;  ///< per point: distance to its nearest other point
  double d_min = 0, d_mean = 0;
};
/// Nearest-neighbour distances among N points of dimension `dim` (row-major). With a periodic box
/// the first two coordinates wrap (in lifted units: width/σp, height/σp).
NearestNeighbours nearest_neighbours(const std::vector<double>& points, int dim,
                                     const Periodicity& periodic = {});

struct SpacingReport {
  double rho = 0;          ///< d_min / d_max under the metric, d_max over `area`
  double rho_mean_nn = 0;  ///< mean nearest-neighbour distance / d_max
  double d_min = 0, d_max = 0;
};
/// ρ of a sample set under `metric` (σv = ∞ gives the spatial ρ), for a 2-manifold of the given
/// area (the lifted area A_M for the bilateral ρ, in lifted units).
SpacingReport spacing(const SampleSet& s, const BilateralMetric& metric, double area,
                      const Periodicity& periodic = {});

/// Volume of the unit ball in R^d: π^{d/2} / Γ(d/2 + 1).
double unit_ball_volume(int dim);

/// Density η_d of the densest known sphere packing of R^d (the fraction of space covered): η₁ = 1,
/// η₂ = π√3/6 (hexagonal), η₃ = π/(3√2) (fcc), η₄ = π²/16 (D₄), up to E₈ and the laminated
/// lattices Λ₉…Λ₁₆ (Conway and Sloane, Table 1.2); beyond 16, the Minkowski–Hlawka bound 2^{1−d}.
double densest_packing_density(int dim);

/// d_max of N points on a d-manifold of volume V: the ball diameter of the densest packing,
/// N·V_d·(d_max/2)^d = η_d·V. For d = 2 this is hexagonal_spacing() = √(2A/(√3 N)).
double densest_packing_spacing(double volume, double n, int dim);

/// ρ of N points given directly (row-major, `dim` coordinates each, e.g. lifted points) lying on a
/// manifold of dimension `manifold_dim` and volume `volume`: d_max from densest_packing_spacing().
SpacingReport spacing(const std::vector<double>& points, int dim, int manifold_dim, double volume,
                      const Periodicity& periodic = {});

/// Pairs closer than their conflict threshold: uniform radius r, or per-sample radii with `rule`.
/// An independent check of dart throwing's guarantee (k-d tree radius search, not the sampler's
/// grid). Returns the number of violating pairs.
std::size_t count_conflicts(const SampleSet& s, const BilateralMetric& metric, double radius,
                            ConflictRule rule, const Periodicity& periodic = {});

/// The conflicting pairs themselves (i < j), sorted by (i, j): the pairs count_conflicts counts.
/// Each sample is searched within its own radius only (the threshold of every rule is at most
/// max(r_i, r_j)), so the cost is O(N) however the radii vary; parallel, the same output on any
/// number of threads. Per-sample radii need s.radius.size() == s.size() (else InputError).
std::vector<std::pair<std::uint32_t, std::uint32_t>> find_conflicts(
    const SampleSet& s, const BilateralMetric& metric, double radius, ConflictRule rule,
    const Periodicity& periodic = {});

/// The greedy conflict-free subset by priority: samples are visited in index order (lower index =
/// higher priority, e.g. older) and one is kept unless it conflicts (the test of find_conflicts)
/// with a sample kept before it. Returns the kept indices, ascending. Deterministic, independent of
/// the number of threads. With throw_darts' `fixed` samples this is the video's "remove where
/// crowded, the older survives".
std::vector<std::size_t> keep_conflict_free(const SampleSet& s, const BilateralMetric& metric,
                                            double radius, ConflictRule rule,
                                            const Periodicity& periodic = {});

}  // namespace bbn
