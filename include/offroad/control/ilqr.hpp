#pragma once
/// \file
/// `ILQR<Dynamics, Cost, N>`: a generic, control-limited iterative LQR (DDP with a
/// Gauss-Newton dynamics expansion) for fixed-size models.
///
/// Algorithm (Li & Todorov 2004; Tassa, Erez & Todorov 2012; Tassa, Mansard & Todorov 2014):
///  1. roll out the current control guess (clamped to the model's box) from x0;
///  2. linearise the dynamics (analytic Jacobians when the model has them, central finite
///     differences otherwise) and take the user cost's quadratic expansion along it;
///  3. backward pass: at every step solve the box-constrained QP on Quu + mu*I by projected
///     Newton (Tassa 2014) for the feed-forward step, and take feedback gains on the free
///     subspace only; a clamped control's row follows its bound (zero for a fixed box, the
///     bound's slope for a state-dependent one such as a rate limit);
///  4. forward pass with a backtracking line search on the expected-vs-actual cost reduction;
///  5. Levenberg-Marquardt regularisation mu grows (quadratically) on a failed backward pass or
///     line search and shrinks on success.
/// Everything lives in fixed-size storage sized by N: `solve()` allocates nothing.
///
/// Model concept (`Dynamics`):
///   using Scalar = ...; static constexpr int kStateDim, kControlDim;
///   void step(const State& x, const Control& u, State& x_next) const;          // discrete step
///   optional: void jacobians(const State& x, const Control& u, StateMatrix& A, InputMatrix& B) const;
///   optional: void control_bounds(const State& x, Control& lower, Control& upper) const;
///   optional: void control_bounds_jacobians(const State& x, GainMatrix& dlower_dx, GainMatrix& dupper_dx) const;
///             (slopes of state-dependent bounds such as rate limits; without it the box is
///             treated as locally constant, as in Tassa 2014)
/// Cost concept (`Cost`), k = 0 .. horizon-1 for stages and k = horizon for the terminal term:
///   Scalar stage_cost(int k, const State& x, const Control& u) const;
///   void stage_expansion(int k, const State& x, const Control& u, CostExpansion<...>& e) const;
///   Scalar terminal_cost(int k, const State& x) const;
///   void terminal_expansion(int k, const State& x, CostExpansion<...>& e) const;  // lx, lxx only

#include <Eigen/Core>
#include <Eigen/LU>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <limits>
#include <type_traits>
#include <utility>

#include "offroad/control/detail/box_qp.hpp"
#include "offroad/control/detail/ilqr_model_traits.hpp"
#include "offroad/core/assert.hpp"
#include "offroad/core/error.hpp"
#include "offroad/core/small_cholesky.hpp"

namespace offroad {

/// Solver settings. Tolerances are relative where noted; times in seconds.
struct ILQRParams {
  int max_iterations = 50;             ///< iteration cap (forward passes attempted)
  double cost_tolerance = 1e-6;        ///< stop when an accepted step lowers the cost by < this * max(1, cost)
  double gradient_tolerance = 1e-5;    ///< stop when max |k_i| / (|u_i| + 1) < this (with mu at its floor)
  double time_budget_s = 0.0;          ///< wall-clock budget per solve; 0 = unlimited
  double regularization_init = 0.0;    ///< mu at the start of a solve
  double regularization_min = 1e-6;    ///< below this mu snaps to 0
  double regularization_max = 1e10;    ///< above this the solve stops with kRegularizationLimit
  double regularization_factor = 1.6;  ///< base of the quadratic mu schedule (Tassa 2012), > 1
  int line_search_steps = 10;          ///< step sizes tried: 1, f, f^2, ...
  double line_search_factor = 0.5;     ///< f in (0, 1)
  double min_reduction_ratio = 1e-4;   ///< accept a step when actual / expected reduction exceeds this
  double finite_difference_step = 0;   ///< relative step for numerical Jacobians; 0 = cbrt(epsilon)
  int box_qp_max_iterations = 30;      ///< projected-Newton iterations per step
  double box_qp_tolerance = 1e-10;     ///< free-gradient norm at which the box QP stops

