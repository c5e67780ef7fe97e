#include "common.hpp"

#include <fmt/format.h>
#include <sys/resource.h>
#include <tbb/global_control.h>
#include <tbb/task_arena.h>
#include <unistd.h>

#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>

#include "bbn/core/error.hpp"
#include "bbn/io/image.hpp"

namespace bbn::cli {

namespace {
bool g_validate_only = false;
}
bool validate_only() {
  return g_validate_only;
}
void set_validate_only(bool on) {
  g_validate_only = on;
}

void ImageLimitArgs::add_to(CLI::App& app) {
  app.add_option("--max-pixels", max_pixels,
                 "largest image decoded, in pixels (width × height); checked from the file's "
                 "header before any pixel memory is allocated")
      ->capture_default_str()
      ->check(CLI::Range(4.0, 1e12));
  app.add_flag("--downscale", downscale,
               "fit an image larger than --max-pixels into it (area average) instead of refusing "
               "it; positions stay in the same normalised coordinates");
}

io::ImageLimits ImageLimitArgs::limits() const {
  return {std::uint64_t(max_pixels), downscale};
}

void DomainArgs::add_to(CLI::App& app, bool domain_required) {
  auto* o = app.add_option("--domain", domain,
                           "square (the unit square), torus (the unit square, periodic) or "
                           "image:PATH (an image, unit area with its aspect kept)");
  if (domain_required) o->required();
  app.add_option("--feature", feature,
                 "feature field: step|ramp|circle on square/torus, grey|rgb on an image "
                 "(default: none, or grey for an image)");
  app.add_option("--resolution", resolution,
                 "raster resolution of an analytic feature field (pixels per side)")
      ->check(CLI::Range(8, 16384));
  app.add_option("--fit", fit,
                 "order of the local least-squares fit the feature field is differentiated with "
                 "(Appendix B): quadratic (default) or linear");
  app.add_option("--fit-radius", fit_radius,
                 "ring neighbourhood of that fit, in pixels (default 3)")
      ->check(CLI::Range(1, 32));
  app.add_option("--gradient", gradient,
                 "fitted gradients between pixel centres: bilinear (default, smooth) or nearest "
                 "(constant over each pixel, discontinuous: the paper's Figure 12 'wrong' "
                 "derivatives)");
  image.add_to(app);
}

FeatureFieldOptions DomainArgs::fit_options() const {
  FeatureFieldOptions o;
  o.fit_order = parse_fit_order(fit);
  o.fit_radius = fit_radius;
  o.gradient = parse_gradient_lookup(gradient);
  return o;
}

void DomainArgs::add_fit_keys(nlohmann::json& report, const std::string& loaded_feature) const {
  if (loaded_feature.empty() || loaded_feature == "none") return;
  const FeatureFieldOptions o = fit_options();
  report["fit"] = to_string(o.fit_order);
  report["fit_radius"] = o.fit_radius;
  report["gradient"] = to_string(o.gradient);
}

std::string DomainArgs::image_path() const {
  return domain.rfind("image:", 0) == 0 ? domain.substr(6) : std::string();
}

void DomainArgs::check(const CLI::App& app, bool dense_grid, bool reads_image) const {
  const bool is_image = domain.rfind("image:", 0) == 0;
  if (domain != "square" && domain != "torus" && !is_image)
    throw InputError(fmt::format("unknown domain '{}': use square, torus or image:PATH", domain));
  if (is_image) {
    if (domain.size() == 6) throw InputError("--domain image:PATH needs a path after 'image:'");
    if (!feature.empty() && feature != "grey" && feature != "gray" && feature != "rgb")
      throw InputError(
          fmt::format("--feature {} does not apply to an image: use grey or rgb", feature));
  } else if (feature == "grey" || feature == "gray" || feature == "rgb") {
    throw InputError(
        fmt::format("--feature {} needs an image domain (--domain image:PATH)", feature));
  } else if (!feature.empty() && feature != "none") {
    parse_analytic_feature(feature);  // throws for an unknown name
  }
  const bool analytic = !is_image && !feature.empty() && feature != "none";
  fit_options();  // throws for a bad --fit or --gradient
  for (const char* opt : {"--fit", "--fit-radius", "--gradient"})
    no_effect_unless(app, opt, analytic || is_image,
                     "without a feature field (--domain image:PATH or --feature step|ramp|circle)");
  no_effect_unless(app, "--resolution", analytic || (dense_grid && !is_image),
                   "here: it sets the raster of an analytic --feature step|ramp|circle (or the "
                   "dense grid of --relax on a plain square or torus)");
  for (const char* opt : {"--max-pixels", "--downscale"})
    no_effect_unless(app, opt, is_image || reads_image,
                     "without an image to read (--domain image:PATH or --importance IMAGE)");
}

LoadedDomain load_domain(const DomainArgs& a) {
  LoadedDomain d;
  if (a.domain == "square" || a.domain == "torus") {
    d.kind = a.domain;
    const bool torus = a.domain == "torus";
    if (a.feature.empty() || a.feature == "none") {
      d.feature = "none";
      d.domain = PlanarDomain::unit_square(torus);
    } else if (a.feature == "grey" || a.feature == "gray" || a.feature == "rgb") {
      throw InputError(
          fmt::format("--feature {} needs an image domain (--domain image:PATH)", a.feature));
    } else {
      d.feature = a.feature;
      d.domain = PlanarDomain::analytic(parse_analytic_feature(a.feature), torus, a.resolution,
                                        a.fit_options());
    }
  } else if (a.domain.rfind("image:", 0) == 0) {
    d.kind = "image";
    d.path = a.domain.substr(6);
    if (d.path.empty()) throw InputError("--domain image:PATH needs a path after 'image:'");
    d.feature = a.feature.empty() ? "grey" : a.feature;
    if (d.feature == "gray") d.feature = "grey";
    if (d.feature != "grey" && d.feature != "rgb")
      throw InputError(
          fmt::format("--feature {} does not apply to an image: use grey or rgb", d.feature));
    const Raster img = io::load_image(
        d.path, d.feature == "rgb" ? io::ImageChannels::Rgb : io::ImageChannels::Grey,
        a.image.limits());
    d.domain = PlanarDomain::from_raster(img, false, a.fit_options());
  } else {
    throw InputError(fmt::format("unknown domain '{}': use square, torus or image:PATH", a.domain));
  }
  return d;
}

double parse_sigma_v(const std::string& s) {
  if (s == "inf" || s == "infinity" || s == "Inf") return std::numeric_limits<double>::infinity();
  double v = 0;
  std::size_t used = 0;
  try {
    v = std::stod(s, &used);
  } catch (...) {
    used = 0;
  }
  if (used != s.size() || !(v > 0) || !std::isfinite(v))
    throw InputError(fmt::format("--sigma-v must be a positive number or 'inf', got '{}'", s));
  if (v < kMinSigmaV)
    throw InputError(fmt::format(
        "--sigma-v {} is below {}: the lifted features v/σv would be over 10⁴ times the "
        "domain's size (the paper uses 2 to 15; 'inf' is plain blue noise)",
        s, kMinSigmaV));
  return v;
}

std::uint64_t parse_seed(const std::string& s) {
  std::uint64_t v = 0;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || s[0] == '-' || s[0] == '+' || ec != std::errc() || ptr != s.data() + s.size())
    throw InputError(fmt::format(
        "--seed must be a whole number from 0 to 18446744073709551615 (2^64 - 1), got '{}'", s));
  return v;
}

