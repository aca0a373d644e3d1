// Part "estimation" of the Python module (python/CMakeLists.txt): PlanarFusion (the pose EKF over
// wheel odometry, IMU yaw rate and attitude, heading and GPS), its params, statuses and counters;
// LocalEnuFrame (GPS latitude/longitude to the local metres PlanarFusion takes); OdometryFrame.
//
// States and covariances cross as float64 numpy copies (small_matrix.hpp). Every call that
// predicts or fuses releases the GIL once its arguments are converted.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <Eigen/Core>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>

#include "numpy_interop.hpp"
#include "offroad/core/error.hpp"
#include "offroad/estimation/odometry_frame.hpp"
#include "offroad/estimation/planar_fusion.hpp"
#include "params_class.hpp"
#include "small_matrix.hpp"

namespace offroad::python {

namespace {

/// Columns of a PlanarFusion.add_batch row: sensor code, time, two values, a row-major 2 x 2
/// covariance (a variance alone in c00 for the scalar sensors).
constexpr py::ssize_t kBatchColumns = 8;

void bind_status_types(py::module_& m) {
  py::enum_<MeasurementStatus>(m, "MeasurementStatus",
                               "Outcome of one measurement; everything but kAccepted leaves the estimate untouched.")
      .value("kAccepted", MeasurementStatus::kAccepted)
      .value("kRejectedGate", MeasurementStatus::kRejectedGate, "NIS above the chi-square gate (an outlier)")
      .value("kRejectedNonFinite", MeasurementStatus::kRejectedNonFinite, "NaN/Inf in value, covariance or time")
      .value("kRejectedNumerical", MeasurementStatus::kRejectedNumerical, "covariance not PSD, or overflow")
      .value("kRejectedTooOld", MeasurementStatus::kRejectedTooOld, "older than the replay history")
      .value("kRejectedFuture", MeasurementStatus::kRejectedFuture, "more than max_future_s ahead")
      .value("kRejectedNotInitialized", MeasurementStatus::kRejectedNotInitialized, "arrived before reset()");
  py::enum_<PlanarSensor>(m, "PlanarSensor", "The inputs PlanarFusion counts separately (also add_batch's codes).")
      .value("kOdometry", PlanarSensor::kOdometry)
      .value("kYawRate", PlanarSensor::kYawRate)
      .value("kHeading", PlanarSensor::kHeading)
      .value("kGps", PlanarSensor::kGps)
      .value("kAttitude", PlanarSensor::kAttitude);
  py::class_<UpdateResult>(m, "UpdateResult", "Result of one PlanarFusion measurement.")
      .def_readonly("status", &UpdateResult::status, "MeasurementStatus")
      .def_readonly("nis", &UpdateResult::nis, "normalised innovation squared (NaN when not computed)")
      .def("accepted", &UpdateResult::accepted, "status == kAccepted")
      .def("__repr__", [](const py::object& s) { return fields_repr(s); });
  py::class_<EkfCounters>(m, "EkfCounters", "Operation counts of the EKF under a PlanarFusion (replays included).")
      .def_readonly("predictions", &EkfCounters::predictions, "predictions integrated")
      .def_readonly("predictions_skipped", &EkfCounters::predictions_skipped,
                    "predictions not integrated (dt <= 0, non-finite)")
      .def_property_readonly(
          "updates",
          [](const EkfCounters& c) {
            py::array_t<std::uint64_t> out(static_cast<py::ssize_t>(c.updates.size()));
            for (std::size_t i = 0; i < c.updates.size(); ++i) out.mutable_data()[i] = c.updates[i];
            return out;
          },
          "update outcomes, uint64 (7,), indexed by int(MeasurementStatus)")
      .def("count", &EkfCounters::count, py::arg("status"))
      .def("rejected", &EkfCounters::rejected, "all updates not accepted")
      .def("__repr__", [](const py::object& s) { return fields_repr(s); });
}

void bind_params(py::module_& m) {
  params_class<PlanarFusionParams>(m, "PlanarFusionParams", "Settings of PlanarFusion; checked when it is built.")
      .def_readwrite("accel_noise_mps2", &PlanarFusionParams::accel_noise_mps2,
                     "std dev of the longitudinal acceleration (m/s^2), finite >= 0")
      .def_readwrite("yaw_accel_noise_radps2", &PlanarFusionParams::yaw_accel_noise_radps2,
                     "std dev of the yaw acceleration (rad/s^2), finite >= 0")
      .def_readwrite("position_diffusion_m2ps", &PlanarFusionParams::position_diffusion_m2ps,
                     "wheel-slip variance added per second to x and y (m^2/s), finite >= 0")
      .def_readwrite("yaw_diffusion_rad2ps", &PlanarFusionParams::yaw_diffusion_rad2ps,
                     "wheel-slip variance added per second to yaw (rad^2/s), finite >= 0")
      .def_property(
          "gps_antenna_offset_m", [](const PlanarFusionParams& p) { return to_numpy(p.gps_antenna_offset_m); },
          [](PlanarFusionParams& p, const py::object& v) {
            p.gps_antenna_offset_m = checked_matrix<2, 1>(v, "gps_antenna_offset_m");
          },
          "GPS antenna in the base frame (x forward, y left), metres: a float64 (2,) copy; assign a whole pair")
      .def_readwrite("odometry_gate_chi2", &PlanarFusionParams::odometry_gate_chi2,
                     "NIS gate of odometry (2 dof), > 0; inf = never gate")
      .def_readwrite("yaw_rate_gate_chi2", &PlanarFusionParams::yaw_rate_gate_chi2,
                     "NIS gate of the IMU yaw rate (1 dof), > 0; inf = never gate")
      .def_readwrite("heading_gate_chi2", &PlanarFusionParams::heading_gate_chi2,
                     "NIS gate of the heading (1 dof), > 0; inf = never gate")
      .def_readwrite("gps_gate_chi2", &PlanarFusionParams::gps_gate_chi2,
                     "NIS gate of GPS positions (2 dof), > 0; inf = never gate")
      .def_readwrite("history_size", &PlanarFusionParams::history_size,
                     "measurements kept for replaying late ones, in [2, 65536]")
      .def_readwrite("max_future_s", &PlanarFusionParams::max_future_s,
                     "a measurement this far (s) ahead of the newest state is rejected, finite > 0");
}

void bind_estimate(py::module_& m) {
  py::class_<PlanarEstimate>(m, "PlanarEstimate",
                             "The estimate at a time: t_s (s), x = (x, y, yaw, v, omega) and its 5 x 5 covariance P.")
      .def(py::init([](double t_s, const py::object& x, const py::object& P) {
             PlanarEstimate e;
             e.t_s = t_s;
             if (!x.is_none()) e.x = checked_matrix<5, 1>(x, "x");
             if (!P.is_none()) e.P = checked_matrix<5, 5>(P, "P");
             return e;
           }),
           py::arg("t_s") = 0.0, py::arg("x") = py::none(), py::arg("P") = py::none(),
           "x defaults to zeros, P to the identity")
      .def_readwrite("t_s", &PlanarEstimate::t_s, "time (s)")
      .def_property(
          "x", [](const PlanarEstimate& e) { return to_numpy(e.x); },
          [](PlanarEstimate& e, const py::object& v) { e.x = checked_matrix<5, 1>(v, "x"); },
          "state (x m, y m, yaw rad, v m/s, omega rad/s): a float64 (5,) copy")
      .def_property(
          "P", [](const PlanarEstimate& e) { return to_numpy(e.P); },
          [](PlanarEstimate& e, const py::object& v) { e.P = checked_matrix<5, 5>(v, "P"); },
          "covariance of x: a float64 (5, 5) copy")
      .def("__repr__", [](const py::object& s) { return fields_repr(s); });
}

void bind_fusion_inputs(py::class_<PlanarFusion>& cls) {
  cls.def(
      "reset",
      [](PlanarFusion& self, double t_s, const py::object& x, const py::object& P) {
        const PlanarFusion::State state = checked_matrix<5, 1>(x, "x");
        const PlanarFusion::Covariance covariance = checked_matrix<5, 5>(P, "P");
        // The C++ call asserts these (compiled out in Release): refuse them here instead.
        require(std::isfinite(t_s), "t_s", "must be finite");
        require(state.allFinite(), "x", "must be finite");
        require(covariance.allFinite(), "P", "must be finite");
        py::gil_scoped_release release;
        self.reset(t_s, state, covariance);
      },
      py::arg("t_s"), py::arg("x"), py::arg("P"),
      "Starts (or restarts) at time t_s (s) with state x (5,) = (x, y, yaw, v, omega) and covariance P (5, 5); "
      "clears the history.");
  cls.def(
      "add_odometry",
      [](PlanarFusion& self, double t_s, double v_mps, double omega_radps, const py::object& covariance) {
        const Eigen::Matrix2d R = checked_matrix<2, 2>(covariance, "covariance");
        py::gil_scoped_release release;
        return self.add_odometry(t_s, v_mps, omega_radps, R);
      },
      py::arg("t_s"), py::arg("v_mps"), py::arg("omega_radps"), py::arg("covariance"),
      "Wheel odometry at t_s (s): speed (m/s), turn rate (rad/s), their (2, 2) covariance. -> UpdateResult");
  cls.def("add_yaw_rate", &PlanarFusion::add_yaw_rate, py::arg("t_s"), py::arg("omega_radps"), py::arg("variance"),
          py::call_guard<py::gil_scoped_release>(), "IMU yaw rate (rad/s) with its variance (rad^2/s^2).");
  cls.def("add_heading", &PlanarFusion::add_heading, py::arg("t_s"), py::arg("yaw_rad"), py::arg("variance"),
          py::call_guard<py::gil_scoped_release>(),
          "Heading as ENU yaw (rad, CCW from east; see yaw_from_compass_heading) with its variance (rad^2).");
  cls.def(
      "add_gps",
      [](PlanarFusion& self, double t_s, const py::object& east_north_m, const py::object& covariance) {
        const Eigen::Vector2d z = checked_matrix<2, 1>(east_north_m, "east_north_m");
        const Eigen::Matrix2d R = checked_matrix<2, 2>(covariance, "covariance");
        py::gil_scoped_release release;
        return self.add_gps(t_s, z, R);
      },
      py::arg("t_s"), py::arg("east_north_m"), py::arg("covariance"),
      "GPS antenna position (east, north) (2,) in the local ENU frame (m; LocalEnuFrame.to_enu) with its (2, 2) "
      "covariance (m^2).");
  cls.def("add_attitude", &PlanarFusion::add_attitude, py::arg("t_s"), py::arg("roll_rad"), py::arg("pitch_rad"),
          py::call_guard<py::gil_scoped_release>(),
          "IMU roll and pitch (rad), passed through unfiltered; newest wins. -> MeasurementStatus");
  cls.def_static("yaw_from_compass_heading", &PlanarFusion::yaw_from_compass_heading, py::arg("heading_rad"),
                 "ENU yaw from a compass heading (rad, clockwise from north)");
}

void bind_fusion_state(py::class_<PlanarFusion>& cls) {
  cls.def("initialized", &PlanarFusion::initialized, "reset() has been called")
      .def("time", &PlanarFusion::time, "time (s) of the newest state")
      .def(
          "state", [](const PlanarFusion& f) { return to_numpy(f.state()); },
          "(x m, y m, yaw rad, v m/s, omega rad/s): a float64 (5,) copy")
      .def(
          "covariance", [](const PlanarFusion& f) { return to_numpy(f.covariance()); },
          "covariance of state(): a float64 (5, 5) copy")
      .def("pose", &PlanarFusion::pose, "Pose2(x, y, yaw) of the newest state")
      .def(
          "predicted",
          [](const PlanarFusion& f, double t_s) {
            py::gil_scoped_release release;
            return f.predicted(t_s);
          },
          py::arg("t_s"), "PlanarEstimate extrapolated to t_s (s), filter unchanged; the newest for t_s <= time()")
      .def("roll", &PlanarFusion::roll, "last accepted roll (rad)")
      .def("pitch", &PlanarFusion::pitch, "last accepted pitch (rad)")
      .def_static(
          "pose3",
          [](double x_m, double y_m, double z_m, double roll_rad, double pitch_rad, double yaw_rad) {
            return to_numpy(PlanarFusion::pose3(x_m, y_m, z_m, roll_rad, pitch_rad, yaw_rad).matrix());
          },
          py::arg("x_m"), py::arg("y_m"), py::arg("z_m"), py::arg("roll_rad"), py::arg("pitch_rad"), py::arg("yaw_rad"),
          "4 x 4 float64 world_T_base, R = Rz(yaw) Ry(pitch) Rx(roll)")
      .def(
          "base_pose", [](const PlanarFusion& f, double base_z_m) { return to_numpy(f.base_pose(base_z_m).matrix()); },
          py::arg("base_z_m") = 0.0, "4 x 4 float64 world_T_base: filtered x, y, yaw, passed-through roll, pitch")
      .def(
          "sensor_pose",
          [](const PlanarFusion& f, const py::array& base_T_sensor, double base_z_m) {
            const Eigen::Isometry3d t = checked_pose<double>(base_T_sensor, "base_T_sensor");
            return to_numpy(f.sensor_pose(t, base_z_m).matrix());
          },
          py::arg("base_T_sensor"), py::arg("base_z_m") = 0.0, "4 x 4 float64 world_T_base . base_T_sensor")
      .def("params", &PlanarFusion::params, py::return_value_policy::copy, "a copy of the PlanarFusionParams");
}

void bind_fusion_counters(py::class_<PlanarFusion>& cls) {
  cls.def("count", &PlanarFusion::count, py::arg("sensor"), py::arg("status"),
          "measurements of `sensor` that ended with `status` (equal to in-order fusion's)")
      .def(
          "counts",
          [](const PlanarFusion& f) {
            py::array_t<std::uint64_t> out({py::ssize_t{kPlanarSensorCount}, py::ssize_t{kMeasurementStatusCount}});
            for (int s = 0; s < kPlanarSensorCount; ++s) {
              for (int k = 0; k < kMeasurementStatusCount; ++k) {
                out.mutable_at(s, k) = f.count(static_cast<PlanarSensor>(s), static_cast<MeasurementStatus>(k));
              }
            }
            return out;
          },
          "every count(): uint64 (5, 7), [int(PlanarSensor), int(MeasurementStatus)]")
      .def("rejected", &PlanarFusion::rejected, "all rejections of all sensors")
      .def("replayed", &PlanarFusion::replayed, "measurements re-fused because a late one came before them")
      .def("history_size", &PlanarFusion::history_size, "entries in the replay history")
      .def(
          "history_time",
          [](const PlanarFusion& f, std::size_t i) {
            if (i >= f.history_size()) {
              throw py::index_error("i: history index " + std::to_string(i) +
                                    " out of range (history_size() = " + std::to_string(f.history_size()) + ")");
            }
            return f.history_time(i);
          },
          py::arg("i"), "timestamp (s) of history entry i (0 = oldest)")
      .def(
          "filter_counters", [](const PlanarFusion& f) { return f.filter().counters(); },
          "EkfCounters of the underlying EKF (filter().counters() in C++; replays included)");
}

/// One add_batch row through the matching add_* call (the row layout of kBatchColumns).
UpdateResult add_row(PlanarFusion& fusion, const double* r) {
  Eigen::Matrix2d R;
  R << r[4], r[5], r[6], r[7];
  switch (static_cast<PlanarSensor>(static_cast<int>(r[0]))) {
    case PlanarSensor::kOdometry:
      return fusion.add_odometry(r[1], r[2], r[3], R);
    case PlanarSensor::kYawRate:
      return fusion.add_yaw_rate(r[1], r[2], r[4]);
    case PlanarSensor::kHeading:
      return fusion.add_heading(r[1], r[2], r[4]);
    case PlanarSensor::kGps:
      return fusion.add_gps(r[1], Eigen::Vector2d(r[2], r[3]), R);
    case PlanarSensor::kAttitude:
      break;
  }
  return UpdateResult{fusion.add_attitude(r[1], r[2], r[3]), std::numeric_limits<double>::quiet_NaN()};
}

/// Checks add_batch's rows: float64 (M, 8) C-contiguous, column 0 a PlanarSensor code.
const double* checked_batch_rows(const py::array& rows) {
  require_dtype<double>(rows, "rows");
  if (rows.ndim() != 2 || rows.shape(1) != kBatchColumns) {
    throw py::value_error("rows: expected shape (M, 8) [sensor, t_s, a, b, c00, c01, c10, c11], got " +
                          shape_text(rows));
  }
  require_c_contiguous(rows, "rows");
  const auto* data = static_cast<const double*>(rows.data());
  for (py::ssize_t i = 0; i < rows.shape(0); ++i) {
    const double code = data[i * kBatchColumns];
    if (!(code >= 0.0 && code < kPlanarSensorCount && code == std::floor(code))) {
      throw py::value_error("rows: column 0 (sensor) of row " + std::to_string(i) + " is " +
                            py::repr(py::float_(code)).cast<std::string>() + ", not a PlanarSensor code 0-4");
    }
  }
  return data;
}

py::tuple add_batch(PlanarFusion& fusion, const py::array& rows, bool record) {
  const double* data = checked_batch_rows(rows);
  const py::ssize_t n = rows.shape(0);
  py::array_t<std::uint8_t> status(n);
  py::array_t<double> nis(n);
  py::object states = py::none(), covariances = py::none();
  double* state_out = nullptr;
  double* covariance_out = nullptr;
  if (record) {
    py::array_t<double> s({n, py::ssize_t{5}}), c({n, py::ssize_t{5}, py::ssize_t{5}});
    state_out = s.mutable_data();
    covariance_out = c.mutable_data();
    states = s;
    covariances = c;
  }
  std::uint8_t* status_out = status.mutable_data();
  double* nis_out = nis.mutable_data();
  {
    // Only raw buffers allocated above are written while the GIL is released.
    py::gil_scoped_release release;
    for (py::ssize_t i = 0; i < n; ++i) {
      const UpdateResult r = add_row(fusion, data + i * kBatchColumns);
      status_out[i] = static_cast<std::uint8_t>(r.status);
      nis_out[i] = r.nis;
      if (!record) continue;
      for (int a = 0; a < 5; ++a) {
        state_out[i * 5 + a] = fusion.state()[a];
        for (int b = 0; b < 5; ++b) covariance_out[(i * 5 + a) * 5 + b] = fusion.covariance()(a, b);
      }
    }
  }
  return py::make_tuple(status, nis, states, covariances);
}

void bind_fusion(py::module_& m) {
  py::class_<PlanarFusion> cls(
      m, "PlanarFusion",
      "Odometry + IMU + GPS fusion for a differential-drive vehicle over (x, y, yaw, v, omega), with late-"
      "measurement replay. Bad inputs (NaN, too old, too far ahead, before reset) are rejected and counted. "
      "Not thread-safe: the GIL is released while it fuses, so share one between threads only under a lock.");
  cls.def(py::init<const PlanarFusionParams&>(), py::arg_v("params", PlanarFusionParams(), "PlanarFusionParams()"),
          "Raises InvalidParameter naming the bad field of params.");
  bind_fusion_inputs(cls);
  bind_fusion_state(cls);
  bind_fusion_counters(cls);
  cls.def("add_batch", &add_batch, py::arg("rows"), py::arg("record") = false,
          "Feeds rows (float64 (M, 8), C order) in order, one add_* call each, GIL released once. Row: "
          "[int(PlanarSensor), t_s, a, b, c00, c01, c10, c11]: odometry a=v_mps b=omega_radps, covariance "
          "[[c00, c01], [c10, c11]]; yaw rate a=omega_radps, variance c00; heading a=yaw_rad, variance c00; GPS "
          "a=east b=north (m), covariance; attitude a=roll_rad b=pitch_rad. Returns (status uint8 (M,) of "
          "int(MeasurementStatus), nis float64 (M,) (NaN for attitude), states (M, 5), covariances (M, 5, 5)) "
          "after each row; the last two are None unless record=True.");
}

void bind_enu_frame(py::module_& m) {
  py::class_<LocalEnuFrame> cls(m, "LocalEnuFrame",
                                "A local east-north-up frame on WGS-84 tangent at a reference point: GPS fixes to "
                                "the metres PlanarFusion.add_gps takes (x east, y north, z up).");
  cls.attr("kSemiMajorAxis_m") = LocalEnuFrame::kSemiMajorAxis_m;
  cls.attr("kFlattening") = LocalEnuFrame::kFlattening;
  cls.attr("kEccentricitySquared") = LocalEnuFrame::kEccentricitySquared;
  cls.def(py::init<double, double, double>(), py::arg("lat0_deg"), py::arg("lon0_deg"), py::arg("height0_m"),
          "Reference point: latitude, longitude (degrees), ellipsoidal height (m); InvalidParameter if out of range")
      .def_static(
          "geodetic_to_ecef",
          [](double lat_deg, double lon_deg, double height_m) {
            return to_numpy(LocalEnuFrame::geodetic_to_ecef(lat_deg, lon_deg, height_m));
          },
          py::arg("lat_deg"), py::arg("lon_deg"), py::arg("height_m"), "ECEF (m), float64 (3,)")
      .def(
          "to_enu",
          [](const LocalEnuFrame& f, double lat_deg, double lon_deg, double height_m) {
            return to_numpy(f.to_enu(lat_deg, lon_deg, height_m));
          },
          py::arg("lat_deg"), py::arg("lon_deg"), py::arg("height_m"), "(east, north, up) in metres, float64 (3,)")
      .def(
          "to_enu_array",
          [](const LocalEnuFrame& f, const py::array& lat_lon_height) {
            require_dtype<double>(lat_lon_height, "lat_lon_height");
            if (lat_lon_height.ndim() != 2 || lat_lon_height.shape(1) != 3) {
              throw py::value_error("lat_lon_height: expected shape (M, 3), got " + shape_text(lat_lon_height));
            }
            require_c_contiguous(lat_lon_height, "lat_lon_height");
            const auto* in = static_cast<const double*>(lat_lon_height.data());
            const py::ssize_t n = lat_lon_height.shape(0);
            py::array_t<double> out({n, py::ssize_t{3}});
            double* o = out.mutable_data();
            {
              py::gil_scoped_release release;
              for (py::ssize_t i = 0; i < 3 * n; i += 3) {
                const Eigen::Vector3d e = f.to_enu(in[i], in[i + 1], in[i + 2]);
                o[i] = e.x();
                o[i + 1] = e.y();
                o[i + 2] = e.z();
              }
            }
            return out;
          },
          py::arg("lat_lon_height"), "to_enu of each row of a float64 (M, 3) [lat_deg, lon_deg, height_m] -> (M, 3)")
      .def(
          "origin_ecef", [](const LocalEnuFrame& f) { return to_numpy(f.origin_ecef()); },
          "ECEF (m) of the reference point, float64 (3,)")
      .def(
          "ecef_to_enu", [](const LocalEnuFrame& f) { return to_numpy(f.ecef_to_enu()); },
          "float64 (3, 3): rows are the east, north and up unit vectors in ECEF");
}

void bind_odometry_frame(py::module_& m) {
  py::class_<OdometryFrame>(m, "OdometryFrame",
                            "A smooth local frame (REP-105's odom) beside the fused world estimate: its speed and "
                            "yaw rate integrated, so it never jumps; world_from_local absorbs every GPS correction.")
      .def(py::init<>())
      .def("reset", &OdometryFrame::reset, "forget the frame: the next update() anchors it on the world estimate")
      .def("anchored", &OdometryFrame::anchored)
      .def("update", &OdometryFrame::update, py::arg("world"),
           "Advances to the PlanarEstimate's time with its speed and yaw rate; returns the local Pose2")
      .def(
          "local", [](const OdometryFrame& f) { return f.local(); }, "the last local Pose2")
      .def("time", &OdometryFrame::time, "time (s) of the last estimate that advanced the frame")
      .def(
          "world_from_local", [](const OdometryFrame& f) { return f.world_from_local(); },
          "Pose2: world pose = compose(world_from_local, local pose)")
      .def(
          "to_local",
          [](const OdometryFrame& f, const py::object& xy) {
            return to_numpy(f.to_local(checked_matrix<2, 1>(xy, "xy")));
          },
          py::arg("xy"), "a world point (2,) in the local frame, float64 (2,)")
      .def(
          "to_world",
          [](const OdometryFrame& f, const py::object& xy) {
            return to_numpy(f.to_world(checked_matrix<2, 1>(xy, "xy")));
          },
          py::arg("xy"), "a local point (2,) in the world frame, float64 (2,)");
}

}  // namespace

void bind_estimation(py::module_& m) {
  bind_status_types(m);
  bind_params(m);
  bind_estimate(m);
  bind_fusion(m);
  bind_enu_frame(m);
  bind_odometry_frame(m);
}

}  // namespace offroad::python
