#include "bbn/core/metric.hpp"

#include <fmt/format.h>

#include "bbn/core/error.hpp"

namespace bbn {

void BilateralMetric::validate() const {
  if (!(sigma_p > 0) || !std::isfinite(sigma_p))
    throw InputError(fmt::format("sigma_p must be a positive number, got {}", sigma_p));
  if (!(sigma_v > 0))
    throw InputError(
        fmt::format("sigma_v must be positive (or 'inf' for plain blue noise), got {}", sigma_v));
}

}  // namespace bbn