void no_effect_unless(const CLI::App& app, const std::string& option, bool has_effect,
                      const std::string& why) {
  if (!has_effect && app.count(option) > 0)
    throw InputError(fmt::format("{} has no effect {}", option, why));
}

double estimated_bytes(double n) {
  // Measured peaks (peak_memory_mib): bbn sample on camera.png, 10⁶ samples 249 MiB and 4·10⁶
  // 936 MiB, i.e. about 240 B a sample; stippling's renders and measures add to it. 320 B a
  // sample and 64 MiB of base stay above every measured run.
  return 64.0 * (1 << 20) + 320.0 * n;
}

void SampleLimitArgs::add_to(CLI::App& app) {
  app.add_option("--max-samples", max_samples,
                 "largest sample count accepted (about 320 bytes of memory a sample); raise it "
                 "on a machine with the memory")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 1e12));
}

void SampleLimitArgs::check(long long n, const std::string& what) const {
  if (double(n) > max_samples)
    throw InputError(fmt::format(
        "{} {} would need about {:.1f} GB of memory, over the limit of --max-samples {:.0f} "
        "(about {:.1f} GB): raise --max-samples if the machine has the memory",
        what, n, estimated_bytes(double(n)) / 1e9, max_samples,
        estimated_bytes(max_samples) / 1e9));
}

