#pragma once
/// \file
/// `mark_rise_edges`: flags the foot of every steep face of a height map — a cell one of whose four
/// neighbours stands more than a given rise above it.
///
/// Why the gradient alone misses it: a central difference spans two cells, (h+ - h-) / (2 res).
/// At the foot of a rock the cell on the ground has one neighbour on the rock and one on the
/// ground, so its central slope is half the rise over one cell: a dome 0.57 m tall whose edge
/// climbs 0.3 m within 0.2 m shows 0.75 m/m there, under a lethal slope of 1. The cells whose
/// central slope does exceed it lie a cell inside the outline, so an inflation by exactly the
/// vehicle's radius lets the body reach the rim (docs/robustness.md tells the soak run that showed
/// it). The one-sided rise across one cell sees the foot itself.

#include <cstddef>
#include <cstdint>
#include <limits>

#include "offroad/core/assert.hpp"
#include "offroad/core/bit_select.hpp"
#include "offroad/core/grid_geometry.hpp"
#include "offroad/filters/cell_rect.hpp"

namespace offroad {

/// For every cell (iy, ix) inside `region` (clipped to the grid) with a finite height h: when a
/// 4-neighbour inside `region` has a height above h + rise_m, sets mask(iy, ix) to 1 (OR: a flag
/// already set stays set; cells whose neighbours do not rise are not written). Unknown (NaN)
/// heights, and neighbours outside `region` or the grid, never rise. `rise_m` must be >= 0;
/// +inf flags nothing. Returns the number of cells flagged. No allocation; `mask` must have height's size.
inline long mark_rise_edges(const GridArray<float>& height, float rise_m, const CellRect& region,
                            GridArray<std::uint8_t>& mask) {
  OFFROAD_ASSERT(mask.rows() == height.rows() && mask.cols() == height.cols(), "mask size mismatch");
  const CellRect r = region.clipped(static_cast<int>(height.cols()), static_cast<int>(height.rows()));
  if (r.empty() || !(rise_m < std::numeric_limits<float>::infinity())) return 0;
  const std::ptrdiff_t stride = height.cols();
  long flagged = 0;
  for (int iy = r.y0; iy < r.y1; ++iy) {
    const float* OFFROAD_RESTRICT h = height.data() + iy * stride;
    // Rows outside the region are "no neighbour": point them at this row, whose own value never
    // rises above itself by a positive rise (a NaN or an equal height compares false).
    const float* OFFROAD_RESTRICT below = iy > r.y0 ? h - stride : h;
    const float* OFFROAD_RESTRICT above = iy + 1 < r.y1 ? h + stride : h;
    std::uint8_t* OFFROAD_RESTRICT m = mask.data() + iy * stride;
    const auto cell = [&](std::ptrdiff_t ix, float left, float right) {
      // h + rise < neighbour is false for a NaN on either side: unknown never rises.
      const float limit = h[ix] + rise_m;
      const bool rises = (limit < left) | (limit < right) | (limit < below[ix]) | (limit < above[ix]);
      m[ix] = static_cast<std::uint8_t>(m[ix] | static_cast<std::uint8_t>(rises));
      return static_cast<long>(rises);
    };
    const std::ptrdiff_t x0 = r.x0;
    const std::ptrdiff_t x1 = r.x1;
    if (x1 - x0 == 1) {
      flagged += cell(x0, h[x0], h[x0]);
      continue;
    }
    flagged += cell(x0, h[x0], h[x0 + 1]);
    long row = 0;
    for (std::ptrdiff_t ix = x0 + 1; ix < x1 - 1; ++ix) row += cell(ix, h[ix - 1], h[ix + 1]);
    flagged += row;
    flagged += cell(x1 - 1, h[x1 - 2], h[x1 - 1]);
  }
  return flagged;
}

}  // namespace offroad
