#pragma once
// Internal to src/apps (not installed): Embree's device and scene over a triangle mesh, shared by
// surface_render.cpp and mesh_view.cpp. Vertices are stored as floats relative to a given centre,
// so that far-from-origin meshes keep their precision; rays are given in the same frame.
#include <embree3/rtcore.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>

#include "bbn/core/error.hpp"
#include "bbn/core/surface.hpp"

namespace bbn::detail {

/// Embree's device and scene, released on every path out.
class EmbreeScene {
 public:
  using Vec = std::array<double, 3>;

  /// Builds the scene of `m` (vertex i at m.vertex(i) − centre, in floats). `what` prefixes the
  /// messages of the Errors thrown when Embree fails ("render", "mesh view").
  EmbreeScene(const TriangleMesh& m, const Vec& centre, const std::string& what) {
    device_ = rtcNewDevice(nullptr);
    if (!device_) throw Error(what + ": Embree could not create a device");
    scene_ = rtcNewScene(device_);
    RTCGeometry g = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(
        g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), m.vertex_count()));
    auto* t = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
        g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), m.triangle_count()));
    if (!v || !t) {
      rtcReleaseGeometry(g);
      release();
      throw Error(what + ": Embree could not allocate the mesh's buffers");
    }
    for (std::size_t i = 0; i < m.positions.size(); ++i)
      v[i] = float(m.positions[i] - centre[i % 3]);
    std::copy(m.triangles.begin(), m.triangles.end(), t);
    rtcCommitGeometry(g);
    rtcAttachGeometry(scene_, g);
    rtcReleaseGeometry(g);
    rtcCommitScene(scene_);
    if (rtcGetDeviceError(device_) != RTC_ERROR_NONE) {
      release();
      throw Error(what + ": Embree could not build the scene");
    }
  }
  ~EmbreeScene() { release(); }
  EmbreeScene(const EmbreeScene&) = delete;
  EmbreeScene& operator=(const EmbreeScene&) = delete;

  /// The first hit along o + t·d, t ∈ [0, ∞): its t and unit geometric normal, or t = ∞.
  double intersect(const Vec& o, const Vec& d, Vec& normal) const {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    RTCRayHit rh{};
    fill(rh.ray, o, d, std::numeric_limits<float>::infinity());
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(scene_, &ctx, &rh);
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return std::numeric_limits<double>::infinity();
    const double l =
        std::sqrt(double(rh.hit.Ng_x) * rh.hit.Ng_x + double(rh.hit.Ng_y) * rh.hit.Ng_y +
                  double(rh.hit.Ng_z) * rh.hit.Ng_z);
    normal = {rh.hit.Ng_x / l, rh.hit.Ng_y / l, rh.hit.Ng_z / l};
    return rh.ray.tfar;
  }
  /// Intersects m rays in place (filled with `fill`, geomID invalid on entry): on return
  /// hit.geomID / primID / u / v and ray.tfar of the first hits. `coherent` for primary rays
  /// through neighbouring pixels (Embree's stream mode for coherent rays).
  void intersect(RTCRayHit* rays, unsigned m, bool coherent) const {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    if (coherent) ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    rtcIntersect1M(scene_, &ctx, rays, m, sizeof(RTCRayHit));
  }
  /// Whether anything lies on o + t·d for t ∈ [0, far).
  bool occluded(const Vec& o, const Vec& d, double far) const {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    RTCRay r{};
    fill(r, o, d, float(far));
    rtcOccluded1(scene_, &ctx, &r);
    return r.tfar < 0;  // Embree sets tfar to −∞ on a hit
  }

  /// A ray o + t·d, t ∈ [0, far), in floats.
  static void fill(RTCRay& r, const Vec& o, const Vec& d, float far) {
    r.org_x = float(o[0]), r.org_y = float(o[1]), r.org_z = float(o[2]);
    r.dir_x = float(d[0]), r.dir_y = float(d[1]), r.dir_z = float(d[2]);
    r.tnear = 0, r.tfar = far, r.mask = ~0u, r.flags = 0, r.time = 0;
  }

 private:
  void release() {
    if (scene_) rtcReleaseScene(scene_);
    if (device_) rtcReleaseDevice(device_);
    scene_ = nullptr, device_ = nullptr;
  }
  RTCDevice device_ = nullptr;
  RTCScene scene_ = nullptr;
};

}  // namespace bbn::detail
