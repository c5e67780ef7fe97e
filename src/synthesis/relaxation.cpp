#include "bbn/synthesis/relaxation.hpp"
#include "bbn/core/row_major_cloud.hpp"

#include <fmt/format.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>
#include <nanoflann.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <tuple>

#include "bbn/core/error.hpp"

namespace bbn {

RelaxationMethod parse_relaxation_method(const std::string& name) {
  if (name == "lloyd") return RelaxationMethod::Lloyd;
  if (name == "ccvt") return RelaxationMethod::Ccvt;
  throw InputError(fmt::format("unknown relaxation '{}': use lloyd or ccvt", name));
}
const char* to_string(RelaxationMethod m) {
  return m == RelaxationMethod::Lloyd ? "lloyd" : "ccvt";
}

namespace {

using Index = std::uint32_t;
constexpr std::size_t kBlock = 4096;  // dense points per parallel block (fixed: deterministic sums)

// The lifted sites (row-major, dim per site), for nanoflann.
using SiteCloud = RowMajorCloud;
using SiteTree =
    nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, SiteCloud>, SiteCloud,
                                        -1, Index>;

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

int lifted_dim(const DiscreteDomain& d) {
  return d.metric().spatial_only() ? 2 : 2 + d.feature_dim();
}

void lift_point(const DiscreteDomain& d, const double* p, const double* v, double* q) {
  const double ip = d.metric().inv_sigma_p();
  q[0] = p[0] * ip, q[1] = p[1] * ip;
  if (d.metric().spatial_only()) return;
  const double iv = d.metric().inv_sigma_v();
  for (int c = 0; c < d.feature_dim(); ++c) q[2 + c] = v[c] * iv;  // Eq. 2
}

const double* site_feature(const SampleSet& s, std::size_t i) {
  return s.feature_dim ? s.features.data() + i * s.feature_dim : nullptr;
}

// Eq. 6, or the power diagram d²(x, sᵢ) − wᵢ when weights are given: with W = max w, the offset
// W − wᵢ ≥ 0 becomes one more lifted coordinate √(W − wᵢ) of site i (0 for the dense points), so
// both are exact nearest-neighbour queries in the same k-d tree. `energy` receives Eq. 5 (the
// plain d², without the offsets).
std::vector<Index> assign(const DiscreteDomain& d, const SampleSet& sites,
                          std::span<const double> weights, std::span<const Index> hint,
                          double* energy) {
  const std::size_t n = sites.size(), M = d.size();
  if (n == 0) throw InputError("the Voronoi step needs at least one site");
  const bool power = !weights.empty();
  const int L = lifted_dim(d), D = L + (power ? 1 : 0);
  std::vector<double> q(n * D), offset(n, 0.0);
  const double W = power ? *std::max_element(weights.begin(), weights.end()) : 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    lift_point(d, &sites.positions[2 * i], site_feature(sites, i), &q[i * D]);
    if (power) offset[i] = W - weights[i], q[i * D + L] = std::sqrt(offset[i]);
  }
  SiteCloud cloud{q.data(), n, D};
  SiteTree tree(D, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(16));
  tree.buildIndex();
  const bool use_hint = hint.size() == M;
  const double ip = d.metric().inv_sigma_p();
  const double LW = d.width() * ip, LH = d.height() * ip;  // the torus in lifted units
  auto dist = [&](std::size_t k, Index i) {
    return d.distance2(k, &sites.positions[2 * i], site_feature(sites, i)) + offset[i];
  };
  std::vector<Index> owner(M);
  const std::size_t blocks = (M + kBlock - 1) / kBlock;
  std::vector<double> partial(blocks, 0);
  tbb::parallel_for(std::size_t(0), blocks, [&](std::size_t b) {
    std::vector<double> x(D, 0.0);
    const nanoflann::SearchParams params;
    double e = 0;
    for (std::size_t k = b * kBlock; k < std::min(M, (b + 1) * kBlock); ++k) {
      lift_point(d, d.position(k), d.feature(k), x.data());
      BoundedNearest r{std::numeric_limits<double>::infinity(), 0};
      if (use_hint) {
        r.index = hint[k] < n ? hint[k] : 0;
        r.best = dist(k, r.index);
      }
      tree.findNeighbors(r, x.data(), params);  // Eq. 6
      if (d.toroidal()) {
        // Periodic images of the query, whenever a border is closer than the best site so far
        // (the offsets only add to the distance, so the test stays conservative).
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
      owner[k] = r.index;
      // A wrapped hint distance and a tree distance can differ in the last bits: recompute.
      e += d.energy_weight(k) *
           d.distance2(k, &sites.positions[2 * r.index], site_feature(sites, r.index));
    }
    partial[b] = e;
  });
  if (energy) *energy = std::accumulate(partial.begin(), partial.end(), 0.0);
  return owner;
}
std::vector<Index> power_assign(const DiscreteDomain& d, const SampleSet& sites,
                                std::span<const double> w, std::span<const Index> hint,
                                double* energy) {
  return assign(d, sites, w, hint, energy);
}

// Cell lists: the dense points of each site, as offsets into one array (counting sort).
struct Cells {
  std::vector<std::size_t> offset;
  std::vector<Index> points;
  std::span<const Index> of(std::size_t site) const {
    return {points.data() + offset[site], offset[site + 1] - offset[site]};
  }
};
Cells make_cells(std::span<const Index> owner, std::size_t sites) {
  Cells c;
  c.offset.assign(sites + 1, 0);
  for (Index o : owner) ++c.offset[o + 1];
  for (std::size_t i = 0; i < sites; ++i) c.offset[i + 1] += c.offset[i];
  c.points.resize(owner.size());
  std::vector<std::size_t> fill(c.offset.begin(), c.offset.end() - 1);
  for (std::size_t k = 0; k < owner.size(); ++k) c.points[fill[owner[k]]++] = Index(k);
  return c;
}

double cell_energy(const DiscreteDomain& d, std::span<const Index> pts, const double* p,
                   const double* v) {
  double e = 0;
  for (Index k : pts) e += d.energy_weight(k) * d.distance2(k, p, v);
  return e;
}

// Lifted squared distance between rows a and b (D coordinates each), the spatial ones wrapped on
// a torus of lifted size LW × LH (0: plain).
double lifted_d2(const double* a, const double* b, int D, double LW, double LH) {
  double dx = a[0] - b[0], dy = a[1] - b[1];
  if (LW > 0) dx -= LW * std::round(dx / LW), dy -= LH * std::round(dy / LH);
  double e = dx * dx + dy * dy;
  for (int c = 2; c < D; ++c) e += (a[c] - b[c]) * (a[c] - b[c]);
  return e;
}

// A result set that tells whether some other site lies within √r2 and closer than it was before
// the step (`before`: the lifted sites before the step).
struct CloserWithin {
  double r2;
  Index self;
  const double* before;
  int D;
  double LW, LH;
  bool hit = false;
  std::size_t size() const { return 0; }
  bool full() const { return true; }
  double worstDist() const { return hit ? 0.0 : r2; }
  bool addPoint(double dist, Index j) {
    if (j != self && dist < r2 &&
        dist < lifted_d2(before + std::size_t(self) * D, before + std::size_t(j) * D, D, LW, LH))
      hit = true;
    return !hit;
  }
};

// The separation safeguard: a pair of sites may end closer than `sep` (lifted) only if it is no
// closer than before the step. The moves (positions and features back to `old_p`, `old_v`) of the
// sites in a pair that breaks this are undone, until none does. Each round undoes at least one
// move, and with all moves undone nothing breaks it, so this ends; and undoing a move keeps the
// energy guarantee.
void keep_separation(const DiscreteDomain& d, SampleSet& s, const std::vector<double>& old_p,
                     const std::vector<double>& old_v, double sep) {
  if (!(sep > 0)) return;
  const std::size_t n = s.size();
  const int D = lifted_dim(d), nv = s.feature_dim;
  std::vector<char> moved(n), undo(n);
  for (std::size_t i = 0; i < n; ++i)
    moved[i] = s.positions[2 * i] != old_p[2 * i] || s.positions[2 * i + 1] != old_p[2 * i + 1];
  const double ip = d.metric().inv_sigma_p();
  const double LW = d.toroidal() ? d.width() * ip : 0, LH = d.toroidal() ? d.height() * ip : 0;
  std::vector<double> q(n * D), before(n * D);
  for (std::size_t i = 0; i < n; ++i)
    lift_point(d, &old_p[2 * i], old_v.data() + i * nv, &before[i * D]);
  for (;;) {
    for (std::size_t i = 0; i < n; ++i)
      lift_point(d, &s.positions[2 * i], site_feature(s, i), &q[i * D]);
    SiteCloud cloud{q.data(), n, D};
    SiteTree tree(D, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(16));
    tree.buildIndex();
    std::fill(undo.begin(), undo.end(), 0);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 256), [&](const auto& r) {
      std::vector<double> x(D);
      const nanoflann::SearchParams params;
      for (std::size_t i = r.begin(); i != r.end(); ++i) {
        if (!moved[i]) continue;  // a pair with a moved site is seen from that site
        CloserWithin hit{sep * sep, Index(i), before.data(), D, LW, LH};
        const int images = d.toroidal() ? 1 : 0;
        for (int oy = -images; oy <= images && !hit.hit; ++oy)
          for (int ox = -images; ox <= images && !hit.hit; ++ox) {
            std::copy(&q[i * D], &q[i * D] + D, x.begin());
            x[0] += ox * LW, x[1] += oy * LH;
            tree.findNeighbors(hit, x.data(), params);
          }
        undo[i] = hit.hit;
      }
    });
    std::size_t undone = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (!undo[i]) continue;
      ++undone, moved[i] = 0;
      s.positions[2 * i] = old_p[2 * i], s.positions[2 * i + 1] = old_p[2 * i + 1];
      std::copy(old_v.data() + i * nv, old_v.data() + (i + 1) * nv, s.features.data() + i * nv);
    }
    if (!undone) return;
  }
}

