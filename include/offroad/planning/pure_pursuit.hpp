#pragma once
/// \file
/// Pure pursuit along a path of world points: the target point at a lookahead distance and the
/// classic curvature command. The paper uses it twice: as the baseline controller it compares
/// against (it cuts corners and knows nothing of the cost map), and to pick the target point that
/// the ArcSegmentSampler scores its trajectories against (lookahead T * V_max).

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <iterator>
#include <limits>
#include <optional>
#include <type_traits>
#include <utility>

#include "offroad/core/error.hpp"
#include "offroad/core/pose2.hpp"

namespace offroad {

/// Non-owning view of a path: consecutive world points (x, y) in metres, e.g. the
/// `std::vector<Eigen::Vector2d>` an A* search returns. Any contiguous range of `Eigen::Vector2d`
/// converts implicitly, so callers pass their container as it is.
class PathView {
 public:
  PathView() = default;
  PathView(const Eigen::Vector2d* data, std::size_t size) : data_(data), size_(size) {}
  /// Any contiguous range of Eigen::Vector2d (std::vector, std::array, C array, ...).
  template <
      typename Range,
      typename = std::enable_if_t<
          !std::is_same_v<std::decay_t<Range>, PathView> &&
          std::is_same_v<std::remove_cv_t<std::remove_pointer_t<decltype(std::data(std::declval<const Range&>()))>>,
                         Eigen::Vector2d>>>
  PathView(const Range& range)  // NOLINT(google-explicit-constructor): a view converts implicitly
      : data_(std::data(range)), size_(static_cast<std::size_t>(std::size(range))) {}

  const Eigen::Vector2d* data() const { return data_; }
  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  const Eigen::Vector2d& operator[](std::size_t i) const { return data_[i]; }
  const Eigen::Vector2d* begin() const { return data_; }
  const Eigen::Vector2d* end() const { return data_ + size_; }

 private:
  const Eigen::Vector2d* data_ = nullptr;
  std::size_t size_ = 0;
};

/// The point pure pursuit steers to, with the path's direction there.
struct PathTarget {
  Eigen::Vector2d point = Eigen::Vector2d::Zero();
  /// Direction of the path at the target (the tangent of its segment), radians.
  double heading_rad = 0.0;
  /// Index i of the path segment [i, i+1] holding the target (0 for a one-point path).
  std::size_t segment = 0;
  /// True when the path ended inside the lookahead circle: the target is the path's last point.
  bool at_path_end = false;
};

/// The classic pure-pursuit command for one control cycle.
struct PurePursuitCommand {
  /// Curvature of the circle through the vehicle (tangent to its heading) and the target, 1/m;
  /// positive turns left.
  double curvature_1pm = 0.0;
  double v_mps = 0.0;
  /// v * curvature, clamped to +-max_omega_rps.
  double omega_rps = 0.0;
  PathTarget target;
};

struct PurePursuitParams {
  /// Lookahead distance, m. The paper's sampler uses T * V_max = 3 s * 4.5 m/s.
  double lookahead_m = 13.5;
  /// |omega| limit of the command, rad/s (infinity: no limit).
  double max_omega_rps = std::numeric_limits<double>::infinity();

  void validate() const {
    require(lookahead_m > 0.0 && std::isfinite(lookahead_m), "lookahead_m", "must be positive and finite");
    require(max_omega_rps > 0.0, "max_omega_rps", "must be positive (infinity for no limit)");
  }
};

/// Pure pursuit (Coulter 1992): the target is where the path, walked forward from the point
/// closest to the vehicle, first leaves the circle of radius lookahead_m around the vehicle; the
/// command is the arc through that target, curvature 2 y / d^2 with y its lateral offset in the
/// vehicle frame and d its distance. Non-finite path points are skipped. Allocates nothing.
class PurePursuit {
 public:
  explicit PurePursuit(const PurePursuitParams& params = {}) : params_(params) { params_.validate(); }

  const PurePursuitParams& params() const { return params_; }

  /// Target point on `path` for a vehicle at `pose`; std::nullopt when the path has no finite
  /// point or the pose is not finite.
  std::optional<PathTarget> target(const Pose2d& pose, PathView path) const {
    return target_point(pose, path, params_.lookahead_m);
  }

  /// The pure-pursuit command at speed `v_mps`; std::nullopt when there is no target.
  std::optional<PurePursuitCommand> command(const Pose2d& pose, PathView path, double v_mps) const {
    const std::optional<PathTarget> t = target(pose, path);
    if (!t) return std::nullopt;
    PurePursuitCommand cmd;
    cmd.target = *t;
    cmd.v_mps = v_mps;
    cmd.curvature_1pm = curvature_to(pose, t->point);
    cmd.omega_rps = std::clamp(v_mps * cmd.curvature_1pm, -params_.max_omega_rps, params_.max_omega_rps);
    return cmd;
  }

  /// Curvature of the arc that leaves `pose` along its heading and passes through `point`:
  /// 2 y / d^2 (0 when the point coincides with the vehicle).
  static double curvature_to(const Pose2d& pose, const Eigen::Vector2d& point) {
    const double dx = point.x() - pose.x;
    const double dy = point.y() - pose.y;
    const double d2 = dx * dx + dy * dy;
    if (!(d2 > 0.0)) return 0.0;
    const double lateral = -std::sin(pose.yaw) * dx + std::cos(pose.yaw) * dy;
    return 2.0 * lateral / d2;
  }

