// Tensor-field files (io/tensor_field.hpp): PFM or 32-bit float TIFF, decoded and encoded by
// OpenCV's imgcodecs (TIFF) or here (PFM), after the header's size has been checked.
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
#include "bbn/io/output.hpp"

namespace bbn::io {

namespace {

constexpr const char* kWhat =
    "a tensor field must be a 3-channel 32-bit float PFM or TIFF (R, G, B = J̇'s a, b, c)";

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
};

Pfm pfm_header(std::string_view b, const std::string& name) {
  auto corrupt = [&](const char* why) {
    return InputError(
        fmt::format("cannot read tensor field '{}': corrupt PFM header ({})", name, why));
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
  if (b[1] == 'f')
    throw InputError(fmt::format("tensor field '{}' is a 1-channel (grey) PFM: {}", name, kWhat));
  return h;
}

// The floats of a checked PFM header into (a, b, c) = (R, G, B), row 0 the top.
Raster pfm_pixels(std::string_view b, const Pfm& h, const std::string& name) {
  const std::uint64_t need = h.width * h.height * 12;
  if (b.size() - h.data < need)
    throw InputError(fmt::format("cannot read tensor field '{}': truncated PFM ({} of {} bytes)",
                                 name, b.size() - h.data, need));
  Raster r(int(h.width), int(h.height), 3);
  const auto* p = reinterpret_cast<const unsigned char*>(b.data() + h.data);
  for (int y = 0; y < r.height; ++y)
    for (int x = 0; x < r.width; ++x)
      for (int c = 0; c < 3; ++c, p += 4) {
        std::uint32_t u = 0;
        for (int k = 0; k < 4; ++k) u |= std::uint32_t(p[h.little ? k : 3 - k]) << (8 * k);
        float f;
        std::memcpy(&f, &u, 4);
        r.at(x, r.height - 1 - y, c) = f;
      }
  return r;
}

// Classic TIFF: the first image file directory's ImageWidth (256) and ImageLength (257).
Header tiff_header(std::string_view b, const std::string& name) {
  Header h;
  const bool little = b[0] == 'I';
  auto u = [&](std::size_t at, int n) -> std::uint64_t {
    if (at + std::size_t(n) > b.size())
      throw InputError(fmt::format("cannot read tensor field '{}': truncated TIFF header", name));
    std::uint64_t r = 0;
    for (int k = 0; k < n; ++k) {
      const std::uint64_t byte = static_cast<unsigned char>(b[at + std::size_t(k)]);
      r |= little ? byte << (8 * k) : byte << (8 * (n - 1 - k));
    }
    return r;
  };
  if (u(2, 2) != 42)
    throw InputError(fmt::format(
        "cannot read tensor field '{}': not a classic TIFF (BigTIFF is not supported)", name));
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
        fmt::format("cannot read tensor field '{}': its TIFF header has no image size", name));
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

Raster decode_tensor_field(std::string_view bytes, const std::string& name,
                           const ImageLimits& limits) {
  if (bytes.empty()) throw InputError(fmt::format("tensor field '{}' is empty (0 bytes)", name));
  if (bytes.size() > std::size_t(INT_MAX))
    throw InputError(fmt::format("tensor field '{}' is larger than 2 GB", name));
  const bool pfm = bytes.size() >= 3 && bytes[0] == 'P' && (bytes[1] == 'F' || bytes[1] == 'f') &&
                   std::isspace(static_cast<unsigned char>(bytes[2]));
  const bool tiff = bytes.size() >= 8 && (bytes.substr(0, 4) == std::string_view("II*\0", 4) ||
                                          bytes.substr(0, 4) == std::string_view("MM\0*", 4));
  if (!pfm && !tiff)
    throw InputError(
        fmt::format("cannot read tensor field '{}': not a PFM or TIFF file ({})", name, kWhat));
  Pfm p;
  Header h;
  if (pfm) {
    p = pfm_header(bytes, name);
    h.width = p.width, h.height = p.height;
  } else {
    h = tiff_header(bytes, name);
  }
  if (h.width * h.height > limits.max_pixels)
    throw InputError(fmt::format(
        "tensor field '{}' is {}×{} = {:.1f} megapixels, over the limit of {:.1f} (--max-pixels; "
        "a field is not downscaled)",
        name, h.width, h.height, double(h.width * h.height) / 1e6,
        double(limits.max_pixels) / 1e6));
  Raster r;
  if (pfm) {
    r = pfm_pixels(bytes, p, name);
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
      throw InputError(
          fmt::format("cannot read tensor field '{}': truncated or corrupt TIFF", name));
    if (std::uint64_t(m.cols) != h.width || std::uint64_t(m.rows) != h.height)
      throw InputError(
          fmt::format("cannot read tensor field '{}': its header and data disagree", name));
    if (m.depth() != CV_32F)
      throw InputError(
          fmt::format("tensor field '{}' is {}: {}", name, depth_name(m.depth()), kWhat));
    if (m.channels() != 3)
      throw InputError(
          fmt::format("tensor field '{}' has {} channel(s): {}", name, m.channels(), kWhat));
    r = Raster(m.cols, m.rows, 3);
    for (int y = 0; y < m.rows; ++y) {
      const auto* row = m.ptr<cv::Vec3f>(y);
      for (int x = 0; x < m.cols; ++x)
        for (int c = 0; c < 3; ++c) r.at(x, y, c) = row[x][2 - c];  // BGR: R (a) is the last
    }
  }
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
