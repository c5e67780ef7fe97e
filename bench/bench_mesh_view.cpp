// Ray casting a mesh (mesh_view), per frame of `bbn animate`: MeshScene::render at 640×480 (one
// primary ray a pixel, shading), lines() of that frame, cast() and visible() of 8000 screen
// points. The mesh is CGAL's elephant (/tmp/cgal/data/meshes/elephant.off, ~5.6k triangles;
// tests/io/geometry_test.cpp shows how to extract Debian's CGAL demo data) or, if absent, a
// 40k-triangle UV sphere (Render/sphere:1 always the sphere). The budget: render ≤ ~12 ms
// with 2 threads.
//   bench/bench_mesh_view
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <cmath>
#include <filesystem>
#include <numbers>
#include <vector>

#include "bbn/apps/mesh_view.hpp"
#include "bbn/io/geometry.hpp"

namespace {

bbn::TriangleMesh uv_sphere(int rings, int segments) {
  bbn::TriangleMesh m;
  for (int i = 0; i <= rings; ++i)
    for (int j = 0; j < segments; ++j) {
      const double th = std::numbers::pi * i / rings, ph = 2 * std::numbers::pi * j / segments;
      m.positions.insert(m.positions.end(),
                         {std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th)});
    }
  for (int i = 0; i < rings; ++i)
    for (int j = 0; j < segments; ++j) {
      const auto a = std::uint32_t(i * segments + j),
                 b = std::uint32_t(i * segments + (j + 1) % segments), c = a + segments,
                 d = b + segments;
      if (i > 0) m.triangles.insert(m.triangles.end(), {a, c, b});
      if (i + 1 < rings) m.triangles.insert(m.triangles.end(), {b, c, d});
    }
  return m;
}

/// 0: the elephant (or the sphere if absent), 1: the sphere.
const bbn::TriangleMesh& mesh(int which = 0) {
  static const bbn::TriangleMesh sphere = uv_sphere(100, 200);
  static const bbn::TriangleMesh elephant = [] {
    const std::string path = "/tmp/cgal/data/meshes/elephant.off";
    if (std::filesystem::exists(path)) return bbn::io::read_geometry(path).mesh;
    return sphere;
  }();
  return which == 0 ? elephant : sphere;
}

struct Fixture {
  explicit Fixture(int which = 0) : scene(mesh(which)), cam(scene.camera({}, {}, 25)) {}
  bbn::MeshScene scene;
  bbn::PinholeCamera cam;
};

void Render(benchmark::State& state) {
  const Fixture f(int(state.range(0)));
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism,
                              std::size_t(state.range(1)));
  for (auto _ : state) benchmark::DoNotOptimize(f.scene.render(f.cam).hits);
  state.counters["triangles"] = double(mesh(int(state.range(0))).triangle_count());
  state.counters["hits"] = double(f.scene.render(f.cam).hits);
}
BENCHMARK(Render)
    ->ArgNames({"sphere", "threads"})
    ->Args({0, 1})
    ->Args({0, 2})
    ->Args({1, 1})
    ->Args({1, 2})
    ->Unit(benchmark::kMillisecond);

void Lines(benchmark::State& state) {
  const Fixture f;
  const bbn::MeshFrame frame = f.scene.render(f.cam);
  for (auto _ : state) benchmark::DoNotOptimize(f.scene.lines(frame, f.cam).silhouette.data[0]);
}
BENCHMARK(Lines)->Unit(benchmark::kMillisecond);

void CastAndVisible(benchmark::State& state) {
  const Fixture f;
  const std::size_t n = 8000;
  std::vector<double> xy(2 * n), p(3 * n);
  std::vector<std::uint8_t> seen(n);
  for (std::size_t i = 0; i < n; ++i)  // a jittered-looking spread over the frame
    xy[2 * i] = std::fmod(i * 0.618034 * 640, 640), xy[2 * i + 1] = 480.0 * (i + 0.5) / n;
  for (auto _ : state) {
    f.scene.cast(f.cam, xy.data(), n, p.data());
    f.scene.visible(f.cam, p.data(), n, seen.data());
    benchmark::DoNotOptimize(seen[0]);
  }
}
BENCHMARK(CastAndVisible)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
