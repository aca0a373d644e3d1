// The extension module offroad._offroad: one bind_<part>() per layer of the data flow, in the
// order of python/CMakeLists.txt's OFFROAD_PYTHON_PARTS (core first: the others use its types).

#include <pybind11/pybind11.h>

#include "offroad/version.hpp"

#define OFFROAD_PYTHON_PART(name) void bind_##name(pybind11::module_& m);
namespace offroad::python {
#include "bind_parts.inc"
}  // namespace offroad::python
#undef OFFROAD_PYTHON_PART

PYBIND11_MODULE(_offroad, m) {
  m.doc() = "offroad: fast local mapping and planning for ground robots in unknown off-road terrain";
  m.attr("__version__") = OFFROAD_VERSION_STRING;
#define OFFROAD_PYTHON_PART(name) offroad::python::bind_##name(m);
#include "bind_parts.inc"
#undef OFFROAD_PYTHON_PART
}
