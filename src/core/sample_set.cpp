#include "bbn/core/sample_set.hpp"

namespace bbn {

void SampleSet::keep(std::span<const std::size_t> indices) {
  SampleSet out(position_dim, feature_dim);
  out.reserve(indices.size());
  if (adaptive()) out.radius.reserve(indices.size());
  for (std::size_t i : indices) {
    out.push_back(position(i), feature(i));
    if (adaptive()) out.radius.push_back(radius[i]);
  }
  *this = std::move(out);
}

}  // namespace bbn
