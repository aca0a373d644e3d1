// CostMap: user cost functions without virtual calls, the default composition, and a synthetic
// scene through the whole map-processing chain (fill, gradient, cost, inflation).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>

#include "offroad/costmap/cost_map.hpp"
#include "offroad/filters/gradient.hpp"
#include "offroad/filters/normalized_convolution.hpp"
#include "offroad_test_data.hpp"

namespace {

using offroad::CostCell;
using offroad::CostLayers;
using offroad::CostMap;
using offroad::CostMapParams;
using offroad::GridArray;
using offroad::GridGeometry;
using offroad::GridView;
using offroad::kLethalCost;

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

struct Layers {
  GridArray<float> height, certainty, slope, step;
  GridArray<std::uint8_t> obstacle;
  GridGeometry geometry;
  CostLayers views(bool with_optional = true) const {
    CostLayers l;
    l.height = GridView<const float>(height, geometry);
    l.certainty = GridView<const float>(certainty, geometry);
    l.slope = GridView<const float>(slope, geometry);
    if (with_optional) {
      l.step_height = GridView<const float>(step, geometry);
      l.obstacle = GridView<const std::uint8_t>(obstacle, geometry);
    }
    return l;
  }
};

Layers random_layers(int rows, int cols, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> uni(0.0f, 1.0f);
  Layers l;
  l.geometry = GridGeometry::centred_on(3.1, -7.4, cols, 0.2);
  l.geometry.height = rows;
  l.height.resize(rows, cols);
  l.certainty.resize(rows, cols);
  l.slope.resize(rows, cols);
  l.step.resize(rows, cols);
  l.obstacle.resize(rows, cols);
  for (Eigen::Index i = 0; i < l.height.size(); ++i) {
    const bool known = uni(rng) > 0.1f;
    l.height.data()[i] = known ? uni(rng) : kNaN;
    l.certainty.data()[i] = known ? uni(rng) : 0.0f;
    l.slope.data()[i] = known ? 0.5f * uni(rng) : kNaN;
    const float u = uni(rng);
    l.step.data()[i] = u < 0.02f ? 1.5f : u < 0.06f ? 0.7f : 0.2f * uni(rng);
    l.obstacle.data()[i] = uni(rng) < 0.01f ? 1 : 0;
  }
  return l;
}

TEST(CostMap, UserLambdaIsAppliedToEveryCell) {
  const unsigned seed = 555;
  OFFROAD_PRINT_SEED(seed);
  const Layers l = random_layers(33, 47, seed);
  CostMapParams p;
  p.inflate = false;
  auto fn = [](const CostCell& c) {
    if (c.obstacle) return std::numeric_limits<float>::quiet_NaN();  // NaN must publish as lethal
    return 2.0f * c.slope + c.certainty + (std::isnan(c.step_height_m) ? 100.0f : c.step_height_m);
  };
  auto map = offroad::make_cost_map(p, 47, 33, fn);
  const auto stats = map.update(l.views());
  long lethal = 0;
  for (int y = 0; y < 33; ++y) {
    for (int x = 0; x < 47; ++x) {
      CostCell c;
      c.height_m = l.height(y, x);
      c.certainty = l.certainty(y, x);
      c.slope = l.slope(y, x);
      c.step_height_m = l.step(y, x);
      c.obstacle = l.obstacle(y, x) != 0;
      const float expected = fn(c);
      if (std::isnan(expected)) {
        ++lethal;
        ASSERT_EQ(map.costs()(y, x), kLethalCost);
      } else if (std::isnan(c.slope)) {
        ASSERT_EQ(map.costs()(y, x), kLethalCost) << "NaN slope makes the lambda NaN";
        ++lethal;
      } else {
        ASSERT_EQ(map.costs()(y, x), expected) << y << "," << x;
      }
    }
  }
  EXPECT_EQ(stats.lethal, lethal);
  EXPECT_GT(lethal, 0);
  // Optional layers absent: step reads NaN, obstacle false.
  map.update(l.views(false));
  for (int y = 0; y < 33; ++y)
    for (int x = 0; x < 47; ++x)
      if (!std::isnan(l.slope(y, x))) {
        ASSERT_EQ(map.costs()(y, x), 2.0f * l.slope(y, x) + l.certainty(y, x) + 100.0f);
      }
  // The view carries the layers' geometry.
  const offroad::CostView view = map.view();
  EXPECT_EQ(view.geometry().origin_gx, l.geometry.origin_gx);
  EXPECT_EQ(view.geometry().origin_gy, l.geometry.origin_gy);
  EXPECT_EQ(view.width(), 47);
  EXPECT_EQ(view.height(), 33);
  EXPECT_EQ(view(5, 7), map.costs()(7, 5));
}

TEST(CostMap, DefaultIsDefaultCostThenInflation) {
  const unsigned seed = 556;
  OFFROAD_PRINT_SEED(seed);
  const Layers l = random_layers(40, 36, seed);
  CostMapParams p;
  p.inflation.robot_radius_m = 0.6;
  CostMap<> map(p, 36, 40);
  map.update(l.views());
  // Independently: the functor per cell, then Inflation.
  const offroad::DefaultCost fn;
  GridArray<float> expected(40, 36);
  for (int y = 0; y < 40; ++y) {
    for (int x = 0; x < 36; ++x) {
      CostCell c;
      c.height_m = l.height(y, x);
      c.certainty = l.certainty(y, x);
      c.slope = l.slope(y, x);
      c.step_height_m = l.step(y, x);
      c.obstacle = l.obstacle(y, x) != 0;
      expected(y, x) = fn(c);
    }
  }
  offroad::Inflation(p.inflation, 36, 40).apply(expected);
  for (int y = 0; y < 40; ++y)
    for (int x = 0; x < 36; ++x) ASSERT_EQ(map.costs()(y, x), expected(y, x)) << y << "," << x;
  EXPECT_GT((map.costs() == kLethalCost).count(), 0);
  EXPECT_GT((map.costs() == 100.0f).count(), 0);
}

// A 30 m x 20 m synthetic scene at 0.2 m: a ramp with sparse sensor holes, an unobserved strip, a
// rock (0.7 m step: an obstacle) and a wall (1.5 m step: lethal), through NC, gradient and cost.
TEST(CostMap, SyntheticSceneThroughTheWholeChain) {
  const unsigned seed = 9001;
  OFFROAD_PRINT_SEED(seed);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> uni(0.0f, 1.0f);
  const int cols = 150, rows = 100;
  const double res = 0.2, ramp = 0.1;
  GridArray<float> h(rows, cols), c(rows, cols), step = GridArray<float>::Zero(rows, cols);
  GridArray<std::uint8_t> obstacle = GridArray<std::uint8_t>::Zero(rows, cols);
  for (int y = 0; y < rows; ++y) {
    for (int x = 0; x < cols; ++x) {
      const bool unobserved = x >= 120;    // beyond sensor range
      const bool hole = uni(rng) < 0.15f;  // sparse returns
      const bool known = !unobserved && !hole;
      h(y, x) = known ? static_cast<float>(ramp * (x + 0.5) * res) : kNaN;
      c(y, x) = known ? 1.0f : 0.0f;
      step(y, x) = known ? 0.05f : kNaN;
    }
  }
  auto put = [&](int y, int x, float s) {
    h(y, x) = static_cast<float>(ramp * (x + 0.5) * res) + 0.5f * s;
    c(y, x) = 1.0f;
    step(y, x) = s;
    obstacle(y, x) = s > 0.5f ? 1 : 0;
  };
  for (int y = 50; y < 52; ++y)
    for (int x = 30; x < 32; ++x) put(y, x, 0.7f);  // rock
  for (int x = 60; x < 90; ++x) put(20, x, 1.5f);   // wall

  offroad::NormalizedConvolution<float> nc(offroad::NormalizedConvolutionParams{}, cols, rows);
  GridArray<float> hf, cf;
  nc.apply(h, c, hf, cf);
  offroad::Gradient<float> grad(offroad::GradientParams{res}, cols, rows);
  GridArray<float> slope, gx, gy;
  grad.compute(hf, slope, gx, gy);
  CostMapParams p;
  p.inflation.resolution_m = res;
  p.inflation.robot_radius_m = 0.6;  // 3 cells
  CostMap<> map(p, cols, rows);
  const auto g = GridGeometry::centred_on(100.0, 50.0, cols, res);
  GridGeometry geometry = g;
  geometry.height = rows;
  CostLayers layers;
  layers.height = GridView<const float>(hf, geometry);
  layers.certainty = GridView<const float>(cf, geometry);
  layers.slope = GridView<const float>(slope, geometry);
  layers.step_height = GridView<const float>(step, geometry);
  layers.obstacle = GridView<const std::uint8_t>(obstacle, geometry);
  map.update(layers);
  const auto& cost = map.costs();
  const offroad::DefaultCostParams dp;

  auto dist_to = [](int y, int x, int y0, int y1, int x0, int x1) {  // to a rectangle of cells
    const int dx = x < x0 ? x0 - x : x > x1 ? x - x1 : 0;
    const int dy = y < y0 ? y0 - y : y > y1 ? y - y1 : 0;
    return std::hypot(dx, dy);
  };
  long ramp_cells = 0;
  for (int y = 0; y < rows; ++y) {
    for (int x = 0; x < cols; ++x) {
      const double d_wall = dist_to(y, x, 20, 20, 60, 89);
      const double d_rock = dist_to(y, x, 50, 51, 30, 31);
      // Supported region: every sparse hole is filled, and the edge of the unobserved strip
      // (except at the grid's corners, where half the kernel is outside the grid).
      if (x < 120 || (x == 120 && y > 2 && y < rows - 3)) {
        ASSERT_FALSE(std::isnan(hf(y, x))) << y << "," << x;
        ASSERT_GT(cf(y, x), 0.0f);
      }
      if (x >= 124) {
        ASSERT_TRUE(std::isnan(hf(y, x))) << "filling is bounded";
      }
      if (d_wall <= 3.0) {
        ASSERT_EQ(cost(y, x), kLethalCost) << "wall and its inflation are lethal " << y << "," << x;
        continue;
      }
      ASSERT_LT(cost(y, x), kLethalCost) << "only the wall is lethal " << y << "," << x;
      if (d_rock <= 3.0) {
        ASSERT_GE(cost(y, x), dp.obstacle_cost) << "rock inflated " << y << "," << x;
        continue;
      }
      if (x >= 124 && x < cols - 1) {
        ASSERT_EQ(cost(y, x), dp.unknown_cost) << y << "," << x;
        continue;
      }
      ASSERT_LT(cost(y, x), dp.obstacle_cost) << y << "," << x;
      // Plain ramp, observed, with its four neighbours observed and away from obstacle slopes: the
      // terrain cost of a 0.1 m/m slope with full certainty.
      const bool clean = std::isfinite(h(y, x)) && x > 0 && x < 119 && y > 0 && y < rows - 1 &&
                         std::isfinite(h(y, x - 1)) && std::isfinite(h(y, x + 1)) && std::isfinite(h(y - 1, x)) &&
                         std::isfinite(h(y + 1, x)) && d_wall > 5 && d_rock > 5;
      if (clean) {
        ++ramp_cells;
        ASSERT_NEAR(cost(y, x), dp.slope_weight * ramp, 1e-3) << y << "," << x;
      }
      // A filled hole pays for its uncertainty: its filled certainty is below 1.
      if (!std::isfinite(h(y, x)) && x < 118 && d_wall > 5 && d_rock > 5) {
        ASSERT_NEAR(cost(y, x) - dp.slope_weight * slope(y, x), dp.uncertainty_weight * (1.0f - cf(y, x)), 1e-4f);
        ASSERT_GT(cost(y, x) - dp.slope_weight * static_cast<float>(slope(y, x)), 0.0f);
      }
    }
  }
  EXPECT_GT(ramp_cells, 4000);
  // The rock itself costs the obstacle cost: crossable, not lethal.
  EXPECT_EQ(cost(50, 30), dp.obstacle_cost);
}

// update(layers, region) equals update(layers) bit for bit (costs and stats) when the layers are
// unknown outside the region, over a sequence of regions that move, grow, shrink and vanish; with
// and without decay, and with a lethal unknown cost (which falls back to the whole grid).
TEST(CostMap, RegionUpdateEqualsWholeGrid) {
  const unsigned seed = 4711;
  OFFROAD_PRINT_SEED(seed);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> uni(0.0f, 1.0f);
  const int w = 97, h = 81;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int variant = 0; variant < 3; ++variant) {
    CostMapParams cp;
    cp.inflation.resolution_m = 0.2;
    cp.inflation.robot_radius_m = 0.6;
    if (variant == 1) cp.inflation.decay_distance_m = 0.8;
    offroad::DefaultCostParams dp;
    if (variant == 2) dp.unknown_cost = kLethalCost;
    CostMap<> part(cp, w, h, offroad::DefaultCost(dp));
    CostMap<> whole(cp, w, h, offroad::DefaultCost(dp));
    EXPECT_EQ(part.unknown_cost(), dp.unknown_cost);
    for (const offroad::CellRect r :
         {offroad::CellRect{10, 10, 50, 40}, offroad::CellRect{14, 12, 70, 44}, offroad::CellRect{60, 50, 97, 81},
          offroad::CellRect{0, 0, 3, 2}, offroad::CellRect{}, offroad::CellRect{20, 5, 90, 75}}) {
      GridArray<float> height = GridArray<float>::Constant(h, w, nan), certainty = GridArray<float>::Zero(h, w);
      GridArray<float> slope = height, step = height;
      GridArray<std::uint8_t> obstacle = GridArray<std::uint8_t>::Zero(h, w);
      for (int y = r.y0; y < r.y1; ++y) {
        for (int x = r.x0; x < r.x1; ++x) {
          if (uni(rng) < 0.2f) continue;  // unknown cells inside the region too
          height(y, x) = uni(rng);
          certainty(y, x) = uni(rng);
          slope(y, x) = 0.5f * uni(rng);
          const float u = uni(rng);
          step(y, x) = u < 0.01f ? 1.5f : u < 0.03f ? 0.7f : 0.1f * u;  // lethal, obstacle, plain
          obstacle(y, x) = static_cast<std::uint8_t>(uni(rng) < 0.01f);
        }
      }
      GridGeometry g;
      g.width = w;
      g.height = h;
      g.resolution_m = 0.2;
      CostLayers layers;
      layers.height = GridView<const float>(height, g);
      layers.certainty = GridView<const float>(certainty, g);
      layers.slope = GridView<const float>(slope, g);
      layers.step_height = GridView<const float>(step, g);
      layers.obstacle = GridView<const std::uint8_t>(obstacle, g);
      const offroad::CostMapStats a = part.update(layers, r);
      const offroad::CostMapStats b = whole.update(layers);
      EXPECT_EQ(a.lethal, b.lethal) << variant;
      EXPECT_EQ(a.inflation.obstacle_sources, b.inflation.obstacle_sources) << variant;
      EXPECT_EQ(a.inflation.lethal_sources, b.inflation.lethal_sources) << variant;
      EXPECT_EQ(a.inflation.lethal, b.inflation.lethal) << variant;
      ASSERT_EQ(std::memcmp(part.costs().data(), whole.costs().data(), sizeof(float) * w * h), 0)
          << "variant " << variant << ", region " << r.x0 << "," << r.y0 << " - " << r.x1 << "," << r.y1;
      if (r.cells() > 100 && variant < 2) {
        EXPECT_GT(b.lethal, 0) << "the region must hold lethal cells";
      }
    }
  }
}

}  // namespace
