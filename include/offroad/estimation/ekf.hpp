#pragma once
/// \file
/// `EKF<Model>`: a fixed-size extended Kalman filter over any process model and any measurement
/// model.
///
/// Process model concept (all members const, nothing virtual):
/// \code
///   struct Model {
///     using Scalar = double;                     // float or double
///     static constexpr int kStateSize = 5;       // N
///     static constexpr int kControlSize = 0;     // U (0 allowed)
///     static constexpr std::uint32_t kAngleMask = 1u << 2;   // optional: bit i = state i is an angle
///     State transition(const State& x, const Control& u, Scalar dt) const;           // f(x, u, dt)
///     void process_noise(const State& x, const Control& u, Scalar dt, Covariance& Q) const;
///     void transition_jacobian(const State& x, const Control& u, Scalar dt, Covariance& F) const;  // optional
///   };
/// \endcode
/// Measurement model concept (its own size M):
/// \code
///   struct Measurement {
///     static constexpr int kSize = 2;                          // M
///     static constexpr std::uint32_t kAngleMask = 0;           // optional: bit i = z_i is an angle
///     Eigen::Matrix<Scalar, M, 1> measure(const State& x) const;                      // h(x)
///     void measure_jacobian(const State& x, Eigen::Matrix<Scalar, M, N>& H) const;     // optional
///   };
/// \endcode
/// Where a model has no analytic Jacobian, a central-difference Jacobian is used (angle outputs
/// differenced with wrapping). The innovation covariance S is factored with Cholesky (LLT), never
/// inverted; the covariance update is Joseph's form, which stays symmetric positive semi-definite
/// for any gain, and P is re-symmetrised after every step so rounding cannot accumulate asymmetry.

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <type_traits>
#include <utility>

#include "offroad/core/assert.hpp"
#include "offroad/core/error.hpp"
#include "offroad/core/math.hpp"
#include "offroad/core/small_cholesky.hpp"

namespace offroad {

/// Outcome of one measurement. Everything except kAccepted leaves the estimate untouched.
enum class MeasurementStatus : std::uint8_t {
  kAccepted = 0,
  kRejectedGate,            ///< Mahalanobis distance² (NIS) above the chi-square gate: an outlier
  kRejectedNonFinite,       ///< NaN/Inf in the value, its covariance, its timestamp or h(x)
  kRejectedNumerical,       ///< R not a covariance (not PSD), S not positive definite, or the update overflowed
                            ///< or left P indefinite beyond rounding
  kRejectedTooOld,          ///< PlanarFusion: older than the oldest state in the replay history
  kRejectedFuture,          ///< PlanarFusion: too far ahead of the newest state (a wild timestamp)
  kRejectedNotInitialized,  ///< PlanarFusion: arrived before reset()
};
/// Number of MeasurementStatus values (for per-status counter arrays).
inline constexpr int kMeasurementStatusCount = 7;

/// A short fixed name for logs ("accepted", "gate", "too_old", ...: snake_case like every to_string); never allocates.
inline const char* to_string(MeasurementStatus status) {
  switch (status) {
    case MeasurementStatus::kAccepted:
      return "accepted";
    case MeasurementStatus::kRejectedGate:
      return "gate";
    case MeasurementStatus::kRejectedNonFinite:
      return "non_finite";
    case MeasurementStatus::kRejectedNumerical:
      return "numerical";
    case MeasurementStatus::kRejectedTooOld:
      return "too_old";
    case MeasurementStatus::kRejectedFuture:
      return "future";
    case MeasurementStatus::kRejectedNotInitialized:
      return "not_initialized";
  }
  return "unknown";
}

/// Result of EKF::update and of PlanarFusion's measurement inputs.
struct UpdateResult {
  MeasurementStatus status = MeasurementStatus::kAccepted;
  /// Normalised innovation squared yᵀ S⁻¹ y (chi-square with M dof for a consistent filter); NaN
  /// when it was not computed (non-finite input, too old, ...).
  double nis = std::numeric_limits<double>::quiet_NaN();
  bool accepted() const { return status == MeasurementStatus::kAccepted; }
};

/// Operation counts of one EKF (or of a PlanarFusion, which keeps its own per-sensor counts).
struct EkfCounters {
  std::uint64_t predictions = 0;
  /// predict() calls not integrated: dt <= 0, non-finite dt, or a non-finite f(x) or covariance.
  std::uint64_t predictions_skipped = 0;
  /// update() outcomes, indexed by MeasurementStatus.
  std::array<std::uint64_t, kMeasurementStatusCount> updates{};

