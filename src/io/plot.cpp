#include "bbn/io/plot.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cctype>

namespace bbn::io {

namespace {

// 5×7 glyphs, one string of 7 rows × 5 columns ('#' = ink), written by hand.
struct Glyph {
  char c;
  const char* rows;
};
constexpr Glyph kFont[] = {
    {'0', ".###.#...##..###.#.###..##...#.###."}, {'1', "..#...##....#....#....#....#...###."},
    {'2', ".###.#...#....#...#...#...#...#####"}, {'3', "#####...#...#.....#.....##...#.###."},
    {'4', "...#...##..#.#.#..#.#####...#....#."}, {'5', "######....####.....#....##...#.###."},
    {'6', "..##..#...#....####.#...##...#.###."}, {'7', "#####....#...#...#...#....#....#..."},
    {'8', ".###.#...##...#.###.#...##...#.###."}, {'9', ".###.#...##...#.####....#...#..##.."},
    {'A', ".###.#...##...#######...##...##...#"}, {'B', "####.#...##...#####.#...##...#####."},
    {'C', ".###.#...##....#....#....#...#.###."}, {'D', "###..#..#.#...##...##...##..#.###.."},
    {'E', "######....#....####.#....#....#####"}, {'F', "######....#....####.#....#....#...."},
    {'G', ".###.#...##....#.####...##...#.####"}, {'H', "#...##...##...#######...##...##...#"},
    {'I', ".###...#....#....#....#....#...###."}, {'J', "..###...#....#....#....##..#..##..."},
    {'K', "#...##..#.#.#..##...#.#..#..#.#...#"}, {'L', "#....#....#....#....#....#....#####"},
    {'M', "#...###.###.#.##.#.##...##...##...#"}, {'N', "#...##...###..##.#.##..###...##...#"},
    {'O', ".###.#...##...##...##...##...#.###."}, {'P', "####.#...##...#####.#....#....#...."},
    {'Q', ".###.#...##...##...##.#.##..#..##.#"}, {'R', "####.#...##...#####.#.#..#..#.#...#"},
    {'S', ".#####....#.....###.....#....#####."}, {'T', "#####..#....#....#....#....#....#.."},
    {'U', "#...##...##...##...##...##...#.###."}, {'V', "#...##...##...##...##...#.#.#...#.."},
    {'W', "#...##...##...##.#.##.#.##.#.#.#.#."}, {'X', "#...##...#.#.#...#...#.#.#...##...#"},
    {'Y', "#...##...##...#.#.#...#....#....#.."}, {'Z', "#####....#...#...#...#...#....#####"},
    {'.', "..........................##...##.."}, {',', ".....................##....#...#..."},
    {'-', "...............#####..............."}, {'+', "......#....#..#####..#....#........"},
    {':', "......##...##.........##...##......"}, {'/', ".........#...#...#...#...#........."},
    {'(', "...#...#...#....#....#.....#.....#."}, {')', ".#.....#.....#....#....#...#...#..."},
    {'=', "..........#####.....#####.........."}, {'%', "##...##..#...#...#...#...#..##...##"},
    {'_', "..............................#####"}, {'[', ".###..#....#....#....#....#....###."},
    {']', ".###....#....#....#....#....#..###."}, {'|', "..#....#....#....#....#....#....#.."},
    {'*', "......#..#.#.#.###.#.#.#..#........"}, {'\'', "..#....#...#......................."},
    {'<', "...#...#...#...#.....#.....#.....#."}, {'>', ".#.....#.....#.....#...#...#...#..."},
    {'?', ".###.#...#....#...#...#.........#.."}, {'!', "..#....#....#....#....#.........#.."},
    {'^', "..#...#.#.#...#...................."}, {'#', ".#.#..#.#.#####.#.#.#####.#.#..#.#."},
};

const char* glyph(char c) {
  c = char(std::toupper(static_cast<unsigned char>(c)));
  for (const Glyph& g : kFont)
    if (g.c == c) return g.rows;
  return nullptr;
}

double percentile(std::vector<double> v, double q) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  if (v.empty()) return 1.0;
  const std::size_t k = std::min(v.size() - 1, std::size_t(q * double(v.size() - 1)));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

std::string tick_label(double v, double step) {
  if (std::abs(v) < 1e-12 * std::max(1.0, step)) return "0";
  const int dec = std::max(0, int(std::ceil(-std::log10(step) - 1e-9)));
  if (std::abs(v) >= 1e5 || (std::abs(v) < 1e-3)) return fmt::format("{:.2g}", v);
  return fmt::format("{:.{}f}", v, dec);
}

}  // namespace

Raster canvas(int width, int height, Rgb fill) {
  Raster r(width, height, 3);
  std::fill(r.plane(0), r.plane(0) + r.pixels(), fill.r);
  std::fill(r.plane(1), r.plane(1) + r.pixels(), fill.g);
  std::fill(r.plane(2), r.plane(2) + r.pixels(), fill.b);
  return r;
}

void blend(Raster& img, int x, int y, Rgb c, float a) {
  if (x < 0 || y < 0 || x >= img.width || y >= img.height) return;
  a = std::clamp(a, 0.f, 1.f);
  const float v[3] = {c.r, c.g, c.b};
  for (int k = 0; k < std::min(3, img.channels); ++k) {
    float& p = img.at(x, y, k);
    p = p * (1 - a) + v[k] * a;
  }
}

void draw_text(Raster& img, int x, int y, const std::string& text, Rgb c, int scale) {
  int cx = x;
  for (char ch : text) {
    const char* g = glyph(ch);
    if (g) {
      for (int r = 0; r < 7; ++r)
        for (int col = 0; col < 5; ++col)
          if (g[r * 5 + col] == '#')
            for (int sy = 0; sy < scale; ++sy)
              for (int sx = 0; sx < scale; ++sx)
                blend(img, cx + col * scale + sx, y + r * scale + sy, c);
    }
    cx += 6 * scale;
  }
}

int text_width(const std::string& text, int scale) {
  return text.empty() ? 0 : int(text.size()) * 6 * scale - scale;
}

void draw_line(Raster& img, double x0, double y0, double x1, double y1, Rgb c, double width) {
  const double len = std::hypot(x1 - x0, y1 - y0), hw = 0.5 * width;
  const int xa = int(std::floor(std::min(x0, x1) - hw - 1)),
            xb = int(std::ceil(std::max(x0, x1) + hw + 1));
  const int ya = int(std::floor(std::min(y0, y1) - hw - 1)),
            yb = int(std::ceil(std::max(y0, y1) + hw + 1));
  for (int y = std::max(ya, 0); y <= std::min(yb, img.height - 1); ++y)
    for (int x = std::max(xa, 0); x <= std::min(xb, img.width - 1); ++x) {
      const double px = x + 0.5, py = y + 0.5;
      double t = len > 0 ? ((px - x0) * (x1 - x0) + (py - y0) * (y1 - y0)) / (len * len) : 0;
      t = std::clamp(t, 0.0, 1.0);
      const double d = std::hypot(px - (x0 + t * (x1 - x0)), py - (y0 + t * (y1 - y0)));
      const double a = std::clamp(hw + 0.5 - d, 0.0, 1.0);
      if (a > 0) blend(img, x, y, c, float(a));
    }
}

std::vector<double> nice_ticks(double lo, double hi, int target) {
  std::vector<double> t;
  if (!(hi > lo) || !std::isfinite(lo) || !std::isfinite(hi)) return t;
  const double raw = (hi - lo) / std::max(1, target);
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * mag >= raw) {
      step = m * mag;
      break;
    }
  for (double v = std::ceil(lo / step - 1e-9) * step; v <= hi + 1e-9 * step; v += step)
    t.push_back(std::abs(v) < 1e-12 * step ? 0.0 : v);
  return t;
}

