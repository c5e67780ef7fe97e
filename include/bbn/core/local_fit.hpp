#pragma once
// Derivatives of a feature field by a local polynomial fit (paper, Appendix B): fit a smooth
// quadratic ṽ(p) over a 3–5 ring neighbourhood before differentiating, so that the Jacobian J is
// smooth and a one-pixel edge does not become an infinitely thin wall. A first-order (linear) fit
// is available for comparison only.
#include <Eigen/Core>
#include <string>

#include "bbn/core/raster.hpp"

namespace bbn {

enum class FitOrder { Linear = 1, Quadratic = 2 };

/// "linear" | "quadratic" (InputError otherwise), and back.
FitOrder parse_fit_order(const std::string& name);
std::string to_string(FitOrder order);

/// Weighted least-squares fit of v ≈ a + b x + c y [+ d x² + e xy + f y²] over scattered offsets
/// (n×2, relative to the evaluation point). Returns (a, b, c[, d, e, f]): a is the fitted value,
/// (b, c) the gradient at the origin. Works for any neighbourhood (pixels, surface points).
Eigen::VectorXd fit_local_polynomial(const Eigen::Ref<const Eigen::MatrixX2d>& offsets,
                                     const Eigen::Ref<const Eigen::VectorXd>& values,
                                     const Eigen::Ref<const Eigen::VectorXd>& weights,
                                     FitOrder order);

/// On a regular grid the fit is linear in the pixel values, so it is a convolution. These are its
/// kernels ((2·radius+1)² each, row = dy, column = dx) for the value and the two derivatives (per
/// pixel), with Gaussian weights of standard deviation radius/2 (ring neighbourhood of `radius`).
struct LocalFitKernels {
  int radius = 3;
  Eigen::MatrixXd value, dx, dy;
};
LocalFitKernels grid_fit_kernels(int radius, FitOrder order);

/// The fitted value and gradient of every channel of a raster: `value` has the raster's channels,
/// `gradient` 2 per channel (∂/∂x then ∂/∂y, per pixel). Borders are clamped, or wrapped when
/// periodic. Multi-threaded; the kernels are applied as sums of separable passes (SVD), so the cost
/// is linear in the neighbourhood radius.
struct LocalFitResult {
  Raster value, gradient;
};
LocalFitResult fit_raster(const Raster& in, int radius, FitOrder order, bool periodic);

/// 2-D convolution of every channel with `kernel` (odd size, centred), decomposed into separable
/// rank-1 terms.
Raster convolve(const Raster& in, const Eigen::MatrixXd& kernel, bool periodic);

}  // namespace bbn
