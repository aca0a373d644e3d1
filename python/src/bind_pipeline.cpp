// Part "pipeline" of the Python module (python/CMakeLists.txt): the Warthog / VLP-32C preset —
// its parameters (PipelineParams, WarthogVlp32cPipelineParams, the preset's factory and parameter
// files), the closed-loop WarthogVlp32cPipeline, the real-drive replay's
// WarthogVlp32cOpenLoopPipeline, their mapper (WarthogTerrainMapper: TerrainMapper<SlopeLimitedCost>)
// and the hardware numbers.
//
// The nested parameter types (TerrainMapperParams, AStarGridParams, ArcSegmentSamplerParams,
// PlanarFusionParams), the results (AStarResult, ArcSamplerResult), the sampler and the EKF
// (PlanarFusion) are the classes the mapping, planning and estimation parts register; the tracker's
// parameters (control/, which no other part binds) are registered here unless a part already did.
// Every call that maps, plans, samples or fuses releases the GIL after its arguments are checked.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <string>
#include <type_traits>
#include <typeinfo>
#include <vector>

#include "numpy_interop.hpp"
#include "offroad/control/diff_drive_tracker.hpp"
#include "offroad/io/params_reader.hpp"
#include "offroad/presets/warthog_vlp32c/hardware.hpp"
#include "offroad/presets/warthog_vlp32c/open_loop_pipeline.hpp"
#include "offroad/presets/warthog_vlp32c/params_file.hpp"
#include "offroad/presets/warthog_vlp32c/pipeline.hpp"
#include "params_class.hpp"
#include "pipeline_values.hpp"
#include "terrain_mapper_class.hpp"

// TerrainMapper owns a ring of move-only slots, but its implicit copy constructor is declared, so
// pybind11 would instantiate a copy for every returned reference: tell it the truth.
template <>
struct pybind11::detail::is_copy_constructible<offroad::WarthogTerrainMapper> : std::false_type {};

