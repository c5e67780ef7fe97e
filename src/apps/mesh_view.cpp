// Ray casting a mesh from a pinhole camera (Embree): frames with depth, eye-space normals and
// Lambert shading, s′ = raycast(s), visibility, silhouette and crease lines. See
// include/bbn/apps/mesh_view.hpp and docs/ARCHITECTURE.md, "Ray casting a mesh (mesh_view)".
#include "bbn/apps/mesh_view.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <fmt/format.h>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "bbn/core/error.hpp"
#include "embree_scene.hpp"
#include "vec3.hpp"

namespace bbn {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

using namespace detail::vec;

/// The lighting model (ShadingModel): ambient + (1 − ambient)·max(0, n·l), n the eye-space
/// shading normal, l the unit light direction.
double lambert(const ShadingModel& m, const Vec3& n_eye, const Vec3& light) {
  return m.ambient + (1 - m.ambient) * std::max(0.0, dot(n_eye, light));
}

/// Rodrigues: v turned by `rad` about the unit `axis` (right-hand rule).
Vec3 rotate(const Vec3& v, const Vec3& axis, double rad) {
  const double c = std::cos(rad), s = std::sin(rad);
  const Vec3 k = cross(axis, v);
  const double kv = dot(axis, v) * (1 - c);
  return {v[0] * c + k[0] * s + axis[0] * kv, v[1] * c + k[1] * s + axis[1] * kv,
          v[2] * c + k[2] * s + axis[2] * kv};
}

/// The ray through the screen point (px, py), not normalised: its `forward` component is 1, so
/// that a hit's distance along it is the hit's depth. The same rays for render and cast.
Vec3 pixel_ray(const PinholeCamera& cam, double px, double py) {
  const double a = (px - 0.5 * cam.width) / cam.focal_px,
               b = -(py - 0.5 * cam.height) / cam.focal_px;
  return {cam.forward[0] + a * cam.right[0] + b * cam.up[0],
          cam.forward[1] + a * cam.right[1] + b * cam.up[1],
          cam.forward[2] + a * cam.right[2] + b * cam.up[2]};
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// The camera.

Vec3 PinholeCamera::project(const Vec3& p) const {
  const Vec3 q = sub(p, eye);
  const double depth = dot(q, forward);
  if (!(depth > 0)) return {0, 0, depth};
  return {0.5 * width + focal_px * dot(q, right) / depth,
          0.5 * height - focal_px * dot(q, up) / depth, depth};
}

Vec3 PinholeCamera::ray(double px, double py) const {
  return normalized(pixel_ray(*this, px, py));
}

Vec3 PinholeCamera::to_eye(const Vec3& d) const {
  return {dot(d, right), dot(d, up), -dot(d, forward)};
}

// ---------------------------------------------------------------------------------------------
// The scene.

struct MeshScene::Impl {
  TriangleMesh mesh;
  Vec3 centre{0, 0, 0};
  double radius = 0, crease_deg = 40;
  std::vector<double> face_normals;   ///< 3 per triangle, unit (0 for a degenerate one)
  std::vector<float> corner_normals;  ///< 9 per triangle: the smoothed normals of its corners
  std::unique_ptr<detail::EmbreeScene> scene;

  /// The eye relative to the centre (Embree's frame).
  Vec3 origin(const PinholeCamera& cam) const { return sub(cam.eye, centre); }
  /// The shading normal at barycentric (u, v) of triangle t hit along direction d: the
  /// interpolated corner normals, normalised, flipped with the face when the face looks away
  /// from d (two-sided).
  Vec3 shading_normal(std::size_t t, double u, double v, const Vec3& d) const {
    const float* cn = &corner_normals[9 * t];
    const double a = 1 - u - v;
    Vec3 n = normalized({a * cn[0] + u * cn[3] + v * cn[6], a * cn[1] + u * cn[4] + v * cn[7],
                         a * cn[2] + u * cn[5] + v * cn[8]});
    if (dot(at(&face_normals[3 * t]), d) > 0) n = scale(n, -1);
    return n;
  }
};

namespace {

void validate(const TriangleMesh& m, double crease) {
  if (m.empty()) throw InputError("mesh view: the mesh has no triangles");
  if (m.triangles.size() % 3 != 0 || m.positions.size() % 3 != 0)
    throw InputError("mesh view: the mesh's arrays are not triples");
  for (std::size_t i = 0; i < m.triangles.size(); ++i)
    if (m.triangles[i] >= m.vertex_count())
      throw InputError(fmt::format("mesh view: triangle {} refers to vertex {} of {}", i / 3,
                                   m.triangles[i], m.vertex_count()));
  for (std::size_t i = 0; i < m.positions.size(); ++i)
    if (!std::isfinite(m.positions[i]))
      throw InputError(fmt::format("mesh view: vertex {} has a non-finite coordinate", i / 3));
  if (!(crease >= 0 && crease <= 180))
    throw InputError(fmt::format("mesh view: crease angle {} is outside [0, 180] degrees", crease));
  if (!(m.area() > 0)) throw InputError("mesh view: the mesh has zero area");
}

/// Corner normals: per corner, the area-weighted sum of the face normals around its vertex
/// within the crease angle of the corner's face (the face itself always), normalised.
std::vector<float> corner_normals(const TriangleMesh& m, const std::vector<double>& unit,
                                  double crease_deg) {
  const std::size_t nt = m.triangle_count(), nv = m.vertex_count();
  std::vector<double> weighted(3 * nt);  // cross products: 2·area·n
  for (std::size_t t = 0; t < nt; ++t) {
    const Vec3 a = at(m.vertex(m.triangles[3 * t])), b = at(m.vertex(m.triangles[3 * t + 1])),
               c = at(m.vertex(m.triangles[3 * t + 2]));
    const Vec3 n = cross(sub(b, a), sub(c, a));
    for (int k = 0; k < 3; ++k) weighted[3 * t + k] = n[k];
  }
  // Faces around each vertex (CSR), in triangle order: sums in a fixed order.
  std::vector<std::size_t> start(nv + 1, 0);
  for (std::uint32_t v : m.triangles) ++start[v + 1];
  for (std::size_t v = 0; v < nv; ++v) start[v + 1] += start[v];
  std::vector<std::uint32_t> faces(m.triangles.size());
  std::vector<std::size_t> fill(start.begin(), start.end() - 1);
  for (std::size_t i = 0; i < m.triangles.size(); ++i)
    faces[fill[m.triangles[i]]++] = std::uint32_t(i / 3);
  const double cos_crease = std::cos(crease_deg * std::numbers::pi / 180) - 1e-12;
  std::vector<float> out(9 * nt);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, nt), [&](const auto& r) {
    for (std::size_t t = r.begin(); t < r.end(); ++t) {
      const Vec3 nt_unit = at(&unit[3 * t]);
      for (int k = 0; k < 3; ++k) {
        const std::uint32_t v = m.triangles[3 * t + k];
        Vec3 sum{0, 0, 0};
        for (std::size_t i = start[v]; i < start[v + 1]; ++i) {
          const std::uint32_t f = faces[i];
          if (f != t && dot(at(&unit[3 * f]), nt_unit) < cos_crease) continue;
          sum = add(sum, at(&weighted[3 * f]));
        }
        Vec3 n = normalized(sum);
        if (dot(n, n) == 0) n = nt_unit;
        for (int c = 0; c < 3; ++c) out[9 * t + 3 * k + c] = float(n[c]);
      }
    }
  });
  return out;
}

}  // namespace

