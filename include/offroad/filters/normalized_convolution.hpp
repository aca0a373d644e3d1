#pragma once
/// \file
/// Hole filling of a height map and its certainty by normalized convolution (Knutsson & Westin,
/// 1993): H = (G * (c h)) / (G * c), C = G * c, with a separable Gaussian applicability G, in
/// floating point (no 8-bit quantization of heights).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <type_traits>
#include <vector>

#include "offroad/core/assert.hpp"
#include "offroad/core/error.hpp"
#include "offroad/core/grid_geometry.hpp"
#include "offroad/core/simd_dispatch.hpp"
#include "offroad/filters/cell_rect.hpp"
#include "offroad/filters/detail/normalized_convolution_kernels.hpp"

namespace offroad {

/// Configuration of NormalizedConvolution.
struct NormalizedConvolutionParams {
  /// Standard deviation of the Gaussian applicability, in cells.
  double sigma_cells = 1.5;
  /// Half-width of the applicability in cells: the kernel covers (2r+1) x (2r+1) cells, so no cell
  /// farther than r cells (along x or y) from data is ever filled. 3 gives a 7 x 7 kernel.
  int radius_cells = 3;
  /// Minimum support: a cell that is not observed is filled only when G * c, the fraction of the
  /// applicability's total weight carried by certain data around it, is at least this. Bounds how
  /// far filling reaches into unknown space (at the default sigma and radius, 0.1 fills about two
  /// cells in from the straight edge of a fully certain region). In (0, 1].
  double min_support = 0.1;
  /// A cell is *observed* when its height is finite and its certainty is strictly greater than
  /// this; observed cells keep their height and certainty bit for bit. With the default 0 every
  /// cell with data is kept and only unknown cells are filled; 0.999 keeps only cells with
  /// certainty 1 and replaces partially certain ones by the convolution. In [0, 1).
  double observed_min_certainty = 0.0;
  /// float grids on x86-64: run the two convolutions in their AVX-512 build when the CPU has
  /// AVX-512 (see core/simd_dispatch.hpp; the same operations in the same order, so the same bits as
  /// the SSE2 build). The sweep is bound by arithmetic, so 16 lanes instead of 4 pay off here.
  bool use_avx512_if_available = true;

  void validate() const {
    require(std::isfinite(sigma_cells) && sigma_cells > 0.0, "sigma_cells", "must be finite and > 0");
    require(radius_cells >= 1 && radius_cells <= 64, "radius_cells", "must be in [1, 64]");
    require(min_support > 0.0 && min_support <= 1.0, "min_support", "must be in (0, 1]");
    require(observed_min_certainty >= 0.0 && observed_min_certainty < 1.0, "observed_min_certainty",
            "must be in [0, 1)");
  }
};

/// What one NormalizedConvolution::apply() did, cell counts.
struct NormalizedConvolutionStats {
  long observed = 0;  ///< cells kept exactly (see NormalizedConvolutionParams::observed_min_certainty)
  long filled = 0;    ///< cells given a convolved value (holes filled, partially certain cells replaced)
  long unknown = 0;   ///< cells left unknown (height NaN, certainty 0): not enough support
  long invalid = 0;   ///< cells with positive certainty but a NaN/Inf height, or a NaN certainty: ignored
};

/// Normalized convolution of a height layer weighted by its certainty layer.
///
/// Inputs are dense grids, element (iy, ix), unknown height = NaN, certainty in [0, 1] (0 =
/// unknown). A cell takes part with weight c only when its height is finite and c > 0; a NaN or
/// Inf height, or a NaN certainty, counts as c = 0 (and is counted in `invalid` when c > 0).
/// Outside the grid c = 0, which the normalization accounts for: borders are not pulled to zero.
///
/// Outputs, per cell:
///  - observed (finite h, c > observed_min_certainty): height and certainty copied exactly;
///  - otherwise, when S = G * c >= min_support: height (G * (c h)) / S and certainty S;
///  - otherwise: unknown, height NaN and certainty 0.
/// G is normalized to a total weight of 1, so S is in [0, 1] and reads as a certainty.
///
/// One fused sweep over the rows: each input row is weighted and convolved along x into a ring of
/// 2 radius + 1 rows, and each output row is convolved along y from that ring and given the output
/// rule in the same loop, so nothing but a few rows is ever written besides the outputs (the
/// working set stays in L1/L2). The taps are scaled so that the centre tap is 1 (one
/// multiplication less per cell and pass; the ratio H does not change, S is scaled back once).
/// apply() allocates nothing once the outputs have the right size.
template <typename Scalar = float>
class NormalizedConvolution {
  static_assert(std::is_floating_point_v<Scalar>, "NormalizedConvolution needs float or double");