  /// Throws InvalidParameter naming the first offending field.
  void validate() const {
    require(max_iterations >= 1, "max_iterations", "must be at least 1");
    require(cost_tolerance >= 0, "cost_tolerance", "must be >= 0");
    require(gradient_tolerance >= 0, "gradient_tolerance", "must be >= 0");
    require(time_budget_s >= 0 && std::isfinite(time_budget_s), "time_budget_s", "must be finite and >= 0");
    require(regularization_min > 0, "regularization_min", "must be > 0");
    require(regularization_max > regularization_min, "regularization_max", "must exceed regularization_min");
    require(regularization_init >= 0 && regularization_init < regularization_max, "regularization_init",
            "must be in [0, regularization_max)");
    require(regularization_factor > 1, "regularization_factor", "must be > 1");
    require(line_search_steps >= 1, "line_search_steps", "must be at least 1");
    require(line_search_factor > 0 && line_search_factor < 1, "line_search_factor", "must be in (0, 1)");
    require(min_reduction_ratio >= 0 && min_reduction_ratio < 1, "min_reduction_ratio", "must be in [0, 1)");
    require(finite_difference_step >= 0 && finite_difference_step < 1, "finite_difference_step", "must be in [0, 1)");
    require(box_qp_max_iterations >= 1, "box_qp_max_iterations", "must be at least 1");
    require(box_qp_tolerance > 0, "box_qp_tolerance", "must be > 0");
  }
};

/// Why a solve stopped.
enum class ILQRStatus {
  kConverged,            ///< cost change, predicted change or gradient below tolerance
  kMaxIterations,        ///< iteration cap reached; best trajectory so far kept
  kTimeBudget,           ///< time budget used up; best trajectory so far kept
  kStalled,              ///< no step lowers the cost even with mu at its maximum: a (non-smooth)
                         ///< local minimum; the best trajectory found is kept and usable
  kRegularizationLimit,  ///< backward pass failed up to the maximum mu (broken model or cost, NaN
                         ///< derivatives, non-convex Quu): nothing usable
  kNonFiniteCost,        ///< the initial rollout's cost is NaN or infinite (bad reference, overflow)
  kNonFiniteInput,       ///< x0 contains NaN or Inf
  kInvalidHorizon,       ///< horizon outside [1, N]
};

/// A short, stable name for logs.
inline const char* to_string(ILQRStatus status) noexcept {
  switch (status) {
    case ILQRStatus::kConverged:
      return "converged";
    case ILQRStatus::kMaxIterations:
      return "max_iterations";
    case ILQRStatus::kTimeBudget:
      return "time_budget";
    case ILQRStatus::kStalled:
      return "stalled";
    case ILQRStatus::kRegularizationLimit:
      return "regularization_limit";
    case ILQRStatus::kNonFiniteCost:
      return "non_finite_cost";
    case ILQRStatus::kNonFiniteInput:
      return "non_finite_input";
    case ILQRStatus::kInvalidHorizon:
      return "invalid_horizon";
  }
  return "unknown";
}

/// Outcome of one solve.
struct ILQRResult {
  ILQRStatus status = ILQRStatus::kInvalidHorizon;
  int iterations = 0;         ///< forward passes attempted (accepted or not)
  int backward_failures = 0;  ///< backward passes rejected (non-PD Quu or box QP failure)
  double initial_cost = 0;    ///< cost of the clamped initial guess
  double cost = 0;            ///< cost of the returned trajectory
  double regularization = 0;  ///< mu when the solve stopped
  double gradient_norm = 0;   ///< last max |k_i| / (|u_i| + 1)
  double solve_time_s = 0;

