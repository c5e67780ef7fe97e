// Bilateral relaxation (Section 4.2): 10 CCVT iterations with 20,000 sites on a 512×512 image, and
// 10 Lloyd iterations with 100,000 sites on a 1024×1024 field, each from bilateral dart throwing.
#include <benchmark/benchmark.h>

#include "bbn/io/image.hpp"
#include "bbn/synthesis/dart_throwing.hpp"
#include "bbn/synthesis/relaxation.hpp"

namespace {

using namespace bbn;

void run(benchmark::State& state, const PlanarDomain& p, std::size_t n, RelaxationMethod method) {
  const BilateralMetric m{1.0, 9.0};
  const DiscreteDomain d = DiscreteDomain::from_planar(p, {.metric = m});
  DartThrowingOptions o;
  o.target_count = n;
  o.metric = m;
  const SampleSet init = throw_darts(p, o).samples;
  for (auto _ : state) {
    const RelaxationResult r = relax(d, init, {.method = method, .iterations = 10});
    // On a const copy: Debian 12's Google Benchmark (1.7.1, GCC 12) clobbered a non-const double
    // passed to DoNotOptimize ("+m,r" constraint), and the counter read 0 or garbage.
    const double after = r.energy_after;
    benchmark::DoNotOptimize(after);
    state.counters["energy_ratio"] = r.energy_before > 0 ? after / r.energy_before : 0;
  }
  state.counters["sites"] = double(n);
  state.counters["dense_points"] = double(d.size());
}

void BM_Ccvt10_20k_Camera512(benchmark::State& state) {
  const PlanarDomain p = PlanarDomain::from_raster(
      io::load_image(BBN_SOURCE_DIR "/data/camera.png", io::ImageChannels::Grey));
  run(state, p, 20000, RelaxationMethod::Ccvt);
}
void BM_Lloyd10_100k_Circle1024(benchmark::State& state) {
  run(state, PlanarDomain::analytic(AnalyticFeature::Circle, false, 1024), 100000,
      RelaxationMethod::Lloyd);
}
BENCHMARK(BM_Ccvt10_20k_Camera512)->Unit(benchmark::kSecond)->Iterations(1);
BENCHMARK(BM_Lloyd10_100k_Circle1024)->Unit(benchmark::kSecond)->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
