// `bbn stipple --plotter SPEC` end to end: both spellings parse, bare --plotter stays the discs
// (also before the image), fills and tsp reports hold their keys and match the SVG, colour layers
// partition the dots, and bad specs fail naming --plotter with nothing written.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "support/helpers.hpp"

namespace bbn {

namespace {}  // namespace

TEST(StipplePlotCli, BothSpellingsParseAndBarePlotterStaysDiscs) {
  const std::string dir = test::temp_dir("stipple-plot-cli");
  const std::string img = test::copy_data(dir, "camera.png");
  const std::string common = " -n 600 --dots uniform --seed 3 ";
  const auto a = test::run_cli("stipple " + img + common + "--plotter fill=spiral -o " + dir +
                               "/a.svg --report " + dir + "/a.json");
  ASSERT_EQ(a.exit_code, 0) << a.err;
  const auto b = test::run_cli("stipple " + img + common + "--plotter=fill=spiral -o " + dir +
                               "/b.svg --report " + dir + "/b.json");
  ASSERT_EQ(b.exit_code, 0) << b.err;
  EXPECT_EQ(test::read_file(dir + "/a.svg"), test::read_file(dir + "/b.svg"));
  const auto j = nlohmann::json::parse(test::read_file(dir + "/a.json"));
  EXPECT_EQ(j["plotter_mode"], "spiral");
  // Default pen: 0.3 mm on the default page (96 CSS px per inch, one per image pixel).
  EXPECT_NEAR(j["pen_width_px"].get<double>(), 0.3 / 25.4 * 96, 1e-9);
  for (const char* k : {"pen_down_length", "pen_down_length_mm", "pen_up_length",
                        "pen_up_length_mm", "plot_seconds_estimate", "path_length", "pen_lifts"})
    EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_NEAR(j["pen_down_length_mm"].get<double>(), j["pen_down_length"].get<double>() * 25.4 / 96,
              1e-6);
  EXPECT_EQ(j["pen_lifts"], 600);
  const std::string svg = test::read_file(dir + "/a.svg");
  EXPECT_EQ(test::count(svg, "<path "), 600u);
  EXPECT_EQ(test::count(svg, "<circle"), 0u);
  // Bare --plotter: discs in pen order, as before; also when the image follows it.
  const auto c = test::run_cli("stipple " + img + common + "--plotter -o " + dir +
                               "/c.svg --report " + dir + "/c.json");
  ASSERT_EQ(c.exit_code, 0) << c.err;
  const auto d = test::run_cli("stipple --plotter " + img + common + "-o " + dir + "/d.svg");
  ASSERT_EQ(d.exit_code, 0) << d.err;
  const std::string circles = test::read_file(dir + "/c.svg");
  EXPECT_EQ(circles, test::read_file(dir + "/d.svg"));
  EXPECT_EQ(test::count(circles, "<circle"), 600u);
  EXPECT_EQ(test::count(circles, "<path"), 0u);
  const auto jc = nlohmann::json::parse(test::read_file(dir + "/c.json"));
  EXPECT_EQ(jc["plotter_mode"], "circles");
  EXPECT_GT(jc["path_length"].get<double>(), 0.0);
}

TEST(StipplePlotCli, TspReportMatchesTheLine) {
  const std::string dir = test::temp_dir("stipple-plot-tsp");
  const std::string img = test::copy_data(dir, "camera.png");
  const auto r = test::run_cli("stipple " + img + " -n 1500 --plotter tsp,pen=0.5mm -o " + dir +
                               "/t.svg --report " + dir + "/t.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(test::read_file(dir + "/t.json"));
  const auto paths = test::svg_paths(test::read_file(dir + "/t.svg"));
  ASSERT_EQ(paths.size(), 1u);
  ASSERT_EQ(paths[0].size(), 2u * 1500);
  double len = 0;
  for (std::size_t k = 2; k < paths[0].size(); k += 2)
    len += std::hypot(paths[0][k] - paths[0][k - 2], paths[0][k + 1] - paths[0][k - 1]);
  EXPECT_NEAR(j["tsp_length"].get<double>(), len, 1e-4 * len);
  EXPECT_NEAR(j["tsp_length_mm"].get<double>(), len * 25.4 / 96, 1e-4 * len);
  EXPECT_NEAR(j["pen_width_px"].get<double>(), 0.5 / 25.4 * 96, 1e-9);
  EXPECT_EQ(j["plotter_mode"], "tsp");
}

TEST(StipplePlotCli, ColourLayersPartitionTheDots) {
  const std::string dir = test::temp_dir("stipple-plot-layers");
  const std::string img = test::copy_data(dir, "coffee.png");
  const auto r = test::run_cli("stipple " + img +
                               " -n 2000 --feature rgb --color --plotter fill=hatch,pens=3 -o " +
                               dir + "/l.svg --report " + dir + "/l.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string svg = test::read_file(dir + "/l.svg");
  const auto j = nlohmann::json::parse(test::read_file(dir + "/l.json"));
  ASSERT_EQ(j["plotter_layers"].size(), 3u);
  std::size_t dots = 0;
  for (const auto& l : j["plotter_layers"]) dots += l["dots"].get<std::size_t>();
  EXPECT_EQ(dots, 2000u);
  EXPECT_EQ(test::count(svg, "<g inkscape:groupmode=\"layer\" inkscape:label=\""), 3u);
  EXPECT_EQ(test::count(svg, "xmlns:inkscape="), 1u);
  EXPECT_EQ(test::count(svg, "<path "), 2000u);
  // Every layer's <path>s sit between its <g> and </g>.
  std::size_t from = 0;
  for (const auto& l : j["plotter_layers"]) {
    const std::size_t g = svg.find("<g ", from), end = svg.find("</g>", g);
    ASSERT_NE(end, std::string::npos);
    EXPECT_EQ(test::count(svg.substr(g, end - g), "<path "), l["dots"].get<std::size_t>());
    from = end;
  }
  if (test::on_path("python3")) {  // well-formed XML
    const std::string cmd = "python3 -c \"import xml.etree.ElementTree as E; E.parse('" + dir +
                            "/l.svg')\" 2>'" + dir + "/err.txt'";
    EXPECT_EQ(std::system(cmd.c_str()), 0) << test::read_file(dir + "/err.txt");
  }
}

TEST(StipplePlotCli, BadSpecsNameTheOptionAndWriteNothing) {
  const std::string dir = test::temp_dir("stipple-plot-bad");
  const std::string img = test::copy_data(dir, "camera.png");
  for (const char* spec : {"fill=zigzag", "pen=-1mm", "tsp,fill=spiral", "fill=spiral,pens=3"}) {
    const auto r = test::run_cli("stipple " + img + " -n 300 --plotter " + spec + " -o " + dir +
                                 "/x.svg --report " + dir + "/x.json");
    EXPECT_NE(r.exit_code, 0) << spec;
    EXPECT_NE(r.err.find("--plotter"), std::string::npos) << spec << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_FALSE(test::file_exists(dir + "/x.svg")) << spec;
    EXPECT_FALSE(test::file_exists(dir + "/x.json")) << spec;
  }
  const auto none = test::run_cli("stipple --plotter");
  EXPECT_NE(none.exit_code, 0);
  EXPECT_NE(none.err.find("image is required"), std::string::npos) << none.err;
}

}  // namespace bbn
