#include "bbn/domain/discrete_domain.hpp"

#include <fmt/format.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "bbn/core/error.hpp"

namespace bbn {

DiscreteDomain DiscreteDomain::from_planar(const PlanarDomain& domain,
                                           const DiscreteDomainOptions& o) {
  o.metric.validate();
  if (!domain.has_raster())
    throw InputError(
        "a discrete domain needs a planar domain with a pixel grid (an image or a feature field); "
        "for the plain square or torus use DiscreteDomain::grid(width, height, toroidal)");
  DiscreteDomain d;
  d.metric_ = o.metric;
  d.planar_ = std::make_shared<const PlanarDomain>(domain);
  d.toroidal_ = domain.toroidal();
  d.width_ = domain.width();
  d.height_ = domain.height();
  d.grid_w_ = domain.raster_width();
  d.grid_h_ = domain.raster_height();
  d.feature_dim_ = domain.feature_dim();
  const std::size_t n = std::size_t(d.grid_w_) * d.grid_h_;
  const double h = domain.pixel_size();
  d.position_.resize(2 * n);
  d.feature_.resize(n * d.feature_dim_);
  d.weight_.assign(n, h * h);
  d.jtj_.resize(3 * n);
  const int nv = d.feature_dim_;
  tbb::parallel_for(0, d.grid_h_, [&](int j) {
    double G[8];
    for (int i = 0; i < d.grid_w_; ++i) {
      const std::size_t k = std::size_t(j) * d.grid_w_ + i;
      const double x = (i + 0.5) * h, y = (j + 0.5) * h;
      d.position_[2 * k] = x;
      d.position_[2 * k + 1] = y;
      domain.feature(x, y, &d.feature_[k * nv]);
      domain.gradient(x, y, G);
      // Eq. 4: JᵀJ = I/σp² + ∇vᵀ∇v/σv².
      const double ip2 = o.metric.inv_sigma_p() * o.metric.inv_sigma_p();
      const double iv2 = o.metric.inv_sigma_v() * o.metric.inv_sigma_v();
      double a = ip2, b = 0, c = ip2;
      for (int ch = 0; ch < nv && iv2 > 0; ++ch) {
        a += G[2 * ch] * G[2 * ch] * iv2;
        b += G[2 * ch] * G[2 * ch + 1] * iv2;
        c += G[2 * ch + 1] * G[2 * ch + 1] * iv2;
      }
      d.jtj_[3 * k] = a, d.jtj_[3 * k + 1] = b, d.jtj_[3 * k + 2] = c;
    }
  });
  d.finish(o.importance, o.max_radius_ratio);
  return d;
}

DiscreteDomain DiscreteDomain::grid(int width, int height, bool toroidal,
                                    const DiscreteDomainOptions& o) {
  o.metric.validate();
  if (width < 2 || height < 2)
    throw InputError(
        fmt::format("a grid domain needs at least 2×2 points, got {}×{}", width, height));
  DiscreteDomain d;
  d.metric_ = o.metric;
  d.toroidal_ = toroidal;
  const double h = 1.0 / std::sqrt(double(width) * height);
  d.width_ = width * h;
  d.height_ = height * h;
  d.grid_w_ = width;
  d.grid_h_ = height;
  const std::size_t n = std::size_t(width) * height;
  d.position_.resize(2 * n);
  d.weight_.assign(n, h * h);
  d.jtj_.resize(3 * n);
  const double ip2 = o.metric.inv_sigma_p() * o.metric.inv_sigma_p();
  for (int j = 0; j < height; ++j)
    for (int i = 0; i < width; ++i) {
      const std::size_t k = std::size_t(j) * width + i;
      d.position_[2 * k] = (i + 0.5) * h;
      d.position_[2 * k + 1] = (j + 0.5) * h;
      d.jtj_[3 * k] = ip2, d.jtj_[3 * k + 1] = 0, d.jtj_[3 * k + 2] = ip2;
    }
  d.finish(o.importance, o.max_radius_ratio);
  return d;
}

void DiscreteDomain::finish(const Raster* importance, double max_radius_ratio) {
  const std::size_t n = size();
  if (importance) {
    if (!(max_radius_ratio >= 1))
      throw InputError(fmt::format("max_radius_ratio must be >= 1, got {}", max_radius_ratio));
    if (importance->channels != 1 || importance->width != grid_w_ || importance->height != grid_h_)
      throw InputError(fmt::format(
          "the importance field must be one channel on the domain's {}×{} grid, got {}×{}×{}",
          grid_w_, grid_h_, importance->width, importance->height, importance->channels));
    double imax = 0;
    for (float v : importance->data) {
      if (!std::isfinite(v) || v < 0)
        throw InputError("the importance field must be finite and non-negative");
      imax = std::max(imax, double(v));
    }
    if (!(imax > 0)) throw InputError("the importance field is zero everywhere: nothing to sample");
    // r(x) = r_min/√(I/I_max), capped at ratio·r_min: 1/r² ∝ max(I/I_max, 1/ratio²).
    const double floor_density = 1.0 / (max_radius_ratio * max_radius_ratio);
    density_.resize(n);
    for (std::size_t k = 0; k < n; ++k)
      density_[k] = std::max(double(importance->data[k]) / imax, floor_density);
    adaptive_ = true;
  }
  mass_.resize(n);
  energy_weight_.resize(n);
  total_mass_ = lifted_area_ = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const double* J = &jtj_[3 * k];
    const double a = weight_[k] * std::sqrt(std::max(0.0, J[0] * J[2] - J[1] * J[1]));  // w·√det
    const double rho = density(k);
    lifted_area_ += a;
    mass_[k] = a * rho;
    energy_weight_[k] = a * rho * rho;
    total_mass_ += mass_[k];
  }
}

void DiscreteDomain::project(double* p) const {
  if (toroidal_) {
    p[0] -= width_ * std::floor(p[0] / width_);
    p[1] -= height_ * std::floor(p[1] / height_);
    if (p[0] >= width_) p[0] = 0;  // floor rounding at the seam
    if (p[1] >= height_) p[1] = 0;
  } else {
    p[0] = std::clamp(p[0], 0.0, width_);
    p[1] = std::clamp(p[1], 0.0, height_);
  }
}

void DiscreteDomain::feature_at(const double* p, double* v) const {
  if (planar_ && feature_dim_ > 0) planar_->feature(p[0], p[1], v);
}

}  // namespace bbn
