#include "args.hpp"

#include <fmt/format.h>

#include <climits>
#include <cmath>
#include <filesystem>
#include <limits>

#include "bbn/core/error.hpp"
#include "bbn/io/image.hpp"

namespace bbn::python {

namespace {

std::string type_name(const py::handle& v) {
  return py::str(py::type::of(v).attr("__name__")).cast<std::string>();
}

bool is_number(const py::handle& v) {
  return !py::isinstance<py::bool_>(v) &&
         (py::isinstance<py::int_>(v) || py::isinstance<py::float_>(v));
}

}  // namespace

bool is_path(const py::handle& v) {
  return py::isinstance<py::str>(v) ||
         py::isinstance(v, py::module_::import("os").attr("PathLike"));
}

std::string as_sigma_v(const py::handle& h, const char* name) {
  double v = 0;
  std::string shown;
  if (py::isinstance<py::str>(h)) {
    const std::string s = h.cast<std::string>();
    if (s == "inf" || s == "infinity" || s == "Inf") return "inf";
    std::size_t used = 0;
    try {
      v = std::stod(s, &used);
    } catch (...) {
      used = 0;
    }
    if (used != s.size() || s.empty())
      throw py::value_error(
          fmt::format("{} must be a positive number or 'inf' (math.inf), got '{}'", name, s));
    shown = "'" + s + "'";
  } else if (is_number(h)) {
    v = h.cast<double>();
    shown = py::repr(h).cast<std::string>();
  } else {
    throw py::type_error(fmt::format("{} must be a number or 'inf', got {}", name, type_name(h)));
  }
  if (!(v > 0))
    throw py::value_error(
        fmt::format("{} must be a positive number or math.inf, got {}", name, shown));
  if (std::isinf(v)) return "inf";
  if (v < cli::kMinSigmaV)
    throw py::value_error(fmt::format(
        "{} {} is below {}: the lifted features v/σv would be over 10⁴ times the domain's size "
        "(the paper uses 2 to 15; math.inf is plain blue noise)",
        name, shown, cli::kMinSigmaV));
  return fmt::format("{}", v);  // shortest round trip: parse_sigma_v gives v back exactly
}

std::string as_seed(const py::handle& h) {
  if (py::isinstance<py::bool_>(h) || !py::isinstance<py::int_>(h))
    throw py::type_error(fmt::format("seed must be an int, got {}", type_name(h)));
  const unsigned long long v = PyLong_AsUnsignedLongLong(h.ptr());
  if (PyErr_Occurred()) {
    PyErr_Clear();
    throw py::value_error(
        fmt::format("seed must be a whole number from 0 to 18446744073709551615 (2^64 - 1), got {}",
                    py::repr(h).cast<std::string>()));
  }
  return std::to_string(v);
}

long long as_int(const py::handle& h, const char* name, long long none) {
  if (h.is_none()) return none;
  if (py::isinstance<py::bool_>(h) || !py::isinstance<py::int_>(h))
    throw py::type_error(fmt::format("{} must be an int, got {}", name, type_name(h)));
  int overflow = 0;
  const long long v = PyLong_AsLongLongAndOverflow(h.ptr(), &overflow);
  if (overflow)
    throw py::value_error(
        fmt::format("{} is out of range: {}", name, py::repr(h).cast<std::string>()));
  return v;
}

double as_number(const py::handle& h, const char* name, double none) {
  if (h.is_none()) return none;
  if (!is_number(h))
    throw py::type_error(fmt::format("{} must be a number, got {}", name, type_name(h)));
  const double v = h.cast<double>();
  if (!std::isfinite(v)) throw py::value_error(fmt::format("{} must be finite, got {}", name, v));
  return v;
}

int as_threads(const py::handle& h) {
  const long long t = as_int(h, "threads", 0);
  if (t < 0 || t > INT_MAX)
    throw py::value_error(
        fmt::format("threads must be None (all cores) or a count >= 0 (0: all cores), got {}", t));
  return int(t);
}

std::string as_string(const py::handle& h, const char* name) {
  if (h.is_none()) return {};
  if (!py::isinstance<py::str>(h))
    throw py::type_error(fmt::format("{} must be a str or None, got {}", name, type_name(h)));
  return h.cast<std::string>();
}

std::string as_path(const py::handle& h, const char* name) {
  if (!is_path(h))
    throw py::type_error(
        fmt::format("{} must be a path (str or os.PathLike), got {}", name, type_name(h)));
  const py::object p = py::module_::import("os").attr("fspath")(h);
  if (!py::isinstance<py::str>(p))
    throw py::type_error(fmt::format("{} must be a str path, got bytes", name));
  return p.cast<std::string>();
}

DomainSpec as_domain(const py::handle& domain, const py::handle& feature, int resolution,
                     bool need_grey) {
  DomainSpec s;
  s.args.feature = as_string(feature, "feature");
  s.args.resolution = resolution;
  if (resolution < 8 || resolution > 16384)
    throw py::value_error(fmt::format("resolution must be in [8, 16384], got {}", resolution));
  if (py::isinstance<py::array>(domain)) {
    const std::string f =
        s.args.feature.empty() || s.args.feature == "gray" ? std::string("grey") : s.args.feature;
    if (f != "grey" && f != "rgb")
      throw py::value_error(fmt::format(
          "feature '{}' does not apply to an image: use 'grey' or 'rgb'", s.args.feature));
    const py::array a = py::reinterpret_borrow<py::array>(domain);
    const bool colour = a.ndim() == 3;
    if (f == "rgb" && !colour)
      throw py::value_error("feature 'rgb' needs an (H, W, 3) image array; this one is grey");
    s.args.feature = f;
    const Raster img = as_raster(domain, "domain", colour ? 3 : 1);
    // Grey from colour as the CLI reads a colour file (8-bit channels, stb's luma).
    s.image = f == "rgb" ? img : io::grey_from_rgb(img);
    if (need_grey) s.grey = f == "grey" ? *s.image : io::grey_from_rgb(img);
    return s;
  }
  if (!is_path(domain))
    throw py::type_error(
        fmt::format("domain must be 'square', 'torus', an image path or an image array, got {}",
                    type_name(domain)));
  const bool name = py::isinstance<py::str>(domain);
  const std::string d = as_path(domain, "domain");
  if (name && (d == "square" || d == "torus" || d.rfind("image:", 0) == 0)) {
    s.args.domain = d;
  } else if (!name || std::filesystem::exists(d)) {
    s.args.domain = "image:" + d;
  } else {
    throw py::value_error(fmt::format(
        "unknown domain '{}': use 'square', 'torus', an image path (no file '{}' exists), "
        "'image:PATH' or an image array",
        d, d));
  }
  return s;
}

cli::LoadedDomain DomainSpec::load() const {
  if (!image) return cli::load_domain(args);
  cli::LoadedDomain d;
  d.kind = "image";
  d.feature = args.feature;
  d.domain = PlanarDomain::from_raster(*image, false, args.fit_options());
  return d;
}

}  // namespace bbn::python
