// Video I/O through OpenCV's videoio: Motion-JPEG and MP4 round trips of synthetic frames made
// here, exact skipping, bad input files and targets, and the output layer's promises for the
// encoder's file (nothing at the target until finish(), the previous file kept otherwise).
#include "bbn/io/video.hpp"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <tbb/global_control.h>
#include <unistd.h>

#include <cmath>
#include <csignal>
#include <filesystem>
#include <functional>

#include "bbn/core/error.hpp"
#include "bbn/io/output.hpp"
#include "support/helpers.hpp"
#include "support/images.hpp"

namespace bbn {

namespace fs = std::filesystem;

namespace {

using test::error_of;

// Everything in `dir` but `keep`: the temporaries a writer must not leave behind.
std::vector<std::string> others(const std::string& dir, const std::vector<std::string>& keep) {
  std::vector<std::string> r;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    if (std::find(keep.begin(), keep.end(), n) == keep.end()) r.push_back(n);
  }
  return r;
}

constexpr double kPi = 3.14159265358979323846;

// Frame t of a smooth pattern moving 2 px right and 1 px up per frame (smooth: JPEG keeps it).
Raster pattern(int w, int h, int t) {
  Raster r(w, h, 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      r.at(x, y, 0) = float(0.5 + 0.4 * std::sin(2 * kPi * (x - 2.0 * t) / 32));
      r.at(x, y, 1) = float(0.5 + 0.4 * std::cos(2 * kPi * (y + 1.0 * t) / 24));
      r.at(x, y, 2) = float(0.5 + 0.3 * std::sin(2 * kPi * (x + y - 3.0 * t) / 40));
    }
  return r;
}

double mean_abs_error(const Raster& a, const Raster& b) {
  double s = 0;
  for (std::size_t i = 0; i < a.data.size(); ++i) s += std::abs(double(a.data[i]) - b.data[i]);
  return s / double(a.data.size());
}

constexpr int kW = 64, kH = 48, kFrames = 8;

void write_pattern(const std::string& path, io::VideoWriterOptions o, int frames = kFrames) {
  io::VideoWriter w(path, o);
  for (int t = 0; t < frames; ++t) w.write(pattern(o.width, o.height, t));
  w.finish();
}

io::VideoWriterOptions options(double fps = 12.5) {
  io::VideoWriterOptions o;
  o.width = kW, o.height = kH, o.fps = fps;
  return o;
}

// OpenCV's 8-bit BGR→grey, written out (docs: io/video.hpp), from the rgb raster rounded to bytes.
int luma(const Raster& rgb, std::size_t k) {
  auto b8 = [&](int c) { return unsigned(std::lround(rgb.plane(c)[k] * 255.f)); };
  return int((9798u * b8(0) + 19235u * b8(1) + 3735u * b8(2) + 16384u) >> 15);
}

}  // namespace

TEST(Video, MotionJpegRoundTripKeepsSizeRateCountAndPixels) {
  const std::string dir = test::temp_dir("video-avi");
  const std::string path = dir + "/v.avi";
  io::VideoWriter w(path, options());
  EXPECT_EQ(w.codec(), "MJPG");
  EXPECT_EQ(w.path(), path);
  EXPECT_TRUE(w.note().empty());
  for (int t = 0; t < kFrames; ++t) w.write(pattern(kW, kH, t));
  EXPECT_EQ(w.frames(), kFrames);
  EXPECT_FALSE(test::file_exists(path));  // nothing at the target before finish()
  w.finish();
  EXPECT_EQ(others(dir, {"v.avi"}), std::vector<std::string>{});

  io::VideoReader r(path);
  EXPECT_EQ(r.info().width, kW);
  EXPECT_EQ(r.info().height, kH);
  EXPECT_NEAR(r.info().fps, 12.5, 1e-9);
  EXPECT_EQ(r.info().frame_count, kFrames);
  EXPECT_EQ(r.info().backend, "FFMPEG");
  io::VideoFrame f;
  int n = 0;
  while (r.read(f)) {
    ASSERT_EQ(f.width(), kW);
    ASSERT_EQ(f.height(), kH);
    ASSERT_EQ(f.rgb.channels, 3);
    ASSERT_EQ(f.grey.size(), std::size_t(kW) * kH);
    // FFmpeg's Motion-JPEG at 1 bit per pixel, 4:2:0 chroma: measured 0.022 on this colourful
    // pattern (as much at quality 95: the chroma subsampling dominates), 0.0097 on stipple dots.
    const double own = mean_abs_error(f.rgb, pattern(kW, kH, n));
    EXPECT_LT(own, 0.03) << "frame " << n;
    // ... and the frames come in their order: frame n is far closer to source n than to n ± 1
    // (measured 0.086 against those).
    if (n > 0) {
      EXPECT_GT(mean_abs_error(f.rgb, pattern(kW, kH, n - 1)), 2.5 * own);
    }
    if (n + 1 < kFrames) {
      EXPECT_GT(mean_abs_error(f.rgb, pattern(kW, kH, n + 1)), 2.5 * own);
    }
    for (std::size_t k = 0; k < f.grey.size(); ++k) ASSERT_EQ(int(f.grey[k]), luma(f.rgb, k));
    for (float v : f.rgb.data) ASSERT_TRUE(v >= 0.f && v <= 1.f);
    ++n;
    EXPECT_EQ(r.position(), n);
  }
  EXPECT_EQ(n, kFrames);
  EXPECT_FALSE(r.read(f));
}

