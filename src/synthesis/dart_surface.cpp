// Bilateral dart throwing on a surface (paper, Section 6.2): the same thrower as on the plane — the
// lifted-space columns and their exact test, the pacing of rounds, the exact-N trimming
// (dart/columns.hpp), culling by exact bounds and a deterministic colour schedule — over a lattice
// of cubes in R³ instead of the plane's squares.
//
// * Lattice. Cubes of side c = r (lifted units), so that a dart's conflicts lie in the 27 cubes
//   around its own; only the cubes the surface passes through exist (a sorted list, with the 26
//   neighbours of each looked up once). Each cube is split into 4×4×4 sub-cubes whose live bits
//   (a 64-bit mask) say where a sample could still go, as the plane's 4×4 sub-squares do.
// * Pieces. The domain's pieces (small triangles of the refined mesh, or the points of a cloud)
//   each belong to one cube, the one holding the centre of its box; cubes are at least as wide as
//   any piece, so a piece lies within its owner and the owner's 26 neighbours. A cube draws its
//   darts from its own pieces: one ∝ its lifted mass, a point on it uniformly (barycentric:
//   uniform on the piecewise-linear lifted triangle, Eq. 2), kept if the sub-cube it lands in —
//   in the owner or a neighbour — is live. Every piece is drawn from by exactly one cube at the
//   rate of its mass, so the darts are uniform on the lifted manifold with no clipping of
//   triangles against cubes; the sample is stored in the cube it lies in. Tiles are 3 cubes wide
//   so that what a tile's darts read (2 cubes around it) and write (1 around it) never meets
//   what another tile of its colour touches.
// * Culling: after a failed dart, the sub-cubes whose every point (corners, and the cube's whole
//   range of normals) lies inside the conflicting sample's ball are dead: an exact bound, so
//   culling never removes a place a sample could still go.
// * Parallelism: tiles of 3×3×3 cubes, eight parity colours; tiles of one colour are at least one
//   tile apart and never interact, so each phase processes one colour's tiles
//   concurrently. Every random draw comes from a stream seeded by (seed, round, phase, tile) and
//   the output is in cube order: the result does not depend on the number of threads.
#include <fmt/format.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <chrono>
#include <cmath>
#include <limits>

#include "bbn/core/error.hpp"
#include "bbn/core/rng.hpp"
#include "bbn/domain/surface_domain.hpp"
#include "bbn/synthesis/dart_throwing.hpp"
#include "dart/columns.hpp"
#include "dart/driver.hpp"

