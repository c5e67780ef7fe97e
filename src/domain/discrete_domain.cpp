#include "bbn/domain/discrete_domain.hpp"

#include <fmt/format.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <nanoflann.hpp>

#include "bbn/core/error.hpp"
#include "bbn/core/row_major_cloud.hpp"
#include "bbn/domain/surface_projection.hpp"

namespace bbn {

// The surface's dense positions (its own copy: a DiscreteDomain is copyable and the tree must not
// point into a vector that a copy's destruction frees) and the k-d tree over them.
class SurfaceIndex {
 public:
  explicit SurfaceIndex(const std::vector<double>& positions)
      : positions_(positions),
        cloud_{positions_.data(), positions_.size() / 3, 3},
        tree_(3, cloud_, nanoflann::KDTreeSingleIndexAdaptorParams(12)) {
    tree_.buildIndex();
  }
  std::size_t nearest(const double* p) const {
    std::size_t idx = 0;
    double d2 = 0;
    tree_.knnSearch(p, 1, &idx, &d2);
    return idx;
  }
  /// The k dense points nearest to p (fewer if there are fewer), nearest first; returns the count.
  std::size_t knn(const double* p, std::size_t k, std::size_t* idx, double* d2) const {
    return tree_.knnSearch(p, k, idx, d2);
  }

