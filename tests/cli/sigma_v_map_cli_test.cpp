// --sigma-v-map on bbn sample and bbn stipple: a constant map of 1 writes today's points byte for
// byte, the sources run and are reported, and bad maps are refused with one line on stderr, a
// non-zero exit and nothing written.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>

#include "support/helpers.hpp"
#include "support/images.hpp"

namespace bbn {

namespace {

void expect_refused(const std::string& args, const std::string& needle) {
  const std::string dir = test::temp_dir("svmap-refused");
  test::expect_refused(args + " -o " + dir + "/p.csv", needle);
  EXPECT_FALSE(test::file_exists(dir + "/p.csv")) << args;
}

// A 1-channel little-endian PFM of the given floats (rows from the bottom up), written here.
std::string pfm(int w, int h, const std::vector<float>& top_down) {
  std::string out = "Pf\n" + std::to_string(w) + " " + std::to_string(h) + "\n-1\n";
  for (int y = h - 1; y >= 0; --y)
    for (int x = 0; x < w; ++x) {
      char b[4];
      std::memcpy(b, &top_down[std::size_t(y) * w + x], 4);
      out.append(b, 4);
    }
  return out;
}

// A 40×30 grey PNG with edges (bars), written with stb (support/images): a domain that loads in
// a millisecond.
std::string small_image(const std::string& dir) {
  std::vector<unsigned char> px(40 * 30);
  for (int y = 0; y < 30; ++y)
    for (int x = 0; x < 40; ++x) px[std::size_t(y) * 40 + x] = (x / 5 + y / 6) % 2 ? 220 : 40;
  const std::string path = dir + "/bars.png";
  test::write_bytes(path, test::png_bytes(40, 30, 1, px));
  return path;
}

}  // namespace

TEST(SigmaVMapCli, ConstantOneWritesTodaysPointsByteForByte) {
  const std::string dir = test::temp_dir("svmap-one");
  const std::string base =
      "sample --domain image:" + small_image(dir) + " -n 300 --sigma-v 0.5 -o " + dir;
  ASSERT_EQ(test::run_cli(base + "/a.csv").exit_code, 0);
  ASSERT_EQ(test::run_cli(base + "/b.csv --sigma-v-map constant:1").exit_code, 0);
  EXPECT_EQ(test::read_file(dir + "/a.csv"), test::read_file(dir + "/b.csv"));
  // A 1-pixel PFM file of 1 is the same map.
  test::write_bytes(dir + "/one.pfm", pfm(1, 1, {1.f}));
  ASSERT_EQ(test::run_cli(base + "/c.csv --sigma-v-map " + dir + "/one.pfm").exit_code, 0);
  EXPECT_EQ(test::read_file(dir + "/a.csv"), test::read_file(dir + "/c.csv"));
}

TEST(SigmaVMapCli, HalvesAreReportedAndStippleTakesTheMap) {
  const std::string dir = test::temp_dir("svmap-halves");
  const std::string cam = small_image(dir);
  const auto r =
      test::run_cli("sample --domain image:" + cam + " -n 300 --sigma-v-map halves:0.5:inf -o " +
                    dir + "/h.csv --report " + dir + "/r.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = test::read_json(dir + "/r.json");
  EXPECT_EQ(j["sigma_v_map"]["spec"], "halves:0.5:inf");
  EXPECT_EQ(j["sigma_v_map"]["k_min"], 0.0);
  EXPECT_EQ(j["sigma_v_map"]["k_max"], 4.0);
  EXPECT_EQ(j["rho"], j["rho_spatial"]);  // the spatial ρ for a map run
  EXPECT_FALSE(j.contains("conflicts"));
  const auto s =
      test::run_cli("stipple " + cam + " -n 300 --sigma-v-map ramp:0.5:2 -o " + dir + "/s.svg");
  EXPECT_EQ(s.exit_code, 0) << s.err;
  EXPECT_TRUE(test::file_exists(dir + "/s.svg"));
}

TEST(SigmaVMapCli, BadMapsAreRefusedWithTheirOwnMessage) {
  const std::string dir = test::temp_dir("svmap-bad");
  const std::string cam = small_image(dir);
  const std::string base = "sample --domain image:" + cam + " -n 100 --sigma-v-map ";
  expect_refused(base + "constant", "use constant:M");
  expect_refused(base + "constant:0", "is 0");
  expect_refused(base + "constant:-2", "is -2");
  expect_refused(base + "constant:nan", "must be a number > 0 or inf");
  expect_refused(base + "constant:abc", "must be a number > 0 or inf");
  expect_refused(base + "halves:1", "use halves:A:B");
  expect_refused(base + "ramp:1:inf", "finite");
  expect_refused(base + "constant:1e9", "outside");
  expect_refused(base + dir + "/missing.pfm", "missing.pfm");
  const float nan = std::numeric_limits<float>::quiet_NaN();
  test::write_bytes(dir + "/nan.pfm", pfm(2, 1, {1.f, nan}));
  expect_refused(base + dir + "/nan.pfm", "pixel (1, 0) is NaN");
  test::write_bytes(dir + "/neg.pfm", pfm(2, 1, {1.f, -1.f}));
  expect_refused(base + dir + "/neg.pfm", "pixel (1, 0) is -1");
  test::write_bytes(dir + "/size.pfm", pfm(3, 2, {1, 1, 1, 1, 1, 1}));
  expect_refused(base + dir + "/size.pfm", "its grid is 3×2, the domain's 40×30");
  test::write_bytes(dir + "/rgb.pfm", "PF\n1 1\n-1\n" + std::string(12, '\0'));
  expect_refused(base + dir + "/rgb.pfm", "3-channel");
  test::write_bytes(dir + "/grey.png", test::png_bytes(3, 3, 1, std::vector<unsigned char>(9)));
  expect_refused(base + dir + "/grey.png", "its grid is 3×3");
  expect_refused(base + "constant:2 --relax lloyd", "not work with --relax yet");
  expect_refused(base + "constant:2 --anisotropy constant:2", "--anisotropy yet");
  expect_refused(base + "constant:2 --sigma-v inf", "finite --sigma-v");
  expect_refused("sample --domain torus -n 100 --sigma-v-map constant:2", "features");
  test::expect_refused(
      "stipple " + cam + " -n 100 --metric adaptive --sigma-v-map constant:2 -o " + dir + "/s.svg",
      "finite σv");
}

}  // namespace bbn
