#pragma once
// Coverage of a sample set on the lifted manifold M (issue 19): how far a point of M can be from
// its nearest sample. Measured independently of any sampler: dense probe points on the domain
// (a jittered lattice, seeded), each lifted like a sample (p/σp, v(p)/σv), its nearest samples
// found by k-d tree (nanoflann; periodic images on a torus). A maximal Poisson disk set has
// coverage 1 (every probe closer to some sample than their conflict threshold) and a largest gap
// below r plus the sampler's resolution.
#include <cstddef>
#include <cstdint>
#include <functional>

#include "bbn/core/conflict.hpp"
#include "bbn/core/metric.hpp"
#include "bbn/core/sample_set.hpp"
#include "bbn/domain/planar_domain.hpp"

namespace bbn {

struct CoverageOptions {
  /// The conflict radius r in lifted units (adaptive: r at full importance; the per-sample r(s)
  /// are then SampleSet::radius and the probe's own r(x) comes from probe_radius).
  double radius = 0;
  /// Adaptive sets: r(x) at a probe (domain coordinates). Empty: every probe has `radius`.
  /// Called from several threads at once (it must not modify shared state).
  std::function<double(double x, double y)> probe_radius;
  ConflictRule conflict = ConflictRule::Mean;
  /// Probe spacing in domain units (0: radius·σp / 8). Each probe is jittered uniformly within
  /// its lattice cell (seed), so the probes never line up with a sampler's lattice.
  double probe_spacing = 0;
  std::uint64_t seed = 0xC0FE;
};

struct CoverageReport {
  std::size_t probes = 0;
  /// Largest lifted distance from a probe to its nearest sample (`maximal_gap` in reports).
  double max_gap = 0;
  /// Largest over probes of min_s d(x, s) / t(x, s), t the pair's conflict threshold (uniform:
  /// max_gap / r). < 1 means every probe is covered.
  double max_gap_ratio = 0;
  /// Fraction of probes closer to some sample than their conflict threshold (`coverage`).
  double coverage = 0;
  double worst_x = 0, worst_y = 0;  ///< the probe with the largest gap ratio (domain coordinates)
};

/// Throws InputError for an empty set, radius ≤ 0, a probe spacing < 0 or one that would make
/// more than 2·10⁸ probes.
CoverageReport coverage(const PlanarDomain& domain, const SampleSet& samples,
                        const BilateralMetric& metric, const CoverageOptions& options);

}  // namespace bbn