// Motion-JPEG only: H.264 through OpenCV's FFmpeg writer gave other bytes for the same frames once
// OpenCV's own thread pool had started in the same process (after the stippling measures, which
// use OpenCV's imgproc), so bbn promises the same bytes for AVI, the same frames for MP4.
TEST(Video, TheSameFramesGiveTheSameBytesAtAnyThreadCount) {
  const std::string dir = test::temp_dir("video-bytes");
  for (const char* ext : {".avi"}) {
    std::vector<std::string> bytes;
    for (int threads : {1, 2, 2}) {
      const tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                                      std::size_t(threads));
      const std::string path = dir + "/v" + std::to_string(bytes.size()) + ext;
      io::VideoWriter w(path, options(25));
      for (int t = 0; t < kFrames; ++t) w.write(pattern(kW, kH, t));
      w.finish();
      bytes.push_back(test::read_file(w.path()));
    }
    EXPECT_EQ(bytes[0], bytes[1]) << ext << ": 1 and 2 threads";
    EXPECT_EQ(bytes[1], bytes[2]) << ext << ": twice at 2 threads";
  }
}

TEST(Video, SkipThenReadGivesThatFrame) {
  const std::string dir = test::temp_dir("video-skip");
  const std::string path = dir + "/v.avi";
  write_pattern(path, options());
  std::vector<io::VideoFrame> all;
  {
    io::VideoReader r(path);
    io::VideoFrame f;
    while (r.read(f)) all.push_back(f);
  }
  ASSERT_EQ(all.size(), std::size_t(kFrames));
  for (int k : {0, 1, 3, kFrames - 1}) {
    io::VideoReader r(path);
    ASSERT_TRUE(r.skip(k));
    EXPECT_EQ(r.position(), k);
    io::VideoFrame f;
    ASSERT_TRUE(r.read(f));
    EXPECT_EQ(f.rgb.data, all[std::size_t(k)].rgb.data) << "skip " << k;  // the same decode
    EXPECT_EQ(f.grey, all[std::size_t(k)].grey);
    EXPECT_EQ(r.position(), k + 1);
  }
  {  // skip in steps, reads in between
    io::VideoReader r(path);
    io::VideoFrame f;
    ASSERT_TRUE(r.read(f));
    ASSERT_TRUE(r.skip(2));
    ASSERT_TRUE(r.read(f));
    EXPECT_EQ(f.rgb.data, all[3].rgb.data);
  }
  io::VideoReader r(path);
  EXPECT_FALSE(r.skip(kFrames + 1));  // the video ended first
  io::VideoFrame f;
  EXPECT_FALSE(r.read(f));
  EXPECT_NE(error_of([&] { io::VideoReader(path).skip(-1); }), "no error");
}

