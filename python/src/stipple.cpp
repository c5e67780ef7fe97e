// bbn.stipple: see bindings.hpp.
#include "arrays.hpp"
#include "bindings.hpp"

namespace bbn::python {

void register_stipple(py::module_& m) {
  (void)m;
}

}  // namespace bbn::python
