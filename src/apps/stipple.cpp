#include "bbn/apps/stipple.hpp"

#include <fmt/format.h>

#include <cmath>
#include <numbers>

#include "bbn/core/error.hpp"

namespace bbn {

StippleResult stipple(const Raster& grey, const StippleOptions& o) {
  if (grey.channels != 1) throw InputError("stipple: a grey image is expected");
  if (!(o.gamma > 0) || !std::isfinite(o.gamma))
    throw InputError(fmt::format("the tone curve's gamma must be positive, got {}", o.gamma));
  StippleResult r;
  r.width_px = grey.width, r.height_px = grey.height;
  r.domain = PlanarDomain::from_raster(grey, false);
  // Tone: darkness = 1 − grey; white stays empty (importance 0 draws no dart).
  Raster importance(grey.width, grey.height, 1);
  double sum = 0;
  for (std::size_t i = 0; i < grey.pixels(); ++i) {
    const double dark = std::clamp(1.0 - double(grey.data[i]), 0.0, 1.0);
    importance.data[i] = float(std::pow(dark, o.gamma));
    sum += dark;
  }
  r.mean_darkness = sum / double(grey.pixels());
  if (r.mean_darkness <= 1e-6) throw InputError("the image is white: there is nothing to stipple");
  DartThrowingOptions d;
  d.target_count = o.dots;
  d.metric = BilateralMetric{1.0, o.sigma_v};
  d.importance = &importance;
  d.max_radius_ratio = o.max_radius_ratio;
  d.conflict = o.conflict;
  d.seed = o.seed;
  d.progress = o.progress;
  r.sampling = throw_darts(r.domain, d);
  // Uniform dots whose total area equals the image's total darkness (overlaps aside).
  const double area_px = double(grey.width) * grey.height;
  r.dot_radius_px =
      std::sqrt(r.mean_darkness * area_px / (std::numbers::pi * double(r.sampling.samples.size())));
  return r;
}

std::string stipple_svg(const StippleResult& r) {
  const double to_px = 1.0 / r.domain.pixel_size();
  fmt::memory_buffer b;
  auto out = std::back_inserter(b);
  fmt::format_to(out,
                 "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
                 "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{0}\" height=\"{1}\" "
                 "viewBox=\"0 0 {0} {1}\">\n"
                 "<rect width=\"{0}\" height=\"{1}\" fill=\"white\"/>\n<g fill=\"black\">\n",
                 r.width_px, r.height_px);
  const auto& s = r.sampling.samples;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const auto p = s.position(i);
    fmt::format_to(out, "<circle cx=\"{:.3f}\" cy=\"{:.3f}\" r=\"{:.3f}\"/>\n", p[0] * to_px,
                   p[1] * to_px, r.dot_radius_px);
  }
  fmt::format_to(out, "</g>\n</svg>\n");
  return fmt::to_string(b);
}

Raster render_stipple(const StippleResult& r, double scale) {
  if (!(scale > 0) || !std::isfinite(scale))
    throw InputError(fmt::format("the render scale must be positive, got {}", scale));
  const int w = std::max(1, int(std::lround(r.width_px * scale)));
  const int h = std::max(1, int(std::lround(r.height_px * scale)));
  Raster img(w, h, 1, 1.f);
  const double to_px = scale / r.domain.pixel_size();
  const double rad = r.dot_radius_px * scale;
  const auto& s = r.sampling.samples;
  // Coverage of each pixel by a disk, from the signed distance of its centre (a 1-pixel ramp), and
  // composited "over": the ink of overlapping dots multiplies.
  for (std::size_t i = 0; i < s.size(); ++i) {
    const auto p = s.position(i);
    const double cx = p[0] * to_px, cy = p[1] * to_px;
    const int x0 = std::max(0, int(std::floor(cx - rad - 1))), x1 = std::min(w - 1, int(cx + rad + 1));
    const int y0 = std::max(0, int(std::floor(cy - rad - 1))), y1 = std::min(h - 1, int(cy + rad + 1));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const double d = std::hypot(x + 0.5 - cx, y + 0.5 - cy);
        const double cov = std::clamp(rad - d + 0.5, 0.0, 1.0);
        if (cov > 0) img.at(x, y) *= float(1.0 - cov);
      }
  }
  return img;
}

}  // namespace bbn
