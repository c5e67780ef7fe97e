// TEMP coverage stub (drop at merge): a minimal implementation of analysis/coverage.hpp, so that
// the maximal-sampling branch builds before the real one (nanoflann) is merged. Jittered probes,
// their nearest samples by a ring search over a uniform grid of the positions (exact: a sample
// spatially farther than the best lifted distance cannot beat it).
#include "bbn/analysis/coverage.hpp"

#include <fmt/format.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>
#include <vector>

#include "bbn/core/error.hpp"
#include "bbn/core/rng.hpp"

namespace bbn {

CoverageReport coverage(const PlanarDomain& domain, const SampleSet& s,
                        const BilateralMetric& metric, const CoverageOptions& o) {
  if (s.empty()) throw InputError("coverage: the sample set is empty");
  if (!(o.radius > 0))
    throw InputError(fmt::format("coverage: radius must be > 0, got {}", o.radius));
  if (!(o.probe_spacing >= 0)) throw InputError("coverage: the probe spacing must be >= 0");
  const double W = domain.width(), H = domain.height(), sp = metric.sigma_p;
  const double iv = metric.inv_sigma_v();
  const int nv = metric.spatial_only() ? 0 : s.feature_dim;
  const double step = o.probe_spacing > 0 ? o.probe_spacing : o.radius * sp / 8;
  const double px = std::ceil(W / step), py = std::ceil(H / step);
  if (px * py > 2e8) throw InputError("coverage: the probe spacing makes more than 2e8 probes");
  const int nx = int(px), ny = int(py);
  const bool torus = domain.toroidal();
  const std::size_t n = s.size();
  double rmax = o.radius;
  for (double r : s.radius) rmax = std::max(rmax, r);
  // The grid of sample positions (domain units), cells of about one spacing of the set.
  const double g = std::max(std::sqrt(W * H / double(n)), 1e-9);
  const int gx = std::max(1, int(W / g)), gy = std::max(1, int(H / g));
  const double cw = W / gx, ch = H / gy;
  std::vector<std::vector<std::uint32_t>> grid(std::size_t(gx) * gy);
  for (std::size_t i = 0; i < n; ++i) {
    const int ix = std::clamp(int(s.positions[2 * i] / cw), 0, gx - 1);
    const int iy = std::clamp(int(s.positions[2 * i + 1] / ch), 0, gy - 1);
    grid[std::size_t(iy) * gx + ix].push_back(std::uint32_t(i));
  }
  CoverageReport rep;
  rep.probes = std::size_t(nx) * ny;
  std::mutex mu;
  std::size_t covered = 0;
  tbb::parallel_for(0, ny, [&](int j) {
    Rng rng = Rng::stream(o.seed, 0xC0FEULL, std::uint64_t(j));
    double gap = 0, ratio = 0, wx = 0, wy = 0;
    std::size_t cov = 0;
    std::vector<double> v(std::size_t(std::max(1, s.feature_dim)));
    for (int i = 0; i < nx; ++i) {
      const double x = std::min((i + rng.uniform()) * step, std::nextafter(W, 0.0));
      const double y = std::min((j + rng.uniform()) * step, std::nextafter(H, 0.0));
      if (nv > 0) domain.feature(x, y, v.data());
      const double rx = o.probe_radius ? o.probe_radius(x, y) : o.radius;
      double best_d = std::numeric_limits<double>::infinity(), best_q = best_d;
      const int cx = std::clamp(int(x / cw), 0, gx - 1), cy = std::clamp(int(y / ch), 0, gy - 1);
      const int maxring = std::max(gx, gy);
      for (int ring = 0; ring <= maxring; ++ring) {
        // Every cell of this ring is at least (ring − 1)·cell away (domain units).
        const double lo = (ring - 1) * std::min(cw, ch) / sp;
        if (lo > best_d && lo > best_q * conflict_threshold(o.conflict, rx, rmax)) break;
        for (int dy = -ring; dy <= ring; ++dy)
          for (int dx = -ring; dx <= ring; ++dx) {
            if (std::max(std::abs(dx), std::abs(dy)) != ring) continue;
            int jx = cx + dx, jy = cy + dy;
            if (torus) {
              if (2 * ring + 1 > gx && (dx < -gx / 2 || dx > (gx - 1) / 2)) continue;
              if (2 * ring + 1 > gy && (dy < -gy / 2 || dy > (gy - 1) / 2)) continue;
              jx = ((jx % gx) + gx) % gx, jy = ((jy % gy) + gy) % gy;
            } else if (jx < 0 || jy < 0 || jx >= gx || jy >= gy) {
              continue;
            }
            for (std::uint32_t e : grid[std::size_t(jy) * gx + jx]) {
              double ddx = s.positions[2 * e] - x, ddy = s.positions[2 * e + 1] - y;
              if (torus) {
                ddx -= W * std::round(ddx / W);
                ddy -= H * std::round(ddy / H);
              }
              double d2 = (ddx * ddx + ddy * ddy) / (sp * sp);
              for (int k = 0; k < nv; ++k) {
                const double dv = (s.features[std::size_t(e) * s.feature_dim + k] - v[k]) * iv;
                d2 += dv * dv;
              }
              const double d = std::sqrt(d2);
              const double t = s.adaptive() ? conflict_threshold(o.conflict, rx, s.radius[e]) : rx;
              best_d = std::min(best_d, d);
              best_q = std::min(best_q, d / t);
            }
          }
      }
      cov += best_q < 1;
      if (best_d > gap) gap = best_d;
      if (best_q > ratio) ratio = best_q, wx = x, wy = y;
    }
    std::lock_guard lock(mu);
    covered += cov;
    rep.max_gap = std::max(rep.max_gap, gap);
    if (ratio > rep.max_gap_ratio) rep.max_gap_ratio = ratio, rep.worst_x = wx, rep.worst_y = wy;
  });
  rep.coverage = double(covered) / double(rep.probes);
  return rep;
}

}  // namespace bbn
