#pragma once
// Shared pieces of the bbn subcommands: domain specs, threads, progress bars, reports.
#include <tbb/global_control.h>
#include <CLI/CLI.hpp>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "bbn/analysis/spacing.hpp"
#include "bbn/core/progress.hpp"
#include "bbn/domain/planar_domain.hpp"
#include "bbn/io/image.hpp"
#include "bbn/io/output.hpp"
#include "bbn/synthesis/relaxation.hpp"

namespace bbn::cli {

/// True while the command line is only being checked (run_command_line's validate_only, or
/// --dry-run): the subcommands check their options and outputs' names, then return before reading,
/// computing or writing anything.
bool validate_only();
void set_validate_only(bool on);

/// --max-pixels and --downscale, for every command that reads an image.
struct ImageLimitArgs {
  double max_pixels = 100e6;
  bool downscale = false;
  void add_to(CLI::App& app);
  io::ImageLimits limits() const;
};

/// --domain square|torus|image:PATH with --feature step|ramp|circle|grey|rgb, and how the feature
/// field is differentiated (paper, Appendix B; Figure 12): --fit linear|quadratic (the order of the
/// local least-squares fit, FitOrder), --fit-radius R (its ring neighbourhood, pixels, 1–32,
/// default 3) and --gradient bilinear|nearest (GradientLookup: the fitted gradients interpolated
/// between pixel centres, or held constant over each pixel, the discontinuous "wrong" derivative).
struct DomainArgs {
  std::string domain = "square";
  std::string feature;  // empty: none (square/torus) or grey (image)
  int resolution = 1024;
  std::string fit = "quadratic";
  int fit_radius = 3;
  std::string gradient = "bilinear";
  ImageLimitArgs image;
  /// The fit options the domain is built with (InputError for a bad --fit or --gradient).
  FeatureFieldOptions fit_options() const;
  /// Adds fit, fit_radius and gradient to a report when the domain has a feature field.
  void add_fit_keys(nlohmann::json& report, const std::string& loaded_feature) const;
  void add_to(CLI::App& app, bool domain_required);
  /// Checks the combination without reading anything (an image path is only named).
  /// `dense_grid`: the command relaxes on a --resolution grid when the domain has no raster;
  /// `reads_image`: it reads an image of its own as well (--importance IMAGE), under the limits.
  void check(const CLI::App& app, bool dense_grid = false, bool reads_image = false) const;
  /// The image the domain reads, or "" (for OutputSet::add_input).
  std::string image_path() const;
};
struct LoadedDomain {
  PlanarDomain domain;
  std::string kind;     // square | torus | image
  std::string feature;  // none | step | ramp | circle | grey | rgb
  std::string path;     // image path
  Periodicity periodicity() const { return {domain.toroidal(), domain.width(), domain.height()}; }
};
LoadedDomain load_domain(const DomainArgs& a);

/// "inf", "infinity" or a positive number (at least kMinSigmaV).
double parse_sigma_v(const std::string& s);
inline constexpr double kMinSigmaV = 1e-4;

/// --seed: a whole number from 0 to 2⁶⁴ − 1, nothing else.
std::uint64_t parse_seed(const std::string& s);

/// An option given on the command line that has no effect in this combination is an error that
/// says why: "--iterations has no effect without --relax lloyd|ccvt".
void no_effect_unless(const CLI::App& app, const std::string& option, bool has_effect,
                      const std::string& why);

/// --max-samples: refuses a sample count whose memory would exceed it, naming the estimate.
struct SampleLimitArgs {
  double max_samples = 20e6;
  void add_to(CLI::App& app);
  void check(long long n, const std::string& what) const;
};
/// Estimated peak memory of a run with n samples (bytes), from measured runs (docs/RELIABILITY.md).
double estimated_bytes(double n);
std::string sigma_to_string(double s);
nlohmann::json sigma_json(double s);

/// --threads K (0 = all cores; more than the machine has run as many as it has, and the report's
/// `threads` says how many ran): limits TBB for the lifetime of the returned object.
std::unique_ptr<tbb::global_control> limit_threads(int threads);
int thread_count();
inline constexpr const char* kThreadsHelp =
    "threads (0 = all cores; more than the machine's cores run as many as it has: the report's "
    "threads says how many ran; the output is the same whatever the count)";

/// A progress bar on stderr when it is a terminal; nothing otherwise.
ProgressCallback progress_bar(const std::string& label);
/// The same with `detail()` printed after the percentage (e.g. "12.5 frames/s").
ProgressCallback progress_bar(const std::string& label, std::function<std::string()> detail);
void end_progress();

/// Peak resident memory of this process, in MiB.
double peak_memory_mib();

/// The keys every report carries (issue 2's contract): command, n, seconds, samples_per_second,
/// sigma_p, sigma_v ("inf" when infinite), seed (null when none) and threads.
void add_run_keys(nlohmann::json& report, const std::string& command, std::size_t n, double seconds,
                  const BilateralMetric& metric, const nlohmann::json& seed, int threads);

/// A JSON report's bytes (pretty-printed), for OutputSet::put.
std::string report_bytes(const nlohmann::json& j);

/// Prints the paths a run wrote on standard output, one a line, unless one of its outputs is
/// standard output itself.
void print_written(const io::OutputSet& out, const std::vector<std::string>& paths);

/// The relaxation keys of a report (`relax`, `init` if given, iterations, energies, swaps).
void add_relaxation(nlohmann::json& report, const std::string& method, const std::string& init,
                    const RelaxationResult& relaxed);

/// Adds ρ (bilateral, over A_M) and ρ spatial (over the domain's area) of a sample set.
void add_spacing(nlohmann::json& report, const SampleSet& s, const LoadedDomain& d,
                 const BilateralMetric& metric);

// Subcommands: each registers itself and its callback.
void register_sample(CLI::App& app);
void register_stipple(CLI::App& app);
void register_mesh(CLI::App& app);
void register_analyze(CLI::App& app);
void register_compare(CLI::App& app);
void register_video(CLI::App& app);
void register_animate(CLI::App& app);
void register_render(CLI::App& app);

}  // namespace bbn::cli