Raster line_plot(const std::vector<Series>& series, const LinePlotOptions& o) {
  Raster img = canvas(o.width, o.height);
  double xmin = o.x_min, xmax = o.x_max, ymin = o.y_min, ymax = o.y_max;
  double dxmin = INFINITY, dxmax = -INFINITY, dymin = INFINITY, dymax = -INFINITY;
  for (const Series& s : series)
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      dxmin = std::min(dxmin, s.x[i]), dxmax = std::max(dxmax, s.x[i]);
      dymin = std::min(dymin, s.y[i]), dymax = std::max(dymax, s.y[i]);
    }
  for (double r : o.reference_y) dymin = std::min(dymin, r), dymax = std::max(dymax, r);
  if (std::isnan(xmin)) xmin = std::isfinite(dxmin) ? dxmin : 0;
  if (std::isnan(xmax)) xmax = std::isfinite(dxmax) ? dxmax : 1;
  if (std::isnan(ymin)) ymin = std::isfinite(dymin) ? dymin : 0;
  if (std::isnan(ymax)) ymax = std::isfinite(dymax) ? dymax : 1;
  if (!(xmax > xmin)) xmax = xmin + 1;
  if (!(ymax > ymin)) ymax = ymin + 1;
  if (std::isnan(o.y_min) && std::isnan(o.y_max)) {  // a little headroom
    const double pad = 0.05 * (ymax - ymin);
    ymin -= pad, ymax += pad;
  }
  const int left = 52, right = 12, top = o.title.empty() ? 10 : 22, bottom = 36;
  const int pw = o.width - left - right, ph = o.height - top - bottom;
  auto X = [&](double x) { return left + (x - xmin) / (xmax - xmin) * pw; };
  auto Y = [&](double y) { return top + (ymax - y) / (ymax - ymin) * ph; };
  const Rgb light{0.9f, 0.9f, 0.9f};
  const auto xt = nice_ticks(xmin, xmax, 6), yt = nice_ticks(ymin, ymax, 5);
  const double xs = xt.size() > 1 ? xt[1] - xt[0] : 1, ys = yt.size() > 1 ? yt[1] - yt[0] : 1;
  for (double t : xt) {
    draw_line(img, X(t), top, X(t), top + ph, light, 1);
    draw_line(img, X(t), top + ph, X(t), top + ph + 4, kBlack, 1);
    const std::string s = tick_label(t, xs);
    draw_text(img, int(X(t)) - text_width(s) / 2, top + ph + 7, s);
  }
  for (double t : yt) {
    draw_line(img, left, Y(t), left + pw, Y(t), light, 1);
    draw_line(img, left - 4, Y(t), left, Y(t), kBlack, 1);
    const std::string s = tick_label(t, ys);
    draw_text(img, left - 7 - text_width(s), int(Y(t)) - 3, s);
  }
  for (double r : o.reference_y) {  // dashed
    if (r < ymin || r > ymax) continue;
    for (double x = left; x < left + pw; x += 8)
      draw_line(img, x, Y(r), std::min<double>(x + 4, left + pw), Y(r), kGrey, 1);
  }
  for (const Series& s : series)
    for (std::size_t i = 1; i < s.x.size() && i < s.y.size(); ++i) {
      const double a = s.y[i - 1], b = s.y[i];
      if (!std::isfinite(a) || !std::isfinite(b)) continue;
      const double x0 = X(s.x[i - 1]), x1 = X(s.x[i]);
      const double y0 = std::clamp(Y(a), double(top), double(top + ph));
      const double y1 = std::clamp(Y(b), double(top), double(top + ph));
      draw_line(img, x0, y0, x1, y1, s.color, 1.5);
    }
  // frame
  draw_line(img, left, top, left + pw, top, kBlack, 1);
  draw_line(img, left, top + ph, left + pw, top + ph, kBlack, 1);
  draw_line(img, left, top, left, top + ph, kBlack, 1);
  draw_line(img, left + pw, top, left + pw, top + ph, kBlack, 1);
  if (!o.title.empty()) draw_text(img, left + (pw - text_width(o.title)) / 2, 6, o.title);
  if (!o.x_label.empty())
    draw_text(img, left + (pw - text_width(o.x_label)) / 2, o.height - 12, o.x_label);
  if (!o.y_label.empty()) {  // vertical, one letter under the other
    const int y0 = top + (ph - int(o.y_label.size()) * 9) / 2;
    for (std::size_t i = 0; i < o.y_label.size(); ++i)
      draw_text(img, 4, y0 + int(i) * 9, std::string(1, o.y_label[i]));
  }
  int ly = top + 6;
  for (const Series& s : series) {
    if (s.label.empty()) continue;
    const int lx = left + pw - 8 - text_width(s.label) - 22;
    draw_line(img, lx, ly + 3, lx + 16, ly + 3, s.color, 2);
    draw_text(img, lx + 22, ly, s.label);
    ly += 12;
  }
  return img;
}

