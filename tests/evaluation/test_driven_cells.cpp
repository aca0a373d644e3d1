// trajectory_ahead on hand-made tracks; count_driven_cells on hand-worked corner cases (a diagonal
// through cell corners, a segment along a grid line, points on edges and corners) and, randomized
// with a printed seed, against two independent references: an exact closed-square / segment
// intersection test of every cell, and fine sampling of each segment (1000 points per cell).

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <set>
#include <utility>
#include <vector>

#include "offroad/core/grid_geometry.hpp"
#include "offroad/core/grid_view.hpp"
#include "offroad/evaluation/driven_cells.hpp"
#include "offroad_test_data.hpp"

namespace offroad {
namespace {

using Cells = std::vector<Eigen::Vector2i>;
using CellSet = std::set<std::pair<int, int>>;

CellSet as_set(const Cells& cells) {
  CellSet s;
  for (const Eigen::Vector2i& c : cells) s.insert({c.x(), c.y()});
  return s;
}

/// A map whose cells are all free except those listed.
struct TestMap {
  GridArray<float> costs;
  GridGeometry geometry;
  TestMap(int width, int height, double res, std::int64_t gx0, std::int64_t gy0) {
    geometry.width = width;
    geometry.height = height;
    geometry.resolution_m = res;
    geometry.origin_gx = gx0;
    geometry.origin_gy = gy0;
    costs = GridArray<float>::Zero(height, width);
  }
  CostView view() const { return CostView(costs, geometry); }
  /// World point of grid-unit coordinates (u, v) (cells are unit squares there).
  Eigen::Vector2d at(double u, double v) const {
    return {(u + static_cast<double>(geometry.origin_gx)) * geometry.resolution_m,
            (v + static_cast<double>(geometry.origin_gy)) * geometry.resolution_m};
  }
};

TEST(TrajectoryAhead, StraightTrackEndsInterpolated) {
  std::vector<Eigen::Vector2d> track;
  for (int i = 0; i <= 10; ++i) track.emplace_back(i, 0);
  std::vector<Eigen::Vector2d> out;
  trajectory_ahead(track, 2, 3.5, out);
  ASSERT_EQ(out.size(), 5u);
  EXPECT_EQ(out.front(), Eigen::Vector2d(2, 0));
  EXPECT_EQ(out[3], Eigen::Vector2d(5, 0));
  EXPECT_EQ(out.back(), Eigen::Vector2d(5.5, 0));
  trajectory_ahead(track, 2, 3.0, out);  // exactly on a sample: no extra point
  ASSERT_EQ(out.size(), 4u);
  EXPECT_EQ(out.back(), Eigen::Vector2d(5, 0));
}

TEST(TrajectoryAhead, LengthIsMeasuredAlongTheTurns) {
  // 3-4-5 legs: (0,0) -> (3,4) is 5 m, then 5 m along +x to (8,4), then up.
  const std::vector<Eigen::Vector2d> track = {{0, 0}, {3, 4}, {8, 4}, {8, 10}};
  std::vector<Eigen::Vector2d> out;
  trajectory_ahead(track, 0, 12.0, out);
  ASSERT_EQ(out.size(), 4u);
  EXPECT_TRUE(out.back().isApprox(Eigen::Vector2d(8, 6)));
  trajectory_ahead(track, 0, 2.5, out);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_TRUE(out.back().isApprox(Eigen::Vector2d(1.5, 2.0)));
  trajectory_ahead(track, 1, 100.0, out);  // the end comes first
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(out.back(), Eigen::Vector2d(8, 10));
}

TEST(TrajectoryAhead, EdgeCases) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<Eigen::Vector2d> track = {{0, 0}, {1, 0}, {1, 0}, {2, 0}, {nan, 0}, {9, 9}};
  std::vector<Eigen::Vector2d> out = {{7, 7}};
  trajectory_ahead(track, 6, 5.0, out);  // past the end
  EXPECT_TRUE(out.empty());
  trajectory_ahead(track, 1, 0.0, out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0], Eigen::Vector2d(1, 0));
  trajectory_ahead(track, 0, 50.0, out);  // stops before the NaN; the repeated point is kept
  ASSERT_EQ(out.size(), 4u);
  EXPECT_EQ(out.back(), Eigen::Vector2d(2, 0));
  trajectory_ahead(track, 4, 5.0, out);
  EXPECT_TRUE(out.empty());
}

