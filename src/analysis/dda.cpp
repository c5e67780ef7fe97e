#include "bbn/analysis/dda.hpp"

#include <fmt/format.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <nanoflann.hpp>

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <memory>
#include <numbers>
#include <vector>

#include "bbn/core/error.hpp"
#include "dda_histogram.hpp"

namespace bbn {

namespace {

struct Cloud2 {
  const double* data;
  std::size_t n;
  std::size_t kdtree_get_point_count() const { return n; }
  double kdtree_get_pt(std::size_t i, std::size_t d) const { return data[2 * i + d]; }
  template <class B>
  bool kdtree_get_bbox(B&) const {
    return false;
  }
};
using Tree2 = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, Cloud2>,
                                                  Cloud2, 2, std::size_t>;

void validate(const DdaOptions& o) {
  detail::validate_dda_options(o);
}

// Everything the difference transform χ needs for one set.
struct Prepared {
  const SampleSet* s = nullptr;
  std::size_t n = 0;
  double spacing = 0;          // s0, domain units
  double search = 0;           // spatial search radius, domain units
  double window = 0;           // |χ| components kept up to this, domain units
  std::vector<double> radius;  // adaptive: r(s)
  double mean_radius = 1;
  std::vector<double> jinv;  // bilateral: J'⁻¹(s) as (a, b, c) of [[a, b], [b, c]]
  double mean_eigenvalue = 1;
};

std::vector<double> estimate_radius(const SampleSet& s, int k) {
  const std::size_t n = s.size();
  Cloud2 cloud{s.positions.data(), n};
  Tree2 tree(2, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(12));
  tree.buildIndex();
  std::vector<double> r(n);
  const std::size_t K = std::min<std::size_t>(k + 1, n);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1024), [&](const auto& rg) {
    std::vector<std::size_t> idx(K);
    std::vector<double> d2(K);
    for (std::size_t i = rg.begin(); i != rg.end(); ++i) {
      const std::size_t got = tree.knnSearch(&s.positions[2 * i], K, idx.data(), d2.data());
      double sum = 0;
      std::size_t m = 0;
      for (std::size_t j = 0; j < got; ++j)
        if (idx[j] != i) sum += std::sqrt(d2[j]), ++m;
      r[i] = m ? sum / double(m) : 0.0;
    }
  });
  return r;
}

