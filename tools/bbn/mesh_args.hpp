#pragma once
// `bbn mesh`'s options, shared by the single run (mesh.cpp) and --compare (mesh_compare.cpp).
#include <nlohmann/json.hpp>
#include <string>

#include "bbn/apps/surface_sampling.hpp"
#include "bbn/io/output.hpp"
#include "common.hpp"
#include "mesh_job.hpp"

namespace bbn::cli {

struct MeshArgs {
  std::string input, surface;
  int resolution = 32;
  long long n = 20000;
  std::string sigma_v = "9", seed = "1", method = "dart";
  std::string output, png, png_reconstruction, reconstruct, report, view = "35,25";
  std::string compare, compare_methods = "dart,oztireli-subsample,ccvt,oztireli-ascent";
  bool evaluate = false, ascii = false;
  double rho_target = 0, normal_scale = 1.0, refine = 1.0;  // rho_target 0: by σv (see --help)
  int png_size = 800, panel = 360, iterations = 10;
  long long dense_points = 0;
  double hausdorff_tolerance = 1e-5, kernel_scale = 0.5;
  int threads = 0;
  SampleLimitArgs limits;
};

SurfaceInput surface_input(const MeshArgs& a);
SurfaceSamplingOptions sampling_options(const MeshArgs& a, SurfaceMethod method);
/// Checks the values that need no command line to judge: N (positive, under --max-samples), the
/// method, --iterations, --dense-points, σv, the seed and the ranges of --rho-target,
/// --normal-scale, --refine and --kernel-scale (CLI11's validators check them too on the command
/// line). InputError naming the option.
void check_mesh_values(const MeshArgs& a);
/// The report of one run (before any reconstruction): the run keys, the input keys, n_requested,
/// the method keys, ρ and conflicts, hausdorff and hausdorff_interior null (add_hausdorff_keys
/// sets them with --evaluate). The caller adds the reconstruction's keys and peak_memory_mib.
nlohmann::json mesh_report(const MeshArgs& a, const LoadedSurface& ls,
                           const SurfaceSamplingOptions& so, const SurfaceSamplingResult& r);
/// The report keys that describe the input (domain, surface or input, triangles, …, timings).
void add_input_keys(nlohmann::json& j, const MeshArgs& a, const LoadedSurface& ls);
/// --compare: the methods on one input, one sheet (and the report, if asked).
void run_compare(const MeshArgs& a, io::OutputSet& out);
/// "dart,ccvt,…" (InputError for an unknown or empty list).
std::vector<SurfaceMethod> parse_method_list(const std::string& s);

}  // namespace bbn::cli
