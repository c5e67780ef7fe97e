// bbn analyze --coverage R: the report keys on a lattice whose gaps are known in closed form, and
// the refusal of bad radii.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <numbers>

#include "analysis/point_sets.hpp"
#include "bbn/io/points_csv.hpp"
#include "support/helpers.hpp"

namespace bbn {
namespace {

TEST(CoverageCli, ReportKeysOnASquareLattice) {
  // 20 × 20 lattice on the torus (a = 0.05): gaps up to a/√2 at the cell corners; r = 0.4 a
  // leaves 1 − π·0.16 of the torus uncovered, r = 0.8 a (> a/√2) none.
  const std::string dir = test::temp_dir("coverage-cli");
  const std::string pts = dir + "/grid.csv";
  io::write_points(pts, testing::grid(20, false));
  const double a = 0.05, gap = a / std::sqrt(2.0);
  for (double f : {0.8, 0.4}) {
    const std::string report = dir + "/r.json";
    const auto r = test::run_cli("analyze " + pts + " --domain torus --sigma-v inf --coverage " +
                                 std::to_string(f * a) + " --report " + report);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.out.find("maximal_gap"), std::string::npos) << r.out;
    const auto j = test::read_json(report);
    for (const char* k : {"maximal_gap", "maximal_gap_ratio", "coverage", "coverage_probes"})
      ASSERT_TRUE(j.contains(k)) << k;
    const std::size_t side = std::size_t(std::ceil(1 / (f * a / 8)));
    EXPECT_EQ(j["coverage_probes"].get<std::size_t>(), side * side);
    const double probe = 1.0 / double(side), g = j["maximal_gap"].get<double>();
    EXPECT_LE(g, gap * (1 + 1e-12));
    EXPECT_GE(g, gap - std::sqrt(2.0) * probe);
    EXPECT_NEAR(j["maximal_gap_ratio"].get<double>(), g / (f * a), 1e-9);
    const double expected = f > 0.5 ? 1.0 : std::numbers::pi * 0.16;
    EXPECT_NEAR(j["coverage"].get<double>(), expected, 0.005) << f;
  }
}

TEST(CoverageCli, BadRadiusRefused) {
  const std::string dir = test::temp_dir("coverage-cli-bad");
  const std::string pts = dir + "/pd.csv";
  io::write_points(pts, testing::white_noise(50, 2));
  for (const char* r : {"0", "nan"})
    test::expect_refused("analyze " + pts + " --domain torus --coverage " + r,
                         "--coverage must be a positive conflict radius");
  test::expect_refused("analyze " + pts + " --domain torus --coverage 1e-6", "more than 2e+08");
  // Checked before the file is read: surface samples have no planar probes.
  test::expect_refused("analyze " + dir + "/samples.ply --coverage 0.01",
                       "--coverage is a planar measure");
}

}  // namespace
}  // namespace bbn
