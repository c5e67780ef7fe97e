#pragma once
// Bilateral relaxation (paper, Section 4.2): improves a given distribution by minimising the
// energy E(S) = Σᵢ ∫_{Vᵢ} d²(s', sᵢ) ds' (Eq. 5) under the bilateral distance, over the dense
// points of a DiscreteDomain.
//
// * Voronoi step (Eq. 6), exact: every dense point goes to the site nearest under d, a
//   nearest-neighbour query in the lifted space (k-d tree over the sites, multi-threaded; exact
//   on the torus too: the query's periodic images are searched whenever the border is closer
//   than the best site found).
// * Centroid step (Eq. 8), Jacobian approximation: mᵢ = (Σ JᵀJ μ)⁻¹ Σ JᵀJ μ x over the points of
//   Vᵢ, projected back onto the domain, the feature re-read there. A move that raises the exact
//   cell energy is halved (up to `backtracks` times) or rejected, so E never increases.
// * Lloyd alternates the two. CCVT (Balzer et al. 2009) gives every site the same capacity of
//   lifted area, swaps dense points between neighbouring sites while the energy drops, then runs
//   the centroid step on the capacity-constrained cells.
// * Lloyd with σv = ∞ (the spatial metric) is instead L-BFGS on the CVT energy (Liu et al. 2009,
//   "On centroidal Voronoi tessellation — energy smoothness and fast computation"), unless
//   lbfgs_memory = 0. The energy is that of the exact sub-pixel Voronoi cells (each dense point
//   a uniform rectangle, cut along the bisectors): E = Σ over whole points μ(|x − s|² +
//   (hx² + hy²)/3) + Σ over pieces μ·frac·(|c − s|² + m2) (area, centroid c and second central
//   moment m2 of each polygon), which is C¹ in the sites with the exact gradient
//   ∂E/∂sᵢ = 2 mᵢ (sᵢ − cᵢ) (cell mass and centroid). The search direction is preconditioned by
//   the Lloyd step (with an empty memory it is the Lloyd step: the centroid, exactly), and a
//   backtracking Armijo line search on the same E accepts it. There `iterations` counts Voronoi
//   evaluations (a rejected line-search trial is one too), so that K iterations cost what K
//   Lloyd iterations cost; and `energy_history` holds this smooth E (a rejected trial repeats
//   the value kept), which is above Eq. 5 of the pixel centres by about each pixel's own second
//   moment, h²/6 per unit mass. energy_before / energy_after stay Eq. 5 of the Voronoi
//   tessellation. The separation safeguard is not applied there: with σv = ∞ sites cannot
//   collapse (the energy itself keeps them apart) and an undone move would break the line search.
// * Relocation rounds (σv = ∞ Lloyd without adaptive r(s), given ≥ 50 iterations). From any
//   disordered start Lloyd falls into a local minimum of hexagonal grains with ~6 % of the sites
//   at dislocations (5- and 7-sided cells), and ρ is set by the closest pair at one of them: over
//   16 dart-throwing starts of 4,096 sites on the 1024² torus, ρ 0.776–0.825 after 100
//   evaluations, and a pair that is pushed apart and re-relaxed comes back (a true minimum). A
//   relocation round is a basin hop for the same energy: one site of every pair closer than a
//   threshold × d_max (0.82; `relocate_first` → `relocate_below` over the rounds) is moved into
//   the deepest hole of the tessellation (the dense point farthest from its site), the move of
//   farthest-point optimisation (Schlömer et al. 2011), and L-BFGS goes on from there with an
//   empty memory. Rounds run at 30, 40, …, 90 % of the
//   evaluations; a round after which E has not come below the energy before it by the next round
//   (or the end) is undone. Measured on those 16 starts: ρ ≥ 0.8 for all 16 (6 without), and on
//   32 more: 29 (6 without), for an energy 0.02 % higher on average (docs/EXPERIMENTS.md).
//   `energy_history` rises only at `relocation_iterations`.
//
// Surfaces (DiscreteDomain::from_surface, issue #13): sites have 3-D positions and the unit normal
// as their feature. The Voronoi step is the same exact nearest-neighbour query on the lifted points
// (p/σp, n/σv) in R⁶ (R³ when σv = ∞), never wrapped. The centroid step solves Eq. 8 in each site's
// tangent plane (t1, t2 = tangent_frame(n) of the site's normal): a dense point x of the cell
// contributes u = Tᵀ(x − s) and its JᵀJ rotated from its own tangent basis into the site's,
// m = s + T (Σ μ JᵀJ)⁻¹ Σ μ JᵀJ u, then project() and feature_at() put m back on the surface. The
// move is backtracked on the exact cell energy as on the plane, so E never increases. Lloyd on a
// surface is this hard-cell step (ω = over_relaxation first, then 1, 1/2, …) alternated with the
// Voronoi step: the sub-pixel pieces, Anderson acceleration, L-BFGS and the relocation rounds are
// planar only (they cut pixel rectangles) and are skipped (anderson_depth, lbfgs_memory and
// relocate_* are ignored there; σv = ∞ Lloyd is the hard-cell Lloyd too). CCVT is the same
// algorithm, its site pairs from the dense points' k-nearest-neighbour graph (neighbours()). The
// separation safeguard uses the lifted distance in R³ (+3), without wrap.
//
// Anisotropy (DiscreteDomainOptions::anisotropy, issue #18; domain/anisotropy_field.hpp): d² takes
// the pair rule Δpᵀ (M(x) + M(s))/2 Δp/σp² and JᵀJ becomes M/σp² + GᵀG/σv² (masses, Eq. 8). The
// Voronoi step stays exact: its k-d tree, with positions scaled by √L (L ≤ every eigenvalue of M),
// gives a lower bound of d², and every site the search reaches is judged by its true d². Lloyd with
// a field is always the Anderson-accelerated sub-pixel map (pieces cut along the linearised
// anisotropic bisectors; never L-BFGS nor the relocation rounds, whose smooth energy is the
// isotropic one), CCVT is unchanged but for d², and the separation safeguard measures the pair
// rule's lifted distance. E stays non-increasing; the identity field gives the isotropic bytes.
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "bbn/core/progress.hpp"
#include "bbn/core/sample_set.hpp"
#include "bbn/domain/discrete_domain.hpp"

