// Bilateral dart throwing. See docs/ARCHITECTURE.md ("Dart throwing") for the design; in short:
//
// * Everything is measured on the lifted manifold M: positions are divided by σp, features by σv,
//   and the conflict test is the exact bilateral distance of Eq. 1 (no Jacobian approximation).
// * Darts are drawn per grid cell, in proportion to the cell's lifted (and importance-weighted)
//   area ∫ importance·√det(JᵀJ) dp, so that the samples are uniform on M rather than in the domain.
// * Cells have side r_min/√2 (a cell holds at most one sample when σv = ∞) and are visited in
//   rounds; a cell dies when it is covered (its corners lie inside one conflict ball) or after a
//   run of failed darts, so the work per sample stays bounded near saturation.
// * Neighbour search: each cell is also a column of a lifted-space grid whose samples are kept
//   sorted by their principal feature coordinate w = a·v/σv (|a| = 1). Since |Δw| ≤ |Δv|/σv, the
//   walk along a column skips every sample outside the window |Δw| < threshold: the feature part
//   prunes the search, instead of a positions-only grid that is "too conservative" (paper, §7).
// * Parallelism: cells are grouped in tiles at least one conflict radius wide; tiles of one parity
//   colour never interact, so they are processed concurrently, one colour a phase, 4–16 phases a
//   round, the phases run as a wavefront over bands of tile rows (Run::setup_bands). Every random
//   draw comes from a stream seeded by (seed, round, phase, tile), and the output is in cell order,
//   so the result does not depend on the number of threads.
#include "bbn/synthesis/dart_throwing.hpp"

#include <fmt/format.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>

#include "bbn/core/error.hpp"
#include "bbn/core/rng.hpp"
#include "bbn/domain/anisotropy_field.hpp"
#include "bbn/domain/sigma_v_map.hpp"
#include "dart/columns.hpp"
#include "dart/driver.hpp"
#include "dart/maximal_target.hpp"
#include "dart/planar_cull.hpp"
#include "dart/planar_ellipse.hpp"
#include "dart/planar_fast.hpp"
#include "dart/planar_finish.hpp"
#include "dart/planar_fixed.hpp"
#include "dart/planar_maximal.hpp"
#include "dart/planar_plan.hpp"
#include "dart/planar_run.hpp"

