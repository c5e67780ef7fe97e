// bbn.mesh_sample, bbn.cloud_sample and bbn.SurfaceSamples: `bbn mesh` (tools/bbn/mesh.cpp) from
// Python. A file goes through the CLI's load_surface; arrays through io::make_geometry (the file
// readers' checks and repair) and the CLI's prepare_surface, so that an in-memory mesh is sampled
// exactly as the same mesh read from a file. Options, checks and report: the CLI's MeshArgs,
// check_mesh_values, sampling_options and mesh_report (mesh_args.hpp).
#include <fmt/format.h>

#include <memory>
#include <optional>
#include <string>

#include <pybind11/stl.h>

#include "args.hpp"
#include "arrays.hpp"
#include "bbn/core/error.hpp"
#include "bbn/io/geometry.hpp"
#include "bindings.hpp"
#include "common.hpp"
#include "mesh_args.hpp"
#include "mesh_job.hpp"

namespace bbn::python {

namespace {

// What the report's input names when the surface came as arrays.
constexpr const char* kArrayName = "<array>";

struct SurfaceSamples {
  std::shared_ptr<const cli::LoadedSurface> surface;  // for reconstruct(): the frame
  SampleSet samples;                                  // in the unit frame, normals as features
  std::vector<double> positions;                      // in the input's coordinates
  nlohmann::json report;
};

// The options shared by mesh_sample and cloud_sample, as `bbn mesh`'s.
struct Options {
  long long n;
  py::object sigma_v, seed;
  std::string method;
  std::optional<double> rho_target;
  int iterations;
  long long dense_points;
  double kernel_scale, normal_scale, refine;
  std::optional<int> threads;
};

cli::MeshArgs mesh_args(const Options& o, const std::string& input) {
  cli::MeshArgs a;
  a.input = input;
  a.n = (long long)as_count(o.n, "n");
  a.sigma_v = as_sigma_v(o.sigma_v);
  a.seed = as_seed(o.seed);
  a.method = o.method;
  a.rho_target = o.rho_target.value_or(0);
  if (o.rho_target && !(*o.rho_target >= 0.05 && *o.rho_target <= 0.95))
    throw InputError(fmt::format("rho_target must be in [0.05, 0.95], got {}", *o.rho_target));
  a.iterations = o.iterations;
  a.dense_points = o.dense_points;
  a.kernel_scale = o.kernel_scale;
  a.normal_scale = o.normal_scale;
  a.refine = o.refine;
  cli::check_mesh_values(a);
  return a;
}

// Samples the surface of a file (`geometry` empty: a.input) or of arrays named `name`.
SurfaceSamples run(const cli::MeshArgs& a, std::optional<int> threads,
                   std::optional<io::Geometry> geometry, const std::string& name) {
  SurfaceSamples s;
  py::gil_scoped_release release;
  const auto limit = cli::limit_threads(threads.value_or(0));
  s.surface = std::make_shared<const cli::LoadedSurface>(
      geometry ? cli::prepare_surface(std::move(*geometry), name, cli::surface_input(a), a.n)
               : cli::load_surface(cli::surface_input(a), a.n));
  const SurfaceSamplingOptions so = cli::sampling_options(a, parse_surface_method(a.method));
  SurfaceSamplingResult r = sample_surface(s.surface->domain, so);
  s.positions = cli::to_input(s.surface->domain, r.samples);
  s.report = cli::mesh_report(a, *s.surface, so, r);
  s.report["peak_memory_mib"] = cli::peak_memory_mib();
  s.samples = std::move(r.samples);
  return s;
}

#define BBN_SURFACE_OPTIONS                                                                        \
  py::arg("sigma_v") = py::float_(9.0), py::arg("seed") = py::int_(1), py::arg("method") = "dart", \
  py::arg("rho_target") = py::none(), py::arg("iterations") = 10, py::arg("dense_points") = 0,     \
  py::arg("kernel_scale") = 0.5, py::arg("normal_scale") = 1.0, py::arg("refine") = 1.0,           \
  py::arg("threads") = py::none()

constexpr const char* kOptionsDoc = R"(
sigma_v: the normal's weight σv (a number, or inf / 'inf'); seed: 0 to 2**64 - 1.
method: dart (bilateral dart throwing) | ccvt | lloyd | oztireli-subsample | oztireli-ascent.
rho_target: the ρ the radius for n aims at (None: 0.75 with sigma_v inf, 0.73 otherwise).
iterations: ccvt, lloyd, oztireli-ascent iterations; dense_points: their dense points (0: auto);
kernel_scale: the Öztireli kernel's width; normal_scale: the normal field's smoothing radius and
refine: the refined mesh's longest edge, both in sample spacings.
threads: None for all cores, else at most that many (the samples do not depend on it).

Returns SurfaceSamples: positions and normals in the input's coordinates (as the CLI's -o PLY or
CSV), and the report. ValueError for bad input, with the CLI's message.)";

}  // namespace

