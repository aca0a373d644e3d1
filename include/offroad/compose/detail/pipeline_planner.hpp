#pragma once
/// \file
/// `detail::PipelinePlanner`: the planning half of a pipeline (not API; see PipelineCore).

#include <Eigen/Core>

#include <algorithm>
#include <cstddef>
#include <limits>
#include <utility>
#include <vector>

#include "offroad/compose/pipeline_params.hpp"
#include "offroad/core/grid_geometry.hpp"
#include "offroad/core/grid_view.hpp"
#include "offroad/core/pose2.hpp"
#include "offroad/planning/astar_grid.hpp"

namespace offroad {
namespace detail {

/// The planning half of a pipeline: A* towards the goal on a cost map, the hysteresis that keeps
/// a still-valid path, and the check that a new map invalidates the path. Owned by PipelineCore
/// and used by the thread that maps (ThreadedPipeline: its mapping thread); the pipeline decides
/// when to plan (PipelineReplanRule).
class PipelinePlanner {
 public:
  /// `costs`: the mapper's cost view, whose size bounds the paths (see longest_path()).
  PipelinePlanner(const PipelineParams& params, const CostView& costs) : params_(params), astar_(params_.astar) {
    const std::size_t longest = longest_path(params_, costs);
    reserve(path_.result, params_, longest);
    reserve(candidate_, params_, longest);
    first_path_.reserve(longest);
  }

  /// An A* path is a chain of expanded cells plus its two ends, so max_expansions + 2 bounds its
  /// length (the map's cell count does without a budget). Reserving that much at construction
  /// means no later, longer path allocates, and swapping the candidate with the followed plan
  /// swaps two buffers of the same capacity.
  static std::size_t longest_path(const PipelineParams& params, const CostView& costs) {
    const GridGeometry& g = costs.geometry();
    const std::size_t map_cells = static_cast<std::size_t>(g.width) * static_cast<std::size_t>(g.height);
    return params.astar.max_expansions > 0 ? std::min(params.astar.max_expansions + 2, map_cells) : map_cells;
  }
  /// Reserves every buffer of `result` for `longest` cells (the shortcut only when A* makes one).
  static void reserve(AStarResult& result, const PipelineParams& params, std::size_t longest) {
    result.cells.reserve(longest);
    result.points.reserve(longest);
    if (params.astar.shortcut) result.shortcut.reserve(longest);
  }

  const AStarGrid& astar() const { return astar_; }
  /// The plan followed (valid: it has points).
  const PipelinePath& path() const { return path_; }
  bool has_path() const { return path_.valid; }
  const std::vector<Eigen::Vector2d>& first_path() const { return first_path_; }
  const PipelineSearchStats& last_search() const { return last_search_; }

  /// A new goal: the next path becomes the "first path".
  void reset_first_path() {
    first_path_.clear();
    have_first_path_ = false;
  }
  void forget_path() { path_.valid = false; }

  /// True when the next invalidation_check_m of the path (from its point nearest `pose`) cross a
  /// lethal cell of `costs`.
  bool invalidated(const CostView& costs, const Pose2d& pose) const {
    const GridGeometry& g = costs.geometry();
    const auto& pts = path_.result.points;
    if (pts.empty()) return true;
    // From the path point nearest the vehicle, forward over invalidation_check_m.
    std::size_t nearest = 0;
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < pts.size(); ++i) {
      const double d = (pts[i] - Eigen::Vector2d(pose.x, pose.y)).squaredNorm();
      if (d < best) {
        best = d;
        nearest = i;
      }
    }
    const double limit =
        params_.invalidation_check_m > 0.0 ? params_.invalidation_check_m : std::numeric_limits<double>::infinity();
    double along = 0.0;
    for (std::size_t i = nearest; i < pts.size(); ++i) {
      if (i > nearest) along += (pts[i] - pts[i - 1]).norm();
      if (along > limit) break;
      const Eigen::Vector2i c = g.cell_of(pts[i].x(), pts[i].y());
      if (g.contains(c.x(), c.y()) && is_lethal(costs(c.x(), c.y()))) return true;
    }
    return false;
  }