namespace offroad::python {

namespace {

constexpr const char* kNotThreadSafe =
    " Not thread-safe (like a numpy array): the GIL is released while it maps, plans and samples, so share one "
    "between threads only under a lock.";

/// True when some part of the module already registered T (a type is registered once per module).
template <typename T>
bool registered() {
  return py::detail::get_type_info(typeid(T)) != nullptr;
}

/// The repr every result class shares: its class name and every field.
template <typename T>
py::class_<T> value_class(py::module_& m, const char* name, const char* doc) {
  py::class_<T> cls(m, name, doc);
  cls.def("__repr__", [](const py::object& self) { return fields_repr(self); });
  return cls;
}

void bind_enums(py::module_& m) {
  py::enum_<PipelineController>(m, "PipelineController", "What turns the plan into commands.")
      .value("kSampler", PipelineController::kSampler, "arc-segment sampler + iLQR tracking (the paper)")
      .value("kPurePursuit", PipelineController::kPurePursuit, "pure pursuit of the A* path (the paper's baseline)");
  py::enum_<PipelineMapFrame>(m, "PipelineMapFrame", "The frame the map, the path and the reference live in.")
      .value("kOdometry", PipelineMapFrame::kOdometry, "smooth odometry frame (REP-105 odom), the default")
      .value("kWorld", PipelineMapFrame::kWorld, "the EKF's world estimate, jumps included");
  py::enum_<PipelineStatus>(m, "PipelineStatus", "What the last step() did.")
      .value("kNoGoal", PipelineStatus::kNoGoal, "set_goal() was never called: zero command")
      .value("kWaitingForMap", PipelineStatus::kWaitingForMap, "no scan mapped yet or EKF not initialised")
      .value("kDriving", PipelineStatus::kDriving, "following a trajectory at the nominal speed")
      .value("kSlowed", PipelineStatus::kSlowed, "every nominal-speed trajectory was lethal: a slower one")
      .value("kStopped", PipelineStatus::kStopped, "no feasible trajectory (or no path): zero command")
      .value("kArrived", PipelineStatus::kArrived, "within goal_tolerance_m of the goal: zero command");
}

/// DiffDriveTrackerParams and its nested structs (control/), unless another part registered them.
void bind_tracker_params(py::module_& m) {
  if (!registered<DiffDriveParams>()) {
    params_class<DiffDriveParams>(m, "DiffDriveParams", "Unicycle limits of the iLQR tracker.")
        .def_readwrite("dt_s", &DiffDriveParams::dt_s, "control period, s (the pipeline sets 1 / control_rate_hz)")
        .def_readwrite("max_speed_mps", &DiffDriveParams::max_speed_mps, "forward speed limit, m/s")
        .def_readwrite("min_speed_mps", &DiffDriveParams::min_speed_mps, "reverse limit, m/s (<= 0)")
        .def_readwrite("max_yaw_rate_radps", &DiffDriveParams::max_yaw_rate_radps, "|omega| limit, rad/s")
        .def_readwrite("max_accel_mps2", &DiffDriveParams::max_accel_mps2, "|dv/dt| limit, m/s^2 (may be inf)")
        .def_readwrite("max_yaw_accel_radps2", &DiffDriveParams::max_yaw_accel_radps2,
                       "|d omega/dt| limit, rad/s^2 (may be inf)");
  }
  if (!registered<DiffDriveCostParams>()) {
    using C = DiffDriveCostParams;
    params_class<C>(m, "DiffDriveCostParams", "Weights of the iLQR tracker's cost.")
        .def_readwrite("position_weight", &C::position_weight, "per m^2 of position error")
        .def_readwrite("heading_weight", &C::heading_weight, "per rad^2 of heading error")
        .def_readwrite("speed_weight", &C::speed_weight, "effort: (v - v_nominal)^2")
        .def_readwrite("yaw_rate_weight", &C::yaw_rate_weight, "effort: (omega - omega_nominal)^2")
        .def_readwrite("accel_weight", &C::accel_weight, "rate: (dv/dt)^2")
        .def_readwrite("yaw_accel_weight", &C::yaw_accel_weight, "rate: (d omega/dt)^2")
        .def_readwrite("terminal_position_weight", &C::terminal_position_weight, "final position error")
        .def_readwrite("terminal_heading_weight", &C::terminal_heading_weight, "final heading error");
  }
  if (!registered<ILQRParams>()) {
    params_class<ILQRParams>(m, "ILQRParams", "Settings of the iLQR solver.")
        .def_readwrite("max_iterations", &ILQRParams::max_iterations, "iteration cap")
        .def_readwrite("cost_tolerance", &ILQRParams::cost_tolerance, "relative cost decrease to stop at")
        .def_readwrite("gradient_tolerance", &ILQRParams::gradient_tolerance, "max |k| / (|u| + 1) to stop at")
        .def_readwrite("time_budget_s", &ILQRParams::time_budget_s, "wall-clock budget per solve, s (0: none)")
        .def_readwrite("regularization_init", &ILQRParams::regularization_init, "mu at the start of a solve")
        .def_readwrite("regularization_min", &ILQRParams::regularization_min, "below this mu snaps to 0")
        .def_readwrite("regularization_max", &ILQRParams::regularization_max, "above this the solve stops")
        .def_readwrite("regularization_factor", &ILQRParams::regularization_factor, "mu schedule base, > 1")
        .def_readwrite("line_search_steps", &ILQRParams::line_search_steps, "step sizes tried: 1, f, f^2, ...")
        .def_readwrite("line_search_factor", &ILQRParams::line_search_factor, "f in (0, 1)")
        .def_readwrite("min_reduction_ratio", &ILQRParams::min_reduction_ratio, "actual / expected to accept")
        .def_readwrite("finite_difference_step", &ILQRParams::finite_difference_step, "relative step (0: auto)")
        .def_readwrite("box_qp_max_iterations", &ILQRParams::box_qp_max_iterations, "box-QP iterations per step")
        .def_readwrite("box_qp_tolerance", &ILQRParams::box_qp_tolerance, "box-QP free-gradient tolerance");
  }
  if (!registered<DiffDriveTrackerParams>()) {
    params_class<DiffDriveTrackerParams>(m, "DiffDriveTrackerParams", "The iLQR tracker: vehicle, cost, solver.")
        .def_readwrite("vehicle", &DiffDriveTrackerParams::vehicle, "DiffDriveParams")
        .def_readwrite("cost", &DiffDriveTrackerParams::cost, "DiffDriveCostParams")
        .def_readwrite("solver", &DiffDriveTrackerParams::solver, "ILQRParams");
  }
}

/// A 4 x 4 float64 array of a rigid transform.
py::array_t<double> isometry_array(const Eigen::Isometry3d& t) {
  return new_array(4, 4, [&](double* d) {
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) *d++ = t.matrix()(r, c);
    }
  });
}

