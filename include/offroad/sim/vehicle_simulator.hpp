#pragma once
/// \file
/// A differential-drive ground vehicle on a TerrainWorld: first-order actuator lag, wheel slip,
/// terrain-following height, roll and pitch, and the sensors the EKF fuses (wheel odometry, IMU
/// yaw rate and roll/pitch, a VN-300-like heading, GPS position), all seeded. The vehicle's
/// geometry and limits are parameters without defaults (warthog_vehicle_simulator_params() in
/// presets/warthog_vlp32c/simulator.hpp is the Clearpath Warthog).

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "offroad/core/error.hpp"
#include "offroad/core/math.hpp"
#include "offroad/core/pose2.hpp"
#include "offroad/core/sensor_mount.hpp"
#include "offroad/sim/sim_random.hpp"
#include "offroad/sim/terrain_world.hpp"
#include "offroad/sim/unset_parameter.hpp"

namespace offroad::sim {

/// Parameters of VehicleSimulator. Noise values are standard deviations of white Gaussian noise
/// (what an estimator should assume); set any of them to 0 for a noiseless channel. The vehicle's
/// geometry and limits have no default (kUnset): validate() names the first one left unset.
struct VehicleSimulatorParams {
  double track_width_m = kUnset;
  double wheelbase_m = kUnset;
  /// The collision circle.
  double footprint_radius_m = kUnset;
  /// Commands are clamped to these.
  double max_speed_mps = kUnset;
  double max_yaw_rate_radps = kUnset;
  /// First-order lag from command to wheel motion (0: instantaneous).
  double speed_time_constant_s = 0.3;
  double yaw_rate_time_constant_s = 0.2;
  /// Wheel slip: true speed = wheel speed * (1 - s_long), true yaw rate = wheel yaw rate *
  /// (1 - s_yaw); each slip is an Ornstein-Uhlenbeck process around its mean. Skid steering loses
  /// more in yaw than in speed.
  double longitudinal_slip_mean = 0.02;
  double longitudinal_slip_stddev = 0.02;
  double yaw_slip_mean = 0.05;
  double yaw_slip_stddev = 0.03;
  double slip_correlation_time_s = 1.0;
  /// Wheel odometry (encoders: they see the wheels, not the slip).
  double odometry_speed_stddev_mps = 0.03;
  double odometry_yaw_rate_stddev_radps = 0.03;
  /// IMU.
  double imu_yaw_rate_stddev_radps = 0.005;
  double imu_roll_pitch_stddev_rad = 0.003;
  /// Dual-antenna GNSS heading (VN-300: about 0.3 deg).
  double heading_stddev_rad = 0.005;
  /// GPS position error, per axis: white noise (gps_position_stddev_m) on every fix, at
  /// gps_rate_hz, plus optionally a slowly varying bias (first-order Gauss-Markov, stationary
  /// standard deviation gps_bias_stddev_m, correlation time gps_bias_correlation_time_s), as a
  /// receiver's error mostly is (multipath, atmosphere, orbits: correlated over tens of seconds to
  /// minutes; fix-to-fix jitter is centimetres). Off by default (0): the closed-loop results and
  /// the EKF consistency checks are stated for white noise; docs/simulator.md has what the bias
  /// changes in the soak and the demo.
  double gps_position_stddev_m = 0.3;
  double gps_bias_stddev_m = 0.0;
  double gps_bias_correlation_time_s = 60.0;
  double gps_rate_hz = 5.0;
  /// The clearance search radius (clearance_m() saturates there).
  double clearance_search_m = 5.0;
  std::uint64_t seed = 1;