TEST(Video, GreyVideosReadBackGrey) {
  const std::string dir = test::temp_dir("video-grey");
  const std::string path = dir + "/g.avi";
  io::VideoWriterOptions o = options(25);
  o.color = false;
  io::VideoWriter w(path, o);
  Raster g(kW, kH, 1);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) g.at(x, y) = float(0.5 + 0.4 * std::sin(2 * kPi * (x + y) / 30.0));
  for (int t = 0; t < 3; ++t) w.write(g);
  w.write(pattern(kW, kH, 0));  // RGB into a grey video: its luma
  w.finish();
  io::VideoReader r(path);
  io::VideoFrame f;
  for (int t = 0; t < 3; ++t) {
    ASSERT_TRUE(r.read(f));
    double err = 0;
    for (std::size_t k = 0; k < g.data.size(); ++k) {
      err += std::abs(f.rgb.plane(0)[k] - g.data[k]);
      // A grey JPEG decodes to equal channels up to ±1 level (the decoder's YCbCr→BGR rounding).
      ASSERT_NEAR(f.rgb.plane(0)[k], f.rgb.plane(1)[k], 1.5 / 255);
      ASSERT_NEAR(f.rgb.plane(2)[k], f.rgb.plane(1)[k], 1.5 / 255);
    }
    EXPECT_LT(err / double(g.data.size()), 0.01);
  }
  ASSERT_TRUE(r.read(f));
  const Raster p = pattern(kW, kH, 0);
  double err = 0;
  for (std::size_t k = 0; k < p.pixels(); ++k)
    err += std::abs(f.grey[k] -
                    (0.299 * p.plane(0)[k] + 0.587 * p.plane(1)[k] + 0.114 * p.plane(2)[k]) * 255);
  EXPECT_LT(err / double(p.pixels()), 2.0);  // grey levels
}

TEST(Video, Mp4IsWrittenOrFallsBackToMotionJpegWithANote) {
  const std::string dir = test::temp_dir("video-mp4");
  io::VideoWriter w(dir + "/v.mp4", options(25));
  for (int t = 0; t < kFrames; ++t) w.write(pattern(kW, kH, t));
  w.finish();
  if (w.note().empty()) {
    EXPECT_EQ(w.path(), dir + "/v.mp4");
    EXPECT_TRUE(w.codec() == "avc1" || w.codec() == "mp4v") << w.codec();
  } else {
    EXPECT_EQ(w.path(), dir + "/v.avi");
    EXPECT_EQ(w.codec(), "MJPG");
    EXPECT_NE(w.note().find("v.avi"), std::string::npos) << w.note();
  }
  EXPECT_EQ(others(dir, {fs::path(w.path()).filename().string()}), std::vector<std::string>{});
  io::VideoReader r(w.path());
  EXPECT_EQ(r.info().width, kW);
  EXPECT_EQ(r.info().height, kH);
  EXPECT_NEAR(r.info().fps, 25, 1e-6);
  io::VideoFrame f;
  int n = 0;
  while (r.read(f)) {
    // H.264 / MPEG-4 at OpenCV's default rates: measured 0.024-0.033 (avc1) on this pattern.
    EXPECT_LT(mean_abs_error(f.rgb, pattern(kW, kH, n)), 0.05) << "frame " << n;
    ++n;
  }
  EXPECT_EQ(n, kFrames);
}

TEST(Video, Mp4FallsBackWhenNoMp4EncoderTakesTheSize) {
  // 16400 px wide: over MPEG-4 part 2's 13-bit sizes and libx264's limit, within Motion-JPEG's.
  const std::string dir = test::temp_dir("video-fallback");
  io::VideoWriterOptions o;
  o.width = 16400, o.height = 2, o.fps = 25;
  io::VideoWriter w(dir + "/wide.mp4", o);
  EXPECT_EQ(w.codec(), "MJPG");
  EXPECT_EQ(w.path(), dir + "/wide.avi");
  EXPECT_NE(w.note().find("wrote Motion-JPEG to '" + dir + "/wide.avi' instead"), std::string::npos)
      << w.note();
  Raster f(o.width, o.height, 3, 0.25f);
  w.write(f);
  w.write(f);
  w.finish();
  EXPECT_EQ(others(dir, {"wide.avi"}), std::vector<std::string>{});
  io::VideoReader r(dir + "/wide.avi");
  EXPECT_EQ(r.info().width, 16400);
  io::VideoFrame g;
  int n = 0;
  while (r.read(g)) ++n;
  EXPECT_EQ(n, 2);
}

