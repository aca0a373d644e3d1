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
/// Points are binned in chunks of kChunk by the loops of mapping/detail/scan_rasterizer_kernels.hpp
/// (two branch-free passes the compiler vectorizes, then a scalar max / min update), in the widest
/// build the CPU runs (core/simd_dispatch.hpp). Packed float Eigen clouds (KITTI-style maps) are
/// read in place; every other layout is gathered into the chunk buffers first (PointCloud2Views
/// with native FLOAT32 x, y, z by a transposing copy, detail::gather_xyz_float32).

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <type_traits>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "offroad/core/error.hpp"
#include "offroad/core/math.hpp"
#include "offroad/core/point_access.hpp"
#include "offroad/core/point_cloud2_view.hpp"
#include "offroad/core/simd_dispatch.hpp"
#include "offroad/grid/grid_index.hpp"
#include "offroad/grid/scan_layers.hpp"
#include "offroad/mapping/detail/scan_rasterizer_kernels.hpp"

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

/// Copies x, y, z of `count` points `step` bytes apart to x[0, count), y, z: point i's floats are
/// at src + i step, + 4, + 8 (host byte order, any alignment). The first `wide` points may be
/// read 16 bytes at a time (the caller guarantees those bytes exist); the rest 12 bytes. Only bits
/// are moved (loads, shuffles, stores): NaN payloads and signed zeros arrive unchanged.
inline void gather_xyz_float32(const std::uint8_t* src, std::size_t step, std::size_t count, std::size_t wide, float* x,
                               float* y, float* z) {
  std::size_t i = 0;
#if defined(__SSE2__)
  // Four points (x y z w) transposed to x0..x3, y0..y3, z0..z3: 4 loads, 6 shuffles, 3 stores.
  for (; i + 4 <= wide; i += 4) {
    const std::uint8_t* p = src + i * step;
    const __m128 a = _mm_loadu_ps(reinterpret_cast<const float*>(p));
    const __m128 b = _mm_loadu_ps(reinterpret_cast<const float*>(p + step));
    const __m128 c = _mm_loadu_ps(reinterpret_cast<const float*>(p + 2 * step));
    const __m128 d = _mm_loadu_ps(reinterpret_cast<const float*>(p + 3 * step));
    const __m128 ab_xy = _mm_unpacklo_ps(a, b);
    const __m128 ab_zw = _mm_unpackhi_ps(a, b);
    const __m128 cd_xy = _mm_unpacklo_ps(c, d);
    const __m128 cd_zw = _mm_unpackhi_ps(c, d);
    _mm_storeu_ps(x + i, _mm_movelh_ps(ab_xy, cd_xy));
    _mm_storeu_ps(y + i, _mm_movehl_ps(cd_xy, ab_xy));
    _mm_storeu_ps(z + i, _mm_movelh_ps(ab_zw, cd_zw));
  }
#else
  static_cast<void>(wide);
#endif
  for (; i < count; ++i) {
    const std::uint8_t* p = src + i * step;
    std::memcpy(x + i, p, sizeof(float));
    std::memcpy(y + i, p + 4, sizeof(float));
    std::memcpy(z + i, p + 8, sizeof(float));
  }
}

}  // namespace detail

/// Algorithm 1 over any point range (see core/point_access.hpp for the accepted layouts).
class ScanRasterizer {
 public:
  static constexpr int kChunk = detail::kScanChunk;
  /// Added before the integer cast so that truncation is floor (see detail::bin_cells_general).
  static constexpr std::int32_t kFloorOffset = detail::kScanFloorOffset;

  explicit ScanRasterizer(const ScanRasterizerParams& params = {})
      : params_((params.validate(), params)), level_(widest_level(params_)) {}

