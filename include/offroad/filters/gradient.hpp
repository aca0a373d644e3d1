#pragma once
/// \file
/// Numerical gradient of a (filled) height map: central differences, one-sided at the grid edge
/// and next to unknown cells; slope magnitude |grad H| and its x/y components, in metres per metre.

#include <cmath>
#include <cstddef>
#include <type_traits>
#include <vector>

#include "offroad/core/assert.hpp"
#include "offroad/core/error.hpp"
#include "offroad/core/grid_geometry.hpp"
#include "offroad/core/simd_dispatch.hpp"
#include "offroad/filters/cell_rect.hpp"
#include "offroad/filters/detail/gradient_kernels.hpp"

namespace offroad {

/// Configuration of Gradient.
struct GradientParams {
  /// Cell size in metres: the differences are divided by it.
  double resolution_m = 0.2;
  /// float grids on x86-64: run the pass in its AVX-512 build when the CPU has AVX-512 (see
  /// core/simd_dispatch.hpp; the same bits as the SSE2 build). Its 64-byte stores are what makes the
  /// difference: the pass writes three layers and is bound by memory traffic.
  bool use_avx512_if_available = true;

  void validate() const {
    require(std::isfinite(resolution_m) && resolution_m > 0.0, "resolution_m", "must be finite and > 0");
  }
};

/// Numerical gradient of a dense height layer (element (iy, ix), unknown = NaN).
///
/// Along each axis, at cell (ix, iy) with height h0 and neighbours h- (ix-1 or iy-1) and h+ (ix+1 or
/// iy+1): (h+ - h-) / (2 res) when both are known, (h+ - h0) / res or (h0 - h-) / res when only one
/// is (a cell outside the grid is unknown), NaN when neither is. The component along +x is dH/dx
/// (towards increasing ix), along +y dH/dy (increasing iy, i.e. world +y). An unknown (NaN or
/// infinite) cell gets NaN in all three outputs; the slope is sqrt(gx^2 + gy^2), NaN when either
/// component is.
template <typename Scalar = float>
class Gradient {
  static_assert(std::is_floating_point_v<Scalar>, "Gradient needs float or double");

 public:
  using Grid = GridArray<Scalar>;

  /// Sized for width x height grids. Throws InvalidParameter on bad parameters or sizes.
  Gradient(const GradientParams& params, int width, int height) : params_(params), width_(width), height_(height) {
    params_.validate();
    require(width > 0 && height > 0, "width/height", "must be > 0");
    const auto w = static_cast<std::size_t>(width);
    // The rolling rows of detail::gradient_generic: three of zeroed heights and known flags,
    // padded by one unknown cell each side, and an all-unknown row for the outside of the grid.
    for (auto& b : rows_) b.assign(2 * (w + 2), Scalar(0));
#if OFFROAD_AVX512_DISPATCH
    avx512_ = std::is_same_v<Scalar, float> && params_.use_avx512_if_available && detail::cpu_has_avx512();
#endif
  }

  /// True when compute() runs the AVX-512 build (see GradientParams::use_avx512_if_available).
  bool uses_avx512() const { return avx512_; }

  const GradientParams& params() const { return params_; }

  /// Computes slope magnitude and components (outputs resized when their size differs: the only
  /// allocation). Returns the number of cells with a known (finite) slope. The outputs must not
  /// alias `height`.
  long compute(const Grid& height, Grid& slope, Grid& grad_x, Grid& grad_y) {
    return compute(height, slope, grad_x, grad_y, CellRect::all(width_, height_));
  }

  /// The same for the cells inside `region` only (clipped to the grid), with every cell outside it
  /// taken as unknown: inside, the result is bit for bit that of compute() on a grid that is
  /// unknown outside `region`. Cells outside `region` are not written. Returns the known cells.
  long compute(const Grid& height, Grid& slope, Grid& grad_x, Grid& grad_y, const CellRect& region) {
    OFFROAD_ASSERT(height.rows() == height_ && height.cols() == width_, "height layer size mismatch");
    resize(slope);
    resize(grad_x);
    resize(grad_y);
    const CellRect r = region.clipped(width_, height_);
    if (r.empty()) return 0;
#if OFFROAD_AVX512_DISPATCH
    if constexpr (std::is_same_v<Scalar, float>) {
      if (avx512_) {
        return detail::gradient_avx512(height.data(), slope.data(), grad_x.data(), grad_y.data(), width_, r,
                                       params_.resolution_m);
      }
    }
#endif
#if defined(__SSE2__)
    if constexpr (std::is_same_v<Scalar, float>) {
      return detail::gradient_sse2(height.data(), slope.data(), grad_x.data(), grad_y.data(), width_, r,
                                   params_.resolution_m);
    }
#endif
    return detail::gradient_generic(height.data(), width_, r, static_cast<Scalar>(1.0 / params_.resolution_m), rows_,
                                    slope.data(), grad_x.data(), grad_y.data());
  }

 private:
  void resize(Grid& grid) const {
    if (grid.rows() != height_ || grid.cols() != width_) grid.resize(height_, width_);
  }

  GradientParams params_;
  bool avx512_ = false;
  int width_;
  int height_;
  std::vector<Scalar> rows_[4];
};

using Gradientf = Gradient<float>;
using Gradientd = Gradient<double>;

}  // namespace offroad
