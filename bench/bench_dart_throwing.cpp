// Dart throwing speed: samples per second, uniform (σv = ∞, torus) and bilateral (512×512 grey
// image, σv = 9), on one thread and on all cores. ρ and conflicts are reported as counters so that
// a speed-up can never hide a quality loss.
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include <limits>

#include "bbn/analysis/spacing.hpp"
#include "bbn/io/image.hpp"
#include "bbn/synthesis/dart_throwing.hpp"

namespace {

using namespace bbn;

void run(benchmark::State& state, const PlanarDomain& d, double sigma_v, const Periodicity& per,
         double area) {
  const int threads = int(state.range(1));
  tbb::task_arena arena(threads);
  DartThrowingOptions o;
  o.target_count = std::size_t(state.range(0));
  o.metric = BilateralMetric{1.0, sigma_v};
  DartThrowingResult r;
  for (auto _ : state) {
    arena.execute([&] { r = throw_darts(d, o); });
    benchmark::DoNotOptimize(r.samples.positions.data());
  }
  state.counters["samples_per_s"] =
      benchmark::Counter(double(o.target_count) * state.iterations(), benchmark::Counter::kIsRate);
  state.counters["samples_per_s_per_core"] = benchmark::Counter(
      double(o.target_count) * state.iterations() / threads, benchmark::Counter::kIsRate);
  const SpacingReport s = spacing(r.samples, o.metric, area, per);
  state.counters["rho"] = s.rho;
  state.counters["conflicts"] =
      double(count_conflicts(r.samples, o.metric, r.radius, o.conflict, per));
  state.counters["darts_per_sample"] = double(r.attempts) / double(r.samples.size());
}

void BM_UniformTorus(benchmark::State& state) {
  static const PlanarDomain torus = PlanarDomain::unit_square(true);
  run(state, torus, std::numeric_limits<double>::infinity(), {true, 1, 1}, 1.0);
}

void BM_BilateralImage512(benchmark::State& state) {
  static const PlanarDomain cam = PlanarDomain::from_raster(
      io::load_image(BBN_SOURCE_DIR "/data/camera.png", io::ImageChannels::Grey));
  run(state, cam, 9.0, {}, cam.lifted_area(BilateralMetric{1, 9}));
}

}  // namespace

BENCHMARK(BM_UniformTorus)
    ->Args({1000000, 1})
    ->Args({1000000, 2})
    ->Args({100000, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(3);
BENCHMARK(BM_BilateralImage512)
    ->Args({100000, 1})
    ->Args({100000, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(3);
BENCHMARK_MAIN();
