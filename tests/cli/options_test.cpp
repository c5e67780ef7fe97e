// Issue 11's findings on the command line itself: options that do nothing, seeds, limits and
// messages that name the real problem.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "support/helpers.hpp"
#include "support/images.hpp"

namespace bbn {

namespace {
const std::string kOut = " -o " + test::temp_dir("opt-out") + "/p.csv";
const std::string kSvg = test::temp_dir("opt-svg") + "/s.svg";
}  // namespace

TEST(Options, ThoseWithoutEffectAreRefusedWithTheReason) {
  const std::string cam = test::source_path("data/camera.png");
  test::expect_refused("sample --domain square -n 100 --iterations 5" + kOut,
                       "--iterations has no effect without --relax");
  test::expect_refused("sample --domain image:" + cam + " -n 100 --conflict min" + kOut,
                       "--conflict has no effect without --importance");
  test::expect_refused("stipple " + cam + " -n 100 --sigma-v 3 --metric adaptive -o " + kSvg,
                       "--sigma-v has no effect without --metric bilateral");
  test::expect_refused("sample --domain square -n 100 --init x.csv --relax lloyd" + kOut,
                       "-n has no effect with --init");
  test::expect_refused("sample --domain square -n 100 --relocate-below 0.8 --relax ccvt" + kOut,
                       "--relocate-below has no effect here");
  test::expect_refused("sample --domain image:" + cam + " -n 100 --resolution 64" + kOut,
                       "--resolution has no effect");
  test::expect_refused("sample --domain square -n 100 --radius 0.01 --rho-target 0.7" + kOut,
                       "--rho-target has no effect with --radius");
  test::expect_refused("stipple " + cam + " -n 100 --dots uniform --size-rule fit -o " + kSvg,
                       "--size-rule has no effect with --dots uniform");
  test::expect_refused("stipple " + cam + " -n 100 --pen 0.5mm --size-rule fit -o " + kSvg,
                       "--size-rule has no effect with uniform dots (--pen)");
  test::expect_refused("stipple " + cam + " -n 100 --metric min-conflict --conflict max -o " + kSvg,
                       "--conflict has no effect with --metric mean-conflict or min-conflict");
  test::expect_refused("compare " + cam + " -n 100 --metrics adaptive --sigma-v 5 -o " + kSvg,
                       "--sigma-v has no effect");
  test::expect_refused("analyze x.csv --dda-range 3", "--dda-range has no effect without --dda");
  test::expect_refused("analyze x.csv --frequencies 64 --dda d.png", "--frequencies has no effect");
  // A sensible combination is accepted (dry run: nothing read or written).
  EXPECT_EQ(
      test::run_cli("sample --dry-run --domain square -n 100 --relax lloyd --iterations 5" + kOut)
          .exit_code,
      0);
}

TEST(Options, SeedsAreWholeNumbersBelowTwoToThe64) {
  for (const char* bad :
       {"-1", "18446744073709551616", "1e23", "100000000000000000000000", "1.5", "0x10", "+3", ""})
    test::expect_refused(std::string("sample --domain square -n 10 --seed '") + bad + "'" + kOut,
                         "--seed must be a whole number");
  const std::string dir = test::temp_dir("opt-seed");
  const auto r = test::run_cli("sample --domain square -n 50 --seed 18446744073709551615 -o " +
                               dir + "/p.csv --report " + dir + "/r.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(test::read_file(dir + "/r.json"))["seed"].get<std::uint64_t>(),
            18446744073709551615ull);
}

TEST(Options, ThreadsBeyondTheCoresAreReportedAndExplained) {
  const std::string dir = test::temp_dir("opt-threads");
  const auto r = test::run_cli("sample --domain torus -n 500 --threads 1000 -o " + dir +
                               "/p.csv --report " + dir + "/r.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const int threads = nlohmann::json::parse(test::read_file(dir + "/r.json"))["threads"];
  EXPECT_GE(threads, 1);
  EXPECT_LE(threads, int(std::thread::hardware_concurrency()));
  EXPECT_NE(test::run_cli("sample --help").out.find("run as many as it has"), std::string::npos);
}

TEST(Options, MessagesNameTheRealProblem) {
  const std::string dir = test::temp_dir("opt-msg");
  test::expect_refused("sample --domain square -n 10 -o .", "'.' is a folder");
  test::expect_refused("stiple data/camera.png",
                       "unknown command 'stiple' (did you mean 'stipple'?)");
  test::expect_refused("", "a command is needed");
  test::expect_refused("sample --domain square --feature step -n 100 --sigma-v 1e-300" + kOut,
                       "--sigma-v 1e-300 is below");
  // A truncated JPEG is called a JPEG.
  std::vector<unsigned char> px(48 * 32, 90);
  test::write_bytes(dir + "/t.jpg", test::jpeg_bytes(48, 32, 1, px).substr(0, 100));
  test::expect_refused("sample --domain image:" + dir + "/t.jpg -n 10" + kOut, "corrupt JPEG");
  // A CSV saved with a byte-order mark is read.
  test::write_bytes(dir + "/bom.csv", "\xef\xbb\xbfx,y\n0.1,0.2\n0.5,0.5\n0.9,0.3\n");
  const auto a = test::run_cli("analyze " + dir + "/bom.csv --sigma-v inf");
  EXPECT_EQ(a.exit_code, 0) << a.err;
  // Colour samples analysed on a grey domain: the fix is named.
  test::write_bytes(dir + "/rgb.csv", "x,y,v0,v1,v2\n0.1,0.2,1,0,0\n0.5,0.5,0,1,0\n");
  test::expect_refused(
      "analyze " + dir + "/rgb.csv --domain image:" + test::source_path("data/coffee.png"),
      "pass --feature rgb");
}

TEST(Options, ImagesOverThePixelLimitAreRefusedOrDownscaled) {
  const std::string dir = test::temp_dir("opt-pixels");
  // The header declares 12000 × 10000: refused from the header, at once.
  test::write_bytes(dir + "/big.png", test::png_header_only(12000, 10000));
  const auto t0 = std::chrono::steady_clock::now();
  test::expect_refused("stipple " + dir + "/big.png -n 2000 -o " + dir + "/s.svg", "--max-pixels");
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 2.0);
  // A real image over a lowered limit: refused without --downscale, fitted with it.
  std::vector<unsigned char> px(200 * 100);
  for (std::size_t i = 0; i < px.size(); ++i) px[i] = static_cast<unsigned char>((i % 200) + 20);
  test::write_bytes(dir + "/ramp.png", test::png_bytes(200, 100, 1, px));
  test::expect_refused("stipple " + dir + "/ramp.png -n 200 --max-pixels 5000 -o " + dir + "/s.svg",
                       "pass --downscale");
  const auto r =
      test::run_cli("stipple " + dir + "/ramp.png -n 200 --max-pixels 5000 --downscale -o " + dir +
                    "/s.svg --report " + dir + "/r.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(test::read_file(dir + "/r.json"));
  EXPECT_EQ(j["width"], 100);
  EXPECT_EQ(j["height"], 50);
}

TEST(Options, SampleCountsBeyondTheMemoryLimitAreRefusedUpFront) {
  const auto t0 = std::chrono::steady_clock::now();
  test::expect_refused("sample --domain torus -n 5000000000" + kOut, "--max-samples");
  test::expect_refused("sample --domain torus -n 5000000000" + kOut, "GB of memory");
  test::expect_refused(
      "stipple " + test::source_path("data/camera.png") + " -n 900000000 -o " + kSvg,
      "--max-samples");
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 3.0);
}

TEST(Options, TransparentPartsOfAnImageGetNoDots) {
  // Left half opaque black, right half transparent black: paper, so no dots there.
  const int w = 128, h = 64;
  std::vector<unsigned char> px(std::size_t(w) * h * 4, 0);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w / 2; ++x) px[(std::size_t(y) * w + x) * 4 + 3] = 255;
  const std::string dir = test::temp_dir("opt-alpha");
  test::write_bytes(dir + "/half.png", test::png_bytes(w, h, 4, px));
  const auto r = test::run_cli("stipple " + dir + "/half.png -n 1000 -o " + dir +
                               "/s.svg --points " + dir + "/p.csv");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string csv = test::read_file(dir + "/p.csv");
  std::size_t right = 0, total = 0;
  const double half_width = 0.5 * std::sqrt(double(w) / h);  // normalised x of the image's middle
  for (std::size_t p = csv.find('\n') + 1; p < csv.size(); p = csv.find('\n', p) + 1) {
    right += std::stod(csv.substr(p)) > half_width + 0.01;
    ++total;
  }
  EXPECT_EQ(total, 1000u);
  EXPECT_EQ(right, 0u);
}

}  // namespace bbn
