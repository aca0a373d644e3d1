#pragma once
/// \file
/// A non-owning view of a dense row-major grid together with its placement in the world: how
/// cost maps and layers are handed from one component to the next without copying.

#include <cstddef>
#include <type_traits>

#include "offroad/core/assert.hpp"
#include "offroad/core/grid_geometry.hpp"

namespace offroad {

/// View of `geometry.width x geometry.height` elements, element (ix, iy) at data[iy * stride + ix].
template <typename T>
class GridView {
 public:
  using value_type = std::remove_const_t<T>;

  GridView() = default;
  GridView(T* data, std::ptrdiff_t stride, const GridGeometry& geometry)
      : data_(data), stride_(stride), geometry_(geometry) {
    OFFROAD_ASSERT(stride >= geometry.width, "stride must cover a row");
  }
  /// A view of a whole GridArray (row-major, element (iy, ix)).
  template <typename Array, typename = std::enable_if_t<
                                std::is_same_v<std::remove_const_t<typename Array::Scalar>, std::remove_const_t<T>>>>
  GridView(Array& array, const GridGeometry& geometry) : GridView(array.data(), array.cols(), geometry) {
    static_assert(Array::IsRowMajor, "GridView needs a row-major array: element (iy, ix)");
    OFFROAD_ASSERT(array.rows() == geometry.height && array.cols() == geometry.width,
                   "array size must match the geometry");
  }

  int width() const { return geometry_.width; }
  int height() const { return geometry_.height; }
  std::ptrdiff_t stride() const { return stride_; }
  const GridGeometry& geometry() const { return geometry_; }
  T* data() const { return data_; }

  T& operator()(int ix, int iy) const {
    OFFROAD_ASSERT(geometry_.contains(ix, iy), "cell outside the grid");
    return data_[static_cast<std::ptrdiff_t>(iy) * stride_ + ix];
  }
  T* row(int iy) const { return data_ + static_cast<std::ptrdiff_t>(iy) * stride_; }

 private:
  T* data_ = nullptr;
  std::ptrdiff_t stride_ = 0;
  GridGeometry geometry_{};
};

/// A read-only view of per-cell costs (see kLethalCost): what A* and the sampler read.
using CostView = GridView<const float>;

}  // namespace offroad
