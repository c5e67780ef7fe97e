// Writing oriented points (PLY, CSV) and triangle meshes (OFF, PLY). Text numbers use the
// shortest form that reads back to the same double (fmt's "{}", at most 17 significant digits);
// binary PLY holds the doubles' own bytes, little-endian. What bbn writes, parse_geometry reads
// back bit for bit.
#include <fmt/format.h>

#include <bit>
#include <cstdint>
#include <cstring>
#include <iterator>
#include <utility>

#include "bbn/io/geometry.hpp"

namespace bbn::io {

namespace {

template <class T>
void put_le(std::string& out, T v) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, &v, sizeof v);
  if constexpr (std::endian::native == std::endian::big)
    for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
  out.append(reinterpret_cast<const char*>(b), sizeof b);
}

const char* format_line(bool ascii) {
  return ascii ? "format ascii 1.0\n" : "format binary_little_endian 1.0\n";
}

}  // namespace

std::string points_ply(const double* positions, const double* normals, std::size_t n, bool ascii) {
  std::string out = "ply\n";
  out += format_line(ascii);
  out += "comment written by bbn\n";
  out += fmt::format("element vertex {}\n", n);
  out += "property double x\nproperty double y\nproperty double z\n";
  if (normals) out += "property double nx\nproperty double ny\nproperty double nz\n";
  out += "end_header\n";
  const int cols = normals ? 6 : 3;
  if (!ascii) out.reserve(out.size() + n * std::size_t(cols) * 8);
  fmt::memory_buffer b;
  for (std::size_t i = 0; i < n; ++i) {
    const double row[6] = {positions[3 * i],
                           positions[3 * i + 1],
                           positions[3 * i + 2],
                           normals ? normals[3 * i] : 0,
                           normals ? normals[3 * i + 1] : 0,
                           normals ? normals[3 * i + 2] : 0};
    for (int k = 0; k < cols; ++k) {
      if (ascii)
        fmt::format_to(std::back_inserter(b), "{}{}", k ? " " : "", row[k]);
      else
        put_le(out, row[k]);
    }
    if (ascii) b.push_back('\n');
  }
  if (ascii) out.append(b.data(), b.size());
  return out;
}

std::string points_csv(const double* positions, const double* normals, std::size_t n) {
  fmt::memory_buffer b;
  fmt::format_to(std::back_inserter(b), "{}\n", normals ? "x,y,z,nx,ny,nz" : "x,y,z");
  for (std::size_t i = 0; i < n; ++i) {
    const double* p = positions + 3 * i;
    fmt::format_to(std::back_inserter(b), "{},{},{}", p[0], p[1], p[2]);
    if (normals) {
      const double* q = normals + 3 * i;
      fmt::format_to(std::back_inserter(b), ",{},{},{}", q[0], q[1], q[2]);
    }
    b.push_back('\n');
  }
  return fmt::to_string(b);
}

// The body OFF and ASCII PLY share: a line per vertex, then "3 i j k" per triangle.
static void append_ascii_mesh(fmt::memory_buffer& b, const TriangleMesh& mesh) {
  for (std::size_t i = 0; i < mesh.vertex_count(); ++i) {
    const double* p = mesh.vertex(i);
    fmt::format_to(std::back_inserter(b), "{} {} {}\n", p[0], p[1], p[2]);
  }
  for (std::size_t t = 0; t < mesh.triangle_count(); ++t) {
    const std::uint32_t* v = &mesh.triangles[3 * t];
    fmt::format_to(std::back_inserter(b), "3 {} {} {}\n", v[0], v[1], v[2]);
  }
}

std::string mesh_off(const TriangleMesh& mesh) {
  fmt::memory_buffer b;
  fmt::format_to(std::back_inserter(b), "OFF\n{} {} 0\n", mesh.vertex_count(),
                 mesh.triangle_count());
  append_ascii_mesh(b, mesh);
  return fmt::to_string(b);
}

std::string mesh_ply(const TriangleMesh& mesh, bool ascii) {
  // Indices as "int", which every PLY reader takes, unless a mesh has more than 2³¹ − 1 vertices.
  const bool wide = mesh.vertex_count() > 0x7fffffffu;
  std::string out = "ply\n";
  out += format_line(ascii);
  out += "comment written by bbn\n";
  out += fmt::format("element vertex {}\n", mesh.vertex_count());
  out += "property double x\nproperty double y\nproperty double z\n";
  out += fmt::format("element face {}\n", mesh.triangle_count());
  out += wide ? "property list uchar uint vertex_indices\n"
              : "property list uchar int vertex_indices\n";
  out += "end_header\n";
  if (ascii) {
    fmt::memory_buffer b;
    append_ascii_mesh(b, mesh);
    out.append(b.data(), b.size());
    return out;
  }
  out.reserve(out.size() + mesh.positions.size() * 8 + mesh.triangle_count() * 13);
  for (double x : mesh.positions) put_le(out, x);
  for (std::size_t t = 0; t < mesh.triangle_count(); ++t) {
    out.push_back(char(3));
    for (int k = 0; k < 3; ++k) put_le(out, mesh.triangles[3 * t + std::size_t(k)]);
  }
  return out;
}

}  // namespace bbn::io
