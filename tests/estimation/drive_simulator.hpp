#pragma once
// A small simulated Warthog drive with known noise, for the estimation tests and benchmarks:
// the truth follows a unicycle whose speed and turn rate are driven by white accelerations
// (piecewise constant over a step, integrated with fine sub-steps, independently of the filter's
// midpoint discretisation), and the sensors add Gaussian noise of known standard deviation.

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "offroad/core/math.hpp"

namespace offroad::test {

struct DriveNoise {
  double accel_mps2 = 0.5;         // σ of the longitudinal acceleration
  double yaw_accel_radps2 = 0.3;   // σ of the yaw acceleration
  double odom_v_mps = 0.05;        // wheel odometry speed σ
  double odom_omega_radps = 0.02;  // wheel odometry turn-rate σ
  double imu_omega_radps = 0.01;   // IMU yaw-rate σ
  double heading_rad = 0.01;       // VN-300 heading σ
  double gps_m = 0.3;              // GPS σ per axis
};

struct DriveStep {
  double t_s = 0.0;
  Eigen::Matrix<double, 5, 1> truth;  // (x, y, yaw, v, ω) at t_s
  Eigen::Vector2d odom;               // measured (v, ω)
  double imu_omega = 0.0;
  bool has_heading = false;
  double heading = 0.0;  // ENU yaw measurement, wrapped to [-pi, pi)
  bool has_gps = false;
  Eigen::Vector2d gps;  // antenna position, east/north
};

/// Simulates `steps` steps of dt seconds from `start` (already the true initial state).
inline std::vector<DriveStep> simulate_drive(std::uint64_t seed, const Eigen::Matrix<double, 5, 1>& start, int steps,
                                             double dt, const DriveNoise& noise, const Eigen::Vector2d& antenna,
                                             int heading_every = 5, int gps_every = 10) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::vector<DriveStep> out;
  out.reserve(static_cast<std::size_t>(steps));
  Eigen::Matrix<double, 5, 1> s = start;
  constexpr int kSubsteps = 20;
  const double h = dt / kSubsteps;
  for (int k = 1; k <= steps; ++k) {
    const double a = noise.accel_mps2 * normal(rng);
    const double alpha = noise.yaw_accel_radps2 * normal(rng);
    for (int i = 0; i < kSubsteps; ++i) {
      // Midpoint rule on the continuous dynamics within the sub-step.
      const double v_mid = s[3] + 0.5 * a * h;
      const double yaw_mid = s[2] + 0.5 * h * (s[4] + 0.5 * alpha * h);
      s[0] += v_mid * h * std::cos(yaw_mid);
      s[1] += v_mid * h * std::sin(yaw_mid);
      s[2] += s[4] * h + 0.5 * alpha * h * h;
      s[3] += a * h;
      s[4] += alpha * h;
    }
    s[2] = wrap_angle(s[2]);
    DriveStep step;
    step.t_s = k * dt;
    step.truth = s;
    step.odom = {s[3] + noise.odom_v_mps * normal(rng), s[4] + noise.odom_omega_radps * normal(rng)};
    step.imu_omega = s[4] + noise.imu_omega_radps * normal(rng);
    if (k % heading_every == 0) {
      step.has_heading = true;
      step.heading = wrap_angle(s[2] + noise.heading_rad * normal(rng));
    }
    if (k % gps_every == 0) {
      step.has_gps = true;
      const double c = std::cos(s[2]), sn = std::sin(s[2]);
      step.gps = {s[0] + c * antenna.x() - sn * antenna.y() + noise.gps_m * normal(rng),
                  s[1] + sn * antenna.x() + c * antenna.y() + noise.gps_m * normal(rng)};
    }
    out.push_back(step);
  }
  return out;
}

}  // namespace offroad::test

#include "offroad/estimation/planar_fusion.hpp"

namespace offroad::test {

/// Fusion parameters whose process noise matches the simulator's (no extra slip terms).
inline PlanarFusionParams matched_params(const DriveNoise& noise, const Eigen::Vector2d& antenna) {
  PlanarFusionParams params;
  params.accel_noise_mps2 = noise.accel_mps2;
  params.yaw_accel_noise_radps2 = noise.yaw_accel_radps2;
  params.position_diffusion_m2ps = 0.0;
  params.yaw_diffusion_rad2ps = 0.0;
  params.gps_antenna_offset_m = antenna;
  return params;
}

inline UpdateResult add_gps_fix(PlanarFusion& fusion, const DriveStep& s, const DriveNoise& noise) {
  return fusion.add_gps(s.t_s, s.gps, square(noise.gps_m) * Eigen::Matrix2d::Identity());
}

/// Feeds one step's odometry, IMU yaw rate and heading (and its GPS fix when `with_gps`).
inline void feed_step(PlanarFusion& fusion, const DriveStep& s, const DriveNoise& noise, bool with_gps = true) {
  fusion.add_odometry(s.t_s, s.odom[0], s.odom[1],
                      Eigen::Vector2d(square(noise.odom_v_mps), square(noise.odom_omega_radps)).asDiagonal());
  fusion.add_yaw_rate(s.t_s, s.imu_omega, square(noise.imu_omega_radps));
  if (s.has_heading) fusion.add_heading(s.t_s, s.heading, square(noise.heading_rad));
  if (with_gps && s.has_gps) add_gps_fix(fusion, s, noise);
}

}  // namespace offroad::test
