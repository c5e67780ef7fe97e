// libFuzzer target: the points CSV parser (bbn::io::parse_points).
//
// Contract checked: any bytes either parse into a consistent sample set or throw bbn::InputError.
// A crash, a sanitizer report, any other exception (libFuzzer reports it as a deadly signal) or a
// broken invariant (trapped below) is a finding. A parsed set must also survive a round trip
// through format_points, value for value, its other columns (bbn render's dot radii and colours)
// included.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>
#include <vector>

#include "bbn/core/error.hpp"
#include "bbn/io/points_csv.hpp"

namespace {

void check(bool ok, const char* what) {
  if (ok) return;
  std::fprintf(stderr, "fuzz_points_csv: invariant broken: %s\n", what);
  __builtin_trap();
}

bool same(const bbn::SampleSet& a, const bbn::SampleSet& b) {
  return a.position_dim == b.position_dim && a.feature_dim == b.feature_dim &&
         a.positions == b.positions && a.features == b.features && a.radius == b.radius;
}

bool all_finite(const std::vector<double>& v) {
  for (double x : v)
    if (!std::isfinite(x)) return false;
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  bbn::SampleSet s;
  std::vector<bbn::io::ExtraColumn> others;
  try {
    s = bbn::io::parse_points(text, "fuzz.csv", &others);
  } catch (const bbn::InputError&) {
    return 0;  // rejected cleanly
  }
  check(s.position_dim == 2 || s.position_dim == 3, "position_dim is 2 or 3");
  check(s.feature_dim >= 0 && s.feature_dim <= bbn::io::kMaxFeatureColumns, "feature_dim range");
  check(!s.empty(), "a parsed set has samples");
  check(s.positions.size() == s.size() * std::size_t(s.position_dim), "positions size");
  check(s.features.size() == s.size() * std::size_t(s.feature_dim), "features size");
  check(s.radius.empty() || s.radius.size() == s.size(), "radius size");
  check(all_finite(s.positions) && all_finite(s.features) && all_finite(s.radius),
        "values are finite");
  for (double r : s.radius) check(r > 0, "radii are positive");
  for (const auto& e : others) {
    check(e.values.size() == s.size(), "another column has one value per sample");
    check(all_finite(e.values), "another column's values are finite");
  }

  // What bbn writes, bbn reads back identically (shortest round-trip formatting).
  const std::string again = bbn::io::format_points(s, others);
  bbn::SampleSet t;
  std::vector<bbn::io::ExtraColumn> others_again;
  try {
    t = bbn::io::parse_points(again, "fuzz-roundtrip.csv", &others_again);
  } catch (const bbn::InputError& e) {
    std::fprintf(stderr, "fuzz_points_csv: format_points output rejected: %s\n", e.what());
    __builtin_trap();
  }
  check(same(s, t), "parse(format(s)) == s");
  check(others_again.size() == others.size(), "the other columns come back");
  for (std::size_t k = 0; k < others.size(); ++k)
    check(others_again[k].name == others[k].name && others_again[k].values == others[k].values,
          "the other columns come back value for value");
  return 0;
}
