#pragma once
// Where a J̇ field (domain/anisotropy_field.hpp) comes from, besides the analytic fields of
// AnisotropyField: the structure tensor of an image, so that stipples line up along edges and
// texture (`--anisotropy structure[:SIGMA]`).
#include "bbn/domain/anisotropy_field.hpp"

namespace bbn {

class PlanarDomain;

struct StructureTensorOptions {
  /// Standard deviation, in pixels, of the Gaussian that smooths the tensor ∇v∇vᵀ (the
  /// integration scale; the gradient itself is the domain's fitted one).
  double sigma = 2.0;
  /// Cap on the eigenvalue ratio of M = J̇ᵀJ̇ (the stretch² of the spacing) where the structure is
  /// fully coherent; ≥ 1.
  double max_ratio = 4.0;
};

/// The structure-tensor field of a planar domain's feature raster (grey, or the sum of the tensors
/// of the RGB channels): S = G_σ * (∇v ∇vᵀ) with eigenvalues μ1 ≥ μ2 and eigenvector e1 across the
/// structure (along the gradient), coherence c = ((μ1 − μ2)/(μ1 + μ2))² (0 where μ1 + μ2 is
/// negligible). J̇ has det 1, eigenvalue √ratio along the structure (e2, the edge's direction) and
/// 1/√ratio across it, ratio = 1 + (max_ratio − 1)·c: the spacing along an edge is `ratio` times
/// smaller than across, so samples line up along edges; flat and isotropic regions get J̇ = I.
/// On the domain's pixel grid. InputError for a domain without a feature raster, sigma ≤ 0 or
/// max_ratio < 1.
AnisotropyField structure_tensor_field(const PlanarDomain& domain,
                                       const StructureTensorOptions& o = {});

}  // namespace bbn
