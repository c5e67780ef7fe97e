// bbn.stipple and bbn.Stippling: `bbn stipple` (tools/bbn/stipple.cpp) from Python. The options
// go through the CLI's own StippleLook (stipple_args.hpp) and the report through its
// stipple_report (stipple_report.hpp): the same dots, the same SVG bytes, the same report keys.
#include <fmt/format.h>

#include <cmath>
#include <optional>
#include <string>

#include <pybind11/stl.h>

#include "args.hpp"
#include "arrays.hpp"
#include "bbn/apps/stipple.hpp"
#include "bbn/apps/stipple_page.hpp"
#include "bbn/apps/stipple_tone.hpp"
#include "bbn/core/error.hpp"
#include "bbn/io/image.hpp"
#include "bbn/io/output.hpp"
#include "bindings.hpp"
#include "common.hpp"
#include "stipple_args.hpp"
#include "stipple_report.hpp"

namespace bbn::python {

namespace {

// What the report names the image when it came as an array.
constexpr const char* kArrayName = "<array>";

struct Stippling {
  StippleResult result;
  SvgPage page;
  nlohmann::json report, measures;
  double max_pixels = 100e6;  // the PNG's limit (--max-pixels)
  std::string image;          // the image's path ("" for an array): save() never writes over it
};

// The scale of a render, checked as `bbn stipple --scale` checks it.
void check_scale(const Stippling& s, double scale) {
  if (!(scale > 0 && scale <= 16))
    throw InputError(fmt::format("scale must be in (0, 16], got {}", scale));
  const double px = double(s.result.width_px) * s.result.height_px * scale * scale;
  if (px > s.max_pixels)
    throw InputError(
        fmt::format("the render at scale {} would have {:.0f} megapixels, over max_pixels ({:.0f})",
                    scale, px / 1e6, s.max_pixels / 1e6));
}

Stippling run_stipple(const py::object& image, long long n_in, const std::string& metric,
                      const py::object& sigma_v, const py::object& seed, const std::string& dots,
                      const std::string& size_rule, double max_size_ratio, bool color,
                      const std::string& feature, const std::string& conflict,
                      double max_radius_ratio, double rho_target, bool maximal, double gamma,
                      bool invert, const std::optional<std::pair<double, double>>& levels,
                      double auto_levels, double white_cutoff, double tone_sigma, double max_pixels,
                      std::optional<int> threads) {
  const std::size_t n = as_count(n_in, "n");
  cli::StippleLook look;
  look.sigma_v = as_sigma_v(sigma_v);
  look.seed = as_seed(seed);
  look.dots = dots;
  look.size_rule = size_rule;
  look.max_size_ratio = max_size_ratio;
  look.color = color;
  look.feature = feature;
  look.conflict = conflict;
  look.max_ratio = max_radius_ratio;
  look.rho_target = rho_target;
  look.gamma = gamma;
  look.invert = invert;
  if (levels) look.levels = fmt::format("{}:{}", levels->first, levels->second);
  look.auto_levels = auto_levels;
  look.white_cutoff = white_cutoff;
  look.tone_sigma = tone_sigma;
  if (!(max_pixels >= 1))
    throw InputError(fmt::format("max_pixels must be >= 1, got {}", max_pixels));
  look.image.max_pixels = max_pixels;
  look.check_ranges();
  look.limits.check((long long)n, "n");
  StippleOptions o = look.options(n, parse_stipple_metric(metric));  // parses every value
  o.maximal = maximal;
  const bool rgb = o.color || o.feature == StippleFeature::Rgb;
  // The image: read as the CLI reads it, or converted from the array before the GIL goes.
  std::string path;
  Raster array;
  if (is_path(image)) {
    path = as_path(image, "image");
  } else {
    array = as_raster(image, "image");
    // A colour array with grey options: grey as the CLI reads a colour file as grey (8-bit
    // channels, stb's luma), not stipple()'s own luma of RGB, so that it gets the file's dots.
    if (!rgb) array = io::grey_from_rgb(array);
    if (rgb && array.channels == 1) {  // grey as RGB, as a grey file read as RGB
      Raster c(array.width, array.height, 3);
      for (int ch = 0; ch < 3; ++ch)
        std::copy(array.data.begin(), array.data.end(), c.data.begin() + ch * array.pixels());
      array = std::move(c);
    }
    if (double(array.width) * array.height > max_pixels)
      throw InputError(fmt::format("image has {} × {} pixels, over max_pixels ({:.0f})",
                                   array.width, array.height, max_pixels));
  }
  Stippling s;
  s.max_pixels = max_pixels;
  s.image = path;
  {
    py::gil_scoped_release release;
    const auto limit = cli::limit_threads(threads.value_or(0));
    const Raster loaded = path.empty() ? Raster() : look.load(path);
    const Raster& img = path.empty() ? array : loaded;
    s.result = stipple(img, o);
    s.page = svg_page(img.width, img.height);
    const ToneAdjustment toned = adjust_tone(img, o.tone);
    StippleMeasures m;
    s.report =
        cli::stipple_report(s.result, o, look, toned, s.page,
                            {path.empty() ? kArrayName : path, "", ""}, s.result.bilateral, &m);
    s.report["peak_memory_mib"] = cli::peak_memory_mib();
    cli::add_measures(s.measures, m);
  }
  return s;
}

std::string svg_of(const Stippling& s) {
  py::gil_scoped_release release;
  return stipple_svg(s.result, {}, s.page);
}

Raster render_of(const Stippling& s, double scale) {
  check_scale(s, scale);
  py::gil_scoped_release release;
  return render_stipple(s.result, scale);
}

void save(const Stippling& s, const py::object& where, double scale) {
  const std::string path = as_path(where, "path");
  io::Format f = io::Format::Svg;
  if (!io::format_of_extension(path, f) || (f != io::Format::Svg && f != io::Format::Png))
    throw InputError(fmt::format(
        "'{}': Stippling.save writes SVG or PNG; give a name ending in .svg or .png", path));
  if (f == io::Format::Png) check_scale(s, scale);
  py::gil_scoped_release release;
  io::OutputSet out;
  out.add_input(s.image);
  out.plan(path, f, "path");
  out.put(path, f,
          f == io::Format::Svg ? stipple_svg(s.result, {}, s.page)
                               : io::encode_png(render_stipple(s.result, scale)),
          "path");
  out.commit();
}

}  // namespace

void register_stipple(py::module_& m) {
  py::class_<Stippling>(m, "Stippling",
                        "A stippling: the dots of bbn.stipple, their sizes and colours, the SVG "
                        "and PNG `bbn stipple` writes, and its report.")
      .def_property_readonly(
          "positions",
          [](const Stippling& s) {
            const StippleResult& r = s.result;
            std::vector<double> p(2 * r.size());
            for (std::size_t i = 0; i < r.size(); ++i)
              p[2 * i] = r.x_px(i), p[2 * i + 1] = r.y_px(i);
            return to_numpy(std::move(p), 2);
          },
          "(N, 2) float64: the dot centres in pixels (x right, y down; the SVG's cx, cy).")
      .def_property_readonly(
          "sizes",
          [](const Stippling& s) {
            return to_numpy(
                std::vector<double>(s.result.dot_radii.begin(), s.result.dot_radii.end()), 0);
          },
          "(N,) float64: the dot radii in pixels (points.csv's dot_radius_px).")
      .def_property_readonly(
          "colors",
          [](const Stippling& s) -> py::object {
            if (s.result.dot_colors.empty()) return py::none();
            return to_numpy(
                std::vector<double>(s.result.dot_colors.begin(), s.result.dot_colors.end()), 3);
          },
          "(N, 3) float64 RGB in [0, 1] with color=True (points.csv's dot_red, dot_green, "
          "dot_blue: with invert=True the SVG draws 1 − these), else None.")
      .def_property_readonly(
          "width", [](const Stippling& s) { return s.result.width_px; }, "Image width in pixels.")
      .def_property_readonly(
          "height", [](const Stippling& s) { return s.result.height_px; },
          "Image height in pixels.")
      .def_property_readonly(
          "report", [](const Stippling& s) { return to_python(s.report); },
          "dict: the keys of `bbn stipple --report` (svg and png None: nothing was written; image "
          "'<array>' for an array).")
      .def_property_readonly(
          "measures", [](const Stippling& s) { return to_python(s.measures); },
          "dict: the report's quality measures: tone_psnr, tone_ssim, tone_mae, tone_sigma_px, "
          "mean_ink, edge_fraction, edge_area_fraction, edge_coverage, edge_distance_px, "
          "edge_pixels, overlap_fraction.")
      .def("svg", &svg_of,
           "The SVG `bbn stipple` writes (one <circle> per dot, pixel units), byte for byte.")
      .def(
          "render", [](const Stippling& s, double scale) { return to_numpy(render_of(s, scale)); },
          py::kw_only(), py::arg("scale") = 1.0,
          "The PNG's raster (`bbn stipple --png`, --scale): (H, W) grey or (H, W, 3) with "
          "colours, float32 in [0, 1] (1 = white), at scale × the image's size; scale in (0, 16].")
      .def("save", &save, py::arg("path"), py::kw_only(), py::arg("scale") = 1.0,
           "Writes the SVG (.svg) or the PNG render (.png, at `scale`) through the CLI's output "
           "layer: a temporary file renamed onto `path`, never over the image stippled.")
      .def("__len__", [](const Stippling& s) { return s.result.size(); })
      .def("__repr__", [](const Stippling& s) {
        return fmt::format("<bbn.Stippling: {} dots on {}×{} px, metric {}, {} dots>",
                           s.result.size(), s.result.width_px, s.result.height_px,
                           to_string(s.result.metric), to_string(s.result.dot_mode));
      });

  m.def("stipple", &run_stipple, py::arg("image"), py::arg("n") = 20000, py::kw_only(),
        py::arg("metric") = "bilateral", py::arg("sigma_v") = py::float_(9.0),
        py::arg("seed") = py::int_(1), py::arg("dots") = "variable",
        py::arg("size_rule") = "density", py::arg("max_size_ratio") = 4.0, py::arg("color") = false,
        py::arg("feature") = "grey", py::arg("conflict") = "mean",
        py::arg("max_radius_ratio") = 8.0, py::arg("rho_target") = 0.72, py::arg("maximal") = false,
        py::arg("gamma") = 1.0, py::arg("invert") = false, py::arg("levels") = py::none(),
        py::arg("auto_levels") = 0.0, py::arg("white_cutoff") = 1.0, py::arg("tone_sigma") = 0.0,
        py::arg("max_pixels") = 100e6, py::arg("threads") = py::none(),
        R"(Stipples an image: n dots whose density follows its darkness (`bbn stipple`).

image: a path (PNG, JPEG, BMP, GIF, TGA, PGM/PPM; read as the CLI reads it) or an array, (H, W)
  grey or (H, W, 3) RGB: uint8 (/255, the same floats as the CLI reading the PNG, so the same
  dots), uint16 (/65535), float32 or float64 in [0, 1]; 1 is white.
n: the number of dots (-n).
metric: bilateral | adaptive (sigma_v = inf) | mean-conflict | min-conflict (--metric).
sigma_v: the feature weight σv (a number, or inf / 'inf'); seed: 0 to 2**64 - 1.
dots: variable (per-dot ink, see size_rule) | uniform; size_rule: density | fit | jacobian;
max_size_ratio: variable dots' largest / smallest radius (1 to 64).
color: draw each dot in the image's colour; feature: grey | rgb (the bilateral feature).
conflict: mean | min | max; max_radius_ratio: largest / smallest spacing (1 to 64);
rho_target: dart throwing's target ρ (0.3 to 0.8); maximal: a maximal set of about n dots.
Tone (applied in this order): levels=(black, white) or auto_levels=P (percent; 0: off), invert,
gamma (darkness → darkness**gamma), white_cutoff (no dots where the luma is ≥ it; 1: off).
tone_sigma: the blur of the tone measures in pixels (0: the mean dot spacing).
max_pixels: the largest image (and render) in pixels (--max-pixels).
threads: None for all cores, else at most that many (the dots do not depend on it).

Returns a Stippling. ValueError for bad values, with the CLI's message.)");
}

}  // namespace bbn::python
