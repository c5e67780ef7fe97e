#include "bbn/io/image.hpp"

#include <fmt/format.h>

#include <cctype>
#include <climits>
#include <cstring>
#include <opencv2/imgproc.hpp>

#include "bbn/core/error.hpp"
#include "bbn/io/file.hpp"
#include "bbn/io/output.hpp"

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

namespace {

// The format the first bytes name (stb tries every decoder in turn and reports the last one's
// complaint, so a truncated JPEG would say "Not a PNG"; the magic number tells what was meant).
const char* sniff_format(std::string_view b) {
  auto starts = [&](std::string_view m) { return b.substr(0, m.size()) == m; };
  if (starts("\x89PNG\r\n\x1a\n")) return "PNG";
  // stb skips 0xff fill bytes before a JPEG's SOI marker, so a JPEG is what they lead to.
  const std::size_t fill = std::min(b.find_first_not_of('\xff'), b.size());
  if (fill >= 1 && b.substr(fill, 1) == "\xd8") return "JPEG";
  if (starts("GIF87a") || starts("GIF89a")) return "GIF";
  if (starts("BM")) return "BMP";
  if (starts("P5") || starts("P6")) return "PGM/PPM";
  if (starts("P1") || starts("P2") || starts("P3") || starts("P4")) return "plain PNM";
  if (starts("8BPS")) return "PSD";
  if (starts("#?RADIANCE") || starts("#?RGBE")) return "HDR";
  return nullptr;  // TGA has no magic number
}

// The most pixels decoded even with downscale: stb refuses a PNG of over 2³⁰ samples (358 million
// RGB pixels), and the float raster of 2²⁸ RGB pixels is already 3.2 GB.
constexpr std::uint64_t kDecodeCeiling = std::uint64_t(1) << 28;

// 8-bit luma exactly as stb computes it, so that an opaque image gives the same grey either way.
unsigned char luma8(int r, int g, int b) {
  return static_cast<unsigned char>(((r * 77) + (g * 150) + (29 * b)) >> 8);
}

// stb's JPEG decoder indexes past its tables when a DHT segment declares more than 256 codes
// (found by fuzz_image: UBSan, stb_image.h build_huffman). The markers are walked here first and
// such a file refused as corrupt, as libjpeg does.
void check_jpeg_huffman_tables(std::string_view b, const std::string& name) {
  // Bytes past the end read as 0, as stb reads them.
  auto u8 = [&](std::size_t i) { return i < b.size() ? static_cast<unsigned char>(b[i]) : 0u; };
  std::size_t i = std::min(b.find_first_not_of('\xff'), b.size()) + 1;  // after fill bytes and SOI
  while (i + 4 <= b.size()) {
    if (u8(i) != 0xff) {  // entropy-coded data after SOS: skip to the next real marker
      ++i;
      continue;
    }
    const unsigned m = u8(i + 1);
    if (m == 0xff || m == 0x00 || m == 0x01 || (m >= 0xd0 && m <= 0xd7)) {
      i += m == 0xff ? 1 : 2;
      continue;
    }
    if (m == 0xd9) return;  // EOI
    const std::size_t len = std::size_t(u8(i + 2)) << 8 | u8(i + 3);
    if (len < 2) return;  // stb rejects it itself
    const std::size_t end = std::min(b.size(), i + 2 + len);
    if (m == 0xc4)  // DHT: tables of (class/id, 16 counts, values)
      for (std::size_t t = i + 4; t < end;) {
        std::size_t codes = 0;
        for (std::size_t k = 0; k < 16; ++k) codes += u8(t + 1 + k);
        if (codes > 256)
          throw InputError(fmt::format(
              "cannot read image '{}': corrupt JPEG (a Huffman table of {} codes; at most 256)",
              name, codes));
        t += 17 + codes;
      }
    i += 2 + len;
  }
}

// A binary PGM/PPM's header: size, maxval and where the samples start.
struct PnmHeader {
  std::uint64_t width = 0, height = 0, maxval = 0;
  std::size_t data = 0;  // offset of the first sample byte
};

// stb parses a PGM/PPM header's numbers into an int without an overflow check (found by
// fuzz_image: UBSan, stb_image.h stbi__pnm_getinteger): the three numbers are read here first.
PnmHeader check_pnm_header(std::string_view b, const std::string& name) {
  std::size_t i = 2;
  std::uint64_t value[3] = {0, 0, 0};
  for (int field = 0; field < 3; ++field) {
    for (;;) {  // white space and comments
      while (i < b.size() && std::isspace(static_cast<unsigned char>(b[i]))) ++i;
      if (i < b.size() && b[i] == '#') {
        while (i < b.size() && b[i] != '\n' && b[i] != '\r') ++i;
        continue;
      }
      break;
    }
    std::size_t digits = 0;
    while (i < b.size() && std::isdigit(static_cast<unsigned char>(b[i])))
      value[field] = value[field] * 10 + std::uint64_t(b[i] - '0'), ++i, ++digits;
    if (digits > 9)
      throw InputError(fmt::format(
          "cannot read image '{}': corrupt PGM/PPM header (a number of {} digits)", name, digits));
    if (digits == 0) return {};  // stb rejects it itself
  }
  // stb ignores a short read of the pixels and returns uninitialised memory (found by fuzz_image):
  // the data after the header's single white-space byte must be all there.
  const std::uint64_t channels = b[1] == '6' ? 3 : 1, depth = value[2] > 255 ? 2 : 1;
  const std::uint64_t need = value[0] * value[1] * channels * depth;
  const std::uint64_t have = b.size() > i + 1 ? b.size() - i - 1 : 0;
  if (have < need)
    throw InputError(fmt::format("cannot read image '{}': truncated PGM/PPM ({} of {} pixel bytes)",
                                 name, have, need));
  if (value[2] == 0 || value[2] > 65535)
    throw InputError(fmt::format("cannot read image '{}': PGM/PPM maxval {} is not in 1..65535",
                                 name, value[2]));
  return {value[0], value[1], value[2], i + 1};
}

// A PGM/PPM whose maxval is not 255, decoded here: stb reads 16-bit samples in the machine's byte
// order instead of the format's big-endian one (Debian 12's stb: a level of 0x8000 came out as 0)
// and does not scale 8-bit samples by their maxval. Each sample is s / maxval (values above maxval
// count as maxval); grey from colour with luma8's weights.
Raster decode_pnm(std::string_view b, const PnmHeader& hd, ImageChannels channels) {
  const int n = b[1] == '6' ? 3 : 1, depth = hd.maxval > 255 ? 2 : 1;
  const int want = channels == ImageChannels::Grey ? 1 : 3;
  Raster r(int(hd.width), int(hd.height), want);
  const auto* p = reinterpret_cast<const unsigned char*>(b.data()) + hd.data;
  const float scale = 1.f / float(hd.maxval);
  auto sample = [&](std::size_t k) {
    const std::uint64_t v = depth == 2 ? std::uint64_t(p[2 * k]) << 8 | p[2 * k + 1] : p[k];
    return float(std::min(v, hd.maxval)) * scale;
  };
  for (std::size_t i = 0; i < r.pixels(); ++i) {
    float c[3];
    for (int k = 0; k < 3; ++k) c[k] = sample(i * std::size_t(n) + std::size_t(n == 3 ? k : 0));
    if (want == 1)
      r.plane(0)[i] = n == 3 ? (77.f * c[0] + 150.f * c[1] + 29.f * c[2]) / 256.f : c[0];
    else
      for (int k = 0; k < 3; ++k) r.plane(k)[i] = c[k];
  }
  return r;
}

// stb passes a zero-length IDAT chunk's null buffer to memcpy (undefined behaviour, found by
// fuzz_image). Such chunks carry nothing: a copy of the file without them is decoded instead.
std::string without_empty_idat(std::string_view b) {
  auto be32 = [&](std::size_t at) {
    std::uint64_t v = 0;
    for (std::size_t k = 0; k < 4; ++k) v = v << 8 | static_cast<unsigned char>(b[at + k]);
    return v;
  };
  std::string out(b.substr(0, 8));
  bool removed = false;
  std::size_t i = 8;
  while (i + 8 <= b.size()) {  // a chunk's length and type (its CRC may be cut off)
    const std::uint64_t len = be32(i);
    if (len == 0 && b.substr(i + 4, 4) == "IDAT") {
      removed = true;
      i = std::min(b.size(), i + 12);
      continue;
    }
    if (i + 12 > b.size() || len > b.size() - i - 12) break;  // truncated: left to stb as it is
    out.append(b.substr(i, 12 + std::size_t(len)));
    i += 12 + std::size_t(len);
  }
  if (!removed) return {};
  out.append(b.substr(i));
  return out;
}

Raster downscale_to(const Raster& src, std::uint64_t max_pixels) {
  const double s = std::sqrt(double(max_pixels) / double(src.pixels()));
  int h = std::max(2, int(std::floor(src.height * s)));
  int w = std::max(2, int(std::floor(src.width * s)));
  w = int(std::max<std::uint64_t>(2, std::min<std::uint64_t>(w, max_pixels / std::uint64_t(h))));
  h = int(std::max<std::uint64_t>(2, std::min<std::uint64_t>(h, max_pixels / std::uint64_t(w))));
  Raster out(w, h, src.channels);
  for (int c = 0; c < src.channels; ++c) {
    const cv::Mat in(src.height, src.width, CV_32F, const_cast<float*>(src.plane(c)));
    cv::Mat o(h, w, CV_32F, out.plane(c));
    cv::resize(in, o, o.size(), 0, 0, cv::INTER_AREA);  // area average: no aliasing
  }
  for (float& v : out.data)
    v = std::clamp(v, 0.f, 1.f);  // the averages' rounding (found by fuzz_image)
  return out;
}

}  // namespace

