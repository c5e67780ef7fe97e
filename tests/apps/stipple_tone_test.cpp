// Tone controls (stipple_tone): adjust_tone against closed forms, the fixed order, the identity,
// the bad values; and stipple() on the adjusted image (inverted renders, gamma moves the ink).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "bbn/apps/stipple.hpp"
#include "bbn/apps/stipple_tone.hpp"
#include "bbn/core/error.hpp"
#include "support/helpers.hpp"

namespace bbn {

namespace {
// A grey raster whose pixel i holds f(i).
template <class F>
Raster grey_of(int w, int h, F f) {
  Raster r(w, h, 1);
  for (std::size_t i = 0; i < r.pixels(); ++i) r.data[i] = float(f(i));
  return r;
}
double mean(const Raster& r) {
  double s = 0;
  for (float v : r.data) s += v;
  return s / double(r.data.size());
}
}  // namespace

TEST(StippleToneAdjust, LevelsMapBlackAndWhiteLinearlyWithClamping) {
  const Raster img = grey_of(101, 1, [](std::size_t i) { return i / 100.0; });
  ToneAdjust t;
  t.levels = ToneLevels{0.2, 0.7};
  const ToneAdjustment a = adjust_tone(img, t);
  ASSERT_TRUE(a.levels);
  EXPECT_DOUBLE_EQ(a.levels->black, 0.2);
  EXPECT_DOUBLE_EQ(a.levels->white, 0.7);
  for (std::size_t i = 0; i <= 100; ++i) {
    const double v = i / 100.0;
    const double want = v <= 0.2 ? 0.0 : v >= 0.7 ? 1.0 : (v - 0.2) / 0.5;
    EXPECT_NEAR(a.image.data[i], want, 1e-6) << v;
  }
  // RGB: the same mapping in every channel.
  Raster rgb(2, 1, 3);
  const float vals[6] = {0.1f, 0.45f, 0.3f, 0.9f, 0.7f, 0.5f};
  std::copy(vals, vals + 6, rgb.data.begin());
  const Raster out = adjust_tone(rgb, t).image;
  ASSERT_EQ(out.channels, 3);
  for (int k = 0; k < 6; ++k)
    EXPECT_NEAR(out.data[k], std::clamp((vals[k] - 0.2) / 0.5, 0.0, 1.0), 1e-6) << k;
}

TEST(StippleToneAdjust, AutoLevelsHitTheStatedPercentilesOfARamp) {
  // 10,000 pixels, values k/9999 in a shuffled order (the percentiles must not depend on it).
  const std::size_t n = 10000;
  const Raster img =
      grey_of(100, 100, [&](std::size_t i) { return double((i * 7919) % n) / double(n - 1); });
  for (double p : {1.0, 5.0, 20.0}) {
    ToneAdjust t;
    t.auto_levels_percent = p;
    const ToneAdjustment a = adjust_tone(img, t);
    ASSERT_TRUE(a.levels) << p;
    EXPECT_NEAR(a.levels->black, p / 100, 2e-4) << p;
    EXPECT_NEAR(a.levels->white, 1 - p / 100, 2e-4) << p;
    // About p % of the pixels end black and p % white; the rest are spread linearly.
    const auto black = std::count(a.image.data.begin(), a.image.data.end(), 0.f);
    const auto white = std::count(a.image.data.begin(), a.image.data.end(), 1.f);
    EXPECT_NEAR(double(black) / n, p / 100, 2e-4) << p;
    EXPECT_NEAR(double(white) / n, p / 100, 2e-4) << p;
    EXPECT_NEAR(mean(a.image), 0.5, 1e-3) << p;
  }
  // A constant image has no spread to stretch: no levels are applied.
  ToneAdjust t;
  t.auto_levels_percent = 1;
  const Raster flat = grey_of(10, 10, [](std::size_t) { return 0.4; });
  const ToneAdjustment a = adjust_tone(flat, t);
  EXPECT_FALSE(a.levels);
  EXPECT_EQ(a.image.data, flat.data);
}

TEST(StippleToneAdjust, InvertGammaAndCutoffFollowTheirClosedForms) {
  const Raster img = grey_of(101, 1, [](std::size_t i) { return i / 100.0; });
  ToneAdjust inv;
  inv.invert = true;
  const Raster a = adjust_tone(img, inv).image;
  for (std::size_t i = 0; i <= 100; ++i) EXPECT_NEAR(a.data[i], 1 - i / 100.0, 1e-6);
  // Gamma on the darkness: a constant image of value v has mean darkness (1 − v)^γ.
  for (double g : {0.5, 2.0, 3.0}) {
    ToneAdjust t;
    t.gamma = g;
    const Raster c = adjust_tone(grey_of(8, 8, [](std::size_t) { return 0.3; }), t).image;
    EXPECT_NEAR(1 - mean(c), std::pow(0.7, g), 1e-6) << g;
  }
  ToneAdjust lighter, darker;
  lighter.gamma = 2, darker.gamma = 0.5;
  EXPECT_GT(mean(adjust_tone(img, lighter).image), mean(img));
  EXPECT_LT(mean(adjust_tone(img, darker).image), mean(img));
  // White cutoff: luma ≥ T becomes paper in every channel; darker pixels are unchanged.
  Raster rgb(3, 1, 3);
  // Pixel 0: luma 0.2126·1 + 0.7152·0.9 + 0.0722·0.2 = 0.8707; pixel 1 all 0.95; pixel 2 all 0.5.
  const float vals[9] = {1.f, 0.95f, 0.5f, 0.9f, 0.95f, 0.5f, 0.2f, 0.95f, 0.5f};
  std::copy(vals, vals + 9, rgb.data.begin());
  for (double cut : {0.85, 0.9}) {
    ToneAdjust t;
    t.white_cutoff = cut;
    const Raster out = adjust_tone(rgb, t).image;
    const double l0 = 0.2126 * 1 + 0.7152 * 0.9 + 0.0722 * 0.2;
    for (int c = 0; c < 3; ++c) {
      EXPECT_FLOAT_EQ(out.at(0, 0, c), l0 >= cut ? 1.f : vals[3 * c]) << cut;
      EXPECT_FLOAT_EQ(out.at(1, 0, c), 1.f) << cut;
      EXPECT_FLOAT_EQ(out.at(2, 0, c), 0.5f) << cut;
    }
  }
}

TEST(StippleToneAdjust, TheOrderIsLevelsInvertGammaCutoff) {
  // v = 0.35 → levels 0.2:0.8 → 0.25 → invert → 0.75 → gamma 2 on the darkness → 1 − 0.25² =
  // 0.9375 → cutoff 0.95 keeps it, cutoff 0.9 makes it paper.
  const Raster img = grey_of(1, 1, [](std::size_t) { return 0.35; });
  ToneAdjust t;
  t.levels = ToneLevels{0.2, 0.8};
  t.invert = true;
  t.gamma = 2;
  t.white_cutoff = 0.95;
  EXPECT_NEAR(adjust_tone(img, t).image.data[0], 0.9375, 1e-6);
  t.white_cutoff = 0.9;
  EXPECT_EQ(adjust_tone(img, t).image.data[0], 1.f);
}

TEST(StippleToneAdjust, IdentityKeepsTheImageBitForBit) {
  const Raster img = grey_of(37, 5, [](std::size_t i) { return std::fmod(i * 0.0137, 1.0); });
  const ToneAdjust t;
  EXPECT_TRUE(t.identity());
  EXPECT_EQ(adjust_tone(img, t).image.data, img.data);
  Raster storage;
  EXPECT_EQ(&toned_image(img, t, storage), &img);
  EXPECT_TRUE(storage.empty());
}

TEST(StippleToneAdjust, BadValuesNameTheirOption) {
  auto msg = [](auto set) {
    return test::error_of([&] {
      ToneAdjust t;
      set(t);
      validate(t);
    });
  };
  EXPECT_NE(msg([](ToneAdjust& t) {
              t.levels = ToneLevels{0.8, 0.2};
            }).find("--levels"),
            std::string::npos);
  EXPECT_NE(msg([](ToneAdjust& t) {
              t.levels = ToneLevels{-0.1, 0.5};
            }).find("--levels"),
            std::string::npos);
  EXPECT_NE(msg([](ToneAdjust& t) { t.auto_levels_percent = 50; }).find("--auto-levels"),
            std::string::npos);
  EXPECT_NE(msg([](ToneAdjust& t) {
              t.levels = ToneLevels{0.1, 0.9};
              t.auto_levels_percent = 1;
            }).find("--auto-levels"),
            std::string::npos);
  EXPECT_NE(msg([](ToneAdjust& t) { t.gamma = -1; }).find("--gamma"), std::string::npos);
  EXPECT_NE(msg([](ToneAdjust& t) { t.gamma = NAN; }).find("--gamma"), std::string::npos);
  EXPECT_NE(msg([](ToneAdjust& t) { t.white_cutoff = 0; }).find("--white-cutoff"),
            std::string::npos);
  for (const char* s : {"x", "0.5", "0.2:", ":0.8", "0.2:0.8x", "0.8:0.2", "0:1.5"})
    EXPECT_NE(test::error_of([&] { parse_tone_levels(s); }).find("--levels"), std::string::npos)
        << s;
  const ToneLevels l = parse_tone_levels("0.05:0.8");
  EXPECT_DOUBLE_EQ(l.black, 0.05);
  EXPECT_DOUBLE_EQ(l.white, 0.8);
}

TEST(StippleToneAdjust, InvertedStipplingRendersAsOneMinusTheInternalRender) {
  // A dark left half, a light right half: inverted, the dots gather on the right.
  const Raster img = grey_of(96, 64, [](std::size_t i) { return i % 96 < 48 ? 0.15 : 0.85; });
  StippleOptions o;
  o.dots = 800;
  o.seed = 5;
  o.tone.invert = true;
  const StippleResult r = stipple(img, o);
  ASSERT_TRUE(r.inverted);
  std::size_t right = 0;
  for (std::size_t i = 0; i < r.size(); ++i) right += r.x_px(i) >= 48;
  EXPECT_GT(double(right) / double(r.size()), 0.7);
  EXPECT_NEAR(r.mean_darkness, 0.5, 1e-6);  // the inverted image's mean darkness
  // The drawn render (white dots on black) is 1 − the internal one (black dots on white).
  const Raster drawn = render_stipple(r), internal = render_stipple_luma(r);
  ASSERT_EQ(drawn.data.size(), internal.data.size());
  double max_diff = 0;
  for (std::size_t i = 0; i < drawn.data.size(); ++i)
    max_diff = std::max(max_diff, std::abs(double(drawn.data[i]) - (1 - internal.data[i])));
  EXPECT_LT(max_diff, 1e-5);
  // The internal render follows the inverted image: darker on the right.
  double left_ink = 0, right_ink = 0;
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 96; ++x) (x < 48 ? left_ink : right_ink) += 1 - internal.at(x, y);
  EXPECT_GT(right_ink, 2 * left_ink);
  const std::string svg = stipple_svg(r);
  EXPECT_NE(svg.find("fill=\"black\"/>"), std::string::npos);
  EXPECT_NE(svg.find("<g id=\"dots\" fill=\"white\">"), std::string::npos);
}

