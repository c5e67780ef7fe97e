#pragma once
// What every dart-throwing driver (plane, surface) checks and asks before a run.
#include "bbn/synthesis/dart_throwing.hpp"

namespace bbn::dart {

/// Throws InputError for N = 0 or > 2³¹, a negative or non-finite radius, ρ target outside
/// (0, 1), max_radius_ratio < 1, an invalid metric.
void validate_options(const DartThrowingOptions& opt);
/// Threads the run will use (TBB's arena and global limit).
int threads();

}  // namespace bbn::dart
