#pragma once
// Video in and out through OpenCV's videoio (FFmpeg in Debian), without OpenCV types in the
// interface: frames come in as RGB rasters in [0, 1] plus an 8-bit grey copy for optical flow, and
// go out from grey or RGB rasters.
//
// Reading checks what a user can get wrong: a missing or unreadable file, a file no backend opens,
// a video without a single decodable frame, and frames whose size changes in the middle.
// Writing goes through the one output layer (io/output.hpp): the encoder writes a temporary file
// in the target's folder, renamed into place by finish() only when every frame is written; an
// error or an interrupt leaves any previous file at the target as it was.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "bbn/core/raster.hpp"

namespace bbn::io {

struct VideoInfo {
  int width = 0, height = 0;
  double fps = 0;              ///< frames per second as the container states it (25 if it does not)
  long long frame_count = -1;  ///< as the container states it; −1 when unknown
  std::string backend;         ///< OpenCV's backend name (e.g. "FFMPEG")
};

/// One decoded frame.
struct VideoFrame {
  Raster rgb;                      ///< 3 channels, [0, 1], row-major
  std::vector<std::uint8_t> grey;  ///< width × height, 8-bit luma (OpenCV's BGR→grey)
  int width() const { return rgb.width; }
  int height() const { return rgb.height; }
};

class VideoReader {
 public:
  /// Opens `path` and decodes its first frame (kept for the first read()). Throws InputError:
  /// "cannot read video 'PATH': no such file" / "…: not a video OpenCV can decode" / "…: the video
  /// has no frames"; also "…: it is a folder, not a video", "…: the file is empty (0 bytes)" and
  /// the system's reason ("…: Permission denied").
  explicit VideoReader(const std::string& path);
  ~VideoReader();
  VideoReader(const VideoReader&) = delete;
  VideoReader& operator=(const VideoReader&) = delete;

  const VideoInfo& info() const;
  /// Skips `count` frames (decoded and dropped: exact for every codec). False if the video ended
  /// first. A negative count is an InputError.
  bool skip(long long count);
  /// The next frame; false at the end of the video. Throws InputError if a frame's size differs
  /// from the first frame's ("frame 12 is 320×240 but the video started at 640×480") or a frame
  /// has a pixel format bbn does not read.
  bool read(VideoFrame& frame);
  /// Frames returned by read() and skipped by skip() so far.
  long long position() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// A decoded frame as OpenCV hands it over, described without OpenCV types: `depth` 0 = 8-bit
/// unsigned, 2 = 16-bit unsigned, 5 = 32-bit float (OpenCV's CV_8U, CV_16U, CV_32F); 1, 3 (BGR)
/// or 4 (BGRA) channels; `step` bytes per row. Converts it to a VideoFrame, checking every field
/// (sizes, step, depth, channel count, NaN in float frames). Throws InputError with one line. The
/// part of reading bbn does itself, and the target of the frame fuzzer.
void convert_frame(const std::uint8_t* data, std::size_t bytes, int width, int height, int depth,
                   int channels, std::size_t step, VideoFrame& out);

/// The reader's check that frame `index` (counting from 0) of `path` is as large as its first
/// frame: InputError "video 'PATH': frame 12 is 320×240 but the video started at 640×480". On its
/// own so that it can be tested: OpenCV 4.6's FFmpeg backend scales the frames of a stream whose
/// size changes to the first frame's size, so no file decoded here reaches it (another backend or
/// version may).
void check_frame_size(const std::string& path, long long index, int width, int height,
                      int first_width, int first_height);

struct VideoWriterOptions {
  int width = 0, height = 0;  ///< every frame must have this size
  double fps = 25;
  bool color = true;  ///< RGB frames (false: grey)
};

class VideoWriter {
 public:
  /// Opens an encoder for `path`: ".avi" writes Motion-JPEG (MJPG, which every player opens);
  /// ".mp4" tries H.264 ("avc1") then MPEG-4 part 2 ("mp4v"), and if OpenCV cannot write either,
  /// falls back to MJPG in PATH with ".avi" instead of ".mp4" and says so in note(). Other
  /// extensions, a missing folder, or a target that is one of `inputs` are an InputError; so are
  /// the other checks of OutputSet::plan (a folder, an unwritable folder), a target a rename
  /// cannot replace (standard output, a device, a FIFO: refused, never written through), frames
  /// under 16 pixels across or 2 down (OpenCV 4.6's FFmpeg writer corrupts memory on frames
  /// 2-7 pixels wide) and a rate outside (0, 1000] frames per second. The file is an
  /// io::TemporaryFile.
  VideoWriter(const std::string& path, const VideoWriterOptions& options,
              const std::vector<std::string>& inputs = {});
  ~VideoWriter();  ///< without finish(): the temporary file is removed, the target left as it was
  VideoWriter(const VideoWriter&) = delete;
  VideoWriter& operator=(const VideoWriter&) = delete;

  /// Appends a frame (grey or RGB raster in [0, 1], the stated size; InputError otherwise).
  void write(const Raster& frame);
  /// Closes the encoder and renames the temporary file into place (InputError on failure, and
  /// when no frame was written: an empty video is not saved). Once finished, write() throws.
  void finish();
  const std::string& path() const;   ///< where the video goes (after a fallback: the .avi path)
  const std::string& codec() const;  ///< "MJPG", "avc1" or "mp4v"
  const std::string& note() const;   ///< the fallback message, empty if there was none
  long long frames() const;          ///< frames written so far

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace bbn::io