Raster decode_image(std::string_view bytes, const std::string& name, ImageChannels channels,
                    const ImageLimits& limits) {
  if (bytes.empty()) throw InputError(fmt::format("image '{}' is empty (0 bytes)", name));
  if (bytes.size() > std::size_t(INT_MAX))
    throw InputError(fmt::format("image '{}' is larger than 2 GB", name));
  const char* format = sniff_format(bytes);
  std::string repaired;
  if (format && std::strcmp(format, "PNG") == 0 && !(repaired = without_empty_idat(bytes)).empty())
    bytes = repaired;
  const auto* data = reinterpret_cast<const stbi_uc*>(bytes.data());
  const int len = int(bytes.size());
  int w = 0, h = 0, comp = 0;
  if (format && std::strcmp(format, "JPEG") == 0) check_jpeg_huffman_tables(bytes, name);
  PnmHeader pnm;
  if (format && std::strcmp(format, "PGM/PPM") == 0) pnm = check_pnm_header(bytes, name);
  if (format && std::strcmp(format, "plain PNM") == 0)
    throw InputError(
        fmt::format("cannot read image '{}': ASCII (P1-P3) and bitmap (P4) PNM files "
                    "are not supported; convert it to binary PGM/PPM (P5/P6) or PNG",
                    name));
  if (!stbi_info_from_memory(data, len, &w, &h, &comp)) {
    if (!format)
      throw InputError(fmt::format(
          "cannot read image '{}': not a format bbn reads (PNG, JPEG, BMP, GIF, TGA, PGM/PPM, "
          "HDR, PSD)",
          name));
    // stb refuses a PNG over 2³⁰ samples as "corrupt"; its IHDR says how large it claims to be.
    std::uint64_t pw = 0, ph = 0;
    if (std::strcmp(format, "PNG") == 0 && bytes.size() >= 24 && bytes.substr(12, 4) == "IHDR") {
      auto be32 = [&](std::size_t at) {
        std::uint64_t v = 0;
        for (std::size_t k = 0; k < 4; ++k) v = v << 8 | static_cast<unsigned char>(bytes[at + k]);
        return v;
      };
      pw = be32(16), ph = be32(20);
    }
    if (pw * ph > limits.max_pixels || pw * ph > kDecodeCeiling)
      throw InputError(fmt::format(
          "image '{}' is {}×{} = {:.0f} megapixels: too large to decode (at most {:.0f} "
          "megapixels, even with --downscale)",
          name, pw, ph, double(pw * ph) / 1e6, double(kDecodeCeiling) / 1e6));
    throw InputError(fmt::format("cannot read image '{}': truncated or corrupt {} ({})", name,
                                 format, stbi_failure_reason()));
  }
  if (w < 2 || h < 2)
    throw InputError(
        fmt::format("image '{}' is {}×{} pixels: at least 2×2 are needed", name, w, h));
  const std::uint64_t pixels = std::uint64_t(w) * std::uint64_t(h);
  if (pixels > limits.max_pixels && (!limits.downscale || pixels > kDecodeCeiling))
    throw InputError(
        limits.downscale
            ? fmt::format("image '{}' is {}×{} = {:.0f} megapixels: too large to decode (at most "
                          "{:.0f} megapixels, even with --downscale)",
                          name, w, h, double(pixels) / 1e6, double(kDecodeCeiling) / 1e6)
            : fmt::format("image '{}' is {}×{} = {:.1f} megapixels, over the limit of {:.1f}: "
                          "pass --downscale to fit it into the limit, or raise --max-pixels",
                          name, w, h, double(pixels) / 1e6, double(limits.max_pixels) / 1e6));
  if (pnm.maxval != 0 && pnm.maxval != 255) {
    const Raster r = decode_pnm(bytes, pnm, channels);
    return pixels > limits.max_pixels ? downscale_to(r, limits.max_pixels) : r;
  }
  const int want = channels == ImageChannels::Grey ? 1 : 3;
  // Decoded in the file's own channels and converted here: stb's 16-bit PNM path overflows its
  // buffer when asked for other channels (found by fuzz_image), and the conversion is two lines.
  int w2 = 0, h2 = 0, n = 0;
  stbi_uc* px = stbi_load_from_memory(data, len, &w2, &h2, &n, 0);
  if (!px)
    throw InputError(fmt::format("cannot read image '{}': truncated or corrupt {} ({})", name,
                                 format ? format : "image", stbi_failure_reason()));
  if (w2 != w || h2 != h || n < 1 || n > 4) {
    stbi_image_free(px);
    throw InputError(fmt::format("cannot read image '{}': its header and data disagree", name));
  }
  Raster r(w, h, want);
  const std::size_t count = r.pixels();
  for (std::size_t i = 0; i < count; ++i) {
    const stbi_uc* p = px + i * std::size_t(n);
    int c[3] = {p[0], p[0], p[0]};
    if (n >= 3) c[1] = p[1], c[2] = p[2];
    const int a = n == 2 ? p[1] : n == 4 ? p[3] : 255;
    if (a < 255)  // composite onto white paper
      for (int k = 0; k < 3; ++k) c[k] = (c[k] * a + 255 * (255 - a) + 127) / 255;
    if (want == 1)
      r.plane(0)[i] = (n >= 3 ? luma8(c[0], c[1], c[2]) : c[0]) / 255.f;
    else
      for (int k = 0; k < 3; ++k) r.plane(k)[i] = float(c[k]) / 255.f;
  }
  stbi_image_free(px);
  if (pixels > limits.max_pixels) return downscale_to(r, limits.max_pixels);
  return r;
}