// Eq. 8, then projection, feature re-read, and the safeguards that keep E from increasing and
// sites apart.
// Sub-pixel cells for Lloyd: a dense point next to the bisector with a 4-neighbour of another
// site lends a fraction f of itself to that site, f = ½ − t, t being where the bisector crosses the
// segment between the two points (linear interpolation of d²ⱼ − d²ᵢ, exact distances), the largest
// over its neighbours. Hard cells make discrete Lloyd lock into a fixed point as soon as the moves
// stop changing the assignment (on the 1024² torus at ρ ≈ 0.77, where 2048² reaches 0.80); the
// fractions make the centroids continuous in the site positions.
struct Spill {
  std::vector<float> f;  // per dense point: the fraction lent (0: none)
  Cells in;              // per site: the dense points lending to it (last bin: none)
};
Spill make_spill(const DiscreteDomain& d, const SampleSet& sites, std::span<const Index> owner) {
  const std::size_t n = sites.size(), M = d.size();
  const int W = d.grid_width(), H = d.grid_height();
  Spill sp;
  sp.f.assign(M, 0.0f);
  std::vector<Index> to(M, Index(n));
  auto d2 = [&](std::size_t k, Index i) {
    return d.distance2(k, &sites.positions[2 * i], site_feature(sites, i));
  };
  tbb::parallel_for(0, H, [&](int y) {
    for (int x = 0; x < W; ++x) {
      const std::size_t k = std::size_t(y) * W + x;
      const Index i = owner[k];
      double best = 0;
      auto edge = [&](int xx, int yy) {
        if (d.toroidal()) xx = (xx + W) % W, yy = (yy + H) % H;
        if (xx < 0 || yy < 0 || xx >= W || yy >= H) return;
        const std::size_t k2 = std::size_t(yy) * W + xx;
        const Index j = owner[k2];
        if (j == i) return;
        const double g = d2(k, j) - d2(k, i), g2 = d2(k2, j) - d2(k2, i);
        if (!(g - g2 > 0)) return;
        const double f = 0.5 - g / (g - g2);
        if (f > best) best = f, to[k] = j;
      };
      edge(x - 1, y), edge(x + 1, y), edge(x, y - 1), edge(x, y + 1);
      sp.f[k] = float(std::min(best, 0.5));
    }
  });
  sp.in = make_cells(to, n + 1);
  return sp;
}

