#pragma once
// A discrete sampling domain: a dense set of points (the pixels of an image, or the dense points of
// a surface or a point cloud in R³), each with a position, a feature, an area weight and the local
// metric JᵀJ of Eq. 4. Relaxation (Section 4.2) integrates over these points: the Voronoi step
// assigns each to its nearest site (Eq. 6), the centroid step sums JᵀJ over them (Eq. 8).
//
// Surfaces (Section 6.2). A dense point of a surface has a 3-D position, a tangent frame (t1, t2,
// n) and the unit normal n as its feature (3 channels). JᵀJ is written in the tangent basis
// (t1, t2): with G = ∂n/∂(t1, t2) (3×2), JᵀJ = I/σp² + GᵀG/σv² (Eq. 4 with the local tangent
// coordinates as the parameters: the spatial part stays I/σp² because t1, t2 are orthonormal), so
// everything that reads JᵀJ as a 2×2 metric (masses, Eq. 8's centroid) reads it in that basis.
//
// Measure. The integrals of Eqs. 5, 7 and 8 run over the lifted manifold M (uniform on M is the
// target), so a dense point x stands for the lifted area μ(x) = w(x)·√det(JᵀJ(x)), w being its
// spatial area. Adaptive sampling (Section 4.2, "Non-uniformity") scales d and J by 1/r(x), with
// r(x) evaluated at the dense point: the Voronoi assignment is unchanged, the lifted area becomes
// μ(x)/r², the squared distances d²/r², and JᵀJ becomes JᵀJ/r². Here 1/r² = density(x) ∈ (0, 1]
// relative to the smallest radius, exactly as bilateral dart throwing derives r(s) from importance.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "bbn/core/metric.hpp"
#include "bbn/core/raster.hpp"
#include "bbn/domain/anisotropy_field.hpp"
#include "bbn/domain/planar_domain.hpp"

namespace bbn {

class SurfaceIndex;       // the k-d tree over a surface's dense points (discrete_domain.cpp)
class SurfaceProjection;  // the closest point of a surface (domain/surface_projection.hpp)

/// Dense points of a surface for DiscreteDomain::from_surface: positions, unit normals (the
/// feature v), the spatial area each point stands for, and the normal's derivative along the
/// point's tangent frame tangent_frame(n) — e.g. from surface_geometry's smoothed normal field.
struct SurfacePoints {
  std::vector<double> positions;  ///< size() × 3, row-major
  std::vector<double> normals;    ///< size() × 3 unit normals
  std::vector<double> areas;      ///< size() spatial areas w(x) > 0
  /// size() × (3×2) row-major: entry [c][a] = ∂n_c/∂t_a, t_a from tangent_frame(n). Empty: zero
  /// (a flat surface, or a normal field taken as piecewise constant).
  std::vector<double> normal_gradients;
  std::size_t size() const { return areas.size(); }
};

/// The tangent frame every surface dense point gets from its unit normal n: t1, t2 orthonormal and
/// t1 × t2 = n, continuous except where n crosses n_z = 0 from above to below (Duff et al. 2017,
/// "Building an orthonormal basis, revisited"); n = (0, 0, 1) gives t1 = x, t2 = y, so a plane
/// z = 0 has the planar domain's coordinates. Writes 3 values to each of t1 and t2.
void tangent_frame(const double* n, double* t1, double* t2);

struct DiscreteDomainOptions {
  BilateralMetric metric{};
  /// Adaptive r(s): importance ≥ 0 on the domain's pixel grid (nullptr = uniform). As in dart
  /// throwing, r(x) = r_min / √(importance(x)/max), capped at max_radius_ratio · r_min. Planar
  /// domains only (from_surface refuses it).
  const Raster* importance = nullptr;
  double max_radius_ratio = 8;
  /// Supersampling of steep pixels (from_planar only). A pixel whose lifted extent along x,
  /// h·√(JᵀJ)ₓₓ (the largest over its centre and corners), exceeds `subpixel_spacing` pixels is
  /// split into ⌈h·√(JᵀJ)ₓₓ / (subpixel_spacing·h)⌉ columns of sub-points (at most
  /// `max_subdivision`), likewise along y; each sub-point is a rectangle of the pixel with its
  /// own position, feature, JᵀJ and area. A one-pixel edge is a wall many sample spacings tall in
  /// the lifted space: one dense point per pixel leaves gaps of several spacings between the
  /// points on it, so that Voronoi and CCVT cells there are a handful of far-apart points and
  /// their centroids collapse onto the same rows. 1 = one dense point per pixel (from_surface
  /// takes only 1: its dense points are given).
  int max_subdivision = 1;
  double subpixel_spacing = 1.0;
  /// from_surface only: the exact closest-point projection onto the surface the dense points were
  /// taken from (make_surface_projection). project() and feature_at() then use it; without it
  /// they project onto the nearest dense point's tangent plane and read that point's normal.
  std::shared_ptr<const SurfaceProjection> projection{};
  /// Anisotropic relaxation (domain/anisotropy_field.hpp, planar domains only): J̇(x) multiplies
  /// the distance and the Jacobian, so d²(x, s) = Δpᵀ (M(x) + M(s))/2 Δp/σp² + |Δv|²/σv² and JᵀJ
  /// becomes M/σp² + GᵀG/σv² (masses and Eq. 8's centroid). nullptr = isotropic. Must fit the
  /// planar domain (AnisotropyField::check_fits; for grid(): its extent width × height of unit
  /// area and its periodicity); InputError otherwise and on a surface. The domain keeps a copy.
  const AnisotropyField* anisotropy = nullptr;
};

class DiscreteDomain {
 public:
  /// The k of a surface's k-nearest-neighbour graph (neighbours()).
  static constexpr std::size_t kSurfaceNeighbours = 8;

