// The --camera and --rotate texts of `bbn animate` (include/bbn/apps/mesh_view.hpp).
#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <string>
#include <vector>

#include "bbn/apps/mesh_view.hpp"
#include "bbn/core/error.hpp"

namespace bbn {
namespace {

/// A number in text[begin, end) (spaces trimmed), or nullopt-like false.
bool parse_number(const std::string& text, std::size_t begin, std::size_t end, double& x) {
  while (begin < end && text[begin] == ' ') ++begin;
  while (end > begin && text[end - 1] == ' ') --end;
  const auto [ptr, ec] = std::from_chars(text.data() + begin, text.data() + end, x);
  return begin < end && ec == std::errc() && ptr == text.data() + end && std::isfinite(x);
}

/// Comma-separated numbers of text[begin, end); false if any is not a finite number.
bool parse_numbers(const std::string& text, std::size_t begin, std::size_t end,
                   std::vector<double>& out) {
  out.clear();
  for (;;) {
    const std::size_t comma = std::min(text.find(',', begin), end);
    double x = 0;
    if (!parse_number(text, begin, comma, x)) return false;
    out.push_back(x);
    if (comma == end) return true;
    begin = comma + 1;
  }
}

}  // namespace

CameraSpec parse_camera(const std::string& text, CameraSpec base) {
  const auto bad = [&] {
    return InputError(fmt::format(
        "--camera '{}': expected AZIMUTH,ELEVATION or AZIMUTH,ELEVATION,FOV in degrees, "
        "elevation in [-89, 89], FOV in (1, 150), e.g. 30,20 or 30,20,35",
        text));
  };
  std::vector<double> v;
  if (!parse_numbers(text, 0, text.size(), v) || v.size() < 2 || v.size() > 3) throw bad();
  if (std::abs(v[1]) > 89) throw bad();
  if (v.size() == 3 && !(v[2] > 1 && v[2] < 150)) throw bad();
  base.azimuth = v[0], base.elevation = v[1];
  if (v.size() == 3) base.fov = v[2];
  return base;
}

Spin parse_rotation(const std::string& text) {
  const auto bad = [&] {
    return InputError(fmt::format(
        "--rotate '{}': expected AXIS:DEGREES per frame, AXIS x, y, z or three numbers a,b,c "
        "(not all zero), |DEGREES| <= 360, e.g. y:2 or 1,1,0:-3",
        text));
  };
  const auto colon = text.find(':');
  if (colon == std::string::npos) throw bad();
  Spin s;
  if (!parse_number(text, colon + 1, text.size(), s.degrees_per_frame) ||
      std::abs(s.degrees_per_frame) > 360)
    throw bad();
  std::size_t b = 0, e = colon;
  while (b < e && text[b] == ' ') ++b;
  while (e > b && text[e - 1] == ' ') --e;
  if (e == b + 1 && (text[b] == 'x' || text[b] == 'y' || text[b] == 'z')) {
    s.axis = {0, 0, 0};
    s.axis[std::size_t(text[b] - 'x')] = 1;
    return s;
  }
  std::vector<double> v;
  if (!parse_numbers(text, 0, colon, v) || v.size() != 3) throw bad();
  const Vec3 a{v[0], v[1], v[2]};
  const double l = std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
  if (!(l > 0) || !std::isfinite(l)) throw bad();
  s.axis = {a[0] / l, a[1] / l, a[2] / l};
  return s;
}

}  // namespace bbn
