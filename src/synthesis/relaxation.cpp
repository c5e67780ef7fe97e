#include "bbn/synthesis/relaxation.hpp"
#include "bbn/core/row_major_cloud.hpp"

#include <fmt/format.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>
#include <Eigen/Core>
#include <Eigen/QR>
#include <nanoflann.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <optional>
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

// A result set that collects the sites (rows < n: current position, ≥ n: the position before the
// step) within √r2 of the query.
struct WithinRadius {
  double r2;
  std::vector<Index>* out;
  std::size_t size() const { return out->size(); }
  bool full() const { return true; }
  double worstDist() const { return r2; }
  bool addPoint(double dist, Index j) {
    if (dist < r2) out->push_back(j);
    return true;
  }
};

// The separation safeguard: a pair of sites may end closer than `sep` (lifted) only if it is no
// closer than before the step. The moves (positions and features back to `old_p`, `old_v`) of the
// sites in a pair that breaks this are undone, until none does. Each round undoes at least one
// move, and with all moves undone nothing breaks it, so this ends; and undoing a move keeps the
// energy guarantee. One k-d tree holds every site at both its new and its old position, so the
// rounds need no rebuild: the first checks every moved site, the later ones only the pairs of a
// site undone in the round before (the only pairs that can have changed).
void keep_separation(const DiscreteDomain& d, SampleSet& s, const std::vector<double>& old_p,
                     const std::vector<double>& old_v, double sep) {
  if (!(sep > 0)) return;
  const std::size_t n = s.size();
  const int D = lifted_dim(d), nv = s.feature_dim;
  std::vector<char> moved(n);
  for (std::size_t i = 0; i < n; ++i)
    moved[i] = s.positions[2 * i] != old_p[2 * i] || s.positions[2 * i + 1] != old_p[2 * i + 1];
  const double ip = d.metric().inv_sigma_p();
  const double LW = d.toroidal() ? d.width() * ip : 0, LH = d.toroidal() ? d.height() * ip : 0;
  std::vector<double> q(2 * n * D);  // rows 0..n−1 new, n..2n−1 old
  for (std::size_t i = 0; i < n; ++i) {
    lift_point(d, &s.positions[2 * i], site_feature(s, i), &q[i * D]);
    lift_point(d, &old_p[2 * i], old_v.data() + i * nv, &q[(n + i) * D]);
  }
  SiteCloud cloud{q.data(), 2 * n, D};
  SiteTree tree(D, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(16));
  tree.buildIndex();
  auto cur = [&](std::size_t i) { return &q[(moved[i] ? i : n + i) * D]; };
  auto old = [&](std::size_t i) { return &q[(n + i) * D]; };
  const double r2 = sep * sep;
  // Sites whose pair with site i (at its current position) breaks the rule; `self`: i itself
  // if any does, else the moved partners.
  auto check = [&](std::size_t i, bool self, std::vector<Index>& found, std::vector<Index>& hits) {
    std::vector<double> x(D);
    const nanoflann::SearchParams params;
    const int images = d.toroidal() ? 1 : 0;
    found.clear();
    for (int oy = -images; oy <= images; ++oy)
      for (int ox = -images; ox <= images; ++ox) {
        std::copy(cur(i), cur(i) + D, x.begin());
        x[0] += ox * LW, x[1] += oy * LH;
        WithinRadius rs{r2, &found};
        tree.findNeighbors(rs, x.data(), params);
      }
    for (Index row : found) {
      const std::size_t j = row < n ? row : row - n;
      if (j == i || (row < n) != bool(moved[j]) || (!self && !moved[j])) continue;
      const double now = lifted_d2(cur(i), cur(j), D, LW, LH);
      if (now < r2 && now < lifted_d2(old(i), old(j), D, LW, LH)) {
        hits.push_back(self ? Index(i) : Index(j));
        if (self) return;
      }
    }
  };
  std::vector<Index> frontier;
  for (std::size_t i = 0; i < n; ++i)
    if (moved[i]) frontier.push_back(Index(i));
  bool first = true;
  while (!frontier.empty()) {
    const std::size_t blocks = (frontier.size() + 255) / 256;
    std::vector<std::vector<Index>> hits(blocks);
    tbb::parallel_for(std::size_t(0), blocks, [&](std::size_t b) {
      std::vector<Index> found;
      for (std::size_t t = b * 256; t < std::min(frontier.size(), (b + 1) * 256); ++t)
        check(frontier[t], first, found, hits[b]);
    });
    std::vector<Index> undo;
    for (const auto& h : hits) undo.insert(undo.end(), h.begin(), h.end());
    std::sort(undo.begin(), undo.end());
    undo.erase(std::unique(undo.begin(), undo.end()), undo.end());
    for (Index i : undo) {
      moved[i] = 0;
      s.positions[2 * i] = old_p[2 * i], s.positions[2 * i + 1] = old_p[2 * i + 1];
      std::copy(old_v.data() + i * nv, old_v.data() + (i + 1) * nv, s.features.data() + i * nv);
    }
    frontier = std::move(undo);
    first = false;
  }
}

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

