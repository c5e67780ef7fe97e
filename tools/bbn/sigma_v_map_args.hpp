#pragma once
// --sigma-v-map SPEC for the commands that throw darts on a planar domain (bbn sample, bbn
// stipple): spatially varying σv, σv(x) = σv · m(x) (domain/sigma_v_map.hpp).
//   constant:M      m = M everywhere (M > 0 or inf)
//   halves:A:B      m = A on the left half, B on the right (inf allowed: features ignored there)
//   ramp:A:B        m from A at the left edge to B at the right, log-linearly (finite)
//   FILE            a 1-channel 32-bit float PFM / TIFF of multipliers, or a grey PNG / PGM
//                   (m = 2^((g/gmax − 0.5)·8): black 1/16, mid-grey 1, white 16)
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "bbn/domain/planar_domain.hpp"
#include "bbn/domain/sigma_v_map.hpp"
#include "bbn/io/image.hpp"

namespace bbn::cli {

struct SigmaVMapArgs {
  std::string spec;  // empty: σv everywhere
  void add_to(CLI::App& app);
  bool given() const { return !spec.empty(); }
  /// Checks the spec's form and its numbers without reading a file (InputError naming the option).
  void check(const CLI::App& app) const;
  /// The file the spec reads, or "" (for OutputSet::add_input).
  std::string input_path() const;
  /// The map on a loaded domain (nullopt without --sigma-v-map): InputError for a bad file or a
  /// map that does not fit the domain.
  std::optional<SigmaVMap> load(const PlanarDomain& domain, const io::ImageLimits& limits) const;
};

/// The report's "sigma_v_map" object: the spec, the map's description and its k range.
nlohmann::json sigma_v_map_json(const SigmaVMapArgs& a, const SigmaVMap& m);

}  // namespace bbn::cli
