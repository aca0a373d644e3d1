#pragma once
/// \file
/// Hole filling of a height map and its certainty by normalized convolution (Knutsson & Westin,
/// 1993): H = (G * (c h)) / (G * c), C = G * c, with a separable Gaussian applicability G, in
/// floating point (no 8-bit quantization of heights).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <type_traits>
#include <utility>
#include <vector>

#include "offroad/core/assert.hpp"
#include "offroad/core/error.hpp"
#include "offroad/core/grid_geometry.hpp"
#include "offroad/core/simd_dispatch.hpp"
#include "offroad/filters/cell_rect.hpp"
#include "offroad/core/bit_select.hpp"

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

  // Sizes of the per-call local arrays for a compile-time radius R (1 when R = 0: unused).
  template <int R>
  static constexpr std::size_t kTaps = R > 0 ? static_cast<std::size_t>(R) + 1 : 1;
  template <int R>
  static constexpr std::size_t kRows = R > 0 ? 2 * static_cast<std::size_t>(R) + 1 : 1;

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

  // out[x] = p[x] + sum_k g'[k] (p[x - k] + p[x + k]) for both layers of a zero-padded row.
  // R: the radius when known at compile time, 0 for params_.radius_cells.
  template <int R>
  void convolve_row(const Scalar* OFFROAD_RESTRICT pc, const Scalar* OFFROAD_RESTRICT pch, Scalar* OFFROAD_RESTRICT oc,
                    Scalar* OFFROAD_RESTRICT och, std::ptrdiff_t w) const {
    const int r = R > 0 ? R : params_.radius_cells;
    const Scalar* g = taps_.data();
    std::ptrdiff_t x0 = 0;
#if OFFROAD_AVX512_DISPATCH
    if constexpr (std::is_same_v<Scalar, float>) {
      if (avx512_) x0 = convolve_row_avx512<R>(pc, pch, oc, och, w);
    }
#endif
#if defined(__SSE2__)
    if constexpr (std::is_same_v<Scalar, float>) {
      // Blocks of 8 cells per layer with the sums in registers across the taps; with R known the
      // broadcast taps stay in registers too.
      __m128 gv[kTaps<R>];
      if constexpr (R > 0) {
        for (int k = 1; k <= R; ++k) gv[k] = _mm_set1_ps(g[k]);
      }
      const auto tap = [&](int k) {
        if constexpr (R > 0) {
          return gv[k];
        } else {
          return _mm_set1_ps(g[k]);
        }
      };
      for (; x0 + 8 <= w; x0 += 8) {
        __m128 c0 = _mm_loadu_ps(pc + x0);
        __m128 c1 = _mm_loadu_ps(pc + x0 + 4);
        __m128 h0 = _mm_loadu_ps(pch + x0);
        __m128 h1 = _mm_loadu_ps(pch + x0 + 4);
        for (int k = 1; k <= r; ++k) {
          const __m128 gk = tap(k);
          c0 = _mm_add_ps(c0, _mm_mul_ps(gk, _mm_add_ps(_mm_loadu_ps(pc + x0 - k), _mm_loadu_ps(pc + x0 + k))));
          c1 = _mm_add_ps(c1, _mm_mul_ps(gk, _mm_add_ps(_mm_loadu_ps(pc + x0 + 4 - k), _mm_loadu_ps(pc + x0 + 4 + k))));
          h0 = _mm_add_ps(h0, _mm_mul_ps(gk, _mm_add_ps(_mm_loadu_ps(pch + x0 - k), _mm_loadu_ps(pch + x0 + k))));
          h1 = _mm_add_ps(h1,
                          _mm_mul_ps(gk, _mm_add_ps(_mm_loadu_ps(pch + x0 + 4 - k), _mm_loadu_ps(pch + x0 + 4 + k))));
        }
        _mm_storeu_ps(oc + x0, c0);
        _mm_storeu_ps(oc + x0 + 4, c1);
        _mm_storeu_ps(och + x0, h0);
        _mm_storeu_ps(och + x0 + 4, h1);
      }
    }
#endif
    // The rest (everything for double): whole-row AXPYs, the same operations in the same order.
    for (std::ptrdiff_t x = x0; x < w; ++x) {
      oc[x] = pc[x];
      och[x] = pch[x];
    }
    for (int k = 1; k <= r; ++k) {
      const Scalar gk = g[k];
      for (std::ptrdiff_t x = x0; x < w; ++x) {
        oc[x] += gk * (pc[x - k] + pc[x + k]);
        och[x] += gk * (pch[x - k] + pch[x + k]);
      }
    }
  }

  // One output row: the convolution along y over rows_c_ / rows_ch_ and the output rule (see the
  // class comment). `pc` holds the row's weights: observed <=> pc > observed_min (a cell without
  // weight has pc = 0 and observed_min >= 0), and then pc is its certainty bit for bit. h_row may
  // be ho (in-place filling): each cell's input is read before its output is written.
  template <int R>
  void column_and_finish(const Scalar* OFFROAD_RESTRICT pc, const Scalar* h_row, Scalar min_support,
                         Scalar observed_min, Scalar* ho, Scalar* co, std::ptrdiff_t w, unsigned long& observed,
                         unsigned long& filled) {
    const int r = R > 0 ? R : params_.radius_cells;
    const Scalar* g = taps_.data();
    const Scalar* const* rc = rows_c_.data() + r;  // rc[k], k in [-r, r]
    const Scalar* const* rch = rows_ch_.data() + r;
    const Scalar scale = centre_squared_;
    std::ptrdiff_t x0 = 0;
#if OFFROAD_AVX512_DISPATCH
    if constexpr (std::is_same_v<Scalar, float>) {
      if (avx512_) x0 = column_and_finish_avx512<R>(pc, h_row, min_support, observed_min, ho, co, w, observed, filled);
    }
#endif
#if defined(__SSE2__)
    if constexpr (std::is_same_v<Scalar, float>) {
      const __m128 vmin = _mm_set1_ps(min_support);
      const __m128 vobs = _mm_set1_ps(observed_min);
      const __m128 vscale = _mm_set1_ps(scale);
      const __m128 vnan = _mm_set1_ps(std::numeric_limits<float>::quiet_NaN());
      __m128i n_obs = _mm_setzero_si128();
      __m128i n_fill = _mm_setzero_si128();
      // With R known, the row pointers and the broadcast taps are locals the compiler keeps in
      // registers (read through the members they would be reloaded for every block: the stores
      // through float* might alias them).
      const float* lc[kRows<R>];
      const float* lch[kRows<R>];
      __m128 gv[kTaps<R>];
      if constexpr (R > 0) {
        for (int k = -R; k <= R; ++k) {
          lc[k + R] = rc[k];
          lch[k + R] = rch[k];
        }
        for (int k = 1; k <= R; ++k) gv[k] = _mm_set1_ps(g[k]);
      }
      const auto row_c = [&](int k) {
        if constexpr (R > 0) {
          return lc[k + R];
        } else {
          return rc[k];
        }
      };
      const auto row_ch = [&](int k) {
        if constexpr (R > 0) {
          return lch[k + R];
        } else {
          return rch[k];
        }
      };
      const auto tap = [&](int k) {
        if constexpr (R > 0) {
          return gv[k];
        } else {
          return _mm_set1_ps(g[k]);
        }
      };
      for (; x0 + 8 <= w; x0 += 8) {
        __m128 s0 = _mm_loadu_ps(row_c(0) + x0);
        __m128 s1 = _mm_loadu_ps(row_c(0) + x0 + 4);
        __m128 v0 = _mm_loadu_ps(row_ch(0) + x0);
        __m128 v1 = _mm_loadu_ps(row_ch(0) + x0 + 4);
        for (int k = 1; k <= r; ++k) {
          const __m128 gk = tap(k);
          const float* am = row_c(-k) + x0;
          const float* ap = row_c(k) + x0;
          const float* bm = row_ch(-k) + x0;
          const float* bp = row_ch(k) + x0;
          s0 = _mm_add_ps(s0, _mm_mul_ps(gk, _mm_add_ps(_mm_loadu_ps(am), _mm_loadu_ps(ap))));
          s1 = _mm_add_ps(s1, _mm_mul_ps(gk, _mm_add_ps(_mm_loadu_ps(am + 4), _mm_loadu_ps(ap + 4))));
          v0 = _mm_add_ps(v0, _mm_mul_ps(gk, _mm_add_ps(_mm_loadu_ps(bm), _mm_loadu_ps(bp))));
          v1 = _mm_add_ps(v1, _mm_mul_ps(gk, _mm_add_ps(_mm_loadu_ps(bm + 4), _mm_loadu_ps(bp + 4))));
        }
        finish4(s0, v0, _mm_loadu_ps(pc + x0), _mm_loadu_ps(h_row + x0), vmin, vobs, vscale, vnan, ho + x0, co + x0,
                n_obs, n_fill);
        finish4(s1, v1, _mm_loadu_ps(pc + x0 + 4), _mm_loadu_ps(h_row + x0 + 4), vmin, vobs, vscale, vnan, ho + x0 + 4,
                co + x0 + 4, n_obs, n_fill);
      }
      alignas(16) std::uint32_t lanes[8];
      _mm_store_si128(reinterpret_cast<__m128i*>(lanes), n_obs);
      _mm_store_si128(reinterpret_cast<__m128i*>(lanes + 4), n_fill);
      // The masks are -1 per counted lane: the counters went down.
      observed += static_cast<unsigned long>(0u - (lanes[0] + lanes[1] + lanes[2] + lanes[3]));
      filled += static_cast<unsigned long>(0u - (lanes[4] + lanes[5] + lanes[6] + lanes[7]));
    }
#endif
    if (x0 == w) return;
    // The rest (everything for double): the column sums as whole-row AXPYs, then the output rule;
    // the same operations in the same order as above.
    Scalar* OFFROAD_RESTRICT sc = acc_c_.data();
    Scalar* OFFROAD_RESTRICT sch = acc_ch_.data();
    for (std::ptrdiff_t x = x0; x < w; ++x) {
      sc[x] = rc[0][x];
      sch[x] = rch[0][x];
    }
    for (int k = 1; k <= r; ++k) {
      const Scalar gk = g[k];
      const Scalar* OFFROAD_RESTRICT am = rc[-k];
      const Scalar* OFFROAD_RESTRICT ap = rc[k];
      const Scalar* OFFROAD_RESTRICT bm = rch[-k];
      const Scalar* OFFROAD_RESTRICT bp = rch[k];
      for (std::ptrdiff_t x = x0; x < w; ++x) {
        sc[x] += gk * (am[x] + ap[x]);
        sch[x] += gk * (bm[x] + bp[x]);
      }
    }
    const Scalar nan = std::numeric_limits<Scalar>::quiet_NaN();
    unsigned row_observed = 0;  // 32-bit counters vectorize without widening
    unsigned row_filled = 0;
    for (std::ptrdiff_t x = x0; x < w; ++x) {
      const Scalar weight = pc[x];
      const Scalar support = sc[x] * scale;
      const bool is_observed = weight > observed_min;
      const bool supported = support >= min_support;
      const bool is_filled = !is_observed & supported;
      const Scalar h = h_row[x];
      ho[x] = detail::bit_select(is_observed, h, detail::bit_select(supported, sch[x] / sc[x], nan));
      co[x] = detail::bit_select(is_observed, weight, detail::bit_select(is_filled, support, Scalar(0)));
      row_observed += static_cast<unsigned>(is_observed);
      row_filled += static_cast<unsigned>(is_filled);
    }
    observed += row_observed;
    filled += row_filled;
  }

