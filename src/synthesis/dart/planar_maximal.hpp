#pragma once
// Maximal dart throwing (issue 19; docs/ARCHITECTURE.md, "Maximal dart throwing"): after the
// rounds have run until no cell is live (or no round places a sample), an exhaustive pass over the
// gaps makes the set maximal at a stated resolution h (lifted position units). Run's members,
// declared in planar_run.hpp; included by dart_throwing.cpp after it.
//
// * Candidates: every sub-cell not known covered, that is still live at the end of the rounds or
//   live when its cell was killed by the failure limit (Run::parked_). A covered sub-cell (its
//   bit cleared by covered_mask, the cover table or a cull) is wholly inside one sample's
//   conflict region and holds no point of M that could take a sample.
// * A candidate sub-cell is cut into a k × k lattice of boxes of side ≤ h (clipped to the
//   domain). Each box's centre is tested with the run's exact accept test (the same test the
//   rounds use: accept_any). A covered centre is done. An uncovered one is a gap: a few uniform
//   darts in the box, the first accepted one is placed (insert, as in the rounds, so that every
//   later test sees it); if none is, or the centre is still uncovered after it (with features a
//   dart in the box can be far from the centre on M), the centre itself is placed: it conflicts
//   with nothing, by the test.
// * Order: cells in row-major order, one thread, each cell's darts from the stream (seed, cell).
//   The rounds' result does not depend on the thread count, so neither does the pass's.
// Guarantee: when the pass ends every lattice point (box centre) is covered, by a sample placed
// before or after its test (samples are never removed), so no point of M is farther from a sample
// than its conflict threshold plus its lifted distance to the nearest lattice point (σv = ∞:
// at most h·√2/2).
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "planar_run.hpp"

namespace bbn::dart {

template <int D>
void Run<D>::gap_pass() {
  const std::size_t cells = mask_.size();
  const double h = maximal_h_;
  // The leaf lattice of a sub-cell: k per axis, side ≤ h.
  const int kx = std::max(1, ceil_int(0.25 * P_.cx / h)),
            ky = std::max(1, ceil_int(0.25 * P_.cy / h));
  const double bx = 0.25 * P_.cx / kx, by = 0.25 * P_.cy / ky;
  for (std::size_t c = 0; c < cells; ++c) {
    const std::uint16_t m = std::uint16_t(mask_[c] | parked_[c]);
    if (!m) continue;
    const auto cell = std::uint32_t(c);
    SplitMix rng = SplitMix::stream(P_.seed, 0x6A9ULL, c);
    const int ix = int(c % P_.nx), iy = int(c / P_.nx);
    std::uint16_t todo = m;
    for (int sub = 0; sub < 16; ++sub) {
      if (!(todo >> sub & 1)) continue;
      // σv = ∞, one radius: a sample in the cell covers all of it (its diagonal is r).
      if (fast_ && cellq_[c] != kEmptyCell) break;
      const double sx = (ix + (sub & 3) * 0.25) * P_.cx, sy = (iy + (sub >> 2) * 0.25) * P_.cy;
      for (int j = 0; j < ky && (todo >> sub & 1); ++j)
        for (int i = 0; i < kx && (todo >> sub & 1); ++i) {
          const double x0 = sx + i * bx, y0 = sy + j * by;
          if (x0 >= P_.W || y0 >= P_.H) continue;
          std::int32_t hit = -1;
          double shift[2] = {0, 0};
          gap_box(cell, sub, x0, y0, std::min(x0 + bx, P_.W), std::min(y0 + by, P_.H), rng, hit,
                  shift);
          // A covered centre names the sample that covers it: the sub-cells wholly inside its
          // conflict region (covered_mask, the culling's exact bound) need no more tests.
          if (hit >= 0) {
            const float re = P_.adaptive ? cols_.r(std::size_t(hit)) : float(P_.r0);
            const float* me = aniso_ ? cols_.m(std::size_t(hit)) : nullptr;
            todo &= std::uint16_t(~covered_mask(cell, cols_.q(std::size_t(hit)), re, me, shift));
          }
        }
    }
  }
}

template <int D>
bool Run<D>::gap_box(std::uint32_t c, int sub, double x0, double y0, double x1, double y1,
                     SplitMix& rng, std::int32_t& hit, double shift[2]) {
  // The dart at (X, Y), or false where M has no dart mass (a zero of the density).
  auto at = [&](double X, double Y, Dart& d) {
    std::size_t pix = 0;
    if (P_.density || P_.adaptive) pix = P_.pixel_index(X, Y);
    if (P_.density && !(P_.density[pix] > 0)) return false;
    evaluate(X, Y, pix, d);
    return true;
  };
  auto place = [&](const Dart& d) {
    reserve(1);
    std::size_t placed = 0;
    insert(c, d, placed);
    if (fast_)
      count_ += placed;
    else if (par_)
      count_ = atomic_count_.load();
    if (D == 2 && !aniso_) mask_[c] = 0;
    ++gap_samples_;
  };
  Dart centre;
  const double X = 0.5 * (x0 + x1), Y = 0.5 * (y0 + y1);
  if (!at(X, Y, centre) || !accept_any(c, sub, centre, hit, shift)) return false;
  std::int32_t unused = -1;
  double unused_shift[2];
  for (int t = 0; t < 4; ++t) {
    const std::uint64_t u = rng.next();
    const double ux = double(u >> 32) * 0x1.0p-32, uy = double(u & 0xFFFFFFFFu) * 0x1.0p-32;
    Dart d;
    const double dx = std::min(x0 + ux * (x1 - x0), std::nextafter(x1, x0));
    const double dy = std::min(y0 + uy * (y1 - y0), std::nextafter(y1, y0));
    if (!at(dx, dy, d) || !accept_any(c, sub, d, unused, unused_shift)) continue;
    place(d);
    break;
  }
  if (accept_any(c, sub, centre, unused, unused_shift)) place(centre);
  hit = -1;
  return true;
}

}  // namespace bbn::dart