  std::uint64_t count(MeasurementStatus status) const { return updates[static_cast<std::size_t>(status)]; }
  std::uint64_t rejected() const {
    std::uint64_t total = 0;
    for (std::size_t i = 1; i < updates.size(); ++i) total += updates[i];
    return total;
  }
};

/// Settings of EKF.
struct EkfParams {
  /// Floor on the diagonal of P after each step: keeps P positive definite when a model has
  /// no process noise on some state and the measurements pin it exactly.
  double min_variance = 1e-12;

  void validate() const {
    require(std::isfinite(min_variance) && min_variance >= 0.0, "min_variance", "must be finite and >= 0");
  }
};

namespace detail {

template <typename T, typename = void>
struct AngleMaskOf : std::integral_constant<std::uint32_t, 0u> {};
template <typename T>
struct AngleMaskOf<T, std::void_t<decltype(T::kAngleMask)>> : std::integral_constant<std::uint32_t, T::kAngleMask> {};

template <typename M, typename X, typename U, typename S, typename F, typename = void>
struct HasTransitionJacobian : std::false_type {};
template <typename M, typename X, typename U, typename S, typename F>
struct HasTransitionJacobian<
    M, X, U, S, F,
    std::void_t<decltype(std::declval<const M&>().transition_jacobian(
        std::declval<const X&>(), std::declval<const U&>(), std::declval<S>(), std::declval<F&>()))>> : std::true_type {
};

template <typename M, typename X, typename H, typename = void>
struct HasMeasureJacobian : std::false_type {};
template <typename M, typename X, typename H>
struct HasMeasureJacobian<
    M, X, H,
    std::void_t<decltype(std::declval<const M&>().measure_jacobian(std::declval<const X&>(), std::declval<H&>()))>>
    : std::true_type {};

/// wrap_angle that returns an angle already in [-pi, pi) bit-for-bit unchanged: (a + pi) - pi
/// rounds, and a filter that re-wraps its state on every step would then drift, and a replayed
/// history would not reproduce the in-order result exactly.
template <typename Scalar>
inline Scalar wrap_if_needed(Scalar angle) {
  if (angle >= -kPi<Scalar> && angle < kPi<Scalar>) return angle;
  return wrap_angle(angle);
}

template <std::uint32_t kMask, typename Vector>
inline void wrap_components(Vector& v) {
  if constexpr (kMask != 0u) {
    for (int i = 0; i < v.size(); ++i) {
      if ((kMask >> static_cast<unsigned>(i)) & 1u) v[i] = wrap_if_needed(v[i]);
    }
  } else {
    (void)v;
  }
}

/// Central-difference step for coordinate value `x`: cbrt(eps) balances truncation against
/// rounding error for a central difference.
template <typename Scalar>
inline Scalar difference_step(Scalar x) {
  return std::cbrt(std::numeric_limits<Scalar>::epsilon()) * std::max(Scalar(1), std::abs(x));
}

}  // namespace detail

/// Extended Kalman filter with a fixed state size (Model::kStateSize). No allocation, no virtual
/// call: every matrix is a fixed-size Eigen type on the stack.
template <typename Model>
class EKF {
 public:
  using Scalar = typename Model::Scalar;
  static constexpr int kStateSize = Model::kStateSize;
  static constexpr int kControlSize = Model::kControlSize;
  static_assert(std::is_floating_point_v<Scalar>, "Model::Scalar must be float or double");
  static_assert(kStateSize > 0 && kStateSize <= 32, "Model::kStateSize must be in [1, 32]");
  static_assert(kControlSize >= 0, "Model::kControlSize must be >= 0");
  /// Bit i set: state component i is an angle, kept in [-pi, pi).
  static constexpr std::uint32_t kStateAngleMask = detail::AngleMaskOf<Model>::value;

