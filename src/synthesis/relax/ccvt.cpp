// CCVT (Balzer et al. 2009) on the dense points: the capacity-constrained initial assignment
// (power diagram, balance, repair), the swap phase, and the iteration with the centroid step.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <tuple>

#include "bbn/core/error.hpp"
#include "internal.hpp"

namespace bbn::relaxation {

namespace {

// ---- CCVT (Balzer et al. 2009) on the dense points ------------------------------------------

struct Ccvt {
  const DiscreteDomain& d;
  SampleSet& sites;
  std::vector<Index>& owner;
  double C = 0;                               // target capacity
  std::vector<double> cap{};                  // per site
  std::vector<std::vector<Index>> members{};  // per site
  std::size_t swaps = 0;
  std::vector<double> site_M{};  // per site M(s) (empty: isotropic); refresh() after a move

  void refresh() { site_M = site_metrics(d, sites); }
  double d2(Index k, std::size_t site) const {
    return d.distance2(k, site_position(sites, site), site_feature(sites, site),
                       site_metric_of(site_M, site));
  }

  std::vector<std::pair<Index, Index>> neighbour_pairs() const {
    return relaxation::neighbour_pairs(d, owner, sites.size());
  }

  std::vector<std::vector<Index>> members_of(const std::vector<Index>& o) const {
    std::vector<std::vector<Index>> m(sites.size());
    for (std::size_t k = 0; k < o.size(); ++k) m[o[k]].push_back(Index(k));
    return m;
  }
  void recount() {
    cap.assign(sites.size(), 0);
    for (std::size_t k = 0; k < owner.size(); ++k) cap[owner[k]] += d.mass(k);
  }

  // Initial assignment. A capacity-constrained assignment that minimises Eq. 5 for fixed sites is
  // a power diagram (the optimal-transport view of CCVT, Aurenhammer et al. 1998, de Goes et al.
  // 2012): x goes to argminᵢ d²(x, sᵢ) − wᵢ. Starting from the exact Voronoi assignment (w = 0),
  // the weights are raised where a cell is short of C and lowered where it is over (a damped
  // Newton step with the diagonal of a hexagonal cell, ∂cap/∂w ≈ √3 ρ), so the cells stay
  // compact and the energy stays close to the Voronoi energy. What is left over (the capacities
  // are piecewise constant in w) is evened out point by point by balance().
  void initialise(const std::vector<Index>& voronoi, int power_iterations) {
    const std::size_t n = sites.size(), M = d.size();
    C = d.total_mass() / double(n);
    owner = voronoi;
    refresh();
    std::vector<double> w(n, 0), area(n);
    const double global_ratio = d.lifted_area() / d.total_mass();  // unscaled area per mass
    std::vector<Index> best = owner;
    double best_dev = std::numeric_limits<double>::infinity();
    for (int t = 0;; ++t) {
      recount();
      std::fill(area.begin(), area.end(), 0.0);
      double mean_mass = 0;
      for (std::size_t k = 0; k < M; ++k)
        area[owner[k]] += d.mass(k) / d.density(k), mean_mass += d.mass(k);
      mean_mass /= double(M);
      double dev = 0;
      for (std::size_t i = 0; i < n; ++i) dev += std::abs(cap[i] - C);
      if (dev < best_dev) best_dev = dev, best = owner;
      // Done when the cells are off by about a dense point each on average.
      if (t == power_iterations || dev <= double(n) * mean_mass) break;
      for (std::size_t i = 0; i < n; ++i) {
        const double ratio = cap[i] > 0 ? area[i] / cap[i] : global_ratio;
        w[i] += 0.4 / std::sqrt(3.0) * (C - cap[i]) * ratio;
      }
      owner = power_assign(d, sites, w, owner, nullptr);
    }
    owner = std::move(best);
    recount();
    members = members_of(owner);
    balance();
    repair();
  }

