#pragma once
/// \file
/// `WrappingGridMap<T>`: one N x N toroidal layer indexed by global cell, with a square region of
/// interest (ROI) that follows the vehicle. The map is stationary in storage; the vehicle moves
/// over it (the paper's "Map Storage"). Every cell outside the ROI holds the layer's unknown value,
/// so a storage cell has at most one meaning at a time.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <type_traits>
#include <vector>

#include "offroad/core/assert.hpp"
#include "offroad/core/grid_geometry.hpp"
#include "offroad/grid/grid_index.hpp"

namespace offroad {

namespace detail {
/// NaN for floating-point layers (unknown height), a value-initialised T (0 for counts) otherwise.
template <typename T>
T default_unknown() {
  if constexpr (std::is_floating_point_v<T>) {
    return std::numeric_limits<T>::quiet_NaN();
  } else {
    return T{};
  }
}
}  // namespace detail

/// An N x N wrapping layer of T. Global cell (gx, gy) = (floor(x/res), floor(y/res)) lives at
/// storage cell (gx mod N, gy mod N). Only the cells of the ROI carry data; moving the ROI clears
/// the cells that leave it, in time proportional to their number.
template <typename T>
class WrappingGridMap {
 public:
  using value_type = T;

  /// A map with all cells unknown and the ROI centred on the world origin.
  explicit WrappingGridMap(const WrappingGridParams& params, const T& unknown = detail::default_unknown<T>())
      : index_((params.validate(), params.size_cells), params.resolution_m),
        unknown_(unknown),
        cells_(index_.cell_count(), unknown),
        roi_(index_.roi_centred_on(0.0, 0.0, params.roi_cells())) {}

  const WrapIndex& index() const { return index_; }
  int size() const { return index_.size(); }
  double resolution_m() const { return index_.resolution_m(); }
  const T& unknown() const { return unknown_; }
  const RoiWindow& roi() const { return roi_; }
  /// Dense placement of the ROI (cell (0, 0) = ROI origin); equals
  /// GridGeometry::centred_on(x, y, roi size, res) for the last move_roi_to(x, y).
  GridGeometry roi_geometry() const { return index_.geometry_of(roi_); }

  /// Global cell of a world coordinate (floor). Precondition: index().accepts(coordinate).
  std::int64_t cell_of(double coordinate) const { return index_.cell_of(coordinate); }
  bool in_roi(std::int64_t gx, std::int64_t gy) const { return roi_.contains(gx, gy); }

  /// Moves the ROI so that it is centred on world point (x, y) (the placement of docs/conventions.md) and
  /// clears the cells that leave it. Returns the number of cells cleared, or nullopt (and changes
  /// nothing) when (x, y) is not finite or absurdly far.
  std::optional<std::size_t> move_roi_to(double x, double y) {
    if (!index_.accepts(x) || !index_.accepts(y)) return std::nullopt;
    return move_roi_to_window(index_.roi_centred_on(x, y, roi_.size), unknown_);
  }

  /// Moves the ROI to `window` (same size as roi()), filling the cells that leave it with `fill`
  /// instead of unknown(): used by layers whose "cleared" marker changes over time.
  std::size_t move_roi_to_window(const RoiWindow& window, const T& fill) {
    OFFROAD_ASSERT(window.size == roi_.size, "the ROI keeps its size");
    std::size_t cleared = 0;
    for_each_leaving_rect(roi_, window, [&](std::int64_t gx0, std::int64_t gy0, int w, int h) {
      fill_rect(gx0, gy0, w, h, fill);
      cleared += static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
    });
    roi_ = window;
    return cleared;
  }

  /// Sets every cell, inside and outside the ROI, to unknown().
  void clear() { std::fill(cells_.begin(), cells_.end(), unknown_); }

  /// The value of global cell (gx, gy), or nullopt outside the ROI.
  std::optional<T> get(std::int64_t gx, std::int64_t gy) const {
    if (!roi_.contains(gx, gy)) return std::nullopt;
    return cells_[static_cast<std::size_t>(index_.storage_index(gx, gy))];
  }
  /// The value of the cell holding world point (x, y), or nullopt outside the ROI (or non-finite).
  std::optional<T> get_at(double x, double y) const {
    if (!index_.accepts(x) || !index_.accepts(y)) return std::nullopt;
    return get(index_.cell_of(x), index_.cell_of(y));
  }
  /// Pointer to global cell (gx, gy), or nullptr outside the ROI.
  T* find(std::int64_t gx, std::int64_t gy) {
    return roi_.contains(gx, gy) ? &cells_[static_cast<std::size_t>(index_.storage_index(gx, gy))] : nullptr;
  }
  const T* find(std::int64_t gx, std::int64_t gy) const {
    return roi_.contains(gx, gy) ? &cells_[static_cast<std::size_t>(index_.storage_index(gx, gy))] : nullptr;
  }
  /// Writes global cell (gx, gy); false (nothing written) outside the ROI.
  bool set(std::int64_t gx, std::int64_t gy, const T& value) {
    T* cell = find(gx, gy);
    if (cell == nullptr) return false;
    *cell = value;
    return true;
  }
  /// Writes the cell holding world point (x, y); false outside the ROI (or non-finite).
  bool set_at(double x, double y, const T& value) {
    if (!index_.accepts(x) || !index_.accepts(y)) return false;
    return set(index_.cell_of(x), index_.cell_of(y), value);
  }

