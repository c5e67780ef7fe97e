#pragma once
// A planar sampling domain: a rectangle of unit area (aspect kept) or the unit torus, with an
// optional feature field v(p) given on a raster (an image's grey or RGB values, or an analytic
// field rasterised). It answers what every synthesis and analysis step needs: the feature and its
// gradient at any position, the Jacobian J = [I/σp ; ∇v/σv] (Eq. 4), JᵀJ, the area element
// √det(JᵀJ) and the lifted area A_M.
//
// Coordinates (the same everywhere in bbn): origin at the top-left corner, x to the right, y down;
// a raster of W×H pixels covers [0, W/√(WH)] × [0, H/√(WH)], pixel (i, j) centred at
// ((i+½)h, (j+½)h) with h = 1/√(WH). Features are in [0, 1].
#include <Eigen/Core>
#include <memory>
#include <string>

#include "bbn/core/local_fit.hpp"
#include "bbn/core/metric.hpp"
#include "bbn/core/raster.hpp"

namespace bbn {

enum class AnalyticFeature { Step, Ramp, Circle };

/// How gradient() reads the per-pixel fitted gradients between pixel centres: bilinearly (smooth,
/// the default) or from the pixel containing p (piecewise constant, discontinuous at pixel edges:
/// the "wrong derivatives" of the paper's Figure 12, for comparison only).
enum class GradientLookup { Bilinear, Nearest };

struct FeatureFieldOptions {
  int fit_radius = 3;  ///< ring neighbourhood of the local fit (Appendix B)
  FitOrder fit_order = FitOrder::Quadratic;
  GradientLookup gradient = GradientLookup::Bilinear;
};

/// "bilinear" | "nearest" (InputError otherwise), and back.
GradientLookup parse_gradient_lookup(const std::string& name);
std::string to_string(GradientLookup g);

class PlanarDomain {
 public:
  /// The unit square [0,1]², plain or toroidal, without features.
  static PlanarDomain unit_square(bool toroidal);
  /// The unit square with an analytic feature field rasterised at resolution×resolution:
  /// step (v = 1 for x > ½), ramp (v = x) or circle (v = 1 inside radius ¼ around the centre).
  static PlanarDomain analytic(AnalyticFeature f, bool toroidal, int resolution = 1024,
                               const FeatureFieldOptions& fit = {});
  /// The rectangle of a width × height image without a feature field: the coordinates and pixel
  /// size from_raster gives such an image (unit area, pixel 1/√(WH), bit for bit), for drawing
  /// positions read back from a file (bbn render). InputError below 1×1.
  static PlanarDomain pixel_grid(int width, int height, bool toroidal = false);
  /// A raster of features in [0, 1] (1 channel for grey, 3 for RGB); unit area, aspect kept.
  static PlanarDomain from_raster(const Raster& features, bool toroidal = false,
                                  const FeatureFieldOptions& fit = {});

  double width() const { return width_; }
  double height() const { return height_; }
  double area() const { return width_ * height_; }
  bool toroidal() const { return toroidal_; }
  int feature_dim() const { return value_.channels; }
  bool has_raster() const { return !value_.empty(); }
  /// Pixel grid of the feature field (0×0 without features) and the side of one pixel.
  int raster_width() const { return value_.width; }
  int raster_height() const { return value_.height; }
  double pixel_size() const { return pixel_; }
  bool contains(double x, double y) const { return x >= 0 && y >= 0 && x < width_ && y < height_; }

  /// The smoothed feature (the fit's value) at p, by bilinear interpolation. Writes feature_dim().
  /// (Inline: dart throwing calls it once per dart.)
  void feature(double x, double y, double* v) const {
    const double px = x / pixel_, py = y / pixel_;
    for (int c = 0; c < value_.channels; ++c) v[c] = value_.bilinear(px, py, c, toroidal_);
  }
  /// ∂v/∂p at p, row-major feature_dim()×2, by bilinear interpolation of the fitted gradients (or
  /// the containing pixel's, with GradientLookup::Nearest).
  void gradient(double x, double y, double* G) const;
  /// Eq. 4: JᵀJ = I/σp² + ∇vᵀ∇v/σv² at p.
  Eigen::Matrix2d jtj(double x, double y, const BilateralMetric& m) const;
  /// √det(JᵀJ) at p: the area element of the lifted manifold M.
  double area_element(double x, double y, const BilateralMetric& m) const;
  /// √det(JᵀJ) at every pixel centre (the raster the dart thrower draws from), times σp² so that a
  /// flat region reads 1. Empty without a feature raster.
  Raster area_element_raster(const BilateralMetric& m) const;
  /// A_M = ∫ √det(JᵀJ) dp (midpoint rule over the pixels; exact without features).
  double lifted_area(const BilateralMetric& m) const;

  /// The fitted feature values per pixel (the raster feature() interpolates).
  const Raster& feature_raster() const { return value_; }
  /// The fitted gradients per pixel (2 channels per feature channel: ∂/∂x then ∂/∂y, per unit of
  /// position), the raster gradient() interpolates.
  const Raster& gradient_raster() const { return gradient_; }

  /// Pixel containing p (clamped, or wrapped on the torus).
  int pixel_x(double x) const;
  int pixel_y(double y) const;

  /// Wrapped difference a − b along x / y (toroidal domains), plain otherwise.
  double delta_x(double a, double b) const {
    return periodic_delta(a, b, toroidal_ ? width_ : 0.0);
  }
  double delta_y(double a, double b) const {
    return periodic_delta(a, b, toroidal_ ? height_ : 0.0);
  }

 private:
  double width_ = 1, height_ = 1, pixel_ = 0;
  bool toroidal_ = false, nearest_gradient_ = false;
  Raster value_, gradient_;  // gradient_ per unit of position (not per pixel)
};

/// Parses "step" | "ramp" | "circle" (throws InputError otherwise).
AnalyticFeature parse_analytic_feature(const std::string& name);

}  // namespace bbn
