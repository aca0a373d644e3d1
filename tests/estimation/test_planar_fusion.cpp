// PlanarFusion: Jacobians, gating, late-measurement replay, the ±pi seam, time and bad-data
// handling, the 3D pose helper and allocation-free steps.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>
#include <random>
#include <vector>

#include "drive_simulator.hpp"
#include "offroad/estimation/planar_fusion.hpp"
#include "offroad_test_data.hpp"

#include "offroad_alloc_counter.hpp"

namespace {

using offroad::MeasurementStatus;
using offroad::PlanarFusion;
using offroad::PlanarFusionParams;
using offroad::PlanarModel;
using offroad::PlanarSensor;
using offroad::test::DriveNoise;
using offroad::test::DriveStep;
using State = PlanarModel::State;
using Covariance = PlanarModel::Covariance;

const double kPi = offroad::kPi<double>;
constexpr double kDt = 0.02;

State start_state() {
  State x;
  x << 0.0, 0.0, 0.3, 2.0, 0.1;
  return x;
}
Covariance start_covariance() { return Eigen::Matrix<double, 5, 1>(1.0, 1.0, 0.05, 0.25, 0.01).asDiagonal(); }

std::vector<DriveStep> drive(std::uint64_t seed, int steps, const Eigen::Vector2d& antenna,
                             const State& start = start_state()) {
  return offroad::test::simulate_drive(seed, start, steps, kDt, DriveNoise(), antenna);
}

PlanarFusion make_fusion(const Eigen::Vector2d& antenna, int history = 128, const State& x0 = start_state()) {
  PlanarFusionParams params = offroad::test::matched_params(DriveNoise(), antenna);
  params.history_size = history;
  PlanarFusion fusion(params);
  fusion.reset(0.0, x0, start_covariance());
  return fusion;
}

void expect_same_estimate(const PlanarFusion& a, const PlanarFusion& b, double tol) {
  EXPECT_LE((a.state() - b.state()).cwiseAbs().maxCoeff(), tol);
  EXPECT_LE((a.covariance() - b.covariance()).cwiseAbs().maxCoeff(), tol);
  EXPECT_EQ(a.time(), b.time());
}

TEST(PlanarModelJacobians, AnalyticMatchesCentralDifferences) {
  constexpr std::uint64_t seed = 5;
  OFFROAD_PRINT_SEED(seed);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  offroad::EKF<PlanarModel> ekf;
  offroad::PlanarGpsMeasurement gps;
  gps.antenna_offset_m = Eigen::Vector2d(0.7, -0.3);
  for (int i = 0; i < 200; ++i) {
    State x;
    x << 50 * u(rng), 50 * u(rng), kPi * u(rng), 4 * u(rng), 1.5 * u(rng);
    const double dt = 0.005 + 0.1 * std::abs(u(rng));
    Covariance F, Fn;
    PlanarModel().transition_jacobian(x, PlanarModel::Control(), dt, F);
    ekf.numerical_transition_jacobian(x, PlanarModel::Control(), dt, Fn);
    EXPECT_LE((F - Fn).cwiseAbs().maxCoeff(), 1e-7) << "case " << i;
    Eigen::Matrix<double, 2, 5> H, Hn;
    gps.measure_jacobian(x, H);
    ekf.numerical_measure_jacobian(gps, x, Hn);
    EXPECT_LE((H - Hn).cwiseAbs().maxCoeff(), 1e-7) << "case " << i;
  }
}

TEST(PlanarFusionGate, A50mGpsJumpIsRejectedCountedAndLeavesTheEstimate) {
  constexpr std::uint64_t seed = 1234;
  OFFROAD_PRINT_SEED(seed);
  const Eigen::Vector2d antenna(0.5, 0.2);
  const auto steps = drive(seed, 1000, antenna);
  PlanarFusion clean = make_fusion(antenna);
  PlanarFusion with_outlier = make_fusion(antenna);
  const DriveNoise noise;
  int injected = 0;
  for (std::size_t k = 0; k < steps.size(); ++k) {
    offroad::test::feed_step(clean, steps[k], noise);
    offroad::test::feed_step(with_outlier, steps[k], noise);
    if (k == 499 || k == 799) {  // a multipath jump of 50 m east, then 50 m north-west, between fixes
      const Eigen::Vector2d jump = k == 499 ? Eigen::Vector2d(50.0, 0.0) : Eigen::Vector2d(-35.36, 35.36);
      const auto r = with_outlier.add_gps(steps[k].t_s, steps[k].truth.head<2>() + jump,
                                          offroad::square(noise.gps_m) * Eigen::Matrix2d::Identity());
      EXPECT_EQ(r.status, MeasurementStatus::kRejectedGate);
      EXPECT_GT(r.nis, 1000.0);
      ++injected;
    }
  }
  EXPECT_EQ(with_outlier.count(PlanarSensor::kGps, MeasurementStatus::kRejectedGate), 2u);
  EXPECT_EQ(clean.count(PlanarSensor::kGps, MeasurementStatus::kRejectedGate), 0u);
  EXPECT_EQ(with_outlier.count(PlanarSensor::kGps, MeasurementStatus::kAccepted), 100u);
  EXPECT_EQ(with_outlier.rejected(), 2u);
  expect_same_estimate(clean, with_outlier, 0.0);
  EXPECT_LE((with_outlier.state().head<2>() - steps.back().truth.head<2>()).norm(), 1.0);
  EXPECT_EQ(injected, 2);
}

void check_delayed_gps_equals_in_order(std::uint64_t seed, int delay_min, int delay_max, int history) {
  const Eigen::Vector2d antenna(0.5, 0.2);
  const auto steps = drive(seed, 1500, antenna);
  const DriveNoise noise;
  PlanarFusion in_order = make_fusion(antenna, history);
  PlanarFusion delayed = make_fusion(antenna, history);
  std::mt19937_64 rng(seed + 1);
  std::uniform_int_distribution<int> delay_dist(delay_min, delay_max);
  struct Pending {
    std::size_t deliver_at;
    std::size_t step;
  };
  std::vector<Pending> pending;
  std::size_t late_fused = 0;
  for (std::size_t k = 0; k < steps.size(); ++k) {
    offroad::test::feed_step(in_order, steps[k], noise, true);
    offroad::test::feed_step(delayed, steps[k], noise, false);
    if (steps[k].has_gps) pending.push_back({k + static_cast<std::size_t>(delay_dist(rng)), k});
    for (auto it = pending.begin(); it != pending.end();) {
      if (it->deliver_at == k) {
        // (A 99.9 % gate rejects the odd genuine fix; the counts below must still agree.)
        const auto r = offroad::test::add_gps_fix(delayed, steps[it->step], noise);
        EXPECT_NE(r.status, MeasurementStatus::kRejectedTooOld);
        if (it->deliver_at > it->step) ++late_fused;
        it = pending.erase(it);
      } else {
        ++it;
      }
    }
    if (pending.empty()) {
      // Everything delivered so far: the delayed filter must agree with in-order fusion now.
      ASSERT_LE((in_order.state() - delayed.state()).cwiseAbs().maxCoeff(), 1e-12) << "step " << k;
      ASSERT_LE((in_order.covariance() - delayed.covariance()).cwiseAbs().maxCoeff(), 1e-12) << "step " << k;
    }
  }
  // Deliver the fixes still in flight at the end, then compare the final estimate and counts.
  for (const auto& p : pending) offroad::test::add_gps_fix(delayed, steps[p.step], noise);
  expect_same_estimate(in_order, delayed, 1e-12);
  EXPECT_GT(late_fused, 100u);
  EXPECT_GT(delayed.replayed(), late_fused * static_cast<std::size_t>(delay_min));
  for (int s = 0; s < offroad::kMeasurementStatusCount; ++s) {
    for (int sensor = 0; sensor < offroad::kPlanarSensorCount; ++sensor) {
      EXPECT_EQ(in_order.count(static_cast<PlanarSensor>(sensor), static_cast<MeasurementStatus>(s)),
                delayed.count(static_cast<PlanarSensor>(sensor), static_cast<MeasurementStatus>(s)));
    }
  }
}

TEST(PlanarFusionReplay, GpsTwentyStepsLateEqualsInOrderFusion) {
  constexpr std::uint64_t seed = 42;
  OFFROAD_PRINT_SEED(seed);
  check_delayed_gps_equals_in_order(seed, 20, 20, 128);
}

TEST(PlanarFusionReplay, RandomDelaysUpToTheHistoryEqualInOrderFusion) {
  constexpr std::uint64_t seed = 4242;
  OFFROAD_PRINT_SEED(seed);
  // Up to 35 steps late, each step pushes 2-3 entries: ~105 entries back in a 128-entry history;
  // delays overlap, so fixes arrive out of order with respect to each other too.
  check_delayed_gps_equals_in_order(seed, 1, 35, 128);
}

TEST(PlanarFusionReplay, ReplayReevaluatesTheGateLikeInOrderFusion) {
  // With a 10 m position prior, a fix 15 m off is plausible and fused; once an earlier, correct
  // fix has pinned the position it is an outlier. In-order fusion rejects it; the delayed filter
  // first accepts it, and must reject it when the late correct fix is inserted before it.
  constexpr std::uint64_t seed = 9;
  OFFROAD_PRINT_SEED(seed);
  const Eigen::Vector2d antenna(0.0, 0.0);
  const auto steps = drive(seed, 60, antenna);
  const DriveNoise noise;
  Covariance P0 = start_covariance();
  P0(0, 0) = P0(1, 1) = 100.0;
  PlanarFusionParams params = offroad::test::matched_params(noise, antenna);
  PlanarFusion in_order(params);
  PlanarFusion delayed(params);
  in_order.reset(0.0, start_state(), P0);
  delayed.reset(0.0, start_state(), P0);
  const Eigen::Matrix2d R = offroad::square(noise.gps_m) * Eigen::Matrix2d::Identity();
  const std::size_t kGood = 9, kOutlier = 19, kLateArrival = 30;
  for (std::size_t k = 0; k < steps.size(); ++k) {
    offroad::test::feed_step(in_order, steps[k], noise, false);
    offroad::test::feed_step(delayed, steps[k], noise, false);
    if (k == kGood) in_order.add_gps(steps[k].t_s, steps[k].gps, R);
    if (k == kOutlier) {
      const Eigen::Vector2d bad = steps[k].truth.head<2>() + Eigen::Vector2d(15.0, 0.0);
      EXPECT_EQ(in_order.add_gps(steps[k].t_s, bad, R).status, MeasurementStatus::kRejectedGate);
      EXPECT_TRUE(delayed.add_gps(steps[k].t_s, bad, R).accepted());
    }
    if (k == kLateArrival) {
      EXPECT_TRUE(delayed.add_gps(steps[kGood].t_s, steps[kGood].gps, R).accepted());
    }
  }
  expect_same_estimate(in_order, delayed, 1e-12);
  for (const auto* f : {&in_order, &delayed}) {
    EXPECT_EQ(f->count(PlanarSensor::kGps, MeasurementStatus::kRejectedGate), 1u);
    EXPECT_EQ(f->count(PlanarSensor::kGps, MeasurementStatus::kAccepted), 1u);
  }
}

TEST(PlanarFusionHeading, CrossingPlusMinusPiDoesNotJump) {
  constexpr std::uint64_t seed = 314;
  OFFROAD_PRINT_SEED(seed);
  // A left turn at 0.5 rad/s starting at yaw 2.8: yaw crosses +pi -> -pi after ~0.7 s and the
  // heading measurements straddle the seam.
  State start;
  start << 0.0, 0.0, 2.8, 3.0, 0.5;
  DriveNoise noise;
  noise.accel_mps2 = 0.05;
  noise.yaw_accel_radps2 = 0.02;
  const auto steps = offroad::test::simulate_drive(seed, start, 600, kDt, noise, Eigen::Vector2d::Zero(), 1, 10);
  PlanarFusionParams params = offroad::test::matched_params(noise, Eigen::Vector2d::Zero());
  PlanarFusion fusion(params);
  fusion.reset(0.0, start, start_covariance() * 0.01);
  double previous_yaw = fusion.state()[PlanarModel::kYaw];
  Eigen::Vector2d previous_xy = fusion.state().head<2>();
  int crossings = 0;
  double max_step = 0, max_error = 0;
  for (const auto& s : steps) {
    offroad::test::feed_step(fusion, s, noise);
    const double yaw = fusion.state()[PlanarModel::kYaw];
    ASSERT_GE(yaw, -kPi);
    ASSERT_LT(yaw, kPi);
    if (std::abs(yaw - previous_yaw) > kPi) ++crossings;
    max_step = std::max(max_step, std::abs(offroad::wrap_angle(yaw - previous_yaw)));
    max_error = std::max(max_error, std::abs(offroad::wrap_angle(yaw - s.truth[2])));
    EXPECT_LE((fusion.state().head<2>() - previous_xy).norm(), 0.2);
    previous_yaw = yaw;
    previous_xy = fusion.state().head<2>();
  }
  EXPECT_GE(crossings, 1);                // the seam was crossed...
  EXPECT_LE(max_step, 0.5 * kDt + 0.02);  // ...without a jump: at most ω dt plus a small correction
  EXPECT_LE(max_error, 0.05);
  EXPECT_EQ(fusion.count(PlanarSensor::kHeading, MeasurementStatus::kAccepted), 600u);
}

TEST(PlanarFusionTime, RejectsWithAReasonAndNeverIntegratesBackwards) {
  PlanarFusionParams params;
  params.history_size = 8;
  params.max_future_s = 2.0;
  PlanarFusion fusion(params);
  const Eigen::Matrix2d R = 0.01 * Eigen::Matrix2d::Identity();
  EXPECT_EQ(fusion.add_odometry(0.0, 1.0, 0.0, R).status, MeasurementStatus::kRejectedNotInitialized);
  fusion.reset(10.0, start_state(), start_covariance());
  EXPECT_EQ(fusion.add_odometry(std::nan(""), 1.0, 0.0, R).status, MeasurementStatus::kRejectedNonFinite);
  EXPECT_EQ(fusion.add_heading(10.1, std::numeric_limits<double>::infinity(), 0.01).status,
            MeasurementStatus::kRejectedNonFinite);
  Eigen::Matrix2d R_nan = R;
  R_nan(0, 1) = std::nan("");
  EXPECT_EQ(fusion.add_gps(10.1, Eigen::Vector2d(0, 0), R_nan).status, MeasurementStatus::kRejectedNonFinite);
  EXPECT_EQ(fusion.add_yaw_rate(12.5, 0.1, 1e-4).status, MeasurementStatus::kRejectedFuture);
  EXPECT_EQ(fusion.time(), 10.0);
  EXPECT_EQ(fusion.filter().counters().predictions, 0u);

  // A measurement at the state's own time is fused without integrating (dt = 0).
  offroad::EKF<PlanarModel> reference;
  reference.reset(start_state(), start_covariance());
  reference.update(offroad::PlanarOdometryMeasurement(), Eigen::Vector2d(1.5, 0.05), R);
  EXPECT_TRUE(fusion.add_odometry(10.0, 1.5, 0.05, R).accepted());
  EXPECT_EQ(fusion.filter().counters().predictions, 0u);
  EXPECT_LE((fusion.state() - reference.state()).cwiseAbs().maxCoeff(), 0.0);

  // Fill the 8-entry history; the reset state drops out and older measurements become too old.
  for (int i = 1; i <= 10; ++i) EXPECT_TRUE(fusion.add_odometry(10.0 + 0.1 * i, 1.5, 0.05, R).accepted());
  EXPECT_EQ(fusion.history_size(), 8u);
  // Entries: the reset state, 10.0, 10.1, ..., 11.0 (12); the newest 8 start at 10.3.
  EXPECT_EQ(fusion.history_time(0), 10.0 + 0.1 * 3);
  const State before = fusion.state();
  EXPECT_EQ(fusion.add_heading(10.25, 0.3, 0.01).status, MeasurementStatus::kRejectedTooOld);
  EXPECT_TRUE(fusion.state() == before);
  EXPECT_TRUE(fusion.add_heading(10.35, 0.3, 0.01).accepted());  // late but inside the history
  EXPECT_EQ(fusion.time(), 11.0);                                // the newest time is unchanged
  EXPECT_EQ(fusion.history_size(), 8u);
  EXPECT_EQ(fusion.history_time(0), 10.35);  // its base (10.3) was pushed out by the insertion
  EXPECT_GT(fusion.replayed(), 0u);
  EXPECT_FALSE(fusion.state() == before);

  EXPECT_EQ(fusion.count(PlanarSensor::kOdometry, MeasurementStatus::kRejectedNotInitialized), 1u);
  EXPECT_EQ(fusion.count(PlanarSensor::kOdometry, MeasurementStatus::kRejectedNonFinite), 1u);
  EXPECT_EQ(fusion.count(PlanarSensor::kHeading, MeasurementStatus::kRejectedNonFinite), 1u);
  EXPECT_EQ(fusion.count(PlanarSensor::kGps, MeasurementStatus::kRejectedNonFinite), 1u);
  EXPECT_EQ(fusion.count(PlanarSensor::kYawRate, MeasurementStatus::kRejectedFuture), 1u);
  EXPECT_EQ(fusion.count(PlanarSensor::kHeading, MeasurementStatus::kRejectedTooOld), 1u);
  EXPECT_EQ(fusion.rejected(), 6u);
  EXPECT_STREQ(offroad::to_string(MeasurementStatus::kRejectedTooOld), "too_old");
}

TEST(PlanarFusionPose, SensorPoseUsesRzRyRxAndTheMounting) {
  PlanarFusion fusion;
  State x;
  x << 3.0, -2.0, 0.7, 0.0, 0.0;
  fusion.reset(0.0, x, start_covariance());
  const double roll = 0.1, pitch = -0.2;
  EXPECT_EQ(fusion.add_attitude(0.0, roll, pitch), MeasurementStatus::kAccepted);
  EXPECT_EQ(fusion.add_attitude(-1.0, 0.5, 0.5), MeasurementStatus::kRejectedTooOld);
  EXPECT_EQ(fusion.add_attitude(1.0, std::nan(""), 0.5), MeasurementStatus::kRejectedNonFinite);
  EXPECT_EQ(fusion.roll(), roll);
  EXPECT_EQ(fusion.count(PlanarSensor::kAttitude, MeasurementStatus::kRejectedTooOld), 1u);

  auto Rx = [](double a) {
    Eigen::Matrix3d r;
    r << 1, 0, 0, 0, std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a);
    return r;
  };
  auto Ry = [](double a) {
    Eigen::Matrix3d r;
    r << std::cos(a), 0, std::sin(a), 0, 1, 0, -std::sin(a), 0, std::cos(a);
    return r;
  };
  auto Rz = [](double a) {
    Eigen::Matrix3d r;
    r << std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a), 0, 0, 0, 1;
    return r;
  };
  const Eigen::Matrix3d R = Rz(0.7) * Ry(pitch) * Rx(roll);
  const Eigen::Isometry3d base = fusion.base_pose(1.5);
  EXPECT_LE((base.linear() - R).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LE((base.translation() - Eigen::Vector3d(3.0, -2.0, 1.5)).norm(), 1e-12);

  // A lidar 0.4 m ahead and 1.2 m above the base, pitched down 0.05 rad.
  Eigen::Isometry3d mount = Eigen::Isometry3d::Identity();
  mount.linear() = Ry(0.05);
  mount.translation() = Eigen::Vector3d(0.4, 0.0, 1.2);
  const Eigen::Vector3d p_sensor(10.0, 1.0, -0.5);
  const Eigen::Vector3d expected =
      R * (Ry(0.05) * p_sensor + Eigen::Vector3d(0.4, 0.0, 1.2)) + Eigen::Vector3d(3, -2, 1.5);
  EXPECT_LE((fusion.sensor_pose(mount, 1.5) * p_sensor - expected).norm(), 1e-12);
}

