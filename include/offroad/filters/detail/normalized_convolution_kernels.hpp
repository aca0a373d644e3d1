#pragma once
/// \file
/// The three per-row steps of NormalizedConvolution's sweep, each as a scalar kernel (the readable
/// reference; the whole row for double, the tail of the row for float) and its vector builds for
/// float: SSE2 blocks of 8 cells and AVX-512 blocks of 16 (core/simd_dispatch.hpp). A vector build
/// covers a prefix of the row and returns where the next build goes on, so the blocks run widest
/// first and the scalar kernel finishes the row. Every build does the same operations in the same
/// order, so a cell has the same bits whichever build computed it.
///
/// R is the radius when known at compile time (the tap loops then unroll), 0 for taps.radius.

#include <cstddef>
#include <cstdint>
#include <limits>

#include "offroad/core/bit_select.hpp"
#include "offroad/core/simd_dispatch.hpp"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace offroad::detail {

/// The centre-normalized taps g'[k] = g[k] / g[0], k = 0 .. radius (g'[0] = 1).
template <typename Scalar>
struct NcTaps {
  const Scalar* g;
  int radius;
};

/// The 2 radius + 1 rows an output row's column sums read: c[k] and ch[k], k in [-radius, radius],
/// the weights c and c h convolved along x (zero rows outside the region).
template <typename Scalar>
struct NcColumnRows {
  const Scalar* const* c;
  const Scalar* const* ch;
};

/// The output rule's constants (see NormalizedConvolution).
template <typename Scalar>
struct NcOutputRule {
  Scalar min_support;
  Scalar observed_min;
  Scalar scale;  // g[0]^2: S = S' g[0]^2
};

/// Sizes of the per-call local arrays for a compile-time radius R (1 when R = 0: unused).
template <int R>
inline constexpr std::size_t kNcTaps = R > 0 ? static_cast<std::size_t>(R) + 1 : 1;
template <int R>
inline constexpr std::size_t kNcRows = R > 0 ? 2 * static_cast<std::size_t>(R) + 1 : 1;

// ---- Step 1: the certainty-weighted inputs of one row -------------------------------------------

/// pc = c and pch = c h where h is finite and c > 0, else 0, for cells x0 .. w - 1. Returns the
/// invalid cells among them (c > 0 with a non-finite h, or a NaN c).
template <typename Scalar>
OFFROAD_ALWAYS_INLINE long prepare_row_scalar(const Scalar* OFFROAD_RESTRICT h_row,
                                              const Scalar* OFFROAD_RESTRICT c_row, Scalar* OFFROAD_RESTRICT pc,
                                              Scalar* OFFROAD_RESTRICT pch, std::ptrdiff_t x0, std::ptrdiff_t w) {
  unsigned invalid = 0;  // 32-bit counters vectorize without widening
  for (std::ptrdiff_t ix = x0; ix < w; ++ix) {
    const Scalar h = h_row[ix];
    const Scalar c = c_row[ix];
    const bool finite_h = (h - h) == Scalar(0);  // false for NaN and +-Inf
    const bool positive_c = c > Scalar(0);       // false for NaN
    // Non-short-circuit & keeps the loop free of branches, so it vectorizes.
    const bool valid = finite_h & positive_c;
    pc[ix] = bit_select(valid, c, Scalar(0));
    pch[ix] = bit_select(valid, c * h, Scalar(0));
    invalid += static_cast<unsigned>(positive_c & !finite_h) + static_cast<unsigned>(c != c);
  }
  return static_cast<long>(invalid);
}

#if defined(__SSE2__)
/// prepare_row_scalar on the blocks of 4 cells from 0; returns where the blocks end and adds their
/// invalid cells to `invalid`, counted as #(c > 0 or NaN) - #valid (one compare more than the
/// weights need).
OFFROAD_ALWAYS_INLINE std::ptrdiff_t prepare_row_sse2(const float* OFFROAD_RESTRICT h_row,
                                                      const float* OFFROAD_RESTRICT c_row, float* OFFROAD_RESTRICT pc,
                                                      float* OFFROAD_RESTRICT pch, std::ptrdiff_t w, long& invalid) {
  std::ptrdiff_t x0 = 0;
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
  invalid += static_cast<long>(candidate_count) - static_cast<long>(valid_count);
  return x0;
}
#endif

