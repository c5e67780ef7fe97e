// bbn.rho, bbn.spectrum, bbn.radial, bbn.dda (issue 17): `bbn analyze` from Python, on NumPy
// arrays or bbn.SampleSet objects. The measures, the options bbn analyze derives (spectrum size,
// extent, DDA variant) and the report keys come from tools/bbn/analyze_job.hpp and add_spacing,
// the code the CLI runs; the GIL is released while they run.
#include <fmt/format.h>
#include <pybind11/numpy.h>

#include <cmath>
#include <limits>

#include "analyze_job.hpp"
#include "args.hpp"
#include "arrays.hpp"
#include "bindings.hpp"
#include "sample_set.hpp"

namespace bbn::python {

namespace {

struct PySpectrum {
  PowerSpectrum spectrum;
  py::object report;  ///< the bbn analyze keys: spectrum_frequencies, spectrum_method, ...
};
struct PyDda {
  DdaResult dda;
  py::object report;  ///< dda_variant, dda_spacing, dda_mean_eigenvalue, dda_pairs, ...
};

// One point set, or a list or tuple of them (spectra and DDAs are averaged, as bbn analyze
// averages those of several files).
std::vector<SampleSet> as_point_sets(const py::handle& points, const py::handle& features) {
  if (py::isinstance<py::list>(points) || py::isinstance<py::tuple>(points)) {
    if (!features.is_none())
      throw py::value_error(
          "features must be None with a list of point sets: pass bbn.SampleSet objects");
    std::vector<SampleSet> sets;
    for (const py::handle& p : points) sets.push_back(as_points(p, py::none()));
    if (sets.empty()) throw py::value_error("points is an empty list: at least one set needed");
    return sets;
  }
  std::vector<SampleSet> sets;
  sets.push_back(as_points(points, features));
  return sets;
}

// The sets checked against their domain (bbn analyze's checks, "points" for a file's name).
void check_sets(const std::vector<SampleSet>& sets, const cli::LoadedDomain& d,
                const BilateralMetric& metric) {
  for (std::size_t i = 0; i < sets.size(); ++i)
    cli::check_planar_points(
        sets[i], d, metric,
        sets.size() == 1 ? std::string("points") : fmt::format("points[{}]", i));
}

// A copy of a centred grid as a (size, size) array, row = y.
py::array grid(const CentredGrid& g) {
  std::vector<double> v = g.values;
  return to_numpy(std::move(v), std::size_t(g.size));
}

// The radial table bbn analyze writes with --radial: annuli from `first` on (1 for a spectrum:
// DC is left out; 0 for a DDA).
py::tuple radial_arrays(const RadialProfile& r, std::size_t first) {
  const auto from = [&](const std::vector<double>& v) {
    return to_numpy(
        std::vector<double>(v.begin() + std::ptrdiff_t(std::min(first, v.size())), v.end()), 0);
  };
  return py::make_tuple(from(r.radius), from(r.mean), from(r.anisotropy_db));
}

// Surface samples (N, 3), with normals (N, 3) or none: bbn analyze's ρ of a .ply file without
// --surface (area default 1, the unit area of bbn mesh's output; the bilateral ρ needs A_M).
py::dict surface_rho(const py::object& points, const py::object& features,
                     const BilateralMetric& metric, bool sigma_v_given, const py::object& area_arg,
                     const py::object& lifted_area_arg, int threads) {
  const SampleSet s = from_arrays(points, features, py::none(), 2, "points", 3, 3);
  const double area = as_number(area_arg, "area", 1);
  if (!(area > 0))
    throw py::value_error(fmt::format(
        "area must be a positive surface area (1 for bbn mesh's unit-area output), got {}", area));
  const double lifted_area = as_number(lifted_area_arg, "lifted_area", 0);
  if (!lifted_area_arg.is_none() && !(lifted_area > 0))
    throw py::value_error(fmt::format(
        "lifted_area must be a positive lifted area A_M (bbn mesh's report prints lifted_area), "
        "got {}",
        lifted_area));
  if (!lifted_area_arg.is_none() && metric.spatial_only())
    throw py::value_error(
        "lifted_area has no effect with sigma_v=math.inf: it is the area of the bilateral ρ; give "
        "the sigma_v the samples were made with");
  BilateralMetric m = metric;
  if (lifted_area_arg.is_none() && !metric.spatial_only()) {
    if (sigma_v_given)
      throw py::value_error(
          "the bilateral ρ on a surface needs its lifted area: pass lifted_area=A_M (bbn mesh's "
          "report prints lifted_area), or sigma_v=math.inf for the spatial ρ only");
    m = BilateralMetric::spatial();
  }
  nlohmann::json j;
  {
    py::gil_scoped_release release;
    const auto limit = cli::limit_threads(threads);
    j["n"] = s.size();
    cli::add_surface_points_spacing(j, s, area, lifted_area, m, "points");
    j["sigma_v"] = cli::sigma_json(m.sigma_v);
    j["domain"] = "surface";
    j["feature"] = s.feature_dim == 3 ? "normal" : "none";
    j["area"] = area;
    j["lifted_area"] = m.spatial_only() ? nlohmann::json() : nlohmann::json(lifted_area);
  }
  return to_python(j);
}

py::dict rho(const py::object& points, const py::object& features, const py::object& sigma_v,
             const py::object& domain, const py::object& feature, const py::object& area_arg,
             const py::object& lifted_area_arg, int resolution, const py::object& threads) {
  const BilateralMetric metric{1.0, cli::parse_sigma_v(as_sigma_v(sigma_v))};
  if (py::isinstance<py::array>(points)) {
    const py::array a = py::reinterpret_borrow<py::array>(points);
    if (a.ndim() == 2 && a.shape(1) == 3) {
      if (!domain.equal(py::str("torus")) || !feature.is_none())
        throw py::value_error(
            "domain and feature have no effect for surface samples (N, 3): their domain is the "
            "surface, of the given area");
      return surface_rho(points, features, metric, !metric.spatial_only(), area_arg,
                         lifted_area_arg, as_threads(threads));
    }
  }
  if (!lifted_area_arg.is_none())
    throw py::value_error(
        "lifted_area has no effect for planar points: the domain gives the lifted area");
  SampleSet s = as_points(points, features);
  const DomainSpec spec = as_domain(domain, feature, resolution);
  const double area = as_number(area_arg, "area", 0);
  if (!area_arg.is_none() && !(area > 0))
    throw py::value_error(fmt::format("area must be a positive area, got {}", area));
  if (!area_arg.is_none() && !metric.spatial_only() && s.feature_dim > 0)
    throw py::value_error(
        "area replaces the domain's area in the spatial ρ; the bilateral ρ's lifted area comes "
        "from the domain: drop area, or pass sigma_v=math.inf");
  const int t = as_threads(threads);
  nlohmann::json j;
  {
    py::gil_scoped_release release;
    const auto limit = cli::limit_threads(t);
    const cli::LoadedDomain d = spec.load();
    cli::check_planar_points(s, d, metric, "points");
    j["n"] = s.size();
    if (area > 0) {
      const SpacingReport r = spacing(s, BilateralMetric::spatial(), area, d.periodicity());
      j["rho_spatial"] = j["rho"] = r.rho;
      j["rho_mean_nn_spatial"] = j["rho_mean_nn"] = r.rho_mean_nn;
    } else {
      cli::add_spacing(j, s, d, metric);
    }
    j["sigma_v"] = cli::sigma_json(metric.sigma_v);
    j["domain"] = d.kind;
    j["feature"] = d.feature;
  }
  return to_python(j);
}

py::object spectrum(const py::object& points, const py::object& domain, const py::object& feature,
                    const py::object& frequencies_arg, const std::string& method, int resolution,
                    const py::object& threads) {
  const std::vector<SampleSet> sets = as_point_sets(points, py::none());
  const long long f = as_int(frequencies_arg, "frequencies", 0);
  if (f < 0 || (f > 0 && f < 4) || f > 8192 || f % 2)
    throw py::value_error(fmt::format(
        "frequencies must be None (from N) or an even count from 4 to 8192, got {}", f));
  parse_spectrum_method(method);
  const DomainSpec spec = as_domain(domain, feature, resolution);
  const int t = as_threads(threads);
  PySpectrum out;
  nlohmann::json j;
  {
    py::gil_scoped_release release;
    const auto limit = cli::limit_threads(t);
    const cli::LoadedDomain d = spec.load();
    check_sets(sets, d, BilateralMetric::spatial());
    out.spectrum = cli::planar_spectrum(sets, d, int(f), method, j).spectrum;
  }
  out.report = to_python(j);
  return py::cast(std::move(out));
}

py::object dda(const py::object& points, const py::object& features, const py::object& domain,
               const py::object& feature, const py::object& sigma_v, const std::string& variant,
               double range, int bins, int resolution, const py::object& threads) {
  const std::vector<SampleSet> sets = as_point_sets(points, features);
  const BilateralMetric metric{1.0, cli::parse_sigma_v(as_sigma_v(sigma_v))};
  if (variant != "auto" && parse_dda_variant(variant) == DdaVariant::Anisotropic)
    throw py::value_error(
        "variant='anisotropic' needs an anisotropy field, which bbn.dda does not take yet: use "
        "`bbn analyze --dda-variant anisotropic --anisotropy SPEC`");
  if (!(std::isfinite(range) && range > 0))
    throw py::value_error(
        fmt::format("range must be a positive number of spacings, got {}", range));
  const DomainSpec spec = as_domain(domain, feature, resolution);
  const int t = as_threads(threads);
  PyDda out;
  nlohmann::json j;
  {
    py::gil_scoped_release release;
    const auto limit = cli::limit_threads(t);
    const cli::LoadedDomain d = spec.load();
    check_sets(sets, d, metric);
    const DdaOptions o = cli::dda_options(variant, metric, nullptr, d.domain.has_raster(),
                                          sets[0].adaptive(), range, bins);
    out.dda = bbn::dda(sets, d.domain, o);
    cli::add_dda_keys(j, out.dda, radial_profile(out.dda));
  }
  out.report = to_python(j);
  return py::cast(std::move(out));
}

py::tuple radial(const py::object& x) {
  if (py::isinstance<PySpectrum>(x)) {
    const PySpectrum& s = x.cast<const PySpectrum&>();
    py::gil_scoped_release release;
    const RadialProfile r = radial_profile(s.spectrum);
    py::gil_scoped_acquire acquire;
    return radial_arrays(r, 1);
  }
  if (py::isinstance<PyDda>(x)) {
    const PyDda& s = x.cast<const PyDda&>();
    return radial_arrays(radial_profile(s.dda), 0);
  }
  throw py::type_error(fmt::format(
      "radial takes a bbn.Spectrum or a bbn.Dda (bbn.radial(bbn.spectrum(points))), got {}",
      py::str(py::type::of(x).attr("__name__")).cast<std::string>()));
}

constexpr const char* kPoints =
    "    points: a bbn.SampleSet, or float64 (N, 2) positions (C-contiguous, finite, N >= 2)";

}  // namespace

void register_analysis(py::module_& m) {
  const double inf = std::numeric_limits<double>::infinity();
  py::class_<PySpectrum>(m, "Spectrum", R"doc(
The mean Fourier power spectrum of point sets (what bbn.spectrum returns; `bbn analyze
--spectrum`). P(f) = |sum_j exp(-2 pi i f.x_j)|^2 / N at the integer frequencies
f in [-F/2, F/2)^2, positions divided by the side of the domain's bounding square; DC set to 0.

    power      (F, F) float64, row = fy, column = fx: plt.imshow(s.power, extent=s.extent)
    extent     (left, right, bottom, top) for plt.imshow (origin 'upper'), in cycles per side
    frequencies  F;  method: 'exact' or 'gridded';  sets, points: what was averaged
    report     dict of bbn analyze's keys (spectrum_frequencies, spectrum_method,
               radial_peak_frequency, anisotropy_db_mean)
bbn.radial(s) gives its radial mean and anisotropy. np.asarray(s) is s.power.
)doc")
      .def_property_readonly(
          "power", [](const PySpectrum& s) { return grid(s.spectrum.power); },
          "(F, F) float64 mean power, row = fy, column = fx, DC set to 0")
      .def_property_readonly(
          "frequencies", [](const PySpectrum& s) { return s.spectrum.power.size; },
          "F, the side of the power grid (frequencies -F/2 .. F/2 - 1)")
      .def_property_readonly(
          "extent",
          [](const PySpectrum& s) {
            const double h = s.spectrum.power.size / 2.0;
            return py::make_tuple(-h - 0.5, h - 0.5, h - 0.5, -h - 0.5);
          },
          "(left, right, bottom, top) for plt.imshow(power, extent=...), cycles per side")
      .def_property_readonly(
          "method", [](const PySpectrum& s) { return to_string(s.spectrum.method); },
          "'exact' or 'gridded': how the periodogram was computed")
      .def_property_readonly(
          "sets", [](const PySpectrum& s) { return s.spectrum.sets; },
          "the number of point sets averaged")
      .def_property_readonly(
          "points", [](const PySpectrum& s) { return s.spectrum.points; },
          "the number of points over all sets")
      .def_property_readonly(
          "report", [](const PySpectrum& s) { return s.report; },
          "dict of bbn analyze's spectrum keys")
      .def(
          "__array__",
          [](const PySpectrum& s, const py::object& dtype, const py::object&) {
            py::array a = grid(s.spectrum.power);
            return dtype.is_none() ? a : py::array(a.attr("astype")(dtype));
          },
          py::arg("dtype") = py::none(), py::arg("copy") = py::none())
      .def("__repr__", [](const PySpectrum& s) {
        return fmt::format("Spectrum(frequencies={}, method='{}', sets={}, points={})",
                           s.spectrum.power.size, to_string(s.spectrum.method), s.spectrum.sets,
                           s.spectrum.points);
      });