 private:
  using Tree =
      nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, RowMajorCloud>,
                                          RowMajorCloud, 3, std::size_t>;
  std::vector<double> positions_;
  RowMajorCloud cloud_;
  Tree tree_;
};

void tangent_frame(const double* n, double* t1, double* t2) {
  // Duff et al. 2017, Listing 3: branchless, exact for n = ±z, no normalisation needed.
  const double sign = std::copysign(1.0, n[2]);
  const double a = -1.0 / (sign + n[2]);
  const double b = n[0] * n[1] * a;
  t1[0] = 1.0 + sign * n[0] * n[0] * a, t1[1] = sign * b, t1[2] = -sign * n[0];
  t2[0] = b, t2[1] = sign + n[1] * n[1] * a, t2[2] = -n[1];
}

DiscreteDomain DiscreteDomain::from_planar(const PlanarDomain& domain,
                                           const DiscreteDomainOptions& o) {
  o.metric.validate();
  if (!domain.has_raster())
    throw InputError(
        "a discrete domain needs a planar domain with a pixel grid (an image or a feature field); "
        "for the plain square or torus use DiscreteDomain::grid(width, height, toroidal)");
  if (o.max_subdivision < 1 || o.max_subdivision > 64 || !(o.subpixel_spacing > 0))
    throw InputError(
        fmt::format("max_subdivision must be in [1, 64] and subpixel_spacing > 0, got {} and {}",
                    o.max_subdivision, o.subpixel_spacing));
  DiscreteDomain d;
  d.metric_ = o.metric;
  d.planar_ = std::make_shared<const PlanarDomain>(domain);
  d.toroidal_ = domain.toroidal();
  d.width_ = domain.width();
  d.height_ = domain.height();
  d.grid_w_ = domain.raster_width();
  d.grid_h_ = domain.raster_height();
  d.feature_dim_ = domain.feature_dim();
  const int W = d.grid_w_, H = d.grid_h_, nv = d.feature_dim_;
  const std::size_t pixels = std::size_t(W) * H;
  const double h = domain.pixel_size();
  const double ip2 = o.metric.inv_sigma_p() * o.metric.inv_sigma_p();
  const double iv2 = o.metric.inv_sigma_v() * o.metric.inv_sigma_v();
  if (o.anisotropy) {
    o.anisotropy->check_fits(domain);
    d.anisotropy_ = std::make_shared<const AnisotropyField>(*o.anisotropy);
  }
  const AnisotropyField* field = d.anisotropy_.get();
  // Eq. 4 at p: JᵀJ = I/σp² + ∇vᵀ∇v/σv² (with J̇: M(p)/σp² + ∇vᵀ∇v/σv²), written as (xx, xy,
  // yy); G receives ∇v, M (when anisotropic) M(p).
  auto jtj_at = [&](double x, double y, double* G, double* J, double* M) {
    domain.gradient(x, y, G);
    if (!field) return o.metric.jtj(G, nv, J);
    field->metric(x, y, M);
    anisotropic_jtj(o.metric, M, G, nv, J);
  };
  // Subdivision per pixel: the lifted extent of the pixel along each axis (largest over its centre
  // and corners, in pixels of flat spacing σp), over the wanted spacing.
  std::vector<int> sx(pixels, 1), sy(pixels, 1);
  if (o.max_subdivision > 1 && iv2 > 0) {
    tbb::parallel_for(0, H, [&](int j) {
      std::vector<double> G(2 * std::size_t(nv)), v0(nv), v1(nv);
      double J[3], M[3];
      for (int i = 0; i < W; ++i) {
        double ex = 0, ey = 0;
        for (int c = 0; c < 5; ++c) {
          const double x = (i + (c == 0 ? 0.5 : double(c & 1))) * h;
          const double y = (j + (c == 0 ? 0.5 : double((c - 1) >> 1))) * h;
          jtj_at(std::clamp(x, 0.0, d.width_), std::clamp(y, 0.0, d.height_), G.data(), J, M);
          ex = std::max(ex, std::sqrt(J[0] / ip2)), ey = std::max(ey, std::sqrt(J[2] / ip2));
        }
        // The features between pixel centres are bilinear: their slope towards each neighbour.
        const double cx = (i + 0.5) * h, cy = (j + 0.5) * h;
        domain.feature(cx, cy, v0.data());
        for (int dir = 0; dir < 4; ++dir) {
          const double x = std::clamp(cx + (dir == 0   ? -h
                                            : dir == 1 ? h
                                                       : 0),
                                      0.5 * h, d.width_ - 0.5 * h);
          const double y = std::clamp(cy + (dir == 2   ? -h
                                            : dir == 3 ? h
                                                       : 0),
                                      0.5 * h, d.height_ - 0.5 * h);
          domain.feature(x, y, v1.data());
          double dv2 = 0;
          for (int c = 0; c < nv; ++c) dv2 += (v1[c] - v0[c]) * (v1[c] - v0[c]);
          const double e = std::sqrt(1 + dv2 * iv2 / (ip2 * h * h));
          (dir < 2 ? ex : ey) = std::max(dir < 2 ? ex : ey, e);
        }
        const std::size_t p = std::size_t(j) * W + i;
        auto count = [&](double e) {
          return int(
              std::clamp(std::ceil(e / o.subpixel_spacing - 1e-9), 1.0, double(o.max_subdivision)));
        };
        sx[p] = count(ex), sy[p] = count(ey);
      }
    });
  }
  std::size_t n = 0;
  bool split = false;
  std::vector<std::size_t> first(pixels + 1, 0);
  for (std::size_t p = 0; p < pixels; ++p) {
    first[p] = n, n += std::size_t(sx[p]) * sy[p];
    split = split || sx[p] * sy[p] > 1;
  }
  first[pixels] = n;
  d.position_.resize(2 * n);
  d.extent_.resize(2 * n);
  d.feature_.resize(n * nv);
  d.gradient_.resize(n * 2 * nv);
  d.weight_.resize(n);
  d.jtj_.resize(3 * n);
  if (field) d.metric_M_.resize(3 * n);
  if (split) {
    d.first_ = first;
    d.pixel_.resize(n);
  }
  tbb::parallel_for(0, H, [&](int j) {
    for (int i = 0; i < W; ++i) {
      const std::size_t p = std::size_t(j) * W + i;
      const int nx = sx[p], ny = sy[p];
      const double ex = h / nx, ey = h / ny;
      for (int b = 0; b < ny; ++b)
        for (int a = 0; a < nx; ++a) {
          const std::size_t k = first[p] + std::size_t(b) * nx + a;
          const double x = i * h + (a + 0.5) * ex, y = j * h + (b + 0.5) * ey;
          d.position_[2 * k] = x, d.position_[2 * k + 1] = y;
          d.extent_[2 * k] = ex, d.extent_[2 * k + 1] = ey;
          d.weight_[k] = ex * ey;
          domain.feature(x, y, &d.feature_[k * nv]);
          jtj_at(x, y, &d.gradient_[k * 2 * nv], &d.jtj_[3 * k],
                 field ? &d.metric_M_[3 * k] : nullptr);
          if (split) d.pixel_[k] = std::uint32_t(p);
        }
    }
  });
  d.build_adjacency(sx, sy);
  d.finish(o.importance, o.max_radius_ratio);
  return d;
}

DiscreteDomain DiscreteDomain::grid(int width, int height, bool toroidal,
                                    const DiscreteDomainOptions& o) {
  o.metric.validate();
  if (width < 2 || height < 2)
    throw InputError(
        fmt::format("a grid domain needs at least 2×2 points, got {}×{}", width, height));
  DiscreteDomain d;
  d.metric_ = o.metric;
  d.toroidal_ = toroidal;
  const double h = 1.0 / std::sqrt(double(width) * height);
  d.width_ = width * h;
  d.height_ = height * h;
  d.grid_w_ = width;
  d.grid_h_ = height;
  const std::size_t n = std::size_t(width) * height;
  d.position_.resize(2 * n);
  d.extent_.assign(2 * n, h);
  d.weight_.assign(n, h * h);
  d.jtj_.resize(3 * n);
  if (o.anisotropy) {
    const AnisotropyField& f = *o.anisotropy;
    auto close = [](double a, double b) { return std::abs(a - b) <= 1e-9 * std::max(a, b); };
    if (f.empty() || !close(f.width(), d.width_) || !close(f.height(), d.height_) ||
        f.toroidal() != toroidal)
      throw InputError(fmt::format(
          "anisotropy field: a {}×{} {}grid domain needs a field over {} × {} that is {}toroidal, "
          "got {} × {} ({}toroidal)",
          width, height, toroidal ? "toroidal " : "", d.width_, d.height_, toroidal ? "" : "not ",
          f.width(), f.height(), f.toroidal() ? "" : "not "));
    d.anisotropy_ = std::make_shared<const AnisotropyField>(f);
    d.metric_M_.resize(3 * n);
  }
  const double ip2 = o.metric.inv_sigma_p() * o.metric.inv_sigma_p();
  for (int j = 0; j < height; ++j)
    for (int i = 0; i < width; ++i) {
      const std::size_t k = std::size_t(j) * width + i;
      d.position_[2 * k] = (i + 0.5) * h;
      d.position_[2 * k + 1] = (j + 0.5) * h;
      if (d.anisotropy_) {
        double* M = &d.metric_M_[3 * k];
        d.anisotropy_->metric(d.position_[2 * k], d.position_[2 * k + 1], M);
        anisotropic_jtj(o.metric, M, nullptr, 0, &d.jtj_[3 * k]);
      } else {
        d.jtj_[3 * k] = ip2, d.jtj_[3 * k + 1] = 0, d.jtj_[3 * k + 2] = ip2;
      }
    }
  d.build_adjacency(std::vector<int>(n, 1), std::vector<int>(n, 1));
  d.finish(o.importance, o.max_radius_ratio);
  return d;
}

DiscreteDomain DiscreteDomain::from_surface(const SurfacePoints& pts,
                                            const DiscreteDomainOptions& o) {
  o.metric.validate();
  const std::size_t n = pts.size();
  if (n < 2)
    throw InputError(fmt::format("a surface domain needs at least 2 dense points, got {}", n));
  if (n >= std::size_t(std::numeric_limits<std::uint32_t>::max()))
    throw InputError(fmt::format("{} dense points exceed the 32-bit index range", n));
  if (pts.positions.size() != 3 * n || pts.normals.size() != 3 * n ||
      (!pts.normal_gradients.empty() && pts.normal_gradients.size() != 6 * n))
    throw InputError(fmt::format(
        "surface points: {} areas need {} position and normal values and {} normal-gradient "
        "values (or none), got {}, {} and {}",
        n, 3 * n, 6 * n, pts.positions.size(), pts.normals.size(), pts.normal_gradients.size()));
  if (o.importance)
    throw InputError(
        "adaptive sampling (an importance field) is not available on surfaces yet: leave "
        "DiscreteDomainOptions::importance null");
  if (o.max_subdivision != 1)
    throw InputError(fmt::format(
        "max_subdivision {} has no meaning on a surface (its dense points are given): use 1",
        o.max_subdivision));
  if (o.anisotropy)
    throw InputError(
        "anisotropic relaxation (an anisotropy field) is for planar domains only: leave "
        "DiscreteDomainOptions::anisotropy null on a surface");
  for (std::size_t i = 0; i < n; ++i) {
    const double* p = &pts.positions[3 * i];
    const double* v = &pts.normals[3 * i];
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]))
      throw InputError(fmt::format("surface point {} has a non-finite position", i));
    const double len = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    if (!(std::abs(len - 1) <= 1e-6))
      throw InputError(fmt::format(
          "surface point {}: normal ({}, {}, {}) has length {}, not 1: normalise the normals", i,
          v[0], v[1], v[2], len));
    if (!(pts.areas[i] > 0) || !std::isfinite(pts.areas[i]))
      throw InputError(
          fmt::format("surface point {}: area {} must be positive and finite", i, pts.areas[i]));
    if (!pts.normal_gradients.empty())
      for (int c = 0; c < 6; ++c)
        if (!std::isfinite(pts.normal_gradients[6 * i + c]))
          throw InputError(fmt::format("surface point {} has a non-finite normal gradient", i));
  }
  DiscreteDomain d;
  d.metric_ = o.metric;
  d.position_dim_ = 3;
  d.feature_dim_ = 3;
  d.width_ = d.height_ = 0;
  d.position_ = pts.positions;
  d.feature_ = pts.normals;
  d.weight_ = pts.areas;
  d.gradient_ = pts.normal_gradients;
  if (d.gradient_.empty()) d.gradient_.assign(6 * n, 0.0);
  d.frame_.resize(9 * n);
  d.jtj_.resize(3 * n);
  double pad = 0;
  for (int k = 0; k < 3; ++k) d.box_[k] = d.box_[3 + k] = d.position_[k];
  for (std::size_t i = 0; i < n; ++i) {
    double* F = &d.frame_[9 * i];
    const double* v = &d.feature_[3 * i];
    tangent_frame(v, F, F + 3);
    F[6] = v[0], F[7] = v[1], F[8] = v[2];
    // Eq. 4 in the tangent basis: I/σp² + GᵀG/σv², G = ∂n/∂(t1, t2).
    o.metric.jtj(&d.gradient_[6 * i], 3, &d.jtj_[3 * i]);
    for (int k = 0; k < 3; ++k) {
      d.box_[k] = std::min(d.box_[k], d.position_[3 * i + k]);
      d.box_[3 + k] = std::max(d.box_[3 + k], d.position_[3 * i + k]);
    }
    pad = std::max(pad, std::sqrt(d.weight_[i]));
  }
  for (int k = 0; k < 3; ++k) d.box_[k] -= pad, d.box_[3 + k] += pad;
  d.index_ = std::make_shared<const SurfaceIndex>(d.position_);
  d.projection_ = o.projection;
  d.build_surface_adjacency();
  d.finish(nullptr, o.max_radius_ratio);
  return d;
}

