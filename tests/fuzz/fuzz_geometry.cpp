// libFuzzer target: the geometry readers (bbn::io::parse_geometry: OFF, PLY, OBJ, XYZ, PWN).
//
// The input's first byte picks the file name's extension (its value mod 6: .off .ply .obj .xyz
// .pwn, or none, where only the magic decides; the seeds use the digits '0'…'5'), the rest is the
// file. Contract checked: any bytes either parse into a consistent mesh or point cloud or throw
// bbn::InputError. A crash, a sanitizer report, any other exception (std::bad_alloc included:
// counts must be checked before allocating) or a broken invariant (trapped below) is a finding.
// What parses must survive bbn's own writers (mesh_off, mesh_ply, points_ply) bit for bit.
// A first byte >= 128 fuzzes io::make_geometry instead (the arrays the Python module passes: its
// second byte picks a mesh or a cloud with or without normals, then the bytes are the doubles and
// the triangle indices), under the same contract.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

#include "bbn/core/error.hpp"
#include "bbn/io/geometry.hpp"

namespace {

void check(bool ok, const char* what) {
  if (ok) return;
  std::fprintf(stderr, "fuzz_geometry: invariant broken: %s\n", what);
  __builtin_trap();
}

bool all_finite(const std::vector<double>& v) {
  for (double x : v)
    if (!std::isfinite(x)) return false;
  return true;
}

template <class T>
bool same_bits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() &&
         (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

bbn::io::Geometry reparse(const std::string& bytes, const std::string& name) {
  try {
    return bbn::io::parse_geometry(bytes, name);
  } catch (const bbn::InputError& e) {
    std::fprintf(stderr, "fuzz_geometry: bbn's own %s rejected: %s\n", name.c_str(), e.what());
    __builtin_trap();
  }
}

void check_mesh(const bbn::io::Geometry& g) {
  const bbn::TriangleMesh& m = g.mesh;
  check(g.cloud.empty(), "a mesh has no cloud");
  check(m.positions.size() % 3 == 0 && m.vertex_count() > 0, "vertices");
  check(m.triangles.size() % 3 == 0 && m.triangle_count() > 0, "triangles");
  check(all_finite(m.positions), "finite positions");
  for (std::size_t t = 0; t < m.triangle_count(); ++t) {
    const std::uint32_t* v = &m.triangles[3 * t];
    check(v[0] < m.vertex_count() && v[1] < m.vertex_count() && v[2] < m.vertex_count(),
          "indices in range");
    check(v[0] != v[1] && v[1] != v[2] && v[0] != v[2], "no repeated corner");
  }
  check(std::isfinite(m.area()) && m.area() > 0, "finite positive area");
  for (const auto& [bytes, name] :
       {std::pair{bbn::io::mesh_off(m), std::string("rt.off")},
        std::pair{bbn::io::mesh_ply(m), std::string("rt.ply")},
        std::pair{bbn::io::mesh_ply(m, true), std::string("rta.ply")}}) {
    const bbn::io::Geometry r = reparse(bytes, name);
    check(r.kind == bbn::io::GeometryKind::Mesh, "a written mesh reads as a mesh");
    check(same_bits(r.mesh.positions, m.positions), "written positions read back bit for bit");
    check(same_bits(r.mesh.triangles, m.triangles), "written triangles read back");
    check(r.dropped == 0 && r.polygons == 0, "a written mesh has nothing to repair");
  }
}

void check_cloud(const bbn::io::Geometry& g) {
  const bbn::PointCloud& c = g.cloud;
  check(g.mesh.positions.empty() && g.mesh.triangles.empty(), "a cloud has no mesh");
  check(c.positions.size() % 3 == 0 && c.size() > 0, "points");
  check(all_finite(c.positions), "finite positions");
  check(c.normals.empty() || c.normals.size() == c.positions.size(), "one normal a point");
  for (std::size_t i = 0; i < c.normals.size(); i += 3) {
    const double len = std::hypot(c.normals[i], c.normals[i + 1], c.normals[i + 2]);
    check(std::abs(len - 1) < 1e-12, "unit normals");
  }
  const double* n = c.has_normals() ? c.normals.data() : nullptr;
  for (const bool ascii : {false, true}) {
    const bbn::io::Geometry r =
        reparse(bbn::io::points_ply(c.positions.data(), n, c.size(), ascii), "rt.ply");
    check(r.kind == bbn::io::GeometryKind::PointCloud, "written points read as a cloud");
    check(same_bits(r.cloud.positions, c.positions), "written points read back bit for bit");
    check(same_bits(r.cloud.normals, c.normals), "written normals read back bit for bit");
  }
}

}  // namespace

// make_geometry on arrays cut from the bytes: mode 0 a mesh (n vertices, then the triangles'
// indices, each taken mod n + 1 so that out-of-range ones occur but not only those), 1 a cloud
// without normals, 2 a cloud with normals.
bbn::io::Geometry from_arrays(const std::uint8_t* data, std::size_t size) {
  if (size < 2) throw bbn::InputError("too short");
  const int mode = data[0] % 3;
  const std::size_t n = 1 + data[1] % 32;
  data += 2, size -= 2;
  const std::size_t doubles = n * 3 * (mode == 2 ? 2 : 1);
  std::vector<double> v(doubles);
  const std::size_t have = std::min(size, doubles * sizeof(double));
  if (have) std::memcpy(v.data(), data, have);
  data += have, size -= have;
  if (mode == 0) {
    std::vector<std::uint32_t> t(size / 4 / 3 * 3);
    for (std::size_t i = 0; i < t.size(); ++i) {
      std::uint32_t x = 0;
      std::memcpy(&x, data + 4 * i, 4);
      t[i] = x % std::uint32_t(n + 1);
    }
    return bbn::io::make_geometry(v.data(), n, nullptr, t.data(), t.size() / 3, "fuzz");
  }
  return bbn::io::make_geometry(v.data(), n, mode == 2 ? v.data() + 3 * n : nullptr, nullptr, 0,
                                "fuzz");
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  if (data[0] >= 128) {
    bbn::io::Geometry g;
    try {
      g = from_arrays(data + 1, size - 1);
    } catch (const bbn::InputError&) {
      return 0;
    }
    if (g.kind == bbn::io::GeometryKind::Mesh)
      check_mesh(g);
    else
      check_cloud(g);
    return 0;
  }
  static const char* const kNames[] = {"fuzz.off", "fuzz.ply", "fuzz.obj",
                                       "fuzz.xyz", "fuzz.pwn", "fuzz"};
  const std::string name = kNames[data[0] % 6];
  const std::string_view bytes(reinterpret_cast<const char*>(data) + 1, size - 1);
  bbn::io::Geometry g;
  try {
    g = bbn::io::parse_geometry(bytes, name);
  } catch (const bbn::InputError&) {
    return 0;  // rejected cleanly
  }
  if (g.kind == bbn::io::GeometryKind::Mesh)
    check_mesh(g);
  else
    check_cloud(g);
  return 0;
}