MeshScene::MeshScene(const TriangleMesh& mesh, double crease_angle_deg)
    : impl_(std::make_unique<Impl>()) {
  validate(mesh, crease_angle_deg);
  Impl& s = *impl_;
  s.mesh = mesh;
  s.crease_deg = crease_angle_deg;
  Vec3 lo{kInf, kInf, kInf}, hi{-kInf, -kInf, -kInf};
  for (std::uint32_t v : mesh.triangles)
    for (int k = 0; k < 3; ++k)
      lo[k] = std::min(lo[k], mesh.vertex(v)[k]), hi[k] = std::max(hi[k], mesh.vertex(v)[k]);
  s.centre = scale(add(lo, hi), 0.5);
  for (std::uint32_t v : mesh.triangles)
    s.radius = std::max(s.radius, std::sqrt(dot(sub(at(mesh.vertex(v)), s.centre),
                                                sub(at(mesh.vertex(v)), s.centre))));
  const std::size_t nt = mesh.triangle_count();
  s.face_normals.resize(3 * nt);
  for (std::size_t t = 0; t < nt; ++t) {
    const Vec3 a = at(mesh.vertex(mesh.triangles[3 * t])),
               b = at(mesh.vertex(mesh.triangles[3 * t + 1])),
               c = at(mesh.vertex(mesh.triangles[3 * t + 2]));
    const Vec3 n = normalized(cross(sub(b, a), sub(c, a)));
    for (int k = 0; k < 3; ++k) s.face_normals[3 * t + k] = n[k];
  }
  s.corner_normals = corner_normals(mesh, s.face_normals, crease_angle_deg);
  s.scene = std::make_unique<detail::EmbreeScene>(mesh, s.centre, "mesh view");
}

