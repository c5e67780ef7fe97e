#pragma once
// A deterministic parallel reduction for accumulators too large to keep one per chunk (DDA
// histograms, spectrum matrices): chunks of work, fixed by the caller independently of the number
// of threads, run in parallel, each into a buffer of its own, and are merged into the result one
// at a time in chunk order. The result is exactly that of running the chunks one after the other,
// whatever the schedule or the number of threads (floating-point sums depend on their order; a
// per-thread accumulator, tbb::combinable or an auto-partitioned reduce, does not fix it).
#include <tbb/parallel_pipeline.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cstddef>
#include <memory>
#include <vector>

namespace bbn::detail {

/// work(c, buffer) for c = 0 … chunks − 1 in parallel (it must reset what it accumulates into: a
/// buffer from make() is reused by later chunks), then merge(c, buffer) in order of c, one at a
/// time. At most max_concurrency + 1 buffers exist at once.
template <class Buffer, class Make, class Work, class Merge>
void ordered_chunks(std::size_t chunks, Make&& make, Work&& work, Merge&& merge) {
  if (chunks == 0) return;
  // Chunk c enters when fewer than `tokens` chunks are in flight, and chunks leave in order (the
  // last filter is serial in order), so chunk c − tokens has left: slot c % tokens is free.
  const std::size_t tokens =
      std::min(chunks, std::size_t(std::max(1, tbb::this_task_arena::max_concurrency())) + 1);
  std::vector<std::unique_ptr<Buffer>> slots(tokens);
  std::size_t next = 0;
  tbb::parallel_pipeline(
      tokens, tbb::make_filter<void, std::size_t>(tbb::filter_mode::serial_in_order,
                                                  [&](tbb::flow_control& fc) -> std::size_t {
                                                    if (next == chunks) {
                                                      fc.stop();
                                                      return 0;
                                                    }
                                                    return next++;
                                                  }) &
                  tbb::make_filter<std::size_t, std::size_t>(tbb::filter_mode::parallel,
                                                             [&](std::size_t c) {
                                                               auto& b = slots[c % tokens];
                                                               if (!b) b = make();
                                                               work(c, *b);
                                                               return c;
                                                             }) &
                  tbb::make_filter<std::size_t, void>(
                      tbb::filter_mode::serial_in_order,
                      [&](std::size_t c) { merge(c, *slots[c % tokens]); }));
}

}  // namespace bbn::detail
