#pragma once
/// \file
/// The kernels of Gradient. gradient_generic() is the scalar reference (any Scalar, and float
/// without SSE2): branch-free rolling rows. For float, gradient_cell() is the documented rule for
/// one cell, and the vector builds take central differences of whole blocks where every height is
/// finite and fall back on that rule (per cell on SSE2, per masked 16-lane block on AVX-512)
/// elsewhere, with the same expressions, so every build gives the same bits.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include "offroad/core/bit_select.hpp"
#include "offroad/core/simd_dispatch.hpp"
#include "offroad/filters/cell_rect.hpp"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace offroad::detail {

// ---- The scalar reference --------------------------------------------------------------------

/// z = h where h is finite, else 0; k = 1 where h is finite, else 0.
template <typename Scalar>
void gradient_prepare_row(const Scalar* OFFROAD_RESTRICT h, Scalar* OFFROAD_RESTRICT z, Scalar* OFFROAD_RESTRICT k,
                          std::ptrdiff_t w) {
  for (std::ptrdiff_t ix = 0; ix < w; ++ix) {
    const bool known = (h[ix] - h[ix]) == Scalar(0);
    z[ix] = bit_select(known, h[ix], Scalar(0));
    k[ix] = bit_select(known, Scalar(1), Scalar(0));
  }
}

/// One axis, branch-free, from zeroed heights z and known flags k of the two neighbours: an unknown
/// neighbour stands for the centre, h+ - h- = z+ - z- + (k- - k+) c, divided by the number of known
/// neighbours (times res); with none, 0 / 0 gives the NaN. The division is cheaper than selecting
/// a factor and a NaN.
template <typename Scalar>
Scalar gradient_axis(Scalar zm, Scalar km, Scalar c, Scalar zp, Scalar kp, Scalar inv_res) {
  return ((zp - zm) + (km - kp) * c) * inv_res / (km + kp);
}

/// One row from the zeroed heights / known flags of it (zc, kc), the row below (zb, kb) and above
/// (za, ka); writes the squared slope into s_out (the sqrt is taken afterwards). Returns the known
/// cells.
template <typename Scalar>
long gradient_row(const Scalar* OFFROAD_RESTRICT h, const Scalar* OFFROAD_RESTRICT zc,
                  const Scalar* OFFROAD_RESTRICT kc, const Scalar* OFFROAD_RESTRICT zb,
                  const Scalar* OFFROAD_RESTRICT kb, const Scalar* OFFROAD_RESTRICT za,
                  const Scalar* OFFROAD_RESTRICT ka, Scalar inv_res, Scalar* OFFROAD_RESTRICT s_out,
                  Scalar* OFFROAD_RESTRICT x_out, Scalar* OFFROAD_RESTRICT y_out, std::ptrdiff_t w) {
  unsigned known = 0;  // a 32-bit counter: widening a 64-bit one costs a quarter of the loop
  for (std::ptrdiff_t ix = 0; ix < w; ++ix) {
    const Scalar c = h[ix];
    const Scalar unknown_centre = c - c;  // 0, or NaN for a NaN/Inf centre
    const Scalar gx = gradient_axis(zc[ix - 1], kc[ix - 1], c, zc[ix + 1], kc[ix + 1], inv_res) + unknown_centre;
    const Scalar gy = gradient_axis(zb[ix], kb[ix], c, za[ix], ka[ix], inv_res) + unknown_centre;
    const Scalar s2 = gx * gx + gy * gy;
    x_out[ix] = gx;
    y_out[ix] = gy;
    s_out[ix] = s2;
    known += static_cast<unsigned>(s2 == s2);
  }
  return static_cast<long>(known);
}

