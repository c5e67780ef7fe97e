#pragma once
// The parts of bilateral dart throwing every lattice shares (the planar pixel lattice in
// dart_throwing.cpp, the surface lattice in dart_surface.cpp): the samples' store, the lifted-space
// columns with their exact conflict test, the pacing of rounds and the exact-N trimming.
//
// Columns. Every cell of a lattice is also a column of the lifted-space grid: its samples are kept
// in a list sorted by their principal feature coordinate w = a·v/σv (|a| = 1). Since
// |Δw| ≤ |Δv|/σv, the walk along a column skips every sample outside the window |Δw| < threshold:
// the feature part prunes the search instead of a positions-only grid that is "too conservative"
// (paper, §7). The test itself is the exact bilateral distance of Eq. 1 in R^D (no Jacobian
// approximation): P position coordinates, D − P feature coordinates, all in lifted units.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>
#include <random>
#include <vector>

#include "bbn/core/conflict.hpp"
#include "bbn/core/progress.hpp"
#include "bbn/core/rng.hpp"

namespace bbn::dart {

// std::vector without value-initialisation: big sample buffers are touched only as they fill.
template <class T>
struct NoInit : std::allocator<T> {
  using value_type = T;
  template <class U>
  struct rebind {
    using other = NoInit<U>;
  };
  NoInit() = default;
  template <class U>
  NoInit(const NoInit<U>&) {}
  template <class U, class... A>
  void construct(U* p, A&&... a) {
    if constexpr (sizeof...(A) == 0)
      ::new (static_cast<void*>(p)) U;
    else
      ::new (static_cast<void*>(p)) U(std::forward<A>(a)...);
  }
};
template <class T>
using Buffer = std::vector<T, NoInit<T>>;

/// A candidate sample: its lifted point, its principal feature coordinate, its radius, in an
/// anisotropic run its metric tensor M = J̇ᵀJ̇ (xx, xy, yy; domain/anisotropy_field.hpp) and, with
/// a σv map (domain/sigma_v_map.hpp), its squared feature weight k = 1/m² and kw = 1/√κ, κ the
/// lower bound (k + k_lo)/2 of the pair weight k̄ against any sample (∞ for κ = 0): the walk's
/// window is |Δw| < T·kw. (Six floats, 24 bytes after the doubles: 8 more than without k.)
template <int D>
struct Dart {
  double q[D];
  double w;
  float r;
  float k, kw;
  float m[3];
};

/// The samples placed so far and the columns they hang in (see the file comment).
template <int D, int P>
class Columns {
 public:
  struct Node {
    float w;  // the principal feature coordinate (lists are sorted by it)
    std::int32_t next;
  };

  /// `aniso`: the samples carry a metric tensor and the spatial part of the distance is the pair
  /// rule Δpᵀ (M + M')/2 Δp (planar lattices only, P = 2). `weighted`: a σv map, the samples carry
  /// k and the feature part is k̄·|Δq_v|², k̄ = (k + k')/2 (planar lattices only).
  void init(std::size_t cells, bool adaptive, ConflictRule rule, double r0, bool aniso = false,
            bool weighted = false) {
    head_.assign(cells, -1);
    adaptive_ = adaptive, rule_ = rule, r0_ = r0, aniso_ = aniso, weighted_ = weighted;
  }
  /// Room for `need` samples in all.
  void reserve(std::size_t need, std::size_t count) {
    if (q_.size() < need * D) {
      const std::size_t cap = std::max(need, count + count / 2 + 4096);
      q_.resize(cap * D);
      node_.resize(cap);
      if (adaptive_) r_.resize(cap);
      if (aniso_) m_.resize(cap * 3);
      if (weighted_) k_.resize(cap);
    }
  }
  /// Stores sample idx and links it into column c, in order of w.
  void link(std::uint32_t c, std::size_t idx, const Dart<D>& dart) {
    std::memcpy(&q_[idx * D], dart.q, sizeof(double) * D);
    node_[idx].w = float(dart.w);
    if (adaptive_) r_[idx] = dart.r;
    if (aniso_) std::memcpy(&m_[idx * 3], dart.m, sizeof(float) * 3);
    if (weighted_) k_[idx] = dart.k;
    std::int32_t* link = &head_[c];
    while (*link >= 0 && node_[std::size_t(*link)].w <= node_[idx].w)
      link = &node_[std::size_t(*link)].next;
    node_[idx].next = *link;
    *link = std::int32_t(idx);
  }