  // The heaviest dense point of site i's cell: the unit of the capacity bound.
  double largest_mass(std::size_t i) const {
    double m = 0;
    for (Index k : members[i]) m = std::max(m, d.mass(k));
    return m;
  }

  // Evens out what the power diagram left, to within half of each cell's largest dense point:
  // from a site off its target, a breadth-first search over the neighbouring sites (at most 256 of
  // them: an unbounded search that finds nothing visits every site) finds the nearest site off
  // the other way, and capacity moves along each hop of that path: the points cheapest per unit
  // of capacity whose masses add up closest to what came in (see below). A chain that does not
  // lower Σ (cap − C)² over its sites is undone, so the rounds terminate.
  void balance() {
    const std::size_t n = sites.size();
    std::vector<std::vector<Index>> adj(n);
    std::vector<Index> parent(n), queue, path, order(n);
    // A search that finds no site off the other way within this many sites gives up (a full
    // search would visit every site: quadratic); repair() finishes what is left.
    const std::size_t max_visits = 256;
    std::vector<std::size_t> seen(n, std::size_t(-1));
    std::vector<std::tuple<Index, Index, Index>> moves;  // (point, from, to)
    std::size_t stamp = 0;
    auto largest = [&](std::size_t i) { return largest_mass(i); };
    auto excess = [&](std::size_t i) { return std::abs(cap[i] - C) - 0.5 * largest(i); };
    std::vector<std::pair<double, Index>> pass;
    for (int round = 0; round < 128; ++round) {
      for (auto& a : adj) a.clear();
      for (const auto& [a, b] : neighbour_pairs()) adj[a].push_back(b), adj[b].push_back(a);
      std::iota(order.begin(), order.end(), Index(0));
      std::vector<double> ex(n);
      for (std::size_t i = 0; i < n; ++i) ex[i] = excess(i);
      std::stable_sort(order.begin(), order.end(), [&](Index x, Index y) { return ex[x] > ex[y]; });
      std::size_t improved = 0;
      for (std::size_t attempt = 0; attempt < 4 * n; ++attempt) {
        const Index s0 = order[attempt % n];
        if (attempt >= n && !(ex[s0] > 0)) continue;  // later sweeps: only the chains that worked
        ex[s0] = 0;
        if (!(excess(s0) > 0) || members[s0].size() < 2) continue;
        const double dev0 = cap[s0] - C, m0 = cap[s0] / double(members[s0].size());
        const bool push = dev0 > 0;
        ++stamp;
        queue.assign(1, s0);
        seen[s0] = stamp;
        Index end = Index(-1);
        for (std::size_t h = 0; h < queue.size() && h < max_visits && end == Index(-1); ++h)
          for (Index nb : adj[queue[h]]) {
            if (seen[nb] == stamp) continue;
            seen[nb] = stamp, parent[nb] = queue[h];
            const double dev = cap[nb] - C;
            if (push ? dev < dev0 - m0 : dev > dev0 + m0) {
              end = nb;
              break;
            }
            queue.push_back(nb);
          }
        if (end == Index(-1)) continue;
        path.assign(1, end);
        while (path.back() != s0) path.push_back(parent[path.back()]);
        if (push) std::reverse(path.begin(), path.end());  // points flow along the path
        double before = 0, after = 0;
        for (Index v : path) before += (cap[v] - C) * (cap[v] - C);
        moves.clear();
        // Each hop passes on the points of its cell that are cheapest per unit of capacity
        // (the boundary towards the next site) whose masses add up closest to what came in (at
        // the source: its mean point mass). Passing on the point that came in instead would carry
        // a heavy wall point from cell to cell, ever farther from its site.
        double target = m0;
        for (std::size_t h = 0; h + 1 < path.size(); ++h) {
          const Index from = path[h], to = path[h + 1];
          if (members[from].size() < 2) break;
          pass.clear();
          for (std::size_t l = 0; l < members[from].size(); ++l) {
            const Index k = members[from][l];
            pass.emplace_back(d.energy_weight(k) * (d2(k, to) - d2(k, from)) / d.mass(k), k);
          }
          std::sort(pass.begin(), pass.end());
          double sum = 0, best_gap = std::numeric_limits<double>::infinity();
          std::size_t take = 1;
          for (std::size_t t = 0; t + 1 < pass.size(); ++t) {
            sum += d.mass(pass[t].second);
            const double gap = std::abs(sum - target);
            if (gap < best_gap) best_gap = gap, take = t + 1;
            if (sum > target) break;
          }
          double passed = 0;
          for (std::size_t t = 0; t < take; ++t) {
            const Index k = pass[t].second;
            auto& mf = members[from];
            mf.erase(std::find(mf.begin(), mf.end(), k));
            members[to].push_back(k);
            owner[k] = to, cap[from] -= d.mass(k), cap[to] += d.mass(k);
            moves.emplace_back(k, from, to);
            passed += d.mass(k);
          }
          target = passed;
        }
        for (Index v : path) after += (cap[v] - C) * (cap[v] - C);
        if (after < before) {
          ++improved;
          ex[s0] = 1;  // try this site again in the next sweep
          continue;
        }
        for (auto it = moves.rbegin(); it != moves.rend(); ++it) {  // undo
          const auto [k, from, to] = *it;
          members[to].erase(std::find(members[to].begin(), members[to].end(), k));
          members[from].push_back(k);
          owner[k] = from, cap[from] += d.mass(k), cap[to] -= d.mass(k);
        }
      }
      if (!improved) break;
    }
  }

