// Part "core": offroad's exceptions as Python exceptions, and GridGeometry (where a grid lies).

#include <pybind11/pybind11.h>

#include "numpy_interop.hpp"
#include "offroad/core/error.hpp"
#include "offroad/core/grid_geometry.hpp"
#include "offroad/core/pose2.hpp"

namespace offroad::python {

namespace {

/// The Python exception types, created once at import and kept for the interpreter's lifetime
/// (the translator runs after the module object may be gone from the caller's scope).
PyObject* g_error = nullptr;
PyObject* g_invalid_parameter = nullptr;
PyObject* g_parse_error = nullptr;

PyObject* new_exception(py::module_& m, const char* name, PyObject* bases, const char* doc) {
  const std::string qualified = std::string("offroad.") + name;
  PyObject* type = PyErr_NewExceptionWithDoc(qualified.c_str(), doc, bases, nullptr);
  if (type == nullptr) throw py::error_already_set();
  m.attr(name) = py::reinterpret_borrow<py::object>(type);
  return type;
}

/// Raises `type(message)` with the given attributes set on the instance.
void raise_with(PyObject* type, const char* message, const py::dict& attributes) {
  py::object instance = py::reinterpret_borrow<py::object>(type)(message);
  for (const auto& item : attributes) py::setattr(instance, item.first, item.second);
  PyErr_SetObject(type, instance.ptr());
}

}  // namespace

void register_errors(py::module_& m) {
  g_error = new_exception(m, "Error", PyExc_RuntimeError, "Base of every exception offroad raises.");
  g_invalid_parameter = new_exception(
      m, "InvalidParameter", py::make_tuple(py::handle(g_error), py::handle(PyExc_ValueError)).release().ptr(),
      "A parameter is out of its valid range; .parameter names the field (e.g. 'resolution_m').");
  g_parse_error =
      new_exception(m, "ParseError", py::make_tuple(py::handle(g_error), py::handle(PyExc_ValueError)).release().ptr(),
                    "A file could not be read or parsed; .file and .line (1-based, 0: no position) say where.");
  py::register_exception_translator([](std::exception_ptr thrown) {
    try {
      if (thrown) std::rethrow_exception(thrown);
    } catch (const InvalidParameter& e) {
      py::dict attributes;
      attributes["parameter"] = e.parameter();
      raise_with(g_invalid_parameter, e.what(), attributes);
    } catch (const ParseError& e) {
      py::dict attributes;
      attributes["file"] = e.file();
      attributes["line"] = e.line();
      raise_with(g_parse_error, e.what(), attributes);
    } catch (const Error& e) {
      PyErr_SetString(g_error, e.what());
    }
  });
}

void bind_core(py::module_& m) {
  register_errors(m);

  // Pose2d is the only planar pose the bindings take or return (Python floats are doubles).
  py::class_<Pose2d>(m, "Pose2", "A planar pose: x, y in metres, yaw in radians counter-clockwise from +x.")
      .def(py::init([](double x, double y, double yaw) {
             return Pose2d{x, y, yaw};
           }),
           py::arg("x") = 0.0, py::arg("y") = 0.0, py::arg("yaw") = 0.0)
      .def_readwrite("x", &Pose2d::x)
      .def_readwrite("y", &Pose2d::y)
      .def_readwrite("yaw", &Pose2d::yaw)
      .def("__iter__", [](const Pose2d& p) { return py::iter(py::make_tuple(p.x, p.y, p.yaw)); })
      .def("__eq__", [](const Pose2d& a, const Pose2d& b) { return a.x == b.x && a.y == b.y && a.yaw == b.yaw; })
      .def("__repr__", [](const Pose2d& p) {
        return "Pose2(x=" + py::repr(py::float_(p.x)).cast<std::string>() +
               ", y=" + py::repr(py::float_(p.y)).cast<std::string>() +
               ", yaw=" + py::repr(py::float_(p.yaw)).cast<std::string>() + ")";
      });

  py::class_<GridGeometry>(m, "GridGeometry",
                           "Where a dense grid lies: width x height cells of resolution_m, cell (0, 0) being global "
                           "cell (origin_gx, origin_gy), i.e. gx = floor(x / resolution_m). Arrays are [iy, ix].")
      .def(py::init<>())
      .def_readwrite("width", &GridGeometry::width)
      .def_readwrite("height", &GridGeometry::height)
      .def_readwrite("resolution_m", &GridGeometry::resolution_m)
      .def_readwrite("origin_gx", &GridGeometry::origin_gx)
      .def_readwrite("origin_gy", &GridGeometry::origin_gy)
      .def_property_readonly("origin_x_m", &GridGeometry::origin_x_m, "x of the lower-left corner of cell (0, 0)")
      .def_property_readonly("origin_y_m", &GridGeometry::origin_y_m, "y of the lower-left corner of cell (0, 0)")
      .def(
          "cell_of",
          [](const GridGeometry& g, double x, double y) {
            const Eigen::Vector2i c = g.cell_of(x, y);
            return py::make_tuple(c.x(), c.y());
          },
          py::arg("x"), py::arg("y"), "(ix, iy) of the cell holding world point (x, y); may lie outside the grid")
      .def(
          "cell_center",
          [](const GridGeometry& g, int ix, int iy) {
            const Eigen::Vector2d c = g.cell_center(ix, iy);
            return py::make_tuple(c.x(), c.y());
          },
          py::arg("ix"), py::arg("iy"), "world (x, y) of the centre of cell (ix, iy)")
      .def("contains", &GridGeometry::contains, py::arg("ix"), py::arg("iy"))
      .def_static("centred_on", &GridGeometry::centred_on, py::arg("x"), py::arg("y"), py::arg("n"),
                  py::arg("resolution_m"), "The n x n vehicle-centred geometry around world (x, y)")
      .def("__repr__", [](const GridGeometry& g) {
        return "GridGeometry(width=" + std::to_string(g.width) + ", height=" + std::to_string(g.height) +
               ", resolution_m=" + py::repr(py::float_(g.resolution_m)).cast<std::string>() +
               ", origin_gx=" + std::to_string(g.origin_gx) + ", origin_gy=" + std::to_string(g.origin_gy) + ")";
      });
}

}  // namespace offroad::python
