// bbn animate: a turning mesh drawn by stipples placed in screen space (paper, Section 6.4, Eq. 15,
// Figure 10): per frame the mesh is ray cast, the samples follow their surface points (projection
// tracking) and the remove/add step of the video keeps them blue noise under the frame's bilateral
// distance; a stippled video out, per-frame points, SVGs and PNGs, a report of the temporal
// coherence and the per-frame quality (ρ, tone, silhouette and crease fidelity), and a sheet that
// sets the four methods of Figure 10 side by side.
#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>

#include "animate_job.hpp"
#include "bbn/core/error.hpp"
#include "bbn/io/file.hpp"
#include "bbn/io/geometry.hpp"
#include "bbn/io/image.hpp"
#include "bbn/io/output.hpp"
#include "common.hpp"

namespace bbn::cli {

namespace {

// The methods a run uses: --method, or with --compare the --methods list.
std::vector<AnimateMethod> methods_of(const AnimateArgs& a) {
  return a.compare.empty() ? std::vector<AnimateMethod>{parse_animate_method(a.method)}
                           : parse_methods(a.methods);
}

std::vector<long long> stills_of(const AnimateArgs& a) {
  if (!a.stills.empty()) return parse_stills(a.stills);
  std::vector<long long> s = {0, (a.frames - 1) / 2, a.frames - 1};  // first, middle, last
  s.erase(std::unique(s.begin(), s.end()), s.end());
  return s;
}

void check(AnimateArgs& a, const CLI::App& c, io::OutputSet& out) {
  const bool compare = !a.compare.empty();
  no_effect_unless(c, "--methods", compare, "without --compare SHEET.png (use --method)");
  if (compare && c.count("--method"))
    throw InputError("--compare runs the methods of --methods (default all four): drop --method");
  const std::vector<AnimateMethod> methods = methods_of(a);
  auto uses = [&](std::initializer_list<AnimateMethod> ms) {
    return std::any_of(methods.begin(), methods.end(), [&](AnimateMethod m) {
      return std::find(ms.begin(), ms.end(), m) != ms.end();
    });
  };
  using M = AnimateMethod;
  no_effect_unless(c, "--sigma-v", uses({M::Cross, M::Screen, M::Object}),
                   "with --method plain (σv = inf)");
  no_effect_unless(c, "--alpha", uses({M::Cross}),
                   "without --method cross (Eq. 15's weight of the shading against the normal)");
  no_effect_unless(c, "--fill-failures", uses({M::Cross, M::Plain}),
                   "without --method cross or plain (screen and object do not fill gaps)");
  a.look.check(c, {StippleMetric::Bilateral}, a.n);
  if (a.frames < 1 || a.frames > 1000000)
    throw InputError(fmt::format("--frames must be 1 to 1000000, got {}", a.frames));
  if (!(a.alpha >= 0 && std::isfinite(a.alpha)))
    throw InputError(fmt::format("--alpha must be a finite number ≥ 0, got {}", a.alpha));
  if (!(a.background >= 0 && a.background <= 1))
    throw InputError(fmt::format("--background must be a grey in [0, 1], got {}", a.background));
  if (!(a.crease_angle >= 0 && a.crease_angle <= 180))
    throw InputError(
        fmt::format("--crease-angle must be 0 to 180 degrees, got {}", a.crease_angle));
  if (!(a.scale > 0 && a.scale <= 8))
    throw InputError(fmt::format("--scale must be in (0, 8], got {}", a.scale));
  if (!(a.fps > 0 && a.fps <= 1000))
    throw InputError(fmt::format("--fps must be in (0, 1000], got {}", a.fps));
  if (!(a.panel >= 64 && a.panel <= 2048))
    throw InputError(fmt::format("--panel must be in [64, 2048] pixels, got {}", a.panel));
  camera_spec(a);  // --size, --up, --camera
  spin_of(a);
  no_effect_unless(c, "--stills", compare, "without --compare SHEET.png");
  no_effect_unless(c, "--panel", compare, "without --compare SHEET.png");
  for (long long k : stills_of(a))
    if (compare && k >= a.frames)
      throw InputError(fmt::format("--stills: frame {} is past the last frame ({} of --frames {})",
                                   k, a.frames - 1, a.frames));
  out.add_input(a.input);
  if (compare) {
    for (const char* o : {"-o", "--points-dir", "--svg-dir", "--png-dir", "--fps", "--scale"})
      no_effect_unless(c, o, false, "with --compare (it writes the sheet and the report)");
    out.plan(a.compare, io::Format::Png, "--compare");
  } else {
    if (a.output.empty()) a.output = io::stem_path(a.input) + ".animate.avi";
    check_video_output(a.output, "animate");
  }
  if (!a.report.empty()) out.plan(a.report, io::Format::Json, "--report");
  prepare_frame_dirs({a.points_dir, a.svg_dir, a.png_dir, a.scale});
}

TriangleMesh load_mesh(const std::string& path) {
  io::Geometry g = io::read_geometry(path);
  if (g.kind != io::GeometryKind::Mesh)
    throw InputError(fmt::format(
        "'{}' is a point cloud: bbn animate needs a mesh (.off .ply .obj with faces)", path));
  if (g.dropped > 0)
    std::fprintf(stderr, "bbn: note: '%s': %zu degenerate face(s) dropped\n", path.c_str(),
                 g.dropped);
  return std::move(g.mesh);
}

void add_common_keys(nlohmann::json& j, const AnimateArgs& a, const Animated& s,
                     const AnimateOptions& o) {
  add_run_keys(j, "animate", std::size_t(a.n), s.seconds, s.metric, o.stipple.seed, thread_count());
  j["input"] = a.input;
  j["width"] = s.width;
  j["height"] = s.height;
  j["alpha"] = a.alpha;
  j["camera"] = {{"azimuth", o.camera.azimuth}, {"elevation", o.camera.elevation},
                 {"fov", o.camera.fov},         {"up", std::string(1, o.camera.up)},
                 {"width", o.camera.width},     {"height", o.camera.height}};
  j["rotate"] = {{"axis", o.spin.axis},
                 {"degrees_per_frame", o.spin.degrees_per_frame},
                 {"text", rotate_text(a)}};
  j["background"] = a.background;
  j["crease_angle"] = a.crease_angle;
  j["supersample"] = a.supersample;
  j["conflict"] = a.look.conflict;
  j["gamma"] = o.stipple.tone.gamma;
  j["tone"] = tone_json(o.stipple.tone, o.stipple.tone.levels);  // auto-levels: per frame
  j["dots"] = to_string(o.stipple.dot_mode);
}

void run_compare(const AnimateArgs& a, const TriangleMesh& mesh, io::OutputSet& out) {
  const std::vector<long long> stills = stills_of(a);
  const CameraSpec cam = camera_spec(a);
  const double scale = double(a.panel) / std::max(cam.width, cam.height);
  std::vector<Animated> runs;
  std::vector<SheetRow> rows;
  for (AnimateMethod m : parse_methods(a.methods)) {
    runs.push_back(animate(a, mesh, m, nullptr, stills, scale));
    std::string name = to_string(m);
    if (m != AnimateMethod::Plain)
      name += fmt::format(" SIGMA_V {}", sigma_to_string(runs.back().metric.sigma_v));
    if (m == AnimateMethod::Cross) name += fmt::format(" ALPHA {}", a.alpha);
    for (char& ch : name) ch = char(std::toupper(static_cast<unsigned char>(ch)));
    rows.push_back(animate_sheet_row(name, runs.back()));
  }
  out.put(a.compare, io::Format::Png, io::encode_png(still_sheet(rows, 8)));
  if (!a.report.empty()) {
    nlohmann::json j;
    add_common_keys(j, a, runs[0], animate_options(a, runs[0].method));
    j["compare"] = a.compare;
    j["stills"] = stills;
    for (const Animated& r : runs) {
      nlohmann::json e;
      add_animate_summary(e, r, a.n, !a.no_measures);
      j["methods"].push_back(e);
    }
    j["peak_memory_mib"] = peak_memory_mib();
    out.put(a.report, io::Format::Json, report_bytes(j));
  }
  out.commit();
  print_written(out, {a.compare, a.report});
}

void run(AnimateArgs a, const CLI::App& c) {
  io::OutputSet out;
  check(a, c, out);
  if (validate_only()) return;
  const auto limit = limit_threads(a.threads);
  const TriangleMesh mesh = load_mesh(a.input);
  if (!a.compare.empty()) return run_compare(a, mesh, out);
  const AnimateMethod method = parse_animate_method(a.method);
  const AnimateOptions o = animate_options(a, method);
  io::VideoWriterOptions wo;
  wo.width = std::max(1, int(std::lround(o.camera.width * a.scale)));
  wo.height = std::max(1, int(std::lround(o.camera.height * a.scale)));
  wo.fps = a.fps;
  wo.color = false;
  io::VideoWriter writer(a.output, wo, {a.input});
  if (!writer.note().empty()) std::fprintf(stderr, "note: %s\n", writer.note().c_str());
  const Animated s = animate(a, mesh, method, &writer);
  if (!a.report.empty()) {
    nlohmann::json j;
    add_common_keys(j, a, s, o);
    j["output"] = writer.path();
    j["codec"] = writer.codec();
    j["fps"] = a.fps;
    if (!writer.note().empty()) j["note"] = writer.note();
    add_animate_summary(j, s, a.n, o.measure);
    j["peak_memory_mib"] = peak_memory_mib();
    out.put(a.report, io::Format::Json, report_bytes(j));
  }
  out.commit();
  print_written(out, {writer.path(), a.report});
}

}  // namespace

void register_animate(CLI::App& app) {
  auto a = std::make_shared<AnimateArgs>();
  auto* c = app.add_subcommand(
      "animate",
      "Stipple a turning mesh: dots in screen space that follow the surface (Eq. 15, Section 6.4)");
  c->footer(
      "Examples:\n"
      "  bbn animate bunny.off                      writes bunny.animate.avi (60 frames, "
      "2°/frame)\n"
      "  bbn animate part.off --rotate z:3 --up z -n 12000 --report r.json\n"
      "  bbn animate bunny.off --method plain -o plain.avi     (σv = inf: the baseline)\n"
      "  bbn animate bunny.off --frames 30 --points-dir pts --png-dir png --size 320x240\n"
      "  bbn animate bunny.off --compare sheet.png --stills 0,20,40 --report r.json\n"
      "Each frame the mesh is ray cast from a camera that looks at its bounding sphere's centre\n"
      "(--camera AZIMUTH,ELEVATION[,FOV] degrees) while the object turns by --rotate each frame.\n"
      "Shading: Lambert under a light fixed to the camera, c = 0.1 + 0.9·max(0, n·l), the\n"
      "--background grey where the rays miss. Methods (Figure 10): cross samples the screen with\n"
      "the feature (α·c, n) and moves each dot with its surface point (dots whose point is hidden\n"
      "go, gaps fill); plain is the same with σv = inf; screen stipples every frame anew; object\n"
      "samples the surface once and shows the visible dots. The report holds frames,\n"
      "frames_per_second, mean_survival, min_survival, rho_min, rho_mean, count_min, count_max,\n"
      "tone_psnr_mean, flicker, silhouette_fraction_mean, crease_fraction_mean, hidden_mean (and\n"
      "per_frame); with --compare one entry per method in `methods`. Points files:\n"
      "DIR/frame_000000.csv, … with columns id,x,y,v…,radius,dot_radius_px,dot_rgb,sx,sy,sz\n"
      "(the surface point; nan on the background).");
  c->add_option("input", a->input, "a mesh: .off .ply .obj (a point cloud is refused)")->required();
  c->add_option("--frames", a->frames, "frames to render")->capture_default_str();
  c->add_option("--rotate", a->rotate,
                "the object's turn per frame, AXIS:DEGREES with AXIS x, y, z or a,b,c "
                "[default: the --up axis, 2° a frame]");
  c->add_option("--camera", a->camera,
                "AZIMUTH,ELEVATION[,FOV] in degrees (the camera looks at the object's centre; "
                "FOV 30 by default)")
      ->capture_default_str();
  c->add_option("--size", a->size, "frame size WIDTHxHEIGHT, pixels")->capture_default_str();
  c->add_option("--up", a->up, "the mesh's up axis: x | y | z")->capture_default_str();
  c->add_option("-n", a->n, "dots in the first frame (later frames follow the content)")
      ->capture_default_str();
  c->add_option("--alpha", a->alpha, "cross: Eq. 15's weight α of the shading against the normal")
      ->capture_default_str();
  c->add_option("--method", a->method, "cross (Eq. 15, default) | screen | object | plain")
      ->capture_default_str();
  c->add_option("-o,--output", a->output,
                "stippled video: .avi (Motion-JPEG) or .mp4 (falls back to .avi if OpenCV "
                "cannot encode MP4) [default: INPUT.animate.avi]");
  c->add_option("--background", a->background, "grey where the rays miss, 0 to 1 (1: white)")
      ->capture_default_str();
  c->add_option("--crease-angle", a->crease_angle,
                "degrees: normals are smoothed across edges below it; creases above it")
      ->capture_default_str();
  c->add_option("--supersample", a->supersample,
                "rays a pixel along each axis (2: anti-aliased outlines, steadier dots on them)")
      ->capture_default_str()
      ->check(CLI::Range(1, 8));
  c->add_option("--points-dir", a->points_dir,
                "write DIR/frame_000000.csv, … (id,x,y,v…,radius,dot_radius_px,dot_rgb,sx,sy,sz)");
  c->add_option("--svg-dir", a->svg_dir, "write DIR/frame_000000.svg, …");
  c->add_option("--png-dir", a->png_dir, "write DIR/frame_000000.png, … (the video's frames)");
  c->add_option("--compare", a->compare,
                "write a sheet of stills, one row per method (runs each; no video)");
  c->add_option("--methods", a->methods,
                "--compare: the methods, e.g. cross,plain [default: cross,screen,object,plain]");
  c->add_option("--stills", a->stills,
                "--compare: the frames on the sheet, e.g. 0,20,40 [default: first, middle, last]");
  c->add_option("--panel", a->panel, "--compare: longer side of each still, pixels")
      ->capture_default_str();
  c->add_option("--report", a->report, "JSON report (per-frame measures and their summary)");
  c->add_option("--scale", a->scale, "size of the output video relative to --size")
      ->capture_default_str();
  c->add_option("--fps", a->fps, "frame rate of the output video")->capture_default_str();
  c->add_flag("--no-measures", a->no_measures,
              "skip the per-frame measures (ρ, tone, lines, flicker) even with --report: faster "
              "(without --report they are not computed anyway)");
  c->add_option("--fill-failures", a->fill_failures,
                "cross, plain: failed darts in a row after which the fill gives up on a cell")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  c->add_option("--threads", a->threads, kThreadsHelp)->capture_default_str();
  a->look.add_to(*c, false);
  c->callback([a, c] { run(*a, *c); });
}

}  // namespace bbn::cli
