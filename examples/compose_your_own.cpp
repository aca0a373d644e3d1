// Compose your own robot: the same components as the Warthog/VLP-32C preset — TerrainMapper,
// AStarGrid, ArcSegmentSampler, DiffDriveTracker (iLQR), PlanarFusion, composed by Pipeline — with
// another robot's numbers: a small, slow differential-drive robot (0.5 x 0.4 m, 1.5 m/s) carrying
// an Ouster OS1-64-like lidar (64 beams evenly over +-16.6 deg, 1024 columns at 10 Hz) 0.6 m up.
// It then drives the simulated `cones` field and prints one summary line. docs/compose_your_own.md
// walks through every choice.
//
//   offroad_compose_your_own [--seed N] [--scenario cones|trail|forest|hills]
#include <Eigen/Geometry>

#include <cmath>
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "common/closed_loop.hpp"
#include "offroad/compose/pipeline.hpp"
#include "offroad/compose/terrain_mapper.hpp"
#include "offroad/core/sensor_mount.hpp"
#include "offroad/costmap/slope_limited_cost.hpp"
#include "offroad/sim/scenario.hpp"

namespace {

// ---- 1. The robot, as data -------------------------------------------------------------------
struct SmallRobot {
  double footprint_radius_m = 0.33;  // half the diagonal of 0.5 x 0.4 m
  double track_width_m = 0.37;
  double wheelbase_m = 0.26;
  double max_speed_mps = 2.0;
  double max_yaw_rate_radps = 4.0;  // the motor controller's limit; the planner asks for at most 1.5
  double drive_speed_mps = 1.5;
  double planning_max_yaw_rate_radps = 1.5;  // 1 m turning radius at 1.5 m/s
};
constexpr SmallRobot kRobot{};

// ---- 2. The lidar, as data: 64 beams evenly spread over 33.2 deg, 1024 columns per revolution.
offroad::sim::LidarSimulatorParams os1_64_like() {
  offroad::sim::LidarSimulatorParams p;
  for (int i = 0; i < 64; ++i) {
    const double deg = -16.6 + 33.2 * i / 63.0;
    p.elevation_rad.push_back(deg * offroad::kPi<double> / 180.0);
    p.azimuth_offset_rad.push_back(0.0);
  }
  p.azimuth_step_deg = 360.0 / 1024.0;
  p.rotation_rate_hz = 10.0;
  p.min_range_m = 0.3;
  p.max_range_m = 120.0;
  p.range_noise_stddev_m = 0.015;
  p.range_resolution_m = 0.001;
  return p;
}
constexpr offroad::SensorMount kLidarMount{0.10, 0.0, 0.60, 0.0, 0.0, 0.0};

// ---- 3. The mapping half: a finer, smaller map and a lower obstacle threshold for a low robot.
offroad::TerrainMapperParams mapper_params() {
  offroad::TerrainMapperParams m;
  m.grid.size_cells = 256;  // 256 x 0.1 m = 25.6 m square: a 1.5 m/s robot needs less range
  m.grid.resolution_m = 0.1;
  m.scans = 10;
  m.rasterizer.roi_radius_m = 12.5;
  m.rasterizer.obstacle_threshold_m = 0.2f;  // 20 cm steps stop a small robot
  m.cost.obstacle_step_height_m = 0.2f;
  m.cost.lethal_step_height_m = 0.2f;
  m.cost.obstacle_cost = 1000.0f;
  m.cost.uncertainty_weight = 1.0f;
  m.cost.unknown_cost = 2.0f;
  m.cost_map.inflation.resolution_m = 0.1;
  m.cost_map.inflation.robot_radius_m = kRobot.footprint_radius_m;
  m.cost_map.inflation.obstacle_min_cost = 1000.0f;
  m.cost_map.inflation.inflated_cost = 4.0f;
  m.cost_map.inflation.decay_distance_m = 0.5;
  m.cost_map.inflation.decay_rate_per_m = 4.0;
  return m;
}

offroad::SlopeLimitedCostParams cost_params(const offroad::TerrainMapperParams& m) {
  offroad::SlopeLimitedCostParams c;
  c.base = m.cost;
  c.lethal_slope = 0.6f;  // ~31 deg: a small robot climbs less than the Warthog
  return c;
}

// ---- 4. The planning/control half.
offroad::PipelineParams pipeline_params() {
  offroad::PipelineParams q;  // rates: 10 / 5 / 30 / 30 Hz (the paper's)
  q.speed_mps = kRobot.drive_speed_mps;
  q.goal_tolerance_m = 0.75;
  q.approach_min_speed_mps = 0.3;
  q.base_from_sensor = offroad::to_isometry(kLidarMount);
  q.astar.max_expansions = 30000;
  q.astar.min_cell_cost = 1.0;
  q.sampler.speed_mps = kRobot.drive_speed_mps;
  q.sampler.max_speed_mps = kRobot.max_speed_mps;
  q.sampler.horizon_s = 3.0;
  q.sampler.max_omega_rps = kRobot.planning_max_yaw_rate_radps;
  q.sampler.min_speed_mps = 0.2;
  q.sampler.curvature_weight = 2.0;
  q.sampler.distance_weight = 10.0;
  q.sampler.heading_weight = 5.0;
  q.tracker.vehicle.max_speed_mps = kRobot.max_speed_mps;
  q.tracker.vehicle.max_yaw_rate_radps = 3.0;
  q.tracker.vehicle.max_accel_mps2 = 1.5;
  q.tracker.solver.max_iterations = 10;
  return q;
}

}  // namespace

