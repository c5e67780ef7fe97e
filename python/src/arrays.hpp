#pragma once
// NumPy arrays in and out of the bbn module: every array argument is checked here, with a message
// that names the argument, before any work starts (issue 17: a wrong dtype, a wrong shape, a NaN,
// a non-contiguous array or N <= 0 raises, it never crashes the interpreter).
//
// Input arrays are taken as they are, not converted: points must already be float64 and
// C-contiguous (np.ascontiguousarray(a, dtype=float) makes them so), so that a silent copy or a
// silent cast never hides a caller's mistake. Images may be uint8, uint16, float32 or float64.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstddef>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "bbn/core/raster.hpp"

namespace bbn::python {
namespace py = pybind11;

/// A checked view of a 2-D float64 C-contiguous array (valid while the array lives).
struct Matrix {
  const double* data = nullptr;
  std::size_t rows = 0, cols = 0;
  std::vector<double> copy() const { return {data, data + rows * cols}; }
};

/// `a` as an (N, cols) float64 C-contiguous array of finite values, N >= min_rows (cols 0: any
/// number of columns >= 1). TypeError when `a` is not a NumPy array or not float64; ValueError for
/// a wrong shape, a non-contiguous array, or a NaN or infinite value (its row and column named).
Matrix as_matrix(const py::handle& a, const char* name, std::size_t cols, std::size_t min_rows = 1);

/// The same for an (N,) float64 vector.
Matrix as_vector(const py::handle& a, const char* name, std::size_t min_rows = 1);

/// `a` (N, 3) int32 or int64 C-contiguous, every index in [0, max_index): triangle faces.
std::vector<std::uint32_t> as_faces(const py::handle& a, const char* name, std::size_t max_index);

/// An image array as a Raster with values in [0, 1], channels planar as everywhere in bbn:
/// (H, W) grey or (H, W, 3) RGB (channels = 1 or 3 asks for that many, 0 takes either); uint8
/// (/255, exactly as a PNG read by the CLI), uint16 (/65535), float32 or float64 (in [0, 1], NaN
/// refused). C-contiguous only.
Raster as_raster(const py::handle& a, const char* name, int channels = 0);

/// A Raster (planar channels) as a new (H, W) or (H, W, C) float32 array.
py::array_t<float> to_numpy(const Raster& r);

/// A new (rows, cols) float64 array that owns `v` (moved, not copied); cols 0: a 1-D array.
py::array_t<double> to_numpy(std::vector<double>&& v, std::size_t cols);

/// A JSON value (a CLI report) as Python objects: dict, list, str, int, float, bool, None.
py::object to_python(const nlohmann::json& j);

/// N as a sample count: ValueError "<name> must be a positive sample count, got N" for N <= 0 (the
/// CLI's words).
std::size_t as_count(long long n, const char* name);

}  // namespace bbn::python