/// The gradient over region r of a grid of row stride `stride`. `rows` are four buffers of
/// 2 (r.width() + 2) values: three rolling rows (below, current, above) of zeroed heights
/// [0, w + 2) and known flags [w + 2, 2 (w + 2)), cell ix at offset ix + 1, and an all-unknown row
/// for the outside of the region; the flags of the padding and of the outside row stay 0. Returns
/// the known cells.
template <typename Scalar>
long gradient_generic(const Scalar* height, std::ptrdiff_t stride, const CellRect& r, Scalar inv_res,
                      std::vector<Scalar> (&rows)[4], Scalar* slope, Scalar* grad_x, Scalar* grad_y) {
  const std::ptrdiff_t w = r.width();
  Scalar* below = rows[0].data();
  Scalar* cur = rows[1].data();
  Scalar* above = rows[2].data();
  const Scalar* outside = rows[3].data();
  // The padding cells left and right of the region (their place depends on its width).
  const auto uw = static_cast<std::size_t>(w);
  for (int k = 0; k < 3; ++k) {
    for (const std::size_t i : {std::size_t{0}, uw + 1, uw + 2, 2 * uw + 3}) rows[k][i] = Scalar(0);
  }
  const auto in_row = [&](int iy) { return height + iy * stride + r.x0; };
  gradient_prepare_row(in_row(r.y0), cur + 1, cur + w + 3, w);
  long known = 0;
  for (int iy = r.y0; iy < r.y1; ++iy) {
    if (iy + 1 < r.y1) gradient_prepare_row(in_row(iy + 1), above + 1, above + w + 3, w);
    const Scalar* b = iy > r.y0 ? below : outside;
    const Scalar* a = iy + 1 < r.y1 ? above : outside;
    const std::ptrdiff_t o = iy * stride + r.x0;
    Scalar* s_out = slope + o;
    known += gradient_row(in_row(iy), cur + 1, cur + w + 3, b + 1, b + w + 3, a + 1, a + w + 3, inv_res, s_out,
                          grad_x + o, grad_y + o, w);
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

/// Row iy of the height layer (c), the rows below and above it (b, a; null outside the region)
/// and of the three outputs.
struct GradientRows {
  const float *c, *b, *a;
  float *so, *xo, *yo;
};

inline GradientRows gradient_rows(const float* h, float* s, float* gx, float* gy, std::ptrdiff_t stride,
                                  const CellRect& r, int iy) {
  const std::ptrdiff_t at = static_cast<std::ptrdiff_t>(iy) * stride;
  const float* c = h + at;
  return {c, iy > r.y0 ? c - stride : nullptr, iy + 1 < r.y1 ? c + stride : nullptr, s + at, gx + at, gy + at};
}

}  // namespace offroad::detail

OFFROAD_NO_FP_CONTRACT_BEGIN

namespace offroad::detail {

#if defined(__SSE2__)
/// One cell by the documented rule (b / a: the rows below / above, null outside the region).
/// Returns 1 when its slope is known.
inline long gradient_cell(const float* c, const float* b, const float* a, int ix, const CellRect& r, float inv,
                          float half, float* so, float* xo, float* yo) {
  const auto finite = [](float v) { return (v - v) == 0.0f; };
  const float h0 = c[ix];
  if (!finite(h0)) {
    so[ix] = xo[ix] = yo[ix] = std::numeric_limits<float>::quiet_NaN();
    return 0;
  }
  const auto axis = [&](bool km, float hm, bool kp, float hp) {
    if (km && kp) return (hp - hm) * half;
    if (kp) return (hp - h0) * inv;
    if (km) return (h0 - hm) * inv;
    return std::numeric_limits<float>::quiet_NaN();
  };
  const float l = ix > r.x0 ? c[ix - 1] : std::numeric_limits<float>::quiet_NaN();
  const float rr = ix + 1 < r.x1 ? c[ix + 1] : std::numeric_limits<float>::quiet_NaN();
  const float bb = b != nullptr ? b[ix] : std::numeric_limits<float>::quiet_NaN();
  const float aa = a != nullptr ? a[ix] : std::numeric_limits<float>::quiet_NaN();
  const float x = axis(finite(l), l, finite(rr), rr);
  const float y = axis(finite(bb), bb, finite(aa), aa);
  const float sl = std::sqrt(x * x + y * y);
  xo[ix] = x;
  yo[ix] = y;
  so[ix] = sl;
  return sl == sl ? 1 : 0;
}

/// One row with SSE2, eight cells at a time. Blocks whose cells and four neighbours are all finite
/// (almost every block of a filled map) take the central differences directly: about 12 vector
/// operations per 4 cells, against about 30 for the branch-free select form. Blocks whose centres
/// are all unknown (the unsupported part of a map) store NaN; the mixed blocks along the edge of
/// the data, the border rows and columns go through gradient_cell(), which gives the same bits as
/// the fast path where both apply (the same expressions). Returns the known cells.
OFFROAD_ALWAYS_INLINE long gradient_row_sse2(const GradientRows& p, const CellRect& r, float inv, float half) {
  const __m128 vhalf = _mm_set1_ps(half);
  const __m128 zero = _mm_setzero_ps();
  const __m128 nan = _mm_set1_ps(std::numeric_limits<float>::quiet_NaN());
  const float *c = p.c, *b = p.b, *a = p.a;
  float *so = p.so, *xo = p.xo, *yo = p.yo;
  long known = 0;
  int ix = r.x0;
  if (b != nullptr && a != nullptr) {
    known += gradient_cell(c, b, a, ix, r, inv, half, so, xo, yo);
    ++ix;
    unsigned fast = 0;  // 32-bit counter in the loop
    // Two blocks of 4 per iteration, one test for both: half the branches.
    for (; ix + 8 < r.x1; ix += 8) {
      const __m128 c0 = _mm_loadu_ps(c + ix);
      const __m128 c1 = _mm_loadu_ps(c + ix + 4);
      const __m128 x0 = _mm_mul_ps(_mm_sub_ps(_mm_loadu_ps(c + ix + 1), _mm_loadu_ps(c + ix - 1)), vhalf);
      const __m128 x1 = _mm_mul_ps(_mm_sub_ps(_mm_loadu_ps(c + ix + 5), _mm_loadu_ps(c + ix + 3)), vhalf);
      const __m128 y0 = _mm_mul_ps(_mm_sub_ps(_mm_loadu_ps(a + ix), _mm_loadu_ps(b + ix)), vhalf);
      const __m128 y1 = _mm_mul_ps(_mm_sub_ps(_mm_loadu_ps(a + ix + 4), _mm_loadu_ps(b + ix + 4)), vhalf);
      const __m128 s0 = _mm_add_ps(_mm_mul_ps(x0, x0), _mm_mul_ps(y0, y0));
      const __m128 s1 = _mm_add_ps(_mm_mul_ps(x1, x1), _mm_mul_ps(y1, y1));
      // s2 + centre is finite only when all five heights are (a non-finite neighbour makes x or
      // y NaN or infinite); an overflow merely takes the exact path below. t - t is 0 or NaN,
      // and 0 + 0 stays 0: one compare for both blocks.
      const __m128 t0 = _mm_add_ps(s0, c0);
      const __m128 t1 = _mm_add_ps(s1, c1);
      const __m128 z = _mm_add_ps(_mm_sub_ps(t0, t0), _mm_sub_ps(t1, t1));
      if (_mm_movemask_ps(_mm_cmpeq_ps(z, zero)) == 0xF) {
        _mm_storeu_ps(xo + ix, x0);
        _mm_storeu_ps(xo + ix + 4, x1);
        _mm_storeu_ps(yo + ix, y0);
        _mm_storeu_ps(yo + ix + 4, y1);
        _mm_storeu_ps(so + ix, _mm_sqrt_ps(s0));
        _mm_storeu_ps(so + ix + 4, _mm_sqrt_ps(s1));
        fast += 8;
      } else if (_mm_movemask_ps(_mm_cmpeq_ps(_mm_sub_ps(c0, c0), zero)) == 0 &&
                 _mm_movemask_ps(_mm_cmpeq_ps(_mm_sub_ps(c1, c1), zero)) == 0) {
        for (float* o : {xo, yo, so}) {
          _mm_storeu_ps(o + ix, nan);
          _mm_storeu_ps(o + ix + 4, nan);
        }
      } else {
        for (int q = 0; q < 8; ++q) known += gradient_cell(c, b, a, ix + q, r, inv, half, so, xo, yo);
      }
    }
    known += static_cast<long>(fast);
  }
  for (; ix < r.x1; ++ix) known += gradient_cell(c, b, a, ix, r, inv, half, so, xo, yo);
  return known;
}

/// The gradient of region r (float, SSE2) of a grid of row stride `stride`; returns the known cells.
inline long gradient_sse2(const float* h, float* s, float* gx, float* gy, std::ptrdiff_t stride, const CellRect& r,
                          double resolution_m) {
  const float inv = static_cast<float>(1.0 / resolution_m);
  const float half = inv * 0.5f;
  long known = 0;
  for (int iy = r.y0; iy < r.y1; ++iy)
    known += gradient_row_sse2(gradient_rows(h, s, gx, gy, stride, r, iy), r, inv, half);
  return known;
}
#endif

#if OFFROAD_AVX512_DISPATCH
// (Functions, not lambdas: a lambda does not inherit OFFROAD_TARGET_AVX512, and Clang then
// refuses the AVX-512 intrinsics in it.)

/// Lanes holding a finite value.
OFFROAD_TARGET_AVX512 inline __mmask16 gradient_known_lanes(__m512 v) {
  return _mm512_cmp_ps_mask(_mm512_sub_ps(v, v), _mm512_setzero_ps(), _CMP_EQ_OQ);
}

/// One axis by the documented rule, from the neighbours hm / hp (NaN: unknown) and the centre h0.
OFFROAD_TARGET_AVX512 inline __m512 gradient_masked_axis(__m512 hm, __m512 h0, __m512 hp, __m512 vinv, __m512 vhalf) {
  const __mmask16 km = gradient_known_lanes(hm), kp = gradient_known_lanes(hp);
  __m512 g = _mm512_set1_ps(std::numeric_limits<float>::quiet_NaN());
  g = _mm512_mask_mov_ps(g, km, _mm512_mul_ps(_mm512_sub_ps(h0, hm), vinv));
  g = _mm512_mask_mov_ps(g, kp, _mm512_mul_ps(_mm512_sub_ps(hp, h0), vinv));
  return _mm512_mask_mov_ps(g, static_cast<__mmask16>(km & kp), _mm512_mul_ps(_mm512_sub_ps(hp, hm), vhalf));
}

/// Cells ix0 + k for the lanes k set in `lanes` (all inside [r.x0, r.x1)) by the documented rule,
/// as gradient_cell() computes them: masked loads (an unused lane reads nothing, so neither the
/// rows' ends nor the array's can fault), each axis's three differences selected by which
/// neighbours are known, NaN where the centre is not. Returns the known cells.
OFFROAD_TARGET_AVX512 inline long gradient_masked_block(const float* c, const float* b, const float* a, int ix0,
                                                        __mmask16 lanes, const CellRect& r, __m512 vinv, __m512 vhalf,
                                                        float* so, float* xo, float* yo) {
  const __m512 nan = _mm512_set1_ps(std::numeric_limits<float>::quiet_NaN());
  const __m512i index =
      _mm512_add_epi32(_mm512_set1_epi32(ix0), _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15));
  // Left / right neighbours inside the region.
  const __mmask16 has_left = lanes & _mm512_cmpgt_epi32_mask(index, _mm512_set1_epi32(r.x0));
  const __mmask16 has_right = lanes & _mm512_cmplt_epi32_mask(index, _mm512_set1_epi32(r.x1 - 1));
  const __m512 h0 = _mm512_mask_loadu_ps(nan, lanes, c + ix0);
  const __m512 hl = _mm512_mask_loadu_ps(nan, has_left, c + ix0 - 1);
  const __m512 hr = _mm512_mask_loadu_ps(nan, has_right, c + ix0 + 1);
  const __m512 hb = b != nullptr ? _mm512_mask_loadu_ps(nan, lanes, b + ix0) : nan;
  const __m512 ha = a != nullptr ? _mm512_mask_loadu_ps(nan, lanes, a + ix0) : nan;
  const __mmask16 centre_known = gradient_known_lanes(h0);
  const __m512 x = _mm512_mask_mov_ps(nan, centre_known, gradient_masked_axis(hl, h0, hr, vinv, vhalf));
  const __m512 y = _mm512_mask_mov_ps(nan, centre_known, gradient_masked_axis(hb, h0, ha, vinv, vhalf));
  const __m512 sl = _mm512_maskz_sqrt_ps(0xFFFF, _mm512_add_ps(_mm512_mul_ps(x, x), _mm512_mul_ps(y, y)));
  _mm512_mask_storeu_ps(xo + ix0, lanes, x);
  _mm512_mask_storeu_ps(yo + ix0, lanes, y);
  _mm512_mask_storeu_ps(so + ix0, lanes, sl);
  return static_cast<long>(__builtin_popcount(lanes & _mm512_cmp_ps_mask(sl, sl, _CMP_EQ_OQ)));
}

/// gradient_sse2 with 16 cells per block. Each row's blocks start where the slope output is
/// 64-byte aligned, so that every block stores whole cache lines (a partial line must be read
/// before it is written). Same expressions as the SSE2 fast path, in the same order, so the same
/// bits. The cells before the first aligned block, after the last one, the blocks with unknown
/// cells and the first and last rows go through gradient_masked_block(): the documented rule on
/// 16 lanes.
OFFROAD_TARGET_AVX512 inline long gradient_avx512(const float* h, float* s, float* gx, float* gy, std::ptrdiff_t stride,
                                                  const CellRect& r, double resolution_m) {
  const float inv = static_cast<float>(1.0 / resolution_m);
  const float half = inv * 0.5f;
  const __m512 vhalf = _mm512_set1_ps(half);
  const __m512 vinv = _mm512_set1_ps(inv);
  const __m512 zero = _mm512_setzero_ps();
  const __m512 nan = _mm512_set1_ps(std::numeric_limits<float>::quiet_NaN());
  long known = 0;
  for (int iy = r.y0; iy < r.y1; ++iy) {
    const GradientRows p = gradient_rows(h, s, gx, gy, stride, r, iy);
    const float *c = p.c, *b = p.b, *a = p.a;
    float *so = p.so, *xo = p.xo, *yo = p.yo;
    int ix = r.x0;
    // First aligned block: at least one cell in (its left neighbour must be in the region).
    int start = ix + 1;
    while ((reinterpret_cast<std::uintptr_t>(so + start) & 63u) != 0) ++start;
    if (b != nullptr && a != nullptr && start + 16 < r.x1) {
      known += gradient_masked_block(c, b, a, ix, static_cast<__mmask16>((1u << (start - ix)) - 1u), r, vinv, vhalf, so,
                                     xo, yo);
      ix = start;
      unsigned fast = 0;
      // (The maskz_ forms of sqrt and alignr: GCC 12 warns on the unmasked ones.)
      // The row's heights come in one load per block, carried in registers: the left and right
      // neighbours are the block shifted by one lane (alignr) against the previous and next
      // blocks. Besides saving two loads, no load then reads behind the stores: all layers sit
      // at the same offset in their pages here, so a load of c[ix - 1] just after the stores at
      // ix - 16 .. ix - 1 would wait on them (4K aliasing).
      __m512 prev = _mm512_set1_ps(c[ix - 1]);  // only lane 15 is used
      __m512 cur = _mm512_loadu_ps(c + ix);
      for (; ix + 16 < r.x1; ix += 16) {
        // Only lane 0 of the next block is used here when it is not a whole block.
        const __m512 next = ix + 32 <= r.x1 ? _mm512_loadu_ps(c + ix + 16) : _mm512_set1_ps(c[ix + 16]);
        const __m512 left = _mm512_castsi512_ps(
            _mm512_maskz_alignr_epi32(0xFFFF, _mm512_castps_si512(cur), _mm512_castps_si512(prev), 15));
        const __m512 right = _mm512_castsi512_ps(
            _mm512_maskz_alignr_epi32(0xFFFF, _mm512_castps_si512(next), _mm512_castps_si512(cur), 1));
        const __m512 x0 = _mm512_mul_ps(_mm512_sub_ps(right, left), vhalf);
        const __m512 y0 = _mm512_mul_ps(_mm512_sub_ps(_mm512_loadu_ps(a + ix), _mm512_loadu_ps(b + ix)), vhalf);
        const __m512 s0 = _mm512_add_ps(_mm512_mul_ps(x0, x0), _mm512_mul_ps(y0, y0));
        const __m512 t0 = _mm512_add_ps(s0, cur);
        if (_mm512_cmp_ps_mask(_mm512_sub_ps(t0, t0), zero, _CMP_EQ_OQ) == 0xFFFF) {
          _mm512_storeu_ps(xo + ix, x0);
          _mm512_storeu_ps(yo + ix, y0);
          _mm512_storeu_ps(so + ix, _mm512_maskz_sqrt_ps(0xFFFF, s0));
          fast += 16;
        } else if (_mm512_cmp_ps_mask(_mm512_sub_ps(cur, cur), zero, _CMP_EQ_OQ) == 0) {
          _mm512_storeu_ps(xo + ix, nan);
          _mm512_storeu_ps(yo + ix, nan);
          _mm512_storeu_ps(so + ix, nan);
        } else {
          known += gradient_masked_block(c, b, a, ix, 0xFFFF, r, vinv, vhalf, so, xo, yo);
        }
        prev = cur;
        cur = next;
      }
      known += static_cast<long>(fast);
    }
    // The rest of the row (1 to 16 cells after the blocks), or the whole of a short, first or
    // last row.
    for (; ix < r.x1; ix += 16) {
      const int lanes = std::min(16, r.x1 - ix);
      known +=
          gradient_masked_block(c, b, a, ix, static_cast<__mmask16>((1u << lanes) - 1u), r, vinv, vhalf, so, xo, yo);
    }
  }
  return known;
}
#endif

}  // namespace offroad::detail

OFFROAD_NO_FP_CONTRACT_END