  void validate() const {
    require_set(track_width_m, "track_width_m");
    require(track_width_m > 0.0, "track_width_m", "must be > 0");
    require_set(wheelbase_m, "wheelbase_m");
    require(wheelbase_m >= 0.0, "wheelbase_m", "must be >= 0");
    require_set(footprint_radius_m, "footprint_radius_m");
    require(footprint_radius_m > 0.0, "footprint_radius_m", "must be > 0");
    require_set(max_speed_mps, "max_speed_mps");
    require(max_speed_mps > 0.0, "max_speed_mps", "must be > 0");
    require_set(max_yaw_rate_radps, "max_yaw_rate_radps");
    require(max_yaw_rate_radps > 0.0, "max_yaw_rate_radps", "must be > 0");
    require(speed_time_constant_s >= 0.0, "speed_time_constant_s", "must be >= 0");
    require(yaw_rate_time_constant_s >= 0.0, "yaw_rate_time_constant_s", "must be >= 0");
    require(longitudinal_slip_mean >= 0.0 && longitudinal_slip_mean < 1.0, "longitudinal_slip_mean",
            "must be in [0, 1)");
    require(yaw_slip_mean >= 0.0 && yaw_slip_mean < 1.0, "yaw_slip_mean", "must be in [0, 1)");
    require(longitudinal_slip_stddev >= 0.0, "longitudinal_slip_stddev", "must be >= 0");
    require(yaw_slip_stddev >= 0.0, "yaw_slip_stddev", "must be >= 0");
    require(slip_correlation_time_s > 0.0, "slip_correlation_time_s", "must be > 0");
    require(odometry_speed_stddev_mps >= 0.0, "odometry_speed_stddev_mps", "must be >= 0");
    require(odometry_yaw_rate_stddev_radps >= 0.0, "odometry_yaw_rate_stddev_radps", "must be >= 0");
    require(imu_yaw_rate_stddev_radps >= 0.0, "imu_yaw_rate_stddev_radps", "must be >= 0");
    require(imu_roll_pitch_stddev_rad >= 0.0, "imu_roll_pitch_stddev_rad", "must be >= 0");
    require(heading_stddev_rad >= 0.0, "heading_stddev_rad", "must be >= 0");
    require(gps_position_stddev_m >= 0.0, "gps_position_stddev_m", "must be >= 0");
    require(gps_bias_stddev_m >= 0.0, "gps_bias_stddev_m", "must be >= 0");
    require(gps_bias_correlation_time_s > 0.0, "gps_bias_correlation_time_s", "must be > 0");
    require(gps_rate_hz > 0.0, "gps_rate_hz", "must be > 0");
    require(clearance_search_m > 0.0, "clearance_search_m", "must be > 0");
  }

  /// Every noise and slip set to zero: the vehicle follows its (lagged) commands exactly.
  VehicleSimulatorParams noiseless() const {
    VehicleSimulatorParams p = *this;
    p.longitudinal_slip_mean = p.longitudinal_slip_stddev = p.yaw_slip_mean = p.yaw_slip_stddev = 0.0;
    p.odometry_speed_stddev_mps = p.odometry_yaw_rate_stddev_radps = 0.0;
    p.imu_yaw_rate_stddev_radps = p.imu_roll_pitch_stddev_rad = p.heading_stddev_rad = 0.0;
    p.gps_position_stddev_m = p.gps_bias_stddev_m = 0.0;
    return p;
  }

