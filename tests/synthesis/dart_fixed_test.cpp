// Dart throwing from given samples (DartThrowingOptions::fixed) and evaluate_samples, on every
// path of the planar run: σv = ∞ with one radius (the fast path), σv = ∞ adaptive, bilateral with
// one radius, bilateral adaptive; toroidal and not. Oracles: brute-force pair tests, a run's own
// output, and counts per (lifted) area.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "bbn/analysis/spacing.hpp"
#include "bbn/core/error.hpp"
#include "bbn/io/image.hpp"
#include "bbn/synthesis/dart_throwing.hpp"
#include "support/helpers.hpp"

namespace bbn {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

struct Path {
  const char* name;
  double sigma_v;
  bool adaptive;
  ConflictRule rule;
};
const Path kPaths[] = {{"uniform", kInf, false, ConflictRule::Mean},
                       {"adaptive", kInf, true, ConflictRule::Mean},
                       {"bilateral", 0.2, false, ConflictRule::Mean},
                       {"bilateral adaptive", 0.2, true, ConflictRule::Max},
                       {"adaptive min", kInf, true, ConflictRule::Min}};

// An importance field on the domain's pixel grid: a ramp in x from 0.15 to 1.
Raster ramp_importance(const PlanarDomain& d) {
  Raster I(d.raster_width(), d.raster_height(), 1);
  for (int y = 0; y < I.height; ++y)
    for (int x = 0; x < I.width; ++x) I.at(x, y, 0) = float(0.15 + 0.85 * x / (I.width - 1));
  return I;
}

DartThrowingOptions options(const Path& p, std::size_t n, const Raster* importance) {
  DartThrowingOptions o;
  o.target_count = n;
  o.metric = BilateralMetric{1.0, p.sigma_v};
  o.conflict = p.rule;
  o.seed = 11;
  if (p.adaptive) o.importance = importance;
  return o;
}

// The samples of s whose x lies below `x_cut` (positions and nothing else: fixed samples need no
// more).
SampleSet left_of(const SampleSet& s, double x_cut) {
  SampleSet f(2, 0);
  for (std::size_t i = 0; i < s.size(); ++i)
    if (s.positions[2 * i] < x_cut) f.push_back(s.position(i), {});
  return f;
}

// Brute force over all pairs with at least one sample of index ≥ first_new: the bilateral
// distance written out (minimum image on the torus) against the rule's threshold.
std::size_t brute_conflicts(const SampleSet& s, std::size_t first_new, const BilateralMetric& m,
                            double radius, ConflictRule rule, const PlanarDomain& d) {
  std::size_t bad = 0;
  const double W = d.width(), H = d.height();
  for (std::size_t j = first_new; j < s.size(); ++j)
    for (std::size_t i = 0; i < j; ++i) {
      double dx = s.positions[2 * i] - s.positions[2 * j];
      double dy = s.positions[2 * i + 1] - s.positions[2 * j + 1];
      if (d.toroidal()) dx -= W * std::round(dx / W), dy -= H * std::round(dy / H);
      double d2 = (dx * dx + dy * dy) / (m.sigma_p * m.sigma_p);
      if (!std::isinf(m.sigma_v))
        for (int k = 0; k < s.feature_dim; ++k) {
          const double dv = s.features[i * s.feature_dim + k] - s.features[j * s.feature_dim + k];
          d2 += dv * dv / (m.sigma_v * m.sigma_v);
        }
      double t = radius;
      if (s.adaptive()) {
        const double a = s.radius[i], b = s.radius[j];
        t = rule == ConflictRule::Mean  ? (a + b) / 2
            : rule == ConflictRule::Min ? std::min(a, b)
                                        : std::max(a, b);
      }
      bad += std::sqrt(d2) < t;
    }
  return bad;
}

bool bytes_equal(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() &&
         (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}

const PlanarDomain& camera(bool torus) {
  static const Raster img =
      io::load_image(test::source_path("data/camera.png"), io::ImageChannels::Grey);
  static const PlanarDomain plain = PlanarDomain::from_raster(img, false);
  static const PlanarDomain wrapped = PlanarDomain::from_raster(img, true);
  return torus ? wrapped : plain;
}

}  // namespace

// A fill from half of a full run: the fixed samples come out first and unchanged (bit-equal), with
// the features and radii the full run gave them; the count reaches the target; no pair with a new
// sample conflicts (brute force over all pairs).
TEST(DartFixed, FillFromHalfARunHasNoConflictBruteForce) {
  for (bool torus : {false, true}) {
    const PlanarDomain d = PlanarDomain::analytic(AnalyticFeature::Circle, torus, 128);
    const Raster imp = ramp_importance(d);
    for (const Path& p : kPaths) {
      SCOPED_TRACE(std::string(p.name) + (torus ? " torus" : " plane"));
      DartThrowingOptions o = options(p, 700, &imp);
      const DartThrowingResult full = throw_darts(d, o);
      ASSERT_EQ(full.samples.size(), 700u);
      const SampleSet fixed = left_of(full.samples, 0.5);
      ASSERT_GT(fixed.size(), 150u);
      o.radius = full.radius;
      o.fixed = &fixed;
      o.seed = 12;
      const DartThrowingResult r = throw_darts(d, o);
      ASSERT_EQ(r.samples.size(), 700u);
      EXPECT_FALSE(r.saturated);
      ASSERT_EQ(r.fixed, fixed.size());
      const std::size_t nf = fixed.size();
      // Fixed first, bit-equal, evaluated as the full run evaluated them.
      EXPECT_EQ(
          std::memcmp(r.samples.positions.data(), fixed.positions.data(), nf * 2 * sizeof(double)),
          0);
      std::size_t k = 0;
      for (std::size_t i = 0; i < full.samples.size(); ++i) {
        if (full.samples.positions[2 * i] >= 0.5) continue;
        for (int c = 0; c < d.feature_dim(); ++c)
          EXPECT_EQ(r.samples.features[k * d.feature_dim() + c],
                    full.samples.features[i * d.feature_dim() + c]);
        if (p.adaptive) {
          EXPECT_EQ(r.samples.radius[k], full.samples.radius[i]);
        }
        ++k;
      }
      EXPECT_EQ(brute_conflicts(r.samples, nf, o.metric, r.radius, p.rule, d), 0u);
      // The new samples are not the old ones: most land in the empty right half.
      std::size_t right = 0;
      for (std::size_t i = nf; i < r.samples.size(); ++i)
        right += r.samples.positions[2 * i] >= 0.5;
      EXPECT_GT(right, (700 - nf) * 8 / 10);
    }
  }
}

// Importance = darkness of the domain's grey feature.
static Raster darkness(const PlanarDomain& d) {
  Raster imp(d.raster_width(), d.raster_height(), 1);
  for (std::size_t i = 0; i < imp.pixels(); ++i) imp.data[i] = 1.f - d.feature_raster().data[i];
  return imp;
}

// The same on a 512×512 image at N = 8000, checked by find_conflicts (an independent k-d tree).
TEST(DartFixed, FillOnAnImageHasNoConflict) {
  for (bool torus : {false, true}) {
    const PlanarDomain& d = camera(torus);
    const Raster imp = darkness(d);
    for (const Path& p : kPaths) {
      SCOPED_TRACE(std::string(p.name) + (torus ? " torus" : " plane"));
      Path q = p;
      if (!std::isinf(q.sigma_v)) q.sigma_v = 9;
      DartThrowingOptions o = options(q, 8000, &imp);
      const DartThrowingResult full = throw_darts(d, o);
      // Fixed: every sample but those in a disc (a gap of ~5 % of the area) and a random 5 %.
      SampleSet fixed(2, 0);
      for (std::size_t i = 0; i < full.samples.size(); ++i) {
        const double x = full.samples.positions[2 * i] - 0.3,
                     y = full.samples.positions[2 * i + 1] - 0.6;
        if (x * x + y * y < 0.016 || i % 20 == 7) continue;
        fixed.push_back(full.samples.position(i), {});
      }
      o.radius = full.radius;
      o.fixed = &fixed;
      o.seed = 5;
      const DartThrowingResult r = throw_darts(d, o);
      EXPECT_EQ(r.samples.size(), 8000u);
      EXPECT_EQ(r.fixed, fixed.size());
      const Periodicity per{torus, d.width(), d.height()};
      EXPECT_TRUE(find_conflicts(r.samples, o.metric, r.radius, q.rule, per).empty());
    }
  }
}

// Same seed, same bytes, on 1 and 2 threads, with fixed samples, on every path.
TEST(DartFixed, SameBytesOnOneAndTwoThreads) {
  for (bool torus : {false, true}) {
    const PlanarDomain& d = camera(torus);
    const Raster imp = darkness(d);
    for (const Path& p : kPaths) {
      SCOPED_TRACE(std::string(p.name) + (torus ? " torus" : " plane"));
      Path q = p;
      if (!std::isinf(q.sigma_v)) q.sigma_v = 9;
      DartThrowingOptions o = options(q, 12000, &imp);
      const DartThrowingResult full = throw_darts(d, o);
      const SampleSet fixed = left_of(full.samples, 0.6);
      o.radius = full.radius;
      o.fixed = &fixed;
      DartThrowingResult one, two;
      {
        tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
        one = throw_darts(d, o);
      }
      {
        tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
        two = throw_darts(d, o);
      }
      EXPECT_EQ(two.threads, 2);
      EXPECT_TRUE(bytes_equal(one.samples.positions, two.samples.positions));
      EXPECT_TRUE(bytes_equal(one.samples.features, two.samples.features));
      EXPECT_TRUE(bytes_equal(one.samples.radius, two.samples.radius));
      EXPECT_EQ(one.attempts, two.attempts);
    }
  }
}

// A fill keeps the density: fix the left half of a uniform run on the torus and fill; the right
// half ends with as many samples as the left one (within 4 %).
TEST(DartFixed, FillKeepsTheUniformDensity) {
  const PlanarDomain torus = PlanarDomain::unit_square(true);
  DartThrowingOptions o;
  o.target_count = 20000;
  o.metric = BilateralMetric::spatial();
  o.seed = 3;
  const DartThrowingResult full = throw_darts(torus, o);
  const SampleSet fixed = left_of(full.samples, 0.5);
  o.radius = full.radius;
  o.fixed = &fixed;
  const DartThrowingResult r = throw_darts(torus, o);
  ASSERT_EQ(r.samples.size(), 20000u);
  std::size_t left = 0, right = 0;
  for (std::size_t i = 0; i < r.samples.size(); ++i)
    (r.samples.positions[2 * i] < 0.5 ? left : right) += 1;
  EXPECT_NEAR(double(right) / double(left), 1.0, 0.04) << left << " " << right;
}

// The bilateral case, measured on the lifted area: samples per lifted area of the right half equal
// those of the left (fixed) half within 5 %.
TEST(DartFixed, BilateralFillKeepsTheDensityOnTheLiftedArea) {
  const PlanarDomain& d = camera(false);
  const BilateralMetric m{1.0, 9.0};
  // The lifted area of each half: the area element over its pixel columns (256 of 512).
  const Raster ae = d.area_element_raster(m);
  double a_left = 0, a_right = 0;
  for (int y = 0; y < ae.height; ++y)
    for (int x = 0; x < ae.width; ++x) (x < ae.width / 2 ? a_left : a_right) += ae.at(x, y, 0);
  const double half = d.width() / 2;
  DartThrowingOptions o;
  o.target_count = 16000;
  o.metric = m;
  o.seed = 8;
  const DartThrowingResult full = throw_darts(d, o);
  const SampleSet fixed = left_of(full.samples, half);
  o.radius = full.radius;
  o.fixed = &fixed;
  const DartThrowingResult r = throw_darts(d, o);
  ASSERT_EQ(r.samples.size(), 16000u);
  std::size_t left = 0, right = 0;
  for (std::size_t i = 0; i < r.samples.size(); ++i)
    (r.samples.positions[2 * i] < half ? left : right) += 1;
  EXPECT_NEAR((double(right) / a_right) / (double(left) / a_left), 1.0, 0.05)
      << left << " " << right << " " << a_left << " " << a_right;
}

// evaluate_samples is the run's evaluation: the features and radii of a run's own output equal
// evaluate_samples of its positions, exactly.
TEST(DartFixed, EvaluateSamplesAgreesWithTheRun) {
  for (bool torus : {false, true}) {
    const PlanarDomain d = PlanarDomain::analytic(AnalyticFeature::Step, torus, 200);
    const Raster imp = ramp_importance(d);
    for (const Path& p : kPaths) {
      SCOPED_TRACE(p.name);
      DartThrowingOptions o = options(p, 3000, &imp);
      const DartThrowingResult r = throw_darts(d, o);
      o.radius = r.radius;
      const SampleSet e = evaluate_samples(d, o, r.samples.positions);
      EXPECT_TRUE(bytes_equal(e.positions, r.samples.positions));
      EXPECT_TRUE(bytes_equal(e.features, r.samples.features));
      EXPECT_TRUE(bytes_equal(e.radius, r.samples.radius));
      EXPECT_EQ(e.adaptive(), p.adaptive);
    }
  }
}

// importance_max: a field scaled by 2 with importance_max = 2·max is the unscaled field (the same
// bytes), and values above importance_max count as full (clamping the field gives the same bytes).
TEST(DartFixed, ImportanceMaxScalesAndClamps) {
  const PlanarDomain d = PlanarDomain::analytic(AnalyticFeature::Circle, false, 128);
  const Raster imp = ramp_importance(d);
  Raster twice = imp, clamped = imp;
  for (float& v : twice.data) v *= 2;
  for (float& v : clamped.data) v = std::min(v, 0.5f);
  DartThrowingOptions o;
  o.target_count = 2000;
  o.metric = BilateralMetric::spatial();
  o.radius = 0.01;
  o.importance = &imp;
  const DartThrowingResult a = throw_darts(d, o);
  o.importance = &twice;
  o.importance_max = 2.0;  // the field's maximum is 1
  const DartThrowingResult b = throw_darts(d, o);
  EXPECT_TRUE(bytes_equal(a.samples.positions, b.samples.positions));
  EXPECT_TRUE(bytes_equal(a.samples.radius, b.samples.radius));
  o.importance = &imp;
  o.importance_max = 0.5;
  const DartThrowingResult c = throw_darts(d, o);
  o.importance = &clamped;
  o.importance_max = 0;
  const DartThrowingResult e = throw_darts(d, o);
  EXPECT_TRUE(bytes_equal(c.samples.positions, e.samples.positions));
  // r(s) = r where the importance is at or above importance_max, r/√(I/imax) below.
  const SampleSet s = evaluate_samples(d, o, std::vector<double>{0.9, 0.5, 0.1, 0.5});
  o.importance = &imp;
  o.importance_max = 0.5;
  const SampleSet t = evaluate_samples(d, o, std::vector<double>{0.9, 0.5, 0.1, 0.5});
  EXPECT_NEAR(t.radius[0], 0.01, 1e-9);
  EXPECT_EQ(t.radius, s.radius);
  const double i01 = 0.15 + 0.85 * int(0.1 * 128) / 127.0;
  EXPECT_NEAR(t.radius[1], 0.01 / std::sqrt(i01 / 0.5), 1e-8);
}

// Fixed samples that already fill the domain: nothing (or next to nothing) can be added, and the
// run says it saturated; with target ≤ the fixed count, the output is the fixed set.
TEST(DartFixed, SaturatedAndFullFixedSets) {
  for (const Path& p : kPaths) {
    SCOPED_TRACE(p.name);
    const PlanarDomain d = PlanarDomain::analytic(AnalyticFeature::Circle, true, 128);
    const Raster imp = ramp_importance(d);
    DartThrowingOptions o = options(p, 100000, &imp);
    o.radius = 0.03;
    const DartThrowingResult sat = throw_darts(d, o);
    ASSERT_TRUE(sat.saturated);
    SampleSet fixed(2, 0);
    fixed.positions = sat.samples.positions;
    o.fixed = &fixed;
    const DartThrowingResult r = throw_darts(d, o);
    EXPECT_TRUE(r.saturated);
    EXPECT_LE(r.samples.size(), fixed.size() + fixed.size() / 50);
    EXPECT_EQ(brute_conflicts(r.samples, fixed.size(), o.metric, o.radius, p.rule, d), 0u);
    o.target_count = fixed.size() - 3;
    const DartThrowingResult same = throw_darts(d, o);
    EXPECT_FALSE(same.saturated);
    EXPECT_TRUE(bytes_equal(same.samples.positions, fixed.positions));
    EXPECT_EQ(same.fixed, fixed.size());
  }
}

// Fixed samples that conflict with each other are kept; the new ones still avoid all of them (on
// the fast path two fixed samples may share a cell).
TEST(DartFixed, ConflictingFixedSamplesAreKeptAndAvoided) {
  for (const Path& p : kPaths) {
    SCOPED_TRACE(p.name);
    const PlanarDomain d = PlanarDomain::analytic(AnalyticFeature::Ramp, false, 128);
    const Raster imp = ramp_importance(d);
    DartThrowingOptions o = options(p, 1500, &imp);
    o.radius = 0.02;
    SampleSet fixed(2, 0);
    // Clusters: 5 samples within a few thousandths, at 40 places.
    for (int k = 0; k < 40; ++k)
      for (int j = 0; j < 5; ++j)
        fixed.push_back(std::vector<double>{0.05 + 0.022 * k + 0.001 * j, 0.3 + 0.0013 * j}, {});
    o.fixed = &fixed;
    const DartThrowingResult r = throw_darts(d, o);
    ASSERT_EQ(r.fixed, 200u);
    EXPECT_TRUE(bytes_equal(
        std::vector<double>(r.samples.positions.begin(), r.samples.positions.begin() + 400),
        fixed.positions));
    EXPECT_GT(r.samples.size(), 1000u);
    EXPECT_EQ(brute_conflicts(r.samples, 200, o.metric, o.radius, p.rule, d), 0u);
  }
}

// Adaptive radii, fixed samples where the importance is zero (no dart goes there, and they have the
// largest radius, r × max_radius_ratio): the new samples next to that region still keep their
// distance to them under every rule.
TEST(DartFixed, FixedSamplesInAZeroImportanceRegionAreAvoided) {
  for (bool torus : {false, true})
    for (ConflictRule rule : {ConflictRule::Mean, ConflictRule::Max, ConflictRule::Min}) {
      SCOPED_TRACE(std::string(to_string(rule)) + (torus ? " torus" : " plane"));
      const PlanarDomain d = PlanarDomain::analytic(AnalyticFeature::Ramp, torus, 128);
      Raster imp(d.raster_width(), d.raster_height(), 1);
      for (int y = 0; y < imp.height; ++y)
        for (int x = 0; x < imp.width; ++x) imp.at(x, y, 0) = x < 64 ? 0.f : 1.f;
      SampleSet fixed(2, 0);
      for (int j = 0; j < 20; ++j)
        for (int i = 0; i < 10; ++i)
          fixed.push_back(std::vector<double>{0.02 + 0.05 * i, 0.025 + 0.05 * j}, {});
      for (const Path& p : {kPaths[1], kPaths[3]}) {
        DartThrowingOptions o = options(p, 3000, &imp);
        o.conflict = rule;
        o.radius = 0.01;
        o.fixed = &fixed;
        const DartThrowingResult r = throw_darts(d, o);
        ASSERT_GT(r.samples.size(), 1000u);
        EXPECT_FLOAT_EQ(float(r.samples.radius[0]), 0.08f);  // r × max_radius_ratio
        EXPECT_EQ(brute_conflicts(r.samples, fixed.size(), o.metric, o.radius, rule, d), 0u)
            << p.name;
      }
    }
}

TEST(DartFixed, RejectsBadFixedSamples) {
  const PlanarDomain d = PlanarDomain::unit_square(false);
  DartThrowingOptions o;
  o.target_count = 100;
  o.metric = BilateralMetric::spatial();
  o.radius = 0.05;
  SampleSet three(3, 0);
  three.positions = {0.1, 0.2, 0.3};
  o.fixed = &three;
  EXPECT_THROW(throw_darts(d, o), InputError);
  SampleSet outside(2, 0);
  outside.positions = {0.5, 0.5, 1.0, 0.2};
  o.fixed = &outside;
  try {
    throw_darts(d, o);
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("outside"), std::string::npos) << e.what();
  }
  SampleSet fine(2, 0);
  fine.positions = {0.5, 0.5};
  o.fixed = &fine;
  o.radius = 0;  // a derived radius cannot be used with fixed samples
  try {
    throw_darts(d, o);
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("radius"), std::string::npos) << e.what();
  }
  EXPECT_THROW(evaluate_samples(d, o, fine.positions), InputError);  // radius 0
  o.radius = 0.05;
  EXPECT_THROW(evaluate_samples(d, o, std::vector<double>{0.5}), InputError);
  EXPECT_THROW(evaluate_samples(d, o, std::vector<double>{-0.1, 0.5}), InputError);
  EXPECT_THROW(evaluate_samples(d, o, std::vector<double>{std::nan(""), 0.5}), InputError);
}

}  // namespace bbn
