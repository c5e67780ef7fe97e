#pragma once
// Progress reporting without any terminal knowledge: algorithms call a callback with a fraction in
// [0, 1]; the CLI decides whether and how to draw it.
#include <functional>

namespace bbn {

using ProgressCallback = std::function<void(double fraction)>;

inline void report(const ProgressCallback& cb, double fraction) {
  if (cb) cb(fraction);
}

}  // namespace bbn
