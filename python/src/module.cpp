// The extension module bbn._bbn (issue 17); python/bbn/__init__.py re-exports it as `bbn`.
#include <pybind11/pybind11.h>

#include "bbn/core/error.hpp"
#include "bindings.hpp"

PYBIND11_MODULE(_bbn, m) {
  namespace py = pybind11;
  m.doc() = "bbn: bilateral blue noise sampling (Chen et al., ACM TOG 32(6), 2013).";
  // Bad input is ValueError with the message the CLI prints after "bbn: error: "; any other
  // error bbn raises on purpose is RuntimeError. Everything else pybind11 maps itself
  // (std::bad_alloc: MemoryError; std::invalid_argument, std::domain_error: ValueError).
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const bbn::InputError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const bbn::Error& e) {
      PyErr_SetString(PyExc_RuntimeError, e.what());
    }
  });
  m.attr("__version__") = BBN_VERSION;
  bbn::python::register_sample(m);
  bbn::python::register_analysis(m);
  bbn::python::register_stipple(m);
  bbn::python::register_surface(m);
}
