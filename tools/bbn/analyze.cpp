// bbn analyze: quality measures of point sets: ρ (spatial and bilateral), the Fourier power
// spectrum, the differential domain analysis (uniform, adaptive, bilateral), their radial means
// and anisotropy, and the pictures (see docs/ARCHITECTURE.md, "Analysis"). Samples on a surface
// (.ply: x y z [nx ny nz], as bbn mesh writes them) get the spatial ρ in R³ over the surface's
// area and, with normals, the bilateral ρ in the lifted R⁶ over A_M; with --surface (the surface
// they were drawn on) also the DDA on the surface (analysis/dda_surface.hpp), uniform or bilateral.
// The spectrum and the overview are planar measures and are refused for them. What the Python
// module shares with it (checks, spectrum, DDA options, report keys): analyze_job.hpp.
#include <fmt/format.h>

#include <cctype>
#include <chrono>
#include <cmath>
#include <optional>
#include <sstream>

#include "analysis_surface.hpp"
#include "analyze_job.hpp"
#include "anisotropy_args.hpp"
#include "bbn/analysis/coverage.hpp"
#include "bbn/analysis/dda.hpp"
#include "bbn/analysis/dda_surface.hpp"
#include "bbn/analysis/spacing.hpp"
#include "bbn/analysis/spectrum.hpp"
#include "bbn/core/error.hpp"
#include "bbn/io/file.hpp"
#include "bbn/io/geometry.hpp"
#include "bbn/io/image.hpp"
#include "bbn/io/output.hpp"
#include "bbn/io/plot.hpp"
#include "bbn/io/points_csv.hpp"
#include "common.hpp"
#include "pictures.hpp"

