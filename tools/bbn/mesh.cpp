// bbn mesh: bilateral blue noise on a surface (paper, Section 6.2) — a mesh (OFF, PLY, OBJ), a
// dense point cloud (PLY, XYZ, PWN) or an analytic surface, with the unit normal as the feature;
// samples as PLY or CSV, a render, a reconstruction and its Hausdorff distance to the input.
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "bbn/apps/surface_eval.hpp"
#include "bbn/core/error.hpp"
#include "bbn/domain/surface_domain.hpp"
#include "bbn/domain/surface_geometry.hpp"
#include "bbn/io/geometry.hpp"
#include "bbn/synthesis/dart_throwing.hpp"
#include "common.hpp"

namespace bbn::cli {

namespace {

struct MeshArgs {
  std::string input, surface;
  int resolution = 32;
  long long n = 20000;
  std::string sigma_v = "9", seed = "1", method = "dart";
  std::string output, png, png_reconstruction, reconstruct, report, view = "35,25";
  bool evaluate = false, ascii = false;
  double rho_target = 0, normal_scale = 1.0, refine = 1.0;  // rho_target 0: by σv (see --help)
  int png_size = 800;
  double hausdorff_tolerance = 1e-5;
  int threads = 0;
  SampleLimitArgs limits;
};

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

io::Format output_format(const std::string& path, const std::string& option,
                         std::initializer_list<io::Format> allowed, const char* names) {
  io::Format f;
  if (path == "-") return *allowed.begin();
  if (io::format_of_extension(path, f))
    for (io::Format a : allowed)
      if (a == f) return f;
  throw InputError(fmt::format("{} '{}': the name must end in {}", option, path, names));
}

void check(const MeshArgs& a, const CLI::App& c, io::OutputSet& out) {
  if (a.input.empty() == a.surface.empty())
    throw InputError(
        "give one surface: an INPUT file (mesh: .off .ply .obj; point cloud: .ply .xyz .pwn) or "
        "--surface plane|sine1|sine2|cube");
  if (!a.surface.empty()) parse_analytic_surface(a.surface);
  no_effect_unless(c, "--resolution", !a.surface.empty(), "without --surface");
  if (a.n <= 0) throw InputError(fmt::format("-n must be a positive sample count, got {}", a.n));
  a.limits.check(a.n, "-n");
  if (a.method != "dart")
    throw InputError(
        fmt::format("--method '{}': only 'dart' is available on surfaces for now", a.method));
  parse_sigma_v(a.sigma_v);
  parse_seed(a.seed);
  parse_view(a.view);
  if (a.output.empty() && a.png.empty() && a.reconstruct.empty() && a.report.empty() &&
      a.png_reconstruction.empty())
    throw InputError("nothing to write: give -o samples.ply, --png, --reconstruct or --report");
  no_effect_unless(c, "--ascii", !a.output.empty() || !a.reconstruct.empty(),
                   "without -o or --reconstruct (it selects ASCII PLY)");
  no_effect_unless(c, "--view", !a.png.empty() || !a.png_reconstruction.empty(),
                   "without --png or --png-reconstruction");
  no_effect_unless(c, "--hausdorff-tolerance", a.evaluate, "without --evaluate");
  no_effect_unless(c, "--png-size", !a.png.empty() || !a.png_reconstruction.empty(),
                   "without --png or --png-reconstruction");
  out.add_input(a.input);
  if (!a.output.empty())
    out.plan(a.output,
             output_format(a.output, "-o", {io::Format::Ply, io::Format::Csv}, ".ply or .csv"),
             "-o");
  if (!a.png.empty())
    out.plan(a.png, output_format(a.png, "--png", {io::Format::Png}, ".png"), "--png");
  if (!a.png_reconstruction.empty())
    out.plan(a.png_reconstruction,
             output_format(a.png_reconstruction, "--png-reconstruction", {io::Format::Png}, ".png"),
             "--png-reconstruction");
  if (!a.reconstruct.empty())
    out.plan(a.reconstruct,
             output_format(a.reconstruct, "--reconstruct", {io::Format::Off, io::Format::Ply},
                           ".off or .ply"),
             "--reconstruct");
  if (!a.report.empty()) out.plan(a.report, io::Format::Json, "--report");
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

// The samples back in the input's coordinates.
std::vector<double> to_input(const SurfaceDomain& d, const SampleSet& s) {
  std::vector<double> p = s.positions;
  for (std::size_t i = 0; i < s.size(); ++i) d.frame().from_unit(&p[3 * i]);
  return p;
}

TriangleMesh to_input(const SurfaceDomain& d, TriangleMesh m) {
  for (std::size_t i = 0; i < m.vertex_count(); ++i) d.frame().from_unit(&m.positions[3 * i]);
  return m;
}

void run(const MeshArgs& a, const CLI::App& c) {
  io::OutputSet out;
  check(a, c, out);
  if (validate_only()) return;
  const auto limit = limit_threads(a.threads);
  const BilateralMetric metric{1.0, parse_sigma_v(a.sigma_v)};
  const auto t_load = std::chrono::steady_clock::now();
  io::Geometry g;
  std::string name;
  if (!a.surface.empty()) {
    if (a.resolution < 1 || a.resolution > 4096)
      throw InputError(fmt::format("--resolution must be 1 to 4096, got {}", a.resolution));
    g.mesh = analytic_surface(parse_analytic_surface(a.surface), a.resolution);
    name = a.surface;
  } else {
    g = io::read_geometry(a.input);
    name = a.input;
    if (g.dropped > 0)
      std::fprintf(stderr, "bbn: note: '%s': %zu degenerate face(s) dropped\n", a.input.c_str(),
                   g.dropped);
  }
  const double load_seconds = seconds_since(t_load);
  // The domain, prepared for the spacing of N samples on the unit-area surface.
  const auto t_prep = std::chrono::steady_clock::now();
  SurfaceDomainOptions so;
  so.spacing = hexagonal_spacing(1.0, double(a.n));
  so.normal_scale = a.normal_scale;
  so.refine = a.refine;
  const bool cloud = g.kind == io::GeometryKind::PointCloud;
  const SurfaceDomain d = cloud ? SurfaceDomain::from_cloud(std::move(g.cloud), so, name)
                                : SurfaceDomain::from_mesh(g.mesh, so, name);
  if (d.normals_estimated())
    std::fprintf(stderr,
                 "bbn: note: '%s' has no normals: estimated them (jet fit over %d neighbours, "
                 "oriented by a minimum spanning tree; %zu left unoriented)\n",
                 name.c_str(), so.normal_neighbours, d.unoriented_normals());
  const double prepare_seconds = seconds_since(t_prep);

  DartThrowingOptions o;
  o.target_count = std::size_t(a.n);
  o.metric = metric;
  o.seed = parse_seed(a.seed);
  // Bilateral sets on curved surfaces reach ρ = 0.75 only with many times the darts, some not at
  // all (docs/ARCHITECTURE.md, "Saturation on curved meshes"): 0.73 spares them a restart.
  o.rho_target = a.rho_target > 0 ? a.rho_target : metric.spatial_only() ? 0.75 : 0.73;
  o.progress = progress_bar("sampling");
  const DartThrowingResult r = throw_darts(d, o);
  end_progress();
  if (r.restarts > 0)
    std::fprintf(stderr, "bbn: note: the surface saturated; radius reduced %d time(s) to %g\n",
                 r.restarts, r.radius);
  const std::vector<double> positions = to_input(d, r.samples);
  const double* normals = r.samples.features.data();
  const std::size_t n = r.samples.size();

  // Reconstruction (and the cloud's own surface, for the distance) in the unit frame.
  const bool need_recon = !a.reconstruct.empty() || a.evaluate || !a.png_reconstruction.empty();
  TriangleMesh recon;  // in the unit frame
  double recon_seconds = 0;
  if (need_recon) {
    const auto t = std::chrono::steady_clock::now();
    recon = reconstruct_surface(r.samples.positions.data(), n,
                                face_bound(r.samples.positions.data(), n));
    recon_seconds = seconds_since(t);
  }
  HausdorffResult h;
  double eval_seconds = 0;
  if (a.evaluate) {
    const auto t = std::chrono::steady_clock::now();
    TriangleMesh reference = d.surface();
    if (cloud) {
      std::vector<double> dense(3 * d.piece_count());
      for (std::size_t i = 0; i < d.piece_count(); ++i)
        for (int k = 0; k < 3; ++k) dense[3 * i + std::size_t(k)] = d.corner(i, 0)[k];
      reference = reconstruct_surface(dense.data(), d.piece_count(),
                                      face_bound(dense.data(), d.piece_count()));
    }
    HausdorffOptions ho;
    ho.tolerance = a.hausdorff_tolerance;
    h = hausdorff_distance(recon, reference, ho);
    eval_seconds = seconds_since(t);
  }
  if (!a.output.empty()) {
    io::Format f = io::Format::Ply;
    io::format_of_extension(a.output, f);
    out.put(a.output, f,
            f == io::Format::Csv ? io::points_csv(positions.data(), normals, n)
                                 : io::points_ply(positions.data(), normals, n, a.ascii),
            "-o");
  }
  RenderView view = parse_view(a.view);
  view.width = view.height = a.png_size;
  if (!a.png.empty()) {
    // A cloud has no surface of its own to show: its samples' reconstruction stands for it.
    if (cloud && recon.empty())
      recon = reconstruct_surface(r.samples.positions.data(), n,
                                  face_bound(r.samples.positions.data(), n));
    out.put(a.png, io::Format::Png,
            render_surface_png(cloud ? recon : d.surface(), r.samples.positions.data(), n, view),
            "--png");
  }
  if (!a.png_reconstruction.empty())
    out.put(a.png_reconstruction, io::Format::Png, render_surface_png(recon, nullptr, 0, view),
            "--png-reconstruction");
  if (!a.reconstruct.empty()) {
    io::Format f = io::Format::Off;
    io::format_of_extension(a.reconstruct, f);
    const TriangleMesh m = to_input(d, recon);
    out.put(a.reconstruct, f, f == io::Format::Ply ? io::mesh_ply(m, a.ascii) : io::mesh_off(m),
            "--reconstruct");
  }
  if (!a.report.empty()) {
    nlohmann::json j;
    add_run_keys(j, "mesh", n, r.seconds, metric, nlohmann::json(o.seed), r.threads);
    j["domain"] = a.surface.empty() ? (cloud ? "point_cloud" : "mesh") : "analytic";
    if (!a.surface.empty()) {
      j["surface"] = a.surface;
      j["resolution"] = a.resolution;
    } else {
      j["input"] = a.input;
    }
    j["feature"] = "normal";
    j["method"] = a.method;
    j["n_requested"] = a.n;
    j["radius"] = r.radius;
    j["lifted_area"] = r.lifted_area;
    j["area"] = 1.0;
    j["triangles"] = d.input_triangles();
    j["input_points"] = d.input_points();
    j["pieces"] = d.piece_count();
    j["normals_estimated"] = d.normals_estimated();
    j["attempts"] = r.attempts;
    j["rounds"] = r.rounds;
    j["restarts"] = r.restarts;
    j["saturated"] = r.saturated;
    j["scale"] = d.frame().scale;
    j["load_seconds"] = load_seconds;
    j["prepare_seconds"] = prepare_seconds;
    j["sampling_seconds"] = r.seconds;
    // ρ: spatial in R³ over the unit area, bilateral in the lifted R⁶ over A_M.
    j["rho_spatial"] = spacing(r.samples, BilateralMetric::spatial(), 1.0).rho;
    j["rho"] = metric.spatial_only()
                   ? j["rho_spatial"]
                   : nlohmann::json(spacing(r.samples, metric, r.lifted_area).rho);
    j["conflicts"] = count_conflicts(r.samples, metric, r.radius, ConflictRule::Mean);
    if (need_recon) {
      j["reconstruction_triangles"] = recon.triangle_count();
      j["reconstruction_seconds"] = recon_seconds;
    }
    if (a.evaluate) {
      j["hausdorff"] = h.distance;
      j["hausdorff_recon_to_input"] = h.a_to_b;
      j["hausdorff_input_to_recon"] = h.b_to_a;
      j["hausdorff_error"] = h.sampling_error;
      j["evaluate_seconds"] = eval_seconds;
    } else {
      j["hausdorff"] = nullptr;
    }
    j["peak_memory_mib"] = peak_memory_mib();
    out.put(a.report, io::Format::Json, report_bytes(j));
  }
  out.commit();
  std::vector<std::string> written;
  for (const std::string* p : {&a.output, &a.png, &a.png_reconstruction, &a.reconstruct, &a.report})
    if (!p->empty()) written.push_back(*p);
  print_written(out, written);
}

}  // namespace

void register_mesh(CLI::App& app) {
  auto a = std::make_shared<MeshArgs>();
  auto* c = app.add_subcommand(
      "mesh", "Bilateral blue noise on a surface: a mesh, a point cloud or an analytic surface");
  c->footer(
      "Examples:\n"
      "  bbn mesh --surface cube -n 5000 --sigma-v 9 -o cube.ply --png cube.png\n"
      "  bbn mesh elephant.off -n 20000 --reconstruct recon.off --evaluate --report r.json\n"
      "  bbn mesh kitten.xyz -n 10000 --sigma-v inf -o kitten.csv\n"
      "The surface is scaled to total area 1 (σp = 1 and σv = 9 mean what they mean on images);\n"
      "outputs are in the input's coordinates. The feature is the unit normal, smoothed over\n"
      "about one sample spacing so that samples gather along creases and corners. Samples: PLY\n"
      "(x y z nx ny nz, binary unless --ascii) or CSV (x,y,z,nx,ny,nz).");
  c->add_option("INPUT", a->input,
                "a mesh (.off .ply .obj) or a point cloud (.ply without faces, .xyz, .pwn; "
                "normals estimated when missing)");
  c->add_option("--surface", a->surface,
                "an analytic surface instead: plane|sine1|sine2 (Table 2's height fields) or cube "
                "(Figure 4)");
  c->add_option("--resolution", a->resolution,
                "analytic surface: quads per side of the height field or cube face")
      ->capture_default_str();
  c->add_option("-n,--count", a->n, "number of samples N")->capture_default_str();
  c->add_option("--sigma-v", a->sigma_v, "feature (normal) weight σv (a positive number, or inf)")
      ->capture_default_str();
  c->add_option("--seed", a->seed, "random seed, 0 to 2^64 - 1 (same seed: same output)")
      ->capture_default_str();
  c->add_option("--method", a->method, "sampling method: dart (bilateral dart throwing)")
      ->capture_default_str();
  c->add_option(
       "--rho-target", a->rho_target,
       "ρ the radius derived from N aims at (default: 0.75 with --sigma-v inf, 0.73 "
       "otherwise: bilateral sets on curved surfaces reach 0.75 only with many times the darts)")
      ->check(CLI::Range(0.05, 0.95));
  c->add_option("--normal-scale", a->normal_scale,
                "radius of the normal field's smoothing, in sample spacings")
      ->capture_default_str()
      ->check(CLI::Range(0.05, 10.0));
  c->add_option("--refine", a->refine,
                "longest edge of the refined mesh the normal field is interpolated on, in sample "
                "spacings")
      ->capture_default_str()
      ->check(CLI::Range(0.05, 4.0));
  c->add_option(
      "-o,--output", a->output,
      "samples to write: .ply (positions and normals) or .csv ('-': standard output, PLY)");
  c->add_flag("--ascii", a->ascii, "write PLY files as ASCII instead of binary");
  c->add_option("--png", a->png, "a render of the samples on the shaded surface (.png)");
  c->add_option("--png-reconstruction", a->png_reconstruction,
                "a render of the reconstructed surface (.png)");
  c->add_option("--view", a->view, "render view: AZIMUTH,ELEVATION in degrees")
      ->capture_default_str();
  c->add_option("--png-size", a->png_size, "render size in pixels (square)")
      ->capture_default_str()
      ->check(CLI::Range(64, 8192));
  c->add_option("--reconstruct", a->reconstruct,
                "a surface reconstructed from the samples (CGAL advancing front, which "
                "interpolates them): .off or .ply");
  c->add_flag("--evaluate", a->evaluate,
              "measure the symmetric Hausdorff distance between the reconstruction and the input "
              "surface (both at area 1): the report's hausdorff");
  c->add_option("--hausdorff-tolerance", a->hausdorff_tolerance,
                "--evaluate: the Hausdorff distance is proven within this of the truth (at area "
                "1; the report's hausdorff_error is the bound reached)")
      ->capture_default_str()
      ->check(CLI::Range(1e-9, 1.0));
  c->add_option("--report", a->report, "JSON report to write ('-': standard output)");
  a->limits.add_to(*c);
  c->add_option("--threads", a->threads, kThreadsHelp)->capture_default_str();
  c->callback([a, c] { run(*a, *c); });
}

}  // namespace bbn::cli
