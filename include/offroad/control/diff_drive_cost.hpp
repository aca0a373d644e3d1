#pragma once
/// \file
/// `DiffDriveTrackingCost`: the ILQR cost for following a timed reference trajectory with
/// `DiffDrive`: position and wrapped heading error, control effort around the nominal controls,
/// and control-rate penalties.
///
/// Stage k (a dt-weighted density, so weights do not change with the control period):
///   l_k = dt * ( wp |p_k - r_k|^2 + wh wrap(yaw_k - ryaw_k)^2
///              + wv (v_k - rv_k)^2 + ww (w_k - rw_k)^2
///              + wa ((v_k - v_{k-1}) / dt)^2 + walpha ((w_k - w_{k-1}) / dt)^2 )
/// Terminal: wpT |p_N - r_N|^2 + whT wrap(yaw_N - ryaw_N)^2.
/// The expansion is exact (every term is a squared residual that is linear in x and u) except at
/// the heading wrap itself, where the error jumps from pi to -pi; the Gauss-Newton Hessian there
/// is still the right local model on either side.

#include <Eigen/Core>

#include <array>
#include <cmath>
#include <cstddef>

#include "offroad/control/diff_drive.hpp"
#include "offroad/control/ilqr.hpp"
#include "offroad/core/assert.hpp"
#include "offroad/core/error.hpp"
#include "offroad/core/math.hpp"

namespace offroad {

/// Weights of the tracking cost. Units: per m^2, rad^2, (m/s)^2, (rad/s)^2, (m/s^2)^2,
/// (rad/s^2)^2, per second of horizon (stage terms) or absolute (terminal terms).
struct DiffDriveCostParams {
  double position_weight = 20.0;
  double heading_weight = 4.0;
  double speed_weight = 0.2;       ///< effort: (v - v_nominal)^2
  double yaw_rate_weight = 0.2;    ///< effort: (omega - omega_nominal)^2
  double accel_weight = 0.02;      ///< rate: (dv/dt)^2
  double yaw_accel_weight = 0.01;  ///< rate: (d omega/dt)^2
  double terminal_position_weight = 20.0;
  double terminal_heading_weight = 4.0;

  void validate() const {
    const auto ok = [](double w) { return w >= 0 && std::isfinite(w); };
    require(ok(position_weight), "position_weight", "must be finite and >= 0");
    require(ok(heading_weight), "heading_weight", "must be finite and >= 0");
    require(ok(speed_weight) && speed_weight + accel_weight > 0, "speed_weight",
            "must be finite and >= 0, and speed_weight + accel_weight > 0 (Quu must be positive definite)");
    require(ok(yaw_rate_weight) && yaw_rate_weight + yaw_accel_weight > 0, "yaw_rate_weight",
            "must be finite and >= 0, and yaw_rate_weight + yaw_accel_weight > 0");
    require(ok(accel_weight), "accel_weight", "must be finite and >= 0");
    require(ok(yaw_accel_weight), "yaw_accel_weight", "must be finite and >= 0");
    require(ok(terminal_position_weight), "terminal_position_weight", "must be finite and >= 0");
    require(ok(terminal_heading_weight), "terminal_heading_weight", "must be finite and >= 0");
  }
};

/// Tracking cost for up to N steps; the reference (N + 1 poses, N nominal controls) is stored in
/// place and overwritten per solve.
template <typename ScalarT, int N>
class DiffDriveTrackingCost {
 public:
  using Scalar = ScalarT;
  using Model = DiffDrive<Scalar>;
  using State = typename Model::State;
  using Control = typename Model::Control;
  using Expansion = CostExpansion<Scalar, Model::kStateDim, Model::kControlDim>;
  using Pose = Pose2<Scalar>;

  explicit DiffDriveTrackingCost(const DiffDriveCostParams& params = DiffDriveCostParams(), double dt_s = 0.05)
      : params_(params) {
    params_.validate();
    require(dt_s > 0 && std::isfinite(dt_s), "dt_s", "must be finite and > 0");
    const double dt = dt_s;
    wp_ = static_cast<Scalar>(dt * params_.position_weight);
    wh_ = static_cast<Scalar>(dt * params_.heading_weight);
    wv_ = static_cast<Scalar>(dt * params_.speed_weight);
    ww_ = static_cast<Scalar>(dt * params_.yaw_rate_weight);
    wa_ = static_cast<Scalar>(params_.accel_weight / dt);  // dt * w / dt^2
    walpha_ = static_cast<Scalar>(params_.yaw_accel_weight / dt);
    wpt_ = static_cast<Scalar>(params_.terminal_position_weight);
    wht_ = static_cast<Scalar>(params_.terminal_heading_weight);
    for (auto& p : poses_) p = Pose{};
    for (auto& u : nominal_) u.setZero();
  }

