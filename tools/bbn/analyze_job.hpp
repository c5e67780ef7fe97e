#pragma once
// What `bbn analyze` and the Python module's analysis functions (bbn.rho, bbn.spectrum,
// bbn.radial, bbn.dda) share on planar points: the check of points against their domain, the
// spectrum and DDA with the options bbn analyze derives, and their report keys.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "bbn/analysis/dda.hpp"
#include "bbn/analysis/radial.hpp"
#include "bbn/analysis/spectrum.hpp"
#include "bbn/core/sample_set.hpp"
#include "common.hpp"

namespace bbn::cli {

/// Planar points measured on a domain: at least 2, 2-D, and (unless σv = ∞) features that match
/// the domain's. `name` names them in messages (a file's path). InputError otherwise.
void check_planar_points(const SampleSet& s, const LoadedDomain& d, const BilateralMetric& metric,
                         const std::string& name);

/// Surface samples (positions in R³, normals as the feature or none): ρ spatial over `area` and,
/// unless σv = ∞, the bilateral ρ over `lifted_area` A_M (InputError naming `name` when there
/// are no normals): both of a 2-manifold (d_max = √(2A/(√3 N))).
void add_surface_points_spacing(nlohmann::json& report, const SampleSet& s, double area,
                                double lifted_area, const BilateralMetric& metric,
                                const std::string& name);

/// `null` for a NaN or infinite value (a peak or mean that does not exist), else the number.
nlohmann::json finite_or_null(double v);

struct PlanarSpectrum {
  PowerSpectrum spectrum;
  RadialProfile radial;  ///< annulus 0 is DC (left out of the tables and plots: they start at 1)
  SpectrumOptions options;
};
/// The mean power spectrum of the sets on the domain's bounding square (extent max(W, H)), with
/// F = `frequencies` (0: default_frequencies of the mean N) and `method` (auto|exact|gridded), and
/// its radial mean and anisotropy; adds spectrum_frequencies, spectrum_method,
/// radial_peak_frequency and anisotropy_db_mean to `report`.
PlanarSpectrum planar_spectrum(const std::vector<SampleSet>& sets, const LoadedDomain& d,
                               int frequencies, const std::string& method, nlohmann::json& report);

/// The DDA options bbn analyze runs with: `variant` auto|uniform|adaptive|bilateral|anisotropic
/// (auto: anisotropic with a field, bilateral for a finite σv on a domain with a feature field,
/// adaptive for sets with a radius column, else uniform). InputError for bilateral with σv = ∞.
DdaOptions dda_options(const std::string& variant, const BilateralMetric& metric,
                       const AnisotropyField* field, bool feature_field, bool adaptive,
                       double range, int resolution);

/// dda_variant, dda_spacing, dda_mean_eigenvalue, dda_pairs, dda_radial_peak_distance and
/// dda_anisotropy_db_mean.
void add_dda_keys(nlohmann::json& report, const DdaResult& d, const RadialProfile& radial);

}  // namespace bbn::cli