void bind_pipeline_params(py::module_& m) {
  using P = PipelineParams;
  params_class<P>(m, "PipelineParams", "Settings of the composed loop; each component keeps its own params.")
      .def_readwrite("mapping_rate_hz", &P::mapping_rate_hz, "scans closer than 1 / this are skipped, Hz")
      .def_readwrite("astar_rate_hz", &P::astar_rate_hz, "periodic A* re-plans, Hz")
      .def_readwrite("sampler_rate_hz", &P::sampler_rate_hz, "arc-segment sampler runs, Hz")
      .def_readwrite("control_rate_hz", &P::control_rate_hz, "step() rate and tracker step, Hz")
      .def_readwrite("speed_mps", &P::speed_mps, "nominal speed, m/s (<= sampler.max_speed_mps)")
      .def_readwrite("goal_tolerance_m", &P::goal_tolerance_m, "arrival distance to the goal, m")
      .def_readwrite("invalidation_check_m", &P::invalidation_check_m,
                     "path length ahead checked for lethal cells after a map update, m (0: whole path)")
      .def_readwrite("slow_at_goal", &P::slow_at_goal, "slow down near the goal instead of overshooting")
      .def_readwrite("approach_min_speed_mps", &P::approach_min_speed_mps, "least approach speed, m/s")
      .def_readwrite("replan_hysteresis", &P::replan_hysteresis, "fraction a re-plan must save, [0, 1)")
      .def_readwrite("slow_down_attempts", &P::slow_down_attempts, "slower sampler runs before stopping")
      .def_readwrite("controller", &P::controller, "PipelineController")
      .def_readwrite("map_frame", &P::map_frame, "PipelineMapFrame")
      .def_property(
          "base_from_sensor", [](const P& p) { return isometry_array(p.base_from_sensor); },
          [](P& p, const py::array& t) { p.base_from_sensor = checked_pose<double>(t, "base_from_sensor"); },
          "lidar in the base frame: a 4 x 4 rigid transform (a copy; assign a new matrix to change it)")
      .def_readwrite("astar", &P::astar, "AStarGridParams")
      .def_readwrite("sampler", &P::sampler, "ArcSegmentSamplerParams (speed_mps is overwritten with speed_mps)")
      .def_readwrite("tracker", &P::tracker, "DiffDriveTrackerParams (vehicle.dt_s = 1 / control_rate_hz)")
      .def_readwrite("fusion", &P::fusion, "PlanarFusionParams");
}

