#pragma once
/// \file
/// The paper's local planner: a fixed set of kinematically feasible right-straight-left and
/// left-straight-right trajectories at constant speed, scored every cycle on the cost map by exact
/// cell traversal against a pure-pursuit target on the A* path:
///
///     C = Map(t) + alpha * omega / omega_max + beta * Dist(end, target) + gamma * |heading error|
///
/// The set is built in closed form in the vehicle frame once per speed; a cycle only rotates and
/// translates it. See docs/sampler.md.

#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

#include "offroad/core/assert.hpp"
#include "offroad/core/error.hpp"
#include "offroad/core/grid_geometry.hpp"
#include "offroad/core/grid_view.hpp"
#include "offroad/core/math.hpp"
#include "offroad/core/pose2.hpp"
#include "offroad/planning/detail/arc_cell_visitors.hpp"
#include "offroad/planning/detail/arc_cell_walk.hpp"
#include "offroad/planning/detail/arc_geometry.hpp"
#include "offroad/planning/detail/arc_prefix_tree.hpp"
#include "offroad/planning/detail/arc_scratch.hpp"
#include "offroad/planning/detail/arc_tree_walk.hpp"
#include "offroad/planning/pure_pursuit.hpp"

namespace offroad {

/// Which way the three segments turn.
enum class ArcFamily : std::uint8_t {
  kRightStraightLeft,  ///< right at omega for T1, straight for T2, left at omega for T3
  kLeftStraightRight,  ///< the mirror image
};

/// What the end heading of a trajectory is compared with.
enum class HeadingReference : std::uint8_t {
  kPathTangent,      ///< the A* path's direction at the target point (default)
  kBearingToTarget,  ///< the direction from the trajectory's end point to the target point
};

struct ArcSegmentSamplerParams {
  /// Constant speed v of every trajectory, m/s (set_speed() changes it later).
  double speed_mps = 3.0;
  /// V_max, m/s: the highest speed set_speed() accepts, and the lookahead is horizon_s * V_max.
  double max_speed_mps = 4.5;
  /// Horizon T = T1 + T2 + T3, s.
  double horizon_s = 3.0;
  /// omega_max, rad/s: omega is sampled linearly on [0, omega_max].
  double max_omega_rps = 1.0;
  /// Sample counts. omega: linspace(0, omega_max, n) (n = 1 gives omega_max); T1, T2:
  /// linspace(0, T, n) (n = 1 gives 0); combinations with T3 = T - T1 - T2 < 0 are dropped.
  int omega_samples = 10;
  int t1_samples = 10;
  int t2_samples = 10;
  /// Drop trajectories whose control sequence repeats an earlier one (every omega = 0 sample is
  /// the same straight line, a pure arc occurs in both families, ...): 1100 -> 955 by default.
  bool remove_duplicates = true;
  /// Pure-pursuit lookahead for the target, m; 0 means horizon_s * max_speed_mps (the paper).
  double lookahead_m = 0.0;
  /// alpha (cost of omega = omega_max), beta (per metre from the target), gamma (per radian).
  double curvature_weight = 1.0;
  double distance_weight = 1.0;
  double heading_weight = 1.0;
  HeadingReference heading_reference = HeadingReference::kPathTangent;
  /// Number of best candidates kept in the result (for plots and fallbacks), >= 1.
  int keep_best = 10;
  /// Cost of a cell outside the cost map; lethal by default: unknown ground is never free.
  float outside_map_cost = kLethalCost;
  /// When every trajectory is lethal the result suggests re-planning at
  /// slow_down_fraction * (free length of the least-bad trajectory) / T, or stopping when that is
  /// below min_speed_mps.
  double slow_down_fraction = 0.8;
  double min_speed_mps = 0.5;

  double effective_lookahead_m() const { return lookahead_m > 0.0 ? lookahead_m : horizon_s * max_speed_mps; }

