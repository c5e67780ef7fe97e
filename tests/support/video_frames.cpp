#include "support/video_frames.hpp"

#include <algorithm>
#include <cmath>

namespace bbn::test {

SyntheticFrame moving_frame(int w, int h, double t, double dx, double dy, double square_scale) {
  SyntheticFrame f;
  f.rgb = Raster(w, h, 3);
  f.grey.resize(std::size_t(w) * h);
  // Blob centres and sizes on a fixed pseudo-random layout (relative to the frame), 24 of them.
  struct Blob {
    double x, y, s, a;
  };
  std::vector<Blob> blobs;
  std::uint32_t z = 12345;
  auto next = [&] {
    z = z * 1664525u + 1013904223u;
    return double(z >> 8) / double(1u << 24);
  };
  for (int k = 0; k < 24; ++k)
    blobs.push_back(
        {next() * w, next() * h, (0.04 + 0.08 * next()) * std::min(w, h), 0.25 + 0.5 * next()});
  const double side = 0.25 * std::min(w, h) * square_scale;
  const double cx = 0.55 * w, cy = 0.45 * h;
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < w; ++i) {
      const double x = i + 0.5 - t * dx, y = j + 0.5 - t * dy;  // scene coordinates
      double v = 0.9;
      for (const Blob& b : blobs) {
        const double r2 = ((x - b.x) * (x - b.x) + (y - b.y) * (y - b.y)) / (b.s * b.s);
        v -= b.a * std::exp(-r2) * 0.6;
      }
      // The square: darkness ramps over one pixel at its border (a sharp but smooth edge).
      const double ex = side / 2 - std::abs(x - cx), ey = side / 2 - std::abs(y - cy);
      const double inside = std::clamp(std::min(ex, ey) + 0.5, 0.0, 1.0);
      v = v * (1 - inside) + 0.15 * inside;
      v = std::clamp(v, 0.0, 1.0);
      const float r = float(v), g = float(std::clamp(v * 0.95 + 0.03, 0.0, 1.0)),
                  b = float(std::clamp(v * 1.05 - 0.02, 0.0, 1.0));
      f.rgb.at(i, j, 0) = r, f.rgb.at(i, j, 1) = g, f.rgb.at(i, j, 2) = b;
      f.grey[std::size_t(j) * w + i] =
          std::uint8_t(std::lround(255.0 * (0.299 * r + 0.587 * g + 0.114 * b)));
    }
  return f;
}

}  // namespace bbn::test