// E is E(λ) (bilateral, anisotropic) and `lifted` the anisotropic lifted area (anisotropic only).
Prepared prepare(const SampleSet& s, const PlanarDomain& dom, const DdaOptions& o, double E,
                 double lifted) {
  if (s.position_dim != 2)
    throw InputError(fmt::format("dda: points must be 2-D (got {}-D)", s.position_dim));
  if (s.size() < 2) throw InputError("dda: a point set needs at least 2 points");
  Prepared p;
  p.s = &s;
  p.n = s.size();
  const double base = std::sqrt(dom.area() / double(p.n));
  const double bin = 2.0 * o.range / o.resolution;
  const double reach = (o.range + 3.0 * o.kernel_sigma * bin) * std::sqrt(2.0);  // in s0
  double factor = 1;  // |d| ≤ factor·|χ|
  switch (o.variant) {
    case DdaVariant::Uniform:
      p.spacing = base;
      break;
    case DdaVariant::Adaptive: {
      p.radius = s.adaptive() ? s.radius : estimate_radius(s, o.radius_neighbours);
      double m = 0, m2 = 0, rmax = 0, rmin = std::numeric_limits<double>::infinity();
      for (double r : p.radius)
        m += r, m2 += r * r, rmax = std::max(rmax, r), rmin = std::min(rmin, r);
      if (!(rmin > 0)) throw InputError("dda: adaptive analysis needs positive local radii");
      m /= double(p.n), m2 /= double(p.n);
      p.mean_radius = m;
      p.spacing = base * m / std::sqrt(m2);  // normalised spacing r̄·√(A/N)/rms(r)
      factor = rmax / m;                     // 2r̄/(r+r') ≥ r̄/r_max
      break;
    }
    case DdaVariant::Bilateral:
    case DdaVariant::Anisotropic: {
      const bool aniso = o.variant == DdaVariant::Anisotropic;
      p.mean_eigenvalue = E;
      p.spacing = std::sqrt((aniso ? lifted : dom.lifted_area(o.metric)) / double(p.n)) / E;
      p.jinv.resize(3 * p.n);
      double lmin = std::numeric_limits<double>::infinity();
      for (std::size_t i = 0; i < p.n; ++i) {
        const double x = s.positions[2 * i], y = s.positions[2 * i + 1];
        const Eigen::Matrix2d jp =
            square_jacobian(aniso ? anisotropic_jtj_at(dom, o.metric, *o.anisotropy, x, y)
                                  : dom.jtj(x, y, o.metric));
        const Eigen::Matrix2d inv = jp.inverse();
        p.jinv[3 * i] = inv(0, 0), p.jinv[3 * i + 1] = inv(0, 1), p.jinv[3 * i + 2] = inv(1, 1);
        const double tr = jp.trace(), det = jp.determinant();
        lmin = std::min(lmin, 0.5 * tr - std::sqrt(std::max(0.0, 0.25 * tr * tr - det)));
      }
      factor = E / lmin;  // |χ| ≥ λ_min(J')·|d|/E
      break;
    }
  }
  p.window = reach / std::sqrt(2.0) * p.spacing;
  p.search = reach * p.spacing * factor;
  return p;
}

// The ordered pairs i ≠ j with |χ|∞ ≤ window. Neighbours come from a uniform cell grid that wraps
// on a torus and visits every cell at most once, so a window larger than the domain still counts
// each pair once (with its minimal-image difference).
class DifferenceGrid {
 public:
  DifferenceGrid(const Prepared& p, const PlanarDomain& dom, const DdaOptions& o)
      : p_(p), dom_(dom), o_(o), s_(*p.s) {
    W_ = dom.width(), H_ = dom.height(), A_ = W_ * H_;
    torus_ = dom.toroidal();
    const double cell_target = std::max(p.search / 2.0, std::sqrt(A_ / double(p.n)));
    nx_ = std::clamp(int(W_ / cell_target), 1, 2048);
    ny_ = std::clamp(int(H_ / cell_target), 1, 2048);
    cw_ = W_ / nx_, ch_ = H_ / ny_;
    // CSR cell lists.
    start_.assign(std::size_t(nx_) * ny_ + 1, 0), order_.resize(p.n);
    for (std::size_t i = 0; i < p.n; ++i) ++start_[cell_index(i) + 1];
    for (std::size_t c = 1; c < start_.size(); ++c) start_[c] += start_[c - 1];
    std::vector<std::size_t> fill(start_.begin(), start_.end() - 1);
    for (std::size_t i = 0; i < p.n; ++i) order_[fill[cell_index(i)]++] = i;
    rx_ = int(std::ceil(p.search / cw_)), ry_ = int(std::ceil(p.search / ch_));
    all_x_ = torus_ && 2 * rx_ + 1 >= nx_, all_y_ = torus_ && 2 * ry_ + 1 >= ny_;
  }

