#include "bbn/analysis/spectrum.hpp"

#include <fftw3.h>
#include <fmt/format.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdint>
#include <limits>
#include <memory>
#include <mutex>
#include <numbers>
#include <vector>

#include "bbn/core/error.hpp"
#include "ordered_chunks.hpp"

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
  if (n > std::numeric_limits<std::uint32_t>::max())
    throw InputError(fmt::format("spectrum: {} points are too many (at most 2³² − 1)", n));
}

// P(f) = |Σ e^{−2πi f·x}|²/N by the separable exact DFT: S = Σ_j ey_j ⊗ ex_j, i.e. S = Eyᵀ Ex over
// blocks of points, one complex matrix product per block. Chunks of a few blocks run in parallel
// and are added to S in chunk order (deterministic on any number of threads).
CentredGrid exact(const double* xy, std::size_t n, const SpectrumOptions& o) {
  using Mat = Eigen::Matrix<std::complex<double>, Eigen::Dynamic, Eigen::Dynamic>;
  const int F = o.frequencies;
  constexpr std::size_t B = 128, kBlocksPerChunk = 4, C = B * kBlocksPerChunk;
  struct Buffer {
    Mat S, ex, ey;
  };
  Mat S = Mat::Zero(F, F);
  detail::ordered_chunks<Buffer>(
      (n + C - 1) / C,
      [F] {
        return std::make_unique<Buffer>(
            Buffer{Mat(F, F), Mat(Eigen::Index(B), F), Mat(F, Eigen::Index(B))});
      },
      [&](std::size_t c, Buffer& buf) {
        Mat &ex = buf.ex, &ey = buf.ey;
        buf.S.setZero();
        for (std::size_t j0 = c * C; j0 < std::min(n, (c + 1) * C); j0 += B) {
          const std::size_t m = std::min(B, n - j0);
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
            buf.S.noalias() += ey * ex;
          } else {
            buf.S.noalias() += ey.leftCols(m) * ex.topRows(m);
          }
        }
      },
      [&](std::size_t, const Buffer& buf) { S += buf.S; });
  CentredGrid g{F, std::vector<double>(std::size_t(F) * F)};
  for (int ky = 0; ky < F; ++ky)
    for (int kx = 0; kx < F; ++kx) g.at(kx, ky) = std::norm(S(ky, kx)) / double(n);
  return g;
}

std::mutex g_fftw_plan_mutex;  // FFTW's planner is not thread-safe

// Gaussian gridding (Greengard and Lee 2004): spread each point with g_τ(θ) = e^{−θ²/4τ} onto a
// σ = 2 oversampled periodic grid, FFT, and divide by the kernel's transform (π/τ)·e^{−|k|²τ}.
// The weights at the 2·Msp nodes m0 + k around θ = m0·h + δ take three exponentials (fast
// Gaussian gridding): e^{−(δ − kh)²/4τ} = e^{−δ²/4τ} · (e^{δh/2τ})^k · e^{−k²h²/4τ}, the last
// factor tabulated.
// Deterministic on any number of threads: the grid is cut into bands of rows, each band spreads
// every point that reaches it into its own rows only, the points taken by the row their footprint
// starts on (the band's first row − 2·Msp + 1 onwards), then by index. So every grid value is a
// sum in an order that depends on its row alone, not on the bands or the schedule.
CentredGrid gridded(const double* xy, std::size_t n, const SpectrumOptions& o) {
  const int F = o.frequencies, Mr = 2 * F, Msp = o.spread, L = 2 * Msp;
  const double sigma = 2.0;
  const double tau = std::numbers::pi * Msp / (sigma * (sigma - 0.5) * double(F) * F);
  const double h = kTwoPi / Mr;
  const std::size_t cells = std::size_t(Mr) * Mr;
  constexpr int kMaxL = 48;  // spread ≤ 24 (validate)
  double e3[kMaxL];
  for (int l = 0; l < L; ++l) {
    const double k = l - Msp + 1;
    e3[l] = std::exp(-k * k * h * h / (4 * tau));
  }
  auto node = [&](double u, double& d) {  // θ = m0·h + d; returns m0
    const double theta = kTwoPi * (u - std::floor(u));
    const int m0 = int(std::floor(theta / h));
    d = theta - m0 * h;
    return m0;
  };
  // The footprint's first node m0 − Msp + 1 (unwrapped) and its L weights.
  auto weights = [&](double u, double* w) {
    double d;
    const int m0 = node(u, d);
    const double e2 = std::exp(d * h / (2 * tau));
    double p = std::exp(-d * d / (4 * tau) - (Msp - 1) * d * h / (2 * tau));  // k = −Msp + 1
    for (int l = 0; l < L; ++l) w[l] = p * e3[l], p *= e2;
    return m0 - Msp + 1;
  };
  auto wrap = [Mr](int m) { return ((m % Mr) + Mr) % Mr; };
  // Points by the (wrapped) grid row their footprint starts on, in index order (CSR).
  std::vector<std::uint32_t> start(std::size_t(Mr) + 1, 0), order(n), key(n);
  for (std::size_t j = 0; j < n; ++j) {
    double d;
    key[j] = std::uint32_t(wrap(node(xy[2 * j + 1] / o.extent, d) - Msp + 1));
    ++start[key[j] + 1];
  }
  for (int r = 0; r < Mr; ++r) start[std::size_t(r) + 1] += start[std::size_t(r)];
  {
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (std::size_t j = 0; j < n; ++j) order[fill[key[j]]++] = std::uint32_t(j);
  }
  std::vector<double> grid(cells, 0.0);
  const int band = std::clamp(Mr / 8, 2 * L, 256), bands = (Mr + band - 1) / band;
  tbb::parallel_for(0, bands, [&](int b) {
    const int r0 = b * band, r1 = std::min(Mr, r0 + band);
    double wx[kMaxL], wy[kMaxL];
    // A point whose footprint starts on row u (unwrapped) covers rows u … u + L − 1; those in
    // [r0, r1) are this band's. Each of its rows is reached from exactly one u in this range.
    for (int u = r0 - L + 1; u < r1; ++u) {
      const std::size_t k = std::size_t(wrap(u));
      const int a0 = std::max(0, r0 - u), a1 = std::min(L, r1 - u);
      for (std::uint32_t t = start[k]; t < start[k + 1]; ++t) {
        const std::size_t j = order[t];
        const int sx = weights(xy[2 * j] / o.extent, wx);
        weights(xy[2 * j + 1] / o.extent, wy);
        const bool inside = sx >= 0 && sx + L <= Mr;
        for (int a = a0; a < a1; ++a) {
          double* row = grid.data() + std::size_t(u + a) * Mr;
          const double wa = wy[a];
          if (inside) {
            double* g = row + sx;
            for (int c = 0; c < L; ++c) g[c] += wa * wx[c];
          } else {
            for (int c = 0; c < L; ++c) row[wrap(sx + c)] += wa * wx[c];
          }
        }
      }
    }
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