  /// True when the returned trajectory is a finite, bound-respecting rollout no worse than the
  /// initial guess (converged, stalled, or stopped early by the cap or the budget).
  bool usable() const noexcept {
    return status == ILQRStatus::kConverged || status == ILQRStatus::kMaxIterations ||
           status == ILQRStatus::kTimeBudget || status == ILQRStatus::kStalled;
  }
};

/// Quadratic expansion of a stage (or terminal: lx, lxx only) cost.
template <typename Scalar, int NX, int NU>
struct CostExpansion {
  Eigen::Matrix<Scalar, NX, 1> lx;
  Eigen::Matrix<Scalar, NU, 1> lu;
  Eigen::Matrix<Scalar, NX, NX> lxx;
  Eigen::Matrix<Scalar, NU, NU> luu;
  Eigen::Matrix<Scalar, NU, NX> lux;
};

/// Central finite-difference Jacobians of `dynamics.step` at (x, u): A = df/dx, B = df/du.
/// `relative_step` 0 picks cbrt(epsilon) of the scalar type (the optimum for central differences).
template <typename Dynamics>
void finite_difference_jacobians(
    const Dynamics& dynamics, const Eigen::Matrix<typename Dynamics::Scalar, Dynamics::kStateDim, 1>& x,
    const Eigen::Matrix<typename Dynamics::Scalar, Dynamics::kControlDim, 1>& u,
    Eigen::Matrix<typename Dynamics::Scalar, Dynamics::kStateDim, Dynamics::kStateDim>& A,
    Eigen::Matrix<typename Dynamics::Scalar, Dynamics::kStateDim, Dynamics::kControlDim>& B, double relative_step = 0) {
  using Scalar = typename Dynamics::Scalar;
  using State = Eigen::Matrix<Scalar, Dynamics::kStateDim, 1>;
  using Control = Eigen::Matrix<Scalar, Dynamics::kControlDim, 1>;
  const Scalar base =
      relative_step > 0 ? static_cast<Scalar>(relative_step) : std::cbrt(std::numeric_limits<Scalar>::epsilon());
  State plus;
  State minus;
  State xp = x;
  for (int i = 0; i < Dynamics::kStateDim; ++i) {
    const Scalar h = base * std::max(Scalar(1), std::abs(x(i)));
    xp(i) = x(i) + h;
    dynamics.step(xp, u, plus);
    xp(i) = x(i) - h;
    dynamics.step(xp, u, minus);
    xp(i) = x(i);
    A.col(i) = (plus - minus) / (Scalar(2) * h);
  }
  Control up = u;
  for (int j = 0; j < Dynamics::kControlDim; ++j) {
    const Scalar h = base * std::max(Scalar(1), std::abs(u(j)));
    up(j) = u(j) + h;
    dynamics.step(x, up, plus);
    up(j) = u(j) - h;
    dynamics.step(x, up, minus);
    up(j) = u(j);
    B.col(j) = (plus - minus) / (Scalar(2) * h);
  }
}

/// Largest absolute difference between a model's analytic Jacobians and central finite
/// differences at (x, u): the check for a hand-derived `jacobians()`.
template <typename Dynamics>
typename Dynamics::Scalar jacobian_error(const Dynamics& dynamics,
                                         const Eigen::Matrix<typename Dynamics::Scalar, Dynamics::kStateDim, 1>& x,
                                         const Eigen::Matrix<typename Dynamics::Scalar, Dynamics::kControlDim, 1>& u,
                                         double relative_step = 0) {
  static_assert(detail::HasJacobians<Dynamics>::value, "jacobian_error needs a model with jacobians()");
  using Scalar = typename Dynamics::Scalar;
  Eigen::Matrix<Scalar, Dynamics::kStateDim, Dynamics::kStateDim> A;
  Eigen::Matrix<Scalar, Dynamics::kStateDim, Dynamics::kControlDim> B;
  Eigen::Matrix<Scalar, Dynamics::kStateDim, Dynamics::kStateDim> A_fd;
  Eigen::Matrix<Scalar, Dynamics::kStateDim, Dynamics::kControlDim> B_fd;
  dynamics.jacobians(x, u, A, B);
  finite_difference_jacobians(dynamics, x, u, A_fd, B_fd, relative_step);
  return std::max((A - A_fd).cwiseAbs().maxCoeff(), (B - B_fd).cwiseAbs().maxCoeff());
}

/// Control-limited iLQR over a horizon of at most N steps (the active horizon is chosen per
/// solve, so a shorter reference near the end of a trajectory needs no other instance).
template <typename Dynamics, typename Cost, int N>
class ILQR {
 public:
  using Scalar = typename Dynamics::Scalar;
  static constexpr int kStateDim = Dynamics::kStateDim;
  static constexpr int kControlDim = Dynamics::kControlDim;
  static constexpr int kMaxHorizon = N;
  static constexpr std::size_t kSize = static_cast<std::size_t>(N);
  static constexpr bool kHasAnalyticJacobians = detail::HasJacobians<Dynamics>::value;
  static constexpr bool kHasControlBounds = detail::HasControlBounds<Dynamics>::value;
  static constexpr bool kHasBoundJacobians = detail::HasBoundJacobians<Dynamics>::value;