namespace bbn {

namespace {

constexpr int kP = 3;        // position coordinates
constexpr int kNbr = 27;     // a cube and its 26 neighbours
constexpr int kTile = 3;     // cubes per tile side
constexpr int kSlots = 32;   // key = tile · kSlots + slot (27 used)
constexpr int kColours = 8;  // tile parities

// Everything about a run at one radius that does not change while darts are thrown.
struct SurfacePlan {
  const SurfaceDomain* domain = nullptr;
  BilateralMetric metric;
  bool features = false;  // σv finite: normals in the lifted point
  double r0 = 0, c = 0;   // radius, cube side (lifted units)
  double lo[3] = {0, 0, 0};
  std::int64_t n[3] = {0, 0, 0};   // cubes per axis
  std::int64_t nt[3] = {0, 0, 0};  // tiles per axis
  std::uint64_t seed = 1;
  int max_failures = 48;
  // Pieces: their lifted masses and boxes (lo x, y, z, hi x, y, z in lifted units), computed once
  // for every radius a run tries.
  std::vector<double> piece_mass;
  std::vector<std::array<double, 6>> piece_box;
  // Cubes, in tile-major order (the output order).
  std::vector<std::uint64_t> key;               // tile · kSlots + local slot
  std::vector<std::array<std::int32_t, 3>> at;  // integer coordinates
  std::vector<std::uint32_t> first;             // per cube (+1): the pieces it owns, in `pieces`
  std::vector<std::uint32_t> pieces;            // piece indices, by owner
  std::vector<double> cdf;                      // per owned piece: cumulative mass in its owner
  std::vector<float> geometry;                  // per owned piece: 3 corners, 3 corner normals
  std::vector<float> mass;                      // per cube: darts a round (owned mass / c²)
  std::vector<std::uint64_t> mask0;             // per cube: sub-cubes the pieces meet
  std::vector<float> fbound;                    // per cube, per normal component: lo, hi of n/σv
  std::vector<std::int32_t> nbr;                // per cube: kNbr neighbour cubes (−1: none)
  // Tiles: per colour, the non-empty tiles (first cube, cube count).
  std::array<std::vector<std::array<std::uint32_t, 2>>, kColours> tiles;
};

std::uint64_t tile_key(const SurfacePlan& P, std::int64_t x, std::int64_t y, std::int64_t z) {
  const std::int64_t tx = x / kTile, ty = y / kTile, tz = z / kTile;
  const std::int64_t tile = (tz * P.nt[1] + ty) * P.nt[0] + tx;
  const int slot = int(((z % kTile) * kTile + (y % kTile)) * kTile + (x % kTile));
  return std::uint64_t(tile) * kSlots + std::uint64_t(slot);
}

// The cubes the pieces meet, each piece listed in all of them; the cube's masses, sub-cube masks,
// normal bounds and neighbours.
void plan_cubes(SurfacePlan& P) {
  const SurfaceDomain& dom = *P.domain;
  const std::size_t np = dom.piece_count();
  const double ic = 1 / P.c;
  const int corners = dom.is_cloud() ? 1 : 3;
  // Per piece, its box of cubes.
  std::vector<std::array<std::int32_t, 6>> box(np);
  std::vector<std::uint64_t> count(np);
  tbb::parallel_for(std::size_t(0), np, [&](std::size_t i) {
    std::array<std::int32_t, 6> b{};
    for (int k = 0; k < 3; ++k) {
      const double lo = P.piece_box[i][std::size_t(k)], hi = P.piece_box[i][std::size_t(k) + 3];
      b[std::size_t(k)] = std::int32_t(std::floor((lo - P.lo[k]) * ic));
      b[std::size_t(k) + 3] = std::int32_t(std::floor((hi - P.lo[k]) * ic));
      b[std::size_t(k)] = std::clamp<std::int32_t>(b[std::size_t(k)], 0, std::int32_t(P.n[k] - 1));
      b[std::size_t(k) + 3] =
          std::clamp<std::int32_t>(b[std::size_t(k) + 3], 0, std::int32_t(P.n[k] - 1));
    }
    box[i] = b;
    count[i] = P.piece_mass[i] > 0
                   ? std::uint64_t(b[3] - b[0] + 1) * std::uint64_t(b[4] - b[1] + 1) *
                         std::uint64_t(b[5] - b[2] + 1)
                   : 0;
  });
  std::uint64_t total = 0;
  for (auto& x : count) {
    const std::uint64_t c = x;
    x = total;
    total += c;
  }
  if (total > (std::uint64_t(1) << 32))
    throw InputError("the surface's pieces are too large for this radius (refine the mesh)");
  std::vector<std::pair<std::uint64_t, std::uint32_t>> pairs(total);
  tbb::parallel_for(std::size_t(0), np, [&](std::size_t i) {
    if (!(P.piece_mass[i] > 0)) return;
    std::uint64_t o = count[i];
    const auto& b = box[i];
    for (std::int32_t z = b[2]; z <= b[5]; ++z)
      for (std::int32_t y = b[1]; y <= b[4]; ++y)
        for (std::int32_t x = b[0]; x <= b[3]; ++x)
          pairs[o++] = {tile_key(P, x, y, z), std::uint32_t(i)};
  });
  tbb::parallel_sort(pairs.begin(), pairs.end());
  // Cubes: the distinct keys.
  P.key.clear();
  std::vector<std::uint32_t> touched;  // per cube (+1): the pieces whose box meets it, in `pairs`
  for (std::size_t i = 0; i < pairs.size(); ++i)
    if (i == 0 || pairs[i].first != pairs[i - 1].first) {
      P.key.push_back(pairs[i].first);
      touched.push_back(std::uint32_t(i));
    }
  touched.push_back(std::uint32_t(pairs.size()));
  const std::size_t nc = P.key.size();
  // Owners: each piece belongs to the cube of its box's centre, which draws all of its darts.
  std::vector<std::pair<std::uint32_t, std::uint32_t>> owned;  // (cube, piece)
  owned.reserve(np);
  for (std::size_t i = 0; i < np; ++i) {
    if (!(P.piece_mass[i] > 0)) continue;
    const auto& b = box[i];
    // The centre's cube: the box spans at most two cubes per axis (c ≥ the pieces' extent).
    std::int64_t x[3];
    for (int k = 0; k < 3; ++k) {
      const double lo = P.piece_box[i][std::size_t(k)], hi = P.piece_box[i][std::size_t(k) + 3];
      x[k] = std::clamp<std::int64_t>(std::int64_t(std::floor((0.5 * (lo + hi) - P.lo[k]) * ic)),
                                      b[std::size_t(k)], b[std::size_t(k) + 3]);
    }
    const std::uint64_t k = tile_key(P, x[0], x[1], x[2]);
    owned.push_back({std::uint32_t(std::lower_bound(P.key.begin(), P.key.end(), k) - P.key.begin()),
                     std::uint32_t(i)});
  }
  std::sort(owned.begin(), owned.end());
  P.first.assign(nc + 1, 0);
  for (const auto& o : owned) ++P.first[o.first + 1];
  for (std::size_t c = 0; c < nc; ++c) P.first[c + 1] += P.first[c];
  P.pieces.resize(owned.size());
  P.cdf.resize(owned.size());
  P.geometry.resize(owned.size() * 18);
  P.at.resize(nc);
  P.mass.resize(nc);
  P.mask0.resize(nc);
  const int nf = P.features ? 3 : 0;
  P.fbound.assign(nc * std::size_t(2 * nf), 0.f);
  const double iv = P.metric.inv_sigma_v();
  tbb::parallel_for(std::size_t(0), nc, [&](std::size_t c) {
    const std::uint64_t tile = P.key[c] / kSlots;
    const int slot = int(P.key[c] % kSlots);
    const std::int64_t tx = std::int64_t(tile % std::uint64_t(P.nt[0]));
    const std::int64_t ty = std::int64_t(tile / std::uint64_t(P.nt[0]) % std::uint64_t(P.nt[1]));
    const std::int64_t tz = std::int64_t(tile / std::uint64_t(P.nt[0] * P.nt[1]));
    const std::array<std::int32_t, 3> a{std::int32_t(tx * kTile + slot % kTile),
                                        std::int32_t(ty * kTile + slot / kTile % kTile),
                                        std::int32_t(tz * kTile + slot / (kTile * kTile))};
    P.at[c] = a;
    double m = 0;
    std::uint64_t mask = 0;
    float flo[3] = {2, 2, 2}, fhi[3] = {-2, -2, -2};
    const double cube[3] = {P.lo[0] + a[0] * P.c, P.lo[1] + a[1] * P.c, P.lo[2] + a[2] * P.c};
    // The owned pieces: their cumulative mass, and a copy of their corners and corner normals in
    // this order (the darts read them in cube order, not scattered over the whole mesh).
    for (std::uint32_t j = P.first[c]; j < P.first[c + 1]; ++j) {
      const std::uint32_t i = owned[j].second;
      P.pieces[j] = i;
      m += P.piece_mass[i];
      P.cdf[j] = m;
      float* g = &P.geometry[std::size_t(j) * 18];
      for (int q = 0; q < 3; ++q)
        for (int k = 0; k < 3; ++k) {
          g[3 * q + k] = dom.corner(i, corners == 1 ? 0 : q)[k];
          g[9 + 3 * q + k] = dom.corner_normal(i, corners == 1 ? 0 : q)[k];
        }
    }
    for (std::uint32_t j = touched[c]; j < touched[c + 1]; ++j) {
      const std::uint32_t i = pairs[j].second;
      // Sub-cubes the piece's box meets.
      int s0[3], s1[3];
      for (int k = 0; k < 3; ++k) {
        const double lo = P.piece_box[i][std::size_t(k)], hi = P.piece_box[i][std::size_t(k) + 3];
        s0[k] = std::clamp(int(std::floor((lo - cube[k]) * 4 * ic)), 0, 3);
        s1[k] = std::clamp(int(std::floor((hi - cube[k]) * 4 * ic)), 0, 3);
      }
      for (int z = s0[2]; z <= s1[2]; ++z)
        for (int y = s0[1]; y <= s1[1]; ++y)
          for (int x = s0[0]; x <= s1[0]; ++x) mask |= std::uint64_t(1) << ((z * 4 + y) * 4 + x);
      if (nf) {
        float lo[3], hi[3];
        dom.normal_bounds(i, lo, hi);
        for (int k = 0; k < 3; ++k)
          flo[k] = std::min(flo[k], lo[k]), fhi[k] = std::max(fhi[k], hi[k]);
      }
    }
    P.mass[c] = float(m * ic * ic);
    P.mask0[c] = mask;
    for (int k = 0; k < nf; ++k) {
      P.fbound[c * 6 + std::size_t(2 * k)] = float(flo[k] * iv) - 1e-6f;
      P.fbound[c * 6 + std::size_t(2 * k) + 1] = float(fhi[k] * iv) + 1e-6f;
    }
  });
  // Neighbours: by binary search among the sorted keys (once per cube).
  P.nbr.assign(nc * kNbr, -1);
  tbb::parallel_for(std::size_t(0), nc, [&](std::size_t c) {
    const auto& a = P.at[c];
    int o = 0;
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx, ++o) {
          const std::int64_t x = a[0] + dx, y = a[1] + dy, z = a[2] + dz;
          if (x < 0 || y < 0 || z < 0 || x >= P.n[0] || y >= P.n[1] || z >= P.n[2]) continue;
          const std::uint64_t k = tile_key(P, x, y, z);
          const auto it = std::lower_bound(P.key.begin(), P.key.end(), k);
          if (it != P.key.end() && *it == k)
            P.nbr[c * kNbr + std::size_t(o)] = std::int32_t(it - P.key.begin());
        }
  });
  // Tiles by colour.
  for (auto& t : P.tiles) t.clear();
  for (std::size_t c = 0; c < nc;) {
    const std::uint64_t tile = P.key[c] / kSlots;
    std::size_t e = c;
    while (e < nc && P.key[e] / kSlots == tile) ++e;
    const auto& a = P.at[c];
    const int colour = ((a[0] / kTile) & 1) | ((a[1] / kTile) & 1) << 1 | ((a[2] / kTile) & 1) << 2;
    P.tiles[std::size_t(colour)].push_back({std::uint32_t(c), std::uint32_t(e - c)});
    c = e;
  }
}

template <int D>
class SurfaceRun {
  static constexpr int kSub = dart::Pacing::kSub;
  using Dart = dart::Dart<D>;
  static constexpr std::uint16_t kDead = 0xFFFF;  // fails_: the cube draws no more

