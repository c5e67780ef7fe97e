#pragma once
// The planar run's culling (docs/ARCHITECTURE.md, "Dart throwing", "Culling without bias"): which
// sub-cells a conflicting sample surely covers, and the cells an adaptive sample's ball surely
// covers. Run's members, declared (with their comments) in planar_run.hpp; included by
// dart_throwing.cpp after it.
#include <algorithm>
#include <atomic>
#include <cmath>

#include "planar_run.hpp"

namespace bbn::dart {

template <int D>
std::uint16_t Run<D>::covered_mask(std::uint32_t c, const double* qe, float re, const float* me,
                                   const double shift[2], float ke) const {
  const int ix = int(c % P_.nx), iy = int(c / P_.nx);
  const double t = P_.adaptive ? conflict_threshold(P_.rule, re, P_.rmin[c]) : P_.r0;
  double t2 = t * t;
  if constexpr (D > 2) {
    add_feature_far2(c, qe, ke, -1.0, t2);  // t2 −= each term, as t2 += −term: the same floats
    if (t2 <= 0) return 0;
  }
  const double ex = qe[0] + shift[0], ey = qe[1] + shift[1];
  double ddx[5], ddy[5];
  for (int g = 0; g <= 4; ++g) {
    const double X = (ix + 0.25 * g) * P_.cx, Y = (iy + 0.25 * g) * P_.cy;
    ddx[g] = (ex - X) * (ex - X), ddy[g] = (ey - Y) * (ey - Y);
  }
  std::uint32_t in = 0;  // bit gy*5+gx: corner (gx, gy) of the 4×4 sub-grid inside the ball
  // The corners inside form, row by row, one run of columns (the ball is convex).
  if (me) {
    const float* u = &P_.mbound[std::size_t(c) * 3];
    const double qa = 0.5 * (double(me[0]) + u[0]), qb = 0.5 * (double(me[1]) + u[1]);
    const double qc = 0.5 * (double(me[2]) + u[2]);
    for (int gy = 0; gy <= 4; ++gy) {
      const double room = t2 - qc * ddy[gy];
      if (room <= 0) continue;
      const double vy = ey - (iy + 0.25 * gy) * P_.cy;
      std::uint32_t row = 0;
      for (int gx = 0; gx <= 4; ++gx) {
        const double vx = ex - (ix + 0.25 * gx) * P_.cx;
        row |= std::uint32_t(qa * ddx[gx] + 2 * qb * vx * vy < room) << gx;
      }
      in |= row << (gy * 5);
    }
  } else {
    for (int gy = 0; gy <= 4; ++gy) {
      const double room = t2 - ddy[gy];
      if (room <= 0) continue;
      std::uint32_t row = 0;
      for (int gx = 0; gx <= 4; ++gx) row |= std::uint32_t(ddx[gx] < room) << gx;
      in |= row << (gy * 5);
    }
  }
  // Sub-cell (gx, gy) is covered when corners k, k+1, k+5, k+6 (k = 5gy+gx) all are.
  const std::uint32_t a = in & (in >> 1), b = a & (a >> 5);
  return std::uint16_t((b & 0xFu) | ((b >> 1) & 0xF0u) | ((b >> 2) & 0xF00u) |
                       ((b >> 3) & 0xF000u));
}

template <int D>
void Run<D>::cull_around(std::uint32_t c, const Dart& d) {
  const int ix = int(c % P_.nx), iy = int(c / P_.nx);
  const double tbox = conflict_threshold(P_.rule, d.r, P_.rnear[c]);
  if (aniso_) return cull_around_ellipse(c, d, tbox);
  const int kx = ceil_int(tbox / P_.cx), ky = ceil_int(tbox / P_.cy);
  const double X = d.q[0], Y = d.q[1];
  for (int dy = -ky; dy <= ky; ++dy) {
    int jy = iy + dy;
    double unused = 0;
    if (!wrap_axis(jy, P_.ny, P_.H, unused)) continue;
    const double y0 = (iy + dy) * P_.cy, y1 = y0 + P_.cy;
    const double fy = std::max(std::abs(y0 - Y), std::abs(y1 - Y));
    if (fy >= tbox) continue;
    for (int dx = -kx; dx <= kx; ++dx) {
      int jx = ix + dx;
      if (!wrap_axis(jx, P_.nx, P_.W, unused)) continue;
      const double x0 = (ix + dx) * P_.cx, x1 = x0 + P_.cx;
      const double fx = std::max(std::abs(x0 - X), std::abs(x1 - X));
      const double far2 = fx * fx + fy * fy;
      if (far2 >= tbox * tbox) continue;
      kill_if_covered(std::size_t(jy) * P_.nx + jx, d, [&] { return far2; });
    }
  }
}

}  // namespace bbn::dart
