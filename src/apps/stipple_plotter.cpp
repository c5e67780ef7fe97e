// A short pen path through the dots of a stippling: greedy nearest neighbour on a two-level
// uniform grid (fine cells of ~2 points, blocks of 8×8 cells with live counts, so that the sparse
// end of the tour does not scan empty space), then 2-opt moves restricted to each point's k nearest
// neighbours (Bentley 1992; Johnson and McGeoch 1997), on an open path.
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "bbn/apps/stipple.hpp"
#include "bbn/core/error.hpp"

namespace bbn {

namespace {

struct Grid {
  double x0 = 0, y0 = 0, cell = 1;
  int gw = 1, gh = 1;
  std::vector<std::uint32_t> start, items;  // CSR: items of cell c in [start[c], start[c+1])

  Grid(const std::vector<double>& xy, std::size_t n, double points_per_cell) {
    double x1 = -std::numeric_limits<double>::infinity(), y1 = x1;
    x0 = y0 = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < n; ++i) {
      x0 = std::min(x0, xy[2 * i]), x1 = std::max(x1, xy[2 * i]);
      y0 = std::min(y0, xy[2 * i + 1]), y1 = std::max(y1, xy[2 * i + 1]);
    }
    const double w = std::max(x1 - x0, 1e-9), h = std::max(y1 - y0, 1e-9);
    cell = std::sqrt(w * h * points_per_cell / double(n));
    cell = std::max(cell, std::max(w, h) / 4096.0);
    gw = std::clamp(int(w / cell) + 1, 1, 1 << 15), gh = std::clamp(int(h / cell) + 1, 1, 1 << 15);
    start.assign(std::size_t(gw) * gh + 1, 0);
    items.resize(n);
    for (std::size_t i = 0; i < n; ++i) ++start[cell_of(xy[2 * i], xy[2 * i + 1]) + 1];
    for (std::size_t c = 0; c + 1 < start.size(); ++c) start[c + 1] += start[c];
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (std::size_t i = 0; i < n; ++i)
      items[fill[cell_of(xy[2 * i], xy[2 * i + 1])]++] = std::uint32_t(i);
  }
  int cx(double x) const { return std::clamp(int((x - x0) / cell), 0, gw - 1); }
  int cy(double y) const { return std::clamp(int((y - y0) / cell), 0, gh - 1); }
  std::size_t cell_of(double x, double y) const { return std::size_t(cy(y)) * gw + cx(x); }
};

inline double dist(const std::vector<double>& xy, std::uint32_t a, std::uint32_t b) {
  return std::hypot(xy[2 * a] - xy[2 * b], xy[2 * a + 1] - xy[2 * b + 1]);
}

// Greedy nearest-neighbour tour. Live points of each cell are kept at the front of its CSR range
// (swap-remove); blocks of kBlock×kBlock cells count their live points.
std::vector<std::uint32_t> nearest_neighbour_tour(const std::vector<double>& xy, std::size_t n) {
  constexpr int kBlock = 8;
  Grid g(xy, n, 2.0);
  std::vector<std::uint32_t> live(std::size_t(g.gw) * g.gh), slot(n);
  for (std::size_t c = 0; c < live.size(); ++c) {
    live[c] = g.start[c + 1] - g.start[c];
    for (std::uint32_t k = g.start[c]; k < g.start[c + 1]; ++k) slot[g.items[k]] = k;
  }
  const int bw = (g.gw + kBlock - 1) / kBlock, bh = (g.gh + kBlock - 1) / kBlock;
  std::vector<std::uint32_t> block(std::size_t(bw) * bh, 0);
  for (int y = 0; y < g.gh; ++y)
    for (int x = 0; x < g.gw; ++x)
      block[std::size_t(y / kBlock) * bw + x / kBlock] += live[std::size_t(y) * g.gw + x];
  auto remove = [&](std::uint32_t i) {
    const std::size_t c = g.cell_of(xy[2 * i], xy[2 * i + 1]);
    const std::uint32_t last = g.start[c] + live[c] - 1, k = slot[i], j = g.items[last];
    std::swap(g.items[k], g.items[last]);
    slot[j] = k, slot[i] = last;
    --live[c];
    --block[std::size_t(g.cy(xy[2 * i + 1]) / kBlock) * bw + g.cx(xy[2 * i]) / kBlock];
  };
  auto scan_cell = [&](int x, int y, double px, double py, double& best, std::uint32_t& arg) {
    const std::size_t c = std::size_t(y) * g.gw + x;
    for (std::uint32_t k = g.start[c], e = g.start[c] + live[c]; k < e; ++k) {
      const std::uint32_t j = g.items[k];
      const double d = std::hypot(xy[2 * j] - px, xy[2 * j + 1] - py);
      if (d < best || (d == best && j < arg)) best = d, arg = j;
    }
  };
  // The first point: the one nearest the grid's origin corner.
  std::uint32_t cur = 0;
  for (std::uint32_t i = 1; i < n; ++i)
    if (xy[2 * i] + xy[2 * i + 1] < xy[2 * cur] + xy[2 * cur + 1]) cur = i;
  std::vector<std::uint32_t> tour;
  tour.reserve(n);
  tour.push_back(cur);
  remove(cur);
  for (std::size_t step = 1; step < n; ++step) {
    const double px = xy[2 * cur], py = xy[2 * cur + 1];
    const int cx = g.cx(px), cy = g.cy(py);
    double best = std::numeric_limits<double>::infinity();
    std::uint32_t arg = std::numeric_limits<std::uint32_t>::max();
    // Rings of fine cells: after ring k every unseen point is at least k·cell away.
    bool done = false;
    for (int k = 0; k <= 3 && !done; ++k) {
      for (int y = cy - k; y <= cy + k; ++y) {
        if (y < 0 || y >= g.gh) continue;
        const bool edge_row = (y == cy - k || y == cy + k);
        for (int x = cx - k; x <= cx + k; x += edge_row ? 1 : 2 * k) {
          if (x >= 0 && x < g.gw) scan_cell(x, y, px, py, best, arg);
          if (k == 0) break;
        }
      }
      done = best <= k * g.cell;
    }
    if (!done) {
      // Rings of blocks, skipping empty ones: after block ring K, unseen points are ≥ K·B·cell
      // away.
      const int bx = cx / kBlock, by = cy / kBlock;
      const double bsize = kBlock * g.cell;
      for (int K = 0;; ++K) {
        bool any_block = false;
        for (int y = by - K; y <= by + K; ++y) {
          if (y < 0 || y >= bh) continue;
          const bool edge_row = (y == by - K || y == by + K);
          for (int x = bx - K; x <= bx + K; x += edge_row ? 1 : 2 * K) {
            if (x >= 0 && x < bw) {
              any_block = true;
              if (block[std::size_t(y) * bw + x])
                for (int fy = y * kBlock; fy < std::min(g.gh, (y + 1) * kBlock); ++fy)
                  for (int fx = x * kBlock; fx < std::min(g.gw, (x + 1) * kBlock); ++fx)
                    scan_cell(fx, fy, px, py, best, arg);
            }
            if (K == 0) break;
          }
        }
        if (best <= K * bsize || !any_block) break;
      }
    }
    cur = arg;
    tour.push_back(cur);
    remove(cur);
  }
  return tour;
}

// k nearest neighbours of every point (ties by index), from a static grid.
std::vector<std::uint32_t> neighbour_lists(const std::vector<double>& xy, std::size_t n, int k) {
  Grid g(xy, n, 2.0);
  std::vector<std::uint32_t> out(n * k);
  std::vector<std::pair<double, std::uint32_t>> cand;
  for (std::size_t i = 0; i < n; ++i) {
    const double px = xy[2 * i], py = xy[2 * i + 1];
    const int cx = g.cx(px), cy = g.cy(py);
    cand.clear();
    for (int r = 0;; ++r) {
      for (int y = cy - r; y <= cy + r; ++y) {
        if (y < 0 || y >= g.gh) continue;
        const bool edge_row = (y == cy - r || y == cy + r);
        for (int x = cx - r; x <= cx + r; x += edge_row ? 1 : 2 * r) {
          if (x >= 0 && x < g.gw) {
            const std::size_t c = std::size_t(y) * g.gw + x;
            for (std::uint32_t q = g.start[c]; q < g.start[c + 1]; ++q)
              if (g.items[q] != i)
                cand.emplace_back(std::hypot(xy[2 * g.items[q]] - px, xy[2 * g.items[q] + 1] - py),
                                  g.items[q]);
          }
          if (r == 0) break;
        }
      }
      if (cand.size() >= std::size_t(k)) {
        std::nth_element(cand.begin(), cand.begin() + (k - 1), cand.end());
        if (cand[k - 1].first <= r * g.cell || cand.size() + 1 >= n) break;
      } else if (cand.size() + 1 >= n || (r > g.gw && r > g.gh)) {
        break;
      }
    }
    std::sort(cand.begin(), cand.end());
    for (int q = 0; q < k; ++q)
      out[i * k + q] = q < int(cand.size()) ? cand[q].second : std::uint32_t(i);
  }
  return out;
}

double tour_length(const std::vector<double>& xy, const std::vector<std::uint32_t>& t) {
  double L = 0;
  for (std::size_t i = 1; i < t.size(); ++i) L += dist(xy, t[i - 1], t[i]);
  return L;
}

}  // namespace

