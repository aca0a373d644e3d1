#pragma once
/// \file
/// `OpenLoopPipeline<Mapper, N>`: the closed loop's mapping, planning and sampling driven by
/// recorded poses instead of the EKF — the replay of a real drive. Each scan is mapped at its
/// recorded 3D pose; each step() plans A* from the recorded vehicle pose to a goal and lets the
/// sampler pick a trajectory toward it, with the same PipelineCore (planner, hysteresis, follower,
/// slow-down rule) as Pipeline, so what a replay shows is what the closed loop would have done at
/// that pose. The recorded poses drive: the command step() returns is never applied.
///
/// The map's frame is the world of the recorded poses (PipelineParams::map_frame must be kWorld):
/// there is no odometry frame to keep, and the EKF (fusion()) is not used.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>
#include <utility>

#include "offroad/compose/pipeline_core.hpp"
#include "offroad/compose/pipeline_params.hpp"
#include "offroad/core/error.hpp"
#include "offroad/core/pose2.hpp"

namespace offroad {

/// The vehicle's planar pose (world x, y and the heading of its x axis) when its sensor is at
/// `world_from_sensor`: the base is world_from_sensor * inverse(base_from_sensor), projected.
inline Pose2d planar_base_pose(const Eigen::Isometry3d& world_from_sensor, const Eigen::Isometry3d& base_from_sensor) {
  const Eigen::Isometry3d world_from_base = world_from_sensor * base_from_sensor.inverse();
  const Eigen::Vector3d forward = world_from_base.linear().col(0);
  return {world_from_base.translation().x(), world_from_base.translation().y(), std::atan2(forward.y(), forward.x())};
}

/// The composed loop on recorded poses (see the file comment). `N` is the tracker's horizon.
template <typename Mapper, int N = 90>
class OpenLoopPipeline : public PipelineCore<Mapper, N> {
  using Core = PipelineCore<Mapper, N>;

 public:
  explicit OpenLoopPipeline(const PipelineParams& params = world_frame(PipelineParams()), Mapper mapper = Mapper())
      : Core(checked(params), std::in_place, std::move(mapper)) {}

  /// Builds the mapper in place from `mapper_args` (for mappers that are not movable).
  template <typename... MapperArgs>
  OpenLoopPipeline(const PipelineParams& params, std::in_place_t, MapperArgs&&... mapper_args)
      : Core(checked(params), std::in_place, std::forward<MapperArgs>(mapper_args)...) {}

  /// `params` with the map in the world frame, as this pipeline needs.
  static PipelineParams world_frame(PipelineParams params) {
    params.map_frame = PipelineMapFrame::kWorld;
    return params;
  }

  Mapper& mapper() { return this->mapper_; }
  const Mapper& mapper() const { return this->mapper_; }

  /// The vehicle's planar pose for a recorded sensor pose (params().base_from_sensor).
  Pose2d base_pose(const Eigen::Isometry3d& world_from_sensor) const {
    return planar_base_pose(world_from_sensor, this->params_.base_from_sensor);
  }

  /// Maps one scan (points in the sensor frame) at its recorded pose, the whole 3D pose. Every
  /// scan is mapped (no rate gate: the recording sets the rate). Returns false when the mapper
  /// changed nothing (no point usable, or a pose it rejects).
  template <typename Points>
  bool add_scan(const Points& points, const Eigen::Isometry3d& world_from_sensor) {
    const auto t0 = detail::PipelineClock::now();
    const bool updated = this->map_scan(points, world_from_sensor.cast<float>(), base_pose(world_from_sensor), false,
                                        mapping_, this->counters_);
    this->times_.map_ms = detail::pipeline_ms_since(t0);
    return updated;
  }

  /// A* now from `base` (the recorded vehicle pose) to `goal` (world), then the sampler toward the
  /// path, exactly as Pipeline::step() would at that pose; returns the command the closed loop
  /// would send (kArrived within goal_tolerance_m of the goal, kWaitingForMap before a map).
  /// `t_s` is the recording's time (the follower's sampling rate and the plan's time stamp).
  PipelineCommand step(double t_s, const Pose2d& base, const Eigen::Vector2d& goal) {
    PipelineCommand cmd;
    this->store_goal(goal);
    if (!mapping_.has_map || !std::isfinite(t_s)) return this->stop(cmd, PipelineStatus::kWaitingForMap);
    detail::PipelinePose at;
    at.local = base;
    at.world = base;
    if (!this->begin_step_at(cmd, at)) return cmd;
    this->plan(base, goal, at.world_from_local, t_s, mapping_, this->counters_, this->times_);
    cmd.planned = true;
    return this->follow(cmd, this->mapper_.cost_view(), this->planner_.path(), t_s);
  }

  /// Forgets the map and the path (a new recording).
  void clear() {
    this->clear_map(mapping_);
    this->clear_control();
  }

 private:
  static const PipelineParams& checked(const PipelineParams& params) {
    require(params.map_frame == PipelineMapFrame::kWorld, "map_frame",
            "must be kWorld: the recorded poses place every scan in the world");
    return params;
  }

  detail::PipelineMappingSide mapping_;
};

}  // namespace offroad
