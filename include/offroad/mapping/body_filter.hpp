#pragma once
/// \file
/// `BodyFilter`: drops the returns of the vehicle's own body before a scan is mapped. A lidar on a
/// roof sees parts of its vehicle (the hood, mirrors, a roof rack) at the same sensor-frame place
/// in every scan; mapped, they stamp a trail of false obstacles along the drive, right where the
/// vehicle goes. The body is an axis-aligned box in the sensor frame.

#include <Eigen/Core>

#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

#include "offroad/core/error.hpp"
#include "offroad/core/point_access.hpp"

namespace offroad {

struct BodyFilterParams {
  /// The body's box in the sensor frame (metres), bounds included. The default (min > max) is the
  /// empty box: nothing is dropped.
  Eigen::Vector3f min_m = Eigen::Vector3f::Constant(std::numeric_limits<float>::infinity());
  Eigen::Vector3f max_m = Eigen::Vector3f::Constant(-std::numeric_limits<float>::infinity());

  bool empty() const { return (min_m.array() > max_m.array()).any(); }
  void validate() const {
    if (empty() && min_m.array().isInf().all() && max_m.array().isInf().all()) return;  // the default
    require(min_m.allFinite(), "min_m", "must be finite (or leave the box empty)");
    require(max_m.allFinite(), "max_m", "must be finite (or leave the box empty)");
    require((min_m.array() <= max_m.array()).all(), "max_m", "must be >= min_m on every axis");
  }
};

/// Copies the points outside the body into its own buffer and hands them out as an N x 3 view
/// (for_each_point, the rasterizer and the mapper take it). Points with a NaN or infinite
/// coordinate are kept: the rasterizer skips and counts them. Allocation-free once the buffer
/// holds the largest scan seen (reserve it at construction).
class BodyFilter {
 public:
  using Points = Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor>>;

  explicit BodyFilter(const BodyFilterParams& params = {}, std::size_t reserve_points = 0) : params_(params) {
    params_.validate();
    xyz_.reserve(3 * reserve_points);
  }

  const BodyFilterParams& params() const { return params_; }
  /// Points dropped by the last apply().
  std::size_t dropped() const { return dropped_; }

  /// The points of `points` (any layout for_each_point accepts) outside the body, in their order;
  /// valid until the next apply().
  template <typename InputPoints>
  Points apply(const InputPoints& points) {
    xyz_.resize(3 * point_count(points));
    float* out = xyz_.data();
    const Eigen::Vector3f lo = params_.min_m;
    const Eigen::Vector3f hi = params_.max_m;
    for_each_point(points, [&](float x, float y, float z) {
      // NaN compares false, so a point with a NaN coordinate is never inside.
      const bool inside = x >= lo.x() && x <= hi.x() && y >= lo.y() && y <= hi.y() && z >= lo.z() && z <= hi.z();
      if (inside) return;
      out[0] = x;
      out[1] = y;
      out[2] = z;
      out += 3;
    });
    const auto kept = static_cast<std::size_t>(out - xyz_.data()) / 3;
    dropped_ = point_count(points) - kept;
    return Points(xyz_.data(), static_cast<Eigen::Index>(kept), 3);
  }

 private:
  BodyFilterParams params_;
  std::vector<float> xyz_;
  std::size_t dropped_ = 0;
};

}  // namespace offroad
