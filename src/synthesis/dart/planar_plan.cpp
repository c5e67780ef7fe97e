// The planar lattice's planners (see planar_plan.hpp).
#include "planar_plan.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace bbn::dart {

// A cell's darts per round: ∫ density over the cell (clipped to the domain) / cell area.
void plan_cells(Plan& P) {
  const std::size_t cells = std::size_t(P.nx) * P.ny;
  P.mass.assign(cells, 0.f);
  if (P.density) P.maxd.assign(cells, 0.f);
  tbb::parallel_for(0, P.ny, [&](int iy) {
    for (int ix = 0; ix < P.nx; ++ix) {
      const double x0 = ix * P.cx, y0 = iy * P.cy;
      const double x1 = std::min(x0 + P.cx, P.W), y1 = std::min(y0 + P.cy, P.H);
      double m = 0, mx = 0;
      if (x1 > x0 && y1 > y0) {
        if (!P.density) {
          m = (x1 - x0) * (y1 - y0), mx = 1;
        } else {
          const double h = 1.0 / P.to_pixel;
          const int i0 = int(x0 * P.to_pixel), i1 = std::min(P.pw - 1, int(x1 * P.to_pixel));
          const int j0 = int(y0 * P.to_pixel), j1 = std::min(P.ph - 1, int(y1 * P.to_pixel));
          for (int j = j0; j <= j1; ++j) {
            const double oy = std::min(y1, (j + 1) * h) - std::max(y0, j * h);
            if (oy <= 0) continue;
            for (int i = i0; i <= i1; ++i) {
              const double ox = std::min(x1, (i + 1) * h) - std::max(x0, i * h);
              if (ox <= 0) continue;
              const double d = P.density[std::size_t(j) * P.pw + i];
              m += ox * oy * d, mx = std::max(mx, d);
            }
          }
        }
      }
      const std::size_t c = std::size_t(iy) * P.nx + ix;
      P.mass[c] = float(m / (P.cx * P.cy));
      if (P.density) P.maxd[c] = float(mx);
    }
  });
}

// With features: the range of each lifted feature coordinate over each cell (over the pixels its
// bilinear interpolation reads), the exact bound the culling tests use (Run::covered_mask,
// Run::cull_around).
void plan_feature_bounds(Plan& P) {
  const Raster& v = P.domain->feature_raster();
  const std::size_t cells = std::size_t(P.nx) * P.ny;
  const int nv = P.nv_lift;
  P.fbound.assign(cells * 2 * nv, 0.f);
  const float iv = float(P.metric.inv_sigma_v());
  const SigmaVMap* map = P.svmap;
  if (map) P.khi.assign(cells, map->k_max());  // a constant map: its one k, exactly
  tbb::parallel_for(0, P.ny, [&](int iy) {
    // The pixel rows and columns a cell reads, wrapped or clamped once per cell (not per pixel
    // and channel: at 10⁴ samples this pass was a tenth of a bilateral run's instructions).
    std::vector<const float*> rows;
    std::vector<int> cols, lines;
    for (int ix = 0; ix < P.nx; ++ix) {
      const std::size_t c = std::size_t(iy) * P.nx + ix;
      const int i0 = int(std::floor(ix * P.cx * P.to_pixel - 0.5));
      const int i1 = int(std::floor((ix + 1) * P.cx * P.to_pixel + 0.5));
      const int j0 = int(std::floor(iy * P.cy * P.to_pixel - 0.5));
      const int j1 = int(std::floor((iy + 1) * P.cy * P.to_pixel + 0.5));
      cols.clear();
      for (int i = i0; i <= i1; ++i)
        cols.push_back(P.torus ? Raster::wrap(i, v.width) : std::clamp(i, 0, v.width - 1));
      lines.clear();
      for (int j = j0; j <= j1; ++j)
        lines.push_back(P.torus ? Raster::wrap(j, v.height) : std::clamp(j, 0, v.height - 1));
      for (int k = 0; k < nv; ++k) {
        rows.clear();
        for (const int jj : lines)
          rows.push_back(v.data.data() + std::size_t(k) * v.pixels() + std::size_t(jj) * v.width);
        float lo = std::numeric_limits<float>::max(), hi = -lo;
        for (const float* row : rows)
          for (const int ii : cols) {
            const float x = row[ii];
            lo = std::min(lo, x), hi = std::max(hi, x);
          }
        P.fbound[(c * nv + k) * 2] = lo * iv;
        P.fbound[(c * nv + k) * 2 + 1] = hi * iv;
      }
      if (map && !map->is_constant()) {
        float hi = 0, lo = std::numeric_limits<float>::max();
        // The same pixels as the feature range (the map is on the domain's grid).
        for (const int jj : lines)
          for (const int ii : cols) {
            const float x = map->weights().at(ii, jj);
            lo = std::min(lo, x), hi = std::max(hi, x);
          }
        // The bilinear weights' rounding: a float interpolation may exceed its corners by ulps.
        P.khi[c] = hi > lo ? std::nextafter(hi * (1 + 1e-6f), 1e30f) : hi;
      }
    }
  });
}

