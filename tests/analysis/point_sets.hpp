#pragma once
// Reference point sets with known spectra, for the analysis tests (independent of the samplers).
#include <cmath>
#include <vector>

#include "bbn/core/rng.hpp"
#include "bbn/core/sample_set.hpp"

namespace bbn::testing {

inline SampleSet from_xy(const std::vector<double>& xy) {
  SampleSet s(2, 0);
  s.positions = xy;
  return s;
}

/// N uniform random points in [0, W)×[0, H).
inline SampleSet white_noise(std::size_t n, std::uint64_t seed, double W = 1, double H = 1) {
  Rng rng(seed);
  std::vector<double> xy;
  for (std::size_t i = 0; i < n; ++i)
    xy.push_back(rng.uniform() * W), xy.push_back(rng.uniform() * H);
  return from_xy(xy);
}

/// k×k cells of the unit square, one point per cell: at the centre (regular) or uniform (jittered).
inline SampleSet grid(int k, bool jitter, std::uint64_t seed = 1) {
  Rng rng(seed);
  std::vector<double> xy;
  for (int j = 0; j < k; ++j)
    for (int i = 0; i < k; ++i) {
      const double u = jitter ? rng.uniform() : 0.5, v = jitter ? rng.uniform() : 0.5;
      xy.push_back((i + u) / k), xy.push_back((j + v) / k);
    }
  return from_xy(xy);
}

/// Dart throwing with radius r in [0, W)×[0, H) (periodic or not), stopping after `max_failures`
/// consecutive rejections: a near-maximal Poisson disk set.
inline SampleSet poisson_disk(double r, std::uint64_t seed, double W = 1, double H = 1,
                              bool torus = true, int max_failures = 4000) {
  Rng rng(seed);
  const double cell = r / std::sqrt(2.0);
  const int nx = std::max(1, int(W / cell)), ny = std::max(1, int(H / cell));
  const double cw = W / nx, ch = H / ny;
  std::vector<int> owner(std::size_t(nx) * ny, -1);
  std::vector<double> xy;
  int failures = 0;
  while (failures < max_failures) {
    const double x = rng.uniform() * W, y = rng.uniform() * H;
    const int cx = std::min(nx - 1, int(x / cw)), cy = std::min(ny - 1, int(y / ch));
    bool ok = true;
    for (int dy = -2; dy <= 2 && ok; ++dy)
      for (int dx = -2; dx <= 2 && ok; ++dx) {
        int gx = cx + dx, gy = cy + dy;
        if (torus)
          gx = (gx + nx) % nx, gy = (gy + ny) % ny;
        else if (gx < 0 || gy < 0 || gx >= nx || gy >= ny)
          continue;
        const int o = owner[std::size_t(gy) * nx + gx];
        if (o < 0) continue;
        double ddx = xy[2 * o] - x, ddy = xy[2 * o + 1] - y;
        if (torus) ddx -= W * std::round(ddx / W), ddy -= H * std::round(ddy / H);
        if (ddx * ddx + ddy * ddy < r * r) ok = false;
      }
    if (!ok) {
      ++failures;
      continue;
    }
    failures = 0;
    owner[std::size_t(cy) * nx + cx] = int(xy.size() / 2);
    xy.push_back(x), xy.push_back(y);
  }
  return from_xy(xy);
}

}  // namespace bbn::testing
