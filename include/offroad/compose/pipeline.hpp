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
/// allocated at construction or on first use, so a cycle allocates nothing after warm-up.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <type_traits>
#include <utility>
#include <vector>

#include "offroad/control/diff_drive_tracker.hpp"
#include "offroad/core/error.hpp"
#include "offroad/core/grid_geometry.hpp"
#include "offroad/core/grid_view.hpp"
#include "offroad/core/pose2.hpp"
#include "offroad/estimation/odometry_frame.hpp"
#include "offroad/estimation/planar_fusion.hpp"
#include "offroad/planning/arc_segment_sampler.hpp"
#include "offroad/planning/astar_grid.hpp"
#include "offroad/planning/pure_pursuit.hpp"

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

/// The planning half of a pipeline: A* towards the goal on a cost map, the hysteresis that keeps
/// a still-valid path, and the check that a new map invalidates the path. Owned by Pipeline (one
/// thread) or by ThreadedPipeline's mapping thread; the owner decides when to plan.
class PipelinePlanner {
 public:
  /// `costs`: the mapper's cost view, whose size bounds the paths (see longest_path()).
  PipelinePlanner(const PipelineParams& params, const CostView& costs) : params_(params), astar_(params_.astar) {
    const std::size_t longest = longest_path(params_, costs);
    result_.cells.reserve(longest);
    result_.points.reserve(longest);
    if (params_.astar.shortcut) result_.shortcut.reserve(longest);
    first_path_.reserve(longest);
    previous_path_.reserve(longest);
  }

  /// An A* path is a chain of expanded cells plus its two ends, so max_expansions + 2 bounds its
  /// length (the map's cell count does without a budget). Reserving that much at construction
  /// means no later, longer path allocates: with a fixed 4096 the soak saw 4-5 kB growths minutes
  /// into a run, and the swap with previous_path_ passed the smaller capacity around.
  static std::size_t longest_path(const PipelineParams& params, const CostView& costs) {
    const GridGeometry& g = costs.geometry();
    const std::size_t map_cells = static_cast<std::size_t>(g.width) * static_cast<std::size_t>(g.height);
    return params.astar.max_expansions > 0 ? std::min(params.astar.max_expansions + 2, map_cells) : map_cells;
  }

  const AStarGrid& astar() const { return astar_; }
  const AStarResult& result() const { return result_; }
  bool has_path() const { return has_path_; }
  const std::vector<Eigen::Vector2d>& first_path() const { return first_path_; }

  /// A new goal: the next path becomes the "first path".
  void reset_first_path() {
    first_path_.clear();
    have_first_path_ = false;
  }
  void forget_path() { has_path_ = false; }