  /// One dense point per pixel of a planar domain with a feature raster (an image, an analytic
  /// field). Features and JᵀJ come from the domain's local quadratic fit (Appendix B).
  static DiscreteDomain from_planar(const PlanarDomain& domain,
                                    const DiscreteDomainOptions& o = {});
  /// A featureless width × height grid over the unit-area rectangle (plain or toroidal): the
  /// uniform domain, e.g. 1024×1024 on the torus.
  static DiscreteDomain grid(int width, int height, bool toroidal,
                             const DiscreteDomainOptions& o = {});
  /// The dense points of a surface in R³ (position_dim() = 3, feature_dim() = 3: the normal).
  /// Throws InputError for mismatched array sizes, fewer than 2 points, a non-finite value, a
  /// normal that is not unit length (within 1e-6), a non-positive area, or options that only a
  /// planar domain has (importance, max_subdivision > 1). No pixel grid (grid_width() = 0), not
  /// toroidal; neighbours() is the symmetrised k-nearest-neighbour graph of the dense points
  /// (k = kSurfaceNeighbours).
  static DiscreteDomain from_surface(const SurfacePoints& points,
                                     const DiscreteDomainOptions& o = {});

  std::size_t size() const { return weight_.size(); }
  /// 2 for the planar domains, 3 for a surface.
  int position_dim() const { return position_dim_; }
  int feature_dim() const { return feature_dim_; }
  const BilateralMetric& metric() const { return metric_; }
  bool toroidal() const { return toroidal_; }
  double width() const { return width_; }
  double height() const { return height_; }
  bool adaptive() const { return adaptive_; }
  /// The pixel grid the dense points lie on. Pixels are numbered row-major (j·grid_width + i);
  /// the dense points of pixel p are first_point(p) … first_point(p + 1) − 1, row-major over its
  /// subdivision(p) sub-rectangles (one point per pixel, index = pixel, unless supersampled).
  int grid_width() const { return grid_w_; }
  int grid_height() const { return grid_h_; }
  std::size_t first_point(std::size_t pixel) const {
    return first_.empty() ? pixel : first_[pixel];
  }
  /// The pixel dense point i lies in.
  std::size_t pixel(std::size_t i) const { return pixel_.empty() ? i : pixel_[i]; }
  /// True if some pixel has more than one dense point.
  bool supersampled() const { return !first_.empty(); }
  /// The dense points sharing an edge of their rectangles with point i (wrapped on the torus).
  /// On a surface: the points j such that j is among the kSurfaceNeighbours dense points nearest
  /// to i (Euclidean in R³) or i among j's, sorted by index (deterministic).
  std::span<const std::uint32_t> neighbours(std::size_t i) const {
    return {adjacency_.data() + adjacency_start_[i], adjacency_start_[i + 1] - adjacency_start_[i]};
  }
  /// Side lengths (x, y) of the rectangle dense point i stands for (centred at its position);
  /// nullptr on a surface.
  const double* extent(std::size_t i) const { return extent_.empty() ? nullptr : &extent_[2 * i]; }
  /// ∂v/∂p at dense point i, feature_dim()×2 row-major (empty without features); on a surface
  /// ∂n/∂(t1, t2), 3×2.
  const double* gradient(std::size_t i) const { return gradient_.data() + i * 2 * feature_dim_; }

