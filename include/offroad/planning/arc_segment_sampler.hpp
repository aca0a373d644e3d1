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

namespace detail {

/// Cell-traversal walkers in "cell units": u = x / resolution - origin_gx, so cell (ix, iy) is
/// [ix, ix+1) x [iy, iy+1). Each calls visit(ix, iy) for every cell the curve passes through, in
/// order, starting with the cell of its first point; visit returns false to stop the walk. On a
/// stop with visit.lethal set, *stop_distance receives the curve length (cell units) from the
/// start to the entry into the cell that stopped it. Consecutive calls may repeat a cell where one piece ends and the
/// next starts; the visitor de-duplicates.
///
/// Both are exact: from the start cell to the end cell a monotone curve makes exactly
/// |dix| steps in x and |diy| in y, and which comes next is decided by which side of the curve the
/// next cell corner lies on (a cross product for a line, "inside or outside the circle" for an
/// arc), which is the order in which the curve crosses the two grid lines. The step counts are
/// fixed up front, so rounding can only ever swap two steps at a near-exact corner passage.
template <typename Visit>
inline bool walk_line(double u0, double v0, double u1, double v1, Visit& visit, double* stop_distance) {
  int ix = floor_to_int(u0);
  int iy = floor_to_int(v0);
  const double du = u1 - u0;
  const double dv = v1 - v0;
  const int sx = du >= 0.0 ? 1 : -1;
  const int sy = dv >= 0.0 ? 1 : -1;
  const int nx = std::max(0, sx * (floor_to_int(u1) - ix));
  const int ny = std::max(0, sy * (floor_to_int(v1) - iy));
  const double adu = std::abs(du);
  const double adv = std::abs(dv);
  // a, b: distances (cell units, along x and y) from the start to the next vertical and
  // horizontal grid line. The x line comes first iff a / adu < b / adv, i.e. e = b adu - a adv > 0;
  // a step in x adds 1 to a (e -= adv), a step in y adds 1 to b (e += adu).
  const double a0 = sx > 0 ? static_cast<double>(ix + 1) - u0 : u0 - static_cast<double>(ix);
  const double b0 = sy > 0 ? static_cast<double>(iy + 1) - v0 : v0 - static_cast<double>(iy);
  if (!visit(ix, iy)) {
    *stop_distance = 0.0;
    return false;
  }
  double e = b0 * adu - a0 * adv;
  int rx = nx;
  int ry = ny;
  while (rx + ry > 0) {
    // A branch, not masks: along the mostly-axial directions of a trajectory set the pattern is
    // well predicted, and measured faster than a branch-free select (docs/sampler.md).
    const bool x_first = rx > 0 && (ry == 0 || e > 0.0);
    if (x_first) {
      e -= adv;
      ix += sx;
      --rx;
    } else {
      e += adu;
      iy += sy;
      --ry;
    }
    if (!visit(ix, iy)) {
      if (!visit.lethal) return false;  // the distance is only wanted for a lethal stop
      // Fraction of the segment at the crossing into the stopping cell.
      const double t =
          x_first ? (a0 + static_cast<double>(nx - rx - 1)) / adu : (b0 + static_cast<double>(ny - ry - 1)) / adv;
      *stop_distance = std::min(t, 1.0) * std::sqrt(du * du + dv * dv);
      return false;
    }
  }
  return true;
}

/// One quarter-circle-or-less piece of an arc, monotone in x and y, from (au, av) to (bu, bv).
/// (qx, qy): signs of the piece's points relative to the centre; (sx, sy): its direction of travel.
template <typename Visit>
inline bool walk_arc_piece(double cu, double cv, double r, double au, double av, double bu, double bv, int qx, int qy,
                           int sx, int sy, Visit& visit, double* stop_distance) {
  int ix = floor_to_int(au);
  int iy = floor_to_int(av);
  int rx = std::max(0, sx * (floor_to_int(bu) - ix));
  int ry = std::max(0, sy * (floor_to_int(bv) - iy));
  if (!visit(ix, iy)) {
    *stop_distance = 0.0;
    return false;
  }
  // Next corner (X, Y) relative to the centre and f = |corner - centre|^2 - r^2. Moving away
  // from the centre's row (sy == qy) the vertical line comes first iff the corner is outside the
  // circle; moving towards it, iff it is inside: so x comes first iff flip * f > 0. A step in x
  // moves the corner by sx, adding gx = 2 sx dx + 1 to f (and 2 to gx); likewise in y.
  const double dx = static_cast<double>(ix + (sx > 0 ? 1 : 0)) - cu;
  const double dy = static_cast<double>(iy + (sy > 0 ? 1 : 0)) - cv;
  const double flip = sy == qy ? 1.0 : -1.0;
  double f = flip * (dx * dx + dy * dy - r * r);
  double gx = flip * (2.0 * sx * dx + 1.0);
  double gy = flip * (2.0 * sy * dy + 1.0);
  const double two = 2.0 * flip;
  const int nx = rx;
  const int ny = ry;
  while (rx + ry > 0) {
    const bool x_first = rx > 0 && (ry == 0 || f > 0.0);
    if (x_first) {
      f += gx;
      gx += two;
      ix += sx;
      --rx;
    } else {
      f += gy;
      gy += two;
      iy += sy;
      --ry;
    }
    if (!visit(ix, iy)) {
      if (!visit.lethal) return false;
      // Crossing point into the stopping cell, relative to the centre.
      double cross_x;
      double cross_y;
      if (x_first) {
        cross_x = dx + static_cast<double>(sx * (nx - rx - 1));
        cross_y = qy * std::sqrt(std::max(0.0, r * r - cross_x * cross_x));
      } else {
        cross_y = dy + static_cast<double>(sy * (ny - ry - 1));
        cross_x = qx * std::sqrt(std::max(0.0, r * r - cross_y * cross_y));
      }
      const double ax = au - cu;
      const double ay = av - cv;
      const double angle = std::atan2(std::abs(ax * cross_y - ay * cross_x), ax * cross_x + ay * cross_y);
      *stop_distance = r * angle;
      return false;
    }
  }
  return true;
}

/// An arc of radius r about (cu, cv) from (au, av) at angle phi0 sweeping `sweep` (signed,
/// positive counter-clockwise) to (bu, bv), split into pieces at the axis-extreme points.
template <typename Visit>
inline bool walk_arc(double cu, double cv, double r, double phi0, double sweep, double au, double av, double bu,
                     double bv, Visit& visit, double* stop_distance) {
  // Beyond ~1e7 cells of radius |corner - centre|^2 - r^2 loses its precision to cancellation;
  // such an arc is a line to within L^2 / (8 r) < 1e-3 cells for any trajectory shorter than 300
  // cells (60 m at 0.2 m), so walk it as one.
  if (!(r < 1e7)) return walk_line(au, av, bu, bv, visit, stop_distance);
  constexpr double kHalfPi = kPi<double> / 2.0;
  const bool ccw = sweep > 0.0;
  const double q0 = phi0 / kHalfPi;
  const double q1 = (phi0 + sweep) / kHalfPi;
  // Quadrant m holds angles [m, m+1) * pi/2 going ccw, (m, m+1] * pi/2 going cw.
  int m = ccw ? floor_to_int(q0) : -floor_to_int(-q0) - 1;
  // Boundaries strictly inside the sweep: ccw m+1 .. ceil(q1)-1, cw m .. floor(q1)+1.
  const int last = ccw ? -floor_to_int(-q1) - 1 : floor_to_int(q1) + 1;
  int boundaries = ccw ? last - m : m - last + 1;
  boundaries = std::max(0, boundaries);
  double pu = au;
  double pv = av;
  double done = 0.0;  // arc length of the pieces already walked (cell units)
  for (int k = 0; k <= boundaries; ++k) {
    const int mm = positive_mod(m, 4);
    const int qx = (mm == 0 || mm == 3) ? 1 : -1;
    const int qy = mm <= 1 ? 1 : -1;
    const int sx = ccw ? -qy : qy;
    const int sy = ccw ? qx : -qx;
    double eu = bu;
    double ev = bv;
    double boundary_angle = 0.0;
    if (k < boundaries) {
      const int b = ccw ? m + 1 : m;
      boundary_angle = b * kHalfPi;
      switch (positive_mod(b, 4)) {
        case 0:
          eu = cu + r, ev = cv;
          break;
        case 1:
          eu = cu, ev = cv + r;
          break;
        case 2:
          eu = cu - r, ev = cv;
          break;
        default:
          eu = cu, ev = cv - r;
          break;
      }
    }
    double d = 0.0;
    if (!walk_arc_piece(cu, cv, r, pu, pv, eu, ev, qx, qy, sx, sy, visit, &d)) {
      *stop_distance = done + d;
      return false;
    }
    if (k < boundaries) done = r * std::abs(boundary_angle - phi0);
    pu = eu;
    pv = ev;
    m += ccw ? 1 : -1;
  }
  return true;
}

}  // namespace detail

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
    heap_.reserve(keep);
    free_length_.resize(size());
    other_cost_.resize(size());
    terms_.resize(size());
    partial_map_.resize(size());
    order_.resize(size());
    evaluated_.resize(size());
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
    const double v = speed_mps;
    for (ArcTrajectory& traj : trajectories_) {
      Pose2d p;  // vehicle frame: the trajectory starts at the origin heading +x
      double t = 0.0;
      double s = 0.0;
      for (std::uint32_t i = 0; i < traj.segment_count; ++i) {
        ArcSegment& seg = segments_[traj.first_segment + i];
        seg.t_start_s = t;
        seg.start_distance_m = s;
        seg.start = p;
        seg.length_m = v * seg.duration_s;
        if (seg.omega_rps == 0.0) {
          seg.radius_m = 0.0;
          seg.center_x_m = seg.center_y_m = seg.start_angle_rad = 0.0;
          seg.end = {p.x + seg.length_m * std::cos(p.yaw), p.y + seg.length_m * std::sin(p.yaw), p.yaw};
        } else {
          const double signed_r = v / seg.omega_rps;
          seg.radius_m = std::abs(signed_r);
          seg.center_x_m = p.x - signed_r * std::sin(p.yaw);
          seg.center_y_m = p.y + signed_r * std::cos(p.yaw);
          seg.start_angle_rad = p.yaw + (seg.omega_rps > 0.0 ? -0.5 : 0.5) * kPi<double>;
          const double yaw = p.yaw + seg.omega_rps * seg.duration_s;
          seg.end = {seg.center_x_m + signed_r * std::sin(yaw), seg.center_y_m - signed_r * std::cos(yaw), yaw};
        }
        p = seg.end;
        t += seg.duration_s;
        s += seg.length_m;
      }
      traj.end = p;
    }
    // The shared-prefix tree: A1 nodes along the first arc, leaves at the end of the straight.
    for (TreeGroup& group : tree_groups_) {
      const double w1 = group.omega1_rps;
      const double r1 = w1 == 0.0 ? 0.0 : v / w1;  // signed
      group.center_x_m = 0.0;
      group.center_y_m = r1;
      group.radius_m = std::abs(r1);
      for (int k = 0; k < group.node_count; ++k) {
        TreeNode& node = tree_nodes_[static_cast<std::size_t>(group.first_node + k)];
        node.distance_m = v * node.t1_s;
        if (w1 == 0.0) {
          node.pose = {node.distance_m, 0.0, 0.0};
        } else {
          const double yaw = w1 * node.t1_s;
          node.pose = {r1 * std::sin(yaw), r1 - r1 * std::cos(yaw), yaw};
          node.angle_rad = yaw + (w1 > 0.0 ? -0.5 : 0.5) * kPi<double>;
        }
        for (int j = 0; j < node.leaf_count; ++j) {
          TreeLeaf& leaf = tree_leaves_[static_cast<std::size_t>(node.first_leaf + j)];
          const double d2 = v * leaf.t2_s;
          leaf.distance_m = node.distance_m + d2;
          leaf.start = {node.pose.x + d2 * std::cos(node.pose.yaw), node.pose.y + d2 * std::sin(node.pose.yaw),
                        node.pose.yaw};
          const double w3 = -w1;
          leaf.sweep_rad = w3 * leaf.t3_s;
          if (w3 == 0.0 || leaf.t3_s == 0.0) {
            leaf.radius_m = 0.0;
            const double d3 = v * leaf.t3_s;
            leaf.end_x_m = leaf.start.x + d3 * std::cos(leaf.start.yaw);
            leaf.end_y_m = leaf.start.y + d3 * std::sin(leaf.start.yaw);
          } else {
            const double r3 = v / w3;
            leaf.radius_m = std::abs(r3);
            leaf.center_x_m = leaf.start.x - r3 * std::sin(leaf.start.yaw);
            leaf.center_y_m = leaf.start.y + r3 * std::cos(leaf.start.yaw);
            leaf.angle_rad = leaf.start.yaw + (w3 > 0.0 ? -0.5 : 0.5) * kPi<double>;
            const double yaw = leaf.start.yaw + leaf.sweep_rad;
            leaf.end_x_m = leaf.center_x_m + r3 * std::sin(yaw);
            leaf.end_y_m = leaf.center_y_m - r3 * std::cos(yaw);
          }
        }
      }
    }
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
    if (!valid_pose(pose)) {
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
    const GridGeometry& g = costs.geometry();
    OFFROAD_ASSERT(g.resolution_m > 0.0, "cost map resolution must be positive");
    // Cell units relative to the map stay far inside the int range (the walkers use int cells).
    const double pu = pose.x / g.resolution_m - static_cast<double>(g.origin_gx);
    const double pv = pose.y / g.resolution_m - static_cast<double>(g.origin_gy);
    if (!(std::abs(pu) < kMaxCellOffset && std::abs(pv) < kMaxCellOffset)) {
      reset_result(pose, ArcSamplerStatus::kInvalidPose);
      return result_;
    }
    prepare_window(g.resolution_m);
    reset_result(pose, ArcSamplerStatus::kOk);
    result_.target = target;

    // Angles below stay small whatever the caller's yaw (the arc walker splits at multiples of pi/2).
    const Pose2d start{pose.x, pose.y, wrap_angle(pose.yaw)};
    const Eigen::Vector2i pc(floor_to_int(pu), floor_to_int(pv));
    const bool inside = pc.x() - window_half_ >= 0 && pc.y() - window_half_ >= 0 && pc.x() + window_half_ < g.width &&
                        pc.y() + window_half_ < g.height;
    // The heading error is wrapped by an integer rounding of err / 2 pi: a finite but huge target
    // heading (3e38 rad) would overflow it, so the reference heading is wrapped first.
    PathTarget scored = target;
    scored.heading_rad = wrap_angle(target.heading_rad);
    if (inside) {
      score_all<false>(costs, start, scored, pc);
    } else {
      score_all<true>(costs, start, scored, pc);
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
    Pose2d local;
    if (seg->omega_rps == 0.0) {
      const double s = speed_mps_ * tau;
      local = {seg->start.x + s * std::cos(seg->start.yaw), seg->start.y + s * std::sin(seg->start.yaw),
               seg->start.yaw};
    } else {
      const double signed_r = speed_mps_ / seg->omega_rps;
      const double yaw = seg->start.yaw + seg->omega_rps * tau;
      local = {seg->center_x_m + signed_r * std::sin(yaw), seg->center_y_m - signed_r * std::cos(yaw), yaw};
    }
    return to_world(start, local);
  }

  /// World end pose of trajectory `index` from `start` (closed form).
  Pose2d end_pose(int index, const Pose2d& start) const { return to_world(start, trajectory(index).end); }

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
    walk_trajectory(trajectory(index), wrapped, std::cos(wrapped.yaw), std::sin(wrapped.yaw), geometry, visit, &unused);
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

  static bool valid_pose(const Pose2d& p) {
    return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.yaw) && std::abs(p.x) < 1e9 &&
           std::abs(p.y) < 1e9;
  }

  static Pose2d to_world(const Pose2d& start, const Pose2d& local) {
    const double c = std::cos(start.yaw);
    const double s = std::sin(start.yaw);
    return {start.x + c * local.x - s * local.y, start.y + s * local.x + c * local.y,
            wrap_angle(start.yaw + local.yaw)};
  }

  static double linspace(double hi, int n, int i, bool single_is_hi) {
    if (n == 1) return single_is_hi ? hi : 0.0;
    return hi * static_cast<double>(i) / static_cast<double>(n - 1);
  }

  // Builds the speed-independent part of the set: the control sequences (signed omega, duration).
  void build_controls() {
    const double T = params_.horizon_s;
    const double eps = 1e-9 * T;
    struct Key {
      std::array<long long, 6> k;
    };
    std::vector<Key> keys;
    for (ArcFamily family : {ArcFamily::kRightStraightLeft, ArcFamily::kLeftStraightRight}) {
      const double first_sign = family == ArcFamily::kRightStraightLeft ? -1.0 : 1.0;
      for (int io = 0; io < params_.omega_samples; ++io) {
        const double omega = linspace(params_.max_omega_rps, params_.omega_samples, io, true);
        TreeGroup group;
        group.omega1_rps = first_sign * omega;
        group.first_node = static_cast<int>(tree_nodes_.size());
        for (int i1 = 0; i1 < params_.t1_samples; ++i1) {
          const double t1 = linspace(T, params_.t1_samples, i1, false);
          if (T - t1 < -eps) continue;
          TreeNode node;
          node.t1_s = t1;
          node.first_leaf = static_cast<int>(tree_leaves_.size());
          for (int i2 = 0; i2 < params_.t2_samples; ++i2) {
            const double t2 = linspace(T, params_.t2_samples, i2, false);
            double t3 = T - t1 - t2;
            if (t3 < -eps) continue;
            t3 = std::max(0.0, t3);
            TreeLeaf leaf;
            leaf.t2_s = t2;
            leaf.t3_s = t3;
            tree_leaves_.push_back(leaf);
            ++node.leaf_count;
            // Canonical control sequence: drop empty pieces, merge equal neighbours.
            std::array<std::pair<double, double>, 3> seq{};
            int count = 0;
            const std::array<std::pair<double, double>, 3> raw{
                {{first_sign * omega, t1}, {0.0, t2}, {-first_sign * omega, t3}}};
            for (const auto& [w, d] : raw) {
              if (d <= eps) continue;
              if (count > 0 && seq[static_cast<std::size_t>(count - 1)].first == w) {
                seq[static_cast<std::size_t>(count - 1)].second += d;
              } else {
                seq[static_cast<std::size_t>(count++)] = {w, d};
              }
            }
            if (count == 0) continue;  // T = 0 cannot happen (validated), kept for safety
            Key key{};
            key.k.fill(0);
            for (int i = 0; i < count; ++i) {
              const auto& [w, d] = seq[static_cast<std::size_t>(i)];
              key.k[static_cast<std::size_t>(2 * i)] =
                  std::llround(w / params_.max_omega_rps * 1e9) * 4 + 1;  // +1: a piece exists
              key.k[static_cast<std::size_t>(2 * i + 1)] = std::llround(d / T * 1e9);
            }
            if (params_.remove_duplicates) {
              bool seen = false;
              for (const Key& other : keys) seen = seen || other.k == key.k;
              if (seen) continue;
            }
            keys.push_back(key);
            tree_leaves_.back().trajectory = static_cast<int>(trajectories_.size());
            ArcTrajectory traj;
            traj.family = family;
            traj.omega_index = io;
            traj.t1_index = i1;
            traj.t2_index = i2;
            traj.omega_rps = omega;
            traj.t1_s = t1;
            traj.t2_s = t2;
            traj.t3_s = t3;
            traj.first_segment = static_cast<std::uint32_t>(segments_.size());
            traj.segment_count = static_cast<std::uint32_t>(count);
            for (int i = 0; i < count; ++i) {
              ArcSegment seg;
              seg.omega_rps = seq[static_cast<std::size_t>(i)].first;
              seg.duration_s = seq[static_cast<std::size_t>(i)].second;
              segments_.push_back(seg);
            }
            trajectories_.push_back(traj);
          }
          tree_nodes_.push_back(node);
          ++group.node_count;
        }
        // Suffix counts let the walk stop where no trajectory of the set remains.
        for (int k = group.node_count - 1; k >= 0; --k) {
          TreeNode& nd = tree_nodes_[static_cast<std::size_t>(group.first_node + k)];
          int in_node = 0;
          for (int j = nd.leaf_count - 1; j >= 0; --j) {
            TreeLeaf& lf = tree_leaves_[static_cast<std::size_t>(nd.first_leaf + j)];
            in_node += lf.trajectory >= 0 ? 1 : 0;
            lf.members_from = in_node;
          }
          group.members += in_node;
          nd.members_from = group.members;
        }
        tree_groups_.push_back(group);
      }
    }
  }

  void prepare_window(double resolution_m) {
    if (resolution_m == window_resolution_m_) return;
    // A trajectory (length <= V_max * T) stays within this many cells of the start cell.
    window_half_ = static_cast<int>(std::ceil(params_.max_speed_mps * params_.horizon_s / resolution_m)) + 2;
    window_width_ = 2 * window_half_ + 1;
    const std::size_t cells = static_cast<std::size_t>(window_width_) * static_cast<std::size_t>(window_width_);
    stamp_.assign(cells, 0u);
    mark_.assign(cells, std::uint8_t{0});
    mark_stack_.assign(cells, 0);  // a path marks each window cell at most once
    epoch_ = 0;
    window_resolution_m_ = resolution_m;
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

  // Per-cell visitor of evaluate(): de-duplicates through the stamp window, sums costs, stops on
  // a lethal cell or when the running cost can no longer beat the bound.
  template <bool kChecked>
  struct CostVisitor {
    const float* data;
    std::ptrdiff_t stride;
    int width;
    int height;
    float outside;
    std::uint32_t* stamp;
    int window_x0;
    int window_y0;
    int window_width;
    std::uint32_t epoch;
    double sum;
    double bound;
    bool lethal;

    bool operator()(int ix, int iy) {
      std::uint32_t& s = stamp[static_cast<std::ptrdiff_t>(iy - window_y0) * window_width + (ix - window_x0)];
      if (s == epoch) return true;
      s = epoch;
      float c;
      if constexpr (kChecked) {
        c = (ix >= 0 && iy >= 0 && ix < width && iy < height) ? data[static_cast<std::ptrdiff_t>(iy) * stride + ix]
                                                              : outside;
      } else {
        c = data[static_cast<std::ptrdiff_t>(iy) * stride + ix];
      }
      if (!(c < kLethalCost)) {
        lethal = true;
        return false;
      }
      sum += static_cast<double>(c);
      return !(sum > bound);
    }
  };

  // Per-cell visitor of the prefix-tree walk: a cell counts once along the current root-to-leaf
  // path (marks, undone by unwind() when the walk backs up), stops on a lethal cell or the bound.
  template <bool kChecked>
  struct MarkVisitor {
    const float* data;
    std::ptrdiff_t stride;
    int width;
    int height;
    float outside;
    std::uint8_t* mark;
    int* stack;
    int top;
    int window_x0;
    int window_y0;
    int window_width;
    double sum;
    double bound;
    bool lethal;

    bool operator()(int ix, int iy) {
      const int w = (iy - window_y0) * window_width + (ix - window_x0);
      if (mark[w] != 0) return true;
      float c;
      if constexpr (kChecked) {
        c = (ix >= 0 && iy >= 0 && ix < width && iy < height) ? data[static_cast<std::ptrdiff_t>(iy) * stride + ix]
                                                              : outside;
      } else {
        c = data[static_cast<std::ptrdiff_t>(iy) * stride + ix];
      }
      if (!(c < kLethalCost)) {
        lethal = true;
        return false;
      }
      mark[w] = 1;
      stack[top++] = w;
      sum += static_cast<double>(c);
      return !(sum > bound);
    }
    void unwind(int to) {
      while (top > to) mark[stack[--top]] = 0;
    }
  };

  // Walks every segment of `traj` placed at `start` (c, s: cos and sin of its yaw) in cell units.
  template <typename Visit>
  bool walk_trajectory(const ArcTrajectory& traj, const Pose2d& start, double c, double s, const GridGeometry& g,
                       Visit& visit, double* stop_distance_m) const {
    const double inv_res = 1.0 / g.resolution_m;
    const double ou = static_cast<double>(g.origin_gx);
    const double ov = static_cast<double>(g.origin_gy);
    auto to_u = [&](double x, double y) { return (start.x + c * x - s * y) * inv_res - ou; };
    auto to_v = [&](double x, double y) { return (start.y + s * x + c * y) * inv_res - ov; };
    for (std::uint32_t i = 0; i < traj.segment_count; ++i) {
      const ArcSegment& seg = segments_[traj.first_segment + i];
      const double au = to_u(seg.start.x, seg.start.y);
      const double av = to_v(seg.start.x, seg.start.y);
      const double bu = to_u(seg.end.x, seg.end.y);
      const double bv = to_v(seg.end.x, seg.end.y);
      double d = 0.0;
      bool completed;
      if (seg.omega_rps == 0.0) {
        completed = detail::walk_line(au, av, bu, bv, visit, &d);
      } else {
        const double cu = to_u(seg.center_x_m, seg.center_y_m);
        const double cv = to_v(seg.center_x_m, seg.center_y_m);
        completed = detail::walk_arc(cu, cv, seg.radius_m * inv_res, seg.start_angle_rad + start.yaw,
                                     seg.omega_rps * seg.duration_s, au, av, bu, bv, visit, &d);
      }
      if (!completed) {
        *stop_distance_m = seg.start_distance_m + std::min(d * g.resolution_m, seg.length_m);
        return false;
      }
    }
    return true;
  }

  template <bool kChecked>
  void score_all(const CostView& costs, const Pose2d& pose, const PathTarget& target, const Eigen::Vector2i& pc) {
    const GridGeometry& g = costs.geometry();
    const double c = std::cos(pose.yaw);
    const double s = std::sin(pose.yaw);
    const double alpha = params_.curvature_weight / params_.max_omega_rps;
    const double beta = params_.distance_weight;
    const double gamma = params_.heading_weight;
    constexpr double kTwoPi = 2.0 * kPi<double>;
    const bool bearing = params_.heading_reference == HeadingReference::kBearingToTarget;
    const std::size_t keep = static_cast<std::size_t>(params_.keep_best);
    auto heap_less = [](const ArcCandidate& a, const ArcCandidate& b) {
      return a.cost.total < b.cost.total || (a.cost.total == b.cost.total && a.index < b.index);
    };
    heap_.clear();
    double bound = std::numeric_limits<double>::infinity();

    CostVisitor<kChecked> visit{costs.data(),
                                costs.stride(),
                                g.width,
                                g.height,
                                params_.outside_map_cost,
                                stamp_.data(),
                                pc.x() - window_half_,
                                pc.y() - window_half_,
                                window_width_,
                                0u,
                                0.0,
                                0.0,
                                false};
    const std::size_t n = trajectories_.size();
    // Pass 1: the non-map terms from the closed-form end poses. They bound each total from
    // below (map costs are >= 0), so scoring the trajectories with the smallest ones first gives a
    // tight bound early and lets branch and bound skip most of the rest.
    for (std::size_t i = 0; i < n; ++i) {
      const ArcTrajectory& traj = trajectories_[i];
      const double ex = pose.x + c * traj.end.x - s * traj.end.y;
      const double ey = pose.y + s * traj.end.x + c * traj.end.y;
      const double dx = target.point.x() - ex;
      const double dy = target.point.y() - ey;
      const double dist = std::sqrt(dx * dx + dy * dy);
      const double reference = bearing && dist > 0.0 ? std::atan2(dy, dx) : target.heading_rad;
      double herr = pose.yaw + traj.end.yaw - reference;
      herr -= kTwoPi * static_cast<double>(floor_to_int<std::int64_t>(herr / kTwoPi + 0.5));
      ArcCostTerms& terms = terms_[i];
      terms.map = 0.0;
      terms.curvature = alpha * traj.omega_rps;
      terms.distance = beta * dist;
      terms.heading = gamma * std::abs(herr);
      terms.distance_m = dist;
      terms.heading_error_rad = herr;
      other_cost_[i] = terms.curvature + terms.distance + terms.heading;
      free_length_[i] = 0.0;
      partial_map_[i] = 0.0;
      order_[i] = static_cast<int>(i);
    }
    const std::size_t seed = std::min({n, keep, kMaxSeeds});
    std::nth_element(order_.begin(), order_.begin() + static_cast<std::ptrdiff_t>(seed), order_.end(),
                     [this](int a, int b) {
                       return other_cost_[static_cast<std::size_t>(a)] < other_cost_[static_cast<std::size_t>(b)];
                     });

    auto offer = [&](std::size_t i, double map_sum) {
      ++result_.completed;
      free_length_[i] = speed_mps_ * params_.horizon_s;
      ArcCandidate cand;
      cand.index = static_cast<int>(i);
      cand.cost = terms_[i];
      cand.cost.map = map_sum;
      cand.cost.total = map_sum + other_cost_[i];
      cand.free_length_m = free_length_[i];
      if (heap_.size() < keep) {
        heap_.push_back(cand);
        std::push_heap(heap_.begin(), heap_.end(), heap_less);
      } else if (heap_less(cand, heap_.front())) {
        std::pop_heap(heap_.begin(), heap_.end(), heap_less);
        heap_.back() = cand;
        std::push_heap(heap_.begin(), heap_.end(), heap_less);
      }
      if (heap_.size() == keep) bound = heap_.front().cost.total;
    };

    // Pass 2: the seeds, each walked on its own.
    std::fill(evaluated_.begin(), evaluated_.end(), std::uint8_t{0});
    for (std::size_t k = 0; k < seed; ++k) {
      const auto i = static_cast<std::size_t>(order_[k]);
      evaluated_[i] = 1;
      const double other = other_cost_[i];
      if (other > bound) {
        ++result_.pruned;
        continue;
      }
      if (++epoch_ == 0) {  // wrapped: old stamps could collide with new epochs
        std::fill(stamp_.begin(), stamp_.end(), 0u);
        epoch_ = 1;
      }
      visit.epoch = epoch_;
      visit.sum = 0.0;
      visit.bound = bound - other;
      visit.lethal = false;
      double stop = 0.0;
      const bool completed = walk_trajectory(trajectories_[i], pose, c, s, g, visit, &stop);
      partial_map_[i] = visit.sum;
      if (completed) {
        offer(i, visit.sum);
      } else if (visit.lethal) {
        ++result_.lethal;
        free_length_[i] = stop;
      } else {
        ++result_.pruned;
      }
    }

    // Pass 3: all the others over the prefix tree. A trajectory's cells are the union of its
    // A1 prefix, straight prefix and A3; walking the tree depth first walks each shared prefix
    // once (about half the cell visits of walking every trajectory) while marks keep "each
    // cell once" exact along every root-to-leaf path.
    const double inf = std::numeric_limits<double>::infinity();
    const double inv_res = 1.0 / g.resolution_m;
    const double res = g.resolution_m;
    const double ou = static_cast<double>(g.origin_gx);
    const double ov = static_cast<double>(g.origin_gy);
    auto to_u = [&](double x, double y) { return (pose.x + c * x - s * y) * inv_res - ou; };
    auto to_v = [&](double x, double y) { return (pose.y + s * x + c * y) * inv_res - ov; };
    MarkVisitor<kChecked> mv{costs.data(),
                             costs.stride(),
                             g.width,
                             g.height,
                             params_.outside_map_cost,
                             mark_.data(),
                             mark_stack_.data(),
                             0,
                             pc.x() - window_half_,
                             pc.y() - window_half_,
                             window_width_,
                             0.0,
                             inf,
                             false};
    auto lethal_leaf = [&](int t, double free_m, double partial) {
      if (t < 0) return;
      const auto i = static_cast<std::size_t>(t);
      if (evaluated_[i] != 0) return;
      ++result_.lethal;
      free_length_[i] = free_m;
      partial_map_[i] = partial;
    };
    const double u0 = to_u(0.0, 0.0);
    const double v0 = to_v(0.0, 0.0);
    for (const TreeGroup& group : tree_groups_) {
      if (group.members == 0) continue;
      mv.unwind(0);
      mv.sum = 0.0;
      mv.bound = inf;
      mv.lethal = false;
      const double cu1 = to_u(group.center_x_m, group.center_y_m);
      const double cv1 = to_v(group.center_x_m, group.center_y_m);
      const double r1 = group.radius_m * inv_res;
      double a1_lethal_at = mv(floor_to_int(u0), floor_to_int(v0)) ? -1.0 : 0.0;
      for (int k = 0; k < group.node_count; ++k) {
        const TreeNode& node = tree_nodes_[static_cast<std::size_t>(group.first_node + k)];
        if (node.members_from == 0) break;
        if (a1_lethal_at < 0.0 && k > 0) {
          const TreeNode& prev = tree_nodes_[static_cast<std::size_t>(group.first_node + k - 1)];
          const double au = to_u(prev.pose.x, prev.pose.y);
          const double av = to_v(prev.pose.x, prev.pose.y);
          const double bu = to_u(node.pose.x, node.pose.y);
          const double bv = to_v(node.pose.x, node.pose.y);
          double d = 0.0;
          const bool ok = group.omega1_rps == 0.0
                              ? detail::walk_line(au, av, bu, bv, mv, &d)
                              : detail::walk_arc(cu1, cv1, r1, prev.angle_rad + pose.yaw,
                                                 group.omega1_rps * (node.t1_s - prev.t1_s), au, av, bu, bv, mv, &d);
          if (!ok) a1_lethal_at = prev.distance_m + std::min(d * res, node.distance_m - prev.distance_m);
        }
        if (a1_lethal_at >= 0.0) {  // every leaf from this node on shares the lethal prefix
          for (int k2 = k; k2 < group.node_count; ++k2) {
            const TreeNode& n2 = tree_nodes_[static_cast<std::size_t>(group.first_node + k2)];
            for (int j = 0; j < n2.leaf_count; ++j)
              lethal_leaf(tree_leaves_[static_cast<std::size_t>(n2.first_leaf + j)].trajectory, a1_lethal_at, mv.sum);
          }
          break;
        }
        const int top1 = mv.top;
        const double sum1 = mv.sum;
        double straight_lethal_at = -1.0;
        for (int j = 0; j < node.leaf_count; ++j) {
          const TreeLeaf& leaf = tree_leaves_[static_cast<std::size_t>(node.first_leaf + j)];
          if (leaf.members_from == 0) break;
          if (straight_lethal_at < 0.0 && j > 0) {
            const TreeLeaf& prev = tree_leaves_[static_cast<std::size_t>(node.first_leaf + j - 1)];
            double d = 0.0;
            if (!detail::walk_line(to_u(prev.start.x, prev.start.y), to_v(prev.start.x, prev.start.y),
                                   to_u(leaf.start.x, leaf.start.y), to_v(leaf.start.x, leaf.start.y), mv, &d)) {
              straight_lethal_at = prev.distance_m + std::min(d * res, leaf.distance_m - prev.distance_m);
            }
          }
          if (straight_lethal_at >= 0.0) {
            for (int j2 = j; j2 < node.leaf_count; ++j2)
              lethal_leaf(tree_leaves_[static_cast<std::size_t>(node.first_leaf + j2)].trajectory, straight_lethal_at,
                          mv.sum);
            break;
          }
          if (leaf.trajectory < 0) continue;
          const auto i = static_cast<std::size_t>(leaf.trajectory);
          if (evaluated_[i] != 0) continue;
          const double other = other_cost_[i];
          if (other + mv.sum > bound) {
            ++result_.pruned;
            continue;
          }
          const int top2 = mv.top;
          const double sum2 = mv.sum;
          mv.bound = bound - other;
          double d = 0.0;
          bool ok = true;
          if (leaf.t3_s > 0.0) {
            const double au = to_u(leaf.start.x, leaf.start.y);
            const double av = to_v(leaf.start.x, leaf.start.y);
            const double bu = to_u(leaf.end_x_m, leaf.end_y_m);
            const double bv = to_v(leaf.end_x_m, leaf.end_y_m);
            ok = leaf.radius_m == 0.0
                     ? detail::walk_line(au, av, bu, bv, mv, &d)
                     : detail::walk_arc(to_u(leaf.center_x_m, leaf.center_y_m), to_v(leaf.center_x_m, leaf.center_y_m),
                                        leaf.radius_m * inv_res, leaf.angle_rad + pose.yaw, leaf.sweep_rad, au, av, bu,
                                        bv, mv, &d);
          }
          if (ok) {
            offer(i, mv.sum);
          } else if (mv.lethal) {
            ++result_.lethal;
            free_length_[i] = leaf.distance_m + std::min(d * res, speed_mps_ * leaf.t3_s);
            partial_map_[i] = mv.sum;
          } else {
            ++result_.pruned;
          }
          mv.unwind(top2);
          mv.sum = sum2;
          mv.bound = inf;
          mv.lethal = false;
        }
        mv.unwind(top1);
        mv.sum = sum1;
        mv.lethal = false;
      }
    }
    mv.unwind(0);
  }

  void finish() {
    if (!heap_.empty()) {
      auto heap_less = [](const ArcCandidate& a, const ArcCandidate& b) {
        return a.cost.total < b.cost.total || (a.cost.total == b.cost.total && a.index < b.index);
      };
      std::sort_heap(heap_.begin(), heap_.end(), heap_less);
      result_.candidates.assign(heap_.begin(), heap_.end());
      result_.best = result_.candidates.front();
      result_.status = ArcSamplerStatus::kOk;
      result_.advice = SpeedAdvice::kProceed;
      result_.suggested_speed_mps = speed_mps_;
      return;
    }
    // Every trajectory is lethal (nothing was pruned: the bound stays infinite until a free one
    // is found). Rank by the free prefix, then by the non-map terms.
    result_.status = ArcSamplerStatus::kAllLethal;
    const std::size_t n = trajectories_.size();
    for (std::size_t i = 0; i < n; ++i) order_[i] = static_cast<int>(i);
    const std::size_t keep = std::min(n, static_cast<std::size_t>(params_.keep_best));
    std::partial_sort(order_.begin(), order_.begin() + static_cast<std::ptrdiff_t>(keep), order_.end(),
                      [this](int a, int b) {
                        const auto ua = static_cast<std::size_t>(a);
                        const auto ub = static_cast<std::size_t>(b);
                        if (free_length_[ua] != free_length_[ub]) return free_length_[ua] > free_length_[ub];
                        if (other_cost_[ua] != other_cost_[ub]) return other_cost_[ua] < other_cost_[ub];
                        return a < b;
                      });
    const double alpha = params_.curvature_weight / params_.max_omega_rps;
    for (std::size_t k = 0; k < keep; ++k) {
      const auto i = static_cast<std::size_t>(order_[k]);
      ArcCandidate cand;
      cand.index = order_[k];
      cand.lethal = true;
      cand.free_length_m = free_length_[i];
      cand.cost.map = partial_map_[i];
      cand.cost.curvature = alpha * trajectories_[i].omega_rps;
      cand.cost.total = std::numeric_limits<double>::infinity();
      // Distance and heading terms are recomputed for the few reported ones only.
      const Pose2d end = end_pose(cand.index, result_.pose);
      const double dx = result_.target.point.x() - end.x;
      const double dy = result_.target.point.y() - end.y;
      cand.cost.distance_m = std::sqrt(dx * dx + dy * dy);
      cand.cost.distance = params_.distance_weight * cand.cost.distance_m;
      const double reference =
          params_.heading_reference == HeadingReference::kBearingToTarget && cand.cost.distance_m > 0.0
              ? std::atan2(dy, dx)
              : result_.target.heading_rad;
      cand.cost.heading_error_rad = wrap_angle(end.yaw - reference);
      cand.cost.heading = params_.heading_weight * std::abs(cand.cost.heading_error_rad);
      result_.candidates.push_back(cand);
    }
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

  static constexpr double kMaxCellOffset = 1e8;
  static constexpr double kMaxTargetM = 1e9;
  // Trajectories scored on their own before the tree walk, to set the branch-and-bound bound.
  static constexpr std::size_t kMaxSeeds = 32;

  // The set as a tree of shared prefixes, per (family, omega): the first arc A1 with a node at
  // every T1 sample, from each node the straight with a leaf at every T2 sample, and from each
  // leaf the last arc A3. Every trajectory of the set is one leaf (duplicates have trajectory -1).
  struct TreeLeaf {
    int trajectory = -1;
    double t2_s = 0.0;
    double t3_s = 0.0;
    double distance_m = 0.0;  // arc length at `start`
    Pose2d start;             // end of the straight, start of A3 (vehicle frame)
    double center_x_m = 0.0;  // A3 (radius 0: a straight piece, or no A3)
    double center_y_m = 0.0;
    double radius_m = 0.0;
    double angle_rad = 0.0;  // of `start` about the centre
    double sweep_rad = 0.0;
    double end_x_m = 0.0;
    double end_y_m = 0.0;
    int members_from = 0;  // trajectories at this leaf and the following ones of its node
  };
  struct TreeNode {
    double t1_s = 0.0;
    double distance_m = 0.0;
    Pose2d pose;             // end of A1 after t1_s
    double angle_rad = 0.0;  // of `pose` about the A1 centre
    int first_leaf = 0;
    int leaf_count = 0;
    int members_from = 0;  // trajectories in this node and the following ones of its group
  };
  struct TreeGroup {
    double omega1_rps = 0.0;
    double center_x_m = 0.0;
    double center_y_m = 0.0;
    double radius_m = 0.0;
    int first_node = 0;
    int node_count = 0;
    int members = 0;
  };

  ArcSegmentSamplerParams params_;
  PurePursuit pursuit_;
  double speed_mps_ = 0.0;
  std::vector<ArcTrajectory> trajectories_;
  std::vector<ArcSegment> segments_;
  std::vector<TreeGroup> tree_groups_;
  std::vector<TreeNode> tree_nodes_;
  std::vector<TreeLeaf> tree_leaves_;

  // Scratch for evaluate(), sized at construction (or at the first call at a resolution).
  ArcSamplerResult result_;
  std::vector<ArcCandidate> heap_;
  std::vector<double> free_length_;
  std::vector<double> other_cost_;
  std::vector<ArcCostTerms> terms_;
  std::vector<double> partial_map_;
  std::vector<int> order_;
  std::vector<std::uint8_t> evaluated_;
  std::vector<std::uint8_t> mark_;
  std::vector<int> mark_stack_;
  std::vector<std::uint32_t> stamp_;
  std::uint32_t epoch_ = 0;
  double window_resolution_m_ = 0.0;
  int window_half_ = 0;
  int window_width_ = 0;
};

}  // namespace offroad
