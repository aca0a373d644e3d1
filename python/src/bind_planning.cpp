// Part "planning" of the Python module (python/CMakeLists.txt): AStarGrid on a float32 cost array,
// PurePursuit on an (N, 2) path, and ArcSegmentSampler, with the C++ names.
//
// A cost array is used in place as a CostView (no copy) while the GIL is released, so it must not
// be written by another thread during a call. Results are returned by value and never refilled:
// their path arrays are views of the result's own vectors, which therefore never move (a result
// held inside another object, e.g. a pipeline's, gives copies: see pairs_array).

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "numpy_interop.hpp"
#include "offroad/core/grid_view.hpp"
#include "offroad/core/pose2.hpp"
#include "offroad/planning/arc_segment_sampler.hpp"
#include "offroad/planning/astar_grid.hpp"
#include "offroad/planning/pure_pursuit.hpp"
#include "params_class.hpp"
#include "planning_args.hpp"

namespace offroad::python {

namespace {

constexpr const char* kNotThreadSafe =
    " Not thread-safe: use one object per thread (the GIL is released while it plans).";

void bind_astar_enums(py::module_& m) {
  py::enum_<AStarHeuristic>(m, "AStarHeuristic", "A* heuristic, scaled by the cheapest step per metre (admissible).")
      .value("kEuclidean", AStarHeuristic::kEuclidean, "straight-line distance (the paper's)")
      .value("kOctile", AStarHeuristic::kOctile, "exact 8-connected distance on a free grid")
      .value("kZero", AStarHeuristic::kZero, "no heuristic: Dijkstra");
  py::enum_<CornerCutting>(m, "CornerCutting", "Whether a diagonal move may pass a lethal orthogonal neighbour.")
      .value("kForbidden", CornerCutting::kForbidden, "both orthogonal neighbours must be free (MovingAI)")
      .value("kAllowed", CornerCutting::kAllowed, "only the target cell must be free");
  py::enum_<AStarStatus>(m, "AStarStatus", "Outcome of an A* search.")
      .value("kReached", AStarStatus::kReached, "the path ends at the goal (projected into the map)")
      .value("kReachedClosest", AStarStatus::kReachedClosest, "goal lethal/unreachable: path to the closest cell")
      .value("kBudgetExhausted", AStarStatus::kBudgetExhausted, "max_expansions spent: path to the closest cell")
      .value("kNoPath", AStarStatus::kNoPath, "goal lethal/unreachable and fallback_to_closest is off")
      .value("kInvalidStart", AStarStatus::kInvalidStart, "start outside the map, or lethal with no escape")
      .value("kInvalidGoal", AStarStatus::kInvalidGoal, "goal coordinates not finite");
  m.def(
      "to_string", [](AStarStatus s) { return std::string(to_string(s)); }, py::arg("status"),
      "The C++ name of a status for logs, e.g. 'reached'.");
}

void bind_astar_params(py::module_& m) {
  params_class<AStarGridParams>(m, "AStarGridParams", "Configuration of AStarGrid (docs/astar.md).")
      .def_readwrite("heuristic", &AStarGridParams::heuristic, "AStarHeuristic")
      .def_readwrite("corner_cutting", &AStarGridParams::corner_cutting, "CornerCutting")
      .def_readwrite("distance_weight", &AStarGridParams::distance_weight,
                     "cost per metre over a cell of cost min_cell_cost (> 0)")
      .def_readwrite("cost_weight", &AStarGridParams::cost_weight, "cost per metre per unit of cell cost (>= 0)")
      .def_readwrite("min_cell_cost", &AStarGridParams::min_cell_cost, "floor of the cell costs (>= 0)")
      .def_readwrite("fallback_to_closest", &AStarGridParams::fallback_to_closest,
                     "lethal/unreachable goal: path to the closest reachable cell (kReachedClosest), not kNoPath")
      .def_readwrite("max_start_escape_m", &AStarGridParams::max_start_escape_m,
                     "a lethal start escapes to the nearest free cell within this distance, m (0: no escape)")
      .def_readwrite("max_expansions", &AStarGridParams::max_expansions, "expansion budget per search (0: none)")
      .def_readwrite("shortcut", &AStarGridParams::shortcut, "also compute the line-of-sight shortcut")
      .def_readwrite("unreachable_probe_cells", &AStarGridParams::unreachable_probe_cells,
                     "cells of the sealed-goal probe flood fill (0: no probe)");
}

void bind_astar_result(py::module_& m) {
  py::class_<AStarResult>(
      m, "AStarResult",
      "Result of AStarGrid.plan / plan_world (its arrays are read-only, views of the result's vectors).")
      .def_readonly("status", &AStarResult::status, "AStarStatus")
      .def_property_readonly(
          "cells", [](const py::object& self) { return pairs_array(self.cast<const AStarResult&>().cells, self); },
          "(K, 2) int32 cells (ix, iy) of the 8-connected path, start first")
      .def_property_readonly(
          "points", [](const py::object& self) { return pairs_array(self.cast<const AStarResult&>().points, self); },
          "(K, 2) float64 world centres (x, y) of the cells, m")
      .def_property_readonly(
          "shortcut",
          [](const py::object& self) { return pairs_array(self.cast<const AStarResult&>().shortcut, self); },
          "(S, 2) float64 line-of-sight shortcut of points, m (empty unless params.shortcut)")
      .def_readonly("cost", &AStarResult::cost, "cost of the path (docs/astar.md); inf without a path")
      .def_readonly("expansions", &AStarResult::expansions, "cells expanded")
      .def_property_readonly(
          "start_cell", [](const AStarResult& r) { return pair_tuple(r.start_cell); }, "(ix, iy) searched from")
      .def_property_readonly(
          "goal_cell", [](const AStarResult& r) { return pair_tuple(r.goal_cell); }, "(ix, iy) searched towards")
      .def_property_readonly(
          "end_cell", [](const AStarResult& r) { return pair_tuple(r.end_cell); }, "(ix, iy) of the path's end")
      .def_readonly("start_escaped", &AStarResult::start_escaped, "the start was lethal and escaped")
      .def_readonly("goal_projected", &AStarResult::goal_projected, "the goal was clamped into the map")
      .def("has_path", &AStarResult::has_path, "True for kReached, kReachedClosest and kBudgetExhausted")
      .def("__repr__", [](const py::object& s) { return fields_repr(s); });
}

void bind_astar(py::module_& m) {
  bind_astar_enums(m);
  bind_astar_params(m);
  bind_astar_result(m);
  const std::string doc = std::string(
                              "Optimal 8-connected A* on a float32 (height, width) cost array, element [iy, ix], "
                              "placed by a GridGeometry; +inf (kLethalCost) or NaN is lethal. The array is read in "
                              "place.") +
                          kNotThreadSafe;
  py::class_<AStarGrid>(m, "AStarGrid", doc.c_str())
      .def(py::init<const AStarGridParams&>(), py::arg("params") = AStarGridParams{},
           "Raises InvalidParameter naming a bad field.")
      .def_property_readonly(
          "params", [](const AStarGrid& a) { return a.params(); }, "a copy of the parameters")
      .def("set_params", &AStarGrid::set_params, py::arg("params"), "Validated; raises InvalidParameter.")
      .def("reserve", &AStarGrid::reserve, py::arg("width"), py::arg("height"),
           "Preallocates the search state for a width x height grid (plan does it on a size change).")
      .def(
          "plan",
          [](AStarGrid& self, const py::handle& costs, const GridGeometry& geometry, const py::handle& start,
             const py::handle& goal) {
            const CostView view = checked_cost_view(costs, geometry, "costs");
            const Eigen::Vector2i start_cell = cell_arg(start, "start");
            const Eigen::Vector2i goal_cell = cell_arg(goal, "goal");
            AStarResult result;
            py::gil_scoped_release release;
            self.plan(view, start_cell, goal_cell, result);
            return result;
          },
          py::arg("costs"), py::arg("geometry"), py::arg("start"), py::arg("goal"),
          "Plans from cell start (ix, iy) to cell goal (a goal outside the map is projected into it); a start "
          "outside the map gives status kInvalidStart. Returns an AStarResult.")
      .def(
          "plan_world",
          [](AStarGrid& self, const py::handle& costs, const GridGeometry& geometry, const py::handle& start,
             const py::handle& goal) {
            const CostView view = checked_cost_view(costs, geometry, "costs");
            const Eigen::Vector2d start_xy = point_arg(start, "start");
            const Eigen::Vector2d goal_xy = point_arg(goal, "goal");
            AStarResult result;
            py::gil_scoped_release release;
            self.plan_world(view, start_xy, goal_xy, result);
            return result;
          },
          py::arg("costs"), py::arg("geometry"), py::arg("start"), py::arg("goal"),
          "Plans between world points start (x, y) and goal (x, y), m, through the geometry. Returns an AStarResult.");
}

void bind_pursuit(py::module_& m) {
  py::class_<PathTarget>(m, "PathTarget", "The point pure pursuit steers to, with the path's direction there.")
      .def(py::init([](const py::kwargs& kwargs) {
             PathTarget value;
             set_fields(py::cast(&value, py::return_value_policy::reference), kwargs);
             return value;
           }),
           "Defaults (point (0, 0), heading 0), with any field set by keyword.")
      .def_property(
          "point", [](const PathTarget& t) { return pair_tuple(t.point); },
          [](PathTarget& t, const py::handle& p) { t.point = point_arg(p, "point"); }, "(x, y), m")
      .def_readwrite("heading_rad", &PathTarget::heading_rad, "path direction at the target, rad")
      .def_readwrite("segment", &PathTarget::segment, "index i of the path segment [i, i+1] holding the target")
      .def_readwrite("at_path_end", &PathTarget::at_path_end, "the path ended inside the lookahead circle")
      .def("__repr__", [](const py::object& s) { return fields_repr(s); });
  py::class_<PurePursuitCommand>(m, "PurePursuitCommand", "The pure-pursuit command for one cycle.")
      .def_readonly("curvature_1pm", &PurePursuitCommand::curvature_1pm, "1/m, positive turns left")
      .def_readonly("v_mps", &PurePursuitCommand::v_mps, "m/s")
      .def_readonly("omega_rps", &PurePursuitCommand::omega_rps, "v * curvature clamped to max_omega_rps, rad/s")
      .def_readonly("target", &PurePursuitCommand::target, "PathTarget")
      .def("__repr__", [](const py::object& s) { return fields_repr(s); });
  params_class<PurePursuitParams>(m, "PurePursuitParams", "Configuration of PurePursuit.")
      .def_readwrite("lookahead_m", &PurePursuitParams::lookahead_m, "lookahead distance, m (> 0)")
      .def_readwrite("max_omega_rps", &PurePursuitParams::max_omega_rps, "|omega| limit, rad/s (inf: none)");
  const auto optional = [](const auto& value) { return value ? py::cast(*value) : py::object(py::none()); };
  py::class_<PurePursuit>(m, "PurePursuit", "Pure pursuit along an (N, 2) float64 path of world points, m.")
      .def(py::init<const PurePursuitParams&>(), py::arg("params") = PurePursuitParams{})
      .def_property_readonly(
          "params", [](const PurePursuit& p) { return p.params(); }, "a copy of the parameters")
      .def(
          "target",
          [optional](const PurePursuit& p, const Pose2d& pose, const py::handle& path) {
            return optional(p.target(pose, checked_path(path, "path")));
          },
          py::arg("pose"), py::arg("path"), "PathTarget, or None without a finite path point or pose")
      .def(
          "command",
          [optional](const PurePursuit& p, const Pose2d& pose, const py::handle& path, double v_mps) {
            return optional(p.command(pose, checked_path(path, "path"), v_mps));
          },
          py::arg("pose"), py::arg("path"), py::arg("v_mps"), "PurePursuitCommand at speed v_mps, or None")
      .def_static(
          "curvature_to",
          [](const Pose2d& pose, const py::handle& point) {
            return PurePursuit::curvature_to(pose, point_arg(point, "point"));
          },
          py::arg("pose"), py::arg("point"), "curvature 2 y / d^2 of the arc from pose through point, 1/m")
      .def_static(
          "target_point",
          [optional](const Pose2d& pose, const py::handle& path, double lookahead_m) {
            return optional(PurePursuit::target_point(pose, checked_path(path, "path"), lookahead_m));
          },
          py::arg("pose"), py::arg("path"), py::arg("lookahead_m"), "target() for any lookahead, m");
}

void bind_sampler_enums(py::module_& m) {
  py::enum_<ArcFamily>(m, "ArcFamily", "Which way the three segments turn.")
      .value("kRightStraightLeft", ArcFamily::kRightStraightLeft)
      .value("kLeftStraightRight", ArcFamily::kLeftStraightRight);
  py::enum_<HeadingReference>(m, "HeadingReference", "What a trajectory's end heading is compared with.")
      .value("kPathTangent", HeadingReference::kPathTangent, "the path's direction at the target")
      .value("kBearingToTarget", HeadingReference::kBearingToTarget, "the direction from the end to the target");
  py::enum_<ArcSamplerStatus>(m, "ArcSamplerStatus", "Outcome of ArcSegmentSampler.evaluate.")
      .value("kOk", ArcSamplerStatus::kOk, "best is the cheapest non-lethal trajectory")
      .value("kAllLethal", ArcSamplerStatus::kAllLethal, "every trajectory is lethal; best is the least bad")
      .value("kNoTarget", ArcSamplerStatus::kNoTarget, "no usable target")
      .value("kInvalidPose", ArcSamplerStatus::kInvalidPose, "the pose is not finite");
  py::enum_<SpeedAdvice>(m, "SpeedAdvice", "What the caller should do with its speed.")
      .value("kProceed", SpeedAdvice::kProceed)
      .value("kSlowDown", SpeedAdvice::kSlowDown)
      .value("kStop", SpeedAdvice::kStop);
  m.def(
      "to_string", [](ArcSamplerStatus s) { return std::string(to_string(s)); }, py::arg("status"),
      "The C++ name of a status for logs, e.g. 'ok'.");
}

void bind_sampler_params(py::module_& m) {
  using P = ArcSegmentSamplerParams;
  params_class<P>(m, "ArcSegmentSamplerParams", "Configuration of ArcSegmentSampler (docs/sampler.md).")
      .def_readwrite("speed_mps", &P::speed_mps, "constant speed of every trajectory, m/s")
      .def_readwrite("max_speed_mps", &P::max_speed_mps, "V_max, m/s")
      .def_readwrite("horizon_s", &P::horizon_s, "horizon T = T1 + T2 + T3, s")
      .def_readwrite("max_omega_rps", &P::max_omega_rps, "omega_max, rad/s")
      .def_readwrite("omega_samples", &P::omega_samples, "omega samples on [0, omega_max]")
      .def_readwrite("t1_samples", &P::t1_samples, "T1 samples on [0, T]")
      .def_readwrite("t2_samples", &P::t2_samples, "T2 samples on [0, T]")
      .def_readwrite("remove_duplicates", &P::remove_duplicates, "drop repeated control sequences")
      .def_readwrite("lookahead_m", &P::lookahead_m, "pure-pursuit lookahead, m (0: horizon_s * max_speed_mps)")
      .def_readwrite("curvature_weight", &P::curvature_weight, "alpha (cost of omega = omega_max)")
      .def_readwrite("distance_weight", &P::distance_weight, "beta, per metre from the target")
      .def_readwrite("heading_weight", &P::heading_weight, "gamma, per radian of heading error")
      .def_readwrite("heading_reference", &P::heading_reference, "HeadingReference")
      .def_readwrite("keep_best", &P::keep_best, "candidates kept in the result (>= 1)")
      .def_readwrite("outside_map_cost", &P::outside_map_cost, "cost of a cell outside the map (inf: lethal)")
      .def_readwrite("slow_down_fraction", &P::slow_down_fraction, "all lethal: suggested speed fraction, (0, 1]")
      .def_readwrite("min_speed_mps", &P::min_speed_mps, "below this suggested speed, stop, m/s")
      .def("effective_lookahead_m", &P::effective_lookahead_m, "the lookahead in use, m");
}

void bind_sampler_results(py::module_& m) {
  py::class_<ArcCostTerms>(m, "ArcCostTerms", "The cost of one trajectory, term by term (weights applied).")
      .def_readonly("map", &ArcCostTerms::map, "sum of the costs of the cells passed (before the first lethal)")
      .def_readonly("curvature", &ArcCostTerms::curvature, "alpha * omega / omega_max")
      .def_readonly("distance", &ArcCostTerms::distance, "beta * distance_m")
      .def_readonly("heading", &ArcCostTerms::heading, "gamma * |heading_error_rad|")
      .def_readonly("total", &ArcCostTerms::total, "sum of the four; inf for a lethal trajectory")
      .def_readonly("distance_m", &ArcCostTerms::distance_m, "|end - target|, m")
      .def_readonly("heading_error_rad", &ArcCostTerms::heading_error_rad, "end heading - reference, rad")
      .def("__repr__", [](const py::object& s) { return fields_repr(s); });
  py::class_<ArcCandidate>(m, "ArcCandidate", "One scored trajectory.")
      .def_readonly("index", &ArcCandidate::index, "index into the sampler's trajectories (-1: none)")
      .def_readonly("cost", &ArcCandidate::cost, "ArcCostTerms")
      .def_readonly("lethal", &ArcCandidate::lethal)
      .def_readonly("free_length_m", &ArcCandidate::free_length_m, "length before the first lethal cell, m")
      .def("__repr__", [](const py::object& s) { return fields_repr(s); });
  py::class_<ArcSamplerResult>(m, "ArcSamplerResult", "Result of ArcSegmentSampler.evaluate (a copy).")
      .def_readonly("status", &ArcSamplerResult::status, "ArcSamplerStatus")
      .def_readonly("best", &ArcSamplerResult::best, "ArcCandidate: the winner or the least bad")
      .def_property_readonly(
          "candidates",
          [](const ArcSamplerResult& r) {
            py::list out;
            for (const ArcCandidate& c : r.candidates) out.append(py::cast(c));
            return out;
          },
          "up to keep_best ArcCandidate, best first")
      .def_readonly("advice", &ArcSamplerResult::advice, "SpeedAdvice")
      .def_readonly("suggested_speed_mps", &ArcSamplerResult::suggested_speed_mps, "m/s")
      .def_readonly("target", &ArcSamplerResult::target, "PathTarget scored against")
      .def_readonly("pose", &ArcSamplerResult::pose, "Pose2 the trajectories start from")
      .def_readonly("completed", &ArcSamplerResult::completed, "trajectories scored to the end")
      .def_readonly("lethal", &ArcSamplerResult::lethal, "trajectories found lethal")
      .def_readonly("pruned", &ArcSamplerResult::pruned, "trajectories cut short by branch and bound")
      .def("ok", &ArcSamplerResult::ok, "status == kOk")
      .def("__repr__", [](const py::object& s) { return fields_repr(s); });
}

/// The trajectory `index` checked against the set's size (the C++ asserts it).
int checked_index(const ArcSegmentSampler& s, int index) {
  if (index < 0 || static_cast<std::size_t>(index) >= s.size()) {
    throw py::index_error("index: " + std::to_string(index) + " out of range [0, " + std::to_string(s.size()) + ")");
  }
  return index;
}

/// An array of `shape` filled by `fill(data)` with the GIL released.
template <typename T, typename Fill>
py::array_t<T> filled_array(std::vector<py::ssize_t> shape, Fill&& fill) {
  py::array_t<T> out(shape);
  T* data = out.mutable_data();
  {
    py::gil_scoped_release release;
    fill(data);
  }
  return out;
}

void put_pose(double* row, const Pose2d& p) {
  row[0] = p.x;
  row[1] = p.y;
  row[2] = p.yaw;
}

/// The set as a dict of (M,) arrays, one per ArcTrajectory field (end: (M, 3) x, y, yaw).
py::dict trajectory_table(const ArcSegmentSampler& s) {
  const auto& t = s.trajectories();
  const auto m = static_cast<py::ssize_t>(t.size());
  const auto column = [&](auto field) {
    using T = std::decay_t<decltype(field(t.front()))>;
    return filled_array<T>({m}, [&](T* d) {
      for (std::size_t i = 0; i < t.size(); ++i) d[i] = field(t[i]);
    });
  };
  py::dict out;
  out["family"] = column([](const ArcTrajectory& a) { return static_cast<std::uint8_t>(a.family); });
  out["omega_index"] = column([](const ArcTrajectory& a) { return a.omega_index; });
  out["t1_index"] = column([](const ArcTrajectory& a) { return a.t1_index; });
  out["t2_index"] = column([](const ArcTrajectory& a) { return a.t2_index; });
  out["omega_rps"] = column([](const ArcTrajectory& a) { return a.omega_rps; });
  out["t1_s"] = column([](const ArcTrajectory& a) { return a.t1_s; });
  out["t2_s"] = column([](const ArcTrajectory& a) { return a.t2_s; });
  out["t3_s"] = column([](const ArcTrajectory& a) { return a.t3_s; });
  out["end"] = filled_array<double>({m, 3}, [&](double* d) {
    for (std::size_t i = 0; i < t.size(); ++i) put_pose(d + 3 * i, t[i].end);
  });
  out["first_segment"] = column([](const ArcTrajectory& a) { return a.first_segment; });
  out["segment_count"] = column([](const ArcTrajectory& a) { return a.segment_count; });
  return out;
}

/// The segment storage as a dict of (S,) arrays, one per ArcSegment field (start, end: (S, 3)).
py::dict segment_table(const ArcSegmentSampler& s) {
  const auto& g = s.segments();
  const auto n = static_cast<py::ssize_t>(g.size());
  const auto column = [&](double ArcSegment::*field) {
    return filled_array<double>({n}, [&](double* d) {
      for (std::size_t i = 0; i < g.size(); ++i) d[i] = g[i].*field;
    });
  };
  const auto poses = [&](Pose2d ArcSegment::*field) {
    return filled_array<double>({n, 3}, [&](double* d) {
      for (std::size_t i = 0; i < g.size(); ++i) put_pose(d + 3 * i, g[i].*field);
    });
  };
  py::dict out;
  out["t_start_s"] = column(&ArcSegment::t_start_s);
  out["duration_s"] = column(&ArcSegment::duration_s);
  out["omega_rps"] = column(&ArcSegment::omega_rps);
  out["start_distance_m"] = column(&ArcSegment::start_distance_m);
  out["length_m"] = column(&ArcSegment::length_m);
  out["start"] = poses(&ArcSegment::start);
  out["end"] = poses(&ArcSegment::end);
  out["center_x_m"] = column(&ArcSegment::center_x_m);
  out["center_y_m"] = column(&ArcSegment::center_y_m);
  out["radius_m"] = column(&ArcSegment::radius_m);
  out["start_angle_rad"] = column(&ArcSegment::start_angle_rad);
  return out;
}

/// (M, K, 3) poses x, y, yaw of every trajectory from `start` at the times of sample(dt_s) (the
/// same K for all: they share the horizon).
py::array_t<double> sample_poses(const ArcSegmentSampler& s, const Pose2d& start, double dt_s) {
  std::vector<TimedPose> timed;
  s.sample(0, start, dt_s, timed);  // validates dt_s (InvalidParameter) and gives K
  const auto k = static_cast<py::ssize_t>(timed.size());
  return filled_array<double>({static_cast<py::ssize_t>(s.size()), k, 3}, [&](double* d) {
    for (std::size_t i = 0; i < s.size(); ++i) {
      s.sample(static_cast<int>(i), start, dt_s, timed);
      for (std::size_t j = 0; j < timed.size(); ++j) put_pose(d + 3 * (i * timed.size() + j), timed[j].pose);
    }
  });
}

void bind_sampler_evaluate(py::class_<ArcSegmentSampler>& cls) {
  cls.def(
         "evaluate",
         [](ArcSegmentSampler& self, const py::handle& costs, const GridGeometry& geometry, const Pose2d& pose,
            const PathTarget& target) {
           const CostView view = checked_cost_view(costs, geometry, "costs");
           py::gil_scoped_release release;
           return ArcSamplerResult(self.evaluate(view, pose, target));
         },
         py::arg("costs"), py::arg("geometry"), py::arg("pose"), py::arg("target"),
         "Scores every trajectory from pose (Pose2) on the float32 (height, width) cost array against an explicit "
         "PathTarget. Returns an ArcSamplerResult.")
      .def(
          "evaluate",
          [](ArcSegmentSampler& self, const py::handle& costs, const GridGeometry& geometry, const Pose2d& pose,
             const py::handle& path) {
            const CostView view = checked_cost_view(costs, geometry, "costs");
            const PathView path_view = checked_path(path, "path");
            py::gil_scoped_release release;
            return ArcSamplerResult(self.evaluate(view, pose, path_view));
          },
          py::arg("costs"), py::arg("geometry"), py::arg("pose"), py::arg("path"),
          "As above against the pure-pursuit target on path, an (N, 2) float64 array of world points, m (e.g. "
          "AStarResult.points).");
}

void bind_sampler_geometry(py::class_<ArcSegmentSampler>& cls) {
  cls.def("trajectories", &trajectory_table,
          "The set as a dict of arrays, one per ArcTrajectory field (vehicle frame).")
      .def("segments", &segment_table, "The segment storage as a dict of arrays, one per ArcSegment field.")
      .def(
          "pose_at",
          [](const ArcSegmentSampler& s, int index, const Pose2d& start, double t_s) {
            return s.pose_at(checked_index(s, index), start, t_s);
          },
          py::arg("index"), py::arg("start"), py::arg("t_s"), "world Pose2 of trajectory index at t_s in [0, T], s")
      .def(
          "end_pose",
          [](const ArcSegmentSampler& s, int index, const Pose2d& start) {
            return s.end_pose(checked_index(s, index), start);
          },
          py::arg("index"), py::arg("start"), "world end Pose2 of trajectory index from start")
      .def(
          "end_poses",
          [](const ArcSegmentSampler& s, const Pose2d& start) {
            return filled_array<double>({static_cast<py::ssize_t>(s.size()), 3}, [&](double* d) {
              for (std::size_t i = 0; i < s.size(); ++i) put_pose(d + 3 * i, s.end_pose(static_cast<int>(i), start));
            });
          },
          py::arg("start"), "(M, 3) world end poses x, y, yaw of every trajectory (end_pose for each)")
      .def(
          "control_profile",
          [](const ArcSegmentSampler& s, int index) {
            const ControlProfile p = s.control_profile(checked_index(s, index));
            return filled_array<double>({p.count, 4}, [&](double* d) {
              for (std::size_t i = 0; i < static_cast<std::size_t>(p.count); ++i) {
                const ControlSegment& c = p.segments[i];
                d[4 * i] = c.t_start_s;
                d[4 * i + 1] = c.duration_s;
                d[4 * i + 2] = c.v_mps;
                d[4 * i + 3] = c.omega_rps;
              }
            });
          },
          py::arg("index"), "(count, 4) control segments: t_start_s, duration_s, v_mps, omega_rps");
}

void bind_sampler_samples(py::class_<ArcSegmentSampler>& cls) {
  cls.def(
         "sample",
         [](const ArcSegmentSampler& s, int index, const Pose2d& start, double dt_s) {
           std::vector<TimedPose> timed;
           s.sample(checked_index(s, index), start, dt_s, timed);
           return filled_array<double>({static_cast<py::ssize_t>(timed.size()), 6}, [&](double* d) {
             for (std::size_t j = 0; j < timed.size(); ++j) {
               d[6 * j] = timed[j].t_s;
               put_pose(d + 6 * j + 1, timed[j].pose);
               d[6 * j + 4] = timed[j].v_mps;
               d[6 * j + 5] = timed[j].omega_rps;
             }
           });
         },
         py::arg("index"), py::arg("start"), py::arg("dt_s"),
         "(K, 6) timed poses of trajectory index from start every dt_s and at T: t_s, x, y, yaw, v_mps, omega_rps")
      .def("sample_poses", &sample_poses, py::arg("start"), py::arg("dt_s"),
           "(M, K, 3) poses x, y, yaw of every trajectory at the times of sample(), no per-trajectory object")
      .def(
          "traverse_cells",
          [](const ArcSegmentSampler& s, int index, const Pose2d& start, const GridGeometry& geometry) {
            const std::vector<Eigen::Vector2i> cells = s.traverse_cells(checked_index(s, index), start, geometry);
            return filled_array<std::int32_t>({static_cast<py::ssize_t>(cells.size()), 2}, [&](std::int32_t* d) {
              for (std::size_t j = 0; j < cells.size(); ++j) {
                d[2 * j] = cells[j].x();
                d[2 * j + 1] = cells[j].y();
              }
            });
          },
          py::arg("index"), py::arg("start"), py::arg("geometry"),
          "(K, 2) int32 cells (ix, iy) trajectory index passes, in order, each once (what evaluate sums)");
}

void bind_sampler(py::module_& m) {
  bind_sampler_enums(m);
  bind_sampler_params(m);
  bind_sampler_results(m);
  const std::string doc = std::string(
                              "The paper's local planner: R-S-L / L-S-R constant-speed trajectories scored on a "
                              "float32 cost array (element [iy, ix], read in place) against a pure-pursuit target.") +
                          kNotThreadSafe;
  py::class_<ArcSegmentSampler> cls(m, "ArcSegmentSampler", doc.c_str());
  cls.def(py::init<const ArcSegmentSamplerParams&>(), py::arg("params") = ArcSegmentSamplerParams{},
          "Validates params (InvalidParameter naming the field) and builds the set.")
      .def_property_readonly(
          "params", [](const ArcSegmentSampler& s) { return s.params(); }, "a copy of the parameters")
      .def_property_readonly(
          "pursuit", [](const ArcSegmentSampler& s) { return s.pursuit(); }, "a copy of its PurePursuit")
      .def_property_readonly("speed_mps", &ArcSegmentSampler::speed_mps, "current speed, m/s")
      .def("size", &ArcSegmentSampler::size, "number of trajectories M")
      .def("__len__", &ArcSegmentSampler::size)
      .def("set_speed", &ArcSegmentSampler::set_speed, py::arg("speed_mps"),
           "Rebuilds the set for a speed in (0, max_speed_mps], m/s; raises InvalidParameter.");
  bind_sampler_evaluate(cls);
  bind_sampler_geometry(cls);
  bind_sampler_samples(cls);
}

}  // namespace

void bind_planning(py::module_& m) {
  bind_astar(m);
  bind_pursuit(m);
  bind_sampler(m);
}

}  // namespace offroad::python
