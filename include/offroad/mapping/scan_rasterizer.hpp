#pragma once
/// \file
/// `ScanRasterizer`: the paper's Algorithm 1. Points in the sensor frame plus a full 3D
/// sensor-to-world pose in; a fresh ScanLayers (max / min height, certainty, obstacle) out.
///
/// Differences from the paper's listing, on purpose: the cell is floor(x / res) (the listing's
/// int() truncation folds the cells either side of 0 together); the ROI radius is horizontal
/// distance from the sensor's (x, y); points outside the ROI square are dropped too, so a radius
/// larger than the map cannot wrap points onto the wrong cells; NaN / Inf / absurd points are
/// skipped and counted.
///
/// Speed: points are gathered in chunks of kChunk; two branch-free passes that GCC vectorizes on
/// plain SSE2 (float: validate, transform, radius; double: cell index with an integer-cast floor;
/// arithmetic and bit masks only, no selects) bin them, then a scalar pass updates max / min.
/// Rejected points go to a discard cell instead of a branch.

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <type_traits>

#include "offroad/core/error.hpp"
#include "offroad/core/math.hpp"
#include "offroad/core/point_access.hpp"
#include "offroad/core/simd_dispatch.hpp"
#include "offroad/grid/grid_index.hpp"
#include "offroad/grid/scan_layers.hpp"

// The AVX2 build of the hot loops: GCC and Clang on x86-64 when the baseline is below AVX2.
#if !defined(OFFROAD_SCAN_AVX2_DISPATCH)
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__)) && !defined(__AVX2__)
#define OFFROAD_SCAN_AVX2_DISPATCH 1
#else
#define OFFROAD_SCAN_AVX2_DISPATCH 0
#endif
#endif
#if OFFROAD_SCAN_AVX2_DISPATCH
#include <immintrin.h>
#endif
#if defined(__GNUC__) || defined(__clang__)
#define OFFROAD_SCAN_INLINE __attribute__((always_inline)) inline
#else
#define OFFROAD_SCAN_INLINE inline
#endif

namespace offroad {

/// Configuration of a ScanRasterizer.
struct ScanRasterizerParams {
  /// Points farther than this horizontally from the sensor are not used (paper: ROI_radius).
  double roi_radius_m = 25.0;
  /// A cell is an obstacle when max - min height > this (paper: 0.5 m).
  float obstacle_threshold_m = 0.5f;
  /// Sensor-frame coordinates beyond ±this are absurd (a lidar reports < 300 m) and skipped.
  float max_abs_coordinate_m = 1000.0f;
  /// On x86-64 builds without -mavx2, run the per-point loops in a second, AVX2 build of the same
  /// code when the CPU has AVX2 (checked once, at construction). The arithmetic is the same
  /// operations in the same order (no FMA), so the results are bit-identical; false always runs
  /// the baseline (SSE2) build.
  bool use_avx2_if_available = true;
  /// The same with a third build for AVX-512 (F, VL, BW, DQ): 32 vector registers (the transform
  /// no longer spills), 16 lanes, and the rejected points dropped with vpcompressd. Still no FMA
  /// (contraction is switched off for that build), so the bits are those of the baseline. Only
  /// used when use_avx2_if_available is true too.
  bool use_avx512_if_available = true;
  /// A sensor pose higher or lower than ±this (world z) is absurd and rejected like a NaN pose:
  /// heights near the float range would overflow the hole filling's sums downstream.
  float max_abs_pose_height_m = 1.0e5f;

