// Dart throwing with a σv map (issue 19, domain/sigma_v_map.hpp): constant maps against the
// scalar σv bit for bit, the pair rule d² = |Δp|²/σp² + (k + k')/2·|Δv|²/σv² checked by brute
// force on varying maps, and the combinations that are refused.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <initializer_list>
#include <limits>
#include <vector>

#include "bbn/core/error.hpp"
#include "bbn/domain/anisotropy_field.hpp"
#include "bbn/domain/sigma_v_map.hpp"
#include "bbn/io/image.hpp"
#include "bbn/synthesis/dart_throwing.hpp"
#include "support/helpers.hpp"

namespace bbn {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

Raster rgb_image(int w, int h) {
  Raster img(w, h, 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      img.at(x, y, 0) = float(0.5 + 0.4 * std::sin(x * 0.11) * std::cos(y * 0.07));
      img.at(x, y, 1) = x > w / 2 ? 0.8f : 0.2f;
      img.at(x, y, 2) = float(0.3 + 0.4 * double(y) / h);
    }
  return img;
}

Raster grey_image(int w, int h) {
  Raster img(w, h, 1);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      img.at(x, y) =
          float(0.5 + 0.35 * std::sin(x * 0.13) * std::cos(y * 0.06) + (y > h / 2 ? 0.1 : -0.1));
  return img;
}

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  // (An empty vector's data() may be null, which memcmp must not get.)
  return a.size() == b.size() &&
         (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}

void expect_same_samples(const DartThrowingResult& a, const DartThrowingResult& b,
                         const char* what) {
  ASSERT_EQ(a.samples.size(), b.samples.size()) << what;
  EXPECT_TRUE(same_bits(a.samples.positions, b.samples.positions)) << what;
  EXPECT_TRUE(same_bits(a.samples.features, b.samples.features)) << what;
  EXPECT_TRUE(same_bits(a.samples.radius, b.samples.radius)) << what;
  EXPECT_EQ(a.attempts, b.attempts) << what;
  EXPECT_EQ(a.radius, b.radius) << what;
  EXPECT_EQ(a.lifted_area, b.lifted_area) << what;
}

// k(x) of a map given per pixel column (k_col), read as the map reads it: linear between column
// centres, clamped beyond the first and last (written out here, not the map's code).
double column_k(const std::vector<double>& k_col, double x, double pixel) {
  const double fx = x / pixel - 0.5;
  const int n = int(k_col.size());
  if (fx <= 0) return k_col[0];
  if (fx >= n - 1) return k_col[std::size_t(n - 1)];
  const int i = int(std::floor(fx));
  const double t = fx - i;
  return k_col[std::size_t(i)] * (1 - t) + k_col[std::size_t(i + 1)] * t;
}

// Smallest d(s, s') / threshold over all pairs, O(N²), with the pair rule written out:
// d² = |Δp|²/σp² + (k(s) + k(s'))/2 · |Δv|²/σv².
double min_weighted_ratio(const SampleSet& s, const BilateralMetric& m, double r, ConflictRule rule,
                          const std::vector<double>& k_col, double pixel) {
  const std::size_t n = s.size();
  std::vector<double> k(n);
  for (std::size_t i = 0; i < n; ++i) k[i] = column_k(k_col, s.positions[2 * i], pixel);
  double worst = kInf;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) {
      const double dx = s.positions[2 * i] - s.positions[2 * j];
      const double dy = s.positions[2 * i + 1] - s.positions[2 * j + 1];
      double dv2 = 0;
      for (int c = 0; c < s.feature_dim; ++c) {
        const double dv = s.features[i * s.feature_dim + c] - s.features[j * s.feature_dim + c];
        dv2 += dv * dv;
      }
      const double d2 = (dx * dx + dy * dy) / (m.sigma_p * m.sigma_p) +
                        0.5 * (k[i] + k[j]) * dv2 / (m.sigma_v * m.sigma_v);
      const double t = s.adaptive() ? conflict_threshold(rule, s.radius[i], s.radius[j]) : r;
      worst = std::min(worst, std::sqrt(d2) / t);
    }
  return worst;
}

