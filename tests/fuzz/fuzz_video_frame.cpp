// libFuzzer target: decoded video frames (bbn::io::convert_frame, the part of video reading bbn
// does itself).
//
// Input: 5 header bytes, then the frame's bytes. width = b0 % 65 and height = b1 % 65 (0 included),
// depth = b2 % 8 (OpenCV's codes: 0, 2 and 5 are read, the others refused), channels = b3 % 6
// (1, 3 and 4 are read), step = the row's bytes + (int8) b4 (so too short and unaligned steps
// come up).
//
// Contract checked: the bytes either convert or throw bbn::InputError; a converted frame is
// width × height, RGB in [0, 1] with a grey byte per pixel that is OpenCV's 8-bit BGR→grey of the
// RGB rounded to bytes (grey frames: R = G = B); converting never reads outside the bytes (ASan).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <vector>

#include "bbn/core/error.hpp"
#include "bbn/io/video.hpp"

namespace {

void check(bool ok, const char* what) {
  if (ok) return;
  std::fprintf(stderr, "fuzz_video_frame: invariant broken: %s\n", what);
  __builtin_trap();
}

unsigned to8(float v) {
  return unsigned(std::lround(v * 255.f));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 5) return 0;
  const int width = data[0] % 65, height = data[1] % 65;
  const int depth = data[2] % 8, channels = data[3] % 6;
  const int offset = int(static_cast<std::int8_t>(data[4]));
  const int sample = depth == 2 ? 2 : depth >= 4 ? 4 : 1;
  const long long row = (long long)width * channels * sample;
  const long long step = row + offset;
  if (step < 0) return 0;
  // The frame's bytes in a buffer of their own, so that ASan sees any read past them.
  const std::vector<std::uint8_t> bytes(data + 5, data + size);
  bbn::io::VideoFrame f;
  try {
    bbn::io::convert_frame(bytes.empty() ? nullptr : bytes.data(), bytes.size(), width, height,
                           depth, channels, std::size_t(step), f);
  } catch (const bbn::InputError&) {
    return 0;
  }
  check(width >= 1 && height >= 1, "a converted frame is at least 1x1");
  check(depth == 0 || depth == 2 || depth == 5, "only 8-bit, 16-bit and float are read");
  check(channels == 1 || channels == 3 || channels == 4, "only 1, 3 and 4 channels are read");
  check(f.width() == width && f.height() == height, "size");
  check(f.rgb.channels == 3 && f.rgb.data.size() == f.rgb.pixels() * 3, "RGB raster");
  check(f.grey.size() == f.rgb.pixels(), "a grey byte per pixel");
  for (float v : f.rgb.data) check(v >= 0.f && v <= 1.f, "RGB in [0, 1]");
  const std::size_t n = f.rgb.pixels();
  for (std::size_t k = 0; k < n; ++k) {
    const float r = f.rgb.plane(0)[k], g = f.rgb.plane(1)[k], b = f.rgb.plane(2)[k];
    if (channels == 1) check(r == g && g == b, "a grey frame has R = G = B");
    const unsigned y = (9798u * to8(r) + 19235u * to8(g) + 3735u * to8(b) + 16384u) >> 15;
    check(f.grey[k] == y, "grey is BGR->grey of the RGB");
  }
  return 0;
}
