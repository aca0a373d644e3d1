// The scenarios: a collision-free route exists (grid BFS on the clearance field, independent of
// how the layout was built), the corridor is two vehicle widths wide, the features each test
// needs are there (cones on the straight line, a ~50 m trail, a blocked line in the forest, a
// steep mound on the hills' line), and layouts are determined by the seed.
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <deque>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "offroad/presets/warthog_vlp32c/hardware.hpp"
#include "offroad/presets/warthog_vlp32c/simulator.hpp"
#include "offroad/sim/scenario.hpp"
#include "offroad/sim/vehicle_simulator.hpp"
#include "offroad_test_data.hpp"

namespace {

using offroad::hardware::kWarthog;
using offroad::sim::Scenario;

// 4-connected BFS over a grid of `cell` metres covering the world: a cell is free when its
// centre has clearance >= `min_clearance` and slope <= `max_slope`. True when start and goal
// cells are connected.
bool connected(const Scenario& s, double cell, double min_clearance, double max_slope) {
  const auto& w = s.world;
  const int nx = static_cast<int>((w.x_max_m() - w.x_min_m()) / cell);
  const int ny = static_cast<int>((w.y_max_m() - w.y_min_m()) / cell);
  const auto centre = [&](int ix, int iy) {
    return Eigen::Vector2d(w.x_min_m() + (ix + 0.5) * cell, w.y_min_m() + (iy + 0.5) * cell);
  };
  const auto index_of = [&](const Eigen::Vector2d& p) {
    return Eigen::Vector2i(static_cast<int>((p.x() - w.x_min_m()) / cell),
                           static_cast<int>((p.y() - w.y_min_m()) / cell));
  };
  const auto free = [&](int ix, int iy) {
    const Eigen::Vector2d p = centre(ix, iy);
    return w.clearance(p.x(), p.y(), min_clearance + 0.1) >= min_clearance &&
           w.ground_gradient(p.x(), p.y()).norm() <= max_slope;
  };
  std::vector<char> seen(static_cast<std::size_t>(nx * ny), 0);
  const Eigen::Vector2i start = index_of(Eigen::Vector2d(s.start.x, s.start.y)), goal = index_of(s.goal_m);
  if (!free(start.x(), start.y()) || !free(goal.x(), goal.y())) return false;
  std::deque<Eigen::Vector2i> open{start};
  seen[static_cast<std::size_t>(start.y() * nx + start.x())] = 1;
  while (!open.empty()) {
    const Eigen::Vector2i c = open.front();
    open.pop_front();
    if (c == goal) return true;
    const int dx[4] = {1, -1, 0, 0}, dy[4] = {0, 0, 1, -1};
    for (int k = 0; k < 4; ++k) {
      const int x = c.x() + dx[k], y = c.y() + dy[k];
      if (x < 0 || y < 0 || x >= nx || y >= ny) continue;
      auto& mark = seen[static_cast<std::size_t>(y * nx + x)];
      if (mark || !free(x, y)) continue;
      mark = 1;
      open.emplace_back(x, y);
    }
  }
  return false;
}

double route_length(const Scenario& s) {
  double length = 0.0;
  for (std::size_t i = 1; i < s.route.size(); ++i) length += (s.route[i] - s.route[i - 1]).norm();
  return length;
}

// Smallest clearance and largest slope along the straight segment start -> goal.
void straight_line(const Scenario& s, double& min_clearance, double& max_slope) {
  min_clearance = 1e9;
  max_slope = 0.0;
  const Eigen::Vector2d a(s.start.x, s.start.y);
  for (double f = 0.0; f <= 1.0; f += 0.002) {
    const Eigen::Vector2d p = a + f * (s.goal_m - a);
    min_clearance = std::min(min_clearance, s.world.clearance(p.x(), p.y(), 5.0));
    max_slope = std::max(max_slope, s.world.ground_gradient(p.x(), p.y()).norm());
  }
}

class ScenarioTest : public ::testing::TestWithParam<std::tuple<std::string, int>> {};

TEST_P(ScenarioTest, FeasibleAndShapedAsSpecified) {
  const auto [name, seed] = GetParam();
  OFFROAD_PRINT_SEED(static_cast<unsigned>(seed));
  offroad::sim::ScenarioParams params = offroad::warthog_scenario_params();
  params.seed = static_cast<std::uint64_t>(seed);
  params.terrain_resolution_m = 0.2;  // the tests need no finer ground; 4x faster to build
  const Scenario s = offroad::sim::make_scenario(name, params);
  EXPECT_EQ(s.name, name);
  EXPECT_GT(s.world.obstacles().size(), 10u);
  // Gentle ground where the robot drives: the hills scenario keeps its slopes off the route.
  const double drivable_slope = 0.3;
  // The vehicle fits: a BFS path with clearance >= footprint radius (a 0.2 m grid).
  EXPECT_TRUE(connected(s, 0.2, kWarthog.footprint_radius_m, drivable_slope)) << name << " seed " << seed;
  // A corridor two vehicle widths wide: clearance >= one width on the route itself, and a BFS
  // path with that clearance minus the grid's half-diagonal.
  EXPECT_DOUBLE_EQ(s.corridor_half_width_m, kWarthog.width_m);
  for (const auto& p : s.route) {
    ASSERT_GE(s.world.clearance(p.x(), p.y(), 5.0), kWarthog.width_m) << name << " " << p.transpose();
  }
  EXPECT_TRUE(connected(s, 0.2, kWarthog.width_m - 0.15, drivable_slope)) << name << " seed " << seed;
  // Start and goal on the route's ends, the start pose facing along it.
  EXPECT_LT((s.route.front() - Eigen::Vector2d(s.start.x, s.start.y)).norm(), 1e-9);
  EXPECT_LT((s.route.back() - s.goal_m).norm(), 1e-9);

  double line_clearance = 0.0, line_slope = 0.0;
  straight_line(s, line_clearance, line_slope);
  const double straight = (s.goal_m - Eigen::Vector2d(s.start.x, s.start.y)).norm();
  const std::string n = name;
  if (n == "cones") {
    EXPECT_NEAR(straight, 40.0, 0.5);
    EXPECT_LT(line_clearance, kWarthog.footprint_radius_m);  // cones stand on the straight line
    for (const auto& o : s.world.obstacles()) {
      EXPECT_EQ(o.kind, offroad::sim::ObstacleKind::kCone);
      EXPECT_GT(o.top_z_m() - s.world.ground_height(o.position_m.x(), o.position_m.y()), 0.5);  // above the threshold
    }
  } else if (n == "trail") {
    EXPECT_NEAR(route_length(s), 50.0, 0.5);
    // Walled: beside the trail, 4 m out, the clearance is small almost everywhere.
    int walled = 0, samples = 0;
    for (std::size_t i = 10; i + 10 < s.route.size(); i += 4) {
      const Eigen::Vector2d t = (s.route[i + 1] - s.route[i]).normalized(), nrm(-t.y(), t.x());
      for (double side : {-1.0, 1.0}) {
        const Eigen::Vector2d p = s.route[i] + side * 3.5 * nrm;
        walled += s.world.clearance(p.x(), p.y(), 5.0) < kWarthog.footprint_radius_m ? 1 : 0;
        ++samples;
      }
    }
    EXPECT_GT(walled, samples * 7 / 10) << walled << " of " << samples;
  } else if (n == "forest") {
    EXPECT_NEAR(straight, 40.0, 0.5);
    EXPECT_LT(line_clearance, 0.0);  // trunks stand on the straight line...
    // ...at many places: count the separate stretches of the line inside a trunk's footprint.
    int blocked = 0;
    bool inside = false;
    const Eigen::Vector2d a(s.start.x, s.start.y);
    for (double f = 0.0; f <= 1.0; f += 0.001) {
      const Eigen::Vector2d p = a + f * (s.goal_m - a);
      const bool now = s.world.clearance(p.x(), p.y(), 1.0) < 0.0;
      blocked += now && !inside ? 1 : 0;
      inside = now;
    }
    EXPECT_GE(blocked, 1);
    EXPECT_GT(s.world.obstacles().size(), 300u);
  } else if (n == "hills") {
    EXPECT_NEAR(straight, 40.0, 0.5);
    EXPECT_GT(line_slope, 0.5);  // > 26 deg on the straight line
    double route_slope = 0.0;
    for (const auto& p : s.route) route_slope = std::max(route_slope, s.world.ground_gradient(p.x(), p.y()).norm());
    EXPECT_LT(route_slope, 0.2);
  }
}

INSTANTIATE_TEST_SUITE_P(AllSeeds, ScenarioTest,
                         ::testing::Combine(::testing::Values(std::string("cones"), std::string("trail"),
                                                              std::string("forest"), std::string("hills")),
                                            ::testing::Range(1, 6)));

TEST(Scenario, LayoutIsDeterminedBySeed) {
  for (const auto name : offroad::sim::kScenarioNames) {
    offroad::sim::ScenarioParams p = offroad::warthog_scenario_params();
    p.terrain_resolution_m = 0.4;
    p.seed = 3;
    const auto a = offroad::sim::make_scenario(name, p), b = offroad::sim::make_scenario(name, p);
    p.seed = 4;
    const auto c = offroad::sim::make_scenario(name, p);
    ASSERT_EQ(a.world.obstacles().size(), b.world.obstacles().size()) << name;
    for (std::size_t i = 0; i < a.world.obstacles().size(); ++i) {
      EXPECT_EQ(a.world.obstacles()[i].position_m, b.world.obstacles()[i].position_m);
    }
    EXPECT_TRUE((a.world.heights() == b.world.heights()).all()) << name;
    EXPECT_FALSE((a.world.heights() == c.world.heights()).all()) << name;
    EXPECT_NE(a.world.obstacles().front().position_m, c.world.obstacles().front().position_m) << name;
  }
}

TEST(Scenario, CanopyIsSeenButNotHit) {
  offroad::sim::ScenarioParams p = offroad::warthog_scenario_params();
  p.terrain_resolution_m = 0.4;
  p.tree_canopy = true;
  const auto s = offroad::sim::make_scenario("trail", p);
  int canopies = 0;
  for (const auto& o : s.world.obstacles()) {
    if (o.kind != offroad::sim::ObstacleKind::kCanopy) continue;
    ++canopies;
    EXPECT_FALSE(o.collides);
    EXPECT_GT(o.bottom_z_m() - s.world.ground_height(o.position_m.x(), o.position_m.y()), kWarthog.height_m);
  }
  EXPECT_GT(canopies, 20);
  for (const auto& q : s.route) ASSERT_GE(s.world.clearance(q.x(), q.y(), 5.0), kWarthog.width_m);
}

TEST(Scenario, UnknownNameAndBadParametersThrow) {
  try {
    offroad::sim::make_scenario("moon", {});
    FAIL();
  } catch (const offroad::InvalidParameter& e) {
    EXPECT_EQ(e.parameter(), "scenario");
  }
  offroad::sim::ScenarioParams p = offroad::warthog_scenario_params();
  p.terrain_resolution_m = 0.0;
  EXPECT_THROW(offroad::sim::make_scenario("cones", p), offroad::InvalidParameter);
}

// The corridor depends on the vehicle and has no default: left unset it is named, for every
// layout; the Warthog preset sets one vehicle width (two in all). A world from a DEM has no
// layout and needs no corridor.
TEST(Scenario, UnsetCorridorIsRejectedByName) {
  EXPECT_EQ(offroad::warthog_scenario_params().corridor_half_width_m, kWarthog.width_m);
  for (const auto name : offroad::sim::kScenarioNames) {
    try {
      offroad::sim::make_scenario(name, offroad::sim::ScenarioParams{});
      ADD_FAILURE() << name;
    } catch (const offroad::InvalidParameter& e) {
      EXPECT_EQ(e.parameter(), "corridor_half_width_m") << name;
      EXPECT_NE(std::string(e.what()).find("unset"), std::string::npos) << e.what();
    }
  }
  EXPECT_NO_THROW(offroad::sim::make_elevation_world(offroad::GridArray<float>::Zero(3, 3), 1.0));
}

}  // namespace

