#pragma once
// What the frame-sequence commands (bbn video, bbn animate) share: the per-frame files' folders
// and names, the --stills list, and the comparison sheet of stills.
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "bbn/apps/stipple.hpp"
#include "bbn/core/raster.hpp"
#include "bbn/io/plot.hpp"

namespace bbn::cli {

/// A folder for per-frame files (`option` names it in messages): created if missing, with its
/// parents (not under --dry-run); an existing non-folder is an InputError.
void prepare_dir(const std::string& dir, const char* option);

/// DIR/frame_000012.EXT: the name of frame `frame`'s file.
std::string frame_file(const std::string& dir, long long frame, const char* ext);

/// --stills K1,K2,…: frame indices (from the first processed frame, ≥ 0), at most 6 (what fits
/// on a sheet). InputError for anything else.
std::vector<long long> parse_stills(const std::string& s);

/// Where a frame-sequence run writes its per-frame files (empty: not written) and at what scale
/// it renders the frames.
struct FrameFiles {
  std::string points_dir, svg_dir, png_dir;
  double scale = 1;
};
/// prepare_dir for each per-frame folder given (--points-dir, --svg-dir, --png-dir).
void prepare_frame_dirs(const FrameFiles& files);
/// -o of a frame-sequence command: a name ending in .avi (Motion-JPEG) or .mp4, any case;
/// InputError naming `command` otherwise.
void check_video_output(const std::string& path, const char* command);

/// Frame k's outputs: its render at `files.scale` (returned, for the video; empty when neither
/// `video` nor a PNG folder wants it), DIR/frame_K.csv (the bytes `points` makes), .svg and .png
/// through io::write_output, and, when k is among `stills`, its render at `still_scale` appended
/// to `kept` (the return of `true` in `is_still` says so).
Raster write_frame_outputs(const FrameFiles& files, long long k, const StippleResult& r, bool video,
                           const std::function<std::string()>& points,
                           const std::vector<long long>& stills, double still_scale,
                           std::vector<std::pair<long long, Raster>>& kept, bool& is_still);

/// One row of a comparison sheet: the stills side by side, each with its caption, under a title.
struct SheetRow {
  std::string title;
  std::vector<io::Panel> stills;
};
/// The rows one above the other, `gap` pixels apart, on white.
Raster still_sheet(const std::vector<SheetRow>& rows, int gap = 8);

}  // namespace bbn::cli
