// bbn animate's stylizer (paper, Section 6.4, Eq. 15): samples tied to a turning object move as
// the projection predicts, no conflicts per frame (brute force), coherence, determinism, the
// baselines' defining properties and bad input.
#include "bbn/apps/animate.hpp"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <numbers>

#include "bbn/core/error.hpp"
#include "support/helpers.hpp"
#include "support/icosphere.hpp"

namespace bbn {
namespace {

AnimateOptions small_options(AnimateMethod m = AnimateMethod::Cross) {
  AnimateOptions o;
  o.method = m;
  o.stipple.dots = 600;
  o.camera.width = 160, o.camera.height = 120;
  o.spin = Spin{{0, 1, 0}, 3};
  o.measure = false;
  return o;
}

// A bumpy sphere: an icosphere with a ridge, so that normals and shading vary and turning it
// changes what the camera sees.
TriangleMesh bumpy_sphere() {
  TriangleMesh m = test::icosphere(4);
  for (std::size_t i = 0; i < m.vertex_count(); ++i) {
    double* p = &m.positions[3 * i];
    const double s = 1 + 0.15 * std::cos(5 * std::atan2(p[2], p[0])) * (1 - p[1] * p[1]);
    for (int k = 0; k < 3; ++k) p[k] *= s;
  }
  return m;
}

// p turned by `deg` degrees about the unit axis a through c (right-handed, Rodrigues).
Vec3 turned(const Vec3& p, const Vec3& a, const Vec3& c, double deg) {
  const double t = deg * std::numbers::pi / 180, co = std::cos(t), si = std::sin(t);
  const Vec3 v{p[0] - c[0], p[1] - c[1], p[2] - c[2]};
  const double d = a[0] * v[0] + a[1] * v[1] + a[2] * v[2];
  const Vec3 x{a[1] * v[2] - a[2] * v[1], a[2] * v[0] - a[0] * v[2], a[0] * v[1] - a[1] * v[0]};
  Vec3 out;
  for (int k = 0; k < 3; ++k) out[k] = c[k] + v[k] * co + x[k] * si + a[k] * d * (1 - co);
  return out;
}

// Every pair of the current samples against the conflict rule, by brute force: the bilateral
// distance on (positions, features) against the mean of the two radii.
std::size_t brute_force_conflicts(const StippleResult& r) {
  const SampleSet& s = r.sampling.samples;
  const BilateralMetric& m = r.bilateral;
  std::size_t bad = 0;
  for (std::size_t i = 0; i < s.size(); ++i)
    for (std::size_t j = i + 1; j < s.size(); ++j) {
      double dp = 0, dv = 0;
      for (int k = 0; k < 2; ++k)
        dp += std::pow(s.positions[2 * i + k] - s.positions[2 * j + k], 2);
      for (int k = 0; k < s.feature_dim && !m.spatial_only(); ++k)
        dv += std::pow(s.features[s.feature_dim * i + k] - s.features[s.feature_dim * j + k], 2);
      const double d = std::sqrt(dp / (m.sigma_p * m.sigma_p) +
                                 (m.spatial_only() ? 0 : dv / (m.sigma_v * m.sigma_v)));
      const double threshold = 0.5 * (s.radius[i] + s.radius[j]);
      bad += d < threshold * (1 - 1e-9);
    }
  return bad;
}

TEST(Animate, SamplesTiedToTheObjectMoveAsTheProjectionPredicts) {
  const TriangleMesh mesh = bumpy_sphere();
  MeshAnimator a(mesh, small_options());
  a.step();
  const PinholeCamera cam0 = a.camera();
  const std::vector<std::uint64_t> ids0 = a.ids();
  const std::vector<double> pts0 = a.surface_points();
  a.step();
  const StippleResult& r = a.current();
  const Vec3 c = a.scene().centre();
  std::size_t checked = 0;
  double worst = 0;
  for (std::size_t i = 0; i < r.size(); ++i) {
    const auto it = std::find(ids0.begin(), ids0.end(), a.ids()[i]);
    if (it == ids0.end()) continue;
    const double* p = &pts0[3 * std::size_t(it - ids0.begin())];
    if (std::isnan(p[0])) continue;
    // The object turned by 3° about y through its centre, seen by frame 0's (fixed) camera.
    const Vec3 q = cam0.project(turned({p[0], p[1], p[2]}, {0, 1, 0}, c, 3));
    worst = std::max(worst, std::hypot(q[0] - r.x_px(i), q[1] - r.y_px(i)));
    ++checked;
  }
  EXPECT_GT(checked, r.size() / 2);
  EXPECT_LT(worst, 1e-3) << "pixels";
}

TEST(Animate, NoConflictsInAnyFrame) {
  const TriangleMesh mesh = bumpy_sphere();
  for (AnimateMethod m : {AnimateMethod::Cross, AnimateMethod::Plain, AnimateMethod::Screen}) {
    AnimateOptions o = small_options(m);
    MeshAnimator a(mesh, o);
    for (int f = 0; f < 4; ++f) {
      a.step();
      ASSERT_GT(a.current().size(), 200u);
      EXPECT_EQ(brute_force_conflicts(a.current()), 0u) << to_string(m) << " frame " << f;
    }
  }
}

// Survival: a still object keeps every sample (tracking, visibility and the conflict test agree
// from frame to frame); a turning one keeps most. The bands are this mesh's at 1° a frame
// (docs/EXPERIMENTS.md has the CGAL meshes: bilateral sets lose more along the outlines, where
// they gather and where the surface slides under the screen fastest).
TEST(Animate, Survival) {
  const TriangleMesh mesh = bumpy_sphere();
  for (AnimateMethod m : {AnimateMethod::Cross, AnimateMethod::Plain}) {
    for (double deg : {0.0, 1.0}) {
      AnimateOptions o = small_options(m);
      o.spin.degrees_per_frame = deg;
      MeshAnimator a(mesh, o);
      double min_survival = 1;
      for (int f = 0; f < 5; ++f) {
        a.step();
        if (f > 0) min_survival = std::min(min_survival, a.stats().survival);
      }
      const double band = deg == 0 ? 0.99 : m == AnimateMethod::Plain ? 0.85 : 0.75;
      EXPECT_GE(min_survival, band) << to_string(m) << " at " << deg << "° a frame";
    }
  }
}

TEST(Animate, CrossFeaturesAreShadingAndEyeNormals) {
  // Eq. 15: v = (α·c, n). Sample features are the frame's at the sample's pixel (a fitted field,
  // so compare loosely) and α scales only the first.
  const TriangleMesh mesh = bumpy_sphere();
  AnimateOptions o = small_options();
  o.alpha = 2;
  MeshAnimator a(mesh, o);
  a.step();
  const StippleResult& r = a.current();
  const MeshFrame& f = a.frame();
  ASSERT_EQ(r.sampling.samples.feature_dim, 4);
  double err_c = 0, err_n = 0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < r.size(); ++i) {
    const int x = int(r.x_px(i)), y = int(r.y_px(i));
    // Away from the outline: the feature field is a local fit over 7×7 pixels (Appendix B).
    bool inside = true;
    for (int dy = -3; dy <= 3; ++dy)
      for (int dx = -3; dx <= 3; ++dx) {
        const int xx = std::clamp(x + dx, 0, f.width - 1), yy = std::clamp(y + dy, 0, f.height - 1);
        inside = inside && f.triangle[std::size_t(yy) * f.width + xx] >= 0;
      }
    if (!inside) continue;
    const auto v = r.sampling.samples.feature(i);
    err_c += std::abs(v[0] - 2 * f.shading.at(x, y));
    for (int k = 0; k < 3; ++k) err_n += std::abs(v[1 + k] - f.normal.at(x, y, k));
    ++n;
  }
  ASSERT_GT(n, 100u);
  EXPECT_LT(err_c / double(n), 0.05);
  EXPECT_LT(err_n / double(3 * n), 0.05);
}

TEST(Animate, BackgroundSamplesStayOnTheScreen) {
  const TriangleMesh mesh = bumpy_sphere();
  AnimateOptions o = small_options();
  o.shading.background = 0.6;  // a grey ground gets dots too
  MeshAnimator a(mesh, o);
  a.step();
  std::vector<std::pair<std::uint64_t, std::array<double, 2>>> ground;
  for (std::size_t i = 0; i < a.current().size(); ++i)
    if (std::isnan(a.surface_points()[3 * i]))
      ground.push_back({a.ids()[i], {a.current().x_px(i), a.current().y_px(i)}});
  ASSERT_GT(ground.size(), 50u);
  a.step();
  std::size_t same = 0;
  for (std::size_t i = 0; i < a.current().size(); ++i)
    for (const auto& [id, xy] : ground)
      if (id == a.ids()[i]) {
        EXPECT_NEAR(a.current().x_px(i), xy[0], 1e-9);
        EXPECT_NEAR(a.current().y_px(i), xy[1], 1e-9);
        EXPECT_TRUE(std::isnan(a.surface_points()[3 * i]));
        ++same;
      }
  EXPECT_GT(same, ground.size() * 8 / 10);
}

TEST(Animate, SameSeedSameSamplesAnyThreadCount) {
  const TriangleMesh mesh = bumpy_sphere();
  auto run = [&](int threads) {
    tbb::global_control gc(tbb::global_control::max_allowed_parallelism, threads);
    MeshAnimator a(mesh, small_options());
    std::vector<double> all;
    for (int f = 0; f < 3; ++f) {
      a.step();
      const auto& p = a.current().sampling.samples.positions;
      all.insert(all.end(), p.begin(), p.end());
      all.insert(all.end(), a.current().dot_radii.begin(), a.current().dot_radii.end());
    }
    return all;
  };
  const std::vector<double> one = run(1), two = run(2);
  ASSERT_EQ(one.size(), two.size());
  EXPECT_EQ(std::memcmp(one.data(), two.data(), one.size() * sizeof(double)), 0);
}

TEST(Animate, BaselinesBehaveAsDefined) {
  const TriangleMesh mesh = bumpy_sphere();
  // screen: every frame new (no temporal coherence).
  MeshAnimator s(mesh, small_options(AnimateMethod::Screen));
  s.step();
  const std::uint64_t last0 = s.ids().back();
  s.step();
  EXPECT_EQ(s.stats().survival, 0.0);
  EXPECT_GT(s.ids().front(), last0);
  EXPECT_EQ(s.current().sampling.samples.feature_dim, 1);  // v = c only
  // object: fixed to the surface, so a sample seen in both frames keeps its surface point, and
  // survival is what stays visible (high under a small turn).
  MeshAnimator ob(mesh, small_options(AnimateMethod::Object));
  ob.step();
  const std::size_t n0 = ob.current().size();
  EXPECT_GT(n0, 400u);
  EXPECT_LT(n0, 900u);  // about N = 600 seen
  const std::vector<std::uint64_t> ids0 = ob.ids();
  const std::vector<double> pts0 = ob.surface_points();
  ob.step();
  EXPECT_GT(ob.stats().survival, 0.9);
  for (std::size_t i = 0; i < ob.current().size(); ++i) {
    const auto it = std::find(ids0.begin(), ids0.end(), ob.ids()[i]);
    if (it == ids0.end()) continue;
    const std::size_t k = std::size_t(it - ids0.begin());
    for (int c = 0; c < 3; ++c) EXPECT_EQ(ob.surface_points()[3 * i + c], pts0[3 * k + c]);
  }
  // plain: σv = ∞ (no features in the metric).
  MeshAnimator p(mesh, small_options(AnimateMethod::Plain));
  p.step();
  EXPECT_TRUE(p.current().bilateral.spatial_only());
}

TEST(Animate, MeasuresReadSensibly) {
  const TriangleMesh mesh = bumpy_sphere();
  AnimateOptions o = small_options();
  o.measure = true;
  MeshAnimator a(mesh, o);
  a.step();
  a.step();
  const AnimateFrameStats& s = a.stats();
  EXPECT_GE(s.rho, 0.6);  // the conflict guarantee under the frame's own metric
  EXPECT_GT(s.tone_psnr, 15);
  EXPECT_GT(s.silhouette_area_fraction, 0);
  EXPECT_GT(s.silhouette_fraction, s.silhouette_area_fraction);  // dots gather at the outline
  EXPECT_GT(s.flicker, 0);
}

TEST(Animate, BadInput) {
  const AnimateOptions o = small_options();
  EXPECT_EQ(test::error_of([&] { MeshAnimator a(TriangleMesh{}, o); }),
            test::error_of([&] { MeshScene s(TriangleMesh{}); }));
  // A mesh the camera cannot see: two specks far apart, each smaller than a pixel.
  TriangleMesh specks;
  specks.positions = {0, 0, 0, 1e-6, 0, 0, 0, 1e-6, 0, 5, 5, 5, 5 + 1e-6, 5, 5, 5, 5 + 1e-6, 5};
  specks.triangles = {0, 1, 2, 3, 4, 5};
  EXPECT_NE(test::error_of([&] {
              MeshAnimator a(specks, o);
              a.step();
            }).find("sees nothing"),
            std::string::npos);
  AnimateOptions bad = o;
  bad.stipple.dots = 0;
  EXPECT_NE(test::error_of([&] { MeshAnimator a(bumpy_sphere(), bad); }).find("positive"),
            std::string::npos);
  bad = o, bad.alpha = -1;
  EXPECT_NE(test::error_of([&] { MeshAnimator a(bumpy_sphere(), bad); }).find("alpha"),
            std::string::npos);
  bad = o, bad.stipple.sigma_v = -2;
  EXPECT_NE(test::error_of([&] { MeshAnimator a(bumpy_sphere(), bad); }).find("σv"),
            std::string::npos);
}

}  // namespace
}  // namespace bbn
