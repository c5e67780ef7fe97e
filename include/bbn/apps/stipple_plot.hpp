#pragma once
// Pen-plotter output of a stippling (issue #16): each dot as a stroke a pen can draw, filling the
// disc at the pen's width, or one continuous line through all dots (TSP art).
//
// Modes (`bbn stipple --plotter [SPEC]`):
//   circles  the dots as <circle> discs, ordered along the pen path (bare --plotter; stipple_svg)
//   spiral   an Archimedean spiral from the centre out to R = r − w/2, pitch < w, then one closing
//            circle at R: the stroke of width w covers the disc of radius r
//   hatch    parallel lines at spacing < w clipped to the disc of radius R, drawn as one
//            boustrophedon stroke, then the outline circle at R
//   circle   concentric circles at spacing < w from R inwards, the innermost at radius < w/2,
//            joined radially into one stroke
//   tsp      one polyline through all dot centres in pen-path order (no discs)
// A dot no larger than the pen (r ≤ w/2) is a single pen touch (a zero-length stroke).
//
// Every curve is a polyline: circles are circumscribed polygons whose sagitta is at most
// kPlotTolerance · w (so the stroke never falls short of the disc and overshoots it by at most
// that), and the spiral and hatch pitches leave the same margin. All lengths are image pixels
// (the SVG's user unit); px_per_mm converts to paper.
//
// Colours: with coloured dots the colours are quantised to `pens` colours (deterministic k-means:
// farthest-point start from the darkest colour, at most 20 Lloyd steps ending on an assignment, so
// each dot's pen is its nearest palette colour; sums in dot order), one Inkscape
// layer per pen, lightest first, labelled "1 #rrggbb", "2 …" (the AxiDraw software plots a layer
// by its leading number). Each layer gets its own plotter_path through its dots. Black dots: one
// layer "1 black".
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "bbn/apps/stipple.hpp"
#include "bbn/apps/stipple_page.hpp"
#include "bbn/core/raster.hpp"