  void validate() const {
    auto finite_positive = [](double v) { return v > 0.0 && std::isfinite(v); };
    require(finite_positive(max_speed_mps), "max_speed_mps", "must be positive and finite");
    require(finite_positive(speed_mps) && speed_mps <= max_speed_mps, "speed_mps", "must be in (0, max_speed_mps]");
    require(finite_positive(horizon_s), "horizon_s", "must be positive and finite");
    require(finite_positive(max_omega_rps), "max_omega_rps", "must be positive and finite");
    require(omega_samples >= 1, "omega_samples", "must be at least 1");
    require(t1_samples >= 1, "t1_samples", "must be at least 1");
    require(t2_samples >= 1, "t2_samples", "must be at least 1");
    require(static_cast<long long>(omega_samples) * t1_samples * t2_samples <= 1000000, "omega_samples",
            "omega_samples * t1_samples * t2_samples must not exceed 1e6");
    require(lookahead_m >= 0.0 && std::isfinite(lookahead_m), "lookahead_m", "must be >= 0 (0: horizon * V_max)");
    require(curvature_weight >= 0.0 && std::isfinite(curvature_weight), "curvature_weight", "must be >= 0");
    require(distance_weight >= 0.0 && std::isfinite(distance_weight), "distance_weight", "must be >= 0");
    require(heading_weight >= 0.0 && std::isfinite(heading_weight), "heading_weight", "must be >= 0");
    require(keep_best >= 1, "keep_best", "must be at least 1");
    require(outside_map_cost >= 0.0f, "outside_map_cost", "must be >= 0 (infinity: lethal)");
    require(slow_down_fraction > 0.0 && slow_down_fraction <= 1.0, "slow_down_fraction", "must be in (0, 1]");
    require(min_speed_mps >= 0.0 && std::isfinite(min_speed_mps), "min_speed_mps", "must be >= 0");
  }
};

/// One constant-control piece of a trajectory, in the frame of the vehicle at the trajectory's
/// start (x forward, y left). Speed is the sampler's speed.
struct ArcSegment {
  double t_start_s = 0.0;
  double duration_s = 0.0;
  /// Signed turn rate, rad/s (positive: left); 0 for a straight segment.
  double omega_rps = 0.0;
  /// Arc length before this segment and of this segment, m.
  double start_distance_m = 0.0;
  double length_m = 0.0;
  Pose2d start;
  Pose2d end;
  /// Centre and radius |v / omega| of the arc (radius 0 for a straight segment).
  double center_x_m = 0.0;
  double center_y_m = 0.0;
  double radius_m = 0.0;
  /// Angle of `start` seen from the centre, rad (arcs only).
  double start_angle_rad = 0.0;
};

/// One sampled trajectory: its parameters and closed-form end pose (vehicle frame).
struct ArcTrajectory {
  ArcFamily family = ArcFamily::kRightStraightLeft;
  int omega_index = 0;
  int t1_index = 0;
  int t2_index = 0;
  double omega_rps = 0.0;
  double t1_s = 0.0;
  double t2_s = 0.0;
  double t3_s = 0.0;
  Pose2d end;
  /// segments()[first_segment, first_segment + segment_count): zero-length pieces are omitted and
  /// equal neighbours merged, so a straight line is one segment.
  std::uint32_t first_segment = 0;
  std::uint32_t segment_count = 0;
};

/// A piece of the control profile (v, omega) over [t_start_s, t_start_s + duration_s).
struct ControlSegment {
  double t_start_s = 0.0;
  double duration_s = 0.0;
  double v_mps = 0.0;
  double omega_rps = 0.0;
};

/// The piecewise-constant (v, omega(t)) profile of a trajectory, what a tracker follows.
struct ControlProfile {
  std::array<ControlSegment, 3> segments{};
  int count = 0;

