#pragma once
// The wavefront schedule of the planar run's phases over bands of tile rows (dart/planar_run.hpp).
//
// Phase p of a round processes the tiles of one colour; a tile reads and writes only the cells of
// its own tile and of the 8 tiles around it, so phase p may run in a band of tile rows as soon as
// phase p − 1 is done in that band and the two next to it. The rounds are run as a wavefront over
// bands: at step s, phase p works in the band b(s, p), a few bands behind phase p − 1. The result
// is exactly that of running the phases one after the other over the whole grid (the schedule is
// an order of the same dependencies), but a band's cells stay in the caches for all the phases of
// a round, instead of every phase sweeping the whole grid (at N = 10⁶: 16 sweeps of ~30 MB per
// round). Bands processed at the same step are at least two bands apart, so their tiles never
// interact and they run concurrently.
//   plane: s = 2p + b, b ∈ [0, nb);
//   torus: s = 3p + ((b − p) mod nb): each phase starts one band further along, so that its
//     first band's neighbours across the seam are done (needs nb even and ≥ 6);
//   otherwise (few tile rows) one band: s = p, each phase over the whole grid.
// One thread runs the steps in order; threads run the same dependencies as tasks (run_graph), or,
// with fewer than 4 bands, each step's tiles in parallel.
#include <tbb/task_group.h>

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <utility>
#include <vector>

namespace bbn::dart {

class Wavefront {
 public:
  /// nty tile rows of t cell rows each, on the torus or not, for threads or not.
  void setup(int nty, int t, bool torus, bool parallel) {
    torus_ = torus;
    // Any band height gives the same result. One thread: bands as thin as possible (~2 cell rows),
    // whose working set stays in the core's own cache. Threads (run_graph): ~8 cell rows, tasks
    // of ~0.1 ms at N = 10⁶ (thinner ones cost more in scheduling than they gain).
    const int cell_rows = parallel ? 8 : 2;
    const int rows = std::max(1, (cell_rows + t - 1) / t);
    bands_ = std::max(1, nty / rows);
    if (torus) {
      bands_ &= ~1;
      if (bands_ < 6) bands_ = 1;
    }
    band_start_.resize(std::size_t(bands_) + 1);
    for (int b = 0; b <= bands_; ++b)
      band_start_[std::size_t(b)] = int(std::int64_t(b) * nty / bands_);
  }
  int bands() const { return bands_; }
  /// The tile rows [first, last) of band b.
  std::pair<int, int> rows(int b) const {
    return {band_start_[std::size_t(b)], band_start_[std::size_t(b) + 1]};
  }
  int step_count(int phases) const {
    if (bands_ == 1) return phases;
    return torus_ ? 3 * (phases - 1) + bands_ : 2 * (phases - 1) + bands_;
  }
  /// The band phase p works in at step s, or −1.
  int band_of(int s, int p) const {
    if (bands_ == 1) return s == p ? 0 : -1;
    if (torus_) {
      const int u = s - 3 * p;
      return u >= 0 && u < bands_ ? (u + p) % bands_ : -1;
    }
    const int b = s - 2 * p;
    return b >= 0 && b < bands_ ? b : -1;
  }

  /// With threads, the same dependencies drive the tasks directly instead of a step schedule:
  /// band b of phase p (`band(p, b)`) is spawned as soon as phase p − 1 is done in bands b − 1, b,
  /// b + 1 (cyclically on the torus). Two bands in flight at once are then either of the same
  /// phase (same colour: their tiles never interact) or two bands apart, so every pair of
  /// interacting (phase, band) items keeps the order of the phase-by-phase run and the result is
  /// the same as one thread's. No barrier between steps: a thread that is slowed down (a shared
  /// vCPU) holds up only the bands that depend on it, and a finished band's successors run on the
  /// same thread while its cells are still in that core's cache.
  template <class Band>
  void run_graph(int phases, Band&& band) const {
    const int nb = bands_;
    auto neighbours = [&](int b, int* out) {  // the distinct bands b − 1, b, b + 1
      int n = 0;
      for (int d = -1; d <= 1; ++d) {
        int j = b + d;
        if (j < 0 || j >= nb) {
          if (!torus_) continue;
          j = (j + nb) % nb;
        }
        if (std::find(out, out + n, j) == out + n) out[n++] = j;
      }
      return n;
    };
    std::vector<std::atomic<int>> pending(std::size_t(phases) * nb);
    for (int b = 0; b < nb; ++b) {
      int nbs[3];
      const int n = neighbours(b, nbs);
      for (int p = 1; p < phases; ++p) pending[std::size_t(p) * nb + b].store(n);
    }
    tbb::task_group tg;
    std::function<void(int, int)> run_band = [&](int p, int b) {
      band(p, b);
      if (p + 1 == phases) return;
      int nbs[3];
      const int n = neighbours(b, nbs);
      for (int i = 0; i < n; ++i)
        if (pending[std::size_t(p + 1) * nb + nbs[i]].fetch_sub(1) == 1) {
          const int next = nbs[i];
          tg.run([&run_band, p, next] { run_band(p + 1, next); });
        }
    };
    for (int b = 0; b < nb; ++b) tg.run([&run_band, b] { run_band(0, b); });
    tg.wait();
  }

 private:
  bool torus_ = false;
  int bands_ = 1;
  std::vector<int> band_start_;
};

}  // namespace bbn::dart
