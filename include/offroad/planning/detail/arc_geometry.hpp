#pragma once
/// \file
/// Closed forms of constant-control motion at constant speed (not API: included only from
/// planning/). The sampler's set and its prefix tree are built from these, so both agree exactly.

#include <cmath>
#include <cstdint>

#include "offroad/core/math.hpp"
#include "offroad/core/pose2.hpp"

namespace offroad::detail {

// The closed forms take the start heading's cosine and sine from the caller, which computes them
// once for all the pieces that start with that heading.

/// The pose after driving length_m straight ahead from `start`.
inline Pose2d straight_end(const Pose2d& start, double cos_yaw, double sin_yaw, double length_m) {
  return {start.x + length_m * cos_yaw, start.y + length_m * sin_yaw, start.yaw};
}

/// The circle that a constant turn rate omega != 0 at speed v drives on from a start pose.
struct ArcTurn {
  double center_x_m;
  double center_y_m;
  double signed_radius_m;  ///< v / omega: positive turning left
  double start_angle_rad;  ///< of the start pose, seen from the centre

  /// The pose on the circle where the heading is yaw.
  Pose2d pose_at_yaw(double yaw) const {
    return {center_x_m + signed_radius_m * std::sin(yaw), center_y_m - signed_radius_m * std::cos(yaw), yaw};
  }
};

inline ArcTurn arc_turn(const Pose2d& start, double cos_yaw, double sin_yaw, double v, double omega_rps) {
  const double signed_radius = v / omega_rps;
  return {start.x - signed_radius * sin_yaw, start.y + signed_radius * cos_yaw, signed_radius,
          start.yaw + (omega_rps > 0.0 ? -0.5 : 0.5) * kPi<double>};
}

/// How far a trajectory ends from the target and how far its end heading is off the reference.
struct ArcEndErrors {
  double distance_m;
  double heading_error_rad;  ///< wrapped to [-pi, pi)
};

/// The end errors of a trajectory ending at `end` (vehicle frame) when it starts at `start`
/// (cos_yaw, sin_yaw: of start.yaw). The reference is the bearing from the end to the target when
/// `bearing` (and the end is off the target), else target_heading_rad. The error is wrapped by an
/// integer rounding of err / 2 pi, which cannot overflow: start.yaw and target_heading_rad are
/// wrapped already and end.yaw is at most omega_max * T.
inline ArcEndErrors arc_end_errors(const Pose2d& start, double cos_yaw, double sin_yaw, const Pose2d& end,
                                   double target_x_m, double target_y_m, double target_heading_rad, bool bearing) {
  constexpr double kTwoPi = 2.0 * kPi<double>;
  const double end_x = start.x + cos_yaw * end.x - sin_yaw * end.y;
  const double end_y = start.y + sin_yaw * end.x + cos_yaw * end.y;
  const double dx = target_x_m - end_x;
  const double dy = target_y_m - end_y;
  const double distance = std::sqrt(dx * dx + dy * dy);
  const double reference = bearing && distance > 0.0 ? std::atan2(dy, dx) : target_heading_rad;
  double heading_error = start.yaw + end.yaw - reference;
  heading_error -= kTwoPi * static_cast<double>(floor_to_int<std::int64_t>(heading_error / kTwoPi + 0.5));
  return {distance, heading_error};
}

/// A vehicle-frame pose of a trajectory starting at `start`, in the world frame (yaw wrapped).
inline Pose2d to_world(const Pose2d& start, const Pose2d& local) {
  const double c = std::cos(start.yaw);
  const double s = std::sin(start.yaw);
  return {start.x + c * local.x - s * local.y, start.y + s * local.x + c * local.y, wrap_angle(start.yaw + local.yaw)};
}

/// The end errors of a world end pose, for any headings (wrap_angle): what a reported lethal
/// candidate shows, computed for the few reported ones only.
inline ArcEndErrors world_end_errors(const Pose2d& end, double target_x_m, double target_y_m, double target_heading_rad,
                                     bool bearing) {
  const double dx = target_x_m - end.x;
  const double dy = target_y_m - end.y;
  const double distance = std::sqrt(dx * dx + dy * dy);
  const double reference = bearing && distance > 0.0 ? std::atan2(dy, dx) : target_heading_rad;
  return {distance, wrap_angle(end.yaw - reference)};
}

/// A start pose the sampler scores from: finite and within 1e9 m of the origin, where the squared
/// distances of the end errors cannot overflow.
inline bool usable_start_pose(const Pose2d& p) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.yaw) && std::abs(p.x) < 1e9 && std::abs(p.y) < 1e9;
}

}  // namespace offroad::detail
