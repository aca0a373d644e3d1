#pragma once
/// \file
/// `DiffDrive`: unicycle (differential-drive) dynamics for ILQR, with limits on the speed, the yaw
/// rate and their rates of change.
///
/// State (5): x, y, yaw, and the previous command (v, omega). Control (2): the command (v, omega)
/// held for one step dt. The previous command is part of the state because the acceleration
/// limits are a box on u_k that depends on u_{k-1}; with u_{k-1} in the state that box is a
/// function of the state alone (what ILQR's `control_bounds(x, ...)` expresses) and the
/// control-rate penalty is an ordinary stage cost l(x_k, u_k), so DDP's stage-wise structure holds
/// and the first step is rate-limited against the command actually being applied now.
///
/// The step integrates constant (v, omega) exactly (a circular arc, a line when omega = 0):
///   x' = x + v dt sinc(omega dt / 2) cos(yaw + omega dt / 2), likewise y' with sin, yaw' = yaw + omega dt.
/// So a reference built from closed-form arcs (as the arc sampler does) is reproduced exactly.

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <type_traits>

#include "offroad/core/error.hpp"
#include "offroad/core/pose2.hpp"

namespace offroad {

/// Vehicle limits and the control period. Defaults: the Clearpath Warthog's 4.5 m/s top speed;
/// the yaw-rate and acceleration limits are conservative assumptions (not from the paper).
struct DiffDriveParams {
  double dt_s = 0.05;                 ///< control period (one ILQR step)
  double max_speed_mps = 4.5;         ///< forward speed limit
  double min_speed_mps = 0.0;         ///< reverse limit (<= 0); negative allows reversing
  double max_yaw_rate_radps = 2.0;    ///< |omega| limit
  double max_accel_mps2 = 3.0;        ///< |dv/dt| limit
  double max_yaw_accel_radps2 = 6.0;  ///< |d omega/dt| limit

  void validate() const {
    require(dt_s > 0 && std::isfinite(dt_s), "dt_s", "must be finite and > 0");
    require(max_speed_mps > 0 && std::isfinite(max_speed_mps), "max_speed_mps", "must be finite and > 0");
    require(min_speed_mps <= 0 && std::isfinite(min_speed_mps), "min_speed_mps", "must be finite and <= 0");
    require(max_yaw_rate_radps > 0 && std::isfinite(max_yaw_rate_radps), "max_yaw_rate_radps",
            "must be finite and > 0");
    require(max_accel_mps2 > 0, "max_accel_mps2", "must be > 0 (may be +inf)");
    require(max_yaw_accel_radps2 > 0, "max_yaw_accel_radps2", "must be > 0 (may be +inf)");
  }
};

/// Unicycle dynamics with the previous command in the state (see the file comment).
template <typename ScalarT = double>
class DiffDrive {
 public:
  using Scalar = ScalarT;
  static_assert(std::is_floating_point_v<Scalar>, "DiffDrive needs a floating-point Scalar");
  static constexpr int kStateDim = 5;
  static constexpr int kControlDim = 2;
  /// State components.
  enum StateIndex : int { kX = 0, kY = 1, kYaw = 2, kLastSpeed = 3, kLastYawRate = 4 };
  /// Control components.
  enum ControlIndex : int { kSpeed = 0, kYawRate = 1 };

  using State = Eigen::Matrix<Scalar, kStateDim, 1>;
  using Control = Eigen::Matrix<Scalar, kControlDim, 1>;
  using StateMatrix = Eigen::Matrix<Scalar, kStateDim, kStateDim>;
  using InputMatrix = Eigen::Matrix<Scalar, kStateDim, kControlDim>;

  explicit DiffDrive(const DiffDriveParams& params = DiffDriveParams()) : params_(params) {
    params_.validate();
    dt_ = static_cast<Scalar>(params_.dt_s);
    min_ << static_cast<Scalar>(params_.min_speed_mps), static_cast<Scalar>(-params_.max_yaw_rate_radps);
    max_ << static_cast<Scalar>(params_.max_speed_mps), static_cast<Scalar>(params_.max_yaw_rate_radps);
    // Per-step change limits; an infinite acceleration limit stays infinite.
    max_change_ << static_cast<Scalar>(params_.max_accel_mps2 * params_.dt_s),
        static_cast<Scalar>(params_.max_yaw_accel_radps2 * params_.dt_s);
  }

  /// The state for a pose and the command currently applied.
  static State make_state(const Pose2<Scalar>& pose, const Control& last_command) {
    State x;
    x << pose.x, pose.y, pose.yaw, last_command(kSpeed), last_command(kYawRate);
    return x;
  }

  /// One exact step of constant (v, omega) over dt.
  void step(const State& x, const Control& u, State& next) const {
    const Scalar half = Scalar(0.5) * u(kYawRate) * dt_;
    const Scalar mid_yaw = x(kYaw) + half;
    const Scalar chord = u(kSpeed) * dt_ * sinc(half);
    next(kX) = x(kX) + chord * std::cos(mid_yaw);
    next(kY) = x(kY) + chord * std::sin(mid_yaw);
    next(kYaw) = x(kYaw) + u(kYawRate) * dt_;
    next(kLastSpeed) = u(kSpeed);
    next(kLastYawRate) = u(kYawRate);
  }

