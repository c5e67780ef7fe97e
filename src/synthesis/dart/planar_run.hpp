#pragma once
// The planar lattice's run at one radius: darts thrown per cell of the plan in rounds over tiles
// of four parity colours, the σv = ∞ fast path (positions kept in the cells, cover table), the
// wavefront schedule, culling and the output in cell order. See dart_throwing.cpp's comment and
// docs/ARCHITECTURE.md, "Dart throwing".
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <tuple>
#include <vector>

#include "bbn/core/progress.hpp"
#include "bbn/core/raster.hpp"
#include "bbn/core/rng.hpp"
#include "columns.hpp"
#include "planar_plan.hpp"
#include "wavefront.hpp"

namespace bbn::dart {

// One run at a fixed radius. D is the lifted dimension (2 + feature channels in the metric).
template <int D>
class Run {
  static constexpr int kSub = dart::Pacing::kSub;  // chunks per round in the first rounds
  static constexpr int kChunk = 32;                // tiles per work item of a step
  dart::Pacing pace_;
  using Dart = dart::Dart<D>;

 public:
  Run(const Plan& P, std::size_t target, bool parallel) : P_(P), target_(target), par_(parallel) {
    const std::size_t cells = std::size_t(P.nx) * P.ny;
    aniso_ = P.aniso != nullptr;
    weighted_ = P.svmap != nullptr;
    if (!(D == 2 && !P.adaptive) || aniso_)
      cols_.init(cells, P.adaptive, P.rule, P.r0, aniso_, weighted_);
    fails_.assign(cells, 0);
    // Live quarter-cells (4×4 per cell): darts go only where a sample could still be placed. A
    // sub-cell outside the domain starts dead.
    mask_.resize(cells);
    std::atomic<bool> unit{!P.density};
    tbb::parallel_for(0, P.ny, [&](int iy) {
      bool row_unit = true;
      for (int ix = 0; ix < P.nx; ++ix) {
        const std::size_t c = std::size_t(iy) * P.nx + ix;
        std::uint16_t m = 0xFFFF;
        if ((ix + 1) * P.cx > P.W || (iy + 1) * P.cy > P.H) {
          m = 0;
          for (int b = 0; b < 16; ++b)
            if ((ix + (b & 3) / 4.0) * P.cx < P.W && (iy + (b >> 2) / 4.0) * P.cy < P.H)
              m |= std::uint16_t(1u << b);
        }
        if (!(P.mass[c] > 0)) m = 0;  // a cell is live while it has a live sub-cell
        row_unit = row_unit && P.mass[c] == 1.f;
        mask_[c] = m;
      }
      if (!row_unit) unit.store(false, std::memory_order_relaxed);
    });
    unit_mass_ = unit.load();
    // Tile-major order of the live cells: tile k owns order_[k·t², (k+1)·t²), live_[k] of them.
    const int t = P.t;
    order_.resize(std::size_t(P.ntx) * P.nty * t * t);
    live_.assign(std::size_t(P.ntx) * P.nty, 0);
    std::vector<std::array<std::int64_t, 2>> rows(std::size_t(P.nty));  // dart bound, live cells
    tbb::parallel_for(0, P.nty, [&](int ty) {
      auto& acc = rows[std::size_t(ty)];
      acc.fill(0);
      for (int tx = 0; tx < P.ntx; ++tx) {
        const std::size_t k = std::size_t(ty) * P.ntx + tx;
        std::uint32_t* o = order_.data() + k * t * t;
        int n = 0;
        for (int ly = 0; ly < t; ++ly)
          for (int lx = 0; lx < t; ++lx) {
            const int ix = tx * t + lx, iy = ty * t + ly;
            if (ix >= P.nx || iy >= P.ny) continue;
            const std::size_t c = std::size_t(iy) * P.nx + ix;
            if (mask_[c]) {
              o[n++] = std::uint32_t(c);
              acc[0] += dart_bound(std::uint32_t(c));
            }
          }
        live_[k] = std::uint32_t(n);
        acc[1] += n;
      }
    });
    for (const auto& acc : rows) {
      bound_ += acc[0];
      live_total_ += acc[1];
    }
    if (D > 2) {
      const double a = 1.0 / std::sqrt(double(D - 2));
      axis_.fill(a);
    }
    if (!P.adaptive) setup_columns();
    if (D == 2 && !P.adaptive && !aniso_) setup_fast();
    setup_bands();
  }

  // σv = ∞ with one radius: a cell holds at most one sample, so the sample's position lives in the
  // cell itself and a dart tests only the columns its sub-cell can reach (about 14 of the 5×5).
  void setup_fast();

