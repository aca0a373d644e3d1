#pragma once
// Ros2NodeLogic: everything the ROS 2 node of docs/ros2.md does except the rclcpp calls. The
// Warthog preset pipeline (WarthogVlp32cPipeline) fed from messages — sensor_msgs/PointCloud2,
// nav_msgs/Odometry, sensor_msgs/Imu, sensor_msgs/NavSatFix, geometry_msgs/PoseStamped — and read
// back into messages — geometry_msgs/Twist, nav_msgs/OccupancyGrid, nav2_msgs/Costmap,
// nav_msgs/Path. Every member function that takes or fills a message is a template over the
// message type and uses only its member names, so the node hands it the rclcpp messages as they
// arrive and the tests hand it the plain structs of messages.hpp: the same code runs in both.
//
// Frames (REP 103 / REP 105 onto docs/conventions.md): `map_frame` is the pipeline's world frame
// (the EKF's: GPS, goals), `odom_frame` its odometry frame (the cost map and the path),
// `base_frame` the vehicle base (our base_footprint: the ground point under the centre, x forward,
// y left, z up), `lidar_frame` the sensor frame the clouds arrive in, placed on the base by
// `lidar_mount`. Bad messages (a wrong frame_id, a stamp not newer than the previous one of its
// stream, a malformed cloud) are skipped and counted (Ros2NodeCounters), never fatal.
#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>

#include "offroad/compose/pipeline.hpp"
#include "offroad/core/error.hpp"
#include "offroad/core/point_cloud2_view.hpp"
#include "offroad/core/pose2.hpp"
#include "offroad/core/sensor_mount.hpp"
#include "offroad/costmap/ros_export.hpp"
#include "offroad/estimation/planar_fusion.hpp"
#include "offroad/presets/warthog_vlp32c/hardware.hpp"
#include "offroad/presets/warthog_vlp32c/pipeline.hpp"

namespace offroad::examples {

/// The node's settings (docs/ros2.md, "Parameters", maps each onto a ROS parameter).
struct Ros2NodeParams {
  /// Frame names: frame_id of the published maps and path, of accepted goals, of the base (the
  /// odometry's child_frame_id), of the lidar's clouds, the IMU's and the GPS receiver's messages.
  std::string odom_frame = "odom";
  std::string map_frame = "map";
  std::string base_frame = "base_link";
  std::string lidar_frame = "velodyne";
  std::string imu_frame = "imu_link";
  std::string gps_frame = "gps";
  /// The pipeline: the Warthog preset (its speed, map, planner and tracker numbers).
  WarthogVlp32cPipelineParams preset = warthog_vlp32c_pipeline_params();
  /// base_frame <- lidar_frame (the static transform); replaces preset.pipeline.base_from_sensor.
  SensorMount lidar_mount = hardware::kWarthogLidarMount;
  /// Fuse the IMU orientation's yaw as an absolute heading (an ENU yaw, REP 103): only when the
  /// world frame is ENU-aligned (with GPS, or a start pose given in ENU).
  bool fuse_imu_heading = false;
  /// Fuse NavSatFix messages, placed in the local ENU frame tangent at the datum.
  bool use_gps = false;
  double datum_latitude_deg = 0.0;
  double datum_longitude_deg = 0.0;
  double datum_altitude_m = 0.0;
  /// Variances used where a message's covariance is zero (unknown).
  double odometry_speed_variance = 0.05 * 0.05;
  double odometry_yaw_rate_variance = 0.2 * 0.2;
  double imu_yaw_rate_variance = 0.005 * 0.005;
  double imu_heading_variance = 0.01 * 0.01;
  double gps_variance_m2 = 0.5 * 0.5;
  /// Standard deviations of the EKF's start (at the first odometry message).
  double initial_position_stddev_m = 0.3;
  double initial_yaw_stddev_rad = 0.02;
  /// Our float costs onto Nav2's bytes.
  Nav2CostMapping cost_mapping;

