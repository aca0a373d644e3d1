#pragma once
/// \file
/// The values `Pipeline` and `ThreadedPipeline` take and give back: their settings
/// (PipelineParams), the command of one step (PipelineCommand), the plan they follow
/// (PipelinePath) and the read-back of what the last cycles did (PipelineTelemetry). Both
/// pipelines use exactly these types, so a tool written against one reads the other.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "offroad/control/diff_drive_tracker.hpp"
#include "offroad/core/error.hpp"
#include "offroad/core/pose2.hpp"
#include "offroad/estimation/planar_fusion.hpp"
#include "offroad/planning/arc_segment_sampler.hpp"
#include "offroad/planning/astar_grid.hpp"

namespace offroad {

/// What turns the plan into commands.
enum class PipelineController : std::uint8_t {
  kSampler,      ///< the paper: arc-segment sampler at sampler_rate_hz, iLQR tracking at control_rate_hz
  kPurePursuit,  ///< the paper's baseline: pure pursuit of the A* path (lookahead T * V_max)
};

/// The frame the map, the A* path, the sampler's trajectories and the tracker's reference live in.
enum class PipelineMapFrame : std::uint8_t {
  /// A smooth local frame (REP-105's `odom`, see OdometryFrame): the EKF's speed and yaw rate
  /// integrated, so a GPS correction moves the goal (given in the world) instead of moving the
  /// vehicle against the map it has built. The default.
  kOdometry,
  /// The EKF's world estimate itself, jumps included (for perfect localization, or a map shared
  /// with other world-frame consumers).
  kWorld,
};

/// What the last step() did.
enum class PipelineStatus : std::uint8_t {
  kNoGoal,         ///< set_goal() was never called: zero command
  kWaitingForMap,  ///< no scan mapped yet (or the EKF is not initialised): zero command
  kDriving,        ///< following a trajectory at the nominal speed
  kSlowed,         ///< every trajectory at the nominal speed was lethal: following a slower one
  kStopped,        ///< no feasible trajectory (or no path): zero command
  kArrived,        ///< within goal_tolerance_m of the goal: zero command
};

inline const char* to_string(PipelineStatus status) {
  switch (status) {
    case PipelineStatus::kNoGoal:
      return "no_goal";
    case PipelineStatus::kWaitingForMap:
      return "waiting_for_map";
    case PipelineStatus::kDriving:
      return "driving";
    case PipelineStatus::kSlowed:
      return "slowed";
    case PipelineStatus::kStopped:
      return "stopped";
    case PipelineStatus::kArrived:
      return "arrived";
  }
  return "unknown";
}

/// Settings of the composed loop; each component keeps its own Params.
struct PipelineParams {
  /// Rates (Hz). Scans closer together than 1 / mapping_rate_hz are skipped (counted); A* runs
  /// at astar_rate_hz and also on demand when a new map puts a lethal cell on the current path;
  /// the sampler runs at sampler_rate_hz; step() is expected at control_rate_hz, which also sets
  /// the tracker's step (tracker.vehicle.dt_s is overwritten with 1 / control_rate_hz).
  double mapping_rate_hz = 10.0;
  double astar_rate_hz = 5.0;
  double sampler_rate_hz = 30.0;
  double control_rate_hz = 30.0;
  /// Nominal driving speed, m/s (the sampler's speed; <= sampler.max_speed_mps).
  double speed_mps = 3.0;
  /// Distance from the estimated position to the goal at which the vehicle has arrived, m.
  double goal_tolerance_m = 1.5;
  /// Path length ahead of the vehicle checked for lethal cells after every map update, m
  /// (0: the whole path). A lethal cell there triggers an immediate A* re-plan.
  double invalidation_check_m = 20.0;
  /// Approach: within speed_mps * horizon of the goal the sampler's speed drops to
  /// distance / horizon (not below approach_min_speed_mps), so its constant-speed trajectories end
  /// at the goal instead of overshooting it by up to v * T.
  bool slow_at_goal = true;
  double approach_min_speed_mps = 0.6;
  /// A* hysteresis: a periodic re-plan replaces a still-valid path to (nearly, 2 m) the same end
  /// only when it is cheaper by this fraction (the old path's remaining cost re-evaluated on the
  /// new map, plus the cheapest cost of reaching the new end from its end). Stops the plan
  /// flipping between two near-equal ways round an obstacle at 5 Hz. 0 disables it.
  double replan_hysteresis = 0.15;
  /// When every trajectory is lethal, the sampler is re-run at its suggested lower speed up to
  /// this many times before the pipeline stops.
  int slow_down_attempts = 2;
  PipelineController controller = PipelineController::kSampler;
  PipelineMapFrame map_frame = PipelineMapFrame::kOdometry;
  /// Lidar in the base frame (base_footprint: ground point under the vehicle centre).
  Eigen::Isometry3d base_from_sensor = Eigen::Isometry3d::Identity();
  AStarGridParams astar;
  ArcSegmentSamplerParams sampler;
  DiffDriveTrackerParams tracker;
  PlanarFusionParams fusion;

