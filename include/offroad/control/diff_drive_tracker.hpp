#pragma once
/// \file
/// `DiffDriveTracker`: receding-horizon iLQR tracking of the sampler's selected trajectory.
///
/// Each control period: take the latest reference (poses and nominal (v, omega) at the control
/// period dt, first pose at the reference's start time), the time elapsed since that start and
/// the current pose; solve ILQR warm-started from the previous solution shifted by one step; return
/// the first command. When the solve fails, return the previous solution's next command (the one
/// it planned for now) and say so; with no previous solution left, decelerate to a stop within
/// the rate limits. The returned command is always finite and inside every limit.

#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <iterator>
#include <type_traits>
#include <utility>

#include "offroad/control/diff_drive.hpp"
#include "offroad/control/diff_drive_cost.hpp"
#include "offroad/control/ilqr.hpp"
#include "offroad/core/error.hpp"
#include "offroad/core/math.hpp"
#include "offroad/core/pose2.hpp"

namespace offroad {

/// Everything the tracker needs: vehicle limits and period, cost weights, solver settings.
struct DiffDriveTrackerParams {
  DiffDriveParams vehicle;
  DiffDriveCostParams cost;
  ILQRParams solver;

  void validate() const {
    vehicle.validate();
    cost.validate();
    solver.validate();
  }
};

/// How the returned command was obtained.
enum class TrackerStatus {
  kSolved,            ///< first control of a usable ILQR solution
  kFallbackPrevious,  ///< the solve failed: the previous solution's command for this step
  kFallbackStop,      ///< the solve failed and no previous solution covers this step: braking
};

inline const char* to_string(TrackerStatus status) noexcept {
  switch (status) {
    case TrackerStatus::kSolved:
      return "solved";
    case TrackerStatus::kFallbackPrevious:
      return "fallback_previous";
    case TrackerStatus::kFallbackStop:
      return "fallback_stop";
  }
  return "unknown";
}

/// The command to apply now and how it came about.
template <typename Scalar>
struct TrackerCommand {
  Scalar speed_mps = 0;
  Scalar yaw_rate_radps = 0;
  TrackerStatus status = TrackerStatus::kFallbackStop;
  ILQRResult solver;  ///< the solve behind it (its status says why a fallback happened)
  int horizon = 0;    ///< steps of reference used

  bool fallback() const noexcept { return status != TrackerStatus::kSolved; }
};

namespace detail {
template <typename T, typename = void>
struct HasSpeedMember : std::false_type {};
template <typename T>
struct HasSpeedMember<T, std::void_t<decltype(std::declval<const T&>().v), decltype(std::declval<const T&>().omega)>>
    : std::true_type {};

/// (v, omega) from a struct with `v` and `omega` members, or from anything indexable ([0], [1]).
template <typename Scalar, typename T>
Eigen::Matrix<Scalar, 2, 1> control_of(const T& c) {
  Eigen::Matrix<Scalar, 2, 1> u;
  if constexpr (HasSpeedMember<T>::value) {
    u << static_cast<Scalar>(c.v), static_cast<Scalar>(c.omega);
  } else {
    u << static_cast<Scalar>(c[0]), static_cast<Scalar>(c[1]);
  }
  return u;
}
}  // namespace detail

/// Receding-horizon diff-drive tracker over at most N steps (60 steps = 3 s at 0.05 s, the
/// sampler's horizon).
template <typename ScalarT = double, int N = 60>
class DiffDriveTracker {
 public:
  using Scalar = ScalarT;
  using Model = DiffDrive<Scalar>;
  using Cost = DiffDriveTrackingCost<Scalar, N>;
  using Solver = ILQR<Model, Cost, N>;
  using State = typename Model::State;
  using Control = typename Model::Control;
  using Pose = Pose2<Scalar>;

  explicit DiffDriveTracker(const DiffDriveTrackerParams& params = DiffDriveTrackerParams())
      : params_((params.validate(), params)),
        solver_(Model(params_.vehicle), Cost(params_.cost, params_.vehicle.dt_s), params_.solver) {
    last_command_.setZero();
    for (auto& u : previous_) u.setZero();
  }