  /// True when the next invalidation_check_m of the path (from its point nearest `pose`) cross a
  /// lethal cell of `costs`.
  bool invalidated(const CostView& costs, const Pose2d& pose) const {
    const GridGeometry& g = costs.geometry();
    const auto& pts = result_.points;
    if (pts.empty()) return true;
    // From the path point nearest the vehicle, forward over invalidation_check_m.
    std::size_t nearest = 0;
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < pts.size(); ++i) {
      const double d = (pts[i] - Eigen::Vector2d(pose.x, pose.y)).squaredNorm();
      if (d < best) {
        best = d;
        nearest = i;
      }
    }
    const double limit =
        params_.invalidation_check_m > 0.0 ? params_.invalidation_check_m : std::numeric_limits<double>::infinity();
    double along = 0.0;
    for (std::size_t i = nearest; i < pts.size(); ++i) {
      if (i > nearest) along += (pts[i] - pts[i - 1]).norm();
      if (along > limit) break;
      const Eigen::Vector2i c = g.cell_of(pts[i].x(), pts[i].y());
      if (g.contains(c.x(), c.y()) && is_lethal(costs(c.x(), c.y()))) return true;
    }
    return false;
  }

  /// A* from `pose` to `goal` on `costs`; a periodic (not `on_demand`) re-plan keeps the old path
  /// unless the new one is cheaper by replan_hysteresis.
  void plan(const CostView& costs, const Pose2d& pose, const Eigen::Vector2d& goal, bool on_demand,
            PipelineCounters& counters) {
    const bool had_path = has_path_ && !on_demand && params_.replan_hysteresis > 0.0;
    if (had_path) previous_path_.assign(result_.points.begin(), result_.points.end());
    astar_.plan_world(costs, Eigen::Vector2d(pose.x, pose.y), goal, result_);
    has_path_ = result_.has_path() && !result_.points.empty();
    if (result_.status == AStarStatus::kBudgetExhausted) ++counters.plans_budget_exhausted;
    // Only two ways to (nearly) the same end are comparable: when the ends differ (the search
    // reached farther, or the old end was a fallback), the new path is always taken.
    if (has_path_ && had_path && !previous_path_.empty() &&
        (previous_path_.back() - result_.points.back()).norm() <= kKeepEndToleranceM) {
      const double old_cost = remaining_cost(costs, pose, previous_path_, result_.points.back());
      if (old_cost < std::numeric_limits<double>::infinity() &&
          result_.cost > (1.0 - params_.replan_hysteresis) * old_cost) {
        result_.points.swap(previous_path_);  // keep following the old way
        ++counters.plans_kept;
      }
    }
    if (has_path_ && !have_first_path_) {
      first_path_.assign(result_.points.begin(), result_.points.end());
      have_first_path_ = true;
    }
    ++counters.plans;
  }

 private:
  /// Hysteresis applies only between paths whose ends lie within this distance, and only while
  /// the vehicle is within it of the old path.
  static constexpr double kKeepEndToleranceM = 2.0;

  /// Cost (A*'s edge cost) of `path` from its point nearest the vehicle to its end on the current
  /// map, plus the cheapest possible cost from its end to `new_end`; +inf when it crosses a lethal
  /// cell inside the map.
  double remaining_cost(const CostView& costs, const Pose2d& pose, const std::vector<Eigen::Vector2d>& path,
                        const Eigen::Vector2d& new_end) const {
    const GridGeometry& g = costs.geometry();
    const AStarGridParams& a = params_.astar;
    std::size_t nearest = 0;
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < path.size(); ++i) {
      const double d = (path[i] - Eigen::Vector2d(pose.x, pose.y)).squaredNorm();
      if (d < best) {
        best = d;
        nearest = i;
      }
    }
    if (best > kKeepEndToleranceM * kKeepEndToleranceM) return std::numeric_limits<double>::infinity();
    const auto cell_cost = [&](const Eigen::Vector2d& p) {
      const Eigen::Vector2i c = g.cell_of(p.x(), p.y());
      const double v = g.contains(c.x(), c.y()) ? static_cast<double>(costs(c.x(), c.y())) : a.min_cell_cost;
      return std::max(v, a.min_cell_cost);
    };
    double total = 0.0;
    double previous = cell_cost(path[nearest]);
    if (!(previous < std::numeric_limits<double>::infinity())) return previous;
    for (std::size_t i = nearest + 1; i < path.size(); ++i) {
      const double c = cell_cost(path[i]);
      if (!(c < std::numeric_limits<double>::infinity())) return std::numeric_limits<double>::infinity();
      total += (path[i] - path[i - 1]).norm() * (a.distance_weight + a.cost_weight * 0.5 * (c + previous));
      previous = c;
    }
    total += (new_end - path.back()).norm() * (a.distance_weight + a.cost_weight * a.min_cell_cost);
    return total;
  }

  PipelineParams params_;
  AStarGrid astar_;
  AStarResult result_;
  std::vector<Eigen::Vector2d> first_path_;
  std::vector<Eigen::Vector2d> previous_path_;
  bool has_path_ = false;
  bool have_first_path_ = false;
};

/// The control half of a pipeline: the sampler (at its rate, with the approach speed and the
/// slow-down attempts) and the iLQR tracker, or pure pursuit; turns a cost map, a path and a pose
/// into a command. Owned by Pipeline (one thread) or by ThreadedPipeline's caller thread.
template <int N>
class PipelineFollower {
 public:
  using Tracker = DiffDriveTracker<double, N>;

