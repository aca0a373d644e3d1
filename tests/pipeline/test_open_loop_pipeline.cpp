// OpenLoopPipeline: the closed loop's planner and follower on recorded poses. The reference is
// Pipeline itself: at the same pose, on the same map, both must plan the same path and pick the
// same trajectory, bit for bit.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>
#include <string>
#include <vector>

#include "fake_mapper.hpp"
#include "offroad/compose/open_loop_pipeline.hpp"
#include "offroad/compose/pipeline.hpp"
#include "offroad/core/error.hpp"
#include "offroad/core/math.hpp"
#include "offroad/core/pose2.hpp"
#include "offroad/estimation/planar_fusion.hpp"

namespace {

using offroad::OpenLoopPipeline;
using offroad::PipelineParams;
using offroad::PipelineStatus;
using offroad::Pose2d;
using offroad::testing::FakeMapper;

const std::vector<Eigen::Vector3f> kEmptyScan;

PipelineParams world_params() {
  PipelineParams params;
  params.map_frame = offroad::PipelineMapFrame::kWorld;
  params.base_from_sensor.translation() = Eigen::Vector3d(0.3, 0.0, 1.08);
  return params;
}

/// A lethal wall across x = 6 from y = -3 to y = 3: the way to a goal behind it bends.
void add_wall(FakeMapper& mapper) {
  for (double y = -3.0; y <= 3.0; y += 0.1) mapper.set_world(6.0, y, offroad::kLethalCost);
}

TEST(OpenLoopPipeline, PlansAndSamplesAsTheClosedLoopAtTheSamePose) {
  const PipelineParams params = world_params();
  const Pose2d pose{1.0, -0.5, 0.2};
  const Eigen::Vector2d goal(15.0, 1.0);
  const double base_z = 0.25;

  offroad::Pipeline<FakeMapper> closed(params);
  add_wall(closed.mapper());
  offroad::PlanarModel::State x0;
  x0 << pose.x, pose.y, pose.yaw, 0.0, 0.0;
  closed.fusion().reset(0.0, x0, offroad::PlanarModel::Covariance::Identity() * 0.01);
  closed.set_goal(goal);
  ASSERT_TRUE(closed.add_scan(0.0, kEmptyScan, base_z));
  const offroad::PipelineCommand closed_cmd = closed.step(0.0);

  OpenLoopPipeline<FakeMapper> open(params);
  add_wall(open.mapper());
  const Eigen::Isometry3d world_from_sensor =
      offroad::PlanarFusion::pose3(pose.x, pose.y, base_z, 0.0, 0.0, pose.yaw) * params.base_from_sensor;
  ASSERT_TRUE(open.add_scan(kEmptyScan, world_from_sensor));
  const offroad::PipelineCommand open_cmd = open.step(0.0, open.base_pose(world_from_sensor), goal);

  EXPECT_TRUE(open.mapper().last_pose.isApprox(closed.mapper().last_pose, 1e-6f));
  ASSERT_EQ(closed_cmd.status, PipelineStatus::kDriving);
  EXPECT_EQ(open_cmd.status, closed_cmd.status);
  EXPECT_TRUE(open_cmd.planned && open_cmd.sampled);
  ASSERT_TRUE(open.path().valid);
  EXPECT_EQ(open.path().result.points, closed.path().result.points);
  // The path goes round the wall's end (|y| > 3 where it crosses x = 6).
  bool round_the_wall = false;
  for (const Eigen::Vector2d& p : open.path().result.points)
    round_the_wall |= std::abs(p.x() - 6.0) < 0.2 && std::abs(p.y()) > 3.0;
  EXPECT_TRUE(round_the_wall);
  ASSERT_NE(open.telemetry().sampler_result, nullptr);
  EXPECT_EQ(open.telemetry().sampler_result->best.index, closed.telemetry().sampler_result->best.index);
  EXPECT_EQ(open_cmd.speed_mps, closed_cmd.speed_mps);
  EXPECT_EQ(open_cmd.yaw_rate_radps, closed_cmd.yaw_rate_radps);
}

TEST(OpenLoopPipeline, MapsEveryScanAtItsWholeRecordedPose) {
  OpenLoopPipeline<FakeMapper> open(world_params());
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() =
      (Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitY()) *
       Eigen::AngleAxisd(-0.03, Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  pose.translation() = Eigen::Vector3d(3.0, -2.0, 1.7);
  ASSERT_TRUE(open.add_scan(kEmptyScan, pose));
  ASSERT_TRUE(open.add_scan(kEmptyScan, pose));  // no rate gate: the recording sets the rate
  EXPECT_EQ(open.mapper().updates, 2);
  EXPECT_TRUE(open.mapper().last_pose.matrix().isApprox(pose.cast<float>().matrix(), 1e-6f));
  EXPECT_EQ(open.telemetry().counters.scans_mapped, 2u);
}

TEST(OpenLoopPipeline, BasePoseUndoesTheMount) {
  // Mount: 0.3 m ahead, 1.08 m up, turned 0.1 rad left. Sensor at (5, 2) facing yaw 0.6.
  Eigen::Isometry3d base_from_sensor = Eigen::Isometry3d::Identity();
  base_from_sensor.linear() = Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  base_from_sensor.translation() = Eigen::Vector3d(0.3, 0.0, 1.08);
  Eigen::Isometry3d world_from_sensor = Eigen::Isometry3d::Identity();
  world_from_sensor.linear() = Eigen::AngleAxisd(0.6, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  world_from_sensor.translation() = Eigen::Vector3d(5.0, 2.0, 1.5);
  const Pose2d base = offroad::planar_base_pose(world_from_sensor, base_from_sensor);
  // The base faces 0.6 - 0.1 = 0.5 rad and sits 0.3 m behind the sensor along that heading.
  EXPECT_NEAR(base.yaw, 0.5, 1e-12);
  EXPECT_NEAR(base.x, 5.0 - 0.3 * std::cos(0.5), 1e-12);
  EXPECT_NEAR(base.y, 2.0 - 0.3 * std::sin(0.5), 1e-12);
}

TEST(OpenLoopPipeline, WaitsForAMapThenArrivesWithinTheTolerance) {
  const PipelineParams params = world_params();
  OpenLoopPipeline<FakeMapper> open(params);
  const Pose2d pose{0.0, 0.0, 0.0};
  EXPECT_EQ(open.step(0.0, pose, {10.0, 0.0}).status, PipelineStatus::kWaitingForMap);
  open.add_scan(kEmptyScan, Eigen::Isometry3d::Identity());
  EXPECT_EQ(open.step(0.1, pose, {10.0, 0.0}).status, PipelineStatus::kDriving);
  const offroad::PipelineCommand at_goal = open.step(0.2, pose, {0.5 * params.goal_tolerance_m, 0.0});
  EXPECT_EQ(at_goal.status, PipelineStatus::kArrived);
  EXPECT_EQ(at_goal.speed_mps, 0.0);
}

TEST(OpenLoopPipeline, RefusesAnOdometryMapFrame) {
  PipelineParams params = world_params();
  params.map_frame = offroad::PipelineMapFrame::kOdometry;
  try {
    OpenLoopPipeline<FakeMapper> open(params);
    FAIL() << "no throw";
  } catch (const offroad::InvalidParameter& e) {
    EXPECT_NE(std::string(e.what()).find("map_frame"), std::string::npos) << e.what();
  }
}

}  // namespace
