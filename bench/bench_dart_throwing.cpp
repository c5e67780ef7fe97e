// Dart throwing speed: samples per second, uniform (σv = ∞, torus) and bilateral (512×512 grey
// image, σv = 9), on one thread and on all cores. ρ and conflicts are reported as counters so that
// a speed-up can never hide a quality loss.
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include <limits>

#include "bbn/analysis/spacing.hpp"
#include "bbn/domain/anisotropy_field.hpp"
#include "bbn/domain/sigma_v_map.hpp"
#include "bbn/io/image.hpp"
#include "bbn/synthesis/dart_throwing.hpp"

namespace {

using namespace bbn;

// One case: N = range(0) on range(1) threads. With a J̇ field (issue 18) ρ and conflicts are not
// counted (spacing and count_conflicts are isotropic; tests check them by brute force).
// With a σv map (issue 19) likewise: the spatial ρ only (the pair rule is checked by brute force
// in the tests). Maximal runs (issue 19, maximal = 1: maximal_target N, 2: maximal at the radius of
// ρ = 0.7766 for N) count the samples of the maximal set.
void run(benchmark::State& state, const PlanarDomain& d, double sigma_v, const Periodicity& per,
         double area, const AnisotropyField* field = nullptr, int maximal = 0,
         const SigmaVMap* map = nullptr) {
  const int threads = int(state.range(1));
  tbb::task_arena arena(threads);
  DartThrowingOptions o;
  o.target_count = std::size_t(state.range(0));
  o.metric = BilateralMetric{1.0, sigma_v};
  o.anisotropy = field;
  o.sigma_v_map = map;
  if (maximal == 1) o.maximal_target = o.target_count;
  if (maximal == 2) {
    o.maximal = true;
    o.radius = 0.7766 * hexagonal_spacing(area, double(o.target_count));
  }
  DartThrowingResult r;
  for (auto _ : state) {
    arena.execute([&] { r = throw_darts(d, o); });
    benchmark::DoNotOptimize(r.samples.positions.data());
  }
  const double n = double(r.samples.size());
  state.counters["samples_per_s"] =
      benchmark::Counter(n * state.iterations(), benchmark::Counter::kIsRate);
  state.counters["samples_per_s_per_core"] =
      benchmark::Counter(n * state.iterations() / threads, benchmark::Counter::kIsRate);
  if (maximal) {
    state.counters["count"] = n;
    state.counters["gap_samples"] = double(r.gap_samples);
    state.counters["maximal_runs"] = r.maximal_runs;
  }
  state.counters["darts_per_sample"] = double(r.attempts) / double(r.samples.size());
  if (field) return;
  if (map) {
    state.counters["rho_spatial"] =
        spacing(r.samples, BilateralMetric::spatial(), d.area(), per).rho;
    return;
  }
  const SpacingReport s = spacing(r.samples, o.metric, area, per);
  state.counters["rho"] = s.rho;
  state.counters["conflicts"] =
      double(count_conflicts(r.samples, o.metric, r.radius, o.conflict, per));
}

void BM_UniformTorus(benchmark::State& state) {
  static const PlanarDomain torus = PlanarDomain::unit_square(true);
  run(state, torus, std::numeric_limits<double>::infinity(), {true, 1, 1}, 1.0);
}

// Small N (issue 19): the unit square (not the torus: its edges are what tph_poisson samples too),
// one thread, 10⁴ to 10⁶, where a fixed setup would show as a lower rate at 10⁴.
void BM_UniformSquare(benchmark::State& state) {
  static const PlanarDomain square = PlanarDomain::unit_square(false);
  run(state, square, std::numeric_limits<double>::infinity(), {}, 1.0);
}

void BM_BilateralImage512(benchmark::State& state) {
  static const PlanarDomain cam = PlanarDomain::from_raster(
      io::load_image(BBN_SOURCE_DIR "/data/camera.png", io::ImageChannels::Grey));
  run(state, cam, 9.0, {}, cam.lifted_area(BilateralMetric{1, 9}));
}

// Anisotropic dart throwing (issue 18) beside BM_BilateralImage512 and BM_UniformTorus: the same
// domains and N with a J̇ field, range(2) = 0 the identity field (the anisotropic code path with
// J̇ = I: the same samples), 1 a constant stretch k = 3 at 30°, 2 the rotating field k = 4.
AnisotropyField bench_field(int kind, const PlanarDomain& d) {
  if (kind == 0) return AnisotropyField::constant(1, 0, d.width(), d.height(), d.toroidal());
  if (kind == 1) return AnisotropyField::constant(3, 0.5236, d.width(), d.height(), d.toroidal());
  const int res = d.has_raster() ? d.raster_width() : 512;
  return AnisotropyField::rotating(4, res, d.width(), d.height(), d.toroidal());
}
void BM_AnisotropicImage512(benchmark::State& state) {
  static const PlanarDomain cam = PlanarDomain::from_raster(
      io::load_image(BBN_SOURCE_DIR "/data/camera.png", io::ImageChannels::Grey));
  const AnisotropyField F = bench_field(int(state.range(2)), cam);
  run(state, cam, 9.0, {}, 0, &F);
}
void BM_AnisotropicTorus(benchmark::State& state) {
  static const PlanarDomain torus = PlanarDomain::unit_square(true);
  const AnisotropyField F = bench_field(int(state.range(2)), torus);
  run(state, torus, std::numeric_limits<double>::infinity(), {true, 1, 1}, 1.0, &F);
}

// Spatially varying σv (issue 19) beside BM_BilateralImage512: the same image, σv and N with the
// map halves:0.5:inf (features weighed 4× on the left, ignored on the right).
void BM_SigmaVMap(benchmark::State& state) {
  static const PlanarDomain cam = PlanarDomain::from_raster(
      io::load_image(BBN_SOURCE_DIR "/data/camera.png", io::ImageChannels::Grey));
  static const SigmaVMap map = SigmaVMap::halves(0.5, std::numeric_limits<double>::infinity(),
                                                 cam.raster_width(), cam.raster_height());
  run(state, cam, 9.0, {}, 0, nullptr, 0, &map);
}
// Maximal sampling (issue 19) beside BM_UniformTorus and BM_BilateralImage512: range(2) = 1
// maximal_target N, 2 maximal at a given radius (ρ = 0.7766 for N).
void BM_MaximalTorus(benchmark::State& state) {
  static const PlanarDomain torus = PlanarDomain::unit_square(true);
  run(state, torus, std::numeric_limits<double>::infinity(), {true, 1, 1}, 1.0, nullptr,
      int(state.range(2)));
}
void BM_MaximalImage512(benchmark::State& state) {
  static const PlanarDomain cam = PlanarDomain::from_raster(
      io::load_image(BBN_SOURCE_DIR "/data/camera.png", io::ImageChannels::Grey));
  run(state, cam, 9.0, {}, cam.lifted_area(BilateralMetric{1, 9}), nullptr, int(state.range(2)));
}

}  // namespace

