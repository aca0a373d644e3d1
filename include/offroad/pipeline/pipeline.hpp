#pragma once
/// \file
/// `Pipeline<Mapper, N>`: the paper's whole loop composed from its components — lidar scans into a
/// cost map (any Mapper, e.g. TerrainMapper), A* on it towards a world goal, the arc-segment
/// sampler against a pure-pursuit target on the A* path, iLQR tracking of the chosen trajectory,
/// and the planar EKF for the pose every stage uses. Single-threaded and clocked by the caller:
/// `add_scan()` at the sensor rate, `step(t)` at the control rate; each stage runs when it is due.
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
#include <utility>
#include <vector>

#include "offroad/control/diff_drive_tracker.hpp"
#include "offroad/core/error.hpp"
#include "offroad/core/grid_geometry.hpp"
#include "offroad/core/grid_view.hpp"
#include "offroad/core/pose2.hpp"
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
  std::uint64_t scans_mapped = 0;
  std::uint64_t scans_skipped = 0;  ///< faster than mapping_rate_hz, or no pose yet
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

/// The composed pipeline. `Mapper` needs `update(points, const Eigen::Isometry3f& sensor_to_world)`,
/// `cost_view()` (a CostView in world placement) and `clear()`; TerrainMapper is the library's.
/// `N` is the tracker's maximum horizon in control steps (90 = 3 s at 30 Hz, the sampler's T).
template <typename Mapper, int N = 90>
class Pipeline {
 public:
  using Tracker = DiffDriveTracker<double, N>;

  explicit Pipeline(const PipelineParams& params = PipelineParams(), Mapper mapper = Mapper())
      : params_(checked(params)),
        mapper_(std::move(mapper)),
        astar_(params_.astar),
        sampler_(sampler_params(params_)),
        pursuit_(pursuit_params(params_)),
        tracker_(tracker_params(params_)),
        fusion_(params_.fusion) {
    reserve_buffers();
  }

 private:
  void reserve_buffers() {
    const auto steps = static_cast<std::size_t>(std::ceil(params_.sampler.horizon_s * params_.control_rate_hz)) + 2;
    timed_.reserve(steps);
    ref_poses_.reserve(steps);
    ref_controls_.reserve(steps);
    // An A* path is a chain of expanded cells plus its two ends, so max_expansions + 2 bounds its
    // length (the map's cell count does without a budget). Reserving that much here means no later,
    // longer path allocates: with a fixed 4096 the soak saw 4-5 kB growths minutes into the run,
    // and the swap with previous_path_ passed the smaller capacity around.
    const CostView view = mapper_.cost_view();  // geometry() refers into the view: keep it alive
    const GridGeometry& g = view.geometry();
    const std::size_t map_cells = static_cast<std::size_t>(g.width) * static_cast<std::size_t>(g.height);
    const std::size_t longest =
        params_.astar.max_expansions > 0 ? std::min(params_.astar.max_expansions + 2, map_cells) : map_cells;
    astar_result_.cells.reserve(longest);
    astar_result_.points.reserve(longest);
    if (params_.astar.shortcut) astar_result_.shortcut.reserve(longest);
    first_path_.reserve(longest);
    previous_path_.reserve(longest);
  }

 public:
  /// Builds the mapper in place from `mapper_args` (for mappers that are not movable).
  template <typename... MapperArgs>
  Pipeline(const PipelineParams& params, std::in_place_t, MapperArgs&&... mapper_args)
      : params_(checked(params)),
        mapper_(std::forward<MapperArgs>(mapper_args)...),
        astar_(params_.astar),
        sampler_(sampler_params(params_)),
        pursuit_(pursuit_params(params_)),
        tracker_(tracker_params(params_)),
        fusion_(params_.fusion) {
    reserve_buffers();
  }

  // The last sampler result is referenced by pointer into sampler_: not copyable.
  Pipeline(const Pipeline&) = delete;
  Pipeline& operator=(const Pipeline&) = delete;

  const PipelineParams& params() const { return params_; }
  Mapper& mapper() { return mapper_; }
  const Mapper& mapper() const { return mapper_; }
  /// The EKF: feed it odometry, IMU, heading and GPS directly (PlanarFusion::add_*), and reset()
  /// it once with the initial pose before the first scan.
  PlanarFusion& fusion() { return fusion_; }
  const PlanarFusion& fusion() const { return fusion_; }
  const AStarGrid& astar() const { return astar_; }
  const ArcSegmentSampler& sampler() const { return sampler_; }
  const Tracker& tracker() const { return tracker_; }