  static_assert(std::is_floating_point_v<Scalar>, "ILQR needs a floating-point Scalar");
  static_assert(kStateDim >= 1 && kControlDim >= 1, "ILQR needs fixed, positive state and control sizes");
  static_assert(N >= 1, "ILQR needs a maximum horizon N >= 1");

  using State = Eigen::Matrix<Scalar, kStateDim, 1>;
  using Control = Eigen::Matrix<Scalar, kControlDim, 1>;
  using StateMatrix = Eigen::Matrix<Scalar, kStateDim, kStateDim>;
  using InputMatrix = Eigen::Matrix<Scalar, kStateDim, kControlDim>;
  using GainMatrix = Eigen::Matrix<Scalar, kControlDim, kStateDim>;
  using ControlMatrix = Eigen::Matrix<Scalar, kControlDim, kControlDim>;
  using Expansion = CostExpansion<Scalar, kStateDim, kControlDim>;

  /// Takes copies of the model and the cost (reach them again through dynamics() / cost()).
  /// The initial control guess is zero.
  explicit ILQR(Dynamics dynamics = Dynamics(), Cost cost = Cost(), const ILQRParams& params = ILQRParams())
      : dynamics_(std::move(dynamics)), cost_(std::move(cost)), params_(params) {
    params_.validate();
    for (auto& u : controls_) u.setZero();
    for (auto& k : feedforward_) k.setZero();
    for (auto& K : gains_) K.setZero();
    for (auto& x : states_) x.setZero();
  }

  /// Optimises the stored control guess from x0 over `horizon` steps (1 .. N). On a usable result
  /// controls(0 .. horizon-1) and states(0 .. horizon) hold the optimised, bound-respecting
  /// trajectory; otherwise the controls are finite (the clamped guess, the best rollout found
  /// before a kRegularizationLimit, or untouched for kInvalidHorizon) but not to be trusted.
  /// Never allocates.
  const ILQRResult& solve(const State& x0, int horizon = N) {
    const auto start = std::chrono::steady_clock::now();
    result_ = ILQRResult{};
    if (horizon < 1 || horizon > N) {
      result_.status = ILQRStatus::kInvalidHorizon;
      return result_;
    }
    horizon_ = horizon;
    if (!x0.allFinite()) {
      result_.status = ILQRStatus::kNonFiniteInput;
      return finish(start);
    }
    const Scalar cost = initial_rollout(x0);
    result_.initial_cost = static_cast<double>(cost);
    result_.cost = result_.initial_cost;
    if (!std::isfinite(cost) || !controls_finite()) {
      sanitize_controls();
      result_.status = ILQRStatus::kNonFiniteCost;
      return finish(start);
    }
    optimize(cost, start);
    return finish(start);
  }

  /// Warm start for the next receding-horizon solve: drops the first `steps` controls (already
  /// applied) and repeats the last one at the tail.
  void shift_controls(int steps = 1) {
    OFFROAD_ASSERT(steps >= 0, "shift_controls needs a non-negative step count");
    const int h = horizon_;
    for (int k = 0; k < h; ++k) {
      controls_[idx(k)] = controls_[idx(std::min(k + steps, h - 1))];
      feedforward_[idx(k)].setZero();
    }
  }

