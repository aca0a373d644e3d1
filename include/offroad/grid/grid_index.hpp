#pragma once
/// \file
/// World-anchored modulo indexing shared by every wrapping layer (WrappingGridMap, ScanLayers,
/// CircularMapBuffer): the global cell of a world point, its storage cell in an N x N torus, the
/// square region of interest (ROI) and the split of any global rectangle into at most four
/// contiguous storage blocks. Layers built on the same WrapIndex and ROI hold the same global cell
/// at the same storage index, so they combine cell by cell without moving data.

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "offroad/core/error.hpp"
#include "offroad/core/grid_geometry.hpp"
#include "offroad/core/math.hpp"

namespace offroad {

/// Size of a wrapping map and of its region of interest.
struct WrappingGridParams {
  /// N: the map holds N x N cells (any N >= 1; a power of two wraps by mask).
  int size_cells = 512;
  /// Edge of one cell in metres.
  double resolution_m = 0.2;
  /// Edge of the square ROI in cells, 1..N; 0 means N. Because a move clears exactly the cells
  /// that leave the ROI before any cell that enters it is written, the ROI may be as large as the
  /// map (the paper's v_max/f margin is not needed here).
  int roi_size_cells = 0;

  /// Throws InvalidParameter naming the offending field.
  void validate() const {
    require(size_cells >= 1 && size_cells <= 32768, "size_cells", "must be in [1, 32768]");
    require(std::isfinite(resolution_m) && resolution_m > 0.0, "resolution_m", "must be finite and > 0");
    require(roi_size_cells >= 0 && roi_size_cells <= size_cells, "roi_size_cells", "must be in [0, size_cells]");
  }
  /// The ROI edge with 0 resolved to N.
  int roi_cells() const { return roi_size_cells == 0 ? size_cells : roi_size_cells; }
};

/// One contiguous piece of a global rectangle in storage: `width x height` cells starting at
/// storage cell (storage_x, storage_y), which is cell (offset_x, offset_y) of the rectangle.
/// Storage rows are contiguous, with stride N.
struct StorageBlock {
  int storage_x = 0;
  int storage_y = 0;
  int offset_x = 0;
  int offset_y = 0;
  int width = 0;
  int height = 0;
};

/// At most four StorageBlocks (the rectangle crosses at most one seam in x and one in y),
/// ordered by offset_y then offset_x, i.e. in world order.
struct StorageBlocks {
  std::array<StorageBlock, 4> blocks{};
  int count = 0;
  const StorageBlock* begin() const { return blocks.data(); }
  const StorageBlock* end() const { return blocks.data() + count; }
};

/// A square window of global cells [origin_gx, origin_gx + size) x [origin_gy, origin_gy + size).
struct RoiWindow {
  std::int64_t origin_gx = 0;
  std::int64_t origin_gy = 0;
  int size = 0;

  bool contains(std::int64_t gx, std::int64_t gy) const {
    return static_cast<std::uint64_t>(gx - origin_gx) < static_cast<std::uint64_t>(size) &&
           static_cast<std::uint64_t>(gy - origin_gy) < static_cast<std::uint64_t>(size);
  }
  bool operator==(const RoiWindow& other) const {
    return origin_gx == other.origin_gx && origin_gy == other.origin_gy && size == other.size;
  }
  bool operator!=(const RoiWindow& other) const { return !(*this == other); }
};

/// Modulo indexing of an N x N torus at a fixed resolution.
class WrapIndex {
 public:
  /// Largest |coordinate / resolution| accepted for ROI centres: keeps every index computation
  /// far inside int64 and exactly representable in double.
  static constexpr double kMaxAbsCell = 4.0e15;

  WrapIndex() : WrapIndex(1, 1.0) {}
  WrapIndex(int size_cells, double resolution_m)
      : size_(size_cells),
        mask_(size_cells - 1),
        power_of_two_((size_cells & (size_cells - 1)) == 0),
        resolution_m_(resolution_m),
        inv_resolution_(1.0 / resolution_m) {
    require(size_cells >= 1 && size_cells <= 32768, "size_cells", "must be in [1, 32768]");
    require(std::isfinite(resolution_m) && resolution_m > 0.0, "resolution_m", "must be finite and > 0");
  }

  int size() const { return size_; }
  double resolution_m() const { return resolution_m_; }
  double inv_resolution() const { return inv_resolution_; }
  bool power_of_two() const { return power_of_two_; }
  /// N * N: the number of storage cells.
  std::size_t cell_count() const { return static_cast<std::size_t>(size_) * static_cast<std::size_t>(size_); }

