#pragma once
// Radial statistics of a centred 2-D grid (a power spectrum or a DDA histogram): the radial mean
// over unit-width annuli and the anisotropy 10·log10(var/mean²) in dB (Ulichney 1987; Lagae and
// Dutré 2008). A white-noise periodogram has exponentially distributed values, hence var = mean²
// and 0 dB; averaging M periodograms lowers that floor to −10·log10(M) dB.
#include <cstddef>
#include <vector>

namespace bbn {

/// A size×size grid, row-major (row = y), with its origin (DC, or zero difference) at cell
/// (size/2, size/2).
struct CentredGrid {
  int size = 0;
  std::vector<double> values;
  double& at(int x, int y) { return values[std::size_t(y) * size + x]; }
  double at(int x, int y) const { return values[std::size_t(y) * size + x]; }
};

struct RadialProfile {
  std::vector<double> radius;         ///< annulus centre, in the grid's axis units
  std::vector<double> mean;           ///< radial mean (NaN for an empty annulus)
  std::vector<double> anisotropy_db;  ///< 10·log10(var/mean²) (NaN if undefined)
  std::vector<std::size_t> count;     ///< cells per annulus
};

struct RadialOptions {
  double cell_size = 1.0;   ///< axis units per grid cell (1 for integer frequencies)
  double bin_width = 1.0;   ///< annulus width in axis units
  bool skip_origin = true;  ///< leave the DC / zero-difference cell out
};

/// Annulus k collects the cells with |r|/bin_width in [k − ½, k + ½), up to the inscribed circle.
/// The variance is the unbiased sample variance.
RadialProfile radial_profile(const CentredGrid& g, const RadialOptions& o = {});

/// The radius of the largest radial mean at radius ≥ min_radius (NaN if none).
double radial_peak(const RadialProfile& p, double min_radius = 0.5);
/// Mean of the finite anisotropy values at radius ≥ min_radius.
double mean_anisotropy_db(const RadialProfile& p, double min_radius = 0.5);

}  // namespace bbn