  /// Sets the goal (world x, y; may lie far outside the map: A* projects it onto the map's
  /// closest cell) and forces a re-plan at the next step().
  void set_goal(const Eigen::Vector2d& goal_xy) {
    require(goal_xy.allFinite(), "goal_xy", "must be finite");
    goal_ = goal_xy;
    replan_requested_ = true;
    first_path_.clear();
    have_first_path_ = false;
  }
  const std::optional<Eigen::Vector2d>& goal() const { return goal_; }

  /// One scan (points in the sensor frame at time t_s): placed with the EKF's pose at t_s (the
  /// estimate, as on the robot), roll and pitch from the IMU passthrough and the caller's base
  /// height (the planar filter has no z). Returns false when the scan was skipped (too soon after
  /// the previous one, or the filter is not initialised).
  template <typename Points>
  bool add_scan(double t_s, const Points& points, double base_z_m = 0.0) {
    if (!fusion_.initialized() || !std::isfinite(t_s) || t_s + kTimeEps < next_map_t_) {
      ++counters_.scans_skipped;
      return false;
    }
    next_map_t_ = advance(next_map_t_, t_s, 1.0 / params_.mapping_rate_hz);
    const auto t0 = Clock::now();
    const Pose2d pose = estimated_pose(t_s);
    const Eigen::Isometry3d world_from_base =
        PlanarFusion::pose3(pose.x, pose.y, base_z_m, fusion_.roll(), fusion_.pitch(), pose.yaw);
    const Eigen::Isometry3f world_from_sensor = (world_from_base * params_.base_from_sensor).template cast<float>();
    mapper_.update(points, world_from_sensor);
    has_map_ = true;
    ++counters_.scans_mapped;
    if (has_path_ && path_invalidated(pose)) {
      replan_requested_ = true;
      replan_on_demand_ = true;
    }
    times_.map_ms = ms_since(t0);
    return true;
  }

  /// Runs every stage that is due at time t_s (A*, sampler) and the controller; returns the
  /// command to apply until the next step(). Never throws on the cycle.
  PipelineCommand step(double t_s) {
    PipelineCommand cmd;
    if (!goal_) return stop(cmd, PipelineStatus::kNoGoal);
    if (!has_map_ || !fusion_.initialized() || !std::isfinite(t_s)) return stop(cmd, PipelineStatus::kWaitingForMap);
    pose_ = estimated_pose(t_s);
    if ((Eigen::Vector2d(pose_.x, pose_.y) - *goal_).norm() <= params_.goal_tolerance_m) {
      return stop(cmd, PipelineStatus::kArrived);
    }
    if (replan_requested_ || t_s + kTimeEps >= next_plan_t_) {
      plan(t_s);
      cmd.planned = true;
    }
    if (!has_path_) return stop(cmd, PipelineStatus::kStopped);

    if (params_.controller == PipelineController::kPurePursuit) {
      const auto t0 = Clock::now();
      const std::optional<PurePursuitCommand> pp =
          pursuit_.command(pose_, PathView(astar_result_.points), params_.speed_mps);
      times_.control_ms = ms_since(t0);
      ++counters_.controls;
      if (!pp) return stop(cmd, PipelineStatus::kStopped);
      cmd.speed_mps = pp->v_mps;
      cmd.yaw_rate_radps = pp->omega_rps;
      cmd.status = PipelineStatus::kDriving;
      return cmd;
    }

    if (t_s + kTimeEps >= next_sample_t_) {
      next_sample_t_ = advance(next_sample_t_, t_s, 1.0 / params_.sampler_rate_hz);
      sample(t_s);
      cmd.sampled = true;
    }
    if (!reference_valid_) return stop(cmd, PipelineStatus::kStopped);

    const auto t0 = Clock::now();
    const TrackerCommand<double> tc = tracker_.command(pose_, ref_poses_, ref_controls_, t_s - reference_t0_);
    times_.control_ms = ms_since(t0);
    ++counters_.controls;
    if (tc.fallback()) ++counters_.tracker_fallbacks;
    cmd.speed_mps = tc.speed_mps;
    cmd.yaw_rate_radps = tc.yaw_rate_radps;
    cmd.status = slowed_ ? PipelineStatus::kSlowed : PipelineStatus::kDriving;
    return cmd;
  }

  /// Forgets the map, the path and the reference (the goal and the EKF stay).
  void clear() {
    mapper_.clear();
    has_map_ = has_path_ = reference_valid_ = false;
    replan_requested_ = true;
    tracker_.reset();
  }

