#include "mesh_job.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cstdio>

#include "bbn/analysis/spacing.hpp"
#include "bbn/core/conflict.hpp"
#include "bbn/core/error.hpp"
#include "bbn/domain/surface_geometry.hpp"
#include "bbn/io/geometry.hpp"
#include "common.hpp"

namespace bbn::cli {

namespace {

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

// The reconstruction's face bound: 8 × the 99th percentile of the samples' nearest-neighbour
// distances (an equilateral face of 2.7 such spacings). Long enough for the sparsest region of a
// bilateral set (the faces of a cube at σv = 2), too short for the faces the advancing front would
// otherwise lay under an open sheet, across its troughs.
double face_bound(const double* points, std::size_t n) {
  std::vector<double> p(points, points + 3 * n);
  std::vector<double> d = nearest_neighbours(p, 3).distance;
  if (d.empty()) return 0;
  const std::size_t k = std::min(d.size() - 1, std::size_t(0.99 * double(d.size())));
  std::nth_element(d.begin(), d.begin() + std::ptrdiff_t(k), d.end());
  return 8 * d[k];
}

}  // namespace

LoadedSurface load_surface(const SurfaceInput& in, long long n) {
  const auto t_load = std::chrono::steady_clock::now();
  io::Geometry g;
  std::string name;
  if (!in.analytic.empty()) {
    if (in.resolution < 1 || in.resolution > 4096)
      throw InputError(fmt::format("--resolution must be 1 to 4096, got {}", in.resolution));
    g.mesh = analytic_surface(parse_analytic_surface(in.analytic), in.resolution);
    name = in.analytic;
  } else {
    g = io::read_geometry(in.input);
    name = in.input;
    if (g.dropped > 0)
      std::fprintf(stderr, "bbn: note: '%s': %zu degenerate face(s) dropped\n", in.input.c_str(),
                   g.dropped);
  }
  return prepare_surface(std::move(g), name, in, n, seconds_since(t_load));
}

LoadedSurface prepare_surface(io::Geometry g, const std::string& name, const SurfaceInput& in,
                              long long n, double load_seconds) {
  // The domain, prepared for the spacing of N samples on the unit-area surface.
  const auto t_prep = std::chrono::steady_clock::now();
  SurfaceDomainOptions so;
  so.spacing = hexagonal_spacing(1.0, double(n));
  so.normal_scale = in.normal_scale;
  so.refine = in.refine;
  const bool cloud = g.kind == io::GeometryKind::PointCloud;
  LoadedSurface s{cloud ? SurfaceDomain::from_cloud(std::move(g.cloud), so, name)
                        : SurfaceDomain::from_mesh(g.mesh, so, name),
                  cloud, name, load_seconds, 0};
  if (s.domain.normals_estimated())
    std::fprintf(stderr,
                 "bbn: note: '%s' has no normals: estimated them (jet fit over %d neighbours, "
                 "oriented by a minimum spanning tree; %zu left unoriented)\n",
                 name.c_str(), so.normal_neighbours, s.domain.unoriented_normals());
  s.prepare_seconds = seconds_since(t_prep);
  return s;
}

TriangleMesh reconstruct_samples(const SampleSet& s) {
  return reconstruct_surface(s.positions.data(), s.size(),
                             face_bound(s.positions.data(), s.size()));
}

TriangleMesh reference_surface(const LoadedSurface& s) {
  if (!s.cloud) return s.domain.surface();
  const SurfaceDomain& d = s.domain;
  std::vector<double> dense(3 * d.piece_count());
  for (std::size_t i = 0; i < d.piece_count(); ++i)
    for (int k = 0; k < 3; ++k) dense[3 * i + std::size_t(k)] = d.corner(i, 0)[k];
  return reconstruct_surface(dense.data(), d.piece_count(),
                             face_bound(dense.data(), d.piece_count()));
}

double interior_margin(double n) {
  return 2 * hexagonal_spacing(1.0, n);
}

Evaluation evaluate_reconstruction(const TriangleMesh& recon, const TriangleMesh& reference,
                                   double tolerance, double n) {
  Evaluation e;
  HausdorffOptions ho;
  ho.tolerance = tolerance;
  auto t = std::chrono::steady_clock::now();
  e.full = hausdorff_distance(recon, reference, ho);
  e.seconds = seconds_since(t);
  if (mesh_boundary_edges(reference).empty()) return e;
  e.margin = interior_margin(n);
  ho.boundary_margin = e.margin;
  t = std::chrono::steady_clock::now();
  const HausdorffResult h = hausdorff_distance(recon, reference, ho);
  e.interior_seconds = seconds_since(t);
  if (h.measured) e.interior = h;
  return e;
}

void add_hausdorff_keys(nlohmann::json& j, const Evaluation& e, bool directions) {
  const auto value = [&](double HausdorffResult::*field) {
    return e.interior ? nlohmann::json((*e.interior).*field) : nlohmann::json(nullptr);
  };
  j["hausdorff"] = e.full.distance;
  if (directions) {
    j["hausdorff_recon_to_input"] = e.full.a_to_b;
    j["hausdorff_input_to_recon"] = e.full.b_to_a;
  }
  j["hausdorff_error"] = e.full.sampling_error;
  j["hausdorff_interior"] = value(&HausdorffResult::distance);
  if (directions) {
    j["hausdorff_interior_recon_to_input"] = value(&HausdorffResult::a_to_b);
    j["hausdorff_interior_input_to_recon"] = value(&HausdorffResult::b_to_a);
  }
  j["hausdorff_interior_error"] = value(&HausdorffResult::sampling_error);
  j["hausdorff_interior_margin"] =
      e.margin > 0 ? nlohmann::json(e.margin) : nlohmann::json(nullptr);
}

std::vector<double> to_input(const SurfaceDomain& d, const SampleSet& s) {
  std::vector<double> p = s.positions;
  for (std::size_t i = 0; i < s.size(); ++i) d.frame().from_unit(&p[3 * i]);
  return p;
}

TriangleMesh to_input(const SurfaceDomain& d, TriangleMesh m) {
  for (std::size_t i = 0; i < m.vertex_count(); ++i) d.frame().from_unit(&m.positions[3 * i]);
  return m;
}

void add_surface_spacing(nlohmann::json& j, const SampleSet& s, const BilateralMetric& metric,
                         double lifted_area, double radius) {
  if (s.size() < 2) return;
  // ρ: spatial in R³ over the unit area, bilateral in the lifted R⁶ over A_M.
  j["rho_spatial"] = spacing(s, BilateralMetric::spatial(), 1.0).rho;
  j["rho"] = metric.spatial_only() ? j["rho_spatial"]
                                   : nlohmann::json(spacing(s, metric, lifted_area).rho);
  j["conflicts"] = radius > 0
                       ? nlohmann::json(count_conflicts(s, metric, radius, ConflictRule::Mean))
                       : nlohmann::json(nullptr);
}

void add_method_keys(nlohmann::json& j, const SurfaceSamplingResult& r) {
  j["method"] = to_string(r.method);
  j["radius"] = r.radius > 0 ? nlohmann::json(r.radius) : nlohmann::json(nullptr);
  j["lifted_area"] = r.lifted_area;
  j["attempts"] = r.attempts;
  j["rounds"] = r.rounds;
  j["restarts"] = r.restarts;
  j["saturated"] = r.saturated;
  j["sampling_seconds"] = r.seconds;
  if (r.method == SurfaceMethod::Dart) return;
  j["dense_points"] = r.dense_points;
  j["initial_seconds"] = r.initial_seconds;
  j["iterations"] = r.iterations;
  if (r.method == SurfaceMethod::Ccvt || r.method == SurfaceMethod::Lloyd) {
    j["energy_before"] = r.energy_before;
    j["energy_after"] = r.energy_after;
    j["energy_history"] = r.energy_history;
    j["swaps"] = r.swaps;
  } else {
    j["kernel_scale"] = r.kernel_scale;
    j["kernel_sigma_p"] = r.kernel_sigma_p;
    j["kernel_sigma_n"] = sigma_json(r.kernel_sigma_n);  // "inf" with σv = ∞
    j["mean_measure"] = r.mean_measure;
    if (r.method == SurfaceMethod::OztireliSubsample) {
      j["epsilon"] = r.epsilon;
      j["bisections"] = r.bisections;
      j["count_reached"] = r.count_reached;
    } else {
      j["measure_history"] = r.measure_history;
    }
  }
}

}  // namespace bbn::cli