void centroid_step(const DiscreteDomain& d, SampleSet& sites, const Cells& cells, int backtracks,
                   double omega, double sep, const Spill* spill = nullptr) {
  const int nv = sites.feature_dim;
  const std::vector<double> old_p = sites.positions, old_v = sites.features;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, sites.size(), 64), [&](const auto& r) {
    std::vector<double> v(nv), vbest(nv);
    for (std::size_t i = r.begin(); i != r.end(); ++i) {
      const std::span<const Index> pts = cells.of(i);
      if (pts.empty()) continue;
      double* s = &sites.positions[2 * i];
      double* sv = nv ? &sites.features[i * nv] : nullptr;
      double m[2];
      {
        double a = 0, b = 0, c = 0, bx = 0, by = 0;
        auto add = [&](Index k, double w) {
          const double* J = d.jtj(k);
          const double* x = d.position(k);
          const double ux = s[0] + d.delta_x(x[0], s[0]), uy = s[1] + d.delta_y(x[1], s[1]);
          a += w * J[0], b += w * J[1], c += w * J[2];
          bx += w * (J[0] * ux + J[1] * uy);
          by += w * (J[1] * ux + J[2] * uy);
        };
        for (Index k : pts) add(k, d.energy_weight(k) * (spill ? 1.0 - spill->f[k] : 1.0));
        if (spill)
          for (Index k : spill->in.of(i)) add(k, d.energy_weight(k) * spill->f[k]);
        const double det = a * c - b * b;
        if (!(det > 0)) continue;
        m[0] = (c * bx - b * by) / det;  // (Σ JᵀJ μ)⁻¹ Σ JᵀJ μ x  (Eq. 8)
        m[1] = (a * by - b * bx) / det;
      }
      if (spill) {  // no per-cell check: relax() checks the total energy instead
        double p[2] = {s[0] + omega * (m[0] - s[0]), s[1] + omega * (m[1] - s[1])};
        d.project(p);
        d.feature_at(p, v.data());
        s[0] = p[0], s[1] = p[1];
        std::copy(v.begin(), v.end(), sv);
        continue;
      }
      const double e_old = cell_energy(d, pts, s, sv);
      // ω first (if over-relaxing), then 1, 1/2, … (`backtracks` halvings).
      const int first = omega > 1 ? -1 : 0;
      for (int t = first; t <= backtracks; ++t) {
        const double step = t < 0 ? omega : std::ldexp(1.0, -t);
        double p[2] = {s[0] + step * (m[0] - s[0]), s[1] + step * (m[1] - s[1])};
        d.project(p);
        d.feature_at(p, v.data());
        if (cell_energy(d, pts, p, v.data()) <= e_old) {
          s[0] = p[0], s[1] = p[1];
          std::copy(v.begin(), v.end(), sv);
          break;
        }
      }
    }
  });
  keep_separation(d, sites, old_p, old_v, sep);
}

// ---- CCVT (Balzer et al. 2009) on the dense points ------------------------------------------

struct Ccvt {
  const DiscreteDomain& d;
  SampleSet& sites;
  std::vector<Index>& owner;
  double C = 0;                               // target capacity
  std::vector<double> cap{};                  // per site
  std::vector<std::vector<Index>> members{};  // per site
  std::size_t swaps = 0;

  double d2(Index k, std::size_t site) const {
    return d.distance2(k, &sites.positions[2 * site], site_feature(sites, site));
  }

