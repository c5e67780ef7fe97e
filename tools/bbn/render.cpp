// bbn render: any points file drawn as stipples (its dot radius and colour columns) or as a plain
// scatter of small dots, to SVG or PNG, through the stippling's own writers (stipple_svg,
// render_stipple): a points file written by `bbn stipple --points` comes out as the same bytes.
#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <optional>

#include "bbn/apps/stipple.hpp"
#include "bbn/core/error.hpp"
#include "bbn/io/image.hpp"
#include "bbn/io/output.hpp"
#include "bbn/io/points_csv.hpp"
#include "common.hpp"

namespace bbn::cli {

namespace {

constexpr int kDefaultSize = 1024;      // pixels of the longer side when nothing sets the picture
constexpr double kScatterRadius = 1.0;  // output pixels
constexpr int kMaxSide = 65535;

struct RenderArgs {
  std::string points, output, format, domain, dots;
  double dot_radius = 0;
  std::string size;  ///< --size: a length; px (or bare) the picture's pixels, mm/cm/in the page
  int size_px = 0;   ///< --size in pixels
  std::optional<Length> page;  ///< --size in mm, cm or in: the SVG's physical page
  ImageLimitArgs image;
};

enum class DomainKind { Infer, Square, Torus, Pixels, Image };
struct DomainSpec {
  DomainKind kind = DomainKind::Infer;
  int width = 0, height = 0;  // Pixels
  std::string path;           // Image
};

// "WxH" with whole positive numbers, or nothing.
std::optional<std::pair<int, int>> parse_pixels(const std::string& s) {
  const std::size_t x = s.find_first_of("xX");
  if (x == std::string::npos || x == 0 || x + 1 >= s.size()) return std::nullopt;
  int w = 0, h = 0;
  const char* b = s.data();
  const auto [p1, e1] = std::from_chars(b, b + x, w);
  const auto [p2, e2] = std::from_chars(b + x + 1, b + s.size(), h);
  if (e1 != std::errc() || p1 != b + x || e2 != std::errc() || p2 != b + s.size())
    return std::nullopt;
  if (w < 1 || h < 1 || w > kMaxSide || h > kMaxSide)
    throw InputError(
        fmt::format("--domain {}: the sides must be whole numbers from 1 to {}", s, kMaxSide));
  return std::pair{w, h};
}

DomainSpec parse_domain(const std::string& s) {
  DomainSpec d;
  if (s.empty()) return d;
  if (s == "square") return d.kind = DomainKind::Square, d;
  if (s == "torus") return d.kind = DomainKind::Torus, d;
  if (const auto wh = parse_pixels(s)) {
    d.kind = DomainKind::Pixels, d.width = wh->first, d.height = wh->second;
    return d;
  }
  d.kind = DomainKind::Image;
  d.path = s.rfind("image:", 0) == 0 ? s.substr(6) : s;
  if (d.path.empty()) throw InputError("--domain image:PATH needs a path after 'image:'");
  return d;
}

// The format of -o: by its extension, or --format for '-' and names without one.
io::Format output_format(const RenderArgs& a) {
  io::Format f = io::Format::Svg;
  const bool named = io::format_of_extension(a.output, f);
  if (!a.format.empty()) {
    const io::Format given = a.format == "png" ? io::Format::Png : io::Format::Svg;
    if (named && given != f)
      throw InputError(fmt::format("--format {} contradicts -o '{}'", a.format, a.output));
    return given;
  }
  if (named && f != io::Format::Svg && f != io::Format::Png)
    throw InputError(fmt::format(
        "-o '{}': bbn render writes SVG or PNG; give -o a name ending in .svg or .png", a.output));
  const bool plain = a.output == "-" || io::is_special_file(a.output) ||
                     std::filesystem::path(a.output).extension().empty();
  if (!named && !plain)
    throw InputError(fmt::format(
        "-o '{}': bbn render writes SVG or PNG; give -o a name ending in .svg or .png", a.output));
  return f;
}

const io::ExtraColumn* column(const std::vector<io::ExtraColumn>& cols, const char* name) {
  for (const auto& c : cols)
    if (c.name == name) return &c;
  return nullptr;
}

// A column that holds the same whole number of pixels on every line (image_width_px), or 0.
int constant_pixels(const io::ExtraColumn* c) {
  if (!c) return 0;
  const double v = c->values.front();
  for (double x : c->values)
    if (x != v)
      throw InputError(
          fmt::format("column {} changes from line to line ({} and {}): it is the "
                      "image's size, the same on every line",
                      c->name, v, x));
  if (!(v >= 1 && v <= kMaxSide) || v != std::floor(v))
    throw InputError(fmt::format("column {} is {}: a whole number of pixels from 1 to {} is needed",
                                 c->name, v, kMaxSide));
  return int(v);
}

// The picture the positions are drawn on: its pixel grid, and the factor from the file's
// positions to the grid's normalised coordinates (1 when they are those already).
struct Grid {
  int width = 0, height = 0;
  bool toroidal = false;
  double factor_x = 1, factor_y = 1, origin_x = 0, origin_y = 0;
};

Grid grid_of(const DomainSpec& d, const SampleSet& s, const std::vector<io::ExtraColumn>& cols,
             const RenderArgs& a) {
  Grid g;
  const int side = a.size_px > 0 ? a.size_px : kDefaultSize;
  switch (d.kind) {
    case DomainKind::Square:
    case DomainKind::Torus:
      g.width = g.height = side;
      g.toroidal = d.kind == DomainKind::Torus;
      return g;
    case DomainKind::Pixels:
      g.width = d.width, g.height = d.height;
      return g;
    case DomainKind::Image: {
      const Raster img = io::load_image(d.path, io::ImageChannels::Grey, a.image.limits());
      g.width = img.width, g.height = img.height;
      return g;
    }
    case DomainKind::Infer:
      break;
  }
  const int w = constant_pixels(column(cols, "image_width_px"));
  const int h = constant_pixels(column(cols, "image_height_px"));
  if ((w > 0) != (h > 0))
    throw InputError("the file has one of image_width_px and image_height_px but not the other");
  if (w > 0) {  // bbn stipple --points: the image's own grid
    g.width = w, g.height = h;
    return g;
  }
  double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
  for (std::size_t i = 0; i < s.size(); ++i)
    for (int k = 0; k < 2; ++k) {
      lo[k] = std::min(lo[k], s.positions[2 * i + k]);
      hi[k] = std::max(hi[k], s.positions[2 * i + k]);
    }
  if (lo[0] >= 0 && lo[1] >= 0 && hi[0] <= 1 && hi[1] <= 1) {  // the unit square
    g.width = g.height = side;
    return g;
  }
  // Anything else: the positions' extent from the origin (bbn's rectangles of unit area, or pixel
  // coordinates), or their bounding box when some are negative, at the same aspect.
  const double x0 = std::min(0.0, lo[0]), y0 = std::min(0.0, lo[1]);
  const double ew = hi[0] - x0, eh = hi[1] - y0;
  if (!(ew > 0) || !(eh > 0))
    throw InputError(
        "the points lie on a line: give the picture's domain with --domain square|WxH|IMAGE");
  const double aspect = ew / eh;
  g.width = aspect >= 1 ? side : std::max(1, int(std::lround(side * aspect)));
  g.height = aspect >= 1 ? std::max(1, int(std::lround(side / aspect))) : side;
  const double pixel = 1.0 / std::sqrt(double(g.width) * g.height);
  g.factor_x = g.width * pixel / ew, g.factor_y = g.height * pixel / eh;
  g.origin_x = x0, g.origin_y = y0;
  return g;
}

// The dots of the file as a stippling on the grid: positions, radii (image pixels) and colours.
StippleResult dots_of(SampleSet s, const std::vector<io::ExtraColumn>& cols, const Grid& g,
                      bool stipple) {
  StippleResult r;
  if (g.factor_x != 1 || g.factor_y != 1 || g.origin_x != 0 || g.origin_y != 0)
    for (std::size_t i = 0; i < s.size(); ++i) {
      s.positions[2 * i] = (s.positions[2 * i] - g.origin_x) * g.factor_x;
      s.positions[2 * i + 1] = (s.positions[2 * i + 1] - g.origin_y) * g.factor_y;
    }
  r.sampling.samples = std::move(s);
  r.domain = PlanarDomain::pixel_grid(g.width, g.height, g.toroidal);
  r.width_px = g.width, r.height_px = g.height;
  const std::size_t n = r.size();
  r.dot_radii.assign(n, float(kScatterRadius));
  if (!stipple) return r;
  if (const io::ExtraColumn* c = column(cols, "dot_radius_px")) {
    for (std::size_t i = 0; i < n; ++i) {
      if (c->values[i] < 0)
        throw InputError(
            fmt::format("dot_radius_px of point {} is {}: a dot's radius must be 0 or more", i + 1,
                        c->values[i]));
      r.dot_radii[i] = float(c->values[i]);
    }
  }
  const io::ExtraColumn* rgb[3] = {column(cols, "dot_red"), column(cols, "dot_green"),
                                   column(cols, "dot_blue")};
  const int have = int(rgb[0] != nullptr) + int(rgb[1] != nullptr) + int(rgb[2] != nullptr);
  if (have != 0 && have != 3)
    throw InputError("the file has some of dot_red, dot_green and dot_blue but not all three");
  bool any = false;
  for (int k = 0; k < have; ++k)
    for (std::size_t i = 0; i < n; ++i) {
      const double v = rgb[k]->values[i];
      if (!(v >= 0 && v <= 1))
        throw InputError(
            fmt::format("{} of point {} is {}: colours are in [0, 1]", rgb[k]->name, i + 1, v));
      any = any || v != 0;
    }
  if (any) {  // all black (bbn stipple without --color) stays a grey picture, as stipple drew it
    r.dot_colors.resize(3 * n);
    for (std::size_t i = 0; i < n; ++i)
      for (int k = 0; k < 3; ++k) r.dot_colors[3 * i + k] = float(rgb[k]->values[i]);
  }
  float hi = 0;
  for (float v : r.dot_radii) hi = std::max(hi, v);
  r.dot_radius_px = hi;
  return r;
}

// The same dots on a picture `s` times the grid's size (radii scaled with it).
StippleResult scaled(StippleResult r, double s) {
  const int w = std::max(1, int(std::lround(r.width_px * s)));
  const int h = std::max(1, int(std::lround(r.height_px * s)));
  const double old_pixel = r.domain.pixel_size();
  r.domain = PlanarDomain::pixel_grid(w, h, r.domain.toroidal());
  const double fx = double(w) / r.width_px * r.domain.pixel_size() / old_pixel;
  const double fy = double(h) / r.height_px * r.domain.pixel_size() / old_pixel;
  auto& p = r.sampling.samples.positions;
  for (std::size_t i = 0; i < r.size(); ++i) p[2 * i] *= fx, p[2 * i + 1] *= fy;
  for (float& v : r.dot_radii) v = float(v * s);
  r.dot_radius_px *= s;
  r.width_px = w, r.height_px = h;
  return r;
}

void run(RenderArgs a, const CLI::App& c) {
  if (!a.dots.empty() && a.dots != "stipple" && a.dots != "scatter")
    throw InputError(fmt::format("--dots {}: use stipple or scatter", a.dots));
  if (!a.format.empty() && a.format != "svg" && a.format != "png")
    throw InputError(fmt::format("--format {}: use svg or png", a.format));
  if (c.count("--dot-radius") && !(a.dot_radius > 0 && a.dot_radius <= 1e4))
    throw InputError(
        fmt::format("--dot-radius must be in (0, 10000] pixels, got {}", a.dot_radius));
  if (c.count("--size")) {  // as bbn stipple's --size: px sets the picture, a unit the page
    const Length l = parse_length(a.size, "--size");
    if (l.unit == LengthUnit::Px) {
      if (!(l.value >= 1 && l.value <= kMaxSide && l.value == std::floor(l.value)))
        throw InputError(
            fmt::format("--size must be from 1 to {} whole pixels, got {}", kMaxSide, a.size));
      a.size_px = int(l.value);
    } else {
      if (output_format(a) != io::Format::Svg)
        throw InputError(fmt::format(
            "--size {}: a physical size is the SVG's page; a PNG takes --size in pixels", a.size));
      a.page = l;
    }
  }
  const DomainSpec spec = parse_domain(a.domain);
  for (const char* opt : {"--max-pixels", "--downscale"})
    no_effect_unless(c, opt, spec.kind == DomainKind::Image,
                     "without an image to read (--domain IMAGE)");
  const io::Format format = output_format(a);
  io::OutputSet out;
  out.add_input(a.points);
  if (spec.kind == DomainKind::Image) out.add_input(spec.path);
  out.plan(a.output, format, "-o");
  if (validate_only()) return;

  std::vector<io::ExtraColumn> cols;
  SampleSet s = io::read_points(a.points, &cols);
  if (s.position_dim != 2)
    throw InputError(
        fmt::format("'{}' has a z column: bbn render draws points in the plane (x, y)", a.points));
  const bool has_radii = column(cols, "dot_radius_px") != nullptr;
  const bool stipple =
      a.dots.empty() ? has_radii || c.count("--dot-radius") > 0 : a.dots == "stipple";
  if (stipple && !has_radii && !c.count("--dot-radius"))
    throw InputError(
        fmt::format("--dots stipple: '{}' has no dot_radius_px column; give the "
                    "dots a size with --dot-radius R",
                    a.points));
  const Grid g = grid_of(spec, s, cols, a);
  StippleResult r = dots_of(std::move(s), cols, g, stipple);
  // --size: the longer side of the picture; it rescales a grid the file or --domain set.
  const bool grid_given =
      spec.kind == DomainKind::Pixels || spec.kind == DomainKind::Image ||
      (spec.kind == DomainKind::Infer && column(cols, "image_width_px") != nullptr);
  if (a.size_px > 0 && grid_given) {
    const double f = double(a.size_px) / std::max(r.width_px, r.height_px);
    if (f != 1) r = scaled(std::move(r), f);
  }
  if (format == io::Format::Png && double(r.width_px) * r.height_px > 4e8)
    throw InputError(fmt::format("the picture would be {}×{} pixels: give a smaller --size",
                                 r.width_px, r.height_px));
  if (!stipple || c.count("--dot-radius")) {
    const float rad = float(c.count("--dot-radius") ? a.dot_radius : kScatterRadius);
    std::fill(r.dot_radii.begin(), r.dot_radii.end(), rad);
    r.dot_radius_px = rad;
  }
  out.put(a.output, format,
          format == io::Format::Svg ? stipple_svg(r, {}, svg_page(r.width_px, r.height_px, a.page))
                                    : io::encode_png(render_stipple(r)));
  out.commit();
  print_written(out, {a.output});
}

}  // namespace

void register_render(CLI::App& app) {
  auto a = std::make_shared<RenderArgs>();
  auto* c = app.add_subcommand("render", "Draw a points file as stipples or as a scatter picture");
  c->footer(
      "Examples:\n"
      "  bbn render dots.csv -o dots.png          a `bbn stipple --points` file: the same picture\n"
      "  bbn render samples.csv -o samples.svg    a `bbn sample` file: a scatter of small dots\n"
      "  bbn render samples.csv --domain image:data/camera.png --dots stipple --dot-radius 2 "
      "-o s.png\n"
      "Domain (where the positions are, in bbn's normalised coordinates: a W×H image covers\n"
      "[0, W/√(WH)] × [0, H/√(WH)]): by default a stipple file's image_width_px and\n"
      "image_height_px columns; else the unit square when every point is in it; else the points'\n"
      "extent from the origin (or their bounding box when some are negative), at its aspect.\n"
      "Stipple dots: dot_radius_px (image pixels) and dot_red/green/blue ([0, 1]) of the file;\n"
      "scatter dots: black, --dot-radius output pixels (default 1).");
  c->add_option("points", a->points,
                "points file (x,y[,v0..][,radius][,dot_radius_px,dot_red,dot_green,dot_blue]; "
                "'-': standard input)")
      ->required();
  c->add_option("-o,--output", a->output,
                "SVG or PNG to write, by its extension ('-': standard output, SVG unless "
                "--format png)")
      ->required();
  c->add_option("--format", a->format, "svg | png: the format of -o when its name has none");
  c->add_option("--domain", a->domain,
                "the positions' domain: square | torus (the unit square, --size pixels a side) | "
                "WxH (a W×H pixel image) | image:PATH (an image's size) (default: infer, see "
                "below)");
  c->add_option("--dots", a->dots,
                "stipple (the file's radius and colour columns; the default when it has "
                "dot_radius_px) | scatter (small black dots; the default otherwise)");
  c->add_option("--dot-radius", a->dot_radius,
                "every dot this many pixels of the output picture (overrides dot_radius_px)");
  c->add_option("--size", a->size,
                "the picture's longer side: pixels (2000 or 2000px; default: the image's size, "
                "or 1024 for the unit square and inferred domains), or the SVG's page on paper "
                "(200mm, 20cm, 8in) as in bbn stipple");
  a->image.add_to(*c);
  c->callback([a, c] { run(*a, *c); });
}

}  // namespace bbn::cli