// Each point's kSurfaceNeighbours nearest dense points (Euclidean in R³, ties as the k-d tree
// returns them, which is deterministic), symmetrised: j is a neighbour of i when either is among
// the other's nearest. Lists sorted by index, no duplicates, no self.
void DiscreteDomain::build_surface_adjacency() {
  constexpr std::size_t K = kSurfaceNeighbours;
  const std::size_t n = size();
  std::vector<std::uint32_t> near(n * K, std::uint32_t(-1));
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1024), [&](const auto& r) {
    std::size_t idx[K + 1];
    double d2[K + 1];
    for (std::size_t i = r.begin(); i != r.end(); ++i) {
      const std::size_t found = index_->knn(&position_[3 * i], K + 1, idx, d2);
      std::size_t t = 0;
      for (std::size_t a = 0; a < found && t < K; ++a)
        if (idx[a] != i) near[i * K + t++] = std::uint32_t(idx[a]);
    }
  });
  adjacency_start_.assign(n + 1, 0);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t t = 0; t < K; ++t)
      if (const std::uint32_t j = near[i * K + t]; j != std::uint32_t(-1))
        ++adjacency_start_[i + 1], ++adjacency_start_[j + 1];
  for (std::size_t i = 0; i < n; ++i) adjacency_start_[i + 1] += adjacency_start_[i];
  adjacency_.resize(adjacency_start_[n]);
  std::vector<std::size_t> fill(adjacency_start_.begin(), adjacency_start_.end() - 1);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t t = 0; t < K; ++t)
      if (const std::uint32_t j = near[i * K + t]; j != std::uint32_t(-1))
        adjacency_[fill[i]++] = j, adjacency_[fill[j]++] = std::uint32_t(i);
  // Sort and deduplicate each list in place, then close the gaps.
  std::vector<std::size_t> kept(n + 1, 0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1024), [&](const auto& r) {
    for (std::size_t i = r.begin(); i != r.end(); ++i) {
      const auto first = adjacency_.begin() + std::ptrdiff_t(adjacency_start_[i]);
      const auto last = adjacency_.begin() + std::ptrdiff_t(adjacency_start_[i + 1]);
      std::sort(first, last);
      kept[i + 1] = std::size_t(std::unique(first, last) - first);
    }
  });
  std::size_t out = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t from = adjacency_start_[i];
    for (std::size_t t = 0; t < kept[i + 1]; ++t) adjacency_[out + t] = adjacency_[from + t];
    adjacency_start_[i] = out;
    out += kept[i + 1];
  }
  adjacency_start_[n] = out;
  adjacency_.resize(out);
  adjacency_.shrink_to_fit();
}

