// LidarSimulator against analytic ranges (flat ground per beam, a single cylinder), its noise
// statistics, seed determinism and motion during the sweep.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "offroad/presets/warthog_vlp32c/hardware.hpp"
#include "offroad/presets/warthog_vlp32c/simulator.hpp"
#include "offroad/sim/lidar_simulator.hpp"
#include "offroad/sim/scenario.hpp"
#include "offroad_test_data.hpp"
#include "sim_test_worlds.hpp"

namespace {

using offroad::hardware::kVlp32c;
using offroad::sim::LidarSimulator;
using offroad::sim::LidarSimulatorParams;
using offroad::sim::Obstacle;
using offroad::sim::ObstacleKind;
using offroad::sim::TerrainWorld;
using offroad::sim::test::plane_world;

LidarSimulatorParams noiseless() {
  LidarSimulatorParams p = offroad::vlp32c_lidar_simulator_params();
  p.range_noise_stddev_m = 0.0;
  p.range_resolution_m = 0.0;
  p.max_range_m = 100.0;
  return p;
}

Eigen::Isometry3d at(double x, double y, double z, double yaw = 0.0) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  t.translation() = Eigen::Vector3d(x, y, z);
  return t;
}

// Index of the beam whose elevation is closest to that of the point.
int beam_of(const Eigen::Vector3f& p) {
  const double e =
      std::atan2(static_cast<double>(p.z()), std::hypot(static_cast<double>(p.x()), static_cast<double>(p.y())));
  int best = 0;
  for (int b = 1; b < 32; ++b) {
    if (std::abs(kVlp32c.elevation_rad[static_cast<std::size_t>(b)] - e) <
        std::abs(kVlp32c.elevation_rad[static_cast<std::size_t>(best)] - e)) {
      best = b;
    }
  }
  return best;
}

TEST(LidarSimulator, Vlp32cGeometry) {
  const LidarSimulator lidar(offroad::vlp32c_lidar_simulator_params());
  EXPECT_EQ(lidar.beams(), 32);
  EXPECT_EQ(lidar.columns(), 1800);
  EXPECT_EQ(lidar.rays_per_revolution(), 57600);
  EXPECT_DOUBLE_EQ(lidar.revolution_time_s(), 0.1);
  // Beam directions: unit vectors at the calibrated elevation and sweep + offset azimuth.
  for (int b = 0; b < 32; ++b) {
    const auto i = static_cast<std::size_t>(b);
    const Eigen::Vector3d d = lidar.beam_direction(b, 450);  // sweep at 90 deg
    EXPECT_NEAR(d.norm(), 1.0, 1e-12);
    EXPECT_NEAR(std::asin(d.z()), kVlp32c.elevation_rad[i], 1e-12);
    EXPECT_NEAR(std::atan2(d.y(), d.x()), 0.5 * offroad::kPi<double> + kVlp32c.azimuth_offset_rad[i], 1e-12);
  }
}

TEST(LidarSimulator, FlatGroundRangePerBeamIsHeightOverTanDepression) {
  const double h = offroad::hardware::kWarthogLidarMount.z_m;
  const TerrainWorld world = plane_world(110.0, 0.5, 0.0, 0.0, 0.0);
  LidarSimulator lidar(noiseless());
  std::vector<Eigen::Vector3f> points;
  const auto stats = lidar.scan(world, at(0.0, 0.0, h), points);
  // Every downward beam whose slant range h / sin(-e) is within 100 m returns in every column.
  int expected_beams = 0;
  for (double e : kVlp32c.elevation_rad) expected_beams += (e < 0.0 && h / std::sin(-e) <= 100.0) ? 1 : 0;
  EXPECT_EQ(stats.rays, 57600);
  EXPECT_EQ(stats.returns, expected_beams * 1800);
  EXPECT_EQ(stats.misses + stats.returns + stats.too_close, stats.rays);
  ASSERT_EQ(points.size(), static_cast<std::size_t>(stats.returns));
  std::vector<int> per_beam(32, 0);
  for (const auto& p : points) {
    const int b = beam_of(p);
    ++per_beam[static_cast<std::size_t>(b)];
    const double e = kVlp32c.elevation_rad[static_cast<std::size_t>(b)];
    const double horizontal = std::hypot(static_cast<double>(p.x()), static_cast<double>(p.y()));
    ASSERT_LT(e, 0.0);
    EXPECT_NEAR(horizontal, h / std::tan(-e), 2e-5 * horizontal) << "beam " << b;
    EXPECT_NEAR(p.z(), -h, 1e-4) << "beam " << b;
  }
  for (int b = 0; b < 32; ++b) {
    const double e = kVlp32c.elevation_rad[static_cast<std::size_t>(b)];
    EXPECT_EQ(per_beam[static_cast<std::size_t>(b)], (e < 0.0 && h / std::sin(-e) <= 100.0) ? 1800 : 0) << b;
  }
  // A second scan into the same vector reuses its storage.
  const auto* data = points.data();
  lidar.scan(world, at(0.0, 0.0, h), points);
  EXPECT_EQ(points.data(), data);
}