MeshScene::~MeshScene() = default;

const TriangleMesh& MeshScene::mesh() const {
  return impl_->mesh;
}
Vec3 MeshScene::centre() const {
  return impl_->centre;
}
double MeshScene::radius() const {
  return impl_->radius;
}
double MeshScene::crease_angle() const {
  return impl_->crease_deg;
}

Vec3 MeshScene::face_normal(std::size_t t) const {
  if (t >= impl_->mesh.triangle_count())
    throw InputError(fmt::format("mesh view: triangle {} of {} does not exist", t,
                                 impl_->mesh.triangle_count()));
  return at(&impl_->face_normals[3 * t]);
}

PinholeCamera MeshScene::camera(const CameraSpec& spec, const Spin& spin, double angle_deg) const {
  if (!std::isfinite(spec.azimuth) || !(std::abs(spec.elevation) <= 89))
    throw InputError(fmt::format(
        "camera: azimuth {} / elevation {} degrees: expected a finite azimuth and an elevation "
        "in [-89, 89]",
        spec.azimuth, spec.elevation));
  if (!(spec.fov > 1 && spec.fov < 150))
    throw InputError(fmt::format("camera: field of view {} is outside (1, 150) degrees", spec.fov));
  if (spec.up != 'x' && spec.up != 'y' && spec.up != 'z')
    throw InputError(fmt::format("camera: up axis '{}' is not x, y or z", spec.up));
  if (spec.width < 16 || spec.height < 16 || spec.width > 8192 || spec.height > 8192)
    throw InputError(fmt::format("camera: image size {}x{} is outside 16..8192 pixels a side",
                                 spec.width, spec.height));
  if (!(spec.margin >= 0 && spec.margin <= 0.45))
    throw InputError(fmt::format("camera: margin {} is outside [0, 0.45]", spec.margin));
  const double axis_len = std::sqrt(dot(spin.axis, spin.axis));
  if (!(axis_len > 0) || !std::isfinite(axis_len) || !std::isfinite(angle_deg))
    throw InputError("camera: the rotation's axis is zero or not finite, or its angle not finite");

  // (a, b, up) right-handed: up = y looks from +z at azimuth 0 (OpenGL's front view).
  const int u = spec.up - 'x';
  Vec3 up{0, 0, 0}, a{0, 0, 0}, b{0, 0, 0};
  up[std::size_t(u)] = 1, a[std::size_t((u + 1) % 3)] = 1, b[std::size_t((u + 2) % 3)] = 1;
  const double az = spec.azimuth * std::numbers::pi / 180,
               el = spec.elevation * std::numbers::pi / 180;
  const Vec3 to_camera =
      add(scale(add(scale(a, std::cos(az)), scale(b, std::sin(az))), std::cos(el)),
          scale(up, std::sin(el)));
  PinholeCamera cam;
  cam.width = spec.width, cam.height = spec.height;
  cam.focal_px = 0.5 * spec.height / std::tan(0.5 * spec.fov * std::numbers::pi / 180);
  // The tangent cone of the bounding sphere projects to a circle of radius f·tan α about the
  // image centre: tan α = (1 − 2·margin)·min(w, h) / (2f), distance r / sin α.
  const double tan_a =
      (1 - 2 * spec.margin) * std::min(spec.width, spec.height) / (2 * cam.focal_px);
  const double r = impl_->radius > 0 ? impl_->radius : 1;
  const double distance = r * std::sqrt(1 + tan_a * tan_a) / std::max(tan_a, 1e-12);
  cam.forward = scale(to_camera, -1);
  cam.right = normalized(cross(cam.forward, up));
  cam.up = cross(cam.right, cam.forward);
  Vec3 offset = scale(to_camera, distance);
  // The object turned by +angle about the axis through the centre = the camera turned by −angle.
  const Vec3 axis = scale(spin.axis, 1 / axis_len);
  const double rad = -angle_deg * std::numbers::pi / 180;
  if (angle_deg != 0) {
    offset = rotate(offset, axis, rad);
    cam.forward = rotate(cam.forward, axis, rad);
    cam.right = rotate(cam.right, axis, rad);
    cam.up = rotate(cam.up, axis, rad);
  }
  cam.eye = add(impl_->centre, offset);
  return cam;
}

