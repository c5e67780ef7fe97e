#include "sample_job.hpp"

#include <fmt/format.h>
#include <fmt/printf.h>

#include <algorithm>
#include <cmath>
#include <optional>

#include "bbn/analysis/coverage.hpp"
#include "bbn/core/error.hpp"
#include "bbn/io/image.hpp"
#include "bbn/io/points_csv.hpp"

namespace bbn::cli {

namespace {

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

// The importance map of an adaptive run: the domain image's darkness or brightness, or a grey
// image on the domain's pixel grid.
Raster load_importance(const SampleArgs& a, const LoadedDomain& d, const SampleImages& images) {
  if (!d.domain.has_raster())
    throw InputError("--importance needs a domain with a pixel grid (an image or a feature field)");
  Raster importance;
  if (a.importance == "darkness" || a.importance == "brightness") {
    if (d.kind != "image")
      throw InputError("--importance darkness|brightness needs an image domain");
    importance = images.grey
                     ? *images.grey
                     : io::load_image(d.path, io::ImageChannels::Grey, a.domain.image.limits());
    for (float& v : importance.data) v = a.importance == "darkness" ? 1.f - v : v;
    return importance;
  }
  importance = images.importance
                   ? *images.importance
                   : io::load_image(a.importance, io::ImageChannels::Grey, a.domain.image.limits());
  const std::string name = images.importance ? images.importance_name : a.importance;
  if (importance.width != d.domain.raster_width() || importance.height != d.domain.raster_height())
    throw InputError(fmt::format("importance image '{}' is {}×{}, the domain's grid {}×{}", name,
                                 importance.width, importance.height, d.domain.raster_width(),
                                 d.domain.raster_height()));
  return importance;
}

}  // namespace

SampleOutcome run_sample_job(const SampleArgs& a, const LoadedDomain& d, bool want_report,
                             const SampleImages& images) {
  SampleOutcome outcome;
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
    importance = load_importance(a, d, images);
    o.importance = &importance;
  }
  const auto bar = [&](const char* label) {
    return images.progress ? progress_bar(label) : ProgressCallback();
  };
  DartThrowingResult r;
  if (a.init.empty()) {
    o.progress = bar("sampling");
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
    ro.progress = bar("relaxing");
    relaxed = relax(dense, r.samples, ro);
    end_progress();
    r.samples = relaxed.samples;
  }
  if (r.saturated)
    outcome.notes.push_back(
        fmt::sprintf("warning: the domain saturated at radius %g: %zu of %lld samples placed",
                     r.radius, r.samples.size(), a.n));
  if (o.maximal_target > 0) {
    const double err =
        std::abs(double(r.samples.size()) - double(o.maximal_target)) / double(o.maximal_target);
    if (err > o.maximal_tolerance)
      outcome.notes.push_back(fmt::sprintf(
          "note: the maximal set closest to %zu samples in %d runs has %zu (%.2g %% off, more "
          "than the %.2g %% tolerance)",
          o.maximal_target, r.maximal_runs, r.samples.size(), 100 * err,
          100 * o.maximal_tolerance));
  }
  if (r.restarts > 0)
    outcome.notes.push_back(fmt::sprintf(
        "note: the domain saturated; radius reduced %d time(s) to %g", r.restarts, r.radius));
  if (want_report) {
    nlohmann::json& j = outcome.report;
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
  }
  outcome.samples = std::move(r.samples);
  return outcome;
}

}  // namespace bbn::cli
