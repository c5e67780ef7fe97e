// `bbn render` end to end, and '-' as standard input and output in real pipes (bbn stipple, bbn
// compare, bbn render). Oracles: bbn stipple's own SVG and PNG bytes (a stipple points file drawn
// again), the file-path run of the same command (a pipe), and hand-placed points checked pixel by
// pixel in the decoded PNG and attribute by attribute in the SVG.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <regex>
#include <string>
#include <vector>

#include "bbn/io/image.hpp"
#include "support/helpers.hpp"

namespace bbn {

namespace {

// Runs `pipeline` through /bin/sh in `dir`, with BBN standing for the CLI; returns the exit code
// (stderr goes to dir/err, standard output not redirected in the pipeline to dir/log).
int shell(const std::string& dir, const std::string& pipeline) {
  const std::string cmd = "cd " + dir + " && BBN=" + BBN_CLI + " && (" + pipeline + ") 2>err >log";
  const int status = std::system(cmd.c_str());  // /bin/sh -c
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128;
}

struct Circle {
  double cx, cy, r;
};
std::vector<Circle> circles(const std::string& svg) {
  std::vector<Circle> out;
  const std::regex re(R"re(<circle cx="([0-9.]+)" cy="([0-9.]+)" r="([0-9.]+)")re");
  for (auto it = std::sregex_iterator(svg.begin(), svg.end(), re); it != std::sregex_iterator();
       ++it)
    out.push_back({std::stod((*it)[1]), std::stod((*it)[2]), std::stod((*it)[3])});
  return out;
}

Raster png(const std::string& path) {
  return io::decode_image(test::read_file(path), path, io::ImageChannels::Grey);
}

}  // namespace

// The oracle: bbn stipple's SVG and PNG; its points file drawn by bbn render must be those bytes.
TEST(RenderCli, StipplePointsFileDrawsStipplesSameBytes) {
  const std::string dir = test::temp_dir("render-same");
  const std::string cam = test::source_path("data/camera.png");
  const std::string coffee = test::source_path("data/coffee.png");
  struct Case {
    std::string name, args;
  };
  const std::string small = " --max-pixels 40000 --downscale";  // about 200 × 200: quick
  for (const Case& c : {Case{"grey", cam + " -n 1500 --seed 3" + small},
                        Case{"colour", coffee + " -n 1500 --color --feature rgb" + small},
                        Case{"uniform", cam + " -n 800 --dots uniform" + small}}) {
    const std::string s = dir + "/" + c.name;
    auto r = test::run_cli("stipple " + c.args + " -o " + s + ".svg --points " + s + ".csv");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    for (const char* ext : {".svg", ".png"}) {
      r = test::run_cli("render " + s + ".csv -o " + s + ".again" + ext);
      ASSERT_EQ(r.exit_code, 0) << r.err;
      EXPECT_EQ(r.out, s + ".again" + ext + "\n");
      EXPECT_TRUE(test::read_file(s + ext) == test::read_file(s + ".again" + ext))
          << c.name << ext << " differs";
    }
  }
  // Without its size columns the file needs --domain: the image itself, or its W×H.
  const std::string s = dir + "/grey";
  std::string csv = test::read_file(s + ".csv"), cut;
  for (std::size_t b = 0; b < csv.size();) {
    const std::size_t e = csv.find('\n', b);
    std::string line = csv.substr(b, e - b);
    line = line.substr(0, line.rfind(','));
    cut += line.substr(0, line.rfind(',')) + "\n";
    b = e + 1;
  }
  ASSERT_EQ(cut.find("image_"), std::string::npos);
  test::write_bytes(dir + "/cut.csv", cut);
  std::smatch m;
  const std::string svg = test::read_file(s + ".svg");
  ASSERT_TRUE(std::regex_search(svg, m, std::regex(R"re(viewBox="0 0 ([0-9]+) ([0-9]+)")re")));
  for (const std::string& domain :
       {"image:" + cam + small, cam + small, std::string(m[1]) + "x" + std::string(m[2])}) {
    const auto r =
        test::run_cli("render " + dir + "/cut.csv --domain " + domain + " -o " + dir + "/cut.png");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_TRUE(test::read_file(s + ".png") == test::read_file(dir + "/cut.png")) << domain;
  }
}

// Hand-placed points on the unit square: the scatter's circles sit at x·size, y·size with the
// default radius, and the PNG is dark exactly there.
TEST(RenderCli, ScatterPutsEachPointWhereItIs) {
  const std::string dir = test::temp_dir("render-scatter");
  const std::vector<std::pair<double, double>> pts = {
      {0.25, 0.25}, {0.75, 0.5}, {0.5, 0.875}, {0.1, 0.9}};
  std::string csv = "x,y,v0\n";
  for (auto [x, y] : pts) csv += std::to_string(x) + "," + std::to_string(y) + ",0.5\n";
  test::write_bytes(dir + "/p.csv", csv);
  auto r = test::run_cli("render " + dir + "/p.csv --size 64 -o " + dir + "/p.svg");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto cs = circles(test::read_file(dir + "/p.svg"));
  ASSERT_EQ(cs.size(), pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) {
    EXPECT_NEAR(cs[i].cx, pts[i].first * 64, 1e-3);
    EXPECT_NEAR(cs[i].cy, pts[i].second * 64, 1e-3);
    EXPECT_NEAR(cs[i].r, 1.0, 1e-3);
  }
  r = test::run_cli("render " + dir + "/p.csv --size 64 --dot-radius 3 -o " + dir + "/p.png");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Raster img = png(dir + "/p.png");
  ASSERT_EQ(img.width, 64);
  ASSERT_EQ(img.height, 64);
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) {
      double d = 1e9;  // distance of the pixel centre to the nearest point, in pixels
      for (auto [px, py] : pts) d = std::min(d, std::hypot(x + 0.5 - px * 64, y + 0.5 - py * 64));
      if (d < 2.0) {
        EXPECT_LT(img.at(x, y), 0.05f) << x << "," << y;
      } else if (d > 4.5) {
        EXPECT_GT(img.at(x, y), 0.99f) << x << "," << y;
      }
    }
}

