#pragma once
/// \file
/// The sampler's scratch of one evaluation, sized once (not API: included only from planning/).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include "offroad/planning/detail/arc_cell_visitors.hpp"

namespace offroad::detail {

/// The counted-cell state of the visitors over the square of cells around the start cell that
/// every trajectory stays in: stamps for one trajectory at a time, marks and their stack for the
/// tree walk. Allocated at the first evaluation at a resolution and never again.
class ArcCellScratch {
 public:
  /// Sizes the window for trajectories of at most reach_m at resolution_m; a no-op at the same
  /// resolution (the reach is fixed for a sampler).
  void prepare(double resolution_m, double reach_m) {
    if (resolution_m == resolution_m_) return;
    half_ = static_cast<int>(std::ceil(reach_m / resolution_m)) + 2;
    width_ = 2 * half_ + 1;
    const std::size_t cells = static_cast<std::size_t>(width_) * static_cast<std::size_t>(width_);
    stamps_.assign(cells, 0u);
    marks_.assign(cells, std::uint8_t{0});
    mark_stack_.assign(cells, 0);  // a path marks each window cell at most once
    epoch_ = 0;
    resolution_m_ = resolution_m;
  }

  /// True when the window about (cell_x, cell_y) lies inside a width x height map, so the
  /// visitors need no bounds check.
  bool inside(int cell_x, int cell_y, int width, int height) const {
    return cell_x - half_ >= 0 && cell_y - half_ >= 0 && cell_x + half_ < width && cell_y + half_ < height;
  }

  ArcCellWindow window(int cell_x, int cell_y) const { return {cell_x - half_, cell_y - half_, width_}; }

  /// The stamp of the next trajectory walked on its own; on wrap-around every stamp is cleared,
  /// since old stamps could then collide with new epochs.
  std::uint32_t next_epoch() {
    if (++epoch_ == 0) {
      std::fill(stamps_.begin(), stamps_.end(), 0u);
      epoch_ = 1;
    }
    return epoch_;
  }

  std::uint32_t* stamps() { return stamps_.data(); }
  std::uint8_t* marks() { return marks_.data(); }
  int* mark_stack() { return mark_stack_.data(); }

 private:
  std::vector<std::uint8_t> marks_;
  std::vector<int> mark_stack_;
  std::vector<std::uint32_t> stamps_;
  std::uint32_t epoch_ = 0;
  double resolution_m_ = 0.0;
  int half_ = 0;
  int width_ = 0;
};

/// Per-trajectory results of one evaluation, indexed like the sampler's trajectories.
struct ArcTrajectoryScores {
  std::vector<double> free_length_m;  ///< arc length before the first lethal cell
  std::vector<double> non_map_cost;   ///< curvature + distance + heading terms
  std::vector<double> partial_map;    ///< map sum before the stop of a lethal one
  std::vector<int> order;             ///< trajectory indices, permuted by the rankings below
  std::vector<std::uint8_t> scored;   ///< 1 for the seeds, scored before the tree walk
  /// The keep_best-th best total so far (+infinity until keep_best are complete): a trajectory
  /// whose partial total exceeds it cannot enter the result.
  double bound = 0.0;
  std::size_t lethal = 0;  ///< trajectories found lethal in this evaluation
  std::size_t pruned = 0;  ///< trajectories cut short by the bound

  void resize(std::size_t n) {
    free_length_m.resize(n);
    non_map_cost.resize(n);
    partial_map.resize(n);
    order.resize(n);
    scored.resize(n);
  }

  /// Starts an evaluation: no bound yet, nothing counted.
  void start() {
    bound = std::numeric_limits<double>::infinity();
    lethal = pruned = 0;
  }

  void reject_lethal(std::size_t i, double free_length, double partial) {
    ++lethal;
    free_length_m[i] = free_length;
    partial_map[i] = partial;
  }

  /// Moves the min(max_seeds, n) trajectories with the smallest non-map cost to the front of
  /// order and returns how many that is.
  std::size_t order_seeds(std::size_t max_seeds) {
    const std::size_t seed_count = std::min(order.size(), max_seeds);
    std::nth_element(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(seed_count), order.end(),
                     [this](int a, int b) {
                       return non_map_cost[static_cast<std::size_t>(a)] < non_map_cost[static_cast<std::size_t>(b)];
                     });
    return seed_count;
  }

  /// Puts the `keep` least-bad trajectories first in order when all are lethal: the longest free
  /// prefix, then the smallest non-map cost, then the index.
  void rank_lethal(std::size_t keep) {
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
    std::partial_sort(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(keep), order.end(),
                      [this](int a, int b) {
                        const auto ua = static_cast<std::size_t>(a);
                        const auto ub = static_cast<std::size_t>(b);
                        if (free_length_m[ua] != free_length_m[ub]) return free_length_m[ua] > free_length_m[ub];
                        if (non_map_cost[ua] != non_map_cost[ub]) return non_map_cost[ua] < non_map_cost[ub];
                        return a < b;
                      });
  }
};

/// The k best of a stream of candidates under RanksBefore (a strict weak order, best first): a
/// max-heap of at most k whose front is the worst one kept, the branch-and-bound bound once full.
template <typename Candidate, typename RanksBefore>
class ArcBestCandidates {
 public:
  void reserve(std::size_t k) { heap_.reserve(k); }
  void clear() { heap_.clear(); }
  bool empty() const { return heap_.empty(); }
  std::size_t size() const { return heap_.size(); }
  const Candidate& worst() const { return heap_.front(); }

  /// Keeps `candidate` if fewer than k are kept or it ranks before the worst one (which it replaces).
  void offer(const Candidate& candidate, std::size_t k) {
    if (heap_.size() < k) {
      heap_.push_back(candidate);
      std::push_heap(heap_.begin(), heap_.end(), RanksBefore{});
    } else if (RanksBefore{}(candidate, heap_.front())) {
      std::pop_heap(heap_.begin(), heap_.end(), RanksBefore{});
      heap_.back() = candidate;
      std::push_heap(heap_.begin(), heap_.end(), RanksBefore{});
    }
  }

  /// Assigns the kept candidates, best first, to `out`; the heap is used up until the next clear().
  void sort_into(std::vector<Candidate>& out) {
    std::sort_heap(heap_.begin(), heap_.end(), RanksBefore{});
    out.assign(heap_.begin(), heap_.end());
  }

 private:
  std::vector<Candidate> heap_;
};

}  // namespace offroad::detail
