// Ros2NodeLogic (examples/ros2/node_logic.hpp), the ROS-free half of the node of docs/ros2.md,
// driven with message-shaped structs (examples/ros2/messages.hpp): clouds laid out as the
// Velodyne driver publishes them map exactly as points fed to the pipeline directly; the map
// messages carry the exporters' bytes and geometry; odometry and IMU reach the EKF; a goal gives
// a path and a command; a closed loop on the simulator from messages only reaches its goal; bad
// messages are skipped and counted.
#include <gtest/gtest.h>

#include <Eigen/Core>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>

#include "offroad/core/error.hpp"
#include "offroad/core/sensor_mount.hpp"
#include "offroad/costmap/ros_export.hpp"
#include "offroad/estimation/planar_fusion.hpp"
#include "offroad/presets/warthog_vlp32c/hardware.hpp"
#include "offroad/presets/warthog_vlp32c/pipeline.hpp"
#include "offroad/presets/warthog_vlp32c/simulator.hpp"
#include "offroad/sim/lidar_simulator.hpp"
#include "offroad/sim/scenario.hpp"
#include "offroad/sim/vehicle_simulator.hpp"
#include "offroad_test_data.hpp"
#include "ros2/messages.hpp"
#include "ros2/node_logic.hpp"

namespace {

namespace msgs = offroad::examples::ros2_msgs;
using offroad::examples::Ros2NodeLogic;
using offroad::examples::Ros2NodeParams;

constexpr std::int32_t kRos2TestEpochSec = 1'700'000'000;

/// A stamp `t_s` seconds after the test's epoch (nanoseconds rounded).
msgs::builtin_interfaces::Time ros2_stamp(double t_s) {
  msgs::builtin_interfaces::Time s;
  const double whole = std::floor(t_s);
  long long ns = std::llround((t_s - whole) * 1e9);
  long long sec = static_cast<long long>(whole);
  if (ns >= 1'000'000'000LL) {
    ++sec;
    ns -= 1'000'000'000LL;
  }
  s.sec = static_cast<std::int32_t>(kRos2TestEpochSec + sec);
  s.nanosec = static_cast<std::uint32_t>(ns);
  return s;
}

msgs::geometry_msgs::Quaternion ros2_quaternion(double roll, double pitch, double yaw) {
  const Eigen::Quaterniond q = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX());
  msgs::geometry_msgs::Quaternion out;
  out.x = q.x();
  out.y = q.y();
  out.z = q.z();
  out.w = q.w();
  return out;
}

template <typename T>
void ros2_put(std::vector<std::uint8_t>& data, std::size_t at, T value) {
  std::memcpy(data.data() + at, &value, sizeof(T));
}

/// The cloud as the Velodyne driver publishes it: x, y, z, intensity FLOAT32 at 0, 4, 8, 16,
/// ring UINT16 at 20, time FLOAT32 at 24, point_step 32, one row. Every `nan_every`-th point
/// (0: none) is a NaN "no return" inserted before it (is_dense false then).
msgs::sensor_msgs::PointCloud2 velodyne_cloud(const std::vector<Eigen::Vector3f>& points, double t_s,
                                              const char* frame = "velodyne", std::size_t nan_every = 0) {
  using F = msgs::sensor_msgs::PointField;
  msgs::sensor_msgs::PointCloud2 c;
  c.header.stamp = ros2_stamp(t_s);
  c.header.frame_id = frame;
  c.fields = {{"x", 0, F::FLOAT32, 1},          {"y", 4, F::FLOAT32, 1},    {"z", 8, F::FLOAT32, 1},
              {"intensity", 16, F::FLOAT32, 1}, {"ring", 20, F::UINT16, 1}, {"time", 24, F::FLOAT32, 1}};
  c.point_step = 32;
  c.is_dense = nan_every == 0;
  std::vector<Eigen::Vector3f> laid_out;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (nan_every != 0 && i % nan_every == 0) laid_out.emplace_back(nan, nan, nan);
    laid_out.push_back(points[i]);
  }
  c.height = 1;
  c.width = static_cast<std::uint32_t>(laid_out.size());
  c.row_step = c.width * c.point_step;
  c.data.assign(static_cast<std::size_t>(c.row_step), 0xAB);  // padding bytes hold garbage
  for (std::size_t i = 0; i < laid_out.size(); ++i) {
    const std::size_t at = i * c.point_step;
    ros2_put(c.data, at + 0, laid_out[i].x());
    ros2_put(c.data, at + 4, laid_out[i].y());
    ros2_put(c.data, at + 8, laid_out[i].z());
    ros2_put(c.data, at + 16, 10.0f);
    ros2_put(c.data, at + 20, static_cast<std::uint16_t>(i % 32));
    ros2_put(c.data, at + 24, static_cast<float>(i) * 1e-6f);
  }
  return c;
}

