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

namespace detail {

template <typename C, typename = void>
struct AStarHasCostMethod : std::false_type {};
template <typename C>
struct AStarHasCostMethod<C, std::void_t<decltype(std::declval<const C&>().cost(0, 0))>> : std::true_type {};

template <typename C, typename = void>
struct AStarHasGeometry : std::false_type {};
template <typename C>
struct AStarHasGeometry<C, std::void_t<decltype(GridGeometry(std::declval<const C&>().geometry()))>> : std::true_type {
};

template <typename C, bool kHasCost = AStarHasCostMethod<C>::value>
struct AStarRawCost {
  using type = std::decay_t<decltype(std::declval<const C&>()(0, 0))>;
};
template <typename C>
struct AStarRawCost<C, true> {
  using type = std::decay_t<decltype(std::declval<const C&>().cost(0, 0))>;
};

/// Cost of cell (ix, iy) of a cost source as float (lethal = inf or NaN).
template <typename C>
inline float astar_cell_cost(const C& costs, int ix, int iy) {
  using Raw = typename AStarRawCost<C>::type;
  static_assert(std::is_same_v<Raw, bool> || std::is_floating_point_v<Raw>,
                "an AStarGrid cost source must return a floating-point cost (lethal = inf/NaN) or a bool "
                "occupancy (true = lethal); wrap integer grids in a struct with a cost(ix, iy) member");
  Raw value;
  if constexpr (AStarHasCostMethod<C>::value) {
    value = costs.cost(ix, iy);
  } else {
    value = costs(ix, iy);
  }
  if constexpr (std::is_same_v<Raw, bool>) {
    return value ? kLethalCost : 0.0f;
  } else {
    return static_cast<float>(value);
  }
}

/// Sources with `row(iy)` returning a pointer to float or double (GridView) are read row by row.
template <typename C, typename = void>
struct AStarHasRow : std::false_type {};
template <typename C>
struct AStarHasRow<C, std::void_t<decltype(std::declval<const C&>().row(0))>>
    : std::bool_constant<std::is_pointer_v<decltype(std::declval<const C&>().row(0))> &&
                         std::is_floating_point_v<
                             std::remove_cv_t<std::remove_pointer_t<decltype(std::declval<const C&>().row(0))>>>> {};

template <typename C>
inline GridGeometry astar_geometry(const C& costs) {
  if constexpr (AStarHasGeometry<C>::value) {
    return GridGeometry(costs.geometry());
  } else {
    GridGeometry g;
    g.width = costs.width();
    g.height = costs.height();
    g.resolution_m = 1.0;
    return g;
  }
}

}  // namespace detail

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
    if (width == width_ && height == height_) return;
    width_ = width;
    height_ = height;
    pitch_ = static_cast<std::uint32_t>(width) + 2;
    const std::size_t cells = static_cast<std::size_t>(pitch_) * (static_cast<std::size_t>(height) + 2);
    g_.reset(new double[cells]);
    std::fill(g_.get(), g_.get() + cells, 0.0);
    tag_.reset(new Tag[cells]);
    std::fill(tag_.get(), tag_.get() + cells, Tag{0});
    flood_mark_.reset(new std::uint32_t[cells]);
    std::fill(flood_mark_.get(), flood_mark_.get() + cells, 0u);
    factor_.reset(new float[cells]);
    // The one-cell lethal border is what lets the inner loop skip bounds checks.
    std::fill(factor_.get(), factor_.get() + cells, kLethalCost);
    // Radix buckets are vectors that keep their capacity across searches: they grow only while a
    // search needs more room than every earlier one (in practice during the first few searches).
    for (std::uint32_t i = 0; i < kBuckets; ++i) buckets_[i].reserve(1024);
    // Each expansion pushes at most 8 entries, so 8 per cell bounds the binary heap and its LIFO
    // stack: they never grow. new[] of a trivial type leaves the pages untouched until used.
    const std::size_t queue_capacity = 8 * static_cast<std::size_t>(width) * static_cast<std::size_t>(height) + 8;
    heap_.reset(new Entry[queue_capacity]);
    flood_.reset(new std::uint32_t[static_cast<std::size_t>(width) * static_cast<std::size_t>(height) + 1]);
    stack_.reset(new Entry[queue_capacity]);
    // A cell has at most one bucket entry (decrease-key unlinks the old one) and freed slots are
    // reused, so one slot per cell bounds the pool.
    links_.reset(new Link[cells]);
    live_.reset(new std::uint32_t[cells]);
    ring_.reset(new std::uint32_t[kRing]);
    generation_ = 0;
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
  struct Entry {
    std::uint32_t key;  ///< bits of the float f = g + h
    std::uint32_t node;
  };
  static constexpr std::uint32_t kBuckets = 33;
  /// A tag is generation << 3 | index of the move that reached the cell (0..7). One byte keeps
  /// the tags of a 512 x 512 grid in 264 kB; the price is clearing them every 31 searches.
  /// An enum rather than std::uint8_t: a store through an unsigned char may alias anything, which
  /// made the compiler reload every member of the queue after each tag write.
  enum class Tag : std::uint8_t {};
  static std::uint32_t tag_generation(Tag t) { return static_cast<std::uint32_t>(t) >> 3; }
  static std::uint32_t tag_move(Tag t) { return static_cast<std::uint32_t>(t) & 7u; }
  static constexpr std::uint32_t kMaxGeneration = (1u << 5) - 1u;
  static constexpr double kSqrt2 = 1.4142135623730950488;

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

  std::uint32_t index_of(int ix, int iy) const {
    return (static_cast<std::uint32_t>(iy) + 1u) * pitch_ + static_cast<std::uint32_t>(ix) + 1u;
  }

  /// Fills the padded factor grid: half the cost per cell step, lethal kept as inf/NaN.
  template <typename Costs>
  void load(const Costs& costs, double resolution_m) {
    const float base = static_cast<float>(0.5 * resolution_m * params_.distance_weight);
    const float slope = static_cast<float>(0.5 * resolution_m * params_.cost_weight);
    const float floor_cost = static_cast<float>(params_.min_cell_cost);
    // base + slope * max(c, floor) keeps lethal lethal without a select: inf stays inf, NaN stays
    // NaN (std::max returns its first argument when it is NaN), inf * 0 is NaN. The loop over row
    // pointers vectorizes.
    for (int iy = 0; iy < height_; ++iy) {
      float* const out = factor_.get() + index_of(0, iy);
      if constexpr (detail::AStarHasRow<Costs>::value) {
        const auto* const in = costs.row(iy);
        for (int ix = 0; ix < width_; ++ix) out[ix] = base + slope * std::max(static_cast<float>(in[ix]), floor_cost);
      } else {
        for (int ix = 0; ix < width_; ++ix) {
          out[ix] = base + slope * std::max(detail::astar_cell_cost(costs, ix, iy), floor_cost);
        }
      }
    }
    // Uniform free costs (occupancy grids, MovingAI) pick the radix heap. The choice only affects
    // speed, never the result, so a sparse sample of cells decides it.
    const std::size_t cells = static_cast<std::size_t>(pitch_) * (static_cast<std::size_t>(height_) + 2);
    float lo = kLethalCost;
    float hi = -kLethalCost;
    for (std::size_t i = 0; i < cells; i += 61) {
      const float v = factor_[i];
      if (v < kLethalCost) {
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
    }
    uniform_costs_ = !(hi > lo);
    // The bucket queue needs the largest free factor (it bounds the spread of open keys).
    // Factors are positive, so their bits order as int32 (inf, +NaN above 0x7f800000, -NaN
    // negative): an integer max over the finite ones vectorizes where a float max cannot.
    std::int32_t max_bits = 0;
    if (!uniform_costs_) {  // the radix heap (uniform costs) does not need it
      const float* const f = factor_.get();
      for (std::size_t i = 0; i < cells; ++i) {
        std::int32_t bits;
        std::memcpy(&bits, f + i, sizeof bits);
        max_bits = std::max(max_bits, bits < 0x7f800000 ? bits : 0);
      }
    }
    std::memcpy(&max_factor_, &max_bits, sizeof max_factor_);
  }

  /// A search marks a closed cell by flipping the sign of its factor (see run()); these read
  /// through that mark. factor_abs() is the cell's factor, free_at() its passability.
  static std::uint32_t bits_of(float f) {
    std::uint32_t bits;
    std::memcpy(&bits, &f, sizeof bits);
    return bits;
  }
  /// Free (finite factor), closed or not: +-inf and NaN of either sign are lethal.
  static bool passable_bits(float f) { return (bits_of(f) & 0x7fffffffu) < 0x7f800000u; }
  /// Free and not closed: a non-negative finite factor (the sign bit marks closed).
  static bool open_bits(float f) { return bits_of(f) < 0x7f800000u; }
  float factor_abs(std::uint32_t index) const { return std::fabs(factor_[index]); }
  bool free_at(std::uint32_t index) const { return passable_bits(factor_[index]); }

  /// Nearest free cell (Euclidean, in cells) to (cx, cy) within squared radius max_d2; returns the
  /// squared distance (or -1 when none) and the cell through `found`.
  std::int64_t nearest_free(int cx, int cy, double max_d2, Eigen::Vector2i& found) const {
    return nearest_free_if(cx, cy, max_d2, found, [this](std::uint32_t i) { return free_at(i); });
  }

  /// As nearest_free, for the cells accepted by `accept(index)`.
  template <typename Accept>
  std::int64_t nearest_free_if(int cx, int cy, double max_d2, Eigen::Vector2i& found, const Accept& accept) const {
    if (accept(index_of(cx, cy))) {
      found = {cx, cy};
      return 0;
    }
    std::int64_t best = -1;
    const int max_r = std::max(std::max(cx, width_ - 1 - cx), std::max(cy, height_ - 1 - cy));
    for (int r = 1; r <= max_r; ++r) {
      const std::int64_t r2 = static_cast<std::int64_t>(r) * r;
      if (static_cast<double>(r2) > max_d2) break;
      if (best >= 0 && r2 > best) break;
      auto visit = [&](int x, int y) {
        if (x < 0 || y < 0 || x >= width_ || y >= height_ || !accept(index_of(x, y))) return;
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

  AStarStatus search(const GridGeometry& geometry, const Eigen::Vector2i& start_in, const Eigen::Vector2i& goal_in,
                     AStarResult& out) {
    Eigen::Vector2i start = start_in;
    if (!free_at(index_of(start.x(), start.y()))) {
      const double r_cells = params_.max_start_escape_m / geometry.resolution_m;
      const double max_d2 = std::isfinite(r_cells) ? r_cells * r_cells * (1.0 + 1e-12) : 1e300;
      if (nearest_free(start.x(), start.y(), max_d2, start) < 0) {
        out.status = AStarStatus::kInvalidStart;
        return out.status;
      }
      out.start_escaped = true;
    }
    Eigen::Vector2i goal{std::clamp(goal_in.x(), 0, width_ - 1), std::clamp(goal_in.y(), 0, height_ - 1)};
    out.goal_projected = goal != goal_in;
    out.start_cell = start;
    out.goal_cell = goal;

    // The exact lower bound on the distance any reachable cell can have to a lethal goal: reaching
    // it ends the search early instead of exhausting the whole reachable region.
    const bool goal_lethal = !free_at(index_of(goal.x(), goal.y()));
    std::int64_t stop_d2 = 0;
    if (goal_lethal) {
      Eigen::Vector2i unused;
      stop_d2 = nearest_free(goal.x(), goal.y(), 1e300, unused);
    }

    const double hscale =
        geometry.resolution_m * (params_.distance_weight + params_.cost_weight * params_.min_cell_cost);
    const bool cut = params_.corner_cutting == CornerCutting::kAllowed;
    // Uniform costs (occupancy grids, MovingAI) make f a sum of 1 and sqrt(2) steps with many exact
    // ties: the radix heap wins there (1.5 vs 2.8 ms on Berlin_0_512). Graded maps use the bucket
    // queue when the key spread bound is usable (finite, not huge), else the binary heap.
    const double spread = 4.0 * kSqrt2 * static_cast<double>(max_factor_) * 1.0625 + 1e-30;
    Queue queue = uniform_costs_ ? Queue::kRadix : Queue::kBinary;
    // Float keys round by up to an ulp of f; any f is below cells * 2 sqrt(2) * max_factor, so
    // keeping cells under 2^22 keeps rounding far inside the ring's spare half. Larger maps and
    // extreme factors use the binary heap.
    const std::size_t cells = static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_);
    if (!uniform_costs_ && max_factor_ > 0.0f && max_factor_ < 1e6f && cells < (std::size_t{1} << 22)) {
      queue = Queue::kBucket;
      bucket_inv_width_ = static_cast<double>(kRing / 2) / spread;
    }
    SearchOutcome outcome{};
    switch (params_.heuristic) {
      case AStarHeuristic::kOctile:
        outcome = dispatch<AStarHeuristic::kOctile>(cut, queue, start, goal, hscale, goal_lethal, stop_d2);
        break;
      case AStarHeuristic::kEuclidean:
        outcome = dispatch<AStarHeuristic::kEuclidean>(cut, queue, start, goal, hscale, goal_lethal, stop_d2);
        break;
      case AStarHeuristic::kZero:
        outcome = dispatch<AStarHeuristic::kZero>(cut, queue, start, goal, hscale, goal_lethal, stop_d2);
        break;
    }
    out.expansions = outcome.expansions;
    if (outcome.status == AStarStatus::kReachedClosest && !params_.fallback_to_closest) {
      out.status = AStarStatus::kNoPath;
      return out.status;
    }
    out.status = outcome.status;
    extract_path(outcome.end, outcome.end_g, geometry, out);
    return out.status;
  }

  struct SearchOutcome {
    AStarStatus status;
    std::uint32_t end;
    std::size_t expansions;
    /// g of `end` (the bucket queue keeps g in its entries, not in g_).
    double end_g = 0.0;
  };

  enum class Queue : std::uint8_t { kRadix, kBinary, kBucket };

  template <AStarHeuristic H, bool kCut, typename... Args>
  SearchOutcome dispatch_queue(Queue queue, Args&&... args) {
    switch (queue) {
      case Queue::kRadix:
        return run<H, kCut, Queue::kRadix>(std::forward<Args>(args)...);
      case Queue::kBinary:
        return run<H, kCut, Queue::kBinary>(std::forward<Args>(args)...);
      case Queue::kBucket:
        break;
    }
    return run<H, kCut, Queue::kBucket>(std::forward<Args>(args)...);
  }

  template <AStarHeuristic H, typename... Args>
  SearchOutcome dispatch(bool cut, Queue queue, Args&&... args) {
    if (cut) return dispatch_queue<H, true>(queue, std::forward<Args>(args)...);
    return dispatch_queue<H, false>(queue, std::forward<Args>(args)...);
  }

  template <AStarHeuristic H>
  static double heuristic(int x, int y, int gx, int gy, double hscale) {
    if constexpr (H == AStarHeuristic::kZero) {
      (void)x, (void)y, (void)gx, (void)gy, (void)hscale;
      return 0.0;
    } else {
      const double dx = std::abs(static_cast<double>(x - gx));
      const double dy = std::abs(static_cast<double>(y - gy));
      if constexpr (H == AStarHeuristic::kOctile) {
        return hscale * (std::max(dx, dy) + (kSqrt2 - 1.0) * std::min(dx, dy));
      } else {
        return hscale * std::sqrt(dx * dx + dy * dy);
      }
    }
  }

  // The open list is a radix heap (Ahuja, Mehlhorn, Orlin, Tarjan 1990) over the bits of the
  // float f, which order like unsigned integers for f >= 0. A* with a consistent heuristic pops f
  // in nondecreasing order, which is all a radix heap needs: a push is an append to bucket
  // bit_width(key ^ last), a pop takes from bucket 0 (keys equal to the last popped) or refills it
  // by redistributing the first non-empty bucket. Appends and sequential scans replace the
  // dependent, mispredicted loads of a binary heap's sift-down. Bucket 0 is LIFO, so among equal
  // f the newest (deepest) cell goes first: the tie-breaking towards larger g that cuts
  // expansions on open maps.
  static std::uint32_t key_of(float f) {
    std::uint32_t key;
    std::memcpy(&key, &f, sizeof key);
    return key;
  }
  std::uint32_t bucket_of(std::uint32_t key) const {
    return key == last_key_ ? 0u : 32u - static_cast<std::uint32_t>(__builtin_clz(key ^ last_key_));
  }
  void queue_clear() {
    for (std::uint32_t i = 0; i < kBuckets; ++i) buckets_[i].clear();
    nonempty_ = 0;
    last_key_ = 0;
  }
  void queue_push(std::uint32_t key, std::uint32_t node) {
    // Rounding can put a successor's f an ulp below its parent's: clamp to keep keys monotone.
    if (key < last_key_) key = last_key_;
    const std::uint32_t b = bucket_of(key);
    buckets_[b].push_back(Entry{key, node});
    nonempty_ |= std::uint64_t{1} << b;
  }
  /// False when the queue is empty.
  bool queue_pop(Entry& out) {
    if (buckets_[0].empty()) {
      const std::uint64_t rest = nonempty_ & ~std::uint64_t{1};
      if (rest == 0) return false;
      const std::uint32_t i = static_cast<std::uint32_t>(__builtin_ctzll(rest));
      std::vector<Entry>& bucket = buckets_[i];
      std::uint32_t smallest = bucket[0].key;
      for (const Entry& e : bucket) smallest = std::min(smallest, e.key);
      last_key_ = smallest;
      for (const Entry& e : bucket) {
        const std::uint32_t b = bucket_of(e.key);
        buckets_[b].push_back(e);
        nonempty_ |= std::uint64_t{1} << b;
      }
      bucket.clear();
      nonempty_ &= ~(std::uint64_t{1} << i);
    }
    out = buckets_[0].back();
    buckets_[0].pop_back();
    if (buckets_[0].empty()) nonempty_ &= ~std::uint64_t{1};
    return true;
  }

  // On graded cost maps f takes many distinct values and the radix heap moves entries through many
  // buckets; there a binary min-heap over the same keys measured faster (23 vs 27 ms for a full
  // 512 x 512 expansion), with the equal-key fast path on a LIFO stack: an entry whose key equals
  // the one being expanded cannot be beaten, so it skips the heap and newest goes first. The heap
  // pop moves the hole to the bottom along the smaller children (one comparison per level; a
  // sentinel written after the last element removes the bounds branch), then sifts the last entry up.
  void binary_clear() {
    heap_size_ = 0;
    stack_size_ = 0;
    current_key_ = 0;
  }
  void binary_push(std::uint32_t key, std::uint32_t node) {
    if (key <= current_key_) {
      stack_[stack_size_++] = Entry{key, node};
      return;
    }
    Entry* heap = heap_.get();
    std::size_t hole = heap_size_++;
    while (hole > 0) {
      const std::size_t parent = (hole - 1) >> 1;
      if (!(key < heap[parent].key)) break;
      heap[hole] = heap[parent];
      hole = parent;
    }
    heap[hole] = Entry{key, node};
  }
  bool binary_pop(Entry& out) {
    if (stack_size_ > 0) {
      out = stack_[--stack_size_];
      return true;
    }
    if (heap_size_ == 0) return false;
    Entry* heap = heap_.get();
    out = heap[0];
    current_key_ = out.key;
    const std::size_t size = --heap_size_;
    const Entry last = heap[size];
    heap[size] = Entry{std::numeric_limits<std::uint32_t>::max(), 0u};
    std::size_t hole = 0;
    for (;;) {
      std::size_t child = 2 * hole + 1;
      if (child >= size) break;
      child += static_cast<std::size_t>(heap[child + 1].key < heap[child].key);
      heap[hole] = heap[child];
      hole = child;
    }
    while (hole > 0) {
      const std::size_t parent = (hole - 1) >> 1;
      if (!(last.key < heap[parent].key)) break;
      heap[hole] = heap[parent];
      hole = parent;
    }
    heap[hole] = last;
    return true;
  }

  // On graded maps a ring of kRing buckets of width 1 / bucket_inv_width_ over the float f. With a
  // consistent heuristic and symmetric edge costs every open key lies within twice the largest edge
  // cost of the smallest one (f(v) <= f(u) + 2 c(u, v) for a successor v of the expanded u), and
  // the width is chosen so that spread covers at most half the ring: keys never wrap onto the
  // current bucket. A bucket holds a handful of entries in a doubly linked list (newest first, unlinked on
  // decrease-key) in a preallocated pool with a free list; a pop takes the smallest key of the current bucket, the
  // newest among equal keys (the same tie-breaking towards deeper cells as the LIFO stack).
  struct Link {
    std::uint32_t key;
    std::uint32_t node;
    std::uint32_t next;
    /// Previous link, or kHead | ring index for the first link of a bucket.
    std::uint32_t prev;
    /// g of the cell: while a cell is open its g lives only here (its decrease-key test reads the
    /// entry it unlinks anyway), so a search on the bucket queue never touches the 8-byte-per-cell
    /// g_ array; closed cells need no g (the path follows the tags, its cost is the last g).
    double g;
  };
  static constexpr std::uint32_t kHead = 1u << 31;
  static constexpr std::uint32_t kRing = 1u << 16;
  static constexpr std::uint32_t kNil = std::numeric_limits<std::uint32_t>::max();
  static constexpr std::uint64_t kNoBucket = std::numeric_limits<std::uint64_t>::max();

  /// Absolute bucket of f, from the double f before its rounding to the float key (the same
  /// order, one conversion less on the push path). f * bucket_inv_width_ stays far below 2^63 (see
  /// search()), so the signed conversion, one instruction, is exact enough.
  std::uint64_t bucket_abs(double f) const {
    return static_cast<std::uint64_t>(static_cast<std::int64_t>(f * bucket_inv_width_));
  }
  void bucket_clear() {
    // The ring needs no clearing: a bucket's head is read only while its occupancy bit is set.
    std::fill(occupied_, occupied_ + kRing / 64, std::uint64_t{0});
    free_head_ = kNil;
    pool_used_ = 0;
    open_size_ = 0;
    current_bucket_ = kNoBucket;  // set by the first push
  }
  void bucket_push(double f, std::uint32_t node, double g) {
    const std::uint32_t key = key_of(static_cast<float>(f));
    std::uint64_t a = bucket_abs(f);
    if (current_bucket_ == kNoBucket) {
      current_bucket_ = a;
    } else if (a < current_bucket_) {
      a = current_bucket_;  // an ulp below the current minimum from rounding
    }
    OFFROAD_ASSERT(a - current_bucket_ < kRing, "bucket queue key spread exceeded");
    std::uint32_t slot;
    if (free_head_ != kNil) {
      slot = free_head_;
      free_head_ = links_[slot].next;
    } else {
      slot = pool_used_++;
    }
    const std::uint32_t r = static_cast<std::uint32_t>(a) & (kRing - 1);
    // Most buckets are empty: the occupancy bit (an 8 kB bitmap, cache-resident) saves loading
    // the ring (256 kB) on most pushes; only the store remains.
    std::uint64_t& word = occupied_[r >> 6];
    const std::uint64_t bit = std::uint64_t{1} << (r & 63u);
    std::uint32_t head = kNil;
    if (word & bit) {
      head = ring_[r];
      links_[head].prev = slot;
    }
    links_[slot] = Link{key, node, head, kHead | r, g};
    ring_[r] = slot;
    word |= bit;
    live_[node] = slot;
    ++open_size_;
  }
  /// Removes the entry in `slot` (decrease-key: a cell whose g improved drops its old entry, so the
  /// queue never holds stale duplicates to pop and skip).
  void bucket_unlink(std::uint32_t slot) {
    Link* const links = links_.get();
    const Link l = links[slot];
    if (l.prev & kHead) {
      const std::uint32_t r = l.prev & ~kHead;
      ring_[r] = l.next;
      if (l.next == kNil) occupied_[r >> 6] &= ~(std::uint64_t{1} << (r & 63u));
    } else {
      links[l.prev].next = l.next;
    }
    if (l.next != kNil) links[l.next].prev = l.prev;
    links[slot].next = free_head_;
    free_head_ = slot;
    --open_size_;
  }
  bool bucket_pop(Entry& out, double& g) {
    if (open_size_ == 0) return false;
    std::uint32_t* ring = ring_.get();
    std::uint32_t r = static_cast<std::uint32_t>(current_bucket_) & (kRing - 1);
    if (!(occupied_[r >> 6] >> (r & 63u) & 1u)) {
      // Skip empty buckets 64 at a time through the occupancy bitmap.
      std::uint32_t w = r >> 6;
      std::uint64_t bits = occupied_[w] & (~std::uint64_t{0} << (r & 63u));
      while (bits == 0) {
        w = (w + 1) & (kRing / 64 - 1);
        bits = occupied_[w];
      }
      const std::uint32_t next = w * 64u + static_cast<std::uint32_t>(__builtin_ctzll(bits));
      current_bucket_ += (next - r) & (kRing - 1);
      r = next;
    }
    Link* const links = links_.get();
    std::uint32_t best = ring[r];
    std::uint32_t best_key = links[best].key;
    for (std::uint32_t i = links[best].next; i != kNil; i = links[i].next) {
      if (links[i].key < best_key) {
        best_key = links[i].key;
        best = i;
      }
    }
    out = Entry{best_key, links[best].node};
    g = links[best].g;
    bucket_unlink(best);
    return true;
  }

  /// Flood fill from the goal through cells the search has not seen, at most `limit` cells, under
  /// the same move rules (which are symmetric, so this is the goal's connected region). Returns true
  /// when the region closes without touching a cell the search has seen: the goal is unreachable
  /// and its region is marked with `flood == gen`.
  template <bool kCornerCutting>
  bool goal_sealed_off(std::uint32_t goal_index, std::uint32_t gen, std::size_t limit) {
    const std::int32_t pitch = static_cast<std::int32_t>(pitch_);
    const std::int32_t offset[8] = {1, -1, pitch, -pitch, pitch + 1, pitch - 1, -pitch + 1, -pitch - 1};
    const std::int32_t ox[8] = {1, -1, 0, 0, 1, -1, 1, -1};
    const std::int32_t oy[8] = {0, 0, pitch, -pitch, pitch, pitch, -pitch, -pitch};
    const Tag* const tags = tag_.get();
    std::uint32_t* const mark = flood_mark_.get();
    std::uint32_t* const queue = flood_.get();
    std::size_t head = 0;
    std::size_t tail = 0;
    const std::size_t cap = std::min(limit, static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_));
    if (tag_generation(tags[goal_index]) == gen) return false;
    queue[tail++] = goal_index;
    mark[goal_index] = gen;
    while (head < tail) {
      const std::int32_t u = static_cast<std::int32_t>(queue[head++]);
      for (int k = 0; k < 8; ++k) {
        const std::uint32_t v = static_cast<std::uint32_t>(u + offset[k]);
        if (!free_at(v)) continue;
        if constexpr (!kCornerCutting) {
          if (k >= 4 &&
              (!free_at(static_cast<std::uint32_t>(u + ox[k])) || !free_at(static_cast<std::uint32_t>(u + oy[k])))) {
            continue;
          }
        }
        if (tag_generation(tags[v]) == gen) return false;  // the search reached the goal's region
        if (mark[v] == gen) continue;
        if (tail == cap) return false;  // too large to settle cheaply
        mark[v] = gen;
        queue[tail++] = v;
      }
    }
    return true;
  }

  template <AStarHeuristic H, bool kCornerCutting, Queue kQueue>
  SearchOutcome run(const Eigen::Vector2i& start, const Eigen::Vector2i& goal, double hscale, bool goal_lethal,
                    std::int64_t stop_d2) {
    if (generation_ >= kMaxGeneration) {
      const std::size_t n = static_cast<std::size_t>(pitch_) * (static_cast<std::size_t>(height_) + 2);
      std::fill(tag_.get(), tag_.get() + n, Tag{0});
      std::fill(flood_mark_.get(), flood_mark_.get() + n, 0u);
      generation_ = 0;
    }
    ++generation_;
    const std::uint32_t gen = generation_;
    const Tag gen_tag = static_cast<Tag>(gen << 3);
    const std::int32_t pitch = static_cast<std::int32_t>(pitch_);
    // Moves 0-3 straight, 4-7 diagonal (offsets in relax() below, and in extract_path()).
    double* const gs = g_.get();
    Tag* const tags = tag_.get();
    float* const factor = factor_.get();
    const double inv_pitch = 1.0 / static_cast<double>(pitch_);
    const int gx = goal.x();
    const int gy = goal.y();
    const std::uint32_t start_index = index_of(start.x(), start.y());
    const std::uint32_t goal_index = index_of(gx, gy);

    SearchOutcome outcome{AStarStatus::kReachedClosest, start_index, 0};
    if (start_index == goal_index) {
      outcome.status = AStarStatus::kReached;
      return outcome;
    }
    const std::size_t budget = params_.max_expansions;
    if constexpr (kQueue == Queue::kRadix) {
      queue_clear();
    } else if constexpr (kQueue == Queue::kBinary) {
      binary_clear();
    } else {
      bucket_clear();
    }
    auto push = [this](double f, std::uint32_t node, double g) {
      if constexpr (kQueue == Queue::kRadix) {
        (void)g;
        queue_push(key_of(static_cast<float>(f)), node);
      } else if constexpr (kQueue == Queue::kBinary) {
        (void)g;
        binary_push(key_of(static_cast<float>(f)), node);
      } else {
        bucket_push(f, node, g);
      }
    };
    bool stop_enabled = goal_lethal;
    const std::size_t probe_at = goal_lethal ? 0 : params_.unreachable_probe_cells;
    std::int64_t best_d2 = std::numeric_limits<std::int64_t>::max();
    double best_g = 0.0;
    std::uint32_t best = start_index;
    std::size_t expansions = 0;

    gs[start_index] = 0.0;
    tags[start_index] = gen_tag;
    push(heuristic<H>(start.x(), start.y(), gx, gy, hscale), start_index, 0.0);

    for (;;) {
      Entry e;
      double gu;
      if constexpr (kQueue == Queue::kRadix) {
        if (!queue_pop(e)) break;
      } else if constexpr (kQueue == Queue::kBinary) {
        if (!binary_pop(e)) break;
      } else {
        if (!bucket_pop(e, gu)) break;
      }
      const std::uint32_t u = e.node;
      if (!open_bits(factor[u])) continue;  // a stale duplicate: the cell was closed with a smaller f
      if constexpr (kQueue != Queue::kBucket) gu = gs[u];
      if (budget != 0 && expansions == budget) {
        outcome.status = AStarStatus::kBudgetExhausted;
        break;
      }
      ++expansions;
      if (u == goal_index) {
        outcome.status = AStarStatus::kReached;
        best = u;
        best_g = gu;
        break;
      }
      // u / pitch without the integer division's latency on the pop-to-push dependency chain:
      // the double quotient is within one of the exact one, corrected below.
      std::int32_t uy = static_cast<std::int32_t>(static_cast<double>(u) * inv_pitch);
      uy -= static_cast<std::int32_t>(uy * pitch > static_cast<std::int32_t>(u));
      uy += static_cast<std::int32_t>((uy + 1) * pitch <= static_cast<std::int32_t>(u));
      const std::int32_t ux = static_cast<std::int32_t>(u) - uy * pitch;
      const std::int32_t x = ux - 1;
      const std::int32_t y = uy - 1;
      {
        const std::int64_t d2 =
            static_cast<std::int64_t>(x - gx) * (x - gx) + static_cast<std::int64_t>(y - gy) * (y - gy);
        if (d2 < best_d2 || (d2 == best_d2 && gu < best_g)) {
          best_d2 = d2;
          best_g = gu;
          best = u;
          if (stop_enabled && d2 <= stop_d2) break;
        }
      }
      if (expansions == probe_at && goal_sealed_off<kCornerCutting>(goal_index, gen, probe_at)) {
        // The goal is unreachable: the best any search can do is the nearest free cell outside its
        // region. Stop once a settled cell is that close (perhaps right now).
        Eigen::Vector2i unused;
        stop_d2 = nearest_free_if(gx, gy, 1e300, unused,
                                  [&](std::uint32_t i) { return free_at(i) && flood_mark_[i] != gen; });
        if (stop_d2 >= 0) {
          stop_enabled = true;
          if (best_d2 <= stop_d2) break;
        }
      }
      const float fu_f = factor[u];
      const double fu = static_cast<double>(fu_f);
      // Closing a cell flips the sign of its factor: one load and one unsigned compare per
      // neighbour then reject closed, lethal (inf) and NaN cells alike, before the tag or g.
      factor[u] = -fu_f;
      // Passability of the four straight neighbours, loaded once: a diagonal move without corner
      // cutting needs both straight neighbours it passes free, closed or not (bits: +x, -x, +y, -y).
      std::uint32_t straight_free = 0;
      if constexpr (!kCornerCutting) {
        straight_free = static_cast<std::uint32_t>(passable_bits(factor[u + 1])) |
                        static_cast<std::uint32_t>(passable_bits(factor[u - 1])) << 1 |
                        static_cast<std::uint32_t>(passable_bits(factor[u + pitch_])) << 2 |
                        static_cast<std::uint32_t>(passable_bits(factor[u - pitch_])) << 3;
      }
      // The eight moves unrolled with compile-time steps; for diagonal k (4-7), the straight-
      // neighbour bits it passes: (+x|-x) and (+y|-y).
      auto relax = [&](auto move) {
        constexpr int k = decltype(move)::value;
        constexpr std::int32_t kDx[8] = {1, -1, 0, 0, 1, -1, 1, -1};
        constexpr std::int32_t kDy[8] = {0, 0, 1, -1, 1, 1, -1, -1};
        constexpr std::uint32_t kDiagNeed[8] = {0, 0, 0, 0, 0x1 | 0x4, 0x2 | 0x4, 0x1 | 0x8, 0x2 | 0x8};
        if constexpr (!kCornerCutting && k >= 4) {
          if ((straight_free & kDiagNeed[k]) != kDiagNeed[k]) return;
        }
        const std::uint32_t v = static_cast<std::uint32_t>(static_cast<std::int32_t>(u) + kDy[k] * pitch + kDx[k]);
        const float fv = factor[v];
        if (!open_bits(fv)) return;  // closed, lethal or NaN
        const double g_new = gu + (k >= 4 ? kSqrt2 : 1.0) * (fu + static_cast<double>(fv));
        if (tag_generation(tags[v]) == gen) {  // open: closed cells were rejected above
          if constexpr (kQueue == Queue::kBucket) {
            const std::uint32_t slot = live_[v];
            if (!(g_new < links_[slot].g)) return;
            bucket_unlink(slot);
          } else {
            if (!(g_new < gs[v])) return;
          }
        }
        if constexpr (kQueue != Queue::kBucket) gs[v] = g_new;
        tags[v] = static_cast<Tag>(static_cast<std::uint32_t>(gen_tag) | k);
        // f is summed in double and rounded once, so cells whose exact f ties (common with the
        // octile heuristic) get the same float key and take the LIFO fast path below.
        push(g_new + heuristic<H>(x + kDx[k], y + kDy[k], gx, gy, hscale), v, g_new);
      };
      relax(std::integral_constant<int, 0>{});
      relax(std::integral_constant<int, 1>{});
      relax(std::integral_constant<int, 2>{});
      relax(std::integral_constant<int, 3>{});
      relax(std::integral_constant<int, 4>{});
      relax(std::integral_constant<int, 5>{});
      relax(std::integral_constant<int, 6>{});
      relax(std::integral_constant<int, 7>{});
    }
    outcome.end = best;
    outcome.end_g = best_g;
    outcome.expansions = expansions;
    return outcome;
  }

  Eigen::Vector2i cell_of_index(std::uint32_t index) const {
    const std::uint32_t row = index / pitch_;
    return {static_cast<int>(index - row * pitch_) - 1, static_cast<int>(row) - 1};
  }

  void extract_path(std::uint32_t end, double end_g, const GridGeometry& geometry, AStarResult& out) {
    const std::int32_t pitch = static_cast<std::int32_t>(pitch_);
    const std::int32_t offset[8] = {1, -1, pitch, -pitch, pitch + 1, pitch - 1, -pitch + 1, -pitch - 1};
    const std::uint32_t start_index = index_of(out.start_cell.x(), out.start_cell.y());
    out.end_cell = cell_of_index(end);
    out.cost = end == start_index ? 0.0 : end_g;
    for (std::uint32_t p = end;;) {
      out.cells.push_back(cell_of_index(p));
      if (p == start_index) break;
      p = static_cast<std::uint32_t>(static_cast<std::int32_t>(p) - offset[tag_move(tag_[p])]);
    }
    std::reverse(out.cells.begin(), out.cells.end());
    for (const Eigen::Vector2i& c : out.cells) out.points.push_back(geometry.cell_center(c.x(), c.y()));
    if (params_.shortcut) make_shortcut(geometry, out);
  }

  /// True when the segment between the centres of cells a and b crosses only free cells whose
  /// factor is at most `max_factor`. Cells are visited as a supercover: a segment through a cell
  /// corner checks both cells beside the corner, so it never squeezes between diagonal obstacles.
  bool line_clear(const Eigen::Vector2i& a, const Eigen::Vector2i& b, float max_factor) const {
    const int nx = std::abs(b.x() - a.x());
    const int ny = std::abs(b.y() - a.y());
    const int sx = b.x() > a.x() ? 1 : -1;
    const int sy = b.y() > a.y() ? 1 : -1;
    int x = a.x();
    int y = a.y();
    auto ok = [&](int cx, int cy) {
      const float f = factor_abs(index_of(cx, cy));
      return f < kLethalCost && f <= max_factor;
    };
    for (int ix = 0, iy = 0; ix < nx || iy < ny;) {
      const std::int64_t decision =
          static_cast<std::int64_t>(1 + 2 * ix) * ny - static_cast<std::int64_t>(1 + 2 * iy) * nx;
      if (decision == 0) {
        if (!ok(x + sx, y) || !ok(x, y + sy)) return false;
        x += sx;
        y += sy;
        ++ix;
        ++iy;
      } else if (decision < 0) {
        x += sx;
        ++ix;
      } else {
        y += sy;
        ++iy;
      }
      if (!ok(x, y)) return false;
    }
    return true;
  }

  /// Greedy line-of-sight shortcut: from each kept cell jump to the farthest later path cell in
  /// sight, never through a cell costlier than the costliest one of the stretch it replaces.
  void make_shortcut(const GridGeometry& geometry, AStarResult& out) const {
    const std::vector<Eigen::Vector2i>& cells = out.cells;
    const std::size_t n = cells.size();
    std::size_t anchor = 0;
    out.shortcut.push_back(out.points[0]);
    while (anchor + 1 < n) {
      std::size_t reach = anchor + 1;
      float max_factor = std::max(factor_abs(index_of(cells[anchor].x(), cells[anchor].y())),
                                  factor_abs(index_of(cells[reach].x(), cells[reach].y())));
      for (std::size_t j = anchor + 2; j < n; ++j) {
        const float candidate = std::max(max_factor, factor_abs(index_of(cells[j].x(), cells[j].y())));
        if (!line_clear(cells[anchor], cells[j], candidate)) break;
        max_factor = candidate;
        reach = j;
      }
      out.shortcut.push_back(geometry.cell_center(cells[reach].x(), cells[reach].y()));
      anchor = reach;
    }
  }

  AStarGridParams params_;
  int width_ = -1;
  int height_ = -1;
  std::uint32_t pitch_ = 0;
  std::uint32_t generation_ = 0;
  /// Per-cell search state as separate arrays (structure of arrays): the neighbour test reads the
  /// factor (closed, lethal) first, then the one-byte tag (seen in this generation), then g only
  /// for a seen cell, so it touches a few bytes per cell instead of a 16-byte node. g_ serves the
  /// radix and binary queues; the bucket queue keeps g in its entries and never touches g_.
  std::unique_ptr<double[]> g_;
  std::unique_ptr<Tag[]> tag_;
  /// Generation of the last unreachable-goal flood fill that marked the cell.
  std::unique_ptr<std::uint32_t[]> flood_mark_;
  std::unique_ptr<float[]> factor_;
  std::vector<Entry> buckets_[kBuckets];
  std::uint64_t nonempty_ = 0;
  std::unique_ptr<Entry[]> heap_;
  std::unique_ptr<std::uint32_t[]> flood_;
  std::unique_ptr<Entry[]> stack_;
  std::size_t heap_size_ = 0;
  std::size_t stack_size_ = 0;
  std::uint32_t current_key_ = 0;
  bool uniform_costs_ = false;
  std::uint32_t last_key_ = 0;
  float max_factor_ = 0.0f;
  double bucket_inv_width_ = 1.0;
  std::unique_ptr<Link[]> links_;
  /// Pool slot of each open cell's entry (bucket queue only; valid while the cell is open).
  std::unique_ptr<std::uint32_t[]> live_;
  std::unique_ptr<std::uint32_t[]> ring_;
  std::uint64_t occupied_[kRing / 64] = {};
  std::uint32_t free_head_ = kNil;
  std::uint32_t pool_used_ = 0;
  std::size_t open_size_ = 0;
  std::uint64_t current_bucket_ = kNoBucket;
};

}  // namespace offroad