// Positions beyond the unit square: the extent from the origin at its aspect (pixel coordinates
// of another tool), or --domain WxH.
TEST(RenderCli, InfersTheExtentOrTakesTheDomain) {
  const std::string dir = test::temp_dir("render-extent");
  test::write_bytes(dir + "/p.csv", "x,y\n10,20\n200,100\n150,5\n");
  auto r = test::run_cli("render " + dir + "/p.csv --size 400 -o " + dir + "/p.svg");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string svg = test::read_file(dir + "/p.svg");
  EXPECT_NE(svg.find("viewBox=\"0 0 400 200\""), std::string::npos) << svg.substr(0, 200);
  const auto cs = circles(svg);
  ASSERT_EQ(cs.size(), 3u);
  EXPECT_NEAR(cs[1].cx, 400, 1e-3);  // (200, 100) is the far corner
  EXPECT_NEAR(cs[1].cy, 200, 1e-3);
  EXPECT_NEAR(cs[0].cx, 20, 1e-3);
  r = test::run_cli("render " + dir + "/p.csv --domain 300x100 -o " + dir + "/q.png");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Raster img = png(dir + "/q.png");
  EXPECT_EQ(img.width, 300);
  EXPECT_EQ(img.height, 100);
}

// A file with its image's size (200 × 100): positions are normalised by 1/√(W·H); --size 400
// doubles the picture, the centres and the radii.
TEST(RenderCli, SizeRescalesTheImageGrid) {
  const std::string dir = test::temp_dir("render-size");
  const double px = 1.0 / std::sqrt(200.0 * 100.0);
  char csv[256];
  std::snprintf(csv, sizeof csv,
                "x,y,dot_radius_px,image_width_px,image_height_px\n%.17g,%.17g,1.5,200,100\n"
                "%.17g,%.17g,3,200,100\n",
                50 * px, 20 * px, 150 * px, 90 * px);
  test::write_bytes(dir + "/p.csv", csv);
  auto r = test::run_cli("render " + dir + "/p.csv -o " + dir + "/a.svg");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::string svg = test::read_file(dir + "/a.svg");
  EXPECT_NE(svg.find("viewBox=\"0 0 200 100\""), std::string::npos);
  auto cs = circles(svg);
  ASSERT_EQ(cs.size(), 2u);
  EXPECT_NEAR(cs[0].cx, 50, 1e-3);
  EXPECT_NEAR(cs[0].cy, 20, 1e-3);
  EXPECT_NEAR(cs[0].r, 1.5, 1e-3);
  r = test::run_cli("render " + dir + "/p.csv --size 400 -o " + dir + "/b.svg");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  svg = test::read_file(dir + "/b.svg");
  EXPECT_NE(svg.find("viewBox=\"0 0 400 200\""), std::string::npos);
  cs = circles(svg);
  ASSERT_EQ(cs.size(), 2u);
  EXPECT_NEAR(cs[1].cx, 300, 1e-3);
  EXPECT_NEAR(cs[1].cy, 180, 1e-3);
  EXPECT_NEAR(cs[1].r, 6, 1e-3);
  // A physical --size is the SVG's page (as bbn stipple's): the pixels stay, the page is 80 mm.
  r = test::run_cli("render " + dir + "/p.csv --size 80mm -o " + dir + "/c.svg");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  svg = test::read_file(dir + "/c.svg");
  EXPECT_NE(svg.find("width=\"80mm\" height=\"40mm\" viewBox=\"0 0 200 100\""), std::string::npos);
  r = test::run_cli("render " + dir + "/p.csv --size 80mm -o " + dir + "/c.png");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("a PNG takes --size in pixels"), std::string::npos) << r.err;
}

