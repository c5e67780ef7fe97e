#pragma once
// Spatially varying σv (issue 19): σv(x) = σv · m(x) for a multiplier field m > 0 (m = +∞ allowed:
// the features are ignored there). Dart throwing (DartThrowingOptions::sigma_v_map) uses the
// squared feature weight k(x) = 1/m(x)² (0 where m = ∞):
//   pair distance  d²(s, s') = |Δp|²/σp² + k̄·|Δv|²/σv²,  k̄ = (k(s) + k(s'))/2 (symmetric),
//   metric         JᵀJ(x) = I/σp² + k(x)·GᵀG/σv²  (lifted area, dart density, cell masses).
// k ≡ 1 is the scalar σv bit for bit. See docs/ARCHITECTURE.md, "Spatially varying σv".
//
// The map lives on the domain's pixel grid (one k per pixel, read between pixel centres by
// bilinear interpolation, as PlanarDomain::feature reads the features), or is one constant.
#include <string>

#include "bbn/core/metric.hpp"
#include "bbn/core/raster.hpp"

namespace bbn {

class PlanarDomain;

class SigmaVMap {
 public:
  /// Multipliers outside [kMinMultiplier, kMaxMultiplier] (other than +∞) are refused: k = 1/m²
  /// must stay a normal float.
  static constexpr double kMinMultiplier = 1e-6, kMaxMultiplier = 1e6;

  /// One multiplier everywhere (fits every domain). InputError unless valid (see check).
  static SigmaVMap constant(double multiplier);
  /// One multiplier per pixel (1 channel, row 0 the top). InputError naming the first pixel that
  /// is NaN, ≤ 0, −∞ or out of range, and for a raster that is empty or not 1 channel.
  static SigmaVMap from_multipliers(const Raster& m);
  /// A grey image (values g in [0, 1], g = level / max level): m = 2^((g − 0.5)·8), black 1/16,
  /// mid-grey 1, white 16.
  static SigmaVMap from_grey(const Raster& grey);
  /// The grey image's multiplier for g in [0, 1].
  static double grey_multiplier(double g);
  /// Left half `left`, right half `right` (a pixel by its centre: x < width/2 is left), on a
  /// width × height grid. +∞ allowed.
  static SigmaVMap halves(double left, double right, int width, int height);
  /// Log-linear from `left` at the left edge to `right` at the right edge, per pixel column
  /// (m = left^(1−t)·right^t at the column's centre t = (i + ½)/width). Finite values only.
  static SigmaVMap ramp(double left, double right, int width, int height);

  /// Throws InputError unless m is finite in [kMinMultiplier, kMaxMultiplier] or +∞; `what`
  /// names it in the message.
  static void check(double m, const std::string& what);
  /// k = 1/m² as the map stores it (0 for m = ∞).
  static float weight(double m);

  /// InputError unless the map is one constant or on the domain's pixel grid (and the domain
  /// has features: without them the map has nothing to weigh).
  void check_fits(const PlanarDomain& domain) const;

  bool is_constant() const { return k_.width == 1 && k_.height == 1; }
  int grid_width() const { return k_.width; }
  int grid_height() const { return k_.height; }
  /// k per pixel (1×1 for a constant).
  const Raster& weights() const { return k_; }
  float k_min() const { return k_min_; }
  float k_max() const { return k_max_; }
  /// k at a domain position (x, y) of `domain` (which it fits): bilinear between pixel centres,
  /// clamped at the border or wrapped on a torus, as PlanarDomain::feature.
  float k(double x, double y, const PlanarDomain& domain) const;

  /// For reports: "constant 2", "halves 0.5 inf 512x512", "file map.pfm 512x512", ...
  std::string description;

 private:
  static SigmaVMap from_weights(Raster k);
  Raster k_{1, 1, 1, 1.f};
  float k_min_ = 1, k_max_ = 1;
};

/// √det(JᵀJ)·σp² at every pixel centre of the domain's raster, JᵀJ = I/σp² + k·GᵀG/σv² with k the
/// map's value at the pixel (PlanarDomain::area_element_raster with σv·m there: k ≡ 1 gives that
/// raster bit for bit). The map must fit the domain (InputError otherwise).
Raster sigma_v_area_element_raster(const PlanarDomain& domain, const BilateralMetric& metric,
                                   const SigmaVMap& map);

}  // namespace bbn
