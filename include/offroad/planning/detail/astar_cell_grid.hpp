#pragma once
/// \file
/// AStarGrid's per-cell state on its padded grid, and the searches over it that are not A* (not API).

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>

#include "offroad/core/grid_geometry.hpp"

namespace offroad::detail {

inline std::uint32_t astar_bits_of(float f) {
  std::uint32_t bits;
  std::memcpy(&bits, &f, sizeof bits);
  return bits;
}
/// A search marks a closed cell by flipping the sign of its half step cost; these read through
/// that mark. Free (finite cost), closed or not: +-inf and NaN of either sign are lethal.
inline bool astar_passable(float half_step_cost) { return (astar_bits_of(half_step_cost) & 0x7fffffffu) < 0x7f800000u; }
/// Free and not closed: a non-negative finite cost.
inline bool astar_open(float half_step_cost) { return astar_bits_of(half_step_cost) < 0x7f800000u; }

/// Read-only view of the padded grid of half step costs: width x height cells inside a one-cell
/// lethal border, row pitch = width + 2, cell (ix, iy) at index (iy + 1) * pitch + ix + 1.
struct AStarHalfCostGrid {
  const float* half_step_cost;
  std::uint32_t pitch;
  int width;
  int height;

  std::uint32_t index_of(int ix, int iy) const {
    return (static_cast<std::uint32_t>(iy) + 1u) * pitch + static_cast<std::uint32_t>(ix) + 1u;
  }
  /// The cell's half step cost, whether or not the search has closed it.
  float at(int ix, int iy) const { return std::fabs(half_step_cost[index_of(ix, iy)]); }
  float at(const Eigen::Vector2i& cell) const { return at(cell.x(), cell.y()); }
  bool free_at(std::uint32_t index) const { return astar_passable(half_step_cost[index]); }
};

/// A tag is generation << 3 | index of the move that reached the cell (0..7). One byte keeps
/// the tags of a 512 x 512 grid in 264 kB; the price is clearing them every 31 searches.
/// An enum rather than std::uint8_t: a store through an unsigned char may alias anything, so
/// the compiler would reload the queue's members after each tag write.
enum class AStarTag : std::uint8_t {};
inline std::uint32_t astar_tag_generation(AStarTag tag) { return static_cast<std::uint32_t>(tag) >> 3; }
inline std::uint32_t astar_tag_move(AStarTag tag) { return static_cast<std::uint32_t>(tag) & 7u; }

/// AStarGrid's per-cell search state on the padded grid, as separate arrays (structure of
/// arrays): the neighbour test reads the half step cost (closed, lethal) first, then the one-byte
/// tag (seen in this generation), then g only for a seen cell, so it touches a few bytes per cell
/// instead of a 16-byte node. Generation stamps replace clearing the tags for each search.
class AStarCellState {
 public:
  /// Allocates the state for a width x height grid, stamps cleared.
  void resize(int width, int height) {
    width_ = width;
    height_ = height;
    pitch_ = static_cast<std::uint32_t>(width) + 2;
    const std::size_t padded = padded_cells();
    g_.reset(new double[padded]);
    std::fill(g_.get(), g_.get() + padded, 0.0);
    tags_.reset(new AStarTag[padded]);
    std::fill(tags_.get(), tags_.get() + padded, AStarTag{0});
    flood_mark_.reset(new std::uint32_t[padded]);
    std::fill(flood_mark_.get(), flood_mark_.get() + padded, 0u);
    half_step_cost_.reset(new float[padded]);
    // The one-cell lethal border is what lets the neighbour loop skip bounds checks.
    std::fill(half_step_cost_.get(), half_step_cost_.get() + padded, kLethalCost);
    flood_queue_.reset(new std::uint32_t[cells() + 1]);
    generation_ = 0;
  }
  /// Starts a search generation (clearing the stamps when the tag's generation bits run out).
  std::uint32_t next_generation() {
    if (generation_ >= kMaxGeneration) {
      std::fill(tags_.get(), tags_.get() + padded_cells(), AStarTag{0});
      std::fill(flood_mark_.get(), flood_mark_.get() + padded_cells(), 0u);
      generation_ = 0;
    }
    return ++generation_;
  }

  int width() const { return width_; }
  int height() const { return height_; }
  std::uint32_t pitch() const { return pitch_; }
  std::size_t cells() const { return static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_); }
  std::size_t padded_cells() const {
    return static_cast<std::size_t>(pitch_) * (static_cast<std::size_t>(height_) + 2);
  }
  std::uint32_t index_of(int ix, int iy) const { return half_cost_grid().index_of(ix, iy); }
  Eigen::Vector2i cell_of_index(std::uint32_t index) const {
    const std::uint32_t row = index / pitch_;
    return {static_cast<int>(index - row * pitch_) - 1, static_cast<int>(row) - 1};
  }
  bool free_at(std::uint32_t index) const { return astar_passable(half_step_cost_[index]); }
  AStarHalfCostGrid half_cost_grid() const { return {half_step_cost_.get(), pitch_, width_, height_}; }