  /// Sets the k-th control of the initial guess (k in [0, N)).
  void set_control(int k, const Control& u) {
    OFFROAD_ASSERT(k >= 0 && k < N, "control index out of range");
    controls_[idx(k)] = u;
  }
  /// Sets every control of the initial guess to u (a cold start).
  void fill_controls(const Control& u) {
    for (auto& c : controls_) c = u;
    for (auto& k : feedforward_) k.setZero();
  }

  /// Optimised (or guessed) control k, k in [0, N).
  const Control& control(int k) const {
    OFFROAD_ASSERT(k >= 0 && k < N, "control index out of range");
    return controls_[idx(k)];
  }
  /// Rolled-out state k, k in [0, horizon()].
  const State& state(int k) const {
    OFFROAD_ASSERT(k >= 0 && k <= N, "state index out of range");
    return states_[idx(k)];
  }
  /// Feedback gain of step k from the last successful backward pass (rows of clamped controls are 0).
  const GainMatrix& gain(int k) const {
    OFFROAD_ASSERT(k >= 0 && k < N, "gain index out of range");
    return gains_[idx(k)];
  }
  /// Feed-forward step of step k from the last successful backward pass.
  const Control& feedforward(int k) const {
    OFFROAD_ASSERT(k >= 0 && k < N, "feedforward index out of range");
    return feedforward_[idx(k)];
  }

  int horizon() const noexcept { return horizon_; }
  const ILQRResult& result() const noexcept { return result_; }
  const ILQRParams& params() const noexcept { return params_; }
  Dynamics& dynamics() noexcept { return dynamics_; }
  const Dynamics& dynamics() const noexcept { return dynamics_; }
  Cost& cost() noexcept { return cost_; }
  const Cost& cost() const noexcept { return cost_; }

  /// A = df/dx, B = df/du at (x, u): the model's analytic Jacobians when it has them, else
  /// central finite differences.
  void linearize(const State& x, const Control& u, StateMatrix& A, InputMatrix& B) const {
    if constexpr (kHasAnalyticJacobians) {
      dynamics_.jacobians(x, u, A, B);
    } else {
      finite_difference_jacobians(dynamics_, x, u, A, B, params_.finite_difference_step);
    }
  }

  /// Clamps u into the model's (possibly state-dependent) control box at x; no-op without bounds.
  void clamp_control(const State& x, Control& u) const {
    if constexpr (kHasControlBounds) {
      Control lower;
      Control upper;
      dynamics_.control_bounds(x, lower, upper);
      u = u.cwiseMax(lower).cwiseMin(upper);
    } else {
      (void)x;
      (void)u;
    }
  }

 private:
  static std::size_t idx(int k) { return static_cast<std::size_t>(k); }

  static double seconds_since(std::chrono::steady_clock::time_point start) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }

  const ILQRResult& finish(std::chrono::steady_clock::time_point start) {
    result_.solve_time_s = seconds_since(start);
    return result_;
  }

  bool controls_finite() const {
    for (int k = 0; k < horizon_; ++k) {
      if (!controls_[idx(k)].allFinite()) return false;
    }
    return true;
  }

  void sanitize_controls() {
    for (int k = 0; k < horizon_; ++k) {
      for (int j = 0; j < kControlDim; ++j) {
        if (!std::isfinite(controls_[idx(k)](j))) controls_[idx(k)](j) = Scalar(0);
      }
    }
  }

  // Tassa 2012's schedule: the factor itself grows while failures repeat, so a hopeless problem
  // reaches regularization_max in a few dozen tries and an easy one returns to mu = 0 quickly.
  bool increase(double& mu, double& delta) const {
    delta = std::max(params_.regularization_factor, delta * params_.regularization_factor);
    mu = std::max(params_.regularization_min, mu * delta);
    return mu <= params_.regularization_max;
  }
  void decrease(double& mu, double& delta) const {
    delta = std::min(1.0 / params_.regularization_factor, delta / params_.regularization_factor);
    mu = mu * delta;
    if (mu < params_.regularization_min) mu = 0.0;
  }

