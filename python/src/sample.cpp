// bbn.sample (issue 17): `bbn sample` from Python. The keyword arguments are checked here as the
// CLI checks its options (tools/bbn/sample.cpp check(), with the keyword named instead of the
// option), then the CLI's own run (tools/bbn/sample_job.hpp) makes the samples and the report
// with the GIL released: the same samples and report keys as the CLI for the same options.
#include <fmt/format.h>

#include <cmath>

#include "args.hpp"
#include "arrays.hpp"
#include "bbn/core/conflict.hpp"
#include "bbn/core/error.hpp"
#include "bindings.hpp"
#include "sample_job.hpp"
#include "sample_set.hpp"

namespace bbn::python {

namespace {

// An option left at its default has no effect to complain about; one set to another value where
// it has none is refused, as the CLI refuses it ("--iterations has no effect without --relax").
void no_effect_unless(bool changed, const char* name, bool has_effect, const std::string& why) {
  if (changed && !has_effect) throw py::value_error(fmt::format("{} has no effect {}", name, why));
}

void require_range(double v, double lo, double hi, const char* name) {
  if (!(v >= lo && v <= hi))
    throw py::value_error(fmt::format("{} must be in [{}, {}], got {}", name, lo, hi, v));
}

py::object sample(const py::object& n_arg, const py::object& domain, const py::object& feature,
                  const py::object& sigma_v, const py::object& seed,
                  const py::object& importance_arg, const std::string& conflict,
                  const py::object& relax_arg, int iterations, const py::object& threads_arg,
                  const py::object& radius_arg, double rho_target, double max_radius_ratio,
                  bool maximal_flag, const py::object& maximal_target_arg,
                  double maximal_resolution, int resolution, double max_samples,
                  const py::object& anisotropy_arg, double anisotropy_ratio,
                  const py::object& sigma_v_map_arg) {
  cli::SampleArgs a;
  // The importance: None, darkness | brightness, a grey array, or an image path.
  std::optional<Raster> importance;
  if (py::isinstance<py::array>(importance_arg)) {
    importance = as_raster(importance_arg, "importance", 1);
    a.importance = "array";
  } else if (py::isinstance<py::str>(importance_arg) &&
             (importance_arg.cast<std::string>() == "darkness" ||
              importance_arg.cast<std::string>() == "brightness")) {
    a.importance = importance_arg.cast<std::string>();
  } else if (!importance_arg.is_none()) {
    a.importance = as_path(importance_arg, "importance");
  }
  const bool darkness = a.importance == "darkness" || a.importance == "brightness";
  const DomainSpec spec = as_domain(domain, feature, resolution, darkness);
  a.domain = spec.args;
  const bool is_image = spec.from_array() || a.domain.domain.rfind("image:", 0) == 0;
  if (darkness && !is_image)
    throw py::value_error(
        "importance='darkness'|'brightness' needs an image domain (an image path or array)");
  a.sigma_v = as_sigma_v(sigma_v);
  a.seed = as_seed(seed);
  a.conflict = conflict;
  parse_conflict_rule(a.conflict.c_str());
  a.relax = as_string(relax_arg, "relax");
  const bool relax = !a.relax.empty();
  if (relax) parse_relaxation_method(a.relax);
  a.iterations = iterations;
  require_range(iterations, 1, 100000, "iterations");
  a.threads = as_threads(threads_arg);
  a.radius = as_number(radius_arg, "radius", 0);
  if (!radius_arg.is_none() && !(a.radius > 0))
    throw py::value_error(
        fmt::format("radius must be a positive conflict radius (lifted units), got {}", a.radius));
  a.rho_target = rho_target;
  require_range(rho_target, 0.05, 0.95, "rho_target");
  a.max_ratio = max_radius_ratio;
  require_range(max_radius_ratio, 1, 64, "max_radius_ratio");
  a.maximal_resolution = maximal_resolution;
  require_range(maximal_resolution, 1.0 / 1024, 1, "maximal_resolution");
  a.limits.max_samples = max_samples;
  require_range(max_samples, 1, 1e12, "max_samples");
  a.maximal = maximal_flag;
  a.maximal_target = as_int(maximal_target_arg, "maximal_target", 0);
  const bool maximal = maximal_flag || !maximal_target_arg.is_none();
  const cli::SampleArgs defaults;
  if (maximal) {
    if (!n_arg.is_none())
      throw py::value_error(
          "maximal makes n an output: give radius or maximal_target, not n (n=None)");
    if (relax)
      throw py::value_error(
          "maximal is not with relax: relaxation moves the samples, and the set is no longer "
          "maximal");
    if (!maximal_target_arg.is_none()) {
      if (a.maximal_target <= 0)
        throw py::value_error(fmt::format("maximal_target must be a positive sample count, got {}",
                                          a.maximal_target));
      a.limits.check(a.maximal_target, "maximal_target");
      if (!radius_arg.is_none())
        throw py::value_error("maximal_target sets the radius: give radius or maximal_target");
    } else if (radius_arg.is_none()) {
      throw py::value_error(
          "maximal needs radius=R or maximal_target=N (the count is an output; n=None)");
    }
  } else {
    if (n_arg.is_none())
      throw py::value_error("n is required (the sample count), unless maximal or maximal_target");
    a.n = (long long)as_count(as_int(n_arg, "n", 0), "n");
    a.limits.check(a.n, "n");
  }
  no_effect_unless(maximal_resolution != defaults.maximal_resolution, "maximal_resolution", maximal,
                   "without maximal or maximal_target");
  const bool adaptive = !a.importance.empty();
  no_effect_unless(iterations != defaults.iterations, "iterations", relax,
                   "without relax='lloyd'|'ccvt'");
  no_effect_unless(a.conflict != defaults.conflict, "conflict", adaptive,
                   "without importance: with one radius every rule is the same");
  no_effect_unless(max_radius_ratio != defaults.max_ratio, "max_radius_ratio", adaptive,
                   "without importance");
  no_effect_unless(rho_target != defaults.rho_target, "rho_target",
                   radius_arg.is_none() && !maximal,
                   maximal ? "with maximal (a maximal set's density is its own)"
                           : "with radius (it sets r itself)");
  // Anisotropy and σv maps: the CLI's specs, their form checked now (files are read later).
  for (const auto& [arg, name] :
       {std::pair{&anisotropy_arg, "anisotropy"}, std::pair{&sigma_v_map_arg, "sigma_v_map"}})
    if (py::isinstance<py::str>(*arg) && arg->cast<std::string>().empty())
      throw py::value_error(fmt::format("{} is empty: give a spec, or None", name));
  a.anisotropy.spec = as_string(anisotropy_arg, "anisotropy");
  a.anisotropy.max_ratio = anisotropy_ratio;
  require_range(anisotropy_ratio, 1, 1000, "anisotropy_ratio");
  a.anisotropy.input_path();  // InputError for a bad spec
  no_effect_unless(anisotropy_ratio != defaults.anisotropy.max_ratio, "anisotropy_ratio",
                   a.anisotropy.spec.rfind("structure", 0) == 0,
                   "without anisotropy='structure[:SIGMA]'");
  a.sigma_v_map.spec = as_string(sigma_v_map_arg, "sigma_v_map");
  a.sigma_v_map.input_path();
  if (a.sigma_v_map.given()) {
    if (relax) throw py::value_error("sigma_v_map does not work with relax yet");
    if (a.anisotropy.given())
      throw py::value_error("sigma_v_map does not combine with anisotropy yet");
    if (a.sigma_v == "inf")
      throw py::value_error("sigma_v_map needs a finite sigma_v (it multiplies it)");
  }
  const bool analytic = !is_image && !a.domain.feature.empty() && a.domain.feature != "none";
  no_effect_unless(resolution != defaults.domain.resolution, "resolution",
                   analytic || (relax && !is_image),
                   "here: it sets the raster of an analytic feature='step'|'ramp'|'circle' (or "
                   "the dense grid of relax on a plain square or torus)");

  cli::SampleImages images;
  images.grey = spec.grey ? &*spec.grey : nullptr;
  images.importance = importance ? &*importance : nullptr;
  images.importance_name = "importance array";
  cli::SampleOutcome out;
  {
    py::gil_scoped_release release;
    const auto limit = cli::limit_threads(a.threads);
    const cli::LoadedDomain d = spec.load();
    out = cli::run_sample_job(a, d, true, images);
  }
  // The CLI's warnings (a saturated domain) are RuntimeWarnings; its notes stay in .notes.
  for (const auto& note : out.notes)
    if (note.rfind("warning: ", 0) == 0 &&
        PyErr_WarnEx(PyExc_RuntimeWarning, note.c_str() + 9, 1) < 0)
      throw py::error_already_set();
  py::object report = to_python(out.report);
  return make_sample_set(std::move(out.samples), std::move(report), std::move(out.notes));
}

}  // namespace

void register_sample(py::module_& m) {
  register_sample_set(m);
  const cli::SampleArgs d;
  m.def("sample", &sample, py::arg("n") = py::none(), py::kw_only(), py::arg("domain") = "square",
        py::arg("feature") = py::none(), py::arg("sigma_v") = 9.0, py::arg("seed") = 1,
        py::arg("importance") = py::none(), py::arg("conflict") = d.conflict,
        py::arg("relax") = py::none(), py::arg("iterations") = d.iterations,
        py::arg("threads") = py::none(), py::arg("radius") = py::none(),
        py::arg("rho_target") = d.rho_target, py::arg("max_radius_ratio") = d.max_ratio,
        py::arg("maximal") = false, py::arg("maximal_target") = py::none(),
        py::arg("maximal_resolution") = d.maximal_resolution,
        py::arg("resolution") = d.domain.resolution, py::arg("max_samples") = d.limits.max_samples,
        py::arg("anisotropy") = py::none(), py::arg("anisotropy_ratio") = d.anisotropy.max_ratio,
        py::arg("sigma_v_map") = py::none(),
        R"doc(
Bilateral dart throwing: exactly n samples on a domain (`bbn sample`).

The same samples as `bbn sample` with the same options and seed (byte for byte in its CSV), and
the same report keys; the work runs in C++ with the GIL released.

Arguments:
    n: the sample count (None only with maximal or maximal_target, where the count is an output).
    domain: "square" (the unit square), "torus" (periodic), an image path (str or os.PathLike;
        "image:PATH" as the CLI spells it) or an image array (H, W) or (H, W, 3), uint8 (the
        same floats as the CLI reading a PNG of it), uint16, or float32/float64 in [0, 1].
    feature: step|ramp|circle on square/torus (default none), grey|rgb on an image (default
        grey).
    sigma_v: the feature weight σv, a positive number, math.inf or "inf" (plain blue noise).
    seed: 0 to 2**64 - 1.
    importance: None, "darkness" or "brightness" of the image, a grey array on the domain's
        pixel grid, or a grey image path: an adaptive radius r(s).
    conflict: adaptive conflict rule mean|min|max.
    relax: None, "lloyd" or "ccvt" (bilateral relaxation after dart throwing, Section 4.2),
        for `iterations` iterations.
    threads: None (all cores) or a count.
    radius: the conflict radius in lifted units (default: from n and rho_target).
    rho_target: the ρ the radius derived from n aims at, in [0.05, 0.95].
    max_radius_ratio: adaptive, the largest r(s) / smallest, in [1, 64].
    maximal, maximal_target, maximal_resolution: maximal sampling (grow the set until no sample
        fits; give radius, or maximal_target for about that many samples).
    resolution: the raster of an analytic feature field (or of relax's dense grid).
    max_samples: the largest count accepted (about 320 bytes of memory a sample).
    anisotropy: None or the CLI's --anisotropy spec: structure[:SIGMA], constant:K[:DEG],
        rotating:K or a PFM/TIFF file of J's a, b, c (anisotropic sampling, Li et al. 2010);
        anisotropy_ratio: structure's largest stretch, in [1, 1000].
    sigma_v_map: None or the CLI's --sigma-v-map spec (constant:M, halves:A:B, ramp:A:B or a
        map file): sigma_v(x) = sigma_v * m(x).

Returns a bbn.SampleSet (positions, features, radius, report).
Raises ValueError for bad input (the CLI's message), TypeError for a wrong type or dtype; a
saturated domain is a RuntimeWarning (the CLI's warning); the CLI's notes (radius reduced, a
maximal count off its target) are in the result's .notes.
)doc");
}

}  // namespace bbn::python