  const ScanRasterizerParams& params() const { return params_; }
  /// True when the per-point loops run in the AVX2 build or in the AVX-512 one (see
  /// use_avx2_if_available).
  bool uses_avx2() const { return level_ != detail::SimdLevel::kBaseline; }
  /// True when they run in the AVX-512 build (see use_avx512_if_available).
  bool uses_avx512() const { return level_ == detail::SimdLevel::kAvx512; }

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
    } else if constexpr (std::is_same_v<Points, PointCloud2View>) {
      rasterize_view(points, out, stats);
    } else {
      gather_and_process(points, out, stats);
    }
    stats.points_rejected = stats.points_in - stats.points_used;
    stats.points_outside_roi = stats.points_rejected - stats.points_invalid;
    stats.obstacle_cells = out.finalize(params_.obstacle_threshold_m);
    stats.cells_observed = out.observed_cells().size();
    return stats;
  }

 private:
  // The AVX-512 build is an extension of the AVX2 one: it needs use_avx2_if_available too.
  static detail::SimdLevel widest_level(const ScanRasterizerParams& params) {
    static_cast<void>(params);
#if OFFROAD_AVX2_DISPATCH
    if (params.use_avx2_if_available && detail::cpu_has_avx2()) {
#if OFFROAD_AVX512_DISPATCH
      if (params.use_avx512_if_available && detail::cpu_has_avx512()) return detail::SimdLevel::kAvx512;
#endif
      return detail::SimdLevel::kAvx2;
    }
#endif
    return detail::SimdLevel::kBaseline;
  }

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

  // Every layout without a packed-float path: the points are gathered into the chunk buffers.
  template <typename Points>
  void gather_and_process(const Points& points, ScanLayers& out, ScanStats& stats) {
    int k = 0;
    for_each_point(points, [&](float x, float y, float z) {
      chunk_.x[static_cast<std::size_t>(k)] = x;
      chunk_.y[static_cast<std::size_t>(k)] = y;
      chunk_.z[static_cast<std::size_t>(k)] = z;
      if (++k == kChunk) {
        process_chunk<0>(nullptr, kChunk, out, stats);
        k = 0;
      }
    });
    if (k > 0) process_chunk<0>(nullptr, k, out, stats);
  }

  // A PointCloud2View with native FLOAT32 x, y, z at o, o + 4, o + 8 (every common driver's
  // layout, at any point_step and alignment) is copied row by row straight into the chunk buffers
  // by detail::gather_xyz_float32; any other view goes through its generic decode. Both hand the
  // kernel the message's float bits unchanged, so the layers are those of the .bin path.
  void rasterize_view(const PointCloud2View& view, ScanLayers& out, ScanStats& stats) {
    if (!view.xyz_packed_float32()) {
      gather_and_process(view, out, stats);
      return;
    }
    const std::size_t step = view.point_step();
    const std::size_t offset = view.x_offset();
    const std::size_t width = view.width();
    // Point i's 16-byte read [i step + o, i step + o + 16) stays inside its row's row_step bytes
    // (all in the data, by the view's validation) when i < wide.
    const std::size_t row_step = view.row_step();
    const std::size_t wide = row_step < offset + 16 ? 0 : std::min(width, (row_step - offset - 16) / step + 1);
    std::size_t k = 0;
    for (std::uint32_t r = 0; r < view.height(); ++r) {
      const std::uint8_t* row = view.data() + static_cast<std::size_t>(r) * row_step + offset;
      for (std::size_t i = 0; i < width;) {
        const std::size_t n = std::min(width - i, static_cast<std::size_t>(kChunk) - k);
        const std::size_t n_wide = wide > i ? std::min(n, wide - i) : 0;
        detail::gather_xyz_float32(row + i * step, step, n, n_wide, chunk_.x.data() + k, chunk_.y.data() + k,
                                   chunk_.z.data() + k);
        i += n;
        k += n;
        if (k == static_cast<std::size_t>(kChunk)) {
          process_chunk<0>(nullptr, kChunk, out, stats);
          k = 0;
        }
      }
    }
    if (k > 0) process_chunk<0>(nullptr, static_cast<int>(k), out, stats);
  }

  // One chunk of points (at src with stride kStride, or gathered in chunk_ when kStride is 0) in
  // the build chosen at construction.
  template <int kStride>
  void process_chunk(const float* src, int count, ScanLayers& out, ScanStats& stats) {
    detail::ScanChunkCounts counts{};
    switch (level_) {
#if OFFROAD_AVX2_DISPATCH && OFFROAD_AVX512_DISPATCH
      case detail::SimdLevel::kAvx512:
        counts = detail::rasterize_chunk_avx512<kStride>(frame_, src, count, chunk_, out);
        break;
#endif
#if OFFROAD_AVX2_DISPATCH
      case detail::SimdLevel::kAvx2:
        counts = detail::rasterize_chunk_avx2<kStride>(frame_, src, count, chunk_, out);
        break;
#endif
      default:
        counts = detail::rasterize_chunk<kStride, detail::SimdLevel::kBaseline>(frame_, src, count, chunk_, out);
        break;
    }
    stats.points_in += static_cast<std::size_t>(count);
    stats.points_used += static_cast<std::size_t>(counts.used);
    stats.points_invalid += static_cast<std::size_t>(counts.invalid);
  }

  ScanRasterizerParams params_;
  detail::SimdLevel level_;
  detail::ScanFrame frame_{};
  detail::ScanChunk chunk_;
};

}  // namespace offroad