 public:
  SurfaceRun(const SurfacePlan& P, std::size_t target, bool parallel)
      : P_(P), target_(target), par_(parallel) {
    const std::size_t nc = P.key.size();
    cols_.init(nc, false, ConflictRule::Mean, P.r0);
    mask_ = P.mask0;
    fails_.assign(nc, 0);
    pop0_.resize(nc);
    for (std::size_t c = 0; c < nc; ++c)
      pop0_[c] = std::uint8_t(std::max(1, std::popcount(mask_[c])));
    // A tile's drawing cubes (those owning pieces) first in its slice of order_.
    order_.resize(nc);
    live_.assign(nc, 0);
    for (const auto& list : P.tiles)
      for (const auto& t : list) {
        int n = 0;
        for (std::uint32_t c = t[0]; c < t[0] + t[1]; ++c)
          if (P.first[c + 1] > P.first[c]) order_[t[0] + std::uint32_t(n++)] = c;
        for (std::uint32_t c = t[0], k = std::uint32_t(n); c < t[0] + t[1]; ++c)
          if (P.first[c + 1] == P.first[c]) order_[t[0] + k++] = c;
        live_[t[0]] = n;
        live_total_ += n;
      }
    if constexpr (D > kP) axis_.fill(1 / std::sqrt(double(D - kP)));
    setup_columns();
  }

