/// \file
/// libFuzzer target: offroad::PlanarFusion (and through it EKF<PlanarModel>) fed a random stream of
/// odometry, yaw-rate, heading, GPS and attitude measurements: timestamps in order, late, far in
/// the future, older than the history, equal, NaN; values and covariances ordinary, huge, zero,
/// negative, NaN or Inf; random gates, history sizes and future limits; sometimes no reset().
/// After every call:
///  - the state and the covariance are finite, P is exactly symmetric and positive semi-definite
///    (P / |P| + 1e-9 I has a Cholesky factor), and its diagonal is at least the EKF's floor;
///  - a measurement that is not initialised, not finite, from the future or too old gets exactly
///    that status, and leaves the state, P and time bit for bit;
///  - time() never decreases, the history is in time order and within its capacity;
///  - per sensor, the status counts add up to the calls made, and rejected() is their sum minus
///    the accepted ones; predicted() and base_pose() are finite.

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>

#include "fuzz_check.hpp"
#include "fuzz_input.hpp"
#include "offroad/estimation/planar_fusion.hpp"

namespace {

using offroad::MeasurementStatus;
using offroad::PlanarFusion;
using offroad::PlanarSensor;
constexpr double kInf = std::numeric_limits<double>::infinity();

/// `prior_scale` bounds the magnitude of the terms that summed to P (|P| of every covariance the
/// filter may have started from, and |F|² |P| + |Q| of every prediction): F P Fᵀ and the Joseph form are
/// positive semi-definite in exact arithmetic, but a sum of terms of size 1e9 that cancels to 1
/// keeps only 7 of its 16 digits, so a negative eigenvalue is a finding only beyond rounding
/// (1e-9) at that scale. Once a stream has carried an absurd magnitude (see `plausible` below)
/// only finiteness, symmetry and the diagonal floor are checked: replays then integrate steps
/// whose rounding scale the target cannot see.
OFFROAD_FUZZ_REFERENCE void check_covariance(const PlanarFusion::Covariance& P, double floor, double prior_scale,
                                             bool plausible) {
  OFFROAD_FUZZ_CHECK(P.allFinite(), "covariance not finite");
  OFFROAD_FUZZ_CHECK(P == P.transpose(), "covariance not exactly symmetric");
  for (int i = 0; i < 5; ++i) OFFROAD_FUZZ_CHECK(P(i, i) >= floor, "covariance diagonal below the floor");
  // Scale first so that the factorisation cannot overflow on a huge (but finite) P.
  const double scale = P.cwiseAbs().maxCoeff();
  OFFROAD_FUZZ_CHECK(scale > 0.0, "zero covariance");
  if (!plausible) return;
  // P / scale + tolerance I has a Cholesky factor exactly when P's smallest eigenvalue is above
  // -tolerance (up to the factorisation's own rounding, far below it): cheaper than eigenvalues.
  const double tolerance = std::max(1e-9, 1e-9 * prior_scale / scale);
  const Eigen::LLT<PlanarFusion::Covariance> llt(P / scale + tolerance * PlanarFusion::Covariance::Identity());
  if (llt.info() != Eigen::Success) {
    const Eigen::SelfAdjointEigenSolver<PlanarFusion::Covariance> eig(P / scale, Eigen::EigenvaluesOnly);
    for (int i = 0; i < 5; ++i) {
      std::fprintf(stderr, "P[%d] = %.17g %.17g %.17g %.17g %.17g\n", i, P(i, 0), P(i, 1), P(i, 2), P(i, 3), P(i, 4));
    }
    std::fprintf(stderr, "eigenvalues / %.17g: %.17g .. %.17g (prior scale %.17g)\n", scale,
                 eig.eigenvalues().minCoeff(), eig.eigenvalues().maxCoeff(), prior_scale);
  }
  OFFROAD_FUZZ_CHECK(llt.info() == Eigen::Success, "covariance not positive semi-definite");
}

/// A bound on the rounding scale of predicting `f` over `span` seconds: 5 |F|² |P| + |Q| (the
/// rounding scale of F P Fᵀ is |F|² |P|, not |F P Fᵀ|, and F stretches a direction in which P is
/// indefinite within rounding as much as any other); 0 for a span that is not positive and finite.
OFFROAD_FUZZ_REFERENCE double prediction_scale(const PlanarFusion& f, double span) {
  if (!std::isfinite(span) || !(span > 0.0)) return 0.0;
  PlanarFusion::Covariance F;
  f.filter().transition_jacobian(f.state(), offroad::PlanarModel::Control(), span, F);
  PlanarFusion::Covariance Q;
  f.filter().model().process_noise(f.state(), offroad::PlanarModel::Control(), span, Q);
  const double norm = F.cwiseAbs().rowwise().sum().maxCoeff();
  return 5.0 * norm * norm * f.covariance().cwiseAbs().maxCoeff() + Q.cwiseAbs().maxCoeff();
}

OFFROAD_FUZZ_REFERENCE double oldest_time(const PlanarFusion& f) {
  return f.history_size() > 0 ? f.history_time(0) : f.time();
}

struct Snapshot {
  PlanarFusion::State x;
  PlanarFusion::Covariance P;
  double t;
  explicit Snapshot(const PlanarFusion& f) : x(f.state()), P(f.covariance()), t(f.time()) {}
  bool same(const PlanarFusion& f) const {
    // Bit for bit, NaN-free by check_covariance, so == is bitwise up to the sign of zero.
    return f.state() == x && f.covariance() == P && (f.time() == t || (std::isnan(f.time()) && std::isnan(t)));
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  offroad_fuzz::FuzzInput in(data, size);
  offroad::PlanarFusionParams params;
  const std::uint8_t setup = in.u8();
  const double gates[4] = {kInf, 13.82, 1.0, 1e-6};
  params.odometry_gate_chi2 = gates[setup & 3u];
  params.gps_gate_chi2 = gates[(setup >> 2) & 3u];
  params.heading_gate_chi2 = gates[(setup >> 4) & 3u];
  params.yaw_rate_gate_chi2 = gates[(setup >> 6) & 3u];
  params.history_size = in.range(2, 9);
  const double futures[4] = {5.0, 0.05, 1e9, 1e300};
  params.max_future_s = futures[in.u8() & 3u];
  params.gps_antenna_offset_m = Eigen::Vector2d(in.range(-2, 2) * 0.5, in.range(-2, 2) * 0.25);
  const std::uint8_t noise = in.u8();
  params.position_diffusion_m2ps = (noise & 1u) ? 0.0 : 1e-4;
  params.yaw_diffusion_rad2ps = (noise & 2u) ? 0.0 : 1e-5;
  params.accel_noise_mps2 = (noise & 4u) ? 0.0 : 0.5;
  params.yaw_accel_noise_radps2 = (noise & 8u) ? 0.0 : 0.5;
  PlanarFusion fusion(params);
  const double floor = fusion.filter().params().min_variance;

  const bool do_reset = (noise & 16u) == 0;
  // Plausible: every magnitude so far within 1e5 (m, s, m/s, rad/s) and variances within 1e6.
  bool plausible = true;
  if (do_reset) {
    double t0 = in.real(100.0);
    if (!std::isfinite(t0)) t0 = 0.0;
    PlanarFusion::State x0;
    for (int i = 0; i < 5; ++i) {
      x0[i] = in.real(50.0);
      if (!std::isfinite(x0[i])) x0[i] = 0.0;
    }
    PlanarFusion::Covariance P0 = PlanarFusion::Covariance::Zero();
    const double variances[4] = {1.0, 1e-12, 1e6, 0.0};
    for (int i = 0; i < 5; ++i) P0(i, i) = variances[in.u8() & 3u];
    fusion.reset(t0, x0, P0);
    if (std::abs(t0) > 1e5 || x0.cwiseAbs().maxCoeff() > 1e5) plausible = false;
    if (std::getenv("OFFROAD_FUZZ_TRACE") != nullptr) {
      std::fprintf(stderr, "reset t0 %.17g x0 %g %g %g %g %g P0 %g %g %g %g %g\n", t0, x0[0], x0[1], x0[2], x0[3],
                   x0[4], P0(0, 0), P0(1, 1), P0(2, 2), P0(3, 3), P0(4, 4));
    }
    check_covariance(fusion.covariance(), floor, 0.0, true);
  }

  std::array<std::uint64_t, offroad::kPlanarSensorCount> calls{};
  double clock = fusion.time();
  // Largest covariance coefficient seen so far, priors predicted to each measurement included.
  double scale_seen = fusion.covariance().cwiseAbs().maxCoeff();
  for (int step = 0; step < 24 && !in.empty(); ++step) {
    const std::uint8_t op = in.u8();
    const auto sensor = static_cast<PlanarSensor>(op % 5u);
    // Time: a step from the running clock (any sign, NaN, huge) or an absolute value.
    double t = (op & 0x80u) ? in.real(1e3) : clock + in.real(0.5);
    if (!std::isnan(t) && (op & 0x40u) == 0) clock = t;
    const double a = in.real(sensor == PlanarSensor::kGps ? 200.0 : 4.0);
    const double b = in.real(4.0);
    Eigen::Matrix2d R;
    const std::uint8_t r_mode = in.u8();
    if (r_mode < 200) {
      const double scales[4] = {1e-2, 1.0, 1e-8, 1e4};
      R = Eigen::Matrix2d::Identity() * scales[r_mode & 3u];
      R(1, 1) *= (r_mode & 4u) ? 2.0 : 1.0;
    } else {
      R << in.real(1.0), in.real(1.0), in.real(1.0), in.real(1.0);
    }
    const Snapshot before(fusion);
    if (std::isfinite(t)) {
      // Bound the rounding scale for the longest step this call may integrate (to t, or a replay
      // over the whole history).
      const double span = std::max(std::abs(t - fusion.time()), fusion.time() - oldest_time(fusion));
      scale_seen = std::max(scale_seen, prediction_scale(fusion, span));
    }
    const double time_before = fusion.time();
    const double oldest = oldest_time(fusion);
    MeasurementStatus status = MeasurementStatus::kAccepted;
    bool finite_input = std::isfinite(t) && std::isfinite(a);
    switch (sensor) {
      case PlanarSensor::kOdometry:
        status = fusion.add_odometry(t, a, b, R).status;
        finite_input = finite_input && std::isfinite(b) && R.allFinite();
        break;
      case PlanarSensor::kYawRate:
        status = fusion.add_yaw_rate(t, a, R(0, 0)).status;
        finite_input = finite_input && std::isfinite(R(0, 0));
        break;
      case PlanarSensor::kHeading:
        status = fusion.add_heading(t, a, R(0, 0)).status;
        finite_input = finite_input && std::isfinite(R(0, 0));
        break;
      case PlanarSensor::kGps:
        status = fusion.add_gps(t, Eigen::Vector2d(a, b), R).status;
        finite_input = finite_input && std::isfinite(b) && R.allFinite();
        break;
      case PlanarSensor::kAttitude:
        status = fusion.add_attitude(t, a, b);
        finite_input = finite_input && std::isfinite(b);
        break;
    }
    ++calls[static_cast<std::size_t>(sensor)];
    if (std::getenv("OFFROAD_FUZZ_TRACE") != nullptr) {
      std::fprintf(stderr, "step %d sensor %d t %.17g a %.17g b %.17g R %g %g %g %g -> %s, time %.17g\n", step,
                   static_cast<int>(sensor), t, a, b, R(0, 0), R(0, 1), R(1, 0), R(1, 1), offroad::to_string(status),
                   fusion.time());
      const auto& xs = fusion.state();
      std::fprintf(stderr, "  x %.17g %.17g %.17g %.17g %.17g\n  |P| %.17g, scale seen %.17g, skipped %llu\n", xs[0],
                   xs[1], xs[2], xs[3], xs[4], fusion.covariance().cwiseAbs().maxCoeff(), scale_seen,
                   static_cast<unsigned long long>(fusion.filter().counters().predictions_skipped));
    }

    if (sensor == PlanarSensor::kAttitude) {
      OFFROAD_FUZZ_CHECK(before.same(fusion), "attitude changed the filter");
      OFFROAD_FUZZ_CHECK(finite_input == (status != MeasurementStatus::kRejectedNonFinite), "attitude status");
      if (status == MeasurementStatus::kAccepted) {
        OFFROAD_FUZZ_CHECK(fusion.roll() == a && fusion.pitch() == b, "accepted attitude not stored");
      }
    } else if (!do_reset) {
      OFFROAD_FUZZ_CHECK(status == MeasurementStatus::kRejectedNotInitialized, "accepted before reset()");
      OFFROAD_FUZZ_CHECK(before.same(fusion), "a measurement before reset() changed the filter");
    } else if (!finite_input) {
      OFFROAD_FUZZ_CHECK(status == MeasurementStatus::kRejectedNonFinite, "non-finite input not rejected as such");
      OFFROAD_FUZZ_CHECK(before.same(fusion), "a non-finite measurement changed the filter");
    } else if (t - time_before > params.max_future_s) {
      OFFROAD_FUZZ_CHECK(status == MeasurementStatus::kRejectedFuture, "future measurement not rejected");
      OFFROAD_FUZZ_CHECK(before.same(fusion), "a future measurement changed the filter");
    } else if (t < oldest) {
      OFFROAD_FUZZ_CHECK(status == MeasurementStatus::kRejectedTooOld, "too old measurement not rejected");
      OFFROAD_FUZZ_CHECK(before.same(fusion), "a too old measurement changed the filter");
    } else {
      OFFROAD_FUZZ_CHECK(status == MeasurementStatus::kAccepted || status == MeasurementStatus::kRejectedGate ||
                             status == MeasurementStatus::kRejectedNumerical ||
                             status == MeasurementStatus::kRejectedNonFinite ||
                             (status == MeasurementStatus::kRejectedTooOld && t == oldest),
                         "unexpected status for a usable measurement");
      OFFROAD_FUZZ_CHECK(fusion.time() == std::max(time_before, t), "time() is not the newest measurement");
    }

    // Invariants after every call.
    OFFROAD_FUZZ_CHECK(fusion.state().allFinite(), "state not finite");
    OFFROAD_FUZZ_CHECK(std::abs(fusion.state()[offroad::PlanarModel::kYaw]) <= offroad::kPi<double>, "yaw not wrapped");
    if (finite_input &&
        (std::abs(t) > 1e5 || std::abs(a) > 1e5 || std::abs(b) > 1e5 || R.cwiseAbs().maxCoeff() > 1e6)) {
      plausible = false;
    }
    if (fusion.state().cwiseAbs().maxCoeff() > 1e5) plausible = false;
    check_covariance(fusion.covariance(), do_reset ? floor : 0.0, scale_seen, plausible);
    scale_seen = std::max(scale_seen, fusion.covariance().cwiseAbs().maxCoeff());
    OFFROAD_FUZZ_CHECK(!(fusion.time() < time_before), "time() went backwards");
    OFFROAD_FUZZ_CHECK(fusion.history_size() <= static_cast<std::size_t>(params.history_size), "history overflow");
    for (std::size_t i = 1; i < fusion.history_size(); ++i) {
      OFFROAD_FUZZ_CHECK(fusion.history_time(i - 1) <= fusion.history_time(i), "history out of time order");
    }
    std::uint64_t total = 0;
    std::uint64_t accepted = 0;
    for (int s = 0; s < offroad::kPlanarSensorCount; ++s) {
      std::uint64_t per_sensor = 0;
      for (int k = 0; k < offroad::kMeasurementStatusCount; ++k) {
        per_sensor += fusion.count(static_cast<PlanarSensor>(s), static_cast<MeasurementStatus>(k));
      }
      OFFROAD_FUZZ_CHECK(per_sensor == calls[static_cast<std::size_t>(s)], "status counts != calls");
      total += per_sensor;
      accepted += fusion.count(static_cast<PlanarSensor>(s), MeasurementStatus::kAccepted);
    }
    OFFROAD_FUZZ_CHECK(fusion.rejected() == total - accepted, "rejected() != calls - accepted");
    if ((op & 0x20u) != 0) {
      const double ahead = fusion.time() + in.real(2.0);
      const offroad::PlanarEstimate e = fusion.predicted(ahead);
      OFFROAD_FUZZ_CHECK(e.x.allFinite(), "predicted state not finite");
      // The prediction's own rounding scale (its span may be raw bits), not only the stream's: a P
      // indefinite within rounding, predicted far ahead, is stretched along with everything else.
      const double predicted_scale = std::max(scale_seen, prediction_scale(fusion, ahead - fusion.time()));
      check_covariance(e.P, do_reset ? floor : 0.0, predicted_scale, plausible);
      OFFROAD_FUZZ_CHECK(fusion.base_pose().matrix().allFinite(), "base pose not finite");
    }
  }
  return 0;
}
