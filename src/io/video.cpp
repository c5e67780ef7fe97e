// Video decode and encode through OpenCV's videoio (the FFmpeg backend). The only source that
// includes opencv2/videoio.hpp; frames are converted by convert_frame (video_frame.cpp) and the
// encoder's file is a TemporaryFile of the output layer (output.hpp).
#include "bbn/io/video.hpp"

#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/core/utils/logger.hpp>
#include <opencv2/videoio.hpp>

#include "bbn/core/error.hpp"
#include "bbn/io/file.hpp"
#include "bbn/io/output.hpp"

namespace bbn::io {

namespace {

std::string lower_extension(const std::string& path) {
  std::string e = std::filesystem::path(path).extension().string();
  for (char& c : e) c = char(std::tolower(static_cast<unsigned char>(c)));
  return e;
}

// FFmpeg's own messages ("[mpeg4 @ 0x…] dimensions too large for MPEG-4" on a failed encoder,
// warnings about a damaged stream): OpenCV reads OPENCV_FFMPEG_LOGLEVEL when its FFmpeg backend
// starts, and −8 (AV_LOG_QUIET) silences them; bbn says in one line what went wrong. A value the
// user set is kept (OPENCV_FFMPEG_LOGLEVEL=32 shows FFmpeg's messages again).
void quiet_ffmpeg() {
  static const bool done = [] { return ::setenv("OPENCV_FFMPEG_LOGLEVEL", "-8", 0) == 0; }();
  (void)done;
}

// OpenCV's own log lines ("[ERROR:0@0.1] … Could not open codec") silenced while it lives.
class QuietOpenCv {
 public:
  QuietOpenCv() : old_(cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT)) {}
  ~QuietOpenCv() { cv::utils::logging::setLogLevel(old_); }
  QuietOpenCv(const QuietOpenCv&) = delete;
  QuietOpenCv& operator=(const QuietOpenCv&) = delete;

 private:
  cv::utils::logging::LogLevel old_;
};

void convert_mat(const cv::Mat& m, VideoFrame& out) {
  if (m.dims != 2) throw InputError(fmt::format("video frame has {} dimensions, not 2", m.dims));
  convert_frame(m.data, std::size_t(m.dataend - m.data), m.cols, m.rows, m.depth(), m.channels(),
                m.step[0], out);
}

constexpr int kMinWidth = 16;

std::uint8_t to8(float v) {
  return std::uint8_t(std::lround(std::clamp(v, 0.f, 1.f) * 255.f));
}

}  // namespace

void check_frame_size(const std::string& path, long long index, int width, int height,
                      int first_width, int first_height) {
  if (width != first_width || height != first_height)
    throw InputError(fmt::format("video '{}': frame {} is {}×{} but the video started at {}×{}",
                                 path, index, width, height, first_width, first_height));
}

// ---- reading --------------------------------------------------------------------------------

struct VideoReader::Impl {
  std::string path;
  cv::VideoCapture cap;
  VideoInfo info;
  VideoFrame first;
  bool first_pending = true;
  long long position = 0;
  cv::Mat mat;
};

VideoReader::VideoReader(const std::string& path) : impl_(std::make_unique<Impl>()) {
  Impl& d = *impl_;
  d.path = path;
  quiet_ffmpeg();
  auto fail = [&](const std::string& why) {
    throw InputError(fmt::format("cannot read video '{}': {}", path, why));
  };
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) fail(errno == ENOENT ? "no such file" : std::strerror(errno));
  if (S_ISDIR(st.st_mode)) fail("it is a folder, not a video");
  if (::access(path.c_str(), R_OK) != 0) fail(std::strerror(errno));
  if (S_ISREG(st.st_mode) && st.st_size == 0) fail("the file is empty (0 bytes)");
  {
    const QuietOpenCv quiet;
    if (!d.cap.open(path, cv::CAP_FFMPEG) || !d.cap.isOpened())
      fail("not a video OpenCV can decode");
  }
  if (!d.cap.read(d.mat) || d.mat.empty()) fail("the video has no frames");
  convert_mat(d.mat, d.first);
  d.info.width = d.first.width();
  d.info.height = d.first.height();
  const double fps = d.cap.get(cv::CAP_PROP_FPS);
  d.info.fps = std::isfinite(fps) && fps > 0 ? fps : 25.0;
  const double count = d.cap.get(cv::CAP_PROP_FRAME_COUNT);
  d.info.frame_count = std::isfinite(count) && count >= 1 ? std::llround(count) : -1;
  d.info.backend = d.cap.getBackendName();
}

