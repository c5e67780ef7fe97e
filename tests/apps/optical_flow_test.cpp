// Optical flow (DIS and Farnebäck through OpenCV's video module) against motions known in closed
// form: a smooth random texture, made here as a sum of sinusoids, translated by (3.4, −2.1) px or
// rotated about the centre; the flow of identical frames; and repeatability (the same bits for the
// same input, at 1 and 2 threads).
#include "bbn/apps/optical_flow.hpp"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>
#include <vector>

#include "bbn/core/error.hpp"

namespace bbn {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kW = 160, kH = 120;

// A smooth texture: 24 sinusoids of wavelengths 10-40 px in random directions (fixed seed).
struct Texture {
  struct Wave {
    double kx, ky, phase, amp;
  };
  std::vector<Wave> waves;
  Texture() {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(0, 1);
    for (int k = 0; k < 24; ++k) {
      const double wavelength = 10 + 30 * u(rng), dir = 2 * kPi * u(rng);
      waves.push_back({2 * kPi / wavelength * std::cos(dir), 2 * kPi / wavelength * std::sin(dir),
                       2 * kPi * u(rng), 0.5 + u(rng)});
    }
  }
  double operator()(double x, double y) const {
    double s = 0, a = 0;
    for (const Wave& w : waves) s += w.amp * std::sin(w.kx * x + w.ky * y + w.phase), a += w.amp;
    return 0.5 + 0.45 * s / std::sqrt(a * a / 4);  // about [0, 1]
  }
};

// A frame whose pixel (x, y) shows the texture at where(x, y), 8-bit.
std::vector<std::uint8_t> frame(const Texture& t,
                                const std::function<void(double&, double&)>& where) {
  std::vector<std::uint8_t> f(std::size_t(kW) * kH);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      double u = x, v = y;
      where(u, v);
      f[std::size_t(y) * kW + x] = std::uint8_t(std::lround(std::clamp(t(u, v), 0.0, 1.0) * 255));
    }
  return f;
}

struct FlowError {
  double mean = 0, p95 = 0;
};
// Endpoint error against `truth` over the interior (a 16-px border left out).
FlowError error_of(const Raster& flow,
                   const std::function<void(int, int, double&, double&)>& truth) {
  std::vector<double> e;
  for (int y = 16; y < kH - 16; ++y)
    for (int x = 16; x < kW - 16; ++x) {
      double dx, dy;
      truth(x, y, dx, dy);
      e.push_back(std::hypot(flow.at(x, y, 0) - dx, flow.at(x, y, 1) - dy));
    }
  FlowError r;
  for (double v : e) r.mean += v;
  r.mean /= double(e.size());
  std::sort(e.begin(), e.end());
  r.p95 = e[e.size() * 95 / 100];
  return r;
}

// Per method: interior endpoint error bounds (mean, 95th percentile), px. Measured: see the tests.
struct Bounds {
  FlowMethod method;
  double mean, p95;
};

}  // namespace

TEST(OpticalFlow, RecoversATranslation) {
  const Texture t;
  const double dx = 3.4, dy = -2.1;
  const auto prev = frame(t, [](double&, double&) {});
  // next(p) = prev(p − d): what is at p in prev is at p + d in next.
  const auto next = frame(t, [&](double& u, double& v) { u -= dx, v -= dy; });
  for (const Bounds b :
       {Bounds{FlowMethod::Dis, 0.1, 0.2}, Bounds{FlowMethod::Farneback, 0.05, 0.1}}) {
    OpticalFlow of(b.method);
    Raster flow;
    of.compute(prev.data(), next.data(), kW, kH, flow);
    ASSERT_EQ(flow.width, kW);
    ASSERT_EQ(flow.height, kH);
    ASSERT_EQ(flow.channels, 2);
    const FlowError e = error_of(flow, [&](int, int, double& fx, double& fy) { fx = dx, fy = dy; });
    std::printf("translation, %s: mean %.4f px, p95 %.4f px\n", to_string(b.method), e.mean, e.p95);
    EXPECT_LT(e.mean, b.mean) << to_string(b.method);
    EXPECT_LT(e.p95, b.p95) << to_string(b.method);
  }
}

