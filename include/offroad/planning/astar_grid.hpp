#pragma once
/// \file
/// AStarGrid: optimal 8-connected A* over any per-cell cost grid (the paper's medium-range planner).
///
/// A *cost source* is any type `C` with
///   - `int width() const`, `int height() const`, and
///   - `c.cost(ix, iy)` or `c(ix, iy)` returning a floating-point cost (lethal when is_lethal(),
///     i.e. +inf or NaN) or a `bool` occupancy (true = occupied = lethal, false = cost 0);
///   - optionally `geometry()` returning a GridGeometry (its resolution scales the costs and places
///     the world points; without it cells are 1 unit wide with cell (0, 0) at the origin).
/// `offroad::CostView` (GridView<const float>), GridView<const double>, GridView<const bool> and a
/// user struct over a plain occupancy array all qualify.
///
/// Edge cost between 8-neighbours a -> b (documented in docs/astar.md):
///   step_cells * resolution_m * (distance_weight + cost_weight * (c'(a) + c'(b)) / 2),
/// step_cells = 1 or sqrt(2), c'(x) = max(cost(x), min_cell_cost). The heuristic (Euclidean,
/// octile or zero) is multiplied by the cheapest possible step per metre,
/// resolution_m * (distance_weight + cost_weight * min_cell_cost), so it stays admissible and
/// consistent on weighted grids.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <type_traits>
#include <utility>
#include <vector>

#include "offroad/core/assert.hpp"
#include "offroad/core/error.hpp"
#include "offroad/core/grid_geometry.hpp"
#include "offroad/planning/detail/astar_cell_grid.hpp"
#include "offroad/planning/detail/astar_cost_source.hpp"
#include "offroad/planning/detail/astar_queues.hpp"
#include "offroad/planning/detail/astar_shortcut.hpp"

namespace offroad {

/// Heuristic policy. All are multiplied by the cheapest step per metre (admissible on weighted grids).
enum class AStarHeuristic : std::uint8_t {
  kEuclidean,  ///< straight-line distance: the paper's choice
  kOctile,     ///< exact 8-connected distance on a free grid: tighter, fewer expansions
  kZero,       ///< no heuristic: Dijkstra
};

/// Whether a diagonal move may squeeze past a lethal orthogonal neighbour.
enum class CornerCutting : std::uint8_t {
  kForbidden,  ///< a diagonal needs both orthogonal neighbours free (the MovingAI rule)
  kAllowed,    ///< only the target cell must be free
};

/// Configuration of AStarGrid.
struct AStarGridParams {
  AStarHeuristic heuristic = AStarHeuristic::kEuclidean;
  CornerCutting corner_cutting = CornerCutting::kForbidden;
  /// Cost per metre travelled over a cell of cost min_cell_cost (> 0).
  double distance_weight = 1.0;
  /// Cost per metre per unit of cell cost (>= 0).
  double cost_weight = 1.0;
  /// Cell costs below this floor are raised to it (>= 0); a higher floor tightens the heuristic.
  double min_cell_cost = 0.0;
  /// When the goal is lethal or unreachable, return the path to the reachable cell closest to it
  /// (status ReachedClosest) instead of NoPath.
  bool fallback_to_closest = true;
  /// A start inside a lethal cell escapes to the nearest free cell within this distance (metres,
  /// between cell centres); 0 disables the escape (status InvalidStart).
  double max_start_escape_m = std::numeric_limits<double>::infinity();
  /// Expansion budget per search; 0 = unlimited. When spent, the search returns the path to the
  /// expanded cell closest to the goal with status BudgetExhausted.
  std::size_t max_expansions = 0;
  /// Also compute the line-of-sight shortcut of the path (AStarResult::shortcut).
  bool shortcut = false;
  /// Unreachable-goal probe: once a search has expanded this many cells without reaching a free
  /// goal, a flood fill of at most this many cells from the goal checks whether the goal lies in a
  /// sealed pocket. If so, the search stops at the nearest reachable cell outside the pocket
  /// instead of expanding everything it can reach. 0 disables the probe.
  std::size_t unreachable_probe_cells = 4096;

