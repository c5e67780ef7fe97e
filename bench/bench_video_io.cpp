// Video I/O and optical flow at 640×480, on 2 threads: decoding a Motion-JPEG frame (VideoReader::
// read: FFmpeg's decode, BGR, then convert_frame to RGB floats and grey), convert_frame alone,
// encoding one (VideoWriter::write: the raster to BGR bytes, then FFmpeg's encode), and the flow
// between two frames with DIS (preset FAST) and Farnebäck. The frames: a smooth texture moving
// by (3.4, −2.1) px per frame, and stipple-like dots (harder for JPEG).
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <random>

#include "bbn/apps/optical_flow.hpp"
#include "bbn/io/video.hpp"

namespace {

constexpr int kW = 640, kH = 480;
constexpr double kPi = 3.14159265358979323846;

const tbb::global_control two_threads(tbb::global_control::max_allowed_parallelism, 2);

std::string temp(const std::string& name) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("bbn-bench-video-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}

// Frame t: a smooth colour texture moving by (3.4, −2.1) px per frame, or (dots) ~5000 black
// dots of radius 1.5 px on white.
bbn::Raster frame(int t, bool dots) {
  bbn::Raster r(kW, kH, 3, 1.f);
  if (dots) {
    std::mt19937 rng{unsigned(t)};
    std::uniform_real_distribution<double> u(0, 1);
    for (int k = 0; k < kW * kH / 60; ++k) {
      const double cx = u(rng) * kW, cy = u(rng) * kH;
      for (int y = std::max(0, int(cy) - 2); y <= std::min(kH - 1, int(cy) + 2); ++y)
        for (int x = std::max(0, int(cx) - 2); x <= std::min(kW - 1, int(cx) + 2); ++x) {
          const double d = std::hypot(x + 0.5 - cx, y + 0.5 - cy);
          const float v = float(std::clamp(d - 1.0, 0.0, 1.0));
          for (int c = 0; c < 3; ++c) r.at(x, y, c) = std::min(r.at(x, y, c), v);
        }
    }
    return r;
  }
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      const double u = x - 3.4 * t, v = y + 2.1 * t;
      r.at(x, y, 0) = float(0.5 + 0.3 * std::sin(2 * kPi * u / 37) * std::cos(2 * kPi * v / 23));
      r.at(x, y, 1) = float(0.5 + 0.3 * std::sin(2 * kPi * (u + v) / 29));
      r.at(x, y, 2) = float(0.5 + 0.3 * std::cos(2 * kPi * (u - 2 * v) / 41));
    }
  return r;
}

std::string make_video(bool dots) {
  const std::string path = temp(dots ? "dots.avi" : "texture.avi");
  if (std::filesystem::exists(path)) return path;
  bbn::io::VideoWriterOptions o;
  o.width = kW, o.height = kH, o.fps = 25;
  bbn::io::VideoWriter w(path, o);
  for (int t = 0; t < 20; ++t) w.write(frame(t, dots));
  w.finish();
  return path;
}

void BM_DecodeMjpeg(benchmark::State& st) {
  const std::string path = make_video(st.range(0) != 0);
  auto r = std::make_unique<bbn::io::VideoReader>(path);
  bbn::io::VideoFrame f;
  for (auto _ : st) {
    if (!r->read(f)) {
      st.PauseTiming();
      r = std::make_unique<bbn::io::VideoReader>(path);
      st.ResumeTiming();
      r->read(f);
    }
    benchmark::DoNotOptimize(f.grey.data());
  }
  st.SetItemsProcessed(st.iterations());
}
BENCHMARK(BM_DecodeMjpeg)
    ->ArgName("dots")
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_ConvertFrame(benchmark::State& st) {
  std::vector<std::uint8_t> bgr(std::size_t(kW) * kH * 3);
  for (std::size_t i = 0; i < bgr.size(); ++i) bgr[i] = std::uint8_t(i * 2654435761u >> 24);
  bbn::io::VideoFrame f;
  for (auto _ : st) {
    bbn::io::convert_frame(bgr.data(), bgr.size(), kW, kH, 0, 3, std::size_t(kW) * 3, f);
    benchmark::DoNotOptimize(f.grey.data());
  }
  st.SetItemsProcessed(st.iterations());
}
BENCHMARK(BM_ConvertFrame)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_EncodeMjpeg(benchmark::State& st) {
  const bool dots = st.range(0) != 0;
  std::vector<bbn::Raster> frames;
  for (int t = 0; t < 4; ++t) frames.push_back(frame(t, dots));
  bbn::io::VideoWriterOptions o;
  o.width = kW, o.height = kH, o.fps = 25;
  bbn::io::VideoWriter w(temp("encode.avi"), o);
  std::size_t k = 0;
  for (auto _ : st) w.write(frames[k++ % frames.size()]);
  w.finish();
  st.SetItemsProcessed(st.iterations());
}
BENCHMARK(BM_EncodeMjpeg)
    ->ArgName("dots")
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_Flow(benchmark::State& st) {
  const auto method = st.range(0) == 0 ? bbn::FlowMethod::Dis : bbn::FlowMethod::Farneback;
  bbn::io::VideoReader r(make_video(false));
  bbn::io::VideoFrame a, b;
  r.read(a);
  r.read(b);
  bbn::OpticalFlow of(method);
  bbn::Raster flow;
  for (auto _ : st) {
    of.compute(a.grey.data(), b.grey.data(), kW, kH, flow);
    benchmark::DoNotOptimize(flow.data.data());
  }
  // Mean endpoint error against the true (3.4, −2.1) in the interior, as a counter.
  double e = 0;
  long n = 0;
  for (int y = 32; y < kH - 32; ++y)
    for (int x = 32; x < kW - 32; ++x, ++n)
      e += std::hypot(flow.at(x, y, 0) - 3.4, flow.at(x, y, 1) + 2.1);
  st.counters["epe_px"] = e / double(n);
  st.SetLabel(bbn::to_string(method));
  st.SetItemsProcessed(st.iterations());
}
BENCHMARK(BM_Flow)
    ->ArgName("farneback")
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
