// --anisotropy on bbn sample and bbn stipple: every source runs and is reported; bad specs are
// refused with one line on stderr, a non-zero exit and nothing written.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include <nlohmann/json.hpp>

#include "bbn/io/points_csv.hpp"
#include "bbn/io/tensor_field.hpp"
#include "support/helpers.hpp"

namespace bbn {

namespace {
// J̇ = I at every pixel: (a, b, c) = (1, 0, 1).
Raster identity_field(int w, int h) {
  Raster r(w, h, 3, 1.f);
  std::fill(r.plane(1), r.plane(1) + r.pixels(), 0.f);
  return r;
}

// Refused as bad input (test::expect_refused), and nothing written.
void expect_refused(const std::string& args, const std::string& needle) {
  const std::string dir = test::temp_dir("aniso-refused");
  test::expect_refused(args + " -o " + dir + "/p.csv", needle);
  EXPECT_FALSE(test::file_exists(dir + "/p.csv")) << args;
}
// Mean |Δy| / mean |Δx| of every sample's nearest neighbour on the unit torus under the metric
// mxx Δx² + myy Δy² (brute force).
double neighbour_aspect(const SampleSet& s, double mxx, double myy) {
  double sx = 0, sy = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    double best = 1e9, bx = 0, by = 0;
    for (std::size_t j = 0; j < s.size(); ++j) {
      if (j == i) continue;
      double dx = s.positions[2 * j] - s.positions[2 * i];
      double dy = s.positions[2 * j + 1] - s.positions[2 * i + 1];
      dx -= std::round(dx), dy -= std::round(dy);
      const double d2 = mxx * dx * dx + myy * dy * dy;
      if (d2 < best) best = d2, bx = dx, by = dy;
    }
    sx += std::abs(bx), sy += std::abs(by);
  }
  return sy / sx;
}
}  // namespace

TEST(AnisotropyCli, ConstantStretchShapesTheSpacing) {
  // J̇ = R diag(√k, 1/√k) Rᵀ should map the samples to an isotropic blue-noise set: the nearest
  // neighbour under M = J̇² is then J̇⁻¹u with u isotropic, so mean |Δy| / mean |Δx| = k for θ = 0
  // (k times closer along x) and 1/k for θ = 90° (measured: 3.19, 0.335, and 1.007 for k = 1).
  // The control: isotropic samples measured under the same M give 5.1, not 3 (M's nearest
  // neighbour of an unstretched set is biased towards large Δy), so the test tells them apart.
  const std::string dir = test::temp_dir("aniso-shape");
  struct Case {
    std::string spec;
    double mxx, myy, want;
  };
  const Case cases[] = {{"constant:3", 3, 1.0 / 3, 3.0},
                        {"constant:3:90", 1.0 / 3, 3, 1.0 / 3},
                        {"constant:1", 1, 1, 1.0}};
  for (const auto& [spec, mxx, myy, want] : cases) {
    const auto r = test::run_cli("sample --domain torus -n 2000 --sigma-v inf --anisotropy " +
                                 spec + " -o " + dir + "/p.csv");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const double aspect = neighbour_aspect(io::read_points(dir + "/p.csv"), mxx, myy);
    EXPECT_NEAR(std::log(aspect), std::log(want), 0.2) << spec << ": " << aspect;
  }
  const auto r = test::run_cli("sample --domain torus -n 2000 --sigma-v inf -o " + dir + "/i.csv");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const double iso = neighbour_aspect(io::read_points(dir + "/i.csv"), 3, 1.0 / 3);
  EXPECT_GT(std::abs(std::log(iso) - std::log(3.0)), 0.4) << iso;
}