  using State = Eigen::Matrix<Scalar, kStateSize, 1>;
  using Control = Eigen::Matrix<Scalar, kControlSize, 1>;
  using Covariance = Eigen::Matrix<Scalar, kStateSize, kStateSize>;
  template <int M>
  using MeasurementVector = Eigen::Matrix<Scalar, M, 1>;
  template <int M>
  using MeasurementCovariance = Eigen::Matrix<Scalar, M, M>;

  explicit EKF(const Model& model = Model(), const EkfParams& params = EkfParams()) : model_(model), params_(params) {
    params_.validate();
    x_.setZero();
    P_.setIdentity();
  }

  /// Sets the estimate. Angle components are wrapped, P is symmetrised and its diagonal floored.
  void reset(const State& x, const Covariance& P) {
    OFFROAD_ASSERT(x.allFinite() && P.allFinite(), "EKF::reset needs a finite state and covariance");
    x_ = x;
    detail::wrap_components<kStateAngleMask>(x_);
    P_ = P;
    condition_covariance();
  }

  /// Propagates the estimate by dt seconds with control u. Returns false, and changes nothing,
  /// when dt <= 0 or is not finite (time never runs backwards through the model) or when f(x) or
  /// the propagated covariance is not finite.
  bool predict(Scalar dt, const Control& u) {
    if (!(dt > Scalar(0)) || !std::isfinite(dt)) {
      ++counters_.predictions_skipped;
      return false;
    }
    Covariance F;
    transition_jacobian(x_, u, dt, F);
    State x_next = model_.transition(x_, u, dt);
    Covariance Q;
    model_.process_noise(x_, u, dt, Q);
    if (!x_next.allFinite() || !F.allFinite() || !Q.allFinite()) {
      ++counters_.predictions_skipped;
      return false;
    }
    detail::wrap_components<kStateAngleMask>(x_next);
    Covariance FP;
    FP.noalias() = F * P_;
    Covariance P_next = Q;
    P_next.noalias() += FP * F.transpose();
    condition_covariance(P_next);
    // A finite F P Fᵀ can still overflow (a huge speed times a long dt): never commit an
    // infinite or NaN covariance.
    if (!P_next.allFinite()) {
      ++counters_.predictions_skipped;
      return false;
    }
    x_ = x_next;
    P_ = P_next;
    ++counters_.predictions;
    return true;
  }

  /// predict() for models without a control input.
  template <int C = kControlSize, std::enable_if_t<C == 0, int> = 0>
  bool predict(Scalar dt) {
    return predict(dt, Control());
  }