 public:
  using Grid = GridArray<Scalar>;

  /// Sized for width x height grids. Throws InvalidParameter on bad parameters or sizes.
  NormalizedConvolution(const NormalizedConvolutionParams& params, int width, int height)
      : params_(params), width_(width), height_(height) {
    params_.validate();
    require(width > 0 && height > 0, "width/height", "must be > 0");
#if OFFROAD_AVX512_DISPATCH
    avx512_ = std::is_same_v<Scalar, float> && params_.use_avx512_if_available && detail::cpu_has_avx512();
#endif
    const int r = params_.radius_cells;
    const auto w = static_cast<std::size_t>(width);
    const auto ur = static_cast<std::size_t>(r);
    kernel_.resize(2 * ur + 1);
    double sum = 0.0;
    for (int k = -r; k <= r; ++k) sum += std::exp(-0.5 * k * k / (params_.sigma_cells * params_.sigma_cells));
    for (int k = -r; k <= r; ++k) {
      kernel_[static_cast<std::size_t>(k + r)] =
          static_cast<Scalar>(std::exp(-0.5 * k * k / (params_.sigma_cells * params_.sigma_cells)) / sum);
    }
    // Centre-normalized taps g'[k] = g[k] / g[0]: S' = S / g[0]^2, and H = (G' * ch) / (G' * c).
    const double g0 = std::exp(0.0) / sum;
    taps_.resize(ur + 1);
    for (int k = 0; k <= r; ++k) {
      taps_[static_cast<std::size_t>(k)] =
          static_cast<Scalar>(std::exp(-0.5 * k * k / (params_.sigma_cells * params_.sigma_cells)) / sum / g0);
    }
    centre_squared_ = static_cast<Scalar>(g0 * g0);
    // Weighted input rows, padded by r zeros on each side: r + 1 of them for the certainty (the
    // output rule of row iy reads row iy's weights after rows up to iy + r entered the ring).
    const std::size_t padded = w + 2 * ur;
    prep_c_.assign((ur + 1) * padded, Scalar(0));
    prep_ch_.assign(padded, Scalar(0));
    ring_c_.assign((2 * ur + 1) * w, Scalar(0));
    ring_ch_.assign((2 * ur + 1) * w, Scalar(0));
    zero_row_.assign(w, Scalar(0));
    acc_c_.assign(w, Scalar(0));
    acc_ch_.assign(w, Scalar(0));
    rows_c_.assign(2 * ur + 1, nullptr);
    rows_ch_.assign(2 * ur + 1, nullptr);
  }

  const NormalizedConvolutionParams& params() const { return params_; }
  int width() const { return width_; }
  int height() const { return height_; }
  /// The normalized 1D applicability (2 radius_cells + 1 taps, sum 1); G(dx, dy) = g[dx] g[dy].
  const std::vector<Scalar>& kernel() const { return kernel_; }

  /// Fills `height_filled` and `certainty_filled` (resized to width x height if they differ: the only
  /// allocation). The outputs may be the input arrays themselves (in-place filling).
  NormalizedConvolutionStats apply(const Grid& height, const Grid& certainty, Grid& height_filled,
                                   Grid& certainty_filled) {
    prepare_outputs(height, certainty, height_filled, certainty_filled);
    return run(height, certainty, height_filled, certainty_filled, CellRect::all(width_, height_));
  }

  /// The same when every cell with weight lies inside `support` (outside it the certainty is 0,
  /// or the height unknown): only the cells within radius_cells of `support` (output_region())
  /// are computed and written, bit for bit as apply() computes them; every other cell would be
  /// unknown (height NaN, certainty 0) and is left as it is. The stats count the whole grid.
  NormalizedConvolutionStats apply(const Grid& height, const Grid& certainty, Grid& height_filled,
                                   Grid& certainty_filled, const CellRect& support) {
    prepare_outputs(height, certainty, height_filled, certainty_filled);
    return run(height, certainty, height_filled, certainty_filled, output_region(support));
  }

  /// True when apply() runs the AVX-512 build (see NormalizedConvolutionParams::use_avx512_if_available).
  bool uses_avx512() const { return avx512_; }

  /// The cells apply(..., support) writes: `support` grown by radius_cells, clipped to the grid.
  CellRect output_region(const CellRect& support) const { return support.grown(params_.radius_cells, width_, height_); }

