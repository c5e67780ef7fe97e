// XYZ and PWN point clouds: one point a line, "x y z" or "x y z nx ny nz" (CGAL's kitten.xyz and
// oni.pwn), '#' comments and blank lines skipped. The first point's line sets the column count
// for the file: a mix would pair positions with the wrong normals, so it is refused.
#include <fmt/format.h>

#include "bbn/core/error.hpp"
#include "geometry_parse.hpp"

namespace bbn::io::detail {

Geometry parse_xyz(std::string_view bytes, const std::string& name, const GeometryLimits& limits) {
  GeometryBuilder b(name, limits);
  Lines lines(bytes);
  std::string_view line, tok;
  int columns = 0;
  std::size_t first_line = 0;
  while (lines.next(line)) {
    Tokens t(line);
    double v[6];
    int n = 0;
    while (t.next(tok)) {
      if (n == 6)
        throw InputError(
            fmt::format("'{}' line {}: more than 6 numbers: expected x y z or x y z "
                        "nx ny nz",
                        name, lines.number()));
      if (!to_double(tok, v[n]))
        throw InputError(fmt::format("'{}' line {}: '{}' is not a number", name, lines.number(),
                                     printable(tok)));
      ++n;
    }
    if (n != 3 && n != 6)
      throw InputError(fmt::format("'{}' line {}: {} number{}: expected x y z or x y z nx ny nz",
                                   name, lines.number(), n, n == 1 ? "" : "s"));
    if (columns == 0) {
      columns = n;
      first_line = lines.number();
    } else if (n != columns) {
      throw InputError(
          fmt::format("'{}' line {}: {} numbers, but line {} (the first point) has "
                      "{}: every line must have the same columns",
                      name, lines.number(), n, first_line, columns));
    }
    b.add_vertex(v, n == 6 ? v + 3 : nullptr, lines.number());
  }
  return b.finish(false);
}

}  // namespace bbn::io::detail
