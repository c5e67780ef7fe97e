#pragma once
// Shared pieces of the bbn subcommands: domain specs, threads, progress bars, reports.
#include <tbb/global_control.h>
#include <CLI/CLI.hpp>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "bbn/analysis/spacing.hpp"
#include "bbn/core/progress.hpp"
#include "bbn/domain/planar_domain.hpp"
#include "bbn/synthesis/relaxation.hpp"

namespace bbn::cli {

/// --domain square|torus|image:PATH with --feature step|ramp|circle|grey|rgb.
struct DomainArgs {
  std::string domain = "square";
  std::string feature;  // empty: none (square/torus) or grey (image)
  int resolution = 1024;
  void add_to(CLI::App& app, bool domain_required);
};
struct LoadedDomain {
  PlanarDomain domain;
  std::string kind;     // square | torus | image
  std::string feature;  // none | step | ramp | circle | grey | rgb
  std::string path;     // image path
  Periodicity periodicity() const { return {domain.toroidal(), domain.width(), domain.height()}; }
};
LoadedDomain load_domain(const DomainArgs& a);

/// "inf", "infinity" or a positive number.
double parse_sigma_v(const std::string& s);
std::string sigma_to_string(double s);
nlohmann::json sigma_json(double s);

/// --threads K (0 = all cores): limits TBB for the lifetime of the returned object.
std::unique_ptr<tbb::global_control> limit_threads(int threads);
int thread_count();

/// A progress bar on stderr when it is a terminal; nothing otherwise.
ProgressCallback progress_bar(const std::string& label);
void end_progress();

/// Peak resident memory of this process, in MiB.
double peak_memory_mib();

/// The keys every report carries (issue 2's contract): command, n, seconds, samples_per_second,
/// sigma_p, sigma_v ("inf" when infinite), seed (null when none) and threads.
void add_run_keys(nlohmann::json& report, const std::string& command, std::size_t n, double seconds,
                  const BilateralMetric& metric, const nlohmann::json& seed, int threads);

/// Writes a JSON report atomically (pretty-printed).
void write_report(const std::string& path, const nlohmann::json& j);

/// The relaxation keys of a report (`relax`, `init` if given, iterations, energies, swaps).
void add_relaxation(nlohmann::json& report, const std::string& method, const std::string& init,
                    const RelaxationResult& relaxed);

/// Adds ρ (bilateral, over A_M) and ρ spatial (over the domain's area) of a sample set.
void add_spacing(nlohmann::json& report, const SampleSet& s, const LoadedDomain& d,
                 const BilateralMetric& metric);

// Subcommands: each registers itself and its callback.
void register_sample(CLI::App& app);
void register_stipple(CLI::App& app);
void register_analyze(CLI::App& app);
void register_compare(CLI::App& app);

}  // namespace bbn::cli