  /// The command to apply now.
  /// `poses`: random-access range (operator[], std::size) of the reference's poses, elements with
  /// members x, y, yaw, spaced by the vehicle's dt_s. `controls`: nominal (v, omega) per step,
  /// elements with members v and omega or indexable [0], [1]; at least size(poses) - 1 of them.
  /// `elapsed_s`: time since poses[0]; the reference is interpolated from there on.
  template <typename PoseRange, typename ControlRange>
  TrackerCommand<Scalar> command(const Pose& pose, const PoseRange& poses, const ControlRange& controls,
                                 Scalar elapsed_s = Scalar(0)) {
    const int count = static_cast<int>(std::min(std::size(poses), std::size(controls) + 1));
    const Scalar dt = solver_.dynamics().dt();
    // Reference time in steps; an absurd or non-finite offset leaves no usable horizon.
    const Scalar offset = elapsed_s / dt;
    int first = 0;
    Scalar fraction = Scalar(0);
    int horizon = 0;
    if (std::isfinite(offset) && offset >= Scalar(0) && offset < static_cast<Scalar>(count)) {
      first = static_cast<int>(offset);
      fraction = offset - static_cast<Scalar>(first);
      const int available = count - 1 - first - (fraction > Scalar(0) ? 1 : 0);
      horizon = std::min(N, available);
    }

    if (horizon >= 1) {
      Cost& cost = solver_.cost();
      for (int k = 0; k <= horizon; ++k) {
        const auto i = static_cast<std::size_t>(first + k);
        cost.set_reference_pose(k, fraction > Scalar(0)
                                       ? interpolate(poses[i], poses[i + 1], fraction)
                                       : Pose{static_cast<Scalar>(poses[i].x), static_cast<Scalar>(poses[i].y),
                                              static_cast<Scalar>(poses[i].yaw)});
        if (k < horizon) {
          // Controls are piecewise constant over each step: take the one in force at this time.
          cost.set_nominal_control(k, detail::control_of<Scalar>(controls[i]));
        }
      }
      // Warm start: the previous solution from the step after the one just applied; the tail
      // beyond it (or everything, on a cold start) from the nominal controls.
      const int shift = steps_since_solution_ + 1;
      for (int k = 0; k < horizon; ++k) {
        const int from = k + shift;
        solver_.set_control(k, has_solution_ && from < previous_horizon_ ? previous_[static_cast<std::size_t>(from)]
                                                                         : cost.nominal_control(k));
      }
    }

    const State x0 = Model::make_state(pose, last_command_);
    TrackerCommand<Scalar> out;
    out.horizon = horizon;
    out.solver = solver_.solve(x0, horizon);
    if (out.solver.usable()) {
      for (int k = 0; k < horizon; ++k) previous_[static_cast<std::size_t>(k)] = solver_.control(k);
      previous_horizon_ = horizon;
      has_solution_ = true;
      steps_since_solution_ = 0;
      last_command_ = solver_.control(0);
      out.status = TrackerStatus::kSolved;
    } else {
      ++steps_since_solution_;
      Control u;
      if (has_solution_ && steps_since_solution_ < previous_horizon_) {
        u = previous_[static_cast<std::size_t>(steps_since_solution_)];
        out.status = TrackerStatus::kFallbackPrevious;
      } else {
        u.setZero();
        out.status = TrackerStatus::kFallbackStop;
      }
      // Both are consistent with the last command by construction; clamping keeps that true even
      // after a reset or a vehicle-limit change.
      State limits_state = x0;
      limits_state(Model::kLastSpeed) = last_command_(Model::kSpeed);
      limits_state(Model::kLastYawRate) = last_command_(Model::kYawRate);
      Control lower;
      Control upper;
      solver_.dynamics().control_bounds(limits_state, lower, upper);
      last_command_ = u.cwiseMax(lower).cwiseMin(upper);
      ++failures_;
    }
    out.speed_mps = last_command_(Model::kSpeed);
    out.yaw_rate_radps = last_command_(Model::kYawRate);
    return out;
  }

  /// Forgets the previous solution and sets the command considered currently applied (used for
  /// the rate limits of the next command), e.g. after the vehicle was stopped by someone else.
  void reset(const Control& applied_command = Control::Zero()) {
    has_solution_ = false;
    steps_since_solution_ = 0;
    previous_horizon_ = 0;
    last_command_ = applied_command;
  }

  /// The last command returned (or set by reset()).
  const Control& last_command() const noexcept { return last_command_; }
  /// Total number of fallbacks since construction.
  long failures() const noexcept { return failures_; }
  const Solver& solver() const noexcept { return solver_; }
  const DiffDriveTrackerParams& params() const noexcept { return params_; }

 private:
  template <typename P>
  static Pose interpolate(const P& a, const P& b, Scalar t) {
    const Scalar ax = static_cast<Scalar>(a.x);
    const Scalar ay = static_cast<Scalar>(a.y);
    const Scalar ayaw = static_cast<Scalar>(a.yaw);
    return Pose{ax + t * (static_cast<Scalar>(b.x) - ax), ay + t * (static_cast<Scalar>(b.y) - ay),
                ayaw + t * wrap_angle(static_cast<Scalar>(b.yaw) - ayaw)};
  }

  DiffDriveTrackerParams params_;
  Solver solver_;
  Control last_command_;
  std::array<Control, static_cast<std::size_t>(N)> previous_;
  int previous_horizon_ = 0;
  int steps_since_solution_ = 0;
  bool has_solution_ = false;
  long failures_ = 0;
};

}  // namespace offroad