  /// omega at time t (the segment holding t; the last one at and after its end).
  double omega_at(double t_s) const {
    for (int i = 0; i + 1 < count; ++i) {
      const auto& s = segments[static_cast<std::size_t>(i)];
      if (t_s < s.t_start_s + s.duration_s) return s.omega_rps;
    }
    return count > 0 ? segments[static_cast<std::size_t>(count - 1)].omega_rps : 0.0;
  }
};

/// A pose of a trajectory at time t after its start (world frame), with the control applied there.
struct TimedPose {
  double t_s = 0.0;
  Pose2d pose;
  double v_mps = 0.0;
  double omega_rps = 0.0;
};

/// The cost of one trajectory, term by term (weights applied), plus the raw quantities.
struct ArcCostTerms {
  /// Map(t): sum of the costs of the cells passed through, each once. For a lethal trajectory,
  /// the sum over the cells before the first lethal one.
  double map = 0.0;
  double curvature = 0.0;  ///< alpha * omega / omega_max
  double distance = 0.0;   ///< beta * distance_m
  double heading = 0.0;    ///< gamma * |heading_error_rad|
  /// Sum of the four terms; +infinity for a lethal trajectory.
  double total = 0.0;
  double distance_m = 0.0;         ///< |end - target|
  double heading_error_rad = 0.0;  ///< end heading - reference, wrapped to [-pi, pi)
};

/// One scored trajectory.
struct ArcCandidate {
  /// Index into ArcSegmentSampler::trajectories(); -1 when there is none.
  int index = -1;
  ArcCostTerms cost;
  bool lethal = false;
  /// Arc length driven before entering the first lethal cell (the trajectory's length when free).
  double free_length_m = 0.0;
};

enum class ArcSamplerStatus : std::uint8_t {
  kOk,           ///< best is the lowest-cost non-lethal trajectory
  kAllLethal,    ///< every trajectory enters a lethal cell; best is the least-bad one (longest free prefix)
  kNoTarget,     ///< no finite path point, or a target not finite or beyond 1e9 m: nothing to follow
  kInvalidPose,  ///< the pose is not finite
};

inline const char* to_string(ArcSamplerStatus status) {
  switch (status) {
    case ArcSamplerStatus::kOk:
      return "ok";
    case ArcSamplerStatus::kAllLethal:
      return "all_lethal";
    case ArcSamplerStatus::kNoTarget:
      return "no_target";
    case ArcSamplerStatus::kInvalidPose:
      return "invalid_pose";
  }
  return "unknown";
}

/// What the caller should do with its speed.
enum class SpeedAdvice : std::uint8_t {
  kProceed,   ///< follow best at the current speed
  kSlowDown,  ///< every trajectory is lethal: re-plan at suggested_speed_mps (shorter trajectories)
  kStop,      ///< stop now (no safe trajectory, no target or invalid pose)
};

struct ArcSamplerResult {
  ArcSamplerStatus status = ArcSamplerStatus::kNoTarget;
  /// The winner (kOk) or the least-bad trajectory (kAllLethal); index -1 otherwise.
  ArcCandidate best;
  /// Up to keep_best candidates, best first: ascending total (kOk) or, when all are lethal,
  /// descending free length.
  std::vector<ArcCandidate> candidates;
  SpeedAdvice advice = SpeedAdvice::kStop;
  double suggested_speed_mps = 0.0;
  PathTarget target;
  Pose2d pose;
  /// Trajectories scored to the end, found lethal, and cut short because they could no longer
  /// enter the best keep_best (branch and bound; costs are non-negative).
  std::size_t completed = 0;
  std::size_t lethal = 0;
  std::size_t pruned = 0;

  bool ok() const { return status == ArcSamplerStatus::kOk; }
};

/// Samples R-S-L / L-S-R trajectories and picks the cheapest on a cost map (see the file comment).
///
/// Life cycle: construct (validates the parameters, builds the set: this allocates), then call
/// evaluate() every cycle (allocation-free once the scratch for the map's resolution exists: the
/// first call at a resolution warms it up), set_speed() after a speed change (allocation-free).
/// Not thread-safe: one sampler per thread.
class ArcSegmentSampler {
 public:
  /// Validates `params` (InvalidParameter naming the field) and builds the set at params.speed_mps.
  explicit ArcSegmentSampler(const ArcSegmentSamplerParams& params = {})
      : params_(params), pursuit_(make_pursuit(params)) {
    params_.validate();
    build_controls();
    set_speed(params_.speed_mps);
    const std::size_t keep = std::min(size(), static_cast<std::size_t>(params_.keep_best));
    result_.candidates.reserve(keep);
    best_.reserve(keep);
    terms_.resize(size());
    scores_.resize(size());
  }

  const ArcSegmentSamplerParams& params() const { return params_; }
  const PurePursuit& pursuit() const { return pursuit_; }
  double speed_mps() const { return speed_mps_; }
  /// Number of trajectories in the set (955 with the defaults, 1100 without de-duplication).
  std::size_t size() const { return trajectories_.size(); }
  const std::vector<ArcTrajectory>& trajectories() const { return trajectories_; }
  /// Segment storage; a trajectory's segments are [first_segment, first_segment + segment_count).
  const std::vector<ArcSegment>& segments() const { return segments_; }

  /// Rebuilds the trajectory geometry for a new speed (closed form, no allocation). Throws
  /// InvalidParameter unless 0 < speed_mps <= max_speed_mps.
  void set_speed(double speed_mps) {
    require(speed_mps > 0.0 && speed_mps <= params_.max_speed_mps && std::isfinite(speed_mps), "speed_mps",
            "must be in (0, max_speed_mps]");
    speed_mps_ = speed_mps;
    place_segments(speed_mps);
    detail::place_prefix_tree(tree_, speed_mps);
  }

