// Inflation: the footprint of one obstacle is a disk of the robot radius; random maps against a
// brute-force evaluation of the documented rule.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "offroad/costmap/inflation.hpp"
#include "offroad_test_data.hpp"

namespace {

using offroad::GridArray;
using offroad::Inflation;
using offroad::InflationParams;
using offroad::kLethalCost;

InflationParams params(double radius_m, double res = 0.2) {
  InflationParams p;
  p.resolution_m = res;
  p.robot_radius_m = radius_m;
  return p;
}

TEST(Inflation, SingleObstacleBecomesADiskOfTheRobotRadius) {
  for (const double radius_m : {0.2, 0.7, 1.0, 3.0}) {
    const int n = 61, cy = 30, cx = 27;
    GridArray<float> costs = GridArray<float>::Constant(n, n, 1.0f);
    costs(cy, cx) = 100.0f;
    Inflation inflation(params(radius_m), n, n);
    const auto stats = inflation.apply(costs);
    EXPECT_EQ(stats.obstacle_sources, 1);
    EXPECT_EQ(stats.lethal_sources, 0);
    const double r_cells = radius_m / 0.2;
    long area = 0;
    for (int y = 0; y < n; ++y) {
      for (int x = 0; x < n; ++x) {
        const double d = std::hypot(x - cx, y - cy);
        const bool in = d <= r_cells + 1e-9;
        area += in;
        ASSERT_EQ(costs(y, x), in ? 100.0f : 1.0f) << "radius " << radius_m << " cell " << y << "," << x;
      }
    }
    // Lattice points in a disk: about pi r^2 (Gauss circle problem: error O(r)).
    EXPECT_NEAR(static_cast<double>(area), M_PI * r_cells * r_cells, 4.0 * r_cells + 2.0);
  }
}

TEST(Inflation, SingleLethalCellBecomesALethalDisk) {
  const int n = 41;
  GridArray<float> costs = GridArray<float>::Constant(n, n, 2.0f);
  costs(20, 20) = kLethalCost;
  Inflation inflation(params(1.0), n, n);
  const auto stats = inflation.apply(costs);
  EXPECT_EQ(stats.lethal_sources, 1);
  long lethal = 0;
  for (int y = 0; y < n; ++y) {
    for (int x = 0; x < n; ++x) {
      const bool in = (x - 20) * (x - 20) + (y - 20) * (y - 20) <= 25;
      lethal += in;
      ASSERT_EQ(costs(y, x), in ? kLethalCost : 2.0f) << y << "," << x;
    }
  }
  EXPECT_EQ(stats.lethal, lethal);
  EXPECT_EQ(lethal, 81) << "lattice points with x^2 + y^2 <= 25";
}

// The documented rule, by brute force over every source.
GridArray<float> reference(const GridArray<float>& in, const InflationParams& p) {
  const double r = p.robot_radius_m / p.resolution_m;
  const double outer = (p.robot_radius_m + p.decay_distance_m) / p.resolution_m;
  GridArray<float> out = in;
  for (int y = 0; y < in.rows(); ++y) {
    for (int x = 0; x < in.cols(); ++x) {
      double d_l = std::numeric_limits<double>::infinity(), d_o = d_l;
      for (int sy = 0; sy < in.rows(); ++sy) {
        for (int sx = 0; sx < in.cols(); ++sx) {
          const float c = in(sy, sx);
          const double d = std::hypot(sx - x, sy - y);
          if (!(c < kLethalCost)) d_l = std::min(d_l, d);
          if (!(c < p.obstacle_min_cost)) d_o = std::min(d_o, d);
        }
      }
      float c = std::isnan(in(y, x)) ? kLethalCost : in(y, x);
      if (d_l <= r + 1e-9) {
        c = kLethalCost;
      } else if (d_o <= r + 1e-9) {
        c = std::max(c, p.inflated_cost);
      } else if (p.decay_distance_m > 0 && d_o <= outer + 1e-9) {
        c = std::max(c,
                     static_cast<float>(p.inflated_cost * std::exp(-p.decay_rate_per_m * (d_o - r) * p.resolution_m)));
      }
      out(y, x) = c;
    }
  }
  return out;
}

TEST(Inflation, RandomMapsMatchBruteForce) {
  const unsigned seed = 8128;
  OFFROAD_PRINT_SEED(seed);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  struct Case {
    double radius_m, decay_m, obstacles;
  };
  for (const Case c : {Case{0.6, 0.0, 0.01}, Case{1.0, 0.0, 0.05}, Case{0.5, 1.0, 0.02}, Case{1.3, 0.4, 0.2}}) {
    const int rows = 45, cols = 38;
    GridArray<float> costs(rows, cols);
    for (Eigen::Index i = 0; i < costs.size(); ++i) {
      const double u = uni(rng);
      costs.data()[i] = u < c.obstacles * 0.2    ? kLethalCost
                        : u < c.obstacles * 0.25 ? std::numeric_limits<float>::quiet_NaN()
                        : u < c.obstacles        ? static_cast<float>(100.0 + 50.0 * uni(rng))
                                                 : static_cast<float>(120.0 * uni(rng) * uni(rng) * uni(rng));
    }
    InflationParams p = params(c.radius_m);
    p.decay_distance_m = c.decay_m;
    p.inflated_cost = 90.0f;
    const auto expected = reference(costs, p);
    Inflation inflation(p, cols, rows);
    inflation.apply(costs);
    for (int y = 0; y < rows; ++y) {
      for (int x = 0; x < cols; ++x) {
        if (std::isinf(expected(y, x))) {
          ASSERT_EQ(costs(y, x), kLethalCost) << y << "," << x;
        } else {
          ASSERT_NEAR(costs(y, x), expected(y, x), 1e-4f * expected(y, x))
              << "radius " << c.radius_m << " " << y << "," << x;
        }
      }
    }
  }
}

TEST(Inflation, DecayFollowsTheExponentialBeyondTheRadius) {
  const int n = 51;
  GridArray<float> costs = GridArray<float>::Zero(n, n);
  costs(25, 25) = 100.0f;
  InflationParams p = params(1.0);
  p.decay_distance_m = 2.0;
  p.decay_rate_per_m = 1.5;
  Inflation inflation(p, n, n);
  inflation.apply(costs);
  for (int x = 25; x < n; ++x) {
    const double d_m = (x - 25) * 0.2;
    const double expected = d_m <= 1.0 + 1e-9 ? 100.0 : d_m <= 3.0 + 1e-9 ? 100.0 * std::exp(-1.5 * (d_m - 1.0)) : 0.0;
    EXPECT_NEAR(costs(25, x), expected, 1e-3) << "d = " << d_m;
  }
}

TEST(Inflation, NothingToInflateLeavesCostsUnchanged) {
  GridArray<float> costs = GridArray<float>::Constant(20, 30, 3.0f);
  Inflation inflation(params(1.0), 30, 20);
  const auto stats = inflation.apply(costs);
  EXPECT_EQ(stats.obstacle_sources, 0);
  EXPECT_TRUE((costs == 3.0f).all());
}

TEST(InflationParams, ValidateNamesTheField) {
  auto expect_field = [](InflationParams p, const char* field) {
    try {
      p.validate();
      ADD_FAILURE() << "no exception for " << field;
    } catch (const offroad::InvalidParameter& e) {
      EXPECT_EQ(e.parameter(), field);
    }
  };
  InflationParams p;
  p.resolution_m = 0.0;
  expect_field(p, "resolution_m");
  p = {};
  p.robot_radius_m = -1.0;
  expect_field(p, "robot_radius_m");
  p = {};
  p.robot_radius_m = 30.0;  // 150 cells
  expect_field(p, "robot_radius_m");
  p = {};
  p.decay_distance_m = std::numeric_limits<double>::quiet_NaN();
  expect_field(p, "decay_distance_m");
  p = {};
  p.inflated_cost = kLethalCost;
  expect_field(p, "inflated_cost");
}

}  // namespace