msgs::nav_msgs::Odometry ros2_odometry(double t_s, const offroad::Pose2d& pose, double z_m, double v_mps,
                                       double omega_radps, double var_v, double var_w) {
  msgs::nav_msgs::Odometry o;
  o.header.stamp = ros2_stamp(t_s);
  o.header.frame_id = "odom";
  o.child_frame_id = "base_link";
  o.pose.pose.position.x = pose.x;
  o.pose.pose.position.y = pose.y;
  o.pose.pose.position.z = z_m;
  o.pose.pose.orientation = ros2_quaternion(0.0, 0.0, pose.yaw);
  o.twist.twist.linear.x = v_mps;
  o.twist.twist.angular.z = omega_radps;
  o.twist.covariance[0] = var_v;
  o.twist.covariance[35] = var_w;
  return o;
}

msgs::sensor_msgs::Imu ros2_imu(double t_s, double roll, double pitch, double yaw, double rate_radps, double var_rate,
                                double var_yaw) {
  msgs::sensor_msgs::Imu m;
  m.header.stamp = ros2_stamp(t_s);
  m.header.frame_id = "imu_link";
  m.orientation = ros2_quaternion(roll, pitch, yaw);
  m.orientation_covariance[0] = m.orientation_covariance[4] = 1e-6;
  m.orientation_covariance[8] = var_yaw;
  m.angular_velocity.z = rate_radps;
  m.angular_velocity_covariance[8] = var_rate;
  return m;
}

msgs::geometry_msgs::PoseStamped ros2_goal(double x, double y, const char* frame) {
  msgs::geometry_msgs::PoseStamped g;
  g.header.frame_id = frame;
  g.pose.position.x = x;
  g.pose.position.y = y;
  return g;
}

/// Three scans of the `cones` world (seed 1) from the stationary simulated Warthog at its start,
/// fed to `logic` as messages (odometry, then a Velodyne-layout cloud, at t = 0, 0.1, 0.2) and,
/// when `direct` is given, to that pipeline as points with the same EKF inputs.
struct Ros2ScanFeed {
  offroad::sim::Scenario scenario;
  offroad::sim::VehicleSimulator car;
  std::vector<std::vector<Eigen::Vector3f>> scans;

  explicit Ros2ScanFeed(std::uint64_t seed)
      : scenario(make_world(seed)), car(scenario.world, scenario.start, vehicle(seed)) {
    offroad::sim::LidarSimulatorParams lp = offroad::vlp32c_lidar_simulator_params();
    lp.seed = seed + 1000;
    offroad::sim::LidarSimulator lidar(lp);
    scans.resize(3);
    for (auto& s : scans) lidar.scan(scenario.world, car.world_from_sensor(offroad::hardware::kWarthogLidarMount), s);
  }

