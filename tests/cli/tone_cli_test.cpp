// `bbn stipple` tone controls end to end (issue #16): --invert measured against the inverted image,
// --gamma moving the mean ink, --white-cutoff leaving light pixels empty, the report's "tone" and
// bad values refused by name with nothing written. The oracles decode the written files and blur
// them with a Gaussian of their own.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <vector>

#include "bbn/io/image.hpp"
#include "support/helpers.hpp"
#include "support/images.hpp"

namespace bbn {

namespace {
constexpr int kW = 160, kH = 120;

// A dark left half (0.1) and a light right half (0.9) with a soft edge, a pure black square at
// [10, 40)² and a mid-grey disc on the right.
std::vector<unsigned char> test_pixels() {
  std::vector<unsigned char> px(std::size_t(kW) * kH);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      const double t = std::clamp((x - 72) / 16.0, 0.0, 1.0);
      double v = 0.1 + 0.8 * t;
      if (x >= 10 && x < 40 && y >= 10 && y < 40) v = 0;
      if ((x - 120) * (x - 120) + (y - 60) * (y - 60) < 400) v = 0.5;
      px[std::size_t(y) * kW + x] = static_cast<unsigned char>(std::lround(v * 255));
    }
  return px;
}

std::string write_image(const std::string& dir, const std::vector<unsigned char>& px) {
  const std::string path = dir + "/img.png";
  test::write_bytes(path, test::png_bytes(kW, kH, 1, px));
  return path;
}

// Separable Gaussian blur of σ (radius ⌈4σ⌉, mirrored borders), brute force.
std::vector<double> blur(const std::vector<double>& img, double sigma) {
  const int rad = int(std::ceil(4 * sigma));
  std::vector<double> k(std::size_t(2 * rad + 1));
  double sum = 0;
  for (int i = -rad; i <= rad; ++i)
    sum += k[std::size_t(i + rad)] = std::exp(-0.5 * i * i / (sigma * sigma));
  for (double& v : k) v /= sum;
  auto mirror = [](int i, int n) {
    while (i < 0 || i >= n) i = i < 0 ? -i : 2 * (n - 1) - i;
    return i;
  };
  std::vector<double> tmp(img.size()), out(img.size());
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      double s = 0;
      for (int i = -rad; i <= rad; ++i)
        s += k[std::size_t(i + rad)] * img[std::size_t(y) * kW + mirror(x + i, kW)];
      tmp[std::size_t(y) * kW + x] = s;
    }
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      double s = 0;
      for (int i = -rad; i <= rad; ++i)
        s += k[std::size_t(i + rad)] * tmp[std::size_t(mirror(y + i, kH)) * kW + x];
      out[std::size_t(y) * kW + x] = s;
    }
  return out;
}

double psnr(const std::vector<double>& a, const std::vector<double>& b, double sigma) {
  const std::vector<double> x = blur(a, sigma), y = blur(b, sigma);
  double mse = 0;
  for (std::size_t i = 0; i < x.size(); ++i) mse += (x[i] - y[i]) * (x[i] - y[i]);
  return 10 * std::log10(1 / (mse / double(x.size())));
}

std::vector<double> values(const std::vector<unsigned char>& px, bool invert) {
  std::vector<double> v(px.size());
  for (std::size_t i = 0; i < px.size(); ++i) v[i] = invert ? 1 - px[i] / 255.0 : px[i] / 255.0;
  return v;
}
std::vector<double> decode(const std::string& png) {
  const Raster r = io::load_image(png, io::ImageChannels::Grey);
  EXPECT_EQ(r.width, kW);
  EXPECT_EQ(r.height, kH);
  return {r.data.begin(), r.data.end()};
}

// The dot centres of an SVG, in pixels.
std::vector<std::pair<double, double>> centres(const std::string& svg) {
  std::vector<std::pair<double, double>> out;
  for (std::size_t p = svg.find("<circle cx=\""); p != std::string::npos;
       p = svg.find("<circle cx=\"", p + 1)) {
    const double x = std::stod(svg.substr(p + 12));
    const std::size_t q = svg.find("cy=\"", p);
    out.emplace_back(x, std::stod(svg.substr(q + 4)));
  }
  return out;
}
}  // namespace