Raster load_image(const std::string& path, ImageChannels channels, const ImageLimits& limits) {
  return decode_image(read_input(path, "image", std::uint64_t(INT_MAX)), input_name(path), channels,
                      limits);
}

namespace {
unsigned char to_byte(float v) {
  return static_cast<unsigned char>(std::lround(std::clamp(v, 0.f, 1.f) * 255.f));
}
}  // namespace

Raster grey_from_rgb(const Raster& image) {
  if (image.channels != 3) return image;
  Raster grey(image.width, image.height, 1);
  const float *r = image.plane(0), *g = image.plane(1), *b = image.plane(2);
  for (std::size_t i = 0; i < grey.pixels(); ++i)
    grey.plane(0)[i] = luma8(to_byte(r[i]), to_byte(g[i]), to_byte(b[i])) / 255.f;
  return grey;
}

namespace {
std::vector<unsigned char> to_bytes(const Raster& image) {
  if (image.channels != 1 && image.channels != 3)
    throw Error(fmt::format("write_png: 1 or 3 channels expected, got {}", image.channels));
  std::vector<unsigned char> bytes(image.pixels() * image.channels);
  for (int c = 0; c < image.channels; ++c)
    for (std::size_t i = 0; i < image.pixels(); ++i)
      bytes[i * image.channels + c] = to_byte(image.plane(c)[i]);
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
  write_output(path, Format::Png, encode_png(image));
}

}  // namespace bbn::io