  void validate() const {
    for (const std::string* f : {&odom_frame, &map_frame, &base_frame, &lidar_frame, &imu_frame, &gps_frame})
      require(!f->empty(), "Ros2NodeParams frame names", "must not be empty");
    require(odom_frame != map_frame, "odom_frame", "must differ from map_frame");
    const auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
    require(positive(odometry_speed_variance), "odometry_speed_variance", "must be finite and > 0");
    require(positive(odometry_yaw_rate_variance), "odometry_yaw_rate_variance", "must be finite and > 0");
    require(positive(imu_yaw_rate_variance), "imu_yaw_rate_variance", "must be finite and > 0");
    require(positive(imu_heading_variance), "imu_heading_variance", "must be finite and > 0");
    require(positive(gps_variance_m2), "gps_variance_m2", "must be finite and > 0");
    require(positive(initial_position_stddev_m), "initial_position_stddev_m", "must be finite and > 0");
    require(positive(initial_yaw_stddev_rad), "initial_yaw_stddev_rad", "must be finite and > 0");
    if (use_gps) static_cast<void>(LocalEnuFrame(datum_latitude_deg, datum_longitude_deg, datum_altitude_m));
    cost_mapping.validate();
    preset.validate();
  }
};

/// Messages taken and skipped, by reason. A skipped message changes nothing.
struct Ros2NodeCounters {
  std::uint64_t clouds_mapped = 0;      ///< handed to the pipeline and mapped
  std::uint64_t clouds_not_mapped = 0;  ///< handed to the pipeline, which skipped them (rate gate)
  std::uint64_t odometry = 0;           ///< odometry messages fused (or the one that started the EKF)
  std::uint64_t imu = 0;
  std::uint64_t fixes = 0;
  std::uint64_t goals = 0;
  std::uint64_t wrong_frame = 0;      ///< frame_id (child_frame_id for odometry) not the configured one
  std::uint64_t stamp_not_newer = 0;  ///< stamp not after the previous one of the same stream
  std::uint64_t malformed_cloud = 0;  ///< PointCloud2View rejected the cloud's description
  std::uint64_t before_start = 0;     ///< sensor messages before the EKF started (first odometry)
  std::uint64_t no_fix = 0;           ///< NavSatFix with status NO_FIX, or GPS disabled
  std::uint64_t non_finite = 0;       ///< a goal, or the pose the EKF would start at, with NaN / Inf
};

/// What one timer tick produced: which publications are due.
struct Ros2TimerResult {
  bool stepped = false;       ///< the pipeline ran (false: stamp not newer, or no EKF yet)
  bool map_changed = false;   ///< a scan was mapped since the last tick: publish the maps
  bool path_changed = false;  ///< A* ran in this tick: publish the path
};

/// Quaternion (any struct with x, y, z, w) to the R = Rz(yaw) Ry(pitch) Rx(roll) angles.
template <typename Q>
double yaw_of(const Q& q) {
  return std::atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z));
}
template <typename Q>
double pitch_of(const Q& q) {
  return std::asin(std::clamp(2.0 * (q.w * q.y - q.z * q.x), -1.0, 1.0));
}
template <typename Q>
double roll_of(const Q& q) {
  return std::atan2(2.0 * (q.w * q.x + q.y * q.z), 1.0 - 2.0 * (q.x * q.x + q.y * q.y));
}

/// The ROS-free half of the node (see the file comment).
class Ros2NodeLogic {
 public:
  explicit Ros2NodeLogic(const Ros2NodeParams& params = Ros2NodeParams())
      : params_(checked(params)),
        pipeline_(with_mount(params_)),
        enu_(params_.datum_latitude_deg, params_.datum_longitude_deg, params_.datum_altitude_m) {}

  /// sensor_msgs/PointCloud2 in lidar_frame: read in place and mapped with the EKF pose at its
  /// stamp. Returns true when the scan was mapped.
  template <typename Cloud>
  bool on_point_cloud(const Cloud& msg) {
    if (!frame_is(msg.header.frame_id, params_.lidar_frame) || !stamp_newer(cloud_t_, msg.header.stamp)) return false;
    std::optional<PointCloud2View> view;
    try {
      view.emplace(PointCloud2View::from_message(msg));
    } catch (const InvalidParameter&) {
      ++counters_.malformed_cloud;
      return false;
    }
    if (!pipeline_.fusion().initialized()) {
      ++counters_.before_start;
      return false;
    }
    if (!pipeline_.add_scan(cloud_t_, *view, base_z_m_)) {
      ++counters_.clouds_not_mapped;
      return false;
    }
    ++counters_.clouds_mapped;
    map_stamp_ = {msg.header.stamp.sec, msg.header.stamp.nanosec};
    map_changed_ = true;
    return true;
  }