void bind_warthog_params(py::module_& m) {
  using W = WarthogVlp32cPipelineParams;
  params_class<W>(m, "WarthogVlp32cPipelineParams",
                  "The Warthog preset's settings: the mapping half, the lethal rules of SlopeLimitedCost and the "
                  "planning / control half. The default constructor gives the C++ struct's defaults; "
                  "warthog_vlp32c_pipeline_params() gives the preset.")
      .def_readwrite("mapper", &W::mapper, "TerrainMapperParams (mapper.cost: the base terms)")
      .def_readwrite("lethal_slope", &W::lethal_slope, "slope above which a cell is lethal, m/m")
      .def_readwrite("lethal_obstacles", &W::lethal_obstacles, "obstacle flags are lethal")
      .def_readwrite("pipeline", &W::pipeline, "PipelineParams")
      .def("cost_params", &W::cost_params, "SlopeLimitedCostParams of mapper.cost and the lethal rules");
  m.def("warthog_vlp32c_pipeline_params", &warthog_vlp32c_pipeline_params,
        py::arg("speed_mps") = hardware::kPaper.speed_mps,
        "The Warthog / VLP-32C preset at speed_mps (m/s; the paper's tests: 3 and 4).");
  m.def("read_warthog_vlp32c_params", &read_warthog_vlp32c_params, py::arg("path"),
        py::arg_v("base", warthog_vlp32c_pipeline_params(), "warthog_vlp32c_pipeline_params()"),
        "A parameter file (docs/params.md) applied to a copy of base, validated; raises ParseError with .file "
        "and .line.");
  m.def(
      "parse_warthog_vlp32c_params",
      [](const std::string& text, const WarthogVlp32cPipelineParams& base, const std::string& file_name) {
        return apply_warthog_vlp32c_params_file(ParamsFile::parse(text, file_name), base);
      },
      py::arg("text"), py::arg_v("base", warthog_vlp32c_pipeline_params(), "warthog_vlp32c_pipeline_params()"),
      py::arg("file_name") = "<string>",
      "As read_warthog_vlp32c_params, from the file's text (errors name file_name).");
  m.def("warthog_vlp32c_params_text", &warthog_vlp32c_params_text, py::arg("params"),
        "The preset as a parameter file: every bound field, no comments.");
}

void bind_step_values(py::module_& m) {
  value_class<PipelineCommand>(m, "PipelineCommand", "The command of one step() and why.")
      .def_readonly("speed_mps", &PipelineCommand::speed_mps, "forward speed, m/s")
      .def_readonly("yaw_rate_radps", &PipelineCommand::yaw_rate_radps, "yaw rate, rad/s (CCW)")
      .def_readonly("status", &PipelineCommand::status, "PipelineStatus")
      .def_readonly("planned", &PipelineCommand::planned, "A* ran in this step")
      .def_readonly("sampled", &PipelineCommand::sampled, "the sampler ran in this step");
  value_class<PipelineStageTimes>(m, "PipelineStageTimes", "Wall-clock time of each stage's last run, ms.")
      .def_readonly("map_ms", &PipelineStageTimes::map_ms)
      .def_readonly("plan_ms", &PipelineStageTimes::plan_ms)
      .def_readonly("sample_ms", &PipelineStageTimes::sample_ms)
      .def_readonly("control_ms", &PipelineStageTimes::control_ms);
  using C = PipelineCounters;
  value_class<C>(m, "PipelineCounters", "What the pipeline did since construction.")
      .def_readonly("scans_mapped", &C::scans_mapped, "scans handed to the mapper")
      .def_readonly("scans_without_data", &C::scans_without_data, "of those, scans that changed nothing")
      .def_readonly("scans_skipped", &C::scans_skipped, "faster than mapping_rate_hz, or no pose yet")
      .def_readonly("plans", &C::plans)
      .def_readonly("replans_on_demand", &C::replans_on_demand, "A* runs for a lethal cell on the path")
      .def_readonly("plans_budget_exhausted", &C::plans_budget_exhausted)
      .def_readonly("plans_kept", &C::plans_kept, "periodic re-plans not taken (replan_hysteresis)")
      .def_readonly("samples", &C::samples)
      .def_readonly("samples_slowed", &C::samples_slowed)
      .def_readonly("samples_infeasible", &C::samples_infeasible)
      .def_readonly("controls", &C::controls)
      .def_readonly("tracker_fallbacks", &C::tracker_fallbacks);
  value_class<PipelineSearchStats>(m, "PipelineSearchStats", "The newest A* search, taken or not.")
      .def_readonly("status", &PipelineSearchStats::status, "AStarStatus")
      .def_readonly("expansions", &PipelineSearchStats::expansions, "cells closed");
}

