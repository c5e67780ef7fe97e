// Eq. 6 (the exact Voronoi assignment, and the power diagram CCVT starts from), Eq. 5, and the
// site adjacency of an assignment.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "bbn/core/error.hpp"
#include "internal.hpp"
#include "site_tree.hpp"

namespace bbn {
namespace relaxation {

namespace {

// The periodic images of a query x (lifted coordinates, the torus LW × LH) searched after the
// query itself, whenever a border is closer than the best site so far (r.best): a site reached
// across the border x = 0 (or its opposite) is at least the query's distance to that border away,
// likewise along y and, across both, at the corner. x is restored.
template <class Tree, class Result>
void search_periodic_images(const Tree& tree, Result& r, std::vector<double>& x, double LW,
                            double LH, const nanoflann::SearchParams& params) {
  const double bx = std::min(x[0], LW - x[0]), by = std::min(x[1], LH - x[1]);
  const double sx = x[0] < 0.5 * LW ? LW : -LW, sy = x[1] < 0.5 * LH ? LH : -LH;
  const double x0 = x[0], y0 = x[1];
  if (bx * bx < r.best) {
    x[0] = x0 + sx, x[1] = y0;
    tree.findNeighbors(r, x.data(), params);
  }
  if (by * by < r.best) {
    x[0] = x0, x[1] = y0 + sy;
    tree.findNeighbors(r, x.data(), params);
  }
  if (bx * bx + by * by < r.best) {
    x[0] = x0 + sx, x[1] = y0 + sy;
    tree.findNeighbors(r, x.data(), params);
  }
  x[0] = x0, x[1] = y0;
}

// A 1-NN result set that starts from a known candidate (the hint), so that the search only visits
// the part of the tree that could hold something closer. Exact: anything strictly closer wins.
struct BoundedNearest {
  double best;
  Index index;
  std::size_t size() const { return 1; }
  bool full() const { return true; }
  double worstDist() const { return best; }
  bool addPoint(double d, Index i) {
    if (d < best) best = d, index = i;
    return true;
  }
};

// The anisotropic 1-NN result set. The tree is Euclidean in the lifted space with the positions
// scaled by √c (anisotropic_tree_scale): its distance t(x, s) = c|Δp|²/σp² + |Δv|²/σv² (+ the
// power offset, one more coordinate) is a lower bound of the true d²(x, s) (+ offset) of every
// site. The set reports the best true value found so far as worstDist(), so the tree visits every
// site with t < best, and evaluates the true d² (DiscreteDomain::distance2 with the site's M(s))
// of each site it is handed. Exact: a site s with true d² < best has t ≤ d² < best, so neither its
// subtree (whose box bound is ≤ t) nor the site itself is pruned, and it is evaluated; the true
// minimum is therefore found (ties: the first evaluated, as in the isotropic search).
struct AnisotropicNearest {
  const DiscreteDomain& d;
  const SampleSet& sites;
  const double* M;       // per site M(s), 3 values each
  const double* offset;  // per site power offset (zeros for Eq. 6)
  std::size_t k;         // the dense point
  double best;           // best d² + offset
  double best_d2;        // its d²
  Index index;
  std::size_t size() const { return 1; }
  bool full() const { return true; }
  double worstDist() const { return best; }
  bool addPoint(double, Index i) {
    const double e = d.distance2(k, site_position(sites, i), site_feature(sites, i), &M[3 * i]);
    if (e + offset[i] < best) best = e + offset[i], best_d2 = e, index = i;
    return true;
  }
};

// assign() on an anisotropic domain: the same k-d tree query (periodic images included) with the
// lower-bounding tree of AnisotropicNearest and the true d² per candidate.
std::vector<Index> assign_anisotropic(const DiscreteDomain& d, const SampleSet& sites,
                                      std::span<const double> weights, std::span<const Index> hint,
                                      double* energy) {
  const std::size_t n = sites.size(), M = d.size();
  const bool power = !weights.empty();
  const int L = lifted_dim(d), D = L + (power ? 1 : 0);
  const std::vector<double> Ms = site_metrics(d, sites);
  const double ipc = d.metric().inv_sigma_p() * std::sqrt(anisotropic_tree_scale(d));
  auto lift = [&](const double* p, const double* v, double* q) {
    lift_point(d, p, v, q);  // the features as in Eq. 2, the positions scaled by √c
    q[0] = p[0] * ipc, q[1] = p[1] * ipc;
  };
  std::vector<double> q(n * D), offset(n, 0.0);
  const double W = power ? *std::max_element(weights.begin(), weights.end()) : 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    lift(site_position(sites, i), site_feature(sites, i), &q[i * D]);
    if (power) offset[i] = W - weights[i], q[i * D + L] = std::sqrt(offset[i]);
  }
  const bool use_hint = hint.size() == M;
  const double LW = d.width() * ipc, LH = d.height() * ipc;  // the torus in tree units
  std::vector<Index> owner(M);
  const std::size_t blocks = (M + kBlock - 1) / kBlock;
  std::vector<double> partial(blocks, 0);
  with_site_tree_dim(D, [&](auto dim) {
    constexpr int DIM = decltype(dim)::value;
    const SiteCloudT<DIM> cloud{q.data(), n, D};
    SiteTreeT<DIM> tree(D, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(16));
    tree.buildIndex();
    tbb::parallel_for(std::size_t(0), blocks, [&](std::size_t b) {
      std::vector<double> x(D, 0.0);
      const nanoflann::SearchParams params;
      double e = 0;
      for (std::size_t k = b * kBlock; k < std::min(M, (b + 1) * kBlock); ++k) {
        lift(d.position(k), d.feature(k), x.data());
        AnisotropicNearest r{
            d, sites, Ms.data(), offset.data(), k, std::numeric_limits<double>::infinity(), 0, 0};
        if (use_hint) {
          const Index h = hint[k] < n ? hint[k] : 0;
          r.index = h;
          r.best_d2 = d.distance2(k, site_position(sites, h), site_feature(sites, h), &Ms[3 * h]);
          r.best = r.best_d2 + offset[h];
        }
        tree.findNeighbors(r, x.data(), params);  // Eq. 6
        // A site reached across the border x = 0 (or its opposite) has a wrapped |Δx| of at least
        // the query's distance to that border, so its t, and hence its d², is at least bx².
        if (d.toroidal()) search_periodic_images(tree, r, x, LW, LH, params);
        owner[k] = r.index;
        if (energy) e += d.energy_weight(k) * r.best_d2;
      }
      partial[b] = e;
    });
  });
  if (energy) *energy = std::accumulate(partial.begin(), partial.end(), 0.0);
  return owner;
}

}  // namespace

std::vector<Index> assign(const DiscreteDomain& d, const SampleSet& sites,
                          std::span<const double> weights, std::span<const Index> hint,
                          double* energy) {
  const std::size_t n = sites.size(), M = d.size();
  if (n == 0) throw InputError("the Voronoi step needs at least one site");
  if (d.anisotropic()) return assign_anisotropic(d, sites, weights, hint, energy);
  const bool power = !weights.empty();
  const int L = lifted_dim(d), D = L + (power ? 1 : 0);
  std::vector<double> q(n * D), offset(n, 0.0);
  const double W = power ? *std::max_element(weights.begin(), weights.end()) : 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    lift_point(d, site_position(sites, i), site_feature(sites, i), &q[i * D]);
    if (power) offset[i] = W - weights[i], q[i * D + L] = std::sqrt(offset[i]);
  }
  const bool use_hint = hint.size() == M;
  const double ip = d.metric().inv_sigma_p();
  const double LW = d.width() * ip, LH = d.height() * ip;  // the torus in lifted units
  std::vector<Index> owner(M);
  const std::size_t blocks = (M + kBlock - 1) / kBlock;
  std::vector<double> partial(blocks, 0);
  with_site_tree_dim(D, [&](auto dim) {
    constexpr int DIM = decltype(dim)::value;
    const SiteCloudT<DIM> cloud{q.data(), n, D};
    SiteTreeT<DIM> tree(D, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(16));
    tree.buildIndex();
    tbb::parallel_for(std::size_t(0), blocks, [&](std::size_t b) {
      std::vector<double> x(D, 0.0);
      const nanoflann::SearchParams params;
      double e = 0;
      for (std::size_t k = b * kBlock; k < std::min(M, (b + 1) * kBlock); ++k) {
        lift_point(d, d.position(k), d.feature(k), x.data());
        BoundedNearest r{std::numeric_limits<double>::infinity(), 0};
        Index h = Index(-1);
        double h_d2 = 0;  // d² to the hint (without the offset)
        if (use_hint) {
          h = r.index = hint[k] < n ? hint[k] : 0;
          h_d2 = d.distance2(k, site_position(sites, h), site_feature(sites, h));
          r.best = h_d2 + offset[h];
        }
        tree.findNeighbors(r, x.data(), params);  // Eq. 6
        // (The power offsets only add to the distance, so the border test stays conservative.)
        if (d.toroidal()) search_periodic_images(tree, r, x, LW, LH, params);
        owner[k] = r.index;
        // The energy from d² itself (a tree distance can differ in the last bits): the hint's
        // if it won, else recomputed.
        if (energy)
          e += d.energy_weight(k) * (r.index == h ? h_d2
                                                  : d.distance2(k, site_position(sites, r.index),
                                                                site_feature(sites, r.index)));
      }
      partial[b] = e;
    });
  });
  if (energy) *energy = std::accumulate(partial.begin(), partial.end(), 0.0);
  return owner;
}

