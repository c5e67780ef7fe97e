#include "bbn/io/image.hpp"

#include <fmt/format.h>

#include <cerrno>
#include <cstring>
#include <filesystem>

#include "bbn/core/error.hpp"
#include "bbn/io/file.hpp"

#define STB_IMAGE_IMPLEMENTATION
#define STBI_FAILURE_USERMSG
#define STB_IMAGE_WRITE_IMPLEMENTATION
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#pragma GCC diagnostic ignored "-Wunused-parameter"
#pragma GCC diagnostic ignored "-Wsign-compare"
#include <stb_image.h>
#include <stb_image_write.h>
#pragma GCC diagnostic pop

namespace bbn::io {

Raster load_image(const std::string& path, ImageChannels channels) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::exists(path, ec))
    throw InputError(fmt::format("cannot open image '{}': no such file", path));
  if (fs::is_directory(path, ec))
    throw InputError(fmt::format("'{}' is a directory, not an image", path));
  int w = 0, h = 0, n = 0;
  const int want = channels == ImageChannels::Grey ? 1 : 3;
  unsigned char* px = stbi_load(path.c_str(), &w, &h, &n, want);
  if (!px) throw InputError(fmt::format("cannot read image '{}': {}", path, stbi_failure_reason()));
  if (w < 2 || h < 2) {
    stbi_image_free(px);
    throw InputError(
        fmt::format("image '{}' is {}×{} pixels: at least 2×2 are needed", path, w, h));
  }
  Raster r(w, h, want);
  for (int c = 0; c < want; ++c)
    for (std::size_t i = 0; i < r.pixels(); ++i) r.plane(c)[i] = px[i * want + c] / 255.f;
  stbi_image_free(px);
  return r;
}

namespace {
std::vector<unsigned char> to_bytes(const Raster& image) {
  if (image.channels != 1 && image.channels != 3)
    throw Error(fmt::format("write_png: 1 or 3 channels expected, got {}", image.channels));
  std::vector<unsigned char> bytes(image.pixels() * image.channels);
  for (int c = 0; c < image.channels; ++c)
    for (std::size_t i = 0; i < image.pixels(); ++i) {
      const float v = std::clamp(image.plane(c)[i], 0.f, 1.f);
      bytes[i * image.channels + c] = static_cast<unsigned char>(std::lround(v * 255.f));
    }
  return bytes;
}
void append(void* ctx, void* data, int size) {
  static_cast<std::string*>(ctx)->append(static_cast<const char*>(data), std::size_t(size));
}
}  // namespace

std::string encode_png(const Raster& image) {
  const auto bytes = to_bytes(image);
  std::string out;
  if (!stbi_write_png_to_func(append, &out, image.width, image.height, image.channels, bytes.data(),
                              image.width * image.channels))
    throw Error("PNG encoding failed");
  return out;
}

void write_png(const std::string& path, const Raster& image) {
  write_atomically(path, encode_png(image));
}

}  // namespace bbn::io