// Anisotropic runs: U = M_c + ε·I per cell, M_c the metric at the cell's centre and ε the largest
// spectral norm of M_pixel − M_c over the pixels the cell's bilinear interpolation reads. Every
// M(x) in the cell is a convex combination of those pixels' M, so M(x) − M_c ⪯ ε·I.
void plan_metric_bounds(Plan& P) {
  const Raster& mr = P.aniso->metric_raster();
  const std::size_t cells = std::size_t(P.nx) * P.ny;
  P.mbound.assign(cells * 3, 0.f);
  const double sp = P.metric.sigma_p;
  const double fx = mr.width / P.aniso->width() * sp, fy = mr.height / P.aniso->height() * sp;
  tbb::parallel_for(0, P.ny, [&](int iy) {
    for (int ix = 0; ix < P.nx; ++ix) {
      const std::size_t c = std::size_t(iy) * P.nx + ix;
      float mc[3];
      P.metric_at(std::min((ix + 0.5) * P.cx, P.W), std::min((iy + 0.5) * P.cy, P.H), mc);
      const int i0 = int(std::floor(ix * P.cx * fx - 0.5));
      const int i1 = int(std::floor((ix + 1) * P.cx * fx + 0.5));
      const int j0 = int(std::floor(iy * P.cy * fy - 0.5));
      const int j1 = int(std::floor((iy + 1) * P.cy * fy + 0.5));
      double eps = 0;
      if (!P.aniso->constant())
        for (int j = j0; j <= j1; ++j)
          for (int i = i0; i <= i1; ++i) {
            const int ii = P.torus ? Raster::wrap(i, mr.width) : std::clamp(i, 0, mr.width - 1);
            const int jj = P.torus ? Raster::wrap(j, mr.height) : std::clamp(j, 0, mr.height - 1);
            const double a = double(mr.at(ii, jj, 0)) - mc[0], b = double(mr.at(ii, jj, 1)) - mc[1];
            const double d = double(mr.at(ii, jj, 2)) - mc[2];
            eps = std::max(eps,
                           std::abs(0.5 * (a + d)) + std::sqrt(0.25 * (a - d) * (a - d) + b * b));
          }
      // Rounding of the bilinear weights: a relative pad where the field varies (none where it is
      // constant, so that J̇ = I keeps the isotropic bounds bit for bit).
      if (eps > 0) eps = eps * (1 + 1e-6) + 1e-7 * (std::abs(mc[0]) + std::abs(mc[2]));
      P.mbound[c * 3] = float(mc[0] + eps), P.mbound[c * 3 + 1] = mc[1];
      P.mbound[c * 3 + 2] = float(mc[2] + eps);
      if (eps > 0) {  // float rounding up, never down
        P.mbound[c * 3] = std::nextafter(P.mbound[c * 3], 1e30f);
        P.mbound[c * 3 + 2] = std::nextafter(P.mbound[c * 3 + 2], 1e30f);
      }
    }
  });
}

namespace {

// The running maximum over the window [i − k, i + k] of `lanes` lines of n values at once (value
// i of lane l at in[i·stride + l]), cyclic or clipped to the line (values are ≥ 0), by van Herk /
// Gil–Werman: prefix and suffix maxima over blocks of 2k + 1, three comparisons a value whatever
// k. The maximum of the same values, so the same floats as the direct 2k + 1 comparisons.
void window_max(const float* in, float* out, int n, int k, bool cyclic, std::size_t stride,
                int lanes, std::vector<float>& g, std::vector<float>& h) {
  const int len = n + 2 * k, w = 2 * k + 1;
  const std::size_t L = std::size_t(lanes);
  g.resize(std::size_t(len) * L);
  h.resize(std::size_t(len) * L);
  auto src = [&](int e) -> const float* {  // line position e − k, or nullptr outside a clipped line
    int i = e - k;
    if (cyclic) {
      i = Raster::wrap(i, n);
    } else if (i < 0 || i >= n) {
      return nullptr;
    }
    return in + std::size_t(i) * stride;
  };
  for (int e = 0; e < len; ++e) {
    const float* v = src(e);
    float* ge = &g[std::size_t(e) * L];
    const bool start = e % w == 0;
    for (std::size_t l = 0; l < L; ++l) {
      const float x = v ? v[l] : 0.f;
      ge[l] = start ? x : std::max((ge - L)[l], x);
    }
  }
  for (int e = len - 1; e >= 0; --e) {
    const float* v = src(e);
    float* he = &h[std::size_t(e) * L];
    const bool end = e % w == w - 1 || e == len - 1;
    for (std::size_t l = 0; l < L; ++l) {
      const float x = v ? v[l] : 0.f;
      he[l] = end ? x : std::max((he + L)[l], x);
    }
  }
  for (int i = 0; i < n; ++i)
    for (std::size_t l = 0; l < L; ++l)
      out[std::size_t(i) * stride + l] =
          std::max(h[std::size_t(i) * L + l], g[std::size_t(i + 2 * k) * L + l]);
}

}  // namespace

