#include "bbn/analysis/spacing.hpp"

#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <nanoflann.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include <fmt/format.h>

#include "bbn/core/error.hpp"
#include "bbn/core/row_major_cloud.hpp"

namespace bbn {

namespace {

// The points plus their torus ghosts, for nanoflann.
using Cloud = RowMajorCloud;
using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, Cloud>, Cloud,
                                                 -1, std::size_t>;

// Points plus copies shifted by ±width/±height for those within `margin` of a border, and for each
// the index of its original.
struct WithGhosts {
  std::vector<double> pts;
  std::vector<std::size_t> origin;
};
WithGhosts add_ghosts(const std::vector<double>& p, int dim, const Periodicity& per,
                      double margin) {
  WithGhosts g;
  const std::size_t n = p.size() / dim;
  g.pts = p;
  g.origin.resize(n);
  for (std::size_t i = 0; i < n; ++i) g.origin[i] = i;
  if (!per.toroidal) return g;
  margin = std::min(margin, std::max(per.width, per.height));
  for (std::size_t i = 0; i < n; ++i) {
    const double x = p[i * dim], y = p[i * dim + 1];
    for (int sx = -1; sx <= 1; ++sx)
      for (int sy = -1; sy <= 1; ++sy) {
        if (!sx && !sy) continue;
        if (sx == -1 && x < per.width - margin) continue;  // shifted left: must be near the right
        if (sx == 1 && x > margin) continue;
        if (sy == -1 && y < per.height - margin) continue;
        if (sy == 1 && y > margin) continue;
        for (int d = 0; d < dim; ++d) g.pts.push_back(p[i * dim + d]);
        g.pts[g.pts.size() - dim] += sx * per.width;
        g.pts[g.pts.size() - dim + 1] += sy * per.height;
        g.origin.push_back(i);
      }
  }
  return g;
}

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

std::size_t count_conflicts(const SampleSet& s, const BilateralMetric& metric, double radius,
                            ConflictRule rule, const Periodicity& periodic) {
  check_periodicity(s, periodic);
  const int D = metric.lifted_dim(s.position_dim, s.feature_dim);
  const std::size_t n = s.size();
  const std::vector<double> q = lift_samples(s, metric);
  double rmax = radius;
  if (s.adaptive()) rmax = *std::max_element(s.radius.begin(), s.radius.end());
  Periodicity per = periodic;
  per.width /= metric.sigma_p, per.height /= metric.sigma_p;
  const WithGhosts g = add_ghosts(q, D, per, 1.01 * rmax);
  Cloud cloud{g.pts.data(), g.origin.size(), D};
  Tree tree(D, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(12));
  tree.buildIndex();
  return tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, n, 512), std::size_t(0),
      [&](const auto& r, std::size_t acc) {
        std::vector<std::pair<std::size_t, double>> m;
        nanoflann::SearchParams params;
        params.sorted = false;
        for (std::size_t i = r.begin(); i != r.end(); ++i) {
          m.clear();
          tree.radiusSearch(&q[i * D], rmax * rmax, m, params);
          for (const auto& [j, d2] : m) {
            const std::size_t o = g.origin[j];
            if (o <= i) continue;  // each pair once
            const double t =
                s.adaptive() ? conflict_threshold(rule, s.radius[i], s.radius[o]) : radius;
            if (d2 < t * t * (1 - 1e-12)) ++acc;
          }
        }
        return acc;
      },
      std::plus<>());
}

}  // namespace bbn
