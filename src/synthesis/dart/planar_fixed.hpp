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
// * Otherwise: the sample is linked into its column (indices 0 … F − 1) and culls the cells
//   around it: every cell its ball surely covers dies (as cull_around does for the run's own
//   samples with adaptive radii), and the others it reaches lose their covered sub-cells
//   (covered_mask, as after a failed dart that hit it): the bounds of the run's own culling, so
//   the fill culls nothing the run would not (and never decides whether a pair may conflict).
// * The dead cells then leave the tiles' live lists (compact), and the run starts with F samples
//   counted towards its target. finish() writes only the new samples; the driver puts the fixed
//   ones first.
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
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
  // The stores, in the given order (a column keeps samples of equal w in insertion order).
  std::vector<std::uint32_t> cell(nfixed_);
  for (std::size_t i = 0; i < nfixed_; ++i) {
    const Dart& d = fixed[i];
    const int ix = std::clamp(int(d.q[0] / P_.cx), 0, P_.nx - 1);
    const int iy = std::clamp(int(d.q[1] / P_.cy), 0, P_.ny - 1);
    const auto c = std::uint32_t(std::size_t(iy) * P_.nx + ix);
    cell[i] = c;
    if (fast_) {
      if (cellq_[c] == kEmptyCell) {
        cellq_[c] = pack_offset(d.q[0] - ix * P_.cx, d.q[1] - iy * P_.cy);
        fixed_cell_[c] = 1;
      } else {
        extra_.push_back({c, d.q[0], d.q[1]});
      }
    } else {
      cols_.link(c, i, d);
    }
    if constexpr (D == 2) mask_[c] = 0;  // σv = ∞: a sample covers its cell
  }
  // The covers: ANDs into the masks (atomic with threads), which commute, so the masks do not
  // depend on the order or the number of threads.
  auto cover = [&](std::size_t i) {
    if (fast_)
      cover_neighbours(cell[i], fixed[i].q);
    else
      cover_fixed(cell[i], fixed[i]);
  };
  if (par_) {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, nfixed_, 256), [&](const auto& r) {
      for (std::size_t i = r.begin(); i != r.end(); ++i) cover(i);
    });
  } else {
    for (std::size_t i = 0; i < nfixed_; ++i) cover(i);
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

// The covered sub-cells of every live cell within the sample's reach: the exact bound of
// covered_mask (for each cell at its own threshold, with adaptive radii the one for the cell's
// smallest r(s)), seen across the seam on the torus. Concurrent calls only AND into the masks. A
// cell that lies wholly inside the ball, its feature range included, dies at once (what cull_around
// does for the run's own samples).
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
    const double y0 = (iy + dy) * P_.cy, y1 = y0 + P_.cy;
    const double gy = std::max({0.0, y0 - d.q[1], d.q[1] - y1});
    if (gy >= tbox) continue;
    const double fy = std::max(std::abs(y0 - d.q[1]), std::abs(y1 - d.q[1]));
    // Only the cells of the row within the chord of the ball (as in accept; padded).
    const double sch = std::sqrt(tbox * tbox - gy * gy) * (1 + 1e-9) + 1e-12 * P_.cx;
    const double fx0 = d.q[0] - ix * P_.cx;
    const int hi = std::min(kx, int((sch + fx0) / P_.cx));
    const int lo = -std::min(kx, int((sch - fx0) / P_.cx + 1));
    for (int dx = lo; dx <= hi; ++dx) {
      int jx = ix + dx;
      double sx = 0;
      if (jx < 0 || jx >= P_.nx) {
        if (!P_.torus) continue;
        const int w = Raster::wrap(jx, P_.nx);
        sx = -double(jx - w) / P_.nx * P_.W;
        jx = w;
      }
      const std::size_t j = std::size_t(jy) * P_.nx + jx;
      std::atomic_ref<std::uint16_t> mj(mask_[j]);
      if (!mj.load(std::memory_order_relaxed)) continue;
      const double x0 = (ix + dx) * P_.cx, x1 = x0 + P_.cx;
      const double gx = std::max({0.0, x0 - d.q[0], d.q[0] - x1});
      const double t = P_.adaptive ? conflict_threshold(P_.rule, d.r, P_.rmin[j]) : P_.r0;
      if (gx * gx + gy * gy >= t * t) continue;  // the ball does not reach the cell
      const double fx = std::max(std::abs(x0 - d.q[0]), std::abs(x1 - d.q[0]));
      double far2 = fx * fx + fy * fy;
      if constexpr (D > 2) {
        const float* b = &P_.fbound[j * (D - 2) * 2];
        for (int k = 0; k < D - 2; ++k) {
          const double dv = std::max(d.q[2 + k] - b[2 * k], b[2 * k + 1] - d.q[2 + k]);
          far2 += dv * dv;
        }
      }
      if (far2 < t * t) {
        mj.store(0, std::memory_order_relaxed);
        continue;
      }
      const double shift[2] = {sx, sy};
      const auto gone = std::uint16_t(~covered_mask(std::uint32_t(j), d.q, d.r, nullptr, shift));
      if (par_)
        mj.fetch_and(gone, std::memory_order_relaxed);
      else
        mask_[j] &= gone;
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
