#pragma once
// `bbn stipple --plotter [SPEC]`: the option, its value and the plotter's report keys (the glue
// between the CLI and include/bbn/apps/stipple_plot.hpp).
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <string>

#include "bbn/apps/stipple_page.hpp"
#include "bbn/apps/stipple_plot.hpp"

namespace bbn::cli {

struct PlotterArgs {
  std::string value;  ///< the --plotter value ("circles" when bare)
  PlotterSpec spec;
  bool given = false;

  /// Registers --plotter with an optional value (`--plotter`, `--plotter fill=spiral`,
  /// `--plotter=tsp`).
  void add_to(CLI::App& c);
  /// Parses the value (InputError naming --plotter). `image`: the command's image positional; a
  /// bare --plotter before the image takes the image's name as its value, which is given back
  /// here (the value is no plotter spec: no '=' and no mode word). `color`: whether the dots are
  /// coloured (pens= needs --color).
  void check(const CLI::App& c, std::string& image, bool color);
  /// Fills or tsp: the plot needs plan_plotter / plotter_svg (circles keep stipple_svg).
  bool strokes() const { return given && spec.mode != PlotterMode::Circles; }
};

/// The pen width in image pixels: spec.pen on `page`, else kDefaultPenMm.
double plotter_pen_px(const PlotterSpec& spec, const SvgPage& page);
/// The plotter's report keys for a fill or tsp plot: plotter_mode, pen_width_px/_mm,
/// pen_down_length(_mm), pen_up_length(_mm), pen_lifts, pen_touches (fills: dots no larger than
/// the pen), plot_seconds_estimate with the speeds
/// it assumed, path_length (Σ layers), plotter_layers; tsp adds tsp_length(_mm).
void add_plotter_report(nlohmann::json& j, const PlotterPlot& plot, const PlotterSpec& spec);

}  // namespace bbn::cli
