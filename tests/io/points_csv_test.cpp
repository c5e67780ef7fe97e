#include "bbn/io/points_csv.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "bbn/core/error.hpp"
#include "bbn/io/image.hpp"
#include "support/helpers.hpp"

namespace bbn {

namespace {
// The message read_points throws for a file ("no error" when it reads it).
std::string message(const std::string& path) {
  try {
    io::read_points(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}
}  // namespace

TEST(PointsCsv, RoundTripIsExact) {
  SampleSet s(2, 3);
  s.push_back(std::vector<double>{0.1, 1.0 / 3}, std::vector<double>{0.2, 0.25, 1e-17});
  s.push_back(std::vector<double>{0.7071067811865476, 0.5}, std::vector<double>{1, 0, 0.5});
  const std::string dir = test::temp_dir("csv");
  io::write_points(dir + "/p.csv", s);
  EXPECT_EQ(test::read_file(dir + "/p.csv").substr(0, 15), "x,y,v0,v1,v2\n0.");
  const SampleSet t = io::read_points(dir + "/p.csv");
  EXPECT_EQ(t.position_dim, 2);
  EXPECT_EQ(t.feature_dim, 3);
  EXPECT_EQ(t.positions, s.positions);
  EXPECT_EQ(t.features, s.features);
}

TEST(PointsCsv, RadiusColumnAndExtrasRoundTrip) {
  SampleSet s(2, 1);
  s.push_back(std::vector<double>{0.1, 0.2}, std::vector<double>{0.3});
  s.radius = {0.004};
  const std::string dir = test::temp_dir("csv2");
  io::write_points(dir + "/p.csv", s, {{"red", {0.5}}});
  const SampleSet t = io::read_points(dir + "/p.csv");
  EXPECT_EQ(t.radius, s.radius);
  EXPECT_EQ(test::read_file(dir + "/p.csv").substr(0, 20), "x,y,v0,radius,red\n0.");
}

// The columns the reader does not know come back by name, in the header's order, one value per
// sample, with blank lines skipped; without the out-parameter they are ignored as before.
TEST(PointsCsv, OtherColumnsAreKeptInHeaderOrder) {
  const std::string text = "dot_red,x,y,radius,w\n0.25,0.1,0.2,0.5,7\n\n1,0.3,0.4,0.125,-2e3\n";
  std::vector<io::ExtraColumn> others;
  const SampleSet s = io::parse_points(text, "t.csv", &others);
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s.positions, (std::vector<double>{0.1, 0.2, 0.3, 0.4}));
  EXPECT_EQ(s.radius, (std::vector<double>{0.5, 0.125}));
  ASSERT_EQ(others.size(), 2u);
  EXPECT_EQ(others[0].name, "dot_red");
  EXPECT_EQ(others[0].values, (std::vector<double>{0.25, 1}));
  EXPECT_EQ(others[1].name, "w");
  EXPECT_EQ(others[1].values, (std::vector<double>{7, -2000}));
  EXPECT_EQ(io::parse_points(text, "t.csv").positions, s.positions);
  // Written back after the known columns, they read back the same.
  std::vector<io::ExtraColumn> again;
  (void)io::parse_points(io::format_points(s, others), "u.csv", &again);
  ASSERT_EQ(again.size(), 2u);
  EXPECT_EQ(again[1].values, others[1].values);
}

TEST(PointsCsv, BadFilesAreRejectedWithTheirLine) {
  const std::string dir = test::temp_dir("csv3");
  auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir + "/" + name) << text;
    return dir + "/" + name;
  };
  EXPECT_NE(message(dir + "/missing.csv").find("cannot open"), std::string::npos);
  EXPECT_NE(message(write("empty.csv", "")).find("empty"), std::string::npos);
  EXPECT_NE(message(write("nohdr.csv", "a,b\n1,2\n")).find("x and y"), std::string::npos);
  EXPECT_NE(message(write("nan.csv", "x,y\n0.1,nan\n")).find("line 2"), std::string::npos);
  EXPECT_NE(message(write("text.csv", "x,y\n0.1,0.2\n0.3,abc\n")).find("line 3"),
            std::string::npos);
  EXPECT_NE(message(write("short.csv", "x,y,v0\n0.1,0.2\n")).find("line 2"), std::string::npos);
  EXPECT_NE(message(write("none.csv", "x,y\n")).find("no samples"), std::string::npos);
}