// The rectangles of the dense points tile the domain; two points are neighbours when their
// rectangles share a stretch of edge: inside a pixel the sub-grid's 4-neighbours, across a pixel
// border the sub-points of the two facing columns (rows) whose intervals overlap.
void DiscreteDomain::build_adjacency(const std::vector<int>& sx, const std::vector<int>& sy) {
  const int W = grid_w_, H = grid_h_;
  const std::size_t n = size();
  auto first = [&](std::size_t p) { return first_point(p); };
  // Visits the neighbours of every point of pixel (i, j): f(k, neighbour).
  auto visit = [&](int i, int j, auto&& f) {
    const std::size_t p = std::size_t(j) * W + i;
    const int nx = sx[p], ny = sy[p];
    auto other = [&](int di, int dj) -> std::ptrdiff_t {
      int x = i + di, y = j + dj;
      if (toroidal_) x = (x + W) % W, y = (y + H) % H;
      if (x < 0 || y < 0 || x >= W || y >= H) return -1;
      return std::ptrdiff_t(y) * W + x;
    };
    const std::ptrdiff_t L = other(-1, 0), R = other(1, 0), U = other(0, -1), D = other(0, 1);
    for (int b = 0; b < ny; ++b)
      for (int a = 0; a < nx; ++a) {
        const std::size_t k = first(p) + std::size_t(b) * nx + a;
        // Facing column / row of pixel q: the sub-points whose intervals overlap [t, t+1)/m.
        auto across = [&](std::ptrdiff_t q, bool vertical_edge, bool far_side, int t, int m) {
          if (q < 0) return;
          const int qx = sx[std::size_t(q)], qy = sy[std::size_t(q)];
          const int mq = vertical_edge ? qy : qx;
          const int lo = t * mq / m, hi = ((t + 1) * mq - 1) / m;
          for (int u = lo; u <= hi; ++u) {
            const int ca = vertical_edge ? (far_side ? qx - 1 : 0) : u;
            const int cb = vertical_edge ? u : (far_side ? qy - 1 : 0);
            const std::size_t kq = first(std::size_t(q)) + std::size_t(cb) * qx + ca;
            if (kq != k) f(k, kq);
          }
        };
        if (a > 0)
          f(k, k - 1);
        else
          across(L, true, true, b, ny);
        if (a + 1 < nx)
          f(k, k + 1);
        else
          across(R, true, false, b, ny);
        if (b > 0)
          f(k, k - nx);
        else
          across(U, false, true, a, nx);
        if (b + 1 < ny)
          f(k, k + nx);
        else
          across(D, false, false, a, nx);
      }
  };
  adjacency_start_.assign(n + 1, 0);
  tbb::parallel_for(0, H, [&](int j) {
    for (int i = 0; i < W; ++i)
      visit(i, j, [&](std::size_t k, std::size_t) { ++adjacency_start_[k + 1]; });
  });
  for (std::size_t k = 0; k < n; ++k) adjacency_start_[k + 1] += adjacency_start_[k];
  adjacency_.resize(adjacency_start_[n]);
  tbb::parallel_for(0, H, [&](int j) {
    for (int i = 0; i < W; ++i) {
      std::size_t fill = std::size_t(-1), last = std::size_t(-1);
      visit(i, j, [&](std::size_t k, std::size_t q) {
        if (k != last) last = k, fill = adjacency_start_[k];
        adjacency_[fill++] = std::uint32_t(q);
      });
    }
  });
}