  /// The target point for an arbitrary lookahead (what target() calls).
  static std::optional<PathTarget> target_point(const Pose2d& pose, PathView path, double lookahead_m) {
    if (!std::isfinite(pose.x) || !std::isfinite(pose.y) || !std::isfinite(pose.yaw)) return std::nullopt;
    const Eigen::Vector2d p(pose.x, pose.y);
    const std::size_t n = path.size();
    const ClosestSegment closest = closest_segment(p, path);
    if (closest.first == n) return std::nullopt;

    PathTarget out;
    if (closest.start == n) {  // one distinct point: steer straight at it
      out.point = path[closest.first];
      const Eigen::Vector2d d = out.point - p;
      out.heading_rad = d.squaredNorm() > 0.0 ? std::atan2(d.y(), d.x()) : pose.yaw;
      out.segment = closest.first;
      out.at_path_end = true;
      return out;
    }
    const double l2 = lookahead_m * lookahead_m;
    if (closest.distance2 >= l2) {  // the vehicle is farther than the lookahead from the path: rejoin it
      out.point = closest.point;
      out.heading_rad = heading_of(path, closest.start, closest.end);
      out.segment = closest.start;
      return out;
    }
    return lookahead_exit(p, path, closest, l2);
  }

 private:
  /// The point of the path closest to the vehicle, on the segment [start, end] between two finite
  /// points (first one wins ties: the path's start); start == path.size() when no segment has a
  /// length. `first` is the first finite point, `last_start`/`last_end` the last segment.
  struct ClosestSegment {
    std::size_t first = 0;
    std::size_t start = 0;
    std::size_t end = 0;
    std::size_t last_start = 0;
    std::size_t last_end = 0;
    Eigen::Vector2d point = Eigen::Vector2d::Zero();
    double distance2 = 0.0;
  };

  static bool finite_at(PathView path, std::size_t i) {
    return std::isfinite(path[i].x()) && std::isfinite(path[i].y());
  }

  /// The first index >= i of a finite point (path.size() when none): non-finite points are skipped.
  static std::size_t next_finite(PathView path, std::size_t i) {
    while (i < path.size() && !finite_at(path, i)) ++i;
    return i;
  }

  static double heading_of(PathView path, std::size_t i, std::size_t j) {
    const Eigen::Vector2d d = path[j] - path[i];
    return std::atan2(d.y(), d.x());
  }

  static ClosestSegment closest_segment(const Eigen::Vector2d& p, PathView path) {
    const std::size_t n = path.size();
    ClosestSegment c;
    c.first = next_finite(path, 0);
    c.start = c.end = c.last_start = c.last_end = n;
    if (c.first == n) return c;
    c.distance2 = std::numeric_limits<double>::infinity();
    c.point = path[c.first];
    for (std::size_t i = c.first, j = next_finite(path, c.first + 1); j < n; i = j, j = next_finite(path, j + 1)) {
      const Eigen::Vector2d seg = path[j] - path[i];
      const double len2 = seg.squaredNorm();
      if (!(len2 > 0.0)) continue;
      c.last_start = i;
      c.last_end = j;
      const double t = std::clamp((p - path[i]).dot(seg) / len2, 0.0, 1.0);
      const Eigen::Vector2d q = path[i] + t * seg;
      const double d2 = (q - p).squaredNorm();
      if (d2 < c.distance2) {
        c.distance2 = d2;
        c.start = i;
        c.end = j;
        c.point = q;
      }
    }
    return c;
  }

  /// Walks forward from the closest point to the first exit from the lookahead circle (radius²
  /// `l2`, the closest point inside it); the path's last point when the path ends inside.
  static PathTarget lookahead_exit(const Eigen::Vector2d& p, PathView path, const ClosestSegment& closest, double l2) {
    const std::size_t n = path.size();
    PathTarget out;
    Eigen::Vector2d q = closest.point;
    for (std::size_t i = closest.start, j = closest.end; j < n; i = j, j = next_finite(path, j + 1)) {
      const Eigen::Vector2d b = path[j];
      if ((b - p).squaredNorm() >= l2) {
        const Eigen::Vector2d d = b - q;
        const Eigen::Vector2d f = q - p;
        const double a = d.squaredNorm();
        const double half_b = f.dot(d);
        const double c = f.squaredNorm() - l2;  // < 0: q is inside the circle
        const double disc = std::max(0.0, half_b * half_b - a * c);
        const double s = std::clamp((-half_b + std::sqrt(disc)) / a, 0.0, 1.0);
        out.point = q + s * d;
        out.heading_rad = heading_of(path, i, j);
        out.segment = i;
        return out;
      }
      q = b;
    }
    out.point = path[closest.last_end];
    out.heading_rad = heading_of(path, closest.last_start, closest.last_end);
    out.segment = closest.last_start;
    out.at_path_end = true;
    return out;
  }

  PurePursuitParams params_;
};

}  // namespace offroad