  // The 4-neighbour pixel grid (wrapped on the torus) tells which sites are neighbours.
  template <class F>
  void for_each_grid_edge(F&& f) const {
    const int W = d.grid_width(), H = d.grid_height();
    for (int j = 0; j < H; ++j)
      for (int i = 0; i < W; ++i) {
        const std::size_t k = std::size_t(j) * W + i;
        if (i + 1 < W)
          f(k, k + 1);
        else if (d.toroidal())
          f(k, std::size_t(j) * W);
        if (j + 1 < H)
          f(k, k + W);
        else if (d.toroidal())
          f(k, std::size_t(i));
      }
  }
  // The pairs (a < b) of sites owning 4-neighbouring dense points, sorted, each once: bucketed by
  // the smaller site (counting sort), then each small bucket sorted — O(M), no global sort.
  std::vector<std::pair<Index, Index>> neighbour_pairs() const {
    const std::size_t n = sites.size();
    std::vector<std::size_t> start(n + 1, 0);
    for_each_grid_edge([&](std::size_t a, std::size_t b) {
      const Index oa = owner[a], ob = owner[b];
      if (oa != ob) ++start[std::size_t(std::min(oa, ob)) + 1];
    });
    for (std::size_t i = 0; i < n; ++i) start[i + 1] += start[i];
    std::vector<Index> other(start[n]);
    std::vector<std::size_t> fill(start.begin(), start.end() - 1);
    for_each_grid_edge([&](std::size_t a, std::size_t b) {
      const Index oa = owner[a], ob = owner[b];
      if (oa != ob) other[fill[std::min(oa, ob)]++] = std::max(oa, ob);
    });
    std::vector<std::pair<Index, Index>> pairs;
    pairs.reserve(start[n] / 2 + 1);
    for (std::size_t i = 0; i < n; ++i) {
      const auto first = other.begin() + std::ptrdiff_t(start[i]);
      const auto last = other.begin() + std::ptrdiff_t(start[i + 1]);
      std::sort(first, last);
      for (auto it = first; it != last; ++it)
        if (it == first || *it != *(it - 1)) pairs.emplace_back(Index(i), *it);
    }
    return pairs;
  }

  std::vector<std::vector<Index>> members_of(const std::vector<Index>& o) const {
    std::vector<std::vector<Index>> m(sites.size());
    for (std::size_t k = 0; k < o.size(); ++k) m[o[k]].push_back(Index(k));
    return m;
  }
  void recount() {
    cap.assign(sites.size(), 0);
    for (std::size_t k = 0; k < owner.size(); ++k) cap[owner[k]] += d.mass(k);
  }

  // Initial assignment. A capacity-constrained assignment that minimises Eq. 5 for fixed sites is
  // a power diagram (the optimal-transport view of CCVT, Aurenhammer et al. 1998, de Goes et al.
  // 2012): x goes to argminᵢ d²(x, sᵢ) − wᵢ. Starting from the exact Voronoi assignment (w = 0),
  // the weights are raised where a cell is short of C and lowered where it is over (a damped
  // Newton step with the diagonal of a hexagonal cell, ∂cap/∂w ≈ √3 ρ), so the cells stay
  // compact and the energy stays close to the Voronoi energy. What is left over (the capacities
  // are piecewise constant in w) is evened out point by point by balance().
  void initialise(const std::vector<Index>& voronoi, int power_iterations) {
    const std::size_t n = sites.size(), M = d.size();
    C = d.total_mass() / double(n);
    owner = voronoi;
    std::vector<double> w(n, 0), area(n);
    const double global_ratio = d.lifted_area() / d.total_mass();  // unscaled area per mass
    std::vector<Index> best = owner;
    double best_dev = std::numeric_limits<double>::infinity();
    for (int t = 0;; ++t) {
      recount();
      std::fill(area.begin(), area.end(), 0.0);
      double mean_mass = 0;
      for (std::size_t k = 0; k < M; ++k)
        area[owner[k]] += d.mass(k) / d.density(k), mean_mass += d.mass(k);
      mean_mass /= double(M);
      double dev = 0;
      for (std::size_t i = 0; i < n; ++i) dev += std::abs(cap[i] - C);
      if (dev < best_dev) best_dev = dev, best = owner;
      // Done when the cells are off by about a dense point each on average.
      if (t == power_iterations || dev <= double(n) * mean_mass) break;
      for (std::size_t i = 0; i < n; ++i) {
        const double ratio = cap[i] > 0 ? area[i] / cap[i] : global_ratio;
        w[i] += 0.4 / std::sqrt(3.0) * (C - cap[i]) * ratio;
      }
      owner = power_assign(d, sites, w, owner, nullptr);
    }
    owner = std::move(best);
    recount();
    members = members_of(owner);
    balance();
    repair();
  }

  // Evens out what the power diagram left, to within half of each cell's largest dense point:
  // from a site off its target, a breadth-first search over the neighbouring sites finds the
  // nearest site off the other way, and one dense point moves along each hop of that path (the
  // cheapest in energy among those whose mass matches what came in, so that the intermediate sites
  // keep their capacity where the masses are equal). A chain that does not lower Σ (cap − C)² over
  // its sites is undone, so the rounds terminate.
  // The heaviest dense point of site i's cell: the unit of the capacity bound.
  double largest_mass(std::size_t i) const {
    double m = 0;
    for (Index k : members[i]) m = std::max(m, d.mass(k));
    return m;
  }

