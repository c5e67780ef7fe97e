#pragma once
// The anisotropic run's geometry (issue 18; docs/ARCHITECTURE.md, "Anisotropic dart throwing"):
// Run's members that bound a dart's search and a sample's cover by ellipses of the metric
// M = J̇ᵀJ̇ (the pair rule (M(s) + M(s'))/2, domain/anisotropy_field.hpp). Included by
// dart_throwing.cpp after planar_run.hpp, like planar_fixed.hpp.
#include <algorithm>
#include <atomic>
#include <cmath>

#include "planar_run.hpp"

namespace bbn::dart {

template <int D>
void Run<D>::search_ellipse(const Dart& d, double Q[3]) const {
  Q[0] = 0.5 * (double(d.m[0]) + P_.lambda_lo), Q[1] = 0.5 * double(d.m[1]);
  Q[2] = 0.5 * (double(d.m[2]) + P_.lambda_lo);
}

template <int D>
void Run<D>::search_extent(const Dart& d, double T, double& ex, double& ey) const {
  double Q[3];
  search_ellipse(d, Q);
  const double det = Q[0] * Q[2] - Q[1] * Q[1];
  if (Q[1] == 0 && Q[0] == 1 && Q[2] == 1) {
    ex = ey = T;
    return;
  }
  const double pad = 1 + 1e-9;
  ex = T * std::sqrt(Q[2] / det) * pad, ey = T * std::sqrt(Q[0] / det) * pad;
}

template <int D>
bool Run<D>::accept_ellipse(std::uint32_t c, const Dart& dart, double T, std::int32_t& hit,
                            double shift[2]) const {
  const int ix = int(c % P_.nx), iy = int(c / P_.nx);
  double Q[3], ex, ey;
  search_ellipse(dart, Q);
  search_extent(dart, T, ex, ey);
  const double det = Q[0] * Q[2] - Q[1] * Q[1], T2 = T * T, slope = Q[1] / Q[0];
  const int kx = ceil_int(ex / P_.cx), ky = ceil_int(ey / P_.cy);
  const double icx = 1 / P_.cx;
  const bool inside = ix >= kx && iy >= ky && ix + kx < P_.nx && iy + ky < P_.ny;
  for (int dy = -ky; dy <= ky; ++dy) {
    const double ylo = (iy + dy) * P_.cy - dart.q[1], yhi = ylo + P_.cy;  // the band, relative
    const double gy = std::max({0.0, ylo, -yhi});
    const double room = Q[0] * T2 - det * gy * gy;
    if (room <= 0) continue;
    const double hw = std::sqrt(room) / Q[0] * (1 + 1e-9) + 1e-12 * P_.cx;
    // x-range relative to the dart: centre −slope·y over y ∈ [ylo, yhi], ± hw.
    const double c0 = -slope * ylo, c1 = -slope * yhi;
    const double xlo = std::min(c0, c1) - hw + dart.q[0], xhi = std::max(c0, c1) + hw + dart.q[0];
    const int lo = std::max(-kx, int(std::floor(xlo * icx)) - ix);
    const int hi = std::min(kx, int(std::floor(xhi * icx)) - ix);
    int jy = iy + dy;
    double sy = 0;
    if (!inside && !wrap_axis(jy, P_.ny, P_.H, sy)) continue;
    for (int dx = lo; dx <= hi; ++dx) {
      int jx = ix + dx;
      double sx = 0;
      if (!inside && !wrap_axis(jx, P_.nx, P_.W, sx)) continue;
      if (walk_column(std::size_t(jy) * P_.nx + jx, sx, sy, dart, T, hit, shift)) return false;
    }
  }
  return true;
}

template <int D>
void Run<D>::cull_around_ellipse(std::uint32_t c, const Dart& d, double tbox) {
  const int ix = int(c % P_.nx), iy = int(c / P_.nx);
  double ex, ey;
  search_extent(d, tbox, ex, ey);
  const int kx = ceil_int(ex / P_.cx), ky = ceil_int(ey / P_.cy);
  const double X = d.q[0], Y = d.q[1];
  for (int dy = -ky; dy <= ky; ++dy) {
    int jy = iy + dy;
    double unused = 0;
    if (!wrap_axis(jy, P_.ny, P_.H, unused)) continue;
    const double y0 = (iy + dy) * P_.cy - Y, y1 = y0 + P_.cy;
    if (std::max(std::abs(y0), std::abs(y1)) >= ey) continue;
    for (int dx = -kx; dx <= kx; ++dx) {
      int jx = ix + dx;
      if (!wrap_axis(jx, P_.nx, P_.W, unused)) continue;
      const double x0 = (ix + dx) * P_.cx - X, x1 = x0 + P_.cx;
      if (std::max(std::abs(x0), std::abs(x1)) >= ex) continue;
      const std::size_t j = std::size_t(jy) * P_.nx + jx;
      kill_if_covered(j, d, [&] {
        const float* u = &P_.mbound[j * 3];
        const double qa = 0.5 * (double(d.m[0]) + u[0]), qb = 0.5 * (double(d.m[1]) + u[1]);
        const double qc = 0.5 * (double(d.m[2]) + u[2]);
        double far2 = 0;
        for (const double vx : {x0, x1})
          for (const double vy : {y0, y1})
            far2 = std::max(far2, (qa * vx * vx + qc * vy * vy) + 2 * qb * vx * vy);
        return far2;
      });
    }
  }
}

template <int D>
void Run<D>::cover_around_ellipse(std::uint32_t c, const Dart& d) {
  const int ix = int(c % P_.nx), iy = int(c / P_.nx);
  const double T = P_.adaptive ? conflict_threshold(P_.rule, d.r, P_.rnear[c]) : P_.r0;
  double ex, ey, Q[3];
  search_extent(d, T, ex, ey);
  search_ellipse(d, Q);
  const int kx = ceil_int(ex / P_.cx), ky = ceil_int(ey / P_.cy);
  for (int dy = -ky; dy <= ky; ++dy) {
    int jy = iy + dy;
    double sy = 0;
    if (!wrap_axis(jy, P_.ny, P_.H, sy)) continue;
    for (int dx = -kx; dx <= kx; ++dx) {
      int jx = ix + dx;
      double sx = 0;
      if (!wrap_axis(jx, P_.nx, P_.W, sx)) continue;
      const std::size_t j = std::size_t(jy) * P_.nx + jx;
      if (!mask_[j]) continue;
      // Cells whose centre lies outside the dart's search ellipse would lose a sliver at most:
      // left to their darts (culling decides only how many darts are spent, never a conflict).
      const double vx = (ix + dx + 0.5) * P_.cx - d.q[0], vy = (iy + dy + 0.5) * P_.cy - d.q[1];
      if ((Q[0] * vx * vx + Q[2] * vy * vy) + 2 * Q[1] * vx * vy >= T * T) continue;
      const double shift[2] = {-sx, -sy};  // the dart seen from cell j
      const std::uint16_t gone = covered_mask(std::uint32_t(j), d.q, d.r, d.m, shift);
      if (!gone) continue;
      if (par_) {
        std::atomic_ref<std::uint16_t> a(mask_[j]);
        if (a.load(std::memory_order_relaxed) & gone)
          a.fetch_and(std::uint16_t(~gone), std::memory_order_relaxed);
      } else {
        mask_[j] &= std::uint16_t(~gone);
      }
    }
  }
}

}  // namespace bbn::dart