  /// fn(chi_x, chi_y, weight) for every pair (i, j) with i in [i0, i1), in a fixed order (i, then
  /// the cells row by row, then the cell's list).
  template <class Fn>
  void visit(std::size_t i0, std::size_t i1, Fn&& fn) const {
    const Prepared& p = p_;
    const SampleSet& s = s_;
    const double search2 = p.search * p.search;
    const double inv_e = 1.0 / p.mean_eigenvalue;
    for (std::size_t i = i0; i != i1; ++i) {
      const double xi = s.positions[2 * i], yi = s.positions[2 * i + 1];
      const auto [cx, cy] = cell_of(xi, yi);
      const int y0 = all_y_ ? 0 : cy - ry_, y1 = all_y_ ? ny_ - 1 : cy + ry_;
      const int x0 = all_x_ ? 0 : cx - rx_, x1 = all_x_ ? nx_ - 1 : cx + rx_;
      for (int gy = y0; gy <= y1; ++gy) {
        int yy = gy;
        if (torus_)
          yy = Raster::wrap(gy, ny_);
        else if (gy < 0 || gy >= ny_)
          continue;
        for (int gx = x0; gx <= x1; ++gx) {
          int xx = gx;
          if (torus_)
            xx = Raster::wrap(gx, nx_);
          else if (gx < 0 || gx >= nx_)
            continue;
          const std::size_t c = std::size_t(yy) * nx_ + xx;
          for (std::size_t k = start_[c]; k < start_[c + 1]; ++k) {
            const std::size_t j = order_[k];
            if (j == i) continue;
            const double dx = dom_.delta_x(s.positions[2 * j], xi);
            const double dy = dom_.delta_y(s.positions[2 * j + 1], yi);
            if (dx * dx + dy * dy > search2) continue;
            double wgt = 1;
            if (!torus_ && o_.edge_correction) {
              const double ov = (W_ - std::abs(dx)) * (H_ - std::abs(dy));
              if (ov <= 0) continue;
              wgt = A_ / ov;
            }
            double chx = dx, chy = dy;
            if (o_.variant == DdaVariant::Adaptive) {
              const double f = 2.0 * p.mean_radius / (p.radius[i] + p.radius[j]);
              chx *= f, chy *= f;
            } else if (o_.variant == DdaVariant::Bilateral ||
                       o_.variant == DdaVariant::Anisotropic) {
              // Eq. 13: χ = (1/E(λ)) · ((J'⁻¹(s) + J'⁻¹(s'))/2)⁻¹ · d
              const double a = 0.5 * (p.jinv[3 * i] + p.jinv[3 * j]);
              const double b = 0.5 * (p.jinv[3 * i + 1] + p.jinv[3 * j + 1]);
              const double cc = 0.5 * (p.jinv[3 * i + 2] + p.jinv[3 * j + 2]);
              const double idet = inv_e / (a * cc - b * b);
              const double tx = (cc * dx - b * dy) * idet, ty = (a * dy - b * dx) * idet;
              chx = tx, chy = ty;
            }
            if (std::abs(chx) > p.window || std::abs(chy) > p.window) continue;
            fn(chx, chy, wgt);
          }
        }
      }
    }
  }

 private:
  std::pair<int, int> cell_of(double x, double y) const {
    const int cx = std::clamp(int(std::floor(x / cw_)), 0, nx_ - 1);
    const int cy = std::clamp(int(std::floor(y / ch_)), 0, ny_ - 1);
    return {cx, cy};
  }
  std::size_t cell_index(std::size_t i) const {
    const auto [cx, cy] = cell_of(s_.positions[2 * i], s_.positions[2 * i + 1]);
    return std::size_t(cy) * nx_ + cx;
  }

  const Prepared& p_;
  const PlanarDomain& dom_;
  const DdaOptions& o_;
  const SampleSet& s_;
  double W_ = 0, H_ = 0, A_ = 0, cw_ = 0, ch_ = 0;
  bool torus_ = false, all_x_ = false, all_y_ = false;
  int nx_ = 1, ny_ = 1, rx_ = 0, ry_ = 0;
  std::vector<std::size_t> start_, order_;
};

// E(λ) and the anisotropic lifted area for the variant (1 and unused for uniform and adaptive).
AnisotropicMeasures variant_measures(const PlanarDomain& dom, const DdaOptions& o) {
  if (o.variant == DdaVariant::Bilateral)
    return {mean_square_jacobian_eigenvalue(dom, o.metric), 1.0};
  if (o.variant == DdaVariant::Anisotropic)
    return anisotropic_measures(dom, o.metric, *o.anisotropy);
  return {1.0, 1.0};
}

}  // namespace

