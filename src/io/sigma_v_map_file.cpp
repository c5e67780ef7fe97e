// σv-map files (io/sigma_v_map_file.hpp): float multipliers through io/float_image.hpp, grey
// images through io/image.hpp.
#include "bbn/io/sigma_v_map_file.hpp"

#include <fmt/format.h>

#include <cctype>
#include <climits>
#include <cstdint>

#include "bbn/core/error.hpp"
#include "bbn/io/file.hpp"
#include "bbn/io/float_image.hpp"

namespace bbn::io {

namespace {

constexpr const char* kWhat =
    "a float σv map must be a 1-channel 32-bit float PFM or TIFF of multipliers (or give a grey "
    "PNG / PGM)";

bool float_image(std::string_view b) {
  const bool pfm = b.size() >= 3 && b[0] == 'P' && (b[1] == 'F' || b[1] == 'f') &&
                   std::isspace(static_cast<unsigned char>(b[2]));
  const bool tiff = b.size() >= 4 && (b.substr(0, 4) == std::string_view("II*\0", 4) ||
                                      b.substr(0, 4) == std::string_view("MM\0*", 4));
  return pfm || tiff;
}

}  // namespace

SigmaVMap decode_sigma_v_map(std::string_view bytes, const std::string& name,
                             const ImageLimits& limits) {
  ImageLimits lim = limits;
  lim.downscale = false;
  if (float_image(bytes)) {
    const Raster m = decode_float_image(bytes, name, {"σv map", kWhat, 1}, lim);
    try {
      SigmaVMap s = SigmaVMap::from_multipliers(m);
      s.description = fmt::format("file {} {}x{}", name, m.width, m.height);
      return s;
    } catch (const InputError& e) {
      throw InputError(fmt::format("'{}': {}", name, e.what()));
    }
  }
  const Raster g = decode_image(bytes, name, ImageChannels::Grey, lim);
  SigmaVMap s = SigmaVMap::from_grey(g);
  s.description = fmt::format("grey file {} {}x{}", name, g.width, g.height);
  return s;
}

SigmaVMap read_sigma_v_map(const std::string& path, const ImageLimits& limits) {
  return decode_sigma_v_map(read_input(path, "σv map", std::uint64_t(INT_MAX)), input_name(path),
                            limits);
}

}  // namespace bbn::io
