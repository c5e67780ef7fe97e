// Analysis speed: ρ of 1,000,000 points, the power spectrum of 100,000 points at 512×512
// frequencies (gridded and, for reference, exact at 10,000 points), the DDA of 100,000 points
// (uniform and bilateral on camera.png), and the coverage check of 10⁵ and 10⁶ points on the torus
// (default probes: r/8 apart, ~100 per point).
#include <benchmark/benchmark.h>

#include "bbn/analysis/coverage.hpp"
#include "bbn/analysis/dda.hpp"
#include "bbn/analysis/spacing.hpp"
#include "bbn/analysis/spectrum.hpp"
#include "bbn/core/rng.hpp"
#include "bbn/io/image.hpp"

namespace {

bbn::SampleSet jittered(std::size_t n, std::uint64_t seed) {
  // A jittered grid: as cheap to make as white noise, closer to blue noise in its neighbour counts.
  const int k = int(std::ceil(std::sqrt(double(n))));
  bbn::Rng rng(seed);
  bbn::SampleSet s(2, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const int cx = int(i % k), cy = int(i / k);
    s.positions.push_back((cx + rng.uniform()) / k);
    s.positions.push_back((cy + rng.uniform()) / k);
  }
  return s;
}

void BM_Rho(benchmark::State& st) {
  const auto s = jittered(std::size_t(st.range(0)), 1);
  for (auto _ : st)
    benchmark::DoNotOptimize(bbn::spacing(s, bbn::BilateralMetric::spatial(), 1.0, {true, 1, 1}));
  st.SetItemsProcessed(st.iterations() * st.range(0));
}
BENCHMARK(BM_Rho)->Arg(1000000)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_SpectrumGridded(benchmark::State& st) {
  const auto s = jittered(std::size_t(st.range(0)), 2);
  bbn::SpectrumOptions o;
  o.frequencies = 512;
  o.method = bbn::SpectrumMethod::Gridded;
  for (auto _ : st) benchmark::DoNotOptimize(bbn::periodogram(s.positions.data(), s.size(), o));
  st.SetItemsProcessed(st.iterations() * st.range(0));
}
BENCHMARK(BM_SpectrumGridded)->Arg(100000)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_SpectrumExact(benchmark::State& st) {
  const auto s = jittered(std::size_t(st.range(0)), 3);
  bbn::SpectrumOptions o;
  o.frequencies = 512;
  o.method = bbn::SpectrumMethod::Exact;
  for (auto _ : st) benchmark::DoNotOptimize(bbn::periodogram(s.positions.data(), s.size(), o));
  st.SetItemsProcessed(st.iterations() * st.range(0));
}
BENCHMARK(BM_SpectrumExact)
    ->Arg(10000)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(1);

void BM_DdaUniform(benchmark::State& st) {
  const auto s = jittered(std::size_t(st.range(0)), 4);
  const auto dom = bbn::PlanarDomain::unit_square(true);
  for (auto _ : st) benchmark::DoNotOptimize(bbn::dda({s}, dom, {}));
  st.SetItemsProcessed(st.iterations() * st.range(0));
}
BENCHMARK(BM_DdaUniform)->Arg(100000)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_DdaBilateralCamera(benchmark::State& st) {
  const auto dom = bbn::PlanarDomain::from_raster(
      bbn::io::load_image(BBN_SOURCE_DIR "/data/camera.png", bbn::io::ImageChannels::Grey));
  const auto s = jittered(std::size_t(st.range(0)), 5);
  bbn::DdaOptions o;
  o.variant = bbn::DdaVariant::Bilateral;
  o.metric = {1.0, 9.0};
  for (auto _ : st) benchmark::DoNotOptimize(bbn::dda({s}, dom, o));
  st.SetItemsProcessed(st.iterations() * st.range(0));
}
BENCHMARK(BM_DdaBilateralCamera)->Arg(100000)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

// r = 0.75 d_max (the radius of a typical dart-throwing set of N points), probes r/8 apart.
void BM_Coverage(benchmark::State& st) {
  const auto n = std::size_t(st.range(0));
  const auto s = jittered(n, 5);
  const auto torus = bbn::PlanarDomain::unit_square(true);
  bbn::CoverageOptions o;
  o.radius = 0.75 * bbn::hexagonal_spacing(1.0, double(n));
  bbn::CoverageReport r;
  for (auto _ : st) r = bbn::coverage(torus, s, bbn::BilateralMetric::spatial(), o);
  st.SetItemsProcessed(st.iterations() * st.range(0));
  st.counters["probes"] = double(r.probes);
  st.counters["probes/s"] =
      benchmark::Counter(double(r.probes) * double(st.iterations()), benchmark::Counter::kIsRate);
  st.counters["coverage"] = r.coverage;
}
BENCHMARK(BM_Coverage)
    ->Arg(100000)
    ->Arg(1000000)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(1);

BENCHMARK_MAIN();
