// bbn stipple: an image as black dots on white (SVG and PNG), dot density following darkness.
#include <fmt/format.h>

#include "bbn/apps/stipple.hpp"
#include "bbn/core/error.hpp"
#include "bbn/io/file.hpp"
#include "bbn/io/image.hpp"
#include "bbn/io/points_csv.hpp"
#include "common.hpp"

namespace bbn::cli {

namespace {
struct StippleArgs {
  std::string image, svg, png, points, report, sigma_v = "9", conflict = "mean";
  long long n = 20000;
  std::uint64_t seed = 1;
  double gamma = 1.0, scale = 1.0, max_ratio = 8;
  int threads = 0;
};

void run(StippleArgs a) {
  if (a.n <= 0) throw InputError(fmt::format("-n must be a positive dot count, got {}", a.n));
  const auto limit = limit_threads(a.threads);
  const std::string stem = io::stem_path(a.image);
  if (a.svg.empty()) a.svg = stem + ".stipple.svg";
  if (a.png.empty()) a.png = stem + ".stipple.png";
  const Raster grey = io::load_image(a.image, io::ImageChannels::Grey);
  StippleOptions o;
  o.dots = std::size_t(a.n);
  o.sigma_v = parse_sigma_v(a.sigma_v);
  o.gamma = a.gamma;
  o.seed = a.seed;
  o.conflict = parse_conflict_rule(a.conflict.c_str());
  o.max_radius_ratio = a.max_ratio;
  o.progress = progress_bar("stippling");
  const StippleResult r = stipple(grey, o);
  end_progress();
  const Raster png = render_stipple(r, a.scale);  // validates --scale before anything is written
  io::write_atomically(a.svg, stipple_svg(r));
  io::write_png(a.png, png);
  if (!a.points.empty()) io::write_points(a.points, r.sampling.samples);
  std::printf("%s\n%s\n", a.svg.c_str(), a.png.c_str());
  if (!a.report.empty()) {
    const double secs = r.sampling.seconds;
    nlohmann::json j;
    j["command"] = "stipple";
    j["image"] = a.image;
    j["width"] = r.width_px;
    j["height"] = r.height_px;
    j["n"] = r.sampling.samples.size();
    j["seconds"] = secs;
    j["samples_per_second"] = secs > 0 ? double(r.sampling.samples.size()) / secs : 0.0;
    j["sigma_p"] = 1.0;
    j["sigma_v"] = sigma_json(o.sigma_v);
    j["seed"] = a.seed;
    j["threads"] = r.sampling.threads;
    j["gamma"] = a.gamma;
    j["conflict"] = to_string(o.conflict);
    j["dot_radius_px"] = r.dot_radius_px;
    j["mean_darkness"] = r.mean_darkness;
    j["radius"] = r.sampling.radius;
    j["attempts"] = r.sampling.attempts;
    j["svg"] = a.svg;
    j["png"] = a.png;
    j["peak_memory_mib"] = peak_memory_mib();
    LoadedDomain d{r.domain, "image", "grey", a.image};
    add_spacing(j, r.sampling.samples, d, BilateralMetric{1.0, o.sigma_v});
    write_report(a.report, j);
  }
}
}  // namespace

void register_stipple(CLI::App& app) {
  auto a = std::make_shared<StippleArgs>();
  auto* c = app.add_subcommand("stipple", "Stipple an image: black dots whose density follows darkness");
  c->footer(
      "Examples:\n"
      "  bbn stipple photo.jpg                      writes photo.stipple.svg and photo.stipple.png\n"
      "  bbn stipple data/camera.png -n 40000 --sigma-v inf -o plain.svg --png plain.png\n"
      "The SVG has one <circle> per dot in pixel units; the PNG is an anti-aliased render.");
  c->add_option("image", a->image, "input image (PNG, JPEG, BMP, TGA, PGM/PPM)")->required();
  c->add_option("-n,--count", a->n, "number of dots")->capture_default_str();
  c->add_option("--sigma-v", a->sigma_v, "feature weight σv (inf: plain adaptive stippling)")
      ->capture_default_str();
  c->add_option("--seed", a->seed, "random seed")->capture_default_str();
  c->add_option("-o,--output", a->svg, "SVG to write (default: IMAGE.stipple.svg)");
  c->add_option("--png", a->png, "PNG render to write (default: IMAGE.stipple.png)");
  c->add_option("--scale", a->scale, "PNG size relative to the image")->capture_default_str();
  c->add_option("--points", a->points, "also write the dots as points.csv");
  c->add_option("--report", a->report, "JSON report to write");
  c->add_option("--gamma", a->gamma, "tone curve: dot density ∝ darkness^gamma")->capture_default_str();
  c->add_option("--conflict", a->conflict, "conflict rule: mean|min|max")->capture_default_str();
  c->add_option("--max-radius-ratio", a->max_ratio, "largest / smallest dot spacing")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 64.0));
  c->add_option("--threads", a->threads, "threads (0 = all cores)")->capture_default_str();
  c->callback([a] { run(*a); });
}

}  // namespace bbn::cli