  /// Raw storage: N * N cells, row-major, storage cell (sx, sy) at sy * N + sx.
  T* data() { return cells_.data(); }
  const T* data() const { return cells_.data(); }
  T& storage(std::size_t index) { return cells_[index]; }
  const T& storage(std::size_t index) const { return cells_[index]; }

  /// The ROI as at most four contiguous storage blocks, in world order (see StorageBlock).
  StorageBlocks roi_blocks() const { return index_.split(roi_); }

  /// Calls `f(gx, gy, value)` for every ROI cell, row by row in world order (gy, then gx
  /// ascending), through the contiguous blocks: no per-cell modulo.
  template <typename F>
  void for_each_in_roi(F&& f) {
    for_each_in_roi_impl(*this, f);
  }
  template <typename F>
  void for_each_in_roi(F&& f) const {
    for_each_in_roi_impl(*this, f);
  }

  /// Copies the cells of `view` (any placement at this resolution) into `out`, resized to
  /// view.height x view.width (element (iy, ix)); cells outside the ROI get unknown(). Row-wise
  /// block copies, no per-cell index arithmetic. Allocates only when `out` changes size.
  void extract(const GridGeometry& view, GridArray<T>& out) const {
    out.resize(view.height, view.width);
    const std::int64_t gx0 = std::max(view.origin_gx, roi_.origin_gx);
    const std::int64_t gy0 = std::max(view.origin_gy, roi_.origin_gy);
    const std::int64_t gx1 = std::min(view.origin_gx + view.width, roi_.origin_gx + roi_.size);
    const std::int64_t gy1 = std::min(view.origin_gy + view.height, roi_.origin_gy + roi_.size);
    const bool covered = gx0 == view.origin_gx && gy0 == view.origin_gy && gx1 == view.origin_gx + view.width &&
                         gy1 == view.origin_gy + view.height;
    if (!covered) out.setConstant(unknown_);
    if (gx1 <= gx0 || gy1 <= gy0) return;
    const int n = index_.size();
    const auto blocks = index_.split(gx0, gy0, static_cast<int>(gx1 - gx0), static_cast<int>(gy1 - gy0));
    const auto out_x0 = static_cast<std::ptrdiff_t>(gx0 - view.origin_gx);
    const auto out_y0 = static_cast<std::ptrdiff_t>(gy0 - view.origin_gy);
    for (const StorageBlock& b : blocks) {
      for (int r = 0; r < b.height; ++r) {
        const T* src = cells_.data() + static_cast<std::ptrdiff_t>(b.storage_y + r) * n + b.storage_x;
        T* dst = out.data() + (out_y0 + b.offset_y + r) * view.width + out_x0 + b.offset_x;
        std::copy(src, src + b.width, dst);
      }
    }
  }
  /// The ROI as a dense array; returns its placement (roi_geometry()).
  GridGeometry extract_roi(GridArray<T>& out) const {
    const GridGeometry g = roi_geometry();
    extract(g, out);
    return g;
  }

 private:
  template <typename Self, typename F>
  static void for_each_in_roi_impl(Self& self, F& f) {
    const int n = self.index_.size();
    const StorageBlocks blocks = self.roi_blocks();
    // Blocks come ordered by (offset_y, offset_x): walking rows within each horizontal pair keeps
    // world order (gy, then gx).
    for (int bi = 0; bi < blocks.count;) {
      const int pair = (bi + 1 < blocks.count && blocks.blocks[static_cast<std::size_t>(bi + 1)].offset_y ==
                                                     blocks.blocks[static_cast<std::size_t>(bi)].offset_y)
                           ? 2
                           : 1;
      const StorageBlock& first = blocks.blocks[static_cast<std::size_t>(bi)];
      for (int r = 0; r < first.height; ++r) {
        const std::int64_t gy = self.roi_.origin_gy + first.offset_y + r;
        for (int k = 0; k < pair; ++k) {
          const StorageBlock& b = blocks.blocks[static_cast<std::size_t>(bi + k)];
          auto* row = self.cells_.data() + static_cast<std::ptrdiff_t>(b.storage_y + r) * n + b.storage_x;
          const std::int64_t gx0 = self.roi_.origin_gx + b.offset_x;
          for (int c = 0; c < b.width; ++c) f(gx0 + c, gy, row[c]);
        }
      }
      bi += pair;
    }
  }

  void fill_rect(std::int64_t gx0, std::int64_t gy0, int w, int h, const T& value) {
    const int n = index_.size();
    for (const StorageBlock& b : index_.split(gx0, gy0, w, h)) {
      for (int r = 0; r < b.height; ++r) {
        T* row = cells_.data() + static_cast<std::ptrdiff_t>(b.storage_y + r) * n + b.storage_x;
        std::fill(row, row + b.width, value);
      }
    }
  }

  WrapIndex index_;
  T unknown_;
  std::vector<T> cells_;
  RoiWindow roi_;
};

}  // namespace offroad
