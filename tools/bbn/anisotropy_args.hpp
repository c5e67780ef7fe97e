#pragma once
// --anisotropy SPEC for the commands that sample a planar domain (bbn sample, bbn stipple) and
// analyse one (bbn analyze --dda anisotropic): where J̇ comes from (domain/anisotropy_field.hpp).
//   structure[:SIGMA]       the image's structure tensor, smoothed over SIGMA pixels (default 2)
//   constant:K[:DEGREES]    a constant stretch K ≥ 1 along the direction DEGREES (default 0)
//   rotating:K              circles around the centre, stretch K
//   FILE                    a 3-channel float image (PFM or 32-bit float TIFF) of J̇'s a, b, c
// with --anisotropy-ratio R, the cap on structure's eigenvalue ratio (default 4).
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "bbn/domain/anisotropy_field.hpp"
#include "common.hpp"

namespace bbn::cli {

struct AnisotropyArgs {
  std::string spec;  // empty: isotropic
  double max_ratio = 4.0;
  /// rotating's grid on a domain without pixels: the command's --resolution (set it before load).
  int resolution = 1024;
  void add_to(CLI::App& app);
  bool given() const { return !spec.empty(); }
  /// Checks the spec's form without reading a file (InputError with the option's name).
  void check(const CLI::App& app) const;
  /// The file the spec reads, or "" (for OutputSet::add_input).
  std::string input_path() const;
  /// The field on a loaded domain (nullopt without --anisotropy). InputError for a field that
  /// does not fit the domain, a bad file, or structure on a domain without an image.
  std::optional<AnisotropyField> load(const LoadedDomain& d) const;
};

/// The report's "anisotropy" object: the spec, the field's description and its eigenvalue bounds.
nlohmann::json anisotropy_json(const AnisotropyArgs& a, const AnisotropyField& f);

}  // namespace bbn::cli
