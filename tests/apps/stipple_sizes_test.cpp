// Dot size rules (jacobian, density, fit), the territories they use, the parallel render and the
// box-blur Gaussian; and issue 5's tone target on a bundled photo.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <numeric>

#include "bbn/apps/stipple.hpp"
#include "bbn/core/error.hpp"
#include "bbn/core/rng.hpp"
#include "bbn/io/image.hpp"
#include "support/helpers.hpp"

namespace bbn {

namespace {
Raster steps(int w, int h) {  // dark and light blocks with sharp edges, a soft ramp
  Raster g(w, h, 1);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      float v = x < w / 3 ? 0.2f : 0.8f;
      if (y > h / 2 && x > w / 2) v = 0.1f;
      if (y > 0.8 * h) v = float(x) / float(w - 1);
      g.at(x, y) = v;
    }
  return g;
}
}  // namespace

TEST(StippleSizes, RuleNamesRoundTrip) {
  for (SizeRule r : {SizeRule::Jacobian, SizeRule::Density, SizeRule::Fit})
    EXPECT_EQ(parse_size_rule(to_string(r)), r);
  EXPECT_THROW(parse_size_rule("voronoi"), InputError);
  EXPECT_EQ(StippleOptions{}.size_rule, SizeRule::Density);
}

TEST(StippleSizes, TerritoriesAreTheNearestDot) {
  Raster g(70, 50, 1, 0.5f);
  for (int x = 0; x < 70; ++x) g.at(x, 0) = 1.f;  // a white row: still labelled (dots are near)
  StippleResult r;
  r.width_px = 70, r.height_px = 50;
  r.domain = PlanarDomain::from_raster(g);
  const double h = r.domain.pixel_size();
  Rng rng(3);
  r.sampling.samples = SampleSet(2, 0);
  for (int i = 0; i < 300; ++i)
    r.sampling.samples.positions.insert(r.sampling.samples.positions.end(),
                                        {rng.uniform() * 70 * h, rng.uniform() * 50 * h});
  Raster dark(70, 50, 1);
  for (std::size_t p = 0; p < g.pixels(); ++p) dark.data[p] = 1.f - g.data[p];
  const Raster* const cases[] = {nullptr, &dark};
  for (const Raster* d : cases) {
    const std::vector<std::int32_t> label = dot_territories(r, d);
    ASSERT_EQ(label.size(), g.pixels());
    for (int y = 0; y < 50; ++y)
      for (int x = 0; x < 70; ++x) {
        double best = std::numeric_limits<double>::infinity();
        for (std::size_t i = 0; i < r.size(); ++i)
          best = std::min(best, std::hypot(r.x_px(i) - x - 0.5, r.y_px(i) - y - 0.5));
        const std::int32_t l = label[std::size_t(y) * 70 + x];
        ASSERT_GE(l, 0) << x << "," << y;
        EXPECT_NEAR(std::hypot(r.x_px(l) - x - 0.5, r.y_px(l) - y - 0.5), best, 1e-4);
      }
  }
  // Pure white pixels far from every dot belong to nobody.
  StippleResult one = r;
  one.sampling.samples.positions.clear();
  for (int i = 0; i < 100; ++i)
    one.sampling.samples.positions.insert(one.sampling.samples.positions.end(),
                                          {(i % 10 + 0.5) * h, (i / 10 + 0.5) * h});
  Raster white(70, 50, 1, 0.f);
  const std::vector<std::int32_t> l1 = dot_territories(one, &white);
  EXPECT_EQ(l1[0], 0);
  EXPECT_EQ(l1[std::size_t(49) * 70 + 69], -1);
  EXPECT_EQ(dot_territories(one)[std::size_t(49) * 70 + 69], 99);  // the nearest of them
}