  // One radius: per sub-cell, the columns a dart there can reach (their nearest point closer than
  // r), nearest first, so the test never visits the ~half of the 5×5 neighbourhood that is out of
  // reach, and most failing darts stop at the first columns.
  //
  // Anisotropic runs: a conflict needs |Δ| < r·reach (M̄ ⪰ L·I), so the columns within r·reach;
  // each dart then skips those outside its own ellipse's bounding box (accept_columns).
  // (Walking the dart's ellipse row by row instead, accept_ellipse, was measured slower even for
  // the rotating field k = 4, whose table holds 4× the columns: the nearest-first order lets most
  // failing darts stop at the first columns. An exact box-against-ellipse test per column instead
  // of the bounding box cost more than the walks it saved. docs/BENCHMARKS.md.)
  void setup_columns() {
    const double R = P_.r0 * P_.reach;
    reach_ = int(std::ceil(R / std::min(P_.cx, P_.cy)));
    const double r2 = R * R;
    std::vector<std::tuple<double, int, int>> order;
    for (int sub = 0; sub < 16; ++sub) {
      const double sx0 = (sub & 3) * 0.25 * P_.cx, sx1 = sx0 + 0.25 * P_.cx;
      const double sy0 = (sub >> 2) * 0.25 * P_.cy, sy1 = sy0 + 0.25 * P_.cy;
      for (int dy = -reach_; dy <= reach_; ++dy)
        for (int dx = -reach_; dx <= reach_; ++dx) {
          const double bx0 = dx * P_.cx, bx1 = bx0 + P_.cx, by0 = dy * P_.cy, by1 = by0 + P_.cy;
          const double gx = std::max({0.0, bx0 - sx1, sx0 - bx1});
          const double gy = std::max({0.0, by0 - sy1, sy0 - by1});
          // A margin: a dart's float-rounded position may lie a rounding step outside its sub-cell.
          if (gx * gx + gy * gy < r2 * (1 + 1e-6)) order.push_back({gx * gx + gy * gy, dx, dy});
        }
      // Nearest columns first: most darts fail, and they fail sooner.
      std::stable_sort(order.begin(), order.end(), [](const auto& a, const auto& b) {
        return std::get<0>(a) < std::get<0>(b);
      });
      for (const auto& [g, dx, dy] : order) {
        offsets_[sub].push_back({dx, dy});
        linear_[sub].push_back({std::ptrdiff_t(dy) * P_.nx + dx, dx * P_.cx, dy * P_.cy});
      }
      order.clear();
    }
  }

  // σv = ∞ with one radius: which sub-cells a conflicting sample covers depends only on where it
  // lies relative to the cell, so it is tabulated once over bins of 1/kLutRes of a sub-cell.
  // An entry holds the sub-cells covered for *every* position in its bin (the farthest corners of
  // the bin and the sub-cell within r): conservative, so culling still never removes a place a
  // sample could go. One lookup instead of the 25 corner tests of covered_mask().
  static constexpr int kLutRes = 16;
  void setup_cover_table();
  // A new sample's cover, applied at once to every cell around it (in place of each of them
  // finding out with darts of its own): one table lookup per neighbouring cell, the table index
  // shifting by a constant per cell offset. Same-colour tiles are at least r apart, so concurrent
  // tiles can only meet in a cell between them, where the AND is atomic (and commutes: the result
  // does not depend on the order).
  void setup_neighbours();
  void cover_neighbours(std::uint32_t c, const double* q);

  // Samples are stored as 16-bit fixed-point offsets from their cell's corner, 4 bytes a cell (a
  // quarter of the memory traffic of doubles: at N = 10⁶ the test waits on memory); the test
  // reconstructs each neighbour's position from its column's corner and compares against a
  // radius padded by the quantisation error (guard2_).
  static constexpr std::uint32_t kEmptyCell = 0xFFFFFFFFu;
  static constexpr double kQuant = 65534;  // offsets 0..65534; 0xFFFF marks an empty cell
  std::uint32_t pack_offset(double fx, double fy) const {
    const auto qx = std::uint32_t(std::clamp(fx / qsx_ + 0.5, 0.0, kQuant));
    const auto qy = std::uint32_t(std::clamp(fy / qsy_ + 0.5, 0.0, kQuant));
    return qx | (qy << 16);
  }
  bool accept_uniform(std::uint32_t c, int sub, const Dart& dart) const;

  // Visits the columns sub-cell `sub` of cell c can reach (setup_columns), nearest first, until
  // fn returns true: fn(column, its corner relative to c's corner (x, y), torus shift (x, y)).
  template <class Fn>
  bool any_reachable_column(std::uint32_t c, int sub, Fn&& fn) const {
    const int ix = int(c % P_.nx), iy = int(c / P_.nx);
    if (ix >= reach_ && iy >= reach_ && ix < P_.nx - reach_ && iy < P_.ny - reach_) {
      for (const Offset& o : linear_[sub])
        if (fn(std::size_t(std::ptrdiff_t(c) + o.cell), o.x, o.y, 0.0, 0.0)) return true;
      return false;
    }
    for (const auto& [dx, dy] : offsets_[sub]) {
      int jx = ix + dx, jy = iy + dy;
      double sx = 0, sy = 0;
      if (jx < 0 || jx >= P_.nx || jy < 0 || jy >= P_.ny) {
        if (!P_.torus) continue;
        const int wx = Raster::wrap(jx, P_.nx), wy = Raster::wrap(jy, P_.ny);
        sx = double(jx - wx) / P_.nx * P_.W, sy = double(jy - wy) / P_.ny * P_.H;
        jx = wx, jy = wy;
      }
      if (fn(std::size_t(jy) * P_.nx + jx, dx * P_.cx, dy * P_.cy, sx, sy)) return true;
    }
    return false;
  }