  /// Scores every trajectory from `pose` on `costs` against the pure-pursuit target on `path`.
  /// The returned reference stays valid until the next call. No allocation after warm-up.
  const ArcSamplerResult& evaluate(const CostView& costs, const Pose2d& pose, PathView path) {
    const std::optional<PathTarget> target = pursuit_.target(pose, path);
    if (!target) {
      reset_result(pose, std::isfinite(pose.x) && std::isfinite(pose.y) && std::isfinite(pose.yaw)
                             ? ArcSamplerStatus::kNoTarget
                             : ArcSamplerStatus::kInvalidPose);
      return result_;
    }
    return evaluate(costs, pose, *target);
  }

  /// Scores every trajectory against an explicit target (point and reference heading).
  const ArcSamplerResult& evaluate(const CostView& costs, const Pose2d& pose, const PathTarget& target) {
    if (!detail::usable_start_pose(pose)) {
      reset_result(pose, ArcSamplerStatus::kInvalidPose);
      return result_;
    }
    // A target beyond 1e9 m (the pose's own limit) would overflow |end - target|² near 1e154 m,
    // and 0 * inf = NaN totals would then break the ranking: it is no usable target.
    if (!std::isfinite(target.heading_rad) || !(std::abs(target.point.x()) < kMaxTargetM) ||
        !(std::abs(target.point.y()) < kMaxTargetM)) {
      reset_result(pose, ArcSamplerStatus::kNoTarget);
      return result_;
    }
    const GridGeometry& geometry = costs.geometry();
    OFFROAD_ASSERT(geometry.resolution_m > 0.0, "cost map resolution must be positive");
    // Cell units relative to the map stay far inside the int range (the walkers use int cells).
    const double start_u = pose.x / geometry.resolution_m - static_cast<double>(geometry.origin_gx);
    const double start_v = pose.y / geometry.resolution_m - static_cast<double>(geometry.origin_gy);
    if (!(std::abs(start_u) < kMaxCellOffset && std::abs(start_v) < kMaxCellOffset)) {
      reset_result(pose, ArcSamplerStatus::kInvalidPose);
      return result_;
    }
    // A trajectory (length <= V_max * T) stays inside the scratch window about its start cell.
    cell_scratch_.prepare(geometry.resolution_m, params_.max_speed_mps * params_.horizon_s);
    reset_result(pose, ArcSamplerStatus::kOk);
    result_.target = target;

    // Angles below stay small whatever the caller's yaw (the arc walker splits at multiples of pi/2).
    const Pose2d start{pose.x, pose.y, wrap_angle(pose.yaw)};
    const Eigen::Vector2i start_cell(floor_to_int(start_u), floor_to_int(start_v));
    const bool window_inside_map =
        cell_scratch_.inside(start_cell.x(), start_cell.y(), geometry.width, geometry.height);
    // The heading error is wrapped by an integer rounding of err / 2 pi: a finite but huge target
    // heading (3e38 rad) would overflow it, so the reference heading is wrapped first.
    PathTarget scored = target;
    scored.heading_rad = wrap_angle(target.heading_rad);
    if (window_inside_map) {
      score_all<false>(costs, start, scored, start_cell);
    } else {
      score_all<true>(costs, start, scored, start_cell);
    }
    finish();
    return result_;
  }

  /// World pose of trajectory `index` at time t in [0, T] after leaving `start`.
  Pose2d pose_at(int index, const Pose2d& start, double t_s) const {
    const ArcTrajectory& traj = trajectory(index);
    const double t = std::clamp(t_s, 0.0, params_.horizon_s);
    const ArcSegment* seg = &segments_[traj.first_segment];
    for (std::uint32_t i = 1; i < traj.segment_count; ++i) {
      const ArcSegment& next = segments_[traj.first_segment + i];
      if (t < next.t_start_s) break;
      seg = &next;
    }
    const double tau = std::min(t - seg->t_start_s, seg->duration_s);
    if (seg->omega_rps == 0.0)
      return detail::to_world(start, detail::straight_end(seg->start, std::cos(seg->start.yaw),
                                                          std::sin(seg->start.yaw), speed_mps_ * tau));
    const detail::ArcTurn turn{seg->center_x_m, seg->center_y_m, speed_mps_ / seg->omega_rps, seg->start_angle_rad};
    return detail::to_world(start, turn.pose_at_yaw(seg->start.yaw + seg->omega_rps * tau));
  }

