// EKF<Model> against a textbook linear Kalman filter written here, plus gating, angle wrapping,
// time and bad-data handling.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <type_traits>

#include "offroad/estimation/ekf.hpp"
#include "offroad_test_data.hpp"

namespace {

using offroad::EKF;
using offroad::MeasurementStatus;

// A linear constant-velocity system in 2D with an acceleration control input:
// x = (px, py, vx, vy), x' = A x + B u.
template <typename S>
struct LinearCvModel {
  using Scalar = S;
  static constexpr int kStateSize = 4;
  static constexpr int kControlSize = 2;
  using State = Eigen::Matrix<S, 4, 1>;
  using Control = Eigen::Matrix<S, 2, 1>;
  using Covariance = Eigen::Matrix<S, 4, 4>;

  static Covariance A(S dt) {
    Covariance a = Covariance::Identity();
    a(0, 2) = dt;
    a(1, 3) = dt;
    return a;
  }
  static Eigen::Matrix<S, 4, 2> B(S dt) {
    Eigen::Matrix<S, 4, 2> b = Eigen::Matrix<S, 4, 2>::Zero();
    b(0, 0) = S(0.5) * dt * dt;
    b(1, 1) = S(0.5) * dt * dt;
    b(2, 0) = dt;
    b(3, 1) = dt;
    return b;
  }
  static Covariance Q(S dt) {
    const Eigen::Matrix<S, 4, 2> b = B(dt);
    return S(0.2) * b * b.transpose() + S(1e-4) * dt * Covariance::Identity();
  }
  State transition(const State& x, const Control& u, S dt) const { return A(dt) * x + B(dt) * u; }
  void transition_jacobian(const State&, const Control&, S dt, Covariance& F) const { F = A(dt); }
  void process_noise(const State&, const Control&, S dt, Covariance& Qout) const { Qout = Q(dt); }
};

// The same system without an analytic Jacobian: the EKF must fall back to central differences.
template <typename S>
struct LinearCvModelNumerical {
  using Scalar = S;
  static constexpr int kStateSize = 4;
  static constexpr int kControlSize = 2;
  using Base = LinearCvModel<S>;
  typename Base::State transition(const typename Base::State& x, const typename Base::Control& u, S dt) const {
    return Base().transition(x, u, dt);
  }
  void process_noise(const typename Base::State&, const typename Base::Control&, S dt,
                     typename Base::Covariance& Q) const {
    Q = Base::Q(dt);
  }
};

template <typename S>
struct PositionMeasurement {  // z = (px, py)
  static constexpr int kSize = 2;
  static Eigen::Matrix<S, 2, 4> H() {
    Eigen::Matrix<S, 2, 4> h = Eigen::Matrix<S, 2, 4>::Zero();
    h(0, 0) = 1;
    h(1, 1) = 1;
    return h;
  }
  Eigen::Matrix<S, 2, 1> measure(const Eigen::Matrix<S, 4, 1>& x) const { return H() * x; }
  void measure_jacobian(const Eigen::Matrix<S, 4, 1>&, Eigen::Matrix<S, 2, 4>& h) const { h = H(); }
};

template <typename S>
struct SpeedSumMeasurement {  // z = vx + 2 vy, linear, no analytic Jacobian
  static constexpr int kSize = 1;
  static Eigen::Matrix<S, 1, 4> H() { return Eigen::Matrix<S, 1, 4>(0, 0, 1, 2); }
  Eigen::Matrix<S, 1, 1> measure(const Eigen::Matrix<S, 4, 1>& x) const { return H() * x; }
};

// Textbook linear KF: explicit inverse of S and the short-form covariance update.
template <typename S>
struct ReferenceKf {
  using V = Eigen::Matrix<S, 4, 1>;
  using M = Eigen::Matrix<S, 4, 4>;
  V x;
  M P;
  void predict(const M& A, const Eigen::Matrix<S, 4, 2>& B, const M& Q, const Eigen::Matrix<S, 2, 1>& u) {
    x = A * x + B * u;
    P = A * P * A.transpose() + Q;
  }
  template <int K>
  S update(const Eigen::Matrix<S, K, 4>& H, const Eigen::Matrix<S, K, 1>& z, const Eigen::Matrix<S, K, K>& R) {
    const Eigen::Matrix<S, K, 1> y = z - H * x;
    const Eigen::Matrix<S, K, K> Sm = H * P * H.transpose() + R;
    const Eigen::Matrix<S, K, K> Si = Sm.inverse();
    const Eigen::Matrix<S, 4, K> Kg = P * H.transpose() * Si;
    x = x + Kg * y;
    P = (M::Identity() - Kg * H) * P;
    return (y.transpose() * Si * y)(0, 0);
  }
};

template <typename S>
struct Tolerance;
template <>
struct Tolerance<double> {
  static constexpr double kState = 1e-9;
  static constexpr double kCov = 1e-9;
};
template <>
struct Tolerance<float> {
  static constexpr float kState = 2e-3f;
  static constexpr float kCov = 2e-3f;
};

template <typename Model>
void compare_with_linear_kf(std::uint64_t seed, typename Model::Scalar state_tol, typename Model::Scalar cov_tol) {
  using S = typename Model::Scalar;
  using Ref = ReferenceKf<S>;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  auto n = [&] { return static_cast<S>(normal(rng)); };

  typename Ref::V x0(S(1), S(-2), S(0.5), S(0.25));
  typename Ref::M P0 = Ref::M::Identity();
  P0(0, 2) = P0(2, 0) = S(0.3);
  EKF<Model> ekf;
  ekf.reset(x0, P0);
  Ref ref{x0, P0};

  Eigen::Matrix<S, 2, 2> Rpos;
  Rpos << S(0.09), S(0.02), S(0.02), S(0.16);
  Eigen::Matrix<S, 1, 1> Rspeed(S(0.01));
  S max_state_err = 0, max_cov_err = 0;
  for (int k = 0; k < 300; ++k) {
    const S dt = S(0.05) + S(0.01) * static_cast<S>(k % 3);
    const Eigen::Matrix<S, 2, 1> u(n(), n());
    ASSERT_TRUE(ekf.predict(dt, u));
    ref.predict(LinearCvModel<S>::A(dt), LinearCvModel<S>::B(dt), LinearCvModel<S>::Q(dt), u);
    if (k % 2 == 0) {
      const Eigen::Matrix<S, 2, 1> z(S(0.1) * static_cast<S>(k) + n(), S(-2) + n());
      const auto r = ekf.update(PositionMeasurement<S>(), z, Rpos);
      const S ref_nis = ref.template update<2>(PositionMeasurement<S>::H(), z, Rpos);
      ASSERT_TRUE(r.accepted());
      EXPECT_NEAR(r.nis, static_cast<double>(ref_nis), 1e3 * static_cast<double>(state_tol) * (1 + ref_nis));
    }
    if (k % 3 == 0) {
      const Eigen::Matrix<S, 1, 1> z(S(0.2) * n());
      ASSERT_TRUE(ekf.update(SpeedSumMeasurement<S>(), z, Rspeed).accepted());
      ref.template update<1>(SpeedSumMeasurement<S>::H(), z, Rspeed);
    }
    const S scale = std::max(S(1), ref.x.cwiseAbs().maxCoeff());
    max_state_err = std::max(max_state_err, (ekf.state() - ref.x).cwiseAbs().maxCoeff() / scale);
    max_cov_err = std::max(max_cov_err, (ekf.covariance() - ref.P).cwiseAbs().maxCoeff());
    // Exactly symmetric and positive definite throughout.
    ASSERT_TRUE(ekf.covariance() == ekf.covariance().transpose());
    ASSERT_EQ(Eigen::LLT<typename Ref::M>(ekf.covariance()).info(), Eigen::Success);
  }
  EXPECT_LE(max_state_err, state_tol);
  EXPECT_LE(max_cov_err, cov_tol);
  EXPECT_EQ(ekf.counters().predictions, 300u);
  EXPECT_EQ(ekf.counters().count(MeasurementStatus::kAccepted), 150u + 100u);
}

template <typename S>
class EkfLinear : public ::testing::Test {};
using Scalars = ::testing::Types<float, double>;
struct ScalarName {
  template <typename T>
  static std::string GetName(int) {
    return std::is_same_v<T, float> ? "float" : "double";
  }
};
TYPED_TEST_SUITE(EkfLinear, Scalars, ScalarName);

TYPED_TEST(EkfLinear, MatchesLinearKalmanFilterWithAnalyticJacobians) {
  constexpr std::uint64_t seed = 20261213;
  // OFFROAD_PRINT_SEED spelled out: a typed test's body cannot name RecordProperty unqualified.
  ::testing::Test::RecordProperty("seed", std::to_string(seed));
  std::printf("[ seed     ] %llu\n", static_cast<unsigned long long>(seed));
  compare_with_linear_kf<LinearCvModel<TypeParam>>(seed, Tolerance<TypeParam>::kState, Tolerance<TypeParam>::kCov);
}

TEST(EkfLinearNumerical, MatchesLinearKalmanFilterWithNumericalJacobians) {
  constexpr std::uint64_t seed = 77;
  OFFROAD_PRINT_SEED(seed);
  compare_with_linear_kf<LinearCvModelNumerical<double>>(seed, 1e-7, 1e-7);
}

TEST(EkfLinearNumerical, NumericalJacobianOfALinearModelIsItsMatrix) {
  EKF<LinearCvModelNumerical<double>> ekf;
  Eigen::Matrix4d F;
  ekf.transition_jacobian(Eigen::Vector4d(3, -4, 1, 2), Eigen::Vector2d(0.5, -1), 0.1, F);
  EXPECT_LE((F - LinearCvModel<double>::A(0.1)).cwiseAbs().maxCoeff(), 1e-9);
  Eigen::Matrix<double, 1, 4> H;
  ekf.measure_jacobian(SpeedSumMeasurement<double>(), Eigen::Vector4d(3, -4, 1, 2), H);
  EXPECT_LE((H - SpeedSumMeasurement<double>::H()).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(EkfGate, RejectsAnOutlierCountsItAndKeepsTheEstimate) {
  EKF<LinearCvModel<double>> ekf;
  ekf.reset(Eigen::Vector4d(0, 0, 1, 0), Eigen::Matrix4d::Identity());
  const Eigen::Vector4d x_before = ekf.state();
  const Eigen::Matrix4d P_before = ekf.covariance();
  const Eigen::Matrix2d R = 0.25 * Eigen::Matrix2d::Identity();
  const double gate = 13.82;
  // S = P_pos + R = 1.25 I, so z = (5, 0) has NIS 25 / 1.25 = 20 > 13.82.
  const auto rejected = ekf.update(PositionMeasurement<double>(), Eigen::Vector2d(5, 0), R, gate);
  EXPECT_EQ(rejected.status, MeasurementStatus::kRejectedGate);
  EXPECT_NEAR(rejected.nis, 20.0, 1e-12);
  EXPECT_TRUE(ekf.state() == x_before);
  EXPECT_TRUE(ekf.covariance() == P_before);
  EXPECT_EQ(ekf.counters().count(MeasurementStatus::kRejectedGate), 1u);
  // z = (4, 0): NIS 12.8 < 13.82, fused.
  const auto accepted = ekf.update(PositionMeasurement<double>(), Eigen::Vector2d(4, 0), R, gate);
  EXPECT_TRUE(accepted.accepted());
  EXPECT_NEAR(accepted.nis, 12.8, 1e-12);
  EXPECT_NEAR(ekf.state()[0], 4.0 * 1.0 / 1.25, 1e-12);  // K = P / S = 0.8
  EXPECT_EQ(ekf.counters().rejected(), 1u);
}

TEST(EkfTime, NonPositiveOrNonFiniteDtIsNeverIntegrated) {
  EKF<LinearCvModel<double>> ekf;
  ekf.reset(Eigen::Vector4d(1, 2, 3, 4), Eigen::Matrix4d::Identity());
  const Eigen::Vector4d x = ekf.state();
  const Eigen::Matrix4d P = ekf.covariance();
  const Eigen::Vector2d u(1, 1);
  EXPECT_FALSE(ekf.predict(0.0, u));
  EXPECT_FALSE(ekf.predict(-0.1, u));
  EXPECT_FALSE(ekf.predict(std::nan(""), u));
  EXPECT_FALSE(ekf.predict(std::numeric_limits<double>::infinity(), u));
  EXPECT_TRUE(ekf.state() == x);
  EXPECT_TRUE(ekf.covariance() == P);
  EXPECT_EQ(ekf.counters().predictions_skipped, 4u);
  EXPECT_EQ(ekf.counters().predictions, 0u);
  EXPECT_TRUE(ekf.predict(0.1, u));
  EXPECT_NEAR(ekf.state()[0], 1 + 3 * 0.1 + 0.5 * 0.01, 1e-12);
}

TEST(EkfBadData, NonFiniteAndNonPositiveDefiniteMeasurementsAreRejected) {
  EKF<LinearCvModel<double>> ekf;
  ekf.reset(Eigen::Vector4d::Zero(), 1e-6 * Eigen::Matrix4d::Identity());
  const Eigen::Vector4d x = ekf.state();
  const Eigen::Matrix2d R = Eigen::Matrix2d::Identity();
  EXPECT_EQ(ekf.update(PositionMeasurement<double>(), Eigen::Vector2d(std::nan(""), 0), R).status,
            MeasurementStatus::kRejectedNonFinite);
  Eigen::Matrix2d R_inf = R;
  R_inf(1, 1) = std::numeric_limits<double>::infinity();
  EXPECT_EQ(ekf.update(PositionMeasurement<double>(), Eigen::Vector2d(0, 0), R_inf).status,
            MeasurementStatus::kRejectedNonFinite);
  EXPECT_EQ(ekf.update(PositionMeasurement<double>(), Eigen::Vector2d(0, 0), -R).status,
            MeasurementStatus::kRejectedNumerical);
  EXPECT_TRUE(ekf.state() == x);
  EXPECT_EQ(ekf.counters().rejected(), 3u);
}

// Found by fuzz_planar_fusion: a negative variance with a large prior still gives a positive
// definite S, and the Joseph form then made P indefinite.
TEST(EkfBadData, MeasurementCovarianceThatIsNotPsdIsRejectedEvenWhenSIsPositive) {
  EKF<LinearCvModel<double>> ekf;
  ekf.reset(Eigen::Vector4d::Zero(), Eigen::Matrix4d::Identity());
  const Eigen::Vector4d x = ekf.state();
  const Eigen::Matrix4d P = ekf.covariance();
  Eigen::Matrix2d R = Eigen::Matrix2d::Identity();
  R(0, 0) = -0.5;  // S = 1 - 0.5 > 0
  EXPECT_EQ(ekf.update(PositionMeasurement<double>(), Eigen::Vector2d(1, 1), R).status,
            MeasurementStatus::kRejectedNumerical);
  R << 1.0, 2.0, 2.0, 1.0;  // both variances positive, correlation 2: not a covariance
  EXPECT_EQ(ekf.update(PositionMeasurement<double>(), Eigen::Vector2d(1, 1), R).status,
            MeasurementStatus::kRejectedNumerical);
  EXPECT_TRUE(ekf.state() == x);
  EXPECT_TRUE(ekf.covariance() == P);
  // A singular but PSD R (an exact measurement of px - py direction) is still fused.
  R << 1.0, 1.0, 1.0, 1.0;
  EXPECT_EQ(ekf.update(PositionMeasurement<double>(), Eigen::Vector2d(1, 1), R).status, MeasurementStatus::kAccepted);
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eig(ekf.covariance());
  EXPECT_GE(eig.eigenvalues().minCoeff(), -1e-12);  // PSD up to rounding
}

// Found by fuzz_planar_fusion: a huge speed times a long dt overflowed F P Fᵀ to inf while x and F
// stayed finite; the prediction is now skipped and counted.
TEST(EkfTime, PredictionWhoseCovarianceOverflowsIsSkipped) {
  EKF<LinearCvModel<double>> ekf;
  ekf.reset(Eigen::Vector4d(0, 0, 1.0, 0), 1e300 * Eigen::Matrix4d::Identity());
  const Eigen::Vector4d x = ekf.state();
  const Eigen::Matrix4d P = ekf.covariance();
  EXPECT_FALSE(ekf.predict(1e10, Eigen::Vector2d::Zero()));
  EXPECT_EQ(ekf.counters().predictions_skipped, 1u);
  EXPECT_TRUE(ekf.state() == x);
  EXPECT_TRUE(ekf.covariance() == P);
  EXPECT_TRUE(ekf.predict(0.1, Eigen::Vector2d::Zero()));
  EXPECT_TRUE(ekf.covariance().allFinite());
}

// One angle state θ with a constant rate: x = (θ, θ̇).
struct AngleModel {
  using Scalar = double;
  static constexpr int kStateSize = 2;
  static constexpr int kControlSize = 0;
  static constexpr std::uint32_t kAngleMask = 1u;
  Eigen::Vector2d transition(const Eigen::Vector2d& x, const Eigen::Matrix<double, 0, 1>&, double dt) const {
    return {x[0] + x[1] * dt, x[1]};
  }
  void process_noise(const Eigen::Vector2d&, const Eigen::Matrix<double, 0, 1>&, double dt, Eigen::Matrix2d& Q) const {
    Q = Eigen::Vector2d(0.0, 1e-4).asDiagonal();  // no process noise on the angle itself
    Q *= dt;
  }
};
struct AngleMeasurement {
  static constexpr int kSize = 1;
  static constexpr std::uint32_t kAngleMask = 1u;
  Eigen::Matrix<double, 1, 1> measure(const Eigen::Vector2d& x) const { return Eigen::Matrix<double, 1, 1>(x[0]); }
};

TEST(EkfAngles, InnovationStateAndJacobiansAreWrapped) {
  const double pi = offroad::kPi<double>;
  EKF<AngleModel> ekf;
  Eigen::Matrix2d P = Eigen::Matrix2d::Identity() * 0.01;
  ekf.reset(Eigen::Vector2d(pi - 0.02, 0.0), P);
  // Measured -pi + 0.02 is 0.04 rad ahead, not 2 pi - 0.04 behind.
  const Eigen::Matrix<double, 1, 1> z(-pi + 0.02);
  EXPECT_NEAR(ekf.residual(AngleMeasurement(), z)[0], 0.04, 1e-12);
  const auto r = ekf.update(AngleMeasurement(), z, Eigen::Matrix<double, 1, 1>(0.01));
  ASSERT_TRUE(r.accepted());
  EXPECT_NEAR(r.nis, 0.04 * 0.04 / 0.02, 1e-9);
  // K = 0.5: the estimate moves 0.02 forward, onto +pi, which wraps to -pi.
  EXPECT_NEAR(offroad::wrap_angle(ekf.state()[0] - pi), 0.0, 1e-9);
  EXPECT_GE(ekf.state()[0], -pi);
  EXPECT_LT(ekf.state()[0], pi);
  // The numerical Jacobian across the seam is 1, not ~1/h.
  ekf.reset(Eigen::Vector2d(pi - 1e-9, 1.0), P);
  Eigen::Matrix<double, 1, 2> H;
  ekf.measure_jacobian(AngleMeasurement(), ekf.state(), H);
  EXPECT_NEAR(H(0, 0), 1.0, 1e-6);
  Eigen::Matrix2d F;
  ekf.transition_jacobian(ekf.state(), Eigen::Matrix<double, 0, 1>(), 0.1, F);
  EXPECT_NEAR(F(0, 0), 1.0, 1e-6);
  EXPECT_NEAR(F(0, 1), 0.1, 1e-6);
  // Predicting across the seam keeps the angle in range.
  ASSERT_TRUE(ekf.predict(0.1));
  EXPECT_NEAR(ekf.state()[0], -pi + 0.1, 1e-6);
}

TEST(EkfCovariance, StaysSymmetricAndPositiveDefiniteWithoutProcessNoiseOnSomeStates) {
  // Near-perfect measurements on a state without process noise squeeze P toward singular;
  // Joseph form and the variance floor keep it positive definite.
  EKF<AngleModel> ekf;
  ekf.reset(Eigen::Vector2d(0.3, 0.1), Eigen::Matrix2d::Identity());
  for (int k = 0; k < 2000; ++k) {
    ekf.predict(0.01);
    ASSERT_TRUE(ekf.update(AngleMeasurement(), Eigen::Matrix<double, 1, 1>(0.3 + 0.1 * 0.01 * (k + 1)),
                           Eigen::Matrix<double, 1, 1>(1e-14))
                    .accepted());
    ASSERT_TRUE(ekf.covariance() == ekf.covariance().transpose());
    ASSERT_EQ(Eigen::LLT<Eigen::Matrix2d>(ekf.covariance()).info(), Eigen::Success) << "step " << k;
  }
  EXPECT_NEAR(ekf.state()[1], 0.1, 1e-6);
}

TEST(EkfParams, ValidateNamesTheField) {
  offroad::EkfParams params;
  params.min_variance = -1;
  try {
    EKF<AngleModel> ekf(AngleModel(), params);
    FAIL() << "expected InvalidParameter";
  } catch (const offroad::InvalidParameter& e) {
    EXPECT_EQ(e.parameter(), "min_variance");
  }
}

}  // namespace