  explicit PipelineFollower(const PipelineParams& params)
      : params_(params),
        sampler_(sampler_params(params_)),
        pursuit_(pursuit_params(params_)),
        tracker_(tracker_params(params_)) {
    const auto steps = static_cast<std::size_t>(std::ceil(params_.sampler.horizon_s * params_.control_rate_hz)) + 2;
    timed_.reserve(steps);
    ref_poses_.reserve(steps);
    ref_controls_.reserve(steps);
  }
  // The last sampler result is referenced by pointer into sampler_: not copyable.
  PipelineFollower(const PipelineFollower&) = delete;
  PipelineFollower& operator=(const PipelineFollower&) = delete;

  const ArcSegmentSampler& sampler() const { return sampler_; }
  const Tracker& tracker() const { return tracker_; }
  const ArcSamplerResult& sampler_result() const { return *sampler_result_; }
  bool has_sampler_result() const { return sampler_result_ != nullptr; }
  const std::vector<Pose2d>& reference() const { return ref_poses_; }
  bool reference_valid() const { return reference_valid_; }
  double reference_start_s() const { return reference_t0_; }

  /// Zero command with `status`.
  PipelineCommand& stop(PipelineCommand& cmd, PipelineStatus status) {
    cmd.speed_mps = 0.0;
    cmd.yaw_rate_radps = 0.0;
    cmd.status = status;
    // The next trajectory starts from standstill as far as the rate limits are concerned.
    if (status != PipelineStatus::kWaitingForMap && status != PipelineStatus::kNoGoal) tracker_.reset();
    return cmd;
  }

  /// Forgets the reference (Pipeline::clear()).
  void clear() {
    reference_valid_ = false;
    tracker_.reset();
  }

  /// The command at t_s following `path` (non-empty) on `costs` from `pose` towards `goal`: pure
  /// pursuit, or the sampler when due and the tracker.
  PipelineCommand& follow(PipelineCommand& cmd, const CostView& costs, PathView path, const Pose2d& pose,
                          const Eigen::Vector2d& goal, double t_s, PipelineCounters& counters,
                          PipelineStageTimes& times) {
    if (params_.controller == PipelineController::kPurePursuit) {
      const auto t0 = PipelineClock::now();
      const std::optional<PurePursuitCommand> pp = pursuit_.command(pose, path, params_.speed_mps);
      times.control_ms = pipeline_ms_since(t0);
      ++counters.controls;
      if (!pp) return stop(cmd, PipelineStatus::kStopped);
      cmd.speed_mps = pp->v_mps;
      cmd.yaw_rate_radps = pp->omega_rps;
      cmd.status = PipelineStatus::kDriving;
      return cmd;
    }

    if (t_s + kPipelineTimeEps >= next_sample_t_) {
      next_sample_t_ = pipeline_advance(next_sample_t_, t_s, 1.0 / params_.sampler_rate_hz);
      sample(costs, path, pose, goal, t_s, counters, times);
      cmd.sampled = true;
    }
    if (!reference_valid_) return stop(cmd, PipelineStatus::kStopped);

    const auto t0 = PipelineClock::now();
    const TrackerCommand<double> tc = tracker_.command(pose, ref_poses_, ref_controls_, t_s - reference_t0_);
    times.control_ms = pipeline_ms_since(t0);
    ++counters.controls;
    if (tc.fallback()) ++counters.tracker_fallbacks;
    cmd.speed_mps = tc.speed_mps;
    cmd.yaw_rate_radps = tc.yaw_rate_radps;
    cmd.status = slowed_ ? PipelineStatus::kSlowed : PipelineStatus::kDriving;
    return cmd;
  }

 private:
  static ArcSegmentSamplerParams sampler_params(const PipelineParams& p) {
    ArcSegmentSamplerParams s = p.sampler;
    s.speed_mps = p.speed_mps;
    return s;
  }
  static PurePursuitParams pursuit_params(const PipelineParams& p) {
    PurePursuitParams pp;
    pp.lookahead_m = p.sampler.effective_lookahead_m();
    pp.max_omega_rps = p.sampler.max_omega_rps;
    return pp;
  }
  static DiffDriveTrackerParams tracker_params(const PipelineParams& p) {
    DiffDriveTrackerParams t = p.tracker;
    t.vehicle.dt_s = 1.0 / p.control_rate_hz;
    t.validate();
    return t;
  }

