#pragma once
/// \file
/// `PipelineCore<Mapper, N>`: what `Pipeline` and `ThreadedPipeline` share — the mapper, the
/// planner (A* with its hysteresis and invalidation check), the follower (sampler + iLQR, or pure
/// pursuit), the EKF, the map frame (PipelineMapFrame), the counters and the re-plan rule — and
/// the read-back API both offer (params(), fusion(), path(), telemetry(), ...). Each pipeline adds
/// only how its stages are clocked: Pipeline runs them all on the caller's thread,
/// ThreadedPipeline runs mapping and A* on a thread of its own and hands snapshots back.
///
/// Thread ownership (ThreadedPipeline): the mapper, the planner and a PipelineMappingSide belong
/// to the mapping thread; the follower, the EKF, the frames and the counters to the caller's.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <utility>
#include <vector>

#include "offroad/compose/detail/pipeline_follower.hpp"
#include "offroad/compose/detail/pipeline_frames.hpp"
#include "offroad/compose/detail/pipeline_planner.hpp"
#include "offroad/compose/pipeline_params.hpp"
#include "offroad/core/error.hpp"
#include "offroad/core/grid_view.hpp"
#include "offroad/core/pose2.hpp"
#include "offroad/estimation/planar_fusion.hpp"
#include "offroad/planning/arc_segment_sampler.hpp"
#include "offroad/planning/pure_pursuit.hpp"

namespace offroad {
namespace detail {

/// When A* runs: at once when asked (a new goal, a cleared map, a path a new map made lethal:
/// `on_demand`), else on its own astar_rate_hz grid.
struct PipelineReplanRule {
  bool requested = true;   ///< the next chance to plan plans
  bool on_demand = false;  ///< ... because a new map put a lethal cell on the path
  double next_plan_t = -std::numeric_limits<double>::infinity();

  bool grid_due(double t_s) const { return t_s + kPipelineTimeEps >= next_plan_t; }
};

/// The mapping side's state: whether there is a map, how many scans it holds, and when to plan.
/// One per pipeline, on the thread that maps (Pipeline: the caller's; ThreadedPipeline: its own).
struct PipelineMappingSide {
  bool has_map = false;            ///< a scan with data was mapped since construction / clear()
  std::uint64_t map_sequence = 0;  ///< scans handed to the mapper since construction
  PipelineReplanRule replan;
};

/// A scan's placement, computed on the caller's thread from the EKF (PipelineCore::place_scan()).
struct PipelineScanPlacement {
  PipelinePose pose;                                                    ///< at the scan time, in both frames
  Eigen::Isometry3f world_from_sensor = Eigen::Isometry3f::Identity();  ///< in the map's frame
};

}  // namespace detail

/// The shared core of Pipeline and ThreadedPipeline (see the file comment). `Mapper` needs
/// `update(points, const Eigen::Isometry3f& sensor_to_world)`, `cost_view()` (a CostView placed in
/// the same frame) and `clear()`. `N` is the tracker's maximum horizon in control steps.
template <typename Mapper, int N>
class PipelineCore {
 public:
  using Tracker = DiffDriveTracker<double, N>;

  // The last sampler result is referenced by pointer into the sampler: not copyable.
  PipelineCore(const PipelineCore&) = delete;
  PipelineCore& operator=(const PipelineCore&) = delete;

  const PipelineParams& params() const { return params_; }
  /// The EKF: feed it odometry, IMU, heading and GPS directly (PlanarFusion::add_*), and reset()
  /// it once with the initial pose before the first scan. On the caller's thread only.
  PlanarFusion& fusion() { return fusion_; }
  const PlanarFusion& fusion() const { return fusion_; }
  const ArcSegmentSampler& sampler() const { return follower_.sampler(); }
  const Tracker& tracker() const { return follower_.tracker(); }
  /// The goal as given to set_goal() (world frame; nullopt before).
  const std::optional<Eigen::Vector2d>& goal() const { return goal_; }