TEST(LidarSimulator, SingleCylinderRange) {
  TerrainWorld world = plane_world(40.0, 0.5, 0.0, 0.0, -1.0);
  const double cx = 6.0, cy = -2.0, r = 0.5;
  world.add_obstacles({Obstacle::frustum(ObstacleKind::kTree, Eigen::Vector3d(cx, cy, -1.5), r, r, 10.0)});
  LidarSimulator lidar(noiseless());
  std::vector<Eigen::Vector3f> points;
  lidar.scan(world, at(0.0, 0.0, 0.0), points);
  int on_trunk = 0;
  for (const auto& p : points) {
    if (p.z() < -0.999f) continue;  // ground
    // Independent: horizontal ray-circle intersection along the point's own azimuth.
    const Eigen::Vector3d d = p.cast<double>().normalized();
    const Eigen::Vector2d u = d.head<2>().normalized();
    const double b = -u.dot(Eigen::Vector2d(cx, cy));
    const double c = cx * cx + cy * cy - r * r;
    const double disc = b * b - c;
    ASSERT_GE(disc, -1e-6);
    const double s = -b - std::sqrt(std::max(0.0, disc));
    EXPECT_NEAR(std::hypot(static_cast<double>(p.x()), static_cast<double>(p.y())), s, 1e-4);
    ++on_trunk;
  }
  // The trunk spans 2 * asin(0.5 / 6.32) = 9.1 deg: ~45 firings of the beams that reach it.
  EXPECT_GT(on_trunk, 45 * 20);
}

TEST(LidarSimulator, NoiseIsGaussianWithTheConfiguredSigmaAndSeeded) {
  const TerrainWorld world = plane_world(60.0, 0.5, 0.0, 0.0, 0.0);
  LidarSimulatorParams params = noiseless();
  params.range_noise_stddev_m = 0.05;
  params.max_range_m = 50.0;
  params.seed = 17;
  OFFROAD_PRINT_SEED(params.seed);
  LidarSimulator lidar(params);
  std::vector<Eigen::Vector3f> points;
  lidar.scan(world, at(0.0, 0.0, 1.5), points);
  double sum = 0.0, sum2 = 0.0;
  for (const auto& p : points) {
    const double e = kVlp32c.elevation_rad[static_cast<std::size_t>(beam_of(p))];
    const double error = static_cast<double>(p.norm()) - 1.5 / std::sin(-e);
    sum += error;
    sum2 += error * error;
  }
  const double n = static_cast<double>(points.size());
  ASSERT_GT(n, 20000);
  const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 0.0, 4.0 * 0.05 / std::sqrt(n));
  EXPECT_NEAR(sd, 0.05, 0.05 * 0.03);

  // Same seed: the same scan; another seed: another scan.
  LidarSimulator again(params);
  std::vector<Eigen::Vector3f> same;
  again.scan(world, at(0.0, 0.0, 1.5), same);
  ASSERT_EQ(same.size(), points.size());
  for (std::size_t i = 0; i < same.size(); ++i) ASSERT_EQ(same[i], points[i]) << i;
  params.seed = 18;
  LidarSimulator other(params);
  std::vector<Eigen::Vector3f> different;
  other.scan(world, at(0.0, 0.0, 1.5), different);
  ASSERT_EQ(different.size(), points.size());
  std::size_t equal = 0;
  for (std::size_t i = 0; i < different.size(); ++i) equal += different[i] == points[i] ? 1u : 0u;
  EXPECT_LT(equal, points.size() / 10);
}

TEST(LidarSimulator, QuantisesRangesToTheDistanceResolution) {
  const TerrainWorld world = plane_world(60.0, 0.5, 0.0, 0.0, 0.0);
  LidarSimulatorParams params = offroad::vlp32c_lidar_simulator_params();  // noise and the 4 mm quantum
  params.max_range_m = 50.0;
  LidarSimulator lidar(params);
  std::vector<Eigen::Vector3f> points;
  lidar.scan(world, at(0.0, 0.0, 1.08), points);
  ASSERT_FALSE(points.empty());
  for (std::size_t i = 0; i < points.size(); i += 97) {
    const double q = static_cast<double>(points[i].norm()) / 0.004;
    EXPECT_NEAR(q, std::round(q), 2e-3 * q / 1000.0 + 1e-3) << i;
  }
}

