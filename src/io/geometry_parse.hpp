#pragma once
// Internal to the geometry readers (src/io/geometry*.cpp, ply.cpp, off.cpp, obj.cpp, xyz.cpp):
// one tokenizer and number parser, and one builder that every format feeds, so that the checks
// (finite coordinates, index ranges, limits, degenerate faces, unit normals) and their messages
// are written once.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "bbn/io/geometry.hpp"

namespace bbn::io::detail {

inline bool is_space(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\v' || c == '\f';
}

/// Whitespace-separated tokens of a text (a line, or a whole PLY body).
class Tokens {
 public:
  explicit Tokens(std::string_view s) : s_(s) {}
  bool next(std::string_view& t) {
    while (pos_ < s_.size() && is_space(s_[pos_])) ++pos_;
    if (pos_ >= s_.size()) return false;
    const std::size_t b = pos_;
    while (pos_ < s_.size() && !is_space(s_[pos_])) ++pos_;
    t = s_.substr(b, pos_ - b);
    return true;
  }
  /// Bytes not yet consumed: an upper bound on the tokens left (each needs one byte and a space).
  std::size_t remaining() const { return s_.size() - pos_; }

 private:
  std::string_view s_;
  std::size_t pos_ = 0;
};

/// The lines of a text holding something, with their 1-based numbers; '#' starts a comment to the
/// end of the line (OFF, OBJ, XYZ); '\r' before '\n' is dropped.
class Lines {
 public:
  explicit Lines(std::string_view s) : s_(s) {}
  bool next(std::string_view& line);
  std::size_t number() const { return number_; }
  /// Bytes after the line last returned.
  std::size_t remaining() const { return s_.size() - pos_; }

 private:
  std::string_view s_;
  std::size_t pos_ = 0, number_ = 0;
};

/// A whole token as a double (a leading '+' allowed; "nan" and "inf" parse, callers reject them
/// with the vertex they belong to). False when it is not a number or overflows a double.
bool to_double(std::string_view t, double& v);
/// A whole token as a signed or unsigned integer (a leading '+' allowed).
bool to_int(std::string_view t, std::int64_t& v);
bool to_uint(std::string_view t, std::uint64_t& v);

/// For messages: at most 40 bytes, unprintable ones escaped.
std::string printable(std::string_view s);

/// "1000 vertices", "3 faces", "2 'edge' elements".
std::string count_of(std::uint64_t n, std::string_view element);

/// Collects vertices and polygons from any format and checks them. Vertex and face numbers in its
/// messages are 0-based (PLY, OFF) or 1-based (OBJ, XYZ lines), as the format counts them.
class GeometryBuilder {
 public:
  GeometryBuilder(const std::string& name, const GeometryLimits& limits, int first_number = 0);

  const std::string& name() const { return name_; }
  std::size_t vertex_count() const { return positions_.size() / 3; }

  /// Checks a header's counts against the limits (before anything is allocated).
  void check_declared(std::uint64_t vertices, std::uint64_t faces) const;
  /// Reserves for counts already checked against the limits and against the bytes present.
  void reserve(std::size_t vertices, bool normals, std::size_t faces);

  /// A vertex (x, y, z) and, for point clouds, its normal (null: none). Throws naming the vertex
  /// (and `line` when not 0) for a non-finite coordinate or a zero, non-finite normal.
  void add_vertex(const double* p, const double* normal, std::size_t line = 0);

  /// A polygon of `k` corners whose indices the caller has range-checked: fan-triangulated
  /// (0, i, i+1); triangles with a repeated index are dropped and counted. `face` and `line`
  /// (0: none) name it in messages (fewer than 3 corners).
  void add_polygon(const std::uint32_t* corners, std::size_t k, std::uint64_t face,
                   std::size_t line = 0);

  /// The mesh (when the file had faces) or point cloud: zero-area triangles dropped and counted.
  /// Throws for no vertices, or a mesh whose every face is degenerate.
  Geometry finish(bool has_faces);

 private:
  std::string where(std::size_t line) const;

  const std::string& name_;
  GeometryLimits limits_;
  int first_ = 0;
  std::vector<double> positions_, normals_;
  std::vector<std::uint32_t> triangles_;
  std::size_t dropped_ = 0, polygons_ = 0;
};

/// A PLY header (src/io/ply.cpp), parsed once for meshes and point clouds alike.
enum class PlyType : std::uint8_t { I8, U8, I16, U16, I32, U32, F32, F64 };
enum class PlyFormat : std::uint8_t { Ascii, BinaryLittleEndian, BinaryBigEndian };
struct PlyProperty {
  std::string name;
  PlyType type = PlyType::F32;  ///< of the value, or of a list's items
  bool list = false;
  PlyType count_type = PlyType::U8;  ///< of a list's length (an integer type)
};
struct PlyElement {
  std::string name;
  std::uint64_t count = 0;
  std::vector<PlyProperty> properties;
};
struct PlyHeader {
  PlyFormat format = PlyFormat::Ascii;
  std::vector<PlyElement> elements;
  std::size_t body = 0;  ///< offset of the first byte after end_header's line
};
/// Throws InputError naming the header line for anything it cannot read.
PlyHeader parse_ply_header(std::string_view bytes, const std::string& name);

/// The readers, one per format (src/io/<format>.cpp); `bytes` without a byte-order mark.
Geometry parse_off(std::string_view bytes, const std::string& name, const GeometryLimits& limits);
Geometry parse_ply(std::string_view bytes, const std::string& name, const GeometryLimits& limits);
Geometry parse_obj(std::string_view bytes, const std::string& name, const GeometryLimits& limits);
Geometry parse_xyz(std::string_view bytes, const std::string& name, const GeometryLimits& limits);

/// True when the first word of `bytes` is an OFF keyword ([ST][C][N][4][n]OFF).
bool is_off_keyword(std::string_view word);

}  // namespace bbn::io::detail
