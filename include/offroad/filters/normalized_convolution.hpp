#pragma once
/// \file
/// Hole filling of a height map and its certainty by normalized convolution (Knutsson & Westin,
/// 1993): H = (G * (c h)) / (G * c), C = G * c, with a separable Gaussian applicability G, in
/// floating point (no 8-bit quantization of heights).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <type_traits>
#include <vector>

#include "offroad/core/assert.hpp"
#include "offroad/core/error.hpp"
#include "offroad/core/grid_geometry.hpp"
#include "offroad/filters/detail/bit_select.hpp"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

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
/// Two separable passes (rows, then columns fused with the output step) over preallocated buffers:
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
    const int r = params_.radius_cells;
    const auto w = static_cast<std::size_t>(width);
    kernel_.resize(static_cast<std::size_t>(2 * r + 1));
    double sum = 0.0;
    for (int k = -r; k <= r; ++k) sum += std::exp(-0.5 * k * k / (params_.sigma_cells * params_.sigma_cells));
    for (int k = -r; k <= r; ++k) {
      kernel_[static_cast<std::size_t>(k + r)] =
          static_cast<Scalar>(std::exp(-0.5 * k * k / (params_.sigma_cells * params_.sigma_cells)) / sum);
    }
    // Row buffers padded by r zeros on each side; column buffers padded by r zero rows above and
    // below. The padding is never written, so it stays zero (c = 0 outside the grid).
    row_c_.assign(w + 2 * static_cast<std::size_t>(r), Scalar(0));
    row_ch_.assign(w + 2 * static_cast<std::size_t>(r), Scalar(0));
    const std::size_t rows = static_cast<std::size_t>(height) + 2 * static_cast<std::size_t>(r);
    col_c_.assign(rows * w, Scalar(0));
    col_ch_.assign(rows * w, Scalar(0));
    acc_c_.assign(w, Scalar(0));
    acc_ch_.assign(w, Scalar(0));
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
    OFFROAD_ASSERT(height.rows() == height_ && height.cols() == width_, "height layer size mismatch");
    OFFROAD_ASSERT(certainty.rows() == height_ && certainty.cols() == width_, "certainty layer size mismatch");
    if (height_filled.rows() != height_ || height_filled.cols() != width_) height_filled.resize(height_, width_);
    if (certainty_filled.rows() != height_ || certainty_filled.cols() != width_) {
      certainty_filled.resize(height_, width_);
    }
    const int r = params_.radius_cells;
    const std::ptrdiff_t w = width_;
    const Scalar* g = kernel_.data();
    NormalizedConvolutionStats stats;

    // Pass 1: per row, certainty-weighted heights, then the row convolution into the column
    // buffers (whose r zero rows above and below stand for the outside of the grid).
    long invalid = 0;
    for (int iy = 0; iy < height_; ++iy) {
      invalid += prepare(height.data() + iy * w, certainty.data() + iy * w, row_c_.data() + r, row_ch_.data() + r, w);
      convolve(row_c_.data(), row_ch_.data(), 1, g, r, col_c_.data() + (iy + r) * w, col_ch_.data() + (iy + r) * w, w);
    }
    stats.invalid = invalid;

    // Pass 2: column convolution, one output row at a time, then the output rule on that row. The
    // inputs are read again here (not before), so the outputs may be the inputs.
    const Scalar min_support = static_cast<Scalar>(params_.min_support);
    const Scalar observed_min = static_cast<Scalar>(params_.observed_min_certainty);
    long observed = 0;
    long filled = 0;
    for (int iy = 0; iy < height_; ++iy) {
      convolve(col_c_.data() + iy * w, col_ch_.data() + iy * w, w, g, r, acc_c_.data(), acc_ch_.data(), w);
      finish(height.data() + iy * w, certainty.data() + iy * w, acc_c_.data(), acc_ch_.data(), min_support,
             observed_min, height_filled.data() + iy * w, certainty_filled.data() + iy * w, w, observed, filled);
    }
    stats.observed = observed;
    stats.filled = filled;
    stats.unknown = static_cast<long>(width_) * height_ - observed - filled;
    return stats;
  }

 private:
  // out[x] = sum_{k=-r..r} g[r + k] in[x + (r + k) step] for both layers: step 1 is the row pass
  // over a zero-padded row, step w the column pass over zero-padded rows. The kernel is symmetric,
  // so each pair of taps costs one multiplication.
  static void convolve(const Scalar* OFFROAD_RESTRICT in_c, const Scalar* OFFROAD_RESTRICT in_ch, std::ptrdiff_t step,
                       const Scalar* OFFROAD_RESTRICT g, int r, Scalar* OFFROAD_RESTRICT out_c,
                       Scalar* OFFROAD_RESTRICT out_ch, std::ptrdiff_t w) {
    std::ptrdiff_t x0 = 0;
#if defined(__SSE2__)
    if constexpr (std::is_same_v<Scalar, float>) x0 = convolve_sse2(in_c, in_ch, step, g, r, out_c, out_ch, w);
#endif
    if (x0 == w) return;
    const Scalar* centre_c = in_c + r * step;
    const Scalar* centre_ch = in_ch + r * step;
    {
      const Scalar g0 = g[r];
      for (std::ptrdiff_t x = x0; x < w; ++x) {
        out_c[x] = g0 * centre_c[x];
        out_ch[x] = g0 * centre_ch[x];
      }
    }
    for (int k = 1; k <= r; ++k) {
      const Scalar gk = g[r + k];
      const Scalar* am = centre_c - k * step;
      const Scalar* ap = centre_c + k * step;
      const Scalar* bm = centre_ch - k * step;
      const Scalar* bp = centre_ch + k * step;
      for (std::ptrdiff_t x = x0; x < w; ++x) {
        out_c[x] += gk * (am[x] + ap[x]);
        out_ch[x] += gk * (bm[x] + bp[x]);
      }
    }
  }

