// C++ reference of the Python part "estimation" (tests/python/test_estimation.py): replays the
// pytest's input through PlanarFusion, OdometryFrame and LocalEnuFrame with the same calls the
// bindings make, and writes what they returned as float64 .npy files for a bit-for-bit compare.
//
//   offroad_pyref_estimation fusion <rows.npy> <steps.npy> <extras.npy> <12 PlanarFusionParams>
//   offroad_pyref_estimation enu <lat_lon_height.npy> <enu_ecef.npy> <frame.npy> <lat0> <lon0> <h0>
//
// rows.npy is (M, 8): [code, t_s, a, b, c00, c01, c10, c11] with code = int(PlanarSensor), or 5 =
// reset(t_s, x = (a, b, c00, c01, c10), P = c11 * I). steps.npy gets one row of kStepColumns per
// input row, laid out as step_row() says; the pytest builds the same rows from Python.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "offroad/estimation/odometry_frame.hpp"
#include "offroad/estimation/planar_fusion.hpp"
#include "pyref_npy.hpp"

namespace {

using offroad::MeasurementStatus;
using offroad::PlanarFusion;
using offroad::PlanarSensor;

/// A 2-D float64 table, row-major.
struct Table {
  std::size_t rows = 0;
  std::size_t cols = 0;
  std::vector<double> data;
};

/// Reads a version-1 .npy of '<f8', C order, 2-D (what numpy.save writes for such an array).
Table read_npy(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (bytes.size() < 10 || bytes.compare(0, 6, "\x93NUMPY") != 0 || bytes[6] != 1) {
    throw std::runtime_error(path + ": not a version-1 .npy file");
  }
  const std::size_t header_len =
      static_cast<unsigned char>(bytes[8]) | (static_cast<std::size_t>(static_cast<unsigned char>(bytes[9])) << 8);
  const std::string header = bytes.substr(10, header_len);
  if (header.find("'<f8'") == std::string::npos || header.find("'fortran_order': False") == std::string::npos) {
    throw std::runtime_error(path + ": expected a C-ordered float64 array, header " + header);
  }
  Table t;
  const std::size_t open = header.find('(');
  char* end = nullptr;
  t.rows = std::strtoul(header.c_str() + open + 1, &end, 10);
  t.cols = std::strtoul(end + 1, nullptr, 10);
  t.data.resize(t.rows * t.cols);
  const std::size_t offset = 10 + header_len;
  if (bytes.size() != offset + t.data.size() * sizeof(double)) throw std::runtime_error(path + ": truncated data");
  std::copy(bytes.begin() + static_cast<std::ptrdiff_t>(offset), bytes.end(), reinterpret_cast<char*>(t.data.data()));
  return t;
}

void write_npy(const std::string& path, const Table& t) {
  offroad::pyref::write_npy_float64(path, t.data.data(), t.rows, t.cols);
}

offroad::PlanarFusionParams params_from(char** argv) {
  offroad::PlanarFusionParams p;
  auto number = [&](int i) { return std::strtod(argv[i], nullptr); };
  p.accel_noise_mps2 = number(0);
  p.yaw_accel_noise_radps2 = number(1);
  p.position_diffusion_m2ps = number(2);
  p.yaw_diffusion_rad2ps = number(3);
  p.gps_antenna_offset_m = Eigen::Vector2d(number(4), number(5));
  p.odometry_gate_chi2 = number(6);
  p.yaw_rate_gate_chi2 = number(7);
  p.heading_gate_chi2 = number(8);
  p.gps_gate_chi2 = number(9);
  p.history_size = std::atoi(argv[10]);
  p.max_future_s = number(11);
  return p;
}

constexpr int kResetCode = 5;
constexpr std::size_t kStepColumns = 130;

/// One input row through the call its code names; returns (status, nis), status -1 for a reset.
std::pair<double, double> apply_row(PlanarFusion& f, const double* r) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const int code = static_cast<int>(r[0]);
  if (code == kResetCode) {
    PlanarFusion::State x;
    x << r[2], r[3], r[4], r[5], r[6];
    f.reset(r[1], x, r[7] * PlanarFusion::Covariance::Identity());
    return {-1.0, nan};
  }
  Eigen::Matrix2d R;
  R << r[4], r[5], r[6], r[7];
  offroad::UpdateResult u;
  switch (static_cast<PlanarSensor>(code)) {
    case PlanarSensor::kOdometry:
      u = f.add_odometry(r[1], r[2], r[3], R);
      break;
    case PlanarSensor::kYawRate:
      u = f.add_yaw_rate(r[1], r[2], r[4]);
      break;
    case PlanarSensor::kHeading:
      u = f.add_heading(r[1], r[2], r[4]);
      break;
    case PlanarSensor::kGps:
      u = f.add_gps(r[1], Eigen::Vector2d(r[2], r[3]), R);
      break;
    case PlanarSensor::kAttitude:
      return {static_cast<double>(f.add_attitude(r[1], r[2], r[3])), nan};
  }
  return {static_cast<double>(u.status), u.nis};
}

template <typename Derived>
void append(std::vector<double>& out, const Eigen::MatrixBase<Derived>& m) {
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    for (Eigen::Index j = 0; j < m.cols(); ++j) out.push_back(m(i, j));
  }
}

