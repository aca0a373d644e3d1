#pragma once
/// \file
/// The per-point loops of ScanRasterizer, one chunk of points at a time. The loops are plain scalar
/// C++ written so that the compiler vectorizes them (arithmetic and bit masks, no selects, no
/// branches): the same source is the baseline (SSE2) build, the AVX2 build and the AVX-512 build,
/// inlined into the entries rasterize_chunk_avx2() / rasterize_chunk_avx512(). The only hand-written
/// vector code is the left pack of the kept points, beside its scalar form left_pack_scalar().

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "offroad/core/simd_dispatch.hpp"
#include "offroad/grid/scan_layers.hpp"

OFFROAD_NO_FP_CONTRACT_BEGIN

namespace offroad::detail {

/// Points per chunk: the chunk buffers stay in L1.
inline constexpr int kScanChunk = 512;
/// Added before the integer cast of a local cell so that truncation is floor (bin_cells_general).
inline constexpr std::int32_t kScanFloorOffset = 1 << 17;

/// Per-scan constants of the binning passes.
struct ScanFrame {
  float r[9];
  float t[3];
  float radius_sq;
  float lim;
  double inv_res;
  double roi_gx0;  // ROI origin cell
  double roi_gy0;
  double roi_gx0_offset;  // ROI origin cell - kScanFloorOffset
  double roi_gy0_offset;
  std::int32_t roi_size;
  std::int32_t n;
  std::int32_t mask;  // N - 1
  std::int32_t sx0;
  std::int32_t sy0;
  std::int32_t discard;
  std::int32_t log2n;  // log2(N) when N is a power of two, else -1
  bool radius_inside_square;
};

/// One chunk's points: gathered input (x, y, z; unused for a packed cloud), world x / y / z, and the
/// cell of each point (pass 1 leaves its accept flag there). Members of one object, so the
/// compiler knows the loops' stores do not alias their loads.
struct ScanChunk {
  alignas(64) std::array<float, kScanChunk> x{};
  alignas(64) std::array<float, kScanChunk> y{};
  alignas(64) std::array<float, kScanChunk> z{};
  alignas(64) std::array<float, kScanChunk> wx{};
  alignas(64) std::array<float, kScanChunk> wy{};
  alignas(64) std::array<float, kScanChunk> zw{};
  alignas(64) std::array<std::int32_t, kScanChunk> cell{};
};

/// What one chunk did.
struct ScanChunkCounts {
  std::int32_t used;
  std::int32_t invalid;
};

inline std::uint32_t bits_of(float v) {
  std::uint32_t b;
  std::memcpy(&b, &v, sizeof b);
  return b;
}

inline float float_of(std::uint32_t b) {
  float v;
  std::memcpy(&v, &b, sizeof v);
  return v;
}

/// Pass 1, float: validate, transform, radius. Reads point k at src[k * kStride] (packed cloud),
/// or from chunk.x / y / z when kStride is 0. Rejected points get the sensor's (x, y) by a bit mask
/// (not a select, which GCC does not vectorize), so pass 2 sees bounded values only. Leaves 1
/// (accepted) or 0 in chunk.cell. Returns the number of invalid points.
template <int kStride>
OFFROAD_ALWAYS_INLINE std::int32_t transform_chunk(const ScanFrame& frame, const float* src, int count,
                                                   ScanChunk& chunk) {
  const ScanFrame f = frame;  // a local copy: stores cannot alias it, so the loop vectorizes
  const std::uint32_t tx_bits = bits_of(f.t[0]);
  const std::uint32_t ty_bits = bits_of(f.t[1]);
  std::int32_t invalid = 0;
  for (int k = 0; k < count; ++k) {
    const auto i = static_cast<std::size_t>(k);
    float px, py, pz;
    if constexpr (kStride > 0) {
      px = src[i * kStride];
      py = src[i * kStride + 1];
      pz = src[i * kStride + 2];
    } else {
      px = chunk.x[i];
      py = chunk.y[i];
      pz = chunk.z[i];
    }
    // |c| <= lim is false for NaN and Inf: one comparison validates a coordinate. An all-zero
    // point is a driver's "no return" (no real return has zero range) and is invalid too.
    const std::int32_t valid = static_cast<std::int32_t>(std::abs(px) <= f.lim) &
                               static_cast<std::int32_t>(std::abs(py) <= f.lim) &
                               static_cast<std::int32_t>(std::abs(pz) <= f.lim) &
                               (static_cast<std::int32_t>(px != 0.0f) | static_cast<std::int32_t>(py != 0.0f) |
                                static_cast<std::int32_t>(pz != 0.0f));
    const float wx = f.r[0] * px + f.r[1] * py + f.r[2] * pz + f.t[0];
    const float wy = f.r[3] * px + f.r[4] * py + f.r[5] * pz + f.t[1];
    const float wz = f.r[6] * px + f.r[7] * py + f.r[8] * pz + f.t[2];
    const float dx = wx - f.t[0];
    const float dy = wy - f.t[1];
    const std::int32_t ok = valid & static_cast<std::int32_t>(dx * dx + dy * dy < f.radius_sq);
    const std::uint32_t keep = 0u - static_cast<std::uint32_t>(ok);
    chunk.wx[i] = float_of((bits_of(wx) & keep) | (tx_bits & ~keep));
    chunk.wy[i] = float_of((bits_of(wy) & keep) | (ty_bits & ~keep));
    chunk.zw[i] = wz;
    chunk.cell[i] = ok;
    invalid += 1 - valid;
  }
  return invalid;
}

/// Pass 2 when every point that passed the radius test is inside the ROI square (the usual case:
/// radius < half the ROI): the local cell floor(x / res) - roi_origin is >= 0, so an integer cast
/// is floor, and only the wrap and the discard of rejected points remain. Rejected points go to one
/// of ScanLayers::kDiscardCells cells instead of a branch. Returns the points used.
template <bool kPowerOfTwo>
OFFROAD_ALWAYS_INLINE std::int32_t bin_cells_inside(const ScanFrame& frame, int count, ScanChunk& chunk) {
  const ScanFrame f = frame;
  std::int32_t used = 0;
  for (int k = 0; k < count; ++k) {
    const auto i = static_cast<std::size_t>(k);
    const auto lx = static_cast<std::int32_t>(static_cast<double>(chunk.wx[i]) * f.inv_res - f.roi_gx0);
    const auto ly = static_cast<std::int32_t>(static_cast<double>(chunk.wy[i]) * f.inv_res - f.roi_gy0);
    std::int32_t cx = f.sx0 + lx;
    std::int32_t cy = f.sy0 + ly;
    if constexpr (kPowerOfTwo) {
      cx &= f.mask;
      cy &= f.mask;
    } else {
      cx -= f.n & -static_cast<std::int32_t>(cx >= f.n);
      cy -= f.n & -static_cast<std::int32_t>(cy >= f.n);
    }
    const std::int32_t ok = chunk.cell[i];
    const std::int32_t discard = f.discard + (k & static_cast<std::int32_t>(ScanLayers::kDiscardCells - 1));
    const std::int32_t row = kPowerOfTwo ? (cy << f.log2n) : cy * f.n;
    chunk.cell[i] = discard + ((row + cx - discard) & -ok);
    used += ok;
  }
  return used;
}

/// Pass 2, general: also drops points outside the ROI square (a radius wider than the ROI).
/// Adding kScanFloorOffset makes every local cell positive, so truncation is floor (an integer-cast
/// floor that vectorizes; the offset costs < 1e-10 cell of rounding). |local| < 2 R + 4 <
/// kScanFloorOffset by the radius clamp of ScanRasterizer::setup().
template <bool kPowerOfTwo>
OFFROAD_ALWAYS_INLINE std::int32_t bin_cells_general(const ScanFrame& frame, int count, ScanChunk& chunk) {
  const ScanFrame f = frame;  // a local copy: stores to chunk.cell cannot alias it, so the loop vectorizes
  std::int32_t used = 0;
  for (int k = 0; k < count; ++k) {
    const auto i = static_cast<std::size_t>(k);
    const std::int32_t lx =
        static_cast<std::int32_t>(static_cast<double>(chunk.wx[i]) * f.inv_res - f.roi_gx0_offset) - kScanFloorOffset;
    const std::int32_t ly =
        static_cast<std::int32_t>(static_cast<double>(chunk.wy[i]) * f.inv_res - f.roi_gy0_offset) - kScanFloorOffset;
    const std::int32_t in_roi =
        static_cast<std::int32_t>(static_cast<std::uint32_t>(lx) < static_cast<std::uint32_t>(f.roi_size)) &
        static_cast<std::int32_t>(static_cast<std::uint32_t>(ly) < static_cast<std::uint32_t>(f.roi_size));
    // Masking first keeps every intermediate in [0, 2N) for rejected points too.
    std::int32_t cx = f.sx0 + (lx & -in_roi);
    std::int32_t cy = f.sy0 + (ly & -in_roi);
    cx -= f.n & -static_cast<std::int32_t>(cx >= f.n);
    cy -= f.n & -static_cast<std::int32_t>(cy >= f.n);
    const std::int32_t ok = chunk.cell[i] & in_roi;
    const std::int32_t discard = f.discard + (k & static_cast<std::int32_t>(ScanLayers::kDiscardCells - 1));
    const std::int32_t row = kPowerOfTwo ? (cy << f.log2n) : cy * f.n;
    chunk.cell[i] = discard + ((row + cx - discard) & -ok);
    used += ok;
  }
  return used;
}

/// Pass 2: the variant for the frame. A power-of-two N wraps with a mask and a shift, because SSE2
/// has no 32-bit vector multiply.
OFFROAD_ALWAYS_INLINE std::int32_t bin_cells(const ScanFrame& frame, int count, ScanChunk& chunk) {
  if (frame.radius_inside_square) {
    return frame.log2n >= 0 ? bin_cells_inside<true>(frame, count, chunk)
                            : bin_cells_inside<false>(frame, count, chunk);
  }
  return frame.log2n >= 0 ? bin_cells_general<true>(frame, count, chunk)
                          : bin_cells_general<false>(frame, count, chunk);
}

/// The left pack in scalar form: moves the (cell, z) pairs first .. count - 1 with cell < limit (the
/// points used; the discard cells are >= limit) to `out` onwards, in order. Returns the new end;
/// with first = out = 0 it is the whole pack, and it finishes the vector builds below.
inline int left_pack_scalar(std::int32_t* cells, float* z, int first, int count, int out, std::int32_t limit) {
  for (int k = first; k < count; ++k) {
    const std::int32_t c = cells[k];
    const float h = z[k];
    cells[out] = c;
    z[out] = h;
    out += static_cast<int>(c < limit);
  }
  return out;
}

#if OFFROAD_AVX2_DISPATCH
/// For each 8-bit mask m: the lanes whose bit is set, in order (then zeros), and how many.
struct LeftPackTable {
  std::int32_t lanes[256][8];
  std::uint8_t count[256];
};

constexpr LeftPackTable make_left_pack_table() {
  LeftPackTable t{};
  for (int m = 0; m < 256; ++m) {
    int c = 0;
    for (int b = 0; b < 8; ++b) {
      if ((m & (1 << b)) != 0) t.lanes[m][c++] = b;
    }
    t.count[m] = static_cast<std::uint8_t>(c);
  }
  return t;
}

inline constexpr LeftPackTable kLeftPack = make_left_pack_table();

/// left_pack_scalar(cells, z, 0, count, 0, limit), 8 pairs at a time by a table permute.
OFFROAD_TARGET_AVX2 inline int left_pack_avx2(std::int32_t* cells, float* z, int count, std::int32_t limit) {
  const __m256i lim = _mm256_set1_epi32(limit);
  int out = 0;
  int k = 0;
  // Stores land at out <= k: they overwrite only lanes already loaded.
  for (; k + 8 <= count; k += 8) {
    const __m256i c = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(cells + k));
    const __m256 h = _mm256_loadu_ps(z + k);
    const int m = _mm256_movemask_ps(_mm256_castsi256_ps(_mm256_cmpgt_epi32(lim, c)));
    const __m256i lanes = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(kLeftPack.lanes[m]));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(cells + out), _mm256_permutevar8x32_epi32(c, lanes));
    _mm256_storeu_ps(z + out, _mm256_permutevar8x32_ps(h, lanes));
    out += kLeftPack.count[m];
  }
  return left_pack_scalar(cells, z, k, count, out, limit);
}
#endif

