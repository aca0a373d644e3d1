#pragma once
// Result and statistics structs as read-only Python classes: `result_class<T>()` gives the class
// with a repr listing every field; the part adds one def_readonly per field (C++ names).

#include <pybind11/pybind11.h>

#include "params_class.hpp"

namespace offroad::python {

namespace py = pybind11;

/// A result struct T as a Python class whose instances are copies the caller owns (or read-only
/// references into a parent result), printed with every field.
template <typename T>
py::class_<T> result_class(py::handle scope, const char* name, const char* doc) {
  py::class_<T> cls(scope, name, doc);
  cls.def("__repr__", [](const py::object& self) { return fields_repr(self); });
  return cls;
}

}  // namespace offroad::python
