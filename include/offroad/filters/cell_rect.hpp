#pragma once
/// \file
/// `CellRect`: a half-open rectangle of grid cells, [x0, x1) x [y0, y1), element (iy, ix). The
/// filters and the cost map take one to work on the part of a grid that holds data (TerrainMapper
/// passes the bounding box of the cells its ring has seen).

#include <algorithm>

namespace offroad {

/// Cells ix in [x0, x1), iy in [y0, y1). Empty when x1 <= x0 or y1 <= y0.
struct CellRect {
  int x0 = 0;
  int y0 = 0;
  int x1 = 0;
  int y1 = 0;

  /// The whole width x height grid.
  static CellRect all(int width, int height) { return CellRect{0, 0, width, height}; }

  int width() const { return std::max(0, x1 - x0); }
  int height() const { return std::max(0, y1 - y0); }
  bool empty() const { return x1 <= x0 || y1 <= y0; }
  long cells() const { return static_cast<long>(width()) * height(); }
  bool contains(int ix, int iy) const { return ix >= x0 && ix < x1 && iy >= y0 && iy < y1; }

  /// Grown by `margin` cells on every side and clipped to a width x height grid; empty stays empty.
  CellRect grown(int margin, int width, int height) const {
    if (empty()) return CellRect{};
    return CellRect{std::max(0, x0 - margin), std::max(0, y0 - margin), std::min(width, x1 + margin),
                    std::min(height, y1 + margin)};
  }
  /// Clipped to a width x height grid.
  CellRect clipped(int width, int height) const { return grown(0, width, height); }

  /// The smallest rectangle holding both (an empty one holds nothing).
  CellRect united(const CellRect& o) const {
    if (empty()) return o;
    if (o.empty()) return *this;
    return CellRect{std::min(x0, o.x0), std::min(y0, o.y0), std::max(x1, o.x1), std::max(y1, o.y1)};
  }

  bool operator==(const CellRect& o) const {
    return (empty() && o.empty()) || (x0 == o.x0 && y0 == o.y0 && x1 == o.x1 && y1 == o.y1);
  }
  bool operator!=(const CellRect& o) const { return !(*this == o); }
};

/// Calls fn(iy, ix_begin, ix_end) for every row segment of `outer` that lies outside `inner`: what
/// must be reset when the region with data shrinks or moves from `outer` to `inner`.
template <typename Fn>
void for_each_segment_outside(const CellRect& outer, const CellRect& inner, Fn&& fn) {
  if (outer.empty()) return;
  for (int iy = outer.y0; iy < outer.y1; ++iy) {
    if (inner.empty() || iy < inner.y0 || iy >= inner.y1 || inner.x1 <= outer.x0 || inner.x0 >= outer.x1) {
      fn(iy, outer.x0, outer.x1);
      continue;
    }
    if (inner.x0 > outer.x0) fn(iy, outer.x0, inner.x0);
    if (inner.x1 < outer.x1) fn(iy, inner.x1, outer.x1);
  }
}

}  // namespace offroad