// ---- Step 2: the convolution along x of a zero-padded row ---------------------------------------

/// out[x] = p[x] + sum_k g'[k] (p[x - k] + p[x + k]) for both layers, cells x0 .. w - 1, as
/// whole-row AXPYs (the order of the vector builds' sums per cell).
template <int R, typename Scalar>
OFFROAD_ALWAYS_INLINE void convolve_row_scalar(NcTaps<Scalar> taps, const Scalar* OFFROAD_RESTRICT pc,
                                               const Scalar* OFFROAD_RESTRICT pch, Scalar* OFFROAD_RESTRICT oc,
                                               Scalar* OFFROAD_RESTRICT och, std::ptrdiff_t x0, std::ptrdiff_t w) {
  const int r = R > 0 ? R : taps.radius;
  const Scalar* g = taps.g;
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

#if defined(__SSE2__)
/// convolve_row_scalar on blocks of 8 cells per layer from x0, the sums in registers across the
/// taps (with R known the broadcast taps stay in registers too). Returns where the blocks end.
template <int R>
OFFROAD_ALWAYS_INLINE std::ptrdiff_t convolve_row_sse2(NcTaps<float> taps, const float* OFFROAD_RESTRICT pc,
                                                       const float* OFFROAD_RESTRICT pch, float* OFFROAD_RESTRICT oc,
                                                       float* OFFROAD_RESTRICT och, std::ptrdiff_t x0,
                                                       std::ptrdiff_t w) {
  const int r = R > 0 ? R : taps.radius;
  const float* g = taps.g;
  __m128 gv[kNcTaps<R>];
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
      h1 = _mm_add_ps(h1, _mm_mul_ps(gk, _mm_add_ps(_mm_loadu_ps(pch + x0 + 4 - k), _mm_loadu_ps(pch + x0 + 4 + k))));
    }
    _mm_storeu_ps(oc + x0, c0);
    _mm_storeu_ps(oc + x0 + 4, c1);
    _mm_storeu_ps(och + x0, h0);
    _mm_storeu_ps(och + x0 + 4, h1);
  }
  return x0;
}
#endif

// ---- Step 3: the convolution along y and the output rule ---------------------------------------
//
// `pc` holds the output row's weights: observed <=> pc > observed_min (a cell without weight has
// pc = 0 and observed_min >= 0), and then pc is its certainty bit for bit. h_row may be ho
// (in-place filling): each cell's input is read before its output is written.

/// Column sums S' (sc) and G' * ch (sch) of cells x0 .. w - 1 as whole-row AXPYs.
template <int R, typename Scalar>
OFFROAD_ALWAYS_INLINE void column_sums_scalar(NcTaps<Scalar> taps, NcColumnRows<Scalar> rows, Scalar* sc_out,
                                              Scalar* sch_out, std::ptrdiff_t x0, std::ptrdiff_t w) {
  // Restrict on locals, not on the parameters: with restrict parameters GCC turns the copy loop
  // into two memmove calls, dearer than the loop on the few cells of a row's tail.
  Scalar* OFFROAD_RESTRICT sc = sc_out;
  Scalar* OFFROAD_RESTRICT sch = sch_out;
  const int r = R > 0 ? R : taps.radius;
  const Scalar* g = taps.g;
  const Scalar* const* rc = rows.c;
  const Scalar* const* rch = rows.ch;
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
}

