#pragma once
/// \file
/// `WarthogVlp32cPipeline`: the paper's robot as one object — TerrainMapper, AStarGrid,
/// ArcSegmentSampler, DiffDriveTracker (iLQR) and PlanarFusion composed by `Pipeline`, with the
/// paper's parameters (presets/warthog_vlp32c/hardware.hpp) and the tuning of docs/tuning.md.
/// Another robot composes the same `Pipeline` with its own numbers (examples/compose_your_own.cpp).

#include <Eigen/Geometry>

#include <cmath>
#include <utility>

#include "offroad/compose/pipeline.hpp"
#include "offroad/compose/terrain_mapper.hpp"
#include "offroad/core/grid_geometry.hpp"
#include "offroad/costmap/slope_limited_cost.hpp"
#include "offroad/presets/warthog_vlp32c/hardware.hpp"

namespace offroad {

/// Both halves' settings: the mapping half (TerrainMapper) and the planning/control half.
struct WarthogVlp32cPipelineParams {
  /// The mapping half; `mapper.cost` are the base terms of the SlopeLimitedCost below.
  TerrainMapperParams mapper;
  /// Slope above which a cell is lethal (m/m), and whether obstacle flags are lethal.
  float lethal_slope = 1.0f;
  bool lethal_obstacles = true;
  PipelineParams pipeline;