TEST(CountDrivenCells, DiagonalThroughCornersTakesTheTouchingCells) {
  const TestMap map(10, 10, 0.25, 0, 0);
  Cells cells;
  // Grid units (0.5, 0.5) -> (2.5, 2.5) passes the corners (1, 1) and (2, 2) exactly.
  const DrivenCells d = count_driven_cells(map.view(), {map.at(0.5, 0.5), map.at(2.5, 2.5)}, &cells);
  EXPECT_EQ(d.cells, 7);
  EXPECT_EQ(as_set(cells), (CellSet{{0, 0}, {0, 1}, {1, 0}, {1, 1}, {1, 2}, {2, 1}, {2, 2}}));
  EXPECT_EQ(cells.front(), Eigen::Vector2i(0, 0));
  EXPECT_EQ(cells.back(), Eigen::Vector2i(2, 2));
}

TEST(CountDrivenCells, SegmentAlongAGridLineTakesBothRows) {
  const TestMap map(10, 10, 0.25, 0, 0);
  Cells cells;
  const DrivenCells d = count_driven_cells(map.view(), {map.at(0.5, 2.0), map.at(3.5, 2.0)}, &cells);
  EXPECT_EQ(d.cells, 8);
  EXPECT_EQ(as_set(cells), (CellSet{{0, 1}, {1, 1}, {2, 1}, {3, 1}, {0, 2}, {1, 2}, {2, 2}, {3, 2}}));
  // Along a column line, vertically.
  EXPECT_EQ(count_driven_cells(map.view(), {map.at(4.0, 0.2), map.at(4.0, 0.8)}).cells, 2);
}

TEST(CountDrivenCells, EdgesAndCornersBelongToEveryCellTheyTouch) {
  const TestMap map(10, 10, 0.25, 0, 0);
  Cells cells;
  // Ends exactly on the edge x = 1: the cell beyond is touched.
  EXPECT_EQ(count_driven_cells(map.view(), {map.at(0.5, 0.5), map.at(1.0, 0.5)}, &cells).cells, 2);
  EXPECT_EQ(as_set(cells), (CellSet{{0, 0}, {1, 0}}));
  // A single point on a corner: the four cells around it.
  EXPECT_EQ(count_driven_cells(map.view(), {map.at(2.0, 3.0)}, &cells).cells, 4);
  EXPECT_EQ(as_set(cells), (CellSet{{1, 2}, {2, 2}, {1, 3}, {2, 3}}));
  // A point inside a cell, and a short segment inside one cell.
  EXPECT_EQ(count_driven_cells(map.view(), {map.at(5.5, 5.5)}).cells, 1);
  EXPECT_EQ(count_driven_cells(map.view(), {map.at(0.5, 0.5), map.at(0.7, 0.6)}).cells, 1);
  // On the map's outer edge: only the cells inside the map count.
  EXPECT_EQ(count_driven_cells(map.view(), {map.at(0.0, 0.5), map.at(0.0, 2.5)}).cells, 3);
  EXPECT_EQ(count_driven_cells(map.view(), {map.at(-3.0, 0.5), map.at(-1.0, 0.5)}).cells, 0);
  EXPECT_EQ(count_driven_cells(map.view(), {}).cells, 0);
}

TEST(CountDrivenCells, RevisitedCellsCountOnceInOrderOfFirstCrossing) {
  TestMap map(10, 10, 0.25, -5, 3);  // negative global origin
  map.costs(0, 2) = kLethalCost;     // cell (2, 0)
  map.costs(0, 4) = std::numeric_limits<float>::quiet_NaN();
  Cells cells;
  // Out along row 0 to column 4 and back to column 1.
  const DrivenCells d = count_driven_cells(map.view(), {map.at(0.5, 0.5), map.at(4.5, 0.5), map.at(1.5, 0.5)}, &cells);
  EXPECT_EQ(d.cells, 5);
  EXPECT_EQ(d.lethal, 2);  // infinite and NaN costs are lethal
  ASSERT_EQ(cells.size(), 5u);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(cells[static_cast<std::size_t>(i)], Eigen::Vector2i(i, 0));
  // Backwards: the order follows the travel.
  count_driven_cells(map.view(), {map.at(4.5, 0.5), map.at(0.5, 0.5)}, &cells);
  ASSERT_EQ(cells.size(), 5u);
  EXPECT_EQ(cells.front(), Eigen::Vector2i(4, 0));
  EXPECT_EQ(cells.back(), Eigen::Vector2i(0, 0));
  DrivenCells sum;
  sum += d;
  sum += d;
  EXPECT_EQ(sum.cells, 10);
  EXPECT_EQ(sum.lethal, 4);
}