Eigen::Matrix2d square_jacobian(const Eigen::Matrix2d& jtj) {
  // Eq. 12 in closed form for a 2×2 SPD matrix: √M = (M + √det M · I) / √(tr M + 2√det M).
  const double sd = std::sqrt(std::max(0.0, jtj.determinant()));
  const double t = std::sqrt(jtj.trace() + 2.0 * sd);
  if (!(t > 0)) throw InputError("square Jacobian: JᵀJ is not positive definite");
  return (jtj + sd * Eigen::Matrix2d::Identity()) / t;
}

double mean_square_jacobian_eigenvalue(const PlanarDomain& dom, const BilateralMetric& m) {
  const int w = dom.has_raster() ? dom.raster_width() : 256;
  const int h = dom.has_raster() ? dom.raster_height() : 256;
  const double px = dom.width() / w, py = dom.height() / h;
  std::vector<double> rows(h, 0.0);
  tbb::parallel_for(0, h, [&](int j) {
    double acc = 0;
    for (int i = 0; i < w; ++i) {
      const Eigen::Matrix2d M = dom.jtj((i + 0.5) * px, (j + 0.5) * py, m);
      // eigenvalues of J' are √ of those of JᵀJ
      const double tr = M.trace(), det = M.determinant();
      const double disc = std::sqrt(std::max(0.0, 0.25 * tr * tr - det));
      acc += 0.5 * (std::sqrt(std::max(0.0, 0.5 * tr + disc)) +
                    std::sqrt(std::max(0.0, 0.5 * tr - disc)));
    }
    rows[j] = acc;
  });
  double s = 0;
  for (double r : rows) s += r;
  return s / (double(w) * h);
}

Eigen::Matrix2d anisotropic_jtj_at(const PlanarDomain& dom, const BilateralMetric& m,
                                   const AnisotropyField& field, double x, double y) {
  double M[3], J[3];
  field.metric(x, y, M);
  const int nv = m.spatial_only() ? 0 : dom.feature_dim();
  std::vector<double> G(std::size_t(2) * nv);
  if (nv > 0) dom.gradient(x, y, G.data());
  anisotropic_jtj(m, M, G.data(), nv, J);
  Eigen::Matrix2d out;
  out << J[0], J[1], J[1], J[2];
  return out;
}

AnisotropicMeasures anisotropic_measures(const PlanarDomain& dom, const BilateralMetric& m,
                                         const AnisotropyField& field) {
  field.check_fits(dom);
  const int w = dom.has_raster() ? dom.raster_width() : 256;
  const int h = dom.has_raster() ? dom.raster_height() : 256;
  const double px = dom.width() / w, py = dom.height() / h;
  std::vector<double> eig(h, 0.0), area(h, 0.0);
  tbb::parallel_for(0, h, [&](int j) {
    double e = 0, a = 0;
    for (int i = 0; i < w; ++i) {
      const Eigen::Matrix2d M = anisotropic_jtj_at(dom, m, field, (i + 0.5) * px, (j + 0.5) * py);
      const double tr = M.trace(), det = M.determinant();
      const double disc = std::sqrt(std::max(0.0, 0.25 * tr * tr - det));
      e += 0.5 *
           (std::sqrt(std::max(0.0, 0.5 * tr + disc)) + std::sqrt(std::max(0.0, 0.5 * tr - disc)));
      a += std::sqrt(std::max(0.0, det));
    }
    eig[j] = e, area[j] = a;
  });
  double se = 0, sa = 0;
  for (int j = 0; j < h; ++j) se += eig[j], sa += area[j];  // fixed order
  const double cells = double(w) * h;
  return {se / cells, sa / cells * dom.area()};
}

