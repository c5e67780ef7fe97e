#pragma once
// The Fourier power spectrum of 2-D point sets (Ulichney 1987; Lagae and Dutré 2008):
// P(f) = |Σ_j e^{−2πi f·x_j}|² / N at integer frequencies f ∈ [−F/2, F/2)², averaged over sets.
// Positions are divided by `extent` (the side of the square that holds the domain: 1 for the unit
// square or torus, max(W, H) for an image), so the frequencies are cycles per that side.
//
// Two paths give the same numbers: the exact DFT (separable: one complex matrix product per block
// of points, parallel) and, for large N·F², Gaussian gridding with deconvolution (Greengard and Lee
// 2004, a type-1 non-uniform FFT) on a 2× oversampled grid through FFTW, whose relative error is
// below 1e-9 of the mean power at the default spread (measured in
// tests/analysis/spectrum_test.cpp).
#include <string>
#include <vector>

#include "bbn/analysis/radial.hpp"
#include "bbn/core/sample_set.hpp"

namespace bbn {

enum class SpectrumMethod { Auto, Exact, Gridded };

struct SpectrumOptions {
  int frequencies = 256;  ///< F (even, ≥ 4): P on the F×F integer frequencies around DC
  SpectrumMethod method = SpectrumMethod::Auto;
  double extent = 1.0;  ///< positions are divided by this before the transform
  int spread = 12;      ///< gridding: Gaussian half-width in grid cells (6 ≈ 1e-5, 12 ≈ 1e-11)
  double exact_budget = 2e8;  ///< Auto: exact while N·F² stays below this
};

struct PowerSpectrum {
  CentredGrid power;  ///< P(f), cell (F/2 + fx, F/2 + fy); DC is set to 0 (removed)
  int sets = 0;       ///< number of point sets averaged
  std::size_t points = 0;
  SpectrumMethod method = SpectrumMethod::Exact;  ///< the path taken (for the last set)
};

/// The periodogram of one set of 2-D positions (N×2 row-major).
PowerSpectrum periodogram(const double* xy, std::size_t n, const SpectrumOptions& o = {});
/// The mean periodogram of several sets (the spatial coordinates of each; features are ignored).
PowerSpectrum power_spectrum(const std::vector<SampleSet>& sets, const SpectrumOptions& o = {});

/// The radial mean and anisotropy of a spectrum (unit-width annuli, DC left out).
RadialProfile radial_profile(const PowerSpectrum& p);

/// A frequency count F that shows the blue-noise ring of N points comfortably: the power of two
/// near 3.5·√N, in [64, 1024].
int default_frequencies(std::size_t n);

std::string to_string(SpectrumMethod m);
/// "auto" | "exact" | "gridded" (InputError otherwise).
SpectrumMethod parse_spectrum_method(const std::string& s);

}  // namespace bbn