PlotterPath plotter_path(const std::vector<double>& xy, const PlotterOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  if (xy.size() % 2) throw InputError("plotter_path: points must be N×2");
  const std::size_t n = xy.size() / 2;
  if (n > std::numeric_limits<std::uint32_t>::max() / 2)
    throw InputError("plotter_path: too many points");
  PlotterPath p;
  if (n == 0) return p;
  p.order = nearest_neighbour_tour(xy, n);
  p.length_nearest_neighbour = tour_length(xy, p.order);
  if (n >= 4 && o.two_opt_passes > 0) {
    const int k = std::clamp(o.neighbours, 1, int(n - 1));
    const std::vector<std::uint32_t> nb = neighbour_lists(xy, n, k);
    std::vector<std::uint32_t>& t = p.order;
    std::vector<std::uint32_t> pos(n);
    for (std::size_t i = 0; i < n; ++i) pos[t[i]] = std::uint32_t(i);
    auto reverse = [&](std::size_t a, std::size_t b) {  // t[a..b] inclusive
      std::reverse(t.begin() + a, t.begin() + b + 1);
      for (std::size_t q = a; q <= b; ++q) pos[t[q]] = std::uint32_t(q);
    };
    constexpr double eps = 1e-9;
    // A 2-opt move on the open path, p < q: removes edges (t[p], t[p+1]) and (t[q], t[q+1]) and
    // adds (t[p], t[q]) and (t[p+1], t[q+1]) by reversing t[p+1..q]; p = −1 or q = n−1 stand for
    // the open ends (only one edge is exchanged).
    auto try_move = [&](std::ptrdiff_t p_, std::ptrdiff_t q_) {
      if (p_ > q_) std::swap(p_, q_);
      if (q_ - p_ < 2 || (p_ < 0 && q_ + 1 >= std::ptrdiff_t(n))) return false;
      if (std::size_t(q_ - p_) > o.max_reversal) return false;
      const bool head = p_ >= 0, tail = q_ + 1 < std::ptrdiff_t(n);
      const std::size_t p = std::size_t(p_ + 1) - 1, q = std::size_t(q_);  // p valid only if head
      double gain = 0;
      if (head) gain += dist(xy, t[p], t[p + 1]) - dist(xy, t[p], t[q]);
      if (tail) gain += dist(xy, t[q], t[q + 1]) - dist(xy, t[p_ + 1], t[q + 1]);
      if (gain <= eps) return false;
      reverse(std::size_t(p_ + 1), q);
      return true;
    };
    for (int pass = 0; pass < o.two_opt_passes; ++pass) {
      std::size_t moves = 0;
      for (std::uint32_t a = 0; a < n; ++a) {
        for (int q = 0; q < k; ++q) {
          const std::uint32_t c = nb[std::size_t(a) * k + q];
          const std::ptrdiff_t i = pos[a], j = pos[c];
          const double dac = dist(xy, a, c);
          const double succ = i + 1 < std::ptrdiff_t(n) ? dist(xy, a, t[i + 1]) : 0.0;
          const double pred = i > 0 ? dist(xy, a, t[i - 1]) : 0.0;
          if (dac >= std::max(succ, pred)) break;  // sorted neighbours: no gain further on
          bool moved = false;
          // New edge (a, c) replacing a's successor edge: a and c are t[p], t[q] of the move.
          if (dac < succ) moved = try_move(std::min(i, j), std::max(i, j));
          // ... or replacing a's predecessor edge: a and c are t[p+1], t[q+1].
          if (!moved && dac < pred) moved = try_move(std::min(i, j) - 1, std::max(i, j) - 1);
          if (moved) ++moves, q = -1;  // look at a's neighbours again
        }
      }
      if (moves == 0) break;
    }
  }
  p.length = tour_length(xy, p.order);
  p.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return p;
}

PlotterPath plotter_path(const StippleResult& r, const PlotterOptions& o) {
  std::vector<double> xy(2 * r.size());
  for (std::size_t i = 0; i < r.size(); ++i) xy[2 * i] = r.x_px(i), xy[2 * i + 1] = r.y_px(i);
  return plotter_path(xy, o);
}

}  // namespace bbn
