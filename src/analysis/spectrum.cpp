#include "bbn/analysis/spectrum.hpp"

#include <fftw3.h>
#include <fmt/format.h>
#include <tbb/blocked_range.h>
#include <tbb/combinable.h>
#include <tbb/parallel_for.h>

#include <Eigen/Core>
#include <cmath>
#include <complex>
#include <mutex>
#include <numbers>

#include "bbn/core/error.hpp"

namespace bbn {

namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

void validate(const SpectrumOptions& o, std::size_t n) {
  if (o.frequencies < 4 || o.frequencies % 2)
    throw InputError(
        fmt::format("spectrum: frequencies F = {} must be even and at least 4", o.frequencies));
  if (o.frequencies > 8192)
    throw InputError(
        fmt::format("spectrum: frequencies F = {} is too large (at most 8192)", o.frequencies));
  if (!(o.extent > 0))
    throw InputError(fmt::format("spectrum: extent {} must be positive", o.extent));
  if (o.spread < 2 || o.spread > 24)
    throw InputError(fmt::format("spectrum: spread {} must be in [2, 24]", o.spread));
  if (n == 0) throw InputError("spectrum: no points");
}

// P(f) = |Σ e^{−2πi f·x}|²/N by the separable exact DFT: S = Σ_j ey_j ⊗ ex_j, i.e. S = Eyᵀ Ex over
// blocks of points, one complex matrix product per block.
CentredGrid exact(const double* xy, std::size_t n, const SpectrumOptions& o) {
  using Mat = Eigen::Matrix<std::complex<double>, Eigen::Dynamic, Eigen::Dynamic>;
  const int F = o.frequencies;
  constexpr std::size_t B = 128;
  tbb::combinable<Mat> acc([F] { return Mat::Zero(F, F); });
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, (n + B - 1) / B), [&](const auto& r) {
    Mat ex(B, F), ey(F, B);
    Mat& S = acc.local();
    for (std::size_t b = r.begin(); b != r.end(); ++b) {
      const std::size_t j0 = b * B, m = std::min(B, n - j0);
      for (std::size_t j = 0; j < m; ++j) {
        const double x = xy[2 * (j0 + j)] / o.extent, y = xy[2 * (j0 + j) + 1] / o.extent;
        // e^{−2πi k x} for k = −F/2 … F/2−1, directly (no recurrence drift).
        for (int k = 0; k < F; ++k) {
          const double f = k - F / 2;
          ex(j, k) = std::polar(1.0, -kTwoPi * f * (x - std::floor(x)));
          ey(k, j) = std::polar(1.0, -kTwoPi * f * (y - std::floor(y)));
        }
      }
      if (m == B) {
        S.noalias() += ey * ex;
      } else {
        S.noalias() += ey.leftCols(m) * ex.topRows(m);
      }
    }
  });
  const Mat S = acc.combine([](const Mat& a, const Mat& b) { return Mat(a + b); });
  CentredGrid g{F, std::vector<double>(std::size_t(F) * F)};
  for (int ky = 0; ky < F; ++ky)
    for (int kx = 0; kx < F; ++kx) g.at(kx, ky) = std::norm(S(ky, kx)) / double(n);
  return g;
}

std::mutex g_fftw_plan_mutex;  // FFTW's planner is not thread-safe

