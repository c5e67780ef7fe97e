// Float images (io/float_image.hpp): PFM decoded here, 32-bit float TIFF by OpenCV's imgcodecs,
// after the header's size has been checked.
#include "bbn/io/float_image.hpp"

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
#include <string>

#include "bbn/core/error.hpp"

namespace bbn::io {

namespace {

struct Header {
  std::uint64_t width = 0, height = 0;
};

// PFM (decoded here: OpenCV's PFM reader goes through a temporary file): "PF" (colour) or "Pf"
// (grey), white space, width, height and scale (its sign the byte order: negative is little
// endian), one white-space byte, then the rows of floats from the bottom of the image up.
struct Pfm {
  std::uint64_t width = 0, height = 0;
  bool little = true;
  std::size_t data = 0;  // offset of the first float
  int channels = 3;
};

Pfm pfm_header(std::string_view b, const std::string& name, const FloatImageKind& kind) {
  auto corrupt = [&](const char* why) {
    return InputError(
        fmt::format("cannot read {} '{}': corrupt PFM header ({})", kind.noun, name, why));
  };
  Pfm h;
  std::size_t i = 2;
  auto token = [&]() {
    while (i < b.size() && std::isspace(static_cast<unsigned char>(b[i]))) ++i;
    const std::size_t from = i;
    while (i < b.size() && !std::isspace(static_cast<unsigned char>(b[i])) && i - from < 32) ++i;
    return std::string(b.substr(from, i - from));
  };
  std::uint64_t v[2] = {0, 0};
  for (int field = 0; field < 2; ++field) {
    const std::string t = token();
    if (t.empty() || t.size() > 9 || t.find_first_not_of("0123456789") != std::string::npos)
      throw corrupt(field == 0 ? "width" : "height");
    v[field] = std::stoull(t);
    if (v[field] == 0) throw corrupt(field == 0 ? "width 0" : "height 0");
  }
  const std::string t = token();
  char* end = nullptr;
  const double scale = t.empty() ? 0 : std::strtod(t.c_str(), &end);
  if (t.empty() || *end != '\0' || !std::isfinite(scale) || scale == 0) throw corrupt("scale");
  if (i >= b.size() || !std::isspace(static_cast<unsigned char>(b[i]))) throw corrupt("no data");
  h.width = v[0], h.height = v[1], h.little = scale < 0, h.data = i + 1;
  const int channels = b[1] == 'f' ? 1 : 3;
  if (channels != kind.channels)
    throw InputError(fmt::format("{} '{}' is a {}-channel ({}) PFM: {}", kind.noun, name, channels,
                                 channels == 1 ? "grey" : "colour", kind.what));
  h.channels = channels;
  return h;
}

// The floats of a checked PFM header into its channels (R, G, B or grey), row 0 the top.
Raster pfm_pixels(std::string_view b, const Pfm& h, const std::string& name,
                  const FloatImageKind& kind) {
  const int nc = h.channels;
  const std::uint64_t need = h.width * h.height * 4 * std::uint64_t(nc);
  if (b.size() - h.data < need)
    throw InputError(fmt::format("cannot read {} '{}': truncated PFM ({} of {} bytes)", kind.noun,
                                 name, b.size() - h.data, need));
  Raster r(int(h.width), int(h.height), nc);
  const auto* p = reinterpret_cast<const unsigned char*>(b.data() + h.data);
  for (int y = 0; y < r.height; ++y)
    for (int x = 0; x < r.width; ++x)
      for (int c = 0; c < nc; ++c, p += 4) {
        std::uint32_t u = 0;
        for (int k = 0; k < 4; ++k) u |= std::uint32_t(p[h.little ? k : 3 - k]) << (8 * k);
        float f;
        std::memcpy(&f, &u, 4);
        r.at(x, r.height - 1 - y, c) = f;
      }
  return r;
}

// Classic TIFF: the first image file directory's ImageWidth (256) and ImageLength (257).
Header tiff_header(std::string_view b, const std::string& name, const FloatImageKind& kind) {
  Header h;
  const bool little = b[0] == 'I';
  auto u = [&](std::size_t at, int n) -> std::uint64_t {
    if (at + std::size_t(n) > b.size())
      throw InputError(fmt::format("cannot read {} '{}': truncated TIFF header", kind.noun, name));
    std::uint64_t r = 0;
    for (int k = 0; k < n; ++k) {
      const std::uint64_t byte = static_cast<unsigned char>(b[at + std::size_t(k)]);
      r |= little ? byte << (8 * k) : byte << (8 * (n - 1 - k));
    }
    return r;
  };
  if (u(2, 2) != 42)
    throw InputError(fmt::format(
        "cannot read {} '{}': not a classic TIFF (BigTIFF is not supported)", kind.noun, name));
  const std::uint64_t ifd = u(4, 4), entries = u(ifd, 2);
  for (std::uint64_t e = 0; e < entries; ++e) {
    const std::size_t at = std::size_t(ifd + 2 + 12 * e);
    const std::uint64_t tag = u(at, 2), type = u(at + 2, 2);
    if (tag != 256 && tag != 257) continue;
    const std::uint64_t value = type == 3 ? u(at + 8, 2) : u(at + 8, 4);
    (tag == 256 ? h.width : h.height) = value;
  }
  if (h.width == 0 || h.height == 0)
    throw InputError(
        fmt::format("cannot read {} '{}': its TIFF header has no image size", kind.noun, name));
  return h;
}

// OpenCV reports a corrupt TIFF on stderr itself (a log warning and an std::cerr line from
// imdecode) before returning an empty image; bbn's own message says it in one line. Both are
// silenced while one file is decoded (the CLI decodes on one thread).
class QuietOpenCv {
 public:
  QuietOpenCv()
      : level_(cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT)),
        cerr_(std::cerr.rdbuf(sink_.rdbuf())) {}
  ~QuietOpenCv() {
    std::cerr.rdbuf(cerr_);
    cv::utils::logging::setLogLevel(level_);
  }
  QuietOpenCv(const QuietOpenCv&) = delete;
  QuietOpenCv& operator=(const QuietOpenCv&) = delete;