  /// nav_msgs/Odometry of base_frame: its twist (v = linear.x, omega = angular.z, variances from
  /// the covariance's diagonal) is fused; the first one starts the EKF at its pose (with GPS, at
  /// the newest fix). The pose's z is the base height the scans are placed at.
  template <typename Odometry>
  void on_odometry(const Odometry& msg) {
    if (!frame_is(msg.child_frame_id, params_.base_frame) || !stamp_newer(odometry_t_, msg.header.stamp)) return;
    const auto& tw = msg.twist.twist;
    const auto& cov = msg.twist.covariance;
    Eigen::Matrix2d r = Eigen::Matrix2d::Zero();
    r(0, 0) = cov[0] > 0.0 ? cov[0] : params_.odometry_speed_variance;
    r(1, 1) = cov[35] > 0.0 ? cov[35] : params_.odometry_yaw_rate_variance;
    if (std::isfinite(msg.pose.pose.position.z)) base_z_m_ = msg.pose.pose.position.z;
    if (pipeline_.fusion().initialized()) {
      ++counters_.odometry;
      pipeline_.fusion().add_odometry(odometry_t_, tw.linear.x, tw.angular.z, r);  // the EKF counts bad values
      return;
    }
    const auto& p = msg.pose.pose;
    if (start_fusion(odometry_t_, Eigen::Vector2d(p.position.x, p.position.y), yaw_of(p.orientation), tw.linear.x,
                     tw.angular.z)) {
      ++counters_.odometry;
    }
  }

  /// sensor_msgs/Imu in imu_frame (taken as aligned with base_frame): angular_velocity.z as the
  /// yaw rate; the orientation's roll and pitch for the scans' 3D pose, and its yaw as a heading
  /// when fuse_imu_heading. orientation_covariance[0] = -1 (no orientation) uses the rate only.
  template <typename Imu>
  void on_imu(const Imu& msg) {
    if (!frame_is(msg.header.frame_id, params_.imu_frame) || !stamp_newer(imu_t_, msg.header.stamp)) return;
    const bool has_orientation = msg.orientation_covariance[0] != -1.0;
    if (has_orientation && std::isfinite(yaw_of(msg.orientation))) imu_yaw_rad_ = yaw_of(msg.orientation);
    if (!pipeline_.fusion().initialized()) {
      ++counters_.before_start;
      return;
    }
    ++counters_.imu;
    PlanarFusion& f = pipeline_.fusion();
    const double rate_var = msg.angular_velocity_covariance[8];
    f.add_yaw_rate(imu_t_, msg.angular_velocity.z, rate_var > 0.0 ? rate_var : params_.imu_yaw_rate_variance);
    if (!has_orientation) return;
    f.add_attitude(imu_t_, roll_of(msg.orientation), pitch_of(msg.orientation));
    const double yaw_var = msg.orientation_covariance[8];
    if (params_.fuse_imu_heading)
      f.add_heading(imu_t_, *imu_yaw_rad_, yaw_var > 0.0 ? yaw_var : params_.imu_heading_variance);
  }

  /// sensor_msgs/NavSatFix in gps_frame (use_gps only): latitude, longitude and altitude into the
  /// ENU frame at the datum; the covariance's east and north block when its type is known.
  template <typename Fix>
  void on_nav_sat_fix(const Fix& msg) {
    if (!frame_is(msg.header.frame_id, params_.gps_frame) || !stamp_newer(fix_t_, msg.header.stamp)) return;
    if (!params_.use_gps || msg.status.status < 0) {
      ++counters_.no_fix;
      return;
    }
    const Eigen::Vector3d enu = enu_.to_enu(msg.latitude, msg.longitude, msg.altitude);
    if (!enu.allFinite()) {
      ++counters_.non_finite;
      return;
    }
    fix_enu_m_ = enu.head<2>();
    if (!pipeline_.fusion().initialized()) {
      ++counters_.before_start;
      return;
    }
    ++counters_.fixes;
    Eigen::Matrix2d r = Eigen::Matrix2d::Identity() * params_.gps_variance_m2;
    if (msg.position_covariance_type != 0)
      r << msg.position_covariance[0], msg.position_covariance[1], msg.position_covariance[3],
          msg.position_covariance[4];
    pipeline_.fusion().add_gps(fix_t_, *fix_enu_m_, r);
  }

  /// geometry_msgs/PoseStamped in map_frame or odom_frame: its position becomes the goal (the
  /// planner's goals are points; the orientation is not used).
  template <typename PoseStamped>
  void on_goal(const PoseStamped& msg) {
    const bool in_map = msg.header.frame_id == params_.map_frame;
    if (!in_map && !frame_is(msg.header.frame_id, params_.odom_frame)) return;
    const Eigen::Vector2d p(msg.pose.position.x, msg.pose.position.y);
    if (!p.allFinite()) {
      ++counters_.non_finite;
      return;
    }
    const Pose2d world_from_local = pipeline_.telemetry().world_from_local;
    pipeline_.set_goal(in_map ? p : transform_point(world_from_local, p));
    ++counters_.goals;
  }

