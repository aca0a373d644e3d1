#pragma once
/// \file
/// Generic, copy-free ingestion of point clouds: `for_each_point(points, f)` calls
/// `f(float x, float y, float z)` for every point of any of the layouts robots hand around.
///
/// Dispatch rule (first match wins):
/// 0. A `PointCloud2View` (core/point_cloud2_view.hpp): its x, y, z fields, row by row.
/// 1. An Eigen dense object (a Matrix, an Array, an `Eigen::Map` over raw floats or doubles, a
///    block):
///    a. compile-time column count 3 or 4  -> one point per ROW (N x 3, N x 4; e.g. KITTI .bin as
///       `Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, 4, Eigen::RowMajor>>`);
///    b. else compile-time row count 3 or 4 -> one point per COLUMN (3 x N, 4 x N, e.g.
///       `Eigen::Map<const Eigen::Matrix3Xf>`);
///    c. else (both dimensions dynamic) the storage order decides: row-major -> one point per row,
///       column-major -> one point per column (the points are then the contiguous groups).
///    Only the first three coordinates are read; a 4th (intensity, w) is ignored.
/// 2. A range (anything with begin()/end()) whose elements are Eigen vectors of size >= 3
///    (`Eigen::Vector3f`, `Eigen::Vector4f`, with or without `Eigen::aligned_allocator`): x(), y(), z().
/// 3. A range whose elements have data members `.x .y .z` (PCL-style structs such as pcl::PointXYZ).
/// Anything else fails to compile with a message. Coordinates are converted to float.

#include <Eigen/Core>
#include <cstddef>
#include <iterator>
#include <type_traits>
#include <utility>

#include "offroad/core/assert.hpp"
#include "offroad/core/point_cloud2_view.hpp"

namespace offroad {

namespace detail {

template <typename T>
inline constexpr bool kIsEigenDense = std::is_base_of_v<Eigen::DenseBase<T>, T>;

template <typename T, typename = void>
struct HasXyzMembers : std::false_type {};
template <typename T>
struct HasXyzMembers<T, std::void_t<decltype(std::declval<const T&>().x), decltype(std::declval<const T&>().y),
                                    decltype(std::declval<const T&>().z)>> : std::true_type {};

template <typename T, typename = void>
struct IsRange : std::false_type {};
template <typename T>
struct IsRange<
    T, std::void_t<decltype(std::begin(std::declval<const T&>())), decltype(std::end(std::declval<const T&>()))>>
    : std::true_type {};

/// True when an Eigen object of type T stores one point per row (rule 1 above).
template <typename T>
constexpr bool eigen_points_are_rows() {
  constexpr int rows = T::RowsAtCompileTime;
  constexpr int cols = T::ColsAtCompileTime;
  if constexpr (cols == 3 || cols == 4) {
    return true;
  } else if constexpr (rows == 3 || rows == 4) {
    return false;
  } else {
    return static_cast<bool>(T::IsRowMajor);
  }
}

template <typename Element>
using RangeElement = std::remove_cv_t<std::remove_reference_t<Element>>;

}  // namespace detail

/// True when an Eigen type holds one point per row under the dispatch rule of this header.
template <typename Derived>
inline constexpr bool kEigenPointsAreRows = detail::eigen_points_are_rows<Derived>();

/// Number of points in `points` (any layout accepted by for_each_point).
template <typename Points>
std::size_t point_count(const Points& points) {
  if constexpr (std::is_same_v<Points, PointCloud2View>) {
    return points.size();
  } else if constexpr (detail::kIsEigenDense<Points>) {
    return static_cast<std::size_t>(kEigenPointsAreRows<Points> ? points.rows() : points.cols());
  } else {
    static_assert(detail::IsRange<Points>::value, "offroad: a point cloud must be an Eigen object or a range");
    return static_cast<std::size_t>(std::distance(std::begin(points), std::end(points)));
  }
}

/// Calls `f(x, y, z)` (floats) for every point, in order, without copying the cloud.
template <typename Points, typename F>
void for_each_point(const Points& points, F&& f) {
  if constexpr (std::is_same_v<Points, PointCloud2View>) {
    points.for_each_xyz(f);
  } else if constexpr (detail::kIsEigenDense<Points>) {
    if constexpr (kEigenPointsAreRows<Points>) {
      OFFROAD_ASSERT(points.cols() >= 3, "a point per row needs at least 3 columns");
      const Eigen::Index n = points.rows();
      for (Eigen::Index i = 0; i < n; ++i) {
        f(static_cast<float>(points.coeff(i, 0)), static_cast<float>(points.coeff(i, 1)),
          static_cast<float>(points.coeff(i, 2)));
      }
    } else {
      OFFROAD_ASSERT(points.rows() >= 3, "a point per column needs at least 3 rows");
      const Eigen::Index n = points.cols();
      for (Eigen::Index i = 0; i < n; ++i) {
        f(static_cast<float>(points.coeff(0, i)), static_cast<float>(points.coeff(1, i)),
          static_cast<float>(points.coeff(2, i)));
      }
    }
  } else {
    static_assert(detail::IsRange<Points>::value,
                  "offroad: a point cloud must be an Eigen matrix/Map or a range of points");
    using Element = detail::RangeElement<decltype(*std::begin(points))>;
    if constexpr (detail::kIsEigenDense<Element>) {
      static_assert(Element::SizeAtCompileTime == Eigen::Dynamic || Element::SizeAtCompileTime >= 3,
                    "offroad: Eigen point elements need at least 3 coordinates");
      for (const auto& p : points) {
        f(static_cast<float>(p.coeff(0)), static_cast<float>(p.coeff(1)), static_cast<float>(p.coeff(2)));
      }
    } else {
      static_assert(detail::HasXyzMembers<Element>::value,
                    "offroad: point elements must be Eigen vectors or structs with x, y, z data members");
      for (const auto& p : points) f(static_cast<float>(p.x), static_cast<float>(p.y), static_cast<float>(p.z));
    }
  }
}

}  // namespace offroad
