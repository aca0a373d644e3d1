#pragma once
/// \file
/// `Pipeline<Mapper, N>`: the paper's whole loop composed from its components — lidar scans into a
/// cost map (any Mapper, e.g. TerrainMapper), A* on it towards a world goal, the arc-segment
/// sampler against a pure-pursuit target on the A* path, iLQR tracking of the chosen trajectory,
/// and the planar EKF for the pose every stage uses. Mapping, planning and control work in a smooth
/// odometry frame kept beside the EKF's world estimate (PipelineMapFrame); the goal is in the
/// world. Single-threaded and clocked by the caller: `add_scan()` at the sensor rate, `step(t)` at
/// the control rate; each stage runs when it is due.
/// No component owns another; the pipeline owns one of each and the buffers between them, all
/// allocated at construction or on first use, so a cycle allocates nothing after warm-up. The
/// components, the read-back API and the re-plan rule are PipelineCore's (pipeline_core.hpp),
/// shared with ThreadedPipeline.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <optional>
#include <utility>

#include "offroad/compose/pipeline_core.hpp"
#include "offroad/compose/pipeline_params.hpp"

namespace offroad {

/// The composed pipeline (see the file comment and PipelineCore for the Mapper requirements).
/// The frame the mapper sees is PipelineParams::map_frame: by default the odometry frame, which
/// differs from the world by telemetry().world_from_local.
/// `N` is the tracker's maximum horizon in control steps (90 = 3 s at 30 Hz, the sampler's T).
/// Everything runs on the caller's thread; ThreadedPipeline (threaded_pipeline.hpp) runs the same
/// stages with mapping and A* on a thread of their own.
template <typename Mapper, int N = 90>
class Pipeline : public PipelineCore<Mapper, N> {
  using Core = PipelineCore<Mapper, N>;

 public:
  explicit Pipeline(const PipelineParams& params = PipelineParams(), Mapper mapper = Mapper())
      : Core(params, std::in_place, std::move(mapper)) {}

  /// Builds the mapper in place from `mapper_args` (for mappers that are not movable).
  template <typename... MapperArgs>
  Pipeline(const PipelineParams& params, std::in_place_t, MapperArgs&&... mapper_args)
      : Core(params, std::in_place, std::forward<MapperArgs>(mapper_args)...) {}

  Mapper& mapper() { return this->mapper_; }
  const Mapper& mapper() const { return this->mapper_; }

  /// Sets the goal (world x, y; may lie far outside the map: A* projects it onto the map's
  /// closest cell) and forces a re-plan at the next step(). Each plan moves it into the map's
  /// frame with the world_from_local of its moment (PipelineMapFrame).
  void set_goal(const Eigen::Vector2d& goal_xy) {
    this->store_goal(goal_xy);
    this->plan_for_new_goal(mapping_);
  }

  /// One scan (points in the sensor frame at time t_s): placed with the estimated pose at t_s in
  /// the map's frame (PipelineMapFrame: by default the odometry frame), roll and pitch from the
  /// IMU passthrough and the caller's base height (the planar filter has no z). Returns false when
  /// the scan was skipped (too soon after the previous one, or the filter is not initialised).
  template <typename Points>
  bool add_scan(double t_s, const Points& points, double base_z_m = 0.0) {
    const auto t0 = detail::PipelineClock::now();
    detail::PipelineScanPlacement at;
    if (!this->place_scan(t_s, base_z_m, at)) return false;
    // An unchanged map cannot invalidate the path: the check runs after scans with data only.
    this->map_scan(points, at.world_from_sensor, at.pose.local, false, mapping_, this->counters_);
    this->times_.map_ms = detail::pipeline_ms_since(t0);
    return true;
  }

  /// Runs every stage that is due at time t_s (A*, sampler) and the controller; returns the
  /// command to apply until the next step(). Never throws on the cycle.
  PipelineCommand step(double t_s) {
    PipelineCommand cmd;
    if (!this->begin_step(cmd, t_s, mapping_.has_map)) return cmd;
    if (mapping_.replan.requested || mapping_.replan.grid_due(t_s)) {
      const detail::PipelinePose& now = this->now();
      this->plan(now.local, *this->goal_, now.world_from_local, t_s, mapping_, this->counters_, this->times_);
      cmd.planned = true;
    }
    return this->follow(cmd, this->mapper_.cost_view(), this->planner_.path(), t_s);
  }

  /// Forgets the map, the path and the reference (the goal and the EKF stay); the odometry frame
  /// is anchored on the world estimate again at the next scan or step.
  void clear() {
    this->clear_map(mapping_);
    this->clear_control();
  }

 private:
  detail::PipelineMappingSide mapping_;  // mapped on the caller's thread, with the rest
};

}  // namespace offroad
