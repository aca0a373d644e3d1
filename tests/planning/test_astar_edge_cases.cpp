// AStarGrid edge cases: goal outside the map, lethal and unreachable goals, start in a lethal cell,
// start = goal, 1x1 maps, the expansion budget, world points, the shortcut, parameters, and the
// no-allocation guarantee.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <new>
#include <random>
#include <utility>
#include <vector>

#include "astar_reference.hpp"
#include "offroad/core/error.hpp"
#include "offroad/core/grid_view.hpp"
#include "offroad/planning/astar_grid.hpp"
#include "offroad_test_data.hpp"

#include "offroad_alloc_counter.hpp"

namespace {

using offroad::AStarStatus;
constexpr float kInf = std::numeric_limits<float>::infinity();

/// A w x h grid with zero cost, unit cells, plus the matching reference grid.
struct World {
  offroad::GridArray<float> costs;
  offroad::GridGeometry geometry;
  World(int w, int h, double resolution_m = 1.0) : costs(h, w) {
    costs.setZero();
    geometry.width = w;
    geometry.height = h;
    geometry.resolution_m = resolution_m;
  }
  offroad::CostView view() const { return offroad::CostView(costs, geometry); }
  void block(int x, int y) { costs(y, x) = kInf; }
  offroad::test::RefGrid reference() const {
    offroad::test::RefGrid ref;
    ref.width = geometry.width;
    ref.height = geometry.height;
    ref.resolution_m = geometry.resolution_m;
    for (int y = 0; y < geometry.height; ++y) {
      for (int x = 0; x < geometry.width; ++x) ref.cost.push_back(static_cast<double>(costs(y, x)));
    }
    return ref;
  }
};

/// Brute force: the reachable cell (from s) closest to `target` and the path cost to it.
std::pair<double, double> closest_reachable(const offroad::test::RefGrid& ref, const Eigen::Vector2i& s,
                                            const Eigen::Vector2i& target) {
  const auto dist = ref.dijkstra(s.x(), s.y());
  double best_d2 = 1e300;
  double best_cost = 0.0;
  for (int y = 0; y < ref.height; ++y) {
    for (int x = 0; x < ref.width; ++x) {
      const double c = dist[static_cast<std::size_t>(y * ref.width + x)];
      if (!(c < offroad::test::RefGrid::kInf)) continue;
      const double d2 = std::pow(x - target.x(), 2) + std::pow(y - target.y(), 2);
      if (d2 < best_d2 || (d2 == best_d2 && c < best_cost)) {
        best_d2 = d2;
        best_cost = c;
      }
    }
  }
  return {best_d2, best_cost};
}

double d2(const Eigen::Vector2i& a, const Eigen::Vector2i& b) { return (a - b).cast<double>().squaredNorm(); }

TEST(AStarGridEdgeCases, GoalOutsideTheMapIsProjectedToTheClosestCell) {
  World world(20, 10, 0.5);
  world.geometry.origin_gx = 4;
  world.geometry.origin_gy = -6;
  for (int y = 0; y < 8; ++y) world.block(10, y);
  const auto ref = world.reference();
  offroad::AStarGrid astar;
  // Far to the right and above: the closest map cell is the top-right corner (19, 9).
  const auto r = astar.plan(world.view(), {2, 2}, {500, 40});
  ASSERT_EQ(r.status, AStarStatus::kReached);
  EXPECT_TRUE(r.goal_projected);
  EXPECT_EQ(r.goal_cell, Eigen::Vector2i(19, 9));
  EXPECT_EQ(r.end_cell, Eigen::Vector2i(19, 9));
  const double expected = ref.dijkstra(2, 2)[9 * 20 + 19];
  EXPECT_NEAR(r.cost, expected, 1e-6 * expected);
  EXPECT_NEAR(ref.check_path(r.cells, {2, 2}, {19, 9}), r.cost, 1e-6 * expected);
  // The same through world points: the goal 100 m to the left projects onto column 0.
  const Eigen::Vector2d start_xy = world.geometry.cell_center(15, 3);
  const auto w = astar.plan_world(world.view(), start_xy, Eigen::Vector2d(-100.0, start_xy.y()));
  ASSERT_EQ(w.status, AStarStatus::kReached);
  EXPECT_TRUE(w.goal_projected);
  EXPECT_EQ(w.start_cell, Eigen::Vector2i(15, 3));
  EXPECT_EQ(w.goal_cell, Eigen::Vector2i(0, 3));
  EXPECT_EQ(w.points.front(), start_xy);
  EXPECT_EQ(w.points.back(), world.geometry.cell_center(0, 3));
  // Inside the map nothing is projected.
  const auto inside = astar.plan(world.view(), {2, 2}, {3, 3});
  EXPECT_FALSE(inside.goal_projected);
  EXPECT_EQ(astar.plan_world(world.view(), start_xy, Eigen::Vector2d(NAN, 0.0)).status, AStarStatus::kInvalidGoal);
  EXPECT_EQ(astar.plan_world(world.view(), Eigen::Vector2d(INFINITY, 0.0), start_xy).status,
            AStarStatus::kInvalidStart);
}

/// World goals at 1e9 m (and 1e300 m) are projected into the map like any outside goal; a start
/// that far is InvalidStart; a goal with one NaN coordinate is InvalidGoal.
TEST(AStarGridEdgeCases, GoalABillionMetresAwayIsProjected) {
  World world(20, 10, 0.5);
  world.geometry.origin_gx = -7;
  world.geometry.origin_gy = 3;
  for (int y = 2; y < 10; ++y) world.block(8, y);
  offroad::AStarGrid astar;
  const Eigen::Vector2d start_xy = world.geometry.cell_center(2, 4);
  struct FarGoal {
    Eigen::Vector2d goal;
    Eigen::Vector2i cell;
  };
  const FarGoal cases[] = {{{1e9, start_xy.y()}, {19, 4}},
                           {{-1e9, start_xy.y()}, {0, 4}},
                           {{1e9, 1e9}, {19, 9}},
                           {{1e300, -1e300}, {19, 0}},
                           {{-1e9, -1e9}, {0, 0}}};
  for (const FarGoal& c : cases) {
    const auto r = astar.plan_world(world.view(), start_xy, c.goal);
    ASSERT_EQ(r.status, AStarStatus::kReached) << c.goal.transpose();
    EXPECT_TRUE(r.goal_projected);
    EXPECT_EQ(r.goal_cell, c.cell);
    EXPECT_EQ(r.end_cell, c.cell);
    // The same search as planning to the projected cell directly.
    const auto direct = astar.plan(world.view(), {2, 4}, c.cell);
    EXPECT_EQ(r.cost, direct.cost);
    EXPECT_EQ(r.cells, direct.cells);
  }
  EXPECT_EQ(astar.plan_world(world.view(), Eigen::Vector2d(1e9, 0.0), start_xy).status, AStarStatus::kInvalidStart);
  EXPECT_EQ(astar.plan_world(world.view(), Eigen::Vector2d(-1e300, 1e300), start_xy).status,
            AStarStatus::kInvalidStart);
  EXPECT_EQ(astar.plan_world(world.view(), start_xy, Eigen::Vector2d(1e9, NAN)).status, AStarStatus::kInvalidGoal);
  EXPECT_EQ(astar.plan_world(world.view(), start_xy, Eigen::Vector2d(-INFINITY, 0.0)).status,
            AStarStatus::kInvalidGoal);
}

TEST(AStarGridEdgeCases, LethalGoalFallsBackToTheClosestReachableCell) {
  const std::uint64_t seed = 5;
  OFFROAD_PRINT_SEED(seed);
  std::mt19937_64 rng(seed);
  for (int trial = 0; trial < 30; ++trial) {
    World world(25, 25);
    for (int i = 0; i < 120; ++i) world.block(static_cast<int>(rng() % 25), static_cast<int>(rng() % 25));
    // A solid lethal blob around the goal.
    const Eigen::Vector2i goal(static_cast<int>(rng() % 25), static_cast<int>(rng() % 25));
    for (int y = goal.y() - 2; y <= goal.y() + 2; ++y) {
      for (int x = goal.x() - 2; x <= goal.x() + 2; ++x) {
        if (x >= 0 && y >= 0 && x < 25 && y < 25) world.block(x, y);
      }
    }
    Eigen::Vector2i start(0, 0);
    world.costs(0, 0) = 0.0f;
    if (goal.x() <= 2 && goal.y() <= 2) continue;
    const auto ref = world.reference();
    const auto [best_d2, best_cost] = closest_reachable(ref, start, goal);
    for (auto h :
         {offroad::AStarHeuristic::kEuclidean, offroad::AStarHeuristic::kOctile, offroad::AStarHeuristic::kZero}) {
      offroad::AStarGridParams params;
      params.heuristic = h;
      offroad::AStarGrid astar(params);
      const auto r = astar.plan(world.view(), start, goal);
      ASSERT_EQ(r.status, AStarStatus::kReachedClosest) << "trial " << trial;
      EXPECT_EQ(d2(r.end_cell, goal), best_d2) << "trial " << trial;
      // Among equally close cells any may be chosen; the path to it must be optimal.
      const double to_end = ref.dijkstra(0, 0)[static_cast<std::size_t>(r.end_cell.y() * 25 + r.end_cell.x())];
      EXPECT_NEAR(r.cost, to_end, 1e-9 * std::max(1.0, to_end)) << "trial " << trial;
      (void)best_cost;
      EXPECT_NEAR(ref.check_path(r.cells, start, r.end_cell), r.cost, 1e-9 * std::max(1.0, r.cost));
      params.fallback_to_closest = false;
      astar.set_params(params);
      EXPECT_EQ(astar.plan(world.view(), start, goal).status, AStarStatus::kNoPath);
    }
  }
}

TEST(AStarGridEdgeCases, UnreachableGoalFallsBackToTheClosestReachableCell) {
  // The goal sits in a free pocket walled off from the start; the closest reachable cell is outside the wall.
  World world(30, 20);
  for (int x = 18; x <= 26; ++x) {
    world.block(x, 5);
    world.block(x, 13);
  }
  for (int y = 5; y <= 13; ++y) {
    world.block(18, y);
    world.block(26, y);
  }
  const Eigen::Vector2i goal(22, 9);
  const auto ref = world.reference();
  const auto [best_d2, best_cost] = closest_reachable(ref, {1, 1}, goal);
  EXPECT_EQ(best_d2, 25.0);  // (17, 9) or (22, 4) etc.: five cells away
  offroad::AStarGrid astar;
  const auto r = astar.plan(world.view(), {1, 1}, goal);
  ASSERT_EQ(r.status, AStarStatus::kReachedClosest);
  EXPECT_EQ(d2(r.end_cell, goal), best_d2);
  EXPECT_NEAR(r.cost, best_cost, 1e-9 * best_cost);
  // Every free cell outside the box was expanded: that is what proves nothing closer exists.
  EXPECT_EQ(r.expansions, static_cast<std::size_t>(30 * 20 - 4 * 8 - 7 * 7));
  // From inside the pocket the goal is reachable.
  EXPECT_EQ(astar.plan(world.view(), {20, 7}, goal).status, AStarStatus::kReached);
}

TEST(AStarGridEdgeCases, UnreachableGoalProbeStopsEarlyWithTheSameAnswer) {
  // The same walled pocket on a larger map: with the probe, the search stops as soon as it settles
  // the nearest cell outside the pocket; without it, it expands everything reachable.
  World world(120, 80);
  for (int x = 78; x <= 86; ++x) {
    world.block(x, 35);
    world.block(x, 43);
  }
  for (int y = 35; y <= 43; ++y) {
    world.block(78, y);
    world.block(86, y);
  }
  const Eigen::Vector2i goal(82, 39);
  const auto ref = world.reference();
  const auto [best_d2, best_cost] = closest_reachable(ref, {1, 1}, goal);
  (void)best_cost;
  const auto dist = ref.dijkstra(1, 1);
  for (std::size_t probe : {std::size_t{0}, std::size_t{1}, std::size_t{64}, std::size_t{4096}}) {
    offroad::AStarGridParams params;
    params.unreachable_probe_cells = probe;
    offroad::AStarGrid astar(params);
    const auto r = astar.plan(world.view(), {1, 1}, goal);
    ASSERT_EQ(r.status, AStarStatus::kReachedClosest) << "probe " << probe;
    EXPECT_EQ(d2(r.end_cell, goal), best_d2) << "probe " << probe;
    const double expected = dist[static_cast<std::size_t>(r.end_cell.y() * 120 + r.end_cell.x())];
    EXPECT_NEAR(r.cost, expected, 1e-9 * expected) << "probe " << probe;
    const std::size_t reachable = 120 * 80 - 4 * 8 - 7 * 7;
    if (probe == 0 || probe == 1 || probe >= reachable) {
      // Disabled, or too small to hold the pocket's 49 cells, or never reached: full expansion.
      EXPECT_EQ(r.expansions, reachable) << "probe " << probe;
    } else {
      EXPECT_LT(r.expansions, reachable / 2) << "probe " << probe;
    }
  }
}

TEST(AStarGridEdgeCases, UnreachableProbeMatchesBruteForceOnRandomGrids) {
  const std::uint64_t seed = 31;
  OFFROAD_PRINT_SEED(seed);
  std::mt19937_64 rng(seed);
  for (int trial = 0; trial < 200; ++trial) {
    World world(20, 20);
    for (int i = 0; i < 130; ++i) world.block(static_cast<int>(rng() % 20), static_cast<int>(rng() % 20));
    world.costs(0, 0) = 0.0f;
    const Eigen::Vector2i goal(static_cast<int>(rng() % 20), static_cast<int>(rng() % 20));
    world.costs(goal.y(), goal.x()) = 0.0f;
    const auto ref = world.reference();
    const auto dist = ref.dijkstra(0, 0);
    const auto [best_d2, best_cost] = closest_reachable(ref, {0, 0}, goal);
    (void)best_cost;
    offroad::AStarGridParams params;
    params.unreachable_probe_cells = 1 + static_cast<std::size_t>(rng() % 40);
    params.corner_cutting = trial % 2 ? offroad::CornerCutting::kAllowed : offroad::CornerCutting::kForbidden;
    offroad::test::RefGrid cut_ref = ref;
    cut_ref.corner_cutting = trial % 2 == 1;
    const auto cut_dist = cut_ref.dijkstra(0, 0);
    const auto [cut_d2, cut_cost] = closest_reachable(cut_ref, {0, 0}, goal);
    (void)cut_cost;
    offroad::AStarGrid astar(params);
    const auto r = astar.plan(world.view(), {0, 0}, goal);
    const double goal_cost = cut_dist[static_cast<std::size_t>(goal.y() * 20 + goal.x())];
    if (goal_cost < offroad::test::RefGrid::kInf) {
      ASSERT_EQ(r.status, AStarStatus::kReached) << "trial " << trial;
      EXPECT_NEAR(r.cost, goal_cost, 1e-9 * std::max(1.0, goal_cost));
    } else {
      ASSERT_EQ(r.status, AStarStatus::kReachedClosest) << "trial " << trial;
      EXPECT_EQ(d2(r.end_cell, goal), cut_d2) << "trial " << trial;
      const double expected = cut_dist[static_cast<std::size_t>(r.end_cell.y() * 20 + r.end_cell.x())];
      EXPECT_NEAR(r.cost, expected, 1e-9 * std::max(1.0, expected)) << "trial " << trial;
    }
    (void)dist;
    (void)best_d2;
  }
}

TEST(AStarGridEdgeCases, StartInLethalEscapesToTheNearestFreeCell) {
  World world(15, 15, 0.2);
  // A lethal disc of radius 3 cells around (7, 7), e.g. freshly grown inflation.
  for (int y = 0; y < 15; ++y) {
    for (int x = 0; x < 15; ++x) {
      if ((x - 7) * (x - 7) + (y - 7) * (y - 7) <= 9) world.block(x, y);
    }
  }
  const auto ref = world.reference();
  offroad::AStarGrid astar;
  const Eigen::Vector2i start(7, 8);
  const auto r = astar.plan(world.view(), start, {14, 14});
  ASSERT_EQ(r.status, AStarStatus::kReached);
  EXPECT_TRUE(r.start_escaped);
  // Brute force: nearest free cell to (7, 8).
  double nearest = 1e300;
  for (int y = 0; y < 15; ++y) {
    for (int x = 0; x < 15; ++x) {
      if (ref.free(x, y)) nearest = std::min(nearest, d2({x, y}, start));
    }
  }
  EXPECT_EQ(d2(r.start_cell, start), nearest);
  EXPECT_EQ(r.cells.front(), r.start_cell);
  const double expected = ref.dijkstra(r.start_cell.x(), r.start_cell.y())[14 * 15 + 14];
  EXPECT_NEAR(r.cost, expected, 1e-6 * expected);

  // The escape radius is in metres: sqrt(nearest) cells * 0.2 m. Just below it the start is invalid.
  offroad::AStarGridParams params;
  params.max_start_escape_m = 0.2 * std::sqrt(nearest) - 1e-3;
  astar.set_params(params);
  EXPECT_EQ(astar.plan(world.view(), start, {14, 14}).status, AStarStatus::kInvalidStart);
  params.max_start_escape_m = 0.2 * std::sqrt(nearest) + 1e-3;
  astar.set_params(params);
  EXPECT_EQ(astar.plan(world.view(), start, {14, 14}).status, AStarStatus::kReached);
  params.max_start_escape_m = 0.0;
  astar.set_params(params);
  EXPECT_EQ(astar.plan(world.view(), start, {14, 14}).status, AStarStatus::kInvalidStart);
  // A start outside the map is invalid, never projected.
  EXPECT_EQ(astar.plan(world.view(), {-1, 3}, {14, 14}).status, AStarStatus::kInvalidStart);
  EXPECT_EQ(astar.plan(world.view(), {3, 15}, {14, 14}).status, AStarStatus::kInvalidStart);
}

TEST(AStarGridEdgeCases, StartEqualsGoalAndOneByOneMaps) {
  World world(6, 4);
  offroad::AStarGrid astar;
  const auto same = astar.plan(world.view(), {3, 2}, {3, 2});
  ASSERT_EQ(same.status, AStarStatus::kReached);
  EXPECT_EQ(same.cost, 0.0);
  ASSERT_EQ(same.cells.size(), 1u);
  EXPECT_EQ(same.cells[0], Eigen::Vector2i(3, 2));
  EXPECT_EQ(same.points.size(), 1u);

  World one(1, 1, 0.25);
  const auto a = astar.plan(one.view(), {0, 0}, {0, 0});
  ASSERT_EQ(a.status, AStarStatus::kReached);
  EXPECT_EQ(a.cost, 0.0);
  EXPECT_EQ(a.points.at(0), Eigen::Vector2d(0.125, 0.125));
  const auto b = astar.plan(one.view(), {0, 0}, {10, -3});  // projected onto the only cell
  EXPECT_EQ(b.status, AStarStatus::kReached);
  EXPECT_TRUE(b.goal_projected);
  one.block(0, 0);
  EXPECT_EQ(astar.plan(one.view(), {0, 0}, {0, 0}).status, AStarStatus::kInvalidStart);
  World empty(0, 0);
  EXPECT_EQ(astar.plan(empty.view(), {0, 0}, {0, 0}).status, AStarStatus::kInvalidStart);
}

TEST(AStarGridEdgeCases, ExpansionBudgetReturnsTheBestPartialPath) {
  World world(100, 100);
  for (int y = 0; y < 90; ++y) world.block(50, y);
  const auto ref = world.reference();
  offroad::AStarGridParams params;
  params.heuristic = offroad::AStarHeuristic::kOctile;
  offroad::AStarGrid astar(params);
  const auto full = astar.plan(world.view(), {10, 10}, {90, 10});
  ASSERT_EQ(full.status, AStarStatus::kReached);
  params.max_expansions = full.expansions / 4;
  astar.set_params(params);
  const auto partial = astar.plan(world.view(), {10, 10}, {90, 10});
  ASSERT_EQ(partial.status, AStarStatus::kBudgetExhausted);
  EXPECT_EQ(partial.expansions, params.max_expansions);
  EXPECT_TRUE(partial.has_path());
  EXPECT_LT(d2(partial.end_cell, {90, 10}), d2({10, 10}, {90, 10}));
  // The partial path is optimal to where it ends.
  const double expected =
      ref.dijkstra(10, 10)[static_cast<std::size_t>(partial.end_cell.y() * 100 + partial.end_cell.x())];
  EXPECT_NEAR(partial.cost, expected, 1e-9 * expected);
  EXPECT_NEAR(ref.check_path(partial.cells, {10, 10}, partial.end_cell), partial.cost, 1e-9 * expected);
  params.max_expansions = full.expansions;
  astar.set_params(params);
  EXPECT_EQ(astar.plan(world.view(), {10, 10}, {90, 10}).status, AStarStatus::kReached);
}

TEST(AStarGridEdgeCases, ShortcutKeepsEndsAndStaysInSight) {
  World world(60, 40);
  for (int y = 0; y < 30; ++y) world.block(20, y);
  for (int y = 10; y < 40; ++y) world.block(40, y);
  for (int x = 0; x < 60; ++x) world.costs(35, x) = 5.0f;  // a costly band the shortcut must not cross into
  offroad::AStarGridParams params;
  params.shortcut = true;
  offroad::AStarGrid astar(params);
  const auto r = astar.plan(world.view(), {2, 2}, {58, 38});
  ASSERT_EQ(r.status, AStarStatus::kReached);
  ASSERT_GE(r.shortcut.size(), 2u);
  EXPECT_LT(r.shortcut.size(), r.points.size());
  EXPECT_EQ(r.shortcut.front(), r.points.front());
  EXPECT_EQ(r.shortcut.back(), r.points.back());
  // Each shortcut segment, sampled densely, stays in free cells; the polyline is no longer than the path.
  double path_len = 0.0;
  double shortcut_len = 0.0;
  for (std::size_t i = 1; i < r.points.size(); ++i) path_len += (r.points[i] - r.points[i - 1]).norm();
  for (std::size_t i = 1; i < r.shortcut.size(); ++i) {
    const Eigen::Vector2d a = r.shortcut[i - 1];
    const Eigen::Vector2d b = r.shortcut[i];
    shortcut_len += (b - a).norm();
    for (int k = 0; k <= 1000; ++k) {
      const Eigen::Vector2d p = a + (b - a) * (k / 1000.0);
      const Eigen::Vector2i c = world.geometry.cell_of(p.x(), p.y());
      ASSERT_TRUE(world.geometry.contains(c.x(), c.y()));
      EXPECT_FALSE(offroad::is_lethal(world.costs(c.y(), c.x()))) << "segment " << i << " crosses a lethal cell";
    }
  }
  EXPECT_LE(shortcut_len, path_len + 1e-9);
  // Without the option the shortcut stays empty.
  params.shortcut = false;
  astar.set_params(params);
  EXPECT_TRUE(astar.plan(world.view(), {2, 2}, {58, 38}).shortcut.empty());
}

namespace {

/// Exact reference for the shortcut's line of sight, independent of the planner's traversal: in
/// doubled integer coordinates cell (x, y) is the closed square [2x, 2x + 2] x [2y, 2y + 2] and the
/// segment runs between the odd centres; the segment meets the square when their bounding boxes
/// overlap and the square's corners are not all strictly on one side of the segment's line.
bool segment_meets_cell(const Eigen::Vector2i& a, const Eigen::Vector2i& b, int cx, int cy) {
  const std::int64_t ax = 2 * a.x() + 1, ay = 2 * a.y() + 1, bx = 2 * b.x() + 1, by = 2 * b.y() + 1;
  if (std::max(ax, bx) < 2 * cx || std::min(ax, bx) > 2 * cx + 2) return false;
  if (std::max(ay, by) < 2 * cy || std::min(ay, by) > 2 * cy + 2) return false;
  int positive = 0;
  int negative = 0;
  for (const auto& [px, py] : {std::pair{0, 0}, std::pair{2, 0}, std::pair{0, 2}, std::pair{2, 2}}) {
    const std::int64_t cross = (bx - ax) * (2 * cy + py - ay) - (by - ay) * (2 * cx + px - ax);
    positive += cross > 0;
    negative += cross < 0;
  }
  return positive < 4 && negative < 4;
}

/// The shortcut's rule, by brute force: the segment from path cell i to path cell j is in sight
/// when every cell it meets is free and no costlier than the costliest path cell from i to j.
bool in_sight(const World& world, const std::vector<Eigen::Vector2i>& cells, std::size_t i, std::size_t j) {
  float stretch_max = 0.0f;
  for (std::size_t k = i; k <= j; ++k) stretch_max = std::max(stretch_max, world.costs(cells[k].y(), cells[k].x()));
  const Eigen::Vector2i& a = cells[i];
  const Eigen::Vector2i& b = cells[j];
  for (int y = std::min(a.y(), b.y()); y <= std::max(a.y(), b.y()); ++y) {
    for (int x = std::min(a.x(), b.x()); x <= std::max(a.x(), b.x()); ++x) {
      if (!segment_meets_cell(a, b, x, y)) continue;
      const float c = world.costs(y, x);
      if (!(c < kInf) || c > stretch_max) return false;
    }
  }
  return true;
}

}  // namespace

TEST(AStarGridShortcut, JumpsToTheFarthestPathCellInSight) {
  const std::uint64_t seed = 20261219;
  OFFROAD_PRINT_SEED(seed);
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> cell(0, 31);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const float costs[] = {0.0f, 1.0f, 2.0f, 4.0f, 8.0f};  // distinct step costs: no ties after rounding
  offroad::AStarGridParams params;
  params.shortcut = true;
  offroad::AStarGrid astar(params);
  int paths = 0;
  int jumps_past_a_hidden_cell = 0;
  std::size_t vertices = 0;
  std::size_t vertices_first_out_of_sight = 0;
  for (int trial = 0; trial < 150; ++trial) {
    World world(32, 32);
    for (int y = 0; y < 32; ++y) {
      for (int x = 0; x < 32; ++x) {
        world.costs(y, x) = unit(rng) < 0.25 ? kInf : costs[static_cast<std::size_t>(unit(rng) * 5.0) % 5];
      }
    }
    const Eigen::Vector2i s(cell(rng), cell(rng));
    const Eigen::Vector2i g(cell(rng), cell(rng));
    world.costs(s.y(), s.x()) = 0.0f;
    world.costs(g.y(), g.x()) = 0.0f;
    const auto r = astar.plan(world.view(), s, g);
    if (r.status != AStarStatus::kReached || r.cells.size() < 3) continue;
    ++paths;
    // The shortcut's points are centres of path cells, in path order, first and last kept.
    std::vector<std::size_t> kept;
    for (std::size_t k = 0, i = 0; k < r.shortcut.size(); ++k) {
      while (i < r.points.size() && r.points[i] != r.shortcut[k]) ++i;
      ASSERT_LT(i, r.points.size()) << "trial " << trial << ": shortcut point " << k << " is not a later path cell";
      kept.push_back(i);
    }
    ASSERT_EQ(kept.front(), 0u) << "trial " << trial;
    ASSERT_EQ(kept.back(), r.cells.size() - 1) << "trial " << trial;
    for (std::size_t k = 0; k + 1 < kept.size(); ++k) {
      const std::size_t i = kept[k];
      const std::size_t j = kept[k + 1];
      EXPECT_TRUE(j == i + 1 || in_sight(world, r.cells, i, j)) << "trial " << trial << ": jump " << i << " -> " << j;
      for (std::size_t m = j + 1; m < r.cells.size(); ++m) {
        EXPECT_FALSE(in_sight(world, r.cells, i, m)) << "trial " << trial << ": from " << i << " the later cell " << m
                                                     << " is in sight, the jump stops at " << j;
      }
      std::size_t first_hidden = i + 1;
      while (first_hidden < r.cells.size() && in_sight(world, r.cells, i, first_hidden)) ++first_hidden;
      jumps_past_a_hidden_cell += first_hidden < j;
    }
    vertices += r.shortcut.size();
    // What the rule "stop at the first cell out of sight" keeps, for comparison.
    for (std::size_t i = 0; i + 1 < r.cells.size(); ++vertices_first_out_of_sight) {
      std::size_t reach = i + 1;
      while (reach + 1 < r.cells.size() && in_sight(world, r.cells, i, reach + 1)) ++reach;
      i = reach;
    }
    ++vertices_first_out_of_sight;  // the first point
  }
  std::printf("paths=%d jumps_past_a_hidden_cell=%d vertices=%zu vertices_if_stopping_at_the_first_hidden=%zu\n", paths,
              jumps_past_a_hidden_cell, vertices, vertices_first_out_of_sight);
  ASSERT_GE(paths, 50);
  // The random grids do hide a later cell behind an obstacle and show the one after it: the
  // shortcut sees past it, and keeps fewer points than stopping at the first hidden cell would.
  EXPECT_GT(jumps_past_a_hidden_cell, 0);
  EXPECT_LT(vertices, vertices_first_out_of_sight);
}

TEST(AStarGridEdgeCases, ShortcutNeverSqueezesBetweenDiagonalObstacles) {
  World world(3, 3);
  world.block(1, 0);
  world.block(0, 1);
  world.block(2, 1);
  world.block(1, 2);
  world.costs(1, 1) = 0.0f;
  // Only the straight line through the corner would connect (0,0) with (2,2): nothing is reachable.
  offroad::AStarGridParams params;
  params.shortcut = true;
  params.fallback_to_closest = false;
  offroad::AStarGrid astar(params);
  EXPECT_EQ(astar.plan(world.view(), {0, 0}, {2, 2}).status, AStarStatus::kNoPath);
  // With corner cutting the path exists and its shortcut is the one straight segment.
  params.corner_cutting = offroad::CornerCutting::kAllowed;
  astar.set_params(params);
  const auto r = astar.plan(world.view(), {0, 0}, {2, 2});
  ASSERT_EQ(r.status, AStarStatus::kReached);
  EXPECT_NEAR(r.cost, 2.0 * std::sqrt(2.0), 1e-12);
  // The supercover checks the cells beside each corner, which are lethal: the shortcut keeps every cell.
  EXPECT_EQ(r.shortcut.size(), 3u);
}

TEST(AStarGridEdgeCases, RepeatedSearchesAllocateNothing) {
  World world(128, 128, 0.2);
  std::mt19937_64 rng(3);
  for (int i = 0; i < 2000; ++i) world.block(static_cast<int>(rng() % 128), static_cast<int>(rng() % 128));
  world.costs(4, 4) = 0.0f;
  offroad::AStarGridParams params;
  params.shortcut = true;
  offroad::AStarGrid astar(params);
  offroad::AStarResult result;
  astar.plan(world.view(), {4, 4}, {120, 120}, result);  // first search: allocates the state
  ASSERT_TRUE(result.has_path());
  const long before = offroad::test::allocations();
  for (int i = 0; i < 10; ++i) {
    astar.plan(world.view(), {4, 4}, {120, 120}, result);
    astar.plan(world.view(), {4, 4}, {60, 70}, result);
  }
  EXPECT_EQ(offroad::test::allocations() - before, 0);
  ASSERT_TRUE(result.has_path());
}

TEST(AStarGridEdgeCases, ManyGenerationsStayCorrect) {
  // Stamps instead of clearing: a thousand searches on one grid still match the reference.
  World world(16, 16);
  std::mt19937_64 rng(11);
  for (int i = 0; i < 60; ++i) world.block(static_cast<int>(rng() % 16), static_cast<int>(rng() % 16));
  world.costs(0, 0) = 0.0f;
  const auto ref = world.reference();
  const auto dist = ref.dijkstra(0, 0);
  offroad::AStarGrid astar;
  offroad::AStarResult result;
  for (int i = 0; i < 1000; ++i) {
    const int x = i % 16;
    const int y = (i / 16) % 16;
    if (!ref.free(x, y)) continue;
    astar.plan(world.view(), {0, 0}, {x, y}, result);
    const double expected = dist[static_cast<std::size_t>(y * 16 + x)];
    if (expected < offroad::test::RefGrid::kInf) {
      ASSERT_EQ(result.status, AStarStatus::kReached);
      ASSERT_NEAR(result.cost, expected, 1e-9 * std::max(1.0, expected));
    } else {
      ASSERT_EQ(result.status, AStarStatus::kReachedClosest);
    }
  }
}

TEST(AStarGridEdgeCases, ManyGenerationsOnAGradedMapStayCorrect) {
  // Graded costs take the bucket queue, whose search marks closed cells in the factor grid and
  // keeps g in its entries; one-byte tags are cleared every 31 searches. Hundreds of searches on one
  // instance, reachable and sealed-off goals, must keep matching the reference, and the shortcut
  // (which reads the factor grid after the search) must stay off lethal cells.
  const std::uint64_t seed = 4242;
  OFFROAD_PRINT_SEED(seed);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> cost(0.0f, 2.0f);
  World world(24, 20, 0.5);
  for (int y = 0; y < 20; ++y) {
    for (int x = 0; x < 24; ++x) world.costs(y, x) = cost(rng);
  }
  for (int i = 0; i < 70; ++i) world.block(static_cast<int>(rng() % 24), static_cast<int>(rng() % 20));
  // A sealed pocket around (20, 15): its cells are unreachable from outside.
  for (int y = 13; y <= 17; ++y) {
    for (int x = 18; x <= 22; ++x) {
      if (std::max(std::abs(x - 20), std::abs(y - 15)) == 2) world.block(x, y);
    }
  }
  world.costs(15, 20) = 0.5f;
  const auto ref = world.reference();
  offroad::AStarGridParams params;
  params.shortcut = true;
  params.unreachable_probe_cells = 16;
  offroad::AStarGrid astar(params);
  offroad::AStarResult result;
  int reached = 0;
  int closest = 0;
  for (int i = 0; i < 300; ++i) {
    Eigen::Vector2i s{static_cast<int>(rng() % 24), static_cast<int>(rng() % 20)};
    Eigen::Vector2i g{static_cast<int>(rng() % 24), static_cast<int>(rng() % 20)};
    if (i % 5 == 0) g = {20, 15};
    if (!ref.free(s.x(), s.y()) || !ref.free(g.x(), g.y()) ||
        (s.x() >= 18 && s.x() <= 22 && s.y() >= 13 && s.y() <= 17)) {
      continue;
    }
    astar.plan(world.view(), s, g, result);
    const double expected = ref.dijkstra(s.x(), s.y())[static_cast<std::size_t>(g.y() * 24 + g.x())];
    if (expected < offroad::test::RefGrid::kInf) {
      ASSERT_EQ(result.status, AStarStatus::kReached) << "search " << i;
      ASSERT_NEAR(result.cost, expected, 1e-6 * std::max(1.0, expected)) << "search " << i;
      ++reached;
    } else {
      ASSERT_EQ(result.status, AStarStatus::kReachedClosest) << "search " << i;
      const auto [best_d2, best_cost] = closest_reachable(ref, s, g);
      ASSERT_EQ(d2(result.end_cell, g), best_d2) << "search " << i;
      ASSERT_NEAR(result.cost, best_cost, 1e-6 * std::max(1.0, best_cost)) << "search " << i;
      ++closest;
    }
    ASSERT_NEAR(ref.check_path(result.cells, s, result.end_cell), result.cost, 1e-6 * std::max(1.0, result.cost));
    ASSERT_GE(result.shortcut.size(), 1u);
    EXPECT_EQ(result.shortcut.front(), result.points.front());
    EXPECT_EQ(result.shortcut.back(), result.points.back());
    for (std::size_t k = 1; k < result.shortcut.size(); ++k) {
      for (int t = 0; t <= 50; ++t) {
        const Eigen::Vector2d p = result.shortcut[k - 1] + (result.shortcut[k] - result.shortcut[k - 1]) * (t / 50.0);
        const Eigen::Vector2i c = world.geometry.cell_of(p.x(), p.y());
        ASSERT_FALSE(offroad::is_lethal(world.costs(c.y(), c.x()))) << "search " << i << " segment " << k;
      }
    }
  }
  EXPECT_GT(reached, 100);
  EXPECT_GT(closest, 20);
}

TEST(AStarGridParams, ValidateNamesTheField) {
  auto field_of = [](offroad::AStarGridParams p) {
    try {
      offroad::AStarGrid astar(p);
    } catch (const offroad::InvalidParameter& e) {
      return e.parameter();
    }
    return std::string();
  };
  offroad::AStarGridParams p;
  EXPECT_EQ(field_of(p), "");
  p.distance_weight = 0.0;
  EXPECT_EQ(field_of(p), "distance_weight");
  p = {};
  p.cost_weight = -1.0;
  EXPECT_EQ(field_of(p), "cost_weight");
  p = {};
  p.min_cell_cost = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(field_of(p), "min_cell_cost");
  p = {};
  p.max_start_escape_m = -0.1;
  EXPECT_EQ(field_of(p), "max_start_escape_m");
  offroad::AStarGrid astar;
  p = {};
  p.distance_weight = -1.0;
  EXPECT_THROW(astar.set_params(p), offroad::InvalidParameter);
  EXPECT_EQ(astar.params().distance_weight, 1.0);
  EXPECT_STREQ(offroad::to_string(AStarStatus::kReachedClosest), "reached_closest");
}

}  // namespace
