#pragma once
/// \file
/// `PlanarFusion`: the Warthog's pose filter. Fuses wheel odometry (v, ω), the IMU's yaw rate,
/// the VN-300's heading and GPS positions (in a local ENU frame, see LocalEnuFrame) into the
/// planar state (x, y, yaw, v, ω) with a unicycle process model, and passes the IMU's roll and
/// pitch through for the 3D sensor pose the mapper needs.
///
/// Time: every measurement carries a timestamp (seconds, any epoch, double). A measurement newer
/// than the state is fused after predicting to its time; a late one (older than the newest state
/// but within the history) is fused by rewinding to the state just before it and replaying every
/// later measurement, so the result equals in-order fusion. The history is a fixed-capacity ring
/// allocated at construction: nothing allocates per measurement.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include "offroad/core/error.hpp"
#include "offroad/core/math.hpp"
#include "offroad/core/pose2.hpp"
#include "offroad/estimation/ekf.hpp"

namespace offroad {

/// A local east-north-up frame on the WGS-84 ellipsoid, tangent at a reference point. In the
/// world frame of offroad (x east, y north, z up) GPS fixes become `to_enu(lat, lon, h)`.
class LocalEnuFrame {
 public:
  static constexpr double kSemiMajorAxis_m = 6378137.0;
  static constexpr double kFlattening = 1.0 / 298.257223563;
  static constexpr double kEccentricitySquared = kFlattening * (2.0 - kFlattening);

  /// Reference point: geodetic latitude and longitude in degrees, ellipsoidal height in metres.
  LocalEnuFrame(double lat0_deg, double lon0_deg, double height0_m) {
    require(std::isfinite(lat0_deg) && lat0_deg >= -90.0 && lat0_deg <= 90.0, "lat0_deg", "must be in [-90, 90]");
    require(std::isfinite(lon0_deg) && lon0_deg >= -360.0 && lon0_deg <= 360.0, "lon0_deg", "must be in [-360, 360]");
    require(std::isfinite(height0_m) && std::abs(height0_m) < 1e5, "height0_m", "must be finite and within 100 km");
    origin_ecef_ = geodetic_to_ecef(lat0_deg, lon0_deg, height0_m);
    const double lat = deg_to_rad(lat0_deg);
    const double lon = deg_to_rad(lon0_deg);
    const double sl = std::sin(lat), cl = std::cos(lat), so = std::sin(lon), co = std::cos(lon);
    ecef_to_enu_ << -so, co, 0.0,  //
        -sl * co, -sl * so, cl,    //
        cl * co, cl * so, sl;
  }

  /// Earth-centred, Earth-fixed coordinates (metres) of a geodetic point on WGS-84.
  static Eigen::Vector3d geodetic_to_ecef(double lat_deg, double lon_deg, double height_m) {
    const double lat = deg_to_rad(lat_deg);
    const double lon = deg_to_rad(lon_deg);
    const double sl = std::sin(lat), cl = std::cos(lat);
    // Prime-vertical radius of curvature.
    const double n = kSemiMajorAxis_m / std::sqrt(1.0 - kEccentricitySquared * sl * sl);
    return {(n + height_m) * cl * std::cos(lon), (n + height_m) * cl * std::sin(lon),
            (n * (1.0 - kEccentricitySquared) + height_m) * sl};
  }

  /// East, north, up (metres) of a geodetic point relative to the reference point. Non-finite
  /// input gives non-finite output (PlanarFusion rejects it).
  Eigen::Vector3d to_enu(double lat_deg, double lon_deg, double height_m) const {
    // Differencing ECEF vectors of ~6.4e6 m loses ~1e-9 m in double: irrelevant here.
    const Eigen::Vector3d d = geodetic_to_ecef(lat_deg, lon_deg, height_m) - origin_ecef_;
    return ecef_to_enu_ * d;
  }