  /// g of the seen cells (radix and binary queues; the bucket queue keeps g itself).
  double* g() const { return g_.get(); }
  AStarTag* tags() const { return tags_.get(); }
  /// Half the cost of a unit step into or out of the cell (an edge costs step * (a + b)); lethal
  /// cells hold inf or NaN, and the sign bit marks the cells the current search has closed.
  float* half_step_cost() const { return half_step_cost_.get(); }
  /// Generation of the last unreachable-goal flood fill that marked the cell.
  std::uint32_t* flood_mark() const { return flood_mark_.get(); }
  /// Room for a flood fill over every cell.
  std::uint32_t* flood_queue() const { return flood_queue_.get(); }

 private:
  static constexpr std::uint32_t kMaxGeneration = (1u << 5) - 1u;

  int width_ = -1;
  int height_ = -1;
  std::uint32_t pitch_ = 0;
  std::uint32_t generation_ = 0;
  std::unique_ptr<double[]> g_;
  std::unique_ptr<AStarTag[]> tags_;
  std::unique_ptr<std::uint32_t[]> flood_mark_;
  std::unique_ptr<float[]> half_step_cost_;
  std::unique_ptr<std::uint32_t[]> flood_queue_;
};

/// Nearest cell (Euclidean, in cells) to (cx, cy) within squared radius max_d2 whose index
/// `accept(index)` takes; returns the squared distance (or -1 when none) and the cell through
/// `found`. Rings of growing Chebyshev radius r, until r^2 exceeds the best found or max_d2.
template <typename Accept>
std::int64_t astar_nearest_cell(const AStarHalfCostGrid& grid, int cx, int cy, double max_d2, Eigen::Vector2i& found,
                                const Accept& accept) {
  if (accept(grid.index_of(cx, cy))) {
    found = {cx, cy};
    return 0;
  }
  std::int64_t best = -1;
  const int max_r = std::max(std::max(cx, grid.width - 1 - cx), std::max(cy, grid.height - 1 - cy));
  for (int r = 1; r <= max_r; ++r) {
    const std::int64_t r2 = static_cast<std::int64_t>(r) * r;
    if (static_cast<double>(r2) > max_d2) break;
    if (best >= 0 && r2 > best) break;
    auto visit = [&](int x, int y) {
      if (x < 0 || y < 0 || x >= grid.width || y >= grid.height || !accept(grid.index_of(x, y))) return;
      const std::int64_t d2 =
          static_cast<std::int64_t>(x - cx) * (x - cx) + static_cast<std::int64_t>(y - cy) * (y - cy);
      if (static_cast<double>(d2) <= max_d2 && (best < 0 || d2 < best)) {
        best = d2;
        found = {x, y};
      }
    };
    for (int dx = -r; dx <= r; ++dx) {
      visit(cx + dx, cy - r);
      visit(cx + dx, cy + r);
    }
    for (int dy = -r + 1; dy <= r - 1; ++dy) {
      visit(cx - r, cy + dy);
      visit(cx + r, cy + dy);
    }
  }
  return best;
}

/// Flood fill from `goal_index` through free cells under A*'s move rules (symmetric, so this is
/// the goal's connected region), at most `limit` cells, with `queue` as room for them. True when
/// the region closes without touching a cell for which `seen(index)` holds (one the search has
/// reached): the goal is unreachable, and its region is marked with `mark[index] == stamp`.
template <bool kCornerCutting, typename Seen>
bool astar_region_sealed_off(const AStarHalfCostGrid& grid, std::uint32_t goal_index, std::size_t limit,
                             std::uint32_t stamp, std::uint32_t* mark, std::uint32_t* queue, const Seen& seen) {
  const std::int32_t pitch = static_cast<std::int32_t>(grid.pitch);
  const std::int32_t offset[8] = {1, -1, pitch, -pitch, pitch + 1, pitch - 1, -pitch + 1, -pitch - 1};
  // The straight neighbours a diagonal move passes: its x step and its y step.
  const std::int32_t x_step[8] = {1, -1, 0, 0, 1, -1, 1, -1};
  const std::int32_t y_step[8] = {0, 0, pitch, -pitch, pitch, pitch, -pitch, -pitch};
  std::size_t head = 0;
  std::size_t tail = 0;
  const std::size_t cap = std::min(limit, static_cast<std::size_t>(grid.width) * static_cast<std::size_t>(grid.height));
  if (seen(goal_index)) return false;
  queue[tail++] = goal_index;
  mark[goal_index] = stamp;
  while (head < tail) {
    const std::int32_t u = static_cast<std::int32_t>(queue[head++]);
    for (int k = 0; k < 8; ++k) {
      const std::uint32_t v = static_cast<std::uint32_t>(u + offset[k]);
      if (!grid.free_at(v)) continue;
      if constexpr (!kCornerCutting) {
        if (k >= 4 && (!grid.free_at(static_cast<std::uint32_t>(u + x_step[k])) ||
                       !grid.free_at(static_cast<std::uint32_t>(u + y_step[k])))) {
          continue;
        }
      }
      if (seen(v)) return false;  // the search reached the goal's region
      if (mark[v] == stamp) continue;
      if (tail == cap) return false;  // too large to settle cheaply
      mark[v] = stamp;
      queue[tail++] = v;
    }
  }
  return true;
}

}  // namespace offroad::detail
