#pragma once
/// \file
/// `ScanLayers`: the per-scan layer set of the paper's "Point Cloud Processing" — max height, min
/// height, certainty and obstacle of one scan — in wrapping storage, with the list of the cells the
/// scan observed. It is what ScanRasterizer writes and what CircularMapBuffer::push reads.
///
/// Starting a fresh scan costs time proportional to the cells the previous scan observed, not N²:
/// only those cells are reset.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

#include "offroad/core/assert.hpp"
#include "offroad/core/grid_geometry.hpp"
#include "offroad/grid/grid_index.hpp"

namespace offroad {

/// Which layer of a ScanLayers to extract.
enum class ScanLayer { kMaxHeight, kMinHeight, kCertainty, kObstacle };

/// The four values of one cell of one scan.
struct ScanCell {
  float max_height_m;  ///< -inf when the cell holds no point (Algorithm 1's initial value)
  float min_height_m;  ///< +inf when the cell holds no point
  float certainty;     ///< 1 when the cell holds a point, else 0
  float obstacle;      ///< 1 when max - min > the obstacle threshold, else 0
};

/// A read-only list of storage cell indices.
struct CellList {
  const std::int32_t* data = nullptr;
  std::size_t count = 0;
  const std::int32_t* begin() const { return data; }
  const std::int32_t* end() const { return data + count; }
  std::size_t size() const { return count; }
  bool empty() const { return count == 0; }
};

/// One scan's layers over an N x N wrapping map (see WrappingGridParams).
class ScanLayers {
 public:
  explicit ScanLayers(const WrappingGridParams& params)
      : index_((params.validate(), params.size_cells), params.resolution_m),
        roi_(index_.roi_centred_on(0.0, 0.0, params.roi_cells())),
        cells_(index_.cell_count() + kDiscardCells, ScanCell{kEmptyMax, kEmptyMin, 0.0f, 0.0f}) {
    // The discard cell swallows rejected points without a branch; +inf / -inf there never compare
    // equal to the "empty" marker, so it is never listed as observed.
    for (std::size_t d = 0; d < kDiscardCells; ++d) {
      cells_[index_.cell_count() + d] =
          ScanCell{std::numeric_limits<float>::infinity(), -std::numeric_limits<float>::infinity(), 0.0f, 0.0f};
    }
    observed_.assign(index_.cell_count() + 1, 0);
    sorted_.assign(index_.cell_count() + 1, 0);
    row_starts_.assign(static_cast<std::size_t>(index_.size()) + 1, 0u);
  }

  const WrapIndex& index() const { return index_; }
  int size() const { return index_.size(); }
  double resolution_m() const { return index_.resolution_m(); }
  const RoiWindow& roi() const { return roi_; }
  GridGeometry roi_geometry() const { return index_.geometry_of(roi_); }

  /// Starts a fresh scan whose ROI is `roi` (same size as before): resets only the cells the
  /// previous scan observed.
  void reset(const RoiWindow& roi) {
    OFFROAD_ASSERT(roi.size == roi_.size, "the ROI keeps its size");
    for (const std::int32_t c : observed_cells()) {
      const auto i = static_cast<std::size_t>(c);
      cells_[i] = ScanCell{kEmptyMax, kEmptyMin, 0.0f, 0.0f};
    }
    observed_count_ = 0;
    roi_ = roi;
    finalized_ = false;
    obstacle_cells_ = 0;
  }
  /// reset() with the ROI centred on world point (x, y); false (nothing changed) when (x, y) is
  /// not finite or absurdly far.
  bool reset_centred_on(double x, double y) {
    if (!index_.accepts(x) || !index_.accepts(y)) return false;
    reset(index_.roi_centred_on(x, y, roi_.size));
    return true;
  }

  /// Number of discard cells. Rejected points are spread over several so that a run of them does
  /// not become one serial read-modify-write chain through a single address.
  static constexpr std::size_t kDiscardCells = 8;
  /// Storage index that discards a point (any of discard_index() + [0, kDiscardCells)): pass it
  /// in accumulate() for rejected points.
  std::int32_t discard_index() const { return static_cast<std::int32_t>(index_.cell_count()); }

