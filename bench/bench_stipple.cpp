// Stippling end to end (decode the PNG, stipple, write SVG and PNG), as `bbn stipple` does it:
// 50,000 dots on a 1024×1024 photo and 1,000,000 dots on a 4096×4096 one (data/camera.png
// upsampled bilinearly, so that the photo's edges and textures are kept), plus the measures and
// the plotter path. Peak resident memory is reported as a counter.
//   bench/bench_stipple --benchmark_filter=EndToEnd
#include <benchmark/benchmark.h>
#include <sys/resource.h>

#include <filesystem>

#include "bbn/apps/stipple.hpp"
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

}  // namespace

BENCHMARK_MAIN();