  // Per sub-cube, the neighbour cubes (0..26) a dart there can reach (their nearest point closer
  // than r), nearest first: most darts fail, and they fail sooner.
  void setup_columns() {
    const double r2 = P_.r0 * P_.r0, c = P_.c, s = c / 4;
    for (int sub = 0; sub < 64; ++sub) {
      const int sx = sub & 3, sy = sub >> 2 & 3, sz = sub >> 4;
      std::vector<std::pair<double, int>> order;
      int o = 0;
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx, ++o) {
            auto gap = [&](int d, int si) {
              const double a0 = si * s, a1 = a0 + s, b0 = d * c, b1 = b0 + c;
              return std::max({0.0, b0 - a1, a0 - b1});
            };
            const double gx = gap(dx, sx), gy = gap(dy, sy), gz = gap(dz, sz);
            const double g2 = gx * gx + gy * gy + gz * gz;
            if (g2 < r2 * (1 + 1e-6)) order.push_back({g2, o});
          }
      std::stable_sort(order.begin(), order.end());
      for (const auto& [g, oo] : order) reach_[std::size_t(sub)].push_back(std::uint8_t(oo));
    }
  }

  bool run(const ProgressCallback& progress, int& rounds_out) {
    auto round = [&](int r, int phases, const std::array<int, kColours * kSub>& colour) {
      // Room for every dart of the round to succeed (a cube throws at most ⌊rate·mass⌋ + 1).
      std::size_t bound = 0;
      for (std::size_t c = 0; c < fails_.size(); ++c)
        if (fails_[c] != kDead && P_.first[c + 1] > P_.first[c])
          bound += std::size_t(P_.mass[c] * pace_.rate) + 1;
      cols_.reserve(count_ + bound, count_);
      normals_.resize(std::max(normals_.size(), 3 * (count_ + bound)));
      for (int p = 0; p < phases; ++p) phase(r, p, colour[std::size_t(p)]);
    };
    return dart::run_rounds<kColours>(
        pace_, P_.seed, target_, count_, live_total_, round,
        [&](std::size_t start) { finish(start); }, progress, rounds_out);
  }