  void sample(const CostView& costs, PathView path, const Pose2d& pose, const Eigen::Vector2d& goal, double t_s,
              PipelineCounters& counters, PipelineStageTimes& times) {
    const auto t0 = PipelineClock::now();
    ++counters.samples;
    // Speed for this cycle: nominal, or lower near the goal (see slow_at_goal).
    double speed = params_.speed_mps;
    if (params_.slow_at_goal) {
      const double d = (Eigen::Vector2d(pose.x, pose.y) - goal).norm();
      speed = std::clamp(d / params_.sampler.horizon_s, params_.approach_min_speed_mps, params_.speed_mps);
    }
    // Re-building the set costs ~50 us: only for a change of more than 5 %.
    if (std::abs(sampler_.speed_mps() - speed) > 0.05 * speed) sampler_.set_speed(speed);
    const ArcSamplerResult* r = &sampler_.evaluate(costs, pose, path);
    slowed_ = false;
    for (int attempt = 0; attempt < params_.slow_down_attempts && !r->ok() && r->advice == SpeedAdvice::kSlowDown;
         ++attempt) {
      sampler_.set_speed(std::min(r->suggested_speed_mps, params_.sampler.max_speed_mps));
      r = &sampler_.evaluate(costs, pose, path);
      slowed_ = true;
    }
    // Last resort before stopping: the slowest trajectories (tightest turns, shortest reach). The
    // sampler's advice extrapolates from the straight-ahead free length, which says "stop" in
    // front of an obstacle even when a slow turn away from it is free.
    if (!r->ok() && r->status == ArcSamplerStatus::kAllLethal && params_.slow_down_attempts > 0) {
      const double slowest = std::max(params_.sampler.min_speed_mps, 0.1 * params_.speed_mps);
      if (std::abs(sampler_.speed_mps() - slowest) > 1e-9) {
        sampler_.set_speed(slowest);
        r = &sampler_.evaluate(costs, pose, path);
        slowed_ = true;
      }
    }
    sampler_result_ = r;
    if (r->ok()) {
      if (slowed_) ++counters.samples_slowed;
      sampler_.sample(r->best.index, pose, 1.0 / params_.control_rate_hz, timed_);
      ref_poses_.clear();
      ref_controls_.clear();
      for (const TimedPose& tp : timed_) {
        ref_poses_.push_back(tp.pose);
        ref_controls_.emplace_back(tp.v_mps, tp.omega_rps);
      }
      reference_t0_ = t_s;
      reference_valid_ = true;
    } else {
      ++counters.samples_infeasible;
      reference_valid_ = false;
    }
    times.sample_ms = pipeline_ms_since(t0);
  }

  PipelineParams params_;
  ArcSegmentSampler sampler_;
  PurePursuit pursuit_;
  Tracker tracker_;
  const ArcSamplerResult* sampler_result_ = nullptr;
  std::vector<TimedPose> timed_;
  std::vector<Pose2d> ref_poses_;
  std::vector<Eigen::Vector2d> ref_controls_;
  double reference_t0_ = 0.0;
  double next_sample_t_ = -std::numeric_limits<double>::infinity();
  bool reference_valid_ = false;
  bool slowed_ = false;
};

}  // namespace detail

/// The composed pipeline. `Mapper` needs `update(points, const Eigen::Isometry3f& sensor_to_world)`,
/// `cost_view()` (a CostView placed in the same frame) and `clear()`; TerrainMapper is the library's.
/// The frame the mapper sees is PipelineParams::map_frame: by default the odometry frame, which
/// differs from the world by world_from_local().
/// `N` is the tracker's maximum horizon in control steps (90 = 3 s at 30 Hz, the sampler's T).
/// Everything runs on the caller's thread; ThreadedPipeline (threaded_pipeline.hpp) runs the same
/// stages with mapping and A* on a thread of their own.
template <typename Mapper, int N = 90>
class Pipeline {
 public:
  using Tracker = DiffDriveTracker<double, N>;

  explicit Pipeline(const PipelineParams& params = PipelineParams(), Mapper mapper = Mapper())
      : params_(checked(params)),
        mapper_(std::move(mapper)),
        planner_(params_, mapper_.cost_view()),
        follower_(params_),
        fusion_(params_.fusion),
        frames_(params_.map_frame) {}

