// Stippling end to end (decode the PNG, stipple, write SVG and PNG), as `bbn stipple` does it:
// 50,000 dots on a 1024×1024 photo and 1,000,000 dots on a 4096×4096 one (data/camera.png
// upsampled bilinearly, so that the photo's edges and textures are kept), plus the measures and
// the plotter path. Peak resident memory is reported as a counter.
//   bench/bench_stipple --benchmark_filter=EndToEnd
#include <benchmark/benchmark.h>
#include <sys/resource.h>

#include <filesystem>
#include <limits>

#include "bbn/apps/stipple.hpp"
#include "bbn/domain/sigma_v_map.hpp"
#include "bbn/io/image.hpp"
#include "bbn/io/output.hpp"

namespace {

std::string photo(int size) {
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("bbn-bench-camera-" + std::to_string(size) + ".png"))
                               .string();
  if (std::filesystem::exists(path)) return path;
  const bbn::Raster src = bbn::io::load_image(std::string(BBN_SOURCE_DIR) + "/data/camera.png",
                                              bbn::io::ImageChannels::Grey);
  bbn::Raster big(size, size, 1);
  const double s = double(src.width) / size;
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) big.at(x, y) = src.bilinear((x + 0.5) * s, (y + 0.5) * s, 0);
  bbn::io::write_png(path, big);
  return path;
}

double peak_mib() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_maxrss) / 1024.0;
}

void EndToEnd(benchmark::State& state) {
  const int size = int(state.range(0));
  const std::size_t n = std::size_t(state.range(1));
  const bool variable = state.range(2) != 0;
  const std::string in = photo(size);
  const std::string out = (std::filesystem::temp_directory_path() / "bbn-bench-stipple").string();
  for (auto _ : state) {
    const bbn::Raster grey = bbn::io::load_image(in, bbn::io::ImageChannels::Grey);
    bbn::StippleOptions o;
    o.dots = n;
    o.dot_mode = variable ? bbn::DotMode::Variable : bbn::DotMode::Uniform;
    const bbn::StippleResult r = bbn::stipple(grey, o);
    bbn::io::write_output(out + ".svg", bbn::io::Format::Svg, bbn::stipple_svg(r));
    bbn::io::write_png(out + ".png", bbn::render_stipple(r));
    benchmark::DoNotOptimize(r.size());
  }
  state.counters["dots"] = double(n);
  state.counters["peak_MiB"] = peak_mib();
}
BENCHMARK(EndToEnd)
    ->Args({1024, 50000, 0})
    ->Args({1024, 50000, 1})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);
BENCHMARK(EndToEnd)->Args({4096, 1000000, 0})->Unit(benchmark::kMillisecond)->Iterations(1);

void Measures(benchmark::State& state) {
  const int size = int(state.range(0));
  const bbn::Raster grey = bbn::io::load_image(photo(size), bbn::io::ImageChannels::Grey);
  bbn::StippleOptions o;
  o.dots = std::size_t(state.range(1));
  const bbn::StippleResult r = bbn::stipple(grey, o);
  for (auto _ : state) benchmark::DoNotOptimize(bbn::measure_stipple(r, grey).tone_psnr);
}
BENCHMARK(Measures)->Args({1024, 50000})->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(Measures)->Args({4096, 1000000})->Unit(benchmark::kMillisecond)->Iterations(1);

void PlotterPath(benchmark::State& state) {
  const int size = int(state.range(0));
  const bbn::Raster grey = bbn::io::load_image(photo(size), bbn::io::ImageChannels::Grey);
  bbn::StippleOptions o;
  o.dots = std::size_t(state.range(1));
  const bbn::StippleResult r = bbn::stipple(grey, o);
  bbn::PlotterPath p;
  for (auto _ : state) p = bbn::plotter_path(r);
  state.counters["length_px"] = p.length;
  state.counters["nn_length_px"] = p.length_nearest_neighbour;
}
BENCHMARK(PlotterPath)->Args({1024, 50000})->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(PlotterPath)->Args({4096, 1000000})->Unit(benchmark::kMillisecond)->Iterations(1);

// Spatially varying σv (issue 19): data/camera.png, 20,000 dots, σv = 9 with the map range(0) =
// 0 halves:0.5:inf, 1 constant:0.5, 2 constant:inf. Counters: each half's edge fraction (its dots
// within the whole run's dot spacing of a Canny edge: measure_stipple on the half's dots, the
// middle 10 % left out), for halves to set beside the constant maps' same halves.
bbn::StippleResult dots_within(const bbn::StippleResult& r, double x0, double x1) {
  bbn::StippleResult h = r;
  bbn::SampleSet& s = h.sampling.samples;
  s.positions.clear(), s.features.clear(), s.radius.clear();
  h.dot_radii.clear(), h.dot_colors.clear();
  const bbn::SampleSet& a = r.sampling.samples;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const double x = r.x_px(i) / r.width_px;
    if (x < x0 || x >= x1) continue;
    s.positions.insert(s.positions.end(), {a.positions[2 * i], a.positions[2 * i + 1]});
    for (int c = 0; c < a.feature_dim; ++c)
      s.features.push_back(a.features[i * std::size_t(a.feature_dim) + std::size_t(c)]);
    if (!a.radius.empty()) s.radius.push_back(a.radius[i]);
    h.dot_radii.push_back(r.dot_radii[i]);
    for (int c = 0; c < 3 && !r.dot_colors.empty(); ++c)
      h.dot_colors.push_back(r.dot_colors[3 * i + c]);
  }
  return h;
}
void SigmaVMapHalves(benchmark::State& state) {
  const bbn::Raster grey = bbn::io::load_image(std::string(BBN_SOURCE_DIR) + "/data/camera.png",
                                               bbn::io::ImageChannels::Grey);
  const double inf = std::numeric_limits<double>::infinity();
  const int kind = int(state.range(0));
  const bbn::SigmaVMap map = kind == 0   ? bbn::SigmaVMap::halves(0.5, inf, grey.width, grey.height)
                             : kind == 1 ? bbn::SigmaVMap::constant(0.5)
                                         : bbn::SigmaVMap::constant(inf);
  bbn::StippleOptions o;
  o.dots = 20000;
  o.sigma_v_map = &map;
  bbn::StippleResult r;
  for (auto _ : state) r = bbn::stipple(grey, o);
  bbn::StippleMeasureOptions mo;
  mo.edge_distance_px = std::sqrt(double(grey.width) * grey.height / double(r.size()));
  const bbn::StippleMeasures all = bbn::measure_stipple(r, grey, mo);
  const bbn::StippleMeasures left = bbn::measure_stipple(dots_within(r, 0, 0.45), grey, mo);
  const bbn::StippleMeasures right = bbn::measure_stipple(dots_within(r, 0.55, 1), grey, mo);
  state.counters["edge_fraction"] = all.edge_fraction;
  state.counters["edge_area_fraction"] = all.edge_area_fraction;
  state.counters["edge_fraction_left"] = left.edge_fraction;
  state.counters["edge_fraction_right"] = right.edge_fraction;
  state.counters["dots_left"] = double(dots_within(r, 0, 0.45).size());
  state.counters["dots_right"] = double(dots_within(r, 0.55, 1).size());
}
BENCHMARK(SigmaVMapHalves)->DenseRange(0, 2)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
