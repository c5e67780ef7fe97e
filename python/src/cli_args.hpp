#pragma once
// Python arguments as the CLI's option text, so that the CLI's own parsers (parse_sigma_v,
// parse_seed) read them and refuse bad values with the CLI's messages; and file paths.
#include <fmt/format.h>
#include <pybind11/pybind11.h>

#include <cmath>
#include <string>

namespace bbn::python {
namespace py = pybind11;

/// A str or an os.PathLike (pathlib.Path): a file's path.
inline bool is_path(const py::handle& h) {
  return py::isinstance<py::str>(h) || py::hasattr(h, "__fspath__");
}
inline std::string path_of(const py::handle& h) {
  return py::str(py::module_::import("os").attr("fspath")(h)).cast<std::string>();
}

/// σv as --sigma-v's text: a number (shortest round trip: parse_sigma_v reads back the same
/// double), +inf as "inf", or a str as it is ("inf"). TypeError for anything else.
inline std::string sigma_text(const py::object& v) {
  if (py::isinstance<py::str>(v)) return v.cast<std::string>();
  if (py::isinstance<py::bool_>(v) ||
      (!py::isinstance<py::float_>(v) && !py::isinstance<py::int_>(v)))
    throw py::type_error(
        fmt::format("sigma_v must be a number or 'inf', got {}", py::repr(v).cast<std::string>()));
  const double s = v.cast<double>();
  return std::isinf(s) && s > 0 ? std::string("inf") : fmt::format("{}", s);
}

/// The seed as --seed's text (parse_seed refuses negatives and values over 2^64 - 1). TypeError
/// for a non-int.
inline std::string seed_text(const py::object& v) {
  if (py::isinstance<py::bool_>(v) || !py::isinstance<py::int_>(v))
    throw py::type_error(
        fmt::format("seed must be an int, got {}", py::repr(v).cast<std::string>()));
  return py::str(v).cast<std::string>();
}

}  // namespace bbn::python
