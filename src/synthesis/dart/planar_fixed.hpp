#pragma once
// Samples already placed (DartThrowingOptions::fixed) in the planar run: they enter the run's own
// structures before its first round, as if they had been its first darts, so the rounds only fill
// the gaps around them. See docs/ARCHITECTURE.md, "Dart throwing", "Fixed samples".
//
// * Each fixed sample is evaluated as a dart at its position would be (fixed_dart): lifted point,
//   principal feature coordinate, r(s) from the per-pixel radius raster (the same evaluation as
//   evaluate_samples).
// * σv = ∞ with one radius: the sample goes into its cell's 16-bit slot (cellq_) and applies its
//   cover to the cells around it (cover_neighbours). Fixed samples may conflict with each other; a
//   second one in a cell cannot be held by the cell, so it goes to a small sorted side list
//   (extra_) that an otherwise accepted dart is also tested against (conflicts_extra).
// * Otherwise: the sample is linked into its column (indices 0 … F − 1) and kills or culls the
//   cells around it: with adaptive radii every cell its ball surely covers (cull_around, as the
//   run's own samples do), and in all cases the covered sub-cells of the cells it reaches
//   (covered_mask, as a failed dart that hit it would): the exact bound, so culling still never
//   removes a place a sample could go.
// * The dead cells then leave the tiles' live lists (compact), and the run starts with F samples
//   counted towards its target. finish() writes only the new samples; the driver puts the fixed
//   ones first.
#include <algorithm>
#include <cmath>
#include <vector>

#include "planar_run.hpp"

namespace bbn::dart {

/// A dart at domain position (x, y) (inside the domain), as the run evaluates one: features v
/// (P.nv channels, written to `v` when P.nv > 0) from the domain, lifted by the metric, and r(s)
/// from the radius raster at pixel_index(x/σp, y/σp).
template <int D>
Dart<D> fixed_dart(const Plan& P, double x, double y, double* v) {
  Dart<D> d{};
  const double X = x / P.metric.sigma_p, Y = y / P.metric.sigma_p;
  d.q[0] = X, d.q[1] = Y;
  d.w = 0;
  if (P.nv > 0) P.domain->feature(x, y, v);
  if constexpr (D > 2) {
    const double iv = P.metric.inv_sigma_v();
    const double a = 1.0 / std::sqrt(double(D - 2));  // the run's principal axis (Run::axis_)
    for (int f = 0; f < D - 2; ++f) {
      d.q[2 + f] = v[f] * iv;
      d.w += a * d.q[2 + f];
    }
  }
  d.r = P.adaptive ? P.r_pixel[P.pixel_index(X, Y)] : float(P.r0);
  return d;
}

template <int D>
void Run<D>::place_fixed(const std::vector<Dart>& fixed) {
  nfixed_ = fixed.size();
  if (nfixed_ == 0) return;
  if (fast_)
    fixed_cell_.assign(std::size_t(P_.nx) * P_.ny, 0);
  else
    reserve(nfixed_);
  for (std::size_t i = 0; i < nfixed_; ++i) {
    const Dart& d = fixed[i];
    const int ix = std::clamp(int(d.q[0] / P_.cx), 0, P_.nx - 1);
    const int iy = std::clamp(int(d.q[1] / P_.cy), 0, P_.ny - 1);
    const auto c = std::uint32_t(std::size_t(iy) * P_.nx + ix);
    if (fast_) {
      if (cellq_[c] == kEmptyCell) {
        cellq_[c] = pack_offset(d.q[0] - ix * P_.cx, d.q[1] - iy * P_.cy);
        fixed_cell_[c] = 1;
      } else {
        extra_.push_back({c, d.q[0], d.q[1]});
      }
      cover_neighbours(c, d.q);
    } else {
      cols_.link(c, i, d);
      if (P_.adaptive) cull_around(c, d);
      cover_fixed(c, d);
    }
    if constexpr (D == 2) mask_[c] = 0;  // σv = ∞: a sample covers its cell
  }
  count_ = nfixed_;
  atomic_count_.store(nfixed_);
  if (!extra_.empty()) {
    std::stable_sort(extra_.begin(), extra_.end(),
                     [](const Extra& a, const Extra& b) { return a.cell < b.cell; });
    extra_cell_.assign(std::size_t(P_.nx) * P_.ny, 0);
    for (const Extra& e : extra_) extra_cell_[e.cell] = 1;
  }
  // The cells the fixed samples killed leave the live lists.
  const std::size_t tt = std::size_t(P_.t) * P_.t;
  for (std::size_t k = 0; k < live_.size(); ++k)
    compact(std::uint32_t(k), order_.data() + k * tt, int(live_[k]));
  live_total_ -= live_atomic_removed_.exchange(0);
}

// The covered sub-cells of every live cell within the sample's reach (the exact bound of
// covered_mask), seen across the seam on the torus.
template <int D>
void Run<D>::cover_fixed(std::uint32_t c, const Dart& d) {
  const int ix = int(c % P_.nx), iy = int(c / P_.nx);
  const double tbox = P_.adaptive ? conflict_threshold(P_.rule, d.r, P_.rnear[c]) : P_.r0;
  const int kx = ceil_int(tbox / P_.cx), ky = ceil_int(tbox / P_.cy);
  for (int dy = -ky; dy <= ky; ++dy) {
    int jy = iy + dy;
    double sy = 0;
    if (jy < 0 || jy >= P_.ny) {
      if (!P_.torus) continue;
      const int w = Raster::wrap(jy, P_.ny);
      sy = -double(jy - w) / P_.ny * P_.H;
      jy = w;
    }
    const double y0 = (iy + dy) * P_.cy;
    const double gy = std::max({0.0, y0 - d.q[1], d.q[1] - (y0 + P_.cy)});
    if (gy >= tbox) continue;
    for (int dx = -kx; dx <= kx; ++dx) {
      int jx = ix + dx;
      double sx = 0;
      if (jx < 0 || jx >= P_.nx) {
        if (!P_.torus) continue;
        const int w = Raster::wrap(jx, P_.nx);
        sx = -double(jx - w) / P_.nx * P_.W;
        jx = w;
      }
      const double x0 = (ix + dx) * P_.cx;
      const double gx = std::max({0.0, x0 - d.q[0], d.q[0] - (x0 + P_.cx)});
      if (gx * gx + gy * gy >= tbox * tbox) continue;
      const std::size_t j = std::size_t(jy) * P_.nx + jx;
      if (!mask_[j]) continue;
      const double shift[2] = {sx, sy};
      mask_[j] &= std::uint16_t(~covered_mask(std::uint32_t(j), d.q, d.r, shift));
    }
  }
}

// σv = ∞ with one radius: the dart against the fixed samples its cells could not hold (exact
// positions, the test's padded radius, the columns its sub-cell can reach).
template <int D>
bool Run<D>::conflicts_extra(std::uint32_t c, int sub, const Dart& dart) const {
  return any_reachable_column(c, sub, [&](std::size_t col, double, double, double sx, double sy) {
    if (!extra_cell_[col]) return false;
    auto it = std::lower_bound(extra_.begin(), extra_.end(), std::uint32_t(col),
                               [](const Extra& e, std::uint32_t v) { return e.cell < v; });
    for (; it != extra_.end() && it->cell == col; ++it) {
      const double dx = it->x + sx - dart.q[0], dy = it->y + sy - dart.q[1];
      if (dx * dx + dy * dy < guard2_) return true;
    }
    return false;
  });
}

}  // namespace bbn::dart
