// parse_geometry / read_geometry: the format from the magic (PLY, OFF) or else the extension, then
// the format's reader (src/io/ply.cpp, off.cpp, obj.cpp, xyz.cpp).
#include "bbn/io/geometry.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <filesystem>

#include "bbn/core/error.hpp"
#include "bbn/io/file.hpp"
#include "geometry_parse.hpp"

namespace bbn::io {

namespace {

enum class Format { None, Off, Ply, Obj, Xyz };

Format by_extension(const std::string& name) {
  std::string ext = std::filesystem::path(name).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return char(std::tolower(c)); });
  if (ext == ".off") return Format::Off;
  if (ext == ".ply") return Format::Ply;
  if (ext == ".obj") return Format::Obj;
  if (ext == ".xyz" || ext == ".pwn") return Format::Xyz;
  return Format::None;
}

// PLY starts with the line "ply"; OFF with its keyword as the first word (after comments).
Format by_magic(std::string_view b) {
  if (b.substr(0, 4) == "ply\n" || b.substr(0, 5) == "ply\r\n") return Format::Ply;
  detail::Lines lines(b.substr(0, 4096));
  std::string_view line, word;
  if (lines.next(line) && detail::Tokens(line).next(word) && detail::is_off_keyword(word))
    return Format::Off;
  return Format::None;
}

}  // namespace

const char* geometry_extensions() {
  return ".off, .ply, .obj, .xyz, .pwn";
}

Geometry parse_geometry(std::string_view bytes, const std::string& name,
                        const GeometryLimits& limits) {
  if (bytes.empty()) throw InputError(fmt::format("'{}' is empty (0 bytes)", name));
  if (bytes.substr(0, 3) == "\xef\xbb\xbf") bytes.remove_prefix(3);  // UTF-8 byte-order mark
  if (std::all_of(bytes.begin(), bytes.end(), detail::is_space))
    throw InputError(fmt::format("'{}' is empty (only blanks)", name));
  Format f = by_magic(bytes);
  const Format ext = by_extension(name);
  if (f == Format::None) f = ext;
  if (f == Format::None)
    throw InputError(fmt::format("'{}': unknown geometry format: give a file ending in {}", name,
                                 geometry_extensions()));
  // A .ply that does not start with "ply" is refused by the PLY reader, with that message.
  if (ext == Format::Ply) f = Format::Ply;
  switch (f) {
    case Format::Off:
      return detail::parse_off(bytes, name, limits);
    case Format::Ply:
      return detail::parse_ply(bytes, name, limits);
    case Format::Obj:
      return detail::parse_obj(bytes, name, limits);
    case Format::Xyz:
    case Format::None:
      break;
  }
  return detail::parse_xyz(bytes, name, limits);
}

Geometry make_geometry(const double* positions, std::size_t n, const double* normals,
                       const std::uint32_t* triangles, std::size_t faces, const std::string& name,
                       const GeometryLimits& limits) {
  detail::GeometryBuilder b(name, limits);
  b.check_declared(n, faces);
  b.reserve(n, normals && !triangles, faces);
  for (std::size_t i = 0; i < n; ++i)
    b.add_vertex(&positions[3 * i], normals && !triangles ? &normals[3 * i] : nullptr);
  for (std::size_t f = 0; f < faces; ++f) {
    const std::uint32_t* c = &triangles[3 * f];
    for (int k = 0; k < 3; ++k)
      if (c[k] >= n)
        throw InputError(fmt::format("'{}': face {} names vertex {}, but there are {} vertices",
                                     name, f, c[k], n));
    b.add_polygon(c, 3, f);
  }
  return b.finish(triangles != nullptr);
}

Geometry read_geometry(const std::string& path, const GeometryLimits& limits) {
  return parse_geometry(read_input(path, "geometry file"), path, limits);
}

}  // namespace bbn::io