  /// gx mod N in [0, N) for any sign of gx; a mask when N is a power of two.
  int wrap(std::int64_t g) const {
    return power_of_two_ ? static_cast<int>(g & mask_) : static_cast<int>(positive_mod<std::int64_t>(g, size_));
  }
  /// Row-major storage index of global cell (gx, gy): wrap(gy) * N + wrap(gx).
  std::int32_t storage_index(std::int64_t gx, std::int64_t gy) const { return wrap(gy) * size_ + wrap(gx); }

  /// Global cell of a coordinate: floor(coordinate / resolution). Precondition: finite and
  /// |coordinate / resolution| < kMaxAbsCell.
  std::int64_t cell_of(double coordinate) const { return floor_to_int<std::int64_t>(coordinate / resolution_m_); }
  /// True when `coordinate` may be passed to cell_of().
  bool accepts(double coordinate) const { return std::abs(coordinate / resolution_m_) < kMaxAbsCell; }

  /// The ROI of edge `size` centred on world point (x, y), placed like GridGeometry::centred_on.
  RoiWindow roi_centred_on(double x, double y, int size) const {
    return {cell_of(x) - size / 2, cell_of(y) - size / 2, size};
  }

  /// Splits the global rectangle [gx0, gx0 + width) x [gy0, gy0 + height) (width, height <= N)
  /// into at most four contiguous storage blocks, in world order.
  StorageBlocks split(std::int64_t gx0, std::int64_t gy0, int width, int height) const {
    StorageBlocks out;
    if (width <= 0 || height <= 0) return out;
    const int sx0 = wrap(gx0);
    const int sy0 = wrap(gy0);
    const int first_w = width < size_ - sx0 ? width : size_ - sx0;
    const int first_h = height < size_ - sy0 ? height : size_ - sy0;
    const int xs[2][3] = {{sx0, 0, first_w}, {0, first_w, width - first_w}};  // storage x, offset x, width
    const int ys[2][3] = {{sy0, 0, first_h}, {0, first_h, height - first_h}};
    for (const auto& yb : ys) {
      if (yb[2] <= 0) continue;
      for (const auto& xb : xs) {
        if (xb[2] <= 0) continue;
        out.blocks[static_cast<std::size_t>(out.count++)] = {xb[0], yb[0], xb[1], yb[1], xb[2], yb[2]};
      }
    }
    return out;
  }
  StorageBlocks split(const RoiWindow& roi) const { return split(roi.origin_gx, roi.origin_gy, roi.size, roi.size); }

  /// The dense placement of `roi` (GridGeometry of its cells, cell (0, 0) = the ROI origin).
  GridGeometry geometry_of(const RoiWindow& roi) const {
    GridGeometry g;
    g.width = roi.size;
    g.height = roi.size;
    g.resolution_m = resolution_m_;
    g.origin_gx = roi.origin_gx;
    g.origin_gy = roi.origin_gy;
    return g;
  }

 private:
  int size_;
  int mask_;
  bool power_of_two_;
  double resolution_m_;
  double inv_resolution_;
};

/// Calls `f(gx0, gy0, width, height)` for the (at most two, disjoint) global rectangles of
/// `from` that are not in `to`: the cells a move from `from` to `to` must clear. When the windows
/// do not overlap, that is all of `from`. Both windows must have the same size.
template <typename F>
void for_each_leaving_rect(const RoiWindow& from, const RoiWindow& to, F&& f) {
  const std::int64_t size = from.size;
  const std::int64_t dx = to.origin_gx - from.origin_gx;
  const std::int64_t dy = to.origin_gy - from.origin_gy;
  if (dx == 0 && dy == 0) return;
  if (dx >= size || -dx >= size || dy >= size || -dy >= size) {
    f(from.origin_gx, from.origin_gy, from.size, from.size);
    return;
  }
  const int adx = static_cast<int>(dx < 0 ? -dx : dx);
  const int ady = static_cast<int>(dy < 0 ? -dy : dy);
  // Columns of `from` left behind, over all of its rows.
  if (dx > 0) f(from.origin_gx, from.origin_gy, adx, from.size);
  if (dx < 0) f(from.origin_gx + size - adx, from.origin_gy, adx, from.size);
  // Rows of `from` left behind, over the columns both windows share (the rest is cleared above).
  const std::int64_t shared_gx = dx > 0 ? to.origin_gx : from.origin_gx;
  const int shared_w = from.size - adx;
  if (dy > 0) f(shared_gx, from.origin_gy, shared_w, ady);
  if (dy < 0) f(shared_gx, from.origin_gy + size - ady, shared_w, ady);
}

}  // namespace offroad