DartThrowingOptions options(std::size_t n, double sv, std::uint64_t seed = 5) {
  DartThrowingOptions o;
  o.target_count = n;
  o.metric = BilateralMetric{1.0, sv};
  o.seed = seed;
  return o;
}

}  // namespace

// A constant map of 1 is today's run: camera.png at σv = 9, one radius and adaptive radii.
TEST(SigmaVMapDarts, ConstantOneIsTheScalarRunBitForBit) {
  const Raster camera =
      io::load_image(test::source_path("data/camera.png"), io::ImageChannels::Grey);
  const PlanarDomain cam = PlanarDomain::from_raster(camera);
  Raster importance(camera.width, camera.height, 1);
  for (std::size_t i = 0; i < importance.pixels(); ++i) importance.data[i] = 1.f - camera.data[i];
  const SigmaVMap one = SigmaVMap::constant(1);
  for (const Raster* imp : std::initializer_list<const Raster*>{nullptr, &importance}) {
    auto plain = options(1500, 9), mapped = options(1500, 9);
    plain.importance = mapped.importance = imp;
    mapped.sigma_v_map = &one;
    expect_same_samples(throw_darts(cam, plain), throw_darts(cam, mapped),
                        imp ? "camera adaptive" : "camera one radius");
  }
}

// A constant map M is σv·M: for M = 1 the same floats everywhere; for M = 2 and ½ too, since
// k = 1/M² is a power of two and every scaling by it is exact (the lifted features are v/σv in
// the map run and v/(σv·M) in the scalar one; each term k·Δq² equals (Δq/M)² bit for bit). A
// small RGB image (three channels: the per-channel sums in the same order), one radius and
// adaptive.
TEST(SigmaVMapDarts, ConstantMapIsTheScaledScalarSigmaVBitForBit) {
  const Raster img = rgb_image(64, 48);
  const PlanarDomain rgb = PlanarDomain::from_raster(img);
  Raster importance(64, 48, 1);
  for (std::size_t i = 0; i < importance.pixels(); ++i) importance.data[i] = 1.1f - img.data[i];
  for (const Raster* imp : std::initializer_list<const Raster*>{nullptr, &importance})
    for (const double M : {1.0, 2.0, 0.5}) {
      auto plain = options(600, 0.8 * M), mapped = options(600, 0.8);
      plain.importance = mapped.importance = imp;
      const SigmaVMap map = SigmaVMap::constant(M);
      mapped.sigma_v_map = &map;
      const std::string what = fmt::format("M {} adaptive {}", M, imp != nullptr);
      expect_same_samples(throw_darts(rgb, plain), throw_darts(rgb, mapped), what.c_str());
    }
}

// Varying maps: no pair closer than its threshold under the rule, checked by brute force with k
// from the map's definition; one radius and adaptive radii (where the culls use the per-cell
// bound of k).
TEST(SigmaVMapDarts, VaryingMapsHaveNoPairConflict) {
  const int W = 120, H = 90;
  const Raster img = grey_image(W, H);
  const PlanarDomain d = PlanarDomain::from_raster(img);
  Raster importance(W, H, 1);
  for (std::size_t i = 0; i < importance.pixels(); ++i) importance.data[i] = 1.1f - img.data[i];
  std::vector<double> halves(W), ramp(W);
  for (int x = 0; x < W; ++x) {
    halves[std::size_t(x)] = 2 * x + 1 < W ? 4.0 : 1.0 / 16;  // m = 0.5 | 4
    const double m = 0.25 * std::pow(16.0, (x + 0.5) / W);
    ramp[std::size_t(x)] = 1 / (m * m);
  }
  const SigmaVMap mh = SigmaVMap::halves(0.5, 4, W, H), mr = SigmaVMap::ramp(0.25, 4, W, H);
  for (const bool adaptive : {false, true})
    for (const SigmaVMap* map : {&mh, &mr}) {
      auto o = options(1800, 0.15);
      o.sigma_v_map = map;
      if (adaptive) o.importance = &importance;
      const auto r = throw_darts(d, o);
      ASSERT_EQ(r.samples.size(), 1800u);
      const double worst = min_weighted_ratio(r.samples, o.metric, r.radius, o.conflict,
                                              map == &mh ? halves : ramp, d.pixel_size());
      EXPECT_GE(worst, 1.0 - 1e-9) << map->description << " adaptive " << adaptive;
      EXPECT_LT(worst, 1.05) << "the closest pair sits at the radius: " << map->description;
    }
}

