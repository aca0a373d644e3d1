#pragma once
// The simulated vehicle's readings into a pipeline's EKF, shared by run_closed_loop()
// (closed_loop.hpp) and ClosedLoopDriver (closed_loop_driver.hpp): the same start and the same
// noise model, so that a test of one says something about the other.
#include <Eigen/Core>

#include <cmath>

#include "offroad/estimation/planar_fusion.hpp"
#include "offroad/sim/scenario.hpp"
#include "offroad/sim/vehicle_simulator.hpp"

namespace offroad::examples::detail {

/// Resets `fusion` at time `t_s` to the scenario's start. With a GPS bias modelled, the position
/// starts from the first fix (true start + bias), as on a robot: starting from the true position
/// would make the estimate drift by the bias in the first seconds, against the map it is building.
/// With white GPS noise, from the true start.
inline void reset_fusion_at_start(PlanarFusion& fusion, double t_s, const sim::VehicleSimulator& car,
                                  const sim::Scenario& scenario, const sim::VehicleSimulatorParams& vp) {
  const Eigen::Vector2d first_fix = vp.gps_bias_stddev_m > 0.0 ? car.measurements().gps.position_m
                                                               : Eigen::Vector2d(scenario.start.x, scenario.start.y);
  PlanarModel::State x0;
  x0 << first_fix.x(), first_fix.y(), scenario.start.yaw, 0.0, 0.0;
  PlanarModel::Covariance p0 = PlanarModel::Covariance::Zero();
  p0.diagonal() << 0.3 * 0.3, 0.3 * 0.3, 0.02 * 0.02, 0.01, 0.01;
  fusion.reset(t_s, x0, p0);
}

/// The simulator's own frame and clock: readings go to the EKF unchanged.
struct SimulatorFrame {
  double time(double t_s) const { return t_s; }
  const Eigen::Vector2d& point(const Eigen::Vector2d& p) const { return p; }
  double yaw(double yaw_rad) const { return yaw_rad; }
};

/// Feeds one set of readings to `fusion`, moved by `frame` (time(), point(), yaw()) into the
/// pipeline's frame and clock. `options` names the sensor standard deviations the EKF is told
/// (ClosedLoopOptions or ClosedLoopDriverOptions): slip is not in the odometry's noise model, so
/// the odometry speed gets extra variance proportional to speed.
template <typename Options, typename Frame>
void feed_fusion(PlanarFusion& fusion, const sim::VehicleMeasurements& m, const Options& options, const Frame& frame,
                 bool feed_gps) {
  const auto& vp = options.vehicle;
  const double sv =
      options.odometry_speed_stddev_mps + options.odometry_speed_stddev_fraction * std::abs(m.odometry.speed_mps);
  Eigen::Matrix2d odo = Eigen::Matrix2d::Zero();
  odo(0, 0) = sv * sv;
  odo(1, 1) = options.odometry_yaw_rate_stddev_radps * options.odometry_yaw_rate_stddev_radps;
  fusion.add_odometry(frame.time(m.odometry.time_s), m.odometry.speed_mps, m.odometry.yaw_rate_radps, odo);
  fusion.add_yaw_rate(frame.time(m.imu.time_s), m.imu.yaw_rate_radps,
                      vp.imu_yaw_rate_stddev_radps * vp.imu_yaw_rate_stddev_radps + 1e-6);
  fusion.add_attitude(frame.time(m.imu.time_s), m.imu.roll_rad, m.imu.pitch_rad);
  fusion.add_heading(frame.time(m.heading.time_s), frame.yaw(m.heading.yaw_rad),
                     vp.heading_stddev_rad * vp.heading_stddev_rad + 1e-8);
  if (m.has_gps && feed_gps) {
    const double g = vp.gps_error_variance_m2() + 1e-6;
    fusion.add_gps(frame.time(m.gps.time_s), frame.point(m.gps.position_m), Eigen::Matrix2d::Identity() * g);
  }
}

}  // namespace offroad::examples::detail
