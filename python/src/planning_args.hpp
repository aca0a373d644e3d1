#pragma once
// Arguments of the planners checked at the boundary: a cost array with its GridGeometry as the
// library's CostView, a path as a PathView, cells and points as Eigen vectors, and the path
// vectors of a result as read-only numpy arrays. Every refusal names the argument.
//
// Invariants: a cost array and a path are used in place (the views alias the numpy buffers, which
// the caller's argument keeps alive for the duration of the call); nothing here touches a Python
// object after the caller releases the GIL.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <Eigen/Core>
#include <climits>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "numpy_interop.hpp"
#include "offroad/core/grid_geometry.hpp"
#include "offroad/core/grid_view.hpp"
#include "offroad/planning/pure_pursuit.hpp"

namespace offroad::python {

// The result vectors are exposed as (K, 2) arrays: this needs Eigen's 2-vectors to be packed.
static_assert(sizeof(Eigen::Vector2i) == 2 * sizeof(std::int32_t), "Vector2i must be two packed int32");
static_assert(sizeof(Eigen::Vector2d) == 2 * sizeof(double), "Vector2d must be two packed doubles");

/// `value` as a numpy array, or TypeError naming `name` (a list would otherwise be copied).
inline py::array array_arg(const py::handle& value, const char* name, const char* expected) {
  if (!py::isinstance<py::array>(value)) {
    throw py::type_error(std::string(name) + ": expected " + expected + ", got " +
                         py::str(py::type::of(value).attr("__name__")).cast<std::string>());
  }
  return py::reinterpret_borrow<py::array>(value);
}

/// A float32 (height, width) cost array (element [iy, ix]; +inf or NaN is lethal) placed by
/// `geometry`, as a CostView on the array's own buffer. TypeError for another dtype, ValueError
/// for another shape than the geometry's, a non-positive resolution or a grid too large to index.
inline CostView checked_cost_view(const py::handle& costs, const GridGeometry& geometry, const char* name) {
  const CheckedGrid<float> grid = checked_grid<float>(array_arg(costs, name, "a float32 numpy array"), name);
  if (grid.rows != geometry.height || grid.cols != geometry.width) {
    throw py::value_error(std::string(name) + ": shape (" + std::to_string(grid.rows) + ", " +
                          std::to_string(grid.cols) + ") does not match the geometry's (height, width) = (" +
                          std::to_string(geometry.height) + ", " + std::to_string(geometry.width) + ")");
  }
  if (!(geometry.resolution_m > 0.0) || !std::isfinite(geometry.resolution_m)) {
    throw py::value_error("geometry.resolution_m: must be positive and finite");
  }
  // The planners index the padded grid with 32-bit integers.
  if ((static_cast<double>(grid.rows) + 2.0) * (static_cast<double>(grid.cols) + 2.0) > 2147483647.0) {
    throw py::value_error(std::string(name) + ": too many cells for the planners (at most about 2^31)");
  }
  return CostView(grid.data, grid.cols, geometry);
}

/// An (N, 2) float64 C-contiguous array of world points (x, y) in metres as a PathView on its
/// buffer (N may be 0).
inline PathView checked_path(const py::handle& path, const char* name) {
  const py::array array = array_arg(path, name, "an (N, 2) float64 numpy array");
  require_dtype<double>(array, name);
  if (array.ndim() != 2 || array.shape(1) != 2) {
    throw py::value_error(std::string(name) + ": expected shape (N, 2), got " + shape_text(array));
  }
  require_c_contiguous(array, name);
  return PathView(static_cast<const Eigen::Vector2d*>(array.data()), static_cast<std::size_t>(array.shape(0)));
}

/// Item i of a length-2 sequence `value` (a tuple, list or array), or TypeError naming `name`.
inline py::object pair_item(const py::handle& value, const char* name, const char* expected, py::ssize_t i) {
  if (!PySequence_Check(value.ptr()) || PySequence_Size(value.ptr()) != 2) {
    PyErr_Clear();
    throw py::type_error(std::string(name) + ": expected " + expected);
  }
  return py::reinterpret_steal<py::object>(PySequence_GetItem(value.ptr(), i));
}

/// A cell (ix, iy) given as two integers. TypeError naming `name` for anything else; ValueError
/// for an index beyond the int range (a cell merely outside the map is the planner's to report).
inline Eigen::Vector2i cell_arg(const py::handle& value, const char* name) {
  Eigen::Vector2i cell;
  for (py::ssize_t i = 0; i < 2; ++i) {
    const py::object item = pair_item(value, name, "a cell (ix, iy) of two integers", i);
    if (!item || PyFloat_Check(item.ptr()) || !PyIndex_Check(item.ptr())) {
      PyErr_Clear();
      throw py::type_error(std::string(name) + ": expected a cell (ix, iy) of two integers");
    }
    int overflow = 0;
    const long long v =
        PyLong_AsLongLongAndOverflow(py::reinterpret_steal<py::object>(PyNumber_Index(item.ptr())).ptr(), &overflow);
    if (overflow != 0 || v < INT_MIN || v > INT_MAX) {
      throw py::value_error(std::string(name) + ": cell index beyond the 32-bit int range");
    }
    cell[static_cast<Eigen::Index>(i)] = static_cast<int>(v);
  }
  return cell;
}

/// A world point (x, y) in metres given as two numbers (any float; NaN is the planner's to report).
inline Eigen::Vector2d point_arg(const py::handle& value, const char* name) {
  Eigen::Vector2d point;
  for (py::ssize_t i = 0; i < 2; ++i) {
    const py::object item = pair_item(value, name, "a point (x, y) of two numbers", i);
    const double v = item ? PyFloat_AsDouble(item.ptr()) : -1.0;
    if (!item || (v == -1.0 && PyErr_Occurred())) {
      PyErr_Clear();
      throw py::type_error(std::string(name) + ": expected a point (x, y) of two numbers");
    }
    point[static_cast<Eigen::Index>(i)] = v;
  }
  return point;
}

/// The vectors of a result as a read-only (K, 2) array. A view without a copy when the Python
/// object `owner` owns its C++ value (a result returned by value, which nothing changes later); a
/// copy when it refers to a value inside another object (e.g. a pipeline's last result, refilled
/// by its next update: a view of it could outlive the memory it shows).
template <typename Vector>
py::array_t<typename Vector::Scalar> pairs_array(const std::vector<Vector>& pairs, const py::object& owner) {
  using Scalar = typename Vector::Scalar;
  const auto item = static_cast<py::ssize_t>(sizeof(Scalar));
  const std::vector<py::ssize_t> shape{static_cast<py::ssize_t>(pairs.size()), 2};
  const std::vector<py::ssize_t> strides{2 * item, item};
  const Scalar* data = pairs.empty() ? nullptr : pairs.front().data();
  const bool owned = reinterpret_cast<const py::detail::instance*>(owner.ptr())->owned;
  py::array_t<Scalar> out =
      owned ? py::array_t<Scalar>(shape, strides, data, owner) : py::array_t<Scalar>(shape, strides, data);
  py::detail::array_proxy(out.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return out;
}

/// (x, y) of a 2-vector as a Python tuple.
template <typename Vector>
py::tuple pair_tuple(const Vector& v) {
  return py::make_tuple(v.x(), v.y());
}

}  // namespace offroad::python