  std::size_t attempts() const { return attempts_; }
  std::size_t count() const { return count_; }
  const dart::Buffer<double>& lifted() const { return out_q_; }
  const dart::Buffer<double>& normals() const { return out_n_; }

 private:
  void phase(int round, int p, int colour) {
    const auto& list = P_.tiles[std::size_t(colour)];
    const int sub = p / kColours;
    if (!par_) {
      std::size_t placed = 0, thrown = 0;
      for (const auto& t : list) thrown += tile(round, sub, p, t, placed);
      attempts_ += thrown;
      count_ = atomic_count_.load();
      return;
    }
    std::atomic<std::size_t> thrown{0};
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, list.size(), 64), [&](const auto& rg) {
      std::size_t placed = 0, th = 0;
      for (std::size_t i = rg.begin(); i != rg.end(); ++i)
        th += tile(round, sub, p, list[i], placed);
      thrown += th;
    });
    attempts_ += thrown.load();
    count_ = atomic_count_.load();
    live_total_ -= live_removed_.exchange(0);
  }

  // Chunk `sub` of the tile's live cubes (shuffled at the round's first chunk, compacted after its
  // last), as on the plane (see dart::Pacing).
  std::size_t tile(int round, int sub, int order_in_round, const std::array<std::uint32_t, 2>& t,
                   std::size_t& placed) {
    std::uint32_t* o = order_.data() + t[0];
    const int n = live_count(t);
    if (n == 0) return 0;
    const auto un = unsigned(n), us = unsigned(sub);
    const int first = pace_.subs == 1 ? 0 : int(un * us / kSub);
    const int last = pace_.subs == 1 ? n : int(un * (us + 1) / kSub);
    std::size_t thrown = 0;
    if (first == last && sub != 0) {
      if (sub == pace_.subs - 1) compact(t, o, n);
      return 0;
    }
    SplitMix rng = SplitMix::stream(P_.seed, P_.key[t[0]] / kSlots,
                                    std::uint64_t(round) * 64 + order_in_round);
    if (sub == 0)
      for (int i = n - 1; i > 0; --i) std::swap(o[i], o[rng.below(std::uint64_t(i) + 1)]);
    for (int i = first; i < last; ++i) {
      const std::uint32_t c = o[i];
      if (fails_[c] == kDead) continue;
      const float m = P_.mass[c];
      // Darts ∝ the owned pieces' mass × the live share of the cube's sub-cubes (at least 1/16,
      // so that a cube whose own sub-cubes are covered still reaches its pieces' overhang).
      const float share = std::max(1.f / 16, float(std::popcount(mask_[c])) / float(pop0_[c]));
      const float live = pace_.rate * m * share;
      int darts = int(live);
      if (rng.uniform() < live - float(darts)) ++darts;
      const int limit = dart::failure_limit(P_.max_failures, m);
      for (int d = 0; d < darts; ++d) {
        ++thrown;
        Dart dart;
        double normal[3];
        int s = 0;
        std::int32_t g = -1, hit = -1;
        if (draw(c, rng, dart, normal, g, s) && accept(std::uint32_t(g), s, dart, hit)) {
          insert(std::uint32_t(g), dart, normal);
          ++placed;
          fails_[c] = 0;
          continue;
        }
        // No live place found in a few tries fails too: a cube whose pieces only reach covered
        // places dies after a run of them.
        if (++fails_[c] >= limit) {
          fails_[c] = kDead;
          break;
        }
        if (hit >= 0)
          mask_[std::size_t(g)] &= ~covered_mask(std::uint32_t(g), cols_.q(std::size_t(hit)));
      }
    }
    if (sub == pace_.subs - 1) compact(t, o, n);
    return thrown;
  }

  // The tile's live cubes are the first live_[tile] of its slice of order_.
  int live_count(const std::array<std::uint32_t, 2>& t) const { return live_[t[0]]; }
  void compact(const std::array<std::uint32_t, 2>& t, std::uint32_t* o, int n) {
    int kept = 0;
    for (int i = 0; i < n; ++i)
      if (fails_[o[i]] != kDead) o[kept++] = o[i];
    if (kept == n) return;
    live_[t[0]] = kept;
    if (par_)
      live_removed_ += n - kept;
    else
      live_total_ -= n - kept;
  }

  // A dart on one of cube c's pieces ∝ lifted mass: its lifted point, its normal, the cube g it
  // lies in (c or a neighbour) and its sub-cube there; false if that sub-cube is dead.
  bool draw(std::uint32_t c, SplitMix& rng, Dart& dart, double* normal, std::int32_t& g,
            int& sub) const {
    // Rejection: the first try that lands in a live sub-cube (uniform over the live places the
    // cube's pieces reach).
    for (int tries = 0; tries < 16; ++tries)
      if (draw_once(c, rng, dart, normal, g, sub)) return true;
    return false;
  }
  bool draw_once(std::uint32_t c, SplitMix& rng, Dart& dart, double* normal, std::int32_t& g,
                 int& sub) const {
    const std::uint32_t b = P_.first[c], e = P_.first[c + 1];
    const double u = rng.uniform() * P_.cdf[e - 1];
    std::uint32_t j = b;
    while (j + 1 < e && P_.cdf[j] <= u) ++j;
    double s = rng.uniform(), t = rng.uniform();
    if (s + t > 1) s = 1 - s, t = 1 - t;
    const float* x = &P_.geometry[std::size_t(j) * 18];
    const float* m = x + 9;
    const double ip = P_.metric.inv_sigma_p(), ic = 1 / P_.c;
    double len = 0;
    int off[3], si[3];
    const auto& a = P_.at[c];
    for (int k = 0; k < 3; ++k) {
      const double p = x[k] + s * (double(x[3 + k]) - x[k]) + t * (double(x[6 + k]) - x[k]);
      normal[k] = m[k] + s * (double(m[3 + k]) - m[k]) + t * (double(m[6 + k]) - m[k]);
      len += normal[k] * normal[k];
      dart.q[k] = p * ip;
      const double f = (dart.q[k] - P_.lo[k]) * ic;
      const double cell = std::floor(f);
      off[k] = int(cell) - a[std::size_t(k)];
      if (off[k] < -1 || off[k] > 1) return false;  // (cannot happen: c ≥ the pieces' extent)
      si[k] = std::min(3, int((f - cell) * 4));
    }
    g = P_.nbr[std::size_t(c) * kNbr +
               std::size_t((off[2] + 1) * 9 + (off[1] + 1) * 3 + off[0] + 1)];
    sub = (si[2] * 4 + si[1]) * 4 + si[0];
    if (g < 0 || !(mask_[std::size_t(g)] >> sub & 1)) return false;
    len = 1 / std::sqrt(len);
    for (int k = 0; k < 3; ++k) normal[k] *= len;
    dart.w = 0;
    if constexpr (D > kP) {
      const double iv = P_.metric.inv_sigma_v();
      for (int k = 0; k < 3; ++k) {
        dart.q[kP + k] = normal[k] * iv;
        dart.w += axis_[std::size_t(k)] * dart.q[kP + k];
      }
    }
    dart.r = float(P_.r0);
    return true;
  }

  bool accept(std::uint32_t c, int sub, const Dart& dart, std::int32_t& hit) const {
    static constexpr double kNoShift[kP] = {0, 0, 0};
    const std::int32_t* nb = &P_.nbr[std::size_t(c) * kNbr];
    for (std::uint8_t o : reach_[std::size_t(sub)]) {
      const std::int32_t j = nb[o];
      if (j >= 0 && cols_.walk(std::size_t(j), kNoShift, dart, P_.r0, hit)) return false;
    }
    return true;
  }

  // Which sub-cubes of cube c lie inside the conflict ball of sample qe for any dart they could
  // throw: the farthest corner inside the ball spatially, with the largest normal difference the
  // cube's pieces can have from qe's added (an exact bound).
  std::uint64_t covered_mask(std::uint32_t c, const double* qe) const {
    double t2 = P_.r0 * P_.r0;
    if constexpr (D > kP) {
      const float* b = &P_.fbound[std::size_t(c) * 6];
      for (int k = 0; k < 3; ++k) {
        const double dv = std::max(qe[kP + k] - b[2 * k], b[2 * k + 1] - qe[kP + k]);
        t2 -= dv * dv;
      }
      if (t2 <= 0) return 0;
    }
    const auto& a = P_.at[c];
    double dd[3][5];
    for (int k = 0; k < 3; ++k)
      for (int g = 0; g <= 4; ++g) {
        const double x = P_.lo[k] + (a[std::size_t(k)] + 0.25 * g) * P_.c;
        dd[k][g] = (qe[k] - x) * (qe[k] - x);
      }
    // Corners inside, layer by layer (bit gy·5 + gx of layer gz), then the sub-squares of each
    // layer whose four corners are inside, then the sub-cubes whose two layers both are.
    std::uint32_t sq[5];
    for (int gz = 0; gz <= 4; ++gz) {
      std::uint32_t in = 0;
      for (int gy = 0; gy <= 4; ++gy) {
        const double room = t2 - dd[2][gz] - dd[1][gy];
        if (room <= 0) continue;
        std::uint32_t row = 0;
        for (int gx = 0; gx <= 4; ++gx) row |= std::uint32_t(dd[0][gx] < room) << gx;
        in |= row << (gy * 5);
      }
      const std::uint32_t x = in & (in >> 1), y = x & (x >> 5);
      sq[gz] = (y & 0xFu) | ((y >> 1) & 0xF0u) | ((y >> 2) & 0xF00u) | ((y >> 3) & 0xF000u);
    }
    std::uint64_t m = 0;
    for (int gz = 0; gz < 4; ++gz) m |= std::uint64_t(sq[gz] & sq[gz + 1]) << (16 * gz);
    return m;
  }

  void insert(std::uint32_t c, const Dart& dart, const double* normal) {
    const std::size_t idx = atomic_count_.fetch_add(1);
    cols_.link(c, idx, dart);
    for (int k = 0; k < 3; ++k) normals_[3 * idx + std::size_t(k)] = normal[k];
  }

  // The output in cube order (within a cube, its list order); exactly `target` samples.
  void finish(std::size_t round_start) {
    const std::size_t nc = P_.key.size();
    std::vector<char> dropped(count_, 0);
    if (count_ > target_) {
      std::vector<std::uint32_t> last;
      for (std::size_t c = 0; c < nc; ++c)
        for (std::int32_t e = cols_.head(c); e >= 0; e = cols_.next(e))
          if (std::size_t(e) >= round_start) last.push_back(std::uint32_t(e));
      for (std::uint32_t e :
           dart::choose_excess(std::move(last), count_ - target_, P_.seed, count_))
        dropped[e] = 1;
    }
    out_q_.clear();
    out_n_.clear();
    for (std::size_t c = 0; c < nc; ++c)
      for (std::int32_t e = cols_.head(c); e >= 0; e = cols_.next(e)) {
        if (dropped[std::size_t(e)]) continue;
        out_q_.insert(out_q_.end(), cols_.q(std::size_t(e)), cols_.q(std::size_t(e)) + D);
        out_n_.insert(out_n_.end(), &normals_[3 * std::size_t(e)],
                      &normals_[3 * std::size_t(e)] + 3);
      }
    count_ = out_q_.size() / D;
  }

  const SurfacePlan& P_;
  std::size_t target_;
  bool par_;
  dart::Pacing pace_;
  dart::Columns<D, kP> cols_;
  dart::Buffer<double> normals_, out_q_, out_n_;
  std::vector<std::uint64_t> mask_;
  std::vector<std::uint16_t> fails_;
  std::vector<std::uint8_t> pop0_;  // live sub-cubes at the start
  std::vector<std::uint32_t> order_;
  std::vector<std::int32_t> live_;  // per tile, at its first cube: its live cubes (order_'s head)
  std::array<std::vector<std::uint8_t>, 64> reach_;
  std::array<double, 3> axis_{};
  std::size_t count_ = 0, attempts_ = 0;
  std::atomic<std::size_t> atomic_count_{0};
  std::atomic<std::int64_t> live_removed_{0};
  std::int64_t live_total_ = 0;
};

