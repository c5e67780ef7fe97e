// bbn analyze: quality measures of point sets (ρ spatial and bilateral).
#include <fmt/format.h>

#include <chrono>

#include "bbn/analysis/spacing.hpp"
#include "bbn/core/error.hpp"
#include "bbn/io/points_csv.hpp"
#include "common.hpp"

namespace bbn::cli {

namespace {
struct AnalyzeArgs {
  std::vector<std::string> inputs;
  DomainArgs domain;
  std::string sigma_v = "9", report;
  int threads = 0;
};

void run(const AnalyzeArgs& a) {
  const auto limit = limit_threads(a.threads);
  const auto t0 = std::chrono::steady_clock::now();
  const LoadedDomain d = load_domain(a.domain);
  const BilateralMetric metric{1.0, parse_sigma_v(a.sigma_v)};
  nlohmann::json files = nlohmann::json::array();
  std::size_t total = 0;
  for (const auto& path : a.inputs) {
    const SampleSet s = io::read_points(path);
    if (s.size() < 2) throw InputError(fmt::format("'{}' has fewer than 2 points", path));
    if (s.position_dim != 2) throw InputError(fmt::format("'{}': only 2-D points are supported", path));
    if (s.feature_dim != 0 && s.feature_dim != d.domain.feature_dim() && !metric.spatial_only())
      throw InputError(fmt::format("'{}' has {} feature columns, the domain {}", path, s.feature_dim,
                                   d.domain.feature_dim()));
    nlohmann::json j;
    j["file"] = path;
    j["n"] = s.size();
    add_spacing(j, s, d, metric);
    files.push_back(j);
    total += s.size();
  }
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  nlohmann::json j = files.size() == 1 ? files[0] : nlohmann::json::object();
  if (files.size() > 1) {
    double rho = 0, rs = 0;
    for (auto& f : files) rho += f["rho"].get<double>(), rs += f["rho_spatial"].get<double>();
    j["n"] = total;
    j["rho"] = rho / double(files.size());
    j["rho_spatial"] = rs / double(files.size());
  }
  j["files"] = files;
  j["command"] = "analyze";
  j["domain"] = d.kind;
  j["feature"] = d.feature;
  j["seconds"] = secs;
  j["samples_per_second"] = secs > 0 ? double(total) / secs : 0.0;
  j["sigma_p"] = metric.sigma_p;
  j["sigma_v"] = sigma_json(metric.sigma_v);
  j["seed"] = nullptr;
  j["threads"] = thread_count();
  if (!a.report.empty()) write_report(a.report, j);
  std::printf("rho %.4f  rho_spatial %.4f  (%zu points)\n", j["rho"].get<double>(),
              j["rho_spatial"].get<double>(), total);
}
}  // namespace

void register_analyze(CLI::App& app) {
  auto a = std::make_shared<AnalyzeArgs>();
  auto* c = app.add_subcommand("analyze", "Measure point sets: minimum spacing ρ, spatial and bilateral");
  c->footer(
      "Example:\n"
      "  bbn analyze step.csv --domain square --feature step --sigma-v 9 --report r.json\n"
      "ρ = d_min / d_max, d_max = √(2A/(√3 N)); A is the lifted area A_M for the bilateral ρ.");
  c->add_option("points", a->inputs, "points.csv files")->required();
  a->domain.add_to(*c, false);
  c->add_option("--sigma-v", a->sigma_v, "feature weight σv of the bilateral ρ")->capture_default_str();
  c->add_option("--report", a->report, "JSON report to write");
  c->add_option("--threads", a->threads, "threads (0 = all cores)")->capture_default_str();
  c->callback([a] { run(*a); });
}

}  // namespace bbn::cli