  /// Throws InvalidParameter naming the offending field.
  void validate() const {
    require(std::isfinite(distance_weight) && distance_weight > 0.0, "distance_weight", "must be finite and > 0");
    require(std::isfinite(cost_weight) && cost_weight >= 0.0, "cost_weight", "must be finite and >= 0");
    require(std::isfinite(min_cell_cost) && min_cell_cost >= 0.0, "min_cell_cost", "must be finite and >= 0");
    require(max_start_escape_m >= 0.0, "max_start_escape_m", "must be >= 0 (infinity for no limit)");
    require(heuristic == AStarHeuristic::kEuclidean || heuristic == AStarHeuristic::kOctile ||
                heuristic == AStarHeuristic::kZero,
            "heuristic", "unknown value");
    require(corner_cutting == CornerCutting::kForbidden || corner_cutting == CornerCutting::kAllowed, "corner_cutting",
            "unknown value");
  }
};

/// Outcome of a search.
enum class AStarStatus : std::uint8_t {
  kReached,          ///< the path ends at the goal (after projection into the map)
  kReachedClosest,   ///< goal lethal or unreachable: the path ends at the reachable cell closest to it
  kBudgetExhausted,  ///< max_expansions spent: the path ends at the expanded cell closest to the goal
  kNoPath,           ///< goal lethal or unreachable and fallback_to_closest is off
  kInvalidStart,     ///< start outside the map, or lethal with no free cell within max_start_escape_m
  kInvalidGoal,      ///< goal coordinates not finite
};

/// Name of a status, for logs and tools.
inline const char* to_string(AStarStatus status) {
  switch (status) {
    case AStarStatus::kReached:
      return "reached";
    case AStarStatus::kReachedClosest:
      return "reached_closest";
    case AStarStatus::kBudgetExhausted:
      return "budget_exhausted";
    case AStarStatus::kNoPath:
      return "no_path";
    case AStarStatus::kInvalidStart:
      return "invalid_start";
    case AStarStatus::kInvalidGoal:
      return "invalid_goal";
  }
  return "unknown";
}

/// Result of AStarGrid::plan. Reuse one object across searches: its vectors keep their capacity.
struct AStarResult {
  AStarStatus status = AStarStatus::kNoPath;
  /// The 8-connected path, start first (the escaped start when start_escaped) to end_cell.
  std::vector<Eigen::Vector2i> cells;
  /// World centre of each cell of `cells` (through the source's GridGeometry).
  std::vector<Eigen::Vector2d> points;
  /// Line-of-sight shortcut of `points` (first and last kept), only when AStarGridParams::shortcut.
  std::vector<Eigen::Vector2d> shortcut;
  /// Cost of `cells` (see the edge cost in the file comment); +inf without a path.
  double cost = std::numeric_limits<double>::infinity();
  /// Cells expanded (closed) by the search.
  std::size_t expansions = 0;
  /// Start cell searched from (differs from the requested one when start_escaped).
  Eigen::Vector2i start_cell{0, 0};
  /// Goal cell searched towards (the requested goal clamped into the map when goal_projected).
  Eigen::Vector2i goal_cell{0, 0};
  /// Last cell of the path.
  Eigen::Vector2i end_cell{0, 0};
  bool start_escaped = false;
  bool goal_projected = false;

  /// True when `cells` holds a path (Reached, ReachedClosest or BudgetExhausted).
  bool has_path() const {
    return status == AStarStatus::kReached || status == AStarStatus::kReachedClosest ||
           status == AStarStatus::kBudgetExhausted;
  }
};

/// A* on 8-connected cost grids with preallocated flat state indexed by cell (a padded grid with a
/// lethal border, generation stamps instead of clearing). After warm-up on a grid size, searches
/// allocate nothing: the only growth left is an AStarResult or a radix bucket needing more room
/// than ever before. Not thread-safe: use one instance per thread.
class AStarGrid {
 public:
  explicit AStarGrid(const AStarGridParams& params = AStarGridParams{}) : params_(params) { params_.validate(); }

  const AStarGridParams& params() const { return params_; }
  /// Replaces the parameters (validated; throws InvalidParameter).
  void set_params(const AStarGridParams& params) {
    params.validate();
    params_ = params;
  }