// The pairs (a < b) of sites owning neighbouring dense points (wrapped on the torus), sorted, each
// once: the cut edges collected per fixed block of dense points (in parallel), bucketed by the
// smaller site (counting sort), then each small bucket sorted and deduplicated (in parallel) —
// O(M), no global sort. The result is a sorted set, so it does not depend on the blocking.
std::vector<std::pair<Index, Index>> neighbour_pairs(const DiscreteDomain& d,
                                                     std::span<const Index> owner, std::size_t n) {
  const std::size_t M = d.size(), blocks = (M + kBlock - 1) / kBlock;
  std::vector<std::vector<std::pair<Index, Index>>> cut(blocks);
  tbb::parallel_for(std::size_t(0), blocks, [&](std::size_t b) {
    auto& out = cut[b];
    for (std::size_t k = b * kBlock; k < std::min(M, (b + 1) * kBlock); ++k) {
      const Index ok = owner[k];
      for (Index q : d.neighbours(k))
        if (q > k)
          if (const Index oq = owner[q]; oq != ok)
            out.emplace_back(std::min(ok, oq), std::max(ok, oq));
    }
  });
  std::vector<std::size_t> start(n + 1, 0);
  for (const auto& c : cut)
    for (const auto& [a, b] : c) ++start[std::size_t(a) + 1];
  for (std::size_t i = 0; i < n; ++i) start[i + 1] += start[i];
  std::vector<Index> other(start[n]);
  std::vector<std::size_t> fill(start.begin(), start.end() - 1);
  for (const auto& c : cut)
    for (const auto& [a, b] : c) other[fill[a]++] = b;
  std::vector<std::size_t> kept(n, 0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1024), [&](const auto& r) {
    for (std::size_t i = r.begin(); i != r.end(); ++i) {
      const auto first = other.begin() + std::ptrdiff_t(start[i]);
      const auto last = other.begin() + std::ptrdiff_t(start[i + 1]);
      std::sort(first, last);
      kept[i] = std::size_t(std::unique(first, last) - first);
    }
  });
  std::vector<std::pair<Index, Index>> pairs;
  pairs.reserve(std::accumulate(kept.begin(), kept.end(), std::size_t(0)));
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t t = 0; t < kept[i]; ++t) pairs.emplace_back(Index(i), other[start[i] + t]);
  return pairs;
}

}  // namespace relaxation