TEST(OpticalFlow, RecoversASmallRotation) {
  const Texture t;
  const double a = 2.0 * kPi / 180, cx = kW / 2.0, cy = kH / 2.0;
  const auto prev = frame(t, [](double&, double&) {});
  // next(p) = prev(R⁻¹(p − c) + c): a point q of prev is at R(q − c) + c in next.
  const auto next = frame(t, [&](double& u, double& v) {
    const double x = u - cx, y = v - cy;
    u = cx + std::cos(a) * x + std::sin(a) * y, v = cy - std::sin(a) * x + std::cos(a) * y;
  });
  for (const Bounds b :
       {Bounds{FlowMethod::Dis, 0.15, 0.35}, Bounds{FlowMethod::Farneback, 0.15, 0.35}}) {
    OpticalFlow of(b.method);
    Raster flow;
    of.compute(prev.data(), next.data(), kW, kH, flow);
    const FlowError e = error_of(flow, [&](int x, int y, double& fx, double& fy) {
      const double u = x - cx, v = y - cy;
      fx = cx + std::cos(a) * u - std::sin(a) * v - x;
      fy = cy + std::sin(a) * u + std::cos(a) * v - y;
    });
    std::printf("rotation, %s: mean %.4f px, p95 %.4f px\n", to_string(b.method), e.mean, e.p95);
    EXPECT_LT(e.mean, b.mean) << to_string(b.method);
    EXPECT_LT(e.p95, b.p95) << to_string(b.method);
  }
}

TEST(OpticalFlow, IdenticalFramesHaveNoFlow) {
  const Texture t;
  const auto f = frame(t, [](double&, double&) {});
  // DIS: exactly 0 everywhere. Farnebäck: up to 0.12 px within 8 px of the border (its polynomial
  // fits run off the image), 0.002 px inside.
  for (const Bounds b :
       {Bounds{FlowMethod::Dis, 1e-6, 1e-6}, Bounds{FlowMethod::Farneback, 0.01, 0.2}}) {
    OpticalFlow of(b.method);
    Raster flow;
    of.compute(f.data(), f.data(), kW, kH, flow);
    float inside = 0, all = 0;
    for (int y = 0; y < kH; ++y)
      for (int x = 0; x < kW; ++x) {
        const float m = std::max(std::abs(flow.at(x, y, 0)), std::abs(flow.at(x, y, 1)));
        all = std::max(all, m);
        if (x >= 8 && y >= 8 && x < kW - 8 && y < kH - 8) inside = std::max(inside, m);
      }
    std::printf("identical frames, %s: max |flow| %.3g px inside, %.3g px in all\n",
                to_string(b.method), double(inside), double(all));
    EXPECT_LT(inside, b.mean) << to_string(b.method);
    EXPECT_LT(all, b.p95) << to_string(b.method);
  }
}

TEST(OpticalFlow, SameInputSameBitsAtAnyThreadCount) {
  const Texture t;
  const auto prev = frame(t, [](double&, double&) {});
  const auto next = frame(t, [](double& u, double& v) { u -= 1.3, v += 0.6; });
  for (FlowMethod m : {FlowMethod::Dis, FlowMethod::Farneback}) {
    OpticalFlow of(m);
    Raster a, b, c, d;
    of.compute(prev.data(), next.data(), kW, kH, a);
    of.compute(prev.data(), next.data(), kW, kH, b);  // the same object again (DIS keeps state)
    OpticalFlow fresh(m);
    fresh.compute(prev.data(), next.data(), kW, kH, c);
    {
      const tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
      OpticalFlow single(m);
      single.compute(prev.data(), next.data(), kW, kH, d);
    }
    EXPECT_EQ(a.data, b.data) << to_string(m);
    EXPECT_EQ(a.data, c.data) << to_string(m);
    EXPECT_EQ(a.data, d.data) << to_string(m) << ": 1 thread differs";
  }
}

TEST(OpticalFlow, BadInputIsRefused) {
  EXPECT_EQ(parse_flow_method("dis"), FlowMethod::Dis);
  EXPECT_EQ(parse_flow_method("farneback"), FlowMethod::Farneback);
  EXPECT_THROW(parse_flow_method("lucas-kanade"), InputError);
  EXPECT_STREQ(to_string(FlowMethod::Farneback), "farneback");
  OpticalFlow of;
  EXPECT_EQ(of.method(), FlowMethod::Dis);
  std::vector<std::uint8_t> f(64 * 64, 128);
  Raster flow;
  EXPECT_THROW(of.compute(f.data(), f.data(), 8, 8, flow), InputError);
  EXPECT_THROW(of.compute(nullptr, f.data(), 64, 64, flow), InputError);
  of.compute(f.data(), f.data(), 64, 64, flow);
  EXPECT_EQ(flow.width, 64);
}

}  // namespace bbn