VideoReader::~VideoReader() = default;

const VideoInfo& VideoReader::info() const {
  return impl_->info;
}

long long VideoReader::position() const {
  return impl_->position;
}

bool VideoReader::skip(long long count) {
  Impl& d = *impl_;
  if (count < 0) throw InputError(fmt::format("cannot skip {} frames of a video", count));
  for (long long k = 0; k < count; ++k) {
    if (d.first_pending) {
      d.first_pending = false;
      d.first = VideoFrame{};
    } else if (!d.cap.grab()) {  // the FFmpeg backend decodes in grab(): exact for every codec
      return false;
    }
    ++d.position;
  }
  return true;
}

bool VideoReader::read(VideoFrame& frame) {
  Impl& d = *impl_;
  if (d.first_pending) {
    d.first_pending = false;
    frame = std::move(d.first);
    d.first = VideoFrame{};
    ++d.position;
    return true;
  }
  if (!d.cap.read(d.mat) || d.mat.empty()) return false;
  check_frame_size(d.path, d.position, d.mat.cols, d.mat.rows, d.info.width, d.info.height);
  try {
    convert_mat(d.mat, frame);
  } catch (const InputError& e) {
    throw InputError(fmt::format("video '{}': frame {}: {}", d.path, d.position, e.what()));
  }
  ++d.position;
  return true;
}

// ---- writing --------------------------------------------------------------------------------

struct VideoWriter::Impl {
  VideoWriterOptions o;
  std::vector<std::string> inputs;
  std::unique_ptr<TemporaryFile> tmp;  // declared before the encoder: closed first
  cv::VideoWriter w;
  std::string path, codec, note;
  long long frames = 0;
  bool finished = false;
  cv::Mat buf;

  // Opens the encoder on a temporary for `target`; false (the temporary removed) if OpenCV
  // cannot open this codec. The target's checks throw. Every codec is FFmpeg's: OpenCV's own
  // Motion-JPEG writer (CAP_OPENCV_MJPEG, quality 95) keeps dots sharper (mean error 0.0027
  // against FFmpeg's 0.0097 at the 1 bit per pixel OpenCV gives it, 640×480 stipple-like frames)
  // but stores the frame rate as an integer (12.5 → 12), which would change a video's length.
  bool open(const std::string& target, Format format, const char* fourcc) {
    tmp = std::make_unique<TemporaryFile>(target, format, "video", inputs);
    const int cc = cv::VideoWriter::fourcc(fourcc[0], fourcc[1], fourcc[2], fourcc[3]);
    if (w.open(tmp->path(), cv::CAP_FFMPEG, cc, o.fps, cv::Size(o.width, o.height), o.color) &&
        w.isOpened()) {
      path = target, codec = fourcc;
      return true;
    }
    w.release();
    tmp.reset();
    return false;
  }
};