  // Returns false if the domain saturated (no live cell left) before `target` samples.
  bool run(const ProgressCallback& progress, int& rounds_out) {
    auto round = [&](int r, int phases, const std::array<int, 4 * kSub>& colour) {
      reserve_round();
      round_cells_serial_.clear();
      for (auto& v : round_cells_) v.clear();
      if (par_ && wave_.bands() >= 4) {
        graph_round(r, phases, colour);
      } else {
        const int steps = wave_.step_count(phases);
        for (int s = 0; s < steps; ++s) step(r, s, phases, colour);
      }
    };
    return dart::run_rounds<4>(
        pace_, P_.seed, target_, count_, live_total_, round,
        [&](std::size_t start) {
          if (maximal_h_ > 0) gap_pass();
          finish(start);
        },
        progress, rounds_out);
  }

  /// Maximal runs (dart/planar_maximal.hpp): call before run(), with a target the rounds never
  /// reach; after the rounds, the gap pass makes the set maximal at resolution h (lifted units).
  void set_maximal(double h) {
    maximal_h_ = h;
    parked_.assign(mask_.size(), 0);
  }
  std::size_t gap_samples() const { return gap_samples_; }

  std::int64_t dart_bound(std::uint32_t c) const { return std::int64_t(P_.mass[c]) + 1; }
  // Bit counts and the j-th set bit of a 16-bit mask from byte tables (the build targets baseline
  // x86-64, without popcnt or pdep).
  struct ByteTables {
    std::array<std::uint8_t, 256> pop{};
    std::array<std::array<std::uint8_t, 8>, 256> select{};
    constexpr ByteTables() {
      for (int b = 0; b < 256; ++b)
        for (int i = 0; i < 8; ++i)
          if (b >> i & 1) select[b][pop[b]++] = std::uint8_t(i);
    }
  };
  static constexpr ByteTables kBytes{};
  static int popcount16(std::uint32_t x) { return kBytes.pop[x & 0xFF] + kBytes.pop[x >> 8]; }
  static int select16(std::uint32_t x, int j) {
    const int low = kBytes.pop[x & 0xFF];
    return j < low ? kBytes.select[x & 0xFF][j] : 8 + kBytes.select[x >> 8][j - low];
  }

  std::size_t attempts() const { return attempts_; }
  std::size_t count() const { return count_; }
  const Buffer<double>& lifted() const { return out_q_; }
  const Buffer<float>& radii() const { return out_r_; }
  /// Samples already placed (dart/planar_fixed.hpp): call once, before run().
  void place_fixed(const std::vector<Dart>& fixed);

 private:
  // Room for `more` samples (σv = ∞ stores none: see insert).
  void reserve(std::size_t more) {
    if (fast_) return;
    cols_.reserve(count_ + more, count_);
  }

