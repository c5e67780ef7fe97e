// Plotter fills and TSP art (stipple_plot.hpp): a filled dot's stroke covers its disc (brute-force
// rasterisation of the stroked polyline; rsvg-convert's render when installed), the TSP line
// visits every dot once, the layers partition the dots by nearest pen colour, the report's
// lengths match the SVG read back, and the --plotter spec parses or fails with a clear message.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <numbers>
#include <sstream>

#include "bbn/apps/stipple_plot.hpp"
#include "bbn/core/error.hpp"
#include "bbn/core/rng.hpp"
#include "bbn/io/image.hpp"
#include "support/helpers.hpp"

namespace bbn {

namespace {

// Distance from p to the segment ab.
double segment_distance(double px, double py, double ax, double ay, double bx, double by) {
  const double dx = bx - ax, dy = by - ay, l2 = dx * dx + dy * dy;
  double t = l2 > 0 ? ((px - ax) * dx + (py - ay) * dy) / l2 : 0;
  t = std::clamp(t, 0.0, 1.0);
  return std::hypot(px - ax - t * dx, py - ay - t * dy);
}

// Fraction of the grid points of the disc (centre 0, radius r, grid step h) within w/2 of the
// polyline: what a round pen of width w covers.
double disc_coverage(const std::vector<double>& xy, double r, double w, double h) {
  std::size_t in = 0, covered = 0;
  const int n = int(std::ceil(r / h));
  for (int j = -n; j <= n; ++j)
    for (int i = -n; i <= n; ++i) {
      const double x = i * h, y = j * h;
      if (x * x + y * y > r * r) continue;
      ++in;
      for (std::size_t k = 0; k + 3 < xy.size(); k += 2)
        if (segment_distance(x, y, xy[k], xy[k + 1], xy[k + 2], xy[k + 3]) <= w / 2) {
          ++covered;
          break;
        }
    }
  return double(covered) / double(in);
}

// A hand-made stippling of n random dots on a w×h image (radii in [r0, r1] px).
StippleResult random_dots(std::size_t n, int w, int h, double r0, double r1, std::uint64_t seed,
                          bool color = false) {
  StippleResult r;
  r.width_px = w, r.height_px = h;
  r.domain = PlanarDomain::from_raster(Raster(w, h, 1, 0.5f));
  const double px = r.domain.pixel_size();
  r.sampling.samples = SampleSet(2, 0);
  Rng rng(seed);
  for (std::size_t i = 0; i < n; ++i) {
    r.sampling.samples.positions.push_back(rng.uniform() * w * px);
    r.sampling.samples.positions.push_back(rng.uniform() * h * px);
    r.dot_radii.push_back(float(r0 + (r1 - r0) * rng.uniform()));
  }
  if (color) {  // three well-separated colour families: red, green, blue with ±0.1 noise
    for (std::size_t i = 0; i < n; ++i)
      for (int c = 0; c < 3; ++c)
        r.dot_colors.push_back(float((int(i % 3) == c ? 0.8 : 0.1) + 0.1 * (rng.uniform() - 0.5)));
  }
  return r;
}

}  // namespace

TEST(PlotterFill, StrokeCoversTheDiscAndStaysInside) {
  for (const PlotterMode mode : {PlotterMode::Spiral, PlotterMode::Hatch, PlotterMode::Circle}) {
    for (const auto& [r, w] : std::vector<std::pair<double, double>>{
             {0.3, 1}, {0.5, 1}, {0.8, 1}, {1.7, 1}, {3.3, 0.7}, {10, 1}}) {
      SCOPED_TRACE(fmt::format("{} r {} w {}", to_string(mode), r, w));
      std::vector<double> xy;
      dot_stroke(mode, 0, 0, r, w, xy);
      ASSERT_GE(xy.size(), 4u);
      if (r <= w / 2) {  // one pen touch
        EXPECT_EQ(xy, (std::vector<double>{0, 0, 0, 0}));
      } else {
        EXPECT_GE(disc_coverage(xy, r, w, std::min(r, w) / 12), 0.995);
      }
      // The stroke reaches max |vertex| + w/2 (a segment's points are convex combinations).
      double reach = 0;
      for (std::size_t k = 0; k + 1 < xy.size(); k += 2)
        reach = std::max(reach, std::hypot(xy[k], xy[k + 1]));
      EXPECT_LE(reach + w / 2, std::max(r, w / 2) + kPlotTolerance * w + 1e-9);
      // No waste: ink laid (length × width) at most 1.35 × the disc for large dots.
      if (r >= 3 * w) {
        EXPECT_LE(polyline_length(xy) * w, 1.35 * std::numbers::pi * r * r);
      }
    }
  }
}

TEST(PlotterFill, RsvgConvertRendersACoveredDisc) {
  if (!test::on_path("rsvg-convert")) GTEST_SKIP() << "rsvg-convert is not installed";
  const std::string dir = test::temp_dir("plot-rsvg");
  // One dot of radius 12 px with a 2 px pen and one dot smaller than the pen, on a 64×32 image.
  StippleResult r = random_dots(2, 64, 32, 1, 1, 1);
  const double px = r.domain.pixel_size();
  r.sampling.samples.positions = {16 * px, 16 * px, 48 * px, 16 * px};
  r.dot_radii = {12.f, 0.6f};
  for (const PlotterMode mode : {PlotterMode::Spiral, PlotterMode::Hatch, PlotterMode::Circle}) {
    SCOPED_TRACE(to_string(mode));
    PlotterSpec spec;
    spec.mode = mode;
    const PlotterPlot plot = plan_plotter(r, spec, 2.0, 1.0);
    test::write_bytes(dir + "/dot.svg", plotter_svg(r, plot, svg_page(64, 32)));
    const std::string cmd = "rsvg-convert -b white -z 4 '" + dir + "/dot.svg' -o '" + dir +
                            "/dot.png' 2>'" + dir + "/err.txt'";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << test::read_file(dir + "/err.txt");
    const Raster g = io::load_image(dir + "/dot.png", io::ImageChannels::Grey);
    ASSERT_EQ(g.width, 256);
    std::size_t in = 0, dark = 0, outside_dark = 0;
    for (int y = 0; y < g.height; ++y)
      for (int x = 0; x < 128; ++x) {
        const double d = std::hypot((x + 0.5) / 4 - 16, (y + 0.5) / 4 - 16);
        if (d <= 11.75) ++in, dark += g.at(x, y) < 0.5f;
        if (d >= 12.5) outside_dark += g.at(x, y) < 0.5f;
      }
    EXPECT_GE(double(dark) / double(in), 0.995);
    EXPECT_EQ(outside_dark, 0u);
    // The small dot is one pen touch: a round cap of diameter 2 px (8 render pixels at 4×).
    std::size_t touch = 0;
    for (int y = 0; y < g.height; ++y)
      for (int x = 128; x < 256; ++x) touch += g.at(x, y) < 0.5f;
    EXPECT_NEAR(double(touch), std::numbers::pi * 4 * 4, 0.2 * std::numbers::pi * 16);
  }
}

TEST(PlotterTsp, OneLineVisitsEveryDotOnce) {
  const StippleResult r = random_dots(3000, 300, 200, 0.5, 2, 3);
  PlotterSpec spec;
  spec.mode = PlotterMode::Tsp;
  const PlotterPlot plot = plan_plotter(r, spec, 1.0, 96 / 25.4);
  const std::string svg = plotter_svg(r, plot, svg_page(300, 200));
  const auto paths = test::svg_paths(svg);
  ASSERT_EQ(paths.size(), 1u);
  const std::vector<double>& xy = paths[0];
  ASSERT_EQ(xy.size(), 2 * r.size());
  // The points are the dots (to the SVG's 0.01 px), each exactly once.
  std::map<std::pair<long, long>, int> seen;
  for (std::size_t i = 0; i < r.size(); ++i)
    ++seen[{std::lround(r.x_px(i) * 100), std::lround(r.y_px(i) * 100)}];
  for (std::size_t k = 0; k < xy.size(); k += 2) {
    auto it = seen.find({std::lround(xy[k] * 100), std::lround(xy[k + 1] * 100)});
    ASSERT_NE(it, seen.end()) << "not a dot: " << xy[k] << " " << xy[k + 1];
    --it->second;
  }
  for (const auto& [p, c] : seen) EXPECT_EQ(c, 0);
  double len = 0;
  for (std::size_t k = 2; k < xy.size(); k += 2)
    len += std::hypot(xy[k] - xy[k - 2], xy[k + 1] - xy[k - 1]);
  EXPECT_NEAR(plot.pen_down_px, len, 1e-4 * len);
  EXPECT_EQ(plot.pen_up_px, 0.0);
  EXPECT_EQ(plot.pen_lifts, 1u);
  EXPECT_NEAR(plot.pen_down_px, plot.path_length_px, 1e-9 * len);  // the plotter path itself
  EXPECT_NEAR(plot.seconds_estimate, plot.pen_down_mm() / 25 + 0.1, 1e-9);
}

TEST(PlotterFill, ReportedLengthsMatchTheSvg) {
  const StippleResult r = random_dots(400, 200, 150, 0.2, 4, 5);
  for (const PlotterMode mode : {PlotterMode::Spiral, PlotterMode::Hatch, PlotterMode::Circle}) {
    SCOPED_TRACE(to_string(mode));
    PlotterSpec spec;
    spec.mode = mode, spec.down_mm_s = 20, spec.up_mm_s = 60, spec.lift_s = 0.2;
    const PlotterPlot plot = plan_plotter(r, spec, 1.2, 4.0);
    const std::string svg = plotter_svg(r, plot, svg_page(200, 150));
    const auto paths = test::svg_paths(svg);
    ASSERT_EQ(paths.size(), r.size());
    double down = 0, up = 0;
    for (std::size_t p = 0; p < paths.size(); ++p) {
      const auto& xy = paths[p];
      for (std::size_t k = 2; k < xy.size(); k += 2)
        down += std::hypot(xy[k] - xy[k - 2], xy[k + 1] - xy[k - 1]);
      if (p)
        up +=
            std::hypot(xy[0] - paths[p - 1][paths[p - 1].size() - 2], xy[1] - paths[p - 1].back());
    }
    EXPECT_NEAR(plot.pen_down_px, down, 1e-3 * down);
    EXPECT_NEAR(plot.pen_up_px, up, 1e-3 * up);
    EXPECT_EQ(plot.pen_lifts, r.size());
    std::size_t touches = 0;  // paths of one point twice
    for (const auto& xy : paths) touches += xy.size() == 4 && xy[0] == xy[2] && xy[1] == xy[3];
    EXPECT_EQ(plot.pen_touches, touches);
    EXPECT_GT(touches, 0u);
    EXPECT_NEAR(plot.seconds_estimate, down / 4.0 / 20 + up / 4.0 / 60 + 0.2 * double(r.size()),
                1e-3 * down);
    EXPECT_EQ(test::count(svg, "stroke-linecap=\"round\""), 1u);
    EXPECT_EQ(test::count(svg, "inkscape:groupmode=\"layer\""), 1u);
    EXPECT_EQ(plotter_svg(r, plan_plotter(r, spec, 1.2, 4.0), svg_page(200, 150)), svg);
  }
}

TEST(PlotterLayers, EachDotInOneLayerOfItsNearestPen) {
  const StippleResult r = random_dots(900, 120, 90, 0.5, 2, 9, true);
  PlotterSpec spec;
  spec.mode = PlotterMode::Spiral, spec.pens = 3;
  const PlotterPlot plot = plan_plotter(r, spec, 1.0, 4.0);
  ASSERT_EQ(plot.layers.size(), 3u);
  std::vector<int> layer_of(r.size(), -1);
  for (std::size_t l = 0; l < 3; ++l)
    for (const std::uint32_t i : plot.layers[l].dots) {
      ASSERT_EQ(layer_of[i], -1) << "dot " << i << " in two layers";
      layer_of[i] = int(l);
    }
  // The three generated families come back as the three layers.
  for (std::size_t i = 0; i < r.size(); ++i) {
    ASSERT_GE(layer_of[i], 0);
    EXPECT_EQ(layer_of[i], layer_of[i % 3]);
  }
  EXPECT_EQ(plot.layers[0].label.substr(0, 2), "1 ");
  const std::string svg = plotter_svg(r, plot, svg_page(120, 90));
  EXPECT_EQ(test::count(svg, "inkscape:groupmode=\"layer\""), 3u);
  EXPECT_EQ(test::count(svg, "xmlns:inkscape=\"http://www.inkscape.org/namespaces/inkscape\""), 1u);
  // Palette: each colour's cluster is its nearest palette colour; lightest first.
  std::vector<float> palette;
  const auto label = quantise_colors(r.dot_colors, 3, palette);
  ASSERT_EQ(palette.size(), 9u);
  for (std::size_t i = 0; i < r.size(); ++i) {
    double best = 1e9;
    std::uint32_t arg = 0;
    for (std::uint32_t j = 0; j < 3; ++j) {
      double d = 0;
      for (int c = 0; c < 3; ++c) d += std::pow(r.dot_colors[3 * i + c] - palette[3 * j + c], 2);
      if (d < best) best = d, arg = j;
    }
    EXPECT_EQ(label[i], arg);
  }
  auto luma = [&](int j) {
    return 0.2126 * palette[3 * j] + 0.7152 * palette[3 * j + 1] + 0.0722 * palette[3 * j + 2];
  };
  EXPECT_GE(luma(0), luma(1));
  EXPECT_GE(luma(1), luma(2));
  // One colour only: one cluster whatever k.
  EXPECT_EQ(quantise_colors({0.2f, 0.3f, 0.4f, 0.2f, 0.3f, 0.4f}, 4, palette),
            (std::vector<std::uint32_t>{0, 0}));
  EXPECT_EQ(palette.size(), 3u);
}

TEST(PlotterSpecParse, ModesKeysAndErrors) {
  EXPECT_EQ(parse_plotter_spec("").mode, PlotterMode::Circles);
  EXPECT_EQ(parse_plotter_spec("circles").mode, PlotterMode::Circles);
  EXPECT_EQ(parse_plotter_spec("tsp").mode, PlotterMode::Tsp);
  const PlotterSpec s = parse_plotter_spec("fill=hatch,pen=0.5mm,speed=30,travel=90,lift=0.2");
  EXPECT_EQ(s.mode, PlotterMode::Hatch);
  ASSERT_TRUE(s.pen.has_value());
  EXPECT_DOUBLE_EQ(to_mm(*s.pen), 0.5);
  EXPECT_EQ(s.down_mm_s, 30);
  EXPECT_EQ(s.up_mm_s, 90);
  EXPECT_EQ(s.lift_s, 0.2);
  EXPECT_EQ(parse_plotter_spec("fill=circle,pens=6").pens, 6);
  for (const char* bad :
       {"fill=zigzag", "pen=-1mm", "fill=spiral,pen=-1mm", "tsp,fill=spiral", "zigzag",
        "fill=spiral,fill=hatch", "fill=spiral,speed=0", "fill=spiral,pens=2.5", "tsp=1",
        "fill=spiral,", "pen=0.3mm", "fill=spiral,colour=red", "fill=spiral,lift=x"}) {
    const std::string e = test::error_of([&] { parse_plotter_spec(bad); });
    EXPECT_NE(e.find("--plotter"), std::string::npos) << bad << ": " << e;
  }
  EXPECT_NE(test::error_of([] { parse_plotter_spec("fill=zigzag"); }).find("zigzag"),
            std::string::npos);
  std::vector<double> xy;
  EXPECT_THROW(dot_stroke(PlotterMode::Spiral, 0, 0, 1, 0, xy), InputError);
  EXPECT_THROW(dot_stroke(PlotterMode::Spiral, 0, 0, -1, 1, xy), InputError);
}

}  // namespace bbn

