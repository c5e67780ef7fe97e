#pragma once
// What the pieces of bilateral relaxation (include/bbn/synthesis/relaxation.hpp) share: the index
// type and block size, the lifting of sites, the cell lists, the sub-pixel pieces, and the
// declarations of the steps each file provides.
//
//   voronoi.cpp      Eq. 6 (and the power diagram), Eq. 5, the site adjacency
//   cells.cpp        cell lists, Eq. 8 (cell_centroid, jacobian_centroid), the hard-cell step
//   separation.cpp   the separation safeguard
//   subpixel.cpp     the sub-pixel pieces of cut dense points (planar Lloyd)
//   lloyd.cpp        Lloyd with the Anderson-accelerated, over-relaxed centroid map
//   lloyd_lbfgs.cpp  Lloyd with σv = ∞: L-BFGS on the CVT energy, relocation rounds
//   surface.cpp      Eq. 8 in a site's tangent plane, Lloyd on a surface
//   ccvt.cpp         CCVT (Balzer et al. 2009)
//   relax.cpp        validation, the public entry point relax()
#include <cstddef>
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "bbn/core/sample_set.hpp"
#include "bbn/domain/discrete_domain.hpp"
#include "bbn/synthesis/relaxation.hpp"

namespace bbn::relaxation {

using Index = std::uint32_t;
constexpr std::size_t kBlock = 4096;  // dense points per parallel block (fixed: deterministic sums)

// The lifted space (Eq. 2): position_dim() spatial coordinates (2 on the plane, 3 on a surface),
// then the features unless σv = ∞.
inline int lifted_dim(const DiscreteDomain& d) {
  const int P = d.position_dim();
  return d.metric().spatial_only() ? P : P + d.feature_dim();
}

inline void lift_point(const DiscreteDomain& d, const double* p, const double* v, double* q) {
  const double ip = d.metric().inv_sigma_p();
  const int P = d.position_dim();
  for (int c = 0; c < P; ++c) q[c] = p[c] * ip;
  if (d.metric().spatial_only()) return;
  const double iv = d.metric().inv_sigma_v();
  for (int c = 0; c < d.feature_dim(); ++c) q[P + c] = v[c] * iv;  // Eq. 2
}

inline const double* site_feature(const SampleSet& s, std::size_t i) {
  return s.feature_dim ? s.features.data() + i * s.feature_dim : nullptr;
}
inline const double* site_position(const SampleSet& s, std::size_t i) {
  return s.positions.data() + i * std::size_t(s.position_dim);
}
inline double* site_position(SampleSet& s, std::size_t i) {
  return s.positions.data() + i * std::size_t(s.position_dim);
}

// M(s) of every site (3 values each, DiscreteDomain::site_metric), empty on an isotropic domain:
// evaluated once per site and step, not once per dense point and site.
inline std::vector<double> site_metrics(const DiscreteDomain& d, const SampleSet& s) {
  std::vector<double> M;
  if (!d.anisotropic()) return M;
  M.resize(3 * s.size());
  for (std::size_t i = 0; i < s.size(); ++i) d.site_metric(site_position(s, i), &M[3 * i]);
  return M;
}
// Site i's row of site_metrics() (nullptr when it is empty: isotropic).
inline const double* site_metric_of(const std::vector<double>& M, std::size_t i) {
  return M.empty() ? nullptr : &M[3 * i];
}

// The spatial scale of the k-d trees over lifted sites on an anisotropic domain: the squared
// distance of the tree, c·|Δp|²/σp² + |Δv|²/σv², is a lower bound of d² for any pair, because
// M̄ = (M(a) + M(b))/2 ⪰ λmin(M̄) I and λmin(M̄) ≥ (λmin(M(a)) + λmin(M(b)))/2 (Weyl) ≥ L, the
// field's min_eigenvalue() bounding every bilinearly interpolated M. c = L/(1 + 1e-5·λmax/L), L
// less a margin of about 1e-5·λmax for the float rounding of the interpolation (a convex
// combination computed in floats can fall below L by a few float ulps of λmax) and of d²'s own
// arithmetic. 1 when isotropic.
inline double anisotropic_tree_scale(const DiscreteDomain& d) {
  if (!d.anisotropic()) return 1.0;
  const double L = d.anisotropy()->min_eigenvalue(), U = d.anisotropy()->max_eigenvalue();
  return L / (1 + 1e-5 * U / L);
}

// relax.cpp: throws InputError (naming `what`, the function called) unless the sites have the
// domain's position_dim() and, where the metric reads features, its feature_dim().
void require_sites_fit(const DiscreteDomain& d, const SampleSet& sites, const char* what);

// ---- voronoi.cpp ------------------------------------------------------------------------------

// Eq. 6, or the power diagram d²(x, sᵢ) − wᵢ when weights are given: with W = max w, the offset
// W − wᵢ ≥ 0 becomes one more lifted coordinate √(W − wᵢ) of site i (0 for the dense points), so
// both are exact nearest-neighbour queries in the same k-d tree. `energy` receives Eq. 5 (the
// plain d², without the offsets).
std::vector<Index> assign(const DiscreteDomain& d, const SampleSet& sites,
                          std::span<const double> weights, std::span<const Index> hint,
                          double* energy);
inline std::vector<Index> power_assign(const DiscreteDomain& d, const SampleSet& sites,
                                       std::span<const double> w, std::span<const Index> hint,
                                       double* energy) {
  return assign(d, sites, w, hint, energy);
}

// The pairs (a < b) of sites owning neighbouring dense points (wrapped on the torus), sorted, each
// once.
std::vector<std::pair<Index, Index>> neighbour_pairs(const DiscreteDomain& d,
                                                     std::span<const Index> owner, std::size_t n);

// ---- cells.cpp --------------------------------------------------------------------------------

// Cell lists: the dense points of each site, as offsets into one array (counting sort).
struct Cells {
  std::vector<std::size_t> offset;
  std::vector<Index> points;
  std::span<const Index> of(std::size_t site) const {
    return {points.data() + offset[site], offset[site + 1] - offset[site]};
  }
};
Cells make_cells(std::span<const Index> owner, std::size_t sites);

double cell_energy(const DiscreteDomain& d, std::span<const Index> pts, const double* p,
                   const double* v);

// ---- subpixel.cpp -----------------------------------------------------------------------------

// Sub-pixel cells for Lloyd. Every dense point stands for a rectangle (extent()); where a
// neighbour belongs to another site the Voronoi bisectors cross it, and the rectangle is cut
// exactly along them: within the rectangle d² is taken to first order around the point (feature
// linear with the point's gradient), so d²(x, sᵢ) − d²(x, sⱼ) is linear and the cut lines are
// straight (exact for σv = ∞, where the quadratic parts cancel; then the pieces of a uniform grid
// are exactly the Voronoi polygons). Each piece goes to its site with its area fraction and its
// own centroid. Hard pixel cells make discrete Lloyd lock into a fixed point as soon as the moves
// stop changing the assignment (docs/EXPERIMENTS.md); with the pieces the centroids are
// continuous in the site positions.
struct Piece {
  Index point, site;
  float frac, dx, dy;  // area fraction of the point, centroid offset from the point
  float m2;  // second central moment of the polygon, ∫|u − c|² dA / area (space units²)
};
struct Pieces {
  std::vector<char> cut;           // per dense point: its rectangle is cut (see the pieces)
  std::vector<Piece> list;         // grouped by site (counting sort, stable)
  std::vector<std::size_t> start;  // per site (+1)
  std::span<const Piece> of(std::size_t site) const {
    return {list.data() + start[site], start[site + 1] - start[site]};
  }
};
Pieces make_pieces(const DiscreteDomain& d, const SampleSet& sites, std::span<const Index> owner);

// ---- cells.cpp (Eq. 8 and the steps built on it) ----------------------------------------------

// Eq. 8 for site i over its hard cell `pts` and, if given, the pieces of cut points (whose hard
// membership is then ignored). False for an empty or degenerate cell.
bool cell_centroid(const DiscreteDomain& d, const double* s, std::span<const Index> pts,
                   const Pieces* pieces, std::size_t i, double* m);

// Moves every site to s + u (projected, feature re-read), then the separation safeguard.
void move_sites(const DiscreteDomain& d, SampleSet& sites, std::span<const double> u, double sep);

// The hard-cell centroid step: ω first (if over-relaxing), then 1, 1/2, … (`backtracks`
// halvings), the first that does not raise the exact cell energy; then the separation safeguard.
void centroid_step(const DiscreteDomain& d, SampleSet& sites, const Cells& cells, int backtracks,
                   double omega, double sep);

// ---- surface.cpp ------------------------------------------------------------------------------

// Eq. 8 on a surface (position_dim() = 3), in the tangent plane of site s: with T = (t1, t2) from
// tangent_frame(n) (n the site's unit normal; nullptr: the nearest dense point's frame), every
// dense point x of `pts` gives u = Tᵀ(x − s) and its JᵀJ rotated into the site's basis,
// R JᵀJ Rᵀ with R = Tᵀ (t1ₓ t2ₓ); m = s + T (Σ μ R JᵀJ Rᵀ)⁻¹ Σ μ R JᵀJ Rᵀ u, written to m (3
// values, in R³, not projected). False for an empty or degenerate cell.
bool surface_centroid(const DiscreteDomain& d, const double* s, const double* n,
                      std::span<const Index> pts, double* m);

// ---- separation.cpp ---------------------------------------------------------------------------

// The separation safeguard: a pair of sites may end closer than `sep` (lifted) only if it is no
// closer than before the step; the moves of the sites in a pair that breaks this are undone
// (positions and features back to `old_p`, `old_v`). 0 disables it.
void keep_separation(const DiscreteDomain& d, SampleSet& s, const std::vector<double>& old_p,
                     const std::vector<double>& old_v, double sep);

// ---- the methods ------------------------------------------------------------------------------

// lloyd.cpp: Lloyd with the over-relaxed, Anderson-accelerated sub-pixel centroid map, falling
// back to the hard-cell step. Fills energy_history, iterations and energy_after of `r`.
void anderson_lloyd(const DiscreteDomain& d, SampleSet& s, std::vector<Index>& owner,
                    const RelaxationOptions& o, double sep, RelaxationResult& r);

// surface.cpp: Lloyd on a surface, the hard-cell centroid step (ω first, then backtracking) and
// the Voronoi step alternated. Fills energy_history, iterations and energy_after of `r`.
void surface_lloyd(const DiscreteDomain& d, SampleSet& s, std::vector<Index>& owner,
                   const RelaxationOptions& o, double sep, RelaxationResult& r);

// lloyd_lbfgs.cpp: Lloyd for σv = ∞, L-BFGS on the smooth CVT energy with relocation rounds.
void lbfgs_lloyd(const DiscreteDomain& d, SampleSet& s, std::vector<Index>& owner,
                 const RelaxationOptions& o, RelaxationResult& r);

// ccvt.cpp: CCVT from the Voronoi assignment `owner`; `owner` receives the capacity-constrained
// assignment. Fills energy_history, iterations, energy_after, swaps, capacity, capacities.
void run_ccvt(const DiscreteDomain& d, SampleSet& s, std::vector<Index>& owner,
              const RelaxationOptions& o, double sep, RelaxationResult& r);

}  // namespace bbn::relaxation