  void feed(Ros2NodeLogic& logic, offroad::WarthogVlp32cPipeline* direct, std::size_t nan_every = 0) const {
    const offroad::Pose2d& p = scenario.start;
    const double z = car.state().z_m;
    for (std::size_t k = 0; k < scans.size(); ++k) {
      const double t = 0.1 * static_cast<double>(k);
      const auto odo = ros2_odometry(t, p, z, 0.0, 0.0, 0.01, 0.04);
      logic.on_odometry(odo);
      const double t_s = logic.seconds(odo.header.stamp);
      if (direct != nullptr) {
        if (k == 0) {
          // The logic's documented start: the first odometry's pose, the params' deviations.
          const Ros2NodeParams& rp = logic.params();
          offroad::PlanarModel::State x0;
          x0 << p.x, p.y, offroad::examples::yaw_of(odo.pose.pose.orientation), 0.0, 0.0;
          offroad::PlanarModel::Covariance p0 = offroad::PlanarModel::Covariance::Zero();
          p0.diagonal() << rp.initial_position_stddev_m * rp.initial_position_stddev_m,
              rp.initial_position_stddev_m * rp.initial_position_stddev_m,
              rp.initial_yaw_stddev_rad * rp.initial_yaw_stddev_rad, rp.odometry_speed_variance,
              rp.odometry_yaw_rate_variance;
          direct->fusion().reset(t_s, x0, p0);
        } else {
          direct->fusion().add_odometry(t_s, 0.0, 0.0, Eigen::Vector2d(0.01, 0.04).asDiagonal());
        }
        EXPECT_TRUE(direct->add_scan(t_s, scans[k], z));
      }
      EXPECT_TRUE(logic.on_point_cloud(velodyne_cloud(scans[k], t, "velodyne", nan_every)));
    }
  }

  static offroad::sim::Scenario make_world(std::uint64_t seed) {
    offroad::sim::ScenarioParams sp = offroad::warthog_scenario_params();
    sp.seed = seed;
    return offroad::sim::make_scenario("cones", sp);
  }
  static offroad::sim::VehicleSimulatorParams vehicle(std::uint64_t seed) {
    offroad::sim::VehicleSimulatorParams vp = offroad::warthog_vehicle_simulator_params();
    vp.seed = seed;
    return vp;
  }
};

bool same_cost_bits(const offroad::CostView& a, const offroad::CostView& b) {
  if (a.width() != b.width() || a.height() != b.height()) return false;
  for (int iy = 0; iy < a.height(); ++iy) {
    if (std::memcmp(a.row(iy), b.row(iy), sizeof(float) * static_cast<std::size_t>(a.width())) != 0) return false;
  }
  return true;
}

TEST(Ros2NodeLogic, VelodyneCloudsMapLikeDirectPointsBitForBit) {
  const std::uint64_t seed = 1;
  OFFROAD_PRINT_SEED(seed);
  const Ros2ScanFeed feed(seed);
  Ros2NodeLogic logic;
  offroad::WarthogVlp32cPipelineParams direct_params = logic.params().preset;
  direct_params.pipeline.base_from_sensor = offroad::to_isometry(offroad::hardware::kWarthogLidarMount);
  offroad::WarthogVlp32cPipeline direct(direct_params);
  feed.feed(logic, &direct);
  Ros2NodeLogic with_nans;  // the same scans with NaN "no return" points between them
  feed.feed(with_nans, nullptr, 7);

  const offroad::CostView a = direct.mapper().cost_view();
  const offroad::CostView b = logic.pipeline().mapper().cost_view();
  EXPECT_EQ(a.geometry().origin_x_m(), b.geometry().origin_x_m());
  EXPECT_EQ(a.geometry().origin_y_m(), b.geometry().origin_y_m());
  EXPECT_TRUE(same_cost_bits(a, b));
  EXPECT_TRUE(same_cost_bits(a, with_nans.pipeline().mapper().cost_view()));
  EXPECT_EQ(logic.counters().clouds_mapped, 3u);
  // The scans saw cones: the map is not trivially equal.
  int lethal = 0;
  for (int iy = 0; iy < a.height(); ++iy)
    for (int ix = 0; ix < a.width(); ++ix) lethal += offroad::is_lethal(a(ix, iy)) ? 1 : 0;
  EXPECT_GT(lethal, 0);
}