// Convex polygon clipped by the half-plane f0 + g·u ≤ 0 (Sutherland–Hodgman).
int clip(const double* px, const double* py, int n, double f0, double gx, double gy, double* qx,
         double* qy) {
  int m = 0;
  for (int a = 0; a < n; ++a) {
    const int b = a + 1 == n ? 0 : a + 1;
    const double fa = f0 + gx * px[a] + gy * py[a], fb = f0 + gx * px[b] + gy * py[b];
    if (fa <= 0) qx[m] = px[a], qy[m] = py[a], ++m;
    if ((fa < 0 && fb > 0) || (fa > 0 && fb < 0)) {
      const double t = fa / (fa - fb);
      qx[m] = px[a] + t * (px[b] - px[a]), qy[m] = py[a] + t * (py[b] - py[a]), ++m;
    }
  }
  return m;
}

Pieces make_pieces(const DiscreteDomain& d, const SampleSet& sites, std::span<const Index> owner) {
  const std::size_t n = sites.size(), M = d.size();
  const int nv = sites.feature_dim;
  const double ip2 = d.metric().inv_sigma_p() * d.metric().inv_sigma_p();
  const double iv2 =
      d.metric().spatial_only() ? 0.0 : d.metric().inv_sigma_v() * d.metric().inv_sigma_v();
  constexpr int kMaxSites = 8, kMaxVerts = 4 + kMaxSites + 2;
  Pieces P;
  P.cut.assign(M, 0);
  const std::size_t blocks = (M + kBlock - 1) / kBlock;
  std::vector<std::vector<Piece>> found(blocks);
  tbb::parallel_for(std::size_t(0), blocks, [&](std::size_t blk) {
    Index S[kMaxSites];
    double f0[kMaxSites], gx[kMaxSites], gy[kMaxSites];
    double ax[kMaxVerts], ay[kMaxVerts], bx[kMaxVerts], by[kMaxVerts];
    auto& out = found[blk];
    for (std::size_t k = blk * kBlock; k < std::min(M, (blk + 1) * kBlock); ++k) {
      int m = 0;
      S[m++] = owner[k];
      for (Index q : d.neighbours(k)) {
        const Index j = owner[q];
        if (m < kMaxSites && std::find(S, S + m, j) == S + m) S[m++] = j;
      }
      if (m == 1) continue;
      P.cut[k] = 1;
      // D_s(u) = d²(x_k, s) + g_s·u (+ a part common to all sites), u the offset from x_k.
      const double* x = d.position(k);
      const double* G = d.gradient(k);
      const double* v = d.feature(k);
      for (int t = 0; t < m; ++t) {
        const double* s = &sites.positions[2 * S[t]];
        const double* sv = site_feature(sites, S[t]);
        f0[t] = d.distance2(k, s, sv);
        gx[t] = 2 * ip2 * d.delta_x(x[0], s[0]), gy[t] = 2 * ip2 * d.delta_y(x[1], s[1]);
        for (int c = 0; c < nv && iv2 > 0; ++c) {
          const double dv = v[c] - sv[c];
          gx[t] += 2 * iv2 * dv * G[2 * c], gy[t] += 2 * iv2 * dv * G[2 * c + 1];
        }
      }
      const std::size_t pieces_before = out.size();
      const double hx = 0.5 * d.extent(k)[0], hy = 0.5 * d.extent(k)[1];
      const double area = 4 * hx * hy;
      for (int t = 0; t < m; ++t) {
        int nvtx = 4;
        ax[0] = -hx, ay[0] = -hy, ax[1] = hx, ay[1] = -hy;
        ax[2] = hx, ay[2] = hy, ax[3] = -hx, ay[3] = hy;
        double *px = ax, *py = ay, *qx = bx, *qy = by;
        for (int o = 0; o < m && nvtx > 0; ++o) {
          if (o == t) continue;
          nvtx = clip(px, py, nvtx, f0[t] - f0[o], gx[t] - gx[o], gy[t] - gy[o], qx, qy);
          std::swap(px, qx), std::swap(py, qy);
        }
        if (nvtx < 3) continue;
        // Area, first and second moments of the polygon (the shoelace sums, all × 2).
        double A = 0, cx = 0, cy = 0, sxx = 0;
        for (int a = 0; a < nvtx; ++a) {
          const int b = a + 1 == nvtx ? 0 : a + 1;
          const double cr = px[a] * py[b] - px[b] * py[a];
          A += cr, cx += (px[a] + px[b]) * cr, cy += (py[a] + py[b]) * cr;
          sxx += cr * (px[a] * px[a] + px[a] * px[b] + px[b] * px[b] + py[a] * py[a] +
                       py[a] * py[b] + py[b] * py[b]);
        }
        if (!(A > 0)) continue;
        const double mx = cx / (3 * A), my = cy / (3 * A);
        // ∫|u|² dA / area = sxx / (6 A); minus |c|² about the centroid (never below 0 in floats).
        const double m2 = std::max(0.0, sxx / (6 * A) - mx * mx - my * my);
        out.push_back({Index(k), S[t], float(0.5 * A / area), float(mx), float(my), float(m2)});
      }
      if (out.size() == pieces_before) P.cut[k] = 0;  // degenerate cut: the point stays whole
    }
  });
  P.start.assign(n + 1, 0);
  for (const auto& b : found)
    for (const Piece& p : b) ++P.start[p.site + 1];
  for (std::size_t i = 0; i < n; ++i) P.start[i + 1] += P.start[i];
  P.list.resize(P.start[n]);
  std::vector<std::size_t> fill(P.start.begin(), P.start.end() - 1);
  for (const auto& b : found)
    for (const Piece& p : b) P.list[fill[p.site]++] = p;
  return P;
}

