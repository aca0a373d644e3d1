// DiffDriveTracker in closed loop: the plant is the closed-form unicycle (long double), the
// references are closed-form lines, circles and the sampler's three-segment arcs generated here.

#include <gtest/gtest.h>

#include <Eigen/Core>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <memory>
#include <new>
#include <string>
#include <vector>

#include "offroad/control/diff_drive_tracker.hpp"
#include "offroad/core/math.hpp"
#include "offroad/core/pose2.hpp"
#include "offroad_test_data.hpp"

#include "offroad_alloc_counter.hpp"

namespace {

using offroad::TrackerStatus;
constexpr double kDt = 0.05;
constexpr double kPi = offroad::kPi<double>;

struct Segment {
  double v, w, duration_s;
};

template <typename S>
struct Reference {
  std::vector<offroad::Pose2<S>> poses;
  std::vector<Eigen::Matrix<S, 2, 1>> controls;
};

struct PlantPose {
  long double x, y, yaw;
};

// Exact pose after time t at constant (v, w).
PlantPose drive(const PlantPose& p, long double v, long double w, long double t) {
  if (std::abs(w) < 1e-15L) return {p.x + v * t * std::cos(p.yaw), p.y + v * t * std::sin(p.yaw), p.yaw};
  const long double chord = 2.0L * (v / w) * std::sin(0.5L * w * t);
  return {p.x + chord * std::cos(p.yaw + 0.5L * w * t), p.y + chord * std::sin(p.yaw + 0.5L * w * t), p.yaw + w * t};
}

// Poses every kDt along piecewise-constant (v, w) segments (closed form), yaw wrapped to [-pi, pi)
// as a sampler would publish it, and the control in force over each step.
template <typename S>
Reference<S> make_reference(const PlantPose& start, const std::vector<Segment>& segments) {
  Reference<S> ref;
  double total = 0;
  for (const auto& s : segments) total += s.duration_s;
  const int steps = static_cast<int>(std::lround(total / kDt));
  for (int k = 0; k <= steps; ++k) {
    const double t = k * kDt;
    PlantPose p = start;
    double t0 = 0;
    Segment active = segments.back();
    for (const auto& s : segments) {
      const double dt = std::min(s.duration_s, std::max(0.0, t - t0));
      p = drive(p, s.v, s.w, dt);
      if (t + 1e-9 >= t0 && t + 1e-9 < t0 + s.duration_s) active = s;
      t0 += s.duration_s;
    }
    ref.poses.push_back({static_cast<S>(p.x), static_cast<S>(p.y), static_cast<S>(offroad::wrap_angle(double(p.yaw)))});
    if (k < steps) ref.controls.push_back(Eigen::Matrix<S, 2, 1>(static_cast<S>(active.v), static_cast<S>(active.w)));
  }
  return ref;
}

template <typename S>
struct Run {
  double max_position_error = 0;  // after the settling time
  double max_heading_error = 0;
  double final_position_error = 0;
  double total_turn = 0;
  int fallbacks = 0;
  int bound_violations = 0;
  int plan_bound_violations = 0;
  double max_speed = 0;
  double max_abs_yaw_rate = 0;
};

// Closed loop for `steps` control periods against a fixed reference (time-indexed by elapsed).
template <typename S, int N>
Run<S> run_closed_loop(offroad::DiffDriveTracker<S, N>& tracker, const Reference<S>& ref, PlantPose pose, int steps,
                       double settle_s) {
  Run<S> run;
  const auto& model = tracker.solver().dynamics();
  const double eps = std::is_same_v<S, double> ? 1e-9 : 1e-5;
  Eigen::Matrix<double, 2, 1> last = tracker.last_command().template cast<double>();
  for (int i = 0; i < steps; ++i) {
    const double t = i * kDt;
    const offroad::Pose2<S> measured{static_cast<S>(pose.x), static_cast<S>(pose.y),
                                     static_cast<S>(offroad::wrap_angle(double(pose.yaw)))};
    const auto cmd = tracker.command(measured, ref.poses, ref.controls, static_cast<S>(t));
    run.fallbacks += cmd.fallback() ? 1 : 0;
    const double v = static_cast<double>(cmd.speed_mps);
    const double w = static_cast<double>(cmd.yaw_rate_radps);
    const auto& p = model.params();
    const bool inside = std::isfinite(v) && std::isfinite(w) && v <= p.max_speed_mps + eps &&
                        v >= p.min_speed_mps - eps && std::abs(w) <= p.max_yaw_rate_radps + eps &&
                        std::abs(v - last(0)) <= p.max_accel_mps2 * kDt + eps &&
                        std::abs(w - last(1)) <= p.max_yaw_accel_radps2 * kDt + eps;
    run.bound_violations += inside ? 0 : 1;
    // The whole plan respects the bounds too, step to step.
    if (!cmd.fallback()) {
      Eigen::Vector2d prev = last;
      for (int k = 0; k < tracker.solver().horizon(); ++k) {
        const Eigen::Vector2d u = tracker.solver().control(k).template cast<double>();
        const bool ok = u(0) <= p.max_speed_mps + eps && u(0) >= p.min_speed_mps - eps &&
                        std::abs(u(1)) <= p.max_yaw_rate_radps + eps &&
                        std::abs(u(0) - prev(0)) <= p.max_accel_mps2 * kDt + eps &&
                        std::abs(u(1) - prev(1)) <= p.max_yaw_accel_radps2 * kDt + eps;
        run.plan_bound_violations += ok ? 0 : 1;
        prev = u;
      }
    }
    run.max_speed = std::max(run.max_speed, v);
    run.max_abs_yaw_rate = std::max(run.max_abs_yaw_rate, std::abs(w));
    last = Eigen::Vector2d(v, w);
    pose = drive(pose, v, w, kDt);
    run.total_turn += std::abs(w) * kDt;

    // Error against the reference at the new time (reference poses are at multiples of kDt).
    const auto k = static_cast<std::size_t>(i + 1);
    if (k < ref.poses.size()) {
      const double ex = double(pose.x) - double(ref.poses[k].x);
      const double ey = double(pose.y) - double(ref.poses[k].y);
      const double eh = offroad::wrap_angle(double(pose.yaw) - double(ref.poses[k].yaw));
      run.final_position_error = std::hypot(ex, ey);
      if ((i + 1) * kDt >= settle_s) {
        run.max_position_error = std::max(run.max_position_error, std::hypot(ex, ey));
        run.max_heading_error = std::max(run.max_heading_error, std::abs(eh));
      }
    }
  }
  return run;
}

template <typename T>
class TrackerTyped : public ::testing::Test {};
using Scalars = ::testing::Types<double, float>;
TYPED_TEST_SUITE(TrackerTyped, Scalars, );  // trailing comma: clang -Wgnu-zero-variadic-macro-arguments

TYPED_TEST(TrackerTyped, TracksAStraightLineFromAnOffset) {
  using S = TypeParam;
  auto tracker = std::make_unique<offroad::DiffDriveTracker<S, 60>>();
  tracker->reset(Eigen::Matrix<S, 2, 1>(S(3), S(0)));
  const auto ref = make_reference<S>({0, 0, 0}, {{3.0, 0.0, 12.0}});
  const auto run = run_closed_loop(*tracker, ref, {0.0L, 0.5L, 0.2L}, 160, 3.0);
  EXPECT_EQ(run.fallbacks, 0);
  EXPECT_EQ(run.bound_violations, 0);
  EXPECT_EQ(run.plan_bound_violations, 0);
  // Measured ~1e-4 m and rad after settling.
  EXPECT_LT(run.max_position_error, 2e-3);
  EXPECT_LT(run.max_heading_error, 2e-3);
}

TYPED_TEST(TrackerTyped, TracksACircleAcrossTheHeadingSeam) {
  using S = TypeParam;
  auto tracker = std::make_unique<offroad::DiffDriveTracker<S, 60>>();
  tracker->reset(Eigen::Matrix<S, 2, 1>(S(3), S(0.6)));
  // Radius 5 m at 3 m/s: the reference yaw wraps through +-pi every 10.5 s turn.
  const auto ref = make_reference<S>({0, 0, 2.0}, {{3.0, 0.6, 15.0}});
  const auto run = run_closed_loop(*tracker, ref, {0.2L, -0.3L, 2.1L}, 240, 3.0);
  EXPECT_EQ(run.fallbacks, 0);
  EXPECT_EQ(run.bound_violations, 0);
  EXPECT_EQ(run.plan_bound_violations, 0);
  // Measured ~1e-4 m and rad after settling.
  EXPECT_LT(run.max_position_error, 2e-3);
  EXPECT_LT(run.max_heading_error, 2e-3);
}

// The sampler's two families: right-straight-left and left-straight-right, constant speed.
class TrackerArcs : public ::testing::TestWithParam<double> {};

TEST_P(TrackerArcs, TracksThreeSegmentArcs) {
  const double sign = GetParam();  // +1: R-S-L, -1: L-S-R
  for (const double w : {0.5, 1.0, 1.5}) {
    for (const double t1 : {0.5, 1.0}) {
      auto tracker = std::make_unique<offroad::DiffDriveTracker<double, 60>>();
      const double t2 = 1.0;
      const double t3 = 3.0 - t1 - t2;
      tracker->reset(Eigen::Vector2d(3.0, -sign * w));
      const PlantPose start{4.0L, -7.0L, 0.3L};
      const auto ref = make_reference<double>(start, {{3.0, -sign * w, t1}, {3.0, 0.0, t2}, {3.0, sign * w, t3}});
      ASSERT_EQ(ref.poses.size(), 61u);
      // Drive along one 3 s reference until its last 0.5 s (the horizon shrinks as it runs out).
      const auto run = run_closed_loop(tracker.operator*(), ref, start, 50, 0.0);
      EXPECT_EQ(run.fallbacks, 0) << w << " " << t1;
      EXPECT_EQ(run.bound_violations, 0);
      EXPECT_EQ(run.plan_bound_violations, 0);
      // The yaw-rate steps at the segment joints exceed the acceleration limit (6 rad/s^2), so
      // exact tracking is impossible; the controller anticipates and stays close.
      // Measured up to 0.023 m and 0.08 rad (w = 1.5 rad/s: a 0.25 s yaw-rate ramp per joint).
      EXPECT_LT(run.max_position_error, 0.012 + 0.015 * w) << w << " " << t1;
      EXPECT_LT(run.max_heading_error, 0.06 * w) << w << " " << t1;
      EXPECT_LT(run.final_position_error, 0.005) << w << " " << t1;
    }
  }
}
INSTANTIATE_TEST_SUITE_P(Families, TrackerArcs, ::testing::Values(1.0, -1.0));

TEST(Tracker, EveryBoundHoldsOnAnInfeasibleReference) {
  // Faster than the top speed and turning harder than the yaw-rate limit, from standstill.
  auto tracker = std::make_unique<offroad::DiffDriveTracker<double, 60>>();
  const auto ref = make_reference<double>({0, 0, 0}, {{7.0, 3.0, 4.0}, {7.0, -3.0, 4.0}, {7.0, 0.0, 5.0}});
  const auto run = run_closed_loop(*tracker, ref, {0.0L, 0.0L, 0.0L}, 200, 100.0);
  EXPECT_EQ(run.fallbacks, 0);
  EXPECT_EQ(run.bound_violations, 0);
  EXPECT_EQ(run.plan_bound_violations, 0);
  // The limits are reached, not merely respected from afar.
  const auto& p = tracker->solver().dynamics().params();
  EXPECT_NEAR(run.max_speed, p.max_speed_mps, 1e-9);
  EXPECT_NEAR(run.max_abs_yaw_rate, p.max_yaw_rate_radps, 1e-9);
}

TEST(Tracker, HeadingErrorAcrossPiTakesTheShortWay) {
  auto tracker = std::make_unique<offroad::DiffDriveTracker<double, 60>>();
  tracker->reset(Eigen::Vector2d(2.0, 0.0));
  // A line heading pi - 0.02 (towards -x); every other reference pose spells its yaw 2 pi lower.
  auto ref = make_reference<double>({0, 0, kPi - 0.02}, {{2.0, 0.0, 8.0}});
  for (std::size_t i = 1; i < ref.poses.size(); i += 2) ref.poses[i].yaw -= 2 * kPi;
  // The vehicle points 0.1 rad off, on the other side of the seam.
  const auto run = run_closed_loop(*tracker, ref, {0.0L, 0.0L, -kPi + 0.08L}, 100, 2.5);
  EXPECT_EQ(run.fallbacks, 0);
  EXPECT_LT(run.total_turn, 0.3);  // a 2 pi spin would be > 6; measured 0.16
  EXPECT_LT(run.max_heading_error, 2e-3);
  EXPECT_LT(run.max_position_error, 2e-3);
}

TEST(Tracker, InterpolatesBetweenReferencePoses) {
  // Elapsed times off the dt grid must not bias the tracking: run at half-step offsets.
  auto tracker = std::make_unique<offroad::DiffDriveTracker<double, 60>>();
  tracker->reset(Eigen::Vector2d(3.0, 0.6));
  const auto ref = make_reference<double>({0, 0, 0}, {{3.0, 0.6, 10.0}});
  PlantPose pose{0, 0, 0};
  pose = drive(pose, 3.0, 0.6, 0.5 * kDt);
  const auto cmd =
      tracker->command({double(pose.x), double(pose.y), double(pose.yaw)}, ref.poses, ref.controls, 0.5 * kDt);
  ASSERT_EQ(cmd.status, TrackerStatus::kSolved);
  EXPECT_NEAR(cmd.speed_mps, 3.0, 0.02);
  EXPECT_NEAR(cmd.yaw_rate_radps, 0.6, 0.02);
  EXPECT_EQ(cmd.horizon, 60);
}

TEST(TrackerFailure, ZeroHorizonBrakesWithinRateLimits) {
  auto tracker = std::make_unique<offroad::DiffDriveTracker<double, 60>>();
  tracker->reset(Eigen::Vector2d(3.0, 0.5));
  const auto ref = make_reference<double>({0, 0, 0}, {{3.0, 0.0, 3.0}});
  Reference<double> single{{ref.poses[0]}, {}};
  const auto cmd = tracker->command({0, 0, 0}, single.poses, single.controls);
  EXPECT_EQ(cmd.status, TrackerStatus::kFallbackStop);
  EXPECT_EQ(cmd.solver.status, offroad::ILQRStatus::kInvalidHorizon);
  EXPECT_EQ(cmd.horizon, 0);
  // One step of maximum deceleration towards (0, 0): 3 m/s^2 and 6 rad/s^2 over 0.05 s.
  EXPECT_NEAR(cmd.speed_mps, 2.85, 1e-12);
  EXPECT_NEAR(cmd.yaw_rate_radps, 0.2, 1e-12);
  // Past the end of the reference: the same.
  const auto late = tracker->command({0, 0, 0}, ref.poses, ref.controls, 3.5);
  EXPECT_EQ(late.solver.status, offroad::ILQRStatus::kInvalidHorizon);
  EXPECT_TRUE(std::isfinite(late.speed_mps));
}

TEST(TrackerFailure, NanReferenceFallsBackToThePreviousPlan) {
  auto tracker = std::make_unique<offroad::DiffDriveTracker<double, 60>>();
  tracker->reset(Eigen::Vector2d(3.0, 0.0));
  auto ref = make_reference<double>({0, 0, 0}, {{3.0, 0.0, 6.0}});
  const auto good = tracker->command({0, 0.2, 0}, ref.poses, ref.controls, 0.0);
  ASSERT_EQ(good.status, TrackerStatus::kSolved);
  const Eigen::Vector2d planned1 = tracker->solver().control(1);
  const Eigen::Vector2d planned2 = tracker->solver().control(2);

  auto bad = ref;
  bad.poses[20].x = std::numeric_limits<double>::quiet_NaN();
  const auto f1 = tracker->command({0.15, 0.2, 0}, bad.poses, bad.controls, kDt);
  EXPECT_EQ(f1.status, TrackerStatus::kFallbackPrevious);
  EXPECT_EQ(f1.solver.status, offroad::ILQRStatus::kNonFiniteCost);
  EXPECT_DOUBLE_EQ(f1.speed_mps, planned1(0));
  EXPECT_DOUBLE_EQ(f1.yaw_rate_radps, planned1(1));
  bad.controls[10](1) = std::numeric_limits<double>::quiet_NaN();
  const auto f2 = tracker->command({0.3, 0.2, 0}, bad.poses, bad.controls, 2 * kDt);
  EXPECT_EQ(f2.status, TrackerStatus::kFallbackPrevious);
  EXPECT_DOUBLE_EQ(f2.speed_mps, planned2(0));
  EXPECT_DOUBLE_EQ(f2.yaw_rate_radps, planned2(1));
  // A NaN elapsed time or pose: same fallback, never a NaN command.
  const auto f3 = tracker->command({0.45, 0.2, 0}, ref.poses, ref.controls, std::numeric_limits<double>::quiet_NaN());
  EXPECT_EQ(f3.status, TrackerStatus::kFallbackPrevious);
  const auto f4 =
      tracker->command({std::numeric_limits<double>::quiet_NaN(), 0.2, 0}, ref.poses, ref.controls, 4 * kDt);
  EXPECT_EQ(f4.solver.status, offroad::ILQRStatus::kNonFiniteInput);
  EXPECT_TRUE(std::isfinite(f4.speed_mps) && std::isfinite(f4.yaw_rate_radps));
  EXPECT_EQ(tracker->failures(), 4);
  // Good data again: back to solving.
  const auto ok = tracker->command({0.6, 0.2, 0}, ref.poses, ref.controls, 5 * kDt);
  EXPECT_EQ(ok.status, TrackerStatus::kSolved);
}

TEST(TrackerFailure, HugeInitialErrorGivesFiniteBoundedCommands) {
  for (const double offset : {1e4, 1e200}) {
    auto tracker = std::make_unique<offroad::DiffDriveTracker<double, 60>>();
    const auto ref = make_reference<double>({0, 0, 0}, {{3.0, 0.0, 12.0}});
    const auto run = run_closed_loop(*tracker, ref, {offset, -offset, 1.0L}, 20, 100.0);
    EXPECT_EQ(run.bound_violations, 0) << offset;
    const auto cmd = tracker->command({offset, -offset, 1.0}, ref.poses, ref.controls, 1.0);
    EXPECT_TRUE(std::isfinite(cmd.speed_mps) && std::isfinite(cmd.yaw_rate_radps));
    if (offset > 1e100) {
      // The squared error overflows: said so, never a NaN.
      EXPECT_EQ(cmd.solver.status, offroad::ILQRStatus::kNonFiniteCost);
      EXPECT_TRUE(cmd.fallback());
    } else {
      EXPECT_TRUE(cmd.solver.usable()) << offroad::to_string(cmd.solver.status);
      EXPECT_TRUE(std::isfinite(cmd.solver.cost));
    }
  }
}

TEST(Tracker, IterationCapAndTimeBudgetAreReported) {
  offroad::DiffDriveTrackerParams params;
  params.solver.max_iterations = 1;
  auto tracker = std::make_unique<offroad::DiffDriveTracker<double, 60>>(params);
  const auto ref = make_reference<double>({0, 0, 0}, {{3.0, 0.5, 4.0}});
  const auto cmd = tracker->command({0.0, 1.0, 0.5}, ref.poses, ref.controls);
  EXPECT_EQ(cmd.solver.status, offroad::ILQRStatus::kMaxIterations);
  EXPECT_EQ(cmd.solver.iterations, 1);
  EXPECT_EQ(cmd.status, TrackerStatus::kSolved);
  EXPECT_LT(cmd.solver.cost, cmd.solver.initial_cost);

  params = offroad::DiffDriveTrackerParams{};
  params.solver.time_budget_s = 1e-12;
  auto budget = std::make_unique<offroad::DiffDriveTracker<double, 60>>(params);
  EXPECT_EQ(budget->command({0.0, 1.0, 0.5}, ref.poses, ref.controls).solver.status, offroad::ILQRStatus::kTimeBudget);
}

TEST(Tracker, SolvesWithoutAllocating) {
  auto tracker = std::make_unique<offroad::DiffDriveTracker<double, 60>>();
  tracker->reset(Eigen::Vector2d(3.0, 0.0));
  const auto ref = make_reference<double>({0, 0, 0}, {{3.0, 0.4, 10.0}});
  PlantPose pose{0.0L, 0.3L, 0.0L};
  (void)tracker->command({double(pose.x), double(pose.y), double(pose.yaw)}, ref.poses, ref.controls, 0.0);
  const long before = offroad::test::allocations();
  int solved = 0;
  for (int i = 1; i < 40; ++i) {
    const auto cmd =
        tracker->command({double(pose.x), double(pose.y), double(pose.yaw)}, ref.poses, ref.controls, i * kDt);
    solved += cmd.status == TrackerStatus::kSolved ? 1 : 0;
    pose = drive(pose, cmd.speed_mps, cmd.yaw_rate_radps, kDt);
  }
  EXPECT_EQ(offroad::test::allocations(), before);
  EXPECT_EQ(solved, 39);
}

TEST(Tracker, AcceptsStructControlsWithNamedMembers) {
  struct Nominal {
    double v, omega;
  };
  const auto ref = make_reference<double>({0, 0, 0}, {{2.0, 0.3, 4.0}});
  std::vector<Nominal> named;
  for (const auto& c : ref.controls) named.push_back({c(0), c(1)});
  auto a = std::make_unique<offroad::DiffDriveTracker<double, 60>>();
  auto b = std::make_unique<offroad::DiffDriveTracker<double, 60>>();
  const auto ca = a->command({0.1, 0.1, 0.0}, ref.poses, ref.controls);
  const auto cb = b->command({0.1, 0.1, 0.0}, ref.poses, named);
  EXPECT_EQ(ca.speed_mps, cb.speed_mps);
  EXPECT_EQ(ca.yaw_rate_radps, cb.yaw_rate_radps);
}

}  // namespace