  void balance() {
    const std::size_t n = sites.size();
    std::vector<std::vector<Index>> adj(n);
    std::vector<Index> parent(n), queue, path, order(n);
    std::vector<int> depth(n, 0);
    // Unbounded chains: limiting them to two hops keeps the camera.png (σv = 9) initial energy at
    // 1.5× the Voronoi energy instead of 4.3×, but leaves capacities off by several points.
    const int max_depth = 1 << 30;
    std::vector<std::size_t> seen(n, std::size_t(-1));
    std::vector<std::tuple<Index, Index, Index>> moves;  // (point, from, to)
    std::size_t stamp = 0;
    auto largest = [&](std::size_t i) { return largest_mass(i); };
    auto excess = [&](std::size_t i) { return std::abs(cap[i] - C) - 0.5 * largest(i); };
    for (int round = 0; round < 128; ++round) {
      for (auto& a : adj) a.clear();
      for (const auto& [a, b] : neighbour_pairs()) adj[a].push_back(b), adj[b].push_back(a);
      std::iota(order.begin(), order.end(), Index(0));
      std::vector<double> ex(n);
      for (std::size_t i = 0; i < n; ++i) ex[i] = excess(i);
      std::stable_sort(order.begin(), order.end(), [&](Index x, Index y) { return ex[x] > ex[y]; });
      std::size_t improved = 0;
      for (std::size_t attempt = 0; attempt < 4 * n; ++attempt) {
        const Index s0 = order[attempt % n];
        if (attempt >= n && !(ex[s0] > 0)) continue;  // later sweeps: only the chains that worked
        ex[s0] = 0;
        if (!(excess(s0) > 0) || members[s0].size() < 2) continue;
        const double dev0 = cap[s0] - C, m0 = cap[s0] / double(members[s0].size());
        const bool push = dev0 > 0;
        ++stamp;
        queue.assign(1, s0);
        seen[s0] = stamp;
        Index end = Index(-1);
        depth[s0] = 0;
        for (std::size_t h = 0; h < queue.size() && end == Index(-1); ++h)
          for (Index nb : adj[queue[h]]) {
            if (seen[nb] == stamp || depth[queue[h]] >= max_depth) continue;
            seen[nb] = stamp, parent[nb] = queue[h], depth[nb] = depth[queue[h]] + 1;
            const double dev = cap[nb] - C;
            if (push ? dev < dev0 - m0 : dev > dev0 + m0) {
              end = nb;
              break;
            }
            queue.push_back(nb);
          }
        if (end == Index(-1)) continue;
        path.assign(1, end);
        while (path.back() != s0) path.push_back(parent[path.back()]);
        if (push) std::reverse(path.begin(), path.end());  // points flow along the path
        double before = 0, after = 0;
        for (Index v : path) before += (cap[v] - C) * (cap[v] - C);
        moves.clear();
        double target = m0;
        for (std::size_t h = 0; h + 1 < path.size(); ++h) {
          const Index from = path[h], to = path[h + 1];
          if (members[from].size() < 2) break;
          double best = std::numeric_limits<double>::infinity(), best_miss = best;
          std::size_t best_l = 0;
          for (std::size_t l = 0; l < members[from].size(); ++l) {
            const Index k = members[from][l];
            // Masses within a quarter of the incoming one count as matching (then the cheapest
            // wins, i.e. a point on the boundary towards `to`).
            const double miss = std::max(0.0, std::abs(d.mass(k) - target) - 0.25 * target);
            const double cost = d.energy_weight(k) * (d2(k, to) - d2(k, from));
            if (miss < best_miss || (miss == best_miss && cost < best))
              best_miss = miss, best = cost, best_l = l;
          }
          const Index k = members[from][best_l];
          members[from][best_l] = members[from].back();
          members[from].pop_back();
          members[to].push_back(k);
          owner[k] = to, cap[from] -= d.mass(k), cap[to] += d.mass(k);
          moves.emplace_back(k, from, to);
          target = d.mass(k);
        }
        for (Index v : path) after += (cap[v] - C) * (cap[v] - C);
        if (after < before) {
          ++improved;
          ex[s0] = 1;  // try this site again in the next sweep
          continue;
        }
        for (auto it = moves.rbegin(); it != moves.rend(); ++it) {  // undo
          const auto [k, from, to] = *it;
          members[to].erase(std::find(members[to].begin(), members[to].end(), k));
          members[from].push_back(k);
          owner[k] = from, cap[from] += d.mass(k), cap[to] -= d.mass(k);
        }
      }
      if (!improved) break;
    }
  }