 private:
  void prepare_outputs(const Grid& height, const Grid& certainty, Grid& height_filled, Grid& certainty_filled) const {
    OFFROAD_ASSERT(height.rows() == height_ && height.cols() == width_, "height layer size mismatch");
    OFFROAD_ASSERT(certainty.rows() == height_ && certainty.cols() == width_, "certainty layer size mismatch");
    static_cast<void>(height);
    static_cast<void>(certainty);
    if (height_filled.rows() != height_ || height_filled.cols() != width_) height_filled.resize(height_, width_);
    if (certainty_filled.rows() != height_ || certainty_filled.cols() != width_) {
      certainty_filled.resize(height_, width_);
    }
  }

  // The sweep over region `o`, with c = 0 outside it.
  NormalizedConvolutionStats run(const Grid& height, const Grid& certainty, Grid& height_filled, Grid& certainty_filled,
                                 const CellRect& o) {
    NormalizedConvolutionStats stats;
    const long cells = static_cast<long>(width_) * height_;
    if (o.empty()) {
      stats.unknown = cells;
      return stats;
    }
    const int r = params_.radius_cells;
    const int ring = 2 * r + 1;
    const std::ptrdiff_t stride = width_;
    const std::ptrdiff_t w = o.width();
    const std::ptrdiff_t padded = stride + 2 * r;
    const Scalar min_support = static_cast<Scalar>(params_.min_support);
    const Scalar observed_min = static_cast<Scalar>(params_.observed_min_certainty);
    long invalid = 0;
    unsigned long observed = 0;
    unsigned long filled = 0;
    for (int iy = o.y0 - r; iy < o.y1; ++iy) {
      // Row iy + r enters the ring: weights, then the convolution along x.
      const int in = iy + r;
      if (in >= o.y0 && in < o.y1) {
        const std::ptrdiff_t at = in * stride + o.x0;
        Scalar* pc = prep_c_.data() + ((in - o.y0) % (r + 1)) * padded + r;
        Scalar* pch = prep_ch_.data() + r;
        invalid += prepare(height.data() + at, certainty.data() + at, pc, pch, w);
        for (int k = 0; k < r; ++k) pc[w + k] = pch[w + k] = Scalar(0);  // right padding (w varies)
        const std::ptrdiff_t slot = ((in - o.y0) % ring) * stride;
        dispatch([&](auto radius) {
          convolve_row<decltype(radius)::value>(pc, pch, ring_c_.data() + slot, ring_ch_.data() + slot, w);
        });
      }
      if (iy < o.y0) continue;
      // Output row iy: the convolution along y over rows iy - r .. iy + r (zero outside o), fused
      // with the output rule.
      for (int k = -r; k <= r; ++k) {
        const int row = iy + k;
        const bool inside = row >= o.y0 && row < o.y1;
        const std::ptrdiff_t slot = inside ? ((row - o.y0) % ring) * stride : 0;
        rows_c_[static_cast<std::size_t>(k + r)] = inside ? ring_c_.data() + slot : zero_row_.data();
        rows_ch_[static_cast<std::size_t>(k + r)] = inside ? ring_ch_.data() + slot : zero_row_.data();
      }
      const std::ptrdiff_t at = iy * stride + o.x0;
      const Scalar* pc = prep_c_.data() + ((iy - o.y0) % (r + 1)) * padded + r;
      dispatch([&](auto radius) {
        column_and_finish<decltype(radius)::value>(pc, height.data() + at, min_support, observed_min,
                                                   height_filled.data() + at, certainty_filled.data() + at, w, observed,
                                                   filled);
      });
    }
    stats.invalid = invalid;
    stats.observed = static_cast<long>(observed);
    stats.filled = static_cast<long>(filled);
    stats.unknown = cells - stats.observed - stats.filled;
    return stats;
  }

  // Calls fn(std::integral_constant<int, R>) with R = radius_cells for the small radii (the taps
  // then unroll at compile time: no loop overhead per tap and block), R = 0 (runtime radius) else.
  template <typename Fn>
  void dispatch(Fn&& fn) const {
    switch (params_.radius_cells) {
      case 1:
        return fn(std::integral_constant<int, 1>{});
      case 2:
        return fn(std::integral_constant<int, 2>{});
      case 3:
        return fn(std::integral_constant<int, 3>{});
      case 4:
        return fn(std::integral_constant<int, 4>{});
      case 5:
        return fn(std::integral_constant<int, 5>{});
      default:
        return fn(std::integral_constant<int, 0>{});
    }
  }