TEST(ToneCli, InvertIsMeasuredAgainstTheInvertedImage) {
  const std::string dir = test::temp_dir("tone-cli-invert");
  const auto px = test_pixels();
  const std::string img = write_image(dir, px);
  const std::vector<double> orig = values(px, false), inverted = values(px, true);
  for (bool invert : {true, false}) {
    const std::string s = invert ? "i" : "n";
    const auto r =
        test::run_cli("stipple " + img + " -n 4000 --seed 2" + (invert ? " --invert" : "") +
                      " -o " + dir + "/" + s + ".svg --report " + dir + "/" + s + ".json");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const auto j = test::read_json(dir + "/" + s + ".json");
    EXPECT_EQ(j["tone"]["invert"], invert);
    const double sigma = j["tone_sigma_px"].get<double>(), reported = j["tone_psnr"];
    const std::vector<double> drawn = decode(dir + "/" + s + ".png");
    // What was stippled, black on white: with --invert 1 − the drawn PNG (white dots on black).
    std::vector<double> internal = drawn;
    if (invert)
      for (double& v : internal) v = 1 - v;
    const std::vector<double>& target = invert ? inverted : orig;
    const std::vector<double>& other = invert ? orig : inverted;
    const double own = psnr(internal, target, sigma), wrong = psnr(internal, other, sigma);
    EXPECT_GT(own, 20) << s;
    EXPECT_NEAR(reported, own, 1.0) << s;  // the report measures against the adjusted image
    EXPECT_LT(wrong, own - 10) << s;
    // Either way the drawn picture has the original's tone (light where the image is light).
    EXPECT_GT(psnr(drawn, orig, sigma), 20) << s;
    if (invert) {
      // A black ground: no dot where the image is black (the inverted image is white there).
      double inside = 0;
      for (int y = 18; y < 32; ++y)
        for (int x = 18; x < 32; ++x) inside = std::max(inside, drawn[std::size_t(y) * kW + x]);
      EXPECT_EQ(inside, 0.0);
      const std::string svg = test::read_file(dir + "/i.svg");
      EXPECT_NE(svg.find("height=\"120\" fill=\"black\"/>"), std::string::npos);
      EXPECT_NE(svg.find("<g id=\"dots\" fill=\"white\">"), std::string::npos);
    }
  }
}

TEST(ToneCli, GammaMovesTheMeanInkToTheAdjustedDarkness) {
  const std::string dir = test::temp_dir("tone-cli-gamma");
  const auto px = test_pixels();
  const std::string img = write_image(dir, px);
  std::vector<double> ink;
  for (double g : {0.5, 2.0}) {
    const std::string rep = dir + "/g.json";
    const auto r = test::run_cli("stipple " + img + " -n 3000 --gamma " + std::to_string(g) +
                                 " -o " + dir + "/g.svg --report " + rep);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const auto j = test::read_json(rep);
    double want = 0;  // the adjusted image's mean darkness, (1 − v)^γ
    for (unsigned char b : px) want += std::pow(1 - b / 255.0, g) / double(px.size());
    EXPECT_NEAR(j["mean_darkness"].get<double>(), want, 1e-4) << g;
    EXPECT_NEAR(j["mean_ink"].get<double>(), want, 0.02 * want) << g;
    EXPECT_DOUBLE_EQ(j["tone"]["gamma"].get<double>(), g);
    ink.push_back(j["mean_ink"]);
  }
  EXPECT_GT(ink[0], ink[1] + 0.1);  // γ < 1 darkens
}

TEST(ToneCli, WhiteCutoffLeavesLightPixelsEmpty) {
  const std::string dir = test::temp_dir("tone-cli-cutoff");
  std::vector<unsigned char> px(std::size_t(kW) * kH);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x)
      px[std::size_t(y) * kW + x] = static_cast<unsigned char>(std::lround(255.0 * x / (kW - 1)));
  const std::string img = write_image(dir, px);
  const auto r = test::run_cli("stipple " + img + " -n 3000 --white-cutoff 0.9 --levels 0:1 -o " +
                               dir + "/c.svg --report " + dir + "/c.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto dots = centres(test::read_file(dir + "/c.svg"));
  ASSERT_GT(dots.size(), 2000u);
  double lightest = 0;
  for (const auto& [x, y] : dots) {
    const double v = px[std::size_t(int(y)) * kW + std::size_t(int(x))] / 255.0;
    EXPECT_LT(v, 0.9) << x << " " << y;
    lightest = std::max(lightest, v);
  }
  EXPECT_GT(lightest, 0.8);  // the cutoff does not reach below T
  const auto j = test::read_json(dir + "/c.json");
  EXPECT_DOUBLE_EQ(j["tone"]["white_cutoff"].get<double>(), 0.9);
  EXPECT_EQ(j["tone"]["levels"], nlohmann::json::array({0.0, 1.0}));
  EXPECT_EQ(j["tone"]["order"], "levels, invert, gamma, white cutoff");
}