 private:
  std::ostringstream sink_;
  cv::utils::logging::LogLevel level_;
  std::streambuf* cerr_;
};

const char* depth_name(int depth) {
  switch (depth) {
    case CV_8U:
      return "8-bit unsigned";
    case CV_8S:
      return "8-bit signed";
    case CV_16U:
      return "16-bit unsigned";
    case CV_16S:
      return "16-bit signed";
    case CV_32S:
      return "32-bit integer";
    case CV_64F:
      return "64-bit float";
    case CV_16F:
      return "16-bit float";
    default:
      return "not 32-bit float";
  }
}

}  // namespace

Raster decode_float_image(std::string_view bytes, const std::string& name,
                          const FloatImageKind& kind, const ImageLimits& limits) {
  const char* noun = kind.noun;
  const char* kWhat = kind.what;
  if (bytes.empty()) throw InputError(fmt::format("{} '{}' is empty (0 bytes)", noun, name));
  if (bytes.size() > std::size_t(INT_MAX))
    throw InputError(fmt::format("{} '{}' is larger than 2 GB", noun, name));
  const bool pfm = bytes.size() >= 3 && bytes[0] == 'P' && (bytes[1] == 'F' || bytes[1] == 'f') &&
                   std::isspace(static_cast<unsigned char>(bytes[2]));
  const bool tiff = bytes.size() >= 8 && (bytes.substr(0, 4) == std::string_view("II*\0", 4) ||
                                          bytes.substr(0, 4) == std::string_view("MM\0*", 4));
  if (!pfm && !tiff)
    throw InputError(
        fmt::format("cannot read {} '{}': not a PFM or TIFF file ({})", noun, name, kWhat));
  Pfm p;
  Header h;
  if (pfm) {
    p = pfm_header(bytes, name, kind);
    h.width = p.width, h.height = p.height;
  } else {
    h = tiff_header(bytes, name, kind);
  }
  if (h.width * h.height > limits.max_pixels)
    throw InputError(
        fmt::format("{} '{}' is {}×{} = {:.1f} megapixels, over the limit of {:.1f} (--max-pixels; "
                    "a field is not downscaled)",
                    noun, name, h.width, h.height, double(h.width * h.height) / 1e6,
                    double(limits.max_pixels) / 1e6));
  Raster r;
  if (pfm) {
    r = pfm_pixels(bytes, p, name, kind);
  } else {
    cv::Mat m;
    try {
      const QuietOpenCv quiet;
      const cv::Mat buf(1, int(bytes.size()), CV_8U, const_cast<char*>(bytes.data()));
      m = cv::imdecode(buf, cv::IMREAD_UNCHANGED);
    } catch (const cv::Exception&) {
      m.release();
    }
    if (m.empty() || m.dims != 2)
      throw InputError(fmt::format("cannot read {} '{}': truncated or corrupt TIFF", noun, name));
    if (std::uint64_t(m.cols) != h.width || std::uint64_t(m.rows) != h.height)
      throw InputError(
          fmt::format("cannot read {} '{}': its header and data disagree", noun, name));
    if (m.depth() != CV_32F)
      throw InputError(fmt::format("{} '{}' is {}: {}", noun, name, depth_name(m.depth()), kWhat));
    if (m.channels() != kind.channels)
      throw InputError(
          fmt::format("{} '{}' has {} channel(s): {}", noun, name, m.channels(), kWhat));
    r = Raster(m.cols, m.rows, kind.channels);
    for (int y = 0; y < m.rows; ++y) {
      const float* row = m.ptr<float>(y);
      for (int x = 0; x < m.cols; ++x)
        for (int c = 0; c < kind.channels; ++c)  // BGR: R is the last
          r.at(x, y, c) = row[x * kind.channels + (kind.channels - 1 - c)];
    }
  }
  return r;
}
}  // namespace bbn::io