// ---------------------------------------------------------------------------------------------
// Casting rays.

namespace {

void validate(const ShadingModel& s) {
  const double l = std::sqrt(dot(s.light_eye, s.light_eye));
  if (!(l > 0) || !std::isfinite(l))
    throw InputError("shading: the light direction is zero or not finite");
  if (!(s.ambient >= 0 && s.ambient <= 1))
    throw InputError(fmt::format("shading: ambient {} is outside [0, 1]", s.ambient));
  if (!(s.background >= 0 && s.background <= 1))
    throw InputError(fmt::format("shading: background {} is outside [0, 1]", s.background));
}

void validate(const PinholeCamera& c) {
  if (c.width < 1 || c.height < 1 || c.width > 8192 || c.height > 8192 || !(c.focal_px > 0) ||
      !std::isfinite(c.focal_px))
    throw InputError(fmt::format("mesh view: camera of {}x{} pixels, focal length {} is not valid",
                                 c.width, c.height, c.focal_px));
  for (const Vec3* v : {&c.eye, &c.right, &c.up, &c.forward})
    for (double x : *v)
      if (!std::isfinite(x)) throw InputError("mesh view: the camera has a non-finite coordinate");
}

}  // namespace

MeshFrame MeshScene::render(const PinholeCamera& cam, const ShadingModel& shading,
                            int supersample) const {
  if (supersample < 1 || supersample > 8)
    throw InputError(fmt::format("mesh view: supersampling {} is outside 1..8", supersample));
  if (supersample > 1) {
    MeshFrame f = render(cam, shading, 1);
    supersample_edges(f, cam, shading, supersample);
    return f;
  }
  validate(cam);
  validate(shading);
  const Impl& s = *impl_;
  const int w = cam.width, h = cam.height;
  MeshFrame f;
  f.width = w, f.height = h;
  const std::size_t np = std::size_t(w) * h;
  f.triangle.assign(np, -1);
  f.depth.assign(np, std::numeric_limits<float>::infinity());
  f.normal = Raster(w, h, 3, 0.f);
  f.shading = Raster(w, h, 1, float(shading.background));
  const Vec3 light = normalized(shading.light_eye);
  const Vec3 o = s.origin(cam);
  // One pixel's hit: its normal, depth and shade.
  const auto shade = [&](int x, int y, const Vec3& d, float tfar, unsigned t, float hu, float hv) {
    const std::size_t k = std::size_t(y) * w + x;
    const Vec3 ne = cam.to_eye(s.shading_normal(t, hu, hv, d));
    f.triangle[k] = std::int32_t(t);
    f.depth[k] = tfar;  // d·forward = 1
    for (int c = 0; c < 3; ++c) f.normal.plane(c)[k] = float(ne[std::size_t(c)]);
    f.shading.data[k] = float(lambert(shading, ne, light));
  };
  // 4×4 tiles of pixels, one packet of 16 coherent rays each, rows of tiles in parallel: ~15%
  // less time than rtcIntersect1M streams of whole rows (coherent) on this machine (AVX-512),
  // measured with bench/bench_mesh_view.cpp.
  // Rays that miss the bounding sphere (a little enlarged, for float rounding) are not cast.
  const double oc2 = dot(o, o), r2 = s.radius * s.radius * (1 + 1e-6) + 1e-300;
  const auto may_hit = [&](const Vec3& d) {  // the ray's distance to the centre is ≤ r
    if (oc2 <= r2) return true;
    const double b = -dot(d, o);
    return b > 0 && oc2 * dot(d, d) - b * b <= r2 * dot(d, d);
  };
  const int tiles_x = (w + 3) / 4, tiles_y = (h + 3) / 4;
  // pixel_ray's sums, split: forward + a·right per column, then + b·up per row (same rounding).
  std::vector<Vec3> column(std::size_t(4 * tiles_x));
  for (int x = 0; x < 4 * tiles_x; ++x) {
    const double a = (x + 0.5 - 0.5 * w) / cam.focal_px;
    for (int k = 0; k < 3; ++k)
      column[std::size_t(x)][std::size_t(k)] =
          cam.forward[std::size_t(k)] + a * cam.right[std::size_t(k)];
  }
  tbb::parallel_for(tbb::blocked_range<int>(0, tiles_y), [&](const tbb::blocked_range<int>& ty) {
    alignas(64) RTCRayHit16 rays;
    alignas(64) int valid[16];
    Vec3 dirs[16];
    for (int l = 0; l < 16; ++l) {  // what Embree does not change
      rays.ray.org_x[l] = float(o[0]), rays.ray.org_y[l] = float(o[1]);
      rays.ray.org_z[l] = float(o[2]), rays.ray.tnear[l] = 0, rays.ray.time[l] = 0;
      rays.ray.mask[l] = ~0u, rays.ray.id[l] = unsigned(l), rays.ray.flags[l] = 0;
    }
    for (int j = ty.begin(); j < ty.end(); ++j) {
      Vec3 row[4];
      for (int r = 0; r < 4; ++r) {
        const double b = -(4 * j + r + 0.5 - 0.5 * h) / cam.focal_px;
        row[r] = scale(cam.up, b);
      }
      for (int i = 0; i < tiles_x; ++i) {
        bool any = false;
        for (int l = 0; l < 16; ++l) {
          const int x = 4 * i + (l & 3), y = 4 * j + (l >> 2);
          const Vec3& c = column[std::size_t(x)];
          const Vec3& r = row[l >> 2];
          const Vec3 d{c[0] + r[0], c[1] + r[1], c[2] + r[2]};
          valid[l] = x < w && y < h && may_hit(d) ? -1 : 0;
          any |= valid[l] != 0;
          dirs[l] = d;
          rays.ray.dir_x[l] = float(d[0]), rays.ray.dir_y[l] = float(d[1]);
          rays.ray.dir_z[l] = float(d[2]);
          rays.ray.tfar[l] = std::numeric_limits<float>::infinity();
          rays.hit.geomID[l] = RTC_INVALID_GEOMETRY_ID;
          rays.hit.instID[0][l] = RTC_INVALID_GEOMETRY_ID;
        }
        if (!any) continue;
        s.scene->intersect16(valid, rays, true);
        for (int l = 0; l < 16; ++l)
          if (valid[l] && rays.hit.geomID[l] != RTC_INVALID_GEOMETRY_ID)
            shade(4 * i + (l & 3), 4 * j + (l >> 2), dirs[l], rays.ray.tfar[l], rays.hit.primID[l],
                  rays.hit.u[l], rays.hit.v[l]);
      }
    }
  });
  for (std::int32_t t : f.triangle) f.hits += t >= 0;
  return f;
}

