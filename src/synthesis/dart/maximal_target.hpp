#pragma once
// Maximal sampling with a target count (DartThrowingOptions::maximal_target; docs/ARCHITECTURE.md,
// "Maximal dart throwing"): the radius is an input of a maximal run and its count an output, so r
// is searched for. The first r comes from the saturation density of bbn's maximal sets (ρ ≈ 0.766
// measured on the torus at resolution r/16, against 0.7766 for the random sequential adsorption
// limit, a packing fraction of 0.547 of the r/2 discs: gaps smaller than the lattice stay open and
// the sets have ~3 % fewer samples; from 0.7766 every run needed a second one, from 0.766 the
// torus needs one); each next one from the counts so
// far: a secant on (log r, log count) once two runs are known and their slope is sane, otherwise
// count ∝ r⁻² (r ← r·√(count/N)). At most kMaximalRuns runs; the one closest to N is kept.
#include <cmath>
#include <cstddef>
#include <limits>

namespace bbn::dart {

/// ρ = r / d_max(N) of bbn's maximal sets (σv = ∞, torus, resolution r/16; see above).
inline constexpr double kMaximalRho = 0.766;
inline constexpr int kMaximalRuns = 6;
/// The failure limit of a maximal run's rounds (DartThrowingOptions::max_failures caps it): the
/// gap pass finishes exactly what they leave. At 10⁶ on the torus, 4 instead of 48 cut the run
/// from 1.8 s to 0.8 s on one thread (ρ 0.768 → 0.765; 7 % of the samples from the gap pass).
inline constexpr int kMaximalFailures = 4;

class MaximalSearch {
 public:
  MaximalSearch(std::size_t target, double tolerance) : n_(double(target)), tol_(tolerance) {}

  /// After a run at radius r with `count` samples: true if it is the closest to N so far (keep
  /// its result). Then done() says whether to stop; otherwise next() is the radius to try.
  bool record(double r, std::size_t count) {
    ++runs_;
    lr_[0] = lr_[1], lc_[0] = lc_[1];
    lr_[1] = std::log(r), lc_[1] = std::log(double(count > 0 ? count : 1));
    const double err = std::abs(double(count) - n_) / n_;
    const bool best = err < best_err_;
    if (best) best_err_ = err, best_r_ = r;
    return best;
  }
  bool done() const { return best_err_ <= tol_ || runs_ >= kMaximalRuns; }
  bool reached() const { return best_err_ <= tol_; }
  double next() const {
    double slope = -2;
    if (runs_ >= 2 && lr_[1] != lr_[0]) {
      const double s = (lc_[1] - lc_[0]) / (lr_[1] - lr_[0]);
      if (s < -0.5 && s > -4) slope = s;
    }
    return std::exp(lr_[1] + (std::log(n_) - lc_[1]) / slope);
  }
  int runs() const { return runs_; }
  double best_radius() const { return best_r_; }
  double best_error() const { return best_err_; }

 private:
  double n_, tol_;
  int runs_ = 0;
  double lr_[2] = {0, 0}, lc_[2] = {0, 0};
  double best_err_ = std::numeric_limits<double>::infinity(), best_r_ = 0;
};

}  // namespace bbn::dart
