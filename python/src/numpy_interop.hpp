#pragma once
// What every part of the Python module shares: numpy arrays checked at the boundary (dtype,
// shape, layout, each refusal naming the argument), zero-copy views of the library's grids, and
// the translation of offroad's exceptions.
//
// Invariants the parts rely on:
//  - An input array is used in place, never copied, when its layout allows; otherwise it is
//    refused with a message that says how to make it acceptable (a silent copy would hide a
//    per-call cost the user did not ask for).
//  - A returned grid view aliases the C++ object's buffer and keeps that object alive (numpy's
//    `base`); it is read-only, and the next update of the object changes what it shows.
//  - Nothing here touches Python objects while the GIL is released: the checks run first, then
//    the caller releases the GIL around the library call.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <utility>

#include "offroad/core/grid_geometry.hpp"

namespace offroad::python {

namespace py = pybind11;

/// numpy's name of an array's dtype ("float64", "int32", ...), for messages.
inline std::string dtype_name(const py::array& array) { return py::str(array.dtype()).cast<std::string>(); }

/// "(100, 3)": an array's shape as numpy prints it, for messages.
inline std::string shape_text(const py::array& array) {
  std::string text = "(";
  for (py::ssize_t d = 0; d < array.ndim(); ++d) {
    text += (d ? ", " : "") + std::to_string(array.shape(d));
  }
  return text + (array.ndim() == 1 ? ",)" : ")");
}

/// Throws TypeError naming `name` unless `array` holds exactly T (no silent conversion: a float64
/// array handed to a float32 call would otherwise be copied on every call).
template <typename T>
void require_dtype(const py::array& array, const char* name) {
  if (!py::isinstance<py::array_t<T>>(array) || !array.dtype().is(py::dtype::of<T>())) {
    throw py::type_error(std::string(name) + ": expected dtype " + py::str(py::dtype::of<T>()).cast<std::string>() +
                         ", got " + dtype_name(array) + " (convert with .astype(numpy." +
                         py::str(py::dtype::of<T>()).cast<std::string>() + "))");
  }
}

/// Throws ValueError naming `name` unless `array` is C-contiguous (rows packed, row-major).
inline void require_c_contiguous(const py::array& array, const char* name) {
  if (!(array.flags() & py::array::c_style)) {
    throw py::value_error(std::string(name) + ": must be C-contiguous (numpy.ascontiguousarray(" + name + "))");
  }
}

/// An (N, 3) or (N, 4) float32 C-contiguous array of points (x, y, z[, intensity]) handed to
/// `f` as the row-major Eigen::Map the library's point readers accept, without a copy.
/// Returns f's result. Throws TypeError / ValueError naming `name`.
template <typename F>
decltype(auto) with_points(const py::array& points, const char* name, F&& f) {
  require_dtype<float>(points, name);
  if (points.ndim() != 2 || (points.shape(1) != 3 && points.shape(1) != 4)) {
    throw py::value_error(std::string(name) + ": expected shape (N, 3) or (N, 4), got " + shape_text(points));
  }
  require_c_contiguous(points, name);
  const auto* data = static_cast<const float*>(points.data());
  const Eigen::Index rows = static_cast<Eigen::Index>(points.shape(0));
  if (points.shape(1) == 3) {
    return f(Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor>>(data, rows, 3));
  }
  return f(Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, 4, Eigen::RowMajor>>(data, rows, 4));
}

/// A 4 x 4 homogeneous rigid transform (float32 or float64, any layout: it is 16 numbers) as the
/// Isometry3 the library takes. Throws ValueError naming `name` for another shape or a bottom
/// row other than [0, 0, 0, 1]; rotation validity is the consumer's check (TerrainMapper counts an
/// invalid pose and changes nothing).
template <typename Scalar = float>
Eigen::Transform<Scalar, 3, Eigen::Isometry> checked_pose(const py::array& pose, const char* name) {
  if (pose.ndim() != 2 || pose.shape(0) != 4 || pose.shape(1) != 4) {
    throw py::value_error(std::string(name) + ": expected a 4 x 4 matrix, got shape " + shape_text(pose));
  }
  const auto values = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(pose);
  if (!values) throw py::type_error(std::string(name) + ": expected a numeric 4 x 4 matrix, got " + dtype_name(pose));
  const Eigen::Map<const Eigen::Matrix<double, 4, 4, Eigen::RowMajor>> m(values.data());
  if (m(3, 0) != 0.0 || m(3, 1) != 0.0 || m(3, 2) != 0.0 || m(3, 3) != 1.0) {
    throw py::value_error(std::string(name) + ": bottom row must be [0, 0, 0, 1]");
  }
  Eigen::Transform<Scalar, 3, Eigen::Isometry> t;
  t.matrix() = m.cast<Scalar>();
  return t;
}

/// A read-only (rows, cols) numpy view of a row-major grid, element [iy, ix], that keeps `owner`
/// (the Python object owning the grid) alive.
template <typename T>
py::array_t<T> grid_view(const GridArray<T>& grid, py::handle owner) {
  const auto item = static_cast<py::ssize_t>(sizeof(T));
  py::array_t<T> view({static_cast<py::ssize_t>(grid.rows()), static_cast<py::ssize_t>(grid.cols())},
                      {static_cast<py::ssize_t>(grid.cols()) * item, item}, grid.data(), owner);
  py::detail::array_proxy(view.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return view;
}

/// A 2-D C-contiguous array of T checked at the boundary: (rows, cols) and its data, in place.
template <typename T>
struct CheckedGrid {
  const T* data;
  int rows;
  int cols;
};

/// Checks a 2-D C-contiguous array of exactly T (e.g. a float32 cost map, element [iy, ix]);
/// TypeError / ValueError naming `name` otherwise.
template <typename T>
CheckedGrid<T> checked_grid(const py::array& array, const char* name) {
  require_dtype<T>(array, name);
  if (array.ndim() != 2 || array.shape(0) < 1 || array.shape(1) < 1) {
    throw py::value_error(std::string(name) + ": expected a non-empty 2-D array, got shape " + shape_text(array));
  }
  require_c_contiguous(array, name);
  return {static_cast<const T*>(array.data()), static_cast<int>(array.shape(0)), static_cast<int>(array.shape(1))};
}

/// Registers offroad.Error (RuntimeError), offroad.InvalidParameter (Error and ValueError, with
/// the field's name in `.parameter`) and offroad.ParseError (Error and ValueError, with `.file`
/// and `.line`), and their translation from the C++ exceptions. Called once, by bind_core.
void register_errors(py::module_& m);

}  // namespace offroad::python