  void validate() const {
    require(std::isfinite(roi_radius_m) && roi_radius_m > 0.0, "roi_radius_m", "must be finite and > 0");
    require(std::isfinite(obstacle_threshold_m) && obstacle_threshold_m >= 0.0f, "obstacle_threshold_m",
            "must be finite and >= 0");
    require(std::isfinite(max_abs_coordinate_m) && max_abs_coordinate_m > 0.0f, "max_abs_coordinate_m",
            "must be finite and > 0");
    require(std::isfinite(max_abs_pose_height_m) && max_abs_pose_height_m > 0.0f, "max_abs_pose_height_m",
            "must be finite and > 0");
  }
};

/// What one rasterization did. points_in = points_used + points_rejected.
struct ScanStats {
  std::size_t points_in = 0;
  std::size_t points_used = 0;
  std::size_t points_rejected = 0;     ///< invalid + outside the ROI
  std::size_t points_invalid = 0;      ///< NaN, Inf, all-zero ("no return") or |coordinate| > max_abs_coordinate_m
  std::size_t points_outside_roi = 0;  ///< beyond roi_radius_m or outside the map's ROI square
  std::size_t cells_observed = 0;
  std::size_t obstacle_cells = 0;
  bool pose_valid = true;  ///< false: the pose was not finite (or |z| > max_abs_pose_height_m); nothing was rasterized
};

namespace detail {

/// Compile-time distance in floats between consecutive points of an Eigen float object whose
/// points are contiguous groups (x, y, z[, w]) at a compile-time stride (a KITTI N x 4 row-major
/// Map, an N x 3 matrix, a Matrix3Xf / Matrix4Xf ...); 0 for every other layout.
template <typename Points>
constexpr int packed_point_stride() {
  if constexpr (kIsEigenDense<Points>) {
    if constexpr (std::is_same_v<typename Points::Scalar, float> &&
                  (static_cast<unsigned>(Points::Flags) & Eigen::DirectAccessBit) != 0 &&
                  static_cast<int>(Points::InnerStrideAtCompileTime) == 1 &&
                  static_cast<bool>(Points::IsRowMajor) == kEigenPointsAreRows<Points>) {
      constexpr int stride = Points::OuterStrideAtCompileTime;
      constexpr int coordinates = kEigenPointsAreRows<Points> ? Points::ColsAtCompileTime : Points::RowsAtCompileTime;
      if constexpr (coordinates >= 3 && stride >= coordinates && stride <= 8) return stride;
    }
  }
  return 0;
}

#if OFFROAD_SCAN_AVX2_DISPATCH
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

/// The scalar end of the left packs below: pairs k .. count - 1, kept ones appended at `out`.
inline int left_pack_tail(std::int32_t* cells, float* z, int k, int count, int out, std::int32_t limit) {
  for (; k < count; ++k) {
    const std::int32_t c = cells[k];
    const float h = z[k];
    cells[out] = c;
    z[out] = h;
    out += static_cast<int>(c < limit);
  }
  return out;
}

/// Keeps, in order and in place, the (cell, z) pairs with cell < limit (the points used; the
/// discard cells are >= limit). Returns how many were kept.
__attribute__((target("avx2"))) inline int left_pack_avx2(std::int32_t* cells, float* z, int count,
                                                          std::int32_t limit) {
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
  return left_pack_tail(cells, z, k, count, out, limit);
}

/// left_pack_avx2 with AVX-512: vpcompressd keeps the lanes of the mask in order.
__attribute__((target("avx512f,avx512vl,avx512bw,avx512dq"))) inline int left_pack_avx512(std::int32_t* cells, float* z,
                                                                                          int count,
                                                                                          std::int32_t limit) {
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
  return left_pack_tail(cells, z, k, count, out, limit);
}
#endif

}  // namespace detail

/// Algorithm 1 over any point range (see core/point_access.hpp for the accepted layouts).
class ScanRasterizer {
 public:
  static constexpr int kChunk = 512;
  /// Added before the integer cast so that truncation is floor (see bin_cells_general).
  static constexpr std::int32_t kFloorOffset = 1 << 17;

  explicit ScanRasterizer(const ScanRasterizerParams& params = {}) : params_((params.validate(), params)) {
#if OFFROAD_SCAN_AVX2_DISPATCH
    avx2_ = params_.use_avx2_if_available && __builtin_cpu_supports("avx2");
#if OFFROAD_AVX512_DISPATCH
    avx512_ = avx2_ && params_.use_avx512_if_available && detail::cpu_has_avx512();
#endif
#endif
  }

  const ScanRasterizerParams& params() const { return params_; }
  /// True when the per-point loops run in the AVX2 build (see use_avx2_if_available).
  bool uses_avx2() const { return avx2_; }
  /// True when they run in the AVX-512 build (see use_avx512_if_available).
  bool uses_avx512() const { return avx512_; }

