// bbn analyze end to end: the flags, the outputs and the report keys.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "analysis/point_sets.hpp"
#include "bbn/io/points_csv.hpp"

namespace bbn {
namespace {

TEST(AnalysisCli, WritesPicturesRadialCsvAndReport) {
  const auto dir = std::filesystem::temp_directory_path() / "bbn_analysis_cli_test";
  std::filesystem::create_directories(dir);
  const std::string pts = (dir / "pd.csv").string();
  io::write_points(pts, testing::poisson_disk(0.02, 3));
  const std::string out = dir.string();
  const std::string cmd = std::string(BBN_CLI) + " analyze " + pts +
                          " --domain torus --sigma-v inf" + " --spectrum " + out + "/s.png --dda " +
                          out + "/d.png --radial " + out + "/r.csv --overview " + out +
                          "/o.png --report " + out + "/r.json > /dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  for (const char* f : {"s.png", "d.png", "o.png", "r.csv", "r_mean.png", "r_anisotropy.png",
                        "r_dda.csv", "r_dda_mean.png", "r_dda_anisotropy.png"})
    EXPECT_TRUE(std::filesystem::exists(dir / f)) << f;
  std::ifstream csv(dir / "r.csv"), dcsv(dir / "r_dda.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header, "frequency,mean,anisotropy_db");
  std::getline(dcsv, header);
  EXPECT_EQ(header, "distance,mean,anisotropy_db");
  const auto j = nlohmann::json::parse(std::ifstream(dir / "r.json"));
  for (const char* k : {"rho", "rho_mean_nn", "radial_peak_frequency", "anisotropy_db_mean",
                        "dda_radial_peak_distance", "dda_anisotropy_db_mean"})
    EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_GT(j["radial_peak_frequency"].get<double>(), 20);  // the blue-noise ring, not DC
  EXPECT_EQ(j["dda_variant"], "uniform");
  // Bad input: one clear line, non-zero exit.
  const std::string bad = std::string(BBN_CLI) + " analyze " + pts + " --dda " + out +
                          "/x.png --dda-resolution 100 2> " + out + "/err.txt > /dev/null";
  EXPECT_NE(std::system(bad.c_str()), 0);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace bbn