TEST(StippleToneAdjust, InvertedColourDotsCarryTheOriginalColours) {
  Raster img(40, 30, 3);
  for (std::size_t i = 0; i < img.pixels(); ++i)  // a saturated orange on a darker blue
    img.plane(0)[i] = i % 40 < 20 ? 0.9f : 0.1f, img.plane(1)[i] = i % 40 < 20 ? 0.6f : 0.2f,
    img.plane(2)[i] = i % 40 < 20 ? 0.1f : 0.5f;
  StippleOptions o;
  o.dots = 300;
  o.color = true;
  o.tone.invert = true;
  const StippleResult r = stipple(img, o);
  ASSERT_EQ(r.dot_colors.size(), 3 * r.size());
  // Stored: the adjusted (inverted) colour; drawn (the SVG's fills, in dot order): the original.
  const std::string svg = stipple_svg(r);
  std::size_t at = 0, k = 0;
  for (std::size_t i = 0; i < r.size(); ++i) {
    const auto p = r.sampling.samples.position(i);
    const int px = r.domain.pixel_x(p[0]), py = r.domain.pixel_y(p[1]);
    at = svg.find("fill=\"#", at + 1);
    ASSERT_NE(at, std::string::npos);
    for (int c = 0; c < 3; ++c) {
      EXPECT_NEAR(r.dot_colors[3 * i + c], 1 - img.at(px, py, c), 1e-6);
      const int byte = std::stoi(svg.substr(at + 7 + 2 * c, 2), nullptr, 16);
      EXPECT_NEAR(byte / 255.0, img.at(px, py, c), 0.6 / 255) << i << " " << c;
    }
    ++k;
  }
  EXPECT_EQ(k, r.size());
}

TEST(StippleToneAdjust, GammaMovesTheInk) {
  const Raster img = grey_of(96, 64, [](std::size_t i) { return (i % 96) / 95.0; });
  double prev = 2;
  for (double g : {0.5, 1.0, 2.0}) {
    StippleOptions o;
    o.dots = 1500;
    o.tone.gamma = g;
    const StippleResult r = stipple(img, o);
    // Closed form of the ramp's mean darkness after gamma: ∫₀¹ (1 − v)^γ dv = 1/(γ + 1),
    // sampled at 96 columns.
    double want = 0;
    for (int x = 0; x < 96; ++x) want += std::pow(1 - float(x / 95.0), g) / 96;
    EXPECT_NEAR(r.mean_darkness, want, 1e-4) << g;
    const Raster l = render_stipple_luma(r);
    const double ink = 1 - mean(l);
    EXPECT_NEAR(ink, want, 0.02 * want) << g;
    EXPECT_LT(ink, prev) << g;
    prev = ink;
  }
}

}  // namespace bbn
