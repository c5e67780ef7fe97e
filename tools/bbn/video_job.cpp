// bbn video's run over one clip with one metric (see video_job.hpp).
#include "video_job.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <future>

#include "bbn/core/error.hpp"
#include "bbn/io/image.hpp"
#include "bbn/io/output.hpp"
#include "bbn/io/plot.hpp"
#include "bbn/io/points_csv.hpp"
#include "common.hpp"
#include "frame_outputs.hpp"

namespace bbn::cli {

namespace {

std::string points_bytes(const VideoStippler& v) {
  std::vector<io::ExtraColumn> lead{{"id", {}}};
  lead[0].values.assign(v.ids().begin(), v.ids().end());
  return io::format_points(v.current().sampling.samples, dot_columns(v.current()), lead);
}

}  // namespace

nlohmann::json frame_stats_json(const FrameStats& s, bool measured) {
  nlohmann::json j;
  j["frame"] = s.frame;
  j["count"] = s.count;
  j["target"] = s.target;
  j["advected"] = s.advected;
  j["left_frame"] = s.left_frame;
  j["removed"] = s.removed;
  j["added"] = s.added;
  j["survival"] = s.survival;
  j["saturated"] = s.saturated;
  j["rounds"] = s.rounds;
  j["weighted_area"] = s.weighted_area;
  j["seconds"] = s.seconds;
  j["plan_seconds"] = s.plan_seconds;
  j["flow_seconds"] = s.flow_seconds;
  j["remove_seconds"] = s.remove_seconds;
  j["add_seconds"] = s.add_seconds;
  j["dots_seconds"] = s.dots_seconds;
  j["measure_seconds"] = s.measure_seconds;
  if (measured) {
    j["rho"] = s.rho;
    j["rho_spatial"] = s.rho_spatial;
    j["rho_bilateral"] = s.rho_bilateral;
    j["tone_psnr"] = s.tone_psnr;
    j["edge_fraction"] = s.edge_fraction;
    j["edge_area_fraction"] = s.edge_area_fraction;
    j["flicker"] = s.flicker;
    j["flicker_input"] = s.flicker_input;
  }
  return j;
}

void VideoSummary::add(const FrameStats& s) {
  ++frames;
  count_min = std::min(count_min, s.count), count_max = std::max(count_max, s.count);
  rho_min = std::min(rho_min, s.rho), rho_sum += s.rho;
  edge_sum += s.edge_fraction, edge_area_sum += s.edge_area_fraction, tone_sum += s.tone_psnr;
  if (s.frame > 0) {
    survival_sum += s.survival, survival_min = std::min(survival_min, s.survival);
    flicker_sum += s.flicker, flicker_input_sum += s.flicker_input;
  }
}

VideoStippleOptions video_options(const VideoArgs& a, StippleMetric metric) {
  VideoStippleOptions o;
  o.stipple = a.look.options(std::size_t(a.n), metric);
  o.flow = parse_flow_method(a.flow);
  // The measures are report content: without a report (or a sheet) they are not computed.
  o.measure = !a.no_measures && (!a.report.empty() || !a.compare.empty());
  o.measure_options = a.look.measure_options();
  o.fill_failures = a.fill_failures;
  o.temporal_blend = a.temporal_blend;
  return o;
}

Stylized stylize(const VideoArgs& a, StippleMetric metric, io::VideoWriter* writer,
                 const std::vector<long long>& stills, double still_scale) {
  const auto t_start = std::chrono::steady_clock::now();
  const VideoStippleOptions o = video_options(a, metric);
  Stylized out;
  io::VideoReader in(a.input);
  out.info = in.info();
  if (double(out.info.width) * out.info.height > a.look.image.max_pixels)
    throw InputError(fmt::format("'{}': frames of {}×{} are over --max-pixels ({:.0f})", a.input,
                                 out.info.width, out.info.height, a.look.image.max_pixels));
  if (a.start_frame > 0 && !in.skip(a.start_frame))
    throw InputError(fmt::format("--start-frame {}: '{}' has only {} frames", a.start_frame,
                                 a.input, in.position()));
  long long total = out.info.frame_count > 0 ? out.info.frame_count - a.start_frame : -1;
  if (a.max_frames > 0) total = total > 0 ? std::min(total, a.max_frames) : a.max_frames;
  VideoStippler v(o);
  VideoSummary& sum = out.sum;
  const ProgressCallback bar = progress_bar(fmt::format("video ({})", to_string(metric)), [&] {
    const double s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
    return fmt::format("frame {}{}  {:.1f} frames/s", sum.frames,
                       total > 0 ? fmt::format("/{}", total) : std::string(),
                       s > 0 ? double(sum.frames) / s : 0.0);
  });
  // Decoding the next frame and encoding the last render run on a thread of their own while the
  // frame in between is stylized (the stylizer's own work is parallel; decoding and encoding are
  // serial in FFmpeg): the frames and their order are the same, the wall clock shorter.
  io::VideoFrame frame, next;
  Raster pending;  // the last render, not yet encoded
  auto more = [&] { return a.max_frames < 0 || sum.frames < a.max_frames; };
  bool have = more() && in.read(next);
  while (have) {
    std::swap(frame, next);
    const bool want_next = a.max_frames < 0 || sum.frames + 1 < a.max_frames;
    auto side = std::async(std::launch::async, [&] {
      if (writer && !pending.empty()) writer->write(pending);
      return want_next && in.read(next);
    });
    try {
      v.step(frame.rgb, frame.grey);
    } catch (...) {
      side.wait();
      throw;
    }
    const StippleResult& r = v.current();
    const long long k = v.frames() - 1;
    bool is_still = false;
    Raster render = write_frame_outputs(
        {a.points_dir, a.svg_dir, a.png_dir, a.scale}, k, r, writer != nullptr,
        [&] { return points_bytes(v); }, stills, still_scale, out.stills, is_still);
    if (is_still) out.still_stats.push_back(v.stats());
    sum.add(v.stats());
    out.per_frame.push_back(frame_stats_json(v.stats(), o.measure));
    if (bar) bar(total > 0 ? std::min(0.999, double(sum.frames) / double(total)) : 0.0);
    have = side.get();  // rethrows a decoding or encoding error
    pending = std::move(render);
  }
  if (writer && !pending.empty()) writer->write(pending);
  end_progress();
  if (sum.frames == 0)
    throw InputError(
        fmt::format("'{}': no frames to stylize after --start-frame {}", a.input, a.start_frame));
  if (writer) writer->finish();
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  out.radius = v.radius();
  out.metric = v.current().bilateral;
  return out;
}

void add_summary_keys(nlohmann::json& j, const VideoSummary& sum, double seconds, double radius,
                      long long n, bool measured) {
  j["frames"] = sum.frames;
  j["frames_per_second"] = double(sum.frames) / seconds;
  j["radius"] = radius;
  j["fixed"] = "radius";
  const long long later = sum.frames - 1;  // frames with a previous one
  j["mean_survival"] = later > 0 ? sum.survival_sum / double(later) : 1.0;
  j["min_survival"] = later > 0 ? sum.survival_min : 1.0;
  j["count_min"] = sum.count_min;
  j["count_max"] = sum.count_max;
  j["count_drift_min"] = double(sum.count_min) / double(n) - 1;
  j["count_drift_max"] = double(sum.count_max) / double(n) - 1;
  if (measured) {
    const double f = double(sum.frames);
    j["rho_min"] = sum.rho_min;
    j["rho_mean"] = sum.rho_sum / f;
    j["edge_fraction_mean"] = sum.edge_sum / f;
    j["edge_area_fraction_mean"] = sum.edge_area_sum / f;
    j["tone_psnr_mean"] = sum.tone_sum / f;
    j["flicker"] = later > 0 ? sum.flicker_sum / double(later) : 0.0;
    j["flicker_input"] = later > 0 ? sum.flicker_input_sum / double(later) : 0.0;
    j["flicker_ratio"] = sum.flicker_input_sum > 0 ? sum.flicker_sum / sum.flicker_input_sum : 0.0;
  }
}

void add_video_summary(nlohmann::json& j, const Stylized& s, long long n, bool measured) {
  add_summary_keys(j, s.sum, s.seconds, s.radius, n, measured);
  j["per_frame"] = s.per_frame;
}

Raster video_compare_sheet(const std::vector<std::pair<std::string, const Stylized*>>& runs) {
  std::vector<SheetRow> rows;
  for (const auto& [name, s] : runs) {
    SheetRow row;
    for (std::size_t k = 0; k < s->stills.size(); ++k) {
      const FrameStats& st = s->still_stats[k];
      row.stills.push_back(
          {s->stills[k].second,
           fmt::format("#{} N {} SURV {:.3f} RHO {:.3f} EDGE {:.3f}", s->stills[k].first, st.count,
                       st.survival, st.rho, st.edge_fraction)});
    }
    const long long later = s->sum.frames - 1;
    row.title = fmt::format(
        "{}: {} FRAMES, MEAN SURVIVAL {:.3f}, FLICKER {:.4f} (INPUT {:.4f}), EDGE {:.3f}", name,
        s->sum.frames, later > 0 ? s->sum.survival_sum / double(later) : 1.0,
        later > 0 ? s->sum.flicker_sum / double(later) : 0.0,
        later > 0 ? s->sum.flicker_input_sum / double(later) : 0.0,
        s->sum.edge_sum / double(s->sum.frames));
    rows.push_back(std::move(row));
  }
  return still_sheet(rows, 8);
}

}  // namespace bbn::cli
