#include "bbn/apps/stipple.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "bbn/core/error.hpp"
#include "bbn/io/image.hpp"
#include "support/helpers.hpp"

namespace bbn {

namespace {
Raster gradient_with_disk(int w, int h) {
  Raster g(w, h, 1);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const bool disk = std::hypot(x - w / 2.0, y - h / 2.0) < h / 4.0;
      g.at(x, y) = disk ? 0.2f : float(x) / float(w - 1);
    }
  return g;
}
}  // namespace

TEST(Stipple, DensityFollowsDarknessAndToneIsReproduced) {
  const Raster g = gradient_with_disk(160, 120);
  StippleOptions o;
  o.dots = 4000;
  const StippleResult r = stipple(g, o);
  ASSERT_EQ(r.sampling.samples.size(), 4000u);
  // Left (dark) third holds more dots than the right (light) third.
  std::size_t left = 0, right = 0;
  for (std::size_t i = 0; i < r.sampling.samples.size(); ++i) {
    const double x = r.sampling.samples.positions[2 * i] / r.domain.width();
    left += x<1.0 / 3, right += x> 2.0 / 3;
  }
  EXPECT_GT(left, 2 * right);
  // The render's mean ink is close to the image's mean darkness.
  const Raster png = render_stipple(r);
  double ink = 0;
  for (float v : png.data) ink += 1 - v;
  ink /= double(png.pixels());
  EXPECT_NEAR(ink, r.mean_darkness, 0.08);
}

TEST(Stipple, RhoTargetSetsTheRadiusAndTheLowerDefaultSavesDarts) {
  const Raster g =
      io::load_image(std::string(BBN_SOURCE_DIR) + "/data/coins.png", io::ImageChannels::Grey);
  StippleOptions o;
  o.dots = 6000;
  ASSERT_DOUBLE_EQ(o.rho_target, 0.72);
  const StippleResult low = stipple(g, o);
  o.rho_target = 0.75;
  const StippleResult high = stipple(g, o);
  ASSERT_EQ(low.size(), 6000u);
  ASSERT_EQ(high.size(), 6000u);
  ASSERT_EQ(low.sampling.restarts, 0);
  ASSERT_EQ(high.sampling.restarts, 0);
  // r = ρ_target · d_max over the same weighted area: the radii are in the ratio of the targets.
  EXPECT_NEAR(low.sampling.radius / high.sampling.radius, 0.72 / 0.75, 1e-12);
  // Close to saturation each dot costs many more darts (measured 23 → 10 darts a dot at 50k).
  EXPECT_LT(double(low.sampling.attempts), 0.8 * double(high.sampling.attempts));
}

TEST(Stipple, SvgHasOneCircleEachAtTheImageAspect) {
  const Raster g = gradient_with_disk(90, 60);
  StippleOptions o;
  o.dots = 800;
  const StippleResult r = stipple(g, o);
  const std::string svg = stipple_svg(r);
  EXPECT_NE(svg.find("viewBox=\"0 0 90 60\""), std::string::npos);
  std::size_t n = 0;
  for (std::size_t p = svg.find("<circle"); p != std::string::npos; p = svg.find("<circle", p + 1))
    ++n;
  EXPECT_EQ(n, 800u);
  EXPECT_EQ(stipple_svg(stipple(g, o)), svg);  // deterministic per seed
}

TEST(Stipple, RejectsWhiteImagesAndBadScale) {
  Raster white(20, 20, 1, 1.f);
  EXPECT_THROW(stipple(white, {}), InputError);
  const StippleResult r = stipple(gradient_with_disk(40, 30), StippleOptions{.dots = 100});
  EXPECT_THROW(render_stipple(r, 0.0), InputError);
}

}  // namespace bbn
