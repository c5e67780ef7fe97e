#include "bbn/apps/stipple_pen.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "bbn/core/error.hpp"

namespace bbn {

std::size_t pen_dot_count(double mean_darkness, int width_px, int height_px, double pen_radius_px) {
  if (width_px <= 0 || height_px <= 0)
    throw InputError(fmt::format("pen_dot_count: empty image {}×{}", width_px, height_px));
  if (!(pen_radius_px > 0) || !std::isfinite(pen_radius_px))
    throw InputError(fmt::format("the pen radius must be positive, got {}", pen_radius_px));
  if (!(mean_darkness > 0) || !std::isfinite(mean_darkness))
    throw InputError(
        fmt::format("pen_dot_count: the mean darkness must be positive, got {}", mean_darkness));
  const double n = mean_darkness * double(width_px) * height_px /
                   (std::numbers::pi * pen_radius_px * pen_radius_px);
  return std::size_t(std::max(1.0, std::round(std::min(n, 1e15))));
}

double stipple_mean_ink(const StippleResult& r, double scale) {
  const Raster img = scale == 1 ? render_stipple_luma(r) : luma(render_stipple(r, scale));
  double ink = 0;
  for (float v : img.data) ink += 1.0 - v;  // serial: the same sum whatever the thread count
  return ink / double(img.pixels());
}

PenStipple stipple_pen(const Raster& image, StippleOptions o, const PenSearchOptions& search) {
  if (o.dot_mode != DotMode::Uniform || !(o.pen_radius_px > 0))
    throw InputError("stipple_pen: needs uniform dots and a positive pen radius");
  if (search.max_runs < 1 || !(search.tolerance >= 0) || !(search.measure_scale > 0))
    throw InputError("stipple_pen: needs at least one run, a tolerance >= 0 and a scale > 0");
  o.dots = 1;  // plan_stipple's check only; the plan does not depend on N
  const StipplePlan plan = plan_stipple(image, o);
  const double target = plan.mean_darkness;
  const double max_dots = search.max_dots ? double(search.max_dots) : 1e15;
  PenStipple out;
  double best = 0,
         n = std::min(max_dots,
                      double(pen_dot_count(target, image.width, image.height, o.pen_radius_px)));
  double elasticity = 1;
  for (int run = 0; run < search.max_runs; ++run) {
    o.dots = std::size_t(n);
    StippleResult r = stipple(plan, stipple_darts(plan, o), image, o);
    const double ink = stipple_mean_ink(r, search.measure_scale);
    out.counts.push_back(o.dots);
    out.mean_inks.push_back(ink);
    const double miss = std::abs(ink / target - 1);
    if (run == 0 || miss < best) out.result = std::move(r), best = miss;
    if (miss < search.tolerance || !(ink > 0)) break;
    const std::size_t k = out.counts.size();
    if (k >= 2 && out.counts[k - 1] != out.counts[k - 2])
      elasticity = std::clamp(std::log(out.mean_inks[k - 1] / out.mean_inks[k - 2]) /
                                  std::log(double(out.counts[k - 1]) / double(out.counts[k - 2])),
                              0.2, 2.0);
    const double step =
        std::clamp(std::log(target / ink) / elasticity, -std::log(4.0), std::log(4.0));
    const double next = std::clamp(std::round(n * std::exp(step)), 1.0, max_dots);
    if (next == n) break;  // at the bound (or a step below one dot): nothing left to try
    n = next;
  }
  return out;
}

}  // namespace bbn
