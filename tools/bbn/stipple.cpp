// bbn stipple: an image as dots on white (SVG, PNG, points.csv, report with quality measures), dot
// density following darkness, with the metric, dot sizes and colour of one's choice.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>

#include "anisotropy_args.hpp"
#include "bbn/apps/stipple.hpp"
#include "bbn/apps/stipple_page.hpp"
#include "bbn/apps/stipple_pen.hpp"
#include "bbn/apps/stipple_plot.hpp"
#include "bbn/core/error.hpp"
#include "bbn/io/file.hpp"
#include "bbn/io/image.hpp"
#include "bbn/io/output.hpp"
#include "bbn/io/points_csv.hpp"
#include "bbn/synthesis/relaxation.hpp"
#include "common.hpp"
#include "sigma_v_map_args.hpp"
#include "stipple_args.hpp"
#include "stipple_plot_args.hpp"
#include "stipple_report.hpp"

namespace bbn::cli {

namespace {
// The render scale whose ink stands for the ink on paper (stipple_pen.hpp, stipple_mean_ink).
constexpr double kPaperInkScale = 4;
struct StippleArgs {
  std::string image, output, svg, png, points, report, metric = "bilateral";
  bool svg_implied = false, png_implied = false;  // named after -o, not by the user
  long long n = 20000;
  double scale = 1.0;
  int threads = 0;
  PlotterArgs plotter;
  StippleLook look;
  std::string relax;  // --relax lloyd|ccvt
  int iterations = 10;
  AnisotropyArgs anisotropy;  // --anisotropy, --anisotropy-ratio
  SigmaVMapArgs sigma_v_map;  // --sigma-v-map
  // Physical output (stipple_page.hpp): --size, --dot-min / --dot-max (diameters), --pen.
  std::string size, dot_min, dot_max, pen;
  std::optional<Length> size_l, dot_min_l, dot_max_l, pen_l;
  bool n_given = false, scale_given = false;
  bool maximal = false;  // --maximal: N is the maximal set's target
};

// --size, --dot-min, --dot-max and --pen: parsed and checked against each other and --dots before
// anything is read. --pen implies --dots uniform.
void check_page(StippleArgs& a, const CLI::App& c) {
  auto parse = [&](const std::string& s, const char* opt) {
    return s.empty() ? std::nullopt : std::optional<Length>(parse_length(s, opt));
  };
  a.size_l = parse(a.size, "--size");
  a.dot_min_l = parse(a.dot_min, "--dot-min");
  a.dot_max_l = parse(a.dot_max, "--dot-max");
  a.pen_l = parse(a.pen, "--pen");
  a.n_given = c.count("-n") > 0;
  a.scale_given = c.count("--scale") > 0;
  // A px length is a CSS px (1/96 in) on a physical page and one image pixel, i.e. one CSS px, on
  // the default page: to_mm compares any two lengths whatever the page.
  if (a.dot_min_l && a.dot_max_l && to_mm(*a.dot_min_l) > to_mm(*a.dot_max_l))
    throw InputError(fmt::format("--dot-min {} is larger than --dot-max {}", a.dot_min, a.dot_max));
  // Both bounds given: they set the range of sizes too, unless --max-size-ratio says otherwise.
  if (a.dot_min_l && a.dot_max_l && !c.count("--max-size-ratio"))
    a.look.max_size_ratio = std::clamp(to_mm(*a.dot_max_l) / to_mm(*a.dot_min_l), 1.0, 64.0);
  if (a.pen_l) {
    if (c.count("--dots") && a.look.dots != "uniform")
      throw InputError(
          fmt::format("--pen {} draws uniform dots of one width; it cannot be used with --dots {}",
                      a.pen, a.look.dots));
    if (a.dot_min_l || a.dot_max_l)
      throw InputError(fmt::format("--pen {} fixes the dot width; --{} cannot be used with it",
                                   a.pen, a.dot_min_l ? "dot-min" : "dot-max"));
    a.look.dots = "uniform";
  } else if (a.dot_min_l || a.dot_max_l) {
    if (parse_dot_mode(a.look.dots) == DotMode::Uniform)
      throw InputError(fmt::format(
          "{} has no effect with --dots uniform (the tone match sets the size); use --pen for "
          "uniform dots of one width",
          a.dot_min_l ? "--dot-min" : "--dot-max"));
  }
}

// The page of the loaded image and the radius bounds it gives; --size in px also sets the PNG's
// scale when --scale is not given (the PNG then has the page's pixels).
SvgPage apply_page(StippleArgs& a, StippleOptions& o, const Raster& image) {
  const SvgPage page = svg_page(image.width, image.height, a.size_l);
  if (a.dot_min_l) o.dot_radius_min_px = page.to_image_px(*a.dot_min_l) / 2;
  if (a.dot_max_l) o.dot_radius_max_px = page.to_image_px(*a.dot_max_l) / 2;
  if (a.pen_l) o.pen_radius_px = page.to_image_px(*a.pen_l) / 2;
  if (a.size_l && a.size_l->unit == LengthUnit::Px && !a.scale_given && !a.png.empty()) {
    a.scale = page.image_px_per_unit > 0 ? 1.0 / page.image_px_per_unit : 1.0;
    if (!(a.scale > 0 && a.scale <= 16))
      throw InputError(
          fmt::format("--size {} would render the PNG at {:.3g}× the image, over 16×; give --scale",
                      a.size, a.scale));
  }
  return page;
}

nlohmann::json length_json(const std::string& given, double image_px) {
  return {{"length", given}, {"image_px", image_px}};
}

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
  a.plotter.check(c, a.image, a.look.color);
  check_page(a, c);
  // --pen is the plotter's pen too (its dots then are single pen touches); one width, not two.
  if (a.pen_l && a.plotter.given) {
    if (a.plotter.spec.pen && to_mm(*a.plotter.spec.pen) != to_mm(*a.pen_l))
      throw InputError(fmt::format("--pen {} and --plotter's pen={} name two pen widths: give one",
                                   a.pen, to_string(*a.plotter.spec.pen)));
    a.plotter.spec.pen = a.pen_l;
  }
  a.look.check(c, {parse_stipple_metric(a.metric)}, a.n);
  if (!a.relax.empty()) parse_relaxation_method(a.relax);
  if (a.maximal && (!a.relax.empty() || (a.pen_l && !a.n_given)))
    throw InputError(
        "--maximal is not with --relax or with --pen without -n yet (relaxation moves the dots, "
        "and the pen's search sets N itself)");
  no_effect_unless(c, "--rho-target", !a.maximal,
                   "with --maximal (a maximal set's density is its own)");
  no_effect_unless(c, "--iterations", !a.relax.empty(), "without --relax lloyd|ccvt");
  no_effect_unless(c, "--tone-sigma", !a.report.empty(),
                   "without --report (it sets the blur of the tone measures)");
  resolve_outputs(a);
  no_effect_unless(c, "--scale", !a.png.empty(), "when no PNG is written (-o - without --png)");
  if (!(a.scale > 0 && a.scale <= 16))
    throw InputError(fmt::format("--scale must be in (0, 16], got {}", a.scale));
  a.anisotropy.check(c);
  a.sigma_v_map.check(c);
  if (a.sigma_v_map.given()) {
    if (!a.relax.empty()) throw InputError("--sigma-v-map does not work with --relax yet");
    if (a.anisotropy.given())
      throw InputError("--sigma-v-map does not combine with --anisotropy yet");
    if (std::isinf(stipple_metric(a.look.options(1, parse_stipple_metric(a.metric))).sigma_v))
      throw InputError(fmt::format(
          "--sigma-v-map needs a metric with a finite σv, not --metric {} (σv = inf)", a.metric));
  }
  out.add_input(a.image);
  out.add_input(a.anisotropy.input_path());
  out.add_input(a.sigma_v_map.input_path());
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
  o.maximal = a.maximal;
  const Raster image = a.look.load(a.image);
  const SvgPage page = apply_page(a, o, image);
  if (!a.png.empty()) {
    const double px = double(image.width) * image.height * a.scale * a.scale;
    if (px > a.look.image.max_pixels)
      throw InputError(fmt::format(
          "the PNG at --scale {} would have {:.0f} megapixels, over --max-pixels ({:.0f})", a.scale,
          px / 1e6, a.look.image.max_pixels / 1e6));
  }
  // --anisotropy: the field on the domain stipple() builds (the tone-adjusted image's grid and
  // features, so that structure follows the edges as stippled).
  std::optional<AnisotropyField> field;
  if (a.anisotropy.given()) {
    const StipplePlan plan = plan_stipple(image, o);
    field = a.anisotropy.load({plan.domain, "image", to_string(o.feature), a.image});
    o.anisotropy = &*field;
  }
  // --sigma-v-map: on the same domain (the image's pixel grid).
  std::optional<SigmaVMap> svmap;
  if (a.sigma_v_map.given()) {
    const StipplePlan plan = plan_stipple(image, o);
    svmap = a.sigma_v_map.load(plan.domain, a.look.image.limits());
    o.sigma_v_map = &*svmap;
  }
  o.progress = progress_bar("stippling");
  PenStipple pen;  // --pen without -n: N chosen for the tone
  const bool pen_search = o.pen_radius_px > 0 && !a.n_given;
  // One pen is a physical dot: its count is matched on the ink on paper, a 4× render (within 2 %
  // of the disks' union), where the 1-pixel render reads dense sub-pixel pen dots ~5 % light.
  if (pen_search)
    pen = stipple_pen(
        image, o,
        {.max_dots = std::size_t(a.look.limits.max_samples), .measure_scale = kPaperInkScale});
  StippleResult r = pen_search ? std::move(pen.result) : stipple(image, o);
  end_progress();
  // The image as stippled (tone-adjusted): what the relaxation and the measures look at.
  ToneAdjustment toned;
  if (!a.relax.empty() || !a.report.empty()) toned = adjust_tone(image, o.tone);
  RelaxationResult relaxed;
  if (!a.relax.empty()) {  // Section 4.2: relax the dots with r(s) from the same tone
    const Raster importance = stipple_importance(luma(toned.image), 1.0);
    const DiscreteDomain dense =
        DiscreteDomain::from_planar(r.domain, {.metric = r.bilateral,
                                               .importance = &importance,
                                               .max_radius_ratio = o.max_radius_ratio,
                                               .anisotropy = o.anisotropy});
    RelaxationOptions ro;
    ro.method = parse_relaxation_method(a.relax);
    ro.iterations = a.iterations;
    ro.progress = progress_bar("relaxing");
    relaxed = relax(dense, r.sampling.samples, ro);
    end_progress();
    r.sampling.samples = relaxed.samples;
    assign_dots(r, image, o);  // sizes and colours at the relaxed positions
  }
  // Bounded sizes or one pen: the tone may be out of reach; say so rather than leave it silent.
  // The 4× render's ink (the ink on paper) is taken once, for --pen's note and the report.
  const bool sized = a.dot_min_l || a.dot_max_l || a.pen_l;
  const double paper_ink =
      a.pen_l || (sized && !a.report.empty()) ? stipple_mean_ink(r, kPaperInkScale) : 0;
  if (sized) {
    const double miss = (a.pen_l ? paper_ink : stipple_mean_ink(r)) / r.mean_darkness - 1;
    const char* why = a.pen_l    ? (a.n_given ? "-n fixes the count; drop it to let the count match"
                                              : "the count search stopped at --max-samples or after "
                                                "4 runs")
                      : miss < 0 ? "more dots (-n) or a larger --dot-max would reach it"
                                 : "fewer dots (-n) or a smaller --dot-min would reach it";
    if (std::abs(miss) > 0.03)
      std::fprintf(stderr,
                   "bbn: note: the drawn ink misses the image's mean darkness by %+.1f %% (%s)\n",
                   100 * miss, why);
  }
  PlotterPath path;
  PlotterPlot plot;
  if (a.plotter.strokes()) {
    plot = plan_plotter(r, a.plotter.spec, plotter_pen_px(a.plotter.spec, page),
                        page.image_px_per_mm());
  } else if (a.plotter.given) {
    path = plotter_path(r);
  }
  if (!a.svg.empty())
    out.put(a.svg, io::Format::Svg,
            a.plotter.strokes() ? plotter_svg(r, plot, page) : stipple_svg(r, path.order, page));
  if (!a.png.empty())  // fills and tsp: the pen's strokes, as the SVG draws them
    out.put(a.png, io::Format::Png,
            io::encode_png(a.plotter.strokes() ? render_plot(r, plot, a.scale)
                                               : render_stipple(r, a.scale)));
  if (!a.points.empty()) {
    out.put(a.points, io::Format::Csv,
            io::format_points(r.sampling.samples, with_image_size(dot_columns(r), r)));
  }
  if (!a.report.empty()) {
    StippleMeasures m;
    nlohmann::json j = stipple_report(r, o, a.look, toned, page, {a.image, a.svg, a.png},
                                      svmap ? BilateralMetric::spatial() : r.bilateral, &m);
    if (field) j["anisotropy"] = anisotropy_json(a.anisotropy, *field);
    if (svmap) j["sigma_v_map"] = sigma_v_map_json(a.sigma_v_map, *svmap);
    if (!a.relax.empty()) add_relaxation(j, a.relax, "", relaxed);
    if (a.plotter.strokes()) {
      j["plotter"] = true;
      add_plotter_report(j, plot, a.plotter.spec);
    } else if (a.plotter.given) {
      j["plotter"] = true;
      j["plotter_mode"] = "circles";
      j["path_length"] = path.length;
      j["path_length_nearest_neighbour"] = path.length_nearest_neighbour;
      j["path_seconds"] = path.seconds;
    }
    if (a.dot_min_l) j["dot_min"] = length_json(a.dot_min, 2 * o.dot_radius_min_px);
    if (a.dot_max_l) j["dot_max"] = length_json(a.dot_max, 2 * o.dot_radius_max_px);
    if (a.pen_l) j["pen"] = length_json(a.pen, 2 * o.pen_radius_px);
    if (sized) {  // the tone may be out of the sizes' reach
      // --pen: the ink on paper (the 4× render); bounds: the tone match's 1-pixel render.
      j["ink_residual"] = (a.pen_l ? paper_ink : m.mean_ink) / r.mean_darkness - 1;
      j["ink_measure"] = a.pen_l ? "render at 4x (paper)" : "render at 1x (mean_ink)";
      // A 4× render: close to the union of the disks, the ink on paper (stipple_pen.hpp).
      j["mean_ink_fine"] = paper_ink;
    }
    if (pen_search) {
      j["pen_n_iterations"] = pen.runs();
      j["pen_counts"] = pen.counts;
      j["pen_mean_inks"] = pen.mean_inks;
    }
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
      "  bbn stipple data/rocket.jpg --invert --auto-levels   (white dots on black, stretched)\n"
      "  bbn stipple data/camera.png -n 3000 --plotter fill=spiral,pen=0.5mm -o plot.svg  (each "
      "dot a pen stroke)\n"
      "  bbn stipple data/camera.png -n 5000 --plotter tsp -o line.svg   (one line through all "
      "dots)\n"
      "  bbn stipple data/camera.png --size 200mm --pen 0.5mm -o plot.svg   (a 200 mm page, one "
      "pen width,\n"
      "      the dot count chosen for the tone; --dot-min/--dot-max bound variable dots instead)\n"
      "  cat data/camera.png | bbn stipple - -n 5000 -o -   (a pipe: the SVG on standard output)\n"
      "  bbn stipple data/camera.png -n 20000 --anisotropy structure -o flow.svg   (dots lined "
      "up along edges)\n"
      "  bbn stipple data/camera.png -n 20000 --sigma-v-map halves:0.5:inf -o half.svg   (edges "
      "kept on the left only)\n"
      "Tone: the image is adjusted first, in this order: --levels B:W (or --auto-levels[=P]), "
      "--invert,\n"
      "--gamma (darkness → darkness^gamma: < 1 more ink, > 1 less), --white-cutoff T (paper where\n"
      "the luma is ≥ T); then the dot density and the ink follow the adjusted darkness, and white\n"
      "stays empty. The SVG has one <circle> per dot in pixel units; the PNG is an anti-aliased\n"
      "render. The report (--report) holds tone_psnr, tone_ssim, tone_mae (render and the "
      "adjusted\n"
      "input blurred by the same Gaussian, tone_sigma_px), the adjustment (tone),\n"
      "edge_fraction (dots within one dot spacing of a Canny edge), overlap_fraction, ρ and,\n"
      "with --plotter, path_length (pixels; fills and tsp also pen_down_length and\n"
      "plot_seconds_estimate). Grey+alpha and RGBA images are composited onto white\n"
      "paper first (transparent parts stay empty).");
  c->add_option("image", a->image,
                "input image (PNG, JPEG, BMP, GIF, TGA, PGM/PPM; transparent parts are paper; "
                "'-': standard input); required");  // checked in PlotterArgs::check (a bare
                                                    // --plotter may take it)
  c->add_option("-n,--count", a->n, "number of dots")->capture_default_str();
  c->add_flag("--maximal", a->maximal,
              "maximal dart throwing: a set no dot can be added to, its radius chosen so that it "
              "has about N dots (within 1 %)");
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
  c->add_option("--scale", a->scale,
                "PNG size relative to the image (default 1, or the page's pixels with --size in "
                "px)")
      ->capture_default_str();
  c->add_option("--size", a->size,
                "the SVG's longer side on paper: 200mm, 20cm, 8in or 2000px (CSS px); the other "
                "side follows the aspect (default: one px per image pixel)");
  c->add_option("--dot-min", a->dot_min,
                "variable dots: smallest dot DIAMETER (mm, cm, in, px), the tone match honours it");
  c->add_option("--dot-max", a->dot_max,
                "variable dots: largest dot DIAMETER (mm, cm, in, px), the tone match honours it");
  c->add_option("--pen", a->pen,
                "uniform dots of this pen width (e.g. 0.3mm; implies --dots uniform); without -n "
                "the dot count is chosen to match the tone");
  c->add_option("--points", a->points,
                "also write the dots as points.csv (with radius, colour and the image's size: "
                "bbn render draws it again)");
  c->add_option("--report", a->report,
                "JSON report to write (with the quality measures; '-': standard output)");
  a->plotter.add_to(*c);
  c->add_option("--relax", a->relax, "then relax the dots: ccvt|lloyd (Section 4.2)");
  c->add_option("--iterations", a->iterations, "relaxation iterations")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  a->anisotropy.add_to(*c);
  a->sigma_v_map.add_to(*c);
  c->add_option("--threads", a->threads, kThreadsHelp)->capture_default_str();
  c->callback([a, c] { run(*a, *c); });
}

}  // namespace bbn::cli
