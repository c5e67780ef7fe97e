// OFF (Geomview's Object File Format, as CGAL and MeshLab write it): a keyword line
// ([ST][C][N]OFF), the counts "V F E", V vertex lines "x y z [nx ny nz] [colour] [s t]", F face
// lines "k i0 … i(k-1) [colour]". Line based, '#' comments anywhere; the columns after the ones
// read (colours, texture coordinates) are ignored. Polygons are fan-triangulated by the builder.
#include <fmt/format.h>

#include <vector>

#include "bbn/core/error.hpp"
#include "geometry_parse.hpp"

namespace bbn::io::detail {

Geometry parse_off(std::string_view bytes, const std::string& name, const GeometryLimits& limits) {
  Lines lines(bytes);
  std::string_view line, tok;
  if (!lines.next(line))
    throw InputError(fmt::format("'{}' holds no OFF header (only blanks or comments)", name));
  Tokens head(line);
  head.next(tok);
  if (!is_off_keyword(tok))
    throw InputError(
        fmt::format("'{}' line {}: '{}' is not an OFF keyword: the first line must "
                    "be OFF (or COFF, NOFF, CNOFF, STOFF)",
                    name, lines.number(), printable(tok)));
  const std::string_view prefix = tok.substr(0, tok.size() - 3);
  if (prefix.find('4') != std::string_view::npos || prefix.find('n') != std::string_view::npos)
    throw InputError(fmt::format(
        "'{}': {} (4-D or n-D vertices) is not supported: bbn reads 3-D OFF files", name, tok));
  const bool has_normals = prefix.find('N') != std::string_view::npos;
  const int columns = has_normals ? 6 : 3;

  // The counts follow the keyword on its line or on the next line holding something.
  std::vector<std::string_view> counts;
  while (head.next(tok)) counts.push_back(tok);
  if (!counts.empty() && counts[0] == "BINARY")
    throw InputError(
        fmt::format("'{}': binary OFF is not supported: write it as text OFF or PLY", name));
  if (counts.empty() && lines.next(line)) {
    Tokens t(line);
    while (t.next(tok)) counts.push_back(tok);
  }
  std::uint64_t nv = 0, nf = 0;
  if (counts.size() < 2 || !to_uint(counts[0], nv) || !to_uint(counts[1], nf))
    throw InputError(
        fmt::format("'{}' line {}: expected the counts 'vertices faces edges' after "
                    "the OFF keyword",
                    name, lines.number()));
  if (nv == 0) throw InputError(fmt::format("'{}' has no vertices (its counts say 0)", name));
  GeometryBuilder b(name, limits);
  b.check_declared(nv, nf);
  // A vertex line takes at least 2 bytes a number ("0 0 0\n"), a face line 8 ("3 0 1 2\n"): when
  // the bytes left cannot hold the counts, nothing is reserved and the loops below stop where the
  // data ends, with that count in the message.
  // (In doubles: the limits may be raised to where the byte count overflows.)
  const double need = double(nv) * 2 * columns + double(nf) * 8;
  if (need <= double(lines.remaining()) + 1) b.reserve(std::size_t(nv), has_normals && nf == 0, nf);

  for (std::uint64_t i = 0; i < nv; ++i) {
    if (!lines.next(line))
      throw InputError(fmt::format("'{}' declares {} but the data ends after {}", name,
                                   count_of(nv, "vertex"), i));
    Tokens t(line);
    double v[6];
    for (int k = 0; k < columns; ++k) {
      if (!t.next(tok))
        throw InputError(fmt::format("'{}' line {}: vertex {} has {} number{}, expected {}", name,
                                     lines.number(), i, k, k == 1 ? "" : "s", columns));
      if (!to_double(tok, v[k]))
        throw InputError(fmt::format("'{}' line {}: vertex {}: '{}' is not a number", name,
                                     lines.number(), i, printable(tok)));
    }
    b.add_vertex(v, has_normals && nf == 0 ? v + 3 : nullptr, lines.number());
  }

  std::vector<std::uint32_t> corners;
  for (std::uint64_t f = 0; f < nf; ++f) {
    if (!lines.next(line))
      throw InputError(fmt::format("'{}' declares {} but the data ends after {}", name,
                                   count_of(nf, "face"), f));
    Tokens t(line);
    std::uint64_t k = 0;
    t.next(tok);
    if (!to_uint(tok, k))
      throw InputError(fmt::format("'{}' line {}: face {}: '{}' is not a corner count", name,
                                   lines.number(), f, printable(tok)));
    corners.clear();
    for (std::uint64_t c = 0; c < k; ++c) {
      std::uint64_t idx = 0;
      if (!t.next(tok))
        throw InputError(fmt::format("'{}' line {}: face {} has {} corners but lists {}", name,
                                     lines.number(), f, k, c));
      if (!to_uint(tok, idx) || idx >= nv)
        throw InputError(
            fmt::format("'{}' line {}: face {} refers to vertex '{}', but the "
                        "vertices are 0 to {}",
                        name, lines.number(), f, printable(tok), nv - 1));
      corners.push_back(std::uint32_t(idx));
    }
    b.add_polygon(corners.data(), corners.size(), f, lines.number());
  }
  return b.finish(nf > 0);
}

}  // namespace bbn::io::detail