namespace bbn {

enum class PlotterMode { Circles, Spiral, Hatch, Circle, Tsp };
/// "circles" | "spiral" | "hatch" | "circle" | "tsp".
const char* to_string(PlotterMode m);

/// Largest sagitta of a polygonised curve, and the margin kept in every fill pitch, as a fraction
/// of the pen width.
inline constexpr double kPlotTolerance = 0.02;

/// The parsed value of `--plotter`: a comma-separated list of `tsp`, `circles`,
/// `fill=spiral|hatch|circle`, `pen=LENGTH` (e.g. 0.3mm), `speed=MM_S` (pen-down),
/// `travel=MM_S` (pen-up), `lift=SECONDS` (per pen lift), `pens=K` (colours, 1..64).
/// Empty: circles, the defaults. Every key but the mode needs a fill or tsp.
struct PlotterSpec {
  PlotterMode mode = PlotterMode::Circles;
  std::optional<Length> pen;  ///< nullopt: the default pen (kDefaultPenMm)
  /// Plot-time estimate. AxiDraw's defaults (speed_pendown 25 %, speed_penup 75 % of its
  /// 8.6979 in/s limit, scaled by 1/110) peak at about 50 and 150 mm/s; a stipple is short moves
  /// that never reach the peak under acceleration, so the estimate takes half: 25 and 75 mm/s,
  /// and 0.1 s per pen lift (lower and raise).
  double down_mm_s = 25, up_mm_s = 75, lift_s = 0.1;
  int pens = 4;           ///< palette size for coloured dots
  bool pens_set = false;  ///< pens= was given
};
inline constexpr double kDefaultPenMm = 0.3;
/// Parses a --plotter value (see PlotterSpec). InputError naming `option` for an unknown key or
/// value, a repeated key, a non-positive number, or tsp together with fill=.
PlotterSpec parse_plotter_spec(const std::string& s, const std::string& option = "--plotter");

/// Appends the pen stroke of one dot (centre cx, cy, radius r, pen width pen_px; image pixels) to
/// `xy` as a polyline x0 y0 x1 y1 …; a zero-length stroke (one point twice) for r ≤ pen_px / 2.
/// Circles mode: the outline circle at r. Tsp: the centre. InputError for pen_px ≤ 0, r < 0 or
/// non-finite input.
void dot_stroke(PlotterMode mode, double cx, double cy, double r, double pen_px,
                std::vector<double>& xy);
/// Length of a polyline x0 y0 x1 y1 …, summed in order.
double polyline_length(const std::vector<double>& xy);

/// Quantises RGB colours (3 floats per colour, [0, 1]) to at most k: returns the cluster of each
/// colour and sets `palette` (3 floats per cluster), clusters ordered lightest first (Rec. 709
/// luma), empty clusters dropped. Deterministic (see the file comment). InputError for k < 1.
std::vector<std::uint32_t> quantise_colors(const std::vector<float>& rgb, int k,
                                           std::vector<float>& palette);

struct PlotterLayer {
  std::string label;                ///< "1 #rrggbb" or "1 black"
  std::string color;                ///< "#rrggbb"
  std::vector<std::uint32_t> dots;  ///< dot indices in pen order
  double path_length_px = 0;        ///< centre-to-centre length of that order
};

/// Calls `f` with every pen stroke of `layer`, in pen order, as a polyline in image pixels: each
/// dot's dot_stroke, or (tsp) the layer's one line through its dots (a single dot: its centre
/// twice). Nothing for an empty layer. What plan_plotter measures, plotter_svg writes and
/// render_plot draws.
void for_each_stroke(const StippleResult& r, PlotterMode mode, double pen_px,
                     const PlotterLayer& layer,
                     const std::function<void(const std::vector<double>&)>& f);

struct PlotterPlot {
  PlotterMode mode = PlotterMode::Circles;
  double pen_px = 0;  ///< stroke width, image pixels
  double px_per_mm = 0;
  std::vector<PlotterLayer> layers;
  double path_length_px = 0;                    ///< Σ layers' centre-to-centre path lengths
  double path_length_nearest_neighbour_px = 0;  ///< the same before 2-opt
  double pen_down_px = 0;     ///< Σ stroke lengths (tsp: the line through the dots)
  double pen_up_px = 0;       ///< Σ travel from each stroke's end to the next one's start
  std::size_t pen_lifts = 0;  ///< strokes (one per dot; tsp: one per layer)
  /// Dots no larger than the pen (r ≤ w/2): drawn as one pen touch, darker than asked for.
  std::size_t pen_touches = 0;
  double seconds_estimate = 0;  ///< down/speed + up/travel + lifts·lift
  double ordering_seconds = 0;  ///< time spent in plotter_path
  double pen_down_mm() const { return pen_down_px / px_per_mm; }
  double pen_up_mm() const { return pen_up_px / px_per_mm; }
};

/// Plans the plot: layers (palette with coloured dots), each layer's pen order (plotter_path) and
/// the lengths and time estimate of `spec` at `pen_px` (image pixels) on a page of `px_per_mm`
/// image pixels per mm. InputError for pen_px or px_per_mm ≤ 0. Deterministic.
PlotterPlot plan_plotter(const StippleResult& r, const PlotterSpec& spec, double pen_px,
                         double px_per_mm, const PlotterOptions& o = {});

/// The plot as SVG (stipple_plot_svg.cpp): the page's size attributes, no background (a plotter
/// would trace it), one Inkscape layer (<g inkscape:groupmode="layer">) per PlotterLayer, stroked
/// fill="none", round caps and joins, at plot.pen_px. Fills: one <path> per dot; tsp: one
/// <path> per layer through its dots. Circles mode: stipple_svg's discs in layer order, one layer
/// per pen. Coordinates to 0.01 px. Inverted (r.inverted): light ink (colours 1 − stored, "1
/// white" without colour) over a black paper rect in a first layer labelled "% paper …", which
/// AxiDraw's software skips (layers named "%…" are not plotted).
std::string plotter_svg(const StippleResult& r, const PlotterPlot& plot, const SvgPage& page);

/// The plot as the pen draws it (stipple_plot_render.cpp), at the image's resolution × scale:
/// every stroke (a dot's fill, or a layer's TSP line) at the pen's width with round caps, over
/// white paper (black when r.inverted) in its layer's colour; grey for one black or white layer,
/// RGB otherwise. A pixel's coverage by a stroke is the share of a 4×4 grid of points in the pixel
/// within w/2 of the polyline (the union of its segments: a stroke over itself does not darken
/// twice), and the strokes are composited "over" in pen order. Circles mode is stipple_svg's
/// discs: render_stipple. InputError for a scale that is not positive and finite.
Raster render_plot(const StippleResult& r, const PlotterPlot& plot, double scale = 1.0);

}  // namespace bbn
