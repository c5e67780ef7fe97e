// bbn sample: bilateral dart throwing on a domain, written as points.csv.
#include <fmt/format.h>

#include <cmath>
#include <optional>

#include "anisotropy_args.hpp"
#include "bbn/analysis/coverage.hpp"
#include "bbn/core/error.hpp"
#include "bbn/io/image.hpp"
#include "bbn/io/points_csv.hpp"
#include "bbn/synthesis/dart_throwing.hpp"
#include "bbn/synthesis/relaxation.hpp"
#include "common.hpp"
#include "sigma_v_map_args.hpp"

namespace bbn::cli {

namespace {
struct SampleArgs {
  DomainArgs domain;
  long long n = 0;
  std::string sigma_v = "9";
  std::string seed = "1";
  std::string output, report, conflict = "mean", importance;
  double radius = 0, rho_target = 0.75, max_ratio = 8;
  int threads = 0;
  std::string relax, init;  // --relax lloyd|ccvt, --init points.csv
  double relocate_below = RelaxationOptions{}.relocate_below;  // --relocate-below
  double relocate_first = RelaxationOptions{}.relocate_first;  // --relocate-first
  int iterations = 10;
  SampleLimitArgs limits;
  AnisotropyArgs anisotropy;  // --anisotropy, --anisotropy-ratio
  SigmaVMapArgs sigma_v_map;  // --sigma-v-map
  bool maximal = false;       // --maximal
  long long maximal_target = 0;
  double maximal_resolution = DartThrowingOptions{}.maximal_resolution;
};

// Everything that can be said about the command line before reading a file.
void check(const SampleArgs& a, const CLI::App& c, io::OutputSet& out) {
  const bool importance_image =
      !a.importance.empty() && a.importance != "darkness" && a.importance != "brightness";
  a.domain.check(c, !a.relax.empty(), importance_image);
  if ((a.importance == "darkness" || a.importance == "brightness") && a.domain.image_path().empty())
    throw InputError(
        "--importance darkness|brightness needs an image domain (--domain image:PATH)");
  const bool init = !a.init.empty(), relax = !a.relax.empty();
  const bool maximal = a.maximal || c.count("--maximal-target");
  if (maximal) {
    if (c.count("-n"))
      throw InputError("--maximal makes N an output: give --radius or --maximal-target, not -n");
    if (init || relax)
      throw InputError(
          "--maximal is not with --init or --relax: relaxation moves the samples, and the set "
          "is no longer maximal");
    if (c.count("--maximal-target")) {
      if (a.maximal_target <= 0)
        throw InputError(fmt::format("--maximal-target must be a positive sample count, got {}",
                                     a.maximal_target));
      a.limits.check(a.maximal_target, "--maximal-target");
      if (c.count("--radius"))
        throw InputError("--maximal-target sets the radius: give --radius or --maximal-target");
    } else if (!(a.radius > 0)) {
      throw InputError("--maximal needs --radius R or --maximal-target N (the count is an output)");
    }
  }
  no_effect_unless(c, "--maximal-resolution", maximal, "without --maximal or --maximal-target");
  if (init) {
    if (!relax) throw InputError("--init needs --relax lloyd|ccvt (it relaxes the given points)");
    if (c.count("-n"))
      throw InputError("-n has no effect with --init: the points file sets the count");
  } else if (!maximal) {
    if (!c.count("-n")) throw InputError("-n is required (or --init points.csv with --relax)");
    if (a.n <= 0) throw InputError(fmt::format("-n must be a positive sample count, got {}", a.n));
    a.limits.check(a.n, "-n");
  }
  if (relax) parse_relaxation_method(a.relax);
  parse_sigma_v(a.sigma_v);
  parse_seed(a.seed);
  parse_conflict_rule(a.conflict.c_str());
  const bool adaptive = !a.importance.empty();
  // Relocation rounds run in Lloyd with σv = inf, one radius and 50+ iterations (relaxation.hpp).
  const bool rounds = a.relax == "lloyd" && std::isinf(parse_sigma_v(a.sigma_v)) &&
                      a.importance.empty() && a.iterations >= 50;
  no_effect_unless(c, "--iterations", relax, "without --relax lloyd|ccvt");
  for (const char* opt : {"--relocate-below", "--relocate-first"})
    no_effect_unless(c, opt, rounds,
                     "here: relocation rounds run in --relax lloyd with --sigma-v inf, no "
                     "--importance and --iterations 50 or more");
  no_effect_unless(c, "--conflict", adaptive,
                   "without --importance: with one radius every rule is the same");
  no_effect_unless(c, "--max-radius-ratio", adaptive, "without --importance");
  no_effect_unless(c, "--seed", !init, "with --init: relaxation draws no random numbers");
  no_effect_unless(c, "--radius", !init, "with --init: no darts are thrown");
  no_effect_unless(c, "--rho-target", !init && !c.count("--radius") && !maximal,
                   init      ? "with --init: no darts are thrown"
                   : maximal ? "with --maximal (a maximal set's density is its own)"
                             : "with --radius (it sets r itself)");
  out.add_input(a.domain.image_path());
  if (adaptive && a.importance != "darkness" && a.importance != "brightness")
    out.add_input(a.importance);
  a.anisotropy.check(c);
  out.add_input(a.anisotropy.input_path());
  a.sigma_v_map.check(c);
  if (a.sigma_v_map.given()) {
    if (relax) throw InputError("--sigma-v-map does not work with --relax yet");
    if (a.anisotropy.given())
      throw InputError("--sigma-v-map does not combine with --anisotropy yet");
    if (std::isinf(parse_sigma_v(a.sigma_v)))
      throw InputError("--sigma-v-map needs a finite --sigma-v (it multiplies it)");
  }
  out.add_input(a.sigma_v_map.input_path());
  out.add_input(a.init);
  out.plan(a.output, io::Format::Csv, "-o");
  if (!a.report.empty()) out.plan(a.report, io::Format::Json, "--report");
}

// The maximal keys of the report: the run's resolution and gap samples, and the gap and coverage
// measured independently of the sampler (analysis/coverage.hpp).
void add_maximal(nlohmann::json& j, const PlanarDomain& domain, const DartThrowingOptions& o,
                 const DartThrowingResult& r) {
  j["maximal"] = true;
  j["maximal_resolution"] = r.maximal_resolution;
  j["gap_samples"] = r.gap_samples;
  if (o.maximal_target > 0) {
    j["maximal_target"] = o.maximal_target;
    j["maximal_runs"] = r.maximal_runs;
  }
  CoverageOptions co;
  co.radius = r.radius, co.conflict = o.conflict;
  // Adaptive: r(x) at a probe is the radius a dart in its pixel gets (evaluate_samples at the
  // pixel centres, once).
  std::vector<double> rpix;
  if (o.importance) {
    DartThrowingOptions eo = o;
    eo.radius = r.radius;
    eo.maximal = false, eo.maximal_target = 0;  // evaluated as a run at the final radius would
    eo.target_count = 1;
    const int w = domain.raster_width(), h = domain.raster_height();
    const double ps = domain.pixel_size();
    std::vector<double> centres(2 * std::size_t(w) * h);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        centres[2 * (std::size_t(y) * w + x)] = (x + 0.5) * ps;
        centres[2 * (std::size_t(y) * w + x) + 1] = (y + 0.5) * ps;
      }
    rpix = evaluate_samples(domain, eo, centres).radius;
    co.probe_radius = [&rpix, w, h, ps](double x, double y) {
      const int i = std::clamp(int(x / ps), 0, w - 1), k = std::clamp(int(y / ps), 0, h - 1);
      return rpix[std::size_t(k) * w + i];
    };
  }
  const CoverageReport cov = coverage(domain, r.samples, o.metric, co);
  j["maximal_gap"] = cov.max_gap;
  j["maximal_gap_ratio"] = cov.max_gap_ratio;
  j["coverage"] = cov.coverage;
}

void run(const SampleArgs& a, const CLI::App& c) {
  io::OutputSet out;
  check(a, c, out);
  if (validate_only()) return;
  const auto limit = limit_threads(a.threads);
  const LoadedDomain d = load_domain(a.domain);
  AnisotropyArgs aniso = a.anisotropy;
  aniso.resolution = a.domain.resolution;
  const std::optional<AnisotropyField> field = aniso.load(d);
  DartThrowingOptions o;
  o.target_count = std::size_t(std::max(0LL, a.n));
  o.metric = BilateralMetric{1.0, parse_sigma_v(a.sigma_v)};
  o.seed = parse_seed(a.seed);
  o.radius = a.radius;
  o.rho_target = a.rho_target;
  o.conflict = parse_conflict_rule(a.conflict.c_str());
  o.max_radius_ratio = a.max_ratio;
  if (field) o.anisotropy = &*field;
  const std::optional<SigmaVMap> svmap = a.sigma_v_map.load(d.domain, a.domain.image.limits());
  if (svmap) o.sigma_v_map = &*svmap;
  o.maximal = a.maximal;
  o.maximal_target = std::size_t(std::max(0LL, a.maximal_target));
  o.maximal_resolution = a.maximal_resolution;
  const bool maximal = o.maximal || o.maximal_target > 0;
  Raster importance;
  if (!a.importance.empty()) {
    if (!d.domain.has_raster())
      throw InputError(
          "--importance needs a domain with a pixel grid (an image or a feature field)");
    if (a.importance == "darkness" || a.importance == "brightness") {
      if (d.kind != "image")
        throw InputError("--importance darkness|brightness needs an image domain");
      importance = io::load_image(d.path, io::ImageChannels::Grey, a.domain.image.limits());
      for (float& v : importance.data) v = a.importance == "darkness" ? 1.f - v : v;
    } else {
      importance = io::load_image(a.importance, io::ImageChannels::Grey, a.domain.image.limits());
      if (importance.width != d.domain.raster_width() ||
          importance.height != d.domain.raster_height())
        throw InputError(fmt::format("importance image '{}' is {}×{}, the domain's grid {}×{}",
                                     a.importance, importance.width, importance.height,
                                     d.domain.raster_width(), d.domain.raster_height()));
    }
    o.importance = &importance;
  }
  DartThrowingResult r;
  if (a.init.empty()) {
    o.progress = progress_bar("sampling");
    r = throw_darts(d.domain, o);
    end_progress();
  } else {
    r.samples = io::read_points(a.init);
    a.limits.check((long long)r.samples.size(), "the --init points' count");
    if (r.samples.position_dim != 2)
      throw InputError(fmt::format("'{}': only 2-D points can be relaxed", a.init));
  }
  // Bilateral relaxation (Section 4.2) of the dart throwing, or of the given --init points.
  RelaxationResult relaxed;
  if (!a.relax.empty()) {
    RelaxationOptions ro;
    ro.method = parse_relaxation_method(a.relax);
    ro.iterations = a.iterations;
    ro.relocate_below = a.relocate_below;
    ro.relocate_first = a.relocate_first;
    DiscreteDomainOptions dd{.metric = o.metric,
                             .importance = o.importance,
                             .max_radius_ratio = a.max_ratio,
                             .anisotropy = o.anisotropy};
    const DiscreteDomain dense =
        d.domain.has_raster() ? DiscreteDomain::from_planar(d.domain, dd)
                              : DiscreteDomain::grid(a.domain.resolution, a.domain.resolution,
                                                     d.domain.toroidal(), dd);
    ro.progress = progress_bar("relaxing");
    relaxed = relax(dense, r.samples, ro);
    end_progress();
    r.samples = relaxed.samples;
  }
  if (r.saturated)
    std::fprintf(stderr,
                 "bbn: warning: the domain saturated at radius %g: %zu of %lld samples placed\n",
                 r.radius, r.samples.size(), a.n);
  if (o.maximal_target > 0) {
    const double err =
        std::abs(double(r.samples.size()) - double(o.maximal_target)) / double(o.maximal_target);
    if (err > o.maximal_tolerance)
      std::fprintf(stderr,
                   "bbn: note: the maximal set closest to %zu samples in %d runs has %zu (%.2g %% "
                   "off, more than the %.2g %% tolerance)\n",
                   o.maximal_target, r.maximal_runs, r.samples.size(), 100 * err,
                   100 * o.maximal_tolerance);
  }
  if (r.restarts > 0)
    std::fprintf(stderr, "bbn: note: the domain saturated; radius reduced %d time(s) to %g\n",
                 r.restarts, r.radius);
  out.put(a.output, io::Format::Csv, io::format_points(r.samples));
  if (!a.report.empty()) {
    nlohmann::json j;
    add_run_keys(j, "sample", r.samples.size(), r.seconds, o.metric,
                 a.init.empty() ? nlohmann::json(o.seed) : nlohmann::json(), r.threads);
    j["domain"] = d.kind;
    if (!d.path.empty()) j["image"] = d.path;
    j["feature"] = d.feature;
    a.domain.add_fit_keys(j, d.feature);
    if (field) j["anisotropy"] = anisotropy_json(a.anisotropy, *field);
    if (svmap) j["sigma_v_map"] = sigma_v_map_json(a.sigma_v_map, *svmap);
    if (a.init.empty()) {
      j["n_requested"] = a.n;
      j["radius"] = r.radius;
      j["conflict"] = to_string(o.conflict);
      j["adaptive"] = o.importance != nullptr;
      j["lifted_area"] = r.lifted_area;
      j["weighted_area"] = r.weighted_area;
      j["attempts"] = r.attempts;
      j["rounds"] = r.rounds;
      j["restarts"] = r.restarts;
      j["saturated"] = r.saturated;
      if (maximal) add_maximal(j, d.domain, o, r);
    }
    j["peak_memory_mib"] = peak_memory_mib();
    // A σv map: ρ and the conflict count of a scalar σv would not be the run's; the spatial ρ.
    add_spacing(j, r.samples, d, svmap ? BilateralMetric::spatial() : o.metric);
    if (a.relax.empty() && !svmap)
      j["conflicts"] = count_conflicts(r.samples, o.metric, r.radius, o.conflict, d.periodicity());
    if (!a.relax.empty()) add_relaxation(j, a.relax, a.init, relaxed);
    out.put(a.report, io::Format::Json, report_bytes(j));
  }
  out.commit();
}
}  // namespace