  /// position_dim() coordinates.
  const double* position(std::size_t i) const { return position_.data() + i * position_dim_; }
  /// The tangent frame of surface point i: t1, t2, n (3 values each, orthonormal, t1 × t2 = n);
  /// nullptr on a planar domain.
  const double* frame(std::size_t i) const { return frame_.empty() ? nullptr : &frame_[9 * i]; }
  const double* feature(std::size_t i) const { return feature_.data() + i * feature_dim_; }
  /// Spatial area w(x) of the dense point.
  double weight(std::size_t i) const { return weight_[i]; }
  /// JᵀJ(x) (Eq. 4) as its three distinct entries (xx, xy, yy), not scaled by 1/r²; on a surface
  /// in the tangent basis (t1, t2) of frame(i). With an anisotropy field: M(x)/σp² + GᵀG/σv²
  /// (anisotropic_jtj), so the masses, the lifted area and Eq. 8 all use J̇.
  const double* jtj(std::size_t i) const { return &jtj_[3 * i]; }
  /// True when the domain was built with an anisotropy field (DiscreteDomainOptions::anisotropy).
  bool anisotropic() const { return anisotropy_ != nullptr; }
  /// The domain's copy of the anisotropy field, or nullptr when isotropic.
  const AnisotropyField* anisotropy() const { return anisotropy_.get(); }
  /// M(x) = J̇ᵀJ̇ at dense point i (xx, xy, yy; dimensionless), or nullptr when isotropic.
  const double* anisotropy_metric(std::size_t i) const {
    return metric_M_.empty() ? nullptr : &metric_M_[3 * i];
  }
  /// M at any position p of the rectangle (a site's M(s)): 3 values written to M, the field's
  /// bilinear metric(); the identity (1, 0, 1) when isotropic.
  void site_metric(const double* p, double* M) const {
    if (anisotropy_) return anisotropy_->metric(p[0], p[1], M);
    M[0] = 1, M[1] = 0, M[2] = 1;
  }
  /// 1/r(x)² relative to the smallest radius (1 without adaptivity).
  double density(std::size_t i) const { return density_.empty() ? 1.0 : density_[i]; }
  /// μ(x): the dense point's lifted area, scaled by 1/r² — what a CCVT capacity counts.
  double mass(std::size_t i) const { return mass_[i]; }
  /// μ(x)/r(x)²: the weight of d² in the energy of Eq. 5 (and of JᵀJ in Eq. 8).
  double energy_weight(std::size_t i) const { return energy_weight_[i]; }
  std::span<const double> masses() const { return mass_; }
  double total_mass() const { return total_mass_; }
  /// A_M = Σ w·√det(JᵀJ) (without the 1/r² scaling).
  double lifted_area() const { return lifted_area_; }

  /// Wrapped difference a − b along x / y on the torus, plain otherwise.
  double delta_x(double a, double b) const {
    return periodic_delta(a, b, toroidal_ ? width_ : 0.0);
  }
  double delta_y(double a, double b) const {
    return periodic_delta(a, b, toroidal_ ? height_ : 0.0);
  }
  /// Projection of a moved position back onto the domain: wrapped on the torus, clamped to the
  /// rectangle otherwise. On a surface with DiscreteDomainOptions::projection: the exact closest
  /// point of the surface (make_surface_projection: the mesh's refined triangles). On a surface
  /// without it (a point cloud): onto the tangent plane of the nearest dense point,
  /// p ← p − ((p − x)·n) n — exact on flat regions and within O(h²·κ) of the surface elsewhere
  /// (h the dense spacing, κ the curvature).
  void project(double* p) const;
  /// Inside the rectangle; on a surface, inside the dense points' bounding box widened by the
  /// largest point's √area (a cheap necessary test, not a distance to the surface).
  bool contains(const double* p) const {
    if (position_dim_ == 3) {
      for (int k = 0; k < 3; ++k)
        if (!(p[k] >= box_[k] && p[k] <= box_[3 + k])) return false;
      return true;
    }
    return p[0] >= 0 && p[1] >= 0 && p[0] <= width_ && p[1] <= height_;
  }
  /// The feature at a (projected) position, re-read from the underlying field. Writes
  /// feature_dim() values. On a surface with DiscreteDomainOptions::projection: the smoothed
  /// normal field at p's closest point of the surface (interpolated as SurfaceDomain::point_on);
  /// without it: the normal of the nearest dense point.
  void feature_at(const double* p, double* v) const;
  /// project(p) and then feature_at(p, v) in one go (writes feature_dim() values to v; v may be
  /// nullptr when feature_dim() is 0). On a surface with DiscreteDomainOptions::projection it
  /// costs one closest-point query instead of two: v is the smoothed normal at p's closest point
  /// (the point p moves to), where feature_at would project the moved p a second time — the same
  /// point up to rounding, and the same normal up to the last bits. Everywhere else it is exactly
  /// project() followed by feature_at().
  void project_with_feature(double* p, double* v) const;
  /// The dense point nearest to p (Euclidean in R³; k-d tree). Surfaces only (InputError on a
  /// planar domain).
  std::size_t nearest(const double* p) const;

