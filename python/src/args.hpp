#pragma once
// Keyword arguments of the sampling and analysis bindings as the CLI's options: σv, seed,
// threads, and the domain (a name, an image path or an image array), checked with the CLI's
// messages where they apply (the option named as the keyword: "n must be a positive sample
// count, got 0"). Array arguments go through arrays.hpp.
#include <pybind11/pybind11.h>

#include <memory>
#include <optional>
#include <string>

#include "arrays.hpp"
#include "bbn/core/raster.hpp"
#include "common.hpp"

namespace bbn::python {
namespace py = pybind11;

/// σv: a positive number (math.inf allowed) or the CLI's "inf"; the CLI's spelling of it (a
/// shortest round-trip decimal, or "inf") for parse_sigma_v. ValueError for ≤ 0, NaN or below
/// kMinSigmaV; TypeError for anything else.
std::string as_sigma_v(const py::handle& v, const char* name = "sigma_v");

/// A seed: a Python int from 0 to 2⁶⁴ − 1, as the CLI's decimal string.
std::string as_seed(const py::handle& v);

/// threads: None (all cores: 0) or an int ≥ 0 (0 is all cores as well).
int as_threads(const py::handle& v);

/// An optional Python int (None → `none`); TypeError for a float, bool or anything else.
long long as_int(const py::handle& v, const char* name, long long none);

/// An optional finite Python number (None → `none`); TypeError for anything else.
double as_number(const py::handle& v, const char* name, double none);

/// A string argument or None (→ ""); TypeError otherwise.
std::string as_string(const py::handle& v, const char* name);

/// True for a str or an os.PathLike (pathlib.Path): what as_path takes.
bool is_path(const py::handle& v);

/// A file path: str or os.PathLike (os.fspath), TypeError otherwise.
std::string as_path(const py::handle& v, const char* name);

/// The domain argument, converted with the GIL held; load() may run without it.
struct DomainSpec {
  cli::DomainArgs args;  ///< square, torus or image:PATH (args.domain), the feature, resolution
  /// An image array: the raster the domain is built from (grey or RGB, as the feature asks) and
  /// its grey version (for importance darkness|brightness; empty unless asked for).
  std::optional<Raster> image, grey;
  bool from_array() const { return image.has_value(); }
  /// The domain, as cli::load_domain builds it (an array: kind "image", no path).
  cli::LoadedDomain load() const;
};

/// "square" | "torus" | an image path (str or os.PathLike; "image:PATH" as the CLI spells it) |
/// an image array (H, W) or (H, W, 3) (arrays.hpp as_raster); `feature` None (the CLI's default:
/// none, or grey for an image) or step|ramp|circle|grey|rgb. `need_grey`: also keep an array
/// domain's grey image. An RGB array for the grey feature is reduced to grey as the CLI reduces a
/// colour file (stb's 8-bit luma), so a uint8 array gives the CLI's grey exactly.
DomainSpec as_domain(const py::handle& domain, const py::handle& feature, int resolution,
                     bool need_grey = false);

}  // namespace bbn::python
