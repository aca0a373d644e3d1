#pragma once
/// \file
/// Solid obstacles of the simulated worlds: vertical frustums (traffic cones, tree trunks, brush,
/// posts) and axis-aligned ellipsoids (rocks, tree canopies), with exact ray intersection.

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <optional>

namespace offroad::sim {

/// What an obstacle represents (for figures and statistics; the geometry is in the shape).
enum class ObstacleKind : std::uint8_t { kCone, kTree, kCanopy, kRock, kBrush, kPost };

/// The two solid primitives.
enum class ObstacleShape : std::uint8_t {
  /// Vertical truncated cone: base circle of radius_bottom_m at position_m, top circle of
  /// radius_top_m at height_m above it. A cylinder when both radii are equal.
  kFrustum,
  /// Axis-aligned ellipsoid centred at position_m with semi-axes semi_axes_m.
  kEllipsoid,
};

/// One solid obstacle in world coordinates (metres).
struct Obstacle {
  ObstacleShape shape = ObstacleShape::kFrustum;
  ObstacleKind kind = ObstacleKind::kPost;
  /// Frustum: centre of the base circle. Ellipsoid: centre.
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  double radius_bottom_m = 0.0;
  double radius_top_m = 0.0;
  double height_m = 0.0;
  Eigen::Vector3d semi_axes_m = Eigen::Vector3d::Zero();
  /// False for parts that stay above the vehicle (a canopy): seen by the lidar, never hit.
  bool collides = true;

  static Obstacle frustum(ObstacleKind kind, const Eigen::Vector3d& base_centre_m, double radius_bottom_m,
                          double radius_top_m, double height_m) {
    Obstacle o;
    o.shape = ObstacleShape::kFrustum;
    o.kind = kind;
    o.position_m = base_centre_m;
    o.radius_bottom_m = radius_bottom_m;
    o.radius_top_m = radius_top_m;
    o.height_m = height_m;
    return o;
  }
  static Obstacle ellipsoid(ObstacleKind kind, const Eigen::Vector3d& centre_m, const Eigen::Vector3d& semi_axes_m) {
    Obstacle o;
    o.shape = ObstacleShape::kEllipsoid;
    o.kind = kind;
    o.position_m = centre_m;
    o.semi_axes_m = semi_axes_m;
    return o;
  }

  /// Radius of the vertical circle that contains the obstacle's horizontal footprint (exact for
  /// frustums and for ellipsoids with equal horizontal semi-axes).
  double footprint_radius_m() const {
    return shape == ObstacleShape::kFrustum ? std::max(radius_bottom_m, radius_top_m)
                                            : std::max(semi_axes_m.x(), semi_axes_m.y());
  }
  double bottom_z_m() const {
    return shape == ObstacleShape::kFrustum ? position_m.z() : position_m.z() - semi_axes_m.z();
  }
  double top_z_m() const {
    return shape == ObstacleShape::kFrustum ? position_m.z() + height_m : position_m.z() + semi_axes_m.z();
  }

  /// Smallest t in [t_min, t_max] where origin + t * direction enters the solid, if any.
  /// `direction` need not be unit length (t is then in its units).
  std::optional<double> intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double t_min,
                                  double t_max) const {
    return shape == ObstacleShape::kFrustum ? intersect_frustum(origin, direction, t_min, t_max)
                                            : intersect_ellipsoid(origin, direction, t_min, t_max);
  }

 private:
  // Smallest root of a t^2 + b t + c in [lo, hi] (numerically stable form).
  static std::optional<double> smallest_root(double a, double b, double c, double lo, double hi) {
    if (std::abs(a) < 1e-300) {
      if (b == 0.0) return std::nullopt;
      const double t = -c / b;
      if (t >= lo && t <= hi) return t;
      return std::nullopt;
    }
    const double disc = b * b - 4.0 * a * c;
    if (disc < 0.0) return std::nullopt;
    const double q = -0.5 * (b + std::copysign(std::sqrt(disc), b));
    double t0 = q / a;
    double t1 = q != 0.0 ? c / q : t0;
    if (t0 > t1) std::swap(t0, t1);
    if (t0 >= lo && t0 <= hi) return t0;
    if (t1 >= lo && t1 <= hi) return t1;
    return std::nullopt;
  }

  std::optional<double> intersect_ellipsoid(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                                            double t_min, double t_max) const {
    const Eigen::Vector3d o = (origin - position_m).cwiseQuotient(semi_axes_m);
    const Eigen::Vector3d d = direction.cwiseQuotient(semi_axes_m);
    const double c = o.squaredNorm() - 1.0;
    if (c <= 0.0) return t_min;  // origin inside
    return smallest_root(d.squaredNorm(), 2.0 * o.dot(d), c, t_min, t_max);
  }

  std::optional<double> intersect_frustum(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double t_min,
                                          double t_max) const {
    // Clip to the slab 0 <= z <= height (relative to the base).
    const double oz = origin.z() - position_m.z();
    const double dz = direction.z();
    double lo = t_min, hi = t_max;
    if (dz == 0.0) {
      if (oz < 0.0 || oz > height_m) return std::nullopt;
    } else {
      double ta = (0.0 - oz) / dz, tb = (height_m - oz) / dz;
      if (ta > tb) std::swap(ta, tb);
      lo = std::max(lo, ta);
      hi = std::min(hi, tb);
    }
    if (lo > hi) return std::nullopt;
    const double ox = origin.x() - position_m.x();
    const double oy = origin.y() - position_m.y();
    const double dx = direction.x(), dy = direction.y();
    const double k = (radius_top_m - radius_bottom_m) / height_m;  // dr/dz
    // Inside at lo (entering through a cap, or starting inside): the hit is at lo.
    const auto inside = [&](double t) {
      const double x = ox + t * dx, y = oy + t * dy, r = radius_bottom_m + k * (oz + t * dz);
      return x * x + y * y <= r * r;
    };
    if (inside(lo)) return lo;
    // Lateral surface: x^2 + y^2 = (r0 + k z)^2.
    const double rz0 = radius_bottom_m + k * oz;
    const double a = dx * dx + dy * dy - k * k * dz * dz;
    const double b = 2.0 * (ox * dx + oy * dy - k * rz0 * dz);
    const double c = ox * ox + oy * oy - rz0 * rz0;
    return smallest_root(a, b, c, lo, hi);
  }
};

}  // namespace offroad::sim
