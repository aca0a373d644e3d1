#pragma once
/// \file
/// Binds PipelineParams to a parameter file (docs/params.md): sections `[pipeline]` (the loop's
/// own fields), `[astar]`, `[sampler]`, `[tracker]` and `[fusion]`, whose keys are the fields of
/// AStarGridParams, ArcSegmentSamplerParams, DiffDriveTrackerParams (nested as `vehicle.`,
/// `cost.`, `solver.`) and PlanarFusionParams. Fields the pipeline overwrites are not bound:
/// `sampler.speed_mps` (= pipeline speed_mps) and `tracker vehicle.dt_s` (= 1 / control_rate_hz).

#include <Eigen/Geometry>

#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

#include "offroad/compose/pipeline.hpp"
#include "offroad/io/params_binding.hpp"
#include "offroad/io/params_reader.hpp"

namespace offroad {

namespace detail {

/// True when the pipeline can run the sampler at its own speed_mps (Pipeline overwrites
/// sampler.speed_mps with it); otherwise the sampler's check runs at max_speed_mps, and
/// PipelineParams::validate() names the bad speed_mps.
inline bool pipeline_speed_fits_sampler(const PipelineParams& p) {
  return std::isfinite(p.speed_mps) && p.speed_mps > 0.0 && p.speed_mps <= p.sampler.max_speed_mps;
}

inline void bind_astar_section(ParamsBinding& b, AStarGridParams& a) {
  const std::string s = "astar";
  b.add_enum(s, "heuristic", a.heuristic,
             {{"euclidean", AStarHeuristic::kEuclidean},
              {"octile", AStarHeuristic::kOctile},
              {"zero", AStarHeuristic::kZero}});
  b.add_enum(s, "corner_cutting", a.corner_cutting,
             {{"forbidden", CornerCutting::kForbidden}, {"allowed", CornerCutting::kAllowed}});
  b.add(s, "distance_weight", a.distance_weight);
  b.add(s, "cost_weight", a.cost_weight);
  b.add(s, "min_cell_cost", a.min_cell_cost);
  b.add(s, "fallback_to_closest", a.fallback_to_closest);
  b.add(s, "max_start_escape_m", a.max_start_escape_m, ParamsNumber::kInfAllowed);
  b.add(s, "max_expansions", a.max_expansions);
  b.add(s, "shortcut", a.shortcut);
  b.add(s, "unreachable_probe_cells", a.unreachable_probe_cells);
  b.add_check(s, [&a] { a.validate(); });
}

/// `[sampler]` without speed_mps; its check needs the pipeline's speed_mps, hence `p`.
inline void bind_sampler_section(ParamsBinding& b, PipelineParams& p) {
  ArcSegmentSamplerParams& a = p.sampler;
  const std::string s = "sampler";
  b.add(s, "max_speed_mps", a.max_speed_mps);
  b.add(s, "horizon_s", a.horizon_s);
  b.add(s, "max_omega_rps", a.max_omega_rps);
  b.add(s, "omega_samples", a.omega_samples);
  b.add(s, "t1_samples", a.t1_samples);
  b.add(s, "t2_samples", a.t2_samples);
  b.add(s, "remove_duplicates", a.remove_duplicates);
  b.add(s, "lookahead_m", a.lookahead_m);
  b.add(s, "curvature_weight", a.curvature_weight);
  b.add(s, "distance_weight", a.distance_weight);
  b.add(s, "heading_weight", a.heading_weight);
  b.add_enum(
      s, "heading_reference", a.heading_reference,
      {{"path_tangent", HeadingReference::kPathTangent}, {"bearing_to_target", HeadingReference::kBearingToTarget}});
  b.add(s, "keep_best", a.keep_best);
  b.add(s, "outside_map_cost", a.outside_map_cost, ParamsNumber::kInfAllowed);
  b.add(s, "slow_down_fraction", a.slow_down_fraction);
  b.add(s, "min_speed_mps", a.min_speed_mps);
  b.add_check(s, [&p] {
    ArcSegmentSamplerParams checked = p.sampler;
    checked.speed_mps = pipeline_speed_fits_sampler(p) ? p.speed_mps : checked.max_speed_mps;
    checked.validate();
  });
}

/// `[tracker]` without vehicle.dt_s (= 1 / control_rate_hz); nested structs as `vehicle.`,
/// `cost.`, `solver.`.
inline void bind_tracker_section(ParamsBinding& b, DiffDriveTrackerParams& t) {
  constexpr ParamsNumber kInf = ParamsNumber::kInfAllowed;
  const std::string s = "tracker";
  b.add(s, "vehicle.max_speed_mps", t.vehicle.max_speed_mps);
  b.add(s, "vehicle.min_speed_mps", t.vehicle.min_speed_mps);
  b.add(s, "vehicle.max_yaw_rate_radps", t.vehicle.max_yaw_rate_radps);
  b.add(s, "vehicle.max_accel_mps2", t.vehicle.max_accel_mps2, kInf);
  b.add(s, "vehicle.max_yaw_accel_radps2", t.vehicle.max_yaw_accel_radps2, kInf);
  b.add(s, "cost.position_weight", t.cost.position_weight);
  b.add(s, "cost.heading_weight", t.cost.heading_weight);
  b.add(s, "cost.speed_weight", t.cost.speed_weight);
  b.add(s, "cost.yaw_rate_weight", t.cost.yaw_rate_weight);
  b.add(s, "cost.accel_weight", t.cost.accel_weight);
  b.add(s, "cost.yaw_accel_weight", t.cost.yaw_accel_weight);
  b.add(s, "cost.terminal_position_weight", t.cost.terminal_position_weight);
  b.add(s, "cost.terminal_heading_weight", t.cost.terminal_heading_weight);
  ILQRParams& q = t.solver;
  b.add(s, "solver.max_iterations", q.max_iterations);
  b.add(s, "solver.cost_tolerance", q.cost_tolerance);
  b.add(s, "solver.gradient_tolerance", q.gradient_tolerance);
  b.add(s, "solver.time_budget_s", q.time_budget_s);
  b.add(s, "solver.regularization_init", q.regularization_init);
  b.add(s, "solver.regularization_min", q.regularization_min);
  b.add(s, "solver.regularization_max", q.regularization_max);
  b.add(s, "solver.regularization_factor", q.regularization_factor);
  b.add(s, "solver.line_search_steps", q.line_search_steps);
  b.add(s, "solver.line_search_factor", q.line_search_factor);
  b.add(s, "solver.min_reduction_ratio", q.min_reduction_ratio);
  b.add(s, "solver.finite_difference_step", q.finite_difference_step);
  b.add(s, "solver.box_qp_max_iterations", q.box_qp_max_iterations);
  b.add(s, "solver.box_qp_tolerance", q.box_qp_tolerance);
  b.add_check(s, [&t] { t.validate(); });
}

inline void bind_fusion_section(ParamsBinding& b, PlanarFusionParams& f) {
  constexpr ParamsNumber kInf = ParamsNumber::kInfAllowed;
  const std::string s = "fusion";
  b.add(s, "accel_noise_mps2", f.accel_noise_mps2);
  b.add(s, "yaw_accel_noise_radps2", f.yaw_accel_noise_radps2);
  b.add(s, "position_diffusion_m2ps", f.position_diffusion_m2ps);
  b.add(s, "yaw_diffusion_rad2ps", f.yaw_diffusion_rad2ps);
  b.add_custom(
      s, "gps_antenna_offset_m",
      [&f](const ParamsFile& file, const ParamsEntry& e) {
        const std::vector<double> v = file.get_doubles(e, 2);
        f.gps_antenna_offset_m = Eigen::Vector2d(v[0], v[1]);
      },
      [&f] {
        return ParamsBinding::format(f.gps_antenna_offset_m.x()) + " " +
               ParamsBinding::format(f.gps_antenna_offset_m.y());
      });
  b.add(s, "odometry_gate_chi2", f.odometry_gate_chi2, kInf);
  b.add(s, "yaw_rate_gate_chi2", f.yaw_rate_gate_chi2, kInf);
  b.add(s, "heading_gate_chi2", f.heading_gate_chi2, kInf);
  b.add(s, "gps_gate_chi2", f.gps_gate_chi2, kInf);
  b.add(s, "history_size", f.history_size);
  b.add(s, "max_future_s", f.max_future_s);
  b.add_check(s, [&f] { f.validate(); });
}

/// `base_from_sensor`: the lidar mount as the 3 x 4 matrix [R | t], row by row (lossless); R
/// must be a rotation.
inline void bind_base_from_sensor(ParamsBinding& b, const std::string& section, Eigen::Isometry3d& mount) {
  b.add_custom(
      section, "base_from_sensor",
      [&mount](const ParamsFile& file, const ParamsEntry& e) {
        const std::vector<double> v = file.get_doubles(e, 12);
        Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
        for (int r = 0; r < 3; ++r) {
          for (int c = 0; c < 4; ++c) t.matrix()(r, c) = v[static_cast<std::size_t>(4 * r + c)];
        }
        const Eigen::Matrix3d r = t.linear();
        if (!((r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < 1e-6 &&
              r.determinant() > 0.0)) {
          file.fail(e, "the 3 x 3 part of [R | t] is not a rotation");
        }
        mount = t;
      },
      [&mount] {
        std::string out;
        for (int r = 0; r < 3; ++r) {
          for (int c = 0; c < 4; ++c) {
            out += (out.empty() ? "" : (c == 0 ? "   " : " ")) + ParamsBinding::format(mount.matrix()(r, c));
          }
        }
        return out;
      });
}

/// `[pipeline]`: PipelineParams' own fields. Its check is the whole PipelineParams::validate(),
/// bound last so that the component sections are reported first.
inline void bind_pipeline_section(ParamsBinding& b, PipelineParams& p) {
  const std::string s = "pipeline";
  b.add(s, "mapping_rate_hz", p.mapping_rate_hz);
  b.add(s, "astar_rate_hz", p.astar_rate_hz);
  b.add(s, "sampler_rate_hz", p.sampler_rate_hz);
  b.add(s, "control_rate_hz", p.control_rate_hz);
  b.add(s, "speed_mps", p.speed_mps);
  b.add(s, "goal_tolerance_m", p.goal_tolerance_m);
  b.add(s, "invalidation_check_m", p.invalidation_check_m);
  b.add(s, "slow_at_goal", p.slow_at_goal);
  b.add(s, "approach_min_speed_mps", p.approach_min_speed_mps);
  b.add(s, "replan_hysteresis", p.replan_hysteresis);
  b.add(s, "slow_down_attempts", p.slow_down_attempts);
  b.add_enum(s, "controller", p.controller,
             {{"sampler", PipelineController::kSampler}, {"pure_pursuit", PipelineController::kPurePursuit}});
  b.add_enum(s, "map_frame", p.map_frame,
             {{"odometry", PipelineMapFrame::kOdometry}, {"world", PipelineMapFrame::kWorld}});
  bind_base_from_sensor(b, s, p.base_from_sensor);
  b.add_check(s, [&p] { p.validate(); });
}

}  // namespace detail

/// Adds PipelineParams' sections to `b`, in the order `[astar]`, `[sampler]`, `[tracker]`,
/// `[fusion]`, `[pipeline]` (the order of to_text() and of the checks); the fields of `p` are
/// bound by reference.
inline void bind_pipeline_params(ParamsBinding& b, PipelineParams& p) {
  detail::bind_astar_section(b, p.astar);
  detail::bind_sampler_section(b, p);
  detail::bind_tracker_section(b, p.tracker);
  detail::bind_fusion_section(b, p.fusion);
  detail::bind_pipeline_section(b, p);
}

/// Makes sampler.speed_mps agree with the pipeline's speed_mps (Pipeline overwrites it), so that
/// a file lowering sampler max_speed_mps together with the pipeline's speed_mps validates. An
/// invalid speed_mps is left for validate() to name.
inline void sync_sampler_speed(PipelineParams& p) {
  if (detail::pipeline_speed_fits_sampler(p)) p.sampler.speed_mps = p.speed_mps;
}

/// Applies `file` to a copy of `base` and validates it: the result, or a ParseError naming the
/// file and line (unknown section or key, a bad value, or a value validate() rejects).
inline PipelineParams apply_pipeline_params_file(const ParamsFile& file, const PipelineParams& base) {
  PipelineParams p = base;
  ParamsBinding b;
  bind_pipeline_params(b, p);
  b.apply(file);
  sync_sampler_speed(p);
  b.validate(file);
  return p;
}

}  // namespace offroad
