#pragma once
/// \file
/// The per-cell visitors the sampler's walkers call (not API: included only from planning/).

#include <cstddef>
#include <cstdint>

#include "offroad/core/grid_geometry.hpp"
#include "offroad/core/grid_view.hpp"

namespace offroad::detail {

/// The cost map as the visitors read it. kChecked: the walk may leave the map, so every cell is
/// bounds-checked and one outside costs outside_cost; unchecked when the whole window is inside.
template <bool kChecked>
struct ArcCellCosts {
  const float* data;
  std::ptrdiff_t stride;
  int width;
  int height;
  float outside_cost;

  static ArcCellCosts of(const CostView& costs, float outside_cost) {
    const GridGeometry& geometry = costs.geometry();
    return {costs.data(), costs.stride(), geometry.width, geometry.height, outside_cost};
  }

  float operator()(int ix, int iy) const {
    if constexpr (kChecked) {
      return (ix >= 0 && iy >= 0 && ix < width && iy < height) ? data[static_cast<std::ptrdiff_t>(iy) * stride + ix]
                                                               : outside_cost;
    } else {
      return data[static_cast<std::ptrdiff_t>(iy) * stride + ix];
    }
  }
};

/// The square of cells around the start cell that every trajectory stays in, where the visitors
/// keep their "already counted" state: cell (ix, iy) is entry (iy - y0) * width + (ix - x0).
struct ArcCellWindow {
  int x0;
  int y0;
  int width;
};

/// Visitor of one trajectory walked on its own: a cell counts once per trajectory (a stamp equal
/// to the trajectory's epoch, so nothing is cleared between trajectories), the walk stops on a
/// lethal cell (lethal set) or as soon as the running sum exceeds bound.
template <bool kChecked>
struct ArcStampVisitor {
  ArcCellCosts<kChecked> costs;
  ArcCellWindow window;
  std::uint32_t* stamps;
  std::uint32_t epoch = 0;
  double sum = 0.0;
  double bound = 0.0;
  bool lethal = false;

  bool operator()(int ix, int iy) {
    std::uint32_t& stamp = stamps[static_cast<std::ptrdiff_t>(iy - window.y0) * window.width + (ix - window.x0)];
    if (stamp == epoch) return true;
    stamp = epoch;
    const float cost = costs(ix, iy);
    if (!(cost < kLethalCost)) {
      lethal = true;
      return false;
    }
    sum += static_cast<double>(cost);
    return !(sum > bound);
  }
};

/// Visitor of the prefix-tree walk: a cell counts once along the current root-to-leaf path. The
/// cells counted are marked and pushed on a stack, and unwind() clears the marks above a stack
/// height when the walk backs up to a shorter prefix; stops like ArcStampVisitor.
template <bool kChecked>
struct ArcMarkVisitor {
  ArcCellCosts<kChecked> costs;
  ArcCellWindow window;
  std::uint8_t* marks;
  int* stack;  // window entries marked, in order; a path marks each entry at most once
  int top = 0;
  double sum = 0.0;
  double bound = 0.0;
  bool lethal = false;

  bool operator()(int ix, int iy) {
    const int entry = (iy - window.y0) * window.width + (ix - window.x0);
    if (marks[entry] != 0) return true;
    const float cost = costs(ix, iy);
    if (!(cost < kLethalCost)) {
      lethal = true;
      return false;
    }
    marks[entry] = 1;
    stack[top++] = entry;
    sum += static_cast<double>(cost);
    return !(sum > bound);
  }

  void unwind(int to) {
    // Locals: the byte stores to marks could alias the members as far as the compiler knows.
    std::uint8_t* const window_marks = marks;
    const int* const marked = stack;
    int height = top;
    while (height > to) window_marks[marked[--height]] = 0;
    top = height;
  }
};

}  // namespace offroad::detail
