// The plotter SVG: one Inkscape layer per pen, the dots' strokes (or the TSP line) as <path>s in
// pen order. See include/bbn/apps/stipple_plot.hpp.
#include <fmt/format.h>

#include <iterator>

#include "bbn/apps/stipple_plot.hpp"
#include "bbn/core/error.hpp"

namespace bbn {

namespace {

// "M x0 y0 L x1 y1 x2 y2 …" (coordinates to 0.01 px).
void path_data(fmt::memory_buffer& b, const std::vector<double>& xy) {
  auto out = std::back_inserter(b);
  fmt::format_to(out, "M{:.2f} {:.2f}", xy[0], xy[1]);
  for (std::size_t k = 2; k + 1 < xy.size(); k += 2)
    fmt::format_to(out, "{}{:.2f} {:.2f}", k == 2 ? "L" : " ", xy[k], xy[k + 1]);
}

}  // namespace

std::string plotter_svg(const StippleResult& r, const PlotterPlot& plot, const SvgPage& page) {
  std::size_t listed = 0;
  for (const PlotterLayer& l : plot.layers) listed += l.dots.size();
  if (listed != r.size())
    throw InputError(
        fmt::format("plotter_svg: the plot lists {} dots, the stippling has {}", listed, r.size()));
  if (page.width_px != r.width_px || page.height_px != r.height_px)
    throw InputError(fmt::format("plotter_svg: the page is {}×{} px, the stippling {}×{}",
                                 page.width_px, page.height_px, r.width_px, r.height_px));
  fmt::memory_buffer b;
  auto out = std::back_inserter(b);
  fmt::format_to(out,
                 "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
                 "<svg xmlns=\"http://www.w3.org/2000/svg\" "
                 "xmlns:inkscape=\"http://www.inkscape.org/namespaces/inkscape\"{}>\n",
                 svg_size_attributes(page));
  // Inverted: light ink on black paper. The paper is drawn for viewers in a layer whose name
  // starts with '%', which AxiDraw's software does not plot (a plotter would trace a rect).
  if (r.inverted)
    fmt::format_to(
        out,
        "<g inkscape:groupmode=\"layer\" inkscape:label=\"% paper (black, not "
        "plotted)\" id=\"paper\">\n<rect width=\"{}\" height=\"{}\" fill=\"black\"/>\n</g>\n",
        r.width_px, r.height_px);
  for (std::size_t l = 0; l < plot.layers.size(); ++l) {
    const PlotterLayer& layer = plot.layers[l];
    fmt::format_to(out, "<g inkscape:groupmode=\"layer\" inkscape:label=\"{}\" id=\"layer{}\"",
                   layer.label, l + 1);
    if (plot.mode == PlotterMode::Circles) {
      fmt::format_to(out, " fill=\"{}\">\n", layer.color);
      for (const std::uint32_t i : layer.dots)
        fmt::format_to(out, "<circle cx=\"{:.3f}\" cy=\"{:.3f}\" r=\"{:.3f}\"/>\n", r.x_px(i),
                       r.y_px(i), r.dot_radii[i]);
      fmt::format_to(out, "</g>\n");
      continue;
    }
    fmt::format_to(out,
                   " fill=\"none\" stroke=\"{}\" stroke-width=\"{:.4g}\" stroke-linecap=\"round\" "
                   "stroke-linejoin=\"round\">\n",
                   layer.color, plot.pen_px);
    for_each_stroke(r, plot.mode, plot.pen_px, layer, [&](const std::vector<double>& stroke) {
      fmt::format_to(out, "<path d=\"");
      path_data(b, stroke);
      fmt::format_to(out, "\"/>\n");
    });
    fmt::format_to(out, "</g>\n");
  }
  fmt::format_to(out, "</svg>\n");
  return fmt::to_string(b);
}

}  // namespace bbn