  /// Variance of one axis of a GPS fix's error, bias and white noise together (what a receiver
  /// reports and an EKF is told), m^2.
  double gps_error_variance_m2() const {
    return gps_position_stddev_m * gps_position_stddev_m + gps_bias_stddev_m * gps_bias_stddev_m;
  }
};

/// The true state.
struct VehicleState {
  double time_s = 0.0;
  /// Planar pose of the vehicle centre on the ground.
  Pose2d pose;
  /// Ground height under the centre, and the body's roll and pitch (R = Rz(yaw) Ry(pitch) Rx(roll);
  /// pitch > 0 is nose down).
  double z_m = 0.0;
  double roll_rad = 0.0;
  double pitch_rad = 0.0;
  /// True speed and yaw rate (after slip).
  double speed_mps = 0.0;
  double yaw_rate_radps = 0.0;
  /// What the wheels do (after the actuator lag, before slip).
  double wheel_speed_mps = 0.0;
  double wheel_yaw_rate_radps = 0.0;
  double longitudinal_slip = 0.0;
  double yaw_slip = 0.0;
};

struct WheelOdometry {
  double time_s = 0.0;
  double speed_mps = 0.0;
  double yaw_rate_radps = 0.0;
};
struct ImuSample {
  double time_s = 0.0;
  double yaw_rate_radps = 0.0;
  double roll_rad = 0.0;
  double pitch_rad = 0.0;
};
struct HeadingSample {
  double time_s = 0.0;
  /// Wrapped to [-pi, pi).
  double yaw_rad = 0.0;
};
struct GpsFix {
  double time_s = 0.0;
  /// World x, y (a local ENU frame).
  Eigen::Vector2d position_m = Eigen::Vector2d::Zero();
};

/// Sensor readings of one step: odometry, IMU and heading every step, GPS when a fix is due.
struct VehicleMeasurements {
  WheelOdometry odometry;
  ImuSample imu;
  HeadingSample heading;
  bool has_gps = false;
  GpsFix gps;
};

/// The simulated vehicle. Holds a reference to the world, which must outlive it.
class VehicleSimulator {
 public:
  VehicleSimulator(const TerrainWorld& world, const Pose2d& start, const VehicleSimulatorParams& params)
      : world_(&world), params_(params), rng_(params.seed), gps_rng_(params.seed ^ 0x6a09e667f3bcc909ULL) {
    params_.validate();
    // The bias starts from its stationary distribution. It has a stream of its own, so that the
    // other sensors' noise does not depend on whether it is modelled.
    gps_bias_ =
        Eigen::Vector2d(gps_rng_.gaussian(params_.gps_bias_stddev_m), gps_rng_.gaussian(params_.gps_bias_stddev_m));
    state_.pose = start;
    state_.longitudinal_slip = params_.longitudinal_slip_mean;
    state_.yaw_slip = params_.yaw_slip_mean;
    follow_terrain();
    update_clearance();
    min_clearance_ = clearance_;
    collisions_ = in_collision() ? 1 : 0;
    measure(true);
    next_gps_time_ = 1.0 / params_.gps_rate_hz;
  }

  const VehicleSimulatorParams& params() const { return params_; }
  /// The GPS bias now (world frame). set_gps_bias() continues a receiver's bias in a new
  /// simulator (a new world under the same vehicle); it applies from the next fix on.
  const Eigen::Vector2d& gps_bias() const { return gps_bias_; }
  void set_gps_bias(const Eigen::Vector2d& bias) { gps_bias_ = bias; }
  const VehicleState& state() const { return state_; }
  const VehicleMeasurements& measurements() const { return measurements_; }