  // The guarantee balance() cannot give (its chains match masses loosely and are undone when they
  // do not help, so it can get stuck): afterwards every site is within one dense point (its
  // largest, L) of C. While some site is off by more than that, a breadth-first search over the
  // site adjacency finds the nearest site off the other way (a surplus site looks for any deficit,
  // a deficit site for any surplus), and one dense point moves along each hop of that path, from
  // the surplus end towards the deficit end, the cheapest in energy among the candidates: first
  // with loosely matching masses, otherwise with exactly the mass of the first point (the point
  // that just came in always qualifies), so that the intermediate sites keep their capacity and
  // largest point and only the ends change. A path is kept only if it lowers (Ψ, Φ)
  // lexicographically, Ψ = Σ max(0, |capᵢ − C| − Lᵢ) the total violation, Φ = Σ |capᵢ − C|.
  // The exact pass always lowers Ψ: the first point is never the source's only largest one, so
  // the source keeps its L and, losing m ≤ L, stays within it if it was (−m ≤ dev − m) or gets
  // closer if it was over; the sink, getting m, ends within max(its L, m) if the point overfills
  // it, closer by m otherwise, and the violating end is one of the two. A violating surplus site
  // always has two points or more, and Σ (capᵢ − C) = 0 means the other end exists; the sites are
  // connected. So every path strictly lowers (Ψ, Φ) and the assignments are finitely many: this
  // ends. The bounded loop only turns a pathological input (a single point heavier than C) into a
  // clear error.
  void repair() {
    const std::size_t n = sites.size(), M = d.size();
    std::vector<std::vector<Index>> adj(n);
    std::vector<Index> parent(n), queue, path;
    std::vector<std::size_t> seen(n, std::size_t(-1));
    std::vector<std::tuple<Index, Index, Index>> moves;  // (point, from, to)
    std::size_t stamp = 0;
    auto largest = [&](std::size_t i) { return largest_mass(i); };
    // Slightly inside the bound, so that rounding in the capacity sums cannot break it.
    auto violation = [&](std::size_t i) {
      return std::max(0.0, std::abs(cap[i] - C) - largest(i) * (1 - 1e-12));
    };
    auto move = [&](Index k, Index from, Index to) {
      auto& mf = members[from];
      mf.erase(std::find(mf.begin(), mf.end(), k));
      members[to].push_back(k);
      owner[k] = to, cap[from] -= d.mass(k), cap[to] += d.mass(k);
    };
    // The site adjacency of the pixel grid; an empty site hangs off the site owning the dense
    // point nearest to it.
    auto rebuild_adjacency = [&] {
      for (auto& a : adj) a.clear();
      for (const auto& [a, b] : neighbour_pairs()) adj[a].push_back(b), adj[b].push_back(a);
      for (std::size_t i = 0; i < n; ++i) {
        if (!members[i].empty()) continue;
        Index nearest = 0;
        double best = std::numeric_limits<double>::infinity();
        for (std::size_t k = 0; k < M; ++k)
          if (const double e = d2(Index(k), i); e < best) best = e, nearest = Index(k);
        const Index o = owner[nearest];
        adj[i].push_back(o), adj[o].push_back(Index(i));
      }
    };
    // A moved point makes its new site a neighbour of the sites around it.
    auto link = [&](Index k) {
      const int W = d.grid_width(), H = d.grid_height();
      const int i = int(k % Index(W)), j = int(k / Index(W));
      const Index to = owner[k];
      auto touch = [&](int x, int y) {
        if (d.toroidal()) x = (x + W) % W, y = (y + H) % H;
        if (x < 0 || y < 0 || x >= W || y >= H) return;
        const Index o = owner[std::size_t(y) * W + x];
        if (o != to) adj[o].push_back(to), adj[to].push_back(o);
      };
      touch(i - 1, j), touch(i + 1, j), touch(i, j - 1), touch(i, j + 1);
    };
    // Moves one point along each hop of `p` (surplus end first); tolerance < 0 passes exactly the
    // first point's mass on.
    auto push_along = [&](const std::vector<Index>& p, double tolerance) {
      moves.clear();
      const Index src = p.front();
      double top = 0;
      int tops = 0;
      for (Index k : members[src]) {
        if (d.mass(k) > top) top = d.mass(k), tops = 0;
        tops += d.mass(k) == top;
      }
      double target = 0;
      for (std::size_t h = 0; h + 1 < p.size(); ++h) {
        const Index from = p[h], to = p[h + 1];
        double best = std::numeric_limits<double>::infinity(), best_miss = best;
        Index best_k = Index(-1);
        for (Index k : members[from]) {
          const double mk = d.mass(k);
          double miss = 0;
          if (h == 0) {
            if (tops == 1 && mk == top) continue;  // the source keeps its largest point
          } else if (tolerance < 0) {
            if (mk != target) continue;
          } else {
            miss = std::max(0.0, std::abs(mk - target) - tolerance * target);
          }
          const double cost = d.energy_weight(k) * (d2(k, to) - d2(k, from));
          if (miss < best_miss || (miss == best_miss && cost < best))
            best_miss = miss, best = cost, best_k = k;
        }
        // The source has two points or more, later hops the one that just came in.
        move(best_k, from, to);
        moves.emplace_back(best_k, from, to);
        if (h == 0) target = d.mass(best_k);
        if (tolerance >= 0) target = d.mass(best_k);
      }
    };
    auto undo = [&] {
      for (auto it = moves.rbegin(); it != moves.rend(); ++it) {
        const auto [k, from, to] = *it;
        move(k, to, from);
      }
      moves.clear();
    };
    const std::size_t max_paths = 16 * M + 1024;
    std::size_t paths = 0;
    std::vector<Index> bad;
    for (;;) {
      bad.clear();
      for (std::size_t i = 0; i < n; ++i)
        if (violation(i) > 0) bad.push_back(Index(i));
      if (bad.empty()) break;
      std::stable_sort(bad.begin(), bad.end(), [&](Index x, Index y) {
        return std::abs(cap[x] - C) > std::abs(cap[y] - C);
      });
      rebuild_adjacency();
      std::size_t fixed = 0;
      for (Index s0 : bad) {
        while (violation(s0) > 0) {
          if (++paths > max_paths)
            throw InputError(fmt::format(
                "CCVT: the capacities could not be balanced to one dense point after {} paths",
                max_paths));
          const bool surplus = cap[s0] > C;
          // Breadth-first over the sites, ends in visiting order: the nearest first.
          ++stamp;
          queue.assign(1, s0);
          seen[s0] = stamp;
          bool done = false;
          for (std::size_t h = 0; h < queue.size() && !done; ++h)
            for (Index nb : adj[queue[h]]) {
              if (seen[nb] == stamp) continue;
              seen[nb] = stamp, parent[nb] = queue[h];
              queue.push_back(nb);
              const double dev = cap[nb] - C;
              if (surplus ? !(dev < 0) : !(dev > 0)) continue;
              path.assign(1, nb);
              while (path.back() != s0) path.push_back(parent[path.back()]);
              if (surplus) std::reverse(path.begin(), path.end());  // points flow along it
              if (members[path.front()].size() < 2) continue;       // never empty a site
              double psi = 0, phi = 0;
              for (Index v : path) psi += violation(v), phi += std::abs(cap[v] - C);
              for (double tol : {0.25, -1.0}) {
                push_along(path, tol);
                double psi2 = 0, phi2 = 0;
                for (Index v : path) psi2 += violation(v), phi2 += std::abs(cap[v] - C);
                if (psi2 <= psi && (psi2 < psi || phi2 < phi)) {
                  done = true;
                  break;
                }
                undo();
              }
              if (!done) continue;
              for (const auto& mv : moves) link(std::get<0>(mv));
              break;
            }
          if (!done) break;  // stuck for now: maybe after the other sites have moved
          ++fixed;
        }
      }
      if (!fixed)
        throw InputError(
            "CCVT: no capacity-constrained assignment within one dense point of the target was "
            "found (the dense point masses are too uneven for this many sites)");
    }
    recount();
  }

