// bbn sample: bilateral dart throwing on a domain, written as points.csv (the run itself:
// sample_job.hpp, shared with the Python module).
#include <fmt/format.h>

#include <cmath>
#include <cstdio>

#include "bbn/core/error.hpp"
#include "bbn/io/points_csv.hpp"
#include "sample_job.hpp"

namespace bbn::cli {

namespace {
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

void run(const SampleArgs& a, const CLI::App& c) {
  io::OutputSet out;
  check(a, c, out);
  if (validate_only()) return;
  const auto limit = limit_threads(a.threads);
  const LoadedDomain d = load_domain(a.domain);
  const SampleOutcome s = run_sample_job(
      a, d, !a.report.empty(),
      {.grey = nullptr, .importance = nullptr, .importance_name = {}, .progress = true});
  for (const auto& note : s.notes) std::fprintf(stderr, "bbn: %s\n", note.c_str());
  out.put(a.output, io::Format::Csv, io::format_points(s.samples));
  if (!a.report.empty()) out.put(a.report, io::Format::Json, report_bytes(s.report));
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