  /// Fuses measurement z with covariance R through `measurement`'s h(x). With `gate_chi2` finite,
  /// a measurement whose NIS = yᵀ S⁻¹ y exceeds it is rejected (an outlier), not fused.
  template <typename Measurement>
  UpdateResult update(const Measurement& measurement, const MeasurementVector<Measurement::kSize>& z,
                      const MeasurementCovariance<Measurement::kSize>& R,
                      Scalar gate_chi2 = std::numeric_limits<Scalar>::infinity()) {
    constexpr int M = Measurement::kSize;
    OFFROAD_ASSERT(gate_chi2 > Scalar(0), "gate_chi2 must be > 0 (infinity disables gating)");
    UpdateResult result;
    if (!z.allFinite() || !R.allFinite()) return count(result, MeasurementStatus::kRejectedNonFinite);

    Eigen::Matrix<Scalar, M, kStateSize> H;
    measure_jacobian(measurement, x_, H);
    MeasurementVector<M> y = residual(measurement, z);
    if (!y.allFinite() || !H.allFinite()) return count(result, MeasurementStatus::kRejectedNonFinite);

    // R must be a covariance: its symmetric part positive semi-definite. A negative variance can
    // still leave S positive definite, and the Joseph form would then make P indefinite.
    const MeasurementCovariance<M> R_sym = Scalar(0.5) * (R + R.transpose());
    if (!detail::positive_semi_definite_ldlt(R_sym)) {
      return count(result, MeasurementStatus::kRejectedNumerical);
    }

    Eigen::Matrix<Scalar, kStateSize, M> PHt;
    PHt.noalias() = P_ * H.transpose();
    MeasurementCovariance<M> S = R_sym;
    S.noalias() += H * PHt;
    MeasurementCovariance<M> L = S;  // its lower triangle becomes the Cholesky factor of S
    if (!detail::cholesky_in_place(L)) return count(result, MeasurementStatus::kRejectedNumerical);

    MeasurementVector<M> whitened = y;
    detail::solve_lower_in_place(L, whitened);
    const Scalar nis = whitened.squaredNorm();
    result.nis = static_cast<double>(nis);
    if (!std::isfinite(nis)) return count(result, MeasurementStatus::kRejectedNumerical);
    if (nis > gate_chi2) return count(result, MeasurementStatus::kRejectedGate);

    // K = P Hᵀ S⁻¹, solved as Kᵀ = S⁻¹ (H P) since S and P are symmetric.
    Eigen::Matrix<Scalar, M, kStateSize> Kt = PHt.transpose();
    detail::solve_cholesky_in_place(L, Kt);
    const Eigen::Matrix<Scalar, kStateSize, M> K = Kt.transpose();
    State x_next = x_;
    x_next.noalias() += K * y;
    detail::wrap_components<kStateAngleMask>(x_next);

    // Joseph form: P = (I - K H) P (I - K H)ᵀ + K R Kᵀ, a congruence of P plus a PSD term, so it
    // stays positive semi-definite for any K (unlike P - K H P). Both products are evaluated
    // through the rank-M structure of K H, O(N² M) instead of O(N³):
    // A = (I - K H) P = P - K (P Hᵀ)ᵀ, then A (I - K H)ᵀ = A - (A Hᵀ) Kᵀ.
    Covariance A = P_;
    A.noalias() -= K * PHt.transpose();
    Eigen::Matrix<Scalar, kStateSize, M> AHt;
    AHt.noalias() = A * H.transpose();
    const Eigen::Matrix<Scalar, kStateSize, M> KR = K * R_sym;
    Covariance P_next = A;
    P_next.noalias() -= AHt * K.transpose();
    P_next.noalias() += KR * K.transpose();
    condition_covariance(P_next);
    // Huge but finite inputs can overflow the gain products: such an update is not committed.
    if (!x_next.allFinite() || !P_next.allFinite()) return count(result, MeasurementStatus::kRejectedNumerical);
    // The Joseph form is PSD in exact arithmetic only. When S is nearly singular (R = 0 for a
    // state already known to the variance floor, e.g. a second GPS fix with R = 0; robustness.md)
    // the gain is huge and the rounding of its products can leave P indefinite far
    // beyond the rounding of P itself. Such an update is not committed either.
    if (!positive_semi_definite(P_next, P_.cwiseAbs().maxCoeff())) {
      return count(result, MeasurementStatus::kRejectedNumerical);
    }
    x_ = x_next;
    P_ = P_next;
    return count(result, MeasurementStatus::kAccepted);
  }

  /// z - h(x) with angle components wrapped: the innovation update() would use.
  template <typename Measurement>
  MeasurementVector<Measurement::kSize> residual(const Measurement& measurement,
                                                 const MeasurementVector<Measurement::kSize>& z) const {
    MeasurementVector<Measurement::kSize> y = z - measurement.measure(x_);
    detail::wrap_components<detail::AngleMaskOf<Measurement>::value>(y);
    return y;
  }

  /// F = ∂f/∂x at (x, u, dt): the model's analytic Jacobian when it has one, else central
  /// differences.
  void transition_jacobian(const State& x, const Control& u, Scalar dt, Covariance& F) const {
    if constexpr (detail::HasTransitionJacobian<Model, State, Control, Scalar, Covariance>::value) {
      model_.transition_jacobian(x, u, dt, F);
    } else {
      numerical_transition_jacobian(x, u, dt, F);
    }
  }