  // The wavefront schedule (dart/wavefront.hpp): bands of tile rows.
  void setup_bands() { wave_.setup(P_.nty, P_.t, P_.torus, par_); }
  void reserve_round() { reserve(std::size_t(bound_.load())); }
  void step(int round, int s, int phases, const std::array<int, 4 * kSub>& colour) {
    work_.clear();
    for (int p = 0; p < phases; ++p) {
      const int b = wave_.band_of(s, p);
      if (b < 0) continue;
      const int c = colour[std::size_t(p)];
      const auto [y0, y1] = wave_.rows(b);
      for (int ty = y0 + ((y0 & 1) != (c >> 1)); ty < y1; ty += 2)
        for (int tx = c & 1; tx < P_.ntx; tx += 2 * kChunk)
          work_.push_back(std::uint64_t(p) << 48 | std::uint64_t(ty) << 24 | std::uint64_t(tx));
    }
    // One work item: up to kChunk tiles of phase p's colour in one tile row.
    auto one = [&](std::uint64_t w, std::size_t& placed) {
      const int p = int(w >> 48), ty = int(w >> 24 & 0xFFFFFF), tx0 = int(w & 0xFFFFFF);
      return row_tiles(round, p, ty, tx0, std::min(P_.ntx, tx0 + 2 * kChunk), placed);
    };
    if (!par_) {
      std::size_t att = 0, placed = 0;
      for (std::uint64_t w : work_) att += one(w, placed);
      count_ += placed;
      attempts_ += att;
      return;
    }
    std::atomic<std::size_t> att{0}, placed{0};
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, work_.size(), 1), [&](const auto& rg) {
      std::size_t a = 0, pl = 0;
      for (std::size_t i = rg.begin(); i != rg.end(); ++i) a += one(work_[i], pl);
      att += a, placed += pl;
    });
    settle(att.load(), placed.load());
  }

  // The tiles of phase p's colour in tile row ty, columns [tx0, tx1) (tx0 of that colour's
  // parity): the darts thrown. σv = ∞ counts its samples in `placed`; otherwise insert() takes
  // their indices.
  std::size_t row_tiles(int round, int p, int ty, int tx0, int tx1, std::size_t& placed) {
    std::size_t thrown = 0;
    for (int tx = tx0; tx < tx1; tx += 2) {
      const auto k = std::uint32_t(ty * P_.ntx + tx);
      if (live_[k]) thrown += tile(round, p / 4, p, k, placed);  // most are dead in late rounds
    }
    return thrown;
  }
  // After the threads' part of a round: the darts and samples they counted, the cells they retired.
  void settle(std::size_t thrown, std::size_t placed) {
    attempts_ += thrown;
    count_ = fast_ ? count_ + placed : atomic_count_.load();
    live_total_ -= live_atomic_removed_.exchange(0);
  }

  // With threads: the round's (phase, band) items as tasks (Wavefront::run_graph).
  void graph_round(int round, int phases, const std::array<int, 4 * kSub>& colour) {
    std::atomic<std::size_t> att{0}, placed{0};
    wave_.run_graph(phases, [&](int p, int b) {
      const int c = colour[std::size_t(p)];
      const auto [y0, y1] = wave_.rows(b);
      std::size_t a = 0, pl = 0;
      for (int ty = y0 + ((y0 & 1) != (c >> 1)); ty < y1; ty += 2)
        a += row_tiles(round, p, ty, c & 1, P_.ntx, pl);
      att += a, placed += pl;
    });
    settle(att.load(), placed.load());
  }

  // Processes chunk `sub` of the tile's live cells (shuffled at the round's first chunk, compacted
  // after its last); returns the darts thrown.
  std::size_t tile(int round, int sub, int order_in_round, std::uint32_t k, std::size_t& placed) {
    int n = live_[k];
    if (n == 0) return 0;
    std::uint32_t* o = order_.data() + std::size_t(k) * P_.t * P_.t;
    const auto un = unsigned(n), us = unsigned(sub);
    const int first = pace_.subs == 1 ? 0 : int(un * us / kSub);
    const int last = pace_.subs == 1 ? n : int(un * (us + 1) / kSub);
    std::size_t thrown = 0;
    if (first == last && sub != 0) {
      if (sub == pace_.subs - 1) compact(k, o, n);
      return 0;
    }
    SplitMix rng = SplitMix::stream(P_.seed, k, std::uint64_t(round) * 16 + order_in_round);
    if (sub == 0)
      for (int i = n - 1; i > 0; --i) std::swap(o[i], o[rng.below(i + 1)]);
    for (int i = first; i < last; ++i) {
      const std::uint32_t c = o[i];
      // At N = 10⁶ the grid is far larger than the caches and the loop waits on memory: fetch the
      // next cell's state and its neighbourhood rows while this cell is processed.
      if (i + 1 < last) prefetch_cell(o[i + 1]);
      if (!mask_[c]) continue;  // covered since the round began (by a neighbour's sample)
      const float m = unit_mass_ ? 1.f : P_.mass[c];
      // Darts ∝ the live part of the cell: the same process as throwing over the whole cell and
      // rejecting in its covered part, without the wasted darts.
      const float live = pace_.rate * m * float(popcount16(mask_[c])) * (1.f / 16.f);
      int darts = int(live);
      if (rng.uniform() < live - float(darts)) ++darts;
      for (int d = 0; d < darts && mask_[c]; ++d) {
        ++thrown;
        Dart dart;
        int sub = 0;
        if (!draw(c, rng, dart, sub)) continue;
        std::int32_t hit = -1;
        double hit_shift[2] = {0, 0};

        if (accept_any(c, sub, dart, hit, hit_shift)) {
          insert(c, dart, placed);
          fails_[c] = 0;
          // σv = ∞: a sample covers its cell (not an elongated one's).
          if (D == 2 && !aniso_) mask_[c] = 0;
        } else {
          const int limit = dart::failure_limit(P_.max_failures, m);
          if (++fails_[c] >= limit) {
            if (!parked_.empty()) parked_[c] = mask_[c];  // maximal: left to the gap pass
            mask_[c] = 0;
          } else if (hit >= 0) {
            const double* qe = cols_.q(std::size_t(hit));
            const float re = P_.adaptive ? cols_.r(std::size_t(hit)) : float(P_.r0);
            const float* me = aniso_ ? cols_.m(std::size_t(hit)) : nullptr;
            const float ke = weighted_ ? cols_.k(std::size_t(hit)) : 1.f;
            const std::uint16_t gone = covered_mask(c, qe, re, me, hit_shift, ke);
            mask_[c] &= std::uint16_t(~gone);
          }
        }
      }
    }
    if (sub == pace_.subs - 1) compact(k, o, n);
    return thrown;
  }

  // The exact test of the run for a dart in sub-cell `sub` of cell c (σv = ∞: no hit is needed,
  // its cover was applied when it was placed).
  bool accept_any(std::uint32_t c, int sub, const Dart& dart, std::int32_t& hit,
                  double shift[2]) const {
    if (fast_) return accept_uniform(c, sub, dart);
    return P_.adaptive ? accept(c, dart, hit, shift) : accept_columns(c, sub, dart, hit, shift);
  }

  void prefetch_cell(std::uint32_t c) const {
    __builtin_prefetch(&mask_[c]);
    if (!unit_mass_) __builtin_prefetch(&P_.mass[c]);
    if (!fast_) return;
    const std::ptrdiff_t nx = P_.nx, cells = std::ptrdiff_t(mask_.size());
    for (int dy = -reach_; dy <= reach_; ++dy) {
      const std::ptrdiff_t j = std::ptrdiff_t(c) + dy * nx - reach_;
      if (j >= 0 && j + 2 * reach_ < cells) {
        __builtin_prefetch(&cellq_[std::size_t(j)]);
        __builtin_prefetch(&cellq_[std::size_t(j + 2 * reach_)]);
      }
    }
  }

  // After a tile's last chunk of a round: dead cells leave its live list.
  void compact(std::uint32_t k, std::uint32_t* o, int n) {
    int kept = 0;
    std::int64_t freed = 0;
    for (int i = 0; i < n; ++i) {
      if (mask_[o[i]])
        o[kept++] = o[i];
      else
        freed += dart_bound(o[i]);
    }
    if (kept != n) {
      bound_ -= freed;
      live_[k] = kept;
      live_total_delta(n - kept);
    }
  }

  void live_total_delta(int removed) {
    if (par_)
      live_atomic_removed_ += removed;
    else
      live_total_ -= removed;
  }

  // A dart in one of the cell's live sub-cells, ∝ the density there (rejection sampling).
  bool draw(std::uint32_t c, SplitMix& rng, Dart& dart, int& sub) const {
    const int ix = int(c % P_.nx), iy = int(c / P_.nx);
    const float maxd = P_.density ? P_.maxd[c] : 1.f;
    const std::uint16_t mask = mask_[c];
    const int live = popcount16(mask);
    for (int tries = 0; tries < 64; ++tries) {
      // The j-th live sub-cell, j uniform.
      const int j = int(rng.below(std::uint64_t(live)));
      sub = mask == 0xFFFF ? j : select16(mask, j);
      // One draw for both coordinates: 32 bits each, 2⁻³² of a sub-cell.
      const std::uint64_t u = rng.next();
      const double ux = double(u >> 32) * 0x1.0p-32, uy = double(u & 0xFFFFFFFFu) * 0x1.0p-32;
      double X = (ix + ((sub & 3) + ux) * 0.25) * P_.cx;
      double Y = (iy + ((sub >> 2) + uy) * 0.25) * P_.cy;
      if (X >= P_.W || Y >= P_.H) continue;
      std::size_t pix = 0;
      if (P_.density || P_.adaptive) pix = P_.pixel_index(X, Y);
      if (P_.density && rng.uniform() * maxd >= P_.density[pix]) continue;
      evaluate(X, Y, pix, dart);
      return true;
    }
    return false;
  }
  // The dart at lifted position (X, Y) (pix: its pixel when there is a density or radius raster).
  void evaluate(double X, double Y, std::size_t pix, Dart& dart) const {
    dart.q[0] = X, dart.q[1] = Y;
    dart.w = 0;
    if constexpr (D > 2) {
      double v[4];
      P_.domain->feature(X * P_.metric.sigma_p, Y * P_.metric.sigma_p, v);
      const double iv = P_.metric.inv_sigma_v();
      for (int f = 0; f < D - 2; ++f) {
        dart.q[2 + f] = v[f] * iv;
        dart.w += axis_[f] * dart.q[2 + f];
      }
    }
    dart.r = P_.adaptive ? P_.r_pixel[pix] : float(P_.r0);
    if (aniso_) P_.metric_at(X, Y, dart.m);
    if (weighted_) set_weight(dart);
  }

  // σv map: the dart's k and its walk window factor kw = 1/√((k + k_lo)/2) (∞ when that is 0).
  void set_weight(Dart& dart) const {
    dart.k = P_.k_at(dart.q[0], dart.q[1]);
    const double kappa = 0.5 * (double(dart.k) + double(P_.k_lo));
    dart.kw = kappa > 0 ? float(1 / std::sqrt(kappa)) : std::numeric_limits<float>::infinity();
  }
  // The feature part of a culling bound: acc += sign · Σ (largest feature difference)² over the
  // channels of cell j from the lifted point qe, each term weighted with a σv map by the largest
  // pair weight (ke + khi_j)/2 (1 without a map: the unweighted floats, in the same order).
  void add_feature_far2(std::size_t j, const double* qe, float ke, double sign, double& acc) const {
    if constexpr (D > 2) {
      const float* b = &P_.fbound[j * (D - 2) * 2];
      const double kbar = weighted_ ? 0.5 * (double(ke) + double(P_.khi[j])) : 1.0;
      for (int k = 0; k < D - 2; ++k) {
        const double dv = std::max(qe[2 + k] - b[2 * k], b[2 * k + 1] - qe[2 + k]);
        acc += sign * (kbar * (dv * dv));
      }
    }
  }

  static int ceil_int(double x) {  // std::ceil is a library call without SSE4.1; x ≥ 0 here
    const int i = int(x);
    return i + int(double(i) < x);
  }

  // A neighbour's cell coordinate j along an axis of n cells and the given extent: wrapped on the
  // torus, `shift` set to the offset that carries a sample of the wrapped cell to its image next
  // to the dart (unchanged inside); false off a plane's edge.
  bool wrap_axis(int& j, int n, double extent, double& shift) const {
    if (j >= 0 && j < n) return true;
    if (!P_.torus) return false;
    const int wrapped = Raster::wrap(j, n);
    shift = double(j - wrapped) / n * extent;
    j = wrapped;
    return true;
  }

  // One column's samples against a dart (dart::Columns::walk), seen at the torus shift (sx, sy).
  bool walk_column(std::size_t col, double sx, double sy, const Dart& dart, double T,
                   std::int32_t& hit, double shift[2]) const {
    const double sh[2] = {sx, sy};
    if (!cols_.walk(col, sh, dart, T, hit)) return false;
    shift[0] = sx, shift[1] = sy;
    return true;
  }

  // One radius, with features: the exact test over the sub-cell's reachable columns (see
  // setup_columns), each walked in its window of the principal feature coordinate.
  bool accept_columns(std::uint32_t c, int sub, const Dart& dart, std::int32_t& hit,
                      double shift[2]) const {
    if (!aniso_)
      return !any_reachable_column(c, sub,
                                   [&](std::size_t col, double, double, double sx, double sy) {
                                     return walk_column(col, sx, sy, dart, P_.r0, hit, shift);
                                   });
    // Anisotropic: the columns within r·reach, those outside the bounding box of the dart's own
    // search ellipse (search_extent) skipped.
    const int ix = int(c % P_.nx), iy = int(c / P_.nx);
    const double fx = dart.q[0] - ix * P_.cx, fy = dart.q[1] - iy * P_.cy;
    double ex, ey;
    search_extent(dart, P_.r0, ex, ey);
    return !any_reachable_column(c, sub,
                                 [&](std::size_t col, double ox, double oy, double sx, double sy) {
                                   const double gx = std::max({0.0, ox - fx, fx - (ox + P_.cx)});
                                   const double gy = std::max({0.0, oy - fy, fy - (oy + P_.cy)});
                                   if (gx > ex || gy > ey) return false;
                                   return walk_column(col, sx, sy, dart, P_.r0, hit, shift);
                                 });
  }

  // Anisotropic runs: a conflict of the dart with a sample s under a threshold t ≤ T needs
  // Δᵀ M̄ Δ < T², and M̄ = (M(d) + M(s))/2 ⪰ Q = (M(d) + L·I)/2: Δ lies in the ellipse ΔᵀQΔ < T²,
  // whose bounding box has the half-sides T·√(Q_yy/det Q) and T·√(Q_xx/det Q) (padded). For
  // J̇ = I these are T itself.
  void search_ellipse(const Dart& d, double Q[3]) const;
  void search_extent(const Dart& d, double T, double& ex, double& ey) const;

  // The exact conflict test against every sample within reach. On a conflict, `hit` is the sample
  // and `shift` the torus image it was seen at.
  bool accept(std::uint32_t c, const Dart& dart, std::int32_t& hit, double shift[2]) const {
    const int ix = int(c % P_.nx), iy = int(c / P_.nx);
    const double T = P_.adaptive ? conflict_threshold(P_.rule, dart.r, P_.rnear[c]) : P_.r0;
    if (aniso_) return accept_ellipse(c, dart, T, hit, shift);
    const int kx = ceil_int(T / P_.cx), ky = ceil_int(T / P_.cy);
    const double T2 = T * T;
    const double fx = dart.q[0] - ix * P_.cx;  // the dart within its cell, in [0, cx)
    const double icx = 1 / P_.cx;
    const bool inside = ix >= kx && iy >= ky && ix + kx < P_.nx && iy + ky < P_.ny;
    auto walk = [&](std::size_t col, double sx, double sy) {
      return walk_column(col, sx, sy, dart, T, hit, shift);
    };
    for (int dy = -ky; dy <= ky; ++dy) {
      const double ylo = (iy + dy) * P_.cy;
      const double gy = std::max({0.0, ylo - dart.q[1], dart.q[1] - (ylo + P_.cy)});
      const double room = T2 - gy * gy;
      if (room <= 0) continue;
      // The columns of this row whose x-gap to the dart is at most the chord s (padded: a column
      // too many costs a look, a column too few would miss a conflict).
      const double sch = std::sqrt(room) * (1 + 1e-9) + 1e-12 * P_.cx;
      const int hi = std::min(kx, int((sch + fx) * icx));
      const int lo = -std::min(kx, int((sch - fx) * icx + 1));
      if (inside) {
        const std::size_t row = std::size_t(iy + dy) * P_.nx + ix;
        for (int dx = lo; dx <= hi; ++dx)
          if (walk(row + std::ptrdiff_t(dx), 0, 0)) return false;
        continue;
      }
      int jy = iy + dy;
      double sy = 0;
      if (!wrap_axis(jy, P_.ny, P_.H, sy)) continue;
      for (int dx = lo; dx <= hi; ++dx) {
        int jx = ix + dx;
        double sx = 0;
        if (!wrap_axis(jx, P_.nx, P_.W, sx)) continue;
        if (walk(std::size_t(jy) * P_.nx + jx, sx, sy)) return false;
      }
    }
    return true;
  }

  // accept() in an anisotropic run: the rows of columns the dart's search ellipse (search_ellipse)
  // reaches, in each the columns within the x-range of the ellipse over the row's y-band (a box
  // around it, padded): for a row at vertical gaps [y_lo, y_hi] from the dart, the ellipse's x at
  // height y is centred at −(Q_xy/Q_xx)·y with half-width √(Q_xx·T² − det·y²)/Q_xx, widest at the
  // y of the band nearest to the dart.
  bool accept_ellipse(std::uint32_t c, const Dart& dart, double T, std::int32_t& hit,
                      double shift[2]) const;

  // Which sub-cells of cell c lie inside the conflict ball of sample e (seen at `shift`) for any
  // dart they could throw? A sub-cell is covered when its farthest corner is inside the ball
  // spatially (the ball is convex) and, with features, with the largest feature difference the
  // cell can have from e's (from the cell's precomputed feature range) added: an exact bound, so
  // culling never removes a place a sample could still go; and no feature lookup is needed. Only
  // maximality depends on this test, never the no-conflict guarantee.
  //
  // Anisotropic runs (me = e's metric): the ball is the ellipse Δᵀ Q Δ < t² with Q = (M(e) + U)/2,
  // U the cell's upper bound of M (plan_metric_bounds), which contains every x of the cell whose
  // pair metric M̄(x, e) = (M(e) + M(x))/2 would put it in conflict; for J̇ = I the same floats as
  // the ball.
  //
  // σv map: the feature part weighted by the largest pair weight (k_e + khi)/2 of the cell
  // (add_feature_far2), k_e = ke the sample's k.
  std::uint16_t covered_mask(std::uint32_t c, const double* qe, float re, const float* me,
                             const double shift[2], float ke = 1.f) const;

  // Adaptive radii: a sample in a light region excludes hundreds of the small (r_min-sized) cells;
  // kill every cell its conflict ball surely covers — farthest corner inside, and with features the
  // cell's whole feature range too (an exact bound, no margin) — instead of letting each of them
  // find out with darts of its own. The ball never reaches a tile of the same colour, so
  // concurrent tiles can only meet in a cell between them, both writing "dead".
  void cull_around(std::uint32_t c, const Dart& d);

  // The end of both culls: a live cell j dies when the farthest point of it from d (far2(): its
  // squared spatial part, evaluated only for a live cell) with the cell's whole feature range added
  // lies inside d's threshold for the cell.
  template <class Far2>
  void kill_if_covered(std::size_t j, const Dart& d, Far2&& spatial_far2) {
    std::atomic_ref<std::uint16_t> m(mask_[j]);
    if (!m.load(std::memory_order_relaxed)) return;
    double far2 = spatial_far2();
    const double t = conflict_threshold(P_.rule, d.r, P_.rmin[j]);
    add_feature_far2(j, d.q, weighted_ ? d.k : 1.f, 1.0, far2);
    if (far2 < t * t) m.store(0, std::memory_order_relaxed);
  }

  // cull_around() in an anisotropic run: a cell is surely covered when its four corners lie in the
  // ellipse Δᵀ Q Δ < t² with Q = (M(d) + U)/2 (U the cell's upper bound of M; the region is
  // convex) and, with features, with the cell's whole feature range added. Candidates: the cells
  // within the bounding box of the search ellipse (search_extent), which contains that ellipse.
  void cull_around_ellipse(std::uint32_t c, const Dart& d, double tbox);

  // σv = ∞ with one radius, anisotropic: a new sample's cover applied at once to every cell its
  // search ellipse reaches (covered_mask of each, its own bound), as the isotropic fast path does
  // from its table, instead of each cell finding out with darts of its own (a cell may hold several
  // samples here, so it is not simply emptied). Concurrent tiles meet only in cells between them,
  // where the AND is atomic and commutes. (With features the cells are left to find out, as in the
  // isotropic run, whose samples J̇ = I reproduces; likewise with adaptive radii, culled by
  // cull_around.)
  void cover_around_ellipse(std::uint32_t c, const Dart& d);

  // σv = ∞: a cell holds at most one sample and its 16-bit offsets are the sample (see
  // accept_uniform), so nothing else is stored while darts are thrown: `placed` counts it, and the
  // round's new cells are listed for the final round's trimming (finish).
  void insert(std::uint32_t c, const Dart& dart, std::size_t& placed) {
    if (fast_) {
      const int ix = int(c % P_.nx), iy = int(c / P_.nx);
      cellq_[c] = pack_offset(dart.q[0] - ix * P_.cx, dart.q[1] - iy * P_.cy);
      cover_neighbours(c, dart.q);
      (par_ ? round_cells_.local() : round_cells_serial_).push_back(c);
      ++placed;
      return;
    }
    const std::size_t idx = par_ ? atomic_count_.fetch_add(1) : count_++;
    if (D == 2 && aniso_ && !P_.adaptive)
      cover_around_ellipse(c, dart);
    else if (P_.adaptive)
      cull_around(c, dart);
    cols_.link(c, idx, dart);
  }

  // The output, in cell order (row-major; within a cell, its list order), which does not depend
  // on the schedule or the number of threads; then exactly `target` samples: the excess of the
  // last round is removed uniformly at random (removal never creates a conflict), chosen among
  // that round's samples listed in cell order.
  void finish(std::size_t round_start);
  // Maximal runs: the exhaustive pass over the sub-cells not known covered
  // (dart/planar_maximal.hpp)
  void gap_pass();
  bool gap_box(std::uint32_t c, int sub, double x0, double y0, double x1, double y1, SplitMix& rng,
               std::int32_t& hit, double shift[2]);
  double maximal_h_ = 0;
  std::vector<std::uint16_t> parked_;  // maximal: the live sub-cells of cells the failures killed
  std::size_t gap_samples_ = 0;

  const Plan& P_;
  std::size_t target_;
  bool par_;
  dart::Columns<D, 2> cols_;
  Buffer<double> out_q_;  // the output (finish): lifted points and radii in cell order
  Buffer<float> out_r_;
  std::atomic<std::int64_t> bound_{0};  // darts the live cells can still throw in a round
  tbb::enumerable_thread_specific<std::vector<std::uint32_t>> round_cells_;
  std::vector<std::uint32_t> round_cells_serial_;
  std::vector<std::uint16_t> fails_, mask_;
  std::vector<std::uint32_t> order_, live_;
  Wavefront wave_;
  std::vector<std::uint64_t> work_;  // a step's items: (phase, tile row, first tile column)
  std::array<double, 4> axis_{};
  bool fast_ = false;
  bool aniso_ = false;      // an anisotropic run (Plan::aniso)
  bool weighted_ = false;   // a σv map (Plan::svmap)
  bool unit_mass_ = false;  // every cell has mass 1 (σv = ∞ on the torus): no need to read it
  int reach_ = 2;
  struct Offset {
    std::ptrdiff_t cell;
    double x, y;  // the column's corner relative to the dart's cell
  };
  std::vector<std::uint32_t> cellq_;
  double guard2_ = 0, qsx_ = 0, qsy_ = 0;
  std::vector<std::uint16_t> cover_lut_;
  double lut_lo_ = 0;
  int lut_n_ = 0;
  struct Neighbour {
    int dx, dy;
    std::ptrdiff_t cell, lut;
  };
  std::vector<Neighbour> neighbours_;
  std::array<std::vector<std::array<int, 2>>, 16> offsets_;
  std::array<std::vector<Offset>, 16> linear_;
  std::size_t count_ = 0, attempts_ = 0;
  // Fixed samples (planar_fixed.hpp): how many (the first indices), their cells with σv = ∞, and
  // there the second and later ones of a cell, which the cell cannot hold (sorted by cell).
  std::size_t nfixed_ = 0;
  std::vector<std::uint8_t> fixed_cell_, extra_cell_;
  struct Extra {
    std::uint32_t cell;
    double x, y;
  };
  std::vector<Extra> extra_;
  bool conflicts_extra(std::uint32_t c, int sub, const Dart& dart) const;
  void cover_fixed(std::uint32_t c, const Dart& d);
  std::atomic<std::size_t> atomic_count_{0};
  std::atomic<std::int64_t> live_atomic_removed_{0};
  std::int64_t live_total_ = 0;
};

}  // namespace bbn::dart