int main(int argc, char** argv) {
  std::uint64_t seed = 1;
  std::string scenario_name = "cones";
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string k = argv[i];
    if (k == "--seed") seed = std::stoull(argv[i + 1]);
    if (k == "--scenario") scenario_name = argv[i + 1];
  }
  try {
    // ---- 5. Compose: the same Pipeline template, the robot's own mapper and numbers.
    using Mapper = offroad::TerrainMapper<offroad::SlopeLimitedCost>;
    const offroad::TerrainMapperParams mp = mapper_params();
    offroad::Pipeline<Mapper> pipeline(pipeline_params(), std::in_place, mp,
                                       offroad::SlopeLimitedCost(cost_params(mp)));

    // ---- 6. Drive it in the simulator, with the robot's own body and lidar.
    offroad::sim::ScenarioParams sp;
    sp.seed = seed;
    sp.corridor_half_width_m = 1.38;  // the Warthog's worlds (a corridor of two 1.38 m widths): roomy here
    const offroad::sim::Scenario scenario = offroad::sim::make_scenario(scenario_name, sp);
    offroad::examples::ClosedLoopOptions options;
    options.vehicle.track_width_m = kRobot.track_width_m;
    options.vehicle.wheelbase_m = kRobot.wheelbase_m;
    options.vehicle.footprint_radius_m = kRobot.footprint_radius_m;
    options.vehicle.max_speed_mps = kRobot.max_speed_mps;
    options.vehicle.max_yaw_rate_radps = kRobot.max_yaw_rate_radps;
    options.vehicle.seed = seed;
    options.lidar = os1_64_like();
    options.lidar.seed = seed + 1000;
    options.mount = kLidarMount;
    options.time_limit_s = 90.0;
    const auto r = offroad::examples::run_closed_loop(scenario, pipeline, options, [](auto&&...) {});
    using offroad::examples::percentile;
    std::printf(
        "robot=small_diff_drive lidar=os1_64_like scenario=%s seed=%llu reached_goal=%d collisions=%d "
        "min_clearance_m=%.3f time_s=%.2f path_m=%.2f map_ms_p50=%.3f plan_ms_p50=%.3f sample_ms_p50=%.3f "
        "control_ms_p50=%.3f\n",
        scenario_name.c_str(), static_cast<unsigned long long>(seed), r.arrived ? 1 : 0, r.collisions,
        r.min_clearance_m, r.time_s, r.path_m, percentile(r.map_ms, 0.5), percentile(r.plan_ms, 0.5),
        percentile(r.sample_ms, 0.5), percentile(r.control_ms, 0.5));
    return r.arrived && r.collisions == 0 ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "offroad_compose_your_own: %s\n", e.what());
    return 2;
  }
}
