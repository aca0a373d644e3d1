#pragma once
// Parameter structs as Python classes with the C++ field names: `params_class<T>()` gives the
// default and keyword constructors, validate(), copy and a repr listing every field; the part
// then adds one def_readwrite per field. A nested struct field (e.g. TerrainMapperParams.grid) is
// returned by reference, so `params.grid.resolution_m = 0.1` changes `params` in place, as in C++.

#include <pybind11/pybind11.h>

#include <string>

namespace offroad::python {

namespace py = pybind11;

/// Sets each keyword of `kwargs` on `target` (a bound params object); an unknown name raises
/// TypeError naming it and the class, so a misspelt field is never silently ignored.
inline void set_fields(py::object target, const py::kwargs& kwargs) {
  const py::object type = py::type::of(target);
  for (const auto& item : kwargs) {
    const std::string key = item.first.cast<std::string>();
    if (key.rfind('_', 0) == 0 || !py::hasattr(type, key.c_str())) {
      throw py::type_error(type.attr("__name__").cast<std::string>() + " has no field '" + key + "'");
    }
    py::setattr(target, key.c_str(), item.second);
  }
}

/// "TerrainMapperParams(scans=10, grid=WrappingGridParams(...), ...)": every property, in
/// declaration order.
inline std::string fields_repr(const py::object& self) {
  const py::object type = py::type::of(self);
  const py::object property = py::module_::import("builtins").attr("property");
  std::string text = type.attr("__name__").cast<std::string>() + "(";
  bool first = true;
  for (const auto& item : type.attr("__dict__").cast<py::dict>()) {
    if (!py::isinstance(item.second, property)) continue;
    const std::string name = item.first.cast<std::string>();
    text += (first ? "" : ", ") + name + "=" + py::repr(self.attr(name.c_str())).cast<std::string>();
    first = false;
  }
  return text + ")";
}

/// A params struct T (with `void validate() const` throwing InvalidParameter) as a Python class.
template <typename T>
py::class_<T> params_class(py::handle scope, const char* name, const char* doc) {
  py::class_<T> cls(scope, name, doc);
  cls.def(py::init([](const py::kwargs& kwargs) {
            T value{};
            set_fields(py::cast(&value, py::return_value_policy::reference), kwargs);
            return value;
          }),
          "Defaults, with any field set by keyword (an unknown keyword raises TypeError).");
  cls.def("validate", &T::validate, "Raises InvalidParameter (a ValueError) naming the first bad field.");
  cls.def("__copy__", [](const T& self) { return T(self); });
  cls.def(
      "__deepcopy__", [](const T& self, const py::dict&) { return T(self); }, py::arg("memo"));
  cls.def("__repr__", [](const py::object& self) { return fields_repr(self); });
  return cls;
}

}  // namespace offroad::python