  const Eigen::Vector3d& origin_ecef() const { return origin_ecef_; }
  /// Rows: the east, north and up unit vectors in ECEF.
  const Eigen::Matrix3d& ecef_to_enu() const { return ecef_to_enu_; }

 private:
  Eigen::Vector3d origin_ecef_;
  Eigen::Matrix3d ecef_to_enu_;
};

/// Unicycle (differential-drive) process model over (x, y, yaw, v, ω): speed and turn rate are
/// held constant over a step and driven by white accelerations.
struct PlanarModel {
  using Scalar = double;
  static constexpr int kStateSize = 5;
  static constexpr int kControlSize = 0;
  static constexpr int kX = 0, kY = 1, kYaw = 2, kV = 3, kOmega = 4;
  static constexpr std::uint32_t kAngleMask = 1u << kYaw;
  using State = Eigen::Matrix<double, 5, 1>;
  using Control = Eigen::Matrix<double, 0, 1>;
  using Covariance = Eigen::Matrix<double, 5, 5>;

  /// Standard deviation of the longitudinal acceleration (m/s²) and of the yaw acceleration (rad/s²).
  double accel_noise_mps2 = 0.5;
  double yaw_accel_noise_radps2 = 0.5;
  /// Extra random-walk rates for wheel slip: variance added per second to x and y (m²/s) and to yaw (rad²/s).
  double position_diffusion_m2ps = 0.0;
  double yaw_diffusion_rad2ps = 0.0;

  /// Midpoint integration: heading at the middle of the step, exact for straight lines and
  /// second-order accurate on arcs, and it has a simple analytic Jacobian with no ω = 0 special case.
  State transition(const State& x, const Control& /*u*/, double dt) const {
    const double heading = x[kYaw] + 0.5 * x[kOmega] * dt;
    State next = x;
    next[kX] += x[kV] * dt * std::cos(heading);
    next[kY] += x[kV] * dt * std::sin(heading);
    next[kYaw] += x[kOmega] * dt;
    return next;
  }

  void transition_jacobian(const State& x, const Control& /*u*/, double dt, Covariance& F) const {
    const double heading = x[kYaw] + 0.5 * x[kOmega] * dt;
    const double c = std::cos(heading), s = std::sin(heading);
    const double vdt = x[kV] * dt;
    F.setIdentity();
    F(kX, kYaw) = -vdt * s;
    F(kX, kV) = dt * c;
    F(kX, kOmega) = -vdt * s * 0.5 * dt;
    F(kY, kYaw) = vdt * c;
    F(kY, kV) = dt * s;
    F(kY, kOmega) = vdt * c * 0.5 * dt;
    F(kYaw, kOmega) = dt;
  }

