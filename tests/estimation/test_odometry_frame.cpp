// OdometryFrame against analytic motion: a constant turn integrates to the exact arc, a jump of the
// world estimate (a GPS correction) moves world_from_local and not the local pose, older estimates
// and non-finite ones leave the frame as it was, reset() anchors it again.
#include <gtest/gtest.h>

#include <Eigen/Core>

#include <cmath>
#include <limits>

#include "offroad/core/math.hpp"
#include "offroad/core/pose2.hpp"
#include "offroad/estimation/odometry_frame.hpp"
#include "offroad/estimation/planar_fusion.hpp"

namespace {

using offroad::OdometryFrame;
using offroad::PlanarEstimate;
using offroad::PlanarModel;
using offroad::Pose2d;

PlanarEstimate estimate(double t, double x, double y, double yaw, double v, double omega) {
  PlanarEstimate e;
  e.t_s = t;
  e.x << x, y, yaw, v, omega;
  return e;
}

TEST(OdometryFrame, AConstantTurnIntegratesToTheAnalyticArc) {
  // v = 2 m/s, omega = 0.4 rad/s from (1, -3, 0.3): the circle of radius 5 m, for 20 s (1.3 turns).
  const double v = 2.0, w = 0.4, r = v / w, x0 = 1.0, y0 = -3.0, yaw0 = 0.3, dt = 0.02;
  const auto on_arc = [&](double t) {
    const double yaw = yaw0 + w * t;
    return estimate(t, x0 + r * (std::sin(yaw) - std::sin(yaw0)), y0 - r * (std::cos(yaw) - std::cos(yaw0)), yaw, v, w);
  };
  OdometryFrame frame;
  EXPECT_FALSE(frame.anchored());
  const Pose2d first = frame.update(on_arc(0.0));
  EXPECT_TRUE(frame.anchored());
  EXPECT_EQ(first.x, x0);  // anchored on the world estimate
  EXPECT_EQ(first.y, y0);
  for (int k = 1; k <= 1000; ++k) {
    const PlanarEstimate e = on_arc(k * dt);
    const Pose2d local = frame.update(e);
    // Midpoint heading over a chord of w * dt = 0.008 rad: the length error is (w dt)^2 / 24 of
    // each step, 5e-8 m, so 1000 steps stay within 1e-4 m of the arc.
    ASSERT_NEAR(local.x, e.x[PlanarModel::kX], 1e-4) << k;
    ASSERT_NEAR(local.y, e.x[PlanarModel::kY], 1e-4) << k;
    ASSERT_NEAR(offroad::wrap_angle(local.yaw - e.x[PlanarModel::kYaw]), 0.0, 1e-9) << k;
  }
  EXPECT_NEAR(frame.world_from_local().x, 0.0, 1e-4);
  EXPECT_NEAR(frame.world_from_local().y, 0.0, 1e-4);
  EXPECT_NEAR(frame.time(), 20.0, 1e-12);
}

TEST(OdometryFrame, AJumpOfTheWorldEstimateMovesTheTransformNotTheLocalPose) {
  // Straight along +x at 1 m/s; at t = 2 s a correction moves the world estimate by (0.3, -0.4)
  // and its yaw by 0.02 rad, the speed and yaw rate stay.
  OdometryFrame frame;
  const double dt = 0.1;
  const Eigen::Vector2d jump(0.3, -0.4);
  const double yaw_jump = 0.02;
  Pose2d previous = frame.update(estimate(0.0, 0.0, 0.0, 0.0, 1.0, 0.0));
  for (int k = 1; k <= 40; ++k) {
    const double t = k * dt;
    const bool after = t > 2.0 + 1e-9;
    // After the jump the world estimate runs along the jumped heading from the jumped point.
    const double s = after ? t - 2.0 : 0.0;
    const Eigen::Vector2d world =
        after ? Eigen::Vector2d(2.0, 0.0) + jump + s * Eigen::Vector2d(std::cos(yaw_jump), std::sin(yaw_jump))
              : Eigen::Vector2d(t, 0.0);
    const Pose2d local = frame.update(estimate(t, world.x(), world.y(), after ? yaw_jump : 0.0, 1.0, 0.0));
    // The local pose moves 1 m/s * dt straight ahead, jump or not.
    EXPECT_NEAR(local.x - previous.x, dt, 1e-12) << t;
    EXPECT_NEAR(local.y, 0.0, 1e-12) << t;
    EXPECT_NEAR(local.yaw, 0.0, 1e-12) << t;
    // world_from_local carries the difference: the local pose maps onto the world estimate.
    const Eigen::Vector2d back = frame.to_world(Eigen::Vector2d(local.x, local.y));
    EXPECT_NEAR(back.x(), world.x(), 1e-9) << t;
    EXPECT_NEAR(back.y(), world.y(), 1e-9) << t;
    EXPECT_NEAR(frame.world_from_local().yaw, after ? yaw_jump : 0.0, 1e-12) << t;
    const Eigen::Vector2d there = frame.to_local(world);
    EXPECT_NEAR(there.x(), local.x, 1e-9) << t;
    EXPECT_NEAR(there.y(), local.y, 1e-9) << t;
    previous = local;
  }
  // A world point (a goal) moves in the local frame by the inverse of the correction: after it,
  // world = R(j) local + (2.3 - 2 cos j, -0.4 - 2 sin j) (the jumped point minus 2 m of local
  // travel along the jumped heading).
  const Pose2d world_from_local{2.3 - 2.0 * std::cos(yaw_jump), -0.4 - 2.0 * std::sin(yaw_jump), yaw_jump};
  const Eigen::Vector2d goal(10.0, 0.0);
  const Eigen::Vector2d expected = offroad::transform_point(offroad::inverse(world_from_local), goal);
  const Eigen::Vector2d goal_local = frame.to_local(goal);
  EXPECT_NEAR(goal_local.x(), expected.x(), 1e-9);
  EXPECT_NEAR(goal_local.y(), expected.y(), 1e-9);
}

TEST(OdometryFrame, AnOlderEstimateIsMappedThroughTheTransformWithoutAdvancing) {
  OdometryFrame frame;
  frame.update(estimate(0.0, 0.0, 0.0, 0.0, 1.0, 0.0));
  frame.update(estimate(1.0, 1.5, 0.0, 0.0, 1.0, 0.0));  // world 0.5 m ahead of dead reckoning
  ASSERT_NEAR(frame.local().x, 1.0, 1e-12);
  ASSERT_NEAR(frame.world_from_local().x, 0.5, 1e-12);
  const Pose2d older = frame.update(estimate(0.5, 0.9, 0.1, 0.0, 1.0, 0.0));
  EXPECT_NEAR(older.x, 0.4, 1e-12);  // world 0.9 minus the current offset 0.5
  EXPECT_NEAR(older.y, 0.1, 1e-12);
  EXPECT_NEAR(frame.local().x, 1.0, 1e-12);  // the frame did not move
  EXPECT_EQ(frame.time(), 1.0);
  EXPECT_NEAR(frame.world_from_local().x, 0.5, 1e-12);
}

TEST(OdometryFrame, NonFiniteEstimatesAreIgnoredAndResetAnchorsAgain) {
  OdometryFrame frame;
  frame.update(estimate(0.0, 0.0, 0.0, 0.0, 1.0, 0.0));
  frame.update(estimate(1.0, 1.2, 0.0, 0.0, 1.0, 0.0));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (const PlanarEstimate& bad : {estimate(2.0, nan, 0.0, 0.0, 1.0, 0.0), estimate(2.0, 2.0, 0.0, 0.0, nan, 0.0),
                                    estimate(nan, 2.0, 0.0, 0.0, 1.0, 0.0),
                                    estimate(2.0, 2.0, 0.0, std::numeric_limits<double>::infinity(), 1.0, 0.0)}) {
    const Pose2d p = frame.update(bad);
    EXPECT_NEAR(p.x, 1.0, 1e-12);
    EXPECT_EQ(frame.time(), 1.0);
    EXPECT_NEAR(frame.world_from_local().x, 0.2, 1e-12);
  }
  frame.reset();
  EXPECT_FALSE(frame.anchored());
  const Pose2d p = frame.update(estimate(0.5, 7.0, -1.0, 1.0, 1.0, 0.0));  // earlier time: a new anchor
  EXPECT_EQ(p.x, 7.0);
  EXPECT_EQ(p.y, -1.0);
  EXPECT_EQ(p.yaw, 1.0);
  EXPECT_NEAR(frame.world_from_local().x, 0.0, 1e-12);
  EXPECT_NEAR(frame.world_from_local().yaw, 0.0, 1e-12);
}

}  // namespace
