#include "bbn/domain/sigma_v_map.hpp"

#include <fmt/format.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "bbn/core/error.hpp"
#include "bbn/domain/planar_domain.hpp"

namespace bbn {

void SigmaVMap::check(double m, const std::string& what) {
  if (std::isnan(m))
    throw InputError(fmt::format("σv map: {} is NaN (a multiplier must be > 0 or inf)", what));
  if (m == std::numeric_limits<double>::infinity()) return;
  if (!(m > 0))
    throw InputError(fmt::format("σv map: {} is {} (a multiplier must be > 0 or inf)", what, m));
  if (m < kMinMultiplier || m > kMaxMultiplier)
    throw InputError(fmt::format("σv map: {} is {}, outside [{:g}, {:g}] (or inf)", what, m,
                                 kMinMultiplier, kMaxMultiplier));
}

float SigmaVMap::weight(double m) {
  return std::isinf(m) ? 0.f : float(1.0 / (m * m));
}

double SigmaVMap::grey_multiplier(double g) {
  return std::exp2((g - 0.5) * 8);
}

SigmaVMap SigmaVMap::from_weights(Raster k) {
  SigmaVMap s;
  s.k_ = std::move(k);
  const auto [lo, hi] = std::minmax_element(s.k_.data.begin(), s.k_.data.end());
  s.k_min_ = *lo, s.k_max_ = *hi;
  return s;
}

SigmaVMap SigmaVMap::constant(double multiplier) {
  check(multiplier, "the constant multiplier");
  SigmaVMap s = from_weights(Raster(1, 1, 1, weight(multiplier)));
  s.description = fmt::format("constant {:g}", multiplier);
  return s;
}

SigmaVMap SigmaVMap::from_multipliers(const Raster& m) {
  if (m.empty() || m.channels != 1)
    throw InputError(
        fmt::format("σv map: a multiplier image must have 1 channel and pixels, got "
                    "{}×{} with {} channel(s)",
                    m.width, m.height, m.channels));
  Raster k(m.width, m.height, 1);
  for (int y = 0; y < m.height; ++y)
    for (int x = 0; x < m.width; ++x) {
      const double v = m.at(x, y);
      if (!(v >= kMinMultiplier && (v <= kMaxMultiplier || std::isinf(v))))
        check(v, fmt::format("pixel ({}, {})", x, y));
      k.at(x, y) = weight(v);
    }
  SigmaVMap s = from_weights(std::move(k));
  s.description = fmt::format("multipliers {}x{}", m.width, m.height);
  return s;
}

SigmaVMap SigmaVMap::from_grey(const Raster& grey) {
  if (grey.empty() || grey.channels != 1)
    throw InputError("σv map: a grey map must be a 1-channel image");
  Raster m(grey.width, grey.height, 1);
  for (std::size_t i = 0; i < m.data.size(); ++i) {
    const double g = grey.data[i];
    if (!(g >= 0 && g <= 1))
      throw InputError(fmt::format("σv map: grey value {} outside [0, 1]", g));
    m.data[i] = float(grey_multiplier(g));
  }
  SigmaVMap s = from_multipliers(m);
  s.description = fmt::format("grey {}x{}", grey.width, grey.height);
  return s;
}

SigmaVMap SigmaVMap::halves(double left, double right, int width, int height) {
  check(left, "the left half's multiplier");
  check(right, "the right half's multiplier");
  if (width < 1 || height < 1)
    throw InputError(fmt::format("σv map: halves needs a pixel grid, got {}×{}", width, height));
  const float kl = weight(left), kr = weight(right);
  Raster k(width, height, 1);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) k.at(x, y) = 2 * x + 1 < width ? kl : kr;
  SigmaVMap s = from_weights(std::move(k));
  s.description = fmt::format("halves {:g} {:g} {}x{}", left, right, width, height);
  return s;
}

SigmaVMap SigmaVMap::ramp(double left, double right, int width, int height) {
  check(left, "the ramp's left multiplier");
  check(right, "the ramp's right multiplier");
  if (std::isinf(left) || std::isinf(right))
    throw InputError("σv map: a ramp needs finite multipliers (use halves for inf)");
  if (width < 1 || height < 1)
    throw InputError(fmt::format("σv map: ramp needs a pixel grid, got {}×{}", width, height));
  Raster k(width, height, 1);
  const double ll = std::log(left), lr = std::log(right);
  for (int x = 0; x < width; ++x) {
    const double t = (x + 0.5) / width;
    const float kx = weight(std::exp(ll + (lr - ll) * t));
    for (int y = 0; y < height; ++y) k.at(x, y) = kx;
  }
  SigmaVMap s = from_weights(std::move(k));
  s.description = fmt::format("ramp {:g} {:g} {}x{}", left, right, width, height);
  return s;
}

void SigmaVMap::check_fits(const PlanarDomain& domain) const {
  if (!domain.has_raster() || domain.feature_dim() == 0)
    throw InputError(
        "a σv map needs a domain with features (--domain image:PATH or a --feature field)");
  if (is_constant()) return;
  if (k_.width != domain.raster_width() || k_.height != domain.raster_height())
    throw InputError(fmt::format("σv map: its grid is {}×{}, the domain's {}×{} (or give 1 pixel)",
                                 k_.width, k_.height, domain.raster_width(),
                                 domain.raster_height()));
}

float SigmaVMap::k(double x, double y, const PlanarDomain& domain) const {
  if (is_constant()) return k_.data[0];
  const double px = domain.pixel_size();
  return k_.bilinear(x / px, y / px, 0, domain.toroidal());
}

Raster sigma_v_area_element_raster(const PlanarDomain& domain, const BilateralMetric& metric,
                                   const SigmaVMap& map) {
  map.check_fits(domain);
  const int w = domain.raster_width(), h = domain.raster_height(), nv = domain.feature_dim();
  Raster out(w, h, 1);
  const Raster& grad = domain.gradient_raster();
  const Raster& k = map.weights();
  const double sp2 = metric.sigma_p * metric.sigma_p;
  tbb::parallel_for(0, h, [&](int j) {
    double G[8];
    for (int i = 0; i < w; ++i) {
      for (int c = 0; c < 2 * nv; ++c) G[c] = grad.at(i, j, c);
      // σv(x) = σv·m = σv/√k at the pixel centre, where the bilinear k is the pixel's own; k = 0
      // gives σv = ∞ (the flat element). √k and the division are exact for k = 1 (and for the
      // powers of 4 that constant multipliers 2^j give).
      const double kij = map.is_constant() ? k.data[0] : k.at(i, j);
      const BilateralMetric local{metric.sigma_p, kij > 0
                                                      ? metric.sigma_v / std::sqrt(kij)
                                                      : std::numeric_limits<double>::infinity()};
      out.at(i, j) = float(local.area_element(G, nv) * sp2);
    }
  });
  return out;
}

}  // namespace bbn
