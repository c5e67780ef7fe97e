// bbn.analysis: see bindings.hpp.
#include "arrays.hpp"
#include "bindings.hpp"

namespace bbn::python {

void register_analysis(py::module_& m) {
  (void)m;
}

}  // namespace bbn::python