  /// The wall timer (control_rate_hz): one pipeline step at `stamp` (the node's clock).
  template <typename RosTime>
  Ros2TimerResult on_timer(const RosTime& stamp) {
    Ros2TimerResult out;
    if (!stamp_newer(timer_t_, stamp) || !pipeline_.fusion().initialized()) return out;
    command_ = pipeline_.step(timer_t_);
    out.stepped = true;
    out.map_changed = map_changed_;
    out.path_changed = command_.planned;
    map_changed_ = false;
    if (command_.planned) path_stamp_ = {stamp.sec, stamp.nanosec};
    return out;
  }

  /// geometry_msgs/Twist for cmd_vel: the last step's speed and yaw rate (zero when stopped).
  template <typename Twist>
  void fill_cmd_vel(Twist& msg) const {
    msg.linear.x = command_.speed_mps;
    msg.linear.y = msg.linear.z = 0.0;
    msg.angular.x = msg.angular.y = 0.0;
    msg.angular.z = command_.yaw_rate_radps;
  }

  /// nav_msgs/OccupancyGrid of the cost map (export_occupancy_grid) in odom_frame, stamped with
  /// the newest mapped scan's stamp.
  template <typename Grid>
  void fill_occupancy_grid(Grid& msg) const {
    const WarthogTerrainMapper& mapper = pipeline_.mapper();
    msg.data.resize(ros_grid_geometry(mapper.geometry()).cells());
    const RosGridGeometry g = export_occupancy_grid(mapper, params_.cost_mapping, msg.data.data(), msg.data.size());
    set_header(msg.header, map_stamp_);
    set_stamp(msg.info.map_load_time, map_stamp_);
    msg.info.resolution = static_cast<float>(g.resolution_m);
    msg.info.width = g.width;
    msg.info.height = g.height;
    set_origin(msg.info.origin, g);
  }

  /// nav2_msgs/Costmap of the cost map (export_nav2_costmap with cost_mapping) in odom_frame.
  template <typename Costmap>
  void fill_costmap(Costmap& msg) const {
    const WarthogTerrainMapper& mapper = pipeline_.mapper();
    msg.data.resize(ros_grid_geometry(mapper.geometry()).cells());
    const RosGridGeometry g = export_nav2_costmap(mapper, params_.cost_mapping, msg.data.data(), msg.data.size());
    set_header(msg.header, map_stamp_);
    set_stamp(msg.metadata.map_load_time, map_stamp_);
    set_stamp(msg.metadata.update_time, map_stamp_);
    msg.metadata.layer = "offroad";
    msg.metadata.resolution = static_cast<float>(g.resolution_m);
    msg.metadata.size_x = g.width;
    msg.metadata.size_y = g.height;
    set_origin(msg.metadata.origin, g);
  }