  /// Piecewise-constant accelerations over the step: Q = σa² g gᵀ + σα² h hᵀ with
  /// g = (½dt² cos, ½dt² sin, 0, dt, 0) and h = (0, 0, ½dt², 0, dt), plus the slip diffusion.
  void process_noise(const State& x, const Control& /*u*/, double dt, Covariance& Q) const {
    const double heading = x[kYaw] + 0.5 * x[kOmega] * dt;
    const double half_dt2 = 0.5 * dt * dt;
    Eigen::Matrix<double, 5, 1> g;
    g << half_dt2 * std::cos(heading), half_dt2 * std::sin(heading), 0.0, dt, 0.0;
    Eigen::Matrix<double, 5, 1> h;
    h << 0.0, 0.0, half_dt2, 0.0, dt;
    Q.noalias() = square(accel_noise_mps2) * (g * g.transpose());
    Q.noalias() += square(yaw_accel_noise_radps2) * (h * h.transpose());
    Q(kX, kX) += position_diffusion_m2ps * dt;
    Q(kY, kY) += position_diffusion_m2ps * dt;
    Q(kYaw, kYaw) += yaw_diffusion_rad2ps * dt;
  }
};

/// Wheel odometry: z = (v, ω).
struct PlanarOdometryMeasurement {
  static constexpr int kSize = 2;
  Eigen::Vector2d measure(const PlanarModel::State& x) const { return {x[PlanarModel::kV], x[PlanarModel::kOmega]}; }
  void measure_jacobian(const PlanarModel::State& /*x*/, Eigen::Matrix<double, 2, 5>& H) const {
    H.setZero();
    H(0, PlanarModel::kV) = 1.0;
    H(1, PlanarModel::kOmega) = 1.0;
  }
};

/// IMU yaw rate: z = ω.
struct PlanarYawRateMeasurement {
  static constexpr int kSize = 1;
  Eigen::Matrix<double, 1, 1> measure(const PlanarModel::State& x) const {
    return Eigen::Matrix<double, 1, 1>(x[PlanarModel::kOmega]);
  }
  void measure_jacobian(const PlanarModel::State& /*x*/, Eigen::Matrix<double, 1, 5>& H) const {
    H.setZero();
    H(0, PlanarModel::kOmega) = 1.0;
  }
};

/// Heading (ENU yaw, counter-clockwise from east): z = yaw, an angle (innovation wrapped).
struct PlanarHeadingMeasurement {
  static constexpr int kSize = 1;
  static constexpr std::uint32_t kAngleMask = 1u;
  Eigen::Matrix<double, 1, 1> measure(const PlanarModel::State& x) const {
    return Eigen::Matrix<double, 1, 1>(x[PlanarModel::kYaw]);
  }
  void measure_jacobian(const PlanarModel::State& /*x*/, Eigen::Matrix<double, 1, 5>& H) const {
    H.setZero();
    H(0, PlanarModel::kYaw) = 1.0;
  }
};

/// GPS antenna position in the local ENU frame: z = p + R(yaw) · antenna_offset_m.
struct PlanarGpsMeasurement {
  static constexpr int kSize = 2;
  /// Antenna position in the base frame (x forward, y left), metres.
  Eigen::Vector2d antenna_offset_m = Eigen::Vector2d::Zero();

  Eigen::Vector2d measure(const PlanarModel::State& x) const {
    const double c = std::cos(x[PlanarModel::kYaw]), s = std::sin(x[PlanarModel::kYaw]);
    return {x[PlanarModel::kX] + c * antenna_offset_m.x() - s * antenna_offset_m.y(),
            x[PlanarModel::kY] + s * antenna_offset_m.x() + c * antenna_offset_m.y()};
  }
  void measure_jacobian(const PlanarModel::State& x, Eigen::Matrix<double, 2, 5>& H) const {
    const double c = std::cos(x[PlanarModel::kYaw]), s = std::sin(x[PlanarModel::kYaw]);
    H.setZero();
    H(0, PlanarModel::kX) = 1.0;
    H(1, PlanarModel::kY) = 1.0;
    H(0, PlanarModel::kYaw) = -s * antenna_offset_m.x() - c * antenna_offset_m.y();
    H(1, PlanarModel::kYaw) = c * antenna_offset_m.x() - s * antenna_offset_m.y();
  }
};

/// The sensors PlanarFusion counts separately.
enum class PlanarSensor : std::uint8_t { kOdometry = 0, kYawRate, kHeading, kGps, kAttitude };
inline constexpr int kPlanarSensorCount = 5;

/// Settings of PlanarFusion.
struct PlanarFusionParams {
  /// Process noise (see PlanarModel).
  double accel_noise_mps2 = 0.5;
  double yaw_accel_noise_radps2 = 0.5;
  double position_diffusion_m2ps = 1e-4;
  double yaw_diffusion_rad2ps = 1e-5;
  /// GPS antenna in the base frame (x forward, y left), metres.
  Eigen::Vector2d gps_antenna_offset_m = Eigen::Vector2d::Zero();
  /// Chi-square gates on the NIS (infinity = never gate). Odometry and yaw rate are not gated by
  /// default: they carry the prediction, and rejecting them after a GPS-free stretch could lock
  /// the filter out of its own motion. 10.83 and 13.82 are the 99.9 % points for 1 and 2 dof.
  double odometry_gate_chi2 = std::numeric_limits<double>::infinity();
  double yaw_rate_gate_chi2 = std::numeric_limits<double>::infinity();
  double heading_gate_chi2 = 10.83;
  double gps_gate_chi2 = 13.82;
  /// Measurements kept for replaying late ones (the ring's capacity, allocated once).
  int history_size = 128;
  /// A measurement more than this ahead of the newest state is a wild timestamp and is rejected
  /// (after a longer sensor outage, call reset()).
  double max_future_s = 5.0;