TEST(ToneCli, AutoLevelsAreStatedInTheReport) {
  const std::string dir = test::temp_dir("tone-cli-auto");
  const auto px = test_pixels();
  const std::string img = write_image(dir, px);
  const auto r = test::run_cli("stipple " + img + " -n 1000 --auto-levels=5 -o " + dir +
                               "/a.svg --report " + dir + "/a.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = test::read_json(dir + "/a.json");
  std::vector<unsigned char> sorted = px;
  std::sort(sorted.begin(), sorted.end());
  const auto at = [&](double p) {
    return sorted[std::size_t(std::lround(p * double(sorted.size() - 1)))] / 255.0;
  };
  ASSERT_TRUE(j["tone"]["levels"].is_array());
  EXPECT_NEAR(j["tone"]["levels"][0].get<double>(), at(0.05), 1e-6);
  EXPECT_NEAR(j["tone"]["levels"][1].get<double>(), at(0.95), 1e-6);
  EXPECT_DOUBLE_EQ(j["tone"]["auto_levels_percent"].get<double>(), 5.0);
  // --auto-levels alone is P = 1; bbn compare takes the tone options too.
  const auto c = test::run_cli("compare " + img + " -n 600 --metrics bilateral --auto-levels " +
                               "--invert -o " + dir + "/s.png --report " + dir + "/c.json");
  ASSERT_EQ(c.exit_code, 0) << c.err;
  const auto k = test::read_json(dir + "/c.json");
  EXPECT_DOUBLE_EQ(k["tone"]["auto_levels_percent"].get<double>(), 1.0);
  EXPECT_EQ(k["tone"]["invert"], true);
  EXPECT_GT(k["runs"][0]["tone_psnr"].get<double>(), 15);
}

TEST(ToneCli, BadValuesAreRefusedByNameWithNothingWritten) {
  const std::string dir = test::temp_dir("tone-cli-bad");
  const std::string img = write_image(dir, test_pixels());
  const std::string out = " -o " + dir + "/s.svg --report " + dir + "/r.json";
  const std::pair<const char*, const char*> cases[] = {
      {"--levels 0.8:0.2", "--levels"},
      {"--levels x", "--levels"},
      {"--levels 0.2:1.5", "--levels"},
      {"--white-cutoff 0", "--white-cutoff"},
      {"--gamma -1", "--gamma"},
      {"--auto-levels=50", "--auto-levels"},
      {"--levels 0:1 --auto-levels=2", "--auto-levels"}};
  for (const auto& [args, name] : cases) {
    const auto r = test::run_cli("stipple " + img + " -n 500 " + args + out);
    EXPECT_NE(r.exit_code, 0) << args;
    EXPECT_NE(r.err.find("bbn: error: "), std::string::npos) << args << ": " << r.err;
    EXPECT_NE(r.err.find(name), std::string::npos) << args << ": " << r.err;
    EXPECT_EQ(test::count_lines(r.err), 1) << args << ": " << r.err;
    EXPECT_FALSE(test::file_exists(dir + "/s.svg")) << args;
    EXPECT_FALSE(test::file_exists(dir + "/s.png")) << args;
    EXPECT_FALSE(test::file_exists(dir + "/r.json")) << args;
  }
  // A cutoff that leaves nothing: refused as an empty image, naming the adjustment.
  const auto r = test::run_cli("stipple " + img + " -n 500 --invert --white-cutoff 0.05" + out);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("after the tone adjustment"), std::string::npos) << r.err;
  EXPECT_FALSE(test::file_exists(dir + "/s.svg"));
}

}  // namespace bbn
