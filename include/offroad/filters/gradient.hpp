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
    // Three rolling rows (below, current, above) of zeroed heights and known flags, padded by one
    // unknown cell each side; a fourth all-unknown row stands for the outside of the grid.
    for (auto& b : rows_) b.assign(2 * (w + 2), Scalar(0));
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
    // Row buffers: [0, w + 2) zeroed heights, [w + 2, 2 (w + 2)) known flags (1 or 0), cell ix at
    // offset ix + 1.
    Scalar* below = rows_[0].data();
    Scalar* cur = rows_[1].data();
    Scalar* above = rows_[2].data();
    const Scalar* outside = rows_[3].data();
    prepare(height.data(), cur + 1, cur + w + 3, w);
    long known = 0;
    for (int iy = 0; iy < height_; ++iy) {
      if (iy + 1 < height_) prepare(height.data() + (iy + 1) * w, above + 1, above + w + 3, w);
      const Scalar* b = iy > 0 ? below : outside;
      const Scalar* a = iy + 1 < height_ ? above : outside;
      Scalar* s_out = slope.data() + iy * w;
      known += row(height.data() + iy * w, cur + 1, cur + w + 3, b + 1, b + w + 3, a + 1, a + w + 3, inv_res, s_out,
                   grad_x.data() + iy * w, grad_y.data() + iy * w, w);
      // std::sqrt in the loop above would keep it scalar (errno handling under the default
      // -fmath-errno); Eigen's packet sqrt does not set errno.
      Eigen::Map<Eigen::Array<Scalar, Eigen::Dynamic, 1>> s_row(s_out, w);
      s_row = s_row.sqrt();
      Scalar* done = below;
      below = cur;
      cur = above;
      above = done;
    }
    return known;
  }

 private:
  // z = h where h is finite, else 0; k = 1 where h is finite, else 0.
  static void prepare(const Scalar* OFFROAD_RESTRICT h, Scalar* OFFROAD_RESTRICT z, Scalar* OFFROAD_RESTRICT k,
                      std::ptrdiff_t w) {
    for (std::ptrdiff_t ix = 0; ix < w; ++ix) {
      const bool known = (h[ix] - h[ix]) == Scalar(0);
      z[ix] = detail::bit_select(known, h[ix], Scalar(0));
      k[ix] = detail::bit_select(known, Scalar(1), Scalar(0));
    }
  }

  // One row; writes the squared slope into s_out (sqrt taken afterwards). Returns the known cells.
  static long row(const Scalar* OFFROAD_RESTRICT h, const Scalar* OFFROAD_RESTRICT zc,
                  const Scalar* OFFROAD_RESTRICT kc, const Scalar* OFFROAD_RESTRICT zb,
                  const Scalar* OFFROAD_RESTRICT kb, const Scalar* OFFROAD_RESTRICT za,
                  const Scalar* OFFROAD_RESTRICT ka, Scalar inv_res, Scalar* OFFROAD_RESTRICT s_out,
                  Scalar* OFFROAD_RESTRICT x_out, Scalar* OFFROAD_RESTRICT y_out, std::ptrdiff_t w) {
    // A 32-bit counter: widening a 64-bit one costs a quarter of the loop.
    unsigned known = 0;
    for (std::ptrdiff_t ix = 0; ix < w; ++ix) {
      const Scalar c = h[ix];
      const Scalar unknown_centre = c - c;  // 0, or NaN for a NaN/Inf centre
      const Scalar gx = axis(zc[ix - 1], kc[ix - 1], c, zc[ix + 1], kc[ix + 1], inv_res) + unknown_centre;
      const Scalar gy = axis(zb[ix], kb[ix], c, za[ix], ka[ix], inv_res) + unknown_centre;
      const Scalar s2 = gx * gx + gy * gy;
      x_out[ix] = gx;
      y_out[ix] = gy;
      s_out[ix] = s2;
      known += static_cast<unsigned>(s2 == s2);
    }
    return static_cast<long>(known);
  }

  // One axis, branch-free, from zeroed heights z and known flags k of the two neighbours: an
  // unknown neighbour stands for the centre, h+ - h- = z+ - z- + (k- - k+) c, divided by the
  // number of known neighbours (times res); with none, 0 / 0 gives the NaN. Measured: the division
  // is cheaper than selecting a factor and a NaN.
  static Scalar axis(Scalar zm, Scalar km, Scalar c, Scalar zp, Scalar kp, Scalar inv_res) {
    return ((zp - zm) + (km - kp) * c) * inv_res / (km + kp);
  }

  void resize(Grid& grid) const {
    if (grid.rows() != height_ || grid.cols() != width_) grid.resize(height_, width_);
  }

  GradientParams params_;
  int width_;
  int height_;
  std::vector<Scalar> rows_[4];
};

using Gradientf = Gradient<float>;
using Gradientd = Gradient<double>;

}  // namespace offroad
