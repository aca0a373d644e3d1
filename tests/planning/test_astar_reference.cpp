// AStarGrid against a plain Dijkstra on random weighted grids: the same optimal cost for every
// heuristic and corner policy, with float, double and bool (occupancy) cost sources.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "astar_reference.hpp"
#include "offroad/core/grid_view.hpp"
#include "offroad/planning/astar_grid.hpp"
#include "offroad_test_data.hpp"

namespace {

using offroad::AStarHeuristic;
using offroad::CornerCutting;

struct Case {
  AStarHeuristic heuristic;
  CornerCutting corner;
};

// Compares every reachable/unreachable verdict and optimal cost for random free start/goal pairs.
template <typename Scalar>
void run_random_weighted(const Case& c, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> cost_dist(0.0, 4.0);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int trial = 0; trial < 12; ++trial) {
    const int w = 5 + static_cast<int>(rng() % 40);
    const int h = 5 + static_cast<int>(rng() % 30);
    const double lethal_fraction = 0.05 + 0.3 * unit(rng);
    offroad::GridGeometry geometry;
    geometry.width = w;
    geometry.height = h;
    geometry.resolution_m = 0.1 + unit(rng);
    geometry.origin_gx = -7;
    geometry.origin_gy = 3;
    offroad::GridArray<Scalar> costs(h, w);
    offroad::test::RefGrid ref;
    ref.width = w;
    ref.height = h;
    ref.resolution_m = geometry.resolution_m;
    ref.distance_weight = 0.5 + unit(rng);
    ref.cost_weight = trial % 3 == 0 ? 0.0 : 2.0 * unit(rng);
    ref.min_cell_cost = trial % 4 == 0 ? 0.5 : 0.0;
    ref.corner_cutting = c.corner == CornerCutting::kAllowed;
    ref.cost.resize(static_cast<std::size_t>(w * h));
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        double v = cost_dist(rng);
        const double r = unit(rng);
        if (r < lethal_fraction)
          v = (r < lethal_fraction / 2) ? std::numeric_limits<double>::infinity()
                                        : std::numeric_limits<double>::quiet_NaN();
        // Costs travel through the Scalar grid; the reference reads the same rounded value.
        costs(y, x) = static_cast<Scalar>(v);
        const double stored = static_cast<double>(costs(y, x));
        ref.cost[static_cast<std::size_t>(y * w + x)] =
            std::isnan(stored) ? std::numeric_limits<double>::infinity() : stored;
      }
    }
    offroad::AStarGridParams params;
    params.heuristic = c.heuristic;
    params.corner_cutting = c.corner;
    params.distance_weight = ref.distance_weight;
    params.cost_weight = ref.cost_weight;
    params.min_cell_cost = ref.min_cell_cost;
    params.fallback_to_closest = false;
    offroad::AStarGrid astar(params);
    const offroad::GridView<const Scalar> view(costs, geometry);
    offroad::AStarResult result;
    for (int q = 0; q < 10; ++q) {
      Eigen::Vector2i s;
      Eigen::Vector2i g;
      int guard = 0;
      do {
        s = {static_cast<int>(rng() % static_cast<unsigned>(w)), static_cast<int>(rng() % static_cast<unsigned>(h))};
      } while (!ref.free(s.x(), s.y()) && ++guard < 1000);
      do {
        g = {static_cast<int>(rng() % static_cast<unsigned>(w)), static_cast<int>(rng() % static_cast<unsigned>(h))};
      } while (!ref.free(g.x(), g.y()) && ++guard < 2000);
      if (!ref.free(s.x(), s.y()) || !ref.free(g.x(), g.y())) continue;
      const std::vector<double> dist = ref.dijkstra(s.x(), s.y());
      const double expected = dist[static_cast<std::size_t>(g.y() * w + g.x())];
      astar.plan(view, s, g, result);
      if (!(expected < offroad::test::RefGrid::kInf)) {
        EXPECT_EQ(result.status, offroad::AStarStatus::kNoPath) << "trial " << trial << " query " << q;
        continue;
      }
      ASSERT_EQ(result.status, offroad::AStarStatus::kReached) << "trial " << trial << " query " << q;
      // The planner keeps per-cell factors in float: a relative 1e-6 covers their rounding.
      EXPECT_NEAR(result.cost, expected, 1e-6 * std::max(1.0, expected)) << "trial " << trial << " query " << q;
      EXPECT_NEAR(ref.check_path(result.cells, s, g), expected, 1e-6 * std::max(1.0, expected));
      ASSERT_EQ(result.points.size(), result.cells.size());
      for (std::size_t i = 0; i < result.cells.size(); ++i) {
        const Eigen::Vector2d centre = geometry.cell_center(result.cells[i].x(), result.cells[i].y());
        EXPECT_EQ(result.points[i], centre);
        EXPECT_EQ(geometry.cell_of(centre.x(), centre.y()), result.cells[i]);
      }
    }
  }
}

class AStarVsDijkstra : public ::testing::TestWithParam<Case> {};

TEST_P(AStarVsDijkstra, SameOptimalCostFloatSource) {
  const std::uint64_t seed =
      1000 + static_cast<std::uint64_t>(GetParam().heuristic) * 10 + static_cast<std::uint64_t>(GetParam().corner);
  OFFROAD_PRINT_SEED(seed);
  run_random_weighted<float>(GetParam(), seed);
}

