// Plotter fills: the pen strokes of each dot (spiral, hatch, concentric circles), the --plotter
// spec, the colour palette of the layers and the plan with its lengths and time estimate. See
// include/bbn/apps/stipple_plot.hpp.
#include "bbn/apps/stipple_plot.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>

#include "bbn/core/error.hpp"

namespace bbn {

const char* to_string(PlotterMode m) {
  switch (m) {
    case PlotterMode::Spiral:
      return "spiral";
    case PlotterMode::Hatch:
      return "hatch";
    case PlotterMode::Circle:
      return "circle";
    case PlotterMode::Tsp:
      return "tsp";
    case PlotterMode::Circles:
      break;
  }
  return "circles";
}

namespace {

double positive_number(const std::string& v, const std::string& what) {
  double x = 0;
  const auto [p, ec] = std::from_chars(v.data(), v.data() + v.size(), x);
  if (ec != std::errc() || p != v.data() + v.size() || !std::isfinite(x) || !(x > 0))
    throw InputError(fmt::format("{}: expected a positive number, got '{}'", what, v));
  return x;
}

}  // namespace

PlotterSpec parse_plotter_spec(const std::string& s, const std::string& option) {
  PlotterSpec spec;
  bool tsp = false, fill = false, circles = false;
  std::vector<std::string> seen;
  auto fail = [&](const std::string& why) {
    return InputError(fmt::format("{} '{}': {}", option, s, why));
  };
  std::size_t start = 0;
  while (start <= s.size() && !s.empty()) {
    const std::size_t comma = std::min(s.find(',', start), s.size());
    const std::string item = s.substr(start, comma - start);
    start = comma + 1;
    const std::size_t eq = item.find('=');
    const std::string key = item.substr(0, eq),
                      value = eq == std::string::npos ? std::string() : item.substr(eq + 1);
    if (key.empty()) throw fail("an empty item (expected e.g. fill=spiral,pen=0.3mm)");
    if (std::find(seen.begin(), seen.end(), key) != seen.end())
      throw fail(fmt::format("'{}' is given twice", key));
    seen.push_back(key);
    const bool has_value = eq != std::string::npos;
    if ((key == "tsp" || key == "circles") && has_value)
      throw fail(fmt::format("'{}' takes no value", key));
    if (key != "tsp" && key != "circles" && !has_value)
      throw fail(
          fmt::format("unknown mode '{}' (tsp, circles, or fill=spiral|hatch|circle with "
                      "keys pen=, speed=, travel=, lift=, pens=)",
                      key));
    const std::string what = fmt::format("{} {}", option, key);
    if (key == "tsp") {
      tsp = true, spec.mode = PlotterMode::Tsp;
    } else if (key == "circles") {
      circles = true;
    } else if (key == "fill") {
      fill = true;
      if (value == "spiral")
        spec.mode = PlotterMode::Spiral;
      else if (value == "hatch")
        spec.mode = PlotterMode::Hatch;
      else if (value == "circle")
        spec.mode = PlotterMode::Circle;
      else
        throw fail(fmt::format("unknown fill '{}' (spiral, hatch or circle)", value));
    } else if (key == "pen") {
      spec.pen = parse_length(value, what);
    } else if (key == "speed") {
      spec.down_mm_s = positive_number(value, what + " (pen-down mm/s)");
    } else if (key == "travel") {
      spec.up_mm_s = positive_number(value, what + " (pen-up mm/s)");
    } else if (key == "lift") {
      spec.lift_s = positive_number(value, what + " (seconds per pen lift)");
    } else if (key == "pens") {
      const double k = positive_number(value, what + " (colours)");
      if (k != std::floor(k) || k > 64)
        throw fail(fmt::format("pens must be a whole number from 1 to 64, got '{}'", value));
      spec.pens = int(k);
    } else {
      throw fail(fmt::format("unknown key '{}' (fill, pen, speed, travel, lift, pens)", key));
    }
  }
  if (int(tsp) + int(fill) + int(circles) > 1)
    throw fail(
        "choose one of tsp, circles and fill= (tsp draws one line through the dots, fill= "
        "fills each dot, circles draws discs)");
  if (spec.mode == PlotterMode::Circles) {
    for (const std::string& k : seen)
      if (k != "circles")
        throw fail(
            fmt::format("{}= has no effect on circles (add fill=spiral|hatch|circle or tsp)", k));
  }
  spec.pens_set = std::find(seen.begin(), seen.end(), "pens") != seen.end();
  return spec;
}

namespace {

constexpr double kTwoPi = 2 * std::numbers::pi;

// Angular step of a polygon of radius rho whose sagitta is at most tol; at most π/4.
double angle_step(double rho, double tol) {
  if (rho <= tol) return std::numbers::pi / 4;
  return std::min(std::numbers::pi / 4, 2 * std::acos(1 - tol / rho));
}

void push(std::vector<double>& xy, double x, double y) {
  xy.push_back(x);
  xy.push_back(y);
}

// A closed polygon circumscribing the circle of radius rho (its edges touch the circle, so the
// polygon never cuts inside), from angle a0 once around.
void circle(std::vector<double>& xy, double cx, double cy, double rho, double a0, double tol) {
  const int m = std::max(8, int(std::ceil(kTwoPi / angle_step(rho, tol))));
  const double da = kTwoPi / m, rv = rho / std::cos(da / 2);
  for (int k = 0; k <= m; ++k) {
    const double a = a0 + k * da;
    push(xy, cx + rv * std::cos(a), cy + rv * std::sin(a));
  }
}

void spiral(std::vector<double>& xy, double cx, double cy, double R, double w, double tol) {
  const int turns = std::max(1, int(std::ceil(R / (w - 2 * tol))));
  const double end = kTwoPi * turns, b = R / end;  // rho = b θ
  push(xy, cx, cy);
  for (double t = 0;;) {
    t = std::min(end, t + angle_step(b * t, tol));
    push(xy, cx + b * t * std::cos(t), cy + b * t * std::sin(t));
    if (t >= end) break;
  }
  circle(xy, cx, cy, R, 0, tol);  // the spiral ends at angle 0 (mod 2π) on radius R
}

void hatch(std::vector<double>& xy, double cx, double cy, double R, double w, double tol) {
  const int m = int(std::ceil(2 * R / (w - 2 * tol)));
  const double s = 2 * R / m;
  double ex = cx + R, ey = cy;  // where the outline starts: the last hatch end
  for (int k = 1; k < m; ++k) {
    const double y = -R + k * s, h = std::sqrt(std::max(0.0, R * R - y * y));
    const double x0 = k % 2 ? -h : h;
    push(xy, cx + x0, cy + y);
    push(xy, cx - x0, cy + y);
    ex = cx - x0, ey = cy + y;
  }
  circle(xy, cx, cy, R, std::atan2(ey - cy, ex - cx), tol);
}

void concentric(std::vector<double>& xy, double cx, double cy, double R, double w, double tol) {
  const double h = w / 2 - tol;  // the innermost circle's radius at most: it covers the centre
  const int n = R <= h ? 0 : int(std::ceil((R - h) / (w - 2 * tol)));
  const double s = n ? (R - h) / n : 0;
  for (int k = 0; k <= n; ++k) circle(xy, cx, cy, R - k * s, 0, tol);
}

}  // namespace

void dot_stroke(PlotterMode mode, double cx, double cy, double r, double pen_px,
                std::vector<double>& xy) {
  if (!(pen_px > 0) || !std::isfinite(pen_px))
    throw InputError(fmt::format("the pen width must be positive, got {} px", pen_px));
  if (!(r >= 0) || !std::isfinite(r) || !std::isfinite(cx) || !std::isfinite(cy))
    throw InputError(
        fmt::format("a dot needs a finite centre and radius ≥ 0, got ({}, {}) r {}", cx, cy, r));
  const double tol = kPlotTolerance * pen_px, R = r - pen_px / 2;
  if (mode == PlotterMode::Circles) return circle(xy, cx, cy, r, 0, tol);
  if (mode == PlotterMode::Tsp || R <= 0) {
    push(xy, cx, cy);
    if (mode != PlotterMode::Tsp) push(xy, cx, cy);
    return;
  }
  switch (mode) {
    case PlotterMode::Spiral:
      return spiral(xy, cx, cy, R, pen_px, tol);
    case PlotterMode::Hatch:
      return hatch(xy, cx, cy, R, pen_px, tol);
    case PlotterMode::Circle:
      return concentric(xy, cx, cy, R, pen_px, tol);
    default:
      return;
  }
}

void for_each_stroke(const StippleResult& r, PlotterMode mode, double pen_px,
                     const PlotterLayer& layer,
                     const std::function<void(const std::vector<double>&)>& f) {
  if (layer.dots.empty()) return;
  std::vector<double> xy;
  if (mode == PlotterMode::Tsp) {
    for (const std::uint32_t i : layer.dots) push(xy, r.x_px(i), r.y_px(i));
    if (layer.dots.size() == 1) push(xy, xy[0], xy[1]);
    return f(xy);
  }
  for (const std::uint32_t i : layer.dots) {
    xy.clear();
    dot_stroke(mode, r.x_px(i), r.y_px(i), r.dot_radii[i], pen_px, xy);
    f(xy);
  }
}

double polyline_length(const std::vector<double>& xy) {
  double len = 0;
  for (std::size_t k = 2; k + 1 < xy.size(); k += 2)
    len += std::hypot(xy[k] - xy[k - 2], xy[k + 1] - xy[k - 1]);
  return len;
}

std::vector<std::uint32_t> quantise_colors(const std::vector<float>& rgb, int k,
                                           std::vector<float>& palette) {
  if (k < 1) throw InputError(fmt::format("the palette needs at least one colour, got {}", k));
  const std::size_t n = rgb.size() / 3;
  std::vector<std::uint32_t> label(n, 0);
  palette.clear();
  if (n == 0) return label;
  auto luma = [](const auto* c) { return 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]; };
  auto d2 = [](const float* a, const double* b) {
    double s = 0;
    for (int c = 0; c < 3; ++c) s += (a[c] - b[c]) * (a[c] - b[c]);
    return s;
  };
  // Farthest-point start: the darkest colour, then each colour farthest from those chosen.
  std::vector<double> centres;
  std::size_t first = 0;
  for (std::size_t i = 1; i < n; ++i)
    if (luma(&rgb[3 * i]) < luma(&rgb[3 * first])) first = i;
  for (int c = 0; c < 3; ++c) centres.push_back(rgb[3 * first + c]);
  std::vector<double> near(n, std::numeric_limits<double>::infinity());
  while (int(centres.size() / 3) < k) {
    const double* last = &centres[centres.size() - 3];
    std::size_t arg = 0;
    double best = -1;
    for (std::size_t i = 0; i < n; ++i) {
      near[i] = std::min(near[i], d2(&rgb[3 * i], last));
      if (near[i] > best) best = near[i], arg = i;
    }
    if (best <= 0) break;  // fewer distinct colours than k
    for (int c = 0; c < 3; ++c) centres.push_back(rgb[3 * arg + c]);
  }
  const std::size_t kc = centres.size() / 3;
  std::vector<double> sum(3 * kc);
  std::vector<std::size_t> count(kc);
  // Lloyd steps, ending on an assignment: every colour's cluster is its nearest palette colour.
  for (int it = 0;; ++it) {
    bool changed = it == 0;
    std::fill(sum.begin(), sum.end(), 0.0);
    std::fill(count.begin(), count.end(), 0);
    for (std::size_t i = 0; i < n; ++i) {
      std::uint32_t arg = 0;
      double best = std::numeric_limits<double>::infinity();
      for (std::size_t j = 0; j < kc; ++j) {
        const double d = d2(&rgb[3 * i], &centres[3 * j]);
        if (d < best) best = d, arg = std::uint32_t(j);
      }
      changed |= label[i] != arg;
      label[i] = arg;
      ++count[arg];
      for (int c = 0; c < 3; ++c) sum[3 * arg + c] += rgb[3 * i + c];
    }
    if (!changed || it == 20) break;
    for (std::size_t j = 0; j < kc; ++j)
      if (count[j])
        for (int c = 0; c < 3; ++c) centres[3 * j + c] = sum[3 * j + c] / double(count[j]);
  }
  // Drop empty clusters, order lightest first.
  std::vector<std::uint32_t> ids;
  for (std::size_t j = 0; j < kc; ++j)
    if (count[j]) ids.push_back(std::uint32_t(j));
  auto cluma = [&](std::uint32_t j) { return luma(&centres[3 * j]); };
  std::stable_sort(ids.begin(), ids.end(),
                   [&](std::uint32_t a, std::uint32_t b) { return cluma(a) > cluma(b); });
  std::vector<std::uint32_t> rank(kc, 0);
  for (std::size_t q = 0; q < ids.size(); ++q) {
    rank[ids[q]] = std::uint32_t(q);
    for (int c = 0; c < 3; ++c) palette.push_back(float(centres[3 * ids[q] + c]));
  }
  for (auto& l : label) l = rank[l];
  return label;
}

