// --fit linear|quadratic, --fit-radius R and --gradient bilinear|nearest (issue 18, the paper's
// Figure 12): refused with the reason where they do nothing or are misspelt, recorded in the
// reports where they apply.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "support/helpers.hpp"

namespace bbn {
namespace {

TEST(FitOptions, BadValuesAndUselessOptionsAreRefused) {
  const std::string out = " -o " + test::temp_dir("fit-refused") + "/p.csv";
  const std::string step = "sample --domain square --feature step --resolution 32 -n 50";
  test::expect_refused(step + " --fit cubic" + out, "unknown fit order 'cubic'");
  test::expect_refused(step + " --gradient piecewise" + out, "unknown gradient lookup 'piecewise'");
  test::expect_refused(step + " --fit-radius 0" + out, "--fit-radius");
  test::expect_refused(step + " --fit-radius 33" + out, "--fit-radius");
  test::expect_refused("sample --domain square -n 50 --fit linear" + out,
                       "--fit has no effect without a feature field");
  test::expect_refused("sample --domain torus -n 50 --gradient nearest" + out,
                       "--gradient has no effect without a feature field");
}

TEST(FitOptions, ReportsRecordTheFit) {
  const std::string dir = test::temp_dir("fit-report");
  const std::string dom =
      " --domain square --feature circle --resolution 48 --fit linear --fit-radius 2 "
      "--gradient nearest";
  ASSERT_EQ(
      test::run_cli("sample -n 300 --seed 2 -o " + dir + "/p.csv --report " + dir + "/s.json" + dom)
          .exit_code,
      0);
  ASSERT_EQ(test::run_cli("analyze " + dir + "/p.csv --dda " + dir + "/d.png --dda-resolution 41 " +
                          "--report " + dir + "/a.json" + dom)
                .exit_code,
            0);
  for (const char* name : {"/s.json", "/a.json"}) {
    const nlohmann::json j = test::read_json(dir + name);
    EXPECT_EQ(j["fit"], "linear") << name;
    EXPECT_EQ(j["fit_radius"], 2) << name;
    EXPECT_EQ(j["gradient"], "nearest") << name;
  }
  // Without a feature field there is no fit to record.
  ASSERT_EQ(test::run_cli("sample --domain square -n 100 -o " + dir + "/q.csv --report " + dir +
                          "/q.json")
                .exit_code,
            0);
  EXPECT_FALSE(test::read_json(dir + "/q.json").contains("fit"));
}

}  // namespace
}  // namespace bbn