  SlopeLimitedCostParams cost_params() const {
    SlopeLimitedCostParams c;
    c.base = mapper.cost;
    c.lethal_slope = lethal_slope;
    c.lethal_obstacles = lethal_obstacles;
    return c;
  }
  void validate() const {
    mapper.validate();
    cost_params().validate();
    pipeline.validate();
  }
};

/// The Warthog's mapper: TerrainMapper with DefaultCost terms plus lethal slope and obstacles.
using WarthogTerrainMapper = TerrainMapper<SlopeLimitedCost>;

/// base_footprint <- sensor transform of a mount (R = Rz Ry Rx): core's to_isometry().
inline Eigen::Isometry3d base_from_sensor(const SensorMount& mount) { return to_isometry(mount); }

/// The Warthog/VLP-32C preset at `speed_mps` (the paper's tests: 3 and 4 m/s). Every number comes
/// from hardware::kWarthog / kVlp32c / kPaper or is a tuned value explained in docs/tuning.md.
inline WarthogVlp32cPipelineParams warthog_vlp32c_pipeline_params(double speed_mps = hardware::kPaper.speed_mps) {
  using hardware::kPaper;
  using hardware::kWarthog;
  WarthogVlp32cPipelineParams p;

  // ---- mapping half: 512 x 512 cells of 0.2 m, n = 10 scans, 0.5 m obstacle threshold.
  TerrainMapperParams& m = p.mapper;
  m.grid.size_cells = kPaper.map_size_cells;
  m.grid.resolution_m = kPaper.map_resolution_m;
  m.scans = kPaper.ring_buffer_scans;
  m.rasterizer.obstacle_threshold_m = static_cast<float>(kPaper.obstacle_threshold_m);
  // A step taller than the obstacle threshold is lethal for the Warthog (a cone, a trunk, brush):
  // the sampler only rejects lethal cells, and a finite obstacle cost would let it trade a cone
  // against a few metres of detour. The fused step (max - min over the ring) is never below a
  // single scan's, so every cell a scan flagged as an obstacle is lethal too.
  m.cost.lethal_step_height_m = static_cast<float>(kPaper.obstacle_threshold_m);
  m.cost.obstacle_step_height_m = static_cast<float>(kPaper.obstacle_threshold_m);
  m.cost.obstacle_cost = 1000.0f;
  // Certainty: 1 - c of a cell seen by few of the last 10 scans is mostly the lidar's ring pattern,
  // not risk; weight 1 keeps it a tie-breaker. Unknown ground (never seen, or a shadow) costs 2:
  // dearer than seen flat ground, cheaper than a 0.2 slope, so A* still plans through the unseen
  // part of the map towards a far goal.
  m.cost.uncertainty_weight = 1.0f;
  m.cost.unknown_cost = 2.0f;
  m.cost_map.inflation.resolution_m = kPaper.map_resolution_m;
  // Lethal within the footprint circle of any obstacle cell (the trajectory is the centre line),
  // then a decaying margin that keeps the chosen trajectories off the lethal edge.
  m.cost_map.inflation.robot_radius_m = kWarthog.footprint_radius_m;
  m.cost_map.inflation.obstacle_min_cost = m.cost.obstacle_cost;
  m.cost_map.inflation.inflated_cost = 4.0f;
  m.cost_map.inflation.decay_distance_m = 1.0;
  m.cost_map.inflation.decay_rate_per_m = 2.0;
  // A lethal cell within 4 m of the lidar stays lethal until a scan sees it again: the VLP-32C
  // does not see the ground within 2.3 m of itself, so a rock beside a stopped vehicle would
  // otherwise fade out of the map (docs/robustness.md, "Soak").
  m.lethal_memory_radius_m = 4.0;

  // ---- planning and control half.
  PipelineParams& q = p.pipeline;
  q.mapping_rate_hz = kPaper.mapping_rate_hz;
  q.astar_rate_hz = kPaper.astar_rate_hz;
  q.sampler_rate_hz = kPaper.sampler_rate_hz;
  q.control_rate_hz = kPaper.control_rate_hz;
  q.speed_mps = speed_mps;
  q.goal_tolerance_m = 1.5;
  q.base_from_sensor = base_from_sensor(hardware::kWarthogLidarMount);
  // A* on the 512^2 map: an unreachable goal could expand everything reachable, so a budget
  // bounds the cycle; the closed-loop plans stay well below it (docs/demo.md, "Bounded A*"), and
  // a budget hit returns the path to the expanded cell closest to the goal.
  q.astar.max_expansions = 30000;
  q.astar.heuristic = AStarHeuristic::kEuclidean;
  // Cost floor 1: cells cheaper than flat, well-seen ground count as such, which makes the
  // Euclidean heuristic (scaled by distance_weight + cost_weight * floor) tight enough that a plan
  // over open ground expands a few thousand cells instead of tens of thousands.
  q.astar.min_cell_cost = 1.0;
  q.sampler.speed_mps = speed_mps;
  q.sampler.max_speed_mps = kWarthog.max_speed_mps;
  q.sampler.horizon_s = kPaper.sampler_horizon_s;
  q.sampler.max_omega_rps = kWarthog.planning_max_yaw_rate_radps;
  // C = Map + alpha w/w_max + beta Dist + gamma |Herr|: a trajectory crosses ~45 cells whose
  // costs sum to 10-30 on open ground, so beta = gamma = 1 would let map texture outvote the
  // target; beta = 10 per metre and gamma = 5 per radian make the target lead and the map decide
  // between nearly equal ways (docs/tuning.md).
  q.sampler.curvature_weight = 2.0;
  q.sampler.distance_weight = 10.0;
  q.sampler.heading_weight = 5.0;
  q.sampler.omega_samples = q.sampler.t1_samples = q.sampler.t2_samples = kPaper.samples_per_dimension;
  q.tracker.vehicle.max_speed_mps = kWarthog.max_speed_mps;
  q.tracker.vehicle.max_yaw_rate_radps = kWarthog.max_yaw_rate_radps;
  q.tracker.solver.max_iterations = 10;
  return p;
}

namespace detail {
/// The preset's params after validate(): the pipelines' constructors validate the whole preset
/// before the base class sees any part of it.
inline const WarthogVlp32cPipelineParams& validated(const WarthogVlp32cPipelineParams& p) {
  p.validate();
  return p;
}
}  // namespace detail

/// The paper's Warthog + VLP-32C loop (see Pipeline for the calls).
class WarthogVlp32cPipeline : public Pipeline<WarthogTerrainMapper> {
 public:
  explicit WarthogVlp32cPipeline(const WarthogVlp32cPipelineParams& params = warthog_vlp32c_pipeline_params())
      : Pipeline<WarthogTerrainMapper>(detail::validated(params).pipeline, std::in_place, params.mapper,
                                       SlopeLimitedCost(params.cost_params())) {}
};

}  // namespace offroad