namespace {

// A minimal ESRI ASCII reader for the test (the library's reader lives in io/): returns the
// grid with row 0 the southernmost, NODATA as NaN.
offroad::GridArray<float> read_asc(const std::string& path, double& cell_size) {
  std::ifstream in(path);
  std::string key;
  double value = 0.0, nodata = 0.0;
  int cols = 0, rows = 0;
  for (int i = 0; i < 6; ++i) {
    in >> key >> value;
    for (auto& c : key) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    if (key == "ncols") cols = static_cast<int>(value);
    if (key == "nrows") rows = static_cast<int>(value);
    if (key == "cellsize") cell_size = value;
    if (key == "nodata_value") nodata = value;
  }
  offroad::GridArray<float> grid(rows, cols);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      in >> value;
      grid(rows - 1 - r, c) = value == nodata ? std::numeric_limits<float>::quiet_NaN() : static_cast<float>(value);
    }
  }
  return grid;
}

TEST(Scenario, ElevationWorldFromARealDem) {
  OFFROAD_REQUIRE_DATA(path, "terrain/west_bijou_gully.asc");
  double cell = 0.0;
  const auto dem = read_asc(path.string(), cell);
  ASSERT_EQ(dem.cols(), 43);
  ASSERT_EQ(dem.rows(), 89);
  offroad::sim::ScenarioParams params;
  params.terrain_resolution_m = 0.2;
  double offset = 0.0;
  const auto world = offroad::sim::make_elevation_world(dem, cell, params, &offset);
  EXPECT_NEAR(world.x_max_m(), 42 * 3.0, 0.2);
  EXPECT_NEAR(world.y_max_m(), 88 * 3.0, 0.2);
  EXPECT_GT(offset, 1680.0);
  EXPECT_LT(offset, 1726.0);
  // At every valid sample the ground is the DEM (shifted), up to the added 3 cm roughness.
  int checked = 0;
  for (int iy = 0; iy < dem.rows(); ++iy) {
    for (int ix = 0; ix < dem.cols(); ++ix) {
      if (std::isnan(dem(iy, ix))) continue;
      EXPECT_NEAR(world.ground_height(ix * cell, iy * cell) + offset, dem(iy, ix), 0.031) << ix << " " << iy;
      ++checked;
    }
  }
  EXPECT_EQ(checked, 1088);  // the README's count of valid cells
  // The gully is steep: the README gives a 95th-percentile slope of 31.5 deg.
  double steepest = 0.0;
  for (double y = 10.0; y < 250.0; y += 1.0) {
    for (double x = 10.0; x < 120.0; x += 1.0) steepest = std::max(steepest, world.ground_gradient(x, y).norm());
  }
  EXPECT_GT(steepest, std::tan(30.0 * offroad::kPi<double> / 180.0));
  EXPECT_THROW(offroad::sim::make_elevation_world(offroad::GridArray<float>::Constant(3, 3, NAN), 1.0),
               offroad::InvalidParameter);
}

}  // namespace