using namespace relaxation;

std::vector<Index> voronoi_assign(const DiscreteDomain& d, const SampleSet& sites,
                                  std::span<const Index> hint, double* energy) {
  require_sites_fit(d, sites, "voronoi_assign()");
  return assign(d, sites, {}, hint, energy);
}

double bilateral_energy(const DiscreteDomain& d, const SampleSet& sites,
                        std::span<const Index> owner) {
  require_sites_fit(d, sites, "bilateral_energy()");
  if (owner.size() != d.size())
    throw InputError("bilateral_energy: one owner per dense point expected");
  const std::size_t M = d.size(), blocks = (M + kBlock - 1) / kBlock;
  std::vector<double> partial(blocks, 0);
  const std::vector<double> Ms = site_metrics(d, sites);
  tbb::parallel_for(std::size_t(0), blocks, [&](std::size_t b) {
    double e = 0;
    for (std::size_t k = b * kBlock; k < std::min(M, (b + 1) * kBlock); ++k)
      e += d.energy_weight(k) * d.distance2(k, site_position(sites, owner[k]),
                                            site_feature(sites, owner[k]),
                                            site_metric_of(Ms, owner[k]));
    partial[b] = e;  // Eq. 5
  });
  return std::accumulate(partial.begin(), partial.end(), 0.0);
}

}  // namespace bbn