void MeshScene::supersample_edges(MeshFrame& f, const PinholeCamera& cam,
                                  const ShadingModel& shading, int k) const {
  const Impl& s = *impl_;
  const int w = f.width, h = f.height;
  // The pixels whose one ray may not stand for the pixel: a neighbour (of 8) with the other hit
  // status, a normal more than ~11° apart or a depth more than 2 % apart — outlines, creases and
  // occlusions. Inside a smooth surface the centre ray is the mean of the k×k to first order.
  std::vector<std::uint8_t> marked(std::size_t(w) * h, 0);
  tbb::parallel_for(0, h, [&](int y) {
    for (int x = 0; x < w; ++x) {
      const std::size_t p = std::size_t(y) * w + x;
      bool mark = false;
      for (int dy = -1; dy <= 1 && !mark; ++dy)
        for (int dx = -1; dx <= 1 && !mark; ++dx) {
          const int X = x + dx, Y = y + dy;
          if ((dx == 0 && dy == 0) || X < 0 || Y < 0 || X >= w || Y >= h) continue;
          const std::size_t q = std::size_t(Y) * w + X;
          const bool hp = f.triangle[p] >= 0, hq = f.triangle[q] >= 0;
          if (hp != hq) {
            mark = true;
          } else if (hp) {
            double dn = 0;
            for (int c = 0; c < 3; ++c)
              dn += std::pow(double(f.normal.plane(c)[p]) - f.normal.plane(c)[q], 2);
            mark = dn > 0.04 || std::abs(f.depth[p] - f.depth[q]) > 0.02 * f.depth[p];
          }
        }
      marked[p] = mark;
    }
  });
  std::vector<std::uint32_t> edge;
  for (std::size_t p = 0; p < marked.size(); ++p)
    if (marked[p]) edge.push_back(std::uint32_t(p));
  if (edge.empty()) return;
  const Vec3 o = s.origin(cam), light = normalized(shading.light_eye);
  const int kk = k * k;
  const float inv = 1.f / float(kk);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, edge.size(), 16), [&](const auto& r) {
    std::vector<RTCRayHit> rays(static_cast<std::size_t>(kk));
    std::vector<Vec3> dirs(static_cast<std::size_t>(kk));
    for (std::size_t e = r.begin(); e < r.end(); ++e) {
      const std::size_t p = edge[e];
      const int x = int(p % std::size_t(w)), y = int(p / std::size_t(w));
      for (int j = 0; j < k; ++j)
        for (int i = 0; i < k; ++i) {
          const std::size_t l = std::size_t(j * k + i);
          dirs[l] = pixel_ray(cam, x + (i + 0.5) / k, y + (j + 0.5) / k);
          detail::EmbreeScene::fill(rays[l].ray, o, dirs[l],
                                    std::numeric_limits<float>::infinity());
          rays[l].hit.geomID = RTC_INVALID_GEOMETRY_ID;
          rays[l].hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
        }
      s.scene->intersect(rays.data(), unsigned(kk), true);
      float c = 0, n[3] = {0, 0, 0}, depth = std::numeric_limits<float>::infinity();
      std::int32_t tri = -1;
      for (std::size_t l = 0; l < std::size_t(kk); ++l) {
        const RTCRayHit& hit = rays[l];
        if (hit.hit.geomID == RTC_INVALID_GEOMETRY_ID) {
          c += float(shading.background);
          continue;
        }
        const Vec3 ne = cam.to_eye(s.shading_normal(hit.hit.primID, hit.hit.u, hit.hit.v, dirs[l]));
        c += float(lambert(shading, ne, light));
        for (int q = 0; q < 3; ++q) n[q] += float(ne[std::size_t(q)]);
        // Depth along `forward` (pixel_ray's forward component is 1).
        if (hit.ray.tfar < depth) depth = hit.ray.tfar, tri = std::int32_t(hit.hit.primID);
      }
      f.shading.data[p] = c * inv;
      for (int q = 0; q < 3; ++q) f.normal.plane(q)[p] = n[q] * inv;
      f.triangle[p] = tri, f.depth[p] = depth;
    }
  });
  f.hits = 0;
  for (std::int32_t t : f.triangle) f.hits += t >= 0;
}

