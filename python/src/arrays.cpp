#include "arrays.hpp"

#include <fmt/format.h>

#include <cmath>
#include <cstdint>
#include <string>

namespace bbn::python {

namespace {

std::string dtype_name(const py::array& a) {
  return py::str(a.dtype()).cast<std::string>();
}

std::string shape_of(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t d = 0; d < a.ndim(); ++d) s += fmt::format("{}{}", d ? ", " : "", a.shape(d));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

py::array as_array(const py::handle& h, const char* name, const char* expected) {
  if (!py::isinstance<py::array>(h))
    throw py::type_error(
        fmt::format("{} must be a NumPy array ({}), got {}", name, expected,
                    py::str(py::type::of(h).attr("__name__")).cast<std::string>()));
  return py::reinterpret_borrow<py::array>(h);
}

void require_contiguous(const py::array& a, const char* name) {
  if (!(a.flags() & py::array::c_style))
    throw py::value_error(fmt::format(
        "{} is not C-contiguous (a slice or a transpose?): pass np.ascontiguousarray({})", name,
        name));
}

void require_finite(const double* d, std::size_t rows, std::size_t cols, const char* name) {
  for (std::size_t i = 0; i < rows * cols; ++i)
    if (!std::isfinite(d[i])) {
      if (cols <= 1)
        throw py::value_error(
            fmt::format("{}[{}] is {}: every value must be finite", name, i, d[i]));
      throw py::value_error(fmt::format("{}[{}, {}] is {}: every value must be finite", name,
                                        i / cols, i % cols, d[i]));
    }
}

}  // namespace

Matrix as_matrix(const py::handle& h, const char* name, std::size_t cols, std::size_t min_rows) {
  const std::string expected =
      cols ? fmt::format("float64, shape (N, {})", cols) : std::string("float64, shape (N, k)");
  const py::array a = as_array(h, name, expected.c_str());
  if (a.ndim() != 2 || (cols && std::size_t(a.shape(1)) != cols) || a.shape(1) == 0)
    throw py::value_error(fmt::format("{} must have shape {}, got {}", name,
                                      cols ? fmt::format("(N, {})", cols) : std::string("(N, k)"),
                                      shape_of(a)));
  if (!py::isinstance<py::array_t<double>>(a) || a.dtype().kind() != 'f' || a.itemsize() != 8)
    throw py::type_error(fmt::format("{} must be float64, got {} (use {}.astype(float))", name,
                                     dtype_name(a), name));
  require_contiguous(a, name);
  Matrix m{static_cast<const double*>(a.data()), std::size_t(a.shape(0)), std::size_t(a.shape(1))};
  if (m.rows < min_rows)
    throw py::value_error(
        fmt::format("{} has {} rows: at least {} needed", name, m.rows, min_rows));
  require_finite(m.data, m.rows, m.cols, name);
  return m;
}

Matrix as_vector(const py::handle& h, const char* name, std::size_t min_rows) {
  const py::array a = as_array(h, name, "float64, shape (N,)");
  if (a.ndim() != 1)
    throw py::value_error(fmt::format("{} must have shape (N,), got {}", name, shape_of(a)));
  if (a.dtype().kind() != 'f' || a.itemsize() != 8)
    throw py::type_error(fmt::format("{} must be float64, got {} (use {}.astype(float))", name,
                                     dtype_name(a), name));
  require_contiguous(a, name);
  Matrix m{static_cast<const double*>(a.data()), std::size_t(a.shape(0)), 1};
  if (m.rows < min_rows)
    throw py::value_error(
        fmt::format("{} has {} values: at least {} needed", name, m.rows, min_rows));
  require_finite(m.data, m.rows, 1, name);
  return m;
}

std::vector<std::uint32_t> as_faces(const py::handle& h, const char* name, std::size_t max_index) {
  const py::array a = as_array(h, name, "int32 or int64, shape (F, 3)");
  if (a.ndim() != 2 || a.shape(1) != 3)
    throw py::value_error(fmt::format("{} must have shape (F, 3), got {}", name, shape_of(a)));
  if (a.dtype().kind() != 'i' && a.dtype().kind() != 'u')
    throw py::type_error(
        fmt::format("{} must be an integer array (vertex indices), got {}", name, dtype_name(a)));
  require_contiguous(a, name);
  const std::size_t n = std::size_t(a.shape(0)) * 3;
  std::vector<std::uint32_t> out(n);
  const auto put = [&](std::size_t i, long long v) {
    if (v < 0 || std::size_t(v) >= max_index)
      throw py::value_error(fmt::format("{}[{}, {}] is {}: a vertex index must be in [0, {})", name,
                                        i / 3, i % 3, v, max_index));
    out[i] = std::uint32_t(v);
  };
  const void* d = a.data();
  switch (a.dtype().kind() == 'u' ? -int(a.itemsize()) : int(a.itemsize())) {
    case 4:
      for (std::size_t i = 0; i < n; ++i) put(i, static_cast<const std::int32_t*>(d)[i]);
      break;
    case 8:
      for (std::size_t i = 0; i < n; ++i) put(i, static_cast<const std::int64_t*>(d)[i]);
      break;
    case -4:
      for (std::size_t i = 0; i < n; ++i) put(i, static_cast<const std::uint32_t*>(d)[i]);
      break;
    case -8:
      for (std::size_t i = 0; i < n; ++i)
        put(i, (long long)std::min<std::uint64_t>(static_cast<const std::uint64_t*>(d)[i],
                                                  std::uint64_t(1) << 62));
      break;
    default:
      throw py::type_error(
          fmt::format("{} must be int32 or int64 (vertex indices), got {}", name, dtype_name(a)));
  }
  return out;
}

Raster as_raster(const py::handle& h, const char* name, int channels) {
  const py::array a =
      as_array(h, name, "(H, W) grey or (H, W, 3) RGB; uint8, uint16, float32 or float64");
  const int c = a.ndim() == 2 ? 1 : a.ndim() == 3 ? int(a.shape(2)) : 0;
  if (c != 1 && c != 3)
    throw py::value_error(
        fmt::format("{} must have shape (H, W) or (H, W, 3), got {}", name, shape_of(a)));
  if (channels && c != channels)
    throw py::value_error(fmt::format("{} must have shape {}, got {}", name,
                                      channels == 1 ? "(H, W)" : "(H, W, 3)", shape_of(a)));
  if (a.shape(0) < 1 || a.shape(1) < 1)
    throw py::value_error(fmt::format("{} is empty: shape {}", name, shape_of(a)));
  if (a.shape(0) > (1 << 20) || a.shape(1) > (1 << 20) ||
      double(a.shape(0)) * double(a.shape(1)) > 1e9)
    throw py::value_error(fmt::format("{} is too large: shape {}", name, shape_of(a)));
  const char k = a.dtype().kind();
  const int bytes = int(a.itemsize());
  const bool ok =
      (k == 'u' && (bytes == 1 || bytes == 2)) || (k == 'f' && (bytes == 4 || bytes == 8));
  if (!ok)
    throw py::type_error(
        fmt::format("{} must be uint8, uint16, float32 or float64 (values in [0, 1]), got {}", name,
                    dtype_name(a)));
  require_contiguous(a, name);
  const int height = int(a.shape(0)), width = int(a.shape(1));
  Raster r(width, height, c);
  const std::size_t pixels = r.pixels();
  const auto load = [&](auto* src, double scale) {
    for (std::size_t p = 0; p < pixels; ++p)
      for (int ch = 0; ch < c; ++ch) {
        const double v = double(src[p * c + ch]);
        if (!std::isfinite(v) || (k == 'f' && (v < 0 || v > 1)))
          throw py::value_error(
              fmt::format("{}[{}, {}{}] is {}: float images hold values in [0, 1]", name, p / width,
                          p % width, c > 1 ? fmt::format(", {}", ch) : std::string(), v));
        r.data[ch * pixels + p] = float(v * scale);
      }
  };
  const void* d = a.data();
  if (k == 'u' && bytes == 1) {
    // The same float as stb's 8-bit pixel / 255.f in io::load_image.
    const auto* s = static_cast<const std::uint8_t*>(d);
    for (std::size_t p = 0; p < pixels; ++p)
      for (int ch = 0; ch < c; ++ch) r.data[ch * pixels + p] = float(s[p * c + ch]) / 255.f;
  } else if (k == 'u') {
    const auto* s = static_cast<const std::uint16_t*>(d);
    for (std::size_t p = 0; p < pixels; ++p)
      for (int ch = 0; ch < c; ++ch) r.data[ch * pixels + p] = float(s[p * c + ch]) / 65535.f;
  } else if (bytes == 4) {
    load(static_cast<const float*>(d), 1.0);
  } else {
    load(static_cast<const double*>(d), 1.0);
  }
  return r;
}

py::array_t<float> to_numpy(const Raster& r) {
  const std::size_t pixels = r.pixels();
  py::array_t<float> out = r.channels == 1
                               ? py::array_t<float>({py::ssize_t(r.height), py::ssize_t(r.width)})
                               : py::array_t<float>({py::ssize_t(r.height), py::ssize_t(r.width),
                                                     py::ssize_t(r.channels)});
  float* o = out.mutable_data();
  for (std::size_t p = 0; p < pixels; ++p)
    for (int ch = 0; ch < r.channels; ++ch) o[p * r.channels + ch] = r.data[ch * pixels + p];
  return out;
}

py::array_t<double> to_numpy(std::vector<double>&& v, std::size_t cols) {
  auto* owned = new std::vector<double>(std::move(v));
  py::capsule free_when_done(owned, [](void* p) { delete static_cast<std::vector<double>*>(p); });
  if (cols == 0)
    return py::array_t<double>({py::ssize_t(owned->size())}, {py::ssize_t(sizeof(double))},
                               owned->data(), free_when_done);
  const py::ssize_t rows = py::ssize_t(owned->size() / cols);
  return py::array_t<double>({rows, py::ssize_t(cols)},
                             {py::ssize_t(cols * sizeof(double)), py::ssize_t(sizeof(double))},
                             owned->data(), free_when_done);
}

py::object to_python(const nlohmann::json& j) {
  switch (j.type()) {
    case nlohmann::json::value_t::null:
      return py::none();
    case nlohmann::json::value_t::boolean:
      return py::bool_(j.get<bool>());
    case nlohmann::json::value_t::number_integer:
      return py::int_(j.get<long long>());
    case nlohmann::json::value_t::number_unsigned:
      return py::int_(j.get<unsigned long long>());
    case nlohmann::json::value_t::number_float:
      return py::float_(j.get<double>());
    case nlohmann::json::value_t::string:
      return py::str(j.get<std::string>());
    case nlohmann::json::value_t::array: {
      py::list l;
      for (const auto& e : j) l.append(to_python(e));
      return l;
    }
    case nlohmann::json::value_t::object: {
      py::dict d;
      for (auto it = j.begin(); it != j.end(); ++it) d[py::str(it.key())] = to_python(it.value());
      return d;
    }
    default:
      return py::none();
  }
}

std::size_t as_count(long long n, const char* name) {
  if (n <= 0)
    throw py::value_error(fmt::format("{} must be a positive sample count, got {}", name, n));
  return std::size_t(n);
}

}  // namespace bbn::python
