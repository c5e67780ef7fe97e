// bbn video: a video as moving stipples (paper, Section 6.4): bilateral blue noise on the first
// frame, then per frame the samples advected with the optical flow, removed where they conflict
// and added where there are gaps; a stippled video out, per-frame points and SVGs, and a report of
// the temporal coherence (survival, flicker) and the per-frame quality (ρ, tone, edges).
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>

#include "bbn/apps/video_stipple.hpp"
#include "bbn/core/error.hpp"
#include "bbn/io/file.hpp"
#include "bbn/io/output.hpp"
#include "bbn/io/points_csv.hpp"
#include "bbn/io/video.hpp"
#include "common.hpp"
#include "stipple_args.hpp"

namespace bbn::cli {

namespace {

struct VideoArgs {
  std::string input, output, points_dir, svg_dir, report, metric = "bilateral", flow = "dis";
  long long n = 20000, start_frame = 0, max_frames = -1;
  double scale = 1.0, fps = 0;
  int threads = 0;
  bool no_measures = false;
  StippleLook look;
};

std::filesystem::path frame_file(const std::string& dir, long long frame, const char* ext) {
  return std::filesystem::path(dir) / fmt::format("frame_{:06d}.{}", frame, ext);
}

// A folder for per-frame files: created if missing (with its parents); an existing non-folder is
// an error. Returns nothing; throws InputError.
void prepare_dir(const std::string& dir, const char* option) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
    throw InputError(fmt::format("{} '{}': exists and is not a folder", option, dir));
  if (validate_only()) return;
  fs::create_directories(dir, ec);
  if (ec) throw InputError(fmt::format("{} '{}': cannot create the folder: {}", option, dir,
                                       ec.message()));
}

std::string points_bytes(const VideoStippler& v) {
  const StippleResult& r = v.current();
  const std::size_t n = r.size();
  std::vector<io::ExtraColumn> lead{{"id", {}}};
  lead[0].values.assign(v.ids().begin(), v.ids().end());
  std::vector<io::ExtraColumn> extra{
      {"dot_radius_px", {}}, {"dot_red", {}}, {"dot_green", {}}, {"dot_blue", {}}};
  for (auto& e : extra) e.values.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    extra[0].values[i] = r.dot_radii[i];
    for (int c = 0; c < 3; ++c)
      extra[1 + c].values[i] = r.dot_colors.empty() ? 0.0 : r.dot_colors[3 * i + c];
  }
  return io::format_points(r.sampling.samples, extra, lead);
}

