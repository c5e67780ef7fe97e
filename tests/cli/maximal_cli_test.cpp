// `bbn sample --maximal` / `--maximal-target` and `bbn stipple --maximal` (issue 19): the refused
// combinations (one stderr line, non-zero exit) and the report's keys, the gap and coverage
// measured by analysis/coverage.hpp.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "support/helpers.hpp"

namespace bbn {

namespace {
const std::string kDir = test::temp_dir("maximal-cli");
const std::string kOut = " -o " + kDir + "/p.csv";
}  // namespace

TEST(MaximalCli, RefusesNAndMissingRadius) {
  test::expect_refused("sample --domain torus --sigma-v inf --maximal -n 100 --radius 0.05" + kOut,
                       "--maximal makes N an output: give --radius or --maximal-target, not -n");
  test::expect_refused("sample --domain torus --maximal-target 500 -n 100" + kOut,
                       "--maximal makes N an output");
  test::expect_refused("sample --domain torus --maximal" + kOut, "--maximal needs --radius");
  test::expect_refused("sample --domain torus --maximal-target 500 --radius 0.05" + kOut,
                       "give --radius or --maximal-target");
  test::expect_refused("sample --domain torus --maximal --radius 0.05 --relax lloyd" + kOut,
                       "--maximal is not with --init or --relax");
  test::expect_refused("sample --domain torus -n 100 --maximal-resolution 0.1" + kOut,
                       "--maximal-resolution");
  test::expect_refused("stipple " + test::source_path("data/camera.png") +
                           " -n 100 --maximal --relax lloyd -o " + kDir + "/s.svg",
                       "--maximal is not with --relax");
}

TEST(MaximalCli, ReportsGapAndCoverage) {
  const std::string rep = kDir + "/r.json";
  const auto r = test::run_cli("sample --domain torus --sigma-v inf --maximal --radius 0.06" +
                               kOut + " --report " + rep);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = test::read_json(rep);
  EXPECT_TRUE(j["maximal"].get<bool>());
  EXPECT_DOUBLE_EQ(j["maximal_resolution"].get<double>(), 0.06 / 16);
  EXPECT_EQ(j["conflicts"].get<int>(), 0);
  // Every probe within r + h·√2/2 of a sample.
  EXPECT_LT(j["maximal_gap"].get<double>(), 0.06 * (1 + std::sqrt(0.5) / 16));
  EXPECT_GT(j["coverage"].get<double>(), 0.99);
  EXPECT_GE(j["gap_samples"].get<int>(), 0);
}

// Adaptive radii with a target count: the report's coverage evaluates r(x) at the final radius.
TEST(MaximalCli, AdaptiveTargetReports) {
  const std::string rep = kDir + "/a.json";
  const auto r = test::run_cli("sample --domain image:" + test::source_path("data/camera.png") +
                               " --importance darkness --sigma-v inf --maximal-target 1500" + kOut +
                               " --report " + rep);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = test::read_json(rep);
  EXPECT_EQ(j["conflicts"].get<int>(), 0);
  EXPECT_GT(j["coverage"].get<double>(), 0.99);
  EXPECT_LE(std::abs(j["n"].get<double>() - 1500), 15);
}

}  // namespace bbn
