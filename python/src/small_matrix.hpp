#pragma once
// Small fixed-size vectors and matrices (a state, a covariance, a 2-vector) between numpy and
// Eigen. They are copied both ways: they are a few dozen numbers, and a copy out means a returned
// state never changes under the caller when the filter moves on.
//
// Invariants:
//  - An input is any array-like of real numbers (float or integer dtype; a list works) of exactly
//    the expected shape; anything else is refused with TypeError (dtype) or ValueError (shape)
//    naming the argument. float32 and integers convert to float64 exactly.
//  - An output is a fresh C-ordered float64 array: element [i, j] is the matrix's (i, j)
//    whatever Eigen's storage order, and a vector (one column) is 1-D.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <Eigen/Core>
#include <string>

#include "numpy_interop.hpp"

namespace offroad::python {

/// "(5,)" or "(5, 5)": the shape an R x C argument must have (a column vector is 1-D).
inline std::string expected_shape_text(int rows, int cols) {
  return cols == 1 ? "(" + std::to_string(rows) + ",)" : "(" + std::to_string(rows) + ", " + std::to_string(cols) + ")";
}

/// `value` (array-like) as an R x C double matrix; a column vector is given as a 1-D array.
template <int R, int C>
Eigen::Matrix<double, R, C> checked_matrix(const py::handle& value, const char* name) {
  const py::array array = py::array::ensure(value);
  if (!array) {
    throw py::type_error(std::string(name) + ": expected an array-like of numbers of shape " +
                         expected_shape_text(R, C));
  }
  const char kind = array.dtype().kind();
  if (kind != 'f' && kind != 'i' && kind != 'u') {
    throw py::type_error(std::string(name) + ": expected a real numeric array (float or integer), got dtype " +
                         dtype_name(array));
  }
  const bool shape_ok = C == 1 ? (array.ndim() == 1 && array.shape(0) == R)
                               : (array.ndim() == 2 && array.shape(0) == R && array.shape(1) == C);
  if (!shape_ok) {
    throw py::value_error(std::string(name) + ": expected shape " + expected_shape_text(R, C) + ", got " +
                          shape_text(array));
  }
  const auto values = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(array);
  if (!values) throw py::type_error(std::string(name) + ": cannot convert dtype " + dtype_name(array) + " to float64");
  Eigen::Matrix<double, R, C> out;
  for (int i = 0; i < R; ++i) {
    for (int j = 0; j < C; ++j) out(i, j) = values.data()[i * C + j];
  }
  return out;
}

/// A fresh float64 numpy copy of a fixed-size Eigen matrix: (R,) for a column vector, else (R, C).
template <typename Derived>
py::array_t<double> to_numpy(const Eigen::MatrixBase<Derived>& m) {
  constexpr bool kVector = Derived::ColsAtCompileTime == 1;
  const auto rows = static_cast<py::ssize_t>(m.rows());
  const auto cols = static_cast<py::ssize_t>(m.cols());
  py::array_t<double> out = kVector ? py::array_t<double>(rows) : py::array_t<double>({rows, cols});
  double* data = out.mutable_data();
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    for (Eigen::Index j = 0; j < m.cols(); ++j) data[i * m.cols() + j] = m(i, j);
  }
  return out;
}

}  // namespace offroad::python