// Gaussian gridding (Greengard and Lee 2004): spread each point with g_τ(θ) = e^{−θ²/4τ} onto a
// σ = 2 oversampled periodic grid, FFT, and divide by the kernel's transform (π/τ)·e^{−|k|²τ}.
CentredGrid gridded(const double* xy, std::size_t n, const SpectrumOptions& o) {
  const int F = o.frequencies, Mr = 2 * F, Msp = o.spread;
  const double sigma = 2.0;
  const double tau = std::numbers::pi * Msp / (sigma * (sigma - 0.5) * double(F) * F);
  const double h = kTwoPi / Mr;
  const std::size_t cells = std::size_t(Mr) * Mr;
  tbb::combinable<std::vector<double>> grids([cells] { return std::vector<double>(cells, 0.0); });
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 2048), [&](const auto& r) {
    std::vector<double>& grid = grids.local();
    std::vector<double> wx(2 * Msp), wy(2 * Msp);
    std::vector<int> ix(2 * Msp), iy(2 * Msp);
    for (std::size_t j = r.begin(); j != r.end(); ++j) {
      auto weights = [&](double u, std::vector<double>& w, std::vector<int>& idx) {
        const double theta = kTwoPi * (u - std::floor(u));
        const int m0 = int(std::floor(theta / h));
        for (int l = 0; l < 2 * Msp; ++l) {
          const int m = m0 - Msp + 1 + l;
          const double d = theta - m * h;
          w[l] = std::exp(-d * d / (4 * tau));
          idx[l] = ((m % Mr) + Mr) % Mr;
        }
      };
      weights(xy[2 * j] / o.extent, wx, ix);
      weights(xy[2 * j + 1] / o.extent, wy, iy);
      for (int a = 0; a < 2 * Msp; ++a) {
        double* row = grid.data() + std::size_t(iy[a]) * Mr;
        for (int b = 0; b < 2 * Msp; ++b) row[ix[b]] += wy[a] * wx[b];
      }
    }
  });
  std::vector<double> grid(cells, 0.0);
  grids.combine_each([&](const std::vector<double>& g) {
    for (std::size_t i = 0; i < cells; ++i) grid[i] += g[i];
  });
  const int half = Mr / 2 + 1;
  fftw_complex* out = fftw_alloc_complex(std::size_t(Mr) * half);
  fftw_plan plan;
  {
    std::lock_guard<std::mutex> lock(g_fftw_plan_mutex);
    plan = fftw_plan_dft_r2c_2d(Mr, Mr, grid.data(), out, FFTW_ESTIMATE);
  }
  fftw_execute(plan);
  {
    std::lock_guard<std::mutex> lock(g_fftw_plan_mutex);
    fftw_destroy_plan(plan);
  }
  CentredGrid g{F, std::vector<double>(std::size_t(F) * F)};
  const double scale = std::numbers::pi / tau / (double(Mr) * Mr);
  for (int ky = 0; ky < F; ++ky)
    for (int kx = 0; kx < F; ++kx) {
      int fx = kx - F / 2, fy = ky - F / 2;
      if (fx < 0) fx = -fx, fy = -fy;  // real input: F(−k) = conj F(k), same power
      const fftw_complex& c = out[std::size_t((fy % Mr + Mr) % Mr) * half + fx];
      const double deconv = scale * std::exp(double(fx * fx + fy * fy) * tau);
      const double re = c[0] * deconv, im = c[1] * deconv;
      g.at(kx, ky) = (re * re + im * im) / double(n);
    }
  fftw_free(out);
  return g;
}

}  // namespace

PowerSpectrum periodogram(const double* xy, std::size_t n, const SpectrumOptions& o) {
  validate(o, n);
  const double cost = double(n) * o.frequencies * o.frequencies;
  SpectrumMethod m = o.method;
  if (m == SpectrumMethod::Auto)
    m = cost <= o.exact_budget ? SpectrumMethod::Exact : SpectrumMethod::Gridded;
  PowerSpectrum p;
  p.power = m == SpectrumMethod::Exact ? exact(xy, n, o) : gridded(xy, n, o);
  p.power.at(o.frequencies / 2, o.frequencies / 2) = 0;  // DC removed
  p.sets = 1, p.points = n, p.method = m;
  return p;
}

PowerSpectrum power_spectrum(const std::vector<SampleSet>& sets, const SpectrumOptions& o) {
  if (sets.empty()) throw InputError("spectrum: no point sets");
  PowerSpectrum sum;
  for (const SampleSet& s : sets) {
    if (s.position_dim != 2)
      throw InputError(fmt::format("spectrum: points must be 2-D (got {}-D)", s.position_dim));
    std::vector<double> xy = s.positions;
    PowerSpectrum p = periodogram(xy.data(), s.size(), o);
    if (sum.sets == 0) {
      sum = std::move(p);
      continue;
    }
    for (std::size_t i = 0; i < p.power.values.size(); ++i)
      sum.power.values[i] += p.power.values[i];
    sum.sets += 1, sum.points += p.points, sum.method = p.method;
  }
  for (double& v : sum.power.values) v /= sum.sets;
  return sum;
}

RadialProfile radial_profile(const PowerSpectrum& p) {
  return radial_profile(p.power, {});
}

int default_frequencies(std::size_t n) {
  const double target = 3.5 * std::sqrt(double(n));
  int f = 64;
  while (f < 1024 && f * 1.5 < target) f *= 2;
  return f;
}

std::string to_string(SpectrumMethod m) {
  switch (m) {
    case SpectrumMethod::Auto:
      return "auto";
    case SpectrumMethod::Exact:
      return "exact";
    case SpectrumMethod::Gridded:
      return "gridded";
  }
  return "auto";
}

SpectrumMethod parse_spectrum_method(const std::string& s) {
  if (s == "auto") return SpectrumMethod::Auto;
  if (s == "exact") return SpectrumMethod::Exact;
  if (s == "gridded") return SpectrumMethod::Gridded;
  throw InputError(fmt::format("unknown spectrum method '{}' (use auto, exact or gridded)", s));
}

}  // namespace bbn
