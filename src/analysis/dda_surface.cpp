#include "bbn/analysis/dda_surface.hpp"

#include <fmt/format.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <nanoflann.hpp>

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

#include "bbn/core/error.hpp"
#include "bbn/core/row_major_cloud.hpp"
#include "dda_histogram.hpp"

namespace bbn {

namespace {

using Tree3 =
    nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, RowMajorCloud>,
                                        RowMajorCloud, 3, std::size_t>;

double dot3(const double* a, const double* b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

// Mean and smallest eigenvalue of J' = (JᵀJ)^½ from JᵀJ's entries (xx, xy, yy).
std::pair<double, double> square_jacobian_eigenvalues(const double* J) {
  const double tr = J[0] + J[2], det = J[0] * J[2] - J[1] * J[1];
  const double disc = std::sqrt(std::max(0.0, 0.25 * tr * tr - det));
  const double hi = std::sqrt(std::max(0.0, 0.5 * tr + disc));
  const double lo = std::sqrt(std::max(0.0, 0.5 * tr - disc));
  return {0.5 * (hi + lo), lo};
}

// Per set: each sample's tangent frame (t1, t2, n of its nearest dense point) and, bilateral,
// J'⁻¹ in that frame as (a, b, c) of [[a, b], [b, c]].
struct SurfacePrepared {
  const SampleSet* s = nullptr;
  std::size_t n = 0;
  double spacing = 0, search = 0, window = 0, mean_eigenvalue = 1;
  std::vector<double> frame;  // 9 per sample
  std::vector<double> jinv;   // 3 per sample (bilateral)
};

SurfacePrepared prepare(const SampleSet& s, const DiscreteDomain& surf, const DdaOptions& o,
                        double area, double E) {
  if (s.position_dim != 3)
    throw InputError(
        fmt::format("dda on a surface: samples must be 3-D positions (got {}-D)", s.position_dim));
  if (s.size() < 2) throw InputError("dda: a point set needs at least 2 points");
  SurfacePrepared p;
  p.s = &s;
  p.n = s.size();
  p.mean_eigenvalue = E;
  p.frame.resize(9 * p.n);
  const bool bilateral = o.variant == DdaVariant::Bilateral;
  if (bilateral) p.jinv.resize(3 * p.n);
  double lmin = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < p.n; ++i) {
    const double* x = &s.positions[3 * i];
    if (!std::isfinite(x[0]) || !std::isfinite(x[1]) || !std::isfinite(x[2]))
      throw InputError(fmt::format("dda on a surface: sample {} has a non-finite position", i));
    const std::size_t k = surf.nearest(x);
    std::copy(surf.frame(k), surf.frame(k) + 9, &p.frame[9 * i]);
    if (!bilateral) continue;
    const double* J = surf.jtj(k);
    Eigen::Matrix2d M;
    M << J[0], J[1], J[1], J[2];
    const Eigen::Matrix2d inv = square_jacobian(M).inverse();
    p.jinv[3 * i] = inv(0, 0), p.jinv[3 * i + 1] = inv(0, 1), p.jinv[3 * i + 2] = inv(1, 1);
    lmin = std::min(lmin, square_jacobian_eigenvalues(J).second);
  }
  const double bin = 2.0 * o.range / o.resolution;
  const double reach = (o.range + 3.0 * o.kernel_sigma * bin) * std::sqrt(2.0);  // in s0
  double factor = 1;  // |d| ≤ factor·|χ|
  if (bilateral) {
    p.spacing = std::sqrt(surf.lifted_area() / double(p.n)) / E;
    factor = E / lmin;  // |χ| ≥ λ_min(J')·|d|/E
  } else {
    p.spacing = std::sqrt(area / double(p.n));
  }
  p.window = reach / std::sqrt(2.0) * p.spacing;
  // |p_j − p_i| ≥ |d|; the 2 % keeps pairs whose chord leaves the tangent plane (curvature) at the
  // window's corners.
  p.search = 1.02 * reach * p.spacing * factor;
  return p;
}

// The ordered pairs i ≠ j within the search radius in R³ whose |χ|∞ ≤ window, for i in [i0, i1),
// each i's neighbours in index order.
class SurfaceDifferences {
 public:
  SurfaceDifferences(const SurfacePrepared& p, const DdaOptions& o)
      : p_(p),
        o_(o),
        cloud_{p.s->positions.data(), p.n, 3},
        tree_(3, cloud_, nanoflann::KDTreeSingleIndexAdaptorParams(12)) {
    tree_.buildIndex();
  }