  /// A* from `start` to `goal` (map frame) on `costs` at time t_s; a periodic (not `on_demand`)
  /// re-plan keeps the followed plan unless the new one is cheaper by replan_hysteresis.
  void plan(const CostView& costs, const Pose2d& start, const Eigen::Vector2d& goal, const Pose2d& world_from_local,
            double t_s, bool on_demand, PipelineCounters& counters) {
    astar_.plan_world(costs, Eigen::Vector2d(start.x, start.y), goal, candidate_);
    last_search_.status = candidate_.status;
    last_search_.expansions = candidate_.expansions;
    if (candidate_.status == AStarStatus::kBudgetExhausted) ++counters.plans_budget_exhausted;
    const bool found = candidate_.has_path() && !candidate_.points.empty();
    if (found && keeps_followed_path(costs, start, on_demand)) {
      ++counters.plans_kept;  // keep following the old way
    } else {
      std::swap(path_.result, candidate_);
      path_.valid = found;
      path_.planned_at_s = t_s;
      path_.start = start;
      path_.goal = goal;
      path_.world_from_local = world_from_local;
    }
    if (path_.valid && !have_first_path_) {
      first_path_.assign(path_.result.points.begin(), path_.result.points.end());
      have_first_path_ = true;
    }
    ++counters.plans;
  }

 private:
  /// Hysteresis applies only between paths whose ends lie within this distance, and only while
  /// the vehicle is within it of the old path.
  static constexpr double kKeepEndToleranceM = 2.0;

  /// The hysteresis on a found candidate: true when the followed plan stays. Only two ways to
  /// (nearly) the same end are comparable: when the ends differ (the search reached farther, or
  /// the old end was a fallback), the new path is always taken.
  bool keeps_followed_path(const CostView& costs, const Pose2d& start, bool on_demand) const {
    const std::vector<Eigen::Vector2d>& old_points = path_.result.points;
    if (!path_.valid || on_demand || !(params_.replan_hysteresis > 0.0) || old_points.empty()) return false;
    if (!((old_points.back() - candidate_.points.back()).norm() <= kKeepEndToleranceM)) return false;
    const double old_cost = remaining_cost(costs, start, old_points, candidate_.points.back());
    return old_cost < std::numeric_limits<double>::infinity() &&
           candidate_.cost > (1.0 - params_.replan_hysteresis) * old_cost;
  }

  /// Cost (A*'s edge cost) of `path` from its point nearest the vehicle to its end on the current
  /// map, plus the cheapest possible cost from its end to `new_end`; +inf when it crosses a lethal
  /// cell inside the map.
  double remaining_cost(const CostView& costs, const Pose2d& pose, const std::vector<Eigen::Vector2d>& path,
                        const Eigen::Vector2d& new_end) const {
    const GridGeometry& g = costs.geometry();
    const AStarGridParams& a = params_.astar;
    std::size_t nearest = 0;
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < path.size(); ++i) {
      const double d = (path[i] - Eigen::Vector2d(pose.x, pose.y)).squaredNorm();
      if (d < best) {
        best = d;
        nearest = i;
      }
    }
    if (best > kKeepEndToleranceM * kKeepEndToleranceM) return std::numeric_limits<double>::infinity();
    const auto cell_cost = [&](const Eigen::Vector2d& p) {
      const Eigen::Vector2i c = g.cell_of(p.x(), p.y());
      const double v = g.contains(c.x(), c.y()) ? static_cast<double>(costs(c.x(), c.y())) : a.min_cell_cost;
      return std::max(v, a.min_cell_cost);
    };
    double total = 0.0;
    double previous = cell_cost(path[nearest]);
    if (!(previous < std::numeric_limits<double>::infinity())) return previous;
    for (std::size_t i = nearest + 1; i < path.size(); ++i) {
      const double c = cell_cost(path[i]);
      if (!(c < std::numeric_limits<double>::infinity())) return std::numeric_limits<double>::infinity();
      total += (path[i] - path[i - 1]).norm() * (a.distance_weight + a.cost_weight * 0.5 * (c + previous));
      previous = c;
    }
    total += (new_end - path.back()).norm() * (a.distance_weight + a.cost_weight * a.min_cell_cost);
    return total;
  }

  PipelineParams params_;
  AStarGrid astar_;
  PipelinePath path_;      // the plan followed
  AStarResult candidate_;  // the newest search until taken; then the previous plan's buffers
  PipelineSearchStats last_search_;
  std::vector<Eigen::Vector2d> first_path_;
  bool have_first_path_ = false;
};

}  // namespace detail
}  // namespace offroad
