// bbn animate end to end on small meshes built in the test and written as .off files (a sphere:
// smooth, and a cube: creases): the report's contract keys, the per-frame points files (ids that
// carry over as the survival says, surface points on the mesh), the video and the PNG frames,
// determinism, the --compare sheet, and every bad input refused in one line without touching an
// existing output.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "bbn/io/geometry.hpp"
#include "bbn/io/image.hpp"
#include "bbn/io/video.hpp"
#include "support/helpers.hpp"
#include "support/icosphere.hpp"

namespace bbn {
namespace {

std::string fmt_frame(int k) {
  char b[32];
  std::snprintf(b, sizeof b, "frame_%06d", k);
  return b;
}

std::string write_mesh(const std::string& path, const TriangleMesh& m) {
  test::write_bytes(path, io::mesh_off(m));
  return path;
}

// The unit cube [0, 1]³, 12 triangles, outward and counter-clockwise.
TriangleMesh cube() {
  TriangleMesh m;
  for (int i = 0; i < 8; ++i)
    m.positions.insert(m.positions.end(), {double(i & 1), double((i >> 1) & 1), double(i >> 2)});
  m.triangles = {0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4,
                 2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3, 7, 5};
  return m;
}

struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;
  int column(const std::string& name) const {
    for (std::size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return int(i);
    return -1;
  }
};

Csv parse_csv(const std::string& text) {
  Csv c;
  std::istringstream in(text);
  std::string line, cell;
  std::getline(in, line);
  std::istringstream h(line);
  while (std::getline(h, cell, ',')) c.header.push_back(cell);
  while (std::getline(in, line)) {
    std::istringstream l(line);
    std::vector<double> row;
    while (std::getline(l, cell, ',')) row.push_back(cell == "nan" ? NAN : std::stod(cell));
    c.rows.push_back(row);
  }
  return c;
}

constexpr const char* kSmall = " --size 160x120 -n 500 --frames 4 --rotate y:6";

TEST(AnimateCli, RendersATurningMeshWithTheReportPointsVideoAndFrames) {
  const std::string dir = test::temp_dir("animate_cli");
  const double radius = 1.5;
  const std::string mesh = write_mesh(dir + "/sphere.off", test::icosphere(2, radius));
  const auto r = test::run_cli("animate " + mesh + kSmall + " -o " + dir + "/out.avi --report " +
                               dir + "/r.json --points-dir " + dir + "/pts --png-dir " + dir +
                               "/png --svg-dir " + dir + "/svg");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = test::read_json(dir + "/r.json");
  for (const char* key : {"frames",
                          "frames_per_second",
                          "mean_survival",
                          "min_survival",
                          "rho_min",
                          "rho_mean",
                          "count_min",
                          "count_max",
                          "tone_psnr_mean",
                          "flicker",
                          "per_frame",
                          "method",
                          "alpha",
                          "camera",
                          "rotate",
                          "silhouette_fraction_mean",
                          "silhouette_area_fraction_mean",
                          "crease_fraction_mean",
                          "crease_area_fraction_mean",
                          "hidden_mean",
                          "sigma_p",
                          "sigma_v",
                          "seed",
                          "threads"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j["command"], "animate");
  EXPECT_EQ(j["method"], "cross");
  EXPECT_EQ(j["frames"], 4);
  EXPECT_EQ(j["camera"]["azimuth"], 30);
  EXPECT_EQ(j["camera"]["elevation"], 20);
  EXPECT_EQ(j["rotate"]["degrees_per_frame"], 6);
  ASSERT_EQ(j["per_frame"].size(), 4u);
  EXPECT_LE(j["min_survival"].get<double>(), j["mean_survival"].get<double>());
  EXPECT_LE(j["count_min"].get<int>(), j["count_max"].get<int>());
  // A smooth sphere (dihedral angles of about 15° under the 40° crease angle) has no crease.
  EXPECT_EQ(j["crease_area_fraction_mean"].get<double>(), 0.0);
  EXPECT_EQ(j["crease_fraction_mean"].get<double>(), 0.0);
  const double sil = j["silhouette_fraction_mean"], sil_area = j["silhouette_area_fraction_mean"];
  EXPECT_GT(sil_area, 0);
  EXPECT_LT(sil_area, 1);
  EXPECT_GE(sil, 0);
  EXPECT_LE(sil, 1);
  // The icosphere's faces lie between its inscribed sphere and its vertices' sphere: every
  // surface point a dot draws is at a distance from the centre in between.
  const double inner = radius * 0.97;
  std::vector<std::uint64_t> prev;
  for (int k = 0; k < 4; ++k) {
    const nlohmann::json& f = j["per_frame"][k];
    EXPECT_NEAR(f["angle"].get<double>(), 6.0 * k, 1e-9) << k;
    const Csv c = parse_csv(test::read_file(dir + "/pts/" + fmt_frame(k) + ".csv"));
    ASSERT_GE(c.header.size(), 6u);
    EXPECT_EQ(c.header[0], "id");
    EXPECT_EQ(c.header[1], "x");
    EXPECT_EQ(c.header[2], "y");
    EXPECT_GE(c.column("dot_radius_px"), 0);
    const int sx = c.column("sx");
    ASSERT_EQ(sx, int(c.header.size()) - 3);
    EXPECT_EQ(c.header[std::size_t(sx) + 1], "sy");
    EXPECT_EQ(c.header[std::size_t(sx) + 2], "sz");
    ASSERT_EQ(c.rows.size(), f["count"].get<std::size_t>()) << k;
    std::size_t on_object = 0;
    std::vector<std::uint64_t> ids;
    for (const auto& row : c.rows) {
      ASSERT_EQ(row.size(), c.header.size());
      ids.push_back(std::uint64_t(row[0]));
      if (std::isnan(row[std::size_t(sx)])) continue;
      ++on_object;
      const double d =
          std::hypot(row[std::size_t(sx)], row[std::size_t(sx) + 1], row[std::size_t(sx) + 2]);
      EXPECT_GE(d, inner);
      EXPECT_LE(d, radius * (1 + 1e-9));
    }
    EXPECT_EQ(on_object, f["object_count"].get<std::size_t>()) << k;
    EXPECT_GT(on_object, 0u);
    if (k > 0) {  // the survivors carry their ids over
      const std::set<std::uint64_t> before(prev.begin(), prev.end());
      std::size_t carried = 0;
      for (auto id : ids) carried += before.count(id);
      EXPECT_NEAR(double(carried) / double(prev.size()), f["survival"].get<double>(), 1e-12);
    }
    prev = ids;
    const Raster png =
        io::load_image(dir + "/png/" + fmt_frame(k) + ".png", io::ImageChannels::Grey);
    EXPECT_EQ(png.width, 160);
    EXPECT_EQ(png.height, 120);
    EXPECT_TRUE(test::file_exists(dir + "/svg/" + fmt_frame(k) + ".svg"));
  }
  EXPECT_FALSE(test::file_exists(dir + "/pts/" + fmt_frame(4) + ".csv"));
  io::VideoReader back(dir + "/out.avi");
  EXPECT_EQ(back.info().width, 160);
  EXPECT_EQ(back.info().height, 120);
  io::VideoFrame frame;
  int n = 0;
  while (back.read(frame)) ++n;
  EXPECT_EQ(n, 4);
}

TEST(AnimateCli, TheSameSeedGivesTheSameBytesAndACubeHasCreases) {
  const std::string dir = test::temp_dir("animate_cli_seed");
  const std::string mesh = write_mesh(dir + "/cube.off", cube());
  for (const char* run : {"a", "b"}) {
    const auto r = test::run_cli("animate " + mesh + kSmall + " --seed 7 -o " + dir + "/" + run +
                                 ".avi --points-dir " + dir + "/" + run + " --report " + dir + "/" +
                                 run + ".json" + (run[0] == 'b' ? " --threads 1" : ""));
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  EXPECT_EQ(test::read_file(dir + "/a.avi"), test::read_file(dir + "/b.avi"));
  for (int k = 0; k < 4; ++k)
    EXPECT_EQ(test::read_file(dir + "/a/" + fmt_frame(k) + ".csv"),
              test::read_file(dir + "/b/" + fmt_frame(k) + ".csv"))
        << "frame " << k;
  const nlohmann::json j = test::read_json(dir + "/a.json");
  EXPECT_GT(j["crease_area_fraction_mean"].get<double>(), 0);  // three faces meet at the corner
  const auto other = test::run_cli("animate " + mesh + kSmall + " --seed 8 -o " + dir +
                                   "/c.avi --points-dir " + dir + "/c");
  ASSERT_EQ(other.exit_code, 0) << other.err;
  EXPECT_NE(test::read_file(dir + "/a/" + fmt_frame(0) + ".csv"),
            test::read_file(dir + "/c/" + fmt_frame(0) + ".csv"));
}

TEST(AnimateCli, CompareSetsTheMethodsSideBySide) {
  const std::string dir = test::temp_dir("animate_cli_compare");
  const std::string mesh = write_mesh(dir + "/cube.off", cube());
  const auto r =
      test::run_cli("animate " + mesh + " --size 160x120 -n 400 --frames 3 --compare " + dir +
                    "/sheet.png --methods cross,screen,object --stills 0,2 --panel 100 "
                    "--report " +
                    dir + "/r.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Raster sheet = io::load_image(dir + "/sheet.png", io::ImageChannels::Grey);
  // Three rows (one per method), 8 pixels apart, each a 22-pixel title line, a 16-pixel caption
  // line, the stills of 100 × 75 and a 16-pixel margin; two stills side by side (widened to
  // their captions when these are longer).
  EXPECT_EQ(sheet.height, 3 * (22 + 16 + 75 + 16) + 2 * 8);
  EXPECT_GE(sheet.width, 2 * 100 + 3 * 16);
  EXPECT_LT(sheet.width, 2000);
  const nlohmann::json j = test::read_json(dir + "/r.json");
  ASSERT_EQ(j["methods"].size(), 3u);
  const char* names[] = {"cross", "screen", "object"};
  for (int m = 0; m < 3; ++m) {
    const nlohmann::json& e = j["methods"][m];
    EXPECT_EQ(e["method"], names[m]);
    EXPECT_EQ(e["frames"], 3);
    for (const char* key : {"silhouette_fraction_mean", "crease_fraction_mean", "mean_survival",
                            "rho_mean", "tone_psnr_mean", "flicker", "hidden_mean"})
      EXPECT_TRUE(e.contains(key)) << names[m] << " " << key;
  }
  EXPECT_EQ(j["stills"], nlohmann::json::array({0, 2}));
  EXPECT_FALSE(test::file_exists(dir + "/cube.animate.avi"));
}

TEST(AnimateCli, BadInputIsOneLineAndLeavesTheOutputAlone) {
  const std::string dir = test::temp_dir("animate_cli_bad");
  const std::string out = dir + "/out.avi";
  test::write_bytes(out, "previous");
  const std::string mesh = write_mesh(dir + "/cube.off", cube());
  test::write_bytes(dir + "/cloud.xyz", "0 0 0\n1 0 0\n0 1 0\n0 0 1\n");
  test::write_bytes(dir + "/empty.off", "OFF\n0 0 0\n");
  test::write_bytes(dir + "/flat.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n2 0 0\n3 0 1 2\n");
  // What the camera cannot see: two specks far apart, each much smaller than a pixel.
  TriangleMesh specks;
  specks.positions = {0, 0, 0, 1e-6, 0, 0, 0, 1e-6, 0, 5, 5, 5, 5 + 1e-6, 5, 5, 5, 5 + 1e-6, 5};
  specks.triangles = {0, 1, 2, 3, 4, 5};
  const std::string unseen = write_mesh(dir + "/specks.off", specks);
  struct Case {
    std::string args, message;
  };
  const std::string small = " --size 160x120 -n 300 --frames 2";
  const std::vector<Case> cases = {
      {dir + "/missing.off", "no such file"},
      {dir + "/cloud.xyz", "bbn animate needs a mesh"},
      {dir + "/empty.off", "has no vertices"},
      {dir + "/flat.off", "degenerate"},
      {unseen + small, "sees nothing"},
      {mesh + " --frames 0", "--frames must be 1 to"},
      {mesh + " -n 0", "-n must be a positive"},
      {mesh + " --method wire", "wire"},
      {mesh + " --alpha=-1", "--alpha must be"},
      {mesh + " --method plain --alpha 2", "--alpha has no effect"},
      {mesh + " --method plain --sigma-v 4", "--sigma-v has no effect"},
      {mesh + " --sigma-v=-1", "--sigma-v must be"},
      {mesh + " --size 10x10", "each side must be 16 to 8192"},
      {mesh + " --size big", "expected WIDTHxHEIGHT"},
      {mesh + " --up w", "--up 'w'"},
      {mesh + " --camera 30,95", "95"},
      {mesh + " --rotate q:2", "q:2"},
      {mesh + " --background 2", "--background must be"},
      {mesh + " --crease-angle 200", "--crease-angle must be"},
      {mesh + " --color", "--color"},
      {mesh + " --methods cross", "--methods has no effect without --compare"},
      {mesh + " --stills 0", "--stills has no effect without --compare"},
      {mesh + " --points-dir " + out, "exists and is not a folder"},
  };
  for (const Case& c : cases) {
    const auto r = test::run_cli("animate " + c.args + " -o " + out);
    EXPECT_NE(r.exit_code, 0) << c.args;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.args << ": " << r.err;
    EXPECT_EQ(test::count_lines(r.err), 1) << c.args << ": " << r.err;
    EXPECT_EQ(test::read_file(out), "previous") << c.args;
  }
  for (const Case& c : std::vector<Case>{
           {"--stills 0,9 --frames 3", "frame 9 is past the last frame"},
           {"--stills 0,a", "expected frame numbers separated by commas"},
           {"--methods cross,cross", "--methods names 'cross' twice"},
           {"--method plain", "drop --method"},
           {"--fps 10", "--fps has no effect with --compare"},
       }) {
    const auto r =
        test::run_cli("animate " + mesh + " " + c.args + " --compare " + dir + "/sheet.png");
    EXPECT_NE(r.exit_code, 0) << c.args;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.args << ": " << r.err;
    EXPECT_EQ(test::count_lines(r.err), 1) << c.args << ": " << r.err;
    EXPECT_FALSE(test::file_exists(dir + "/sheet.png")) << c.args;
  }
  const auto png = test::run_cli("animate " + mesh + " -o " + dir + "/out.png");
  EXPECT_NE(png.exit_code, 0);
  EXPECT_NE(png.err.find(".avi"), std::string::npos) << png.err;
  const auto self = test::run_cli("animate " + mesh + " -o " + mesh);
  EXPECT_NE(self.exit_code, 0);
  EXPECT_EQ(test::read_file(mesh), io::mesh_off(cube()));  // the input is intact
  const auto dry = test::run_cli("animate " + mesh + " --dry-run --report " + dir + "/r.json");
  EXPECT_EQ(dry.exit_code, 0) << dry.err;
  EXPECT_FALSE(test::file_exists(dir + "/r.json"));
  EXPECT_FALSE(test::file_exists(dir + "/cube.animate.avi"));
}

TEST(AnimateCli, TheHelpExamplesAreValidCommandLines) {
  const auto help = test::run_cli("animate --help");
  ASSERT_EQ(help.exit_code, 0);
  for (const char* o : {"--frames", "--rotate", "--camera", "--method", "--compare", "Examples"})
    EXPECT_NE(help.out.find(o), std::string::npos) << o;
  EXPECT_EQ(help.out.find("--color"), std::string::npos);
  std::istringstream in(help.out);
  std::string line;
  int examples = 0;
  while (std::getline(in, line)) {
    if (line.rfind("  bbn animate ", 0) != 0) continue;
    std::string args = line.substr(6);
    args = args.substr(0, args.find("   "));  // the comment after the command
    const auto r = test::run_cli(args + " --dry-run");
    EXPECT_EQ(r.exit_code, 0) << args << ": " << r.err;
    ++examples;
  }
  EXPECT_GE(examples, 4);
}

}  // namespace
}  // namespace bbn
