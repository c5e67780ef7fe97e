#include "bbn/io/geometry.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "bbn/core/error.hpp"
#include "support/helpers.hpp"

namespace bbn {

namespace {

using io::GeometryKind;

std::string message(std::string_view bytes, const std::string& name,
                    const io::GeometryLimits& limits = {}) {
  try {
    io::parse_geometry(bytes, name, limits);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

// Passes when parsing throws InputError whose message holds `what`.
::testing::AssertionResult Rejects(std::string_view bytes, const std::string& name,
                                   const std::string& what, const io::GeometryLimits& limits = {}) {
  const std::string m = message(bytes, name, limits);
  if (m.find(what) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "expected '" << what << "', got: " << m;
}

// Binary PLY bodies written byte by byte from the values' bit patterns, most significant byte
// first or last: independent of the reader's memcpy-and-swap.
struct Encoder {
  bool big = false;
  std::string s;
  void uint(std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i) {
      const int shift = 8 * (big ? n - 1 - i : i);
      s.push_back(char((v >> shift) & 0xff));
    }
  }
  void f64(double d) { uint(std::bit_cast<std::uint64_t>(d), 8); }
  void f32(float f) { uint(std::bit_cast<std::uint32_t>(f), 4); }
  void i32(std::int32_t v) { uint(std::uint32_t(v), 4); }
  void u8(std::uint8_t v) { uint(v, 1); }
};

}  // namespace

TEST(GeometryOff, ReadsColoursCommentsAndPolygons) {
  const std::string off =
      "# made by hand\n"
      "COFF\n"
      "# V F E\n"
      "5 3 0\n"
      "0 0 0 255 0 0 255\n"
      "1 0 0  0 255 0 255 # a comment after a vertex\n"
      "1 1 0 0 0 255 255\n"
      "0 1 0 1 1 1 1\n"
      "\n"
      "0.25 -0.5 1e-3 0.5 0.5 0.5 1\n"
      "4 0 1 2 3 255 0 0\n"  // a quad: two triangles
      "3 0 1 4\n"
      "3 1 1 4\n";  // a repeated corner: dropped
  const io::Geometry g = io::parse_geometry(off, "hand.off");
  ASSERT_EQ(g.kind, GeometryKind::Mesh);
  EXPECT_EQ(g.mesh.positions,
            (std::vector<double>{0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0.25, -0.5, 1e-3}));
  EXPECT_EQ(g.mesh.triangles, (std::vector<std::uint32_t>{0, 1, 2, 0, 2, 3, 0, 1, 4}));
  EXPECT_EQ(g.polygons, 1u);
  EXPECT_EQ(g.dropped, 1u);
  // The unit square plus the triangle (0,0,0) (1,0,0) (0.25,-0.5,0.001): ½·|(1,0,0)×(¼,−½,10⁻³)|.
  EXPECT_NEAR(g.mesh.area(), 1 + 0.5 * std::hypot(1e-3, 0.5), 1e-15);
}

TEST(GeometryOff, NoffWithoutFacesIsACloudWithUnitNormals) {
  const io::Geometry g = io::parse_geometry("NOFF 2 0 0\n1 2 3 0 0 2\n4 5 6 3 4 0\n", "cloud.off");
  ASSERT_EQ(g.kind, GeometryKind::PointCloud);
  EXPECT_EQ(g.cloud.positions, (std::vector<double>{1, 2, 3, 4, 5, 6}));
  ASSERT_EQ(g.cloud.normals.size(), 6u);
  const double want[6] = {0, 0, 1, 0.6, 0.8, 0};
  for (int k = 0; k < 6; ++k) EXPECT_DOUBLE_EQ(g.cloud.normals[k], want[k]) << k;
  // The same vertices in a mesh: the normals are not kept (a mesh's normals are computed).
  const io::Geometry m =
      io::parse_geometry("NOFF 3 1 0\n0 0 0 0 0 0\n1 0 0 0 0 1\n0 1 0 0 0 1\n3 0 1 2\n", "m.off");
  EXPECT_EQ(m.kind, GeometryKind::Mesh);
  EXPECT_DOUBLE_EQ(m.mesh.area(), 0.5);
}

TEST(GeometryPly, AsciiSkipsOtherElementsAndListProperties) {
  const std::string ply =
      "ply\n"
      "format ascii 1.0\n"
      "comment made by hand\n"
      "element material 2\n"
      "property list uchar float ambient\n"
      "property uchar id\n"
      "element vertex 4\n"
      "property float x\n"
      "property float y\n"
      "property float z\n"
      "property uchar red\n"
      "property list int int junk\n"
      "element face 2\n"
      "property uchar flags\n"
      "property list uchar int vertex_index\n"
      "property float quality\n"
      "element edge 1\n"
      "property int v1\n"
      "property int v2\n"
      "end_header\n"
      "3 0.1 0.2 0.3 7\n"
      "0 8\n"
      "0 0 0 255 2 9 9\n"
      "2 0 0 0 0\n"
      "2 2 0.5 0 1 5\n"
      "0 2 0 0 0\n"
      "1 3 0 1 2 0.5\n"
      "0 3 0 2 3 0.25\n"
      "0 1\n";
  const io::Geometry g = io::parse_geometry(ply, "hand.ply");
  ASSERT_EQ(g.kind, GeometryKind::Mesh);
  EXPECT_EQ(g.mesh.positions, (std::vector<double>{0, 0, 0, 2, 0, 0, 2, 2, 0.5, 0, 2, 0}));
  EXPECT_EQ(g.mesh.triangles, (std::vector<std::uint32_t>{0, 1, 2, 0, 2, 3}));
  EXPECT_EQ(g.dropped, 0u);
}

// The same vertices and faces in both byte orders, with double, float, int and uchar properties,
// an int list length and an unused property skipped.
TEST(GeometryPly, BinaryLittleAndBigEndian) {
  for (const bool big : {false, true}) {
    Encoder e{big, {}};
    e.s = std::string("ply\nformat ") + (big ? "binary_big_endian" : "binary_little_endian") +
          " 1.0\nelement vertex 4\nproperty double x\nproperty float y\nproperty int z\n"
          "property uchar q\nelement face 1\nproperty list int uint vertex_indices\nend_header\n";
    const double xs[4] = {0.1, 1.0 / 3, -2.5e-300, 7};
    const float ys[4] = {0.5f, -1.25f, 3e38f, 0};
    const std::int32_t zs[4] = {-3, 0, 2147483647, -2147483647 - 1};
    for (int i = 0; i < 4; ++i) e.f64(xs[i]), e.f32(ys[i]), e.i32(zs[i]), e.u8(200);
    e.i32(4);
    for (std::uint32_t v : {0u, 1u, 2u, 3u}) e.uint(v, 4);
    const io::Geometry g = io::parse_geometry(e.s, big ? "be.ply" : "le.ply");
    ASSERT_EQ(g.kind, GeometryKind::Mesh) << big;
    for (int i = 0; i < 4; ++i) {
      EXPECT_EQ(g.mesh.positions[3 * i], xs[i]) << big << i;
      EXPECT_EQ(g.mesh.positions[3 * i + 1], double(ys[i])) << big << i;
      EXPECT_EQ(g.mesh.positions[3 * i + 2], double(zs[i])) << big << i;
    }
    EXPECT_EQ(g.mesh.triangles, (std::vector<std::uint32_t>{0, 1, 2, 0, 2, 3}));
    EXPECT_EQ(g.polygons, 1u);
  }
  // A big-endian point cloud with float normals: normalised.
  Encoder c{true,
            "ply\nformat binary_big_endian 1.0\nelement vertex 1\nproperty float x\n"
            "property float y\nproperty float z\nproperty float nx\nproperty float ny\n"
            "property float nz\nend_header\n"};
  for (float v : {1.f, 2.f, 3.f, 0.f, -6.f, 8.f}) c.f32(v);
  const io::Geometry g = io::parse_geometry(c.s, "cloud.ply");
  ASSERT_EQ(g.kind, GeometryKind::PointCloud);
  EXPECT_EQ(g.cloud.positions, (std::vector<double>{1, 2, 3}));
  ASSERT_TRUE(g.cloud.has_normals());
  EXPECT_DOUBLE_EQ(g.cloud.normals[1], -0.6);
  EXPECT_DOUBLE_EQ(g.cloud.normals[2], 0.8);
}

TEST(GeometryPly, CountsThatLieAreRefusedWhereTheDataEnds) {
  const std::string xyz = "property double x\nproperty double y\nproperty double z\n";
  Encoder b{false,
            "ply\nformat binary_little_endian 1.0\nelement vertex 1000\n" + xyz + "end_header\n"};
  for (int i = 0; i < 12 * 3 + 2; ++i) b.f64(i);  // 12 vertices and two thirds of one
  EXPECT_TRUE(Rejects(b.s, "lie.ply", "declares 1000 vertices but the data ends after 12"));
  std::string a = "ply\nformat ascii 1.0\nelement vertex 1000\n" + xyz + "end_header\n";
  for (int i = 0; i < 12; ++i) a += "1 2 3\n";
  EXPECT_TRUE(Rejects(a + "4 5", "lie.ply", "declares 1000 vertices but the data ends after 12"));
  // Faces: 20 declared, 3 present; then a list whose length runs past the end.
  std::string f = "ply\nformat ascii 1.0\nelement vertex 3\n" + xyz +
                  "element face 20\nproperty list uchar int vertex_indices\nend_header\n"
                  "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 1 2\n3 0 2 1\n";
  EXPECT_TRUE(Rejects(f, "faces.ply", "declares 20 faces but the data ends after 3"));
  Encoder l{false, "ply\nformat binary_little_endian 1.0\nelement vertex 3\n" + xyz +
                       "element face 1\nproperty list uchar int vertex_indices\nend_header\n"};
  for (int i = 0; i < 9; ++i) l.f64(i % 4 == 0);
  l.u8(200), l.i32(0), l.i32(1), l.i32(2);
  EXPECT_TRUE(Rejects(l.s, "list.ply", "declares 1 face but the data ends after 0"));
  // 4·10⁹ vertices in 30 bytes, under a raised limit: refused without reserving 96 GB (a
  // std::bad_alloc or a long wait would fail this test).
  Encoder h{false, "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\n" + xyz +
                       "end_header\n"};
  for (int i = 0; i < 4; ++i) h.f64(1);
  io::GeometryLimits big;
  big.max_vertices = std::size_t(1) << 33;
  EXPECT_TRUE(
      Rejects(h.s, "huge.ply", "declares 4000000000 vertices but the data ends after 1", big));
  // Over the default limit of 2²⁸: refused from the header.
  EXPECT_TRUE(
      Rejects(h.s, "huge.ply", "declares 4000000000 vertices, over the limit of 268435456"));
}

TEST(GeometryObj, ReadsCornerFormsNegativeIndicesAndPolygons) {
  const std::string obj =
      "# an OBJ by hand\n"
      "mtllib x.mtl\n"
      "o thing\n"
      "v 0 0 0\n"
      "v 1 0 0\n"
      "v 1 1 0\n"
      "v 0 1 0 1.0\n"
      "vt 0 0\n"
      "vn 0 0 1\n"
      "g group\n"
      "usemtl m\n"
      "s off\n"
      "f 1/1/1 2/1/1 3/1/1 4/1/1\n"
      "v 0 0 1\n"
      "f -5//1 -4//1 -1//1\n"
      "l 1 2\n"
      "f 1/1 2 5\n";
  const io::Geometry g = io::parse_geometry(obj, "hand.obj");
  ASSERT_EQ(g.kind, GeometryKind::Mesh);
  EXPECT_EQ(g.mesh.vertex_count(), 5u);
  EXPECT_EQ(g.mesh.positions[14], 1.0);
  // The last two triangles are the same face twice (non-manifold): both kept.
  EXPECT_EQ(g.mesh.triangles, (std::vector<std::uint32_t>{0, 1, 2, 0, 2, 3, 0, 1, 4, 0, 1, 4}));
  EXPECT_EQ(g.polygons, 1u);
  const io::Geometry c = io::parse_geometry("v 1 2 3\nv 4 5 6\n", "pts.obj");
  EXPECT_EQ(c.kind, GeometryKind::PointCloud);
  EXPECT_FALSE(c.cloud.has_normals());
}

TEST(GeometryXyz, ThreeOrSixColumnsAndAMixIsNamed) {
  const io::Geometry p = io::parse_geometry("1 2 3\n-4 5e-1 +6\n", "p.xyz");
  ASSERT_EQ(p.kind, GeometryKind::PointCloud);
  EXPECT_EQ(p.cloud.positions, (std::vector<double>{1, 2, 3, -4, 0.5, 6}));
  EXPECT_FALSE(p.cloud.has_normals());
  const io::Geometry n =
      io::parse_geometry("# oriented\r\n1 2 3 0 0 -5\r\n\r\n4 5 6 1 0 0\r\n", "n.pwn");
  EXPECT_EQ(n.cloud.normals, (std::vector<double>{0, 0, -1, 1, 0, 0}));
  EXPECT_TRUE(Rejects("# c\n1 2 3 0 0 1\n\n4 5 6\n", "mix.xyz",
                      "'mix.xyz' line 4: 3 numbers, but line 2 (the first point) has 6"));
  EXPECT_TRUE(Rejects("1 2 3 4\n", "four.xyz", "line 1: 4 numbers: expected x y z"));
  EXPECT_TRUE(Rejects("1 2 3 4 5 6 7\n", "seven.pwn", "line 1: more than 6 numbers"));
  EXPECT_TRUE(Rejects("1 2 3\n1 two 3\n", "t.xyz", "line 2: 'two' is not a number"));
  EXPECT_TRUE(Rejects("1 2 3\n1 nan 3\n", "nan.xyz", "line 2: vertex 1 has a non-finite"));
  EXPECT_TRUE(Rejects("1 2 3 0 0 0\n", "z.pwn", "line 1: vertex 0 has a zero-length normal"));
  EXPECT_TRUE(Rejects("# only a comment\n", "c.xyz", "has no vertices"));
}

TEST(GeometryBadInput, EachIsRefusedWithItsReason) {
  const std::string tri = "0 0 0\n1 0 0\n0 1 0\n";
  struct Case {
    std::string bytes, name, what;
  };
  const std::string ply_xyz =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\n";
  const Case cases[] = {
      {"", "e.off", "'e.off' is empty (0 bytes)"},
      {" \n\t\n", "b.ply", "is empty (only blanks)"},
      {"1 2 3\n", "a.stl", "unknown geometry format: give a file ending in .off, .ply"},
      {"OF\n", "k.off", "'OF' is not an OFF keyword"},
      {"OFF\n", "c.off", "expected the counts"},
      {"OFF\n0 0 0\n", "n.off", "has no vertices"},
      {"4OFF\n1 0 0\n1 2 3 4\n", "4.off", "not supported"},
      {"OFF BINARY\n", "bin.off", "binary OFF is not supported"},
      {"OFF\n3 1 0\n0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n", "nan.off",
       "line 4: vertex 1 has a non-finite coordinate (1, nan, 0)"},
      {"OFF\n3 1 0\n0 0 0\n1 0 0\n0 inf 0\n3 0 1 2\n", "inf.off", "vertex 2 has a non-finite"},
      {"OFF\n3 1 0\n" + tri + "3 0 1 3\n", "r.off",
       "face 0 refers to vertex '3', but the vertices are 0 to 2"},
      {"OFF\n3 1 0\n" + tri + "3 0 -1 2\n", "neg.off", "refers to vertex '-1'"},
      {"OFF\n3 1 0\n" + tri + "2 0 1\n", "two.off",
       "face 0 has 2 corners: a face needs at least 3"},
      {"OFF\n3 1 0\n" + tri + "4 0 1 2\n", "short.off", "face 0 has 4 corners but lists 3"},
      {"OFF\n1000 0 0\n0 0 0\n", "lie.off", "declares 1000 vertices but the data ends after 1"},
      {"OFF\n3 9 0\n" + tri + "3 0 1 2\n", "lief.off",
       "declares 9 faces but the data ends after 1"},
      {"OFF\n3 1 0\n0 0 0\n1 1 1\n2 2 2\n3 0 1 2\n", "line.off", "all 1 faces are degenerate"},
      {"OFF\n3 1 0\n0 0\n1 0 0\n0 1 0\n3 0 1 2\n", "v2.off", "vertex 0 has 2 numbers, expected 3"},
      {"NOFF\n1 0 0\n1 2 3 0 0 0\n", "zn.off", "vertex 0 has a zero-length normal"},
      {"OFF\n3 1 0\n0 0 0\n1e200 0 0\n0 1e200 0\n3 0 1 2\n", "big.off",
       "takes the area beyond a double's range"},
      {"OFF\n3 1 0\n0 0 0\n1e100 0 0\n0 1e100 0\n3 0 1 2\n", "big2.off",
       "takes the area beyond a double's range"},
      {"ply\nformat ascii 1.0\nelement vertex 1\n", "h.ply", "has no end_header line"},
      {"OFF\n", "o.ply", "does not start with a 'ply' line"},
      {"ply\nformat binary_middle_endian 1.0\nend_header\n", "f.ply", "unknown format"},
      {"ply\nformat ascii 1.0\nelement vertex 1\nproperty float16 x\nend_header\n", "t.ply",
       "line 4: 'property float16 x': expected 'property TYPE NAME'"},
      {"ply\nformat ascii 1.0\nelement face 1\nend_header\n", "nv.ply", "has no vertex element"},
      {"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n1\n", "y.ply",
       "the vertex element has no scalar property 'y'"},
      {ply_xyz + "property float nx\nend_header\n" + tri, "pn.ply", "has 1 of nx, ny, nz"},
      {ply_xyz + "element face 1\nproperty list uchar int corners\nend_header\n" + tri + "3 0 1 2",
       "nl.ply", "has no list property vertex_indices"},
      {ply_xyz + "element face 1\nproperty list uchar float vertex_indices\nend_header\n" + tri,
       "fl.ply", "vertex indices are floating point"},
      {ply_xyz + "element face 1\nproperty list float int vertex_indices\nend_header\n", "fc.ply",
       "a list's length type must be an integer type"},
      {ply_xyz + "element face 1\nproperty list uchar int vertex_indices\nend_header\n" + tri +
           "3 0 1 7\n",
       "ri.ply", "face 0 refers to vertex 7, but the vertices are 0 to 2"},
      {ply_xyz + "element face 1\nproperty list int int vertex_indices\nend_header\n" + tri +
           "-3 0 1 2\n",
       "nc.ply", "list 'vertex_indices' has length -3"},
      {ply_xyz + "element face 1\nproperty list uchar int vertex_indices\nend_header\n" + tri +
           "1 0\n",
       "one.ply", "face 0 has 1 corner: a face needs at least 3"},
      {ply_xyz + "end_header\n0 0 0\n1 x 0\n0 1 0\n", "nn.ply", "vertex 1: 'x' is not a number"},
      {ply_xyz + "end_header\n0 0 0\n1 -inf 0\n0 1 0\n", "ni.ply", "vertex 1 has a non-finite"},
      {"ply\nformat ascii 1.0\nelement vertex 1\nelement vertex 1\nend_header\n", "dv.ply",
       "a second 'vertex' element"},
      {"ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nend_header\n", "z.ply",
       "has no vertices"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 0\n", "zero.obj", "line 4: '0' is not a vertex index"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", "far.obj",
       "line 4: face corner 4 names a vertex that does not exist: 3 vertices precede it"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf -4 1 2\n", "back.obj", "face corner -4 names a vertex"},
      {"v 0 0 0\nv 1 0 0\nf 1 2\n", "two.obj", "line 3: face 1 has 2 corners"},
      {"v 0 0\n", "v2.obj", "line 1: a vertex has 2 coordinates, expected 3"},
      {"v 0 zero 0\n", "vt.obj", "line 1: 'zero' is not a number"},
      {"# nothing\nvn 0 0 1\n", "nv.obj", "has no vertices"},
  };
  for (const Case& c : cases) EXPECT_TRUE(Rejects(c.bytes, c.name, c.what)) << c.name;
}

TEST(GeometryBadInput, LimitsAreCheckedBeforeReading) {
  io::GeometryLimits l;
  l.max_vertices = 2;
  l.max_faces = 1;
  const std::string tri = "0 0 0\n1 0 0\n0 1 0\n";
  EXPECT_TRUE(Rejects("OFF\n3 1 0\n" + tri + "3 0 1 2\n", "v.off",
                      "declares 3 vertices, over the limit of 2", l));
  EXPECT_TRUE(Rejects(tri, "v.xyz", "line 3 has more than 2 vertices, over the limit", l));
  l.max_vertices = 10;
  EXPECT_TRUE(Rejects("OFF\n4 2 0\n" + tri + "1 1 0\n3 0 1 2\n3 1 3 2\n", "f.off",
                      "declares 2 faces, over the limit of 1", l));
  // One quad declared, two triangles made: the limit holds for the triangles too.
  EXPECT_TRUE(Rejects("OFF\n4 1 0\n" + tri + "1 1 0\n4 0 1 3 2\n", "q.off",
                      "more than 1 triangles after fan triangulation", l));
}

TEST(GeometryMesh, DegenerateFacesAreDroppedAndNonManifoldOnesKept) {
  // Three triangles on one edge (0-1): non-manifold, all kept; a zero-area one (collinear
  // corners 0, 1, 5) and a repeated corner dropped.
  const std::string off =
      "OFF\n6 5 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n0 -1 0\n2 0 0\n"
      "3 0 1 2\n3 0 1 3\n3 0 1 4\n3 0 1 5\n3 2 2 3\n";
  const io::Geometry g = io::parse_geometry(off, "fin.off");
  EXPECT_EQ(g.mesh.triangles, (std::vector<std::uint32_t>{0, 1, 2, 0, 1, 3, 0, 1, 4}));
  EXPECT_EQ(g.dropped, 2u);
  EXPECT_DOUBLE_EQ(g.mesh.area(), 1.5);  // three right triangles of legs 1
}

TEST(GeometryNormals, SubnormalNormalsAreNormalisedToUnitLength) {
  // fuzz_geometry's finding (tests/fuzz/regressions/fuzz_geometry/arrays_subnormal_normal): a
  // normal of subnormal components, divided by its length, was 3e-4 short of unit length. Read
  // from arrays and from PLY text alike, every normal must now be unit to rounding and point the
  // way the given one does (the closed form: n / |n| computed in long double).
  const std::vector<double> p{0, 0, 0, 1, 1, 1, 2, 0, 1};
  const std::vector<double> n{1.618954e-318, 0, 5.299808824e-315, 4.9e-324, -4.9e-324, 0, 3e-310,
                              4e-310,        0};
  const io::Geometry arrays = io::make_geometry(p.data(), 3, n.data(), nullptr, 0, "tiny");
  std::ostringstream ply;
  ply << "ply\nformat ascii 1.0\nelement vertex 3\nproperty double x\nproperty double y\n"
         "property double z\nproperty double nx\nproperty double ny\nproperty double nz\n"
         "end_header\n";
  ply.precision(17);
  for (int i = 0; i < 3; ++i)
    ply << p[3 * i] << ' ' << p[3 * i + 1] << ' ' << p[3 * i + 2] << ' ' << n[3 * i] << ' '
        << n[3 * i + 1] << ' ' << n[3 * i + 2] << '\n';
  const io::Geometry file = io::parse_geometry(ply.str(), "tiny.ply");
  for (const io::Geometry* g : {&arrays, &file}) {
    ASSERT_EQ(g->cloud.normals.size(), 9u);
    for (int i = 0; i < 3; ++i) {
      const double* u = &g->cloud.normals[3 * i];
      EXPECT_NEAR(std::hypot(u[0], u[1], u[2]), 1.0, 1e-15) << "normal " << i;
      long double len = 0;
      for (int k = 0; k < 3; ++k) len += (long double)n[3 * i + k] * n[3 * i + k] * 1e600L;
      len = std::sqrt(len) / 1e300L;
      for (int k = 0; k < 3; ++k) EXPECT_NEAR(u[k], double(n[3 * i + k] / len), 1e-12);
    }
  }
}

TEST(GeometryArrays, MakeGeometryIsWhatTheFileReaderGives) {
  // The same mesh as arrays and as OFF text: the same triangles, the same repair (a zero-area and
  // a repeated-corner triangle dropped), the same refusals.
  const std::string off =
      "OFF\n6 5 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n0 -1 0\n2 0 0\n"
      "3 0 1 2\n3 0 1 3\n3 0 1 4\n3 0 1 5\n3 2 2 3\n";
  const std::vector<double> v{0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, -1, 0, 2, 0, 0};
  const std::vector<std::uint32_t> f{0, 1, 2, 0, 1, 3, 0, 1, 4, 0, 1, 5, 2, 2, 3};
  const io::Geometry file = io::parse_geometry(off, "fin.off");
  const io::Geometry arrays = io::make_geometry(v.data(), 6, nullptr, f.data(), 5, "fin");
  EXPECT_EQ(arrays.kind, GeometryKind::Mesh);
  EXPECT_EQ(arrays.mesh.positions, file.mesh.positions);
  EXPECT_EQ(arrays.mesh.triangles, file.mesh.triangles);
  EXPECT_EQ(arrays.dropped, 2u);
  const auto refuses = [](auto make, const std::string& what) {
    try {
      make();
    } catch (const InputError& e) {
      return std::string(e.what()).find(what) != std::string::npos;
    }
    return false;
  };
  const std::vector<std::uint32_t> out_of_range{0, 1, 6};
  EXPECT_TRUE(refuses([&] { io::make_geometry(v.data(), 6, nullptr, out_of_range.data(), 1, "m"); },
                      "'m': face 0 names vertex 6, but there are 6 vertices"));
  const std::vector<std::uint32_t> flat{0, 1, 5};
  EXPECT_TRUE(refuses([&] { io::make_geometry(v.data(), 6, nullptr, flat.data(), 1, "m"); },
                      "all 1 faces are degenerate"));
  std::vector<double> nan = v;
  nan[4] = std::nan("");
  EXPECT_TRUE(refuses([&] { io::make_geometry(nan.data(), 6, nullptr, f.data(), 5, "m"); },
                      "vertex 1 has a non-finite coordinate"));
  // A cloud: normals normalised (a unit one kept bit for bit), a zero one refused.
  const std::vector<double> n{0, 0, 2, 0, 0, 1, 0, 1, 0, 1, 0, 0, 0, 0, -3, 0, 0, 1};
  const io::Geometry cloud = io::make_geometry(v.data(), 6, n.data(), nullptr, 0, "c");
  EXPECT_EQ(cloud.kind, GeometryKind::PointCloud);
  EXPECT_EQ(cloud.cloud.normals,
            (std::vector<double>{0, 0, 1, 0, 0, 1, 0, 1, 0, 1, 0, 0, 0, 0, -1, 0, 0, 1}));
  const std::vector<double> zero(18, 0.0);
  EXPECT_TRUE(refuses([&] { io::make_geometry(v.data(), 6, zero.data(), nullptr, 0, "c"); },
                      "vertex 0 has a zero-length normal"));
}

TEST(GeometryWriters, PointsPlyRoundTripsBitForBit) {
  std::vector<double> p = {0.1, -0.0, 5e-324, 1.0 / 3, 1e308, -2.5, 7, 8, 9};
  std::vector<double> n = {1, 2, 3, -0.5, 0.25, 1e-3, 0, 0, -1};
  for (int i = 0; i < 3; ++i) {
    const double len = std::hypot(n[3 * i], n[3 * i + 1], n[3 * i + 2]);
    for (int k = 0; k < 3; ++k) n[3 * i + k] /= len;
  }
  auto bits = [](const std::vector<double>& v) {
    std::vector<std::uint64_t> b;
    for (double x : v) b.push_back(std::bit_cast<std::uint64_t>(x));
    return b;
  };
  for (const bool ascii : {false, true}) {
    const std::string s = io::points_ply(p.data(), n.data(), 3, ascii);
    EXPECT_EQ(s.substr(0, 4 + 17), ascii ? "ply\nformat ascii 1.0\n" : "ply\nformat binary_lit");
    const io::Geometry g = io::parse_geometry(s, "rt.ply");
    ASSERT_EQ(g.kind, GeometryKind::PointCloud);
    EXPECT_EQ(bits(g.cloud.positions), bits(p)) << ascii;
    EXPECT_EQ(bits(g.cloud.normals), bits(n)) << ascii;
    if (!ascii) {  // the body is the doubles' bytes, little-endian, x y z nx ny nz a point
      Encoder e;
      for (int i = 0; i < 3; ++i) {
        for (int k = 0; k < 3; ++k) e.f64(p[3 * i + k]);
        for (int k = 0; k < 3; ++k) e.f64(n[3 * i + k]);
      }
      EXPECT_EQ(s.substr(s.find("end_header\n") + 11), e.s);
    }
  }
  const io::Geometry q = io::parse_geometry(io::points_ply(p.data(), nullptr, 3), "q.ply");
  EXPECT_EQ(bits(q.cloud.positions), bits(p));
  EXPECT_FALSE(q.cloud.has_normals());
}

TEST(GeometryWriters, PointsCsvHasItsHeaderAndExactValues) {
  const std::vector<double> p = {0.1, -0.0, 1.0 / 3, 1e-300, 2, 3};
  const std::vector<double> n = {0, 0, 1, 0.6, 0.8, 0};
  for (const bool normals : {true, false}) {
    const std::string s = io::points_csv(p.data(), normals ? n.data() : nullptr, 2);
    std::istringstream in(s);
    std::string line;
    std::getline(in, line);
    EXPECT_EQ(line, normals ? "x,y,z,nx,ny,nz" : "x,y,z");
    for (int i = 0; i < 2; ++i) {
      ASSERT_TRUE(std::getline(in, line));
      std::istringstream row(line);
      std::string cell;
      std::vector<double> got;
      while (std::getline(row, cell, ',')) got.push_back(std::strtod(cell.c_str(), nullptr));
      std::vector<double> want(p.begin() + 3 * i, p.begin() + 3 * i + 3);
      if (normals) want.insert(want.end(), n.begin() + 3 * i, n.begin() + 3 * i + 3);
      ASSERT_EQ(got.size(), want.size());
      for (std::size_t k = 0; k < got.size(); ++k)
        EXPECT_EQ(std::bit_cast<std::uint64_t>(got[k]), std::bit_cast<std::uint64_t>(want[k]));
    }
    EXPECT_FALSE(std::getline(in, line));
  }
}

TEST(GeometryWriters, MeshOffAndPlyRoundTrip) {
  TriangleMesh m;
  m.positions = {0, 0, 0, 1.0 / 3, 0, -0.0, 0.1, 0.7, 1e-17, -3, 2e10, 4};
  m.triangles = {0, 1, 2, 0, 2, 3, 3, 1, 0};
  const std::string off = io::mesh_off(m);
  EXPECT_EQ(off.substr(0, 10), "OFF\n4 3 0\n");
  for (const auto& [bytes, name] :
       {std::pair{off, std::string("rt.off")}, std::pair{io::mesh_ply(m), std::string("b.ply")},
        std::pair{io::mesh_ply(m, true), std::string("a.ply")}}) {
    const io::Geometry g = io::parse_geometry(bytes, name);
    ASSERT_EQ(g.kind, GeometryKind::Mesh) << name;
    EXPECT_EQ(g.mesh.triangles, m.triangles) << name;
    ASSERT_EQ(g.mesh.positions.size(), m.positions.size()) << name;
    for (std::size_t i = 0; i < m.positions.size(); ++i)
      EXPECT_EQ(std::bit_cast<std::uint64_t>(g.mesh.positions[i]),
                std::bit_cast<std::uint64_t>(m.positions[i]))
          << name << i;
  }
  // The binary layout: after the doubles, each face is a uchar 3 and three little-endian ints.
  const std::string b = io::mesh_ply(m);
  Encoder e;
  e.u8(3), e.i32(3), e.i32(1), e.i32(0);
  EXPECT_EQ(b.substr(b.size() - 13), e.s);
}

TEST(GeometryDispatch, MagicFirstThenTheExtensionCaseInsensitive) {
  const std::string off = "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  EXPECT_EQ(io::parse_geometry(off, "mesh.txt").kind, GeometryKind::Mesh);
  EXPECT_EQ(io::parse_geometry(off, "MESH.OFF").kind, GeometryKind::Mesh);
  const std::string ply = io::mesh_ply(io::parse_geometry(off, "m.off").mesh);
  EXPECT_EQ(io::parse_geometry(ply, "no_extension").mesh.triangle_count(), 1u);
  EXPECT_EQ(io::parse_geometry("1 2 3 0 0 1\n", "P.PWN").cloud.size(), 1u);
  EXPECT_EQ(io::parse_geometry("v 1 2 3\n", "p.Obj").cloud.size(), 1u);
  EXPECT_EQ(io::parse_geometry("\xef\xbb\xbf"
                               "1 2 3\n",
                               "bom.xyz")
                .cloud.size(),
            1u);
  EXPECT_TRUE(Rejects("v 1 2 3\n", "p.stl", "unknown geometry format"));
  const std::string dir = test::temp_dir("geometry");
  { std::ofstream(dir + "/t.off") << off; }
  EXPECT_EQ(io::read_geometry(dir + "/t.off").mesh.triangle_count(), 1u);
  try {
    io::read_geometry(dir + "/none.off");
    ADD_FAILURE() << "a missing file was read";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot open geometry file"), std::string::npos);
  }
}

// CGAL's demo data (Debian's libcgal-dev ships it as data.tar.gz): every mesh and point cloud
// parses, with the counts its own header (or line count) states, read here by the test.
TEST(GeometryCgalDemo, MeshesAndPointCloudsHaveTheirHeadersCounts) {
  const std::string tarball = "/usr/share/doc/libcgal-dev/data.tar.gz";
  if (!std::filesystem::exists(tarball)) GTEST_SKIP() << tarball << " is not installed";
  const std::string dir = test::temp_dir("cgal-demo");
  const std::vector<std::string> meshes = {"bunny00", "elephant", "eight", "head"};
  std::string cmd = "tar xzf " + tarball + " -C " + dir;
  for (const auto& m : meshes) cmd += " data/meshes/" + m + ".off";
  cmd += " data/points_3/kitten.xyz data/points_3/oni.ply data/points_3/oni.pwn 2>" + dir + "/err";
  if (std::system(cmd.c_str()) != 0) GTEST_SKIP() << "could not extract: " << cmd;
  for (const auto& m : meshes) {
    const std::string path = dir + "/data/meshes/" + m + ".off";
    std::ifstream in(path);
    std::string keyword;
    std::size_t nv = 0, nf = 0;
    in >> keyword >> nv >> nf;
    ASSERT_EQ(keyword, "OFF") << m;
    const io::Geometry g = io::read_geometry(path);
    ASSERT_EQ(g.kind, GeometryKind::Mesh) << m;
    EXPECT_EQ(g.mesh.vertex_count(), nv) << m;
    EXPECT_EQ(g.polygons, 0u) << m;  // triangle meshes
    EXPECT_EQ(g.mesh.triangle_count() + g.dropped, nf) << m;
    EXPECT_GT(g.mesh.area(), 0) << m;
  }
  for (const std::string name : {"kitten.xyz", "oni.pwn"}) {
    const std::string path = dir + "/data/points_3/" + name;
    const std::string text = test::read_file(path);
    const std::size_t lines = std::size_t(std::count(text.begin(), text.end(), '\n'));
    const io::Geometry g = io::read_geometry(path);
    ASSERT_EQ(g.kind, GeometryKind::PointCloud) << name;
    EXPECT_EQ(g.cloud.size(), lines) << name;
    EXPECT_TRUE(g.cloud.has_normals()) << name;
  }
  const std::string oni = dir + "/data/points_3/oni.ply";
  const std::string text = test::read_file(oni);
  const std::size_t at = text.find("element vertex ");
  ASSERT_NE(at, std::string::npos);
  const std::size_t n = std::stoul(text.substr(at + 15));
  const io::Geometry g = io::read_geometry(oni);
  EXPECT_EQ(g.cloud.size(), n);
  ASSERT_TRUE(g.cloud.has_normals());
  // Same points as oni.pwn (written by CGAL from the same set, to 6 digits).
  const io::Geometry pwn = io::read_geometry(dir + "/data/points_3/oni.pwn");
  ASSERT_EQ(pwn.cloud.size(), n);
  EXPECT_NEAR(pwn.cloud.positions[0], g.cloud.positions[0], 1e-5);
}

}  // namespace bbn

namespace bbn {

// The reproducers of fuzz_geometry's findings (tests/fuzz/regressions/fuzz_geometry/), read as
// the fuzz target reads them (the first byte picks the extension): each is refused with an
// InputError, or reads into a mesh of finite positive area / a cloud of finite points.
TEST(GeometryFuzzRegressions, ReproducersAreRefusedOrReadConsistently) {
  const std::filesystem::path dir = test::source_path("tests/fuzz/regressions/fuzz_geometry");
  static const char* const kNames[] = {"fuzz.off", "fuzz.ply", "fuzz.obj",
                                       "fuzz.xyz", "fuzz.pwn", "fuzz"};
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    const std::string bytes = test::read_file(entry.path().string());
    ASSERT_FALSE(bytes.empty()) << entry.path();
    ++files;
    const std::string name = kNames[static_cast<unsigned char>(bytes[0]) % 6];
    try {
      const io::Geometry g = io::parse_geometry(std::string_view(bytes).substr(1), name);
      if (g.kind == GeometryKind::Mesh) {
        EXPECT_TRUE(std::isfinite(g.mesh.area()) && g.mesh.area() > 0) << entry.path();
      } else {
        for (double x : g.cloud.positions) ASSERT_TRUE(std::isfinite(x)) << entry.path();
      }
    } catch (const InputError&) {
    }
  }
  EXPECT_GE(files, 1);
}

}  // namespace bbn
