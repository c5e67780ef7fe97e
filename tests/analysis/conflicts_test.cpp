// find_conflicts, count_conflicts and keep_conflict_free against brute force (O(N²) over all
// pairs, minimum-image distances on the torus), on random sets with random adaptive radii, every
// conflict rule, toroidal and not.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <limits>
#include <random>
#include <utility>
#include <vector>

#include "bbn/analysis/spacing.hpp"
#include "bbn/core/error.hpp"

namespace bbn {

namespace {

using Pairs = std::vector<std::pair<std::uint32_t, std::uint32_t>>;

// n random samples in [0, w) × [0, h) with nv features in [0, 1) and, if r_hi > 0, radii uniform
// in [r_lo, r_hi).
SampleSet random_set(std::size_t n, int nv, double w, double h, double r_lo, double r_hi,
                     std::uint32_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  SampleSet s(2, nv);
  for (std::size_t i = 0; i < n; ++i) {
    s.positions.push_back(u(rng) * w);
    s.positions.push_back(u(rng) * h);
    for (int k = 0; k < nv; ++k) s.features.push_back(u(rng));
    if (r_hi > 0) s.radius.push_back(r_lo + (r_hi - r_lo) * u(rng));
  }
  return s;
}

// The bilateral distance of Eq. 1 written out: spatial part with the minimum image on the torus.
double distance(const SampleSet& s, std::size_t i, std::size_t j, const BilateralMetric& m,
                const Periodicity& per) {
  double dx = s.positions[2 * i] - s.positions[2 * j];
  double dy = s.positions[2 * i + 1] - s.positions[2 * j + 1];
  if (per.toroidal) {
    dx -= per.width * std::round(dx / per.width);
    dy -= per.height * std::round(dy / per.height);
  }
  double d2 = (dx * dx + dy * dy) / (m.sigma_p * m.sigma_p);
  if (!std::isinf(m.sigma_v))
    for (int k = 0; k < s.feature_dim; ++k) {
      const double dv = s.features[i * s.feature_dim + k] - s.features[j * s.feature_dim + k];
      d2 += dv * dv / (m.sigma_v * m.sigma_v);
    }
  return std::sqrt(d2);
}

bool conflict(const SampleSet& s, std::size_t i, std::size_t j, const BilateralMetric& m,
              double radius, ConflictRule rule, const Periodicity& per) {
  double t = radius;
  if (s.adaptive()) {
    const double a = s.radius[i], b = s.radius[j];
    t = rule == ConflictRule::Mean  ? (a + b) / 2
        : rule == ConflictRule::Min ? std::min(a, b)
                                    : std::max(a, b);
  }
  return distance(s, i, j, m, per) < t;
}

Pairs brute_pairs(const SampleSet& s, const BilateralMetric& m, double radius, ConflictRule rule,
                  const Periodicity& per) {
  Pairs out;
  for (std::size_t i = 0; i < s.size(); ++i)
    for (std::size_t j = i + 1; j < s.size(); ++j)
      if (conflict(s, i, j, m, radius, rule, per)) out.emplace_back(i, j);
  return out;
}

std::vector<std::size_t> brute_greedy(const SampleSet& s, const BilateralMetric& m, double radius,
                                      ConflictRule rule, const Periodicity& per) {
  std::vector<std::size_t> kept;
  for (std::size_t j = 0; j < s.size(); ++j) {
    bool ok = true;
    for (std::size_t i : kept) ok = ok && !conflict(s, i, j, m, radius, rule, per);
    if (ok) kept.push_back(j);
  }
  return kept;
}

struct Case {
  bool torus;
  double sigma_v;
  bool adaptive;
};

const Case kSetups[] = {{false, std::numeric_limits<double>::infinity(), true},
                        {true, std::numeric_limits<double>::infinity(), true},
                        {false, 0.3, true},
                        {true, 0.3, true},
                        {false, 0.3, false},
                        {true, std::numeric_limits<double>::infinity(), false}};
const ConflictRule kRules[] = {ConflictRule::Mean, ConflictRule::Min, ConflictRule::Max};

}  // namespace

TEST(FindConflicts, MatchesBruteForceForEveryRuleTorusOrNot) {
  std::uint32_t seed = 7;
  for (const Case& st : kSetups)
    for (ConflictRule rule : kRules) {
      const double w = 1.3, h = 0.8;
      // Radii from 0.01 to 0.15: a factor 15, so that searching within the own radius matters.
      const SampleSet s = random_set(700, 1, w, h, 0.01, st.adaptive ? 0.15 : 0.0, ++seed);
      const BilateralMetric m{1.0, st.sigma_v};
      const Periodicity per{st.torus, w, h};
      const double radius = 0.05;
      const Pairs want = brute_pairs(s, m, radius, rule, per);
      ASSERT_GT(want.size(), 20u);  // the case is not vacuous
      const Pairs got = find_conflicts(s, m, radius, rule, per);
      EXPECT_EQ(got, want) << "torus " << st.torus << " sigma_v " << st.sigma_v << " rule "
                           << to_string(rule);
      EXPECT_EQ(count_conflicts(s, m, radius, rule, per), want.size());
    }
}

TEST(FindConflicts, ScaledPositionsWithSigmaP) {
  // σp ≠ 1: the lifted distance divides positions by σp (and the torus period with them).
  const SampleSet s = random_set(500, 2, 2.0, 1.0, 0.02, 0.2, 99);
  const BilateralMetric m{2.0, 0.5};
  const Periodicity per{true, 2.0, 1.0};
  for (ConflictRule rule : kRules)
    EXPECT_EQ(find_conflicts(s, m, 0, rule, per), brute_pairs(s, m, 0, rule, per));
}

TEST(FindConflicts, SameOutputOnAnyThreadCount) {
  const SampleSet s = random_set(20000, 1, 1, 1, 0.002, 0.02, 5);
  const BilateralMetric m{1.0, 0.3};
  Pairs one, two;
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
    one = find_conflicts(s, m, 0, ConflictRule::Mean, {true, 1, 1});
  }
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
    two = find_conflicts(s, m, 0, ConflictRule::Mean, {true, 1, 1});
  }
  EXPECT_GT(one.size(), 300u);
  EXPECT_EQ(one, two);
}

