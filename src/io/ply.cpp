// PLY bodies (ascii, binary little- and big-endian) after the header of ply_header.cpp: the
// "vertex" element's x y z [nx ny nz] (any scalar types) and the "face" element's vertex_indices
// (or vertex_index) list; every other element and property is skipped, lists included. Every
// count is checked against the bytes present before anything is reserved, and every read against
// the end of the data, so a header that lies is answered with the row where the data ends.
#include <fmt/format.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <vector>

#include "bbn/core/error.hpp"
#include "geometry_parse.hpp"

namespace bbn::io::detail {

namespace {

int size_of(PlyType t) {
  switch (t) {
    case PlyType::I8:
    case PlyType::U8:
      return 1;
    case PlyType::I16:
    case PlyType::U16:
      return 2;
    case PlyType::I32:
    case PlyType::U32:
    case PlyType::F32:
      return 4;
    case PlyType::F64:
      return 8;
  }
  return 8;
}

enum class Read { Ok, End, NotANumber };

// Binary rows: values of their declared types, in the file's byte order.
class BinarySource {
 public:
  BinarySource(std::string_view body, bool big_endian)
      : p_(reinterpret_cast<const unsigned char*>(body.data())),
        e_(p_ + body.size()),
        swap_(big_endian != (std::endian::native == std::endian::big)) {}

  Read read(PlyType t, double& v) {
    const int n = size_of(t);
    if (e_ - p_ < n) return Read::End;
    unsigned char b[8];
    std::memcpy(b, p_, std::size_t(n));
    p_ += n;
    if (swap_)
      for (int i = 0; i < n / 2; ++i) std::swap(b[i], b[n - 1 - i]);
    v = decode(t, b);
    return Read::Ok;
  }
  bool skip(PlyType t, std::uint64_t n) {
    // n ≤ remaining() was checked by the caller, so n · 8 cannot overflow.
    const std::uint64_t bytes = n * std::uint64_t(size_of(t));
    if (std::uint64_t(e_ - p_) < bytes) return false;
    p_ += bytes;
    return true;
  }
  std::size_t remaining() const { return std::size_t(e_ - p_); }
  static std::uint64_t min_bytes(PlyType t) { return std::uint64_t(size_of(t)); }
  std::string_view last() const { return {}; }

 private:
  template <class T>
  static double as(const unsigned char* b) {
    T x;
    std::memcpy(&x, b, sizeof x);
    return double(x);
  }
  static double decode(PlyType t, const unsigned char* b) {
    switch (t) {
      case PlyType::I8:
        return as<std::int8_t>(b);
      case PlyType::U8:
        return as<std::uint8_t>(b);
      case PlyType::I16:
        return as<std::int16_t>(b);
      case PlyType::U16:
        return as<std::uint16_t>(b);
      case PlyType::I32:
        return as<std::int32_t>(b);
      case PlyType::U32:
        return as<std::uint32_t>(b);
      case PlyType::F32:
        return as<float>(b);
      case PlyType::F64:
        return as<double>(b);
    }
    return 0;
  }

  const unsigned char* p_;
  const unsigned char* e_;
  bool swap_;
};

// Ascii rows: whitespace-separated numbers (rows need not be one a line).
class AsciiSource {
 public:
  explicit AsciiSource(std::string_view body) : t_(body) {}
  Read read(PlyType, double& v) {
    if (!t_.next(last_)) return Read::End;
    return to_double(last_, v) ? Read::Ok : Read::NotANumber;
  }
  bool skip(PlyType, std::uint64_t n) {
    for (std::uint64_t i = 0; i < n; ++i)
      if (!t_.next(last_)) return false;
    return true;
  }
  std::size_t remaining() const { return t_.remaining(); }
  // A number and the blank after it.
  static std::uint64_t min_bytes(PlyType) { return 2; }
  std::string_view last() const { return last_; }

