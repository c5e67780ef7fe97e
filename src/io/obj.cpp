// Wavefront OBJ, the geometry only: "v x y z [w | r g b]" and "f a b c …" whose corners are
// "i", "i/t", "i//n" or "i/t/n", 1-based, negative counting back from the last vertex read;
// polygons fan-triangulated. Every other line (vt, vn, g, o, s, usemtl, mtllib, l, p, …) is
// ignored. A file with vertices and no faces is a point cloud (without normals: OBJ's vn belong
// to face corners, not to vertices).
#include <fmt/format.h>

#include <vector>

#include "bbn/core/error.hpp"
#include "geometry_parse.hpp"

namespace bbn::io::detail {

Geometry parse_obj(std::string_view bytes, const std::string& name, const GeometryLimits& limits) {
  GeometryBuilder b(name, limits, 1);
  Lines lines(bytes);
  std::string_view line, tok;
  std::vector<std::uint32_t> corners;
  std::uint64_t faces = 0;
  while (lines.next(line)) {
    Tokens t(line);
    t.next(tok);
    if (tok == "v") {
      double p[3];
      for (int k = 0; k < 3; ++k) {
        if (!t.next(tok))
          throw InputError(fmt::format("'{}' line {}: a vertex has {} coordinate{}, expected 3",
                                       name, lines.number(), k, k == 1 ? "" : "s"));
        if (!to_double(tok, p[k]))
          throw InputError(fmt::format("'{}' line {}: '{}' is not a number", name, lines.number(),
                                       printable(tok)));
      }
      b.add_vertex(p, nullptr, lines.number());
    } else if (tok == "f") {
      corners.clear();
      const std::int64_t nv = std::int64_t(b.vertex_count());
      while (t.next(tok)) {
        // The vertex index is what comes before the first '/'.
        const std::string_view v = tok.substr(0, tok.find('/'));
        std::int64_t i = 0;
        if (!to_int(v, i) || i == 0)
          throw InputError(
              fmt::format("'{}' line {}: '{}' is not a vertex index (1, 2, … or -1, "
                          "-2, … from the last)",
                          name, lines.number(), printable(tok)));
        // Only vertices read so far may be named: negative indices count back from the last.
        const std::int64_t at = i > 0 ? i - 1 : nv + i;
        if (at < 0 || at >= nv)
          throw InputError(
              fmt::format("'{}' line {}: face corner {} names a vertex that does not "
                          "exist: {} vertices precede it",
                          name, lines.number(), i, nv));
        corners.push_back(std::uint32_t(at));
      }
      b.add_polygon(corners.data(), corners.size(), faces++, lines.number());
      if (faces > limits.max_faces)
        throw InputError(fmt::format("'{}' line {}: more than {} faces, over the limit", name,
                                     lines.number(), limits.max_faces));
    }
  }
  return b.finish(faces > 0);
}

}  // namespace bbn::io::detail
