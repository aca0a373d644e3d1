// DiffDrive dynamics against closed-form arcs, its analytic Jacobians and the tracking cost's
// expansion against finite differences written here, and the control box.

#include <gtest/gtest.h>

#include <Eigen/Core>

#include <cmath>
#include <limits>
#include <random>
#include <string>

#include "offroad/control/diff_drive.hpp"
#include "offroad/control/diff_drive_cost.hpp"
#include "offroad/control/ilqr.hpp"
#include "offroad/core/math.hpp"
#include "offroad_test_data.hpp"

namespace {

template <typename T>
class DiffDriveTyped : public ::testing::Test {};
using Scalars = ::testing::Types<double, float>;
TYPED_TEST_SUITE(DiffDriveTyped, Scalars, );  // trailing comma: clang -Wgnu-zero-variadic-macro-arguments

// Closed-form pose after driving time t at constant (v, w) from (x0, y0, yaw0), in long double.
struct ArcPose {
  long double x, y, yaw;
};
ArcPose closed_form_arc(long double x0, long double y0, long double yaw0, long double v, long double w, long double t) {
  if (w == 0.0L) return {x0 + v * t * std::cos(yaw0), y0 + v * t * std::sin(yaw0), yaw0};
  // r (sin(a + wt) - sin a) written as a product, which stays accurate for tiny w (huge r).
  const long double r = v / w;
  const long double chord = 2.0L * r * std::sin(0.5L * w * t);
  return {x0 + chord * std::cos(yaw0 + 0.5L * w * t), y0 + chord * std::sin(yaw0 + 0.5L * w * t), yaw0 + w * t};
}

TYPED_TEST(DiffDriveTyped, StepsReproduceClosedFormArcs) {
  using S = TypeParam;
  using Model = offroad::DiffDrive<S>;
  const Model model;
  const double tolerance = std::is_same_v<S, double> ? 1e-10 : 2e-4;
  for (const double w : {0.0, 1e-9, 1e-4, 0.3, -0.8, 2.0}) {
    for (const double v : {0.0, 1.5, 4.5}) {
      typename Model::State x;
      x << S(1.0), S(-2.0), S(2.5), S(0), S(0);
      const typename Model::Control u(static_cast<S>(v), static_cast<S>(w));
      typename Model::State next;
      for (int k = 0; k < 40; ++k) {
        model.step(x, u, next);
        x = next;
      }
      const ArcPose ref = closed_form_arc(1.0L, -2.0L, 2.5L, v, w, 40 * 0.05L);
      EXPECT_NEAR(static_cast<double>(x(Model::kX)), static_cast<double>(ref.x), tolerance) << v << " " << w;
      EXPECT_NEAR(static_cast<double>(x(Model::kY)), static_cast<double>(ref.y), tolerance) << v << " " << w;
      EXPECT_NEAR(static_cast<double>(x(Model::kYaw)), static_cast<double>(ref.yaw), tolerance);
      EXPECT_EQ(x(Model::kLastSpeed), u(0));
      EXPECT_EQ(x(Model::kLastYawRate), u(1));
    }
  }
}

TYPED_TEST(DiffDriveTyped, AnalyticJacobiansMatchFiniteDifferences) {
  using S = TypeParam;
  using Model = offroad::DiffDrive<S>;
  const Model model;
  const std::uint32_t seed = 85;
  OFFROAD_PRINT_SEED(seed);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> pos(-50.0, 50.0), yaw(-4.0, 4.0), v(-1.0, 4.5), w(-2.0, 2.0);
  // Central differences written here in long double (an independent reference, not ILQR's).
  const auto reference = [&](const typename Model::State& x, const typename Model::Control& u, int column,
                             bool control) {
    Eigen::Matrix<long double, 5, 1> plus, minus;
    const long double h = 1e-6L;
    for (int sign : {1, -1}) {
      Eigen::Matrix<long double, 5, 1> xs = x.template cast<long double>();
      Eigen::Matrix<long double, 2, 1> us = u.template cast<long double>();
      if (control) {
        us(column) += sign * h;
      } else {
        xs(column) += sign * h;
      }
      const long double half = 0.5L * us(1) * 0.05L;
      const long double sinc = std::abs(half) < 1e-9L ? 1.0L : std::sin(half) / half;
      Eigen::Matrix<long double, 5, 1> n;
      n << xs(0) + us(0) * 0.05L * sinc * std::cos(xs(2) + half), xs(1) + us(0) * 0.05L * sinc * std::sin(xs(2) + half),
          xs(2) + us(1) * 0.05L, us(0), us(1);
      (sign > 0 ? plus : minus) = n;
    }
    return Eigen::Matrix<long double, 5, 1>((plus - minus) / (2.0L * h));
  };
  const double tolerance = std::is_same_v<S, double> ? 1e-8 : 1e-5;
  for (int trial = 0; trial < 300; ++trial) {
    typename Model::State x;
    x << static_cast<S>(pos(rng)), static_cast<S>(pos(rng)), static_cast<S>(yaw(rng)), static_cast<S>(v(rng)),
        static_cast<S>(w(rng));
    typename Model::Control u(static_cast<S>(v(rng)), static_cast<S>(w(rng)));
    if (trial % 10 == 0) u(1) = S(0);  // straight motion: the series branch
    if (trial % 10 == 1) u(1) = S(1e-7);
    typename Model::StateMatrix A;
    typename Model::InputMatrix B;
    model.jacobians(x, u, A, B);
    for (int c = 0; c < 5; ++c) {
      const auto ref = reference(x, u, c, false);
      for (int r = 0; r < 5; ++r) EXPECT_NEAR(static_cast<double>(A(r, c)), static_cast<double>(ref(r)), tolerance);
    }
    for (int c = 0; c < 2; ++c) {
      const auto ref = reference(x, u, c, true);
      for (int r = 0; r < 5; ++r) EXPECT_NEAR(static_cast<double>(B(r, c)), static_cast<double>(ref(r)), tolerance);
    }
    // And the library's own check agrees (its step is cbrt(eps); float is coarse).
    const double check_tolerance = std::is_same_v<S, double> ? 1e-7 : 2e-2;
    EXPECT_LT(static_cast<double>(offroad::jacobian_error(model, x, u)), check_tolerance);
  }
}

TEST(DiffDrive, SincSeriesIsContinuousAtItsSwitch) {
  using Model = offroad::DiffDrive<double>;
  for (const double a : {0.0999999, 0.1, 0.1000001, -0.1}) {
    EXPECT_NEAR(Model::sinc(a), std::sin(a) / a, 1e-13);
    EXPECT_NEAR(Model::sinc_derivative(a), (a * std::cos(a) - std::sin(a)) / (a * a), 1e-11);
  }
  EXPECT_EQ(Model::sinc(0.0), 1.0);
  EXPECT_EQ(Model::sinc_derivative(0.0), 0.0);
}

TEST(DiffDrive, ControlBoxCombinesAbsoluteAndRateLimits) {
  offroad::DiffDriveParams p;
  p.max_speed_mps = 4.5;
  p.min_speed_mps = -1.0;
  p.max_yaw_rate_radps = 2.0;
  p.max_accel_mps2 = 2.0;        // 0.1 m/s per 0.05 s step
  p.max_yaw_accel_radps2 = 4.0;  // 0.2 rad/s per step
  const offroad::DiffDrive<double> model(p);
  Eigen::Matrix<double, 5, 1> x;
  Eigen::Vector2d lo, hi;
  x << 0, 0, 0, 1.0, 0.5;
  model.control_bounds(x, lo, hi);
  EXPECT_NEAR(lo(0), 0.9, 1e-12);
  EXPECT_NEAR(hi(0), 1.1, 1e-12);
  EXPECT_NEAR(lo(1), 0.3, 1e-12);
  EXPECT_NEAR(hi(1), 0.7, 1e-12);
  x << 0, 0, 0, 4.45, -1.9;
  model.control_bounds(x, lo, hi);
  EXPECT_NEAR(hi(0), 4.5, 1e-12);
  EXPECT_NEAR(lo(1), -2.0, 1e-12);
  // A previous command outside the absolute box: the box collapses onto the nearest limit.
  x << 0, 0, 0, 7.0, -5.0;
  model.control_bounds(x, lo, hi);
  EXPECT_EQ(lo(0), 4.5);
  EXPECT_EQ(hi(0), 4.5);
  EXPECT_EQ(lo(1), -2.0);
  EXPECT_EQ(hi(1), -2.0);
}

TEST(DiffDrive, ValidateNamesTheField) {
  offroad::DiffDriveParams p;
  p.min_speed_mps = 0.5;
  try {
    offroad::DiffDrive<double> model(p);
    FAIL() << "expected InvalidParameter";
  } catch (const offroad::InvalidParameter& e) {
    EXPECT_EQ(e.parameter(), "min_speed_mps");
  }
  p = offroad::DiffDriveParams{};
  p.dt_s = 0.0;
  EXPECT_THROW(offroad::DiffDrive<double>{p}, offroad::InvalidParameter);
  offroad::DiffDriveCostParams c;
  c.heading_weight = -1;
  EXPECT_THROW((offroad::DiffDriveTrackingCost<double, 10>(c)), offroad::InvalidParameter);
}

TYPED_TEST(DiffDriveTyped, CostExpansionMatchesFiniteDifferences) {
  using S = TypeParam;
  constexpr int kN = 8;
  using Cost = offroad::DiffDriveTrackingCost<S, kN>;
  using State = typename Cost::State;
  using Control = typename Cost::Control;
  Cost cost(offroad::DiffDriveCostParams{}, 0.05);
  const std::uint32_t seed = 86;
  OFFROAD_PRINT_SEED(seed);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(-3.0, 3.0);
  for (int k = 0; k <= kN; ++k) {
    cost.set_reference_pose(k, {static_cast<S>(uni(rng)), static_cast<S>(uni(rng)), static_cast<S>(uni(rng))});
    if (k < kN) cost.set_nominal_control(k, Control(static_cast<S>(uni(rng)), static_cast<S>(uni(rng))));
  }
  // Reference derivatives in double by central differences of the cost value.
  const auto value = [&](int k, const Eigen::Matrix<double, 5, 1>& x, const Eigen::Vector2d& u, bool terminal) {
    const State xs = x.cast<S>();
    const Control us = u.cast<S>();
    return static_cast<double>(terminal ? cost.terminal_cost(k, xs) : cost.stage_cost(k, xs, us));
  };
  // The cost is piecewise quadratic, so large steps cost no truncation error and keep rounding low.
  const double h = std::is_same_v<S, double> ? 1e-3 : 3e-2;
  const double tol = std::is_same_v<S, double> ? 1e-5 : 5e-2;
  for (int trial = 0; trial < 50; ++trial) {
    const int k = trial % kN;
    const bool terminal = trial % 5 == 0;
    Eigen::Matrix<double, 7, 1> z;
    for (int i = 0; i < 7; ++i) z(i) = uni(rng);
    // Keep the heading error away from the wrap seam, where the cost is not differentiable.
    const double ref_yaw = static_cast<double>(cost.reference_pose(terminal ? kN : k).yaw);
    z(2) = ref_yaw + 0.8 * std::sin(z(2));
    const auto f = [&](const Eigen::Matrix<double, 7, 1>& zz) {
      return value(terminal ? kN : k, zz.head<5>(), zz.tail<2>(), terminal);
    };
    Eigen::Matrix<double, 7, 1> grad;
    Eigen::Matrix<double, 7, 7> hess;
    for (int i = 0; i < 7; ++i) {
      Eigen::Matrix<double, 7, 1> zp = z, zm = z;
      zp(i) += h;
      zm(i) -= h;
      grad(i) = (f(zp) - f(zm)) / (2 * h);
      for (int j = 0; j < 7; ++j) {
        Eigen::Matrix<double, 7, 1> a = z, b = z, c = z, d = z;
        a(i) += h, a(j) += h;
        b(i) += h, b(j) -= h;
        c(i) -= h, c(j) += h;
        d(i) -= h, d(j) -= h;
        hess(i, j) = (f(a) - f(b) - f(c) + f(d)) / (4 * h * h);
      }
    }
    typename Cost::Expansion e;
    const State xs = z.head<5>().cast<S>();
    const Control us = z.tail<2>().cast<S>();
    if (terminal) {
      cost.terminal_expansion(kN, xs, e);
      for (int i = 0; i < 5; ++i) {
        EXPECT_NEAR(static_cast<double>(e.lx(i)), grad(i), tol * (1 + std::abs(grad(i))));
        for (int j = 0; j < 5; ++j) EXPECT_NEAR(static_cast<double>(e.lxx(i, j)), hess(i, j), tol * 10);
      }
    } else {
      cost.stage_expansion(k, xs, us, e);
      for (int i = 0; i < 5; ++i) {
        EXPECT_NEAR(static_cast<double>(e.lx(i)), grad(i), tol * (1 + std::abs(grad(i))));
        for (int j = 0; j < 5; ++j) EXPECT_NEAR(static_cast<double>(e.lxx(i, j)), hess(i, j), tol * 10);
        for (int j = 0; j < 2; ++j) EXPECT_NEAR(static_cast<double>(e.lux(j, i)), hess(5 + j, i), tol * 10);
      }
      for (int i = 0; i < 2; ++i) {
        EXPECT_NEAR(static_cast<double>(e.lu(i)), grad(5 + i), tol * (1 + std::abs(grad(5 + i))));
        for (int j = 0; j < 2; ++j) EXPECT_NEAR(static_cast<double>(e.luu(i, j)), hess(5 + i, 5 + j), tol * 10);
      }
    }
  }
}

TEST(DiffDriveTrackingCost, HeadingErrorIsWrapped) {
  offroad::DiffDriveTrackingCost<double, 4> cost;
  const double pi = offroad::kPi<double>;
  cost.set_reference_pose(0, {0.0, 0.0, pi - 0.05});
  Eigen::Matrix<double, 5, 1> x;
  x << 0, 0, -pi + 0.05, 0, 0;  // 0.1 rad away across the seam, not 2 pi - 0.1
  const Eigen::Vector2d u = Eigen::Vector2d::Zero();
  const double w = 0.05 * offroad::DiffDriveCostParams{}.heading_weight;
  EXPECT_NEAR(cost.stage_cost(0, x, u), w * 0.01, 1e-12);
  offroad::DiffDriveTrackingCost<double, 4>::Expansion e;
  cost.stage_expansion(0, x, u, e);
  // Descent lowers the yaw towards -pi: the short way across the seam to pi - 0.05.
  EXPECT_NEAR(e.lx(2), 2 * w * 0.1, 1e-9);
  // The same error expressed with yaw + 4 pi.
  x(2) += 4 * pi;
  EXPECT_NEAR(cost.stage_cost(0, x, u), w * 0.01, 1e-9);
}

}  // namespace