  void validate() const {
    auto non_negative = [](double v) { return std::isfinite(v) && v >= 0.0; };
    auto gate = [](double v) { return v > 0.0; };  // +inf allowed, NaN not
    require(non_negative(accel_noise_mps2), "accel_noise_mps2", "must be finite and >= 0");
    require(non_negative(yaw_accel_noise_radps2), "yaw_accel_noise_radps2", "must be finite and >= 0");
    require(non_negative(position_diffusion_m2ps), "position_diffusion_m2ps", "must be finite and >= 0");
    require(non_negative(yaw_diffusion_rad2ps), "yaw_diffusion_rad2ps", "must be finite and >= 0");
    require(gps_antenna_offset_m.allFinite(), "gps_antenna_offset_m", "must be finite");
    require(gate(odometry_gate_chi2), "odometry_gate_chi2", "must be > 0 (infinity disables the gate)");
    require(gate(yaw_rate_gate_chi2), "yaw_rate_gate_chi2", "must be > 0 (infinity disables the gate)");
    require(gate(heading_gate_chi2), "heading_gate_chi2", "must be > 0 (infinity disables the gate)");
    require(gate(gps_gate_chi2), "gps_gate_chi2", "must be > 0 (infinity disables the gate)");
    require(history_size >= 2 && history_size <= 65536, "history_size", "must be in [2, 65536]");
    require(std::isfinite(max_future_s) && max_future_s > 0.0, "max_future_s", "must be finite and > 0");
  }
};

/// The estimate at some time: what PlanarFusion::predicted returns.
struct PlanarEstimate {
  double t_s = 0.0;
  PlanarModel::State x = PlanarModel::State::Zero();
  PlanarModel::Covariance P = PlanarModel::Covariance::Identity();
};

/// Odometry + IMU + GPS fusion for a differential-drive vehicle, with late-measurement replay.
class PlanarFusion {
 public:
  using Filter = EKF<PlanarModel>;
  using State = PlanarModel::State;
  using Covariance = PlanarModel::Covariance;

  explicit PlanarFusion(const PlanarFusionParams& params = PlanarFusionParams()) : params_(params) {
    params_.validate();
    PlanarModel model;
    model.accel_noise_mps2 = params_.accel_noise_mps2;
    model.yaw_accel_noise_radps2 = params_.yaw_accel_noise_radps2;
    model.position_diffusion_m2ps = params_.position_diffusion_m2ps;
    model.yaw_diffusion_rad2ps = params_.yaw_diffusion_rad2ps;
    ekf_ = Filter(model);
    gps_.antenna_offset_m = params_.gps_antenna_offset_m;
    ring_.resize(static_cast<std::size_t>(params_.history_size));
  }

  /// Starts (or restarts) the filter at time t_s with state x and covariance P; clears the history.
  void reset(double t_s, const State& x, const Covariance& P) {
    OFFROAD_ASSERT(std::isfinite(t_s), "PlanarFusion::reset needs a finite time");
    ekf_.reset(x, P);
    time_ = t_s;
    head_ = 0;
    count_ = 0;
    Entry base;
    base.t_s = t_s;
    base.is_base = true;
    base.x = ekf_.state();
    base.P = ekf_.covariance();
    push_back(base);
    initialized_ = true;
  }
  bool initialized() const { return initialized_; }

