#pragma once
// Differential domain analysis (Wei and Wang 2011): the distribution of the differences
// d = s − s' between samples within a local window, splatted with a Gaussian kernel into a 2-D
// histogram normalised so that its mean over the window is 1, and its radial mean and anisotropy.
// Unlike the Fourier spectrum it works on non-periodic domains and, with a difference transform χ,
// on adaptive and anisotropic (bilateral) sample sets:
//   uniform    χ(d) = d
//   adaptive   χ(d) = d · 2r̄ / (r(s) + r(s'))       (local radius r: the points' radius column, or
//                                                     the mean distance to the 6 nearest
//                                                     neighbours)
//   bilateral  χ(d) = (1/E(λ)) · ((J'⁻¹(s) + J'⁻¹(s'))/2)⁻¹ · d      (Eq. 13, J' = (JᵀJ)^½, Eq. 12)
//   anisotropic the bilateral transform with the anisotropic JᵀJ = M/σp² + GᵀG/σv² of an
//              AnisotropyField (M = J̇ᵀJ̇; Wei and Wang 2011, Eq. 15), so for σv = ∞ J' = J̇/σp
// Differences are expressed in units of the variant's characteristic spacing s0 (√(A/N) uniform;
// √(A_M/N)/E(λ) bilateral, A_M the lifted area; anisotropic the same with the anisotropic area
// element √det(M/σp² + GᵀG/σv²)), so the blue-noise ring sits near 1 in each.
// On a bounded (non-toroidal) domain every pair is weighted by A / ((W−|dx|)(H−|dy|)), the
// inverse of the chance that a difference d fits in the domain, so white noise stays flat.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "bbn/analysis/radial.hpp"
#include "bbn/core/metric.hpp"
#include "bbn/core/sample_set.hpp"
#include "bbn/domain/anisotropy_field.hpp"
#include "bbn/domain/planar_domain.hpp"

namespace bbn {

enum class DdaVariant { Uniform, Adaptive, Bilateral, Anisotropic };

struct DdaOptions {
  DdaVariant variant = DdaVariant::Uniform;
  BilateralMetric metric{};  ///< bilateral, anisotropic: the metric whose JᵀJ defines J'
  /// anisotropic: the field J̇ (required, must fit the domain: AnisotropyField::check_fits; not
  /// owned, must outlive the call). Ignored by the other variants.
  const AnisotropyField* anisotropy = nullptr;
  double range = 4.0;         ///< half-width of the window, in spacings s0
  int resolution = 161;       ///< bins per side (odd: zero difference is a bin centre)
  double kernel_sigma = 1.0;  ///< Gaussian splat, standard deviation in bins
  bool edge_correction = true;
  int radius_neighbours = 6;  ///< adaptive without a radius column: k of the radius estimate
};

struct DdaResult {
  CentredGrid histogram;       ///< mean 1 over the window; cell (c + i, c + j) ↔ χ = (i, j)·bin
  double bin = 0;              ///< bin width in spacings s0
  double spacing = 0;          ///< s0 in domain units (mean over the sets)
  double mean_eigenvalue = 1;  ///< E(λ) of J' over the domain (bilateral, anisotropic; else 1)
  std::size_t pairs = 0;       ///< differences splatted
  int sets = 0;
  DdaVariant variant = DdaVariant::Uniform;
};

/// Eq. 12: J' = Vᵀ √D V for JᵀJ = Vᵀ D V, the symmetric square root (J'ᵀJ' = JᵀJ, Eq. 10).
Eigen::Matrix2d square_jacobian(const Eigen::Matrix2d& jtj);
/// E(λ): the mean over Ω of the mean eigenvalue of J' (over the feature raster's pixel centres, or
/// a 256×256 grid without one).
double mean_square_jacobian_eigenvalue(const PlanarDomain& domain, const BilateralMetric& m);

/// The anisotropic JᵀJ = M/σp² + GᵀG/σv² at p (M from the field, G the domain's feature gradient;
/// the feature part vanishes for σv = ∞ or a domain without features).
Eigen::Matrix2d anisotropic_jtj_at(const PlanarDomain& domain, const BilateralMetric& m,
                                   const AnisotropyField& field, double x, double y);
/// The anisotropic variant's E(λ) (mean over Ω of the mean eigenvalue of J' = (JᵀJ)^½) and lifted
/// area A = ∫ √det(JᵀJ) dp, both by the midpoint rule over the feature raster's pixel centres (or
/// a 256×256 grid without one). InputError if the field does not fit the domain.
struct AnisotropicMeasures {
  double mean_eigenvalue = 1;
  double lifted_area = 1;
};
AnisotropicMeasures anisotropic_measures(const PlanarDomain& domain, const BilateralMetric& m,
                                         const AnisotropyField& field);

/// The DDA of one or more sets on `domain` (spatial coordinates; the bilateral variant evaluates J
/// from the domain's feature field, the anisotropic one also from o.anisotropy). InputError for bad
/// options, fewer than 2 points, or (anisotropic) a missing field or one that does not fit.
DdaResult dda(const std::vector<SampleSet>& sets, const PlanarDomain& domain, const DdaOptions& o);

/// The transformed differences χ(s_i − s_j), i ≠ j, whose |χ| lies in the window (both orders), in
/// domain units (not s0), N_pairs × 2 row-major, with their edge-correction weights. For tests and
/// for custom kernels; dda() splats the same differences without storing them.
struct Differences {
  std::vector<double> chi;
  std::vector<double> weight;
  double spacing = 0;  ///< s0 of the set
};
Differences gather_differences(const SampleSet& s, const PlanarDomain& domain, const DdaOptions& o);

/// The DDA identity (Wei and Wang 2011): with the cosine kernel instead of a Gaussian, the sum over
/// differences is the Fourier power spectrum, P(f) = 1 + (1/N) Σ_{i≠j} cos(2π f·(s_i − s_j)).
/// Evaluates it at the F×F integer frequencies (DC set to 0), positions divided by `extent`.
CentredGrid cosine_kernel_spectrum(const Differences& d, std::size_t n, int frequencies,
                                   double extent = 1.0);

/// Radial mean and anisotropy of a DDA, annuli one bin wide, radius in spacings s0.
RadialProfile radial_profile(const DdaResult& r);

std::string to_string(DdaVariant v);
/// "uniform" | "adaptive" | "bilateral" | "anisotropic" (InputError otherwise).
DdaVariant parse_dda_variant(const std::string& s);

}  // namespace bbn