TEST(Ros2NodeLogic, MapMessagesCarryTheExportersOutput) {
  const Ros2ScanFeed feed(1);
  Ros2NodeLogic logic;
  feed.feed(logic, nullptr);
  const offroad::WarthogTerrainMapper& mapper = logic.pipeline().mapper();
  const offroad::RosGridGeometry g = offroad::ros_grid_geometry(mapper.geometry());
  ASSERT_EQ(g.width, 512u);
  const auto last_stamp = ros2_stamp(0.2);

  msgs::nav_msgs::OccupancyGrid grid;
  logic.fill_occupancy_grid(grid);
  std::vector<std::int8_t> expected_grid(g.cells());
  offroad::export_occupancy_grid(mapper, logic.params().cost_mapping, expected_grid.data(), expected_grid.size());
  EXPECT_EQ(grid.data, expected_grid);
  EXPECT_EQ(grid.header.frame_id, "odom");
  EXPECT_EQ(grid.header.stamp.sec, last_stamp.sec);
  EXPECT_EQ(grid.header.stamp.nanosec, last_stamp.nanosec);
  EXPECT_EQ(grid.info.resolution, 0.2f);
  EXPECT_EQ(grid.info.width, 512u);
  EXPECT_EQ(grid.info.height, 512u);
  EXPECT_EQ(grid.info.origin.position.x, g.origin_x_m);
  EXPECT_EQ(grid.info.origin.position.y, g.origin_y_m);
  EXPECT_EQ(grid.info.origin.orientation.w, 1.0);
  // docs/conventions.md: the vehicle (the map's frame is the odometry frame, anchored at the
  // start pose) sits in the centre cell of the vehicle-centred view.
  const double half = 256 * 0.2;
  EXPECT_LE(std::abs(g.origin_x_m + half - feed.scenario.start.x), 2.0);
  EXPECT_LE(std::abs(g.origin_y_m + half - feed.scenario.start.y), 2.0);

  msgs::nav2_msgs::Costmap costmap;
  logic.fill_costmap(costmap);
  std::vector<std::uint8_t> expected_costmap(g.cells());
  offroad::export_nav2_costmap(mapper, logic.params().cost_mapping, expected_costmap.data(), expected_costmap.size());
  EXPECT_EQ(costmap.data, expected_costmap);
  EXPECT_EQ(costmap.header.frame_id, "odom");
  EXPECT_EQ(costmap.header.stamp.sec, last_stamp.sec);
  EXPECT_EQ(costmap.metadata.resolution, 0.2f);
  EXPECT_EQ(costmap.metadata.size_x, 512u);
  EXPECT_EQ(costmap.metadata.size_y, 512u);
  EXPECT_EQ(costmap.metadata.origin.position.x, g.origin_x_m);
  EXPECT_EQ(costmap.metadata.origin.position.y, g.origin_y_m);
  std::size_t lethal = 0, unknown = 0;
  for (std::uint8_t c : costmap.data) {
    lethal += c == offroad::kNav2LethalObstacle ? 1 : 0;
    unknown += c == offroad::kNav2NoInformation ? 1 : 0;
  }
  EXPECT_GT(lethal, 0u);
  EXPECT_GT(unknown, 0u);  // beyond the lidar's range
}

