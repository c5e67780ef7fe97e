// bbn compare: one image stippled with every metric (bilateral, adaptive, mean-conflict,
// min-conflict) at the same N and seed, rendered side by side with their measures under each (the
// paper's Figures 2 and 9), plus a JSON report of the same numbers.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "bbn/apps/stipple.hpp"
#include "bbn/core/error.hpp"
#include "bbn/io/file.hpp"
#include "bbn/io/image.hpp"
#include "bbn/io/output.hpp"
#include "bbn/io/plot.hpp"
#include "common.hpp"
#include "stipple_args.hpp"

namespace bbn::cli {

namespace {
struct CompareArgs {
  // Adaptive is not in the default list: with the default conflict rule (mean) it is the
  // mean-conflict sampler, the same run (the same dots and numbers).
  std::string image, sheet, report, metrics = "bilateral,mean-conflict,min-conflict";
  long long n = 20000;
  int panel = 512, columns = 0, threads = 0;  // columns 0: the layout that fills every row
  StippleLook look;
};

std::vector<StippleMetric> parse_metric_list(const std::string& s) {
  std::vector<StippleMetric> out;
  std::size_t b = 0;
  while (b <= s.size()) {
    const std::size_t e = std::min(s.find(',', b), s.size());
    if (e > b) out.push_back(parse_stipple_metric(s.substr(b, e - b)));
    b = e + 1;
  }
  if (out.empty()) throw InputError("--metrics lists no metric");
  return out;
}

std::string upper(std::string s) {
  for (char& c : s) c = char(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

// Nearest-neighbour / box resampling of a raster to scale (for the input panel).
Raster resample(const Raster& img, int w, int h) {
  Raster out(w, h, img.channels);
  const double sx = double(img.width) / w, sy = double(img.height) / h;
  for (int c = 0; c < img.channels; ++c)
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const int x0 = int(x * sx), x1 = std::max(x0 + 1, int((x + 1) * sx));
        const int y0 = int(y * sy), y1 = std::max(y0 + 1, int((y + 1) * sy));
        double sum = 0;
        int cnt = 0;
        for (int yy = y0; yy < std::min(y1, img.height); ++yy)
          for (int xx = x0; xx < std::min(x1, img.width); ++xx) sum += img.at(xx, yy, c), ++cnt;
        out.at(x, y, c) = float(cnt ? sum / cnt : 1.0);
      }
  return out;
}

// The columns that fill every row of a sheet of `cells` panels, the layout nearest a square (a
// prime count above 3 goes in one row).
int full_columns(int cells) {
  for (int c = 1; c < cells; ++c)
    if (cells % c == 0 && c * c >= cells) return c;
  return cells;
}

void paste(Raster& sheet, const Raster& img, int x0, int y0) {
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x)
      for (int c = 0; c < 3; ++c)
        sheet.at(x0 + x, y0 + y, c) = img.at(x, y, img.channels == 3 ? c : 0);
}

void run(CompareArgs a, const CLI::App& c) {
  const std::vector<StippleMetric> metrics = parse_metric_list(a.metrics);
  a.look.check(c, metrics, a.n, "--metrics");
  if (a.sheet.empty() && a.image == "-")
    throw InputError("the image comes from standard input ('-'): name the sheet with -o");
  if (a.sheet.empty()) a.sheet = io::stem_path(a.image) + ".compare.png";
  io::OutputSet out;
  out.add_input(a.image);
  out.plan(a.sheet, io::Format::Png, "-o");
  if (!a.report.empty()) out.plan(a.report, io::Format::Json, "--report");
  if (validate_only()) return;
  const auto limit = limit_threads(a.threads);
  const Raster image = a.look.load(a.image);
  const StippleOptions first_options = a.look.options(std::size_t(a.n), metrics.front());
  // The measures compare against the image as stippled: tone-adjusted (--levels, --invert, …).
  const ToneAdjustment toned = adjust_tone(image, first_options.tone);
  const Raster grey = luma(toned.image);
  const double scale = std::min(1.0, double(a.panel) / std::max(image.width, image.height));
  const int pw = std::max(1, int(std::lround(image.width * scale)));
  const int ph = std::max(1, int(std::lround(image.height * scale)));
  const int font = pw >= 400 ? 2 : 1, line = io::text_height(font) + 4 * font;
  const int caption_lines = 4, gap = 16;

  struct Cell {
    Raster picture;
    std::vector<std::string> caption;
  };
  std::vector<Cell> cells;
  nlohmann::json j;
  j["command"] = "compare";
  j["image"] = a.image;
  j["width"] = image.width;
  j["height"] = image.height;
  j["n"] = a.n;
  j["seed"] = parse_seed(a.look.seed);
  j["sigma_v"] = sigma_json(parse_sigma_v(a.look.sigma_v));
  j["dots"] = a.look.dots;
  if (parse_dot_mode(a.look.dots) == DotMode::Variable) j["size_rule"] = a.look.size_rule;
  j["feature"] = a.look.feature;
  j["color"] = a.look.color;
  j["tone"] = tone_json(first_options.tone, toned.levels);
  StippleMeasures first{};
  for (std::size_t k = 0; k < metrics.size(); ++k) {
    StippleOptions o = a.look.options(std::size_t(a.n), metrics[k]);
    o.progress = progress_bar(fmt::format("stippling ({})", to_string(metrics[k])));
    const StippleResult r = stipple(image, o);
    end_progress();
    const StippleMeasures m = measure_stipple(r, grey, a.look.measure_options());
    if (k == 0) first = m;
    nlohmann::json e;
    e["metric"] = to_string(metrics[k]);
    e["sigma_v"] = sigma_json(r.bilateral.sigma_v);
    e["conflict"] = to_string(stipple_conflict(o));
    e["seconds"] = r.sampling.seconds;
    add_dot_sizes(e, r);
    add_measures(e, m);
    LoadedDomain d{r.domain, "image", to_string(o.feature), a.image};
    add_spacing(e, r.sampling.samples, d, r.bilateral);
    std::string name = upper(to_string(metrics[k]));
    if (metrics[k] == StippleMetric::Bilateral) name += " SIGMA_V " + upper(a.look.sigma_v);
    // Adaptive is σv = ∞ with --conflict's rule, so it is mean- or min-conflict's run under that
    // rule: the caption says which ("MEAN-CONFLICT = ADAPTIVE", listed or not), and a listed
    // duplicate is named in the report (same_run_as).
    const bool fixed_rule =
        metrics[k] == StippleMetric::MeanConflict || metrics[k] == StippleMetric::MinConflict;
    const ConflictRule user_rule = parse_conflict_rule(a.look.conflict.c_str());
    if (fixed_rule && stipple_conflict(o) == user_rule) name += " = ADAPTIVE";
    if (metrics[k] == StippleMetric::Adaptive)
      name += user_rule == ConflictRule::Max   ? " (MAX RULE)"
              : user_rule == ConflictRule::Min ? " = MIN-CONFLICT"
                                               : " = MEAN-CONFLICT";
    for (std::size_t q = 0; q < metrics.size(); ++q) {
      const StippleOptions other = a.look.options(std::size_t(a.n), metrics[q]);
      if (q != k && metrics[q] != metrics[k] &&
          stipple_metric(other).sigma_v == stipple_metric(o).sigma_v &&
          stipple_conflict(other) == stipple_conflict(o)) {
        e["same_run_as"] = to_string(metrics[q]);
        break;
      }
    }
    j["runs"].push_back(e);
    cells.push_back(
        {render_stipple(r, scale),
         {name, fmt::format("PSNR {:.2f} DB  SSIM {:.3f}", m.tone_psnr, m.tone_ssim),
          fmt::format("MAE {:.4f}  EDGE {:.3f}", m.tone_mae, m.edge_fraction),
          fmt::format("OUTLINE {:.3f}  OVERLAP {:.3f}", m.edge_coverage, m.overlap_fraction)}});
  }
  cells.insert(cells.begin(),
               Cell{resample(image, pw, ph),
                    {fmt::format("INPUT {}X{}  N {}", image.width, image.height, a.n),
                     fmt::format("TONE BLUR SIGMA {:.2f} PX", first.tone_sigma_px),
                     fmt::format("EDGE: DOTS WITHIN {:.2f} PX", first.edge_distance_px),
                     fmt::format("OF CANNY EDGES ({:.3f} OF AREA)", first.edge_area_fraction)}});
  const int cols =
      a.columns > 0 ? std::clamp(a.columns, 1, int(cells.size())) : full_columns(int(cells.size()));
  const int rows = (int(cells.size()) + cols - 1) / cols;
  const int cw = pw + gap, chh = ph + caption_lines * line + gap;
  Raster sheet = io::canvas(gap + cols * cw, gap + rows * chh);
  for (std::size_t k = 0; k < cells.size(); ++k) {
    const int x0 = gap + int(k % cols) * cw, y0 = gap + int(k / cols) * chh;
    paste(sheet, cells[k].picture, x0, y0);
    for (std::size_t l = 0; l < cells[k].caption.size(); ++l)
      io::draw_text(sheet, x0, y0 + ph + 2 * font + int(l) * line, cells[k].caption[l], io::kBlack,
                    font);
  }
  out.put(a.sheet, io::Format::Png, io::encode_png(sheet));
  if (!a.report.empty()) {
    j["sheet"] = a.sheet;
    j["peak_memory_mib"] = peak_memory_mib();
    out.put(a.report, io::Format::Json, report_bytes(j));
  }
  out.commit();
  print_written(out, {a.sheet});
}
}  // namespace

void register_compare(CLI::App& app) {
  auto a = std::make_shared<CompareArgs>();
  auto* c = app.add_subcommand(
      "compare",
      "Stipple an image with every metric and show them side by side with their measures");
  c->footer(
      "Examples:\n"
      "  bbn compare data/camera.png -n 20000 -o sheet.png --report compare.json\n"
      "  bbn compare data/coffee.png -n 30000 --metrics bilateral,adaptive --dots variable\n"
      "Each panel: tone PSNR / SSIM / MAE (render and input blurred by the same Gaussian), EDGE =\n"
      "fraction of dots within one dot spacing of a Canny edge, OUTLINE = fraction of edge pixels\n"
      "with a dot that close, OVERLAP = fraction of dots touching another.");
  c->add_option("image", a->image,
                "input image (PNG, JPEG, BMP, GIF, TGA, PGM/PPM; transparent parts are paper; "
                "'-': standard input)")
      ->required();
  c->add_option("-n,--count", a->n, "number of dots (the same for every metric)")
      ->capture_default_str();
  c->add_option("-o,--output", a->sheet,
                "sheet PNG to write (default: IMAGE.compare.png; '-': standard output)");
  c->add_option("--report", a->report,
                "JSON report to write (the measures of every run; '-': standard output)");
  c->add_option("--metrics", a->metrics,
                "comma-separated metrics to compare, of bilateral, adaptive (σv = inf with "
                "--conflict's rule: mean-conflict by default, so not listed), mean-conflict and "
                "min-conflict")
      ->capture_default_str();
  c->add_option("--panel", a->panel, "longest side of each panel in pixels (≤ the image's)")
      ->capture_default_str()
      ->check(CLI::Range(16, 8192));
  c->add_option("--columns", a->columns,
                "panels per row (default: the layout that fills every row, e.g. 2 × 2 for the "
                "input and three metrics)")
      ->check(CLI::Range(1, 16));
  a->look.add_to(*c);
  c->add_option("--threads", a->threads, kThreadsHelp)->capture_default_str();
  c->callback([a, c] { run(*a, *c); });
}

}  // namespace bbn::cli