  // ---- what the last cycles did (for tools, plots and tests) ---------------------------------------
  /// Pose estimate used by the last step().
  const Pose2d& pose() const { return pose_; }
  /// The last A* result. Its `points` are what the sampler and pure pursuit follow; after a re-plan
  /// that the hysteresis did not take (counters().plans_kept), `points` is the kept old path and the
  /// other fields describe the search that was not taken.
  const AStarResult& path() const { return astar_result_; }
  bool has_path() const { return has_path_; }
  /// The first A* path after set_goal() (the paper's "initial plan").
  const std::vector<Eigen::Vector2d>& first_path() const { return first_path_; }
  /// The last sampler result and the reference the tracker follows (world poses every control step).
  const ArcSamplerResult& sampler_result() const { return *sampler_result_; }
  bool has_sampler_result() const { return sampler_result_ != nullptr; }
  const std::vector<Pose2d>& reference() const { return ref_poses_; }
  bool reference_valid() const { return reference_valid_; }
  double reference_start_s() const { return reference_t0_; }
  const PipelineStageTimes& times() const { return times_; }
  const PipelineCounters& counters() const { return counters_; }

 private:
  using Clock = std::chrono::steady_clock;
  static constexpr double kTimeEps = 1e-9;
  /// Hysteresis applies only between paths whose ends lie within this distance, and only while
  /// the vehicle is within it of the old path.
  static constexpr double kKeepEndToleranceM = 2.0;

  static const PipelineParams& checked(const PipelineParams& p) {
    p.validate();
    return p;
  }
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
  static double ms_since(Clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  }
  /// Next due time after `now` on the grid next + k * period (keeps the phase; no catch-up bursts).
  static double advance(double next, double now, double period) {
    if (!(next > now - 10.0 * period)) return now + period;  // first run or a long pause
    while (next <= now + kTimeEps) next += period;
    return next;
  }

  Pose2d estimated_pose(double t_s) const {
    const PlanarEstimate e = fusion_.predicted(t_s);
    return {e.x[PlanarModel::kX], e.x[PlanarModel::kY], e.x[PlanarModel::kYaw]};
  }

  PipelineCommand& stop(PipelineCommand& cmd, PipelineStatus status) {
    cmd.speed_mps = 0.0;
    cmd.yaw_rate_radps = 0.0;
    cmd.status = status;
    // The next trajectory starts from standstill as far as the rate limits are concerned.
    if (status != PipelineStatus::kWaitingForMap && status != PipelineStatus::kNoGoal) tracker_.reset();
    return cmd;
  }

