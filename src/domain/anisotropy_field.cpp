// The J̇ field of anisotropic sampling (see domain/anisotropy_field.hpp).
#include "bbn/domain/anisotropy_field.hpp"

#include <fmt/format.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "bbn/core/error.hpp"
#include "bbn/domain/planar_domain.hpp"

namespace bbn {

namespace {

// Eigenvalues of the symmetric [[a, b], [b, c]], smaller first.
std::pair<double, double> eigenvalues(double a, double b, double c) {
  const double m = 0.5 * (a + c), r = std::hypot(0.5 * (a - c), b);
  return {m - r, m + r};
}

// J̇ = R(θ) diag(√k, 1/√k) R(θ)ᵀ as (a, b, c).
void stretch_jacobian(double k, double theta, float* abc) {
  const double s = std::sqrt(k), is = 1.0 / s;
  const double co = std::cos(theta), si = std::sin(theta);
  abc[0] = float(s * co * co + is * si * si);
  abc[1] = float((s - is) * co * si);
  abc[2] = float(s * si * si + is * co * co);
}

void check_stretch(double k, const char* what) {
  if (!(k >= 1) || !std::isfinite(k))
    throw InputError(fmt::format("{}: the stretch must be a finite number >= 1, got {}", what, k));
}

void check_extent(double w, double h) {
  if (!(w > 0 && h > 0) || !std::isfinite(w) || !std::isfinite(h))
    throw InputError(
        fmt::format("anisotropy field: the extent must be positive, got {} x {}", w, h));
}

}  // namespace

AnisotropyField AnisotropyField::from_jacobians(const Raster& abc, double width, double height,
                                                bool toroidal) {
  if (abc.empty() || abc.width < 1 || abc.height < 1)
    throw InputError("anisotropy field: the tensor image is empty");
  if (abc.channels != 3)
    throw InputError(fmt::format(
        "anisotropy field: need 3 channels (a, b, c of [[a, b], [b, c]]), got {}", abc.channels));
  check_extent(width, height);
  for (int j = 0; j < abc.height; ++j)
    for (int i = 0; i < abc.width; ++i) {
      const double a = abc.at(i, j, 0), b = abc.at(i, j, 1), c = abc.at(i, j, 2);
      if (!std::isfinite(a) || !std::isfinite(b) || !std::isfinite(c))
        throw InputError(fmt::format("anisotropy field: pixel ({}, {}) is not finite ({}, {}, {})",
                                     i, j, a, b, c));
      if (!(a > 0) || !(a * c - b * b > 0))
        throw InputError(fmt::format(
            "anisotropy field: pixel ({}, {}) is not symmetric positive definite: [[{}, {}], [{}, "
            "{}]]",
            i, j, a, b, b, c));
    }
  AnisotropyField f;
  f.jacobian_ = abc;
  f.width_ = width, f.height_ = height, f.toroidal_ = toroidal;
  f.description = fmt::format("file {}x{}", abc.width, abc.height);
  f.finish();
  return f;
}

AnisotropyField AnisotropyField::constant(double stretch, double angle, double width, double height,
                                          bool toroidal) {
  check_stretch(stretch, "constant anisotropy");
  if (!std::isfinite(angle))
    throw InputError(fmt::format("constant anisotropy: the angle must be finite, got {}", angle));
  check_extent(width, height);
  AnisotropyField f;
  f.jacobian_ = Raster(1, 1, 3);
  float abc[3];
  stretch_jacobian(stretch, angle, abc);
  for (int c = 0; c < 3; ++c) f.jacobian_.at(0, 0, c) = abc[c];
  f.width_ = width, f.height_ = height, f.toroidal_ = toroidal;
  f.description = fmt::format("constant k={} angle={}deg", stretch, angle * 180 / std::numbers::pi);
  f.finish();
  return f;
}

AnisotropyField AnisotropyField::rotating(double stretch, int resolution, double width,
                                          double height, bool toroidal) {
  check_stretch(stretch, "rotating anisotropy");
  if (resolution < 2)
    throw InputError(
        fmt::format("rotating anisotropy: resolution must be >= 2, got {}", resolution));
  check_extent(width, height);
  AnisotropyField f;
  const int gw = resolution, gh = std::max(2, int(std::lround(resolution * height / width)));
  f.jacobian_ = Raster(gw, gh, 3);
  tbb::parallel_for(0, gh, [&](int j) {
    for (int i = 0; i < gw; ++i) {
      const double x = (i + 0.5) * width / gw - 0.5 * width;
      const double y = (j + 0.5) * height / gh - 0.5 * height;
      float abc[3];
      stretch_jacobian(stretch, std::atan2(y, x) + 0.5 * std::numbers::pi, abc);
      for (int c = 0; c < 3; ++c) f.jacobian_.at(i, j, c) = abc[c];
    }
  });
  f.width_ = width, f.height_ = height, f.toroidal_ = toroidal;
  f.description = fmt::format("rotating k={} {}x{}", stretch, gw, gh);
  f.finish();
  return f;
}

void AnisotropyField::finish() {
  const Raster& J = jacobian_;
  metric_ = Raster(J.width, J.height, 3);
  inv_pixel_x_ = J.width / width_, inv_pixel_y_ = J.height / height_;
  double lo = std::numeric_limits<double>::infinity(), hi = 0, ratio = 1;
  bool id = true;
  for (int j = 0; j < J.height; ++j)
    for (int i = 0; i < J.width; ++i) {
      const double a = J.at(i, j, 0), b = J.at(i, j, 1), c = J.at(i, j, 2);
      id = id && a == 1 && b == 0 && c == 1;
      // M = J̇ᵀJ̇ = J̇² (J̇ symmetric).
      const double ma = a * a + b * b, mb = b * (a + c), mc = b * b + c * c;
      metric_.at(i, j, 0) = float(ma), metric_.at(i, j, 1) = float(mb);
      metric_.at(i, j, 2) = float(mc);
      const auto [l0, l1] =
          eigenvalues(metric_.at(i, j, 0), metric_.at(i, j, 1), metric_.at(i, j, 2));
      if (!(l0 > 0))
        throw InputError(fmt::format(
            "anisotropy field: pixel ({}, {}) is too close to singular (metric eigenvalue {})", i,
            j, l0));
      lo = std::min(lo, l0), hi = std::max(hi, l1), ratio = std::max(ratio, l1 / l0);
    }
  identity_ = id;
  lambda_min_ = id ? 1.0 : lo, lambda_max_ = id ? 1.0 : hi, ratio_max_ = id ? 1.0 : ratio;
}

void AnisotropyField::check_fits(const PlanarDomain& d) const {
  if (empty()) throw InputError("anisotropy field: empty");
  auto close = [](double a, double b) { return std::abs(a - b) <= 1e-9 * std::max(a, b); };
  if (!close(width_, d.width()) || !close(height_, d.height()))
    throw InputError(fmt::format("anisotropy field: its extent {} x {} is not the domain's {} x {}",
                                 width_, height_, d.width(), d.height()));
  if (toroidal_ != d.toroidal())
    throw InputError(fmt::format("anisotropy field: it is {}toroidal but the domain is {}",
                                 toroidal_ ? "" : "not ", d.toroidal() ? "toroidal" : "not"));
  const bool single = grid_width() == 1 && grid_height() == 1;
  if (d.has_raster() && !single &&
      (grid_width() != d.raster_width() || grid_height() != d.raster_height()))
    throw InputError(
        fmt::format("anisotropy field: its grid is {}x{} pixels but the domain's raster is {}x{}",
                    grid_width(), grid_height(), d.raster_width(), d.raster_height()));
}

Raster anisotropic_area_element_raster(const PlanarDomain& domain, const BilateralMetric& m,
                                       const AnisotropyField& field) {
  const bool raster = domain.has_raster();
  const int w = raster ? domain.raster_width() : field.grid_width();
  const int h = raster ? domain.raster_height() : field.grid_height();
  const double px = raster ? domain.pixel_size() : domain.width() / w;
  const double py = raster ? domain.pixel_size() : domain.height() / h;
  const int nv = raster && !m.spatial_only() ? domain.feature_dim() : 0;
  const Raster& grad = domain.gradient_raster();  // empty without a raster (nv = 0 then)
  Raster out(w, h, 1);
  const double sp2 = m.sigma_p * m.sigma_p;
  tbb::parallel_for(0, h, [&](int j) {
    double G[8], M[3], J[3];
    for (int i = 0; i < w; ++i) {
      for (int c = 0; c < 2 * nv; ++c) G[c] = grad.at(i, j, c);
      field.metric((i + 0.5) * px, (j + 0.5) * py, M);
      anisotropic_jtj(m, M, G, nv, J);
      out.at(i, j) = float(std::sqrt(std::max(0.0, J[0] * J[2] - J[1] * J[1])) * sp2);
    }
  });
  return out;
}

}  // namespace bbn
