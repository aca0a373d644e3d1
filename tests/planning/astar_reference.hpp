#pragma once
// Independent references for the AStarGrid tests: a plain Dijkstra over a cost grid written from
// the documented edge cost, and a path checker. Nothing here shares code with astar_grid.hpp.

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <functional>
#include <limits>
#include <queue>
#include <utility>
#include <vector>

namespace offroad::test {

/// A cost grid as the references see it: cost per cell, +inf (or NaN) = lethal.
struct RefGrid {
  int width = 0;
  int height = 0;
  std::vector<double> cost;  // index iy * width + ix
  double resolution_m = 1.0;
  double distance_weight = 1.0;
  double cost_weight = 1.0;
  double min_cell_cost = 0.0;
  bool corner_cutting = false;

  bool inside(int x, int y) const { return x >= 0 && y >= 0 && x < width && y < height; }
  bool free(int x, int y) const { return inside(x, y) && cost[static_cast<std::size_t>(y * width + x)] < kInf; }
  double c(int x, int y) const { return std::max(cost[static_cast<std::size_t>(y * width + x)], min_cell_cost); }

  /// Cost of the move (x, y) -> (x + dx, y + dy), +inf when not allowed.
  double edge(int x, int y, int dx, int dy) const {
    if (!free(x, y) || !free(x + dx, y + dy)) return kInf;
    const bool diagonal = dx != 0 && dy != 0;
    if (diagonal && !corner_cutting && (!free(x + dx, y) || !free(x, y + dy))) return kInf;
    const double step = diagonal ? std::sqrt(2.0) : 1.0;
    return step * resolution_m * (distance_weight + cost_weight * 0.5 * (c(x, y) + c(x + dx, y + dy)));
  }

  /// Dijkstra from (sx, sy): distance to every cell (+inf when unreachable).
  std::vector<double> dijkstra(int sx, int sy) const {
    std::vector<double> dist(cost.size(), kInf);
    using Item = std::pair<double, int>;
    std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
    dist[static_cast<std::size_t>(sy * width + sx)] = 0.0;
    queue.push({0.0, sy * width + sx});
    while (!queue.empty()) {
      const auto [d, i] = queue.top();
      queue.pop();
      if (d > dist[static_cast<std::size_t>(i)]) continue;
      const int x = i % width;
      const int y = i / width;
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          if (dx == 0 && dy == 0) continue;
          const double e = edge(x, y, dx, dy);
          if (!(e < kInf)) continue;
          const int j = (y + dy) * width + x + dx;
          if (d + e < dist[static_cast<std::size_t>(j)]) {
            dist[static_cast<std::size_t>(j)] = d + e;
            queue.push({d + e, j});
          }
        }
      }
    }
    return dist;
  }

  /// Checks that `cells` is a legal path from `from` to `to` and returns its cost.
  double check_path(const std::vector<Eigen::Vector2i>& cells, const Eigen::Vector2i& from,
                    const Eigen::Vector2i& to) const {
    EXPECT_FALSE(cells.empty());
    if (cells.empty()) return kInf;
    EXPECT_EQ(cells.front(), from);
    EXPECT_EQ(cells.back(), to);
    double total = 0.0;
    for (std::size_t i = 0; i < cells.size(); ++i) {
      EXPECT_TRUE(free(cells[i].x(), cells[i].y())) << "path cell " << i << " is not free";
      if (i == 0) continue;
      const Eigen::Vector2i d = cells[i] - cells[i - 1];
      EXPECT_TRUE(std::abs(d.x()) <= 1 && std::abs(d.y()) <= 1 && (d.x() != 0 || d.y() != 0))
          << "path step " << i << " is not an 8-neighbour move";
      const double e = edge(cells[i - 1].x(), cells[i - 1].y(), d.x(), d.y());
      EXPECT_TRUE(e < kInf) << "illegal move at step " << i;
      total += e;
    }
    return total;
  }

  static constexpr double kInf = std::numeric_limits<double>::infinity();
};

}  // namespace offroad::test