TEST(Ros2NodeLogic, OdometryAndImuReachTheEkf) {
  // An arc at v = 2 m/s, omega = 0.25 rad/s from (3, -2, 0.4), 50 Hz for 4 s: the EKF's pose is
  // the unicycle's closed form; the IMU's roll and pitch pass through to the 3D pose.
  Ros2NodeLogic logic;
  const double v = 2.0, w = 0.25, x0 = 3.0, y0 = -2.0, yaw0 = 0.4, roll = 0.04, pitch = -0.02;
  const auto pose_at = [&](double t) {
    const double yaw = yaw0 + w * t;
    return offroad::Pose2d{x0 + v / w * (std::sin(yaw) - std::sin(yaw0)), y0 - v / w * (std::cos(yaw) - std::cos(yaw0)),
                           yaw};
  };
  for (int k = 0; k <= 200; ++k) {
    const double t = 0.02 * k;
    logic.on_odometry(ros2_odometry(t, pose_at(t), 0.0, v, w, 1e-4, 1e-4));
    logic.on_imu(ros2_imu(t, roll, pitch, pose_at(t).yaw, w, 1e-6, 1e-4));
  }
  const offroad::PlanarFusion& f = logic.pipeline().fusion();
  const offroad::Pose2d expected = pose_at(4.0);
  EXPECT_NEAR(f.pose().x, expected.x, 0.02);
  EXPECT_NEAR(f.pose().y, expected.y, 0.02);
  EXPECT_NEAR(offroad::wrap_angle(f.pose().yaw - expected.yaw), 0.0, 0.002);
  EXPECT_NEAR(f.roll(), roll, 1e-12);
  EXPECT_NEAR(f.pitch(), pitch, 1e-12);
  EXPECT_EQ(logic.counters().odometry, 201u);
  EXPECT_EQ(logic.counters().imu, 201u);
  EXPECT_EQ(f.count(offroad::PlanarSensor::kOdometry, offroad::MeasurementStatus::kAccepted), 200u);
  EXPECT_EQ(f.count(offroad::PlanarSensor::kYawRate, offroad::MeasurementStatus::kAccepted), 201u);
  EXPECT_EQ(f.count(offroad::PlanarSensor::kHeading, offroad::MeasurementStatus::kAccepted), 0u);  // not asked for
}

TEST(Ros2NodeLogic, NavSatFixesArePlacedAtTheDatum) {
  Ros2NodeParams p;
  p.use_gps = true;
  p.datum_latitude_deg = 47.0;
  p.datum_longitude_deg = 8.0;
  p.datum_altitude_m = 400.0;
  Ros2NodeLogic logic(p);
  const offroad::LocalEnuFrame enu(47.0, 8.0, 400.0);
  msgs::sensor_msgs::NavSatFix fix;
  fix.header.frame_id = "gps";
  fix.header.stamp = ros2_stamp(0.0);
  fix.latitude = 47.0001;
  fix.longitude = 8.0002;
  fix.altitude = 400.0;
  logic.on_nav_sat_fix(fix);  // before the first odometry: kept for the EKF's start
  EXPECT_EQ(logic.counters().before_start, 1u);
  logic.on_odometry(ros2_odometry(0.01, offroad::Pose2d{0.0, 0.0, 0.3}, 0.0, 0.0, 0.0, 0.01, 0.01));
  const Eigen::Vector3d e = enu.to_enu(47.0001, 8.0002, 400.0);
  EXPECT_GT(e.head<2>().norm(), 10.0);
  EXPECT_DOUBLE_EQ(logic.pipeline().fusion().pose().x, e.x());
  EXPECT_DOUBLE_EQ(logic.pipeline().fusion().pose().y, e.y());
  fix.header.stamp = ros2_stamp(0.2);
  fix.latitude = 47.000101;
  fix.position_covariance_type = msgs::sensor_msgs::NavSatFix::COVARIANCE_TYPE_DIAGONAL_KNOWN;
  fix.position_covariance[0] = fix.position_covariance[4] = 0.25;
  logic.on_nav_sat_fix(fix);
  fix.header.stamp = ros2_stamp(0.4);
  fix.status.status = msgs::sensor_msgs::NavSatStatus::STATUS_NO_FIX;
  logic.on_nav_sat_fix(fix);
  EXPECT_EQ(logic.counters().fixes, 1u);
  EXPECT_EQ(logic.counters().no_fix, 1u);
  EXPECT_EQ(logic.pipeline().fusion().count(offroad::PlanarSensor::kGps, offroad::MeasurementStatus::kAccepted), 1u);
  EXPECT_GT(logic.pipeline().fusion().pose().y, e.y());  // pulled towards the fix 1.1 cm north
}

