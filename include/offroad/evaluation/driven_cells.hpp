#pragma once
/// \file
/// Driven cells: the cells a recorded trajectory crosses, and how many of them the cost map calls
/// lethal (docs/evaluation.md). The vehicle really drove there, so a right map has 0 lethal.
///
/// Which cells a segment crosses (the supercover rule): cell (ix, iy) is the CLOSED square
/// [ix, ix + 1] x [iy, iy + 1] in grid units u = x / res - origin_gx, v = y / res - origin_gy (the
/// computation GridGeometry::cell_of floors). A segment crosses every cell whose closed square it
/// meets. So a point exactly on an edge belongs to both cells beside it, a point exactly on a corner
/// to all four, a diagonal through a corner crosses the two cells that only touch it there, and a
/// segment lying on a grid line crosses both rows (or columns) along it. Why closed: a vehicle
/// centred on an edge is in both cells equally, and the count must not depend on which side a
/// rounding picks; off the grid lines (any real trajectory, almost surely) the rule is just "the
/// cells the segment passes through".

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "offroad/core/grid_geometry.hpp"
#include "offroad/core/grid_view.hpp"

namespace offroad {

/// Cells crossed and how many of them are lethal.
struct DrivenCells {
  long cells = 0;   ///< distinct map cells the trajectory crosses
  long lethal = 0;  ///< of those, the cells whose cost is_lethal()
  DrivenCells& operator+=(const DrivenCells& other) {
    cells += other.cells;
    lethal += other.lethal;
    return *this;
  }
};

/// The recorded trajectory ahead of sample k: positions[k], positions[k + 1], ... while the path
/// length from positions[k] stays within `ahead_m`; the last point is interpolated on the segment
/// where the length reaches `ahead_m` (or the trajectory ends first). Stops before the first
/// non-finite position. `out` is cleared first; empty when k is past the end or positions[k] is
/// not finite; just positions[k] when ahead_m <= 0. Repeated positions are kept.
inline void trajectory_ahead(const std::vector<Eigen::Vector2d>& positions, std::size_t k, double ahead_m,
                             std::vector<Eigen::Vector2d>& out) {
  out.clear();
  if (k >= positions.size() || !positions[k].allFinite()) return;
  out.push_back(positions[k]);
  double left = ahead_m;
  for (std::size_t i = k + 1; i < positions.size() && left > 0.0; ++i) {
    const Eigen::Vector2d& from = positions[i - 1];
    const Eigen::Vector2d& to = positions[i];
    if (!to.allFinite()) return;
    const double length = (to - from).norm();
    if (length <= left) {
      out.push_back(to);
      left -= length;
    } else {
      out.push_back(from + (to - from) * (left / length));
      return;
    }
  }
}

namespace detail {

/// One crossed cell and when the polyline first reached it (segment, then order within it).
struct CrossedCell {
  int ix;
  int iy;
  std::size_t order;
};

/// Appends the cells of `g` whose closed squares meet the segment a -> b (grid units), in order
/// of travel: column by column along u, each column's cells along v.
inline void append_segment_cells(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const GridGeometry& g,
                                 std::vector<CrossedCell>& out) {
  const double u_lo = std::min(a.x(), b.x());
  const double u_hi = std::max(a.x(), b.x());
  // Closed squares: column ix meets [u_lo, u_hi] when ix <= u_hi and ix + 1 >= u_lo. Clamped to the
  // map in double first, so absurd coordinates never overflow an int.
  const double first = std::max(std::ceil(u_lo) - 1.0, 0.0);
  const double last = std::min(std::floor(u_hi), static_cast<double>(g.width - 1));
  if (first > last) return;
  const int c0 = static_cast<int>(first);
  const int c1 = static_cast<int>(last);
  const bool forward_u = b.x() >= a.x();
  const bool forward_v = b.y() >= a.y();
  const double du = b.x() - a.x();
  const double slope = du != 0.0 ? (b.y() - a.y()) / du : 0.0;
  const auto v_at = [&](double u) {
    if (u == a.x()) return a.y();  // endpoints exactly, so a column boundary at an endpoint is exact
    if (u == b.x()) return b.y();
    return a.y() + (u - a.x()) * slope;
  };
  for (int step = 0; step <= c1 - c0; ++step) {
    const int ix = forward_u ? c0 + step : c1 - step;
    double v_lo = std::min(a.y(), b.y());
    double v_hi = std::max(a.y(), b.y());
    if (du != 0.0) {
      const double va = v_at(std::max(u_lo, static_cast<double>(ix)));
      const double vb = v_at(std::min(u_hi, static_cast<double>(ix) + 1.0));
      v_lo = std::min(va, vb);
      v_hi = std::max(va, vb);
    }
    const double r_first = std::max(std::ceil(v_lo) - 1.0, 0.0);
    const double r_last = std::min(std::floor(v_hi), static_cast<double>(g.height - 1));
    if (r_first > r_last) continue;
    const int r0 = static_cast<int>(r_first);
    const int r1 = static_cast<int>(r_last);
    for (int r = 0; r <= r1 - r0; ++r) {
      const int iy = forward_v ? r0 + r : r1 - r;
      out.push_back(CrossedCell{ix, iy, out.size()});
    }
  }
}

}  // namespace detail

/// Every cell of `costs` that the polyline crosses (the closed-square supercover rule of the file
/// comment), inside the map, each once however many segments cross it; `lethal` counts those whose
/// cost is_lethal(). A single point crosses the cells whose closed squares hold it. Segments with a
/// non-finite end are skipped. `cells_out` (optional) receives the cells (ix, iy) in order of first
/// crossing. Allocates its scratch (once per call, proportional to the cells crossed).
inline DrivenCells count_driven_cells(const CostView& costs, const std::vector<Eigen::Vector2d>& polyline,
                                      std::vector<Eigen::Vector2i>* cells_out = nullptr) {
  if (cells_out != nullptr) cells_out->clear();
  const GridGeometry& g = costs.geometry();
  const auto to_grid = [&](const Eigen::Vector2d& p) {
    return Eigen::Vector2d(p.x() / g.resolution_m - static_cast<double>(g.origin_gx),
                           p.y() / g.resolution_m - static_cast<double>(g.origin_gy));
  };
  std::vector<detail::CrossedCell> crossed;
  for (std::size_t i = 0; i < polyline.size(); ++i) {
    const std::size_t j = polyline.size() == 1 ? 0 : i + 1;
    if (j >= polyline.size()) break;
    if (!polyline[i].allFinite() || !polyline[j].allFinite()) continue;
    detail::append_segment_cells(to_grid(polyline[i]), to_grid(polyline[j]), g, crossed);
  }
  // Each cell once, at its first crossing: sort by cell then order, keep the first of each cell,
  // and restore the order of crossing.
  std::sort(crossed.begin(), crossed.end(), [](const detail::CrossedCell& l, const detail::CrossedCell& r) {
    return l.iy != r.iy ? l.iy < r.iy : l.ix != r.ix ? l.ix < r.ix : l.order < r.order;
  });
  crossed.erase(std::unique(crossed.begin(), crossed.end(),
                            [](const detail::CrossedCell& l, const detail::CrossedCell& r) {
                              return l.ix == r.ix && l.iy == r.iy;
                            }),
                crossed.end());
  std::sort(crossed.begin(), crossed.end(),
            [](const detail::CrossedCell& l, const detail::CrossedCell& r) { return l.order < r.order; });
  DrivenCells result;
  result.cells = static_cast<long>(crossed.size());
  for (const detail::CrossedCell& c : crossed) {
    result.lethal += is_lethal(costs(c.ix, c.iy)) ? 1 : 0;
    if (cells_out != nullptr) cells_out->push_back(Eigen::Vector2i(c.ix, c.iy));
  }
  return result;
}

}  // namespace offroad