void register_sample(CLI::App& app) {
  auto a = std::make_shared<SampleArgs>();
  auto* c = app.add_subcommand("sample", "Bilateral dart throwing: exactly N samples on a domain");
  c->footer(
      "Examples:\n"
      "  bbn sample --domain torus -n 100000 --sigma-v inf -o torus.csv\n"
      "  bbn sample --domain square --feature step -n 20000 --sigma-v 9 -o step.csv --report "
      "r.json\n"
      "  bbn sample --domain image:data/camera.png -n 50000 -o camera.csv\n"
      "  bbn sample --domain image:data/camera.png -n 4000 --relax ccvt --iterations 10 -o c.csv\n"
      "  bbn sample --domain torus -n 20000 --anisotropy constant:3:30 -o stretched.csv\n"
      "  bbn sample --domain torus --sigma-v inf --maximal-target 20000 -o maximal.csv\n"
      "  bbn sample --domain image:data/camera.png -n 20000 --anisotropy structure:3 "
      "--anisotropy-ratio 3 -o edges.csv\n"
      "  bbn sample --domain image:data/camera.png -n 20000 --sigma-v-map halves:0.5:inf -o "
      "half.csv\n"
      "Output: points.csv with columns x,y,v0[,v1,v2][,radius] in normalised coordinates\n"
      "(unit area, origin top-left, y down).");
  a->domain.add_to(*c, true);
  c->add_option("-n,--count", a->n,
                "number of samples N (required unless --init, --maximal or --maximal-target)");
  c->add_option("--sigma-v", a->sigma_v, "feature weight σv (a positive number, or inf)")
      ->capture_default_str();
  c->add_option("--seed", a->seed,
                "random seed, 0 to 2^64 - 1 (same seed and input: same output, byte for byte)")
      ->capture_default_str();
  c->add_option("-o,--output", a->output, "points.csv to write ('-': standard output)")->required();
  c->add_option("--report", a->report, "JSON report to write ('-': standard output)");
  c->add_option("--radius", a->radius, "conflict radius r in lifted units (default: from N)");
  c->add_flag("--maximal", a->maximal,
              "maximal sampling: grow the set until no sample fits anywhere on M (within the "
              "resolution); the count is an output, so give --radius (not -n) or "
              "--maximal-target");
  c->add_option("--maximal-target", a->maximal_target,
                "maximal sampling with the radius chosen so that the set has about this many "
                "samples (within 1 %; implies --maximal)");
  c->add_option("--maximal-resolution", a->maximal_resolution,
                "maximal: the resolution of the final gap pass, a fraction of r")
      ->capture_default_str()
      ->check(CLI::Range(1.0 / 1024, 1.0));
  c->add_option("--rho-target", a->rho_target, "ρ the radius derived from N aims at")
      ->capture_default_str()
      ->check(CLI::Range(0.05, 0.95));
  c->add_option("--importance", a->importance,
                "adaptive radius r(s) from darkness|brightness of the image, or a grey image on "
                "the domain's pixel grid");
  c->add_option("--conflict", a->conflict, "adaptive conflict rule: mean|min|max")
      ->capture_default_str();
  c->add_option("--max-radius-ratio", a->max_ratio, "adaptive: largest r(s) / smallest")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 64.0));
  c->add_option("--relax", a->relax,
                "then relax: lloyd|ccvt (bilateral Lloyd or CCVT, Section 4.2)");
  c->add_option("--iterations", a->iterations, "relaxation iterations")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  c->add_option(
       "--relocate-below", a->relocate_below,
       "Lloyd with --sigma-v inf, 50+ iterations, no --importance: seven times, at 30, "
       "40, ..., 90 % of the iterations, move one site of every pair closer than a threshold × "
       "the hexagonal spacing into the deepest hole, out of the lattice defects that hold "
       "Lloyd's closest pairs; this is the last round's threshold (0 = plain Lloyd)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 0.95));
  c->add_option("--relocate-first", a->relocate_first,
                "the first relocation round's threshold (the rounds between interpolate; "
                "e.g. 0.88 with --relocate-below 0.8: 0.1 % lower energy, about the same ρ)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 0.95));
  c->add_option("--init", a->init,
                "relax these points.csv instead of dart throwing (needs --relax)");
  a->anisotropy.add_to(*c);
  a->sigma_v_map.add_to(*c);
  a->limits.add_to(*c);
  c->add_option("--threads", a->threads, kThreadsHelp)->capture_default_str();
  c->callback([a, c] { run(*a, *c); });
}

}  // namespace bbn::cli