namespace bbn::cli {

namespace {
struct AnalyzeArgs {
  std::vector<std::string> inputs;
  DomainArgs domain;
  AnisotropyArgs anisotropy;  // --anisotropy SPEC: the field of --dda-variant anisotropic
  std::string sigma_v = "9", report;
  std::string spectrum_png, dda_png, radial_csv, overview_png;
  int frequencies = 0;  // 0: default_frequencies(N)
  std::string spectrum_method = "auto", dda_variant = "auto";
  double dda_range = 4.0;
  int dda_resolution = 161;
  int threads = 0;
  double coverage = 0;               // --coverage R: the conflict radius of the coverage check
  double area = 1, lifted_area = 0;  // surface samples (.ply): A and A_M (0: not given)
  std::string surface;               // surface samples: the surface they lie on ("" = none)
};

bool is_ply(const std::string& path) {
  if (path.size() < 4) return false;
  std::string ext = path.substr(path.size() - 4);
  for (char& ch : ext) ch = char(std::tolower(static_cast<unsigned char>(ch)));
  return ext == ".ply";
}

// True when the inputs are surface samples (.ply), false for points.csv; a mix is refused.
bool surface_inputs(const AnalyzeArgs& a) {
  std::size_t ply = 0;
  for (const auto& p : a.inputs) ply += is_ply(p);
  if (ply != 0 && ply != a.inputs.size())
    throw InputError(
        "bbn analyze takes either planar points (.csv) or surface samples (.ply), not both in one "
        "run: analyze them separately");
  return ply != 0;
}

// The surface-only options and the planar-only ones, checked before anything is read. Returns the
// metric: σv = ∞ when no --lifted-area was given and --sigma-v was left at its default (the
// spatial ρ only, and the report says so with sigma_v "inf").
BilateralMetric check_surface(const AnalyzeArgs& a, const CLI::App& c, bool surface) {
  no_effect_unless(c, "--area", surface, "for planar points (.csv): the domain gives the area");
  no_effect_unless(c, "--lifted-area", surface,
                   "for planar points (.csv): the domain gives the lifted area");
  no_effect_unless(c, "--surface", surface,
                   "for planar points (.csv): it names the surface of samples in R³ (.ply)");
  BilateralMetric metric{1.0, parse_sigma_v(a.sigma_v)};
  no_effect_unless(c, "--anisotropy", !surface,
                   "for surface samples (.ply): the anisotropic DDA is planar");
  if (!surface) return metric;
  const bool on_surface = !a.surface.empty();
  for (const char* opt : {"--spectrum", "--overview", "--coverage"})
    if (c.count(opt))
      throw InputError(fmt::format(
          "{} is a planar measure: the .ply inputs are samples on a surface in R³ (ρ, and the "
          "DDA with --surface, are measured on surfaces); drop {}",
          opt, opt));
  for (const char* opt : {"--dda", "--radial"})
    if (c.count(opt) && !on_surface)
      throw InputError(fmt::format(
          "{} on surface samples (.ply) needs the surface they lie on: pass --surface MESH (the "
          "file bbn mesh sampled, or plane|sine1|sine2|cube)",
          opt));
  for (const char* opt : {"--domain", "--feature", "--resolution", "--max-pixels", "--downscale"})
    no_effect_unless(c, opt, false,
                     "for surface samples (.ply): their domain is the surface, of area --area");
  if (on_surface) {
    no_effect_unless(c, "--area", false,
                     "with --surface: the surface gives the area (1, in its unit-area frame)");
    no_effect_unless(c, "--lifted-area", false,
                     "with --surface: the surface gives the lifted area A_M");
    if (a.dda_variant == "adaptive")
      throw InputError(
          "--dda-variant adaptive is not available on surfaces: use uniform or bilateral");
    return metric;
  }
  if (!(std::isfinite(a.area) && a.area > 0))
    throw InputError(fmt::format(
        "--area must be a positive surface area (1 for bbn mesh's unit-area output), got {}",
        a.area));
  if (c.count("--lifted-area") && !(std::isfinite(a.lifted_area) && a.lifted_area > 0))
    throw InputError(
        fmt::format("--lifted-area must be a positive lifted area A_M (bbn mesh's report prints "
                    "lifted_area), got {}",
                    a.lifted_area));
  if (c.count("--lifted-area") && metric.spatial_only())
    throw InputError(
        "--lifted-area has no effect with --sigma-v inf: it is the area of the bilateral ρ; give "
        "the --sigma-v the samples were made with");
  if (!c.count("--lifted-area") && !metric.spatial_only()) {
    if (c.count("--sigma-v"))
      throw InputError(fmt::format(
          "the bilateral ρ on a surface (--sigma-v {}) needs its lifted area: pass --lifted-area "
          "A_M (bbn mesh's report prints lifted_area), or --sigma-v inf for the spatial ρ only",
          a.sigma_v));
    metric = BilateralMetric::spatial();
  }
  return metric;
}

// Surface samples from a PLY point file: positions x y z and, when present, the normals as the
// feature (Section 6.2).
SampleSet read_surface_samples(const std::string& path) {
  io::Geometry g = io::read_geometry(path);
  if (g.kind != io::GeometryKind::PointCloud)
    throw InputError(fmt::format(
        "'{}' is a mesh of {} triangle{}, not a sample file: bbn analyze reads the points bbn "
        "mesh writes (vertices x y z nx ny nz, no faces)",
        path, g.mesh.triangle_count(), g.mesh.triangle_count() == 1 ? "" : "s"));
  SampleSet s(3, g.cloud.has_normals() ? 3 : 0);
  s.positions = std::move(g.cloud.positions);
  s.features = std::move(g.cloud.normals);
  return s;
}

// The coverage of the set for the uniform radius R (analysis/coverage.hpp), default probes. A
// file's per-sample radii are not used: analyze has no importance map to give the probes' r(x).
// Points without features are measured spatially, as their ρ is (add_spacing).
void add_coverage(nlohmann::json& report, const SampleSet& s, const LoadedDomain& d,
                  const BilateralMetric& metric, double radius) {
  SampleSet uniform;
  if (s.adaptive()) uniform = s, uniform.radius.clear();
  CoverageOptions o;
  o.radius = radius;
  const CoverageReport c = coverage(d.domain, s.adaptive() ? uniform : s,
                                    s.feature_dim == 0 ? BilateralMetric::spatial() : metric, o);
  report["coverage_radius"] = radius;
  report["maximal_gap"] = c.max_gap;
  report["maximal_gap_ratio"] = c.max_gap_ratio;
  report["coverage"] = c.coverage;
  report["coverage_probes"] = c.probes;
}

// The files a run writes, named before the work starts.
struct AnalyzeOutputs {
  bool spectrum = false, dda = false;
  std::string radial_spectrum, radial_dda;  // CSV paths ("" = none)
  std::string plots_spectrum, plots_dda;    // stems of the _mean / _anisotropy PNGs ("" = none)
};

AnalyzeOutputs plan_outputs(const AnalyzeArgs& a, const CLI::App& c, io::OutputSet& out) {
  AnalyzeOutputs o;
  o.dda = !a.dda_png.empty();
  o.spectrum =
      !a.spectrum_png.empty() || (!o.dda && (!a.radial_csv.empty() || !a.overview_png.empty()));
  no_effect_unless(c, "--frequencies", o.spectrum,
                   "without a spectrum (--spectrum, or --radial/--overview without --dda)");
  no_effect_unless(c, "--spectrum-method", o.spectrum,
                   "without a spectrum (--spectrum, or --radial/--overview without --dda)");
  for (const char* opt : {"--dda-variant", "--dda-range", "--dda-resolution"})
    no_effect_unless(c, opt, o.dda, "without --dda");
  parse_spectrum_method(a.spectrum_method);
  if (c.count("--coverage") && !(std::isfinite(a.coverage) && a.coverage > 0))
    throw InputError(fmt::format(
        "--coverage must be a positive conflict radius r (lifted units, as the sampler's report "
        "prints radius), got {}",
        a.coverage));
  if (a.dda_variant != "auto" && parse_dda_variant(a.dda_variant) == DdaVariant::Bilateral &&
      std::isinf(parse_sigma_v(a.sigma_v)))
    throw InputError(
        "--dda-variant bilateral needs a finite --sigma-v (σv = ∞ is the uniform DDA)");
  // --anisotropy is the field of the anisotropic DDA (auto picks it when the field is given).
  const bool anisotropic =
      a.dda_variant == "anisotropic" || (a.dda_variant == "auto" && a.anisotropy.given());
  if (o.dda && anisotropic && !a.anisotropy.given())
    throw InputError("--dda-variant anisotropic needs --anisotropy SPEC (the field J̇)");
  a.anisotropy.check(c);
  if (a.anisotropy.given())
    no_effect_unless(c, "--anisotropy", o.dda && anisotropic,
                     "without --dda and --dda-variant anisotropic (or auto)");
  out.add_input(a.anisotropy.input_path());
  if (a.frequencies < 0)
    throw InputError(
        fmt::format("--frequencies must be 0 (from N) or more, got {}", a.frequencies));
  for (const auto& p : a.inputs) out.add_input(p);
  out.add_input(a.domain.image_path());
  if (!a.surface.empty() && !is_analytic_surface_name(a.surface)) out.add_input(a.surface);
  if (!a.spectrum_png.empty()) out.plan(a.spectrum_png, io::Format::Png, "--spectrum");
  if (o.dda) out.plan(a.dda_png, io::Format::Png, "--dda");
  if (!a.radial_csv.empty()) {
    const bool to_stdout = a.radial_csv == "-";
    if (to_stdout && o.spectrum && o.dda)
      throw InputError(
          "--radial -: with both --spectrum and --dda there are two radial tables; name a file");
    const std::string stem = to_stdout ? std::string() : io::stem_path(a.radial_csv);
    // The spectrum's table is --radial itself; the DDA's is --radial too, or STEM_dda.csv when
    // there is a spectrum as well. Plots beside them (not with "-").
    if (o.spectrum) o.radial_spectrum = a.radial_csv, o.plots_spectrum = stem;
    if (o.dda) {
      o.radial_dda = o.spectrum ? stem + "_dda.csv" : a.radial_csv;
      o.plots_dda = to_stdout ? std::string() : o.spectrum ? stem + "_dda" : stem;
    }
    for (const auto* csv : {&o.radial_spectrum, &o.radial_dda})
      if (!csv->empty()) out.plan(*csv, io::Format::Csv, "--radial");
    for (const auto* st : {&o.plots_spectrum, &o.plots_dda})
      if (!st->empty())
        for (const char* suffix : {"_mean.png", "_anisotropy.png"})
          out.plan(*st + suffix, io::Format::Png, "--radial");
  }
  if (!a.overview_png.empty()) out.plan(a.overview_png, io::Format::Png, "--overview");
  if (!a.report.empty()) out.plan(a.report, io::Format::Json, "--report");
  return o;
}

void run(const AnalyzeArgs& a, const CLI::App& c) {
  const bool surface = surface_inputs(a);
  const BilateralMetric metric = check_surface(a, c, surface);
  if (!surface) a.domain.check(c);
  io::OutputSet out;
  const AnalyzeOutputs plan = plan_outputs(a, c, out);
  if (validate_only()) return;
  const auto limit = limit_threads(a.threads);
  const auto t0 = std::chrono::steady_clock::now();
  const LoadedDomain d = surface ? LoadedDomain{} : load_domain(a.domain);
  AnisotropyArgs aniso = a.anisotropy;
  aniso.resolution = a.domain.resolution;
  const std::optional<AnisotropyField> field =
      surface ? std::optional<AnisotropyField>() : aniso.load(d);
  nlohmann::json files = nlohmann::json::array();
  std::vector<SampleSet> sets;
  std::optional<AnalysisSurface> surf;  // --surface, prepared for the first file's N
  std::size_t total = 0;
  for (const auto& path : a.inputs) {
    if (surface) {
      SampleSet s = read_surface_samples(path);
      if (s.size() < 2) throw InputError(fmt::format("'{}' has fewer than 2 points", path));
      double area = a.area, lifted_area = a.lifted_area;
      if (!a.surface.empty()) {
        if (!surf) surf = load_analysis_surface(a.surface, s.size(), metric);
        to_unit_frame(*surf, s, path);
        area = 1, lifted_area = surf->lifted_area;
      }
      nlohmann::json j;
      j["file"] = path;
      j["n"] = s.size();
      add_surface_points_spacing(j, s, area, lifted_area, metric, path);
      files.push_back(j);
      total += s.size();
      sets.push_back(std::move(s));
      continue;
    }
    SampleSet s = io::read_points(path);
    check_planar_points(s, d, metric, path);
    nlohmann::json j;
    j["file"] = path;
    j["n"] = s.size();
    add_spacing(j, s, d, metric);
    if (c.count("--coverage")) add_coverage(j, s, d, metric, a.coverage);
    files.push_back(j);
    total += s.size();
    sets.push_back(std::move(s));
  }
  nlohmann::json j = files.size() == 1 ? files[0] : nlohmann::json::object();
  if (files.size() > 1) {
    double rho = 0, rs = 0, nn = 0;
    for (auto& f : files)
      rho += f["rho"].get<double>(), rs += f["rho_spatial"].get<double>(),
          nn += f["rho_mean_nn"].get<double>();
    j["n"] = total;
    j["rho"] = rho / double(files.size());
    j["rho_spatial"] = rs / double(files.size());
    j["rho_mean_nn"] = nn / double(files.size());
    if (c.count("--coverage")) {  // the worst file
      double gap = 0, ratio = 0, cov = 1;
      for (auto& f : files)
        gap = std::max(gap, f["maximal_gap"].get<double>()),
        ratio = std::max(ratio, f["maximal_gap_ratio"].get<double>()),
        cov = std::min(cov, f["coverage"].get<double>());
      j["coverage_radius"] = a.coverage;
      j["maximal_gap"] = gap;
      j["maximal_gap_ratio"] = ratio;
      j["coverage"] = cov;
      j["coverage_probes"] = files[0]["coverage_probes"];
    }
  }

  const bool want_dda = plan.dda, want_spectrum = plan.spectrum;
  const int M = int(sets.size());
  std::optional<PowerSpectrum> spec;
  std::optional<RadialProfile> spec_radial;
  if (want_spectrum) {
    PlanarSpectrum ps = planar_spectrum(sets, d, a.frequencies, a.spectrum_method, j);
    spec = std::move(ps.spectrum);
    spec_radial = std::move(ps.radial);
    if (!a.spectrum_png.empty())
      out.put(a.spectrum_png, io::Format::Png, io::encode_png(spectrum_picture(*spec)));
    if (!plan.radial_spectrum.empty())
      out.put(plan.radial_spectrum, io::Format::Csv, radial_csv("frequency", *spec_radial, 1));
    if (!plan.plots_spectrum.empty()) {
      auto [m, an] = radial_plots(*spec_radial, 1, "frequency", "power spectrum",
                                  -10 * std::log10(double(M)), 480, 320);
      out.put(plan.plots_spectrum + "_mean.png", io::Format::Png, io::encode_png(m));
      out.put(plan.plots_spectrum + "_anisotropy.png", io::Format::Png, io::encode_png(an));
    }
  }
  std::optional<DdaResult> dd;
  std::optional<RadialProfile> dda_radial;
  if (want_dda) {
    const DdaOptions o =
        dda_options(a.dda_variant, metric, field ? &*field : nullptr, surf || d.domain.has_raster(),
                    sets[0].adaptive(), a.dda_range, a.dda_resolution);
    dd = surf ? dda_surface(sets, surf->dense, o) : dda(sets, d.domain, o);
    dda_radial = radial_profile(*dd);
    add_dda_keys(j, *dd, *dda_radial);
    if (field) j["anisotropy"] = anisotropy_json(a.anisotropy, *field);
    out.put(a.dda_png, io::Format::Png, io::encode_png(dda_picture(*dd)));
    if (!plan.radial_dda.empty())
      out.put(plan.radial_dda, io::Format::Csv, radial_csv("distance", *dda_radial, 0));
    if (!plan.plots_dda.empty()) {
      auto [m, an] = radial_plots(*dda_radial, 0, "distance (spacings)", "DDA", 0, 480, 320);
      out.put(plan.plots_dda + "_mean.png", io::Format::Png, io::encode_png(m));
      out.put(plan.plots_dda + "_anisotropy.png", io::Format::Png, io::encode_png(an));
    }
  }
  if (!a.overview_png.empty()) {
    const int S = 360;
    const std::string sv = metric.spatial_only() ? "inf" : fmt::format("{:g}", metric.sigma_v);
    std::vector<Raster> rows;
    const Raster pts = io::scatter_plot(sets[0].positions.data(), sets[0].size(), d.domain.width(),
                                        d.domain.height(), S, sets[0].size() > 8000 ? 0.6 : 0.9);
    const std::string title =
        fmt::format("{}  N = {}  sigma_v = {}  rho = {:.3f}  rho spatial = {:.3f}{}", a.inputs[0],
                    sets[0].size(), sv, j["rho"].get<double>(), j["rho_spatial"].get<double>(),
                    M > 1 ? fmt::format("  ({} sets)", M) : std::string());
    bool first_row = true;
    auto add_row = [&](const Raster& pic, const RadialProfile& r, std::size_t first,
                       const std::string& axis, const std::string& what, double floor_db,
                       const std::string& caption) {
      auto [m, an] = radial_plots(r, first, axis, what, floor_db, 400, S);
      std::vector<io::Panel> panels;
      if (first_row) {
        panels.push_back({pts, "points"});
      } else {
        Raster note = io::canvas(pts.width, pts.height);
        io::draw_text(note, 8, pts.height / 2 - 20, fmt::format("DDA: {}", to_string(dd->variant)),
                      io::kBlack, 2);
        io::draw_text(note, 8, pts.height / 2 + 4,
                      fmt::format("E(lambda) = {:.3f}", dd->mean_eigenvalue));
        io::draw_text(note, 8, pts.height / 2 + 18,
                      fmt::format("spacing s0 = {:.4g}", dd->spacing));
        panels.push_back({note, ""});
      }
      panels.push_back({fit(pic, S), caption});
      panels.push_back({m, ""});
      panels.push_back({an, ""});
      rows.push_back(io::side_by_side(panels, first_row ? title : std::string()));
      first_row = false;
    };
    if (spec)
      add_row(spectrum_picture(*spec), *spec_radial, 1, "frequency", "spectrum",
              -10 * std::log10(double(M)),
              fmt::format("power spectrum ({}x{}, sqrt)", spec->power.size, spec->power.size));
    if (dd)
      add_row(dda_picture(*dd), *dda_radial, 0, "distance (spacings)", "DDA", 0,
              fmt::format("DDA {} (+-{:g} spacings)", to_string(dd->variant), a.dda_range));
    out.put(a.overview_png, io::Format::Png, io::encode_png(io::stacked(rows)));
  }

  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  j["files"] = files;
  add_run_keys(j, "analyze", total, secs, metric, nullptr, thread_count());
  if (surface) {
    j["domain"] = "surface";
    bool normals = true;
    for (const auto& s : sets) normals = normals && s.feature_dim == 3;
    j["feature"] = normals ? "normal" : "none";
    j["area"] = surf ? 1.0 : a.area;
    j["lifted_area"] = metric.spatial_only()
                           ? nlohmann::json()
                           : nlohmann::json(surf ? surf->lifted_area : a.lifted_area);
    if (surf) j["surface"] = surf->name, j["surface_dense_points"] = surf->dense_points;
  } else {
    j["domain"] = d.kind;
    j["feature"] = d.feature;
    a.domain.add_fit_keys(j, d.feature);
  }
  if (!a.report.empty()) out.put(a.report, io::Format::Json, report_bytes(j));
  out.commit();
  if (out.uses_stdout()) return;
  std::printf("rho %.4f  rho_spatial %.4f  rho_mean_nn %.4f  (%zu points)\n",
              j["rho"].get<double>(), j["rho_spatial"].get<double>(),
              j["rho_mean_nn"].get<double>(), total);
  if (spec)
    std::printf("spectrum %dx%d (%s): peak at frequency %s, mean anisotropy %.2f dB\n",
                spec->power.size, spec->power.size, to_string(spec->method).c_str(),
                j["radial_peak_frequency"].dump().c_str(), mean_anisotropy_db(*spec_radial, 1));
  if (j.contains("coverage"))
    std::printf("coverage %.6f  maximal_gap %.6g  maximal_gap_ratio %.4f  (r %g, %s probes)\n",
                j["coverage"].get<double>(), j["maximal_gap"].get<double>(),
                j["maximal_gap_ratio"].get<double>(), a.coverage,
                j["coverage_probes"].dump().c_str());
  if (dd)
    std::printf("dda %s: peak at %s spacings, mean anisotropy %.2f dB, E(lambda) %.3f\n",
                to_string(dd->variant).c_str(), j["dda_radial_peak_distance"].dump().c_str(),
                mean_anisotropy_db(*dda_radial, 0.5), dd->mean_eigenvalue);
}
}  // namespace

void register_analyze(CLI::App& app) {
  auto a = std::make_shared<AnalyzeArgs>();
  auto* c = app.add_subcommand(
      "analyze", "Measure point sets: ρ, Fourier spectrum, DDA, radial mean and anisotropy");
  c->footer(
      "Examples:\n"
      "  bbn analyze step.csv --domain square --feature step --sigma-v 9 --report r.json\n"
      "  bbn analyze a.csv b.csv --spectrum s.png --radial r.csv --overview o.png\n"
      "  bbn analyze pts.csv --domain image:data/camera.png --sigma-v 9 --dda d.png --overview "
      "o.png\n"
      "  bbn analyze samples.ply --sigma-v 9 --lifted-area 1.37 --report r.json\n"
      "  bbn analyze pts.csv --domain torus --sigma-v inf --coverage 0.005 --report r.json\n"
      "  bbn analyze samples.ply --surface mesh.off --dda d.png --radial r.csv\n"
      "ρ = d_min / d_max, d_max = √(2A/(√3 N)); A is the lifted area A_M for the bilateral ρ.\n"
      "--coverage R: probes on a jittered lattice R/8 apart, lifted like the samples; maximal_gap\n"
      "is the largest distance from a probe to its nearest sample, coverage the fraction of "
      "probes\n"
      "closer than R to one (1 for a maximal set of radius R).\n"
      "Surface samples (.ply, x y z [nx ny nz]): ρ in R³ over --area (default 1: bbn mesh's\n"
      "unit-area output) and, with normals and a finite --sigma-v, the bilateral ρ in the lifted\n"
      "R⁶ over --lifted-area A_M (required then; the sampler's report prints lifted_area). With\n"
      "--surface (the mesh, cloud or analytic surface bbn mesh sampled) the samples are mapped to\n"
      "its unit-area frame, area and A_M come from it, and --dda/--radial give the DDA on the\n"
      "surface (bilateral for a finite --sigma-v, else uniform). The spectrum and --overview are\n"
      "planar only.\n"
      "--radial r.csv also writes r_mean.png and r_anisotropy.png; with both --spectrum and --dda\n"
      "the DDA's go to r_dda.csv, r_dda_mean.png, r_dda_anisotropy.png.");
  c->add_option("points", a->inputs,
                "points.csv files (spectra and DDAs are averaged), or surface samples .ply")
      ->required();
  a->domain.add_to(*c, false);
  a->anisotropy.add_to(*c);
  c->add_option("--sigma-v", a->sigma_v, "feature weight σv of the bilateral ρ and DDA")
      ->capture_default_str();
  c->add_option("--spectrum", a->spectrum_png,
                "power spectrum picture (PNG, sqrt scale, DC marked)");
  c->add_option("--dda", a->dda_png, "DDA picture (PNG, linear 0..2, zero difference marked)");
  c->add_option("--radial", a->radial_csv,
                "radial mean and anisotropy (CSV, plus PNG plots; '-': the CSV on standard "
                "output, no plots)");
  c->add_option("--overview", a->overview_png,
                "one-page overview (PNG): points, spectrum/DDA, plots");
  c->add_option("--frequencies", a->frequencies, "spectrum size F (even; 0 = from N)")
      ->capture_default_str();
  c->add_option("--spectrum-method", a->spectrum_method, "auto|exact|gridded")
      ->capture_default_str();
  c->add_option("--dda-variant", a->dda_variant,
                "auto|uniform|adaptive|bilateral|anisotropic (auto: anisotropic with --anisotropy, "
                "else bilateral for a finite σv on an image or a --surface)")
      ->capture_default_str();
  c->add_option("--dda-range", a->dda_range, "DDA window half-width, in spacings")
      ->capture_default_str();
  c->add_option("--dda-resolution", a->dda_resolution, "DDA bins per side (odd)")
      ->capture_default_str();
  c->add_option("--coverage", a->coverage,
                "coverage for the conflict radius R (lifted units, uniform: per-sample radii are "
                "not used): maximal_gap, coverage on probes R/8 apart");
  c->add_option("--area", a->area, "surface samples (.ply): the surface's area A")
      ->capture_default_str();
  c->add_option("--lifted-area", a->lifted_area,
                "surface samples (.ply): the lifted area A_M of the bilateral ρ (bbn mesh's "
                "report: lifted_area)");
  c->add_option("--surface", a->surface,
                "surface samples (.ply): the surface they lie on (mesh .off .ply .obj, point cloud "
                ".ply .xyz .pwn, or plane|sine1|sine2|cube), for the DDA on the surface");
  c->add_option("--report", a->report, "JSON report to write ('-': standard output)");
  c->add_option("--threads", a->threads, kThreadsHelp)->capture_default_str();
  c->callback([a, c] { run(*a, *c); });
}

}  // namespace bbn::cli