#if defined(__SSE2__)
  // Blocks of 8 cells per layer with the sums held in registers across the taps (compilers do
  // not keep such a block in registers by themselves). Returns the first cell not done.
  static std::ptrdiff_t convolve_sse2(const float* OFFROAD_RESTRICT in_c, const float* OFFROAD_RESTRICT in_ch,
                                      std::ptrdiff_t step, const float* OFFROAD_RESTRICT g, int r,
                                      float* OFFROAD_RESTRICT out_c, float* OFFROAD_RESTRICT out_ch, std::ptrdiff_t w) {
    const float* centre_c = in_c + r * step;
    const float* centre_ch = in_ch + r * step;
    const __m128 g0 = _mm_set1_ps(g[r]);
    std::ptrdiff_t x = 0;
    for (; x + 8 <= w; x += 8) {
      __m128 c0 = _mm_mul_ps(g0, _mm_loadu_ps(centre_c + x));
      __m128 c1 = _mm_mul_ps(g0, _mm_loadu_ps(centre_c + x + 4));
      __m128 h0 = _mm_mul_ps(g0, _mm_loadu_ps(centre_ch + x));
      __m128 h1 = _mm_mul_ps(g0, _mm_loadu_ps(centre_ch + x + 4));
      for (int k = 1; k <= r; ++k) {
        const __m128 gk = _mm_set1_ps(g[r + k]);
        const std::ptrdiff_t off = k * step;
        c0 = _mm_add_ps(c0,
                        _mm_mul_ps(gk, _mm_add_ps(_mm_loadu_ps(centre_c + x - off), _mm_loadu_ps(centre_c + x + off))));
        c1 = _mm_add_ps(
            c1, _mm_mul_ps(gk, _mm_add_ps(_mm_loadu_ps(centre_c + x + 4 - off), _mm_loadu_ps(centre_c + x + 4 + off))));
        h0 = _mm_add_ps(
            h0, _mm_mul_ps(gk, _mm_add_ps(_mm_loadu_ps(centre_ch + x - off), _mm_loadu_ps(centre_ch + x + off))));
        h1 = _mm_add_ps(h1, _mm_mul_ps(gk, _mm_add_ps(_mm_loadu_ps(centre_ch + x + 4 - off),
                                                      _mm_loadu_ps(centre_ch + x + 4 + off))));
      }
      _mm_storeu_ps(out_c + x, c0);
      _mm_storeu_ps(out_c + x + 4, c1);
      _mm_storeu_ps(out_ch + x, h0);
      _mm_storeu_ps(out_ch + x + 4, h1);
    }
    return x;
  }