/// Exact reference: the closed unit square of (ix, iy) meets segment a -> b (grid units) when their
/// bounding boxes overlap and the square's corners are not all strictly on one side of the line.
bool square_meets_segment(int ix, int iy, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  if (std::max(a.x(), b.x()) < ix || std::min(a.x(), b.x()) > ix + 1) return false;
  if (std::max(a.y(), b.y()) < iy || std::min(a.y(), b.y()) > iy + 1) return false;
  const Eigen::Vector2d d = b - a;
  int above = 0, below = 0;
  for (const auto& [cx, cy] : {std::pair<int, int>{ix, iy}, {ix + 1, iy}, {ix, iy + 1}, {ix + 1, iy + 1}}) {
    const double s = d.x() * (cy - a.y()) - d.y() * (cx - a.x());
    above += s > 0 ? 1 : 0;
    below += s < 0 ? 1 : 0;
  }
  return above < 4 && below < 4;
}

TEST(CountDrivenCells, MatchesExactAndSampledReferencesOnRandomPolylines) {
  const std::uint64_t seed = 20240517;
  OFFROAD_PRINT_SEED(seed);
  std::mt19937_64 rng(seed);
  TestMap map(40, 30, 0.2, -17, 9);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int iy = 0; iy < 30; ++iy) {
    for (int ix = 0; ix < 40; ++ix) map.costs(iy, ix) = unit(rng) < 0.3 ? kLethalCost : 1.0f;
  }
  std::uniform_real_distribution<double> u_dist(-5.0, 45.0), v_dist(-5.0, 35.0);
  std::uniform_int_distribution<int> points(1, 6);
  long total = 0;
  for (int trial = 0; trial < 300; ++trial) {
    std::vector<Eigen::Vector2d> grid_pts, world;
    for (int k = points(rng); k > 0; --k) grid_pts.emplace_back(u_dist(rng), v_dist(rng));
    for (const Eigen::Vector2d& p : grid_pts) world.push_back(map.at(p.x(), p.y()));
    // Back to grid units exactly as the library defines them (x / res - origin).
    std::vector<Eigen::Vector2d> g;
    for (const Eigen::Vector2d& w : world) g.emplace_back(w.x() / 0.2 + 17.0, w.y() / 0.2 - 9.0);
    Cells cells;
    const DrivenCells d = count_driven_cells(map.view(), world, &cells);
    CellSet exact, sampled;
    long lethal = 0;
    for (int iy = 0; iy < 30; ++iy) {
      for (int ix = 0; ix < 40; ++ix) {
        bool hit = false;
        for (std::size_t s = 0; s + 1 < g.size() || (g.size() == 1 && s == 0); ++s) {
          hit = hit || square_meets_segment(ix, iy, g[s], g[g.size() == 1 ? 0 : s + 1]);
        }
        if (!hit) continue;
        exact.insert({ix, iy});
        lethal += is_lethal(map.costs(iy, ix)) ? 1 : 0;
      }
    }
    for (std::size_t s = 0; s + 1 < g.size(); ++s) {
      const auto n = static_cast<int>(std::ceil((g[s + 1] - g[s]).norm() * 1000.0)) + 1;
      for (int k = 0; k <= n; ++k) {
        const Eigen::Vector2d p = g[s] + (g[s + 1] - g[s]) * (static_cast<double>(k) / n);
        const int ix = static_cast<int>(std::floor(p.x())), iy = static_cast<int>(std::floor(p.y()));
        if (ix >= 0 && iy >= 0 && ix < 40 && iy < 30) sampled.insert({ix, iy});
      }
    }
    const CellSet got = as_set(cells);
    ASSERT_EQ(got.size(), cells.size()) << "trial " << trial << ": a cell listed twice";
    ASSERT_EQ(got, exact) << "trial " << trial;
    ASSERT_TRUE(std::includes(got.begin(), got.end(), sampled.begin(), sampled.end())) << "trial " << trial;
    ASSERT_EQ(d.cells, static_cast<long>(exact.size()));
    ASSERT_EQ(d.lethal, lethal);
    total += d.cells;
  }
  EXPECT_GT(total, 300 * 20);  // the polylines really cross the map
}

}  // namespace
}  // namespace offroad
