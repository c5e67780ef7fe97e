// convert_frame: a decoded frame's bytes, as OpenCV hands them over, into a VideoFrame. No OpenCV
// header here: the fields are checked and converted by hand (the frame fuzzer's target).
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>

#include "bbn/core/error.hpp"
#include "bbn/io/video.hpp"

namespace bbn::io {

namespace {

// OpenCV's 8-bit BGR→grey (cv::cvtColor, COLOR_BGR2GRAY, CV_8U): 15-bit fixed point,
// Y = (9798 R + 19235 G + 3735 B + 2¹⁴) >> 15 (checked against OpenCV 4.6 on 10⁶ pixels).
std::uint8_t luma8(unsigned r, unsigned g, unsigned b) {
  return std::uint8_t((9798u * r + 19235u * g + 3735u * b + 16384u) >> 15);
}

std::uint8_t to8(float v) {
  return std::uint8_t(std::lround(v * 255.f));
}

// One sample as a value in [0, 1] (float samples clamped; NaN and ±∞ were rejected before).
float sample(const std::uint8_t* p, int depth) {
  switch (depth) {
    case 0:
      return float(*p) * (1.f / 255.f);
    case 2: {
      std::uint16_t v;
      std::memcpy(&v, p, sizeof v);
      return float(v) * (1.f / 65535.f);
    }
    default: {
      float v;
      std::memcpy(&v, p, sizeof v);
      return std::clamp(v, 0.f, 1.f);
    }
  }
}

}  // namespace

void convert_frame(const std::uint8_t* data, std::size_t bytes, int width, int height, int depth,
                   int channels, std::size_t step, VideoFrame& out) {
  if (width < 1 || height < 1)
    throw InputError(
        fmt::format("video frame is {}×{} pixels: at least 1×1 is needed", width, height));
  int size1 = 0;  // bytes per sample
  switch (depth) {
    case 0:
      size1 = 1;
      break;
    case 2:
      size1 = 2;
      break;
    case 5:
      size1 = 4;
      break;
    default:
      throw InputError(fmt::format(
          "video frame has pixel depth {}: bbn reads 8-bit, 16-bit and 32-bit float frames",
          depth));
  }
  if (channels != 1 && channels != 3 && channels != 4)
    throw InputError(fmt::format(
        "video frame has {} channels: bbn reads grey (1), BGR (3) and BGRA (4) frames", channels));
  // Every size in 64 bits, checked before it is used: width, height < 2³¹ and step < 2⁶⁴.
  const std::uint64_t row = std::uint64_t(width) * std::uint64_t(channels) * std::uint64_t(size1);
  if (step < row)
    throw InputError(
        fmt::format("video frame's row step is {} bytes, less than a row of {} pixels ({} bytes)",
                    step, width, row));
  if (step % std::size_t(size1) != 0)
    throw InputError(
        fmt::format("video frame's row step of {} bytes is not a whole number of {}-byte samples",
                    step, size1));
  const std::uint64_t rows_before = std::uint64_t(height) - 1;
  if (rows_before > 0 && step > (std::numeric_limits<std::uint64_t>::max() - row) / rows_before)
    throw InputError("video frame's sizes overflow");
  const std::uint64_t needed = rows_before * step + row;
  if (data == nullptr || bytes < needed)
    throw InputError(
        fmt::format("video frame data is {} bytes; {}×{} with {} channels at a step of {} needs {}",
                    data == nullptr ? 0 : bytes, width, height, channels, step, needed));
  if (depth == 5)
    for (int y = 0; y < height; ++y) {
      const std::uint8_t* p = data + std::size_t(y) * step;
      for (std::size_t i = 0; i < std::size_t(width) * std::size_t(channels); ++i) {
        float v;
        std::memcpy(&v, p + 4 * i, sizeof v);
        if (!std::isfinite(v))
          throw InputError(fmt::format("video frame has a {} at pixel ({}, {})",
                                       std::isnan(v) ? "NaN" : "non-finite value",
                                       i / std::size_t(channels), y));
      }
    }

  out.rgb = Raster(width, height, 3);
  out.grey.assign(std::size_t(width) * std::size_t(height), 0);
  float* r = out.rgb.plane(0);
  float* g = out.rgb.plane(1);
  float* b = out.rgb.plane(2);
  const std::size_t px = std::size_t(channels) * std::size_t(size1);
  if (depth == 0 && channels != 4) {  // the common case, from the bytes (3× faster)
    static const auto unit = [] {
      std::array<float, 256> t{};
      for (int i = 0; i < 256; ++i) t[std::size_t(i)] = float(i) * (1.f / 255.f);
      return t;
    }();
    for (int y = 0; y < height; ++y) {
      const std::uint8_t* p = data + std::size_t(y) * step;
      const std::size_t k0 = std::size_t(y) * std::size_t(width);
      for (std::size_t x = 0; x < std::size_t(width); ++x, p += px) {
        const std::uint8_t bv = p[0], gv = channels == 3 ? p[1] : bv,
                           rv = channels == 3 ? p[2] : bv;
        r[k0 + x] = unit[rv], g[k0 + x] = unit[gv], b[k0 + x] = unit[bv];
        out.grey[k0 + x] = channels == 3 ? luma8(rv, gv, bv) : bv;
      }
    }
    return;
  }
  for (int y = 0; y < height; ++y) {
    const std::uint8_t* p = data + std::size_t(y) * step;
    for (int x = 0; x < width; ++x, p += px) {
      const std::size_t k = std::size_t(y) * std::size_t(width) + std::size_t(x);
      if (channels == 1) {
        const float v = sample(p, depth);
        r[k] = g[k] = b[k] = v;
        out.grey[k] = to8(v);
        continue;
      }
      float bv = sample(p, depth), gv = sample(p + size1, depth), rv = sample(p + 2 * size1, depth);
      if (channels == 4) {  // composited onto white, as images are (io/image.hpp)
        const float a = sample(p + 3 * size1, depth);
        auto over_white = [a](float v) { return std::min(1.f, a * v + (1.f - a)); };
        rv = over_white(rv), gv = over_white(gv), bv = over_white(bv);
      }
      r[k] = rv, g[k] = gv, b[k] = bv;
      out.grey[k] = luma8(to8(rv), to8(gv), to8(bv));
    }
  }
}

}  // namespace bbn::io
