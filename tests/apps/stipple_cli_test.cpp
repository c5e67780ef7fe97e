// `bbn stipple` and `bbn compare` end to end: options, report keys, points.csv round trip,
// determinism per seed, and clean rejection of bad images.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "bbn/io/points_csv.hpp"
#include "support/helpers.hpp"

namespace bbn {

namespace {
std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  for (std::string cell; std::getline(ss, cell, ',');) out.push_back(cell);
  return out;
}
}  // namespace

TEST(StippleCli, ReportHasTheMeasuresAndPointsCsvRoundTrips) {
  const std::string dir = test::temp_dir("stipple-cli-report");
  const std::string img = test::copy_data(dir, "coffee.png");
  const auto r = test::run_cli(
      "stipple " + img + " -n 2500 --feature rgb --color --dots variable --plotter -o " + dir +
      "/s.svg --png " + dir + "/s.png --points " + dir + "/p.csv --report " + dir + "/r.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(test::read_file(dir + "/r.json"));
  for (const char* k : {"tone_psnr", "tone_ssim", "tone_mae", "tone_sigma_px", "edge_fraction",
                        "overlap_fraction", "path_length", "rho", "dot_radius_min_px"})
    EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_EQ(j["metric"], "bilateral");
  EXPECT_EQ(j["feature"], "rgb");
  EXPECT_EQ(j["dots"], "variable");
  EXPECT_EQ(j["size_rule"], "density");  // the default for variable dots
  EXPECT_DOUBLE_EQ(j["rho_target"].get<double>(), 0.72);
  EXPECT_GT(j["tone_psnr"].get<double>(), 10.0);
  EXPECT_GT(j["path_length"].get<double>(), 0.0);
  EXPECT_LE(j["path_length"].get<double>(), j["path_length_nearest_neighbour"].get<double>());
  // points.csv: read back positions and features, then the extra columns by name.
  const SampleSet s = io::read_points(dir + "/p.csv");
  ASSERT_EQ(s.size(), 2500u);
  EXPECT_EQ(s.feature_dim, 3);
  std::ifstream csv(dir + "/p.csv");
  std::string header, row;
  std::getline(csv, header);
  const auto h = split_csv(header);
  int rad = -1, red = -1;
  for (int c = 0; c < int(h.size()); ++c)
    rad = h[c] == "dot_radius_px" ? c : rad, red = h[c] == "dot_red" ? c : red;
  ASSERT_GE(rad, 0);
  ASSERT_GE(red, 0);
  const std::string svg = test::read_file(dir + "/s.svg");
  EXPECT_EQ(test::count(svg, "<circle"), 2500u);
  EXPECT_EQ(test::count(svg, "fill=\"#"), 2500u);
  std::size_t rows = 0;
  while (std::getline(csv, row)) {
    const auto cells = split_csv(row);
    ASSERT_EQ(cells.size(), h.size());
    EXPECT_GT(std::stod(cells[rad]), 0.0);
    EXPECT_GE(std::stod(cells[red]), 0.0);
    EXPECT_LE(std::stod(cells[red]), 1.0);
    ++rows;
  }
  EXPECT_EQ(rows, 2500u);
}

TEST(StippleCli, DeterministicPerSeedAndMetricsDiffer) {
  const std::string dir = test::temp_dir("stipple-cli-seed");
  const std::string img = test::copy_data(dir, "coins.png");
  auto svg = [&](const std::string& extra, const std::string& name) {
    const auto r = test::run_cli("stipple " + img + " -n 1500 " + extra + " -o " + dir + "/" +
                                 name + ".svg --png " + dir + "/" + name + ".png");
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return test::read_file(dir + "/" + name + ".svg");
  };
  const std::string a = svg("--seed 3", "a"), b = svg("--seed 3 --threads 1", "b"),
                    c = svg("--seed 4", "c");
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  EXPECT_NE(svg("--seed 3 --metric min-conflict", "d"), a);
}

TEST(StippleCli, BadImagesAndOptionsAreRejectedCleanly) {
  const std::string dir = test::temp_dir("stipple-cli-bad");
  std::ofstream(dir + "/corrupt.png") << "\x89PNG\r\n\x1a\n this is not an image";
  std::ofstream(dir + "/empty.png");
  const std::string good = test::copy_data(dir, "coins.png");
  const std::string out =
      " -o " + dir + "/s.svg --png " + dir + "/s.png --points " + dir + "/p.csv";
  for (const std::string& args :
       {"stipple " + dir + "/corrupt.png" + out, "stipple " + dir + "/empty.png" + out,
        "stipple " + dir + "/missing.png" + out, "stipple " + dir + out,
        "stipple " + good + " --metric fancy" + out, "stipple " + good + " --dots huge" + out,
        "stipple " + good + " --feature lab" + out, "stipple " + good + " --gamma -1" + out,
        "stipple " + good + " -n 0" + out, "stipple " + good + " --rho-target 0.95" + out}) {
    const auto r = test::run_cli(args);
    EXPECT_NE(r.exit_code, 0) << args;
    EXPECT_NE(r.err.find("bbn: error: "), std::string::npos) << args << ": " << r.err;
    EXPECT_EQ(test::count(r.err, "\n"), 1u) << args << ": " << r.err;
    EXPECT_FALSE(test::file_exists(dir + "/s.svg")) << args;
    EXPECT_FALSE(test::file_exists(dir + "/s.png")) << args;
    EXPECT_FALSE(test::file_exists(dir + "/p.csv")) << args;
  }
  const auto c = test::run_cli("compare " + dir + "/corrupt.png -n 100 -o " + dir + "/sheet.png");
  EXPECT_NE(c.exit_code, 0);
  EXPECT_NE(c.err.find("bbn: error: "), std::string::npos);
  EXPECT_FALSE(test::file_exists(dir + "/sheet.png"));
}

TEST(StippleCli, CompareWritesASheetAndEveryMetricsMeasures) {
  const std::string dir = test::temp_dir("stipple-cli-compare");
  const std::string img = test::copy_data(dir, "coins.png");
  const auto r = test::run_cli("compare " + img + " -n 1500 --panel 200 -o " + dir +
                               "/sheet.png --report " + dir + "/c.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(test::file_exists(dir + "/sheet.png"));
  const auto j = nlohmann::json::parse(test::read_file(dir + "/c.json"));
  // The default list leaves adaptive out: under the default conflict rule it is mean-conflict's
  // run (issue #16; tests/cli/render_cli_test.cpp, CompareCli.*).
  ASSERT_EQ(j["runs"].size(), 3u);
  const char* names[] = {"bilateral", "mean-conflict", "min-conflict"};
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(j["runs"][k]["metric"], names[k]);
    for (const char* key :
         {"tone_psnr", "tone_ssim", "tone_mae", "edge_fraction", "overlap_fraction"})
      EXPECT_TRUE(j["runs"][k].contains(key)) << key;
  }
  EXPECT_EQ(j["runs"][1]["sigma_v"], "inf");
  // The size rules by name; a wrong one is a clean error.
  for (const char* rule : {"jacobian", "density", "fit"}) {
    const auto v =
        test::run_cli("stipple " + img + " -n 800 --dots variable --size-rule " + rule + " -o " +
                      dir + "/v.svg --png " + dir + "/v.png --report " + dir + "/v.json");
    ASSERT_EQ(v.exit_code, 0) << v.err;
    EXPECT_EQ(nlohmann::json::parse(test::read_file(dir + "/v.json"))["size_rule"], rule);
  }
  const auto bad = test::run_cli("stipple " + img + " -n 800 --dots variable --size-rule big -o " +
                                 dir + "/b.svg --png " + dir + "/b.png");
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find("size rule"), std::string::npos) << bad.err;
  const auto help = test::run_cli("--help");
  EXPECT_NE(help.out.find("compare"), std::string::npos);
}

}  // namespace bbn
