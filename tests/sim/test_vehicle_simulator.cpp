// VehicleSimulator: straight and circular motion against closed forms, slip, terrain following,
// collisions, sensor noise statistics, GPS rate and seed determinism.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "offroad/presets/warthog_vlp32c/hardware.hpp"
#include "offroad/presets/warthog_vlp32c/simulator.hpp"
#include "offroad/sim/vehicle_simulator.hpp"
#include "offroad_test_data.hpp"
#include "sim_test_worlds.hpp"

namespace {

using offroad::Pose2d;
using offroad::sim::Obstacle;
using offroad::sim::ObstacleKind;
using offroad::sim::TerrainWorld;
using offroad::sim::VehicleSimulator;
using offroad::sim::VehicleSimulatorParams;
using offroad::sim::test::plane_world;

VehicleSimulatorParams exact(double tau_v, double tau_w) {
  VehicleSimulatorParams p = offroad::warthog_vehicle_simulator_params().noiseless();
  p.speed_time_constant_s = tau_v;
  p.yaw_rate_time_constant_s = tau_w;
  return p;
}

TEST(VehicleSimulator, StraightLineWithActuatorLagMatchesClosedForm) {
  const TerrainWorld world = plane_world(60.0, 0.5, 0.0, 0.0, 0.0);
  const double tau = 0.3, v = 3.0, yaw = 0.7;
  VehicleSimulator vehicle(world, Pose2d{1.0, -2.0, yaw}, exact(tau, 0.2));
  double t = 0.0;
  for (int k = 0; k < 400; ++k) {
    const double dt = (k % 3 == 0) ? 0.005 : 0.0125;  // irregular steps: the integration is exact
    vehicle.step(v, 0.0, dt);
    t += dt;
    // x(t) = v (t - tau (1 - exp(-t / tau))) along the heading.
    const double s = v * (t - tau * (1.0 - std::exp(-t / tau)));
    ASSERT_NEAR(vehicle.state().pose.x, 1.0 + s * std::cos(yaw), 1e-9) << t;
    ASSERT_NEAR(vehicle.state().pose.y, -2.0 + s * std::sin(yaw), 1e-9) << t;
    ASSERT_NEAR(vehicle.state().speed_mps, v * (1.0 - std::exp(-t / tau)), 1e-9);
    ASSERT_NEAR(vehicle.state().pose.yaw, yaw, 1e-12);
  }
  EXPECT_NEAR(vehicle.distance_travelled_m(), v * (t - tau * (1.0 - std::exp(-t / tau))), 1e-9);
  EXPECT_NEAR(vehicle.state().time_s, t, 1e-12);
}

TEST(VehicleSimulator, CircleWithoutLagMatchesClosedForm) {
  const TerrainWorld world = plane_world(60.0, 0.5, 0.0, 0.0, 0.0);
  const double v = 2.0, w = 0.5, r = v / w;
  VehicleSimulator vehicle(world, Pose2d{0.0, 0.0, 0.0}, exact(0.0, 0.0));
  double t = 0.0;
  for (int k = 0; k < 300; ++k) {
    vehicle.step(v, w, 0.05);
    t += 0.05;
    // Centre at (0, r): x = r sin(w t), y = r (1 - cos(w t)).
    ASSERT_NEAR(vehicle.state().pose.x, r * std::sin(w * t), 1e-9);
    ASSERT_NEAR(vehicle.state().pose.y, r * (1.0 - std::cos(w * t)), 1e-9);
    ASSERT_NEAR(vehicle.state().pose.yaw, offroad::wrap_angle(w * t), 1e-9);
  }
}

TEST(VehicleSimulator, CircleWithLagMatchesFineEulerIntegration) {
  const TerrainWorld world = plane_world(60.0, 0.5, 0.0, 0.0, 0.0);
  VehicleSimulator vehicle(world, Pose2d{0.0, 0.0, 0.0}, exact(0.3, 0.2));
  for (int k = 0; k < 200; ++k) vehicle.step(3.0, -0.8, 0.01);
  // Reference: explicit Euler with a 1 us step.
  double x = 0, y = 0, yaw = 0, v = 0, w = 0;
  const double h = 1e-6;
  for (int k = 0; k < 2000000; ++k) {
    x += v * std::cos(yaw) * h;
    y += v * std::sin(yaw) * h;
    yaw += w * h;
    v += (3.0 - v) / 0.3 * h;
    w += (-0.8 - w) / 0.2 * h;
  }
  EXPECT_NEAR(vehicle.state().pose.x, x, 2e-3);
  EXPECT_NEAR(vehicle.state().pose.y, y, 2e-3);
  EXPECT_NEAR(vehicle.state().pose.yaw, yaw, 1e-5);
}

TEST(VehicleSimulator, SlipShortensTheTruePathButNotTheOdometry) {
  const TerrainWorld world = plane_world(60.0, 0.5, 0.0, 0.0, 0.0);
  VehicleSimulatorParams p = exact(0.0, 0.0);
  p.longitudinal_slip_mean = 0.1;
  p.yaw_slip_mean = 0.2;
  VehicleSimulator vehicle(world, Pose2d{}, p);
  for (int k = 0; k < 100; ++k) vehicle.step(2.0, 0.5, 0.01);
  EXPECT_NEAR(vehicle.state().pose.yaw, 0.8 * 0.5 * 1.0, 1e-9);
  EXPECT_NEAR(vehicle.distance_travelled_m(), 0.9 * 2.0 * 1.0, 1e-9);
  EXPECT_NEAR(vehicle.measurements().odometry.speed_mps, 2.0, 1e-12);
  EXPECT_NEAR(vehicle.measurements().odometry.yaw_rate_radps, 0.5, 1e-12);
  EXPECT_NEAR(vehicle.measurements().imu.yaw_rate_radps, 0.8 * 0.5, 1e-12);
}

TEST(VehicleSimulator, FollowsTheTerrainSlope) {
  const double a = 0.2;
  const TerrainWorld world = plane_world(30.0, 0.5, a, 0.0, 1.0);
  VehicleSimulator up(world, Pose2d{2.0, 1.0, 0.0}, exact(0.0, 0.0));
  EXPECT_NEAR(up.state().z_m, 1.0 + a * 2.0, 1e-6);
  EXPECT_NEAR(up.state().pitch_rad, -std::atan(a), 1e-6);  // nose up is negative pitch
  EXPECT_NEAR(up.state().roll_rad, 0.0, 1e-6);
  // Facing +y the slope rises to the right (towards +x): left side low, negative roll.
  VehicleSimulator across(world, Pose2d{2.0, 1.0, 0.5 * offroad::kPi<double>}, exact(0.0, 0.0));
  EXPECT_NEAR(across.state().roll_rad, -std::atan(a), 1e-6);
  EXPECT_NEAR(across.state().pitch_rad, 0.0, 1e-6);
  // The body z axis is the plane normal.
  const Eigen::Vector3d up_axis = up.world_from_base().linear().col(2);
  EXPECT_NEAR(up_axis.dot(Eigen::Vector3d(-a, 0.0, 1.0).normalized()), 1.0, 1e-9);
  // Driving up the slope covers the same ground distance, less horizontally.
  up.step(2.0, 0.0, 1.0);
  EXPECT_NEAR(up.state().pose.x, 2.0 + 2.0 * std::cos(std::atan(a)), 1e-6);
  // The lidar mount follows the body.
  const Eigen::Vector3d sensor = up.world_from_sensor(offroad::hardware::kWarthogLidarMount).translation();
  const Eigen::Vector3d expected = up.world_from_base() * Eigen::Vector3d(0.30, 0.0, 1.08);
  EXPECT_NEAR((sensor - expected).norm(), 0.0, 1e-12);
}

TEST(VehicleSimulator, CollisionWhenTheFootprintTouchesAnObstacle) {
  TerrainWorld world = plane_world(30.0, 0.5, 0.0, 0.0, 0.0);
  world.add_obstacles({Obstacle::frustum(ObstacleKind::kPost, Eigen::Vector3d(8.0, 0.0, -0.1), 0.2, 0.2, 2.0)});
  VehicleSimulator vehicle(world, Pose2d{}, exact(0.0, 0.0));
  bool touched = false;
  for (int k = 0; k < 300; ++k) {
    vehicle.step(3.0, 0.0, 0.01);  // drives 9 m: through the post and out on its far side
    const double x = vehicle.state().pose.x;
    const double gap = std::abs(8.0 - x) - 0.2 - vehicle.params().footprint_radius_m;
    EXPECT_EQ(vehicle.in_collision(), gap <= 0.0) << x;
    EXPECT_NEAR(vehicle.clearance_m(), std::min(gap, 5.0 - vehicle.params().footprint_radius_m), 1e-9);
    touched = touched || vehicle.in_collision();
  }
  EXPECT_TRUE(touched);
  EXPECT_EQ(vehicle.collisions(), 1);
  EXPECT_LE(vehicle.min_clearance_m(), 0.0);
}

TEST(VehicleSimulator, SensorNoiseHasTheConfiguredStatisticsAndIsSeeded) {
  const TerrainWorld world = plane_world(200.0, 1.0, 0.0, 0.0, 0.0);
  VehicleSimulatorParams p = offroad::warthog_vehicle_simulator_params().noiseless();
  p.odometry_speed_stddev_mps = 0.05;
  p.imu_yaw_rate_stddev_radps = 0.01;
  p.heading_stddev_rad = 0.02;
  p.gps_position_stddev_m = 0.5;
  p.gps_rate_hz = 5.0;
  p.seed = 99;
  OFFROAD_PRINT_SEED(p.seed);
  VehicleSimulator vehicle(world, Pose2d{}, p);
  double odo = 0, odo2 = 0, imu2 = 0, head2 = 0, gps2 = 0;
  int n = 0, fixes = 0;
  for (int k = 0; k < 20000; ++k) {
    const auto& m = vehicle.step(1.0, 0.1, 0.01);
    const auto& s = vehicle.state();
    const double e = m.odometry.speed_mps - s.wheel_speed_mps;
    odo += e;
    odo2 += e * e;
    imu2 += offroad::square(m.imu.yaw_rate_radps - s.yaw_rate_radps);
    head2 += offroad::square(offroad::wrap_angle(m.heading.yaw_rad - s.pose.yaw));
    ++n;
    if (m.has_gps) {
      ++fixes;
      gps2 += (m.gps.position_m - Eigen::Vector2d(s.pose.x, s.pose.y)).squaredNorm() / 2.0;
      EXPECT_DOUBLE_EQ(m.gps.time_s, s.time_s);
    }
  }
  EXPECT_NEAR(odo / n, 0.0, 4 * 0.05 / std::sqrt(n));
  EXPECT_NEAR(std::sqrt(odo2 / n), 0.05, 0.05 * 0.03);
  EXPECT_NEAR(std::sqrt(imu2 / n), 0.01, 0.01 * 0.03);
  EXPECT_NEAR(std::sqrt(head2 / n), 0.02, 0.02 * 0.03);
  // 200 s at 5 Hz (the fix at t = 0 came with the constructor).
  EXPECT_EQ(fixes, 1000);
  EXPECT_NEAR(std::sqrt(gps2 / fixes), 0.5, 0.5 * 0.08);

  // Same seed, same run; the Warthog's with the default noise and slip (slip on) too.
  for (const bool noisy : {false, true}) {
    VehicleSimulatorParams q = noisy ? offroad::warthog_vehicle_simulator_params() : p;
    q.seed = 5;
    VehicleSimulator a(world, Pose2d{}, q), b(world, Pose2d{}, q);
    q.seed = 6;
    VehicleSimulator c(world, Pose2d{}, q);
    for (int k = 0; k < 500; ++k) {
      a.step(2.0, 0.3, 0.02);
      b.step(2.0, 0.3, 0.02);
      c.step(2.0, 0.3, 0.02);
    }
    EXPECT_EQ(a.state().pose.x, b.state().pose.x);
    EXPECT_EQ(a.measurements().odometry.speed_mps, b.measurements().odometry.speed_mps);
    EXPECT_NE(a.measurements().odometry.speed_mps, c.measurements().odometry.speed_mps);
  }
}

// The GPS bias is a first-order Gauss-Markov process: stationary variance sigma^2 and, between
// fixes dt apart, correlation exp(-dt / tau). Checked on the bias alone (white noise off) over
// 2000 correlation times, and the white noise adds its own variance on top.
TEST(VehicleSimulator, GpsBiasIsGaussMarkovWithTheConfiguredSigmaAndCorrelationTime) {
  const TerrainWorld world = plane_world(200.0, 1.0, 0.0, 0.0, 0.0);
  for (const double white : {0.0, 0.1}) {
    VehicleSimulatorParams p = offroad::warthog_vehicle_simulator_params().noiseless();
    p.gps_bias_stddev_m = 0.3;
    p.gps_bias_correlation_time_s = 2.0;
    p.gps_position_stddev_m = white;
    p.gps_rate_hz = 5.0;
    p.seed = 17;
    OFFROAD_PRINT_SEED(p.seed);
    VehicleSimulator vehicle(world, Pose2d{}, p);
    double sum2 = 0.0, lag1 = 0.0;
    Eigen::Vector2d previous = vehicle.measurements().gps.position_m;  // the fix at t = 0, at the origin
    int fixes = 0;
    for (int k = 0; k < 50000 && fixes < 20000; ++k) {  // 4000 s, two steps per fix
      const auto& m = vehicle.step(0.0, 0.0, 0.1);
      if (!m.has_gps) continue;
      const Eigen::Vector2d e = m.gps.position_m - Eigen::Vector2d(vehicle.state().pose.x, vehicle.state().pose.y);
      sum2 += e.squaredNorm() / 2.0;
      lag1 += e.dot(previous) / 2.0;
      previous = e;
      ++fixes;
    }
    ASSERT_EQ(fixes, 20000);
    const double variance = sum2 / fixes;
    EXPECT_NEAR(variance, 0.09 + white * white, 0.09 * 0.08) << "white " << white;
    // Lag-1 correlation of the bias: exp(-0.2 / 2); white noise only adds to the variance.
    EXPECT_NEAR(lag1 / fixes / 0.09, std::exp(-0.1), 0.08) << "white " << white;
  }
}

TEST(VehicleSimulator, ClampsCommandsAndIgnoresBadSteps) {
  const TerrainWorld world = plane_world(60.0, 0.5, 0.0, 0.0, 0.0);
  VehicleSimulator vehicle(world, Pose2d{}, exact(0.0, 0.0));
  vehicle.step(10.0, 9.0, 0.1);
  EXPECT_DOUBLE_EQ(vehicle.state().speed_mps, 4.5);
  EXPECT_DOUBLE_EQ(vehicle.state().yaw_rate_radps, 4.0);
  const auto before = vehicle.state();
  vehicle.step(1.0, 0.0, 0.0);
  vehicle.step(1.0, 0.0, -1.0);
  vehicle.step(1.0, 0.0, std::nan(""));
  EXPECT_EQ(vehicle.state().time_s, before.time_s);
  EXPECT_EQ(vehicle.state().pose.x, before.pose.x);
  VehicleSimulatorParams bad = offroad::warthog_vehicle_simulator_params();
  bad.gps_rate_hz = 0.0;
  try {
    VehicleSimulator v(world, Pose2d{}, bad);
    FAIL();
  } catch (const offroad::InvalidParameter& e) {
    EXPECT_EQ(e.parameter(), "gps_rate_hz");
  }
}

// The vehicle's geometry and limits have no default: each one left unset is named, so nobody
// simulates a made-up robot; the Warthog preset sets them from hardware.hpp.
TEST(VehicleSimulator, UnsetVehicleFieldsAreRejectedByName) {
  using offroad::hardware::kWarthog;
  const offroad::sim::VehicleSimulatorParams warthog = offroad::warthog_vehicle_simulator_params();
  EXPECT_NO_THROW(warthog.validate());
  EXPECT_EQ(warthog.track_width_m, kWarthog.track_width_m);
  EXPECT_EQ(warthog.wheelbase_m, kWarthog.wheelbase_m);
  EXPECT_EQ(warthog.footprint_radius_m, kWarthog.footprint_radius_m);
  EXPECT_EQ(warthog.max_speed_mps, kWarthog.max_speed_mps);
  EXPECT_EQ(warthog.max_yaw_rate_radps, kWarthog.max_yaw_rate_radps);
  EXPECT_EQ(offroad::sim::test::rejected_unset_field(VehicleSimulatorParams{}), "track_width_m");
  offroad::sim::test::expect_each_unset_field_named(
      warthog, {{&VehicleSimulatorParams::track_width_m, "track_width_m"},
                {&VehicleSimulatorParams::wheelbase_m, "wheelbase_m"},
                {&VehicleSimulatorParams::footprint_radius_m, "footprint_radius_m"},
                {&VehicleSimulatorParams::max_speed_mps, "max_speed_mps"},
                {&VehicleSimulatorParams::max_yaw_rate_radps, "max_yaw_rate_radps"}});
}

}  // namespace
