// A consumer of the installed package: bilateral blue noise on a step edge, checked and measured.
#include <bbn/analysis/spacing.hpp>
#include <bbn/synthesis/dart_throwing.hpp>
#include <cstdio>

int main() {
  const auto domain = bbn::PlanarDomain::analytic(bbn::AnalyticFeature::Step, /*toroidal=*/false);
  bbn::DartThrowingOptions o;
  o.target_count = 2000;
  o.metric = bbn::BilateralMetric{1.0, 9.0};  // σp, σv of Eq. 1
  o.seed = 7;
  const bbn::DartThrowingResult r = bbn::throw_darts(domain, o);
  const auto area = domain.lifted_area(o.metric);
  const bbn::SpacingReport s = bbn::spacing(r.samples, o.metric, area);
  const std::size_t bad = bbn::count_conflicts(r.samples, o.metric, r.radius, o.conflict);
  std::printf("samples %zu radius %.6f rho %.4f conflicts %zu\n", r.samples.size(), r.radius, s.rho,
              bad);
  return r.samples.size() == o.target_count && bad == 0 ? 0 : 1;
}