namespace bbn {

namespace {
double ink(const Raster& g) {
  double s = 0;
  for (const float v : g.data) s += 1 - v;
  return s;
}
}  // namespace

// The PNG of a plot draws the pen's strokes: a TSP line between two dots is a capsule of the
// pen's width (area w·L + π(w/2)², closed form), solid on its axis and empty a pen away.
TEST(PlotterRender, TspLineIsACapsuleOfThePensWidth) {
  StippleResult r = random_dots(2, 64, 32, 1, 1, 1);
  const double px = r.domain.pixel_size();
  r.sampling.samples.positions = {10 * px, 16 * px, 50 * px, 16 * px};
  PlotterSpec spec;
  spec.mode = PlotterMode::Tsp;
  const PlotterPlot plot = plan_plotter(r, spec, 4.0, 1.0);
  for (const double scale : {1.0, 2.0}) {
    SCOPED_TRACE(scale);
    const Raster g = render_plot(r, plot, scale);
    ASSERT_EQ(g.channels, 1);
    ASSERT_EQ(g.width, int(64 * scale));
    const double w = 4 * scale, len = 40 * scale;
    EXPECT_NEAR(ink(g), w * len + std::numbers::pi * w * w / 4, 0.01 * w * len);
    EXPECT_EQ(g.at(int(30 * scale), int(16 * scale)), 0.f);
    EXPECT_EQ(g.at(int(30 * scale), int(16 * scale + w)), 1.f);
    EXPECT_EQ(g.at(int(4 * scale), int(16 * scale)), 1.f);  // before the first dot's cap
  }
}

// A filled dot renders as its disc: the union of the spiral's (hatch's, rings') turns, each
// counted once, holds π r² of ink (within the stroke's 0.02 w overshoot and the 4×4 sampling),
// where summing the turns' coverages would hold far more. Coloured layers composite in colour.
TEST(PlotterRender, AFilledDotHoldsItsDiscsInk) {
  StippleResult r = random_dots(1, 64, 64, 1, 1, 1);
  const double px = r.domain.pixel_size();
  r.sampling.samples.positions = {32 * px, 32 * px};
  r.dot_radii = {14.f};
  for (const PlotterMode mode : {PlotterMode::Spiral, PlotterMode::Hatch, PlotterMode::Circle}) {
    SCOPED_TRACE(to_string(mode));
    PlotterSpec spec;
    spec.mode = mode;
    const PlotterPlot plot = plan_plotter(r, spec, 1.5, 1.0);
    const Raster g = render_plot(r, plot, 1.0);
    EXPECT_NEAR(ink(g), std::numbers::pi * 14 * 14, 0.02 * std::numbers::pi * 14 * 14);
    EXPECT_EQ(g.at(32, 32), 0.f);
    EXPECT_EQ(g.at(32, 32 + 16), 1.f);
  }
  r.dot_colors = {0.8f, 0.2f, 0.1f};
  PlotterSpec spec;
  spec.mode = PlotterMode::Spiral;
  const Raster c = render_plot(r, plan_plotter(r, spec, 1.5, 1.0), 1.0);
  ASSERT_EQ(c.channels, 3);
  EXPECT_NEAR(c.at(32, 32, 0), 0.8f, 0.01f);  // the palette of one colour is that colour
  EXPECT_NEAR(c.at(32, 32, 2), 0.1f, 0.01f);
  EXPECT_EQ(c.at(2, 2, 1), 1.f);
}

}  // namespace bbn
