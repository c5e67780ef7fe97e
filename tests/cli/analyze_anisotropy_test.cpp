// bbn analyze --dda-variant anisotropic --anisotropy SPEC (issue 18): the field's refusals, and
// end to end: samples thrown with a constant stretch are anisotropic under the uniform DDA and
// isotropic under the anisotropic DDA with the same field.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "support/helpers.hpp"

namespace bbn {
namespace {

TEST(AnalyzeAnisotropy, MissingOrUselessFieldIsRefused) {
  const std::string dir = test::temp_dir("an-aniso-refused");
  ASSERT_EQ(test::run_cli("sample --domain torus -n 200 -o " + dir + "/p.csv").exit_code, 0);
  const std::string p = "analyze " + dir + "/p.csv --domain torus ";
  test::expect_refused(p + "--dda " + dir + "/d.png --dda-variant anisotropic",
                       "--dda-variant anisotropic needs --anisotropy");
  test::expect_refused(p + "--anisotropy constant:2", "--anisotropy has no effect without --dda");
  test::expect_refused(p + "--dda " + dir + "/d.png --dda-variant uniform --anisotropy constant:2",
                       "--anisotropy has no effect");
  test::expect_refused(p + "--dda " + dir + "/d.png --anisotropy wobbly:2",
                       "--anisotropy 'wobbly:2'");
}

TEST(AnalyzeAnisotropy, StretchedSamplesAreIsotropicUnderTheirField) {
  const std::string dir = test::temp_dir("an-aniso");
  ASSERT_EQ(test::run_cli("sample --domain torus -n 3000 --sigma-v inf --seed 4 --anisotropy "
                          "constant:3:30 -o " +
                          dir + "/p.csv")
                .exit_code,
            0);
  const std::string p = "analyze " + dir + "/p.csv --domain torus --sigma-v inf --dda " + dir +
                        "/d.png --dda-resolution 81 --report ";
  ASSERT_EQ(test::run_cli(p + dir + "/u.json --dda-variant uniform").exit_code, 0);
  const auto r = test::run_cli(p + dir + "/a.json --anisotropy constant:3:30");  // auto
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json u = test::read_json(dir + "/u.json"), a = test::read_json(dir + "/a.json");
  EXPECT_EQ(a["dda_variant"], "anisotropic");
  EXPECT_TRUE(a.contains("anisotropy"));
  EXPECT_FALSE(u.contains("anisotropy"));
  // E(λ) of J̇ = R diag(√3, 1/√3) Rᵀ: (√3 + 1/√3)/2.
  EXPECT_NEAR(a["dda_mean_eigenvalue"].get<double>(), (std::sqrt(3.0) + 1 / std::sqrt(3.0)) / 2,
              1e-5);
  EXPECT_GT(u["dda_anisotropy_db_mean"].get<double>(),
            a["dda_anisotropy_db_mean"].get<double>() + 4.0);
}

}  // namespace
}  // namespace bbn
