#pragma once
// The pipeline part's conversions between the pipeline's values and numpy: a snapshot of the
// telemetry that owns its data (PipelineTelemetry's spans and sampler pointer alias the pipeline
// and die at its next call, which a Python caller cannot see), small vectors checked at the
// boundary, and point lists as (K, n) float64 arrays.
//
// Invariants: every array made here is a fresh copy the caller owns; every refusal names the
// argument (TypeError for a non-numeric value, ValueError for a wrong shape).

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <Eigen/Core>
#include <cstring>
#include <optional>
#include <string>
#include <vector>

#include "numpy_interop.hpp"
#include "offroad/compose/pipeline_params.hpp"
#include "offroad/core/pose2.hpp"
#include "offroad/planning/arc_segment_sampler.hpp"

namespace offroad::python {

/// PipelineTelemetry with owned copies of what it points to (Python: PipelineTelemetry).
struct PipelineTelemetrySnapshot {
  Pose2d pose;
  Pose2d world_pose;
  Pose2d world_from_local;
  Eigen::Vector2d local_goal = Eigen::Vector2d::Zero();
  std::optional<ArcSamplerResult> sampler_result;
  bool reference_valid = false;
  double reference_start_s = 0.0;
  std::vector<Pose2d> reference;
  std::vector<Eigen::Vector2d> first_path;
  PipelineSearchStats last_search;
  PipelineStageTimes times;
  PipelineCounters counters;

  explicit PipelineTelemetrySnapshot(const PipelineTelemetry& t)
      : pose(t.pose),
        world_pose(t.world_pose),
        world_from_local(t.world_from_local),
        local_goal(t.local_goal),
        reference_valid(t.reference_valid),
        reference_start_s(t.reference_start_s),
        reference(t.reference.begin(), t.reference.end()),
        first_path(t.first_path.begin(), t.first_path.end()),
        last_search(t.last_search),
        times(t.times),
        counters(t.counters) {
    if (t.sampler_result != nullptr) sampler_result = *t.sampler_result;
  }
};

/// A fresh (rows, cols) float64 array filled by `fill(double* data)`.
template <typename Fill>
py::array_t<double> new_array(py::ssize_t rows, py::ssize_t cols, Fill&& fill) {
  py::array_t<double> out({rows, cols});
  fill(out.mutable_data());
  return out;
}

/// (K, 2) float64 array of x, y, m.
inline py::array_t<double> xy_array(const std::vector<Eigen::Vector2d>& points) {
  return new_array(static_cast<py::ssize_t>(points.size()), 2, [&](double* d) {
    for (const Eigen::Vector2d& p : points) {
      *d++ = p.x();
      *d++ = p.y();
    }
  });
}

/// (K, 3) float64 array of x, y, yaw.
inline py::array_t<double> pose_array(const std::vector<Pose2d>& poses) {
  return new_array(static_cast<py::ssize_t>(poses.size()), 3, [&](double* d) {
    for (const Pose2d& p : poses) {
      *d++ = p.x;
      *d++ = p.y;
      *d++ = p.yaw;
    }
  });
}

/// (2,) float64 array.
inline py::array_t<double> vector2_array(const Eigen::Vector2d& v) {
  py::array_t<double> out(2);
  out.mutable_at(0) = v.x();
  out.mutable_at(1) = v.y();
  return out;
}

/// A 2-vector from any array-like of two real numbers (a tuple, a list, a (2,) array).
inline Eigen::Vector2d checked_vector2(const py::handle& value, const char* name) {
  const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(value);
  if (!a || py::isinstance<py::str>(value)) {
    throw py::type_error(std::string(name) + ": expected two numbers (x, y), got " +
                         py::str(py::type::of(value).attr("__name__")).cast<std::string>());
  }
  if (a.ndim() != 1 || a.shape(0) != 2) {
    throw py::value_error(std::string(name) + ": expected shape (2,), got " + shape_text(a));
  }
  return {a.at(0), a.at(1)};
}

/// The timed poses of a sampler trajectory as (K, 6): t_s, x, y, yaw, v_mps, omega_rps.
inline py::array_t<double> timed_pose_array(const std::vector<TimedPose>& timed) {
  return new_array(static_cast<py::ssize_t>(timed.size()), 6, [&](double* d) {
    for (const TimedPose& q : timed) {
      const double row[6] = {q.t_s, q.pose.x, q.pose.y, q.pose.yaw, q.v_mps, q.omega_rps};
      std::memcpy(d, row, sizeof row);
      d += 6;
    }
  });
}

}  // namespace offroad::python
