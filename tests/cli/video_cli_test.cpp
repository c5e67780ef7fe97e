// bbn video end to end on a synthetic clip written in the test (io::VideoWriter, MJPG): the
// report's contract keys, the per-frame points files with stable ids, the output video, the frame
// window, MP4 or its announced fallback, determinism, and bad input refused in one line without
// touching an existing output.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "bbn/io/video.hpp"
#include "support/helpers.hpp"
#include "support/video_frames.hpp"

namespace bbn {
namespace {

namespace fs = std::filesystem;

std::string make_clip(const std::string& dir, int frames, int w = 160, int h = 120) {
  const std::string path = dir + "/clip.avi";
  io::VideoWriter out(path, {w, h, 25.0, true});
  for (int t = 0; t < frames; ++t) out.write(test::moving_frame(w, h, t, 1.5, -0.75).rgb);
  out.finish();
  return path;
}

std::string fmt_frame(int k) {
  char b[32];
  std::snprintf(b, sizeof b, "frame_%06d", k);
  return b;
}

std::vector<std::uint64_t> ids_of(const std::string& csv) {
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);
  std::vector<std::uint64_t> ids;
  while (std::getline(in, line)) ids.push_back(std::stoull(line.substr(0, line.find(','))));
  return ids;
}

TEST(VideoCli, StylizesAClipWithTheReportKeysPointsAndVideo) {
  const std::string dir = test::temp_dir("video_cli");
  const std::string clip = make_clip(dir, 6);
  const auto r = test::run_cli("video " + clip + " -n 800 -o " + dir + "/out.avi --report " + dir +
                               "/r.json --points-dir " + dir + "/pts --svg-dir " + dir + "/svg");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = test::read_json(dir + "/r.json");
  for (const char* key :
       {"frames", "frames_per_second", "mean_survival", "min_survival", "rho_min", "rho_mean",
        "count_min", "count_max", "edge_fraction_mean", "tone_psnr_mean", "flicker"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j["frames"], 6);
  EXPECT_EQ(j["command"], "video");
  ASSERT_EQ(j["per_frame"].size(), 6u);
  EXPECT_GT(j["mean_survival"].get<double>(), 0.9);
  EXPECT_LE(j["min_survival"].get<double>(), j["mean_survival"].get<double>());
  EXPECT_LE(j["count_min"].get<int>(), j["count_max"].get<int>());
  std::vector<std::uint64_t> prev;
  for (int k = 0; k < 6; ++k) {
    const std::string csv = test::read_file(dir + "/pts/" + fmt_frame(k) + ".csv");
    EXPECT_EQ(csv.rfind("id,x,y,", 0), 0u) << csv.substr(0, 40);
    const auto ids = ids_of(csv);
    EXPECT_EQ(ids.size(), j["per_frame"][k]["count"].get<std::size_t>());
    EXPECT_TRUE(test::file_exists(dir + "/svg/" + fmt_frame(k) + ".svg"));
    if (k > 0) {  // the survivors carry their ids over
      const std::set<std::uint64_t> before(prev.begin(), prev.end());
      std::size_t carried = 0;
      for (auto id : ids) carried += before.count(id);
      EXPECT_NEAR(double(carried) / double(prev.size()),
                  j["per_frame"][k]["survival"].get<double>(), 1e-12);
    }
    prev = ids;
  }
  io::VideoReader back(dir + "/out.avi");
  EXPECT_EQ(back.info().width, 160);
  EXPECT_EQ(back.info().height, 120);
  io::VideoFrame f;
  int n = 0;
  while (back.read(f)) ++n;
  EXPECT_EQ(n, 6);
}

TEST(VideoCli, TheFrameWindowAndTheSameSeedGiveTheSameFrames) {
  const std::string dir = test::temp_dir("video_cli_window");
  const std::string clip = make_clip(dir, 7);
  for (const char* run : {"a", "b"}) {
    const auto r = test::run_cli("video " + clip + " -n 600 --start-frame 2 --max-frames 3 -o " +
                                 dir + "/" + run + ".avi --no-measures --report " + dir + "/" +
                                 run + ".json --points-dir " + dir + "/" + run);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(test::read_json(dir + "/" + run + ".json")["frames"], 3);
  }
  for (int k = 0; k < 3; ++k)
    EXPECT_EQ(test::read_file(dir + "/a/" + fmt_frame(k) + ".csv"),
              test::read_file(dir + "/b/" + fmt_frame(k) + ".csv"))
        << "frame " << k;
  EXPECT_FALSE(test::file_exists(dir + "/a/" + fmt_frame(3) + ".csv"));
}

TEST(VideoCli, Mp4IsWrittenOrTheFallbackIsAnnounced) {
  const std::string dir = test::temp_dir("video_cli_mp4");
  const std::string clip = make_clip(dir, 3);
  const auto r = test::run_cli("video " + clip + " -n 400 -o " + dir + "/out.mp4");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  if (test::file_exists(dir + "/out.mp4")) {
    io::VideoReader back(dir + "/out.mp4");
    EXPECT_EQ(back.info().width, 160);
  } else {
    EXPECT_NE(r.err.find("note:"), std::string::npos) << r.err;
    EXPECT_TRUE(test::file_exists(dir + "/out.avi"));
  }
}

TEST(VideoCli, BadInputIsOneLineAndLeavesTheOutputAlone) {
  const std::string dir = test::temp_dir("video_cli_bad");
  const std::string out = dir + "/out.avi";
  test::write_bytes(out, "previous");
  test::write_bytes(dir + "/text.avi", "this is not a video\n");
  test::write_bytes(dir + "/empty.avi", "");
  const std::string clip = make_clip(dir, 2);
  struct Case {
    std::string args, message;
  };
  const std::vector<Case> cases = {
      {dir + "/missing.avi", "no such file"},
      {dir + "/text.avi", "cannot read video"},
      {dir + "/empty.avi", "cannot read video"},
      {clip + " -n 0", "-n must be a positive"},
      {clip + " --metric min-conflict", "bilateral or adaptive"},
      {clip + " --flow lucas", "flow"},
      {clip + " --start-frame 5", "--start-frame 5"},
      {clip + " --max-frames 0", "--max-frames must be at least 1"},
      {clip + " --sigma-v=-1", "--sigma-v must be"},
      {clip + " --points-dir " + out, "exists and is not a folder"},
  };
  for (const Case& c : cases) {
    const auto r = test::run_cli("video " + c.args + " -o " + out);
    EXPECT_NE(r.exit_code, 0) << c.args;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.args << ": " << r.err;
    EXPECT_EQ(test::count_lines(r.err), 1) << c.args << ": " << r.err;
    EXPECT_EQ(test::read_file(out), "previous") << c.args;
  }
  for (const Case& c : std::vector<Case>{
           {"--stills 0,a", "expected frame numbers separated by commas"},
           {"--stills 0,1,2,3,4,5,6", "at most 6 frames"},
           {"--stills 0,9", "frame 9 is past the end of the clip (2 frames)"},
           {"--stills 0", "--stills has no effect without --compare"},
       }) {
    const bool compare = c.args != "--stills 0";
    const auto r = test::run_cli("video " + clip + " " + c.args +
                                 (compare ? " --compare " + dir + "/sheet.png" : ""));
    EXPECT_NE(r.exit_code, 0) << c.args;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.args << ": " << r.err;
    EXPECT_EQ(test::count_lines(r.err), 1) << c.args << ": " << r.err;
    EXPECT_FALSE(test::file_exists(dir + "/sheet.png")) << c.args;
  }
  const auto png = test::run_cli("video " + clip + " -o " + dir + "/out.png");
  EXPECT_NE(png.exit_code, 0);
  EXPECT_NE(png.err.find(".avi"), std::string::npos) << png.err;
  const auto self = test::run_cli("video " + clip + " -o " + clip);
  EXPECT_NE(self.exit_code, 0);
  EXPECT_TRUE(test::file_exists(clip));
  io::VideoReader still(clip);  // the input is intact
  EXPECT_EQ(still.info().width, 160);
}

}  // namespace
}  // namespace bbn