  /// d²(x, s) between dense point i and a site (Eq. 1, toroidal where the domain is); the 1/r²
  /// factor is in energy_weight(). With an anisotropy field the spatial part follows the pair rule,
  /// Δpᵀ (M(x) + M(s))/2 Δp / σp² (anisotropic_distance2), M(s) evaluated here at site_p: in loops
  /// over dense points pass it once instead (the four-argument form).
  double distance2(std::size_t i, const double* site_p, const double* site_v) const {
    double Ms[3] = {1, 0, 1};
    if (anisotropy_) site_metric(site_p, Ms);
    return distance2(i, site_p, site_v, Ms);
  }
  /// d²(x, s) as above with the site's M(s) given (3 values, site_metric(site_p)); site_M is
  /// ignored (and may be nullptr) when the domain is isotropic.
  double distance2(std::size_t i, const double* site_p, const double* site_v,
                   const double* site_M) const {
    if (position_dim_ == 3) return surface_distance2(i, site_p, site_v);
    const double dx = delta_x(position_[2 * i], site_p[0]);
    const double dy = delta_y(position_[2 * i + 1], site_p[1]);
    const double ip = metric_.inv_sigma_p(), iv = metric_.inv_sigma_v();
    const double s2 = metric_M_.empty() ? dx * dx + dy * dy
                                        : anisotropic_distance2(&metric_M_[3 * i], site_M, dx, dy);
    double d2 = s2 * ip * ip;
    if (iv > 0) {
      const double* v = feature(i);
      double sv = 0;
      for (int c = 0; c < feature_dim_; ++c) sv += (v[c] - site_v[c]) * (v[c] - site_v[c]);
      d2 += sv * iv * iv;
    }
    return d2;
  }

 private:
  double surface_distance2(std::size_t i, const double* site_p, const double* site_v) const;
  void finish(const Raster* importance, double max_radius_ratio);
  void build_adjacency(const std::vector<int>& sx, const std::vector<int>& sy);
  void build_surface_adjacency();

  BilateralMetric metric_{};
  std::shared_ptr<const PlanarDomain> planar_;  // feature re-read (null: featureless grid)
  bool toroidal_ = false, adaptive_ = false;
  double width_ = 1, height_ = 1;
  int grid_w_ = 0, grid_h_ = 0, feature_dim_ = 0, position_dim_ = 2;
  std::vector<double> position_, feature_, weight_, jtj_, density_, mass_, energy_weight_;
  std::vector<double> extent_, gradient_;
  std::vector<double> frame_;                  // surfaces: per point t1, t2, n
  double box_[6] = {0, 0, 0, 0, 0, 0};         // surfaces: padded bounding box (lo, hi)
  std::shared_ptr<const SurfaceIndex> index_;  // surfaces: k-d tree over the positions
  // Surfaces: the closest point of the surface (DiscreteDomainOptions::projection), or null.
  std::shared_ptr<const SurfaceProjection> projection_;
  std::vector<std::size_t> first_;  // per pixel (+1), empty when every pixel has one point
  std::vector<std::size_t> adjacency_start_;
  std::vector<std::uint32_t> adjacency_;
  std::vector<std::uint32_t> pixel_;  // per dense point, its pixel (empty: the identity)
  std::shared_ptr<const AnisotropyField> anisotropy_;  // J̇ (null: isotropic)
  std::vector<double> metric_M_;                       // per dense point M(x), 3 values (or empty)
  double total_mass_ = 0, lifted_area_ = 0;
};

}  // namespace bbn
