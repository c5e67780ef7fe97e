#include "anisotropy_args.hpp"

#include <fmt/format.h>

#include <cmath>
#include <cstdlib>
#include <numbers>
#include <vector>

#include "bbn/core/error.hpp"
#include "bbn/domain/anisotropy_sources.hpp"
#include "bbn/io/output.hpp"
#include "bbn/io/tensor_field.hpp"

namespace bbn::cli {

namespace {

constexpr const char* kForms =
    "structure[:SIGMA], constant:K[:DEGREES], rotating:K or a .pfm / .tif / .tiff file";

enum class Kind { Structure, Constant, Rotating, File };

struct Spec {
  Kind kind = Kind::File;
  double sigma = StructureTensorOptions{}.sigma, stretch = 1, degrees = 0;
  std::string path;
};

// A whole finite number, nothing else ("3", "2.5", "-30").
double number(const std::string& s, const std::string& spec, const char* what) {
  char* end = nullptr;
  const double v = s.empty() ? NAN : std::strtod(s.c_str(), &end);
  if (s.empty() || *end != '\0' || !std::isfinite(v))
    throw InputError(
        fmt::format("--anisotropy '{}': {} must be a number, got '{}'", spec, what, s));
  return v;
}

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> parts;
  std::size_t from = 0;
  for (std::size_t at; (at = s.find(':', from)) != std::string::npos; from = at + 1)
    parts.push_back(s.substr(from, at - from));
  parts.push_back(s.substr(from));
  return parts;
}

double stretch(const std::string& s, const std::string& spec) {
  const double k = number(s, spec, "the stretch K");
  if (!(k >= 1) || k > 1000)
    throw InputError(fmt::format(
        "--anisotropy '{}': the stretch K must be in [1, 1000] (1 = isotropic), got {}", spec, s));
  return k;
}

Spec parse(const std::string& spec) {
  Spec p;
  const std::vector<std::string> parts = split(spec);
  const std::string& head = parts[0];
  if (head == "structure") {
    p.kind = Kind::Structure;
    if (parts.size() > 2)
      throw InputError(fmt::format("--anisotropy '{}': use structure[:SIGMA]", spec));
    if (parts.size() == 2) {
      p.sigma = number(parts[1], spec, "SIGMA");
      if (!(p.sigma > 0) || p.sigma > 100)
        throw InputError(fmt::format("--anisotropy '{}': SIGMA must be in (0, 100] pixels, got {}",
                                     spec, parts[1]));
    }
  } else if (head == "constant") {
    p.kind = Kind::Constant;
    if (parts.size() < 2 || parts.size() > 3)
      throw InputError(fmt::format("--anisotropy '{}': use constant:K[:DEGREES]", spec));
    p.stretch = stretch(parts[1], spec);
    if (parts.size() == 3) p.degrees = number(parts[2], spec, "DEGREES");
  } else if (head == "rotating") {
    p.kind = Kind::Rotating;
    if (parts.size() != 2) throw InputError(fmt::format("--anisotropy '{}': use rotating:K", spec));
    p.stretch = stretch(parts[1], spec);
  } else {
    p.kind = Kind::File;
    p.path = spec;
    io::Format f{};
    const bool named =
        io::format_of_extension(spec, f) && (f == io::Format::Pfm || f == io::Format::Tiff);
    if (!named && spec != "-")
      throw InputError(fmt::format("--anisotropy '{}': not one of {}", spec, kForms));
  }
  return p;
}

}  // namespace

void AnisotropyArgs::add_to(CLI::App& app) {
  app.add_option("--anisotropy", spec,
                 "anisotropic sampling (Li et al. 2010): a field J̇ that stretches the spacing. "
                 "structure[:SIGMA] lines samples up along the image's edges (structure tensor "
                 "smoothed over SIGMA pixels, default 2; needs an image or --feature domain); "
                 "constant:K[:DEGREES] packs samples K times closer along the direction DEGREES "
                 "(from the x axis towards y, default 0) than across it; rotating:K does so along "
                 "circles around the centre; FILE is a 3-channel 32-bit float PFM or TIFF of J̇'s "
                 "a, b, c (R, G, B: J̇ = [[a, b], [b, c]], symmetric positive definite) on the "
                 "domain's pixel grid or 1 pixel");
  app.add_option("--anisotropy-ratio", max_ratio,
                 "with --anisotropy structure: the stretch K where the structure is fully "
                 "coherent (1 = isotropic)")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 1000.0));
}

void AnisotropyArgs::check(const CLI::App& app) const {
  if (app.count("--anisotropy") && spec.empty())
    throw InputError(fmt::format("--anisotropy needs one of {}", kForms));
  const bool structure = given() && parse(spec).kind == Kind::Structure;
  no_effect_unless(app, "--anisotropy-ratio", structure, "without --anisotropy structure[:SIGMA]");
}

std::string AnisotropyArgs::input_path() const {
  if (!given()) return "";
  const Spec p = parse(spec);
  return p.kind == Kind::File ? p.path : "";
}

std::optional<AnisotropyField> AnisotropyArgs::load(const LoadedDomain& d) const {
  if (!given()) return std::nullopt;
  const Spec p = parse(spec);
  const PlanarDomain& dom = d.domain;
  AnisotropyField f;
  switch (p.kind) {
    case Kind::Structure:
      if (!dom.has_raster())
        throw InputError(fmt::format(
            "--anisotropy {} needs a domain with pixels: --domain image:PATH or a --feature field",
            spec));
      f = structure_tensor_field(dom, {.sigma = p.sigma, .max_ratio = max_ratio});
      break;
    case Kind::Constant:  // one pixel: fits every domain
      f = AnisotropyField::constant(p.stretch, p.degrees * std::numbers::pi / 180, dom.width(),
                                    dom.height(), dom.toroidal());
      break;
    case Kind::Rotating:  // on the domain's pixel grid (its width sets the height), or at
                          // --resolution without one
      f = AnisotropyField::rotating(p.stretch, dom.has_raster() ? dom.raster_width() : resolution,
                                    dom.width(), dom.height(), dom.toroidal());
      break;
    case Kind::File:
      f = io::load_anisotropy_field(p.path, dom);
      break;
  }
  f.check_fits(dom);
  return f;
}

nlohmann::json anisotropy_json(const AnisotropyArgs& a, const AnisotropyField& f) {
  nlohmann::json j = {{"spec", a.spec},
                      {"description", f.description},
                      {"grid", {f.grid_width(), f.grid_height()}},
                      {"min_eigenvalue", f.min_eigenvalue()},
                      {"max_eigenvalue", f.max_eigenvalue()},
                      {"max_ratio", f.max_ratio()},
                      {"identity", f.identity()}};
  if (parse(a.spec).kind == Kind::Structure) j["ratio"] = a.max_ratio;
  return j;
}

}  // namespace bbn::cli
