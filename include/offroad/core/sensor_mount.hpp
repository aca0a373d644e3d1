#pragma once
/// \file
/// Where a sensor sits on a vehicle, as plain data, and the rigid transform it stands for. Generic:
/// the Warthog's lidar mount (presets/warthog_vlp32c/hardware.hpp), the simulator
/// (VehicleSimulator::world_from_sensor) and the pipelines' `base_from_sensor` all use this one
/// definition, so a mount means the same transform everywhere.

#include <Eigen/Geometry>

namespace offroad {

/// Placement of a sensor on the vehicle: translation from `base_footprint` (the ground point under
/// the vehicle centre, x forward, y left, z up) and the sensor's roll, pitch
/// and yaw, composed as R = Rz(yaw) Ry(pitch) Rx(roll).
struct SensorMount {
  double x_m = 0.0;
  double y_m = 0.0;
  double z_m = 0.0;
  double roll_rad = 0.0;
  double pitch_rad = 0.0;
  double yaw_rad = 0.0;
};

/// The base_footprint <- sensor transform of `mount`: a point p in the sensor frame is
/// `to_isometry(mount) * p` in base_footprint. The rotation is built as Rz * Ry * Rx in this order,
/// so that every caller gets the same doubles.
inline Eigen::Isometry3d to_isometry(const SensorMount& mount) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = (Eigen::AngleAxisd(mount.yaw_rad, Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(mount.pitch_rad, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(mount.roll_rad, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  t.translation() = Eigen::Vector3d(mount.x_m, mount.y_m, mount.z_m);
  return t;
}

}  // namespace offroad