  bool path_invalidated(const Pose2d& pose) const {
    const CostView costs = mapper_.cost_view();
    const GridGeometry& g = costs.geometry();
    const auto& pts = astar_result_.points;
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

  void plan(double t_s) {
    const auto t0 = Clock::now();
    next_plan_t_ = advance(next_plan_t_, t_s, 1.0 / params_.astar_rate_hz);
    const bool on_demand = replan_on_demand_;
    if (on_demand) ++counters_.replans_on_demand;
    replan_requested_ = false;
    replan_on_demand_ = false;
    const bool had_path = has_path_ && !on_demand && params_.replan_hysteresis > 0.0;
    if (had_path) previous_path_.assign(astar_result_.points.begin(), astar_result_.points.end());
    astar_.plan_world(mapper_.cost_view(), Eigen::Vector2d(pose_.x, pose_.y), *goal_, astar_result_);
    has_path_ = astar_result_.has_path() && !astar_result_.points.empty();
    if (astar_result_.status == AStarStatus::BudgetExhausted) ++counters_.plans_budget_exhausted;
    // Only two ways to (nearly) the same end are comparable: when the ends differ (the search
    // reached farther, or the old end was a fallback), the new path is always taken.
    if (has_path_ && had_path && !previous_path_.empty() &&
        (previous_path_.back() - astar_result_.points.back()).norm() <= kKeepEndToleranceM) {
      const double old_cost = remaining_cost(previous_path_, astar_result_.points.back());
      if (old_cost < std::numeric_limits<double>::infinity() &&
          astar_result_.cost > (1.0 - params_.replan_hysteresis) * old_cost) {
        astar_result_.points.swap(previous_path_);  // keep following the old way
        ++counters_.plans_kept;
      }
    }
    if (has_path_ && !have_first_path_) {
      first_path_.assign(astar_result_.points.begin(), astar_result_.points.end());
      have_first_path_ = true;
    }
    ++counters_.plans;
    times_.plan_ms = ms_since(t0);
  }

  /// Cost (A*'s edge cost) of `path` from its point nearest the vehicle to its end on the current
  /// map, plus the cheapest possible cost from its end to `new_end`; +inf when it crosses a lethal
  /// cell inside the map.
  double remaining_cost(const std::vector<Eigen::Vector2d>& path, const Eigen::Vector2d& new_end) const {
    const CostView costs = mapper_.cost_view();
    const GridGeometry& g = costs.geometry();
    const AStarGridParams& a = params_.astar;
    std::size_t nearest = 0;
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < path.size(); ++i) {
      const double d = (path[i] - Eigen::Vector2d(pose_.x, pose_.y)).squaredNorm();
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

  void sample(double t_s) {
    const auto t0 = Clock::now();
    ++counters_.samples;
    const CostView costs = mapper_.cost_view();
    const PathView path(astar_result_.points);
    // Speed for this cycle: nominal, or lower near the goal (see slow_at_goal).
    double speed = params_.speed_mps;
    if (params_.slow_at_goal) {
      const double d = (Eigen::Vector2d(pose_.x, pose_.y) - *goal_).norm();
      speed = std::clamp(d / params_.sampler.horizon_s, params_.approach_min_speed_mps, params_.speed_mps);
    }
    // Re-building the set costs ~50 us: only for a change of more than 5 %.
    if (std::abs(sampler_.speed_mps() - speed) > 0.05 * speed) sampler_.set_speed(speed);
    const ArcSamplerResult* r = &sampler_.evaluate(costs, pose_, path);
    slowed_ = false;
    for (int attempt = 0; attempt < params_.slow_down_attempts && !r->ok() && r->advice == SpeedAdvice::kSlowDown;
         ++attempt) {
      sampler_.set_speed(std::min(r->suggested_speed_mps, params_.sampler.max_speed_mps));
      r = &sampler_.evaluate(costs, pose_, path);
      slowed_ = true;
    }
    // Last resort before stopping: the slowest trajectories (tightest turns, shortest reach). The
    // sampler's advice extrapolates from the straight-ahead free length, which says "stop" in
    // front of an obstacle even when a slow turn away from it is free.
    if (!r->ok() && r->status == ArcSamplerStatus::kAllLethal && params_.slow_down_attempts > 0) {
      const double slowest = std::max(params_.sampler.min_speed_mps, 0.1 * params_.speed_mps);
      if (std::abs(sampler_.speed_mps() - slowest) > 1e-9) {
        sampler_.set_speed(slowest);
        r = &sampler_.evaluate(costs, pose_, path);
        slowed_ = true;
      }
    }
    sampler_result_ = r;
    if (r->ok()) {
      if (slowed_) ++counters_.samples_slowed;
      sampler_.sample(r->best.index, pose_, 1.0 / params_.control_rate_hz, timed_);
      ref_poses_.clear();
      ref_controls_.clear();
      for (const TimedPose& tp : timed_) {
        ref_poses_.push_back(tp.pose);
        ref_controls_.emplace_back(tp.v_mps, tp.omega_rps);
      }
      reference_t0_ = t_s;
      reference_valid_ = true;
    } else {
      ++counters_.samples_infeasible;
      reference_valid_ = false;
    }
    times_.sample_ms = ms_since(t0);
  }

  PipelineParams params_;
  Mapper mapper_;
  AStarGrid astar_;
  ArcSegmentSampler sampler_;
  PurePursuit pursuit_;
  Tracker tracker_;
  PlanarFusion fusion_;

  std::optional<Eigen::Vector2d> goal_;
  Pose2d pose_;
  AStarResult astar_result_;
  std::vector<Eigen::Vector2d> first_path_;
  std::vector<Eigen::Vector2d> previous_path_;
  const ArcSamplerResult* sampler_result_ = nullptr;
  std::vector<TimedPose> timed_;
  std::vector<Pose2d> ref_poses_;
  std::vector<Eigen::Vector2d> ref_controls_;
  double reference_t0_ = 0.0;
  double next_map_t_ = -std::numeric_limits<double>::infinity();
  double next_plan_t_ = -std::numeric_limits<double>::infinity();
  double next_sample_t_ = -std::numeric_limits<double>::infinity();
  bool has_map_ = false;
  bool has_path_ = false;
  bool have_first_path_ = false;
  bool replan_requested_ = true;
  bool replan_on_demand_ = false;
  bool reference_valid_ = false;
  bool slowed_ = false;
  PipelineStageTimes times_;
  PipelineCounters counters_;
};

}  // namespace offroad