#endif

  // The certainty-weighted inputs of one row; returns the invalid cells.
  static long prepare(const Scalar* OFFROAD_RESTRICT h_row, const Scalar* OFFROAD_RESTRICT c_row,
                      Scalar* OFFROAD_RESTRICT pc, Scalar* OFFROAD_RESTRICT pch, std::ptrdiff_t w) {
    unsigned invalid = 0;  // 32-bit counters vectorize without widening
    for (std::ptrdiff_t ix = 0; ix < w; ++ix) {
      const Scalar h = h_row[ix];
      const Scalar c = c_row[ix];
      const bool finite_h = (h - h) == Scalar(0);  // false for NaN and +-Inf
      const bool positive_c = c > Scalar(0);       // false for NaN
      // Non-short-circuit & keeps the loop free of branches, so it vectorizes.
      const bool valid = finite_h & positive_c;
      pc[ix] = detail::bit_select(valid, c, Scalar(0));
      pch[ix] = detail::bit_select(valid, c * h, Scalar(0));
      invalid += static_cast<unsigned>(positive_c & !finite_h) + static_cast<unsigned>(c != c);
    }
    return static_cast<long>(invalid);
  }

  // The output rule for one row (see the class comment); counts observed and filled cells.
  static void finish(const Scalar* h_row, const Scalar* c_row, const Scalar* OFFROAD_RESTRICT support_row,
                     const Scalar* OFFROAD_RESTRICT weighted_row, Scalar min_support, Scalar observed_min, Scalar* ho,
                     Scalar* co, std::ptrdiff_t w, long& observed, long& filled) {
    const Scalar nan = std::numeric_limits<Scalar>::quiet_NaN();
    const Scalar tiny = std::numeric_limits<Scalar>::min();
    unsigned row_observed = 0;
    unsigned row_filled = 0;
    for (std::ptrdiff_t ix = 0; ix < w; ++ix) {
      const Scalar h = h_row[ix];
      const Scalar c = c_row[ix];
      const Scalar support = support_row[ix];
      const bool is_observed = ((h - h) == Scalar(0)) & (c > observed_min);
      const bool is_filled = !is_observed & (support >= min_support);
      const Scalar fill_h = weighted_row[ix] / std::max(support, tiny);
      ho[ix] = detail::bit_select(is_observed, h, detail::bit_select(is_filled, fill_h, nan));
      co[ix] = detail::bit_select(is_observed, c, detail::bit_select(is_filled, support, Scalar(0)));
      row_observed += static_cast<unsigned>(is_observed);
      row_filled += static_cast<unsigned>(is_filled);
    }
    observed += static_cast<long>(row_observed);
    filled += static_cast<long>(row_filled);
  }

  NormalizedConvolutionParams params_;
  int width_;
  int height_;
  std::vector<Scalar> kernel_;
  std::vector<Scalar> row_c_, row_ch_;  // padded row inputs
  std::vector<Scalar> col_c_, col_ch_;  // horizontally convolved, padded by r rows
  std::vector<Scalar> acc_c_, acc_ch_;  // one output row of the vertical pass
};

using NormalizedConvolutionf = NormalizedConvolution<float>;
using NormalizedConvolutiond = NormalizedConvolution<double>;

}  // namespace offroad
