#include "analyze_job.hpp"

#include <fmt/format.h>

#include <cmath>

#include "bbn/analysis/spacing.hpp"
#include "bbn/core/error.hpp"

namespace bbn::cli {

void check_planar_points(const SampleSet& s, const LoadedDomain& d, const BilateralMetric& metric,
                         const std::string& name) {
  if (s.size() < 2) throw InputError(fmt::format("'{}' has fewer than 2 points", name));
  if (s.position_dim != 2)
    throw InputError(fmt::format("'{}': only 2-D points are supported", name));
  if (s.feature_dim != 0 && s.feature_dim != d.domain.feature_dim() && !metric.spatial_only())
    throw InputError(fmt::format(
        "'{}' has {} feature column{} but the domain ({}{}) has {}: {}", name, s.feature_dim,
        s.feature_dim == 1 ? "" : "s", d.kind, d.feature == "none" ? "" : ", " + d.feature,
        d.domain.feature_dim(),
        s.feature_dim == 3 && d.kind == "image"   ? "for colour samples pass --feature rgb"
        : s.feature_dim == 1 && d.kind == "image" ? "for grey samples pass --feature grey"
        : d.kind != "image"
            ? "name the domain they were sampled on (--domain image:PATH [--feature rgb], "
              "--feature step|ramp|circle), or --sigma-v inf for spatial measures only"
            : "or pass --sigma-v inf for spatial measures only"));
}

// ρ spatial over the surface's area and, with normals and a lifted area, the bilateral ρ over
// A_M: both of a 2-manifold (d_max = √(2A/(√3 N)); analysis/spacing.hpp).
void add_surface_points_spacing(nlohmann::json& report, const SampleSet& s, double area,
                                double lifted_area, const BilateralMetric& metric,
                                const std::string& path) {
  const SpacingReport spatial = spacing(s, BilateralMetric::spatial(), area);
  report["rho_spatial"] = spatial.rho;
  report["rho_mean_nn_spatial"] = spatial.rho_mean_nn;
  if (metric.spatial_only()) {
    report["rho"] = spatial.rho;
    report["rho_mean_nn"] = spatial.rho_mean_nn;
    return;
  }
  if (s.feature_dim != 3)
    throw InputError(fmt::format(
        "'{}' has no normals (nx ny nz): the bilateral ρ needs them as the feature; pass "
        "--sigma-v inf for the spatial ρ only",
        path));
  const SpacingReport b = spacing(s, metric, lifted_area);
  report["rho"] = b.rho;
  report["rho_mean_nn"] = b.rho_mean_nn;
}

nlohmann::json finite_or_null(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json();
}

PlanarSpectrum planar_spectrum(const std::vector<SampleSet>& sets, const LoadedDomain& d,
                               int frequencies, const std::string& method, nlohmann::json& report) {
  std::size_t total = 0;
  for (const auto& s : sets) total += s.size();
  PlanarSpectrum p;
  SpectrumOptions& so = p.options;
  so.frequencies = frequencies > 0 ? frequencies : default_frequencies(total / sets.size());
  so.method = parse_spectrum_method(method);
  so.extent = std::max(d.domain.width(), d.domain.height());
  p.spectrum = power_spectrum(sets, so);
  p.radial = radial_profile(p.spectrum);
  report["spectrum_frequencies"] = so.frequencies;
  report["spectrum_method"] = to_string(p.spectrum.method);
  report["radial_peak_frequency"] = finite_or_null(radial_peak(p.radial, 1));
  report["anisotropy_db_mean"] = finite_or_null(mean_anisotropy_db(p.radial, 1));
  return p;
}

DdaOptions dda_options(const std::string& variant, const BilateralMetric& metric,
                       const AnisotropyField* field, bool feature_field, bool adaptive,
                       double range, int resolution) {
  DdaOptions o;
  if (variant == "auto" && field) {
    o.variant = DdaVariant::Anisotropic;
  } else if (variant == "auto") {
    o.variant = !metric.spatial_only() && feature_field ? DdaVariant::Bilateral
                : adaptive                              ? DdaVariant::Adaptive
                                                        : DdaVariant::Uniform;
  } else {
    o.variant = parse_dda_variant(variant);
  }
  if (o.variant == DdaVariant::Bilateral && metric.spatial_only())
    throw InputError(
        "--dda-variant bilateral needs a finite --sigma-v (σv = ∞ is the uniform DDA)");
  o.metric = metric;
  o.anisotropy = field;
  o.range = range;
  o.resolution = resolution;
  return o;
}

void add_dda_keys(nlohmann::json& j, const DdaResult& d, const RadialProfile& radial) {
  j["dda_variant"] = to_string(d.variant);
  j["dda_spacing"] = d.spacing;
  j["dda_mean_eigenvalue"] = d.mean_eigenvalue;
  j["dda_pairs"] = d.pairs;
  j["dda_radial_peak_distance"] = finite_or_null(radial_peak(radial, 0.25));
  j["dda_anisotropy_db_mean"] = finite_or_null(mean_anisotropy_db(radial, 0.5));
}

}  // namespace bbn::cli
