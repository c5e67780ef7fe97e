#include "bbn/analysis/radial.hpp"

#include <cmath>
#include <limits>

namespace bbn {

RadialProfile radial_profile(const CentredGrid& g, const RadialOptions& o) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const int c = g.size / 2;
  const double rmax = c * o.cell_size;  // inscribed circle
  const int bins = int(std::floor(rmax / o.bin_width + 0.5)) + 1;
  std::vector<double> sum(bins, 0.0), sum2(bins, 0.0);
  std::vector<std::size_t> n(bins, 0);
  for (int y = 0; y < g.size; ++y)
    for (int x = 0; x < g.size; ++x) {
      if (o.skip_origin && x == c && y == c) continue;
      const double r = std::hypot(x - c, y - c) * o.cell_size;
      if (r > rmax) continue;
      const int k = int(std::floor(r / o.bin_width + 0.5));
      if (k >= bins) continue;
      const double v = g.at(x, y);
      sum[k] += v, sum2[k] += v * v, ++n[k];
    }
  RadialProfile p;
  for (int k = 0; k < bins; ++k) {
    p.radius.push_back(k * o.bin_width);
    p.count.push_back(n[k]);
    if (n[k] == 0) {
      p.mean.push_back(nan), p.anisotropy_db.push_back(nan);
      continue;
    }
    const double m = sum[k] / double(n[k]);
    p.mean.push_back(m);
    if (n[k] < 2 || m == 0) {
      p.anisotropy_db.push_back(nan);
      continue;
    }
    const double var = std::max(0.0, (sum2[k] - double(n[k]) * m * m) / double(n[k] - 1));
    p.anisotropy_db.push_back(var > 0 ? 10.0 * std::log10(var / (m * m)) : nan);
  }
  return p;
}

double radial_peak(const RadialProfile& p, double min_radius) {
  double best = -std::numeric_limits<double>::infinity(),
         at = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t k = 0; k < p.mean.size(); ++k)
    if (p.radius[k] >= min_radius && std::isfinite(p.mean[k]) && p.mean[k] > best)
      best = p.mean[k], at = p.radius[k];
  return at;
}

double mean_anisotropy_db(const RadialProfile& p, double min_radius) {
  double s = 0;
  int n = 0;
  for (std::size_t k = 0; k < p.anisotropy_db.size(); ++k)
    if (p.radius[k] >= min_radius && std::isfinite(p.anisotropy_db[k]))
      s += p.anisotropy_db[k], ++n;
  return n ? s / n : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace bbn
