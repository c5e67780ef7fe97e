#include "bbn/analysis/coverage.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <fmt/format.h>

#include "bbn/analysis/spacing.hpp"
#include "bbn/core/error.hpp"
#include "bbn/core/rng.hpp"
#include "ghosts.hpp"

namespace bbn {

namespace {

constexpr double kMaxProbes = 2e8;

// What one row of probes found; rows are merged in order, so the report is the same on any number
// of threads (the first probe of the largest ratio wins ties).
struct RowResult {
  double max_gap = 0, max_ratio = -1, worst_x = 0, worst_y = 0;
  std::size_t covered = 0;
  double reach = 0;  // farthest lifted distance a search of this row had to see (torus ghosts)
  bool bad_radius = false;
  double bad_value = 0, bad_x = 0, bad_y = 0;
};

// A nanoflann result set for the one nearest point, started from a known point and its squared
// distance (the previous probe's nearest sample): the search then prunes every branch farther than
// it from the start, and the known point stays the answer unless one strictly closer is found.
struct NearestFrom {
  double d2;
  std::size_t index;
  std::size_t size() const { return 1; }
  bool full() const { return true; }
  double worstDist() const { return d2; }
  bool addPoint(double d, std::size_t i) {
    if (d < d2) d2 = d, index = i;
    return true;
  }
};

double squared_distance(const double* a, const double* b, int dim) {
  double s = 0;
  for (int k = 0; k < dim; ++k) s += (a[k] - b[k]) * (a[k] - b[k]);
  return s;
}

void check_inputs(const PlanarDomain& domain, const SampleSet& samples,
                  const BilateralMetric& metric, const CoverageOptions& o) {
  metric.validate();
  if (samples.empty()) throw InputError("coverage: the sample set is empty");
  if (samples.position_dim != 2)
    throw InputError(fmt::format(
        "coverage: the probes lie on a planar domain; these samples have {}-D positions",
        samples.position_dim));
  if (!metric.spatial_only() && samples.feature_dim != domain.feature_dim())
    throw InputError(fmt::format(
        "coverage: the samples have {} feature value{} but the domain has {} (pass σv = ∞ for the "
        "spatial coverage)",
        samples.feature_dim, samples.feature_dim == 1 ? "" : "s", domain.feature_dim()));
  if (!(std::isfinite(o.radius) && o.radius > 0))
    throw InputError(
        fmt::format("coverage: the radius must be positive and finite, got {}", o.radius));
  if (!(std::isfinite(o.probe_spacing) && o.probe_spacing >= 0))
    throw InputError(
        fmt::format("coverage: the probe spacing must be 0 (radius·σp/8) or positive, got {}",
                    o.probe_spacing));
  if (samples.adaptive()) {
    if (samples.radius.size() != samples.size())
      throw InputError(
          fmt::format("coverage: {} radii for {} samples", samples.radius.size(), samples.size()));
    for (double r : samples.radius)
      if (!(std::isfinite(r) && r > 0))
        throw InputError(fmt::format("coverage: a sample radius must be positive, got {}", r));
  }
}

}  // namespace

// Probes: the lattice of nx × ny cells tiling the domain (cell ≤ the probe spacing), one probe
// jittered uniformly in each cell from the row's own stream. Each probe is lifted like a sample and
// its nearest sample found in the k-d tree of the lifted samples (with their torus ghosts).
// Adaptive radii: the threshold t(x, s) = conflict_threshold(rule, r(x), r(s)) is nondecreasing in
// r(s), so T = t(x, r_max) bounds it; from the nearest sample's ratio ρ₀ = d₀/t₀, a sample of a
// smaller ratio has d < ρ₀·t ≤ ρ₀·T, so one radius search within ρ₀·T finds the exact min_s d/t.
CoverageReport coverage(const PlanarDomain& domain, const SampleSet& samples,
                        const BilateralMetric& metric, const CoverageOptions& options) {
  check_inputs(domain, samples, metric, options);
  const double W = domain.width(), H = domain.height(), sp = metric.sigma_p;
  const double spacing =
      options.probe_spacing > 0 ? options.probe_spacing : options.radius * sp / 8;
  const double nxd = std::ceil(W / spacing), nyd = std::ceil(H / spacing);
  if (!(nxd * nyd <= kMaxProbes))
    throw InputError(fmt::format(
        "coverage: a probe spacing of {} makes {:.3g} probes, more than {:.0e}: give a larger "
        "spacing or radius",
        spacing, nxd * nyd, kMaxProbes));
  const std::size_t nx = std::size_t(nxd), ny = std::size_t(nyd);
  const double cw = W / double(nx), ch = H / double(ny);

  const int nv = metric.spatial_only() ? 0 : domain.feature_dim();
  const int D = 2 + nv;
  const std::vector<double> lifted = lift_samples(samples, metric);
  const bool adaptive = samples.adaptive() || bool(options.probe_radius);
  const ConflictRule rule = options.conflict;
  const double r_uniform = options.radius;
  const double rs_max = samples.adaptive()
                            ? *std::max_element(samples.radius.begin(), samples.radius.end())
                            : r_uniform;
  const Periodicity per{domain.toroidal(), W / sp, H / sp};
  const double whole = std::max(per.width, per.height);
  // Ghost margin: a few radii or typical spacings; widened and redone if a search reached farther.
  double margin =
      2 * std::max({r_uniform, rs_max, 2 * std::sqrt(W * H / double(samples.size())) / sp});

  std::vector<RowResult> rows(ny);
  for (;;) {
    const detail::WithGhosts g = detail::add_ghosts(lifted, D, per, margin);
    const RowMajorCloud cloud{g.pts.data(), g.origin.size(), D};
    detail::KdTree tree(D, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(12));
    tree.buildIndex();
    tbb::parallel_for(std::size_t(0), ny, [&](std::size_t j) {
      RowResult& out = rows[j];
      out = RowResult{};
      SplitMix rng = SplitMix::stream(options.seed, j);
      std::vector<std::pair<std::size_t, double>> found;
      nanoflann::SearchParams params;
      params.sorted = false;
      double p[2];
      std::vector<double> v(std::size_t(nv) + 1), q(static_cast<std::size_t>(D));
      double *vv = v.data(), *qq = q.data();
      std::size_t prev = 0;  // the previous probe's nearest sample (in the tree)
      for (std::size_t i = 0; i < nx; ++i) {
        p[0] = (double(i) + rng.uniform()) * cw;
        p[1] = (double(j) + rng.uniform()) * ch;
        if (nv) domain.feature(p[0], p[1], vv);
        metric.lift({p, 2}, {vv, std::size_t(nv)}, qq);
        std::size_t k = 0;
        double d2 = 0;
        if (i == 0) {
          tree.knnSearch(qq, 1, &k, &d2);
        } else {
          NearestFrom near{squared_distance(qq, &g.pts[prev * D], D), prev};
          tree.findNeighbors(near, qq, nanoflann::SearchParams());
          k = near.index, d2 = near.d2;
        }
        prev = k;
        const double d = std::sqrt(d2);
        double ratio = d / r_uniform, reach = d;
        if (adaptive) {
          const double rx = options.probe_radius ? options.probe_radius(p[0], p[1]) : r_uniform;
          if (!(std::isfinite(rx) && rx > 0)) {
            if (!out.bad_radius)
              out.bad_radius = true, out.bad_value = rx, out.bad_x = p[0], out.bad_y = p[1];
            continue;
          }
          const auto rs = [&](std::size_t s) {
            return samples.adaptive() ? samples.radius[g.origin[s]] : r_uniform;
          };
          ratio = d / conflict_threshold(rule, rx, rs(k));
          const double R = ratio * conflict_threshold(rule, rx, rs_max);
          if (R > d) {
            found.clear();
            tree.radiusSearch(qq, R * R * (1 + 1e-9), found, params);
            for (const auto& [s, e2] : found)
              ratio = std::min(ratio, std::sqrt(e2) / conflict_threshold(rule, rx, rs(s)));
            reach = R;
          }
        }
        out.max_gap = std::max(out.max_gap, d);
        out.reach = std::max(out.reach, reach);
        out.covered += ratio < 1;
        if (ratio > out.max_ratio) out.max_ratio = ratio, out.worst_x = p[0], out.worst_y = p[1];
      }
    });
    for (const RowResult& r : rows)
      if (r.bad_radius)
        throw InputError(fmt::format(
            "coverage: the probe radius r(x) must be positive and finite, got {} at ({}, {})",
            r.bad_value, r.bad_x, r.bad_y));
    if (!per.toroidal || margin >= whole) break;
    double reach = 0;
    for (const RowResult& r : rows) reach = std::max(reach, r.reach);
    if (reach < margin) break;
    margin = 2 * reach;
  }

  CoverageReport rep;
  rep.probes = nx * ny;
  rep.max_gap_ratio = -1;
  std::size_t covered = 0;
  for (const RowResult& r : rows) {
    rep.max_gap = std::max(rep.max_gap, r.max_gap);
    covered += r.covered;
    if (r.max_ratio > rep.max_gap_ratio)
      rep.max_gap_ratio = r.max_ratio, rep.worst_x = r.worst_x, rep.worst_y = r.worst_y;
  }
  rep.coverage = double(covered) / double(rep.probes);
  return rep;
}

}  // namespace bbn
