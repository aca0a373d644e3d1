// Pipeline<Mapper> on a hand-made cost map: rate scheduling, on-demand re-planning, goal
// projection, arrival, the safe stop when no trajectory is feasible, and the frames: a GPS
// correction moves the goal in the odometry frame and the map in the world frame.
#include <gtest/gtest.h>

#include <Eigen/Core>

#include <cmath>
#include <vector>

#include "fake_mapper.hpp"
#include "offroad/compose/pipeline.hpp"
#include "offroad/core/error.hpp"
#include "offroad/core/grid_geometry.hpp"
#include "offroad/core/grid_view.hpp"
#include "offroad/core/pose2.hpp"

namespace {

using offroad::GridArray;
using offroad::GridGeometry;
using offroad::Pipeline;
using offroad::PipelineParams;
using offroad::PipelineStatus;

using offroad::testing::FakeMapper;

using TestPipeline = Pipeline<FakeMapper>;
const std::vector<Eigen::Vector3f> kNoPoints;

void start_at(TestPipeline& p, double x, double y, double yaw) {
  offroad::PlanarModel::State x0;
  x0 << x, y, yaw, 0.0, 0.0;
  p.fusion().reset(0.0, x0, offroad::PlanarModel::Covariance::Identity() * 0.01);
}

TEST(Pipeline, WaitsForGoalAndMapWithZeroCommand) {
  TestPipeline p;
  start_at(p, 0.0, 0.0, 0.0);
  auto cmd = p.step(0.0);
  EXPECT_EQ(cmd.status, PipelineStatus::kNoGoal);
  EXPECT_EQ(cmd.speed_mps, 0.0);
  p.set_goal({10.0, 0.0});
  cmd = p.step(0.0);
  EXPECT_EQ(cmd.status, PipelineStatus::kWaitingForMap);
  EXPECT_EQ(cmd.speed_mps, 0.0);
  EXPECT_EQ(cmd.yaw_rate_radps, 0.0);
}

TEST(Pipeline, ScansBeforeTheFilterIsInitialisedAreSkipped) {
  TestPipeline p;
  EXPECT_FALSE(p.add_scan(0.0, kNoPoints));
  EXPECT_EQ(p.telemetry().counters.scans_skipped, 1u);
  EXPECT_EQ(p.mapper().updates, 0);
}

TEST(Pipeline, RunsEachStageAtItsRate) {
  PipelineParams params;  // 10 / 5 / 30 / 30 Hz
  TestPipeline p(params);
  start_at(p, 0.0, 0.0, 0.0);
  p.set_goal({15.0, 0.0});
  // Scans offered at 20 Hz (half must be skipped), step() at 30 Hz, for 3 s.
  int plans = 0, samples = 0, steps = 0;
  for (int k = 0; k < 90; ++k) {
    const double t = k / 30.0;
    if (k % 3 == 0) p.add_scan(t, kNoPoints);
    if (k % 3 == 1 || k % 3 == 2) p.add_scan(t, kNoPoints);  // the extra 20 Hz scans (too soon)
    const auto cmd = p.step(t);
    ++steps;
    plans += cmd.planned ? 1 : 0;
    samples += cmd.sampled ? 1 : 0;
    EXPECT_EQ(cmd.status, PipelineStatus::kDriving) << "t=" << t;
  }
  EXPECT_EQ(p.telemetry().counters.scans_mapped, 30u);  // 10 Hz over 3 s
  EXPECT_EQ(p.mapper().updates, 30);
  EXPECT_EQ(plans, 15);    // 5 Hz over 3 s
  EXPECT_EQ(samples, 90);  // 30 Hz: every step
  EXPECT_EQ(p.telemetry().counters.controls, 90u);
  EXPECT_EQ(p.telemetry().counters.replans_on_demand, 0u);
}

TEST(Pipeline, SlowerSamplerRateSkipsSteps) {
  PipelineParams params;
  params.sampler_rate_hz = 10.0;
  params.control_rate_hz = 30.0;
  TestPipeline p(params);
  start_at(p, 0.0, 0.0, 0.0);
  p.set_goal({15.0, 0.0});
  p.add_scan(0.0, kNoPoints);
  int samples = 0;
  for (int k = 0; k < 60; ++k) samples += p.step(k / 30.0).sampled ? 1 : 0;
  EXPECT_EQ(samples, 20);
  // Between samples the tracker keeps following the same reference (it started at a sample time).
  EXPECT_NEAR(std::fmod(p.telemetry().reference_start_s * 10.0, 1.0), 0.0, 1e-6);
}

TEST(Pipeline, ReplansAtOnceWhenTheMapPutsALethalCellOnThePath) {
  TestPipeline p;
  start_at(p, 0.0, 0.0, 0.0);
  p.set_goal({15.0, 0.0});
  p.add_scan(0.0, kNoPoints);
  ASSERT_TRUE(p.step(0.0).planned);
  ASSERT_TRUE(p.path().valid);
  const auto first = p.path().result.points;
  // The straight path runs along y = 0.1 (cell centres). Block it 5 m ahead with a wall.
  for (double y = -1.0; y <= 1.0; y += 0.2) p.mapper().set_world(5.0, y, offroad::kLethalCost);
  EXPECT_FALSE(p.step(1.0 / 30.0).planned);  // not due yet, and the map has not been re-read
  p.add_scan(0.1, kNoPoints);                // the new map invalidates the path
  const auto cmd = p.step(0.1);
  EXPECT_TRUE(cmd.planned);
  EXPECT_EQ(p.telemetry().counters.replans_on_demand, 1u);
  // The new path avoids the wall.
  for (const auto& q : p.path().result.points) {
    const Eigen::Vector2i c = p.mapper().geometry.cell_of(q.x(), q.y());
    EXPECT_FALSE(offroad::is_lethal(p.mapper().cost(c.y(), c.x())));
  }
  // ... while the first one crossed it (so the re-plan was needed).
  bool crossed = false;
  for (const auto& q : first) {
    const Eigen::Vector2i c = p.mapper().geometry.cell_of(q.x(), q.y());
    crossed = crossed || offroad::is_lethal(p.mapper().cost(c.y(), c.x()));
  }
  EXPECT_TRUE(crossed);
}

TEST(Pipeline, KeepsAStillValidPathUnlessTheNewOneIsMuchCheaper) {
  // A block between the vehicle and the goal: two mirror-image ways round it. Make the chosen side
  // a little dearer (the other is ~8 % cheaper: kept, hysteresis 15 %), then much dearer (switch).
  TestPipeline p;
  start_at(p, 0.0, 0.0, 0.0);
  p.set_goal({10.0, 0.0});
  FakeMapper& m = p.mapper();
  for (int iy = 0; iy < m.geometry.height; ++iy) {
    for (int ix = 0; ix < m.geometry.width; ++ix) {
      const Eigen::Vector2d c = m.geometry.cell_center(ix, iy);
      if (c.x() > 4.0 && c.x() < 6.0 && std::abs(c.y()) < 1.5) m.cost(iy, ix) = offroad::kLethalCost;
    }
  }
  p.add_scan(0.0, kNoPoints);
  ASSERT_TRUE(p.step(0.0).planned);
  double side = 0.0;
  for (const auto& q : p.path().result.points) side += q.y();
  ASSERT_NE(side, 0.0);
  const auto set_side_cost = [&](float cost) {
    for (int iy = 0; iy < m.geometry.height; ++iy) {
      for (int ix = 0; ix < m.geometry.width; ++ix) {
        const Eigen::Vector2d c = m.geometry.cell_center(ix, iy);
        if (!offroad::is_lethal(m.cost(iy, ix)) && c.y() * side > 0.0 && std::abs(c.y()) >= 0.5) m.cost(iy, ix) = cost;
      }
    }
  };
  const auto path_side = [&] {
    double s = 0.0;
    for (const auto& q : p.path().result.points) s += q.y();
    return s;
  };
  set_side_cost(0.25f);  // old way ~ +10 % over the other: keep it
  p.add_scan(0.1, kNoPoints);
  ASSERT_TRUE(p.step(0.2).planned);  // the periodic 5 Hz re-plan
  EXPECT_EQ(p.telemetry().counters.plans_kept, 1u);
  EXPECT_GT(path_side() * side, 0.0);
  set_side_cost(2.0f);  // old way ~ 2.5x the other: switch
  p.add_scan(0.3, kNoPoints);
  ASSERT_TRUE(p.step(0.4).planned);
  EXPECT_EQ(p.telemetry().counters.plans_kept, 1u);
  EXPECT_LT(path_side() * side, 0.0);
}

TEST(Pipeline, ProjectsAFarGoalOntoTheMap) {
  TestPipeline p;
  start_at(p, 0.0, 0.0, 0.0);
  const Eigen::Vector2d goal(1000.0, 1000.0);  // far outside the 40 m map
  p.set_goal(goal);
  p.add_scan(0.0, kNoPoints);
  const auto cmd = p.step(0.0);
  EXPECT_EQ(cmd.status, PipelineStatus::kDriving);
  ASSERT_TRUE(p.path().valid);
  EXPECT_TRUE(p.path().result.goal_projected);
  EXPECT_EQ(p.path().result.status, offroad::AStarStatus::kReached);
  // The path ends at the map's corner cell towards the goal (the clamp of the goal into the map).
  const GridGeometry& g = p.mapper().geometry;
  EXPECT_EQ(p.path().result.end_cell, Eigen::Vector2i(g.width - 1, g.height - 1));
  // And the vehicle turns towards it (left, the goal is at +45 degrees).
  EXPECT_GT(cmd.yaw_rate_radps, 0.0);
}

TEST(Pipeline, ArrivesWithinTheTolerance) {
  PipelineParams params;
  params.goal_tolerance_m = 1.5;
  TestPipeline p(params);
  start_at(p, 2.0, 3.0, 0.0);
  p.set_goal({3.0, 4.0});  // 1.41 m away
  p.add_scan(0.0, kNoPoints);
  const auto cmd = p.step(0.0);
  EXPECT_EQ(cmd.status, PipelineStatus::kArrived);
  EXPECT_EQ(cmd.speed_mps, 0.0);
  EXPECT_EQ(cmd.yaw_rate_radps, 0.0);
  p.set_goal({3.6, 4.0});  // 1.89 m: not yet
  EXPECT_EQ(p.step(0.1).status, PipelineStatus::kDriving);
}

TEST(Pipeline, StopsWhenEveryTrajectoryIsLethal) {
  TestPipeline p;
  start_at(p, 0.0, 0.0, 0.0);
  p.set_goal({15.0, 0.0});
  // Lethal everywhere but a 0.4 m disc around the vehicle: A* finds only a path to the closest
  // free cell, and every trajectory leaves the disc, even the slowest (0.5 m/s for 3 s, 0.5 m
  // turning radius: a 1 m circle). (A 1.2 m disc would hold the slowest circles: no stop then.)
  FakeMapper& m = p.mapper();
  for (int iy = 0; iy < m.geometry.height; ++iy) {
    for (int ix = 0; ix < m.geometry.width; ++ix) {
      if (m.geometry.cell_center(ix, iy).norm() > 0.4) m.cost(iy, ix) = offroad::kLethalCost;
    }
  }
  p.add_scan(0.0, kNoPoints);
  const auto cmd = p.step(0.0);
  EXPECT_EQ(cmd.status, PipelineStatus::kStopped);
  EXPECT_EQ(cmd.speed_mps, 0.0);
  EXPECT_EQ(cmd.yaw_rate_radps, 0.0);
  EXPECT_FALSE(p.telemetry().reference_valid);
  EXPECT_EQ(p.telemetry().counters.samples_infeasible, 1u);
  EXPECT_EQ(p.sampler().speed_mps(), p.params().sampler.min_speed_mps);  // the last attempt was the slowest
  // Nothing lethal and the vehicle drives again.
  m.cost.setConstant(0.1f);
  p.add_scan(0.1, kNoPoints);
  EXPECT_EQ(p.step(0.1).status, PipelineStatus::kDriving);
}

TEST(Pipeline, FallsBackToTheSlowestTurnsInATightPocket) {
  // A free disc of 1.2 m: the sampler's own advice (from the straight-ahead free length, ~1.1 m)
  // is to stop, but at the slowest speed a 0.5 m-radius circle fits, and the pipeline takes it.
  TestPipeline p;
  start_at(p, 0.0, 0.0, 0.0);
  p.set_goal({15.0, 0.0});
  FakeMapper& m = p.mapper();
  for (int iy = 0; iy < m.geometry.height; ++iy) {
    for (int ix = 0; ix < m.geometry.width; ++ix) {
      if (m.geometry.cell_center(ix, iy).norm() > 1.2) m.cost(iy, ix) = offroad::kLethalCost;
    }
  }
  p.add_scan(0.0, kNoPoints);
  const auto cmd = p.step(0.0);
  EXPECT_EQ(cmd.status, PipelineStatus::kSlowed);
  EXPECT_EQ(p.sampler().speed_mps(), p.params().sampler.min_speed_mps);
  ASSERT_TRUE(p.telemetry().reference_valid);
  for (const auto& pose : p.telemetry().reference) {  // every reference pose lies in a free cell of the pocket
    const Eigen::Vector2i c = m.geometry.cell_of(pose.x, pose.y);
    EXPECT_FALSE(offroad::is_lethal(m.cost(c.y(), c.x()))) << pose.x << ", " << pose.y;
  }
}

TEST(Pipeline, SlowsDownWhenOnlyShortTrajectoriesAreFree) {
  // A wall 3.5 m ahead inside a lethal ring of radius 4.5 m: at 3 m/s every 9 m trajectory (even
  // the tightest loop, 3 m radius) hits something; at the sampler's suggested speed they fit.
  FakeMapper m;
  for (int iy = 0; iy < m.geometry.height; ++iy) {
    for (int ix = 0; ix < m.geometry.width; ++ix) {
      const Eigen::Vector2d c = m.geometry.cell_center(ix, iy);
      if (std::abs(c.x() - 3.5) < 0.3 || c.norm() > 4.5) m.cost(iy, ix) = offroad::kLethalCost;
    }
  }
  PipelineParams params;
  params.slow_at_goal = false;  // isolate the slow-down rule
  TestPipeline q(params, m);
  start_at(q, 0.0, 0.0, 0.0);
  q.set_goal({2.5, 0.0});
  q.add_scan(0.0, kNoPoints);
  const auto cmd = q.step(0.0);
  EXPECT_EQ(cmd.status, PipelineStatus::kSlowed);
  EXPECT_LT(q.sampler().speed_mps(), 1.5);
  EXPECT_GT(cmd.speed_mps, 0.0);
  EXPECT_EQ(q.telemetry().counters.samples_slowed, 1u);
  ASSERT_TRUE(q.telemetry().reference_valid);
  for (const auto& pose : q.telemetry().reference)
    EXPECT_LT(pose.x, 3.2);  // the followed trajectory stops short of the wall
}

TEST(Pipeline, PurePursuitFollowsThePath) {
  PipelineParams params;
  params.controller = offroad::PipelineController::kPurePursuit;
  TestPipeline p(params);
  start_at(p, 0.0, 0.0, 0.0);
  p.set_goal({0.0, 15.0});  // to the left
  p.add_scan(0.0, kNoPoints);
  const auto cmd = p.step(0.0);
  EXPECT_EQ(cmd.status, PipelineStatus::kDriving);
  EXPECT_DOUBLE_EQ(cmd.speed_mps, params.speed_mps);
  // Target 13.5 m (T * V_max) up the straight path along x = 0.1: omega = v * 2 y / d^2.
  const double lookahead = params.sampler.effective_lookahead_m();
  EXPECT_NEAR(cmd.yaw_rate_radps, params.speed_mps * 2.0 * lookahead / (lookahead * lookahead), 0.01);
  EXPECT_FALSE(cmd.sampled);
}

TEST(Pipeline, PlacesTheScanWithTheEstimatedPoseAndTheMount) {
  PipelineParams params;
  params.base_from_sensor.translation() = Eigen::Vector3d(0.3, 0.0, 1.08);
  TestPipeline p(params);
  start_at(p, 5.0, -2.0, 0.5 * offroad::kPi<double>);
  p.add_scan(0.0, kNoPoints, 0.25);
  const Eigen::Vector3f t = p.mapper().last_pose.translation();
  EXPECT_NEAR(t.x(), 5.0f, 1e-5f);  // 0.3 m forward = +y when facing +y
  EXPECT_NEAR(t.y(), -1.7f, 1e-5f);
  EXPECT_NEAR(t.z(), 1.33f, 1e-5f);
}

/// Drives the estimate straight along +x at 1 m/s from (0, 0) (odometry only, a large initial
/// position variance), one scan and step per 1/30 s, with a GPS fix 0.5 m to the left at t = 1 s;
/// returns the pipeline after t = 1.5 s.
void drive_with_a_gps_correction(TestPipeline& p) {
  offroad::PlanarModel::State x0;
  x0 << 0.0, 0.0, 0.0, 1.0, 0.0;
  offroad::PlanarModel::Covariance p0 = offroad::PlanarModel::Covariance::Identity() * 1e-4;
  p0(0, 0) = p0(1, 1) = 1.0;
  p.fusion().reset(0.0, x0, p0);
  p.set_goal({15.0, 0.0});
  for (int k = 0; k <= 45; ++k) {
    const double t = k / 30.0;
    p.fusion().add_odometry(t, 1.0, 0.0, Eigen::Matrix2d::Identity() * 1e-6);
    if (k == 30) p.fusion().add_gps(t, Eigen::Vector2d(1.0, 0.5), Eigen::Matrix2d::Identity() * 1e-4);
    p.add_scan(t, kNoPoints);
    p.step(t);
  }
}

TEST(Pipeline, AGpsCorrectionMovesTheGoalNotTheMap) {
  // map_frame = kOdometry; no hysteresis, so that the last plan's path is the one taken (with it,
  // the old path to within 2 m of the same end is kept while it is not 15 % dearer).
  PipelineParams params;
  params.replan_hysteresis = 0.0;
  TestPipeline p(params);
  drive_with_a_gps_correction(p);
  // The world estimate took the fix (about 0.5 m to the left) ...
  const double jump = p.telemetry().world_pose.y;
  ASSERT_GT(jump, 0.45);
  EXPECT_NEAR(p.telemetry().world_pose.x, 1.5, 0.02);
  // ... the map's frame did not: the scans and the vehicle stay on the line y = 0 they were on ...
  EXPECT_NEAR(p.telemetry().pose.x, 1.5, 1e-6);
  EXPECT_NEAR(p.telemetry().pose.y, 0.0, 1e-6);
  EXPECT_NEAR(p.mapper().last_pose.translation().y(), 0.0f, 1e-5f);
  EXPECT_NEAR(p.mapper().last_pose.translation().x(), 1.5f, 1e-5f);
  // ... and the goal moved by the correction instead, where A* now plans to.
  const Eigen::Vector2d world_of_vehicle =
      offroad::transform_point(p.telemetry().world_from_local, {p.telemetry().pose.x, p.telemetry().pose.y});
  EXPECT_NEAR(world_of_vehicle.x(), p.telemetry().world_pose.x, 1e-9);
  EXPECT_NEAR(world_of_vehicle.y(), p.telemetry().world_pose.y, 1e-9);
  EXPECT_NEAR(p.telemetry().local_goal.y(), -jump, 0.02);
  EXPECT_EQ(*p.goal(), Eigen::Vector2d(15.0, 0.0));  // the goal the caller gave stays as given
  ASSERT_TRUE(p.path().valid);
  EXPECT_LT((p.path().result.points.back() - p.telemetry().local_goal).norm(), 0.2);  // the goal's cell centre
}

TEST(Pipeline, InTheWorldFrameAGpsCorrectionMovesTheMap) {
  PipelineParams params;
  params.map_frame = offroad::PipelineMapFrame::kWorld;
  TestPipeline p(params);
  drive_with_a_gps_correction(p);
  const double jump = p.telemetry().world_pose.y;
  ASSERT_GT(jump, 0.45);
  EXPECT_EQ(p.telemetry().pose.y, jump);                                                 // the map's frame is the world
  EXPECT_NEAR(p.mapper().last_pose.translation().y(), static_cast<float>(jump), 1e-5f);  // the scan jumped
  EXPECT_EQ(p.telemetry().local_goal, Eigen::Vector2d(15.0, 0.0));
  EXPECT_EQ(p.telemetry().world_from_local.x, 0.0);
  EXPECT_EQ(p.telemetry().world_from_local.y, 0.0);
  EXPECT_EQ(p.telemetry().world_from_local.yaw, 0.0);
}

TEST(Pipeline, ClearAnchorsTheOdometryFrameOnTheWorldEstimateAgain) {
  TestPipeline p;
  drive_with_a_gps_correction(p);
  ASSERT_GT(p.telemetry().world_from_local.y, 0.45);
  p.clear();
  p.add_scan(1.6, kNoPoints);
  p.step(1.6);
  EXPECT_NEAR(p.telemetry().pose.y, p.telemetry().world_pose.y, 1e-12);
  EXPECT_NEAR(p.telemetry().world_from_local.y, 0.0, 1e-12);
  EXPECT_NEAR((p.telemetry().local_goal - Eigen::Vector2d(15.0, 0.0)).norm(), 0.0, 1e-9);
}

TEST(Pipeline, ValidateNamesTheField) {
  PipelineParams params;
  params.astar_rate_hz = 0.0;
  try {
    TestPipeline p(params);
    FAIL() << "no throw";
  } catch (const offroad::InvalidParameter& e) {
    EXPECT_NE(std::string(e.what()).find("astar_rate_hz"), std::string::npos);
  }
  params = PipelineParams();
  params.speed_mps = 9.0;
  EXPECT_THROW(TestPipeline{params}, offroad::InvalidParameter);
  params = PipelineParams();
  params.goal_tolerance_m = -1.0;
  EXPECT_THROW(TestPipeline{params}, offroad::InvalidParameter);
}

}  // namespace