TEST(Ros2NodeLogic, GoalGivesPathAndCommand) {
  const Ros2ScanFeed feed(1);
  Ros2NodeLogic logic;
  feed.feed(logic, nullptr);
  logic.on_goal(ros2_goal(0.0, 0.0, "base_link"));  // not a frame goals may be given in
  EXPECT_EQ(logic.counters().wrong_frame, 1u);
  EXPECT_FALSE(logic.pipeline().goal().has_value());
  const Eigen::Vector2d goal = feed.scenario.goal_m;
  logic.on_goal(ros2_goal(goal.x(), goal.y(), "map"));
  ASSERT_TRUE(logic.pipeline().goal().has_value());
  EXPECT_EQ(*logic.pipeline().goal(), goal);

  const offroad::examples::Ros2TimerResult r = logic.on_timer(ros2_stamp(0.2 + 1.0 / 30.0));
  EXPECT_TRUE(r.stepped);
  EXPECT_TRUE(r.map_changed);
  EXPECT_TRUE(r.path_changed);
  msgs::nav_msgs::Path path;
  logic.fill_path(path);
  ASSERT_FALSE(path.poses.empty());
  EXPECT_EQ(path.header.frame_id, "odom");
  EXPECT_EQ(path.poses.size(), logic.pipeline().path().result.points.size());
  const Eigen::Vector2d first(path.poses.front().pose.position.x, path.poses.front().pose.position.y);
  const Eigen::Vector2d start(feed.scenario.start.x, feed.scenario.start.y);
  EXPECT_LT((first - start).norm(), 0.5);
  const Eigen::Vector2d last(path.poses.back().pose.position.x, path.poses.back().pose.position.y);
  EXPECT_LT((last - goal).norm(), (start - goal).norm() - 20.0);  // heads for the goal
  msgs::geometry_msgs::Twist cmd;
  logic.fill_cmd_vel(cmd);
  EXPECT_EQ(logic.command().status, offroad::PipelineStatus::kDriving);
  EXPECT_GT(cmd.linear.x, 0.0);
  EXPECT_EQ(cmd.linear.x, logic.command().speed_mps);
  EXPECT_EQ(cmd.angular.z, logic.command().yaw_rate_radps);

  // A goal in the odometry frame is moved into the world with world_from_local.
  logic.on_goal(ros2_goal(10.0, 2.0, "odom"));
  const offroad::Pose2d wfl = logic.pipeline().telemetry().world_from_local;
  const Eigen::Vector2d expected = offroad::transform_point(wfl, Eigen::Vector2d(10.0, 2.0));
  EXPECT_NEAR((*logic.pipeline().goal() - expected).norm(), 0.0, 1e-12);
  EXPECT_EQ(logic.counters().goals, 2u);
}

