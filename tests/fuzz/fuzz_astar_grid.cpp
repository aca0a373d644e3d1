/// \file
/// libFuzzer target: offroad::AStarGrid on random grids of at most 12 x 12 cells (costs 0 to 1e7,
/// negative ones, +inf and NaN), every heuristic, both corner-cutting rules, random weights, cost
/// floors, escape radii, expansion budgets and probe sizes, with starts and goals inside, outside
/// and on lethal cells (cell and world forms, NaN and 1e300 included). Checked against a Dijkstra
/// written here over the same edge-cost definition:
///  - the status follows from the grid (InvalidStart / InvalidGoal / Reached / ReachedClosest /
///    NoPath / BudgetExhausted) and the escaped start is the nearest free cell within the radius;
///  - a path runs from start_cell to end_cell in 8-connected steps over free cells, never cutting
///    a lethal corner when that is forbidden, its points are the cell centres, and its cost is the
///    sum of its edge costs;
///  - the cost is optimal for its end cell; Reached ends at the goal, ReachedClosest at the
///    reachable cell nearest to the goal;
///  - planners with different histories (and a fresh one) return exactly the same result.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include "fuzz_check.hpp"
#include "fuzz_input.hpp"
#include "offroad/core/grid_geometry.hpp"
#include "offroad/core/grid_view.hpp"
#include "offroad/planning/astar_grid.hpp"

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kSqrt2 = 1.4142135623730950488;
const int kDx[8] = {1, -1, 0, 0, 1, -1, 1, -1};
const int kDy[8] = {0, 0, 1, -1, 1, 1, -1, -1};

struct Problem {
  offroad::GridArray<float> costs;
  offroad::GridGeometry geometry;
  offroad::AStarGridParams params;
  int w = 0;
  int h = 0;

  bool inside(int x, int y) const { return x >= 0 && y >= 0 && x < w && y < h; }
  bool free(int x, int y) const { return inside(x, y) && costs(y, x) < offroad::kLethalCost; }
  /// Half the cost of one unit step through the cell, in double.
  double factor(int x, int y) const {
    const double c = std::max(static_cast<double>(costs(y, x)), params.min_cell_cost);
    return 0.5 * geometry.resolution_m * (params.distance_weight + params.cost_weight * c);
  }
  bool move_allowed(int x, int y, int k) const {
    const int nx = x + kDx[k];
    const int ny = y + kDy[k];
    if (!free(nx, ny)) return false;
    if (k >= 4 && params.corner_cutting == offroad::CornerCutting::kForbidden) {
      if (!free(x + kDx[k], y) || !free(x, y + kDy[k])) return false;
    }
    return true;
  }
  double edge(int x, int y, int k) const {
    return (k >= 4 ? kSqrt2 : 1.0) * (factor(x, y) + factor(x + kDx[k], y + kDy[k]));
  }
};

/// Plain O(V²) Dijkstra from (sx, sy): dist per cell (+inf unreachable).
OFFROAD_FUZZ_REFERENCE std::vector<double> dijkstra(const Problem& p, int sx, int sy) {
  const std::size_t n = static_cast<std::size_t>(p.w) * static_cast<std::size_t>(p.h);
  std::vector<double> dist(n, kInf);
  std::vector<char> done(n, 0);
  dist[static_cast<std::size_t>(sy * p.w + sx)] = 0.0;
  for (;;) {
    std::size_t u = n;
    for (std::size_t i = 0; i < n; ++i) {
      if (!done[i] && dist[i] < kInf && (u == n || dist[i] < dist[u])) u = i;
    }
    if (u == n) break;
    done[u] = 1;
    const int x = static_cast<int>(u) % p.w;
    const int y = static_cast<int>(u) / p.w;
    for (int k = 0; k < 8; ++k) {
      if (!p.move_allowed(x, y, k)) continue;
      const std::size_t v = static_cast<std::size_t>((y + kDy[k]) * p.w + x + kDx[k]);
      dist[v] = std::min(dist[v], dist[u] + p.edge(x, y, k));
    }
  }
  return dist;
}

OFFROAD_FUZZ_REFERENCE bool close(double a, double b) {
  return std::abs(a - b) <= 1e-5 * std::max(std::abs(a), std::abs(b)) + 1e-9;
}

float cell_cost(std::uint8_t b) {
  const float table[16] = {0.0f,
                           0.0f,
                           0.0f,
                           0.0f,
                           1.0f,
                           2.0f,
                           0.5f,
                           3.25f,
                           10.0f,
                           100.0f,
                           -1.0f,
                           1e7f,
                           offroad::kLethalCost,
                           offroad::kLethalCost,
                           std::numeric_limits<float>::quiet_NaN(),
                           -offroad::kLethalCost};
  return table[b & 15u];
}

