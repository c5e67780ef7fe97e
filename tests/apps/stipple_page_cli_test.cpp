// `bbn stipple` on paper: --size sets the SVG's width and height in a unit (parsed back from the
// file), --dot-min / --dot-max bound every drawn diameter, --pen draws one width with the count
// matched to the tone, --size in px sets the PNG's size; bad lengths are refused before anything
// is written.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <regex>

#include "bbn/io/image.hpp"
#include "support/helpers.hpp"

namespace bbn {

namespace {
constexpr int kW = 120, kH = 80;
// A grey PGM, kW × kH: a ramp from light to dark and a dark block (mean darkness ≈ 0.5).
std::string write_image(const std::string& dir) {
  std::string pgm = "P5\n" + std::to_string(kW) + " " + std::to_string(kH) + "\n255\n";
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x)
      pgm += char((y > kH / 2 && x < kW / 3) ? 40 : 255 - 230 * x / (kW - 1));
  const std::string path = dir + "/ramp.pgm";
  test::write_bytes(path, pgm);
  return path;
}
struct SvgHeader {
  double width = 0, height = 0;
  std::string width_unit, height_unit;
  double vb[4] = {};
};
SvgHeader header(const std::string& svg) {
  std::smatch m;
  const std::regex re(
      R"re(<svg [^>]*width="([0-9.e+-]+)([a-z]*)" height="([0-9.e+-]+)([a-z]*)" viewBox="([0-9.]+) ([0-9.]+) ([0-9.]+) ([0-9.]+)")re");
  SvgHeader h;
  if (!std::regex_search(svg, m, re)) return h;
  h.width = std::stod(m[1]), h.width_unit = m[2], h.height = std::stod(m[3]), h.height_unit = m[4];
  for (int k = 0; k < 4; ++k) h.vb[k] = std::stod(m[5 + k]);
  return h;
}
std::vector<double> radii(const std::string& svg) {
  std::vector<double> out;
  const std::regex re(R"re(<circle [^>]*r="([0-9.]+)")re");
  for (auto it = std::sregex_iterator(svg.begin(), svg.end(), re); it != std::sregex_iterator();
       ++it)
    out.push_back(std::stod((*it)[1]));
  return out;
}
}  // namespace