  /// Advances by dt_s under the command (speed, yaw rate), clamped to the limits; returns the
  /// readings at the end of the step. dt_s <= 0 (or non-finite) does nothing. Allocation-free.
  const VehicleMeasurements& step(double speed_cmd_mps, double yaw_rate_cmd_radps, double dt_s) {
    if (!(dt_s > 0.0) || !std::isfinite(dt_s)) return measurements_;
    if (!std::isfinite(speed_cmd_mps)) speed_cmd_mps = 0.0;
    if (!std::isfinite(yaw_rate_cmd_radps)) yaw_rate_cmd_radps = 0.0;
    const double v_cmd = std::clamp(speed_cmd_mps, -params_.max_speed_mps, params_.max_speed_mps);
    const double w_cmd = std::clamp(yaw_rate_cmd_radps, -params_.max_yaw_rate_radps, params_.max_yaw_rate_radps);

    // Slip: Ornstein-Uhlenbeck step (exact discretisation).
    const double decay = std::exp(-dt_s / params_.slip_correlation_time_s);
    const double spread = std::sqrt(std::max(0.0, 1.0 - decay * decay));
    state_.longitudinal_slip = std::clamp(params_.longitudinal_slip_mean +
                                              (state_.longitudinal_slip - params_.longitudinal_slip_mean) * decay +
                                              rng_.gaussian(params_.longitudinal_slip_stddev * spread),
                                          0.0, 0.9);
    state_.yaw_slip = std::clamp(params_.yaw_slip_mean + (state_.yaw_slip - params_.yaw_slip_mean) * decay +
                                     rng_.gaussian(params_.yaw_slip_stddev * spread),
                                 0.0, 0.9);

    // First-order lag, integrated exactly over the step.
    double distance = 0.0, turned = 0.0;
    lag(state_.wheel_speed_mps, v_cmd, params_.speed_time_constant_s, dt_s, distance);
    lag(state_.wheel_yaw_rate_radps, w_cmd, params_.yaw_rate_time_constant_s, dt_s, turned);
    distance *= (1.0 - state_.longitudinal_slip) * std::cos(state_.pitch_rad);  // along the slope
    turned *= (1.0 - state_.yaw_slip);

    // Constant-curvature arc over the step.
    Pose2d& p = state_.pose;
    if (std::abs(turned) > 1e-9) {
      const double radius = distance / turned;
      p.x += radius * (std::sin(p.yaw + turned) - std::sin(p.yaw));
      p.y -= radius * (std::cos(p.yaw + turned) - std::cos(p.yaw));
    } else {
      p.x += distance * std::cos(p.yaw + 0.5 * turned);
      p.y += distance * std::sin(p.yaw + 0.5 * turned);
    }
    p.yaw = wrap_angle(p.yaw + turned);
    state_.time_s += dt_s;
    state_.speed_mps = state_.wheel_speed_mps * (1.0 - state_.longitudinal_slip);
    state_.yaw_rate_radps = state_.wheel_yaw_rate_radps * (1.0 - state_.yaw_slip);
    travelled_ += std::abs(distance);

    follow_terrain();
    const bool was_colliding = in_collision();
    update_clearance();
    min_clearance_ = std::min(min_clearance_, clearance_);
    if (in_collision() && !was_colliding) ++collisions_;

    // A fix every 1 / gps_rate_hz; a long step delivers one fix, not a burst.
    const bool gps_due = state_.time_s + 1e-9 >= next_gps_time_;
    while (next_gps_time_ <= state_.time_s + 1e-9) next_gps_time_ += 1.0 / params_.gps_rate_hz;
    measure(gps_due);
    return measurements_;
  }

  /// base_footprint in the world: the ground point under the centre, oriented by roll, pitch, yaw.
  Eigen::Isometry3d world_from_base() const {
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    t.linear() = (Eigen::AngleAxisd(state_.pose.yaw, Eigen::Vector3d::UnitZ()) *
                  Eigen::AngleAxisd(state_.pitch_rad, Eigen::Vector3d::UnitY()) *
                  Eigen::AngleAxisd(state_.roll_rad, Eigen::Vector3d::UnitX()))
                     .toRotationMatrix();
    t.translation() = Eigen::Vector3d(state_.pose.x, state_.pose.y, state_.z_m);
    return t;
  }

  /// A sensor's pose in the world, given where it is mounted on base_footprint.
  Eigen::Isometry3d world_from_sensor(const SensorMount& mount) const { return world_from_base() * to_isometry(mount); }

  /// Distance from the footprint circle to the nearest obstacle footprint (negative: overlap),
  /// saturating at clearance_search_m - footprint_radius_m.
  double clearance_m() const { return clearance_; }
  /// The true footprint touches a true obstacle.
  bool in_collision() const { return clearance_ <= 0.0; }
  /// Number of times the vehicle went from free to touching.
  int collisions() const { return collisions_; }
  double min_clearance_m() const { return min_clearance_; }
  /// Path length driven (true, along the ground).
  double distance_travelled_m() const { return travelled_; }

