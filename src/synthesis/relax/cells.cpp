// Cell lists, Eq. 8 (the Jacobian centroid of a cell) and the hard-cell centroid step built on it.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "bbn/core/error.hpp"
#include "internal.hpp"

namespace bbn {
namespace relaxation {

Cells make_cells(std::span<const Index> owner, std::size_t sites) {
  Cells c;
  c.offset.assign(sites + 1, 0);
  for (Index o : owner) ++c.offset[o + 1];
  for (std::size_t i = 0; i < sites; ++i) c.offset[i + 1] += c.offset[i];
  c.points.resize(owner.size());
  std::vector<std::size_t> fill(c.offset.begin(), c.offset.end() - 1);
  for (std::size_t k = 0; k < owner.size(); ++k) c.points[fill[owner[k]]++] = Index(k);
  return c;
}

double cell_energy(const DiscreteDomain& d, std::span<const Index> pts, const double* p,
                   const double* v) {
  double e = 0, M[3] = {1, 0, 1};
  if (d.anisotropic()) d.site_metric(p, M);  // M(s) once per cell, not per dense point
  for (Index k : pts) e += d.energy_weight(k) * d.distance2(k, p, v, M);
  return e;
}

// Eq. 8 for site i over its hard cell `pts` and, if given, the pieces of cut points (whose hard
// membership is then ignored). False for an empty or degenerate cell.
bool cell_centroid(const DiscreteDomain& d, const double* s, std::span<const Index> pts,
                   const Pieces* pieces, std::size_t i, double* m) {
  double a = 0, b = 0, c = 0, bx = 0, by = 0;
  auto add = [&](Index k, double w, double ox, double oy) {
    const double* J = d.jtj(k);
    const double* x = d.position(k);
    const double ux = s[0] + d.delta_x(x[0], s[0]) + ox;
    const double uy = s[1] + d.delta_y(x[1], s[1]) + oy;
    a += w * J[0], b += w * J[1], c += w * J[2];
    bx += w * (J[0] * ux + J[1] * uy);
    by += w * (J[1] * ux + J[2] * uy);
  };
  for (Index k : pts)
    if (!pieces || !pieces->cut[k]) add(k, d.energy_weight(k), 0, 0);
  if (pieces)
    for (const Piece& p : pieces->of(i))
      add(p.point, d.energy_weight(p.point) * p.frac, p.dx, p.dy);
  const double det = a * c - b * b;
  if (!(det > 0)) return false;
  m[0] = (c * bx - b * by) / det;  // (Σ JᵀJ μ)⁻¹ Σ JᵀJ μ x  (Eq. 8)
  m[1] = (a * by - b * bx) / det;
  return true;
}

// Moves every site to s + u (projected, feature re-read), then the separation safeguard.
void move_sites(const DiscreteDomain& d, SampleSet& sites, std::span<const double> u, double sep) {
  const int nv = sites.feature_dim;
  const std::vector<double> old_p = sites.positions, old_v = sites.features;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, sites.size(), 256), [&](const auto& r) {
    for (std::size_t i = r.begin(); i != r.end(); ++i) {
      double* s = &sites.positions[2 * i];
      s[0] += u[2 * i], s[1] += u[2 * i + 1];
      d.project_with_feature(s, nv ? &sites.features[i * nv] : nullptr);
    }
  });
  keep_separation(d, sites, old_p, old_v, sep);
}

// The hard-cell centroid step: ω first (if over-relaxing), then 1, 1/2, … (`backtracks`
// halvings), the first that does not raise the exact cell energy; then the separation safeguard.
// On a surface the centroid is surface_centroid()'s, the step taken in R³ and projected.
void centroid_step(const DiscreteDomain& d, SampleSet& sites, const Cells& cells, int backtracks,
                   double omega, double sep) {
  const int nv = sites.feature_dim, P = d.position_dim();
  const std::vector<double> old_p = sites.positions, old_v = sites.features;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, sites.size(), 64), [&](const auto& r) {
    std::vector<double> v(nv);
    for (std::size_t i = r.begin(); i != r.end(); ++i) {
      const std::span<const Index> pts = cells.of(i);
      if (pts.empty()) continue;
      double* s = site_position(sites, i);
      double* sv = nv ? &sites.features[i * nv] : nullptr;
      double m[3];
      if (!(P == 3 ? surface_centroid(d, s, sv, pts, m) : cell_centroid(d, s, pts, nullptr, i, m)))
        continue;
      const double e_old = cell_energy(d, pts, s, sv);
      const int first = omega > 1 ? -1 : 0;
      for (int t = first; t <= backtracks; ++t) {
        const double step = t < 0 ? omega : std::ldexp(1.0, -t);
        double p[3];
        for (int c = 0; c < P; ++c) p[c] = s[c] + step * (m[c] - s[c]);
        d.project_with_feature(p, v.data());  // one closest-point query on a mesh
        if (cell_energy(d, pts, p, v.data()) <= e_old) {
          std::copy(p, p + P, s);
          std::copy(v.begin(), v.end(), sv);
          break;
        }
      }
    }
  });
  keep_separation(d, sites, old_p, old_v, sep);
}

}  // namespace relaxation

using namespace relaxation;

bool jacobian_centroid(const DiscreteDomain& d, const SampleSet& sites,
                       std::span<const Index> owner, std::size_t site, double* m) {
  require_sites_fit(d, sites, "jacobian_centroid()");
  if (site >= sites.size())
    throw InputError(fmt::format("jacobian_centroid: site {} of {}", site, sites.size()));
  if (d.position_dim() == 3) {
    std::vector<Index> pts;
    for (std::size_t k = 0; k < owner.size(); ++k)
      if (owner[k] == site) pts.push_back(Index(k));
    const double* n = sites.feature_dim == 3 ? site_feature(sites, site) : nullptr;
    return surface_centroid(d, site_position(sites, site), n, pts, m);
  }
  const double* s = &sites.positions[2 * site];
  double a = 0, b = 0, c = 0, bx = 0, by = 0;
  for (std::size_t k = 0; k < owner.size(); ++k) {
    if (owner[k] != site) continue;
    const double w = d.energy_weight(k);
    const double* J = d.jtj(k);
    const double ux = s[0] + d.delta_x(d.position(k)[0], s[0]);
    const double uy = s[1] + d.delta_y(d.position(k)[1], s[1]);
    a += w * J[0], b += w * J[1], c += w * J[2];
    bx += w * (J[0] * ux + J[1] * uy);
    by += w * (J[1] * ux + J[2] * uy);
  }
  const double det = a * c - b * b;
  if (!(det > 0)) return false;
  m[0] = (c * bx - b * by) / det;  // Eq. 8
  m[1] = (a * by - b * bx) / det;
  return true;
}

}  // namespace bbn