namespace bbn {

namespace {

using dart::Plan;
using dart::plan_cells;
using dart::plan_feature_bounds;
using dart::plan_rnear;
using dart::Run;

// One run at the plan's radius. With fixed samples (positions, F×2) they enter the run first and
// come out first, unchanged, with the features and radii the run evaluated for them.
template <int D>
bool run_planar(const Plan& P, std::size_t target, bool parallel, const ProgressCallback& progress,
                std::span<const double> fixed, DartThrowingResult& out) {
  const std::size_t nf = fixed.size() / 2;
  SampleSet s(2, P.nv);
  s.positions.assign(fixed.begin(), fixed.end());
  s.features.resize(std::size_t(P.nv) * nf);
  if (P.adaptive) s.radius.resize(nf);
  std::vector<dart::Dart<D>> darts(nf);
  tbb::parallel_for(std::size_t(0), nf, [&](std::size_t i) {
    // s.data() + offset, not &s[…]: without features the vector is empty.
    darts[i] = dart::fixed_dart<D>(P, fixed[2 * i], fixed[2 * i + 1],
                                   s.features.data() + std::size_t(P.nv) * i);
    if (P.adaptive) s.radius[i] = darts[i].r;
  });
  bool reached = true;
  std::size_t n = 0;
  if (nf < target) {
    Run<D> run(P, target, parallel);
    run.place_fixed(darts);
    if (P.maximal_h > 0) run.set_maximal(P.maximal_h);
    reached = run.run(progress, out.rounds);
    out.attempts += run.attempts();
    out.gap_samples = run.gap_samples();
    n = run.count();
    const auto& q = run.lifted();
    s.positions.resize(2 * (nf + n));
    s.features.resize(std::size_t(P.nv) * (nf + n));
    if (P.adaptive) s.radius.insert(s.radius.end(), run.radii().begin(), run.radii().end());
    tbb::parallel_for(std::size_t(0), n, [&](std::size_t i) {
      const double x = q[i * D] * P.metric.sigma_p, y = q[i * D + 1] * P.metric.sigma_p;
      s.positions[2 * (nf + i)] = x, s.positions[2 * (nf + i) + 1] = y;
      if (P.nv > 0) P.domain->feature(x, y, &s.features[std::size_t(P.nv) * (nf + i)]);
    });
  }
  out.samples = std::move(s);
  out.fixed = nf;
  return reached;
}

// The importance that counts as full, after validating the field against the domain: the field's
// maximum, or importance_max when given (values above it count as full).
double full_importance(const PlanarDomain& domain, const DartThrowingOptions& opt) {
  const Raster& I = *opt.importance;
  if (!domain.has_raster() || I.width != domain.raster_width() ||
      I.height != domain.raster_height() || I.channels != 1)
    throw InputError("the importance field must be one channel on the domain's pixel grid");
  if (!(opt.importance_max >= 0) || !std::isfinite(opt.importance_max))
    throw InputError(
        fmt::format("importance_max must be finite and >= 0, got {}", opt.importance_max));
  float imax = 0;
  for (float v : I.data) {
    if (!std::isfinite(v)) throw InputError("the importance field contains NaN or infinity");
    imax = std::max(imax, v);
  }
  if (!(imax > 0)) throw InputError("the importance field is zero everywhere: nothing to sample");
  return opt.importance_max > 0 ? opt.importance_max : double(imax);
}

// importance_eff of a pixel: its share of the full importance, at most 1, at least the floor.
double importance_eff(float importance, double full, double floor_importance) {
  return std::max(std::min(double(importance) / full, 1.0), floor_importance);
}
// r(s)/r0 of a pixel, and r(s) for r0: what the per-pixel rasters hold.
float radius_unit(double ieff) {
  return float(1.0 / std::sqrt(ieff));
}
float radius_at(float unit, double r0) {
  return float(unit * r0);
}

// r(s)/r0 per pixel for an importance field (validated here), empty when uniform; `density` (the
// area element, or empty for flat 1) is multiplied by importance_eff when given.
Raster radius_ratio(const PlanarDomain& domain, const DartThrowingOptions& opt, Raster* density) {
  if (!opt.importance) return {};
  const Raster& I = *opt.importance;
  const double full = full_importance(domain, opt);
  const double floor_importance = 1.0 / (opt.max_radius_ratio * opt.max_radius_ratio);
  if (density && density->empty()) *density = Raster(I.width, I.height, 1, 1.f);
  Raster runit(I.width, I.height, 1);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, I.pixels(), 4096), [&](const auto& r) {
    for (std::size_t i = r.begin(); i != r.end(); ++i) {
      const double ieff = importance_eff(I.data[i], full, floor_importance);
      if (density) density->data[i] = I.data[i] > 0 ? float(density->data[i] * ieff) : 0.f;
      runit.data[i] = radius_unit(ieff);
    }
  });
  return runit;
}

// r(s) per pixel for r0 (the plan's radius raster).
Raster radius_raster(const Raster& runit, double r0) {
  Raster rpix = runit;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, rpix.data.size(), 4096), [&](const auto& r) {
    for (std::size_t i = r.begin(); i != r.end(); ++i) rpix.data[i] = radius_at(rpix.data[i], r0);
  });
  return rpix;
}