  /// World end pose of trajectory `index` from `start` (closed form).
  Pose2d end_pose(int index, const Pose2d& start) const { return detail::to_world(start, trajectory(index).end); }

  /// The (v, omega(t)) profile of trajectory `index`.
  ControlProfile control_profile(int index) const {
    const ArcTrajectory& traj = trajectory(index);
    ControlProfile out;
    out.count = static_cast<int>(traj.segment_count);
    for (std::uint32_t i = 0; i < traj.segment_count; ++i) {
      const ArcSegment& seg = segments_[traj.first_segment + i];
      out.segments[i] = {seg.t_start_s, seg.duration_s, speed_mps_, seg.omega_rps};
    }
    return out;
  }

  /// Timed world poses of trajectory `index` from `start` at t = 0, dt, 2 dt, ... and at T,
  /// each with the control (v, omega) applied from that time on (what an iLQR tracker consumes).
  /// `out` is cleared and refilled; it allocates only when its capacity is too small.
  void sample(int index, const Pose2d& start, double dt_s, std::vector<TimedPose>& out) const {
    require(dt_s > 0.0 && std::isfinite(dt_s), "dt_s", "must be positive and finite");
    out.clear();
    const ControlProfile controls = control_profile(index);
    const double horizon = params_.horizon_s;
    const auto steps = static_cast<long>(std::floor(horizon / dt_s + 1e-9));
    for (long k = 0; k <= steps; ++k) {
      const double t = std::min(static_cast<double>(k) * dt_s, horizon);
      out.push_back({t, pose_at(index, start, t), speed_mps_, controls.omega_at(t)});
    }
    if (horizon - out.back().t_s > 1e-9 * horizon) {
      out.push_back({horizon, pose_at(index, start, horizon), speed_mps_, controls.omega_at(horizon)});
    }
  }

  /// The cells trajectory `index` passes through from `start` on a grid placed by `geometry`,
  /// in order, each once: the exact traversal evaluate() sums (for tests and plots; allocates).
  std::vector<Eigen::Vector2i> traverse_cells(int index, const Pose2d& start, const GridGeometry& geometry) const {
    std::vector<Eigen::Vector2i> cells;
    struct Collect {
      std::vector<Eigen::Vector2i>* out;
      bool lethal = false;
      bool operator()(int ix, int iy) {
        const Eigen::Vector2i c(ix, iy);
        if (std::find(out->begin(), out->end(), c) == out->end()) out->push_back(c);
        return true;
      }
    } visit{&cells};
    double unused = 0.0;
    const Pose2d wrapped{start.x, start.y, wrap_angle(start.yaw)};
    walk_trajectory(trajectory(index), detail::ArcCellFrame::of(wrapped, geometry), visit, &unused);
    return cells;
  }

 private:
  static PurePursuit make_pursuit(const ArcSegmentSamplerParams& p) {
    p.validate();  // before PurePursuit sees a derived lookahead
    PurePursuitParams pp;
    pp.lookahead_m = p.effective_lookahead_m();
    return PurePursuit(pp);
  }

  const ArcTrajectory& trajectory(int index) const {
    OFFROAD_ASSERT(index >= 0 && static_cast<std::size_t>(index) < trajectories_.size(),
                   "trajectory index out of range");
    return trajectories_[static_cast<std::size_t>(index)];
  }

  // Builds the speed-independent part of the set: the control sequences (signed omega, duration)
  // of every sample, as trajectories and as the leaves of the prefix tree.
  void build_controls() {
    const detail::ArcSampleGrid grid{params_.horizon_s, params_.max_omega_rps, params_.omega_samples,
                                     params_.t1_samples, params_.t2_samples};
    std::vector<detail::ArcControlKey> keys;
    for (ArcFamily family : {ArcFamily::kRightStraightLeft, ArcFamily::kLeftStraightRight}) {
      const double first_sign = family == ArcFamily::kRightStraightLeft ? -1.0 : 1.0;
      auto add = [&](const detail::ArcSample& sample, const detail::ArcControlSequence& controls) {
        return add_trajectory(family, sample, controls, keys);
      };
      for (int omega_index = 0; omega_index < params_.omega_samples; ++omega_index) {
        detail::add_tree_group(tree_, grid, first_sign, omega_index, add);
      }
    }
  }

