// Part "costmap" of the Python module (python/CMakeLists.txt).

#include <pybind11/pybind11.h>

#include "numpy_interop.hpp"

namespace offroad::python {

void bind_costmap(py::module_& m) { static_cast<void>(m); }

}  // namespace offroad::python
