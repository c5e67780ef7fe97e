// Dart throwing from fixed samples, at the video's frame size: a 640×480 grey frame (camera.png
// resized), ~20,000 samples. A fresh run with the radius given (what a first frame costs) against
// a fill of 5 % gaps around the fixed rest (what a later frame's throw_darts costs), plus the
// pipeline's other per-frame steps on the fixed set (evaluate_samples, keep_conflict_free).
// σv = 9 (bilateral) and ∞, one radius and adaptive (stippling: importance 1 − grey,
// importance_max = 1, the mean rule). Range args: (σv = ∞ ? 1 : 0, adaptive, threads).
#include <benchmark/benchmark.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <limits>
#include <vector>

#include "bbn/analysis/spacing.hpp"
#include "bbn/io/image.hpp"
#include "bbn/synthesis/dart_throwing.hpp"

namespace {

using namespace bbn;

// Bilinear resize (pixel centres mapped onto each other).
Raster resize(const Raster& in, int w, int h) {
  Raster out(w, h, 1);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const double px = (x + 0.5) * in.width / w - 0.5, py = (y + 0.5) * in.height / h - 0.5;
      out.at(x, y, 0) = float(in.bilinear(px, py, 0, false));
    }
  return out;
}

struct Frame {
  Raster grey, importance;
  PlanarDomain domain;
};
const Frame& frame() {
  static const Frame f = [] {
    Raster grey = resize(io::load_image(BBN_SOURCE_DIR "/data/camera.png", io::ImageChannels::Grey),
                         640, 480);
    Raster importance(640, 480, 1);
    for (std::size_t i = 0; i < grey.pixels(); ++i) importance.data[i] = 1.f - grey.data[i];
    PlanarDomain d = PlanarDomain::from_raster(grey);
    return Frame{std::move(grey), std::move(importance), std::move(d)};
  }();
  return f;
}

DartThrowingOptions options(const benchmark::State& state) {
  DartThrowingOptions o;
  o.target_count = 20000;
  o.metric = BilateralMetric{1.0, state.range(0) ? std::numeric_limits<double>::infinity() : 9.0};
  if (state.range(1)) {
    o.importance = &frame().importance;
    o.importance_max = 1;
    o.conflict = ConflictRule::Mean;
  }
  return o;
}

// A first frame: 20,000 samples with a derived radius; the radius is then kept for every frame.
struct Setup {
  DartThrowingResult first;
  SampleSet fixed;  // the first frame minus 5 % gaps: 2.5 % in discs, 2.5 % at random
};
Setup setup(const DartThrowingOptions& o) {
  Setup s;
  s.first = throw_darts(frame().domain, o);
  const SampleSet& all = s.first.samples;
  s.fixed = SampleSet(2, 0);
  const double W = frame().domain.width(), H = frame().domain.height();
  const double disc2 = 0.025 * W * H / (8 * 3.14159265358979);  // 8 discs of 0.3 % each
  for (std::size_t i = 0; i < all.size(); ++i) {
    const double x = all.positions[2 * i], y = all.positions[2 * i + 1];
    bool gap = i % 40 == 17;
    for (int k = 0; k < 8; ++k) {
      const double cx = W * (0.1 + 0.11 * k), cy = H * (0.2 + 0.08 * k);
      gap = gap || (x - cx) * (x - cx) + (y - cy) * (y - cy) < disc2;
    }
    if (!gap) s.fixed.push_back(all.position(i), {});
  }
  return s;
}

void report(benchmark::State& state, const DartThrowingResult& r, std::size_t fixed) {
  state.counters["fixed"] = double(fixed);
  state.counters["new"] = double(r.samples.size() - fixed);
  state.counters["darts"] = double(r.attempts);
  state.counters["saturated"] = r.saturated;
  state.counters["rounds"] = r.rounds;
}

void BM_Fresh(benchmark::State& state) {
  DartThrowingOptions o = options(state);
  const Setup s = setup(o);
  o.radius = s.first.radius;
  o.seed = 2;
  tbb::task_arena arena(int(state.range(2)));
  DartThrowingResult r;
  for (auto _ : state) {
    arena.execute([&] { r = throw_darts(frame().domain, o); });
    benchmark::DoNotOptimize(r.samples.positions.data());
  }
  report(state, r, 0);
}

void BM_Fill(benchmark::State& state) {
  DartThrowingOptions o = options(state);
  const Setup s = setup(o);
  o.radius = s.first.radius;
  o.fixed = &s.fixed;
  o.seed = 2;
  tbb::task_arena arena(int(state.range(2)));
  DartThrowingResult r;
  for (auto _ : state) {
    arena.execute([&] { r = throw_darts(frame().domain, o); });
    benchmark::DoNotOptimize(r.samples.positions.data());
  }
  report(state, r, s.fixed.size());
  const Periodicity none{};
  state.counters["conflicts"] =
      double(count_conflicts(r.samples, o.metric, r.radius, o.conflict, none));
}

// The other per-frame steps on the fixed set: evaluate_samples, then keep_conflict_free.
void BM_EvaluateAndKeep(benchmark::State& state) {
  DartThrowingOptions o = options(state);
  const Setup s = setup(o);
  o.radius = s.first.radius;
  tbb::task_arena arena(int(state.range(2)));
  std::size_t kept = 0;
  for (auto _ : state) {
    arena.execute([&] {
      const SampleSet e = evaluate_samples(frame().domain, o, s.fixed.positions);
      kept = keep_conflict_free(e, o.metric, o.radius, o.conflict).size();
    });
    benchmark::DoNotOptimize(kept);
  }
  state.counters["kept"] = double(kept);
}

void args(benchmark::internal::Benchmark* b) {
  for (int inf : {0, 1})
    for (int adaptive : {0, 1})
      for (int threads : {1, 2}) b->Args({inf, adaptive, threads});
  b->ArgNames({"inf", "adaptive", "threads"})->Unit(benchmark::kMillisecond)->UseRealTime();
}

}  // namespace

BENCHMARK(BM_Fresh)->Apply(args);
BENCHMARK(BM_Fill)->Apply(args);
BENCHMARK(BM_EvaluateAndKeep)->Apply(args);
BENCHMARK_MAIN();
