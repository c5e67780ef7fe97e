#include "bbn/apps/stipple_page.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>

#include "bbn/core/error.hpp"

namespace bbn {

namespace {
constexpr double kMmPerInch = 25.4, kCssPxPerInch = 96;
double mm_per(LengthUnit u) {
  switch (u) {
    case LengthUnit::Mm:
      return 1;
    case LengthUnit::Cm:
      return 10;
    case LengthUnit::In:
      return kMmPerInch;
    case LengthUnit::Px:
      break;
  }
  return kMmPerInch / kCssPxPerInch;
}
}  // namespace

const char* to_string(LengthUnit u) {
  switch (u) {
    case LengthUnit::Mm:
      return "mm";
    case LengthUnit::Cm:
      return "cm";
    case LengthUnit::In:
      return "in";
    case LengthUnit::Px:
      break;
  }
  return "px";
}

Length parse_length(const std::string& s, const std::string& option) {
  Length l;
  const char* end = s.data() + s.size();
  const auto [p, ec] = std::from_chars(s.data(), end, l.value);
  const std::string unit(p, end);
  bool known = true;
  if (unit == "mm") {
    l.unit = LengthUnit::Mm;
  } else if (unit == "cm") {
    l.unit = LengthUnit::Cm;
  } else if (unit == "in") {
    l.unit = LengthUnit::In;
  } else if (unit == "px" || unit.empty()) {
    l.unit = LengthUnit::Px;
  } else {
    known = false;
  }
  if (ec != std::errc() || !known || !std::isfinite(l.value) || !(l.value > 0))
    throw InputError(fmt::format(
        "{} '{}': expected a positive length with a unit mm, cm, in or px (e.g. 200mm, 8in)",
        option, s));
  return l;
}

double to_mm(Length l) {
  return l.value * mm_per(l.unit);
}

std::string to_string(Length l) {
  return fmt::format("{}{}", l.value, to_string(l.unit));
}

double SvgPage::image_px_per_mm() const {
  return image_px_per_unit / mm_per(unit);
}

double SvgPage::to_image_px(Length l) const {
  if (unit == LengthUnit::Px && l.unit == LengthUnit::Px) return l.value * image_px_per_unit;
  return to_mm(l) * image_px_per_mm();
}

SvgPage svg_page(int width_px, int height_px, std::optional<Length> longer_side) {
  if (width_px <= 0 || height_px <= 0)
    throw InputError(fmt::format("an SVG page needs an image, got {}×{}", width_px, height_px));
  SvgPage p;
  p.width_px = width_px, p.height_px = height_px;
  if (!longer_side) {
    p.width = width_px, p.height = height_px;
    return p;
  }
  // The longer side is the given value exactly (no round trip through the factor), the other one
  // follows the aspect: 200mm on 640×427 is 200mm × 133.4375mm.
  const double longer = std::max(width_px, height_px), v = longer_side->value;
  p.unit = longer_side->unit;
  p.image_px_per_unit = longer / v;
  p.width = width_px >= height_px ? v : v * width_px / longer;
  p.height = height_px >= width_px ? v : v * height_px / longer;
  return p;
}

std::string svg_size_attributes(const SvgPage& p) {
  const char* u = p.unit == LengthUnit::Px ? "" : to_string(p.unit);
  return fmt::format(" width=\"{}{}\" height=\"{}{}\" viewBox=\"0 0 {} {}\"", p.width, u, p.height,
                     u, p.width_px, p.height_px);
}

}  // namespace bbn
