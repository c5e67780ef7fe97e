#pragma once
// What `bbn mesh` and `bbn mesh --compare` share: loading and preparing the surface, the
// reconstruction and its Hausdorff distance, the measures of a sample set, the report keys.
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "bbn/apps/surface_eval.hpp"
#include "bbn/apps/surface_sampling.hpp"
#include "bbn/core/surface.hpp"
#include "bbn/domain/surface_domain.hpp"
#include "bbn/io/geometry.hpp"

namespace bbn::cli {

struct SurfaceInput {
  std::string input, analytic;  ///< one of the two
  int resolution = 32;          ///< analytic surfaces
  double normal_scale = 1.0, refine = 1.0;
};

struct LoadedSurface {
  SurfaceDomain domain;
  bool cloud = false;
  std::string name;
  double load_seconds = 0, prepare_seconds = 0;
};

/// Reads (or builds) the surface and prepares it for the spacing of n samples; prints the notes
/// (dropped faces, estimated normals) on stderr.
LoadedSurface load_surface(const SurfaceInput& in, long long n);

/// The second half of load_surface: a geometry already read (a file's, or arrays through
/// io::make_geometry) prepared for the spacing of n samples (in's normal_scale and refine), named
/// `name`; prints the estimated normals' note on stderr.
LoadedSurface prepare_surface(io::Geometry g, const std::string& name, const SurfaceInput& in,
                              long long n, double load_seconds = 0);

/// CGAL's advancing front through the samples (unit frame), faces bounded by 8 × the 99th
/// percentile of the nearest-neighbour distances.
TriangleMesh reconstruct_samples(const SampleSet& s);

/// What a reconstruction is compared with: the input mesh, or for a cloud its dense points'
/// reconstruction (unit frame).
TriangleMesh reference_surface(const LoadedSurface& s);

/// The reconstruction against the reference: the Hausdorff distance, and for a reference with a
/// boundary (a height field) the interior one too.
struct Evaluation {
  HausdorffResult full;
  /// With margin interior_margin(n); empty when the reference is closed or nothing lies outside
  /// the margin.
  std::optional<HausdorffResult> interior;
  double margin = 0;  ///< the interior distance's margin (0 for a closed reference)
  double seconds = 0, interior_seconds = 0;
};

/// The margin of the interior Hausdorff distance at unit area: two sample spacings of n samples,
/// 2·hexagonal_spacing(1, n) = 2·√(2/(√3·n)) (0.027 at n = 6500). The strip along an open
/// surface's border that the reconstruction does not reach is about one spacing wide.
double interior_margin(double n);

/// Both distances (tolerance: --hausdorff-tolerance; n: the samples asked for).
Evaluation evaluate_reconstruction(const TriangleMesh& recon, const TriangleMesh& reference,
                                   double tolerance, double n);

/// hausdorff, hausdorff_error, hausdorff_interior (null for a closed reference),
/// hausdorff_interior_error and hausdorff_interior_margin (null too); with `directions` also the
/// one-sided distances (hausdorff_recon_to_input, hausdorff_input_to_recon and the interior ones).
void add_hausdorff_keys(nlohmann::json& j, const Evaluation& e, bool directions);

/// Positions (n × 3) back in the input's coordinates.
std::vector<double> to_input(const SurfaceDomain& d, const SampleSet& s);
TriangleMesh to_input(const SurfaceDomain& d, TriangleMesh m);

/// ρ (bilateral over A_M, and spatial over the unit area) and, given a radius, the conflicts.
void add_surface_spacing(nlohmann::json& j, const SampleSet& s, const BilateralMetric& metric,
                         double lifted_area, double radius);

/// The method's own keys: radius/attempts/rounds/restarts/saturated of the dart-throwing start,
/// dense_points, the relaxation's energies, the Öztireli kernel sizes and threshold.
void add_method_keys(nlohmann::json& j, const SurfaceSamplingResult& r);

}  // namespace bbn::cli
