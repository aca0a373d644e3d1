// Pose2's transform algebra against Eigen's Isometry2d (an independent implementation of the same
// rigid transforms), on poses drawn with a fixed, printed seed.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cstdio>
#include <random>

#include "offroad/core/math.hpp"
#include "offroad/core/pose2.hpp"

namespace {

using offroad::Pose2d;

Eigen::Isometry2d isometry(const Pose2d& p) {
  Eigen::Isometry2d t = Eigen::Isometry2d::Identity();
  t.linear() = Eigen::Rotation2Dd(p.yaw).toRotationMatrix();
  t.translation() = Eigen::Vector2d(p.x, p.y);
  return t;
}

void expect_same(const Pose2d& got, const Eigen::Isometry2d& want) {
  EXPECT_NEAR(got.x, want.translation().x(), 1e-9);
  EXPECT_NEAR(got.y, want.translation().y(), 1e-9);
  const double yaw = Eigen::Rotation2Dd(want.linear()).angle();
  EXPECT_NEAR(offroad::wrap_angle(got.yaw - yaw), 0.0, 1e-9);
  EXPECT_GE(got.yaw, -offroad::kPi<double>);
  EXPECT_LT(got.yaw, offroad::kPi<double>);
}

TEST(Pose2, ComposeInverseAndTransformPointMatchEigen) {
  const unsigned seed = 20261218;
  std::printf("seed %u\n", seed);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> xy(-50.0, 50.0), yaw(-10.0, 10.0);  // yaw beyond +-pi too
  for (int k = 0; k < 200; ++k) {
    const Pose2d a{xy(rng), xy(rng), yaw(rng)}, b{xy(rng), xy(rng), yaw(rng)};
    const Eigen::Vector2d p(xy(rng), xy(rng));
    expect_same(offroad::compose(a, b), isometry(a) * isometry(b));
    expect_same(offroad::inverse(a), isometry(a).inverse());
    const Eigen::Vector2d q = offroad::transform_point(a, p), want = isometry(a) * p;
    EXPECT_NEAR(q.x(), want.x(), 1e-9);
    EXPECT_NEAR(q.y(), want.y(), 1e-9);
    // a ∘ a⁻¹ is the identity.
    const Pose2d id = offroad::compose(a, offroad::inverse(a));
    EXPECT_NEAR(id.x, 0.0, 1e-9);
    EXPECT_NEAR(id.y, 0.0, 1e-9);
    EXPECT_NEAR(id.yaw, 0.0, 1e-12);
  }
}

}  // namespace
