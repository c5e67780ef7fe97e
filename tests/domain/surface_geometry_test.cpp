#include "bbn/domain/surface_geometry.hpp"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <random>
#include <utility>
#include <vector>

#include "bbn/core/error.hpp"

namespace bbn {
namespace {

constexpr double kPi = std::numbers::pi;

struct V3 {
  double x, y, z;
};
V3 sub(const double* a, const double* b) {
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}
V3 cross(V3 a, V3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
double dot(V3 a, V3 b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
double dot(const double* a, V3 b) {
  return a[0] * b.x + a[1] * b.y + a[2] * b.z;
}
double norm(const double* a) {
  return std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
}

// (1/6) Σ p·(q × r): the enclosed volume, positive when the triangles face outward.
double signed_volume(const TriangleMesh& m) {
  double v = 0;
  for (std::size_t t = 0; t < m.triangle_count(); ++t) {
    const double* p = m.vertex(m.triangles[3 * t]);
    const double* q = m.vertex(m.triangles[3 * t + 1]);
    const double* r = m.vertex(m.triangles[3 * t + 2]);
    v += dot(p, cross({q[0], q[1], q[2]}, {r[0], r[1], r[2]})) / 6;
  }
  return v;
}

double triangle_area(const TriangleMesh& m, std::size_t t) {
  const double* p = m.vertex(m.triangles[3 * t]);
  const V3 c =
      cross(sub(m.vertex(m.triangles[3 * t + 1]), p), sub(m.vertex(m.triangles[3 * t + 2]), p));
  return 0.5 * std::sqrt(dot(c, c));
}

double longest_edge(const TriangleMesh& m) {
  double l = 0;
  for (std::size_t t = 0; t < m.triangle_count(); ++t) {
    for (int e = 0; e < 3; ++e) {
      const V3 d =
          sub(m.vertex(m.triangles[3 * t + e]), m.vertex(m.triangles[3 * t + (e + 1) % 3]));
      l = std::max(l, std::sqrt(dot(d, d)));
    }
  }
  return l;
}

// Composite Simpson on [0, 1] with n (even) intervals.
template <class F>
double simpson(F f, int n) {
  double s = f(0.0) + f(1.0);
  for (int i = 1; i < n; ++i) s += (i % 2 ? 4 : 2) * f(static_cast<double>(i) / n);
  return s / (3.0 * n);
}

// Uniform points on a sphere (centre c, radius r) with their exact outward normals.
PointCloud sphere_cloud(std::size_t n, double r, V3 c, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g;
  PointCloud pc;
  for (std::size_t i = 0; i < n; ++i) {
    double v[3] = {g(rng), g(rng), g(rng)};
    const double l = norm(v);
    for (double& x : v) x /= l;
    pc.positions.insert(pc.positions.end(), {c.x + r * v[0], c.y + r * v[1], c.z + r * v[2]});
    pc.normals.insert(pc.normals.end(), {v[0], v[1], v[2]});
  }
  return pc;
}

}  // namespace

TEST(SurfaceGeometry, ParsesTheAnalyticSurfaceNames) {
  for (AnalyticSurface s : {AnalyticSurface::Plane, AnalyticSurface::Sine1, AnalyticSurface::Sine2,
                            AnalyticSurface::Cube}) {
    EXPECT_EQ(parse_analytic_surface(to_string(s)), s);
  }
  EXPECT_THROW(parse_analytic_surface("torus"), InputError);
  EXPECT_THROW(analytic_surface(AnalyticSurface::Cube, 0), InputError);
}

TEST(SurfaceGeometry, AnalyticAreasConvergeToTheClosedForms) {
  // Plane and cube are exact; the sines' areas ∫√(1 + |∇z|²) by Simpson's rule (independent of
  // the mesh), which the piecewise-linear meshes approach at second order in 1/resolution.
  EXPECT_NEAR(analytic_surface(AnalyticSurface::Plane, 7).area(), 1.0, 1e-13);
  EXPECT_NEAR(analytic_surface(AnalyticSurface::Cube, 5).area(), 6.0, 1e-12);
  const double a = 0.15, w = 4 * kPi;
  const double sine1 =
      simpson([&](double x) { return std::sqrt(1 + std::pow(a * w * std::cos(w * x), 2)); }, 20000);
  const double sine2 = simpson(
      [&](double y) {
        return simpson(
            [&](double x) {
              const double zx = a * w * std::cos(w * x) * std::sin(w * y);
              const double zy = a * w * std::sin(w * x) * std::cos(w * y);
              return std::sqrt(1 + zx * zx + zy * zy);
            },
            800);
      },
      800);
  EXPECT_GT(sine1, 1.3);  // sanity of the oracle: the sine is far from flat
  EXPECT_GT(sine2, 1.2);
  for (auto [s, exact] :
       {std::pair{AnalyticSurface::Sine1, sine1}, {AnalyticSurface::Sine2, sine2}}) {
    const double e128 = std::abs(analytic_surface(s, 128).area() - exact) / exact;
    const double e256 = std::abs(analytic_surface(s, 256).area() - exact) / exact;
    EXPECT_LT(e256, 2e-4) << to_string(s);
    EXPECT_NEAR(e128 / e256, 4.0, 0.4) << to_string(s);  // second order: the oracle is the limit
  }
}

TEST(SurfaceGeometry, CubeIsClosedAndFacesOutward) {
  for (int res : {1, 4, 7}) {
    const TriangleMesh m = analytic_surface(AnalyticSurface::Cube, res);
    EXPECT_EQ(m.triangle_count(), 12u * res * res);
    EXPECT_NEAR(signed_volume(m), 1.0, 1e-12) << res;
    // Watertight and consistently oriented: each directed edge once, with its reverse once.
    std::map<std::pair<std::uint32_t, std::uint32_t>, int> edges;
    for (std::size_t t = 0; t < m.triangle_count(); ++t) {
      for (int e = 0; e < 3; ++e)
        ++edges[{m.triangles[3 * t + e], m.triangles[3 * t + (e + 1) % 3]}];
    }
    for (const auto& [e, count] : edges) {
      ASSERT_EQ(count, 1);
      ASSERT_EQ(edges.count({e.second, e.first}), 1u);
    }
    const std::vector<double> n = face_normals(m);
    for (std::size_t t = 0; t < m.triangle_count(); ++t) {
      V3 c{-1.5, -1.5, -1.5};  // centroid − cube centre
      for (int k = 0; k < 3; ++k) {
        const double* p = m.vertex(m.triangles[3 * t + k]);
        c.x += p[0], c.y += p[1], c.z += p[2];
      }
      ASSERT_GT(dot(&n[3 * t], c), 0) << t;
      ASSERT_NEAR(norm(&n[3 * t]), 1.0, 1e-14);
    }
  }
  for (AnalyticSurface s :
       {AnalyticSurface::Plane, AnalyticSurface::Sine1, AnalyticSurface::Sine2}) {
    const std::vector<double> n = face_normals(analytic_surface(s, 16));
    for (std::size_t t = 0; t < n.size() / 3; ++t) ASSERT_GT(n[3 * t + 2], 0.3) << to_string(s);
  }
}

TEST(SurfaceGeometry, RefineKeepsAreaAndOrientationAndBoundsEdges) {
  TriangleMesh skew;  // one long thin triangle and one small one
  skew.positions = {0, 0, 0, 3, 0.1, 0, 0.2, 0.5, 0.3, 0.25, 0.55, 0.31};
  skew.triangles = {0, 1, 2, 2, 1, 3};
  for (const TriangleMesh& m : {analytic_surface(AnalyticSurface::Cube, 3),
                                analytic_surface(AnalyticSurface::Sine2, 5), skew}) {
    for (double h : {0.4, 0.05, 0.013}) {
      const TriangleMesh r = refine(m, h);
      EXPECT_NEAR(r.area(), m.area(), 1e-10 * m.area()) << h;  // rounding over 10⁵ terms
      EXPECT_LE(longest_edge(r), h * (1 + 1e-12)) << h;
      EXPECT_NEAR(signed_volume(r), signed_volume(m), 1e-10) << h;
      EXPECT_GE(r.triangle_count(), m.triangle_count());
      // Each sub-triangle keeps its parent's normal (the vector area Σ n·a is preserved).
      V3 va{0, 0, 0}, vb{0, 0, 0};
      const std::vector<double> nm = face_normals(m), nr = face_normals(r);
      for (std::size_t t = 0; t < r.triangle_count(); ++t) {
        const double a = triangle_area(r, t);
        va.x += a * nr[3 * t], va.y += a * nr[3 * t + 1], va.z += a * nr[3 * t + 2];
      }
      for (std::size_t t = 0; t < m.triangle_count(); ++t) {
        const double a = triangle_area(m, t);
        vb.x += a * nm[3 * t], vb.y += a * nm[3 * t + 1], vb.z += a * nm[3 * t + 2];
      }
      EXPECT_NEAR(va.x, vb.x, 1e-11);
      EXPECT_NEAR(va.y, vb.y, 1e-11);
      EXPECT_NEAR(va.z, vb.z, 1e-11);
    }
  }
  const TriangleMesh same = refine(skew, 10);  // nothing to split
  EXPECT_EQ(same.positions, skew.positions);
  EXPECT_EQ(same.triangles, skew.triangles);
  EXPECT_THROW(refine(skew, 0), InputError);
  EXPECT_THROW(refine(skew, 1e-9), InputError);  // absurd sizes fail cleanly
}

TEST(SurfaceGeometry, UnitAreaFrameGivesAreaOneAndMapsBack) {
  TriangleMesh m = analytic_surface(AnalyticSurface::Sine2, 20);
  for (std::size_t i = 0; i < m.positions.size(); ++i) {
    m.positions[i] = 3.7 * m.positions[i] + (i % 3 == 1 ? -20 : 5);
  }
  const TriangleMesh original = m;
  const SurfaceFrame f = unit_area_frame(m);
  apply_frame(f, m);
  EXPECT_NEAR(m.area(), 1.0, 1e-12);
  // The area-weighted centroid (brute force over the faces) is at the origin.
  double c[3] = {0, 0, 0};
  for (std::size_t t = 0; t < m.triangle_count(); ++t) {
    for (int k = 0; k < 3; ++k) {
      for (int v = 0; v < 3; ++v)
        c[k] += triangle_area(m, t) * m.vertex(m.triangles[3 * t + v])[k] / 3;
    }
  }
  for (double x : c) EXPECT_NEAR(x, 0.0, 1e-12);
  for (std::size_t i = 0; i < m.vertex_count(); ++i) {
    double p[3] = {m.positions[3 * i], m.positions[3 * i + 1], m.positions[3 * i + 2]};
    f.from_unit(p);
    for (int k = 0; k < 3; ++k) ASSERT_NEAR(p[k], original.positions[3 * i + k], 1e-12);
  }
  // A cloud with areas: the same frame rules.
  PointCloud pc = sphere_cloud(500, 2.0, {1, 2, 3}, 5);
  const std::vector<double> areas(pc.size(), 16 * kPi / 500);
  const SurfaceFrame g = unit_area_frame(pc, areas);
  EXPECT_NEAR(g.scale, 1 / std::sqrt(16 * kPi), 1e-12);
  const PointCloud before = pc;
  apply_frame(g, pc);
  EXPECT_EQ(pc.normals, before.normals);
  double q[3] = {pc.positions[0], pc.positions[1], pc.positions[2]};
  g.from_unit(q);
  EXPECT_NEAR(q[1], before.positions[1], 1e-12);
}

TEST(SurfaceGeometry, SmoothedNormalsEqualTheFaceNormalAwayFromEdges) {
  const TriangleMesh cube = analytic_surface(AnalyticSurface::Cube, 8);
  const double s = 0.1;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(s * 1.01, 1 - s * 1.01);
  std::vector<double> q;
  std::vector<V3> expect;
  for (int i = 0; i < 600; ++i) {
    const int face = i % 6, axis = face / 2;
    double p[3] = {u(rng), u(rng), u(rng)};
    p[axis] = face % 2;
    q.insert(q.end(), p, p + 3);
    V3 n{0, 0, 0};
    (axis == 0 ? n.x : axis == 1 ? n.y : n.z) = face % 2 ? 1 : -1;
    expect.push_back(n);
  }
  for (const TriangleMesh& ref : {cube, refine(cube, 0.02)}) {
    const std::vector<double> n = smoothed_normals(ref, q.data(), q.size() / 3, s);
    for (std::size_t i = 0; i < expect.size(); ++i) {
      ASSERT_NEAR(dot(&n[3 * i], expect[i]), 1.0, 1e-14) << i;
      ASSERT_NEAR(norm(&n[3 * i]), 1.0, 1e-14);
    }
  }
  // A query out of every face's reach gets the nearest face's normal.
  const double far[6] = {3, 0.5, 0.5, 0.4, -2, 0.6};
  const std::vector<double> n = smoothed_normals(cube, far, 2, s);
  EXPECT_NEAR(n[0], 1.0, 1e-14);
  EXPECT_NEAR(n[4], -1.0, 1e-14);
}

TEST(SurfaceGeometry, SmoothedNormalsTurnContinuouslyAcrossACubeEdge) {
  // The edge x = z = 1 between the faces x = 1 (n1 = +x) and z = 1 (n2 = +z), at y = 0.5. The
  // path runs along the surface, t < 0 on face x = 1 (at depth −t below the edge), t > 0 on face
  // z = 1. Faces larger than the scale (1/6 > s) exercise the quadrature split.
  const double s = 0.1;
  const V3 n1{1, 0, 0}, n2{0, 0, 1};
  const int steps = 800;
  std::vector<double> q, ts;
  for (int i = 0; i <= steps; ++i) {
    const double t = -2 * s + 4 * s * i / steps;
    ts.push_back(t);
    if (t <= 0) {
      q.insert(q.end(), {1.0, 0.5, 1 + t});
    } else {
      q.insert(q.end(), {1 - t, 0.5, 1.0});
    }
  }
  for (int res : {6, 40}) {
    const TriangleMesh cube = analytic_surface(AnalyticSurface::Cube, res);
    const std::vector<double> n = smoothed_normals(cube, q.data(), ts.size(), s);
    double prev = -1, band_lo = 1, band_hi = -1, max_step = 0;
    for (std::size_t i = 0; i < ts.size(); ++i) {
      const double* ni = &n[3 * i];
      ASSERT_NEAR(norm(ni), 1.0, 1e-14);
      ASSERT_NEAR(ni[1], 0.0, 1e-12);  // symmetric along the edge
      // In the plane of n1 and n2, between them; θ from n1 towards n2.
      EXPECT_GE(dot(ni, n1), -1e-15);
      EXPECT_GE(dot(ni, n2), -1e-15);
      const double theta = std::atan2(dot(ni, n2), dot(ni, n1)) * 180 / kPi;
      if (std::abs(ts[i]) >= s) {
        EXPECT_NEAR(theta, ts[i] < 0 ? 0.0 : 90.0, 1e-12) << ts[i];
      }
      if (theta > 1e-9 && theta < 90 - 1e-9) {
        band_lo = std::min(band_lo, ts[i]);
        band_hi = std::max(band_hi, ts[i]);
      }
      if (i > 0) {
        EXPECT_GE(theta, prev - 1e-12) << "not monotonic at t = " << ts[i] << ", res " << res;
        max_step = std::max(max_step, theta - prev);
      }
      prev = theta;
    }
    // On the edge: exactly the bisector (the criss-cross cube is mirror-symmetric there).
    const double* mid = &n[3 * (steps / 2)];
    EXPECT_NEAR(mid[0], std::sqrt(0.5), 1e-12);
    EXPECT_NEAR(mid[2], std::sqrt(0.5), 1e-12);
    // The band where the normal turns is 2·scale wide (minus the distance from the edge to
    // the nearest quadrature points, at most a few % of s here).
    EXPECT_GT(band_hi - band_lo, 2 * s * 0.93) << res;
    EXPECT_LE(band_hi - band_lo, 2 * s) << res;
    // Continuous: no step of the path (s/200 long) turns the normal by more than 2°.
    EXPECT_LT(max_step, 2.0) << res;
  }
}

TEST(SurfaceGeometry, SmoothedNormalsAreTheBisectorOnEveryCubeEdge) {
  // At the midpoint of each of the 12 edges (away from the corners), the two faces mirror each
  // other across the edge (the criss-cross triangulation, even resolution), so the field is
  // (n1 + n2)/|n1 + n2| to rounding, whatever the faces' triangle orientation.
  const double s = 0.1;
  for (int res : {6, 12}) {
    const TriangleMesh cube = analytic_surface(AnalyticSurface::Cube, res);
    std::vector<double> q, expect;
    for (int a = 0; a < 3; ++a) {
      for (int hb = 0; hb < 2; ++hb) {
        for (int hc = 0; hc < 2; ++hc) {
          const int b = (a + 1) % 3, c = (a + 2) % 3;
          double p[3], n[3] = {0, 0, 0};
          p[a] = 0.43, p[b] = hb, p[c] = hc;
          n[b] = (hb ? 1 : -1) * std::sqrt(0.5), n[c] = (hc ? 1 : -1) * std::sqrt(0.5);
          q.insert(q.end(), p, p + 3);
          expect.insert(expect.end(), n, n + 3);
        }
      }
    }
    const std::vector<double> n = smoothed_normals(cube, q.data(), q.size() / 3, s);
    for (std::size_t i = 0; i < n.size(); ++i) EXPECT_NEAR(n[i], expect[i], 1e-12) << i / 3;
  }
}

TEST(SurfaceGeometry, SmoothedNormalsConvergeUnderRefinementOfTheReference) {
  // The quadrature of coarse faces (larger than the scale, or about it) against the same field
  // summed over a reference refined far below the scale: the same field within a fraction of a
  // degree across a crease (measured ≤ 0.35°).
  const double s = 0.1;
  std::vector<double> q;
  for (int i = 0; i <= 200; ++i) {
    const double t = -1.2 * s + 2.4 * s * i / 200;
    if (t <= 0) {
      q.insert(q.end(), {1.0, 0.37, 1 + t});
    } else {
      q.insert(q.end(), {1 - t, 0.37, 1.0});
    }
  }
  for (int res : {5, 7, 16}) {
    const TriangleMesh m = analytic_surface(AnalyticSurface::Cube, res);
    const std::vector<double> a = smoothed_normals(m, q.data(), q.size() / 3, s);
    const std::vector<double> b = smoothed_normals(refine(m, s / 12), q.data(), q.size() / 3, s);
    double worst = 0;
    for (std::size_t i = 0; i < q.size() / 3; ++i) {
      const double c = std::min(1.0, dot(&a[3 * i], {b[3 * i], b[3 * i + 1], b[3 * i + 2]}));
      worst = std::max(worst, std::acos(c) * 180 / kPi);
    }
    EXPECT_LT(worst, 0.5) << res;
  }
}

TEST(SurfaceGeometry, NormalFieldAndAreasDoNotDependOnTheThreadCount) {
  const TriangleMesh cube = analytic_surface(AnalyticSurface::Cube, 10);
  const TriangleMesh fine = refine(cube, 0.03);
  const std::vector<double> many =
      smoothed_normals(cube, fine.positions.data(), fine.vertex_count(), 0.07);
  const PointCloud pc = sphere_cloud(20000, 0.5, {0, 0, 0}, 2);
  const std::vector<double> areas = point_areas(pc);
  const std::vector<double> cloud_n = smoothed_normals(pc, areas, 0.05);
  const std::vector<double> factors = lifted_area_factors(pc, cloud_n, 0.05, 1, 3);
  {
    tbb::global_control g(tbb::global_control::max_allowed_parallelism, 1);
    EXPECT_EQ(smoothed_normals(cube, fine.positions.data(), fine.vertex_count(), 0.07), many);
    EXPECT_EQ(point_areas(pc), areas);
    EXPECT_EQ(smoothed_normals(pc, areas, 0.05), cloud_n);
    EXPECT_EQ(lifted_area_factors(pc, cloud_n, 0.05, 1, 3), factors);
  }
}

TEST(SurfaceGeometry, PointAreasSumToTheSurfaceArea) {
  // Uniform random points: on a sphere (closed, the estimator is unbiased) and on the unit square
  // (open: biased up along the border, where half the neighbourhood is missing).
  const std::size_t n = 40000;
  const double r = 0.7;
  const PointCloud sphere = sphere_cloud(n, r, {0.1, 0.2, 0.3}, 11);
  const std::vector<double> a = point_areas(sphere);
  double total = 0, sq = 0;
  for (double x : a) total += x, sq += x * x;
  const double exact = 4 * kPi * r * r;
  const double mean = total / n, spread = std::sqrt(sq / n - mean * mean) / mean;
  EXPECT_NEAR(total / exact, 1.0, 0.01);
  EXPECT_LT(spread, 0.25);  // the raw π·r_k²/k alone spreads by 1/√12 ≈ 0.29
  EXPECT_GT(*std::min_element(a.begin(), a.end()), 0);
  PointCloud square;
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<double> u(0, 1);
  for (std::size_t i = 0; i < n; ++i)
    square.positions.insert(square.positions.end(), {u(rng), u(rng), 0.0});
  const std::vector<double> b = point_areas(square);
  double tb = 0;
  for (double x : b) tb += x;
  EXPECT_NEAR(tb, 1.0, 0.03);
  RecordProperty("sphere_area_ratio", std::to_string(total / exact));
  RecordProperty("square_area_ratio", std::to_string(tb));
  std::printf("point_areas: sphere total/exact %.5f (spread %.3f), square %.5f\n", total / exact,
              spread, tb);
}

TEST(SurfaceGeometry, LiftedAreaFactorsMatchSphereAndCylinderClosedForms) {
  // Exact normals: on a sphere of radius R the tangent gradient of n is I/R, so
  // √det(I + GᵀG·σp²/σv²) = 1 + σp²/(σv²R²); on a cylinder only one direction turns:
  // √(1 + σp²/(σv²R²)).
  const double R = 0.5, sp = 1, sv = 2;
  const PointCloud sphere = sphere_cloud(20000, R, {0.3, -0.1, 0.2}, 7);
  const std::vector<double> fs = lifted_area_factors(sphere, sphere.normals, 0.06, sp, sv);
  const double expect_s = 1 + sp * sp / (sv * sv * R * R);
  for (double f : fs) ASSERT_NEAR(f, expect_s, 1e-9 * expect_s);
  PointCloud cyl;
  std::mt19937_64 rng(8);
  std::uniform_real_distribution<double> u(0, 1);
  for (int i = 0; i < 20000; ++i) {
    const double phi = 2 * kPi * u(rng), z = 2 * u(rng);
    cyl.positions.insert(cyl.positions.end(), {R * std::cos(phi), R * std::sin(phi), z});
    cyl.normals.insert(cyl.normals.end(), {std::cos(phi), std::sin(phi), 0.0});
  }
  const std::vector<double> fc = lifted_area_factors(cyl, cyl.normals, 0.06, sp, sv);
  const double expect_c = std::sqrt(1 + sp * sp / (sv * sv * R * R));
  for (double f : fc) ASSERT_NEAR(f, expect_c, 1e-9 * expect_c);
  // Spatial only (σv = ∞) and a flat cloud: no turning, factor 1.
  for (double f : lifted_area_factors(cyl, cyl.normals, 0.06, sp, INFINITY)) ASSERT_EQ(f, 1.0);
  PointCloud flat;
  for (int i = 0; i < 2000; ++i) {
    flat.positions.insert(flat.positions.end(), {u(rng), u(rng), 0.0});
    flat.normals.insert(flat.normals.end(), {0.0, 0.0, 1.0});
  }
  for (double f : lifted_area_factors(flat, flat.normals, 0.1, sp, sv)) ASSERT_EQ(f, 1.0);
}

TEST(SurfaceGeometry, SmoothedNormalsOnACloudTurnAcrossACubeEdge) {
  // Random points on the cube with their face normals, areas estimated: in a face's interior the
  // field is the face normal; on an edge (mid-way) close to the bisector.
  PointCloud pc;
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> u(0, 1);
  for (int i = 0; i < 36000; ++i) {
    const int face = i % 6, axis = face / 2;
    double p[3] = {u(rng), u(rng), u(rng)}, n[3] = {0, 0, 0};
    p[axis] = face % 2;
    n[axis] = face % 2 ? 1 : -1;
    pc.positions.insert(pc.positions.end(), p, p + 3);
    pc.normals.insert(pc.normals.end(), n, n + 3);
  }
  // Points on the edge x = z = 1 (away from the corners), each twice: sampled on both faces,
  // with either face's normal.
  const int on_edge = 120;
  for (int i = 0; i < on_edge; ++i) {
    pc.positions.insert(pc.positions.end(), {1.0, 0.2 + 0.6 * (i / 2) / (on_edge / 2), 1.0});
    pc.normals.insert(pc.normals.end(), {i % 2 ? 1.0 : 0.0, 0.0, i % 2 ? 0.0 : 1.0});
  }
  const std::vector<double> areas = point_areas(pc);
  const double s = 0.1;
  const std::vector<double> n = smoothed_normals(pc, areas, s);
  std::size_t far = 0;
  for (std::size_t i = 0; i + on_edge < pc.size(); ++i) {
    const double* p = &pc.positions[3 * i];
    bool interior = true;
    for (int k = 0; k < 3; ++k) {
      if (p[k] != 0 && p[k] != 1) interior = interior && p[k] > s && p[k] < 1 - s;
    }
    if (!interior) continue;
    ++far;
    ASSERT_NEAR(dot(&n[3 * i], {pc.normals[3 * i], pc.normals[3 * i + 1], pc.normals[3 * i + 2]}),
                1.0, 1e-14);
  }
  EXPECT_GT(far, 15000u);
  // On the edge: the bisector on average (no bias), each within the sampling noise of ~100
  // points a side.
  double mean = 0, worst = 0;
  for (std::size_t i = pc.size() - on_edge; i < pc.size(); ++i) {
    EXPECT_NEAR(norm(&n[3 * i]), 1.0, 1e-14);
    const double turn = std::atan2(n[3 * i + 2], n[3 * i]) * 180 / kPi;  // 45° is the bisector
    mean += (turn - 45) / on_edge;
    worst = std::max(worst, std::abs(turn - 45));
  }
  EXPECT_LT(std::abs(mean), 1.5);
  EXPECT_LT(worst, 10.0);
  std::printf("cloud edge normals: mean %.2f°, worst %.2f° off the bisector\n", mean, worst);
}

TEST(SurfaceGeometry, EstimatedNormalsOnASphereAreAccurateAndOutward) {
  PointCloud pc = sphere_cloud(5000, 1.0, {0.3, -0.2, 0.1}, 9);
  const std::vector<double> truth = pc.normals;
  pc.normals.clear();
  const std::size_t left = estimate_normals(pc);
  EXPECT_EQ(left, 0u);
  ASSERT_EQ(pc.normals.size(), truth.size());
  std::size_t good = 0, outward = 0;
  for (std::size_t i = 0; i < pc.size(); ++i) {
    const double c = dot(&pc.normals[3 * i], {truth[3 * i], truth[3 * i + 1], truth[3 * i + 2]});
    EXPECT_NEAR(norm(&pc.normals[3 * i]), 1.0, 1e-12);
    good += std::abs(c) > 0.99;
    outward += c > 0;
  }
  EXPECT_GE(good, pc.size() * 99 / 100);
  EXPECT_EQ(outward, pc.size());  // CGAL's seed: the highest point's normal turned up (outward)
}

TEST(SurfaceGeometry, ValidateRejectsBadInputNamingTheFile) {
  auto message = [](auto f) -> std::string {
    try {
      f();
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  };
  const TriangleMesh good = analytic_surface(AnalyticSurface::Plane, 2);
  EXPECT_NO_THROW(validate_mesh(good, "good.off"));
  TriangleMesh nan = good, zero = good, bad_index = good;
  nan.positions[4] = NAN;
  for (std::size_t i = 0; i < zero.positions.size(); i += 3)
    zero.positions[i + 1] = zero.positions[i];
  bad_index.triangles[5] = 99;
  for (const TriangleMesh& m : {TriangleMesh{}, nan, zero, bad_index}) {
    const std::string msg = message([&] { validate_mesh(m, "bunny.off"); });
    EXPECT_NE(msg.find("bunny.off"), std::string::npos) << msg;
  }
  EXPECT_NE(message([&] { validate_mesh(zero, "z.off"); }).find("zero area"), std::string::npos);
  EXPECT_NE(message([&] { validate_mesh(nan, "n.off"); }).find("non-finite"), std::string::npos);
  PointCloud ok = sphere_cloud(10, 1, {0, 0, 0}, 1);
  EXPECT_NO_THROW(validate_cloud(ok, "ok.xyz"));
  PointCloud pnan = ok, nnan = ok, same, count = ok;
  pnan.positions[7] = NAN;
  nnan.normals[2] = INFINITY;
  same.positions = {1, 2, 3, 1, 2, 3, 1, 2, 3};
  count.normals.resize(6);
  for (const PointCloud& c : {PointCloud{}, pnan, nnan, same, count}) {
    const std::string msg = message([&] { validate_cloud(c, "kitten.pwn"); });
    EXPECT_NE(msg.find("kitten.pwn"), std::string::npos) << msg;
  }
}

}  // namespace bbn
