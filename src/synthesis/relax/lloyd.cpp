// Lloyd with the over-relaxed, Anderson-accelerated centroid map on the sub-pixel cells, the
// hard-cell step with backtracking as its fallback.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <Eigen/Core>
#include <Eigen/QR>
#include <cmath>

#include "internal.hpp"

namespace bbn::relaxation {

namespace {

// The Lloyd map on the sub-pixel cells as a displacement per site (m − s, unwrapped; 0 for an
// empty cell).
std::vector<double> lloyd_displacement(const DiscreteDomain& d, const SampleSet& sites,
                                       const Cells& cells, const Pieces& pieces) {
  std::vector<double> f(2 * sites.size(), 0.0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, sites.size(), 64), [&](const auto& r) {
    for (std::size_t i = r.begin(); i != r.end(); ++i) {
      const double* s = &sites.positions[2 * i];
      double m[2];
      if (cell_centroid(d, s, cells.of(i), &pieces, i, m))
        f[2 * i] = m[0] - s[0], f[2 * i + 1] = m[1] - s[1];
    }
  });
  return f;
}

}  // namespace

void anderson_lloyd(const DiscreteDomain& d, SampleSet& s, std::vector<Index>& owner,
                    const RelaxationOptions& o, double sep, RelaxationResult& r) {
  r.energy_history.push_back(r.energy_before);
  // Anderson acceleration of the over-relaxed Lloyd map G(s) = s + ω f(s) (f: the sub-pixel
  // centroid displacement), in unwrapped coordinates U (s = U projected): with the last `depth`
  // differences ΔF, ΔG of f and G, the next iterate is G(s) − ΔG θ, θ = argmin |f − ΔF θ|.
  // Accepted only if it lowers E (Eq. 5 of the hard Voronoi cells); otherwise the history is
  // dropped and the over-relaxed step s + ω f is taken, and should that raise E too, the
  // safeguarded hard step, which cannot.
  const std::size_t n = s.size(), depth = std::size_t(o.anderson_depth);
  std::vector<double> U = s.positions, f_prev, g_prev;
  std::vector<std::vector<double>> dF, dG;
  std::vector<double> u(2 * n);
  for (int it = 0; it < o.iterations; ++it) {
    const SampleSet before = s;
    const Cells cells = make_cells(owner, n);
    const Pieces pieces = make_pieces(d, s, owner);
    const std::vector<double> f = lloyd_displacement(d, s, cells, pieces);
    std::vector<double> g(2 * n);
    for (std::size_t t = 0; t < 2 * n; ++t) g[t] = U[t] + o.over_relaxation * f[t];
    if (depth > 0 && !f_prev.empty()) {
      dF.emplace_back(2 * n), dG.emplace_back(2 * n);
      for (std::size_t t = 0; t < 2 * n; ++t)
        dF.back()[t] = f[t] - f_prev[t], dG.back()[t] = g[t] - g_prev[t];
      if (dF.size() > depth) dF.erase(dF.begin()), dG.erase(dG.begin());
    }
    f_prev = f, g_prev = g;
    double e = 0;
    std::vector<Index> next;
    bool accepted = false;
    if (!dF.empty()) {
      const std::size_t m = dF.size();
      Eigen::MatrixXd A(2 * n, m);
      for (std::size_t c = 0; c < m; ++c)
        A.col(Eigen::Index(c)) =
            Eigen::Map<const Eigen::VectorXd>(dF[c].data(), Eigen::Index(2 * n));
      const Eigen::VectorXd theta = A.colPivHouseholderQr().solve(
          Eigen::Map<const Eigen::VectorXd>(f.data(), Eigen::Index(2 * n)));
      bool finite = true;
      for (std::size_t t = 0; t < 2 * n; ++t) {
        double x = g[t];
        for (std::size_t c = 0; c < m; ++c) x -= dG[c][t] * theta[Eigen::Index(c)];
        u[t] = x - U[t];
        finite = finite && std::isfinite(u[t]);
      }
      // A degenerate history can make the least-squares mix non-finite: such a step would be
      // rejected by the energy test anyway (NaN compares false), so it is rejected before the
      // sites move (a NaN position must not reach the domain's lookups).
      if (finite) {
        move_sites(d, s, u, sep);
        next = voronoi_assign(d, s, owner, &e);
        accepted = e <= r.energy_history.back();
      }
      if (!accepted) s = before, dF.clear(), dG.clear();
    }
    if (!accepted) {
      for (std::size_t t = 0; t < 2 * n; ++t) u[t] = o.over_relaxation * f[t];
      move_sites(d, s, u, sep);
      next = voronoi_assign(d, s, owner, &e);
    }
    if (e > r.energy_history.back()) {
      s = before;
      centroid_step(d, s, cells, o.backtracks, o.over_relaxation, sep);
      next = voronoi_assign(d, s, owner, &e);
    }
    for (std::size_t i = 0; i < n; ++i) {
      U[2 * i] += d.delta_x(s.positions[2 * i], before.positions[2 * i]);
      U[2 * i + 1] += d.delta_y(s.positions[2 * i + 1], before.positions[2 * i + 1]);
    }
    owner = std::move(next);
    r.energy_history.push_back(e);
    ++r.iterations;
    report(o.progress, double(it + 1) / o.iterations);
  }
  r.energy_after = r.energy_history.back();
}

}  // namespace bbn::relaxation