  // Appends the trajectory of `sample` with the segments of `controls` and returns its index, or
  // returns -1 when duplicates are removed and an earlier trajectory has the same controls.
  int add_trajectory(ArcFamily family, const detail::ArcSample& sample, const detail::ArcControlSequence& controls,
                     std::vector<detail::ArcControlKey>& keys) {
    const detail::ArcControlKey key = detail::control_key(controls, params_.max_omega_rps, params_.horizon_s);
    if (params_.remove_duplicates && std::find(keys.begin(), keys.end(), key) != keys.end()) return -1;
    keys.push_back(key);
    ArcTrajectory traj;
    traj.family = family;
    traj.omega_index = sample.omega_index;
    traj.t1_index = sample.t1_index;
    traj.t2_index = sample.t2_index;
    traj.omega_rps = sample.omega_rps;
    traj.t1_s = sample.t1_s;
    traj.t2_s = sample.t2_s;
    traj.t3_s = sample.t3_s;
    traj.first_segment = static_cast<std::uint32_t>(segments_.size());
    traj.segment_count = static_cast<std::uint32_t>(controls.count);
    for (int i = 0; i < controls.count; ++i) {
      ArcSegment seg;
      seg.omega_rps = controls.pieces[static_cast<std::size_t>(i)].omega_rps;
      seg.duration_s = controls.pieces[static_cast<std::size_t>(i)].duration_s;
      segments_.push_back(seg);
    }
    trajectories_.push_back(traj);
    return static_cast<int>(trajectories_.size()) - 1;
  }

  // Closed-form geometry of every segment at speed v, in the vehicle frame: each trajectory starts
  // at the origin heading +x and each segment starts where the previous one ends.
  void place_segments(double v) {
    for (ArcTrajectory& traj : trajectories_) {
      Pose2d start;
      double t_s = 0.0;
      double distance_m = 0.0;
      for (std::uint32_t i = 0; i < traj.segment_count; ++i) {
        ArcSegment& seg = segments_[traj.first_segment + i];
        seg.t_start_s = t_s;
        seg.start_distance_m = distance_m;
        seg.start = start;
        seg.length_m = v * seg.duration_s;
        if (seg.omega_rps == 0.0) {
          seg.radius_m = 0.0;
          seg.center_x_m = seg.center_y_m = seg.start_angle_rad = 0.0;
          seg.end = detail::straight_end(start, std::cos(start.yaw), std::sin(start.yaw), seg.length_m);
        } else {
          const detail::ArcTurn turn =
              detail::arc_turn(start, std::cos(start.yaw), std::sin(start.yaw), v, seg.omega_rps);
          seg.radius_m = std::abs(turn.signed_radius_m);
          seg.center_x_m = turn.center_x_m;
          seg.center_y_m = turn.center_y_m;
          seg.start_angle_rad = turn.start_angle_rad;
          seg.end = turn.pose_at_yaw(start.yaw + seg.omega_rps * seg.duration_s);
        }
        start = seg.end;
        t_s += seg.duration_s;
        distance_m += seg.length_m;
      }
      traj.end = start;
    }
  }

  void reset_result(const Pose2d& pose, ArcSamplerStatus status) {
    result_.status = status;
    result_.best = ArcCandidate{};
    result_.candidates.clear();
    result_.advice = SpeedAdvice::kStop;
    result_.suggested_speed_mps = 0.0;
    result_.target = PathTarget{};
    result_.pose = pose;
    result_.completed = result_.lethal = result_.pruned = 0;
  }

  // Walks every segment of `traj` placed by `frame`; on a stop, *stop_distance_m is the arc
  // length to the entry into the stopping cell.
  template <typename Visit>
  bool walk_trajectory(const ArcTrajectory& traj, const detail::ArcCellFrame& frame, Visit& visit,
                       double* stop_distance_m) const {
    for (std::uint32_t i = 0; i < traj.segment_count; ++i) {
      const ArcSegment& seg = segments_[traj.first_segment + i];
      double stop_cells = 0.0;
      if (!detail::walk_piece(frame, seg.start.x, seg.start.y, seg.end.x, seg.end.y, seg.omega_rps == 0.0,
                              seg.center_x_m, seg.center_y_m, seg.radius_m, seg.start_angle_rad,
                              seg.omega_rps * seg.duration_s, visit, &stop_cells)) {
        *stop_distance_m = seg.start_distance_m + std::min(stop_cells * frame.resolution_m, seg.length_m);
        return false;
      }
    }
    return true;
  }