// Fixed samples: planar positions inside the domain, with a given radius.
void check_fixed(const PlanarDomain& domain, const DartThrowingOptions& opt,
                 std::span<const double> p, const char* what) {
  if (!(opt.radius > 0)) throw InputError(fmt::format("{} need a given radius (radius > 0)", what));
  for (std::size_t i = 0; i + 1 < p.size(); i += 2)
    if (!domain.contains(p[i], p[i + 1]))
      throw InputError(
          fmt::format("{}: sample {} at ({}, {}) lies outside the domain [0, {}) × "
                      "[0, {})",
                      what, i / 2, p[i], p[i + 1], domain.width(), domain.height()));
}

}  // namespace

namespace dart {

void validate_options(const DartThrowingOptions& opt) {
  opt.metric.validate();
  const bool maximal = opt.maximal || opt.maximal_target > 0;  // N is an output
  if (opt.target_count == 0 && !maximal) throw InputError("the sample count N must be at least 1");
  if (opt.target_count > (std::size_t(1) << 31) && !maximal)
    throw InputError(fmt::format("N = {} is more than bbn supports (2^31)", opt.target_count));
  if (!(opt.radius >= 0) || !std::isfinite(opt.radius))
    throw InputError(fmt::format("the radius must be positive, got {}", opt.radius));
  if (!(opt.rho_target > 0 && opt.rho_target < 1))
    throw InputError(fmt::format("rho_target must be in (0, 1), got {}", opt.rho_target));
  if (!(opt.max_radius_ratio >= 1))
    throw InputError(fmt::format("max_radius_ratio must be >= 1, got {}", opt.max_radius_ratio));
  if (maximal) {
    if (!(opt.maximal_resolution > 0 && opt.maximal_resolution <= 1))
      throw InputError(
          fmt::format("the maximal resolution must be in (0, 1] (a fraction of r), got {}",
                      opt.maximal_resolution));
    if (opt.maximal_target > (std::size_t(1) << 31))
      throw InputError(
          fmt::format("maximal target {} is more than bbn supports (2^31)", opt.maximal_target));
    if (!(opt.maximal_tolerance > 0) || !std::isfinite(opt.maximal_tolerance))
      throw InputError(
          fmt::format("the maximal tolerance must be positive, got {}", opt.maximal_tolerance));
    if (opt.maximal_target > 0 && opt.radius > 0)
      throw InputError("maximal sampling: give a radius or a maximal target, not both");
    if (opt.maximal_target == 0 && !(opt.radius > 0))
      throw InputError(
          "maximal sampling needs a radius or a maximal target (the count is an output)");
  }
}

int threads() {
  return int(std::min<std::size_t>(
      std::size_t(tbb::this_task_arena::max_concurrency()),
      tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism)));
}

}  // namespace dart