  void validate() const {
    const auto rate = [](double hz) { return std::isfinite(hz) && hz > 0.0; };
    require(rate(mapping_rate_hz), "mapping_rate_hz", "must be finite and > 0");
    require(rate(astar_rate_hz), "astar_rate_hz", "must be finite and > 0");
    require(rate(sampler_rate_hz), "sampler_rate_hz", "must be finite and > 0");
    require(rate(control_rate_hz), "control_rate_hz", "must be finite and > 0");
    require(std::isfinite(speed_mps) && speed_mps > 0.0 && speed_mps <= sampler.max_speed_mps, "speed_mps",
            "must be in (0, sampler.max_speed_mps]");
    require(std::isfinite(goal_tolerance_m) && goal_tolerance_m > 0.0, "goal_tolerance_m", "must be finite and > 0");
    require(std::isfinite(invalidation_check_m) && invalidation_check_m >= 0.0, "invalidation_check_m",
            "must be finite and >= 0 (0: the whole path)");
    require(
        std::isfinite(approach_min_speed_mps) && approach_min_speed_mps > 0.0 && approach_min_speed_mps <= speed_mps,
        "approach_min_speed_mps", "must be in (0, speed_mps]");
    require(std::isfinite(replan_hysteresis) && replan_hysteresis >= 0.0 && replan_hysteresis < 1.0,
            "replan_hysteresis", "must be in [0, 1)");
    require(slow_down_attempts >= 0, "slow_down_attempts", "must be >= 0");
    require(controller == PipelineController::kSampler || controller == PipelineController::kPurePursuit, "controller",
            "unknown value");
    require(map_frame == PipelineMapFrame::kOdometry || map_frame == PipelineMapFrame::kWorld, "map_frame",
            "unknown value");
    require(base_from_sensor.matrix().allFinite(), "base_from_sensor", "must be finite");
    astar.validate();
    sampler.validate();
    tracker.validate();
    fusion.validate();
  }
};

/// The command of one step() and why.
struct PipelineCommand {
  double speed_mps = 0.0;
  double yaw_rate_radps = 0.0;
  PipelineStatus status = PipelineStatus::kNoGoal;
  /// Which stages ran in this step.
  bool planned = false;
  bool sampled = false;
};

/// Wall-clock time of each stage's last run and counters (for the tool's p50 / max lines).
struct PipelineStageTimes {
  double map_ms = 0.0;
  double plan_ms = 0.0;
  double sample_ms = 0.0;
  double control_ms = 0.0;
};

struct PipelineCounters {
  std::uint64_t scans_mapped = 0;        ///< scans handed to the mapper
  std::uint64_t scans_without_data = 0;  ///< of those, scans the mapper reported as changing nothing
  std::uint64_t scans_skipped = 0;       ///< faster than mapping_rate_hz, or no pose yet
  std::uint64_t plans = 0;
  std::uint64_t replans_on_demand = 0;  ///< A* runs triggered by a lethal cell on the path
  std::uint64_t plans_budget_exhausted = 0;
  std::uint64_t plans_kept = 0;  ///< periodic re-plans not taken (replan_hysteresis)
  std::uint64_t samples = 0;
  std::uint64_t samples_slowed = 0;
  std::uint64_t samples_infeasible = 0;
  std::uint64_t controls = 0;
  std::uint64_t tracker_fallbacks = 0;
};

/// The A* plan a pipeline follows. Every field describes the same plan: when a periodic re-plan
/// is not taken (replan_hysteresis, counters.plans_kept) the plan followed, and so this whole
/// value, stays the previous one.
struct PipelinePath {
  /// True when `result` holds a path with at least one point (what the controller follows).
  bool valid = false;
  /// The search that made the plan; `result.points` (map frame) is what the sampler and pure
  /// pursuit follow.
  AStarResult result;
  /// When, from where and towards what it was planned: the time (the step's in Pipeline, the
  /// newest scan's in ThreadedPipeline), the start pose and the goal in the map's frame, and the
  /// map frame's world_from_local at that time (PipelineMapFrame).
  double planned_at_s = 0.0;
  Pose2d start;
  Eigen::Vector2d goal = Eigen::Vector2d::Zero();
  Pose2d world_from_local;
};

/// What the newest A* search found, taken or not (PipelinePath::result is the one followed).
struct PipelineSearchStats {
  AStarStatus status = AStarStatus::kNoPath;
  std::size_t expansions = 0;  ///< cells the search closed
};

/// Read-only view of a pipeline's buffer (begin/end, size, front/back). It points into the
/// pipeline: valid until the next call that changes the pipeline.
template <typename T>
class PipelineSpan {
 public:
  PipelineSpan() = default;
  explicit PipelineSpan(const std::vector<T>& values) : data_(values.data()), size_(values.size()) {}

  const T* begin() const { return data_; }
  const T* end() const { return data_ + size_; }
  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  const T& operator[](std::size_t i) const { return data_[i]; }
  const T& front() const { return data_[0]; }
  const T& back() const { return data_[size_ - 1]; }

 private:
  const T* data_ = nullptr;
  std::size_t size_ = 0;
};

/// What the last cycles did, for tools, plots and tests (Pipeline::telemetry()). Poses and
/// points are in the map's frame (PipelineMapFrame) unless named world; the spans and the sampler
/// result point into the pipeline (valid until its next call that changes it).
struct PipelineTelemetry {
  /// The pose estimate the last step() used, in the map's frame and in the world, and the
  /// transform between them (world = compose(world_from_local, pose); identity for kWorld).
  Pose2d pose;
  Pose2d world_pose;
  Pose2d world_from_local;
  /// The goal in the map's frame at the last step() (Pipeline::goal() is in the world).
  Eigen::Vector2d local_goal = Eigen::Vector2d::Zero();
  /// The last sampler result; nullptr before the sampler first ran.
  const ArcSamplerResult* sampler_result = nullptr;
  /// The reference the tracker follows (a pose every control step from reference_start_s); its
  /// poses are meaningful only while reference_valid.
  bool reference_valid = false;
  double reference_start_s = 0.0;
  PipelineSpan<Pose2d> reference;
  /// The first A* path after set_goal() (the paper's "initial plan"); empty until there is one.
  PipelineSpan<Eigen::Vector2d> first_path;
  /// The newest A* search, also when the hysteresis kept the previous plan.
  PipelineSearchStats last_search;
  PipelineStageTimes times;
  PipelineCounters counters;
};

}  // namespace offroad