void register_surface(py::module_& m) {
  static const std::string mesh_doc =
      std::string(
          R"(Bilateral blue noise on a triangle mesh (`bbn mesh`), the unit normal as the feature.

mesh: a path (.off .ply .obj; a point cloud file .ply .xyz .pwn too) or a (V, 3) float64 vertex
  array with faces, an (F, 3) int32/int64 array of vertex indices (degenerate triangles are
  dropped, as when reading a file). The surface is scaled to area 1 for sampling.
n: the number of samples (-n).)") +
      kOptionsDoc;
  static const std::string cloud_doc =
      std::string(
          R"(Bilateral blue noise on a dense point cloud (`bbn mesh` on a .xyz/.pwn/.ply cloud).

points: (P, 3) float64 positions, or a path to a point cloud file; normals: (P, 3) float64
  normals (normalised; a zero one is refused), or None: estimated as the CLI does (jet fit,
  oriented by a minimum spanning tree).
n: the number of samples (-n).)") +
      kOptionsDoc;
  py::class_<SurfaceSamples>(m, "SurfaceSamples",
                             "Samples on a surface (bbn.mesh_sample, bbn.cloud_sample): "
                             "positions, unit normals and `bbn mesh`'s report.")
      .def_property_readonly(
          "positions",
          [](const SurfaceSamples& s) { return to_numpy(std::vector<double>(s.positions), 3); },
          "(N, 3) float64: the samples in the input's coordinates.")
      .def_property_readonly(
          "normals",
          [](const SurfaceSamples& s) {
            return to_numpy(std::vector<double>(s.samples.features), 3);
          },
          "(N, 3) float64: the unit normal at each sample (the feature it was sampled with).")
      .def_property_readonly(
          "report", [](const SurfaceSamples& s) { return to_python(s.report); },
          "dict: the keys of `bbn mesh --report` without --evaluate (hausdorff None; input "
          "'<array>' for arrays).")
      .def(
          "reconstruct",
          [](const SurfaceSamples& s) {
            TriangleMesh recon;
            {
              py::gil_scoped_release release;
              recon = cli::to_input(s.surface->domain, cli::reconstruct_samples(s.samples));
            }
            std::vector<std::int64_t> f(recon.triangles.begin(), recon.triangles.end());
            py::array_t<std::int64_t> faces({py::ssize_t(f.size() / 3), py::ssize_t(3)});
            std::copy(f.begin(), f.end(), faces.mutable_data());
            return py::make_tuple(to_numpy(std::move(recon.positions), 3), faces);
          },
          "The surface through the samples (`bbn mesh --reconstruct`: CGAL's advancing front): "
          "(vertices (V, 3) float64 in the input's coordinates, faces (F, 3) int64).")
      .def("__len__", [](const SurfaceSamples& s) { return s.samples.size(); })
      .def("__repr__", [](const SurfaceSamples& s) {
        return fmt::format("<bbn.SurfaceSamples: {} samples on {} ({})>", s.samples.size(),
                           s.surface->name, s.surface->cloud ? "point cloud" : "mesh");
      });

  m.def(
      "mesh_sample",
      [](const py::object& mesh, long long n, const py::object& faces, const py::object& sigma_v,
         const py::object& seed, const std::string& method, std::optional<double> rho_target,
         int iterations, long long dense_points, double kernel_scale, double normal_scale,
         double refine, std::optional<int> threads) {
        const Options o{n,          sigma_v,      seed,         method,       rho_target,
                        iterations, dense_points, kernel_scale, normal_scale, refine,
                        threads};
        if (is_path(mesh)) {
          if (!faces.is_none())
            throw py::value_error("faces goes with a vertex array, not with a file's path");
          return run(mesh_args(o, as_path(mesh, "mesh")), threads, std::nullopt, "");
        }
        if (faces.is_none())
          throw py::value_error(
              "mesh is a vertex array: give its triangles as faces=(F, 3) int array (or use "
              "cloud_sample for points)");
        const Matrix v = as_matrix(mesh, "mesh", 3);
        const std::vector<std::uint32_t> f = as_faces(faces, "faces", v.rows);
        if (f.empty()) throw py::value_error("faces is empty: a mesh needs at least one triangle");
        const cli::MeshArgs a = mesh_args(o, kArrayName);  // its messages before the geometry's
        return run(a, threads,
                   io::make_geometry(v.data, v.rows, nullptr, f.data(), f.size() / 3, "mesh"),
                   "mesh");
      },
      py::arg("mesh"), py::arg("n") = 20000, py::kw_only(), py::arg("faces") = py::none(),
      BBN_SURFACE_OPTIONS, mesh_doc.c_str());

  m.def(
      "cloud_sample",
      [](const py::object& points, long long n, const py::object& normals,
         const py::object& sigma_v, const py::object& seed, const std::string& method,
         std::optional<double> rho_target, int iterations, long long dense_points,
         double kernel_scale, double normal_scale, double refine, std::optional<int> threads) {
        const Options o{n,          sigma_v,      seed,         method,       rho_target,
                        iterations, dense_points, kernel_scale, normal_scale, refine,
                        threads};
        if (is_path(points)) {
          if (!normals.is_none())
            throw py::value_error("normals goes with a point array, not with a file's path");
          return run(mesh_args(o, as_path(points, "points")), threads, std::nullopt, "");
        }
        const Matrix p = as_matrix(points, "points", 3);
        std::optional<Matrix> nm;
        if (!normals.is_none()) {
          nm = as_matrix(normals, "normals", 3);
          if (nm->rows != p.rows)
            throw py::value_error(
                fmt::format("normals has {} rows but points has {}", nm->rows, p.rows));
        }
        const cli::MeshArgs a = mesh_args(o, kArrayName);
        return run(a, threads,
                   io::make_geometry(p.data, p.rows, nm ? nm->data : nullptr, nullptr, 0, "points"),
                   "points");
      },
      py::arg("points"), py::arg("n") = 20000, py::kw_only(), py::arg("normals") = py::none(),
      BBN_SURFACE_OPTIONS, cloud_doc.c_str());
}

}  // namespace bbn::python