  /// Reference pose at step k (k in [0, N]).
  void set_reference_pose(int k, const Pose& pose) {
    OFFROAD_ASSERT(k >= 0 && k <= N, "reference pose index out of range");
    poses_[static_cast<std::size_t>(k)] = pose;
  }
  /// Nominal control at step k (k in [0, N)): the effort terms penalise deviation from it.
  void set_nominal_control(int k, const Control& u) {
    OFFROAD_ASSERT(k >= 0 && k < N, "nominal control index out of range");
    nominal_[static_cast<std::size_t>(k)] = u;
  }
  const Pose& reference_pose(int k) const { return poses_[static_cast<std::size_t>(k)]; }
  const Control& nominal_control(int k) const { return nominal_[static_cast<std::size_t>(k)]; }
  const DiffDriveCostParams& params() const noexcept { return params_; }

  Scalar stage_cost(int k, const State& x, const Control& u) const {
    const auto i = static_cast<std::size_t>(k);
    const Pose& r = poses_[i];
    const Scalar ex = x(Model::kX) - r.x;
    const Scalar ey = x(Model::kY) - r.y;
    const Scalar eh = wrap_angle(x(Model::kYaw) - r.yaw);
    const Scalar ev = u(Model::kSpeed) - nominal_[i](Model::kSpeed);
    const Scalar ew = u(Model::kYawRate) - nominal_[i](Model::kYawRate);
    const Scalar dv = u(Model::kSpeed) - x(Model::kLastSpeed);
    const Scalar dw = u(Model::kYawRate) - x(Model::kLastYawRate);
    return wp_ * (ex * ex + ey * ey) + wh_ * eh * eh + wv_ * ev * ev + ww_ * ew * ew + wa_ * dv * dv +
           walpha_ * dw * dw;
  }

  void stage_expansion(int k, const State& x, const Control& u, Expansion& e) const {
    const auto i = static_cast<std::size_t>(k);
    const Pose& r = poses_[i];
    const Scalar two = Scalar(2);
    const Scalar dv = u(Model::kSpeed) - x(Model::kLastSpeed);
    const Scalar dw = u(Model::kYawRate) - x(Model::kLastYawRate);
    e.lx << two * wp_ * (x(Model::kX) - r.x), two * wp_ * (x(Model::kY) - r.y),
        two * wh_ * wrap_angle(x(Model::kYaw) - r.yaw), -two * wa_ * dv, -two * walpha_ * dw;
    e.lu << two * wv_ * (u(Model::kSpeed) - nominal_[i](Model::kSpeed)) + two * wa_ * dv,
        two * ww_ * (u(Model::kYawRate) - nominal_[i](Model::kYawRate)) + two * walpha_ * dw;
    e.lxx.setZero();
    e.lxx.diagonal() << two * wp_, two * wp_, two * wh_, two * wa_, two * walpha_;
    e.luu.setZero();
    e.luu.diagonal() << two * (wv_ + wa_), two * (ww_ + walpha_);
    e.lux.setZero();
    e.lux(Model::kSpeed, Model::kLastSpeed) = -two * wa_;
    e.lux(Model::kYawRate, Model::kLastYawRate) = -two * walpha_;
  }

  Scalar terminal_cost(int k, const State& x) const {
    const Pose& r = poses_[static_cast<std::size_t>(k)];
    const Scalar ex = x(Model::kX) - r.x;
    const Scalar ey = x(Model::kY) - r.y;
    const Scalar eh = wrap_angle(x(Model::kYaw) - r.yaw);
    return wpt_ * (ex * ex + ey * ey) + wht_ * eh * eh;
  }

  void terminal_expansion(int k, const State& x, Expansion& e) const {
    const Pose& r = poses_[static_cast<std::size_t>(k)];
    const Scalar two = Scalar(2);
    e.lx.setZero();
    e.lx(Model::kX) = two * wpt_ * (x(Model::kX) - r.x);
    e.lx(Model::kY) = two * wpt_ * (x(Model::kY) - r.y);
    e.lx(Model::kYaw) = two * wht_ * wrap_angle(x(Model::kYaw) - r.yaw);
    e.lxx.setZero();
    e.lxx(Model::kX, Model::kX) = two * wpt_;
    e.lxx(Model::kY, Model::kY) = two * wpt_;
    e.lxx(Model::kYaw, Model::kYaw) = two * wht_;
    e.lu.setZero();
    e.luu.setZero();
    e.lux.setZero();
  }

 private:
  DiffDriveCostParams params_;
  Scalar wp_, wh_, wv_, ww_, wa_, walpha_, wpt_, wht_;
  static constexpr std::size_t kSize = static_cast<std::size_t>(N);
  std::array<Pose, kSize + 1> poses_;
  std::array<Control, kSize> nominal_;
};

}  // namespace offroad