// Eq. 8 for site i over its hard cell `pts` and, if given, the pieces of cut points (whose hard
// membership is then ignored). False for an empty or degenerate cell.
bool cell_centroid(const DiscreteDomain& d, const double* s, std::span<const Index> pts,
                   const Pieces* pieces, std::size_t i, double* m) {
  double a = 0, b = 0, c = 0, bx = 0, by = 0;
  auto add = [&](Index k, double w, double ox, double oy) {
    const double* J = d.jtj(k);
    const double* x = d.position(k);
    const double ux = s[0] + d.delta_x(x[0], s[0]) + ox;
    const double uy = s[1] + d.delta_y(x[1], s[1]) + oy;
    a += w * J[0], b += w * J[1], c += w * J[2];
    bx += w * (J[0] * ux + J[1] * uy);
    by += w * (J[1] * ux + J[2] * uy);
  };
  for (Index k : pts)
    if (!pieces || !pieces->cut[k]) add(k, d.energy_weight(k), 0, 0);
  if (pieces)
    for (const Piece& p : pieces->of(i))
      add(p.point, d.energy_weight(p.point) * p.frac, p.dx, p.dy);
  const double det = a * c - b * b;
  if (!(det > 0)) return false;
  m[0] = (c * bx - b * by) / det;  // (Σ JᵀJ μ)⁻¹ Σ JᵀJ μ x  (Eq. 8)
  m[1] = (a * by - b * bx) / det;
  return true;
}

// The Lloyd map on the sub-pixel cells as a displacement per site (m − s, unwrapped; 0 for an
// empty cell).
std::vector<double> lloyd_displacement(const DiscreteDomain& d, const SampleSet& sites,
                                       const Cells& cells, const Pieces& pieces) {
  std::vector<double> f(2 * sites.size(), 0.0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, sites.size(), 64), [&](const auto& r) {
    for (std::size_t i = r.begin(); i != r.end(); ++i) {
      const double* s = &sites.positions[2 * i];
      double m[2];
      if (cell_centroid(d, s, cells.of(i), &pieces, i, m))
        f[2 * i] = m[0] - s[0], f[2 * i + 1] = m[1] - s[1];
    }
  });
  return f;
}

// Moves every site to s + u (projected, feature re-read), then the separation safeguard.
void move_sites(const DiscreteDomain& d, SampleSet& sites, std::span<const double> u, double sep) {
  const int nv = sites.feature_dim;
  const std::vector<double> old_p = sites.positions, old_v = sites.features;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, sites.size(), 256), [&](const auto& r) {
    for (std::size_t i = r.begin(); i != r.end(); ++i) {
      double* s = &sites.positions[2 * i];
      s[0] += u[2 * i], s[1] += u[2 * i + 1];
      d.project(s);
      if (nv) d.feature_at(s, &sites.features[i * nv]);
    }
  });
  keep_separation(d, sites, old_p, old_v, sep);
}

