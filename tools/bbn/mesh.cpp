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
#include "mesh_args.hpp"
#include "mesh_job.hpp"

namespace bbn::cli {

namespace {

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
  check_mesh_values(a);
  const SurfaceMethod method = parse_surface_method(a.method);
  const bool compare = !a.compare.empty();
  if (compare) {
    parse_method_list(a.compare_methods);
    no_effect_unless(c, "--method", false, "with --compare (give --methods)");
    for (const char* o : {"-o", "--png", "--png-reconstruction", "--reconstruct"})
      if (c.count(o) > 0)
        throw InputError(fmt::format(
            "{} writes one method's result: with --compare give only the sheet and --report", o));
    no_effect_unless(c, "--evaluate", false, "with --compare (the sheet always evaluates)");
  } else {
    no_effect_unless(c, "--methods", false, "without --compare");
    no_effect_unless(c, "--panel", false, "without --compare");
  }
  const bool iterates = compare || method == SurfaceMethod::Ccvt ||
                        method == SurfaceMethod::Lloyd || method == SurfaceMethod::OztireliAscent;
  no_effect_unless(c, "--iterations", iterates,
                   "with --method dart or oztireli-subsample (it counts relaxation and gradient "
                   "ascent iterations)");
  no_effect_unless(c, "--kernel-scale",
                   compare || method == SurfaceMethod::OztireliSubsample ||
                       method == SurfaceMethod::OztireliAscent,
                   "without an Öztireli method");
  no_effect_unless(c, "--dense-points", compare || method != SurfaceMethod::Dart,
                   "with --method dart (dart throwing samples the surface itself)");
  parse_view(a.view);
  if (a.output.empty() && a.png.empty() && a.reconstruct.empty() && a.report.empty() &&
      a.png_reconstruction.empty() && !compare)
    throw InputError(
        "nothing to write: give -o samples.ply, --png, --reconstruct, --report or --compare");
  no_effect_unless(c, "--ascii", !a.output.empty() || !a.reconstruct.empty(),
                   "without -o or --reconstruct (it selects ASCII PLY)");
  no_effect_unless(c, "--view", !a.png.empty() || !a.png_reconstruction.empty() || compare,
                   "without --png, --png-reconstruction or --compare");
  no_effect_unless(c, "--hausdorff-tolerance", a.evaluate || compare,
                   "without --evaluate or --compare");
  no_effect_unless(c, "--png-size", !a.png.empty() || !a.png_reconstruction.empty(),
                   "without --png or --png-reconstruction (--compare: --panel)");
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
  if (compare)
    out.plan(a.compare, output_format(a.compare, "--compare", {io::Format::Png}, ".png"),
             "--compare");
}

}  // namespace

void check_mesh_values(const MeshArgs& a) {
  if (a.n <= 0) throw InputError(fmt::format("-n must be a positive sample count, got {}", a.n));
  a.limits.check(a.n, "-n");
  parse_surface_method(a.method);
  if (a.iterations < 1)
    throw InputError(fmt::format("--iterations must be at least 1, got {}", a.iterations));
  if (a.dense_points < 0 || a.dense_points > 100000000)
    throw InputError(
        fmt::format("--dense-points must be 0 (automatic) to 10^8, got {}", a.dense_points));
  if (a.dense_points > 0 && a.dense_points < a.n)
    throw InputError(fmt::format("--dense-points {} is fewer than the {} samples asked for",
                                 a.dense_points, a.n));
  parse_sigma_v(a.sigma_v);
  parse_seed(a.seed);
  const auto range = [](double v, double lo, double hi, const char* option) {
    if (!(v >= lo && v <= hi))
      throw InputError(fmt::format("{} must be in [{}, {}], got {}", option, lo, hi, v));
  };
  if (a.rho_target != 0) range(a.rho_target, 0.05, 0.95, "--rho-target");  // 0: by σv
  range(a.normal_scale, 0.05, 10.0, "--normal-scale");
  range(a.refine, 0.05, 4.0, "--refine");
  range(a.kernel_scale, 0.05, 4.0, "--kernel-scale");
}

namespace {

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

}  // namespace

void add_input_keys(nlohmann::json& j, const MeshArgs& a, const LoadedSurface& ls) {
  const SurfaceDomain& d = ls.domain;
  j["domain"] = a.surface.empty() ? (ls.cloud ? "point_cloud" : "mesh") : "analytic";
  if (!a.surface.empty()) {
    j["surface"] = a.surface;
    j["resolution"] = a.resolution;
  } else {
    j["input"] = a.input;
  }
  j["feature"] = "normal";
  j["area"] = 1.0;
  j["triangles"] = d.input_triangles();
  j["input_points"] = d.input_points();
  j["pieces"] = d.piece_count();
  j["normals_estimated"] = d.normals_estimated();
  j["scale"] = d.frame().scale;
  j["load_seconds"] = ls.load_seconds;
  j["prepare_seconds"] = ls.prepare_seconds;
}