void bind_plan_values(py::module_& m) {
  value_class<PipelinePath>(m, "PipelinePath", "The A* plan a pipeline follows (a copy), map frame.")
      .def_readonly("valid", &PipelinePath::valid, "result holds a path with at least one point")
      .def_readonly("result", &PipelinePath::result, "AStarResult of the search that made the plan")
      .def_property_readonly(
          "points", [](const PipelinePath& p) { return xy_array(p.result.points); },
          "(K, 2) float64 x, y of the path, m (result.points; what the sampler follows)")
      .def_readonly("planned_at_s", &PipelinePath::planned_at_s, "time of the plan, s")
      .def_readonly("start", &PipelinePath::start, "Pose2 planned from")
      .def_property_readonly(
          "goal", [](const PipelinePath& p) { return vector2_array(p.goal); }, "(2,) goal in the map frame, m")
      .def_readonly("world_from_local", &PipelinePath::world_from_local, "Pose2 of the map frame at planned_at_s");
  using T = PipelineTelemetrySnapshot;
  value_class<T>(m, "PipelineTelemetry",
                 "What the last cycles did, copied out of the pipeline (the C++ struct's views die at its next "
                 "call). Map frame unless named world.")
      .def_readonly("pose", &T::pose, "Pose2 the last step() used, map frame")
      .def_readonly("world_pose", &T::world_pose, "the same in the world frame")
      .def_readonly("world_from_local", &T::world_from_local, "world = compose(world_from_local, pose)")
      .def_property_readonly(
          "local_goal", [](const T& t) { return vector2_array(t.local_goal); }, "(2,) goal in the map frame, m")
      .def_property_readonly(
          "sampler_result",
          [](const T& t) -> py::object { return t.sampler_result ? py::cast(*t.sampler_result) : py::none(); },
          "ArcSamplerResult of the last sampler run; None before the sampler first ran")
      .def_readonly("reference_valid", &T::reference_valid, "the tracker's reference is meaningful")
      .def_readonly("reference_start_s", &T::reference_start_s, "time of reference[0], s")
      .def_property_readonly(
          "reference", [](const T& t) { return pose_array(t.reference); },
          "(K, 3) x, y, yaw the tracker follows, one per control step")
      .def_property_readonly(
          "first_path", [](const T& t) { return xy_array(t.first_path); }, "(K, 2) first A* path after set_goal")
      .def_readonly("last_search", &T::last_search, "PipelineSearchStats")
      .def_readonly("times", &T::times, "PipelineStageTimes")
      .def_readonly("counters", &T::counters, "PipelineCounters");
}

void bind_warthog_mapper(py::module_& m) {
  using M = WarthogTerrainMapper;
  py::class_<M> cls(m, "WarthogTerrainMapper",
                    (std::string("The Warthog's mapper: TerrainMapper with DefaultCost terms plus lethal slope and "
                                 "obstacles (SlopeLimitedCost). Layers are read-only (N, N) views [iy, ix], placed by "
                                 "geometry(), changed by the next update().") +
                     kNotThreadSafe)
                        .c_str());
  cls.def(py::init([](const WarthogVlp32cPipelineParams& p) {
            p.validate();
            return std::make_unique<M>(p.mapper, SlopeLimitedCost(p.cost_params()));
          }),
          py::arg_v("params", warthog_vlp32c_pipeline_params(), "warthog_vlp32c_pipeline_params()"),
          "params.mapper with the cost of params.cost_params(); raises InvalidParameter naming a bad field.");
  def_terrain_mapper_methods(cls);
}

