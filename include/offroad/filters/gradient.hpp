#pragma once
/// \file
/// Numerical gradient of a (filled) height map: central differences, one-sided at the grid edge
/// and next to unknown cells; slope magnitude |grad H| and its x/y components, in metres per metre.

#include <cmath>
#include <cstddef>
#include <limits>
#include <type_traits>
#include <vector>

#include "offroad/core/assert.hpp"
#include "offroad/core/error.hpp"
#include "offroad/core/grid_geometry.hpp"
#include "offroad/filters/detail/bit_select.hpp"

namespace offroad {

/// Configuration of Gradient.
struct GradientParams {
  /// Cell size in metres: the differences are divided by it.
  double resolution_m = 0.2;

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
    nan_row_.assign(w, std::numeric_limits<Scalar>::quiet_NaN());
    padded_.assign(w + 2, std::numeric_limits<Scalar>::quiet_NaN());
  }

  const GradientParams& params() const { return params_; }

  /// Computes slope magnitude and components (outputs resized when their size differs: the only
  /// allocation). Returns the number of cells with a known (finite) slope. The outputs must not
  /// alias `height`.
  long compute(const Grid& height, Grid& slope, Grid& grad_x, Grid& grad_y) {
    OFFROAD_ASSERT(height.rows() == height_ && height.cols() == width_, "height layer size mismatch");
    resize(slope);
    resize(grad_x);
    resize(grad_y);
    const std::ptrdiff_t w = width_;
    const Scalar inv_res = static_cast<Scalar>(1.0 / params_.resolution_m);
    long known = 0;
    for (int iy = 0; iy < height_; ++iy) {
      const Scalar* cur = height.data() + iy * w;
      const Scalar* below = iy > 0 ? height.data() + (iy - 1) * w : nan_row_.data();
      const Scalar* above = iy + 1 < height_ ? height.data() + (iy + 1) * w : nan_row_.data();
      // The row with an unknown cell on each side, so the x differences need no edge case.
      Scalar* p = padded_.data() + 1;
      for (std::ptrdiff_t ix = 0; ix < w; ++ix) p[ix] = cur[ix];
      Scalar* s_out = slope.data() + iy * w;
      Scalar* x_out = grad_x.data() + iy * w;
      Scalar* y_out = grad_y.data() + iy * w;
      const long row_known = row(p, below, above, inv_res, s_out, x_out, y_out, w);
      known += row_known;
      // std::sqrt in the loop above would keep it scalar (errno handling under the default
      // -fmath-errno); Eigen's packet sqrt does not set errno.
      Eigen::Map<Eigen::Array<Scalar, Eigen::Dynamic, 1>> s_row(s_out, w);
      s_row = s_row.sqrt();
    }
    return known;
  }

 private:
  // One row; writes squared slope into s_out (sqrt taken afterwards). Returns the known cells.
  static long row(const Scalar* OFFROAD_RESTRICT p, const Scalar* OFFROAD_RESTRICT below,
                  const Scalar* OFFROAD_RESTRICT above, Scalar inv_res, Scalar* OFFROAD_RESTRICT s_out,
                  Scalar* OFFROAD_RESTRICT x_out, Scalar* OFFROAD_RESTRICT y_out, std::ptrdiff_t w) {
    // A 32-bit counter: widening a 64-bit one costs a quarter of the loop.
    unsigned known = 0;
    for (std::ptrdiff_t ix = 0; ix < w; ++ix) {
      const Scalar c = p[ix];
      const Scalar gx = axis(p[ix - 1], c, p[ix + 1], inv_res);
      const Scalar gy = axis(below[ix], c, above[ix], inv_res);
      const Scalar s2 = gx * gx + gy * gy;
      x_out[ix] = gx;
      y_out[ix] = gy;
      s_out[ix] = s2;
      known += static_cast<unsigned>(s2 == s2);
    }
    return static_cast<long>(known);
  }

  // One axis, branch-free: an unknown neighbour is replaced by the centre (so its difference is
  // 0) and the factor halves when both are known; (c - c) turns an unknown centre into NaN, and a
  // cell with no known neighbour gets NaN. Selects instead of a division: divisions dominated.
  static Scalar axis(Scalar minus, Scalar c, Scalar plus, Scalar inv_res) {
    const bool known_minus = (minus - minus) == Scalar(0);
    const bool known_plus = (plus - plus) == Scalar(0);
    const Scalar hm = detail::bit_select(known_minus, minus, c);
    const Scalar hp = detail::bit_select(known_plus, plus, c);
    const Scalar factor = detail::bit_select(known_minus & known_plus, Scalar(0.5) * inv_res, inv_res);
    const Scalar none =
        detail::bit_select(known_minus | known_plus, Scalar(0), std::numeric_limits<Scalar>::quiet_NaN());
    return (hp - hm) * factor + (c - c) + none;
  }

  void resize(Grid& grid) const {
    if (grid.rows() != height_ || grid.cols() != width_) grid.resize(height_, width_);
  }

  GradientParams params_;
  int width_;
  int height_;
  std::vector<Scalar> nan_row_;
  std::vector<Scalar> padded_;
};

using Gradientf = Gradient<float>;
using Gradientd = Gradient<double>;

}  // namespace offroad