/// The output rule of cells x0 .. w - 1 from their column sums; adds to the counts.
template <typename Scalar>
OFFROAD_ALWAYS_INLINE void output_rule_scalar(NcOutputRule<Scalar> rule, const Scalar* OFFROAD_RESTRICT pc,
                                              const Scalar* h_row, const Scalar* OFFROAD_RESTRICT sc,
                                              const Scalar* OFFROAD_RESTRICT sch, Scalar* ho, Scalar* co,
                                              std::ptrdiff_t x0, std::ptrdiff_t w, unsigned long& observed,
                                              unsigned long& filled) {
  const Scalar nan = std::numeric_limits<Scalar>::quiet_NaN();
  unsigned row_observed = 0;  // 32-bit counters vectorize without widening
  unsigned row_filled = 0;
  for (std::ptrdiff_t x = x0; x < w; ++x) {
    const Scalar weight = pc[x];
    const Scalar support = sc[x] * rule.scale;
    const bool is_observed = weight > rule.observed_min;
    const bool supported = support >= rule.min_support;
    const bool is_filled = !is_observed & supported;
    const Scalar h = h_row[x];
    ho[x] = bit_select(is_observed, h, bit_select(supported, sch[x] / sc[x], nan));
    co[x] = bit_select(is_observed, weight, bit_select(is_filled, support, Scalar(0)));
    row_observed += static_cast<unsigned>(is_observed);
    row_filled += static_cast<unsigned>(is_filled);
  }
  observed += row_observed;
  filled += row_filled;
}

#if defined(__SSE2__)
/// The output rule for 4 cells from their column sums S' (s) and G' * ch (v).
OFFROAD_ALWAYS_INLINE void finish4_sse2(__m128 s, __m128 v, __m128 weight, __m128 h, __m128 vmin, __m128 vobs,
                                        __m128 vscale, __m128 vnan, float* ho, float* co, __m128i& n_obs,
                                        __m128i& n_fill) {
  const __m128 support = _mm_mul_ps(s, vscale);
  const __m128 obs = _mm_cmpgt_ps(weight, vobs);
  const __m128 supported = _mm_cmpge_ps(support, vmin);
  const __m128 fill = _mm_andnot_ps(obs, supported);
  // Unsupported: the quiet NaN itself (not the quotient, NaN where S' = 0), so that an unknown
  // cell has the same bits whichever build computed it.
  const __m128 fh = _mm_or_ps(_mm_and_ps(supported, _mm_div_ps(v, s)), _mm_andnot_ps(supported, vnan));
  _mm_storeu_ps(ho, _mm_or_ps(_mm_and_ps(obs, h), _mm_andnot_ps(obs, fh)));
  _mm_storeu_ps(co, _mm_or_ps(_mm_and_ps(obs, weight), _mm_and_ps(fill, support)));
  n_obs = _mm_add_epi32(n_obs, _mm_castps_si128(obs));
  n_fill = _mm_add_epi32(n_fill, _mm_castps_si128(fill));
}

/// Column sums and output rule on blocks of 8 cells from x0; returns where the blocks end. With R
/// known, the row pointers and the broadcast taps are locals the compiler keeps in registers (read
/// through `rows` they would be reloaded for every block: the stores through float* might alias
/// them).
template <int R>
OFFROAD_ALWAYS_INLINE std::ptrdiff_t column_and_finish_sse2(NcTaps<float> taps, NcColumnRows<float> rows,
                                                            NcOutputRule<float> rule, const float* OFFROAD_RESTRICT pc,
                                                            const float* h_row, float* ho, float* co, std::ptrdiff_t x0,
                                                            std::ptrdiff_t w, unsigned long& observed,
                                                            unsigned long& filled) {
  const int r = R > 0 ? R : taps.radius;
  const float* g = taps.g;
  const float* const* rc = rows.c;
  const float* const* rch = rows.ch;
  const __m128 vmin = _mm_set1_ps(rule.min_support);
  const __m128 vobs = _mm_set1_ps(rule.observed_min);
  const __m128 vscale = _mm_set1_ps(rule.scale);
  const __m128 vnan = _mm_set1_ps(std::numeric_limits<float>::quiet_NaN());
  __m128i n_obs = _mm_setzero_si128();
  __m128i n_fill = _mm_setzero_si128();
  const float* lc[kNcRows<R>];
  const float* lch[kNcRows<R>];
  __m128 gv[kNcTaps<R>];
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
    finish4_sse2(s0, v0, _mm_loadu_ps(pc + x0), _mm_loadu_ps(h_row + x0), vmin, vobs, vscale, vnan, ho + x0, co + x0,
                 n_obs, n_fill);
    finish4_sse2(s1, v1, _mm_loadu_ps(pc + x0 + 4), _mm_loadu_ps(h_row + x0 + 4), vmin, vobs, vscale, vnan, ho + x0 + 4,
                 co + x0 + 4, n_obs, n_fill);
  }
  alignas(16) std::uint32_t lanes[8];
  _mm_store_si128(reinterpret_cast<__m128i*>(lanes), n_obs);
  _mm_store_si128(reinterpret_cast<__m128i*>(lanes + 4), n_fill);
  // The masks are -1 per counted lane: the counters went down.
  observed += static_cast<unsigned long>(0u - (lanes[0] + lanes[1] + lanes[2] + lanes[3]));
  filled += static_cast<unsigned long>(0u - (lanes[4] + lanes[5] + lanes[6] + lanes[7]));
  return x0;
}
#endif

}  // namespace offroad::detail

