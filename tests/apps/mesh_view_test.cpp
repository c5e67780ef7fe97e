// Ray casting a mesh (mesh_view): against closed forms — a sphere's projected circle, its radial
// normals and Lambert shading from them, the camera's project/ray pair, visibility of cast points
// and of the back side, the spin as a rotation of the object, a cube's creases at its projected
// edges, the inner silhouette between two spheres, and the messages of bad input.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <vector>

#include "bbn/apps/mesh_view.hpp"
#include "bbn/core/error.hpp"
#include "bbn/core/rng.hpp"
#include "support/helpers.hpp"
#include "support/icosphere.hpp"

namespace bbn {
namespace {

double dot(const Vec3& a, const Vec3& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
Vec3 sub(const Vec3& a, const Vec3& b) {
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}
Vec3 axpy(double s, const Vec3& a, const Vec3& b) {  // s·a + b
  return {s * a[0] + b[0], s * a[1] + b[1], s * a[2] + b[2]};
}
Vec3 unit(const Vec3& a) {
  const double l = std::sqrt(dot(a, a));
  return {a[0] / l, a[1] / l, a[2] / l};
}

TriangleMesh sphere(const Vec3& c, double r, int levels) {
  TriangleMesh m = test::icosphere(levels, r);
  for (std::size_t i = 0; i < m.positions.size(); ++i) m.positions[i] += c[i % 3];
  return m;
}

void append(TriangleMesh& to, const TriangleMesh& m) {
  const auto base = std::uint32_t(to.vertex_count());
  to.positions.insert(to.positions.end(), m.positions.begin(), m.positions.end());
  for (std::uint32_t v : m.triangles) to.triangles.push_back(base + v);
}

/// The first analytic hit of the ray e + t·u (u unit) with the sphere (c, r): t, or −1.
double ray_sphere(const Vec3& e, const Vec3& u, const Vec3& c, double r) {
  const Vec3 oc = sub(c, e);
  const double b = dot(u, oc), disc = b * b - (dot(oc, oc) - r * r);
  if (disc < 0) return -1;
  const double t = b - std::sqrt(disc);
  return t > 0 ? t : -1;
}

/// The screen ray of the camera computed here from its frame (not with PinholeCamera::ray).
Vec3 screen_ray(const PinholeCamera& cam, double px, double py) {
  const double a = (px - 0.5 * cam.width) / cam.focal_px,
               b = (0.5 * cam.height - py) / cam.focal_px;
  return unit(axpy(b, cam.up, axpy(a, cam.right, cam.forward)));
}

const Vec3 kC{10, -5, 3};  // far from the origin: the float frame relative to the centre matters

TEST(MeshView, SphereSilhouetteIsTheProjectedCircle) {
  const double r = 2;
  const MeshScene scene(sphere(kC, r, 5));
  EXPECT_NEAR(scene.radius(), r, 1e-12);
  for (int k = 0; k < 3; ++k)
    EXPECT_NEAR(scene.centre()[std::size_t(k)], kC[std::size_t(k)], 1e-12);
  CameraSpec spec;
  spec.width = 200, spec.height = 150, spec.margin = 0.1;
  const PinholeCamera cam = scene.camera(spec);
  const MeshFrame f = scene.render(cam);
  // Looking at the centre, the tangent cone is a circle about the image centre whose radius is
  // (1 − 2·margin)·min(w, h)/2 by the framing rule; the inscribed tessellation is within it.
  const double rho = (1 - 2 * spec.margin) * 150 / 2;
  std::size_t mismatches = 0;
  for (int y = 0; y < f.height; ++y)
    for (int x = 0; x < f.width; ++x) {
      const double d = std::hypot(x + 0.5 - 100, y + 0.5 - 75);
      const bool hit = f.triangle[std::size_t(y) * f.width + x] >= 0;
      if (std::abs(d - rho) > 1.0) mismatches += hit != (d < rho);
    }
  EXPECT_EQ(mismatches, 0u);
  EXPECT_NEAR(double(f.hits), std::numbers::pi * rho * rho, 2 * std::numbers::pi * rho * 0.5);
  // The silhouette lines are the outline: every line pixel within 1.5 px of the circle, and
  // none inside; a smooth sphere has no crease.
  const FeatureLines l = scene.lines(f, cam);
  std::size_t on = 0;
  for (int y = 0; y < f.height; ++y)
    for (int x = 0; x < f.width; ++x) {
      const double d = std::hypot(x + 0.5 - 100, y + 0.5 - 75);
      if (l.silhouette.at(x, y) > 0) {
        ++on;
        EXPECT_LT(std::abs(d - rho), 1.5) << x << "," << y;
      }
      EXPECT_EQ(l.crease.at(x, y), 0.f) << x << "," << y;
    }
  EXPECT_GT(double(on),
            2 * std::numbers::pi * rho * 0.8);  // ≈ 0.9 of the perimeter on a pixel grid
}

// Supersampling: where the outline crosses a pixel, its shading is the share of its k×k rays
// that hit (with ambient 1 a hit shades 1, a miss the background 0), counted here against the
// projected circle; inside the sphere, away from it, the pixel is the one-ray pixel.
TEST(MeshView, SupersampledOutlinePixelsCoverWhatTheCircleCovers) {
  const MeshScene scene(sphere(kC, 2, 5));
  CameraSpec spec;
  spec.width = 200, spec.height = 150, spec.margin = 0.1;
  const PinholeCamera cam = scene.camera(spec);
  ShadingModel flat;
  flat.ambient = 1, flat.background = 0;
  const MeshFrame one = scene.render(cam, flat, 1), ss = scene.render(cam, flat, 2);
  const double rho = (1 - 2 * spec.margin) * 150 / 2;
  std::size_t outline = 0, checked = 0;
  for (int y = 0; y < ss.height; ++y)
    for (int x = 0; x < ss.width; ++x) {
      const float v = ss.shading.at(x, y);
      const double d = std::hypot(x + 0.5 - 100, y + 0.5 - 75);
      if (d < rho - 3) {
        EXPECT_EQ(v, one.shading.at(x, y)) << x << "," << y;
      }
      if (std::abs(d - rho) > 2) continue;
      // The share of the 2×2 sub-pixel centres inside the circle; a centre within the
      // tessellation's reach of it (0.05 px) could go either way.
      int inside = 0;
      bool sure = true;
      for (int j = 0; j < 2; ++j)
        for (int i = 0; i < 2; ++i) {
          const double e = std::hypot(x + 0.25 + 0.5 * i - 100, y + 0.25 + 0.5 * j - 75) - rho;
          inside += e < 0;
          sure = sure && std::abs(e) > 0.05;
        }
      if (!sure) continue;
      ++checked;
      outline += inside % 4 != 0;
      EXPECT_FLOAT_EQ(v, float(inside) / 4) << x << "," << y;
    }
  EXPECT_GT(outline, 100u);  // partly covered pixels were found and checked (~150 of 377 px)
  EXPECT_GT(checked, outline);
  EXPECT_NE(test::error_of([&] { scene.render(cam, flat, 9); }).find("outside 1..8"),
            std::string::npos);
}

TEST(MeshView, SphereNormalsDepthAndShadingMatchTheClosedForms) {
  const double r = 1.5;
  const TriangleMesh mesh = sphere(kC, r, 4);
  const MeshScene scene(mesh);
  // The tessellation's depth: how far inside the sphere its flattest triangle's plane lies.
  double sag = 0;
  for (std::size_t t = 0; t < mesh.triangle_count(); ++t) {
    const auto v = [&](int k) {
      return sub(
          Vec3{mesh.vertex(mesh.triangles[3 * t + k])[0], mesh.vertex(mesh.triangles[3 * t + k])[1],
               mesh.vertex(mesh.triangles[3 * t + k])[2]},
          kC);
    };
    const Vec3 a = v(0), e1 = sub(v(1), a), e2 = sub(v(2), a);
    const Vec3 n = unit({e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                         e1[0] * e2[1] - e1[1] * e2[0]});
    sag = std::max(sag, r - std::abs(dot(n, a)));
  }
  ASSERT_LT(sag, 2e-3 * r);
  CameraSpec spec;
  spec.width = 160, spec.height = 120, spec.azimuth = 70, spec.elevation = -25, spec.up = 'z';
  const PinholeCamera cam = scene.camera(spec, {unit({1, 2, 3}), 0}, 50);
  ShadingModel sm;
  sm.light_eye = {0.3, -0.2, 1}, sm.ambient = 0.2, sm.background = 0.7;
  const MeshFrame f = scene.render(cam, sm);
  const Vec3 l = unit(sm.light_eye);
  const double cos_inner =
      std::cos(std::asin(r / std::sqrt(dot(sub(kC, cam.eye), sub(kC, cam.eye)))) - 0.03);
  std::size_t checked = 0;
  for (int y = 0; y < f.height; ++y)
    for (int x = 0; x < f.width; ++x) {
      const std::size_t k = std::size_t(y) * f.width + x;
      const Vec3 u = screen_ray(cam, x + 0.5, y + 0.5);
      const double t = ray_sphere(cam.eye, u, kC, r);
      if (t < 0) {
        EXPECT_EQ(f.triangle[k], -1);
        EXPECT_EQ(f.shading.data[k], float(sm.background));
        EXPECT_TRUE(std::isinf(f.depth[k]));
        continue;
      }
      if (dot(u, unit(sub(kC, cam.eye))) < cos_inner) continue;  // near the outline
      ASSERT_GE(f.triangle[k], 0);
      ++checked;
      const Vec3 n = unit(sub(axpy(t, u, cam.eye), kC));  // (p − c)/R
      const Vec3 ne{dot(n, cam.right), dot(n, cam.up), -dot(n, cam.forward)};
      const Vec3 got{f.normal.plane(0)[k], f.normal.plane(1)[k], f.normal.plane(2)[k]};
      EXPECT_GT(dot(got, ne), std::cos(0.01)) << x << "," << y;
      // Along the ray, the polyhedron lies at most sag / cos(incidence) behind the sphere.
      const double cos_i = -dot(n, u),
                   dz = (f.depth[k] - t * dot(u, cam.forward)) / dot(u, cam.forward);
      EXPECT_GE(dz, -1e-5);
      EXPECT_LE(dz, sag / cos_i + 1e-5);
      EXPECT_NEAR(f.shading.data[k], sm.ambient + (1 - sm.ambient) * std::max(0.0, dot(ne, l)),
                  0.01);
    }
  EXPECT_GT(checked, 2000u);
}

TEST(MeshView, ProjectInvertsRayAndTheCameraFramesTheSphere) {
  const MeshScene scene(sphere(kC, 1, 2));
  CameraSpec spec;
  spec.width = 320, spec.height = 200, spec.fov = 50, spec.up = 'x', spec.margin = 0.05;
  const PinholeCamera cam = scene.camera(spec, {unit({0.2, -1, 0.5}), 1}, 123);
  // An orthonormal right-handed frame (right × up = −forward).
  EXPECT_NEAR(dot(cam.right, cam.up), 0, 1e-12);
  EXPECT_NEAR(dot(cam.right, cam.forward), 0, 1e-12);
  EXPECT_NEAR(dot(cam.up, cam.forward), 0, 1e-12);
  EXPECT_NEAR(cam.right[1] * cam.up[2] - cam.right[2] * cam.up[1], -cam.forward[0], 1e-12);
  EXPECT_NEAR(cam.focal_px, 100 / std::tan(25 * std::numbers::pi / 180), 1e-9);
  // The centre projects to the image centre; the tangent cone's half-angle α has
  // f·tan α = (1 − 2·margin)·200/2.
  const Vec3 q = cam.project(scene.centre());
  EXPECT_NEAR(q[0], 160, 1e-9);
  EXPECT_NEAR(q[1], 100, 1e-9);
  const double alpha = std::asin(scene.radius() / q[2]);
  EXPECT_NEAR(cam.focal_px * std::tan(alpha), 0.9 * 100, 1e-9);
  Rng rng(7);
  for (int i = 0; i < 200; ++i) {
    const double px = rng.uniform() * 320, py = rng.uniform() * 200, s = 0.1 + 5 * rng.uniform();
    const Vec3 d = cam.ray(px, py);
    EXPECT_NEAR(dot(d, d), 1, 1e-12);
    const Vec3 e = screen_ray(cam, px, py);
    EXPECT_NEAR(dot(d, e), 1, 1e-12);
    const Vec3 p = cam.project(axpy(s, d, cam.eye));
    EXPECT_NEAR(p[0], px, 1e-8);
    EXPECT_NEAR(p[1], py, 1e-8);
    EXPECT_NEAR(p[2], s * dot(d, cam.forward), 1e-12);
    const Vec3 de = cam.to_eye(d);  // eye space: the camera looks along −z
    EXPECT_LT(de[2], 0);
    EXPECT_NEAR(de[0] / -de[2] * cam.focal_px, px - 160, 1e-8);
    EXPECT_NEAR(de[1] / -de[2] * cam.focal_px, 100 - py, 1e-8);
  }
  EXPECT_LE(cam.project(axpy(-1, cam.forward, cam.eye))[2], 0);  // behind the eye
}

TEST(MeshView, CastPointsAreVisibleAndTheBackIsNot) {
  const double r = 1;
  const MeshScene scene(sphere(kC, r, 4));
  CameraSpec spec;
  spec.width = 120, spec.height = 90, spec.azimuth = 30, spec.elevation = 20;
  const PinholeCamera cam = scene.camera(spec);
  const MeshFrame f = scene.render(cam);
  std::vector<double> xy;
  for (int y = 0; y < 90; y += 3)
    for (int x = 0; x < 120; x += 3) xy.insert(xy.end(), {x + 0.5, y + 0.5});
  const std::size_t n = xy.size() / 2;
  std::vector<double> p(3 * n);
  std::vector<std::int32_t> tri(n);
  scene.cast(cam, xy.data(), n, p.data(), tri.data());
  std::vector<double> hits;
  for (std::size_t i = 0; i < n; ++i) {
    const int x = int(xy[2 * i]), y = int(xy[2 * i + 1]);
    ASSERT_EQ(tri[i], f.triangle[std::size_t(y) * 120 + x]);  // the pixel centre's ray
    if (tri[i] < 0) {
      EXPECT_TRUE(std::isnan(p[3 * i]));
      continue;
    }
    const Vec3 q{p[3 * i], p[3 * i + 1], p[3 * i + 2]};
    const double d = std::sqrt(dot(sub(q, kC), sub(q, kC)));
    EXPECT_LE(d, r + 1e-12);  // on the inscribed polyhedron
    EXPECT_GT(d, r * (1 - 2e-3));
    // On the ray through (x, y): projects back to it.
    const Vec3 s = cam.project(q);
    EXPECT_NEAR(s[0], xy[2 * i], 1e-3);
    EXPECT_NEAR(s[1], xy[2 * i + 1], 1e-3);
    hits.insert(hits.end(), {q[0], q[1], q[2]});
  }
  ASSERT_GT(hits.size(), 3 * 200u);
  std::vector<std::uint8_t> seen(hits.size() / 3, 7);
  scene.visible(cam, hits.data(), seen.size(), seen.data());
  for (std::uint8_t v : seen) EXPECT_EQ(v, 1);
  // The camera opposite sees the back: none of its points is seen from the front.
  CameraSpec back = spec;
  back.azimuth += 180, back.elevation = -spec.elevation;
  const PinholeCamera bcam = scene.camera(back);
  scene.cast(bcam, xy.data(), n, p.data(), tri.data());
  std::vector<double> far;
  for (std::size_t i = 0; i < n; ++i)
    if (tri[i] >= 0) far.insert(far.end(), {p[3 * i], p[3 * i + 1], p[3 * i + 2]});
  ASSERT_GT(far.size(), 3 * 200u);
  std::vector<std::uint8_t> fseen(far.size() / 3, 7);
  scene.visible(cam, far.data(), fseen.size(), fseen.data());
  for (std::uint8_t v : fseen) EXPECT_EQ(v, 0);
  // Outside the image, behind the eye, NaN: not seen.
  const Vec3 out = axpy(3 * r, cam.right, kC), behind = axpy(-1, cam.forward, cam.eye);
  const double odd[9] = {out[0], out[1], out[2], behind[0], behind[1], behind[2], NAN, 0, 0};
  std::uint8_t os[3] = {7, 7, 7};
  scene.visible(cam, odd, 3, os);
  EXPECT_EQ(os[0] + os[1] + os[2], 0);
}

TEST(MeshView, TheSpinTurnsTheObjectAboutItsCentre) {
  const MeshScene scene(sphere(kC, 1, 3));
  const CameraSpec spec;
  const Spin spin{unit({1, 1, 0}), 3};
  const double angle = 37;
  const PinholeCamera c0 = scene.camera(spec, spin, 0), c1 = scene.camera(spec, spin, angle);
  std::vector<double> xy;
  for (int y = 40; y < 480; y += 40)
    for (int x = 40; x < 640; x += 40) xy.insert(xy.end(), {x + 0.5, y + 0.5});
  const std::size_t n = xy.size() / 2;
  std::vector<double> p(3 * n);
  scene.cast(c1, xy.data(), n, p.data());
  // Rodrigues, here: R·v = v cos θ + (k × v) sin θ + k (k·v)(1 − cos θ).
  const double th = angle * std::numbers::pi / 180;
  const Vec3 k = spin.axis;
  std::size_t checked = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (std::isnan(p[3 * i])) continue;
    const Vec3 v = sub({p[3 * i], p[3 * i + 1], p[3 * i + 2]}, kC);
    const Vec3 kv{k[1] * v[2] - k[2] * v[1], k[2] * v[0] - k[0] * v[2], k[0] * v[1] - k[1] * v[0]};
    Vec3 rv;
    for (std::size_t j = 0; j < 3; ++j)
      rv[j] = kC[j] + v[j] * std::cos(th) + kv[j] * std::sin(th) +
              k[j] * dot(k, v) * (1 - std::cos(th));
    const Vec3 a = c0.project(rv), b = c1.project({p[3 * i], p[3 * i + 1], p[3 * i + 2]});
    EXPECT_NEAR(a[0], b[0], 1e-8);
    EXPECT_NEAR(a[1], b[1], 1e-8);
    EXPECT_NEAR(a[2], b[2], 1e-10);
    ++checked;
  }
  EXPECT_GT(checked, 20u);
}

/// The cube [−1, 1]³ + c, two triangles a face, outward counter-clockwise.
TriangleMesh cube(const Vec3& c) {
  TriangleMesh m;
  for (int i = 0; i < 8; ++i)
    m.positions.insert(m.positions.end(),
                       {c[0] + (i & 1 ? 1 : -1), c[1] + (i & 2 ? 1 : -1), c[2] + (i & 4 ? 1 : -1)});
  m.triangles = {0, 2, 3, 0, 3, 1, 4, 5, 7, 4, 7, 6, 0, 1, 5, 0, 5, 4,
                 2, 6, 7, 2, 7, 3, 0, 4, 6, 0, 6, 2, 1, 3, 7, 1, 7, 5};
  return m;
}

/// Distance of (x, y) to the screen segment a–b.
double segment_distance(double x, double y, const Vec3& a, const Vec3& b) {
  const double dx = b[0] - a[0], dy = b[1] - a[1];
  const double t = std::clamp(((x - a[0]) * dx + (y - a[1]) * dy) / (dx * dx + dy * dy), 0.0, 1.0);
  return std::hypot(x - a[0] - t * dx, y - a[1] - t * dy);
}

TEST(MeshView, CubeCreasesLieOnItsProjectedEdges) {
  const Vec3 c{-3, 2, 7};
  const MeshScene scene(cube(c));
  CameraSpec spec;
  spec.width = 240, spec.height = 180, spec.azimuth = 30, spec.elevation = 25;
  const PinholeCamera cam = scene.camera(spec);
  const FeatureLines l = scene.lines(scene.render(cam), cam);
  // The cube's 12 edges, each with its two faces' outward normals (axis ±1): inner where both
  // faces face the eye, outline where one does.
  std::vector<std::array<Vec3, 2>> inner, outline;
  const auto facing = [&](int axis, double sign) {
    Vec3 centre = c;
    centre[std::size_t(axis)] += sign;
    Vec3 n{0, 0, 0};
    n[std::size_t(axis)] = sign;
    return dot(n, sub(cam.eye, centre)) > 0;
  };
  for (int a = 0; a < 3; ++a)  // edges along axis a
    for (double s1 : {-1.0, 1.0})
      for (double s2 : {-1.0, 1.0}) {
        const int b = (a + 1) % 3, d = (a + 2) % 3;
        Vec3 p0 = c, p1 = c;
        p0[std::size_t(a)] -= 1, p1[std::size_t(a)] += 1;
        p0[std::size_t(b)] += s1, p1[std::size_t(b)] += s1;
        p0[std::size_t(d)] += s2, p1[std::size_t(d)] += s2;
        const int seen = facing(b, s1) + facing(d, s2);
        if (seen == 2) inner.push_back({cam.project(p0), cam.project(p1)});
        if (seen == 1) outline.push_back({cam.project(p0), cam.project(p1)});
      }
  ASSERT_EQ(inner.size(), 3u);  // a generic view of a cube: 3 faces, 3 inner edges, 6 outline
  ASSERT_EQ(outline.size(), 6u);
  const auto near = [&](const std::vector<std::array<Vec3, 2>>& edges, double x, double y) {
    double d = INFINITY;
    for (const auto& e : edges) d = std::min(d, segment_distance(x, y, e[0], e[1]));
    return d;
  };
  std::size_t creases = 0;
  for (int y = 0; y < 180; ++y)
    for (int x = 0; x < 240; ++x) {
      if (l.crease.at(x, y) > 0) {
        ++creases;
        EXPECT_LT(near(inner, x + 0.5, y + 0.5), 1.5) << "crease at " << x << "," << y;
      }
      if (l.silhouette.at(x, y) > 0) {
        EXPECT_LT(near(outline, x + 0.5, y + 0.5), 1.5) << "silhouette at " << x << "," << y;
      }
    }
  // Along every inner edge (but its ends), a crease pixel within 1.5 px.
  for (const auto& e : inner)
    for (int i = 1; i < 20; ++i) {
      const double t = 0.1 + 0.8 * i / 20, x = e[0][0] + t * (e[1][0] - e[0][0]),
                   y = e[0][1] + t * (e[1][1] - e[0][1]);
      bool found = false;
      for (int yy = int(y - 2); yy <= int(y + 2); ++yy)
        for (int xx = int(x - 2); xx <= int(x + 2); ++xx)
          if (xx >= 0 && yy >= 0 && xx < 240 && yy < 180 && l.crease.at(xx, yy) > 0 &&
              std::hypot(xx + 0.5 - x, yy + 0.5 - y) < 1.5)
            found = true;
      EXPECT_TRUE(found) << "no crease near " << x << "," << y;
    }
  EXPECT_GT(creases, 50u);
}

TEST(MeshView, InnerSilhouetteBetweenTwoSpheres) {
  const Vec3 cb{0, 0, 0}, cf{0.7, 0.4, 2.2};
  const double rb = 1, rf = 0.45;
  TriangleMesh m = sphere(cb, rb, 4);
  append(m, sphere(cf, rf, 4));
  const std::size_t back_triangles = 20 * 256;
  const MeshScene scene(m);
  CameraSpec spec;
  spec.width = 200, spec.height = 150, spec.azimuth = 0, spec.elevation = 0;
  const PinholeCamera cam = scene.camera(spec);
  const MeshFrame f = scene.render(cam);
  const FeatureLines l = scene.lines(f, cam);
  // Which sphere the ray through (x, y) meets first, analytically: 0 none, 1 back, 2 front.
  const auto label = [&](double x, double y) {
    const Vec3 u = screen_ray(cam, x, y);
    const double tb = ray_sphere(cam.eye, u, cb, rb), tf = ray_sphere(cam.eye, u, cf, rf);
    return tf > 0 ? 2 : tb > 0 ? 1 : 0;
  };
  const auto near_boundary = [&](double x, double y, int a, int b) {  // labels a and b meet
    bool sa = false, sb = false;
    for (double dy : {-1.5, -0.75, 0.0, 0.75, 1.5})
      for (double dx : {-1.5, -0.75, 0.0, 0.75, 1.5}) {
        const int v = label(x + dx, y + dy);
        sa |= v == a, sb |= v == b;
      }
    return sa && sb;
  };
  std::size_t inner = 0, inner_expected = 0, inner_found = 0;
  for (int y = 0; y < 150; ++y)
    for (int x = 0; x < 200; ++x) {
      const std::size_t k = std::size_t(y) * 200 + x;
      EXPECT_EQ(l.crease.at(x, y), 0.f);  // smooth spheres
      const double px = x + 0.5, py = y + 0.5;
      if (l.silhouette.at(x, y) > 0) {
        EXPECT_TRUE(near_boundary(px, py, 0, 1) || near_boundary(px, py, 0, 2) ||
                    near_boundary(px, py, 1, 2))
            << x << "," << y;
        // The line pixel is the nearer one: on the front sphere along the inner outline.
        if (near_boundary(px, py, 1, 2) && !near_boundary(px, py, 0, 1)) {
          ++inner;
          EXPECT_GE(std::size_t(f.triangle[k]), back_triangles) << x << "," << y;
        }
      }
      // Where the analytic front meets the analytic back between 4-neighbours, a line pixel in
      // the 3×3 around.
      if (label(px, py) == 2 && (label(px + 1, py) == 1 || label(px, py + 1) == 1 ||
                                 label(px - 1, py) == 1 || label(px, py - 1) == 1)) {
        ++inner_expected;
        bool found = false;
        for (int yy = std::max(0, y - 1); yy <= std::min(149, y + 1); ++yy)
          for (int xx = std::max(0, x - 1); xx <= std::min(199, x + 1); ++xx)
            found |= l.silhouette.at(xx, yy) > 0;
        inner_found += found;
      }
    }
  EXPECT_GT(inner_expected, 30u);
  EXPECT_EQ(inner_found, inner_expected);
  EXPECT_GT(inner, 30u);
}

TEST(MeshView, RenderDoesNotDependOnTheThreadCount) {
  const MeshScene scene(sphere(kC, 1, 3));
  const PinholeCamera cam = scene.camera({});
  const MeshFrame a = scene.render(cam);
  MeshFrame b;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    b = scene.render(cam);
  }
  EXPECT_EQ(a.triangle, b.triangle);
  EXPECT_EQ(a.depth, b.depth);
  EXPECT_EQ(a.normal.data, b.normal.data);
  EXPECT_EQ(a.shading.data, b.shading.data);
  EXPECT_EQ(a.hits, b.hits);
}

TEST(MeshView, FacesAreTwoSided) {
  // The same sphere with every triangle turned over: the same picture.
  TriangleMesh m = sphere(kC, 1, 3), flipped = m;
  for (std::size_t t = 0; t < flipped.triangle_count(); ++t)
    std::swap(flipped.triangles[3 * t + 1], flipped.triangles[3 * t + 2]);
  const MeshScene a(m), b(flipped);
  CameraSpec spec;
  spec.width = 80, spec.height = 60;
  const PinholeCamera cam = a.camera(spec);
  const MeshFrame fa = a.render(cam), fb = b.render(cam);
  EXPECT_EQ(fa.triangle, fb.triangle);
  for (std::size_t k = 0; k < fa.normal.data.size(); ++k)
    EXPECT_NEAR(fa.normal.data[k], fb.normal.data[k], 1e-6);
  for (std::size_t k = 0; k < fa.shading.data.size(); ++k)
    EXPECT_NEAR(fa.shading.data[k], fb.shading.data[k], 1e-6);
  const Vec3 na = a.face_normal(5), nb = b.face_normal(5);
  EXPECT_NEAR(dot(na, nb), -1, 1e-12);
}

TEST(MeshView, CornerNormalsFollowTheCreaseAngle) {
  // A cube: with crease 40° its faces are flat (the shading normal is the face normal); with
  // 180° every corner averages the three faces around it.
  const MeshScene sharp(cube({0, 0, 0}), 40), round(cube({0, 0, 0}), 180);
  CameraSpec spec;
  spec.width = 64, spec.height = 48;
  const PinholeCamera cam = sharp.camera(spec);
  const MeshFrame fs = sharp.render(cam), fr = round.render(cam);
  std::size_t curved = 0;
  for (std::size_t k = 0; k < fs.triangle.size(); ++k) {
    if (fs.triangle[k] < 0) continue;
    Vec3 n = sharp.face_normal(std::size_t(fs.triangle[k]));
    if (dot(n, sub(cam.eye, {0, 0, 0})) < 0) n = {-n[0], -n[1], -n[2]};
    const Vec3 ne = cam.to_eye(n);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(fs.normal.plane(c)[k], ne[std::size_t(c)], 1e-6);
    const Vec3 nr{fr.normal.plane(0)[k], fr.normal.plane(1)[k], fr.normal.plane(2)[k]};
    curved += dot(nr, ne) < 0.999;
  }
  EXPECT_GT(curved, fs.hits / 2);
  // The face normal: unit, outward for this cube.
  const Vec3 n0 = sharp.face_normal(0);
  EXPECT_NEAR(n0[2], -1, 1e-12);
}

TEST(MeshView, BadInputIsRefusedWithAClearMessage) {
  const auto msg = [](const std::function<void()>& f) { return test::error_of(f); };
  EXPECT_NE(msg([] { MeshScene s{TriangleMesh{}}; }).find("no triangles"), std::string::npos);
  TriangleMesh m = cube({0, 0, 0});
  m.positions[4] = NAN;
  EXPECT_NE(msg([&] { MeshScene s(m); }).find("vertex 1 has a non-finite"), std::string::npos);
  m = cube({0, 0, 0});
  m.triangles[7] = 8;
  EXPECT_NE(msg([&] { MeshScene s(m); }).find("triangle 2 refers to vertex 8 of 8"),
            std::string::npos);
  EXPECT_NE(msg([] {
              MeshScene s(cube({0, 0, 0}), 181);
            }).find("crease angle 181"),
            std::string::npos);
  TriangleMesh flat;
  flat.positions = {0, 0, 0, 1, 0, 0, 2, 0, 0};
  flat.triangles = {0, 1, 2};
  EXPECT_NE(msg([&] { MeshScene s(flat); }).find("zero area"), std::string::npos);

  for (const char* bad : {"", "30", "30,95", "a,b", "30,20,200", "30,20,1", "1,2,3,4", "30,,20"})
    EXPECT_NE(msg([&] { parse_camera(bad); }).find("expected AZIMUTH,ELEVATION"), std::string::npos)
        << bad;
  const CameraSpec c = parse_camera(" -40 , 10.5 ,35");
  EXPECT_EQ(c.azimuth, -40);
  EXPECT_EQ(c.elevation, 10.5);
  EXPECT_EQ(c.fov, 35);
  EXPECT_EQ(parse_camera("1,2").fov, CameraSpec{}.fov);
  for (const char* bad : {"y", "w:2", "0,0,0:2", "y:abc", "y:400", "1,2:3", ":3", "y:nan"})
    EXPECT_NE(msg([&] { parse_rotation(bad); }).find("expected AXIS:DEGREES"), std::string::npos)
        << bad;
  EXPECT_NE(msg([] { parse_rotation("w:2"); }).find("'w:2'"), std::string::npos);
  const Spin s = parse_rotation("1,1,0:-3");
  EXPECT_NEAR(s.axis[0], std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(s.axis[1], std::sqrt(0.5), 1e-15);
  EXPECT_EQ(s.axis[2], 0);
  EXPECT_EQ(s.degrees_per_frame, -3);
  EXPECT_EQ(parse_rotation("z:2").axis, (Vec3{0, 0, 1}));

  const MeshScene scene(cube({0, 0, 0}));
  CameraSpec spec;
  spec.width = 8;
  EXPECT_NE(msg([&] { scene.camera(spec); }).find("image size 8x480"), std::string::npos);
  spec = {};
  spec.up = 'w';
  EXPECT_NE(msg([&] { scene.camera(spec); }).find("up axis 'w'"), std::string::npos);
  EXPECT_NE(msg([&] {
              scene.camera({}, {{0, 0, 0}, 1}, 3);
            }).find("axis is zero"),
            std::string::npos);
  ShadingModel sm;
  sm.ambient = 2;
  EXPECT_NE(msg([&] { scene.render(scene.camera({}), sm); }).find("ambient 2"), std::string::npos);
  EXPECT_NE(msg([&] { scene.face_normal(12); }).find("triangle 12 of 12"), std::string::npos);
}

}  // namespace
}  // namespace bbn