void MeshScene::cast(const PinholeCamera& cam, const double* xy_px, std::size_t n, double* points,
                     std::int32_t* triangles) const {
  validate(cam);
  if (n == 0) return;
  if (!xy_px || !points) throw InputError("mesh view: cast without points");
  const Impl& s = *impl_;
  const Vec3 o = s.origin(cam);
  constexpr std::size_t kChunk = 64;
  tbb::parallel_for(
      tbb::blocked_range<std::size_t>(0, (n + kChunk - 1) / kChunk), [&](const auto& chunks) {
        RTCRayHit rays[kChunk];
        for (std::size_t c = chunks.begin(); c < chunks.end(); ++c) {
          const std::size_t i0 = c * kChunk, m = std::min(kChunk, n - i0);
          for (std::size_t j = 0; j < m; ++j) {
            const double px = xy_px[2 * (i0 + j)], py = xy_px[2 * (i0 + j) + 1];
            const bool ok = std::isfinite(px) && std::isfinite(py);
            detail::EmbreeScene::fill(rays[j].ray, o, ok ? pixel_ray(cam, px, py) : Vec3{0, 0, 1},
                                      ok ? std::numeric_limits<float>::infinity() : -1.f);
            rays[j].hit.geomID = RTC_INVALID_GEOMETRY_ID;
            rays[j].hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
          }
          s.scene->intersect(rays, unsigned(m), false);
          for (std::size_t j = 0; j < m; ++j) {
            double* p = points + 3 * (i0 + j);
            const RTCRayHit& r = rays[j];
            if (r.hit.geomID == RTC_INVALID_GEOMETRY_ID) {
              p[0] = p[1] = p[2] = kNaN;
              if (triangles) triangles[i0 + j] = -1;
              continue;
            }
            // On the triangle itself, in doubles: the point then lies on the mesh.
            const std::uint32_t* tri = &s.mesh.triangles[3 * std::size_t(r.hit.primID)];
            const double u = r.hit.u, v = r.hit.v, a = 1 - u - v;
            for (int k = 0; k < 3; ++k)
              p[k] = a * s.mesh.vertex(tri[0])[k] + u * s.mesh.vertex(tri[1])[k] +
                     v * s.mesh.vertex(tri[2])[k];
            if (triangles) triangles[i0 + j] = std::int32_t(r.hit.primID);
          }
        }
      });
}