TEST(AnisotropyCli, SampleReportsTheConstantField) {
  const std::string dir = test::temp_dir("aniso-constant");
  const auto r = test::run_cli("sample --domain torus -n 2000 --anisotropy constant:3 -o " + dir +
                               "/a.csv --report " + dir + "/r.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = test::read_json(dir + "/r.json");
  ASSERT_TRUE(j.contains("anisotropy")) << j.dump();
  const nlohmann::json& a = j["anisotropy"];
  EXPECT_EQ(a["spec"], "constant:3");
  EXPECT_EQ(a["grid"], nlohmann::json::array({1, 1}));
  // J̇ = diag(√3, 1/√3): M = diag(3, 1/3), eigenvalue ratio 9.
  EXPECT_NEAR(a["max_ratio"].get<double>(), 9, 1e-5);
  EXPECT_NEAR(a["max_eigenvalue"].get<double>(), 3, 1e-6);
  EXPECT_NEAR(a["min_eigenvalue"].get<double>(), 1.0 / 3, 1e-6);
  EXPECT_EQ(a["identity"], false);
  EXPECT_FALSE(a.contains("ratio"));  // structure's cap only
  EXPECT_EQ(test::count_lines(test::read_file(dir + "/a.csv")), 2001);
}

TEST(AnisotropyCli, RotatingStructureAndFileFieldsRun) {
  const std::string dir = test::temp_dir("aniso-sources");
  // rotating on an analytic feature field: the field's grid is the raster's (--resolution).
  auto r = test::run_cli(
      "sample --domain square --feature step --resolution 64 -n 300 --anisotropy rotating:2 -o " +
      dir + "/rot.csv --report " + dir + "/rot.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto j = test::read_json(dir + "/rot.json")["anisotropy"];
  EXPECT_EQ(j["grid"], nlohmann::json::array({64, 64}));
  EXPECT_NEAR(j["max_ratio"].get<double>(), 4, 1e-4);
  // structure on an image, with its cap in the report; the field is on the image's grid.
  const std::string cam = test::source_path("data/camera.png");
  r = test::run_cli("sample --domain image:" + cam +
                    " -n 500 --anisotropy structure:3 --anisotropy-ratio 2 -o " + dir +
                    "/s.csv --report " + dir + "/s.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  j = test::read_json(dir + "/s.json")["anisotropy"];
  EXPECT_EQ(j["grid"], nlohmann::json::array({512, 512}));
  EXPECT_EQ(j["ratio"], 2.0);
  EXPECT_LE(j["max_ratio"].get<double>(), 4 * (1 + 1e-5));  // M's ratio: at most the cap²
  EXPECT_GT(j["max_ratio"].get<double>(), 2);               // camera.png has straight edges
  // A file: one pixel fits any domain.
  io::write_tensor_field(dir + "/f.pfm", identity_field(1, 1));
  r = test::run_cli("sample --domain torus -n 300 --anisotropy " + dir + "/f.pfm -o " + dir +
                    "/f.csv --report " + dir + "/f.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(test::read_json(dir + "/f.json")["anisotropy"]["identity"], true);
  // bbn stipple with structure: the field on the image's grid, in the report.
  r = test::run_cli("stipple " + cam + " -n 800 --anisotropy structure -o " + dir +
                    "/st.svg --report " + dir + "/st.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  j = test::read_json(dir + "/st.json")["anisotropy"];
  EXPECT_EQ(j["grid"], nlohmann::json::array({512, 512}));
  EXPECT_EQ(j["spec"], "structure");
}

TEST(AnisotropyCli, BadSpecsAreRefused) {
  const std::string dir = test::temp_dir("aniso-bad");
  const std::string torus = "sample --domain torus -n 100 --anisotropy ";
  expect_refused(torus + "constant:0.5", "the stretch K must be in [1, 1000]");
  expect_refused(torus + "structure:-1", "SIGMA must be in (0, 100]");
  expect_refused(torus + "rotating:x", "the stretch K must be a number, got 'x'");
  expect_refused(torus + "constant:3:north", "DEGREES must be a number");
  expect_refused(torus + "swirl", "not one of structure[:SIGMA]");
  expect_refused(torus + dir + "/missing.pfm", "missing.pfm");
  expect_refused(torus + "structure", "needs a domain with pixels");
  expect_refused(torus + "constant:2 --anisotropy-ratio 3",
                 "--anisotropy-ratio has no effect without --anisotropy structure");
  // The field from a file must fit the image's grid.
  io::write_tensor_field(dir + "/small.tif", identity_field(3, 3));
  expect_refused("sample --domain image:" + test::source_path("data/camera.png") +
                     " -n 100 --anisotropy " + dir + "/small.tif",
                 "3x3");
  // A dry run checks the spec's form but reads nothing.
  EXPECT_EQ(test::run_cli("sample --dry-run --domain torus -n 100 --anisotropy constant:2:45 -o " +
                          dir + "/d.csv")
                .exit_code,
            0);
  EXPECT_NE(test::run_cli("stipple --dry-run " + test::source_path("data/camera.png") +
                          " --anisotropy rotating:0 -o " + dir + "/d.svg")
                .exit_code,
            0);
}

}  // namespace bbn
