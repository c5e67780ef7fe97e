// bbn stipple: an image as dots on white (SVG, PNG, points.csv, report with quality measures), dot
// density following darkness, with the metric, dot sizes and colour of one's choice.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "bbn/apps/stipple.hpp"
#include "bbn/core/error.hpp"
#include "bbn/io/file.hpp"
#include "bbn/io/image.hpp"
#include "bbn/io/output.hpp"
#include "bbn/io/points_csv.hpp"
#include "bbn/synthesis/relaxation.hpp"
#include "common.hpp"
#include "stipple_args.hpp"

namespace bbn::cli {

namespace {
struct StippleArgs {
  std::string image, output, svg, png, points, report, metric = "bilateral";
  bool svg_implied = false, png_implied = false;  // named after -o, not by the user
  long long n = 20000;
  double scale = 1.0;
  int threads = 0;
  bool plotter = false;
  StippleLook look;
  std::string relax;  // --relax lloyd|ccvt
  int iterations = 10;
};

// -o names the SVG or the PNG by its extension; the other one goes beside it (plot.svg →
// plot.png) unless --svg / --png name it. Without -o both go beside the image
// (IMAGE.stipple.svg / .png). "-o -" writes the SVG to standard output and no PNG unless --png.
void resolve_outputs(StippleArgs& a) {
  if (!a.output.empty()) {
    io::Format f = io::Format::Svg;
    const bool named = io::format_of_extension(a.output, f);
    const bool plain = a.output == "-" || io::is_special_file(a.output) ||
                       std::filesystem::path(a.output).extension().empty();
    if (named ? f != io::Format::Svg && f != io::Format::Png : !plain)
      throw InputError(fmt::format(
          "-o '{}': bbn stipple writes SVG or PNG; give -o a name ending in .svg or .png",
          a.output));
    const bool png = named && f == io::Format::Png;
    std::string& slot = png ? a.png : a.svg;
    if (!slot.empty())
      throw InputError(fmt::format("-o '{}' names the {} already; use {} for the other output",
                                   a.output, png ? "PNG" : "SVG", png ? "--svg" : "--png"));
    slot = a.output;
    if (!plain) {
      std::string& other = png ? a.svg : a.png;
      if (other.empty()) {
        other = io::stem_path(a.output) + (png ? ".svg" : ".png");
        (png ? a.svg_implied : a.png_implied) = true;
      }
    }
    return;
  }
  if (a.image == "-") {  // nothing to name the outputs after: only the ones named are written
    if (a.svg.empty() && a.png.empty())
      throw InputError(
          "the image comes from standard input ('-'): name the output with -o (or --svg / --png)");
    return;
  }
  const std::string stem = io::stem_path(a.image);
  if (a.svg.empty()) a.svg = stem + ".stipple.svg";
  if (a.png.empty()) a.png = stem + ".stipple.png";
}

void check(StippleArgs& a, const CLI::App& c, io::OutputSet& out) {
  a.look.check(c, {parse_stipple_metric(a.metric)}, a.n);
  if (!a.relax.empty()) parse_relaxation_method(a.relax);
  no_effect_unless(c, "--iterations", !a.relax.empty(), "without --relax lloyd|ccvt");
  no_effect_unless(c, "--tone-sigma", !a.report.empty(),
                   "without --report (it sets the blur of the tone measures)");
  resolve_outputs(a);
  no_effect_unless(c, "--scale", !a.png.empty(), "when no PNG is written (-o - without --png)");
  if (!(a.scale > 0 && a.scale <= 16))
    throw InputError(fmt::format("--scale must be in (0, 16], got {}", a.scale));
  out.add_input(a.image);
  auto label = [&](const std::string& path, bool implied, const char* flag) {
    return a.output == path ? std::string("-o")
           : implied        ? fmt::format("the {} named after -o (set it with {})",
                                   flag[2] == 's' ? "SVG" : "PNG", flag)
                            : std::string(flag);
  };
  if (!a.svg.empty()) out.plan(a.svg, io::Format::Svg, label(a.svg, a.svg_implied, "--svg"));
  if (!a.png.empty()) out.plan(a.png, io::Format::Png, label(a.png, a.png_implied, "--png"));
  if (!a.points.empty()) out.plan(a.points, io::Format::Csv, "--points");
  if (!a.report.empty()) out.plan(a.report, io::Format::Json, "--report");
}

void run(StippleArgs a, const CLI::App& c) {
  io::OutputSet out;
  check(a, c, out);
  if (validate_only()) return;
  const auto limit = limit_threads(a.threads);
  StippleOptions o = a.look.options(std::size_t(a.n), parse_stipple_metric(a.metric));
  const Raster image = a.look.load(a.image);
  if (!a.png.empty()) {
    const double px = double(image.width) * image.height * a.scale * a.scale;
    if (px > a.look.image.max_pixels)
      throw InputError(fmt::format(
          "the PNG at --scale {} would have {:.0f} megapixels, over --max-pixels ({:.0f})", a.scale,
          px / 1e6, a.look.image.max_pixels / 1e6));
  }
  o.progress = progress_bar("stippling");
  StippleResult r = stipple(image, o);
  end_progress();
  RelaxationResult relaxed;
  if (!a.relax.empty()) {  // Section 4.2: relax the dots with r(s) from the same tone curve
    const Raster importance = stipple_importance(luma(image), o.gamma);
    const DiscreteDomain dense = DiscreteDomain::from_planar(
        r.domain,
        {.metric = r.bilateral, .importance = &importance, .max_radius_ratio = o.max_radius_ratio});
    RelaxationOptions ro;
    ro.method = parse_relaxation_method(a.relax);
    ro.iterations = a.iterations;
    ro.progress = progress_bar("relaxing");
    relaxed = relax(dense, r.sampling.samples, ro);
    end_progress();
    r.sampling.samples = relaxed.samples;
    assign_dots(r, image, o);  // sizes and colours at the relaxed positions
  }
  PlotterPath path;
  if (a.plotter) path = plotter_path(r);
  if (!a.svg.empty()) out.put(a.svg, io::Format::Svg, stipple_svg(r, path.order));
  if (!a.png.empty()) out.put(a.png, io::Format::Png, io::encode_png(render_stipple(r, a.scale)));
  if (!a.points.empty()) {
    out.put(a.points, io::Format::Csv,
            io::format_points(r.sampling.samples, with_image_size(dot_columns(r), r)));
  }
  if (!a.report.empty()) {
    const double secs = r.sampling.seconds;
    nlohmann::json j;
    add_run_keys(j, "stipple", r.sampling.samples.size(), secs, r.bilateral, o.seed,
                 r.sampling.threads);
    j["image"] = a.image;
    j["width"] = r.width_px;
    j["height"] = r.height_px;
    j["metric"] = to_string(o.metric);
    j["gamma"] = o.gamma;
    j["tone_curve"] = "importance = (1 - grey)^gamma";
    j["conflict"] = to_string(stipple_conflict(o));
    j["feature"] = to_string(o.feature);
    j["color"] = o.color;
    j["dots"] = to_string(o.dot_mode);
    j["max_size_ratio"] = o.max_size_ratio;
    j["rho_target"] = o.rho_target;
    if (o.dot_mode == DotMode::Variable) j["size_rule"] = to_string(o.size_rule);
    add_dot_sizes(j, r);
    j["mean_darkness"] = r.mean_darkness;
    j["radius"] = r.sampling.radius;
    j["attempts"] = r.sampling.attempts;
    j["svg"] = a.svg.empty() ? nlohmann::json() : nlohmann::json(a.svg);
    j["png"] = a.png.empty() ? nlohmann::json() : nlohmann::json(a.png);
    if (!a.relax.empty()) add_relaxation(j, a.relax, "", relaxed);
    if (a.plotter) {
      j["plotter"] = true;
      j["path_length"] = path.length;
      j["path_length_nearest_neighbour"] = path.length_nearest_neighbour;
      j["path_seconds"] = path.seconds;
    }
    add_measures(j, measure_stipple(r, luma(image), a.look.measure_options()));
    LoadedDomain d{r.domain, "image", to_string(o.feature), a.image};
    add_spacing(j, r.sampling.samples, d, r.bilateral);
    j["peak_memory_mib"] = peak_memory_mib();
    out.put(a.report, io::Format::Json, report_bytes(j));
  }
  out.commit();
  print_written(out, {a.svg, a.png});
}
}  // namespace

void register_stipple(CLI::App& app) {
  auto a = std::make_shared<StippleArgs>();
  auto* c = app.add_subcommand("stipple", "Stipple an image: dots whose density follows darkness");
  c->footer(
      "Examples:\n"
      "  bbn stipple photo.jpg                      writes photo.stipple.svg and "
      "photo.stipple.png\n"
      "  bbn stipple photo.jpg -o art.svg           writes art.svg and art.png\n"
      "  bbn stipple data/camera.png -n 40000 --metric adaptive -o plain.svg --png plain.png\n"
      "  bbn stipple data/coffee.png -n 30000 --feature rgb --color --dots variable --report "
      "r.json\n"
      "  bbn stipple data/camera.png -n 20000 --dots variable --size-rule jacobian  (Figure 13's "
      "rule)\n"
      "  bbn stipple data/coins.png -n 20000 --plotter -o pen.svg   (dots ordered along a short "
      "path)\n"
      "  cat data/camera.png | bbn stipple - -n 5000 -o -   (a pipe: the SVG on standard output)\n"
      "Tone curve: dot density ∝ (1 − grey)^gamma; white stays empty. The SVG has one <circle> "
      "per\n"
      "dot in pixel units; the PNG is an anti-aliased render. The report (--report) holds "
      "tone_psnr,\n"
      "tone_ssim, tone_mae (render and input blurred by the same Gaussian, tone_sigma_px),\n"
      "edge_fraction (dots within one dot spacing of a Canny edge), overlap_fraction, ρ and,\n"
      "with --plotter, path_length (pixels). Grey+alpha and RGBA images are composited onto white\n"
      "paper first (transparent parts stay empty).");
  c->add_option("image", a->image,
                "input image (PNG, JPEG, BMP, GIF, TGA, PGM/PPM; transparent parts are paper; "
                "'-': standard input)")
      ->required();
  c->add_option("-n,--count", a->n, "number of dots")->capture_default_str();
  c->add_option("--metric", a->metric,
                "bilateral | adaptive (σv = inf) | mean-conflict | min-conflict")
      ->capture_default_str();
  a->look.add_to(*c);
  c->add_option("-o,--output", a->output,
                "SVG or PNG to write, by its extension; the other goes beside it with the other "
                "extension (default: IMAGE.stipple.svg and IMAGE.stipple.png; '-': the SVG on "
                "standard output, and no PNG without --png)");
  c->add_option("--svg", a->svg, "SVG to write (overrides the name -o implies)");
  c->add_option("--png", a->png, "PNG render to write (overrides the name -o implies)");
  c->add_option("--scale", a->scale, "PNG size relative to the image")->capture_default_str();
  c->add_option("--points", a->points,
                "also write the dots as points.csv (with radius, colour and the image's size: "
                "bbn render draws it again)");
  c->add_option("--report", a->report,
                "JSON report to write (with the quality measures; '-': standard output)");
  c->add_flag("--plotter", a->plotter, "order the SVG's dots along a short pen path (NN + 2-opt)");
  c->add_option("--relax", a->relax, "then relax the dots: ccvt|lloyd (Section 4.2)");
  c->add_option("--iterations", a->iterations, "relaxation iterations")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  c->add_option("--threads", a->threads, kThreadsHelp)->capture_default_str();
  c->callback([a, c] { run(*a, *c); });
}

}  // namespace bbn::cli
