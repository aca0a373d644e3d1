// PurePursuit: target points against circle-line geometry worked out by hand, the curvature
// command against the circle it defines, and closed-loop convergence on a straight path.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>
#include <vector>

#include "offroad/core/error.hpp"
#include "offroad/core/math.hpp"
#include "offroad/planning/pure_pursuit.hpp"

namespace {

using offroad::Pose2d;
using offroad::PurePursuit;
using offroad::PurePursuitParams;
using Path = std::vector<Eigen::Vector2d>;

PurePursuit make(double lookahead, double max_omega = std::numeric_limits<double>::infinity()) {
  PurePursuitParams p;
  p.lookahead_m = lookahead;
  p.max_omega_rps = max_omega;
  return PurePursuit(p);
}

Path straight_x(double x0, double x1, double step) {
  Path path;
  for (double x = x0; x <= x1 + 1e-9; x += step) path.emplace_back(x, 0.0);
  return path;
}

TEST(PurePursuit, TargetOnStraightPathIsAtLookahead) {
  const PurePursuit pp = make(13.5);
  const Path path = straight_x(0.0, 50.0, 0.2);
  const auto t = pp.target({0.0, 0.0, 0.3}, path);
  ASSERT_TRUE(t.has_value());
  EXPECT_NEAR(t->point.x(), 13.5, 1e-9);
  EXPECT_NEAR(t->point.y(), 0.0, 1e-12);
  EXPECT_NEAR(t->heading_rad, 0.0, 1e-12);
  EXPECT_FALSE(t->at_path_end);
  EXPECT_EQ(t->segment, 67u);  // 13.5 / 0.2 = 67.5: inside segment [67, 68]
}

TEST(PurePursuit, LateralOffsetGivesCircleIntersection) {
  const PurePursuit pp = make(5.0);
  const Path path = straight_x(-10.0, 50.0, 1.0);
  const auto t = pp.target({2.0, 3.0, 0.0}, path);
  ASSERT_TRUE(t.has_value());
  EXPECT_NEAR(t->point.x(), 2.0 + 4.0, 1e-9);  // 3-4-5 triangle
  EXPECT_NEAR(t->point.y(), 0.0, 1e-12);
}

TEST(PurePursuit, CornerTargetLiesOnSecondLeg) {
  const PurePursuit pp = make(13.5);
  const Path path{{0.0, 0.0}, {10.0, 0.0}, {10.0, 20.0}};
  const auto t = pp.target({0.0, 0.0, 0.0}, path);
  ASSERT_TRUE(t.has_value());
  EXPECT_NEAR(t->point.x(), 10.0, 1e-9);
  EXPECT_NEAR(t->point.y(), std::sqrt(13.5 * 13.5 - 100.0), 1e-9);
  EXPECT_NEAR(t->heading_rad, offroad::kPi<double> / 2, 1e-12);
  EXPECT_EQ(t->segment, 1u);
}

TEST(PurePursuit, ShortPathEndsAtLastPoint) {
  const PurePursuit pp = make(13.5);
  const Path path{{0.0, 0.0}, {3.0, 0.0}, {3.0, 4.0}};
  const auto t = pp.target({0.0, 0.0, 0.0}, path);
  ASSERT_TRUE(t.has_value());
  EXPECT_TRUE(t->at_path_end);
  EXPECT_EQ(t->point, Eigen::Vector2d(3.0, 4.0));
  EXPECT_NEAR(t->heading_rad, offroad::kPi<double> / 2, 1e-12);
}

TEST(PurePursuit, FarFromPathSteersToClosestPoint) {
  const PurePursuit pp = make(2.0);
  const Path path = straight_x(0.0, 20.0, 1.0);
  const auto t = pp.target({7.3, -6.0, 0.0}, path);
  ASSERT_TRUE(t.has_value());
  EXPECT_NEAR(t->point.x(), 7.3, 1e-9);
  EXPECT_NEAR(t->point.y(), 0.0, 1e-12);
}

TEST(PurePursuit, ClosestPointSkipsPassedPartOfPath) {
  // The vehicle stands halfway along the path: the target is measured from there, not from the
  // path's start (whose circle intersection would be behind the vehicle).
  const PurePursuit pp = make(4.0);
  const Path path = straight_x(0.0, 30.0, 0.5);
  const auto t = pp.target({12.0, 0.5, 0.0}, path);
  ASSERT_TRUE(t.has_value());
  EXPECT_NEAR(t->point.x(), 12.0 + std::sqrt(16.0 - 0.25), 1e-9);
}

TEST(PurePursuit, SkipsNonFiniteAndRepeatedPoints) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const PurePursuit pp = make(5.0);
  const Path path{{0.0, 0.0}, {nan, 1.0}, {2.0, 0.0}, {2.0, 0.0}, {std::numeric_limits<double>::infinity(), 0.0},
                  {10.0, 0.0}};
  const auto t = pp.target({0.0, 0.0, 0.0}, path);
  ASSERT_TRUE(t.has_value());
  EXPECT_NEAR(t->point.x(), 5.0, 1e-9);
  EXPECT_NEAR(t->point.y(), 0.0, 1e-12);

  EXPECT_FALSE(pp.target({0.0, 0.0, 0.0}, Path{}).has_value());
  EXPECT_FALSE(pp.target({0.0, 0.0, 0.0}, Path{{nan, nan}}).has_value());
  EXPECT_FALSE(pp.target({nan, 0.0, 0.0}, path).has_value());
  EXPECT_FALSE(pp.command({0.0, 0.0, nan}, path, 1.0).has_value());
}

