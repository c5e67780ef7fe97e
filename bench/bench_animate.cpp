// Cross-dimensional stylization end to end, as `bbn animate` runs it: per frame ray cast the mesh
// (640×480), track the samples, remove, add, dots, render the stipples, encode (Motion-JPEG) —
// 8,000 samples (the target: ≥ 10 frames per second on this machine). The mesh is CGAL's
// elephant (Debian's libcgal-dev demo data, extracted once into the temp folder;
// scripts/install-deps installs it). Counter fps = frames per second over 40 frames turning 3°
// each, frame 0 included; steady_fps = the same from frame 1 on (frame 0 is a full fill at the
// calibrated radius, about a second); render_ms = the ray casting alone (2×2 rays where the outline
// crosses a pixel).
//   bench/bench_animate --benchmark_filter=EndToEnd
#include <benchmark/benchmark.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>

#include "bbn/apps/animate.hpp"
#include "bbn/io/geometry.hpp"
#include "bbn/io/video.hpp"

namespace {

constexpr int kFrames = 40;

// The elephant from CGAL's demo data (empty when the data is not installed).
bbn::TriangleMesh mesh() {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "bbn-bench-cgal";
  const fs::path off = dir / "data/meshes/elephant.off";
  const char* tarball = "/usr/share/doc/libcgal-dev/data.tar.gz";
  if (!fs::exists(off) && fs::exists(tarball)) {
    fs::create_directories(dir);
    const std::string cmd = "tar -xzf " + std::string(tarball) + " -C " + dir.string() +
                            " data/meshes/elephant.off 2>/dev/null";
    if (std::system(cmd.c_str()) != 0) fs::remove(off);
  }
  if (fs::exists(off)) return bbn::io::read_geometry(off.string()).mesh;
  return {};
}

void EndToEnd(benchmark::State& state) {
  const auto method = bbn::all_animate_methods()[std::size_t(state.range(1))];
  const bool measures = state.range(2) != 0;
  const bbn::TriangleMesh m = mesh();
  if (m.empty()) {
    state.SkipWithError("CGAL's demo data (libcgal-demo) is not installed");
    return;
  }
  const std::string out =
      (std::filesystem::temp_directory_path() / "bbn-bench-animate.avi").string();
  double frames = 0, seconds = 0, render = 0, steady = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    bbn::AnimateOptions o;
    o.stipple.dots = std::size_t(state.range(0));
    o.method = method;
    o.spin.degrees_per_frame = 3;
    o.measure = measures;
    bbn::MeshAnimator a(m, o);
    bbn::io::VideoWriter writer(out, {o.camera.width, o.camera.height, 25.0, false});
    auto t1 = t0;
    for (int f = 0; f < kFrames; ++f) {
      a.step();
      render += a.stats().render_seconds;
      writer.write(bbn::render_stipple(a.current()));
      frames += 1;
      if (f == 0) t1 = std::chrono::steady_clock::now();
    }
    writer.finish();
    const auto t2 = std::chrono::steady_clock::now();
    seconds += std::chrono::duration<double>(t2 - t0).count();
    steady += std::chrono::duration<double>(t2 - t1).count();
  }
  state.counters["fps"] = frames / seconds;
  state.counters["steady_fps"] = (frames - double(state.iterations())) / steady;
  state.counters["render_ms"] = 1e3 * render / frames;
  state.counters["triangles"] = double(m.triangle_count());
  state.SetLabel(bbn::to_string(method));
}
BENCHMARK(EndToEnd)
    ->ArgNames({"samples", "method", "measures"})
    ->Args({8000, 0, 0})
    ->Args({8000, 3, 0})
    ->Args({8000, 2, 0})
    ->Args({8000, 1, 0})
    ->Args({8000, 0, 1})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
