#pragma once
// Anisotropic bilateral sampling (paper, Section 4.2 "Non-uniformity"; Li et al. 2010): a field of
// local linear maps J̇(p), 2×2 symmetric positive definite and acting on positions, that multiplies
// both the bilateral distance (conflict test, Voronoi step) and the Jacobian J of Eq. 4 (dart
// density, centroid step). With M = J̇ᵀJ̇ (the metric tensor) and G = ∂v/∂p:
//
//   d(s, s')² = Δpᵀ M̄(s, s') Δp / σp² + |Δv|² / σv²,        M̄(s, s') = (M(s) + M(s')) / 2
//   JᵀJ       → M / σp² + GᵀG / σv²                          (area element √det, Eq. 4)
//
// The pairwise rule. A pair's metric is the mean of the two samples' metric tensors, so d² is the
// mean of the two samples' own squared distances |J̇(s)Δp|² and |J̇(s')Δp|². Why this one of Li et
// al.'s symmetric combinations: it is symmetric; exact for a constant field; a quadratic form in
// Δp, so every bound the dart thrower needs is an ellipse (M̄ ⪰ M(s)/2 bounds a dart's search by its
// own ellipse, M̄ ⪯ (M(s) + U)/2 bounds culling, U an upper bound of M over a cell); and for J̇ = I
// it is the isotropic distance bit for bit (a run with the identity field gives today's samples).
//
// Only positions are transformed (J̇ is np × np): the feature part of d keeps its σv. The field is
// given per pixel of a grid that covers the domain's rectangle (pixel centres as in PlanarDomain)
// and interpolated bilinearly in M (a convex combination of SPD matrices is SPD, and its smallest
// eigenvalue is at least the smallest of the pixels': min_eigenvalue() bounds every M(p)).
//
// Normalisation. The analytic and structure fields have det J̇ = 1, so they change the shape of the
// spacing, not the density: N samples keep the same lifted area. A field from a file is taken as
// given (det J̇ > 1 packs samples more densely there).
#include <algorithm>
#include <cstddef>
#include <string>

#include "bbn/core/metric.hpp"
#include "bbn/core/raster.hpp"

namespace bbn {

class PlanarDomain;

class AnisotropyField {
 public:
  AnisotropyField() = default;
  /// J̇ per pixel as the 3 channels (a, b, c) of [[a, b], [b, c]] on a grid of abc.width ×
  /// abc.height pixels over [0, width) × [0, height) (domain coordinates). Throws InputError for an
  /// empty raster, channels ≠ 3, a non-finite value or a J̇ that is not symmetric positive definite
  /// (a > 0 and ac − b² > 0), naming the first bad pixel.
  static AnisotropyField from_jacobians(const Raster& abc, double width, double height,
                                        bool toroidal);
  /// A constant field J̇ = R(θ) diag(√k, 1/√k) R(θ)ᵀ (det 1): the spacing along the direction θ
  /// (radians from the x axis, towards y) is k times smaller than across it. k ≥ 1 (InputError
  /// otherwise, and for a non-finite θ). One pixel covers the whole domain.
  static AnisotropyField constant(double stretch, double angle, double width, double height,
                                  bool toroidal);
  /// A rotating field (as in Li et al. 2010's figures): the constant field of stretch k whose
  /// direction θ(p) is the angle of p around the domain's centre plus π/2 (circles around the
  /// centre), on a resolution² grid. InputError for k < 1 or resolution < 2.
  static AnisotropyField rotating(double stretch, int resolution, double width, double height,
                                  bool toroidal);

  bool empty() const { return jacobian_.empty(); }
  int grid_width() const { return jacobian_.width; }
  int grid_height() const { return jacobian_.height; }
  double width() const { return width_; }
  double height() const { return height_; }
  bool toroidal() const { return toroidal_; }
  /// The given J̇ per pixel (a, b, c) and the metric M = J̇ᵀJ̇ = J̇² per pixel (xx, xy, yy).
  const Raster& jacobian_raster() const { return jacobian_; }
  const Raster& metric_raster() const { return metric_; }