namespace {

// The dart density importance_eff · √det(JᵀJ) per pixel (flat regions at full importance: 1;
// empty when uniform and without features), r(s)/r0 per pixel (adaptive only), A_M and the
// importance-weighted area, all in lifted units. Computed once per run (and by
// dart_weighted_area, so that a caller's W_t is the run's).
struct DartDensities {
  Raster density, runit;
  double lifted_area = 0, weighted_area = 0;
};
DartDensities dart_densities(const PlanarDomain& domain, const DartThrowingOptions& opt) {
  DartDensities d;
  const double sp = opt.metric.sigma_p, px2 = domain.pixel_size() * domain.pixel_size() / (sp * sp);
  const bool lifted = !opt.metric.spatial_only() && domain.feature_dim() > 0;
  // The area element per pixel, computed once: it gives A_M and the dart density.
  // With J̇ the area element is √det(M/σp² + GᵀG/σv²) (domain/anisotropy_field.hpp), on the
  // domain's pixel grid, or on the field's when the domain has none.
  const AnisotropyField* F = opt.anisotropy;
  // With a σv map the feature term is weighted by k(x) (domain/sigma_v_map.hpp).
  d.density = F        ? anisotropic_area_element_raster(domain, opt.metric, *F)
              : lifted ? (opt.sigma_v_map
                              ? sigma_v_area_element_raster(domain, opt.metric, *opt.sigma_v_map)
                              : domain.area_element_raster(opt.metric))
                       : Raster();
  const double cell2 =
      F && !domain.has_raster()
          ? domain.width() / d.density.width * domain.height() / d.density.height / (sp * sp)
          : px2;
  if (d.density.empty()) {
    d.lifted_area = domain.lifted_area(opt.metric);
  } else {
    double s = 0;
    for (float v : d.density.data) s += v;
    d.lifted_area = s * cell2;
  }
  d.runit = radius_ratio(domain, opt, &d.density);
  if (!d.density.empty() && !opt.importance) {
    d.weighted_area = d.lifted_area;  // the same density, summed above
  } else if (!d.density.empty()) {
    double s = 0;
    for (float v : d.density.data) s += v;
    d.weighted_area = s * cell2;
  } else {
    d.weighted_area = domain.width() / sp * domain.height() / sp;
  }
  return d;
}

// A σv map: on a domain with features, with finite σv, and not yet with anisotropy or fixed
// samples (InputError).
void check_sigma_v_map(const PlanarDomain& domain, const DartThrowingOptions& opt) {
  if (!opt.sigma_v_map) return;
  if (opt.metric.spatial_only())
    throw InputError("a σv map needs a finite σv (with σv = inf there are no features to weigh)");
  opt.sigma_v_map->check_fits(domain);
  if (opt.anisotropy) throw InputError("a σv map does not combine with anisotropy yet");
  if (opt.fixed) throw InputError("a σv map does not take fixed samples yet");
}

}  // namespace

double dart_weighted_area(const PlanarDomain& domain, const DartThrowingOptions& options) {
  options.metric.validate();
  check_sigma_v_map(domain, options);
  return dart_densities(domain, options).weighted_area;
}