#if OFFROAD_AVX512_DISPATCH
  // convolve_row's blocks, 16 cells per layer; returns where the SSE2 / scalar code goes on.
  template <int R>
  OFFROAD_TARGET_AVX512 std::ptrdiff_t convolve_row_avx512(const float* OFFROAD_RESTRICT pc,
                                                           const float* OFFROAD_RESTRICT pch,
                                                           float* OFFROAD_RESTRICT oc, float* OFFROAD_RESTRICT och,
                                                           std::ptrdiff_t w) const {
    OFFROAD_NO_FP_CONTRACT
    const int r = R > 0 ? R : params_.radius_cells;
    const float* g = taps_.data();
    __m512 gv[kTaps<R>];
    if constexpr (R > 0) {
      for (int k = 1; k <= R; ++k) gv[k] = _mm512_set1_ps(g[k]);
    }
    std::ptrdiff_t x0 = 0;
    for (; x0 + 16 <= w; x0 += 16) {
      __m512 c0 = _mm512_loadu_ps(pc + x0);
      __m512 h0 = _mm512_loadu_ps(pch + x0);
      for (int k = 1; k <= r; ++k) {
        const __m512 gk = R > 0 ? gv[k] : _mm512_set1_ps(g[k]);
        c0 = _mm512_add_ps(
            c0, _mm512_mul_ps(gk, _mm512_add_ps(_mm512_loadu_ps(pc + x0 - k), _mm512_loadu_ps(pc + x0 + k))));
        h0 = _mm512_add_ps(
            h0, _mm512_mul_ps(gk, _mm512_add_ps(_mm512_loadu_ps(pch + x0 - k), _mm512_loadu_ps(pch + x0 + k))));
      }
      _mm512_storeu_ps(oc + x0, c0);
      _mm512_storeu_ps(och + x0, h0);
    }
    return x0;
  }

  // column_and_finish's blocks, 16 cells, with finish4's rule as mask blends (bitwise selects, so
  // the same bits); returns where the SSE2 / scalar code goes on.
  template <int R>
  OFFROAD_TARGET_AVX512 std::ptrdiff_t column_and_finish_avx512(const float* OFFROAD_RESTRICT pc, const float* h_row,
                                                                float min_support, float observed_min, float* ho,
                                                                float* co, std::ptrdiff_t w, unsigned long& observed,
                                                                unsigned long& filled) const {
    OFFROAD_NO_FP_CONTRACT
    const int r = R > 0 ? R : params_.radius_cells;
    const float* g = taps_.data();
    const float* const* rc = rows_c_.data() + r;
    const float* const* rch = rows_ch_.data() + r;
    const __m512 vmin = _mm512_set1_ps(min_support);
    const __m512 vobs = _mm512_set1_ps(observed_min);
    const __m512 vscale = _mm512_set1_ps(centre_squared_);
    const __m512 vnan = _mm512_set1_ps(std::numeric_limits<float>::quiet_NaN());
    const float* lc[kRows<R>];
    const float* lch[kRows<R>];
    __m512 gv[kTaps<R>];
    if constexpr (R > 0) {
      for (int k = -R; k <= R; ++k) {
        lc[k + R] = rc[k];
        lch[k + R] = rch[k];
      }
      for (int k = 1; k <= R; ++k) gv[k] = _mm512_set1_ps(g[k]);
    }
    unsigned n_obs = 0, n_fill = 0;
    std::ptrdiff_t x0 = 0;
    for (; x0 + 16 <= w; x0 += 16) {
      __m512 s0 = _mm512_loadu_ps((R > 0 ? lc[R] : rc[0]) + x0);
      __m512 v0 = _mm512_loadu_ps((R > 0 ? lch[R] : rch[0]) + x0);
      for (int k = 1; k <= r; ++k) {
        const __m512 gk = R > 0 ? gv[k] : _mm512_set1_ps(g[k]);
        const float* am = (R > 0 ? lc[R - k] : rc[-k]) + x0;
        const float* ap = (R > 0 ? lc[R + k] : rc[k]) + x0;
        const float* bm = (R > 0 ? lch[R - k] : rch[-k]) + x0;
        const float* bp = (R > 0 ? lch[R + k] : rch[k]) + x0;
        s0 = _mm512_add_ps(s0, _mm512_mul_ps(gk, _mm512_add_ps(_mm512_loadu_ps(am), _mm512_loadu_ps(ap))));
        v0 = _mm512_add_ps(v0, _mm512_mul_ps(gk, _mm512_add_ps(_mm512_loadu_ps(bm), _mm512_loadu_ps(bp))));
      }
      const __m512 weight = _mm512_loadu_ps(pc + x0);
      const __m512 h = _mm512_loadu_ps(h_row + x0);
      const __m512 support = _mm512_mul_ps(s0, vscale);
      const __mmask16 obs = _mm512_cmp_ps_mask(weight, vobs, _CMP_GT_OQ);
      const __mmask16 supported = _mm512_cmp_ps_mask(support, vmin, _CMP_GE_OQ);
      const __mmask16 fill = static_cast<__mmask16>(~obs & supported);
      const __m512 fh = _mm512_mask_div_ps(vnan, supported, v0, s0);
      _mm512_storeu_ps(ho + x0, _mm512_mask_blend_ps(obs, fh, h));
      _mm512_storeu_ps(co + x0, _mm512_mask_blend_ps(obs, _mm512_maskz_mov_ps(fill, support), weight));
      n_obs += static_cast<unsigned>(__builtin_popcount(static_cast<unsigned>(obs)));
      n_fill += static_cast<unsigned>(__builtin_popcount(static_cast<unsigned>(fill)));
    }
    observed += n_obs;
    filled += n_fill;
    return x0;
  }
