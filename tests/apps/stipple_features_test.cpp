// Stippling: tone curve, metrics, dot sizes, colour, measures, SVG/CSV round trips and the plotter
// path (library level; the CLI side is in stipple_cli_test.cpp).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <regex>
#include <set>

#include "bbn/apps/stipple.hpp"
#include "bbn/core/error.hpp"
#include "bbn/core/rng.hpp"
#include "support/helpers.hpp"

namespace bbn {

namespace {
// Strong edges: a light background, a dark rectangle and a dark disk, and a soft ramp at the
// bottom.
Raster edge_image(int w, int h) {
  Raster g(w, h, 1);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      float v = 0.75f;
      if (x > w / 8 && x < w / 2 && y > h / 8 && y < h / 2) v = 0.15f;
      if (std::hypot(x - 0.7 * w, y - 0.6 * h) < 0.18 * h) v = 0.3f;
      if (y > 0.85 * h) v = float(x) / float(w - 1);
      g.at(x, y) = v;
    }
  return g;
}
Raster colour_image(int w, int h) {
  Raster c(w, h, 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const bool left = x < w / 2;
      c.at(x, y, 0) = left ? 0.8f : 0.1f;
      c.at(x, y, 1) = left ? 0.1f : 0.2f;
      c.at(x, y, 2) = left ? 0.1f : 0.7f + 0.2f * float(y) / float(h);
    }
  return c;
}

struct Circle {
  double cx, cy, r;
  std::string fill;
};
// A small parser of what stipple_svg writes (independent of its formatting code).
std::vector<Circle> parse_circles(const std::string& svg) {
  std::vector<Circle> out;
  static const std::regex re(
      R"re(<circle cx="([-0-9.eE+]+)" cy="([-0-9.eE+]+)" r="([-0-9.eE+]+)"(?: fill="(#[0-9a-f]{6})")?/>)re");
  for (auto it = std::sregex_iterator(svg.begin(), svg.end(), re); it != std::sregex_iterator();
       ++it)
    out.push_back({std::stod((*it)[1]), std::stod((*it)[2]), std::stod((*it)[3]), (*it)[4]});
  return out;
}
}  // namespace

TEST(StippleTone, CurveIsMonotoneWhiteEmptyBlackSaturates) {
  for (double gamma : {0.5, 1.0, 2.2}) {
    double prev = 2;
    for (int i = 0; i <= 1000; ++i) {
      const double t = tone_curve(i / 1000.0, gamma);
      EXPECT_LE(t, prev) << "gamma " << gamma << " grey " << i / 1000.0;
      EXPECT_GE(t, 0.0);
      prev = t;
    }
    EXPECT_EQ(tone_curve(1.0, gamma), 0.0);
    EXPECT_EQ(tone_curve(0.0, gamma), 1.0);
    EXPECT_EQ(tone_curve(1.5, gamma), 0.0);  // clamped
  }
  EXPECT_THROW(stipple_importance(edge_image(8, 8), 0.0), InputError);
}

TEST(StippleTone, WhiteStaysEmptyAndInkFollowsTheMeanTone) {
  Raster g(120, 80, 1, 1.f);
  for (int y = 0; y < 80; ++y)
    for (int x = 0; x < 60; ++x) g.at(x, y) = 0.4f;
  const StippleResult r = stipple(g, StippleOptions{.dots = 1500});
  ASSERT_EQ(r.size(), 1500u);
  for (std::size_t i = 0; i < r.size(); ++i) EXPECT_LT(r.x_px(i), 61.0);  // nothing on white
  const StippleMeasures m = measure_stipple(r, g);
  EXPECT_NEAR(m.mean_ink, r.mean_darkness, 0.02);  // the tone match
}

TEST(StippleMetrics, EveryMetricGivesNDotsAndTheExpectedSampler) {
  const Raster g = edge_image(160, 120);
  std::set<std::string> svgs;
  for (auto m : {StippleMetric::Bilateral, StippleMetric::Adaptive, StippleMetric::MeanConflict,
                 StippleMetric::MinConflict}) {
    StippleOptions o{.dots = 2000, .metric = m};
    const StippleResult r = stipple(g, o);
    EXPECT_EQ(r.size(), 2000u) << to_string(m);
    EXPECT_EQ(r.bilateral.spatial_only(), m != StippleMetric::Bilateral);
    EXPECT_EQ(parse_stipple_metric(to_string(m)), m);
    svgs.insert(stipple_svg(r));
  }
  // adaptive with the default (mean) rule is mean-conflict; the other three differ.
  EXPECT_EQ(svgs.size(), 3u);
  EXPECT_EQ(stipple_conflict(StippleOptions{.metric = StippleMetric::MinConflict}),
            ConflictRule::Min);
  EXPECT_THROW(parse_stipple_metric("max-conflict"), InputError);
  EXPECT_THROW(parse_dot_mode("huge"), InputError);
  EXPECT_THROW(parse_stipple_feature("lab"), InputError);
}

TEST(StippleMetrics, BilateralPutsMoreDotsOnEdgesThanAdaptive) {
  const Raster g = edge_image(200, 160);
  StippleOptions o{.dots = 4000};
  const StippleMeasures bil = measure_stipple(stipple(g, o), g);
  o.metric = StippleMetric::Adaptive;
  const StippleMeasures ada = measure_stipple(stipple(g, o), g);
  EXPECT_GT(bil.edge_fraction, ada.edge_fraction + 0.02);
  EXPECT_GT(bil.edge_pixels, 100u);
  EXPECT_GT(ada.tone_psnr, 15.0);
}

TEST(StippleDots, VariableDotsReproduceToneBetterThanUniformOnStrongEdges) {
  const Raster g = edge_image(200, 160);
  StippleOptions o{.dots = 4000, .dot_mode = DotMode::Uniform};
  const StippleMeasures uni = measure_stipple(stipple(g, o), g);
  o.dot_mode = DotMode::Variable;
  for (SizeRule rule : {SizeRule::Jacobian, SizeRule::Density, SizeRule::Fit}) {
    o.size_rule = rule;
    const StippleMeasures var = measure_stipple(stipple(g, o), g);
    EXPECT_GT(var.tone_psnr, uni.tone_psnr + 1.0) << to_string(rule);
    EXPECT_LT(var.tone_mae, uni.tone_mae) << to_string(rule);
    EXPECT_GT(var.tone_ssim, uni.tone_ssim) << to_string(rule);
  }
}

TEST(StippleDots, VariableDotsShrinkOnEdgesWithinTheCap) {
  const Raster g = edge_image(200, 160);
  StippleOptions o{.dots = 4000,
                   .dot_mode = DotMode::Variable,
                   .max_size_ratio = 3,
                   .size_rule = SizeRule::Jacobian};
  const StippleResult r = stipple(g, o);
  const auto [lo, hi] = std::minmax_element(r.dot_radii.begin(), r.dot_radii.end());
  EXPECT_LT(*lo, 0.8f * *hi);               // sizes vary
  EXPECT_LE(*hi / *lo, 3.0f * 1.0001f);     // the cap
  EXPECT_NEAR(*hi, r.dot_radius_px, 1e-4);  // flat regions get the largest dot
  // Smaller dots sit near edges: the mean radius of on-edge dots is below that of the others.
  const Raster edges = canny_edges(g);
  double on = 0, off = 0;
  int n_on = 0, n_off = 0;
  for (std::size_t i = 0; i < r.size(); ++i) {
    bool near = false;
    const int px = int(r.x_px(i)), py = int(r.y_px(i));
    for (int y = std::max(0, py - 2); y <= std::min(g.height - 1, py + 2); ++y)
      for (int x = std::max(0, px - 2); x <= std::min(g.width - 1, px + 2); ++x)
        near |= edges.at(x, y) > 0;
    (near ? on : off) += r.dot_radii[i], ++(near ? n_on : n_off);
  }
  ASSERT_GT(n_on, 0);
  EXPECT_LT(on / n_on, 0.9 * off / n_off);
  // σv = ∞ has d_p/d = 1 everywhere: variable is uniform.
  o.metric = StippleMetric::Adaptive;
  const StippleResult a = stipple(g, o);
  const auto [alo, ahi] = std::minmax_element(a.dot_radii.begin(), a.dot_radii.end());
  EXPECT_FLOAT_EQ(*alo, *ahi);
  EXPECT_THROW(stipple(g, StippleOptions{.dots = 100, .max_size_ratio = 0.5}), InputError);
}

TEST(StippleColor, RgbFeatureAndDotColours) {
  const Raster c = colour_image(120, 90);
  StippleOptions o{.dots = 1500, .feature = StippleFeature::Rgb, .color = true};
  const StippleResult r = stipple(c, o);
  EXPECT_EQ(r.sampling.samples.feature_dim, 3);
  ASSERT_EQ(r.dot_colors.size(), 3 * r.size());
  for (std::size_t i = 0; i < r.size(); ++i) {
    const bool left = r.x_px(i)<59.0, right = r.x_px(i)> 61.0;
    if (left) {
      EXPECT_FLOAT_EQ(r.dot_colors[3 * i], 0.8f);
    }
    if (right) {
      EXPECT_FLOAT_EQ(r.dot_colors[3 * i], 0.1f);
    }
  }
  const Raster png = render_stipple(r);
  EXPECT_EQ(png.channels, 3);
  const auto circles = parse_circles(stipple_svg(r));
  ASSERT_EQ(circles.size(), r.size());
  EXPECT_EQ(circles[0].fill.size(), 7u);
  // Grey features need no RGB; rgb features need an RGB image.
  EXPECT_THROW(stipple(luma(c), o), InputError);
}

TEST(StippleOutput, SvgRoundTripsPositionsRadiiAndOrder) {
  const Raster g = edge_image(90, 60);
  const StippleResult r = stipple(g, StippleOptions{.dots = 700, .dot_mode = DotMode::Variable});
  const std::string svg = stipple_svg(r);
  EXPECT_NE(svg.find("viewBox=\"0 0 90 60\""), std::string::npos);
  const auto circles = parse_circles(svg);
  ASSERT_EQ(circles.size(), r.size());
  for (std::size_t i = 0; i < r.size(); ++i) {
    EXPECT_NEAR(circles[i].cx, r.x_px(i), 6e-4);
    EXPECT_NEAR(circles[i].cy, r.y_px(i), 6e-4);
    EXPECT_NEAR(circles[i].r, r.dot_radii[i], 6e-4);
    EXPECT_TRUE(circles[i].fill.empty());
    EXPECT_GE(circles[i].cx, 0.0);
    EXPECT_LE(circles[i].cx, 90.0);
  }
  std::vector<std::uint32_t> order(r.size());
  std::iota(order.rbegin(), order.rend(), 0u);
  const auto reversed = parse_circles(stipple_svg(r, order));
  EXPECT_NEAR(reversed.front().cx, r.x_px(r.size() - 1), 6e-4);
  EXPECT_THROW(stipple_svg(r, {0, 1}), InputError);
}

TEST(StippleOutput, DeterministicPerSeed) {
  const Raster g = edge_image(100, 80);
  StippleOptions o{.dots = 900, .dot_mode = DotMode::Variable, .color = true};
  const std::string a = stipple_svg(stipple(g, o));
  EXPECT_EQ(stipple_svg(stipple(g, o)), a);
  o.seed = 2;
  EXPECT_NE(stipple_svg(stipple(g, o)), a);
}

TEST(StippleMeasure, ToneComparisonAndOverlap) {
  const Raster g = edge_image(64, 48);
  const ToneComparison same = compare_tone(g, g, 2.0);
  EXPECT_NEAR(same.ssim, 1.0, 1e-6);
  EXPECT_EQ(same.mae, 0.0);
  EXPECT_GE(same.psnr, 90.0);
  Raster h = g;
  for (float& v : h.data) v = std::min(1.f, v + 0.1f);
  const ToneComparison off = compare_tone(g, h, 2.0);
  EXPECT_NEAR(off.mae, 0.1, 0.02);
  EXPECT_NEAR(off.psnr, 20.0, 1.5);
  EXPECT_LT(off.ssim, 1.0);
  EXPECT_THROW(compare_tone(g, edge_image(10, 10), 1.0), InputError);
  // Two dots that touch, one that is alone.
  StippleResult r;
  r.width_px = 64, r.height_px = 48;
  r.domain = PlanarDomain::from_raster(g);
  const double h_px = r.domain.pixel_size();
  r.sampling.samples = SampleSet(2, 0);
  for (double x : {10.0, 13.0, 40.0})
    r.sampling.samples.positions.insert(r.sampling.samples.positions.end(), {x * h_px, 20 * h_px});
  r.dot_radii = {2.f, 2.f, 2.f};
  EXPECT_NEAR(measure_stipple(r, g).overlap_fraction, 2.0 / 3.0, 1e-9);
  // Canny finds the rectangle's border.
  const Raster e = canny_edges(g);
  EXPECT_GT(std::accumulate(e.data.begin(), e.data.end(), 0.0), 50.0);
}

TEST(StipplePlotter, PathIsAShortPermutation) {
  Rng rng(7);
  const std::size_t n = 5000;
  std::vector<double> xy(2 * n);
  for (double& v : xy) v = rng.uniform() * 100.0;
  const PlotterPath p = plotter_path(xy);
  ASSERT_EQ(p.order.size(), n);
  std::vector<std::uint32_t> sorted = p.order;
  std::sort(sorted.begin(), sorted.end());
  for (std::size_t i = 0; i < n; ++i) ASSERT_EQ(sorted[i], i);
  double L = 0;
  for (std::size_t i = 1; i < n; ++i)
    L += std::hypot(xy[2 * p.order[i]] - xy[2 * p.order[i - 1]],
                    xy[2 * p.order[i] + 1] - xy[2 * p.order[i - 1] + 1]);
  EXPECT_NEAR(L, p.length, 1e-6 * L);
  EXPECT_LE(p.length, p.length_nearest_neighbour);
  // Random uniform points: the optimal tour is ≈ 0.7124 √(N·A) (Beardwood–Halton–Hammersley);
  // greedy NN is ~25 % above it, NN + 2-opt a few percent.
  const double bhh = 0.7124 * std::sqrt(double(n) * 100.0 * 100.0);
  EXPECT_LT(p.length, 0.92 * p.length_nearest_neighbour);
  EXPECT_LT(p.length, 1.12 * bhh);
  EXPECT_EQ(plotter_path(std::vector<double>{}).order.size(), 0u);
  EXPECT_EQ(plotter_path(std::vector<double>{1, 1}).order.size(), 1u);
  EXPECT_EQ(plotter_path(std::vector<double>{1, 1, 2, 2, 1, 1}).order.size(), 3u);  // duplicates
  EXPECT_EQ(plotter_path(xy).order, p.order);                                       // deterministic
}

}  // namespace bbn
