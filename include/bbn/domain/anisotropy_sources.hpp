#pragma once
// Where a J̇ field (domain/anisotropy_field.hpp) comes from, besides the analytic fields of
// AnisotropyField: the structure tensor of an image, so that stipples line up along edges and
// texture (`--anisotropy structure[:SIGMA]`).
#include "bbn/domain/anisotropy_field.hpp"

namespace bbn {

class PlanarDomain;

struct StructureTensorOptions {
  /// Standard deviation, in pixels, of the Gaussian that smooths the tensor ∇v∇vᵀ (the
  /// integration scale; the gradient itself is the domain's fitted one). In (0, 100].
  double sigma = 2.0;
  /// The stretch where the structure is fully coherent: the cap on `ratio` below, the ratio of
  /// J̇'s eigenvalues (the spacing across an edge over the spacing along it, as k of
  /// AnisotropyField::constant); M = J̇ᵀJ̇'s eigenvalue ratio is its square. In [1, 1000].
  double max_ratio = 4.0;
  /// Soft floor ε of the coherence's denominator, c = ((μ1 − μ2)/(μ1 + μ2 + ε))² (per-pixel
  /// gradients of v in [0, 1]): structure much fainter than |∇v| ≈ √ε per pixel is not stretched.
  /// 1e-4 (a gradient of 0.01 a pixel, 2.5 grey levels of 8 bits) keeps 8-bit noise and film grain
  /// (|∇v| ≈ 0.004, c ≈ 0.02) nearly isotropic while edges and texture of a few levels a pixel
  /// reach most of the cap; 0 is the plain formula. ≥ 0.
  double coherence_floor = 1e-4;
};

/// The structure-tensor field of a planar domain's feature raster (grey, or the sum of the tensors
/// of the RGB channels): S = G_σ * (∇v ∇vᵀ) with eigenvalues μ1 ≥ μ2 and eigenvector e1 across the
/// structure (along the gradient), coherence c = ((μ1 − μ2)/(μ1 + μ2 + ε))² (0 where μ1 + μ2 is
/// negligible; ε = coherence_floor). J̇ has det 1, eigenvalue √ratio along the structure (e2, the
/// edge's direction) and 1/√ratio across it, ratio = 1 + (max_ratio − 1)·c: the spacing along an
/// edge is `ratio` times smaller than across, so samples line up along edges; flat and isotropic
/// regions get J̇ = I. Flat regions: a trace of S (per-pixel gradients) below 1e-10 counts as
/// negligible. On the domain's pixel grid, periodic smoothing on the torus. InputError for a domain
/// without a feature raster, or sigma / max_ratio out of range.
AnisotropyField structure_tensor_field(const PlanarDomain& domain,
                                       const StructureTensorOptions& o = {});

}  // namespace bbn
