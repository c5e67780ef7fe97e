#include "bbn/apps/stipple.hpp"

#include <fmt/format.h>
#include <Eigen/LU>  // determinant

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "bbn/core/error.hpp"

namespace bbn {

StippleMetric parse_stipple_metric(const std::string& s) {
  if (s == "bilateral") return StippleMetric::Bilateral;
  if (s == "adaptive") return StippleMetric::Adaptive;
  if (s == "mean-conflict" || s == "mean") return StippleMetric::MeanConflict;
  if (s == "min-conflict" || s == "min") return StippleMetric::MinConflict;
  throw InputError(fmt::format(
      "unknown stippling metric '{}': use bilateral, adaptive, mean-conflict or min-conflict", s));
}
const char* to_string(StippleMetric m) {
  switch (m) {
    case StippleMetric::Adaptive:
      return "adaptive";
    case StippleMetric::MeanConflict:
      return "mean-conflict";
    case StippleMetric::MinConflict:
      return "min-conflict";
    case StippleMetric::Bilateral:
      break;
  }
  return "bilateral";
}
DotMode parse_dot_mode(const std::string& s) {
  if (s == "uniform") return DotMode::Uniform;
  if (s == "variable") return DotMode::Variable;
  throw InputError(fmt::format("unknown dot mode '{}': use uniform or variable", s));
}
const char* to_string(DotMode m) {
  return m == DotMode::Variable ? "variable" : "uniform";
}
SizeRule parse_size_rule(const std::string& s) {
  if (s == "jacobian") return SizeRule::Jacobian;
  if (s == "density") return SizeRule::Density;
  if (s == "fit") return SizeRule::Fit;
  throw InputError(fmt::format("unknown dot size rule '{}': use jacobian, density or fit", s));
}
const char* to_string(SizeRule r) {
  switch (r) {
    case SizeRule::Jacobian:
      return "jacobian";
    case SizeRule::Fit:
      return "fit";
    case SizeRule::Density:
      break;
  }
  return "density";
}
StippleFeature parse_stipple_feature(const std::string& s) {
  if (s == "grey" || s == "gray") return StippleFeature::Grey;
  if (s == "rgb") return StippleFeature::Rgb;
  throw InputError(fmt::format("unknown stippling feature '{}': use grey or rgb", s));
}
const char* to_string(StippleFeature f) {
  return f == StippleFeature::Rgb ? "rgb" : "grey";
}

double tone_curve(double grey, double gamma) {
  const double dark = std::clamp(1.0 - grey, 0.0, 1.0);
  return dark <= 0 ? 0.0 : std::pow(dark, gamma);
}

Raster stipple_importance(const Raster& grey, double gamma) {
  if (!(gamma > 0) || !std::isfinite(gamma))
    throw InputError(fmt::format("the tone curve's gamma must be positive, got {}", gamma));
  Raster importance(grey.width, grey.height, 1);
  for (std::size_t i = 0; i < grey.pixels(); ++i)
    importance.data[i] = float(tone_curve(grey.data[i], gamma));
  return importance;
}

Raster luma(const Raster& image) {
  if (image.channels == 1) return image;
  if (image.channels != 3)
    throw InputError(
        fmt::format("stipple: expected a grey or RGB image, got {} channels", image.channels));
  Raster g(image.width, image.height, 1);
  const float *r = image.plane(0), *gg = image.plane(1), *b = image.plane(2);
  for (std::size_t i = 0; i < image.pixels(); ++i)
    g.data[i] = 0.2126f * r[i] + 0.7152f * gg[i] + 0.0722f * b[i];
  return g;
}

BilateralMetric stipple_metric(const StippleOptions& o) {
  if (o.metric == StippleMetric::Bilateral) return BilateralMetric{1.0, o.sigma_v};
  return BilateralMetric::spatial();
}
ConflictRule stipple_conflict(const StippleOptions& o) {
  switch (o.metric) {
    case StippleMetric::MeanConflict:
      return ConflictRule::Mean;
    case StippleMetric::MinConflict:
      return ConflictRule::Min;
    default:
      return o.conflict;
  }
}

namespace {

// The radius at which to draw the 1-pixel coverage ramp of a dot of radius `rad` so that the ramp's
// ink (its coverage summed over the pixels, averaged over sub-pixel positions) is the disk's area
// π rad², as an exact area-coverage rasteriser of the SVG gives. A ramp drawn at rad itself
// (coverage clamp(rad − d + ½) at distance d) holds π rad² + π/12 for rad ≥ ½ and π(rad + ½)³/3
// below: 0.26 px² too much per dot, a third of the ink of a dot of radius ½, which is what dense
// stipplings draw (50,000 dots on 384×303 px have radii of 0.25–1 px). The excess would be taken
// out by the global tone match, but unevenly: small dots (dense regions, feature walls) too dark,
// large ones too light.
inline double ramp_radius(double rad) {
  constexpr double kFull = 1.0 / 3.0;  // rad² at which the unclamped ramp radius is ½
  return rad * rad >= kFull ? std::sqrt(rad * rad - 1.0 / 12.0) : std::cbrt(3.0 * rad * rad) - 0.5;
}

// Over-compositing of one dot into a 1-channel raster, rows [ylo, yhi) only: v ← v·(1 − cov) +
// cov·ink, coverage from the signed distance of the pixel centre to the circle (a 1-pixel ramp at
// ramp_radius, so that the dot's ink is its area).
inline void splat_dot(Raster& img, int c, double cx, double cy, double rad, float ink, int ylo,
                      int yhi) {
  const int w = img.width;
  const double ramp = ramp_radius(rad) + 0.5;
  const int x0 = std::max(0, int(std::floor(cx - rad - 1))),
            x1 = std::min(w - 1, int(cx + rad + 1));
  const int y0 = std::max(ylo, int(std::floor(cy - rad - 1))),
            y1 = std::min(yhi - 1, int(cy + rad + 1));
  float* plane = img.plane(c);
  for (int y = y0; y <= y1; ++y) {
    const double dy = y + 0.5 - cy;
    for (int x = x0; x <= x1; ++x) {
      const double dx = x + 0.5 - cx;
      const double cov = std::clamp(ramp - std::sqrt(dx * dx + dy * dy), 0.0, 1.0);
      if (cov > 0) {
        float& v = plane[std::size_t(y) * w + x];
        v = float(v * (1.0 - cov) + cov * ink);
      }
    }
  }
}

float dot_luma(const StippleResult& r, std::size_t i) {
  if (r.dot_colors.empty()) return 0.f;
  const float* c = &r.dot_colors[3 * i];
  return 0.2126f * c[0] + 0.7152f * c[1] + 0.0722f * c[2];
}

// Renders the dots into img (scale × the image), in bands of rows in parallel: each band draws the
// dots that reach it in index order, so every pixel sees the same sequence of "over" operations as
// a serial render (the result is identical). `ink(i, c)` is dot i's value in channel c.
template <class Ink>
void render_dots(const StippleResult& r, double scale, Raster& img, Ink ink) {
  constexpr int kBand = 32;
  const int h = img.height, bands = (h + kBand - 1) / kBand;
  const std::size_t n = r.size();
  auto rows = [&](std::size_t i, int& b0, int& b1) {
    const double cy = r.y_px(i) * scale, rad = r.dot_radii[i] * scale;
    const int y0 = std::max(0, int(std::floor(cy - rad - 1))),
              y1 = std::min(h - 1, int(cy + rad + 1));
    if (y0 > y1) return false;
    b0 = y0 / kBand, b1 = y1 / kBand;
    return true;
  };
  std::vector<std::uint32_t> start(std::size_t(bands) + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    int b0, b1;
    if (rows(i, b0, b1))
      for (int b = b0; b <= b1; ++b) ++start[std::size_t(b) + 1];
  }
  for (int b = 0; b < bands; ++b) start[std::size_t(b) + 1] += start[std::size_t(b)];
  std::vector<std::uint32_t> items(start.back()), fill(start.begin(), start.end() - 1);
  for (std::size_t i = 0; i < n; ++i) {
    int b0, b1;
    if (rows(i, b0, b1))
      for (int b = b0; b <= b1; ++b) items[fill[std::size_t(b)]++] = std::uint32_t(i);
  }
  tbb::parallel_for(0, bands, [&](int b) {
    const int ylo = b * kBand, yhi = std::min(h, ylo + kBand);
    for (std::uint32_t k = start[std::size_t(b)]; k < start[std::size_t(b) + 1]; ++k) {
      const std::uint32_t i = items[k];
      const double cx = r.x_px(i) * scale, cy = r.y_px(i) * scale, rad = r.dot_radii[i] * scale;
      for (int c = 0; c < img.channels; ++c) splat_dot(img, c, cx, cy, rad, ink(i, c), ylo, yhi);
    }
  });
}

// The render's luma at scale 1 (what the tone match and the measures look at).
double mean_ink(const StippleResult& r) {
  const Raster img = render_stipple_luma(r);
  double ink = 0;
  for (float v : img.data) ink += 1.0 - v;
  return ink / double(img.pixels());
}

}  // namespace

void assign_dots(StippleResult& r, const Raster& original, const StippleOptions& o) {
  if (!(o.max_size_ratio >= 1) || !std::isfinite(o.max_size_ratio))
    throw InputError(fmt::format("--max-size-ratio must be at least 1, got {}", o.max_size_ratio));
  Raster storage;
  const Raster& image = toned_image(original, o.tone, storage);
  r.inverted = o.tone.invert;
  const double lo = o.dot_radius_min_px, hi = o.dot_radius_max_px;
  check_radius_bounds(lo, hi, "stipple");
  if (!(o.pen_radius_px >= 0) || !std::isfinite(o.pen_radius_px))
    throw InputError(
        fmt::format("stipple: the pen radius must be positive, got {}", o.pen_radius_px));
  if (o.pen_radius_px > 0 && o.dot_mode != DotMode::Uniform)
    throw InputError("stipple: a pen radius needs uniform dots");
  auto bound = [&](double rad) { return bound_radius(rad, lo, hi); };
  const std::size_t n = r.size();
  r.dot_mode = o.dot_mode;
  r.size_rule = o.size_rule;
  const bool variable = o.dot_mode == DotMode::Variable;
  const SizeRule rule = o.size_rule;
  r.dot_colors.clear();
  if (o.color) {
    r.dot_colors.resize(3 * n);
    for (std::size_t i = 0; i < n; ++i) {
      const auto p = r.sampling.samples.position(i);
      const int px = r.domain.pixel_x(p[0]), py = r.domain.pixel_y(p[1]);
      for (int c = 0; c < 3; ++c)
        r.dot_colors[3 * i + c] = image.at(px, py, image.channels == 3 ? c : 0);
    }
  }
  if (variable && rule == SizeRule::Fit) {  // territories, then fitted on the render
    fit_dot_sizes(r, luma(image),
                  {o.max_size_ratio, o.territory_iterations, o.blur_fit_iterations, lo, hi});
    return;
  }
  if (o.pen_radius_px > 0) {  // one pen: the size is given, the tone is N's business
    r.dot_radii.assign(n, float(o.pen_radius_px));
    r.dot_radius_px = o.pen_radius_px;
    return;
  }
  // Relative sizes (largest 1), then one base radius from the ink and the tone match.
  std::vector<float> ratio(n, 1.f);
  double base = 0;
  const double area_px = double(r.width_px) * r.height_px;
  if (variable && rule == SizeRule::Density) {
    // π r_i² = darkness summed over dot i's Voronoi territory (stipple_sizes.cpp).
    fit_dot_sizes(r, luma(image), {o.max_size_ratio, 0, 0});
    base = r.dot_radius_px;
    for (std::size_t i = 0; i < n; ++i) ratio[i] = base > 0 ? float(r.dot_radii[i] / base) : 1.f;
  } else {
    // d_p(s)/d(s) = 1 / (σp det(JᵀJ)^¼) (see the header), capped below at 1/max_size_ratio.
    if (variable && !r.bilateral.spatial_only()) {
      const double floor_ratio = 1.0 / o.max_size_ratio;
      for (std::size_t i = 0; i < n; ++i) {
        const auto p = r.sampling.samples.position(i);
        const double det = r.domain.jtj(p[0], p[1], r.bilateral).determinant();
        ratio[i] = float(std::max(floor_ratio, 1.0 / (r.bilateral.sigma_p * std::pow(det, 0.25))));
      }
    }
    // Ink: Σ π r_i² = mean darkness × image area (overlaps aside).
    double sum_ratio2 = 0;
    for (float q : ratio) sum_ratio2 += double(q) * q;
    base = n ? std::sqrt(r.mean_darkness * area_px / (std::numbers::pi * sum_ratio2)) : 0.0;
  }
  r.dot_radii.assign(n, 0.f);
  auto set_radii = [&] {
    for (std::size_t i = 0; i < n; ++i) r.dot_radii[i] = float(bound(base * ratio[i]));
    r.dot_radius_px = bound(base);
  };
  set_radii();
  // The tone match: one scale s of all dot areas (base²) such that the render's mean ink is the
  // mean darkness. Were dots disjoint, ink ∝ s and one step would do; overlaps make the ink
  // saturate (in colour most of all, where a dot drawn in its pixel's colour must cover its whole
  // territory and larger light dots paint over darker ones), and a step assuming ink ∝ s
  // undershoots render after render (coffee in colour, 20k dots: 6 % short after two). So the
  // steps are secant steps on log ink against log s, the elasticity measured by the last two
  // renders (1 at the start, kept in [0.1, 2]), each step at most ×4 in area, until the mean ink
  // is within 0.2 % of its target (or the last step was tiny, below) or tone_match_iterations
  // renders are spent.
  const double log_target = std::log(r.mean_darkness);
  double log_s = 0, elasticity = 1, prev_log_s = 0, prev_log_ink = 0;
  for (int it = 0; it < o.tone_match_iterations && n; ++it) {
    const double ink = mean_ink(r);
    if (!(ink > 0)) break;
    const double log_ink = std::log(ink);
    if (it > 0 && log_s != prev_log_s)
      elasticity = std::clamp((log_ink - prev_log_ink) / (log_s - prev_log_s), 0.1, 2.0);
    if (std::abs(log_target - log_ink) < 2e-3) break;
    prev_log_s = log_s, prev_log_ink = log_ink;
    const double step =
        std::clamp((log_target - log_ink) / elasticity, -std::log(4.0), std::log(4.0));
    log_s += step;
    base *= std::exp(step / 2);  // radius ∝ √area
    set_radii();
    // A secant step of under 3 % from a measured elasticity leaves an error of second order (on
    // the grey photos, 0.1 % after a 2.6 % step): no render is spent to confirm it, so grey
    // images stop after two renders, as the fixed two steps before.
    if (it > 0 && std::abs(step) < 0.03) break;
  }
}

namespace {
// The plan's checks and tone, whatever the features are.
StipplePlan plan_tone(Raster grey, const StippleOptions& o) {
  if (o.dots == 0) throw InputError("stipple: the number of dots must be positive");
  StipplePlan p;
  p.grey = std::move(grey);
  p.importance = stipple_importance(p.grey, 1.0);  // the gamma is in the tone adjustment
  p.bilateral = stipple_metric(o);
  p.bilateral.validate();
  double sum = 0;
  for (float v : p.grey.data) sum += std::clamp(1.0 - double(v), 0.0, 1.0);
  p.mean_darkness = sum / double(p.grey.pixels());
  const char* white = o.tone.identity()
                          ? "the image is white: there is nothing to stipple"
                          : "the image is white after the tone adjustment (levels, invert, gamma, "
                            "white cutoff): there is nothing to stipple";
  if (p.mean_darkness <= 1e-6) throw InputError(white);
  double max_importance = 0;
  for (float v : p.importance.data) max_importance = std::max(max_importance, double(v));
  if (max_importance <= 0) throw InputError(white);
  return p;
}
}  // namespace

StipplePlan plan_stipple(const Raster& original, const StippleOptions& o) {
  if (original.channels != 1 && original.channels != 3)
    throw InputError(
        fmt::format("stipple: expected a grey or RGB image, got {} channels", original.channels));
  if (o.feature == StippleFeature::Rgb && original.channels != 3)
    throw InputError("stipple: --feature rgb needs an RGB image (load it as RGB)");
  Raster storage;
  const Raster& image = toned_image(original, o.tone, storage);
  StipplePlan p = plan_tone(luma(image), o);
  p.domain = PlanarDomain::from_raster(o.feature == StippleFeature::Rgb ? image : p.grey, false);
  return p;
}

StipplePlan plan_stipple(const Raster& grey, const Raster& features, const StippleOptions& o) {
  if (grey.channels != 1)
    throw InputError(fmt::format("stipple: the tone must be 1 channel, got {}", grey.channels));
  if (features.width != grey.width || features.height != grey.height || features.channels < 1)
    throw InputError(
        fmt::format("stipple: the features ({}×{}) and the tone ({}×{}) differ in size",
                    features.width, features.height, grey.width, grey.height));
  Raster storage;
  StipplePlan p = plan_tone(toned_image(grey, o.tone, storage), o);
  p.domain = PlanarDomain::from_raster(features, false);
  return p;
}

DartThrowingOptions stipple_darts(const StipplePlan& p, const StippleOptions& o) {
  DartThrowingOptions d;
  d.target_count = o.dots;
  d.metric = p.bilateral;
  d.importance = &p.importance;
  d.max_radius_ratio = o.max_radius_ratio;
  d.rho_target = o.rho_target;
  d.conflict = stipple_conflict(o);
  d.seed = o.seed;
  d.progress = o.progress;
  d.anisotropy = o.anisotropy;
  d.sigma_v_map = o.sigma_v_map;
  if (o.maximal) d.maximal_target = o.dots;
  return d;
}

StippleResult stipple(const StipplePlan& p, const DartThrowingOptions& d, const Raster& image,
                      const StippleOptions& o) {
  StippleResult r;
  r.width_px = image.width, r.height_px = image.height;
  r.metric = o.metric;
  r.bilateral = d.metric;
  r.domain = p.domain;
  r.mean_darkness = p.mean_darkness;
  r.sampling = throw_darts(r.domain, d);
  assign_dots(r, image, o);
  return r;
}

StippleResult stipple(const Raster& image, const StippleOptions& o) {
  const StipplePlan p = plan_stipple(image, o);
  return stipple(p, stipple_darts(p, o), image, o);
}

std::string stipple_svg(const StippleResult& r, const std::vector<std::uint32_t>& order,
                        const std::optional<SvgPage>& page) {
  if (!order.empty() && order.size() != r.size())
    throw InputError(fmt::format("stipple_svg: the order lists {} dots, the stippling has {}",
                                 order.size(), r.size()));
  const SvgPage p = page ? *page : svg_page(r.width_px, r.height_px);
  if (p.width_px != r.width_px || p.height_px != r.height_px)
    throw InputError(
        fmt::format("stipple_svg: the page is for a {}×{} image, the stippling is {}×{}",
                    p.width_px, p.height_px, r.width_px, r.height_px));
  fmt::memory_buffer b;
  auto out = std::back_inserter(b);
  fmt::format_to(
      out,
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      "<svg xmlns=\"http://www.w3.org/2000/svg\"{4}>\n"
      "<rect width=\"{0}\" height=\"{1}\" fill=\"{2}\"/>\n<g id=\"dots\" fill=\"{3}\">\n",
      r.width_px, r.height_px, r.inverted ? "black" : "white", r.inverted ? "white" : "black",
      svg_size_attributes(p));
  const bool color = !r.dot_colors.empty();
  for (std::size_t k = 0; k < r.size(); ++k) {
    const std::size_t i = order.empty() ? k : order[k];
    fmt::format_to(out, "<circle cx=\"{:.3f}\" cy=\"{:.3f}\" r=\"{:.3f}\"", r.x_px(i), r.y_px(i),
                   r.dot_radii[i]);
    if (color) {
      auto byte = [&](int c) {
        const float v = std::clamp(r.dot_colors[3 * i + c], 0.f, 1.f);
        return int(std::lround((r.inverted ? 1.f - v : v) * 255));  // inverted: 1 − stored
      };
      fmt::format_to(out, " fill=\"#{:02x}{:02x}{:02x}\"", byte(0), byte(1), byte(2));
    }
    fmt::format_to(out, "/>\n");
  }
  fmt::format_to(out, "</g>\n</svg>\n");
  return fmt::to_string(b);
}

Raster render_stipple(const StippleResult& r, double scale) {
  if (!(scale > 0) || !std::isfinite(scale))
    throw InputError(fmt::format("the render scale must be positive, got {}", scale));
  const int w = std::max(1, int(std::lround(r.width_px * scale)));
  const int h = std::max(1, int(std::lround(r.height_px * scale)));
  const bool color = !r.dot_colors.empty();
  Raster img(w, h, color ? 3 : 1, 1.f);
  // Coverage of each pixel by a disk, composited "over" (overlapping dots do not add up past ink).
  render_dots(r, scale, img, [&](std::size_t i, int c) {
    return color ? r.dot_colors[3 * i + std::size_t(c)] : 0.f;
  });
  // Inverted: the render of the inverted image, inverted. "Over" is affine in the value, so this is
  // exactly the white dots (colour 1 − stored) composited onto black.
  if (r.inverted)
    for (float& v : img.data) v = 1.f - v;
  return img;
}

void render_stipple_luma(const StippleResult& r, Raster& out) {
  const int w = std::max(1, r.width_px), h = std::max(1, r.height_px);
  if (out.width != w || out.height != h || out.channels != 1) {
    out = Raster(w, h, 1, 1.f);
  } else {
    std::fill(out.data.begin(), out.data.end(), 1.f);
  }
  render_dots(r, 1.0, out, [&](std::size_t i, int) { return dot_luma(r, i); });
}
Raster render_stipple_luma(const StippleResult& r) {
  Raster img;
  render_stipple_luma(r, img);
  return img;
}

}  // namespace bbn
