#pragma once
// Bilateral dart throwing (paper, Section 4.1): Poisson disk sampling in which the distance between
// two samples is the bilateral distance of Eq. 1, so that the samples are uniform on the lifted
// manifold M. Uniform radius r, or adaptive r(s) from an importance field with the pairwise
// conflict rule of one's choice.
#include <cstddef>
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "bbn/core/conflict.hpp"
#include "bbn/core/metric.hpp"
#include "bbn/core/progress.hpp"
#include "bbn/core/raster.hpp"
#include "bbn/core/sample_set.hpp"
#include "bbn/domain/planar_domain.hpp"

namespace bbn {

class SurfaceDomain;
class AnisotropyField;
class SigmaVMap;

struct DartThrowingOptions {
  std::size_t target_count = 20000;  ///< N: exactly this many samples come out
  BilateralMetric metric{};
  /// The conflict radius r in lifted units (adaptive: r where the importance is highest). 0 derives
  /// it from N: r = rho_target · d_max(N) over the (importance-weighted) lifted area.
  double radius = 0;
  /// ρ the derived radius aims at. Maximal Poisson disk sets reach about 0.77, so 0.75 leaves room.
  double rho_target = 0.75;
  /// Adaptive sampling: importance ≥ 0 on the domain's pixel grid (nullptr = uniform). Darts are
  /// drawn ∝ importance · √det(JᵀJ) and r(s) = r / √(importance(s)/max), capped at
  /// max_radius_ratio · r.
  const Raster* importance = nullptr;
  /// The importance that counts as "full" (r(s) = r there): 0 takes the field's maximum. A video
  /// sets 1 (black), so that r(s) at a pixel does not change when the darkest pixel of the frame
  /// does.
  double importance_max = 0;
  double max_radius_ratio = 8;
  ConflictRule conflict = ConflictRule::Mean;
  std::uint64_t seed = 1;
  /// A cell that failed this many darts in a row (× its darts per round) is taken as covered.
  int max_failures = 48;
  /// With a derived radius, a saturated domain restarts with r × 0.97, at most this often.
  int max_restarts = 10;
  ProgressCallback progress;
  /// Samples already placed (planar domains; positions only, position_dim 2, in the domain's
  /// coordinates; features and radii are ignored): they stay where they are, and the darts only
  /// fill the gaps around them under the same conflict rule. Their features and radii are
  /// evaluated on the domain exactly as a dart's would be (see evaluate_samples). target_count
  /// counts them: at most target_count − fixed->size() new samples are added (none if there are
  /// already that many). Needs a given radius (radius > 0). Fixed samples that conflict with each
  /// other are kept as they are (the guarantee covers every pair with a new sample; remove such
  /// pairs first with keep_conflict_free, analysis/spacing.hpp); a fixed sample outside the domain
  /// is an InputError. In the result the fixed samples come first, in the given order (sample i <
  /// fixed->size() is fixed sample i), then the new ones.
  const SampleSet* fixed = nullptr;
  /// Anisotropic sampling (domain/anisotropy_field.hpp): J̇(p) multiplies the distance and the
  /// Jacobian; the conflict test uses the pair's mean metric (M(s) + M(s'))/2 and darts are drawn
  /// ∝ importance · √det(M/σp² + GᵀG/σv²). nullptr = isotropic. The field must fit the domain
  /// (AnisotropyField::check_fits). The identity field gives the isotropic samples bit for bit,
  /// except for σv = ∞ with one radius, where the isotropic run has a faster path of its own.
  /// Not with fixed samples yet (InputError).
  const AnisotropyField* anisotropy = nullptr;
  /// Maximal sampling (issue 19): the set grows until no dart can be placed anywhere on M (every
  /// probe of a lattice of spacing maximal_resolution · r covered, see DartThrowingResult), and
  /// the count is an output: target_count is ignored. Needs radius > 0 or maximal_target > 0.
  bool maximal = false;
  /// The resolution of maximality, as a fraction of r (lifted position units).
  double maximal_resolution = 1.0 / 16;
  /// Maximal with a target count (> 0, implies maximal): r is chosen so that the maximal set has
  /// about this many samples (within maximal_tolerance, relative).
  std::size_t maximal_target = 0;
  double maximal_tolerance = 0.01;
  /// Spatially varying σv (domain/sigma_v_map.hpp): σv(x) = metric.sigma_v · m(x) for the map's
  /// multiplier m(x) > 0 (∞ allowed: features ignored there). nullptr = σv everywhere.
  const SigmaVMap* sigma_v_map = nullptr;
};

struct DartThrowingResult {
  SampleSet samples;         ///< positions (x, y) and the domain's features at them
  double radius = 0;         ///< r used (adaptive: r at the highest importance)
  double lifted_area = 0;    ///< A_M = ∫ √det(JᵀJ) dp
  double weighted_area = 0;  ///< ∫ importance_eff √det(JᵀJ) dp (= A_M when uniform)
  bool saturated = false;    ///< the domain filled up before N samples (given radius only)
  std::size_t attempts = 0;  ///< darts thrown
  int rounds = 0;            ///< rounds over the live cells in the last run
  int restarts = 0;          ///< radius reductions after saturation
  int threads = 1;           ///< threads used
  std::size_t fixed = 0;     ///< samples that were given (options.fixed), first in `samples`
  double seconds = 0;
  /// Maximal runs (options.maximal): the lattice spacing h of the final check (lifted position
  /// units): every lattice point is within its conflict threshold of a sample, so no point of the
  /// domain is farther than its threshold plus the lifted distance to the nearest lattice point.
  double maximal_resolution = 0;
  std::size_t gap_samples = 0;  ///< maximal: samples placed by the final gap pass
  int maximal_runs = 0;         ///< maximal_target: maximal runs made to hit the count
};

/// Throws exactly options.target_count samples (fewer only if `radius` was given and the domain
/// saturated). Deterministic for a seed, independent of the number of threads. Guarantee: no pair
/// of samples is closer (bilateral distance, toroidal where the domain is) than its conflict
/// threshold.
DartThrowingResult throw_darts(const PlanarDomain& domain, const DartThrowingOptions& options);

/// The same on a surface (a mesh or a point cloud, domain/surface_domain.hpp): positions (x, y, z)
/// in the domain's unit-area frame and unit normals as features (SampleSet(3, 3)); the distance is
/// Eq. 1 in the lifted R⁶ (R³ with σv = ∞). Uniform radius only (no importance field yet).
DartThrowingResult throw_darts(const SurfaceDomain& domain, const DartThrowingOptions& options);

/// The samples at the given positions (N×2 row-major, domain coordinates) as throw_darts(domain,
/// options) evaluates a dart there: features from the domain and, with an importance field, the
/// conflict radius r(s) (SampleSet::radius) for options.radius (which must be > 0). What the
/// conflict test of a run with these options sees, so keep_conflict_free and throw_darts agree.
/// Throws InputError for a radius ≤ 0, an odd number of coordinates, a position outside the domain
/// and an importance field that does not fit the domain (as throw_darts).
SampleSet evaluate_samples(const PlanarDomain& domain, const DartThrowingOptions& options,
                           std::span<const double> positions);

/// The importance-weighted lifted area ∫ importance_eff · √det(JᵀJ) dp (in lifted units) that
/// throw_darts(domain, options) would report as weighted_area, without throwing a dart: what a
/// caller needs to set a target count in proportion to it (the video's N·W_t/W_0).
double dart_weighted_area(const PlanarDomain& domain, const DartThrowingOptions& options);

}  // namespace bbn
