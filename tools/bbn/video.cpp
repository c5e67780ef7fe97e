// bbn video: a video as moving stipples (paper, Section 6.4): bilateral blue noise on the first
// frame, then per frame the samples advected with the optical flow, removed where they conflict
// and added where there are gaps; a stippled video out, per-frame points and SVGs, and a report of
// the temporal coherence (survival, flicker) and the per-frame quality (ρ, tone, edges).
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>

#include "bbn/core/error.hpp"
#include "bbn/io/file.hpp"
#include "bbn/io/image.hpp"
#include "bbn/io/output.hpp"
#include "common.hpp"
#include "frame_outputs.hpp"
#include "video_job.hpp"

namespace bbn::cli {

namespace {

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
  if (!(a.panel >= 64 && a.panel <= 2048))
    throw InputError(fmt::format("--panel must be in [64, 2048] pixels, got {}", a.panel));
  const bool compare = !a.compare.empty();
  no_effect_unless(c, "--stills", compare, "without --compare SHEET.png");
  no_effect_unless(c, "--panel", compare, "without --compare SHEET.png");
  if (!a.stills.empty()) parse_stills(a.stills);
  out.add_input(a.input);
  if (compare) {
    if (c.count("--metric"))
      throw InputError("--compare runs both metrics (bilateral and adaptive): drop --metric");
    for (const char* o : {"-o", "--points-dir", "--svg-dir", "--png-dir"})
      no_effect_unless(c, o, false, "with --compare (it writes the sheet and the report)");
    out.plan(a.compare, io::Format::Png, "--compare");
  } else {
    if (a.output.empty()) a.output = io::stem_path(a.input) + ".stipple.avi";
    check_video_output(a.output, "video");
  }
  if (!a.report.empty()) out.plan(a.report, io::Format::Json, "--report");
  prepare_frame_dirs({a.points_dir, a.svg_dir, a.png_dir, a.scale});
}

void add_common_keys(nlohmann::json& j, const VideoArgs& a, const Stylized& s,
                     const VideoStippleOptions& o) {
  add_run_keys(j, "video", std::size_t(a.n), s.seconds, s.metric, o.stipple.seed, thread_count());
  j["input"] = a.input;
  j["width"] = s.info.width;
  j["height"] = s.info.height;
  j["input_fps"] = s.info.fps;
  j["start_frame"] = a.start_frame;
  j["feature"] = to_string(o.stipple.feature);
  j["color"] = o.stipple.color;
  j["flow"] = to_string(o.flow);
  j["conflict"] = to_string(stipple_conflict(o.stipple));
  j["gamma"] = o.stipple.tone.gamma;
  j["tone"] = tone_json(o.stipple.tone, o.stipple.tone.levels);  // auto-levels: per frame
  j["dots"] = to_string(o.stipple.dot_mode);
}

void run_compare(const VideoArgs& a, io::OutputSet& out) {
  std::vector<long long> stills =
      a.stills.empty() ? std::vector<long long>{} : parse_stills(a.stills);
  io::VideoReader probe(a.input);  // the clip's length and size, read once for both runs
  if (stills.empty()) {  // first, middle and last of the window (a guess if the length is unknown)
    long long total = probe.info().frame_count > 0 ? probe.info().frame_count - a.start_frame : 30;
    if (a.max_frames > 0) total = std::min(total, a.max_frames);
    total = std::max<long long>(total, 1);
    stills = {0, (total - 1) / 2, total - 1};
    stills.erase(std::unique(stills.begin(), stills.end()), stills.end());
  }
  std::vector<Stylized> runs;
  const double scale = double(a.panel) / std::max(probe.info().width, probe.info().height);
  for (StippleMetric m : {StippleMetric::Bilateral, StippleMetric::Adaptive})
    runs.push_back(stylize(a, m, nullptr, stills, scale));
  for (std::size_t k = 0; k < stills.size(); ++k)
    if (k >= runs[0].stills.size())
      throw InputError(fmt::format("--stills: frame {} is past the end of the clip ({} frames)",
                                   stills[k], runs[0].sum.frames));
  std::string sigma = a.look.sigma_v;
  for (char& ch : sigma) ch = char(std::toupper(static_cast<unsigned char>(ch)));
  const Raster sheet =
      video_compare_sheet({{"BILATERAL SIGMA_V " + sigma, &runs[0]}, {"ADAPTIVE", &runs[1]}});
  out.put(a.compare, io::Format::Png, io::encode_png(sheet));
  if (!a.report.empty()) {
    nlohmann::json j;
    const VideoStippleOptions o = video_options(a, StippleMetric::Bilateral);
    add_common_keys(j, a, runs[0], o);
    j["compare"] = a.compare;
    j["stills"] = stills;
    for (std::size_t k = 0; k < runs.size(); ++k) {
      nlohmann::json e;
      e["metric"] = k == 0 ? "bilateral" : "adaptive";
      e["sigma_v"] = sigma_json(runs[k].metric.sigma_v);
      add_video_summary(e, runs[k], a.n, !a.no_measures);
      j["runs"].push_back(e);
    }
    j["peak_memory_mib"] = peak_memory_mib();
    out.put(a.report, io::Format::Json, report_bytes(j));
  }
  out.commit();
  print_written(out, {a.compare, a.report});
}

void run(VideoArgs a, const CLI::App& c) {
  io::OutputSet out;
  check(a, c, out);
  if (validate_only()) return;
  const auto limit = limit_threads(a.threads);
  if (!a.compare.empty()) return run_compare(a, out);
  const StippleMetric metric = parse_stipple_metric(a.metric);
  const VideoStippleOptions o = video_options(a, metric);
  io::VideoWriterOptions wo;
  {
    io::VideoReader probe(a.input);  // the size and rate for the writer, and the input checks
    wo.width = std::max(1, int(std::lround(probe.info().width * a.scale)));
    wo.height = std::max(1, int(std::lround(probe.info().height * a.scale)));
    wo.fps = a.fps > 0 ? a.fps : probe.info().fps;
  }
  wo.color = o.stipple.color;
  io::VideoWriter writer(a.output, wo, {a.input});
  if (!writer.note().empty()) std::fprintf(stderr, "note: %s\n", writer.note().c_str());
  const Stylized s = stylize(a, metric, &writer);
  if (!a.report.empty()) {
    nlohmann::json j;
    add_common_keys(j, a, s, o);
    j["output"] = writer.path();
    j["codec"] = writer.codec();
    if (!writer.note().empty()) j["note"] = writer.note();
    j["metric"] = to_string(o.stipple.metric);
    add_video_summary(j, s, a.n, o.measure && !a.no_measures);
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
      "  bbn video vtest.avi --compare sheet.png --stills 0,40,80 --report r.json\n"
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
  c->add_option("--png-dir", a->png_dir, "write DIR/frame_000000.png, … (the video's frames)");
  c->add_option("--compare", a->compare,
                "write a sheet of stills, bilateral above adaptive (runs both; no video)");
  c->add_option("--stills", a->stills,
                "--compare: the frames on the sheet, e.g. 0,25,50 [default: first, middle, last]");
  c->add_option("--panel", a->panel, "--compare: longer side of each still, pixels")
      ->capture_default_str();
  c->add_option("--start-frame", a->start_frame, "skip this many frames first")
      ->capture_default_str();
  c->add_option("--max-frames", a->max_frames, "stylize at most this many frames");
  c->add_option("--report", a->report, "JSON report (per-frame measures and their summary)");
  c->add_option("--scale", a->scale, "size of the output video relative to the input")
      ->capture_default_str();
  c->add_option("--fps", a->fps, "frame rate of the output video [default: the input's]");
  c->add_flag("--no-measures", a->no_measures,
              "skip the per-frame measures (ρ, tone, edges, flicker) even with --report: faster "
              "(without --report they are not computed anyway)");
  c->add_option("--fill-failures", a->fill_failures,
                "failed darts in a row after which the fill gives up on a cell (1: fills the holes "
                "motion opens, fast; higher: fuller, slower)")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  c->add_option("--temporal-blend", a->temporal_blend,
                "blend each frame with the previous one warped along the flow, this weight on the "
                "previous (0: off): steadier dots on noisy video")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 0.95));
  c->add_option("--threads", a->threads, kThreadsHelp)->capture_default_str();
  a->look.add_to(*c);
  c->callback([a, c] { run(*a, *c); });
}

}  // namespace bbn::cli
