#include "stipple_plot_args.hpp"

#include <fmt/format.h>

#include "bbn/core/error.hpp"

namespace bbn::cli {

void PlotterArgs::add_to(CLI::App& c) {
  c.add_option("--plotter", value,
               "pen-plotter SVG: bare, the dots as discs along a short pen path (NN + 2-opt); "
               "fill=spiral|hatch|circle draws each dot as a stroke filling it at the pen width; "
               "tsp one line through all dots. Keys (comma-separated): pen=0.3mm, speed=25 "
               "(pen-down mm/s), travel=75 (pen-up mm/s), lift=0.1 (s per pen lift), pens=4 "
               "(colours with --color, one Inkscape layer each)")
      ->expected(0, 1)
      ->default_str("circles");
}

void PlotterArgs::check(const CLI::App& c, std::string& image, bool color) {
  given = c.count("--plotter") > 0;
  if (!given) {
    if (image.empty()) throw CLI::RequiredError("image");
    return;
  }
  const bool spec_like = value.find('=') != std::string::npos || value == "tsp" ||
                         value == "circles" || value.find(',') != std::string::npos;
  if (image.empty() && !spec_like) {  // `--plotter IMAGE …`: CLI11 gave the image to --plotter
    image = value;
    value = "circles";
  }
  if (image.empty()) throw CLI::RequiredError("image");
  spec = parse_plotter_spec(value);
  if (spec.pens_set && !color)
    throw InputError(fmt::format("--plotter '{}': pens= has no effect without --color", value));
}

double plotter_pen_px(const PlotterSpec& spec, const SvgPage& page) {
  return page.to_image_px(spec.pen.value_or(Length{kDefaultPenMm, LengthUnit::Mm}));
}

void add_plotter_report(nlohmann::json& j, const PlotterPlot& p, const PlotterSpec& spec) {
  j["plotter_mode"] = to_string(p.mode);
  j["pen_width_px"] = p.pen_px;
  j["pen_width_mm"] = p.pen_px / p.px_per_mm;
  j["pen_down_length"] = p.pen_down_px;
  j["pen_down_length_mm"] = p.pen_down_mm();
  j["pen_up_length"] = p.pen_up_px;
  j["pen_up_length_mm"] = p.pen_up_mm();
  j["pen_lifts"] = p.pen_lifts;
  if (p.mode != PlotterMode::Tsp) j["pen_touches"] = p.pen_touches;
  j["plot_seconds_estimate"] = p.seconds_estimate;
  j["plot_speed_pen_down_mm_s"] = spec.down_mm_s;
  j["plot_speed_pen_up_mm_s"] = spec.up_mm_s;
  j["plot_seconds_per_lift"] = spec.lift_s;
  j["path_length"] = p.path_length_px;
  j["path_length_nearest_neighbour"] = p.path_length_nearest_neighbour_px;
  j["path_seconds"] = p.ordering_seconds;
  if (p.mode == PlotterMode::Tsp) {
    j["tsp_length"] = p.pen_down_px;
    j["tsp_length_mm"] = p.pen_down_mm();
  }
  nlohmann::json layers = nlohmann::json::array();
  for (const PlotterLayer& l : p.layers)
    layers.push_back({{"label", l.label},
                      {"color", l.color},
                      {"dots", l.dots.size()},
                      {"path_length", l.path_length_px}});
  j["plotter_layers"] = layers;
}

}  // namespace bbn::cli
