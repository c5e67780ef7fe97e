#include "sigma_v_map_args.hpp"

#include <fmt/format.h>

#include <cmath>
#include <cstdlib>
#include <vector>

#include "bbn/core/error.hpp"
#include "bbn/io/sigma_v_map_file.hpp"

namespace bbn::cli {

namespace {

constexpr const char* kForms = "constant:M, halves:A:B, ramp:A:B or an image file";

enum class Kind { Constant, Halves, Ramp, File };

struct Spec {
  Kind kind = Kind::File;
  double a = 1, b = 1;
  std::string path;
};

// A whole number or inf, nothing else ("2", "0.5", "inf"), checked as a multiplier.
double multiplier(const std::string& s, const std::string& spec, const char* what) {
  char* end = nullptr;
  const double v = s.empty() ? NAN : std::strtod(s.c_str(), &end);
  if (s.empty() || *end != '\0' || std::isnan(v))
    throw InputError(
        fmt::format("--sigma-v-map '{}': {} must be a number > 0 or inf, got '{}'", spec, what, s));
  try {
    SigmaVMap::check(v, what);
  } catch (const InputError& e) {
    throw InputError(fmt::format("--sigma-v-map '{}': {}", spec, e.what()));
  }
  return v;
}

Spec parse(const std::string& spec) {
  std::vector<std::string> parts;
  std::size_t from = 0;
  for (std::size_t at; (at = spec.find(':', from)) != std::string::npos; from = at + 1)
    parts.push_back(spec.substr(from, at - from));
  parts.push_back(spec.substr(from));
  Spec p;
  const std::string& head = parts[0];
  if (head == "constant") {
    if (parts.size() != 2)
      throw InputError(fmt::format("--sigma-v-map '{}': use constant:M", spec));
    p.kind = Kind::Constant;
    p.a = multiplier(parts[1], spec, "M");
  } else if (head == "halves" || head == "ramp") {
    if (parts.size() != 3)
      throw InputError(fmt::format("--sigma-v-map '{}': use {}:A:B", spec, head));
    p.kind = head == "halves" ? Kind::Halves : Kind::Ramp;
    p.a = multiplier(parts[1], spec, "A");
    p.b = multiplier(parts[2], spec, "B");
    if (p.kind == Kind::Ramp && (std::isinf(p.a) || std::isinf(p.b)))
      throw InputError(
          fmt::format("--sigma-v-map '{}': a ramp needs finite A and B (halves takes inf)", spec));
  } else {
    p.path = spec;
  }
  return p;
}

}  // namespace

void SigmaVMapArgs::add_to(CLI::App& app) {
  app.add_option("--sigma-v-map", spec,
                 "spatially varying σv: σv(x) = --sigma-v × m(x) (m = inf: features ignored "
                 "there, plain blue noise). constant:M; halves:A:B (left half A, right half B); "
                 "ramp:A:B (log-linear, left to right); or FILE on the domain's pixel grid (or 1 "
                 "pixel): a 1-channel 32-bit float PFM/TIFF of multipliers, or a grey PNG/PGM "
                 "with m = 2^((g/gmax - 0.5)*8) (black 1/16, mid-grey 1, white 16). Not with "
                 "--relax, --anisotropy or --sigma-v inf");
}

void SigmaVMapArgs::check(const CLI::App& app) const {
  if (app.count("--sigma-v-map") && spec.empty())
    throw InputError(fmt::format("--sigma-v-map needs one of {}", kForms));
  if (given()) parse(spec);
}

std::string SigmaVMapArgs::input_path() const {
  if (!given()) return "";
  const Spec p = parse(spec);
  return p.kind == Kind::File ? p.path : "";
}

std::optional<SigmaVMap> SigmaVMapArgs::load(const PlanarDomain& domain,
                                             const io::ImageLimits& limits) const {
  if (!given()) return std::nullopt;
  const Spec p = parse(spec);
  const int w = domain.raster_width(), h = domain.raster_height();
  if (p.kind != Kind::Constant && p.kind != Kind::File && !domain.has_raster())
    throw InputError(fmt::format(
        "--sigma-v-map {} needs a domain with pixels: --domain image:PATH or a --feature field",
        spec));
  SigmaVMap m;
  switch (p.kind) {
    case Kind::Constant:
      m = SigmaVMap::constant(p.a);
      break;
    case Kind::Halves:
      m = SigmaVMap::halves(p.a, p.b, w, h);
      break;
    case Kind::Ramp:
      m = SigmaVMap::ramp(p.a, p.b, w, h);
      break;
    case Kind::File:
      m = io::read_sigma_v_map(p.path, limits);
      break;
  }
  try {
    m.check_fits(domain);
  } catch (const InputError& e) {
    throw InputError(fmt::format("--sigma-v-map {}: {}", spec, e.what()));
  }
  return m;
}

nlohmann::json sigma_v_map_json(const SigmaVMapArgs& a, const SigmaVMap& m) {
  return {{"spec", a.spec},
          {"description", m.description},
          {"grid", {m.grid_width(), m.grid_height()}},
          {"k_min", m.k_min()},
          {"k_max", m.k_max()},
          {"rule", "d^2 = |dp|^2/sp^2 + (k+k')/2 |dv|^2/sv^2, k = 1/m^2"}};
}

}  // namespace bbn::cli