  /// Preallocates the state for a width x height grid (plan() does it on a size change).
  void reserve(int width, int height) {
    OFFROAD_ASSERT(width >= 0 && height >= 0, "grid size must be non-negative");
    if (width == cells_.width() && height == cells_.height()) return;
    cells_.resize(width, height);
    radix_queue_.reserve();
    // Each expansion pushes at most 8 entries, so 8 per cell bounds the binary queue.
    binary_queue_.reserve(8 * cells_.cells() + 8);
    bucket_queue_.reserve(cells_.padded_cells());
  }

  /// Plans from cell `start` to cell `goal` (a goal outside the map is projected into it).
  template <typename Costs>
  AStarResult plan(const Costs& costs, const Eigen::Vector2i& start, const Eigen::Vector2i& goal) {
    AStarResult result;
    plan(costs, start, goal, result);
    return result;
  }

  /// As above, filling `out` (reusing its capacity); returns out.status.
  template <typename Costs>
  AStarStatus plan(const Costs& costs, const Eigen::Vector2i& start, const Eigen::Vector2i& goal, AStarResult& out) {
    const GridGeometry geometry = detail::astar_geometry(costs);
    OFFROAD_ASSERT(geometry.width == costs.width() && geometry.height == costs.height(),
                   "the source geometry must match its size");
    reset_result(out);
    const int w = costs.width();
    const int h = costs.height();
    if (w <= 0 || h <= 0 || !geometry.contains(start.x(), start.y())) {
      out.status = AStarStatus::kInvalidStart;
      return out.status;
    }
    reserve(w, h);
    load(costs, geometry.resolution_m);
    return search(geometry, start, goal, out);
  }

  /// Plans between world points (metres) through the source's geometry; the start must lie in the map.
  template <typename Costs>
  AStarStatus plan_world(const Costs& costs, const Eigen::Vector2d& start_xy, const Eigen::Vector2d& goal_xy,
                         AStarResult& out) {
    const GridGeometry geometry = detail::astar_geometry(costs);
    if (!std::isfinite(goal_xy.x()) || !std::isfinite(goal_xy.y())) {
      reset_result(out);
      out.status = AStarStatus::kInvalidGoal;
      return out.status;
    }
    if (!std::isfinite(start_xy.x()) || !std::isfinite(start_xy.y())) {
      reset_result(out);
      out.status = AStarStatus::kInvalidStart;
      return out.status;
    }
    return plan(costs, world_to_cell(geometry, start_xy), world_to_cell(geometry, goal_xy), out);
  }

  /// By-value form of plan_world.
  template <typename Costs>
  AStarResult plan_world(const Costs& costs, const Eigen::Vector2d& start_xy, const Eigen::Vector2d& goal_xy) {
    AStarResult result;
    plan_world(costs, start_xy, goal_xy, result);
    return result;
  }

 private:
  static constexpr double kSqrt2 = 1.4142135623730950488;
  /// The eight moves: 0-3 straight, 4-7 diagonal.
  static constexpr std::int32_t kMoveDx[8] = {1, -1, 0, 0, 1, -1, 1, -1};
  static constexpr std::int32_t kMoveDy[8] = {0, 0, 1, -1, 1, 1, -1, -1};
  /// Bits of the straight neighbours (+x, -x, +y, -y) that diagonal move k passes: without corner
  /// cutting both must be free.
  static constexpr std::uint32_t kDiagonalNeeds[8] = {0, 0, 0, 0, 0x1 | 0x4, 0x2 | 0x4, 0x1 | 0x8, 0x2 | 0x8};

  enum class QueueKind : std::uint8_t { kRadix, kBinary, kBucket };

  struct SearchOutcome {
    AStarStatus status;
    std::uint32_t end;
    std::size_t expansions;
    /// g of `end` (the bucket queue keeps g in its entries, not in the cell state's g array).
    double end_g = 0.0;
  };

