#pragma once
// bbn video's run over one clip with one metric (shared by the plain run and --compare): decode,
// stylize, render, write, and the summary the report carries.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "bbn/apps/video_stipple.hpp"
#include "bbn/io/video.hpp"
#include "stipple_args.hpp"

namespace bbn::cli {

struct VideoArgs {
  std::string input, output, points_dir, svg_dir, png_dir, report, metric = "bilateral",
                                                                   flow = "dis", compare, stills;
  long long n = 20000, start_frame = 0, max_frames = -1;
  double scale = 1.0, fps = 0, temporal_blend = VideoStippleOptions{}.temporal_blend;
  int threads = 0, panel = 360, fill_failures = VideoStippleOptions{}.fill_failures;
  bool no_measures = false;
  StippleLook look;
};

/// The per-frame statistics summed up for the report's keys.
struct VideoSummary {
  long long frames = 0;
  double survival_sum = 0, survival_min = 1, rho_min = 1e300, rho_sum = 0, edge_sum = 0,
         edge_area_sum = 0, tone_sum = 0, flicker_sum = 0, flicker_input_sum = 0;
  std::size_t count_min = SIZE_MAX, count_max = 0;
  void add(const FrameStats& s);
};

struct Stylized {
  VideoSummary sum;
  nlohmann::json per_frame = nlohmann::json::array();
  double seconds = 0;  ///< decode to encode, wall clock
  double radius = 0;
  BilateralMetric metric{};
  io::VideoInfo info;
  std::vector<std::pair<long long, Raster>> stills;  ///< renders of the requested frames
  std::vector<FrameStats> still_stats;
};

/// The options of a run with `metric` (bilateral or adaptive).
VideoStippleOptions video_options(const VideoArgs& a, StippleMetric metric);

/// Stylizes a.input from a.start_frame, at most a.max_frames frames, with `metric`. Writes every
/// render to `writer` (if given) and the per-frame files of a.points_dir / a.svg_dir / a.png_dir;
/// keeps the renders of the frames listed in `stills` (indices from the first processed frame,
/// rendered at `still_scale`). InputError for a clip with no frame to stylize.
Stylized stylize(const VideoArgs& a, StippleMetric metric, io::VideoWriter* writer,
                 const std::vector<long long>& stills = {}, double still_scale = 1.0);

/// One frame's statistics as the report's per_frame entry (the measures only when `measured`).
nlohmann::json frame_stats_json(const FrameStats& s, bool measured);
/// The summary keys of sum.frames frames stylized in `seconds` (frames, frames_per_second,
/// radius, mean_survival, min_survival, count_min/max and their drift from n, and when
/// `measured` rho_min, rho_mean, edge_fraction_mean, tone_psnr_mean, flicker, …); not per_frame.
void add_summary_keys(nlohmann::json& j, const VideoSummary& sum, double seconds, double radius,
                      long long n, bool measured);
/// The report's summary keys of a run (frames, frames_per_second, mean_survival, …, flicker).
void add_video_summary(nlohmann::json& j, const Stylized& s, long long n, bool measured);

/// The comparison sheet: one row per run (bilateral, adaptive), the stills side by side with
/// their frame's survival, ρ and edge fraction, and the run's mean survival and flicker.
Raster video_compare_sheet(const std::vector<std::pair<std::string, const Stylized*>>& runs);

}  // namespace bbn::cli
