#pragma once
/// \file
/// Exact cell traversal of the sampler's lines and arcs (not API: included only from planning/).

#include <algorithm>
#include <cmath>

#include "offroad/core/grid_geometry.hpp"
#include "offroad/core/math.hpp"
#include "offroad/core/pose2.hpp"

namespace offroad::detail {

/// Places vehicle-frame points (x forward, y left, metres) of a trajectory starting at a pose in a
/// grid's cell units: rotate by the pose's yaw, translate by its position, scale by 1 / resolution
/// and subtract the map origin, so cell (ix, iy) is [ix, ix+1) x [iy, iy+1).
struct ArcCellFrame {
  double x_m;
  double y_m;
  double yaw_rad;
  double cos_yaw;
  double sin_yaw;
  double resolution_m;
  double inv_resolution;
  double origin_u;
  double origin_v;

  static ArcCellFrame of(const Pose2d& start, const GridGeometry& geometry) {
    return {start.x,
            start.y,
            start.yaw,
            std::cos(start.yaw),
            std::sin(start.yaw),
            geometry.resolution_m,
            1.0 / geometry.resolution_m,
            static_cast<double>(geometry.origin_gx),
            static_cast<double>(geometry.origin_gy)};
  }

  double u(double x, double y) const { return (x_m + cos_yaw * x - sin_yaw * y) * inv_resolution - origin_u; }
  double v(double x, double y) const { return (y_m + sin_yaw * x + cos_yaw * y) * inv_resolution - origin_v; }
};

/// Cell-traversal walkers in the cell units of ArcCellFrame. Each calls visit(ix, iy) for every
/// cell the curve passes through, in order, starting with the cell of its first point; visit
/// returns false to stop the walk. On a stop with visit.lethal set, *stop_distance receives the
/// curve length (cell units) from the start to the entry into the cell that stopped it.
/// Consecutive calls may repeat a cell where one piece ends and the next starts; the visitor
/// de-duplicates.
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
    // well predicted, and masks would lengthen the loop-carried chain (docs/sampler.md).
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

/// One line or arc piece of a trajectory in the vehicle frame, from (ax, ay) to (bx, by), walked
/// in the cell units of `frame`. An arc (straight false) has its centre, radius, the angle of
/// its start about the centre and its signed sweep; a straight piece ignores them.
template <typename Visit>
inline bool walk_piece(const ArcCellFrame& frame, double ax, double ay, double bx, double by, bool straight,
                       double center_x, double center_y, double radius_m, double start_angle_rad, double sweep_rad,
                       Visit& visit, double* stop_cells) {
  const double au = frame.u(ax, ay);
  const double av = frame.v(ax, ay);
  const double bu = frame.u(bx, by);
  const double bv = frame.v(bx, by);
  if (straight) return walk_line(au, av, bu, bv, visit, stop_cells);
  return walk_arc(frame.u(center_x, center_y), frame.v(center_x, center_y), radius_m * frame.inv_resolution,
                  start_angle_rad + frame.yaw_rad, sweep_rad, au, av, bu, bv, visit, stop_cells);
}

}  // namespace offroad::detail
