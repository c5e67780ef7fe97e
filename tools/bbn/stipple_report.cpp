#include "stipple_report.hpp"

#include "common.hpp"

namespace bbn::cli {

nlohmann::json stipple_report(const StippleResult& r, const StippleOptions& o,
                              const StippleLook& look, const ToneAdjustment& toned,
                              const SvgPage& page, const StippleReportNames& names,
                              const BilateralMetric& spacing_metric, StippleMeasures* measures) {
  nlohmann::json j;
  add_run_keys(j, "stipple", r.sampling.samples.size(), r.sampling.seconds, r.bilateral, o.seed,
               r.sampling.threads);
  j["image"] = names.image;
  j["width"] = r.width_px;
  j["height"] = r.height_px;
  j["metric"] = to_string(o.metric);
  j["gamma"] = o.tone.gamma;
  j["tone_curve"] = "importance = darkness of the tone-adjusted image (gamma: darkness^gamma)";
  j["tone"] = tone_json(o.tone, toned.levels);
  j["conflict"] = to_string(stipple_conflict(o));
  j["feature"] = to_string(o.feature);
  j["color"] = o.color;
  j["dots"] = to_string(o.dot_mode);
  j["max_size_ratio"] = o.max_size_ratio;
  j["rho_target"] = o.rho_target;
  if (o.maximal) {
    j["maximal"] = true;
    j["maximal_resolution"] = r.sampling.maximal_resolution;
    j["gap_samples"] = r.sampling.gap_samples;
    j["maximal_runs"] = r.sampling.maximal_runs;
  }
  if (o.dot_mode == DotMode::Variable) j["size_rule"] = to_string(o.size_rule);
  add_dot_sizes(j, r);
  j["mean_darkness"] = r.mean_darkness;
  j["radius"] = r.sampling.radius;
  j["attempts"] = r.sampling.attempts;
  j["svg"] = names.svg.empty() ? nlohmann::json() : nlohmann::json(names.svg);
  j["png"] = names.png.empty() ? nlohmann::json() : nlohmann::json(names.png);
  const StippleMeasures m = measure_stipple(r, luma(toned.image), look.measure_options());
  add_measures(j, m);
  if (measures) *measures = m;
  j["page"] = {{"width", page.width},
               {"height", page.height},
               {"unit", to_string(page.unit)},
               {"image_px_per_mm", page.image_px_per_mm()}};
  LoadedDomain d{r.domain, "image", to_string(o.feature), names.image};
  add_spacing(j, r.sampling.samples, d, spacing_metric);
  return j;
}

}  // namespace bbn::cli
