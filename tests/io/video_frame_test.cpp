// convert_frame: every depth × channel count against values computed by hand (grey is OpenCV's
// 8-bit BGR→grey, Y = (9798 R + 19235 G + 3735 B + 2¹⁴) >> 15, of the frame rounded to bytes),
// rows padded (the step is honoured, the padding ignored), and every bad field refused.
#include <gtest/gtest.h>

#include "support/helpers.hpp"

#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <vector>

#include "bbn/core/error.hpp"
#include "bbn/io/video.hpp"

namespace bbn {

namespace {

using test::error_of;

// A 2×2 frame of `samples` (row-major, interleaved), each row followed by `pad` bytes of 0xAB.
template <class T>
std::vector<std::uint8_t> frame_bytes(const std::vector<T>& samples, int channels, int pad,
                                      std::size_t& step) {
  const std::size_t row = 2 * std::size_t(channels) * sizeof(T);
  step = row + std::size_t(pad);
  std::vector<std::uint8_t> b(2 * step, 0xAB);
  for (int y = 0; y < 2; ++y)
    std::memcpy(b.data() + std::size_t(y) * step, samples.data() + std::size_t(y) * 2 * channels,
                row);
  return b;
}

struct Expected {
  float r, g, b;
  int grey;
};

template <class T>
void check(const std::vector<T>& samples, int depth, int channels, const Expected (&want)[4]) {
  std::size_t step = 0;
  const int pad = int(sizeof(T)) * 3;
  const std::vector<std::uint8_t> b = frame_bytes(samples, channels, pad, step);
  io::VideoFrame f;
  io::convert_frame(b.data(), b.size(), 2, 2, depth, channels, step, f);
  ASSERT_EQ(f.width(), 2);
  ASSERT_EQ(f.height(), 2);
  ASSERT_EQ(f.rgb.channels, 3);
  ASSERT_EQ(f.grey.size(), 4u);
  for (int k = 0; k < 4; ++k) {
    const int x = k % 2, y = k / 2;
    SCOPED_TRACE(testing::Message()
                 << "depth " << depth << ", " << channels << " channels, pixel " << k);
    EXPECT_NEAR(f.rgb.at(x, y, 0), want[k].r, 1e-6);
    EXPECT_NEAR(f.rgb.at(x, y, 1), want[k].g, 1e-6);
    EXPECT_NEAR(f.rgb.at(x, y, 2), want[k].b, 1e-6);
    EXPECT_EQ(int(f.grey[std::size_t(k)]), want[k].grey);
  }
}

constexpr float k255 = 255.f;

}  // namespace

TEST(ConvertFrame, EightBit) {
  check<std::uint8_t>({0, 128, 255, 51}, 0, 1,
                      {{0, 0, 0, 0},
                       {128 / k255, 128 / k255, 128 / k255, 128},
                       {1, 1, 1, 255},
                       {51 / k255, 51 / k255, 51 / k255, 51}});
  // BGR: (10, 20, 200) is R = 200; grey (9798·200 + 19235·20 + 3735·10 + 16384) >> 15 = 73.
  check<std::uint8_t>(
      {10, 20, 200, 255, 255, 255, 0, 0, 0, 0, 255, 0}, 0, 3,
      {{200 / k255, 20 / k255, 10 / k255, 73}, {1, 1, 1, 255}, {0, 0, 0, 0}, {0, 1, 0, 150}});
  // BGRA, composited onto white: α = 0 is white; α = 128/255 over black is 127/255; blue at
  // α = 0.2 is (0.8, 0.8, 1) → bytes (204, 204, 255) → grey 210.
  check<std::uint8_t>({10, 20, 200, 255, 0, 0, 0, 0, 0, 0, 0, 128, 255, 0, 0, 51}, 0, 4,
                      {{200 / k255, 20 / k255, 10 / k255, 73},
                       {1, 1, 1, 255},
                       {127 / k255, 127 / k255, 127 / k255, 127},
                       {0.8f, 0.8f, 1, 210}});
}

TEST(ConvertFrame, SixteenBit) {
  // 32768/65535 = 0.500008 → 127.502 → grey 128; 257/65535 = 1/255 exactly.
  check<std::uint16_t>({0, 65535, 32768, 257}, 2, 1,
                       {{0, 0, 0, 0},
                        {1, 1, 1, 255},
                        {32768 / 65535.f, 32768 / 65535.f, 32768 / 65535.f, 128},
                        {1 / k255, 1 / k255, 1 / k255, 1}});
  check<std::uint16_t>(
      {0, 0, 65535, 65535, 0, 0, 0, 65535, 0, 257, 257, 257}, 2, 3,
      {{1, 0, 0, 76}, {0, 0, 1, 29}, {0, 1, 0, 150}, {1 / k255, 1 / k255, 1 / k255, 1}});
  check<std::uint16_t>({65535, 65535, 65535, 0, 0, 0, 65535, 65535, 0, 0, 0, 0, 65535, 0, 0, 65535},
                       2, 4, {{1, 1, 1, 255}, {1, 0, 0, 76}, {1, 1, 1, 255}, {0, 0, 1, 29}});
}

TEST(ConvertFrame, Float) {
  // Clamped into [0, 1]; 0.25 → 63.75 → grey 64; 0.5 → 127.5 → 128 (half away from zero).
  check<float>({0.25f, -1.f, 2.f, 0.5f}, 5, 1,
               {{0.25f, 0.25f, 0.25f, 64}, {0, 0, 0, 0}, {1, 1, 1, 255}, {0.5f, 0.5f, 0.5f, 128}});
  // BGR (0.12, 0.2, 0.6): bytes (153, 51, 31) → grey 79.
  check<float>({0.12f, 0.2f, 0.6f, 0, 0, 0, 1, 1, 1, 0, 0, 3}, 5, 3,
               {{0.6f, 0.2f, 0.12f, 79}, {0, 0, 0, 0}, {1, 1, 1, 255}, {1, 0, 0, 76}});
  // BGRA (0.2, 0.3, 0.6, 0.5) over white: (0.8, 0.65, 0.6) → bytes (204, 166, 153) → grey 176.
  check<float>({0.2f, 0.3f, 0.6f, 0.5f, 0, 0, 0, 1, 0, 0, 0, 0, 1, 1, 1, 1}, 5, 4,
               {{0.8f, 0.65f, 0.6f, 176}, {0, 0, 0, 0}, {1, 1, 1, 255}, {1, 1, 1, 255}});
}

TEST(ConvertFrame, BadFieldsAreInputErrors) {
  std::vector<std::uint8_t> b(4096, 100);
  io::VideoFrame f;
  auto msg = [&](const std::uint8_t* data, std::size_t bytes, int w, int h, int depth, int ch,
                 std::size_t step) {
    return error_of([&] { io::convert_frame(data, bytes, w, h, depth, ch, step, f); });
  };
  EXPECT_EQ(msg(b.data(), b.size(), 4, 4, 0, 3, 12), "no error");
  EXPECT_NE(msg(b.data(), b.size(), 0, 4, 0, 3, 12).find("at least 1×1"), std::string::npos);
  EXPECT_NE(msg(b.data(), b.size(), 4, -1, 0, 3, 12).find("at least 1×1"), std::string::npos);
  for (int depth : {-1, 1, 3, 4, 6, 7})
    EXPECT_NE(msg(b.data(), b.size(), 4, 4, depth, 3, 64).find("pixel depth"), std::string::npos);
  for (int ch : {0, 2, 5, -3})
    EXPECT_NE(msg(b.data(), b.size(), 4, 4, 0, ch, 64).find("channels"), std::string::npos);
  EXPECT_NE(msg(b.data(), b.size(), 4, 4, 0, 3, 11).find("less than a row"), std::string::npos);
  EXPECT_NE(msg(b.data(), b.size(), 4, 4, 2, 3, 25).find("whole number"), std::string::npos);
  // 4 rows of 12 bytes at a step of 16 need 3·16 + 12 = 60 bytes.
  EXPECT_EQ(msg(b.data(), 60, 4, 4, 0, 3, 16), "no error");
  EXPECT_EQ(msg(b.data(), 59, 4, 4, 0, 3, 16),
            "video frame data is 59 bytes; 4×4 with 3 channels at a step of 16 needs 60");
  EXPECT_NE(msg(nullptr, 0, 4, 4, 0, 3, 12).find("needs 48"), std::string::npos);
  const int big = std::numeric_limits<int>::max();
  EXPECT_NE(msg(b.data(), b.size(), big, 2, 5, 4, std::size_t(big) * 16).find("needs"),
            std::string::npos);
  EXPECT_NE(msg(b.data(), b.size(), 4, big, 0, 1, std::numeric_limits<std::size_t>::max() / 2)
                .find("overflow"),
            std::string::npos);
  // NaN and ±∞ in a float frame.
  for (float bad : {std::nanf(""), std::numeric_limits<float>::infinity(),
                    -std::numeric_limits<float>::infinity()}) {
    std::vector<float> px(2 * 2 * 3, 0.5f);
    px[7] = bad;  // pixel (0, 1), channel 1
    const std::string e =
        msg(reinterpret_cast<const std::uint8_t*>(px.data()), px.size() * 4, 2, 2, 5, 3, 24);
    EXPECT_NE(e.find("at pixel (0, 1)"), std::string::npos) << e;
    EXPECT_NE(e.find(std::isnan(bad) ? "NaN" : "non-finite"), std::string::npos) << e;
  }
}

}  // namespace bbn