  void expand() {
    for (int k = 0; k < horizon_; ++k) {
      linearize(states_[idx(k)], controls_[idx(k)], A_[idx(k)], B_[idx(k)]);
      cost_.stage_expansion(k, states_[idx(k)], controls_[idx(k)], expansions_[idx(k)]);
      if constexpr (kHasControlBounds) {
        dynamics_.control_bounds(states_[idx(k)], lower_[idx(k)], upper_[idx(k)]);
      }
      if constexpr (kHasBoundJacobians) {
        dynamics_.control_bounds_jacobians(states_[idx(k)], dlower_[idx(k)], dupper_[idx(k)]);
      }
    }
    cost_.terminal_expansion(horizon_, states_[idx(horizon_)], terminal_);
  }

  // Rolls out the clamped guess from x0 (so the nominal trajectory is always feasible; non-finite
  // controls become 0) and returns its cost.
  Scalar initial_rollout(const State& x0) {
    states_[0] = x0;
    Scalar cost = Scalar(0);
    for (int k = 0; k < horizon_; ++k) {
      Control& u = controls_[idx(k)];
      for (int j = 0; j < kControlDim; ++j) {
        if (!std::isfinite(u(j))) u(j) = Scalar(0);
      }
      clamp_control(states_[idx(k)], u);
      cost += cost_.stage_cost(k, states_[idx(k)], u);
      dynamics_.step(states_[idx(k)], u, states_[idx(k + 1)]);
    }
    cost += cost_.terminal_cost(horizon_, states_[idx(horizon_)]);
    return cost;
  }

  // The iterations from the finite initial rollout of `cost` until a status is set: expand,
  // backward pass (raising mu until it succeeds), convergence test, line search, accept or raise mu.
  void optimize(Scalar cost, std::chrono::steady_clock::time_point start) {
    double mu = params_.regularization_init;
    double delta = 1.0;
    bool expansion_current = false;
    for (int k = 0; k < horizon_; ++k) feedforward_[idx(k)].setZero();
    while (!out_of_budget(start)) {
      if (!expansion_current) {
        expand();
        expansion_current = true;
      }
      if (!backward_pass(static_cast<Scalar>(mu))) {
        ++result_.backward_failures;
        if (!increase(mu, delta)) {
          result_.status = ILQRStatus::kRegularizationLimit;
          break;
        }
        continue;
      }
      if (stationary(mu, cost)) {
        result_.status = ILQRStatus::kConverged;
        break;
      }
      ++result_.iterations;
      Scalar new_cost = cost;
      if (line_search(cost, new_cost)) {
        std::swap(states_, candidate_states_);
        std::swap(controls_, candidate_controls_);
        const Scalar reduction = cost - new_cost;
        cost = new_cost;
        result_.cost = static_cast<double>(cost);
        expansion_current = false;
        decrease(mu, delta);
        if (static_cast<double>(reduction) <
            params_.cost_tolerance * std::max(1.0, std::abs(static_cast<double>(cost)))) {
          result_.status = ILQRStatus::kConverged;
          break;
        }
      } else if (!increase(mu, delta)) {
        result_.status = ILQRStatus::kStalled;
        break;
      }
    }
    result_.regularization = mu;
  }

  // Sets kMaxIterations or kTimeBudget and returns true when the next iteration is not allowed.
  bool out_of_budget(std::chrono::steady_clock::time_point start) {
    if (result_.iterations >= params_.max_iterations) {
      result_.status = ILQRStatus::kMaxIterations;
      return true;
    }
    if (params_.time_budget_s > 0 && seconds_since(start) >= params_.time_budget_s) {
      result_.status = ILQRStatus::kTimeBudget;
      return true;
    }
    return false;
  }