DdaResult dda(const std::vector<SampleSet>& sets, const PlanarDomain& dom, const DdaOptions& o) {
  validate(o);
  if (sets.empty()) throw InputError("dda: no point sets");
  const auto [E, lifted] = variant_measures(dom, o);
  detail::DdaHistogram hist(o);
  for (const SampleSet& s : sets) {
    const Prepared p = prepare(s, dom, o, E, lifted);
    const DifferenceGrid grid(p, dom, o);
    hist.add_set(p.n, p.spacing,
                 [&](std::size_t i0, std::size_t i1, auto&& fn) { grid.visit(i0, i1, fn); });
  }
  return hist.finish(E);
}

Differences gather_differences(const SampleSet& s, const PlanarDomain& dom, const DdaOptions& o) {
  validate(o);
  const auto [E, lifted] = variant_measures(dom, o);
  const Prepared p = prepare(s, dom, o, E, lifted);
  const DifferenceGrid grid(p, dom, o);
  // Chunks of points in parallel, concatenated in chunk order: the same list on any thread count.
  constexpr std::size_t kChunk = 1024;
  std::vector<Differences> parts((p.n + kChunk - 1) / kChunk);
  tbb::parallel_for(std::size_t(0), parts.size(), [&](std::size_t ck) {
    Differences& st = parts[ck];
    grid.visit(ck * kChunk, std::min(p.n, (ck + 1) * kChunk), [&](double x, double y, double w) {
      st.chi.push_back(x), st.chi.push_back(y), st.weight.push_back(w);
    });
  });
  Differences out;
  out.spacing = p.spacing;
  for (const Differences& st : parts) {
    out.chi.insert(out.chi.end(), st.chi.begin(), st.chi.end());
    out.weight.insert(out.weight.end(), st.weight.begin(), st.weight.end());
  }
  return out;
}

CentredGrid cosine_kernel_spectrum(const Differences& d, std::size_t n, int F, double extent) {
  if (F < 4 || F % 2) throw InputError(fmt::format("frequencies F = {} must be even and ≥ 4", F));
  if (n == 0) throw InputError("cosine kernel spectrum: no points");
  CentredGrid g{F, std::vector<double>(std::size_t(F) * F, 0.0)};
  const std::size_t m = d.weight.size();
  tbb::parallel_for(0, F, [&](int ky) {
    for (int kx = 0; kx < F; ++kx) {
      const double fx = kx - F / 2, fy = ky - F / 2;
      double acc = 0;
      for (std::size_t k = 0; k < m; ++k)
        acc +=
            std::cos(2.0 * std::numbers::pi * (fx * d.chi[2 * k] + fy * d.chi[2 * k + 1]) / extent);
      g.at(kx, ky) = 1.0 + acc / double(n);
    }
  });
  g.at(F / 2, F / 2) = 0;
  return g;
}

RadialProfile radial_profile(const DdaResult& r) {
  return radial_profile(
      r.histogram, RadialOptions{.cell_size = r.bin, .bin_width = r.bin, .skip_origin = false});
}

std::string to_string(DdaVariant v) {
  switch (v) {
    case DdaVariant::Uniform:
      return "uniform";
    case DdaVariant::Adaptive:
      return "adaptive";
    case DdaVariant::Bilateral:
      return "bilateral";
    case DdaVariant::Anisotropic:
      return "anisotropic";
  }
  return "uniform";
}

DdaVariant parse_dda_variant(const std::string& s) {
  if (s == "uniform") return DdaVariant::Uniform;
  if (s == "adaptive") return DdaVariant::Adaptive;
  if (s == "bilateral") return DdaVariant::Bilateral;
  if (s == "anisotropic") return DdaVariant::Anisotropic;
  throw InputError(
      fmt::format("unknown DDA variant '{}' (use uniform, adaptive, bilateral or anisotropic)", s));
}

}  // namespace bbn
