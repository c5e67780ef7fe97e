#pragma once
// The planar run's output (docs/ARCHITECTURE.md, "Exact N", "Threads, deterministically"): the
// excess of the last round trimmed, the samples written in cell order. Run's member, declared
// (with its comment) in planar_run.hpp; included by dart_throwing.cpp after it.
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

#include "planar_run.hpp"

namespace bbn::dart {

template <int D>
void Run<D>::finish(std::size_t round_start) {
  const std::size_t cells = std::size_t(P_.nx) * P_.ny;
  // Blocks of rows, for the parallel passes.
  const int rows = std::max(1, int(65536 / std::max(1, P_.nx)));
  const int blocks = (P_.ny + rows - 1) / rows;
  auto cell_range = [&](int blk) {
    const std::size_t c0 = std::size_t(blk) * rows * P_.nx;
    return std::pair{c0, std::min(cells, c0 + std::size_t(rows) * P_.nx)};
  };
  std::vector<char> dropped(fast_ ? 0 : count_, 0);
  if (count_ > target_) {
    std::vector<std::uint32_t> last;  // σv = ∞: the round's cells; otherwise its sample indices
    if (fast_) {
      last = std::move(round_cells_serial_);
      for (auto& v : round_cells_) last.insert(last.end(), v.begin(), v.end());
      tbb::parallel_sort(last.begin(), last.end());
    } else {
      std::vector<std::vector<std::uint32_t>> per{std::size_t(blocks)};
      tbb::parallel_for(0, blocks, [&](int blk) {
        const auto [c0, c1] = cell_range(blk);
        for (std::size_t c = c0; c < c1; ++c)
          for (std::int32_t e = cols_.head(c); e >= 0; e = cols_.next(e))
            if (std::size_t(e) >= round_start) per[std::size_t(blk)].push_back(std::uint32_t(e));
      });
      for (const auto& v : per) last.insert(last.end(), v.begin(), v.end());
    }
    for (std::uint32_t e :
         dart::choose_excess(std::move(last), count_ - target_, P_.seed, count_)) {
      if (fast_)
        cellq_[e] = kEmptyCell;
      else
        dropped[e] = 1;
    }
  }
  // Two passes over the blocks: count, then write at the block's prefix offset.
  std::vector<std::size_t> at(std::size_t(blocks) + 1, 0);
  auto each = [&](int blk, auto&& fn) {
    const auto [c0, c1] = cell_range(blk);
    for (std::size_t c = c0; c < c1; ++c) {
      if (fast_) {
        if (cellq_[c] != kEmptyCell && (fixed_cell_.empty() || !fixed_cell_[c]))
          fn(c, std::int32_t(-1));
      } else {
        for (std::int32_t e = cols_.head(c); e >= 0; e = cols_.next(e))
          if (!dropped[std::size_t(e)] && std::size_t(e) >= nfixed_) fn(c, e);
      }
    }
  };
  tbb::parallel_for(0, blocks, [&](int blk) {
    std::size_t n = 0;
    each(blk, [&](std::size_t, std::int32_t) { ++n; });
    at[std::size_t(blk) + 1] = n;
  });
  for (int b = 0; b < blocks; ++b) at[std::size_t(b) + 1] += at[std::size_t(b)];
  const std::size_t n = at[std::size_t(blocks)];
  Buffer<double> q(n * D);
  Buffer<float> r(P_.adaptive ? n : 0);
  const double Wmax = std::nextafter(P_.W, 0.0), Hmax = std::nextafter(P_.H, 0.0);
  tbb::parallel_for(0, blocks, [&](int blk) {
    std::size_t i = at[std::size_t(blk)];
    each(blk, [&](std::size_t c, std::int32_t e) {
      if (fast_) {
        // The stored offsets, within the test's guard of the dart (see setup_fast), kept
        // inside the domain.
        const std::uint32_t v = cellq_[c];
        const double x = double(c % P_.nx) * P_.cx + double(v & 0xFFFFu) * qsx_;
        const double y = double(c / P_.nx) * P_.cy + double(v >> 16) * qsy_;
        q[i * D] = std::min(x, Wmax), q[i * D + 1] = std::min(y, Hmax);
      } else {
        std::memcpy(&q[i * D], cols_.q(std::size_t(e)), sizeof(double) * D);
        if (P_.adaptive) r[i] = cols_.r(std::size_t(e));
      }
      ++i;
    });
  });
  out_q_ = std::move(q), out_r_ = std::move(r);
  count_ = n;
}

}  // namespace bbn::dart