  /// The plan the controller follows (map frame); `valid` is false when there is none.
  const PipelinePath& path() const { return *shown_.path; }
  /// What the last cycles did (see PipelineTelemetry; its views are valid until the next call).
  PipelineTelemetry telemetry() const {
    PipelineTelemetry t;
    t.pose = now_.local;
    t.world_pose = now_.world;
    t.world_from_local = now_.world_from_local;
    t.local_goal = local_goal_;
    t.sampler_result = follower_.sampler_result();
    t.reference_valid = follower_.reference_valid();
    t.reference_start_s = follower_.reference_start_s();
    t.reference = PipelineSpan<Pose2d>(follower_.reference());
    t.first_path = PipelineSpan<Eigen::Vector2d>(*shown_.first_path);
    t.last_search = *shown_.last_search;
    t.times = times_;
    t.counters = counters_;
    return t;
  }

 protected:
  /// The plans path() and telemetry() read: the planner's, or a snapshot's copy of them.
  struct ShownPlans {
    const PipelinePath* path = nullptr;
    const std::vector<Eigen::Vector2d>* first_path = nullptr;
    const PipelineSearchStats* last_search = nullptr;
  };

  /// Builds the mapper in place from `mapper_args`, then every component for params (throws
  /// InvalidParameter).
  template <typename... MapperArgs>
  PipelineCore(const PipelineParams& params, std::in_place_t, MapperArgs&&... mapper_args)
      : params_(checked(params)),
        mapper_(std::forward<MapperArgs>(mapper_args)...),
        planner_(params_, mapper_.cost_view()),
        follower_(params_),
        fusion_(params_.fusion),
        frames_(params_.map_frame) {
    show_plans(planner_.path(), planner_.first_path(), planner_.last_search());
  }
  ~PipelineCore() = default;

  void show_plans(const PipelinePath& path, const std::vector<Eigen::Vector2d>& first_path,
                  const PipelineSearchStats& last_search) {
    shown_ = ShownPlans{&path, &first_path, &last_search};
  }

  /// Validates and stores the goal (world frame).
  void store_goal(const Eigen::Vector2d& goal_xy) {
    require(goal_xy.allFinite(), "goal_xy", "must be finite");
    goal_ = goal_xy;
  }

  /// The rate gate and the pose of a scan at t_s: false (counted in scans_skipped) when the scan
  /// is too soon after the previous one, or the EKF cannot place it. The pose is the EKF's at t_s
  /// in the map's frame, roll and pitch from the IMU passthrough and the caller's base height (the
  /// planar filter has no z), then the lidar mount.
  bool place_scan(double t_s, double base_z_m, detail::PipelineScanPlacement& out) {
    if (!fusion_.initialized() || !std::isfinite(t_s) || t_s + detail::kPipelineTimeEps < next_map_t_) {
      ++counters_.scans_skipped;
      return false;
    }
    next_map_t_ = detail::pipeline_advance(next_map_t_, t_s, 1.0 / params_.mapping_rate_hz);
    out.pose = frames_.at(fusion_, t_s);
    const Pose2d& p = out.pose.local;
    const Eigen::Isometry3d world_from_base =
        PlanarFusion::pose3(p.x, p.y, base_z_m, fusion_.roll(), fusion_.pitch(), p.yaw);
    out.world_from_sensor = (world_from_base * params_.base_from_sensor).template cast<float>();
    return true;
  }

  /// Maps one placed scan, then the on-demand half of the re-plan rule: a lethal cell within
  /// invalidation_check_m of the path ahead of `pose` asks for A* at once. A scan without data
  /// leaves the map as it was: no map yet stays no map (the first map is placed by the first scan
  /// with data). `check_unchanged_map`: whether the check also runs after such a scan (the
  /// threaded pipeline's rule: the check window moves with the scan pose even when the map does not).
  template <typename Points>
  bool map_scan(const Points& points, const Eigen::Isometry3f& world_from_sensor, const Pose2d& pose,
                bool check_unchanged_map, detail::PipelineMappingSide& side, PipelineCounters& counters) {
    const bool updated = detail::pipeline_map_scan(mapper_, points, world_from_sensor);
    side.has_map = side.has_map || updated;
    ++side.map_sequence;
    ++counters.scans_mapped;
    if (!updated) ++counters.scans_without_data;
    if ((updated || check_unchanged_map) && planner_.has_path() && planner_.invalidated(mapper_.cost_view(), pose)) {
      side.replan.requested = true;
      side.replan.on_demand = true;
    }
    return updated;
  }

