#pragma once
/// \file
/// Pipeline parts that are not API: the stage clock, the mapper call, the rate grid, and the
/// pose of one moment in the map's frame and in the world (PipelineMapFrame).

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <chrono>
#include <type_traits>
#include <utility>

#include "offroad/compose/pipeline_params.hpp"
#include "offroad/core/pose2.hpp"
#include "offroad/estimation/odometry_frame.hpp"
#include "offroad/estimation/planar_fusion.hpp"

namespace offroad {
namespace detail {

using PipelineClock = std::chrono::steady_clock;
inline constexpr double kPipelineTimeEps = 1e-9;

inline double pipeline_ms_since(PipelineClock::time_point t0) {
  return std::chrono::duration<double, std::milli>(PipelineClock::now() - t0).count();
}
template <typename R, typename = void>
struct HasUpdatedFlag : std::false_type {};
template <typename R>
struct HasUpdatedFlag<R, std::void_t<decltype(std::declval<const R&>().updated)>> : std::true_type {};

/// Runs mapper.update(points, pose); returns false when the mapper reports that the scan changed
/// nothing (TerrainMapper: an empty scan, every point rejected, or a rejected pose — its
/// `stats().updated`). A mapper whose update() returns nothing, or no `updated` flag, always counts
/// as updated.
template <typename Mapper, typename Points>
bool pipeline_map_scan(Mapper& mapper, const Points& points, const Eigen::Isometry3f& world_from_sensor) {
  using Result = decltype(mapper.update(points, world_from_sensor));
  if constexpr (std::is_void_v<Result>) {
    mapper.update(points, world_from_sensor);
    return true;
  } else {
    using Plain = std::remove_cv_t<std::remove_reference_t<Result>>;
    if constexpr (HasUpdatedFlag<Plain>::value) {
      return static_cast<bool>(mapper.update(points, world_from_sensor).updated);
    } else {
      mapper.update(points, world_from_sensor);
      return true;
    }
  }
}

/// Next due time after `now` on the grid next + k * period (keeps the phase; no catch-up bursts).
inline double pipeline_advance(double next, double now, double period) {
  if (!(next > now - 10.0 * period)) return now + period;  // first run or a long pause
  while (next <= now + kPipelineTimeEps) next += period;
  return next;
}

/// The pose at one moment in both frames (see PipelineMapFrame).
struct PipelinePose {
  Pose2d local;             ///< in the map's frame: what mapping, A*, the sampler and the tracker use
  Pose2d world;             ///< the EKF's estimate
  Pose2d world_from_local;  ///< world = compose(world_from_local, local); identity for kWorld

  /// A world point (the goal) in the map's frame.
  Eigen::Vector2d to_local(const Eigen::Vector2d& world_xy) const {
    return transform_point(inverse(world_from_local), world_xy);
  }
  /// Arrival is a place in the world: the world estimate against the world goal.
  bool within(const Eigen::Vector2d& world_goal, double tolerance_m) const {
    return (Eigen::Vector2d(world.x, world.y) - world_goal).norm() <= tolerance_m;
  }
};

/// Where the vehicle is, in the map's frame and in the world: the EKF's estimate at a time, and
/// the odometry frame kept beside it. Owned by the thread that calls add_scan() and step().
class PipelineFrames {
 public:
  explicit PipelineFrames(PipelineMapFrame frame) : frame_(frame) {}

  /// The estimate at t_s (PlanarFusion::predicted: the newest state when t_s is older), and in
  /// kOdometry the local frame advanced to it.
  PipelinePose at(const PlanarFusion& fusion, double t_s) {
    const PlanarEstimate e = fusion.predicted(t_s);
    PipelinePose p;
    p.world = {e.x[PlanarModel::kX], e.x[PlanarModel::kY], e.x[PlanarModel::kYaw]};
    if (frame_ == PipelineMapFrame::kWorld) {
      p.local = p.world;
      return p;
    }
    p.local = odometry_.update(e);
    p.world_from_local = compose(p.world, inverse(p.local));
    return p;
  }
  /// The next at() anchors the local frame on the world estimate again (the map was cleared).
  void reset() { odometry_.reset(); }

 private:
  PipelineMapFrame frame_;
  OdometryFrame odometry_;
};

}  // namespace detail
}  // namespace offroad