template <int D>
bool run_surface(const SurfacePlan& P, std::size_t target, bool parallel,
                 const ProgressCallback& progress, DartThrowingResult& out) {
  SurfaceRun<D> run(P, target, parallel);
  const bool reached = run.run(progress, out.rounds);
  out.attempts += run.attempts();
  const std::size_t n = run.count();
  SampleSet s(3, 3);
  s.positions.resize(3 * n);
  s.features.assign(run.normals().begin(), run.normals().end());
  const auto& q = run.lifted();
  for (std::size_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k)
      s.positions[3 * i + std::size_t(k)] = q[i * D + std::size_t(k)] * P.metric.sigma_p;
  out.samples = std::move(s);
  return reached;
}

}  // namespace

DartThrowingResult throw_darts(const SurfaceDomain& domain, const DartThrowingOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  dart::validate_options(opt);
  if (opt.maximal || opt.maximal_target > 0)
    throw InputError("maximal sampling is not on surfaces yet (planar domains only)");
  if (opt.importance)
    throw InputError("adaptive sampling (an importance field) is not available on surfaces yet");
  if (opt.fixed)
    throw InputError("fixed samples (options.fixed) are available on planar domains only");
  if (opt.anisotropy)
    throw InputError("anisotropic sampling (a J̇ field) is available on planar domains only");
  if (opt.sigma_v_map)
    throw InputError("a σv map (spatially varying σv) is available on planar domains only");
  SurfacePlan P;
  P.domain = &domain;
  P.metric = opt.metric;
  P.features = !opt.metric.spatial_only();
  P.seed = opt.seed;
  // A cube's tries include those that land in covered sub-cubes of its neighbours (its pieces
  // overhang them) and count as failures, where the plane's cells draw only in their live
  // sub-cells: with the plane's limit, cubes around the last live slivers died early and curved
  // meshes saturated near ρ 0.71–0.73 (bunny00, head, elephant at N = 10⁴: one restart each); 4×
  // fills them (no restart at ρ 0.73, fewer darts in all).
  P.max_failures = 4 * std::max(1, opt.max_failures);
  P.piece_mass = domain.lifted_masses(opt.metric);
  DartThrowingResult result;
  for (double m : P.piece_mass) result.lifted_area += m;
  result.weighted_area = result.lifted_area;
  if (!(result.lifted_area > 0)) throw InputError("the surface has no area to sample");
  if (domain.is_cloud() && opt.target_count > domain.piece_count())
    throw InputError(fmt::format(
        "the point cloud has {} points: it cannot give {} samples (subsampling keeps blue noise "
        "well below a quarter of the points)",
        domain.piece_count(), opt.target_count));
  // The lifted bounding box of the positions.
  double lo[3], hi[3];
  for (int k = 0; k < 3; ++k) lo[k] = std::numeric_limits<double>::max(), hi[k] = -lo[k];
  const int corners = domain.is_cloud() ? 1 : 3;
  P.piece_box.resize(domain.piece_count());
  tbb::parallel_for(std::size_t(0), domain.piece_count(), [&](std::size_t i) {
    auto& b = P.piece_box[i];
    for (int k = 0; k < 3; ++k) {
      b[std::size_t(k)] = std::numeric_limits<double>::max(),
      b[std::size_t(k) + 3] = -b[std::size_t(k)];
      for (int j = 0; j < corners; ++j) {
        const double x = domain.corner(i, j)[k] * opt.metric.inv_sigma_p();
        b[std::size_t(k)] = std::min(b[std::size_t(k)], x);
        b[std::size_t(k) + 3] = std::max(b[std::size_t(k) + 3], x);
      }
    }
  });
  double extent = 0;  // the largest side of a piece's box: cubes are at least this wide
  for (const auto& b : P.piece_box)
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], b[std::size_t(k)]), hi[k] = std::max(hi[k], b[std::size_t(k) + 3]);
      extent = std::max(extent, b[std::size_t(k) + 3] - b[std::size_t(k)]);
    }
  const std::size_t N = opt.target_count;
  double r0 = opt.radius > 0 ? opt.radius
                             : opt.rho_target * hexagonal_spacing(result.weighted_area, double(N));
  result.threads = dart::threads();
  for (;;) {
    P.r0 = r0;
    // A cube holds the conflicts of a dart in the 27 cubes around it (c ≥ r), and a piece lies
    // within one cube of its owner (c ≥ its extent).
    P.c = std::max(r0, extent * (1 + 1e-9));
    for (int k = 0; k < 3; ++k) {
      P.lo[k] = lo[k] - 1e-9 * r0;
      P.n[k] = std::max<std::int64_t>(1, std::int64_t(std::floor((hi[k] - P.lo[k]) / P.c)) + 1);
      P.nt[k] = (P.n[k] + kTile - 1) / kTile;
    }
    if (double(P.nt[0]) * double(P.nt[1]) * double(P.nt[2]) * kSlots > 1.8e19)
      throw InputError(fmt::format("radius {} is too small for this surface", r0));
    plan_cubes(P);
    const bool reached = P.features
                             ? run_surface<6>(P, N, result.threads > 1, opt.progress, result)
                             : run_surface<3>(P, N, result.threads > 1, opt.progress, result);
    if (reached || opt.radius > 0 || result.restarts >= opt.max_restarts) {
      result.saturated = !reached;
      break;
    }
    ++result.restarts;
    r0 *= 0.97;
  }
  result.radius = r0;
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

}  // namespace bbn
