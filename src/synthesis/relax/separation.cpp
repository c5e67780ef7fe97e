// The separation safeguard of the centroid step (RelaxationOptions::min_separation).
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "internal.hpp"
#include "site_tree.hpp"

namespace bbn::relaxation {

namespace {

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

}  // namespace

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
  const int D = lifted_dim(d), nv = s.feature_dim, P = d.position_dim();
  std::vector<char> moved(n);
  for (std::size_t i = 0; i < n; ++i)
    moved[i] = !std::equal(&s.positions[P * i], &s.positions[P * (i + 1)], &old_p[P * i]);
  // With J̇ the tree's positions are scaled by √c (anisotropic_tree_scale), so that its distance
  // is a lower bound of the sites' anisotropic lifted distance (the pair rule, M̄ = (M(sᵢ) +
  // M(sⱼ))/2, each site's M at the row's position): every pair within `sep` is still found, and
  // pair_d2 decides with the true distance.
  const bool aniso = d.anisotropic();
  const double ip = d.metric().inv_sigma_p() * std::sqrt(anisotropic_tree_scale(d));
  const double LW = d.toroidal() ? d.width() * ip : 0, LH = d.toroidal() ? d.height() * ip : 0;
  std::vector<double> q(2 * n * D);  // rows 0..n−1 new, n..2n−1 old
  std::vector<double> Mrow(aniso ? 6 * n : 0);
  for (std::size_t i = 0; i < n; ++i) {
    lift_point(d, &s.positions[P * i], site_feature(s, i), &q[i * D]);
    lift_point(d, &old_p[P * i], old_v.data() + i * nv, &q[(n + i) * D]);
    if (!aniso) continue;
    for (std::size_t r : {i, n + i}) {
      const double* p = r < n ? &s.positions[2 * i] : &old_p[2 * i];
      d.site_metric(p, &Mrow[3 * r]);
      q[r * D] = p[0] * ip, q[r * D + 1] = p[1] * ip;
    }
  }
  const double ip0 = d.metric().inv_sigma_p();
  // The lifted squared distance of rows a and b: Eq. 1 (lifted_d2), or with J̇ the pair rule.
  auto pair_d2 = [&](std::size_t a, std::size_t b) {
    if (!aniso) return lifted_d2(&q[a * D], &q[b * D], D, LW, LH);
    const double* pa = a < n ? &s.positions[2 * a] : &old_p[2 * (a - n)];
    const double* pb = b < n ? &s.positions[2 * b] : &old_p[2 * (b - n)];
    const double dx = d.delta_x(pa[0], pb[0]), dy = d.delta_y(pa[1], pb[1]);
    double e = anisotropic_distance2(&Mrow[3 * a], &Mrow[3 * b], dx, dy) * ip0 * ip0;
    for (int c = 2; c < D; ++c) e += (q[a * D + c] - q[b * D + c]) * (q[a * D + c] - q[b * D + c]);
    return e;
  };
  with_site_tree_dim(D, [&](auto dim) {
    constexpr int DIM = decltype(dim)::value;
    const SiteCloudT<DIM> cloud{q.data(), 2 * n, D};
    SiteTreeT<DIM> tree(D, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(16));
    tree.buildIndex();
    auto cur_row = [&](std::size_t i) { return moved[i] ? i : n + i; };
    auto cur = [&](std::size_t i) { return &q[cur_row(i) * D]; };
    const double r2 = sep * sep;
    // Sites whose pair with site i (at its current position) breaks the rule; `self`: i itself
    // if any does, else the moved partners.
    auto check = [&](std::size_t i, bool self, std::vector<Index>& found,
                     std::vector<Index>& hits) {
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
        const double now = pair_d2(cur_row(i), cur_row(j));
        if (now < r2 && now < pair_d2(n + i, n + j)) {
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
        std::copy(&old_p[P * i], &old_p[P * (i + 1)], &s.positions[P * i]);
        std::copy(old_v.data() + i * nv, old_v.data() + (i + 1) * nv, s.features.data() + i * nv);
      }
      frontier = std::move(undo);
      first = false;
    }
  });
}

// Sub-pixel cells for Lloyd. Every dense point stands for a rectangle (extent()); where a
// neighbour belongs to another site the Voronoi bisectors cross it, and the rectangle is cut
// exactly along them: within the rectangle d² is taken to first order around the point (feature
// linear with the point's gradient), so d²(x, sᵢ) − d²(x, sⱼ) is linear and the cut lines are
// straight (exact for σv = ∞, where the quadratic parts cancel; then the pieces of a uniform grid
// are exactly the Voronoi polygons). Each piece goes to its site with its area fraction and its
// own centroid. Hard pixel cells make discrete Lloyd lock into a fixed point as soon as the moves

}  // namespace bbn::relaxation