TEST(StippleSizes, ParallelRenderIsTheSerialComposite) {
  const Raster g = steps(130, 97);
  StippleOptions o{.dots = 3000, .dot_mode = DotMode::Variable, .color = true};
  const StippleResult r = stipple(luma(g), o);
  const Raster a = render_stipple_luma(r), b = luma(render_stipple(r));
  ASSERT_EQ(a.pixels(), b.pixels());
  for (std::size_t p = 0; p < a.pixels(); ++p) ASSERT_NEAR(a.data[p], b.data[p], 1e-5);
  EXPECT_EQ(render_stipple(r).data, render_stipple(r).data);  // deterministic
}

// The render's coverage ramp is drawn so that a dot's ink (summed over the pixels, averaged over
// sub-pixel positions) is its area π r², sub-pixel dots included: what the SVG holds, and what
// the size rules and the tone match assume.
TEST(StippleSizes, RenderedDotInkIsItsArea) {
  Raster g(16, 16, 1, 0.5f);
  StippleResult r;
  r.width_px = 16, r.height_px = 16;
  r.domain = PlanarDomain::from_raster(g);
  const double h = r.domain.pixel_size();
  for (double rad : {0.15, 0.3, 0.5, 0.58, 0.8, 1.5, 4.0}) {
    double ink = 0;
    const int k = 16;  // k × k sub-pixel offsets of the centre
    for (int j = 0; j < k * k; ++j) {
      r.sampling.samples = SampleSet(2, 0);
      r.sampling.samples.positions = {(8 + (j % k + 0.5) / k) * h, (8 + (j / k + 0.5) / k) * h};
      r.dot_radii = {float(rad)};
      const Raster img = render_stipple_luma(r);
      for (float v : img.data) ink += 1.0 - v;
    }
    ink /= k * k;
    EXPECT_NEAR(ink, std::numbers::pi * rad * rad, 0.01 + 0.005 * rad * rad) << rad;
  }
}

TEST(StippleSizes, BoxBlurApproximatesAGaussian) {
  const int w = 101, h = 81;
  std::vector<float> img(std::size_t(w) * h, 0.f);
  img[std::size_t(40) * w + 50] = 1.f;
  approx_gaussian_blur(img, w, h, 4.0);
  double sum = 0, vx = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      sum += img[std::size_t(y) * w + x];
      vx += img[std::size_t(y) * w + x] * (x - 50) * (x - 50);
    }
  EXPECT_NEAR(sum, 1.0, 1e-4);
  EXPECT_NEAR(std::sqrt(vx / sum), 4.0, 0.25);  // box widths are odd integers: σ within ~0.2
  for (double sigma : {1.0, 2.5, 4.0, 7.3, 12.0}) {
    std::vector<float> d(std::size_t(w) * h, 0.f);
    d[std::size_t(40) * w + 50] = 1.f;
    approx_gaussian_blur(d, w, h, sigma);
    double s2 = 0, m2 = 0;  // the vertical spread
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        s2 += d[std::size_t(y) * w + x];
        m2 += d[std::size_t(y) * w + x] * (y - 40) * (y - 40);
      }
    EXPECT_NEAR(std::sqrt(m2 / s2), sigma, 0.25 + 0.02 * sigma) << sigma;
  }
  std::vector<float> flat(std::size_t(w) * h, 0.3f);
  approx_gaussian_blur(flat, w, h, 7.0);
  for (float v : flat) ASSERT_NEAR(v, 0.3f, 1e-5f);
}

