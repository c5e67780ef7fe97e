#pragma once
// The bbn module's parts, one file each (module.cpp calls them in this order). Each binding
// checks its arrays (arrays.hpp), releases the GIL for the work (py::gil_scoped_release) and lets
// bbn::InputError through: module.cpp turns it into ValueError with the CLI's message.
#include <pybind11/pybind11.h>

namespace bbn::python {
namespace py = pybind11;

void register_sample(py::module_& m);    ///< sample() and SampleSet (sample.cpp)
void register_analysis(py::module_& m);  ///< rho, spectrum, radial, dda (analysis.cpp)
void register_stipple(py::module_& m);   ///< stipple() and Stippling (stipple.cpp)
void register_surface(py::module_& m);   ///< mesh_sample, cloud_sample (surface.cpp)

}  // namespace bbn::python
