// The per-frame files and the still sheet of bbn video and bbn animate (see frame_outputs.hpp).
#include "frame_outputs.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <filesystem>

#include "bbn/core/error.hpp"
#include "bbn/io/image.hpp"
#include "bbn/io/output.hpp"
#include "common.hpp"

namespace bbn::cli {

void prepare_dir(const std::string& dir, const char* option) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
    throw InputError(fmt::format("{} '{}': exists and is not a folder", option, dir));
  if (validate_only()) return;
  fs::create_directories(dir, ec);
  if (ec)
    throw InputError(
        fmt::format("{} '{}': cannot create the folder: {}", option, dir, ec.message()));
}

std::string frame_file(const std::string& dir, long long frame, const char* ext) {
  return (std::filesystem::path(dir) / fmt::format("frame_{:06d}.{}", frame, ext)).string();
}

std::vector<long long> parse_stills(const std::string& s) {
  std::vector<long long> out;
  std::size_t pos = 0;
  while (pos <= s.size()) {
    const std::size_t end = std::min(s.find(',', pos), s.size());
    const std::string item = s.substr(pos, end - pos);
    std::size_t used = 0;
    long long k = -1;
    try {
      k = std::stoll(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != item.size() || item.empty() || k < 0)
      throw InputError(fmt::format(
          "--stills '{}': expected frame numbers separated by commas, such as 0,25,50", s));
    out.push_back(k);
    pos = end + 1;
  }
  if (out.size() > 6) throw InputError("--stills: at most 6 frames fit on the sheet");
  return out;
}

Raster still_sheet(const std::vector<SheetRow>& rows, int gap) {
  constexpr int kPanelGap = 16;  // side_by_side's
  std::vector<Raster> pictures;
  pictures.reserve(rows.size());
  for (const SheetRow& r : rows) {
    // A still narrower than its caption is centred on white as wide as the caption, and a row
    // narrower than its title gets a white margin on the right: no text is cut or overlaps.
    std::vector<io::Panel> panels;
    int width = kPanelGap;
    for (const io::Panel& p : r.stills) {
      const int need = io::text_width(p.caption) + 4;
      if (need <= p.image.width) {
        panels.push_back(p);
      } else {
        Raster wide(need, p.image.height, p.image.channels, 1.f);
        const int x0 = (need - p.image.width) / 2;
        for (int y = 0; y < p.image.height; ++y)
          for (int x = 0; x < p.image.width; ++x)
            for (int c = 0; c < p.image.channels; ++c) wide.at(x0 + x, y, c) = p.image.at(x, y, c);
        panels.push_back({std::move(wide), p.caption});
      }
      width += panels.back().image.width + kPanelGap;
    }
    const int need = io::text_width(r.title) + 2 * kPanelGap;
    if (need > width)
      panels.push_back({Raster(std::max(1, need - width - kPanelGap), 1, 1, 1.f), ""});
    pictures.push_back(io::side_by_side(panels, r.title, kPanelGap));
  }
  return io::stacked(pictures, gap);
}

void prepare_frame_dirs(const FrameFiles& files) {
  if (!files.points_dir.empty()) prepare_dir(files.points_dir, "--points-dir");
  if (!files.svg_dir.empty()) prepare_dir(files.svg_dir, "--svg-dir");
  if (!files.png_dir.empty()) prepare_dir(files.png_dir, "--png-dir");
}

void check_video_output(const std::string& path, const char* command) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& ch : ext) ch = char(std::tolower(static_cast<unsigned char>(ch)));
  if (ext != ".avi" && ext != ".mp4")
    throw InputError(fmt::format(
        "-o '{}': bbn {} writes .avi (Motion-JPEG) or .mp4; give -o a name ending in one", path,
        command));
}

Raster write_frame_outputs(const FrameFiles& files, long long k, const StippleResult& r, bool video,
                           const std::function<std::string()>& points,
                           const std::vector<long long>& stills, double still_scale,
                           std::vector<std::pair<long long, Raster>>& kept, bool& is_still) {
  Raster render = video || !files.png_dir.empty() ? render_stipple(r, files.scale) : Raster();
  if (!files.points_dir.empty())
    io::write_output(frame_file(files.points_dir, k, "csv"), io::Format::Csv, points());
  if (!files.svg_dir.empty())
    io::write_output(frame_file(files.svg_dir, k, "svg"), io::Format::Svg, stipple_svg(r));
  if (!files.png_dir.empty())
    io::write_output(frame_file(files.png_dir, k, "png"), io::Format::Png, io::encode_png(render));
  is_still = std::find(stills.begin(), stills.end(), k) != stills.end();
  if (is_still) kept.emplace_back(k, render_stipple(r, still_scale));
  return render;
}

}  // namespace bbn::cli