nlohmann::json frame_json(const FrameStats& s, bool measured) {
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
  j["weighted_area"] = s.weighted_area;
  j["seconds"] = s.seconds;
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

struct Summary {
  long long frames = 0;
  double survival_sum = 0, survival_min = 1, rho_min = 1e300, rho_sum = 0, edge_sum = 0,
         tone_sum = 0, flicker_sum = 0, flicker_input_sum = 0;
  std::size_t count_min = SIZE_MAX, count_max = 0;
  void add(const FrameStats& s) {
    ++frames;
    count_min = std::min(count_min, s.count), count_max = std::max(count_max, s.count);
    rho_min = std::min(rho_min, s.rho), rho_sum += s.rho;
    edge_sum += s.edge_fraction, tone_sum += s.tone_psnr;
    if (s.frame > 0) {
      survival_sum += s.survival, survival_min = std::min(survival_min, s.survival);
      flicker_sum += s.flicker, flicker_input_sum += s.flicker_input;
    }
  }
};

void check(VideoArgs& a, const CLI::App& c, io::OutputSet& out) {
  const StippleMetric metric = parse_stipple_metric(a.metric);
  if (metric != StippleMetric::Bilateral && metric != StippleMetric::Adaptive)
    throw InputError(fmt::format(
        "--metric '{}': bbn video runs bilateral or adaptive (the Vanderhaeghe-style baseline)",
        a.metric));
  a.look.check(c, {metric}, a.n);
  parse_flow_method(a.flow);
  if (a.start_frame < 0)
    throw InputError(fmt::format("--start-frame must be 0 or more, got {}", a.start_frame));
  if (c.count("--max-frames") && a.max_frames <= 0)
    throw InputError(fmt::format("--max-frames must be at least 1, got {}", a.max_frames));
  if (!(a.scale > 0 && a.scale <= 8))
    throw InputError(fmt::format("--scale must be in (0, 8], got {}", a.scale));
  if (c.count("--fps") && !(a.fps > 0 && a.fps <= 1000))
    throw InputError(fmt::format("--fps must be in (0, 1000], got {}", a.fps));
  if (a.output.empty()) a.output = io::stem_path(a.input) + ".stipple.avi";
  const std::string ext = std::filesystem::path(a.output).extension().string();
  std::string lower = ext;
  for (char& ch : lower) ch = char(std::tolower(static_cast<unsigned char>(ch)));
  if (lower != ".avi" && lower != ".mp4")
    throw InputError(fmt::format(
        "-o '{}': bbn video writes .avi (Motion-JPEG) or .mp4; give -o a name ending in one",
        a.output));
  out.add_input(a.input);
  if (!a.report.empty()) out.plan(a.report, io::Format::Json, "--report");
  if (!a.points_dir.empty()) prepare_dir(a.points_dir, "--points-dir");
  if (!a.svg_dir.empty()) prepare_dir(a.svg_dir, "--svg-dir");
}

void run(VideoArgs a, const CLI::App& c) {
  io::OutputSet out;
  check(a, c, out);
  if (validate_only()) return;
  const auto limit = limit_threads(a.threads);
  const auto t_start = std::chrono::steady_clock::now();

  VideoStippleOptions o;
  o.stipple = a.look.options(std::size_t(a.n), parse_stipple_metric(a.metric));
  o.flow = parse_flow_method(a.flow);
  o.measure = !a.no_measures;
  o.measure_options = a.look.measure_options();

  io::VideoReader in(a.input);
  const io::VideoInfo info = in.info();
  if (double(info.width) * info.height > a.look.image.max_pixels)
    throw InputError(fmt::format("'{}': frames of {}×{} are over --max-pixels ({:.0f})", a.input,
                                 info.width, info.height, a.look.image.max_pixels));
  if (a.start_frame > 0 && !in.skip(a.start_frame))
    throw InputError(fmt::format("--start-frame {}: '{}' has only {} frames", a.start_frame,
                                 a.input, in.position()));
  io::VideoWriterOptions wo;
  wo.width = std::max(1, int(std::lround(info.width * a.scale)));
  wo.height = std::max(1, int(std::lround(info.height * a.scale)));
  wo.fps = a.fps > 0 ? a.fps : info.fps;
  wo.color = o.stipple.color;
  io::VideoWriter writer(a.output, wo, {a.input});
  if (!writer.note().empty()) std::fprintf(stderr, "note: %s\n", writer.note().c_str());

  long long total = info.frame_count > 0 ? info.frame_count - a.start_frame : -1;
  if (a.max_frames > 0) total = total > 0 ? std::min(total, a.max_frames) : a.max_frames;
  VideoStippler v(o);
  io::VideoFrame frame;
  Summary sum;
  const auto t_frames = std::chrono::steady_clock::now();
  const ProgressCallback bar = progress_bar("video", [&] {
    const double s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t_frames).count();
    return fmt::format("frame {}{}  {:.1f} frames/s", sum.frames,
                       total > 0 ? fmt::format("/{}", total) : std::string(),
                       s > 0 ? double(sum.frames) / s : 0.0);
  });
  nlohmann::json per_frame = nlohmann::json::array();
  while ((a.max_frames < 0 || sum.frames < a.max_frames) && in.read(frame)) {
    v.step(frame.rgb, frame.grey);
    const StippleResult& r = v.current();
    writer.write(render_stipple(r, a.scale));
    const long long k = v.frames() - 1;
    if (!a.points_dir.empty())
      io::write_output(frame_file(a.points_dir, k, "csv").string(), io::Format::Csv,
                       points_bytes(v));
    if (!a.svg_dir.empty())
      io::write_output(frame_file(a.svg_dir, k, "svg").string(), io::Format::Svg,
                       stipple_svg(r));
    sum.add(v.stats());
    per_frame.push_back(frame_json(v.stats(), o.measure));
    if (bar) bar(total > 0 ? std::min(0.999, double(sum.frames) / double(total)) : 0.0);
  }
  end_progress();
  if (sum.frames == 0)
    throw InputError(fmt::format("'{}': no frames to stylize after --start-frame {}", a.input,
                                 a.start_frame));
  writer.finish();
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  const double fps = double(sum.frames) / seconds;
  std::fprintf(stderr, "%lld frames in %.1f s (%.1f frames per second)\n", sum.frames, seconds,
               fps);
  if (!a.report.empty()) {
    nlohmann::json j;
    const StippleResult& r = v.current();
    add_run_keys(j, "video", std::size_t(a.n), seconds, r.bilateral, o.stipple.seed,
                 thread_count());
    j["input"] = a.input;
    j["width"] = info.width;
    j["height"] = info.height;
    j["input_fps"] = info.fps;
    j["start_frame"] = a.start_frame;
    j["output"] = writer.path();
    j["codec"] = writer.codec();
    if (!writer.note().empty()) j["note"] = writer.note();
    j["metric"] = to_string(o.stipple.metric);
    j["feature"] = to_string(o.stipple.feature);
    j["color"] = o.stipple.color;
    j["flow"] = to_string(o.flow);
    j["conflict"] = to_string(stipple_conflict(o.stipple));
    j["gamma"] = o.stipple.gamma;
    j["dots"] = to_string(o.stipple.dot_mode);
    j["radius"] = v.radius();
    j["fixed"] = "radius";
    j["frames"] = sum.frames;
    j["frames_per_second"] = fps;
    const long long later = sum.frames - 1;  // frames with a previous one
    j["mean_survival"] = later > 0 ? sum.survival_sum / double(later) : 1.0;
    j["min_survival"] = later > 0 ? sum.survival_min : 1.0;
    j["count_min"] = sum.count_min;
    j["count_max"] = sum.count_max;
    j["count_drift_min"] = double(sum.count_min) / double(a.n) - 1;
    j["count_drift_max"] = double(sum.count_max) / double(a.n) - 1;
    if (o.measure) {
      j["rho_min"] = sum.rho_min;
      j["rho_mean"] = sum.rho_sum / double(sum.frames);
      j["edge_fraction_mean"] = sum.edge_sum / double(sum.frames);
      j["tone_psnr_mean"] = sum.tone_sum / double(sum.frames);
      j["flicker"] = later > 0 ? sum.flicker_sum / double(later) : 0.0;
      j["flicker_input"] = later > 0 ? sum.flicker_input_sum / double(later) : 0.0;
      j["flicker_ratio"] = sum.flicker_input_sum > 0 ? sum.flicker_sum / sum.flicker_input_sum
                                                      : 0.0;
    }
    j["per_frame"] = per_frame;
    j["peak_memory_mib"] = peak_memory_mib();
    out.put(a.report, io::Format::Json, report_bytes(j));
  }
  out.commit();
  print_written(out, {writer.path(), a.report});
}

}  // namespace