  // After a successful backward pass, with mu at its floor: the feed-forward steps are below the
  // gradient tolerance, or the model predicts less improvement than the cost tolerance (a
  // stationary point to within what the cost can resolve; in float the line search would only
  // chase rounding noise). Records the gradient norm.
  bool stationary(double mu, Scalar cost) {
    result_.gradient_norm = static_cast<double>(gradient_norm());
    if (result_.gradient_norm < params_.gradient_tolerance && mu <= params_.regularization_min) return true;
    return mu <= params_.regularization_min &&
           -static_cast<double>(dv1_ + dv2_) <
               params_.cost_tolerance * std::max(1.0, std::abs(static_cast<double>(cost)));
  }

  // Backtracking on the step size alpha = 1, f, f^2, ...: accepts the first candidate rollout whose
  // actual reduction is positive and a large enough fraction of the expected one. On success the
  // candidate buffers hold it and new_cost its cost.
  bool line_search(Scalar cost, Scalar& new_cost) {
    Scalar alpha = Scalar(1);
    for (int trial = 0; trial < params_.line_search_steps; ++trial) {
      new_cost = forward_pass(alpha);
      const Scalar actual = cost - new_cost;
      const Scalar expected = -(alpha * dv1_ + alpha * alpha * dv2_);
      if (std::isfinite(new_cost) && actual > Scalar(0) &&
          (expected <= Scalar(0) || actual / expected > static_cast<Scalar>(params_.min_reduction_ratio))) {
        return true;
      }
      alpha *= static_cast<Scalar>(params_.line_search_factor);
    }
    return false;
  }

  bool backward_pass(Scalar mu) {
    State vx = terminal_.lx;
    StateMatrix vxx = terminal_.lxx;
    dv1_ = Scalar(0);
    dv2_ = Scalar(0);
    for (int k = horizon_ - 1; k >= 0; --k) {
      const std::size_t i = idx(k);
      const StateMatrix& A = A_[i];
      const InputMatrix& B = B_[i];
      const Expansion& e = expansions_[i];
      const Eigen::Matrix<Scalar, kControlDim, kStateDim> bt_vxx = B.transpose() * vxx;
      const State qx = e.lx + A.transpose() * vx;
      const Control qu = e.lu + B.transpose() * vx;
      const StateMatrix qxx = e.lxx + A.transpose() * vxx * A;
      const ControlMatrix quu = e.luu + bt_vxx * B;
      const GainMatrix qux = e.lux + bt_vxx * A;
      ControlMatrix quu_reg = quu;
      quu_reg.diagonal().array() += mu;
      if (!quu_reg.allFinite() || !qux.allFinite() || !qu.allFinite()) return false;

      Control& kff = feedforward_[i];
      GainMatrix& K = gains_[i];
      if (!step_gains(i, quu_reg, qu, qux, kff, K)) return false;
      if (!kff.allFinite() || !K.allFinite()) return false;

      // Value update valid for any (k, K), not only the unconstrained optimum (Tassa 2012 eq. 11).
      const Eigen::Matrix<Scalar, kStateDim, kControlDim> kt_quu = K.transpose() * quu;
      vx = qx + kt_quu * kff + K.transpose() * qu + qux.transpose() * kff;
      vxx = qxx + kt_quu * K + K.transpose() * qux + qux.transpose() * K;
      vxx = Scalar(0.5) * (vxx + vxx.transpose()).eval();
      dv1_ += kff.dot(qu);
      dv2_ += Scalar(0.5) * kff.dot(quu * kff);
    }
    return vx.allFinite() && vxx.allFinite();
  }

