#pragma once
// What the frame-sequence commands (bbn video, bbn animate) share: the per-frame files' folders
// and names, the --stills list, and the comparison sheet of stills.
#include <string>
#include <vector>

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

/// One row of a comparison sheet: the stills side by side, each with its caption, under a title.
struct SheetRow {
  std::string title;
  std::vector<io::Panel> stills;
};
/// The rows one above the other, `gap` pixels apart, on white.
Raster still_sheet(const std::vector<SheetRow>& rows, int gap = 8);

}  // namespace bbn::cli
