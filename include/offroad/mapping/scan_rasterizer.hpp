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
/// Speed: points are gathered in chunks of kChunk; a branch-free pass (vectorizable: arithmetic,
/// min/max and integer masks, no selects, integer floor) transforms, bins and validates them, then
/// a scalar pass updates max / min. Rejected points go to a discard cell instead of a branch.

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "offroad/core/error.hpp"
#include "offroad/core/math.hpp"
#include "offroad/core/point_access.hpp"
#include "offroad/grid/grid_index.hpp"
#include "offroad/grid/scan_layers.hpp"

namespace offroad {

/// Configuration of a ScanRasterizer.
struct ScanRasterizerParams {
  /// Points farther than this horizontally from the sensor are not used (paper: ROI_radius).
  double roi_radius_m = 25.0;
  /// A cell is an obstacle when max - min height > this (paper: 0.5 m).
  float obstacle_threshold_m = 0.5f;
  /// Sensor-frame coordinates beyond ±this are absurd (a lidar reports < 300 m) and skipped.
  float max_abs_coordinate_m = 1000.0f;

  void validate() const {
    require(std::isfinite(roi_radius_m) && roi_radius_m > 0.0, "roi_radius_m", "must be finite and > 0");
    require(std::isfinite(obstacle_threshold_m) && obstacle_threshold_m >= 0.0f, "obstacle_threshold_m",
            "must be finite and >= 0");
    require(std::isfinite(max_abs_coordinate_m) && max_abs_coordinate_m > 0.0f, "max_abs_coordinate_m",
            "must be finite and > 0");
  }
};

/// What one rasterization did. points_in = points_used + points_rejected.
struct ScanStats {
  std::size_t points_in = 0;
  std::size_t points_used = 0;
  std::size_t points_rejected = 0;     ///< invalid + outside the ROI
  std::size_t points_invalid = 0;      ///< NaN, Inf or |coordinate| > max_abs_coordinate_m
  std::size_t points_outside_roi = 0;  ///< beyond roi_radius_m or outside the map's ROI square
  std::size_t cells_observed = 0;
  std::size_t obstacle_cells = 0;
  bool pose_valid = true;  ///< false: the pose was not finite; nothing was rasterized
};

/// Algorithm 1 over any point range (see core/point_access.hpp for the accepted layouts).
class ScanRasterizer {
 public:
  static constexpr int kChunk = 256;

  explicit ScanRasterizer(const ScanRasterizerParams& params = {}) : params_((params.validate(), params)) {}

  const ScanRasterizerParams& params() const { return params_; }

  /// Resets `out` to a fresh scan centred on the sensor's (x, y), rasterizes `points` (sensor
  /// frame) with `sensor_to_world`, and finalizes certainty and obstacle. No allocation.
  template <typename Points>
  ScanStats rasterize(const Points& points, const Eigen::Isometry3f& sensor_to_world, ScanLayers& out) {
    ScanStats stats;
    const Eigen::Matrix3f rot = sensor_to_world.linear();
    const Eigen::Vector3f trans = sensor_to_world.translation();
    if (!rot.allFinite() || !trans.allFinite() ||
        !out.reset_centred_on(static_cast<double>(trans.x()), static_cast<double>(trans.y()))) {
      stats.pose_valid = false;
      stats.points_in = point_count(points);
      stats.points_rejected = stats.points_in;
      stats.points_invalid = stats.points_in;
      return stats;
    }
    setup(rot, trans, out);
    int k = 0;
    for_each_point(points, [&](float x, float y, float z) {
      x_[static_cast<std::size_t>(k)] = x;
      y_[static_cast<std::size_t>(k)] = y;
      z_[static_cast<std::size_t>(k)] = z;
      if (++k == kChunk) {
        process_chunk(kChunk, out, stats);
        k = 0;
      }
    });
    if (k > 0) process_chunk(k, out, stats);
    stats.points_rejected = stats.points_in - stats.points_used;
    stats.points_outside_roi = stats.points_rejected - stats.points_invalid;
    stats.cells_observed = out.observed_cells().size();
    stats.obstacle_cells = out.finalize(params_.obstacle_threshold_m);
    return stats;
  }

 private:
  /// Per-scan constants of the binning pass.
  struct Frame {
    float r[9];
    float t[3];
    float radius_sq;
    double inv_res;
    double roi_gx0;
    double roi_gy0;
    std::int32_t roi_size;
    std::int32_t n;
    std::int32_t sx0;
    std::int32_t sy0;
    std::int32_t discard;
  };