  /// What one search's steps share, copied into locals: the queues store through uint32 pointers,
  /// which could alias members such as the cell state's pitch, so the loop reads no member per cell.
  struct SearchFrame {
    double* g;
    detail::AStarTag* tags;
    float* half_step_cost;
    std::int32_t pitch;
    double inv_pitch;
    std::uint32_t generation;
    detail::AStarTag generation_tag;
    std::int32_t goal_x;
    std::int32_t goal_y;
    std::uint32_t goal_index;
    double heuristic_scale;
  };

  /// The cell being expanded.
  struct Expansion {
    std::uint32_t index;
    double g;
    double half_step_cost;
    std::int32_t x;
    std::int32_t y;
    /// Passability of the four straight neighbours, closed or not (bits: +x, -x, +y, -y).
    std::uint32_t straight_free;
  };

  /// The expanded cell closest to the goal (squared distance in cells, ties to the smaller g).
  struct Closest {
    std::int64_t d2;
    double g;
    std::uint32_t index;

    /// True when the cell replaced the closest one.
    bool offer(std::int64_t cell_d2, double cell_g, std::uint32_t cell_index) {
      if (!(cell_d2 < d2 || (cell_d2 == d2 && cell_g < g))) return false;
      d2 = cell_d2;
      g = cell_g;
      index = cell_index;
      return true;
    }
  };

  static Eigen::Vector2i world_to_cell(const GridGeometry& g, const Eigen::Vector2d& p) {
    // Clamp far away points before the int conversion; projection clamps them into the map anyway.
    const double limit = 1e9;
    const double cx = std::clamp(std::floor(p.x() / g.resolution_m) - static_cast<double>(g.origin_gx), -limit, limit);
    const double cy = std::clamp(std::floor(p.y() / g.resolution_m) - static_cast<double>(g.origin_gy), -limit, limit);
    return {static_cast<int>(cx), static_cast<int>(cy)};
  }

  static void reset_result(AStarResult& out) {
    out.status = AStarStatus::kNoPath;
    out.cells.clear();
    out.points.clear();
    out.shortcut.clear();
    out.cost = std::numeric_limits<double>::infinity();
    out.expansions = 0;
    out.start_escaped = false;
    out.goal_projected = false;
  }

  /// Fills the padded grid of half step costs (half the cost of a unit step into or out of each
  /// cell, lethal kept as inf/NaN), then measures it for the choice of queue.
  template <typename Costs>
  void load(const Costs& costs, double resolution_m) {
    const float base = static_cast<float>(0.5 * resolution_m * params_.distance_weight);
    const float slope = static_cast<float>(0.5 * resolution_m * params_.cost_weight);
    const float floor_cost = static_cast<float>(params_.min_cell_cost);
    detail::astar_load_half_step_costs(costs, base, slope, floor_cost, cells_.half_step_cost(), cells_.pitch());
    uniform_costs_ = detail::astar_costs_look_uniform(cells_.half_step_cost(), cells_.padded_cells());
    // Only the bucket queue (graded costs) needs the largest half step cost.
    max_half_step_cost_ =
        uniform_costs_ ? 0.0f : detail::astar_largest_finite_cost(cells_.half_step_cost(), cells_.padded_cells());
  }

  /// Nearest free cell (Euclidean, in cells) to (cx, cy) within squared radius max_d2; returns the
  /// squared distance (or -1 when none) and the cell through `found`.
  std::int64_t nearest_free(int cx, int cy, double max_d2, Eigen::Vector2i& found) const {
    return detail::astar_nearest_cell(cells_.half_cost_grid(), cx, cy, max_d2, found,
                                      [this](std::uint32_t i) { return cells_.free_at(i); });
  }

  /// Escapes a lethal start to the nearest free cell within max_start_escape_m; false when none.
  bool escape_start(const GridGeometry& geometry, Eigen::Vector2i& start, AStarResult& out) const {
    if (cells_.free_at(cells_.index_of(start.x(), start.y()))) return true;
    const double r_cells = params_.max_start_escape_m / geometry.resolution_m;
    const double max_d2 = std::isfinite(r_cells) ? r_cells * r_cells * (1.0 + 1e-12) : 1e300;
    if (nearest_free(start.x(), start.y(), max_d2, start) < 0) return false;
    out.start_escaped = true;
    return true;
  }