  // The guarantee balance() cannot give (its chains match masses loosely and are undone when they
  // do not help, so it can get stuck): afterwards every site is within one dense point (its
  // largest, L) of C. While some site is off by more than that, a breadth-first search over the
  // site adjacency finds the nearest site off the other way (a surplus site looks for any deficit,
  // a deficit site for any surplus), and one dense point moves along each hop of that path, from
  // the surplus end towards the deficit end, the cheapest in energy among the candidates: first
  // with loosely matching masses, otherwise with exactly the mass of the first point (the point
  // that just came in always qualifies), so that the intermediate sites keep their capacity and
  // largest point and only the ends change. A path is kept only if it lowers (Ψ, Φ)
  // lexicographically, Ψ = Σ max(0, |capᵢ − C| − Lᵢ) the total violation, Φ = Σ |capᵢ − C|.
  // The exact pass always lowers Ψ: the first point is never the source's only largest one, so
  // the source keeps its L and, losing m ≤ L, stays within it if it was (−m ≤ dev − m) or gets
  // closer if it was over; the sink, getting m, ends within max(its L, m) if the point overfills
  // it, closer by m otherwise, and the violating end is one of the two. A violating surplus site
  // always has two points or more, and Σ (capᵢ − C) = 0 means the other end exists; the sites are
  // connected. So every path strictly lowers (Ψ, Φ) and the assignments are finitely many: this
  // ends. The bounded loop only turns a pathological input (a single point heavier than C) into a
  // clear error.
  void repair() {
    const std::size_t n = sites.size(), M = d.size();
    std::vector<std::vector<Index>> adj(n);
    std::vector<Index> parent(n), queue, path;
    std::vector<std::size_t> seen(n, std::size_t(-1));
    std::vector<std::tuple<Index, Index, Index>> moves;  // (point, from, to)
    std::size_t stamp = 0;
    auto largest = [&](std::size_t i) { return largest_mass(i); };
    // Slightly inside the bound, so that rounding in the capacity sums cannot break it.
    auto violation = [&](std::size_t i) {
      return std::max(0.0, std::abs(cap[i] - C) - largest(i) * (1 - 1e-12));
    };
    auto move = [&](Index k, Index from, Index to) {
      auto& mf = members[from];
      mf.erase(std::find(mf.begin(), mf.end(), k));
      members[to].push_back(k);
      owner[k] = to, cap[from] -= d.mass(k), cap[to] += d.mass(k);
    };
    // The site adjacency of the pixel grid; an empty site hangs off the site owning the dense
    // point nearest to it.
    auto rebuild_adjacency = [&] {
      for (auto& a : adj) a.clear();
      for (const auto& [a, b] : neighbour_pairs()) adj[a].push_back(b), adj[b].push_back(a);
      for (std::size_t i = 0; i < n; ++i) {
        if (!members[i].empty()) continue;
        Index nearest = 0;
        double best = std::numeric_limits<double>::infinity();
        for (std::size_t k = 0; k < M; ++k)
          if (const double e = d2(Index(k), i); e < best) best = e, nearest = Index(k);
        const Index o = owner[nearest];
        adj[i].push_back(o), adj[o].push_back(Index(i));
      }
    };
    // A moved point makes its new site a neighbour of the sites around it.
    auto link = [&](Index k) {
      const Index to = owner[k];
      for (Index q : d.neighbours(k))
        if (const Index o = owner[q]; o != to) adj[o].push_back(to), adj[to].push_back(o);
    };
    // Moves one point along each hop of `p` (surplus end first); tolerance < 0 passes exactly the
    // first point's mass on.
    auto push_along = [&](const std::vector<Index>& p, double tolerance) {
      moves.clear();
      const Index src = p.front();
      double top = 0;
      int tops = 0;
      for (Index k : members[src]) {
        if (d.mass(k) > top) top = d.mass(k), tops = 0;
        tops += d.mass(k) == top;
      }
      double target = 0;
      for (std::size_t h = 0; h + 1 < p.size(); ++h) {
        const Index from = p[h], to = p[h + 1];
        double best = std::numeric_limits<double>::infinity(), best_miss = best;
        Index best_k = Index(-1);
        for (Index k : members[from]) {
          const double mk = d.mass(k);
          double miss = 0;
          if (h == 0) {
            if (tops == 1 && mk == top) continue;  // the source keeps its largest point
          } else if (tolerance < 0) {
            if (mk != target) continue;
          } else {
            miss = std::max(0.0, std::abs(mk - target) - tolerance * target);
          }
          const double cost = d.energy_weight(k) * (d2(k, to) - d2(k, from));
          if (miss < best_miss || (miss == best_miss && cost < best))
            best_miss = miss, best = cost, best_k = k;
        }
        // The source has two points or more, later hops the one that just came in.
        move(best_k, from, to);
        moves.emplace_back(best_k, from, to);
        if (h == 0) target = d.mass(best_k);
        if (tolerance >= 0) target = d.mass(best_k);
      }
    };
    auto undo = [&] {
      for (auto it = moves.rbegin(); it != moves.rend(); ++it) {
        const auto [k, from, to] = *it;
        move(k, to, from);
      }
      moves.clear();
    };
    const std::size_t max_paths = 16 * M + 1024;
    std::size_t paths = 0;
    std::vector<Index> bad;
    for (;;) {
      bad.clear();
      for (std::size_t i = 0; i < n; ++i)
        if (violation(i) > 0) bad.push_back(Index(i));
      if (bad.empty()) break;
      std::stable_sort(bad.begin(), bad.end(), [&](Index x, Index y) {
        return std::abs(cap[x] - C) > std::abs(cap[y] - C);
      });
      rebuild_adjacency();
      std::size_t fixed = 0;
      for (Index s0 : bad) {
        while (violation(s0) > 0) {
          if (++paths > max_paths)
            throw InputError(fmt::format(
                "CCVT: the capacities could not be balanced to one dense point after {} paths",
                max_paths));
          const bool surplus = cap[s0] > C;
          // Breadth-first over the sites, ends in visiting order: the nearest first.
          ++stamp;
          queue.assign(1, s0);
          seen[s0] = stamp;
          bool done = false;
          for (std::size_t h = 0; h < queue.size() && !done; ++h)
            for (Index nb : adj[queue[h]]) {
              if (seen[nb] == stamp) continue;
              seen[nb] = stamp, parent[nb] = queue[h];
              queue.push_back(nb);
              const double dev = cap[nb] - C;
              if (surplus ? !(dev < 0) : !(dev > 0)) continue;
              path.assign(1, nb);
              while (path.back() != s0) path.push_back(parent[path.back()]);
              if (surplus) std::reverse(path.begin(), path.end());  // points flow along it
              if (members[path.front()].size() < 2) continue;       // never empty a site
              double psi = 0, phi = 0;
              for (Index v : path) psi += violation(v), phi += std::abs(cap[v] - C);
              for (double tol : {0.25, -1.0}) {
                push_along(path, tol);
                double psi2 = 0, phi2 = 0;
                for (Index v : path) psi2 += violation(v), phi2 += std::abs(cap[v] - C);
                if (psi2 <= psi && (psi2 < psi || phi2 < phi)) {
                  done = true;
                  break;
                }
                undo();
              }
              if (!done) continue;
              for (const auto& mv : moves) link(std::get<0>(mv));
              break;
            }
          if (!done) break;  // stuck for now: maybe after the other sites have moved
          ++fixed;
        }
      }
      if (!fixed)
        throw InputError(
            "CCVT: no capacity-constrained assignment within one dense point of the target was "
            "found (the dense point masses are too uneven for this many sites)");
    }
    recount();
  }