  /// Wheel odometry: forward speed (m/s) and turn rate (rad/s) with their 2×2 covariance.
  UpdateResult add_odometry(double t_s, double v_mps, double omega_radps, const Eigen::Matrix2d& covariance) {
    return add(PlanarSensor::kOdometry, t_s, Eigen::Vector2d(v_mps, omega_radps), covariance);
  }
  /// IMU yaw rate (rad/s) with its variance (rad²/s²).
  UpdateResult add_yaw_rate(double t_s, double omega_radps, double variance) {
    return add(PlanarSensor::kYawRate, t_s, Eigen::Vector2d(omega_radps, 0.0), scalar_covariance(variance));
  }
  /// Heading as ENU yaw (rad, counter-clockwise from east; see yaw_from_compass_heading) with its
  /// variance (rad²). Any angle is accepted: the innovation is wrapped.
  UpdateResult add_heading(double t_s, double yaw_rad, double variance) {
    return add(PlanarSensor::kHeading, t_s, Eigen::Vector2d(yaw_rad, 0.0), scalar_covariance(variance));
  }
  /// GPS antenna position (east, north) in the local ENU frame (metres) with its 2×2 covariance.
  UpdateResult add_gps(double t_s, const Eigen::Vector2d& east_north_m, const Eigen::Matrix2d& covariance) {
    return add(PlanarSensor::kGps, t_s, east_north_m, covariance);
  }
  /// Roll and pitch (rad) from the IMU, passed through to the 3D pose unfiltered. The newest
  /// sample wins; an older or non-finite one is rejected and counted.
  MeasurementStatus add_attitude(double t_s, double roll_rad, double pitch_rad) {
    MeasurementStatus status = MeasurementStatus::kAccepted;
    if (!std::isfinite(t_s) || !std::isfinite(roll_rad) || !std::isfinite(pitch_rad)) {
      status = MeasurementStatus::kRejectedNonFinite;
    } else if (t_s < attitude_time_) {
      status = MeasurementStatus::kRejectedTooOld;
    } else {
      attitude_time_ = t_s;
      roll_ = roll_rad;
      pitch_ = pitch_rad;
    }
    ++counts_[static_cast<std::size_t>(PlanarSensor::kAttitude)][static_cast<std::size_t>(status)];
    return status;
  }

  /// ENU yaw from a compass heading (rad, clockwise from north, as the VN-300 reports it).
  static double yaw_from_compass_heading(double heading_rad) { return wrap_angle(kPi<double> / 2.0 - heading_rad); }

  /// Time of the newest state (the newest measurement fused, or the reset time).
  double time() const { return time_; }
  const State& state() const { return ekf_.state(); }
  const Covariance& covariance() const { return ekf_.covariance(); }
  Pose2d pose() const {
    return {ekf_.state()[PlanarModel::kX], ekf_.state()[PlanarModel::kY], ekf_.state()[PlanarModel::kYaw]};
  }
  /// The estimate extrapolated to t_s (no change to the filter); for t_s <= time() the newest state.
  PlanarEstimate predicted(double t_s) const {
    Filter f = ekf_;
    PlanarEstimate out;
    out.t_s = time_;
    if (std::isfinite(t_s) && t_s > time_ && f.predict(t_s - time_)) out.t_s = t_s;
    out.x = f.state();
    out.P = f.covariance();
    return out;
  }

  double roll() const { return roll_; }
  double pitch() const { return pitch_; }

