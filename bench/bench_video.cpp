// Video stylization end to end, as `bbn video` runs it: decode a 640×480 Motion-JPEG clip, optical
// flow, advect, remove, add, dots, render, encode — 20,000 dots (the target: ≥ 10 frames
// per second on this machine, real time 25 the aim). The clip is a slow pan over data/camera.png
// (upsampled to 800×600, a 640×480 window moving by (2, 1) px per frame), made once in the temp
// folder. Counter fps = frames per second over the whole clip; `measures` adds the per-frame
// measures (ρ, tone, edges, flicker) that the report needs.
//   bench/bench_video --benchmark_filter=EndToEnd
#include <benchmark/benchmark.h>

#include <chrono>
#include <filesystem>

#include "bbn/apps/video_stipple.hpp"
#include "bbn/io/image.hpp"
#include "bbn/io/video.hpp"

namespace {

constexpr int kW = 640, kH = 480, kFrames = 40;

std::string clip() {
  const std::string path =
      (std::filesystem::temp_directory_path() / "bbn-bench-pan-640x480.avi").string();
  if (std::filesystem::exists(path)) return path;
  const bbn::Raster src = bbn::io::load_image(std::string(BBN_SOURCE_DIR) + "/data/camera.png",
                                              bbn::io::ImageChannels::Rgb);
  const double s = double(src.width) / 800.0;
  bbn::io::VideoWriter out(path, {kW, kH, 25.0, true});
  bbn::Raster frame(kW, kH, 3);
  for (int t = 0; t < kFrames; ++t) {
    for (int c = 0; c < 3; ++c)
      for (int y = 0; y < kH; ++y)
        for (int x = 0; x < kW; ++x)
          frame.at(x, y, c) = src.bilinear((x + 2 * t + 0.5) * s, (y + t + 0.5) * s, c);
    out.write(frame);
  }
  out.finish();
  return path;
}

void EndToEnd(benchmark::State& state) {
  const std::size_t n = std::size_t(state.range(0));
  const bool measures = state.range(1) != 0;
  const bool bilateral = state.range(2) != 0;
  const std::string in = clip();
  const std::string out = (std::filesystem::temp_directory_path() / "bbn-bench-video.avi").string();
  double frames = 0, seconds = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    bbn::io::VideoReader reader(in);
    bbn::io::VideoWriter writer(out, {kW, kH, reader.info().fps, false});
    bbn::VideoStippleOptions o;
    o.stipple.dots = n;
    if (!bilateral) {
      o.stipple.metric = bbn::StippleMetric::Adaptive;
      o.stipple.sigma_v = INFINITY;
    }
    o.measure = measures;
    bbn::VideoStippler v(o);
    bbn::io::VideoFrame f;
    while (reader.read(f)) {
      v.step(f.rgb, f.grey);
      writer.write(bbn::render_stipple(v.current()));
      frames += 1;
    }
    writer.finish();
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  state.counters["fps"] = frames / seconds;
  state.counters["dots"] = double(n);
}
BENCHMARK(EndToEnd)
    ->ArgNames({"dots", "measures", "bilateral"})
    ->Args({20000, 0, 1})
    ->Args({20000, 1, 1})
    ->Args({20000, 0, 0})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