  AStarStatus search(const GridGeometry& geometry, const Eigen::Vector2i& start_in, const Eigen::Vector2i& goal_in,
                     AStarResult& out) {
    Eigen::Vector2i start = start_in;
    if (!escape_start(geometry, start, out)) {
      out.status = AStarStatus::kInvalidStart;
      return out.status;
    }
    Eigen::Vector2i goal{std::clamp(goal_in.x(), 0, cells_.width() - 1),
                         std::clamp(goal_in.y(), 0, cells_.height() - 1)};
    out.goal_projected = goal != goal_in;
    out.start_cell = start;
    out.goal_cell = goal;

    // The exact lower bound on the distance any reachable cell can have to a lethal goal: reaching
    // it ends the search early instead of exhausting the whole reachable region.
    const bool goal_lethal = !cells_.free_at(cells_.index_of(goal.x(), goal.y()));
    std::int64_t stop_d2 = 0;
    if (goal_lethal) {
      Eigen::Vector2i unused;
      stop_d2 = nearest_free(goal.x(), goal.y(), 1e300, unused);
    }

    const double heuristic_scale =
        geometry.resolution_m * (params_.distance_weight + params_.cost_weight * params_.min_cell_cost);
    const bool corner_cutting = params_.corner_cutting == CornerCutting::kAllowed;
    const SearchOutcome outcome =
        dispatch(params_.heuristic, corner_cutting, choose_queue(), start, goal, heuristic_scale, goal_lethal, stop_d2);
    out.expansions = outcome.expansions;
    if (outcome.status == AStarStatus::kReachedClosest && !params_.fallback_to_closest) {
      out.status = AStarStatus::kNoPath;
      return out.status;
    }
    out.status = outcome.status;
    extract_path(outcome.end, outcome.end_g, geometry, out);
    return out.status;
  }

  /// Uniform costs (occupancy grids, MovingAI) make f a sum of 1 and sqrt(2) steps with many exact
  /// ties: the radix heap. Graded maps use the bucket queue when its key spread bound is usable,
  /// else the binary heap. The choice never changes the result.
  QueueKind choose_queue() {
    if (uniform_costs_) return QueueKind::kRadix;
    // Float keys round by up to an ulp of f; any f is below cells * 2 sqrt(2) * max_half_step_cost_,
    // so keeping cells under 2^22 keeps rounding far inside the ring's spare half. Larger maps and
    // extreme costs use the binary heap.
    if (max_half_step_cost_ > 0.0f && max_half_step_cost_ < 1e6f && cells_.cells() < (std::size_t{1} << 22)) {
      // Open keys lie within twice the largest edge cost, 2 * 2 sqrt(2) * max_half_step_cost_, of
      // the smallest, with a margin.
      bucket_queue_.set_key_spread(4.0 * kSqrt2 * static_cast<double>(max_half_step_cost_) * 1.0625 + 1e-30);
      return QueueKind::kBucket;
    }
    return QueueKind::kBinary;
  }

  template <AStarHeuristic H, bool kCornerCutting, typename... Args>
  SearchOutcome dispatch_queue(QueueKind queue, Args&&... args) {
    switch (queue) {
      case QueueKind::kRadix:
        return run<H, kCornerCutting>(radix_queue_, std::forward<Args>(args)...);
      case QueueKind::kBinary:
        return run<H, kCornerCutting>(binary_queue_, std::forward<Args>(args)...);
      case QueueKind::kBucket:
        break;
    }
    return run<H, kCornerCutting>(bucket_queue_, std::forward<Args>(args)...);
  }

  /// The search is a template on the heuristic, the corner rule and the queue: chosen once here.
  template <typename... Args>
  SearchOutcome dispatch(AStarHeuristic heuristic, bool corner_cutting, QueueKind queue, Args&&... args) {
    switch (heuristic) {
      case AStarHeuristic::kOctile:
        return dispatch_corners<AStarHeuristic::kOctile>(corner_cutting, queue, std::forward<Args>(args)...);
      case AStarHeuristic::kEuclidean:
        return dispatch_corners<AStarHeuristic::kEuclidean>(corner_cutting, queue, std::forward<Args>(args)...);
      case AStarHeuristic::kZero:
        break;
    }
    return dispatch_corners<AStarHeuristic::kZero>(corner_cutting, queue, std::forward<Args>(args)...);
  }

