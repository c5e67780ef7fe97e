// Anisotropic relaxation (issue 18): 10 CCVT and 10 Lloyd iterations with 10,000 sites on the
// 512×512 torus grid (σv = ∞) from a random start, without a field (Lloyd: L-BFGS, and the
// Anderson map with lbfgs_memory = 0 that a field takes), with a constant k = 3 field and with a
// rotating k = 3 field.
#include <benchmark/benchmark.h>

#include "bbn/core/rng.hpp"
#include "bbn/domain/anisotropy_field.hpp"
#include "bbn/synthesis/relaxation.hpp"

namespace {

using namespace bbn;

// field: 0 none, 1 constant k = 3, 2 rotating k = 3; lbfgs: Lloyd's lbfgs_memory.
void run(benchmark::State& state, RelaxationMethod method, int field, int lbfgs) {
  const int R = 512;
  const DiscreteDomain iso =
      DiscreteDomain::grid(R, R, true, {.metric = BilateralMetric::spatial()});
  const AnisotropyField f = field == 1
                                ? AnisotropyField::constant(3, 0.5, iso.width(), iso.height(), true)
                                : AnisotropyField::rotating(3, R, iso.width(), iso.height(), true);
  const DiscreteDomain d =
      field ? DiscreteDomain::grid(R, R, true,
                                   {.metric = BilateralMetric::spatial(), .anisotropy = &f})
            : DiscreteDomain::grid(R, R, true, {.metric = BilateralMetric::spatial()});
  Rng rng(7);
  SampleSet init(2, 0);
  for (int i = 0; i < 10000; ++i) {
    const double p[2] = {rng.uniform() * d.width(), rng.uniform() * d.height()};
    init.push_back(p, {});
  }
  for (auto _ : state) {
    RelaxationOptions o;
    o.method = method;
    o.iterations = 10;
    o.lbfgs_memory = lbfgs;
    const RelaxationResult r = relax(d, init, o);
    const double after = r.energy_after;  // a const copy (see bench_relaxation.cpp)
    benchmark::DoNotOptimize(after);
    state.counters["energy_ratio"] = r.energy_before > 0 ? after / r.energy_before : 0;
  }
}

void BM_AnisoCcvt10_10k_Torus512(benchmark::State& state) {
  run(state, RelaxationMethod::Ccvt, int(state.range(0)), 7);
}
void BM_AnisoLloyd10_10k_Torus512(benchmark::State& state) {
  run(state, RelaxationMethod::Lloyd, int(state.range(0)), int(state.range(1)));
}
BENCHMARK(BM_AnisoCcvt10_10k_Torus512)
    ->Arg(0)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kSecond)
    ->Iterations(1);
BENCHMARK(BM_AnisoLloyd10_10k_Torus512)
    ->Args({0, 7})
    ->Args({0, 0})
    ->Args({1, 7})
    ->Args({2, 7})
    ->Unit(benchmark::kSecond)
    ->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