namespace bbn {

enum class RelaxationMethod { Lloyd, Ccvt };
/// "lloyd" | "ccvt" (throws InputError otherwise).
RelaxationMethod parse_relaxation_method(const std::string& name);
const char* to_string(RelaxationMethod m);

struct RelaxationOptions {
  RelaxationMethod method = RelaxationMethod::Ccvt;
  int iterations = 10;        ///< the paper runs 10 CCVT iterations
  int max_swap_passes = 64;   ///< CCVT: passes over the neighbouring site pairs per iteration
  int power_iterations = 20;  ///< CCVT: weight updates of the initial power diagram (≥ 0)
  int backtracks = 3;         ///< centroid moves that raise the energy are halved this often
  /// Lloyd: over-relaxation ω ∈ [1, 2) of the centroid step, s ← s + ω (m − s), on sub-pixel
  /// cells (dense points next to a bisector are shared by fraction); should the iteration raise
  /// E, it is redone with ω = 1 on the hard cells, a move that raises the cell energy halved.
  /// CCVT always steps with ω = 1 on its hard capacity-constrained cells.
  double over_relaxation = 1.8;
  /// Lloyd: Anderson acceleration of the centroid map over this many past iterations (0: off).
  /// Planar domains only (ignored on a surface).
  int anderson_depth = 6;
  /// Lloyd with σv = ∞: L-BFGS on the smooth CVT energy of the sub-pixel cells with this many
  /// correction pairs (Liu et al. 2009; see the header comment). 0: the over-relaxed, Anderson-
  /// accelerated centroid map above instead (always used when σv < ∞, where the re-read feature
  /// makes the Jacobian centroid an approximation, not the gradient of the energy). Planar domains
  /// only (ignored on a surface).
  int lbfgs_memory = 7;
  /// Lloyd with σv = ∞ (L-BFGS) on a domain without adaptive r(s), given ≥ 50 iterations:
  /// relocation rounds at 30, 40, …, 90 % of them move one site of every pair closer than a
  /// threshold × d_max (the hexagonal spacing) to the deepest hole of the tessellation, a basin hop
  /// out of the lattice defects that hold Lloyd's closest pairs (see the top of this file). The
  /// threshold goes linearly from `relocate_first` (first round) to `relocate_below` (last round).
  /// relocate_below = 0 disables the rounds. Measured (48 starts, docs/EXPERIMENTS.md): 0.82
  /// throughout gives ρ ≥ 0.8 for 45 of 48 at Lloyd's energy; 0.88 → 0.80 gives 44 of 48 and an
  /// energy 0.1 % lower (more sites move: ~260 against ~19 of 4,096). Planar domains only.
  double relocate_below = 0.82;
  double relocate_first = 0.82;
  /// Separation safeguard of the centroid step, as a fraction of the hexagonal spacing d_max of
  /// N sites over the lifted area (Σμ): a move that brings a site closer than this to another site
  /// (lifted metric, Eq. 1) is undone, so sites never collapse onto each other. 0 disables it.
  /// Undoing a move keeps the energy guarantee. Not used by the σv = ∞ L-BFGS Lloyd. Why it is
  /// needed (camera.png, σv = 9, docs/EXPERIMENTS.md): without it 78 % of the sites that end
  /// closer than d_max/2 sit on edge pixels, in cells of half the mean number of dense points. A
  /// one-pixel wall is a cliff many spacings tall in the lifted space, but its dense points lie on
  /// one or two rows at the cliff's foot and top: Eq. 5 of those points is lowest with the sites
  /// packed along the rows at the capacity spacing, which is below d_max (the centroid of points
  /// on a row lies on the row, so no site gets half-way up the cliff). Eq. 5 does not penalise
  /// this (both energies end lower without the safeguard), so the safeguard is a constraint on
  /// the minimisation, not a repair of the optimiser. Supersampling the walls
  /// (DiscreteDomainOptions::max_subdivision) takes the close pairs off the walls, but not out of
  /// the textured regions, so it does not make the safeguard unnecessary.
  double min_separation = 0.75;
  ProgressCallback progress{};
};

struct RelaxationResult {
  SampleSet samples;         ///< the relaxed sites, features re-read from the domain
  double energy_before = 0;  ///< Eq. 5 of the initial sites (their Voronoi tessellation)
  double energy_after = 0;   ///< Eq. 5 of the relaxed sites (their Voronoi tessellation)
  /// The method's own energy: [0] before the first iteration, [k] after iteration k (Lloyd: Eq. 5
  /// of the Voronoi cells, or with σv = ∞ and L-BFGS the smooth sub-pixel CVT energy, see the top
  /// of this file; CCVT: Eq. 5 of the capacity-constrained cells). Never increases, but at the
  /// evaluation of a relocation round (relocation_iterations).
  std::vector<double> energy_history;
  int iterations = 0;           ///< iterations run (σv = ∞ Lloyd: Voronoi evaluations)
  std::size_t relocations = 0;  ///< σv = ∞ Lloyd: sites relocated, in the rounds kept
  /// σv = ∞ Lloyd: the iterations (indices into energy_history) that evaluated a relocation
  /// round, kept or undone; the only places where energy_history may rise.
  std::vector<int> relocation_iterations;
  std::size_t swaps = 0;             ///< CCVT: dense points swapped in all
  double capacity = 0;               ///< CCVT: target capacity C = Σμ / N
  std::vector<double> capacities;    ///< CCVT: each site's final capacity
  std::vector<std::uint32_t> owner;  ///< each dense point's site in the final assignment
  int threads = 1;
  double seconds = 0;
};

/// Relaxes `initial` (positions of the domain's position_dim(): 2-D inside the rectangle, or 3-D
/// near the surface, i.e. inside its dense points' padded bounding box; they are projected onto the
/// domain first and the features re-read there, the given features ignored). Throws InputError for
/// an empty set, more sites than dense points, positions of the wrong dimension, non-finite
/// positions or positions outside the domain, or a non-positive iteration count.
RelaxationResult relax(const DiscreteDomain& domain, const SampleSet& initial,
                       const RelaxationOptions& options = {});

// The building blocks, for tests and benchmarks.

/// Eq. 6: the nearest site of every dense point under the bilateral distance (exact; in R⁶ on a
/// surface). `hint`, if given (one site per dense point, e.g. the previous assignment), only speeds
/// the search up. Returns the owner per dense point; `energy`, if given, receives Eq. 5 of that
/// assignment. The sites need the domain's position_dim() (and its feature_dim() unless σv = ∞):
/// InputError otherwise.
std::vector<std::uint32_t> voronoi_assign(const DiscreteDomain& domain, const SampleSet& sites,
                                          std::span<const std::uint32_t> hint = {},
                                          double* energy = nullptr);

/// Eq. 5 for a given assignment: Σ_x μ(x)/r² · d²(x, s(x)). Sites as for voronoi_assign().
double bilateral_energy(const DiscreteDomain& domain, const SampleSet& sites,
                        std::span<const std::uint32_t> owner);

/// Eq. 8 without projection or safeguard: the Jacobian centroid of the dense points assigned to
/// `site` (positions unwrapped around the site on the torus), 2 values written to m. On a surface,
/// 3 values: the centroid solved in the site's tangent plane (the frame of its normal feature, or
/// of its nearest dense point without features) and mapped back to R³, before projection. Returns
/// false for an empty cell. Sites as for voronoi_assign(); InputError for a site out of range.
bool jacobian_centroid(const DiscreteDomain& domain, const SampleSet& sites,
                       std::span<const std::uint32_t> owner, std::size_t site, double* m);

}  // namespace bbn