  /// A* now, from `start` towards the world goal moved into the map's frame by `world_from_local`
  /// (both of time t_s), and the astar_rate_hz grid advanced from t_s.
  void plan(const Pose2d& start, const Eigen::Vector2d& world_goal, const Pose2d& world_from_local, double t_s,
            detail::PipelineMappingSide& side, PipelineCounters& counters, PipelineStageTimes& times) {
    const auto t0 = detail::PipelineClock::now();
    detail::PipelineReplanRule& rule = side.replan;
    rule.next_plan_t = detail::pipeline_advance(rule.next_plan_t, t_s, 1.0 / params_.astar_rate_hz);
    const bool on_demand = rule.on_demand;
    if (on_demand) ++counters.replans_on_demand;
    rule.requested = false;
    rule.on_demand = false;
    const Eigen::Vector2d goal = transform_point(inverse(world_from_local), world_goal);
    planner_.plan(mapper_.cost_view(), start, goal, world_from_local, t_s, on_demand, counters);
    times.plan_ms = detail::pipeline_ms_since(t0);
  }

  /// The planning side's part of set_goal(): the next path is the "first path", planned at once.
  void plan_for_new_goal(detail::PipelineMappingSide& side) {
    planner_.reset_first_path();
    side.replan.requested = true;
  }
  /// The mapping side's part of clear(): no map, no path, a re-plan on the next map.
  void clear_map(detail::PipelineMappingSide& side) {
    mapper_.clear();
    side.has_map = false;
    planner_.forget_path();
    side.replan.requested = true;
  }
  /// The control side's part of clear(): no reference; the odometry frame is anchored on the
  /// world estimate again at the next scan or step.
  void clear_control() {
    follower_.clear();
    frames_.reset();
  }

  /// The checks every step() starts with, then the pose at t_s (and the goal in the map's frame);
  /// false, with `cmd` the zero command of the reason, when there is nothing to follow yet.
  bool begin_step(PipelineCommand& cmd, double t_s, bool map_ready) {
    if (!goal_) {
      follower_.stop(cmd, PipelineStatus::kNoGoal);
      return false;
    }
    if (!map_ready || !fusion_.initialized() || !std::isfinite(t_s)) {
      follower_.stop(cmd, PipelineStatus::kWaitingForMap);
      return false;
    }
    return begin_step_at(cmd, frames_.at(fusion_, t_s));
  }
  /// begin_step() from a pose the caller knows (OpenLoopPipeline: a recorded one); the goal is set.
  bool begin_step_at(PipelineCommand& cmd, const detail::PipelinePose& pose) {
    now_ = pose;
    local_goal_ = now_.to_local(*goal_);
    if (now_.within(*goal_, params_.goal_tolerance_m)) {
      follower_.stop(cmd, PipelineStatus::kArrived);
      return false;
    }
    return true;
  }
  /// The command at t_s following `path` on `costs` from the pose begin_step() took.
  PipelineCommand& follow(PipelineCommand& cmd, const CostView& costs, const PipelinePath& path, double t_s) {
    if (!path.valid) return follower_.stop(cmd, PipelineStatus::kStopped);
    return follower_.follow(cmd, costs, PathView(path.result.points), now_.local, local_goal_, t_s, counters_, times_);
  }
  PipelineCommand& stop(PipelineCommand& cmd, PipelineStatus status) { return follower_.stop(cmd, status); }

  /// The last step()'s pose in both frames.
  const detail::PipelinePose& now() const { return now_; }

  PipelineParams params_;
  Mapper mapper_;
  detail::PipelinePlanner planner_;
  detail::PipelineFollower<N> follower_;
  PlanarFusion fusion_;
  detail::PipelineFrames frames_;
  std::optional<Eigen::Vector2d> goal_;  // world frame
  PipelineStageTimes times_;
  PipelineCounters counters_;

 private:
  static const PipelineParams& checked(const PipelineParams& p) {
    p.validate();
    return p;
  }

  ShownPlans shown_;
  detail::PipelinePose now_;
  Eigen::Vector2d local_goal_ = Eigen::Vector2d::Zero();
  double next_map_t_ = -std::numeric_limits<double>::infinity();
};

}  // namespace offroad