void register_video(CLI::App& app) {
  auto a = std::make_shared<VideoArgs>();
  auto* c = app.add_subcommand(
      "video", "Stipple a video: blue-noise dots that move with it (optical flow, Section 6.4)");
  c->footer(
      "Examples:\n"
      "  bbn video clip.mp4                         writes clip.stipple.avi (Motion-JPEG)\n"
      "  bbn video vtest.avi -n 20000 -o out.mp4 --report r.json\n"
      "  bbn video tree.avi --metric adaptive -o plain.avi     (σv = inf: the baseline)\n"
      "  bbn video clip.mp4 --color --feature rgb --points-dir pts --max-frames 50\n"
      "Per frame: the dots move with the optical flow, dots that now conflict under the frame's\n"
      "bilateral distance are removed (the older survives, so ids persist) and dart throwing\n"
      "fills the gaps. The radius stays that of the first frame, so the dot count follows the\n"
      "frame's darkness and features. The report holds frames, frames_per_second, mean_survival,\n"
      "min_survival, rho_min, rho_mean, count_min, count_max, edge_fraction_mean, tone_psnr_mean,\n"
      "flicker (and per_frame). Points files: DIR/frame_000000.csv, … with columns id,x,y,…");
  c->add_option("input", a->input, "video file (anything OpenCV's FFmpeg backend reads)")
      ->required();
  c->add_option("-n", a->n, "dots in the first frame (later frames follow the content)")
      ->capture_default_str();
  c->add_option("-o,--output", a->output,
                "stippled video: .avi (Motion-JPEG) or .mp4 (falls back to .avi if OpenCV "
                "cannot encode MP4) [default: INPUT.stipple.avi]");
  c->add_option("--metric", a->metric, "bilateral (default) | adaptive (σv = inf, the baseline)")
      ->capture_default_str();
  c->add_option("--flow", a->flow, "optical flow: dis (fast, default) | farneback")
      ->capture_default_str();
  c->add_option("--points-dir", a->points_dir,
                "write DIR/frame_000000.csv, … (id,x,y,v…,radius,dot_radius_px,dot_rgb)");
  c->add_option("--svg-dir", a->svg_dir, "write DIR/frame_000000.svg, …");
  c->add_option("--start-frame", a->start_frame, "skip this many frames first")
      ->capture_default_str();
  c->add_option("--max-frames", a->max_frames, "stylize at most this many frames");
  c->add_option("--report", a->report, "JSON report (per-frame measures and their summary)");
  c->add_option("--scale", a->scale, "size of the output video relative to the input")
      ->capture_default_str();
  c->add_option("--fps", a->fps, "frame rate of the output video [default: the input's]");
  c->add_flag("--no-measures", a->no_measures,
              "skip the per-frame measures (ρ, tone, edges, flicker): faster");
  c->add_option("--threads", a->threads, kThreadsHelp)->capture_default_str();
  a->look.add_to(*c);
  c->callback([a, c] { run(*a, *c); });
}

}  // namespace bbn::cli