TEST(PointsCsv, AByteOrderMarkAndCrLfAreRead) {
  // Spreadsheets save UTF-8 CSV with a byte-order mark and CRLF line ends.
  const SampleSet s =
      io::parse_points("\xef\xbb\xbfx,y,v0\r\n0.25,0.5,1\r\n0.75,0.5,0\r\n", "bom.csv");
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s.feature_dim, 1);
  EXPECT_DOUBLE_EQ(s.positions[2], 0.75);
}

TEST(PointsCsv, BadHeadersAreShownAsTheyAre) {
  auto message = [](const std::string& text) {
    try {
      io::parse_points(text, "t.csv");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  // A header with an invisible byte is printed with it escaped, so the user can see it.
  EXPECT_NE(message("\x01x,y\n1,2\n").find("\\x01x,y"), std::string::npos);
  EXPECT_NE(message("x,y,x\n1,2,3\n").find("twice"), std::string::npos);
  EXPECT_NE(message("x,y,v99\n1,2,3\n").find("at most"), std::string::npos);
  EXPECT_NE(message("x,y,radius\n1,2,-3\n").find("not positive"), std::string::npos);
  EXPECT_NE(message("x,y\n1,1e999\n").find("line 2"), std::string::npos);
  EXPECT_NE(message("x,y\n1,inf\n").find("line 2"), std::string::npos);
  EXPECT_NE(message(std::string("x,y\n1,\0\n", 8)).find("line 2"), std::string::npos);
  EXPECT_NE(message("  \r\n").find("empty"), std::string::npos);
  EXPECT_EQ(message("x,y\n\n1,2\n   \n"), "no error");
}

TEST(Image, LoadsPngAndRejectsCorruptFiles) {
  const Raster cam = io::load_image(test::source_path("data/camera.png"), io::ImageChannels::Grey);
  EXPECT_EQ(cam.width, 512);
  EXPECT_EQ(cam.height, 512);
  const std::string dir = test::temp_dir("img");
  std::ofstream(dir + "/bad.png") << "this is not a png";
  EXPECT_THROW(io::load_image(dir + "/bad.png", io::ImageChannels::Grey), InputError);
  EXPECT_THROW(io::load_image(dir + "/none.png", io::ImageChannels::Grey), InputError);
  Raster one(1, 1, 1, 0.5f);
  io::write_png(dir + "/one.png", one);
  EXPECT_THROW(io::load_image(dir + "/one.png", io::ImageChannels::Grey), InputError);
  // PNG round trip at 8 bits.
  Raster g(5, 4, 3, 0.f);
  g.at(2, 1, 0) = 1.f;
  io::write_png(dir + "/g.png", g);
  const Raster back = io::load_image(dir + "/g.png", io::ImageChannels::Rgb);
  EXPECT_FLOAT_EQ(back.at(2, 1, 0), 1.f);
  EXPECT_FLOAT_EQ(back.at(2, 1, 1), 0.f);
}

}  // namespace bbn

namespace bbn {

TEST(PointsCsv, FilesTooLargeOrNotFilesAreRefusedBeforeReading) {
  const std::string dir = test::temp_dir("csv-size");
  // A sparse 5 GB file: refused from its size, without reading (or allocating) 5 GB.
  { std::ofstream(dir + "/huge.csv") << "x,y\n"; }
  std::filesystem::resize_file(dir + "/huge.csv", 5'000'000'000ull);
  EXPECT_NE(message(dir + "/huge.csv").find("larger than"), std::string::npos);
  EXPECT_NE(message(dir).find("is a folder"), std::string::npos);
  EXPECT_NE(message(dir + "/huge.csv/p.csv").find("Not a directory"), std::string::npos);
}

}  // namespace bbn