DartThrowingResult throw_darts(const PlanarDomain& domain, const DartThrowingOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  dart::validate_options(opt);

  Plan P;
  P.domain = &domain;
  P.metric = opt.metric;
  P.rule = opt.conflict;
  P.torus = domain.toroidal();
  P.nv = domain.feature_dim();
  P.nv_lift = opt.metric.spatial_only() ? 0 : P.nv;
  P.seed = opt.seed;
  P.max_failures = std::max(1, opt.max_failures);
  // Maximal runs: the gap pass finds what the rounds leave, exactly, so the rounds stop sooner
  // (docs/BENCHMARKS.md, "Maximal sampling (issue 19)").
  if (opt.maximal || opt.maximal_target > 0)
    P.max_failures = std::min(P.max_failures, dart::kMaximalFailures);
  const double sp = opt.metric.sigma_p;
  P.W = domain.width() / sp, P.H = domain.height() / sp;

  DartThrowingResult result;
  std::span<const double> fixed;
  if (opt.fixed) {
    if (opt.fixed->position_dim != 2)
      throw InputError(fmt::format("fixed samples must have 2-D positions, got position_dim {}",
                                   opt.fixed->position_dim));
    if (opt.fixed->positions.size() % 2)
      throw InputError(fmt::format("fixed samples: {} coordinates are not (x, y) pairs",
                                   opt.fixed->positions.size()));
    fixed = opt.fixed->positions;
    check_fixed(domain, opt, fixed, "fixed samples");
  }
  if (opt.anisotropy) {
    const AnisotropyField& F = *opt.anisotropy;
    F.check_fits(domain);
    if (opt.fixed) throw InputError("anisotropic dart throwing does not take fixed samples yet");
    if (!domain.has_raster() &&
        std::abs(F.width() / F.grid_width() - F.height() / F.grid_height()) >
            1e-9 * F.width() / F.grid_width())
      throw InputError(fmt::format("anisotropy field: its {}x{} pixels over {} x {} are not square",
                                   F.grid_width(), F.grid_height(), F.width(), F.height()));
    P.aniso = &F;
    P.lambda_lo = F.min_eigenvalue();
    P.reach = 1 / std::sqrt(P.lambda_lo);
  }
  check_sigma_v_map(domain, opt);
  if (opt.sigma_v_map) {
    const SigmaVMap& M = *opt.sigma_v_map;
    P.svmap = &M;
    // The walk's window needs k̄ ≥ (k_dart + k_lo)/2: a float interpolation may undershoot the
    // smallest pixel by ulps, so a varying map's minimum is padded down.
    P.k_lo = M.k_min() < M.k_max() ? M.k_min() * (1 - 1e-6f) : M.k_min();
  }
  const DartDensities dens = dart_densities(domain, opt);
  const Raster& density = dens.density;
  const Raster& runit = dens.runit;  // r(s)/r0 per pixel
  result.lifted_area = dens.lifted_area;
  result.weighted_area = dens.weighted_area;
  Raster rpix;
  P.adaptive = !runit.empty();
  if (!density.empty()) {
    P.density = density.data.data();
    P.pw = density.width, P.ph = density.height;
    P.to_pixel =
        domain.has_raster() ? sp / domain.pixel_size() : sp * density.width / domain.width();
  }

  // Maximal: the rounds run until nothing is live (a target they never reach), then the gap pass.
  const bool maximal = opt.maximal || opt.maximal_target > 0;
  const std::size_t N = maximal ? std::size_t(1) << 40 : opt.target_count;
  double r0 = opt.radius > 0 ? opt.radius
              : maximal      ? dart::kMaximalRho *
                              hexagonal_spacing(result.weighted_area, double(opt.maximal_target))
                        : opt.rho_target * hexagonal_spacing(result.weighted_area, double(N));
  dart::MaximalSearch search(opt.maximal_target, opt.maximal_tolerance);
  DartThrowingResult best;
  result.threads = dart::threads();
  const bool parallel = result.threads > 1;
  for (;;) {
    P.r0 = r0;
    P.maximal_h = maximal ? opt.maximal_resolution * r0 : 0;
    P.r_max = P.adaptive ? r0 * opt.max_radius_ratio : r0;
    if (P.adaptive) rpix = radius_raster(runit, r0);
    const double c0 = r0 / std::sqrt(2.0);
    if (P.torus) {
      // Cells as close to c0 as the period allows; an even number of tiles per axis (parity
      // colours must alternate across the seam), each tile at least r_max wide.
      const double reach = P.r_max * P.reach;  // the farthest a conflict can be (Euclidean)
      for (P.t = std::max(1, int(std::ceil(reach / c0)));; ++P.t) {
        auto tiles = [&](double extent) {
          int n = std::max(2, int(std::ceil(extent / (P.t * c0))));
          return n + (n & 1);
        };
        P.ntx = tiles(P.W), P.nty = tiles(P.H);
        const bool wide =
            (P.W / P.ntx >= reach || P.ntx == 2) && (P.H / P.nty >= reach || P.nty == 2);
        if (wide) break;
      }
      P.nx = P.ntx * P.t, P.ny = P.nty * P.t;
      P.cx = P.W / P.nx, P.cy = P.H / P.ny;
    } else {
      P.t = std::max(1, int(std::ceil(P.r_max * P.reach / c0)));
      P.cx = P.cy = c0;
      P.ntx = int(std::ceil(P.W / (P.t * c0))), P.nty = int(std::ceil(P.H / (P.t * c0)));
      P.nx = P.ntx * P.t, P.ny = P.nty * P.t;
    }
    if (double(P.nx) * P.ny > 4e9)
      throw InputError(fmt::format("radius {} is too small for this domain", r0));
    plan_cells(P);
    if (P.adaptive) {
      P.r_pixel = rpix.data.data();
      plan_rnear(P);
      if (!fixed.empty()) {
        std::vector<std::array<double, 3>> xyr(fixed.size() / 2);
        for (std::size_t i = 0; i < xyr.size(); ++i) {
          const double X = fixed[2 * i] / sp, Y = fixed[2 * i + 1] / sp;
          xyr[i] = {X, Y, P.r_pixel[P.pixel_index(X, Y)]};
        }
        dart::plan_fixed_radii(P, xyr);
      }
    }
    if (P.nv_lift > 0) plan_feature_bounds(P);
    if (P.aniso) dart::plan_metric_bounds(P);
    // One instantiation per lifted dimension 2 + nv (nv ≤ 4 is checked by PlanarDomain).
    using Runner = bool (*)(const Plan&, std::size_t, bool, const ProgressCallback&,
                            std::span<const double>, DartThrowingResult&);
    static constexpr Runner kRun[] = {run_planar<2>, run_planar<3>, run_planar<4>, run_planar<5>,
                                      run_planar<6>};
    if (P.nv_lift > 4) throw InputError("at most 4 feature channels are supported");
    const bool reached = kRun[P.nv_lift](P, N, parallel, opt.progress, fixed, result);
    if (maximal) {
      if (opt.maximal_target == 0) break;
      // The closest run so far is kept (its samples, gap samples and rounds).
      if (search.record(r0, result.samples.size())) {
        best.samples = std::move(result.samples);
        best.gap_samples = result.gap_samples, best.rounds = result.rounds;
      }
      if (!search.done()) {
        r0 = search.next();
        continue;
      }
      result.samples = std::move(best.samples);
      result.gap_samples = best.gap_samples, result.rounds = best.rounds;
      result.maximal_runs = search.runs();
      r0 = search.best_radius();
      break;
    }
    if (reached || opt.radius > 0 || result.restarts >= opt.max_restarts) {
      result.saturated = !reached;
      break;
    }
    ++result.restarts;
    const double shrink = 0.97;
    r0 *= shrink;
  }
  result.radius = r0;
  if (maximal) result.maximal_resolution = opt.maximal_resolution * r0;
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

SampleSet evaluate_samples(const PlanarDomain& domain, const DartThrowingOptions& opt,
                           std::span<const double> positions) {
  dart::validate_options(opt);
  if (positions.size() % 2)
    throw InputError(
        fmt::format("evaluate_samples: {} coordinates are not (x, y) pairs", positions.size()));
  check_fixed(domain, opt, positions, "evaluate_samples");
  // The radius raster's value at each position's pixel, computed for that pixel alone (the same
  // expressions as radius_ratio and radius_raster, so the same floats).
  Plan P;
  P.domain = &domain;
  P.metric = opt.metric;
  P.nv = domain.feature_dim();
  P.r0 = opt.radius;
  const bool adaptive = opt.importance != nullptr;
  const double full = adaptive ? full_importance(domain, opt) : 0;
  const double floor_importance = 1.0 / (opt.max_radius_ratio * opt.max_radius_ratio);
  if (adaptive) {
    P.pw = opt.importance->width, P.ph = opt.importance->height;
    P.to_pixel = opt.metric.sigma_p / domain.pixel_size();
  }
  const std::size_t n = positions.size() / 2;
  SampleSet s(2, P.nv);
  s.positions.assign(positions.begin(), positions.end());
  s.features.resize(std::size_t(P.nv) * n);
  if (adaptive) s.radius.resize(n);
  tbb::parallel_for(std::size_t(0), n, [&](std::size_t i) {
    const auto d = dart::fixed_dart<2>(P, positions[2 * i], positions[2 * i + 1],
                                       s.features.data() + std::size_t(P.nv) * i);
    if (adaptive) {
      const float I = opt.importance->data[P.pixel_index(d.q[0], d.q[1])];
      s.radius[i] = radius_at(radius_unit(importance_eff(I, full, floor_importance)), P.r0);
    }
  });
  return s;
}

}  // namespace bbn