  void setup(const Eigen::Matrix3f& rot, const Eigen::Vector3f& trans, const ScanLayers& out) {
    for (int row = 0; row < 3; ++row) {
      for (int col = 0; col < 3; ++col) frame_.r[row * 3 + col] = rot(row, col);
      frame_.t[row] = trans(row);
    }
    frame_.radius_sq = static_cast<float>(params_.roi_radius_m * params_.roi_radius_m);
    frame_.inv_res = out.index().inv_resolution();
    frame_.roi_gx0 = static_cast<double>(out.roi().origin_gx);
    frame_.roi_gy0 = static_cast<double>(out.roi().origin_gy);
    frame_.roi_size = out.roi().size;
    frame_.n = out.size();
    frame_.sx0 = out.index().wrap(out.roi().origin_gx);
    frame_.sy0 = out.index().wrap(out.roi().origin_gy);
    frame_.discard = out.discard_index();
  }

  void process_chunk(int count, ScanLayers& out, ScanStats& stats) {
    const Frame f = frame_;
    const float lim = params_.max_abs_coordinate_m;
    // Clamp for the double -> int conversion: in-ROI values are < N <= 32768, anything beyond is
    // rejected anyway, and the clamp keeps the cast defined for every input.
    constexpr double kClamp = 1.0e9;
    std::int32_t used = 0;
    std::int32_t invalid = 0;
    for (int k = 0; k < count; ++k) {
      const auto i = static_cast<std::size_t>(k);
      const float px = x_[i];
      const float py = y_[i];
      const float pz = z_[i];
      // |c| <= lim is false for NaN and Inf: one comparison validates a coordinate.
      const std::int32_t valid = static_cast<std::int32_t>(std::abs(px) <= lim) &
                                 static_cast<std::int32_t>(std::abs(py) <= lim) &
                                 static_cast<std::int32_t>(std::abs(pz) <= lim);
      // Sanitised copies (NaN -> -lim) keep the arithmetic below finite for rejected points.
      const float sx = std::min(lim, std::max(-lim, px));
      const float sy = std::min(lim, std::max(-lim, py));
      const float sz = std::min(lim, std::max(-lim, pz));
      const float wx = f.r[0] * sx + f.r[1] * sy + f.r[2] * sz + f.t[0];
      const float wy = f.r[3] * sx + f.r[4] * sy + f.r[5] * sz + f.t[1];
      const float wz = f.r[6] * sx + f.r[7] * sy + f.r[8] * sz + f.t[2];
      const float dx = wx - f.t[0];
      const float dy = wy - f.t[1];
      const std::int32_t in_radius = static_cast<std::int32_t>(dx * dx + dy * dy < f.radius_sq);
      // Local ROI cell: floor(wx / res) - roi_gx0, exact because roi_gx0 is an integer-valued double.
      const double ax = std::min(kClamp, std::max(-kClamp, static_cast<double>(wx) * f.inv_res - f.roi_gx0));
      const double ay = std::min(kClamp, std::max(-kClamp, static_cast<double>(wy) * f.inv_res - f.roi_gy0));
      const std::int32_t lx = floor_to_int<std::int32_t>(ax);
      const std::int32_t ly = floor_to_int<std::int32_t>(ay);
      const std::int32_t in_roi =
          static_cast<std::int32_t>(static_cast<std::uint32_t>(lx) < static_cast<std::uint32_t>(f.roi_size)) &
          static_cast<std::int32_t>(static_cast<std::uint32_t>(ly) < static_cast<std::uint32_t>(f.roi_size));
      // Masking first keeps every intermediate in [0, 2N) for rejected points too.
      std::int32_t cx = f.sx0 + (lx & -in_roi);
      std::int32_t cy = f.sy0 + (ly & -in_roi);
      cx -= f.n & -static_cast<std::int32_t>(cx >= f.n);
      cy -= f.n & -static_cast<std::int32_t>(cy >= f.n);
      const std::int32_t ok = valid & in_radius & in_roi;
      const std::int32_t cell = cy * f.n + cx;
      cell_[i] = f.discard + ((cell - f.discard) & -ok);
      zw_[i] = wz;
      used += ok;
      invalid += 1 - valid;
    }
    out.accumulate(cell_.data(), zw_.data(), static_cast<std::size_t>(count));
    stats.points_in += static_cast<std::size_t>(count);
    stats.points_used += static_cast<std::size_t>(used);
    stats.points_invalid += static_cast<std::size_t>(invalid);
  }

  ScanRasterizerParams params_;
  Frame frame_{};
  alignas(64) std::array<float, kChunk> x_{};
  alignas(64) std::array<float, kChunk> y_{};
  alignas(64) std::array<float, kChunk> z_{};
  alignas(64) std::array<float, kChunk> zw_{};
  alignas(64) std::array<std::int32_t, kChunk> cell_{};
};

}  // namespace offroad