TEST(Ros2NodeLogic, BadMessagesAreSkippedAndCounted) {
  const Ros2ScanFeed feed(1);
  const std::vector<Eigen::Vector3f>& scan = feed.scans[0];
  Ros2NodeLogic logic;
  const offroad::Pose2d p = feed.scenario.start;
  const double z = feed.car.state().z_m;
  EXPECT_FALSE(logic.on_point_cloud(velodyne_cloud(scan, 0.0)));  // before the EKF started
  EXPECT_EQ(logic.counters().before_start, 1u);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  logic.on_odometry(ros2_odometry(0.01, offroad::Pose2d{nan, 0.0, 0.0}, z, 0.0, 0.0, 0.01, 0.04));  // no NaN start
  EXPECT_FALSE(logic.pipeline().fusion().initialized());
  logic.on_odometry(ros2_odometry(0.05, p, z, 0.0, 0.0, 0.01, 0.04));
  logic.on_goal(ros2_goal(nan, 1.0, "map"));
  EXPECT_FALSE(logic.pipeline().goal().has_value());
  EXPECT_FALSE(logic.on_point_cloud(velodyne_cloud(scan, 0.1, "os_sensor")));  // wrong frame
  EXPECT_TRUE(logic.on_point_cloud(velodyne_cloud(scan, 0.1)));
  EXPECT_FALSE(logic.on_point_cloud(velodyne_cloud(scan, 0.05)));  // stamp going backwards
  EXPECT_FALSE(logic.on_point_cloud(velodyne_cloud(scan, 0.1)));   // the same stamp again
  auto truncated = velodyne_cloud(scan, 0.2);
  truncated.data.resize(truncated.data.size() - 1);  // data shorter than row_step x height
  EXPECT_FALSE(logic.on_point_cloud(truncated));
  auto no_z = velodyne_cloud(scan, 0.3);
  no_z.fields.erase(no_z.fields.begin() + 2);  // no z field
  EXPECT_FALSE(logic.on_point_cloud(no_z));
  auto past_step = velodyne_cloud(scan, 0.35);
  past_step.fields[5].offset = 30;  // a FLOAT32 at 30 ends past point_step 32
  EXPECT_FALSE(logic.on_point_cloud(past_step));
  auto odo = ros2_odometry(0.4, p, z, 0.0, 0.0, 0.01, 0.04);
  odo.child_frame_id = "odom";
  logic.on_odometry(odo);                                              // wrong frame
  logic.on_odometry(ros2_odometry(0.02, p, z, 0.0, 0.0, 0.01, 0.04));  // older than the last one
  auto imu = ros2_imu(0.4, 0.0, 0.0, 0.0, 0.0, 1e-6, 1e-4);
  imu.header.frame_id = "base_footprint";
  logic.on_imu(imu);  // wrong frame
  logic.on_odometry(ros2_odometry(0.45, p, z, 0.0, 0.0, 0.01, 0.04));
  EXPECT_TRUE(logic.on_point_cloud(velodyne_cloud(scan, 0.5)));  // the stream goes on
  EXPECT_TRUE(logic.on_timer(ros2_stamp(0.5)).stepped);
  EXPECT_FALSE(logic.on_timer(ros2_stamp(0.4)).stepped);  // the clock going backwards

  const offroad::examples::Ros2NodeCounters& c = logic.counters();
  EXPECT_EQ(c.before_start, 1u);
  EXPECT_EQ(c.wrong_frame, 3u);
  EXPECT_EQ(c.stamp_not_newer, 4u);
  EXPECT_EQ(c.malformed_cloud, 3u);
  EXPECT_EQ(c.non_finite, 2u);
  EXPECT_EQ(c.clouds_mapped, 2u);
  EXPECT_EQ(c.odometry, 2u);
  EXPECT_EQ(c.imu, 0u);
  EXPECT_EQ(logic.pipeline().fusion().count(offroad::PlanarSensor::kOdometry, offroad::MeasurementStatus::kAccepted),
            1u);
}

/// The closed loop of examples/common/closed_loop.hpp with messages only between the simulator
/// and the logic: the lidar's clouds (Velodyne layout, lidar frame), a wheel odometry that
/// integrates its own twist (REP 105's odom), the IMU (rate, roll, pitch and the heading as the
/// orientation's yaw), the goal as a PoseStamped; the Twist drives the simulated Warthog.
struct Ros2ClosedLoop {
  offroad::sim::Scenario scenario = Ros2ScanFeed::make_world(1);
  offroad::sim::VehicleSimulator car{scenario.world, scenario.start, Ros2ScanFeed::vehicle(1)};
  offroad::Pose2d wheel_odom = scenario.start;

  void send_odometry_and_imu(Ros2NodeLogic& logic, const offroad::sim::VehicleMeasurements& m, double dt) {
    const auto& o = m.odometry;
    wheel_odom = offroad::Pose2d{wheel_odom.x + o.speed_mps * dt * std::cos(wheel_odom.yaw),
                                 wheel_odom.y + o.speed_mps * dt * std::sin(wheel_odom.yaw),
                                 offroad::wrap_angle(wheel_odom.yaw + o.yaw_rate_radps * dt)};
    // The standard deviations run_closed_loop() tells the EKF (ClosedLoopOptions' defaults).
    const double sv = 0.05 + 0.05 * std::abs(o.speed_mps);
    logic.on_odometry(
        ros2_odometry(o.time_s, wheel_odom, car.state().z_m, o.speed_mps, o.yaw_rate_radps, sv * sv, 0.2 * 0.2));
    const auto& vp = car.params();
    logic.on_imu(ros2_imu(m.imu.time_s, m.imu.roll_rad, m.imu.pitch_rad, m.heading.yaw_rad, m.imu.yaw_rate_radps,
                          vp.imu_yaw_rate_stddev_radps * vp.imu_yaw_rate_stddev_radps + 1e-6,
                          vp.heading_stddev_rad * vp.heading_stddev_rad + 1e-8));
  }
};