  /// Algorithm 1's inner update for `count` points already binned: cells[k] is a storage index of
  /// an ROI cell (or discard_index()) and z[k] a finite height. Branch-free; the first point in a
  /// cell appends it to observed_cells().
  void accumulate(const std::int32_t* cells, const float* z, std::size_t count) {
    ScanCell* cells_data = cells_.data();
    // observed_ holds N² + 1 entries and discard cells are never listed, so a write at n_observed is
    // always in bounds: each storage cell is appended at most once.
    std::int32_t* observed = observed_.data();
    std::size_t n_observed = observed_count_;
    for (std::size_t k = 0; k < count; ++k) {
      const std::int32_t c = cells[k];
      ScanCell& h = cells_data[c];
      observed[n_observed] = c;
      // Only the empty marker -inf is below lowest(); the discard cells hold +inf and a NaN is
      // never stored, so this is the "first point in the cell" test in one compare.
      n_observed += static_cast<std::size_t>(h.max_height_m < std::numeric_limits<float>::lowest());
      h.max_height_m = std::max(h.max_height_m, z[k]);
      h.min_height_m = std::min(h.min_height_m, z[k]);
    }
    observed_count_ = n_observed;
    finalized_ = false;
  }

  /// Adds one point at global cell (gx, gy) with height z; false (nothing added) when the cell is
  /// outside the ROI or z is not finite. Convenience for tests and sparse producers.
  bool add_point(std::int64_t gx, std::int64_t gy, float z) {
    if (!roi_.contains(gx, gy) || !std::isfinite(z)) return false;
    const std::int32_t c = index_.storage_index(gx, gy);
    accumulate(&c, &z, 1);
    return true;
  }

  /// Completes the scan: certainty = 1 in every observed cell, obstacle = 1 where
  /// max - min > obstacle_threshold_m, and observed_cells() ordered by storage row (see
  /// sort_observed_by_row). Returns the number of obstacle cells.
  std::size_t finalize(float obstacle_threshold_m) {
    std::uint32_t obstacles = 0;
    const float threshold = obstacle_threshold_m;
    ScanCell* cells = cells_.data();
    // The row sort's scatter pass visits every observed cell once: finalize it there, branch-free
    // (the obstacle flag is unpredictable; a branch on it cost more than the whole pass).
    sort_observed_by_row([&](std::int32_t c) {
      ScanCell& cell = cells[static_cast<std::size_t>(c)];
      const auto is_obstacle = static_cast<std::uint32_t>(cell.max_height_m - cell.min_height_m > threshold);
      cell.certainty = 1.0f;
      cell.obstacle = static_cast<float>(is_obstacle);
      obstacles += is_obstacle;
    });
    obstacle_cells_ = obstacles;
    finalized_ = true;
    return obstacles;
  }
  /// Orders observed_cells() by storage row (a counting sort, O(cells + N)): consumers that walk
  /// the list (CircularMapBuffer::push, and the expiry of the scan n pushes later) then sweep
  /// memory forwards instead of jumping around the map.
  void sort_observed_by_row() {
    sort_observed_by_row([](std::int32_t) {});
  }

  /// True once finalize() ran after the last change.
  bool finalized() const { return finalized_; }
  std::size_t obstacle_cells() const { return obstacle_cells_; }

  /// Storage indices of the observed cells, each once: in the order the scan first hit them, and
  /// ordered by storage row after finalize().
  CellList observed_cells() const { return CellList{observed_.data(), observed_count_}; }

  /// Global cell of a storage index inside the ROI.
  std::int64_t global_x_of(std::int32_t storage) const {
    const int n = index_.size();
    const int sx = storage % n;
    return roi_.origin_gx + positive_mod(sx - index_.wrap(roi_.origin_gx), n);
  }
  std::int64_t global_y_of(std::int32_t storage) const {
    const int n = index_.size();
    const int sy = storage / n;
    return roi_.origin_gy + positive_mod(sy - index_.wrap(roi_.origin_gy), n);
  }

  /// The values of a storage cell (N * N entries plus the discard cells); raw, for consumers that
  /// walk observed_cells().
  const ScanCell& at_storage(std::int32_t storage) const { return cells_[static_cast<std::size_t>(storage)]; }