  // Swaps between neighbouring sites while the energy drops (Balzer et al. 2009, Algorithm 1, in
  // its sorted form): for a pair (i, j) the points of both cells are ordered by the energy saved
  // per unit of capacity by sitting in i rather than j, ρ(x)·(d²(x, sᵢ) − d²(x, sⱼ)) (ρ = 1/r² is
  // energy weight / capacity weight), and the best split of that order into a prefix for i and a
  // suffix for j replaces the current one if it lowers Eq. 5. A split is admissible when both
  // capacities stay within half a dense point (the cell's largest) of C or get no farther off (and
  // never beyond one dense point, which repair() guarantees at the start).
  // With equal masses this is exactly Balzer's "swap while H_i + H_j > 0", all swaps of the pair
  // at once. O(points of the pair · log) per pair.
  void swap_phase(int max_passes) {
    const std::size_t n = sites.size();
    std::vector<char> changed(n, 1), changed_next(n, 0);
    struct Item {
      double key, de, mass;
      Index k;
    };
    std::vector<Item> u;
    std::vector<double> suffix_max;
    for (int pass = 0; pass < max_passes; ++pass) {
      std::size_t pass_swaps = 0;
      std::fill(changed_next.begin(), changed_next.end(), 0);
      for (const auto& [i, j] : neighbour_pairs()) {
        if (!changed[i] && !changed[j]) continue;
        u.clear();
        double e_cur = 0;  // Σ over i's points of ew·(d²ᵢ − d²ⱼ): the current split
        double largest[2] = {0, 0};
        for (int side = 0; side < 2; ++side)
          for (Index k : members[side ? j : i]) {
            const double de = d.energy_weight(k) * (d2(k, i) - d2(k, j));
            if (!side) e_cur += de;
            largest[side] = std::max(largest[side], d.mass(k));
            u.push_back({de / d.mass(k), de, d.mass(k), k});
          }
        std::sort(u.begin(), u.end(), [](const Item& x, const Item& y) {
          return x.key < y.key || (x.key == y.key && x.k < y.k);
        });
        const std::size_t m = u.size();
        suffix_max.assign(m + 1, 0.0);
        for (std::size_t t = m; t-- > 0;) suffix_max[t] = std::max(suffix_max[t + 1], u[t].mass);
        const double T = cap[i] + cap[j], di = std::abs(cap[i] - C), dj = std::abs(cap[j] - C);
        // A cell within half its largest point stays so; one that is not gets no farther off, and
        // one within its largest point (all of them, after repair()) stays within its new largest.
        const double oi = di > 0.5 * largest[0] ? di : 0, oj = dj > 0.5 * largest[1] ? dj : 0;
        auto bound = [](double o, double dev, double old_largest, double new_largest) {
          return std::max(0.5 * new_largest, dev > old_largest ? o : std::min(o, new_largest));
        };
        double ci = 0, e = 0, prefix_max = 0, best_e = e_cur;
        std::size_t best_t = 0;
        for (std::size_t t = 1; t < m; ++t) {  // i gets u[0, t), j gets u[t, m): neither empty
          ci += u[t - 1].mass, e += u[t - 1].de, prefix_max = std::max(prefix_max, u[t - 1].mass);
          if (!(e < best_e)) continue;
          if (std::abs(ci - C) > bound(oi, di, largest[0], prefix_max) ||
              std::abs(T - ci - C) > bound(oj, dj, largest[1], suffix_max[t]))
            continue;
          best_e = e, best_t = t;
        }
        // Only a strict drop beyond rounding counts (the sums are over different orders).
        if (!best_t || !(best_e < e_cur - 1e-12 * std::abs(e_cur) - 1e-300)) continue;
        members[i].clear(), members[j].clear();
        double new_ci = 0;
        for (std::size_t t = 0; t < m; ++t) {
          const Index k = u[t].k, to = t < best_t ? i : j;
          if (owner[k] != to) ++pass_swaps;
          owner[k] = to;
          members[to].push_back(k);
          if (t < best_t) new_ci += u[t].mass;
        }
        cap[i] = new_ci, cap[j] = T - new_ci;
        changed_next[i] = changed_next[j] = 1;
      }
      swaps += pass_swaps;
      changed.swap(changed_next);
      if (!pass_swaps) break;
    }
  }
};

void validate_sites(const DiscreteDomain& d, const SampleSet& s, const RelaxationOptions& o) {
  if (s.position_dim != 2)
    throw InputError(fmt::format("relaxation needs 2-D positions, got {}-D", s.position_dim));
  if (s.empty()) throw InputError("relaxation needs at least one site");
  if (s.size() > d.size())
    throw InputError(
        fmt::format("{} sites but only {} dense points: use fewer sites or a finer domain",
                    s.size(), d.size()));
  if (s.size() >= std::numeric_limits<Index>::max() ||
      d.size() >= std::numeric_limits<Index>::max())
    throw InputError("too many sites or dense points for 32-bit indices");
  if (o.iterations < 1)
    throw InputError(fmt::format("iterations must be >= 1, got {}", o.iterations));
  if (o.max_swap_passes < 1 || o.backtracks < 0 || o.power_iterations < 0)
    throw InputError("max_swap_passes must be >= 1, backtracks and power_iterations >= 0");
  if (!(o.min_separation >= 0 && o.min_separation < 1))
    throw InputError(fmt::format("min_separation must be in [0, 1), got {}", o.min_separation));
  if (!(o.over_relaxation >= 1 && o.over_relaxation < 2))
    throw InputError(fmt::format("over_relaxation must be in [1, 2), got {}", o.over_relaxation));
  const double eps = 1e-9 * std::max(d.width(), d.height());
  for (std::size_t i = 0; i < s.size(); ++i) {
    const double x = s.positions[2 * i], y = s.positions[2 * i + 1];
    if (!std::isfinite(x) || !std::isfinite(y))
      throw InputError(fmt::format("site {} has a non-finite position", i));
    if (x < -eps || y < -eps || x > d.width() + eps || y > d.height() + eps)
      throw InputError(fmt::format(
          "site {} at ({}, {}) lies outside the domain [0, {}] × [0, {}]: were the points made "
          "for another domain?",
          i, x, y, d.width(), d.height()));
  }
}

}  // namespace

