#include "bbn/domain/planar_domain.hpp"

#include <fmt/format.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include "bbn/core/error.hpp"

namespace bbn {

PlanarDomain PlanarDomain::unit_square(bool toroidal) {
  PlanarDomain d;
  d.toroidal_ = toroidal;
  return d;
}

PlanarDomain PlanarDomain::pixel_grid(int width, int height, bool toroidal) {
  if (width < 1 || height < 1)
    throw InputError(
        fmt::format("a pixel grid needs at least 1×1 pixels, got {}×{}", width, height));
  PlanarDomain d;
  d.toroidal_ = toroidal;
  d.pixel_ = 1.0 / std::sqrt(double(width) * height);  // as from_raster computes it
  d.width_ = width * d.pixel_;
  d.height_ = height * d.pixel_;
  return d;
}

PlanarDomain PlanarDomain::analytic(AnalyticFeature f, bool toroidal, int resolution,
                                    const FeatureFieldOptions& fit) {
  if (resolution < 8) throw InputError(fmt::format("resolution must be >= 8, got {}", resolution));
  Raster r(resolution, resolution, 1);
  for (int j = 0; j < resolution; ++j)
    for (int i = 0; i < resolution; ++i) {
      const double x = (i + 0.5) / resolution, y = (j + 0.5) / resolution;
      float v = 0;
      switch (f) {
        case AnalyticFeature::Step:
          v = x > 0.5 ? 1.f : 0.f;
          break;
        case AnalyticFeature::Ramp:
          v = float(x);
          break;
        case AnalyticFeature::Circle:
          v = (x - 0.5) * (x - 0.5) + (y - 0.5) * (y - 0.5) < 0.0625 ? 1.f : 0.f;
          break;
      }
      r.at(i, j) = v;
    }
  return from_raster(r, toroidal, fit);
}

PlanarDomain PlanarDomain::from_raster(const Raster& features, bool toroidal,
                                       const FeatureFieldOptions& fit) {
  if (features.width < 2 || features.height < 2)
    throw InputError(fmt::format("a feature raster needs at least 2×2 pixels, got {}×{}",
                                 features.width, features.height));
  if (features.channels < 1 || features.channels > 4)
    throw InputError(fmt::format("features must have 1 to 4 channels, got {}", features.channels));
  for (float v : features.data)
    if (!std::isfinite(v)) throw InputError("the feature raster contains NaN or infinite values");
  if (fit.fit_radius < 1 || fit.fit_radius > 32)
    throw InputError(
        fmt::format("the local fit radius {} must be in [1, 32] pixels", fit.fit_radius));
  PlanarDomain d;
  d.toroidal_ = toroidal;
  d.pixel_ = 1.0 / std::sqrt(double(features.width) * features.height);
  d.width_ = features.width * d.pixel_;
  d.height_ = features.height * d.pixel_;
  LocalFitResult r = fit_raster(features, fit.fit_radius, fit.fit_order, toroidal);
  d.value_ = std::move(r.value);
  d.gradient_ = std::move(r.gradient);
  d.nearest_gradient_ = fit.gradient == GradientLookup::Nearest;
  const float per_unit = float(1.0 / d.pixel_);  // per-pixel derivatives → per unit of position
  for (float& g : d.gradient_.data) g *= per_unit;
  return d;
}

int PlanarDomain::pixel_x(double x) const {
  const int i = int(std::floor(x / pixel_));
  return toroidal_ ? Raster::wrap(i, value_.width) : std::clamp(i, 0, value_.width - 1);
}
int PlanarDomain::pixel_y(double y) const {
  const int j = int(std::floor(y / pixel_));
  return toroidal_ ? Raster::wrap(j, value_.height) : std::clamp(j, 0, value_.height - 1);
}

void PlanarDomain::gradient(double x, double y, double* G) const {
  if (nearest_gradient_) {
    const int i = pixel_x(x), j = pixel_y(y);
    for (int c = 0; c < gradient_.channels; ++c) G[c] = gradient_.at(i, j, c);
    return;
  }
  const double px = x / pixel_, py = y / pixel_;
  for (int c = 0; c < gradient_.channels; ++c) G[c] = gradient_.bilinear(px, py, c, toroidal_);
}

Eigen::Matrix2d PlanarDomain::jtj(double x, double y, const BilateralMetric& m) const {
  Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor> G(feature_dim(), 2);
  if (feature_dim() > 0) gradient(x, y, G.data());
  return m.jtj(G);
}

double PlanarDomain::area_element(double x, double y, const BilateralMetric& m) const {
  if (!has_raster() || m.spatial_only()) return m.inv_sigma_p() * m.inv_sigma_p();
  double G[8];
  gradient(x, y, G);
  return m.area_element(G, feature_dim());
}

Raster PlanarDomain::area_element_raster(const BilateralMetric& m) const {
  if (!has_raster()) return {};
  Raster out(value_.width, value_.height, 1);
  const double sp2 = m.sigma_p * m.sigma_p;
  const int nv = feature_dim();
  tbb::parallel_for(0, value_.height, [&](int j) {
    double G[8];
    for (int i = 0; i < value_.width; ++i) {
      for (int c = 0; c < 2 * nv; ++c) G[c] = gradient_.at(i, j, c);
      out.at(i, j) = float(m.area_element(G, nv) * sp2);
    }
  });
  return out;
}

double PlanarDomain::lifted_area(const BilateralMetric& m) const {
  const double ip2 = m.inv_sigma_p() * m.inv_sigma_p();
  if (!has_raster() || m.spatial_only()) return area() * ip2;
  const Raster a = area_element_raster(m);
  double s = 0;
  for (float v : a.data) s += v;
  return s * pixel_ * pixel_ * ip2;
}

AnalyticFeature parse_analytic_feature(const std::string& name) {
  if (name == "step") return AnalyticFeature::Step;
  if (name == "ramp") return AnalyticFeature::Ramp;
  if (name == "circle") return AnalyticFeature::Circle;
  throw InputError(fmt::format("unknown feature '{}': use step, ramp or circle", name));
}

GradientLookup parse_gradient_lookup(const std::string& name) {
  if (name == "bilinear") return GradientLookup::Bilinear;
  if (name == "nearest") return GradientLookup::Nearest;
  throw InputError(fmt::format("unknown gradient lookup '{}': use bilinear or nearest", name));
}

std::string to_string(GradientLookup g) {
  return g == GradientLookup::Nearest ? "nearest" : "bilinear";
}

}  // namespace bbn
