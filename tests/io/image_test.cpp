// Image decoding: transparency, formats named by their magic numbers, and the pixel limit checked
// before any pixel memory is allocated.
#include "bbn/io/image.hpp"

#include <gtest/gtest.h>
#include <sys/resource.h>

#include <chrono>

#include "bbn/core/error.hpp"
#include "support/helpers.hpp"
#include "support/images.hpp"

namespace bbn {

namespace {
std::string decode_error(const std::string& bytes, io::ImageLimits limits = {}) {
  try {
    io::decode_image(bytes, "t.img", io::ImageChannels::Grey, limits);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}
}  // namespace

TEST(Image, GreyFromRgbIsTheGreyOfTheColourFile) {
  // A colour photo decoded as RGB, then made grey, must be the grey the decoder gives the same
  // file (stb's 8-bit luma), pixel for pixel; a grey raster comes back as it is.
  const std::string png = test::read_file(test::source_path("data/coffee.png"));
  const Raster rgb = io::decode_image(png, "coffee.png", io::ImageChannels::Rgb);
  const Raster file = io::decode_image(png, "coffee.png", io::ImageChannels::Grey);
  const Raster grey = io::grey_from_rgb(rgb);
  ASSERT_EQ(grey.channels, 1);
  ASSERT_EQ(grey.width, file.width);
  ASSERT_EQ(grey.height, file.height);
  EXPECT_EQ(grey.data, file.data);
  EXPECT_EQ(io::grey_from_rgb(file).data, file.data);
}

TEST(Image, AlphaIsCompositedOntoWhite) {
  // 4×2 RGBA: black opaque, black transparent, red half-transparent, grey opaque (twice).
  const std::vector<unsigned char> rgba = {0,   0,   0,   255, 0,   0,   0,   0,   255, 0,  0,
                                           128, 100, 100, 100, 255, 0,   0,   0,   255, 0,  0,
                                           0,   0,   255, 0,   0,   128, 100, 100, 100, 255};
  const std::string png = test::png_bytes(4, 2, 4, rgba);
  const Raster rgb = io::decode_image(png, "a.png", io::ImageChannels::Rgb);
  ASSERT_EQ(rgb.channels, 3);
  EXPECT_FLOAT_EQ(rgb.at(0, 0, 0), 0.f);                              // opaque black stays black
  for (int c = 0; c < 3; ++c) EXPECT_FLOAT_EQ(rgb.at(1, 0, c), 1.f);  // transparent → paper
  // Half-transparent red over white: (255·128 + 255·127) / 255 = 255 red, 127 green and blue.
  EXPECT_NEAR(rgb.at(2, 0, 0), 1.f, 1e-6);
  EXPECT_NEAR(rgb.at(2, 0, 1), 127.f / 255.f, 1e-6);
  EXPECT_NEAR(rgb.at(3, 0, 0), 100.f / 255.f, 1e-6);
  const Raster grey = io::decode_image(png, "a.png", io::ImageChannels::Grey);
  EXPECT_FLOAT_EQ(grey.at(1, 0), 1.f);
  EXPECT_FLOAT_EQ(grey.at(0, 0), 0.f);
  // Grey + alpha: a transparent black pixel is white paper, an opaque one black.
  const std::string ga = test::png_bytes(2, 2, 2, {0, 0, 0, 255, 50, 255, 200, 0});
  const Raster g2 = io::decode_image(ga, "ga.png", io::ImageChannels::Grey);
  EXPECT_FLOAT_EQ(g2.at(0, 0), 1.f);
  EXPECT_FLOAT_EQ(g2.at(1, 0), 0.f);
  EXPECT_NEAR(g2.at(0, 1), 50.f / 255.f, 1e-6);
  EXPECT_FLOAT_EQ(g2.at(1, 1), 1.f);
  // An opaque RGB image decodes as before (stb's own luma).
  const std::string opaque =
      test::png_bytes(2, 2, 3, {10, 200, 30, 0, 0, 0, 255, 255, 255, 1, 2, 3});
  EXPECT_NEAR(io::decode_image(opaque, "o.png", io::ImageChannels::Grey).at(0, 0),
              float((10 * 77 + 200 * 150 + 30 * 29) >> 8) / 255.f, 1e-6);
}

TEST(Image, TruncatedFilesNameTheirFormat) {
  std::vector<unsigned char> px(64 * 64 * 3);
  for (std::size_t i = 0; i < px.size(); ++i) px[i] = static_cast<unsigned char>(i * 7);
  const std::string jpg = test::jpeg_bytes(64, 64, 3, px);
  const std::string png = test::png_bytes(64, 64, 3, px);
  // A JPEG cut inside its header: stb's last decoder used to say "Not a PNG".
  const std::string j = decode_error(jpg.substr(0, 40));
  EXPECT_NE(j.find("JPEG"), std::string::npos) << j;
  EXPECT_EQ(j.find("PNG"), std::string::npos) << j;
  const std::string p = decode_error(png.substr(0, png.size() / 2));
  EXPECT_NE(p.find("truncated or corrupt PNG"), std::string::npos) << p;
  EXPECT_NE(decode_error("").find("empty"), std::string::npos);
  EXPECT_NE(decode_error("hello, world, this is text").find("not a format bbn reads"),
            std::string::npos);
  EXPECT_EQ(decode_error(jpg), "no error");
}

TEST(Image, ThePixelLimitIsCheckedBeforeDecoding) {
  // A 60 KB-free bomb: the header says 40000 × 40000 (1.6 gigapixels), the data is 4 bytes.
  const std::string bomb = test::png_header_only(40000, 40000);
  rusage before{};
  getrusage(RUSAGE_SELF, &before);
  const auto t0 = std::chrono::steady_clock::now();
  const std::string e = decode_error(bomb);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  rusage after{};
  getrusage(RUSAGE_SELF, &after);
  EXPECT_NE(e.find("too large to decode"), std::string::npos) << e;
  EXPECT_NE(e.find("40000×40000"), std::string::npos) << e;
  EXPECT_LT(secs, 0.5);
  EXPECT_LT(after.ru_maxrss - before.ru_maxrss, 64 * 1024);  // KiB: nothing near 1.6 GB
  // Even --downscale refuses to decode that much.
  EXPECT_NE(decode_error(bomb, {100'000'000, true}).find("too large to decode"), std::string::npos);
  // 120 megapixels, over the default limit: the options to fix it are named.
  const std::string big = decode_error(test::png_header_only(12000, 10000));
  EXPECT_NE(big.find("--max-pixels"), std::string::npos) << big;
  EXPECT_NE(big.find("--downscale"), std::string::npos) << big;
  // An extreme aspect ratio is downscaled within the limit too.
  const Raster thin =
      io::decode_image(test::png_bytes(2000, 2, 1, std::vector<unsigned char>(4000)), "thin.png",
                       io::ImageChannels::Grey, {100, true});
  EXPECT_LE(thin.pixels(), 100u);
  EXPECT_GE(thin.width, 2);
  // Just over a small limit: refused, and the limit is named.
  std::vector<unsigned char> px(40 * 30, 0);
  const std::string small = test::png_bytes(40, 30, 1, px);
  EXPECT_NE(decode_error(small, {1000, false}).find("40×30"), std::string::npos);
  EXPECT_EQ(decode_error(small, {1200, false}), "no error");
}

TEST(Image, DownscaleFitsTheLimitAndKeepsTheMeanTone) {
  // 64×48 grey ramp: downscaled into 768 pixels (¼ of them) by area averaging.
  std::vector<unsigned char> px(64 * 48);
  double mean = 0;
  for (int y = 0; y < 48; ++y)
    for (int x = 0; x < 64; ++x) px[y * 64 + x] = static_cast<unsigned char>(4 * x), mean += 4 * x;
  mean /= 64.0 * 48 * 255;
  const Raster r = io::decode_image(test::png_bytes(64, 48, 1, px), "r.png",
                                    io::ImageChannels::Grey, {768, true});
  EXPECT_EQ(r.width, 32);
  EXPECT_EQ(r.height, 24);
  double m = 0;
  for (float v : r.data) m += v;
  EXPECT_NEAR(m / double(r.pixels()), mean, 1e-4);
  // Area averaging of a horizontal ramp: column k is the mean of columns 2k and 2k+1.
  EXPECT_NEAR(r.at(5, 3), (4 * 10 + 4 * 11) / 2.0 / 255, 1e-5);
}

TEST(Image, MissingFilesAndFoldersAreNamed) {
  const std::string dir = test::temp_dir("img-missing");
  auto msg = [](const std::string& path) {
    try {
      io::load_image(path, io::ImageChannels::Grey);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(msg(dir + "/none.png").find("no such file"), std::string::npos);
  EXPECT_NE(msg(dir).find("is a folder"), std::string::npos);
}

}  // namespace bbn

namespace bbn {

// Found by fuzz_image (tests/fuzz/regressions/fuzz_image/ holds the crashing ones): stb returns
// uninitialised memory for a PGM cut short, which no sanitizer flags, so it is tested here.
TEST(Image, TruncatedPgmIsRefusedAndWholeOnesDecode) {
  auto msg = [](const std::string& bytes) {
    try {
      io::decode_image(bytes, "t.pgm", io::ImageChannels::Grey);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(msg(std::string("P5\n4 4\n255\n\1\2\3\4\5")).find("truncated PGM/PPM (5 of 16"),
            std::string::npos);
  EXPECT_NE(msg(std::string("P6 # c\n2 2\n255\n") + std::string(11, '\7')).find("11 of 12"),
            std::string::npos);
  const Raster g =
      io::decode_image(std::string("P5\n2 2\n255\n") + std::string("\0\x40\x80\xff", 4), "ok.pgm",
                       io::ImageChannels::Grey);
  EXPECT_FLOAT_EQ(g.at(1, 1), 1.f);
  EXPECT_FLOAT_EQ(g.at(1, 0), 64.f / 255.f);
  // 16 bits a sample, big-endian (Netpbm): 8 bytes for 2×2, each sample s / maxval. (Debian 12's
  // stb read them in the machine's byte order: 0x4000 came out as 0.)
  const Raster g16 =
      io::decode_image(std::string("P5\n2 2\n65535\n") + std::string("\0\0\x40\0\x80\0\xff\xff", 8),
                       "16.pgm", io::ImageChannels::Rgb);
  EXPECT_FLOAT_EQ(g16.at(1, 1, 2), 1.f);
  EXPECT_FLOAT_EQ(g16.at(1, 0, 0), float(0x4000) / 65535.f);
  EXPECT_FLOAT_EQ(g16.at(0, 1, 1), float(0x8000) / 65535.f);
  // A maxval other than 255 scales the samples; colour to grey with the 8-bit path's weights.
  const Raster g15 = io::decode_image(std::string("P6\n2 2\n15\n") + std::string(12, '\x0f'),
                                      "15.ppm", io::ImageChannels::Grey);
  EXPECT_FLOAT_EQ(g15.at(1, 1), 1.f);
  const Raster hi = io::decode_image(
      std::string("P5\n2 2\n1000\n") + std::string("\x03\xe8\x01\xf4\x0f\xff\0\0", 8), "m.pgm",
      io::ImageChannels::Grey);
  EXPECT_FLOAT_EQ(hi.at(0, 0), 1.f);
  EXPECT_FLOAT_EQ(hi.at(1, 0), 0.5f);
  EXPECT_FLOAT_EQ(hi.at(0, 1), 1.f);  // 4095 > maxval: counts as maxval
  EXPECT_NE(msg(std::string("P5\n2 2\n0\n") + std::string(4, '\0')).find("maxval 0"),
            std::string::npos);
  // A JPEG behind 0xff fill bytes is checked as a JPEG (a DHT of 352 codes).
  EXPECT_NE(msg(std::string("\xff\xff\xd8\xff\xc4\x01\xa2\x00\xff\x61", 10)).find("Huffman"),
            std::string::npos);
}

}  // namespace bbn
