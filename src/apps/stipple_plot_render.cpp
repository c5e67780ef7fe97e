// The plot as the pen draws it: thick anti-aliased polylines, for the PNG beside a fill or TSP
// plot. Hand-written: the strokes need sub-pixel widths (a 0.3 mm pen is ~1 px), which OpenCV's
// integer-thickness lines do not give, and a stroke's turns must not darken twice where they
// overlap. See render_plot in stipple_plot.hpp.
#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>

#include "bbn/apps/stipple_plot.hpp"
#include "bbn/core/error.hpp"

namespace bbn {

namespace {

// One stroke (a polyline in output pixels) of width w composited over `img` in colour `col`. Its
// coverage of a pixel is the share of a 4×4 grid of sub-pixel points within w/2 of the polyline:
// the union of the segments' capsules, so a stroke over itself (a spiral's neighbouring turns, a
// joint) counts once and thin strokes side by side fill the pixel between them. The points'
// masks are gathered in `mask` over the stroke's bounding box.
void draw_stroke(const std::vector<double>& xy, double w, const float* col, Raster& img,
                 std::vector<std::uint16_t>& mask) {
  const double half = w / 2, half2 = half * half, reach = half + 1;
  double x0 = xy[0], x1 = xy[0], y0 = xy[1], y1 = xy[1];
  for (std::size_t k = 2; k + 1 < xy.size(); k += 2) {
    x0 = std::min(x0, xy[k]), x1 = std::max(x1, xy[k]);
    y0 = std::min(y0, xy[k + 1]), y1 = std::max(y1, xy[k + 1]);
  }
  const int bx0 = std::max(0, int(std::floor(x0 - reach))),
            bx1 = std::min(img.width - 1, int(std::ceil(x1 + reach)));
  const int by0 = std::max(0, int(std::floor(y0 - reach))),
            by1 = std::min(img.height - 1, int(std::ceil(y1 + reach)));
  if (bx0 > bx1 || by0 > by1) return;
  const int bw = bx1 - bx0 + 1;
  mask.assign(std::size_t(bw) * std::size_t(by1 - by0 + 1), 0);
  const std::size_t points = xy.size() / 2;
  for (std::size_t s = 0; s + 1 < std::max<std::size_t>(points, 2); ++s) {
    const std::size_t a = std::min(s, points - 1), b = std::min(s + 1, points - 1);
    const double ax = xy[2 * a], ay = xy[2 * a + 1], dx = xy[2 * b] - ax, dy = xy[2 * b + 1] - ay;
    const double len2 = dx * dx + dy * dy;
    const int sx0 = std::max(bx0, int(std::floor(std::min(ax, ax + dx) - half))),
              sx1 = std::min(bx1, int(std::floor(std::max(ax, ax + dx) + half)));
    const int sy0 = std::max(by0, int(std::floor(std::min(ay, ay + dy) - half))),
              sy1 = std::min(by1, int(std::floor(std::max(ay, ay + dy) + half)));
    for (int y = sy0; y <= sy1; ++y)
      for (int x = sx0; x <= sx1; ++x) {
        std::uint16_t m = 0;
        for (int k = 0; k < 16; ++k) {
          const double px = x + ((k & 3) + 0.5) / 4 - ax, py = y + ((k >> 2) + 0.5) / 4 - ay;
          const double t = len2 > 0 ? std::clamp((px * dx + py * dy) / len2, 0.0, 1.0) : 0.0;
          const double ex = px - t * dx, ey = py - t * dy;
          if (ex * ex + ey * ey <= half2) m = std::uint16_t(m | (1u << k));
        }
        mask[std::size_t(y - by0) * std::size_t(bw) + std::size_t(x - bx0)] |= m;
      }
  }
  for (int y = by0; y <= by1; ++y)
    for (int x = bx0; x <= bx1; ++x) {
      const int bits =
          std::popcount(mask[std::size_t(y - by0) * std::size_t(bw) + std::size_t(x - bx0)]);
      if (bits == 0) continue;
      const float cover = float(bits) / 16.f;
      for (int c = 0; c < img.channels; ++c) {
        float& v = img.at(x, y, c);
        v = v * (1 - cover) + col[c] * cover;
      }
    }
}

// "#rrggbb" → RGB in [0, 1].
void parse_color(const std::string& hex, float* rgb) {
  for (int c = 0; c < 3; ++c)
    rgb[c] = float(std::stoi(hex.substr(1 + 2 * std::size_t(c), 2), nullptr, 16)) / 255.f;
}

}  // namespace

Raster render_plot(const StippleResult& r, const PlotterPlot& plot, double scale) {
  if (!(scale > 0) || !std::isfinite(scale))
    throw InputError(fmt::format("the render scale must be positive, got {}", scale));
  if (plot.mode == PlotterMode::Circles) return render_stipple(r, scale);
  const int w = std::max(1, int(std::lround(r.width_px * scale)));
  const int h = std::max(1, int(std::lround(r.height_px * scale)));
  std::vector<float> colors;  // one RGB per layer
  bool grey = true;
  for (const PlotterLayer& l : plot.layers) {
    float rgb[3];
    parse_color(l.color, rgb);
    grey = grey && rgb[0] == rgb[1] && rgb[1] == rgb[2];
    colors.insert(colors.end(), rgb, rgb + 3);
  }
  Raster img(w, h, grey ? 1 : 3, r.inverted ? 0.f : 1.f);
  std::vector<double> xy;
  std::vector<std::uint16_t> cov;
  const double pen = plot.pen_px * scale;
  for (std::size_t l = 0; l < plot.layers.size(); ++l)
    for_each_stroke(r, plot.mode, plot.pen_px, plot.layers[l],
                    [&](const std::vector<double>& stroke) {
                      xy = stroke;
                      for (double& v : xy) v *= scale;
                      draw_stroke(xy, pen, &colors[3 * l], img, cov);
                    });
  return img;
}

}  // namespace bbn
