#include "bbn/core/local_fit.hpp"

#include <tbb/parallel_for.h>
#include <Eigen/Dense>
#include <Eigen/SVD>
#include <cmath>

namespace bbn {

namespace {

int basis_size(FitOrder order) {
  return order == FitOrder::Quadratic ? 6 : 3;
}

void basis_row(double x, double y, FitOrder order, double* out) {
  out[0] = 1, out[1] = x, out[2] = y;
  if (order == FitOrder::Quadratic) out[3] = x * x, out[4] = x * y, out[5] = y * y;
}

// One separable pass along x (horizontal) or y (vertical) with a 1-D kernel centred at its middle.
void pass(const float* in, float* out, int w, int h, const Eigen::VectorXd& k, bool horizontal,
          bool periodic) {
  const int r = int(k.size()) / 2;
  tbb::parallel_for(0, h, [&](int y) {
    for (int x = 0; x < w; ++x) {
      double s = 0;
      for (int t = -r; t <= r; ++t) {
        int xx = horizontal ? x + t : x, yy = horizontal ? y : y + t;
        if (periodic) {
          xx = Raster::wrap(xx, w), yy = Raster::wrap(yy, h);
        } else {
          xx = std::clamp(xx, 0, w - 1), yy = std::clamp(yy, 0, h - 1);
        }
        s += k[t + r] * in[std::size_t(yy) * w + xx];
      }
      out[std::size_t(y) * w + x] = float(s);
    }
  });
}

}  // namespace

Eigen::VectorXd fit_local_polynomial(const Eigen::Ref<const Eigen::MatrixX2d>& offsets,
                                     const Eigen::Ref<const Eigen::VectorXd>& values,
                                     const Eigen::Ref<const Eigen::VectorXd>& weights,
                                     FitOrder order) {
  const int k = basis_size(order);
  Eigen::MatrixXd A(offsets.rows(), k);
  for (Eigen::Index i = 0; i < offsets.rows(); ++i) {
    double row[6];
    basis_row(offsets(i, 0), offsets(i, 1), order, row);
    for (int j = 0; j < k; ++j) A(i, j) = row[j];
  }
  const Eigen::MatrixXd AtW = A.transpose() * weights.asDiagonal();
  // A complete orthogonal decomposition of the small normal matrix: a rank-deficient neighbourhood
  // (too few or collinear points) gives the least-norm answer instead of NaN.
  return (AtW * A).completeOrthogonalDecomposition().solve(AtW * values);
}

LocalFitKernels grid_fit_kernels(int radius, FitOrder order) {
  const int n = 2 * radius + 1;
  const double s = std::max(0.5, radius / 2.0);
  Eigen::MatrixX2d off(n * n, 2);
  Eigen::VectorXd w(n * n);
  for (int dy = -radius, i = 0; dy <= radius; ++dy)
    for (int dx = -radius; dx <= radius; ++dx, ++i) {
      off(i, 0) = dx, off(i, 1) = dy;
      w[i] = std::exp(-(dx * dx + dy * dy) / (2 * s * s));
    }
  const int k = basis_size(order);
  Eigen::MatrixXd A(n * n, k);
  for (int i = 0; i < n * n; ++i) {
    double row[6];
    basis_row(off(i, 0), off(i, 1), order, row);
    for (int j = 0; j < k; ++j) A(i, j) = row[j];
  }
  const Eigen::MatrixXd AtW = A.transpose() * w.asDiagonal();
  // Row j of (AᵀWA)⁻¹AᵀW maps the window's values to coefficient j: the fit as a linear filter.
  const Eigen::MatrixXd M = (AtW * A).ldlt().solve(AtW);
  LocalFitKernels K;
  K.radius = radius;
  auto as_kernel = [&](int j) {
    Eigen::MatrixXd m(n, n);
    for (int i = 0; i < n * n; ++i) m(i / n, i % n) = M(j, i);
    return m;
  };
  K.value = as_kernel(0), K.dx = as_kernel(1), K.dy = as_kernel(2);
  return K;
}

Raster convolve(const Raster& in, const Eigen::MatrixXd& kernel, bool periodic) {
  Raster out(in.width, in.height, in.channels, 0.f);
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(kernel, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const auto& sv = svd.singularValues();
  std::vector<float> tmp(in.pixels()), term(in.pixels());
  for (int c = 0; c < in.channels; ++c) {
    float* o = out.plane(c);
    for (Eigen::Index t = 0; t < sv.size(); ++t) {
      if (sv[t] <= 1e-12 * std::max(1.0, sv[0])) break;
      const Eigen::VectorXd col = svd.matrixU().col(t) * sv[t];  // along y (rows)
      const Eigen::VectorXd row = svd.matrixV().col(t);          // along x (columns)
      pass(in.plane(c), tmp.data(), in.width, in.height, row, true, periodic);
      pass(tmp.data(), term.data(), in.width, in.height, col, false, periodic);
      for (std::size_t i = 0; i < in.pixels(); ++i) o[i] += term[i];
    }
  }
  return out;
}

LocalFitResult fit_raster(const Raster& in, int radius, FitOrder order, bool periodic) {
  const LocalFitKernels K = grid_fit_kernels(radius, order);
  LocalFitResult r;
  r.value = convolve(in, K.value, periodic);
  const Raster gx = convolve(in, K.dx, periodic), gy = convolve(in, K.dy, periodic);
  r.gradient = Raster(in.width, in.height, 2 * in.channels);
  for (int c = 0; c < in.channels; ++c) {
    std::copy(gx.plane(c), gx.plane(c) + in.pixels(), r.gradient.plane(2 * c));
    std::copy(gy.plane(c), gy.plane(c) + in.pixels(), r.gradient.plane(2 * c + 1));
  }
  return r;
}

}  // namespace bbn