// Adaptive radius: the largest r(s) any sample within r_max of a cell can have (a max filter over
// the cells), so that a dart's neighbour search only reaches as far as its neighbourhood needs.
void plan_rnear(Plan& P) {
  const std::size_t cells = std::size_t(P.nx) * P.ny;
  std::vector<float> rc(cells, 0.f);
  P.rmin.assign(cells, float(P.r0));
  tbb::parallel_for(0, P.ny, [&](int iy) {
    for (int ix = 0; ix < P.nx; ++ix) {
      const std::size_t c = std::size_t(iy) * P.nx + ix;
      if (P.mass[c] <= 0) continue;
      // The cell's largest radius: sample its corners and centre (radius is per pixel).
      float r = 0, rlo = std::numeric_limits<float>::max();
      for (double fy : {0.0, 0.5, 0.999})
        for (double fx : {0.0, 0.5, 0.999}) {
          const double X = std::min((ix + fx) * P.cx, P.W * 0.999999);
          const double Y = std::min((iy + fy) * P.cy, P.H * 0.999999);
          const float rp = P.r_pixel[P.pixel_index(X, Y)];
          r = std::max(r, rp), rlo = std::min(rlo, rp);
        }
      rc[c] = r;
      P.rmin[c] = rlo;  // for culling only (an estimate is enough there)
    }
  });
  const int kx = int(std::ceil(P.r_max * P.reach / P.cx)) + 1;
  const int ky = int(std::ceil(P.r_max * P.reach / P.cy)) + 1;
  std::vector<float> tmp(cells, 0.f);
  P.rnear.assign(cells, 0.f);
  tbb::parallel_for(0, P.ny, [&](int iy) {
    std::vector<float> g, h;
    window_max(&rc[std::size_t(iy) * P.nx], &tmp[std::size_t(iy) * P.nx], P.nx, kx, P.torus, 1, 1,
               g, h);
  });
  constexpr int kStrip = 64;  // columns at once: rows of the strip stay contiguous
  tbb::parallel_for(0, (P.nx + kStrip - 1) / kStrip, [&](int strip) {
    std::vector<float> g, h;
    const int x0 = strip * kStrip, lanes = std::min(kStrip, P.nx - x0);
    window_max(&tmp[std::size_t(x0)], &P.rnear[std::size_t(x0)], P.ny, ky, P.torus,
               std::size_t(P.nx), lanes, g, h);
  });
  P.rcell = std::move(rc);
}

// rnear[c] is the largest rcell within (kx, ky) cells of c, so a fixed sample whose radius is at
// most its own cell's rcell is already bounded; any other raises rnear over the same window.
void plan_fixed_radii(Plan& P, const std::vector<std::array<double, 3>>& fixed) {
  const int kx = int(std::ceil(P.r_max / P.cx)) + 1, ky = int(std::ceil(P.r_max / P.cy)) + 1;
  for (const auto& [X, Y, r] : fixed) {
    const int ix = std::clamp(int(X / P.cx), 0, P.nx - 1),
              iy = std::clamp(int(Y / P.cy), 0, P.ny - 1);
    if (float(r) <= P.rcell[std::size_t(iy) * P.nx + ix]) continue;
    for (int dy = -ky; dy <= ky; ++dy) {
      int jy = iy + dy;
      if (jy < 0 || jy >= P.ny) {
        if (!P.torus) continue;
        jy = Raster::wrap(jy, P.ny);
      }
      for (int dx = -kx; dx <= kx; ++dx) {
        int jx = ix + dx;
        if (jx < 0 || jx >= P.nx) {
          if (!P.torus) continue;
          jx = Raster::wrap(jx, P.nx);
        }
        float& m = P.rnear[std::size_t(jy) * P.nx + jx];
        m = std::max(m, float(r));
      }
    }
  }
}

}  // namespace bbn::dart