TEST_P(AStarVsDijkstra, SameOptimalCostDoubleSource) {
  const std::uint64_t seed =
      2000 + static_cast<std::uint64_t>(GetParam().heuristic) * 10 + static_cast<std::uint64_t>(GetParam().corner);
  OFFROAD_PRINT_SEED(seed);
  run_random_weighted<double>(GetParam(), seed);
}

const Case kCases[] = {
    {AStarHeuristic::kEuclidean, CornerCutting::kForbidden}, {AStarHeuristic::kEuclidean, CornerCutting::kAllowed},
    {AStarHeuristic::kOctile, CornerCutting::kForbidden},    {AStarHeuristic::kOctile, CornerCutting::kAllowed},
    {AStarHeuristic::kZero, CornerCutting::kForbidden},      {AStarHeuristic::kZero, CornerCutting::kAllowed}};

std::string case_name(const ::testing::TestParamInfo<Case>& param_info) {
  const char* names[] = {"Euclidean", "Octile", "Zero"};
  return std::string(names[static_cast<int>(param_info.param.heuristic)]) +
         (param_info.param.corner == CornerCutting::kAllowed ? "CornerCutting" : "NoCornerCutting");
}

INSTANTIATE_TEST_SUITE_P(Policies, AStarVsDijkstra, ::testing::ValuesIn(kCases), case_name);

// A plain occupancy array behind a user struct (the cost source concept with a cost() member).
struct Occupancy {
  int w = 0;
  int h = 0;
  std::vector<unsigned char> occupied;
  int width() const { return w; }
  int height() const { return h; }
  bool cost(int ix, int iy) const { return occupied[static_cast<std::size_t>(iy * w + ix)] != 0; }
};

TEST(AStarGridSources, PlainOccupancyArrayMatchesDijkstra) {
  const std::uint64_t seed = 77;
  OFFROAD_PRINT_SEED(seed);
  std::mt19937_64 rng(seed);
  for (int trial = 0; trial < 20; ++trial) {
    Occupancy occ;
    occ.w = 10 + static_cast<int>(rng() % 30);
    occ.h = 10 + static_cast<int>(rng() % 30);
    occ.occupied.resize(static_cast<std::size_t>(occ.w * occ.h));
    offroad::test::RefGrid ref;
    ref.width = occ.w;
    ref.height = occ.h;
    ref.cost.resize(occ.occupied.size());
    for (std::size_t i = 0; i < occ.occupied.size(); ++i) {
      occ.occupied[i] = rng() % 4 == 0 ? 1 : 0;
      ref.cost[i] = occ.occupied[i] ? offroad::test::RefGrid::kInf : 0.0;
    }
    occ.occupied[0] = 0;
    ref.cost[0] = 0.0;
    const std::vector<double> dist = ref.dijkstra(0, 0);
    offroad::AStarGridParams params;
    params.heuristic = AStarHeuristic::kOctile;
    params.fallback_to_closest = false;
    offroad::AStarGrid astar(params);
    for (int gy = 0; gy < occ.h; gy += 3) {
      for (int gx = 0; gx < occ.w; gx += 3) {
        if (!ref.free(gx, gy)) continue;
        const auto result = astar.plan(occ, {0, 0}, {gx, gy});
        const double expected = dist[static_cast<std::size_t>(gy * occ.w + gx)];
        if (expected < offroad::test::RefGrid::kInf) {
          ASSERT_EQ(result.status, offroad::AStarStatus::kReached);
          EXPECT_NEAR(result.cost, expected, 1e-9 * std::max(1.0, expected));
          // No geometry(): unit cells with cell (0, 0) at the origin.
          EXPECT_EQ(result.points.back(), Eigen::Vector2d(gx + 0.5, gy + 0.5));
        } else {
          EXPECT_EQ(result.status, offroad::AStarStatus::kNoPath);
        }
      }
    }
  }
}

TEST(AStarGridSources, BoolGridViewAndStridedCostView) {
  // GridView<const bool> is an occupancy grid as is; a CostView with a stride wider than its width
  // reads only its own columns.
  offroad::GridArray<bool> occ(3, 3);
  occ.setConstant(false);
  occ(1, 1) = true;
  offroad::GridGeometry geometry;
  geometry.width = 3;
  geometry.height = 3;
  offroad::AStarGrid astar;
  const auto a = astar.plan(offroad::GridView<const bool>(occ, geometry), {0, 0}, {2, 2});
  ASSERT_EQ(a.status, offroad::AStarStatus::kReached);
  EXPECT_NEAR(a.cost, 4.0, 1e-12);  // around the centre, no corner cutting: four straight steps

  std::vector<float> wide(3 * 5, std::numeric_limits<float>::infinity());
  for (int y = 0; y < 3; ++y) {
    for (int x = 0; x < 3; ++x) wide[static_cast<std::size_t>(y * 5 + x)] = 0.0f;
  }
  const offroad::CostView view(wide.data(), 5, geometry);
  const auto b = astar.plan(view, {0, 0}, {2, 2});
  ASSERT_EQ(b.status, offroad::AStarStatus::kReached);
  EXPECT_NEAR(b.cost, 2.0 * std::sqrt(2.0), 1e-12);
}

}  // namespace
