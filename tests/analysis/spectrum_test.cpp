// Oracle tests of the Fourier power spectrum, its radial statistics and the gridded (accelerated)
// path against the exact DFT.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "analysis/point_sets.hpp"
#include "bbn/analysis/spectrum.hpp"
#include "bbn/core/error.hpp"

namespace bbn {
namespace {

using testing::grid;
using testing::poisson_disk;
using testing::white_noise;

SpectrumOptions opts(int F, SpectrumMethod m = SpectrumMethod::Exact) {
  SpectrumOptions o;
  o.frequencies = F;
  o.method = m;
  return o;
}

TEST(Spectrum, WhiteNoiseIsFlatAndIsotropic) {
  // P(f) of white noise is exponential with mean 1: radial mean 1, var/mean² = 1 → 0 dB.
  const auto s = white_noise(2000, 7);
  const PowerSpectrum p = periodogram(s.positions.data(), s.size(), opts(64));
  EXPECT_EQ(p.power.at(32, 32), 0.0);  // DC removed
  const RadialProfile r = radial_profile(p);
  double mean = 0;
  int n = 0;
  for (std::size_t k = 2; k < r.mean.size(); ++k) mean += r.mean[k], ++n;
  EXPECT_NEAR(mean / n, 1.0, 0.15);  // one periodogram is noisy: σ of this average ≈ 0.05
  EXPECT_NEAR(mean_anisotropy_db(r, 2), 0.0, 1.0);

  // Averaging M periodograms lowers the white-noise anisotropy floor to −10·log10(M).
  std::vector<SampleSet> sets;
  for (int i = 0; i < 8; ++i) sets.push_back(white_noise(1000, 100 + i));
  const RadialProfile r8 = radial_profile(power_spectrum(sets, opts(64)));
  for (std::size_t k = 3; k < r8.mean.size(); ++k) EXPECT_NEAR(r8.mean[k], 1.0, 0.3) << k;
  EXPECT_NEAR(mean_anisotropy_db(r8, 2), -10 * std::log10(8.0), 0.8);
}

TEST(Spectrum, RegularGridPeaksAtItsFrequencies) {
  // A k×k lattice has P = N on the reciprocal lattice kZ² and 0 elsewhere.
  const int k = 16;
  const auto s = grid(k, false);
  const double N = double(s.size());
  for (SpectrumMethod m : {SpectrumMethod::Exact, SpectrumMethod::Gridded}) {
    const PowerSpectrum p = periodogram(s.positions.data(), s.size(), opts(64, m));
    const int c = 32;
    EXPECT_NEAR(p.power.at(c + k, c), N, 1e-6 * N);
    EXPECT_NEAR(p.power.at(c, c - k), N, 1e-6 * N);
    EXPECT_NEAR(p.power.at(c - k, c + k), N, 1e-6 * N);
    EXPECT_NEAR(p.power.at(c + 1, c), 0.0, 1e-6);
    EXPECT_NEAR(p.power.at(c + 5, c - 3), 0.0, 1e-6);
    EXPECT_NEAR(radial_peak(radial_profile(p)), k, 1e-12);
  }
}

TEST(Spectrum, JitteredGridMatchesClosedForm) {
  // One uniform point per cell of a k×k grid: E P(f) = 1 − sinc²(fx/k)·sinc²(fy/k) (f ∉ kZ²∖0).
  const int k = 32, F = 64;
  std::vector<SampleSet> sets;
  for (int i = 0; i < 12; ++i) sets.push_back(grid(k, true, 50 + i));
  const PowerSpectrum p = power_spectrum(sets, opts(F));
  auto sinc = [](double x) {
    return x == 0 ? 1.0 : std::sin(std::numbers::pi * x) / (std::numbers::pi * x);
  };
  CentredGrid expected{F, std::vector<double>(F * F)};
  for (int y = 0; y < F; ++y)
    for (int x = 0; x < F; ++x) {
      const double a = sinc(double(x - F / 2) / k), b = sinc(double(y - F / 2) / k);
      expected.at(x, y) = 1 - a * a * b * b;
    }
  const RadialProfile got = radial_profile(p), want = radial_profile(expected);
  for (std::size_t r = 1; r < got.mean.size(); ++r)
    EXPECT_NEAR(got.mean[r], want.mean[r], 0.12 + 0.1 * want.mean[r]) << "annulus " << r;
  // The low-frequency dip: P ≈ (π²/3)·|f|²/k² near DC.
  EXPECT_LT(got.mean[1], 0.05);
  EXPECT_LT(got.mean[3], 0.2);
}

TEST(Spectrum, PoissonDiskHasDipAndPeak) {
  // Dart throwing at r = 0.75·d_max: no power at low frequencies, a peak near 1/r̄, 1 beyond.
  const double N0 = 1200, dmax = std::sqrt(2.0 / (std::sqrt(3.0) * N0));
  std::vector<SampleSet> sets;
  for (int i = 0; i < 4; ++i) sets.push_back(poisson_disk(0.75 * dmax, 200 + i));
  const double N = double(sets[0].size());
  const RadialProfile r = radial_profile(power_spectrum(sets, opts(192)));
  const double root = std::sqrt(N);
  double low = 0;
  int n = 0;
  for (std::size_t k = 1; k < 0.5 * root; ++k) low += r.mean[k], ++n;
  EXPECT_LT(low / n, 0.25);
  const double peak = radial_peak(r);
  EXPECT_GT(peak, 0.8 * root);
  EXPECT_LT(peak, 1.6 * root);
  EXPECT_GT(r.mean[std::size_t(peak)], 1.3);
  double high = 0;
  n = 0;
  for (std::size_t k = std::size_t(1.9 * root); k < r.mean.size(); ++k) high += r.mean[k], ++n;
  EXPECT_NEAR(high / n, 1.0, 0.1);
}

TEST(Spectrum, GriddedAgreesWithExactDft) {
  // Stated tolerance: max |P_gridded − P_exact| ≤ 1e-9 · mean P at spread 12, ≤ 1e-4 at spread 6.
  const auto s = white_noise(3000, 11);
  const auto pd = poisson_disk(0.02, 12);
  for (const SampleSet* set : {&s, &pd}) {
    const PowerSpectrum e = periodogram(set->positions.data(), set->size(), opts(96));
    double mean = 0;
    for (double v : e.power.values) mean += v;
    mean /= double(e.power.values.size());
    for (auto [spread, tol] : {std::pair{12, 1e-9}, std::pair{6, 1e-4}}) {
      SpectrumOptions o = opts(96, SpectrumMethod::Gridded);
      o.spread = spread;
      const PowerSpectrum g = periodogram(set->positions.data(), set->size(), o);
      EXPECT_EQ(g.method, SpectrumMethod::Gridded);
      double worst = 0;
      for (std::size_t i = 0; i < g.power.values.size(); ++i)
        worst = std::max(worst, std::abs(g.power.values[i] - e.power.values[i]));
      EXPECT_LT(worst / mean, tol) << "spread " << spread;
      RecordProperty("relative_error_spread_" + std::to_string(spread),
                     std::to_string(worst / mean));
    }
  }
}

TEST(Spectrum, ExtentScalesPositionsAndWraps) {
  // A point set in [0, 2)² with extent 2 has the spectrum of the same set halved in [0, 1)²; and
  // shifting by whole periods changes nothing.
  auto s = white_noise(300, 3);
  std::vector<double> twice = s.positions, shifted = s.positions;
  for (double& v : twice) v *= 2;
  for (double& v : shifted) v += 3;
  SpectrumOptions o = opts(16);
  const PowerSpectrum a = periodogram(s.positions.data(), s.size(), o);
  const PowerSpectrum c = periodogram(shifted.data(), s.size(), o);
  o.extent = 2;
  const PowerSpectrum b = periodogram(twice.data(), s.size(), o);
  for (std::size_t i = 0; i < a.power.values.size(); ++i) {
    EXPECT_NEAR(a.power.values[i], b.power.values[i], 1e-9);
    EXPECT_NEAR(a.power.values[i], c.power.values[i], 1e-9);
  }
}

TEST(Spectrum, RejectsBadOptions) {
  const auto s = white_noise(10, 1);
  EXPECT_THROW(periodogram(s.positions.data(), s.size(), opts(5)), InputError);
  EXPECT_THROW(periodogram(s.positions.data(), 0, opts(8)), InputError);
  SpectrumOptions o = opts(8);
  o.extent = 0;
  EXPECT_THROW(periodogram(s.positions.data(), s.size(), o), InputError);
  EXPECT_THROW(parse_spectrum_method("fast"), InputError);
  EXPECT_EQ(parse_spectrum_method("gridded"), SpectrumMethod::Gridded);
  EXPECT_EQ(default_frequencies(20000), 512);
}

}  // namespace
}  // namespace bbn