Raster heat_map(const std::vector<double>& values, int w, int h, const HeatMapOptions& o) {
  auto f = [&](double v) {
    switch (o.scale) {
      case HeatScale::Linear:
        return v;
      case HeatScale::Sqrt:
        return std::sqrt(std::max(0.0, v));
      case HeatScale::Log:
        return std::log10(std::max(v, 1e-6));
    }
    return v;
  };
  double vmax = o.v_max;
  if (std::isnan(vmax)) vmax = percentile(values, 0.995);
  const double lo = f(o.scale == HeatScale::Log ? std::max(o.v_min, 1e-3) : o.v_min), hi = f(vmax);
  const int P = std::max(1, o.pixel);
  Raster img(w * P, h * P, 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const double v = values[std::size_t(y) * w + x];
      const float g = float(std::clamp(hi > lo ? (f(v) - lo) / (hi - lo) : 0.0, 0.0, 1.0));
      for (int sy = 0; sy < P; ++sy)
        for (int sx = 0; sx < P; ++sx)
          for (int c = 0; c < 3; ++c) img.at(x * P + sx, y * P + sy, c) = g;
    }
  if (o.mark_centre) {
    const int cx = (w / 2) * P + P / 2, cy = (h / 2) * P + P / 2, arm = std::max(3, 2 * P);
    for (int d = -arm; d <= arm; ++d) {
      if (std::abs(d) < P) continue;  // leave the centre cell visible
      blend(img, cx + d, cy, kRed), blend(img, cx, cy + d, kRed);
    }
  }
  return img;
}

