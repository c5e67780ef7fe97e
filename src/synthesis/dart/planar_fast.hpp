#pragma once
// The σv = ∞ one-radius fast path of the planar run (docs/ARCHITECTURE.md, "Dart throwing"): a
// cell holds at most one sample, kept as 16-bit offsets in the cell, a new sample's cover is
// applied to its neighbours from a precomputed table, and a dart tests only the columns its
// sub-cell can reach. Run's members, declared (with their comments) in planar_run.hpp; included by
// dart_throwing.cpp after it, like planar_ellipse.hpp and planar_fixed.hpp.
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <vector>

#include "planar_run.hpp"

namespace bbn::dart {

template <int D>
void Run<D>::setup_fast() {
  fast_ = true;
  cellq_.assign(std::size_t(P_.nx) * P_.ny, kEmptyCell);
  qsx_ = P_.cx / kQuant, qsy_ = P_.cy / kQuant;
  // A 16-bit offset is off by at most half a quantum (c/65534) per coordinate, a bit more at the
  // clamp. Testing against r + 4 quanta keeps the guarantee exact for the double output
  // positions, at the price of refusing darts within 4e-5·r of the radius.
  const double err = 4 * std::max(qsx_, qsy_);
  guard2_ = (P_.r0 + err) * (P_.r0 + err);
  setup_cover_table();
  setup_neighbours();
}

template <int D>
void Run<D>::setup_cover_table() {
  // Samples up to reach_ cells away from the cell (every cell a sample can cover a part of).
  const int reach = 4 * reach_;  // in sub-cell units
  lut_lo_ = -reach;
  lut_n_ = (4 + 2 * reach) * kLutRes;
  cover_lut_.assign(std::size_t(lut_n_) * lut_n_, 0);
  // Separable: the farthest x distance between bin column bx and sub-cell column gx, squared.
  const double r2 = P_.r0 * P_.r0;
  auto far2 = [&](double side) {
    std::vector<std::array<double, 4>> f(static_cast<std::size_t>(lut_n_));
    for (int b = 0; b < lut_n_; ++b) {
      const double b0 = lut_lo_ + double(b) / kLutRes, b1 = b0 + 1.0 / kLutRes;
      for (int g = 0; g < 4; ++g) {
        const double d = std::max(std::abs(g + 1 - b0), std::abs(b1 - g)) * side / 4;
        f[std::size_t(b)][std::size_t(g)] = d * d;
      }
    }
    return f;
  };
  const auto fx = far2(P_.cx), fy = far2(P_.cy);
  // Entry (bx, by) has bit b when fx[bx][b & 3] + fy[by][b >> 2] < r2. For one row by and one b
  // the entries with the bit form an interval of bx: fx[·][g] is a monotone function (the product
  // by side/4 and the square are monotone in floating point too) of the exact distance
  // max(|g + 1 − b0|, |b1 − g|) in sixteenths, which falls and then rises with bx. So each
  // interval is found by two binary searches about the minimum and filled, instead of 1.6 M tests
  // one entry at a time (a fifth of a 10⁴-sample run): the same sums and comparisons where they
  // decide, so the same table.
  std::array<std::vector<double>, 4> fxs;
  std::array<int, 4> lowest{};  // per sub-cell column: the bin of the smallest distance
  for (int g = 0; g < 4; ++g) {
    auto& line = fxs[std::size_t(g)];
    line.resize(std::size_t(lut_n_));
    for (int b = 0; b < lut_n_; ++b) line[std::size_t(b)] = fx[std::size_t(b)][std::size_t(g)];
    lowest[std::size_t(g)] = int(std::min_element(line.begin(), line.end()) - line.begin());
  }
  tbb::parallel_for(0, lut_n_, [&](int by) {
    std::uint16_t* row = cover_lut_.data() + std::size_t(by) * lut_n_;
    for (int b = 0; b < 16; ++b) {
      const double y = fy[std::size_t(by)][std::size_t(b >> 2)];
      const auto& line = fxs[std::size_t(b & 3)];
      const auto mid = line.begin() + lowest[std::size_t(b & 3)];
      auto in = [&](double x) { return x + y < r2; };
      if (!in(*mid)) continue;
      // Falling part: out…out in…in; rising part: in…in out…out.
      const auto lo = std::partition_point(line.begin(), mid, [&](double x) { return !in(x); });
      const auto hi = std::partition_point(mid, line.end(), in);
      const auto bit = std::uint16_t(1u << b);
      for (auto k = lo - line.begin(); k < hi - line.begin(); ++k)
        row[k] = std::uint16_t(row[k] | bit);
    }
  });
}

template <int D>
void Run<D>::setup_neighbours() {
  for (int dy = -reach_; dy <= reach_; ++dy)
    for (int dx = -reach_; dx <= reach_; ++dx)
      if (dx != 0 || dy != 0)
        neighbours_.push_back({dx, dy, std::ptrdiff_t(dy) * P_.nx + dx,
                               std::ptrdiff_t(4 * kLutRes) * (std::ptrdiff_t(dy) * lut_n_ + dx)});
}

template <int D>
void Run<D>::cover_neighbours(std::uint32_t c, const double* q) {
  const int ix = int(c % P_.nx), iy = int(c / P_.nx);
  // The sample lies in its own cell: bins [4·reach_, 4·reach_ + 4)·kLutRes per axis.
  const int lo = 4 * reach_ * kLutRes, hi = lo + 4 * kLutRes - 1;
  const int bx = std::clamp(int(((q[0] - ix * P_.cx) * (4 / P_.cx) - lut_lo_) * kLutRes), lo, hi);
  const int by = std::clamp(int(((q[1] - iy * P_.cy) * (4 / P_.cy) - lut_lo_) * kLutRes), lo, hi);
  const std::uint16_t* base = cover_lut_.data() + std::size_t(by) * lut_n_ + bx;
  const bool inside = ix >= reach_ && iy >= reach_ && ix < P_.nx - reach_ && iy < P_.ny - reach_;
  for (const Neighbour& nb : neighbours_) {
    const std::uint16_t m = *(base - nb.lut);
    if (!m) continue;
    std::size_t j;
    if (inside) {
      j = std::size_t(std::ptrdiff_t(c) + nb.cell);
    } else {
      int jx = ix + nb.dx, jy = iy + nb.dy;
      if (!P_.torus && (jx < 0 || jx >= P_.nx || jy < 0 || jy >= P_.ny)) continue;
      jx = Raster::wrap(jx, P_.nx), jy = Raster::wrap(jy, P_.ny);
      j = std::size_t(jy) * P_.nx + jx;
    }
    if (par_) {  // a locked AND only where there is something to clear
      std::atomic_ref<std::uint16_t> a(mask_[j]);
      if (a.load(std::memory_order_relaxed) & m)
        a.fetch_and(std::uint16_t(~m), std::memory_order_relaxed);
    } else {
      mask_[j] &= std::uint16_t(~m);
    }
  }
}

template <int D>
bool Run<D>::accept_uniform(std::uint32_t c, int sub, const Dart& dart) const {
  const int ix = int(c % P_.nx), iy = int(c / P_.nx);
  const double r2 = guard2_;
  const double rx = dart.q[0] - ix * P_.cx, ry = dart.q[1] - iy * P_.cy;
  const std::uint32_t* cq = cellq_.data();
  auto conflicts = [&](std::uint32_t e, double ox, double oy) {
    if (e == kEmptyCell) return false;
    const double ddx = (ox + double(e & 0xFFFFu) * qsx_) - rx;
    const double ddy = (oy + double(e >> 16) * qsy_) - ry;
    return ddx * ddx + ddy * ddy < r2;
  };
  // Cell-relative geometry: the column's corner offset places its sample, torus or not.
  return !any_reachable_column(c, sub, [&](std::size_t col, double ox, double oy, double, double) {
    return conflicts(cq[col], ox, oy);
  }) && (extra_.empty() || !conflicts_extra(c, sub, dart));
}

}  // namespace bbn::dart
