// libFuzzer target: image decoding (bbn::io::decode_image: PNG, JPEG, BMP, GIF, TGA, PGM/PPM...).
//
// Contract checked: any bytes either decode into a consistent raster or throw bbn::InputError.
// The pixel limit is small (1 Mpx) so that absurd declared sizes are rejected before any large
// allocation. An image that decodes as grey must decode as RGB too (same size), and downscaling
// it into a quarter of its pixels must give a raster within that limit.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string_view>

#include "bbn/core/error.hpp"
#include "bbn/io/image.hpp"

namespace {

constexpr std::uint64_t kMaxPixels = std::uint64_t(1) << 20;

void check(bool ok, const char* what) {
  if (ok) return;
  std::fprintf(stderr, "fuzz_image: invariant broken: %s\n", what);
  __builtin_trap();
}

void check_raster(const bbn::Raster& r, int channels, std::uint64_t max_pixels) {
  check(r.width >= 2 && r.height >= 2, "at least 2x2");
  check(r.channels == channels, "channel count");
  check(r.pixels() <= max_pixels, "within the pixel limit");
  check(r.data.size() == r.pixels() * std::size_t(channels), "data size");
  for (float v : r.data) check(v >= 0.f && v <= 1.f, "values in [0, 1]");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  bbn::io::ImageLimits limits;
  limits.max_pixels = kMaxPixels;
  bbn::Raster grey;
  try {
    grey = bbn::io::decode_image(bytes, "fuzz.img", bbn::io::ImageChannels::Grey, limits);
  } catch (const bbn::InputError&) {
    // Rejected as grey: RGB must not crash either (it is decoded separately).
    try {
      (void)bbn::io::decode_image(bytes, "fuzz.img", bbn::io::ImageChannels::Rgb, limits);
    } catch (const bbn::InputError&) {
    }
    return 0;
  }
  check_raster(grey, 1, kMaxPixels);

  bbn::Raster rgb;
  try {
    rgb = bbn::io::decode_image(bytes, "fuzz.img", bbn::io::ImageChannels::Rgb, limits);
  } catch (const bbn::InputError& e) {
    std::fprintf(stderr, "fuzz_image: decodes as grey but not as RGB: %s\n", e.what());
    __builtin_trap();
  }
  check_raster(rgb, 3, kMaxPixels);
  check(rgb.width == grey.width && rgb.height == grey.height, "grey and RGB sizes agree");

  // Downscaling into a quarter of the pixels (never below 2x2).
  bbn::io::ImageLimits small;
  small.max_pixels = std::max<std::uint64_t>(4, grey.pixels() / 4);
  small.downscale = true;
  const bbn::Raster down =
      bbn::io::decode_image(bytes, "fuzz.img", bbn::io::ImageChannels::Grey, small);
  check_raster(down, 1, small.max_pixels);
  return 0;
}