void DiscreteDomain::finish(const Raster* importance, double max_radius_ratio) {
  const std::size_t n = size();
  if (importance) {
    if (!(max_radius_ratio >= 1))
      throw InputError(fmt::format("max_radius_ratio must be >= 1, got {}", max_radius_ratio));
    if (importance->channels != 1 || importance->width != grid_w_ || importance->height != grid_h_)
      throw InputError(fmt::format(
          "the importance field must be one channel on the domain's {}×{} grid, got {}×{}×{}",
          grid_w_, grid_h_, importance->width, importance->height, importance->channels));
    double imax = 0;
    for (float v : importance->data) {
      if (!std::isfinite(v) || v < 0)
        throw InputError("the importance field must be finite and non-negative");
      imax = std::max(imax, double(v));
    }
    if (!(imax > 0)) throw InputError("the importance field is zero everywhere: nothing to sample");
    // r(x) = r_min/√(I/I_max), capped at ratio·r_min: 1/r² ∝ max(I/I_max, 1/ratio²).
    const double floor_density = 1.0 / (max_radius_ratio * max_radius_ratio);
    density_.resize(n);
    for (std::size_t k = 0; k < n; ++k)
      density_[k] = std::max(double(importance->data[pixel(k)]) / imax, floor_density);
    adaptive_ = true;
  }
  mass_.resize(n);
  energy_weight_.resize(n);
  total_mass_ = lifted_area_ = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const double* J = &jtj_[3 * k];
    const double a = weight_[k] * std::sqrt(std::max(0.0, J[0] * J[2] - J[1] * J[1]));  // w·√det
    const double rho = density(k);
    lifted_area_ += a;
    mass_[k] = a * rho;
    energy_weight_[k] = a * rho * rho;
    total_mass_ += mass_[k];
  }
}