#if OFFROAD_AVX512_DISPATCH
OFFROAD_NO_FP_CONTRACT_BEGIN

namespace offroad::detail {

/// convolve_row_sse2 with blocks of 16 cells per layer, from 0; returns where the blocks end.
template <int R>
OFFROAD_TARGET_AVX512 std::ptrdiff_t convolve_row_avx512(NcTaps<float> taps, const float* OFFROAD_RESTRICT pc,
                                                         const float* OFFROAD_RESTRICT pch, float* OFFROAD_RESTRICT oc,
                                                         float* OFFROAD_RESTRICT och, std::ptrdiff_t w) {
  const int r = R > 0 ? R : taps.radius;
  const float* g = taps.g;
  __m512 gv[kNcTaps<R>];
  if constexpr (R > 0) {
    for (int k = 1; k <= R; ++k) gv[k] = _mm512_set1_ps(g[k]);
  }
  std::ptrdiff_t x0 = 0;
  for (; x0 + 16 <= w; x0 += 16) {
    __m512 c0 = _mm512_loadu_ps(pc + x0);
    __m512 h0 = _mm512_loadu_ps(pch + x0);
    for (int k = 1; k <= r; ++k) {
      const __m512 gk = R > 0 ? gv[k] : _mm512_set1_ps(g[k]);
      c0 = _mm512_add_ps(c0,
                         _mm512_mul_ps(gk, _mm512_add_ps(_mm512_loadu_ps(pc + x0 - k), _mm512_loadu_ps(pc + x0 + k))));
      h0 = _mm512_add_ps(
          h0, _mm512_mul_ps(gk, _mm512_add_ps(_mm512_loadu_ps(pch + x0 - k), _mm512_loadu_ps(pch + x0 + k))));
    }
    _mm512_storeu_ps(oc + x0, c0);
    _mm512_storeu_ps(och + x0, h0);
  }
  return x0;
}

/// column_and_finish_sse2 with blocks of 16 cells, from 0, finish4_sse2's rule as mask blends
/// (bitwise selects, so the same bits) and the counts as popcounts of the masks; returns where the
/// blocks end.
template <int R>
OFFROAD_TARGET_AVX512 std::ptrdiff_t column_and_finish_avx512(NcTaps<float> taps, NcColumnRows<float> rows,
                                                              NcOutputRule<float> rule,
                                                              const float* OFFROAD_RESTRICT pc, const float* h_row,
                                                              float* ho, float* co, std::ptrdiff_t w,
                                                              unsigned long& observed, unsigned long& filled) {
  const int r = R > 0 ? R : taps.radius;
  const float* g = taps.g;
  const float* const* rc = rows.c;
  const float* const* rch = rows.ch;
  const __m512 vmin = _mm512_set1_ps(rule.min_support);
  const __m512 vobs = _mm512_set1_ps(rule.observed_min);
  const __m512 vscale = _mm512_set1_ps(rule.scale);
  const __m512 vnan = _mm512_set1_ps(std::numeric_limits<float>::quiet_NaN());
  const float* lc[kNcRows<R>];
  const float* lch[kNcRows<R>];
  __m512 gv[kNcTaps<R>];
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

}  // namespace offroad::detail

OFFROAD_NO_FP_CONTRACT_END
#endif