  // Scores the whole set from `pose` (yaw wrapped): the non-map terms in closed form (they bound
  // each total from below, map costs being >= 0), then the seeds with the smallest bounds one by
  // one to set the branch-and-bound bound early, then the rest over the prefix tree.
  template <bool kChecked>
  void score_all(const CostView& costs, const Pose2d& pose, const PathTarget& target,
                 const Eigen::Vector2i& start_cell) {
    const detail::ArcCellFrame frame = detail::ArcCellFrame::of(pose, costs.geometry());
    best_.clear();
    scores_.start();
    score_non_map_terms(frame, target);
    const std::size_t seed_count =
        scores_.order_seeds(std::min(static_cast<std::size_t>(params_.keep_best), kMaxSeeds));
    const auto cells = detail::ArcCellCosts<kChecked>::of(costs, params_.outside_map_cost);
    const auto window = cell_scratch_.window(start_cell.x(), start_cell.y());
    score_seeds(detail::ArcStampVisitor<kChecked>{cells, window, cell_scratch_.stamps()}, frame, seed_count);
    detail::ArcMarkVisitor<kChecked> visitor{cells, window, cell_scratch_.marks(), cell_scratch_.mark_stack()};
    detail::walk_prefix_tree(tree_, frame, speed_mps_, visitor, scores_,
                             [this](std::size_t i, double map_sum) { offer(i, map_sum); });
    result_.lethal = scores_.lethal;
    result_.pruned = scores_.pruned;
  }

  // Also resets the per-trajectory scores and the order for this evaluation.
  void score_non_map_terms(const detail::ArcCellFrame& frame, const PathTarget& target) {
    const double alpha = params_.curvature_weight / params_.max_omega_rps;
    const Pose2d start{frame.x_m, frame.y_m, frame.yaw_rad};
    const bool bearing = params_.heading_reference == HeadingReference::kBearingToTarget;
    for (std::size_t i = 0; i < trajectories_.size(); ++i) {
      const ArcTrajectory& traj = trajectories_[i];
      const detail::ArcEndErrors errors =
          detail::arc_end_errors(start, frame.cos_yaw, frame.sin_yaw, traj.end, target.point.x(), target.point.y(),
                                 target.heading_rad, bearing);
      ArcCostTerms& terms = terms_[i];
      terms.map = 0.0;
      terms.curvature = alpha * traj.omega_rps;
      terms.distance = params_.distance_weight * errors.distance_m;
      terms.heading = params_.heading_weight * std::abs(errors.heading_error_rad);
      terms.distance_m = errors.distance_m;
      terms.heading_error_rad = errors.heading_error_rad;
      scores_.non_map_cost[i] = terms.curvature + terms.distance + terms.heading;
      scores_.free_length_m[i] = 0.0;
      scores_.partial_map[i] = 0.0;
      scores_.order[i] = static_cast<int>(i);
    }
  }

  // The seeds (the first seed_count of scores_.order), each walked on its own.
  template <typename StampVisitor>
  void score_seeds(StampVisitor visitor, const detail::ArcCellFrame& frame, std::size_t seed_count) {
    std::fill(scores_.scored.begin(), scores_.scored.end(), std::uint8_t{0});
    for (std::size_t k = 0; k < seed_count; ++k) {
      const auto i = static_cast<std::size_t>(scores_.order[k]);
      scores_.scored[i] = 1;
      const double non_map = scores_.non_map_cost[i];
      if (non_map > scores_.bound) {
        ++scores_.pruned;
        continue;
      }
      visitor.epoch = cell_scratch_.next_epoch();
      visitor.sum = 0.0;
      visitor.bound = scores_.bound - non_map;
      visitor.lethal = false;
      double stop_m = 0.0;
      const bool completed = walk_trajectory(trajectories_[i], frame, visitor, &stop_m);
      scores_.partial_map[i] = visitor.sum;
      if (completed) {
        offer(i, visitor.sum);
      } else if (visitor.lethal) {
        ++scores_.lethal;
        scores_.free_length_m[i] = stop_m;
      } else {
        ++scores_.pruned;
      }
    }
  }