  template <class Fn>
  void visit(std::size_t i0, std::size_t i1, Fn&& fn) const {
    const SurfacePrepared& p = p_;
    const double* P = p.s->positions.data();
    const double inv_e = 1.0 / p.mean_eigenvalue;
    const bool bilateral = o_.variant == DdaVariant::Bilateral;
    std::vector<std::pair<std::size_t, double>> m;
    nanoflann::SearchParams params;
    params.sorted = false;
    for (std::size_t i = i0; i != i1; ++i) {
      m.clear();
      tree_.radiusSearch(&P[3 * i], p.search * p.search, m, params);
      std::sort(m.begin(), m.end());
      const double* Fi = &p.frame[9 * i];
      for (const auto& [j, d2] : m) {
        if (j == i) continue;
        const double* Fj = &p.frame[9 * j];
        if (dot3(Fi + 6, Fj + 6) < -0.5) continue;  // the other side of a thin sheet
        const double D[3] = {P[3 * j] - P[3 * i], P[3 * j + 1] - P[3 * i + 1],
                             P[3 * j + 2] - P[3 * i + 2]};
        // The tangent projection's direction with the chord's length: where the surface turns
        // (a crease) the projection alone would fold the far side onto a line.
        double dx = dot3(Fi, D), dy = dot3(Fi + 3, D);
        const double proj = std::sqrt(dx * dx + dy * dy);
        if (!(proj > 0)) continue;
        const double stretch = std::sqrt(d2) / proj;
        dx *= stretch, dy *= stretch;
        double chx = dx, chy = dy;
        if (bilateral) {
          // s_j's J'⁻¹ in s_i's basis: R·M·Rᵀ, R the rotation closest to Q = [t_a(i)·t_b(j)]
          // (its polar factor, angle atan2(Q10 − Q01, Q00 + Q11)).
          const double q00 = dot3(Fi, Fj), q01 = dot3(Fi, Fj + 3);
          const double q10 = dot3(Fi + 3, Fj), q11 = dot3(Fi + 3, Fj + 3);
          double c = q00 + q11, s = q10 - q01;
          const double h = std::hypot(c, s);
          c = h > 0 ? c / h : 1.0, s = h > 0 ? s / h : 0.0;
          const double ma = p.jinv[3 * j], mb = p.jinv[3 * j + 1], mc = p.jinv[3 * j + 2];
          // R M Rᵀ for R = [[c, −s], [s, c]].
          const double ra = c * c * ma - 2 * c * s * mb + s * s * mc;
          const double rb = c * s * (ma - mc) + (c * c - s * s) * mb;
          const double rc = s * s * ma + 2 * c * s * mb + c * c * mc;
          // Eq. 13: χ = (1/E(λ)) · ((J'⁻¹(s_i) + J'⁻¹(s_j))/2)⁻¹ · d
          const double a = 0.5 * (p.jinv[3 * i] + ra);
          const double b = 0.5 * (p.jinv[3 * i + 1] + rb);
          const double cc = 0.5 * (p.jinv[3 * i + 2] + rc);
          const double idet = inv_e / (a * cc - b * b);
          chx = (cc * dx - b * dy) * idet, chy = (a * dy - b * dx) * idet;
        }
        if (std::abs(chx) > p.window || std::abs(chy) > p.window) continue;
        fn(chx, chy, 1.0);
      }
    }
  }

 private:
  const SurfacePrepared& p_;
  const DdaOptions& o_;
  RowMajorCloud cloud_;
  Tree3 tree_;
};

void check_surface(const DiscreteDomain& surf) {
  if (surf.position_dim() != 3 || !surf.frame(0))
    throw InputError(
        "dda on a surface needs a surface domain (DiscreteDomain::from_surface), not a planar "
        "one: use dda() for planar points");
}

}  // namespace

double mean_square_jacobian_eigenvalue(const DiscreteDomain& surf) {
  check_surface(surf);
  double num = 0, den = 0;
  for (std::size_t k = 0; k < surf.size(); ++k) {
    num += surf.weight(k) * square_jacobian_eigenvalues(surf.jtj(k)).first;
    den += surf.weight(k);
  }
  return num / den;
}

DdaResult dda_surface(const std::vector<SampleSet>& sets, const DiscreteDomain& surf,
                      const DdaOptions& o) {
  detail::validate_dda_options(o);
  if (sets.empty()) throw InputError("dda: no point sets");
  check_surface(surf);
  if (o.variant == DdaVariant::Adaptive)
    throw InputError(
        "the adaptive DDA is not available on surfaces (no local radii there): use the uniform "
        "or the bilateral variant");
  if (o.variant == DdaVariant::Anisotropic)
    throw InputError(
        "the anisotropic DDA is not available on surfaces (an anisotropy field is planar): use "
        "the uniform or the bilateral variant");
  const bool bilateral = o.variant == DdaVariant::Bilateral;
  if (bilateral && (o.metric.sigma_p != surf.metric().sigma_p ||
                    o.metric.inv_sigma_v() != surf.metric().inv_sigma_v()))
    throw InputError(fmt::format(
        "bilateral dda on a surface: the metric (σp {}, σv {}) differs from the one the surface's "
        "JᵀJ was built with (σp {}, σv {}): build the domain with the same metric",
        o.metric.sigma_p, o.metric.sigma_v, surf.metric().sigma_p, surf.metric().sigma_v));
  double area = 0;
  for (std::size_t k = 0; k < surf.size(); ++k) area += surf.weight(k);
  const double E = bilateral ? mean_square_jacobian_eigenvalue(surf) : 1.0;
  detail::DdaHistogram hist(o);
  for (const SampleSet& s : sets) {
    const SurfacePrepared p = prepare(s, surf, o, area, E);
    const SurfaceDifferences diffs(p, o);
    hist.add_set(p.n, p.spacing,
                 [&](std::size_t i0, std::size_t i1, auto&& fn) { diffs.visit(i0, i1, fn); });
  }
  return hist.finish(E);
}

}  // namespace bbn