TEST(Video, BadInputFilesAreNamedInOneLine) {
  const std::string dir = test::temp_dir("video-bad");
  auto msg = [](const std::string& p) { return error_of([&] { io::VideoReader r(p); }); };
  EXPECT_EQ(msg(dir + "/missing.avi"), "cannot read video '" + dir + "/missing.avi': no such file");
  EXPECT_EQ(msg(dir), "cannot read video '" + dir + "': it is a folder, not a video");
  test::write_bytes(dir + "/x.avi", "this is a text file, not a video\n");
  EXPECT_EQ(msg(dir + "/x.avi"),
            "cannot read video '" + dir + "/x.avi': not a video OpenCV can decode");
  test::write_bytes(dir + "/e.avi", "");
  EXPECT_EQ(msg(dir + "/e.avi"),
            "cannot read video '" + dir + "/e.avi': the file is empty (0 bytes)");
  // An AVI cut right after its header (the 'movi' list holds no frame): no frames.
  write_pattern(dir + "/v.avi", options());
  const std::string avi = test::read_file(dir + "/v.avi");
  const std::size_t movi = avi.find("movi");
  ASSERT_NE(movi, std::string::npos);
  test::write_bytes(dir + "/header.avi", avi.substr(0, movi + 4));
  EXPECT_EQ(msg(dir + "/header.avi"),
            "cannot read video '" + dir + "/header.avi': the video has no frames");
  // Cut in the middle of the frames: the frames before the cut are read, then the video ends.
  test::write_bytes(dir + "/cut.avi", avi.substr(0, avi.size() / 2));
  io::VideoReader cut(dir + "/cut.avi");
  io::VideoFrame f;
  int n = 0;
  while (cut.read(f)) ++n;
  EXPECT_GE(n, 1);
  EXPECT_LT(n, kFrames);
  if (::geteuid() != 0) {  // root reads any file
    ::chmod((dir + "/v.avi").c_str(), 0);
    EXPECT_EQ(msg(dir + "/v.avi"), "cannot read video '" + dir + "/v.avi': Permission denied");
  }
}

TEST(Video, FramesThatChangeSizeAreScaledByOpenCvOrRefused) {
  // A Motion-JPEG stream of 3 JPEGs of 64×48 then 2 of 32×24 (made with stb, not with OpenCV).
  const std::string dir = test::temp_dir("video-size");
  auto jpeg = [](int w, int h) {
    std::vector<unsigned char> px(std::size_t(w) * h * 3);
    for (std::size_t i = 0; i < px.size(); ++i) px[i] = (unsigned char)(60 + (i / 3) % 97);
    return test::jpeg_bytes(w, h, 3, px);
  };
  std::string s;
  for (int k = 0; k < 3; ++k) s += jpeg(64, 48);
  for (int k = 0; k < 2; ++k) s += jpeg(32, 24);
  test::write_bytes(dir + "/s.mjpeg", s);
  // OpenCV 4.6's FFmpeg backend scales every frame to the first one's size, so bbn gets 5 frames
  // of 64×48; a backend that hands the 32×24 frames over is stopped by check_frame_size.
  int n = 0;
  const std::string e = error_of([&] {
    io::VideoReader r(dir + "/s.mjpeg");
    io::VideoFrame f;
    while (r.read(f)) {
      EXPECT_EQ(f.width(), 64);
      EXPECT_EQ(f.height(), 48);
      ++n;
    }
  });
  if (e == "no error") {
    EXPECT_EQ(n, 5);
  } else {
    EXPECT_EQ(e, "video '" + dir + "/s.mjpeg': frame 3 is 32×24 but the video started at 64×48");
  }
  EXPECT_EQ(error_of([] { io::check_frame_size("v.avi", 12, 320, 240, 640, 480); }),
            "video 'v.avi': frame 12 is 320×240 but the video started at 640×480");
  EXPECT_EQ(error_of([] { io::check_frame_size("v.avi", 12, 640, 480, 640, 480); }), "no error");
}