  // Swaps between neighbouring sites while the energy drops (Balzer et al. 2009, Algorithm 1, in
  // its sorted form): for a pair (i, j) the points of both cells are ordered by the energy saved
  // per unit of capacity by sitting in i rather than j, ρ(x)·(d²(x, sᵢ) − d²(x, sⱼ)) (ρ = 1/r² is
  // energy weight / capacity weight), and the best split of that order into a prefix for i and a
  // suffix for j replaces the current one if it lowers Eq. 5. A split is admissible when both
  // capacities stay within one dense point (the cell's largest) of C, which repair() guarantees at
  // the start, or get no farther off.
  // With equal masses this is exactly Balzer's "swap while H_i + H_j > 0", all swaps of the pair
  // at once. O(points of the pair · log) per pair.
  void swap_phase(int max_passes) {
    const std::size_t n = sites.size();
    std::vector<char> changed(n, 1), changed_next(n, 0);
    struct Item {
      double key, de, mass, di, dj;  // di, dj: d² to sites i and j
      Index k;
    };
    // The sites do not move during the swap phase, so d² of a point to its owner is the same
    // every time a pair reads it (the same function of the same values): kept per point, updated
    // when the point changes sides, it halves the distances the pairs evaluate.
    std::vector<double> own(owner.size());
    for (std::size_t k = 0; k < owner.size(); ++k) own[k] = d2(Index(k), owner[k]);
    std::vector<Item> u;
    std::vector<double> suffix_max;
    // The neighbouring pairs of the assignment at the start: a pair that becomes adjacent
    // during the passes is seen in the next iteration (recomputing them per pass cost more than
    // the swaps).
    const auto pairs = neighbour_pairs();
    for (int pass = 0; pass < max_passes; ++pass) {
      std::size_t pass_swaps = 0;
      std::fill(changed_next.begin(), changed_next.end(), 0);
      for (const auto& [i, j] : pairs) {
        if (!changed[i] && !changed[j]) continue;
        u.clear();
        double e_cur = 0;  // Σ over i's points of ew·(d²ᵢ − d²ⱼ): the current split
        double largest[2] = {0, 0};
        for (int side = 0; side < 2; ++side)
          for (Index k : members[side ? j : i]) {
            const double di = side ? d2(k, i) : own[k], dj = side ? own[k] : d2(k, j);
            const double de = d.energy_weight(k) * (di - dj);
            if (!side) e_cur += de;
            largest[side] = std::max(largest[side], d.mass(k));
            u.push_back({de / d.mass(k), de, d.mass(k), di, dj, k});
          }
        std::sort(u.begin(), u.end(), [](const Item& x, const Item& y) {
          return x.key < y.key || (x.key == y.key && x.k < y.k);
        });
        const std::size_t m = u.size();
        suffix_max.assign(m + 1, 0.0);
        for (std::size_t t = m; t-- > 0;) suffix_max[t] = std::max(suffix_max[t + 1], u[t].mass);
        const double T = cap[i] + cap[j], di = std::abs(cap[i] - C), dj = std::abs(cap[j] - C);
        // A cell within one of its dense points (its largest, after the split) of C stays so; one
        // that is not gets no farther off. This is exactly the guarantee repair() establishes and
        // the issue asks for. (A tighter rule, "within half its largest point", blocked most
        // exchanges between cells of unequal point masses — any pair whose best split moves a
        // heavier point one way than the other — and left the swaps stuck at 2.2× the Voronoi
        // energy with 30 % of the cells in pieces on camera.png: docs/EXPERIMENTS.md.)
        const double oi = di > largest[0] ? di : 0, oj = dj > largest[1] ? dj : 0;
        auto bound = [](double o, double new_largest) { return std::max(new_largest, o); };
        double ci = 0, e = 0, prefix_max = 0, best_e = e_cur;
        std::size_t best_t = 0;
        for (std::size_t t = 1; t < m; ++t) {  // i gets u[0, t), j gets u[t, m): neither empty
          ci += u[t - 1].mass, e += u[t - 1].de, prefix_max = std::max(prefix_max, u[t - 1].mass);
          if (!(e < best_e)) continue;
          if (std::abs(ci - C) > bound(oi, prefix_max) ||
              std::abs(T - ci - C) > bound(oj, suffix_max[t]))
            continue;
          best_e = e, best_t = t;
        }
        // Only a strict drop beyond rounding counts (the sums are over different orders).
        if (!best_t || !(best_e < e_cur - 1e-12 * std::abs(e_cur) - 1e-300)) continue;
        members[i].clear(), members[j].clear();
        double new_ci = 0;
        for (std::size_t t = 0; t < m; ++t) {
          const Index k = u[t].k, to = t < best_t ? i : j;
          if (owner[k] != to) ++pass_swaps;
          owner[k] = to, own[k] = t < best_t ? u[t].di : u[t].dj;
          members[to].push_back(k);
          if (t < best_t) new_ci += u[t].mass;
        }
        cap[i] = new_ci, cap[j] = T - new_ci;
        changed_next[i] = changed_next[j] = 1;
      }
      swaps += pass_swaps;
      changed.swap(changed_next);
      if (!pass_swaps) break;
    }
  }
};

}  // namespace

void run_ccvt(const DiscreteDomain& d, SampleSet& s, std::vector<Index>& owner,
              const RelaxationOptions& o, double sep, RelaxationResult& r) {
  std::vector<Index> cc;
  Ccvt ccvt{d, s, cc};
  ccvt.initialise(owner, o.power_iterations);
  r.energy_history.push_back(bilateral_energy(d, s, cc));
  for (int it = 0; it < o.iterations; ++it) {
    ccvt.swap_phase(o.max_swap_passes);
    centroid_step(d, s, make_cells(cc, s.size()), o.backtracks, 1.0, sep);
    ccvt.refresh();
    r.energy_history.push_back(bilateral_energy(d, s, cc));
    ++r.iterations;
    report(o.progress, double(it + 1) / o.iterations);
  }
  voronoi_assign(d, s, owner, &r.energy_after);
  r.swaps = ccvt.swaps;
  r.capacity = ccvt.C;
  r.capacities = std::move(ccvt.cap);
  owner = std::move(cc);
}

}  // namespace bbn::relaxation
