#pragma once
/// \file
/// `OdometryFrame`: a smooth local frame kept beside a fused world estimate — REP-105's `odom`
/// beside its `map`. The local pose is the world estimate's own velocity and yaw rate integrated,
/// so it never jumps; the world estimate jumps whenever a GPS fix pulls it (by up to its error,
/// tenths of a metre on a Warthog). The transform world_from_local absorbs every jump.
///
/// Why a planner wants it: a map built scan by scan is placed with the pose of each scan's moment.
/// Placed with the world estimate, a GPS correction moves the vehicle against the map it has just
/// built (the obstacle it saw 5 m ahead is now 0.3 m to the side of where it is); placed with the
/// local pose, the map and the vehicle stay registered to each other, and the correction moves
/// only what is given in world coordinates: the goal. Over minutes the local frame drifts from the
/// world as dead reckoning does, which a local map (tens of metres, scans seconds old) does not see.
///
/// Integration: trapezoidal in speed and yaw rate, heading at the middle of each interval, on the
/// estimate's own time stamps; an estimate older than the last one is mapped through the current
/// transform without advancing the frame.

#include <Eigen/Core>

#include <cmath>
#include <limits>

#include "offroad/core/math.hpp"
#include "offroad/core/pose2.hpp"
#include "offroad/estimation/planar_fusion.hpp"

namespace offroad {

class OdometryFrame {
 public:
  /// Forgets the frame: the next update() anchors it on the world estimate (local = world).
  void reset() { anchored_ = false; }
  bool anchored() const { return anchored_; }

  /// Advances the local pose to the estimate's time `world.t_s` with the estimate's speed and yaw
  /// rate, and returns it. The first call after construction or reset() returns the world pose.
  /// A non-finite estimate leaves the frame unchanged and returns the last local pose.
  Pose2d update(const PlanarEstimate& world) {
    const PlanarModel::State& x = world.x;
    const double v = x[PlanarModel::kV], omega = x[PlanarModel::kOmega];
    const Pose2d w{x[PlanarModel::kX], x[PlanarModel::kY], x[PlanarModel::kYaw]};
    if (!std::isfinite(world.t_s) || !std::isfinite(w.x) || !std::isfinite(w.y) || !std::isfinite(w.yaw) ||
        !std::isfinite(v) || !std::isfinite(omega)) {
      return local_;
    }
    if (!anchored_) {
      anchored_ = true;
      local_ = w;
    } else if (world.t_s > t_s_) {
      const double dt = world.t_s - t_s_;
      const double turn = 0.5 * (omega_ + omega) * dt;
      const double heading = local_.yaw + 0.5 * turn;
      const double along = 0.5 * (v_ + v) * dt;
      local_.x += along * std::cos(heading);
      local_.y += along * std::sin(heading);
      local_.yaw = wrap_angle(local_.yaw + turn);
    } else {
      // Older than the frame (a scan stamped before the last step): where the current transform
      // puts it; the frame itself stays where it is.
      return compose(inverse(world_from_local_), w);
    }
    t_s_ = world.t_s;
    v_ = v;
    omega_ = omega;
    world_from_local_ = compose(w, inverse(local_));
    return local_;
  }

  /// The last local pose (update()'s result at time()).
  const Pose2d& local() const { return local_; }
  /// Time of the last estimate that advanced the frame.
  double time() const { return t_s_; }
  /// world_from_local at time(): world pose = compose(world_from_local(), local pose).
  const Pose2d& world_from_local() const { return world_from_local_; }
  Eigen::Vector2d to_local(const Eigen::Vector2d& world_xy) const {
    return transform_point(inverse(world_from_local_), world_xy);
  }
  Eigen::Vector2d to_world(const Eigen::Vector2d& local_xy) const {
    return transform_point(world_from_local_, local_xy);
  }

 private:
  bool anchored_ = false;
  double t_s_ = -std::numeric_limits<double>::infinity();
  double v_ = 0.0;
  double omega_ = 0.0;
  Pose2d local_;
  Pose2d world_from_local_;
};

}  // namespace offroad
