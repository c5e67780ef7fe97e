#include "bbn/core/local_fit.hpp"

#include <fmt/format.h>
#include <tbb/parallel_for.h>
#include <Eigen/Dense>
#include <Eigen/SVD>
#include <cmath>

#include "bbn/core/error.hpp"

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
// Borders are handled once per row (a padded copy) or once per tap (a clamped row index), so the
// inner loops are plain multiply-adds over contiguous rows.
void pass(const float* in, float* out, int w, int h, const Eigen::VectorXd& k, bool horizontal,
          bool periodic) {
  const int r = int(k.size()) / 2;
  std::vector<float> kf(k.size());
  for (Eigen::Index i = 0; i < k.size(); ++i) kf[i] = float(k[i]);
  auto edge = [&](int i, int n) { return periodic ? Raster::wrap(i, n) : std::clamp(i, 0, n - 1); };
  if (horizontal) {
    tbb::parallel_for(0, h, [&](int y) {
      std::vector<float> row(std::size_t(w) + 2 * r);
      const float* src = in + std::size_t(y) * w;
      for (int x = -r; x < w + r; ++x) row[x + r] = src[edge(x, w)];
      float* dst = out + std::size_t(y) * w;
      for (int x = 0; x < w; ++x) {
        float s = 0;
        for (int t = 0; t <= 2 * r; ++t) s += kf[t] * row[x + t];
        dst[x] = s;
      }
    });
  } else {
    tbb::parallel_for(0, h, [&](int y) {
      float* dst = out + std::size_t(y) * w;
      std::fill(dst, dst + w, 0.f);
      for (int t = -r; t <= r; ++t) {
        const float kt = kf[t + r];
        const float* src = in + std::size_t(edge(y + t, h)) * w;
        for (int x = 0; x < w; ++x) dst[x] += kt * src[x];
      }
    });
  }
}

}  // namespace

FitOrder parse_fit_order(const std::string& name) {
  if (name == "linear") return FitOrder::Linear;
  if (name == "quadratic") return FitOrder::Quadratic;
  throw InputError(fmt::format("unknown fit order '{}': use linear or quadratic", name));
}

std::string to_string(FitOrder order) {
  return order == FitOrder::Linear ? "linear" : "quadratic";
}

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
