#pragma once
// Image stippling (paper, Section 6.3): bilateral dart throwing on an image, with the dot density
// following darkness through a tone curve and the grey (or RGB) value as the feature, so that dots
// stay blue noise in smooth regions and gather along edges.
//
// Tone: the image is first adjusted (StippleOptions::tone, stipple_tone.hpp: levels, invert, gamma
// on the darkness, white cutoff), then importance(p) = darkness(p) = 1 − luma ∈ [0, 1] of the
// adjusted image, and the tone match targets its mean darkness (so --gamma moves the ink). Darts
// are drawn ∝ importance · √det(JᵀJ) and the conflict radius is r(s) = r / √(importance / max),
// capped at max_radius_ratio · r: white (importance 0) stays empty, black gets the smallest radius
// r and so saturates as a maximal Poisson disk set — blue noise, never clumped.
//
// Metrics (the comparisons of the paper's Figures 2 and 9), all on the same importance field:
//   bilateral      d of Eq. 1 with the given σv, conflict rule `conflict` (default mean)
//   adaptive       σv = ∞ (plain adaptive dart throwing), conflict rule `conflict`
//   mean-conflict  σv = ∞, threshold (r(s) + r(s'))/2          (Wei 2008)
//   min-conflict   σv = ∞, threshold min(r(s), r(s'))          (Kalantari and Sen 2011)
// With the default conflict rule, adaptive and mean-conflict are the same sampler.
//
// Dot sizes: uniform (one radius for all dots), or variable: radius ∝ d_p(s)/d(s), the ratio of
// the local spatial to bilateral distance. Locally d ≈ |J δp| (Eq. 4), and along the eigenvectors
// of J' = (JᵀJ)^½ (Eq. 12) the ratio is (1/σp)/λ_i; we take the geometric mean over the two
// directions, d_p/d = (1/σp) / √(λ1 λ2) = 1 / (σp · det(JᵀJ)^¼). Bilateral sampling packs dots
// √det(JᵀJ) times more densely per unit area, so dots of area ∝ (d_p/d)² keep the ink per unit area
// (the tone) unchanged. `max_size_ratio` caps the largest to smallest dot (Figure 13).
//
// That is the paper's rule (`SizeRule::Jacobian`). It is a local, smoothed estimate of how densely
// the sampler packed the dots, and at a 1–2 px edge it misses (docs/EXPERIMENTS.md). The default
// for variable dots, `SizeRule::Density`, measures the packing instead: each dot's territory is
// the set of pixels nearer to it than to any other dot (a pixel Voronoi diagram of the actual
// dots) and π r² = the darkness summed over its territory (capped at twice the territory's area),
// then one global scale makes the mean ink match (the tone match, as for uniform dots).
// `SizeRule::Fit` goes on from there: the radii are corrected on the render so that the ink of
// every territory, then the blurred ink at every dot, matches its target, overlaps and spill into
// the neighbours included (see fit_dot_sizes). Every rule applies to every metric alike.
#include <algorithm>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "bbn/apps/stipple_page.hpp"
#include "bbn/apps/stipple_tone.hpp"
#include "bbn/core/raster.hpp"
#include "bbn/synthesis/dart_throwing.hpp"

