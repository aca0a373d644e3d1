// EKF and PlanarFusion step costs, and a robot_localization-style 15-state filter with
// dynamic-size (Eigen::MatrixXd) matrices as the peer reference (written here for the
// comparison, after the structure of robot_localization's FilterBase/Ekf: a 15-state
// 3D omnidirectional kinematic model, partial measurements through a sub-matrix H, an explicit
// inverse of S and the Joseph-form update). The same 15-state model is also run through
// offroad's fixed-size EKF to separate the cost of dimension from that of dynamic allocation.
#include <benchmark/benchmark.h>

#include <Eigen/Dense>
#include <array>
#include <cmath>
#include <random>
#include <vector>

#include "offroad/estimation/ekf.hpp"
#include "offroad/estimation/planar_fusion.hpp"

namespace {

using offroad::PlanarModel;

constexpr double kDt = 0.02;  // 50 Hz odometry

// Pre-generated odometry (v, ω) so the loop does not time a random generator.
std::vector<Eigen::Vector2d> odometry_samples(std::size_t count) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::vector<Eigen::Vector2d> out(count);
  for (auto& z : out) z = Eigen::Vector2d(3.0 + 0.05 * noise(rng), 0.2 + 0.02 * noise(rng));
  return out;
}

void BM_PredictUpdatePlanar5(benchmark::State& state) {
  offroad::EKF<PlanarModel> ekf;
  PlanarModel::State x0;
  x0 << 0, 0, 0.3, 3.0, 0.2;
  ekf.reset(x0, PlanarModel::Covariance::Identity() * 0.1);
  const offroad::PlanarOdometryMeasurement odometry;
  const Eigen::Matrix2d R = Eigen::Vector2d(0.05 * 0.05, 0.02 * 0.02).asDiagonal();
  const auto samples = odometry_samples(1024);
  std::size_t i = 0;
  for (auto _ : state) {
    ekf.predict(kDt);
    auto result = ekf.update(odometry, samples[i++ & 1023u], R);
    benchmark::DoNotOptimize(result);
    benchmark::DoNotOptimize(ekf.state().data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_PredictUpdatePlanar5)->Name("EKF/predict+update/planar5");

// A full PlanarFusion step in order: odometry + IMU yaw rate at 50 Hz (two history entries).
void BM_FusionInOrderStep(benchmark::State& state) {
  offroad::PlanarFusion fusion;
  PlanarModel::State x0;
  x0 << 0, 0, 0.3, 3.0, 0.2;
  fusion.reset(0.0, x0, PlanarModel::Covariance::Identity() * 0.1);
  const Eigen::Matrix2d R = Eigen::Vector2d(0.05 * 0.05, 0.02 * 0.02).asDiagonal();
  const auto samples = odometry_samples(1024);
  std::size_t i = 0;
  double t = 0.0;
  for (auto _ : state) {
    t += kDt;
    const Eigen::Vector2d& z = samples[i++ & 1023u];
    benchmark::DoNotOptimize(fusion.add_odometry(t, z[0], z[1], R));
    benchmark::DoNotOptimize(fusion.add_yaw_rate(t, z[1], 1e-4));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_FusionInOrderStep)->Name("EKF/fusion/odometry+imu");

// A GPS fix arriving 20 history entries late: rewind to the entry before its timestamp, fuse it,
// replay the 20 newer entries. Each iteration first appends one in-order odometry step (so the
// history keeps moving, as on the robot) and then inserts the late fix; the odometry step costs
// about one EKF/predict+update/planar5 and is included in the time.
void BM_Replay20(benchmark::State& state) {
  constexpr std::size_t kLate = 20;
  offroad::PlanarFusionParams params;
  params.gps_gate_chi2 = std::numeric_limits<double>::infinity();
  offroad::PlanarFusion fusion(params);
  PlanarModel::State x0;
  x0 << 0, 0, 0.3, 3.0, 0.2;
  fusion.reset(0.0, x0, PlanarModel::Covariance::Identity() * 0.1);
  const Eigen::Matrix2d R = Eigen::Vector2d(0.05 * 0.05, 0.02 * 0.02).asDiagonal();
  const Eigen::Matrix2d R_gps = 0.09 * Eigen::Matrix2d::Identity();
  const auto samples = odometry_samples(1024);
  std::size_t i = 0;
  double t = 0.0;
  for (int k = 0; k < 200; ++k) {  // fill the history
    t += kDt;
    fusion.add_odometry(t, samples[i & 1023u][0], samples[i & 1023u][1], R);
    ++i;
  }
  const std::uint64_t replayed_before = fusion.replayed();
  for (auto _ : state) {
    t += kDt;
    const Eigen::Vector2d& z = samples[i++ & 1023u];
    fusion.add_odometry(t, z[0], z[1], R);
    const std::size_t n = fusion.history_size();
    // Between entries n-21 and n-20: exactly 20 newer entries to replay.
    const double t_fix = 0.5 * (fusion.history_time(n - kLate - 1) + fusion.history_time(n - kLate));
    const Eigen::Vector2d fix = fusion.state().head<2>();  // close enough: the gate is off anyway
    benchmark::DoNotOptimize(fusion.add_gps(t_fix, fix, R_gps));
  }
  const double per_fix = static_cast<double>(fusion.replayed() - replayed_before) /
                         static_cast<double>(std::max<benchmark::IterationCount>(state.iterations(), 1));
  state.counters["replayed_per_fix"] = per_fix;
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Replay20)->Name("EKF/replay/20");

// ---- the 15-state peer -----------------------------------------------------------------------
// State: x y z roll pitch yaw vx vy vz vroll vpitch vyaw ax ay az (body-frame velocities and
// accelerations, as robot_localization). Position moves by R(rpy) (v dt + a dt²/2).
constexpr int kX = 0, kRoll = 3, kVx = 6, kVroll = 9, kAx = 12;

Eigen::Matrix3d rotation(double roll, double pitch, double yaw) {
  return (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

// Fills the transfer matrix T (x_next = T x) and its Jacobian J, for any 15x15 matrix type.
template <typename Vec, typename Mat>
void transfer_15(const Vec& x, double dt, Mat& T, Mat& J) {
  const double cr = std::cos(x[kRoll]), sr = std::sin(x[kRoll]);
  const double cp = std::cos(x[kRoll + 1]), sp = std::sin(x[kRoll + 1]);
  const double cy = std::cos(x[kRoll + 2]), sy = std::sin(x[kRoll + 2]);
  const Eigen::Matrix3d R = rotation(x[kRoll], x[kRoll + 1], x[kRoll + 2]);
  T.setIdentity();
  T.template block<3, 3>(kX, kVx) = R * dt;
  T.template block<3, 3>(kX, kAx) = R * (0.5 * dt * dt);
  T.template block<3, 3>(kRoll, kVroll) = Eigen::Matrix3d::Identity() * dt;
  T.template block<3, 3>(kVx, kAx) = Eigen::Matrix3d::Identity() * dt;
  J = T;
  // ∂(R d)/∂(roll, pitch, yaw) with d = v dt + a dt²/2 (body frame).
  const Eigen::Vector3d d = x.template segment<3>(kVx) * dt + x.template segment<3>(kAx) * (0.5 * dt * dt);
  Eigen::Matrix3d dRx, dRy, dRz;
  dRx << 0, 0, 0, 0, -sr, -cr, 0, cr, -sr;
  dRy << -sp, 0, cp, 0, 0, 0, -cp, 0, -sp;
  dRz << -sy, -cy, 0, cy, -sy, 0, 0, 0, 0;
  Eigen::Matrix3d Rz, Ry, Rx;
  Rz << cy, -sy, 0, sy, cy, 0, 0, 0, 1;
  Ry << cp, 0, sp, 0, 1, 0, -sp, 0, cp;
  Rx << 1, 0, 0, 0, cr, -sr, 0, sr, cr;
  J.template block<3, 1>(kX, kRoll) = Rz * Ry * dRx * d;
  J.template block<3, 1>(kX, kRoll + 1) = Rz * dRy * Rx * d;
  J.template block<3, 1>(kX, kRoll + 2) = dRz * Ry * Rx * d;
}

// robot_localization-style dynamic-size filter.
struct DynamicEkf15 {
  Eigen::VectorXd x = Eigen::VectorXd::Zero(15);
  Eigen::MatrixXd P = Eigen::MatrixXd::Identity(15, 15) * 1e-2;
  Eigen::MatrixXd Q = Eigen::MatrixXd::Identity(15, 15) * 1e-3;
  Eigen::MatrixXd T = Eigen::MatrixXd::Identity(15, 15);
  Eigen::MatrixXd J = Eigen::MatrixXd::Identity(15, 15);

  void predict(double dt) {
    transfer_15(x, dt, T, J);
    x = T * x;
    for (int i = kRoll; i < kRoll + 3; ++i) x[i] = offroad::wrap_angle(x[i]);
    P = J * P * J.transpose();
    P.noalias() += dt * Q;
  }
  // Partial update of the state components listed in `indices` (built per call, as the ROS node
  // does from each sensor's update vector).
  void update(const std::vector<int>& indices, const Eigen::VectorXd& z, const Eigen::MatrixXd& R) {
    const auto m = static_cast<Eigen::Index>(indices.size());
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(m, 15);
    Eigen::VectorXd h(m);
    for (Eigen::Index i = 0; i < m; ++i) {
      H(i, indices[static_cast<std::size_t>(i)]) = 1.0;
      h[i] = x[indices[static_cast<std::size_t>(i)]];
    }
    const Eigen::MatrixXd PHt = P * H.transpose();
    const Eigen::MatrixXd S = H * PHt + R;
    const Eigen::MatrixXd K = PHt * S.inverse();
    Eigen::VectorXd y = z - h;
    x.noalias() += K * y;
    const Eigen::MatrixXd IKH = Eigen::MatrixXd::Identity(15, 15) - K * H;
    P = IKH * P * IKH.transpose();
    P.noalias() += K * R * K.transpose();
  }
};

void BM_Peer15Dynamic(benchmark::State& state) {
  DynamicEkf15 ekf;
  ekf.x[kVx] = 3.0;
  ekf.x[kVroll + 2] = 0.2;
  const std::vector<int> indices{kVx, kVroll + 2};  // wheel odometry: vx and yaw rate
  const Eigen::MatrixXd R = Eigen::Vector2d(0.05 * 0.05, 0.02 * 0.02).asDiagonal();
  const auto samples = odometry_samples(1024);
  Eigen::VectorXd z(2);
  std::size_t i = 0;
  for (auto _ : state) {
    ekf.predict(kDt);
    z = samples[i++ & 1023u];
    ekf.update(indices, z, R);
    benchmark::DoNotOptimize(ekf.x.data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Peer15Dynamic)->Name("EKF/peer/rl15-dynamic/predict+update");

// The same 15-state model through offroad's fixed-size EKF.
struct Model15 {
  using Scalar = double;
  static constexpr int kStateSize = 15;
  static constexpr int kControlSize = 0;
  static constexpr std::uint32_t kAngleMask = 0b111u << kRoll;
  using State = Eigen::Matrix<double, 15, 1>;
  using Covariance = Eigen::Matrix<double, 15, 15>;
  using Control = Eigen::Matrix<double, 0, 1>;
  State transition(const State& x, const Control&, double dt) const {
    Covariance T, J;
    transfer_15(x, dt, T, J);
    return T * x;
  }
  void transition_jacobian(const State& x, const Control&, double dt, Covariance& J) const {
    Covariance T;
    transfer_15(x, dt, T, J);
  }
  void process_noise(const State&, const Control&, double dt, Covariance& Q) const {
    Q = Covariance::Identity() * (1e-3 * dt);
  }
};
struct Odometry15 {
  static constexpr int kSize = 2;
  Eigen::Vector2d measure(const Model15::State& x) const { return {x[kVx], x[kVroll + 2]}; }
  void measure_jacobian(const Model15::State&, Eigen::Matrix<double, 2, 15>& H) const {
    H.setZero();
    H(0, kVx) = 1.0;
    H(1, kVroll + 2) = 1.0;
  }
};

void BM_Fixed15(benchmark::State& state) {
  offroad::EKF<Model15> ekf;
  Model15::State x0 = Model15::State::Zero();
  x0[kVx] = 3.0;
  x0[kVroll + 2] = 0.2;
  ekf.reset(x0, Model15::Covariance::Identity() * 1e-2);
  const Eigen::Matrix2d R = Eigen::Vector2d(0.05 * 0.05, 0.02 * 0.02).asDiagonal();
  const auto samples = odometry_samples(1024);
  std::size_t i = 0;
  for (auto _ : state) {
    ekf.predict(kDt);
    auto result = ekf.update(Odometry15(), samples[i++ & 1023u], R);
    benchmark::DoNotOptimize(result);
    benchmark::DoNotOptimize(ekf.state().data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Fixed15)->Name("EKF/predict+update/fixed15");

}  // namespace
