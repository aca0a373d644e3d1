#pragma once
// Plain structs shaped like the ROS 2 messages the node of docs/ros2.md subscribes to and
// publishes: the same member names and types as the generated C++ of builtin_interfaces,
// std_msgs, geometry_msgs, sensor_msgs, nav_msgs and nav2_msgs (Humble and Jazzy), and nothing
// else. Ros2NodeLogic (node_logic.hpp) is written against member names only, so the tests drive
// it with these and the real node hands it the rclcpp messages unchanged. No ROS header needed.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace offroad::examples::ros2_msgs {

namespace builtin_interfaces {
struct Time {
  std::int32_t sec = 0;
  std::uint32_t nanosec = 0;
};
}  // namespace builtin_interfaces

namespace std_msgs {
struct Header {
  builtin_interfaces::Time stamp;
  std::string frame_id;
};
}  // namespace std_msgs

namespace geometry_msgs {
struct Point {
  double x = 0.0, y = 0.0, z = 0.0;
};
struct Vector3 {
  double x = 0.0, y = 0.0, z = 0.0;
};
/// The identity by default, as in ROS 2 (w = 1).
struct Quaternion {
  double x = 0.0, y = 0.0, z = 0.0, w = 1.0;
};
struct Pose {
  Point position;
  Quaternion orientation;
};
struct PoseWithCovariance {
  Pose pose;
  std::array<double, 36> covariance{};
};
struct Twist {
  Vector3 linear;
  Vector3 angular;
};
struct TwistWithCovariance {
  Twist twist;
  std::array<double, 36> covariance{};
};
struct PoseStamped {
  std_msgs::Header header;
  Pose pose;
};
}  // namespace geometry_msgs

namespace sensor_msgs {
struct PointField {
  static constexpr std::uint8_t INT8 = 1;
  static constexpr std::uint8_t UINT8 = 2;
  static constexpr std::uint8_t INT16 = 3;
  static constexpr std::uint8_t UINT16 = 4;
  static constexpr std::uint8_t INT32 = 5;
  static constexpr std::uint8_t UINT32 = 6;
  static constexpr std::uint8_t FLOAT32 = 7;
  static constexpr std::uint8_t FLOAT64 = 8;
  std::string name;
  std::uint32_t offset = 0;
  std::uint8_t datatype = 0;
  std::uint32_t count = 0;
};
struct PointCloud2 {
  std_msgs::Header header;
  std::uint32_t height = 0;
  std::uint32_t width = 0;
  std::vector<PointField> fields;
  bool is_bigendian = false;
  std::uint32_t point_step = 0;
  std::uint32_t row_step = 0;
  std::vector<std::uint8_t> data;
  bool is_dense = false;
};
/// orientation_covariance[0] = -1: no orientation (sensor_msgs/Imu's convention); all zero: unknown.
struct Imu {
  std_msgs::Header header;
  geometry_msgs::Quaternion orientation;
  std::array<double, 9> orientation_covariance{};
  geometry_msgs::Vector3 angular_velocity;
  std::array<double, 9> angular_velocity_covariance{};
  geometry_msgs::Vector3 linear_acceleration;
  std::array<double, 9> linear_acceleration_covariance{};
};
struct NavSatStatus {
  static constexpr std::int8_t STATUS_NO_FIX = -1;
  static constexpr std::int8_t STATUS_FIX = 0;
  std::int8_t status = 0;
  std::uint16_t service = 0;
};
struct NavSatFix {
  static constexpr std::uint8_t COVARIANCE_TYPE_UNKNOWN = 0;
  static constexpr std::uint8_t COVARIANCE_TYPE_DIAGONAL_KNOWN = 2;
  std_msgs::Header header;
  NavSatStatus status;
  double latitude = 0.0, longitude = 0.0, altitude = 0.0;
  std::array<double, 9> position_covariance{};
  std::uint8_t position_covariance_type = 0;
};
}  // namespace sensor_msgs

namespace nav_msgs {
struct Odometry {
  std_msgs::Header header;
  std::string child_frame_id;
  geometry_msgs::PoseWithCovariance pose;
  geometry_msgs::TwistWithCovariance twist;
};
struct MapMetaData {
  builtin_interfaces::Time map_load_time;
  float resolution = 0.0f;
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  geometry_msgs::Pose origin;
};
struct OccupancyGrid {
  std_msgs::Header header;
  MapMetaData info;
  std::vector<std::int8_t> data;
};
struct Path {
  std_msgs::Header header;
  std::vector<geometry_msgs::PoseStamped> poses;
};
}  // namespace nav_msgs

namespace nav2_msgs {
struct CostmapMetaData {
  builtin_interfaces::Time map_load_time;
  builtin_interfaces::Time update_time;
  std::string layer;
  float resolution = 0.0f;
  std::uint32_t size_x = 0;
  std::uint32_t size_y = 0;
  geometry_msgs::Pose origin;
};
struct Costmap {
  std_msgs::Header header;
  CostmapMetaData metadata;
  std::vector<std::uint8_t> data;
};
}  // namespace nav2_msgs

}  // namespace offroad::examples::ros2_msgs
