// The structure-tensor field (domain/anisotropy_sources.hpp): S = G_σ * (∇v ∇vᵀ) per pixel, its
// closed-form eigen-decomposition, and J̇ with det 1 stretched along the structure.
#include "bbn/domain/anisotropy_sources.hpp"

#include <fmt/format.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "bbn/core/error.hpp"
#include "bbn/domain/planar_domain.hpp"

namespace bbn {

namespace {

// Below this trace of S (per-pixel gradients, v in [0, 1]: |∇v| ≈ 1e-5 per pixel, far under one
// 8-bit level) the structure is "negligible" and J̇ = I: the float rounding of a flat image's
// fitted gradient (≈ 1e-7) does not get a direction.
constexpr double kNegligibleTrace = 1e-10;

// Every channel of `in` smoothed by the Gaussian of standard deviation sigma (pixels), truncated
// at r = ⌈3σ⌉ and normalised to sum 1: a horizontal then a vertical pass, borders clamped or
// wrapped on the torus. Each output is a sum in a fixed order (threads split rows only).
Raster gaussian_blur(const Raster& in, double sigma, bool periodic) {
  const int r = std::max(1, int(std::ceil(3 * sigma)));
  std::vector<double> g(2 * std::size_t(r) + 1);
  double sum = 0;
  for (int i = -r; i <= r; ++i) sum += g[i + r] = std::exp(-0.5 * i * i / (sigma * sigma));
  for (double& v : g) v /= sum;
  const int w = in.width, h = in.height;
  auto edge = [&](int i, int n) { return periodic ? Raster::wrap(i, n) : std::clamp(i, 0, n - 1); };
  Raster tmp(w, h, in.channels), out(w, h, in.channels);
  for (int c = 0; c < in.channels; ++c) {
    tbb::parallel_for(0, h, [&](int y) {
      for (int x = 0; x < w; ++x) {
        double s = 0;
        for (int t = -r; t <= r; ++t) s += g[t + r] * in.at(edge(x + t, w), y, c);
        tmp.at(x, y, c) = float(s);
      }
    });
    tbb::parallel_for(0, h, [&](int y) {
      for (int x = 0; x < w; ++x) {
        double s = 0;
        for (int t = -r; t <= r; ++t) s += g[t + r] * tmp.at(x, edge(y + t, h), c);
        out.at(x, y, c) = float(s);
      }
    });
  }
  return out;
}

}  // namespace

AnisotropyField structure_tensor_field(const PlanarDomain& domain,
                                       const StructureTensorOptions& o) {
  if (!domain.has_raster())
    throw InputError(
        "anisotropy structure: the domain has no feature raster (use an image domain or a "
        "--feature field)");
  if (!(o.sigma > 0) || !std::isfinite(o.sigma) || o.sigma > 100)
    throw InputError(
        fmt::format("anisotropy structure: sigma must be in (0, 100] pixels, got {}", o.sigma));
  if (!(o.max_ratio >= 1) || !std::isfinite(o.max_ratio) || o.max_ratio > 1000)
    throw InputError(
        fmt::format("anisotropy structure: the ratio must be in [1, 1000], got {}", o.max_ratio));
  const int w = domain.raster_width(), h = domain.raster_height(), nv = domain.feature_dim();
  const double px = domain.pixel_size();
  // ∇v∇vᵀ summed over the feature channels, gradients per pixel (so the threshold is unitless).
  const Raster& g = domain.gradient_raster();
  Raster t(w, h, 3, 0.f);
  tbb::parallel_for(0, h, [&](int j) {
    for (int i = 0; i < w; ++i) {
      double xx = 0, xy = 0, yy = 0;
      for (int k = 0; k < nv; ++k) {
        const double gx = g.at(i, j, 2 * k) * px, gy = g.at(i, j, 2 * k + 1) * px;
        xx += gx * gx, xy += gx * gy, yy += gy * gy;
      }
      t.at(i, j, 0) = float(xx), t.at(i, j, 1) = float(xy), t.at(i, j, 2) = float(yy);
    }
  });
  const Raster s = gaussian_blur(t, o.sigma, domain.toroidal());
  Raster abc(w, h, 3, 0.f);
  tbb::parallel_for(0, h, [&](int j) {
    for (int i = 0; i < w; ++i) {
      const double p = s.at(i, j, 0), q = s.at(i, j, 1), r = s.at(i, j, 2);
      const double tr = p + r, half = 0.5 * (p - r);
      const double d = std::sqrt(half * half + q * q);  // (μ1 − μ2) / 2
      double a = 1, b = 0, c = 1;
      if (tr > kNegligibleTrace && d > 0) {
        const double coherence = (2 * d / tr) * (2 * d / tr);
        const double ratio = 1 + (o.max_ratio - 1) * std::min(1.0, coherence);
        // e1 = (cos φ, sin φ) across the structure (along the gradient), φ = ½ atan2(2q, p − r);
        // J̇ = (1/√ratio) e1e1ᵀ + √ratio e2e2ᵀ, e2 = (−sin φ, cos φ) along it.
        const double phi = 0.5 * std::atan2(q, half);
        const double cs = std::cos(phi), sn = std::sin(phi);
        const double across = 1 / std::sqrt(ratio), along = std::sqrt(ratio);
        a = across * cs * cs + along * sn * sn;
        b = (across - along) * cs * sn;
        c = across * sn * sn + along * cs * cs;
      }
      abc.at(i, j, 0) = float(a), abc.at(i, j, 1) = float(b), abc.at(i, j, 2) = float(c);
    }
  });
  AnisotropyField f =
      AnisotropyField::from_jacobians(abc, domain.width(), domain.height(), domain.toroidal());
  f.description = fmt::format("structure sigma={:g} ratio={:g}", o.sigma, o.max_ratio);
  return f;
}

}  // namespace bbn
