#pragma once
// What `bbn stipple` and the Python module's bbn.stipple share beyond the options (StippleLook,
// stipple_args.hpp): the report of one stippling, so that both name and compute its keys alike.
#include <nlohmann/json.hpp>
#include <string>

#include "bbn/apps/stipple.hpp"
#include "bbn/apps/stipple_page.hpp"
#include "bbn/apps/stipple_tone.hpp"
#include "stipple_args.hpp"

namespace bbn::cli {

/// The outputs a report names: the image read ("" is reported as given) and the SVG and PNG
/// written ("": none, reported as null).
struct StippleReportNames {
  std::string image, svg, png;
};

/// The report keys every stippling has: the run keys (add_run_keys), the image and its size, the
/// metric, tone (gamma, tone_curve, tone), conflict, feature, color, dots, max_size_ratio,
/// rho_target, the maximal set's keys (with o.maximal), size_rule (variable dots), the dot sizes,
/// mean_darkness, radius, attempts, svg, png, the measures (add_measures; returned in `measures`
/// when not null), page and ρ (add_spacing with `spacing_metric`). `toned` is the tone-adjusted
/// image (adjust_tone(image, o.tone)), what the measures compare the render with. The keys of
/// --anisotropy, --sigma-v-map, --relax, --plotter, the physical sizes and peak_memory_mib are
/// the caller's.
nlohmann::json stipple_report(const StippleResult& r, const StippleOptions& o,
                              const StippleLook& look, const ToneAdjustment& toned,
                              const SvgPage& page, const StippleReportNames& names,
                              const BilateralMetric& spacing_metric,
                              StippleMeasures* measures = nullptr);

}  // namespace bbn::cli
