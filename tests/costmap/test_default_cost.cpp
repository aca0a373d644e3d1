// The default cost function, case by case against its documented formula.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "offroad/costmap/default_cost.hpp"

namespace {

using offroad::CostCell;
using offroad::DefaultCost;
using offroad::DefaultCostParams;

CostCell cell(float slope, float certainty, float step = std::numeric_limits<float>::quiet_NaN(),
              bool obstacle = false) {
  CostCell c;
  c.height_m = 1.0f;
  c.certainty = certainty;
  c.slope = slope;
  c.step_height_m = step;
  c.obstacle = obstacle;
  return c;
}

TEST(DefaultCost, TerrainIsWeightedSlopePlusUncertainty) {
  DefaultCostParams p;
  p.slope_weight = 4.0f;
  p.uncertainty_weight = 3.0f;
  const DefaultCost cost(p);
  EXPECT_FLOAT_EQ(cost(cell(0.0f, 1.0f)), 0.0f);
  EXPECT_FLOAT_EQ(cost(cell(0.25f, 1.0f)), 1.0f);
  EXPECT_FLOAT_EQ(cost(cell(0.25f, 0.5f)), 1.0f + 1.5f);
  EXPECT_FLOAT_EQ(cost(cell(0.0f, 0.0f)), 3.0f);
  EXPECT_FLOAT_EQ(cost(cell(0.0f, 1.7f)), 0.0f) << "certainty clamped to 1";
  EXPECT_FLOAT_EQ(cost(cell(0.0f, -1.0f)), 3.0f) << "certainty clamped to 0";
  EXPECT_FLOAT_EQ(cost(cell(0.0f, std::numeric_limits<float>::quiet_NaN())), 3.0f) << "NaN certainty = 0";
  EXPECT_FLOAT_EQ(cost(cell(0.1f, 1.0f, 0.3f)), 0.4f) << "a step below the obstacle threshold is terrain";
}

TEST(DefaultCost, ObstaclesAreExpensiveButFiniteOnlyLethalStepsForbid) {
  DefaultCostParams p;
  p.obstacle_cost = 250.0f;
  p.obstacle_step_height_m = 0.5f;
  p.lethal_step_height_m = 1.2f;
  const DefaultCost cost(p);
  EXPECT_FLOAT_EQ(cost(cell(0.1f, 1.0f, 0.51f)), 250.0f);
  EXPECT_FLOAT_EQ(cost(cell(0.1f, 1.0f, 1.2f)), 250.0f) << "at the lethal height: still crossable";
  EXPECT_FLOAT_EQ(cost(cell(0.1f, 1.0f, 0.0f, true)), 250.0f) << "flagged by the mapping layer";
  EXPECT_TRUE(offroad::is_lethal(cost(cell(0.1f, 1.0f, 1.21f))));
  EXPECT_EQ(cost(cell(0.1f, 1.0f, 1.21f, true)), offroad::kLethalCost);
  p.lethal_step_height_m = std::numeric_limits<float>::infinity();
  EXPECT_FLOAT_EQ(DefaultCost(p)(cell(0.1f, 1.0f, 30.0f)), 250.0f) << "+inf never forbids";
}

TEST(DefaultCost, UnknownCellsGetTheConfiguredCost) {
  DefaultCostParams p;
  p.unknown_cost = 7.5f;
  const DefaultCost cost(p);
  CostCell c = cell(std::numeric_limits<float>::quiet_NaN(), 0.0f);
  EXPECT_FLOAT_EQ(cost(c), 7.5f);
  c = cell(0.1f, 0.0f);
  c.height_m = std::numeric_limits<float>::quiet_NaN();
  EXPECT_FLOAT_EQ(cost(c), 7.5f);
  c.obstacle = true;
  EXPECT_FLOAT_EQ(cost(c), p.obstacle_cost) << "an obstacle stays an obstacle";
  p.unknown_cost = offroad::kLethalCost;
  EXPECT_EQ(DefaultCost(p)(cell(std::numeric_limits<float>::quiet_NaN(), 0.0f)), offroad::kLethalCost);
}

TEST(DefaultCostParams, ValidateNamesTheField) {
  auto expect_field = [](DefaultCostParams p, const char* field) {
    try {
      p.validate();
      ADD_FAILURE() << "no exception for " << field;
    } catch (const offroad::InvalidParameter& e) {
      EXPECT_EQ(e.parameter(), field);
    }
  };
  DefaultCostParams p;
  p.slope_weight = -1.0f;
  expect_field(p, "slope_weight");
  p = {};
  p.obstacle_cost = offroad::kLethalCost;
  expect_field(p, "obstacle_cost");
  p = {};
  p.lethal_step_height_m = 0.2f;
  expect_field(p, "lethal_step_height_m");
  p = {};
  p.unknown_cost = std::numeric_limits<float>::quiet_NaN();
  expect_field(p, "unknown_cost");
  p = {};
  p.uncertainty_weight = std::numeric_limits<float>::quiet_NaN();
  expect_field(p, "uncertainty_weight");
}

}  // namespace
