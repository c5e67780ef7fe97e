#pragma once
// A set of samples: positions and features in structure-of-arrays form (contiguous, cache
// friendly).
#include <cstddef>
#include <span>
#include <vector>

namespace bbn {

struct SampleSet {
  int position_dim = 2;
  int feature_dim = 0;
  std::vector<double> positions;  ///< size() × position_dim, row-major
  std::vector<double> features;   ///< size() × feature_dim, row-major
  std::vector<double> radius;     ///< per-sample conflict radius r(s); empty when uniform

  SampleSet() = default;
  SampleSet(int np, int nv) : position_dim(np), feature_dim(nv) {}

  std::size_t size() const { return position_dim ? positions.size() / position_dim : 0; }
  bool empty() const { return size() == 0; }
  bool adaptive() const { return !radius.empty(); }

  std::span<const double> position(std::size_t i) const {
    return {positions.data() + i * position_dim, static_cast<std::size_t>(position_dim)};
  }
  std::span<const double> feature(std::size_t i) const {
    return {features.data() + i * feature_dim, static_cast<std::size_t>(feature_dim)};
  }
  void reserve(std::size_t n) {
    positions.reserve(n * position_dim);
    features.reserve(n * feature_dim);
  }
  void push_back(std::span<const double> p, std::span<const double> v) {
    positions.insert(positions.end(), p.begin(), p.end());
    features.insert(features.end(), v.begin(), v.end());
  }
  /// Keeps the samples whose indices are listed, in that order.
  void keep(std::span<const std::size_t> indices);
};

}  // namespace bbn
