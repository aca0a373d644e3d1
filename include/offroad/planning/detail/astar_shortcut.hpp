#pragma once
/// \file
/// The line-of-sight shortcut of an AStarGrid path (not API).

#include <Eigen/Core>
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <vector>

#include "offroad/core/grid_geometry.hpp"
#include "offroad/planning/detail/astar_cell_grid.hpp"

namespace offroad::detail {

/// True when the segment between the centres of cells a and b crosses only free cells whose half
/// step cost is at most `max_half_cost`. Cells are visited as a supercover: a segment through a
/// cell corner checks both cells beside the corner, so it never squeezes between diagonal obstacles.
inline bool astar_line_clear(const AStarHalfCostGrid& grid, const Eigen::Vector2i& a, const Eigen::Vector2i& b,
                             float max_half_cost) {
  const int nx = std::abs(b.x() - a.x());
  const int ny = std::abs(b.y() - a.y());
  const int sx = b.x() > a.x() ? 1 : -1;
  const int sy = b.y() > a.y() ? 1 : -1;
  int x = a.x();
  int y = a.y();
  auto ok = [&](int cx, int cy) {
    const float c = grid.at(cx, cy);
    return c < kLethalCost && c <= max_half_cost;
  };
  for (int ix = 0, iy = 0; ix < nx || iy < ny;) {
    const std::int64_t decision =
        static_cast<std::int64_t>(1 + 2 * ix) * ny - static_cast<std::int64_t>(1 + 2 * iy) * nx;
    if (decision == 0) {
      if (!ok(x + sx, y) || !ok(x, y + sy)) return false;
      x += sx;
      y += sy;
      ++ix;
      ++iy;
    } else if (decision < 0) {
      x += sx;
      ++ix;
    } else {
      y += sy;
      ++iy;
    }
    if (!ok(x, y)) return false;
  }
  return true;
}

/// Index of the path cell that the shortcut jumps to from cells[anchor] (anchor + 1 < cells.size()):
/// the farthest later cell in sight, its segment through no cell costlier than the costliest path
/// cell of the stretch it replaces (anchor to it). The scan goes on past cells out of sight: a cell
/// hidden behind an obstacle does not hide the ones after it, and jumping farther keeps fewer
/// points. The next cell is taken when nothing later is in sight (an A* step is always allowed).
inline std::size_t astar_shortcut_reach(const AStarHalfCostGrid& grid, const std::vector<Eigen::Vector2i>& cells,
                                        std::size_t anchor) {
  std::size_t reach = anchor + 1;
  float stretch_max_half_cost = std::max(grid.at(cells[anchor]), grid.at(cells[reach]));
  for (std::size_t j = anchor + 2; j < cells.size(); ++j) {
    stretch_max_half_cost = std::max(stretch_max_half_cost, grid.at(cells[j]));
    if (astar_line_clear(grid, cells[anchor], cells[j], stretch_max_half_cost)) reach = j;
  }
  return reach;
}

/// Greedy line-of-sight shortcut of a path of at least one cell: appends to `shortcut` the world
/// centre of the first cell, then of each cell astar_shortcut_reach() jumps to, up to the last one.
inline void astar_shortcut(const AStarHalfCostGrid& grid, const GridGeometry& geometry,
                           const std::vector<Eigen::Vector2i>& cells, std::vector<Eigen::Vector2d>& shortcut) {
  shortcut.push_back(geometry.cell_center(cells[0].x(), cells[0].y()));
  for (std::size_t anchor = 0; anchor + 1 < cells.size();) {
    anchor = astar_shortcut_reach(grid, cells, anchor);
    shortcut.push_back(geometry.cell_center(cells[anchor].x(), cells[anchor].y()));
  }
}

}  // namespace offroad::detail
