#include "bbn/apps/stipple_tone.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <vector>

#include "bbn/apps/stipple.hpp"  // luma
#include "bbn/core/error.hpp"

namespace bbn {

void validate(const ToneAdjust& t) {
  if (t.levels) {
    const double b = t.levels->black, w = t.levels->white;
    if (!(b >= 0 && w <= 1 && b < w))
      throw InputError(fmt::format(
          "--levels {}:{}: the black and white points must satisfy 0 <= BLACK < WHITE <= 1", b, w));
  }
  if (!(t.auto_levels_percent >= 0 && t.auto_levels_percent < 50))
    throw InputError(fmt::format("--auto-levels must be a percentage in [0, 50), got {}",
                                 t.auto_levels_percent));
  if (t.levels && t.auto_levels_percent > 0)
    throw InputError("--levels and --auto-levels both set the black and white points: give one");
  if (!(t.gamma > 0) || !std::isfinite(t.gamma))
    throw InputError(fmt::format("--gamma must be positive, got {}", t.gamma));
  if (!(t.white_cutoff > 0) || std::isnan(t.white_cutoff))
    throw InputError(
        fmt::format("--white-cutoff must be in (0, 1] (1: off), got {}", t.white_cutoff));
}

namespace {
// The p-th percentile of the values (nearest rank on the sorted values: index round(p/100·(n−1))).
double percentile(std::vector<float>& v, double p) {
  const std::size_t k = std::size_t(std::llround(p / 100.0 * double(v.size() - 1)));
  std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(k), v.end());
  return v[k];
}
}  // namespace

ToneAdjustment adjust_tone(const Raster& image, const ToneAdjust& t) {
  validate(t);
  if (image.channels != 1 && image.channels != 3)
    throw InputError(
        fmt::format("stipple: expected a grey or RGB image, got {} channels", image.channels));
  ToneAdjustment out;
  out.image = image;
  if (t.identity() || image.pixels() == 0) return out;
  out.levels = t.levels;
  if (t.auto_levels_percent > 0) {
    std::vector<float> l = luma(image).data;
    const double b = percentile(l, t.auto_levels_percent);
    const double w = percentile(l, 100.0 - t.auto_levels_percent);
    if (w - b > 1e-6) out.levels = ToneLevels{b, w};
  }
  const bool lv = out.levels.has_value();
  const double b = lv ? out.levels->black : 0, scale = lv ? 1.0 / (out.levels->white - b) : 1;
  const bool gamma = t.gamma != 1;
  for (float& f : out.image.data) {
    double v = f;
    if (lv) v = std::clamp((v - b) * scale, 0.0, 1.0);
    if (t.invert) v = 1.0 - v;
    if (gamma) v = 1.0 - std::pow(std::clamp(1.0 - v, 0.0, 1.0), t.gamma);
    f = float(v);
  }
  if (t.white_cutoff < 1) {
    const Raster l = luma(out.image);
    const std::size_t n = out.image.pixels();
    for (std::size_t i = 0; i < n; ++i)
      if (l.data[i] >= t.white_cutoff)
        for (int c = 0; c < out.image.channels; ++c) out.image.plane(c)[i] = 1.f;
  }
  return out;
}

const Raster& toned_image(const Raster& image, const ToneAdjust& t, Raster& storage) {
  if (t.identity()) return image;
  storage = adjust_tone(image, t).image;
  return storage;
}

ToneLevels parse_tone_levels(const std::string& s) {
  const std::size_t colon = s.find(':');
  auto number = [&](const std::string& part, double& v) {
    if (part.empty()) return false;
    char* end = nullptr;
    v = std::strtod(part.c_str(), &end);
    return end == part.c_str() + part.size() && std::isfinite(v);
  };
  ToneLevels l;
  if (colon == std::string::npos || !number(s.substr(0, colon), l.black) ||
      !number(s.substr(colon + 1), l.white))
    throw InputError(fmt::format(
        "--levels '{}': expected BLACK:WHITE, two numbers in [0, 1] (e.g. 0.05:0.8)", s));
  ToneAdjust t;
  t.levels = l;
  validate(t);
  return l;
}

}  // namespace bbn
