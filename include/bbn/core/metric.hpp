#pragma once
// The bilateral distance of the paper (Eq. 1) and the lifting map onto the manifold M (Eq. 2).
#include <Eigen/Core>
#include <cmath>
#include <limits>
#include <span>

namespace bbn {

/// d(s,s')² = |Δp|²/σp² + |Δv|²/σv². σv = ∞ is ordinary (spatial) blue noise.
struct BilateralMetric {
  double sigma_p = 1.0;
  double sigma_v = 9.0;

  static BilateralMetric spatial() { return {1.0, std::numeric_limits<double>::infinity()}; }

  bool spatial_only() const { return std::isinf(sigma_v); }
  double inv_sigma_p() const { return 1.0 / sigma_p; }
  double inv_sigma_v() const { return spatial_only() ? 0.0 : 1.0 / sigma_v; }

  /// Throws InputError unless σp > 0 and σv > 0 (σv may be +∞).
  void validate() const;

  /// Dimension of the lifted point q(s): the feature part vanishes when σv = ∞.
  int lifted_dim(int position_dim, int feature_dim) const {
    return position_dim + (spatial_only() ? 0 : feature_dim);
  }

  /// Eq. 2: q(s) = (p/σp, v/σv). Writes lifted_dim() values to q.
  void lift(std::span<const double> p, std::span<const double> v, double* q) const {
    const double ip = inv_sigma_p();
    for (std::size_t i = 0; i < p.size(); ++i) q[i] = p[i] * ip;
    if (spatial_only()) return;
    const double iv = inv_sigma_v();
    for (std::size_t i = 0; i < v.size(); ++i) q[p.size() + i] = v[i] * iv;
  }

  /// Eq. 1, squared, from the spatial and the feature differences.
  double distance2(std::span<const double> dp, std::span<const double> dv) const {
    double sp = 0, sv = 0;
    for (double x : dp) sp += x * x;
    for (double x : dv) sv += x * x;
    const double ip = inv_sigma_p(), iv = inv_sigma_v();
    return sp * ip * ip + sv * iv * iv;
  }
  double distance(std::span<const double> dp, std::span<const double> dv) const {
    return std::sqrt(distance2(dp, dv));
  }

  /// Eq. 4 for a 2-D Euclidean domain: JᵀJ = I/σp² + Gᵀ G / σv², where G (nv×2) is the feature
  /// gradient ∂v/∂p. Its determinant's square root is the area element of M.
  Eigen::Matrix2d jtj(const Eigen::Ref<const Eigen::MatrixXd>& G) const {
    Eigen::Matrix2d m = Eigen::Matrix2d::Identity() * (inv_sigma_p() * inv_sigma_p());
    if (!spatial_only() && G.size() > 0) m += G.transpose() * G * (inv_sigma_v() * inv_sigma_v());
    return m;
  }
  /// Eq. 4 from a row-major nv×2 gradient (in any orthonormal 2-D basis: the plane's x, y or a
  /// surface's tangent frame), without allocation: J = (xx, xy, yy) of JᵀJ.
  void jtj(const double* G, int nv, double* J) const {
    static constexpr double kIdentity[3] = {1, 0, 1};
    jtj(kIdentity, G, nv, J);
  }
  /// The same with the spatial part multiplied by a metric tensor M = J̇ᵀJ̇ (xx, xy, yy):
  /// M/σp² + GᵀG/σv² (anisotropic sampling, domain/anisotropy_field.hpp). M = I is jtj(G, nv, J)
  /// bit for bit.
  void jtj(const double* M, const double* G, int nv, double* J) const {
    const double ip2 = inv_sigma_p() * inv_sigma_p();
    double a = M[0] * ip2, b = M[1] * ip2, c = M[2] * ip2;
    if (!spatial_only()) {
      const double iv2 = inv_sigma_v() * inv_sigma_v();
      for (int k = 0; k < nv; ++k) {
        const double gx = G[2 * k], gy = G[2 * k + 1];
        a += gx * gx * iv2;
        b += gx * gy * iv2;
        c += gy * gy * iv2;
      }
    }
    J[0] = a, J[1] = b, J[2] = c;
  }
  /// √det(JᵀJ) from a row-major nv×2 gradient (the hot-loop form of jtj()).
  double area_element(const double* G, int nv) const {
    double J[3];
    jtj(G, nv, J);
    return std::sqrt(std::max(0.0, J[0] * J[2] - J[1] * J[1]));
  }
};

/// a − b on a circle of the given period (the nearest image), or plain when period ≤ 0.
inline double periodic_delta(double a, double b, double period) {
  const double d = a - b;
  return period > 0 ? d - period * std::round(d / period) : d;
}

/// d_max = √(2A/(√3 N)): the spacing of N points in the densest (hexagonal) packing of a 2-manifold
/// of area A; ρ = d_min / d_max (Lagae and Dutré 2008).
inline double hexagonal_spacing(double area, double n) {
  return std::sqrt(2.0 * area / (std::sqrt(3.0) * n));
}

}  // namespace bbn