OFFROAD_FUZZ_REFERENCE std::int64_t d2(const Eigen::Vector2i& a, const Eigen::Vector2i& b) {
  const std::int64_t dx = a.x() - b.x();
  const std::int64_t dy = a.y() - b.y();
  return dx * dx + dy * dy;
}

OFFROAD_FUZZ_REFERENCE bool same_result(const offroad::AStarResult& a, const offroad::AStarResult& b) {
  if (a.status != b.status || a.cells.size() != b.cells.size() || a.start_escaped != b.start_escaped ||
      a.goal_projected != b.goal_projected || !(a.cost == b.cost) || a.expansions != b.expansions) {
    return false;
  }
  for (std::size_t i = 0; i < a.cells.size(); ++i) {
    if (a.cells[i] != b.cells[i]) return false;
  }
  return a.shortcut.size() == b.shortcut.size();
}

OFFROAD_FUZZ_REFERENCE void check(const Problem& p, const Eigen::Vector2i& start, const Eigen::Vector2i& goal,
                                  const offroad::AStarResult& r) {
  using offroad::AStarStatus;
  if (!p.inside(start.x(), start.y())) {
    OFFROAD_FUZZ_CHECK(r.status == AStarStatus::kInvalidStart, "a start outside the map is not InvalidStart");
    OFFROAD_FUZZ_CHECK(r.cells.empty() && !r.has_path(), "InvalidStart with a path");
    return;
  }
  // The escape: nearest free cell (squared cell distance) within max_start_escape_m.
  Eigen::Vector2i s = start;
  if (!p.free(start.x(), start.y())) {
    const double rc = p.params.max_start_escape_m / p.geometry.resolution_m;
    const double max_d2 = std::isfinite(rc) ? rc * rc * (1.0 + 1e-12) : 1e300;
    std::int64_t best = -1;
    for (int y = 0; y < p.h; ++y) {
      for (int x = 0; x < p.w; ++x) {
        const std::int64_t d = d2({x, y}, start);
        if (p.free(x, y) && static_cast<double>(d) <= max_d2 && (best < 0 || d < best)) best = d;
      }
    }
    if (best < 0) {
      OFFROAD_FUZZ_CHECK(r.status == AStarStatus::kInvalidStart,
                         "lethal start, no free cell in range, not InvalidStart");
      OFFROAD_FUZZ_CHECK(r.cells.empty(), "InvalidStart with a path");
      return;
    }
    OFFROAD_FUZZ_CHECK(r.status != AStarStatus::kInvalidStart, "InvalidStart although a free cell is in range");
    OFFROAD_FUZZ_CHECK(r.start_escaped, "lethal start without start_escaped");
    OFFROAD_FUZZ_CHECK(p.free(r.start_cell.x(), r.start_cell.y()), "escaped to a lethal cell");
    OFFROAD_FUZZ_CHECK(d2(r.start_cell, start) == best, "escaped start is not the nearest free cell");
    s = r.start_cell;
  } else {
    OFFROAD_FUZZ_CHECK(!r.start_escaped && r.start_cell == start, "free start moved");
  }
  const Eigen::Vector2i g{std::clamp(goal.x(), 0, p.w - 1), std::clamp(goal.y(), 0, p.h - 1)};
  OFFROAD_FUZZ_CHECK(r.goal_cell == g, "goal_cell is not the goal clamped into the map");
  OFFROAD_FUZZ_CHECK(r.goal_projected == (g != goal), "goal_projected wrong");

  const std::vector<double> dist = dijkstra(p, s.x(), s.y());
  auto dist_at = [&](const Eigen::Vector2i& c) { return dist[static_cast<std::size_t>(c.y() * p.w + c.x())]; };
  const bool goal_reachable = p.free(g.x(), g.y()) && dist_at(g) < kInf;
  std::int64_t closest = std::numeric_limits<std::int64_t>::max();
  for (int y = 0; y < p.h; ++y) {
    for (int x = 0; x < p.w; ++x) {
      if (dist[static_cast<std::size_t>(y * p.w + x)] < kInf) closest = std::min(closest, d2({x, y}, g));
    }
  }

  switch (r.status) {
    case AStarStatus::kReached:
      OFFROAD_FUZZ_CHECK(goal_reachable || s == g, "Reached an unreachable goal");
      OFFROAD_FUZZ_CHECK(r.end_cell == g, "Reached but the path does not end at the goal");
      break;
    case AStarStatus::kReachedClosest:
      OFFROAD_FUZZ_CHECK(!goal_reachable && s != g, "ReachedClosest on a reachable goal");
      OFFROAD_FUZZ_CHECK(p.params.fallback_to_closest, "ReachedClosest with the fallback off");
      OFFROAD_FUZZ_CHECK(d2(r.end_cell, g) == closest, "ReachedClosest does not end at the closest reachable cell");
      break;
    case AStarStatus::kNoPath:
      OFFROAD_FUZZ_CHECK(!goal_reachable && s != g, "NoPath on a reachable goal");
      OFFROAD_FUZZ_CHECK(!p.params.fallback_to_closest, "NoPath with the fallback on");
      OFFROAD_FUZZ_CHECK(r.cells.empty() && !r.has_path(), "NoPath with a path");
      return;
    case AStarStatus::kBudgetExhausted:
      OFFROAD_FUZZ_CHECK(p.params.max_expansions != 0, "BudgetExhausted without a budget");
      OFFROAD_FUZZ_CHECK(r.expansions == p.params.max_expansions, "BudgetExhausted before the budget was spent");
      break;
    case AStarStatus::kInvalidStart:
    case AStarStatus::kInvalidGoal:
      OFFROAD_FUZZ_CHECK(false, "invalid status for a valid cell start");
      return;
  }
  if (p.params.max_expansions == 0) {
    OFFROAD_FUZZ_CHECK(r.status != AStarStatus::kBudgetExhausted, "BudgetExhausted without a budget");
    if (goal_reachable) OFFROAD_FUZZ_CHECK(r.status == AStarStatus::kReached, "reachable goal not Reached");
  }
  OFFROAD_FUZZ_CHECK(p.params.max_expansions == 0 || r.expansions <= p.params.max_expansions,
                     "more expansions than the budget");

  // The path itself.
  OFFROAD_FUZZ_CHECK(r.has_path() && !r.cells.empty(), "a path status without a path");
  OFFROAD_FUZZ_CHECK(r.cells.front() == s && r.cells.back() == r.end_cell, "path does not join start_cell to end_cell");
  OFFROAD_FUZZ_CHECK(r.points.size() == r.cells.size(), "points and cells differ in size");
  double cost = 0.0;
  for (std::size_t i = 0; i < r.cells.size(); ++i) {
    const Eigen::Vector2i c = r.cells[i];
    OFFROAD_FUZZ_CHECK(p.free(c.x(), c.y()), "path through a lethal or outside cell");
    OFFROAD_FUZZ_CHECK(r.points[i] == p.geometry.cell_center(c.x(), c.y()), "point is not the cell centre");
    if (i == 0) continue;
    const Eigen::Vector2i prev = r.cells[i - 1];
    int k = -1;
    for (int m = 0; m < 8; ++m) {
      if (prev.x() + kDx[m] == c.x() && prev.y() + kDy[m] == c.y()) k = m;
    }
    OFFROAD_FUZZ_CHECK(k >= 0, "path step is not an 8-connected move");
    OFFROAD_FUZZ_CHECK(p.move_allowed(prev.x(), prev.y(), k), "path cuts a lethal corner");
    cost += p.edge(prev.x(), prev.y(), k);
  }
  OFFROAD_FUZZ_CHECK(close(r.cost, cost), "cost != sum of the path's edge costs");
  OFFROAD_FUZZ_CHECK(close(r.cost, dist_at(r.end_cell)), "path is not optimal for its end cell");
  if (p.params.shortcut) {
    OFFROAD_FUZZ_CHECK(!r.shortcut.empty() && r.shortcut.size() <= r.points.size(), "shortcut size");
    OFFROAD_FUZZ_CHECK(r.shortcut.front() == r.points.front() && r.shortcut.back() == r.points.back(),
                       "shortcut does not keep the ends");
    std::size_t j = 0;
    for (const Eigen::Vector2d& q : r.shortcut) {
      while (j < r.points.size() && r.points[j] != q) ++j;
      OFFROAD_FUZZ_CHECK(j < r.points.size(), "shortcut point not on the path, in order");
    }
  } else {
    OFFROAD_FUZZ_CHECK(r.shortcut.empty(), "shortcut without the option");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  offroad_fuzz::FuzzInput in(data, size);
  Problem p;
  p.w = in.range(1, 12);
  p.h = in.range(1, 12);
  const double resolutions[4] = {1.0, 0.5, 0.2, 2.0};
  p.geometry.width = p.w;
  p.geometry.height = p.h;
  p.geometry.resolution_m = resolutions[in.u8() & 3u];
  p.geometry.origin_gx = in.range(-3, 3);
  p.geometry.origin_gy = in.range(-3, 3);
  const std::uint8_t options = in.u8();
  p.params.heuristic = static_cast<offroad::AStarHeuristic>((options & 3u) % 3u);
  p.params.corner_cutting = (options & 4u) ? offroad::CornerCutting::kAllowed : offroad::CornerCutting::kForbidden;
  p.params.fallback_to_closest = (options & 8u) == 0;
  p.params.shortcut = (options & 16u) != 0;
  const std::uint8_t weights = in.u8();
  const double distance_weights[4] = {1.0, 0.5, 2.0, 1e-3};
  const double cost_weights[4] = {1.0, 0.0, 0.25, 10.0};
  const double floors[4] = {0.0, 0.0, 0.5, 2.0};
  const double escapes[4] = {kInf, 0.0, 1.0, 2.5};
  p.params.distance_weight = distance_weights[weights & 3u];
  p.params.cost_weight = cost_weights[(weights >> 2) & 3u];
  p.params.min_cell_cost = floors[(weights >> 4) & 3u];
  p.params.max_start_escape_m = escapes[(weights >> 6) & 3u];
  const std::uint8_t limits = in.u8();
  p.params.max_expansions = (limits & 3u) == 3u ? static_cast<std::size_t>(1 + (limits >> 2) % 40) : 0;
  const std::size_t probes[4] = {4096, 0, 1, 5};
  p.params.unreachable_probe_cells = probes[(limits >> 6) & 3u];

  p.costs.resize(p.h, p.w);
  for (int y = 0; y < p.h; ++y) {
    for (int x = 0; x < p.w; ++x) p.costs(y, x) = cell_cost(in.u8());
  }
  const offroad::CostView view(p.costs, p.geometry);

  // `main` plans every input; `other` (another history: generations, queues and buffers sized
  // for other grids) plans about half of them and a fresh planner one in eight (a fresh one
  // allocates about 0.6 MB, which would dominate every run). Their answers must be identical.
  static offroad::AStarGrid main_planner;
  static offroad::AStarGrid other_planner;
  static offroad::AStarResult other_result;
  const std::uint8_t compare = in.u8();
  main_planner.set_params(p.params);
  offroad::AStarGrid& planner = main_planner;
  auto compare_with = [&](const offroad::AStarResult& r, auto&& plan_with) {
    if (compare & 1u) {
      other_planner.set_params(p.params);
      plan_with(other_planner, other_result);
      OFFROAD_FUZZ_CHECK(same_result(r, other_result), "a planner with another history differs");
    }
    if ((compare & 14u) == 14u) {
      offroad::AStarGrid fresh(p.params);
      offroad::AStarResult fresh_result;
      plan_with(fresh, fresh_result);
      OFFROAD_FUZZ_CHECK(same_result(r, fresh_result), "a fresh planner differs");
    }
  };

  if (in.flag()) {
    // World form: any doubles.
    const Eigen::Vector2d start_xy{in.real(20.0), in.real(20.0)};
    const Eigen::Vector2d goal_xy{in.real(20.0), in.real(20.0)};
    const offroad::AStarResult r = planner.plan_world(view, start_xy, goal_xy);
    compare_with(r,
                 [&](offroad::AStarGrid& a, offroad::AStarResult& out) { a.plan_world(view, start_xy, goal_xy, out); });
    if (!std::isfinite(goal_xy.x()) || !std::isfinite(goal_xy.y())) {
      OFFROAD_FUZZ_CHECK(r.status == offroad::AStarStatus::kInvalidGoal && r.cells.empty(), "NaN goal not InvalidGoal");
      return 0;
    }
    if (!std::isfinite(start_xy.x()) || !std::isfinite(start_xy.y())) {
      OFFROAD_FUZZ_CHECK(r.status == offroad::AStarStatus::kInvalidStart && r.cells.empty(),
                         "NaN start not InvalidStart");
      return 0;
    }
    auto to_cell = [&](double v, std::int64_t origin) {
      const double c = std::floor(v / p.geometry.resolution_m) - static_cast<double>(origin);
      return static_cast<int>(std::clamp(c, -1e9, 1e9));
    };
    const Eigen::Vector2i start{to_cell(start_xy.x(), p.geometry.origin_gx),
                                to_cell(start_xy.y(), p.geometry.origin_gy)};
    const Eigen::Vector2i goal{to_cell(goal_xy.x(), p.geometry.origin_gx), to_cell(goal_xy.y(), p.geometry.origin_gy)};
    check(p, start, goal, r);
    return 0;
  }
  const Eigen::Vector2i start{in.range(-2, p.w + 1), in.range(-2, p.h + 1)};
  Eigen::Vector2i goal{in.range(-3, p.w + 2), in.range(-3, p.h + 2)};
  if (in.u8() == 255) goal = {std::numeric_limits<int>::max(), std::numeric_limits<int>::min()};
  const offroad::AStarResult r = planner.plan(view, start, goal);
  compare_with(r, [&](offroad::AStarGrid& a, offroad::AStarResult& out) { a.plan(view, start, goal, out); });
  check(p, start, goal, r);
  return 0;
}
