#pragma once
// bbn.SampleSet: a set of samples (positions, features, per-sample radii) and the report of the
// run that made it; what bbn.sample returns and what the analysis functions take.
#include <pybind11/pybind11.h>

#include <memory>
#include <string>
#include <vector>

#include "bbn/core/sample_set.hpp"

namespace bbn::python {
namespace py = pybind11;

struct PySampleSet {
  std::shared_ptr<const SampleSet> samples;
  py::object report;               ///< a dict (empty for a set made from arrays)
  std::vector<std::string> notes;  ///< the run's notes, as the CLI prints them after "bbn: "
};

/// Registers bbn.SampleSet (before the functions that return it).
void register_sample_set(py::module_& m);

/// A new SampleSet object holding `s`, `report` and `notes`.
py::object make_sample_set(SampleSet&& s, py::object report, std::vector<std::string> notes = {});

/// Positions (N, dim), features (N, feature_cols) (0: any k; (N,) too when feature_cols <= 1) and
/// radius (N,) as a SampleSet, each checked by arrays.hpp (float64, C-contiguous, finite), with the
/// same N, N >= min_rows; `name` names the positions in messages.
SampleSet from_arrays(const py::handle& positions, const py::handle& features,
                      const py::handle& radius, std::size_t min_rows, const char* name, int dim = 2,
                      std::size_t feature_cols = 0);

/// The points of an analysis call: a bbn.SampleSet (then `features` must be None), or a float64
/// (N, 2) array with optional features (N, k) or (N,) (arrays.hpp checks). At least 2 points.
SampleSet as_points(const py::handle& points, const py::handle& features);

}  // namespace bbn::python