  /// Resets `out` to a fresh scan centred on the sensor's (x, y), rasterizes `points` (sensor
  /// frame) with `sensor_to_world`, and finalizes certainty and obstacle. No allocation.
  template <typename Points>
  ScanStats rasterize(const Points& points, const Eigen::Isometry3f& sensor_to_world, ScanLayers& out) {
    ScanStats stats;
    const Eigen::Matrix3f rot = sensor_to_world.linear();
    const Eigen::Vector3f trans = sensor_to_world.translation();
    if (!rot.allFinite() || !trans.allFinite() || !(std::abs(trans.z()) <= params_.max_abs_pose_height_m) ||
        !out.reset_centred_on(static_cast<double>(trans.x()), static_cast<double>(trans.y()))) {
      stats.pose_valid = false;
      stats.points_in = point_count(points);
      stats.points_rejected = stats.points_in;
      stats.points_invalid = stats.points_in;
      return stats;
    }
    setup(rot, trans, out);
    constexpr int kStride = detail::packed_point_stride<Points>();
    if constexpr (kStride > 0) {
      // Packed floats: pass 1 reads the cloud in place (no gather into the chunk buffers).
      const float* base = points.data();
      const auto count = static_cast<std::size_t>(point_count(points));
      for (std::size_t first = 0; first < count; first += kChunk) {
        const int n = static_cast<int>(std::min<std::size_t>(kChunk, count - first));
        process_chunk<kStride>(base + first * kStride, n, out, stats);
      }
    } else {
      int k = 0;
      for_each_point(points, [&](float x, float y, float z) {
        x_[static_cast<std::size_t>(k)] = x;
        y_[static_cast<std::size_t>(k)] = y;
        z_[static_cast<std::size_t>(k)] = z;
        if (++k == kChunk) {
          process_chunk<0>(nullptr, kChunk, out, stats);
          k = 0;
        }
      });
      if (k > 0) process_chunk<0>(nullptr, k, out, stats);
    }
    stats.points_rejected = stats.points_in - stats.points_used;
    stats.points_outside_roi = stats.points_rejected - stats.points_invalid;
    stats.obstacle_cells = out.finalize(params_.obstacle_threshold_m);
    stats.cells_observed = out.observed_cells().size();
    return stats;
  }

 private:
  /// Per-scan constants of the binning pass.
  struct Frame {
    float r[9];
    float t[3];
    float radius_sq;
    float lim;
    double inv_res;
    double roi_gx0;  // ROI origin cell
    double roi_gy0;
    double roi_gx0_offset;  // ROI origin cell - kFloorOffset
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

  void setup(const Eigen::Matrix3f& rot, const Eigen::Vector3f& trans, const ScanLayers& out) {
    for (int row = 0; row < 3; ++row) {
      for (int col = 0; col < 3; ++col) frame_.r[row * 3 + col] = rot(row, col);
      frame_.t[row] = trans(row);
    }
    // Points beyond (R + 2) cells from the sensor are outside the ROI square anyway; clamping the
    // radius there bounds the local cell values of the general binning for any radius and
    // resolution.
    const double square_reach_m = (out.roi().size + 2.0) * out.resolution_m();
    const double radius_m = std::min(params_.roi_radius_m, square_reach_m);
    frame_.radius_sq = static_cast<float>(radius_m * radius_m);
    frame_.lim = params_.max_abs_coordinate_m;
    frame_.inv_res = out.index().inv_resolution();
    frame_.roi_gx0 = static_cast<double>(out.roi().origin_gx);
    frame_.roi_gy0 = static_cast<double>(out.roi().origin_gy);
    frame_.roi_gx0_offset = static_cast<double>(out.roi().origin_gx - kFloorOffset);
    frame_.roi_gy0_offset = static_cast<double>(out.roi().origin_gy - kFloorOffset);
    frame_.roi_size = out.roi().size;
    frame_.n = out.size();
    frame_.mask = out.size() - 1;
    frame_.sx0 = out.index().wrap(out.roi().origin_gx);
    frame_.sy0 = out.index().wrap(out.roi().origin_gy);
    frame_.discard = out.discard_index();
    frame_.log2n = -1;
    if (out.index().power_of_two()) {
      frame_.log2n = 0;
      while ((1 << frame_.log2n) < out.size()) ++frame_.log2n;
    }
    // The sensor sits in local cell R/2 (± 1 for rounding); every point that passes the radius
    // test is then within radius / res + 2 cells of it. With a 4-cell margin on both sides, such
    // a point is always inside the ROI square, and the per-point square test is skipped.
    const int half = out.roi().size / 2;
    frame_.radius_inside_square = radius_m * frame_.inv_res + 4.0 < static_cast<double>(half) &&
                                  radius_m * frame_.inv_res + 4.0 < static_cast<double>(out.roi().size - half);
  }

  static std::uint32_t bits_of(float v) {
    std::uint32_t b;
    std::memcpy(&b, &v, sizeof b);
    return b;
  }
  static float float_of(std::uint32_t b) {
    float v;
    std::memcpy(&v, &b, sizeof v);
    return v;
  }