// Bad input: one line on stderr, exit 1, nothing written.
TEST(RenderCli, BadInputIsOneLineAndWritesNothing) {
  const std::string dir = test::temp_dir("render-bad");
  struct Case {
    std::string name, csv, args, says;
  };
  const std::vector<Case> cases = {
      {"missing", "", "", "no such file"},
      {"noxy", "a,b\n1,2\n", "", "must name columns x and y"},
      {"nan", "x,y\n0.5,nan\n", "", "not a finite number"},
      {"empty", "", "", "is empty"},
      {"header", "x,y\n", "", "no samples"},
      {"negative", "x,y,dot_radius_px\n0.5,0.5,-1\n", "", "radius must be 0 or more"},
      {"colour", "x,y,dot_radius_px,dot_red\n0.5,0.5,1,0.2\n", "", "not all three"},
      {"bright", "x,y,dot_radius_px,dot_red,dot_green,dot_blue\n0.5,0.5,1,2,0,0\n", "",
       "colours are in [0, 1]"},
      {"noradius", "x,y\n0.5,0.5\n", "--dots stipple", "--dot-radius"},
      {"z", "x,y,z\n0.5,0.5,0.5\n", "", "z column"},
      {"size", "x,y,image_width_px,image_height_px\n0.5,0.5,10,10\n0.2,0.2,11,10\n", "",
       "changes from line to line"},
  };
  for (const Case& c : cases) {
    const std::string in = dir + "/" + c.name + ".csv";
    if (c.name != "missing") test::write_bytes(in, c.csv);
    const std::string out = dir + "/" + c.name + ".svg";
    const std::string o = c.args.find("-o ") == std::string::npos ? " -o " + out : "";
    const auto r = test::run_cli("render " + in + " " + c.args + o);
    EXPECT_EQ(r.exit_code, 1) << c.name;
    EXPECT_NE(r.err.find(c.says), std::string::npos) << c.name << ": " << r.err;
    EXPECT_EQ(test::count_lines(r.err), 1) << c.name << ": " << r.err;
    EXPECT_TRUE(r.out.empty()) << c.name;
    EXPECT_FALSE(test::file_exists(out)) << c.name;
  }
}

TEST(RenderCli, BadOptionsAreOneLineAndWriteNothing) {
  const std::string dir = test::temp_dir("render-bad-options");
  test::write_bytes(dir + "/p.csv", "x,y\n0.5,0.5\n");
  for (auto [args, says] :
       {std::pair<std::string, std::string>{"--dots blobs -o OUT.svg", "use stipple or scatter"},
        {"-o OUT.csv", "SVG or PNG"},
        {"--format png -o OUT.svg", "contradicts"},
        {"--domain 0x5 -o OUT.svg", "whole numbers from 1"}}) {
    args = std::regex_replace(args, std::regex("OUT"), dir + "/out");
    const auto r = test::run_cli("render " + dir + "/p.csv " + args);
    EXPECT_EQ(r.exit_code, 1) << args;
    EXPECT_NE(r.err.find(says), std::string::npos) << args << ": " << r.err;
    EXPECT_EQ(test::count_lines(r.err), 1) << r.err;
    EXPECT_FALSE(test::file_exists(dir + "/out.svg")) << args;
    EXPECT_FALSE(test::file_exists(dir + "/out.csv")) << args;
  }
}

