#include "bbn/core/conflict.hpp"

#include <fmt/format.h>

#include "bbn/core/error.hpp"

namespace bbn {

ConflictRule parse_conflict_rule(const char* name) {
  const std::string n(name);
  if (n == "mean") return ConflictRule::Mean;
  if (n == "min") return ConflictRule::Min;
  if (n == "max") return ConflictRule::Max;
  throw InputError(fmt::format("unknown conflict rule '{}': use mean, min or max", n));
}

const char* to_string(ConflictRule rule) {
  switch (rule) {
    case ConflictRule::Min:
      return "min";
    case ConflictRule::Max:
      return "max";
    case ConflictRule::Mean:
      break;
  }
  return "mean";
}

}  // namespace bbn