TEST(PlanarFusionPose, CompassHeadingToEnuYaw) {
  EXPECT_NEAR(PlanarFusion::yaw_from_compass_heading(0.0), kPi / 2, 1e-15);    // north
  EXPECT_NEAR(PlanarFusion::yaw_from_compass_heading(kPi / 2), 0.0, 1e-15);    // east
  EXPECT_NEAR(PlanarFusion::yaw_from_compass_heading(-kPi / 2), -kPi, 1e-15);  // west
  EXPECT_NEAR(PlanarFusion::yaw_from_compass_heading(kPi), -kPi / 2, 1e-15);   // south
}

TEST(PlanarFusionPredict, PredictedExtrapolatesWithoutChangingTheFilter) {
  PlanarFusion fusion;
  fusion.reset(5.0, start_state(), start_covariance());
  const auto p = fusion.predicted(5.5);
  offroad::EKF<PlanarModel> reference(fusion.filter().model());
  reference.reset(start_state(), start_covariance());
  reference.predict(0.5);
  EXPECT_EQ(p.t_s, 5.5);
  EXPECT_LE((p.x - reference.state()).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LE((p.P - reference.covariance()).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_EQ(fusion.time(), 5.0);
  EXPECT_TRUE(fusion.state() == start_state());
  EXPECT_EQ(fusion.predicted(4.0).t_s, 5.0);
}

TEST(PlanarFusionParams, ValidateNamesTheField) {
  auto expect_field = [](PlanarFusionParams p, const char* field) {
    try {
      PlanarFusion fusion(p);
      ADD_FAILURE() << "expected InvalidParameter for " << field;
    } catch (const offroad::InvalidParameter& e) {
      EXPECT_EQ(e.parameter(), field);
    }
  };
  PlanarFusionParams p;
  p.history_size = 1;
  expect_field(p, "history_size");
  p = PlanarFusionParams();
  p.gps_gate_chi2 = std::nan("");
  expect_field(p, "gps_gate_chi2");
  p = PlanarFusionParams();
  p.accel_noise_mps2 = -1;
  expect_field(p, "accel_noise_mps2");
  p = PlanarFusionParams();
  p.max_future_s = 0;
  expect_field(p, "max_future_s");
}

TEST(PlanarFusionMemory, StepsAndReplaysAllocateNothing) {
  constexpr std::uint64_t seed = 8;
  OFFROAD_PRINT_SEED(seed);
  const Eigen::Vector2d antenna(0.5, 0.2);
  const auto steps = drive(seed, 400, antenna);
  const DriveNoise noise;
  PlanarFusion fusion = make_fusion(antenna, 64);
  const long before = offroad::test::allocations();
  for (std::size_t k = 0; k < steps.size(); ++k) {
    offroad::test::feed_step(fusion, steps[k], noise, false);
    if (k >= 10 && steps[k - 10].has_gps) offroad::test::add_gps_fix(fusion, steps[k - 10], noise);  // late
    fusion.add_attitude(steps[k].t_s, 0.01, -0.02);
  }
  EXPECT_EQ(offroad::test::allocations() - before, 0);
  EXPECT_GT(fusion.replayed(), 0u);
}

}  // namespace

// Found by fuzz_planar_fusion: two GPS fixes with R = 0 (a "perfect" position) at the same time,
// with an odometry reading replayed between them. After the first, the position variances sit at
// the floor (1e-12); the second's S is then nearly singular, its gain huge, and the rounding of the
// Joseph products left P indefinite (an eigenvalue of -4.5e-8 next to variances of 1e-12 and
// covariances of 4e-8). Whatever the filter does with such a fix, the covariance stays positive
// semi-definite up to rounding at the scale of the prior, and the state finite.
TEST(PlanarFusionNumerics, RepeatedExactGpsFixesKeepTheCovariancePositiveSemiDefinite) {
  int rejected = 0, cases = 0;
  for (const double ox : {-1.0, -0.5, 0.0, 0.5, 1.0}) {
    for (const double oy : {-0.5, -0.25, 0.0, 0.25, 0.5}) {
      for (int noise = 0; noise < 16; ++noise) {
        offroad::PlanarFusionParams p;
        p.gps_gate_chi2 = std::numeric_limits<double>::infinity();
        p.heading_gate_chi2 = std::numeric_limits<double>::infinity();
        p.gps_antenna_offset_m = Eigen::Vector2d(ox, oy);
        p.position_diffusion_m2ps = (noise & 1) ? 0.0 : 1e-4;
        p.yaw_diffusion_rad2ps = (noise & 2) ? 0.0 : 1e-5;
        p.accel_noise_mps2 = (noise & 4) ? 0.0 : 0.5;
        p.yaw_accel_noise_radps2 = (noise & 8) ? 0.0 : 0.5;
        offroad::PlanarFusion f(p);
        offroad::PlanarFusion::State x0;
        x0 << 0.0, 0.0, 0.0, 21.124267578125, 13.311767578125;
        offroad::PlanarFusion::Covariance P0 = offroad::PlanarFusion::Covariance::Zero();
        P0.diagonal() << 1.0, 1.0, 1.0, 0.0, 0.0;
        f.reset(0.0, x0, P0);
        const Eigen::Matrix2d zero = Eigen::Matrix2d::Zero();
        const double t = 0.079925537109375;
        const double prior_scale = 40.0;  // |F|^2 |P| + |Q| over these steps is below this
        const auto psd = [&](const char* after) {
          const auto& P = f.covariance();
          ASSERT_TRUE(P.allFinite()) << after;
          const double scale = P.cwiseAbs().maxCoeff();
          const Eigen::SelfAdjointEigenSolver<offroad::PlanarFusion::Covariance> eig(P);
          EXPECT_GE(eig.eigenvalues().minCoeff(), -1e-9 * std::max(prior_scale, scale))
              << after << " offset " << ox << "," << oy << " noise " << noise;
          ASSERT_TRUE(f.state().allFinite()) << after;
        };
        f.add_gps(t, Eigen::Vector2d::Zero(), zero);
        psd("first fix");
        f.add_odometry(0.0, -0.09423828125, 0.0, Eigen::Matrix2d::Identity() * 1e4);  // late: replayed
        psd("late odometry");
        const auto second = f.add_gps(t, Eigen::Vector2d::Zero(), zero);
        psd("second fix");
        rejected += second.status == offroad::MeasurementStatus::kRejectedNumerical ? 1 : 0;
        ++cases;
      }
    }
  }
  std::printf("[ fusion ] second exact fix rejected as numerically unusable in %d of %d cases\n", rejected, cases);
}