  // The feed-forward step and feedback gain of step i from its Q expansion (quu_reg: regularised):
  // the box QP and free-subspace gains with a control box, the Newton step without.
  bool step_gains(std::size_t i, const ControlMatrix& quu_reg, const Control& qu, const GainMatrix& qux, Control& kff,
                  GainMatrix& K) {
    if constexpr (kHasControlBounds) {
      // The QP is over the step du = u - u_nominal, so the box shifts by the nominal control.
      const Control lower = lower_[i] - controls_[i];
      const Control upper = upper_[i] - controls_[i];
      if (!box_qp_.solve(quu_reg, qu, lower, upper, kff, params_.box_qp_max_iterations,
                         static_cast<Scalar>(params_.box_qp_tolerance))) {
        return false;
      }
      // A clamped control follows its bound: du_c = G_c dx, with G_c the bound's slope in x
      // (zero for a fixed box, 1 on the previous-command component for a rate limit). The free
      // controls are optimal given that: K_f = -Quu_ff^-1 (Qux_f + Quu_fc G_c).
      GainMatrix bound_slope = GainMatrix::Zero();
      if constexpr (kHasBoundJacobians) {
        for (int j = 0; j < kControlDim; ++j) {
          if (!box_qp_.clamped(j)) continue;
          bound_slope.row(j) = kff(j) <= lower(j) ? dlower_[i].row(j) : dupper_[i].row(j);
        }
      }
      GainMatrix rhs = qux + quu_reg * bound_slope;
      for (int j = 0; j < kControlDim; ++j) {
        if (box_qp_.clamped(j)) rhs.row(j).setZero();
      }
      K = -(box_qp_.free_inverse * rhs);
      for (int j = 0; j < kControlDim; ++j) {
        if (box_qp_.clamped(j)) K.row(j) = bound_slope.row(j);
      }
    } else {
      cholesky_factor_ = quu_reg;
      if (!detail::cholesky_in_place(cholesky_factor_)) return false;
      const ControlMatrix quu_inverse = quu_reg.inverse();
      kff = -(quu_inverse * qu);
      K = -(quu_inverse * qux);
    }
    return true;
  }

  Scalar gradient_norm() const {
    Scalar worst = Scalar(0);
    for (int k = 0; k < horizon_; ++k) {
      const std::size_t i = idx(k);
      const Scalar g = (feedforward_[i].array().abs() / (controls_[i].array().abs() + Scalar(1))).maxCoeff();
      worst = std::max(worst, g);
    }
    return worst;
  }

  Scalar forward_pass(Scalar alpha) {
    candidate_states_[0] = states_[0];
    Scalar cost = Scalar(0);
    for (int k = 0; k < horizon_; ++k) {
      const std::size_t i = idx(k);
      const State& x = candidate_states_[i];
      Control& u = candidate_controls_[i];
      u = controls_[i] + alpha * feedforward_[i] + gains_[i] * (x - states_[i]);
      clamp_control(x, u);
      cost += cost_.stage_cost(k, x, u);
      dynamics_.step(x, u, candidate_states_[i + 1]);
    }
    cost += cost_.terminal_cost(horizon_, candidate_states_[idx(horizon_)]);
    if (!std::isfinite(cost)) return std::numeric_limits<Scalar>::infinity();
    return cost;
  }

  Dynamics dynamics_;
  Cost cost_;
  ILQRParams params_;
  ILQRResult result_;
  int horizon_ = N;

  std::array<State, kSize + 1> states_;
  std::array<Control, kSize> controls_;
  std::array<State, kSize + 1> candidate_states_;
  std::array<Control, kSize> candidate_controls_;
  std::array<Control, kSize> feedforward_;
  std::array<GainMatrix, kSize> gains_;
  std::array<StateMatrix, kSize> A_;
  std::array<InputMatrix, kSize> B_;
  std::array<Expansion, kSize> expansions_;
  std::array<Control, kSize> lower_;
  std::array<Control, kSize> upper_;
  std::array<GainMatrix, kSize> dlower_;
  std::array<GainMatrix, kSize> dupper_;
  Expansion terminal_;
  Scalar dv1_ = Scalar(0);
  Scalar dv2_ = Scalar(0);
  detail::BoxQP<Scalar, kControlDim> box_qp_;
  ControlMatrix cholesky_factor_;  // the positive-definiteness test of Quu + mu I
};

}  // namespace offroad