std::string sigma_to_string(double s) {
  return std::isinf(s) ? "inf" : fmt::format("{}", s);
}
nlohmann::json sigma_json(double s) {
  return std::isinf(s) ? nlohmann::json("inf") : nlohmann::json(s);
}

std::unique_ptr<tbb::global_control> limit_threads(int threads) {
  if (threads < 0) throw InputError(fmt::format("--threads must be >= 0, got {}", threads));
  if (threads == 0) return nullptr;
  return std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                               std::size_t(threads));
}

int thread_count() {
  return int(std::min<std::size_t>(
      std::size_t(tbb::this_task_arena::max_concurrency()),
      tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism)));
}

namespace {
bool g_bar_active = false;
}

ProgressCallback progress_bar(const std::string& label) {
  return progress_bar(label, {});
}

ProgressCallback progress_bar(const std::string& label, std::function<std::string()> detail) {
  if (!::isatty(STDERR_FILENO)) return {};
  auto last = std::make_shared<std::chrono::steady_clock::time_point>();
  return [label, last, detail](double f) {
    const auto now = std::chrono::steady_clock::now();
    if (f < 1.0 && now - *last < std::chrono::milliseconds(100)) return;
    *last = now;
    constexpr int width = 40;
    const int full = int(std::clamp(f, 0.0, 1.0) * width);
    const std::string extra = detail ? "  " + detail() : std::string();
    std::fprintf(stderr, "\r%s [%s%s] %3d%%%s\033[K", label.c_str(), std::string(full, '#').c_str(),
                 std::string(width - full, ' ').c_str(), int(f * 100), extra.c_str());
    std::fflush(stderr);
    g_bar_active = true;
  };
}

void end_progress() {
  if (g_bar_active) std::fprintf(stderr, "\r\033[K");
  g_bar_active = false;
}

double peak_memory_mib() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_maxrss) / 1024.0;
}

void add_run_keys(nlohmann::json& j, const std::string& command, std::size_t n, double seconds,
                  const BilateralMetric& metric, const nlohmann::json& seed, int threads) {
  j["command"] = command;
  j["n"] = n;
  j["seconds"] = seconds;
  j["samples_per_second"] = seconds > 0 ? double(n) / seconds : 0.0;
  j["sigma_p"] = metric.sigma_p;
  j["sigma_v"] = sigma_json(metric.sigma_v);
  j["seed"] = seed;
  j["threads"] = threads;
}

std::string report_bytes(const nlohmann::json& j) {
  return j.dump(2) + "\n";
}

void print_written(const io::OutputSet& out, const std::vector<std::string>& paths) {
  if (out.uses_stdout()) return;
  for (const auto& p : paths)
    if (!p.empty()) std::printf("%s\n", p.c_str());
}

void add_relaxation(nlohmann::json& report, const std::string& method, const std::string& init,
                    const RelaxationResult& relaxed) {
  report["relax"] = method;
  if (!init.empty()) report["init"] = init;
  report["iterations"] = relaxed.iterations;
  report["energy_before"] = relaxed.energy_before;
  report["energy_after"] = relaxed.energy_after;
  report["energy_history"] = relaxed.energy_history;
  report["relax_seconds"] = relaxed.seconds;
  report["swaps"] = relaxed.swaps;
  report["relocations"] = relaxed.relocations;
  report["relocation_iterations"] = relaxed.relocation_iterations;
}

void add_spacing(nlohmann::json& report, const SampleSet& s, const LoadedDomain& d,
                 const BilateralMetric& metric) {
  if (s.size() < 2) return;
  const SpacingReport spatial =
      spacing(s, BilateralMetric::spatial(), d.domain.area(), d.periodicity());
  report["rho_spatial"] = spatial.rho;
  report["rho_mean_nn_spatial"] = spatial.rho_mean_nn;
  if (metric.spatial_only() || s.feature_dim == 0) {
    report["rho"] = spatial.rho;
    report["rho_mean_nn"] = spatial.rho_mean_nn;
  } else {
    const SpacingReport b = spacing(s, metric, d.domain.lifted_area(metric), d.periodicity());
    report["rho"] = b.rho;
    report["rho_mean_nn"] = b.rho_mean_nn;
  }
}

}  // namespace bbn::cli
