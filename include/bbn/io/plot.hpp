#pragma once
// Small, dependency-free pictures for analysis results: line plots with labelled axes, heat maps,
// point scatters and side-by-side overviews, drawn into RGB rasters (write them with write_png).
// Text uses a built-in 5×7 bitmap font (ASCII; lower case is drawn as upper case).
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "bbn/core/raster.hpp"

namespace bbn::io {

struct Rgb {
  float r = 0, g = 0, b = 0;
};
inline constexpr Rgb kBlack{0, 0, 0}, kWhite{1, 1, 1}, kGrey{0.6f, 0.6f, 0.6f};
inline constexpr Rgb kBlue{0.12f, 0.35f, 0.75f}, kRed{0.85f, 0.15f, 0.1f};

/// A white RGB canvas.
Raster canvas(int width, int height, Rgb fill = kWhite);
/// Blends `c` into pixel (x, y) with opacity a (ignored outside the canvas).
void blend(Raster& img, int x, int y, Rgb c, float a = 1.f);
/// Draws text with its top-left corner at (x, y); each font pixel becomes scale×scale pixels.
void draw_text(Raster& img, int x, int y, const std::string& text, Rgb c = kBlack, int scale = 1);
int text_width(const std::string& text, int scale = 1);
inline int text_height(int scale = 1) {
  return 7 * scale;
}
/// Anti-aliased line of the given width (pixels).
void draw_line(Raster& img, double x0, double y0, double x1, double y1, Rgb c, double width = 1.5);

/// "Nice" tick positions (1, 2, 5 × 10^k) covering [lo, hi], about `target` of them.
std::vector<double> nice_ticks(double lo, double hi, int target = 5);

struct Series {
  std::vector<double> x, y;  ///< non-finite y values break the line
  Rgb color = kBlue;
  std::string label;  ///< shown in a legend when non-empty
};
struct LinePlotOptions {
  int width = 480, height = 320;
  std::string title, x_label, y_label;
  double x_min = std::numeric_limits<double>::quiet_NaN(), x_max = x_min;  ///< NaN: from the data
  double y_min = x_min, y_max = x_min;
  std::vector<double> reference_y;  ///< dashed horizontal reference lines (e.g. 1, or 0 dB)
};
/// A line plot with a frame, ticks, tick labels, axis labels and a title.
Raster line_plot(const std::vector<Series>& series, const LinePlotOptions& o = {});

enum class HeatScale { Linear, Sqrt, Log };
struct HeatMapOptions {
  HeatScale scale = HeatScale::Linear;
  double v_min = 0;  ///< maps to black
  double v_max =
      std::numeric_limits<double>::quiet_NaN();  ///< maps to white; NaN: 99.5th percentile
  bool mark_centre = true;  ///< a small red cross on the centre cell (DC / zero difference)
  int pixel = 1;            ///< screen pixels per cell
};
/// A grey heat map of a row-major w×h grid (row = y, drawn top to bottom).
Raster heat_map(const std::vector<double>& values, int w, int h, const HeatMapOptions& o = {});

/// Points (N×2 row-major) in [0, W]×[0, H] (y down) as black dots on white, `size` pixels along
/// the longer side, dots of the given radius in pixels (anti-aliased).
Raster scatter_plot(const double* xy, std::size_t n, double W, double H, int size = 512,
                    double dot_radius = 0.9);

/// Pictures side by side with a caption above each and an optional title line, on white.
struct Panel {
  Raster image;
  std::string caption;
};
Raster side_by_side(const std::vector<Panel>& panels, const std::string& title = {}, int gap = 16);
/// Pictures one above the other, left-aligned, on white.
Raster stacked(const std::vector<Raster>& rows, int gap = 0);

}  // namespace bbn::io