 private:
  Tokens t_;
  std::string_view last_;
};

// Reads one PLY body into the builder.
template <class Source>
class BodyReader {
 public:
  BodyReader(Source& src, GeometryBuilder& b, bool cloud) : src_(src), b_(b), cloud_(cloud) {}

  void element(const PlyElement& e, std::uint64_t vertices) {
    if (e.properties.empty()) return;  // rows of nothing: no bytes to skip, however many
    std::uint64_t min_row = 0;
    for (const PlyProperty& p : e.properties)
      min_row += Source::min_bytes(p.list ? p.count_type : p.type);
    // Enough bytes for every row (a list at its shortest, empty)? Then reserve for them; if not,
    // the rows are read as they come and the data ends in the loop, which says where.
    const bool fits = e.count <= (std::uint64_t(src_.remaining()) + 1) / min_row;
    if (e.name == "vertex")
      read_vertices(e, fits);
    else if (e.name == "face")
      read_faces(e, fits, vertices);
    else
      for (std::uint64_t r = 0; r < e.count; ++r) skip_row(e, r);
  }

 private:
  [[noreturn]] void ends(const PlyElement& e, std::uint64_t row) const {
    throw InputError(fmt::format("'{}' declares {} but the data ends after {}", b_.name(),
                                 count_of(e.count, e.name), row));
  }
  void value(const PlyElement& e, std::uint64_t row, PlyType t, double& v) {
    const Read r = src_.read(t, v);
    if (r == Read::End) ends(e, row);
    if (r == Read::NotANumber)
      throw InputError(fmt::format("'{}': {} {}: '{}' is not a number", b_.name(), e.name, row,
                                   printable(src_.last())));
  }
  // A list's length: a whole number the remaining bytes can hold (each item takes one at least).
  std::uint64_t length(const PlyElement& e, std::uint64_t row, const PlyProperty& p) {
    double c = 0;
    value(e, row, p.count_type, c);
    if (!(c >= 0) || c != std::floor(c))
      throw InputError(fmt::format("'{}': {} {}: list '{}' has length {}", b_.name(), e.name, row,
                                   printable(p.name), c));
    if (c > double(src_.remaining())) ends(e, row);
    return std::uint64_t(c);
  }
  void skip_row(const PlyElement& e, std::uint64_t row) {
    for (const PlyProperty& p : e.properties) {
      const std::uint64_t n = p.list ? length(e, row, p) : 1;
      if (!src_.skip(p.type, n)) ends(e, row);
    }
  }

  void read_vertices(const PlyElement& e, bool fits) {
    // Where each property goes: x y z nx ny nz, or nowhere (-1).
    static constexpr std::string_view kSlots[] = {"x", "y", "z", "nx", "ny", "nz"};
    std::vector<int> slot(e.properties.size(), -1);
    for (std::size_t i = 0; i < e.properties.size(); ++i)
      for (int k = 0; k < (cloud_ ? 6 : 3); ++k)
        if (!e.properties[i].list && e.properties[i].name == kSlots[k]) slot[i] = k;
    const bool normals = cloud_ && has(e, "nx");
    if (fits) b_.reserve(std::size_t(e.count), normals, 0);
    double v[6] = {0, 0, 0, 0, 0, 0};
    for (std::uint64_t r = 0; r < e.count; ++r) {
      for (std::size_t i = 0; i < e.properties.size(); ++i) {
        const PlyProperty& p = e.properties[i];
        if (p.list) {
          if (!src_.skip(p.type, length(e, r, p))) ends(e, r);
        } else if (slot[i] >= 0) {
          value(e, r, p.type, v[slot[i]]);
        } else if (!src_.skip(p.type, 1)) {
          ends(e, r);
        }
      }
      b_.add_vertex(v, normals ? v + 3 : nullptr);
    }
  }