nlohmann::json mesh_report(const MeshArgs& a, const LoadedSurface& ls,
                           const SurfaceSamplingOptions& so, const SurfaceSamplingResult& r) {
  nlohmann::json j;
  add_run_keys(j, "mesh", r.samples.size(), r.seconds, so.metric, nlohmann::json(so.seed),
               thread_count());
  add_input_keys(j, a, ls);
  j["n_requested"] = a.n;
  add_method_keys(j, r);
  add_surface_spacing(j, r.samples, so.metric, r.lifted_area, r.radius);
  j["hausdorff"] = nullptr;
  j["hausdorff_interior"] = nullptr;
  return j;
}

SurfaceInput surface_input(const MeshArgs& a) {
  return {a.input, a.surface, a.resolution, a.normal_scale, a.refine};
}

SurfaceSamplingOptions sampling_options(const MeshArgs& a, SurfaceMethod method) {
  SurfaceSamplingOptions o;
  o.method = method;
  o.count = std::size_t(a.n);
  o.metric = BilateralMetric{1.0, parse_sigma_v(a.sigma_v)};
  o.seed = parse_seed(a.seed);
  o.rho_target = a.rho_target;
  o.iterations = a.iterations;
  o.dense_points = std::size_t(a.dense_points);
  o.kernel_scale = a.kernel_scale;
  return o;
}

namespace {

void run(const MeshArgs& a, const CLI::App& c) {
  io::OutputSet out;
  check(a, c, out);
  if (validate_only()) return;
  const auto limit = limit_threads(a.threads);
  if (!a.compare.empty()) return run_compare(a, out);
  const LoadedSurface ls = load_surface(surface_input(a), a.n);
  const SurfaceDomain& d = ls.domain;
  SurfaceSamplingOptions so = sampling_options(a, parse_surface_method(a.method));
  so.progress = progress_bar(a.method == "dart" ? "sampling" : a.method);
  const SurfaceSamplingResult r = sample_surface(d, so);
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
    recon = reconstruct_samples(r.samples);
    recon_seconds = seconds_since(t);
  }
  Evaluation e;
  if (a.evaluate)
    e = evaluate_reconstruction(recon, reference_surface(ls), a.hausdorff_tolerance, double(a.n));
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
    if (ls.cloud && recon.empty()) recon = reconstruct_samples(r.samples);
    out.put(a.png, io::Format::Png,
            render_surface_png(ls.cloud ? recon : d.surface(), r.samples.positions.data(), n, view),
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
    nlohmann::json j = mesh_report(a, ls, so, r);
    if (need_recon) {
      j["reconstruction_triangles"] = recon.triangle_count();
      j["reconstruction_seconds"] = recon_seconds;
    }
    if (a.evaluate) {
      add_hausdorff_keys(j, e, true);
      j["evaluate_seconds"] = e.seconds;
      j["evaluate_interior_seconds"] =
          e.margin > 0 ? nlohmann::json(e.interior_seconds) : nlohmann::json(nullptr);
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
      "  bbn mesh --surface sine2 -n 6500 --method ccvt -o relaxed.ply --report r.json\n"
      "  bbn mesh bunny.off -n 5000 --compare sheet.png --report compare.json\n"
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
  c->add_option("--method", a->method,
                "sampling method: dart (bilateral dart throwing), ccvt or lloyd (bilateral "
                "relaxation of the dart-throwing set over dense surface points), "
                "oztireli-subsample or oztireli-ascent (the baselines of Öztireli et al. 2010: "
                "randomized linear scan of the dense points, gradient ascent of their measure "
                "from the dart-throwing set)")
      ->capture_default_str();
  c->add_option("--iterations", a->iterations,
                "ccvt, lloyd, oztireli-ascent: iterations (the paper runs 10)")
      ->capture_default_str();
  c->add_option("--dense-points", a->dense_points,
                "relaxation and Öztireli methods on a mesh: dense points spread over the lifted "
                "surface (0: 20 per sample, at least 50000; a point cloud's are its points)")
      ->capture_default_str();
  c->add_option("--kernel-scale", a->kernel_scale,
                "oztireli-*: the Gaussian kernel's width h as a fraction of our conflict radius r "
                "for N (h_p = h·σp, h_n = h·σv)")
      ->capture_default_str()
      ->check(CLI::Range(0.05, 4.0));
  c->add_option("--compare", a->compare,
                "run several methods on the input and write one sheet (.png): per method the "
                "samples, their DDA, its radial mean and anisotropy, the reconstruction, with ρ, "
                "H and anisotropy under each (the layout of Figures 5-7)");
  c->add_option("--methods", a->compare_methods, "--compare: the methods, comma-separated")
      ->capture_default_str();
  c->add_option("--panel", a->panel, "--compare: panel size in pixels")
      ->capture_default_str()
      ->check(CLI::Range(64, 4096));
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
              "surface (both at area 1): the report's hausdorff. An open input (a height field, "
              "a mesh with a boundary) also gets the interior distance hausdorff_interior: "
              "points of either surface within hausdorff_interior_margin = 2 sample spacings "
              "(2·√(2/(√3·N))) of the input's boundary left out, so that the border strip the "
              "samples do not reach does not dominate (null for a closed input)");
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
