#include "bbn/analysis/spacing.hpp"

#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include <fmt/format.h>

#include "bbn/core/error.hpp"
#include "bbn/core/row_major_cloud.hpp"
#include "ghosts.hpp"

namespace bbn {

namespace {

using Cloud = RowMajorCloud;
using Tree = detail::KdTree;
using detail::add_ghosts;
using detail::WithGhosts;

// The torus is a planar notion: its box wraps the first two lifted coordinates, which are x and y
// only for 2-D positions.
void check_periodicity(const SampleSet& s, const Periodicity& periodic) {
  if (periodic.toroidal && s.position_dim != 2)
    throw InputError(fmt::format(
        "a toroidal domain wraps 2-D positions; these samples have {}-D positions (a surface's "
        "samples are measured without periodicity)",
        s.position_dim));
}

}  // namespace

std::vector<double> lift_samples(const SampleSet& s, const BilateralMetric& m) {
  const int np = s.position_dim, nv = s.feature_dim;
  const int D = m.lifted_dim(np, nv);
  std::vector<double> q(s.size() * D);
  for (std::size_t i = 0; i < s.size(); ++i) m.lift(s.position(i), s.feature(i), &q[i * D]);
  return q;
}

NearestNeighbours nearest_neighbours(const std::vector<double>& points, int dim,
                                     const Periodicity& periodic) {
  NearestNeighbours out;
  const std::size_t n = points.size() / dim;
  if (n < 2) throw InputError("spacing needs at least 2 points");
  // Ghost margin: a few typical spacings; widened and redone if some neighbour lies farther.
  double margin =
      periodic.toroidal ? 4.0 * std::sqrt(periodic.width * periodic.height / double(n)) : 0.0;
  for (;;) {
    const WithGhosts g = add_ghosts(points, dim, periodic, margin);
    Cloud cloud{g.pts.data(), g.origin.size(), dim};
    Tree tree(dim, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(12));
    tree.buildIndex();
    out.distance.assign(n, 0);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1024), [&](const auto& r) {
      constexpr std::size_t K = 6;
      std::size_t idx[K];
      double d2[K];
      for (std::size_t i = r.begin(); i != r.end(); ++i) {
        const std::size_t k = tree.knnSearch(&points[i * dim], K, idx, d2);
        double best = std::numeric_limits<double>::infinity();
        for (std::size_t j = 0; j < k; ++j)
          if (g.origin[idx[j]] != i) best = std::min(best, d2[j]);
        out.distance[i] = std::sqrt(best);
      }
    });
    const double worst = *std::max_element(out.distance.begin(), out.distance.end());
    if (!periodic.toroidal || worst < margin ||
        margin >= std::max(periodic.width, periodic.height)) {
      break;
    }
    margin = 2 * std::max(margin, worst);
  }
  out.d_min = *std::min_element(out.distance.begin(), out.distance.end());
  double s = 0;
  for (double d : out.distance) s += d;
  out.d_mean = s / double(n);
  return out;
}

SpacingReport spacing(const SampleSet& s, const BilateralMetric& metric, double area,
                      const Periodicity& periodic) {
  check_periodicity(s, periodic);
  const int D = metric.lifted_dim(s.position_dim, s.feature_dim);
  Periodicity per = periodic;
  per.width /= metric.sigma_p, per.height /= metric.sigma_p;
  const NearestNeighbours nn = nearest_neighbours(lift_samples(s, metric), D, per);
  SpacingReport r;
  r.d_min = nn.d_min;
  r.d_max = hexagonal_spacing(area, double(s.size()));
  r.rho = nn.d_min / r.d_max;
  r.rho_mean_nn = nn.d_mean / r.d_max;
  return r;
}

double unit_ball_volume(int dim) {
  if (dim < 1) throw InputError(fmt::format("unit ball: dimension {} must be at least 1", dim));
  return std::pow(std::numbers::pi, dim / 2.0) / std::tgamma(dim / 2.0 + 1.0);
}

double densest_packing_density(int dim) {
  if (dim < 1) throw InputError(fmt::format("packing: dimension {} must be at least 1", dim));
  const double pi = std::numbers::pi, s2 = std::sqrt(2.0), s3 = std::sqrt(3.0);
  switch (dim) {
    case 1:
      return 1.0;
    case 2:
      return pi * s3 / 6.0;  // hexagonal
    case 3:
      return pi / (3.0 * s2);  // fcc (Kepler)
    case 4:
      return pi * pi / 16.0;  // D4
    case 5:
      return pi * pi / (15.0 * s2);  // D5
    case 6:
      return pi * pi * pi / (48.0 * s3);  // E6
    case 7:
      return pi * pi * pi / 105.0;  // E7
    case 8:
      return pi * pi * pi * pi / 384.0;  // E8
    default:
      break;
  }
  // Laminated lattices: centre density δ = η / V_d.
  static constexpr double centre[] = {1 / (16 * 1.4142135623730951), 1 / (16 * 1.7320508075688772),
                                      1 / (18 * 1.7320508075688772), 1 / 27.0,
                                      1 / (18 * 1.7320508075688772), 1 / (16 * 1.7320508075688772),
                                      1 / (16 * 1.4142135623730951), 1 / 16.0};
  if (dim <= 16) return centre[dim - 9] * unit_ball_volume(dim);
  return std::pow(2.0, 1.0 - dim);
}

double densest_packing_spacing(double volume, double n, int dim) {
  if (!(volume > 0) || !(n > 0))
    throw InputError(
        fmt::format("d_max needs a positive volume and count (got {} and {})", volume, n));
  return 2.0 *
         std::pow(densest_packing_density(dim) * volume / (n * unit_ball_volume(dim)), 1.0 / dim);
}

