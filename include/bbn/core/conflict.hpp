#pragma once
// When do two samples conflict? The rule shared by the samplers (dart throwing) and the analyses
// that check them (count_conflicts): d(s, s') < threshold(r(s), r(s')), d the bilateral distance
// of Eq. 1.
#include <string>

namespace bbn {

/// threshold = (r(s)+r(s'))/2 (mean: the paper's isotropic case and Wei 2008), min(r(s), r(s'))
/// (Kalantari and Sen 2011) or max(r(s), r(s')).
enum class ConflictRule { Mean, Min, Max };

inline double conflict_threshold(ConflictRule rule, double ra, double rb) {
  switch (rule) {
    case ConflictRule::Min:
      return ra < rb ? ra : rb;
    case ConflictRule::Max:
      return ra > rb ? ra : rb;
    case ConflictRule::Mean:
      break;
  }
  return 0.5 * (ra + rb);
}
/// "mean" | "min" | "max" (throws InputError otherwise).
ConflictRule parse_conflict_rule(const char* name);
const char* to_string(ConflictRule rule);

}  // namespace bbn
