#pragma once
/// \file
/// Dense grids exchanged between components (height layers, cost maps) and how their cells sit in
/// the world. Conventions (docs/conventions.md): element (iy, ix), row-major; cell (ix, iy) covers
/// world [x0 + ix*res, x0 + (ix+1)*res) x [y0 + iy*res, y0 + (iy+1)*res) where (x0, y0) is the
/// corner of cell (0, 0), which is global cell (origin_gx, origin_gy).

#include <Eigen/Core>
#include <cstdint>
#include <limits>

#include "offroad/core/math.hpp"

namespace offroad {

/// Row-major dense array with element (iy, ix): the layout of the exported .npy files.
template <typename T>
using GridArray = Eigen::Array<T, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// Cost of a cell that must never be entered. Any cost that is not `< kLethalCost` (including
/// NaN) is lethal, see is_lethal().
inline constexpr float kLethalCost = std::numeric_limits<float>::infinity();

/// True for cells a planner must not enter (infinite or NaN cost).
inline bool is_lethal(float cost) { return !(cost < kLethalCost); }

/// Placement of a dense width x height grid in the world.
struct GridGeometry {
  int width = 0;
  int height = 0;
  double resolution_m = 1.0;
  /// Global cell index of the grid's cell (0, 0): gx = floor(x / resolution_m).
  std::int64_t origin_gx = 0;
  std::int64_t origin_gy = 0;

  double origin_x_m() const { return static_cast<double>(origin_gx) * resolution_m; }
  double origin_y_m() const { return static_cast<double>(origin_gy) * resolution_m; }

  /// Cell containing world point (x, y); may lie outside [0, width) x [0, height).
  Eigen::Vector2i cell_of(double x, double y) const {
    return {static_cast<int>(floor_to_int<std::int64_t>(x / resolution_m) - origin_gx),
            static_cast<int>(floor_to_int<std::int64_t>(y / resolution_m) - origin_gy)};
  }
  bool contains(int ix, int iy) const { return ix >= 0 && iy >= 0 && ix < width && iy < height; }

  /// World position of the centre of cell (ix, iy).
  Eigen::Vector2d cell_center(int ix, int iy) const {
    return {(static_cast<double>(origin_gx + ix) + 0.5) * resolution_m,
            (static_cast<double>(origin_gy + iy) + 0.5) * resolution_m};
  }

  /// The vehicle-centred geometry of an n x n view around world point (x, y) (docs/conventions.md):
  /// view cell (ix, iy) is global cell (floor(x/res) - n/2 + ix, floor(y/res) - n/2 + iy).
  static GridGeometry centred_on(double x, double y, int n, double resolution_m) {
    GridGeometry g;
    g.width = n;
    g.height = n;
    g.resolution_m = resolution_m;
    g.origin_gx = floor_to_int<std::int64_t>(x / resolution_m) - n / 2;
    g.origin_gy = floor_to_int<std::int64_t>(y / resolution_m) - n / 2;
    return g;
  }
};

}  // namespace offroad
