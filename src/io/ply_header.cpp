// The PLY header (Turk's format, as CGAL, MeshLab and Open3D write it): "ply", a format line,
// then elements, each with its count and properties (scalars, or lists with an integer length
// type), up to "end_header". One parser for meshes and point clouds; the body is read in ply.cpp.
#include <fmt/format.h>

#include <utility>

#include "bbn/core/error.hpp"
#include "geometry_parse.hpp"

namespace bbn::io::detail {

namespace {

bool ply_type(std::string_view t, PlyType& out) {
  static constexpr std::pair<std::string_view, PlyType> kNames[] = {
      {"char", PlyType::I8},    {"int8", PlyType::I8},     {"uchar", PlyType::U8},
      {"uint8", PlyType::U8},   {"short", PlyType::I16},   {"int16", PlyType::I16},
      {"ushort", PlyType::U16}, {"uint16", PlyType::U16},  {"int", PlyType::I32},
      {"int32", PlyType::I32},  {"uint", PlyType::U32},    {"uint32", PlyType::U32},
      {"float", PlyType::F32},  {"float32", PlyType::F32}, {"double", PlyType::F64},
      {"float64", PlyType::F64}};
  for (const auto& [n, ty] : kNames)
    if (t == n) return out = ty, true;
  return false;
}

bool is_integer(PlyType t) {
  return t != PlyType::F32 && t != PlyType::F64;
}

}  // namespace

PlyHeader parse_ply_header(std::string_view bytes, const std::string& name) {
  PlyHeader h;
  std::size_t pos = 0, lineno = 0;
  bool have_format = false;
  // The header's lines: '\n' or "\r\n" ended; blanks around the words ignored.
  auto next_line = [&](std::string_view& line) {
    if (pos >= bytes.size()) return false;
    const std::size_t nl = bytes.find('\n', pos);
    if (nl == std::string_view::npos) return false;  // a header line must end
    line = bytes.substr(pos, nl - pos);
    pos = nl + 1;
    ++lineno;
    return true;
  };
  auto bad = [&](const std::string& what) {
    return InputError(fmt::format("'{}' PLY header line {}: {}", name, lineno, what));
  };
  std::string_view line;
  if (!next_line(line) || (line != "ply" && line != "ply\r"))
    throw InputError(fmt::format("'{}' does not start with a 'ply' line: not a PLY file", name));
  while (true) {
    if (!next_line(line))
      throw InputError(fmt::format("'{}': the PLY header has no end_header line", name));
    Tokens t(line);
    std::string_view w[5], extra;
    int n = 0;
    while (n < 5 && t.next(w[n])) ++n;
    if (n == 0) continue;
    if (w[0] == "comment" || w[0] == "obj_info") continue;
    const bool more = t.next(extra);
    if (w[0] == "end_header") {
      if (!have_format) throw bad("end_header before any format line");
      break;
    }
    if (w[0] == "format") {
      if (n != 3 || more) throw bad("expected 'format ascii|binary_little_endian 1.0'");
      if (w[1] == "ascii")
        h.format = PlyFormat::Ascii;
      else if (w[1] == "binary_little_endian")
        h.format = PlyFormat::BinaryLittleEndian;
      else if (w[1] == "binary_big_endian")
        h.format = PlyFormat::BinaryBigEndian;
      else
        throw bad(
            fmt::format("unknown format '{}': ascii, binary_little_endian or "
                        "binary_big_endian",
                        printable(w[1])));
      have_format = true;
    } else if (w[0] == "element") {
      PlyElement e;
      if (n != 3 || more || !to_uint(w[2], e.count))
        throw bad(fmt::format("'{}': expected 'element NAME COUNT'", printable(line)));
      e.name = std::string(w[1]);
      for (const PlyElement& o : h.elements)
        if (o.name == e.name) throw bad(fmt::format("a second '{}' element", printable(w[1])));
      h.elements.push_back(std::move(e));
    } else if (w[0] == "property") {
      if (h.elements.empty()) throw bad("a property before any element");
      PlyProperty p;
      if (n >= 2 && w[1] == "list") {
        if (n != 5 || more || !ply_type(w[2], p.count_type) || !ply_type(w[3], p.type))
          throw bad(
              fmt::format("'{}': expected 'property list COUNT_TYPE TYPE NAME'", printable(line)));
        if (!is_integer(p.count_type))
          throw bad(fmt::format("a list's length type must be an integer type, not '{}'", w[2]));
        p.list = true;
        p.name = std::string(w[4]);
      } else {
        if (n != 3 || more || !ply_type(w[1], p.type))
          throw bad(
              fmt::format("'{}': expected 'property TYPE NAME' (TYPE: char, uchar, short, "
                          "ushort, int, uint, float, double)",
                          printable(line)));
        p.name = std::string(w[2]);
      }
      auto& props = h.elements.back().properties;
      for (const PlyProperty& o : props)
        if (o.name == p.name)
          throw bad(fmt::format("element '{}' names property '{}' twice",
                                printable(h.elements.back().name), printable(p.name)));
      props.push_back(std::move(p));
    } else {
      throw bad(fmt::format("unexpected '{}'", printable(w[0])));
    }
  }
  h.body = pos;
  return h;
}

}  // namespace bbn::io::detail