SpacingReport spacing(const std::vector<double>& points, int dim, int manifold_dim, double volume,
                      const Periodicity& periodic) {
  if (dim < 1 || points.size() % dim)
    throw InputError(fmt::format("spacing: {} coordinates do not make points of dimension {}",
                                 points.size(), dim));
  const NearestNeighbours nn = nearest_neighbours(points, dim, periodic);
  SpacingReport r;
  r.d_min = nn.d_min;
  r.d_max = densest_packing_spacing(volume, double(points.size() / dim), manifold_dim);
  r.rho = nn.d_min / r.d_max;
  r.rho_mean_nn = nn.d_mean / r.d_max;
  return r;
}

// Each sample searches within its own radius r_i only (the uniform radius without per-sample
// radii), so the work stays O(N) however the radii vary. That finds every conflicting pair: for
// every rule of core/conflict.hpp the threshold is at most the larger radius,
//   mean: (r_i + r_j)/2 ≤ max(r_i, r_j) (also in floating point: the rounded sum is ≤ 2·max),
//   min:  min(r_i, r_j) ≤ max(r_i, r_j),
//   max:  max(r_i, r_j),
// so d < threshold implies d < max(r_i, r_j): the search of the sample with the larger radius
// finds its partner. That sample reports the pair (equal radii: the lower index), so each pair is
// reported once per torus image, and the sorted list drops repeats (an image seen twice in a
// torus smaller than the radius).
std::vector<std::pair<std::uint32_t, std::uint32_t>> find_conflicts(const SampleSet& s,
                                                                    const BilateralMetric& metric,
                                                                    double radius,
                                                                    ConflictRule rule,
                                                                    const Periodicity& periodic) {
  check_periodicity(s, periodic);
  const std::size_t n = s.size();
  if (n > std::size_t(std::numeric_limits<std::uint32_t>::max()))
    throw InputError(fmt::format("find_conflicts: {} samples are more than 2^32", n));
  const bool adaptive = s.adaptive();
  if (adaptive && s.radius.size() != n)
    throw InputError(fmt::format("find_conflicts: {} radii for {} samples", s.radius.size(), n));
  using Pairs = std::vector<std::pair<std::uint32_t, std::uint32_t>>;
  if (n < 2) return {};
  const int D = metric.lifted_dim(s.position_dim, s.feature_dim);
  const std::vector<double> q = lift_samples(s, metric);
  double rmax = radius;
  if (adaptive) rmax = *std::max_element(s.radius.begin(), s.radius.end());
  Periodicity per = periodic;
  per.width /= metric.sigma_p, per.height /= metric.sigma_p;
  const WithGhosts g = add_ghosts(q, D, per, 1.01 * rmax);
  Cloud cloud{g.pts.data(), g.origin.size(), D};
  Tree tree(D, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(12));
  tree.buildIndex();
  // Blocks of samples, each its own list; joined in block order, then sorted.
  constexpr std::size_t kBlock = 512;
  const std::size_t blocks = (n + kBlock - 1) / kBlock;
  std::vector<Pairs> per_block(blocks);
  tbb::parallel_for(std::size_t(0), blocks, [&](std::size_t b) {
    std::vector<std::pair<std::size_t, double>> m;
    nanoflann::SearchParams params;
    params.sorted = false;
    Pairs& out = per_block[b];
    for (std::size_t i = b * kBlock; i < std::min(n, (b + 1) * kBlock); ++i) {
      const double ri = adaptive ? s.radius[i] : radius;
      if (!(ri > 0)) continue;
      m.clear();
      tree.radiusSearch(&q[i * D], ri * ri, m, params);
      for (const auto& [j, d2] : m) {
        const std::size_t o = g.origin[j];
        if (o == i) continue;
        if (adaptive) {  // reported by the larger radius, equal radii by the lower index
          const double ro = s.radius[o];
          if (ro > ri || (ro == ri && o < i)) continue;
        } else if (o < i) {
          continue;
        }
        const double t = adaptive ? conflict_threshold(rule, ri, s.radius[o]) : radius;
        if (d2 < t * t * (1 - 1e-12))
          out.emplace_back(std::uint32_t(std::min(i, o)), std::uint32_t(std::max(i, o)));
      }
    }
  });
  std::size_t total = 0;
  for (const Pairs& p : per_block) total += p.size();
  Pairs pairs;
  pairs.reserve(total);
  for (const Pairs& p : per_block) pairs.insert(pairs.end(), p.begin(), p.end());
  tbb::parallel_sort(pairs.begin(), pairs.end());
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  return pairs;
}

std::size_t count_conflicts(const SampleSet& s, const BilateralMetric& metric, double radius,
                            ConflictRule rule, const Periodicity& periodic) {
  return find_conflicts(s, metric, radius, rule, periodic).size();
}

// Pairs sorted by (i, j): when the pairs of i are reached, every pair (h, i) with h < i has been,
// so whether i is kept is settled; a kept i drops its higher partners. O(pairs).
std::vector<std::size_t> keep_conflict_free(const SampleSet& s, const BilateralMetric& metric,
                                            double radius, ConflictRule rule,
                                            const Periodicity& periodic) {
  const auto pairs = find_conflicts(s, metric, radius, rule, periodic);
  std::vector<char> dropped(s.size(), 0);
  for (const auto& [i, j] : pairs)
    if (!dropped[i]) dropped[j] = 1;
  std::vector<std::size_t> kept;
  kept.reserve(s.size());
  for (std::size_t i = 0; i < s.size(); ++i)
    if (!dropped[i]) kept.push_back(i);
  return kept;
}

}  // namespace bbn