#if OFFROAD_AVX2_DISPATCH && OFFROAD_AVX512_DISPATCH
/// The same with AVX-512, 16 pairs at a time: vpcompressd keeps the lanes of the mask in order.
OFFROAD_TARGET_AVX512 inline int left_pack_avx512(std::int32_t* cells, float* z, int count, std::int32_t limit) {
  const __m512i lim = _mm512_set1_epi32(limit);
  int out = 0;
  int k = 0;
  for (; k + 16 <= count; k += 16) {
    const __m512i c = _mm512_loadu_si512(cells + k);
    const __m512 h = _mm512_loadu_ps(z + k);
    const __mmask16 m = _mm512_cmplt_epi32_mask(c, lim);
    _mm512_storeu_si512(cells + out, _mm512_maskz_compress_epi32(m, c));
    _mm512_storeu_ps(z + out, _mm512_maskz_compress_ps(m, h));
    out += __builtin_popcount(static_cast<unsigned>(m));
  }
  return left_pack_scalar(cells, z, k, count, out, limit);
}
#endif

/// One chunk in the build kLevel: passes 1 and 2, the pack of the kept points (AVX2: only when
/// more than 40 % of them were rejected, below which it costs more than it saves; AVX-512: whenever
/// any was), and Algorithm 1's max / min update in `out`.
template <int kStride, SimdLevel kLevel>
OFFROAD_ALWAYS_INLINE ScanChunkCounts rasterize_chunk(const ScanFrame& frame, const float* src, int count,
                                                      ScanChunk& chunk, ScanLayers& out) {
  const std::int32_t invalid = transform_chunk<kStride>(frame, src, count, chunk);
  const std::int32_t used = bin_cells(frame, count, chunk);
  int accumulated = count;
#if OFFROAD_AVX2_DISPATCH
  if constexpr (kLevel == SimdLevel::kAvx2) {
    if (5 * (count - used) > 2 * count) {
      accumulated = left_pack_avx2(chunk.cell.data(), chunk.zw.data(), count, frame.discard);
    }
  }
#endif
#if OFFROAD_AVX2_DISPATCH && OFFROAD_AVX512_DISPATCH
  if constexpr (kLevel == SimdLevel::kAvx512) {
    if (used < count) accumulated = left_pack_avx512(chunk.cell.data(), chunk.zw.data(), count, frame.discard);
  }
#endif
  out.accumulate(chunk.cell.data(), chunk.zw.data(), static_cast<std::size_t>(accumulated));
  return {used, invalid};
}

#if OFFROAD_AVX2_DISPATCH
/// rasterize_chunk compiled for AVX2: 8 floats / 4 doubles per instruction.
template <int kStride>
OFFROAD_TARGET_AVX2 ScanChunkCounts rasterize_chunk_avx2(const ScanFrame& frame, const float* src, int count,
                                                         ScanChunk& chunk, ScanLayers& out) {
  return rasterize_chunk<kStride, SimdLevel::kAvx2>(frame, src, count, chunk, out);
}
#endif

#if OFFROAD_AVX2_DISPATCH && OFFROAD_AVX512_DISPATCH
/// rasterize_chunk compiled for AVX-512: 32 vector registers (the transform no longer spills its
/// rotation), 16 lanes, and the rejected points dropped with vpcompressd.
template <int kStride>
OFFROAD_TARGET_AVX512 ScanChunkCounts rasterize_chunk_avx512(const ScanFrame& frame, const float* src, int count,
                                                             ScanChunk& chunk, ScanLayers& out) {
  return rasterize_chunk<kStride, SimdLevel::kAvx512>(frame, src, count, chunk, out);
}
#endif

}  // namespace offroad::detail

OFFROAD_NO_FP_CONTRACT_END
