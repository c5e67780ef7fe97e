#pragma once
// The planar run's culling with per-sub-cell feature ranges (docs/ARCHITECTURE.md, "Dart
// throwing", "Culling without bias"): after a rejected dart, the sub-cells the conflicting sample
// covers once each is given its own feature range instead of the cell's. Run's members, declared
// (with their comments) in planar_run.hpp; included by dart_throwing.cpp after it.
#include <algorithm>
#include <bit>

#include "planar_run.hpp"

namespace bbn::dart {

template <int D>
const double* Run<D>::subcell_bounds(std::uint32_t c) {
  if (!subfb_[c]) {
    auto& slot = (par_ ? subfb_pool_.local() : subfb_pool_serial_).emplace_back();
    float raw[kSubBound];
    plan_subcell_feature_bounds(P_, c, raw);
    // Scaled as a dart's feature is (the double product v·(1/σv), monotone in v): exact ends.
    const double iv = P_.metric.inv_sigma_v();
    for (int i = 0; i < kSubBound; ++i) slot[std::size_t(i)] = double(raw[i]) * iv;
    subfb_[c] = slot.data();
  }
  return subfb_[c];
}

template <int D>
std::uint16_t Run<D>::covered_by_subcells(std::uint32_t c, const double* qe, float re,
                                          const float* me, const double shift[2], unsigned open) {
  if (!open) return 0;
  const int ix = int(c % P_.nx), iy = int(c / P_.nx);
  const double t = P_.adaptive ? conflict_threshold(P_.rule, re, P_.rmin[c]) : P_.r0;
  const double T2 = t * t;
  // The spatial part at each sub-cell's farthest corner (the region is convex): squared distance,
  // separable (the farthest x and y apart), or, anisotropic, covered_mask's quadratic form at the
  // four corners. Only sub-cells the ball covers spatially can gain from a tighter feature range.
  const double ex = qe[0] + shift[0], ey = qe[1] + shift[1];
  double vx[5], vy[5];
  for (int g = 0; g <= 4; ++g) {
    vx[g] = ex - (ix + 0.25 * g) * P_.cx, vy[g] = ey - (iy + 0.25 * g) * P_.cy;
  }
  double far[16];
  unsigned cand = 0;
  if (!me) {
    double fx[4], fy[4];
    for (int g = 0; g < 4; ++g) {
      fx[g] = std::max(vx[g] * vx[g], vx[g + 1] * vx[g + 1]);
      fy[g] = std::max(vy[g] * vy[g], vy[g + 1] * vy[g + 1]);
    }
    for (int b = 0; b < 16; ++b) {
      far[b] = fx[b & 3] + fy[b >> 2];
      cand |= unsigned(far[b] < T2) << b;
    }
  } else {
    const float* u = &P_.mbound[std::size_t(c) * 3];
    const double qa = 0.5 * (double(me[0]) + u[0]), qb = 0.5 * (double(me[1]) + u[1]);
    const double qc = 0.5 * (double(me[2]) + u[2]);
    double e[25];
    for (int gy = 0; gy <= 4; ++gy)
      for (int gx = 0; gx <= 4; ++gx)
        e[gy * 5 + gx] = qa * vx[gx] * vx[gx] + 2 * qb * vx[gx] * vy[gy] + qc * vy[gy] * vy[gy];
    for (int b = 0; b < 16; ++b) {
      const int k = (b >> 2) * 5 + (b & 3);
      far[b] = std::max(std::max(e[k], e[k + 1]), std::max(e[k + 5], e[k + 6]));
      cand |= unsigned(far[b] < T2) << b;
    }
  }
  cand &= open;
  if (!cand) return 0;
  const double* sb = subcell_bounds(c);
  std::uint16_t gone = 0;
  for (; cand; cand &= cand - 1) {
    const int b = std::countr_zero(cand);
    double t2 = T2 - far[b];
    for (int k = 0; k < D - 2 && t2 > 0; ++k) {
      const double* r = sb + (b * (D - 2) + k) * 2;
      const double dv = std::max(qe[2 + k] - r[0], r[1] - qe[2 + k]);
      t2 -= dv * dv;
    }
    if (t2 > 0) gone |= std::uint16_t(1u << b);
  }
  return gone;
}

}  // namespace bbn::dart