TEST(Ros2NodeLogic, ClosedLoopFromMessagesReachesTheGoal) {
#ifndef NDEBUG
  GTEST_SKIP() << "closed-loop drive runs in Release builds only (minutes under Debug/ASan)";
#else
  const std::uint64_t seed = 1;
  OFFROAD_PRINT_SEED(seed);
  Ros2NodeParams params;
  params.preset = offroad::warthog_vlp32c_pipeline_params(3.0);
  params.fuse_imu_heading = true;  // the simulator's world is its own ENU frame
  Ros2NodeLogic logic(params);
  Ros2ClosedLoop loop;
  offroad::sim::LidarSimulatorParams lp = offroad::vlp32c_lidar_simulator_params();
  lp.seed = seed + 1000;
  offroad::sim::LidarSimulator lidar(lp);
  std::vector<Eigen::Vector3f> points;
  logic.on_odometry(ros2_odometry(0.0, loop.wheel_odom, loop.car.state().z_m, 0.0, 0.0, 0.0025, 0.04));
  logic.on_goal(ros2_goal(loop.scenario.goal_m.x(), loop.scenario.goal_m.y(), "map"));
  const double dt = 1.0 / 30.0;
  bool arrived = false;
  msgs::geometry_msgs::Twist cmd;
  long k = 0;
  for (; k < 40 * 30 && !arrived; ++k) {
    const double t = static_cast<double>(k) * dt;
    if (k % 3 == 0) {
      lidar.scan(loop.scenario.world, loop.car.world_from_sensor(offroad::hardware::kWarthogLidarMount), points);
      logic.on_point_cloud(velodyne_cloud(points, t));
    }
    logic.on_timer(ros2_stamp(t));
    arrived = logic.command().status == offroad::PipelineStatus::kArrived;
    logic.fill_cmd_vel(cmd);
    for (int s = 0; s < 3; ++s)
      loop.send_odometry_and_imu(logic, loop.car.step(cmd.linear.x, cmd.angular.z, dt / 3.0), dt / 3.0);
    if (loop.car.collisions() > 0) break;
  }
  const Eigen::Vector2d at(loop.car.state().pose.x, loop.car.state().pose.y);
  std::printf("[ ros2     ] arrived=%d after %.2f s, %d collisions, %.2f m from the goal, %llu clouds mapped\n",
              arrived ? 1 : 0, static_cast<double>(k) * dt, loop.car.collisions(), (at - loop.scenario.goal_m).norm(),
              static_cast<unsigned long long>(logic.counters().clouds_mapped));
  EXPECT_TRUE(arrived);
  EXPECT_EQ(loop.car.collisions(), 0);
  EXPECT_LT((at - loop.scenario.goal_m).norm(), logic.params().preset.pipeline.goal_tolerance_m + 1.0);
  const offroad::examples::Ros2NodeCounters& c = logic.counters();
  EXPECT_EQ(c.wrong_frame + c.stamp_not_newer + c.malformed_cloud, 0u);
  EXPECT_GT(c.clouds_mapped, 50u);
  EXPECT_EQ(c.clouds_not_mapped, 0u);
#endif
}

TEST(Ros2NodeLogic, ParametersAreValidated) {
  Ros2NodeParams p;
  p.lidar_frame.clear();
  EXPECT_THROW(Ros2NodeLogic{p}, offroad::InvalidParameter);
  p = Ros2NodeParams();
  p.odom_frame = "map";
  EXPECT_THROW(Ros2NodeLogic{p}, offroad::InvalidParameter);
  p = Ros2NodeParams();
  p.cost_mapping.max_cost = p.cost_mapping.free_cost;
  EXPECT_THROW(Ros2NodeLogic{p}, offroad::InvalidParameter);
  p = Ros2NodeParams();
  p.imu_yaw_rate_variance = 0.0;
  EXPECT_THROW(Ros2NodeLogic{p}, offroad::InvalidParameter);
}

}  // namespace