// '-' in a real pipe through /bin/sh: the image from standard input and the SVG to standard
// output give the bytes of the file-path run, and nothing else reaches standard output.
TEST(Pipes, StippleReadsStandardInputAndWritesStandardOutput) {
  const std::string dir = test::temp_dir("pipe-stipple");
  const std::string cam = test::source_path("data/camera.png");
  ASSERT_EQ(shell(dir, "$BBN stipple " + cam + " -n 2000 -o file.svg --report file.json"), 0)
      << test::read_file(dir + "/err");
  ASSERT_EQ(shell(dir, "cat " + cam + " | $BBN stipple - -n 2000 -o - > out.svg"), 0)
      << test::read_file(dir + "/err");
  EXPECT_TRUE(test::read_file(dir + "/file.svg") == test::read_file(dir + "/out.svg"));
  EXPECT_TRUE(test::read_file(dir + "/err").empty()) << test::read_file(dir + "/err");
  // The report on standard output, the SVG into a file; the report names the image "-".
  ASSERT_EQ(shell(dir, "cat " + cam + " | $BBN stipple - -n 2000 --svg s.svg --report - > r.json"),
            0)
      << test::read_file(dir + "/err");
  EXPECT_TRUE(test::read_file(dir + "/file.svg") == test::read_file(dir + "/s.svg"));
  const auto j = test::read_json(dir + "/r.json");
  EXPECT_EQ(j["image"], "-");
  EXPECT_EQ(j["tone_psnr"], test::read_json(dir + "/file.json")["tone_psnr"]);
  // An image from standard input needs -o (nothing to name the outputs after); an empty one is
  // refused by name.
  auto r = test::run_cli("stipple - -n 100");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("-o"), std::string::npos) << r.err;
  r = test::run_cli("stipple - -n 100 -o " + dir + "/e.svg");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("image 'standard input' is empty"), std::string::npos) << r.err;
  EXPECT_FALSE(test::file_exists(dir + "/e.svg"));
}

TEST(Pipes, RenderAndCompareReadStandardInput) {
  const std::string dir = test::temp_dir("pipe-render");
  const std::string cam = test::source_path("data/camera.png");
  ASSERT_EQ(shell(dir, "$BBN stipple " + cam + " -n 1000 -o s.svg --points s.csv"), 0)
      << test::read_file(dir + "/err");
  ASSERT_EQ(shell(dir, "cat s.csv | $BBN render - -o - > r.svg"), 0)
      << test::read_file(dir + "/err");
  EXPECT_TRUE(test::read_file(dir + "/s.svg") == test::read_file(dir + "/r.svg"));
  ASSERT_EQ(shell(dir, "cat s.csv | $BBN render - -o - --format png | cat > r.png"), 0)
      << test::read_file(dir + "/err");
  EXPECT_TRUE(test::read_file(dir + "/s.png") == test::read_file(dir + "/r.png"));
  ASSERT_EQ(shell(dir, "$BBN compare " + cam + " -n 300 --panel 64 -o file.png"), 0)
      << test::read_file(dir + "/err");
  ASSERT_EQ(shell(dir, "cat " + cam + " | $BBN compare - -n 300 --panel 64 -o - > out.png"), 0)
      << test::read_file(dir + "/err");
  EXPECT_TRUE(test::read_file(dir + "/file.png") == test::read_file(dir + "/out.png"));
}

// The default sheet: adaptive (the mean-conflict sampler under the default rule) is left out,
// the input and three metrics fill a 2 × 2 layout; listed together, the two are one run.
TEST(CompareCli, DefaultSheetIsFullWithoutTheDuplicateRun) {
  const std::string dir = test::temp_dir("compare-sheet");
  const std::string cam = test::source_path("data/camera.png");
  auto r = test::run_cli("compare " + cam + " -n 400 --panel 100 -o " + dir + "/s.png --report " +
                         dir + "/s.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = test::read_json(dir + "/s.json");
  std::vector<std::string> names;
  for (const auto& e : j["runs"]) names.push_back(e["metric"]);
  EXPECT_EQ(names, (std::vector<std::string>{"bilateral", "mean-conflict", "min-conflict"}));
  // 2 × 2 panels of 100 px, gap 16, 4 caption lines of 7 + 4 px (font 1 below 400 px).
  const Raster sheet = png(dir + "/s.png");
  EXPECT_EQ(sheet.width, 16 + 2 * (100 + 16));
  EXPECT_EQ(sheet.height, 16 + 2 * (100 + 4 * 11 + 16));
  r = test::run_cli("compare " + cam + " -n 400 --panel 100 --metrics adaptive,mean-conflict -o " +
                    dir + "/t.png --report " + dir + "/t.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto t = test::read_json(dir + "/t.json");
  ASSERT_EQ(t["runs"].size(), 2u);
  EXPECT_EQ(t["runs"][0]["same_run_as"], "mean-conflict");
  for (const char* k : {"tone_psnr", "tone_ssim", "edge_fraction", "rho", "dot_radius_max_px"})
    EXPECT_EQ(t["runs"][0][k], t["runs"][1][k]) << k;
  // Every metric name is still accepted.
  r = test::run_cli("compare " + cam + " -n 200 --panel 32 --metrics " +
                    "bilateral,adaptive,mean-conflict,min-conflict -o " + dir + "/u.png");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Raster u = png(dir + "/u.png");
  EXPECT_EQ(u.width, 16 + 5 * (32 + 16));  // five panels: one full row
}

}  // namespace bbn