// m = ∞ on the right: the features are ignored there, so a pair on the right conflicts only by
// position — the brute force with k = 0 there finds no conflict, and the scalar rule with the
// features would (the right half is plain blue noise, denser across edges than bilateral).
TEST(SigmaVMapDarts, InfiniteMultiplierIgnoresTheFeatures) {
  const int W = 100, H = 100;
  Raster img(W, H, 1);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) img.at(x, y) = (y / 10) % 2 ? 0.9f : 0.1f;  // stripes
  const PlanarDomain d = PlanarDomain::from_raster(img);
  const SigmaVMap map = SigmaVMap::halves(1, kInf, W, H);
  auto o = options(1500, 0.1);
  o.sigma_v_map = &map;
  const auto r = throw_darts(d, o);
  std::vector<double> k(W);
  for (int x = 0; x < W; ++x) k[std::size_t(x)] = 2 * x + 1 < W ? 1.0 : 0.0;
  EXPECT_GE(min_weighted_ratio(r.samples, o.metric, r.radius, o.conflict, k, d.pixel_size()),
            1.0 - 1e-9);
  // Spatially, the right half is plain blue noise: its closest pair at the radius (a left pair
  // across a stripe edge may be much closer).
  SampleSet right(2, 1), left(2, 1);  // away from the seam, where k blends
  for (std::size_t i = 0; i < r.samples.size(); ++i) {
    const double x = r.samples.positions[2 * i];
    if (x > 0.4 * d.width() && x < 0.6 * d.width()) continue;
    SampleSet& s = x >= 0.6 * d.width() ? right : left;
    s.positions.push_back(x);
    s.positions.push_back(r.samples.positions[2 * i + 1]);
    s.features.push_back(r.samples.features[i]);
  }
  const BilateralMetric spatial = BilateralMetric::spatial();
  const double right_ratio = test::min_conflict_ratio(right, spatial, r.radius, o.conflict, false);
  const double left_ratio = test::min_conflict_ratio(left, spatial, r.radius, o.conflict, false);
  EXPECT_GE(right_ratio, 1.0 - 1e-9);
  EXPECT_LT(left_ratio, 0.7) << "features kept on the left: pairs across edges";
}

TEST(SigmaVMapDarts, CombinationsNotSupportedYetAreRefused) {
  const PlanarDomain d = PlanarDomain::from_raster(grey_image(40, 30));
  const SigmaVMap map = SigmaVMap::halves(1, 2, 40, 30);
  auto o = options(100, 0.2);
  o.sigma_v_map = &map;
  const auto F = AnisotropyField::constant(2, 0, d.width(), d.height(), false);
  o.anisotropy = &F;
  EXPECT_NE(test::error_of([&] { throw_darts(d, o); }).find("anisotropy"), std::string::npos);
  o.anisotropy = nullptr;
  SampleSet fixed(2, 0);
  fixed.positions = {0.1, 0.1};
  o.fixed = &fixed;
  o.radius = 0.1;
  EXPECT_NE(test::error_of([&] { throw_darts(d, o); }).find("fixed"), std::string::npos);
  o.fixed = nullptr;
  o.metric.sigma_v = kInf;
  EXPECT_NE(test::error_of([&] { throw_darts(d, o); }).find("finite σv"), std::string::npos);
  o.metric.sigma_v = 0.2;
  const SigmaVMap wrong = SigmaVMap::halves(1, 2, 30, 40);
  o.sigma_v_map = &wrong;
  EXPECT_NE(test::error_of([&] { throw_darts(d, o); }).find("grid"), std::string::npos);
}

}  // namespace bbn