TEST(StipplePageCli, SizeInMillimetresRoundTripsThroughTheSvg) {
  const std::string dir = test::temp_dir("stipple-page-size");
  const std::string img = write_image(dir);
  const auto r = test::run_cli("stipple " + img + " -n 800 --size 60mm --dot-min 0.5mm " +
                               "--dot-max 2mm -o " + dir + "/x.svg --report " + dir + "/r.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string svg = test::read_file(dir + "/x.svg");
  const SvgHeader h = header(svg);
  EXPECT_EQ(h.width_unit, "mm");
  EXPECT_EQ(h.height_unit, "mm");
  EXPECT_EQ(h.width, 60.0);
  EXPECT_NEAR(h.height, 60.0 * kH / kW, 1e-9 * 60.0 * kH / kW);
  EXPECT_EQ(h.vb[0], 0.0);
  EXPECT_EQ(h.vb[1], 0.0);
  EXPECT_EQ(h.vb[2], kW);
  EXPECT_EQ(h.vb[3], kH);
  // Every drawn diameter, in mm through the page's scale, within [0.5, 2] (r has 3 decimals).
  const double mm_per_user_unit = h.width / h.vb[2];
  const std::vector<double> rs = radii(svg);
  ASSERT_EQ(rs.size(), 800u);
  double lo = 1e9, hi = 0;
  for (double rad : rs) {
    const double d_mm = 2 * rad * mm_per_user_unit;
    lo = std::min(lo, d_mm), hi = std::max(hi, d_mm);
    EXPECT_GE(d_mm, 0.5 - 1e-3 * 2 * mm_per_user_unit);
    EXPECT_LE(d_mm, 2.0 + 1e-3 * 2 * mm_per_user_unit);
  }
  EXPECT_LT(lo, hi);  // variable dots still
  const auto j = test::read_json(dir + "/r.json");
  EXPECT_EQ(j["page"]["unit"], "mm");
  EXPECT_EQ(j["page"]["width"].get<double>(), 60.0);
  EXPECT_DOUBLE_EQ(j["page"]["image_px_per_mm"].get<double>(), kW / 60.0);
  EXPECT_EQ(j["dot_min"]["length"], "0.5mm");
  EXPECT_DOUBLE_EQ(j["dot_min"]["image_px"].get<double>(), 0.5 * kW / 60.0);
  EXPECT_DOUBLE_EQ(j["dot_max"]["image_px"].get<double>(), 2.0 * kW / 60.0);
  EXPECT_TRUE(j.contains("ink_residual"));
  // The bounds set the size range: largest / smallest radius 4 = 2mm / 0.5mm.
  EXPECT_DOUBLE_EQ(j["max_size_ratio"].get<double>(), 4.0);
}

TEST(StipplePageCli, PenDrawsOneWidthAndItsCountMatchesTheTone) {
  const std::string dir = test::temp_dir("stipple-page-pen");
  const std::string img = write_image(dir);
  const auto r = test::run_cli("stipple " + img + " --size 40mm --pen 0.5mm -o " + dir +
                               "/p.svg --report " + dir + "/r.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string svg = test::read_file(dir + "/p.svg");
  const SvgHeader h = header(svg);
  EXPECT_EQ(h.width, 40.0);
  EXPECT_EQ(h.width_unit, "mm");
  const double mm_per_user_unit = h.width / h.vb[2];
  const std::vector<double> rs = radii(svg);
  ASSERT_GT(rs.size(), 100u);
  for (double rad : rs) EXPECT_NEAR(2 * rad * mm_per_user_unit, 0.5, 1e-3 * 2 * mm_per_user_unit);
  const auto j = test::read_json(dir + "/r.json");
  EXPECT_EQ(j["dots"], "uniform");
  EXPECT_EQ(j["pen"]["length"], "0.5mm");
  EXPECT_DOUBLE_EQ(j["pen"]["image_px"].get<double>(), 0.5 * kW / 40.0);
  EXPECT_EQ(j["n"].get<std::size_t>(), rs.size());
  const int runs = j["pen_n_iterations"].get<int>();
  EXPECT_GE(runs, 1);
  EXPECT_LE(runs, 4);
  // The tone on paper: the 4× render's mean ink (within 2 % of the disks' union, see
  // StipplePage tests) within 3 % of the image's mean darkness; the 1× render reads lighter.
  const double ink = j["mean_ink_fine"].get<double>(), dark = j["mean_darkness"].get<double>();
  EXPECT_NEAR(ink / dark, 1.0, 0.03);
  EXPECT_NEAR(j["ink_residual"].get<double>(), ink / dark - 1, 1e-12);
  EXPECT_LT(j["mean_ink"].get<double>(), ink);
  // An independent oracle: librsvg's render of the SVG at 4× holds that ink too.
  if (test::on_path("rsvg-convert")) {
    const std::string cmd = "rsvg-convert -b white -w " + std::to_string(4 * kW) + " '" + dir +
                            "/p.svg' -o '" + dir + "/p4.png' 2>'" + dir + "/rsvg.txt'";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << test::read_file(dir + "/rsvg.txt");
    const Raster g = io::load_image(dir + "/p4.png", io::ImageChannels::Grey);
    ASSERT_EQ(g.width, 4 * kW);
    double sum = 0;
    for (const float v : g.data) sum += 1 - v;
    EXPECT_NEAR(sum / double(g.data.size()) / dark, 1.0, 0.04);
  }

  // An explicit -n keeps N; the mismatch is reported (few dots: far too light).
  const auto few = test::run_cli("stipple " + img + " --size 40mm --pen 0.5mm -n 200 -o " + dir +
                                 "/f.svg --report " + dir + "/f.json");
  ASSERT_EQ(few.exit_code, 0) << few.err;
  const auto jf = test::read_json(dir + "/f.json");
  EXPECT_EQ(jf["n"].get<std::size_t>(), 200u);
  EXPECT_FALSE(jf.contains("pen_n_iterations"));
  EXPECT_LT(jf["ink_residual"].get<double>(), -0.5);
  EXPECT_NE(few.err.find("misses the image's mean darkness"), std::string::npos) << few.err;
}

TEST(StipplePageCli, SizeInPixelsSetsThePngAndTheDefaultPageIsUnchanged) {
  const std::string dir = test::temp_dir("stipple-page-px");
  const std::string img = write_image(dir);
  ASSERT_EQ(test::run_cli("stipple " + img + " -n 300 --size 240px -o " + dir + "/a.svg").exit_code,
            0);
  const SvgHeader h = header(test::read_file(dir + "/a.svg"));
  EXPECT_EQ(h.width, 240.0);
  EXPECT_EQ(h.height, 160.0);
  EXPECT_EQ(h.width_unit, "");
  // The PNG's IHDR: 240 × 160 (--size 240px and no --scale: the page's pixels).
  auto png_size = [](const std::string& png) {
    auto be = [&](std::size_t at) {
      return (std::uint32_t(std::uint8_t(png[at])) << 24) |
             (std::uint32_t(std::uint8_t(png[at + 1])) << 16) |
             (std::uint32_t(std::uint8_t(png[at + 2])) << 8) | std::uint8_t(png[at + 3]);
    };
    return std::pair{be(16), be(20)};
  };
  EXPECT_EQ(png_size(test::read_file(dir + "/a.png")),
            (std::pair<std::uint32_t, std::uint32_t>(240, 160)));
  // --scale wins over the page.
  ASSERT_EQ(test::run_cli("stipple " + img + " -n 300 --size 240px --scale 1 -o " + dir + "/b.svg")
                .exit_code,
            0);
  EXPECT_EQ(png_size(test::read_file(dir + "/b.png")),
            (std::pair<std::uint32_t, std::uint32_t>(kW, kH)));
  // 200mm: the header round trip of the issue (width exact, height by the aspect).
  ASSERT_EQ(test::run_cli("stipple " + img + " -n 300 --size 200mm -o " + dir + "/d.svg").exit_code,
            0);
  const SvgHeader mm = header(test::read_file(dir + "/d.svg"));
  EXPECT_EQ(mm.width, 200.0);
  EXPECT_NEAR(mm.height, 200.0 * kH / kW, 1e-9 * 200.0 * kH / kW);
  EXPECT_EQ(mm.height_unit, "mm");
  EXPECT_EQ(mm.vb[2], kW);
  EXPECT_EQ(mm.vb[3], kH);
  // Without --size: the header of old, and the dots the same as on a physical page.
  ASSERT_EQ(test::run_cli("stipple " + img + " -n 300 -o " + dir + "/c.svg").exit_code, 0);
  const std::string plain = test::read_file(dir + "/c.svg"),
                    paged = test::read_file(dir + "/a.svg");
  EXPECT_NE(plain.find("width=\"120\" height=\"80\" viewBox=\"0 0 120 80\">"), std::string::npos);
  EXPECT_EQ(plain.substr(plain.find("<rect")), paged.substr(paged.find("<rect")));
}

TEST(StipplePageCli, BadLengthsAreRefusedBeforeAnythingIsWritten) {
  const std::string dir = test::temp_dir("stipple-page-bad");
  const std::string img = write_image(dir);
  struct Case {
    const char* args;
    const char* names;
  };
  for (const Case& c :
       {Case{"--size 8ft", "--size '8ft'"}, Case{"--size=-3mm", "--size '-3mm'"},
        Case{"--size 0", "--size '0'"},
        Case{"--dot-min 2mm --dot-max 1mm", "--dot-min 2mm is larger than --dot-max"},
        Case{"--pen 0.3mm --dots variable", "--pen 0.3mm"},
        Case{"--pen 0.3mm --dot-max 1mm", "--dot-max"},
        Case{"--dots uniform --dot-min 1mm", "--dot-min has no effect"}, Case{"--pen 0.3in", ""}}) {
    const bool ok = std::string(c.names).empty();
    const auto r = test::run_cli("stipple " + img + " -n 300 " + c.args + " -o " + dir + "/o.svg");
    if (ok) {  // a sane pen in inches is fine (a control for the cases above)
      EXPECT_EQ(r.exit_code, 0) << c.args << ": " << r.err;
      std::filesystem::remove(dir + "/o.svg"), std::filesystem::remove(dir + "/o.png");
      continue;
    }
    EXPECT_NE(r.exit_code, 0) << c.args;
    EXPECT_NE(r.err.find(c.names), std::string::npos) << c.args << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << c.args << ": " << r.err;
    EXPECT_FALSE(test::file_exists(dir + "/o.svg")) << c.args;
    EXPECT_FALSE(test::file_exists(dir + "/o.png")) << c.args;
  }
}

}  // namespace bbn