  void read_faces(const PlyElement& e, bool fits, std::uint64_t vertices) {
    if (fits) b_.reserve(0, false, std::size_t(e.count));
    std::vector<std::uint32_t> corners;
    for (std::uint64_t r = 0; r < e.count; ++r) {
      for (const PlyProperty& p : e.properties) {
        if (!p.list || (p.name != "vertex_indices" && p.name != "vertex_index")) {
          const std::uint64_t n = p.list ? length(e, r, p) : 1;
          if (!src_.skip(p.type, n)) ends(e, r);
          continue;
        }
        const std::uint64_t k = length(e, r, p);
        corners.clear();
        for (std::uint64_t c = 0; c < k; ++c) {
          double idx = 0;
          value(e, r, p.type, idx);
          if (!(idx >= 0 && idx < double(vertices)) || idx != std::floor(idx))
            throw InputError(
                fmt::format("'{}': face {} refers to vertex {}, but the vertices "
                            "are 0 to {}",
                            b_.name(), r, idx, vertices - 1));
          corners.push_back(std::uint32_t(idx));
        }
        b_.add_polygon(corners.data(), corners.size(), r);
      }
    }
  }

  static bool has(const PlyElement& e, std::string_view name) {
    for (const PlyProperty& p : e.properties)
      if (!p.list && p.name == name) return true;
    return false;
  }

  Source& src_;
  GeometryBuilder& b_;
  bool cloud_;
};

const PlyElement* find(const PlyHeader& h, std::string_view name) {
  for (const PlyElement& e : h.elements)
    if (e.name == name) return &e;
  return nullptr;
}

}  // namespace

Geometry parse_ply(std::string_view bytes, const std::string& name, const GeometryLimits& limits) {
  const PlyHeader h = parse_ply_header(bytes, name);
  const PlyElement* vertex = find(h, "vertex");
  if (!vertex) throw InputError(fmt::format("'{}' has no vertex element", name));
  if (vertex->count == 0)
    throw InputError(fmt::format("'{}' has no vertices (element vertex 0)", name));
  auto scalar = [&](const PlyElement& e, std::string_view p) {
    for (const PlyProperty& q : e.properties)
      if (q.name == p) return !q.list;
    return false;
  };
  for (const char* p : {"x", "y", "z"})
    if (!scalar(*vertex, p))
      throw InputError(
          fmt::format("'{}': the vertex element has no scalar property '{}'", name, p));
  const int normals = int(scalar(*vertex, "nx")) + scalar(*vertex, "ny") + scalar(*vertex, "nz");
  if (normals != 0 && normals != 3)
    throw InputError(
        fmt::format("'{}': the vertex element has {} of nx, ny, nz: give all three "
                    "or none",
                    name, normals));
  const PlyElement* face = find(h, "face");
  const bool has_faces = face && face->count > 0;
  if (has_faces) {
    const PlyProperty* list = nullptr;
    for (const PlyProperty& p : face->properties)
      if (p.list && (p.name == "vertex_indices" || p.name == "vertex_index")) list = &p;
    if (!list)
      throw InputError(
          fmt::format("'{}': the face element has no list property vertex_indices", name));
    if (list->type == PlyType::F32 || list->type == PlyType::F64)
      throw InputError(fmt::format(
          "'{}': the face element's vertex indices are floating point: they must be integers",
          name));
  }
  GeometryBuilder b(name, limits);
  b.check_declared(vertex->count, has_faces ? face->count : 0);
  const std::string_view body = bytes.substr(h.body);
  auto run = [&](auto& src) {
    BodyReader reader(src, b, !has_faces);
    for (const PlyElement& e : h.elements) reader.element(e, vertex->count);
  };
  if (h.format == PlyFormat::Ascii) {
    AsciiSource src(body);
    run(src);
  } else {
    BinarySource src(body, h.format == PlyFormat::BinaryBigEndian);
    run(src);
  }
  return b.finish(has_faces);
}

}  // namespace bbn::io::detail