  detail::NcTaps<Scalar> taps() const { return {taps_.data(), params_.radius_cells}; }

  // The certainty-weighted inputs of one row; returns the invalid cells.
  static long prepare(const Scalar* OFFROAD_RESTRICT h_row, const Scalar* OFFROAD_RESTRICT c_row,
                      Scalar* OFFROAD_RESTRICT pc, Scalar* OFFROAD_RESTRICT pch, std::ptrdiff_t w) {
    std::ptrdiff_t x0 = 0;
    long invalid = 0;
#if defined(__SSE2__)
    if constexpr (std::is_same_v<Scalar, float>) x0 = detail::prepare_row_sse2(h_row, c_row, pc, pch, w, invalid);
#endif
    return invalid + detail::prepare_row_scalar(h_row, c_row, pc, pch, x0, w);
  }

  // Row pc / pch (zero-padded by r cells) convolved along x into oc / och, widest build first.
  template <int R>
  void convolve_row(const Scalar* OFFROAD_RESTRICT pc, const Scalar* OFFROAD_RESTRICT pch, Scalar* OFFROAD_RESTRICT oc,
                    Scalar* OFFROAD_RESTRICT och, std::ptrdiff_t w) const {
    std::ptrdiff_t x0 = 0;
#if OFFROAD_AVX512_DISPATCH
    if constexpr (std::is_same_v<Scalar, float>) {
      if (avx512_) x0 = detail::convolve_row_avx512<R>(taps(), pc, pch, oc, och, w);
    }
#endif
#if defined(__SSE2__)
    if constexpr (std::is_same_v<Scalar, float>) x0 = detail::convolve_row_sse2<R>(taps(), pc, pch, oc, och, x0, w);
#endif
    detail::convolve_row_scalar<R>(taps(), pc, pch, oc, och, x0, w);
  }

  // One output row: the convolution along y over rows_c_ / rows_ch_ and the output rule (see the
  // class comment and detail/normalized_convolution_kernels.hpp), widest build first.
  template <int R>
  void column_and_finish(const Scalar* OFFROAD_RESTRICT pc, const Scalar* h_row, Scalar min_support,
                         Scalar observed_min, Scalar* ho, Scalar* co, std::ptrdiff_t w, unsigned long& observed,
                         unsigned long& filled) {
    const int r = R > 0 ? R : params_.radius_cells;
    const detail::NcColumnRows<Scalar> rows{rows_c_.data() + r, rows_ch_.data() + r};
    const detail::NcOutputRule<Scalar> rule{min_support, observed_min, centre_squared_};
    std::ptrdiff_t x0 = 0;
#if OFFROAD_AVX512_DISPATCH
    if constexpr (std::is_same_v<Scalar, float>) {
      if (avx512_) x0 = detail::column_and_finish_avx512<R>(taps(), rows, rule, pc, h_row, ho, co, w, observed, filled);
    }
#endif
#if defined(__SSE2__)
    if constexpr (std::is_same_v<Scalar, float>) {
      x0 = detail::column_and_finish_sse2<R>(taps(), rows, rule, pc, h_row, ho, co, x0, w, observed, filled);
    }
#endif
    if (x0 == w) return;
    detail::column_sums_scalar<R>(taps(), rows, acc_c_.data(), acc_ch_.data(), x0, w);
    detail::output_rule_scalar(rule, pc, h_row, acc_c_.data(), acc_ch_.data(), ho, co, x0, w, observed, filled);
  }

  NormalizedConvolutionParams params_;
  bool avx512_ = false;
  int width_;
  int height_;
  std::vector<Scalar> kernel_;
  std::vector<Scalar> taps_;                     // g[k] / g[0], k = 0..r
  Scalar centre_squared_ = Scalar(1);            // g[0]^2: S = S' g[0]^2
  std::vector<Scalar> prep_c_, prep_ch_;         // weighted input rows, zero-padded (r + 1 of prep_c_)
  std::vector<Scalar> ring_c_, ring_ch_;         // the last 2r + 1 rows convolved along x
  std::vector<Scalar> zero_row_;                 // stands for the rows outside the region
  std::vector<Scalar> acc_c_, acc_ch_;           // column sums of one row (portable path)
  std::vector<const Scalar*> rows_c_, rows_ch_;  // the 2r + 1 rows of the current output row
};

using NormalizedConvolutionf = NormalizedConvolution<float>;
using NormalizedConvolutiond = NormalizedConvolution<double>;

}  // namespace offroad