  /// nav_msgs/Path of the A* plan the controller follows, in odom_frame (empty without a plan);
  /// each pose faces the next point.
  template <typename Path>
  void fill_path(Path& msg) const {
    set_header(msg.header, path_stamp_);
    const PipelinePath& path = pipeline_.path();
    const std::size_t n = path.valid ? path.result.points.size() : 0;
    msg.poses.resize(n);
    const auto& points = path.result.points;
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector2d& p = points[i];
      // The last pose keeps the direction of the last segment (a one-point path faces +x).
      Eigen::Vector2d d = Eigen::Vector2d::Zero();
      if (i + 1 < n) {
        d = points[i + 1] - p;
      } else if (n > 1) {
        d = p - points[n - 2];
      }
      auto& pose = msg.poses[i];
      set_header(pose.header, path_stamp_);
      pose.pose.position.x = p.x();
      pose.pose.position.y = p.y();
      pose.pose.position.z = 0.0;
      const double yaw = d.squaredNorm() > 0.0 ? std::atan2(d.y(), d.x()) : 0.0;
      pose.pose.orientation.x = pose.pose.orientation.y = 0.0;
      pose.pose.orientation.z = std::sin(0.5 * yaw);
      pose.pose.orientation.w = std::cos(0.5 * yaw);
    }
  }

  const Ros2NodeParams& params() const { return params_; }
  const WarthogVlp32cPipeline& pipeline() const { return pipeline_; }
  const Ros2NodeCounters& counters() const { return counters_; }
  /// The last step's command (status, stages that ran).
  const PipelineCommand& command() const { return command_; }
  /// A stamp as the pipeline's time: seconds since the whole second of the first stamp seen (so
  /// that doubles keep nanoseconds; an absolute epoch of 1.7e9 s would keep only 0.2 us).
  template <typename RosTime>
  double seconds(const RosTime& stamp) {
    if (!epoch_sec_) epoch_sec_ = static_cast<std::int64_t>(stamp.sec);
    return static_cast<double>(static_cast<std::int64_t>(stamp.sec) - *epoch_sec_) +
           1e-9 * static_cast<double>(stamp.nanosec);
  }

 private:
  struct StoredStamp {
    std::int32_t sec = 0;
    std::uint32_t nanosec = 0;
  };

  static const Ros2NodeParams& checked(const Ros2NodeParams& p) {
    p.validate();
    return p;
  }
  static WarthogVlp32cPipelineParams with_mount(const Ros2NodeParams& p) {
    WarthogVlp32cPipelineParams preset = p.preset;
    preset.pipeline.base_from_sensor = to_isometry(p.lidar_mount);
    return preset;
  }

  bool frame_is(const std::string& frame_id, const std::string& expected) {
    if (frame_id == expected) return true;
    ++counters_.wrong_frame;
    return false;
  }
  /// Stores the stamp's time in `last_t` when it is after it; else counts the message as skipped.
  template <typename RosTime>
  bool stamp_newer(double& last_t, const RosTime& stamp) {
    const double t = seconds(stamp);
    if (t > last_t) {
      last_t = t;
      return true;
    }
    ++counters_.stamp_not_newer;
    return false;
  }

  /// The EKF's start: at `xy` (the newest fix instead when GPS is on and one arrived) and `yaw`
  /// (the IMU's when its heading is fused and one arrived), moving at (v, omega). False (counted)
  /// when any of it is not finite: the EKF would never recover from a NaN start.
  bool start_fusion(double t_s, Eigen::Vector2d xy, double yaw, double v_mps, double omega_radps) {
    if (params_.use_gps && fix_enu_m_) xy = *fix_enu_m_;
    if (params_.fuse_imu_heading && imu_yaw_rad_) yaw = *imu_yaw_rad_;
    if (!xy.allFinite() || !std::isfinite(yaw) || !std::isfinite(v_mps) || !std::isfinite(omega_radps)) {
      ++counters_.non_finite;
      return false;
    }
    PlanarModel::State x0;
    x0 << xy.x(), xy.y(), yaw, v_mps, omega_radps;
    PlanarModel::Covariance p0 = PlanarModel::Covariance::Zero();
    const double sp = params_.initial_position_stddev_m, sy = params_.initial_yaw_stddev_rad;
    p0.diagonal() << sp * sp, sp * sp, sy * sy, params_.odometry_speed_variance, params_.odometry_yaw_rate_variance;
    pipeline_.fusion().reset(t_s, x0, p0);
    return true;
  }

  template <typename Header>
  void set_header(Header& h, const StoredStamp& stamp) const {
    set_stamp(h.stamp, stamp);
    h.frame_id = params_.odom_frame;
  }
  template <typename RosTime>
  static void set_stamp(RosTime& out, const StoredStamp& stamp) {
    out.sec = stamp.sec;
    out.nanosec = stamp.nanosec;
  }
  template <typename Pose>
  static void set_origin(Pose& pose, const RosGridGeometry& g) {
    pose.position.x = g.origin_x_m;
    pose.position.y = g.origin_y_m;
    pose.position.z = 0.0;
    pose.orientation.x = pose.orientation.y = pose.orientation.z = 0.0;
    pose.orientation.w = 1.0;
  }

  Ros2NodeParams params_;
  WarthogVlp32cPipeline pipeline_;
  LocalEnuFrame enu_;
  Ros2NodeCounters counters_;
  PipelineCommand command_;
  std::optional<std::int64_t> epoch_sec_;
  static constexpr double kNever = -std::numeric_limits<double>::infinity();
  double cloud_t_ = kNever, odometry_t_ = kNever, imu_t_ = kNever, fix_t_ = kNever, timer_t_ = kNever;
  double base_z_m_ = 0.0;
  std::optional<double> imu_yaw_rad_;
  std::optional<Eigen::Vector2d> fix_enu_m_;
  bool map_changed_ = false;
  StoredStamp map_stamp_;
  StoredStamp path_stamp_;
};

}  // namespace offroad::examples