Raster scatter_plot(const double* xy, std::size_t n, double W, double H, int size, double r) {
  const double s = size / std::max(W, H);
  const int w = std::max(1, int(std::lround(W * s))), h = std::max(1, int(std::lround(H * s)));
  Raster img = canvas(w, h);
  std::vector<float> ink(std::size_t(w) * h, 0.f);
  const int reach = int(std::ceil(r + 1));
  for (std::size_t i = 0; i < n; ++i) {
    const double px = xy[2 * i] * s, py = xy[2 * i + 1] * s;
    const int x0 = int(std::floor(px)), y0 = int(std::floor(py));
    for (int y = y0 - reach; y <= y0 + reach; ++y)
      for (int x = x0 - reach; x <= x0 + reach; ++x) {
        if (x < 0 || y < 0 || x >= w || y >= h) continue;
        const double a = std::clamp(r + 0.5 - std::hypot(x + 0.5 - px, y + 0.5 - py), 0.0, 1.0);
        float& k = ink[std::size_t(y) * w + x];
        k = std::max(k, float(a));
      }
  }
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c) img.at(x, y, c) = 1.f - ink[std::size_t(y) * w + x];
  return img;
}

Raster side_by_side(const std::vector<Panel>& panels, const std::string& title, int gap) {
  const int cap = 16, head = title.empty() ? 0 : 22;
  int W = gap, H = 0;
  for (const Panel& p : panels) W += p.image.width + gap, H = std::max(H, p.image.height);
  Raster img = canvas(W, head + cap + H + gap);
  if (!title.empty()) draw_text(img, gap, 8, title, kBlack, 1);
  int x = gap;
  for (const Panel& p : panels) {
    draw_text(img, x + (p.image.width - text_width(p.caption)) / 2, head + 4, p.caption);
    const int y0 = head + cap + (H - p.image.height) / 2;
    for (int y = 0; y < p.image.height; ++y)
      for (int xx = 0; xx < p.image.width; ++xx)
        for (int c = 0; c < 3; ++c)
          img.at(x + xx, y0 + y, c) = p.image.at(xx, y, p.image.channels == 3 ? c : 0);
    x += p.image.width + gap;
  }
  return img;
}

Raster stacked(const std::vector<Raster>& rows, int gap) {
  int W = 0, H = 0;
  for (const Raster& r : rows) W = std::max(W, r.width), H += r.height + gap;
  Raster img = canvas(std::max(W, 1), std::max(H - gap, 1));
  int y0 = 0;
  for (const Raster& r : rows) {
    for (int y = 0; y < r.height; ++y)
      for (int x = 0; x < r.width; ++x)
        for (int c = 0; c < 3; ++c) img.at(x, y0 + y, c) = r.at(x, y, r.channels == 3 ? c : 0);
    y0 += r.height + gap;
  }
  return img;
}

}  // namespace bbn::io