void MeshScene::visible(const PinholeCamera& cam, const double* points, std::size_t n,
                        std::uint8_t* seen, double tolerance) const {
  validate(cam);
  if (n == 0) return;
  if (!points || !seen) throw InputError("mesh view: visible without points");
  if (!(tolerance >= 0) || !std::isfinite(tolerance))
    throw InputError(fmt::format("mesh view: visibility tolerance {} is not >= 0", tolerance));
  const Impl& s = *impl_;
  const Vec3 o = s.origin(cam);
  // Float precision of Embree's frame (coordinates up to |o| + r) and of the hit distances.
  const double tol = tolerance > 0 ? tolerance
                                   : 2e-4 * s.radius + 32 * std::numeric_limits<float>::epsilon() *
                                                           (std::sqrt(dot(o, o)) + s.radius);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 256), [&](const auto& r) {
    for (std::size_t i = r.begin(); i < r.end(); ++i) {
      const Vec3 p = at(points + 3 * i);
      seen[i] = 0;
      if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) continue;
      const Vec3 q = cam.project(p);
      if (!(q[2] > 0) || !(q[0] >= 0 && q[0] < cam.width && q[1] >= 0 && q[1] < cam.height))
        continue;
      const Vec3 d = sub(p, cam.eye);
      const double dist = std::sqrt(dot(d, d));
      if (dist <= tol) {
        seen[i] = 1;
        continue;
      }
      seen[i] = !s.scene->occluded(o, scale(d, 1 / dist), dist - tol);
    }
  });
}

// ---------------------------------------------------------------------------------------------
// Lines.