  /// M(p) = (xx, xy, yy), bilinear in M over the pixel centres (clamped at the border, wrapped on
  /// the torus). Writes 3 values. Inline: dart throwing calls it once per dart.
  void metric(double x, double y, double* M) const {
    if (constant_) {
      M[0] = metric_.plane(0)[0], M[1] = metric_.plane(1)[0], M[2] = metric_.plane(2)[0];
      return;
    }
    // Raster::bilinear's formula, the pixel addressing done once for the three channels.
    const double fx = x * inv_pixel_x_ - 0.5, fy = y * inv_pixel_y_ - 0.5;
    const int w = metric_.width, h = metric_.height;
    int x0 = Raster::fast_floor(fx), y0 = Raster::fast_floor(fy);
    const float tx = float(fx - x0), ty = float(fy - y0);
    int x1 = x0 + 1, y1 = y0 + 1;
    if (toroidal_) {
      x0 = Raster::wrap(x0, w), x1 = Raster::wrap(x1, w), y0 = Raster::wrap(y0, h);
      y1 = Raster::wrap(y1, h);
    } else {
      x0 = std::clamp(x0, 0, w - 1), x1 = std::clamp(x1, 0, w - 1);
      y0 = std::clamp(y0, 0, h - 1), y1 = std::clamp(y1, 0, h - 1);
    }
    const std::size_t i00 = std::size_t(y0) * w + x0, i01 = std::size_t(y0) * w + x1;
    const std::size_t i10 = std::size_t(y1) * w + x0, i11 = std::size_t(y1) * w + x1;
    for (int c = 0; c < 3; ++c) {
      const float* p = metric_.plane(c);
      const float a = p[i00], b = p[i01], d = p[i10], e = p[i11];
      M[c] = (a + (b - a) * tx) + ((d + (e - d) * tx) - (a + (b - a) * tx)) * ty;
    }
  }
  /// The smallest and largest eigenvalue of M over the pixels: bounds of every M(p).
  double min_eigenvalue() const { return lambda_min_; }
  double max_eigenvalue() const { return lambda_max_; }
  /// Largest ratio of M's eigenvalues over the pixels (the stretch², 1 for an isotropic field).
  double max_ratio() const { return ratio_max_; }
  /// True when every pixel has the same M (a constant field).
  bool constant() const { return constant_; }
  /// True when every pixel's J̇ is exactly the identity.
  bool identity() const { return identity_; }

  /// Throws InputError unless the field can be used on `domain`: its extent is the domain's
  /// (within 1e-9 relative), its periodicity the domain's, and, when the domain has a feature
  /// raster, its grid is that raster's grid or a single pixel (a constant field).
  void check_fits(const PlanarDomain& domain) const;

  /// A short description for reports: "constant k=3 angle=0.5", "structure sigma=2 ratio=4", ...
  std::string description;

 private:
  void finish();
  Raster jacobian_, metric_;
  double width_ = 1, height_ = 1, inv_pixel_x_ = 1, inv_pixel_y_ = 1;
  bool toroidal_ = false, identity_ = true, constant_ = true;
  double lambda_min_ = 1, lambda_max_ = 1, ratio_max_ = 1;
};

/// JᵀJ with J̇ (the top of this file): M/σp² + GᵀG/σv² as (xx, xy, yy), from M (3 values) and a
/// row-major nv×2 gradient G. For M = I it is BilateralMetric::jtj bit for bit.
inline void anisotropic_jtj(const BilateralMetric& m, const double* M, const double* G, int nv,
                            double* J) {
  m.jtj(M, G, nv, J);
}

/// The pair's squared spatial distance Δpᵀ M̄ Δp with M̄ = (Ma + Mb)/2, in the units of Δp.
inline double anisotropic_distance2(const double* Ma, const double* Mb, double dx, double dy) {
  const double a = 0.5 * (Ma[0] + Mb[0]), b = 0.5 * (Ma[1] + Mb[1]), c = 0.5 * (Ma[2] + Mb[2]);
  return (a * dx * dx + c * dy * dy) + 2 * b * dx * dy;
}

/// √det(M/σp² + GᵀG/σv²)·σp² at every pixel centre of the domain's feature raster (or, without one,
/// of the field's grid): the dart density with J̇, 1 where J̇ = I and the features are flat.
Raster anisotropic_area_element_raster(const PlanarDomain& domain, const BilateralMetric& m,
                                       const AnisotropyField& field);

}  // namespace bbn