  /// world_T_base from position, height and roll/pitch/yaw with R = Rz(yaw)·Ry(pitch)·Rx(roll).
  static Eigen::Isometry3d pose3(double x_m, double y_m, double z_m, double roll_rad, double pitch_rad,
                                 double yaw_rad) {
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() =
        (Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch_rad, Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(roll_rad, Eigen::Vector3d::UnitX()))
            .toRotationMatrix();
    pose.translation() = Eigen::Vector3d(x_m, y_m, z_m);
    return pose;
  }
  /// The vehicle base in the world: filtered (x, y, yaw), passed-through roll and pitch, and the
  /// caller's height (the planar filter does not estimate z).
  Eigen::Isometry3d base_pose(double base_z_m = 0.0) const {
    return pose3(ekf_.state()[PlanarModel::kX], ekf_.state()[PlanarModel::kY], base_z_m, roll_, pitch_,
                 ekf_.state()[PlanarModel::kYaw]);
  }
  /// world_T_sensor = world_T_base · base_T_sensor (e.g. the lidar's mounting).
  Eigen::Isometry3d sensor_pose(const Eigen::Isometry3d& base_T_sensor, double base_z_m = 0.0) const {
    return base_pose(base_z_m) * base_T_sensor;
  }

  /// How many measurements of `sensor` ended with `status`. Replays update these counts, so they
  /// equal those of in-order fusion.
  std::uint64_t count(PlanarSensor sensor, MeasurementStatus status) const {
    return counts_[static_cast<std::size_t>(sensor)][static_cast<std::size_t>(status)];
  }
  /// All rejections of all sensors.
  std::uint64_t rejected() const {
    std::uint64_t total = 0;
    for (const auto& per_sensor : counts_) {
      for (std::size_t s = 1; s < per_sensor.size(); ++s) total += per_sensor[s];
    }
    return total;
  }
  /// Measurements re-fused because a late one was inserted before them.
  std::uint64_t replayed() const { return replayed_; }

  /// Entries in the replay history (the reset state counts as one until it is pushed out).
  std::size_t history_size() const { return count_; }
  /// Timestamp of history entry i (0 = oldest).
  double history_time(std::size_t i) const {
    OFFROAD_ASSERT(i < count_, "history index out of range");
    return at(i).t_s;
  }
  const PlanarFusionParams& params() const { return params_; }
  /// The underlying EKF (its counters include every replayed update; count() does not).
  const Filter& filter() const { return ekf_; }

 private:
  struct Entry {
    double t_s = 0.0;
    PlanarSensor sensor = PlanarSensor::kOdometry;
    bool is_base = false;  ///< the reset state: a starting point, never re-fused
    MeasurementStatus status = MeasurementStatus::kAccepted;
    Eigen::Vector2d z = Eigen::Vector2d::Zero();
    Eigen::Matrix2d R = Eigen::Matrix2d::Identity();
    State x = State::Zero();  ///< posterior after this entry
    Covariance P = Covariance::Identity();
  };

  static Eigen::Matrix2d scalar_covariance(double variance) {
    Eigen::Matrix2d R = Eigen::Matrix2d::Identity();
    R(0, 0) = variance;
    return R;
  }

  Entry& at(std::size_t i) { return ring_[(head_ + i) % ring_.size()]; }
  const Entry& at(std::size_t i) const { return ring_[(head_ + i) % ring_.size()]; }

  void drop_oldest() {
    head_ = (head_ + 1) % ring_.size();
    --count_;
  }
  void push_back(const Entry& entry) {
    if (count_ == ring_.size()) drop_oldest();
    at(count_) = entry;
    ++count_;
  }
  /// Inserts at logical index k (entries k.. move up by one); returns the entry's final index.
  std::size_t insert(std::size_t k, const Entry& entry) {
    if (count_ == ring_.size()) {
      drop_oldest();
      --k;  // k >= 1 here: index 0 is never an insertion point (it holds the base state)
    }
    for (std::size_t i = count_; i > k; --i) at(i) = at(i - 1);
    at(k) = entry;
    ++count_;
    return k;
  }