TEST(LidarSimulator, MotionDuringTheSweepUsesThePoseOfEachFiring) {
  // On a tilted plane, a point read in the wrong sensor frame lands off the ground.
  const double slope = 0.1;
  const TerrainWorld world = plane_world(60.0, 0.5, slope, 0.0, 0.0);
  LidarSimulator lidar(noiseless());
  std::vector<Eigen::Vector3f> points;
  const Eigen::Isometry3d start = at(0.0, 0.0, 1.2, 0.0), end = at(1.0, 0.3, 1.3, 0.2);
  lidar.scan(world, start, end, points);
  ASSERT_GT(points.size(), 10000u);
  double worst_moving = 0.0, worst_static = 0.0;
  const double step = offroad::deg_to_rad(0.2);
  for (const auto& p : points) {
    const int b = beam_of(p);
    // Recover the firing from the point's azimuth in its own frame.
    const double azimuth = std::atan2(static_cast<double>(p.y()), static_cast<double>(p.x())) -
                           kVlp32c.azimuth_offset_rad[static_cast<std::size_t>(b)];
    const int column = offroad::positive_mod(static_cast<int>(std::lround(azimuth / step)), 1800);
    const double f = column / 1800.0;
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = Eigen::AngleAxisd(0.2 * f, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    pose.translation() = (1.0 - f) * start.translation() + f * end.translation();
    const Eigen::Vector3d w = pose * p.cast<double>();
    worst_moving = std::max(worst_moving, std::abs(w.z() - slope * w.x()));
    const Eigen::Vector3d s = start * p.cast<double>();
    worst_static = std::max(worst_static, std::abs(s.z() - slope * s.x()));
  }
  EXPECT_LT(worst_moving, 2e-4);
  EXPECT_GT(worst_static, 0.05);
  // With start == end the moving sweep is the fixed one.
  std::vector<Eigen::Vector3f> fixed, moving;
  lidar.scan(world, start, fixed);
  lidar.scan(world, start, start, moving);
  EXPECT_EQ(fixed, moving);
}

TEST(LidarSimulator, ScenarioScanSeesObstaclesAndGround) {
  const auto scenario = offroad::sim::make_scenario("forest", offroad::warthog_scenario_params());
  LidarSimulator lidar(offroad::vlp32c_lidar_simulator_params());
  std::vector<Eigen::Vector3f> points;
  Eigen::Isometry3d sensor =
      at(scenario.start.x, scenario.start.y, scenario.world.ground_height(scenario.start.x, scenario.start.y) + 1.08);
  const auto stats = lidar.scan(scenario.world, sensor, points);
  int above = 0;
  for (const auto& p : points) above += p.z() > 0.0f ? 1 : 0;  // only trunks rise above the sensor
  EXPECT_GT(stats.returns, 30000);
  EXPECT_GT(above, 1000);
}

TEST(LidarSimulator, RejectsBadParameters) {
  LidarSimulatorParams p = offroad::vlp32c_lidar_simulator_params();
  p.azimuth_offset_rad.pop_back();
  try {
    LidarSimulator bad(p);
    FAIL();
  } catch (const offroad::InvalidParameter& e) {
    EXPECT_EQ(e.parameter(), "azimuth_offset_rad");
  }
  p = offroad::vlp32c_lidar_simulator_params();
  p.max_range_m = 0.1;
  EXPECT_THROW(LidarSimulator{p}, offroad::InvalidParameter);
  p = offroad::vlp32c_lidar_simulator_params();
  p.azimuth_step_deg = 0.0;
  EXPECT_THROW(LidarSimulator{p}, offroad::InvalidParameter);
}

// The sensor has no default: each field left unset is named, so nobody simulates a made-up lidar;
// the VLP-32C preset sets them from hardware.hpp as the sensor's calibration and datasheet give.
TEST(LidarSimulator, UnsetSensorFieldsAreRejectedByName) {
  const LidarSimulatorParams vlp32c = offroad::vlp32c_lidar_simulator_params();
  EXPECT_NO_THROW(vlp32c.validate());
  EXPECT_EQ(vlp32c.elevation_rad, std::vector<double>(kVlp32c.elevation_rad.begin(), kVlp32c.elevation_rad.end()));
  EXPECT_EQ(vlp32c.azimuth_offset_rad,
            std::vector<double>(kVlp32c.azimuth_offset_rad.begin(), kVlp32c.azimuth_offset_rad.end()));
  EXPECT_EQ(vlp32c.azimuth_step_deg, kVlp32c.azimuth_step_deg);
  EXPECT_EQ(vlp32c.rotation_rate_hz, kVlp32c.rotation_rate_hz);
  EXPECT_EQ(vlp32c.min_range_m, kVlp32c.min_range_m);
  EXPECT_EQ(vlp32c.max_range_m, kVlp32c.max_range_m);
  EXPECT_EQ(vlp32c.range_noise_stddev_m, 0.5 * kVlp32c.range_accuracy_m);
  EXPECT_EQ(vlp32c.range_resolution_m, kVlp32c.distance_resolution_m);
  EXPECT_EQ(offroad::sim::test::rejected_unset_field(LidarSimulatorParams{}), "elevation_rad");
  offroad::sim::test::expect_each_unset_field_named(
      vlp32c, {{&LidarSimulatorParams::azimuth_step_deg, "azimuth_step_deg"},
               {&LidarSimulatorParams::rotation_rate_hz, "rotation_rate_hz"},
               {&LidarSimulatorParams::min_range_m, "min_range_m"},
               {&LidarSimulatorParams::max_range_m, "max_range_m"},
               {&LidarSimulatorParams::range_noise_stddev_m, "range_noise_stddev_m"},
               {&LidarSimulatorParams::range_resolution_m, "range_resolution_m"}});
}

}  // namespace