/// What both pipelines offer: their parameters, mapper, sampler, plan and telemetry.
template <typename P>
void def_pipeline_common(py::class_<P>& cls) {
  cls.def(
      "params", [](const P& self) { return self.params(); }, "a copy of the PipelineParams in use");
  cls.def("mapper", py::overload_cast<>(&P::mapper, py::const_), py::return_value_policy::reference_internal,
          "the WarthogTerrainMapper (a reference that keeps the pipeline alive)");
  cls.def("sampler", &P::sampler, py::return_value_policy::reference_internal,
          "the ArcSegmentSampler (a reference that keeps the pipeline alive)");
  cls.def(
      "goal",
      [](const P& self) -> py::object {
        return self.goal() ? py::object(vector2_array(*self.goal())) : py::object(py::none());
      },
      "(2,) world goal given to set_goal() / the last step(), m; None before");
  cls.def(
      "path", [](const P& self) { return self.path(); }, "PipelinePath followed (a copy)");
  cls.def(
      "telemetry", [](const P& self) { return PipelineTelemetrySnapshot(self.telemetry()); },
      "PipelineTelemetry of the last cycles (a copy)");
  cls.def(
      "sample_trajectory",
      [](const P& self, int index, const Pose2d& start, double dt_s) {
        require(index >= 0 && static_cast<std::size_t>(index) < self.sampler().size(), "index",
                "must be in [0, sampler().size())");
        std::vector<TimedPose> timed;
        self.sampler().sample(index, start, dt_s, timed);
        return timed_pose_array(timed);
      },
      py::arg("index"), py::arg("start"), py::arg("dt_s") = 0.1,
      "sampler().sample(): (K, 6) t_s, x, y, yaw, v_mps, omega_rps of trajectory index from start every dt_s "
      "(s) and at the horizon, e.g. telemetry().sampler_result.best.index");
  cls.def("clear", &P::clear, "Forgets the map, the path and the reference (the goal and the EKF stay).");
}

void bind_closed_loop(py::module_& m) {
  using P = WarthogVlp32cPipeline;
  py::class_<P> cls(m, "WarthogVlp32cPipeline",
                    (std::string("The paper's Warthog + VLP-32C loop: scans into the map, A* to the goal, the sampler, "
                                 "iLQR and the EKF (fusion()), clocked by the caller: add_scan() at the sensor rate, "
                                 "step() at the control rate; feed odometry, IMU, heading and GPS to fusion().") +
                     kNotThreadSafe)
                        .c_str());
  cls.def(py::init<const WarthogVlp32cPipelineParams&>(),
          py::arg_v("params", warthog_vlp32c_pipeline_params(), "warthog_vlp32c_pipeline_params()"),
          "Raises InvalidParameter naming a bad field.");
  def_pipeline_common(cls);
  cls.def("fusion", py::overload_cast<>(&P::fusion), py::return_value_policy::reference_internal,
          "the PlanarFusion EKF: reset() it once, then add_odometry / add_yaw_rate / add_attitude / add_heading / "
          "add_gps (a reference that keeps the pipeline alive)");
  cls.def(
      "set_goal",
      [](P& self, const py::object& goal_xy) {
        const Eigen::Vector2d goal = checked_vector2(goal_xy, "goal_xy");
        py::gil_scoped_release release;
        self.set_goal(goal);
      },
      py::arg("goal_xy"), "World goal (x, y), m; forces a re-plan at the next step(). Raises for a non-finite goal.");
  cls.def(
      "add_scan",
      [](P& self, double t_s, const py::array& points, double base_z_m) {
        return with_points(points, "points", [&](const auto& xyz) {
          py::gil_scoped_release release;
          return self.add_scan(t_s, xyz, base_z_m);
        });
      },
      py::arg("t_s"), py::arg("points"), py::arg("base_z_m") = 0.0,
      "One scan at t_s (s): (N, 3) or (N, 4) float32 points in the sensor frame (m), base height base_z_m (m). "
      "False when skipped (too soon, or the EKF not initialised). Releases the GIL.");
  cls.def(
      "step",
      [](P& self, double t_s) {
        py::gil_scoped_release release;
        return self.step(t_s);
      },
      py::arg("t_s"), "Runs every stage due at t_s (s); the PipelineCommand until the next step(). Releases the GIL.");
}