// The hard-cell centroid step: ω first (if over-relaxing), then 1, 1/2, … (`backtracks`
// halvings), the first that does not raise the exact cell energy; then the separation safeguard.
void centroid_step(const DiscreteDomain& d, SampleSet& sites, const Cells& cells, int backtracks,
                   double omega, double sep) {
  const int nv = sites.feature_dim;
  const std::vector<double> old_p = sites.positions, old_v = sites.features;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, sites.size(), 64), [&](const auto& r) {
    std::vector<double> v(nv);
    for (std::size_t i = r.begin(); i != r.end(); ++i) {
      const std::span<const Index> pts = cells.of(i);
      if (pts.empty()) continue;
      double* s = &sites.positions[2 * i];
      double* sv = nv ? &sites.features[i * nv] : nullptr;
      double m[2];
      if (!cell_centroid(d, s, pts, nullptr, i, m)) continue;
      const double e_old = cell_energy(d, pts, s, sv);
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

// ---- Lloyd with σv = ∞: L-BFGS on the CVT energy ----------------------------------------------

// With σv = ∞ the sub-pixel cells are the exact Voronoi polygons of the (piecewise constant)
// density, and the CVT energy E = Σᵢ ∫_{Vᵢ} ρ |x − sᵢ|²/σp² is C¹ (C² almost everywhere) in the
// sites, with ∂E/∂sᵢ = 2 mᵢ (sᵢ − cᵢ), mᵢ and cᵢ the mass and centroid of the cell (Liu et al.
// 2009, "On centroidal Voronoi tessellation — energy smoothness and fast computation": the terms
// from the moving boundaries cancel). Each dense point stands for its uniform rectangle: a whole
// one contributes w (|x − s|² + (hx² + hy²)/3), a piece of a cut one w·frac (|c − s|² + m2) (its
// polygon's area, centroid and second central moment), so E and its gradient are both exact for
// the same polygons, which a line search needs (the hard pixel energy of Eq. 5 is a step function
// of the sites at the pixel scale and rejects good steps spuriously). Returns E; fills the
// gradient g (unwrapped, 2 per site) and the cell masses m (times 1/σp², so that 2 m is the
// diagonal of the Hessian away from the boundary terms, and −g / 2m is the Lloyd step).
double cvt_energy(const DiscreteDomain& d, const SampleSet& sites, const Cells& cells,
                  const Pieces& pieces, std::vector<double>& g, std::vector<double>& m) {
  const std::size_t n = sites.size();
  const double ip2 = d.metric().inv_sigma_p() * d.metric().inv_sigma_p();
  g.assign(2 * n, 0.0), m.assign(n, 0.0);
  std::vector<double> e(n, 0.0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 64), [&](const auto& r) {
    for (std::size_t i = r.begin(); i != r.end(); ++i) {
      const double* s = &sites.positions[2 * i];
      double a = 0, bx = 0, by = 0, en = 0;
      auto add = [&](Index k, double w, double ox, double oy, double m2) {
        const double* x = d.position(k);
        const double ex = d.delta_x(x[0], s[0]) + ox, ey = d.delta_y(x[1], s[1]) + oy;
        a += w, bx += w * ex, by += w * ey, en += w * (ex * ex + ey * ey + m2);
      };
      for (Index k : cells.of(i))
        if (!pieces.cut[k]) {
          const double* h = d.extent(k);  // full side lengths: (h/2)²/3 per axis
          add(k, d.energy_weight(k), 0, 0, (h[0] * h[0] + h[1] * h[1]) / 12);
        }
      for (const Piece& p : pieces.of(i))
        add(p.point, d.energy_weight(p.point) * p.frac, p.dx, p.dy, p.m2);
      g[2 * i] = -2 * ip2 * bx, g[2 * i + 1] = -2 * ip2 * by;
      m[i] = ip2 * a, e[i] = ip2 * en;
    }
  });
  return std::accumulate(e.begin(), e.end(), 0.0);  // in site order: deterministic
}

double dot(std::span<const double> a, std::span<const double> b) {
  double s = 0;
  for (std::size_t t = 0; t < a.size(); ++t) s += a[t] * b[t];
  return s;
}

// The pairs (a < b) of sites owning neighbouring dense points (wrapped on the torus), sorted, each
// once: bucketed by the smaller site (counting sort), then each small bucket sorted — O(M), no
// global sort.
std::vector<std::pair<Index, Index>> neighbour_pairs(const DiscreteDomain& d,
                                                     std::span<const Index> owner, std::size_t n) {
  auto for_each_grid_edge = [&](auto&& f) {
    for (std::size_t k = 0; k < d.size(); ++k)
      for (Index q : d.neighbours(k))
        if (q > k) f(k, std::size_t(q));
  };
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

// ---- Relocation rounds (σv = ∞ Lloyd) --------------------------------------------------------

// Lloyd, run from any disordered start on a uniform domain, falls into a local minimum made of
// hexagonal grains with ~6 % of the sites at dislocations (5- and 7-sided cells); ρ is set by the
// closest pair at one of them (two 5-sided neighbours, 0.78–0.83 d_max) and no descent method gets
// out: perturbed and re-relaxed, the pair comes back (docs/EXPERIMENTS.md, "Relaxation"). A
// relocation round is a basin hop for the same energy: one site of every pair closer than
// `below` (lifted units) is moved to the deepest hole of the tessellation — the dense point
// farthest from its site — the move of farthest-point optimisation (Schlömer, Heck and Deussen
// 2011, HPG). The sites moved, the pairs and the holes are kept two Voronoi rings apart, so that
// the moves do not interact. Returns the moves (site, new position), closest pairs first;
// deterministic (ties by index).
struct Relocation {
  Index site;
  double x, y;
};
std::vector<Relocation> plan_relocations(const DiscreteDomain& d, const SampleSet& s,
                                         std::span<const Index> owner, std::span<const double> mass,
                                         double below) {
  const std::size_t n = s.size();
  const double ip2 = d.metric().inv_sigma_p() * d.metric().inv_sigma_p();
  auto d2 = [&](const double* a, const double* b) {
    const double dx = d.delta_x(a[0], b[0]), dy = d.delta_y(a[1], b[1]);
    return ip2 * (dx * dx + dy * dy);
  };
  const double* P = s.positions.data();
  // The Voronoi adjacency (the nearest neighbour of a site is always one of its neighbours).
  const std::vector<std::pair<Index, Index>> edges = neighbour_pairs(d, owner, n);
  std::vector<std::size_t> first(n + 1, 0);
  for (const auto& [a, b] : edges) ++first[a + 1], ++first[b + 1];
  for (std::size_t i = 0; i < n; ++i) first[i + 1] += first[i];
  std::vector<Index> adj(first[n]);
  std::vector<std::size_t> fill(first.begin(), first.end() - 1);
  for (const auto& [a, b] : edges) adj[fill[a]++] = b, adj[fill[b]++] = a;

  std::vector<std::tuple<double, Index, Index>> close;
  for (const auto& [a, b] : edges)
    if (const double q = d2(P + 2 * a, P + 2 * b); q < below * below) close.emplace_back(q, a, b);
  if (close.empty()) return {};
  std::sort(close.begin(), close.end());
  // The deepest dense point of every cell, cells deepest first. On a bounded domain a site sits
  // about half a spacing inside the border, so a point's depth is at most twice its distance to
  // the border (else the corners of the border cells, far from their sites, would be the deepest
  // holes, and a site put there crowds its neighbours).
  auto border2 = [&](const double* x) {
    if (d.toroidal()) return std::numeric_limits<double>::infinity();
    const double b = std::min({x[0], d.width() - x[0], x[1], d.height() - x[1]});
    return 4 * ip2 * b * b;
  };
  std::vector<double> depth(n, -1);
  std::vector<std::size_t> deepest(n, 0);
  for (std::size_t k = 0; k < owner.size(); ++k)
    if (const double q = std::min(d2(d.position(k), P + 2 * owner[k]), border2(d.position(k)));
        q > depth[owner[k]])
      depth[owner[k]] = q, deepest[owner[k]] = k;
  std::vector<Index> holes(n);
  std::iota(holes.begin(), holes.end(), Index(0));
  std::sort(holes.begin(), holes.end(),
            [&](Index a, Index b) { return depth[a] != depth[b] ? depth[a] > depth[b] : a < b; });
  std::vector<char> locked(n, 0);
  auto lock_two_rings = [&](Index i) {
    locked[i] = 1;
    for (std::size_t t = first[i]; t < first[i + 1]; ++t) {
      locked[adj[t]] = 1;
      for (std::size_t u = first[adj[t]]; u < first[adj[t] + 1]; ++u) locked[adj[u]] = 1;
    }
  };
  std::vector<Relocation> plan;
  std::size_t h = 0;
  for (const auto& [q, a, b] : close) {
    if (locked[a] || locked[b]) continue;
    lock_two_rings(a), lock_two_rings(b);
    while (h < n && locked[holes[h]]) ++h;
    if (h == n) break;
    const Index hole = holes[h];
    const Index mover = mass[a] <= mass[b] ? a : b;  // the more crowded of the two
    plan.push_back({mover, d.position(deepest[hole])[0], d.position(deepest[hole])[1]});
    lock_two_rings(hole);
  }
  return plan;
}

// Lloyd for σv = ∞: L-BFGS (Liu et al. 2009) on the smooth CVT energy above, preconditioned by
// the Lloyd step (H₀ = diag(1/2mᵢ): with an empty memory the step is exactly Lloyd's, so the
// first iteration moves every site to its centroid), with a backtracking Armijo line search on
// the same energy. Every Voronoi evaluation counts as an iteration, rejected trial points
// included (their entry in the history repeats the energy kept), so `iterations` stays
// comparable with plain Lloyd, which makes one evaluation per iteration. A direction that is not
// one of descent (it cannot be with positive curvature pairs, but the energy is only C¹ where
// cells appear or vanish) falls back to the Lloyd step and clears the memory.
void lbfgs_lloyd(const DiscreteDomain& d, SampleSet& s, std::vector<Index>& owner,
                 const RelaxationOptions& o, RelaxationResult& r) {
  const std::size_t n = s.size(), N = 2 * n, mem = std::size_t(o.lbfgs_memory);
  constexpr double c1 = 1e-4;  // Armijo's sufficient decrease
  std::vector<double> U = s.positions, g, m, gt, mt, p(N), q(N), alpha(mem);
  Cells cells = make_cells(owner, n);
  double E = cvt_energy(d, s, cells, make_pieces(d, s, owner), g, m);
  r.energy_history.push_back(E);
  std::vector<std::vector<double>> S, Y;  // the last `mem` steps and gradient changes
  std::vector<double> rho_inv;            // sᵀy of each pair
  double m_mean = 0;  // an empty cell (no mass, no gradient) is preconditioned as an average one
  auto H0 = [&](std::size_t t) { return 0.5 / (m[t / 2] > 0 ? m[t / 2] : m_mean); };
  SampleSet trial = s;
  // Relocation rounds (see plan_relocations) at 30, 40, …, 90 % of the evaluations, given at least
  // 50 (each round then has five or more to settle), with the pair threshold going linearly from
  // relocate_first to relocate_below (by default both 0.82; on the 1024² torus with 4,096 sites and
  // 100 evaluations these rounds beat the other schedules tried, docs/EXPERIMENTS.md; a wider
  // first threshold lowers E further for the same ρ). A round is judged at the next one, or
  // at the end: should E not have come below the energy before it, it is undone (the sites, cells
  // and gradient as they were).
  std::vector<int> rounds;
  if (o.relocate_below > 0 && !d.adaptive() && o.iterations >= 50)
    for (int j = 3; j <= 9; ++j) rounds.push_back(o.iterations * j / 10);
  const double d_max = hexagonal_spacing(d.total_mass(), double(n));
  struct Saved {
    SampleSet s;
    std::vector<Index> owner;
    std::vector<double> g, m;
    double E;
    std::size_t moved;
  };
  std::optional<Saved> saved;
  // After the sites jumped (a round, or one undone): L-BFGS starts afresh from them.
  auto restart = [&] { U = s.positions, trial = s, S.clear(), Y.clear(), rho_inv.clear(); };
  auto judge = [&] {
    if (saved && E > saved->E) {
      s = std::move(saved->s), owner = std::move(saved->owner), g = std::move(saved->g),
      m = std::move(saved->m), E = saved->E, r.relocations -= saved->moved;
      restart();
    }
    saved.reset();
  };
  std::size_t next_round = 0;
  while (r.iterations < o.iterations) {
    if (next_round < rounds.size() && r.iterations >= rounds[next_round]) {
      ++next_round;
      judge();
      const double f = rounds.size() > 1 ? double(next_round - 1) / double(rounds.size() - 1) : 1;
      const double below = (o.relocate_first + (o.relocate_below - o.relocate_first) * f) * d_max;
      const std::vector<Relocation> plan = plan_relocations(d, s, owner, m, below);
      if (!plan.empty()) {
        saved = Saved{s, owner, g, m, E, plan.size()};
        for (const Relocation& mv : plan) {
          double* x = &s.positions[2 * mv.site];
          x[0] = mv.x, x[1] = mv.y;
          if (s.feature_dim) d.feature_at(x, &s.features[mv.site * s.feature_dim]);
        }
        owner = voronoi_assign(d, s, owner);
        E = cvt_energy(d, s, make_cells(owner, n), make_pieces(d, s, owner), g, m);
        ++r.iterations;
        report(o.progress, double(r.iterations) / o.iterations);
        r.relocations += plan.size();
        r.relocation_iterations.push_back(r.iterations);
        r.energy_history.push_back(E);
        restart();
        continue;
      }
    }
    // The two-loop recursion: p = −H g.
    m_mean = std::accumulate(m.begin(), m.end(), 0.0) / double(n);
    q = g;
    for (std::size_t c = S.size(); c-- > 0;) {
      alpha[c] = dot(S[c], q) / rho_inv[c];
      for (std::size_t t = 0; t < N; ++t) q[t] -= alpha[c] * Y[c][t];
    }
    // H₀ = γ D, D the Lloyd preconditioner, γ = sᵀy / yᵀDy of the newest pair (the usual
    // scaling, Nocedal & Wright Eq. 7.20, in the metric of D).
    double gamma = 1;
    if (!S.empty()) {
      double yDy = 0;
      for (std::size_t t = 0; t < N; ++t) yDy += Y.back()[t] * H0(t) * Y.back()[t];
      if (yDy > 0) gamma = rho_inv.back() / yDy;
    }
    for (std::size_t t = 0; t < N; ++t) q[t] *= gamma * H0(t);
    for (std::size_t c = 0; c < S.size(); ++c) {
      const double beta = dot(Y[c], q) / rho_inv[c];
      for (std::size_t t = 0; t < N; ++t) q[t] += (alpha[c] - beta) * S[c][t];
    }
    for (std::size_t t = 0; t < N; ++t) p[t] = -q[t];
    double gp = dot(g, p);
    if (!(gp < 0)) {
      S.clear(), Y.clear(), rho_inv.clear();
      for (std::size_t t = 0; t < N; ++t) p[t] = -H0(t) * g[t];
      gp = dot(g, p);
      if (!(gp < 0)) break;  // a critical point: every site at its centroid
    }
    for (double step = 1;;) {
      for (std::size_t i = 0; i < n; ++i) {
        double* x = &trial.positions[2 * i];
        x[0] = U[2 * i] + step * p[2 * i], x[1] = U[2 * i + 1] + step * p[2 * i + 1];
        d.project(x);
        // σv = ∞ ignores the features, but the result carries them (a featured domain with the
        // spatial metric): re-read, as every other step does.
        if (trial.feature_dim) d.feature_at(x, &trial.features[i * trial.feature_dim]);
      }
      std::vector<Index> next = voronoi_assign(d, trial, owner);
      Cells next_cells = make_cells(next, n);
      const double Et = cvt_energy(d, trial, next_cells, make_pieces(d, trial, next), gt, mt);
      ++r.iterations;
      report(o.progress, double(r.iterations) / o.iterations);
      if (Et <= E + c1 * step * gp) {
        // Accepted. The step actually taken (projection may have clamped it), unwrapped.
        std::vector<double> sk(N), yk(N);
        for (std::size_t i = 0; i < n; ++i) {
          sk[2 * i] = d.delta_x(trial.positions[2 * i], s.positions[2 * i]);
          sk[2 * i + 1] = d.delta_y(trial.positions[2 * i + 1], s.positions[2 * i + 1]);
        }
        for (std::size_t t = 0; t < N; ++t) U[t] += sk[t], yk[t] = gt[t] - g[t];
        const double sy = dot(sk, yk);
        // Only pairs of positive curvature keep H positive definite (the energy is not convex).
        if (mem > 0 && sy > 1e-12 * std::sqrt(dot(sk, sk) * dot(yk, yk))) {
          S.push_back(std::move(sk)), Y.push_back(std::move(yk)), rho_inv.push_back(sy);
          if (S.size() > mem)
            S.erase(S.begin()), Y.erase(Y.begin()), rho_inv.erase(rho_inv.begin());
        }
        s = trial, owner = std::move(next), g.swap(gt), m.swap(mt), E = Et;
        r.energy_history.push_back(E);
        break;
      }
      r.energy_history.push_back(E);  // rejected: the sites stay
      if (r.iterations >= o.iterations) break;
      // The minimiser of the quadratic through E, E'(0) = gp and E(step), kept in
      // [step/10, step/2] (the safeguarded backtracking of Nocedal & Wright, Section 3.5).
      const double denom = 2 * (Et - E - gp * step);
      const double t_q = denom > 0 ? -gp * step * step / denom : 0.5 * step;
      step = std::clamp(t_q, 0.1 * step, 0.5 * step);
    }
  }
  judge();
  r.energy_after = bilateral_energy(d, s, owner);  // Eq. 5 of the final Voronoi cells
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

  std::vector<std::pair<Index, Index>> neighbour_pairs() const {
    return bbn::neighbour_pairs(d, owner, sites.size());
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

  // The heaviest dense point of site i's cell: the unit of the capacity bound.
  double largest_mass(std::size_t i) const {
    double m = 0;
    for (Index k : members[i]) m = std::max(m, d.mass(k));
    return m;
  }

  // Evens out what the power diagram left, to within half of each cell's largest dense point:
  // from a site off its target, a breadth-first search over the neighbouring sites (at most 256 of
  // them: an unbounded search that finds nothing visits every site) finds the nearest site off
  // the other way, and capacity moves along each hop of that path: the points cheapest per unit
  // of capacity whose masses add up closest to what came in (see below). A chain that does not
  // lower Σ (cap − C)² over its sites is undone, so the rounds terminate.
  void balance() {
    const std::size_t n = sites.size();
    std::vector<std::vector<Index>> adj(n);
    std::vector<Index> parent(n), queue, path, order(n);
    // A search that finds no site off the other way within this many sites gives up (a full
    // search would visit every site: quadratic); repair() finishes what is left.
    const std::size_t max_visits = 256;
    std::vector<std::size_t> seen(n, std::size_t(-1));
    std::vector<std::tuple<Index, Index, Index>> moves;  // (point, from, to)
    std::size_t stamp = 0;
    auto largest = [&](std::size_t i) { return largest_mass(i); };
    auto excess = [&](std::size_t i) { return std::abs(cap[i] - C) - 0.5 * largest(i); };
    std::vector<std::pair<double, Index>> pass;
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
        for (std::size_t h = 0; h < queue.size() && h < max_visits && end == Index(-1); ++h)
          for (Index nb : adj[queue[h]]) {
            if (seen[nb] == stamp) continue;
            seen[nb] = stamp, parent[nb] = queue[h];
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
        // Each hop passes on the points of its cell that are cheapest per unit of capacity
        // (the boundary towards the next site) whose masses add up closest to what came in (at
        // the source: its mean point mass). Passing on the point that came in instead would carry
        // a heavy wall point from cell to cell, ever farther from its site.
        double target = m0;
        for (std::size_t h = 0; h + 1 < path.size(); ++h) {
          const Index from = path[h], to = path[h + 1];
          if (members[from].size() < 2) break;
          pass.clear();
          for (std::size_t l = 0; l < members[from].size(); ++l) {
            const Index k = members[from][l];
            pass.emplace_back(d.energy_weight(k) * (d2(k, to) - d2(k, from)) / d.mass(k), k);
          }
          std::sort(pass.begin(), pass.end());
          double sum = 0, best_gap = std::numeric_limits<double>::infinity();
          std::size_t take = 1;
          for (std::size_t t = 0; t + 1 < pass.size(); ++t) {
            sum += d.mass(pass[t].second);
            const double gap = std::abs(sum - target);
            if (gap < best_gap) best_gap = gap, take = t + 1;
            if (sum > target) break;
          }
          double passed = 0;
          for (std::size_t t = 0; t < take; ++t) {
            const Index k = pass[t].second;
            auto& mf = members[from];
            mf.erase(std::find(mf.begin(), mf.end(), k));
            members[to].push_back(k);
            owner[k] = to, cap[from] -= d.mass(k), cap[to] += d.mass(k);
            moves.emplace_back(k, from, to);
            passed += d.mass(k);
          }
          target = passed;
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
      const Index to = owner[k];
      for (Index q : d.neighbours(k))
        if (const Index o = owner[q]; o != to) adj[o].push_back(to), adj[to].push_back(o);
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
  // capacities stay within one dense point (the cell's largest) of C, which repair() guarantees at
  // the start, or get no farther off.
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
    // The neighbouring pairs of the assignment at the start: a pair that becomes adjacent
    // during the passes is seen in the next iteration (recomputing them per pass cost more than
    // the swaps).
    const auto pairs = neighbour_pairs();
    for (int pass = 0; pass < max_passes; ++pass) {
      std::size_t pass_swaps = 0;
      std::fill(changed_next.begin(), changed_next.end(), 0);
      for (const auto& [i, j] : pairs) {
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
        // A cell within one of its dense points (its largest, after the split) of C stays so; one
        // that is not gets no farther off. This is exactly the guarantee repair() establishes and
        // the issue asks for. (A tighter rule, "within half its largest point", blocked most
        // exchanges between cells of unequal point masses — any pair whose best split moves a
        // heavier point one way than the other — and left the swaps stuck at 2.2× the Voronoi
        // energy with 30 % of the cells in pieces on camera.png: docs/EXPERIMENTS.md.)
        const double oi = di > largest[0] ? di : 0, oj = dj > largest[1] ? dj : 0;
        auto bound = [](double o, double new_largest) { return std::max(new_largest, o); };
        double ci = 0, e = 0, prefix_max = 0, best_e = e_cur;
        std::size_t best_t = 0;
        for (std::size_t t = 1; t < m; ++t) {  // i gets u[0, t), j gets u[t, m): neither empty
          ci += u[t - 1].mass, e += u[t - 1].de, prefix_max = std::max(prefix_max, u[t - 1].mass);
          if (!(e < best_e)) continue;
          if (std::abs(ci - C) > bound(oi, prefix_max) ||
              std::abs(T - ci - C) > bound(oj, suffix_max[t]))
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

// Every step here reads positions as (x, y) on the plane or torus (cells clipped to rectangles,
// Eq. 8 solved in the plane): a surface domain would be read wrongly, not just slowly.
void require_planar(const DiscreteDomain& d, const char* what) {
  if (d.position_dim() != 2)
    throw InputError(fmt::format(
        "relaxation on surfaces is not available yet (issue #13): {} needs a planar domain "
        "(DiscreteDomain::from_planar or grid), got one with {}-D positions",
        what, d.position_dim()));
}

void validate_sites(const DiscreteDomain& d, const SampleSet& s, const RelaxationOptions& o) {
  require_planar(d, "relax()");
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
  if (o.max_swap_passes < 1 || o.backtracks < 0 || o.power_iterations < 0 || o.anderson_depth < 0 ||
      o.anderson_depth > 64 || o.lbfgs_memory < 0 || o.lbfgs_memory > 64)
    throw InputError(
        "max_swap_passes must be >= 1, backtracks and power_iterations >= 0, anderson_depth and "
        "lbfgs_memory in [0, 64]");
  if (!(o.min_separation >= 0 && o.min_separation < 1))
    throw InputError(fmt::format("min_separation must be in [0, 1), got {}", o.min_separation));
  if (!(o.relocate_below >= 0 && o.relocate_below < 1))
    throw InputError(fmt::format("relocate_below must be in [0, 1), got {}", o.relocate_below));
  if (!(o.relocate_first >= 0 && o.relocate_first < 1))
    throw InputError(fmt::format("relocate_first must be in [0, 1), got {}", o.relocate_first));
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
  require_planar(d, "voronoi_assign()");
  return assign(d, sites, {}, hint, energy);
}

double bilateral_energy(const DiscreteDomain& d, const SampleSet& sites,
                        std::span<const Index> owner) {
  require_planar(d, "bilateral_energy()");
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
  require_planar(d, "jacobian_centroid()");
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
  if (o.method == RelaxationMethod::Lloyd && d.metric().spatial_only() && o.lbfgs_memory > 0) {
    lbfgs_lloyd(d, s, owner, o, r);
  } else if (o.method == RelaxationMethod::Lloyd) {
    r.energy_history.push_back(r.energy_before);
    // Anderson acceleration of the over-relaxed Lloyd map G(s) = s + ω f(s) (f: the sub-pixel
    // centroid displacement), in unwrapped coordinates U (s = U projected): with the last `depth`
    // differences ΔF, ΔG of f and G, the next iterate is G(s) − ΔG θ, θ = argmin |f − ΔF θ|.
    // Accepted only if it lowers E (Eq. 5 of the hard Voronoi cells); otherwise the history is
    // dropped and the over-relaxed step s + ω f is taken, and should that raise E too, the
    // safeguarded hard step, which cannot.
    const std::size_t n = s.size(), depth = std::size_t(o.anderson_depth);
    std::vector<double> U = s.positions, f_prev, g_prev;
    std::vector<std::vector<double>> dF, dG;
    std::vector<double> u(2 * n);
    for (int it = 0; it < o.iterations; ++it) {
      const SampleSet before = s;
      const Cells cells = make_cells(owner, n);
      const Pieces pieces = make_pieces(d, s, owner);
      const std::vector<double> f = lloyd_displacement(d, s, cells, pieces);
      std::vector<double> g(2 * n);
      for (std::size_t t = 0; t < 2 * n; ++t) g[t] = U[t] + o.over_relaxation * f[t];
      if (depth > 0 && !f_prev.empty()) {
        dF.emplace_back(2 * n), dG.emplace_back(2 * n);
        for (std::size_t t = 0; t < 2 * n; ++t)
          dF.back()[t] = f[t] - f_prev[t], dG.back()[t] = g[t] - g_prev[t];
        if (dF.size() > depth) dF.erase(dF.begin()), dG.erase(dG.begin());
      }
      f_prev = f, g_prev = g;
      double e = 0;
      std::vector<Index> next;
      bool accepted = false;
      if (!dF.empty()) {
        const std::size_t m = dF.size();
        Eigen::MatrixXd A(2 * n, m);
        for (std::size_t c = 0; c < m; ++c)
          A.col(Eigen::Index(c)) =
              Eigen::Map<const Eigen::VectorXd>(dF[c].data(), Eigen::Index(2 * n));
        const Eigen::VectorXd theta = A.colPivHouseholderQr().solve(
            Eigen::Map<const Eigen::VectorXd>(f.data(), Eigen::Index(2 * n)));
        for (std::size_t t = 0; t < 2 * n; ++t) {
          double x = g[t];
          for (std::size_t c = 0; c < m; ++c) x -= dG[c][t] * theta[Eigen::Index(c)];
          u[t] = x - U[t];
        }
        move_sites(d, s, u, sep);
        next = voronoi_assign(d, s, owner, &e);
        accepted = e <= r.energy_history.back();
        if (!accepted) s = before, dF.clear(), dG.clear();
      }
      if (!accepted) {
        for (std::size_t t = 0; t < 2 * n; ++t) u[t] = o.over_relaxation * f[t];
        move_sites(d, s, u, sep);
        next = voronoi_assign(d, s, owner, &e);
      }
      if (e > r.energy_history.back()) {
        s = before;
        centroid_step(d, s, cells, o.backtracks, o.over_relaxation, sep);
        next = voronoi_assign(d, s, owner, &e);
      }
      for (std::size_t i = 0; i < n; ++i) {
        U[2 * i] += d.delta_x(s.positions[2 * i], before.positions[2 * i]);
        U[2 * i + 1] += d.delta_y(s.positions[2 * i + 1], before.positions[2 * i + 1]);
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