TEST(PurePursuit, SinglePointPathIsTargetWithBearing) {
  const PurePursuit pp = make(5.0);
  const Path path{{1.0, 1.0}};
  const auto t = pp.target({0.0, 0.0, 0.0}, path);
  ASSERT_TRUE(t.has_value());
  EXPECT_TRUE(t->at_path_end);
  EXPECT_NEAR(t->heading_rad, offroad::kPi<double> / 4, 1e-12);
}

TEST(PurePursuit, AcceptsAnyContiguousRangeOfPoints) {
  const PurePursuit pp = make(1.5);
  const std::array<Eigen::Vector2d, 3> arr{{{0.0, 0.0}, {1.0, 0.0}, {5.0, 0.0}}};
  const Eigen::Vector2d raw[3] = {{0.0, 0.0}, {1.0, 0.0}, {5.0, 0.0}};
  const Path vec(arr.begin(), arr.end());
  const Pose2d pose{0.0, 0.0, 0.0};
  EXPECT_EQ(pp.target(pose, arr)->point, pp.target(pose, vec)->point);
  EXPECT_EQ(pp.target(pose, raw)->point, pp.target(pose, vec)->point);
  EXPECT_EQ(pp.target(pose, offroad::PathView(vec.data(), 2))->at_path_end, true);
}

TEST(PurePursuit, CurvatureDefinesCircleThroughTarget) {
  // For targets all around the vehicle, the commanded circle (tangent to the heading at the
  // vehicle) passes through the target: |target - centre| = |radius|.
  for (double yaw : {0.0, 0.7, -2.5}) {
    const Pose2d pose{1.0, -2.0, yaw};
    for (double bearing = -3.0; bearing <= 3.0; bearing += 0.37) {
      const double d = 7.0;
      const Eigen::Vector2d target(pose.x + d * std::cos(yaw + bearing), pose.y + d * std::sin(yaw + bearing));
      const double k = PurePursuit::curvature_to(pose, target);
      EXPECT_NEAR(k, 2.0 * std::sin(bearing) / d, 1e-12);
      if (std::abs(k) < 1e-9) continue;
      const double r = 1.0 / k;
      const Eigen::Vector2d centre(pose.x - r * std::sin(yaw), pose.y + r * std::cos(yaw));
      EXPECT_NEAR((target - centre).norm(), std::abs(r), 1e-9);
    }
  }
  EXPECT_EQ(PurePursuit::curvature_to({1.0, 1.0, 0.0}, Eigen::Vector2d(1.0, 1.0)), 0.0);
}

TEST(PurePursuit, CommandClampsOmega) {
  const PurePursuit pp = make(2.0, 0.5);
  const Path path{{0.0, 0.0}, {0.0, 10.0}};  // directly to the left
  const auto cmd = pp.command({0.0, 0.0, 0.0}, path, 3.0);
  ASSERT_TRUE(cmd.has_value());
  EXPECT_NEAR(cmd->curvature_1pm, 2.0 * 2.0 / 4.0, 1e-12);  // target (0, 2): 2 y / d^2 = 1
  EXPECT_DOUBLE_EQ(cmd->omega_rps, 0.5);
  EXPECT_DOUBLE_EQ(cmd->v_mps, 3.0);
}

TEST(PurePursuit, ClosedLoopConvergesToStraightPath) {
  const PurePursuit pp = make(3.0);
  const Path path = straight_x(0.0, 200.0, 0.5);
  Pose2d pose{0.0, 2.0, 0.4};
  const double v = 2.0;
  const double dt = 0.02;
  double worst_late = 0.0;
  for (int k = 0; k < 2000; ++k) {
    const auto cmd = pp.command(pose, path, v);
    ASSERT_TRUE(cmd.has_value());
    // Exact unicycle step with constant (v, omega).
    const double w = cmd->omega_rps;
    if (std::abs(w) < 1e-12) {
      pose.x += v * dt * std::cos(pose.yaw);
      pose.y += v * dt * std::sin(pose.yaw);
    } else {
      const double r = v / w;
      pose.x += r * (std::sin(pose.yaw + w * dt) - std::sin(pose.yaw));
      pose.y -= r * (std::cos(pose.yaw + w * dt) - std::cos(pose.yaw));
      pose.yaw += w * dt;
    }
    if (k > 1000) worst_late = std::max(worst_late, std::abs(pose.y));
  }
  EXPECT_LT(worst_late, 0.01);
  EXPECT_NEAR(std::remainder(pose.yaw, 2 * offroad::kPi<double>), 0.0, 0.01);
}

TEST(PurePursuit, ParameterValidation) {
  PurePursuitParams p;
  p.lookahead_m = 0.0;
  try {
    PurePursuit pp(p);
    FAIL() << "expected InvalidParameter";
  } catch (const offroad::InvalidParameter& e) {
    EXPECT_EQ(e.parameter(), "lookahead_m");
  }
  p = {};
  p.max_omega_rps = -1.0;
  EXPECT_THROW(PurePursuit{p}, offroad::InvalidParameter);
  p = {};
  p.lookahead_m = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(PurePursuit{p}, offroad::InvalidParameter);
}

}  // namespace