void bind_open_loop(py::module_& m) {
  using P = WarthogVlp32cOpenLoopPipeline;
  py::class_<P> cls(m, "WarthogVlp32cOpenLoopPipeline",
                    (std::string("The Warthog preset on recorded poses (the real-drive replay): each scan mapped at "
                                 "its recorded 3D pose, each step() plans A* from the recorded base pose to a world "
                                 "goal and samples; the map is in the recording's world frame.") +
                     kNotThreadSafe)
                        .c_str());
  cls.def(py::init<const WarthogVlp32cPipelineParams&>(),
          py::arg_v("params", warthog_vlp32c_pipeline_params(), "warthog_vlp32c_pipeline_params()"),
          "params.pipeline.map_frame is set to kWorld. Raises InvalidParameter naming a bad field.");
  def_pipeline_common(cls);
  cls.def(
      "base_pose",
      [](const P& self, const py::array& t) { return self.base_pose(checked_pose<double>(t, "world_from_sensor")); },
      py::arg("world_from_sensor"), "Pose2 of the vehicle base for a recorded 4 x 4 sensor pose");
  cls.def(
      "add_scan",
      [](P& self, const py::array& points, const py::array& world_from_sensor) {
        return with_points(points, "points", [&](const auto& xyz) {
          const Eigen::Isometry3d pose = checked_pose<double>(world_from_sensor, "world_from_sensor");
          py::gil_scoped_release release;
          return self.add_scan(xyz, pose);
        });
      },
      py::arg("points"), py::arg("world_from_sensor"),
      "Maps (N, 3) or (N, 4) float32 points (sensor frame, m) at the recorded 4 x 4 pose; False when the mapper "
      "changed nothing. Releases the GIL.");
  cls.def(
      "step",
      [](P& self, double t_s, const Pose2d& base, const py::object& goal) {
        const Eigen::Vector2d goal_xy = checked_vector2(goal, "goal");
        py::gil_scoped_release release;
        return self.step(t_s, base, goal_xy);
      },
      py::arg("t_s"), py::arg("base"), py::arg("goal"),
      "A* from base (Pose2, world) to goal (x, y), then the sampler: the PipelineCommand the closed loop would "
      "send at t_s (s). Releases the GIL.");
  cls.def_static("world_frame", &P::world_frame, py::arg("params"), "PipelineParams with map_frame = kWorld");
  m.def(
      "planar_base_pose",
      [](const py::array& world_from_sensor, const py::array& base_from_sensor) {
        return planar_base_pose(checked_pose<double>(world_from_sensor, "world_from_sensor"),
                                checked_pose<double>(base_from_sensor, "base_from_sensor"));
      },
      py::arg("world_from_sensor"), py::arg("base_from_sensor"),
      "Pose2 of the base (x, y and the heading of its x axis) when the sensor is at world_from_sensor (4 x 4)");
}