VideoWriter::VideoWriter(const std::string& path, const VideoWriterOptions& options,
                         const std::vector<std::string>& inputs)
    : impl_(std::make_unique<Impl>()) {
  Impl& d = *impl_;
  d.o = options, d.inputs = inputs;
  const std::string ext = lower_extension(path);
  if (ext != ".avi" && ext != ".mp4")
    throw InputError(fmt::format(
        "video '{}': bbn writes .avi (Motion-JPEG) or .mp4 (H.264 or MPEG-4); give the video a "
        "name ending in one of them",
        path));
  // OpenCV 4.6's FFmpeg writer corrupts the heap on frames 2 to 7 pixels wide (measured: 2×1000,
  // 6×1000, 4×2500 abort in release(), Motion-JPEG, H.264 and MPEG-4 alike; 270 runs of widths
  // 8-50 did not): 16 across is required, with a margin.
  if (options.width < kMinWidth || options.height < 2)
    throw InputError(
        fmt::format("video '{}': frames of {}×{} pixels; at least {} across and 2 down are needed",
                    path, options.width, options.height, kMinWidth));
  if (!(std::isfinite(options.fps) && options.fps > 0 && options.fps <= 1000))
    throw InputError(fmt::format("video '{}': {} frames per second; give a rate in (0, 1000]", path,
                                 options.fps));
  quiet_ffmpeg();
  const QuietOpenCv quiet;  // a failed attempt logs; the fallback's note or the error says it all
  if (ext == ".avi") {
    if (!d.open(path, Format::Avi, "MJPG"))
      throw InputError(fmt::format(
          "cannot write video '{}': OpenCV could not open a Motion-JPEG encoder for {}×{} at {} "
          "frames per second",
          path, options.width, options.height, options.fps));
    return;
  }
  if (d.open(path, Format::Mp4, "avc1") || d.open(path, Format::Mp4, "mp4v")) return;
  const std::string avi = stem_path(path) + ".avi";
  if (!d.open(avi, Format::Avi, "MJPG"))
    throw InputError(fmt::format(
        "cannot write video '{}': OpenCV could open neither an MP4 encoder (H.264, MPEG-4) nor a "
        "Motion-JPEG one for {}×{} at {} frames per second",
        path, options.width, options.height, options.fps));
  d.note = fmt::format(
      "cannot write MP4 here (OpenCV opened neither an H.264 'avc1' nor an MPEG-4 'mp4v' "
      "encoder): wrote Motion-JPEG to '{}' instead",
      avi);
}

VideoWriter::~VideoWriter() {
  if (impl_ && !impl_->finished) impl_->w.release();  // then the temporary goes with tmp
}

void VideoWriter::write(const Raster& frame) {
  Impl& d = *impl_;
  if (d.finished) throw InputError(fmt::format("video '{}' is finished: no more frames", d.path));
  if (frame.width != d.o.width || frame.height != d.o.height ||
      (frame.channels != 1 && frame.channels != 3) ||
      frame.data.size() != frame.pixels() * std::size_t(std::max(frame.channels, 0)))
    throw InputError(fmt::format(
        "video '{}': frame {} is {}×{} with {} channels; the video takes {}×{} grey or RGB frames",
        d.path, d.frames, frame.width, frame.height, frame.channels, d.o.width, d.o.height));
  for (float v : frame.data)
    if (std::isnan(v))
      throw InputError(fmt::format("video '{}': frame {} has a NaN value", d.path, d.frames));
  const std::size_t n = frame.pixels();
  const float* r = frame.plane(0);
  const float* g = frame.channels == 3 ? frame.plane(1) : r;
  const float* b = frame.channels == 3 ? frame.plane(2) : r;
  if (d.o.color) {
    d.buf.create(d.o.height, d.o.width, CV_8UC3);
    std::uint8_t* p = d.buf.ptr<std::uint8_t>(0);  // continuous: just created
    for (std::size_t k = 0; k < n; ++k, p += 3)
      p[0] = to8(b[k]), p[1] = to8(g[k]), p[2] = to8(r[k]);
  } else {
    d.buf.create(d.o.height, d.o.width, CV_8UC1);
    std::uint8_t* p = d.buf.ptr<std::uint8_t>(0);
    for (std::size_t k = 0; k < n; ++k)
      p[k] = frame.channels == 1
                 ? to8(r[k])
                 : std::uint8_t(
                       (9798u * to8(r[k]) + 19235u * to8(g[k]) + 3735u * to8(b[k]) + 16384u) >> 15);
  }
  d.w.write(d.buf);
  ++d.frames;
}

void VideoWriter::finish() {
  Impl& d = *impl_;
  if (d.finished) return;
  if (d.frames == 0)
    throw InputError(fmt::format("video '{}': no frames were written, so none is saved", d.path));
  d.w.release();
  struct stat st {};
  if (::stat(d.tmp->path().c_str(), &st) != 0 || st.st_size == 0)
    throw InputError(fmt::format("cannot write video '{}': the encoder wrote nothing", d.path));
  d.tmp->commit();
  d.finished = true;
}

const std::string& VideoWriter::path() const {
  return impl_->path;
}
const std::string& VideoWriter::codec() const {
  return impl_->codec;
}
const std::string& VideoWriter::note() const {
  return impl_->note;
}
long long VideoWriter::frames() const {
  return impl_->frames;
}

}  // namespace bbn::io