  /// The cell at global (gx, gy), or nullopt outside the ROI. Valid after finalize().
  std::optional<ScanCell> cell(std::int64_t gx, std::int64_t gy) const {
    if (!roi_.contains(gx, gy)) return std::nullopt;
    const auto i = static_cast<std::size_t>(index_.storage_index(gx, gy));
    return cells_[i];
  }

  /// The ROI of one layer as a dense array (element (iy, ix), placement roi_geometry()), with
  /// the export conventions: unknown height = NaN, unknown certainty / obstacle = 0.
  GridGeometry extract(ScanLayer layer, GridArray<float>& out) const {
    const GridGeometry g = roi_geometry();
    out.resize(g.height, g.width);
    const int n = index_.size();
    const float nan = std::numeric_limits<float>::quiet_NaN();
    for (const StorageBlock& b : index_.split(roi_)) {
      for (int r = 0; r < b.height; ++r) {
        const std::size_t src = static_cast<std::size_t>(b.storage_y + r) * static_cast<std::size_t>(n) +
                                static_cast<std::size_t>(b.storage_x);
        float* dst = out.data() + static_cast<std::ptrdiff_t>(b.offset_y + r) * g.width + b.offset_x;
        for (int c = 0; c < b.width; ++c) {
          const std::size_t i = src + static_cast<std::size_t>(c);
          const ScanCell& cell = cells_[i];
          const bool seen = cell.certainty > 0.0f;
          switch (layer) {
            case ScanLayer::kMaxHeight:
              dst[c] = seen ? cell.max_height_m : nan;
              break;
            case ScanLayer::kMinHeight:
              dst[c] = seen ? cell.min_height_m : nan;
              break;
            case ScanLayer::kCertainty:
              dst[c] = cell.certainty;
              break;
            case ScanLayer::kObstacle:
              dst[c] = cell.obstacle;
              break;
          }
        }
      }
    }
    return g;
  }

 private:
  static constexpr float kEmptyMax = -std::numeric_limits<float>::infinity();
  static constexpr float kEmptyMin = std::numeric_limits<float>::infinity();

  WrapIndex index_;
  RoiWindow roi_;
  std::vector<ScanCell> cells_;         // N² + the discard cells; 16 bytes per cell, one line per touch
  std::vector<std::int32_t> observed_;  // N² + 1 slots; the first observed_count_ are in use
  std::size_t observed_count_ = 0;
  /// The counting sort by row; `visit(cell)` runs on every observed cell in its scatter pass.
  template <typename Visit>
  void sort_observed_by_row(Visit&& visit) {
    if (index_.power_of_two()) {
      int shift = 0;
      while ((1 << shift) < index_.size()) ++shift;
      sort_observed([shift](std::int32_t c) { return static_cast<std::size_t>(c >> shift); }, visit);
    } else {
      const std::int32_t n = index_.size();
      sort_observed([n](std::int32_t c) { return static_cast<std::size_t>(c / n); }, visit);
    }
  }
  template <typename RowOf, typename Visit>
  void sort_observed(RowOf row_of, Visit& visit) {
    // Locals, so that the stores through the arrays cannot make the compiler reload the members.
    const std::size_t count = observed_count_;
    const std::int32_t* observed = observed_.data();
    std::int32_t* sorted = sorted_.data();
    std::uint32_t* starts = row_starts_.data();
    const std::size_t rows = row_starts_.size();
    std::fill(starts, starts + rows, 0u);
    for (std::size_t k = 0; k < count; ++k) ++starts[row_of(observed[k]) + 1];
    for (std::size_t r = 0; r + 1 < rows; ++r) starts[r + 1] += starts[r];
    for (std::size_t k = 0; k < count; ++k) {
      const std::int32_t c = observed[k];
      sorted[starts[row_of(c)]++] = c;
      visit(c);
    }
    observed_.swap(sorted_);
  }

  std::vector<std::int32_t> sorted_;       // scratch of sort_observed_by_row()
  std::vector<std::uint32_t> row_starts_;  // N + 1 bucket offsets
  bool finalized_ = false;
  std::size_t obstacle_cells_ = 0;
};

}  // namespace offroad