std::vector<Index> voronoi_assign(const DiscreteDomain& d, const SampleSet& sites,
                                  std::span<const Index> hint, double* energy) {
  return assign(d, sites, {}, hint, energy);
}

double bilateral_energy(const DiscreteDomain& d, const SampleSet& sites,
                        std::span<const Index> owner) {
  if (owner.size() != d.size())
    throw InputError("bilateral_energy: one owner per dense point expected");
  const std::size_t M = d.size(), blocks = (M + kBlock - 1) / kBlock;
  std::vector<double> partial(blocks, 0);
  tbb::parallel_for(std::size_t(0), blocks, [&](std::size_t b) {
    double e = 0;
    for (std::size_t k = b * kBlock; k < std::min(M, (b + 1) * kBlock); ++k)
      e += d.energy_weight(k) *
           d.distance2(k, &sites.positions[2 * owner[k]], site_feature(sites, owner[k]));
    partial[b] = e;  // Eq. 5
  });
  return std::accumulate(partial.begin(), partial.end(), 0.0);
}

bool jacobian_centroid(const DiscreteDomain& d, const SampleSet& sites,
                       std::span<const Index> owner, std::size_t site, double* m) {
  const double* s = &sites.positions[2 * site];
  double a = 0, b = 0, c = 0, bx = 0, by = 0;
  for (std::size_t k = 0; k < owner.size(); ++k) {
    if (owner[k] != site) continue;
    const double w = d.energy_weight(k);
    const double* J = d.jtj(k);
    const double ux = s[0] + d.delta_x(d.position(k)[0], s[0]);
    const double uy = s[1] + d.delta_y(d.position(k)[1], s[1]);
    a += w * J[0], b += w * J[1], c += w * J[2];
    bx += w * (J[0] * ux + J[1] * uy);
    by += w * (J[1] * ux + J[2] * uy);
  }
  const double det = a * c - b * b;
  if (!(det > 0)) return false;
  m[0] = (c * bx - b * by) / det;  // Eq. 8
  m[1] = (a * by - b * bx) / det;
  return true;
}

RelaxationResult relax(const DiscreteDomain& d, const SampleSet& initial,
                       const RelaxationOptions& o) {
  validate_sites(d, initial, o);
  const auto t0 = std::chrono::steady_clock::now();
  RelaxationResult r;
  r.threads = tbb::this_task_arena::max_concurrency();
  SampleSet& s = r.samples;
  s = SampleSet(2, d.feature_dim());
  s.positions = initial.positions;
  s.features.resize(initial.size() * d.feature_dim());
  for (std::size_t i = 0; i < initial.size(); ++i) {
    d.project(&s.positions[2 * i]);
    d.feature_at(&s.positions[2 * i],
                 site_feature(s, i) ? &s.features[i * d.feature_dim()] : nullptr);
  }
  std::vector<Index> owner = voronoi_assign(d, s, {}, &r.energy_before);
  const double sep = o.min_separation * hexagonal_spacing(d.total_mass(), double(s.size()));
  if (o.method == RelaxationMethod::Lloyd) {
    r.energy_history.push_back(r.energy_before);
    for (int it = 0; it < o.iterations; ++it) {
      // The sub-pixel step first; should it raise E (Eq. 5 of the hard Voronoi cells), the
      // safeguarded hard step instead, which cannot.
      const SampleSet before = s;
      const Spill spill = make_spill(d, s, owner);
      centroid_step(d, s, make_cells(owner, s.size()), o.backtracks, o.over_relaxation, sep,
                    &spill);
      double e = 0;
      std::vector<Index> next = voronoi_assign(d, s, owner, &e);
      if (e > r.energy_history.back()) {
        s = before;
        centroid_step(d, s, make_cells(owner, s.size()), o.backtracks, o.over_relaxation, sep);
        next = voronoi_assign(d, s, owner, &e);
      }
      owner = std::move(next);
      r.energy_history.push_back(e);
      ++r.iterations;
      report(o.progress, double(it + 1) / o.iterations);
    }
    r.energy_after = r.energy_history.back();
  } else {
    std::vector<Index> cc;
    Ccvt ccvt{d, s, cc};
    ccvt.initialise(owner, o.power_iterations);
    r.energy_history.push_back(bilateral_energy(d, s, cc));
    for (int it = 0; it < o.iterations; ++it) {
      ccvt.swap_phase(o.max_swap_passes);
      centroid_step(d, s, make_cells(cc, s.size()), o.backtracks, 1.0, sep);
      r.energy_history.push_back(bilateral_energy(d, s, cc));
      ++r.iterations;
      report(o.progress, double(it + 1) / o.iterations);
    }
    voronoi_assign(d, s, owner, &r.energy_after);
    r.swaps = ccvt.swaps;
    r.capacity = ccvt.C;
    r.capacities = std::move(ccvt.cap);
    owner = std::move(cc);
  }
  r.owner = std::move(owner);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace bbn
