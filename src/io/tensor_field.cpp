// Tensor-field files (io/tensor_field.hpp): PFM or 32-bit float TIFF, decoded by
// io/float_image.hpp and encoded by OpenCV's imgcodecs (TIFF) or here (PFM).
#include "bbn/io/tensor_field.hpp"

#include <fmt/format.h>

#include <cctype>
#include <climits>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <opencv2/core.hpp>
#include <opencv2/core/utils/logger.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <vector>

#include "bbn/core/error.hpp"
#include "bbn/domain/planar_domain.hpp"
#include "bbn/io/file.hpp"
#include "bbn/io/float_image.hpp"
#include "bbn/io/output.hpp"

namespace bbn::io {

namespace {

constexpr const char* kWhat =
    "a tensor field must be a 3-channel 32-bit float PFM or TIFF (R, G, B = J̇'s a, b, c)";

}  // namespace

Raster decode_tensor_field(std::string_view bytes, const std::string& name,
                           const ImageLimits& limits) {
  Raster r = decode_float_image(bytes, name, {"tensor field", kWhat, 3}, limits);
  for (int c = 0; c < 3; ++c)
    for (int y = 0; y < r.height; ++y)
      for (int x = 0; x < r.width; ++x)
        if (const float v = r.at(x, y, c); !std::isfinite(v))
          throw InputError(fmt::format("tensor field '{}': pixel ({}, {}) has {} value in {}", name,
                                       x, y, std::isnan(v) ? "a NaN" : "an infinite",
                                       c == 0   ? "a (red)"
                                       : c == 1 ? "b (green)"
                                                : "c (blue)"));
  return r;
}

Raster read_tensor_field(const std::string& path, const ImageLimits& limits) {
  return decode_tensor_field(read_input(path, "tensor field", std::uint64_t(INT_MAX)),
                             input_name(path), limits);
}

AnisotropyField load_anisotropy_field(const std::string& path, const PlanarDomain& domain,
                                      const ImageLimits& limits) {
  const Raster abc = read_tensor_field(path, limits);
  try {
    AnisotropyField f =
        AnisotropyField::from_jacobians(abc, domain.width(), domain.height(), domain.toroidal());
    f.check_fits(domain);
    f.description = fmt::format("file {} {}x{}", input_name(path), abc.width, abc.height);
    return f;
  } catch (const InputError& e) {
    throw InputError(fmt::format("tensor field '{}': {}", input_name(path), e.what()));
  }
}

std::string encode_tensor_field(const Raster& abc, Format format) {
  if (abc.channels != 3 || abc.empty())
    throw Error(fmt::format("encode_tensor_field: 3 channels expected, got {}", abc.channels));
  if (format == Format::Pfm) {  // little endian (scale −1), rows from the bottom up
    std::string out = fmt::format("PF\n{} {}\n-1\n", abc.width, abc.height);
    const std::size_t head = out.size();
    out.resize(head + abc.pixels() * 12);
    unsigned char* p = reinterpret_cast<unsigned char*>(out.data() + head);
    for (int y = abc.height - 1; y >= 0; --y)
      for (int x = 0; x < abc.width; ++x)
        for (int c = 0; c < 3; ++c, p += 4) {
          const float f = abc.at(x, y, c);
          std::uint32_t u;
          std::memcpy(&u, &f, 4);
          for (int k = 0; k < 4; ++k) p[k] = static_cast<unsigned char>(u >> (8 * k));
        }
    return out;
  }
  if (format != Format::Tiff) throw Error("encode_tensor_field: PFM or TIFF only");
  cv::Mat m(abc.height, abc.width, CV_32FC3);
  for (int y = 0; y < abc.height; ++y) {
    auto* row = m.ptr<cv::Vec3f>(y);
    for (int x = 0; x < abc.width; ++x)
      for (int c = 0; c < 3; ++c) row[x][2 - c] = abc.at(x, y, c);
  }
  // LZW: lossless (OpenCV's default for float TIFF is the lossy SGILOG).
  std::vector<unsigned char> buf;
  if (!cv::imencode(".tiff", m, buf, {cv::IMWRITE_TIFF_COMPRESSION, 5}))
    throw Error("TIFF encoding failed");
  return std::string(buf.begin(), buf.end());
}

void write_tensor_field(const std::string& path, const Raster& abc) {
  Format f{};
  if (!format_of_extension(path, f) || (f != Format::Pfm && f != Format::Tiff))
    throw InputError(
        fmt::format("tensor field '{}': give it a name ending in .pfm, .tif or .tiff", path));
  write_output(path, f, encode_tensor_field(abc, f));
}

}  // namespace bbn::io
