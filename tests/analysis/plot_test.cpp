// The plotting helpers: font, ticks, line plots, heat maps, scatter plots, panels.
#include <gtest/gtest.h>

#include "bbn/io/image.hpp"
#include "bbn/io/plot.hpp"

namespace bbn::io {
namespace {

int ink(const Raster& r, int x0 = 0, int y0 = 0, int x1 = -1, int y1 = -1) {
  if (x1 < 0) x1 = r.width;
  if (y1 < 0) y1 = r.height;
  int n = 0;
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) n += r.at(x, y, 0) < 0.5f;
  return n;
}

TEST(Plot, TextIsDrawnInsideItsBox) {
  Raster img = canvas(100, 20);
  draw_text(img, 10, 5, "Freq 0.5");
  EXPECT_EQ(text_width("Freq 0.5"), 8 * 6 - 1);
  const int inside = ink(img, 10, 5, 10 + text_width("Freq 0.5"), 12);
  EXPECT_GT(inside, 40);
  EXPECT_EQ(inside, ink(img));  // nothing outside the box
  // Lower case is drawn as upper case; every printable label character has a glyph.
  Raster a = canvas(10, 10), b = canvas(10, 10);
  draw_text(a, 1, 1, "q"), draw_text(b, 1, 1, "Q");
  EXPECT_EQ(a.data, b.data);
  for (char c : std::string("0123456789ABCDEFGHIJKLMNOPQRSTUVWXYZ.,-+:/()=%_[]|*<>?!^#'")) {
    Raster g = canvas(8, 9);
    draw_text(g, 1, 1, std::string(1, c));
    EXPECT_GT(ink(g), 0) << c;
  }
}

TEST(Plot, NiceTicks) {
  EXPECT_EQ(nice_ticks(0, 1, 5), (std::vector<double>{0, 0.2, 0.4, 0.6000000000000001, 0.8, 1}));
  const auto t = nice_ticks(-3.2, 17, 5);
  ASSERT_FALSE(t.empty());
  EXPECT_EQ(t.front(), 0);
  EXPECT_EQ(t[1] - t[0], 5);
  EXPECT_TRUE(nice_ticks(1, 1).empty());
}

TEST(Plot, LinePlotDrawsSeriesAndAxes) {
  Series s;
  for (int i = 0; i <= 100; ++i) s.x.push_back(i), s.y.push_back(i < 50 ? 0.0 : 2.0);
  LinePlotOptions o;
  o.title = "radial mean", o.x_label = "frequency", o.y_label = "power";
  o.reference_y = {1};
  const Raster img = line_plot({s}, o);
  EXPECT_EQ(img.width, o.width);
  EXPECT_EQ(img.height, o.height);
  EXPECT_EQ(img.channels, 3);
  // Blue series pixels exist (b > r clearly).
  int blue = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) blue += img.at(x, y, 2) > 0.6f && img.at(x, y, 0) < 0.4f;
  EXPECT_GT(blue, 100);
  EXPECT_GT(ink(img, 0, 0, 50, img.height), 50);  // y tick labels and label on the left
  const std::string png = encode_png(img);
  EXPECT_EQ(png.substr(1, 3), "PNG");
}

TEST(Plot, HeatMapScalesAndMarksCentre) {
  std::vector<double> v(9 * 9, 0.0);
  v[0] = 4;  // top-left is the maximum
  HeatMapOptions o;
  o.v_max = 4;
  o.scale = HeatScale::Sqrt;
  o.pixel = 3;
  const Raster img = heat_map(v, 9, 9, o);
  EXPECT_EQ(img.width, 27);
  EXPECT_FLOAT_EQ(img.at(0, 0, 0), 1.f);
  EXPECT_FLOAT_EQ(img.at(26, 26, 0), 0.f);
  // Red cross beside the centre cell, the centre cell itself untouched.
  const int c = 4 * 3 + 1;
  EXPECT_GT(img.at(c + 4, c, 0), 0.5f);
  EXPECT_LT(img.at(c + 4, c, 1), 0.5f);
  EXPECT_FLOAT_EQ(img.at(c, c, 1), 0.f);
  v[40] = 1;  // sqrt scaling: 1 of 4 → ½
  const Raster s = heat_map(v, 9, 9, o);
  EXPECT_NEAR(s.at(c, c, 1), 0.5f, 1e-6);
}

TEST(Plot, ScatterAndPanels) {
  const double xy[] = {0.25, 0.25, 0.75, 0.5};
  const Raster sc = scatter_plot(xy, 2, 1.0, 0.5, 200, 2.0);
  EXPECT_EQ(sc.width, 200);
  EXPECT_EQ(sc.height, 100);
  EXPECT_LT(sc.at(50, 50, 0), 0.1f);
  EXPECT_GT(sc.at(100, 20, 0), 0.99f);
  const Raster p = side_by_side({{sc, "points"}, {canvas(50, 120), "other"}}, "title", 10);
  EXPECT_EQ(p.width, 10 + 200 + 10 + 50 + 10);
  EXPECT_GT(p.height, 120);
}

}  // namespace
}  // namespace bbn::io
