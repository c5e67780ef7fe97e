// Tensor-field files: write → read gives the same floats (PFM and TIFF); a hand-made PFM fixes
// the orientation and channel order; every bad file is refused with its own message.
#include "bbn/io/tensor_field.hpp"
#include "bbn/io/sigma_v_map_file.hpp"

#include <gtest/gtest.h>

#include <algorithm>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>

#include "bbn/core/error.hpp"
#include "bbn/domain/planar_domain.hpp"
#include "bbn/io/output.hpp"
#include "support/helpers.hpp"

namespace bbn {

namespace {

// A 3-channel raster of awkward floats: negative, tiny, large, non-dyadic.
Raster awkward(int w, int h) {
  Raster r(w, h, 3);
  for (int c = 0; c < 3; ++c)
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        r.at(x, y, c) = float((c + 1) * 0.1f * (x + 1) - 0.37f * y + 1e-7f * (x * y + c) +
                              (x == 0 && y == 0 ? 12345.678f : 0.f));
  return r;
}

std::string f32(float v, bool little) {
  std::uint32_t u;
  std::memcpy(&u, &v, 4);
  std::string s(4, '\0');
  for (int k = 0; k < 4; ++k) s[little ? k : 3 - k] = char((u >> (8 * k)) & 0xff);
  return s;
}

// A classic little-endian, uncompressed, single-strip TIFF (written here, not by the code under
// test): `samples` per pixel of `bits` bits, sample format 1 (unsigned) or 3 (float).
std::string tiff_bytes(int w, int h, int samples, int bits, int format, const std::string& pixels) {
  auto u16 = [](int v) { return std::string{char(v & 0xff), char((v >> 8) & 0xff)}; };
  auto u32 = [](std::uint32_t v) {
    return std::string{char(v & 0xff), char((v >> 8) & 0xff), char((v >> 16) & 0xff),
                       char((v >> 24) & 0xff)};
  };
  struct Tag {
    int tag, type;
    std::uint32_t value;
  };
  const int n = 10;
  const std::uint32_t ifd = 8, data = ifd + 2 + 12 * n + 4;
  const std::vector<Tag> tags = {{256, 4, std::uint32_t(w)},
                                 {257, 4, std::uint32_t(h)},
                                 {258, 3, std::uint32_t(bits)},  // one value: all samples alike
                                 {259, 3, 1},                    // no compression
                                 {262, 3, samples == 1 ? 1u : 2u},
                                 {273, 4, data},
                                 {277, 3, std::uint32_t(samples)},
                                 {278, 4, std::uint32_t(h)},
                                 {279, 4, std::uint32_t(pixels.size())},
                                 {339, 3, std::uint32_t(format)}};
  std::string b = "II" + u16(42) + u32(ifd) + u16(n);
  for (const Tag& t : tags) {
    b += u16(t.tag) + u16(t.type) + u32(1);
    b += t.type == 3 ? u16(int(t.value)) + u16(0) : u32(t.value);
  }
  b += u32(0);
  // BitsPerSample with several samples needs one value per sample: count = samples, inline when
  // they fit (2 × 16 bits), else at an offset. Keep it simple: patch the count to `samples` and
  // point at a table after the pixels when samples > 2.
  if (samples > 1) {
    const std::size_t entry = ifd + 2 + 12 * 2;  // tag 258
    const std::uint32_t table = data + std::uint32_t(pixels.size());
    b.replace(entry + 4, 4, u32(std::uint32_t(samples)));
    b.replace(entry + 8, 4, u32(table));
    std::string t;
    for (int s = 0; s < samples; ++s) t += u16(bits);
    return b + pixels + t;
  }
  return b + pixels;
}

// J̇ = I at every pixel: (a, b, c) = (1, 0, 1).
Raster identity_field(int w, int h) {
  Raster r(w, h, 3, 1.f);
  std::fill(r.plane(1), r.plane(1) + r.pixels(), 0.f);
  return r;
}

std::string error_of_decode(const std::string& bytes) {
  return test::error_of([&] { io::decode_tensor_field(bytes, "t.pfm"); });
}

}  // namespace

TEST(TensorField, WriteThenReadGivesTheSameFloats) {
  const std::string dir = test::temp_dir("tensor-field");
  const Raster r = awkward(7, 5);
  for (const char* name : {"f.pfm", "f.tif", "f.TIFF"}) {
    const std::string path = dir + "/" + name;
    io::write_tensor_field(path, r);
    const Raster back = io::read_tensor_field(path);
    ASSERT_EQ(back.width, 7) << name;
    ASSERT_EQ(back.height, 5) << name;
    ASSERT_EQ(back.channels, 3) << name;
    for (std::size_t i = 0; i < r.data.size(); ++i) ASSERT_EQ(back.data[i], r.data[i]) << name << i;
  }
  EXPECT_NE(test::error_of([&] { io::write_tensor_field(dir + "/f.png", r); }).find(".pfm"),
            std::string::npos);
}

TEST(TensorField, PfmRowsGoBottomUpAndChannelsAreABC) {
  // 2×2, big endian (scale +1): the file's first row is the image's bottom row (y = 1).
  std::string b = "PF\n2 2\n1.0\n";
  const float rows[2][2][3] = {{{1, 2, 3}, {4, 5, 6}}, {{7, 8, 9}, {10, 11, 12}}};
  for (const auto& row : rows)
    for (const auto& px : row)
      for (float v : px) b += f32(v, false);
  const Raster r = io::decode_tensor_field(b, "t.pfm");
  EXPECT_EQ(r.at(0, 1, 0), 1.f);  // first in the file: bottom-left, a
  EXPECT_EQ(r.at(0, 1, 1), 2.f);  // b
  EXPECT_EQ(r.at(0, 1, 2), 3.f);  // c
  EXPECT_EQ(r.at(1, 1, 0), 4.f);
  EXPECT_EQ(r.at(0, 0, 0), 7.f);  // the file's second row is the top
  EXPECT_EQ(r.at(1, 0, 2), 12.f);
  // The writer: little endian, scale −1, the same layout.
  const std::string w = io::encode_tensor_field(r, io::Format::Pfm);
  std::string expect = "PF\n2 2\n-1\n";
  for (const auto& row : rows)
    for (const auto& px : row)
      for (float v : px) expect += f32(v, true);
  EXPECT_EQ(w, expect);
}

TEST(TensorField, HandMadeTiffsAreReadOrRefused) {
  // 2×1 RGB float: read as (a, b, c) = (R, G, B).
  std::string px;
  for (float v : {1.f, 2.f, 3.f, 4.f, 5.f, 6.f}) px += f32(v, true);
  const Raster r = io::decode_tensor_field(tiff_bytes(2, 1, 3, 32, 3, px), "t.tif");
  ASSERT_EQ(r.width, 2);
  EXPECT_EQ(r.at(0, 0, 0), 1.f);
  EXPECT_EQ(r.at(0, 0, 2), 3.f);
  EXPECT_EQ(r.at(1, 0, 1), 5.f);
  // 8-bit RGB: not float.
  const std::string u8 = test::error_of(
      [] { io::decode_tensor_field(tiff_bytes(2, 1, 3, 8, 1, std::string(6, '\x10')), "u.tif"); });
  EXPECT_NE(u8.find("8-bit"), std::string::npos) << u8;
  // 1-channel float: the wrong channel count.
  const std::string one = test::error_of([] {
    io::decode_tensor_field(tiff_bytes(2, 1, 1, 32, 3, f32(1, true) + f32(2, true)), "g.tif");
  });
  EXPECT_NE(one.find("1 channel"), std::string::npos) << one;
  // The same 1-channel float TIFF is a σv map (the reader both share, io/float_image.hpp): the
  // multipliers 1 and 2, k = 1/m².
  const SigmaVMap map =
      io::decode_sigma_v_map(tiff_bytes(2, 1, 1, 32, 3, f32(1, true) + f32(2, true)), "m.tif");
  EXPECT_EQ(map.weights().at(0, 0), 1.f);
  EXPECT_EQ(map.weights().at(1, 0), 0.25f);
}

TEST(TensorField, BadFilesAreRefusedWithTheirOwnMessage) {
  const std::string ok = io::encode_tensor_field(awkward(3, 2), io::Format::Pfm);
  EXPECT_EQ(error_of_decode(ok), "no error");
  EXPECT_NE(error_of_decode("").find("empty"), std::string::npos);
  EXPECT_NE(error_of_decode("hello world").find("not a PFM or TIFF"), std::string::npos);
  EXPECT_NE(error_of_decode(test::read_file(test::source_path("data/camera.png")))
                .find("not a PFM or TIFF"),
            std::string::npos);
  EXPECT_NE(error_of_decode(ok.substr(0, ok.size() - 5)).find("truncated PFM"), std::string::npos);
  EXPECT_NE(error_of_decode("PF\n3 x\n-1\n").find("corrupt PFM header"), std::string::npos);
  EXPECT_NE(error_of_decode("PF\n3 2\n0\n" + std::string(72, '\0')).find("scale"),
            std::string::npos);
  // A grey PFM: 1 channel.
  EXPECT_NE(error_of_decode("Pf\n1 1\n-1\n" + f32(1, true)).find("1-channel"), std::string::npos);
  // NaN and infinity, naming the pixel and the channel.
  Raster bad = awkward(3, 2);
  bad.at(2, 1, 1) = std::numeric_limits<float>::quiet_NaN();
  const std::string nan = error_of_decode(io::encode_tensor_field(bad, io::Format::Pfm));
  EXPECT_NE(nan.find("pixel (2, 1) has a NaN value in b"), std::string::npos) << nan;
  bad.at(2, 1, 1) = 0, bad.at(0, 0, 2) = std::numeric_limits<float>::infinity();
  const std::string inf = error_of_decode(io::encode_tensor_field(bad, io::Format::Tiff));
  EXPECT_NE(inf.find("pixel (0, 0) has an infinite value in c"), std::string::npos) << inf;
  // Over the pixel limit: refused from the header, before the data is looked at.
  EXPECT_NE(test::error_of([] {
              io::decode_tensor_field("PF\n100000 100000\n-1\n", "big.pfm", {.max_pixels = 1000});
            }).find("over the limit"),
            std::string::npos);
  // A missing file.
  EXPECT_NE(test::error_of([] {
              io::read_tensor_field("/nonexistent/field.pfm");
            }).find("/nonexistent/field.pfm"),
            std::string::npos);
}

TEST(TensorField, LoadChecksSpdAndTheDomainsGrid) {
  const std::string dir = test::temp_dir("tensor-field-load");
  const PlanarDomain d = PlanarDomain::from_raster(Raster(4, 3, 1, 0.5f), false);
  Raster abc(4, 3, 3);
  for (int y = 0; y < 3; ++y)
    for (int x = 0; x < 4; ++x) abc.at(x, y, 0) = 2, abc.at(x, y, 1) = 0.5, abc.at(x, y, 2) = 1;
  io::write_tensor_field(dir + "/good.pfm", abc);
  const AnisotropyField f = io::load_anisotropy_field(dir + "/good.pfm", d);
  EXPECT_EQ(f.grid_width(), 4);
  EXPECT_EQ(f.grid_height(), 3);
  EXPECT_FALSE(f.identity());
  // M = J̇² at a pixel: [[2, .5], [.5, 1]]² = [[4.25, 1.5], [1.5, 1.25]].
  EXPECT_NEAR(f.metric_raster().at(1, 1, 0), 4.25, 1e-6);
  EXPECT_NEAR(f.metric_raster().at(1, 1, 1), 1.5, 1e-6);
  EXPECT_NEAR(f.metric_raster().at(1, 1, 2), 1.25, 1e-6);
  // One pixel fits every domain (a constant field).
  io::write_tensor_field(dir + "/one.tif", identity_field(1, 1));
  EXPECT_EQ(test::error_of([&] { io::load_anisotropy_field(dir + "/one.tif", d); }), "no error");
  // Not SPD at pixel (3, 2): ac − b² = 1 − 4 < 0; the message names the file and the pixel.
  abc.at(3, 2, 1) = 2;
  io::write_tensor_field(dir + "/spd.pfm", abc);
  const std::string spd = test::error_of([&] { io::load_anisotropy_field(dir + "/spd.pfm", d); });
  EXPECT_NE(spd.find("spd.pfm"), std::string::npos) << spd;
  EXPECT_NE(spd.find("(3, 2)"), std::string::npos) << spd;
  EXPECT_NE(spd.find("positive definite"), std::string::npos) << spd;
  // The wrong size for the domain's 4×3 grid.
  io::write_tensor_field(dir + "/size.pfm", identity_field(3, 4));
  const std::string size = test::error_of([&] { io::load_anisotropy_field(dir + "/size.pfm", d); });
  EXPECT_NE(size.find("size.pfm"), std::string::npos) << size;
  EXPECT_NE(size.find("3x4"), std::string::npos) << size;
}

}  // namespace bbn