  template <AStarHeuristic H, typename... Args>
  SearchOutcome dispatch_corners(bool corner_cutting, QueueKind queue, Args&&... args) {
    if (corner_cutting) return dispatch_queue<H, true>(queue, std::forward<Args>(args)...);
    return dispatch_queue<H, false>(queue, std::forward<Args>(args)...);
  }

  template <AStarHeuristic H>
  static double heuristic(int x, int y, int gx, int gy, double heuristic_scale) {
    if constexpr (H == AStarHeuristic::kZero) {
      (void)x, (void)y, (void)gx, (void)gy, (void)heuristic_scale;
      return 0.0;
    } else {
      const double dx = std::abs(static_cast<double>(x - gx));
      const double dy = std::abs(static_cast<double>(y - gy));
      if constexpr (H == AStarHeuristic::kOctile) {
        return heuristic_scale * (std::max(dx, dy) + (kSqrt2 - 1.0) * std::min(dx, dy));
      } else {
        return heuristic_scale * std::sqrt(dx * dx + dy * dy);
      }
    }
  }

  SearchFrame make_frame(const Eigen::Vector2i& goal, double heuristic_scale) {
    const std::uint32_t generation = cells_.next_generation();
    return SearchFrame{cells_.g(),
                       cells_.tags(),
                       cells_.half_step_cost(),
                       static_cast<std::int32_t>(cells_.pitch()),
                       1.0 / static_cast<double>(cells_.pitch()),
                       generation,
                       static_cast<detail::AStarTag>(generation << 3),
                       goal.x(),
                       goal.y(),
                       cells_.index_of(goal.x(), goal.y()),
                       heuristic_scale};
  }

  /// The search loop: pops until the goal, the budget, an early stop near an unreachable goal, or
  /// an empty queue. `Queue` is one of detail/astar_queues.hpp.
  template <AStarHeuristic H, bool kCornerCutting, typename Queue>
  SearchOutcome run(Queue& queue, const Eigen::Vector2i& start, const Eigen::Vector2i& goal, double heuristic_scale,
                    bool goal_lethal, std::int64_t stop_d2) {
    const SearchFrame frame = make_frame(goal, heuristic_scale);
    const std::uint32_t start_index = cells_.index_of(start.x(), start.y());
    SearchOutcome outcome{AStarStatus::kReachedClosest, start_index, 0};
    if (start_index == frame.goal_index) {
      outcome.status = AStarStatus::kReached;
      return outcome;
    }
    const std::size_t budget = params_.max_expansions;
    queue.clear();
    bool stop_enabled = goal_lethal;
    const std::size_t probe_at = goal_lethal ? 0 : params_.unreachable_probe_cells;
    Closest closest{std::numeric_limits<std::int64_t>::max(), 0.0, start_index};
    std::size_t expansions = 0;

    frame.g[start_index] = 0.0;
    frame.tags[start_index] = frame.generation_tag;
    queue.push(heuristic<H>(start.x(), start.y(), frame.goal_x, frame.goal_y, heuristic_scale), start_index, 0.0);

    for (;;) {
      detail::AStarQueueEntry entry;
      double g_u;
      if constexpr (Queue::kKeepsG) {
        if (!queue.pop(entry, g_u)) break;
      } else {
        if (!queue.pop(entry)) break;
      }
      const std::uint32_t u = entry.node;
      if (!detail::astar_open(frame.half_step_cost[u])) continue;  // a stale duplicate: closed with a smaller f
      if constexpr (!Queue::kKeepsG) g_u = frame.g[u];
      if (budget != 0 && expansions == budget) {
        outcome.status = AStarStatus::kBudgetExhausted;
        break;
      }
      ++expansions;
      if (u == frame.goal_index) {
        outcome.status = AStarStatus::kReached;
        closest.index = u;
        closest.g = g_u;
        break;
      }
      const std::int32_t uy = row_of(u, frame);
      const std::int32_t x = static_cast<std::int32_t>(u) - uy * frame.pitch - 1;
      const std::int32_t y = uy - 1;
      const std::int64_t d2 = static_cast<std::int64_t>(x - frame.goal_x) * (x - frame.goal_x) +
                              static_cast<std::int64_t>(y - frame.goal_y) * (y - frame.goal_y);
      if (closest.offer(d2, g_u, u) && stop_enabled && d2 <= stop_d2) break;
      if (expansions == probe_at && goal_sealed_off<kCornerCutting>(frame, probe_at)) {
        // The goal is unreachable: the best any search can do is the nearest free cell outside its
        // region. Stop once a settled cell is that close (perhaps right now).
        stop_d2 = nearest_free_outside_goal_region(frame);
        if (stop_d2 >= 0) {
          stop_enabled = true;
          if (closest.d2 <= stop_d2) break;
        }
      }
      expand<H, kCornerCutting>(queue, frame, u, g_u, x, y);
    }
    outcome.end = closest.index;
    outcome.end_g = closest.g;
    outcome.expansions = expansions;
    return outcome;
  }