  UpdateResult apply(const Entry& e) {
    switch (e.sensor) {
      case PlanarSensor::kOdometry:
        return ekf_.update(odometry_, e.z, e.R, params_.odometry_gate_chi2);
      case PlanarSensor::kYawRate:
        return ekf_.update(yaw_rate_, e.z.head<1>(), e.R.topLeftCorner<1, 1>(), params_.yaw_rate_gate_chi2);
      case PlanarSensor::kHeading:
        return ekf_.update(heading_, e.z.head<1>(), e.R.topLeftCorner<1, 1>(), params_.heading_gate_chi2);
      case PlanarSensor::kGps:
        return ekf_.update(gps_, e.z, e.R, params_.gps_gate_chi2);
      case PlanarSensor::kAttitude:
        break;
    }
    return UpdateResult{MeasurementStatus::kRejectedNumerical, std::numeric_limits<double>::quiet_NaN()};
  }

  UpdateResult reject(PlanarSensor sensor, MeasurementStatus status) {
    tally(sensor, status);
    return UpdateResult{status, std::numeric_limits<double>::quiet_NaN()};
  }
  void tally(PlanarSensor sensor, MeasurementStatus status) {
    ++counts_[static_cast<std::size_t>(sensor)][static_cast<std::size_t>(status)];
  }
  void untally(PlanarSensor sensor, MeasurementStatus status) {
    --counts_[static_cast<std::size_t>(sensor)][static_cast<std::size_t>(status)];
  }

  UpdateResult add(PlanarSensor sensor, double t_s, const Eigen::Vector2d& z, const Eigen::Matrix2d& R) {
    if (!initialized_) return reject(sensor, MeasurementStatus::kRejectedNotInitialized);
    if (!std::isfinite(t_s) || !z.allFinite() || !R.allFinite()) {
      return reject(sensor, MeasurementStatus::kRejectedNonFinite);
    }
    if (t_s - time_ > params_.max_future_s) return reject(sensor, MeasurementStatus::kRejectedFuture);

    Entry entry;
    entry.t_s = t_s;
    entry.sensor = sensor;
    entry.z = z;
    entry.R = R;

    if (t_s >= time_) {
      // In order: predict (skipped when dt == 0) and update.
      ekf_.predict(t_s - time_);
      time_ = t_s;
      const UpdateResult result = apply(entry);
      entry.status = result.status;
      entry.x = ekf_.state();
      entry.P = ekf_.covariance();
      push_back(entry);
      tally(sensor, result.status);
      return result;
    }

    // Late: find the first entry newer than t_s; the one before it is the state to rewind to.
    std::size_t k = count_;
    while (k > 0 && at(k - 1).t_s > t_s) --k;
    if (k == 0) return reject(sensor, MeasurementStatus::kRejectedTooOld);
    {
      const Entry& base = at(k - 1);
      ekf_.reset(base.x, base.P);
    }
    double cursor = at(k - 1).t_s;
    k = insert(k, entry);

    UpdateResult result;
    for (std::size_t i = k; i < count_; ++i) {
      Entry& e = at(i);
      ekf_.predict(e.t_s - cursor);
      cursor = e.t_s;
      const UpdateResult r = apply(e);
      if (i == k) {
        result = r;
        tally(sensor, r.status);
      } else {
        ++replayed_;
        if (r.status != e.status) {
          untally(e.sensor, e.status);
          tally(e.sensor, r.status);
        }
      }
      e.status = r.status;
      e.x = ekf_.state();
      e.P = ekf_.covariance();
    }
    return result;
  }

  PlanarFusionParams params_;
  Filter ekf_;
  PlanarOdometryMeasurement odometry_;
  PlanarYawRateMeasurement yaw_rate_;
  PlanarHeadingMeasurement heading_;
  PlanarGpsMeasurement gps_;

  std::vector<Entry> ring_;  ///< fixed capacity, allocated in the constructor
  std::size_t head_ = 0;
  std::size_t count_ = 0;
  double time_ = 0.0;
  bool initialized_ = false;

  double roll_ = 0.0;
  double pitch_ = 0.0;
  double attitude_time_ = -std::numeric_limits<double>::infinity();

  std::array<std::array<std::uint64_t, kMeasurementStatusCount>, kPlanarSensorCount> counts_{};
  std::uint64_t replayed_ = 0;
};

}  // namespace offroad