FeatureLines MeshScene::lines(const MeshFrame& frame, const PinholeCamera& cam) const {
  validate(cam);
  const int w = frame.width, h = frame.height;
  const std::size_t np = std::size_t(w) * h;
  if (w != cam.width || h != cam.height || frame.triangle.size() != np || frame.depth.size() != np)
    throw InputError(fmt::format("mesh view: a {}x{} frame does not match a {}x{} camera", w, h,
                                 cam.width, cam.height));
  const Impl& s = *impl_;
  for (std::int32_t t : frame.triangle)
    if (t >= std::int32_t(s.mesh.triangle_count()))
      throw InputError("mesh view: the frame refers to a triangle the mesh does not have");
  FeatureLines out{Raster(w, h, 1, 0.f), Raster(w, h, 1, 0.f)};
  const double cos_crease = std::cos(s.crease_deg * std::numbers::pi / 180);

  // Per hit pixel: the ray, the hit point relative to the eye, and the face normal turned
  // towards the eye.
  struct Hit {
    Vec3 dir, rel, normal;
  };
  const auto hit = [&](int x, int y) {
    const std::size_t k = std::size_t(y) * w + x;
    Hit e;
    e.dir = pixel_ray(cam, x + 0.5, y + 0.5);  // d·forward = 1
    e.rel = scale(e.dir, double(frame.depth[k]));
    e.normal = at(&s.face_normals[3 * std::size_t(frame.triangle[k])]);
    if (dot(e.normal, e.rel) > 0) e.normal = scale(e.normal, -1);
    return e;
  };
  // Depth at the pixel of ray `d` predicted by the plane of `e`, or NaN (grazing, behind).
  const auto predict = [&](const Hit& e, const Vec3& d) {
    const double dn = dot(d, e.normal);
    const double t = dot(e.rel, e.normal) / dn;
    return std::abs(dn) > 1e-9 && t > 0 && std::isfinite(t) ? t * dot(d, cam.forward) : kNaN;
  };
  // A depth discontinuity between hit pixels a and b: each plane predicts the other's depth
  // with an error (err) and a jump from its own (slope); across a fold the smaller error is at
  // most half the slopes' difference, so the jump is discontinuous when both usable planes miss
  // it by more than the larger slope.
  const auto discontinuous = [&](const Hit& a, double za, const Hit& b, double zb) {
    const double pb = predict(a, b.dir), pa = predict(b, a.dir);
    const double slack = 1e-4 * std::max(za, zb);
    double err = kInf, slope = 0;
    bool any = false;
    if (std::isfinite(pb))
      err = std::min(err, std::abs(zb - pb)), slope = std::max(slope, std::abs(pb - za)),
      any = true;
    if (std::isfinite(pa))
      err = std::min(err, std::abs(za - pa)), slope = std::max(slope, std::abs(pa - zb)),
      any = true;
    if (!any) return std::abs(za - zb) > 0.05 * std::max(za, zb);
    return err > slope + slack;
  };

  tbb::parallel_for(tbb::blocked_range<int>(0, h, 8), [&](const tbb::blocked_range<int>& rows) {
    for (int y = rows.begin(); y < rows.end(); ++y)
      for (int x = 0; x < w; ++x) {
        const std::size_t k = std::size_t(y) * w + x;
        if (frame.triangle[k] < 0) continue;
        const double z = frame.depth[k];
        bool sil = false, crease = false;
        const Hit me = hit(x, y);
        const int nx[4] = {x - 1, x + 1, x, x}, ny[4] = {y, y, y - 1, y + 1};
        for (int i = 0; i < 4 && !sil; ++i) {
          if (nx[i] < 0 || ny[i] < 0 || nx[i] >= w || ny[i] >= h) continue;
          const std::size_t q = std::size_t(ny[i]) * w + nx[i];
          if (frame.triangle[q] < 0) {
            sil = true;
            continue;
          }
          const double zq = frame.depth[q];
          // The nearer of the two carries the line (ties: the one first in raster order).
          if (zq < z || (zq == z && q < k)) continue;
          const Hit other = hit(nx[i], ny[i]);
          if (discontinuous(me, z, other, zq)) {
            sil = true;
            continue;
          }
          if (frame.triangle[q] != frame.triangle[k] && dot(me.normal, other.normal) < cos_crease)
            crease = true;
        }
        if (sil)
          out.silhouette.data[k] = 1;
        else if (crease)
          out.crease.data[k] = 1;
      }
  });
  return out;
}

}  // namespace bbn