  /// Padded row of index u without the integer division's latency on the pop-to-push dependency
  /// chain: the double quotient is within one of the exact one, corrected either way.
  [[gnu::always_inline]] static std::int32_t row_of(std::uint32_t u, const SearchFrame& frame) {
    std::int32_t row = static_cast<std::int32_t>(static_cast<double>(u) * frame.inv_pitch);
    row -= static_cast<std::int32_t>(row * frame.pitch > static_cast<std::int32_t>(u));
    row += static_cast<std::int32_t>((row + 1) * frame.pitch <= static_cast<std::int32_t>(u));
    return row;
  }

  /// Whether the flood fill of at most `limit` cells from the goal proves it unreachable (see
  /// detail::astar_region_sealed_off); marks the goal's region with the search's generation.
  template <bool kCornerCutting>
  bool goal_sealed_off(const SearchFrame& frame, std::size_t limit) {
    const detail::AStarTag* const tags = cells_.tags();
    return detail::astar_region_sealed_off<kCornerCutting>(
        cells_.half_cost_grid(), frame.goal_index, limit, frame.generation, cells_.flood_mark(), cells_.flood_queue(),
        [&](std::uint32_t i) { return detail::astar_tag_generation(tags[i]) == frame.generation; });
  }

  /// Squared distance from the goal to the nearest free cell outside the goal's flood-filled region
  /// (-1 when none).
  std::int64_t nearest_free_outside_goal_region(const SearchFrame& frame) const {
    Eigen::Vector2i unused;
    return detail::astar_nearest_cell(
        cells_.half_cost_grid(), frame.goal_x, frame.goal_y, 1e300, unused,
        [&](std::uint32_t i) { return cells_.free_at(i) && cells_.flood_mark()[i] != frame.generation; });
  }

  /// Closes cell u, at (x, y), and relaxes its eight moves.
  template <AStarHeuristic H, bool kCornerCutting, typename Queue>
  [[gnu::always_inline]] void expand(Queue& queue, const SearchFrame& frame, std::uint32_t u, double g_u,
                                     std::int32_t x, std::int32_t y) {
    float* const half_step_cost = frame.half_step_cost;
    const float half_cost_u = half_step_cost[u];
    // Closing flips the sign: one load and one unsigned compare per neighbour then reject closed,
    // lethal (inf) and NaN cells alike, before the tag or g.
    half_step_cost[u] = -half_cost_u;
    std::uint32_t straight_free = 0;
    if constexpr (!kCornerCutting) {
      // Loaded once for the four diagonals: a diagonal passes two straight neighbours.
      const std::uint32_t pitch = static_cast<std::uint32_t>(frame.pitch);
      straight_free = static_cast<std::uint32_t>(detail::astar_passable(half_step_cost[u + 1])) |
                      static_cast<std::uint32_t>(detail::astar_passable(half_step_cost[u - 1])) << 1 |
                      static_cast<std::uint32_t>(detail::astar_passable(half_step_cost[u + pitch])) << 2 |
                      static_cast<std::uint32_t>(detail::astar_passable(half_step_cost[u - pitch])) << 3;
    }
    const Expansion e{u, g_u, static_cast<double>(half_cost_u), x, y, straight_free};
    relax<0, H, kCornerCutting>(queue, frame, e);
    relax<1, H, kCornerCutting>(queue, frame, e);
    relax<2, H, kCornerCutting>(queue, frame, e);
    relax<3, H, kCornerCutting>(queue, frame, e);
    relax<4, H, kCornerCutting>(queue, frame, e);
    relax<5, H, kCornerCutting>(queue, frame, e);
    relax<6, H, kCornerCutting>(queue, frame, e);
    relax<7, H, kCornerCutting>(queue, frame, e);
  }