namespace {

// Drives the scenario's route with a short-lookahead pure pursuit on the true pose, the
// Warthog's lag and the sampler's yaw-rate limit (1 rad/s): the layout must let a kinematically
// limited vehicle through without touching anything. Returns the smallest clearance seen, or
// -1 if the goal was not reached in time.
double drive_route(const Scenario& s, double speed, double lookahead, double max_yaw_rate) {
  offroad::sim::VehicleSimulatorParams p = offroad::warthog_vehicle_simulator_params().noiseless();
  offroad::sim::VehicleSimulator vehicle(s.world, s.start, p);
  std::size_t nearest = 0;
  for (int k = 0; k < 6000; ++k) {
    const auto& pose = vehicle.state().pose;
    const Eigen::Vector2d at(pose.x, pose.y);
    if ((at - s.goal_m).norm() < 1.0) return vehicle.min_clearance_m();
    // Advance along the route (never backwards) to the nearest point, then look ahead.
    while (nearest + 1 < s.route.size() && (s.route[nearest + 1] - at).norm() <= (s.route[nearest] - at).norm()) {
      ++nearest;
    }
    std::size_t target = nearest;
    while (target + 1 < s.route.size() && (s.route[target] - at).norm() < lookahead) ++target;
    const Eigen::Vector2d d = s.route[target] - at;
    const double alpha = offroad::wrap_angle(std::atan2(d.y(), d.x()) - pose.yaw);
    const double curvature = 2.0 * std::sin(alpha) / std::max(d.norm(), 1e-3);
    vehicle.step(speed, std::clamp(speed * curvature, -max_yaw_rate, max_yaw_rate), 0.01);
  }
  return -1.0;
}

class ScenarioDrive : public ::testing::TestWithParam<std::tuple<std::string, int>> {};

TEST_P(ScenarioDrive, RouteIsDrivableAtTestSpeedsWithoutCollision) {
  const auto [name, seed] = GetParam();
  OFFROAD_PRINT_SEED(static_cast<unsigned>(seed));
  offroad::sim::ScenarioParams params = offroad::warthog_scenario_params();
  params.seed = static_cast<std::uint64_t>(seed);
  params.terrain_resolution_m = 0.2;
  const Scenario s = offroad::sim::make_scenario(name, params);
  for (const double speed : {3.0, 4.0}) {
    const double clearance = drive_route(s, speed, 3.0, kWarthog.planning_max_yaw_rate_radps);
    EXPECT_GT(clearance, 0.0) << name << " seed " << seed << " at " << speed << " m/s";
  }
  // The straight line is not: a controller that ignores the obstacles touches one (the hills'
  // mound is a slope, not an obstacle, so it is exempt).
  if (std::string(name) != "hills") {
    Scenario straight = offroad::sim::make_scenario(name, params);
    straight.route = {Eigen::Vector2d(s.start.x, s.start.y), s.goal_m};
    straight.start.yaw = std::atan2(s.goal_m.y() - s.start.y, s.goal_m.x() - s.start.x);
    EXPECT_LE(drive_route(straight, 3.0, 3.0, kWarthog.planning_max_yaw_rate_radps), 0.0) << name;
  }
  // In the forest, pure pursuit of the clear route with the paper's lookahead T * Vmax = 13.5 m
  // cuts the bends into the trees at their inside.
  if (std::string(name) == "forest") {
    EXPECT_LE(drive_route(s, 3.0, offroad::hardware::kPaper.lookahead_m(), kWarthog.planning_max_yaw_rate_radps), 0.0)
        << "seed " << seed;
  }
}

INSTANTIATE_TEST_SUITE_P(AllSeeds, ScenarioDrive,
                         ::testing::Combine(::testing::Values(std::string("cones"), std::string("trail"),
                                                              std::string("forest"), std::string("hills")),
                                            ::testing::Range(1, 6)));

}  // namespace