  /// One column's samples, seen shifted by `shift` (P coordinates: the torus image), against a
  /// dart. The list is sorted by w (kept as a float next to the link, one load a node; the window
  /// is widened by far more than the float's rounding, so it never skips a sample it should
  /// test). T bounds every threshold. On a conflict, `hit` is the sample. With a σv map the
  /// window is |Δw| < T·kw (k̄ ≥ κ, so a conflict needs κ·|Δq_v|² < T²; kw = ∞: no window).
  bool walk(std::size_t col, const double* shift, const Dart<D>& dart, double T,
            std::int32_t& hit) const {
    const double Tw = weighted_ ? T * double(dart.kw) : T;
    const double pad = (std::abs(dart.w) + Tw) * 1e-6;
    const double above = dart.w + Tw + pad, below = dart.w - Tw - pad;
    for (std::int32_t e = head_[col]; e >= 0;) {
      const Node nd = node_[std::size_t(e)];
      if constexpr (D > P) {
        if (nd.w >= above) break;  // sorted by w: nothing further can conflict
        if (nd.w <= below) {       // below the window
          e = nd.next;
          continue;
        }
      }
      const double* qe = &q_[std::size_t(e) * D];
      const double t = adaptive_ ? conflict_threshold(rule_, dart.r, r_[e]) : r0_;
      double d2 = 0;
      if constexpr (P == 2) {
        if (aniso_) {
          // The pair rule: (M + M')/2, bit for bit the isotropic sum when both are I.
          const float* me = &m_[std::size_t(e) * 3];
          const double dx = qe[0] + shift[0] - dart.q[0], dy = qe[1] + shift[1] - dart.q[1];
          const double a = 0.5 * (double(me[0]) + dart.m[0]), b = 0.5 * (double(me[1]) + dart.m[1]);
          const double c = 0.5 * (double(me[2]) + dart.m[2]);
          d2 = (a * dx * dx + c * dy * dy) + 2 * b * dx * dy;
        }
      }
      if (!(P == 2 && aniso_))
        for (int j = 0; j < P; ++j) {
          const double dd = qe[j] + shift[j] - dart.q[j];
          d2 += dd * dd;
        }
      if (weighted_) {
        // The pair's mean squared feature weight; k ≡ 1 gives the unweighted sum bit for bit.
        const double kbar = 0.5 * (double(k_[std::size_t(e)]) + double(dart.k));
        for (int j = P; j < D; ++j) {
          const double dd = qe[j] - dart.q[j];
          d2 += kbar * (dd * dd);
        }
      } else {
        for (int j = P; j < D; ++j) d2 += (qe[j] - dart.q[j]) * (qe[j] - dart.q[j]);
      }
      if (d2 < t * t) {
        hit = e;
        return true;
      }
      e = nd.next;
    }
    return false;
  }

  std::int32_t head(std::size_t c) const { return head_[c]; }
  std::int32_t next(std::int32_t e) const { return node_[std::size_t(e)].next; }
  const double* q(std::size_t e) const { return &q_[e * D]; }
  float r(std::size_t e) const { return r_[e]; }
  /// Sample e's metric tensor (anisotropic runs only).
  const float* m(std::size_t e) const { return &m_[e * 3]; }
  /// Sample e's squared feature weight k (σv-map runs only).
  float k(std::size_t e) const { return k_[e]; }
  bool aniso() const { return aniso_; }
  Buffer<double>& lifted() { return q_; }
  Buffer<float>& radii() { return r_; }