  /// Pass 1, float: validate, transform, radius. Reads point k at src[k * kStride] (packed
  /// cloud), or from the chunk buffers x_, y_, z_ when kStride is 0. Rejected points get the
  /// sensor's (x, y) by a bit mask (not a select, which GCC does not vectorize), so pass 2 sees
  /// bounded values only. Returns the number of invalid points.
  template <int kStride>
  OFFROAD_SCAN_INLINE std::int32_t transform_chunk(const float* src, int count) {
#if defined(__clang__)
#pragma clang fp contract(off)  // the AVX-512 build has FMA: keep the baseline's rounding
#endif
    const Frame f = frame_;  // a local copy: stores cannot alias it, so the loop vectorizes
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
        px = x_[i];
        py = y_[i];
        pz = z_[i];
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
      wx_[i] = float_of((bits_of(wx) & keep) | (tx_bits & ~keep));
      wy_[i] = float_of((bits_of(wy) & keep) | (ty_bits & ~keep));
      zw_[i] = wz;
      cell_[i] = ok;
      invalid += 1 - valid;
    }
    return invalid;
  }

  /// Pass 2 when every point that passed the radius test is inside the ROI square (the usual
  /// case: radius < half the ROI): the local cell floor(x / res) - roi_origin is >= 0, so an
  /// integer cast is floor, and only the wrap and the discard of rejected points remain. (Fusing
  /// it with pass 1 measured slower: the merged loop runs out of vector registers.)
  template <bool kPowerOfTwo>
  OFFROAD_SCAN_INLINE std::int32_t bin_cells_inside(int count) {
#if defined(__clang__)
#pragma clang fp contract(off)
#endif
    const Frame f = frame_;
    std::int32_t used = 0;
    for (int k = 0; k < count; ++k) {
      const auto i = static_cast<std::size_t>(k);
      const auto lx = static_cast<std::int32_t>(static_cast<double>(wx_[i]) * f.inv_res - f.roi_gx0);
      const auto ly = static_cast<std::int32_t>(static_cast<double>(wy_[i]) * f.inv_res - f.roi_gy0);
      std::int32_t cx = f.sx0 + lx;
      std::int32_t cy = f.sy0 + ly;
      if constexpr (kPowerOfTwo) {
        cx &= f.mask;
        cy &= f.mask;
      } else {
        cx -= f.n & -static_cast<std::int32_t>(cx >= f.n);
        cy -= f.n & -static_cast<std::int32_t>(cy >= f.n);
      }
      const std::int32_t ok = cell_[i];
      const std::int32_t discard = f.discard + (k & static_cast<std::int32_t>(ScanLayers::kDiscardCells - 1));
      const std::int32_t row = kPowerOfTwo ? (cy << f.log2n) : cy * f.n;
      cell_[i] = discard + ((row + cx - discard) & -ok);
      used += ok;
    }
    return used;
  }

  /// Pass 2, general: also drops points outside the ROI square (a radius wider than the ROI).
  /// Adding kFloorOffset makes every local cell positive, so truncation is floor (an
  /// integer-cast floor that vectorizes; the offset costs < 1e-10 cell of rounding).
  /// |local| < 2 R + 4 < kFloorOffset by the radius clamp.
  template <bool kPowerOfTwo>
  OFFROAD_SCAN_INLINE std::int32_t bin_cells_general(int count) {
#if defined(__clang__)
#pragma clang fp contract(off)
#endif
    const Frame f = frame_;  // a local copy: stores to cell_ cannot alias it, so the loop vectorizes
    std::int32_t used = 0;
    for (int k = 0; k < count; ++k) {
      const auto i = static_cast<std::size_t>(k);
      const std::int32_t lx =
          static_cast<std::int32_t>(static_cast<double>(wx_[i]) * f.inv_res - f.roi_gx0_offset) - kFloorOffset;
      const std::int32_t ly =
          static_cast<std::int32_t>(static_cast<double>(wy_[i]) * f.inv_res - f.roi_gy0_offset) - kFloorOffset;
      const std::int32_t in_roi =
          static_cast<std::int32_t>(static_cast<std::uint32_t>(lx) < static_cast<std::uint32_t>(f.roi_size)) &
          static_cast<std::int32_t>(static_cast<std::uint32_t>(ly) < static_cast<std::uint32_t>(f.roi_size));
      // Masking first keeps every intermediate in [0, 2N) for rejected points too.
      std::int32_t cx = f.sx0 + (lx & -in_roi);
      std::int32_t cy = f.sy0 + (ly & -in_roi);
      cx -= f.n & -static_cast<std::int32_t>(cx >= f.n);
      cy -= f.n & -static_cast<std::int32_t>(cy >= f.n);
      const std::int32_t ok = cell_[i] & in_roi;
      const std::int32_t discard = f.discard + (k & static_cast<std::int32_t>(ScanLayers::kDiscardCells - 1));
      const std::int32_t row = kPowerOfTwo ? (cy << f.log2n) : cy * f.n;
      cell_[i] = discard + ((row + cx - discard) & -ok);
      used += ok;
    }
    return used;
  }