double DiscreteDomain::surface_distance2(std::size_t i, const double* site_p,
                                         const double* site_v) const {
  const double* x = &position_[3 * i];
  const double dx = x[0] - site_p[0], dy = x[1] - site_p[1], dz = x[2] - site_p[2];
  const double ip = metric_.inv_sigma_p(), iv = metric_.inv_sigma_v();
  double d2 = (dx * dx + dy * dy + dz * dz) * ip * ip;  // Euclidean in R³ (Eq. 1)
  if (iv > 0) {
    const double* v = feature(i);
    double sv = 0;
    for (int c = 0; c < 3; ++c) sv += (v[c] - site_v[c]) * (v[c] - site_v[c]);
    d2 += sv * iv * iv;
  }
  return d2;
}

std::size_t DiscreteDomain::nearest(const double* p) const {
  if (!index_)
    throw InputError(
        "DiscreteDomain::nearest is for surface domains (from_surface); a planar domain's "
        "nearest dense point is its pixel");
  return index_->nearest(p);
}

void DiscreteDomain::project(double* p) const {
  if (position_dim_ == 3 && projection_) {
    double n[3];
    projection_->project(p, n);
    return;
  }
  if (position_dim_ == 3) {
    const std::size_t k = index_->nearest(p);
    const double* x = &position_[3 * k];
    const double* nk = &frame_[9 * k + 6];
    const double h = (p[0] - x[0]) * nk[0] + (p[1] - x[1]) * nk[1] + (p[2] - x[2]) * nk[2];
    for (int c = 0; c < 3; ++c) p[c] -= h * nk[c];
    return;
  }
  if (toroidal_) {
    p[0] -= width_ * std::floor(p[0] / width_);
    p[1] -= height_ * std::floor(p[1] / height_);
    if (p[0] >= width_) p[0] = 0;  // floor rounding at the seam
    if (p[1] >= height_) p[1] = 0;
  } else {
    p[0] = std::clamp(p[0], 0.0, width_);
    p[1] = std::clamp(p[1], 0.0, height_);
  }
}

void DiscreteDomain::project_with_feature(double* p, double* v) const {
  if (position_dim_ == 3 && projection_) {
    projection_->project(p, v);  // one closest-point query: the point and the normal there
    return;
  }
  project(p);
  if (feature_dim_ > 0) feature_at(p, v);
}

void DiscreteDomain::feature_at(const double* p, double* v) const {
  if (position_dim_ == 3 && projection_) {
    double q[3] = {p[0], p[1], p[2]};
    projection_->project(q, v);
    return;
  }
  if (position_dim_ == 3) {
    const double* nk = feature(index_->nearest(p));
    v[0] = nk[0], v[1] = nk[1], v[2] = nk[2];
    return;
  }
  if (planar_ && feature_dim_ > 0) planar_->feature(p[0], p[1], v);
}

}  // namespace bbn
