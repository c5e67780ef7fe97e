// Physical pages for stipplings (stipple_page.hpp): lengths with units, the SVG page of an image,
// the radius bounds inside the tone match, and uniform pen dots whose count carries the tone
// (stipple_pen.hpp). Ink is checked against an independent oracle: the union of the dots' disks,
// supersampled.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <regex>

#include "bbn/apps/stipple.hpp"
#include "bbn/apps/stipple_page.hpp"
#include "bbn/apps/stipple_pen.hpp"
#include "bbn/core/error.hpp"
#include "support/helpers.hpp"

namespace bbn {

namespace {
Raster ramp_image(int w, int h) {  // light to dark left to right, a dark block: mean ≈ 0.5
  Raster g(w, h, 1);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      g.at(x, y) = (y > h / 2 && x < w / 3) ? 0.15f : 1.f - 0.9f * float(x) / float(w - 1);
  return g;
}
double mean_darkness(const Raster& g) {
  double s = 0;
  for (float v : g.data) s += 1.0 - v;
  return s / double(g.pixels());
}
// Fraction of the image covered by the union of the dots' disks, k×k samples per pixel: what
// black dots draw, overlaps counted once, without the renderer.
double union_ink(const StippleResult& r, int k = 6) {
  const int w = r.width_px * k, h = r.height_px * k;
  std::vector<char> hit(std::size_t(w) * h, 0);
  for (std::size_t i = 0; i < r.size(); ++i) {
    const double cx = r.x_px(i) * k, cy = r.y_px(i) * k, rad = r.dot_radii[i] * k;
    for (int y = std::max(0, int(cy - rad) - 1); y <= std::min(h - 1, int(cy + rad) + 1); ++y)
      for (int x = std::max(0, int(cx - rad) - 1); x <= std::min(w - 1, int(cx + rad) + 1); ++x) {
        const double dx = x + 0.5 - cx, dy = y + 0.5 - cy;
        if (dx * dx + dy * dy <= rad * rad) hit[std::size_t(y) * w + x] = 1;
      }
  }
  double n = 0;
  for (char c : hit) n += c;
  return n / double(hit.size());
}
}  // namespace

TEST(StipplePage, ParseLengthTable) {
  struct Good {
    const char* s;
    double value;
    LengthUnit unit;
    double mm;
  };
  for (const Good& g :
       {Good{"200mm", 200, LengthUnit::Mm, 200}, Good{"20cm", 20, LengthUnit::Cm, 200},
        Good{"8in", 8, LengthUnit::In, 203.2},
        Good{"2000px", 2000, LengthUnit::Px, 2000 * 25.4 / 96},
        Good{"96", 96, LengthUnit::Px, 25.4}, Good{"0.3mm", 0.3, LengthUnit::Mm, 0.3},
        Good{"1e1mm", 10, LengthUnit::Mm, 10}}) {
    const Length l = parse_length(g.s, "--size");
    EXPECT_DOUBLE_EQ(l.value, g.value) << g.s;
    EXPECT_EQ(l.unit, g.unit) << g.s;
    EXPECT_NEAR(to_mm(l), g.mm, 1e-12 * g.mm) << g.s;
  }
  EXPECT_EQ(to_string(parse_length("0.5mm", "--pen")), "0.5mm");
  EXPECT_EQ(to_string(parse_length("2000", "--size")), "2000px");
  for (const char* bad : {"8ft", "-3mm", "0", "0mm", "", "mm", "inf", "nanmm", "200 mm", "200MM",
                          "1e400mm", "2mmm", " 3mm"}) {
    const std::string e = test::error_of([&] { (void)parse_length(bad, "--dot-min"); });
    EXPECT_EQ(e.rfind("--dot-min '" + std::string(bad) + "'", 0), 0u) << bad << ": " << e;
  }
}

TEST(StipplePage, PageOfAnImage) {
  const SvgPage mm = svg_page(640, 427, parse_length("200mm", "--size"));
  EXPECT_EQ(mm.unit, LengthUnit::Mm);
  EXPECT_EQ(mm.width, 200.0);  // the given side exactly
  EXPECT_DOUBLE_EQ(mm.height, 200.0 * 427 / 640);
  EXPECT_DOUBLE_EQ(mm.image_px_per_mm(), 3.2);
  EXPECT_DOUBLE_EQ(mm.to_image_px({1, LengthUnit::Cm}), 32.0);
  EXPECT_DOUBLE_EQ(mm.to_image_px({1, LengthUnit::In}), 3.2 * 25.4);
  EXPECT_DOUBLE_EQ(mm.to_image_px({96, LengthUnit::Px}), 3.2 * 25.4);  // CSS px on paper
  EXPECT_EQ(svg_size_attributes(mm),
            " width=\"200mm\" height=\"133.4375mm\" viewBox=\"0 0 640 427\"");

  const SvgPage in = svg_page(640, 427, parse_length("8in", "--size"));
  EXPECT_EQ(in.width, 8.0);
  EXPECT_DOUBLE_EQ(in.height, 8.0 * 427 / 640);
  EXPECT_DOUBLE_EQ(in.image_px_per_mm(), 80 / 25.4);
  EXPECT_DOUBLE_EQ(in.to_image_px({25.4, LengthUnit::Mm}), 80.0);

  const SvgPage px = svg_page(640, 427, parse_length("2000px", "--size"));
  EXPECT_EQ(px.unit, LengthUnit::Px);
  EXPECT_EQ(px.width, 2000.0);
  EXPECT_DOUBLE_EQ(px.height, 2000.0 * 427 / 640);
  EXPECT_DOUBLE_EQ(px.image_px_per_unit, 0.32);
  EXPECT_DOUBLE_EQ(px.to_image_px({1, LengthUnit::Px}), 0.32);
  EXPECT_DOUBLE_EQ(px.image_px_per_mm(), 0.32 * 96 / 25.4);
  EXPECT_EQ(svg_size_attributes(px), " width=\"2000\" height=\"1334.375\" viewBox=\"0 0 640 427\"");

  // Portrait: the longer side is the height.
  const SvgPage tall = svg_page(427, 640, parse_length("20cm", "--size"));
  EXPECT_EQ(tall.height, 20.0);
  EXPECT_DOUBLE_EQ(tall.width, 20.0 * 427 / 640);
  EXPECT_DOUBLE_EQ(tall.image_px_per_mm(), 3.2);

  // The default page: one CSS pixel per image pixel, as the SVGs always were.
  const SvgPage d = svg_page(640, 427);
  EXPECT_EQ(svg_size_attributes(d), " width=\"640\" height=\"427\" viewBox=\"0 0 640 427\"");
  EXPECT_DOUBLE_EQ(d.to_image_px({3, LengthUnit::Px}), 3.0);
  EXPECT_DOUBLE_EQ(d.to_image_px({25.4, LengthUnit::Mm}), 96.0);
  EXPECT_THROW((void)svg_page(0, 5), InputError);
}

TEST(StipplePage, SvgCarriesThePageInItsHeaderOnly) {
  StippleOptions o;
  o.dots = 300;
  const Raster img = ramp_image(90, 60);
  const StippleResult r = stipple(img, o);
  const std::string plain = stipple_svg(r),
                    paged = stipple_svg(r, {}, svg_page(90, 60, Length{150, LengthUnit::Mm}));
  EXPECT_EQ(plain, stipple_svg(r, {}, svg_page(90, 60)));
  // Today's header, byte for byte.
  EXPECT_NE(plain.find("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"90\" height=\"60\" "
                       "viewBox=\"0 0 90 60\">\n<rect width=\"90\" height=\"60\" fill=\"white\"/>"),
            std::string::npos);
  EXPECT_NE(paged.find("width=\"150mm\" height=\"100mm\" viewBox=\"0 0 90 60\">"),
            std::string::npos);
  // Everything after the <svg> line is the same: the page does not touch the dots.
  auto body = [](const std::string& s) { return s.substr(s.find(">\n<rect")); };
  EXPECT_EQ(body(plain), body(paged));
  EXPECT_THROW((void)stipple_svg(r, {}, svg_page(60, 90)), InputError);
}

TEST(StipplePage, RadiusBoundsHoldAndTheToneMatchHonoursThem) {
  const Raster img = ramp_image(120, 80);
  const double dark = mean_darkness(img);
  StippleOptions o;
  o.dots = 1200;
  const StippleResult free_sizes = stipple(img, o);
  auto [a, b] = std::minmax_element(free_sizes.dot_radii.begin(), free_sizes.dot_radii.end());
  // Bounds inside the free range, so both bind: clamping after the match would lose ink.
  const double lo = *a + 0.3 * (*b - *a), hi = *a + 0.8 * (*b - *a);
  o.dot_radius_min_px = lo, o.dot_radius_max_px = hi;
  const StippleResult r = stipple(img, o);
  std::size_t at_lo = 0, at_hi = 0;
  for (float rad : r.dot_radii) {
    EXPECT_GE(rad, float(lo) * (1 - 1e-6f));
    EXPECT_LE(rad, float(hi) * (1 + 1e-6f));
    at_lo += std::abs(rad - lo) < 1e-4 * lo, at_hi += std::abs(rad - hi) < 1e-4 * hi;
  }
  EXPECT_GT(at_lo, 0u);
  EXPECT_GT(at_hi, 0u);
  // The ink drawn is the mean darkness (the renderer's tone match, the disks' union as oracle).
  EXPECT_NEAR(stipple_mean_ink(r) / dark, 1.0, 0.01);
  EXPECT_NEAR(union_ink(r) / dark, 1.0, 0.03);
  // A bound above only: clamped after the match the ink would fall short; inside it, the smaller
  // dots grow to make up for the capped ones.
  StippleOptions capped = o;
  capped.dot_radius_min_px = 0, capped.dot_radius_max_px = *a + 0.7 * (*b - *a);
  StippleResult after = free_sizes;
  for (float& rad : after.dot_radii) rad = std::min(rad, float(capped.dot_radius_max_px));
  EXPECT_LT(stipple_mean_ink(after) / dark, 0.97);
  const StippleResult inside = stipple(img, capped);
  EXPECT_NEAR(stipple_mean_ink(inside) / dark, 1.0, 0.01);
  for (float rad : inside.dot_radii) EXPECT_LE(rad, float(capped.dot_radius_max_px) * (1 + 1e-6f));
  // The fit rule keeps the bounds too.
  o.size_rule = SizeRule::Fit;
  for (float rad : stipple(img, o).dot_radii) {
    EXPECT_GE(rad, float(lo) * (1 - 1e-6f));
    EXPECT_LE(rad, float(hi) * (1 + 1e-6f));
  }
  // Unreachable: dots too small for the tone stay at the bound, the ink short of the darkness.
  o.size_rule = SizeRule::Density;
  o.dot_radius_min_px = 0, o.dot_radius_max_px = 0.5 * *a;
  const StippleResult small = stipple(img, o);
  for (float rad : small.dot_radii) EXPECT_FLOAT_EQ(rad, float(0.5 * *a));
  EXPECT_LT(union_ink(small), 0.5 * dark);

  o.dot_radius_min_px = 2, o.dot_radius_max_px = 1;
  EXPECT_THROW((void)stipple(img, o), InputError);
  o.dot_radius_min_px = -1, o.dot_radius_max_px = 0;
  EXPECT_THROW((void)stipple(img, o), InputError);
}

TEST(StipplePage, PenDotCountIsTheDisjointCover) {
  EXPECT_EQ(pen_dot_count(0.5, 100, 80, 1.0), std::size_t(std::round(4000 / std::numbers::pi)));
  EXPECT_EQ(pen_dot_count(1e-9, 10, 10, 5.0), 1u);  // at least one dot
  EXPECT_THROW((void)pen_dot_count(0.5, 100, 80, 0.0), InputError);
  EXPECT_THROW((void)pen_dot_count(0.0, 100, 80, 1.0), InputError);
  EXPECT_THROW((void)pen_dot_count(0.5, 0, 80, 1.0), InputError);
}

TEST(StipplePage, PenDotsOfOneWidthMatchTheToneByTheirCount) {
  const Raster img = ramp_image(120, 80);
  const double dark = mean_darkness(img);
  StippleOptions o;
  o.dot_mode = DotMode::Uniform;
  o.pen_radius_px = 0.9;
  const PenStipple p = stipple_pen(img, o, {.max_runs = 4, .tolerance = 0.01});
  ASSERT_GE(p.runs(), 1);
  EXPECT_LE(p.runs(), 4);
  EXPECT_EQ(p.counts.front(), pen_dot_count(dark, 120, 80, 0.9));
  for (float rad : p.result.dot_radii) EXPECT_EQ(rad, 0.9f);
  EXPECT_NEAR(stipple_mean_ink(p.result) / dark, 1.0, 0.03);
  // On paper the dots are their disks' union: the 1-pixel render's independent compositing of
  // overlapping anti-aliased dots undercounts it (by 5.6 % here, 1.8 px pens, many overlaps).
  const double paper = union_ink(p.result) / dark;
  EXPECT_GT(paper, 1.0);
  EXPECT_LT(paper, 1.08);
  // Matched on a 4× render instead, the union is the darkness.
  const PenStipple fine = stipple_pen(img, o, {.tolerance = 0.01, .measure_scale = 4});
  EXPECT_NEAR(union_ink(fine.result) / dark, 1.0, 0.02);
  EXPECT_LT(fine.result.size(), p.result.size());
  // Overlaps make disjoint dots too few: the count grew from N₀.
  EXPECT_GT(p.result.size(), p.counts.front());
  // Deterministic.
  const PenStipple q = stipple_pen(img, o, {.max_runs = 4, .tolerance = 0.01});
  EXPECT_EQ(q.counts, p.counts);
  EXPECT_EQ(stipple_svg(q.result), stipple_svg(p.result));
  // A bound on N is kept.
  const PenStipple capped = stipple_pen(img, o, {.max_runs = 3, .max_dots = 500});
  for (std::size_t n : capped.counts) EXPECT_LE(n, 500u);

  o.dot_mode = DotMode::Variable;
  EXPECT_THROW((void)stipple_pen(img, o), InputError);
  EXPECT_THROW((void)stipple(img, o), InputError);  // a pen radius needs uniform dots
}

}  // namespace bbn