  /// Builds the mapper in place from `mapper_args` (for mappers that are not movable).
  template <typename... MapperArgs>
  Pipeline(const PipelineParams& params, std::in_place_t, MapperArgs&&... mapper_args)
      : params_(checked(params)),
        mapper_(std::forward<MapperArgs>(mapper_args)...),
        planner_(params_, mapper_.cost_view()),
        follower_(params_),
        fusion_(params_.fusion),
        frames_(params_.map_frame) {}

  // The last sampler result is referenced by pointer into the sampler: not copyable.
  Pipeline(const Pipeline&) = delete;
  Pipeline& operator=(const Pipeline&) = delete;

  const PipelineParams& params() const { return params_; }
  Mapper& mapper() { return mapper_; }
  const Mapper& mapper() const { return mapper_; }
  /// The EKF: feed it odometry, IMU, heading and GPS directly (PlanarFusion::add_*), and reset()
  /// it once with the initial pose before the first scan.
  PlanarFusion& fusion() { return fusion_; }
  const PlanarFusion& fusion() const { return fusion_; }
  const AStarGrid& astar() const { return planner_.astar(); }
  const ArcSegmentSampler& sampler() const { return follower_.sampler(); }
  const Tracker& tracker() const { return follower_.tracker(); }

  /// Sets the goal (world x, y; may lie far outside the map: A* projects it onto the map's
  /// closest cell) and forces a re-plan at the next step(). Each plan moves it into the map's
  /// frame with the world_from_local() of its moment (PipelineMapFrame).
  void set_goal(const Eigen::Vector2d& goal_xy) {
    require(goal_xy.allFinite(), "goal_xy", "must be finite");
    goal_ = goal_xy;
    replan_requested_ = true;
    planner_.reset_first_path();
  }
  const std::optional<Eigen::Vector2d>& goal() const { return goal_; }

  /// One scan (points in the sensor frame at time t_s): placed with the estimated pose at t_s in
  /// the map's frame (PipelineMapFrame: by default the odometry frame), roll and pitch from the
  /// IMU passthrough and the caller's base height (the planar filter has no z). Returns false when
  /// the scan was skipped (too soon after the previous one, or the filter is not initialised).
  template <typename Points>
  bool add_scan(double t_s, const Points& points, double base_z_m = 0.0) {
    if (!fusion_.initialized() || !std::isfinite(t_s) || t_s + kTimeEps < next_map_t_) {
      ++counters_.scans_skipped;
      return false;
    }
    next_map_t_ = detail::pipeline_advance(next_map_t_, t_s, 1.0 / params_.mapping_rate_hz);
    const auto t0 = Clock::now();
    const Pose2d pose = frames_.at(fusion_, t_s).local;
    const Eigen::Isometry3d world_from_base =
        PlanarFusion::pose3(pose.x, pose.y, base_z_m, fusion_.roll(), fusion_.pitch(), pose.yaw);
    const Eigen::Isometry3f world_from_sensor = (world_from_base * params_.base_from_sensor).template cast<float>();
    const bool updated = detail::pipeline_map_scan(mapper_, points, world_from_sensor);
    // A scan without data leaves the map as it was: no map yet stays no map (the first map is
    // placed by the first scan with data), and an unchanged map cannot invalidate the path.
    has_map_ = has_map_ || updated;
    ++counters_.scans_mapped;
    if (!updated) ++counters_.scans_without_data;
    if (updated && planner_.has_path() && planner_.invalidated(mapper_.cost_view(), pose)) {
      replan_requested_ = true;
      replan_on_demand_ = true;
    }
    times_.map_ms = detail::pipeline_ms_since(t0);
    return true;
  }