  template <int kStride>
  void process_chunk(const float* src, int count, ScanLayers& out, ScanStats& stats) {
#if OFFROAD_SCAN_AVX2_DISPATCH
    if (avx512_) {
      process_chunk_avx512<kStride>(src, count, out, stats);
      return;
    }
    if (avx2_) {
      process_chunk_avx2<kStride>(src, count, out, stats);
      return;
    }
#endif
    process_chunk_impl<kStride, 0>(src, count, out, stats);
  }
#if OFFROAD_SCAN_AVX2_DISPATCH
  /// The same loops compiled for AVX2 (8 floats / 4 doubles per instruction; no FMA, so the
  /// rounding is that of the baseline build).
  template <int kStride>
  __attribute__((target("avx2"))) void process_chunk_avx2(const float* src, int count, ScanLayers& out,
                                                          ScanStats& stats) {
    process_chunk_impl<kStride, 1>(src, count, out, stats);
  }
  /// And for AVX-512, which has FMA: both compilers would contract a * b + c into one (GCC's
  /// default -ffp-contract=fast, Clang's "on"), changing the rounding. GCC's contraction is
  /// switched off for the function; Clang's by the pragmas in transform_chunk and bin_cells_*.
  template <int kStride>
#if defined(__clang__)
  __attribute__((target("avx512f,avx512vl,avx512bw,avx512dq")))
#else
  __attribute__((target("avx512f,avx512vl,avx512bw,avx512dq"), optimize("fp-contract=off")))
#endif
  void
  process_chunk_avx512(const float* src, int count, ScanLayers& out, ScanStats& stats) {
    process_chunk_impl<kStride, 2>(src, count, out, stats);
  }
#endif

  /// kIsa: 0 the baseline build, 1 AVX2, 2 AVX-512.
  template <int kStride, int kIsa>
  OFFROAD_SCAN_INLINE void process_chunk_impl(const float* src, int count, ScanLayers& out, ScanStats& stats) {
    // A power-of-two N uses a mask and a shift, because SSE2 has no 32-bit vector multiply
    // (measured: the emulated multiply was ~15% of the front end).
    const std::int32_t invalid = transform_chunk<kStride>(src, count);
    std::int32_t used;
    if (frame_.radius_inside_square) {
      used = frame_.log2n >= 0 ? bin_cells_inside<true>(count) : bin_cells_inside<false>(count);
    } else {
      used = frame_.log2n >= 0 ? bin_cells_general<true>(count) : bin_cells_general<false>(count);
    }
    int accumulated = count;
#if OFFROAD_SCAN_AVX2_DISPATCH
    // AVX2 only: when many points of the chunk were rejected, drop them before the scalar max /
    // min update (8 at a time, a table permute) instead of sending them to the discard cells.
    // With few rejects the pack costs more than it saves (measured on the real scan: +7%).
    if constexpr (kIsa == 1) {
      if (5 * (count - used) > 2 * count) {
        accumulated = detail::left_pack_avx2(cell_.data(), zw_.data(), count, frame_.discard);
      }
    } else if constexpr (kIsa == 2) {
      if (used < count) {
        accumulated = detail::left_pack_avx512(cell_.data(), zw_.data(), count, frame_.discard);
      }
    }
#endif
    out.accumulate(cell_.data(), zw_.data(), static_cast<std::size_t>(accumulated));
    stats.points_in += static_cast<std::size_t>(count);
    stats.points_used += static_cast<std::size_t>(used);
    stats.points_invalid += static_cast<std::size_t>(invalid);
  }

  ScanRasterizerParams params_;
  bool avx2_ = false;
  bool avx512_ = false;
  Frame frame_{};
  alignas(64) std::array<float, kChunk> x_{};
  alignas(64) std::array<float, kChunk> y_{};
  alignas(64) std::array<float, kChunk> z_{};
  alignas(64) std::array<float, kChunk> wx_{};
  alignas(64) std::array<float, kChunk> wy_{};
  alignas(64) std::array<float, kChunk> zw_{};
  alignas(64) std::array<std::int32_t, kChunk> cell_{};
};

}  // namespace offroad

#undef OFFROAD_SCAN_INLINE
