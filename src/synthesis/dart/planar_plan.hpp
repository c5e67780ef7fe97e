#pragma once
// The planar lattice's plan: everything about a dart-throwing run on a PlanarDomain that does not
// change while darts are thrown (cells and tiles, per-cell dart masses, feature bounds for the
// exact culling, adaptive radii nearby), made once per radius by the planners below.
#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "bbn/core/conflict.hpp"
#include "bbn/core/metric.hpp"
#include "bbn/domain/anisotropy_field.hpp"
#include "bbn/domain/planar_domain.hpp"
#include "bbn/domain/sigma_v_map.hpp"

namespace bbn::dart {

// Everything about a run that does not change while darts are thrown.
struct Plan {
  const PlanarDomain* domain = nullptr;
  BilateralMetric metric;
  ConflictRule rule = ConflictRule::Mean;
  bool torus = false, adaptive = false;
  int nv = 0;           // feature channels of the domain
  int nv_lift = 0;      // feature channels in the lifted point (0 when σv = ∞)
  double W = 1, H = 1;  // domain extent in lifted units (position / σp)
  double r0 = 0, r_max = 0;
  double maximal_h = 0;   // maximal runs: the gap pass's resolution (lifted units); 0: not maximal
  double cx = 0, cy = 0;  // cell sides
  int nx = 0, ny = 0, t = 2, ntx = 0, nty = 0;
  double to_pixel = 0;             // lifted spatial unit → pixels
  const float* density = nullptr;  // per pixel: importance_eff · √det(JᵀJ)·σp² (nullptr: flat 1)
  const float* r_pixel = nullptr;  // per pixel: r(s) (adaptive only)
  int pw = 0, ph = 0;
  std::vector<float> mass, maxd, rnear, rmin;  // per cell: darts per round, max density, max r
                                               // of samples nearby, smallest r(s) in the cell
  std::vector<float> rcell;   // adaptive: per cell, its largest r(s) (0 where it has no mass)
  std::vector<float> fbound;  // with features: per cell, per channel, (min, max) of v/σv
  std::uint64_t seed = 1;
  int max_failures = 48;
  // Anisotropic runs (domain/anisotropy_field.hpp): the field, the smallest eigenvalue L of its
  // metric anywhere (M ⪰ L·I), reach = 1/√L (a lifted threshold t reaches at most t·reach in
  // Euclidean terms: M̄ ⪰ L·I) and per cell an upper bound U = M_c + ε·I of M over the cell (over
  // the pixels its bilinear interpolation reads), the culling's bound: M̄(x, s) ⪯ (M(s) + U)/2.
  const AnisotropyField* aniso = nullptr;
  double lambda_lo = 1, reach = 1;
  std::vector<float> mbound;  // per cell: (xx, xy, yy) of U
  // Spatially varying σv (domain/sigma_v_map.hpp): the map, its smallest k anywhere (padded
  // down where it varies: the walk's window k̄ ≥ (k_dart + k_lo)/2) and per cell the largest k
  // over the pixels its bilinear interpolation reads (padded up where it varies: the culling's
  // bound k̄ ≤ (k_e + khi)/2). Exact for a constant map, so that k ≡ 1 is the scalar run.
  const SigmaVMap* svmap = nullptr;
  float k_lo = 1;
  std::vector<float> khi;

  /// k at a lifted position (X, Y).
  float k_at(double X, double Y) const {
    return svmap->k(X * metric.sigma_p, Y * metric.sigma_p, *domain);
  }

  /// M at a lifted position (X, Y), written as floats to m.
  void metric_at(double X, double Y, float* m) const {
    double M[3];
    aniso->metric(X * metric.sigma_p, Y * metric.sigma_p, M);
    m[0] = float(M[0]), m[1] = float(M[1]), m[2] = float(M[2]);
  }

  std::size_t pixel_index(double X, double Y) const {
    int i = int(X * to_pixel), j = int(Y * to_pixel);
    i = std::clamp(i, 0, pw - 1), j = std::clamp(j, 0, ph - 1);
    return std::size_t(j) * pw + i;
  }
};

/// A cell's darts per round (∫ density over the cell / cell area) and its largest density.
void plan_cells(Plan& P);
/// With features: each cell's range of every lifted feature coordinate (the culling's bound) and,
/// with a σv map, its largest k (Plan::khi).
void plan_feature_bounds(Plan& P);
/// Anisotropic runs: each cell's upper bound U of the metric (Plan::mbound).
void plan_metric_bounds(Plan& P);
/// Adaptive radius: the largest r(s) any sample near a cell can have, and the cell's smallest.
void plan_rnear(Plan& P);
/// Adaptive radius with fixed samples (X, Y, r(s) in lifted units): rnear also bounds the radius
/// of every fixed sample nearby (one in a cell without mass, or larger than its cell's estimate).
void plan_fixed_radii(Plan& P, const std::vector<std::array<double, 3>>& fixed);

}  // namespace bbn::dart