  /// Central-difference F (public so tests can check an analytic Jacobian against it).
  void numerical_transition_jacobian(const State& x, const Control& u, Scalar dt, Covariance& F) const {
    for (int j = 0; j < kStateSize; ++j) {
      const Scalar h = detail::difference_step(x[j]);
      State xp = x;
      State xm = x;
      xp[j] += h;
      xm[j] -= h;
      State d = model_.transition(xp, u, dt) - model_.transition(xm, u, dt);
      detail::wrap_components<kStateAngleMask>(d);
      F.col(j) = d / (Scalar(2) * h);
    }
  }

  /// H = ∂h/∂x at x: analytic when the measurement model has measure_jacobian, else central
  /// differences.
  template <typename Measurement>
  void measure_jacobian(const Measurement& measurement, const State& x,
                        Eigen::Matrix<Scalar, Measurement::kSize, kStateSize>& H) const {
    using HType = Eigen::Matrix<Scalar, Measurement::kSize, kStateSize>;
    if constexpr (detail::HasMeasureJacobian<Measurement, State, HType>::value) {
      measurement.measure_jacobian(x, H);
    } else {
      numerical_measure_jacobian(measurement, x, H);
    }
  }

  /// Central-difference H (public so tests can check an analytic Jacobian against it).
  template <typename Measurement>
  void numerical_measure_jacobian(const Measurement& measurement, const State& x,
                                  Eigen::Matrix<Scalar, Measurement::kSize, kStateSize>& H) const {
    for (int j = 0; j < kStateSize; ++j) {
      const Scalar h = detail::difference_step(x[j]);
      State xp = x;
      State xm = x;
      xp[j] += h;
      xm[j] -= h;
      MeasurementVector<Measurement::kSize> d = measurement.measure(xp) - measurement.measure(xm);
      detail::wrap_components<detail::AngleMaskOf<Measurement>::value>(d);
      H.col(j) = d / (Scalar(2) * h);
    }
  }

  const State& state() const { return x_; }
  const Covariance& covariance() const { return P_; }
  const Model& model() const { return model_; }
  /// Mutable access, e.g. to retune process noise online.
  Model& model() { return model_; }
  const EkfParams& params() const { return params_; }
  const EkfCounters& counters() const { return counters_; }
  void reset_counters() { counters_ = EkfCounters(); }

 private:
  UpdateResult& count(UpdateResult& result, MeasurementStatus status) {
    result.status = status;
    ++counters_.updates[static_cast<std::size_t>(status)];
    return result;
  }

  void condition_covariance() { condition_covariance(P_); }

  // True when symmetric P has no eigenvalue below -1e-9 max(|P|, prior_scale): P / |P| + tol I has
  // a Cholesky factor (scaled first, so that a huge finite P cannot overflow the factorisation).
  static bool positive_semi_definite(const Covariance& P, Scalar prior_scale) {
    const Scalar scale = P.cwiseAbs().maxCoeff();
    if (!(scale > Scalar(0))) return scale == Scalar(0);
    const Scalar tolerance = Scalar(1e-9) * std::max(Scalar(1), prior_scale / scale);
    // Eigen's LLT, not core/small_cholesky.hpp: at size 5 the two round differently, and this
    // decision must stay the one the fuzz oracle and earlier releases make at the margin.
    const Eigen::LLT<Covariance> llt(P / scale + tolerance * Covariance::Identity());
    return llt.info() == Eigen::Success;
  }

  void condition_covariance(Covariance& P) const {
    // Averaging with the transpose makes P exactly symmetric (0.5 (a + b) == 0.5 (b + a)).
    const Covariance symmetric = Scalar(0.5) * (P + P.transpose());
    P = symmetric;
    const Scalar floor = static_cast<Scalar>(params_.min_variance);
    for (int i = 0; i < kStateSize; ++i) P(i, i) = std::max(P(i, i), floor);
  }

  Model model_;
  EkfParams params_;
  State x_;
  Covariance P_;
  EkfCounters counters_;
};

}  // namespace offroad