#endif

#if defined(__SSE2__)
  // The output rule for 4 cells from their column sums S' (s) and (G' * ch) (v).
  static void finish4(__m128 s, __m128 v, __m128 weight, __m128 h, __m128 vmin, __m128 vobs, __m128 vscale, __m128 vnan,
                      float* ho, float* co, __m128i& n_obs, __m128i& n_fill) {
    const __m128 support = _mm_mul_ps(s, vscale);
    const __m128 obs = _mm_cmpgt_ps(weight, vobs);
    const __m128 supported = _mm_cmpge_ps(support, vmin);
    const __m128 fill = _mm_andnot_ps(obs, supported);
    // Unsupported: the quiet NaN itself (not the quotient, NaN where S' = 0), so that an unknown
    // cell has the same bits whichever path computed it.
    const __m128 fh = _mm_or_ps(_mm_and_ps(supported, _mm_div_ps(v, s)), _mm_andnot_ps(supported, vnan));
    _mm_storeu_ps(ho, _mm_or_ps(_mm_and_ps(obs, h), _mm_andnot_ps(obs, fh)));
    _mm_storeu_ps(co, _mm_or_ps(_mm_and_ps(obs, weight), _mm_and_ps(fill, support)));
    n_obs = _mm_add_epi32(n_obs, _mm_castps_si128(obs));
    n_fill = _mm_add_epi32(n_fill, _mm_castps_si128(fill));
  }