TEST(Video, BadTargetsAreRefusedBeforeAnyFrame) {
  const std::string dir = test::temp_dir("video-targets");
  const io::VideoWriterOptions o = options();
  auto msg = [&](const std::string& p, const std::vector<std::string>& in = {}) {
    return error_of([&] { io::VideoWriter w(p, o, in); });
  };
  EXPECT_EQ(msg(dir + "/nodir/v.avi"), "cannot write '" + dir + "/nodir/v.avi': the folder '" +
                                           dir + "/nodir' does not exist");
  EXPECT_NE(msg(dir + "/v.mkv").find("give the video a name ending in"), std::string::npos);
  EXPECT_NE(msg(dir + "/v").find("give the video a name ending in"), std::string::npos);
  fs::create_directory(dir + "/sub.avi");
  EXPECT_EQ(msg(dir + "/sub.avi"), "video '" + dir + "/sub.avi' is a folder: give a file name");
  write_pattern(dir + "/in.avi", o);
  EXPECT_NE(msg(dir + "/in.avi", {dir + "/in.avi"}).find("is one of this run's inputs"),
            std::string::npos);
  EXPECT_NE(msg(dir + "/./in.avi", {dir + "/in.avi"}).find("is one of this run's inputs"),
            std::string::npos);
  ASSERT_EQ(::mkfifo((dir + "/fifo.avi").c_str(), 0600), 0);
  EXPECT_NE(msg(dir + "/fifo.avi").find("name a regular file"), std::string::npos);
  EXPECT_NE(msg("-").find("give the video a name ending in"), std::string::npos);
  for (auto [w, h] : {std::pair{15, 48}, {6, 1000}, {1, 1}, {64, 1}}) {
    io::VideoWriterOptions tiny = o;
    tiny.width = w, tiny.height = h;
    EXPECT_NE(error_of([&] {
                io::VideoWriter v(dir + "/t.avi", tiny);
              }).find("at least 16 across and 2 down"),
              std::string::npos)
        << w << "×" << h;
  }
  for (double fps : {0.0, -1.0, std::nan(""), 1e6}) {
    io::VideoWriterOptions f = o;
    f.fps = fps;
    EXPECT_NE(error_of([&] { io::VideoWriter w(dir + "/t.avi", f); }).find("frames per second"),
              std::string::npos);
  }
  if (::geteuid() != 0) {
    fs::create_directory(dir + "/ro");
    ::chmod((dir + "/ro").c_str(), 0555);
    EXPECT_EQ(msg(dir + "/ro/v.avi"), "cannot write '" + dir + "/ro/v.avi': Permission denied");
  }
  // Nothing was created by the refused writers.
  EXPECT_EQ(others(dir, {"sub.avi", "in.avi", "fifo.avi", "ro"}), std::vector<std::string>{});
}

TEST(Video, BadFramesAreRefused) {
  const std::string dir = test::temp_dir("video-frames");
  io::VideoWriter w(dir + "/v.avi", options());
  EXPECT_NE(error_of([&] { w.write(Raster(kW + 1, kH, 3)); }).find("frame 0 is 65×48"),
            std::string::npos);
  EXPECT_NE(error_of([&] { w.write(Raster(kW, kH, 2)); }).find("with 2 channels"),
            std::string::npos);
  Raster nan(kW, kH, 3, 0.5f);
  nan.at(3, 4, 1) = std::nanf("");
  EXPECT_NE(error_of([&] { w.write(nan); }).find("NaN"), std::string::npos);
  EXPECT_EQ(w.frames(), 0);
  EXPECT_NE(error_of([&] { w.finish(); }).find("no frames were written"), std::string::npos);
  EXPECT_FALSE(test::file_exists(dir + "/v.avi"));
  w.write(Raster(kW, kH, 1, 0.5f));
  w.finish();
  EXPECT_NE(error_of([&] { w.write(Raster(kW, kH, 1)); }).find("is finished"), std::string::npos);
}

TEST(Video, ThePreviousFileSurvivesAWriterThatDoesNotFinish) {
  const std::string dir = test::temp_dir("video-keep");
  const std::string path = dir + "/v.avi";
  test::write_bytes(path, "previous bytes");
  ::chmod(path.c_str(), 0640);
  {
    io::VideoWriter w(path, options());
    for (int t = 0; t < 3; ++t) w.write(pattern(kW, kH, t));
    EXPECT_EQ(others(dir, {"v.avi"}).size(), 1u);  // the temporary, beside the target
    EXPECT_NE(others(dir, {"v.avi"})[0].find(".tmp.avi"), std::string::npos);  // keeps .avi
  }  // destroyed without finish()
  EXPECT_EQ(test::read_file(path), "previous bytes");
  EXPECT_EQ(others(dir, {"v.avi"}), std::vector<std::string>{});
  // finish() replaces it, keeping its permissions.
  write_pattern(path, options());
  EXPECT_NE(test::read_file(path), "previous bytes");
  struct stat st {};
  ASSERT_EQ(::stat(path.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0640u);
  EXPECT_EQ(io::VideoReader(path).info().frame_count, kFrames);
}

TEST(Video, SigtermWhileEncodingRemovesTheTemporary) {
  const std::string dir = test::temp_dir("video-sigterm");
  const std::string path = dir + "/v.avi";
  test::write_bytes(path, "previous bytes");
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {  // the child: encodes, and is terminated before finish()
    ::alarm(20);
    io::install_interrupt_handlers();
    io::VideoWriter w(path, options());
    w.write(pattern(kW, kH, 0));
    ::raise(SIGTERM);
    ::_exit(0);  // not reached
  }
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 143);
  EXPECT_EQ(test::read_file(path), "previous bytes");
  EXPECT_EQ(others(dir, {"v.avi"}), std::vector<std::string>{});
}

}  // namespace bbn
