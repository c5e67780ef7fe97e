// bbn.surface: see bindings.hpp.
#include "arrays.hpp"
#include "bindings.hpp"

namespace bbn::python {

void register_surface(py::module_& m) {
  (void)m;
}

}  // namespace bbn::python