/// The state after one row: time, state, covariance, status, nis, roll, pitch, rejected,
/// replayed, history size, EKF predictions and skips, predicted(time + 0.05) (t, x, P), the
/// OdometryFrame's local pose and world_from_local, base_pose(0.7), initialized, anchored, counts.
void step_row(const PlanarFusion& f, offroad::OdometryFrame& frame, double row_t, std::pair<double, double> outcome,
              std::vector<double>& out) {
  out.push_back(f.time());
  append(out, f.state());
  append(out, f.covariance());
  out.insert(out.end(), {outcome.first, outcome.second, f.roll(), f.pitch(), static_cast<double>(f.rejected()),
                         static_cast<double>(f.replayed()), static_cast<double>(f.history_size()),
                         static_cast<double>(f.filter().counters().predictions),
                         static_cast<double>(f.filter().counters().predictions_skipped)});
  const offroad::PlanarEstimate ahead = f.predicted(f.time() + 0.05);
  out.push_back(ahead.t_s);
  append(out, ahead.x);
  append(out, ahead.P);
  // The frame sees the estimate stamped with the row's time when that is older (a late
  // measurement), so its "older than the frame" branch runs too.
  offroad::PlanarEstimate now = f.predicted(f.time());
  if (std::isfinite(row_t)) now.t_s = std::min(row_t, f.time());
  const offroad::Pose2d local = frame.update(now);
  const offroad::Pose2d& wfl = frame.world_from_local();
  out.insert(out.end(), {local.x, local.y, local.yaw, wfl.x, wfl.y, wfl.yaw});
  append(out, f.base_pose(0.7).matrix());
  out.push_back(f.initialized() ? 1.0 : 0.0);
  out.push_back(frame.anchored() ? 1.0 : 0.0);
  for (int s = 0; s < offroad::kPlanarSensorCount; ++s) {
    for (int k = 0; k < offroad::kMeasurementStatusCount; ++k) {
      out.push_back(static_cast<double>(f.count(static_cast<PlanarSensor>(s), static_cast<MeasurementStatus>(k))));
    }
  }
}

/// After the replay: sensor_pose, pose3, yaw_from_compass_heading, the EKF's update counts, the
/// history's size and times.
Table extras(const PlanarFusion& f) {
  Table t;
  const Eigen::Isometry3d mount = PlanarFusion::pose3(0.4, -0.1, 1.2, 0.01, -0.02, 0.03);
  append(t.data, f.sensor_pose(mount, 0.3).matrix());
  append(t.data, mount.matrix());
  for (double heading : {0.3, -2.0, 3.5, 7.0}) t.data.push_back(PlanarFusion::yaw_from_compass_heading(heading));
  for (std::uint64_t n : f.filter().counters().updates) t.data.push_back(static_cast<double>(n));
  t.data.push_back(static_cast<double>(f.history_size()));
  for (std::size_t i = 0; i < f.history_size(); ++i) t.data.push_back(f.history_time(i));
  t.rows = 1;
  t.cols = t.data.size();
  return t;
}

int run_fusion(char** argv) {
  const Table rows = read_npy(argv[0]);
  PlanarFusion fusion(params_from(argv + 3));
  offroad::OdometryFrame frame;
  Table steps;
  steps.rows = rows.rows;
  steps.cols = kStepColumns;
  steps.data.reserve(rows.rows * kStepColumns);
  for (std::size_t i = 0; i < rows.rows; ++i) {
    const double* r = rows.data.data() + i * rows.cols;
    step_row(fusion, frame, r[1], apply_row(fusion, r), steps.data);
  }
  if (steps.data.size() != rows.rows * kStepColumns) throw std::logic_error("step row width");
  write_npy(argv[1], steps);
  write_npy(argv[2], extras(fusion));
  return 0;
}

int run_enu(char** argv) {
  const Table points = read_npy(argv[0]);
  const offroad::LocalEnuFrame enu(std::strtod(argv[3], nullptr), std::strtod(argv[4], nullptr),
                                   std::strtod(argv[5], nullptr));
  Table out;
  out.rows = points.rows;
  out.cols = 6;
  for (std::size_t i = 0; i < points.rows; ++i) {
    const double* p = points.data.data() + i * points.cols;
    append(out.data, enu.to_enu(p[0], p[1], p[2]));
    append(out.data, offroad::LocalEnuFrame::geodetic_to_ecef(p[0], p[1], p[2]));
  }
  write_npy(argv[1], out);
  Table frame;
  append(frame.data, enu.origin_ecef());
  append(frame.data, enu.ecef_to_enu());
  frame.rows = 1;
  frame.cols = frame.data.size();
  write_npy(argv[2], frame);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const std::string mode = argc > 1 ? argv[1] : "";
    if (mode == "fusion" && argc == 17) return run_fusion(argv + 2);
    if (mode == "enu" && argc == 8) return run_enu(argv + 2);
    std::fprintf(stderr,
                 "usage: offroad_pyref_estimation fusion <rows.npy> <steps.npy> <extras.npy> <12 params>\n"
                 "       offroad_pyref_estimation enu <lat_lon_height.npy> <out.npy> <frame.npy> <lat0> <lon0> <h0>\n");
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "offroad_pyref_estimation: %s\n", e.what());
    return 1;
  }
}
