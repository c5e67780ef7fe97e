// Plotter fills and TSP art at 50,000 dots on data/camera.png upsampled to 1024² (as
// bench_stipple): plan_plotter (layers, pen order, lengths) and plotter_svg (the strokes as
// SVG) timed apart, per mode, with the default pen (0.3 mm on the default 96-per-inch page,
// 1.13 px), and with a 3-colour palette on coffee.png's colours.
//   bench/bench_stipple_plot
#include <benchmark/benchmark.h>

#include <filesystem>

#include "bbn/apps/stipple.hpp"
#include "bbn/apps/stipple_plot.hpp"
#include "bbn/io/image.hpp"

namespace {

constexpr double kPenPx = 0.3 / 25.4 * 96;

// The stippling, once per process: 50,000 variable dots (colour: RGB of coffee.png).
const bbn::StippleResult& dots(bool color) {
  static const bbn::StippleResult grey_dots = [] {
    const bbn::Raster src = bbn::io::load_image(std::string(BBN_SOURCE_DIR) + "/data/camera.png",
                                                bbn::io::ImageChannels::Grey);
    bbn::Raster big(1024, 1024, 1);
    const double s = double(src.width) / 1024;
    for (int y = 0; y < 1024; ++y)
      for (int x = 0; x < 1024; ++x) big.at(x, y) = src.bilinear((x + 0.5) * s, (y + 0.5) * s, 0);
    bbn::StippleOptions o;
    o.dots = 50000;
    return bbn::stipple(big, o);
  }();
  static const bbn::StippleResult color_dots = [] {
    const bbn::Raster rgb = bbn::io::load_image(std::string(BBN_SOURCE_DIR) + "/data/coffee.png",
                                                bbn::io::ImageChannels::Rgb);
    bbn::StippleOptions o;
    o.dots = 50000;
    o.color = true;
    return bbn::stipple(rgb, o);
  }();
  return color ? color_dots : grey_dots;
}

bbn::PlotterSpec spec_of(int mode, bool color) {
  bbn::PlotterSpec s;
  s.mode = bbn::PlotterMode(mode);
  s.pens = color ? 3 : 4;
  return s;
}

void PlotPlan(benchmark::State& state) {
  const bool color = state.range(1) != 0;
  const bbn::StippleResult& r = dots(color);
  const bbn::PlotterSpec spec = spec_of(int(state.range(0)), color);
  bbn::PlotterPlot p;
  for (auto _ : state) p = bbn::plan_plotter(r, spec, kPenPx, 96 / 25.4);
  state.SetLabel(bbn::to_string(spec.mode));
  state.counters["dots"] = double(r.size());
  state.counters["pen_down_m"] = p.pen_down_mm() / 1000;
  state.counters["plot_hours"] = p.seconds_estimate / 3600;
  state.counters["ordering_s"] = p.ordering_seconds;
  state.counters["pen_touches"] = double(p.pen_touches);
}

void PlotSvg(benchmark::State& state) {
  const bool color = state.range(1) != 0;
  const bbn::StippleResult& r = dots(color);
  const bbn::PlotterSpec spec = spec_of(int(state.range(0)), color);
  const bbn::PlotterPlot p = bbn::plan_plotter(r, spec, kPenPx, 96 / 25.4);
  const bbn::SvgPage page = bbn::svg_page(r.width_px, r.height_px);
  std::size_t bytes = 0;
  for (auto _ : state) bytes = bbn::plotter_svg(r, p, page).size();
  state.SetLabel(bbn::to_string(spec.mode));
  state.counters["MB"] = double(bytes) / 1e6;
}

// Modes: 1 spiral, 2 hatch, 3 circle, 4 tsp; second argument: colour layers.
BENCHMARK(PlotPlan)
    ->ArgsProduct({{1, 2, 3, 4}, {0}})
    ->Args({1, 1})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);
BENCHMARK(PlotSvg)
    ->ArgsProduct({{1, 2, 3, 4}, {0}})
    ->Args({1, 1})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);

}  // namespace

BENCHMARK_MAIN();