TEST(StippleSizes, DensityAndFitKeepTheCapAndImproveTone) {
  const Raster g = steps(200, 150);
  StippleOptions o{.dots = 4000, .dot_mode = DotMode::Variable, .max_size_ratio = 3};
  double psnr[3] = {};
  for (SizeRule rule : {SizeRule::Jacobian, SizeRule::Density, SizeRule::Fit}) {
    o.size_rule = rule;
    const StippleResult r = stipple(g, o);
    EXPECT_EQ(r.size_rule, rule);
    const auto [lo, hi] = std::minmax_element(r.dot_radii.begin(), r.dot_radii.end());
    EXPECT_GT(*lo, 0.f);
    EXPECT_LE(*hi / *lo, 3.0f * 1.0001f) << to_string(rule);
    const StippleMeasures m = measure_stipple(r, g);
    EXPECT_NEAR(m.mean_ink, r.mean_darkness, 0.02) << to_string(rule);
    psnr[int(rule)] = m.tone_psnr;
  }
  EXPECT_GT(psnr[int(SizeRule::Density)], psnr[int(SizeRule::Jacobian)] + 1.0);
  EXPECT_GT(psnr[int(SizeRule::Fit)], psnr[int(SizeRule::Density)] + 1.0);
  // Deterministic, and the same rule sizes adaptive dots (not uniform for σv = ∞).
  o.size_rule = SizeRule::Density;
  EXPECT_EQ(stipple_svg(stipple(g, o)), stipple_svg(stipple(g, o)));
  o.metric = StippleMetric::Adaptive;
  const StippleResult a = stipple(g, o);
  const auto [alo, ahi] = std::minmax_element(a.dot_radii.begin(), a.dot_radii.end());
  EXPECT_LT(*alo, 0.9f * *ahi);
}

// Issue 5: on a real photograph, bilateral (σv = 9) puts clearly more dots on edges than adaptive
// at the same N, with tone PSNR no worse than 1 dB below it; both with the default variable dots
// (the density rule, the same for both). docs/EXPERIMENTS.md has the table (camera, coins,
// coffee at 20k and 50k).
TEST(StippleSizes, BilateralToneWithinOneDbOfAdaptiveOnAPhoto) {
  const Raster g = io::load_image(test::source_path("data/coins.png"), io::ImageChannels::Grey);
  StippleOptions o{.dots = 20000, .dot_mode = DotMode::Variable};
  const StippleMeasures bil = measure_stipple(stipple(g, o), g);
  o.metric = StippleMetric::Adaptive;
  const StippleMeasures ada = measure_stipple(stipple(g, o), g);
  EXPECT_GE(bil.tone_psnr, ada.tone_psnr - 1.0);
  EXPECT_GT(bil.edge_fraction, 1.8 * ada.edge_fraction);
  // And far better than the paper's Jacobian rule gave (22.9 dB here).
  EXPECT_GT(bil.tone_psnr, 26.0);
}

// The same in colour (RGB feature, dots in the image's colour): coffee at 20k dots, where the
// tone match used to stop 6 % short of the mean darkness (overlapping colour dots saturate) and
// bilateral was 1.4 dB below adaptive. Both now reach the mean darkness and ~35 dB.
TEST(StippleSizes, BilateralToneWithinOneDbOfAdaptiveInColour) {
  const Raster rgb = io::load_image(test::source_path("data/coffee.png"), io::ImageChannels::Rgb);
  const Raster g = luma(rgb);
  StippleOptions o{
      .dots = 20000, .feature = StippleFeature::Rgb, .dot_mode = DotMode::Variable, .color = true};
  const StippleResult rb = stipple(rgb, o);
  o.metric = StippleMetric::Adaptive;
  const StippleResult ra = stipple(rgb, o);
  const StippleMeasures bil = measure_stipple(rb, g), ada = measure_stipple(ra, g);
  EXPECT_NEAR(bil.mean_ink, rb.mean_darkness, 0.005 * rb.mean_darkness);
  EXPECT_NEAR(ada.mean_ink, ra.mean_darkness, 0.005 * ra.mean_darkness);
  EXPECT_GE(bil.tone_psnr, ada.tone_psnr - 1.0);
  EXPECT_GT(bil.edge_fraction, 1.8 * ada.edge_fraction);
  EXPECT_GT(bil.tone_psnr, 32.0);  // 27.1 dB with the old tone match
}

}  // namespace bbn