  py::class_<PyDda>(m, "Dda", R"doc(
A differential domain analysis (Wei and Wang 2011; what bbn.dda returns; `bbn analyze --dda`):
the histogram of the differences between samples in a window of +-range spacings s0, mean 1.

    histogram  (R, R) float64, row = y: plt.imshow(d.histogram, extent=d.extent)
    extent     (left, right, bottom, top) in spacings s0, for plt.imshow (origin 'upper')
    bin        bin width in spacings;  spacing: s0 in domain units
    mean_eigenvalue  E(lambda) (bilateral);  pairs: differences splatted;  variant
    report     dict of bbn analyze's keys (dda_variant, dda_spacing, dda_mean_eigenvalue,
               dda_pairs, dda_radial_peak_distance, dda_anisotropy_db_mean)
bbn.radial(d) gives its radial mean and anisotropy. np.asarray(d) is d.histogram.
)doc")
      .def_property_readonly(
          "histogram", [](const PyDda& d) { return grid(d.dda.histogram); },
          "(R, R) float64 DDA histogram, mean 1 over the window, row = y")
      .def_property_readonly(
          "extent",
          [](const PyDda& d) {
            const double h = (d.dda.histogram.size / 2 + 0.5) * d.dda.bin;
            return py::make_tuple(-h, h, h, -h);
          },
          "(left, right, bottom, top) in spacings, for plt.imshow(histogram, extent=...)")
      .def_property_readonly(
          "bin", [](const PyDda& d) { return d.dda.bin; }, "the bin width, in spacings s0")
      .def_property_readonly(
          "spacing", [](const PyDda& d) { return d.dda.spacing; },
          "s0, the spacing the window is measured in (domain units)")
      .def_property_readonly(
          "mean_eigenvalue", [](const PyDda& d) { return d.dda.mean_eigenvalue; },
          "E(lambda), the mean eigenvalue of the Jacobian the bilateral DDA divides by")
      .def_property_readonly(
          "pairs", [](const PyDda& d) { return d.dda.pairs; },
          "the number of differences splatted into the histogram")
      .def_property_readonly(
          "sets", [](const PyDda& d) { return d.dda.sets; }, "the number of point sets averaged")
      .def_property_readonly(
          "variant", [](const PyDda& d) { return to_string(d.dda.variant); },
          "the DDA variant: 'uniform', 'adaptive' or 'bilateral'")
      .def_property_readonly(
          "report", [](const PyDda& d) { return d.report; }, "dict of bbn analyze's DDA keys")
      .def(
          "__array__",
          [](const PyDda& d, const py::object& dtype, const py::object&) {
            py::array a = grid(d.dda.histogram);
            return dtype.is_none() ? a : py::array(a.attr("astype")(dtype));
          },
          py::arg("dtype") = py::none(), py::arg("copy") = py::none())
      .def("__repr__", [](const PyDda& d) {
        return fmt::format("Dda(variant='{}', resolution={}, spacing={:.6g}, pairs={})",
                           to_string(d.dda.variant), d.dda.histogram.size, d.dda.spacing,
                           d.dda.pairs);
      });

  m.def("rho", &rho, py::arg("points"), py::arg("features") = py::none(), py::kw_only(),
        py::arg("sigma_v") = inf, py::arg("domain") = "torus", py::arg("feature") = py::none(),
        py::arg("area") = py::none(), py::arg("lifted_area") = py::none(),
        py::arg("resolution") = 1024, py::arg("threads") = py::none(),
        (std::string(R"doc(
The spacing measures of a point set, as `bbn analyze --report` gives them for one file.

rho = d_min / d_max with d_max = sqrt(2A / (sqrt(3) N)), the spacing of the densest (hexagonal)
packing; A is the domain's area for the spatial rho and its lifted area A_M for the bilateral
rho (sigma_v finite and features given).

Arguments:
)doc") + kPoints +
         R"doc(.
    features: float64 (N, k) or (N,) features (None with a SampleSet).
    sigma_v: the feature weight of the bilateral rho (math.inf: spatial only; note the CLI's
        default is 9, for points files that carry features).
    domain, feature, resolution: the domain the points lie on, as in bbn.sample (default
        "torus": distances wrap around).
    area: the spatial rho over this area instead of the domain's (spatial measures only).

Surface samples: points float64 (N, 3) and features their unit normals (N, 3) or None, as
`bbn analyze samples.ply` measures them: the spatial rho in R^3 over `area` (default 1, bbn
mesh's unit-area output) and, for a finite sigma_v, the bilateral rho in the lifted R^6 over
`lifted_area` A_M (required then; bbn mesh's report prints lifted_area). domain and feature do
not apply.
    threads: None (all cores) or a count.

Returns a dict: n, rho, rho_mean_nn (mean nearest-neighbour distance / d_max), rho_spatial,
rho_mean_nn_spatial, sigma_v, domain, feature (surface samples: also area, lifted_area).
)doc")
            .c_str());

  m.def("spectrum", &spectrum, py::arg("points"), py::kw_only(), py::arg("domain") = "torus",
        py::arg("feature") = py::none(), py::arg("frequencies") = py::none(),
        py::arg("method") = "auto", py::arg("resolution") = 1024, py::arg("threads") = py::none(),
        (std::string(R"doc(
The mean Fourier power spectrum of one or more point sets (`bbn analyze --spectrum`).

Arguments:
)doc") + kPoints +
         R"doc(; or a list of them (their periodograms are averaged).
    domain, feature, resolution: the domain (its bounding square's side is the unit of
        frequency: 1 for square and torus, max(W, H) for an image).
    frequencies: F, even (None: the power of two near 3.5 sqrt(N), in [64, 1024], as the CLI).
    method: auto|exact|gridded (the same numbers within 1e-9 of the mean power).
    threads: None (all cores) or a count.

Returns a bbn.Spectrum (.power (F, F), .extent for plt.imshow, .report).
)doc")
            .c_str());

  m.def("radial", &radial, py::arg("x"), R"doc(
The radial mean and anisotropy of a bbn.Spectrum or bbn.Dda (`bbn analyze --radial`).

Annuli one unit (a spectrum: one frequency; a DDA: one bin) wide, up to the inscribed circle;
anisotropy = 10 log10(var / mean^2) in dB. The same rows as the CLI's radial CSV: a spectrum's
from frequency 1 (DC left out), a DDA's from 0.

Returns (radius, mean, anisotropy_db): three 1-D float64 arrays for plt.plot (NaN where an
annulus is empty or the anisotropy undefined).
)doc");

  m.def("dda", &dda, py::arg("points"), py::arg("features") = py::none(), py::kw_only(),
        py::arg("domain") = "torus", py::arg("feature") = py::none(), py::arg("sigma_v") = inf,
        py::arg("variant") = "auto", py::arg("range") = 4.0, py::arg("bins") = 161,
        py::arg("resolution") = 1024, py::arg("threads") = py::none(),
        (std::string(R"doc(
The differential domain analysis of one or more point sets (`bbn analyze --dda`).

Arguments:
)doc") + kPoints +
         R"doc(; or a list of them (averaged).
    features: float64 (N, k) or (N,) (None with a SampleSet or a list).
    domain, feature, resolution: the domain (a feature field is what the bilateral DDA's
        Jacobian is measured on).
    sigma_v: the feature weight (math.inf: the spatial DDA).
    variant: auto|uniform|adaptive|bilateral (auto: bilateral for a finite sigma_v on a domain
        with a feature field, adaptive for sets with per-sample radii, else uniform).
    range: the window's half-width in spacings; bins: bins per side (odd; the CLI's
        --dda-resolution).
    threads: None (all cores) or a count.

Returns a bbn.Dda (.histogram, .extent for plt.imshow, .report).
)doc")
            .c_str());
}

}  // namespace bbn::python
