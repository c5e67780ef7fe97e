#pragma once
// Options shared by `bbn stipple` and `bbn compare` (and bbn video / animate): the tone controls,
// dot sizes, colour and the measures' JSON form.
#include <fmt/format.h>

#include <algorithm>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "bbn/apps/stipple.hpp"
#include "bbn/core/error.hpp"
#include "bbn/io/image.hpp"
#include "bbn/io/points_csv.hpp"
#include "common.hpp"

namespace bbn::cli {

struct StippleLook {
  std::string sigma_v = "9", conflict = "mean", dots = "variable", feature = "grey",
              size_rule = "density";
  double gamma = 1.0, max_ratio = 8, max_size_ratio = 4, tone_sigma = 0, rho_target = 0.72;
  bool color = false, invert = false;
  std::string levels;  ///< --levels B:W
  double auto_levels = 0, white_cutoff = 1;
  std::string seed = "1";
  ImageLimitArgs image;
  SampleLimitArgs limits;

  /// Registers the options on `c`. `image_input` false (bbn animate, which renders its frames):
  /// without --feature, --color and the image limits (--max-pixels, --downscale).
  void add_to(CLI::App& c, bool image_input = true) {
    c.add_option("--sigma-v", sigma_v, "feature weight σv of the bilateral metric (inf: adaptive)")
        ->capture_default_str();
    c.add_option("--seed", seed, "random seed, 0 to 2^64 - 1")->capture_default_str();
    c.add_option("--gamma", gamma,
                 "tone: darkness → darkness^gamma (after --levels and --invert): < 1 darkens, "
                 "> 1 lightens; dots and ink both follow it")
        ->capture_default_str();
    c.add_flag("--invert", invert,
               "white dots on black: the image is inverted before stippling and the outputs are "
               "drawn inverted (the SVG gets a black background)");
    c.add_option("--levels", levels,
                 "BLACK:WHITE, values in [0, 1]: stretch BLACK→0 and WHITE→1 first (clamped)")
        ->option_text("B:W");
    // A flag (bare: 1, the value CLI11 gives a numeric flag) with an optional "=P", not an option
    // with an optional value, which would swallow the image in `bbn stipple --auto-levels a.jpg`.
    c.add_flag("--auto-levels", auto_levels,
               "stretch the P-th and (100−P)-th luma percentiles to black and white "
               "(off unless given; --auto-levels alone: P = 1; --auto-levels=P)")
        ->option_text("[=P]");
    c.add_option("--white-cutoff", white_cutoff,
                 "no dots where the adjusted image's luma is ≥ T (in (0, 1]; 1: off)")
        ->capture_default_str();
    c.add_option("--conflict", conflict, "conflict rule of bilateral/adaptive: mean|min|max")
        ->capture_default_str();
    c.add_option("--max-radius-ratio", max_ratio, "largest / smallest dot spacing")
        ->capture_default_str()
        ->check(CLI::Range(1.0, 64.0));
    c.add_option("--rho-target", rho_target,
                 "dart throwing's target ρ: closer to 0.75 packs the dots more evenly, more slowly")
        ->capture_default_str()
        ->check(CLI::Range(0.3, 0.8));
    c.add_option("--dots", dots,
                 "dot sizes: variable (default: per-dot ink, see --size-rule) | uniform (one size)")
        ->capture_default_str();
    c.add_option("--size-rule", size_rule,
                 "variable dots: density (π r² = darkness × the dot's Voronoi area) | fit "
                 "(density, then fitted on the render) | jacobian (radius ∝ d_p/d, Figure 13)")
        ->capture_default_str();
    c.add_option("--max-size-ratio", max_size_ratio, "variable dots: largest / smallest radius")
        ->capture_default_str()
        ->check(CLI::Range(1.0, 64.0));
    if (image_input) {
      c.add_option("--feature", feature, "bilateral feature: grey | rgb (density follows grey)")
          ->capture_default_str();
      c.add_flag("--color,--colour", color, "draw each dot in the image's colour at its position");
      image.add_to(c);
    }
    limits.add_to(c);
    c.add_option("--tone-sigma", tone_sigma,
                 "σ (pixels) of the Gaussian blur of the tone measures (0: the mean dot spacing)")
        ->capture_default_str()
        ->check(CLI::Range(0.0, 1000.0));
  }
  StippleOptions options(std::size_t n, StippleMetric metric) const {
    StippleOptions o;
    o.dots = n;
    o.metric = metric;
    o.sigma_v = parse_sigma_v(sigma_v);
    if (!levels.empty()) o.tone.levels = parse_tone_levels(levels);
    o.tone.auto_levels_percent = auto_levels;
    o.tone.invert = invert;
    o.tone.gamma = gamma;
    o.tone.white_cutoff = white_cutoff;
    validate(o.tone);
    o.seed = parse_seed(seed);
    o.conflict = parse_conflict_rule(conflict.c_str());
    o.max_radius_ratio = max_ratio;
    o.rho_target = rho_target;
    o.dot_mode = parse_dot_mode(dots);
    o.max_size_ratio = max_size_ratio;
    o.size_rule = parse_size_rule(size_rule);
    o.feature = parse_stipple_feature(feature);
    o.color = color;
    return o;
  }
  /// The image as the options need it: RGB for --feature rgb or --color, grey otherwise;
  /// transparent pixels composited onto white paper.
  Raster load(const std::string& path) const {
    const bool rgb = color || parse_stipple_feature(feature) == StippleFeature::Rgb;
    return io::load_image(path, rgb ? io::ImageChannels::Rgb : io::ImageChannels::Grey,
                          image.limits());
  }
  /// Checks values and combinations before anything is read. `metrics` are the metrics the
  /// command will run (one for stipple, the list for compare).
  void check(const CLI::App& c, const std::vector<StippleMetric>& metrics, long long n,
             const char* metric_option = "--metric") const {
    if (n <= 0) throw InputError(fmt::format("-n must be a positive dot count, got {}", n));
    limits.check(n, "-n");
    (void)options(std::size_t(n), metrics.front());  // parses every value
    auto uses = [&](auto pred) { return std::any_of(metrics.begin(), metrics.end(), pred); };
    const bool bilateral = uses([](StippleMetric m) { return m == StippleMetric::Bilateral; });
    const bool own_rule = uses([](StippleMetric m) {
      return m == StippleMetric::Bilateral || m == StippleMetric::Adaptive;
    });
    const std::string m = metric_option;
    no_effect_unless(c, "--sigma-v", bilateral,
                     "without " + m + " bilateral (adaptive, mean- and min-conflict are σv = inf)");
    no_effect_unless(c, "--feature", bilateral,
                     "without " + m + " bilateral (the others compare positions only)");
    no_effect_unless(c, "--conflict", own_rule,
                     "with " + m + " mean-conflict or min-conflict (the metric names the rule)");
    const bool variable = parse_dot_mode(dots) == DotMode::Variable;
    // bbn stipple's --pen sets dots to uniform: say so rather than name a flag not typed.
    const char* uniform = c.count("--dots") ? "with --dots uniform" : "with uniform dots (--pen)";
    no_effect_unless(c, "--size-rule", variable, uniform);
    no_effect_unless(c, "--max-size-ratio", variable, uniform);
  }
  /// The ranges CLI11's validators hold the numbers to on the command line, for callers without
  /// one (the Python module): InputError naming the option.
  void check_ranges() const {
    const auto range = [](double v, double lo, double hi, const char* option) {
      if (!(v >= lo && v <= hi))
        throw InputError(fmt::format("{} must be in [{}, {}], got {}", option, lo, hi, v));
    };
    range(max_ratio, 1.0, 64.0, "--max-radius-ratio");
    range(rho_target, 0.3, 0.8, "--rho-target");
    range(max_size_ratio, 1.0, 64.0, "--max-size-ratio");
    range(tone_sigma, 0.0, 1000.0, "--tone-sigma");
  }
  StippleMeasureOptions measure_options() const {
    StippleMeasureOptions m;
    m.tone_sigma_px = tone_sigma;
    return m;
  }
};

/// The report's "tone" object: the adjustment as applied (the resolved black and white points of
/// --levels or --auto-levels, null without) and its order.
inline nlohmann::json tone_json(const ToneAdjust& t, const std::optional<ToneLevels>& applied) {
  nlohmann::json j;
  j["levels"] =
      applied ? nlohmann::json::array({applied->black, applied->white}) : nlohmann::json();
  j["auto_levels_percent"] = t.auto_levels_percent;
  j["invert"] = t.invert;
  j["gamma"] = t.gamma;
  j["white_cutoff"] = t.white_cutoff;
  j["order"] = kToneOrder;
  return j;
}

inline void add_measures(nlohmann::json& j, const StippleMeasures& m) {
  j["tone_psnr"] = m.tone_psnr;
  j["tone_ssim"] = m.tone_ssim;
  j["tone_mae"] = m.tone_mae;
  j["tone_sigma_px"] = m.tone_sigma_px;
  j["mean_ink"] = m.mean_ink;
  j["edge_fraction"] = m.edge_fraction;
  j["edge_area_fraction"] = m.edge_area_fraction;
  j["edge_coverage"] = m.edge_coverage;
  j["edge_distance_px"] = m.edge_distance_px;
  j["edge_pixels"] = m.edge_pixels;
  j["overlap_fraction"] = m.overlap_fraction;
}

/// The extra points.csv columns of a stippling: the drawn dot's radius (pixels) and colour (RGB in
/// [0, 1]; black without --color).
inline std::vector<io::ExtraColumn> dot_columns(const StippleResult& r) {
  const std::size_t n = r.size();
  std::vector<io::ExtraColumn> extra{
      {"dot_radius_px", {}}, {"dot_red", {}}, {"dot_green", {}}, {"dot_blue", {}}};
  for (auto& e : extra) e.values.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    extra[0].values[i] = r.dot_radii[i];
    for (int c = 0; c < 3; ++c)
      extra[1 + c].values[i] = r.dot_colors.empty() ? 0.0 : r.dot_colors[3 * i + c];
  }
  return extra;
}

/// `extra` and the image's size in pixels (image_width_px, image_height_px, the same on every
/// line): what `bbn render` needs to draw a stipple points file again, bit for bit.
inline std::vector<io::ExtraColumn> with_image_size(std::vector<io::ExtraColumn> extra,
                                                    const StippleResult& r) {
  extra.push_back({"image_width_px", std::vector<double>(r.size(), double(r.width_px))});
  extra.push_back({"image_height_px", std::vector<double>(r.size(), double(r.height_px))});
  return extra;
}

inline void add_dot_sizes(nlohmann::json& j, const StippleResult& r) {
  float lo = 0, hi = 0;
  if (!r.dot_radii.empty()) {
    const auto [a, b] = std::minmax_element(r.dot_radii.begin(), r.dot_radii.end());
    lo = *a, hi = *b;
  }
  j["dot_radius_px"] = r.dot_radius_px;
  j["dot_radius_min_px"] = lo;
  j["dot_radius_max_px"] = hi;
}

}  // namespace bbn::cli