#endif

  // The certainty-weighted inputs of one row; returns the invalid cells.
  static long prepare(const Scalar* OFFROAD_RESTRICT h_row, const Scalar* OFFROAD_RESTRICT c_row,
                      Scalar* OFFROAD_RESTRICT pc, Scalar* OFFROAD_RESTRICT pch, std::ptrdiff_t w) {
    std::ptrdiff_t x0 = 0;
    long invalid = 0;
#if defined(__SSE2__)
    if constexpr (std::is_same_v<Scalar, float>) {
      // invalid = #(c > 0 or NaN) - #valid: two counters and one compare more than the weights.
      const __m128 zero = _mm_setzero_ps();
      __m128i n_valid = _mm_setzero_si128();
      __m128i n_candidates = _mm_setzero_si128();
      for (; x0 + 4 <= w; x0 += 4) {
        const __m128 h = _mm_loadu_ps(h_row + x0);
        const __m128 c = _mm_loadu_ps(c_row + x0);
        const __m128 valid = _mm_and_ps(_mm_cmpeq_ps(_mm_sub_ps(h, h), zero), _mm_cmpgt_ps(c, zero));
        _mm_storeu_ps(pc + x0, _mm_and_ps(valid, c));
        _mm_storeu_ps(pch + x0, _mm_and_ps(valid, _mm_mul_ps(c, h)));
        n_valid = _mm_add_epi32(n_valid, _mm_castps_si128(valid));
        n_candidates = _mm_add_epi32(n_candidates, _mm_castps_si128(_mm_cmpnle_ps(c, zero)));
      }
      alignas(16) std::uint32_t lanes[8];
      _mm_store_si128(reinterpret_cast<__m128i*>(lanes), n_valid);
      _mm_store_si128(reinterpret_cast<__m128i*>(lanes + 4), n_candidates);
      // The masks are -1 per counted lane.
      const std::uint32_t valid_count = 0u - (lanes[0] + lanes[1] + lanes[2] + lanes[3]);
      const std::uint32_t candidate_count = 0u - (lanes[4] + lanes[5] + lanes[6] + lanes[7]);
      invalid = static_cast<long>(candidate_count) - static_cast<long>(valid_count);
    }
#endif
    unsigned rest = 0;  // 32-bit counters vectorize without widening
    for (std::ptrdiff_t ix = x0; ix < w; ++ix) {
      const Scalar h = h_row[ix];
      const Scalar c = c_row[ix];
      const bool finite_h = (h - h) == Scalar(0);  // false for NaN and +-Inf
      const bool positive_c = c > Scalar(0);       // false for NaN
      // Non-short-circuit & keeps the loop free of branches, so it vectorizes.
      const bool valid = finite_h & positive_c;
      pc[ix] = detail::bit_select(valid, c, Scalar(0));
      pch[ix] = detail::bit_select(valid, c * h, Scalar(0));
      rest += static_cast<unsigned>(positive_c & !finite_h) + static_cast<unsigned>(c != c);
    }
    return invalid + static_cast<long>(rest);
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