  /// Runs every stage that is due at time t_s (A*, sampler) and the controller; returns the
  /// command to apply until the next step(). Never throws on the cycle.
  PipelineCommand step(double t_s) {
    PipelineCommand cmd;
    if (!goal_) return follower_.stop(cmd, PipelineStatus::kNoGoal);
    if (!has_map_ || !fusion_.initialized() || !std::isfinite(t_s)) {
      return follower_.stop(cmd, PipelineStatus::kWaitingForMap);
    }
    now_ = frames_.at(fusion_, t_s);
    local_goal_ = now_.to_local(*goal_);
    if (now_.within(*goal_, params_.goal_tolerance_m)) return follower_.stop(cmd, PipelineStatus::kArrived);
    if (replan_requested_ || t_s + kTimeEps >= next_plan_t_) {
      plan(t_s);
      cmd.planned = true;
    }
    if (!planner_.has_path()) return follower_.stop(cmd, PipelineStatus::kStopped);
    return follower_.follow(cmd, mapper_.cost_view(), PathView(planner_.result().points), now_.local, local_goal_, t_s,
                            counters_, times_);
  }

  /// Forgets the map, the path and the reference (the goal and the EKF stay); the odometry frame
  /// is anchored on the world estimate again at the next scan or step.
  void clear() {
    mapper_.clear();
    frames_.reset();
    has_map_ = false;
    planner_.forget_path();
    follower_.clear();
    replan_requested_ = true;
  }

  // ---- what the last cycles did (for tools, plots and tests) ---------------------------------------
  /// Pose estimate used by the last step(), in the map's frame (PipelineMapFrame): the frame of
  /// the map, path(), first_path(), sampler_result() and reference().
  const Pose2d& pose() const { return now_.local; }
  /// The EKF's world estimate at the last step(), and world_from_local at that moment
  /// (world = compose(world_from_local(), local); identity for PipelineMapFrame::kWorld).
  const Pose2d& world_pose() const { return now_.world; }
  const Pose2d& world_from_local() const { return now_.world_from_local; }
  /// The goal in the map's frame at the last step() (goal() is in the world).
  const Eigen::Vector2d& local_goal() const { return local_goal_; }
  /// The last A* result. Its `points` are what the sampler and pure pursuit follow; after a re-plan
  /// that the hysteresis did not take (counters().plans_kept), `points` is the kept old path and the
  /// other fields describe the search that was not taken.
  const AStarResult& path() const { return planner_.result(); }
  bool has_path() const { return planner_.has_path(); }
  /// The first A* path after set_goal() (the paper's "initial plan").
  const std::vector<Eigen::Vector2d>& first_path() const { return planner_.first_path(); }
  /// The last sampler result and the reference the tracker follows (world poses every control step).
  const ArcSamplerResult& sampler_result() const { return follower_.sampler_result(); }
  bool has_sampler_result() const { return follower_.has_sampler_result(); }
  const std::vector<Pose2d>& reference() const { return follower_.reference(); }
  bool reference_valid() const { return follower_.reference_valid(); }
  double reference_start_s() const { return follower_.reference_start_s(); }
  const PipelineStageTimes& times() const { return times_; }
  const PipelineCounters& counters() const { return counters_; }

 private:
  using Clock = detail::PipelineClock;
  static constexpr double kTimeEps = detail::kPipelineTimeEps;

  static const PipelineParams& checked(const PipelineParams& p) {
    p.validate();
    return p;
  }

  void plan(double t_s) {
    const auto t0 = Clock::now();
    next_plan_t_ = detail::pipeline_advance(next_plan_t_, t_s, 1.0 / params_.astar_rate_hz);
    const bool on_demand = replan_on_demand_;
    if (on_demand) ++counters_.replans_on_demand;
    replan_requested_ = false;
    replan_on_demand_ = false;
    planner_.plan(mapper_.cost_view(), now_.local, local_goal_, on_demand, counters_);
    times_.plan_ms = detail::pipeline_ms_since(t0);
  }

  PipelineParams params_;
  Mapper mapper_;
  detail::PipelinePlanner planner_;
  detail::PipelineFollower<N> follower_;
  PlanarFusion fusion_;
  detail::PipelineFrames frames_;

  std::optional<Eigen::Vector2d> goal_;
  detail::PipelinePose now_;  // the last step()'s pose in both frames
  Eigen::Vector2d local_goal_ = Eigen::Vector2d::Zero();
  double next_map_t_ = -std::numeric_limits<double>::infinity();
  double next_plan_t_ = -std::numeric_limits<double>::infinity();
  bool has_map_ = false;
  bool replan_requested_ = true;
  bool replan_on_demand_ = false;
  PipelineStageTimes times_;
  PipelineCounters counters_;
};

}  // namespace offroad