TEST(KeepConflictFree, IsTheGreedyByIndexAndMaximal) {
  std::uint32_t seed = 40;
  for (const Case& st : kSetups)
    for (ConflictRule rule : kRules) {
      const double w = 1.0, h = 1.0;
      const SampleSet s = random_set(600, 1, w, h, 0.01, st.adaptive ? 0.12 : 0.0, ++seed);
      const BilateralMetric m{1.0, st.sigma_v};
      const Periodicity per{st.torus, w, h};
      const double radius = 0.06;
      const std::vector<std::size_t> kept = keep_conflict_free(s, m, radius, rule, per);
      EXPECT_EQ(kept, brute_greedy(s, m, radius, rule, per));
      ASSERT_LT(kept.size(), s.size());  // something was dropped
      // The kept set has no conflict left.
      SampleSet k = s;
      k.keep(kept);
      EXPECT_TRUE(brute_pairs(k, m, radius, rule, per).empty());
      // Maximal: every dropped sample conflicts with a kept one of lower index.
      std::vector<char> is_kept(s.size(), 0);
      for (std::size_t i : kept) is_kept[i] = 1;
      for (std::size_t j = 0; j < s.size(); ++j) {
        if (is_kept[j]) continue;
        bool blocked = false;
        for (std::size_t i : kept) {
          if (i >= j) break;
          blocked = blocked || conflict(s, i, j, m, radius, rule, per);
        }
        EXPECT_TRUE(blocked) << j;
      }
    }
}

TEST(KeepConflictFree, EmptyAndSingleSets) {
  SampleSet s(2, 0);
  EXPECT_TRUE(keep_conflict_free(s, BilateralMetric::spatial(), 0.1, ConflictRule::Mean).empty());
  s.positions = {0.5, 0.5};
  EXPECT_EQ(keep_conflict_free(s, BilateralMetric::spatial(), 0.1, ConflictRule::Mean),
            std::vector<std::size_t>{0});
}

TEST(FindConflicts, RejectsRadiiOfTheWrongCount) {
  SampleSet s(2, 0);
  s.positions = {0.1, 0.1, 0.2, 0.2};
  s.radius = {0.1};
  EXPECT_THROW(find_conflicts(s, BilateralMetric::spatial(), 0, ConflictRule::Mean), InputError);
}

}  // namespace bbn