  /// Analytic A = d next / dx and B = d next / du.
  void jacobians(const State& x, const Control& u, StateMatrix& A, InputMatrix& B) const {
    const Scalar half = Scalar(0.5) * u(kYawRate) * dt_;
    const Scalar mid_yaw = x(kYaw) + half;
    const Scalar c = std::cos(mid_yaw);
    const Scalar s = std::sin(mid_yaw);
    const Scalar sc = sinc(half);
    const Scalar dsc = sinc_derivative(half);
    const Scalar v = u(kSpeed);
    A.setIdentity();
    A(kX, kYaw) = -v * dt_ * sc * s;
    A(kY, kYaw) = v * dt_ * sc * c;
    A(kLastSpeed, kLastSpeed) = Scalar(0);
    A(kLastYawRate, kLastYawRate) = Scalar(0);
    B.setZero();
    B(kX, kSpeed) = dt_ * sc * c;
    B(kY, kSpeed) = dt_ * sc * s;
    // d/d omega of v dt sinc(h) cos(yaw + h), with dh/d omega = dt / 2.
    const Scalar dh = Scalar(0.5) * dt_;
    B(kX, kYawRate) = v * dt_ * dh * (dsc * c - sc * s);
    B(kY, kYawRate) = v * dt_ * dh * (dsc * s + sc * c);
    B(kYaw, kYawRate) = dt_;
    B(kLastSpeed, kSpeed) = Scalar(1);
    B(kLastYawRate, kYawRate) = Scalar(1);
  }

  /// The box for the next command: absolute limits intersected with the per-step change limits
  /// around the previous command. When the previous command lies outside the absolute limits the
  /// absolute limits win (the box collapses onto the nearest limit), so the box is never empty.
  void control_bounds(const State& x, Control& lower, Control& upper) const {
    for (int j = 0; j < kControlDim; ++j) {
      const Scalar last = x(kLastSpeed + j);
      lower(j) = std::min(std::max(last - max_change_(j), min_(j)), max_(j));
      upper(j) = std::max(std::min(last + max_change_(j), max_(j)), min_(j));
    }
  }

  /// Slopes of control_bounds() in the state: a bound set by the rate limit moves one-for-one
  /// with the previous command; an absolute limit does not move.
  void control_bounds_jacobians(const State& x, Eigen::Matrix<Scalar, kControlDim, kStateDim>& dlower,
                                Eigen::Matrix<Scalar, kControlDim, kStateDim>& dupper) const {
    dlower.setZero();
    dupper.setZero();
    for (int j = 0; j < kControlDim; ++j) {
      const Scalar last = x(kLastSpeed + j);
      const Scalar low = last - max_change_(j);
      const Scalar high = last + max_change_(j);
      if (low > min_(j) && low < max_(j)) dlower(j, kLastSpeed + j) = Scalar(1);
      if (high > min_(j) && high < max_(j)) dupper(j, kLastSpeed + j) = Scalar(1);
    }
  }

  Scalar dt() const noexcept { return dt_; }
  const DiffDriveParams& params() const noexcept { return params_; }
  /// Absolute command limits (speed, yaw rate).
  const Control& min_control() const noexcept { return min_; }
  const Control& max_control() const noexcept { return max_; }
  /// Largest change of each command component per step.
  const Control& max_change_per_step() const noexcept { return max_change_; }

  /// sin(a) / a, with its Taylor series near 0 (truncation error < 1e-12 for |a| < 0.1).
  static Scalar sinc(Scalar a) {
    const Scalar a2 = a * a;
    if (std::abs(a) < Scalar(0.1))
      return Scalar(1) - a2 / Scalar(6) * (Scalar(1) - a2 / Scalar(20) * (Scalar(1) - a2 / Scalar(42)));
    return std::sin(a) / a;
  }
  /// d sinc / da = (a cos a - sin a) / a^2, with its series near 0 (where the quotient cancels
  /// catastrophically, badly so in float).
  static Scalar sinc_derivative(Scalar a) {
    const Scalar a2 = a * a;
    if (std::abs(a) < Scalar(0.1)) {
      return -a / Scalar(3) *
             (Scalar(1) - a2 / Scalar(10) * (Scalar(1) - a2 / Scalar(28) * (Scalar(1) - a2 / Scalar(54))));
    }
    return (a * std::cos(a) - std::sin(a)) / a2;
  }

 private:
  DiffDriveParams params_;
  Scalar dt_ = Scalar(0.05);
  Control min_;
  Control max_;
  Control max_change_;
};

using DiffDrivef = DiffDrive<float>;
using DiffDrived = DiffDrive<double>;

}  // namespace offroad