BENCHMARK(BM_MaximalTorus)
    ->Args({1000000, 1, 1})
    ->Args({1000000, 1, 2})
    ->Args({100000, 1, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(3);
BENCHMARK(BM_MaximalImage512)
    ->Args({100000, 1, 1})
    ->Args({100000, 1, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(3);
BENCHMARK(BM_UniformTorus)
    ->Args({1000000, 1})
    ->Args({1000000, 2})
    ->Args({100000, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(3);
// Small N: enough iterations for a 10⁴ run of a few milliseconds (MinTime), beside the 10⁵ and 10⁶
// ones, whose per-sample rates it should match.
BENCHMARK(BM_UniformSquare)
    ->Args({10000, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(1.0);
BENCHMARK(BM_UniformSquare)
    ->Args({100000, 1})
    ->Args({1000000, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(3);
BENCHMARK(BM_BilateralImage512)
    ->Args({10000, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(1.0);
BENCHMARK(BM_BilateralImage512)
    ->Args({100000, 1})
    ->Args({100000, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(3);
BENCHMARK(BM_SigmaVMap)
    ->Args({100000, 1})
    ->Args({100000, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(3);
BENCHMARK(BM_AnisotropicImage512)
    ->Args({100000, 1, 0})
    ->Args({100000, 1, 1})
    ->Args({100000, 1, 2})
    ->Args({100000, 2, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(3);
BENCHMARK(BM_AnisotropicTorus)
    ->Args({100000, 1, 1})
    ->Args({100000, 1, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(3);
BENCHMARK_MAIN();