/// A read-only float64 array copy of a beam table.
template <std::size_t N>
py::array_t<double> readonly_copy(const std::array<double, N>& values) {
  py::array_t<double> out(static_cast<py::ssize_t>(N));
  std::copy(values.begin(), values.end(), out.mutable_data());
  py::detail::array_proxy(out.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return out;
}

void bind_hardware(py::module_& m) {
  using V = hardware::WarthogVehicle;
  value_class<V>(m, "WarthogVehicle", "Clearpath Warthog geometry and limits (hardware.hpp; read-only).")
      .def_readonly("length_m", &V::length_m)
      .def_readonly("width_m", &V::width_m)
      .def_readonly("height_m", &V::height_m)
      .def_readonly("footprint_radius_m", &V::footprint_radius_m, "circle covering the body, m")
      .def_readonly("track_width_m", &V::track_width_m)
      .def_readonly("wheel_radius_m", &V::wheel_radius_m)
      .def_readonly("wheelbase_m", &V::wheelbase_m)
      .def_readonly("max_speed_mps", &V::max_speed_mps)
      .def_readonly("max_yaw_rate_radps", &V::max_yaw_rate_radps)
      .def_readonly("planning_max_yaw_rate_radps", &V::planning_max_yaw_rate_radps, "sampler's omega_max")
      .def_readonly("test_speed_mps", &V::test_speed_mps);
  using L = hardware::Vlp32cLidar;
  value_class<L>(m, "Vlp32cLidar", "Velodyne VLP-32C as calibrated (hardware.hpp; read-only).")
      .def_property_readonly_static("kNumBeams", [](const py::object&) { return L::kNumBeams; })
      .def_property_readonly(
          "elevation_rad", [](const L& l) { return readonly_copy(l.elevation_rad); }, "(32,) per laser_id, rad")
      .def_property_readonly(
          "azimuth_offset_rad", [](const L& l) { return readonly_copy(l.azimuth_offset_rad); }, "(32,) rad")
      .def_readonly("rotation_rate_hz", &L::rotation_rate_hz)
      .def_readonly("azimuth_step_deg", &L::azimuth_step_deg)
      .def_readonly("max_range_m", &L::max_range_m)
      .def_readonly("min_range_m", &L::min_range_m)
      .def_readonly("range_accuracy_m", &L::range_accuracy_m)
      .def_readonly("distance_resolution_m", &L::distance_resolution_m);
  using Q = hardware::PaperParameters;
  value_class<Q>(m, "PaperParameters", "The paper's parameters, the preset's defaults (read-only).")
      .def_readonly("map_size_cells", &Q::map_size_cells)
      .def_readonly("map_resolution_m", &Q::map_resolution_m)
      .def_readonly("obstacle_threshold_m", &Q::obstacle_threshold_m)
      .def_readonly("ring_buffer_scans", &Q::ring_buffer_scans)
      .def_readonly("mapping_rate_hz", &Q::mapping_rate_hz)
      .def_readonly("astar_rate_hz", &Q::astar_rate_hz)
      .def_readonly("sampler_rate_hz", &Q::sampler_rate_hz)
      .def_readonly("control_rate_hz", &Q::control_rate_hz)
      .def_readonly("sampler_horizon_s", &Q::sampler_horizon_s)
      .def_readonly("samples_per_dimension", &Q::samples_per_dimension)
      .def_readonly("speed_mps", &Q::speed_mps)
      .def_readonly("max_speed_mps", &Q::max_speed_mps)
      .def("lookahead_m", &Q::lookahead_m, "sampler_horizon_s * max_speed_mps, m");
  if (!registered<SensorMount>()) {
    value_class<SensorMount>(m, "SensorMount", "A sensor's mount in the base frame: m and rad (R = Rz Ry Rx).")
        .def_readonly("x_m", &SensorMount::x_m)
        .def_readonly("y_m", &SensorMount::y_m)
        .def_readonly("z_m", &SensorMount::z_m)
        .def_readonly("roll_rad", &SensorMount::roll_rad)
        .def_readonly("pitch_rad", &SensorMount::pitch_rad)
        .def_readonly("yaw_rad", &SensorMount::yaw_rad);
  }
  m.attr("kWarthog") = hardware::kWarthog;
  m.attr("kVlp32c") = hardware::kVlp32c;
  m.attr("kPaper") = hardware::kPaper;
  m.attr("kWarthogLidarMount") = hardware::kWarthogLidarMount;
  m.def(
      "base_from_sensor", [](const SensorMount& mount) { return isometry_array(base_from_sensor(mount)); },
      py::arg("mount"), "4 x 4 base <- sensor transform of a mount (R = Rz Ry Rx)");
}

}  // namespace

void bind_pipeline(py::module_& m) {
  bind_enums(m);
  bind_tracker_params(m);
  bind_pipeline_params(m);
  bind_warthog_params(m);
  bind_step_values(m);
  bind_plan_values(m);
  bind_warthog_mapper(m);
  bind_closed_loop(m);
  bind_open_loop(m);
  bind_hardware(m);
}

}  // namespace offroad::python