PlotterPlot plan_plotter(const StippleResult& r, const PlotterSpec& spec, double pen_px,
                         double px_per_mm, const PlotterOptions& o) {
  if (!(pen_px > 0) || !std::isfinite(pen_px))
    throw InputError(fmt::format("the pen width must be positive, got {} px", pen_px));
  if (!(px_per_mm > 0) || !std::isfinite(px_per_mm))
    throw InputError(fmt::format("the page scale must be positive, got {} px/mm", px_per_mm));
  PlotterPlot plot;
  plot.mode = spec.mode, plot.pen_px = pen_px, plot.px_per_mm = px_per_mm;
  const std::size_t n = r.size();
  std::vector<std::uint32_t> label(n, 0);
  std::vector<float> palette{0, 0, 0};
  if (!r.dot_colors.empty()) label = quantise_colors(r.dot_colors, spec.pens, palette);
  const std::size_t layers = palette.size() / 3;
  std::vector<std::vector<std::uint32_t>> members(layers);
  for (std::size_t i = 0; i < n; ++i) members[label[i]].push_back(std::uint32_t(i));
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<double> xy;
  for (std::size_t l = 0; l < layers; ++l) {
    PlotterLayer layer;
    auto byte = [&](int c) {
      const float v = std::clamp(palette[3 * l + c], 0.f, 1.f);
      return int(std::lround((r.inverted ? 1 - v : v) * 255));  // inverted: light ink (stipple_svg)
    };
    layer.color = fmt::format("#{:02x}{:02x}{:02x}", byte(0), byte(1), byte(2));
    layer.label = r.dot_colors.empty() ? std::string(r.inverted ? "1 white" : "1 black")
                                       : fmt::format("{} {}", l + 1, layer.color);
    const auto& m = members[l];
    xy.resize(2 * m.size());
    for (std::size_t q = 0; q < m.size(); ++q)
      xy[2 * q] = r.x_px(m[q]), xy[2 * q + 1] = r.y_px(m[q]);
    const PlotterPath path = plotter_path(xy, o);
    layer.path_length_px = path.length;
    for (const std::uint32_t q : path.order) layer.dots.push_back(m[q]);
    plot.path_length_px += path.length;
    plot.path_length_nearest_neighbour_px += path.length_nearest_neighbour;
    plot.layers.push_back(std::move(layer));
  }
  plot.ordering_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // Lengths: strokes in order; pen-up travel within a layer (a pen change starts each layer).
  for (std::size_t i = 0; i < n; ++i) plot.pen_touches += r.dot_radii[i] <= pen_px / 2;
  for (const PlotterLayer& layer : plot.layers) {
    double px = 0, py = 0;
    bool first = true;
    for_each_stroke(r, spec.mode, pen_px, layer, [&](const std::vector<double>& stroke) {
      if (!first) plot.pen_up_px += std::hypot(stroke[0] - px, stroke[1] - py);
      first = false;
      plot.pen_down_px += polyline_length(stroke);
      px = stroke[stroke.size() - 2], py = stroke.back();
      ++plot.pen_lifts;
    });
  }
  plot.seconds_estimate = plot.pen_down_mm() / spec.down_mm_s + plot.pen_up_mm() / spec.up_mm_s +
                          double(plot.pen_lifts) * spec.lift_s;
  return plot;
}

}  // namespace bbn
