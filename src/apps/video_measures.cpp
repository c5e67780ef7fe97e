// Per-frame measures of the video stylizer: the normalised ρ of an adaptive set and the blurred
// frame difference (flicker). See include/bbn/apps/video_stipple.hpp.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <nanoflann.hpp>

#include "bbn/analysis/spacing.hpp"
#include "bbn/apps/video_stipple.hpp"
#include "bbn/core/error.hpp"
#include "bbn/core/row_major_cloud.hpp"

namespace bbn {

double video_rho(const SampleSet& s, const BilateralMetric& metric, ConflictRule rule, double r0,
                 double weighted_area, double* mean) {
  const std::size_t n = s.size();
  if (n < 2 || !(r0 > 0) || !(weighted_area > 0)) {
    if (mean) *mean = 0;
    return 0;
  }
  const std::vector<double> q = lift_samples(s, metric);
  const int dim = int(q.size() / n);
  using Tree =
      nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, RowMajorCloud>,
                                          RowMajorCloud, -1, std::size_t>;
  RowMajorCloud cloud{q.data(), n, dim};
  Tree tree(dim, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(12));
  tree.buildIndex();
  std::vector<double> ratio(n);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1024), [&](const auto& range) {
    constexpr std::size_t K = 9;  // the sample itself and 8 neighbours
    std::size_t idx[K];
    double d2[K];
    for (std::size_t i = range.begin(); i != range.end(); ++i) {
      const std::size_t k = tree.knnSearch(&q[i * dim], K, idx, d2);
      double best = std::numeric_limits<double>::infinity();
      for (std::size_t j = 0; j < k; ++j) {
        if (idx[j] == i) continue;
        const double thr =
            s.adaptive() ? conflict_threshold(rule, s.radius[i], s.radius[idx[j]]) : r0;
        best = std::min(best, std::sqrt(d2[j]) / thr);
      }
      ratio[i] = best;
    }
  });
  const double d_max = hexagonal_spacing(weighted_area, double(n));
  double lo = std::numeric_limits<double>::infinity(), sum = 0;
  for (double r : ratio) lo = std::min(lo, r), sum += r;
  if (mean) *mean = sum / double(n) * r0 / d_max;
  return lo * r0 / d_max;
}

double blurred_difference(const Raster& a, const Raster& b, double sigma_px) {
  if (a.width != b.width || a.height != b.height || a.channels != 1 || b.channels != 1)
    throw InputError("blurred_difference: the rasters differ in size or are not grey");
  std::vector<float> x = a.data, y = b.data, scratch;
  approx_gaussian_blur(x, a.width, a.height, sigma_px, &scratch);
  approx_gaussian_blur(y, a.width, a.height, sigma_px, &scratch);
  double s = 0;
  for (std::size_t i = 0; i < x.size(); ++i) s += std::abs(double(x[i]) - y[i]);
  return x.empty() ? 0.0 : s / double(x.size());
}

}  // namespace bbn
