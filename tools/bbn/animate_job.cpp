// bbn animate's run of one method over the frames (see animate_job.hpp).
#include "animate_job.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <future>
#include <tuple>

#include "bbn/core/error.hpp"
#include "bbn/io/image.hpp"
#include "bbn/io/output.hpp"
#include "bbn/io/points_csv.hpp"
#include "common.hpp"

namespace bbn::cli {

namespace {

// id, x, y, the features, radius, dot_radius_px, dot_red/green/blue, then sx, sy, sz: the surface
// point s′ each sample draws (nan on the background).
std::string points_bytes(const MeshAnimator& m) {
  const StippleResult& r = m.current();
  std::vector<io::ExtraColumn> lead{{"id", {}}};
  lead[0].values.assign(m.ids().begin(), m.ids().end());
  std::vector<io::ExtraColumn> extra = dot_columns(r);
  const std::vector<double>& sp = m.surface_points();
  const std::size_t n = r.size();
  for (int d = 0; d < 3; ++d) {
    io::ExtraColumn c{std::string("s") + "xyz"[d], std::vector<double>(n)};
    for (std::size_t i = 0; i < n; ++i) c.values[i] = sp[3 * i + d];
    extra.push_back(std::move(c));
  }
  return io::format_points(r.sampling.samples, extra, lead);
}

// bbn video's per-frame entry plus what the camera saw and the line fidelity.
nlohmann::json frame_json(const AnimateFrameStats& s, bool measured) {
  nlohmann::json j = frame_stats_json(s, measured);
  j["angle"] = s.angle;
  j["object_count"] = s.object_count;
  j["hidden"] = s.hidden;
  j["render_seconds"] = s.render_seconds;
  if (measured) {
    j["silhouette_fraction"] = s.silhouette_fraction;
    j["silhouette_area_fraction"] = s.silhouette_area_fraction;
    j["crease_fraction"] = s.crease_fraction;
    j["crease_area_fraction"] = s.crease_area_fraction;
  }
  return j;
}

}  // namespace

std::pair<int, int> parse_frame_size(const std::string& s) {
  const std::size_t x = s.find_first_of("xX");
  int w = 0, h = 0;
  bool ok = x != std::string::npos && x > 0 && x + 1 < s.size();
  if (ok) {
    try {
      std::size_t uw = 0, uh = 0;
      const std::string ws = s.substr(0, x), hs = s.substr(x + 1);
      w = std::stoi(ws, &uw);
      h = std::stoi(hs, &uh);
      ok = uw == ws.size() && uh == hs.size() && std::isdigit(static_cast<unsigned char>(ws[0])) &&
           std::isdigit(static_cast<unsigned char>(hs[0]));
    } catch (const std::exception&) {
      ok = false;
    }
  }
  if (!ok)
    throw InputError(
        fmt::format("--size '{}': expected WIDTHxHEIGHT in pixels, such as 640x480", s));
  if (w < 16 || h < 16 || w > 8192 || h > 8192)
    throw InputError(fmt::format("--size {}x{}: each side must be 16 to 8192 pixels", w, h));
  return {w, h};
}

CameraSpec camera_spec(const AnimateArgs& a) {
  if (a.up != "x" && a.up != "y" && a.up != "z")
    throw InputError(fmt::format("--up '{}': expected x, y or z", a.up));
  CameraSpec base;
  base.up = a.up[0];
  std::tie(base.width, base.height) = parse_frame_size(a.size);
  return parse_camera(a.camera, base);
}

std::string rotate_text(const AnimateArgs& a) {
  return a.rotate.empty() ? a.up + ":2" : a.rotate;
}

Spin spin_of(const AnimateArgs& a) {
  return parse_rotation(rotate_text(a));
}

std::vector<AnimateMethod> parse_methods(const std::string& s) {
  if (s.empty()) return all_animate_methods();
  std::vector<AnimateMethod> out;
  std::size_t pos = 0;
  while (pos <= s.size()) {
    const std::size_t end = std::min(s.find(',', pos), s.size());
    const AnimateMethod m = parse_animate_method(s.substr(pos, end - pos));
    if (std::find(out.begin(), out.end(), m) != out.end())
      throw InputError(fmt::format("--methods names '{}' twice", to_string(m)));
    out.push_back(m);
    pos = end + 1;
  }
  return out;
}

AnimateOptions animate_options(const AnimateArgs& a, AnimateMethod method) {
  AnimateOptions o;
  o.stipple = a.look.options(std::size_t(a.n), StippleMetric::Bilateral);
  o.method = method;
  o.alpha = a.alpha;
  o.camera = camera_spec(a);
  o.spin = spin_of(a);
  o.shading.background = a.background;
  o.crease_angle = a.crease_angle;
  o.supersample = a.supersample;
  o.fill_failures = a.fill_failures;
  // The measures are report content: without a report (or a sheet) they are not computed.
  o.measure = !a.no_measures && (!a.report.empty() || !a.compare.empty());
  o.measure_options = a.look.measure_options();
  return o;
}

void AnimateSummary::add(const AnimateFrameStats& s) {
  video.add(s);
  silhouette_sum += s.silhouette_fraction, silhouette_area_sum += s.silhouette_area_fraction;
  crease_sum += s.crease_fraction, crease_area_sum += s.crease_area_fraction;
  object_sum += double(s.object_count);
  if (s.frame > 0) hidden_sum += double(s.hidden);
}

Animated animate(const AnimateArgs& a, const TriangleMesh& mesh, AnimateMethod method,
                 io::VideoWriter* writer, const std::vector<long long>& stills,
                 double still_scale) {
  const auto t_start = std::chrono::steady_clock::now();
  const AnimateOptions o = animate_options(a, method);
  Animated out;
  out.method = method;
  MeshAnimator m(mesh, o);
  AnimateSummary& sum = out.sum;
  const ProgressCallback bar = progress_bar(fmt::format("animate ({})", to_string(method)), [&] {
    const double s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
    return fmt::format("frame {}/{}  {:.1f} frames/s", sum.video.frames, a.frames,
                       s > 0 ? double(sum.video.frames) / s : 0.0);
  });
  // Encoding the last render runs on a thread of its own while the next frame is rendered and
  // stippled (the animator's work is parallel, encoding is serial in FFmpeg): the same frames in
  // the same order, a shorter wall clock.
  Raster pending;  // the last render, not yet encoded
  for (long long k = 0; k < a.frames; ++k) {
    auto side = std::async(std::launch::async, [&] {
      if (writer && !pending.empty()) writer->write(pending);
    });
    try {
      m.step();
    } catch (...) {
      side.wait();
      throw;
    }
    const StippleResult& r = m.current();
    bool is_still = false;
    Raster render = write_frame_outputs(
        {a.points_dir, a.svg_dir, a.png_dir, a.scale}, k, r, writer != nullptr,
        [&] { return points_bytes(m); }, stills, still_scale, out.stills, is_still);
    if (is_still) out.still_stats.push_back(m.stats());
    sum.add(m.stats());
    out.per_frame.push_back(frame_json(m.stats(), o.measure));
    if (bar) bar(std::min(0.999, double(sum.video.frames) / double(a.frames)));
    side.get();  // rethrows an encoding error
    pending = std::move(render);
  }
  if (writer && !pending.empty()) writer->write(pending);
  end_progress();
  if (writer) writer->finish();
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  out.radius = m.radius();
  out.metric = m.current().bilateral;
  out.width = m.camera().width;
  out.height = m.camera().height;
  return out;
}

void add_animate_summary(nlohmann::json& j, const Animated& s, long long n, bool measured) {
  const AnimateSummary& sum = s.sum;
  add_summary_keys(j, sum.video, s.seconds, s.radius, n, measured);
  const double f = double(sum.video.frames);
  const long long later = sum.video.frames - 1;  // frames with a previous one
  j["method"] = to_string(s.method);
  j["sigma_v"] = sigma_json(s.metric.sigma_v);
  j["hidden_mean"] = later > 0 ? sum.hidden_sum / double(later) : 0.0;
  j["object_count_mean"] = sum.object_sum / f;
  if (measured) {
    j["silhouette_fraction_mean"] = sum.silhouette_sum / f;
    j["silhouette_area_fraction_mean"] = sum.silhouette_area_sum / f;
    j["crease_fraction_mean"] = sum.crease_sum / f;
    j["crease_area_fraction_mean"] = sum.crease_area_sum / f;
  }
  j["per_frame"] = s.per_frame;
}

SheetRow animate_sheet_row(const std::string& name, const Animated& s) {
  SheetRow row;
  for (std::size_t k = 0; k < s.stills.size(); ++k) {
    const AnimateFrameStats& st = s.still_stats[k];
    row.stills.push_back(
        {s.stills[k].second,
         fmt::format("#{} N {} SURV {:.3f} RHO {:.3f} SIL {:.3f} CREASE {:.3f}", s.stills[k].first,
                     st.count, st.survival, st.rho, st.silhouette_fraction, st.crease_fraction)});
  }
  const AnimateSummary& sum = s.sum;
  const VideoSummary& v = sum.video;
  const long long later = v.frames - 1;
  const double f = double(v.frames);
  row.title = fmt::format(
      "{}: {} FRAMES, MEAN SURVIVAL {:.3f}, FLICKER {:.4f}, SILHOUETTE {:.3f} (AREA {:.3f}), "
      "CREASE {:.3f} (AREA {:.3f})",
      name, v.frames, later > 0 ? v.survival_sum / double(later) : 1.0,
      later > 0 ? v.flicker_sum / double(later) : 0.0, sum.silhouette_sum / f,
      sum.silhouette_area_sum / f, sum.crease_sum / f, sum.crease_area_sum / f);
  return row;
}

}  // namespace bbn::cli
