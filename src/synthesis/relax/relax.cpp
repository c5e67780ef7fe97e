// The public entry point relax(): validation, the initial sites, and the dispatch to Lloyd
// (L-BFGS or Anderson) or CCVT.
#include <fmt/format.h>
#include <tbb/task_arena.h>

#include <chrono>
#include <cmath>
#include <limits>

#include "bbn/core/error.hpp"
#include "internal.hpp"

namespace bbn {

RelaxationMethod parse_relaxation_method(const std::string& name) {
  if (name == "lloyd") return RelaxationMethod::Lloyd;
  if (name == "ccvt") return RelaxationMethod::Ccvt;
  throw InputError(fmt::format("unknown relaxation '{}': use lloyd or ccvt", name));
}
const char* to_string(RelaxationMethod m) {
  return m == RelaxationMethod::Lloyd ? "lloyd" : "ccvt";
}

namespace relaxation {

void require_sites_fit(const DiscreteDomain& d, const SampleSet& sites, const char* what) {
  if (sites.position_dim != d.position_dim())
    throw InputError(fmt::format("{}: the domain has {}-D positions, the sites {}-D", what,
                                 d.position_dim(), sites.position_dim));
  if (!d.metric().spatial_only() && d.feature_dim() > 0 && sites.feature_dim != d.feature_dim())
    throw InputError(fmt::format("{}: the domain has {} feature channels, the sites {}", what,
                                 d.feature_dim(), sites.feature_dim));
}

namespace {

// A surface site: 3 finite coordinates inside the dense points' padded bounding box.
void validate_surface_positions(const DiscreteDomain& d, const SampleSet& s) {
  for (std::size_t i = 0; i < s.size(); ++i) {
    const double* p = &s.positions[3 * i];
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]))
      throw InputError(fmt::format("site {} has a non-finite position", i));
    if (!d.contains(p))
      throw InputError(fmt::format(
          "site {} at ({}, {}, {}) lies outside the surface's bounding box: were the points made "
          "for another surface?",
          i, p[0], p[1], p[2]));
  }
}

void validate_sites(const DiscreteDomain& d, const SampleSet& s, const RelaxationOptions& o) {
  if (s.position_dim != d.position_dim())
    throw InputError(fmt::format("relaxation needs {}-D positions on this domain, got {}-D",
                                 d.position_dim(), s.position_dim));
  if (s.empty()) throw InputError("relaxation needs at least one site");
  if (s.size() > d.size())
    throw InputError(
        fmt::format("{} sites but only {} dense points: use fewer sites or a finer domain",
                    s.size(), d.size()));
  if (s.size() >= std::numeric_limits<Index>::max() ||
      d.size() >= std::numeric_limits<Index>::max())
    throw InputError("too many sites or dense points for 32-bit indices");
  if (o.iterations < 1)
    throw InputError(fmt::format("iterations must be >= 1, got {}", o.iterations));
  if (o.max_swap_passes < 1 || o.backtracks < 0 || o.power_iterations < 0 || o.anderson_depth < 0 ||
      o.anderson_depth > 64 || o.lbfgs_memory < 0 || o.lbfgs_memory > 64)
    throw InputError(
        "max_swap_passes must be >= 1, backtracks and power_iterations >= 0, anderson_depth and "
        "lbfgs_memory in [0, 64]");
  if (!(o.min_separation >= 0 && o.min_separation < 1))
    throw InputError(fmt::format("min_separation must be in [0, 1), got {}", o.min_separation));
  if (!(o.relocate_below >= 0 && o.relocate_below < 1))
    throw InputError(fmt::format("relocate_below must be in [0, 1), got {}", o.relocate_below));
  if (!(o.relocate_first >= 0 && o.relocate_first < 1))
    throw InputError(fmt::format("relocate_first must be in [0, 1), got {}", o.relocate_first));
  if (!(o.over_relaxation >= 1 && o.over_relaxation < 2))
    throw InputError(fmt::format("over_relaxation must be in [1, 2), got {}", o.over_relaxation));
  if (d.position_dim() == 3) return validate_surface_positions(d, s);
  const double eps = 1e-9 * std::max(d.width(), d.height());
  for (std::size_t i = 0; i < s.size(); ++i) {
    const double x = s.positions[2 * i], y = s.positions[2 * i + 1];
    if (!std::isfinite(x) || !std::isfinite(y))
      throw InputError(fmt::format("site {} has a non-finite position", i));
    if (x < -eps || y < -eps || x > d.width() + eps || y > d.height() + eps)
      throw InputError(fmt::format(
          "site {} at ({}, {}) lies outside the domain [0, {}] × [0, {}]: were the points made "
          "for another domain?",
          i, x, y, d.width(), d.height()));
  }
}

}  // namespace
}  // namespace relaxation

using namespace relaxation;

RelaxationResult relax(const DiscreteDomain& d, const SampleSet& initial,
                       const RelaxationOptions& o) {
  validate_sites(d, initial, o);
  const auto t0 = std::chrono::steady_clock::now();
  RelaxationResult r;
  r.threads = tbb::this_task_arena::max_concurrency();
  SampleSet& s = r.samples;
  s = SampleSet(d.position_dim(), d.feature_dim());
  s.positions = initial.positions;
  s.features.resize(initial.size() * d.feature_dim());
  for (std::size_t i = 0; i < initial.size(); ++i) {  // the given features are ignored
    d.project(site_position(s, i));
    d.feature_at(site_position(s, i),
                 site_feature(s, i) ? &s.features[i * d.feature_dim()] : nullptr);
  }
  std::vector<Index> owner = voronoi_assign(d, s, {}, &r.energy_before);
  const double sep = o.min_separation * hexagonal_spacing(d.total_mass(), double(s.size()));
  if (o.method == RelaxationMethod::Lloyd && d.position_dim() == 3) {
    surface_lloyd(d, s, owner, o, sep, r);
  } else if (o.method == RelaxationMethod::Lloyd && d.metric().spatial_only() &&
             o.lbfgs_memory > 0 && !d.anisotropic()) {
    // (With J̇ the smooth energy of lbfgs_lloyd, exact sub-pixel Voronoi polygons of the
    // isotropic distance, is not the energy; σv = ∞ Lloyd is then the Anderson map below.)
    lbfgs_lloyd(d, s, owner, o, r);
  } else if (o.method == RelaxationMethod::Lloyd) {
    anderson_lloyd(d, s, owner, o, sep, r);
  } else {
    run_ccvt(d, s, owner, o, sep, r);
  }
  r.owner = std::move(owner);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace bbn