namespace bbn {

enum class StippleMetric { Bilateral, Adaptive, MeanConflict, MinConflict };
enum class DotMode { Uniform, Variable };
enum class StippleFeature { Grey, Rgb };
/// How variable dots get their sizes: the paper's d_p/d from the Jacobian; ink per Voronoi
/// territory (density); or that, then fitted on the render (fit). See fit_dot_sizes.
enum class SizeRule { Jacobian, Density, Fit };

/// "bilateral" | "adaptive" | "mean-conflict" | "min-conflict" (InputError otherwise).
StippleMetric parse_stipple_metric(const std::string& s);
const char* to_string(StippleMetric m);
/// "uniform" | "variable".
DotMode parse_dot_mode(const std::string& s);
const char* to_string(DotMode m);
/// "jacobian" | "density" | "fit".
SizeRule parse_size_rule(const std::string& s);
const char* to_string(SizeRule r);
/// "grey" (or "gray") | "rgb".
StippleFeature parse_stipple_feature(const std::string& s);
const char* to_string(StippleFeature f);

/// The tone curve: importance = (1 − grey)^gamma, grey clamped to [0, 1]. Monotone non-increasing
/// in grey; 0 at white, 1 at black. stipple() uses gamma 1 on the tone-adjusted image (whose
/// gamma step makes the darkness darkness^γ: the same curve, with the ink following it).
double tone_curve(double grey, double gamma);
/// The tone curve applied to every pixel of a grey raster.
Raster stipple_importance(const Raster& grey, double gamma);
/// Rec. 709 luma of an RGB raster (a grey raster is returned as is).
Raster luma(const Raster& image);

struct StippleOptions {
  std::size_t dots = 20000;  ///< N
  StippleMetric metric = StippleMetric::Bilateral;
  double sigma_v = 9;  ///< σv of the bilateral metric (∞: plain adaptive stippling)
  /// The tone adjustment (levels, invert, gamma, white cutoff) applied to the image before
  /// anything else: by plan_stipple to the plan's tone and features and by assign_dots to the
  /// image it sizes and colours the dots from. Identity (the default): the image as given.
  ToneAdjust tone{};
  double max_radius_ratio = 8;  ///< largest / smallest conflict radius r(s)
  /// Dart throwing's target ρ (the radius derived from N): lower than `bbn sample`'s 0.75 because
  /// the importance-weighted packing saturates sooner than a uniform one. At 0.75 the last rounds
  /// took two thirds of the darts for no measured change in tone or edges (docs/BENCHMARKS.md).
  double rho_target = 0.72;
  /// Maximal dart throwing (issue 19): the dots a maximal set whose radius is chosen so that it
  /// has about `dots` of them (DartThrowingOptions::maximal_target; rho_target unused).
  bool maximal = false;
  ConflictRule conflict = ConflictRule::Mean;     ///< bilateral and adaptive metrics
  StippleFeature feature = StippleFeature::Grey;  ///< rgb needs a 3-channel image
  /// Variable by default: bilateral sampling puts more dots on feature walls than darkness asks
  /// for, and only per-dot sizes give that ink back (uniform dots: 7.5 dB worse tone on camera.png
  /// at 20k, docs/EXPERIMENTS.md). Uniform dots stay one flag away (e.g. for a pen of one width).
  DotMode dot_mode = DotMode::Variable;
  double max_size_ratio = 4;               ///< variable dots: largest / smallest dot radius
  SizeRule size_rule = SizeRule::Density;  ///< variable dots: jacobian | density | fit
  /// Fit rule: render-and-correct updates of the radii on hard, then on blurred territories.
  int territory_iterations = 1, blur_fit_iterations = 5;
  bool color = false;  ///< draw each dot in the image's colour at its position
  /// At most this many renders to rescale the dot radii so that the render's mean ink matches the
  /// image's mean darkness (overlapping dots would otherwise make the picture too light); secant
  /// steps, stopping once within 0.2 % (grey photos: 2 renders; colour ones 5–6, because
  /// overlapping colour dots saturate).
  int tone_match_iterations = 6;
  /// Bounds on every drawn radius, in pixels (0: none; e.g. half the --dot-min / --dot-max pen
  /// widths). They are applied inside every step of the tone match (and of the fit rule's
  /// updates), so the matched ink is the ink drawn; when they make the mean darkness unreachable
  /// the tone match ends at the bound and the render's mean ink says by how much it missed.
  /// InputError: negative, not finite, or min > max.
  double dot_radius_min_px = 0, dot_radius_max_px = 0;
  /// Uniform dots only: every dot this radius in pixels (a pen's half width), no tone match (the
  /// count N must then carry the tone: stipple_pen). 0: the tone match sets the radius.
  /// InputError with variable dots, or negative / not finite.
  double pen_radius_px = 0;
  std::uint64_t seed = 1;
  ProgressCallback progress{};
  /// Anisotropic stippling (domain/anisotropy_field.hpp): the J̇ field the darts are thrown with
  /// (DartThrowingOptions::anisotropy; the CLI passes it to the relaxation too). It must fit the
  /// plan's domain (the image's pixel grid, or 1 pixel); the caller keeps it alive. nullptr =
  /// isotropic.
  const AnisotropyField* anisotropy = nullptr;
  /// Spatially varying σv (domain/sigma_v_map.hpp; DartThrowingOptions::sigma_v_map): it must
  /// fit the plan's domain; the caller keeps it alive. nullptr = σv everywhere.
  const SigmaVMap* sigma_v_map = nullptr;
};

/// σv and the conflict rule a metric stands for.
BilateralMetric stipple_metric(const StippleOptions& o);
ConflictRule stipple_conflict(const StippleOptions& o);

struct StippleResult {
  DartThrowingResult sampling;  ///< positions in the domain's normalised coordinates
  PlanarDomain domain;
  int width_px = 0, height_px = 0;
  double dot_radius_px = 0;       ///< the uniform radius (variable: the largest dot's radius)
  std::vector<float> dot_radii;   ///< per dot, in pixels
  std::vector<float> dot_colors;  ///< per dot RGB in [0,1] (3 per dot); empty: black dots
  double mean_darkness = 0;
  StippleMetric metric = StippleMetric::Bilateral;
  DotMode dot_mode = DotMode::Uniform;
  SizeRule size_rule = SizeRule::Density;  ///< with dot_mode Variable
  BilateralMetric bilateral{};             ///< the metric the dots were thrown with
  /// Drawn inverted (StippleOptions::tone.invert): the dots were computed as black on white on the
  /// inverted image; stipple_svg and render_stipple draw white dots (colour 1 − stored) on black.
  /// render_stipple_luma stays internal (black on white, against the adjusted image).
  bool inverted = false;