 private:
  std::vector<std::int32_t> head_;
  Buffer<Node> node_;
  Buffer<double> q_;
  Buffer<float> r_;
  Buffer<float> m_;  // anisotropic runs: M per sample (xx, xy, yy)
  Buffer<float> k_;  // σv-map runs: k per sample
  bool adaptive_ = false, aniso_ = false, weighted_ = false;
  ConflictRule rule_ = ConflictRule::Mean;
  double r0_ = 0;
};

/// Exact N: the excess of the last round is removed uniformly at random (removal never creates a
/// conflict), chosen among that round's samples listed in cell order (`last`, which does not
/// depend on the schedule or the number of threads). Returns the chosen entries of `last`.
inline std::vector<std::uint32_t> choose_excess(std::vector<std::uint32_t> last, std::size_t excess,
                                                std::uint64_t seed, std::size_t count) {
  Rng rng = Rng::stream(seed, 0x7121ULL, count);
  std::shuffle(last.begin(), last.end(), rng);
  last.resize(std::min(excess, last.size()));
  return last;
}

/// The pacing of rounds. A round gives every live cell its darts, in `subs` slices: each tile's
/// shuffled cells are cut into that many chunks and the colours take turns per chunk. One colour
/// at a time is what makes tiles independent, but a whole round per colour would imprint the
/// tile lattice on the spectrum (peaks at its frequency); per chunk, each colour's turn adds only
/// a small fraction of the samples and the imprint vanishes. The first rounds place most samples,
/// so they are the ones sliced finely. Later rounds add few samples but still visit every live
/// cell; up to four darts' worth of time per visit there cuts the visits (the same random process,
/// in coarser steps), sized from the last round's yield so that the final round does not overshoot
/// N by much (the excess is thrown away).
struct Pacing {
  static constexpr int kSub = 4;
  int subs = kSub;
  float rate = 1.f;  // darts per unit of live area and round
  void start_round(int round, std::size_t count, std::size_t prev_start, std::size_t target) {
    subs = round < 4 ? kSub : 1;
    if (round >= 4) {
      const double per_rate = double(count - prev_start) / double(rate);
      const double need = double(target - count);
      rate = per_rate > 0 ? float(std::clamp(1.25 * need / per_rate, 0.25, 16.0)) : 16.f;
    }
  }
  /// The round's phases: sub-major, the `colours` colours in a shuffled order per sub.
  template <int kColours>
  std::array<int, kColours * kSub> phase_colours(std::uint64_t seed, int round) const {
    std::array<int, kColours * kSub> colour{};
    for (int sub = 0; sub < subs; ++sub) {
      std::array<int, kColours> c{};
      for (int i = 0; i < kColours; ++i) c[std::size_t(i)] = i;
      SplitMix order_rng = SplitMix::stream(seed, 0xC0105ULL, std::uint64_t(round) * kSub + sub);
      for (int i = kColours - 1; i > 0; --i)
        std::swap(c[std::size_t(i)], c[order_rng.below(std::uint64_t(i) + 1)]);
      for (int ci = 0; ci < kColours; ++ci)
        colour[std::size_t(sub * kColours + ci)] = c[std::size_t(ci)];
    }
    return colour;
  }
};

/// The rounds of a run, the same on every lattice: each round gives every live cell its darts
/// (`round(round, phases, colours)`: kColours × pace.subs phases, the colour of each), until N
/// samples are placed (`count`, updated by the rounds) or no cell is live (`live`); then
/// `finish(first sample of the last round)` trims the excess and writes the output in cell order.
/// Returns false if the domain saturated first.
/// Rounds without a new sample after which a run counts as saturated (see run_rounds).
inline constexpr int kStallRounds = 64;

template <int kColours, class Round, class Finish>
bool run_rounds(Pacing& pace, std::uint64_t seed, std::size_t target, const std::size_t& count,
                const std::int64_t& live, Round&& round, Finish&& finish,
                const ProgressCallback& progress, int& rounds_out) {
  std::size_t round_start = 0, prev_start = 0, last_count = 0;
  int last_gain = 0;  // the last round that placed a sample
  for (int r = 0;; ++r) {
    if (count != last_count) last_count = count, last_gain = r;
    // Saturated: no live cell, or 64 rounds in a row without a single new sample anywhere (the
    // cells still live are slivers of so little dart mass that they would take thousands of
    // rounds to fail; a fill to saturation hit the 4000-round cap that way).
    if (live == 0 || r >= 4000 || r - last_gain >= kStallRounds) {
      rounds_out = r;
      finish(count);
      return false;
    }
    round_start = count;
    pace.start_round(r, count, prev_start, target);
    prev_start = count;
    round(r, kColours * pace.subs, pace.template phase_colours<kColours>(seed, r));
    report(progress, std::min(1.0, double(count) / double(target)));
    if (count >= target) {
      rounds_out = r + 1;
      break;
    }
  }
  finish(round_start);
  return true;
}

/// A run of failed darts in a row after which a cell is taken as covered (× its darts a round).
inline int failure_limit(int max_failures, float mass) {
  return std::min(60000, max_failures * std::max(1, int(mass)));
}

}  // namespace bbn::dart
