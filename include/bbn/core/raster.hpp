#pragma once
// A plain multi-channel float raster (planar: channel, then row, then column). No file I/O here:
// decoding images is the io layer's job.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

namespace bbn {

struct Raster {
  int width = 0, height = 0, channels = 0;
  std::vector<float> data;

  Raster() = default;
  Raster(int w, int h, int c, float fill = 0.f)
      : width(w), height(h), channels(c), data(std::size_t(w) * h * c, fill) {}

  std::size_t pixels() const { return std::size_t(width) * height; }
  bool empty() const { return data.empty(); }
  float* plane(int c) { return data.data() + c * pixels(); }
  const float* plane(int c) const { return data.data() + c * pixels(); }
  float& at(int x, int y, int c = 0) { return data[c * pixels() + std::size_t(y) * width + x]; }
  float at(int x, int y, int c = 0) const {
    return data[c * pixels() + std::size_t(y) * width + x];
  }

  /// Bilinear interpolation of channel c at continuous pixel coordinates (pixel centres at i+0.5),
  /// clamped at the border, or wrapped when `periodic`.
  float bilinear(double px, double py, int c, bool periodic = false) const {
    const double fx = px - 0.5, fy = py - 0.5;
    int x0 = fast_floor(fx), y0 = fast_floor(fy);
    const float tx = float(fx - x0), ty = float(fy - y0);
    int x1 = x0 + 1, y1 = y0 + 1;
    if (periodic) {
      x0 = wrap(x0, width), x1 = wrap(x1, width), y0 = wrap(y0, height), y1 = wrap(y1, height);
    } else {
      x0 = std::clamp(x0, 0, width - 1), x1 = std::clamp(x1, 0, width - 1);
      y0 = std::clamp(y0, 0, height - 1), y1 = std::clamp(y1, 0, height - 1);
    }
    const float* p = plane(c);
    const float a = p[std::size_t(y0) * width + x0], b = p[std::size_t(y0) * width + x1];
    const float d = p[std::size_t(y1) * width + x0], e = p[std::size_t(y1) * width + x1];
    return (a + (b - a) * tx) + ((d + (e - d) * tx) - (a + (b - a) * tx)) * ty;
  }

  /// floor() for the hot loops: without SSE4.1, std::floor is a library call.
  static int fast_floor(double x) {
    const int i = int(x);
    return i - int(x < double(i));
  }

  static int wrap(int i, int n) {
    i %= n;
    return i < 0 ? i + n : i;
  }
};

}  // namespace bbn