  // Ranks candidates by total, then index: the order of the result and of the k best.
  struct RanksBefore {
    bool operator()(const ArcCandidate& a, const ArcCandidate& b) const {
      return a.cost.total < b.cost.total || (a.cost.total == b.cost.total && a.index < b.index);
    }
  };

  // Trajectory i completed with map cost map_sum; once keep_best are kept, the worst is the bound.
  void offer(std::size_t i, double map_sum) {
    ++result_.completed;
    scores_.free_length_m[i] = speed_mps_ * params_.horizon_s;
    ArcCandidate cand;
    cand.index = static_cast<int>(i);
    cand.cost = terms_[i];
    cand.cost.map = map_sum;
    cand.cost.total = map_sum + scores_.non_map_cost[i];
    cand.free_length_m = scores_.free_length_m[i];
    const auto keep = static_cast<std::size_t>(params_.keep_best);
    best_.offer(cand, keep);
    if (best_.size() == keep) scores_.bound = best_.worst().cost.total;
  }

  void finish() {
    if (best_.empty()) {
      finish_all_lethal();
      return;
    }
    best_.sort_into(result_.candidates);
    result_.best = result_.candidates.front();
    result_.status = ArcSamplerStatus::kOk;
    result_.advice = SpeedAdvice::kProceed;
    result_.suggested_speed_mps = speed_mps_;
  }

  // Every trajectory is lethal (nothing was pruned: the bound stays infinite until a free one is
  // found): report the least bad and advise a speed whose shorter trajectories end before the
  // first lethal cell, or a stop.
  void finish_all_lethal() {
    result_.status = ArcSamplerStatus::kAllLethal;
    const std::size_t keep = std::min(trajectories_.size(), static_cast<std::size_t>(params_.keep_best));
    scores_.rank_lethal(keep);
    for (std::size_t k = 0; k < keep; ++k) result_.candidates.push_back(lethal_candidate(scores_.order[k]));
    result_.best = result_.candidates.front();
    const double v = params_.slow_down_fraction * result_.best.free_length_m / params_.horizon_s;
    if (v >= params_.min_speed_mps && v > 0.0) {
      result_.advice = SpeedAdvice::kSlowDown;
      result_.suggested_speed_mps = std::min(v, speed_mps_);
    } else {
      result_.advice = SpeedAdvice::kStop;
      result_.suggested_speed_mps = 0.0;
    }
  }

  // A reported lethal candidate: its distance and heading terms are computed for the few reported
  // ones only.
  ArcCandidate lethal_candidate(int index) const {
    const auto i = static_cast<std::size_t>(index);
    ArcCandidate cand;
    cand.index = index;
    cand.lethal = true;
    cand.free_length_m = scores_.free_length_m[i];
    cand.cost.map = scores_.partial_map[i];
    cand.cost.curvature = params_.curvature_weight / params_.max_omega_rps * trajectories_[i].omega_rps;
    cand.cost.total = std::numeric_limits<double>::infinity();
    const detail::ArcEndErrors errors = detail::world_end_errors(
        end_pose(index, result_.pose), result_.target.point.x(), result_.target.point.y(), result_.target.heading_rad,
        params_.heading_reference == HeadingReference::kBearingToTarget);
    cand.cost.distance_m = errors.distance_m;
    cand.cost.distance = params_.distance_weight * errors.distance_m;
    cand.cost.heading_error_rad = errors.heading_error_rad;
    cand.cost.heading = params_.heading_weight * std::abs(errors.heading_error_rad);
    return cand;
  }

  static constexpr double kMaxCellOffset = 1e8;
  static constexpr double kMaxTargetM = 1e9;
  // Trajectories scored on their own before the tree walk, to set the branch-and-bound bound.
  static constexpr std::size_t kMaxSeeds = 32;

  ArcSegmentSamplerParams params_;
  PurePursuit pursuit_;
  double speed_mps_ = 0.0;
  std::vector<ArcTrajectory> trajectories_;
  std::vector<ArcSegment> segments_;
  detail::ArcPrefixTree tree_;  // the same set as shared prefixes; every trajectory is one leaf

  // Scratch for evaluate(), sized at construction (or at the first call at a resolution).
  ArcSamplerResult result_;
  detail::ArcBestCandidates<ArcCandidate, RanksBefore> best_;
  std::vector<ArcCostTerms> terms_;
  detail::ArcTrajectoryScores scores_;
  detail::ArcCellScratch cell_scratch_;
};

}  // namespace offroad
