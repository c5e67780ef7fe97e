#include "dda_histogram.hpp"

#include <fmt/format.h>

#include <cmath>

#include "bbn/core/error.hpp"

namespace bbn::detail {

void validate_dda_options(const DdaOptions& o) {
  if (!(o.range > 0) || !std::isfinite(o.range))
    throw InputError(fmt::format("dda: range {} must be a positive number of spacings", o.range));
  if (o.resolution < 9 || o.resolution > 4097 || o.resolution % 2 == 0)
    throw InputError(fmt::format("dda: resolution {} must be odd and in [9, 4097]", o.resolution));
  if (!(o.kernel_sigma > 0) || o.kernel_sigma > 16)
    throw InputError(fmt::format("dda: kernel sigma {} must be in (0, 16] bins", o.kernel_sigma));
  if (o.radius_neighbours < 1 || o.radius_neighbours > 64)
    throw InputError(
        fmt::format("dda: radius neighbours {} must be in [1, 64]", o.radius_neighbours));
  if (o.variant == DdaVariant::Bilateral || o.variant == DdaVariant::Anisotropic)
    o.metric.validate();
  if (o.variant == DdaVariant::Anisotropic && (!o.anisotropy || o.anisotropy->empty()))
    throw InputError("dda: the anisotropic variant needs an anisotropy field");
}

// About 32 chunks (256–4096 points) for the load balance; a chunk also costs a histogram to clear
// and add (2R² operations) on top of its pairs (~(2·range)² per point, each a Gaussian splat of
// dozens of operations), so never fewer than R²/(8·(2·range)²) points, which keeps that ≤ 1 %.
std::size_t dda_chunk_points(std::size_t n, const DdaOptions& o) {
  const double pairs = std::max(1.0, 4.0 * o.range * o.range);
  const double r2 = double(o.resolution) * o.resolution;
  const std::size_t overhead = std::size_t(std::ceil(r2 / (8.0 * pairs)));
  return std::max(overhead, std::clamp<std::size_t>(n / 32, 256, 4096));
}

DdaHistogram::DdaHistogram(const DdaOptions& o)
    : o_(o),
      bin_(2.0 * o.range / o.resolution),
      inv2s2_(1.0 / (2.0 * o.kernel_sigma * o.kernel_sigma)),
      R_(o.resolution),
      c_(o.resolution / 2),
      reach_(int(std::ceil(3.0 * o.kernel_sigma))),
      hist_(std::size_t(o.resolution) * o.resolution, 0.0) {}

void DdaHistogram::splat(Part& st, double chx, double chy, double w, double to_bins) const {
  const int R = R_, c = c_, reach = reach_;
  const double u = chx * to_bins + c, v = chy * to_bins + c;
  const int i0 = int(std::floor(u)) - reach, j0 = int(std::floor(v)) - reach;
  double wx[2 * 16 * 3 + 2], wy[2 * 16 * 3 + 2];
  const int span = 2 * reach + 2;
  double sx = 0, sy = 0;
  for (int k = 0; k < span; ++k) {
    const double ex = i0 + k - u, ey = j0 + k - v;
    wx[k] = std::exp(-ex * ex * inv2s2_), wy[k] = std::exp(-ey * ey * inv2s2_);
    sx += wx[k], sy += wy[k];
  }
  const double norm = w / (sx * sy);
  ++st.pairs;
  for (int b = 0; b < span; ++b) {
    const int y = j0 + b;
    if (y < 0 || y >= R) continue;
    double* row = st.h.data() + std::size_t(y) * R;
    const double wyb = wy[b] * norm;
    for (int a = 0; a < span; ++a) {
      const int x = i0 + a;
      if (x >= 0 && x < R) row[x] += wyb * wx[a];
    }
  }
}

DdaResult DdaHistogram::finish(double mean_eigenvalue) {
  DdaResult res;
  res.variant = o_.variant;
  res.bin = bin_;
  res.mean_eigenvalue = mean_eigenvalue;
  res.pairs = pairs_;
  res.sets = sets_;
  res.spacing = sets_ ? spacing_sum_ / sets_ : 0.0;
  double mean = 0;
  for (double v : hist_) mean += v;
  mean /= double(hist_.size());
  if (!(mean > 0))
    throw InputError(
        "dda: no differences fell in the window (too few points or too small a range)");
  for (double& v : hist_) v /= mean;
  res.histogram = CentredGrid{R_, std::move(hist_)};
  hist_.clear();
  return res;
}

}  // namespace bbn::detail