  std::size_t size() const { return sampling.samples.size(); }
  /// Dot i's centre in pixels.
  double x_px(std::size_t i) const {
    return sampling.samples.positions[2 * i] / domain.pixel_size();
  }
  double y_px(std::size_t i) const {
    return sampling.samples.positions[2 * i + 1] / domain.pixel_size();
  }
};

/// Stipples an image (values in [0, 1], 1 = white; 1 channel, or 3 for RGB). The image is first
/// tone-adjusted (options.tone); the dot density follows the adjusted luma; the feature is that
/// luma or (feature rgb) the adjusted RGB values.
StippleResult stipple(const Raster& image, const StippleOptions& options);

/// What stipple() builds before it throws darts, for callers that change the dart options (the
/// video stippler: fixed samples, a given radius). stipple(image, o) is
/// stipple(plan_stipple(image, o), stipple_darts(plan, o), image, o).
struct StipplePlan {
  Raster grey;        ///< the image's luma
  Raster importance;  ///< the tone curve on grey
  PlanarDomain domain;
  BilateralMetric bilateral;  ///< the metric of the options' StippleMetric
  double mean_darkness = 0;
};
/// Checks the image and options (InputError: wrong channel count, N = 0, bad tone values, an image
/// white after the tone adjustment) and builds the plan from the tone-adjusted image.
StipplePlan plan_stipple(const Raster& image, const StippleOptions& options);
/// The plan of a frame whose tone and features come apart (bbn animate, Eq. 15): `grey` the tone
/// (1 channel in [0, 1]), `features` the feature raster of the domain (any channel count, the same
/// size). options.feature is not used; options.tone adjusts `grey` only (not the features).
/// InputError as plan_stipple's, or for a size mismatch.
StipplePlan plan_stipple(const Raster& grey, const Raster& features, const StippleOptions& options);
/// The dart-throwing options stipple() uses (importance points into `plan`: keep it alive).
DartThrowingOptions stipple_darts(const StipplePlan& plan, const StippleOptions& options);
/// Throws the darts with `darts`, then sizes and colours the dots (assign_dots).
StippleResult stipple(const StipplePlan& plan, const DartThrowingOptions& darts,
                      const Raster& image, const StippleOptions& options);

/// (Re)computes dot radii and colours for r's current positions (after relaxation, say): sizes from
/// the dot mode, colours from `image` when options.color, then the tone match. `image` is the
/// original: options.tone is applied to it here (colours are stored as in the adjusted image), and
/// r.inverted is set from options.tone.invert.
void assign_dots(StippleResult& r, const Raster& image, const StippleOptions& options);

/// The territory of every dot: for each pixel (row-major, image size) the index of the nearest dot
/// centre (ties: the lower index), or −1 for pure white pixels (`darkness` 0 there) farther than
/// two mean dot spacings from every dot (they are nobody's; ink there is counted by no dot).
/// `darkness` may be empty (every pixel is labelled). Uniform grid of the dots, ring search,
/// parallel over rows.
std::vector<std::int32_t> dot_territories(const StippleResult& r, const Raster* darkness = nullptr);

/// A radius clamped to the bounds [lo, hi] (pixels; hi 0: no upper bound, lo 0: no lower one).
inline double bound_radius(double r, double lo, double hi) {
  if (hi > 0) r = std::min(r, hi);
  return std::max(r, lo);
}
/// InputError, naming `who`, unless lo and hi are 0 (none) or positive and finite with lo ≤ hi.
void check_radius_bounds(double lo, double hi, const char* who);

struct DotFitOptions {
  double max_size_ratio = 4;     ///< largest / smallest dot radius
  int territory_iterations = 1;  ///< render-and-correct updates on the hard territories
  int blur_iterations = 5;       ///< then on blurred ink (σ = the mean dot spacing)
  /// Bounds on every radius, in pixels, after every step (0: none); see StippleOptions.
  double min_radius_px = 0, max_radius_px = 0;
};
/// The density size rule: sets r.dot_radii so that each dot's ink matches the darkness of its
/// territory. Start: π r_i² e_i = Σ darkness over the territory (dot_territories; e_i the dot's
/// darkness, 1 for black), as if dots did not overlap, capped at twice the territory's area. Then
/// `territory_iterations` times: render the dots (overlaps composited as in render_stipple) and
/// scale each r_i² by target / rendered ink of its territory (clamped to [¼, 4]); then
/// `blur_iterations` times the same with soft territories: r_i² scaled by blurred darkness /
/// blurred rendered ink at the dot (clamped to [½, 2]), both blurred by approx_gaussian_blur over
/// one mean dot spacing √(W·H/N). After every step the radii are capped to
/// [r_hi / max_size_ratio, r_hi], r_hi the 99.5 % quantile of the fitted radii, so largest /
/// smallest ≤ max_size_ratio. dot_colors must be set (or empty); `grey` is the luma of the image.
void fit_dot_sizes(StippleResult& r, const Raster& grey, const DotFitOptions& o = {});

/// In-place blur of a w×h row-major raster by three box passes per axis (≈ Gaussian of σ pixels),
/// replicated borders, O(1) per pixel whatever σ; parallel.
/// `scratch` (optional) is reused for the intermediate passes.
void approx_gaussian_blur(std::vector<float>& img, int w, int h, double sigma,
                          std::vector<float>* scratch = nullptr);

/// The stippling as SVG: viewBox in pixels at the image's aspect, dots on white, one <circle> per
/// dot with its radius (and fill colour with --color), in image units. Inverted (r.inverted):
/// white dots on a black background rect, colours drawn as 1 − stored. `order` (a permutation of
/// the dots, e.g. a plotter path) sets the order of the circles; empty keeps the sampling order.
/// `page` sets the width and height attributes (a physical size, stipple_page.hpp); nullopt:
/// svg_page(width_px, height_px), one CSS pixel per image pixel. The viewBox and every other
/// number stay in image pixels whatever the page. InputError: an order of the wrong size, or a
/// page whose viewBox is not the image's size.
std::string stipple_svg(const StippleResult& r, const std::vector<std::uint32_t>& order = {},
                        const std::optional<SvgPage>& page = std::nullopt);

/// Anti-aliased render of the dots on white, at the image's resolution × scale: grey raster for
/// black dots, RGB with colours. Each dot is a coverage ramp one pixel wide, drawn at the radius
/// that makes its ink (averaged over sub-pixel positions) its area π r², sub-pixel dots included,
/// as in the SVG; overlaps are composited "over" in dot order. Inverted (r.inverted): 1 − the
/// render of the stored dots, i.e. exactly the SVG's white (1 − stored colour) dots over black.
Raster render_stipple(const StippleResult& r, double scale = 1.0);

/// The render's luma at the image's resolution (a colour render's luma, composited directly): what
/// the tone measures, the tone match and the density size fit look at. Never inverted: it is
/// compared with the tone-adjusted image.
Raster render_stipple_luma(const StippleResult& r);
/// The same into `out` (resized only if its size differs: no new allocation when repeated).
void render_stipple_luma(const StippleResult& r, Raster& out);

// ---- Measures (stipple_metrics.cpp) --------------------------------------------------------

struct StippleMeasureOptions {
  /// σ of the Gaussian both the render and the input are blurred with before the tone comparison,
  /// in pixels; 0: the mean dot spacing √(W·H/N).
  double tone_sigma_px = 0;
  /// Canny on the grey input (8-bit) after a Gaussian blur of this σ (pixels), hysteresis
  /// thresholds low/high on the L2 gradient magnitude (0..255 scale).
  double canny_blur_px = 1.5;
  double canny_low = 40, canny_high = 100;
  /// Edge distance: a dot is "on an edge" within this many pixels; 0: the mean dot spacing.
  double edge_distance_px = 0;
};

struct StippleMeasures {
  double tone_sigma_px = 0;
  double tone_psnr = 0;  ///< dB, 10·log10(1/MSE) of the blurred luma rasters
  double tone_ssim = 0;  ///< mean SSIM (Wang et al. 2004: 11×11 Gaussian window σ 1.5, K 0.01/0.03)
  double tone_mae = 0;  ///< mean |blurred render − blurred input|
  double mean_ink = 0;  ///< mean darkness of the render (input: mean_darkness)
  double edge_distance_px = 0;
  double edge_fraction = 0;       ///< dots within edge_distance_px of a Canny edge pixel
  double edge_area_fraction = 0;  ///< image area within that distance (what random dots would get)
  double edge_coverage = 0;       ///< edge pixels with a dot within edge_distance_px (the outline)
  std::size_t edge_pixels = 0;
  double overlap_fraction = 0;  ///< dots whose disk overlaps another dot's disk
};

/// Tone, edge and overlap measures of a stippling against its grey input (the luma of the image
/// that was stippled, at the same size: the tone-adjusted one, see adjust_tone).
StippleMeasures measure_stipple(const StippleResult& r, const Raster& grey,
                                const StippleMeasureOptions& o = {});
/// How closely the dots follow a set of lines.
struct LineFidelity {
  double fraction = 0;       ///< dots within `distance_px` of a line pixel
  double area_fraction = 0;  ///< image area within that distance (what random dots would get)
  double coverage = 0;       ///< line pixels with a dot within that distance
  std::size_t line_pixels = 0;
};
/// Line fidelity of r's dots against `lines` (1 channel, r's image size; a pixel > 0 is on a
/// line), by distance transforms; all 0 when there is no line pixel or no dot. measure_stipple's
/// edge measures are this against the Canny edges.
LineFidelity line_fidelity(const StippleResult& r, const Raster& lines, double distance_px);
/// The Canny edge map (1 on edges, 0 elsewhere) used by measure_stipple.
Raster canny_edges(const Raster& grey, const StippleMeasureOptions& o = {});
/// Both rasters blurred by a Gaussian of σ (pixels) and compared: PSNR, SSIM, MAE.
struct ToneComparison {
  double psnr = 0, ssim = 0, mae = 0;
};
ToneComparison compare_tone(const Raster& a, const Raster& b, double sigma_px);

// ---- Plotter ordering (stipple_plotter.cpp) ------------------------------------------------

struct PlotterOptions {
  int two_opt_passes = 30;           ///< passes of 2-opt over the points (stops early on no gain)
  int neighbours = 8;                ///< candidate neighbours per dot for 2-opt
  std::size_t max_reversal = 50000;  ///< longest segment a 2-opt move may reverse
};
struct PlotterPath {
  std::vector<std::uint32_t> order;     ///< the dots in pen order (an open path)
  double length_nearest_neighbour = 0;  ///< pixels, greedy nearest-neighbour tour
  double length = 0;                    ///< pixels, after 2-opt
  double seconds = 0;
};
/// A short open path through points (N×2 row-major, any units): greedy nearest neighbour from the
/// point nearest the origin (uniform grid, O(N) expected), then 2-opt moves among each point's
/// nearest neighbours. Deterministic.
PlotterPath plotter_path(const std::vector<double>& xy, const PlotterOptions& o = {});
/// The path through the dots of a stippling, in pixels.
PlotterPath plotter_path(const StippleResult& r, const PlotterOptions& o = {});

}  // namespace bbn