  /// Move k of the expanded cell: opens or improves the neighbour when it is free and not closed.
  template <int k, AStarHeuristic H, bool kCornerCutting, typename Queue>
  [[gnu::always_inline]] void relax(Queue& queue, const SearchFrame& frame, const Expansion& e) {
    if constexpr (!kCornerCutting && k >= 4) {
      if ((e.straight_free & kDiagonalNeeds[k]) != kDiagonalNeeds[k]) return;
    }
    const std::uint32_t v =
        static_cast<std::uint32_t>(static_cast<std::int32_t>(e.index) + kMoveDy[k] * frame.pitch + kMoveDx[k]);
    const float half_cost_v = frame.half_step_cost[v];
    if (!detail::astar_open(half_cost_v)) return;  // closed, lethal or NaN
    const double g_new = e.g + (k >= 4 ? kSqrt2 : 1.0) * (e.half_step_cost + static_cast<double>(half_cost_v));
    if (detail::astar_tag_generation(frame.tags[v]) == frame.generation) {  // open: closed cells were rejected above
      if constexpr (Queue::kKeepsG) {
        if (!queue.remove_if_improved(v, g_new)) return;
      } else {
        if (!(g_new < frame.g[v])) return;
      }
    }
    if constexpr (!Queue::kKeepsG) frame.g[v] = g_new;
    frame.tags[v] = static_cast<detail::AStarTag>(static_cast<std::uint32_t>(frame.generation_tag) | k);
    // f is summed in double and rounded once, so cells whose exact f ties (common with the octile
    // heuristic) get the same float key and take the queues' newest-first tie-breaking.
    queue.push(
        g_new + heuristic<H>(e.x + kMoveDx[k], e.y + kMoveDy[k], frame.goal_x, frame.goal_y, frame.heuristic_scale), v,
        g_new);
  }

  /// Follows the tags' moves back from `end` to the start; fills cells, points and the shortcut.
  void extract_path(std::uint32_t end, double end_g, const GridGeometry& geometry, AStarResult& out) {
    const std::int32_t pitch = static_cast<std::int32_t>(cells_.pitch());
    const std::int32_t offset[8] = {1, -1, pitch, -pitch, pitch + 1, pitch - 1, -pitch + 1, -pitch - 1};
    const std::uint32_t start_index = cells_.index_of(out.start_cell.x(), out.start_cell.y());
    out.end_cell = cells_.cell_of_index(end);
    out.cost = end == start_index ? 0.0 : end_g;
    for (std::uint32_t p = end;;) {
      out.cells.push_back(cells_.cell_of_index(p));
      if (p == start_index) break;
      p = static_cast<std::uint32_t>(static_cast<std::int32_t>(p) - offset[detail::astar_tag_move(cells_.tags()[p])]);
    }
    std::reverse(out.cells.begin(), out.cells.end());
    for (const Eigen::Vector2i& c : out.cells) out.points.push_back(geometry.cell_center(c.x(), c.y()));
    if (params_.shortcut) detail::astar_shortcut(cells_.half_cost_grid(), geometry, out.cells, out.shortcut);
  }

  AStarGridParams params_;
  detail::AStarCellState cells_;
  bool uniform_costs_ = false;
  float max_half_step_cost_ = 0.0f;
  detail::AStarRadixQueue radix_queue_;
  detail::AStarBinaryQueue binary_queue_;
  detail::AStarBucketQueue bucket_queue_;
};

}  // namespace offroad
