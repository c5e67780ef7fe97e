// The analysis reductions give the same bits on any number of threads: the DDA histogram (every
// variant), the gathered differences (same list, same order) and the power spectrum (exact and
// gridded), each computed on one thread and twice on two. A sum whose partial results are combined
// per thread, or in an order the schedule picks, differs in its last bits between these runs.
#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <functional>
#include <vector>

#include "analysis/point_sets.hpp"
#include "bbn/analysis/dda.hpp"
#include "bbn/analysis/spectrum.hpp"

namespace bbn {
namespace {

// f() on one thread, then twice on two: all three results equal, bit for bit.
template <class T>
void expect_same_on_any_thread_count(const std::function<T()>& f, const char* what) {
  T one, two, again;
  tbb::task_arena(1).execute([&] { one = f(); });
  tbb::task_arena arena(2);
  arena.execute([&] { two = f(); });
  arena.execute([&] { again = f(); });
  EXPECT_TRUE(one == two) << what << ": 1 thread vs 2";
  EXPECT_TRUE(two == again) << what << ": 2 threads, run to run";
}

TEST(ReductionDeterminism, DdaHistogramOnAnyThreadCount) {
  const SampleSet pd = testing::poisson_disk(0.012, 3);  // ~5,000 points
  const PlanarDomain torus = PlanarDomain::unit_square(true);
  const PlanarDomain square = PlanarDomain::unit_square(false);
  const PlanarDomain circle = PlanarDomain::analytic(AnalyticFeature::Circle, false, 256);
  DdaOptions bilateral;
  bilateral.variant = DdaVariant::Bilateral;
  bilateral.metric = {1.0, 9.0};
  DdaOptions adaptive;
  adaptive.variant = DdaVariant::Adaptive;
  const struct {
    const PlanarDomain& domain;
    DdaOptions o;
    const char* what;
  } cases[] = {{torus, {}, "uniform, torus"},
               {square, {}, "uniform, square (edge weights)"},
               {square, adaptive, "adaptive"},
               {circle, bilateral, "bilateral"}};
  for (const auto& c : cases) {
    expect_same_on_any_thread_count<std::vector<double>>(
        [&] { return dda({pd}, c.domain, c.o).histogram.values; }, c.what);
    expect_same_on_any_thread_count<std::vector<double>>(
        [&] {
          const Differences d = gather_differences(pd, c.domain, c.o);
          std::vector<double> all = d.chi;
          all.insert(all.end(), d.weight.begin(), d.weight.end());
          return all;
        },
        c.what);
  }
}

TEST(ReductionDeterminism, SpectrumOnAnyThreadCount) {
  const SampleSet wn = testing::white_noise(20000, 4);
  for (SpectrumMethod m : {SpectrumMethod::Exact, SpectrumMethod::Gridded}) {
    SpectrumOptions o;
    o.method = m;
    o.frequencies = m == SpectrumMethod::Exact ? 64 : 256;
    expect_same_on_any_thread_count<std::vector<double>>(
        [&] { return periodogram(wn.positions.data(), wn.size(), o).power.values; },
        to_string(m).c_str());
  }
}

// The gridded spectrum cuts its grid into bands of rows; any cut gives the same sums in the same
// order, so a grid of one band (F = 8: 16 rows, spread 12 reaching over the whole grid) agrees with
// the exact DFT as closely as a large one.
TEST(ReductionDeterminism, GriddedSpectrumWithFootprintsWiderThanTheGrid) {
  const SampleSet wn = testing::white_noise(500, 7);
  SpectrumOptions o;
  o.frequencies = 8;
  o.method = SpectrumMethod::Exact;
  const auto exact = periodogram(wn.positions.data(), wn.size(), o).power.values;
  o.method = SpectrumMethod::Gridded;
  const auto gridded = periodogram(wn.positions.data(), wn.size(), o).power.values;
  double mean = 0;
  for (double v : exact) mean += v / double(exact.size());
  for (std::size_t k = 0; k < exact.size(); ++k)
    EXPECT_NEAR(gridded[k], exact[k], 1e-9 * mean) << k;
}

}  // namespace
}  // namespace bbn