 private:
  // value -> target with time constant tau over dt; adds the integral of value over the step.
  static void lag(double& value, double target, double tau, double dt, double& integral) {
    if (tau <= 0.0) {
      value = target;
      integral += target * dt;
      return;
    }
    const double e = std::exp(-dt / tau);
    integral += target * dt + (value - target) * tau * (1.0 - e);
    value = target + (value - target) * e;
  }

  void follow_terrain() {
    const Pose2d& p = state_.pose;
    const double c = std::cos(p.yaw), s = std::sin(p.yaw);
    const double hx = 0.5 * params_.wheelbase_m, hy = 0.5 * params_.track_width_m;
    const auto ground = [&](double fx, double fy) {
      return world_->ground_height(p.x + c * fx - s * fy, p.y + s * fx + c * fy);
    };
    const double fl = ground(hx, hy), fr = ground(hx, -hy), rl = ground(-hx, hy), rr = ground(-hx, -hy);
    state_.z_m = 0.25 * (fl + fr + rl + rr);
    state_.pitch_rad = params_.wheelbase_m > 0.0 ? -std::atan2(0.5 * (fl + fr - rl - rr), params_.wheelbase_m) : 0.0;
    state_.roll_rad = std::atan2(0.5 * (fl + rl - fr - rr), params_.track_width_m);
  }

  void update_clearance() {
    clearance_ =
        world_->clearance(state_.pose.x, state_.pose.y, params_.clearance_search_m) - params_.footprint_radius_m;
  }

  void measure(bool gps) {
    const double t = state_.time_s;
    measurements_.odometry = {t, state_.wheel_speed_mps + rng_.gaussian(params_.odometry_speed_stddev_mps),
                              state_.wheel_yaw_rate_radps + rng_.gaussian(params_.odometry_yaw_rate_stddev_radps)};
    measurements_.imu = {t, state_.yaw_rate_radps + rng_.gaussian(params_.imu_yaw_rate_stddev_radps),
                         state_.roll_rad + rng_.gaussian(params_.imu_roll_pitch_stddev_rad),
                         state_.pitch_rad + rng_.gaussian(params_.imu_roll_pitch_stddev_rad)};
    measurements_.heading = {t, wrap_angle(state_.pose.yaw + rng_.gaussian(params_.heading_stddev_rad))};
    measurements_.has_gps = gps;
    if (gps) {
      // Gauss-Markov step over one fix interval: b' = a b + sqrt(1 - a^2) sigma w keeps the
      // variance at sigma^2.
      const double a = std::exp(-1.0 / (params_.gps_rate_hz * params_.gps_bias_correlation_time_s));
      const double drive = std::sqrt(1.0 - a * a) * params_.gps_bias_stddev_m;
      gps_bias_ = a * gps_bias_ + Eigen::Vector2d(gps_rng_.gaussian(drive), gps_rng_.gaussian(drive));
      measurements_.gps = {
          t, Eigen::Vector2d(state_.pose.x + gps_bias_.x() + rng_.gaussian(params_.gps_position_stddev_m),
                             state_.pose.y + gps_bias_.y() + rng_.gaussian(params_.gps_position_stddev_m))};
    }
  }

  const TerrainWorld* world_;
  VehicleSimulatorParams params_;
  SimRandom rng_;
  SimRandom gps_rng_;
  Eigen::Vector2d gps_bias_ = Eigen::Vector2d::Zero();
  VehicleState state_;
  VehicleMeasurements measurements_;
  double next_gps_time_ = 0.0;
  double clearance_ = 0.0;
  double min_clearance_ = 0.0;
  int collisions_ = 0;
  double travelled_ = 0.0;
};

}  // namespace offroad::sim
